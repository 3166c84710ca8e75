"""The Python call overhead: the same analyses as `cargo bench -p flexwing -- jobs` (the Rust
calls of flexwing::jobs from the deck text), timed from Python. Run after `pip install
./crates/flexwing-py`:

    python crates/flexwing-py/bench/overhead.py

Prints the median and the spread of repeated calls; BENCHMARKS.md has the numbers.
"""

import statistics
import time

import flexwing


def timed(label, call, repeats=40):
    call()  # warm up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        call()
        times.append(time.perf_counter() - t)
    times.sort()
    q1, med, q3 = times[len(times) // 4], statistics.median(times), times[3 * len(times) // 4]
    print(f"{label}: median {med * 1e3:.3f} ms (quartiles {q1 * 1e3:.3f} .. {q3 * 1e3:.3f} ms)")


deck = flexwing.models.patil_wing()
timed("flutter_linear_8el_20_40_1", lambda: flexwing.flutter(deck, speeds=(20, 40, 1), linear=True))
timed("modes_8_8el", lambda: flexwing.modes(deck, count=8))
