//! Krylov-Schur (Stewart, SIAM J. Matrix Anal. Appl. 23, 2001) for a few eigenvalues of largest
//! magnitude of a linear operator: in this crate the shift-invert operator (A + σB)⁻¹(−B) of the
//! pencil, whose largest eigenvalues μ are the roots s = σ + 1/μ nearest the shift.
//!
//! Written for the kernel item of issue 11. faer's `partial_eigen` re-orthogonalises each new
//! Arnoldi vector until every coefficient is below max(j, 8)·ε of its norm, recomputing that norm
//! for every basis vector on each pass. Rounding in an n-term inner product is about √n·ε, so
//! from a few thousand unknowns on the loop rarely ends: `modes --aero` took minutes at 24-32
//! elements. Here each vector is orthogonalised by classical Gram-Schmidt twice ("twice is
//! enough", Giraud, Langou & Rozložník 2005), one matrix-vector product per pass.
//!
//! One cycle: extend the Krylov decomposition `Op V_m = V_m H_m + v_{m+1} bᵀ` to m vectors, take
//! the Ritz pairs (θ, V_m y) from the dense eigendecomposition of H_m, accept a pair when its
//! residual |bᵀy| is within the tolerance, else restart on the invariant subspace of the wanted
//! Ritz values: the leading Schur vectors Q_k of H_m after reordering (nalgebra's complex Schur
//! form, adjacent diagonal entries swapped by Givens rotations), V ← V_m Q_k, H ← Q_kᴴ H_m Q_k,
//! bᵀ ← bᵀ Q_k.
//!
//! A real operator keeps real arithmetic throughout: its wanted set is closed under conjugation,
//! so the real basis of the span of Q_k and its conjugate (an SVD of [Re Q_k, Im Q_k]) spans an
//! invariant subspace of the real H_m too. Ritz pairs then come from faer's real
//! eigendecomposition, exactly conjugate.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::matrix_free::LinOp;
use faer::prelude::*;
use faer::traits::ComplexField;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// The two scalar types of the search: a real operator keeps real arithmetic.
pub trait KrylovScalar: ComplexField<Real = f64> + Copy {
    /// True for `f64`.
    const REAL: bool;
    /// Times a real number.
    fn scale(self, r: f64) -> Self;
    /// The value itself for a complex scalar, its real part for a real one.
    fn from_c64(c: Complex64) -> Self;
    /// As a complex number.
    fn to_c64(self) -> Complex64;
}

impl KrylovScalar for f64 {
    const REAL: bool = true;
    fn scale(self, r: f64) -> Self {
        self * r
    }
    fn from_c64(c: Complex64) -> Self {
        c.re
    }
    fn to_c64(self) -> Complex64 {
        Complex64::new(self, 0.0)
    }
}

impl KrylovScalar for Complex64 {
    const REAL: bool = false;
    fn scale(self, r: f64) -> Self {
        self * r
    }
    fn from_c64(c: Complex64) -> Self {
        c
    }
    fn to_c64(self) -> Complex64 {
        self
    }
}

/// Settings of one search.
#[derive(Debug, Clone, Copy)]
pub struct KrylovSchurParams {
    /// Number of eigenvalues of largest magnitude wanted.
    pub count: usize,
    /// Largest subspace (m); at least count + 2, at most the dimension.
    pub max_dim: usize,
    /// Most restarts before the search gives up with what has converged.
    pub max_restarts: usize,
    /// A Ritz pair (θ, x) is accepted when ‖Op x − θ x‖ ≤ tol |θ| (‖x‖ = 1), or when that residual
    /// is at the rounding level of the Krylov decomposition itself.
    pub tol: f64,
}

/// What a search found.
#[derive(Debug, Clone)]
pub struct KrylovSchurOutcome {
    /// Converged eigenvalues of the operator, largest magnitude first (at most `count`).
    pub values: Vec<Complex64>,
    /// Their unit eigenvectors.
    pub vectors: Vec<Vec<Complex64>>,
    /// Restarts used.
    pub restarts: usize,
    /// Of them, restarts on a reordered Schur form (the Ritz vectors' span was not invariant).
    pub schur_restarts: usize,
    /// True when all `count` wanted pairs converged.
    pub converged: bool,
}

/// The `count` eigenvalues of largest magnitude of `op` and their vectors, by Krylov-Schur from
/// the start vector `v0` (any nonzero vector).
pub fn krylov_schur<T: KrylovScalar>(
    op: &dyn LinOp<T>,
    v0: ColRef<'_, T>,
    params: KrylovSchurParams,
) -> KrylovSchurOutcome {
    let n = op.nrows();
    let m = params.max_dim.min(n).max(1);
    let count = params.count.min(m.saturating_sub(1)).max(1);
    let mut search = Search::<T>::new(op, m);
    search.start(v0);
    let mut k = 0;
    let mut restarts = 0;
    let mut schur_restarts = 0;
    loop {
        search.expand(k, m);
        let ritz = search.ritz_pairs(m, params.tol);
        let accepted: Vec<usize> = ritz
            .order
            .iter()
            .take(count)
            .copied()
            .filter(|&i| ritz.converged[i])
            .collect();
        let all = accepted.len() == count;
        let finish =
            |search: &Search<'_, T>, schur_restarts: usize, converged: bool| KrylovSchurOutcome {
                values: accepted.iter().map(|&i| ritz.values[i]).collect(),
                vectors: search.ritz_vectors(m, &ritz.vectors, &accepted),
                restarts,
                schur_restarts,
                converged,
            };
        if all || restarts == params.max_restarts || m >= n {
            return finish(&search, schur_restarts, all);
        }
        // Keep the converged pairs and half of the rest (at least `count`), on fewer than m
        // vectors so that the next cycle can grow the space.
        let nconv = ritz
            .order
            .iter()
            .take_while(|&&i| ritz.converged[i])
            .count();
        let keep = (nconv + (m - nconv) / 2).max(count).min(m - 1);
        let fast = search.restart_on_ritz_vectors(m, keep, &ritz);
        let kept = match fast {
            Some(kept) => Some(kept),
            None => {
                schur_restarts += 1;
                search.restart(m, keep)
            }
        };
        match kept {
            Some(kept) => k = kept,
            // No invariant subspace small enough (cannot happen for keep < m - 1 unless the
            // Schur form failed): give up with what has converged.
            None => return finish(&search, schur_restarts, false),
        }
        restarts += 1;
    }
}

/// The Ritz pairs of one cycle.
struct Ritz {
    values: Vec<Complex64>,
    /// Eigenvectors y of H_m (columns, unit norm).
    vectors: Mat<Complex64>,
    converged: Vec<bool>,
    /// Indices by decreasing |θ|.
    order: Vec<usize>,
}

/// The Krylov decomposition `Op V[:, ..k] = V[:, ..k+1] H[..k+1, ..k]` being built.
struct Search<'a, T: KrylovScalar> {
    op: &'a dyn LinOp<T>,
    /// Orthonormal basis, m + 1 columns.
    v: Mat<T>,
    /// (m + 1) × m; row m holds bᵀ once the space has m vectors.
    h: Mat<T>,
    mem: MemBuffer,
    /// Counter of the deterministic vectors that replace an exhausted Krylov space.
    fresh: usize,
}

impl<'a, T: KrylovScalar> Search<'a, T> {
    fn new(op: &'a dyn LinOp<T>, m: usize) -> Self {
        let n = op.nrows();
        Self {
            op,
            v: Mat::zeros(n, m + 1),
            h: Mat::zeros(m + 1, m),
            mem: MemBuffer::new(op.apply_scratch(1, Par::Seq)),
            fresh: 0,
        }
    }

    /// The first basis vector from `v0` (a deterministic one if `v0` is zero).
    fn start(&mut self, v0: ColRef<'_, T>) {
        let norm = v0.norm_l2();
        if norm > 0.0 && norm.is_finite() {
            for i in 0..v0.nrows() {
                self.v[(i, 0)] = v0[i].scale(norm.recip());
            }
        } else {
            self.fill_fresh(0);
        }
    }

    /// Column `j` := a deterministic vector orthonormal to columns ..j (zero if none is left).
    fn fill_fresh(&mut self, j: usize) {
        let n = self.v.nrows();
        for attempt in 0..4 {
            self.fresh += 1;
            let seed = self.fresh;
            for i in 0..n {
                let k = (i * (7919 + 104_729 * seed) + 31 * attempt) % 101;
                self.v[(i, j)] = T::from_c64(Complex64::new(k as f64 / 101.0 - 0.5, 0.0));
            }
            let before = self.v.col(j).norm_l2();
            let _ = self.orthogonalise(j);
            let after = self.v.col(j).norm_l2();
            if after > 1e-8 * before {
                let inv = after.recip();
                for i in 0..n {
                    self.v[(i, j)] = self.v[(i, j)].scale(inv);
                }
                return;
            }
        }
        self.v.col_mut(j).fill(T::from_f64_impl(0.0));
    }

    /// Classical Gram-Schmidt, twice, of column `j` against columns ..j; the coefficients.
    fn orthogonalise(&mut self, j: usize) -> Col<T> {
        let (basis, mut rest) = self.v.as_mut().split_at_col_mut(j);
        let basis = basis.rb();
        let mut w = rest.rb_mut().col_mut(0);
        let mut coefficients = Col::<T>::zeros(j);
        if j == 0 {
            return coefficients;
        }
        // Twice, and again while a pass removes more than 1 - 1/√2 of the norm (the vector was
        // nearly in the span: a stiff model's Krylov space is nearly invariant early).
        let mut norm = w.norm_l2();
        for pass in 0..4 {
            let c: Col<T> = basis.adjoint() * w.rb();
            faer::linalg::matmul::matmul(
                w.rb_mut().as_mat_mut(),
                faer::Accum::Add,
                basis,
                c.as_mat(),
                T::from_f64_impl(-1.0),
                Par::Seq,
            );
            coefficients += &c;
            let after = w.norm_l2();
            if pass >= 1 && after >= std::f64::consts::FRAC_1_SQRT_2 * norm {
                break;
            }
            norm = after;
        }
        coefficients
    }

    /// Arnoldi steps from k vectors to m.
    fn expand(&mut self, k: usize, m: usize) {
        let n = self.v.nrows();
        for j in k..m {
            {
                let (done, mut rest) = self.v.as_mut().split_at_col_mut(j + 1);
                self.op.apply(
                    rest.rb_mut().col_mut(0).as_mat_mut(),
                    done.rb().col(j).as_mat(),
                    Par::Seq,
                    MemStack::new(&mut self.mem),
                );
            }
            let applied = self.v.col(j + 1).norm_l2();
            let c = self.orthogonalise(j + 1);
            for (i, ci) in c.iter().enumerate() {
                self.h[(i, j)] = *ci;
            }
            let beta = self.v.col(j + 1).norm_l2();
            if beta > 1e-12 * applied && beta.is_finite() {
                let inv = beta.recip();
                for i in 0..n {
                    self.v[(i, j + 1)] = self.v[(i, j + 1)].scale(inv);
                }
                self.h[(j + 1, j)] = T::from_f64_impl(beta);
            } else {
                // The space is invariant: the decomposition holds with a zero subdiagonal, and a
                // fresh orthonormal vector continues it.
                self.h[(j + 1, j)] = T::from_f64_impl(0.0);
                self.fill_fresh(j + 1);
            }
        }
    }

    /// The Ritz pairs of H_m and which have converged.
    fn ritz_pairs(&self, m: usize, tol: f64) -> Ritz {
        let hm = self.h.get(..m, ..m);
        let (values, vectors) = match hm.eigen() {
            Ok(evd) => {
                let s = evd.S();
                let u = evd.U();
                let values: Vec<Complex64> = (0..m).map(|i| s[i]).collect();
                let mut vectors = Mat::<Complex64>::from_fn(m, m, |i, j| u[(i, j)]);
                for j in 0..m {
                    let norm = vectors.col(j).norm_l2();
                    if norm > 0.0 {
                        for i in 0..m {
                            vectors[(i, j)] /= norm;
                        }
                    }
                }
                (values, vectors)
            }
            // No decomposition: nothing converges this cycle, the restart's Schur form decides.
            Err(_) => (vec![Complex64::new(0.0, 0.0); m], Mat::zeros(m, m)),
        };
        let h_norm = (0..m)
            .map(|j| (0..=m).map(|i| self.h[(i, j)].to_c64().norm()).sum::<f64>())
            .fold(0.0, f64::max);
        let floor = 1e3 * f64::EPSILON * h_norm;
        let converged = (0..m)
            .map(|j| {
                let residual: Complex64 = (0..m)
                    .map(|i| self.h[(m, i)].to_c64() * vectors[(i, j)])
                    .sum();
                let residual = residual.norm();
                values[j].norm() > 0.0 && (residual <= tol * values[j].norm() || residual <= floor)
            })
            .collect();
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| values[b].norm().total_cmp(&values[a].norm()));
        Ritz {
            values,
            vectors,
            converged,
            order,
        }
    }

    /// The unit eigenvectors V_m y of the Ritz pairs `which`, by one product (two, real and
    /// imaginary parts, for a real basis).
    fn ritz_vectors(&self, m: usize, y: &Mat<Complex64>, which: &[usize]) -> Vec<Vec<Complex64>> {
        let n = self.v.nrows();
        let k = which.len();
        let basis = self.v.get(.., ..m);
        let part = |imaginary: bool| {
            let yk = Mat::<T>::from_fn(m, k, |i, j| {
                let c = y[(i, which[j])];
                if <T as KrylovScalar>::REAL {
                    T::from_c64(Complex64::new(if imaginary { c.im } else { c.re }, 0.0))
                } else {
                    T::from_c64(c)
                }
            });
            let mut x = Mat::<T>::zeros(n, k);
            faer::linalg::matmul::matmul(
                x.as_mut(),
                faer::Accum::Replace,
                basis,
                yk.as_ref(),
                T::from_f64_impl(1.0),
                Par::Seq,
            );
            x
        };
        let re = part(false);
        let im = <T as KrylovScalar>::REAL.then(|| part(true));
        (0..k)
            .map(|j| {
                let mut x: Vec<Complex64> = (0..n)
                    .map(|i| {
                        let v = re[(i, j)].to_c64();
                        match &im {
                            Some(im) => Complex64::new(v.re, im[(i, j)].to_c64().re),
                            None => v,
                        }
                    })
                    .collect();
                let norm = x.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
                if norm > 0.0 {
                    for c in &mut x {
                        *c /= norm;
                    }
                }
                x
            })
            .collect()
    }

    /// The restart of [`Self::restart`] from the Ritz vectors this cycle already has: an
    /// orthonormal basis Z of the span of the `keep` wanted eigenvectors of H_m (real and
    /// imaginary parts for a real operator, a conjugate pair kept whole), accepted only if the
    /// span is invariant to rounding, ‖H_m Z − Z (Zᴴ H_m Z)‖ ≤ 1e-12 ‖H_m‖. A cluster of nearly
    /// parallel eigenvectors fails that and goes to the Schur form. The dense eigendecomposition
    /// (faer's, blocked) is far cheaper than nalgebra's Schur form at m in the hundreds.
    fn restart_on_ritz_vectors(&mut self, m: usize, keep: usize, ritz: &Ritz) -> Option<usize> {
        let wanted: Vec<usize> = ritz.order[..keep.min(m)].to_vec();
        let columns = self.eigenvector_columns(&wanted, ritz, m);
        let r = columns.len();
        if r == 0 || r >= m {
            return None;
        }
        let y = Mat::<T>::from_fn(m, r, |i, j| columns[j][i]);
        let qr = y.qr();
        let diag = qr.thin_R().diagonal().column_vector().to_owned();
        let largest = diag.iter().map(|d| d.to_c64().norm()).fold(0.0, f64::max);
        if diag.iter().any(|d| d.to_c64().norm() <= 1e-8 * largest) {
            return None;
        }
        let z = qr.compute_thin_Q();
        let hm = self.h.get(..m, ..m);
        let hz: Mat<T> = hm * z.as_ref();
        let s: Mat<T> = z.adjoint() * hz.as_ref();
        let defect: Mat<T> = hz.as_ref() - z.as_ref() * s.as_ref();
        // (NaN fails too.)
        let invariant = defect.norm_l2() <= 1e-12 * hm.norm_l2();
        if !invariant {
            return None;
        }
        let b: Mat<T> = self.h.get(m..m + 1, ..m) * z.as_ref();
        self.install(m, z.as_ref(), s.as_ref(), b.as_ref());
        Some(r)
    }

    /// The eigenvectors of H_m of the Ritz values `which`, as columns in the operator's scalar:
    /// themselves for a complex operator; for a real one the real part of a real vector and the
    /// real and imaginary parts of one vector of each conjugate pair (faer's real
    /// eigendecomposition pairs them exactly).
    fn eigenvector_columns(&self, which: &[usize], ritz: &Ritz, m: usize) -> Vec<Vec<T>> {
        let part = |y: ColRef<'_, Complex64>, imaginary: bool| -> Vec<T> {
            y.iter()
                .map(|c| T::from_c64(Complex64::new(if imaginary { c.im } else { c.re }, 0.0)))
                .collect()
        };
        if !<T as KrylovScalar>::REAL {
            return which
                .iter()
                .map(|&i| {
                    ritz.vectors
                        .col(i)
                        .iter()
                        .map(|&c| T::from_c64(c))
                        .collect()
                })
                .collect();
        }
        let mut columns = Vec::new();
        let mut taken = vec![false; m];
        for &i in which {
            if taken[i] {
                continue;
            }
            taken[i] = true;
            let y = ritz.vectors.col(i);
            columns.push(part(y, false));
            if ritz.values[i].im != 0.0 {
                if let Some(l) =
                    (0..m).find(|&l| !taken[l] && ritz.values[l] == ritz.values[i].conj())
                {
                    taken[l] = true;
                }
                columns.push(part(y, true));
            }
        }
        columns
    }

    /// V[:, ..r] = V_m Z, V[:, r] = v_{m+1}, H[..r, ..r] = S, H[r, ..r] = bᵀ Z, the rest zero.
    fn install(&mut self, m: usize, z: MatRef<'_, T>, s: MatRef<'_, T>, bz: MatRef<'_, T>) {
        let r = z.ncols();
        let n = self.v.nrows();
        let mut new_v = Mat::<T>::zeros(n, r);
        faer::linalg::matmul::matmul(
            new_v.as_mut(),
            faer::Accum::Replace,
            self.v.get(.., ..m),
            z,
            T::from_f64_impl(1.0),
            Par::Seq,
        );
        let last: Col<T> = self.v.col(m).to_owned();
        self.v.get_mut(.., ..r).copy_from(new_v.as_ref());
        self.v.col_mut(r).copy_from(last.as_ref());
        self.h.fill(T::from_f64_impl(0.0));
        self.h.get_mut(..r, ..r).copy_from(s);
        self.h.get_mut(r..r + 1, ..r).copy_from(bz);
    }

    /// Restart on the invariant subspace of the `keep` Ritz values of largest magnitude (for a
    /// real operator, closed under conjugation, which may add one vector); returns its size.
    fn restart(&mut self, m: usize, keep: usize) -> Option<usize> {
        let hm = DMatrix::<Complex64>::from_fn(m, m, |i, j| self.h[(i, j)].to_c64());
        let schur = nalgebra::Schur::try_new(hm.clone(), f64::EPSILON, 100 * m.max(10))?;
        let (mut q, mut t) = schur.unpack();
        sort_schur(&mut t, &mut q, keep);
        let mut keep = keep;
        let z = loop {
            let z = if <T as KrylovScalar>::REAL {
                real_span(&q.columns(0, keep).into_owned())
            } else {
                q.columns(0, keep).into_owned()
            };
            if z.ncols() < m {
                break z;
            }
            if keep == 1 {
                return None;
            }
            keep -= 1;
        };
        let r = z.ncols();
        // H[..r, ..r] = Zᴴ H_m Z, H[r, ..r] = bᵀ Z.
        let sz = z.adjoint() * &hm * &z;
        let bz = DMatrix::<Complex64>::from_fn(1, m, |_, j| self.h[(m, j)].to_c64()) * &z;
        let z = Mat::<T>::from_fn(m, r, |i, j| T::from_c64(z[(i, j)]));
        let sz = Mat::<T>::from_fn(r, r, |i, j| T::from_c64(sz[(i, j)]));
        let bz = Mat::<T>::from_fn(1, r, |_, j| T::from_c64(bz[(0, j)]));
        self.install(m, z.as_ref(), sz.as_ref(), bz.as_ref());
        Some(r)
    }
}

/// Reorder a complex Schur form `H = Q T Qᴴ` so that its `keep` diagonal entries of largest
/// magnitude come first (largest first), by swapping adjacent entries with Givens rotations.
fn sort_schur(t: &mut DMatrix<Complex64>, q: &mut DMatrix<Complex64>, keep: usize) {
    let m = t.nrows();
    for pos in 0..keep.min(m) {
        let best = (pos..m)
            .max_by(|&a, &b| t[(a, a)].norm().total_cmp(&t[(b, b)].norm()))
            .unwrap_or(pos);
        for i in (pos..best).rev() {
            swap_adjacent(t, q, i);
        }
    }
}

/// Swap the diagonal entries i and i + 1 of the upper triangular `t` (T ← Gᴴ T G, Q ← Q G).
fn swap_adjacent(t: &mut DMatrix<Complex64>, q: &mut DMatrix<Complex64>, i: usize) {
    let (a, b, c) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i + 1)]);
    // The eigenvector of [[a, b], [0, c]] for c is (b, c − a): the first column of G.
    let (x1, x2) = (b, c - a);
    let norm = (x1.norm_sqr() + x2.norm_sqr()).sqrt();
    if norm == 0.0 {
        return;
    }
    let (g11, g21) = (x1 / norm, x2 / norm);
    let (g12, g22) = (-g21.conj(), g11.conj());
    let m = t.nrows();
    // Columns i, i+1 of T and Q: X ← X G.
    for r in 0..m {
        let (p, s) = (t[(r, i)], t[(r, i + 1)]);
        t[(r, i)] = p * g11 + s * g21;
        t[(r, i + 1)] = p * g12 + s * g22;
        let (p, s) = (q[(r, i)], q[(r, i + 1)]);
        q[(r, i)] = p * g11 + s * g21;
        q[(r, i + 1)] = p * g12 + s * g22;
    }
    // Rows i, i+1 of T: T ← Gᴴ T.
    for col in 0..m {
        let (p, s) = (t[(i, col)], t[(i + 1, col)]);
        t[(i, col)] = g11.conj() * p + g21.conj() * s;
        t[(i + 1, col)] = g12.conj() * p + g22.conj() * s;
    }
    t[(i + 1, i)] = Complex64::new(0.0, 0.0);
    t[(i, i)] = c;
    t[(i + 1, i + 1)] = a;
}

/// A real orthonormal basis (as complex numbers with zero imaginary parts) of the span of the
/// columns of `q` and of their conjugates.
fn real_span(q: &DMatrix<Complex64>) -> DMatrix<Complex64> {
    let (m, k) = q.shape();
    let parts = DMatrix::<f64>::from_fn(m, 2 * k, |i, j| {
        if j < k {
            q[(i, j)].re
        } else {
            q[(i, j - k)].im
        }
    });
    let svd = parts.svd(true, false);
    let u = svd.u.expect("left singular vectors were asked for");
    let largest = svd.singular_values.iter().copied().fold(0.0, f64::max);
    let mut columns: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&j| svd.singular_values[j] > 1e-8 * largest)
        .collect();
    columns.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    DMatrix::<Complex64>::from_fn(m, columns.len(), |i, j| {
        Complex64::new(u[(i, columns[j])], 0.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::dyn_stack::StackReq;

    const KRYLOV_TOL: f64 = 1e-12;

    /// A dense matrix as an operator.
    struct Dense<T: KrylovScalar>(Mat<T>);

    impl<T: KrylovScalar> std::fmt::Debug for Dense<T> {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "Dense({}x{})", self.0.nrows(), self.0.ncols())
        }
    }

    impl<T: KrylovScalar> LinOp<T> for Dense<T> {
        fn apply_scratch(&self, _: usize, _: Par) -> StackReq {
            StackReq::EMPTY
        }
        fn nrows(&self) -> usize {
            self.0.nrows()
        }
        fn ncols(&self) -> usize {
            self.0.ncols()
        }
        fn apply(&self, out: MatMut<'_, T>, rhs: MatRef<'_, T>, par: Par, _: &mut MemStack) {
            faer::linalg::matmul::matmul(
                out,
                faer::Accum::Replace,
                self.0.as_ref(),
                rhs,
                T::from_f64_impl(1.0),
                par,
            );
        }
        fn conj_apply(&self, _: MatMut<'_, T>, _: MatRef<'_, T>, _: Par, _: &mut MemStack) {
            unimplemented!("not used by the search")
        }
    }

    /// Deterministic pseudo-random numbers in (−0.5, 0.5).
    fn noise(seed: usize) -> f64 {
        let x = (seed as u64)
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((x >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }

    fn start<T: KrylovScalar>(n: usize) -> Col<T> {
        Col::from_fn(n, |i| {
            T::from_c64(Complex64::new(1.0 + noise(i), 0.3 * noise(i + n)))
        })
    }

    /// The largest-magnitude eigenvalues of a dense matrix by faer's dense eigensolver.
    fn dense_largest<T: KrylovScalar>(a: &Mat<T>, count: usize) -> Vec<Complex64> {
        let evd = a.eigen().unwrap();
        let mut s: Vec<Complex64> = (0..a.nrows()).map(|i| evd.S()[i]).collect();
        s.sort_by(|p, q| q.norm().total_cmp(&p.norm()));
        s.truncate(count);
        s
    }

    fn residual<T: KrylovScalar>(a: &Mat<T>, value: Complex64, x: &[Complex64]) -> f64 {
        let n = a.nrows();
        (0..n)
            .map(|i| {
                let ax: Complex64 = (0..n).map(|j| a[(i, j)].to_c64() * x[j]).sum();
                (ax - value * x[i]).norm_sqr()
            })
            .sum::<f64>()
            .sqrt()
    }

    /// A nonsymmetric matrix with a known spread of eigenvalues: the shift-invert operator of a
    /// damped chain has a few large eigenvalues and many small ones, like this one.
    fn test_matrix<T: KrylovScalar>(n: usize, complex: bool) -> Mat<T> {
        Mat::from_fn(n, n, |i, j| {
            let im = if complex {
                0.2 * noise(7 * i + 3 * j + 11)
            } else {
                0.0
            };
            let diag = if i == j { 10.0 / (1.0 + i as f64) } else { 0.0 };
            T::from_c64(Complex64::new(
                diag + 0.05 * noise(i * n + j) / (1.0 + (i as f64 - j as f64).abs()),
                im,
            ))
        })
    }

    /// Returns the restarts used.
    fn check_against_dense<T: KrylovScalar>(
        n: usize,
        complex: bool,
        count: usize,
        m: usize,
    ) -> usize {
        let a = test_matrix::<T>(n, complex);
        let op = Dense(a.clone());
        let out = krylov_schur(
            &op,
            start::<T>(n).as_ref(),
            KrylovSchurParams {
                count,
                max_dim: m,
                max_restarts: 200,
                tol: KRYLOV_TOL,
            },
        );
        assert!(out.converged, "{} restarts", out.restarts);
        let exact = dense_largest(&a, count);
        // Every returned value is one of the dense eigenvalues of largest magnitude.
        for (value, x) in out.values.iter().zip(&out.vectors) {
            let nearest = exact
                .iter()
                .map(|e| (e - value).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 1e-10,
                "{value} is {nearest} from the dense values"
            );
            assert!(residual(&a, *value, x) < 1e-10 * value.norm());
        }
        // ... and all of them come back, largest first.
        for e in &exact {
            assert!(
                out.values.iter().any(|v| (v - e).norm() < 1e-10),
                "{e} missing"
            );
        }
        for w in out.values.windows(2) {
            assert!(w[0].norm() >= w[1].norm() - 1e-12);
        }
        out.restarts
    }

    #[test]
    fn real_operator_matches_dense_eigenvalues() {
        // Subspace 16 for 6 values: several restarts.
        let restarts = check_against_dense::<f64>(300, false, 6, 16);
        assert!(restarts > 0, "the restart was not exercised");
    }

    #[test]
    fn complex_operator_matches_dense_eigenvalues() {
        let restarts = check_against_dense::<Complex64>(300, true, 6, 16);
        assert!(restarts > 0, "the restart was not exercised");
    }

    #[test]
    fn real_operator_gives_exact_conjugate_pairs() {
        // A real rotation-dominated matrix: blocks [[r, w], [-w, r]] with decreasing size, so
        // that the wanted values are conjugate pairs; the pair of each value comes back exactly.
        let n = 200;
        let a = Mat::<f64>::from_fn(n, n, |i, j| {
            let block = i / 2;
            let scale = 5.0 / (1.0 + block as f64);
            let entry = match (i % 2, j as isize - i as isize) {
                (0, 0) | (1, 0) => 0.3 * scale,
                (0, 1) => scale,
                (1, -1) => -scale,
                _ => 0.0,
            };
            entry + 0.01 * noise(i * n + j) / (1.0 + (i as f64 - j as f64).abs())
        });
        let op = Dense(a.clone());
        let out = krylov_schur(
            &op,
            start::<f64>(n).as_ref(),
            KrylovSchurParams {
                count: 6,
                max_dim: 20,
                max_restarts: 200,
                tol: KRYLOV_TOL,
            },
        );
        assert!(out.converged);
        for v in &out.values {
            assert!(v.im.abs() > 0.1, "{v} should be complex");
            assert!(
                out.values.iter().any(|w| *w == v.conj()),
                "the exact conjugate of {v} is missing"
            );
        }
        for (value, x) in out.values.iter().zip(&out.vectors) {
            assert!(residual(&a, *value, x) < 1e-10 * value.norm());
        }
    }

    /// A matrix whose dominant eigenvalues are a nearly defective pair (5 and 5 + 1e-9 with a
    /// unit coupling: eigenvectors 1e-9 apart in angle) and a conjugate pair, over a spread of
    /// smaller ones.
    fn nearly_defective<T: KrylovScalar>(n: usize) -> Mat<T> {
        Mat::from_fn(n, n, |i, j| {
            let value = match (i, j) {
                (0, 0) => 5.0,
                (1, 1) => 5.0 + 1e-9,
                (0, 1) => 1.0,
                (2, 2) | (3, 3) => 3.0,
                (2, 3) => 1.0,
                (3, 2) => -1.0,
                _ if i == j => 2.0 / (1.0 + i as f64),
                _ if j > i + 1 => 0.01 * noise(i * n + j),
                _ => 0.0,
            };
            T::from_c64(Complex64::new(value, 0.0))
        })
    }

    #[test]
    fn a_nearly_defective_pair_restarts_on_the_schur_form() {
        let n = 120;
        fn search<T: KrylovScalar>(n: usize) -> KrylovSchurOutcome {
            krylov_schur(
                &Dense(nearly_defective::<T>(n)),
                start::<T>(n).as_ref(),
                KrylovSchurParams {
                    count: 8,
                    max_dim: 14,
                    max_restarts: 200,
                    tol: KRYLOV_TOL,
                },
            )
        }
        for out in [search::<f64>(n), search::<Complex64>(n)] {
            assert!(out.converged);
            let (values, restarts, schur) = (out.values, out.restarts, out.schur_restarts);
            assert!(
                restarts > 0 && schur > 0,
                "{restarts} restarts, {schur} on Schur"
            );
            // The triangular part: the eigenvalues are the diagonal. The close pair is found to
            // the square root of the rounding (a perturbation ε of a Jordan-like pair moves it
            // by about √ε).
            for expected in [5.0, 5.0 + 1e-9] {
                let nearest = values
                    .iter()
                    .map(|v| (v - expected).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(nearest < 1e-7, "{expected}: nearest at {nearest}");
            }
            for expected in [Complex64::new(3.0, 1.0), Complex64::new(3.0, -1.0)] {
                assert!(values.iter().any(|v| (v - expected).norm() < 1e-10));
            }
        }
    }

    #[test]
    fn whole_space_without_restart() {
        // m = n: the Krylov space is the whole space and every value is exact.
        assert_eq!(check_against_dense::<f64>(12, false, 5, 12), 0);
        assert_eq!(check_against_dense::<Complex64>(12, true, 5, 12), 0);
    }

    #[test]
    fn invariant_start_vector() {
        // A start vector in an invariant subspace (an eigenvector of a diagonal matrix): the
        // decomposition breaks down at once and continues with fresh vectors.
        let n = 50;
        let a = Mat::<f64>::from_fn(n, n, |i, j| if i == j { 1.0 + i as f64 } else { 0.0 });
        let op = Dense(a);
        let mut v0 = Col::<f64>::zeros(n);
        v0[3] = 1.0;
        let out = krylov_schur(
            &op,
            v0.as_ref(),
            KrylovSchurParams {
                count: 3,
                max_dim: 12,
                max_restarts: 200,
                tol: KRYLOV_TOL,
            },
        );
        assert!(out.converged);
        for (v, e) in out.values.iter().zip([50.0, 49.0, 48.0]) {
            assert!((v - e).norm() < 1e-10, "{v} against {e}");
        }
    }

    #[test]
    fn schur_swap_keeps_the_similarity() {
        let m = 8;
        let h = DMatrix::<Complex64>::from_fn(m, m, |i, j| {
            Complex64::new(noise(i * m + j), noise(i * m + j + 100))
        });
        let (mut q, mut t) = nalgebra::Schur::try_new(h.clone(), f64::EPSILON, 1000)
            .unwrap()
            .unpack();
        for j in 0..m {
            for i in j + 1..m {
                assert!(t[(i, j)].norm() < 1e-12, "the Schur form is not triangular");
            }
        }
        sort_schur(&mut t, &mut q, m);
        let back = &q * &t * q.adjoint();
        assert!((back - &h).norm() < 1e-12 * h.norm());
        for i in 0..m - 1 {
            assert!(t[(i, i)].norm() >= t[(i + 1, i + 1)].norm());
            for j in 0..=i {
                assert!(t[(i + 1, j)].norm() < 1e-12);
            }
        }
    }
}
