//! The geometrically exact beam: the mixed variational element (theory.md §3.2-3.4, §3.7) and
//! the node conditions that join elements, support them and load them (§3.6, §3.8), as
//! components of a system.

pub mod element;

use std::sync::LazyLock;

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::rotation::{c_derivatives, c_matrix, contract_t, nearest_chart, other_chart_jacobian};
use crate::scalar::{mat3, vec3, Scalar};
use crate::system::component::{Component, JacobianSink, Rows, StateView};
use crate::system::layout::{ElementBlock, NodeBlock};
use crate::system::Inputs;
use element::{ElementConstants, LoadState, NR, NX};

/// The 3x3 blocks of the element Jacobians that can be nonzero, computed once.
static PATTERN_X: LazyLock<Vec<(usize, usize)>> = LazyLock::new(element::pattern_x);
static PATTERN_XDOT: LazyLock<Vec<(usize, usize)>> = LazyLock::new(element::pattern_xdot);

/// One beam element: its 18 unknowns and equations, its contributions to the equilibrium of its
/// two end nodes (eqs. 3.2-3.3), and the node terms ∓û, ∓θ̂ of its compatibility equations (3.9).
#[derive(Debug, Clone)]
pub struct BeamElement {
    index: usize,
    constants: ElementConstants,
    block: ElementBlock,
    nodes: [NodeBlock; 2],
}

impl BeamElement {
    /// Element `index` with its constants, its unknowns and those of its start and end nodes.
    pub fn new(
        index: usize,
        constants: ElementConstants,
        block: ElementBlock,
        nodes: [NodeBlock; 2],
    ) -> Self {
        Self {
            index,
            constants,
            block,
            nodes,
        }
    }

    /// The element's constants (geometry, section, loads).
    pub fn constants(&self) -> &ElementConstants {
        &self.constants
    }

    /// Global row of element row `r` (0..30: the element's own 18, then the 6 + 6 node rows).
    fn global_row(&self, r: usize) -> usize {
        match r {
            0..18 => self.block.index(r),
            18..24 => self.nodes[0].start() + r - 18,
            _ => self.nodes[1].start() + r - 24,
        }
    }
}

impl Component for BeamElement {
    fn name(&self) -> String {
        format!("beam element {}", self.index)
    }

    fn residual<T: Scalar>(
        &self,
        x: &StateView<'_, T>,
        xdot: &StateView<'_, T>,
        inputs: &Inputs,
        r: &mut Rows<'_, T>,
    ) {
        let o = self.block.start();
        let xe: [T; NX] = x.gather(o);
        let xde: [T; NX] = xdot.gather(o);
        let mut re = [T::zero(); NR];
        element::residual(&self.constants, &LoadState::of(inputs), &xe, &xde, &mut re);
        r.add_slice(o, &re[..NX]);
        // The node terms ∓û, ∓θ̂ of eq. (3.9); θ̂ in the chart of the element's θ (§1.3).
        let theta_e = x.vec3(self.block.theta());
        for (node, row, sign) in [(self.nodes[0], o, -1.0), (self.nodes[1], o + 6, 1.0)] {
            let Some(n) = node.displacement() else {
                continue;
            };
            let (theta_n, _) = nearest_chart(&x.vec3(n + 3), &theta_e);
            r.add_vec3(row, &(x.vec3(n) * T::of(sign)));
            r.add_vec3(row + 3, &(theta_n * T::of(sign)));
        }
        let [start, end] = self.nodes;
        r.add_slice(start.start(), &re[18..24]);
        r.add_slice(end.start(), &re[24..30]);
    }

    fn jacobians(
        &self,
        x: &StateView<'_, f64>,
        xdot: &StateView<'_, f64>,
        inputs: &Inputs,
        jac: &mut JacobianSink<'_>,
    ) {
        let o = self.block.start();
        let xe: [f64; NX] = x.gather(o);
        let xde: [f64; NX] = xdot.gather(o);
        let mut ja = SMatrix::<f64, NR, NX>::zeros();
        let mut jb = SMatrix::<f64, NR, NX>::zeros();
        element::jacobians(
            &self.constants,
            &LoadState::of(inputs),
            &xe,
            &xde,
            &mut ja,
            &mut jb,
        );
        for &(rg, cg) in PATTERN_X.iter() {
            for i in 0..3 {
                let row = self.global_row(3 * rg + i);
                for j in 0..3 {
                    jac.dx(row, o + 3 * cg + j, ja[(3 * rg + i, 3 * cg + j)]);
                }
            }
        }
        if jac.wants_dxdot() {
            for &(rg, cg) in PATTERN_XDOT.iter() {
                for i in 0..3 {
                    let row = self.global_row(3 * rg + i);
                    for j in 0..3 {
                        jac.dxdot(row, o + 3 * cg + j, jb[(3 * rg + i, 3 * cg + j)]);
                    }
                }
            }
        }
        let theta_e = x.vec3(self.block.theta());
        for (node, row, sign) in [(self.nodes[0], o, -1.0), (self.nodes[1], o + 6, 1.0)] {
            let Some(n) = node.displacement() else {
                continue;
            };
            for i in 0..3 {
                jac.dx(row + i, n + i, sign);
            }
            let theta_n = x.vec3(n + 3);
            let g = match nearest_chart(&theta_n, &theta_e) {
                (_, true) => other_chart_jacobian(&theta_n) * sign,
                (_, false) => Matrix3::identity() * sign,
            };
            for i in 0..3 {
                for j in 0..3 {
                    jac.dx(row + 3 + i, n + 3 + j, g[(i, j)]);
                }
            }
        }
    }
}

/// Concentrated loads at a node, summed (theory.md §3.8).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NodeLoad {
    /// Dead force (a) [N].
    pub dead_force: Vector3<f64>,
    /// Dead moment (a) [N m].
    pub dead_moment: Vector3<f64>,
    /// Follower force, in the undeformed frame `c_ab` carried by the node's rotation [N].
    pub follower_force: Vector3<f64>,
    /// Follower moment, likewise [N m].
    pub follower_moment: Vector3<f64>,
    /// Undeformed frame used for follower loads (from an adjacent element).
    pub c_ab: Matrix3<f64>,
}

impl NodeLoad {
    fn has_follower(&self) -> bool {
        self.follower_force != Vector3::zeros() || self.follower_moment != Vector3::zeros()
    }
}

/// The conditions of one node (eq. 3.8): the support reactions of a clamped node, and the
/// concentrated loads, scaled by the load factor. The elements add their end contributions.
#[derive(Debug, Clone)]
pub struct NodeConditions {
    index: usize,
    block: NodeBlock,
    load: NodeLoad,
}

impl NodeConditions {
    /// Node `index` with its unknowns (free or clamped) and its concentrated loads.
    pub fn new(index: usize, block: NodeBlock, load: NodeLoad) -> Self {
        Self { index, block, load }
    }
}

impl Component for NodeConditions {
    fn name(&self) -> String {
        format!("node {}", self.index)
    }

    fn residual<T: Scalar>(
        &self,
        x: &StateView<'_, T>,
        _xdot: &StateView<'_, T>,
        inputs: &Inputs,
        r: &mut Rows<'_, T>,
    ) {
        let o = self.block.start();
        if let Some(rr) = self.block.reactions() {
            for i in 0..6 {
                r.add(o + i, -x.get(rr + i));
            }
        }
        let nl = &self.load;
        let mut f: Vector3<T> = vec3(&nl.dead_force);
        let mut m: Vector3<T> = vec3(&nl.dead_moment);
        if nl.has_follower() {
            let t = match self.block.rotation() {
                Some(th) => c_matrix(&x.vec3(th)).transpose() * mat3::<T>(&nl.c_ab),
                None => mat3::<T>(&nl.c_ab),
            };
            f += t * vec3::<T>(&nl.follower_force);
            m += t * vec3::<T>(&nl.follower_moment);
        }
        let lam = T::of(inputs.load_factor);
        r.add_vec3(o, &(-f * lam));
        r.add_vec3(o + 3, &(-m * lam));
    }

    fn jacobians(
        &self,
        x: &StateView<'_, f64>,
        _xdot: &StateView<'_, f64>,
        inputs: &Inputs,
        jac: &mut JacobianSink<'_>,
    ) {
        let o = self.block.start();
        if let Some(rr) = self.block.reactions() {
            for i in 0..6 {
                jac.dx(o + i, rr + i, -1.0);
            }
            return;
        }
        let (Some(th), true) = (self.block.rotation(), self.load.has_follower()) else {
            return;
        };
        let nl = &self.load;
        let theta = x.vec3(th);
        let dc = c_derivatives(&theta);
        let lam = -inputs.load_factor;
        let df = contract_t(&dc, &(nl.c_ab * nl.follower_force)) * lam;
        let dm = contract_t(&dc, &(nl.c_ab * nl.follower_moment)) * lam;
        for (r0, blk) in [(o, df), (o + 3, dm)] {
            for i in 0..3 {
                for j in 0..3 {
                    jac.dx(r0 + i, th + j, blk[(i, j)]);
                }
            }
        }
    }
}
