//! Aeroelastic stability against flight speed (theory.md §7): steady state at each speed,
//! linearised pencil, eigenvalues of tracked modes, flutter (a complex pair crossing Re s = 0)
//! and divergence (a real root crossing zero), each refined by root finding on the tracked mode.
//!
//! Modes are tracked by eigenpair continuation: at each new speed the eigenvalues nearest the
//! predicted one are computed by shift-invert, and the one whose eigenvector correlates best
//! (MAC on the element displacements and rotations) with the previous eigenvector is taken.

use num_complex::Complex64;

use std::sync::Arc;

use crate::eigen::{eigen_near, inverse_iteration, Eigenpair, Pencil, PencilStructure};
use crate::error::SolveError;
use crate::model::Model;
use crate::modes::{self, is_real, moves_the_structure};
use crate::static_solve::{self, SteadyParams};
use crate::system::{Inputs, System, SystemOptions};

/// Settings of a stability sweep.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StabilityParams {
    /// Flight speeds of the sweep [m/s], increasing, all > 0.
    pub speeds: Vec<f64>,
    /// Number of structural modes to track (the lowest in vacuo). Default: 6.
    pub modes: usize,
    /// Linearise about the undeformed state (the paper's "linear" analysis) instead of the
    /// nonlinear steady state at each speed.
    pub linear: bool,
    /// Speed tolerance of the refined flutter and divergence speeds [m/s]. Default: 0.01.
    pub speed_tolerance: f64,
    /// Settings of the steady (Newton) solve at each speed; continuation from the previous speed
    /// uses a single load step.
    pub steady: SteadyParams,
}

impl Default for StabilityParams {
    fn default() -> Self {
        Self {
            speeds: Vec::new(),
            modes: 6,
            linear: false,
            speed_tolerance: 0.01,
            steady: SteadyParams::default(),
        }
    }
}

/// The linearised state at one speed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SpeedPoint {
    /// Flight speed |v_a| [m/s].
    pub speed: f64,
    /// Eigenvalue of each tracked mode (Im >= 0) [1/s].
    pub eigenvalues: Vec<Complex64>,
    /// The real eigenvalue nearest zero, if one was found [1/s] (divergence indicator).
    pub real_root: Option<f64>,
    /// Tip displacement of the steady state (a) [m] (node with the largest displacement).
    pub max_displacement: [f64; 3],
    /// The same at element centres (the element unknown u of the mixed formulation; the element
    /// with the largest displacement). This is what the paper plots as "tip displacement": for
    /// the 8-element wing the centre of the last element, 15 m from the root
    /// (docs/theory-notes.md).
    pub max_element_displacement: [f64; 3],
}

/// Which instability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum InstabilityKind {
    /// Dynamic instability: a tracked complex pair crosses Re s = 0 (Hopf, §7.4).
    Flutter,
    /// Static instability: a real eigenvalue crosses zero (§7.4).
    Divergence,
}

/// A stability boundary: the speed where a root crosses into (onset) or out of (offset) the
/// right half plane.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Crossing {
    /// Flutter or divergence.
    pub kind: InstabilityKind,
    /// Tracked mode index (flutter) or None (divergence).
    pub mode: Option<usize>,
    /// True if the root becomes unstable with increasing speed.
    pub onset: bool,
    /// Refined speed [m/s].
    pub speed: f64,
    /// Frequency Im(s) at the crossing [rad/s] (0 for divergence).
    pub frequency: f64,
    /// False if the root finding failed and `speed` is the grid speed after the crossing.
    pub refined: bool,
}

/// A tracked mode as it is in vacuo about the first steady state of the sweep.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VacuumMode {
    /// Frequency [rad/s].
    pub frequency: f64,
    /// Dominant kind.
    pub kind: modes::ModeKind,
    /// Fractions of flatwise, edgewise, torsion and axial motion (see [`modes::Mode`]).
    pub participation: [f64; 4],
}

impl VacuumMode {
    /// Short name, e.g. "torsion" or "edgewise/torsion" for a coupled mode.
    pub fn describe(&self) -> String {
        modes::describe_participation(&self.participation)
    }
}

/// Result of a sweep. Failed speeds are recorded and skipped.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StabilityResult {
    /// In-vacuo frequencies of the tracked modes [rad/s] and their kinds.
    pub vacuum_modes: Vec<VacuumMode>,
    /// Eigenvalues and steady deflections at each speed that succeeded, in sweep order.
    pub points: Vec<SpeedPoint>,
    /// Flutter and divergence onsets and offsets found, sorted by speed.
    pub crossings: Vec<Crossing>,
    /// Speeds [m/s] whose steady or eigenvalue solve failed, with the error.
    pub failures: Vec<(f64, SolveError)>,
    /// What the sweep could not settle: uncertain tracking, a real root joining a complex pair,
    /// a zero-frequency crossing (each says where).
    pub warnings: Vec<String>,
    /// Speed intervals [m/s] where mode tracking stayed uncertain (the smallest step or the
    /// refinement budget reached): a crossing inside may be missed.
    pub uncertain: Vec<(f64, f64)>,
}

impl StabilityResult {
    /// The lowest onset of any instability, if the sweep found one.
    pub fn first_onset(&self) -> Option<&Crossing> {
        self.crossings
            .iter()
            .filter(|c| c.onset)
            .min_by(|a, b| a.speed.total_cmp(&b.speed))
    }

    /// Why the answer of the sweep is not known, if it is not: no speed succeeded, or speeds
    /// failed below the first instability found (or anywhere, when none was found), where an
    /// instability could hide, or mode tracking stayed uncertain there.
    pub fn unresolved(&self) -> Option<String> {
        if self.points.is_empty() {
            return Some(match self.failures.first() {
                Some((u, e)) => format!("every speed failed (first, {u} m/s: {e})"),
                None => "no speed was computed".into(),
            });
        }
        let limit = self.first_onset().map_or(f64::INFINITY, |c| c.speed);
        let below: Vec<&(f64, SolveError)> =
            self.failures.iter().filter(|(u, _)| *u < limit).collect();
        let Some((u, e)) = below.first() else {
            // Tracking lost below the first instability: a crossing there may be missed.
            let (a, b) = self.uncertain.iter().find(|(a, _)| *a < limit)?;
            return Some(format!(
                "mode tracking stayed uncertain between {a} and {b} m/s {}: a crossing there \
                 may be missed; use a smaller speed step there",
                if limit.is_finite() {
                    format!("(below the first instability found, {limit:.2} m/s)")
                } else {
                    "(no instability was found)".to_string()
                }
            ));
        };
        Some(format!(
            "{} of {} speeds failed {} (first, {u} m/s: {e}): an instability there would be \
             missed",
            below.len(),
            self.points.len() + self.failures.len(),
            if limit.is_finite() {
                format!("below the first instability found ({limit:.2} m/s)")
            } else {
                "and no instability was found".to_string()
            }
        ))
    }

    /// When the sweep found no instability: the speed range that would be needed, from the
    /// tracked root whose real part, extrapolated linearly from the last two speeds, reaches
    /// zero first. None when an instability was found.
    pub fn range_advice(&self) -> Option<String> {
        if self.first_onset().is_some() {
            return None;
        }
        let [.., a, b] = self.points.as_slice() else {
            return None;
        };
        let top = b.speed;
        let cross = |ra: f64, rb: f64| -> Option<f64> {
            let slope = (rb - ra) / (b.speed - a.speed);
            (slope > 0.0 && rb < 0.0).then(|| top - rb / slope)
        };
        let mut best: Option<(f64, String)> = None;
        for (k, (sa, sb)) in a.eigenvalues.iter().zip(&b.eigenvalues).enumerate() {
            // Neutral roots (|Re s| at round-off, e.g. an undamped edgewise mode) say nothing.
            if sb.re.abs() < 1e-7 * sb.norm().max(1.0) {
                continue;
            }
            if let Some(u) = cross(sa.re, sb.re) {
                if best.as_ref().is_none_or(|(v, _)| u < *v) {
                    best = Some((u, format!("mode {}", k + 1)));
                }
            }
        }
        if let (Some(ra), Some(rb)) = (a.real_root, b.real_root) {
            if let Some(u) = cross(ra, rb) {
                if best.as_ref().is_none_or(|(v, _)| u < *v) {
                    best = Some((u, "the real root nearest zero".into()));
                }
            }
        }
        Some(match best {
            Some((u, what)) => format!(
                "no flutter or divergence up to {top} m/s; extrapolating {what} (its damping \
                 falls fastest), Re s reaches 0 near {u:.0} m/s: sweep to about {:.0} m/s",
                1.2 * u
            ),
            None => format!(
                "no flutter or divergence up to {top} m/s, and no tracked root is losing damping \
                 at the end of the range: sweep higher to be sure"
            ),
        })
    }
}

/// A tracked mode: its eigenvalue history (speed, s) and its last eigenvector.
type Track = (Vec<(f64, Complex64)>, Vec<Complex64>);

/// Linearisation of a system at one speed: steady state (or undeformed state) and pencil. Holds
/// no continuation state: the caller passes the steady state to continue from.
struct Linearizer<'a> {
    system: &'a System,
    params: &'a StabilityParams,
    structure: Arc<PencilStructure>,
    steady: crate::newton::SparseStructure,
}

impl Linearizer<'_> {
    /// The inputs at flight speed `speed`.
    fn inputs(&self, speed: f64) -> Inputs {
        self.system.operating_point().at_speed(speed)
    }

    /// The state to linearise about at `speed`: the undeformed state for a linear analysis,
    /// else the nonlinear steady state, continued from `guess` (the steady state at a nearby
    /// speed) if given.
    fn state(&self, speed: f64, guess: Option<&[f64]>) -> Result<Vec<f64>, SolveError> {
        let inputs = self.inputs(speed);
        if self.params.linear {
            return Ok(self.system.initial_state_at(&inputs));
        }
        // Load stepping only from rest; from the previous speed's state the full load is one
        // step (halving stays available if it fails).
        // The sweep's own eigen analysis is the stability check.
        let mut sp = SteadyParams {
            check_stability: false,
            ..self.params.steady
        };
        if guess.is_some() {
            sp.max_halvings += sp.load_steps.max(1).ilog2() as usize + 1;
            sp.load_steps = 1;
        }
        let solve = |sp: &SteadyParams, guess| {
            static_solve::solve_with(self.system, &self.steady, &inputs, sp, guess)
        };
        match solve(&sp, guess) {
            Ok(sol) => Ok(sol.x),
            // Continuation failed (e.g. a fold between the speeds): start again from rest
            // with the full load stepping; report the first error if that fails too.
            Err(e) if guess.is_some() => solve(
                &SteadyParams {
                    check_stability: false,
                    ..self.params.steady
                },
                None,
            )
            .map(|sol| sol.x)
            .map_err(|_| e),
            Err(e) => Err(e),
        }
    }

    /// The pencil about state `x` at `speed`.
    fn pencil(&self, speed: f64, x: &[f64]) -> Result<Pencil, SolveError> {
        Pencil::with_structure(self.system, x, &self.inputs(speed), self.structure.clone())
    }

    /// Steady state and pencil at `speed`, continuing from `*guess`, which becomes the new
    /// steady state (for a nonlinear analysis) once it is found.
    fn at(
        &self,
        speed: f64,
        guess: &mut Option<Vec<f64>>,
    ) -> Result<(Pencil, Vec<f64>), SolveError> {
        let x = self.state(speed, guess.as_deref())?;
        if !self.params.linear {
            *guess = Some(x.clone());
        }
        Ok((self.pencil(speed, &x)?, x))
    }

    /// Largest nodal and largest element-centre displacement of a state.
    fn max_displacements(&self, x: &[f64]) -> ([f64; 3], [f64; 3]) {
        let largest = |us: &mut dyn Iterator<Item = nalgebra::Vector3<f64>>| {
            us.max_by(|a, b| a.norm().total_cmp(&b.norm()))
                .map_or([0.0; 3], |u| [u[0], u[1], u[2]])
        };
        let s = self.system;
        (
            largest(&mut (0..s.n_nodes()).map(|j| s.node_state(x, j).u)),
            largest(&mut (0..s.n_elements()).map(|e| s.element_state(x, e).u)),
        )
    }
}

/// The eigenpair near `guess` that best matches `previous` (MAC), Im >= 0: inverse iteration
/// from the previous eigenvector first, shift-invert Krylov with MAC selection if that fails
/// or lands on another mode.
fn continue_mode(
    system: &System,
    pencil: &Pencil,
    guess: Complex64,
    previous: &[Complex64],
) -> Result<Eigenpair, SolveError> {
    if let Ok(p) = inverse_iteration(pencil, guess, previous, 1e-10, 40) {
        if p.value.im >= -1e-9 && modes::mac(system, previous, &p.vector) > 0.9 {
            return Ok(p);
        }
    }
    let near = eigen_near(pencil, guess, 6)?;
    near.into_iter()
        .filter(|p| p.value.im >= -1e-9)
        .max_by(|a, b| {
            let ma = modes::mac(system, previous, &a.vector);
            let mb = modes::mac(system, previous, &b.vector);
            ma.total_cmp(&mb)
        })
        .ok_or_else(|| SolveError::Eigen(format!("no eigenvalue near {guess}")))
}

/// The lowest speed a sweep accepts [m/s] (and the default resolution of its crossings).
pub const MIN_SWEEP_SPEED: f64 = 0.01;

/// MAC between successive eigenvectors of a root above which its tracking is trusted; below it
/// the sweep refines the speed step (and, at the smallest step, says so in a warning).
pub const MAC_CONFIDENT: f64 = 0.8;

/// How many roots near zero a sweep follows for divergence.
const MAX_STATIC_TRACKS: usize = 3;

/// Speed points between two searches for new real roots near zero. A root that is born and
/// crosses zero within this many points is still caught: a root's crossing shows up as a sign
/// change of a tracked root, and between searches every tracked root is followed.
const BIRTH_SEARCH_EVERY: usize = 8;

/// What a static track did between two speeds.
enum StaticEvent {
    None,
    /// A real root through zero; the refined speed if the refinement could follow it.
    Divergence(Option<f64>),
    /// A complex pair across Re s = 0; the refined speed and eigenvalue.
    Pair(Option<(f64, Complex64)>),
    /// Real to complex or back, at the smallest step; whether Re s changed sign too.
    ChangesKind {
        crosses: bool,
    },
}

/// What became of the root tracked for divergence (the real root nearest zero at the start,
/// followed by continuity wherever it goes, also into and out of complex pairs).
enum RootStep {
    /// Found again (MAC with the previous eigenvector ≥ [`MAC_CONFIDENT`]): eigenvalue (Im ≥ 0)
    /// and eigenvector.
    Found(Complex64, Vec<Complex64>),
    /// No root at the new speed correlates with it: the best MAC found.
    Lost(f64),
    /// It landed on the root an earlier track holds (two real roots joined in a pair).
    Joined,
}

/// The representative with Im s ≥ 0 of an eigenpair of a real pencil (the conjugate pair has
/// the conjugate vector).
fn upper(p: Eigenpair) -> Eigenpair {
    if p.value.im < 0.0 {
        Eigenpair {
            value: p.value.conj(),
            vector: p.vector.iter().map(|v| v.conj()).collect(),
        }
    } else {
        p
    }
}

/// Follow the root `previous` (eigenvalue, eigenvector) to a new pencil by continuity: inverse
/// iteration from it, then, unless that lands on a root with MAC ≥ 0.9, the eigenpairs near it
/// with the best MAC; the eigenpairs `near` (Im ≥ 0) already computed at this speed are tried
/// first.
fn follow_root(
    system: &System,
    pencil: &Pencil,
    (s, v): &(Complex64, Vec<Complex64>),
    near: &[Eigenpair],
) -> RootStep {
    let s = *s;
    if let Some((mac, p)) = near
        .iter()
        .map(|p| (modes::mac(system, v, &p.vector), p))
        .max_by(|a, b| a.0.total_cmp(&b.0))
    {
        if mac >= 0.9 {
            return RootStep::Found(p.value, p.vector.clone());
        }
    }
    // Shift slightly off the previous root so the shifted matrix is never singular.
    let shift = s + Complex64::new(1e-6, 1e-6) * (1.0 + s.norm());
    let mut candidates: Vec<Eigenpair> = Vec::new();
    if let Ok(p) = inverse_iteration(pencil, shift, v, 1e-10, 40) {
        let p = upper(p);
        if modes::mac(system, v, &p.vector) >= 0.9 {
            return RootStep::Found(p.value, p.vector);
        }
        candidates.push(p);
    }
    candidates.extend(
        eigen_near(pencil, shift, 6)
            .unwrap_or_default()
            .into_iter()
            .map(upper),
    );
    let best = candidates
        .into_iter()
        .map(|p| (modes::mac(system, v, &p.vector), p))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    match best {
        Some((mac, p)) if mac >= MAC_CONFIDENT => RootStep::Found(p.value, p.vector),
        Some((mac, _)) => RootStep::Lost(mac),
        None => RootStep::Lost(0.0),
    }
}

/// The speeds FROM, FROM + STEP, ... up to TO (included when it falls on the grid, to 1e-9 of a
/// step) of a sweep written `FROM:TO:STEP`; the caller checks that `step > 0` and `to > from`.
pub fn speed_grid(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step + 1e-9).floor() as usize;
    (0..=n).map(|i| from + step * i as f64).collect()
}

/// Sweep the flight speed and find every flutter and divergence crossing.
pub fn sweep(
    model: &Model,
    options: &SystemOptions,
    params: &StabilityParams,
) -> Result<StabilityResult, SolveError> {
    sweep_with_progress(model, options, params, &mut |_, _| {})
}

/// [`sweep`] calling `progress(done, total)` after every speed point.
pub fn sweep_with_progress(
    model: &Model,
    options: &SystemOptions,
    params: &StabilityParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<StabilityResult, SolveError> {
    if params
        .speeds
        .iter()
        .any(|u| !u.is_finite() || *u < MIN_SWEEP_SPEED)
    {
        return Err(SolveError::BadInput(format!(
            "every sweep speed must be finite and at least {MIN_SWEEP_SPEED} m/s (the airloads \
             need V2 > 0, and the crossings are refined to {MIN_SWEEP_SPEED} m/s)"
        )));
    }
    if params.speeds.windows(2).any(|w| w[1] <= w[0]) {
        return Err(SolveError::BadInput(
            "the sweep speeds must increase".into(),
        ));
    }
    if params.modes == 0 {
        return Err(SolveError::BadInput("track at least one mode".into()));
    }
    if params.speed_tolerance.is_nan() || params.speed_tolerance <= 0.0 {
        return Err(SolveError::BadInput(
            "the speed tolerance must be positive".into(),
        ));
    }
    // In-vacuo modes define what is tracked.
    let vac = System::with_options(
        model,
        &SystemOptions {
            aerodynamics: false,
            ..*options
        },
    )?;
    let system = System::with_options(model, options)?;
    if !system.has_aerodynamics() {
        return Err(SolveError::BadInput(
            "the model has no lifting members (no [members.X.aero] or no air density)".into(),
        ));
    }
    let structure = Arc::new(PencilStructure::new(&system)?);
    let steady = static_solve::structure(&system)?;
    let lin = Linearizer {
        system: &system,
        params,
        structure,
        steady,
    };
    // The steady state the next speed continues from (none for a linear analysis).
    let mut last_x: Option<Vec<f64>> = None;
    // Structural modes about the state at the first speed (the undeformed state for a linear
    // analysis): these are the modes that are tracked.
    let first = *params
        .speeds
        .first()
        .ok_or_else(|| SolveError::BadInput("no speeds to sweep".into()))?;
    let (_, x_first) = lin.at(first, &mut last_x)?;
    let vac_modes = modes::modes_at(
        &vac,
        &vac.operating_point().at_speed(first),
        &vac.layout().embed(system.layout(), &x_first),
        params.modes,
    )?;
    // In-vacuo eigenvectors in the layout with airloads: inflow states start at zero.
    let embed = |v: &[Complex64]| system.layout().embed(vac.layout(), v);
    let mut result = StabilityResult {
        vacuum_modes: vac_modes
            .iter()
            .map(|m| VacuumMode {
                frequency: m.frequency,
                kind: m.kind,
                participation: m.participation,
            })
            .collect(),
        points: Vec::new(),
        crossings: Vec::new(),
        failures: Vec::new(),
        warnings: Vec::new(),
        uncertain: Vec::new(),
    };
    // State of each tracked mode: (eigenvalue history for prediction, last eigenvector).
    let mut tracks: Vec<Track> = vac_modes
        .iter()
        .map(|m| (vec![(0.0, m.eigenvalue)], embed(&m.vector)))
        .collect();
    // The roots tracked for divergence (real roots near zero, followed wherever they go): speed
    // last found, eigenvalue, eigenvector.
    let mut statics: Vec<(f64, (Complex64, Vec<Complex64>))> = Vec::new();
    // Speeds still to do, as a stack (smallest last); refinement pushes midpoints.
    let mut pending: Vec<f64> = params.speeds.iter().rev().copied().collect();
    let span = params.speeds.iter().fold(0.0f64, |m, &u| m.max(u)) - first;
    let min_step = (1e-3 * span).max(10.0 * params.speed_tolerance);
    let max_evaluations = 20 * params.speeds.len() + 100;
    let mut evaluations = 0;
    let mut done = 0;
    // The accepted point count at the last search for real roots near zero (None: search now).
    let mut searched_at: Option<usize> = None;
    while let Some(u) = pending.pop() {
        progress(done, done + pending.len() + 1);
        evaluations += 1;
        let guess_before = last_x.clone();
        let search_births =
            statics.is_empty() || searched_at.is_none_or(|k| done >= k + BIRTH_SEARCH_EVERY);
        let step = lin.at(u, &mut last_x).and_then(|(pencil, x)| {
            let mut vals = Vec::with_capacity(tracks.len());
            let mut vecs = Vec::with_capacity(tracks.len());
            for (hist, vec) in &tracks {
                let guess = predict(hist, u);
                let p = continue_mode(lin.system, &pencil, guess, vec)?;
                vals.push(p.value);
                vecs.push(p.vector);
            }
            resolve_collisions(lin.system, &pencil, &tracks, &mut vals, &mut vecs)?;
            // The roots nearest zero (a Krylov search, the costliest step of a speed point):
            // at the first speed, every BIRTH_SEARCH_EVERY speeds, and whenever a static track
            // changed kind or was lost at the last speed. The static tracks are looked for among
            // them first, and the real ones nobody holds yet are tracked from here on.
            let near: Vec<Eigenpair> = if search_births {
                eigen_near(&pencil, Complex64::new(0.0, 0.0), 6)
                    .unwrap_or_default()
                    .into_iter()
                    .map(upper)
                    .collect()
            } else {
                Vec::new()
            };
            let mut followed: Vec<RootStep> = statics
                .iter()
                .map(|(_, root)| follow_root(lin.system, &pencil, root, &near))
                .collect();
            // Two tracks on one root (two real roots that joined in a pair): keep the first.
            for i in 1..followed.len() {
                let RootStep::Found(si, _) = &followed[i] else {
                    continue;
                };
                let si = *si;
                let taken = followed[..i].iter().any(|f| {
                    matches!(f, RootStep::Found(s, _) if (s - si).norm() <= 1e-6 * (1.0 + s.norm()))
                });
                if taken {
                    followed[i] = RootStep::Joined;
                }
            }
            let born: Vec<Eigenpair> = near
                .into_iter()
                .filter(|p| is_real(p.value) && moves_the_structure(lin.system, &p.vector))
                .filter(|p| {
                    !followed.iter().any(|f| match f {
                        RootStep::Found(s, _) => (s - p.value).norm() <= 1e-6 * (1.0 + s.norm()),
                        _ => false,
                    })
                })
                .collect();
            Ok((vals, vecs, followed, born, lin.max_displacements(&x)))
        });
        let (vals, vecs, followed, born, disp) = match step {
            Ok(v) => v,
            Err(e) => {
                result.failures.push((u, e));
                done += 1;
                continue;
            }
        };
        // How well every root of this speed continues the previous speed's.
        let weakest = tracks
            .iter()
            .zip(&vecs)
            .enumerate()
            .map(|(k, ((_, old), new))| (k, modes::mac(lin.system, old, new)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let lost = followed.iter().find_map(|f| match f {
            RootStep::Lost(m) => Some(*m),
            _ => None,
        });
        let mut uncertain = weakest.is_some_and(|(_, m)| m < MAC_CONFIDENT) || lost.is_some();
        // Each static track passing zero as a real root (divergence), crossing Re s = 0 as a
        // complex pair, or changing kind (real <-> complex): the step is refined until the
        // refinement can follow it by continuity.
        let mut events: Vec<StaticEvent> = Vec::with_capacity(statics.len());
        let mut needs_smaller_step = false;
        for ((u0, (s0, v0)), f) in statics.iter().zip(&followed) {
            let RootStep::Found(s1, _) = f else {
                events.push(StaticEvent::None);
                continue;
            };
            let crosses = (s0.re < 0.0) != (s1.re < 0.0);
            let both_real = is_real(*s0) && is_real(*s1);
            let both_complex = !is_real(*s0) && !is_real(*s1);
            let event = if crosses && both_real {
                let refined = refine_divergence(
                    &lin,
                    last_x.clone(),
                    (*u0, u),
                    (s0.re, s1.re),
                    v0,
                    params.speed_tolerance,
                );
                uncertain |= refined.is_none();
                StaticEvent::Divergence(refined)
            } else if crosses && both_complex {
                let refined = refine_flutter(
                    &lin,
                    last_x.clone(),
                    (*u0, u),
                    v0,
                    (*s0, *s1),
                    params.speed_tolerance,
                );
                uncertain |= refined.is_none();
                StaticEvent::Pair(refined)
            } else if is_real(*s0) != is_real(*s1) {
                needs_smaller_step = true;
                StaticEvent::ChangesKind { crosses }
            } else {
                StaticEvent::None
            };
            events.push(event);
        }
        if let Some(prev) = result.points.last() {
            let u0 = prev.speed;
            let mid = 0.5 * (u0 + u);
            // A midpoint that already failed is not tried again (it would fail again).
            let mid_failed = result.failures.iter().any(|(f, _)| *f == mid);
            if (uncertain || needs_smaller_step)
                && u - u0 > min_step
                && evaluations < max_evaluations
                && !mid_failed
            {
                // Refine: do the midpoint first, from the previous speed's steady state.
                last_x = guess_before;
                pending.push(u);
                pending.push(mid);
                continue;
            }
            if uncertain {
                result.uncertain.push((u0, u));
                let what = match (weakest, lost) {
                    (Some((k, m)), _) if m < MAC_CONFIDENT => {
                        format!("mode {} (MAC {m:.2} between the speeds)", k + 1)
                    }
                    (_, Some(m)) => format!("a real root near zero (best MAC {m:.2})"),
                    _ => "a root through zero".into(),
                };
                result.warnings.push(format!(
                    "tracking of {what} is uncertain between {u0} and {u} m/s{}",
                    if mid_failed {
                        " (the speed between them failed)"
                    } else if u - u0 > min_step {
                        " (the refinement budget is spent)"
                    } else {
                        " even at the smallest speed step: a crossing there may be missed or \
                         assigned to the wrong mode"
                    }
                ));
            }
            for (k, (a, b)) in prev.eigenvalues.iter().zip(&vals).enumerate() {
                // Neutral roots (e.g. the undamped edgewise mode when cd0 = 0) hover at
                // |Re s| ~ round-off: not a crossing.
                let neutral = a.re.abs().max(b.re.abs()) < 1e-7 * b.norm().max(1.0);
                // Flutter is a complex pair crossing (§7.4); a real root is divergence's business.
                let oscillatory = a.im > 1e-6 * a.norm() && b.im > 1e-6 * b.norm();
                if (a.re < 0.0) != (b.re < 0.0) && !neutral && oscillatory {
                    let refined = refine_flutter(
                        &lin,
                        last_x.clone(),
                        (u0, u),
                        &tracks[k].1,
                        (*a, *b),
                        params.speed_tolerance,
                    );
                    let ok = refined.is_some();
                    let (speed, s) = refined.unwrap_or((u, *b));
                    // A crossing at zero frequency is a real root passing through zero: the
                    // pair became real on the way (divergence), not flutter.
                    if s.im.abs() <= 1e-3 * a.norm().max(b.norm()) {
                        result.warnings.push(format!(
                            "mode {} crosses Re s = 0 near {speed:.2} m/s with zero frequency: a \
                             real root (divergence), not flutter; see the divergence rows",
                            k + 1
                        ));
                        continue;
                    }
                    result.crossings.push(Crossing {
                        kind: InstabilityKind::Flutter,
                        mode: Some(k),
                        onset: b.re > 0.0,
                        speed,
                        frequency: s.im,
                        refined: ok,
                    });
                }
            }
        }
        let mut next: Vec<(f64, (Complex64, Vec<Complex64>))> = Vec::new();
        for (((u0, (s0, _)), f), event) in statics.iter().zip(followed).zip(events) {
            let RootStep::Found(s1, v1) = f else {
                continue;
            };
            match event {
                StaticEvent::Divergence(refined) => result.crossings.push(Crossing {
                    kind: InstabilityKind::Divergence,
                    mode: None,
                    onset: s1.re > 0.0,
                    speed: refined.unwrap_or(u),
                    frequency: 0.0,
                    refined: refined.is_some(),
                }),
                StaticEvent::Pair(refined) => {
                    let (speed, s) = refined.unwrap_or((u, s1));
                    result.crossings.push(Crossing {
                        kind: InstabilityKind::Flutter,
                        mode: None,
                        onset: s1.re > 0.0,
                        speed,
                        frequency: s.im,
                        refined: refined.is_some(),
                    });
                }
                StaticEvent::ChangesKind { crosses } => {
                    let stable = if s1.re < 0.0 { "stable" } else { "unstable" };
                    let (a, b) = if is_real(s1) {
                        (
                            format!("the pair s = {:.4} ± {:.4}i 1/s", s0.re, s0.im),
                            format!("splits into real roots ({stable}, s = {:.4} 1/s)", s1.re),
                        )
                    } else {
                        (
                            format!("the real root s = {:.4} 1/s", s0.re),
                            format!(
                                "joins a complex pair ({stable}, s = {:.4} ± {:.4}i 1/s)",
                                s1.re, s1.im
                            ),
                        )
                    };
                    let note = if crosses {
                        result.crossings.push(Crossing {
                            kind: if is_real(s1) {
                                InstabilityKind::Divergence
                            } else {
                                InstabilityKind::Flutter
                            },
                            mode: None,
                            onset: s1.re > 0.0,
                            speed: u,
                            frequency: s1.im,
                            refined: false,
                        });
                        ": it crosses Re s = 0 on the way"
                    } else if s1.re > 0.0 {
                        ": the instability goes on (no offset)"
                    } else {
                        ""
                    };
                    result
                        .warnings
                        .push(format!("between {u0} and {u} m/s {a} {b}{note}"));
                }
                StaticEvent::None => {}
            }
            next.push((u, (s1, v1)));
        }
        for p in born {
            next.push((u, (p.value, p.vector)));
        }
        if search_births {
            searched_at = Some(done);
        }
        if next.len() < statics.len() || needs_smaller_step || lost.is_some() {
            // A track was lost, joined another or changed kind: look around zero again.
            searched_at = None;
        }
        // Keep the few roots nearest zero: a root that crosses must come near it first.
        next.sort_by(|a, b| a.1 .0.norm().total_cmp(&b.1 .0.norm()));
        next.truncate(MAX_STATIC_TRACKS);
        statics = next;
        let real_value = statics
            .iter()
            .map(|(_, (s, _))| *s)
            .filter(|s| is_real(*s))
            .min_by(|a, b| a.re.abs().total_cmp(&b.re.abs()))
            .map(|s| s.re);
        for ((hist, vec), (s, v)) in tracks.iter_mut().zip(vals.iter().zip(vecs)) {
            hist.push((u, *s));
            *vec = v;
        }
        result.points.push(SpeedPoint {
            speed: u,
            eigenvalues: vals,
            real_root: real_value,
            max_displacement: disp.0,
            max_element_displacement: disp.1,
        });
        done += 1;
    }
    progress(done, done);
    result.crossings.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    Ok(result)
}

/// Two tracks must not follow the same root: when they land on the same eigenvalue, the track
/// whose previous eigenvector correlates less with it takes the best-correlated other root.
fn resolve_collisions(
    system: &System,
    pencil: &Pencil,
    tracks: &[Track],
    vals: &mut [Complex64],
    vecs: &mut [Vec<Complex64>],
) -> Result<(), SolveError> {
    let same = |a: Complex64, b: Complex64| (a - b).norm() <= 1e-6 * a.norm().max(1.0);
    for i in 0..vals.len() {
        for j in i + 1..vals.len() {
            if !same(vals[i], vals[j]) {
                continue;
            }
            let (mi, mj) = (
                modes::mac(system, &tracks[i].1, &vecs[i]),
                modes::mac(system, &tracks[j].1, &vecs[j]),
            );
            let loser = if mi < mj { i } else { j };
            let taken: Vec<Complex64> = vals.to_vec();
            // Shift slightly off the (already converged) root so the shifted matrix is regular.
            let shift = vals[loser] + Complex64::new(1e-4, 1e-4) * vals[loser].norm().max(1.0);
            let near = eigen_near(pencil, shift, 10)?;
            let best = near
                .into_iter()
                .filter(|p| p.value.im >= -1e-9 && !taken.iter().any(|&t| same(t, p.value)))
                .max_by(|a, b| {
                    modes::mac(system, &tracks[loser].1, &a.vector).total_cmp(&modes::mac(
                        system,
                        &tracks[loser].1,
                        &b.vector,
                    ))
                });
            if let Some(p) = best {
                vals[loser] = p.value;
                vecs[loser] = p.vector;
            }
        }
    }
    Ok(())
}

/// Linear extrapolation of a mode's eigenvalue to speed `u` from its last two points.
fn predict(hist: &[(f64, Complex64)], u: f64) -> Complex64 {
    match hist {
        [.., (u0, s0), (u1, s1)] if (u1 - u0).abs() > 0.0 && *u0 > 0.0 => {
            s1 + (s1 - s0) * ((u - u1) / (u1 - u0))
        }
        [.., (_, s1)] => *s1,
        [] => Complex64::new(0.0, 0.0),
    }
}

/// Safeguarded regula falsi on a speed bracket `[ua, ub]` across which `g` changes sign.
/// `eval(u, t)` returns g at speed u, where t is u's fraction of the current bracket (for
/// interpolating guesses). Returns the speed interpolated to g = 0 in the final bracket and the
/// bracket (ua, ub).
fn refine_bracket(
    bracket: (f64, f64),
    values: (f64, f64),
    tol: f64,
    mut eval: impl FnMut(f64, f64) -> Option<f64>,
) -> Option<(f64, f64, f64)> {
    let (mut ua, mut ub) = bracket;
    let (mut ga, mut gb) = values;
    for _ in 0..60 {
        if (ub - ua).abs() <= tol {
            break;
        }
        let mut um = ua - ga * (ub - ua) / (gb - ga);
        if !um.is_finite() || um <= ua + 0.1 * (ub - ua) || um >= ub - 0.1 * (ub - ua) {
            um = 0.5 * (ua + ub);
        }
        let g = eval(um, (um - ua) / (ub - ua))?;
        if (g < 0.0) == (ga < 0.0) {
            (ua, ga) = (um, g);
        } else {
            (ub, gb) = (um, g);
        }
    }
    let u0 = if gb != ga {
        ua - ga * (ub - ua) / (gb - ga)
    } else {
        0.5 * (ua + ub)
    };
    Some((u0, ua, ub))
}

/// Refine a flutter crossing of the tracked mode whose eigenvalues at the bracket ends are
/// `sa`, `sb`: returns the speed where Re s = 0 and the eigenvalue there. The steady states
/// continue from `start` (the sweep's latest).
fn refine_flutter(
    lin: &Linearizer<'_>,
    start: Option<Vec<f64>>,
    bracket: (f64, f64),
    vector: &[Complex64],
    (mut sa, mut sb): (Complex64, Complex64),
    tol: f64,
) -> Option<(f64, Complex64)> {
    let mut vec = vector.to_vec();
    let mut guess = start;
    let (u0, ua, ub) = refine_bracket(bracket, (sa.re, sb.re), tol, |u, t| {
        let (pencil, _) = lin.at(u, &mut guess).ok()?;
        let p = continue_mode(lin.system, &pencil, sa + (sb - sa) * t, &vec).ok()?;
        vec = p.vector;
        if (p.value.re < 0.0) == (sa.re < 0.0) {
            sa = p.value;
        } else {
            sb = p.value;
        }
        Some(p.value.re)
    })?;
    Some((u0, sa + (sb - sa) * ((u0 - ua) / (ub - ua))))
}

/// Refine a divergence crossing: the speed where the real root nearest zero passes zero. The
/// steady states continue from `start` (the sweep's latest).
fn refine_divergence(
    lin: &Linearizer<'_>,
    start: Option<Vec<f64>>,
    bracket: (f64, f64),
    roots: (f64, f64),
    eigenvector: &[Complex64],
    tol: f64,
) -> Option<f64> {
    let mut prev = (Complex64::new(roots.0, 0.0), eigenvector.to_vec());
    let mut guess = start;
    let (u0, _, _) = refine_bracket(bracket, roots, tol, |u, _| {
        let (pencil, _) = lin.at(u, &mut guess).ok()?;
        match follow_root(lin.system, &pencil, &prev, &[]) {
            RootStep::Found(s, v) if is_real(s) => prev = (s, v),
            _ => return None,
        }
        Some(prev.0.re)
    })?;
    Some(u0)
}
