//! The assembled system: one state layout and one residual `R(x, ẋ, inputs)` for the whole
//! model, with sparse analytic Jacobians `A = dR/dx` and `B = dR/dẋ` (theory.md §3.5-3.8).
//!
//! A system is a [`StateLayout`] (where every unknown sits, with its scale) and a list of
//! [`Component`]s (beam elements, node conditions, airloads, and whatever a user adds), each of
//! which adds its equations into the residual and its derivatives into the Jacobians. The system
//! is immutable once built: the operating point (load factor, flight condition, time, controls)
//! is an [`Inputs`] argument of every evaluation.
//!
//! Scaling (§3.8): the state vector stores `x = X / c` and the residual `r = w R`, with the column
//! scales c (forces, moments and reactions by s_F) and row weights w (equilibrium rows by 1/s_F,
//! kinematic rows by ΔL/2) of the layout, so every entry is O(1) in its own units. Components
//! see physical values only.

pub mod component;
pub mod controls;
pub mod inputs;
pub mod layout;

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};
use num_complex::Complex64;

use crate::scalar::Dual;

use crate::aero::airloads::AeroConstants;
use crate::aero::peters::MAX_INFLOW_STATES;
use crate::aero::PetersAirloads;
use crate::beam::element::{ElementConstants, LoadState};
use crate::beam::{BeamElement, NodeConditions, NodeLoad};
use crate::error::{ModelError, SolveError};
use crate::model::{Model, Support};
use component::{DynComponent, JacobianSink, Rows, StateView};

pub use component::{Component, Pattern};
pub use inputs::{FlightCondition, Inputs};
pub use layout::{BlockKind, ElementBlock, LayoutBuilder, NodeBlock, StateLayout};

/// The assembled system of a model.
#[derive(Debug, Clone)]
pub struct System {
    layout: StateLayout,
    components: Vec<Arc<dyn DynComponent>>,
    force_scale: f64,
    pattern_a: Pattern,
    pattern_b: Pattern,
    /// Constants of each beam element (frames, masses), for reports and initial states.
    elements: Vec<ElementConstants>,
    /// Undeformed node positions (a).
    node_positions: Vec<Vector3<f64>>,
    /// The model's own operating point: full load, its frame motion, air density and gravity.
    operating_point: Inputs,
    has_aerodynamics: bool,
    /// The control states (one per model control, in the model's order).
    controls: std::ops::Range<usize>,
    /// True if the control equations are the trim conditions of a free-flying model.
    trim: bool,
    /// The trim reference node of the model, if it has a trim.
    trim_reference: Option<usize>,
    /// Name of each control and whether it is a flap (else a force).
    control_kinds: Vec<(String, bool)>,
    /// a0 ΔL c and the undeformed lift direction b3 (a) of every lifting element.
    lifting: Vec<(f64, Vector3<f64>)>,
}

/// Physical (unscaled) unknowns of one element (theory.md §3.2).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ElementState {
    /// Displacement of the element midpoint (a) [m].
    pub u: Vector3<f64>,
    /// Wiener-Milenkovic parameters of the section rotation (a), in whichever of the two
    /// charts the solver holds them (|θ| ≤ [`CHART_SWITCH`](crate::rotation::CHART_SWITCH));
    /// [`rotation::principal`](crate::rotation::principal) and
    /// [`rotation::rotation_vector`](crate::rotation::rotation_vector) give unambiguous forms.
    pub theta: Vector3<f64>,
    /// Internal force (B) [N].
    pub force: Vector3<f64>,
    /// Internal moment (B) [N m].
    pub moment: Vector3<f64>,
    /// Linear momentum per unit length (B) [kg m/s / m].
    pub p: Vector3<f64>,
    /// Angular momentum per unit length (B) [kg m²/s / m].
    pub h: Vector3<f64>,
}

/// Physical unknowns of one node: displacement and rotation parameters (free node),
/// or support reactions (clamped node; then u and theta are the prescribed zeros).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NodeState {
    /// Displacement (a) [m].
    pub u: Vector3<f64>,
    /// Wiener-Milenkovic parameters of the rotation (a), in either chart: see
    /// [`ElementState::theta`].
    pub theta: Vector3<f64>,
    /// Reaction force of the support on the structure (a) [N], zero for a free node.
    pub reaction_force: Vector3<f64>,
    /// Reaction moment of the support on the structure (a) [N m], zero for a free node.
    pub reaction_moment: Vector3<f64>,
}

fn blocks3(m: &nalgebra::Matrix6<f64>) -> [Matrix3<f64>; 4] {
    let b = |i, j| m.fixed_view::<3, 3>(i, j).into_owned();
    [b(0, 0), b(0, 3), b(3, 0), b(3, 3)]
}

/// Discretisation choices that are not part of the physical model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct SystemOptions {
    /// Add the mesh-dependent bending correction: a chord rotation γ_c = (0, ΔL² S66/12 F2,
    /// ΔL² S55/12 F3) from the midpoint tangent (to first order the transverse-shear flexibility
    /// S33 += ΔL² S55/12, S22 += ΔL² S66/12; as a rotation it keeps inextensible members
    /// inextensible; see [`crate::beam::element::chord_direction`]). Solutions with
    /// |γ_c| > [`CHORD_CORRECTION_LIMIT`](crate::beam::element::CHORD_CORRECTION_LIMIT) are
    /// refused.
    ///
    /// With constant unknowns per element, the plain weakest-form element integrates the
    /// rotation along the element by the trapezoid rule; the added term is exactly that
    /// rule's error for the quadratic rotation of a linearly varying moment, so the static
    /// nodal deflections of a tip-loaded cantilever become exact, and the 8-element
    /// frequencies become those of the paper's Table 2 (equivalently: consistent instead of
    /// midpoint-averaged translational mass). Still second-order accurate; vanishes as ΔL → 0.
    /// Default: true.
    pub bending_correction: bool,
    /// Include the Peters airloads and inflow of the lifting elements (§5). Default: true.
    /// `false` gives the structure in vacuo.
    pub aerodynamics: bool,
    /// For a model with a trim (a free-flying aircraft): make the trimmed controls unknowns of
    /// the steady state, with the trim conditions as their equations (theory.md §4.2). Default:
    /// true. `false` gives the free-free system of the dynamics, every control an input.
    pub trim: bool,
}

impl Default for SystemOptions {
    fn default() -> Self {
        Self {
            bending_correction: true,
            aerodynamics: true,
            trim: true,
        }
    }
}

impl SystemOptions {
    /// The structure alone (no airloads), with the default element.
    pub fn in_vacuo() -> Self {
        Self {
            aerodynamics: false,
            ..Self::default()
        }
    }
}

/// Builds a [`System`] from a model, with options and added components.
#[derive(Debug)]
pub struct SystemBuilder<'m> {
    model: &'m Model,
    options: SystemOptions,
    extra: Vec<Box<dyn DynComponent>>,
}

impl<'m> SystemBuilder<'m> {
    /// The system of `model` with the default options and no added components.
    pub fn new(model: &'m Model) -> Self {
        Self {
            model,
            options: SystemOptions::default(),
            extra: Vec::new(),
        }
    }

    /// Discretisation options.
    pub fn options(mut self, options: SystemOptions) -> Self {
        self.options = options;
        self
    }

    /// Add a component (after the beam, the node conditions and the airloads of the model).
    pub fn component<C: Component + 'static>(mut self, component: C) -> Self {
        self.extra.push(Box::new(component));
        self
    }

    /// Build the system: layout, components, Jacobian patterns.
    pub fn build(self) -> Result<System, ModelError> {
        System::assemble(self.model, &self.options, self.extra)
    }
}

impl System {
    /// Build the system of equations of a model with the default options.
    pub fn new(model: &Model) -> Result<Self, ModelError> {
        SystemBuilder::new(model).build()
    }

    /// Build the system of equations of a model (smears lumped masses, sums loads, builds the pattern).
    pub fn with_options(model: &Model, options: &SystemOptions) -> Result<Self, ModelError> {
        SystemBuilder::new(model).options(*options).build()
    }

    fn assemble(
        model: &Model,
        options: &SystemOptions,
        extra: Vec<Box<dyn DynComponent>>,
    ) -> Result<Self, ModelError> {
        let ne = model.elements.len();
        let nn = model.nodes.len();
        if ne == 0 {
            return Err(ModelError::Empty);
        }
        if model.is_free_flying() && model.trim.is_none() {
            return Err(ModelError::NoSupport);
        }
        let bad_node = |what: String, node: usize| ModelError::BadNode {
            what,
            node,
            count: nn,
        };
        // Element node indices first: the connectivity indexes by them.
        for (e, el) in model.elements.iter().enumerate() {
            if let Some(&n) = el.nodes.iter().find(|&&n| n >= nn) {
                return Err(bad_node(format!("element {e}"), n));
            }
        }
        let conn = model.node_connectivity();
        for (j, (s, e)) in conn.iter().enumerate() {
            if s.is_empty() && e.is_empty() {
                return Err(ModelError::IsolatedNode { node: j });
            }
        }
        // Element masses, with lumped masses smeared into an adjacent element (§3.4).
        for (i, lm) in model.lumped_masses.iter().enumerate() {
            if lm.node >= nn {
                return Err(bad_node(format!("lumped mass {i}"), lm.node));
            }
            if conn[lm.node].0.is_empty() && conn[lm.node].1.is_empty() {
                return Err(ModelError::IsolatedNode { node: lm.node });
            }
        }
        let masses = model.element_masses();
        let mut elements = Vec::with_capacity(ne);
        for (e, el) in model.elements.iter().enumerate() {
            if !(el.length > 0.0 && el.length.is_finite()) {
                return Err(ModelError::BadElement {
                    element: e,
                    reason: format!("length {} is not positive", el.length),
                });
            }
            let minv = masses[e].try_inverse().ok_or(ModelError::BadElement {
                element: e,
                reason: "mass matrix is singular".into(),
            })?;
            let m21 = masses[e].fixed_view::<3, 3>(3, 0).into_owned();
            let compliance = el.section.compliance;
            let chord_correction = if options.bending_correction {
                let h2 = el.length * el.length / 12.0;
                Vector3::new(0.0, h2 * compliance[(5, 5)], h2 * compliance[(4, 4)])
            } else {
                Vector3::zeros()
            };
            elements.push(ElementConstants {
                length: el.length,
                c_ab: el.c_ab,
                midpoint: el.midpoint,
                s: blocks3(&compliance),
                chord_correction,
                minv: blocks3(&minv),
                mu: masses[e][(0, 0)],
                first_moment: Vector3::new(m21[(2, 1)], m21[(0, 2)], m21[(1, 0)]),
                dead_force: Vector3::zeros(),
                dead_moment: Vector3::zeros(),
                follower_force: Vector3::zeros(),
                follower_moment: Vector3::zeros(),
            });
        }
        for (i, dl) in model.distributed_loads.iter().enumerate() {
            let k = elements.get_mut(dl.element).ok_or(ModelError::BadElement {
                element: dl.element,
                reason: format!("distributed load {i} refers to a missing element"),
            })?;
            if dl.follower {
                k.follower_force += dl.force;
                k.follower_moment += dl.moment;
            } else {
                k.dead_force += dl.force;
                k.dead_moment += dl.moment;
            }
        }
        let mut node_loads: Vec<NodeLoad> = (0..nn)
            .map(|j| {
                let e = conn[j]
                    .0
                    .first()
                    .or(conn[j].1.first())
                    .copied()
                    .unwrap_or(0);
                NodeLoad {
                    c_ab: model.elements[e].c_ab,
                    ..Default::default()
                }
            })
            .collect();
        for (i, pl) in model.point_loads.iter().enumerate() {
            let nl = node_loads
                .get_mut(pl.node)
                .ok_or(bad_node(format!("point load {i}"), pl.node))?;
            if pl.follower {
                nl.follower_force += pl.force;
                nl.follower_moment += pl.moment;
            } else {
                nl.dead_force += pl.force;
                nl.dead_moment += pl.moment;
            }
        }
        let clamped: Vec<bool> = model
            .nodes
            .iter()
            .map(|n| n.support == Support::Clamped)
            .collect();
        let force_scale = Self::choose_force_scale(model);
        let mut aero = Vec::with_capacity(ne);
        for (e, el) in model.elements.iter().enumerate() {
            let a = match &el.aero {
                Some(af) if options.aerodynamics && model.air_density > 0.0 => {
                    if af.inflow_states > MAX_INFLOW_STATES {
                        return Err(ModelError::BadElement {
                            element: e,
                            reason: format!(
                                "the Peters airloads take 0 (quasi-steady) to {MAX_INFLOW_STATES} inflow states, not {}",
                                af.inflow_states
                            ),
                        });
                    }
                    if af.chord.is_nan() || af.chord <= 0.0 || !af.lift_slope.is_finite() {
                        return Err(ModelError::BadElement {
                            element: e,
                            reason: "airfoil chord must be positive".into(),
                        });
                    }
                    Some(AeroConstants::of(af, af.inflow_states))
                }
                _ => None,
            };
            aero.push(a);
        }
        // The layout: element and node blocks, then the states each component declares.
        let lengths: Vec<f64> = model.elements.iter().map(|e| e.length).collect();
        let mut builder = LayoutBuilder::new(&lengths, &clamped, force_scale);
        let trim = Self::check_controls(model)?.filter(|_| options.trim);
        let control_kind = |k: usize| &model.controls[k].kind;
        let names: Vec<&str> = model.controls.iter().map(|c| c.name.as_str()).collect();
        let trimmed: Vec<Option<usize>> = (0..names.len())
            .map(|k| trim.and_then(|t| t.controls.iter().position(|&c| c == k)))
            .collect();
        let force = |k: usize| matches!(control_kind(k), crate::model::ControlKind::Force { .. });
        let cols: Vec<f64> = (0..names.len())
            .map(|k| if force(k) { force_scale } else { 1.0 })
            .collect();
        let rows: Vec<f64> = (0..names.len())
            .map(|k| match trimmed[k] {
                Some(_) => 1.0,
                None if force(k) => 1.0 / force_scale,
                None => 1.0,
            })
            .collect();
        let controls = builder.add_states("control", &names, &cols, &rows);
        let nodes_of = |e: usize, l: &StateLayout| {
            let [a, b] = model.elements[e].nodes;
            [l.node(a), l.node(b)]
        };
        let has_aerodynamics = aero.iter().any(Option::is_some);
        let mut components: Vec<Box<dyn DynComponent>> = Vec::with_capacity(2 * ne + nn);
        for (e, k) in elements.iter().enumerate() {
            let l = builder.layout();
            components.push(Box::new(BeamElement::new(
                e,
                k.clone(),
                l.element(e),
                nodes_of(e, l),
            )));
            if let Some(a) = aero[e].take() {
                let flap = model.elements[e]
                    .aero
                    .as_ref()
                    .and_then(|af| af.flap.as_ref());
                let stall = model.elements[e]
                    .aero
                    .as_ref()
                    .and_then(|af| af.stall.clone());
                if let Some(stall) = stall {
                    components.push(Box::new(crate::aero::stall::OneraStall::new(
                        e,
                        k.clone(),
                        a.clone(),
                        stall,
                        l.element(e),
                        nodes_of(e, l),
                    )));
                }
                components.push(Box::new(PetersAirloads::new(
                    e,
                    k.clone(),
                    a,
                    l.element(e),
                    nodes_of(e, l),
                    flap.map(|f| controls.start + f.control),
                )));
            }
        }
        for (j, load) in node_loads.into_iter().enumerate() {
            components.push(Box::new(NodeConditions::new(
                j,
                builder.layout().node(j),
                load,
            )));
        }
        let reference = trim.and_then(|t| builder.layout().node(t.reference_node).displacement());
        components.push(Box::new(controls::ControlEquations::new(
            controls.start,
            trimmed,
            reference,
        )));
        for (k, c) in model.controls.iter().enumerate() {
            if let crate::model::ControlKind::Force {
                node,
                direction,
                follower,
            } = c.kind
            {
                components.push(Box::new(controls::ControlForce::new(
                    c.name.clone(),
                    node,
                    builder.layout().node(node),
                    controls.start + k,
                    direction,
                    follower,
                )));
            }
        }
        components.extend(extra);
        for c in &mut components {
            c.declare(&mut builder)?;
        }
        let layout = builder.finish();
        let mut sys = Self {
            layout,
            components: components.into_iter().map(Arc::from).collect(),
            force_scale,
            pattern_a: Vec::new(),
            pattern_b: Vec::new(),
            elements,
            node_positions: model.nodes.iter().map(|n| n.position).collect(),
            operating_point: Inputs {
                controls: vec![0.0; model.controls.len()],
                ..Inputs::steady(model.flight_condition())
            },
            has_aerodynamics,
            controls,
            trim: trim.is_some(),
            trim_reference: model.trim.as_ref().map(|t| t.reference_node),
            control_kinds: model
                .controls
                .iter()
                .map(|c| (c.name.clone(), c.kind == crate::model::ControlKind::Flap))
                .collect(),
            lifting: model
                .elements
                .iter()
                .filter_map(|e| {
                    let af = e.aero.as_ref().filter(|_| has_aerodynamics)?;
                    Some((
                        af.lift_slope * af.chord * e.length,
                        e.c_ab.column(2).into_owned(),
                    ))
                })
                .collect(),
        };
        let x0 = vec![0.0; sys.len()];
        let (mut pa, mut pb) = (Vec::new(), Vec::new());
        sys.emit_jacobians(
            &x0,
            &x0,
            &sys.operating_point,
            JacobianSink::pattern(&mut pa, &mut pb),
        );
        sys.pattern_a = pa;
        sys.pattern_b = pb;
        Ok(sys)
    }

    /// Check the controls, the flaps that refer to them and the trim; the trim if there is one.
    fn check_controls(model: &Model) -> Result<Option<&crate::model::Trim>, ModelError> {
        use crate::model::ControlKind;
        let nn = model.nodes.len();
        for (k, c) in model.controls.iter().enumerate() {
            if let ControlKind::Force {
                node, direction, ..
            } = &c.kind
            {
                if *node >= nn {
                    return Err(ModelError::BadNode {
                        what: format!("control {}", c.name),
                        node: *node,
                        count: nn,
                    });
                }
                if !(direction.iter().all(|v| v.is_finite())
                    && (direction.norm() - 1.0).abs() < 1e-9)
                {
                    return Err(ModelError::BadTrim(format!(
                        "control {} (#{k}): the force direction must be a unit vector",
                        c.name
                    )));
                }
            }
        }
        for (e, el) in model.elements.iter().enumerate() {
            let Some(f) = el.aero.as_ref().and_then(|a| a.flap.as_ref()) else {
                continue;
            };
            match model.controls.get(f.control).map(|c| &c.kind) {
                Some(ControlKind::Flap) => {}
                _ => {
                    return Err(ModelError::BadElement {
                        element: e,
                        reason: format!(
                            "its flap refers to control {}, which is not a flap control",
                            f.control
                        ),
                    })
                }
            }
            if ![f.cl_delta, f.cm_delta, f.cd_delta]
                .iter()
                .all(|v| v.is_finite())
            {
                return Err(ModelError::BadElement {
                    element: e,
                    reason: "its flap coefficients must be finite".into(),
                });
            }
        }
        let Some(trim) = &model.trim else {
            return Ok(None);
        };
        if !model.is_free_flying() {
            return Err(ModelError::BadTrim(
                "a model with a clamped node has no rigid-body motion to trim".into(),
            ));
        }
        if trim.reference_node >= nn {
            return Err(ModelError::BadNode {
                what: "the trim reference".into(),
                node: trim.reference_node,
                count: nn,
            });
        }
        if trim.controls.len() != 3 {
            return Err(ModelError::BadTrim(format!(
                "{} trim unknowns for 3 conditions (the balance of the total force of a free \
                 structure: fore-aft, vertical, lateral); trim exactly three controls",
                trim.controls.len()
            )));
        }
        for (i, &k) in trim.controls.iter().enumerate() {
            if k >= model.controls.len() {
                return Err(ModelError::BadTrim(format!(
                    "trim unknown {i} refers to control {k}, but the model has {}",
                    model.controls.len()
                )));
            }
            if trim.controls[..i].contains(&k) {
                return Err(ModelError::BadTrim(format!(
                    "control {} is trimmed twice",
                    model.controls[k].name
                )));
            }
        }
        Ok(Some(trim))
    }

    /// Force scale s_F: a power of two near the median bending/torsion stiffness over the span squared.
    fn choose_force_scale(model: &Model) -> f64 {
        let span: f64 = model
            .elements
            .iter()
            .map(|e| e.length)
            .sum::<f64>()
            .max(1e-9);
        let mut stiff: Vec<f64> = model
            .elements
            .iter()
            .flat_map(|e| (3..6).map(move |i| e.section.compliance[(i, i)]))
            .filter(|s| *s > 0.0)
            .map(|s| 1.0 / s)
            .collect();
        if stiff.is_empty() {
            return 1.0;
        }
        stiff.sort_by(f64::total_cmp);
        let median = stiff[stiff.len() / 2];
        2f64.powi((median / (span * span)).log2().round().clamp(-60.0, 60.0) as i32)
    }

    /// The state layout: where each unknown sits, its name and scale.
    pub fn layout(&self) -> &StateLayout {
        &self.layout
    }

    /// Number of unknowns (= number of equations).
    pub fn len(&self) -> usize {
        self.layout.len()
    }

    /// True if the system has no unknowns (never for a valid model).
    pub fn is_empty(&self) -> bool {
        self.layout.is_empty()
    }

    /// Names of the components, in assembly order.
    pub fn component_names(&self) -> Vec<String> {
        self.components.iter().map(|c| c.name()).collect()
    }

    /// The model's own operating point: full load, the model's frame motion, air density and
    /// gravity, time 0, no control deflections.
    pub fn operating_point(&self) -> &Inputs {
        &self.operating_point
    }

    /// Number of control inputs the system takes (one per model control: flaps, forces).
    pub fn n_controls(&self) -> usize {
        self.controls.len()
    }

    /// The indices of the control states (one per model control, in the model's order).
    pub fn control_states(&self) -> std::ops::Range<usize> {
        self.controls.clone()
    }

    /// Physical control values (rad for flaps, N for forces) of the scaled state `x`.
    pub fn control_values(&self, x: &[f64]) -> Vec<f64> {
        let v = StateView::new(x, self.layout.column_scale());
        self.controls.clone().map(|i| v.get(i)).collect()
    }

    /// Set the control states of the scaled state `x` to physical `values`.
    pub fn set_control_values(&self, x: &mut [f64], values: &[f64]) {
        let cs = self.layout.column_scale();
        for (i, v) in self.controls.clone().zip(values) {
            x[i] = v / cs[i];
        }
    }

    /// Name of control `k`.
    pub fn control_name(&self, k: usize) -> &str {
        &self.control_kinds[k].0
    }

    /// True if control `k` is a flap (its value an angle), false for a force.
    pub fn control_is_flap(&self, k: usize) -> bool {
        self.control_kinds[k].1
    }

    /// The trim reference node of the model (whether or not this system solves the trim).
    pub fn trim_reference(&self) -> Option<usize> {
        self.trim_reference
    }

    /// For every lifting element with airloads: its lift slope times its area, a0 c ΔL [m^2],
    /// and its undeformed lift direction b3 (a-components).
    pub fn lifting_areas(&self) -> impl Iterator<Item = (f64, Vector3<f64>)> + '_ {
        self.lifting.iter().copied()
    }

    /// True if the system solves a trim: its trimmed controls are unknowns of the steady state.
    pub fn is_trim(&self) -> bool {
        self.trim
    }

    /// Check that `inputs` fit the system: finite values, a non-negative air density, one
    /// deflection per control.
    pub fn check_inputs(&self, inputs: &Inputs) -> Result<(), SolveError> {
        let f = &inputs.flight;
        let finite = [inputs.time, inputs.load_factor, f.air_density]
            .iter()
            .chain(f.velocity.iter())
            .chain(f.angular_velocity.iter())
            .chain(f.gravity.iter())
            .chain(inputs.controls.iter())
            .all(|v| v.is_finite());
        if !finite {
            return Err(SolveError::BadInput(format!(
                "every input must be finite: {inputs:?}"
            )));
        }
        if f.air_density < 0.0 {
            return Err(SolveError::BadInput(format!(
                "the air density must not be negative (got {} kg/m^3)",
                f.air_density
            )));
        }
        if inputs.controls.len() != self.n_controls() {
            return Err(SolveError::BadInput(format!(
                "the system has {} controls, the inputs give {} deflections",
                self.n_controls(),
                inputs.controls.len()
            )));
        }
        Ok(())
    }

    /// Row weights that undo the element-length weighting of the kinematic rows f_P, f_H
    /// (1 elsewhere). The Newton solve wants those rows weighted; the sparse LU of the shifted
    /// pencil pivots better without (eigenvalues do not depend on row scaling).
    pub fn kinematic_row_unweights(&self) -> Vec<f64> {
        let mut w = vec![1.0; self.len()];
        let rs = self.layout.row_scale();
        for e in 0..self.layout.n_elements() {
            let p = self.layout.element(e).p();
            for i in p..p + 6 {
                w[i] = 1.0 / rs[i];
            }
        }
        w
    }

    /// Indices of every rotation-parameter unknown (element θ and free-node θ̂).
    pub fn rotation_indices(&self) -> impl Iterator<Item = usize> + '_ {
        self.layout.rotation_indices()
    }

    /// Checks a converged state `x` at `inputs` against the range of every component's model
    /// (e.g. the angles of a stall table): [`SolveError::OutsideModel`] naming the first that is
    /// left.
    pub fn check_ranges(&self, x: &[f64], inputs: &Inputs) -> Result<(), SolveError> {
        let view = StateView::new(x, self.layout.column_scale());
        for c in &self.components {
            c.check_range(&view, inputs)
                .map_err(|e| SolveError::OutsideModel(format!("{}: {e}", c.name())))?;
        }
        Ok(())
    }

    /// An error if the bending correction of any element of the (scaled) state `x` turns its
    /// chord by more than [`CHORD_CORRECTION_LIMIT`](crate::beam::element::CHORD_CORRECTION_LIMIT)
    /// (the mesh is too coarse for the correction at this load). Solvers call this on every state
    /// they return; it costs a few operations per element.
    pub fn check_chord_correction(&self, x: &[f64]) -> Result<(), SolveError> {
        use crate::beam::element::{chord_correction_angle, CHORD_CORRECTION_LIMIT};
        let worst = self
            .elements
            .iter()
            .enumerate()
            .map(|(e, k)| {
                (
                    e,
                    chord_correction_angle(k, &self.element_state(x, e).force),
                )
            })
            .fold((0, 0.0f64), |a, b| if b.1 > a.1 { b } else { a });
        let (element, angle) = worst;
        if angle > CHORD_CORRECTION_LIMIT {
            let length = self.elements[element].length;
            return Err(SolveError::MeshTooCoarse {
                element,
                angle,
                limit: CHORD_CORRECTION_LIMIT,
                suggested_length: length * (0.5 * CHORD_CORRECTION_LIMIT / angle).sqrt(),
            });
        }
        Ok(())
    }

    /// Move every set of rotation parameters of the (scaled) state `x` with |c| >
    /// [`CHART_SWITCH`](crate::rotation::CHART_SWITCH) to the other chart (§1.3): the same
    /// rotations, bounded parameters. Solvers call this after every update of the unknowns; the
    /// residual compares nearby rotations in one chart, so its roots do not depend on the charts
    /// and no approximation is made. Returns true if any set moved.
    pub fn switch_charts(&self, x: &mut [f64]) -> bool {
        self.rechart(x, |_, c| {
            (c.norm() > crate::rotation::CHART_SWITCH).then(|| crate::rotation::other_chart(&c))
        })
    }

    /// [`System::switch_charts`] for a state with rates (scaled like the state): the rates ċ of
    /// a switched set become (dc*/dc) ċ, the rates of the same motion in the other chart.
    pub fn switch_charts_with_rates(&self, x: &mut [f64], rates: &mut [f64]) -> bool {
        let mut switched = Vec::new();
        let moved = self.rechart(x, |o, c| {
            (c.norm() > crate::rotation::CHART_SWITCH).then(|| {
                switched.push((o, crate::rotation::other_chart_jacobian(&c)));
                crate::rotation::other_chart(&c)
            })
        });
        let cs = self.layout.column_scale();
        for (o, jacobian) in switched {
            let rate = jacobian * Vector3::from_fn(|i, _| rates[o + i] * cs[o + i]);
            for i in 0..3 {
                rates[o + i] = rate[i] / cs[o + i];
            }
        }
        moved
    }

    /// Express every set of rotation parameters of `x` in the chart nearer the same set of
    /// `reference` (both scaled states of this system), e.g. the state of the previous time step
    /// in the charts of the current one before rates are formed from their difference. Returns
    /// true if any set moved.
    pub fn align_charts(&self, x: &mut [f64], reference: &[f64]) -> bool {
        let reference = StateView::new(reference, self.layout.column_scale());
        self.rechart(x, |o, c| {
            match crate::rotation::nearest_chart(&c, &reference.vec3(o)) {
                (twin, true) => Some(twin),
                (_, false) => None,
            }
        })
    }

    /// Replace each set of rotation parameters c (physical values, first index o) of the scaled
    /// state `x` by `choose(o, c)` where that is Some; true if any was replaced.
    fn rechart(
        &self,
        x: &mut [f64],
        mut choose: impl FnMut(usize, Vector3<f64>) -> Option<Vector3<f64>>,
    ) -> bool {
        let cs = self.layout.column_scale();
        let mut moved = false;
        for o in self.layout.rotation_sets() {
            let c = StateView::new(x, cs).vec3(o);
            if let Some(new) = choose(o, c) {
                for i in 0..3 {
                    x[o + i] = new[i] / cs[o + i];
                }
                moved = true;
            }
        }
        moved
    }

    /// Number of inflow states in the system.
    pub fn n_inflow(&self) -> usize {
        self.layout.n_inflow()
    }

    /// True if the system includes airloads.
    pub fn has_aerodynamics(&self) -> bool {
        self.has_aerodynamics
    }

    /// Number of beam elements.
    pub fn n_elements(&self) -> usize {
        self.layout.n_elements()
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.layout.n_nodes()
    }

    /// The force scale s_F of §3.8.
    pub fn force_scale(&self) -> f64 {
        self.force_scale
    }

    /// Scale factors: physical unknown i = `column_scale()[i]` * scaled unknown i.
    pub fn column_scale(&self) -> &[f64] {
        self.layout.column_scale()
    }

    /// Sparsity pattern of A = dR/dx, in the order of [`System::jacobians`] values.
    pub fn pattern_a(&self) -> &Pattern {
        &self.pattern_a
    }

    /// Sparsity pattern of B = dR/dxdot.
    pub fn pattern_b(&self) -> &Pattern {
        &self.pattern_b
    }

    /// Human-readable name of unknown `i` (for error messages).
    pub fn unknown_name(&self, i: usize) -> String {
        self.layout.unknown_name(i)
    }

    /// Initial guess (scaled) at the model's own operating point: see [`System::initial_state_at`].
    pub fn initial_state(&self) -> Vec<f64> {
        self.initial_state_at(&self.operating_point)
    }

    /// Initial guess (scaled): undeformed, momenta of the rigid motion of frame a at the given
    /// flight condition (§6).
    pub fn initial_state_at(&self, inputs: &Inputs) -> Vec<f64> {
        self.rigid_motion_state(inputs, &Matrix3::identity(), &Vector3::zeros())
    }

    /// The state (scaled) of the undeformed structure turned rigidly by the active rotation
    /// `rotation` (a-components) about the point `pivot` and moving with frame a at `inputs`:
    /// every free node and element displaced by (R − I)(r − pivot) and rotated by R, momenta
    /// of the rotated sections moving with the frame (§6), no internal loads, controls at the
    /// values of `inputs`. The start of a trim from an estimated attitude (theory.md §4.2); with
    /// R = I it is [`System::initial_state_at`]. Clamped nodes cannot turn: use it on free models.
    pub fn rigid_motion_state(
        &self,
        inputs: &Inputs,
        rotation: &Matrix3<f64>,
        pivot: &Vector3<f64>,
    ) -> Vec<f64> {
        let mut x = vec![0.0; self.len()];
        let cs = self.layout.column_scale().to_vec();
        let c = crate::rotation::from_rotation_vector(
            &nalgebra::Rotation3::from_matrix(rotation).scaled_axis(),
        );
        let put = |x: &mut [f64], o: usize, v: &Vector3<f64>| {
            for i in 0..3 {
                x[o + i] = v[i] / cs[o + i];
            }
        };
        let moved = |r: &Vector3<f64>| (rotation - Matrix3::identity()) * (r - pivot);
        let load = LoadState::of(inputs);
        for (e, k) in self.elements.iter().enumerate() {
            let b = self.layout.element(e);
            put(&mut x, b.u(), &moved(&k.midpoint));
            put(&mut x, b.theta(), &c);
            let cba = (rotation * k.c_ab).transpose();
            let vb = cba * k.frame_velocity(&load);
            let wb = cba * load.frame_angular_velocity;
            let mut minv6 = nalgebra::Matrix6::zeros();
            minv6.fixed_view_mut::<3, 3>(0, 0).copy_from(&k.minv[0]);
            minv6.fixed_view_mut::<3, 3>(0, 3).copy_from(&k.minv[1]);
            minv6.fixed_view_mut::<3, 3>(3, 0).copy_from(&k.minv[2]);
            minv6.fixed_view_mut::<3, 3>(3, 3).copy_from(&k.minv[3]);
            let vw = nalgebra::Vector6::new(vb[0], vb[1], vb[2], wb[0], wb[1], wb[2]);
            if let Some(m) = minv6.try_inverse() {
                let ph = m * vw;
                put(&mut x, b.p(), &ph.fixed_rows::<3>(0).into_owned());
                put(&mut x, b.h(), &ph.fixed_rows::<3>(3).into_owned());
            }
        }
        for j in 0..self.n_nodes() {
            if let Some(o) = self.layout.node(j).displacement() {
                put(&mut x, o, &moved(&self.node_positions[j]));
                put(&mut x, o + 3, &c);
            }
        }
        self.set_control_values(&mut x, &inputs.controls);
        x
    }

    /// Mass per unit length of element `e`, with the lumped masses smeared into it [kg/m].
    pub fn element_mass_per_length(&self, e: usize) -> f64 {
        self.elements[e].mu
    }

    /// Total mass of the structure with its lumped masses [kg].
    pub fn total_mass(&self) -> f64 {
        self.elements.iter().map(|k| k.mu * k.length).sum()
    }

    /// The residual of every component into `r`, then the row weights.
    fn assemble_residual<T: crate::scalar::Scalar>(
        &self,
        x: &[T],
        xdot: &[T],
        r: &mut [T],
        eval: impl Fn(&dyn DynComponent, &StateView<'_, T>, &StateView<'_, T>, &mut Rows<'_, T>),
    ) {
        let n = self.len();
        assert!(
            x.len() == n && xdot.len() == n && r.len() == n,
            "state vectors must have length {n}"
        );
        r.iter_mut().for_each(|v| *v = T::zero());
        let cs = self.layout.column_scale();
        let (xv, xdv) = (StateView::new(x, cs), StateView::new(xdot, cs));
        {
            let mut rows = Rows::new(r);
            for c in &self.components {
                eval(c.as_ref(), &xv, &xdv, &mut rows);
            }
        }
        for (v, &w) in r.iter_mut().zip(self.layout.row_scale()) {
            *v *= T::of(w);
        }
    }

    /// Scaled residual R(x, ẋ, inputs).
    pub fn residual(&self, x: &[f64], xdot: &[f64], inputs: &Inputs, r: &mut [f64]) {
        self.assemble_residual(x, xdot, r, |c, x, xd, r| c.residual_f64(x, xd, inputs, r))
    }

    /// Scaled residual at complex arguments (non-conjugating arithmetic), for complex-step
    /// derivative checks: Im R(x + i h v) / h = (dR/dx) v.
    pub fn residual_complex(
        &self,
        x: &[Complex64],
        xdot: &[Complex64],
        inputs: &Inputs,
        r: &mut [Complex64],
    ) {
        self.assemble_residual(x, xdot, r, |c, x, xd, r| c.residual_c64(x, xd, inputs, r))
    }

    /// Scaled residual at dual-complex arguments ([`crate::scalar::Dual`]), for exact second
    /// derivatives: the complex step of the forward derivative.
    pub fn residual_dual(&self, x: &[Dual], xdot: &[Dual], inputs: &Inputs, r: &mut [Dual]) {
        self.assemble_residual(x, xdot, r, |c, x, xd, r| c.residual_dual(x, xd, inputs, r))
    }

    /// Values of A = dR/dx and B = dR/dxdot (scaled), in the order of the patterns.
    pub fn jacobians(
        &self,
        x: &[f64],
        xdot: &[f64],
        inputs: &Inputs,
        a: &mut Vec<f64>,
        b: &mut Vec<f64>,
    ) {
        a.clear();
        b.clear();
        let (rs, cs) = (self.layout.row_scale(), self.layout.column_scale());
        self.emit_jacobians(x, xdot, inputs, JacobianSink::values(a, Some(b), rs, cs));
        debug_assert_eq!(a.len(), self.pattern_a.len());
        debug_assert_eq!(b.len(), self.pattern_b.len());
    }

    /// Values of A only.
    pub fn jacobian_a(&self, x: &[f64], xdot: &[f64], inputs: &Inputs, a: &mut Vec<f64>) {
        a.clear();
        let (rs, cs) = (self.layout.row_scale(), self.layout.column_scale());
        self.emit_jacobians(x, xdot, inputs, JacobianSink::values(a, None, rs, cs));
        debug_assert_eq!(a.len(), self.pattern_a.len());
    }

    /// Every component's Jacobian entries, in a fixed order that does not depend on the values,
    /// so the same walk builds the pattern (once) and fills the value slots (every iteration).
    fn emit_jacobians(&self, x: &[f64], xdot: &[f64], inputs: &Inputs, mut sink: JacobianSink<'_>) {
        let cs = self.layout.column_scale();
        let (xv, xdv) = (StateView::new(x, cs), StateView::new(xdot, cs));
        for c in &self.components {
            c.jacobians(&xv, &xdv, inputs, &mut sink);
        }
    }

    /// Physical unknowns of element `e` from the scaled state.
    pub fn element_state(&self, x: &[f64], e: usize) -> ElementState {
        let b = self.layout.element(e);
        let v = StateView::new(x, self.layout.column_scale());
        ElementState {
            u: v.vec3(b.u()),
            theta: v.vec3(b.theta()),
            force: v.vec3(b.force()),
            moment: v.vec3(b.moment()),
            p: v.vec3(b.p()),
            h: v.vec3(b.h()),
        }
    }

    /// Physical unknowns of node `j` from the scaled state.
    pub fn node_state(&self, x: &[f64], j: usize) -> NodeState {
        let v = StateView::new(x, self.layout.column_scale());
        match self.layout.node(j) {
            NodeBlock::Free { offset } => NodeState {
                u: v.vec3(offset),
                theta: v.vec3(offset + 3),
                reaction_force: Vector3::zeros(),
                reaction_moment: Vector3::zeros(),
            },
            NodeBlock::Clamped { offset } => NodeState {
                u: Vector3::zeros(),
                theta: Vector3::zeros(),
                reaction_force: v.vec3(offset),
                reaction_moment: v.vec3(offset + 3),
            },
        }
    }

    /// Deformed node positions (a) of the scaled state.
    pub fn deformed_nodes(&self, x: &[f64]) -> Vec<Vector3<f64>> {
        (0..self.n_nodes())
            .map(|j| self.node_positions[j] + self.node_state(x, j).u)
            .collect()
    }

    /// Undeformed node positions (a).
    pub fn node_positions(&self) -> &[Vector3<f64>] {
        &self.node_positions
    }

    /// Length ΔL of element `e` [m].
    pub fn element_length(&self, e: usize) -> f64 {
        self.elements[e].length
    }

    /// Undeformed frame C^ab of element `e`.
    pub fn element_frame(&self, e: usize) -> nalgebra::Matrix3<f64> {
        self.elements[e].c_ab
    }

    /// Squared radius of gyration about b1 of element `e` (for mode classification) [m^2].
    pub fn element_gyration_radius_sq(&self, e: usize) -> f64 {
        // (M^-1)_22 block inverse gives the inertia; use its (1,1) entry over mu.
        let k = &self.elements[e];
        let i11 = k.minv[3].try_inverse().map(|m| m[(0, 0)]).unwrap_or(0.0);
        (i11 / k.mu).abs()
    }

    /// True if node `j` is clamped.
    pub fn is_clamped(&self, j: usize) -> bool {
        self.layout.node(j).is_clamped()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_at_speed_keep_the_model_flight_direction_and_rotation() {
        let mut m = crate::presets::patil_wing(2);
        // At rest: the sweep flies along a2.
        let s = System::new(&m).unwrap();
        let i = s.operating_point().at_speed(20.0);
        assert_eq!(i.flight.velocity, Vector3::new(0.0, 20.0, 0.0));
        // A yawed, rolling frame keeps its direction and angular velocity.
        m.frame.velocity = Vector3::new(3.0, 4.0, 0.0);
        m.frame.angular_velocity = Vector3::new(0.0, 0.1, 0.0);
        let s = System::new(&m).unwrap();
        let i = s.operating_point().at_speed(10.0);
        assert!((i.flight.velocity - Vector3::new(6.0, 8.0, 0.0)).norm() < 1e-12);
        assert_eq!(i.flight.angular_velocity, m.frame.angular_velocity);
    }
}
