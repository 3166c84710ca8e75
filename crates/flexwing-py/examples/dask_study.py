"""Run a flexwing parameter study on a Dask cluster.

The study file is the one `flexwing study` reads; each point is one task (the Study pickles as
its text, so every worker rebuilds it), and the rows come back in point order: the same rows
`flexwing study STUDY.toml` writes to results.csv. On a real cluster, pass the scheduler's
address instead of starting a LocalCluster:

    python crates/flexwing-py/examples/dask_study.py models/studies/patil-flutter-gj-ei2.toml out.csv
    python crates/flexwing-py/examples/dask_study.py STUDY.toml out.csv --scheduler tcp://host:8786

Needs `pip install "dask[distributed]"` beside flexwing.
"""

import argparse
import csv

import flexwing


def run_on_dask(study, client, indices=None):
    """The rows of `study` at `indices` (default: all), one Dask task per point, in order."""
    if indices is None:
        indices = range(len(study))
    futures = client.map(study.run_point, list(indices), pure=False)
    return client.gather(futures)


def write_csv(study, rows, path):
    """The rows as the CLI's results.csv columns: index, the varied paths, status, the outputs,
    message (empty fields where there is no value)."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["index", *study.paths, "status", *study.output_columns, "message"])
        for r in rows:
            outputs = ["" if v is None else repr(v) for v in r["outputs"]]
            w.writerow([r["index"], *map(repr, r["params"]), r["status"], *outputs, r["message"]])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("study", help="study file (as `flexwing study` reads)")
    parser.add_argument("out", help="CSV file to write")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers")
    args = parser.parse_args()

    from dask.distributed import Client, LocalCluster

    study = flexwing.Study.load(args.study)
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        # One thread per worker process: each point is a solve that keeps one core busy.
        client = Client(LocalCluster(n_workers=args.workers, threads_per_worker=1))
    with client:
        rows = run_on_dask(study, client)
    write_csv(study, rows, args.out)
    failed = sum(r["status"] == "failed" for r in rows)
    print(f"{len(rows)} points, {failed} failed: wrote {args.out}")


if __name__ == "__main__":
    main()
