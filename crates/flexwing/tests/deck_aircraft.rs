//! The complete free-flying aircraft deck (`models/patil-aircraft.toml`) and the deck fields it
//! uses: controls (flaps, forces), trim, the stiffness factor, airloads switched off, the
//! flight-path angle, rigid GJ/EI. Deck reading and `Deck::to_model` only (no `System`).

use std::path::{Path, PathBuf};

use approx::assert_relative_eq;
use flexwing::deck::{self, DeckError};
use flexwing::model::{ControlKind, Model, Support};
use nalgebra::{Matrix3, Vector3};

const NAME: &str = "aircraft.toml";

fn aircraft_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/patil-aircraft.toml")
}

fn sets(overrides: &[&str]) -> Vec<String> {
    overrides.iter().map(|s| s.to_string()).collect()
}

/// The shipped aircraft, read from its file with overrides, and its model.
fn aircraft_with(overrides: &[&str]) -> Result<Model, DeckError> {
    deck::read_file(&aircraft_path(), &sets(overrides))?.to_model()
}

fn aircraft() -> Model {
    aircraft_with(&[]).unwrap_or_else(|e| panic!("{e}"))
}

/// A variant of the aircraft deck text (in memory, file name `NAME`), checked in full.
fn text_variant(text: &str, overrides: &[&str]) -> Result<Model, DeckError> {
    deck::read_str(text, NAME, &sets(overrides))?.to_model()
}

/// The aircraft text with `from` replaced by `to` (once; `from` must be there).
fn edited(from: &str, to: &str) -> String {
    assert!(
        deck::PATIL_AIRCRAFT.contains(from),
        "test setup: `{from}` not in the deck"
    );
    deck::PATIL_AIRCRAFT.replacen(from, to, 1)
}

/// The error of a variant that must fail, checking its field and a phrase of its message.
fn expect_error<T>(result: Result<T, DeckError>, field: &str, phrase: &str) -> DeckError {
    let err = match result {
        Ok(_) => panic!("deck should have been rejected (expected {field}: ...{phrase}...)"),
        Err(e) => e,
    };
    assert_eq!(err.field, field, "wrong field in: {err}");
    assert!(
        err.message.contains(phrase),
        "message lacks `{phrase}`: {err}"
    );
    err
}

fn node(model: &Model, name: &str) -> usize {
    model
        .node_by_name(name)
        .unwrap_or_else(|| panic!("no node {name}"))
}

/// Total mass and mass centre (a-components) from the element mass matrices times lengths and
/// the lumped masses.
fn mass_and_centre(model: &Model) -> (f64, Vector3<f64>) {
    let mut mass = 0.0;
    let mut moment = Vector3::zeros();
    for el in &model.elements {
        let m = &el.section.mass;
        let mu = m[(0, 0)];
        // Lower-left block of the mass matrix = mu * eta~ (section.rs, rigid_body_mass).
        let eta_b = Vector3::new(m[(5, 1)], m[(3, 2)], m[(4, 0)]) / mu;
        mass += mu * el.length;
        moment += mu * el.length * (el.midpoint + el.c_ab * eta_b);
    }
    for lm in &model.lumped_masses {
        mass += lm.mass;
        moment += lm.mass * (model.nodes[lm.node].position + lm.offset);
    }
    (mass, moment / mass)
}

// ---------------------------------------------------------------------------------------------
// The shipped deck

#[test]
fn the_shipped_text_is_the_file() {
    let text = std::fs::read_to_string(aircraft_path()).unwrap();
    assert_eq!(text, deck::PATIL_AIRCRAFT);
    let deck = deck::parse_str(deck::PATIL_AIRCRAFT, deck::PATIL_AIRCRAFT_NAME, &[])
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(deck.file_name(), "models/patil-aircraft.toml");
    // load_file checks as parse_str does.
    deck::load_file(&aircraft_path(), &[]).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn mesh_joints_and_supports() {
    let model = aircraft();
    // boom 4 + htail 4 + wings 8 + 8 + vtail 2 elements; shared root and boom end.
    assert_eq!(model.elements.len(), 26);
    assert_eq!(model.nodes.len(), 27);
    let names: Vec<&str> = model.members.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["boom", "htail", "left_wing", "right_wing", "vtail"]);

    let member = |name: &str| model.member_by_name(name).unwrap();
    let root = node(&model, "root");
    assert_eq!(member("left_wing").nodes.last(), Some(&root));
    assert_eq!(member("right_wing").nodes.first(), Some(&root));
    assert_eq!(member("boom").nodes.first(), Some(&root));
    let boom_end = node(&model, "boom_end");
    assert_eq!(member("boom").nodes.last(), Some(&boom_end));
    assert_eq!(member("htail").nodes[2], boom_end);
    assert_eq!(member("htail").nodes.len(), 5);
    assert_eq!(member("vtail").nodes.first(), Some(&boom_end));
    let conn = model.node_connectivity();
    assert_eq!(conn[root].0.len() + conn[root].1.len(), 3);
    assert_eq!(conn[boom_end].0.len() + conn[boom_end].1.len(), 4);
    assert_relative_eq!(
        model.nodes[boom_end].position,
        Vector3::new(0.0, -10.0, 0.0)
    );

    assert!(model.nodes.iter().all(|n| n.support == Support::Free));
    assert!(model.is_free_flying());

    // Frames (theory §4.1): wings and horizontal tail (a1, a2, a3), boom (-a2, a1, a3),
    // vertical tail (a3, a2, -a1): its lift direction b3 is -a1.
    for name in ["left_wing", "right_wing", "htail"] {
        for e in member(name).elements.clone() {
            assert_relative_eq!(model.elements[e].c_ab, Matrix3::identity(), epsilon = 1e-15);
        }
    }
    let boom_frame = Matrix3::from_columns(&[-Vector3::y(), Vector3::x(), Vector3::z()]);
    for e in member("boom").elements.clone() {
        assert_relative_eq!(model.elements[e].c_ab, boom_frame, epsilon = 1e-15);
        assert!(model.elements[e].aero.is_none());
    }
    for e in member("vtail").elements.clone() {
        let c = model.elements[e].c_ab;
        assert_relative_eq!(c.column(0).into_owned(), Vector3::z(), epsilon = 1e-15);
        assert_relative_eq!(c.column(1).into_owned(), Vector3::y(), epsilon = 1e-15);
        assert_relative_eq!(c.column(2).into_owned(), -Vector3::x(), epsilon = 1e-15);
    }
}

#[test]
fn sections_airfoils_and_flight() {
    let model = aircraft();
    let member = |name: &str| model.member_by_name(name).unwrap();
    // Wing: the cantilever deck's section.
    for e in member("left_wing")
        .elements
        .clone()
        .chain(member("right_wing").elements.clone())
    {
        let el = &model.elements[e];
        let s = &el.section.compliance;
        assert_relative_eq!(s[(3, 3)], 1e-4);
        assert_relative_eq!(s[(4, 4)], 5e-5);
        assert_relative_eq!(s[(5, 5)], 2.5e-7);
        assert_eq!(s[(0, 0)], 0.0);
        assert_relative_eq!(el.length, 2.0, epsilon = 1e-12);
        let a = el.aero.as_ref().expect("the wing lifts");
        assert_eq!((a.chord, a.reference_axis, a.cd0), (1.0, 0.5, 0.01));
        assert_eq!(a.inflow_states, 6);
        assert!(a.flap.is_none());
    }
    // Boom and tails: rigid in every direction.
    for name in ["boom", "htail", "vtail"] {
        for e in member(name).elements.clone() {
            let el = &model.elements[e];
            assert!(el.section.compliance.iter().all(|&x| x == 0.0), "{name}");
            assert_relative_eq!(el.section.mass[(0, 0)], 0.08);
            assert_relative_eq!(el.section.mass[(3, 3)], 0.01);
        }
    }
    for name in ["htail", "vtail"] {
        for e in member(name).elements.clone() {
            let a = model.elements[e].aero.as_ref().expect("the tails lift");
            assert_eq!((a.chord, a.reference_axis, a.cd0), (0.5, 0.5, 0.01));
            assert_relative_eq!(a.lift_slope, 2.0 * std::f64::consts::PI);
            assert_eq!(a.inflow_states, 6);
        }
    }
    assert_eq!(model.lumped_masses.len(), 1);
    assert_eq!(model.lumped_masses[0].node, node(&model, "root"));
    assert_eq!(model.lumped_masses[0].mass, 50.0);
    assert_eq!(
        model.lumped_masses[0].inertia,
        Matrix3::from_diagonal_element(200.0)
    );
    assert_relative_eq!(model.gravity, Vector3::new(0.0, 0.0, -9.7454));
    assert_eq!(model.air_density, 0.0889);
    assert_eq!(model.frame.velocity, Vector3::new(0.0, 25.0, 0.0));
    assert_eq!(model.frame.angular_velocity, Vector3::zeros());
    assert!(model.point_loads.is_empty() && model.distributed_loads.is_empty());
}

#[test]
fn mass_and_centre_of_gravity() {
    // wing 2 x 16 x 0.75 = 24, payload 50, boom 0.8, horizontal tail 0.4, vertical tail 0.2.
    let (mass, cg) = mass_and_centre(&aircraft());
    assert_relative_eq!(mass, 75.4, max_relative = 1e-14);
    // 0.1326 m aft of the wing (theory §10.2 quotes 0.133 m); the fin lifts it 0.25/75.4 m.
    assert_relative_eq!(cg.y, -10.0 / 75.4, max_relative = 1e-13);
    assert_relative_eq!(cg.y, -0.1326, epsilon = 1e-4);
    assert_relative_eq!(cg.x, 0.0, epsilon = 1e-14);
    assert_relative_eq!(cg.z, 0.2 * 1.25 / 75.4, max_relative = 1e-13);
}

#[test]
fn controls_and_trim() {
    let model = aircraft();
    let names: Vec<&str> = model.controls.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["elevator", "side_force", "thrust"], "name order");
    let root = node(&model, "root");
    assert_eq!(model.controls[0].kind, ControlKind::Flap);
    assert_eq!(model.controls[0].unit(), "rad");
    assert_eq!(
        model.controls[1].kind,
        ControlKind::Force {
            node: root,
            direction: Vector3::x(),
            follower: false
        }
    );
    assert_eq!(
        model.controls[2].kind,
        ControlKind::Force {
            node: root,
            direction: Vector3::y(),
            follower: true
        }
    );
    assert_eq!(model.controls[2].unit(), "N");

    let elevator = model.control_by_name("elevator").unwrap();
    let htail = model.member_by_name("htail").unwrap().elements.clone();
    for (e, el) in model.elements.iter().enumerate() {
        let flap = el.aero.as_ref().and_then(|a| a.flap.as_ref());
        if htail.contains(&e) {
            let flap = flap.expect("every horizontal-tail element has the elevator");
            assert_eq!(flap.control, elevator);
            assert_eq!(
                (flap.cl_delta, flap.cm_delta, flap.cd_delta),
                (2.5, -0.35, 0.15)
            );
        } else {
            assert!(flap.is_none(), "element {e} has a flap");
        }
    }

    let trim = model.trim.as_ref().expect("trimmed");
    assert_eq!(trim.reference_node, root);
    let ids = |names: &[&str]| -> Vec<usize> {
        names
            .iter()
            .map(|n| model.control_by_name(n).unwrap())
            .collect()
    };
    assert_eq!(trim.controls, ids(&["thrust", "elevator", "side_force"]));
    assert_eq!(trim.controls, vec![2, 0, 1]);
}

// ---------------------------------------------------------------------------------------------
// Variants from the command line

#[test]
fn stiffness_factor_scales_every_flexibility() {
    let base = aircraft();
    for factor in [5.0, 1e4] {
        let set = format!("structure.stiffness_factor={factor}");
        let model = aircraft_with(&[&set]).unwrap_or_else(|e| panic!("{e}"));
        for (a, b) in model.elements.iter().zip(&base.elements) {
            assert_relative_eq!(
                a.section.compliance,
                b.section.compliance / factor,
                max_relative = 1e-15
            );
            assert_eq!(a.section.mass, b.section.mass);
        }
        let wing = model.member_by_name("right_wing").unwrap().elements.start;
        assert_relative_eq!(
            model.elements[wing].section.compliance[(4, 4)],
            5e-5 / factor
        );
        assert_eq!(model.elements[wing].section.compliance[(0, 0)], 0.0);
    }
    // The section summaries report the flexibility the solver uses.
    let deck = deck::read_file(&aircraft_path(), &sets(&["structure.stiffness_factor=5"])).unwrap();
    assert_eq!(deck.stiffness_factor(), 5.0);
    let summaries = deck.section_summaries().unwrap();
    let wing = summaries.iter().find(|s| s.member == "left_wing").unwrap();
    assert_relative_eq!(wing.compliance[3][3], 1e-4 / 5.0);
    let boom = summaries.iter().find(|s| s.member == "boom").unwrap();
    match &boom.stiffness {
        deck::SectionStiffness::Shorthand { gj, ei2, ea, .. } => {
            assert_eq!((*gj, *ei2, *ea), (None, None, None), "rigid");
        }
        other => panic!("{other:?}"),
    }
    // In code.
    let mut deck = deck::read_file(&aircraft_path(), &[]).unwrap();
    deck.set_stiffness_factor(0.5);
    let m = deck.to_model().unwrap();
    assert_relative_eq!(m.elements[wing_index(&m)].section.compliance[(3, 3)], 2e-4);
}

fn wing_index(model: &Model) -> usize {
    model.member_by_name("left_wing").unwrap().elements.start
}

#[test]
fn stiffness_factor_must_be_positive_and_finite() {
    for bad in ["0", "-1", "nan", "inf"] {
        let set = format!("structure.stiffness_factor={bad}");
        expect_error(
            aircraft_with(&[&set]),
            "structure.stiffness_factor",
            "must be positive",
        );
    }
    expect_error(
        aircraft_with(&["structure.stiffness_factor=1e20"]),
        "structure.stiffness_factor",
        "outside the accepted range",
    );
    expect_error(
        aircraft_with(&["structure.stiffness_factor=rigid"]),
        "structure.stiffness_factor",
        "invalid type",
    );
    expect_error(
        aircraft_with(&["structure.stiffnes_factor=2"]),
        "structure.stiffnes_factor",
        "unknown field",
    );
    // A deck without [structure] gets one from --set.
    let model = text_variant(
        &edited("[structure]\nstiffness_factor = 1.0", ""),
        &["structure.stiffness_factor=2"],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_relative_eq!(
        model.elements[wing_index(&model)].section.compliance[(3, 3)],
        0.5e-4
    );
}

#[test]
fn airloads_switched_off_per_member() {
    // The tails without airloads: the elevator then acts on nothing, so it cannot trim.
    let off = ["htail.aero.enabled=false", "vtail.aero.enabled=false"];
    expect_error(
        aircraft_with(&off),
        "trim.controls[1]",
        "acts on no lifting element",
    );
    // Clamped, untrimmed: the flap is inert, the control stays.
    let clamped = [
        off[0],
        off[1],
        "supports.root=clamped",
        "trim.enabled=false",
    ];
    let model = aircraft_with(&clamped).unwrap_or_else(|e| panic!("{e}"));
    for name in ["htail", "vtail"] {
        let m = model.member_by_name(name).unwrap();
        assert!(m.elements.clone().all(|e| model.elements[e].aero.is_none()));
    }
    assert!(model
        .elements
        .iter()
        .all(|e| e.aero.as_ref().is_none_or(|a| a.flap.is_none())));
    assert_eq!(model.controls.len(), 3);
    assert!(model.trim.is_none());
    let deck = deck::read_file(&aircraft_path(), &sets(&clamped)).unwrap();
    // The size estimate counts the inflow states of the lifting members only (16 wing elements).
    assert_eq!(deck.size().inflow_states, 16 * 6);
    assert!(deck.member_aero("htail").is_some_and(|a| !a.enabled));
    // All airloads off: no airspeed required.
    let all_off = [
        "left_wing.aero.enabled=false",
        "right_wing.aero.enabled=false",
        "htail.aero.enabled=false",
        "vtail.aero.enabled=false",
        "supports.root=clamped",
        "trim.enabled=false",
    ];
    let deck = deck::read_file(&aircraft_path(), &sets(&all_off)).unwrap();
    let model = deck.to_model().unwrap_or_else(|e| panic!("{e}"));
    assert!(!model.has_aerodynamics());
    assert_eq!(deck.require_airspeed().unwrap(), None);
    expect_error(
        aircraft_with(&["htail.aero.enabled=maybe"]),
        "members.htail.aero.enabled",
        "invalid type",
    );
}

#[test]
fn clamped_variant_and_pitch() {
    let clamped = ["supports.root=clamped", "trim.enabled=false"];
    let model = aircraft_with(&clamped).unwrap_or_else(|e| panic!("{e}"));
    assert!(!model.is_free_flying() && model.trim.is_none());
    assert_eq!(model.controls.len(), 3);
    // A clamped model may be pitched; the force directions pitch with the structure.
    let model = aircraft_with(&[clamped[0], clamped[1], "flight.root_aoa_deg=5"]).unwrap();
    let a = 5f64.to_radians();
    let thrust = model.control_by_name("thrust").unwrap();
    match model.controls[thrust].kind {
        ControlKind::Force { direction, .. } => {
            assert_relative_eq!(
                direction,
                Vector3::new(0.0, a.cos(), a.sin()),
                epsilon = 1e-15
            );
        }
        ControlKind::Flap => panic!("thrust is a force"),
    }
    // A trim on a clamped model is refused.
    let err = expect_error(
        aircraft_with(&["supports.root=clamped"]),
        "trim",
        "no rigid-body motion to trim",
    );
    assert!(err.message.contains("trim.enabled = false"), "{err}");
    // An untrimmed free model is refused as any structure without a support, naming the trim.
    let err = expect_error(
        aircraft_with(&["trim.enabled=false"]),
        "members.boom",
        "no boundary condition",
    );
    assert!(err.message.contains("set trim.enabled = true"), "{err}");
    let start = deck::PATIL_AIRCRAFT.find("\n[trim]\n").unwrap();
    let end = deck::PATIL_AIRCRAFT.find("\n[structure]\n").unwrap();
    let no_trim = format!(
        "{}{}",
        &deck::PATIL_AIRCRAFT[..start],
        &deck::PATIL_AIRCRAFT[end..]
    );
    let err = expect_error(
        text_variant(&no_trim, &[]),
        "members.boom",
        "no boundary condition",
    );
    assert!(err.message.contains("add a [trim] table"), "{err}");
}

#[test]
fn flight_path_angle_sets_the_frame_velocity() {
    let model = aircraft_with(&["flight.flight_path_deg=3"]).unwrap_or_else(|e| panic!("{e}"));
    let g = 3f64.to_radians();
    assert_relative_eq!(
        model.frame.velocity,
        25.0 * Vector3::new(0.0, g.cos(), g.sin()),
        epsilon = 1e-14
    );
    // The structure is not pitched by it.
    assert_eq!(model.nodes, aircraft().nodes);
    for bad in ["90", "-95", "nan"] {
        let set = format!("flight.flight_path_deg={bad}");
        expect_error(
            aircraft_with(&[&set]),
            "flight.flight_path_deg",
            "between -90 and 90",
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Bad input: each names its field

#[test]
fn flap_members_must_be_lifting_members_with_one_flap() {
    expect_error(
        aircraft_with(&["controls.elevator.members=[\"nosuch\"]"]),
        "controls.elevator.members[0]",
        "unknown member `nosuch`",
    );
    expect_error(
        aircraft_with(&["controls.elevator.members=[\"htail\", \"boom\"]"]),
        "controls.elevator.members[1]",
        "no [members.boom.aero] table",
    );
    expect_error(
        aircraft_with(&["controls.elevator.members=[\"htail\", \"htail\"]"]),
        "controls.elevator.members[1]",
        "listed twice",
    );
    expect_error(
        aircraft_with(&["controls.elevator.members=[]"]),
        "controls.elevator.members",
        "at least one member",
    );
    // A second flap on the horizontal tail (controls are read in name order: aileron first).
    let text = format!(
        "{}\n[controls.aileron]\nkind = \"flap\"\nmembers = [\"right_wing\", \"htail\"]\n\
         cl_delta = 2.5\ncm_delta = -0.35\ncd_delta = 0.15\n",
        deck::PATIL_AIRCRAFT
    );
    expect_error(
        text_variant(&text, &[]),
        "controls.elevator.members[0]",
        "already carries the flap of control `aileron`",
    );
    // A fourth control is fine as long as the trim names three; its flap reaches its members.
    let text = text.replace("\"right_wing\", \"htail\"", "\"right_wing\"");
    let model = text_variant(&text, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(model.controls[0].name, "aileron");
    let wing = model.member_by_name("right_wing").unwrap();
    let flap = model.elements[wing.elements.start]
        .aero
        .as_ref()
        .and_then(|a| a.flap.as_ref())
        .unwrap();
    assert_eq!(flap.control, 0);
}

#[test]
fn flap_coefficients() {
    expect_error(
        text_variant(&edited("cl_delta = 2.5", ""), &[]),
        "controls.elevator.cl_delta",
        "required field is missing",
    );
    expect_error(
        text_variant(&edited("cd_delta = 0.15", ""), &[]),
        "controls.elevator.cd_delta",
        "required field is missing",
    );
    expect_error(
        aircraft_with(&["controls.elevator.cd_delta=-0.1"]),
        "controls.elevator.cd_delta",
        "zero or positive",
    );
    expect_error(
        aircraft_with(&["controls.elevator.cm_delta=nan"]),
        "controls.elevator.cm_delta",
        "finite",
    );
    expect_error(
        aircraft_with(&["controls.elevator.cl_delta=1e5"]),
        "controls.elevator.cl_delta",
        "beyond the limit",
    );
    expect_error(
        aircraft_with(&["controls.elevator.point=root"]),
        "controls.elevator.point",
        "not used by a `kind = \"flap\"` control",
    );
}

#[test]
fn force_controls() {
    expect_error(
        aircraft_with(&["controls.thrust.direction=[0, 0, 0]"]),
        "controls.thrust.direction",
        "nonzero",
    );
    expect_error(
        aircraft_with(&["controls.thrust.point=nowhere"]),
        "controls.thrust.point",
        "unknown point `nowhere`",
    );
    expect_error(
        text_variant(&edited("point = \"root\"            # thrust", "#"), &[]),
        "controls.thrust.point",
        "required field is missing",
    );
    expect_error(
        aircraft_with(&["controls.thrust.cl_delta=1"]),
        "controls.thrust.cl_delta",
        "not used by a `kind = \"force\"` control",
    );
    expect_error(
        aircraft_with(&["controls.thrust.kind=rocket"]),
        "controls.thrust.kind",
        "unknown variant",
    );
    expect_error(
        aircraft_with(&["controls.thrust.colour=red"]),
        "controls.thrust.colour",
        "unknown field",
    );
    // Directions are normalised.
    let model = aircraft_with(&["controls.thrust.direction=[0, 3, 0]"]).unwrap();
    let thrust = model.control_by_name("thrust").unwrap();
    assert!(matches!(
        model.controls[thrust].kind,
        ControlKind::Force { direction, .. } if direction == Vector3::y()
    ));
}

#[test]
fn trim_controls_and_reference() {
    let err = expect_error(
        aircraft_with(&["trim.controls=[\"thrust\", \"elevator\", \"side_force\", \"thrust\"]"]),
        "trim.controls",
        "a trim with more unknowns than conditions",
    );
    assert!(err.message.contains("exactly 3"), "{err}");
    expect_error(
        aircraft_with(&["trim.controls=[\"thrust\", \"elevator\"]"]),
        "trim.controls",
        "a trim with fewer unknowns than conditions",
    );
    expect_error(
        aircraft_with(&["trim.controls=[\"thrust\", \"elevator\", \"rudder\"]"]),
        "trim.controls[2]",
        "unknown control `rudder`",
    );
    expect_error(
        aircraft_with(&["trim.controls=[\"thrust\", \"thrust\", \"elevator\"]"]),
        "trim.controls[1]",
        "listed twice",
    );
    expect_error(
        aircraft_with(&["trim.reference=nose"]),
        "trim.reference",
        "unknown point `nose`",
    );
    expect_error(
        text_variant(&edited("reference = \"root\"", ""), &[]),
        "trim.reference",
        "required field is missing",
    );
    // The order of trim.controls is kept.
    let model =
        aircraft_with(&["trim.controls=[\"side_force\", \"thrust\", \"elevator\"]"]).unwrap();
    assert_eq!(model.trim.unwrap().controls, vec![1, 2, 0]);
}

#[test]
fn a_free_aircraft_needs_its_flight_condition() {
    let start = deck::PATIL_AIRCRAFT.find("\n[flight]\n").unwrap();
    let no_flight = &deck::PATIL_AIRCRAFT[..start];
    expect_error(
        text_variant(no_flight, &[]),
        "flight",
        "a free aircraft without flight condition",
    );
    expect_error(
        text_variant(&edited("speed = 25.0", ""), &[]),
        "flight.speed",
        "required",
    );
    expect_error(aircraft_with(&["flight.speed=0"]), "flight.speed", "below");
    let err = expect_error(
        aircraft_with(&["flight.root_aoa_deg=2"]),
        "flight.root_aoa_deg",
        "must be 0 for a trimmed",
    );
    assert!(err.message.contains("the trim finds the attitude"), "{err}");
    aircraft_with(&["flight.root_aoa_deg=0"]).unwrap_or_else(|e| panic!("{e}"));
    expect_error(
        aircraft_with(&["frame.angular_velocity=[0, 0, 0.1]"]),
        "frame.angular_velocity",
        "must be zero for a trimmed",
    );
    expect_error(
        aircraft_with(&["frame.velocity=[0, 25, 0]"]),
        "flight.speed",
        "not both",
    );
}

#[test]
fn a_free_aircraft_is_one_structure() {
    let text = edited(
        "[points]\n",
        "[points]\nkite_a = [0.0, 50.0, 0.0]\nkite_b = [1.0, 50.0, 0.0]\n",
    ) + "\n[members.kite]\npoints = [\"kite_a\", \"kite_b\"]\nelements = 1\nb2 = [0.0, 1.0, 0.0]\n\
         [members.kite.section]\nGJ = 1.0\nEI2 = 1.0\nEI3 = 1.0\nmu = 1.0\ni11 = 0.1\ni22 = 0.05\n\
         i33 = 0.05\n";
    let err = expect_error(text_variant(&text, &[]), "members.kite", "not connected");
    assert!(err.message.contains("one connected structure"), "{err}");
}

#[test]
fn rigid_torsion_and_bending_in_the_shorthand() {
    let model = aircraft_with(&["left_wing.section.GJ=rigid"]).unwrap_or_else(|e| panic!("{e}"));
    let s = &model.elements[wing_index(&model)].section.compliance;
    assert_eq!(s[(3, 3)], 0.0);
    assert_relative_eq!(s[(4, 4)], 5e-5);
    expect_error(
        aircraft_with(&["left_wing.section.GJ=rigid", "left_wing.section.psi=0.1"]),
        "members.left_wing.section.psi",
        "couples torsion and edgewise bending",
    );
    expect_error(
        aircraft_with(&["left_wing.section.EI2=stiff"]),
        "members.left_wing.section.EI2",
        "\"rigid\"",
    );
    expect_error(
        aircraft_with(&["left_wing.section.EI3=-1"]),
        "members.left_wing.section.EI3",
        "must be positive",
    );
    expect_error(
        text_variant(&edited("GJ = \"rigid\"", ""), &[]),
        "members.boom.section.GJ",
        "required field is missing",
    );
}
