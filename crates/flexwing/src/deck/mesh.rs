//! Mesh generation: deck members to nodes and straight elements (theory.md §2.6, §3.4, §3.5).
//!
//! * Key points become nodes named after the point and shared by every member that uses them
//!   (a joint); interior nodes are unnamed. Nodes are numbered in the order they are met,
//!   walking the members in name order and each member from its first point to its last.
//! * A straight member follows its polyline. Each segment gets a share of the member's
//!   `elements` proportional to its length, at least one. The section frame of a segment has
//!   b1 along the segment, b2 = the member's `b2` reference projected orthogonal to b1 and
//!   normalised, b3 = b1 × b2. A twist rate k1 rotates that frame about b1 by k1·s, with s the
//!   arc length from the member's start.
//! * A curved member (k2 or k3 nonzero) follows the exact curve of constant k:
//!   (C^ab)' = C^ab k̃, so C^ab(s) = C^ab(0) exp(k̃ s), and r' = C^ab e1, so
//!   r(s) = r(0) + C^ab(0) ∫₀ˢ exp(k̃ σ) dσ e1. Nodes are points of that curve at equal arc-length
//!   spacing, each element is the straight chord between two of them, its length is the arc
//!   length / elements and its frame is the exact frame at its mid arc length.
//! * Element midpoints are the midpoints of the straight elements (mean of the two nodes).
//! * Every section's stiffness is multiplied by `[structure] stiffness_factor`.
//! * `[controls.NAME]` become [`Control`]s in name order; a flap sets [`Airfoil::flap`] on every
//!   element of its members (none on a member whose airloads are off).
//! * A model with no clamped point flies free: it needs an enabled `[trim]` (three controls and
//!   a reference point), a `[flight]` speed and zero root angle of attack, and its members must
//!   form one connected structure (theory.md §4.2).
//!
//! [`Airfoil::flap`]: crate::model::Airfoil::flap

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Vector3};

use super::de::child;
use super::schema::{
    AeroSettings, ControlInput, ControlKindInput, Deck, LumpedInertia, MemberInput, SectionInput,
    SmearSetting, SuctionUpwashSetting, SupportKind,
};
use super::validate::limits::{
    GYRATION_RANGE, MAX_CURVATURE, MAX_ELEMENTS_PER_MEMBER, MAX_FLAP_COEFFICIENT, MAX_LENGTH,
    MAX_LIFT_SLOPE, MAX_LOAD, MAX_LUMPED_INERTIA, MAX_LUMPED_MASS, MIN_AIRSPEED,
};
use super::validate::{bounded, bounded3, direction, finite3, positive};
use super::{sections, validate, FieldError};
use crate::model::{
    Control, ControlKind, DistributedLoad, Element, Flap, FrameMotion, LumpedMass, Member, Model,
    Node, PointLoad, Support, Trim,
};

/// Smallest |sin| of the angle between the b2 reference and b1 that is not "parallel".
const MIN_B2_SINE: f64 = 1e-3;

/// Relative tolerance (times the arc length) on the end point of a curved member.
const CURVE_END_TOLERANCE: f64 = 1e-6;

/// Build the model of a deck; validates every field on the way.
pub(crate) fn build(deck: &Deck) -> Result<Model, FieldError> {
    validate::settings(deck)?;
    if deck.members.is_empty() {
        return Err(FieldError::new("members", "the deck defines no members"));
    }
    let mut mesh = Mesh::default();
    for (name, member) in &deck.members {
        mesh.add_member(deck, name, member)?;
    }
    mesh.apply_supports(deck)?;
    let free_flight = deck.trim.as_ref().is_some_and(|t| t.enabled);
    if free_flight {
        mesh.check_free_structure()?;
    } else {
        mesh.check_boundary_conditions(deck.trim.is_some())?;
    }
    mesh.check_axial_redundancy(deck)?;

    let mut point_loads = Vec::with_capacity(deck.point_loads.len());
    for (i, load) in deck.point_loads.iter().enumerate() {
        let prefix = format!("point_loads[{i}]");
        let node = mesh.point_node(deck, &child(&prefix, "point"), &load.point)?;
        finite3(&child(&prefix, "force"), &load.force)?;
        finite3(&child(&prefix, "moment"), &load.moment)?;
        bounded3(&child(&prefix, "force"), &load.force, MAX_LOAD, "N")?;
        bounded3(&child(&prefix, "moment"), &load.moment, MAX_LOAD, "N m")?;
        point_loads.push(PointLoad {
            node,
            force: Vector3::from(load.force),
            moment: Vector3::from(load.moment),
            follower: load.follower,
        });
    }

    let mut distributed_loads = Vec::new();
    for (i, load) in deck.distributed_loads.iter().enumerate() {
        let prefix = format!("distributed_loads[{i}]");
        let member = mesh
            .members
            .iter()
            .find(|m| m.name == load.member)
            .ok_or_else(|| {
                FieldError::new(
                    child(&prefix, "member"),
                    format!(
                        "unknown member `{}`; the deck defines {}",
                        load.member,
                        list(deck.members.keys())
                    ),
                )
            })?;
        finite3(&child(&prefix, "force"), &load.force)?;
        finite3(&child(&prefix, "moment"), &load.moment)?;
        bounded3(&child(&prefix, "force"), &load.force, MAX_LOAD, "N/m")?;
        bounded3(&child(&prefix, "moment"), &load.moment, MAX_LOAD, "N")?;
        distributed_loads.extend(member.elements.clone().map(|element| DistributedLoad {
            element,
            force: Vector3::from(load.force),
            moment: Vector3::from(load.moment),
            follower: load.follower,
        }));
    }

    let mut lumped_masses = Vec::with_capacity(deck.lumped_masses.len());
    for (i, body) in deck.lumped_masses.iter().enumerate() {
        let prefix = format!("lumped_masses[{i}]");
        let node = mesh.point_node(deck, &child(&prefix, "point"), &body.point)?;
        positive(&child(&prefix, "mass"), body.mass)?;
        bounded(&child(&prefix, "mass"), body.mass, MAX_LUMPED_MASS, "kg")?;
        finite3(&child(&prefix, "offset"), &body.offset)?;
        bounded3(&child(&prefix, "offset"), &body.offset, MAX_LENGTH, "m")?;
        let inertia = lumped_inertia(&child(&prefix, "inertia"), body.inertia.as_ref())?;
        lumped_masses.push(LumpedMass {
            node,
            mass: body.mass,
            offset: Vector3::from(body.offset),
            inertia,
            shared: body.smear == SmearSetting::Shared,
        });
    }

    let mut controls = Vec::with_capacity(deck.controls.len());
    let mut flap_of: BTreeMap<&str, &str> = BTreeMap::new();
    for (index, (name, input)) in deck.controls.iter().enumerate() {
        controls.push(mesh.control(deck, index, name, input, &mut flap_of)?);
    }
    // Before the flight condition: a free aircraft without [flight] is told so by the trim.
    let trim = trim(deck, &mesh, &controls)?;

    let gravity = match &deck.gravity {
        Some(g) if g.enabled => {
            let d = Vector3::from(g.direction);
            d * (g.g / d.norm())
        }
        _ => Vector3::zeros(),
    };
    let mut frame = deck
        .frame
        .map(|f| FrameMotion {
            velocity: Vector3::from(f.velocity),
            angular_velocity: Vector3::from(f.angular_velocity),
        })
        .unwrap_or_default();
    let mut air_density = 0.0;
    if let Some(flight) = &deck.flight {
        air_density = match (flight.density, flight.altitude) {
            (Some(rho), _) => rho,
            (None, Some(h)) => crate::atmosphere::density(h),
            (None, None) => 0.0,
        };
        if let Some(u) = flight.speed {
            if deck.frame.is_some_and(|f| f.velocity != [0.0; 3]) {
                return Err(FieldError::new(
                    "flight.speed",
                    "give the flight speed either in [flight] or as [frame] velocity, not both",
                ));
            }
            // The structure flies forward along a2 through still air (theory.md §4.1, §6),
            // climbing at the flight-path angle γ: v_a = U (0, cos γ, sin γ) (§4.2).
            let (sin, cos) = flight.flight_path_deg.to_radians().sin_cos();
            frame.velocity = Vector3::new(0.0, u * cos, u * sin);
        }
    }
    if let Some((name, _)) = deck
        .members
        .iter()
        .find(|(_, m)| m.aero.as_ref().is_some_and(|a| a.enabled))
    {
        if air_density <= 0.0 {
            return Err(FieldError::new(
                format!("members.{name}.aero"),
                "a lifting member needs the air density: add a [flight] table with `density` or `altitude`",
            ));
        }
    }

    let mut model = Model {
        title: deck.title.clone(),
        nodes: mesh.nodes,
        elements: mesh.elements,
        members: mesh.members,
        point_loads,
        distributed_loads,
        lumped_masses,
        gravity,
        frame,
        air_density,
        controls,
        trim,
    };
    check_massless_elements(deck, &model)?;
    if let Some(flight) = &deck.flight {
        let angle = flight.root_aoa_deg.to_radians();
        model.pitch_about_a1(angle);
        // The force directions are a-components of the undeformed structure, which has just
        // been pitched with everything else.
        let (s, c) = angle.sin_cos();
        let r = Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c);
        for control in &mut model.controls {
            if let ControlKind::Force { direction, .. } = &mut control.kind {
                *direction = r * *direction;
            }
        }
    }
    Ok(model)
}

/// The trim of a free-flying model from `[trim]`, with the flight condition it needs; `None`
/// without `[trim]` or with `enabled = false` (whose names are still checked).
fn trim(deck: &Deck, mesh: &Mesh, controls: &[Control]) -> Result<Option<Trim>, FieldError> {
    let Some(t) = &deck.trim else {
        return Ok(None);
    };
    let reference_node = mesh.point_node(deck, "trim.reference", &t.reference)?;
    if t.controls.len() != 3 {
        let n = t.controls.len();
        let what = if n > 3 {
            "a trim with more unknowns than conditions"
        } else {
            "a trim with fewer unknowns than conditions"
        };
        return Err(FieldError::new(
            "trim.controls",
            format!(
                "{what}: a trim needs exactly 3 controls (got {n}); holding the reference point \
                 fixes the free structure's three translations, which leaves the three \
                 total-force balances (fore-aft, vertical, lateral) to three controls, e.g. \
                 [\"thrust\", \"elevator\", \"side_force\"] (theory §4.2)"
            ),
        ));
    }
    let mut indices = Vec::with_capacity(3);
    for (i, name) in t.controls.iter().enumerate() {
        let field = format!("trim.controls[{i}]");
        let index = controls
            .iter()
            .position(|c| &c.name == name)
            .ok_or_else(|| {
                FieldError::new(
                    &field,
                    format!(
                        "unknown control `{name}`; [controls] defines {}",
                        list(deck.controls.keys())
                    ),
                )
            })?;
        if indices.contains(&index) {
            return Err(FieldError::new(
                field,
                format!("control `{name}` is listed twice; the trim needs 3 different controls"),
            ));
        }
        indices.push(index);
    }
    if !t.enabled {
        return Ok(None);
    }
    for (i, &index) in indices.iter().enumerate() {
        let control = &controls[index];
        let acts = match control.kind {
            ControlKind::Flap => mesh.elements.iter().any(|e| {
                e.aero
                    .as_ref()
                    .and_then(|a| a.flap.as_ref())
                    .is_some_and(|f| f.control == index)
            }),
            ControlKind::Force { .. } => true,
        };
        if !acts {
            return Err(FieldError::new(
                format!("trim.controls[{i}]"),
                format!(
                    "flap `{}` acts on no lifting element (the airloads of its members are off), \
                     so the trim cannot use it: switch the airloads of its members back on or \
                     trim with another control",
                    control.name
                ),
            ));
        }
    }
    let Some(flight) = &deck.flight else {
        return Err(FieldError::new(
            "flight",
            "a free aircraft without flight condition: a trimmed (free-flying) model needs a \
             [flight] table with the flight speed [m/s] and the air density (or altitude)",
        ));
    };
    match flight.speed {
        Some(u) if u >= MIN_AIRSPEED => {}
        Some(u) => {
            return Err(FieldError::new(
                "flight.speed",
                format!(
                    "{u} m/s is below {MIN_AIRSPEED} m/s: a free aircraft is trimmed in flight, \
                     at a flight speed [m/s, forward along a2]"
                ),
            ))
        }
        None => {
            return Err(FieldError::new(
                "flight.speed",
                format!(
                    "required: a free aircraft is trimmed in flight, at a flight speed of at \
                     least {MIN_AIRSPEED} m/s [forward along a2]"
                ),
            ))
        }
    }
    if flight.root_aoa_deg != 0.0 {
        return Err(FieldError::new(
            "flight.root_aoa_deg",
            format!(
                "must be 0 for a trimmed (free-flying) model (got {}): the trim finds the \
                 attitude, so the angle of attack is an output; remove it (the flight path is \
                 set by flight_path_deg)",
                flight.root_aoa_deg
            ),
        ));
    }
    if deck.frame.is_some_and(|f| f.angular_velocity != [0.0; 3]) {
        return Err(FieldError::new(
            "frame.angular_velocity",
            "must be zero for a trimmed (free-flying) model: its frame a translates with the \
             flight velocity and does not rotate (theory §4.2)",
        ));
    }
    Ok(Some(Trim {
        reference_node,
        controls: indices,
    }))
}

/// The mesh under construction.
#[derive(Default)]
struct Mesh {
    nodes: Vec<Node>,
    /// Node index of each key point used by a member.
    key_nodes: BTreeMap<String, usize>,
    elements: Vec<Element>,
    members: Vec<Member>,
}

/// The geometry of one member before it is merged into the mesh.
struct Geometry<'d> {
    /// Node positions along the member, with the key-point name for key nodes.
    nodes: Vec<(Vector3<f64>, Option<&'d str>)>,
    /// Frame C^ab and length of each element.
    elements: Vec<(Matrix3<f64>, f64)>,
    /// Segment of the polyline (index into the member's points) each element lies on.
    segments: Vec<usize>,
}

/// A key point of a member's polyline: name and coordinates.
struct KeyPoint<'d> {
    name: &'d str,
    position: Vector3<f64>,
}

impl Mesh {
    fn add_member(
        &mut self,
        deck: &Deck,
        name: &str,
        member: &MemberInput,
    ) -> Result<(), FieldError> {
        let prefix = child("members", name);
        let field = |k: &str| child(&prefix, k);

        if member.points.len() < 2 {
            return Err(FieldError::new(
                field("points"),
                format!(
                    "a member needs at least 2 points (got {})",
                    member.points.len()
                ),
            ));
        }
        let mut keys = Vec::with_capacity(member.points.len());
        for (i, point) in member.points.iter().enumerate() {
            let position = deck
                .points
                .get(point)
                .ok_or_else(|| unknown_point(&format!("{}[{i}]", field("points")), point, deck))?;
            keys.push(KeyPoint {
                name: point.as_str(),
                position: Vector3::from(*position),
            });
        }
        if member.elements == 0 {
            return Err(FieldError::new(
                field("elements"),
                "must be at least 1 (got 0)",
            ));
        }
        if member.elements > MAX_ELEMENTS_PER_MEMBER {
            return Err(FieldError::new(
                field("elements"),
                format!(
                    "{} elements is more than the limit of {MAX_ELEMENTS_PER_MEMBER}",
                    member.elements
                ),
            ));
        }
        direction(&field("b2"), &member.b2)?;
        finite3(&field("curvature"), &member.curvature)?;
        bounded3(&field("curvature"), &member.curvature, MAX_CURVATURE, "1/m")?;
        let given = member_sections(&prefix, member)?;
        let mut built = Vec::with_capacity(given.len());
        for (section_field, input) in &given {
            let inertia = sections::inertia(section_field, input, member.aero.as_ref())?;
            let section = sections::build(section_field, input, &inertia)?;
            let section = sections::scaled(section, deck.structure.stiffness_factor)?;
            built.push((inertia, section));
        }
        let airfoil = member
            .aero
            .as_ref()
            .filter(|a| a.enabled)
            .map(|a| crate::model::Airfoil {
                chord: a.chord,
                reference_axis: a.reference_axis,
                aerodynamic_centre: a.aerodynamic_centre,
                lift_slope: a.lift_slope,
                cl0: a.cl0,
                cd0: a.cd0,
                cm0: a.cm0,
                inflow_states: a.inflow_states,
                suction_efficiency: a.suction_efficiency,
                suction_upwash: match a.suction_upwash {
                    SuctionUpwashSetting::MidChord => crate::model::SuctionUpwash::MidChord,
                    SuctionUpwashSetting::ThreeQuarterChord => {
                        crate::model::SuctionUpwash::ThreeQuarterChord
                    }
                },
                flap: None,
                stall: None,
            });
        let airfoil = match (&member.stall, airfoil) {
            (None, airfoil) => airfoil,
            (Some(_), None) => {
                return Err(FieldError::new(
                    field("stall"),
                    "dynamic stall needs the member's airloads ([members.NAME.aero], enabled)",
                ))
            }
            (Some(st), Some(mut airfoil)) => {
                airfoil.stall = Some(stall_model(st, &field("stall"))?);
                Some(airfoil)
            }
        };

        let k = Vector3::from(member.curvature);
        let geometry = if k.y != 0.0 || k.z != 0.0 {
            curved(&prefix, member, &keys, &k)?
        } else {
            for (key, present) in [
                ("tangent", member.tangent.is_some()),
                ("length", member.length.is_some()),
            ] {
                if present {
                    return Err(FieldError::new(
                        field(key),
                        "only used by curved members (curvature k2 or k3 nonzero); a straight \
                         member follows its points",
                    ));
                }
            }
            straight(&prefix, member, &keys, &k)?
        };

        let member_length: f64 = geometry.elements.iter().map(|(_, l)| l).sum();
        for ((section_field, input), (inertia, _)) in given.iter().zip(&built) {
            if !input.massless {
                section_plausible(section_field, member, input, inertia, member_length)?;
            }
        }

        let member_index = self.members.len();
        let first_element = self.elements.len();
        let mut node_ids = Vec::with_capacity(geometry.nodes.len());
        for (position, key) in geometry.nodes {
            let id = match key {
                Some(key) => match self.key_nodes.get(key) {
                    Some(&id) => id,
                    None => {
                        let id = self.push_node(Some(key), position);
                        self.key_nodes.insert(key.to_owned(), id);
                        id
                    }
                },
                None => self.push_node(None, position),
            };
            node_ids.push(id);
        }
        for (e, ((c_ab, length), segment)) in geometry
            .elements
            .into_iter()
            .zip(geometry.segments)
            .enumerate()
        {
            let nodes = [node_ids[e], node_ids[e + 1]];
            let midpoint = 0.5 * (self.nodes[nodes[0]].position + self.nodes[nodes[1]].position);
            let section = &built[segment.min(built.len() - 1)].1;
            self.elements.push(Element {
                nodes,
                length,
                midpoint,
                c_ab,
                section: section.clone(),
                member: member_index,
                aero: airfoil.clone(),
            });
        }
        if let Some(a) = member.aero.as_ref().filter(|a| a.enabled) {
            spanwise_airfoils(
                &child(&prefix, "aero"),
                a,
                &mut self.elements[first_element..],
                member_length,
            )?;
        }
        self.members.push(Member {
            name: name.to_owned(),
            elements: first_element..self.elements.len(),
            nodes: node_ids,
        });
        Ok(())
    }

    fn push_node(&mut self, name: Option<&str>, position: Vector3<f64>) -> usize {
        self.nodes.push(Node {
            name: name.map(str::to_owned),
            position,
            support: Support::Free,
        });
        self.nodes.len() - 1
    }

    /// Node of the key point `name`, referenced from `field`.
    fn point_node(&self, deck: &Deck, field: &str, name: &str) -> Result<usize, FieldError> {
        if !deck.points.contains_key(name) {
            return Err(unknown_point(field, name, deck));
        }
        self.key_nodes.get(name).copied().ok_or_else(|| {
            FieldError::new(
                field,
                format!(
                    "point `{name}` is not used by any member, so it is not a node of the mesh"
                ),
            )
        })
    }

    fn apply_supports(&mut self, deck: &Deck) -> Result<(), FieldError> {
        for (name, kind) in &deck.supports {
            let node = self.point_node(deck, &child("supports", name), name)?;
            self.nodes[node].support = match kind {
                SupportKind::Clamped => Support::Clamped,
                SupportKind::Free => Support::Free,
            };
        }
        Ok(())
    }

    /// The connected groups of members (joined through shared nodes): for each member, the
    /// index of a representative member of its group.
    fn groups(&self) -> Vec<usize> {
        let n = self.members.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        let mut owner: Vec<Option<usize>> = vec![None; self.nodes.len()];
        for (m, member) in self.members.iter().enumerate() {
            for &node in &member.nodes {
                match owner[node] {
                    None => owner[node] = Some(m),
                    Some(other) => {
                        let (a, b) = (root(&mut parent, m), root(&mut parent, other));
                        parent[a] = b;
                    }
                }
            }
        }
        (0..n).map(|m| root(&mut parent, m)).collect()
    }

    /// Every group of connected members needs a clamped point (theory.md §3.5), otherwise the
    /// static problem has rigid-body freedoms and a singular Jacobian (unless the model flies
    /// free with a `[trim]`, see [`Mesh::check_free_structure`]). `trim_disabled`: the deck has
    /// a `[trim]` with `enabled = false`.
    fn check_boundary_conditions(&self, trim_disabled: bool) -> Result<(), FieldError> {
        let group = self.groups();
        let n = self.members.len();
        let mut clamped = vec![false; n];
        for (m, member) in self.members.iter().enumerate() {
            if member
                .nodes
                .iter()
                .any(|&node| self.nodes[node].support == Support::Clamped)
            {
                clamped[group[m]] = true;
            }
        }
        let none_clamped = !clamped.iter().any(|&c| c);
        for m in 0..n {
            let r = group[m];
            if clamped[r] {
                continue;
            }
            let members: Vec<&str> = (0..n)
                .filter(|&other| group[other] == r)
                .map(|other| self.members[other].name.as_str())
                .collect();
            let name = &self.members[m].name;
            let what = if members.len() == 1 {
                "none of its points is clamped and it is not connected to another member".to_owned()
            } else {
                format!(
                    "none of the points of its connected group of members ({}) is clamped",
                    members.join(", ")
                )
            };
            let free_flight = match (none_clamped, trim_disabled) {
                (false, _) => "",
                (true, false) => {
                    "; or, for a free-flying aircraft, add a [trim] table (three trim controls \
                     and a reference point) and a [flight] speed"
                }
                (true, true) => "; or, to fly it free, set trim.enabled = true",
            };
            return Err(FieldError::new(
                child("members", name),
                format!(
                    "member {name} has no boundary condition: {what}, so it could move as a rigid \
                     body; clamp a point under [supports], e.g. `root = \"clamped\"`{free_flight}"
                ),
            ));
        }
        Ok(())
    }

    /// A free-flying (trimmed) model: no clamped point (a clamped structure has no rigid-body
    /// motion to trim), and one connected structure (the trim holds one reference point; a
    /// separate piece would float).
    fn check_free_structure(&self) -> Result<(), FieldError> {
        if let Some(node) = self.nodes.iter().find(|n| n.support == Support::Clamped) {
            let point = node.name.as_deref().unwrap_or("?");
            return Err(FieldError::new(
                "trim",
                format!(
                    "a trim is for a free-flying model, but point `{point}` is clamped \
                     (supports.{point}): a clamped structure has no rigid-body motion to trim; \
                     release the support, or set trim.enabled = false"
                ),
            ));
        }
        let group = self.groups();
        if let Some(m) = (0..self.members.len()).find(|&m| group[m] != group[0]) {
            let connected: Vec<&str> = (0..self.members.len())
                .filter(|&other| group[other] == group[0])
                .map(|other| self.members[other].name.as_str())
                .collect();
            let name = &self.members[m].name;
            return Err(FieldError::new(
                child("members", name),
                format!(
                    "member {name} is not connected to members {}: a free-flying (trimmed) model \
                     must be one connected structure; join it through a shared point",
                    connected.join(", ")
                ),
            ));
        }
        Ok(())
    }

    /// The control `name` (index `index` in name order) from its `[controls.NAME]` table; a
    /// flap is set on the elements of its members. `flap_of` records which control's flap each
    /// member carries.
    fn control<'d>(
        &mut self,
        deck: &'d Deck,
        index: usize,
        name: &'d str,
        input: &'d ControlInput,
        flap_of: &mut BTreeMap<&'d str, &'d str>,
    ) -> Result<Control, FieldError> {
        let prefix = child("controls", name);
        let field = |k: &str| child(&prefix, k);
        let not_for = |fields: &[(&str, bool)], kind: &str, uses: &str| match fields
            .iter()
            .find(|(_, present)| *present)
        {
            Some((key, _)) => Err(FieldError::new(
                field(key),
                format!("not used by a `kind = \"{kind}\"` control, which takes {uses}"),
            )),
            None => Ok(()),
        };
        let required = |key: &str, what: &str| {
            FieldError::new(field(key), format!("required field is missing: {what}"))
        };
        let kind = match input.kind {
            ControlKindInput::Flap => {
                not_for(
                    &[
                        ("point", input.point.is_some()),
                        ("direction", input.direction.is_some()),
                        ("follower", input.follower.is_some()),
                    ],
                    "flap",
                    "members, cl_delta, cm_delta and cd_delta",
                )?;
                let coefficient = |key: &str, value: Option<f64>| {
                    let v = value.ok_or_else(|| {
                        required(
                            key,
                            "a flap needs cl_delta, cm_delta and cd_delta [1/rad] (the lift, \
                             moment and drag increments per radian of deflection)",
                        )
                    })?;
                    bounded(&field(key), v, MAX_FLAP_COEFFICIENT, "1/rad")?;
                    Ok::<f64, FieldError>(v)
                };
                let flap = Flap {
                    control: index,
                    cl_delta: coefficient("cl_delta", input.cl_delta)?,
                    cm_delta: coefficient("cm_delta", input.cm_delta)?,
                    cd_delta: coefficient("cd_delta", input.cd_delta)?,
                };
                if flap.cd_delta < 0.0 {
                    return Err(FieldError::new(
                        field("cd_delta"),
                        format!(
                            "must be zero or positive (got {}): the drag grows with |deflection|",
                            flap.cd_delta
                        ),
                    ));
                }
                let members = input.members.as_ref().ok_or_else(|| {
                    required(
                        "members",
                        "the lifting members whose elements carry the flap",
                    )
                })?;
                if members.is_empty() {
                    return Err(FieldError::new(
                        field("members"),
                        "a flap needs at least one member",
                    ));
                }
                for (i, member) in members.iter().enumerate() {
                    let f = format!("{}[{i}]", field("members"));
                    let Some(member_input) = deck.members.get(member) else {
                        return Err(FieldError::new(
                            f,
                            format!(
                                "unknown member `{member}`; the deck defines {}",
                                list(deck.members.keys())
                            ),
                        ));
                    };
                    let Some(aero) = &member_input.aero else {
                        return Err(FieldError::new(
                            f,
                            format!(
                                "member `{member}` has no [members.{member}.aero] table: a flap \
                                 needs a lifting member"
                            ),
                        ));
                    };
                    if let Some(other) = flap_of.insert(member.as_str(), name) {
                        let message = if other == name {
                            format!("member `{member}` is listed twice")
                        } else {
                            format!(
                                "member `{member}` already carries the flap of control \
                                 `{other}`; a member takes at most one flap"
                            )
                        };
                        return Err(FieldError::new(f, message));
                    }
                    // Airloads off: the member has no airfoil, so the flap is inert there.
                    if !aero.enabled {
                        continue;
                    }
                    let range = self
                        .members
                        .iter()
                        .find(|m| &m.name == member)
                        .map(|m| m.elements.clone())
                        .unwrap_or_default();
                    for element in &mut self.elements[range] {
                        if let Some(airfoil) = &mut element.aero {
                            airfoil.flap = Some(flap.clone());
                        }
                    }
                }
                ControlKind::Flap
            }
            ControlKindInput::Force => {
                not_for(
                    &[
                        ("members", input.members.is_some()),
                        ("cl_delta", input.cl_delta.is_some()),
                        ("cm_delta", input.cm_delta.is_some()),
                        ("cd_delta", input.cd_delta.is_some()),
                    ],
                    "force",
                    "point, direction and follower",
                )?;
                let point = input
                    .point
                    .as_ref()
                    .ok_or_else(|| required("point", "the key point the force acts at"))?;
                let node = self.point_node(deck, &field("point"), point)?;
                let d = input.direction.ok_or_else(|| {
                    required(
                        "direction",
                        "the direction of the force, a-components, e.g. [0, 1, 0] (forward)",
                    )
                })?;
                direction(&field("direction"), &d)?;
                ControlKind::Force {
                    node,
                    direction: Vector3::from(d).normalize(),
                    follower: input.follower.unwrap_or(false),
                }
            }
        };
        Ok(Control {
            name: name.to_owned(),
            kind,
        })
    }
}

/// The mean over [a, b] of the piecewise-linear function through (s, v), constant beyond its
/// ends.
fn mean_over(s: &[f64], v: &[f64], a: f64, b: f64) -> f64 {
    let at = |x: f64| -> f64 {
        if x <= s[0] {
            return v[0];
        }
        for (sw, vw) in s.windows(2).zip(v.windows(2)) {
            if x <= sw[1] {
                let t = (x - sw[0]) / (sw[1] - sw[0]);
                return vw[0] + t * (vw[1] - vw[0]);
            }
        }
        v[v.len() - 1]
    };
    // Exact for a piecewise-linear function: trapezoids between the breakpoints inside [a, b].
    let mut xs = vec![a];
    xs.extend(s.iter().copied().filter(|&x| x > a && x < b));
    xs.push(b);
    let integral: f64 = xs
        .windows(2)
        .map(|w| 0.5 * (at(w[0]) + at(w[1])) * (w[1] - w[0]))
        .sum();
    integral / (b - a)
}

/// The Prandtl-type tip-loss factor F = (2/π) arccos(exp(-π d/ℓ)) at a distance d from the
/// tip, decay length ℓ (docs/deck.md, `[members.NAME.aero.tip_loss]`): 0 at the tip, 0.97 one
/// decay length inboard.
pub fn tip_loss_factor(d: f64, decay_length: f64) -> f64 {
    2.0 / std::f64::consts::PI
        * (-std::f64::consts::PI * d.max(0.0) / decay_length)
            .exp()
            .acos()
}

/// Apply `[members.NAME.aero.spanwise]` and `[members.NAME.aero.tip_loss]` to the elements of
/// a member (in order along it, of total length `length`): each element's lift slope is the
/// average of the table over the element, times the tip-loss factor at its midpoint; with
/// `cm_alpha`, its aerodynamic centre is 0.25 - (mean cm_alpha)/(mean lift slope). Every check
/// names its field under `prefix` (`members.NAME.aero`).
fn spanwise_airfoils(
    prefix: &str,
    a: &AeroSettings,
    elements: &mut [Element],
    length: f64,
) -> Result<(), FieldError> {
    let table = match &a.spanwise {
        Some(t) => {
            let field = |k: &str| format!("{prefix}.spanwise.{k}");
            if t.s.len() < 2 {
                return Err(FieldError::new(
                    field("s"),
                    format!("needs at least 2 stations (got {})", t.s.len()),
                ));
            }
            for (key, v) in [
                ("lift_slope", Some(&t.lift_slope)),
                ("cm_alpha", t.cm_alpha.as_ref()),
            ] {
                if let Some(v) = v {
                    if v.len() != t.s.len() {
                        return Err(FieldError::new(
                            field(key),
                            format!(
                                "needs one value per station of `s` ({}), got {}",
                                t.s.len(),
                                v.len()
                            ),
                        ));
                    }
                }
            }
            for (i, &x) in t.s.iter().enumerate() {
                if !x.is_finite() || (i > 0 && x <= t.s[i - 1]) {
                    return Err(FieldError::new(
                        format!("{}[{i}]", field("s")),
                        format!(
                            "the stations must be finite and strictly increasing (got {x}); they \
                             are arc lengths [m] from the member's first point"
                        ),
                    ));
                }
            }
            let tol = 1e-6 * length;
            if t.s[0] > tol || t.s[t.s.len() - 1] < length - tol {
                return Err(FieldError::new(
                    field("s"),
                    format!(
                        "the stations must cover the member, from 0 to its length {length} m (got \
                         {} to {} m); they are arc lengths from its first point",
                        t.s[0],
                        t.s[t.s.len() - 1]
                    ),
                ));
            }
            for (i, &v) in t.lift_slope.iter().enumerate() {
                if !(v.is_finite() && (0.0..=MAX_LIFT_SLOPE).contains(&v)) {
                    return Err(FieldError::new(
                        format!("{}[{i}]", field("lift_slope")),
                        format!("must be between 0 and {MAX_LIFT_SLOPE} 1/rad (got {v})"),
                    ));
                }
            }
            if let Some(cm) = &t.cm_alpha {
                for (i, &v) in cm.iter().enumerate() {
                    if !(v.is_finite() && v.abs() <= MAX_LIFT_SLOPE) {
                        return Err(FieldError::new(
                            format!("{}[{i}]", field("cm_alpha")),
                            format!("must be finite, at most {MAX_LIFT_SLOPE} 1/rad in magnitude (got {v})"),
                        ));
                    }
                }
            }
            t.enabled.then_some(t)
        }
        None => None,
    };
    let tip_loss = match a.tip_loss {
        Some(t) => {
            let l = t.decay_length.unwrap_or(a.chord);
            if !(l.is_finite() && l > 0.0 && l <= MAX_LENGTH) {
                return Err(FieldError::new(
                    format!("{prefix}.tip_loss.decay_length"),
                    format!("must be a positive length up to {MAX_LENGTH} m (got {l})"),
                ));
            }
            t.enabled.then_some(l)
        }
        None => None,
    };
    if table.is_none() && tip_loss.is_none() {
        return Ok(());
    }
    let mut s0 = 0.0;
    for (k, el) in elements.iter_mut().enumerate() {
        let s1 = s0 + el.length;
        let Some(af) = el.aero.as_mut() else {
            s0 = s1;
            continue;
        };
        if let Some(t) = table {
            let cl = mean_over(&t.s, &t.lift_slope, s0, s1);
            if cl <= 0.0 {
                return Err(FieldError::new(
                    format!("{prefix}.spanwise.lift_slope"),
                    format!(
                        "element {k} of the member (arc length {s0} to {s1} m) gets a mean lift \
                         slope of {cl}: it must be positive where the member carries airloads"
                    ),
                ));
            }
            af.lift_slope = cl;
            if let Some(cm) = &t.cm_alpha {
                let ac = 0.25 - mean_over(&t.s, cm, s0, s1) / cl;
                if !(0.0..=1.0).contains(&ac) {
                    return Err(FieldError::new(
                        format!("{prefix}.spanwise.cm_alpha"),
                        format!(
                            "element {k} of the member (arc length {s0} to {s1} m) gets an \
                             aerodynamic centre 0.25 - cm_alpha/lift_slope = {ac} chords aft of \
                             the leading edge, outside the chord"
                        ),
                    ));
                }
                af.aerodynamic_centre = ac;
            }
        }
        if let Some(l) = tip_loss {
            af.lift_slope *= tip_loss_factor(length - 0.5 * (s0 + s1), l);
        }
        s0 = s1;
    }
    Ok(())
}

/// Every element of a massless section (`massless = true`) must get a positive definite mass
/// matrix from the lumped masses smeared into it ([`Model::element_masses`]: each lumped mass
/// goes to the element that starts at its point, the last point's to the element that ends
/// there). The error names the section's `massless` field, the element and its points.
fn check_massless_elements(deck: &Deck, model: &Model) -> Result<(), FieldError> {
    let masses = model.element_masses();
    for member in &model.members {
        let Some(input) = deck.members.get(&member.name) else {
            continue;
        };
        let prefix = child("members", &member.name);
        let given = member_sections(&prefix, input)?;
        let mut segment = 0;
        for e in member.elements.clone() {
            let el = &model.elements[e];
            let (field, section) = &given[segment.min(given.len() - 1)];
            if el.nodes[1] < model.nodes.len() && model.nodes[el.nodes[1]].name.is_some() {
                segment += 1;
            }
            if !section.massless {
                continue;
            }
            let m = masses[e];
            let scale = m.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let eig = m.symmetric_eigenvalues();
            let smallest = eig.iter().fold(f64::INFINITY, |a, &x| a.min(x));
            if scale > 0.0 && smallest > 1e-12 * scale && m.cholesky().is_some() {
                continue;
            }
            let point = |n: usize| {
                model.nodes[n].name.clone().map_or_else(
                    || format!("an interior node at {}", fmt_vec(&model.nodes[n].position)),
                    |p| format!("`{p}`"),
                )
            };
            let local = e - member.elements.start;
            let got = if scale == 0.0 {
                "no lumped mass".to_owned()
            } else {
                format!(
                    "lumped masses whose mass matrix is not positive definite (smallest \
                     eigenvalue {smallest:e}: a point mass without a full inertia tensor has no \
                     inertia about the axes through it)"
                )
            };
            return Err(FieldError::new(
                child(field, "massless"),
                format!(
                    "element {local} of member {} (from {} to {}) has a massless section and gets \
                     {got}; its mass comes only from the [[lumped_masses]] smeared into it, each \
                     into the element that starts at its point (the last point's into the \
                     element that ends there): add a lumped mass with a positive definite \
                     inertia at {}, and use one element per segment of a massless section",
                    member.name,
                    point(el.nodes[0]),
                    point(el.nodes[1]),
                    point(el.nodes[0]),
                ),
            ));
        }
    }
    Ok(())
}

/// The sections of a member with their field paths: its one `section`, or one of
/// `segment_sections` per segment of its polyline (`points.len() - 1`). Exactly one of the two
/// must be given.
pub(crate) fn member_sections<'m>(
    prefix: &str,
    member: &'m MemberInput,
) -> Result<Vec<(String, &'m SectionInput)>, FieldError> {
    match (&member.section, &member.segment_sections) {
        (Some(_), Some(_)) => Err(FieldError::new(
            child(prefix, "segment_sections"),
            "give either `section` (one for the whole member) or `segment_sections` (one per \
             segment of `points`), not both",
        )),
        (None, None) => Err(FieldError::new(
            child(prefix, "section"),
            "required field is missing (or give `segment_sections`, one section per segment of \
             `points`)",
        )),
        (Some(s), None) => Ok(vec![(child(prefix, "section"), s)]),
        (None, Some(list)) => {
            let segments = member.points.len().saturating_sub(1);
            if list.len() != segments {
                return Err(FieldError::new(
                    child(prefix, "segment_sections"),
                    format!(
                        "needs one section per segment of `points`: {} points make {segments} \
                         segments, but {} sections are given",
                        member.points.len(),
                        list.len()
                    ),
                ));
            }
            Ok(list
                .iter()
                .enumerate()
                .map(|(i, s)| (format!("{prefix}.segment_sections[{i}]"), s))
                .collect())
        }
    }
}

/// Geometry of a straight (possibly twisted) member along its polyline.
fn straight<'d>(
    prefix: &str,
    member: &MemberInput,
    keys: &[KeyPoint<'d>],
    k: &Vector3<f64>,
) -> Result<Geometry<'d>, FieldError> {
    let field = |key: &str| child(prefix, key);
    let mut lengths = Vec::with_capacity(keys.len() - 1);
    for (i, pair) in keys.windows(2).enumerate() {
        let (a, b) = (&pair[0], &pair[1]);
        let length = (b.position - a.position).norm();
        let scale = a.position.norm().max(b.position.norm()).max(1.0);
        if !length.is_finite() {
            return Err(FieldError::new(
                field("points"),
                format!(
                    "segment {i} (`{}` -> `{}`) is too long to represent",
                    a.name, b.name
                ),
            ));
        }
        if length <= 1e-12 * scale {
            return Err(FieldError::new(
                field("points"),
                format!("segment {i} (`{}` -> `{}`) has zero length", a.name, b.name),
            ));
        }
        lengths.push(length);
    }
    if member.elements < lengths.len() {
        return Err(FieldError::new(
            field("elements"),
            format!(
                "{} elements cannot cover {} segments: each segment needs at least one",
                member.elements,
                lengths.len()
            ),
        ));
    }
    let counts = allocate(&lengths, member.elements);
    let b2_ref = Vector3::from(member.b2);

    let mut geometry = Geometry {
        nodes: vec![(keys[0].position, Some(keys[0].name))],
        elements: Vec::with_capacity(member.elements),
        segments: Vec::with_capacity(member.elements),
    };
    let mut s_start = 0.0;
    for (i, pair) in keys.windows(2).enumerate() {
        let (a, b) = (&pair[0], &pair[1]);
        let chord = b.position - a.position;
        let b1 = chord / lengths[i];
        let c0 = section_frame(&b1, &b2_ref).ok_or_else(|| {
            FieldError::new(
                field("b2"),
                format!(
                    "the b2 reference {} is parallel to the member axis b1 = {} of segment {i} \
                     (`{}` -> `{}`); it needs a component perpendicular to the member",
                    fmt_vec(&b2_ref),
                    fmt_vec(&b1),
                    a.name,
                    b.name
                ),
            )
        })?;
        let n = counts[i];
        let dl = lengths[i] / n as f64;
        for j in 0..n {
            let s_mid = s_start + (j as f64 + 0.5) * dl;
            geometry.elements.push((c0 * frame_rotation(k, s_mid), dl));
            geometry.segments.push(i);
            if j + 1 == n {
                geometry.nodes.push((b.position, Some(b.name)));
            } else {
                geometry
                    .nodes
                    .push((a.position + chord * ((j + 1) as f64 / n as f64), None));
            }
        }
        s_start += lengths[i];
    }
    Ok(geometry)
}

/// Geometry of a curved member: the exact curve of constant curvature from the start point.
fn curved<'d>(
    prefix: &str,
    member: &MemberInput,
    keys: &[KeyPoint<'d>],
    k: &Vector3<f64>,
) -> Result<Geometry<'d>, FieldError> {
    let field = |key: &str| child(prefix, key);
    if keys.len() != 2 {
        return Err(FieldError::new(
            field("points"),
            format!(
                "a curved member (curvature k2 or k3 nonzero) needs exactly 2 points, its start \
                 and end (got {})",
                keys.len()
            ),
        ));
    }
    let required = |key: &str, what: &str| {
        FieldError::new(
            field(key),
            format!("required for a curved member (curvature k2 or k3 nonzero): {what}"),
        )
    };
    let tangent = member
        .tangent
        .ok_or_else(|| required("tangent", "the direction b1 at the start point"))?;
    direction(&field("tangent"), &tangent)?;
    let t = Vector3::from(tangent).normalize();
    let b2_ref = Vector3::from(member.b2);
    let c0 = section_frame(&t, &b2_ref).ok_or_else(|| {
        FieldError::new(
            field("b2"),
            format!(
                "the b2 reference {} is parallel to the start tangent {}; it needs a component \
                 perpendicular to the member",
                fmt_vec(&b2_ref),
                fmt_vec(&t)
            ),
        )
    })?;
    let (start, end) = (&keys[0], &keys[1]);
    let point_at = |s: f64| start.position + c0 * (frame_rotation_integral(k, s) * Vector3::x());
    // Without a length, the arc length is the one whose end comes nearest the end point (the
    // curve then has to pass through it within the tolerance below): the end point is all a
    // user has to type consistently with the tangent and curvature.
    let length = match member.length {
        Some(length) => length,
        None => arc_length_to(
            &point_at,
            &|s| c0 * (frame_rotation(k, s) * Vector3::x()),
            &end.position,
        )
        .ok_or_else(|| {
            required(
                "length",
                "the arc length of the member [m] (no arc from the start point with this \
                     tangent and curvature comes near the end point)",
            )
        })?,
    };
    positive(&field("length"), length)?;
    bounded(&field("length"), length, MAX_LENGTH, "m")?;

    let computed_end = point_at(length);
    let miss = (computed_end - end.position).norm();
    if miss.is_nan() || miss > CURVE_END_TOLERANCE * length {
        return Err(FieldError::new(
            format!("{}[1]", field("points")),
            format!(
                "the curve from `{}` with this tangent, curvature and length ends at {}, but point \
                 `{}` is at {} ({miss:.3e} m apart; the tolerance is 1e-6 x length); move the point \
                 or adjust tangent, curvature or length",
                start.name,
                fmt_vec(&computed_end),
                end.name,
                fmt_vec(&end.position)
            ),
        ));
    }

    let n = member.elements;
    let dl = length / n as f64;
    let mut geometry = Geometry {
        nodes: Vec::with_capacity(n + 1),
        elements: Vec::with_capacity(n),
        segments: vec![0; n],
    };
    geometry.nodes.push((start.position, Some(start.name)));
    for j in 0..n {
        geometry
            .elements
            .push((c0 * frame_rotation(k, (j as f64 + 0.5) * dl), dl));
        if j + 1 == n {
            geometry.nodes.push((end.position, Some(end.name)));
        } else {
            geometry.nodes.push((point_at((j + 1) as f64 * dl), None));
        }
    }
    Ok(geometry)
}

/// Section frame with columns b1, b2, b3: b2 is `b2_ref` projected orthogonal to the unit vector
/// `b1` and normalised, b3 = b1 × b2. `None` if `b2_ref` is (nearly) parallel to `b1`.
fn section_frame(b1: &Vector3<f64>, b2_ref: &Vector3<f64>) -> Option<Matrix3<f64>> {
    let projected = b2_ref - b1 * b1.dot(b2_ref);
    let norm = projected.norm();
    if norm.is_nan() || norm <= MIN_B2_SINE * b2_ref.norm() {
        return None;
    }
    let b2 = projected / norm;
    let b3 = b1.cross(&b2);
    Some(Matrix3::from_columns(&[*b1, b2, b3]))
}

/// exp(k̃ s), the rotation of the section frame over an arc length s at constant k (Rodrigues).
/// The arc length s > 0 at which the curve `point_at` comes nearest `target`: Newton on
/// (point_at(s) − target)·tangent(s) = 0 from the chord length, where the tangent is the unit
/// derivative of the curve. None if it does not settle on a positive length.
fn arc_length_to(
    point_at: &dyn Fn(f64) -> Vector3<f64>,
    tangent: &dyn Fn(f64) -> Vector3<f64>,
    target: &Vector3<f64>,
) -> Option<f64> {
    let mut s = (target - point_at(0.0)).norm();
    if !(s.is_finite() && s > 0.0) {
        return None;
    }
    for _ in 0..100 {
        let (r, t) = (point_at(s) - target, tangent(s));
        let g = r.dot(&t);
        // d/ds (r·t) = t·t + r·t' with |t| = 1; the r·t' term by a difference.
        let h = 1e-7 * s.max(1e-3);
        let dg = 1.0 + r.dot(&((tangent(s + h) - tangent(s - h)) / (2.0 * h)));
        let step = g / if dg.abs() > 0.1 { dg } else { 1.0 };
        // Never more than half the current length per step.
        let step = step.clamp(-0.5 * s, 0.5 * s);
        s -= step;
        if step.abs() <= 1e-14 * s {
            return (s > 0.0).then_some(s);
        }
    }
    None
}

fn frame_rotation(k: &Vector3<f64>, s: f64) -> Matrix3<f64> {
    let kn = k.norm();
    if kn == 0.0 {
        return Matrix3::identity();
    }
    let theta = kn * s;
    let kh = k.cross_matrix() / kn;
    Matrix3::identity() + kh * theta.sin() + kh * kh * (2.0 * (0.5 * theta).sin().powi(2))
}

/// ∫₀ˢ exp(k̃ σ) dσ = s I + (1 - cos θ)/|k| k̂~ + (s - sin θ/|k|) k̂~², with θ = |k| s.
fn frame_rotation_integral(k: &Vector3<f64>, s: f64) -> Matrix3<f64> {
    let kn = k.norm();
    if kn == 0.0 {
        return Matrix3::identity() * s;
    }
    let theta = kn * s;
    let kh = k.cross_matrix() / kn;
    let one_minus_cos = 2.0 * (0.5 * theta).sin().powi(2);
    // theta - sin(theta), by its series where the difference would cancel.
    let theta_minus_sin = if theta.abs() < 1e-2 {
        let t3 = theta.powi(3);
        t3 / 6.0 - t3 * theta * theta / 120.0 + t3 * theta.powi(4) / 5040.0
    } else {
        theta - theta.sin()
    };
    Matrix3::identity() * s + kh * (one_minus_cos / kn) + kh * kh * (theta_minus_sin / kn)
}

/// Split `total` elements over segments of the given lengths: one each, the rest in proportion
/// to length (rounded down), and any remainder one at a time to the segment whose elements are
/// currently the longest. Requires `total >= lengths.len() >= 1`.
fn allocate(lengths: &[f64], total: usize) -> Vec<usize> {
    let sum: f64 = lengths.iter().sum();
    let spare = total.saturating_sub(lengths.len()) as f64;
    let mut counts: Vec<usize> = lengths
        .iter()
        .map(|l| 1 + (spare * l / sum).floor() as usize)
        .collect();
    let mut assigned: usize = counts.iter().sum();
    // Rounding can only overshoot by a little; take back from the segments whose elements
    // would stay the shortest.
    while assigned > total {
        let pick = (0..counts.len())
            .filter(|&i| counts[i] > 1)
            .min_by(|&a, &b| {
                let la = lengths[a] / (counts[a] - 1) as f64;
                let lb = lengths[b] / (counts[b] - 1) as f64;
                la.total_cmp(&lb)
            });
        match pick {
            Some(i) => {
                counts[i] -= 1;
                assigned -= 1;
            }
            None => break,
        }
    }
    while assigned < total {
        let mut pick = 0;
        for i in 1..counts.len() {
            if lengths[i] / counts[i] as f64 > lengths[pick] / counts[pick] as f64 {
                pick = i;
            }
        }
        counts[pick] += 1;
        assigned += 1;
    }
    counts
}

/// Inertia matrix of a lumped mass: symmetric and positive semi-definite.
fn lumped_inertia(
    field: &str,
    inertia: Option<&LumpedInertia>,
) -> Result<Matrix3<f64>, FieldError> {
    let m = match inertia {
        None => return Ok(Matrix3::zeros()),
        Some(LumpedInertia::Diagonal(d)) => Matrix3::from_diagonal(&Vector3::from(*d)),
        Some(LumpedInertia::Full(rows)) => Matrix3::from_fn(|i, j| rows[i][j]),
    };
    if m.iter().any(|x| !x.is_finite()) {
        return Err(FieldError::new(field, "all entries must be finite"));
    }
    if let Some(x) = m.iter().find(|x| x.abs() > MAX_LUMPED_INERTIA) {
        return Err(FieldError::new(
            field,
            format!(
                "entry {x:e} kg m^2 is beyond the limit of {MAX_LUMPED_INERTIA:e} kg m^2; check the \
                 units (SI)"
            ),
        ));
    }
    let scale = m.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if (m - m.transpose()).iter().any(|x| x.abs() > 1e-9 * scale) {
        return Err(FieldError::new(
            field,
            "the inertia matrix must be symmetric",
        ));
    }
    let eig = m.symmetric_eigenvalues();
    if eig.iter().any(|&e| e < -1e-12 * scale) {
        return Err(FieldError::new(
            field,
            format!(
                "the inertia matrix must be positive semi-definite (eigenvalues {})",
                fmt_vec(&eig)
            ),
        ));
    }
    Ok(m)
}

/// Checks of a section against its member: the radii of gyration sqrt(i/mu) and the mass-centre
/// offset against the member length (and the chord of a lifting member). The inertias are per
/// unit length (kg m); a radius of gyration longer than the member means a total inertia or a
/// unit slip, and an offset beyond the member (or the chord) a unit or sign slip.
fn section_plausible(
    prefix: &str,
    member: &MemberInput,
    input: &SectionInput,
    s: &crate::section::Inertia,
    length: f64,
) -> Result<(), FieldError> {
    let (lo, hi) = GYRATION_RANGE;
    for (key, i) in [("i11", s.i11), ("i22", s.i22), ("i33", s.i33)] {
        let r = (i / s.mu).sqrt();
        if !(r >= lo * length && r <= hi * length) {
            return Err(FieldError::new(
                child(prefix, key),
                format!(
                    "the radius of gyration sqrt({key}/mu) = {r:.3e} m is {} the member length \
                     {length:.6} m (accepted: {lo:e} to {hi} times it); {key} is the inertia per \
                     unit length about the mass centre [kg m = kg m^2/m], not the inertia of the \
                     whole member",
                    if r > hi * length {
                        "longer than"
                    } else {
                        "negligible against"
                    }
                ),
            ));
        }
    }
    let conventions = "cg = [xi2, xi3] is the offset of the mass centre from the beam reference \
                       axis in metres, xi2 positive toward b2 (toward the leading edge of a \
                       lifting surface), xi3 positive toward b3";
    let (limit, what) = match &member.aero {
        Some(a) => (a.chord, format!("the chord {} m", a.chord)),
        None => (length, format!("the member length {length:.6} m")),
    };
    let cg_key = if input.cg_chord.is_some() {
        "cg_chord"
    } else {
        "cg"
    };
    if let Some(x) = s.cg.iter().find(|x| x.abs() > limit) {
        return Err(FieldError::new(
            child(prefix, cg_key),
            format!(
                "the mass centre is {} m from the reference axis, more than {what}; {conventions}",
                x.abs()
            ),
        ));
    }
    Ok(())
}

/// Whether a section has no axial flexibility (EA rigid): its flexibility row and column of
/// extension are zero.
fn axially_rigid(section: &crate::section::Section) -> bool {
    (0..6).all(|j| section.compliance[(0, j)] == 0.0 && section.compliance[(j, 0)] == 0.0)
}

/// An element whose member is straight (k2 = k3 = 0): its chords are the segments of the
/// polyline.
fn straight_member(deck: &Deck, name: &str) -> bool {
    deck.members
        .get(name)
        .is_some_and(|m| m.curvature[1] == 0.0 && m.curvature[2] == 0.0)
}

impl Mesh {
    /// Over-constraint: a set of straight, axially rigid (EA rigid) segments that can carry a
    /// self-equilibrated set of axial forces, e.g. a member clamped at both ends or two members
    /// side by side between the same points. Such axial forces stretch nothing (the segments are
    /// rigid) and bend nothing (they are axial), so nothing determines them and the Jacobian is
    /// singular. Found as a nonzero null vector of the equilibrium matrix of those segments
    /// (3 rows per free node, one column per segment); clamped nodes take any force.
    fn check_axial_redundancy(&self, deck: &Deck) -> Result<(), FieldError> {
        // Bars: maximal straight runs of rigid elements between their end nodes.
        struct Bar {
            ends: [usize; 2],
            direction: Vector3<f64>,
            member: usize,
        }
        let mut bars: Vec<Bar> = Vec::new();
        for (m, member) in self.members.iter().enumerate() {
            if !straight_member(deck, &member.name) {
                continue;
            }
            for e in member.elements.clone() {
                let el = &self.elements[e];
                if !axially_rigid(&el.section) {
                    continue;
                }
                let [a, b] = el.nodes;
                let d = self.nodes[b].position - self.nodes[a].position;
                let direction = d / d.norm();
                // Merge with the previous bar of the same member across an interior (unnamed)
                // node, where nothing else is attached and the two are collinear.
                if let Some(last) = bars.last_mut() {
                    if last.member == m
                        && last.ends[1] == a
                        && self.nodes[a].name.is_none()
                        && last.direction.dot(&direction) > 1.0 - 1e-12
                    {
                        last.ends[1] = b;
                        continue;
                    }
                }
                bars.push(Bar {
                    ends: [a, b],
                    direction,
                    member: m,
                });
            }
        }
        if bars.is_empty() {
            return Ok(());
        }
        // Prune: a bar ending at a free node that no other bar reaches carries no force; repeat
        // until nothing changes (a tree of bars prunes away entirely).
        let clamped = |j: usize| self.nodes[j].support == Support::Clamped;
        let mut alive = vec![true; bars.len()];
        loop {
            let mut degree = vec![0usize; self.nodes.len()];
            for (b, bar) in bars.iter().enumerate() {
                if alive[b] {
                    degree[bar.ends[0]] += 1;
                    degree[bar.ends[1]] += 1;
                }
            }
            let mut changed = false;
            for (b, bar) in bars.iter().enumerate() {
                if alive[b] && bar.ends.iter().any(|&j| !clamped(j) && degree[j] == 1) {
                    alive[b] = false;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let live: Vec<usize> = (0..bars.len()).filter(|&b| alive[b]).collect();
        if live.is_empty() {
            return Ok(());
        }
        // Too large for a dense null-space test: leave it to the solver's own singularity check.
        const MAX_BARS: usize = 600;
        if live.len() > MAX_BARS {
            return Ok(());
        }
        let mut row_of = BTreeMap::new();
        for &b in &live {
            for &j in &bars[b].ends {
                if !clamped(j) {
                    let next = row_of.len();
                    row_of.entry(j).or_insert(next);
                }
            }
        }
        let rows = 3 * row_of.len();
        let cols = live.len();
        let mut e = nalgebra::DMatrix::<f64>::zeros(rows.max(1), cols);
        for (c, &b) in live.iter().enumerate() {
            let bar = &bars[b];
            for (end, sign) in [(bar.ends[0], -1.0), (bar.ends[1], 1.0)] {
                if let Some(&r) = row_of.get(&end) {
                    for k in 0..3 {
                        // Force of the bar on its end node: tension pulls node b toward a.
                        e[(3 * r + k, c)] = -sign * bar.direction[k];
                    }
                }
            }
        }
        // A null vector of E is an eigenvector of E^T E with a zero eigenvalue (the entries of E
        // are direction cosines, so its eigenvalues are O(1) unless zero).
        let eig = (e.transpose() * &e).symmetric_eigen();
        let largest = eig.eigenvalues.iter().fold(0.0f64, |m, &x| m.max(x));
        let smallest = (0..cols).min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let null = smallest
            .filter(|&i| eig.eigenvalues[i] <= 1e-12 * largest.max(1.0))
            .map(|i| eig.eigenvectors.column(i).into_owned());
        let Some(null) = null else {
            return Ok(());
        };
        let mut involved: Vec<&str> = Vec::new();
        for (c, &b) in live.iter().enumerate() {
            if null[c].abs() > 1e-6 * null.amax() {
                let name = self.members[bars[b].member].name.as_str();
                if !involved.contains(&name) {
                    involved.push(name);
                }
            }
        }
        let first = involved.first().copied().unwrap_or("");
        Err(FieldError::new(
            format!("members.{first}"),
            format!(
                "the structure is over-constrained: the straight, axially rigid (EA = \"rigid\") \
                 segments of {} can carry axial forces that balance each other and the clamped \
                 supports (e.g. a member clamped at both ends, or two members side by side), \
                 and no flexibility determines those forces, so the equations are singular; give \
                 one of them a finite EA (e.g. `EA = 1e9` [N]) or release a support",
                if involved.len() == 1 {
                    format!("member {first}")
                } else {
                    format!("members {}", involved.join(", "))
                }
            ),
        ))
    }
}

/// The error for a reference to a point that `[points]` does not define.
fn unknown_point(field: &str, name: &str, deck: &Deck) -> FieldError {
    FieldError::new(
        field,
        format!(
            "unknown point `{name}`; [points] defines {}",
            list(deck.points.keys())
        ),
    )
}

/// `a, b, c` (or "nothing"), for listing the names a reference could have used.
fn list<'a>(names: impl Iterator<Item = &'a String>) -> String {
    let names: Vec<&str> = names.map(String::as_str).collect();
    match names.len() {
        0 => "nothing".to_owned(),
        n if n > 20 => format!("{}, ... ({n} in all)", names[..20].join(", ")),
        _ => names.join(", "),
    }
}

/// `[x, y, z]` rounded to 9 decimals (1 nm), enough to compare coordinates by eye.
fn fmt_vec(v: &Vector3<f64>) -> String {
    let num = |x: f64| {
        let s = format!("{x:.9}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".to_owned()
        } else {
            s.to_owned()
        }
    };
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

/// The ONERA model of a `[members.NAME.stall]` table at `path`: the lift channel and the moment
/// and drag channels whose tables are given, each table on the common angles.
fn stall_model(
    st: &crate::deck::StallSettings,
    path: &str,
) -> Result<crate::aero::stall::StallModel, FieldError> {
    use crate::aero::stall::{OneraLaws, StallChannel, StaticCurve};
    let alpha: Vec<f64> = st.alpha_deg.iter().map(|a| a.to_radians()).collect();
    let laws = |input: crate::deck::OneraLawsInput, at: &str| -> Result<OneraLaws, FieldError> {
        for (key, v) in [
            ("a0", input.a0),
            ("a2", input.a2),
            ("r0", input.r0),
            ("r2", input.r2),
            ("e2", input.e2),
        ] {
            if !v.is_finite() {
                return Err(FieldError::new(
                    child(at, key),
                    format!("must be finite (got {v})"),
                ));
            }
        }
        Ok(OneraLaws {
            a0: input.a0,
            a2: input.a2,
            r0: input.r0,
            r2: input.r2,
            e2: input.e2,
        })
    };
    let channel = |values: &[f64], key: &str, law: crate::deck::OneraLawsInput, law_path: &str| {
        // The angles are checked with the lift table; a moment or drag table is named by its key.
        let at = if key == "cl" { "alpha_deg" } else { key };
        let curve =
            StaticCurve::new(&alpha, values).map_err(|e| FieldError::new(child(path, at), e))?;
        Ok::<_, FieldError>(StallChannel {
            curve,
            laws: laws(law, law_path)?,
        })
    };
    let lift = channel(&st.cl, "cl", st.lift_laws(), path)?;
    let moment_path = child(path, "moment_laws");
    let drag_path = child(path, "drag_laws");
    let moment = st
        .cm
        .as_deref()
        .map(|cm| channel(cm, "cm", st.moment_laws.unwrap_or_default(), &moment_path))
        .transpose()?;
    let drag = st
        .cd
        .as_deref()
        .map(|cd| channel(cd, "cd", st.drag_laws.unwrap_or_default(), &drag_path))
        .transpose()?;
    Ok(crate::aero::stall::StallModel { lift, moment, drag })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allocation_is_proportional_and_exact() {
        assert_eq!(allocate(&[16.0], 8), vec![8]);
        assert_eq!(allocate(&[1.0, 1.0], 5), vec![3, 2]);
        assert_eq!(allocate(&[3.0, 1.0], 8), vec![6, 2]);
        assert_eq!(allocate(&[100.0, 1.0, 1.0], 3), vec![1, 1, 1]);
        assert_eq!(allocate(&[10.0, 1.0], 4), vec![3, 1]);
        for total in 3..40 {
            let c = allocate(&[0.3, 2.0, 1.1], total);
            assert_eq!(c.iter().sum::<usize>(), total);
            assert!(c.iter().all(|&n| n >= 1));
        }
    }

    #[test]
    fn rotation_and_its_integral() {
        let k = Vector3::new(0.3, -0.2, 0.5);
        let s = 1.7;
        let r = frame_rotation(&k, s);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
        // d/ds of the integral is the rotation; check by central differences.
        let h = 1e-5;
        let d =
            (frame_rotation_integral(&k, s + h) - frame_rotation_integral(&k, s - h)) / (2.0 * h);
        assert!((d - r).norm() < 1e-9);
        // Small-angle branch agrees with the closed form across the switch.
        let kk = Vector3::new(0.0, 0.0, 1.0);
        let a = frame_rotation_integral(&kk, 0.0099999);
        let b = frame_rotation_integral(&kk, 0.0100001);
        assert!((a - b).norm() < 1e-6);
        // (C)' = C k~ for the rotation itself.
        let dr = (frame_rotation(&k, s + h) - frame_rotation(&k, s - h)) / (2.0 * h);
        assert!((dr - r * k.cross_matrix()).norm() < 1e-9);
    }
}
