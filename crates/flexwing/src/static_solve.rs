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
}

impl Default for SteadyParams {
    fn default() -> Self {
        Self {
            newton: NewtonParams::default(),
            load_steps: 1,
            max_halvings: 12,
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
    let mut r = vec![0.0; system.len()];
    SteadyProblem::new(system, at(1.0)).residual(&x, &mut r);
    let residual_norm = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    Ok(SteadySolution {
        x,
        load_path: path,
        iterations,
        residual_norm,
        last_history: history,
    })
}
