//! Atmospheric gusts: an air velocity field frozen in the air and convected past the structure at
//! the flight speed (Taylor's hypothesis), added to the relative wind of every lifting element.
//!
//! A discrete 1-cos gust of gradient length H (the distance from zero to the peak; the gust is 2H
//! long, the convention of CS-25.341 and FAR 25.341) and amplitude w₀ along the unit vector n (a):
//! w(ξ) = n w₀/2 (1 − cos(π ξ / H)) for 0 ≤ ξ ≤ 2H, zero outside. ξ is how far the gust has
//! travelled past a point: ξ = U (t − t₀) + d·r, with U the flight speed, d the flight direction,
//! r the undeformed element midpoint (a) and t₀ the time the gust edge reaches the origin of
//! frame a. So an element further forward meets the gust earlier; a straight unswept wing meets
//! it everywhere at once.

use nalgebra::Vector3;

use crate::system::FlightCondition;

/// Longest gust gradient length accepted [m]: CS-25.341 asks for 9-107 m (30-350 ft); beyond a
/// few kilometres a "gust" is a change of the mean wind, which is a different flight condition.
pub const MAX_GRADIENT_LENGTH: f64 = 5_000.0;

/// Largest gust velocity accepted [m/s]: CS-25.341's reference gusts are at most 17.07 m/s (56 ft/s)
/// at sea level; 100 m/s is beyond any atmosphere.
pub const MAX_GUST_VELOCITY: f64 = 100.0;

/// How far a field frozen in the air has travelled past the undeformed point `point` (a) of a
/// structure flying at `flight`, `time` after it passed the origin of frame a [m]:
/// ξ = U t + d·r (module notes).
pub(crate) fn travelled(time: f64, point: &Vector3<f64>, flight: &FlightCondition) -> f64 {
    flight.speed() * time + flight.direction().dot(point)
}

/// A discrete 1-cos gust (module notes).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gust {
    /// Peak gust velocity w₀ [m/s] (signed: along `direction`).
    pub amplitude: f64,
    /// Gradient length H [m]: the distance from the gust edge to its peak (the gust is 2H long).
    pub gradient_length: f64,
    /// Unit direction of the gust velocity, a-components (e.g. [0, 0, 1] for an upward gust).
    pub direction: Vector3<f64>,
    /// Time t₀ at which the gust edge reaches the origin of frame a [s].
    pub start_time: f64,
}

/// A gust value out of range: the field (as in the deck's `[gust]` table) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct GustError {
    /// `gradient_length`, `amplitude`, `start_time` or `direction`.
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
}

impl GustError {
    fn new(field: &'static str, message: String) -> Self {
        Self { field, message }
    }
}

impl std::fmt::Display for GustError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl Gust {
    /// An upward (a3) 1-cos gust of peak `amplitude` [m/s] and gradient length `gradient_length`
    /// [m] whose edge reaches the origin of frame a at `start_time` [s].
    pub fn vertical(amplitude: f64, gradient_length: f64, start_time: f64) -> Self {
        Self {
            amplitude,
            gradient_length,
            direction: Vector3::z(),
            start_time,
        }
    }

    /// Checks the gust: finite, a gradient length in (0, [`MAX_GRADIENT_LENGTH`]], a peak within
    /// ±[`MAX_GUST_VELOCITY`] and a unit direction. The error names the field that is wrong
    /// and says why.
    pub fn check(&self) -> Result<(), GustError> {
        if !(self.gradient_length.is_finite()
            && self.gradient_length > 0.0
            && self.gradient_length <= MAX_GRADIENT_LENGTH)
        {
            return Err(GustError::new(
                "gradient_length",
                format!(
                    "the gust gradient length must be positive and at most \
                     {MAX_GRADIENT_LENGTH} m (got {} m; CS-25.341 uses 9-107 m)",
                    self.gradient_length
                ),
            ));
        }
        if !(self.amplitude.is_finite() && self.amplitude.abs() <= MAX_GUST_VELOCITY) {
            return Err(GustError::new(
                "amplitude",
                format!(
                    "the gust velocity must be finite and at most {MAX_GUST_VELOCITY} m/s in \
                     size (got {} m/s)",
                    self.amplitude
                ),
            ));
        }
        if !self.start_time.is_finite() {
            return Err(GustError::new(
                "start_time",
                format!(
                    "the gust start time must be finite (got {})",
                    self.start_time
                ),
            ));
        }
        let unit = (self.direction.norm() - 1.0).abs() < 1e-9;
        if !unit {
            return Err(GustError::new(
                "direction",
                format!(
                    "the gust direction must be a unit vector (got {:?}, length {})",
                    self.direction.as_slice(),
                    self.direction.norm()
                ),
            ));
        }
        Ok(())
    }

    /// The gust velocity w and its rate ẇ (a-components) [m/s, m/s²] at time `time` at the
    /// undeformed point `point` (a) of a structure flying at `flight`.
    pub fn velocity(
        &self,
        time: f64,
        point: &Vector3<f64>,
        flight: &FlightCondition,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let speed = flight.speed();
        let xi = travelled(time - self.start_time, point, flight);
        let h = self.gradient_length;
        if !(0.0..=2.0 * h).contains(&xi) {
            return (Vector3::zeros(), Vector3::zeros());
        }
        let phase = std::f64::consts::PI * xi / h;
        let w = 0.5 * self.amplitude * (1.0 - phase.cos());
        let wdot = 0.5 * self.amplitude * phase.sin() * std::f64::consts::PI * speed / h;
        (self.direction * w, self.direction * wdot)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flight(speed: f64) -> FlightCondition {
        FlightCondition {
            velocity: Vector3::new(0.0, speed, 0.0),
            angular_velocity: Vector3::zeros(),
            air_density: 0.0889,
            gravity: Vector3::zeros(),
        }
    }

    #[test]
    fn one_minus_cosine_shape_peak_and_rate() {
        // CS-25.341: U_ds/2 (1 − cos(π s / H)), peak U_ds at s = H, zero at s = 0 and 2H.
        let g = Gust::vertical(2.0, 10.0, 1.0);
        let f = flight(25.0);
        let at = |t: f64| g.velocity(t, &Vector3::zeros(), &f);
        assert_eq!(at(0.99).0, Vector3::zeros());
        assert!((at(1.0 + 10.0 / 25.0).0[2] - 2.0).abs() < 1e-12);
        assert!(at(1.0 + 20.0 / 25.0).0[2].abs() < 1e-12);
        assert_eq!(at(1.81).0, Vector3::zeros());
        // ẇ against a central difference of w.
        let t = 1.0 + 3.0 / 25.0;
        let h = 1e-6;
        let fd = (at(t + h).0[2] - at(t - h).0[2]) / (2.0 * h);
        assert!(
            (at(t).1[2] - fd).abs() < 1e-6 * fd.abs(),
            "{} {fd}",
            at(t).1[2]
        );
        // A point 2 m forward meets the gust 2/U s earlier.
        let ahead = g
            .velocity(t - 2.0 / 25.0, &Vector3::new(0.0, 2.0, 0.0), &f)
            .0;
        assert!((ahead - at(t).0).norm() < 1e-12);
    }

    #[test]
    fn bad_gusts_are_named() {
        let mut g = Gust::vertical(2.0, 1e6, 0.0);
        assert!(g.check().unwrap_err().message.contains("gradient length"));
        g.gradient_length = 10.0;
        g.amplitude = f64::NAN;
        assert!(g.check().unwrap_err().message.contains("gust velocity"));
        g.amplitude = 1.0;
        g.direction = Vector3::new(0.0, 0.0, 2.0);
        assert!(g.check().unwrap_err().message.contains("unit vector"));
    }
}
