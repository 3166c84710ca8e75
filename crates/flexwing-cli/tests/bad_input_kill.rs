//! Output integrity under a killed run (issue 8): a run is killed (SIGKILL) at many moments
//! while it writes into a folder that holds the complete result of an earlier run. Afterwards
//! every result file must be either byte-identical to the old one or to the new one (and every
//! CSV must parse fully), the folder must not mix old and new files unless a commit journal
//! says a commit was under way, and the next run on the folder must finish that commit (all
//! new), take over the dead run's lock and leave no temporary files.
//!
//! `FLEXWING_TEST_WRITE_DELAY_MS` (a testing hook of the binary) slows every file and every
//! commit rename down, so that the kill moments spread over the writing and committing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

const FILES: [&str; 3] = ["elements.csv", "nodes.csv", "shape.png"];
const DELAY_MS: u64 = 40;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexwing-kill-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `static` on the shipped wing with a tip force of `force` N into `out`.
fn command(out: &Path, force: &str, delay: bool) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_flexwing"));
    c.args([
        "static",
        "--set",
        "point_loads[0].point=tip",
        "--set",
        &format!("point_loads[0].force=[0, 0, {force}]"),
        "--out",
    ])
    .arg(out)
    .stdout(Stdio::null())
    .stderr(Stdio::null());
    if delay {
        c.env("FLEXWING_TEST_WRITE_DELAY_MS", DELAY_MS.to_string());
    }
    c
}

fn read_all(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    FILES
        .iter()
        .filter_map(|f| std::fs::read(dir.join(f)).ok().map(|b| (f.to_string(), b)))
        .collect()
}

/// Every line has the header's number of fields and every field past the header is a number.
fn assert_csv_complete(name: &str, bytes: &[u8]) {
    let text = std::str::from_utf8(bytes).expect("CSV is UTF-8");
    assert!(text.ends_with('\n'), "{name} is cut short");
    let mut lines = text.lines();
    let columns = lines.next().expect("header").split(',').count();
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), columns, "{name}: {line}");
        for f in fields {
            f.parse::<f64>()
                .unwrap_or_else(|_| panic!("{name}: `{f}` is not a number"));
        }
    }
}

/// Tiny deterministic generator (the seed is printed to reproduce a failure).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn a_killed_run_leaves_the_old_or_the_new_complete_files() {
    let base = temp_dir("base");
    let (old_dir, new_dir) = (base.join("old"), base.join("new"));
    assert!(command(&old_dir, "5", false).status().unwrap().success());
    assert!(command(&new_dir, "20", true).status().unwrap().success());
    let old = read_all(&old_dir);
    let new = read_all(&new_dir);
    assert_eq!(old.len(), FILES.len());
    for f in FILES {
        assert_ne!(
            old[f], new[f],
            "{f}: the two runs must differ for the test to mean anything"
        );
    }
    // The output is deterministic: a second run gives the same bytes.
    let again = base.join("again");
    assert!(command(&again, "20", false).status().unwrap().success());
    assert_eq!(read_all(&again), new, "output is not reproducible");

    // Length of a slowed-down run, to spread the kill moments over it.
    let t0 = Instant::now();
    assert!(command(&base.join("timed"), "20", true)
        .status()
        .unwrap()
        .success());
    let total = t0.elapsed();

    let seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(1);
    eprintln!("kill-test seed {seed}, slowed run {total:?}");
    let mut rng = Lcg(seed);
    let trials = 16;
    let (mut saw_old, mut saw_new, mut saw_journal) = (0, 0, 0);
    for k in 0..trials {
        let dir = base.join(format!("trial{k}"));
        std::fs::create_dir_all(&dir).unwrap();
        for (f, bytes) in &old {
            std::fs::write(dir.join(f), bytes).unwrap();
        }
        // Moments spread from the start to past the end of a run.
        let at = total.mul_f64((k as f64 + rng.next()) / (trials as f64 - 2.0));
        let mut child = command(&dir, "20", true).spawn().unwrap();
        std::thread::sleep(at);
        let _ = child.kill();
        let _ = child.wait();

        let now = read_all(&dir);
        assert_eq!(
            now.len(),
            FILES.len(),
            "trial {k} ({at:?}): a result file is missing"
        );
        let mut which = Vec::new();
        for f in FILES {
            let bytes = &now[f];
            if f.ends_with(".csv") {
                assert_csv_complete(f, bytes);
            }
            let is_old = *bytes == old[f];
            let is_new = *bytes == new[f];
            assert!(
                is_old || is_new,
                "trial {k} ({at:?}): {f} is neither old nor new"
            );
            which.push(is_new);
        }
        // No temporary file is visible among the results.
        for entry in std::fs::read_dir(&dir).unwrap() {
            let name = entry.unwrap().file_name().to_string_lossy().into_owned();
            assert!(
                FILES.contains(&name.as_str()) || name.starts_with(".flexwing"),
                "trial {k}: stray file {name}"
            );
        }
        let journal = dir.join(".flexwing-commit").exists();
        if journal {
            saw_journal += 1;
            // Killed during the commit: the next run on the folder finishes it, even one that
            // fails at once (here: a missing deck).
            let out = Command::new(env!("CARGO_BIN_EXE_flexwing"))
                .args(["static", "no-such-deck.toml", "--out"])
                .arg(&dir)
                .output()
                .unwrap();
            assert_eq!(out.status.code(), Some(1));
            assert_eq!(
                read_all(&dir),
                new,
                "trial {k}: the interrupted commit was not finished"
            );
            assert!(!dir.join(".flexwing-commit").exists());
            saw_new += 1;
        } else if which.iter().all(|&n| n) {
            saw_new += 1;
        } else {
            assert!(
                which.iter().all(|&n| !n),
                "trial {k} ({at:?}): old and new files mixed without a commit journal: {which:?}"
            );
            saw_old += 1;
        }
        // The next run takes over the dead run's lock, clears its staging folder and writes the
        // complete new result.
        assert!(
            command(&dir, "20", false).status().unwrap().success(),
            "trial {k}: rerun"
        );
        assert_eq!(read_all(&dir), new);
        let leftovers: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect();
        assert!(leftovers.is_empty(), "trial {k}: left behind {leftovers:?}");
    }
    eprintln!("old {saw_old}, new {saw_new} (of which {saw_journal} finished from the journal)");
    assert!(saw_old > 0, "no kill landed before the commit");
    assert!(saw_new > 0, "no kill landed after the commit started");
    let _ = std::fs::remove_dir_all(&base);
}
