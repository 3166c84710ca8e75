//! Nonlinear steady state (theory.md §6): R(x, 0) = 0 by Newton, with load stepping and step
//! halving when a full step fails.

use crate::error::SolveError;
use crate::newton::{self, NewtonParams, Problem, SparseStructure};
use crate::system::{Inputs, System};

/// Steady-state solver settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SteadyParams {
    /// Newton settings of every load increment.
    pub newton: NewtonParams,
    /// Equal load increments to reach the full load. Default: 1.
    pub load_steps: usize,
    /// How many times a failed increment may be halved. Default: 12.
    pub max_halvings: usize,
    /// Check the stability of the converged state (a real root s > 0 of the linearised
    /// dynamics: buckling, divergence) and, if it is unstable, find the load factor where it
    /// became so ([`SteadySolution::instability`]). Costs one eigen solve (more when unstable).
    /// Default: true. Sweeps that analyse stability themselves switch it off.
    pub check_stability: bool,
}

impl Default for SteadyParams {
    fn default() -> Self {
        Self {
            newton: NewtonParams::default(),
            load_steps: 1,
            max_halvings: 12,
            check_stability: true,
        }
    }
}

/// A converged steady state.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SteadySolution {
    /// Scaled state vector (see [`System`]).
    pub x: Vec<f64>,
    /// Load factors at which converged states were obtained (ends with 1).
    pub load_path: Vec<f64>,
    /// Newton iterations over all increments.
    pub iterations: usize,
    /// Max-norm of the final scaled residual.
    pub residual_norm: f64,
    /// Residual history of the last increment.
    pub last_history: Vec<f64>,
    /// Set if the state is statically unstable (checked when
    /// [`SteadyParams::check_stability`]): the equilibrium exists but is not a state the
    /// structure can stay in.
    pub instability: Option<StaticInstability>,
}

/// A converged steady state that is statically unstable.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StaticInstability {
    /// The largest real root s > 0 of the linearised dynamics at the full load [1/s].
    pub root: f64,
    /// The load factor where the state became unstable (a real root passed zero), bracketed
    /// to 1e-3 by bisection along the load path; 0 if it is unstable from the start.
    pub critical_load_factor: f64,
    /// The unstable mode's kind and shape (a buckling mode).
    pub mode: crate::modes::Mode,
}

impl std::fmt::Display for StaticInstability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the equilibrium is statically UNSTABLE: a real root s = {:.4e} 1/s ({} mode); it \
             became unstable near load factor {:.3} of the applied loads (buckling or \
             divergence). The state beyond is an unstable equilibrium, not a state the structure \
             stays in",
            self.root,
            self.mode.kind.name(),
            self.critical_load_factor
        )
    }
}

/// The largest real root s > 0 at `inputs` about `x`, if any (None also when the check fails).
fn unstable_root(system: &System, inputs: &Inputs, x: &[f64]) -> Option<crate::modes::Mode> {
    crate::modes::unstable_real_roots_at(system, inputs, x)
        .ok()?
        .into_iter()
        .next()
}

/// Bisect the load factor in [lo, hi] (stable at lo, unstable at hi) to 1e-3, continuing the
/// steady state from the stable side.
fn critical_load(
    system: &System,
    st: &SparseStructure,
    inputs: &Inputs,
    params: &SteadyParams,
    (mut lo, mut hi): (f64, f64),
    mut x_lo: Vec<f64>,
) -> f64 {
    let single = SteadyParams {
        load_steps: 1,
        check_stability: false,
        ..*params
    };
    let full = inputs.load_factor;
    while hi - lo > 1e-3 {
        let mid = 0.5 * (lo + hi);
        let at = inputs.at_load(full * mid);
        match solve_with(system, st, &at, &single, Some(&x_lo)) {
            Ok(sol) if unstable_root(system, &at, &sol.x).is_none() => {
                lo = mid;
                x_lo = sol.x;
            }
            Ok(_) => hi = mid,
            // No converged state between: the bracket is as good as it gets.
            Err(_) => break,
        }
    }
    0.5 * (lo + hi)
}

/// The steady problem R(x, 0, inputs) = 0 of a system.
pub struct SteadyProblem<'a> {
    /// The system.
    pub system: &'a System,
    /// The operating point (its load factor is the one solved for).
    pub inputs: Inputs,
    zeros: Vec<f64>,
}

impl<'a> SteadyProblem<'a> {
    /// The steady problem of `system` at `inputs`.
    pub fn new(system: &'a System, inputs: Inputs) -> Self {
        Self {
            system,
            inputs,
            zeros: vec![0.0; system.len()],
        }
    }
}

impl Problem for SteadyProblem<'_> {
    fn len(&self) -> usize {
        self.system.len()
    }
    fn unknown_name(&self, i: usize) -> String {
        self.system.unknown_name(i)
    }
    fn pattern(&self) -> &[(usize, usize)] {
        self.system.pattern_a()
    }
    fn residual(&self, x: &[f64], r: &mut [f64]) {
        self.system.residual(x, &self.zeros, &self.inputs, r)
    }
    fn jacobian(&self, x: &[f64], values: &mut Vec<f64>) {
        self.system.jacobian_a(x, &self.zeros, &self.inputs, values)
    }
    fn retract(&self, x: &mut [f64]) -> bool {
        self.system.switch_charts(x)
    }
    fn max_step_fraction(&self, _x: &[f64], dx: &[f64]) -> f64 {
        // Trust region on the rotation parameters: at most MAX_ROTATION_STEP per iteration
        // (about 30 degrees for small parameters), so a linear step cannot overshoot a large rotation.
        let big = self
            .system
            .rotation_indices()
            .map(|i| dx[i].abs())
            .fold(0.0, f64::max);
        if big > MAX_ROTATION_STEP {
            MAX_ROTATION_STEP / big
        } else {
            1.0
        }
    }
}

/// Largest change of any rotation parameter in one Newton iteration (WM parameter units:
/// 4 tan(phi/4), so 0.5 is about 28 degrees).
const MAX_ROTATION_STEP: f64 = 0.5;

/// The linear steady state about the undeformed state at `inputs`: one exact Newton step
/// x = x0 − A(x0)⁻¹ R(x0) from [`System::initial_state_at`] (linear structure and linearised
/// airloads about the undeformed geometry; the reactions are the linearised loads). The
/// "linear" analysis of the paper's comparisons.
pub fn linear_solve(system: &System, inputs: &Inputs) -> Result<Vec<f64>, SolveError> {
    system.check_inputs(inputs)?;
    let problem = SteadyProblem::new(system, inputs.clone());
    let mut x = system.initial_state_at(inputs);
    let mut r = vec![0.0; system.len()];
    problem.residual(&x, &mut r);
    let mut vals = Vec::new();
    problem.jacobian(&x, &mut vals);
    let lu = structure(system)?.factor(&vals)?;
    let mut dx = faer::Mat::<f64>::from_fn(system.len(), 1, |i, _| -r[i]);
    lu.solve_in_place(dx.as_mut());
    for (i, xi) in x.iter_mut().enumerate() {
        *xi += dx[(i, 0)];
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(SolveError::SingularJacobian {
            detail: "the linear solution is not finite".into(),
        });
    }
    Ok(x)
}

/// Reusable symbolic analysis for repeated steady solves of the same system.
pub fn structure(system: &System) -> Result<SparseStructure, SolveError> {
    SparseStructure::new(system.len(), system.pattern_a())
}

/// Solve the steady state at the model's own operating point ([`System::operating_point`]) from
/// `x0` (or the system's initial guess).
pub fn solve(
    system: &System,
    params: &SteadyParams,
    x0: Option<&[f64]>,
) -> Result<SteadySolution, SolveError> {
    solve_at(system, system.operating_point(), params, x0)
}

/// Solve the steady state at `inputs` (whose load factor is the end of the load stepping, 1
/// for the full load) from `x0` (or the system's initial guess).
pub fn solve_at(
    system: &System,
    inputs: &Inputs,
    params: &SteadyParams,
    x0: Option<&[f64]>,
) -> Result<SteadySolution, SolveError> {
    let st = structure(system)?;
    solve_with(system, &st, inputs, params, x0)
}

/// Same as [`solve_at`], reusing a symbolic analysis.
pub fn solve_with(
    system: &System,
    st: &SparseStructure,
    inputs: &Inputs,
    params: &SteadyParams,
    x0: Option<&[f64]>,
) -> Result<SteadySolution, SolveError> {
    system.check_inputs(inputs)?;
    if x0.is_some_and(|x| x.len() != system.len()) {
        return Err(SolveError::BadInput(format!(
            "the initial state has {} entries, the system {}",
            x0.map_or(0, <[f64]>::len),
            system.len()
        )));
    }
    let full = inputs.load_factor;
    let at = |lambda: f64| inputs.at_load(full * lambda);
    let mut x = x0
        .map(<[f64]>::to_vec)
        .unwrap_or_else(|| system.initial_state_at(inputs));
    let steps = params.load_steps.max(1);
    let mut step = 1.0 / steps as f64;
    let min_step = step / 2f64.powi(params.max_halvings as i32);
    let mut lambda = 0.0;
    let mut path = Vec::new();
    let mut iterations = 0;
    let mut history = Vec::new();
    while lambda < 1.0 - 1e-12 {
        let target = (lambda + step).min(1.0);
        let mut trial = x.clone();
        match newton::solve(
            &SteadyProblem::new(system, at(target)),
            st,
            &mut trial,
            &params.newton,
        ) {
            Ok(rep) => {
                iterations += rep.iterations;
                history = rep.residual_history;
                x = trial;
                lambda = target;
                path.push(lambda);
            }
            Err(SolveError::NotFinite { .. }) if lambda == 0.0 && step == 1.0 / steps as f64 => {
                // Non-finite already at the first increment: bad input, not a hard load step.
                return Err(SolveError::NotFinite {
                    load_factor: target,
                });
            }
            Err(e) => {
                if let SolveError::NotConverged { iterations: it, .. } = e {
                    iterations += it;
                }
                step *= 0.5;
                if step < min_step {
                    let mut r = vec![0.0; system.len()];
                    SteadyProblem::new(system, at(target)).residual(&trial, &mut r);
                    let norm = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    return Err(match e {
                        SolveError::SingularJacobian { detail } => SolveError::SingularJacobian {
                            detail: format!("{detail} (at load factor {lambda:.4})"),
                        },
                        _ => SolveError::NotConverged {
                            iterations,
                            residual_norm: norm,
                            tolerance: params.newton.tolerance,
                            load_factor: lambda,
                        },
                    });
                }
            }
        }
    }
    system.check_chord_correction(&x)?;
    system.check_ranges(&x, inputs)?;
    let mut r = vec![0.0; system.len()];
    SteadyProblem::new(system, at(1.0)).residual(&x, &mut r);
    let residual_norm = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let instability = if params.check_stability {
        unstable_root(system, &at(1.0), &x).map(|mode| {
            // Stable at no load (the undeformed state) unless the start itself is unstable.
            let x0 = system.initial_state_at(&at(0.0));
            let critical_load_factor = if unstable_root(system, &at(0.0), &x0).is_some() {
                0.0
            } else {
                critical_load(system, st, inputs, params, (0.0, 1.0), x0)
            };
            StaticInstability {
                root: mode.eigenvalue.re,
                critical_load_factor,
                mode,
            }
        })
    } else {
        None
    };
    Ok(SteadySolution {
        x,
        load_path: path,
        iterations,
        residual_norm,
        last_history: history,
        instability,
    })
}
