//! Wiener-Milenkovic rotation parameters (theory.md §1.3).
//!
//! `C(c)` is the *passive* rotation of eq. (1.2): for a small rotation vector phi, C ≈ I - phi~.
//! The states are WM parameters themselves. Any rotation has two sets of them (two charts):
//! c = 4 tan(φ/4) n for the angle φ and c* = −16 c/(cᵀc) for φ − 2π. When a solver updates a
//! state it moves every parameter set with |c| > [`CHART_SWITCH`] to the other chart (§1.3
//! option 1), so the parameters stay bounded through any number of turns, and the equations that
//! compare two nearby rotations compare them in one chart ([`nearest_chart`]). This is exact:
//! no approximation is made at a switch, and the Jacobian is that of the chart in use.

use nalgebra::{Matrix3, Vector3};

use crate::scalar::{skew, Scalar};

/// Magnitude of the WM parameters above which a state is moved to the other chart (§1.3):
/// |c| = 5 is a rotation of 4 atan(5/4) ≈ 205°; the other chart holds it as |c| = 16/5 = 3.2, so
/// a switch cannot flip straight back.
pub const CHART_SWITCH: f64 = 5.0;

/// The same rotation in the other chart, c* = −16 c / (cᵀc): c = 4 tan(φ/4) n becomes
/// 4 tan((φ − 2π)/4) n, the rotation by φ − 2π about the same axis (§1.3). Not defined at c = 0
/// (the identity has no twin).
pub fn other_chart<T: Scalar>(c: &Vector3<T>) -> Vector3<T> {
    c * (T::of(-16.0) / c.dot(c))
}

/// Jacobian of [`other_chart`]: −16 (I − 2 c cᵀ / cᵀc) / cᵀc.
pub fn other_chart_jacobian(c: &Vector3<f64>) -> Matrix3<f64> {
    let q = c.norm_squared();
    (Matrix3::identity() - c * c.transpose() * (2.0 / q)) * (-16.0 / q)
}

/// `c` in the chart nearer `reference`: `c` itself or its [`other_chart`] twin, whichever is
/// closer (compared on the real parts, so the choice is piecewise constant and complex steps see
/// a smooth function), and whether the twin was taken. Equations that subtract the parameters
/// of two nearby rotations (the element compatibility, eq. 3.5) subtract them in one chart.
pub fn nearest_chart<T: Scalar>(c: &Vector3<T>, reference: &Vector3<T>) -> (Vector3<T>, bool) {
    let re = |v: &Vector3<T>| Vector3::new(v[0].re(), v[1].re(), v[2].re());
    let (cr, rr) = (re(c), re(reference));
    let q = cr.norm_squared();
    if q == 0.0 {
        return (*c, false);
    }
    let twin = cr * (-16.0 / q);
    if (twin - rr).norm_squared() < (cr - rr).norm_squared() {
        (other_chart(c), true)
    } else {
        (*c, false)
    }
}

/// The parameters of the same rotation in the principal range |c| ≤ 4 (angle at most π).
pub fn principal(c: &Vector3<f64>) -> Vector3<f64> {
    if c.norm_squared() > 16.0 {
        other_chart(c)
    } else {
        *c
    }
}

/// The rotation vector φ n of the rotation with WM parameters `c`, with φ in [0, π] (the
/// active rotation Cᵀ turns vectors by φ about n).
pub fn rotation_vector(c: &Vector3<f64>) -> Vector3<f64> {
    let p = principal(c);
    let norm = p.norm();
    if norm == 0.0 {
        return Vector3::zeros();
    }
    p * (angle_of(&p) / norm)
}

/// WM parameters c = 4 tan(φ/4) n of the rotation by φ about n (`phi` = φ n, |φ| < 2π): the
/// inverse of [`rotation_vector`].
pub fn from_rotation_vector(phi: &Vector3<f64>) -> Vector3<f64> {
    let angle = phi.norm();
    if angle == 0.0 {
        return Vector3::zeros();
    }
    phi * (4.0 * (0.25 * angle).tan() / angle)
}

/// Rotation matrix C(c), eq. (1.2).
pub fn c_matrix<T: Scalar>(c: &Vector3<T>) -> Matrix3<T> {
    let ctc = c.dot(c);
    let c0 = T::of(2.0) - ctc * T::of(0.125);
    let den = (T::of(4.0) - c0) * (T::of(4.0) - c0);
    (Matrix3::identity() * (c0 * c0 - ctc) + c * c.transpose() * T::of(2.0)
        - skew(c) * (c0 * T::of(2.0)))
        / den
}

/// Rate matrix Q(c), eq. (1.3): the angular velocity of the rotation is (in a) Q cdot.
pub fn q_matrix<T: Scalar>(c: &Vector3<T>) -> Matrix3<T> {
    let ctc = c.dot(c);
    let c0 = T::of(2.0) - ctc * T::of(0.125);
    let den = (T::of(4.0) - c0) * (T::of(4.0) - c0);
    (Matrix3::identity() * (T::of(4.0) - ctc * T::of(0.25)) - skew(c) * T::of(2.0)
        + c * c.transpose() * T::of(0.5))
        / den
}

/// Inverse rate matrix Q^-1(c), eq. (1.3).
pub fn q_inverse<T: Scalar>(c: &Vector3<T>) -> Matrix3<T> {
    let ctc = c.dot(c);
    Matrix3::identity() * (T::one() - ctc / T::of(16.0))
        + skew(c) * T::of(0.5)
        + c * c.transpose() * T::of(0.125)
}

/// dC/dc_k, k = 1..3, eq. (1.5).
pub fn c_derivatives(c: &Vector3<f64>) -> [Matrix3<f64>; 3] {
    let ctc = c.dot(c);
    let c0 = 2.0 - ctc / 8.0;
    let den = (4.0 - c0) * (4.0 - c0);
    let cm = c_matrix(c);
    let ct = skew(c);
    std::array::from_fn(|k| {
        let e = Vector3::ith(k, 1.0);
        (Matrix3::identity() * (-(0.5 * c0 + 2.0) * c[k])
            + (e * c.transpose() + c * e.transpose()) * 2.0
            + ct * (0.5 * c[k])
            - skew(&e) * (2.0 * c0))
            / den
            - cm * (c[k] / (2.0 * (4.0 - c0)))
    })
}

/// dQ/dc_k, eq. (1.6).
pub fn q_derivatives(c: &Vector3<f64>) -> [Matrix3<f64>; 3] {
    let ctc = c.dot(c);
    let c0 = 2.0 - ctc / 8.0;
    let den = (4.0 - c0) * (4.0 - c0);
    let q = q_matrix(c);
    std::array::from_fn(|k| {
        let e = Vector3::ith(k, 1.0);
        (Matrix3::identity() * (-0.5 * c[k]) - skew(&e) * 2.0
            + (e * c.transpose() + c * e.transpose()) * 0.5)
            / den
            - q * (c[k] / (2.0 * (4.0 - c0)))
    })
}

/// dQ^-1/dc_k, eq. (1.6).
pub fn q_inverse_derivatives(c: &Vector3<f64>) -> [Matrix3<f64>; 3] {
    std::array::from_fn(|k| {
        let e = Vector3::ith(k, 1.0);
        Matrix3::identity() * (-c[k] / 8.0)
            + skew(&e) * 0.5
            + (e * c.transpose() + c * e.transpose()) / 8.0
    })
}

/// The "contract with a vector" matrix [X_,c y]: columns (dX/dc_k) y (§1.3).
#[inline]
pub fn contract(d: &[Matrix3<f64>; 3], y: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[d[0] * y, d[1] * y, d[2] * y])
}

/// Same with the transposed derivatives: columns (dX/dc_k)^T y.
#[inline]
pub fn contract_t(d: &[Matrix3<f64>; 3], y: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[d[0].tr_mul(y), d[1].tr_mul(y), d[2].tr_mul(y)])
}

/// Rotation angle [rad] of the rotation represented by WM parameters c: phi = 4 atan(|c|/4).
pub fn angle_of(c: &Vector3<f64>) -> f64 {
    4.0 * (c.norm() / 4.0).atan()
}

/// WM parameters of a rotation by `angle` about the unit `axis`: c = 4 tan(angle/4) n.
pub fn from_axis_angle(axis: &Vector3<f64>, angle: f64) -> Vector3<f64> {
    axis.normalize() * (4.0 * (angle / 4.0).tan())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd<F: Fn(&Vector3<f64>) -> Matrix3<f64>>(f: F, c: &Vector3<f64>, k: usize) -> Matrix3<f64> {
        let h = 1e-6;
        let e = Vector3::ith(k, h);
        (f(&(c + e)) - f(&(c - e))) / (2.0 * h)
    }

    const SAMPLES: [[f64; 3]; 4] = [
        [0.3, -0.7, 1.1],
        [2.0, 1.5, -2.2],
        [0.0, 0.0, 0.0],
        [-3.1, 0.4, 0.9],
    ];

    #[test]
    fn rotation_about_a3_is_the_passive_cos_sin_matrix() {
        // theory.md §1.3 check: rotation by phi about a3.
        let phi: f64 = 1.234;
        let c = from_axis_angle(&Vector3::z(), phi);
        let m = c_matrix(&c);
        let expect = Matrix3::new(
            phi.cos(),
            phi.sin(),
            0.0,
            -phi.sin(),
            phi.cos(),
            0.0,
            0.0,
            0.0,
            1.0,
        );
        assert!((m - expect).norm() < 1e-14);
        assert!((angle_of(&c) - phi).abs() < 1e-14);
    }

    #[test]
    fn c_is_orthogonal_with_unit_determinant() {
        for s in SAMPLES {
            let c = Vector3::from(s);
            let m = c_matrix(&c);
            assert!((m * m.transpose() - Matrix3::identity()).norm() < 1e-14);
            assert!((m.determinant() - 1.0).abs() < 1e-14);
            assert!((q_matrix(&c) * q_inverse(&c) - Matrix3::identity()).norm() < 1e-13);
        }
    }

    #[test]
    fn kinematic_identity_cdot_ct_equals_minus_q_cdot_tilde() {
        // eq. (1.4): Cdot C^T = -(Q cdot)~, checked by central differences along a direction.
        for s in SAMPLES {
            let c = Vector3::from(s);
            let dir = Vector3::new(0.2, -0.5, 0.8);
            let h = 1e-6;
            let cdot = (c_matrix(&(c + dir * h)) - c_matrix(&(c - dir * h))) / (2.0 * h);
            let lhs = cdot * c_matrix(&c).transpose();
            let rhs = -skew(&(q_matrix(&c) * dir));
            assert!((lhs - rhs).norm() < 1e-8, "{lhs} vs {rhs}");
        }
    }

    #[test]
    fn analytic_derivatives_match_finite_differences() {
        for s in SAMPLES {
            let c = Vector3::from(s);
            let (dc, dq, dqi) = (
                c_derivatives(&c),
                q_derivatives(&c),
                q_inverse_derivatives(&c),
            );
            for k in 0..3 {
                assert!((dc[k] - fd(c_matrix, &c, k)).norm() < 1e-8);
                assert!((dq[k] - fd(q_matrix, &c, k)).norm() < 1e-8);
                assert!((dqi[k] - fd(q_inverse, &c, k)).norm() < 1e-8);
            }
        }
    }

    #[test]
    fn the_other_chart_is_the_same_rotation_and_its_jacobian_is_right() {
        for s in SAMPLES.iter().filter(|s| s != &&[0.0; 3]) {
            let c = Vector3::from(*s);
            let twin = other_chart(&c);
            assert!((c_matrix(&c) - c_matrix(&twin)).norm() < 1e-13);
            // The twin of the twin is the original.
            assert!((other_chart(&twin) - c).norm() < 1e-13);
            // Angles φ and φ − 2π.
            let phi = angle_of(&c);
            assert!((angle_of(&twin) - (2.0 * std::f64::consts::PI - phi)).abs() < 1e-12);
            let g = other_chart_jacobian(&c);
            for k in 0..3 {
                let h = 1e-6;
                let e = Vector3::ith(k, h);
                let col = (other_chart(&(c + e)) - other_chart(&(c - e))) / (2.0 * h);
                assert!((g.column(k) - col).norm() < 1e-7, "{k}");
            }
        }
    }

    #[test]
    fn principal_parameters_and_rotation_vector() {
        // Rotation by 250° about n: principal range holds it as −110° about n.
        let n = Vector3::new(0.0, 0.6, 0.8);
        let deg = std::f64::consts::PI / 180.0;
        let c = from_axis_angle(&n, 250.0 * deg);
        assert!(c.norm() > 4.0);
        let p = principal(&c);
        assert!(p.norm() <= 4.0);
        assert!((c_matrix(&p) - c_matrix(&c)).norm() < 1e-13);
        assert!((rotation_vector(&c) - n * (-110.0 * deg)).norm() < 1e-12);
        // Nearest chart: a rotation just past π is compared in the chart of its neighbour.
        let before = from_axis_angle(&n, 179.0 * deg);
        let after = from_axis_angle(&n, -179.0 * deg); // = 181°, principal range
        let (aligned, twin) = nearest_chart(&after, &before);
        assert!(twin);
        assert!((aligned - from_axis_angle(&n, 181.0 * deg)).norm() < 1e-12);
        assert!((aligned - before).norm() < 0.1);
        let (same, twin) = nearest_chart(&before, &before);
        assert!(!twin && same == before);
    }
}
