//! Newton-Raphson on a sparse system with a reusable symbolic LU (theory.md §6).

use std::sync::Arc;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::{lu, SupernodalThreshold};
use faer::sparse::{Argsort, Pair, SparseColMat, SymbolicSparseColMat};
use faer::traits::ComplexField;
use faer::Par;

use crate::error::SolveError;

/// A square nonlinear system R(x) = 0 with a fixed sparse Jacobian pattern.
pub trait Problem {
    /// Number of unknowns and equations.
    fn len(&self) -> usize;
    /// True for a system without unknowns.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Jacobian pattern: (row, col) pairs; duplicates are summed.
    fn pattern(&self) -> &[(usize, usize)];
    /// R(x).
    fn residual(&self, x: &[f64], r: &mut [f64]);
    /// Jacobian values in pattern order.
    fn jacobian(&self, x: &[f64], values: &mut Vec<f64>);
    /// Largest fraction of the Newton step `dx` to try first (a trust region on the
    /// unknowns that make the problem strongly nonlinear, e.g. rotations). Default: 1.
    fn max_step_fraction(&self, _x: &[f64], _dx: &[f64]) -> f64 {
        1.0
    }
    /// Move the unknowns to an equivalent representation after an accepted update (e.g. rotation
    /// parameters to their other chart, [`crate::system::System::switch_charts`]); return true if
    /// anything changed, so that the residual is evaluated again. Default: nothing to do.
    fn retract(&self, _x: &mut [f64]) -> bool {
        false
    }
    /// Name of unknown `i` for error messages. Default: "unknown i".
    fn unknown_name(&self, i: usize) -> String {
        format!("unknown {i}")
    }
}

/// Newton parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NewtonParams {
    /// Convergence: max-norm of the scaled residual below this. Default: 1e-10 (theory §6).
    pub tolerance: f64,
    /// Maximum Newton iterations. Default: 50.
    pub max_iterations: usize,
    /// Maximum step halvings of the backtracking line search on the 2-norm of R. Default: 8.
    pub max_backtracks: usize,
}

impl Default for NewtonParams {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 50,
            max_backtracks: 8,
        }
    }
}

/// What a converged Newton solve did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NewtonReport {
    /// Iterations (Jacobian factorisations) used.
    pub iterations: usize,
    /// Max-norm of the residual before each iteration and at the end.
    pub residual_history: Vec<f64>,
    /// True if the solve ended at the round-off floor rather than below the tolerance: no step
    /// could reduce the residual any more (or none halved it in two iterations), every row
    /// above the tolerance was within
    /// [`ROUNDOFF_FACTOR`] ε of the size of its own terms Σ_j |J_ij x_j|, and the residual was
    /// below [`ROUNDOFF_RESIDUAL`] times the tolerance. Happens with large unknowns multiplied
    /// by large matrix entries (e.g. Peters inflow states in time marching).
    pub at_roundoff: bool,
}

/// A row counts as converged at its round-off floor when its residual is at most this many
/// machine epsilons of the size of its terms.
pub const ROUNDOFF_FACTOR: f64 = 1e3;
/// Never accept a residual above this multiple of the tolerance, round-off floor or not.
pub const ROUNDOFF_RESIDUAL: f64 = 100.0;

/// Sparse matrix with a fixed pattern: the symbolic structure, value order and symbolic LU are
/// computed once and reused for every refactorisation (faer's low-level sparse LU; a simplicial
/// kernel for small systems, where it beats the supernodal default; see BENCHMARKS.md).
#[derive(Debug, Clone)]
pub struct SparseStructure {
    n: usize,
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    lu: Arc<lu::SymbolicLu<usize>>,
}

/// A numeric sparse LU factorisation of a matrix with a [`SparseStructure`]'s pattern, real
/// (Newton) or complex (shifted eigenproblems). Factorisation and solves run sequentially
/// ([`Par::Seq`], passed explicitly, never faer's process-wide setting): parallelism belongs
/// to the sweeps above them.
#[derive(Debug, Clone)]
pub struct Factorization<T: ComplexField = f64> {
    symbolic: Arc<lu::SymbolicLu<usize>>,
    numeric: lu::NumericLu<usize, T>,
}

impl<T: ComplexField> Factorization<T> {
    /// Solve A X = B in place (B: n x k).
    pub fn solve_in_place(&self, rhs: faer::MatMut<'_, T>) {
        let par = Par::Seq;
        let mut mem = MemBuffer::new(self.symbolic.solve_in_place_scratch::<T>(rhs.ncols(), par));
        lu::LuRef::new_unchecked(&self.symbolic, &self.numeric).solve_in_place_with_conj(
            faer::Conj::No,
            rhs,
            par,
            MemStack::new(&mut mem),
        );
    }
}

impl<T: ComplexField> Factorization<T> {
    /// Solve Aᵀ X = B in place (the transpose, not the conjugate transpose; B: n x k): the
    /// adjoint solves of sensitivities.
    pub fn solve_transpose_in_place(&self, rhs: faer::MatMut<'_, T>) {
        let par = Par::Seq;
        let mut mem = MemBuffer::new(
            self.symbolic
                .solve_transpose_in_place_scratch::<T>(rhs.ncols(), par),
        );
        lu::LuRef::new_unchecked(&self.symbolic, &self.numeric).solve_transpose_in_place_with_conj(
            faer::Conj::No,
            rhs,
            par,
            MemStack::new(&mut mem),
        );
    }
}

impl SparseStructure {
    /// Analyse a pattern.
    pub fn new(n: usize, pattern: &[(usize, usize)]) -> Result<Self, SolveError> {
        let pairs: Vec<Pair<usize, usize>> =
            pattern.iter().map(|&(r, c)| Pair::new(r, c)).collect();
        let (symbolic, argsort) = SymbolicSparseColMat::try_new_from_indices(n, n, &pairs)
            .map_err(|e| SolveError::SingularJacobian {
                detail: format!("bad sparsity pattern: {e:?}"),
            })?;
        // Measured (BENCHMARKS.md): simplicial is faster up to ~1000 unknowns, supernodal above.
        let threshold = if n <= 1500 {
            SupernodalThreshold::FORCE_SIMPLICIAL
        } else {
            SupernodalThreshold::AUTO
        };
        let params = lu::LuSymbolicParams {
            supernodal_flop_ratio_threshold: threshold,
            ..Default::default()
        };
        let lu = lu::factorize_symbolic_lu(symbolic.as_ref(), params).map_err(|e| {
            SolveError::SingularJacobian {
                detail: format!("symbolic LU failed: {e:?}"),
            }
        })?;
        Ok(Self {
            n,
            symbolic,
            argsort,
            lu: Arc::new(lu),
        })
    }

    /// Matrix dimension.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Assemble the matrix from values in pattern order.
    pub fn matrix<T: ComplexField>(
        &self,
        values: &[T],
    ) -> Result<SparseColMat<usize, T>, SolveError> {
        SparseColMat::new_from_argsort(self.symbolic.clone(), &self.argsort, values).map_err(|e| {
            SolveError::SingularJacobian {
                detail: format!("{e:?}"),
            }
        })
    }

    /// Numeric LU of the matrix with these values (in pattern order; duplicates are summed).
    pub fn factor<T: ComplexField>(&self, values: &[T]) -> Result<Factorization<T>, SolveError> {
        let mut f = Factorization {
            symbolic: self.lu.clone(),
            numeric: lu::NumericLu::new(),
        };
        self.refactor(values, &mut f)?;
        Ok(f)
    }

    /// Factor new values into an existing factorisation of this structure, reusing its storage
    /// (Newton's iterations: no allocation of the factors per iteration).
    pub fn refactor<T: ComplexField>(
        &self,
        values: &[T],
        f: &mut Factorization<T>,
    ) -> Result<(), SolveError> {
        let m = self.matrix(values)?;
        let par = Par::Seq;
        let mut mem = MemBuffer::new(
            self.lu
                .factorize_numeric_lu_scratch::<T>(par, Default::default()),
        );
        f.symbolic = self.lu.clone();
        self.lu
            .factorize_numeric_lu(
                &mut f.numeric,
                m.as_ref(),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| SolveError::SingularJacobian {
                detail: format!("numeric LU failed: {e:?}"),
            })?;
        Ok(())
    }
}

fn two_norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn max_norm(v: &[f64]) -> f64 {
    let mut m = 0.0f64;
    for x in v {
        if !x.is_finite() {
            return f64::INFINITY;
        }
        m = m.max(x.abs());
    }
    m
}

/// True if every residual row above `tolerance` is within [`ROUNDOFF_FACTOR`] ε of the size
/// Σ_j |J_ij x_j| of its own terms (the Jacobian `vals` in `pattern` order), i.e. is rounding
/// noise that no Newton step can remove.
fn at_roundoff_floor(
    pattern: &[(usize, usize)],
    vals: &[f64],
    x: &[f64],
    r: &[f64],
    tolerance: f64,
) -> bool {
    let mut size = vec![0.0; r.len()];
    for (v, &(row, col)) in vals.iter().zip(pattern) {
        size[row] += (v * x[col]).abs();
    }
    r.iter()
        .zip(&size)
        .all(|(ri, si)| ri.abs() < tolerance || ri.abs() <= ROUNDOFF_FACTOR * f64::EPSILON * si)
}

/// Solve R(x) = 0 from the initial guess in `x` (overwritten with the solution).
///
/// Returns `Err` (and leaves the last iterate in `x`) when the tolerance is not reached; a
/// non-converged state is never returned as a solution.
pub fn solve<P: Problem>(
    problem: &P,
    structure: &SparseStructure,
    x: &mut [f64],
    params: &NewtonParams,
) -> Result<NewtonReport, SolveError> {
    let n = problem.len();
    let mut r = vec![0.0; n];
    let mut trial = vec![0.0; n];
    let mut r_trial = vec![0.0; n];
    let mut vals = Vec::with_capacity(problem.pattern().len());
    let mut dx = faer::Mat::<f64>::zeros(n, 1);
    let mut lu_store: Option<Factorization> = None;
    problem.retract(x);
    problem.residual(x, &mut r);
    let mut norm = max_norm(&r);
    let mut history = vec![norm];
    if !norm.is_finite() {
        return Err(SolveError::NotFinite {
            load_factor: f64::NAN,
        });
    }
    for it in 0..params.max_iterations {
        if norm < params.tolerance {
            return Ok(NewtonReport {
                iterations: it,
                residual_history: history,
                at_roundoff: false,
            });
        }
        problem.jacobian(x, &mut vals);
        let lu = match lu_store.as_mut() {
            Some(f) => {
                structure.refactor(&vals, f)?;
                f
            }
            None => lu_store.insert(structure.factor(&vals)?),
        };
        for i in 0..n {
            dx[(i, 0)] = -r[i];
        }
        lu.solve_in_place(dx.as_mut());
        if let Some(i) = (0..n).find(|&i| !dx[(i, 0)].is_finite()) {
            return Err(SolveError::SingularJacobian {
                detail: format!(
                    "the Newton step is not finite, first at {}",
                    problem.unknown_name(i)
                ),
            });
        }
        // Backtracking (Armijo) on the 2-norm of the residual; convergence is judged on the max-norm.
        let norm2 = two_norm(&r);
        let mut alpha = problem
            .max_step_fraction(x, dx.col_as_slice(0))
            .clamp(1e-6, 1.0);
        let mut accepted = false;
        for _ in 0..=params.max_backtracks {
            for i in 0..n {
                trial[i] = x[i] + alpha * dx[(i, 0)];
            }
            problem.residual(&trial, &mut r_trial);
            let t2 = two_norm(&r_trial);
            if t2.is_finite()
                && (t2 <= (1.0 - 1e-4 * alpha) * norm2 || max_norm(&r_trial) < params.tolerance)
            {
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            if norm < ROUNDOFF_RESIDUAL * params.tolerance
                && at_roundoff_floor(problem.pattern(), &vals, x, &r, params.tolerance)
            {
                return Ok(NewtonReport {
                    iterations: it + 1,
                    residual_history: history,
                    at_roundoff: true,
                });
            }
            return Err(SolveError::NotConverged {
                iterations: it + 1,
                residual_norm: norm,
                tolerance: params.tolerance,
                load_factor: f64::NAN,
            });
        }
        x.copy_from_slice(&trial);
        std::mem::swap(&mut r, &mut r_trial);
        if problem.retract(x) {
            problem.residual(x, &mut r);
        }
        norm = max_norm(&r);
        history.push(norm);
        // Stagnation: steps still lower the 2-norm a little, but the max-norm has not halved
        // in two iterations. At the round-off floor that is the floor (with the Jacobian of
        // this iteration, one step older than x: the size of the terms is a scale, not a value).
        let k = history.len();
        if norm >= params.tolerance
            && k >= 3
            && norm > 0.5 * history[k - 3]
            && norm < ROUNDOFF_RESIDUAL * params.tolerance
            && at_roundoff_floor(problem.pattern(), &vals, x, &r, params.tolerance)
        {
            return Ok(NewtonReport {
                iterations: it + 1,
                residual_history: history,
                at_roundoff: true,
            });
        }
    }
    if norm < params.tolerance {
        return Ok(NewtonReport {
            iterations: params.max_iterations,
            residual_history: history,
            at_roundoff: false,
        });
    }
    Err(SolveError::NotConverged {
        iterations: params.max_iterations,
        residual_norm: norm,
        tolerance: params.tolerance,
        load_factor: f64::NAN,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// R0 = K (x0 - c), R1 = x1 - 2: with K = 1e7 and c = 1/3 the first row cannot get below
    /// about ε K c ~ 1e-9 in floating point, above a tolerance of 1e-10.
    struct NoiseFloor {
        k: f64,
        kink: bool,
    }

    impl Problem for NoiseFloor {
        fn len(&self) -> usize {
            2
        }
        fn pattern(&self) -> &[(usize, usize)] {
            &[(0, 0), (1, 1)]
        }
        fn residual(&self, x: &[f64], r: &mut [f64]) {
            r[0] = self.k * x[0] - self.k / 3.0;
            // A jump the Newton model cannot see: with it |R1| >= 1e-7 everywhere (no root).
            let d = x[1] - 2.0;
            r[1] = d + if !self.kink {
                0.0
            } else if d >= 0.0 {
                1e-7
            } else {
                -1e-7
            };
        }
        fn jacobian(&self, _x: &[f64], values: &mut Vec<f64>) {
            values.clear();
            values.extend([self.k, 1.0]);
        }
    }

    #[test]
    fn round_off_floor_is_accepted_only_when_it_is_round_off() {
        let st = SparseStructure::new(2, &[(0, 0), (1, 1)]).unwrap();
        let params = NewtonParams::default();
        let mut x = vec![1.0, 1.0];
        let problem = NoiseFloor {
            k: 1e7,
            kink: false,
        };
        match solve(&problem, &st, &mut x, &params) {
            Ok(rep) => {
                // Either it happened to reach the tolerance, or it stalled at the floor.
                let last = *rep.residual_history.last().unwrap();
                assert!(last < params.tolerance || rep.at_roundoff, "{rep:?}");
                assert!(last < ROUNDOFF_RESIDUAL * params.tolerance);
            }
            Err(e) => panic!("{e}"),
        }
        assert!((x[0] - 1.0 / 3.0).abs() < 1e-15);
        // A residual of 1e-7 that is not rounding noise is never accepted.
        let mut y = vec![1.0, 1.0];
        let kinked = NoiseFloor { k: 1.0, kink: true };
        assert!(solve(&kinked, &st, &mut y, &params).is_err());
    }
}
