//! # flexwing
//!
//! Nonlinear aeroelasticity and flight dynamics of very flexible aircraft, after Patil, Hodges &
//! Cesnik (J. Aircraft 38(1), 2001): geometrically exact intrinsic beams in the mixed variational
//! form of Hodges (1990), assembled into one residual `R(x, ẋ, inputs) = 0` with analytic sparse
//! Jacobians, and three solutions on it: nonlinear steady state (Newton), stability (the
//! linearised pencil) and time marching (implicit midpoint space-time steps).
//!
//! A [`system::System`] is a [`system::StateLayout`] (the only owner of state offsets) and a list
//! of [`system::Component`]s (beam elements, node conditions, Peters airloads, or your own); the
//! operating point travels as [`system::Inputs`]. `docs/architecture.md` draws the data flow.
//! Start from [`prelude`]:
//!
//! ```
//! use flexwing::prelude::*;
//! let deck = deck::read_str(deck::PATIL_WING, deck::PATIL_WING_NAME, &[]).unwrap();
//! let model = deck.to_model().unwrap();
//! let system = System::with_options(&model, &deck.system_options(false)).unwrap();
//! let modes = modes::modes(&system, &system.initial_state(), 1).unwrap();
//! // First flatwise bending of the Patil wing: 2.247 rad/s with 8 elements (paper Table 2: 2.247).
//! assert!((modes[0].frequency - 2.247).abs() < 1e-3);
//! ```
//!
//! Conventions (see `docs/theory-notes.md`; equation tags refer to `shared/docs/theory.md`):
//! - SI units throughout (m, s, kg, N, rad).
//! - Frames: `a` is the global (assembly) frame, `b` the undeformed section frame, `B` the
//!   deformed one. `C^{ab}` maps b-components to a-components. Displacements and rotation
//!   parameters are in a; internal forces, moments, velocities and momenta in B.
//! - Rotations are Wiener-Milenkovic parameters, switched to their other chart past
//!   [`rotation::CHART_SWITCH`] (§1.3), valid for any rotation about any axes.
//! - The library never prints and never touches files except `deck::load_file`.

#![warn(missing_docs)]

pub mod aero;
pub mod aircraft;
pub mod analysis;
pub mod beam;
pub mod deck;
pub mod error;
pub mod model;
pub mod presets;
pub mod rotation;
pub mod scalar;
pub mod section;
pub mod solve;
pub mod system;
pub mod vtk;

pub use analysis::{
    flight, flutter, flutter_boundary, flutter_point, jobs, lco, param_study, report, study,
};
pub use solve::{eigen, modes, newton, static_solve, transient, trim};

/// The types most programs need, in one import.
pub mod prelude {
    pub use crate::deck::{self, Deck};
    pub use crate::error::{ModelError, SolveError};
    pub use crate::flutter::{self, StabilityParams, StabilityResult};
    pub use crate::model::Model;
    pub use crate::modes::{self, Mode};
    pub use crate::static_solve::{self, SteadyParams, SteadySolution};
    pub use crate::system::{
        Component, FlightCondition, Inputs, StateLayout, System, SystemBuilder, SystemOptions,
    };
    pub use crate::transient::{Scheme, Transient, TransientParams};
}

pub use aero::{airloads, atmosphere, gust, peters, turbulence};
pub use beam::element;
pub use error::SolveError;
pub use model::Model;
