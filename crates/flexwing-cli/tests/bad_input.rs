//! Regression corpus of bad decks and command-line misuses (issue 8): each must end in a clean
//! error, never a panic, a hang or an allocation abort. For every case: exit code 1 (141 for a
//! closed stdout), no panic message, nothing on stdout, and a message on stderr that names the
//! file and the field path (deck errors) or the flag (command-line errors) and what is wrong.
//!
//! The decks are files in `tests/bad_input/` (the shipped Patil wing with one change each,
//! described in their first line).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn corpus(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/bad_input")
        .join(name)
}

/// A fresh folder per case (cases run in parallel).
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexwing-bad-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flexwing"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .expect("run flexwing")
}

/// Run a case that must fail cleanly with every phrase of `expect` in its message.
fn refused(name: &str, args: &[&str], expect: &[&str]) -> String {
    let dir = temp_dir(name);
    let out = run_in(&dir, args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{name}: exit status; stderr:\n{err}"
    );
    assert!(!err.contains("panicked"), "{name}: panic:\n{err}");
    assert!(err.starts_with("error: "), "{name}: no error line:\n{err}");
    assert!(out.stdout.is_empty(), "{name}: printed a result");
    for phrase in expect {
        assert!(
            err.contains(phrase),
            "{name}: message lacks `{phrase}`:\n{err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    err
}

/// A deck of the corpus, run with `command` (and extra arguments): the error names the file.
fn deck_refused(file: &str, command: &[&str], expect: &[&str]) -> String {
    let path = corpus(file);
    let path = path.to_str().unwrap();
    let mut args = command.to_vec();
    args.push(path);
    let mut phrases = vec![file];
    phrases.extend_from_slice(expect);
    refused(file, &args, &phrases)
}

// ---------------------------------------------------------------------------------------------
// Extreme and meaningless values in decks

#[test]
fn subnormal_gj_names_the_field_not_a_non_finite_residual() {
    let err = deck_refused(
        "gj_subnormal.toml",
        &["static"],
        &[
            "members.wing.section.GJ",
            "5e-324",
            "outside the accepted range",
        ],
    );
    assert!(!err.contains("not finite"), "{err}");
}

#[test]
fn negative_and_zero_stiffness() {
    deck_refused(
        "gj_negative.toml",
        &["static"],
        &["members.wing.section.GJ", "must be positive"],
    );
    deck_refused(
        "ei2_zero.toml",
        &["modes"],
        &["members.wing.section.EI2", "must be positive"],
    );
}

#[test]
fn huge_axial_stiffness() {
    deck_refused(
        "ea_huge.toml",
        &["static"],
        &[
            "members.wing.section.EA",
            "1e300",
            "outside the accepted range",
        ],
    );
}

#[test]
fn stiffness_matrix_with_a_tiny_eigenvalue() {
    deck_refused(
        "stiffness_tiny.toml",
        &["static"],
        &[
            "members.wing.section.stiffness",
            "flexibility",
            "beyond the limit",
        ],
    );
}

#[test]
fn huge_and_zero_mass_per_length() {
    deck_refused(
        "mu_huge.toml",
        &["modes"],
        &[
            "members.wing.section.mu",
            "1e20",
            "outside the accepted range",
        ],
    );
    deck_refused(
        "mu_zero.toml",
        &["modes"],
        &["members.wing.section.mu", "not positive definite"],
    );
}

#[test]
fn total_inertia_entered_per_length() {
    deck_refused(
        "i11_total_inertia.toml",
        &["modes"],
        &[
            "members.wing.section.i11",
            "radius of gyration",
            "per unit length",
        ],
    );
}

#[test]
fn mass_centre_beyond_the_chord_states_the_sign_convention() {
    deck_refused(
        "cg_far.toml",
        &["flutter"],
        &[
            "members.wing.section.cg",
            "chord",
            "positive toward b2",
            "leading edge",
        ],
    );
}

#[test]
fn huge_chord_and_lift_slope() {
    deck_refused(
        "chord_huge.toml",
        &["static"],
        &["members.wing.aero.chord", "1e300"],
    );
    deck_refused(
        "lift_slope_huge.toml",
        &["flutter"],
        &["members.wing.aero.lift_slope", "beyond the limit"],
    );
}

#[test]
fn too_many_inflow_states() {
    deck_refused(
        "inflow_states_50.toml",
        &["flutter"],
        &[
            "members.wing.aero.inflow_states",
            "must be between 0 (quasi-steady",
        ],
    );
}

#[test]
fn zero_or_missing_airspeed_where_the_command_needs_it() {
    deck_refused(
        "speed_zero.toml",
        &["modes", "--aero"],
        &["flight.speed", "below 0.01 m/s", "airloads"],
    );
    deck_refused(
        "speed_zero.toml",
        &["simulate", "--steps", "3"],
        &["flight.speed", "below 0.01 m/s"],
    );
    deck_refused(
        "speed_missing.toml",
        &["simulate", "--steps", "3"],
        &["flight.speed", "required"],
    );
}

#[test]
fn huge_speed_density_gravity_and_angle() {
    deck_refused(
        "speed_huge.toml",
        &["static"],
        &["flight.speed", "beyond the limit"],
    );
    deck_refused(
        "density_huge.toml",
        &["static"],
        &["flight.density", "outside the accepted range"],
    );
    deck_refused(
        "gravity_huge.toml",
        &["static"],
        &["gravity.g", "beyond the limit"],
    );
    deck_refused(
        "aoa_out_of_range.toml",
        &["static"],
        &["flight.root_aoa_deg", "positive nose-up"],
    );
}

#[test]
fn unbounded_solver_settings_are_capped() {
    deck_refused(
        "load_steps_unbounded.toml",
        &["static"],
        &["solver.load_steps", "at most 10000"],
    );
    deck_refused(
        "max_iterations_huge.toml",
        &["static"],
        &["solver.max_iterations", "at most 1000"],
    );
    deck_refused(
        "tolerance_loose.toml",
        &["static"],
        &["solver.tolerance", "at most 1e-3"],
    );
}

#[test]
fn a_million_elements_are_refused_with_the_memory_estimate() {
    let err = deck_refused(
        "elements_million.toml",
        &["static"],
        &[
            "members.wing.elements",
            "1000000 elements",
            "of memory",
            "more than the limit",
        ],
    );
    assert!(err.contains("GB"), "{err}");
    // Also for time marching, whose estimate includes the eigen solve.
    deck_refused(
        "elements_million.toml",
        &["simulate", "--steps", "3"],
        &["members.wing.elements", "more than the limit"],
    );
    // With a budget large enough for the estimate, the deck's own cap still holds the total.
    refused(
        "elements_total",
        &[
            "static",
            "--max-memory",
            "1000T",
            "--set",
            "wing.elements=1000000",
            "--set",
            "members.spar={points=[\"root\",\"tip\"],elements=1000,b2=[0,1,0],section={GJ=1,EI2=1,EI3=1,mu=1,i11=0.01,i22=0.01,i33=0.01,EA=1e6}}",
        ],
        &["members.wing.elements", "limit of 1000000 for one deck"],
    );
}

#[test]
fn extreme_geometry_and_loads() {
    deck_refused(
        "coordinate_huge.toml",
        &["static"],
        &["points.tip", "beyond the limit"],
    );
    deck_refused(
        "curvature_huge.toml",
        &["static"],
        &["members.wing.curvature", "beyond the limit"],
    );
    deck_refused(
        "point_load_huge.toml",
        &["static"],
        &["point_loads[0].force", "beyond the limit"],
    );
    deck_refused(
        "lumped_mass_huge.toml",
        &["static"],
        &["lumped_masses[0].mass", "beyond the limit"],
    );
    deck_refused(
        "angular_velocity_huge.toml",
        &["static"],
        &["frame.angular_velocity", "beyond the limit"],
    );
    deck_refused(
        "elements_negative.toml",
        &["static"],
        &["members.wing.elements"],
    );
}

#[test]
fn over_constrained_structures_are_named() {
    let err = deck_refused(
        "clamped_clamped.toml",
        &["static"],
        &["members.wing", "over-constrained", "EA"],
    );
    assert!(!err.contains("unconstrained"), "{err}");
    deck_refused(
        "parallel_members.toml",
        &["modes"],
        &["over-constrained", "members spar, wing"],
    );
    // A finite EA resolves it: the same clamped-clamped wing then solves.
    let dir = temp_dir("clamped-ok");
    let path = corpus("clamped_clamped.toml");
    let out = run_in(
        &dir,
        &[
            "static",
            path.to_str().unwrap(),
            "--set",
            "wing.section.EA=1e9",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn broken_files() {
    deck_refused(
        "unknown_field.toml",
        &["static"],
        &["members.wing.section.GX", "unknown field"],
    );
    deck_refused(
        "syntax_error.toml",
        &["static"],
        &["TOML syntax error at line"],
    );
    deck_refused(
        "not_utf8.toml",
        &["static"],
        &["cannot read the deck", "UTF-8"],
    );
    refused(
        "missing-deck",
        &["static", "no-such-deck.toml"],
        &["no-such-deck.toml", "cannot read the deck"],
    );
}

#[test]
fn one_element_wing_modes_say_what_to_change() {
    refused(
        "one-element",
        &["modes", "--set", "wing.elements=1"],
        &["--count 8", "1 elements", "refine the mesh"],
    );
}

// ---------------------------------------------------------------------------------------------
// Command-line misuse

#[test]
fn sweeps_that_hang_or_never_end_are_refused_with_the_cap() {
    refused(
        "tiny-speeds",
        &["flutter", "--speeds", "1e-20:2e-20:1e-20"],
        &["--speeds", "at least 0.01 m/s"],
    );
    refused(
        "million-speeds",
        &["flutter", "--speeds", "1:1000000:1"],
        &["--speeds", "1000000 speeds", "limit of 10000"],
    );
    refused(
        "zero-step",
        &["flutter", "--speeds", "1:2:0"],
        &["--speeds", "STEP > 0"],
    );
    refused(
        "bad-speeds",
        &["flutter", "--speeds", "fast"],
        &["--speeds", "FROM:TO:STEP"],
    );
    refused(
        "nan-speeds",
        &["flutter", "--speeds", "1:nan:1"],
        &["--speeds", "TO must be finite"],
    );
}

#[test]
fn time_marching_that_will_not_fit_is_refused() {
    refused(
        "steps-trillion",
        &["simulate", "--steps", "1000000000000"],
        &["--steps", "limit of 10000000"],
    );
    refused(
        "steps-max",
        &["simulate", "--steps", "18446744073709551615"],
        &["--steps", "limit of 10000000"],
    );
    refused(
        "steps-zero",
        &["simulate", "--steps", "0"],
        &["--steps", "at least 1"],
    );
    refused(
        "amplitude-huge",
        &["simulate", "--amplitude", "1e300", "--steps", "3"],
        &["--amplitude", "1e300 m", "length of the whole structure"],
    );
    refused(
        "amplitude-nan",
        &["simulate", "--amplitude", "nan"],
        &["--amplitude", "finite"],
    );
    refused(
        "speed-zero",
        &["simulate", "--speed", "0"],
        &["--speed", "between 0.01"],
    );
    refused(
        "dt-inf",
        &["simulate", "--dt", "inf"],
        &["--dt", "positive and finite"],
    );
    refused(
        "mode-zero",
        &["simulate", "--mode", "0"],
        &["--mode", "numbered from 1"],
    );
    refused(
        "mode-huge",
        &["simulate", "--mode", "1000000000000"],
        &["--mode", "limit of 500"],
    );
    refused(
        "scheme",
        &["simulate", "--scheme", "euler"],
        &["--scheme", "midpoint, bdf2"],
    );
}

#[test]
fn mode_counts_and_angles() {
    refused(
        "count-zero",
        &["modes", "--count", "0"],
        &["--count", "at least 1"],
    );
    refused(
        "count-huge",
        &["modes", "--count", "100000000000"],
        &["--count", "limit of 500"],
    );
    refused(
        "count-above-unknowns",
        &["modes", "--count", "400", "--set", "wing.elements=2"],
        &["--count 400", "unknowns"],
    );
    refused(
        "flutter-modes-zero",
        &["flutter", "--modes", "0"],
        &["--modes", "at least 1"],
    );
    refused(
        "alpha-huge",
        &["flutter", "--alpha", "1e300"],
        &["--alpha", "positive nose-up"],
    );
    refused(
        "alpha-nan",
        &["simulate", "--alpha", "nan"],
        &["--alpha", "between -90 and 90"],
    );
}

#[test]
fn overrides_and_memory_flags() {
    refused(
        "set-no-equals",
        &["static", "--set", "wing.elements"],
        &["--set", "malformed override", "no `=`"],
    );
    refused(
        "set-out-of-range",
        &["static", "--set", "point_loads[5].force=1"],
        &["point_loads[5].force", "out of range"],
    );
    refused(
        "set-nan",
        &["static", "--set", "wing.section.GJ=nan"],
        &["members.wing.section.GJ", "must be positive"],
    );
    refused(
        "max-memory",
        &["static", "--max-memory", "12Q"],
        &["--max-memory", "unknown unit"],
    );
}

#[test]
fn aircraft_deck_controls_trim_and_stiffness_factor() {
    let deck = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/patil-aircraft.toml");
    let deck = deck.to_str().unwrap();
    let cases: [(&str, &str, &[&str]); 6] = [
        (
            "aircraft-stiffness-factor",
            "structure.stiffness_factor=0",
            &["structure.stiffness_factor", "must be positive"],
        ),
        (
            "aircraft-trim-count",
            "trim.controls=[\"thrust\",\"elevator\"]",
            &["trim.controls", "fewer unknowns than conditions"],
        ),
        (
            "aircraft-trim-unknown",
            "trim.controls=[\"thrust\",\"elevator\",\"rudder\"]",
            &["trim.controls[2]", "unknown control `rudder`"],
        ),
        (
            "aircraft-flap-member",
            "controls.elevator.members=[\"boom\"]",
            &[
                "controls.elevator.members[0]",
                "no [members.boom.aero] table",
            ],
        ),
        (
            "aircraft-clamped-trim",
            "supports.root=clamped",
            &["trim", "no rigid-body motion to trim"],
        ),
        (
            "aircraft-root-aoa",
            "flight.root_aoa_deg=3",
            &["flight.root_aoa_deg", "must be 0 for a trimmed"],
        ),
    ];
    for (name, set, expect) in cases {
        let mut phrases = vec!["patil-aircraft.toml"];
        phrases.extend_from_slice(expect);
        refused(name, &["static", deck, "--set", set], &phrases);
    }
    refused(
        "aircraft-alpha",
        &["flutter", deck, "--alpha", "4"],
        &["flight.root_aoa_deg", "the trim finds the attitude"],
    );
}

// ---------------------------------------------------------------------------------------------
// Output folder and streams

#[cfg(unix)]
#[test]
fn non_utf8_out_path_is_an_error_not_a_panic() {
    use std::os::unix::ffi::OsStrExt;
    let dir = temp_dir("non-utf8");
    let name = std::ffi::OsStr::from_bytes(b"out-\xff");
    let out = Command::new(env!("CARGO_BIN_EXE_flexwing"))
        .arg("static")
        .arg("--out")
        .arg(name)
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        !err.contains("panicked") && err.contains("--out") && err.contains("UTF-8"),
        "{err}"
    );
    assert!(!dir.join(name).exists(), "no folder may be created");
}

#[test]
fn out_that_is_a_file_or_not_writable() {
    let dir = temp_dir("out-file");
    std::fs::write(dir.join("plain"), "x").unwrap();
    let out = run_in(&dir, &["static", "--out", "plain"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("--out") && err.contains("plain"), "{err}");
    assert_eq!(std::fs::read_to_string(dir.join("plain")).unwrap(), "x");
}

#[cfg(unix)]
#[test]
fn an_output_file_that_is_a_symlink_is_refused() {
    let dir = temp_dir("symlink");
    let outside = dir.join("outside.csv");
    std::fs::create_dir_all(dir.join("o")).unwrap();
    std::os::unix::fs::symlink(&outside, dir.join("o/nodes.csv")).unwrap();
    let out = run_in(&dir, &["static", "--out", "o"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("nodes.csv") && err.contains("symbolic link"),
        "{err}"
    );
    assert!(!outside.exists(), "wrote through the link");
    // The failed run left no new file beside the link, no lock and no staging folder.
    let names: Vec<String> = std::fs::read_dir(dir.join("o"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["nodes.csv"], "{names:?}");
}

#[test]
fn a_folder_in_use_by_another_run_is_refused_and_named() {
    let dir = temp_dir("locked");
    std::fs::create_dir_all(dir.join("o")).unwrap();
    // This test process stands for the other run: it is alive.
    let me = std::process::id();
    std::fs::write(
        dir.join("o/.flexwing.lock"),
        format!("pid {me}\ncommand flexwing flutter --out o\n"),
    )
    .unwrap();
    let out = run_in(&dir, &["static", "--out", "o"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("in use by another flexwing run")
            && err.contains(&format!("pid {me}"))
            && err.contains("flexwing flutter --out o"),
        "{err}"
    );
    assert!(!dir.join("o/nodes.csv").exists());
    // A lock whose run is gone (pid of no process) is taken over.
    std::fs::write(
        dir.join("o/.flexwing.lock"),
        "pid 4000000000\nstart 1\ncommand x\n",
    )
    .unwrap();
    let out = run_in(&dir, &["static", "--out", "o"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.join("o/nodes.csv").exists() && !dir.join("o/.flexwing.lock").exists());
}

#[test]
fn a_closed_stdout_ends_quietly_and_keeps_the_files() {
    for (name, args) in [
        (
            "pipe-flutter",
            &["flutter", "--linear", "--speeds", "25:40:1", "--modes", "4"][..],
        ),
        ("pipe-static-json", &["static", "--json"][..]),
    ] {
        let dir = temp_dir(name);
        let mut child = Command::new(env!("CARGO_BIN_EXE_flexwing"))
            .args(args)
            .current_dir(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Close the reading end at once, as `| head -1` does after its line.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(141), "{name}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("error"),
            "{name}: {err}"
        );
        let folder = dir.join("out").join(args[0]);
        let file = if args[0] == "flutter" {
            "vg.csv"
        } else {
            "nodes.csv"
        };
        assert!(
            folder.join(file).exists(),
            "{name}: the files of the run are kept"
        );
        assert!(!folder.join(".flexwing.lock").exists());
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_is_an_error_not_a_panic() {
    let dir = temp_dir("full");
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_flexwing"))
        .args(["flutter", "--linear", "--speeds", "25:30:1", "--modes", "4"])
        .current_dir(&dir)
        .stdout(full)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        !err.contains("panicked") && err.contains("cannot write the results to stdout"),
        "{err}"
    );
}
