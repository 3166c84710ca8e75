//! End-to-end checks of the `flexwing` binary: exit codes, error messages, JSON output.

use std::process::Command;

fn flexwing(args: &[&str], dir: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_flexwing"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run flexwing")
}

/// Run flexwing, require success, and parse its JSON output.
fn flexwing_json(args: &[&str], dir: &std::path::Path) -> serde_json::Value {
    let out = flexwing(args, dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The built-in wing with a dead tip load appended.
fn wing_with_tip_load(dir: &std::path::Path, force: &str, follower: bool) -> String {
    let text = format!(
        "{}\n[[point_loads]]\npoint = \"tip\"\nforce = {force}\nfollower = {follower}\n",
        flexwing::deck::PATIL_WING
    );
    std::fs::write(dir.join("tip.toml"), text).unwrap();
    "tip.toml".into()
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("flexwing-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn static_json_on_the_builtin_wing_with_a_tip_load() {
    let dir = temp_dir("static");
    // 40 N tip load on the 8-element wing, no gravity: u3 = 2.653 m (this code's Fig. 4 sweep;
    // linear theory P L^3/3EI = 2.73 m is an upper bound, the nonlinear tip shortens and lifts less).
    let deck = wing_with_tip_load(&dir, "[0.0, 0.0, 40.0]", false);
    let v = flexwing_json(&["static", &deck, "--json"], &dir);
    assert_eq!(v["converged"], true);
    let tip = v["points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["point"] == "tip")
        .unwrap();
    let u3 = tip["displacement"][2].as_f64().unwrap();
    assert!(u3 > 2.4 && u3 < 2.73, "u3 = {u3}");
    // Root reaction balances the load.
    let fz = v["reactions"][0]["force"][2].as_f64().unwrap();
    assert!((fz + 40.0).abs() < 1e-8);
    assert!(dir.join("out/static/nodes.csv").exists() && dir.join("out/static/shape.png").exists());
}

#[test]
fn modes_json_reports_the_first_flatwise_frequency() {
    let dir = temp_dir("modes");
    let v = flexwing_json(&["modes", "--json", "--count", "5"], &dir);
    // Paper Table 2: 2.247 rad/s (8 elements).
    let f1 = v["modes"][0]["frequency_rad_s"].as_f64().unwrap();
    assert!((f1 - 2.247).abs() < 5e-4, "{f1}");
    assert_eq!(v["modes"][0]["kind"], "flatwise");
}

#[test]
fn broken_deck_gives_an_error_naming_file_and_field() {
    let dir = temp_dir("broken");
    let text = flexwing::deck::PATIL_WING.replace("GJ = 1.0e4", "GJ = -1.0e4");
    assert_ne!(
        text,
        flexwing::deck::PATIL_WING,
        "the test must actually break the deck"
    );
    std::fs::write(dir.join("bad.toml"), text).unwrap();
    let out = flexwing(&["static", "bad.toml"], &dir);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("members.wing.section.GJ"),
        "{err}"
    );
}

#[test]
fn failed_newton_solve_exits_with_an_error_and_no_result() {
    let dir = temp_dir("newton");
    let deck = wing_with_tip_load(&dir, "[0.0, 0.0, 1e9]", true);
    let out = flexwing(
        &[
            "static",
            &deck,
            "--json",
            "--set",
            "solver.max_iterations=10",
            "--set",
            "solver.max_step_halvings=1",
        ],
        &dir,
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty(), "no result may be printed");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("did not converge"), "{err}");
}

#[test]
fn linear_flutter_json_reports_table3_boundaries() {
    let dir = temp_dir("flutter");
    let v = flexwing_json(
        &[
            "flutter", "--linear", "--json", "--speeds", "25:40:1", "--modes", "4",
        ],
        &dir,
    );
    let cross = v["crossings"].as_array().unwrap();
    // Paper Table 3: flutter 32.21 m/s, divergence 37.29 m/s (8 elements).
    let flutter = cross.iter().find(|c| c["kind"] == "flutter").unwrap();
    assert!((flutter["speed_m_s"].as_f64().unwrap() - 32.21).abs() < 0.16);
    let div = cross.iter().find(|c| c["kind"] == "divergence").unwrap();
    assert!((div["speed_m_s"].as_f64().unwrap() - 37.29).abs() < 0.19);
    assert!(dir.join("out/flutter/vg.csv").exists() && dir.join("out/flutter/vg.png").exists());
}

#[test]
fn direct_flutter_points_and_sensitivities() {
    // The linear boundaries solved directly (the sweep's brackets of 1 m/s) agree with the
    // library's refined sweep, 32.19246637 m/s and 37.27369991 m/s (tests/flutter_point.rs
    // checks those against a sweep refined to 1e-7 m/s and paper Table 3), and the GJ
    // sensitivity is the adjoint value checked there against differences of flutter speeds.
    let dir = temp_dir("direct");
    let v = flexwing_json(
        &[
            "flutter",
            "--linear",
            "--json",
            "--speeds",
            "25:40:1",
            "--modes",
            "4",
            "--sensitivities",
            "wing.section.GJ,wing.section.psi",
        ],
        &dir,
    );
    let direct = v["direct"].as_array().unwrap();
    let flutter = direct
        .iter()
        .find(|d| d["boundary"] == "flutter onset")
        .unwrap();
    let u = flutter["point"]["speed"].as_f64().unwrap();
    assert!((u - 32.192466371).abs() < 1e-6, "{u}");
    let div = direct
        .iter()
        .find(|d| d["boundary"] == "divergence onset")
        .unwrap();
    let u = div["point"]["speed"].as_f64().unwrap();
    assert!((u - 37.273699909).abs() < 1e-6, "{u}");
    let gj = &flutter["sensitivities"][0];
    assert_eq!(gj["parameter"], "wing.section.GJ");
    let d = gj["d_speed"].as_f64().unwrap();
    assert!((d - 1.642648836e-3).abs() < 1e-11, "{d}");
    // psi = 0 in the deck: a parameter the deck sets to zero gets an absolute step.
    assert!(flutter["sensitivities"][1]["d_speed"].as_f64().is_some());
    let csv = std::fs::read_to_string(dir.join("out/flutter/sensitivities.csv")).unwrap();
    assert!(csv.contains("wing.section.GJ"), "{csv}");
    // A path that is not a number is an error naming it.
    let out = flexwing(
        &[
            "flutter",
            "--linear",
            "--speeds",
            "25:40:1",
            "--sensitivities",
            "wing.section.EA",
        ],
        &dir,
    );
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("wing.section.EA") && err.contains("not a number"),
        "{err}"
    );
}

#[test]
fn flutter_boundary_in_a_stiffness_follows_the_adjoint_slope() {
    // The linear flutter boundary against the torsional stiffness GJ, 9000-11000 N m² about the
    // deck's 10000: at 10000 it is the linear flutter point 32.192466371 m/s
    // (tests/flutter_point.rs: a sweep refined to 1e-7 m/s, paper Table 3 32.21 m/s), and its
    // central slope is the adjoint dU/dGJ = 1.642648836e-3 m/s per N m² (checked there against
    // differences of converged flutter speeds) up to the curvature of U(GJ) over ±1000.
    let dir = temp_dir("boundary");
    let v = flexwing_json(
        &[
            "flutter-boundary",
            "--linear",
            "--json",
            "--param",
            "wing.section.GJ",
            "--range",
            "9000:11000",
            "--speeds",
            "25:40:1",
            "--samples",
            "3",
        ],
        &dir,
    );
    let low = |i: usize| v["samples"][i]["lowest_onset"]["speed"].as_f64().unwrap();
    assert!((low(1) - 32.192466371).abs() < 1e-6, "{}", low(1));
    let slope = (low(2) - low(0)) / 2000.0;
    assert!(
        (slope - 1.642648836e-3).abs() < 0.01 * 1.642648836e-3,
        "{slope}"
    );
    // Divergence of the straight unswept wing is torsional: its dynamic pressure is
    // proportional to GJ (closed form of strip-theory torsional divergence, e.g. Bisplinghoff,
    // Ashley & Halfman, Aeroelasticity, 1955, ch. 8), so U_D(GJ) = U_D(10000) sqrt(GJ / 10000)
    // exactly (the linear U_D(10000) = 37.27369991 m/s, paper Table 3 37.29).
    let divergence = |i: usize| {
        v["samples"][i]["boundaries"]
            .as_array()
            .unwrap()
            .iter()
            .find(|b| b["kind"] == "Divergence")
            .unwrap()["speed"]
            .as_f64()
            .unwrap()
    };
    for (i, gj) in [(0, 9000.0f64), (2, 11000.0)] {
        let exact = divergence(1) * (gj / 10000.0).sqrt();
        assert!(
            (divergence(i) - exact).abs() < 1e-9 * exact,
            "{gj}: {} against {exact}",
            divergence(i)
        );
    }
    let curves = v["curves"]["curves"].as_array().unwrap();
    assert!(curves.iter().any(|c| c["kind"] == "Flutter"));
    for f in ["curves.csv", "folds.csv", "samples.csv", "boundary.png"] {
        assert!(dir.join("out/flutter-boundary").join(f).exists(), "{f}");
    }
    // A parameter that is not a number of the deck is an error naming it.
    let out = flexwing(
        &[
            "flutter-boundary",
            "--linear",
            "--param",
            "wing.section.EA",
            "--range",
            "1:2",
        ],
        &dir,
    );
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("wing.section.EA"), "{err}");
    // A reversed range is refused before any work.
    let out = flexwing(
        &[
            "flutter-boundary",
            "--param",
            "wing.section.GJ",
            "--range",
            "2:1",
        ],
        &dir,
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--range"));
}

#[test]
fn sensitivity_to_the_root_angle_set_by_alpha() {
    // --alpha 2 used to be applied after the parameter's perturbation, which it overwrote: the
    // sensitivity to flight.root_aoa_deg came out as 0 at a value of 0. It is dU/dα =
    // -2.760167 m/s per degree at 2 deg with gravity (the adjoint; tests/flutter_boundary.rs
    // checks the adjoint against the slope of the boundary curve to 1e-5, and the Fig. 2
    // sweeps give (U(2.25) - U(1.75)) / 0.5 = -2.770, a secant over 0.5 deg).
    let dir = temp_dir("alpha-sensitivity");
    let v = flexwing_json(
        &[
            "flutter",
            "--alpha",
            "2",
            "--set",
            "gravity.enabled=true",
            "--set",
            "solver.load_steps=10",
            "--speeds",
            "20:32:0.5",
            "--modes",
            "5",
            "--json",
            "--sensitivities",
            "flight.root_aoa_deg",
        ],
        &dir,
    );
    let onset = v["direct"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["boundary"] == "flutter onset")
        .unwrap();
    let s = &onset["sensitivities"][0];
    assert_eq!(s["value"].as_f64(), Some(2.0), "{s}");
    let d = s["d_speed"].as_f64().unwrap();
    assert!((d + 2.760167).abs() < 1e-5 * 2.760167, "{d}");
}

#[test]
fn bad_speed_range_is_a_clear_error() {
    let dir = temp_dir("speeds");
    let out = flexwing(&["flutter", "--speeds", "0:10:1"], &dir);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--speeds"));
}

#[test]
fn simulate_writes_a_decaying_history_and_rejects_a_bad_step() {
    let dir = temp_dir("simulate");
    // 20 m/s, undeformed wing: the torsion-like aeroelastic mode (mode 3, Re s = -0.93 1/s,
    // theory.md §11.3) decays; 100 steps of 10 ms, amplitude ratio exp(-0.93) ~ 0.39 per second.
    let v = flexwing_json(
        &[
            "simulate", "--speed", "20", "--mode", "3", "--dt", "0.01", "--steps", "100", "--json",
        ],
        &dir,
    );
    assert_eq!(v["steps_done"], 100);
    assert!(v["failure"].is_null());
    let s = v["mode"]["eigenvalue"][0].as_f64().unwrap();
    assert!((s + 0.927).abs() < 0.01, "{s}");
    // From the first tenth (0-0.1 s) to the last (0.9-1 s) the amplitude falls by about
    // exp(-0.93 * 0.9) = 0.43.
    let first = v["peak_u3_or_theta1_first_tenth"].as_f64().unwrap();
    let last = v["peak_u3_or_theta1_last_tenth"].as_f64().unwrap();
    assert!(last < 0.6 * first && last > 0.3 * first, "{first} {last}");
    let csv = std::fs::read_to_string(dir.join("out/simulate/history.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 101);
    let bad = flexwing(&["simulate", "--dt", "0", "--steps", "3"], &dir);
    assert_eq!(bad.status.code(), Some(1));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("dt must be positive"), "{err}");
}

#[test]
fn simulate_restarts_from_a_saved_state_and_marches_with_adaptive_steps() {
    // 20 steps saved and continued for 20 more end where 40 straight steps end (the march state
    // carries the scheme's history), and an adaptive march of the same 0.4 s agrees with them
    // to its tolerance (mode 1 at 20 m/s, 1 cm release; du3 at 0.4 s is 3.3e-4 m, the two differ
    // by 0.2 %). (A 1 cm release along the torsion mode, mode 3, still defeats the adaptive
    // control at tol 1e-6 and below: issue 10 note.)
    let dir = temp_dir("restart");
    let run = |extra: &[&str], out: &str| {
        let mut args = vec![
            "simulate", "--speed", "20", "--dt", "0.01", "--json", "--out", out,
        ];
        args.extend_from_slice(extra);
        flexwing_json(&args, &dir)
    };
    let last_row = |out: &str| -> Vec<f64> {
        let csv = std::fs::read_to_string(dir.join(out).join("history.csv")).unwrap();
        let line = csv.lines().last().unwrap().to_string();
        line.split(',').map(|v| v.parse().unwrap()).collect()
    };
    run(&["--steps", "40"], "straight");
    run(&["--steps", "20", "--save-state", "state.json"], "first");
    let v = run(&["--steps", "20", "--restart", "state.json"], "second");
    assert!(
        (v["end_time_s"].as_f64().unwrap() - 0.4).abs() < 1e-9,
        "{v}"
    );
    // Equal to the Newton tolerance: a new process starts without the step Jacobian the
    // straight run kept from earlier steps (chord iterations), so the iterates differ in their
    // last digits (measured 1e-9 relative).
    for (a, b) in last_row("second").iter().zip(&last_row("straight")) {
        assert!((a - b).abs() <= 1e-7 * b.abs() + 1e-12, "{a} {b}");
    }
    let v = run(&["--time", "0.4", "--tol", "1e-7"], "adaptive");
    assert!(v["failure"].is_null(), "{v}");
    let (a, b) = (last_row("adaptive"), last_row("straight"));
    assert!((a[0] - 0.4).abs() < 1e-9, "{a:?}");
    // The fixed 10 ms steps and the adaptive ones differ by their time-step errors.
    assert!((a[3] - b[3]).abs() < 1e-2 * b[3].abs(), "{a:?} {b:?}");
    let bad = flexwing(&["simulate", "--restart", "missing.json"], &dir);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--restart: cannot read"));
    let bad = flexwing(&["simulate", "--tol", "0"], &dir);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--tol"));
}

#[test]
fn simulate_flies_the_wing_through_a_gust() {
    // A 1 m/s 1-cos gust of gradient length 10 m at 25 m/s and 2°: the library's gust test
    // (tests/gust.rs) measures the tip up by 0.504 m at its peak and a root bending moment change
    // of 158.7 N m with 5 ms steps; the CLI writes the same histories.
    let dir = temp_dir("gust");
    let v = flexwing_json(
        &[
            "simulate", "--speed", "25", "--alpha", "2", "--gust", "1,10", "--time", "3", "--dt",
            "0.005", "--json",
        ],
        &dir,
    );
    assert!(v["failure"].is_null(), "{v}");
    let csv = std::fs::read_to_string(dir.join("out/simulate/history.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (tip, root) = (column("tip_du3_m"), column("root_dm2_n_m"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let peak = |j: usize| rows.iter().fold(0.0_f64, |m, r| m.max(r[j].abs()));
    assert!((peak(tip) - 0.50394).abs() < 1e-4, "{}", peak(tip));
    assert!((peak(root) - 158.746).abs() < 0.01, "{}", peak(root));
    let bad = flexwing(&["simulate", "--gust", "1,1e9"], &dir);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("gradient length"));
    // Turbulence: the same seed twice gives the same history file; the von Kármán spectrum
    // gives another field, reproducible too.
    let run = |out: &str, spectrum: &str| {
        let v = flexwing_json(
            &[
                "simulate",
                "--speed",
                "25",
                "--turbulence",
                "0.5,533,9",
                "--turbulence-spectrum",
                spectrum,
                "--steps",
                "50",
                "--json",
                "--out",
                out,
            ],
            &dir,
        );
        assert!(v["failure"].is_null(), "{v}");
        std::fs::read_to_string(dir.join(out).join("history.csv")).unwrap()
    };
    let dryden = run("t1", "dryden");
    assert_eq!(dryden, run("t2", "dryden"));
    let von_karman = run("t3", "von-karman");
    assert_eq!(von_karman, run("t4", "von-karman"));
    assert_ne!(dryden, von_karman);
    let bad = flexwing(&["simulate", "--turbulence", "1,0"], &dir);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("scale length"));
}

#[test]
fn a_buckled_column_is_reported_unstable_with_its_euler_load() {
    // The shipped wing as a cantilever column: 300 N along -a1 at the tip, above the Euler load
    // pi^2 EI2 / (4 L^2) = pi^2 2e4 / (4 16^2) = 192.8 N (Timoshenko & Gere §2.1).
    let dir = temp_dir("buckled");
    let deck = wing_with_tip_load(&dir, "[-300.0, 0.0, 0.0]", false);
    let out = flexwing(&["static", &deck, "--json", "--out", "s"], &dir);
    assert!(
        !out.status.success(),
        "an unstable equilibrium must not exit 0"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let why = v["instability"].as_str().expect("instability reported");
    assert!(why.contains("UNSTABLE"), "{why}");
    // "near load factor 0.645": 0.645 * 300 N = 193.5 N, within 0.5 % of the Euler load.
    let lf: f64 = why
        .split("load factor ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .expect("a load factor in the message");
    let p_cr = std::f64::consts::PI.powi(2) * 2e4 / (4.0 * 16.0 * 16.0);
    assert!((lf * 300.0 - p_cr).abs() / p_cr < 5e-3, "{lf}");
    // modes about the deformed state list the unstable root first instead of dropping it.
    let m = flexwing_json(
        &[
            "modes",
            &deck,
            "--deformed",
            "--count",
            "3",
            "--json",
            "--out",
            "m",
        ],
        &dir,
    );
    assert_eq!(m["unstable_roots"], 1);
    assert!(m["modes"][0]["eigenvalue"][0].as_f64().unwrap() > 0.0);
    // A real root: its imaginary part is round-off.
    assert!(m["modes"][0]["frequency_rad_s"].as_f64().unwrap().abs() < 1e-9);
}

#[test]
fn a_sweep_whose_speeds_all_fail_exits_non_zero() {
    // Issue 8: `--speeds 20:100020:10000` used to print "no flutter or divergence" and exit 0.
    let dir = temp_dir("failed-sweep");
    let out = flexwing(
        &[
            "flutter",
            "--linear",
            "--speeds",
            "20:100020:10000",
            "--out",
            "f",
        ],
        &dir,
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("the stability answer is unknown"), "{err}");
    // Since the dense fallback of eigen_near the speeds no longer fail, but the sweep cannot
    // track the modes over 100 m/s steps: the text says the answer is unknown.
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("speeds FAILED") || text.contains("THE ANSWER IS UNKNOWN"),
        "{text}"
    );
}

#[test]
fn trim_and_flight_modes_of_the_built_in_aircraft() {
    let dir = temp_dir("aircraft");
    let t = flexwing_json(&["trim", "--json", "--speeds", "24:26:1"], &dir);
    let points = t["points"].as_array().unwrap();
    assert_eq!(points.len(), 3, "{t}");
    for p in points {
        for key in ["speed_m_s", "root_aoa_deg", "elevator_deg", "thrust_n"] {
            assert!(p[key].is_f64(), "{key}: {p}");
        }
        let tip = p["tip_displacement"].as_array().unwrap();
        assert_eq!(tip.len(), 3);
        // The symmetric aircraft: its lateral trim force is zero.
        let side = p["controls"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c[0] == "side_force")
            .unwrap();
        assert!(side[1].as_f64().unwrap().abs() < 1e-9, "{side}");
    }
    // The flexible aircraft needs less angle at higher speed (paper Fig. 10).
    let aoa: Vec<f64> = points
        .iter()
        .map(|p| p["root_aoa_deg"].as_f64().unwrap())
        .collect();
    assert!(aoa[0] > aoa[1] && aoa[1] > aoa[2], "{aoa:?}");
    let m = flexwing_json(&["flight-modes", "--json", "--count", "40"], &dir);
    let modes = m["modes"].as_array().unwrap();
    let names: Vec<&str> = modes.iter().map(|r| r["name"].as_str().unwrap()).collect();
    for want in ["neutral", "phugoid", "dutch_roll", "spiral"] {
        assert!(names.contains(&want), "{names:?}");
    }
    // Neutral roots are never reported as instabilities.
    for r in modes.iter().filter(|r| r["name"] == "neutral") {
        assert_eq!(r["damping_ratio"].as_f64().unwrap(), 0.0);
    }
    assert!(
        m["rigid_aircraft"]["four_by_four"]["phugoid"]["frequency_rad_s"].is_f64(),
        "{m}"
    );
    // A deck that is not a free aircraft is refused with a clear message.
    let out = flexwing(
        &[
            "trim",
            "--set",
            "supports.root=clamped",
            "--set",
            "trim.enabled=false",
        ],
        &dir,
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("[trim]"));
}

#[test]
fn the_wing_commands_send_a_free_aircraft_to_trim() {
    // static, modes and flutter solve a supported structure; on the free aircraft each says so
    // and names the commands that handle it, instead of failing on a singular Jacobian.
    let dir = temp_dir("free-wing-commands");
    let deck = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/patil-aircraft.toml"
    );
    for cmd in [
        vec!["static", deck],
        vec!["modes", deck],
        vec!["flutter", deck, "--speeds", "20:22:1"],
    ] {
        let out = flexwing(&cmd, &dir);
        assert!(!out.status.success(), "{cmd:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("flies free") && err.contains("flexwing trim"),
            "{cmd:?}: {err}"
        );
    }
}

#[test]
fn simulate_marches_the_free_aircraft_from_its_trim() {
    // Released along the phugoid of the trimmed stiff aircraft (|s| = 0.2988 rad/s, theory of the
    // free-flight tests in flexwing's tests/aircraft_time.rs), a few steps; --flight-mode on a
    // supported wing is refused.
    let dir = temp_dir("free-simulate");
    let deck = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/patil-aircraft.toml"
    );
    let out = flexwing_json(
        &[
            "simulate",
            deck,
            "--set",
            "structure.stiffness_factor=1e4",
            "--dt",
            "0.05",
            "--steps",
            "10",
            "--amplitude",
            "0.1",
            "--json",
        ],
        &dir,
    );
    assert_eq!(out["mode"]["flight_mode"], "phugoid", "{out}");
    let im = out["mode"]["eigenvalue"][1].as_f64().unwrap();
    assert!((im - 0.2975).abs() < 1e-3, "{out}");
    assert_eq!(out["steps_done"], 10);
    assert!(out["failure"].is_null());
    let bad = flexwing(
        &["simulate", "--flight-mode", "phugoid", "--steps", "2"],
        &dir,
    );
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("only for a free-flying aircraft"));
}

#[test]
fn lco_sweeps_speed_and_says_where_the_march_found_the_onset() {
    let dir = temp_dir("lco");
    // 31 and 33 m/s around the flutter speed (32.19 m/s), 4 s each: the release decays at 31
    // and grows at 33; the marched onset lies between, the eigen one is printed beside it.
    let v = flexwing_json(
        &[
            "lco",
            "--speeds",
            "31:33:2",
            "--max-time",
            "4",
            "--no-continue",
            "--json",
            "--out",
            "l",
        ],
        &dir,
    );
    let eigen = v["eigen_flutter_onset"].as_f64().unwrap();
    assert!((eigen - 32.19).abs() < 0.02, "{v}");
    let marched = v["marched_onset"]["speed"].as_f64().unwrap();
    assert!(marched > 31.0 && marched < 33.0, "{v}");
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    assert!(points[0]["linear_growth_rate"].as_f64().unwrap() < 0.0);
    assert!(points[1]["linear_growth_rate"].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(dir.join("l/lco.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(dir.join("l/lco.png").exists() && dir.join("l/lco.svg").exists());
    // One speed is a sweep of one point.
    let one = flexwing_json(
        &[
            "lco",
            "--speeds",
            "31",
            "--max-time",
            "1",
            "--json",
            "--out",
            "one",
        ],
        &dir,
    );
    assert_eq!(one["points"].as_array().unwrap().len(), 1, "{one}");
    // Bad settings are named.
    for (flag, value, word) in [
        ("--tol", "0", "--tol"),
        ("--dt", "0", "--dt"),
        ("--max-time", "0", "--max-time"),
        ("--speeds", "33:31:1", "--speeds"),
        ("--speeds", "0", "between"),
        ("--speeds", "fast", "neither"),
    ] {
        let out = flexwing(&["lco", flag, value, "--out", "bad"], &dir);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(word), "{flag}: {err}");
    }
}

#[test]
fn simulate_with_stall_adds_the_generic_table() {
    let dir = temp_dir("simulate-stall");
    // --stall on the built-in wing: below stall the generic table is the attached coefficient,
    // so the 2° release moves like the one without, up to the spline's ringing from the blend
    // at 12° (the first tenth's peaks agree to 7e-8, measured; the
    // last tenth's, a hundred times smaller after the decay, to 2e-4 of themselves).
    let run = |stall: bool| {
        let mut args = vec![
            "simulate", "--alpha", "2", "--steps", "40", "--dt", "0.01", "--json", "--out", "s",
        ];
        if stall {
            args.push("--stall");
        }
        flexwing_json(&args, &dir)
    };
    let (with, without) = (run(true), run(false));
    let peak = |v: &serde_json::Value| v["peak_u3_or_theta1_first_tenth"].as_f64().unwrap();
    assert!(
        (peak(&with) - peak(&without)).abs() < 1e-6 * peak(&without),
        "{with} {without}"
    );
    assert!(with["failure"].is_null());
}

#[test]
fn a_gust_table_in_the_deck_is_flown_and_a_bad_one_is_named() {
    let dir = temp_dir("deck-gust");
    // The [gust] table gives the same march as the same gust on the command line.
    let text = format!(
        "{}\n[gust]\namplitude = 1.0\ngradient_length = 10.0\nstart_time = 0.05\n",
        flexwing::deck::PATIL_WING
    );
    std::fs::write(dir.join("gust.toml"), &text).unwrap();
    let common = ["--steps", "60", "--dt", "0.01", "--json", "--out", "g"];
    let from_deck = flexwing_json(
        &[&["simulate", "gust.toml"][..], &common[..]].concat(),
        &dir,
    );
    let from_flag = flexwing_json(
        &[&["simulate", "--gust", "1,10,0.05"][..], &common[..]].concat(),
        &dir,
    );
    let peak = |v: &serde_json::Value| v["peak_u3_or_theta1_last_tenth"].as_f64().unwrap();
    assert_eq!(peak(&from_deck), peak(&from_flag));
    assert!(peak(&from_deck) > 1e-3, "{from_deck}");
    // A gust longer than anything sensible is an error naming its field.
    std::fs::write(
        dir.join("long.toml"),
        text.replace("gradient_length = 10.0", "gradient_length = 1e6"),
    )
    .unwrap();
    let out = flexwing(&["simulate", "long.toml", "--out", "bad"], &dir);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("gust.gradient_length"), "{err}");
    std::fs::write(
        dir.join("dir.toml"),
        format!("{text}direction = [0.0, 0.0, 0.0]\n"),
    )
    .unwrap();
    let out = flexwing(&["static", "dir.toml", "--out", "bad"], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("gust.direction"),
        "{err}"
    );
}

#[test]
fn simulate_writes_watched_elements_and_shape_frames() {
    let dir = temp_dir("simulate-frames");
    let out = flexwing(
        &[
            "simulate", "--steps", "100", "--frames", "25", "--watch", "0,7", "--out", "s",
        ],
        &dir,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The watched tip element starts at the release (1 cm, the default amplitude, is its
    // largest element-centre displacement) and its columns match history.csv's watched ones.
    let watched = std::fs::read_to_string(dir.join("s/watched.csv")).unwrap();
    let mut lines = watched.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 11);
    assert_eq!(header[8], "e7_du3_m");
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((first[8] - 0.01).abs() < 1e-12, "{first:?}");
    assert_eq!(watched.lines().count(), 102);
    let history = std::fs::read_to_string(dir.join("s/history.csv")).unwrap();
    let du3 = |text: &str, column: usize| -> Vec<String> {
        text.lines()
            .skip(1)
            .map(|l| l.split(',').nth(column).unwrap().to_string())
            .collect()
    };
    assert_eq!(du3(&watched, 8), du3(&history, 3));
    // Frames at steps 0, 25, 50, 75, 100: node positions of the 9 nodes; the root stays put.
    let index = std::fs::read_to_string(dir.join("s/frames/index.csv")).unwrap();
    assert_eq!(index.lines().count(), 6, "{index}");
    let frame = std::fs::read_to_string(dir.join("s/frames/frame_000004.csv")).unwrap();
    assert_eq!(frame.lines().count(), 10);
    assert!(
        frame.lines().nth(1).unwrap().starts_with("0,0,0,0"),
        "{frame}"
    );
    // A watched element that does not exist is named.
    let out = flexwing(&["simulate", "--watch", "8", "--out", "bad"], &dir);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--watch: element 8"));
}

#[test]
fn pitch_runs_a_section_of_a_member_through_stall_and_names_bad_input() {
    // The shipped wing's section, 10° ± 10° at k = 0.1 with the generic lift and moment stall:
    // dynamic stall raises the lift past the static peak (1.367 at 12.5°, generic curve) on
    // the upstroke; the march is periodic. Without stall the loop is the attached one.
    let dir = temp_dir("pitch");
    let v = flexwing_json(&["pitch", "--stall", "--json", "--out", "p"], &dir);
    assert_eq!(v["member"], "wing");
    assert_eq!(v["stall_channels"], serde_json::json!(["lift", "moment"]));
    assert!(
        v["cycle_change"].as_f64().unwrap() < 1e-6,
        "{}",
        v["cycle_change"]
    );
    let cl_max = v["cl_max"].as_f64().unwrap();
    assert!(
        cl_max > 1.367 && v["alpha_cl_max_deg"].as_f64().unwrap() > 12.5,
        "{cl_max}"
    );
    assert!(dir.join("p").join("pitch.csv").exists() && dir.join("p").join("pitch.png").exists());
    let attached = flexwing_json(&["pitch", "--json", "--out", "q"], &dir);
    assert_eq!(attached["stall_channels"], serde_json::json!([]));
    for (args, expected) in [
        (vec!["pitch", "--k", "0"], "--k"),
        (vec!["pitch", "--member", "fin"], "no member `fin`"),
        (vec!["pitch", "--mean", "80", "--amplitude", "20"], "±90°"),
        (vec!["pitch", "--cycles", "1"], "--cycles"),
    ] {
        let out = flexwing(&args, &dir);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expected), "{args:?}: {err}");
    }
}

/// The CLI's `--json` without its output folder.
fn json_without_folder(args: &[&str], dir: &std::path::Path) -> serde_json::Value {
    let mut v = flexwing_json(args, dir);
    v.as_object_mut().unwrap().remove("output_folder");
    v
}

/// One schema and the same numbers from the library and the command line: `--json` is the
/// serialisation of the `flexwing::jobs` outputs (the Python package's `to_dict()` is compared
/// with the same JSON in crates/flexwing-py/tests).
#[test]
fn json_is_the_library_report() {
    use flexwing::jobs;
    let dir = temp_dir("jobs");
    let read = |overrides: &[&str]| {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        flexwing::deck::read_str(
            flexwing::deck::PATIL_WING,
            flexwing::deck::PATIL_WING_NAME,
            &o,
        )
        .unwrap()
    };

    let l = jobs::load(read(&["gravity.enabled=true"]), true, false).unwrap();
    let lib = jobs::static_analysis(&l).unwrap().output;
    let cli = json_without_folder(&["static", "--set", "gravity.enabled=true", "--json"], &dir);
    assert_eq!(serde_json::to_value(&lib).unwrap(), cli);

    let l = jobs::load(read(&[]), true, false).unwrap();
    let lib = jobs::modes_analysis(
        &l,
        jobs::ModesRequest {
            count: 5,
            deformed: false,
        },
    )
    .unwrap()
    .output;
    let cli = json_without_folder(&["modes", "--aero", "--count", "5", "--json"], &dir);
    assert_eq!(serde_json::to_value(&lib).unwrap(), cli);

    let request = jobs::FlutterRequest {
        speeds: jobs::speed_grid(20.0, 40.0, 1.0).unwrap(),
        linear: true,
        ..Default::default()
    };
    let lib = jobs::flutter_analysis(read(&[]), &request, &mut |_, _| {})
        .unwrap()
        .output;
    let cli = json_without_folder(
        &["flutter", "--linear", "--speeds", "20:40:1", "--json"],
        &dir,
    );
    assert_eq!(serde_json::to_value(&lib).unwrap(), cli);
}
