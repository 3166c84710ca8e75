//! `flexwing study`: determinism across thread counts, kill and resume, shards and merge,
//! checks before any point runs, and agreement with the single-analysis commands.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn flexwing(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flexwing"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run flexwing")
}

fn ok(args: &[&str], dir: &Path) -> Output {
    let out = flexwing(args, dir);
    assert!(
        out.status.success(),
        "flexwing {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexwing-study-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A flutter study of the 4-element wing: 3 x 2 = 6 points, coarse speeds (0.1 s a point).
const SMALL_FLUTTER: &str = r#"
set = ["wing.elements=4"]
[design]
type = "grid"
params = [
  { path = "wing.section.GJ", values = [8.0e3, 1.0e4, 1.2e4] },
  { path = "wing.section.EI2", from = 1.5e4, to = 2.5e4, count = 2 },
]
[analysis]
type = "flutter"
speeds = "20:40:2"
"#;

fn read(path: impl AsRef<Path>) -> String {
    std::fs::read_to_string(path.as_ref())
        .unwrap_or_else(|e| panic!("{}: {e}", path.as_ref().display()))
}

/// The CSV rows (header dropped), split at commas (the numeric studies here have no quoted
/// fields).
fn rows(csv: &str) -> Vec<Vec<String>> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

#[test]
fn one_and_two_threads_write_the_same_files() {
    let dir = temp_dir("threads");
    std::fs::write(dir.join("s.toml"), SMALL_FLUTTER).unwrap();
    ok(&["study", "s.toml", "--out", "t1", "--threads", "1"], &dir);
    ok(&["study", "s.toml", "--out", "t2", "--threads", "2"], &dir);
    let csv = read(dir.join("t1/results.csv"));
    assert_eq!(csv, read(dir.join("t2/results.csv")));
    assert_eq!(
        std::fs::read(dir.join("t1/results.parquet")).unwrap(),
        std::fs::read(dir.join("t2/results.parquet")).unwrap()
    );
    // Six points in index order, all with a flutter onset (the 4-element wing flutters near
    // 29-34 m/s over this range, as `flexwing flutter` finds; checked exactly below).
    let r = rows(&csv);
    assert_eq!(r.len(), 6);
    for (k, row) in r.iter().enumerate() {
        assert_eq!(row[0], k.to_string());
        assert_eq!(row[3], "ok", "{row:?}");
        let speed: f64 = row[4].parse().unwrap();
        assert!((20.0..40.0).contains(&speed), "{row:?}");
    }
}

#[test]
fn a_flutter_point_is_what_flexwing_flutter_finds() {
    let dir = temp_dir("same-flutter");
    std::fs::write(dir.join("s.toml"), SMALL_FLUTTER).unwrap();
    ok(&["study", "s.toml", "--out", "o"], &dir);
    let r = rows(&read(dir.join("o/results.csv")));
    // Point 2: GJ = 1e4, EI2 = 1.5e4 (grid order: the last parameter varies fastest).
    assert_eq!((r[2][1].as_str(), r[2][2].as_str()), ("10000", "15000"));
    let out = ok(
        &[
            "flutter",
            "--json",
            "--speeds",
            "20:40:2",
            "--set",
            "wing.elements=4",
            "--set",
            "wing.section.GJ=1e4",
            "--set",
            "wing.section.EI2=1.5e4",
            "--out",
            "f",
        ],
        &dir,
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let lowest = |kind: &str| {
        v["crossings"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["kind"] == kind && c["onset"] == true)
            .map(|c| c["speed_m_s"].as_f64().unwrap())
            .min_by(f64::total_cmp)
            .unwrap()
    };
    let flutter_speed: f64 = r[2][4].parse().unwrap();
    let divergence_speed: f64 = r[2][7].parse().unwrap();
    assert_eq!(flutter_speed, lowest("flutter"));
    assert_eq!(divergence_speed, lowest("divergence"));
}

#[test]
fn a_static_point_is_what_flexwing_static_finds() {
    let dir = temp_dir("same-static");
    // The wing at 2 deg root angle of attack and 25 m/s bends up under its lift.
    std::fs::write(
        dir.join("s.toml"),
        r#"
set = ["flight.root_aoa_deg=2"]
[design]
type = "list"
paths = ["wing.section.EI2"]
points = [[1.5e4], [3.0e4]]
[analysis]
type = "static"
points = ["tip"]
"#,
    )
    .unwrap();
    ok(&["study", "s.toml", "--out", "o"], &dir);
    let r = rows(&read(dir.join("o/results.csv")));
    assert_eq!(r.len(), 2);
    for (row, ei2) in r.iter().zip(["1.5e4", "3e4"]) {
        let out = ok(
            &[
                "static",
                "--json",
                "--set",
                "flight.root_aoa_deg=2",
                "--set",
                &format!("wing.section.EI2={ei2}"),
                "--out",
                "s",
            ],
            &dir,
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let tip = v["points"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["point"] == "tip")
            .unwrap();
        for k in 0..3 {
            let study: f64 = row[3 + k].parse().unwrap();
            assert_eq!(
                study,
                tip["displacement"][k].as_f64().unwrap(),
                "u{}",
                k + 1
            );
        }
    }
    // The softer wing deflects more (and does deflect).
    let u3 = |row: &Vec<String>| row[5].parse::<f64>().unwrap();
    assert!(u3(&r[0]) > u3(&r[1]) && u3(&r[1]) > 0.0, "{r:?}");
}

#[test]
fn a_trim_point_is_what_flexwing_trim_finds() {
    let dir = temp_dir("same-trim");
    // The free-flying Patil aircraft (the default deck of a trim study) with two payloads.
    std::fs::write(
        dir.join("s.toml"),
        r#"
[design]
type = "list"
paths = ["lumped_masses[0].mass"]
points = [[40.0], [50.0]]
[analysis]
type = "trim"
"#,
    )
    .unwrap();
    ok(&["study", "s.toml", "--out", "o"], &dir);
    let r = rows(&read(dir.join("o/results.csv")));
    assert_eq!(r.len(), 2);
    for (row, mass) in r.iter().zip(["4e1", "5e1"]) {
        let out = ok(
            &[
                "trim",
                "--json",
                "--set",
                &format!("lumped_masses[0].mass={mass}"),
                "--out",
                "t",
            ],
            &dir,
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let p = &v["points"][0];
        let value = |k: usize| row[k].parse::<f64>().unwrap();
        assert_eq!(value(3), p["speed_m_s"].as_f64().unwrap());
        assert_eq!(value(4), p["root_aoa_deg"].as_f64().unwrap());
        assert_eq!(value(5), p["elevator_deg"].as_f64().unwrap());
        assert_eq!(value(6), p["thrust_n"].as_f64().unwrap());
        assert_eq!(value(7), p["tip_displacement"][2].as_f64().unwrap());
    }
    // The heavier aircraft trims at a higher angle of attack.
    assert!(r[1][4].parse::<f64>().unwrap() > r[0][4].parse::<f64>().unwrap());
}

#[test]
fn a_failed_point_is_recorded_with_its_reason_and_the_study_goes_on() {
    let dir = temp_dir("failure");
    // A tip load with one load step and 4 Newton iterations: 1 N and 2 N converge, 400 N
    // cannot (the wing deflects several metres); each point's deck passes every check.
    std::fs::write(
        dir.join("s.toml"),
        r#"
set = ["solver.max_iterations=4", "solver.load_steps=1", "solver.max_step_halvings=0",
       "point_loads[0].point=tip", "point_loads[0].force=[0.0, 0.0, 1.0]"]
[design]
type = "list"
paths = ["point_loads[0].force[2]"]
points = [[1.0], [400.0], [2.0]]
[analysis]
type = "static"
points = ["tip"]
"#,
    )
    .unwrap();
    let out = ok(&["study", "s.toml", "--out", "o", "--json"], &dir);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((v["ok"].as_u64(), v["failed"].as_u64()), (Some(2), Some(1)));
    assert!(String::from_utf8_lossy(&out.stderr).contains(
        "point 1 failed: models/patil-wing.toml: static solution failed: Newton did not converge"
    ));
    let csv = read(dir.join("o/results.csv"));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 4);
    assert!(
        lines[2].starts_with(
            "1,400,failed,,,,\"models/patil-wing.toml: static solution failed: Newton did not \
             converge: 4 iterations"
        ),
        "{csv}"
    );
    // Small loads: nearly linear, u3 doubles with the load (to 1e-3 relative: the nonlinear
    // shortening of a 7-14 cm deflection of the 16 m wing gives 1.1e-4).
    let u3 = |line: &str| line.split(',').nth(5).unwrap().parse::<f64>().unwrap();
    assert!(u3(lines[1]) > 0.0);
    assert!((u3(lines[3]) / u3(lines[1]) - 2.0).abs() < 1e-3, "{csv}");
}

#[test]
fn three_shards_merged_equal_the_one_process_run() {
    let dir = temp_dir("shards");
    std::fs::write(dir.join("s.toml"), SMALL_FLUTTER).unwrap();
    ok(&["study", "s.toml", "--out", "all"], &dir);
    for i in 1..=3 {
        let shard = format!("{i}/3");
        let out = format!("part{i}");
        ok(&["study", "s.toml", "--shard", &shard, "--out", &out], &dir);
        // Interleaved slices: shard i holds the points i-1, i+2.
        let mine: Vec<String> = rows(&read(dir.join(&out).join("results.csv")))
            .into_iter()
            .map(|r| r[0].clone())
            .collect();
        assert_eq!(mine, vec![(i - 1).to_string(), (i + 2).to_string()]);
    }
    // Incomplete: two of three shards.
    let short = flexwing(&["study", "merge", "part1", "part3", "--out", "m"], &dir);
    assert!(!short.status.success());
    assert!(
        String::from_utf8_lossy(&short.stderr).contains("4 of the study's 6 points"),
        "{}",
        String::from_utf8_lossy(&short.stderr)
    );
    ok(
        &["study", "merge", "part3", "part1", "part2", "--out", "m"],
        &dir,
    );
    assert_eq!(
        read(dir.join("m/results.csv")),
        read(dir.join("all/results.csv"))
    );
    assert_eq!(
        std::fs::read(dir.join("m/results.parquet")).unwrap(),
        std::fs::read(dir.join("all/results.parquet")).unwrap()
    );
}

#[test]
fn a_killed_run_resumes_to_the_uninterrupted_result() {
    let dir = temp_dir("kill");
    // The 8-element wing over a finer grid of speeds: about 0.5 s a point, long enough to be
    // killed in the middle.
    let study = r#"
[design]
type = "list"
paths = ["wing.section.GJ"]
points = [[8.0e3], [9.0e3], [1.0e4], [1.1e4], [1.2e4], [1.3e4]]
[analysis]
type = "flutter"
speeds = "5:45:1"
"#;
    std::fs::write(dir.join("s.toml"), study).unwrap();
    ok(&["study", "s.toml", "--out", "whole"], &dir);

    let journal = dir.join("cut/journal.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexwing"))
        .args(["study", "s.toml", "--out", "cut", "--threads", "2"])
        .current_dir(&dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    // Header and two finished points.
    while std::fs::read_to_string(&journal).map_or(0, |t| t.lines().count()) < 3 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no point finished"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run finished before it could be killed"
    );
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let kept = read(&journal);
    let finished = kept.lines().count() - 1;
    assert!(finished < 6, "{kept}");
    assert!(!dir.join("cut/results.csv").exists());
    // A kill in the middle of a write leaves a partial line: it must be dropped, not read.
    let mut partial = kept.clone();
    partial.push_str("5,1.3e4,ok,39.");
    std::fs::write(&journal, partial).unwrap();

    let out = ok(&["study", "s.toml", "--out", "cut", "--json"], &dir);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["resumed"].as_u64().unwrap() as usize, finished);
    assert_eq!(v["computed"].as_u64().unwrap() as usize, 6 - finished);
    assert_eq!(
        read(dir.join("cut/results.csv")),
        read(dir.join("whole/results.csv"))
    );
    // The journal kept the rows it had, in the order they finished, and gained the rest.
    let after = read(&journal);
    assert!(after.starts_with(&kept), "{after}");
    assert_eq!(after.lines().count(), 7);
}

#[test]
fn bad_study_files_are_refused_before_any_point_runs() {
    let dir = temp_dir("bad");
    let cases = [
        (
            SMALL_FLUTTER.replace("wing.section.EI2", "wing.section.EIX"),
            "s.toml: design.params[1].path: `wing.section.EIX` is not a number of the deck",
        ),
        (
            SMALL_FLUTTER.replace("wing.section.EI2", "wing.section.EA"),
            "`members.wing.section.EA` is a string, not a number",
        ),
        (
            SMALL_FLUTTER.replace("to = 2.5e4", "to = 1.0e4"),
            "s.toml: design.params[1].to: must be greater than `from`",
        ),
        (
            SMALL_FLUTTER.replace("count = 2", "count = \"two\""),
            "s.toml: design.params[1].count:",
        ),
        (
            SMALL_FLUTTER.replace("type = \"flutter\"", "type = \"fluter\""),
            "s.toml: analysis.type: unknown analysis `fluter`; expected one of static, modes, \
             flutter, trim",
        ),
        (
            SMALL_FLUTTER.replace("type = \"grid\"", "type = \"sobol\""),
            "s.toml: design.type: unknown design `sobol`",
        ),
        (
            SMALL_FLUTTER.replace("speeds = \"20:40:2\"", "speeds = \"20:40\""),
            "s.toml: analysis.speeds: expected FROM:TO:STEP",
        ),
        (
            SMALL_FLUTTER.replace("values = [8.0e3, 1.0e4, 1.2e4]", "values = [8.0e3, -1.0]"),
            "GJ must be positive",
        ),
        (
            format!("{SMALL_FLUTTER}count = 3\n"),
            "s.toml: analysis.count: a `flutter` analysis has no such field",
        ),
    ];
    for (text, expected) in cases {
        assert_ne!(text, SMALL_FLUTTER, "the case must change the study");
        std::fs::write(dir.join("s.toml"), &text).unwrap();
        let out = flexwing(&["study", "s.toml", "--out", "o"], &dir);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains(expected), "expected `{expected}` in: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!dir.join("o/journal.csv").exists(), "a point ran: {err}");
    }
    // A deck path relative to the study file that is not there.
    std::fs::write(
        dir.join("s.toml"),
        format!("deck = \"nowhere.toml\"\n{SMALL_FLUTTER}"),
    )
    .unwrap();
    let out = flexwing(&["study", "s.toml", "--out", "o"], &dir);
    assert!(String::from_utf8_lossy(&out.stderr).contains("s.toml: deck: cannot read the deck"));
}

#[test]
fn a_latin_hypercube_puts_one_point_in_each_stratum() {
    let dir = temp_dir("lhs");
    let (count, from, to) = (7, [5.0e3, 1.0e4], [2.0e4, 4.0e4]);
    std::fs::write(
        dir.join("s.toml"),
        format!(
            r#"
set = ["wing.elements=4"]
[design]
type = "lhs"
count = {count}
seed = 2026
params = [
  {{ path = "wing.section.GJ", from = {:e}, to = {:e} }},
  {{ path = "wing.section.EI2", from = {:e}, to = {:e} }},
]
[analysis]
type = "modes"
count = 1
"#,
            from[0], to[0], from[1], to[1]
        ),
    )
    .unwrap();
    ok(&["study", "s.toml", "--out", "o"], &dir);
    let r = rows(&read(dir.join("o/results.csv")));
    assert_eq!(r.len(), count);
    for j in 0..2 {
        let mut strata: Vec<usize> = r
            .iter()
            .map(|row| {
                let x: f64 = row[1 + j].parse().unwrap();
                ((x - from[j]) / (to[j] - from[j]) * count as f64).floor() as usize
            })
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..count).collect::<Vec<_>>(), "parameter {j}");
    }
    // The first flatwise frequency of each point against Euler-Bernoulli,
    // (beta L)^2 sqrt(EI2 / (mu L^4)) with mu = 0.75 kg/m, L = 16 m (theory §11.1): the
    // 4-element wing is within 1 % (Table 2: 2.247 against 2.243 with 8 elements).
    for row in &r {
        let ei2: f64 = row[2].parse().unwrap();
        let exact = 1.875_104_068_711_961_f64.powi(2) * (ei2 / (0.75 * 16f64.powi(4))).sqrt();
        let omega: f64 = row[4].parse().unwrap();
        assert!((omega / exact - 1.0).abs() < 0.01, "{omega} vs {exact}");
    }
}

#[test]
fn the_parquet_file_holds_the_csv_values() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let dir = temp_dir("parquet");
    std::fs::write(dir.join("s.toml"), SMALL_FLUTTER).unwrap();
    ok(&["study", "s.toml", "--out", "o"], &dir);
    let csv = read(dir.join("o/results.csv"));
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let reader =
        SerializedFileReader::new(std::fs::File::open(dir.join("o/results.parquet")).unwrap())
            .unwrap();
    let table: Vec<Vec<(String, String)>> = reader
        .get_row_iter(None)
        .unwrap()
        .map(|row| {
            row.unwrap()
                .get_column_iter()
                .map(|(name, field)| {
                    let text = match field {
                        Field::Long(i) => i.to_string(),
                        Field::Double(x) => format!("{x}"),
                        Field::Str(s) => s.clone(),
                        Field::Null => String::new(),
                        other => panic!("unexpected {other:?}"),
                    };
                    (name.clone(), text)
                })
                .collect()
        })
        .collect();
    let csv_rows = rows(&csv);
    assert_eq!(table.len(), csv_rows.len());
    for (prow, crow) in table.iter().zip(&csv_rows) {
        let names: Vec<&str> = prow.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, header);
        for ((_, p), c) in prow.iter().zip(crow) {
            // Numbers as their exact values (the CSV writes the shortest round-trip form).
            match (p.parse::<f64>(), c.parse::<f64>()) {
                (Ok(a), Ok(b)) => assert_eq!(a, b),
                _ => assert_eq!(p, c),
            }
        }
    }
}

#[test]
fn a_folder_holding_another_study_or_shard_is_refused() {
    let dir = temp_dir("other");
    std::fs::write(dir.join("s.toml"), SMALL_FLUTTER).unwrap();
    ok(&["study", "s.toml", "--shard", "1/3", "--out", "o"], &dir);
    let before = read(dir.join("o/journal.csv"));
    let other = SMALL_FLUTTER.replace("1.2e4]", "1.3e4]");
    assert_ne!(other, SMALL_FLUTTER);
    std::fs::write(dir.join("t.toml"), other).unwrap();
    for args in [
        ["study", "t.toml", "--shard", "1/3", "--out", "o"],
        ["study", "s.toml", "--shard", "2/3", "--out", "o"],
    ] {
        let out = flexwing(&args, &dir);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains("holds the run of another study or shard"),
            "{err}"
        );
    }
    // The folder's journal is untouched.
    assert_eq!(read(dir.join("o/journal.csv")), before);
}
