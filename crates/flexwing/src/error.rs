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
        /// Newton iterations spent (summed over all load steps of a load-stepped solve).
        iterations: usize,
        /// Max-norm of the scaled residual (theory.md §3.8) when the solve gave up.
        residual_norm: f64,
        /// Max-norm tolerance on the scaled residual that was not met.
        tolerance: f64,
        /// Last load factor λ that converged (1 = full load); NaN where there is no load
        /// stepping (a single Newton solve, a time step).
        load_factor: f64,
    },
    /// A trim of a free-flying model did not converge.
    #[error("the trim failed: {detail}")]
    TrimFailed {
        /// What failed and the worst unmet equation.
        detail: String,
    },
    /// The Jacobian could not be factorised.
    #[error(
        "the Jacobian is singular ({detail}); the structure may be unconstrained (a mechanism), \
         over-constrained (e.g. clamped at both ends with rigid EA, or parallel rigid members), or \
         at a limit point of its load path"
    )]
    SingularJacobian {
        /// What failed (factorisation message or the first unknown with a non-finite step).
        detail: String,
    },
    /// The residual became NaN or infinite.
    #[error("the residual is not finite (NaN or infinity) at load factor {load_factor:.4}")]
    NotFinite {
        /// Load factor λ at which the residual was evaluated; NaN where there is no load stepping.
        load_factor: f64,
    },
    /// The bending correction of an element is outside the range where it improves on the plain
    /// element (see [`crate::beam::element::CHORD_CORRECTION_LIMIT`]).
    #[error(
        "element {element}: the bending correction turns its chord by {angle:.3} rad, beyond \
         its range ({limit} rad): the mesh is too coarse for this load. Refine the mesh (elements \
         about {suggested_length:.3e} m long here), or switch the correction off (deck \
         solver.bending_correction = false, CLI --plain-element)"
    )]
    MeshTooCoarse {
        /// Index of the element with the largest correction angle.
        element: usize,
        /// Its correction angle |γ_c| [rad].
        angle: f64,
        /// The limit [rad].
        limit: f64,
        /// An element length [m] that would bring it to half the limit (γ_c ∝ ΔL²).
        suggested_length: f64,
    },
    /// A free motion grew faster than the linearised roots allow: numerical, not physical.
    #[error(
        "the motion grew to {amplitude:.3e} m at t = {time:.4} s, more than {bound:.3e} m, which \
         is {factor} times what the largest growth rate of the linearised roots ({rate:.4} 1/s) \
         allows: spurious (numerical) growth. Use a damping scheme (bdf2, theta > 0.5) or a \
         smaller time step"
    )]
    SpuriousGrowth {
        /// When the bound was passed [s since the start of the march].
        time: f64,
        /// Largest element-centre displacement from the reference state [m].
        amplitude: f64,
        /// The bound it passed [m].
        bound: f64,
        /// The largest real part of the linearised roots used for the bound [1/s].
        rate: f64,
        /// The allowance factor ([`crate::transient::SPURIOUS_GROWTH_FACTOR`]).
        factor: f64,
    },
    /// The eigen-solver failed.
    #[error("eigenvalue solve failed: {0}")]
    Eigen(String),
    /// A converged state lies outside the range in which a model holds (e.g. an angle of attack
    /// beyond a stall table): not an answer.
    #[error("the solution left the range of a model: {0}")]
    OutsideModel(String),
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
    /// The model has no beam elements.
    #[error("the model has no elements")]
    Empty,
    /// No node is clamped to frame a and the model has no trim: the structure would have free
    /// rigid-body motion with nothing to fix its steady state.
    #[error(
        "no node is clamped and the model has no trim: a free-flying structure needs a trim \
         (reference point and trimmed controls) for its steady state"
    )]
    NoSupport,
    /// The trim of a free-flying model is not well posed.
    #[error("trim: {0}")]
    BadTrim(String),
    /// An item refers to a node index that does not exist.
    #[error("{what} refers to node {node}, but the model has {count} nodes")]
    BadNode {
        /// The referring item, e.g. "element 3" or "point load 0".
        what: String,
        /// The node index it refers to.
        node: usize,
        /// Number of nodes in the model.
        count: usize,
    },
    /// A node is not an end of any element.
    #[error("node {node} is not connected to any element")]
    IsolatedNode {
        /// Index of the unconnected node.
        node: usize,
    },
    /// An element (or an item attached to it) is invalid.
    #[error("element {element}: {reason}")]
    BadElement {
        /// Index of the element.
        element: usize,
        /// What is wrong with it (length, mass matrix, airfoil data, a missing element, ...).
        reason: String,
    },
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
