//! Continuous turbulence: a frozen random field of vertical gust velocity with the Dryden
//! spectrum, convected past the structure at the flight speed like the discrete gust
//! ([`crate::aero::gust`]), seeded and reproducible.
//!
//! The field is the spectral representation of Shinozuka & Deodatis (Appl. Mech. Rev. 44, 1991):
//! w(ξ) = Σ_k a_k cos(κ_k ξ + φ_k) with wavenumbers κ_k spaced logarithmically over
//! [10⁻³/L, 10³/L], amplitudes a_k = √(2 Φ(κ_k) Δκ_k) and phases φ_k uniform in [0, 2π) from a
//! seeded generator. Φ is the one-sided Dryden spectrum of the vertical component
//! (MIL-F-8785C; MIL-HDBK-1797):
//! Φ(κ) = σ² (L/π) (1 + 3 (Lκ)²) / (1 + (Lκ)²)², with ∫₀^∞ Φ dκ = σ²,
//! whose autocorrelation is R(ξ) = σ² e^(−ξ/L) (1 − ξ/(2L)). ξ = U t + d·r as for the discrete
//! gust (r the undeformed element midpoint, d the flight direction), so the tail flies through the
//! field the wing met earlier.

use std::sync::Arc;

use nalgebra::Vector3;

use crate::system::FlightCondition;

/// Wavenumbers of the spectral representation.
pub const TURBULENCE_COMPONENTS: usize = 256;

/// The band of the representation, in units of 1/L: 10⁻³ to 10³. It holds all but (4/π)·10⁻³ of
/// the variance (the tails: (1/π)·10⁻³ below the band, (3/π)·10⁻³ above it).
const BAND: (f64, f64) = (1e-3, 1e3);

/// A frozen Dryden turbulence field of vertical gusts (module notes).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Turbulence {
    /// RMS gust velocity σ [m/s].
    pub intensity: f64,
    /// Scale length L [m] (MIL-F-8785C: 533 m above 2000 ft for the vertical component).
    pub length_scale: f64,
    /// Seed of the phases: the same seed gives the same field.
    pub seed: u64,
    /// Unit direction of the gust velocity, a-components.
    pub direction: Vector3<f64>,
    /// (κ_k [rad/m], a_k [m/s], φ_k [rad]).
    #[serde(skip)]
    components: Arc<Vec<[f64; 3]>>,
}

impl Turbulence {
    /// Vertical (a3) Dryden turbulence of RMS `intensity` [m/s] and scale length `length_scale`
    /// [m], with phases from `seed`. Errors name the value that is wrong.
    pub fn dryden(intensity: f64, length_scale: f64, seed: u64) -> Result<Self, String> {
        if !(intensity.is_finite()
            && (0.0..=crate::aero::gust::MAX_GUST_VELOCITY).contains(&intensity))
        {
            return Err(format!(
                "the turbulence intensity must be between 0 and {} m/s (got {intensity})",
                crate::aero::gust::MAX_GUST_VELOCITY
            ));
        }
        if !(length_scale.is_finite()
            && length_scale > 0.0
            && length_scale <= crate::aero::gust::MAX_GRADIENT_LENGTH)
        {
            return Err(format!(
                "the turbulence scale length must be positive and at most {} m (got {length_scale} m; \
                 MIL-F-8785C uses 533 m at altitude)",
                crate::aero::gust::MAX_GRADIENT_LENGTH
            ));
        }
        let mut rng = SplitMix64(seed);
        let (lo, hi) = (BAND.0.ln(), BAND.1.ln());
        let n = TURBULENCE_COMPONENTS;
        let step = (hi - lo) / n as f64;
        let components = (0..n)
            .map(|k| {
                // Bin k spans [e^(lo + k step), e^(lo + (k+1) step)] / L; its centre in log.
                let (x0, x1) = (
                    (lo + k as f64 * step).exp(),
                    (lo + (k + 1) as f64 * step).exp(),
                );
                let x = (lo + (k as f64 + 0.5) * step).exp();
                let kappa = x / length_scale;
                let dk = (x1 - x0) / length_scale;
                let phi = intensity * intensity * length_scale / std::f64::consts::PI
                    * (1.0 + 3.0 * x * x)
                    / (1.0 + x * x).powi(2);
                let phase = std::f64::consts::TAU * rng.uniform();
                [kappa, (2.0 * phi * dk).sqrt(), phase]
            })
            .collect();
        Ok(Self {
            intensity,
            length_scale,
            seed,
            direction: Vector3::z(),
            components: Arc::new(components),
        })
    }

    /// The field w(ξ) and dw/dξ at the distance ξ [m].
    pub fn at_distance(&self, xi: f64) -> (f64, f64) {
        self.components
            .iter()
            .fold((0.0, 0.0), |(w, dw), &[kappa, a, phase]| {
                let (s, c) = (kappa * xi + phase).sin_cos();
                (w + a * c, dw - a * kappa * s)
            })
    }

    /// The variance of the represented field, Σ a_k²/2 [m²/s²] (σ² less the tails outside the
    /// band).
    pub fn variance(&self) -> f64 {
        self.components.iter().map(|c| 0.5 * c[1] * c[1]).sum()
    }

    /// The autocorrelation of the represented field at separation ξ [m]: Σ a_k²/2 cos(κ_k ξ).
    pub fn autocorrelation(&self, xi: f64) -> f64 {
        self.components
            .iter()
            .map(|c| 0.5 * c[1] * c[1] * (c[0] * xi).cos())
            .sum()
    }

    /// The gust velocity w and its rate ẇ (a-components) at time `time` at the undeformed point
    /// `point` (a) of a structure flying at `flight`.
    pub fn velocity(
        &self,
        time: f64,
        point: &Vector3<f64>,
        flight: &FlightCondition,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (w, dw) = self.at_distance(crate::aero::gust::travelled(time, point, flight));
        (self.direction * w, self.direction * (dw * flight.speed()))
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): a small, well-mixed generator, enough for phases.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_field_has_the_dryden_variance_and_autocorrelation() {
        // Dryden (MIL-F-8785C): R(ξ) = σ² e^(−ξ/L) (1 − ξ/(2L)); R(0) = σ². The represented field
        // keeps σ² less the tails outside [1e-3, 1e3]/L ((4/π)·1e-3 of it).
        let (sigma, l) = (1.5, 533.0);
        let t = Turbulence::dryden(sigma, l, 7).unwrap();
        let var = t.variance();
        assert!((var / (sigma * sigma) - 1.0).abs() < 2e-3, "{var}");
        for xi in [0.25 * l, 0.5 * l, l, 2.0 * l, 3.0 * l] {
            let exact = sigma * sigma * (-xi / l).exp() * (1.0 - xi / (2.0 * l));
            let r = t.autocorrelation(xi);
            assert!(
                (r - exact).abs() < 5e-3 * sigma * sigma,
                "ξ = {xi}: {r} vs {exact}"
            );
        }
    }

    #[test]
    fn the_field_is_reproducible_and_its_mean_square_is_the_variance() {
        let a = Turbulence::dryden(1.0, 100.0, 42).unwrap();
        let b = Turbulence::dryden(1.0, 100.0, 42).unwrap();
        let c = Turbulence::dryden(1.0, 100.0, 43).unwrap();
        assert_eq!(a.at_distance(123.4), b.at_distance(123.4));
        assert_ne!(a.at_distance(123.4), c.at_distance(123.4));
        // Over 2000 scale lengths the mean square of one realisation is σ² within its sampling
        // error (about √(2L/X) = 3 % for a record X = 2000 L); allowed 10 %.
        let n = 200_000;
        let dx = 2000.0 * 100.0 / n as f64;
        let ms: f64 = (0..n)
            .map(|i| a.at_distance(i as f64 * dx).0.powi(2))
            .sum::<f64>()
            / n as f64;
        assert!((ms - 1.0).abs() < 0.1, "{ms}");
        // dw/dξ against a central difference.
        let (h, xi) = (1e-4, 57.0);
        let fd = (a.at_distance(xi + h).0 - a.at_distance(xi - h).0) / (2.0 * h);
        assert!((a.at_distance(xi).1 - fd).abs() < 1e-6 * (1.0 + fd.abs()));
    }

    #[test]
    fn bad_turbulence_is_named() {
        assert!(Turbulence::dryden(-1.0, 100.0, 1)
            .unwrap_err()
            .contains("intensity"));
        assert!(Turbulence::dryden(1.0, 0.0, 1)
            .unwrap_err()
            .contains("scale length"));
    }
}
