//! The scalar type the residual is generic over: `f64` for production, `Complex64` for
//! complex-step derivative checks (theory.md §3.7: "a residual that is generic over the scalar type").

mod dual;

pub use dual::Dual;

use nalgebra::{ComplexField, Matrix3, Vector3};
use num_complex::Complex64;

/// A real or complex scalar. Complex numbers use *non-conjugating* products everywhere
/// (`dot`, not `dotc`), so that a complex step `x + i h` gives `Im R / h = dR/dx`.
pub trait Scalar: ComplexField<RealField = f64> + Copy {
    /// Real part (the value itself for `f64`).
    fn re(self) -> f64;
    /// Constant from a real number.
    #[inline]
    fn of(x: f64) -> Self {
        Self::from_real(x)
    }

    /// arctan, safe for complex steps: atan(a) + (z − a)/(1 + a²) with a the real part (exact
    /// for `f64`, where z − a = 0; exact to first order in the imaginary part for a complex
    /// step). num_complex evaluates atan(z) as (i/2) ln((i + z)/(i − z)), in which a step of
    /// 1e-30 rounds away (1 ± 1e-30 = 1): its complex-step derivative of atan at 0 is 0, not 1.
    #[inline]
    fn atan_step_safe(self) -> Self {
        let a = self.re();
        Self::of(a.atan()) + (self - Self::of(a)) * Self::of(1.0 / (1.0 + a * a))
    }
}

impl Scalar for f64 {
    #[inline]
    fn re(self) -> f64 {
        self
    }
}

impl Scalar for Complex64 {
    #[inline]
    fn re(self) -> f64 {
        self.re
    }
}

/// Lift a real 3x3 matrix to the scalar type.
#[inline]
pub fn mat3<T: Scalar>(m: &Matrix3<f64>) -> Matrix3<T> {
    m.map(T::of)
}

/// Lift a real 3-vector to the scalar type.
#[inline]
pub fn vec3<T: Scalar>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(T::of)
}

/// Cross-product matrix x~ (so that x~ y = x × y).
#[inline]
pub fn skew<T: Scalar>(x: &Vector3<T>) -> Matrix3<T> {
    let z = T::zero();
    Matrix3::new(z, -x[2], x[1], x[2], z, -x[0], -x[1], x[0], z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_safe_arctangent_differentiates_by_complex_step() {
        // d atan/dz = 1/(1 + z²), against the complex step of 1e-30 at several points.
        for a in [0.0, 0.3, -1.2, 5.0] {
            let z = Complex64::new(a, 1e-30);
            let d = z.atan_step_safe().im / 1e-30;
            assert!((d - 1.0 / (1.0 + a * a)).abs() < 1e-15, "{a}: {d}");
            assert_eq!(z.atan_step_safe().re, f64::atan(a));
            assert_eq!(a.atan_step_safe(), a.atan());
        }
        // The library's complex atan loses that step at 0 (why the method exists).
        assert_eq!(Complex64::new(0.0, 1e-30).atan().im, 0.0);
    }
}
