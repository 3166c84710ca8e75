"""The Python package against published numbers, exact solutions and the command line.

Reference numbers: Patil, Hodges & Cesnik, J. Aircraft 38(1) 2001 (Tables 2 and 3); the direct
flutter-point solve of flexwing (docs/theory-notes.md, "Direct flutter and divergence points":
32.19246637091 m/s, 22.62239162377 rad/s, divergence 37.27369990903 m/s, 8 elements).
"""

import concurrent.futures
import pathlib
import pickle
import re
import threading

import numpy as np
import pytest

import flexwing
from conftest import ROOT

# The sweep refines every crossing to 0.01 m/s (StabilityParams::speed_tolerance).
SWEEP_TOLERANCE = 0.01
LINEAR_FLUTTER = 32.19246637091
LINEAR_FLUTTER_FREQUENCY = 22.62239162377
LINEAR_DIVERGENCE = 37.27369990903


def test_readme_example_gives_the_table_3_flutter_speed():
    """The README's three lines of Python run as written and print Table 3's flutter speed."""
    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    assert blocks, "README.md has no ```python example"
    lines = [l for l in blocks[0].splitlines() if l.strip()]
    assert len(lines) <= 3, lines
    printed = []
    exec(blocks[0], {"print": lambda *a: printed.append(a)})
    speed = printed[-1][0]
    # Paper Table 3: 32.21 m/s; flexwing's direct solve: 32.19246637 m/s.
    assert abs(speed - LINEAR_FLUTTER) < SWEEP_TOLERANCE
    assert abs(speed - 32.21) < 0.03


def test_linear_flutter_and_divergence_of_the_patil_wing():
    r = flexwing.flutter(flexwing.models.patil_wing(), speeds=(20, 40, 1), linear=True)
    assert abs(r.flutter_speed - LINEAR_FLUTTER) < SWEEP_TOLERANCE
    assert abs(r.divergence_speed - LINEAR_DIVERGENCE) < SWEEP_TOLERANCE
    # The frequency is interpolated at the refined speed: within the frequency change over
    # 0.01 m/s (d omega / dU is about -0.3 rad/s per m/s near flutter).
    assert abs(r.flutter_frequency - LINEAR_FLUTTER_FREQUENCY) < 0.01
    assert r.speeds.shape == (21,)
    assert r.eigenvalues.shape == (21, 6)
    assert r.eigenvalues.dtype == np.complex128
    assert r.failures == [] and r.unresolved is None
    # The tracked root that crosses: stable at 32 m/s, unstable at 33 m/s.
    onset = [c for c in r.crossings if c["kind"] == "flutter" and c["onset"]][0]
    growth = r.eigenvalues[:, onset["mode"] - 1].real
    assert growth[r.speeds == 32.0][0] < 0 < growth[r.speeds == 33.0][0]


def test_table_2_frequencies():
    m = flexwing.modes(count=4)
    # Paper Table 2, present analysis (8 elements): 2.247, 14.606, 31.146 (torsion), 31.739.
    np.testing.assert_allclose(m.frequencies, [2.247, 14.606, 31.146, 31.739], atol=1e-3)
    assert m.kinds == ["flatwise", "flatwise", "torsion", "edgewise"]
    assert m.shapes.shape == (4, 9, 6)
    # Clamped root, shapes normalised to a largest entry of 1.
    assert np.all(m.shapes[:, 0, :] == 0)
    np.testing.assert_allclose(np.abs(m.shapes).max(axis=(1, 2)), 1.0, rtol=1e-12)


def test_small_tip_load_gives_the_cantilever_deflection():
    """u3 = P L^3 / (3 EI2) for a small tip load (the corrected element is exact at the nodes
    for a tip-loaded cantilever); the root reaction balances the load."""
    p, length, ei2 = 0.01, 16.0, 2.0e4
    deck = flexwing.models.patil_wing(
        set={"point_loads[0].point": "tip", "point_loads[0].force": [0.0, 0.0, p]}
    )
    s = flexwing.static(deck)
    tip = s.points["tip"]
    assert abs(tip[2] - p * length**3 / (3 * ei2)) < 1e-6 * p * length**3 / (3 * ei2)
    assert s.displacements.shape == (9, 3)
    np.testing.assert_allclose(s.displacements[-1], tip, rtol=0, atol=0)
    reaction = s.to_dict()["reactions"][0]["force"]
    np.testing.assert_allclose(reaction, [0, 0, -p], atol=1e-12)
    np.testing.assert_allclose(s.deformed_nodes, s.node_positions + s.displacements, atol=1e-14)


# ---------------------------------------------------------------------------------------------
# One schema, the same numbers as the command line


def test_flutter_to_dict_is_the_cli_json(cli):
    r = flexwing.flutter(speeds=(20, 40, 1), linear=True)
    code, data, err = cli("flutter", "--linear", "--speeds", "20:40:1")
    assert code == 0, err
    assert r.to_dict() == data


def test_nonlinear_flutter_with_alpha_is_the_cli_json(cli):
    deck = flexwing.models.patil_wing(set={"gravity.enabled": True})
    r = flexwing.flutter(deck, speeds=(20, 30, 2), alpha=2.0)
    code, data, err = cli("flutter", "--set", "gravity.enabled=true", "--alpha", "2",
                          "--speeds", "20:30:2")
    assert code == 0, err
    assert r.to_dict() == data
    assert r.flutter_speed is not None


def test_static_to_dict_is_the_cli_json(cli):
    deck = flexwing.models.patil_wing(set={"gravity.enabled": True, "wing.elements": 12})
    r = flexwing.static(deck)
    code, data, err = cli("static", "--set", "gravity.enabled=true", "--set", "wing.elements=12")
    assert code == 0, err
    assert r.to_dict() == data


def test_modes_to_dict_is_the_cli_json(cli, tmp_path):
    path = tmp_path / "wing.toml"
    path.write_text(flexwing.models.patil_wing().text)
    r = flexwing.modes(flexwing.Deck.load(path, set=["flight.speed=30"]), count=5, aero=True)
    code, data, err = cli("modes", str(path), "--set", "flight.speed=30", "--count", "5", "--aero")
    assert code == 0, err
    assert r.to_dict() == data
    np.testing.assert_array_equal(
        r.eigenvalues, [complex(*m["eigenvalue"]) for m in data["modes"]]
    )


# ---------------------------------------------------------------------------------------------
# Decks and their errors


def test_dict_deck_equals_toml_deck():
    import json

    text = flexwing.models.patil_wing().text
    # The same deck as a dict (via the TOML of the built-in deck, read by Python's tomllib).
    tomllib = pytest.importorskip("tomllib")
    data = tomllib.loads(text)
    a = flexwing.modes(flexwing.Deck.from_dict(data), count=3)
    b = flexwing.modes(flexwing.models.patil_wing(), count=3)
    np.testing.assert_array_equal(a.eigenvalues, b.eigenvalues)
    assert json.dumps(a.to_dict()["modes"]) == json.dumps(b.to_dict()["modes"])


def test_wrong_field_in_a_dict_is_the_cli_error(tmp_path, cli):
    """A dict with a wrong field raises the error the command line prints for the same deck."""
    tomllib = pytest.importorskip("tomllib")
    data = tomllib.loads(flexwing.models.patil_wing().text)
    data["members"]["wing"]["section"]["GX"] = 1.0
    path = tmp_path / "bad.toml"
    with pytest.raises(flexwing.DeckError) as e:
        flexwing.Deck.from_dict(data, name=str(path))
    assert e.value.file == str(path)
    assert e.value.field == "members.wing.section.GX"
    assert "unknown field `GX`" in e.value.message
    path.write_text(flexwing._native.toml_from_json(__import__("json").dumps(data), str(path)))
    code, _, err = cli("static", str(path))
    assert code != 0
    assert err.strip() == f"error: {e.value}"


def test_bad_override_and_bad_file_are_deck_errors():
    with pytest.raises(flexwing.DeckError) as e:
        flexwing.models.patil_wing(set={"wing.section.GJ": -1.0})
    assert e.value.field == "members.wing.section.GJ"
    assert str(e.value).startswith("models/patil-wing.toml: members.wing.section.GJ: ")
    with pytest.raises(flexwing.DeckError) as e:
        flexwing.Deck.load("/nonexistent/deck.toml")
    assert e.value.file == "/nonexistent/deck.toml" and e.value.field == ""
    with pytest.raises(flexwing.DeckError) as e:
        flexwing.Deck.from_toml("title = ", name="x.toml")
    assert e.value.field == "" and "line 1" in e.value.message
    with pytest.raises(TypeError):
        flexwing.models.patil_wing(set={"wing.section.GJ": float("nan")})


def test_refusals_and_solver_failures_are_exceptions():
    with pytest.raises(flexwing.AnalysisRefused):
        flexwing.modes(count=1000)
    with pytest.raises(flexwing.AnalysisRefused):
        flexwing.flutter(speeds=(40, 20, 1))
    with pytest.raises(flexwing.AnalysisRefused, match="flies free"):
        flexwing.static(flexwing.models.patil_aircraft())
    # A load far past what Newton can reach in one step with one iteration: not converged is
    # an error, never a result.
    deck = flexwing.models.patil_wing(
        set={
            "point_loads[0].point": "tip",
            "point_loads[0].force": [0.0, 0.0, 2000.0],
            "solver.max_iterations": 1,
            "solver.load_steps": 1,
            "solver.max_step_halvings": 0,
        }
    )
    with pytest.raises(flexwing.SolveError, match="static solution failed"):
        flexwing.static(deck)


def test_deck_number_and_with_set():
    deck = flexwing.models.patil_wing()
    assert deck.number("wing.section.GJ") == 1.0e4  # Table 1
    stiffer = deck.with_set({"wing.section.GJ": 2.0e4})
    assert stiffer.number("wing.section.GJ") == 2.0e4
    assert deck.number("wing.section.GJ") == 1.0e4


# ---------------------------------------------------------------------------------------------
# Pickling, processes, threads


def test_decks_results_and_errors_pickle():
    deck = flexwing.models.patil_wing(set={"wing.elements": 10})
    assert pickle.loads(pickle.dumps(deck)) == deck
    r = flexwing.modes(deck, count=3)
    r2 = pickle.loads(pickle.dumps(r))
    assert r2.to_dict() == r.to_dict()
    np.testing.assert_array_equal(r2.shapes, r.shapes)
    e = flexwing.DeckError("a.toml", "x.y", "bad")
    e2 = pickle.loads(pickle.dumps(e))
    assert (e2.file, e2.field, e2.message) == ("a.toml", "x.y", "bad")


def _flutter_speed(deck):
    return flexwing.flutter(deck, speeds=(25, 40, 1), linear=True).flutter_speed


def test_decks_travel_to_worker_processes():
    decks = [flexwing.models.patil_wing(set={"wing.section.GJ": gj}) for gj in (1.0e4, 1.5e4)]
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        remote = list(pool.map(_flutter_speed, decks))
    assert remote == [_flutter_speed(d) for d in decks]
    assert abs(remote[0] - LINEAR_FLUTTER) < SWEEP_TOLERANCE
    assert remote[1] > remote[0]  # a stiffer wing in torsion flutters later


def test_the_gil_is_released_during_a_solve():
    """While a sweep runs in one thread, the main thread keeps running Python."""
    done = threading.Event()
    result = {}

    def work():
        result["r"] = flexwing.flutter(speeds=(20, 45, 0.5), linear=False)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
    t.join()
    assert result["r"].flutter_speed is not None
    # A sweep takes hundreds of milliseconds; a held GIL would leave the loop a handful of
    # ticks (the switch interval is 5 ms), a released one runs it ~10^5-10^6 times.
    assert ticks > 10_000, ticks


# ---------------------------------------------------------------------------------------------
# The free-flying aircraft


def test_rigid_aircraft_flight_modes_are_table_4(cli):
    """Phugoid and short period of the stiffened (x1e4) Patil aircraft at 25 m/s: flexwing's
    Table 4 row (reproduce, REPORT.md: 0.2988 / 0.0930 and 5.2622 / 0.7446; the paper: 0.32 /
    0.0702 and 5.47 / 0.91), and the same JSON as the command line."""
    deck = flexwing.models.patil_aircraft(set={"structure.stiffness_factor": 1e4})
    r = flexwing.flight_modes(deck)
    phugoid, short = r.root("phugoid"), r.root("short_period")
    assert abs(abs(phugoid) - 0.2988) < 5e-5 and abs(-phugoid.real / abs(phugoid) - 0.0930) < 5e-5
    assert abs(abs(short) - 5.2622) < 5e-5 and abs(-short.real / abs(short) - 0.7446) < 5e-5
    assert r.failures == []
    code, data, err = cli("flight-modes", "--set", "structure.stiffness_factor=1e4")
    assert code == 0, err
    assert r.to_dict() == data
    np.testing.assert_array_equal(
        r.eigenvalues[0], [complex(m["eigenvalue"]["re"], m["eigenvalue"]["im"]) for m in data["modes"]]
    )
    # The eigenvectors come with the roots, one row per root: the phugoid is longitudinal, so
    # while the aircraft moves fore and aft (u^2, a2 forward) no node moves sideways (u^1, a1
    # spanwise); measured 2e-10 of the fore-and-aft motion.
    names = r.unknown_names
    assert r.vectors[0].shape == (len(r.modes[0]), len(names))
    v = r.vector("phugoid")

    def largest(suffix):
        return max(abs(v[i]) for i, n in enumerate(names) if n.startswith("node") and n.endswith(suffix))

    assert largest("u^1") < 1e-8 * largest("u^2")


def test_trim_sweep_is_the_cli_json(cli):
    r = flexwing.trim(speeds=(24, 26, 1))
    code, data, err = cli("trim", "--speeds", "24:26:1")
    assert code == 0, err
    assert r.to_dict() == data
    np.testing.assert_array_equal(r.speeds, [24.0, 25.0, 26.0])
    # Less angle of attack at a higher speed (Fig. 10).
    assert np.all(np.diff(r.root_aoa_deg) < 0)
    # Level flight: the trimmed lift carries the weight, so the root AoA is positive.
    assert np.all(r.root_aoa_deg > 0)


def test_flight_modes_over_speeds_is_the_cli_json(cli):
    r = flexwing.flight_modes(speeds=[24.0, 26.0], count=30)
    code, data, err = cli("flight-modes", "--speeds", "24:26:2", "--count", "30")
    assert code == 0, err
    assert r.to_dict() == data
    assert len(r.eigenvalues) == 2 and len(r.modes) == 2


def test_a_clamped_wing_is_not_an_aircraft():
    with pytest.raises(flexwing.AnalysisRefused, match="no \\[trim\\]"):
        flexwing.trim(flexwing.models.patil_wing())


def test_direct_flutter_point_and_its_sensitivity(cli):
    """The direct solve gives docs/theory-notes.md's linear flutter point to round-off, the
    adjoint dU/dGJ equals a central difference of two direct solves, and the report is the
    CLI's `flutter --direct --sensitivities` JSON."""
    r = flexwing.flutter(speeds=(20, 40, 1), linear=True, sensitivities=["wing.section.GJ"])
    onset = [d for d in r.direct if d["boundary"] == "flutter onset"][0]
    assert abs(onset["point"]["speed"] - LINEAR_FLUTTER) < 1e-8
    assert abs(onset["point"]["frequency"] - LINEAR_FLUTTER_FREQUENCY) < 1e-8
    code, data, err = cli("flutter", "--linear", "--speeds", "20:40:1",
                          "--sensitivities", "wing.section.GJ")
    assert code == 0, err
    assert r.to_dict() == data
    (s,) = onset["sensitivities"]
    assert s["parameter"] == "wing.section.GJ" and s["value"] == 1.0e4

    def speed_at(gj):
        deck = flexwing.models.patil_wing(set={"wing.section.GJ": gj})
        d = flexwing.flutter(deck, speeds=(20, 40, 1), linear=True, direct=True).direct
        return [x for x in d if x["boundary"] == "flutter onset"][0]["point"]["speed"]

    h = 10.0  # 1e-3 of GJ: the central difference's truncation is O(h^2), ~1e-7 relative
    fd = (speed_at(1.0e4 + h) - speed_at(1.0e4 - h)) / (2 * h)
    assert abs(s["d_speed"] - fd) < 1e-5 * abs(fd)


# ---------------------------------------------------------------------------------------------
# Time marching


def _csv(path):
    lines = path.read_text().splitlines()
    return lines[0].split(","), np.array([[float(v) for v in line.split(",")] for line in lines[1:]])


def test_simulate_is_the_cli_march(cli, tmp_path):
    # The same release (mode 3 of the Patil wing at 20 m/s, 10 ms steps, watching elements 2
    # and 7, a shape every 20 steps) from Python and from the command line: the same report and,
    # state by state, the same numbers as the CLI's history.csv, watched.csv and frames.
    r = flexwing.simulate(speed=20, mode=3, dt=0.01, steps=100, watch=[2, 7], frames=20)
    code, data, err = cli(
        "simulate", "--speed", "20", "--mode", "3", "--dt", "0.01", "--steps", "100",
        "--watch", "2,7", "--frames", "20",
    )
    assert code == 0, err
    assert r.to_dict() == data
    out = tmp_path / "out"
    header, history = _csv(out / "history.csv")
    assert header == list(r.history_columns)
    assert r.history.shape == (101, 10)
    np.testing.assert_array_equal(r.history, history)
    header, watched = _csv(out / "watched.csv")
    assert header[1:6] == [f"e2_{c}" for c in r.watched_columns]
    np.testing.assert_array_equal(r.watched.reshape(101, 10), watched[:, 1:])
    np.testing.assert_array_equal(r.time, watched[:, 0])
    _, index = _csv(out / "frames" / "index.csv")
    np.testing.assert_array_equal(r.frame_times, index[:, 1])
    _, frame = _csv(out / "frames" / "frame_000003.csv")
    np.testing.assert_array_equal(r.frames[3], frame[:, 1:])
    assert r.failure is None


def test_simulate_restarts_where_it_ended():
    # 20 steps continued for 20 more from the first run's end state reach the 40-step march's
    # end, to the Newton tolerance (the continuation starts without the step Jacobian the
    # straight run kept, so the last digits differ: crates/flexwing-cli/tests/cli.rs,
    # simulate_restarts_from_a_saved_state_and_marches_with_adaptive_steps, measures 1e-9).
    straight = flexwing.simulate(speed=20, dt=0.01, steps=40)
    first = flexwing.simulate(speed=20, dt=0.01, steps=20)
    np.testing.assert_array_equal(first.history, straight.history[:21])
    second = flexwing.simulate(speed=20, dt=0.01, steps=20, restart=first)
    assert abs(second.to_dict()["end_time_s"] - 0.4) < 1e-9
    np.testing.assert_allclose(second.history[-1], straight.history[-1], rtol=1e-7, atol=1e-12)
    again = flexwing.simulate(speed=20, dt=0.01, steps=20, restart=first.end_state)
    np.testing.assert_array_equal(again.history, second.history)


def test_simulate_gust_peaks():
    # A 1 m/s 1-cos gust of gradient length 10 m at 25 m/s and 2 deg, 5 ms steps for 3 s: the
    # peaks of the library's gust test (crates/flexwing/tests/gust.rs, also checked by the
    # CLI test simulate_flies_the_wing_through_a_gust): tip up 0.50394 m, root bending-moment
    # change 158.746 N m.
    r = flexwing.simulate(speed=25, alpha=2, gust=(1, 10), time=3, dt=0.005)
    assert abs(np.abs(r.tip_du3).max() - 0.50394) < 1e-4
    assert abs(np.abs(r.root_bending_moment).max() - 158.746) < 0.01


def test_simulate_bad_arguments_name_the_keyword(cli):
    with pytest.raises(flexwing.AnalysisRefused, match="^dt: the time step dt must be positive"):
        flexwing.simulate(dt=0)
    with pytest.raises(flexwing.AnalysisRefused, match="^scheme: expected alpha"):
        flexwing.simulate(scheme="rk4")
    with pytest.raises(flexwing.AnalysisRefused, match="^watch: element 8 does not exist"):
        flexwing.simulate(steps=2, watch=[8])
    with pytest.raises(flexwing.AnalysisRefused, match="^flight_mode: only for a free-flying"):
        flexwing.simulate(steps=2, flight_mode="phugoid")
    with pytest.raises(flexwing.AnalysisRefused, match="^restart: not a march state"):
        flexwing.simulate(steps=2, restart="{}")
    with pytest.raises(flexwing.AnalysisRefused, match="^gust: "):
        flexwing.simulate(steps=2, gust=(1, 1e9))
    # The command line says the same about its option.
    code, _, err = cli("simulate", "--dt", "0")
    assert code != 0 and "--dt: the time step dt must be positive" in err


def test_a_failed_step_is_an_error_carrying_the_march_so_far(cli):
    # Two Newton iterations per step cannot follow a 20 m/s gust of gradient length 2 m in
    # 20 ms steps: step 6 fails. No result is returned as if the march had ended; the error
    # carries the states before the failure, the same as the command line's.
    deck = flexwing.models.patil_wing(set={"solver.max_iterations": 2})
    with pytest.raises(flexwing.SolveError, match="did not converge") as caught:
        flexwing.simulate(deck, gust=(20, 2), dt=0.02, steps=30)
    partial = caught.value.result
    report = partial.to_dict()
    assert report["failure"] is not None
    assert partial.history.shape[0] == report["steps_done"] + 1
    code, data, err = cli(
        "simulate", "--set", "solver.max_iterations=2", "--gust", "20,2", "--dt", "0.02",
        "--steps", "30",
    )
    assert code == 1
    assert data == report
    assert str(caught.value) in err


def test_simulate_flies_the_free_aircraft_from_its_trim(cli, tmp_path):
    # Released along the phugoid of the trimmed stiffened aircraft (Im s = 0.2975 rad/s, as the
    # CLI test simulate_marches_the_free_aircraft_from_its_trim), ten steps: the same march as
    # the command line's.
    deck = flexwing.models.patil_aircraft(set={"structure.stiffness_factor": 1e4})
    r = flexwing.simulate(deck, dt=0.05, steps=10, amplitude=0.1)
    report = r.to_dict()
    assert report["mode"]["flight_mode"] == "phugoid"
    assert abs(report["mode"]["eigenvalue"][1] - 0.2975) < 1e-3
    code, data, err = cli(
        "simulate", str(ROOT / "models" / "patil-aircraft.toml"), "--set",
        "structure.stiffness_factor=1e4", "--dt", "0.05", "--steps", "10", "--amplitude", "0.1",
    )
    assert code == 0, err
    assert data == report
    _, history = _csv(tmp_path / "out" / "history.csv")
    np.testing.assert_array_equal(r.history, history)


def test_pazy_wing_modes_are_the_um_nast_beam_values(cli):
    # The shipped Pazy wing with its skin, undeformed, in vacuo: within 1 % of the UM/NAST beam
    # model built from the same data (shared/data/pazy/README.md: 4.1906, 28.493, 41.879,
    # 83.065, 105.89 Hz; crates/flexwing/tests/pazy.rs checks the same in Rust), and the same
    # report as `flexwing modes models/pazy-wing.toml`.
    r = flexwing.modes(flexwing.models.pazy_wing(), count=5)
    um_nast = [4.1906, 28.493, 41.879, 83.065, 105.89]
    np.testing.assert_allclose(r.frequencies_hz, um_nast, rtol=0.01)
    path = str(ROOT / "models" / "pazy-wing.toml")
    from_file = flexwing.modes(flexwing.Deck.load(path), count=5)
    np.testing.assert_array_equal(from_file.eigenvalues, r.eigenvalues)
    code, data, err = cli("modes", path, "--count", "5")
    assert code == 0, err
    assert from_file.to_dict() == data
