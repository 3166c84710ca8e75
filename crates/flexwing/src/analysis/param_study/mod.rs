//! Parameter studies: one analysis at every point of a design over deck numbers.
//!
//! A study file (TOML, `docs/study.md`) names a deck, fixed `--set` overrides, a design (a
//! grid, a list or a Latin hypercube over any deck paths that hold numbers) and one analysis
//! (static, modes, flutter, trim). [`StudySpec::from_toml`] checks the file;
//! [`Study::new`] checks it against the deck (every path, every point's deck) before anything
//! runs; [`Study::run_point`] computes one point, a pure function of the study and the index,
//! so a point gives the same row on any thread, in any process, in any order. That is what
//! makes runs deterministic, resumable and shardable ([`Shard`]); [`Study::run`] runs a set
//! of points on a rayon pool and hands each row over as soon as it is done. The library reads
//! and writes no files: the CLI streams the rows to disk.
//!
//! ```
//! use flexwing::param_study::{Study, StudySpec};
//!
//! let spec = StudySpec::from_toml(
//!     r#"
//!     [design]
//!     type = "grid"
//!     params = [{ path = "wing.section.EI2", values = [1.0e4, 2.0e4] }]
//!     [analysis]
//!     type = "modes"
//!     count = 1
//!     "#,
//!     "study.toml",
//! )?;
//! let study = Study::new(spec, None)?;
//! let row = study.run_point(1);
//! // First flatwise bending of the 8-element Patil wing at its own EI2 = 2e4 N m^2: the
//! // paper's Table 2 gives 2.247 rad/s.
//! assert_eq!(study.points()[1], vec![2.0e4]);
//! assert!((row.outputs[0].unwrap() - 2.247).abs() < 5e-4);
//! # Ok::<(), flexwing::param_study::StudyError>(())
//! ```

mod design;
mod point;
mod spec;

use std::fmt;

pub use design::{Design, GridAxis, LhsRange};
pub use spec::{StudySpec, MAX_MODES, MAX_POINTS, MAX_SWEEP_SPEEDS};

use crate::deck;

/// A study error: which file, which field, what is wrong; displays as `file: field: message`
/// like a [`deck::DeckError`].
#[derive(Debug, Clone, PartialEq)]
pub struct StudyError {
    /// The study file (or the deck file, for an error of the deck itself).
    pub file: String,
    /// Dotted path of the offending field (`design.params[0].path`), empty if none.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl StudyError {
    fn new(file: &str, field: &str, message: String) -> Self {
        Self {
            file: file.to_owned(),
            field: field.to_owned(),
            message,
        }
    }
}

impl fmt::Display for StudyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: {}: {}", self.file, self.field, self.message)
        }
    }
}

impl std::error::Error for StudyError {}

/// The analysis run at each point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Analysis {
    /// Nonlinear static equilibrium (with the airloads at the deck's flight condition, as
    /// `flexwing static`): the displacement of named key points.
    Static {
        /// The key points (None: every named point of the deck).
        points: Option<Vec<String>>,
    },
    /// The lowest natural frequencies.
    Modes {
        /// How many.
        count: usize,
        /// About the static equilibrium instead of the undeformed state.
        deformed: bool,
        /// With the airloads at the deck's flight condition.
        aero: bool,
    },
    /// A stability sweep over speed (as `flexwing flutter`): the first flutter onset and the
    /// first divergence onset.
    Flutter {
        /// First speed [m/s].
        from: f64,
        /// Last speed [m/s].
        to: f64,
        /// Step [m/s].
        step: f64,
        /// About the undeformed state (the paper's linear analysis).
        linear: bool,
        /// Structural modes tracked.
        modes: usize,
    },
    /// The trim of a free-flying aircraft (as `flexwing trim`).
    Trim {
        /// Flight speed [m/s] (None: the deck's).
        speed: Option<f64>,
    },
}

impl Analysis {
    /// The name used in the study file.
    pub fn name(&self) -> &'static str {
        match self {
            Analysis::Static { .. } => "static",
            Analysis::Modes { .. } => "modes",
            Analysis::Flutter { .. } => "flutter",
            Analysis::Trim { .. } => "trim",
        }
    }
}

/// How a point ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum PointStatus {
    /// Computed; `message` lists what went wrong on the way, if anything (e.g. failed speeds
    /// above the first instability).
    Ok,
    /// Computed, but the answer is not known: a flutter sweep whose failures leave room for a
    /// lower instability (the outputs are what was found).
    Unresolved,
    /// Not computed: `message` says why.
    Failed,
}

impl PointStatus {
    /// `ok`, `unresolved`, `failed`: the text of the CSV column.
    pub fn as_str(self) -> &'static str {
        match self {
            PointStatus::Ok => "ok",
            PointStatus::Unresolved => "unresolved",
            PointStatus::Failed => "failed",
        }
    }

    /// The status of its text.
    pub fn parse(text: &str) -> Option<Self> {
        [Self::Ok, Self::Unresolved, Self::Failed]
            .into_iter()
            .find(|s| s.as_str() == text)
    }
}

/// The result of one point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StudyRow {
    /// Point index (0-based, the design's order).
    pub index: usize,
    /// The value of each varied path.
    pub params: Vec<f64>,
    /// How it ended.
    pub status: PointStatus,
    /// One value per [`Study::output_columns`]; None where there is none (no flutter found, a
    /// failed point).
    pub outputs: Vec<Option<f64>>,
    /// Why it failed or is unresolved, or the problems of a point that succeeded; single line.
    pub message: String,
}

/// The slice `index` (1-based) of `count` of a study: the points whose index is
/// `index - 1` modulo `count` (interleaved, so that costly regions of a design spread over
/// the shards).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Shard {
    /// Which slice, 1..=count.
    pub index: usize,
    /// How many slices.
    pub count: usize,
}

impl Shard {
    /// The whole study.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Parse `I/N` (1 <= I <= N).
    pub fn parse(text: &str) -> Result<Self, String> {
        let bad = || format!("expected I/N with 1 <= I <= N (e.g. 2/8), got `{text}`");
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// Whether point `i` belongs to this shard.
    pub fn contains(&self, i: usize) -> bool {
        i % self.count == self.index - 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// A checked study over one deck: ready to run any point.
#[derive(Debug, Clone)]
pub struct Study {
    spec: StudySpec,
    deck_text: String,
    deck_name: String,
    paths: Vec<String>,
    /// Per path: the deck holds an integer there.
    integer: Vec<bool>,
    points: Vec<Vec<f64>>,
    columns: Vec<String>,
}

impl Study {
    /// Check `spec` against its deck (`deck`: its text and name; None for the built-in deck,
    /// the Patil wing, or the Patil aircraft for a trim): every varied path must hold a number
    /// of the deck after the fixed overrides, every point's deck must pass the deck's checks,
    /// and the analysis must suit the model. Nothing is solved.
    pub fn new(spec: StudySpec, deck: Option<(&str, &str)>) -> Result<Self, StudyError> {
        let (deck_text, deck_name) = match deck {
            Some((text, name)) => (text.to_owned(), name.to_owned()),
            None if matches!(spec.analysis, Analysis::Trim { .. }) => (
                deck::PATIL_AIRCRAFT.to_owned(),
                deck::PATIL_AIRCRAFT_NAME.to_owned(),
            ),
            None => (
                deck::PATIL_WING.to_owned(),
                deck::PATIL_WING_NAME.to_owned(),
            ),
        };
        let file = spec.file_name.clone();
        let err = |field: &str, message: String| StudyError::new(&file, field, message);
        // The deck with the fixed overrides alone.
        let base = deck::read_str(&deck_text, &deck_name, &spec.set)
            .and_then(|d| d.to_model().map(|m| (d, m)))
            .map_err(|e| err("set", format!("the deck with these overrides: {e}")))?;
        let paths = spec.design.paths();
        let mut integer = Vec::new();
        for (j, path) in paths.iter().enumerate() {
            let field = path_field(&spec.design, j);
            if paths[..j].contains(path) {
                return Err(err(&field, format!("`{path}` is varied twice")));
            }
            let (_, is_integer) = deck::number_and_kind_at(&deck_text, &deck_name, &spec.set, path)
                .map_err(|e| err(&field, format!("`{path}` is not a number of the deck: {e}")))?;
            integer.push(is_integer);
        }
        let points = spec.design.points();
        for (j, path) in paths.iter().enumerate() {
            if !integer[j] {
                continue;
            }
            if matches!(spec.design, Design::Lhs { .. }) {
                return Err(err(
                    &path_field(&spec.design, j),
                    format!(
                        "`{path}` is an integer of the deck; a Latin hypercube draws real \
                         values: use a grid or a list"
                    ),
                ));
            }
            if let Some(p) = points
                .iter()
                .find(|p| p[j].fract() != 0.0 || p[j].abs() > 1e15)
            {
                return Err(err(
                    &path_field(&spec.design, j),
                    format!("`{path}` is an integer of the deck, not {}", p[j]),
                ));
            }
        }
        point::check_analysis(&spec.analysis, &base.1, &base.0).map_err(|m| err("analysis", m))?;
        let columns = point::columns(&spec.analysis, &base.1);
        let study = Self {
            spec,
            deck_text,
            deck_name,
            paths,
            integer,
            points,
            columns,
        };
        // Every point's deck, before any point runs (meshing is cheap beside a solve).
        for i in 0..study.len() {
            if let Err(e) = study.deck_at(i).and_then(|d| d.to_model().map(|_| ())) {
                let values: Vec<String> = study
                    .paths
                    .iter()
                    .zip(&study.points[i])
                    .map(|(p, v)| format!("{p} = {v}"))
                    .collect();
                return Err(err(
                    "design",
                    format!("point {i} ({}): {e}", values.join(", ")),
                ));
            }
        }
        Ok(study)
    }

    /// The checked study file.
    pub fn spec(&self) -> &StudySpec {
        &self.spec
    }

    /// The deck's name (its file, or the built-in deck's name).
    pub fn deck_name(&self) -> &str {
        &self.deck_name
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True if the study has no points (never, once checked).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The varied deck paths, one per parameter column.
    pub fn paths(&self) -> &[String] {
        &self.paths
    }

    /// The parameter values of every point, in index order.
    pub fn points(&self) -> &[Vec<f64>] {
        &self.points
    }

    /// The names of the analysis outputs, one per value of [`StudyRow::outputs`] (units in
    /// `docs/study.md`).
    pub fn output_columns(&self) -> &[String] {
        &self.columns
    }

    /// The point indices of a shard, increasing.
    pub fn shard_points(&self, shard: Shard) -> Vec<usize> {
        (0..self.len()).filter(|&i| shard.contains(i)).collect()
    }

    /// The overrides of point `i`: the fixed ones, then one per varied path.
    pub fn overrides_at(&self, i: usize) -> Vec<String> {
        let mut o = self.spec.set.clone();
        for ((path, &v), &integer) in self.paths.iter().zip(&self.points[i]).zip(&self.integer) {
            // {:e} writes every digit of v in a form TOML reads as a float for any magnitude.
            o.push(if integer {
                format!("{path}={}", v as i64)
            } else {
                format!("{path}={v:e}")
            });
        }
        o
    }

    /// The deck of point `i` (read and overridden, not yet meshed).
    pub fn deck_at(&self, i: usize) -> Result<deck::Deck, deck::DeckError> {
        deck::read_str(&self.deck_text, &self.deck_name, &self.overrides_at(i))
    }

    /// A fingerprint of everything that decides the rows (deck text, overrides, points,
    /// analysis, columns): 16 hex digits of FNV-1a. Two runs with the same fingerprint compute
    /// the same rows, so a resumed run or a merge can refuse the files of another study.
    pub fn fingerprint(&self) -> String {
        let mut h = Fnv::default();
        h.add(self.deck_text.as_bytes());
        for s in &self.spec.set {
            h.add(s.as_bytes());
        }
        for p in &self.paths {
            h.add(p.as_bytes());
        }
        for point in &self.points {
            for v in point {
                h.add(&v.to_bits().to_le_bytes());
            }
        }
        h.add(format!("{:?}", self.spec.analysis).as_bytes());
        for c in &self.columns {
            h.add(c.as_bytes());
        }
        format!("{:016x}", h.0)
    }

    /// Compute point `i` (panics if `i >= self.len()`). A failure is a row with
    /// [`PointStatus::Failed`] and the reason, never an error: a study goes on past it (a
    /// panic inside the analysis, a bug, is caught and recorded the same way).
    pub fn run_point(&self, i: usize) -> StudyRow {
        let analyse = || {
            self.deck_at(i)
                .map_err(|e| e.to_string())
                .and_then(|d| point::run(&self.spec.analysis, &d, &self.columns))
        };
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(analyse))
            .unwrap_or_else(|panic| {
                let why = panic
                    .downcast_ref::<String>()
                    .map(String::as_str)
                    .or_else(|| panic.downcast_ref::<&str>().copied())
                    .unwrap_or("no message");
                Err(format!("internal error (a bug, please report it): {why}"))
            });
        let (status, outputs, message) = match outcome {
            Ok(done) => (done.status, done.outputs, done.message),
            Err(why) => (PointStatus::Failed, vec![None; self.columns.len()], why),
        };
        StudyRow {
            index: i,
            params: self.points[i].clone(),
            status,
            outputs,
            message: one_line(&message),
        }
    }

    /// Run the points `indices` on `threads` worker threads (0: one per core), one point per
    /// task, handing each row to `sink` as soon as it is done (from the worker that computed
    /// it; rows arrive in any order). Stops at the first error of `sink` and returns it.
    pub fn run<E: Send>(
        &self,
        indices: &[usize],
        threads: usize,
        sink: impl Fn(StudyRow) -> Result<(), E> + Sync + Send,
    ) -> Result<(), E> {
        use rayon::prelude::*;
        let work = || {
            indices
                .par_iter()
                .with_max_len(1)
                .try_for_each(|&i| sink(self.run_point(i)))
        };
        match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
            Ok(pool) => pool.install(work),
            // No threads to be had: the same rows, one point after the other.
            Err(_) => indices.iter().try_for_each(|&i| sink(self.run_point(i))),
        }
    }
}

/// The study-file field of parameter `j` of a design.
fn path_field(design: &Design, j: usize) -> String {
    match design {
        Design::List { .. } => format!("design.paths[{j}]"),
        _ => format!("design.params[{j}].path"),
    }
}

/// Line breaks become spaces (a row is one line of a CSV journal).
fn one_line(text: &str) -> String {
    text.replace("\r\n", " ").replace(['\n', '\r'], " ")
}

/// 64-bit FNV-1a.
struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    fn add(&mut self, bytes: &[u8]) {
        // A length prefix keeps ("ab", "c") and ("a", "bc") apart.
        for &b in (bytes.len() as u64).to_le_bytes().iter().chain(bytes) {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_points() {
        let shards: Vec<Shard> = (1..=3).map(|i| Shard { index: i, count: 3 }).collect();
        for p in 0..20 {
            assert_eq!(shards.iter().filter(|s| s.contains(p)).count(), 1);
        }
        assert_eq!(Shard::parse("2/3"), Ok(shards[1]));
        assert!(Shard::parse("0/3").is_err());
        assert!(Shard::parse("4/3").is_err());
        assert!(Shard::parse("3").is_err());
    }
}
