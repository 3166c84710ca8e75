//! Direct solve of a stability boundary (theory.md §7.4): the speed where a root of the
//! linearised pencil sits on the imaginary axis, found by Newton on the steady state, the
//! eigen-condition and a normalisation of the eigenvector together, instead of by sweeping.
//!
//! Flutter (a Hopf point), unknowns `(x, U, ω, φ)` with φ complex:
//!
//! ```text
//!   R(x, 0; U)              = 0      steady state              (n)
//!   (A(x,U) + iω B(x,U)) φ  = 0      root s = iω               (n complex)
//!   lᴴ φ − 1                = 0      scale and phase of φ      (1 complex)
//! ```
//!
//! Divergence (ω = 0, φ real), unknowns `(x, U, φ)`: `R = 0`, `A φ = 0`, `lᵀ φ = 1`.
//! In the linear analysis (the paper's, about the undeformed state) `x` is the undeformed state
//! at `U` and the first row is dropped.
//!
//! Each Newton step is the exact Newton step of the whole system, by block elimination (the
//! Moore-Spence form): two solves with A for the steady part, then a bordered complex solve
//! with `A + iωB` (singular at the answer; the border makes it regular). The second
//! derivatives `d/dx[(A + iωB) φ]` along the two steady directions are exact, by the complex
//! step of the forward (dual-number) derivative of the residual ([`crate::scalar::Dual`]);
//! the derivatives in U, a parameter of the residual, are central differences of the analytic
//! pencil products (the residual is a polynomial of degree two in U in the attached-flow
//! model, where the central difference is exact up to rounding).

use num_complex::Complex64;

use crate::eigen::{eigen_near, inverse_iteration, Eigenpair, Pencil};
use crate::error::SolveError;
use crate::flutter::InstabilityKind;
use crate::newton::SparseStructure;
use crate::scalar::Dual;
use crate::static_solve::{self, SteadyParams};
use crate::system::{Inputs, System};

const ZERO: Complex64 = Complex64::new(0.0, 0.0);
const I: Complex64 = Complex64::new(0.0, 1.0);

/// Settings of a direct boundary solve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PointParams {
    /// About the undeformed state at each speed (the paper's "linear" analysis) instead of
    /// the nonlinear steady state.
    pub linear: bool,
    /// Convergence: every Newton step below this, relative (speed, frequency, state and
    /// vector in their max-norms). Default: 1e-10.
    pub tolerance: f64,
    /// Newton iterations before giving up. Default: 30.
    pub max_iterations: usize,
    /// The steady solve of the starting point (from a guess speed). Newton's tolerance there
    /// is also the tolerance of the steady rows at the answer.
    pub steady: SteadyParams,
}

impl Default for PointParams {
    fn default() -> Self {
        Self {
            linear: false,
            tolerance: 1e-10,
            max_iterations: 30,
            steady: SteadyParams {
                check_stability: false,
                ..SteadyParams::default()
            },
        }
    }
}

/// A converged boundary point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BoundaryPoint {
    /// Flutter (complex pair on the axis) or divergence (real root at zero).
    pub kind: InstabilityKind,
    /// Flight speed [m/s].
    pub speed: f64,
    /// Frequency ω of the root iω [rad/s] (0 for divergence).
    pub frequency: f64,
    /// The steady state at the boundary (scaled; the undeformed state for a linear analysis).
    #[serde(skip)]
    pub state: Vec<f64>,
    /// The eigenvector φ (scaled state space), normalised by lᴴ φ = 1.
    #[serde(skip)]
    pub vector: Vec<Complex64>,
    /// Newton iterations.
    pub iterations: usize,
    /// Largest relative Newton step of each iteration.
    pub step_history: Vec<f64>,
    /// The independent check: the normwise backward error |(A + iωB)φ|∞ / ((|A|∞ + ω|B|∞)|φ|∞)
    /// of the root, with the pencil assembled at the answer.
    pub eigen_residual: f64,
}

/// Where a boundary solve starts: a speed and a root of the pencil there (from a sweep's
/// crossing, or the linear boundary), with the steady state and the eigenvector if known.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryGuess {
    /// Speed [m/s].
    pub speed: f64,
    /// The root near the axis (Im ≥ 0; its real part is the distance to the boundary).
    pub eigenvalue: Complex64,
    /// Steady state at `speed` (None: solved).
    pub state: Option<Vec<f64>>,
    /// Eigenvector of `eigenvalue` (None: found by an eigen search near it).
    pub vector: Option<Vec<Complex64>>,
}

/// Direct solver of flutter and divergence points of one system.
#[derive(Debug)]
pub struct BoundarySolver<'a> {
    system: &'a System,
    params: PointParams,
    /// Pattern of A (the steady Newton matrix, rows unweighted as in the pencil).
    steady: SparseStructure,
    /// Residual pieces in the pencil's rows.
    eval: Evaluator<'a>,
}

/// The Newton iterate.
#[derive(Debug, Clone)]
pub(crate) struct Iterate {
    pub(crate) x: Vec<f64>,
    pub(crate) speed: f64,
    pub(crate) omega: f64,
    pub(crate) phi: Vec<Complex64>,
}

impl<'a> BoundarySolver<'a> {
    /// Analyse the patterns of a system with airloads.
    pub fn new(system: &'a System, params: PointParams) -> Result<Self, SolveError> {
        if !system.has_aerodynamics() {
            return Err(SolveError::BadInput(
                "a flutter or divergence point needs a model with lifting members".into(),
            ));
        }
        if params.tolerance.is_nan() || params.tolerance <= 0.0 || params.max_iterations == 0 {
            return Err(SolveError::BadInput(
                "the boundary solve needs a positive tolerance and at least one iteration".into(),
            ));
        }
        Ok(Self {
            system,
            params,
            steady: SparseStructure::new(system.len(), system.pattern_a())?,
            eval: Evaluator::new(system),
        })
    }

    /// A solver of `system` with the sparsity analysis of its steady Jacobian already done
    /// (`steady`, from [`BoundarySolver::steady_structure`] of a system with the same
    /// patterns: the caller checks that).
    pub(crate) fn with_structure(
        system: &'a System,
        params: PointParams,
        steady: SparseStructure,
    ) -> Result<Self, SolveError> {
        if !system.has_aerodynamics() {
            return Err(SolveError::BadInput(
                "a flutter or divergence point needs a model with lifting members".into(),
            ));
        }
        Ok(Self {
            system,
            params,
            steady,
            eval: Evaluator::new(system),
        })
    }

    /// The sparsity analysis of the steady Jacobian.
    pub(crate) fn steady_structure(&self) -> &SparseStructure {
        &self.steady
    }

    /// The parameter row of a Newton step at `it` from the systems at q ∓ h.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn parameter_row(
        &self,
        it: &Iterate,
        minus: &System,
        plus: &System,
        h: f64,
        c_speed: f64,
        c_param: f64,
        rhs: f64,
    ) -> ParameterRow {
        let s = it.omega * I;
        let (em, ep) = (Evaluator::new(minus), Evaluator::new(plus));
        let d = |a: &[f64], b: &[f64]| -> Vec<f64> {
            a.iter().zip(b).map(|(a, b)| (b - a) / (2.0 * h)).collect()
        };
        let (pm, pp) = (
            em.product(&it.x, it.speed, s, &it.phi),
            ep.product(&it.x, it.speed, s, &it.phi),
        );
        let at = |sys: &System| sys.initial_state_at(&sys.operating_point().at_speed(it.speed));
        ParameterRow {
            residual: if self.params.linear {
                vec![0.0; it.x.len()]
            } else {
                d(
                    &em.steady_residual(&it.x, it.speed),
                    &ep.steady_residual(&it.x, it.speed),
                )
            },
            product: pm
                .iter()
                .zip(&pp)
                .map(|(a, b)| (b - a) / (2.0 * h))
                .collect(),
            undeformed: d(&at(minus), &at(plus)),
            c_speed,
            c_param,
            rhs,
        }
    }

    /// The bordered matrix of the normalisation φ_k = 1: A + sB with a last column (the
    /// border vector, dense) and a last row with one entry, at column k. (A dense normalisation
    /// row lᴴφ = 1 made the sparse LU fill in completely: 0.6 s per factorisation at 1600
    /// unknowns.)
    pub(crate) fn border(&self, k: usize) -> Result<Border, SolveError> {
        let n = self.system.len();
        let mut pattern: Vec<(usize, usize)> = self
            .system
            .pattern_a()
            .iter()
            .chain(self.system.pattern_b())
            .copied()
            .collect();
        pattern.extend((0..n).map(|i| (i, n)));
        pattern.push((n, k));
        Ok(Border {
            k,
            structure: SparseStructure::new(n + 1, &pattern)?,
        })
    }

    fn inputs(&self, speed: f64) -> Inputs {
        self.system.operating_point().at_speed(speed)
    }

    /// The state about which the pencil is taken at `speed` from a starting state: the
    /// undeformed state (linear) or the steady state continued from `guess`.
    fn base_state(&self, speed: f64, guess: Option<&[f64]>) -> Result<Vec<f64>, SolveError> {
        let inputs = self.inputs(speed);
        if self.params.linear {
            return Ok(self.system.initial_state_at(&inputs));
        }
        static_solve::solve_at(self.system, &inputs, &self.params.steady, guess).map(|s| s.x)
    }

    /// The root of the pencil at `speed` nearest `eigenvalue` and the steady state: a
    /// starting point for [`BoundarySolver::solve`].
    pub fn guess_at(
        &self,
        speed: f64,
        eigenvalue: Complex64,
        state: Option<&[f64]>,
    ) -> Result<BoundaryGuess, SolveError> {
        let x = self.base_state(speed, state)?;
        let pencil = Pencil::at_steady_state(self.system, &x, &self.inputs(speed))?;
        let root = nearest_root(&pencil, eigenvalue)?;
        Ok(BoundaryGuess {
            speed,
            eigenvalue: root.value,
            state: Some(x),
            vector: Some(root.vector),
        })
    }

    /// Solve for the boundary point of `kind` from `guess`. An iteration that does not reach
    /// the tolerance is an error, never a point.
    pub fn solve(
        &self,
        kind: InstabilityKind,
        guess: &BoundaryGuess,
    ) -> Result<BoundaryPoint, SolveError> {
        if !(guess.speed.is_finite() && guess.speed > 0.0) {
            return Err(SolveError::BadInput(format!(
                "the boundary solve needs a positive start speed, not {}",
                guess.speed
            )));
        }
        let start = match (&guess.state, &guess.vector) {
            (Some(x), Some(v)) if x.len() == self.system.len() && v.len() == x.len() => {
                BoundaryGuess {
                    state: Some(x.clone()),
                    vector: Some(v.clone()),
                    ..guess.clone()
                }
            }
            _ => self.guess_at(guess.speed, guess.eigenvalue, guess.state.as_deref())?,
        };
        let (x, phi) = (start.state.unwrap(), start.vector.unwrap());
        let omega = match kind {
            InstabilityKind::Flutter => start.eigenvalue.im.abs(),
            InstabilityKind::Divergence => 0.0,
        };
        if kind == InstabilityKind::Flutter && omega <= 0.0 {
            return Err(SolveError::BadInput(
                "a flutter point needs a complex root to start from (Im s > 0)".into(),
            ));
        }
        // Divergence: a real vector (the eigenvector of a real root, up to a phase).
        let phi = match kind {
            InstabilityKind::Flutter => phi,
            InstabilityKind::Divergence => real_part_of_phase(&phi),
        };
        // Normalise on the largest entry: φ_k = 1.
        let k = largest_entry(&phi);
        let scale = phi[k];
        let phi: Vec<Complex64> = phi.iter().map(|v| v / scale).collect();
        let border = self.border(k)?;
        let mut it = Iterate {
            x,
            speed: start.speed,
            omega,
            phi,
        };
        let mut history = Vec::new();
        for iteration in 1..=self.params.max_iterations {
            let step = self.newton_step(kind, &it, &border, None)?;
            let size = step.relative_size(&it);
            history.push(size);
            it.apply(&step, self.params.linear);
            if self.params.linear {
                it.x = self.system.initial_state_at(&self.inputs(it.speed));
            }
            if !(it.speed.is_finite() && it.speed > 0.0) {
                return Err(SolveError::Eigen(format!(
                    "the {} point iteration left the positive speeds (U = {:.4e} m/s at \
                     iteration {iteration}): start nearer the boundary",
                    kind_name(kind),
                    it.speed
                )));
            }
            if size <= self.params.tolerance {
                return self.finish(kind, it, iteration, history);
            }
        }
        Err(SolveError::Eigen(format!(
            "the {} point did not converge in {} Newton iterations (last relative step {:.2e}, \
             U = {:.6} m/s, ω = {:.6} rad/s)",
            kind_name(kind),
            self.params.max_iterations,
            history.last().copied().unwrap_or(f64::NAN),
            it.speed,
            it.omega
        )))
    }

    /// Check the converged iterate independently and package it.
    pub(crate) fn finish(
        &self,
        kind: InstabilityKind,
        it: Iterate,
        iterations: usize,
        step_history: Vec<f64>,
    ) -> Result<BoundaryPoint, SolveError> {
        let inputs = self.inputs(it.speed);
        if !self.params.linear {
            let mut r = vec![0.0; self.system.len()];
            self.system
                .residual(&it.x, &vec![0.0; it.x.len()], &inputs, &mut r);
            let worst = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let tol = self.params.steady.newton.tolerance;
            if worst.is_nan() || worst > tol {
                return Err(SolveError::Eigen(format!(
                    "the {} point iteration converged in its steps, but the steady residual \
                     is {worst:.2e} (tolerance {tol:.1e})",
                    kind_name(kind)
                )));
            }
        }
        let (av, bv) = self.pencil_values(&it.x, it.speed);
        let eigen_residual = self.eval.backward_error(&av, &bv, it.omega * I, &it.phi);
        if eigen_residual.is_nan() || eigen_residual > EIGEN_RESIDUAL_LIMIT {
            return Err(SolveError::Eigen(format!(
                "the {} point iteration converged in its steps, but the root iω is not an \
                 eigenvalue of the pencil there (relative residual {eigen_residual:.2e})",
                kind_name(kind)
            )));
        }
        self.system
            .check_ranges(&it.x, &inputs)
            .map_err(|e| SolveError::Eigen(format!("at the {} point: {e}", kind_name(kind))))?;
        Ok(BoundaryPoint {
            kind,
            speed: it.speed,
            frequency: it.omega,
            state: it.x,
            vector: it.phi,
            iterations,
            step_history,
            eigen_residual,
        })
    }

    /// The exact Newton step of the boundary system at `it` (module documentation); with a
    /// [`ParameterRow`], the parameter is one more unknown and the row closes the system (the
    /// step of a pseudo-arclength corrector, [`crate::flutter_boundary`]).
    pub(crate) fn newton_step(
        &self,
        kind: InstabilityKind,
        it: &Iterate,
        border: &Border,
        parameter: Option<&ParameterRow>,
    ) -> Result<Step, SolveError> {
        let n = self.system.len();
        let s = it.omega * I;
        let (av, bv) = self.pencil_values(&it.x, it.speed);
        // Residuals of the eigen-condition and the normalisation.
        let f2 = self.apply(&av, &bv, s, &it.phi);
        let f3 = it.phi[border.k] - 1.0;
        // Steady directions: dx = a0 + a1 dU (+ a2 dq).
        let delta = SPEED_STEP * it.speed;
        let (a0, a1, a2) = if self.params.linear {
            let up = self.system.initial_state_at(&self.inputs(it.speed + delta));
            let down = self.system.initial_state_at(&self.inputs(it.speed - delta));
            let a1: Vec<f64> = up
                .iter()
                .zip(&down)
                .map(|(u, d)| (u - d) / (2.0 * delta))
                .collect();
            (vec![0.0; n], a1, parameter.map(|p| p.undeformed.clone()))
        } else {
            let f1 = self.steady_residual(&it.x, it.speed);
            let up = self.steady_residual(&it.x, it.speed + delta);
            let down = self.steady_residual(&it.x, it.speed - delta);
            let columns = if parameter.is_some() { 3 } else { 2 };
            let mut rhs = faer::Mat::<f64>::from_fn(n, columns, |i, k| match k {
                0 => -f1[i],
                1 => -(up[i] - down[i]) / (2.0 * delta),
                _ => parameter.map_or(0.0, |p| -p.residual[i]),
            });
            let lu = self.steady.factor(&av).map_err(|e| {
                SolveError::Eigen(format!(
                    "the steady Jacobian at the iterate is singular ({e})"
                ))
            })?;
            lu.solve_in_place(rhs.as_mut());
            let column = |k: usize| -> Vec<f64> { (0..n).map(|i| rhs[(i, k)]).collect() };
            (column(0), column(1), parameter.map(|_| column(2)))
        };
        // d[(A + sB)φ]/dU at fixed x, and along the steady directions.
        let up = self.eval.product(&it.x, it.speed + delta, s, &it.phi);
        let down = self.eval.product(&it.x, it.speed - delta, s, &it.phi);
        let g_u: Vec<Complex64> = up
            .iter()
            .zip(&down)
            .map(|(u, d)| (u - d) / (2.0 * delta))
            .collect();
        let g0 = if self.params.linear {
            vec![ZERO; n]
        } else {
            self.pencil_product_derivative(&it.x, it.speed, s, &it.phi, &a0)
        };
        let g1 = self.pencil_product_derivative(&it.x, it.speed, s, &it.phi, &a1);
        let r0: Vec<Complex64> = f2.iter().zip(&g0).map(|(f, g)| -f - g).collect();
        let r1: Vec<Complex64> = g1.iter().zip(&g_u).map(|(g, u)| -(g + u)).collect();
        let r2: Option<Vec<Complex64>> = a2.as_ref().zip(parameter).map(|(a2, p)| {
            let g2 = self.pencil_product_derivative(&it.x, it.speed, s, &it.phi, a2);
            g2.iter().zip(&p.product).map(|(g, d)| -(g + d)).collect()
        });
        let combine = |a: &[f64], b: &[f64], c: Option<&Vec<f64>>, du: f64, dq: f64| -> Vec<f64> {
            (0..n)
                .map(|i| a[i] + b[i] * du + c.map_or(0.0, |c| c[i] * dq))
                .collect()
        };
        match kind {
            InstabilityKind::Flutter => {
                // [A + sB, iBφ; lᴴ, 0] [y; τ] = [r; ρ], τ = dω − i dσ: dU makes Im τ = 0
                // (and the parameter row fixes dq).
                let bphi = self.apply_b(&bv, &it.phi);
                let column: Vec<Complex64> = bphi.iter().map(|b| I * b).collect();
                let columns = if r2.is_some() { 3 } else { 2 };
                let mut rhs =
                    faer::Mat::<Complex64>::from_fn(n + 1, columns, |i, k| match (i < n, k) {
                        (true, 0) => r0[i],
                        (true, 1) => r1[i],
                        (true, _) => r2.as_ref().map_or(ZERO, |r| r[i]),
                        (false, 0) => -f3,
                        (false, _) => ZERO,
                    });
                self.bordered_solve(&av, &bv, s, &column, border, rhs.as_mut(), false)?;
                let (t0, t1) = (rhs[(n, 0)], rhs[(n, 1)]);
                let (du, dq) = match parameter {
                    None => {
                        if t1.im == 0.0 || !t1.im.is_finite() {
                            return Err(SolveError::Eigen(
                                "the root does not move off the imaginary axis with the speed \
                                 (transversality fails): no flutter point here"
                                    .into(),
                            ));
                        }
                        (-t0.im / t1.im, 0.0)
                    }
                    Some(p) => {
                        // [Im t1, Im t2; c_U, c_q] [dU; dq] = [−Im t0; rhs].
                        let t2 = rhs[(n, 2)];
                        let det = t1.im * p.c_param - t2.im * p.c_speed;
                        let scale = (t1.im * p.c_param).abs() + (t2.im * p.c_speed).abs();
                        if det.is_nan() || det.abs() <= 1e-14 * scale {
                            return Err(SolveError::Eigen(
                                "the flutter boundary system with the parameter row is singular \
                                 (the row is tangent to the boundary curve)"
                                    .into(),
                            ));
                        }
                        (
                            (-t0.im * p.c_param - t2.im * p.rhs) / det,
                            (t1.im * p.rhs + t0.im * p.c_speed) / det,
                        )
                    }
                };
                let t2 = if parameter.is_some() {
                    rhs[(n, 2)]
                } else {
                    ZERO
                };
                Ok(Step {
                    dx: combine(&a0, &a1, a2.as_ref(), du, dq),
                    du,
                    dq,
                    domega: (t0 + t1 * du + t2 * dq).re,
                    dphi: (0..n)
                        .map(|i| {
                            rhs[(i, 0)]
                                + rhs[(i, 1)] * du
                                + if parameter.is_some() {
                                    rhs[(i, 2)] * dq
                                } else {
                                    ZERO
                                }
                        })
                        .collect(),
                })
            }
            InstabilityKind::Divergence => {
                // Real: [A, g; lᵀ, 0] [dφ; dU] = [r0; −f3] (+ [r2; 0] dq), g = −r1 (real
                // parts; φ is real).
                let column: Vec<Complex64> =
                    r1.iter().map(|r| Complex64::new(-r.re, 0.0)).collect();
                let columns = if r2.is_some() { 2 } else { 1 };
                let mut rhs =
                    faer::Mat::<Complex64>::from_fn(n + 1, columns, |i, k| match (i < n, k) {
                        (true, 0) => Complex64::new(r0[i].re, 0.0),
                        (true, _) => Complex64::new(r2.as_ref().map_or(0.0, |r| r[i].re), 0.0),
                        (false, 0) => Complex64::new(-f3.re, 0.0),
                        (false, _) => ZERO,
                    });
                self.bordered_solve(&av, &bv, ZERO, &column, border, rhs.as_mut(), false)?;
                let dq = match parameter {
                    None => 0.0,
                    Some(p) => {
                        // dU = dU0 + dU2 dq; c_U dU + c_q dq = rhs.
                        let (du0, du2) = (rhs[(n, 0)].re, rhs[(n, 1)].re);
                        let den = p.c_speed * du2 + p.c_param;
                        if den.is_nan()
                            || den.abs() <= 1e-14 * (p.c_speed * du2).abs().max(p.c_param.abs())
                        {
                            return Err(SolveError::Eigen(
                                "the divergence boundary system with the parameter row is \
                                 singular (the row is tangent to the boundary curve)"
                                    .into(),
                            ));
                        }
                        (p.rhs - p.c_speed * du0) / den
                    }
                };
                let second = |i: usize| -> f64 {
                    if parameter.is_some() {
                        rhs[(i, 1)].re * dq
                    } else {
                        0.0
                    }
                };
                let du = rhs[(n, 0)].re + second(n);
                Ok(Step {
                    dx: combine(&a0, &a1, a2.as_ref(), du, dq),
                    du,
                    dq,
                    domega: 0.0,
                    dphi: (0..n)
                        .map(|i| Complex64::new(rhs[(i, 0)].re + second(i), 0.0))
                        .collect(),
                })
            }
        }
    }

    /// Solve the bordered system M = [A + sB, c; e_kᵀ, 0] in place (Mᵀ if `transpose`).
    #[allow(clippy::too_many_arguments)]
    fn bordered_solve(
        &self,
        av: &[f64],
        bv: &[f64],
        s: Complex64,
        column: &[Complex64],
        border: &Border,
        rhs: faer::MatMut<'_, Complex64>,
        transpose: bool,
    ) -> Result<(), SolveError> {
        let vals: Vec<Complex64> = av
            .iter()
            .map(|&v| Complex64::new(v, 0.0))
            .chain(bv.iter().map(|&v| s * v))
            .chain(column.iter().copied())
            .chain(std::iter::once(Complex64::new(1.0, 0.0)))
            .collect();
        let lu = border.structure.factor(&vals).map_err(|e| {
            SolveError::Eigen(format!(
                "the bordered eigen-condition matrix is singular ({e}): the root is not simple \
                 or the start is far from a boundary"
            ))
        })?;
        let mut rhs = rhs;
        if transpose {
            lu.solve_transpose_in_place(rhs.as_mut());
        } else {
            lu.solve_in_place(rhs.as_mut());
        }
        if (0..rhs.nrows()).any(|i| (0..rhs.ncols()).any(|k| !rhs[(i, k)].is_finite())) {
            return Err(SolveError::Eigen(
                "the bordered eigen-condition matrix is singular: the root is not simple".into(),
            ));
        }
        Ok(())
    }

    fn steady_residual(&self, x: &[f64], speed: f64) -> Vec<f64> {
        self.eval.steady_residual(x, speed)
    }

    fn pencil_values(&self, x: &[f64], speed: f64) -> (Vec<f64>, Vec<f64>) {
        self.eval.pencil_values(x, speed)
    }

    fn apply(&self, av: &[f64], bv: &[f64], s: Complex64, phi: &[Complex64]) -> Vec<Complex64> {
        self.eval.apply(av, bv, s, phi)
    }

    fn apply_b(&self, bv: &[f64], phi: &[Complex64]) -> Vec<Complex64> {
        self.eval.apply(
            &vec![0.0; self.system.pattern_a().len()],
            bv,
            Complex64::new(1.0, 0.0),
            phi,
        )
    }

    /// d/dt [(A + sB)(x + t w) φ] at t = 0, exactly: the mixed second derivative of the
    /// residual along (w, 0) and (φ, sφ), as the complex step (imaginary part) of the dual
    /// (ε) part, for the real and the imaginary part of φ.
    pub fn pencil_product_derivative(
        &self,
        x: &[f64],
        speed: f64,
        s: Complex64,
        phi: &[Complex64],
        w: &[f64],
    ) -> Vec<Complex64> {
        let n = x.len();
        let inputs = self.inputs(speed);
        let sphi: Vec<Complex64> = phi.iter().map(|p| s * p).collect();
        let part = |pick: fn(Complex64) -> f64| -> Vec<f64> {
            let xs: Vec<Dual> = (0..n)
                .map(|k| {
                    Dual::new(
                        Complex64::new(x[k], COMPLEX_STEP * pick(phi[k])),
                        Complex64::new(w[k], 0.0),
                    )
                })
                .collect();
            let xds: Vec<Dual> = (0..n)
                .map(|k| Dual::constant(Complex64::new(0.0, COMPLEX_STEP * pick(sphi[k]))))
                .collect();
            let mut r = vec![Dual::constant(ZERO); n];
            self.system.residual_dual(&xs, &xds, &inputs, &mut r);
            r.iter().map(|v| v.eps.im / COMPLEX_STEP).collect()
        };
        let re = part(|c| c.re);
        let im = part(|c| c.im);
        (0..n)
            .map(|k| Complex64::new(re[k], im[k]) * self.eval.weights[k])
            .collect()
    }
}

/// The pieces of the boundary equations of one system, in the pencil's rows (kinematic rows
/// unweighted, [`System::kinematic_row_unweights`]).
#[derive(Debug)]
struct Evaluator<'s> {
    system: &'s System,
    weights: Vec<f64>,
}

impl<'s> Evaluator<'s> {
    fn new(system: &'s System) -> Self {
        Self {
            system,
            weights: system.kinematic_row_unweights(),
        }
    }

    /// W (A + sB) φ at (x, U) by one dual evaluation of the residual, R(x + εφ, εsφ): its ε
    /// part, exact (no Jacobian assembled).
    fn product(&self, x: &[f64], speed: f64, s: Complex64, phi: &[Complex64]) -> Vec<Complex64> {
        let n = x.len();
        let xs: Vec<Dual> = (0..n)
            .map(|k| Dual::new(Complex64::new(x[k], 0.0), phi[k]))
            .collect();
        let xds: Vec<Dual> = (0..n).map(|k| Dual::new(ZERO, s * phi[k])).collect();
        let mut r = vec![Dual::constant(ZERO); n];
        let inputs = self.system.operating_point().at_speed(speed);
        self.system.residual_dual(&xs, &xds, &inputs, &mut r);
        r.iter()
            .zip(&self.weights)
            .map(|(v, w)| v.eps * *w)
            .collect()
    }

    /// Normwise backward error of an eigenpair, |(A + sB)φ|∞ / ((|A|∞ + |s| |B|∞) |φ|∞)
    /// (Tisseur 2000, for the pencil in the rows of `av`, `bv`).
    fn backward_error(&self, av: &[f64], bv: &[f64], s: Complex64, phi: &[Complex64]) -> f64 {
        let n = phi.len();
        let row_sums = |vals: &[f64], pattern: &[(usize, usize)]| {
            let mut r = vec![0.0f64; n];
            for (v, &(i, _)) in vals.iter().zip(pattern) {
                r[i] += v.abs();
            }
            r.into_iter().fold(0.0, f64::max)
        };
        let a = row_sums(av, self.system.pattern_a());
        let b = row_sums(bv, self.system.pattern_b());
        let r = self
            .apply(av, bv, s, phi)
            .iter()
            .map(|c| c.norm())
            .fold(0.0, f64::max);
        let v = phi.iter().map(|c| c.norm()).fold(0.0, f64::max);
        let scale = (a + s.norm() * b) * v;
        if scale > 0.0 {
            r / scale
        } else {
            f64::INFINITY
        }
    }

    /// W R(x, 0; U): the steady residual with the pencil's row weights.
    fn steady_residual(&self, x: &[f64], speed: f64) -> Vec<f64> {
        let mut r = vec![0.0; x.len()];
        self.system.residual(
            x,
            &vec![0.0; x.len()],
            &self.system.operating_point().at_speed(speed),
            &mut r,
        );
        r.iter().zip(&self.weights).map(|(r, w)| r * w).collect()
    }

    /// Values of W A and W B at (x, U), in pattern order.
    fn pencil_values(&self, x: &[f64], speed: f64) -> (Vec<f64>, Vec<f64>) {
        let (mut av, mut bv) = (Vec::new(), Vec::new());
        self.system.jacobians(
            x,
            &vec![0.0; x.len()],
            &self.system.operating_point().at_speed(speed),
            &mut av,
            &mut bv,
        );
        for (v, &(r, _)) in av.iter_mut().zip(self.system.pattern_a()) {
            *v *= self.weights[r];
        }
        for (v, &(r, _)) in bv.iter_mut().zip(self.system.pattern_b()) {
            *v *= self.weights[r];
        }
        (av, bv)
    }

    /// (A + sB) φ from pattern-order values.
    fn apply(&self, av: &[f64], bv: &[f64], s: Complex64, phi: &[Complex64]) -> Vec<Complex64> {
        let mut y = vec![ZERO; phi.len()];
        for (v, &(r, c)) in av.iter().zip(self.system.pattern_a()) {
            y[r] += *v * phi[c];
        }
        for (v, &(r, c)) in bv.iter().zip(self.system.pattern_b()) {
            y[r] += s * *v * phi[c];
        }
        y
    }
}

/// The complex step of the second-derivative evaluation (as in the complex-step checks).
const COMPLEX_STEP: f64 = 1e-30;

/// Relative speed step of the central differences in U.
const SPEED_STEP: f64 = 1e-4;

/// The relative residual of the converged root above which the answer is refused.
const EIGEN_RESIDUAL_LIMIT: f64 = 1e-8;

/// A Newton step of the boundary system.
pub(crate) struct Step {
    pub(crate) dx: Vec<f64>,
    pub(crate) du: f64,
    /// The parameter's change (0 unless it is an unknown).
    pub(crate) dq: f64,
    pub(crate) domega: f64,
    pub(crate) dphi: Vec<Complex64>,
}

/// The parameter q of a boundary curve as an unknown of the Newton step: the derivatives of
/// the residual pieces with respect to q at the iterate (central differences of the systems
/// at q ± h), and the row that closes the system, `c_U dU + c_q dq = rhs` (a pseudo-arclength
/// row, or a fixed speed or parameter).
#[derive(Debug, Clone)]
pub(crate) struct ParameterRow {
    /// W ∂R(x, 0)/∂q.
    pub(crate) residual: Vec<f64>,
    /// W ∂[(A + sB)φ]/∂q at fixed (x, U, s, φ).
    pub(crate) product: Vec<Complex64>,
    /// ∂x₀/∂q, the undeformed state's derivative (the base of a linear analysis).
    pub(crate) undeformed: Vec<f64>,
    pub(crate) c_speed: f64,
    pub(crate) c_param: f64,
    pub(crate) rhs: f64,
}

impl Step {
    /// The largest relative change it makes.
    pub(crate) fn relative_size(&self, it: &Iterate) -> f64 {
        let xs = it.x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let ps = it.phi.iter().fold(0.0f64, |m, v| m.max(v.norm()));
        let dx = self.dx.iter().fold(0.0f64, |m, v| m.max(v.abs())) / xs;
        let dp = self.dphi.iter().fold(0.0f64, |m, v| m.max(v.norm())) / ps;
        let du = self.du.abs() / it.speed;
        let dw = self.domega.abs() / it.omega.max(1.0);
        let worst = dx.max(dp).max(du).max(dw);
        if worst.is_finite() {
            worst
        } else {
            f64::INFINITY
        }
    }
}

impl Iterate {
    pub(crate) fn apply(&mut self, step: &Step, linear: bool) {
        if !linear {
            self.x.iter_mut().zip(&step.dx).for_each(|(x, d)| *x += d);
        }
        self.speed += step.du;
        self.omega += step.domega;
        self.phi
            .iter_mut()
            .zip(&step.dphi)
            .for_each(|(p, d)| *p += d);
    }
}

pub(crate) fn kind_name(kind: InstabilityKind) -> &'static str {
    match kind {
        InstabilityKind::Flutter => "flutter",
        InstabilityKind::Divergence => "divergence",
    }
}

/// Index of the entry of largest modulus.
pub(crate) fn largest_entry(v: &[Complex64]) -> usize {
    (0..v.len())
        .max_by(|&a, &b| v[a].norm().total_cmp(&v[b].norm()))
        .unwrap_or(0)
}

/// The bordered matrix of one normalisation (see [`BoundarySolver::border`]).
pub(crate) struct Border {
    pub(crate) k: usize,
    structure: SparseStructure,
}

/// The eigenvector of a real root turned to its real form (the phase of its largest entry
/// removed), then its real part.
pub(crate) fn real_part_of_phase(v: &[Complex64]) -> Vec<Complex64> {
    let big = v
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap_or(Complex64::new(1.0, 0.0));
    let phase = if big.norm() > 0.0 {
        big.conj() / big.norm()
    } else {
        Complex64::new(1.0, 0.0)
    };
    v.iter()
        .map(|c| Complex64::new((c * phase).re, 0.0))
        .collect()
}

/// The eigenpair of the pencil nearest `target` (Im ≥ 0).
fn nearest_root(pencil: &Pencil, target: Complex64) -> Result<Eigenpair, SolveError> {
    // Shift slightly off the target so that A + σB is regular even on a root.
    let shift = target + Complex64::new(1e-7, 1e-7) * (1.0 + target.norm());
    let mut roots = eigen_near(pencil, shift, 4)?;
    roots.sort_by(|a, b| {
        (a.value - target)
            .norm()
            .total_cmp(&(b.value - target).norm())
    });
    let mut best = roots
        .into_iter()
        .next()
        .ok_or_else(|| SolveError::Eigen(format!("no eigenvalue near {target}")))?;
    if best.value.im < 0.0 {
        best.value = best.value.conj();
        best.vector.iter_mut().for_each(|v| *v = v.conj());
    }
    // Polish (the Krylov pair is accurate to its own tolerance only).
    if let Ok(p) = inverse_iteration(
        pencil,
        best.value + 1e-9 * (1.0 + best.value.norm()),
        &best.vector,
        1e-13,
        10,
    ) {
        if (p.value - best.value).norm() <= 1e-6 * (1.0 + best.value.norm()) {
            best = p;
        }
    }
    Ok(best)
}

/// The adjoint of a converged boundary point: what the derivative of its speed and frequency
/// with respect to any parameter needs, computed once (one left eigenvector, one transposed
/// steady solve); each parameter then costs two residual and two Jacobian evaluations of the
/// systems at the parameter's neighbours.
///
/// With `s` the root, `φ` and `z` its right and left eigenvectors (`zᵀ(A + sB) = 0`) and `q`
/// any parameter, the root moves by
///
/// ```text
///   ds/dq = −[ zᵀ ∂(A + sB)φ/∂q + zᵀ G dx/dq ] / (zᵀ B φ),   G w = d/dt (A + sB)(x + t w) φ,
///   dx/dq = −A⁻¹ ∂R/∂q,  so  zᵀ G dx/dq = −μᵀ ∂R/∂q  with  Aᵀ μ = Gᵀ z,
/// ```
///
/// and the boundary `Re s(U, q) = 0` moves by `dU/dq = −Re(ds/dq) / Re(ds/dU)`,
/// `dω/dq = Im(ds/dq) + Im(ds/dU) dU/dq` (divergence: `s` real, `dU/dq = −(ds/dq)/(ds/dU)`).
/// This is the adjoint of the whole boundary system of the module documentation.
#[derive(Debug, Clone)]
pub struct BoundaryAdjoint {
    point: BoundaryPoint,
    /// Left eigenvector z, zᵀ B φ = 1.
    left: Vec<Complex64>,
    /// Gᵀ z.
    g_z: Vec<Complex64>,
    /// A⁻ᵀ Gᵀ z (nonlinear analysis; None for a linear one).
    mu: Option<Vec<Complex64>>,
    /// ds/dU along the boundary family (total: the steady state moves with U).
    ds_du: Complex64,
}

/// Derivatives of a boundary point with respect to one parameter.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BoundarySensitivity {
    /// dU/dq [m/s per unit of q].
    pub speed: f64,
    /// dω/dq [rad/s per unit of q] (0 for divergence).
    pub frequency: f64,
    /// ds/dq of the root at the fixed speed [1/s per unit of q].
    pub root: Complex64,
}

impl BoundaryAdjoint {
    /// The point it belongs to.
    pub fn point(&self) -> &BoundaryPoint {
        &self.point
    }

    /// ds/dU of the root along the boundary family [1/s per m/s].
    pub fn root_speed_derivative(&self) -> Complex64 {
        self.ds_du
    }
}

impl BoundarySolver<'_> {
    /// The adjoint of a converged point of this solver.
    pub fn adjoint(&self, point: &BoundaryPoint) -> Result<BoundaryAdjoint, SolveError> {
        let n = self.system.len();
        if point.state.len() != n || point.vector.len() != n {
            return Err(SolveError::BadInput(
                "the boundary point belongs to another system".into(),
            ));
        }
        if point.kind == InstabilityKind::Divergence && !self.params.linear {
            return Err(SolveError::BadInput(
                "sensitivities of a nonlinear divergence point are not available: the steady \
                 Jacobian is singular there (the steady branch itself turns)"
                    .into(),
            ));
        }
        let (x, u, phi) = (&point.state, point.speed, &point.vector);
        let s = point.frequency * I;
        let (av, bv) = self.pencil_values(x, u);
        // Left eigenvector: [A + sB, Bφ; lᴴ, 0]ᵀ [z; ζ] = [0; 1] gives zᵀ(A + sB) = 0 and
        // zᵀ Bφ = 1 (ζ = 0 at a simple root).
        let bphi = self.apply_b(&bv, phi);
        let mut rhs = faer::Mat::<Complex64>::from_fn(n + 1, 1, |i, _| {
            if i < n {
                ZERO
            } else {
                Complex64::new(1.0, 0.0)
            }
        });
        let border = self.border(largest_entry(phi))?;
        self.bordered_solve(&av, &bv, s, &bphi, &border, rhs.as_mut(), true)?;
        let left: Vec<Complex64> = (0..n).map(|i| rhs[(i, 0)]).collect();
        self.check_left_vector(&av, &bv, s, &left)?;
        let g_z = self.second_derivative_transpose(x, u, s, phi, &left);
        let mu = if self.params.linear {
            None
        } else {
            let lu = self.steady.factor(&av).map_err(|e| {
                SolveError::Eigen(format!(
                    "the steady Jacobian at the point is singular ({e})"
                ))
            })?;
            let mut m = faer::Mat::<f64>::from_fn(n, 2, |i, k| match k {
                0 => g_z[i].re,
                _ => g_z[i].im,
            });
            lu.solve_transpose_in_place(m.as_mut());
            Some(
                (0..n)
                    .map(|i| Complex64::new(m[(i, 0)], m[(i, 1)]))
                    .collect(),
            )
        };
        let mut adjoint = BoundaryAdjoint {
            point: point.clone(),
            left,
            g_z,
            mu,
            ds_du: ZERO,
        };
        // The speed as the parameter: the same system at U ± δ.
        let delta = SPEED_STEP * u;
        let at = |v: f64| -> Neighbour {
            Neighbour {
                residual: self.steady_residual(x, v),
                product: self.eval.product(x, v, s, phi),
                undeformed: self.system.initial_state_at(&self.inputs(v)),
            }
        };
        adjoint.ds_du = adjoint.root_derivative(&at(u - delta), &at(u + delta), delta);
        if point.kind == InstabilityKind::Flutter && adjoint.ds_du.re == 0.0 {
            return Err(SolveError::Eigen(
                "the root does not cross the axis with the speed (Re ds/dU = 0)".into(),
            ));
        }
        Ok(adjoint)
    }

    /// Derivatives of the point with respect to a parameter q, from the systems built at
    /// q − h and q + h (the same mesh and state layout).
    pub fn sensitivity(
        &self,
        adjoint: &BoundaryAdjoint,
        minus: &System,
        plus: &System,
        h: f64,
    ) -> Result<BoundarySensitivity, SolveError> {
        let n = self.system.len();
        if minus.len() != n || plus.len() != n {
            return Err(SolveError::BadInput(format!(
                "the perturbed models have {} and {} unknowns, the point {n}: a parameter \
                 that changes the mesh has no derivative",
                minus.len(),
                plus.len()
            )));
        }
        if !(h > 0.0 && h.is_finite()) {
            return Err(SolveError::BadInput(format!(
                "the parameter step must be positive, not {h}"
            )));
        }
        let p = &adjoint.point;
        let s = p.frequency * I;
        let at = |sys: &System| -> Neighbour {
            let ev = Evaluator::new(sys);
            Neighbour {
                residual: ev.steady_residual(&p.state, p.speed),
                product: ev.product(&p.state, p.speed, s, &p.vector),
                undeformed: sys.initial_state_at(&sys.operating_point().at_speed(p.speed)),
            }
        };
        let root = adjoint.root_derivative(&at(minus), &at(plus), h);
        let (speed, frequency) = match p.kind {
            InstabilityKind::Flutter => {
                let du = -root.re / adjoint.ds_du.re;
                (du, root.im + adjoint.ds_du.im * du)
            }
            InstabilityKind::Divergence => (-root.re / adjoint.ds_du.re, 0.0),
        };
        Ok(BoundarySensitivity {
            speed,
            frequency,
            root,
        })
    }

    /// zᵀ(A + sB) must vanish (relative to the size of its terms).
    fn check_left_vector(
        &self,
        av: &[f64],
        bv: &[f64],
        s: Complex64,
        z: &[Complex64],
    ) -> Result<(), SolveError> {
        let n = z.len();
        let (mut r, mut size) = (vec![ZERO; n], vec![0.0; n]);
        for (v, &(i, j)) in av.iter().zip(self.system.pattern_a()) {
            r[j] += z[i] * *v;
            size[j] += (z[i] * *v).norm();
        }
        for (v, &(i, j)) in bv.iter().zip(self.system.pattern_b()) {
            r[j] += z[i] * s * *v;
            size[j] += (z[i] * s * *v).norm();
        }
        let worst = r.iter().map(|c| c.norm()).fold(0.0, f64::max);
        let scale = size.iter().fold(0.0, |m: f64, v| m.max(*v));
        if worst <= EIGEN_RESIDUAL_LIMIT * scale {
            Ok(())
        } else {
            Err(SolveError::Eigen(format!(
                "the left eigenvector of the boundary root is inaccurate (relative residual \
                 {:.2e}): the root may not be simple",
                worst / scale
            )))
        }
    }

    /// Gᵀ z, G w = d/dt (A + sB)(x + t w) φ: G has the pattern of A, so columns that share
    /// no row are probed together (a greedy colouring; as many dual evaluations as colours).
    fn second_derivative_transpose(
        &self,
        x: &[f64],
        speed: f64,
        s: Complex64,
        phi: &[Complex64],
        z: &[Complex64],
    ) -> Vec<Complex64> {
        let n = x.len();
        let mut rows_of: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut cols_of: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &(i, j) in self.system.pattern_a() {
            rows_of[j].push(i);
            cols_of[i].push(j);
        }
        for r in rows_of.iter_mut().chain(cols_of.iter_mut()) {
            r.sort_unstable();
            r.dedup();
        }
        let mut colour = vec![usize::MAX; n];
        let mut colours = 0;
        let mut taken = Vec::new();
        for j in 0..n {
            taken.clear();
            for &i in &rows_of[j] {
                taken.extend(cols_of[i].iter().map(|&k| colour[k]));
            }
            let c = (0..).find(|c| !taken.contains(c)).unwrap_or(0);
            colour[j] = c;
            colours = colours.max(c + 1);
        }
        let mut out = vec![ZERO; n];
        for c in 0..colours {
            let w: Vec<f64> = colour
                .iter()
                .map(|&k| f64::from(u8::from(k == c)))
                .collect();
            let g = self.pencil_product_derivative(x, speed, s, phi, &w);
            for j in (0..n).filter(|&j| colour[j] == c) {
                out[j] = rows_of[j].iter().map(|&i| z[i] * g[i]).sum();
            }
        }
        out
    }
}

/// What the root derivative needs of the residual at a neighbour of the point in one
/// parameter (same state, vector and root).
struct Neighbour {
    /// W R(x, 0).
    residual: Vec<f64>,
    /// W (A + sB) φ.
    product: Vec<Complex64>,
    /// The undeformed state (the base of a linear analysis).
    undeformed: Vec<f64>,
}

impl BoundaryAdjoint {
    /// ds/dq from the neighbours at q ∓ h (central differences of exact pencil products).
    fn root_derivative(&self, minus: &Neighbour, plus: &Neighbour, h: f64) -> Complex64 {
        let d = |a: f64, b: f64| (b - a) / (2.0 * h);
        let direct: Complex64 = self
            .left
            .iter()
            .zip(minus.product.iter().zip(&plus.product))
            .map(|(z, (a, b))| z * (b - a) / (2.0 * h))
            .sum();
        let through_state: Complex64 = match &self.mu {
            // zᵀ G dx/dq = −μᵀ ∂R/∂q.
            Some(mu) => -mu
                .iter()
                .zip(minus.residual.iter().zip(&plus.residual))
                .map(|(m, (a, b))| m * d(*a, *b))
                .sum::<Complex64>(),
            // Linear: the base is the undeformed state, dx/dq = ∂x₀/∂q.
            None => self
                .g_z
                .iter()
                .zip(minus.undeformed.iter().zip(&plus.undeformed))
                .map(|(g, (a, b))| g * d(*a, *b))
                .sum(),
        };
        -(direct + through_state)
    }
}

/// Solve every crossing of a sweep directly, each from its bracket (the sweep point just below
/// it and the tracked root there, then the point just above it); one result per crossing, in
/// the sweep's order. A solve that lands outside the bracket found another boundary (e.g. the
/// onset of a narrow flutter range when the offset was asked for) and is not that crossing's
/// answer: it is tried again from the other end of the bracket, then refused. The system must
/// be the one the sweep analysed (same model and options).
pub fn solve_crossings(
    system: &System,
    params: PointParams,
    sweep: &crate::flutter::StabilityResult,
) -> Result<Vec<Result<BoundaryPoint, SolveError>>, SolveError> {
    let solver = BoundarySolver::new(system, params)?;
    Ok(sweep
        .crossings
        .iter()
        .map(|c| {
            let below = sweep
                .points
                .iter()
                .rfind(|p| p.speed < c.speed)
                .ok_or_else(|| {
                    SolveError::Eigen(format!(
                        "no sweep point below the crossing at {:.4} m/s to start from",
                        c.speed
                    ))
                })?;
            let above = sweep.points.iter().find(|p| p.speed > c.speed);
            let root = |p: &crate::flutter::SpeedPoint| match (c.kind, c.mode) {
                (InstabilityKind::Flutter, Some(m)) => p.eigenvalues[m],
                (InstabilityKind::Flutter, None) => Complex64::new(0.0, c.frequency),
                (InstabilityKind::Divergence, _) => Complex64::new(p.real_root.unwrap_or(0.0), 0.0),
            };
            let (low, high) = (below.speed, above.map_or(f64::INFINITY, |p| p.speed));
            // The refined crossing may sit a rounding step outside the grid bracket.
            let slack = 1e-6 * high.min(2.0 * low);
            let inside = |p: &BoundaryPoint| p.speed >= low - slack && p.speed <= high + slack;
            let guess = solver.guess_at(below.speed, root(below), None)?;
            let first = solver.solve(c.kind, &guess);
            match (&first, above) {
                (Ok(p), _) if inside(p) => return first,
                (_, None) => return first.and_then(|p| Err(outside(c, &p, low, high))),
                _ => {}
            }
            let above = above.expect("matched above");
            let second = solver
                .guess_at(above.speed, root(above), None)
                .and_then(|g| solver.solve(c.kind, &g));
            match second {
                Ok(p) if inside(&p) => Ok(p),
                Ok(p) => Err(outside(c, &p, low, high)),
                Err(e) => match first {
                    Ok(p) => Err(outside(c, &p, low, high)),
                    Err(_) => Err(e),
                },
            }
        })
        .collect())
}

/// The error of a direct solve that converged to a boundary outside its crossing's bracket.
fn outside(c: &crate::flutter::Crossing, p: &BoundaryPoint, low: f64, high: f64) -> SolveError {
    SolveError::Eigen(format!(
        "the direct {} solve of the {} at {:.4} m/s converged to another boundary ({:.6} m/s, \
         {:.4} rad/s) outside the sweep's bracket {low:.4}-{high:.4} m/s; refine the sweep",
        kind_name(c.kind),
        if c.onset { "onset" } else { "offset" },
        c.speed,
        p.speed,
        p.frequency
    ))
}
