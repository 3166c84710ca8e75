//! Peters finite-state airloads on a beam element (theory.md §5.1-5.6).
//!
//! Loads per unit span act at the element midpoint as follower loads in B (eq. 5.7):
//! `f_B = [0, f2, Lc + Lnc]`, `m_B = [M_ref, 0, 0]`, added to both end resultants with ΔL/2
//! (§5.5). The inflow states λ of the element obey eq. (5.8), `A λ̇ + (V2/b) λ − c ẇ = 0`.
//! Velocities are the B-components from the element momenta, and their component rates
//! (the pitfall of §5.1: ẇ uses the rate of V3, with no extra V2 Ω1 term).

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::element::{var, ElementConstants, NX};
use crate::peters::{InflowMatrices, MAX_INFLOW_STATES};
use crate::rotation::{c_derivatives, c_matrix, contract, contract_t};
use crate::scalar::{mat3, Scalar};

/// Airfoil and air data of a lifting element.
#[derive(Debug, Clone, PartialEq)]
pub struct AeroConstants {
    /// Semichord b [m].
    pub semichord: f64,
    /// Distance from the reference axis forward to the mid-chord, d [m] (§5.1).
    pub d: f64,
    /// Distance from the reference axis forward to the aerodynamic centre [m] (b/2 + d for thin airfoils).
    pub ac_arm: f64,
    /// Lift-curve slope a0 [1/rad].
    pub lift_slope: f64,
    /// Lift coefficient at zero effective angle of attack, c_l0 of eq. (5.3).
    pub cl0: f64,
    /// Profile drag coefficient c_d0 of eq. (5.6) (drag acts along -B2).
    pub cd0: f64,
    /// Moment coefficient about the aerodynamic centre.
    pub cm0: f64,
    /// Leading-edge suction efficiency η: fraction of the thin-airfoil suction force kept in f2
    /// (1 = full suction, 0 = none).
    pub suction: f64,
    /// Distance from the reference axis aft to the point whose upwash drives the suction [m]:
    /// -d (mid-chord, the thin-airfoil suction) or b/2 - d (3/4-chord, f2 = Lc·αe of eq. 5.6).
    pub suction_point: f64,
    /// Peters inflow matrices A, b, c of eq. (5.8); their size is the number of inflow states.
    pub inflow: InflowMatrices,
    /// Trailing-edge flap increments (table form, §5.4), if the element has a flap.
    pub flap: Option<FlapCoefficients>,
}

/// Flap increments per radian of deflection δ (positive trailing edge down), theory.md
/// eqs. (5.3), (5.5), (5.6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlapCoefficients {
    /// Lift coefficient per radian, c_lδ.
    pub cl_delta: f64,
    /// Moment coefficient (about the aerodynamic centre) per radian, c_mδ.
    pub cm_delta: f64,
    /// Drag coefficient per radian of |δ|, c_dδ.
    pub cd_delta: f64,
}

/// Width of the smooth |δ| of the flap drag [rad]: |δ| ≈ √(δ² + ε²) − ε, so that Newton sees a
/// smooth residual when δ is a trim unknown (theory.md §5.2, note to eq. 5.6). Differs from |δ|
/// by less than ε = 1e-3 rad (0.06°).
pub const FLAP_DRAG_SMOOTHING: f64 = 1e-3;

/// The air's own velocity at an element (a gust, [`crate::aero::gust`]): w and its rate ẇ,
/// a-components [m/s, m/s²]. The section sees the relative velocity V − Tᵀw and the relative
/// acceleration V̇ − Tᵀẇ in B (T: B to a). The term Ṫᵀw of the exact component rate (the section
/// turning in the gust, of order Ω w) is left out, as in the finite-state gust models of
/// Peters' school (docs/theory-notes.md, gusts); the Jacobians are those of this residual.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GustVelocity {
    /// Air velocity w (a) [m/s].
    pub w: Vector3<f64>,
    /// Its rate ẇ (a) [m/s²].
    pub wdot: Vector3<f64>,
}

impl GustVelocity {
    /// The discrete gust and the turbulence of `inputs`, added, at the undeformed point `at` (a)
    /// at the inputs' time.
    pub fn at(inputs: &crate::system::Inputs, at: &Vector3<f64>) -> Self {
        let mut out = Self::default();
        if let Some(g) = &inputs.gust {
            let (w, wdot) = g.velocity(inputs.time, at, &inputs.flight);
            out.w += w;
            out.wdot += wdot;
        }
        if let Some(t) = &inputs.turbulence {
            let (w, wdot) = t.velocity(inputs.time, at, &inputs.flight);
            out.w += w;
            out.wdot += wdot;
        }
        out
    }

    fn is_still(&self) -> bool {
        self.w == Vector3::zeros() && self.wdot == Vector3::zeros()
    }
}

/// The motion of a section relative to the air, in B: the rotation T (B to a) and V − Tᵀw, Ω,
/// V̇ − Tᵀẇ, Ω̇ from the element's momenta and their rates (§5.1, a gust as in [`GustVelocity`]).
#[derive(Clone, Copy)]
pub(crate) struct RelativeMotion<T: Scalar> {
    /// T = C(θ)ᵀ C^ab, B-components to a-components.
    pub t: Matrix3<T>,
    /// Velocity relative to the air, V − Tᵀw.
    pub vel: Vector3<T>,
    /// Angular velocity Ω.
    pub omg: Vector3<T>,
    /// Component rate of the relative velocity, V̇ − Tᵀẇ.
    pub veld: Vector3<T>,
    /// Component rate Ω̇.
    pub omgd: Vector3<T>,
}

impl<T: Scalar> RelativeMotion<T> {
    /// From the element unknowns `x`, their rates `xdot` and the gust at the element.
    pub(crate) fn of(k: &ElementConstants, x: &[T], xdot: &[T], gust: &GustVelocity) -> Self {
        let [m11, m12, m21, m22] = k.minv.each_ref().map(mat3::<T>);
        let (p, h, pd, hd) = (v(x, var::P), v(x, var::H), v(xdot, var::P), v(xdot, var::H));
        let t = c_matrix(&v(x, var::THETA)).transpose() * mat3::<T>(&k.c_ab);
        // Velocities relative to the air: minus the gust, resolved in B.
        let to_b = |w: &Vector3<f64>| t.transpose() * w.map(T::of);
        Self {
            vel: m11 * p + m12 * h - to_b(&gust.w),
            omg: m21 * p + m22 * h,
            veld: m11 * pd + m12 * hd - to_b(&gust.wdot),
            omgd: m21 * pd + m22 * hd,
            t,
        }
    }

    /// The upwash at the 3/4-chord point, w = −V3 + Ω1 e_3/4 (§5.1), relative to the air.
    pub(crate) fn upwash(&self, a: &AeroConstants) -> T {
        -self.vel[2] + self.omg[0] * T::of(a.e34())
    }

    /// Its component rate ẇ = −V̇3 + Ω̇1 e_3/4.
    pub(crate) fn upwash_rate(&self, a: &AeroConstants) -> T {
        -self.veld[2] + self.omgd[0] * T::of(a.e34())
    }
}

/// The smooth |δ| of the flap drag and its derivative.
fn smooth_abs<T: Scalar>(delta: T) -> (T, T) {
    let eps = T::of(FLAP_DRAG_SMOOTHING);
    let root = (delta * delta + eps * eps).sqrt();
    (root - eps, delta / root)
}

impl AeroConstants {
    /// The constants of an airfoil of the model (theory.md §5.1-5.2): semichord, the offsets d,
    /// ac arm and suction point from the chord fractions, the Peters matrices of
    /// `inflow_states` states (0: quasi-steady) and the flap increments if it has a flap.
    pub fn of(af: &crate::model::Airfoil, inflow_states: usize) -> Self {
        let b = 0.5 * af.chord;
        let d = (af.reference_axis - 0.5) * af.chord;
        Self {
            semichord: b,
            d,
            ac_arm: (af.reference_axis - af.aerodynamic_centre) * af.chord,
            lift_slope: af.lift_slope,
            cl0: af.cl0,
            cd0: af.cd0,
            cm0: af.cm0,
            suction: af.suction_efficiency,
            suction_point: match af.suction_upwash {
                crate::model::SuctionUpwash::MidChord => -d,
                crate::model::SuctionUpwash::ThreeQuarterChord => 0.5 * b - d,
            },
            inflow: InflowMatrices::new(inflow_states),
            flap: af.flap.as_ref().map(|f| FlapCoefficients {
                cl_delta: f.cl_delta,
                cm_delta: f.cm_delta,
                cd_delta: f.cd_delta,
            }),
        }
    }

    /// Number of inflow states.
    pub fn states(&self) -> usize {
        self.inflow.b.len()
    }

    /// Distance from the reference axis aft to the 3/4-chord point, b/2 - d.
    pub(crate) fn e34(&self) -> f64 {
        0.5 * self.semichord - self.d
    }
}

#[inline]
fn v<T: Scalar>(x: &[T], i: usize) -> Vector3<T> {
    Vector3::new(x[i], x[i + 1], x[i + 2])
}

/// Section loads (f_B, m_B) per unit span from B-frame velocities, their rates, λ0 and the flap
/// deflection δ (ignored without a flap), eqs. 5.2-5.7.
#[allow(clippy::too_many_arguments)]
pub fn section_loads<T: Scalar>(
    a: &AeroConstants,
    density: f64,
    vel: &Vector3<T>,
    omg: &Vector3<T>,
    veld: &Vector3<T>,
    omgd: &Vector3<T>,
    lambda0: T,
    delta: T,
) -> (Vector3<T>, Vector3<T>) {
    let (b, d) = (a.semichord, a.d);
    let rho = T::of(density);
    let pi = T::of(std::f64::consts::PI);
    let v2 = vel[1];
    let w = -vel[2] + omg[0] * T::of(a.e34());
    let s = w - lambda0;
    // Flap increments of the lift, moment and drag coefficients (eqs. 5.3, 5.5, 5.6).
    let (cl, cm, cd) = match &a.flap {
        Some(f) => (
            T::of(a.cl0) + delta * T::of(f.cl_delta),
            T::of(a.cm0) + delta * T::of(f.cm_delta),
            T::of(a.cd0) + smooth_abs(delta).0 * T::of(f.cd_delta),
        ),
        None => (T::of(a.cl0), T::of(a.cm0), T::of(a.cd0)),
    };
    let lc = rho * T::of(b) * v2 * (s * T::of(a.lift_slope) + v2 * cl);
    let lnc = pi * rho * T::of(b * b) * (-veld[2] - omgd[0] * T::of(d));
    let mref = lc * T::of(a.ac_arm)
        + pi * rho
            * T::of(b * b)
            * (-veld[2] * T::of(d)
                - v2 * omg[0] * T::of(0.5 * b)
                - omgd[0] * T::of(b * b / 8.0 + d * d))
        + rho * T::of(2.0 * b * b) * v2 * v2 * cm;
    // Leading-edge suction: ρ b a0 (w_s − λ0)² with w_s the upwash at `suction_point`; with the
    // mid-chord point this is Garrick's unsteady suction (docs/theory-notes.md). Without pitch
    // rate it equals the lift tilt Lc·αe.
    let ss = -vel[2] + omg[0] * T::of(a.suction_point) - lambda0;
    let tilt = (rho * T::of(b) * ss * (ss * T::of(a.lift_slope) + v2 * cl)) * T::of(a.suction);
    let f2 = tilt - rho * T::of(b) * cd * v2 * v2;
    (
        Vector3::new(T::zero(), f2, lc + lnc),
        Vector3::new(mref, T::zero(), T::zero()),
    )
}

/// Aerodynamic residual contributions of one element, generic over the scalar type.
///
/// Subtracts λ_load · ΔL/2 · T f_B and λ_load · ΔL/2 · T m_B from both end equilibrium contributions in `eq`
/// (the 12 rows `f_u^-, f_psi^-, f_u^+, f_psi^+`, i.e. element rows 18..30), and writes the
/// inflow residual (5.8) into `inflow`.
#[allow(clippy::too_many_arguments)]
pub fn residual<T: Scalar>(
    k: &ElementConstants,
    a: &AeroConstants,
    load_factor: f64,
    density: f64,
    x: &[T],
    xdot: &[T],
    lambda: &[T],
    lambdadot: &[T],
    delta: T,
    gust: &GustVelocity,
    eq: &mut [T],
    inflow: &mut [T],
) {
    let n = a.states();
    let motion = RelativeMotion::of(k, x, xdot, gust);
    let RelativeMotion {
        t,
        vel,
        omg,
        veld,
        omgd,
    } = motion;
    let mut lambda0 = T::zero();
    for (l, bi) in lambda.iter().zip(a.inflow.b.iter()) {
        lambda0 += *l * T::of(0.5 * bi);
    }
    let (fb, mb) = section_loads(a, density, &vel, &omg, &veld, &omgd, lambda0, delta);
    let hl = T::of(0.5 * k.length * load_factor);
    let fa = t * fb * hl;
    let ma = t * mb * hl;
    for o in [0, 6] {
        for i in 0..3 {
            eq[o + i] -= fa[i];
            eq[o + 3 + i] -= ma[i];
        }
    }
    let wdot = motion.upwash_rate(a);
    let v2b = vel[1] / T::of(a.semichord);
    for (i, out) in inflow.iter_mut().enumerate().take(n) {
        let mut r = lambda[i] * v2b - wdot * T::of(a.inflow.c[i]);
        for (j, ld) in lambdadot.iter().enumerate().take(n) {
            r += *ld * T::of(a.inflow.a[(i, j)]);
        }
        *out = r;
    }
}

/// Analytic Jacobians of [`residual`] (§5.6). Equilibrium rows are the 12 rows of `eq`,
/// columns the 18 element unknowns (`eq_x`, `eq_xdot`) or the inflow states (`eq_lambda`);
/// inflow rows likewise.
///
/// Fixed-size, so that filling them allocates nothing: the inflow blocks hold room for
/// [`MAX_INFLOW_STATES`] states, of which the first `n` ([`AeroJacobians::states`]) are used;
/// the rest stay zero.
#[derive(Debug, Clone, PartialEq)]
pub struct AeroJacobians {
    /// d(eq)/dx (12 x 18): the load terms -ΔL/2 T f_B, -ΔL/2 T m_B (a-components) with respect
    /// to θ (through T) and to P, H (through V, Ω).
    pub eq_x: SMatrix<f64, 12, NX>,
    /// d(eq)/dẋ (12 x 18): apparent-mass terms, through the rates of P, H (V̇3, Ω̇1 in Lnc, M_ref).
    pub eq_xdot: SMatrix<f64, 12, NX>,
    /// d(eq)/dλ (12 x n): the inflow enters the loads through λ0 = ½ bᵀ λ.
    pub eq_lambda: SMatrix<f64, 12, MAX_INFLOW_STATES>,
    /// d(inflow)/dx (n x 18): the λ V2/b term of eq. (5.8) through P, H (zero at λ = 0).
    pub inflow_x: SMatrix<f64, MAX_INFLOW_STATES, NX>,
    /// d(inflow)/dẋ (n x 18): the forcing -c ẇ_3/4 of eq. (5.8) through the rates of P, H.
    pub inflow_xdot: SMatrix<f64, MAX_INFLOW_STATES, NX>,
    /// d(inflow)/dλ (n x n): (V2/b) I, eq. (5.8).
    pub inflow_lambda: SMatrix<f64, MAX_INFLOW_STATES, MAX_INFLOW_STATES>,
    /// d(inflow)/dλ̇ (n x n): the Peters matrix A, eq. (5.8).
    pub inflow_lambdadot: SMatrix<f64, MAX_INFLOW_STATES, MAX_INFLOW_STATES>,
    /// d(eq)/dδ (12): the flap increments of the loads (zero without a flap).
    pub eq_delta: nalgebra::SVector<f64, 12>,
    /// Inflow states in use.
    n: usize,
}

impl AeroJacobians {
    /// All-zero Jacobians for an element with `n` inflow states.
    ///
    /// # Panics
    /// If `n` exceeds [`MAX_INFLOW_STATES`] (a [`crate::system::System`] refuses such a model
    /// when it is built).
    pub fn zeros(n: usize) -> Self {
        assert!(
            n <= MAX_INFLOW_STATES,
            "{n} inflow states: the Peters airloads take at most {MAX_INFLOW_STATES}"
        );
        Self {
            eq_x: SMatrix::zeros(),
            eq_xdot: SMatrix::zeros(),
            eq_lambda: SMatrix::zeros(),
            inflow_x: SMatrix::zeros(),
            inflow_xdot: SMatrix::zeros(),
            inflow_lambda: SMatrix::zeros(),
            inflow_lambdadot: SMatrix::zeros(),
            eq_delta: nalgebra::SVector::zeros(),
            n,
        }
    }

    /// The number of inflow states the inflow blocks use.
    pub fn states(&self) -> usize {
        self.n
    }
}

/// Fill the analytic aerodynamic Jacobians at a state (`out` made by [`AeroJacobians::zeros`]
/// for `a`'s number of inflow states).
///
/// # Panics
/// If `out` was made for another number of inflow states.
#[allow(clippy::too_many_arguments)]
pub fn jacobians(
    k: &ElementConstants,
    a: &AeroConstants,
    load_factor: f64,
    density: f64,
    x: &[f64],
    xdot: &[f64],
    lambda: &[f64],
    delta: f64,
    gust: &GustVelocity,
    out: &mut AeroJacobians,
) {
    let n = a.states();
    assert_eq!(
        out.n, n,
        "AeroJacobians made for {} inflow states, the airfoil has {n}",
        out.n
    );
    let [m11, m12, m21, m22] = k.minv;
    let (p, h, pd, hd) = (v(x, var::P), v(x, var::H), v(xdot, var::P), v(xdot, var::H));
    let c = v(x, var::THETA);
    let t = c_matrix(&c).transpose() * k.c_ab;
    let vel = m11 * p + m12 * h - t.tr_mul(&gust.w);
    let omg = m21 * p + m22 * h;
    let veld = m11 * pd + m12 * hd - t.tr_mul(&gust.wdot);
    let omgd = m21 * pd + m22 * hd;
    let lambda0: f64 = (0..n).map(|i| 0.5 * a.inflow.b[i] * lambda[i]).sum();
    let (fb, mb) = section_loads(a, density, &vel, &omg, &veld, &omgd, lambda0, delta);
    let (b, d, e34) = (a.semichord, a.d, a.e34());
    let (cl, cm, cd, dcl, dcm, dcd) = match &a.flap {
        Some(f) => {
            let (abs, dabs) = smooth_abs(delta);
            (
                a.cl0 + f.cl_delta * delta,
                a.cm0 + f.cm_delta * delta,
                a.cd0 + f.cd_delta * abs,
                f.cl_delta,
                f.cm_delta,
                f.cd_delta * dabs,
            )
        }
        None => (a.cl0, a.cm0, a.cd0, 0.0, 0.0, 0.0),
    };
    let rho = density;
    let pib2 = std::f64::consts::PI * rho * b * b;
    let v2 = vel[1];
    let s = -vel[2] + e34 * omg[0] - lambda0;
    // Partials of (f2, Lc + Lnc, M_ref) with respect to V2, the upwash minus λ0 (for f2: at the
    // suction point), and the direct terms.
    let dlc_dv2 = rho * b * (a.lift_slope * s + 2.0 * cl * v2);
    let dlc_ds = rho * b * v2 * a.lift_slope;
    let on = a.suction;
    let ss = -vel[2] + a.suction_point * omg[0] - lambda0;
    let df2_ds = on * rho * b * (2.0 * a.lift_slope * ss + cl * v2);
    let df2_dv2 = on * rho * b * cl * ss - 2.0 * rho * b * v2 * cd;
    let dm_dv2 = a.ac_arm * dlc_dv2 - pib2 * 0.5 * b * omg[0] + 4.0 * rho * b * b * v2 * cm;
    // d(f2, Lc, M_ref)/dδ, the flap column.
    let dlc_dd = rho * b * v2 * v2 * dcl;
    let dy_dd = nalgebra::Vector6::new(
        0.0,
        on * rho * b * ss * v2 * dcl - rho * b * v2 * v2 * dcd,
        dlc_dd,
        a.ac_arm * dlc_dd + 2.0 * rho * b * b * v2 * v2 * dcm,
        0.0,
        0.0,
    );
    let dm_ds = a.ac_arm * dlc_ds;
    let dm_dom1 = -pib2 * 0.5 * b * v2;
    // y = [f_B; m_B] as functions of z = [V; Omega] (6), zdot (6), lambda (n).
    let mut yz = SMatrix::<f64, 6, 6>::zeros();
    let mut yzd = SMatrix::<f64, 6, 6>::zeros();
    for (r, dv2, dsv, arm) in [
        (1, df2_dv2, df2_ds, a.suction_point),
        (2, dlc_dv2, dlc_ds, e34),
        (3, dm_dv2, dm_ds, e34),
    ] {
        yz[(r, 1)] = dv2;
        yz[(r, 2)] = -dsv;
        yz[(r, 3)] = arm * dsv;
    }
    yz[(3, 3)] += dm_dom1;
    yzd[(2, 2)] = -pib2;
    yzd[(2, 3)] = -pib2 * d;
    yzd[(3, 2)] = -pib2 * d;
    yzd[(3, 3)] = -pib2 * (b * b / 8.0 + d * d);
    let mut g = SMatrix::<f64, 6, 6>::zeros(); // z = G [P; H]
    g.fixed_view_mut::<3, 3>(0, 0).copy_from(&m11);
    g.fixed_view_mut::<3, 3>(0, 3).copy_from(&m12);
    g.fixed_view_mut::<3, 3>(3, 0).copy_from(&m21);
    g.fixed_view_mut::<3, 3>(3, 3).copy_from(&m22);
    let mut tt = SMatrix::<f64, 6, 6>::zeros();
    tt.fixed_view_mut::<3, 3>(0, 0).copy_from(&t);
    tt.fixed_view_mut::<3, 3>(3, 3).copy_from(&t);
    let hl = 0.5 * k.length * load_factor;
    let dc = c_derivatives(&c);
    let t_th = |y: &Vector3<f64>| -> Matrix3<f64> { contract_t(&dc, &(k.c_ab * y)) };
    let e_th_f = -t_th(&fb) * hl;
    let e_th_m = -t_th(&mb) * hl;
    let e_ph = -(tt * yz * g) * hl;
    let e_d = -(tt * dy_dd) * hl;
    for o in [0, 6] {
        for i in 0..6 {
            out.eq_delta[o + i] = e_d[i];
        }
    }
    let e_phd = -(tt * yzd * g) * hl;
    out.eq_x.fill(0.0);
    out.eq_xdot.fill(0.0);
    for o in [0, 6] {
        out.eq_x
            .fixed_view_mut::<3, 3>(o, var::THETA)
            .copy_from(&e_th_f);
        out.eq_x
            .fixed_view_mut::<3, 3>(o + 3, var::THETA)
            .copy_from(&e_th_m);
        out.eq_x.fixed_view_mut::<6, 6>(o, var::P).copy_from(&e_ph);
        out.eq_xdot
            .fixed_view_mut::<6, 6>(o, var::P)
            .copy_from(&e_phd);
    }
    // The gust, Tᵀw = c_abᵀ C(θ) w in the relative velocities: d(Tᵀw)/dθ = c_abᵀ [C_,θ w].
    let (gv, gvd) = if gust.is_still() {
        (Matrix3::zeros(), Matrix3::zeros())
    } else {
        (
            k.c_ab.transpose() * contract(&dc, &gust.w),
            k.c_ab.transpose() * contract(&dc, &gust.wdot),
        )
    };
    if !gust.is_still() {
        // y depends on θ through V (−gv) and V̇ (−gvd): dy/dθ = −(yz_V gv + yzd_V gvd).
        let dy_dth: SMatrix<f64, 6, 3> =
            -(yz.fixed_view::<6, 3>(0, 0) * gv + yzd.fixed_view::<6, 3>(0, 0) * gvd);
        let e = -(tt * dy_dth) * hl;
        for o in [0, 6] {
            let mut block = out.eq_x.fixed_view_mut::<6, 3>(o, var::THETA);
            block += e;
        }
    }
    // d y / d lambda_j = dy/ds * (-b_j / 2), rows f2, Lc, M_ref.
    let dyds = Vector3::new(df2_ds, dlc_ds, dm_ds);
    for j in 0..n {
        let col6 = nalgebra::Vector6::new(0.0, dyds[0], dyds[1], dyds[2], 0.0, 0.0)
            * (-0.5 * a.inflow.b[j]);
        let e = -(tt * col6) * hl;
        for o in [0, 6] {
            for i in 0..6 {
                out.eq_lambda[(o + i, j)] = e[i];
            }
        }
    }
    // Inflow rows: A lambdadot + (V2/b) lambda - c wdot.
    out.inflow_x.fill(0.0);
    out.inflow_xdot.fill(0.0);
    out.inflow_lambda.fill(0.0);
    let dv2_dph = g.row(1);
    let dwdot_dphd = g.row(3) * e34 - g.row(2);
    for (i, li) in lambda.iter().enumerate().take(n) {
        for jj in 0..6 {
            out.inflow_x[(i, var::P + jj)] = li / b * dv2_dph[jj];
            out.inflow_xdot[(i, var::P + jj)] = -a.inflow.c[i] * dwdot_dphd[jj];
        }
        out.inflow_lambda[(i, i)] = v2 / b;
        // The gust in V2 (−gv row 2) and in ẇ = −V̇3 + ... (+gvd row 3).
        for jj in 0..3 {
            out.inflow_x[(i, var::THETA + jj)] =
                -li / b * gv[(1, jj)] - a.inflow.c[i] * gvd[(2, jj)];
        }
    }
    out.inflow_lambdadot
        .view_mut((0, 0), (n, n))
        .copy_from(&a.inflow.a);
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use num_complex::Complex64;

    /// Air density of the tests [kg/m^3].
    const RHO: f64 = 0.0889;

    pub(crate) fn constants() -> (ElementConstants, AeroConstants) {
        let sec = crate::presets::patil_wing_section();
        let mut mass = sec.mass;
        mass[(1, 5)] = 0.02; // couple the momenta (c.g. offset) so every chain-rule term is exercised
        mass[(5, 1)] = 0.02;
        mass[(2, 4)] = -0.03;
        mass[(4, 2)] = -0.03;
        let mi = mass.try_inverse().unwrap();
        let blk = |i, j| mi.fixed_view::<3, 3>(i, j).into_owned();
        let rot = c_matrix(&Vector3::new(0.2, -0.4, 0.3)).transpose();
        let k = ElementConstants {
            length: 2.0,
            c_ab: rot,
            midpoint: Vector3::zeros(),
            s: [Matrix3::zeros(); 4],
            chord_correction: Vector3::zeros(),
            minv: [blk(0, 0), blk(0, 3), blk(3, 0), blk(3, 3)],
            mu: 0.75,
            first_moment: Vector3::zeros(),
            dead_force: Vector3::zeros(),
            dead_moment: Vector3::zeros(),
            follower_force: Vector3::zeros(),
            follower_moment: Vector3::zeros(),
        };
        let a = AeroConstants {
            semichord: 0.5,
            d: 0.1,
            ac_arm: 0.3,
            lift_slope: 6.0,
            cl0: 0.2,
            cd0: 0.01,
            cm0: -0.05,
            suction: 0.9,
            suction_point: -0.1, // mid-chord (d = 0.1 forward of the reference axis)
            inflow: InflowMatrices::new(4),
            flap: Some(FlapCoefficients {
                cl_delta: 2.5,
                cm_delta: -0.35,
                cd_delta: 0.15,
            }),
        };
        (k, a)
    }

    #[test]
    fn analytic_aero_jacobians_match_complex_step() {
        // In still air and in a gust (w and ẇ in every direction, which makes θ enter the
        // relative velocities).
        let gusts = [
            GustVelocity::default(),
            GustVelocity {
                w: Vector3::new(0.3, -0.5, 1.2),
                wdot: Vector3::new(0.1, 0.4, -2.0),
            },
        ];
        for gust in gusts {
            analytic_aero_jacobians_match_complex_step_in(&gust);
        }
    }

    #[allow(clippy::needless_range_loop)] // matrix entries indexed by row and column
    fn analytic_aero_jacobians_match_complex_step_in(gust: &GustVelocity) {
        let (k, a) = constants();
        let n = a.states();
        let mut rng = crate::element::tests_support::Rng::new(7);
        let x: Vec<f64> = (0..NX)
            .map(|i| rng.uniform() * if i >= 12 { 10.0 } else { 1.0 })
            .collect();
        let xd: Vec<f64> = (0..NX).map(|_| rng.uniform()).collect();
        let lam: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
        let lamd: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
        let mut jac = AeroJacobians::zeros(n);
        let delta = 0.07;
        jacobians(&k, &a, 0.8, RHO, &x, &xd, &lam, delta, gust, &mut jac);
        let cplx = |v: &[f64]| {
            v.iter()
                .map(|&r| Complex64::new(r, 0.0))
                .collect::<Vec<_>>()
        };
        let h = 1e-30;
        let eval_d =
            |x: &[Complex64], xd: &[Complex64], l: &[Complex64], ld: &[Complex64], d: Complex64| {
                let mut eq = vec![Complex64::new(0.0, 0.0); 12];
                let mut inf = vec![Complex64::new(0.0, 0.0); n];
                residual(&k, &a, 0.8, RHO, x, xd, l, ld, d, gust, &mut eq, &mut inf);
                (eq, inf)
            };
        let eval = |x: &[Complex64], xd: &[Complex64], l: &[Complex64], ld: &[Complex64]| {
            eval_d(x, xd, l, ld, Complex64::new(delta, 0.0))
        };
        let mut worst = 0.0f64;
        let mut check = |an: f64, cs: f64, scale: f64| worst = worst.max((an - cs).abs() / scale);
        for j in 0..NX {
            for rate in [false, true] {
                let (mut xc, mut xdc) = (cplx(&x), cplx(&xd));
                if rate {
                    xdc[j].im = h
                } else {
                    xc[j].im = h
                }
                let (eq, inf) = eval(&xc, &xdc, &cplx(&lam), &cplx(&lamd));
                for i in 0..12 {
                    let an = if rate {
                        jac.eq_xdot[(i, j)]
                    } else {
                        jac.eq_x[(i, j)]
                    };
                    check(an, eq[i].im / h, 1.0);
                }
                for i in 0..n {
                    let an = if rate {
                        jac.inflow_xdot[(i, j)]
                    } else {
                        jac.inflow_x[(i, j)]
                    };
                    check(an, inf[i].im / h, 1.0);
                }
            }
        }
        for j in 0..n {
            for rate in [false, true] {
                let (mut l, mut ld) = (cplx(&lam), cplx(&lamd));
                if rate {
                    ld[j].im = h
                } else {
                    l[j].im = h
                }
                let (eq, inf) = eval(&cplx(&x), &cplx(&xd), &l, &ld);
                if !rate {
                    for i in 0..12 {
                        check(jac.eq_lambda[(i, j)], eq[i].im / h, 1.0);
                    }
                }
                for i in 0..n {
                    let an = if rate {
                        jac.inflow_lambdadot[(i, j)]
                    } else {
                        jac.inflow_lambda[(i, j)]
                    };
                    check(an, inf[i].im / h, 1.0 + an.abs());
                }
            }
        }
        // The flap column, at a deflection of either sign and near zero (smoothed |δ|).
        for d in [delta, -0.03, 2e-4] {
            jacobians(&k, &a, 0.8, RHO, &x, &xd, &lam, d, gust, &mut jac);
            let (eq, _) = eval_d(
                &cplx(&x),
                &cplx(&xd),
                &cplx(&lam),
                &cplx(&lamd),
                Complex64::new(d, h),
            );
            for i in 0..12 {
                check(jac.eq_delta[i], eq[i].im / h, 1.0);
            }
        }
        assert!(jac.eq_delta.norm() > 1e-3, "the flap column is exercised");
        assert!(worst < 1e-10, "worst mismatch {worst:e}");
    }

    #[test]
    fn flap_increments_are_the_table_values() {
        // Steady flow, no inflow, no pitch rate: a deflection δ adds ρ b U² c_lδ δ to the lift
        // (eq. 5.3), 2 ρ b² U² c_mδ δ + ac_arm ΔL to M_ref (eq. 5.5) and −ρ b U² c_dδ |δ| to f2
        // (eq. 5.6, |δ| smoothed by at most ε).
        let (_, mut a) = constants();
        a.suction = 0.0;
        let vel = Vector3::new(0.0, 30.0, -1.0);
        let z = Vector3::zeros();
        let (f0, m0) = section_loads(&a, RHO, &vel, &z, &z, &z, 0.0, 0.0);
        let d = 0.1;
        let (f1, m1) = section_loads(&a, RHO, &vel, &z, &z, &z, 0.0, d);
        let (b, q) = (a.semichord, RHO * 900.0);
        let lift = q * b * 2.5 * d;
        assert!((f1[2] - f0[2] - lift).abs() < 1e-12 * lift);
        let moment = a.ac_arm * lift + 2.0 * q * b * b * (-0.35) * d;
        assert!((m1[0] - m0[0] - moment).abs() < 1e-12);
        let drag = q * b * 0.15 * d;
        let dd = f0[1] - f1[1];
        assert!(dd < drag && dd > drag - q * b * 0.15 * FLAP_DRAG_SMOOTHING);
        // No flap: the deflection does nothing.
        a.flap = None;
        assert_eq!(
            section_loads(&a, RHO, &vel, &z, &z, &z, 0.0, d),
            section_loads(&a, RHO, &vel, &z, &z, &z, 0.0, 0.0)
        );
    }

    #[test]
    fn quasi_steady_lift_is_the_strip_theory_value() {
        // Steady flight at angle of attack alpha, no inflow: Lc = rho b U^2 a0 sin(alpha) (eq. 5.3).
        let (_, mut a) = constants();
        a.cl0 = 0.0;
        a.cd0 = 0.0;
        a.cm0 = 0.0;
        a.suction = 1.0;
        let (u, alpha): (f64, f64) = (30.0, 0.05);
        let vel = Vector3::new(0.0, u * alpha.cos(), -u * alpha.sin());
        let z = Vector3::zeros();
        let (f, m) = section_loads(&a, RHO, &vel, &z, &z, &z, 0.0, 0.0);
        let lc = RHO * a.semichord * u * alpha.cos() * a.lift_slope * u * alpha.sin();
        assert!((f[2] - lc).abs() < 1e-12 * lc);
        assert!((m[0] - a.ac_arm * lc).abs() < 1e-12 * lc);
        // full leading-edge suction: f2 = Lc * alpha_e; with efficiency 0 only the (zero) drag is left
        assert!((f[1] - lc * (alpha.tan())).abs() < 1e-12 * lc);
        a.suction = 0.0;
        assert_eq!(section_loads(&a, RHO, &vel, &z, &z, &z, 0.0, 0.0).0[1], 0.0);
    }

    #[test]
    fn suction_is_garricks_thin_airfoil_value() {
        // Garrick (1936, NACA Rep. 567): leading-edge suction S = π ρ b [ (2 C Q − b α̇) / √2 ]²
        // with Q the 3/4-chord upwash; with Peters' inflow C Q = Q − λ0. For a0 = 2π this is
        // ρ b a0 (w_mid − λ0)², w_mid = Q − (b/2) α̇ the mid-chord upwash. Pitch rate included.
        let (_, mut a) = constants();
        a.lift_slope = 2.0 * std::f64::consts::PI;
        a.cl0 = 0.0;
        a.cd0 = 0.0;
        a.suction = 1.0;
        let (b, d) = (a.semichord, a.d);
        let vel = Vector3::new(0.3, 28.0, -1.7);
        let omg = Vector3::new(0.9, -0.2, 0.1);
        let z = Vector3::zeros();
        let lambda0 = 0.4;
        let q = -vel[2] + (0.5 * b - d) * omg[0];
        let pi = std::f64::consts::PI;
        let garrick = pi * RHO * b * (2.0 * (q - lambda0) - b * omg[0]).powi(2) / 2.0;
        let (f, _) = section_loads(&a, RHO, &vel, &omg, &z, &z, lambda0, 0.0);
        assert!(
            (f[1] - garrick).abs() < 1e-12 * garrick,
            "{} vs {garrick}",
            f[1]
        );
        // The 3/4-chord point instead gives the lift tilt Lc·αe, which differs under pitch rate.
        a.suction_point = 0.5 * b - d;
        let (f34, _) = section_loads(&a, RHO, &vel, &omg, &z, &z, lambda0, 0.0);
        let tilt = f34[2] * (q - lambda0) / vel[1];
        assert!((f34[1] - tilt).abs() < 1e-12 * tilt);
        assert!((f34[1] - garrick).abs() > 0.1 * garrick);
        // Independent check: pitch about the mid-chord with no mid-chord wash left after the
        // inflow (w_mid = λ0). Thin-airfoil theory then has no leading-edge singularity, so no
        // suction, although the 3/4-chord wash and the lift are not zero.
        a.suction_point = -d;
        let omg = Vector3::new(2.0, 0.0, 0.0);
        let vel = Vector3::new(0.0, 28.0, -(lambda0 + d * omg[0]));
        let (f, _) = section_loads(&a, RHO, &vel, &omg, &z, &z, lambda0, 0.0);
        assert!(f[1].abs() < 1e-14, "suction {}", f[1]);
        assert!(f[2].abs() > 0.1, "lift {}", f[2]);
    }
}
