//! Linearised stability and modes: the pencil of theory.md eq. (7.1), `A x = s (-B) x` with
//! `A = dR/dx`, `B = dR/dxdot` at a steady state (§7.1-7.2).
//!
//! `B` is singular (forces, moments and node unknowns are algebraic). The default solver is
//! shift-invert Krylov-Schur ([`crate::solve::krylov`]) on `(A + sigma B)^-1 (-B)`: one sparse LU, the
//! infinite eigenvalues map to 0 and never appear. A dense QZ (`dense_eigenvalues`) is kept as a
//! small-n cross-check, using the unblocked path that avoids faer's slow default
//! (`shared/docs/rust-deps.md` §2-3).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::matrix_free::LinOp;
use faer::prelude::*;
use faer::sparse::SparseColMat;
use faer::traits::ComplexField;
use num_complex::Complex64;

use crate::error::SolveError;
use crate::newton::{Factorization, SparseStructure};
use crate::solve::krylov::{krylov_schur, KrylovScalar, KrylovSchurParams};
use crate::system::{Inputs, System};

/// Sparsity structure shared by every pencil of one system: the patterns of A and B, their
/// union and its symbolic LU (for the shifted matrices A + σB), computed once.
#[derive(Debug, Clone)]
pub struct PencilStructure {
    a: SparseStructure,
    b: SparseStructure,
    /// Union pattern (A entries then B entries) for A + σB, with its symbolic LU.
    shifted: SparseStructure,
}

impl PencilStructure {
    /// Analyse the Jacobian patterns of a system.
    pub fn new(system: &System) -> Result<Self, SolveError> {
        let n = system.len();
        let union: Vec<(usize, usize)> = system
            .pattern_a()
            .iter()
            .chain(system.pattern_b())
            .copied()
            .collect();
        Ok(Self {
            a: SparseStructure::new(n, system.pattern_a())?,
            b: SparseStructure::new(n, system.pattern_b())?,
            shifted: SparseStructure::new(n, &union)?,
        })
    }
}

/// The linearised system at a state: A = dR/dx and B = dR/dxdot (scaled).
#[derive(Debug, Clone)]
pub struct Pencil {
    /// A = dR/dx in scaled unknowns and rows (§3.8), the kinematic rows without their
    /// element-length weight.
    pub a: SparseColMat<usize, f64>,
    /// B = dR/dxdot, scaled like `a`; singular (algebraic unknowns have no rate terms).
    pub b: SparseColMat<usize, f64>,
    a_vals: Vec<f64>,
    b_vals: Vec<f64>,
    b_complex: SparseColMat<usize, Complex64>,
    structure: std::sync::Arc<PencilStructure>,
    /// |A|∞, the scale of the residual check near s = 0.
    a_norm: f64,
}

impl Pencil {
    /// Linearise a system about a steady state `x` (xdot = 0) at `inputs`.
    pub fn at_steady_state(
        system: &System,
        x: &[f64],
        inputs: &Inputs,
    ) -> Result<Self, SolveError> {
        Self::with_structure(
            system,
            x,
            inputs,
            std::sync::Arc::new(PencilStructure::new(system)?),
        )
    }

    /// Same, reusing the symbolic analysis of the system's patterns.
    pub fn with_structure(
        system: &System,
        x: &[f64],
        inputs: &Inputs,
        structure: std::sync::Arc<PencilStructure>,
    ) -> Result<Self, SolveError> {
        if x.len() != system.len() {
            return Err(SolveError::BadInput(format!(
                "the state has {} entries, the system {}",
                x.len(),
                system.len()
            )));
        }
        system.check_inputs(inputs)?;
        let zeros = vec![0.0; system.len()];
        let (mut av, mut bv) = (Vec::new(), Vec::new());
        system.jacobians(x, &zeros, inputs, &mut av, &mut bv);
        let w = system.kinematic_row_unweights();
        for (v, &(r, _)) in av.iter_mut().zip(system.pattern_a()) {
            *v *= w[r];
        }
        for (v, &(r, _)) in bv.iter_mut().zip(system.pattern_b()) {
            *v *= w[r];
        }
        let a = structure.a.matrix(&av)?;
        let b = structure.b.matrix(&bv)?;
        let b_complex = to_complex(&b);
        let a_norm = inf_norm(&a);
        Ok(Self {
            a_norm,
            a,
            b,
            a_vals: av,
            b_vals: bv,
            b_complex,
            structure,
        })
    }

    /// Dimension n of the pencil (number of unknowns of the system).
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// Sparse LU of A + shift B (complex).
    fn shifted_lu(&self, shift: Complex64) -> Result<Factorization<Complex64>, SolveError> {
        let vals: Vec<Complex64> = self
            .a_vals
            .iter()
            .map(|&v| Complex64::new(v, 0.0))
            .chain(self.b_vals.iter().map(|&v| shift * v))
            .collect();
        self.factor_shifted(vals, shift)
    }

    /// Sparse LU of A + shift B in real arithmetic, for a real shift.
    fn shifted_lu_real(&self, shift: f64) -> Result<Factorization<f64>, SolveError> {
        let vals: Vec<f64> = self
            .a_vals
            .iter()
            .copied()
            .chain(self.b_vals.iter().map(|&v| shift * v))
            .collect();
        self.factor_shifted(vals, Complex64::new(shift, 0.0))
    }

    /// Factor the union-pattern values of A + shift B; a (numerically) singular matrix is an
    /// error.
    fn factor_shifted<T: faer::traits::ComplexField>(
        &self,
        vals: Vec<T>,
        shift: Complex64,
    ) -> Result<Factorization<T>, SolveError> {
        let lu = self.structure.shifted.factor(&vals).map_err(|e| {
            SolveError::Eigen(format!(
                "the shifted matrix A + sB at s = {shift} is singular ({e})"
            ))
        })?;
        // faer may factor a numerically singular matrix without complaint and produce NaN in
        // the solves: probe once so a singular shift is an error, never a Krylov run on NaN.
        let mut probe =
            Mat::<T>::from_fn(self.n(), 1, |i, _| T::from_f64_impl(1.0 + (i % 7) as f64));
        lu.solve_in_place(probe.as_mut());
        if (0..self.n()).any(|i| !T::is_finite_impl(&probe[(i, 0)])) {
            return Err(SolveError::Eigen(format!(
                "the shifted matrix A + sB at s = {shift} is singular"
            )));
        }
        Ok(lu)
    }
}

/// One eigenpair of the pencil.
#[derive(Debug, Clone, PartialEq)]
pub struct Eigenpair {
    /// s = sigma + i omega [1/s].
    pub value: Complex64,
    /// Right eigenvector in the scaled state space.
    pub vector: Vec<Complex64>,
}

impl Eigenpair {
    /// Damped frequency Im(s) [rad/s].
    pub fn frequency(&self) -> f64 {
        self.value.im
    }
    /// Damping ratio -Re(s)/|s|.
    pub fn damping_ratio(&self) -> f64 {
        -self.value.re / self.value.norm()
    }
}

/// The shift-invert operator (A + σB)^-1 (-B), in complex arithmetic for a complex shift and in
/// real arithmetic for a real one.
#[derive(Debug)]
struct ShiftInvert<T: ComplexField> {
    lu: Factorization<T>,
    b: SparseColMat<usize, T>,
    n: usize,
}

impl<T: ComplexField> LinOp<T> for ShiftInvert<T> {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        self.n
    }
    fn ncols(&self) -> usize {
        self.n
    }
    fn apply(&self, mut out: MatMut<'_, T>, rhs: MatRef<'_, T>, par: Par, _stack: &mut MemStack) {
        // out = (A + sigma B)^-1 (-B rhs)
        faer::sparse::linalg::matmul::sparse_dense_matmul(
            out.rb_mut(),
            faer::Accum::Replace,
            self.b.as_ref(),
            rhs,
            T::from_f64_impl(-1.0),
            par,
        );
        self.lu.solve_in_place(out);
    }
    fn conj_apply(&self, out: MatMut<'_, T>, rhs: MatRef<'_, T>, par: Par, stack: &mut MemStack) {
        // Only used by some Krylov variants; the conjugate operator of a complex shift.
        let rc = Mat::<T>::from_fn(rhs.nrows(), rhs.ncols(), |i, j| T::conj_impl(&rhs[(i, j)]));
        let mut tmp = Mat::<T>::zeros(out.nrows(), out.ncols());
        self.apply(tmp.as_mut(), rc.as_ref(), par, stack);
        let mut out = out;
        for j in 0..tmp.ncols() {
            for i in 0..tmp.nrows() {
                out[(i, j)] = T::conj_impl(&tmp[(i, j)]);
            }
        }
    }
}

fn to_complex(m: &SparseColMat<usize, f64>) -> SparseColMat<usize, Complex64> {
    let sym = m.symbolic().to_owned().expect("symbolic copy");
    let vals: Vec<Complex64> = m.val().iter().map(|&v| Complex64::new(v, 0.0)).collect();
    SparseColMat::new(sym, vals)
}

/// Largest relative residual ([`Pencil::relative_residual`]) an eigenpair may have. True pairs of the wing pencils come out far below it; the spurious Ritz pairs faer's
/// Krylov-Schur sometimes reports as converged on the (non-normal) aeroelastic pencils sit at
/// 1e-3 and above (docs/theory-notes.md).
pub const MAX_RELATIVE_RESIDUAL: f64 = 1e-6;

/// Floor of the residual scale of [`Pencil::relative_residual`] near s = 0, relative to
/// |A|∞ |v|∞.
const NULL_SPACE_FLOOR: f64 = 1e-3;

/// Eigenvalues below this modulus [1/s] are treated as roots at zero by the residual check.
const NULL_ROOT: f64 = 1e-6;

/// Largest absolute row sum |M|∞ of a sparse matrix.
fn inf_norm(m: &SparseColMat<usize, f64>) -> f64 {
    let mut rows = vec![0.0f64; m.nrows()];
    let sym = m.symbolic();
    for (k, &r) in sym.row_idx().iter().enumerate() {
        rows[r] += m.val()[k].abs();
    }
    rows.into_iter().fold(0.0, f64::max)
}

impl Pencil {
    /// Normwise relative residual max|(A + sB)v| / (max|Av| + |s| max|Bv|) of a candidate
    /// eigenpair. (A componentwise measure, max_i |(Av + sBv)_i| / (|A||v| + |s||B||v|)_i, was
    /// tried: it rejects true pairs, because rows whose terms cancel to nearly zero in an exact
    /// eigenvector are dominated by rounding.)
    pub fn relative_residual(&self, value: Complex64, vector: &[Complex64]) -> f64 {
        let av = real_matvec(&self.a, vector);
        let bv = real_matvec(&self.b, vector);
        let r = av
            .iter()
            .zip(&bv)
            .map(|(a, b)| (a + value * b).norm())
            .fold(0.0, f64::max);
        let mut scale = av.iter().map(|a| a.norm()).fold(0.0, f64::max)
            + value.norm() * bv.iter().map(|b| b.norm()).fold(0.0, f64::max);
        // A root at s = 0 (the free translations of a flying aircraft) has A v = 0 and s = 0,
        // and the ratio would compare rounding with rounding: for |s| below NULL_ROOT, floor
        // the scale at a thousandth of the normwise |A| |v|.
        if value.norm() < NULL_ROOT {
            let v_max = vector.iter().map(|c| c.norm()).fold(0.0, f64::max);
            scale = scale.max(NULL_SPACE_FLOOR * self.a_norm * v_max);
        }
        if scale > 0.0 {
            r / scale
        } else {
            f64::INFINITY
        }
    }
}

/// y = M v for a real sparse M and a complex v.
fn real_matvec(m: &SparseColMat<usize, f64>, v: &[Complex64]) -> Vec<Complex64> {
    let mut out = vec![Complex64::new(0.0, 0.0); m.nrows()];
    let sym = m.symbolic();
    let (ptr, rows, vals) = (sym.col_ptr(), sym.row_idx(), m.val());
    for (j, vj) in v.iter().enumerate() {
        for k in ptr[j]..ptr[j + 1] {
            out[rows[k]] += vals[k] * vj;
        }
    }
    out
}

/// |u^H v| / (|u| |v|).
fn parallel(u: &[Complex64], v: &[Complex64]) -> f64 {
    let dot: Complex64 = u.iter().zip(v).map(|(a, b)| a.conj() * b).sum();
    let nu: f64 = u.iter().map(|a| a.norm_sqr()).sum::<f64>().sqrt();
    let nv: f64 = v.iter().map(|a| a.norm_sqr()).sum::<f64>().sqrt();
    if nu > 0.0 && nv > 0.0 {
        dot.norm() / (nu * nv)
    } else {
        0.0
    }
}

/// Whether `v` has a component of at least 1e-3 of its length outside the span of `basis`
/// (modified Gram-Schmidt on the basis, which is short: the vectors of one repeated root).
fn independent_of(basis: &[&[Complex64]], v: &[Complex64]) -> bool {
    let norm = |u: &[Complex64]| u.iter().map(|a| a.norm_sqr()).sum::<f64>().sqrt();
    let mut ortho: Vec<Vec<Complex64>> = Vec::with_capacity(basis.len());
    let project_out = |ortho: &[Vec<Complex64>], w: &mut Vec<Complex64>| {
        for q in ortho {
            let dot: Complex64 = q.iter().zip(w.iter()).map(|(a, b)| a.conj() * b).sum();
            for (wi, qi) in w.iter_mut().zip(q) {
                *wi -= dot * qi;
            }
        }
    };
    for b in basis {
        let mut w = b.to_vec();
        project_out(&ortho, &mut w);
        let n = norm(&w);
        if n > 1e-3 * norm(b) {
            ortho.push(w.iter().map(|x| x / n).collect());
        }
    }
    let mut w = v.to_vec();
    project_out(&ortho, &mut w);
    norm(&w) > 1e-3 * norm(v)
}

/// Most restarts of one Krylov-Schur search (faer's default is 1000).
const MAX_KRYLOV_RESTARTS: usize = 200;

/// One Krylov-Schur search on a shift-invert operator, whatever its scalar type.
trait KrylovSearch {
    /// The converged Ritz values mu (eigenvalues of the operator) and their unit vectors,
    /// from a subspace of at most `max_dim`, with the start vector of `attempt`.
    fn search(
        &self,
        count: usize,
        max_dim: usize,
        attempt: usize,
    ) -> (Vec<Complex64>, Vec<Vec<Complex64>>);
}

impl<T: KrylovScalar> KrylovSearch for ShiftInvert<T> {
    fn search(
        &self,
        count: usize,
        max_dim: usize,
        attempt: usize,
    ) -> (Vec<Complex64>, Vec<Vec<Complex64>>) {
        let n = self.n;
        // Deterministic, generic start vectors, different for each attempt (the imaginary part
        // is dropped by a real operator).
        let v0 = Col::<T>::from_fn(n, |i| {
            let k = (i * (7919 + 104_729 * attempt)) % 97;
            T::from_c64(Complex64::new(1.0 + k as f64 / 97.0, 0.1 * attempt as f64))
        });
        // A bounded search that falls short is retried by `eigen_near` with a larger subspace,
        // then the dense fallback or an error: bounded time either way.
        let found = krylov_schur(
            self,
            v0.as_ref(),
            KrylovSchurParams {
                count,
                max_dim,
                max_restarts: MAX_KRYLOV_RESTARTS,
                tol: 1e-12,
            },
        );
        (found.values, found.vectors)
    }
}

impl Pencil {
    fn shift_invert<T: ComplexField>(
        &self,
        lu: Factorization<T>,
        b: SparseColMat<usize, T>,
    ) -> ShiftInvert<T> {
        ShiftInvert { lu, b, n: self.n() }
    }
}

/// `factor(shift)`, or, when that matrix is singular (a root at the shift), `factor(beside)`,
/// with the shift that was used; the error at `shift` if both are singular.
fn factor_near<L>(
    shift: Complex64,
    beside: Complex64,
    factor: impl Fn(Complex64) -> Result<L, SolveError>,
) -> Result<(L, Complex64), SolveError> {
    match factor(shift) {
        Ok(lu) => Ok((lu, shift)),
        Err(e) => factor(beside).map(|lu| (lu, beside)).map_err(|_| e),
    }
}

/// Largest pencil [`eigen_near`] solves by dense QZ when its Krylov searches fall short. The
/// unblocked QZ takes about 0.05 s at n = 262 (the stalled 8-element wing). Measured on the
/// stiff aircraft's `simulate` (whose first searches ask for more roots than the pencil has,
/// and modes_at retries with fewer): 2.8 s without the fallback, 7.4 s with it up to 1000
/// unknowns, 3.9 s up to 400; QZ only confirmed the roots were missing. Hence this bound and
/// the fallback only after rejected Ritz pairs.
const DENSE_FALLBACK_MAX: usize = 400;

/// The `count` eigenvalues of the pencil nearest the (complex) shift, by shift-invert Krylov-Schur.
///
/// Every pair returned has passed a residual check ([`MAX_RELATIVE_RESIDUAL`]): a Krylov
/// search can report spurious Ritz pairs as converged on non-normal pencils. A search that falls
/// short is repeated with a larger subspace and another start vector; one whose every Ritz pair
/// converged but some failed the check asks for as many more roots as were rejected (those pairs
/// are passed over: the next roots take their place); a small pencil whose searches fall short is
/// solved by dense QZ (a cluster of nearly equal roots).
/// Returns the pairs sorted by distance to the shift. If the shifted matrix is singular (a root at
/// the shift), it factors 1e-3 (1 + |shift|) to the left of it instead; errors if that is
/// singular too, or if fewer than `count` pairs pass.
pub fn eigen_near(
    pencil: &Pencil,
    shift: Complex64,
    count: usize,
) -> Result<Vec<Eigenpair>, SolveError> {
    let n = pencil.n();
    let count = count.min(n.saturating_sub(2)).max(1);
    // A root exactly at the shift makes A + shift B singular (shift 0 on a free-flying model,
    // whose translations are null vectors of A): factor just beside it instead.
    let beside = shift + Complex64::new(-1e-3 * (1.0 + shift.norm()), 0.0);
    // A real shift keeps the operator real: real Krylov-Schur costs a quarter of the complex one
    // and returns the conjugate pairs exactly conjugate.
    let (krylov, used): (Box<dyn KrylovSearch>, Complex64) = if shift.im == 0.0 {
        let (lu, used) = factor_near(shift, beside, |s| pencil.shifted_lu_real(s.re))?;
        (Box::new(pencil.shift_invert(lu, pencil.b.clone())), used)
    } else {
        let (lu, used) = factor_near(shift, beside, |s| pencil.shifted_lu(s))?;
        (
            Box::new(pencil.shift_invert(lu, pencil.b_complex.clone())),
            used,
        )
    };
    let mut found: Vec<Eigenpair> = Vec::new();
    let mut dependent: Vec<Eigenpair> = Vec::new();
    let mut rejected = 0;
    let mut ask = count;
    let mut max_dim = (2 * count + 20).min(n);
    for attempt in 0..3usize {
        let earlier = found.len();
        let mut rejected_now = 0;
        let (vals, vecs) = krylov.search(ask, max_dim, attempt);
        let search_converged = vals.len() == ask;
        for (mu, vector) in vals.into_iter().zip(vecs) {
            if mu.norm() == 0.0 {
                continue;
            }
            let value = used + Complex64::new(1.0, 0.0) / mu;
            if pencil.relative_residual(value, &vector) > MAX_RELATIVE_RESIDUAL {
                rejected += 1;
                rejected_now += 1;
                continue;
            }
            // A pair of an earlier attempt can come again (parallel to one found then): dropped.
            // A pair whose vector lies in the span of the vectors found for the same root
            // (Gram-Schmidt, 1e-3) is either another copy of a defective root (one vector,
            // several copies: a free aircraft's rigid-body roots) or a spurious copy of a
            // repeated semisimple root: Krylov-Schur returned 24 copies of the 16-fold ONERA
            // root of the Patil wing with lift and moment stall, within one attempt. Vectors
            // cannot tell the two apart; such pairs are set aside, and the dense fallback
            // decides (QZ counts multiplicities right), or they are kept as before.
            let same_root = |p: &Eigenpair| (p.value - value).norm() <= 1e-6 * (1.0 + value.norm());
            let repeat = found[..earlier]
                .iter()
                .any(|p| same_root(p) && parallel(&p.vector, &vector) > 0.99);
            if repeat {
                continue;
            }
            let cluster: Vec<&[Complex64]> = found
                .iter()
                .filter(|p| same_root(p))
                .map(|p| p.vector.as_slice())
                .collect();
            if independent_of(&cluster, &vector) {
                found.push(Eigenpair { value, vector });
            } else {
                dependent.push(Eigenpair { value, vector });
            }
        }
        if found.len() + dependent.len() >= count {
            break;
        }
        if search_converged && rejected_now > 0 {
            // Every Ritz pair converged, and some failed the pencil's residual check (a pair of
            // roots 1e-8 apart on the 32-element wing with airloads): a larger subspace brings
            // them back unchanged. Ask for as many more roots as were rejected instead.
            ask = (ask + rejected_now).min(n.saturating_sub(2));
            max_dim = (2 * ask + 20).min(n);
        } else {
            max_dim = (2 * max_dim).min(n);
        }
    }
    let dense_decides = !dependent.is_empty() || (found.len() < count && rejected > 0);
    found.append(&mut dependent);
    if dense_decides && n <= DENSE_FALLBACK_MAX {
        // A cluster of nearly equal roots (the ONERA stall law of identical elements: 8 copies
        // of one root within 2e-6 on the Patil wing) leaves Krylov-Schur with Ritz pairs that
        // fail the residual check, or with copies whose count it cannot be trusted with (above);
        // a small pencil then gets every root by dense QZ, which decides. (Without rejected or
        // dependent pairs the pencil has fewer finite roots than asked for, which QZ would only
        // confirm.) A larger pencil keeps the Krylov pairs, copies included.
        found = dense_pairs(pencil)?
            .into_iter()
            .filter(|p| pencil.relative_residual(p.value, &p.vector) <= MAX_RELATIVE_RESIDUAL)
            .collect();
    }
    if found.len() < count {
        return Err(SolveError::Eigen(format!(
            "only {} of {count} eigenvalues near {shift} converged with a small residual \
             ({rejected} spurious Ritz pairs rejected)",
            found.len()
        )));
    }
    found.sort_by(|p, q| {
        (p.value - shift)
            .norm()
            .total_cmp(&(q.value - shift).norm())
    });
    found.truncate(count);
    Ok(found)
}

/// Eigenpair continuation by inverse iteration with a fixed shift: from a starting vector close
/// to the wanted eigenvector, iterate x <- (A + σB)^-1 (-B) x. Converges to the eigenvalue
/// nearest the shift (among those the start vector contains), at the rate
/// |s - σ| / |s' - σ|; one sparse LU and a few solves. Returns an error if the relative
/// residual does not fall below `tol` within `max_iter` iterations.
pub fn inverse_iteration(
    pencil: &Pencil,
    shift: Complex64,
    start: &[Complex64],
    tol: f64,
    max_iter: usize,
) -> Result<Eigenpair, SolveError> {
    let n = pencil.n();
    let lu = pencil.shifted_lu(shift)?;
    let mut x = Mat::<Complex64>::from_fn(n, 1, |i, _| start[i]);
    let normalize = |m: &mut Mat<Complex64>| {
        let nrm = m.norm_l2();
        if nrm > 0.0 {
            for i in 0..m.nrows() {
                m[(i, 0)] /= Complex64::new(nrm, 0.0);
            }
        }
        nrm
    };
    if normalize(&mut x) == 0.0 {
        return Err(SolveError::Eigen(
            "inverse iteration needs a nonzero start vector".into(),
        ));
    }
    let mut y = Mat::<Complex64>::zeros(n, 1);
    let mut nu = Complex64::new(0.0, 0.0);
    for _ in 0..max_iter {
        faer::sparse::linalg::matmul::sparse_dense_matmul(
            y.as_mut(),
            faer::Accum::Replace,
            pencil.b_complex.as_ref(),
            x.as_ref(),
            Complex64::new(-1.0, 0.0),
            Par::Seq,
        );
        lu.solve_in_place(y.as_mut());
        // Rayleigh-type estimate nu = x^H y (x has unit norm).
        nu = (0..n).map(|i| x[(i, 0)].conj() * y[(i, 0)]).sum();
        let res: f64 = (0..n)
            .map(|i| (y[(i, 0)] - nu * x[(i, 0)]).norm_sqr())
            .sum::<f64>()
            .sqrt();
        let ynorm = y.norm_l2();
        if !ynorm.is_finite() || ynorm == 0.0 {
            break;
        }
        std::mem::swap(&mut x, &mut y);
        normalize(&mut x);
        if res <= tol * ynorm {
            let value = shift + Complex64::new(1.0, 0.0) / nu;
            return Ok(Eigenpair {
                value,
                vector: (0..n).map(|i| x[(i, 0)]).collect(),
            });
        }
    }
    Err(SolveError::Eigen(format!(
        "inverse iteration at shift {shift} did not converge (last estimate {})",
        shift + 1.0 / nu
    )))
}

/// A more accurate eigenpair from an accepted one by inverse iteration at its own value (one
/// complex sparse LU): the residual of a Krylov pair is limited by the norm of the shift-invert
/// operator, and far from the shift beside defective roots (the free aircraft's zero roots)
/// that leaves errors of 1e-8 relative. Returns `None` if the iteration does not converge, moves
/// the root by more than 1e-6 (1 + |s|) or does not lower the residual.
pub fn polish(pencil: &Pencil, pair: &Eigenpair) -> Option<Eigenpair> {
    let before = pencil.relative_residual(pair.value, &pair.vector);
    let p = inverse_iteration(pencil, pair.value, &pair.vector, 1e-12, 10).ok()?;
    let moved = (p.value - pair.value).norm();
    let after = pencil.relative_residual(p.value, &p.vector);
    (moved <= 1e-6 * (1.0 + pair.value.norm()) && after < before).then_some(p)
}

/// All finite eigenvalues of the pencil by dense QZ (small n only; O(n^3)). For cross-checks.
pub fn dense_eigenvalues(pencil: &Pencil, max_abs: f64) -> Result<Vec<Complex64>, SolveError> {
    let (ar, ai, be, _) = qz(pencil, false)?;
    Ok((0..pencil.n())
        .filter(|&j| be[j].abs() > 0.0)
        .map(|j| Complex64::new(ar[j] / be[j], ai[j] / be[j]))
        .filter(|s| s.norm() < max_abs)
        .collect())
}

/// Every finite eigenpair of the pencil by dense QZ (small n only; O(n^3)): a complex pair's
/// vectors are u_j ± i u_{j+1} (the real-QZ convention of LAPACK's dggev, which faer follows).
fn dense_pairs(pencil: &Pencil) -> Result<Vec<Eigenpair>, SolveError> {
    let n = pencil.n();
    let (ar, ai, be, u) = qz(pencil, true)?;
    let mut out = Vec::new();
    let mut j = 0;
    while j < n {
        let pair = ai[j] != 0.0 && j + 1 < n;
        if be[j].abs() > 0.0 {
            let value = Complex64::new(ar[j] / be[j], ai[j] / be[j]);
            if pair {
                let v: Vec<Complex64> = (0..n)
                    .map(|i| Complex64::new(u[(i, j)], u[(i, j + 1)]))
                    .collect();
                out.push(Eigenpair {
                    value: value.conj(),
                    vector: v.iter().map(|c| c.conj()).collect(),
                });
                out.push(Eigenpair { value, vector: v });
            } else {
                out.push(Eigenpair {
                    value,
                    vector: (0..n).map(|i| Complex64::new(u[(i, j)], 0.0)).collect(),
                });
            }
        }
        j += if pair { 2 } else { 1 };
    }
    Ok(out)
}

/// Real QZ of A v = λ (−B) v, so that λ = s of A + sB: (α_r, α_i, β) per root and, if asked,
/// the right eigenvectors.
#[allow(clippy::type_complexity)]
fn qz(
    pencil: &Pencil,
    vectors: bool,
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>, Mat<f64>), SolveError> {
    use faer::diag::Diag;
    use faer::linalg::evd::ComputeEigenvectors;
    use faer::linalg::gevd::{gevd_real, gevd_scratch, GevdParams};
    use faer::{Auto, Spec};
    let n = pencil.n();
    let mut aw = pencil.a.to_dense();
    let mut bw = pencil.b.to_dense();
    for j in 0..n {
        for i in 0..n {
            bw[(i, j)] = -bw[(i, j)];
        }
    }
    let mut p: Spec<GevdParams, f64> = Spec::new(<GevdParams as Auto<f64>>::auto());
    p.config.schur.blocking_threshold = usize::MAX / 4; // unblocked QZ (rust-deps.md §2)
    let par = Par::Seq;
    let mut u = Mat::<f64>::zeros(n, if vectors { n } else { 0 });
    let (mut ar, mut ai, mut be) = (
        Diag::<f64>::zeros(n),
        Diag::<f64>::zeros(n),
        Diag::<f64>::zeros(n),
    );
    let compute = if vectors {
        ComputeEigenvectors::Yes
    } else {
        ComputeEigenvectors::No
    };
    let mut mem = MemBuffer::new(gevd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        compute,
        par,
        p,
    ));
    gevd_real(
        aw.as_mut(),
        bw.as_mut(),
        ar.as_mut(),
        ai.as_mut(),
        be.as_mut(),
        None,
        if vectors { Some(u.as_mut()) } else { None },
        par,
        MemStack::new(&mut mem),
        p,
    )
    .map_err(|e| SolveError::Eigen(format!("QZ failed: {e:?}")))?;
    let col = |d: &Diag<f64>| (0..n).map(|j| d[j]).collect::<Vec<f64>>();
    Ok((col(&ar), col(&ai), col(&be), u))
}
