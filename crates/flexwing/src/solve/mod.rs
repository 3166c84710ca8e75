//! The solutions of one residual R(x, ẋ, inputs) = 0 (theory.md §6-8): Newton on a sparse
//! system, the nonlinear steady state with load stepping, the linearised pencil and its
//! eigenpairs, modes, and time marching. The solvers know nothing about wings: they see a
//! [`crate::system::System`] (or, for Newton, any [`newton::Problem`]).

pub mod eigen;
pub mod krylov;
pub mod modes;
pub mod newton;
pub mod static_solve;
pub mod transient;
pub mod trim;
