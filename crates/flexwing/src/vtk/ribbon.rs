//! The beam as a ribbon of its chord: geometry of a model, and its state on a system.

use nalgebra::Vector3;

use crate::model::Model;
use crate::rotation;
use crate::system::System;

/// Width of the ribbon of a member without aerodynamic data, as a fraction of the member's
/// length, centred on the reference axis.
pub const DEFAULT_WIDTH_FRACTION: f64 = 0.05;

/// Which of the three points of a ribbon section a point is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RibbonPoint {
    /// The leading edge: the reference axis plus `reference_axis · chord` along b2.
    LeadingEdge,
    /// The trailing edge: the reference axis minus `(1 − reference_axis) · chord` along b2.
    TrailingEdge,
    /// On the beam reference axis (the node itself).
    ReferenceAxis,
}

/// A cell of the ribbon.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// VTK cell type ([`super::VTK_QUAD`] between the edges, [`super::VTK_LINE`] on the axis).
    pub kind: u8,
    /// Point indices (a quad runs leading edge i, leading edge i+1, trailing edge i+1,
    /// trailing edge i).
    pub points: Vec<usize>,
    /// The element it draws.
    pub element: usize,
    /// The element's member.
    pub member: usize,
    /// Width of the ribbon over the element [m]: the aerodynamic chord of a lifting element,
    /// [`DEFAULT_WIDTH_FRACTION`] of the member's length otherwise.
    pub width: f64,
}

/// The undeformed ribbon of a model. Each member has its own points (a node shared by two
/// members appears in each), three per node: leading edge, trailing edge, reference axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Ribbon {
    /// Undeformed positions of the points, frame a [m].
    pub points: Vec<Vector3<f64>>,
    /// The node each point belongs to.
    pub nodes: Vec<usize>,
    /// What each point is.
    pub kinds: Vec<RibbonPoint>,
    /// Offset of each point from its node, undeformed, a-components [m].
    pub offsets: Vec<Vector3<f64>>,
    /// Member index of each point.
    pub members: Vec<usize>,
    /// Quads and lines, element by element.
    pub cells: Vec<Cell>,
    n_nodes: usize,
    n_elements: usize,
}

/// The ribbon at one state of a system.
#[derive(Debug, Clone, PartialEq)]
pub struct RibbonState {
    /// Deformed positions, frame a [m]: exactly `ribbon.points[p] + displacement[p]` (computed
    /// as that sum, so ParaView's Warp By Vector of the reference ribbon by `displacement`
    /// gives these points bit for bit).
    pub points: Vec<Vector3<f64>>,
    /// Displacement of each point from the undeformed ribbon, a-components [m]:
    /// `u + (C(θ)ᵀ − I) r` for the node's displacement u, rotation parameters θ and the point's
    /// offset r.
    pub displacement: Vec<Vector3<f64>>,
    /// Rotation vector φ n of the node of each point (the rotation from b to B), a-components
    /// [rad], φ in [0, π].
    pub rotation: Vec<Vector3<f64>>,
    /// Internal force F of the element of each cell, deformed-section (B) components [N].
    pub force: Vec<Vector3<f64>>,
    /// Internal moment M of the element of each cell, B components [N m].
    pub moment: Vec<Vector3<f64>>,
}

/// The ribbon does not fit the system or the state it is asked to draw.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the ribbon has {ribbon} {what}, the system {system}: build both from the same model")]
pub struct Mismatch {
    pub(super) what: &'static str,
    pub(super) ribbon: usize,
    pub(super) system: usize,
}

/// Offset of the leading and trailing edge from the reference axis of one element (a): the
/// unit b2, chord (or default width) and reference-axis fraction.
fn element_section(model: &Model, e: usize, member_length: f64) -> (Vector3<f64>, f64, f64) {
    let el = &model.elements[e];
    let b2 = el.c_ab.column(1).into_owned();
    match &el.aero {
        Some(a) => (b2, a.chord, a.reference_axis),
        None => (b2, DEFAULT_WIDTH_FRACTION * member_length, 0.5),
    }
}

impl Ribbon {
    /// The ribbon of `model`. At a node inside a member, b2, chord and reference-axis fraction
    /// are the mean of the two adjacent elements' (b2 normalised); at a member's ends, its end
    /// element's.
    pub fn new(model: &Model) -> Self {
        let mut r = Ribbon {
            points: Vec::new(),
            nodes: Vec::new(),
            kinds: Vec::new(),
            offsets: Vec::new(),
            members: Vec::new(),
            cells: Vec::new(),
            n_nodes: model.nodes.len(),
            n_elements: model.elements.len(),
        };
        for (m, member) in model.members.iter().enumerate() {
            let length: f64 = member
                .elements
                .clone()
                .map(|e| model.elements[e].length)
                .sum();
            let elements: Vec<usize> = member.elements.clone().collect();
            let first = r.points.len();
            for (i, &node) in member.nodes.iter().enumerate() {
                // Elements of the member at node i: the one ending there, the one starting.
                let adjacent: Vec<usize> = [i.checked_sub(1), Some(i)]
                    .into_iter()
                    .flatten()
                    .filter_map(|k| elements.get(k).copied())
                    .collect();
                let sections: Vec<_> = adjacent
                    .iter()
                    .map(|&e| element_section(model, e, length))
                    .collect();
                let n = sections.len() as f64;
                let b2 = sections
                    .iter()
                    .fold(Vector3::zeros(), |s, (b, _, _)| s + b)
                    .normalize();
                let chord = sections.iter().map(|s| s.1).sum::<f64>() / n;
                let axis = sections.iter().map(|s| s.2).sum::<f64>() / n;
                let x = model.nodes[node].position;
                for (kind, offset) in [
                    (RibbonPoint::LeadingEdge, b2 * (axis * chord)),
                    (RibbonPoint::TrailingEdge, b2 * (-(1.0 - axis) * chord)),
                    (RibbonPoint::ReferenceAxis, Vector3::zeros()),
                ] {
                    r.points.push(x + offset);
                    r.nodes.push(node);
                    r.kinds.push(kind);
                    r.offsets.push(offset);
                    r.members.push(m);
                }
            }
            for (i, &e) in elements.iter().enumerate() {
                let (le, te, axis) = (first + 3 * i, first + 3 * i + 1, first + 3 * i + 2);
                let width = element_section(model, e, length).1;
                r.cells.push(Cell {
                    kind: super::VTK_QUAD,
                    points: vec![le, le + 3, te + 3, te],
                    element: e,
                    member: m,
                    width,
                });
                r.cells.push(Cell {
                    kind: super::VTK_LINE,
                    points: vec![axis, axis + 3],
                    element: e,
                    member: m,
                    width,
                });
            }
        }
        r
    }

    /// The ribbon at the scaled state `x` of `system` (built from the same model).
    pub fn state(&self, system: &System, x: &[f64]) -> Result<RibbonState, Mismatch> {
        let check = |what, ribbon, system| {
            if ribbon == system {
                Ok(())
            } else {
                Err(Mismatch {
                    what,
                    ribbon,
                    system,
                })
            }
        };
        check("nodes", self.n_nodes, system.n_nodes())?;
        check("elements", self.n_elements, system.n_elements())?;
        check("unknowns (state length)", system.len(), x.len())?;
        let nodes: Vec<_> = (0..self.n_nodes)
            .map(|j| {
                let s = system.node_state(x, j);
                (s.u, rotation::c_matrix(&s.theta).transpose(), s.theta)
            })
            .collect();
        let mut out = RibbonState {
            points: Vec::with_capacity(self.points.len()),
            displacement: Vec::with_capacity(self.points.len()),
            rotation: Vec::with_capacity(self.points.len()),
            force: Vec::with_capacity(self.cells.len()),
            moment: Vec::with_capacity(self.cells.len()),
        };
        for p in 0..self.points.len() {
            let (u, c_t, theta) = &nodes[self.nodes[p]];
            let r = self.offsets[p];
            let d = u + (c_t * r - r);
            out.displacement.push(d);
            out.points.push(self.points[p] + d);
            out.rotation.push(rotation::rotation_vector(theta));
        }
        for cell in &self.cells {
            let s = system.element_state(x, cell.element);
            out.force.push(s.force);
            out.moment.push(s.moment);
        }
        Ok(out)
    }

    /// The largest extent of the undeformed reference axis (the longest side of its bounding
    /// box) [m]: the span of a wing.
    pub fn span(&self) -> f64 {
        let axis = self
            .points
            .iter()
            .zip(&self.kinds)
            .filter(|(_, k)| **k == RibbonPoint::ReferenceAxis)
            .map(|(p, _)| p);
        let (lo, hi) = axis.fold(
            (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), p| (lo.inf(p), hi.sup(p)),
        );
        (hi - lo).max()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn a_rigid_turn_turns_the_ribbon_and_keeps_its_width() {
        // The Patil wing's structure (the preset has no aerodynamic data): 16 m along a1, b2 =
        // a2, so the ribbon is the default 5 % of 16 m = 0.8 m wide, centred on the axis.
        let model = crate::presets::patil_wing(8);
        let system = System::new(&model).unwrap();
        let ribbon = Ribbon::new(&model);
        assert_eq!(ribbon.points.len(), 27);
        assert_eq!(ribbon.cells.len(), 16);
        assert_eq!(ribbon.span(), 16.0);
        assert_eq!(ribbon.points[3 * 8], Vector3::new(16.0, 0.4, 0.0));
        assert_eq!(ribbon.points[3 * 8 + 1], Vector3::new(16.0, -0.4, 0.0));
        assert!(ribbon.cells.iter().all(|c| c.width == 0.8));
        // 30° nose up about a1 through the root: the free nodes' sections turn with it (the
        // clamped root stays).
        let turn = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_6);
        let x =
            system.rigid_motion_state(system.operating_point(), turn.matrix(), &Vector3::zeros());
        let s = ribbon.state(&system, &x).unwrap();
        for p in 3..ribbon.points.len() {
            let expected = turn * ribbon.points[p];
            assert!((s.points[p] - expected).norm() < 1e-12, "{p}");
            assert!(
                (s.rotation[p] - Vector3::new(std::f64::consts::FRAC_PI_6, 0.0, 0.0)).norm()
                    < 1e-12
            );
            assert_eq!(s.points[p], ribbon.points[p] + s.displacement[p]);
        }
        for p in 0..3 {
            assert_eq!(s.displacement[p], Vector3::zeros());
        }
        // A state of another system is refused.
        let short = vec![0.0; x.len() - 1];
        assert!(ribbon.state(&system, &short).is_err());
    }
}
