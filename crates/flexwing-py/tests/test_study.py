"""Parameter studies from Python against the command line's `flexwing study`, in-process and on
a Dask LocalCluster (the documented example, crates/flexwing-py/examples/dask_study.py)."""

import csv
import importlib.util
import pickle
import subprocess

import pytest

import flexwing
from conftest import ROOT, cli_binary

STUDY = """
title = "small flutter study"
deck = "wing.toml"
set = ["flight.root_aoa_deg=0"]

[design]
type = "grid"

[[design.params]]
path = "wing.section.GJ"
from = 8.0e3
to = 1.2e4
count = 3

[[design.params]]
path = "wing.section.EI2"
values = [2.0e4, 3.0e4]

[analysis]
type = "flutter"
speeds = "20:45:1"
linear = true
"""


@pytest.fixture
def study_file(tmp_path):
    (tmp_path / "wing.toml").write_text(flexwing.models.patil_wing().text)
    path = tmp_path / "study.toml"
    path.write_text(STUDY)
    return path


def cli_rows(study_file, tmp_path):
    """The CLI's results.csv of the study, as dicts of text."""
    out = tmp_path / "cli"
    run = subprocess.run(
        [str(cli_binary()), "study", str(study_file), "--out", str(out)],
        capture_output=True, text=True, check=False,
    )
    assert run.returncode == 0, run.stderr
    with open(out / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def same_row(study, row, cli):
    """A Python row equals a CLI row: every number to the last bit (the CSV writes the
    shortest text that reads back as the same double)."""
    assert int(cli["index"]) == row["index"]
    assert cli["status"] == row["status"]
    for path, value in zip(study.paths, row["params"]):
        assert float(cli[path]) == value
    for column, value in zip(study.output_columns, row["outputs"]):
        assert (cli[column] == "") if value is None else (float(cli[column]) == value), column


def test_study_rows_equal_the_cli_results(study_file, tmp_path):
    study = flexwing.Study.load(study_file)
    assert len(study) == 6 and study.paths == ["wing.section.GJ", "wing.section.EI2"]
    rows = study.run(threads=2)
    cli = cli_rows(study_file, tmp_path)
    assert len(cli) == len(rows) == 6
    for row, c in zip(rows, cli):
        same_row(study, row, c)
    # The baseline point of the paper (GJ 1e4, EI2 2e4) flutters at Table 3's speed:
    # 32.19246637 m/s by the direct solve (docs/theory-notes.md), the sweep to 0.01 m/s.
    base = [r for r in rows if r["params"] == [1.0e4, 2.0e4]][0]
    speed = base["outputs"][study.output_columns.index("flutter_speed")]
    assert abs(speed - 32.19246637091) < 0.01
    # Shards partition the points, as `--shard I/3`.
    shards = [study.shard(i, 3) for i in (1, 2, 3)]
    assert sorted(sum(shards, [])) == list(range(6))
    # The study travels as its text.
    again = pickle.loads(pickle.dumps(study))
    assert again.fingerprint == study.fingerprint and again.run_point(2) == rows[2]


def test_a_study_with_an_unknown_path_is_refused_before_any_point(tmp_path):
    text = STUDY.replace("wing.section.EI2", "wing.section.EI9")
    (tmp_path / "wing.toml").write_text(flexwing.models.patil_wing().text)
    with pytest.raises(flexwing.StudyError) as e:
        flexwing.Study(text, "s.toml", (flexwing.models.patil_wing().text, "wing.toml"))
    assert e.value.file == "s.toml" and e.value.field == "design.params[1].path"
    assert "EI9" in e.value.message


def test_the_dask_example_gives_the_cli_rows(study_file, tmp_path):
    from dask.distributed import Client, LocalCluster  # installed by .ci/run

    spec = importlib.util.spec_from_file_location(
        "dask_study", ROOT / "crates" / "flexwing-py" / "examples" / "dask_study.py"
    )
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    study = flexwing.Study.load(study_file)
    with Client(LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                             dashboard_address=None)) as client:
        rows = example.run_on_dask(study, client)
    out = tmp_path / "dask.csv"
    example.write_csv(study, rows, out)
    with open(out, newline="") as f:
        written = list(csv.DictReader(f))
    cli = cli_rows(study_file, tmp_path)
    for row, d, c in zip(rows, written, cli):
        same_row(study, row, c)
        same_row(study, row, d)
