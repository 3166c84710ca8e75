//! Peters finite-state inflow matrices (theory.md §5.3, eq. 5.8):
//! `A λ̇ + (V2/b) λ = c ẇ_{3/4}`, induced inflow `λ0 = ½ bᵀ λ`.
//!
//! The matrices and the frequency response that approximates Theodorsen's C(k); the airloads
//! of [`crate::aero::airloads`] use them.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// The most inflow states an element may have (the deck's limit).
///
/// Peters' approximation of Theodorsen's C(k) does not converge monotonically, and beyond 10
/// states it diverges in floating point (the coefficients are differences of large factorial
/// terms): the largest error over 0.01 ≤ k ≤ 5, measured by the test
/// `peters_error_is_least_at_ten_states` (2026-12-15), is 0.0158 / 0.0203 / 0.0097 / 0.0125 /
/// 0.0085 for N = 6 / 7 / 8 / 9 / 10, then 0.0146 / 0.032 / 0.17 / 142 for N = 11 / 12 / 14 / 16.
/// Even N are better than the odd N around them. The flutter speed follows: N = 6 / 8 / 10 give
/// 32.12 / 32.54 / 32.24 m/s on the 32-element Patil wing, against 32.51 m/s with Theodorsen's
/// function (issue 8).
pub const MAX_INFLOW_STATES: usize = 10;

/// The inflow matrices for `n` states.
#[derive(Debug, Clone, PartialEq)]
pub struct InflowMatrices {
    /// A = D + d bᵀ + c dᵀ + ½ c bᵀ.
    pub a: DMatrix<f64>,
    /// Weights of the induced inflow, λ0 = ½ bᵀ λ.
    pub b: DVector<f64>,
    /// Forcing vector, c_n = 2/n.
    pub c: DVector<f64>,
}

fn factorial(k: usize) -> f64 {
    (1..=k).map(|i| i as f64).product()
}

impl InflowMatrices {
    /// Matrices of eq. (5.8) for `n >= 1` states.
    pub fn new(n: usize) -> Self {
        // n = 0: no inflow states, quasi-steady airloads (λ0 = 0).
        let b = DVector::from_fn(n, |i, _| {
            let k = i + 1;
            if k < n {
                let sign = if k.is_multiple_of(2) { -1.0 } else { 1.0 };
                sign * factorial(n + k - 1) / (factorial(n - k - 1) * factorial(k).powi(2))
            } else if (n + 1).is_multiple_of(2) {
                1.0
            } else {
                -1.0
            }
        });
        let c = DVector::from_fn(n, |i, _| 2.0 / (i + 1) as f64);
        let mut d = DVector::zeros(n);
        if n > 0 {
            d[0] = 0.5;
        }
        let dm = DMatrix::from_fn(n, n, |i, j| {
            let k = (i + 1) as f64;
            if i == j + 1 {
                1.0 / (2.0 * k)
            } else if j == i + 1 {
                -1.0 / (2.0 * k)
            } else {
                0.0
            }
        });
        let a = dm + &d * b.transpose() + &c * d.transpose() + &c * b.transpose() * 0.5;
        Self { a, b, c }
    }

    /// Lift-deficiency approximation 1 − λ0/w for harmonic motion at reduced frequency k:
    /// 1 − ½ bᵀ (ik A + I)⁻¹ c ik (theory.md §5.3), which approximates Theodorsen's C(k).
    pub fn lift_deficiency(&self, k: f64) -> Complex64 {
        let n = self.b.len();
        let ik = Complex64::new(0.0, k);
        let m = self.a.map(|v| ik * v) + DMatrix::<Complex64>::identity(n, n);
        let rhs = self.c.map(|v| ik * Complex64::new(v, 0.0));
        match m.lu().solve(&rhs) {
            Some(x) => {
                Complex64::new(1.0, 0.0) - self.b.map(|v| Complex64::new(0.5 * v, 0.0)).dot(&x)
            }
            None => Complex64::new(f64::NAN, f64::NAN),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_state_matrices_match_the_reference_values() {
        // theory.md §5.3, N = 6: b = [30, -210, 560, -630, 252, -1], A row 1 = [46, -315.5, 840, -945, 378, -1.5].
        let m = InflowMatrices::new(6);
        let b = [30.0, -210.0, 560.0, -630.0, 252.0, -1.0];
        for (x, y) in m.b.iter().zip(b) {
            assert!((x - y).abs() < 1e-12);
        }
        for (x, y) in
            m.a.row(0)
                .iter()
                .zip([46.0, -315.5, 840.0, -945.0, 378.0, -1.5])
        {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
        // A^-1 c = [0.858892, 0.711663, 0.572594, 0.425366, 0.286297, 0.139068]
        let ainv_c = m.a.clone().lu().solve(&m.c).unwrap();
        for (x, y) in ainv_c
            .iter()
            .zip([0.858892, 0.711663, 0.572594, 0.425366, 0.286297, 0.139068])
        {
            assert!((x - y).abs() < 2e-6, "{x} vs {y}");
        }
    }

    #[test]
    fn frequency_response_approximates_theodorsen() {
        // theory.md §5.3, N = 6: k = 0.1: 0.819 - 0.169i; 0.5: 0.6025 - 0.155i; 1: 0.539 - 0.101i.
        let m = InflowMatrices::new(6);
        for (k, re, im) in [
            (0.1, 0.819, -0.169),
            (0.5, 0.6025, -0.155),
            (1.0, 0.539, -0.101),
        ] {
            let ck = m.lift_deficiency(k);
            assert!(
                (ck.re - re).abs() < 1e-3 && (ck.im - im).abs() < 1e-3,
                "k = {k}: {ck}"
            );
        }
        // Steady limit: C(0) = 1.
        assert!((m.lift_deficiency(1e-9) - Complex64::new(1.0, 0.0)).norm() < 1e-6);
    }
}

/// Theodorsen's lift-deficiency function C(k) = H1(k) / (H1(k) + i H0(k)), with the Hankel
/// functions of the second kind H_n = J_n - i Y_n (exact thin-airfoil theory).
pub fn theodorsen(k: f64) -> Complex64 {
    let (j0, j1, y0, y1) = (libm::j0(k), libm::j1(k), libm::y0(k), libm::y1(k));
    let h1 = Complex64::new(j1, -y1);
    let h0 = Complex64::new(j0, -y0);
    h1 / (h1 + Complex64::new(0.0, 1.0) * h0)
}

#[cfg(test)]
mod theodorsen_tests {
    use super::*;

    #[test]
    fn theodorsen_matches_tabulated_values() {
        // theory.md §5.3 exact values: k = 0.1: 0.832 - 0.172i; 0.5: 0.598 - 0.151i; 1: 0.539 - 0.100i.
        for (k, re, im) in [
            (0.1, 0.832, -0.172),
            (0.5, 0.598, -0.151),
            (1.0, 0.539, -0.100),
        ] {
            let c = theodorsen(k);
            assert!(
                (c.re - re).abs() < 1e-3 && (c.im - im).abs() < 1e-3,
                "k = {k}: {c}"
            );
        }
        // Limits: C(0) = 1, C(inf) = 1/2.
        assert!((theodorsen(1e-6) - Complex64::new(1.0, 0.0)).norm() < 1e-3);
        assert!((theodorsen(200.0) - Complex64::new(0.5, 0.0)).norm() < 2e-3);
    }

    #[test]
    fn peters_error_is_least_at_ten_states() {
        // Why MAX_INFLOW_STATES is 10: the largest |C_N(k) - C(k)| over 0.01 <= k <= 5 (C from
        // the Bessel functions above) is least at N = 10, and grows without bound past it.
        let ks: Vec<f64> = (0..=1700)
            .map(|i| 0.01 * 1.003f64.powi(i))
            .take_while(|k| *k <= 5.0)
            .collect();
        let worst = |n: usize| {
            let m = InflowMatrices::new(n);
            ks.iter()
                .map(|&k| (m.lift_deficiency(k) - theodorsen(k)).norm())
                .fold(0.0, f64::max)
        };
        let errors: Vec<f64> = (1..=16).map(worst).collect();
        let best = (1..=16).min_by(|&a, &b| errors[a - 1].total_cmp(&errors[b - 1]));
        assert_eq!(best, Some(MAX_INFLOW_STATES));
        assert!(errors[MAX_INFLOW_STATES - 1] < 0.01, "{errors:?}");
        // Past the bound the approximation falls apart (0.17 at 14, over 100 at 16).
        assert!(errors[13] > 0.1 && errors[15] > 10.0, "{errors:?}");
    }

    #[test]
    fn peters_converges_to_theodorsen() {
        // Issue 3: N = 6 within 0.02 of C(k) for 0.05 <= k <= 2, and closer as N grows.
        let ks: Vec<f64> = (0..=195).map(|i| 0.05 + 0.01 * i as f64).collect();
        let worst = |n: usize| {
            let m = InflowMatrices::new(n);
            ks.iter()
                .map(|&k| (m.lift_deficiency(k) - theodorsen(k)).norm())
                .fold(0.0, f64::max)
        };
        let (e4, e6, e8) = (worst(4), worst(6), worst(8));
        assert!(e6 < 0.02, "N = 6: max error {e6}");
        assert!(
            e8 < e6 && e6 < e4,
            "errors should fall with N: {e4} {e6} {e8}"
        );
    }
}
