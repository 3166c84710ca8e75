//! A dual number over the complex numbers, `a + b ε` with `ε² = 0` and `a, b ∈ C`, for exact
//! second derivatives of the residual (theory.md §3.7 extended): evaluate `R` at
//! `x + i h v + ε w` (a complex step `h v`, a dual direction `w`) and
//!
//! - `Re ε-part = R'(x) w` (the Jacobian-vector product, exact),
//! - `Im ε-part / h = R''(x)[v, w]` (the mixed second derivative, exact to O(h²), i.e. to
//!   round-off for h = 1e-30 as in the complex step).
//!
//! It is the complex step applied to the forward-mode derivative of the residual: no finite
//! difference anywhere. Every analytic function maps `f(a + b ε) = f(a) + f'(a) b ε` with the
//! complex `f` and `f'` of num_complex; the non-analytic ones (modulus, floor, ...) act on the
//! value as they do for `Complex64`, so a residual that is right under the complex step stays
//! right here.

use std::fmt;
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

use num_complex::Complex64;
use num_traits::{FromPrimitive, Num, One, Zero};
use simba::scalar::{ComplexField, Field, SubsetOf};
use simba::simd::SimdValue;

/// `value + eps ε` with `ε² = 0` (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dual {
    /// The complex value (its imaginary part carries a complex step).
    pub value: Complex64,
    /// The complex coefficient of ε (the forward derivative along the dual direction).
    pub eps: Complex64,
}

impl Dual {
    /// `value + eps ε`.
    #[inline]
    pub fn new(value: Complex64, eps: Complex64) -> Self {
        Self { value, eps }
    }

    /// A constant (no ε part).
    #[inline]
    pub fn constant(value: Complex64) -> Self {
        Self::new(value, Complex64::new(0.0, 0.0))
    }

    /// `f(self)` from the complex `f(a)` and `f'(a)`.
    #[inline]
    fn chain(self, f: Complex64, df: Complex64) -> Self {
        Self::new(f, df * self.eps)
    }
}

const C0: Complex64 = Complex64::new(0.0, 0.0);
const C1: Complex64 = Complex64::new(1.0, 0.0);

impl fmt::Display for Dual {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}) + ({})ε", self.value, self.eps)
    }
}

impl Add for Dual {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.value + o.value, self.eps + o.eps)
    }
}
impl Sub for Dual {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self::new(self.value - o.value, self.eps - o.eps)
    }
}
impl Mul for Dual {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.value * o.value,
            self.value * o.eps + self.eps * o.value,
        )
    }
}
impl Div for Dual {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let q = self.value / o.value;
        Self::new(q, (self.eps - q * o.eps) / o.value)
    }
}
impl Rem for Dual {
    type Output = Self;
    /// `a − n b` with `n = trunc(a / b)` of the values (as for the reals); the ε part follows.
    #[inline]
    fn rem(self, o: Self) -> Self {
        let n = Complex64::new(
            (self.value / o.value).re.trunc(),
            (self.value / o.value).im.trunc(),
        );
        self - Self::constant(n) * o
    }
}
impl Neg for Dual {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.value, -self.eps)
    }
}
macro_rules! assign_ops {
    ($($tr:ident $f:ident $op:tt),*) => {$(
        impl $tr for Dual {
            #[inline]
            fn $f(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    )*};
}
assign_ops!(AddAssign add_assign +, SubAssign sub_assign -, MulAssign mul_assign *,
            DivAssign div_assign /, RemAssign rem_assign %);

impl Zero for Dual {
    fn zero() -> Self {
        Self::constant(C0)
    }
    fn is_zero(&self) -> bool {
        self.value.is_zero() && self.eps.is_zero()
    }
}
impl One for Dual {
    fn one() -> Self {
        Self::constant(C1)
    }
}
impl Num for Dual {
    type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;
    fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
        f64::from_str_radix(s, radix).map(Self::from)
    }
}
impl From<f64> for Dual {
    fn from(x: f64) -> Self {
        Self::constant(Complex64::new(x, 0.0))
    }
}
impl FromPrimitive for Dual {
    fn from_i64(n: i64) -> Option<Self> {
        Some(Self::from(n as f64))
    }
    fn from_u64(n: u64) -> Option<Self> {
        Some(Self::from(n as f64))
    }
    fn from_f64(n: f64) -> Option<Self> {
        Some(Self::from(n))
    }
}

impl SimdValue for Dual {
    const LANES: usize = 1;
    type Element = Dual;
    type SimdBool = bool;
    #[inline]
    fn splat(val: Self) -> Self {
        val
    }
    #[inline]
    fn extract(&self, _: usize) -> Self {
        *self
    }
    #[inline]
    unsafe fn extract_unchecked(&self, _: usize) -> Self {
        *self
    }
    #[inline]
    fn replace(&mut self, _: usize, val: Self) {
        *self = val
    }
    #[inline]
    unsafe fn replace_unchecked(&mut self, _: usize, val: Self) {
        *self = val
    }
    #[inline]
    fn select(self, cond: bool, other: Self) -> Self {
        if cond {
            self
        } else {
            other
        }
    }
}

impl Field for Dual {}

impl SubsetOf<Dual> for Dual {
    fn to_superset(&self) -> Dual {
        *self
    }
    fn from_superset_unchecked(element: &Dual) -> Self {
        *element
    }
    fn is_in_subset(_: &Dual) -> bool {
        true
    }
}
macro_rules! real_subset {
    ($($t:ty),*) => {$(
        impl SubsetOf<Dual> for $t {
            fn to_superset(&self) -> Dual {
                Dual::from(*self as f64)
            }
            fn from_superset_unchecked(element: &Dual) -> Self {
                element.value.re as $t
            }
            fn is_in_subset(element: &Dual) -> bool {
                element.value.im == 0.0 && element.eps.is_zero()
            }
        }
    )*};
}
real_subset!(f32, f64);

/// The value's function with no ε part (non-analytic operations: rounding and the like).
macro_rules! on_value {
    ($($f:ident),*) => {$(
        #[inline]
        fn $f(self) -> Self {
            Self::constant(Complex64::new(self.value.re.$f(), self.value.im.$f()))
        }
    )*};
}

impl ComplexField for Dual {
    type RealField = f64;

    #[inline]
    fn from_real(re: f64) -> Self {
        Self::from(re)
    }
    #[inline]
    fn real(self) -> f64 {
        self.value.re
    }
    #[inline]
    fn imaginary(self) -> f64 {
        self.value.im
    }
    #[inline]
    fn modulus(self) -> f64 {
        self.value.norm()
    }
    #[inline]
    fn modulus_squared(self) -> f64 {
        self.value.norm_sqr()
    }
    #[inline]
    fn argument(self) -> f64 {
        self.value.arg()
    }
    #[inline]
    fn norm1(self) -> f64 {
        self.value.re.abs() + self.value.im.abs()
    }
    #[inline]
    fn scale(self, factor: f64) -> Self {
        Self::new(self.value * factor, self.eps * factor)
    }
    #[inline]
    fn unscale(self, factor: f64) -> Self {
        Self::new(self.value / factor, self.eps / factor)
    }
    on_value!(floor, ceil, round, trunc);
    #[inline]
    fn fract(self) -> Self {
        self - self.trunc()
    }
    #[inline]
    fn mul_add(self, a: Self, b: Self) -> Self {
        self * a + b
    }
    #[inline]
    fn abs(self) -> f64 {
        self.value.norm()
    }
    #[inline]
    fn hypot(self, other: Self) -> f64 {
        self.value.norm().hypot(other.value.norm())
    }
    #[inline]
    fn recip(self) -> Self {
        Self::one() / self
    }
    #[inline]
    fn conjugate(self) -> Self {
        Self::new(self.value.conj(), self.eps.conj())
    }
    #[inline]
    fn sin(self) -> Self {
        self.chain(self.value.sin(), self.value.cos())
    }
    #[inline]
    fn cos(self) -> Self {
        self.chain(self.value.cos(), -self.value.sin())
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        (self.sin(), self.cos())
    }
    #[inline]
    fn tan(self) -> Self {
        let t = self.value.tan();
        self.chain(t, C1 + t * t)
    }
    #[inline]
    fn asin(self) -> Self {
        let a = self.value;
        self.chain(a.asin(), (C1 - a * a).sqrt().inv())
    }
    #[inline]
    fn acos(self) -> Self {
        let a = self.value;
        self.chain(a.acos(), -(C1 - a * a).sqrt().inv())
    }
    #[inline]
    fn atan(self) -> Self {
        let a = self.value;
        self.chain(a.atan(), (C1 + a * a).inv())
    }
    #[inline]
    fn sinh(self) -> Self {
        self.chain(self.value.sinh(), self.value.cosh())
    }
    #[inline]
    fn cosh(self) -> Self {
        self.chain(self.value.cosh(), self.value.sinh())
    }
    #[inline]
    fn tanh(self) -> Self {
        let t = self.value.tanh();
        self.chain(t, C1 - t * t)
    }
    #[inline]
    fn asinh(self) -> Self {
        let a = self.value;
        self.chain(a.asinh(), (a * a + C1).sqrt().inv())
    }
    #[inline]
    fn acosh(self) -> Self {
        let a = self.value;
        self.chain(a.acosh(), ((a - C1).sqrt() * (a + C1).sqrt()).inv())
    }
    #[inline]
    fn atanh(self) -> Self {
        let a = self.value;
        self.chain(a.atanh(), (C1 - a * a).inv())
    }
    #[inline]
    fn log(self, base: f64) -> Self {
        self.ln().unscale(base.ln())
    }
    #[inline]
    fn log2(self) -> Self {
        self.log(2.0)
    }
    #[inline]
    fn log10(self) -> Self {
        self.log(10.0)
    }
    #[inline]
    fn ln(self) -> Self {
        self.chain(self.value.ln(), self.value.inv())
    }
    #[inline]
    fn ln_1p(self) -> Self {
        (Self::one() + self).ln()
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = self.value.sqrt();
        self.chain(s, (s * 2.0).inv())
    }
    #[inline]
    fn exp(self) -> Self {
        let e = self.value.exp();
        self.chain(e, e)
    }
    #[inline]
    fn exp2(self) -> Self {
        let e = self.value.expf(2.0);
        self.chain(e, e * std::f64::consts::LN_2)
    }
    #[inline]
    fn exp_m1(self) -> Self {
        self.exp() - Self::one()
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        match n {
            0 => Self::one(),
            _ => self.chain(self.value.powi(n), self.value.powi(n - 1) * n as f64),
        }
    }
    #[inline]
    fn powf(self, n: f64) -> Self {
        self.chain(self.value.powf(n), self.value.powf(n - 1.0) * n)
    }
    #[inline]
    fn powc(self, n: Self) -> Self {
        (n * self.ln()).exp()
    }
    #[inline]
    fn cbrt(self) -> Self {
        self.powf(1.0 / 3.0)
    }
    #[inline]
    fn is_finite(&self) -> bool {
        self.value.is_finite() && self.eps.is_finite()
    }
    #[inline]
    fn try_sqrt(self) -> Option<Self> {
        Some(self.sqrt())
    }
}

impl super::Scalar for Dual {
    #[inline]
    fn re(self) -> f64 {
        self.value.re
    }

    /// The complex value by the step-safe arctangent of `Complex64` (first order in the
    /// complex step), the ε part by the exact `1/(1 + a²)` at the complex value, which keeps
    /// the mixed (step × ε) second derivative.
    #[inline]
    fn atan_step_safe(self) -> Self {
        let a = self.value;
        Self::new(a.atan_step_safe(), self.eps / (C1 + a * a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::Scalar;

    const H: f64 = 1e-30;

    /// `f(x + i H v + ε w)`: returns (f, f' w, f'' v w) from the parts.
    fn parts(f: impl Fn(Dual) -> Dual, x: f64, v: f64, w: f64) -> (f64, f64, f64) {
        let y = f(Dual::new(Complex64::new(x, H * v), Complex64::new(w, 0.0)));
        (y.value.re, y.eps.re, y.eps.im / H)
    }

    #[test]
    fn first_and_second_derivatives_are_exact() {
        // Closed-form first and second derivatives of each function at x.
        type Case = (&'static str, fn(Dual) -> Dual, fn(f64) -> [f64; 3]);
        let cases: [Case; 9] = [
            ("sin", |z| z.sin(), |x| [x.sin(), x.cos(), -x.sin()]),
            ("cos", |z| z.cos(), |x| [x.cos(), -x.sin(), -x.cos()]),
            (
                "tan",
                |z| z.tan(),
                |x| {
                    let t = x.tan();
                    [t, 1.0 + t * t, 2.0 * t * (1.0 + t * t)]
                },
            ),
            (
                "sqrt",
                |z| z.sqrt(),
                |x| [x.sqrt(), 0.5 / x.sqrt(), -0.25 / (x * x.sqrt())],
            ),
            ("exp", |z| z.exp(), |x| [x.exp(), x.exp(), x.exp()]),
            ("ln", |z| z.ln(), |x| [x.ln(), 1.0 / x, -1.0 / (x * x)]),
            (
                "tanh",
                |z| z.tanh(),
                |x| {
                    let t = x.tanh();
                    [t, 1.0 - t * t, -2.0 * t * (1.0 - t * t)]
                },
            ),
            (
                "atan_step_safe",
                |z| z.atan_step_safe(),
                |x| {
                    let d = 1.0 + x * x;
                    [x.atan(), 1.0 / d, -2.0 * x / (d * d)]
                },
            ),
            (
                "x^3 / (1 + x)",
                |z| z * z * z / (Dual::one() + z),
                |x| {
                    let d = 1.0 + x;
                    [
                        x.powi(3) / d,
                        (3.0 * x * x * d - x.powi(3)) / (d * d),
                        (2.0 * x.powi(3) + 6.0 * x * x + 6.0 * x) / d.powi(3),
                    ]
                },
            ),
        ];
        for (name, f, exact) in cases {
            for x in [0.0, 0.3, 0.9, 1.7] {
                if x == 0.0 && (name == "sqrt" || name == "ln") {
                    continue;
                }
                let (v, w) = (0.7, -1.3);
                let (f0, f1, f2) = parts(f, x, v, w);
                let [e0, e1, e2] = exact(x);
                let tol = 1e-14 * (1.0 + e0.abs() + e1.abs() + e2.abs());
                assert!((f0 - e0).abs() < tol, "{name}({x}): {f0} vs {e0}");
                assert!(
                    (f1 - e1 * w).abs() < tol,
                    "{name}'({x}): {f1} vs {}",
                    e1 * w
                );
                assert!(
                    (f2 - e2 * v * w).abs() < tol,
                    "{name}''({x}): {f2} vs {}",
                    e2 * v * w
                );
            }
        }
    }

    #[test]
    fn nalgebra_products_keep_both_parts() {
        // d/dt d/ds |M(t, s) y|² for a 3x3 product, against the closed form 2 (y'Ay)... via
        // a bilinear form: f = (x + s v + t w)ᵀ K (x + s v + t w), f'' = 2 vᵀ K w (K symmetric).
        let k = nalgebra::Matrix3::new(2.0, 0.5, -1.0, 0.5, 3.0, 0.2, -1.0, 0.2, 1.5);
        let x = nalgebra::Vector3::new(0.1, -0.4, 0.8);
        let v = nalgebra::Vector3::new(0.3, 1.0, -0.2);
        let w = nalgebra::Vector3::new(-0.6, 0.25, 0.9);
        let z = nalgebra::Vector3::from_fn(|i, _| {
            Dual::new(Complex64::new(x[i], H * v[i]), Complex64::new(w[i], 0.0))
        });
        let kz = crate::scalar::mat3::<Dual>(&k) * z;
        let f = z.dot(&kz);
        assert!((f.value.re - x.dot(&(k * x))).abs() < 1e-15);
        assert!((f.eps.re - 2.0 * w.dot(&(k * x))).abs() < 1e-14);
        assert!((f.eps.im / H - 2.0 * v.dot(&(k * w))).abs() < 1e-14);
    }
}
