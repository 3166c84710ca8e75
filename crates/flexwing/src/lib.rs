//! # flexwing
//!
//! Nonlinear aeroelasticity and flight dynamics of very flexible aircraft, after Patil, Hodges &
//! Cesnik (J. Aircraft 38(1), 2001): geometrically exact intrinsic beams in the mixed variational
//! form of Hodges (1990), assembled into one residual `R(x, xdot) = 0` with analytic sparse
//! Jacobians, and three solutions on it: nonlinear steady state (Newton), stability (the
//! linearised pencil) and time marching (implicit midpoint space-time steps).
//!
//! Conventions (see `docs/theory-notes.md`; equation tags refer to `shared/docs/theory.md`):
//! - SI units throughout (m, s, kg, N, rad).
//! - Frames: `a` is the global (assembly) frame, `b` the undeformed section frame, `B` the
//!   deformed one. `C^{ab}` maps b-components to a-components. Displacements and rotation
//!   parameters are in a; internal forces, moments, velocities and momenta in B.
//! - Rotations are Wiener-Milenkovic parameters with the continuous rescaling of eq. §1.3 option 2,
//!   valid for any rotation angle.
//! - The library never prints and never touches files except `deck::load_file`.

pub mod aero;
pub mod beam;
pub mod deck;
pub mod error;
pub mod flutter;
pub mod model;
pub mod presets;
pub mod rotation;
pub mod scalar;
pub mod section;
pub mod system;

pub mod eigen;
pub mod modes;
pub mod newton;
pub mod static_solve;
pub mod study;
pub mod transient;

pub use aero::{airloads, atmosphere, peters};
pub use beam::element;
pub use error::SolveError;
pub use model::Model;
