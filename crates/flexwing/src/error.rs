//! Errors of the solvers. A solve that fails returns one of these, never a result.

/// Why a solve failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error, serde::Serialize)]
pub enum SolveError {
    /// Newton did not reach the tolerance, even with load stepping.
    #[error(
        "Newton did not converge: {iterations} iterations, scaled residual {residual_norm:.3e} \
         (tolerance {tolerance:.1e}){}",
        load_note(*.load_factor)
    )]
    NotConverged {
        iterations: usize,
        residual_norm: f64,
        tolerance: f64,
        load_factor: f64,
    },
    /// The Jacobian could not be factorised.
    #[error("the Jacobian is singular ({detail}); the structure may be unconstrained or at a limit point")]
    SingularJacobian { detail: String },
    /// The residual became NaN or infinite.
    #[error("the residual is not finite (NaN or infinity) at load factor {load_factor:.4}")]
    NotFinite { load_factor: f64 },
    /// The eigen-solver failed.
    #[error("eigenvalue solve failed: {0}")]
    Eigen(String),
    /// A solver setting or input is invalid (says which and why).
    #[error("invalid input: {0}")]
    BadInput(String),
    /// The model handed to a study cannot be assembled.
    #[error("invalid model: {0}")]
    Model(#[from] ModelError),
}

/// Why a model cannot be turned into a system of equations.
#[derive(Debug, Clone, PartialEq, thiserror::Error, serde::Serialize)]
pub enum ModelError {
    #[error("the model has no elements")]
    Empty,
    #[error(
        "no node is clamped: the structure is free-floating (free flight needs the aircraft model)"
    )]
    NoSupport,
    #[error("{what} refers to node {node}, but the model has {count} nodes")]
    BadNode {
        what: String,
        node: usize,
        count: usize,
    },
    #[error("node {node} is not connected to any element")]
    IsolatedNode { node: usize },
    #[error("element {element}: {reason}")]
    BadElement { element: usize, reason: String },
}

/// "; reached load factor x of 1" for load-stepped solves, nothing where there is no load factor
/// (NaN, e.g. a time step).
fn load_note(load_factor: f64) -> String {
    if load_factor.is_nan() {
        String::new()
    } else {
        format!("; reached load factor {load_factor:.4} of 1")
    }
}
