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
use crate::modes;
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
        let mut sp = self.params.steady;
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
            Err(e) if guess.is_some() => solve(&self.params.steady, None)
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

/// The real eigenvalue nearest zero (divergence indicator) and its eigenvector: inverse
/// iteration from the previous one if given, else shift-invert Krylov at 0.
fn real_root_near_zero(
    pencil: &Pencil,
    previous: Option<&(f64, Vec<Complex64>)>,
) -> Option<(f64, Vec<Complex64>)> {
    let is_real = |p: &Eigenpair| p.value.im.abs() <= 1e-8 * (1.0 + p.value.re.abs());
    if let Some((r, v)) = previous {
        // Shift slightly off the previous root so the shifted matrix is never singular.
        let shift = Complex64::new(0.5 * r + 1e-6 * (1.0 + r.abs()), 0.0);
        if let Ok(p) = inverse_iteration(pencil, shift, v, 1e-10, 40) {
            if is_real(&p) && p.value.re.abs() <= 2.0 * r.abs() + 1.0 {
                return Some((p.value.re, p.vector));
            }
        }
    }
    let near = eigen_near(pencil, Complex64::new(0.0, 0.0), 4).ok()?;
    near.into_iter()
        .filter(is_real)
        .min_by(|a, b| a.value.re.abs().total_cmp(&b.value.re.abs()))
        .map(|p| (p.value.re, p.vector))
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
    if params.speeds.iter().any(|u| !u.is_finite() || *u <= 0.0) {
        return Err(SolveError::BadInput(
            "every sweep speed must be finite and positive (the airloads need V2 > 0)".into(),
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
    };
    // State of each tracked mode: (eigenvalue history for prediction, last eigenvector).
    let mut tracks: Vec<Track> = vac_modes
        .iter()
        .map(|m| (vec![(0.0, m.eigenvalue)], embed(&m.vector)))
        .collect();
    let mut last_real: Option<(f64, (f64, Vec<Complex64>))> = None;
    for (done, &u) in params.speeds.iter().enumerate() {
        progress(done, params.speeds.len());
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
            Ok((
                vals,
                vecs,
                real_root_near_zero(&pencil, last_real.as_ref().map(|l| &l.1)),
                lin.max_displacements(&x),
            ))
        });
        match step {
            Ok((vals, vecs, real_root, disp)) => {
                if let Some(prev) = result.points.last() {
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
                                (prev.speed, u),
                                &tracks[k].1,
                                (*a, *b),
                                params.speed_tolerance,
                            );
                            let ok = refined.is_some();
                            let (speed, s) = refined.unwrap_or((u, *b));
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
                if let (Some((u0, (r0, v0))), Some((r1, _))) = (&last_real, &real_root) {
                    let (u0, r0, r1) = (*u0, *r0, *r1);
                    if (r0 < 0.0) != (r1 < 0.0) {
                        let refined = refine_divergence(
                            &lin,
                            last_x.clone(),
                            (u0, u),
                            (r0, r1),
                            v0,
                            params.speed_tolerance,
                        );
                        result.crossings.push(Crossing {
                            kind: InstabilityKind::Divergence,
                            mode: None,
                            onset: r1 > 0.0,
                            speed: refined.unwrap_or(u),
                            frequency: 0.0,
                            refined: refined.is_some(),
                        });
                    }
                }
                let real_value = real_root.as_ref().map(|r| r.0);
                if let Some(r) = real_root {
                    last_real = Some((u, r));
                }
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
            }
            Err(e) => result.failures.push((u, e)),
        }
    }
    progress(params.speeds.len(), params.speeds.len());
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
    let mut prev = (roots.0, eigenvector.to_vec());
    let mut guess = start;
    let (u0, _, _) = refine_bracket(bracket, roots, tol, |u, _| {
        let (pencil, _) = lin.at(u, &mut guess).ok()?;
        prev = real_root_near_zero(&pencil, Some(&prev))?;
        Some(prev.0)
    })?;
    Some(u0)
}
