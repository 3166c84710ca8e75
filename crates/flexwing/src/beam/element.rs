//! The mixed variational beam element in weakest form (theory.md §3.2-3.4, §3.7).
//!
//! Unknowns are constant over the element: `x_e = [u, theta, F, M, P, H]` (18), with u, theta
//! in a-components and F, M, P, H in B-components. The element produces 30 residual entries:
//!
//! | rows   | meaning                                   | eq.   |
//! |--------|-------------------------------------------|-------|
//! | 0..3   | f_F^- (compatibility at the start node)   | (3.4) |
//! | 3..6   | f_M^-                                     | (3.5) |
//! | 6..9   | f_F^+ (compatibility at the end node)     | (3.4) |
//! | 9..12  | f_M^+                                     | (3.5) |
//! | 12..15 | f_P (velocity-displacement)               | (3.6) |
//! | 15..18 | f_H (angular velocity-rotation)           | (3.7) |
//! | 18..21 | f_u^- (start-node equilibrium, forces)    | (3.2) |
//! | 21..24 | f_psi^- (start-node equilibrium, moments) | (3.3) |
//! | 24..27 | f_u^+                                     | (3.2) |
//! | 27..30 | f_psi^+                                   | (3.3) |
//!
//! Rows 0..18 belong to the element; rows 18..30 are added into the node equilibrium rows (3.8).
//! The node terms of (3.9) (∓ û, ∓ θ̂) are added by the assembly.
//!
//! The residual is generic over [`Scalar`] so that the analytic Jacobian (`jacobians`) can be
//! checked against complex-step derivatives.

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::rotation::{
    c_derivatives, c_matrix, contract, contract_t, q_derivatives, q_inverse, q_inverse_derivatives,
    q_matrix,
};
use crate::scalar::{mat3, skew, vec3, Scalar};

/// Unknowns per element.
pub const NX: usize = 18;
/// Residual entries per element.
pub const NR: usize = 30;

/// Offsets of the unknown groups inside `x_e`.
pub mod var {
    /// Displacement u of the midpoint (a).
    pub const U: usize = 0;
    /// Rotation parameters θ (a).
    pub const THETA: usize = 3;
    /// Internal force F (B).
    pub const F: usize = 6;
    /// Internal moment M (B).
    pub const M: usize = 9;
    /// Linear momentum P (B).
    pub const P: usize = 12;
    /// Angular momentum H (B).
    pub const H: usize = 15;
}

/// Offsets of the residual groups.
pub mod row {
    /// Force compatibility at the start node, eq. (3.4).
    pub const COMPAT_F_START: usize = 0;
    /// Moment compatibility at the start node, eq. (3.5).
    pub const COMPAT_M_START: usize = 3;
    /// Force compatibility at the end node, eq. (3.4).
    pub const COMPAT_F_END: usize = 6;
    /// Moment compatibility at the end node, eq. (3.5).
    pub const COMPAT_M_END: usize = 9;
    /// Linear momentum-velocity relation f_P, eq. (3.6).
    pub const F_P: usize = 12;
    /// Angular momentum-velocity relation f_H, eq. (3.7).
    pub const F_H: usize = 15;
    /// Force and moment equilibrium contributions to the start node, eqs. (3.2)-(3.3).
    pub const EQ_START: usize = 18;
    /// Force and moment equilibrium contributions to the end node, eqs. (3.2)-(3.3).
    pub const EQ_END: usize = 24;
}

/// Everything about one element that does not change during a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementConstants {
    /// Delta L [m].
    pub length: f64,
    /// Undeformed frame C^ab.
    pub c_ab: Matrix3<f64>,
    /// Undeformed midpoint r_e (a) [m], where the frame velocity v_a + ω_a × r_e is taken.
    pub midpoint: Vector3<f64>,
    /// Flexibility blocks S11, S12, S21, S22 (eq. 2.1).
    pub s: [Matrix3<f64>; 4],
    /// The bending correction (ΔL²/12 S55, ΔL²/12 S66 of [`crate::system::SystemOptions`]):
    /// the rotation of the chord from the midpoint tangent is γ_c = (0, c2 F2, c3 F3); zero
    /// for the plain element. See [`chord_direction`].
    pub chord_correction: Vector3<f64>,
    /// Inverse-mass blocks M11, M12, M21, M22 (script M of §2.3), including smeared lumped masses.
    pub minv: [Matrix3<f64>; 4],
    /// Mass per length including smeared lumped masses [kg/m] (M11 = mu I).
    pub mu: f64,
    /// First mass moment per length, b-components (M21 = (mu xi)~) [kg].
    pub first_moment: Vector3<f64>,
    /// Dead distributed force per length, a-components [N/m].
    pub dead_force: Vector3<f64>,
    /// Dead distributed moment per length, a-components [N m/m].
    pub dead_moment: Vector3<f64>,
    /// Follower distributed force per length, B-components [N/m].
    pub follower_force: Vector3<f64>,
    /// Follower distributed moment per length, B-components [N m/m].
    pub follower_moment: Vector3<f64>,
}

/// The inputs an element sees: the load factor of a continuation, gravity and the motion of
/// frame a (theory.md §1.4, §2.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadState {
    /// Load factor lambda multiplying every applied load, gravity and the airloads (1 = full load).
    pub factor: f64,
    /// Gravity vector g_a [m/s^2].
    pub gravity: Vector3<f64>,
    /// Velocity v_a of the origin of frame a (a) [m/s].
    pub frame_velocity: Vector3<f64>,
    /// Angular velocity ω_a of frame a (a) [rad/s].
    pub frame_angular_velocity: Vector3<f64>,
}

impl LoadState {
    /// The element inputs of the system inputs.
    pub fn of(inputs: &crate::system::Inputs) -> Self {
        Self {
            factor: inputs.load_factor,
            gravity: inputs.flight.gravity,
            frame_velocity: inputs.flight.velocity,
            frame_angular_velocity: inputs.flight.angular_velocity,
        }
    }
}

impl ElementConstants {
    /// v_e = v_a + ω_a × r_e: velocity of frame a at the undeformed midpoint (a) [m/s].
    pub fn frame_velocity(&self, load: &LoadState) -> Vector3<f64> {
        load.frame_velocity + load.frame_angular_velocity.cross(&self.midpoint)
    }
}

#[inline]
fn v<T: Scalar>(x: &[T], i: usize) -> Vector3<T> {
    Vector3::new(x[i], x[i + 1], x[i + 2])
}

#[inline]
fn put<T: Scalar>(out: &mut [T], i: usize, y: &Vector3<T>) {
    out[i] = y[0];
    out[i + 1] = y[1];
    out[i + 2] = y[2];
}

/// Largest chord rotation |γ_c| [rad] of the bending correction that a solution may have.
///
/// The correction is the trapezoid-rule error of the rotation for a moment varying linearly
/// along the element: a small-rotation-variation device. Measured on a cantilever with rigid EA
/// under a tip force against a 512-element plain solution (2026-12-15, issue 8): at |γ_c| ≈ 0.005
/// the corrected 4-element tip is 5x more accurate than the plain one; at 0.013-0.033 the two
/// are within 15-35 % of each other; at 0.13 the corrected one is 2.3x worse, at 1.3 18x worse,
/// and at |γ_c| of order 10 the chord turns by many radians. Beyond this limit a solve is an
/// error ([`crate::SolveError::MeshTooCoarse`]), never a result.
pub const CHORD_CORRECTION_LIMIT: f64 = 0.05;

/// The chord rotation |γ_c| [rad] of the bending correction at internal force `f` (B).
pub fn chord_correction_angle(k: &ElementConstants, f: &Vector3<f64>) -> f64 {
    correction_shear(k, f).norm()
}

/// The bending-correction shear γ_c = (0, c2 F2, c3 F3) of an element (B).
#[inline]
fn correction_shear<T: Scalar>(k: &ElementConstants, f: &Vector3<T>) -> Vector3<T> {
    let c = &k.chord_correction;
    Vector3::new(f[0] * T::of(c[0]), f[1] * T::of(c[1]), f[2] * T::of(c[2]))
}

/// cos√q − 1, sin√q/√q and their derivatives in q: entire functions of q, by their series
/// near 0 (so complex steps and v = 0 need no square root of zero).
fn chord_functions<T: Scalar>(q: T) -> [T; 4] {
    if q.re().abs() < 1e-2 {
        let c = |k: f64| T::of(k);
        let c1 = q * (c(-0.5) + q * (c(1.0 / 24.0) + q * (c(-1.0 / 720.0) + q * c(1.0 / 40320.0))));
        let s1 = c(1.0)
            + q * (c(-1.0 / 6.0)
                + q * (c(1.0 / 120.0) + q * (c(-1.0 / 5040.0) + q * c(1.0 / 362_880.0))));
        let ds1 = c(-1.0 / 6.0)
            + q * (c(1.0 / 60.0)
                + q * (c(-1.0 / 1680.0) + q * (c(1.0 / 90720.0) + q * c(-1.0 / 6_652_800.0))));
        return [c1, s1, s1 * c(-0.5), ds1];
    }
    let r = q.sqrt();
    let (cos, s1) = (r.cos(), r.sin() / r);
    [
        cos - T::one(),
        s1,
        s1 * T::of(-0.5),
        (cos - s1) / (q * T::of(2.0)),
    ]
}

/// The direction of the element's chord in B, per unit length, in the force compatibility and
/// moment equilibrium (eqs. 3.3-3.4): e1 + γ + g(γ_c), where γ = S11 F + S12 M is the section
/// strain and γ_c the bending-correction shear. The correction (the trapezoid-rule error of the
/// rotation inside the element) turns the chord away from the midpoint tangent; as a rotation,
///   g(v) = (cos|v| − 1) e1 + (sin|v|/|v|) v,
/// it keeps the chord's length, so a member with rigid EA and GA never gets longer than itself,
/// whatever the load. To first order g(v) = v, the shear-flexibility form of the correction,
/// so linear results are unchanged.
pub fn chord_direction<T: Scalar>(gamma: &Vector3<T>, vc: &Vector3<T>) -> Vector3<T> {
    let [c1, s1, _, _] = chord_functions(vc.dot(vc));
    let mut d = gamma + vc * s1;
    d[0] += T::one() + c1;
    d
}

/// dg/dv of [`chord_direction`]'s rotation g(v): e1 (2 dc1/dq v)ᵀ + s1 I + v (2 ds1/dq v)ᵀ.
fn chord_rotation_jacobian(vc: &Vector3<f64>) -> Matrix3<f64> {
    let [_, s1, dc1, ds1] = chord_functions(vc.dot(vc));
    Vector3::x() * (vc * (2.0 * dc1)).transpose()
        + Matrix3::identity() * s1
        + vc * (vc * (2.0 * ds1)).transpose()
}

/// Element residual, eqs. (3.2)-(3.7) with the loads of §3.4, generic over the scalar type.
pub fn residual<T: Scalar>(
    k: &ElementConstants,
    load: &LoadState,
    x: &[T],
    xdot: &[T],
    out: &mut [T],
) {
    debug_assert!(x.len() >= NX && xdot.len() >= NX && out.len() >= NR);
    let (u, theta, f, m, p, h) = (v(x, 0), v(x, 3), v(x, 6), v(x, 9), v(x, 12), v(x, 15));
    let (udot, thetadot, pdot, hdot) = (v(xdot, 0), v(xdot, 3), v(xdot, 12), v(xdot, 15));
    let hl = T::of(0.5 * k.length);
    let cab: Matrix3<T> = mat3(&k.c_ab);
    let (c, cdot) = (theta, thetadot);
    let cm = c_matrix(&c);
    let qm = q_matrix(&c);
    let t = cm.transpose() * cab; // C^aB
    let [s11, s12, s21, s22] = k.s.each_ref().map(mat3::<T>);
    let [m11, m12, m21, m22] = k.minv.each_ref().map(mat3::<T>);
    let gamma = s11 * f + s12 * m;
    let chord = chord_direction(&gamma, &correction_shear(k, &f));
    let kappa = s21 * f + s22 * m;
    let vel = m11 * p + m12 * h;
    let omg = m21 * p + m22 * h;
    let w = qm * cdot; // angular velocity of B relative to a, in a
    let om: Vector3<T> = vec3(&load.frame_angular_velocity);
    let ve: Vector3<T> = vec3(&k.frame_velocity(load));
    let e1 = Vector3::new(T::one(), T::zero(), T::zero());
    // Tdot y = C^T (w × (C^ab y)), from eq. (1.4).
    let tdot = |y: &Vector3<T>| cm.transpose() * w.cross(&(cab * y));

    // Distributed loads (§3.4): end resultants for constant loads are hl * f_a at each end.
    let lam = T::of(load.factor);
    let g: Vector3<T> = vec3(&load.gravity);
    let fa = (vec3::<T>(&k.dead_force) + t * vec3::<T>(&k.follower_force) + g * T::of(k.mu)) * lam;
    let ma = (vec3::<T>(&k.dead_moment)
        + t * vec3::<T>(&k.follower_moment)
        + (t * vec3::<T>(&k.first_moment)).cross(&g))
        * lam;

    let strain_f = (t * chord - cab * e1) * hl;
    let strain_m = q_inverse(&c) * cab * kappa * hl;
    put(out, row::COMPAT_F_START, &(u - strain_f));
    put(out, row::COMPAT_M_START, &(theta - strain_m));
    put(out, row::COMPAT_F_END, &(-u - strain_f));
    put(out, row::COMPAT_M_END, &(-theta - strain_m));
    put(out, row::F_P, &(t * vel - ve - om.cross(&u) - udot));
    put(
        out,
        row::F_H,
        &(omg - t.transpose() * om - k.c_ab.transpose().map(T::of) * w),
    );

    let tf = t * f;
    let tm = t * m;
    let inertia_u = (om.cross(&(t * p)) + tdot(&p) + t * pdot) * hl - fa * hl;
    let inertia_psi =
        (-(t * chord.cross(&f)) + om.cross(&(t * h)) + tdot(&h) + t * hdot + t * vel.cross(&p))
            * hl
            - ma * hl;
    put(out, row::EQ_START, &(-tf + inertia_u));
    put(out, row::EQ_START + 3, &(-tm + inertia_psi));
    put(out, row::EQ_END, &(tf + inertia_u));
    put(out, row::EQ_END + 3, &(tm + inertia_psi));
}

/// Analytic Jacobians of [`residual`]: `a = dR_e/dx_e`, `b = dR_e/dxdot_e` (§3.7, with the
/// rate terms of the rotation derived from eq. (1.4)).
pub fn jacobians(
    k: &ElementConstants,
    load: &LoadState,
    x: &[f64],
    xdot: &[f64],
    a: &mut SMatrix<f64, NR, NX>,
    b: &mut SMatrix<f64, NR, NX>,
) {
    a.fill(0.0);
    b.fill(0.0);
    let (theta, f, m, p, h) = (v(x, 3), v(x, 6), v(x, 9), v(x, 12), v(x, 15));
    let (thetadot, pdot, hdot) = (v(xdot, 3), v(xdot, 12), v(xdot, 15));
    let hl = 0.5 * k.length;
    let cab = k.c_ab;
    let cba = cab.transpose();
    let (c, cdot) = (theta, thetadot);
    let cm = c_matrix(&c);
    let ct = cm.transpose();
    let qm = q_matrix(&c);
    let qinv = q_inverse(&c);
    let (dc, dq, dqi) = (
        c_derivatives(&c),
        q_derivatives(&c),
        q_inverse_derivatives(&c),
    );
    let t = ct * cab;
    let [s11, s12, s21, s22] = k.s;
    let [m11, m12, m21, m22] = k.minv;
    let gamma = s11 * f + s12 * m;
    let vc = correction_shear(k, &f);
    let chord = chord_direction(&gamma, &vc);
    // d(chord)/dF = S11 + (dg/dv) diag(c); d(chord)/dM = S12.
    let chord_f = s11 + chord_rotation_jacobian(&vc) * Matrix3::from_diagonal(&k.chord_correction);
    let kappa = s21 * f + s22 * m;
    let vel = m11 * p + m12 * h;
    let w = qm * cdot;
    let om = load.frame_angular_velocity;
    let omt = skew(&om);
    let lam = load.factor;
    // [T_,theta y]: columns (dC/dc_k)^T C^ab y.
    let t_th = |y: &Vector3<f64>| contract_t(&dc, &(cab * y));
    let dq_cdot = contract(&dq, &cdot);
    // d(Tdot y)/dtheta at fixed thetadot (see module docs of rotation and eq. 1.4).
    let tdot_th = |y: &Vector3<f64>| {
        let z = cab * y;
        let zt = skew(&z);
        contract_t(&dc, &w.cross(&z)) - ct * zt * dq_cdot
    };
    let tdot_mat = ct * skew(&w) * cab;

    let set = |mat: &mut SMatrix<f64, NR, NX>, r: usize, col: usize, blk: &Matrix3<f64>| {
        mat.fixed_view_mut::<3, 3>(r, col).copy_from(blk);
    };
    let eye = Matrix3::identity();

    // Compatibility, eqs. (3.4)-(3.5).
    let df_th = -t_th(&chord) * hl;
    let df_f = -t * chord_f * hl;
    let df_m = -t * s12 * hl;
    let dm_th = -contract(&dqi, &(cab * kappa)) * hl;
    let dm_f = -qinv * cab * s21 * hl;
    let dm_m = -qinv * cab * s22 * hl;
    for (rf, rm, sign) in [
        (row::COMPAT_F_START, row::COMPAT_M_START, 1.0),
        (row::COMPAT_F_END, row::COMPAT_M_END, -1.0),
    ] {
        set(a, rf, var::U, &(eye * sign));
        set(a, rf, var::THETA, &df_th);
        set(a, rf, var::F, &df_f);
        set(a, rf, var::M, &df_m);
        set(a, rm, var::THETA, &(eye * sign + dm_th));
        set(a, rm, var::F, &dm_f);
        set(a, rm, var::M, &dm_m);
    }

    // f_P, eq. (3.6).
    set(a, row::F_P, var::U, &(-omt));
    set(a, row::F_P, var::THETA, &t_th(&vel));
    set(a, row::F_P, var::P, &(t * m11));
    set(a, row::F_P, var::H, &(t * m12));
    set(b, row::F_P, var::U, &(-eye));

    // f_H, eq. (3.7).
    set(
        a,
        row::F_H,
        var::THETA,
        &(-cba * (contract(&dc, &om) + dq_cdot)),
    );
    set(a, row::F_H, var::P, &m21);
    set(a, row::F_H, var::H, &m22);
    set(b, row::F_H, var::THETA, &(-cba * qm));

    // Equilibrium contributions, eqs. (3.2)-(3.3).
    let dfa_th = t_th(&k.follower_force) * lam;
    let dma_th = (t_th(&k.follower_moment) - skew(&load.gravity) * t_th(&k.first_moment)) * lam;
    let du_th_common = (omt * t_th(&p) + tdot_th(&p) + t_th(&pdot) - dfa_th) * hl;
    let du_p = (omt * t + tdot_mat) * hl;
    let ef = chord.cross(&f);
    let dpsi_th_common =
        (-t_th(&ef) + omt * t_th(&h) + tdot_th(&h) + t_th(&hdot) + t_th(&vel.cross(&p)) - dma_th)
            * hl;
    let dpsi_f = -t * (skew(&chord) - skew(&f) * chord_f) * hl;
    let dpsi_m_common = t * skew(&f) * s12 * hl;
    let dpsi_p = t * (skew(&vel) - skew(&p) * m11) * hl;
    let dpsi_h = (omt * t + tdot_mat - t * skew(&p) * m12) * hl;
    for (r, sign) in [(row::EQ_START, -1.0), (row::EQ_END, 1.0)] {
        set(a, r, var::THETA, &(t_th(&f) * sign + du_th_common));
        set(a, r, var::F, &(t * sign));
        set(a, r, var::P, &du_p);
        set(a, r + 3, var::THETA, &(t_th(&m) * sign + dpsi_th_common));
        set(a, r + 3, var::F, &dpsi_f);
        set(a, r + 3, var::M, &(t * sign + dpsi_m_common));
        set(a, r + 3, var::P, &dpsi_p);
        set(a, r + 3, var::H, &dpsi_h);
        set(b, r, var::THETA, &(t_th(&p) * hl));
        set(b, r, var::P, &(t * hl));
        set(b, r + 3, var::THETA, &(t_th(&h) * hl));
        set(b, r + 3, var::H, &(t * hl));
    }
}

/// 3x3 blocks (row group, column group) that can be nonzero in dR_e/dx_e; row groups are
/// 3-row slices of the 30 residual rows, column groups 3-column slices of the 18 unknowns.
pub fn pattern_x() -> Vec<(usize, usize)> {
    let (u, th, f, m, p, h) = (0, 1, 2, 3, 4, 5);
    let mut blocks = Vec::new();
    for r in [0, 2] {
        blocks.extend([(r, u), (r, th), (r, f), (r, m)]);
    }
    for r in [1, 3] {
        blocks.extend([(r, th), (r, f), (r, m)]);
    }
    blocks.extend([(4, u), (4, th), (4, p), (4, h), (5, th), (5, p), (5, h)]);
    for r in [6, 7, 8, 9] {
        blocks.extend([(r, th), (r, f), (r, m), (r, p), (r, h)]);
    }
    blocks
}

/// Blocks that can be nonzero in dR_e/dxdot_e.
pub fn pattern_xdot() -> Vec<(usize, usize)> {
    let (u, th, p, h) = (0, 1, 4, 5);
    let mut blocks = vec![(4, u), (5, th)];
    for r in [6, 7, 8, 9] {
        blocks.extend([(r, th), (r, p), (r, h)]);
    }
    blocks
}

#[cfg(test)]
pub(crate) mod tests_support {
    use nalgebra::Vector3;

    /// A small deterministic generator (xorshift) for reproducible random states.
    pub(crate) struct Rng(u64);
    impl Rng {
        pub(crate) fn new(seed: u64) -> Self {
            Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
        }
        pub(crate) fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
        pub(crate) fn vec3(&mut self, scale: f64) -> Vector3<f64> {
            Vector3::new(self.uniform(), self.uniform(), self.uniform()) * scale
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    use super::tests_support::Rng;

    fn random_constants(rng: &mut Rng) -> ElementConstants {
        use crate::section::{rigid_body_mass, Section};
        let rot = crate::rotation::c_matrix(&rng.vec3(1.5)).transpose();
        let mut kfull = nalgebra::Matrix6::<f64>::zeros();
        for i in 0..6 {
            for j in 0..6 {
                kfull[(i, j)] = rng.uniform();
            }
        }
        let kk = kfull * kfull.transpose() + nalgebra::Matrix6::identity() * 2.0;
        let jcg = Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.05, 0.003, 0.02, 0.003, 0.2);
        let mass = rigid_body_mass(1.3, &Vector3::new(0.0, 0.2, -0.05), &jcg);
        let sec = Section::from_stiffness(kk, mass).unwrap();
        let s = sec.compliance;
        let mi = sec.mass.try_inverse().unwrap();
        let blk = |mm: &nalgebra::Matrix6<f64>, i, j| mm.fixed_view::<3, 3>(i, j).into_owned();
        ElementConstants {
            length: 0.7,
            c_ab: rot,
            midpoint: rng.vec3(2.0),
            s: [blk(&s, 0, 0), blk(&s, 0, 3), blk(&s, 3, 0), blk(&s, 3, 3)],
            // Large enough that |γ_c|² leaves the series branch of the chord rotation.
            chord_correction: Vector3::new(0.0, 0.4, 0.25),
            minv: [
                blk(&mi, 0, 0),
                blk(&mi, 0, 3),
                blk(&mi, 3, 0),
                blk(&mi, 3, 3),
            ],
            mu: 1.3,
            first_moment: Vector3::new(0.0, 0.26, -0.065),
            dead_force: rng.vec3(2.0),
            dead_moment: rng.vec3(2.0),
            follower_force: rng.vec3(2.0),
            follower_moment: rng.vec3(2.0),
        }
    }

    /// Complex-step Jacobian of the element residual: column j = Im R(x + i h e_j) / h.
    fn complex_step(
        k: &ElementConstants,
        load: &LoadState,
        x: &[f64],
        xd: &[f64],
        wrt_rate: bool,
    ) -> SMatrix<f64, NR, NX> {
        let h = 1e-30;
        let mut out = SMatrix::<f64, NR, NX>::zeros();
        for j in 0..NX {
            let mut xc: Vec<Complex64> = x.iter().map(|&r| Complex64::new(r, 0.0)).collect();
            let mut xdc: Vec<Complex64> = xd.iter().map(|&r| Complex64::new(r, 0.0)).collect();
            if wrt_rate {
                xdc[j].im = h;
            } else {
                xc[j].im = h;
            }
            let mut r = vec![Complex64::new(0.0, 0.0); NR];
            residual(k, load, &xc, &xdc, &mut r);
            for i in 0..NR {
                out[(i, j)] = r[i].im / h;
            }
        }
        out
    }

    fn check_state(seed: u64, theta_scale: f64) {
        let mut rng = Rng::new(seed);
        let k = random_constants(&mut rng);
        let load = LoadState {
            factor: 0.8,
            gravity: Vector3::new(0.3, -1.0, -9.8),
            frame_velocity: rng.vec3(3.0),
            frame_angular_velocity: rng.vec3(0.8),
        };
        let mut x = vec![0.0; NX];
        let mut xd = vec![0.0; NX];
        for i in 0..NX {
            x[i] = rng.uniform()
                * if (3..6).contains(&i) {
                    theta_scale
                } else {
                    2.0
                };
            xd[i] = rng.uniform();
        }
        let (mut a, mut b) = (SMatrix::zeros(), SMatrix::zeros());
        jacobians(&k, &load, &x, &xd, &mut a, &mut b);
        let ac = complex_step(&k, &load, &x, &xd, false);
        let bc = complex_step(&k, &load, &x, &xd, true);
        let rel = |m: &SMatrix<f64, NR, NX>, r: &SMatrix<f64, NR, NX>| {
            (m - r).abs().max() / r.abs().max()
        };
        assert!(
            rel(&a, &ac) < 1e-12,
            "dR/dx mismatch {:e} (theta scale {theta_scale})",
            rel(&a, &ac)
        );
        assert!(rel(&b, &bc) < 1e-12, "dR/dxdot mismatch {:e}", rel(&b, &bc));
        // The block patterns must cover every nonzero.
        let covered = |pat: Vec<(usize, usize)>, m: &SMatrix<f64, NR, NX>| {
            for i in 0..NR {
                for j in 0..NX {
                    if m[(i, j)] != 0.0 {
                        assert!(
                            pat.contains(&(i / 3, j / 3)),
                            "entry ({i},{j}) outside the block pattern"
                        );
                    }
                }
            }
        };
        covered(pattern_x(), &ac);
        covered(pattern_xdot(), &bc);
    }

    #[test]
    fn analytic_jacobian_matches_complex_step_small_rotations() {
        for seed in 1..6 {
            check_state(seed, 1.0);
        }
    }

    #[test]
    fn analytic_jacobian_matches_complex_step_beyond_pi() {
        // |c| > 4: parameters outside the principal range (a state between chart switches).
        for seed in 10..16 {
            check_state(seed, 5.0);
        }
    }
}
