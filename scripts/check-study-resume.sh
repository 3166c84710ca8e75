#!/bin/bash
# The full-size resume check of BENCHMARKS.md ("Parameter study: 2000 flutter sweeps"):
# run a study uninterrupted, run it again into another folder, kill that run with SIGKILL when
# its journal holds HALF points, rerun it to the end, and compare the result files byte by byte.
#
#   scripts/check-study-resume.sh [STUDY.toml] [HALF] [OUT]
#
# Defaults: models/studies/patil-flutter-gj-ei2.toml (2000 points, about 25 min on 2 cores),
# 1000, /tmp/study-resume. Uses target/release/flexwing (cargo build --release).
set -euo pipefail
cd "$(dirname "$0")/.."
study=${1:-models/studies/patil-flutter-gj-ei2.toml}
half=${2:-1000}
out=${3:-/tmp/study-resume}
bin=target/release/flexwing
rm -rf "$out/full" "$out/resumed"
mkdir -p "$out"
start=$(date +%s)
"$bin" study "$study" --out "$out/full" --threads 2 > "$out/full.log"
echo "uninterrupted: $(($(date +%s) - start)) s"
start=$(date +%s)
"$bin" study "$study" --out "$out/resumed" --threads 2 > "$out/killed.log" 2>&1 &
pid=$!
# The journal has a header line, then one line per finished point.
until [ "$({ wc -l < "$out/resumed/journal.csv"; } 2>/dev/null || echo 0)" -gt "$half" ]; do sleep 1; done
kill -9 "$pid"
wait "$pid" || true
echo "killed after $(($(date +%s) - start)) s with $(($(wc -l < "$out/resumed/journal.csv") - 1)) points in the journal"
start=$(date +%s)
"$bin" study "$study" --out "$out/resumed" --threads 2 > "$out/resumed.log"
echo "resumed: $(($(date +%s) - start)) s"
cmp "$out/full/results.csv" "$out/resumed/results.csv"
cmp "$out/full/results.parquet" "$out/resumed/results.parquet"
echo "results.csv and results.parquet identical"
