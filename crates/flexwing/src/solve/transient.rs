//! Time marching (theory.md §8): one space-time element per step.
//!
//! The unknowns split into *differential* ones, whose rates appear in the residual (the columns
//! of B = dR/dẋ: element u, θ, P, H and the inflow states λ), and *algebraic* ones (internal forces
//! and moments, node unknowns, reactions). Over a step [t_n, t_n + Δt] a differential unknown q is
//! linear in time, q_mid = (q_n + q_{n+1})/2 and q̇_mid = (q_{n+1} − q_n)/Δt; an algebraic unknown z
//! has only a mid-step value z_mid. The step solves R(X_mid, Ẋ_mid) = 0 for (q_{n+1}, z_mid) by
//! Newton. For the differential unknowns this is the implicit midpoint rule: second order,
//! A-stable and without numerical damping; the algebraic unknowns have no end values, so they
//! cannot pick up the (−1)^n oscillation of trapezoidal schemes.
//!
//! The solver knows nothing about wings: it marches any [`System`] from a consistent state (a
//! steady state, possibly perturbed in its differential unknowns).

use num_complex::Complex64;

use crate::error::SolveError;
use crate::newton::{self, NewtonParams, Problem, SparseStructure};
use crate::system::{Inputs, System};

/// Settings of a time march.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TransientParams {
    /// Time step [s]. Take 20-40 steps per period of the fastest mode of interest (§8).
    pub dt: f64,
    /// Number of steps.
    pub steps: usize,
    /// Newton settings of every step.
    pub newton: NewtonParams,
    /// The step formula. Default: the midpoint rule of §8.
    pub scheme: Scheme,
}

impl Default for TransientParams {
    /// BDF2 by default: the midpoint rule can grow spuriously on deformed models with rigid EA
    /// (issue 8: 25 m/s on the shipped wing, a decaying mode grown 4.6x after 4595 steps, then
    /// a failed step), BDF2 is second order too and damps only what the step does not resolve.
    fn default() -> Self {
        Self {
            dt: 0.005,
            steps: 400,
            newton: NewtonParams::default(),
            scheme: Scheme::Bdf2,
        }
    }
}

/// How many times more than the linearised roots allow a free motion may grow before a
/// checked march ([`Transient::run_checked`]) stops it as spurious. Measured (issue 8, the
/// shipped wing at 25 m/s released along its first mode): BDF2 never exceeds the initial
/// amplitude (ratio 1.000 over 6000 steps); the midpoint rule grows it to 5.6x before its Newton
/// fails at step 4585. A stable linearised system leaves room for some non-normal transient
/// growth, hence 3 rather than 1.
pub const SPURIOUS_GROWTH_FACTOR: f64 = 3.0;

/// The largest real part [1/s] of the linearised roots about the steady state `x` at `inputs`:
/// the `count` lowest oscillatory modes and any real root s > 0 (the growth rate a free motion
/// about `x` may have, to first order).
pub fn largest_growth_rate(
    system: &System,
    inputs: &Inputs,
    x: &[f64],
    count: usize,
) -> Result<f64, SolveError> {
    let modes = crate::modes::modes_at(system, inputs, x, count)?;
    let unstable = crate::modes::unstable_real_roots_at(system, inputs, x)?;
    Ok(modes
        .iter()
        .chain(&unstable)
        .map(|m| m.eigenvalue.re)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// The largest element-centre displacement of `x` from `reference` [m].
/// The element-centre displacements `reference` has, for [`amplitude_about`].
fn centre_displacements(system: &System, reference: &[f64]) -> Vec<nalgebra::Vector3<f64>> {
    (0..system.n_elements())
        .map(|e| system.element_state(reference, e).u)
        .collect()
}

/// The largest element-centre displacement of `x` from the reference centre displacements
/// `reference` (one per element) [m].
fn amplitude_about(system: &System, x: &[f64], reference: &[nalgebra::Vector3<f64>]) -> f64 {
    reference
        .iter()
        .enumerate()
        .map(|(e, u0)| (system.element_state(x, e).u - u0).norm())
        .fold(0.0, f64::max)
}

/// How a step turns the unknowns into the state and rates at which the residual is enforced.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Scheme {
    /// Residual at q_n + θ (q_{n+1} − q_n) with rates (q_{n+1} − q_n)/Δt; algebraic unknowns take
    /// their value at that point. θ = 1/2 is the midpoint rule of §8 (second order, no numerical
    /// damping); θ in (1/2, 1] damps the highest frequencies (first order), which a model with
    /// rigid axial stiffness may need once it is deformed (docs/theory-notes.md).
    Theta(f64),
    /// Second-order backward differentiation: residual at t_{n+1} with rates
    /// (3 q_{n+1} − 4 q_n + q_{n−1}) / (2Δt) (backward Euler for the first step). Second order,
    /// L-stable: numerical damping about ω⁴Δt³/4 per unit time, strong only for ωΔt of order 1.
    /// Algebraic unknowns are end-of-step values.
    Bdf2,
}

/// How a march ended. The states already computed are kept either way.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TransientReport {
    /// Steps completed.
    pub steps: usize,
    /// Newton iterations summed over the steps.
    pub iterations: usize,
    /// The step that failed and why, if one did; the march stops there.
    pub failure: Option<(usize, SolveError)>,
    /// Steps whose Newton solve ended at the round-off floor ([`crate::newton::NewtonReport`]).
    pub steps_at_roundoff: usize,
}

/// Which unknowns of a system are differential (their rate appears in the residual).
pub fn differential_unknowns(system: &System) -> Vec<bool> {
    let mut diff = vec![false; system.len()];
    for &(_, c) in system.pattern_b() {
        diff[c] = true;
    }
    diff
}

/// A consistent initial state for a free-decay (or growth) run: `x0` plus the real part of an
/// eigenvector `vector` in the differential unknowns only (the algebraic ones follow in the first
/// step), scaled so that the largest element-centre displacement of the perturbation is
/// `amplitude` [m]. Errors if the vector moves no element centre.
pub fn release_along(
    system: &System,
    x0: &[f64],
    vector: &[Complex64],
    amplitude: f64,
) -> Result<Vec<f64>, SolveError> {
    if vector.len() != system.len() || x0.len() != system.len() {
        return Err(SolveError::BadInput(format!(
            "state and vector need {} entries (got {} and {})",
            system.len(),
            x0.len(),
            vector.len()
        )));
    }
    // Turn the phase so that the largest element-centre displacement entry is real.
    let big = crate::modes::largest_entry((0..system.n_elements()).flat_map(|e| {
        let u = system.layout().element(e).u();
        (u..u + 3).map(|i| vector[i])
    }));
    let phase = crate::modes::phase_making_real(big);
    let re: Vec<f64> = vector.iter().map(|v| (v * phase).re).collect();
    let largest = (0..system.n_elements())
        .map(|e| system.element_state(&re, e).u.norm())
        .fold(0.0, f64::max);
    if !(largest > 0.0 && amplitude.is_finite()) {
        return Err(SolveError::BadInput(
            "the perturbation moves no element centre (or the amplitude is not finite)".into(),
        ));
    }
    let size: f64 = (0..system.n_elements())
        .map(|e| system.element_length(e))
        .sum();
    if !(amplitude > 0.0 && amplitude <= size) {
        return Err(SolveError::BadInput(format!(
            "the release amplitude must be positive and at most the length of the structure \
             ({size} m), got {amplitude} m: it is a perturbation along a mode"
        )));
    }
    let scale = amplitude / largest;
    let diff = differential_unknowns(system);
    Ok(x0
        .iter()
        .zip(&re)
        .zip(&diff)
        .map(|((x, v), &d)| if d { x + scale * v } else { *x })
        .collect())
}

/// One step's nonlinear problem in the unknowns y (differential end values q_{n+1}, algebraic
/// values inside the step): the residual is enforced at x = ax∘y + bx with rates ẋ = cx∘y + dx,
/// per unknown.
struct StepProblem<'a> {
    system: &'a System,
    ax: Vec<f64>,
    bx: Vec<f64>,
    cx: Vec<f64>,
    dx: Vec<f64>,
    /// Inputs at the time where the residual is enforced.
    inputs: Inputs,
    /// Union pattern: A's entries, then B's.
    pattern: &'a [(usize, usize)],
    n_a: usize,
    /// Scratch: state, rates and the two Jacobians' values, reused by every Newton iteration.
    scratch: std::cell::RefCell<StepScratch>,
}

/// Buffers of a step's Newton iterations (no allocation per residual or Jacobian).
#[derive(Default)]
struct StepScratch {
    x: Vec<f64>,
    xdot: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl StepProblem<'_> {
    /// The state and rates at which the residual is enforced, into the scratch buffers.
    fn state_and_rates(&self, y: &[f64], scratch: &mut StepScratch) {
        scratch.x.clear();
        scratch
            .x
            .extend((0..y.len()).map(|i| self.ax[i] * y[i] + self.bx[i]));
        scratch.xdot.clear();
        scratch
            .xdot
            .extend((0..y.len()).map(|i| self.cx[i] * y[i] + self.dx[i]));
    }
}

impl Problem for StepProblem<'_> {
    fn len(&self) -> usize {
        self.system.len()
    }
    fn unknown_name(&self, i: usize) -> String {
        self.system.unknown_name(i)
    }
    fn pattern(&self) -> &[(usize, usize)] {
        self.pattern
    }
    fn residual(&self, y: &[f64], r: &mut [f64]) {
        let mut sc = self.scratch.borrow_mut();
        self.state_and_rates(y, &mut sc);
        self.system.residual(&sc.x, &sc.xdot, &self.inputs, r);
    }
    fn jacobian(&self, y: &[f64], values: &mut Vec<f64>) {
        // dR/dy = A diag(ax) + B diag(cx), column by column.
        let mut guard = self.scratch.borrow_mut();
        let sc = &mut *guard;
        self.state_and_rates(y, sc);
        self.system
            .jacobians(&sc.x, &sc.xdot, &self.inputs, &mut sc.a, &mut sc.b);
        values.clear();
        values.extend(
            sc.a.iter()
                .zip(&self.pattern[..self.n_a])
                .map(|(v, &(_, c))| self.ax[c] * v),
        );
        values.extend(
            sc.b.iter()
                .zip(&self.pattern[self.n_a..])
                .map(|(v, &(_, c))| self.cx[c] * v),
        );
    }
}

/// A positive, finite time step and θ in [1/2, 1].
fn check_step(dt: f64, scheme: Scheme) -> Result<(), SolveError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(SolveError::BadInput(format!(
            "time step dt must be positive and finite (got {dt})"
        )));
    }
    if let Scheme::Theta(theta) = scheme {
        if !(0.5..=1.0).contains(&theta) {
            return Err(SolveError::BadInput(format!(
                "theta must be between 0.5 and 1 (got {theta})"
            )));
        }
    }
    Ok(())
}

/// A time-marching solver for one system: the step's symbolic analysis is done once. Owns its
/// copy of the system (cheap: the components are shared).
#[derive(Debug, Clone)]
pub struct Transient {
    system: System,
    /// Inputs of the march; their time is the start time, advanced step by step.
    inputs: Inputs,
    differential: Vec<bool>,
    pattern: Vec<(usize, usize)>,
    structure: SparseStructure,
}

impl Transient {
    /// March a system at its own operating point ([`System::operating_point`]).
    pub fn new(system: &System) -> Result<Self, SolveError> {
        Self::at(system, system.operating_point())
    }

    /// March a system at `inputs` (from their time on).
    pub fn at(system: &System, inputs: &Inputs) -> Result<Self, SolveError> {
        system.check_inputs(inputs)?;
        let pattern: Vec<(usize, usize)> = system
            .pattern_a()
            .iter()
            .chain(system.pattern_b())
            .copied()
            .collect();
        let structure = SparseStructure::new(system.len(), &pattern)?;
        Ok(Self {
            system: system.clone(),
            inputs: inputs.clone(),
            differential: differential_unknowns(system),
            pattern,
            structure,
        })
    }

    /// The differential-unknown mask of the system.
    pub fn differential(&self) -> &[bool] {
        &self.differential
    }

    /// One step of length `dt` from `state` (overwritten): differential unknowns become their end
    /// values, algebraic ones their values where the scheme enforces the residual. `previous` (the
    /// state one step earlier, if known) gives the Newton guess q_{n+1} = 2 q_n − q_{n−1}, and is
    /// what BDF2 needs (without it, the step is backward Euler); BDF2 assumes the previous step
    /// had the same `dt`. `time` is the time at the start of the step. After the step, rotation
    /// parameters past [`crate::rotation::CHART_SWITCH`] are in their other chart
    /// ([`System::switch_charts`]); `previous` may be in other charts than `state`, the step
    /// aligns a copy of it ([`System::align_charts`]).
    pub fn step(
        &self,
        time: f64,
        state: &mut [f64],
        previous: Option<&[f64]>,
        dt: f64,
        scheme: Scheme,
        newton: &NewtonParams,
    ) -> Result<crate::newton::NewtonReport, SolveError> {
        let n = state.len();
        if n != self.system.len() || previous.is_some_and(|p| p.len() != n) {
            return Err(SolveError::BadInput(format!(
                "the states need {} entries (got {} and {:?})",
                self.system.len(),
                n,
                previous.map(<[f64]>::len)
            )));
        }
        check_step(dt, scheme)?;
        let aligned = previous.map(|p| {
            let mut p = p.to_vec();
            self.system.align_charts(&mut p, state);
            p
        });
        let previous = aligned.as_deref();
        let (mut ax, mut bx, mut cx, mut dx) =
            (vec![1.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for i in (0..n).filter(|&i| self.differential[i]) {
            let q = state[i];
            match (scheme, previous) {
                (Scheme::Bdf2, Some(p)) => {
                    cx[i] = 1.5 / dt;
                    dx[i] = (-4.0 * q + p[i]) / (2.0 * dt);
                }
                (Scheme::Bdf2, None) => {
                    cx[i] = 1.0 / dt;
                    dx[i] = -q / dt;
                }
                (Scheme::Theta(theta), _) => {
                    ax[i] = theta;
                    bx[i] = (1.0 - theta) * q;
                    cx[i] = 1.0 / dt;
                    dx[i] = -q / dt;
                }
            }
        }
        // Where the residual is enforced: t_n + θΔt, or t_{n+1} for BDF2.
        let at = match scheme {
            Scheme::Theta(theta) => time + theta * dt,
            Scheme::Bdf2 => time + dt,
        };
        let problem = StepProblem {
            system: &self.system,
            ax,
            bx,
            cx,
            dx,
            inputs: Inputs {
                time: at,
                ..self.inputs.clone()
            },
            n_a: self.system.pattern_a().len(),
            pattern: &self.pattern,
            scratch: Default::default(),
        };
        let mut y: Vec<f64> = match previous {
            Some(p) => state
                .iter()
                .zip(p)
                .zip(&self.differential)
                .map(|((s, p), &d)| if d { 2.0 * s - p } else { *s })
                .collect(),
            None => state.to_vec(),
        };
        // The charts of the rotation parameters stay those of `state` during the step, so that
        // q_{n+1} − q_n is a difference in one chart; they switch after it (§1.3).
        let report = newton::solve(&problem, &self.structure, &mut y, newton)?;
        self.system.check_chord_correction(&y)?;
        state.copy_from_slice(&y);
        self.system.switch_charts(state);
        Ok(report)
    }

    /// [`Transient::run`] for a free motion about the steady state `reference`, stopped with
    /// [`SolveError::SpuriousGrowth`] (reported as the failed step; the states before stand)
    /// when its amplitude (the largest element-centre displacement from `reference`) exceeds
    /// [`SPURIOUS_GROWTH_FACTOR`] × its initial amplitude × exp(max(rate, 0) t), where `rate` is
    /// [`largest_growth_rate`] at `reference`. For a forced motion (a load applied at t = 0, a
    /// gust) the bound does not hold; use [`Transient::run`].
    pub fn run_checked(
        &self,
        x0: &[f64],
        reference: &[f64],
        rate: f64,
        params: &TransientParams,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<TransientReport, SolveError> {
        if reference.len() != self.system.len() || !rate.is_finite() {
            return Err(SolveError::BadInput(format!(
                "the reference state needs {} entries (got {}) and a finite growth rate (got {rate})",
                self.system.len(),
                reference.len()
            )));
        }
        let reference = centre_displacements(&self.system, reference);
        let a0 = amplitude_about(&self.system, x0, &reference);
        let mut broken: Option<(f64, SolveError)> = None;
        let mut report = self.run_until(x0, params, &mut |t, x| {
            observe(t, x);
            let amplitude = amplitude_about(&self.system, x, &reference);
            let bound = SPURIOUS_GROWTH_FACTOR * a0 * (rate.max(0.0) * t).exp();
            if a0 > 0.0 && amplitude > bound && broken.is_none() {
                broken = Some((
                    t,
                    SolveError::SpuriousGrowth {
                        time: t,
                        amplitude,
                        bound,
                        rate,
                        factor: SPURIOUS_GROWTH_FACTOR,
                    },
                ));
                return false;
            }
            true
        })?;
        if let Some((_, e)) = broken {
            report.failure = Some((report.steps, e));
        }
        Ok(report)
    }

    /// March `params.steps` steps from the consistent state `x0`, calling `observe(t, state)`
    /// (t: time since the start of the march) at
    /// t = 0 and after every step. A failed step ends the march; it is reported, never hidden,
    /// and the states observed before it stand.
    ///
    /// In the observed state the differential unknowns are values at t; the algebraic ones
    /// (internal forces, node unknowns, reactions) are where the scheme enforces the residual:
    /// at t − (1 − θ)Δt for `Theta(θ)` (half a step earlier for the midpoint rule), at t for
    /// BDF2. At t = 0 they are those of `x0` (for a release from a steady state, the steady
    /// values).
    pub fn run(
        &self,
        x0: &[f64],
        params: &TransientParams,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<TransientReport, SolveError> {
        self.run_until(x0, params, &mut |t, x| {
            observe(t, x);
            true
        })
    }

    /// [`Transient::run`] that also stops (with the steps done so far) when `observe` returns
    /// false.
    fn run_until(
        &self,
        x0: &[f64],
        params: &TransientParams,
        observe: &mut dyn FnMut(f64, &[f64]) -> bool,
    ) -> Result<TransientReport, SolveError> {
        check_step(params.dt, params.scheme)?;
        if x0.len() != self.system.len() {
            return Err(SolveError::BadInput(format!(
                "the initial state has {} entries but the system has {} unknowns",
                x0.len(),
                self.system.len()
            )));
        }
        let mut state = x0.to_vec();
        let mut previous: Option<Vec<f64>> = None;
        let mut iterations = 0;
        let mut steps_at_roundoff = 0;
        let _ = observe(0.0, &state);
        for k in 0..params.steps {
            let before = state.clone();
            match self.step(
                self.inputs.time + k as f64 * params.dt,
                &mut state,
                previous.as_deref(),
                params.dt,
                params.scheme,
                &params.newton,
            ) {
                Ok(rep) => {
                    iterations += rep.iterations;
                    steps_at_roundoff += usize::from(rep.at_roundoff);
                }
                Err(e) => {
                    return Ok(TransientReport {
                        steps: k,
                        iterations,
                        failure: Some((k + 1, e)),
                        steps_at_roundoff,
                    })
                }
            }
            previous = Some(before);
            if !observe((k + 1) as f64 * params.dt, &state) {
                return Ok(TransientReport {
                    steps: k + 1,
                    iterations,
                    failure: None,
                    steps_at_roundoff,
                });
            }
        }
        Ok(TransientReport {
            steps: params.steps,
            iterations,
            failure: None,
            steps_at_roundoff,
        })
    }
}
