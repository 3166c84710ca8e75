//! Result output helpers: CSV files and aligned Markdown tables, and the one way every output
//! file is written ([`write_output`]).
//!
//! Output integrity. A run holds its output folder ([`OutputSession::begin`], before any work):
//!
//! * a lock file `.flexwing.lock`, created with `create_new` (pid, process start time, command
//!   line), refuses a second concurrent run on the same folder and names the other run; a lock
//!   left by a run that no longer exists (killed) is taken over;
//! * every file of the run is written into a staging folder `.flexwing-staging-PID` inside the
//!   output folder (same file system), synced, and only [`commit_outputs`] moves the whole set
//!   into place: it first writes a journal `.flexwing-commit` naming the files, then renames them
//!   one by one (each rename is atomic), then removes the journal. A run that dies before the
//!   journal leaves the old files untouched; one that dies during the renames is rolled forward
//!   by the next run on the folder (which finds the journal), so the folder ends with the
//!   complete new set; a failed run discards its staging folder;
//! * an output file that is a symbolic link is refused (never written through);
//! * outside a session (unit tests, other folders) a file is written to a temporary name in its
//!   own folder and renamed when complete.
//!
//! CSV files use `,` as separator, `\n` line endings and RFC 4180 quoting
//! (a field containing a comma, a double quote, CR or LF is wrapped in double
//! quotes, inner quotes doubled). Numbers are written with the shortest
//! representation that parses back to the identical `f64`.

use std::fmt::Write as _;
use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use anyhow::{anyhow, bail, Context, Result};

/// Write a numeric CSV file: one header line, then one line per row.
///
/// Every value is written losslessly (shortest round-trip form: plain
/// decimal for magnitudes in `[1e-4, 1e15)`, otherwise scientific such as
/// `1.5e-7`; `NaN`, `inf`, `-inf` for non-finite values), so reading the file
/// back gives bit-identical numbers. Header fields are quoted as needed.
///
/// It is an error if the header is empty or if any row does not have exactly
/// `header.len()` values; in that case nothing is written.
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<()> {
    check_shape(header, rows.iter().map(Vec::len))?;
    write_lines(
        path,
        header,
        rows.iter()
            .map(|row| row.iter().map(|&v| format_f64(v)).collect::<Vec<_>>()),
    )
}

/// Write a CSV file of text fields: one header line, then one line per row.
///
/// Fields (and header names) containing a comma, a double quote, CR or LF are
/// quoted, with inner quotes doubled. It is an error if the header is empty or
/// if any row does not have exactly `header.len()` fields; in that case
/// nothing is written.
pub fn write_csv_strings(path: &Path, header: &[&str], rows: &[Vec<String>]) -> Result<()> {
    check_shape(header, rows.iter().map(Vec::len))?;
    write_lines(path, header, rows.iter().map(|row| row.as_slice()))
}

/// Render an aligned GitHub-flavoured Markdown table, e.g. for terminal
/// reports. Every line, including the last, ends with `\n`.
///
/// Columns are padded to a common width (counted in `char`s); a column whose
/// non-empty cells all parse as numbers is right-aligned (`---:`), other
/// columns are left-aligned. `|` in cells is escaped as `\|` and line breaks
/// become spaces. Rows shorter than the widest row (or header) are padded
/// with empty cells, and extra columns get an empty header. An empty header
/// with no rows gives an empty string.
pub fn markdown_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let ncols = rows
        .iter()
        .map(Vec::len)
        .chain([header.len()])
        .max()
        .unwrap_or(0);
    if ncols == 0 {
        return String::new();
    }
    let pad_row = |cells: Vec<String>| -> Vec<String> {
        let mut cells = cells;
        cells.resize(ncols, String::new());
        cells
    };
    let head = pad_row(header.iter().map(|h| md_escape(h)).collect());
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| pad_row(r.iter().map(|c| md_escape(c)).collect()))
        .collect();

    let width = |s: &str| s.chars().count();
    let widths: Vec<usize> = (0..ncols)
        .map(|c| {
            body.iter()
                .map(|r| width(&r[c]))
                .chain([width(&head[c]), 3])
                .max()
                .unwrap_or(3)
        })
        .collect();
    let numeric: Vec<bool> = (0..ncols)
        .map(|c| {
            let mut cells = body.iter().map(|r| r[c].trim()).filter(|s| !s.is_empty());
            let mut any = false;
            let all = cells.all(|s| {
                any = true;
                s.parse::<f64>().is_ok()
            });
            any && all
        })
        .collect();

    let mut out = String::new();
    let push_row = |out: &mut String, cells: &[String]| {
        out.push('|');
        for (c, cell) in cells.iter().enumerate() {
            let fill = widths[c] - width(cell);
            let _ = if numeric[c] {
                write!(out, " {}{} |", " ".repeat(fill), cell)
            } else {
                write!(out, " {}{} |", cell, " ".repeat(fill))
            };
        }
        out.push('\n');
    };
    push_row(&mut out, &head);
    out.push('|');
    for c in 0..ncols {
        if numeric[c] {
            out.push_str(&"-".repeat(widths[c] + 1));
            out.push_str(":|");
        } else {
            out.push_str(&"-".repeat(widths[c] + 2));
            out.push('|');
        }
    }
    out.push('\n');
    for row in &body {
        push_row(&mut out, row);
    }
    out
}

/// Lossless, compact text form of an `f64`.
pub fn format_f64(v: f64) -> String {
    if !v.is_finite() || v == 0.0 || (1e-4..1e15).contains(&v.abs()) {
        // `Display` is the shortest round-trip form and never uses an
        // exponent; it prints NaN / inf / -inf and keeps the sign of -0.
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Quote a CSV field if needed.
pub fn csv_field(field: &str) -> std::borrow::Cow<'_, str> {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\"")).into()
    } else {
        field.into()
    }
}

fn md_escape(cell: &str) -> String {
    cell.replace("\r\n", " ")
        .replace(['\n', '\r'], " ")
        .replace('|', "\\|")
}

fn check_shape(header: &[&str], lens: impl Iterator<Item = usize>) -> Result<()> {
    if header.is_empty() {
        bail!("CSV header must not be empty");
    }
    for (i, len) in lens.enumerate() {
        if len != header.len() {
            bail!(
                "CSV row {i} has {len} fields but the header has {} ({})",
                header.len(),
                header.join(",")
            );
        }
    }
    Ok(())
}

fn write_lines<R, S>(path: &Path, header: &[&str], rows: impl Iterator<Item = R>) -> Result<()>
where
    R: AsRef<[S]>,
    S: AsRef<str>,
{
    write_output(path, |tmp| {
        let io = || -> std::io::Result<()> {
            let mut w = BufWriter::new(File::create(tmp)?);
            write_record(&mut w, header)?;
            for row in rows {
                write_record(&mut w, row.as_ref())?;
            }
            w.flush()
        };
        io().with_context(|| format!("writing CSV file {}", path.display()))
    })
}

/// Write a text file (e.g. a report) through [`write_output`].
#[allow(dead_code)] // for REPORT.md (reproduce) and other text outputs
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    write_output(path, |tmp| {
        fs::write(tmp, text).with_context(|| format!("cannot write {}", path.display()))
    })
}

/// A numeric CSV file written row by row (a time history that need not fit in memory), through
/// [`write_output`]: the file appears under its name only when [`CsvStream::finish`] is called.
pub struct CsvStream {
    path: PathBuf,
    pending: Option<Pending>,
    writer: Option<BufWriter<File>>,
    columns: usize,
    rows: usize,
}

impl CsvStream {
    /// Start the file with its header.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self> {
        check_shape(header, std::iter::empty())?;
        let pending = Pending::new(path)?;
        let file = File::create(&pending.tmp)
            .with_context(|| format!("writing CSV file {}", path.display()))?;
        let mut stream = Self {
            path: path.to_owned(),
            pending: Some(pending),
            writer: Some(BufWriter::new(file)),
            columns: header.len(),
            rows: 0,
        };
        stream.record(header)?;
        Ok(stream)
    }

    /// Append one row of exactly as many values as the header has names.
    pub fn push(&mut self, row: &[f64]) -> Result<()> {
        if row.len() != self.columns {
            bail!(
                "CSV row {} has {} fields but the header has {}",
                self.rows,
                row.len(),
                self.columns
            );
        }
        let fields: Vec<String> = row.iter().map(|&v| format_f64(v)).collect();
        self.record(&fields)?;
        self.rows += 1;
        Ok(())
    }

    fn record<S: AsRef<str>>(&mut self, fields: &[S]) -> Result<()> {
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| anyhow!("CSV file {} is already finished", self.path.display()))?;
        write_record(w, fields).with_context(|| format!("writing CSV file {}", self.path.display()))
    }

    /// Flush, sync and put the file in place (or into the run's staging folder).
    pub fn finish(mut self) -> Result<()> {
        if let Some(mut w) = self.writer.take() {
            w.flush()
                .with_context(|| format!("writing CSV file {}", self.path.display()))?;
        }
        match self.pending.take() {
            Some(p) => p.complete(),
            None => Ok(()),
        }
    }
}

impl Drop for CsvStream {
    fn drop(&mut self) {
        // Not finished: the temporary file is not a result.
        if let Some(p) = self.pending.take() {
            let _ = fs::remove_file(&p.tmp);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Output integrity: one writer for every file, staging, lock, commit

/// Lock file of an output folder.
const LOCK_NAME: &str = ".flexwing.lock";
/// Journal of a commit in progress.
const JOURNAL_NAME: &str = ".flexwing-commit";
/// Prefix of a run's staging folder (followed by its pid).
const STAGING_PREFIX: &str = ".flexwing-staging-";

/// Write one output file: `write` gets a path to write the complete file to (a temporary name
/// in the same folder, or the run's staging folder, with the same extension), and only a
/// complete, synced file takes the name `path`. Refuses a `path` that is a symbolic link or a
/// folder. Every file the CLI writes (CSV, plots, reports) goes through here.
pub fn write_output(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let result = (|| {
        let pending = Pending::new(path)?;
        if let Err(e) = write(&pending.tmp) {
            let _ = fs::remove_file(&pending.tmp);
            return Err(e);
        }
        pending.complete()
    })();
    match &result {
        Ok(()) => WRITTEN
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(path.to_owned()),
        Err(_) => WRITE_FAILED.store(true, Ordering::SeqCst),
    }
    result
}

/// Every output file this process wrote, in order.
static WRITTEN: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The output files this process has written so far, in the order they were written.
pub fn written_files() -> Vec<PathBuf> {
    WRITTEN.lock().unwrap_or_else(|e| e.into_inner()).clone()
}

/// Set when any output file of this process could not be written: the set is incomplete.
static WRITE_FAILED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether every output file written so far was completed.
pub fn writes_succeeded() -> bool {
    !WRITE_FAILED.load(Ordering::SeqCst)
}

/// A file being written: where it goes, and where it is written meanwhile.
struct Pending {
    path: PathBuf,
    tmp: PathBuf,
    session: Option<Arc<SessionState>>,
}

impl Pending {
    fn new(path: &Path) -> Result<Self> {
        refuse_link_or_dir(path)?;
        let name = path
            .file_name()
            .ok_or_else(|| anyhow!("output path {} has no file name", path.display()))?;
        if let Some(session) = session_for(path) {
            let tmp = session.staging.join(name);
            return Ok(Self {
                path: path.to_owned(),
                tmp,
                session: Some(session),
            });
        }
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let stem = Path::new(name)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let ext = Path::new(name)
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        let tmp_name = format!(
            ".{stem}.flexwing-tmp-{}-{}{ext}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        );
        let tmp = path.with_file_name(tmp_name);
        Ok(Self {
            path: path.to_owned(),
            tmp,
            session: None,
        })
    }

    /// Sync the written file, then rename it into place or record it for the commit.
    fn complete(self) -> Result<()> {
        let synced = File::open(&self.tmp).and_then(|f| f.sync_all());
        if let Err(e) = synced {
            let _ = fs::remove_file(&self.tmp);
            return Err(e).with_context(|| format!("cannot write {}", self.path.display()));
        }
        test_delay();
        match &self.session {
            Some(session) => {
                let name = self
                    .tmp
                    .file_name()
                    .map(|n| n.to_owned())
                    .unwrap_or_default();
                let mut staged = session.staged.lock().unwrap_or_else(|e| e.into_inner());
                if !staged.contains(&name) {
                    staged.push(name);
                }
                Ok(())
            }
            None => {
                refuse_link_or_dir(&self.path)?;
                fs::rename(&self.tmp, &self.path).map_err(|e| {
                    let _ = fs::remove_file(&self.tmp);
                    anyhow!("cannot write {}: {e}", self.path.display())
                })
            }
        }
    }
}

/// An output file must not be a symbolic link (it would be written through, possibly outside
/// the output folder) nor a folder.
fn refuse_link_or_dir(path: &Path) -> Result<()> {
    match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => bail!(
            "refusing to write {}: it is a symbolic link (flexwing never writes through links; \
             remove it or choose another --out folder)",
            path.display()
        ),
        Ok(m) if m.is_dir() => bail!(
            "cannot write {}: a folder of that name is in the way",
            path.display()
        ),
        _ => Ok(()),
    }
}

/// Testing hook: `FLEXWING_TEST_WRITE_DELAY_MS` makes every completed output file and every
/// commit rename wait that long, so that a test can kill a run while it writes.
fn test_delay() {
    static DELAY: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    let ms = *DELAY.get_or_init(|| {
        std::env::var("FLEXWING_TEST_WRITE_DELAY_MS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    });
    if ms > 0 {
        std::thread::sleep(std::time::Duration::from_millis(ms));
    }
}

/// The text of an output file written by this run: from the staging folder while its session
/// has not committed it yet, else from `path`. `None` if there is no such file.
pub fn read_output(path: &Path) -> Option<String> {
    if let (Some(session), Some(name)) = (session_for(path), path.file_name()) {
        let staged = session
            .staged
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .contains(&name.to_owned());
        if staged {
            return fs::read_to_string(session.staging.join(name)).ok();
        }
    }
    fs::read_to_string(path).ok()
}

/// The state of the output session of this process.
struct SessionState {
    /// The output folder, canonical.
    dir: PathBuf,
    staging: PathBuf,
    staged: Mutex<Vec<std::ffi::OsString>>,
}

static SESSION: Mutex<Option<Arc<SessionState>>> = Mutex::new(None);

/// The session whose folder holds `path`, if any.
fn session_for(path: &Path) -> Option<Arc<SessionState>> {
    let session = SESSION.lock().unwrap_or_else(|e| e.into_inner()).clone()?;
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let parent = fs::canonicalize(parent).ok()?;
    (parent == session.dir).then_some(session)
}

/// The output folder of a run, held from before any work until the run ends: lock, staging,
/// commit. Dropping it without [`commit_outputs`] discards what was staged and releases the
/// lock.
pub struct OutputSession {
    lock: PathBuf,
    state: Arc<SessionState>,
}

impl OutputSession {
    /// Create `dir` if needed, check that it is writable, lock it against another run, finish
    /// an interrupted commit of an earlier run, and start staging. `command` is recorded in
    /// the lock file (shown to a second run).
    pub fn begin(dir: &Path, command: &str) -> Result<Self> {
        fs::create_dir_all(dir)
            .with_context(|| format!("--out: cannot create output folder {}", dir.display()))?;
        let canonical = fs::canonicalize(dir)
            .with_context(|| format!("--out: cannot resolve output folder {}", dir.display()))?;
        if !canonical.is_dir() {
            bail!("--out: {} is not a folder", dir.display());
        }
        let lock = canonical.join(LOCK_NAME);
        acquire_lock(&lock, dir, command)?;
        let result = (|| -> Result<SessionState> {
            recover(&canonical)?;
            remove_stale_staging(&canonical);
            let staging = canonical.join(format!("{STAGING_PREFIX}{}", std::process::id()));
            fs::create_dir(&staging).with_context(|| {
                format!(
                    "--out: output folder {} is not writable (cannot create {})",
                    dir.display(),
                    staging.display()
                )
            })?;
            Ok(SessionState {
                dir: canonical.clone(),
                staging,
                staged: Mutex::new(Vec::new()),
            })
        })();
        let state = match result {
            Ok(s) => Arc::new(s),
            Err(e) => {
                let _ = fs::remove_file(&lock);
                return Err(e);
            }
        };
        *SESSION.lock().unwrap_or_else(|e| e.into_inner()) = Some(state.clone());
        Ok(Self { lock, state })
    }
}

impl Drop for OutputSession {
    fn drop(&mut self) {
        let mut active = SESSION.lock().unwrap_or_else(|e| e.into_inner());
        if active.as_ref().is_some_and(|s| Arc::ptr_eq(s, &self.state)) {
            *active = None;
        }
        drop(active);
        let _ = fs::remove_dir_all(&self.state.staging);
        let _ = fs::remove_file(&self.lock);
    }
}

/// Move every file staged so far into the output folder, as one set (journal, renames,
/// journal removed). Without an active session this does nothing (files were written in
/// place already).
pub fn commit_outputs() -> Result<()> {
    let Some(session) = SESSION.lock().unwrap_or_else(|e| e.into_inner()).clone() else {
        return Ok(());
    };
    let names: Vec<std::ffi::OsString> =
        std::mem::take(&mut *session.staged.lock().unwrap_or_else(|e| e.into_inner()));
    if names.is_empty() {
        return Ok(());
    }
    for name in &names {
        refuse_link_or_dir(&session.dir.join(name))?;
    }
    let staging_name = session
        .staging
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut journal = format!("staging {staging_name}\n");
    for name in &names {
        let Some(text) = name.to_str() else {
            bail!("output file name {name:?} is not UTF-8");
        };
        journal.push_str(text);
        journal.push('\n');
    }
    // The journal itself appears atomically: written aside, synced, renamed.
    let journal_path = session.dir.join(JOURNAL_NAME);
    let tmp = session.staging.join(JOURNAL_NAME);
    (|| -> std::io::Result<()> {
        let mut f = File::create(&tmp)?;
        f.write_all(journal.as_bytes())?;
        f.sync_all()?;
        fs::rename(&tmp, &journal_path)
    })()
    .with_context(|| format!("cannot write the commit journal {}", journal_path.display()))?;
    sync_dir(&session.dir);
    for name in &names {
        test_delay();
        let from = session.staging.join(name);
        let to = session.dir.join(name);
        fs::rename(&from, &to)
            .with_context(|| format!("cannot move {} into place", to.display()))?;
    }
    sync_dir(&session.dir);
    fs::remove_file(&journal_path)
        .with_context(|| format!("cannot remove {}", journal_path.display()))?;
    Ok(())
}

/// Sync a folder's entries (renames) to disk where the platform allows it.
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Take the lock file with `create_new`; a lock of a run that no longer exists is taken over.
fn acquire_lock(lock: &Path, dir: &Path, command: &str) -> Result<()> {
    let me = std::process::id();
    let content = format!(
        "pid {me}\nstart {}\ncommand {command}\n",
        process_start(me).unwrap_or_default()
    );
    for _attempt in 0..2 {
        match OpenOptions::new().write(true).create_new(true).open(lock) {
            Ok(mut f) => {
                f.write_all(content.as_bytes())
                    .and_then(|()| f.sync_all())
                    .with_context(|| format!("--out: cannot write the lock {}", lock.display()))?;
                return Ok(());
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                if fs::symlink_metadata(lock).is_ok_and(|m| m.file_type().is_symlink()) {
                    bail!(
                        "--out: {} is a symbolic link; remove it (flexwing's lock file is a plain file)",
                        lock.display()
                    );
                }
                let text = fs::read_to_string(lock).unwrap_or_default();
                match lock_owner(&text) {
                    Some((pid, start)) if owner_alive(pid, &start) => bail!(
                        "--out: output folder {} is in use by another flexwing run (pid {pid}, \
                         `{}`); wait for it to finish or choose another --out folder (if no such \
                         run exists, remove {})",
                        dir.display(),
                        text.lines()
                            .find_map(|l| l.strip_prefix("command "))
                            .unwrap_or("?"),
                        lock.display()
                    ),
                    Some(_) => {
                        // Stale: its run is gone. Remove it and try once more.
                        let _ = fs::remove_file(lock);
                    }
                    None if can_check_processes() => {
                        let _ = fs::remove_file(lock);
                    }
                    None => bail!(
                        "--out: output folder {} has a lock file {} that flexwing cannot read; \
                         if no other run uses the folder, remove it",
                        dir.display(),
                        lock.display()
                    ),
                }
            }
            Err(e) => {
                return Err(anyhow!(
                    "--out: output folder {} is not writable: {e}",
                    dir.display()
                ))
            }
        }
    }
    bail!(
        "--out: output folder {} was locked by another flexwing run just now; choose another \
         --out folder",
        dir.display()
    )
}

/// Pid and start time recorded in a lock file.
fn lock_owner(text: &str) -> Option<(u32, String)> {
    let pid = text
        .lines()
        .find_map(|l| l.strip_prefix("pid "))?
        .trim()
        .parse()
        .ok()?;
    let start = text
        .lines()
        .find_map(|l| l.strip_prefix("start "))
        .unwrap_or("")
        .trim()
        .to_owned();
    Some((pid, start))
}

/// Whether processes can be looked up (`/proc`).
fn can_check_processes() -> bool {
    Path::new("/proc/self/stat").exists()
}

/// Start time of a process in clock ticks since boot (`/proc/PID/stat`, field 22), which tells
/// a live owner from a recycled pid.
fn process_start(pid: u32) -> Option<String> {
    let stat = fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may contain spaces.
    let after = &stat[stat.rfind(')')? + 1..];
    after.split_whitespace().nth(19).map(str::to_owned)
}

/// Whether the run that wrote a lock still exists. Without `/proc` it is assumed to.
fn owner_alive(pid: u32, start: &str) -> bool {
    if !can_check_processes() {
        return true;
    }
    match process_start(pid) {
        None => false,
        Some(now) => start.is_empty() || now == start,
    }
}

/// Finish a commit that an earlier run left half done: move the staged files its journal
/// names into place (they were complete before the journal was written).
fn recover(dir: &Path) -> Result<()> {
    let journal_path = dir.join(JOURNAL_NAME);
    let Ok(text) = fs::read_to_string(&journal_path) else {
        return Ok(());
    };
    let mut lines = text.lines();
    let staging = lines
        .next()
        .and_then(|l| l.strip_prefix("staging "))
        .filter(|n| n.starts_with(STAGING_PREFIX) && !n.contains('/') && !n.contains(".."));
    if let Some(staging) = staging {
        let staging = dir.join(staging);
        for name in lines.filter(|n| !n.is_empty() && !n.contains('/') && !n.starts_with('.')) {
            let from = staging.join(name);
            let to = dir.join(name);
            if from.exists() {
                refuse_link_or_dir(&to)?;
                fs::rename(&from, &to).with_context(|| {
                    format!("cannot finish the interrupted commit of {}", to.display())
                })?;
            }
        }
        let _ = fs::remove_dir_all(&staging);
        eprintln!(
            "note: finished writing the output files of an earlier run in {} that was \
             interrupted while moving them into place",
            dir.display()
        );
    }
    sync_dir(dir);
    fs::remove_file(&journal_path)
        .with_context(|| format!("cannot remove {}", journal_path.display()))
}

/// Remove staging folders of earlier runs (under the lock, none is in use).
fn remove_stale_staging(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        if entry
            .file_name()
            .to_string_lossy()
            .starts_with(STAGING_PREFIX)
        {
            let _ = fs::remove_dir_all(entry.path());
        }
    }
}

fn write_record<W: Write, S: AsRef<str>>(w: &mut W, fields: &[S]) -> std::io::Result<()> {
    for (i, f) in fields.iter().enumerate() {
        if i > 0 {
            w.write_all(b",")?;
        }
        w.write_all(csv_field(f.as_ref()).as_bytes())?;
    }
    w.write_all(b"\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_support::TempDir;

    /// Minimal RFC 4180 reader used to check what the writers produce.
    fn parse_csv(text: &str) -> Vec<Vec<String>> {
        let mut records = Vec::new();
        let mut record = Vec::new();
        let mut field = String::new();
        let mut chars = text.chars().peekable();
        let mut quoted = false;
        while let Some(c) = chars.next() {
            match (quoted, c) {
                (true, '"') if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                (true, '"') => quoted = false,
                (true, c) => field.push(c),
                (false, '"') if field.is_empty() => quoted = true,
                (false, ',') => record.push(std::mem::take(&mut field)),
                (false, '\n') => {
                    record.push(std::mem::take(&mut field));
                    records.push(std::mem::take(&mut record));
                }
                (false, c) => field.push(c),
            }
        }
        assert!(
            field.is_empty() && record.is_empty(),
            "missing final newline"
        );
        records
    }

    #[test]
    fn csv_round_trip_is_bit_exact() {
        let dir = TempDir::new("roundtrip");
        let path = dir.path("data.csv");
        let rows = vec![
            vec![0.0, -0.0, 1.0, -2.5],
            vec![0.1, 1.0 / 3.0, std::f64::consts::PI, -1e-300],
            vec![1e-4, 9.99e-5, 1e15, 123_456_789_012_345.6],
            vec![f64::MAX, f64::MIN_POSITIVE, 5e-324, -7.25e22],
            vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 42.0],
        ];
        write_csv(&path, &["a", "b", "c", "d"], &rows).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let records = parse_csv(&text);
        assert_eq!(records[0], ["a", "b", "c", "d"]);
        assert_eq!(records.len(), rows.len() + 1);
        for (row, rec) in rows.iter().zip(&records[1..]) {
            assert_eq!(rec.len(), row.len());
            for (&v, s) in row.iter().zip(rec) {
                let back: f64 = s.parse().unwrap();
                if v.is_nan() {
                    assert!(back.is_nan(), "{s}");
                } else {
                    assert_eq!(back.to_bits(), v.to_bits(), "{v} written as {s}");
                }
            }
        }
        // Compact forms, no absurdly long decimals.
        assert!(text.contains(",-1e-300\n"), "{text}");
        assert!(text.contains("0.1,"), "{text}");
        assert!(text.lines().all(|l| l.len() < 120), "{text}");
    }

    #[test]
    fn csv_strings_are_quoted_when_needed() {
        let dir = TempDir::new("quote");
        let path = dir.path("text.csv");
        let rows = vec![
            vec![
                "plain".to_string(),
                "a,b".to_string(),
                "say \"hi\"".to_string(),
            ],
            vec![
                "line\nbreak".to_string(),
                String::new(),
                " spaced ".to_string(),
            ],
        ];
        write_csv_strings(&path, &["name", "list, of", "quote"], &rows).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "name,\"list, of\",quote\n\
             plain,\"a,b\",\"say \"\"hi\"\"\"\n\
             \"line\nbreak\",, spaced \n"
        );
        let records = parse_csv(&text);
        assert_eq!(records[1], rows[0]);
        assert_eq!(records[2], rows[1]);
    }

    #[test]
    fn row_length_mismatch_is_an_error_and_writes_nothing() {
        let dir = TempDir::new("mismatch");
        let path = dir.path("bad.csv");
        let err = write_csv(&path, &["a", "b"], &[vec![1.0, 2.0], vec![3.0]]).unwrap_err();
        assert!(err.to_string().contains("row 1 has 1 fields"), "{err}");
        assert!(!path.exists());
        let err = write_csv_strings(&path, &["a"], &[vec!["x".into(), "y".into()]]).unwrap_err();
        assert!(err.to_string().contains("row 0 has 2 fields"), "{err}");
        assert!(!path.exists());
        assert!(write_csv(&path, &[], &[]).is_err());
    }

    #[test]
    fn empty_rows_write_only_the_header() {
        let dir = TempDir::new("empty");
        let path = dir.path("h.csv");
        write_csv(&path, &["speed", "g"], &[]).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "speed,g\n");
    }

    #[test]
    fn missing_directory_reports_the_path() {
        let dir = TempDir::new("nodir");
        let path = dir.path("no/such/dir/x.csv");
        let err = write_csv(&path, &["a"], &[vec![1.0]]).unwrap_err();
        assert!(format!("{err:#}").contains("x.csv"), "{err:#}");
    }

    #[test]
    fn markdown_table_is_aligned() {
        let rows = vec![
            vec!["bending 1".to_string(), "3.5".to_string(), "ok".to_string()],
            vec![
                "torsion".to_string(),
                "12.25".to_string(),
                "a|b".to_string(),
            ],
            vec!["x".to_string(), "-1e-3".to_string(), String::new()],
        ];
        let t = markdown_table(&["mode", "f [Hz]", "note"], &rows);
        let expected = "\
| mode      | f [Hz] | note |
|-----------|-------:|------|
| bending 1 |    3.5 | ok   |
| torsion   |  12.25 | a\\|b |
| x         |  -1e-3 |      |
";
        assert_eq!(t, expected, "\n{t}");
        let widths: Vec<usize> = t.lines().map(|l| l.chars().count()).collect();
        assert!(widths.windows(2).all(|w| w[0] == w[1]), "{widths:?}");
    }

    #[test]
    fn markdown_table_ragged_and_empty() {
        assert_eq!(markdown_table(&[], &[]), "");
        let t = markdown_table(&["a"], &[vec!["1".into(), "extra".into()], vec![]]);
        assert_eq!(
            t,
            "|   a |       |\n|----:|-------|\n|   1 | extra |\n|     |       |\n"
        );
        let t = markdown_table(&["só", "b"], &[vec!["ünï".into(), "multi\nline".into()]]);
        let widths: Vec<usize> = t.lines().map(|l| l.chars().count()).collect();
        assert!(widths.windows(2).all(|w| w[0] == w[1]), "{t}");
        assert!(t.contains("multi line"));
    }
}
