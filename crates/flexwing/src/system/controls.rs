//! Controls as states: every control input of the model (flap deflections, thrust and other
//! control forces) is an unknown of the system with one equation of its own, so that a control
//! is an input (the pilot sets it) or a trim unknown (the trim finds it) on one layout.
//!
//! - Prescribed (dynamics, and every control the trim does not find): `s_k − u_k = 0`, with u_k
//!   the k-th entry of [`Inputs::controls`].
//! - Trimmed (theory.md §4.2, formulation A): the free structure's three translations are fixed
//!   by holding the reference node's displacement at zero, `û_ref,i = 0`, one row per trimmed
//!   control; the three total-force balances that this leaves are then met by the three trimmed
//!   controls (thrust fore-aft, elevator through the attitude it sets, a lateral one sideways).
//!
//! [`ControlForce`] applies a force control at its node; the flaps are read by the airloads of
//! their elements ([`crate::aero::PetersAirloads`]).

use nalgebra::Vector3;

use crate::rotation::{c_derivatives, c_matrix, contract_t};
use crate::scalar::{vec3, Scalar};
use crate::system::component::{Component, JacobianSink, Rows, StateView};
use crate::system::layout::NodeBlock;
use crate::system::Inputs;

/// The equations of the control states: prescribed values, or the trim conditions.
#[derive(Debug, Clone)]
pub struct ControlEquations {
    /// Index of the first control state; control k is state `start + k`.
    start: usize,
    /// For each control (one entry per control): `Some(i)` if it is the i-th trim unknown (its row is û_ref,i = 0).
    trimmed: Vec<Option<usize>>,
    /// First displacement unknown of the trim reference node (when any control is trimmed).
    reference: Option<usize>,
}

impl ControlEquations {
    /// The equations of the control states starting at `start`, one per entry of `trimmed`;
    /// `trimmed[k] = Some(i)` makes control k the i-th trim unknown, with the displacement of
    /// the reference node (`reference`, first of its û unknowns) as its condition.
    pub fn new(start: usize, trimmed: Vec<Option<usize>>, reference: Option<usize>) -> Self {
        debug_assert!(trimmed.iter().all(Option::is_none) || reference.is_some());
        Self {
            start,
            trimmed,
            reference,
        }
    }
}

impl Component for ControlEquations {
    fn name(&self) -> String {
        "control equations".into()
    }

    fn residual<T: Scalar>(
        &self,
        x: &StateView<'_, T>,
        _xdot: &StateView<'_, T>,
        inputs: &Inputs,
        r: &mut Rows<'_, T>,
    ) {
        for (k, &trimmed) in self.trimmed.iter().enumerate() {
            let row = self.start + k;
            match (trimmed, self.reference) {
                (Some(i), Some(u)) => r.add(row, x.get(u + i)),
                _ => {
                    let u = inputs.controls.get(k).copied().unwrap_or(0.0);
                    r.add(row, x.get(row) - T::of(u));
                }
            }
        }
    }

    fn jacobians(
        &self,
        _x: &StateView<'_, f64>,
        _xdot: &StateView<'_, f64>,
        _inputs: &Inputs,
        jac: &mut JacobianSink<'_>,
    ) {
        for (k, &trimmed) in self.trimmed.iter().enumerate() {
            let row = self.start + k;
            match (trimmed, self.reference) {
                (Some(i), Some(u)) => jac.dx(row, u + i, 1.0),
                _ => jac.dx(row, row, 1.0),
            }
        }
    }
}

/// A force control (thrust, a lateral trim force) acting at a node, scaled by the load factor:
/// `−λ s d` added to the node's force equilibrium (eq. 3.8), with d the unit direction (fixed in
/// frame a for a dead force, `C(θ̂)ᵀ d` turning with the node for a follower force).
#[derive(Debug, Clone)]
pub struct ControlForce {
    name: String,
    node: usize,
    block: NodeBlock,
    state: usize,
    direction: Vector3<f64>,
    follower: bool,
}

impl ControlForce {
    /// Control `name` (state index `state`) acting on node `node` (unknowns `block`) along
    /// `direction` (unit, a-components of the undeformed structure).
    pub fn new(
        name: String,
        node: usize,
        block: NodeBlock,
        state: usize,
        direction: Vector3<f64>,
        follower: bool,
    ) -> Self {
        Self {
            name,
            node,
            block,
            state,
            direction,
            follower,
        }
    }

    /// The rotation unknowns that turn the force, if it is a follower on a free node.
    fn turning(&self) -> Option<usize> {
        self.block.rotation().filter(|_| self.follower)
    }
}

impl Component for ControlForce {
    fn name(&self) -> String {
        format!("control force {} at node {}", self.name, self.node)
    }

    fn residual<T: Scalar>(
        &self,
        x: &StateView<'_, T>,
        _xdot: &StateView<'_, T>,
        inputs: &Inputs,
        r: &mut Rows<'_, T>,
    ) {
        let d: Vector3<T> = vec3(&self.direction);
        let d = match self.turning() {
            Some(th) => c_matrix(&x.vec3(th)).transpose() * d,
            None => d,
        };
        let s = x.get(self.state) * T::of(inputs.load_factor);
        r.add_vec3(self.block.start(), &(-d * s));
    }

    fn jacobians(
        &self,
        x: &StateView<'_, f64>,
        _xdot: &StateView<'_, f64>,
        inputs: &Inputs,
        jac: &mut JacobianSink<'_>,
    ) {
        let o = self.block.start();
        let lam = inputs.load_factor;
        let (d, turn) = match self.turning() {
            Some(th) => {
                let c = x.vec3(th);
                let dd = contract_t(&c_derivatives(&c), &self.direction);
                (c_matrix(&c).transpose() * self.direction, Some((th, dd)))
            }
            None => (self.direction, None),
        };
        for i in 0..3 {
            jac.dx(o + i, self.state, -lam * d[i]);
        }
        if let Some((th, dd)) = turn {
            let s = x.get(self.state) * lam;
            for i in 0..3 {
                for j in 0..3 {
                    jac.dx(o + i, th + j, -s * dd[(i, j)]);
                }
            }
        }
    }
}
