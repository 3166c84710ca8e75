//! The structural model: nodes, straight elements grouped in members, loads, lumped masses,
//! boundary conditions, gravity and the motion of frame a (theory.md §1.1, §2.6, §3.4, §3.5).
//!
//! A `Model` is pure data in SI units and frame-a components; it knows nothing about files.
//! Build one by hand or from a TOML deck (`crate::deck`).

use nalgebra::{Matrix3, Vector3};

use crate::section::Section;

/// How a node is supported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Support {
    /// No constraint: displacement and rotation are unknowns (free end or joint of members).
    Free,
    /// Clamped to frame a: displacement and rotation are zero; the reactions are unknowns.
    Clamped,
}

/// A node of the mesh (element end point).
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Key-point name if the node is a named deck point.
    pub name: Option<String>,
    /// Undeformed position in frame a [m].
    pub position: Vector3<f64>,
    /// Boundary condition: free (unknown û, θ̂) or clamped (unknown reactions), §3.5.
    pub support: Support,
}

/// A straight beam element (theory.md §2.6: exact midpoint frame, arc length as element length).
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Start and end node indices.
    pub nodes: [usize; 2],
    /// Element length Delta L [m].
    pub length: f64,
    /// Undeformed midpoint position r_e in frame a [m].
    pub midpoint: Vector3<f64>,
    /// Undeformed section frame C^ab at the midpoint: columns b1, b2, b3 in a-components.
    pub c_ab: Matrix3<f64>,
    /// Cross-sectional flexibility and mass matrix (b-components), constant over the element.
    pub section: Section,
    /// Index of the member this element belongs to.
    pub member: usize,
    /// Airfoil of a lifting element (Peters airloads, theory.md §5); `None` for no aerodynamics.
    pub aero: Option<Airfoil>,
}

/// Airfoil data of a lifting element (theory.md §5.1-5.3).
#[derive(Debug, Clone, PartialEq)]
pub struct Airfoil {
    /// Chord [m] (along b2).
    pub chord: f64,
    /// Beam reference axis, fraction of chord aft of the leading edge.
    pub reference_axis: f64,
    /// Aerodynamic centre, fraction of chord aft of the leading edge (0.25 in thin-airfoil theory).
    pub aerodynamic_centre: f64,
    /// Lift-curve slope a0 [1/rad].
    pub lift_slope: f64,
    /// Lift coefficient at zero angle of attack.
    pub cl0: f64,
    /// Profile drag coefficient.
    pub cd0: f64,
    /// Moment coefficient about the aerodynamic centre.
    pub cm0: f64,
    /// Peters inflow states per element (at least 1).
    pub inflow_states: usize,
    /// Leading-edge suction efficiency η in [0, 1]: the fraction of the thin-airfoil suction
    /// force kept in the chordwise force f2 (theory.md eq. 5.6). Default 1.
    pub suction_efficiency: f64,
    /// Where the upwash that drives the leading-edge suction is taken. Default: mid-chord.
    pub suction_upwash: SuctionUpwash,
    /// A trailing-edge flap on this element (table form, theory.md §5.4), or none.
    pub flap: Option<Flap>,
    /// ONERA dynamic stall of the lift (theory.md §9) on this element, or none (attached flow).
    pub stall: Option<crate::aero::stall::StallModel>,
}

/// A trailing-edge flap of a lifting element in table form (theory.md §5.2-5.4): the deflection δ
/// of control `control` (positive trailing edge down) adds `cl_delta δ` to the lift
/// coefficient, `cm_delta δ` to the moment coefficient about the aerodynamic centre and
/// `cd_delta |δ|` (smoothed) to the drag coefficient.
#[derive(Debug, Clone, PartialEq)]
pub struct Flap {
    /// Index of the control (in [`Model::controls`]) that sets the deflection.
    pub control: usize,
    /// Lift increment per radian of deflection, c_lδ [1/rad].
    pub cl_delta: f64,
    /// Moment increment per radian (about the aerodynamic centre, nose up), c_mδ [1/rad].
    pub cm_delta: f64,
    /// Drag increment per radian of |δ|, c_dδ [1/rad].
    pub cd_delta: f64,
}

/// A control input: one scalar that the pilot sets (an input of the residual) or the trim finds
/// (an unknown). Its value is a state of the system, so both cases share one layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Control {
    /// Name (the deck's `[controls.NAME]` key), e.g. "elevator", "thrust".
    pub name: String,
    /// What the control moves.
    pub kind: ControlKind,
}

/// What a control moves.
#[derive(Debug, Clone, PartialEq)]
pub enum ControlKind {
    /// The deflection [rad] of the flaps of the elements whose [`Airfoil::flap`] names this control.
    Flap,
    /// A concentrated force of magnitude = the control value [N] at a node, along `direction`
    /// (unit vector, a-components of the undeformed structure). A follower force turns with the
    /// node's rotation (thrust along the local chord); a dead one keeps its direction in frame a.
    Force {
        /// Index of the node it acts on.
        node: usize,
        /// Unit direction, a-components of the undeformed structure.
        direction: Vector3<f64>,
        /// True if it turns with the node (follower), false if fixed in frame a (dead).
        follower: bool,
    },
}

impl Control {
    /// Unit of the control value: "rad" for a flap, "N" for a force.
    pub fn unit(&self) -> &'static str {
        match self.kind {
            ControlKind::Flap => "rad",
            ControlKind::Force { .. } => "N",
        }
    }
}

/// Trim of a free-flying model (theory.md §4.2, formulation A): the steady state in which the
/// structure translates rigidly with frame a. The free structure's three translations are fixed
/// by holding the displacement of `reference_node` at zero, and the three total-force balances
/// that this leaves are met by the trimmed controls (e.g. thrust, elevator and a lateral one).
#[derive(Debug, Clone, PartialEq)]
pub struct Trim {
    /// The node whose displacement is held at zero (the aircraft's reference point).
    pub reference_node: usize,
    /// The controls that are trim unknowns (indices into [`Model::controls`], exactly three).
    pub controls: Vec<usize>,
}

/// The point whose upwash (minus the induced inflow λ0) sets the leading-edge suction force
/// `η ρ b a0 (w − λ0)²`. The two choices agree in steady flow without pitch rate, where both
/// give the lift tilt Lc·αe; they differ in the linearised, unsteady loads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SuctionUpwash {
    /// Mid-chord: thin-airfoil theory, where the suction is set by the first Glauert
    /// coefficient (the uniform part of the normal wash), i.e. Garrick's (1936) unsteady
    /// suction. It reproduces the paper's Fig. 2 and Fig. 7 (docs/theory-notes.md).
    #[default]
    MidChord,
    /// 3/4-chord: f2 = Lc·αe as written in theory.md eq. (5.6) (also Aeroelasticity.jl's
    /// Peters loads).
    ThreeQuarterChord,
}

/// A named member: a chain of elements.
#[derive(Debug, Clone, PartialEq)]
pub struct Member {
    /// Member name (the deck's `[members.NAME]` key).
    pub name: String,
    /// Element indices, from the member's first key point to its last.
    pub elements: std::ops::Range<usize>,
    /// Node indices along the member (elements.len() + 1 of them).
    pub nodes: Vec<usize>,
}

/// A concentrated load at a node.
#[derive(Debug, Clone, PartialEq)]
pub struct PointLoad {
    /// Index of the loaded node.
    pub node: usize,
    /// Force [N]: a-components if dead, deformed-section (B) components if follower.
    pub force: Vector3<f64>,
    /// Moment [N m], same frame as `force`.
    pub moment: Vector3<f64>,
    /// Follower loads rotate with the section at the node (§3.5).
    pub follower: bool,
}

/// A distributed load per unit length, constant over one element (§3.4).
#[derive(Debug, Clone, PartialEq)]
pub struct DistributedLoad {
    /// Index of the loaded element.
    pub element: usize,
    /// Force per length [N/m]: a-components if dead, B-components if follower.
    pub force: Vector3<f64>,
    /// Moment per length [N], same frame as `force`.
    pub moment: Vector3<f64>,
    /// Follower loads are given in B and rotate with the deformed section (f_a = T f_B, §3.4).
    pub follower: bool,
}

/// A rigid lumped mass attached to a node, smeared into an adjacent element (§3.4).
#[derive(Debug, Clone, PartialEq)]
pub struct LumpedMass {
    /// Index of the node it is attached to.
    pub node: usize,
    /// Mass [kg].
    pub mass: f64,
    /// Offset from the node to the mass centre, a-components [m].
    pub offset: Vector3<f64>,
    /// Inertia about its own mass centre, a-components [kg m^2].
    pub inertia: Matrix3<f64>,
    /// How it is smeared into the elements ([`Model::element_masses`]): `false` (the default
    /// of the deck), all into one element at its node; `true`, shared equally by every
    /// element that meets at its node.
    pub shared: bool,
}

/// Motion of frame a relative to the inertial frame (§1.4, §2.5).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameMotion {
    /// Velocity of the origin of a, a-components [m/s].
    pub velocity: Vector3<f64>,
    /// Angular velocity of a, a-components [rad/s].
    pub angular_velocity: Vector3<f64>,
}

/// The complete structural model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Free-form title (from the deck).
    pub title: String,
    /// Mesh nodes, indexed by the elements, loads and lumped masses.
    pub nodes: Vec<Node>,
    /// Beam elements; each member's elements are contiguous.
    pub elements: Vec<Element>,
    /// Named members (chains of elements).
    pub members: Vec<Member>,
    /// Concentrated nodal loads F*, M* (§3.5).
    pub point_loads: Vec<PointLoad>,
    /// Element-wise constant distributed loads f, m (§3.4).
    pub distributed_loads: Vec<DistributedLoad>,
    /// Rigid lumped masses (payload), smeared into adjacent elements (§3.4).
    pub lumped_masses: Vec<LumpedMass>,
    /// Gravity vector g_a in frame a [m/s^2]; zero when gravity is off.
    pub gravity: Vector3<f64>,
    /// Velocity v_a and angular velocity ω_a of frame a (a-components).
    pub frame: FrameMotion,
    /// Air density [kg/m^3] for the lifting elements (0 when there is no air).
    pub air_density: f64,
    /// Control inputs (flaps, thrust), in the order of [`crate::system::Inputs::controls`].
    pub controls: Vec<Control>,
    /// The trim of a free-flying model (no clamped node), or none (a supported structure).
    pub trim: Option<Trim>,
}

impl Model {
    /// Index of the node with the given key-point name.
    pub fn node_by_name(&self, name: &str) -> Option<usize> {
        self.nodes
            .iter()
            .position(|n| n.name.as_deref() == Some(name))
    }

    /// Member by name.
    pub fn member_by_name(&self, name: &str) -> Option<&Member> {
        self.members.iter().find(|m| m.name == name)
    }

    /// The 6x6 mass matrix of every element (about its reference axis, b-components, per unit
    /// length) with the lumped masses smeared into it (theory §3.4), each as a rigid body at
    /// its offset from the element midpoint: a lumped mass goes to the first element that
    /// starts at its node, or else to the first that ends there; a `shared` one is split
    /// equally among all elements that meet at its node. A lumped mass whose node is out of
    /// range or has no element is skipped (the system builder reports it).
    pub fn element_masses(&self) -> Vec<nalgebra::Matrix6<f64>> {
        let conn = self.node_connectivity();
        let mut masses: Vec<nalgebra::Matrix6<f64>> =
            self.elements.iter().map(|e| e.section.mass).collect();
        for lm in &self.lumped_masses {
            let Some((starts, ends)) = conn.get(lm.node) else {
                continue;
            };
            let targets: Vec<usize> = if lm.shared {
                starts.iter().chain(ends).copied().collect()
            } else {
                starts
                    .first()
                    .or(ends.first())
                    .copied()
                    .into_iter()
                    .collect()
            };
            let share = 1.0 / targets.len().max(1) as f64;
            for e in targets {
                let el = &self.elements[e];
                let cba = el.c_ab.transpose();
                let eta = cba * (self.nodes[lm.node].position + lm.offset - el.midpoint);
                let j_b = cba * lm.inertia * el.c_ab;
                masses[e] += crate::section::rigid_body_mass(share * lm.mass, &eta, &(j_b * share))
                    / el.length;
            }
        }
        masses
    }

    /// Elements that start at / end at each node: (starting, ending).
    pub fn node_connectivity(&self) -> Vec<(Vec<usize>, Vec<usize>)> {
        let mut conn = vec![(Vec::new(), Vec::new()); self.nodes.len()];
        for (e, el) in self.elements.iter().enumerate() {
            conn[el.nodes[0]].0.push(e);
            conn[el.nodes[1]].1.push(e);
        }
        conn
    }
}

impl Model {
    /// A straight member from `start` to `end` (a-components) with `n` equal elements, section axis
    /// b2 along `b2_ref` (projected), clamped at `start` and free at `end`. Handy for tests and studies.
    ///
    /// Panics if the geometry is degenerate (zero length, `b2_ref` parallel to the member, n = 0).
    pub fn cantilever(
        start: Vector3<f64>,
        end: Vector3<f64>,
        b2_ref: Vector3<f64>,
        n: usize,
        section: Section,
    ) -> Self {
        assert!(n > 0, "a member needs at least one element");
        let axis = end - start;
        let length = axis.norm();
        assert!(length > 0.0, "zero-length member");
        let b1 = axis / length;
        let b2 = b2_ref - b1 * b1.dot(&b2_ref);
        assert!(
            b2.norm() > 1e-9 * b2_ref.norm(),
            "b2 reference parallel to the member"
        );
        let b2 = b2.normalize();
        let c_ab = Matrix3::from_columns(&[b1, b2, b1.cross(&b2)]);
        let nodes: Vec<Node> = (0..=n)
            .map(|i| Node {
                name: match i {
                    0 => Some("root".into()),
                    i if i == n => Some("tip".into()),
                    _ => None,
                },
                position: start + axis * (i as f64 / n as f64),
                support: if i == 0 {
                    Support::Clamped
                } else {
                    Support::Free
                },
            })
            .collect();
        let elements = (0..n)
            .map(|i| Element {
                nodes: [i, i + 1],
                length: length / n as f64,
                midpoint: start + axis * ((i as f64 + 0.5) / n as f64),
                c_ab,
                section: section.clone(),
                member: 0,
                aero: None,
            })
            .collect();
        Self {
            title: "cantilever".into(),
            nodes,
            elements,
            members: vec![Member {
                name: "beam".into(),
                elements: 0..n,
                nodes: (0..=n).collect(),
            }],
            point_loads: Vec::new(),
            distributed_loads: Vec::new(),
            lumped_masses: Vec::new(),
            gravity: Vector3::zeros(),
            frame: FrameMotion::default(),
            air_density: 0.0,
            controls: Vec::new(),
            trim: None,
        }
    }

    /// Pitch the whole model nose-up by `angle` [rad] about the a1 axis through the origin of a
    /// (the root angle of attack of a wing along a1 with b2 = a2, theory.md §2.6).
    pub fn pitch_about_a1(&mut self, angle: f64) {
        let (s, c) = angle.sin_cos();
        let r = Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c);
        for n in &mut self.nodes {
            n.position = r * n.position;
        }
        for e in &mut self.elements {
            e.midpoint = r * e.midpoint;
            e.c_ab = r * e.c_ab;
        }
        for pl in self.point_loads.iter_mut().filter(|p| !p.follower) {
            pl.force = r * pl.force;
            pl.moment = r * pl.moment;
        }
        for dl in self.distributed_loads.iter_mut().filter(|d| !d.follower) {
            dl.force = r * dl.force;
            dl.moment = r * dl.moment;
        }
        for lm in &mut self.lumped_masses {
            lm.offset = r * lm.offset;
            lm.inertia = r * lm.inertia * r.transpose();
        }
    }

    /// The model's flight condition: the motion of frame a, the air density and gravity.
    pub fn flight_condition(&self) -> crate::system::FlightCondition {
        crate::system::FlightCondition {
            velocity: self.frame.velocity,
            angular_velocity: self.frame.angular_velocity,
            air_density: self.air_density,
            gravity: self.gravity,
        }
    }

    /// True if no node is clamped: the model flies free (its rigid-body motion is part of the
    /// solution, theory.md §4.2).
    pub fn is_free_flying(&self) -> bool {
        !self.nodes.iter().any(|n| n.support == Support::Clamped)
    }

    /// Index of the control with the given name.
    pub fn control_by_name(&self, name: &str) -> Option<usize> {
        self.controls.iter().position(|c| c.name == name)
    }

    /// True if any element carries an airfoil.
    pub fn has_aerodynamics(&self) -> bool {
        self.elements.iter().any(|e| e.aero.is_some())
    }
}
