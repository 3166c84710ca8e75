#!/usr/bin/env python3
"""Compare a `flexwing reproduce` output folder with the committed baseline.

    python3 scripts/compare-reproduce.py [OUT_DIR]

Without OUT_DIR the script builds and runs `cargo run --release -- reproduce --out <tmp>` first.
REPORT.md must agree with the baseline to the printed digits (every line identical). The CSV
files carry full precision; their numbers must agree to 1e-9 relative, or to 1e-9 of the largest
value of their column, or to 1e-9 of the modulus of the complex number a `_re`/`_im` column pair
holds (round-off noise of quantities that are zero in exact arithmetic, such as the imaginary
part of a real root). Exit status 0 when everything agrees, 1 otherwise.

The baseline (scripts/reproduce-baseline/) is the output of the commit that introduced it; a
change that is meant to alter results regenerates it and says why in its commit message.
"""
import csv
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
BASELINE = os.path.join(HERE, "reproduce-baseline")
REL = 1e-9


def as_float(s):
    try:
        return float(s)
    except ValueError:
        return None


def pair_modulus(header, row, j):
    """|re + i im| of the complex number whose part column j holds (columns named X_re, X_im),
    else 0: a part that is zero in exact arithmetic (the imaginary part of a real root) is
    round-off relative to the eigenvalue, not to its own size."""
    name = header[j] if j < len(header) else ""
    for mine, other in (("_re", "_im"), ("_im", "_re")):
        if name.endswith(mine) and name[: -len(mine)] + other in header:
            k = header.index(name[: -len(mine)] + other)
            a, b = as_float(row[j]), as_float(row[k]) if k < len(row) else None
            if a is not None and b is not None and math.isfinite(a) and math.isfinite(b):
                return math.hypot(a, b)
    return 0.0


def compare_csv(name, base_path, new_path):
    with open(base_path, newline="") as f:
        base = list(csv.reader(f))
    with open(new_path, newline="") as f:
        new = list(csv.reader(f))
    problems = []
    if len(base) != len(new):
        return [f"{name}: {len(new)} rows, baseline {len(base)}"]
    if base and base[0] != new[0]:
        problems.append(f"{name}: header differs")
    ncols = max((len(r) for r in base), default=0)
    col_max = [0.0] * ncols
    for row in base[1:]:
        for j, s in enumerate(row):
            v = as_float(s)
            if v is not None and math.isfinite(v):
                col_max[j] = max(col_max[j], abs(v))
    for i, (rb, rn) in enumerate(zip(base, new)):
        if len(rb) != len(rn):
            problems.append(f"{name}:{i + 1}: {len(rn)} fields, baseline {len(rb)}")
            continue
        for j, (sb, sn) in enumerate(zip(rb, rn)):
            vb, vn = as_float(sb), as_float(sn)
            if vb is None or vn is None or not (math.isfinite(vb) and math.isfinite(vn)):
                if sb != sn:
                    problems.append(f"{name}:{i + 1}:{j + 1}: {sn!r}, baseline {sb!r}")
                continue
            tol = REL * max(abs(vb), abs(vn), col_max[j], pair_modulus(base[0], rb, j))
            if abs(vb - vn) > tol:
                problems.append(f"{name}:{i + 1}:{j + 1}: {sn}, baseline {sb}")
    return problems


def compare_report(base_path, new_path):
    with open(base_path) as f:
        base = f.read().splitlines()
    with open(new_path) as f:
        new = f.read().splitlines()
    problems = []
    for i in range(max(len(base), len(new))):
        b = base[i] if i < len(base) else "<missing>"
        n = new[i] if i < len(new) else "<missing>"
        if b != n:
            problems.append(f"REPORT.md:{i + 1}:\n  new:      {n}\n  baseline: {b}")
    return problems


def main():
    if len(sys.argv) > 1:
        out = sys.argv[1]
    else:
        out = tempfile.mkdtemp(prefix="flexwing-reproduce-")
        root = os.path.dirname(HERE)
        subprocess.run(
            ["cargo", "run", "--release", "-q", "--", "reproduce", "--out", out],
            cwd=root, check=True, stdout=subprocess.DEVNULL,
        )
    problems = compare_report(os.path.join(BASELINE, "REPORT.md"), os.path.join(out, "REPORT.md"))
    names = sorted(n for n in os.listdir(BASELINE) if n.endswith(".csv"))
    for n in names:
        p = os.path.join(out, n)
        if not os.path.exists(p):
            problems.append(f"{n}: missing")
            continue
        problems += compare_csv(n, os.path.join(BASELINE, n), p)
    extra = sorted(n for n in os.listdir(out) if n.endswith(".csv") and n not in names)
    for n in extra:
        problems.append(f"{n}: new file, not in the baseline")
    for p in problems:
        print(p)
    print(f"compared REPORT.md and {len(names)} CSV files with {BASELINE}: "
          f"{'no differences' if not problems else str(len(problems)) + ' differences'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
