//! Analyses built on the solvers, as an aeroelastician runs them: stability sweeps over flight
//! speed with flutter and divergence detection, the paper's studies (frequency tables, flutter
//! against deflection, parametric flutter cases), and the reports users and bindings read.

pub mod flight;
pub mod flutter;
pub mod flutter_boundary;
pub mod flutter_point;
pub mod jobs;
pub mod lco;
pub mod param_study;
pub mod report;
pub mod study;
