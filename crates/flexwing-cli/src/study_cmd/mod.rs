//! `flexwing study STUDY.toml` and `flexwing study merge DIR...`: parameter studies
//! (docs/study.md), streamed point by point to `journal.csv`, resumable, shardable.
//!
//! A run's folder holds `study.json` (the manifest: the study's fingerprint, shard, columns),
//! `journal.csv` (finished points in the order they finished, each synced to disk at once) and,
//! once every point of the shard is done, `results.csv` and `results.parquet` in index order.
//! The manifest and the journal are written in place (they are the run's memory across a
//! kill); the results go through the output staging like every other command's files.

mod columnar;
mod journal;

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use flexwing::param_study::{PointStatus, Shard, Study, StudyRow, StudySpec};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::commands::emit;
use crate::{StudyArgs, StudyMergeArgs};
use journal::{format_row, header, parse_row, Journal};

/// The manifest of a run's folder.
const MANIFEST: &str = "study.json";
/// The final files.
const RESULTS_CSV: &str = "results.csv";
const RESULTS_PARQUET: &str = "results.parquet";

/// What `study.json` records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    /// [`Study::fingerprint`].
    fingerprint: String,
    /// The study file and the deck, for people.
    study: String,
    deck: String,
    /// `I/N`.
    shard: String,
    /// Points of the whole study, and of this shard.
    points: usize,
    shard_points: usize,
    /// Varied paths and output columns.
    params: Vec<String>,
    outputs: Vec<String>,
}

/// Check the command line of `study` before any work.
pub fn check_arguments(args: &StudyArgs) -> Result<()> {
    if args.merge.is_none() {
        if args.study.is_none() {
            bail!("give a study file (flexwing study STUDY.toml) or `flexwing study merge DIR...`");
        }
        if let Some(s) = &args.shard {
            Shard::parse(s).map_err(|e| anyhow!("--shard: {e}"))?;
        }
    }
    Ok(())
}

/// Read a study file and its deck (relative to the study file), and check both.
pub fn load_study(path: &Path) -> Result<Study> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow!("{name}: cannot read the study file: {e}"))?;
    let spec = StudySpec::from_toml(&text, &name)?;
    let deck = match &spec.deck {
        Some(d) => {
            let deck_path = path.parent().unwrap_or(Path::new("")).join(d);
            let deck_text = std::fs::read_to_string(&deck_path).map_err(|e| {
                anyhow!(
                    "{name}: deck: cannot read the deck {} (the path is relative to the study \
                     file): {e}",
                    deck_path.display()
                )
            })?;
            Some((deck_text, deck_path.display().to_string()))
        }
        None => None,
    };
    Ok(Study::new(
        spec,
        deck.as_ref().map(|(t, n)| (t.as_str(), n.as_str())),
    )?)
}

/// The output folder: `--out`, or `out/study` (`out/study-merged` for a merge).
pub fn out_folder(args: &StudyArgs) -> PathBuf {
    match &args.merge {
        Some(crate::StudyAction::Merge(m)) => m
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join("study-merged")),
        None => args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join("study")),
    }
}

/// `flexwing study STUDY.toml` or `flexwing study merge DIR...`.
pub fn run(args: &StudyArgs) -> Result<()> {
    let dir = out_folder(args);
    let dir = dir.as_path();
    if let Some(crate::StudyAction::Merge(m)) = &args.merge {
        return merge(m, dir);
    }
    let path = args
        .study
        .as_ref()
        .ok_or_else(|| anyhow!("give a study file"))?;
    let study = load_study(path)?;
    let shard = match &args.shard {
        Some(s) => Shard::parse(s).map_err(|e| anyhow!("--shard: {e}"))?,
        None => Shard::ALL,
    };
    let mine = study.shard_points(shard);
    let manifest = Manifest {
        fingerprint: study.fingerprint(),
        study: path.display().to_string(),
        deck: study.deck_name().to_owned(),
        shard: shard.to_string(),
        points: study.len(),
        shard_points: mine.len(),
        params: study.paths().to_vec(),
        outputs: study.output_columns().to_vec(),
    };
    claim_folder(dir, &manifest)?;
    let columns = header(study.paths(), study.output_columns());
    let (journal, lines) = Journal::open(dir, &columns)?;
    let mut done: BTreeMap<usize, StudyRow> = BTreeMap::new();
    for (line_no, line) in &lines {
        let bad = |why: String| {
            anyhow!(
                "{}: line {line_no}: {why}; the journal is not this run's: choose another --out \
                 folder or remove it",
                dir.join(journal::JOURNAL).display()
            )
        };
        let row =
            parse_row(line, study.paths().len(), study.output_columns().len()).map_err(&bad)?;
        if row.index >= study.len() || !shard.contains(row.index) {
            return Err(bad(format!("point {} is not in shard {shard}", row.index)));
        }
        if row.params != study.points()[row.index] {
            return Err(bad(format!(
                "point {} has other parameter values",
                row.index
            )));
        }
        done.insert(row.index, row);
    }
    let pending: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|i| !done.contains_key(i))
        .collect();
    let resumed = done.len();
    let quiet = args.json;
    let bar = progress_bar(mine.len(), resumed, quiet);
    let start = Instant::now();
    let journal = Mutex::new(journal);
    let finished = Mutex::new(Vec::new());
    study.run(&pending, args.threads, |row: StudyRow| -> Result<()> {
        let line = format_row(&row);
        journal
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .append(&line)?;
        if row.status == PointStatus::Failed {
            let note = format!("warning: point {} failed: {}", row.index, row.message);
            if bar.is_hidden() {
                let _ = writeln!(std::io::stderr(), "{note}");
            } else {
                bar.println(note);
            }
        }
        finished.lock().unwrap_or_else(|e| e.into_inner()).push(row);
        bar.inc(1);
        Ok(())
    })?;
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    for row in finished.into_inner().unwrap_or_else(|e| e.into_inner()) {
        done.insert(row.index, row);
    }
    let rows: Vec<StudyRow> = done.into_values().collect();
    write_results(dir, &study, &rows)?;
    crate::table::commit_outputs()?;
    report(
        dir,
        &rows,
        json!({
            "study": path.display().to_string(),
            "deck": study.deck_name(),
            "analysis": study.spec().analysis.name(),
            "shard": shard.to_string(),
            "points": study.len(),
            "shard_points": mine.len(),
            "resumed": resumed,
            "computed": pending.len(),
            "wall_time_s": wall,
        }),
        quiet,
    )
}

/// The progress bar on stderr (hidden with --json or when stderr is not a terminal).
fn progress_bar(len: usize, done: usize, quiet: bool) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    if quiet {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} points, {eta} left")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message("study");
    bar.set_position(done as u64);
    bar
}

/// Write the manifest into a new folder, or check that the folder's is this run's.
fn claim_folder(dir: &Path, manifest: &Manifest) -> Result<()> {
    let path = dir.join(MANIFEST);
    if path.exists() {
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let there: Manifest = serde_json::from_str(&text)
            .map_err(|e| anyhow!("{}: not a study manifest: {e}", path.display()))?;
        if there.fingerprint != manifest.fingerprint || there.shard != manifest.shard {
            bail!(
                "--out: {} holds the run of another study or shard ({} shard {}, fingerprint \
                 {}; this one is {} shard {}, fingerprint {}): choose another --out folder, or \
                 remove the folder to start over",
                dir.display(),
                there.study,
                there.shard,
                there.fingerprint,
                manifest.study,
                manifest.shard,
                manifest.fingerprint
            );
        }
        return Ok(());
    }
    if dir.join(journal::JOURNAL).exists() {
        bail!(
            "--out: {} has a {} but no {MANIFEST}: it is not a run of this study; choose \
             another --out folder",
            dir.display(),
            journal::JOURNAL
        );
    }
    write_in_place(&path, &serde_json::to_string_pretty(manifest)?)
}

/// Write a small file in place, atomically and durably (temporary name, sync, rename, sync
/// of the folder): outside the output staging, for the files a killed run must leave behind.
fn write_in_place(path: &Path, text: &str) -> Result<()> {
    use std::io::Write as _;
    let tmp = path.with_extension("tmp");
    (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)?;
        if let Some(parent) = path.parent() {
            std::fs::File::open(parent)?.sync_all()?;
        }
        Ok(())
    })()
    .with_context(|| format!("cannot write {}", path.display()))
}

/// `results.csv` and `results.parquet` (staged; committed by the caller).
fn write_results(dir: &Path, study_like: &impl Columns, rows: &[StudyRow]) -> Result<()> {
    let (params, outputs) = study_like.columns();
    let mut text = journal::record(&header(params, outputs));
    for row in rows {
        text.push_str(&format_row(row));
    }
    crate::table::write_text(&dir.join(RESULTS_CSV), &text)?;
    columnar::write_parquet(&dir.join(RESULTS_PARQUET), params, outputs, rows)
}

/// The parameter and output column names of a study (or of a merged manifest).
trait Columns {
    fn columns(&self) -> (&[String], &[String]);
}

impl Columns for Study {
    fn columns(&self) -> (&[String], &[String]) {
        (self.paths(), self.output_columns())
    }
}

impl Columns for Manifest {
    fn columns(&self) -> (&[String], &[String]) {
        (&self.params, &self.outputs)
    }
}

/// Print the summary of a run or a merge: counts by status, files.
fn report(dir: &Path, rows: &[StudyRow], mut summary: serde_json::Value, json: bool) -> Result<()> {
    let count = |s: PointStatus| rows.iter().filter(|r| r.status == s).count();
    let (ok, unresolved, failed) = (
        count(PointStatus::Ok),
        count(PointStatus::Unresolved),
        count(PointStatus::Failed),
    );
    summary["ok"] = json!(ok);
    summary["unresolved"] = json!(unresolved);
    summary["failed"] = json!(failed);
    summary["results_csv"] = json!(dir.join(RESULTS_CSV).display().to_string());
    summary["results_parquet"] = json!(dir.join(RESULTS_PARQUET).display().to_string());
    if json {
        return emit(&format!("{}\n", serde_json::to_string_pretty(&summary)?));
    }
    let mut text = format!(
        "{} points: {ok} ok, {unresolved} unresolved, {failed} failed\n",
        rows.len()
    );
    if let Some(w) = summary["wall_time_s"].as_f64() {
        text.push_str(&format!(
            "computed {} points in {w:.1} s ({} resumed from the journal)\n",
            summary["computed"], summary["resumed"]
        ));
    }
    text.push_str(&format!(
        "wrote {} and {}\n",
        dir.join(RESULTS_CSV).display(),
        dir.join(RESULTS_PARQUET).display()
    ));
    emit(&text)
}

/// `flexwing study merge DIR...`: join the finished shards of one study.
fn merge(args: &StudyMergeArgs, out: &Path) -> Result<()> {
    let out_canonical = std::fs::canonicalize(out).ok();
    let mut first: Option<(PathBuf, Manifest)> = None;
    let mut seen_shards: BTreeMap<String, PathBuf> = BTreeMap::new();
    let mut rows: BTreeMap<usize, StudyRow> = BTreeMap::new();
    for dir in &args.dirs {
        if std::fs::canonicalize(dir).ok() == out_canonical && out_canonical.is_some() {
            bail!(
                "--out: {} is one of the folders to merge; choose another --out folder",
                dir.display()
            );
        }
        let mpath = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&mpath).map_err(|e| {
            anyhow!(
                "{}: cannot read the manifest of a study run ({e}); is {} the --out folder of \
                 `flexwing study`?",
                mpath.display(),
                dir.display()
            )
        })?;
        let m: Manifest = serde_json::from_str(&text)
            .map_err(|e| anyhow!("{}: not a study manifest: {e}", mpath.display()))?;
        if let Some((d0, m0)) = &first {
            let count = |m: &Manifest| Shard::parse(&m.shard).map(|s| s.count).ok();
            if count(&m) != count(m0) {
                bail!(
                    "{} is shard {} and {} is shard {}: merge the shards of one split",
                    d0.display(),
                    m0.shard,
                    dir.display(),
                    m.shard
                );
            }
            if m.fingerprint != m0.fingerprint {
                bail!(
                    "{} and {} are runs of different studies (fingerprints {} and {})",
                    d0.display(),
                    dir.display(),
                    m0.fingerprint,
                    m.fingerprint
                );
            }
        }
        if let Some(other) = seen_shards.insert(m.shard.clone(), dir.clone()) {
            bail!(
                "{} and {} are both shard {}",
                other.display(),
                dir.display(),
                m.shard
            );
        }
        let shard =
            Shard::parse(&m.shard).map_err(|e| anyhow!("{}: shard: {e}", mpath.display()))?;
        let jpath = dir.join(journal::JOURNAL);
        let content = journal::read(&jpath)?;
        let mut count = 0;
        for (line_no, line) in &content.lines {
            let row = parse_row(line, m.params.len(), m.outputs.len())
                .map_err(|e| anyhow!("{}: line {line_no}: {e}", jpath.display()))?;
            if !shard.contains(row.index) || row.index >= m.points {
                bail!(
                    "{}: line {line_no}: point {} is not in shard {shard}",
                    jpath.display(),
                    row.index
                );
            }
            if rows.insert(row.index, row).is_none() {
                count += 1;
            }
        }
        if count != m.shard_points {
            bail!(
                "{}: shard {shard} has {count} of its {} points finished; run it again with \
                 the same --out to finish it (it resumes), then merge",
                dir.display(),
                m.shard_points
            );
        }
        if first.is_none() {
            first = Some((dir.clone(), m));
        }
    }
    let Some((_, m)) = first else {
        bail!("give the output folders of the shards to merge");
    };
    if rows.len() != m.points {
        let n = Shard::parse(&m.shard).map(|s| s.count).unwrap_or(0);
        bail!(
            "the folders hold {} of the study's {} points: give the folders of all {n} shards",
            rows.len(),
            m.points
        );
    }
    let rows: Vec<StudyRow> = rows.into_values().collect();
    write_results(out, &m, &rows)?;
    crate::table::commit_outputs()?;
    report(
        out,
        &rows,
        json!({
            "study": m.study,
            "deck": m.deck,
            "shards": args.dirs.len(),
            "points": m.points,
        }),
        args.json,
    )
}
