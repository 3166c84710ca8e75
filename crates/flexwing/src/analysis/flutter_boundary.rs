//! Stability boundaries as curves in a second parameter q (root angle of attack, a tip load,
//! a stiffness, any deck value): pseudo-arclength continuation of the direct boundary point of
//! [`crate::flutter_point`] in the (q, U) plane (theory.md §7.4; Keller 1977, Seydel 2010
//! ch. 4).
//!
//! A boundary curve `Re s(U, q) = 0` is followed with q as one more unknown of the boundary
//! system and the arclength row
//!
//! ```text
//!   t_U (U − U_p)/σ_U + t_q (q − q_p)/σ_q = 0
//! ```
//!
//! (t the unit tangent in the scaled plane, (U_p, q_p) the predicted point, σ the widths of
//! the speed window and of the parameter range), so the curve is followed through its folds,
//! where an onset and an offset meet and the instability range closes. A fold is where the
//! tangent's q-component changes sign; past it the curve is an offset where it was an onset.
//! Each fold is then located exactly, as the extremum of q(U) with the speed fixed, and becomes
//! a point of the curve (also where it is sharper than the smallest arclength step).
//!
//! Every curve is seeded by a stability sweep: at both ends of the range, just beyond every
//! fold (where the lowest boundary may jump to another mode: the sweep fallback) and beyond
//! every end where the corrector failed (the parameter interval in between is then unknown,
//! and a boundary asked for there is an error). A seed that lies on a curve already followed is
//! recognised by solving the curve at the seed's q. The boundaries at a given q are solved on
//! every segment that spans it ([`BoundaryCurves::at`]); a segment that gives none is an error.
//! Method and findings: docs/theory-notes.md, "Boundary curves".

use num_complex::Complex64;

use crate::error::SolveError;
use crate::flutter::{self, InstabilityKind, StabilityParams};
use crate::flutter_point::{
    largest_entry, Border, BoundaryPoint, BoundarySolver, Iterate, PointParams,
};
use crate::model::Model;
use crate::newton::SparseStructure;
use crate::system::{System, SystemOptions};

/// A family of models in one parameter (the same mesh for every value).
/// `Sync`: the seeding sweeps at the ends of the range run in parallel.
pub type Family<'f> = dyn Fn(f64) -> Result<Model, SolveError> + Sync + 'f;

/// The smallest modal assurance criterion between the eigenvectors of consecutive curve points
/// (a step to another root of the pencil has a far smaller one).
const MIN_STEP_MAC: f64 = 0.5;

/// Modal assurance criterion |aᴴb|² / (|a|² |b|²) of two vectors of the state space.
fn mac(a: &[Complex64], b: &[Complex64]) -> f64 {
    let ab: Complex64 = a.iter().zip(b).map(|(x, y)| x.conj() * y).sum();
    let aa: f64 = a.iter().map(|x| x.norm_sqr()).sum();
    let bb: f64 = b.iter().map(|x| x.norm_sqr()).sum();
    if aa > 0.0 && bb > 0.0 {
        ab.norm_sqr() / (aa * bb)
    } else {
        0.0
    }
}

/// Systems a tracer keeps (the three of a corrector iteration, and those of the point before).
const SYSTEM_CACHE: usize = 6;

/// Settings of a boundary-curve computation.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveParams {
    /// The parameter range (from, to), from < to.
    pub range: (f64, f64),
    /// The seeding sweeps: their speeds are also the speed window of the curves.
    pub sweep: StabilityParams,
    /// The direct solves (linear or nonlinear analysis, tolerance, iterations).
    pub point: PointParams,
    /// First arclength step, in the plane scaled by the range and the speed window.
    /// Default: 0.02.
    pub step: f64,
    /// Largest and smallest arclength steps. Default: 0.05 and 1e-5.
    pub max_step: f64,
    /// See `max_step`.
    pub min_step: f64,
    /// Points per curve before it is cut (and said so). Default: 400.
    pub max_points: usize,
    /// Step of the central differences in q, relative to max(|q|, width of the range).
    /// Default: 1e-6.
    pub parameter_step: f64,
    /// Sweeps just beyond every fold to find the next boundary (the jump to another mode).
    /// Default: true.
    pub fold_sweeps: bool,
    /// Further seeding sweeps at this many equally spaced values inside the range, for
    /// curves that touch neither end nor a fold sweep (an instability born and closed
    /// inside the range). Default: 0.
    pub interior_sweeps: usize,
}

impl Default for CurveParams {
    fn default() -> Self {
        Self {
            range: (0.0, 1.0),
            sweep: StabilityParams::default(),
            point: PointParams::default(),
            step: 0.02,
            max_step: 0.05,
            min_step: 1e-5,
            max_points: 400,
            parameter_step: 1e-6,
            fold_sweeps: true,
            interior_sweeps: 0,
        }
    }
}

/// One converged point of a boundary curve.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CurvePoint {
    /// The parameter q.
    pub parameter: f64,
    /// Boundary speed [m/s].
    pub speed: f64,
    /// Frequency of the root on the axis [rad/s] (0 for divergence).
    pub frequency: f64,
    /// True where the root enters the right half-plane with increasing speed (an onset),
    /// false at an offset.
    pub onset: bool,
    /// Static u3 at the node with the largest displacement [m] (0 in a linear analysis).
    pub tip_u3: f64,
    /// The same at the centre of the element with the largest displacement (the paper's
    /// "tip displacement") [m].
    pub element_u3: f64,
    /// Newton iterations of the corrector.
    pub iterations: usize,
    /// Backward error of the root at the point (the independent check).
    pub eigen_residual: f64,
    /// True at a fold (onset and offset are the same point; `onset` is the label of the
    /// curve before it).
    pub fold: bool,
    #[serde(skip)]
    state: Vec<f64>,
    #[serde(skip)]
    vector: Vec<Complex64>,
}

/// Where a curve turns in q: an onset and an offset meet (estimated from the three points
/// around the turn by quadratic interpolation in arclength).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Fold {
    /// The parameter at the fold.
    pub parameter: f64,
    /// Speed [m/s].
    pub speed: f64,
    /// Frequency [rad/s].
    pub frequency: f64,
    /// True if the curve exists below this parameter value only (a maximum of q).
    pub maximum: bool,
    /// True if it was located by the extremum of q(U) with the speed fixed (to about 1e-8
    /// relative); false if it is the estimate from the curve points only.
    pub refined: bool,
}

/// Why a curve ends.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum CurveEnd {
    /// It reached an end of the parameter range (the last point is on it).
    ParameterRange,
    /// It left the speed window (the last point is on its edge).
    SpeedWindow,
    /// It came back to its first point (a closed curve).
    Closed,
    /// The flutter frequency went to zero: the pair became real.
    ZeroFrequency,
    /// The point budget ran out.
    PointBudget,
    /// The corrector failed at the smallest step: the curve is known up to here only.
    Failed(String),
}

/// A followed boundary curve, its points in arclength order.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Curve {
    /// Flutter or divergence.
    pub kind: InstabilityKind,
    /// Points in arclength order.
    pub points: Vec<CurvePoint>,
    /// Folds between them.
    pub folds: Vec<Fold>,
    /// How each end of the curve ends (first point, last point).
    pub ends: (CurveEnd, CurveEnd),
    /// Parameter intervals (from, to) past an end that failed, up to the sweep that checked
    /// beyond it (or the range's end): the curve may go on there, so the boundaries there are
    /// unknown.
    pub gaps: Vec<(f64, f64)>,
}

/// A sweep that seeded curves.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SeedSweep {
    /// Its parameter value.
    pub parameter: f64,
    /// Why it was run ("range start", "range end", "beyond the fold at ...").
    pub reason: String,
    /// The crossings it found (refined by the sweep).
    pub crossings: Vec<flutter::Crossing>,
    /// Speeds that failed, with the error.
    pub failures: Vec<(f64, String)>,
    /// Crossings whose direct solve failed (they seed no curve).
    pub unsolved: Vec<(f64, String)>,
}

/// The boundary curves of a parameter range.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BoundaryCurves {
    /// The parameter range.
    pub range: (f64, f64),
    /// The speed window [m/s].
    pub speed_window: (f64, f64),
    /// Every curve found.
    pub curves: Vec<Curve>,
    /// The sweeps that seeded them.
    pub sweeps: Vec<SeedSweep>,
    /// What else went wrong (a seed that could not start a curve).
    pub notes: Vec<String>,
}

/// A boundary at one parameter value, solved on a curve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BoundaryAt {
    /// The curve (index into [`BoundaryCurves::curves`]).
    pub curve: usize,
    /// Flutter or divergence.
    pub kind: InstabilityKind,
    /// Onset (true) or offset.
    pub onset: bool,
    /// Speed [m/s].
    pub speed: f64,
    /// Frequency [rad/s].
    pub frequency: f64,
    /// Static u3 at the node with the largest displacement [m] (0 in a linear analysis).
    pub tip_u3: f64,
    /// The same at the centre of the element with the largest displacement [m].
    pub element_u3: f64,
}

/// The linear row closing the boundary system: `c_U U + c_q q = target`.
#[derive(Debug, Clone, Copy)]
struct Row {
    c_speed: f64,
    c_param: f64,
    target: f64,
}

impl Row {
    fn fixed_parameter(q: f64) -> Self {
        Self {
            c_speed: 0.0,
            c_param: 1.0,
            target: q,
        }
    }

    fn fixed_speed(u: f64) -> Self {
        Self {
            c_speed: 1.0,
            c_param: 0.0,
            target: u,
        }
    }
}

/// A boundary the corrector converged to, with its parameter.
struct Solved {
    parameter: f64,
    point: BoundaryPoint,
}

/// A seed of a curve: a boundary point solved directly at a sweep's crossing.
struct Seed {
    parameter: f64,
    point: BoundaryPoint,
    onset: bool,
}

/// Follows curves of one family.
struct Tracer<'f> {
    family: &'f Family<'f>,
    options: SystemOptions,
    params: CurveParams,
    /// Widths of the parameter range and the speed window (the scales of the arclength).
    scale_q: f64,
    scale_u: f64,
    window: (f64, f64),
    /// Sparsity of the steady Jacobian and the bordered matrices (the same for every q).
    steady: SparseStructure,
    borders: Vec<(usize, std::sync::Arc<Border>)>,
    /// The systems last built (parameter, system): the corrector at a fixed parameter asks
    /// for the same three every iteration.
    cache: std::sync::Mutex<Vec<(f64, std::sync::Arc<System>)>>,
    /// Patterns of A and B at the start of the range: every q must give the same.
    patterns: [Vec<(usize, usize)>; 2],
}

impl<'f> Tracer<'f> {
    fn new(
        family: &'f Family<'f>,
        options: &SystemOptions,
        params: &CurveParams,
    ) -> Result<Self, SolveError> {
        let speeds = &params.sweep.speeds;
        let window = match (speeds.first(), speeds.last()) {
            (Some(&a), Some(&b)) if b > a => (a, b),
            _ => {
                return Err(SolveError::BadInput(
                    "a boundary curve needs a sweep of at least two increasing speeds (its \
                     speed window)"
                        .into(),
                ))
            }
        };
        let (a, b) = params.range;
        if !(a.is_finite() && b.is_finite() && b > a) {
            return Err(SolveError::BadInput(format!(
                "the parameter range must be two finite values, increasing, not {a}:{b}"
            )));
        }
        let bad = |v: f64| !(v.is_finite() && v > 0.0);
        if bad(params.step)
            || bad(params.min_step)
            || bad(params.max_step)
            || params.min_step > params.step
            || params.step > params.max_step
            || bad(params.parameter_step)
            || params.max_points < 2
        {
            return Err(SolveError::BadInput(
                "the continuation steps must satisfy 0 < min_step <= step <= max_step, with a \
                 positive parameter step and at least two points per curve"
                    .into(),
            ));
        }
        let system = System::with_options(&family(a)?, options)?;
        let steady = BoundarySolver::new(&system, params.point)?
            .steady_structure()
            .clone();
        Ok(Self {
            family,
            options: *options,
            params: params.clone(),
            scale_q: b - a,
            scale_u: window.1 - window.0,
            window,
            steady,
            borders: Vec::new(),
            cache: std::sync::Mutex::new(Vec::new()),
            patterns: [system.pattern_a().to_vec(), system.pattern_b().to_vec()],
        })
    }

    fn system_at(&self, q: f64) -> Result<std::sync::Arc<System>, SolveError> {
        let cached = |cache: &[(f64, std::sync::Arc<System>)]| {
            cache
                .iter()
                .find(|(p, _)| p.to_bits() == q.to_bits())
                .map(|(_, s)| s.clone())
        };
        if let Some(s) = self.cache.lock().ok().and_then(|c| cached(&c)) {
            return Ok(s);
        }
        let system = System::with_options(&(self.family)(q)?, &self.options)?;
        if system.pattern_a() != self.patterns[0].as_slice()
            || system.pattern_b() != self.patterns[1].as_slice()
        {
            return Err(SolveError::BadInput(format!(
                "the parameter changes the mesh or the state layout at q = {q}: a boundary \
                 curve needs the same unknowns at every parameter value"
            )));
        }
        let system = std::sync::Arc::new(system);
        if let Ok(mut c) = self.cache.lock() {
            if c.len() >= SYSTEM_CACHE {
                c.remove(0);
            }
            c.push((q, system.clone()));
        }
        Ok(system)
    }

    /// The systems either side of q for the central differences in q, and the half-distance
    /// between them: at q ± h, or one-sided (q and q ± h, half-distance h/2) where the deck
    /// refuses one side (a parameter at a hard bound at the end of the range).
    fn neighbours(
        &self,
        q: f64,
        at_q: &std::sync::Arc<System>,
    ) -> Result<(std::sync::Arc<System>, std::sync::Arc<System>, f64), SolveError> {
        let h = self.parameter_step(q);
        match (self.system_at(q - h), self.system_at(q + h)) {
            (Ok(m), Ok(p)) => Ok((m, p, h)),
            (Err(_), Ok(p)) => Ok((at_q.clone(), p, 0.5 * h)),
            (Ok(m), Err(_)) => Ok((m, at_q.clone(), 0.5 * h)),
            (Err(e), Err(_)) => Err(e),
        }
    }

    fn parameter_step(&self, q: f64) -> f64 {
        self.params.parameter_step * q.abs().max(self.scale_q)
    }

    fn border(
        &mut self,
        solver: &BoundarySolver,
        k: usize,
    ) -> Result<std::sync::Arc<Border>, SolveError> {
        if let Some((_, b)) = self.borders.iter().find(|(j, _)| *j == k) {
            return Ok(b.clone());
        }
        let b = std::sync::Arc::new(solver.border(k)?);
        self.borders.push((k, b.clone()));
        Ok(b)
    }

    /// Newton on the boundary system with q as an unknown, closed by `row`, from (it, q).
    fn correct(
        &mut self,
        kind: InstabilityKind,
        mut it: Iterate,
        mut q: f64,
        row: Row,
    ) -> Result<Solved, SolveError> {
        let linear = self.params.point.linear;
        let k = largest_entry(&it.phi);
        let scale = it.phi[k];
        if scale.norm() == 0.0 {
            return Err(SolveError::BadInput(
                "the predicted eigenvector is zero".into(),
            ));
        }
        it.phi.iter_mut().for_each(|v| *v /= scale);
        let mut history = Vec::new();
        for iteration in 1..=self.params.point.max_iterations {
            let system = self.system_at(q)?;
            let (minus, plus, h) = self.neighbours(q, &system)?;
            let solver =
                BoundarySolver::with_structure(&system, self.params.point, self.steady.clone())?;
            if linear {
                it.x = system.initial_state_at(&system.operating_point().at_speed(it.speed));
            }
            let border = self.border(&solver, k)?;
            let residual = row.target - row.c_speed * it.speed - row.c_param * q;
            let parameter =
                solver.parameter_row(&it, &minus, &plus, h, row.c_speed, row.c_param, residual);
            let step = solver.newton_step(kind, &it, &border, Some(&parameter))?;
            let size = step.relative_size(&it).max(step.dq.abs() / self.scale_q);
            history.push(size);
            it.apply(&step, linear);
            q += step.dq;
            if !(it.speed.is_finite() && it.speed > 0.0 && q.is_finite()) {
                return Err(SolveError::Eigen(format!(
                    "the boundary-curve corrector left the positive speeds (U = {:.4e} m/s, \
                     q = {q:.4e} at iteration {iteration})",
                    it.speed
                )));
            }
            if kind == InstabilityKind::Flutter && it.omega <= 0.0 {
                return Err(SolveError::Eigen(
                    "the flutter frequency of the corrector went through zero".into(),
                ));
            }
            if size <= self.params.point.tolerance {
                let system = self.system_at(q)?;
                let solver = BoundarySolver::with_structure(
                    &system,
                    self.params.point,
                    self.steady.clone(),
                )?;
                if linear {
                    it.x = system.initial_state_at(&system.operating_point().at_speed(it.speed));
                }
                let point = solver.finish(kind, it, iteration, history)?;
                return Ok(Solved {
                    parameter: q,
                    point,
                });
            }
        }
        Err(SolveError::Eigen(format!(
            "the boundary-curve corrector did not converge in {} iterations (last relative step \
             {:.2e}, q = {q:.6}, U = {:.6} m/s)",
            self.params.point.max_iterations,
            history.last().copied().unwrap_or(f64::NAN),
            it.speed
        )))
    }

    /// A curve point of a solved boundary.
    fn curve_point(&self, s: &Solved, onset: bool) -> Result<CurvePoint, SolveError> {
        let system = self.system_at(s.parameter)?;
        let x = &s.point.state;
        let largest = |us: &mut dyn Iterator<Item = nalgebra::Vector3<f64>>| {
            us.max_by(|a, b| a.norm().total_cmp(&b.norm()))
                .map_or(0.0, |u| u[2])
        };
        Ok(CurvePoint {
            parameter: s.parameter,
            speed: s.point.speed,
            frequency: s.point.frequency,
            onset,
            tip_u3: largest(&mut (0..system.n_nodes()).map(|j| system.node_state(x, j).u)),
            element_u3: largest(
                &mut (0..system.n_elements()).map(|e| system.element_state(x, e).u),
            ),
            iterations: s.point.iterations,
            eigen_residual: s.point.eigen_residual,
            fold: false,
            state: x.clone(),
            vector: s.point.vector.clone(),
        })
    }

    /// The scaled unit tangent at a seed, from the adjoint dU/dq, pointing to increasing q if
    /// `direction` > 0. Where the adjoint is not available: along q.
    fn seed_tangent(&self, seed: &Seed, direction: f64) -> (f64, f64) {
        let slope = (|| -> Result<f64, SolveError> {
            let system = self.system_at(seed.parameter)?;
            let solver =
                BoundarySolver::with_structure(&system, self.params.point, self.steady.clone())?;
            let adjoint = solver.adjoint(&seed.point)?;
            let (minus, plus, h) = self.neighbours(seed.parameter, &system)?;
            Ok(solver.sensitivity(&adjoint, &minus, &plus, h)?.speed)
        })()
        .unwrap_or(0.0);
        let du = slope * self.scale_q / self.scale_u;
        let du = if du.is_finite() { du } else { 0.0 };
        let norm = (1.0 + du * du).sqrt();
        (direction * du / norm, direction / norm)
    }

    /// Scaled distance between two points of the (q, U) plane.
    fn distance(&self, a: (f64, f64), b: (f64, f64)) -> f64 {
        (((a.0 - b.0) / self.scale_q).powi(2) + ((a.1 - b.1) / self.scale_u).powi(2)).sqrt()
    }

    /// Scaled distance from a point to a segment of the (q, U) plane.
    fn distance_to_segment(&self, p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
        let scale = |v: (f64, f64)| (v.0 / self.scale_q, v.1 / self.scale_u);
        let (p, a, b) = (scale(p), scale(a), scale(b));
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        let t = if len2 > 0.0 {
            (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ((p.0 - a.0 - t * dx).powi(2) + (p.1 - a.1 - t * dy).powi(2)).sqrt()
    }

    /// A fold just ahead of `last` that the arclength steps could not turn: located with the
    /// speed fixed ([`Tracer::refine_fold`]), and only if it lies ahead in q.
    fn fold_rescue(
        &mut self,
        kind: InstabilityKind,
        last: &CurvePoint,
        tangent: (f64, f64),
    ) -> Option<(Fold, CurvePoint)> {
        let estimate = Fold {
            parameter: last.parameter,
            speed: last.speed,
            frequency: last.frequency,
            maximum: tangent.1 > 0.0,
            refined: false,
        };
        let (fold, at) = self.refine_fold(kind, last, estimate, self.params.max_step);
        let at = at?;
        let ahead = (fold.parameter - last.parameter) * tangent.1 >= 0.0;
        // Heading to larger q, the curve can only turn at a maximum of q.
        let turns = fold.maximum == (tangent.1 > 0.0);
        if !(fold.refined && ahead && turns) {
            return None;
        }
        let point = self.curve_point(&at, last.onset).ok()?;
        Some((fold, point))
    }

    /// Follow the curve through a seed in one direction of q; the points after the seed.
    fn follow(
        &mut self,
        kind: InstabilityKind,
        seed: &Seed,
        direction: f64,
    ) -> (Vec<CurvePoint>, Vec<Fold>, CurveEnd) {
        let (a, b) = self.params.range;
        let first = match self.curve_point(
            &Solved {
                parameter: seed.parameter,
                point: seed.point.clone(),
            },
            seed.onset,
        ) {
            Ok(p) => p,
            Err(e) => return (Vec::new(), Vec::new(), CurveEnd::Failed(e.to_string())),
        };
        let mut points = vec![first];
        let mut folds = Vec::new();
        let mut tangent = self.seed_tangent(seed, direction);
        let first_tangent = tangent;
        let mut ds = self.params.step;
        let mut last_error = String::new();
        // One fold rescue per stall (reset by every accepted step).
        let mut rescued = false;
        let end = loop {
            if points.len() > self.params.max_points {
                break CurveEnd::PointBudget;
            }
            let last = points.last().expect("a point").clone();
            // Predicted point, and where the prediction leaves the range or the window.
            let (mut tq, mut tu) = (tangent.1 * self.scale_q, tangent.0 * self.scale_u);
            let mut landing = None;
            let qp = last.parameter + ds * tq;
            let up = last.speed + ds * tu;
            let mut fraction = 1.0f64;
            if qp > b || qp < a {
                let edge = if qp > b { b } else { a };
                let f = (edge - last.parameter) / (qp - last.parameter);
                if f < fraction {
                    fraction = f;
                    landing = Some((Row::fixed_parameter(edge), CurveEnd::ParameterRange));
                }
            }
            if up > self.window.1 || up < self.window.0 {
                let edge = if up > self.window.1 {
                    self.window.1
                } else {
                    self.window.0
                };
                let f = (edge - last.speed) / (up - last.speed);
                if f < fraction {
                    fraction = f;
                    landing = Some((Row::fixed_speed(edge), CurveEnd::SpeedWindow));
                }
            }
            if let (Some((_, end)), true) = (&landing, fraction <= 1e-9) {
                // Already on the edge and heading out.
                break end.clone();
            }
            tq *= fraction;
            tu *= fraction;
            let (qp, up) = (last.parameter + ds * tq, last.speed + ds * tu);
            let it = self.predict(&points, ds * fraction, up);
            let row = match &landing {
                Some((row, _)) => *row,
                None => Row {
                    c_speed: tangent.0 / self.scale_u,
                    c_param: tangent.1 / self.scale_q,
                    target: tangent.0 * up / self.scale_u + tangent.1 * qp / self.scale_q,
                },
            };
            let solved = self.correct(kind, it, qp, row);
            if let Err(e) = &solved {
                last_error = e.to_string();
            }
            let accepted = solved.ok().and_then(|s| {
                let d = self.distance((last.parameter, last.speed), (s.parameter, s.point.speed));
                let expected = ds * fraction;
                // A corrector that lands far from its prediction jumped to another curve.
                let jump = (s.point.frequency - last.frequency).abs();
                // The same root: no jump in frequency, and the same mode shape (MAC).
                let continuous = jump <= 0.1 * last.frequency.max(1.0)
                    && mac(&last.vector, &s.point.vector) >= MIN_STEP_MAC;
                let ok = d <= 2.0 * expected + 1e-12 && d >= 0.1 * expected && continuous;
                if !ok {
                    last_error = format!(
                        "the corrector converged {:.2}x the step away from its prediction (another \
                         curve)",
                        d / expected
                    );
                }
                ok.then_some(s)
            });
            let Some(s) = accepted else {
                ds *= 0.5;
                if ds < self.params.min_step && !rescued {
                    // A fold sharper than the smallest step (a narrow range closing): locate it
                    // with the speed fixed and step past it along U.
                    rescued = true;
                    if let Some(f) = self.fold_rescue(kind, &last, tangent) {
                        let mut point = f.1;
                        point.fold = true;
                        // The label after the turn (the fold point carries it here, the
                        // segments next to it take their other end's).
                        point.onset = !last.onset;
                        let sign_u = if tangent.0 < 0.0 { -1.0 } else { 1.0 };
                        folds.push(f.0);
                        points.push(point);
                        tangent = (sign_u, 0.0);
                        ds = (10.0 * self.params.min_step).min(self.params.step);
                        continue;
                    }
                }
                if ds < self.params.min_step {
                    break CurveEnd::Failed(format!(
                        "the curve cannot be continued beyond q = {:.6}, U = {:.6} m/s (the \
                         corrector failed down to the smallest step {:.1e}: {last_error})",
                        last.parameter, last.speed, self.params.min_step
                    ));
                }
                continue;
            };
            rescued = false;
            // A point past an edge (the corrector moved across it): land on that edge.
            let s = if landing.is_none() {
                let edge = if s.parameter > b {
                    Some((Row::fixed_parameter(b), CurveEnd::ParameterRange))
                } else if s.parameter < a {
                    Some((Row::fixed_parameter(a), CurveEnd::ParameterRange))
                } else if s.point.speed > self.window.1 {
                    Some((Row::fixed_speed(self.window.1), CurveEnd::SpeedWindow))
                } else if s.point.speed < self.window.0 {
                    Some((Row::fixed_speed(self.window.0), CurveEnd::SpeedWindow))
                } else {
                    None
                };
                match edge {
                    None => s,
                    Some((row, end)) => {
                        let it = self.predict(&points, ds * fraction, up);
                        match self.correct(kind, it, qp, row) {
                            Ok(landed) => {
                                landing = Some((row, end));
                                landed
                            }
                            Err(e) => {
                                last_error = e.to_string();
                                ds *= 0.5;
                                if ds < self.params.min_step {
                                    break CurveEnd::Failed(format!(
                                        "the curve crosses the edge of the range or window \
                                         after q = {:.6}, U = {:.6} m/s and could not be \
                                         landed on it: {last_error}",
                                        last.parameter, last.speed
                                    ));
                                }
                                continue;
                            }
                        }
                    }
                }
            } else {
                s
            };
            // The secant is the next tangent; a change of sign of its q-component is a fold.
            let d = self.distance((last.parameter, last.speed), (s.parameter, s.point.speed));
            let secant = (
                (s.point.speed - last.speed) / self.scale_u / d,
                (s.parameter - last.parameter) / self.scale_q / d,
            );
            let mut onset = last.onset;
            if secant.1 * tangent.1 < 0.0 {
                onset = !onset;
                let after = (s.parameter, s.point.speed, s.point.frequency);
                let estimate = match points.len() {
                    1 => Fold {
                        parameter: 0.5 * (last.parameter + after.0),
                        speed: 0.5 * (last.speed + after.1),
                        frequency: 0.5 * (last.frequency + after.2),
                        maximum: tangent.1 > 0.0,
                        refined: false,
                    },
                    n => estimate_fold(&points[n - 2], &last, after, self),
                };
                let span = self.distance((last.parameter, last.speed), (after.0, after.1))
                    + points.len().checked_sub(2).map_or(0.0, |i| {
                        self.distance(
                            (points[i].parameter, points[i].speed),
                            (last.parameter, last.speed),
                        )
                    });
                let (fold, at_fold) = self.refine_fold(kind, &last, estimate, 2.0 * span);
                folds.push(fold);
                // The fold is a point of the curve: without it the segments stop short of it
                // and a parameter value between the last point and the fold has no boundary.
                if let Some(mut f) = at_fold.and_then(|f| self.curve_point(&f, last.onset).ok()) {
                    f.fold = true;
                    let between = |a: f64, b: f64| (a.min(b)..=a.max(b)).contains(&f.speed);
                    let n = points.len();
                    if between(last.speed, s.point.speed) {
                        points.push(f);
                    } else if n >= 2 && between(points[n - 2].speed, last.speed) {
                        // The curve turned before the last point: that one is past the fold.
                        points.insert(n - 1, f);
                        points[n].onset = onset;
                    }
                }
            }
            let iterations = s.point.iterations;
            match self.curve_point(&s, onset) {
                Ok(p) => points.push(p),
                Err(e) => break CurveEnd::Failed(e.to_string()),
            }
            tangent = secant;
            if let Some((_, end)) = landing {
                break end;
            }
            // Closed: the last step passed the first point, with its label, heading its way.
            if points.len() > 3 {
                let (p0, n) = (&points[0], points.len());
                let from = (points[n - 2].parameter, points[n - 2].speed);
                let to = (s.parameter, s.point.speed);
                let gap = self.distance_to_segment((p0.parameter, p0.speed), from, to);
                if gap < 0.25 * self.distance(from, to) + 1e-9
                    && p0.onset == onset
                    && secant.0 * first_tangent.0 + secant.1 * first_tangent.1 > 0.0
                {
                    break CurveEnd::Closed;
                }
            }
            if kind == InstabilityKind::Flutter && s.point.frequency < 1e-3 {
                break CurveEnd::ZeroFrequency;
            }
            ds = if iterations <= 3 {
                (ds * 1.5).min(self.params.max_step)
            } else if iterations >= 6 {
                (ds * 0.6).max(self.params.min_step)
            } else {
                ds
            };
        };
        points.remove(0);
        (points, folds, end)
    }

    /// The fold located exactly: near it q is a smooth function of U (the curve solved with the
    /// speed fixed, a row transversal to the curve there), and the fold is the extremum of
    /// q(U), found by parabolic steps from central differences. The estimate if that fails.
    fn refine_fold(
        &mut self,
        kind: InstabilityKind,
        near: &CurvePoint,
        estimate: Fold,
        max_move: f64,
    ) -> (Fold, Option<Solved>) {
        let mut q_at = |u: f64| -> Option<Solved> {
            let it = Iterate {
                x: near.state.clone(),
                speed: u,
                omega: near.frequency,
                phi: near.vector.clone(),
            };
            self.correct(kind, it, near.parameter, Row::fixed_speed(u))
                .ok()
        };
        let floor = 1e-4 * estimate.speed;
        let mut u = estimate.speed;
        let mut d = (estimate.speed - near.speed).abs().max(10.0 * floor);
        let mut failures = 0;
        let mut converged = false;
        let mut curvature_sign = 0.0f64;
        for _ in 0..10 {
            let (Some(m), Some(c), Some(p)) = (q_at(u - d), q_at(u), q_at(u + d)) else {
                // Sharply curved (a narrow range closing): closer.
                failures += 1;
                if failures > 4 || d <= floor {
                    return (estimate, None);
                }
                d = (0.25 * d).max(floor);
                continue;
            };
            let (qm, q0, qp) = (m.parameter, c.parameter, p.parameter);
            let curvature = (qp - 2.0 * q0 + qm) / (d * d);
            let slope = (qp - qm) / (2.0 * d);
            if curvature == 0.0 || !curvature.is_finite() {
                return (estimate, None);
            }
            curvature_sign = curvature.signum();
            let step = (-slope / curvature).clamp(-2.0 * d, 2.0 * d);
            u += step;
            if step.abs() <= 1e-9 * u && d <= floor * 1.0001 {
                converged = true;
                break;
            }
            d = step.abs().max(floor);
        }
        if !converged {
            return (estimate, None);
        }
        match q_at(u) {
            // Where the curve really turns the refined point is an extremum of q; if it
            // moved far from the estimate it belongs to something else.
            Some(s)
                if self.distance((s.parameter, u), (estimate.parameter, estimate.speed))
                    <= max_move =>
            {
                let fold = Fold {
                    parameter: s.parameter,
                    speed: u,
                    frequency: s.point.frequency,
                    // q(U) is concave at a maximum of q.
                    maximum: curvature_sign < 0.0,
                    refined: true,
                };
                (fold, Some(s))
            }
            _ => (estimate, None),
        }
    }

    /// The predicted iterate a scaled distance `ds` beyond the last point (secant extrapolation
    /// of the state, the vector and the frequency from the last two points).
    fn predict(&self, points: &[CurvePoint], ds: f64, speed: f64) -> Iterate {
        let last = points.last().expect("a point");
        let k = largest_entry(&last.vector);
        let (x, phi, omega) = match points.len() {
            0 | 1 => (last.state.clone(), last.vector.clone(), last.frequency),
            n => {
                let before = &points[n - 2];
                let d = self.distance(
                    (before.parameter, before.speed),
                    (last.parameter, last.speed),
                );
                let r = if d > 0.0 { ds / d } else { 0.0 };
                let scale = if before.vector[k].norm() > 0.0 {
                    last.vector[k] / before.vector[k]
                } else {
                    Complex64::new(1.0, 0.0)
                };
                (
                    last.state
                        .iter()
                        .zip(&before.state)
                        .map(|(l, b)| l + (l - b) * r)
                        .collect(),
                    last.vector
                        .iter()
                        .zip(&before.vector)
                        .map(|(l, b)| l + (l - b * scale) * r)
                        .collect(),
                    (last.frequency + (last.frequency - before.frequency) * r).max(0.0),
                )
            }
        };
        Iterate {
            x,
            speed,
            omega,
            phi,
        }
    }

    /// Sweep at q and solve each crossing directly.
    fn seeds_at(&self, q: f64, reason: String) -> (SeedSweep, Vec<Seed>) {
        let mut record = SeedSweep {
            parameter: q,
            reason,
            crossings: Vec::new(),
            failures: Vec::new(),
            unsolved: Vec::new(),
        };
        let run = || -> Result<(flutter::StabilityResult, Vec<Result<BoundaryPoint, SolveError>>), SolveError> {
            let model = (self.family)(q)?;
            let sweep = flutter::sweep(&model, &self.options, &self.params.sweep)?;
            let system = System::with_options(&model, &self.options)?;
            let solved = crate::flutter_point::solve_crossings(&system, self.params.point, &sweep)?;
            Ok((sweep, solved))
        };
        let (sweep, solved) = match run() {
            Ok(v) => v,
            Err(e) => {
                record.failures.push((f64::NAN, e.to_string()));
                return (record, Vec::new());
            }
        };
        record.failures = sweep
            .failures
            .iter()
            .map(|(u, e)| (*u, e.to_string()))
            .collect();
        let mut seeds = Vec::new();
        for (c, p) in sweep.crossings.iter().zip(solved) {
            match p {
                Ok(point) => seeds.push(Seed {
                    parameter: q,
                    point,
                    onset: c.onset,
                }),
                Err(e) => record.unsolved.push((c.speed, e.to_string())),
            }
        }
        record.crossings = sweep.crossings;
        (record, seeds)
    }

    /// The boundary of `curve` at q, solved on every segment that spans q: from the
    /// interpolation of the segment's ends, then from each end itself. A segment where none of
    /// them converges to a point on it (its speed and frequency within the segment's range and
    /// a segment length) is an error, never left out.
    fn solve_on(&mut self, curve: &Curve, q: f64) -> Vec<Result<(bool, Solved), SolveError>> {
        let mut out: Vec<Result<(bool, Solved), SolveError>> = Vec::new();
        for w in curve.points.windows(2) {
            let (p, r) = (&w[0], &w[1]);
            let (lo, hi) = (p.parameter.min(r.parameter), p.parameter.max(r.parameter));
            if q < lo - 1e-12 * self.scale_q || q > hi + 1e-12 * self.scale_q {
                continue;
            }
            let t = if hi > lo {
                (q - p.parameter) / (r.parameter - p.parameter)
            } else {
                0.0
            };
            let k = largest_entry(&p.vector);
            let scale = if r.vector[k].norm() > 0.0 {
                p.vector[k] / r.vector[k]
            } else {
                Complex64::new(1.0, 0.0)
            };
            let at = |t: f64| Iterate {
                x: p.state
                    .iter()
                    .zip(&r.state)
                    .map(|(a, b)| a + (b - a) * t)
                    .collect(),
                speed: p.speed + (r.speed - p.speed) * t,
                omega: p.frequency + (r.frequency - p.frequency) * t,
                phi: p
                    .vector
                    .iter()
                    .zip(&r.vector)
                    .map(|(a, b)| a + (b * scale - a) * t)
                    .collect(),
            };
            // On this segment: no farther from it than its own length (in the scaled plane;
            // the curve bulges off its chord), at a frequency of the segment's.
            let (ulo, uhi) = (p.speed.min(r.speed), p.speed.max(r.speed));
            let slack = self.distance((p.parameter, p.speed), (r.parameter, r.speed))
                * self.scale_u
                + 1e-6 * uhi;
            let (wlo, whi) = (p.frequency.min(r.frequency), p.frequency.max(r.frequency));
            let slack_w = (whi - wlo) + 0.05 * whi + 1e-6;
            let on_segment = |s: &Solved| {
                (ulo - slack..=uhi + slack).contains(&s.point.speed)
                    && (wlo - slack_w..=whi + slack_w).contains(&s.point.frequency)
            };
            // A fold end of a segment carries the label of the curve before it.
            let onset = match (p.fold, r.fold) {
                (true, false) => r.onset,
                (false, true) => p.onset,
                _ if t < 0.5 => p.onset,
                _ => r.onset,
            };
            let mut found = None;
            let mut why = String::new();
            for start in [Some(t), Some(0.0), Some(1.0), None] {
                let solved = match start {
                    Some(t) => self.correct(curve.kind, at(t), q, Row::fixed_parameter(q)),
                    // Afresh at q: the steady state and the root nearest the interpolation.
                    None => self.solve_afresh(curve.kind, &at(t), q),
                };
                match solved {
                    Ok(s) if on_segment(&s) => {
                        found = Some(s);
                        break;
                    }
                    Ok(s) => {
                        why = format!(
                            "converged off the segment ({:.6} m/s, {:.4} rad/s)",
                            s.point.speed, s.point.frequency
                        )
                    }
                    Err(e) => why = e.to_string(),
                }
            }
            match found {
                Some(s) => {
                    let duplicate = out.iter().any(|o| {
                        o.as_ref().is_ok_and(|(_, o)| {
                            (o.point.speed - s.point.speed).abs() <= 1e-7 * s.point.speed
                        })
                    });
                    if !duplicate {
                        out.push(Ok((onset, s)));
                    }
                }
                None => out.push(Err(SolveError::Eigen(format!(
                    "the boundary at q = {q} between the curve points ({:.6}, {:.4} m/s) and \
                     ({:.6}, {:.4} m/s) was not found: {why}",
                    p.parameter, p.speed, r.parameter, r.speed
                )))),
            }
        }
        out
    }

    /// The boundary at q from the steady state at q and the pencil's root nearest the guess
    /// (the direct solve of [`crate::flutter_point`] at a fixed parameter).
    fn solve_afresh(
        &self,
        kind: InstabilityKind,
        guess: &Iterate,
        q: f64,
    ) -> Result<Solved, SolveError> {
        let system = self.system_at(q)?;
        let solver =
            BoundarySolver::with_structure(&system, self.params.point, self.steady.clone())?;
        let root = Complex64::new(0.0, guess.omega);
        let start = solver.guess_at(guess.speed, root, Some(&guess.x))?;
        Ok(Solved {
            parameter: q,
            point: solver.solve(kind, &start)?,
        })
    }

    /// Whether a seed lies on one of the curves.
    fn covered(&mut self, curves: &[Curve], seed: &Seed) -> bool {
        for c in curves.iter().filter(|c| c.kind == seed.point.kind) {
            let near = c.points.windows(2).any(|w| {
                let (lo, hi) = (
                    w[0].parameter.min(w[1].parameter),
                    w[0].parameter.max(w[1].parameter),
                );
                let (ulo, uhi) = (w[0].speed.min(w[1].speed), w[0].speed.max(w[1].speed));
                seed.parameter >= lo - 1e-9 * self.scale_q
                    && seed.parameter <= hi + 1e-9 * self.scale_q
                    && seed.point.speed >= ulo - 0.1 * self.scale_u
                    && seed.point.speed <= uhi + 0.1 * self.scale_u
            });
            if near
                && self
                    .solve_on(c, seed.parameter)
                    .iter()
                    .flatten()
                    .any(|(_, s)| {
                        (s.point.speed - seed.point.speed).abs() <= 1e-6 * seed.point.speed
                    })
            {
                return true;
            }
        }
        false
    }
}

/// The fold between `before`, `at` and `after` (three consecutive points, the turn at or next
/// to `at`): the extremum of q of the quadratic through them in arclength.
fn estimate_fold(
    before: &CurvePoint,
    at: &CurvePoint,
    after: (f64, f64, f64),
    tracer: &Tracer,
) -> Fold {
    let s1 = tracer.distance((before.parameter, before.speed), (at.parameter, at.speed));
    let s2 = s1 + tracer.distance((at.parameter, at.speed), (after.0, after.1));
    let (q, u, w) = (
        [before.parameter, at.parameter, after.0],
        [before.speed, at.speed, after.1],
        [before.frequency, at.frequency, after.2],
    );
    let s = [0.0, s1, s2];
    // Lagrange quadratic and its derivative.
    let basis = |t: f64| -> [f64; 3] {
        [
            (t - s[1]) * (t - s[2]) / ((s[0] - s[1]) * (s[0] - s[2])),
            (t - s[0]) * (t - s[2]) / ((s[1] - s[0]) * (s[1] - s[2])),
            (t - s[0]) * (t - s[1]) / ((s[2] - s[0]) * (s[2] - s[1])),
        ]
    };
    // q(t) = α t² + β t + γ: dq/dt = 0 at t = −β / 2α.
    let d0 = (q[1] - q[0]) / (s[1] - s[0]);
    let d1 = (q[2] - q[1]) / (s[2] - s[1]);
    let alpha = (d1 - d0) / (s[2] - s[0]);
    let t = if alpha != 0.0 {
        // dq/dt at the midpoint of the first interval is d0.
        (0.5 * (s[0] + s[1]) - d0 / (2.0 * alpha)).clamp(s[0], s[2])
    } else {
        s1
    };
    let b = basis(t);
    let eval = |v: [f64; 3]| b[0] * v[0] + b[1] * v[1] + b[2] * v[2];
    Fold {
        parameter: eval(q),
        speed: eval(u),
        frequency: eval(w),
        maximum: alpha < 0.0,
        refined: false,
    }
}

/// Every boundary curve of the family over the parameter range within the sweep's speed
/// window: sweeps at both ends of the range seed the curves, each followed both ways through
/// its folds; a sweep just beyond each fold seeds the curves the lowest boundary may jump to.
pub fn boundary_curves(
    family: &Family<'_>,
    options: &SystemOptions,
    params: &CurveParams,
) -> Result<BoundaryCurves, SolveError> {
    let mut tracer = Tracer::new(family, options, params)?;
    let (a, b) = params.range;
    let mut out = BoundaryCurves {
        range: params.range,
        speed_window: tracer.window,
        curves: Vec::new(),
        sweeps: Vec::new(),
        notes: Vec::new(),
    };
    let mut pending: std::collections::VecDeque<Seed> = Default::default();
    // The first seeding sweeps (the range's ends and the interior ones), in parallel.
    let mut first: Vec<(f64, String)> = vec![(a, "range start".into()), (b, "range end".into())];
    let interior = params.interior_sweeps;
    first.extend((1..=interior).map(|i| {
        (
            a + (b - a) * i as f64 / (interior + 1) as f64,
            "interior".to_string(),
        )
    }));
    let swept: Vec<(SeedSweep, Vec<Seed>)> = {
        use rayon::prelude::*;
        let tracer = &tracer;
        first
            .into_par_iter()
            .map(|(q, reason)| tracer.seeds_at(q, reason))
            .collect()
    };
    for (record, seeds) in swept {
        out.sweeps.push(record);
        pending.extend(seeds);
    }
    let mut swept_folds = 0;
    while let Some(seed) = pending.pop_front() {
        if tracer.covered(&out.curves, &seed) {
            continue;
        }
        let kind = seed.point.kind;
        let start = match tracer.curve_point(
            &Solved {
                parameter: seed.parameter,
                point: seed.point.clone(),
            },
            seed.onset,
        ) {
            Ok(p) => p,
            Err(e) => {
                out.notes.push(format!(
                    "the {} at {:.6} m/s, q = {}, seeds no curve: {e}",
                    crate::flutter_point::kind_name(seed.point.kind),
                    seed.point.speed,
                    seed.parameter
                ));
                continue;
            }
        };
        let at_edge = |q: f64, dir: f64| (dir < 0.0 && q <= a) || (dir > 0.0 && q >= b);
        let (fwd, fwd_folds, fwd_end) = if at_edge(seed.parameter, 1.0) {
            (Vec::new(), Vec::new(), CurveEnd::ParameterRange)
        } else {
            tracer.follow(kind, &seed, 1.0)
        };
        let (back, back_folds, back_end) = if fwd_end == CurveEnd::Closed {
            (Vec::new(), Vec::new(), CurveEnd::Closed)
        } else if at_edge(seed.parameter, -1.0) {
            (Vec::new(), Vec::new(), CurveEnd::ParameterRange)
        } else {
            tracer.follow(kind, &seed, -1.0)
        };
        let mut points: Vec<CurvePoint> = back.into_iter().rev().collect();
        points.push(start);
        points.extend(fwd);
        let mut folds: Vec<Fold> = back_folds.into_iter().rev().collect();
        folds.extend(fwd_folds);
        // Past an end that failed the curve may go on: a sweep a little farther seeds what is
        // there, and the boundaries in between are unknown.
        let unfinished = |e: &CurveEnd| matches!(e, CurveEnd::Failed(_) | CurveEnd::PointBudget);
        let mut gaps = Vec::new();
        let n = points.len();
        let ends = [
            (
                &back_end,
                &points[0],
                if n > 1 {
                    (points[0].parameter - points[1].parameter).signum()
                } else {
                    -1.0
                },
            ),
            (
                &fwd_end,
                &points[n - 1],
                if n > 1 {
                    (points[n - 1].parameter - points[n - 2].parameter).signum()
                } else {
                    1.0
                },
            ),
        ];
        let mut checks = Vec::new();
        for (end, p, heading) in ends {
            if !unfinished(end) || heading == 0.0 {
                continue;
            }
            let check = p.parameter + heading * 0.02 * (b - a);
            if check > a && check < b {
                gaps.push((p.parameter.min(check), p.parameter.max(check)));
                checks.push((check, p.parameter, p.speed));
            } else {
                let edge = if heading > 0.0 { b } else { a };
                gaps.push((p.parameter.min(edge), p.parameter.max(edge)));
            }
        }
        out.curves.push(Curve {
            kind,
            points,
            folds,
            ends: (back_end, fwd_end),
            gaps,
        });
        // The check sweeps of this curve (beyond its failed ends and its folds), in parallel.
        let mut jobs: Vec<(f64, String)> = checks
            .into_iter()
            .map(|(check, q, u)| {
                (
                    check,
                    format!("beyond the failed end of a curve at q = {q:.4} ({u:.3} m/s)"),
                )
            })
            .collect();
        if params.fold_sweeps {
            let new_folds: Vec<Fold> = out
                .curves
                .iter()
                .flat_map(|c| c.folds.iter().copied())
                .skip(swept_folds)
                .collect();
            swept_folds += new_folds.len();
            for f in new_folds {
                let beyond = f.parameter + if f.maximum { 1.0 } else { -1.0 } * 0.02 * (b - a);
                if beyond > a && beyond < b {
                    let reason = format!(
                        "beyond the fold at q = {:.4} ({:.3} m/s)",
                        f.parameter, f.speed
                    );
                    jobs.push((beyond, reason));
                }
            }
        }
        let swept: Vec<(SeedSweep, Vec<Seed>)> = {
            use rayon::prelude::*;
            let tracer = &tracer;
            jobs.into_par_iter()
                .map(|(q, reason)| tracer.seeds_at(q, reason))
                .collect()
        };
        for (record, seeds) in swept {
            out.sweeps.push(record);
            pending.extend(seeds);
        }
    }
    Ok(out)
}

impl BoundaryCurves {
    /// What went wrong, one line each: seeding sweeps or speeds that failed, crossings that
    /// seed no curve, curves that end early (and the parameter intervals left unknown), seeds
    /// that start no curve.
    pub fn warnings(&self) -> Vec<String> {
        self.warnings_of(|_| true)
    }

    /// [`BoundaryCurves::warnings`], of the curves `keep` selects only (the sweeps' and the
    /// seeds' all the same).
    pub fn warnings_of(&self, keep: impl Fn(&Curve) -> bool) -> Vec<String> {
        let mut out = Vec::new();
        for s in &self.sweeps {
            for (u, e) in &s.failures {
                let at = if u.is_nan() {
                    String::new()
                } else {
                    format!(" at {u} m/s")
                };
                out.push(format!(
                    "the seeding sweep at q = {} ({}) failed{at}: {e}",
                    s.parameter, s.reason
                ));
            }
            for (u, e) in &s.unsolved {
                out.push(format!(
                    "the crossing near {u:.3} m/s of the sweep at q = {} seeds no curve: {e}",
                    s.parameter
                ));
            }
        }
        for (i, c) in self.curves.iter().enumerate().filter(|(_, c)| keep(c)) {
            for end in [&c.ends.0, &c.ends.1] {
                if let CurveEnd::Failed(why) = end {
                    out.push(format!("curve {i} ends early: {why}"));
                }
            }
            for (from, to) in &c.gaps {
                out.push(format!(
                    "curve {i} may go on in q = {from}..{to}: the boundaries there are unknown"
                ));
            }
        }
        out.extend(self.notes.iter().cloned());
        out
    }

    /// Every boundary at parameter `q`, solved on the curves (the points from the curves'
    /// segments that span q, converged at q exactly), sorted by speed. Needs the family the
    /// curves were computed with.
    pub fn at(
        &self,
        family: &Family<'_>,
        options: &SystemOptions,
        params: &CurveParams,
        q: f64,
    ) -> Result<Vec<BoundaryAt>, SolveError> {
        let mut tracer = Tracer::new(family, options, params)?;
        let mut out: Vec<BoundaryAt> = Vec::new();
        for (i, c) in self.curves.iter().enumerate() {
            if let Some((from, to)) = c.gaps.iter().find(|(f, t)| q > *f && q < *t) {
                return Err(SolveError::Eigen(format!(
                    "the boundaries at q = {q} are unknown: curve {i} ({}) could not be \
                     continued across {from}..{to}",
                    crate::flutter_point::kind_name(c.kind)
                )));
            }
            // A curve of its seed alone.
            if let [p] = c.points.as_slice() {
                if (p.parameter - q).abs() <= 1e-12 * tracer.scale_q.max(q.abs()) {
                    out.push(BoundaryAt {
                        curve: i,
                        kind: c.kind,
                        onset: p.onset,
                        speed: p.speed,
                        frequency: p.frequency,
                        tip_u3: p.tip_u3,
                        element_u3: p.element_u3,
                    });
                }
                continue;
            }
            for solved in tracer.solve_on(c, q) {
                let (onset, s) = solved?;
                let p = tracer.curve_point(&s, onset)?;
                out.push(BoundaryAt {
                    curve: i,
                    kind: c.kind,
                    onset,
                    speed: p.speed,
                    frequency: p.frequency,
                    tip_u3: p.tip_u3,
                    element_u3: p.element_u3,
                });
            }
        }
        out.sort_by(|a, b| a.speed.total_cmp(&b.speed));
        // Two curves that are one (a seed traced again where a curve had failed before it).
        out.dedup_by(|b, a| {
            a.kind == b.kind
                && (a.speed - b.speed).abs() <= 1e-7 * a.speed
                && (a.frequency - b.frequency).abs() <= 1e-6 * a.frequency.max(1.0)
        });
        Ok(out)
    }
}
