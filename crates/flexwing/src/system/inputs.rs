//! The inputs of the residual `R(x, ẋ, inputs)`: everything that is not a state but may change
//! between two evaluations of one system: time, load factor, flight condition, control
//! deflections.
//!
//! A [`crate::system::System`] is immutable once built; the operating point of a study (the flight
//! speed of a sweep, the load factor of a continuation, the time of a march) travels in an
//! [`Inputs`] value. A trim solver makes some of these unknowns; a sweep needs no hidden state.

use nalgebra::Vector3;

/// The flight condition: motion of frame a relative to the air at rest (theory.md §1.4, §2.5, §6),
/// the air density and gravity, all in a-components.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FlightCondition {
    /// Velocity of the origin of frame a [m/s] (a2 forward for the wings of theory.md §6).
    pub velocity: Vector3<f64>,
    /// Angular velocity of frame a [rad/s].
    pub angular_velocity: Vector3<f64>,
    /// Air density for the airloads [kg/m^3].
    pub air_density: f64,
    /// Gravity vector g_a [m/s^2] (zero when gravity is off).
    pub gravity: Vector3<f64>,
}

impl FlightCondition {
    /// Flight speed |v_a| [m/s].
    pub fn speed(&self) -> f64 {
        self.velocity.norm()
    }

    /// Direction of flight: that of the frame velocity, or a2 (forward, theory.md §6) when the
    /// frame is at rest.
    pub fn direction(&self) -> Vector3<f64> {
        self.velocity.try_normalize(0.0).unwrap_or_else(Vector3::y)
    }

    /// The same condition at another flight speed [m/s], in the same direction and with the same
    /// angular velocity, density and gravity.
    pub fn with_speed(&self, speed: f64) -> Self {
        Self {
            velocity: speed * self.direction(),
            ..*self
        }
    }
}

/// All inputs of one residual evaluation.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Inputs {
    /// Time [s] (0 for a steady state).
    pub time: f64,
    /// Load factor λ of a continuation: multiplies every applied load, gravity and the airloads
    /// (1 = the full load).
    pub load_factor: f64,
    /// Flight condition: motion v_a, ω_a of frame a, air density and gravity (a-components).
    pub flight: FlightCondition,
    /// Control-surface deflections [rad], one per control of the system
    /// ([`crate::system::System::n_controls`]; none yet: flaps come with the aircraft).
    pub controls: Vec<f64>,
    /// An atmospheric gust the lifting elements fly through (None: still air).
    pub gust: Option<crate::aero::gust::Gust>,
    /// Continuous turbulence the lifting elements fly through (None: none); adds to `gust`.
    pub turbulence: Option<crate::aero::turbulence::Turbulence>,
}

impl Inputs {
    /// Steady inputs at full load for a flight condition.
    pub fn steady(flight: FlightCondition) -> Self {
        Self {
            time: 0.0,
            load_factor: 1.0,
            flight,
            controls: Vec::new(),
            gust: None,
            turbulence: None,
        }
    }

    /// The same inputs at another load factor.
    pub fn at_load(&self, load_factor: f64) -> Self {
        Self {
            load_factor,
            ..self.clone()
        }
    }

    /// The same inputs at another flight speed (see [`FlightCondition::with_speed`]).
    pub fn at_speed(&self, speed: f64) -> Self {
        Self {
            flight: self.flight.with_speed(speed),
            ..self.clone()
        }
    }
}
