//! Deck parsing, overrides, validation and meshing (`flexwing::deck`).

use std::f64::consts::PI;

use approx::assert_relative_eq;
use flexwing::deck::{self, DeckError};
use flexwing::model::{Model, Support};
use nalgebra::{Matrix3, Vector3};

/// A small valid cantilever; tests edit it with overrides or text replacement.
const BASE: &str = r#"
title = "test cantilever"
[points]
root = [0.0, 0.0, 0.0]
tip = [4.0, 0.0, 0.0]
[supports]
root = "clamped"
[members.beam]
points = ["root", "tip"]
elements = 4
b2 = [0.0, 1.0, 0.0]
[members.beam.section]
GJ = 1.0e4
EI2 = 2.0e4
EI3 = 4.0e6
mu = 0.75
i11 = 0.1
i22 = 5.0e-4
i33 = 0.0995
[[point_loads]]
point = "tip"
force = [0.0, 0.0, 10.0]
"#;

fn parse(text: &str) -> Result<deck::Deck, DeckError> {
    deck::parse_str(text, "test.toml", &[])
}

fn parse_with(text: &str, sets: &[&str]) -> Result<deck::Deck, DeckError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    deck::parse_str(text, "test.toml", &sets)
}

/// The error of a deck that must fail, checking its field and a phrase of its message.
fn expect_error(result: Result<deck::Deck, DeckError>, field: &str, phrase: &str) -> DeckError {
    let err = match result {
        Ok(_) => panic!("deck should have been rejected (expected {field}: ...{phrase}...)"),
        Err(e) => e,
    };
    assert_eq!(err.field, field, "wrong field in: {err}");
    assert!(
        err.message.contains(phrase),
        "message lacks `{phrase}`: {err}"
    );
    assert_eq!(err.file, "test.toml");
    err
}

fn replaced(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "test setup: `{from}` not in BASE");
    BASE.replacen(from, to, 1)
}

// ---------------------------------------------------------------------------------------------
// The shipped Patil wing

#[test]
fn patil_wing_meshes_into_eight_elements() {
    let deck = deck::parse_str(deck::PATIL_WING, deck::PATIL_WING_NAME, &[]).expect("valid deck");
    assert_eq!(deck.file_name(), "models/patil-wing.toml");
    let model = deck.to_model().expect("meshes");
    assert_eq!(model.elements.len(), 8);
    assert_eq!(model.nodes.len(), 9);
    assert_eq!(model.members.len(), 1);
    let root = model.node_by_name("root").expect("root node");
    let tip = model.node_by_name("tip").expect("tip node");
    assert_eq!(model.nodes[root].support, Support::Clamped);
    assert_eq!(model.nodes[tip].support, Support::Free);
    assert_eq!(
        model
            .nodes
            .iter()
            .filter(|n| n.support == Support::Clamped)
            .count(),
        1
    );

    let wing = model.member_by_name("wing").expect("wing");
    assert_eq!(wing.elements, 0..8);
    assert_eq!(wing.nodes.len(), 9);
    assert_eq!(wing.nodes.first(), Some(&root));
    assert_eq!(wing.nodes.last(), Some(&tip));
    for (e, el) in model.elements.iter().enumerate() {
        assert_relative_eq!(el.length, 2.0, epsilon = 1e-12);
        assert_eq!(el.nodes, [wing.nodes[e], wing.nodes[e + 1]]);
        assert_relative_eq!(
            el.midpoint,
            Vector3::new(2.0 * e as f64 + 1.0, 0.0, 0.0),
            epsilon = 1e-12
        );
        assert_relative_eq!(el.c_ab, Matrix3::identity(), epsilon = 1e-15);
        assert_eq!(el.member, 0);
    }
    assert_relative_eq!(model.nodes[tip].position, Vector3::new(16.0, 0.0, 0.0));

    // Section: rigid EA/GA, S44 = 1/GJ, S55 = 1/EI2, S66 = 1/EI3; mass diag(mu, mu, mu, i11, i22, i33).
    let s = &model.elements[0].section;
    assert_eq!(s.compliance[(0, 0)], 0.0);
    assert_eq!(s.compliance[(1, 1)], 0.0);
    assert_relative_eq!(s.compliance[(3, 3)], 1e-4);
    assert_relative_eq!(s.compliance[(4, 4)], 5e-5);
    assert_relative_eq!(s.compliance[(5, 5)], 2.5e-7);
    assert_eq!(s.compliance[(3, 5)], 0.0);
    assert_relative_eq!(s.mass[(0, 0)], 0.75);
    assert_relative_eq!(s.mass[(3, 3)], 0.1);
    assert_relative_eq!(s.mass[(4, 4)], 5e-4);
    assert_relative_eq!(s.mass[(5, 5)], 0.0995);

    assert_eq!(model.gravity, Vector3::zeros());
    assert!(model.point_loads.is_empty() && model.lumped_masses.is_empty());

    let aero = deck.member_aero("wing").expect("aero table");
    assert_eq!(aero.chord, 1.0);
    assert_eq!(aero.reference_axis, 0.5);
    assert_eq!(aero.aerodynamic_centre, 0.25);
    assert_relative_eq!(aero.lift_slope, 2.0 * PI);
    assert_eq!((aero.cd0, aero.cm0, aero.inflow_states), (0.0, 0.0, 6));
    let flight = deck.flight().expect("flight table");
    assert_eq!(flight.altitude, Some(20000.0));
    assert_eq!(flight.density, Some(0.0889));
    assert_eq!(flight.speed, Some(25.0));
    assert_eq!(flight.root_aoa_deg, 0.0);
    let gravity = deck.gravity.expect("gravity table");
    assert!(!gravity.enabled);
    assert_eq!(gravity.g, 9.7454);
    assert_eq!(deck.solver(), deck::SolverSettings::default());
}

#[test]
fn overrides_change_the_patil_wing() {
    let sets: Vec<String> = [
        "wing.elements=32",
        "gravity.enabled=true",
        "members.wing.section.EA=1e9",
        "wing.section.psi=0.2",
        "point_loads[0].point=tip",
        "point_loads[0].force=[0, 0, 5]",
        "solver.tolerance=1e-8",
        "solver.load_steps=4",
        "flight.speed=30",
        "wing.aero.inflow_states=4",
        "title=\"overridden\"",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let deck = deck::parse_str(deck::PATIL_WING, deck::PATIL_WING_NAME, &sets).expect("valid");
    let model = deck.to_model().expect("meshes");
    assert_eq!(model.title, "overridden");
    assert_eq!(model.elements.len(), 32);
    assert_eq!(model.nodes.len(), 33);
    assert!(model
        .elements
        .iter()
        .all(|e| (e.length - 0.5).abs() < 1e-12));
    assert_relative_eq!(model.gravity, Vector3::new(0.0, 0.0, -9.7454));
    let s = &model.elements[0].section;
    assert_relative_eq!(s.compliance[(0, 0)], 1e-9);
    assert_relative_eq!(s.compliance[(3, 5)], 0.2 / (1e4f64 * 4e6).sqrt());
    assert_eq!(model.point_loads.len(), 1);
    assert_eq!(
        model.point_loads[0].node,
        model.node_by_name("tip").unwrap()
    );
    assert_eq!(model.point_loads[0].force, Vector3::new(0.0, 0.0, 5.0));
    assert!(!model.point_loads[0].follower);
    let solver = deck.solver();
    assert_eq!((solver.tolerance, solver.load_steps), (1e-8, 4));
    assert_eq!((solver.max_iterations, solver.max_step_halvings), (50, 12));
    assert_eq!(deck.flight().and_then(|f| f.speed), Some(30.0));
    assert_eq!(deck.member_aero("wing").map(|a| a.inflow_states), Some(4));
}

#[test]
fn override_values_as_bare_strings_and_arrays() {
    let deck = parse_with(
        BASE,
        &[
            "beam.section.EA=rigid",
            "points.tip[0]=8",
            "beam.section.GA2=\"rigid\"",
        ],
    )
    .expect("valid");
    let model = deck.to_model().unwrap();
    assert_eq!(model.elements[0].section.compliance[(0, 0)], 0.0);
    assert_relative_eq!(model.elements[0].length, 2.0);
}

// ---------------------------------------------------------------------------------------------
// Meshing

#[test]
fn base_deck_model() {
    let model = parse(BASE).unwrap().to_model().unwrap();
    assert_eq!(model.title, "test cantilever");
    assert_eq!(model.elements.len(), 4);
    assert_eq!(model.point_loads.len(), 1);
    assert_eq!(
        model.point_loads[0].node,
        model.node_by_name("tip").unwrap()
    );
    assert_eq!(model.nodes.iter().filter(|n| n.name.is_some()).count(), 2);
    assert_eq!(model.frame, Default::default());
    let conn = model.node_connectivity();
    assert_eq!(conn[model.node_by_name("root").unwrap()], (vec![0], vec![]));
}

#[test]
fn straight_member_matches_the_hand_built_cantilever() {
    let deck = parse_with(BASE, &["title=\"cantilever\"", "point_loads=[]"]).unwrap();
    let model = deck.to_model().unwrap();
    let section = model.elements[0].section.clone();
    let reference = Model::cantilever(
        Vector3::zeros(),
        Vector3::new(4.0, 0.0, 0.0),
        Vector3::y(),
        4,
        section,
    );
    assert_eq!(model.title, reference.title);
    assert_eq!(model.members, reference.members);
    assert_eq!(model.nodes.len(), reference.nodes.len());
    for (a, b) in model.nodes.iter().zip(&reference.nodes) {
        assert_eq!((&a.name, a.support), (&b.name, b.support));
        assert_relative_eq!(a.position, b.position, epsilon = 1e-14);
    }
    assert_eq!(model.elements.len(), reference.elements.len());
    for (a, b) in model.elements.iter().zip(&reference.elements) {
        assert_eq!((a.nodes, a.member), (b.nodes, b.member));
        assert_eq!(a.section, b.section);
        assert_relative_eq!(a.length, b.length, epsilon = 1e-14);
        assert_relative_eq!(a.midpoint, b.midpoint, epsilon = 1e-14);
        assert_relative_eq!(a.c_ab, b.c_ab, epsilon = 1e-14);
    }
    assert_eq!(model.point_loads, reference.point_loads);
    assert_eq!(
        (model.gravity, model.frame),
        (reference.gravity, reference.frame)
    );
}

#[test]
fn polyline_segments_share_elements_by_length() {
    let text = replaced(
        "tip = [4.0, 0.0, 0.0]",
        "kink = [3.0, 0.0, 0.0]\ntip = [3.0, 1.0, 0.0]",
    )
    .replace(
        "points = [\"root\", \"tip\"]",
        "points = [\"root\", \"kink\", \"tip\"]",
    )
    .replace("elements = 4", "elements = 8")
    .replace("b2 = [0.0, 1.0, 0.0]", "b2 = [-1.0, 1.0, 0.0]");
    let model = parse(&text).unwrap().to_model().unwrap();
    assert_eq!(model.elements.len(), 8);
    assert_eq!(model.nodes.len(), 9);
    let kink = model.node_by_name("kink").unwrap();
    assert_eq!(model.members[0].nodes[6], kink);
    for el in &model.elements[..6] {
        assert_relative_eq!(el.length, 0.5, epsilon = 1e-12);
        // b1 = a1, b2 = a2 (the reference projected), b3 = a3
        assert_relative_eq!(el.c_ab, Matrix3::identity(), epsilon = 1e-12);
    }
    for el in &model.elements[6..] {
        assert_relative_eq!(el.length, 0.5, epsilon = 1e-12);
        // b1 = a2, b2 = -a1, b3 = a3
        let expected = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        assert_relative_eq!(el.c_ab, expected, epsilon = 1e-12);
    }
    assert_relative_eq!(
        model.elements[7].midpoint,
        Vector3::new(3.0, 0.75, 0.0),
        epsilon = 1e-12
    );
}

#[test]
fn joints_share_nodes_between_members() {
    let text = replaced(
        "tip = [4.0, 0.0, 0.0]",
        "tip = [4.0, 0.0, 0.0]\nfin = [4.0, 0.0, 2.0]",
    ) + r#"
[members.fin]
points = ["tip", "fin"]
elements = 2
b2 = [0.0, 1.0, 0.0]
[members.fin.section]
GJ = 1.0
EI2 = 1.0
EI3 = 1.0
mu = 1.0
i11 = 1.0
i22 = 0.5
i33 = 0.5
"#;
    let model = parse(&text).unwrap().to_model().unwrap();
    // Members in name order: beam (4 elements), fin (2 elements).
    assert_eq!(model.members[0].name, "beam");
    assert_eq!(model.members[1].name, "fin");
    assert_eq!(model.members[1].elements, 4..6);
    assert_eq!(model.nodes.len(), 5 + 2);
    let tip = model.node_by_name("tip").unwrap();
    assert_eq!(model.members[0].nodes.last(), Some(&tip));
    assert_eq!(model.members[1].nodes.first(), Some(&tip));
    assert_eq!(model.elements[4].member, 1);
    // fin along a3 with b2 = a2: b3 = a3 x a2 = -a1.
    let c = model.elements[4].c_ab;
    assert_relative_eq!(c.column(0).into_owned(), Vector3::z(), epsilon = 1e-12);
    assert_relative_eq!(c.column(2).into_owned(), -Vector3::x(), epsilon = 1e-12);
    let conn = model.node_connectivity();
    assert_eq!(conn[tip], (vec![4], vec![3]));
}

#[test]
fn twisted_member_rotates_its_frames_about_b1() {
    let k1 = 0.1; // rad/m
    let text = replaced(
        "b2 = [0.0, 1.0, 0.0]",
        &format!("b2 = [0.0, 1.0, 0.0]\ncurvature = [{k1}, 0.0, 0.0]"),
    );
    let model = parse(&text).unwrap().to_model().unwrap();
    for (e, el) in model.elements.iter().enumerate() {
        let phi = k1 * (e as f64 + 0.5);
        let expected = Matrix3::new(
            1.0,
            0.0,
            0.0,
            0.0,
            phi.cos(),
            -phi.sin(),
            0.0,
            phi.sin(),
            phi.cos(),
        );
        assert_relative_eq!(el.c_ab, expected, epsilon = 1e-14);
        assert_relative_eq!(el.length, 1.0, epsilon = 1e-14);
    }
}

/// Quarter circle of radius R in the a1-a2 plane, curving toward b2 (k3 = 1/R).
fn quarter_circle(end: &str) -> String {
    let radius = 4.0;
    let length = PI * radius / 2.0;
    replaced("tip = [4.0, 0.0, 0.0]", &format!("tip = {end}")).replace(
        "b2 = [0.0, 1.0, 0.0]",
        &format!(
            "b2 = [0.0, 1.0, 0.0]\ncurvature = [0.0, 0.0, {}]\ntangent = [1.0, 0.0, 0.0]\nlength = {length}",
            1.0 / radius
        ),
    )
}

#[test]
fn curved_member_follows_the_exact_curve() {
    let radius = 4.0;
    let model = parse(&quarter_circle("[4.0, 4.0, 0.0]"))
        .unwrap()
        .to_model()
        .unwrap();
    let centre = Vector3::new(0.0, radius, 0.0);
    assert_eq!(model.nodes.len(), 5);
    for (j, node) in model.nodes.iter().enumerate() {
        let angle = PI / 2.0 * j as f64 / 4.0;
        let expected = Vector3::new(radius * angle.sin(), radius * (1.0 - angle.cos()), 0.0);
        assert_relative_eq!(node.position, expected, epsilon = 1e-12);
        assert_relative_eq!((node.position - centre).norm(), radius, epsilon = 1e-12);
    }
    for (e, el) in model.elements.iter().enumerate() {
        let angle = PI / 2.0 * (e as f64 + 0.5) / 4.0;
        assert_relative_eq!(el.length, PI * radius / 8.0, epsilon = 1e-12);
        let b1 = Vector3::new(angle.cos(), angle.sin(), 0.0);
        let b2 = Vector3::new(-angle.sin(), angle.cos(), 0.0);
        assert_relative_eq!(el.c_ab.column(0).into_owned(), b1, epsilon = 1e-12);
        assert_relative_eq!(el.c_ab.column(1).into_owned(), b2, epsilon = 1e-12);
        assert_relative_eq!(
            el.c_ab.column(2).into_owned(),
            Vector3::z(),
            epsilon = 1e-12
        );
        // The chord of a circular arc is parallel to the mid-arc tangent.
        let chord = model.nodes[el.nodes[1]].position - model.nodes[el.nodes[0]].position;
        assert_relative_eq!(chord.normalize(), b1, epsilon = 1e-12);
    }
}

#[test]
fn curved_member_with_a_wrong_end_point_prints_the_computed_end() {
    let err = expect_error(
        parse(&quarter_circle("[4.0, 3.0, 0.0]")),
        "members.beam.points[1]",
        "ends at [",
    );
    assert!(err.message.contains("4, 4"), "{err}");
}

#[test]
fn curved_member_needs_tangent_and_two_points_and_may_omit_its_length() {
    let text = quarter_circle("[4.0, 4.0, 0.0]");
    expect_error(
        parse(&text.replace("tangent = [1.0, 0.0, 0.0]\n", "")),
        "members.beam.tangent",
        "required",
    );
    let no_length: String = text
        .lines()
        .filter(|l| !l.starts_with("length"))
        .collect::<Vec<_>>()
        .join("\n");
    // Without `length` the arc length comes from the end point (issue 8): the quarter circle
    // of radius 4 is pi/2 * 4 long, exactly as when the length is given.
    let model = parse(&no_length).unwrap().to_model().unwrap();
    let arc: f64 = model.elements.iter().map(|e| e.length).sum();
    assert!((arc - PI * 4.0 / 2.0).abs() < 1e-12, "{arc}");
    // An end point off every arc of this tangent and curvature is still an error on it.
    let off: String = quarter_circle("[4.0, 4.5, 0.0]")
        .lines()
        .filter(|l| !l.starts_with("length"))
        .collect::<Vec<_>>()
        .join("\n");
    expect_error(parse(&off), "members.beam.points[1]", "ends at");
    expect_error(
        parse_with(BASE, &["beam.tangent=[1,0,0]"]),
        "members.beam.tangent",
        "only used by curved members",
    );
}

#[test]
fn loads_masses_gravity_and_frame() {
    let text = format!(
        "{BASE}{}",
        r#"
[[distributed_loads]]
member = "beam"
force = [0.0, 0.0, 1.5]
follower = true
[[lumped_masses]]
point = "tip"
mass = 50.0
offset = [0.0, 0.1, 0.0]
inertia = [200.0, 200.0, 200.0]
[[lumped_masses]]
point = "root"
mass = 2.0
inertia = [[1.0, 0.1, 0.0], [0.1, 2.0, 0.0], [0.0, 0.0, 3.0]]
[gravity]
enabled = true
g = 9.81
direction = [0.0, 0.0, -2.0]
[frame]
velocity = [0.0, -25.0, 0.0]
angular_velocity = [0.0, 0.0, 0.1]
[solver]
max_iterations = 20
"#
    );
    let deck = parse(&text).unwrap();
    let model = deck.to_model().unwrap();
    assert_eq!(model.distributed_loads.len(), 4);
    for (e, load) in model.distributed_loads.iter().enumerate() {
        assert_eq!(load.element, e);
        assert_eq!(load.force, Vector3::new(0.0, 0.0, 1.5));
        assert!(load.follower);
    }
    assert_eq!(model.lumped_masses.len(), 2);
    assert_eq!(
        model.lumped_masses[0].node,
        model.node_by_name("tip").unwrap()
    );
    assert_eq!(
        model.lumped_masses[0].inertia,
        Matrix3::from_diagonal_element(200.0)
    );
    assert_eq!(model.lumped_masses[0].offset, Vector3::new(0.0, 0.1, 0.0));
    assert_eq!(model.lumped_masses[1].inertia[(0, 1)], 0.1);
    assert_relative_eq!(model.gravity, Vector3::new(0.0, 0.0, -9.81));
    assert_eq!(model.frame.velocity, Vector3::new(0.0, -25.0, 0.0));
    assert_eq!(model.frame.angular_velocity, Vector3::new(0.0, 0.0, 0.1));
    assert_eq!(deck.solver().max_iterations, 20);
    assert_eq!(deck.solver().tolerance, 1e-10);
    assert!(deck.flight().is_none());
    assert!(deck.member_aero("beam").is_none());
}

#[test]
fn full_stiffness_and_compliance_matrices() {
    let diag = |d: [f64; 6]| {
        let rows: Vec<String> = (0..6)
            .map(|i| {
                let row: Vec<String> = (0..6)
                    .map(|j| {
                        if i == j {
                            d[i].to_string()
                        } else {
                            "0.0".into()
                        }
                    })
                    .collect();
                format!("[{}]", row.join(", "))
            })
            .collect();
        format!("[{}]", rows.join(", "))
    };
    let shorthand = "GJ = 1.0e4\nEI2 = 2.0e4\nEI3 = 4.0e6\n";
    let k = diag([1e8, 1e7, 1e7, 1e4, 2e4, 4e6]);
    let model = parse(&replaced(shorthand, &format!("stiffness = {k}\n")))
        .unwrap()
        .to_model()
        .unwrap();
    assert_relative_eq!(
        model.elements[0].section.compliance[(3, 3)],
        1e-4,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        model.elements[0].section.compliance[(0, 0)],
        1e-8,
        max_relative = 1e-12
    );
    let s = diag([0.0, 0.0, 0.0, 1e-4, 5e-5, 2.5e-7]);
    let model = parse(&replaced(shorthand, &format!("compliance = {s}\n")))
        .unwrap()
        .to_model()
        .unwrap();
    assert_eq!(model.elements[0].section.compliance[(4, 4)], 5e-5);
}

#[test]
fn hand_built_decks_are_validated_by_to_model() {
    let mut deck = parse(BASE).unwrap();
    if let Some(m) = deck.members.get_mut("beam") {
        m.elements = 0;
    }
    let err = deck.to_model().unwrap_err();
    assert_eq!(err.field, "members.beam.elements");
    assert_eq!(err.file, "test.toml");
}

#[test]
fn load_file_reads_and_reports_paths() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/patil-wing.toml");
    let deck = deck::load_file(&path, &[]).expect("shipped deck loads");
    assert_eq!(deck.to_model().unwrap().elements.len(), 8);
    let missing = std::path::Path::new("/nonexistent/deck.toml");
    let err = deck::load_file(missing, &[]).unwrap_err();
    assert_eq!(err.field, "");
    assert_eq!(err.file, "/nonexistent/deck.toml");
    assert!(err.message.contains("cannot read"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// Errors: each names the file, the field and what is wrong

#[test]
fn error_display_names_file_field_and_message() {
    let err = parse(&replaced("GJ = 1.0e4", "GJ = -1.0")).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!("test.toml: members.beam.section.GJ: {}", err.message)
    );
    let err: Box<dyn std::error::Error> = Box::new(err);
    assert!(err.to_string().starts_with("test.toml: "));
}

#[test]
fn toml_syntax_error_gives_line_and_column() {
    let err = expect_error(
        parse("title = \"x\"\n[points]\nroot = [0.0, 0.0,, 0.0]\n"),
        "",
        "line 3, column",
    );
    assert!(err.message.contains("syntax"), "{err}");
    assert!(
        err.to_string()
            .starts_with("test.toml: TOML syntax error at line 3"),
        "{err}"
    );
    expect_error(parse("a = 1\na = 2\n"), "", "line 2");
}

#[test]
fn unknown_fields_are_reported_with_their_path() {
    expect_error(
        parse(&replaced("GJ = 1.0e4", "GJ = 1.0e4\nGX = 1.0")),
        "members.beam.section.GX",
        "unknown field",
    );
    expect_error(
        parse(&format!("colour = \"red\"\n{BASE}")),
        "colour",
        "unknown field",
    );
    expect_error(
        parse(&replaced(
            "force = [0.0, 0.0, 10.0]",
            "forse = [0.0, 0.0, 10.0]",
        )),
        "point_loads[0].forse",
        "unknown field",
    );
    expect_error(
        parse_with(BASE, &["beam.elemnts=3"]),
        "members.beam.elemnts",
        "unknown field",
    );
    expect_error(
        parse_with(BASE, &["solver.tol=3"]),
        "solver.tol",
        "unknown field",
    );
}

#[test]
fn wrong_types_and_missing_fields() {
    expect_error(
        parse(&replaced("elements = 4", "elements = \"four\"")),
        "members.beam.elements",
        "invalid type",
    );
    expect_error(
        parse(&replaced("elements = 4", "elements = -4")),
        "members.beam.elements",
        "invalid value",
    );
    expect_error(
        parse(&replaced("mu = 0.75\n", "")),
        "members.beam.section.mu",
        "required field is missing",
    );
    expect_error(
        parse(&replaced("GJ = 1.0e4\n", "")),
        "members.beam.section.GJ",
        "required field is missing",
    );
    expect_error(
        parse(&replaced("tip = [4.0, 0.0, 0.0]", "tip = [4.0, 0.0]")),
        "points.tip",
        "invalid length 2",
    );
    expect_error(
        parse(&replaced("tip = [4.0, 0.0, 0.0]", "tip = [4.0, 0.0, 'x']")),
        "points.tip[2]",
        "invalid type",
    );
    expect_error(
        parse(&replaced("EI3 = 4.0e6", "EI3 = 4.0e6\nEA = \"stiff\"")),
        "members.beam.section.EA",
        "\"rigid\"",
    );
    expect_error(
        parse(&replaced("tip = [4.0, 0.0, 0.0]", "tip = [nan, 0.0, 0.0]")),
        "points.tip",
        "finite",
    );
}

#[test]
fn non_positive_stiffness() {
    expect_error(
        parse(&replaced("GJ = 1.0e4", "GJ = -1")),
        "members.beam.section.GJ",
        "must be positive",
    );
    expect_error(
        parse(&replaced("EI2 = 2.0e4", "EI2 = 0.0")),
        "members.beam.section.EI2",
        "must be positive",
    );
    expect_error(
        parse_with(BASE, &["beam.section.EA=-5"]),
        "members.beam.section.EA",
        "must be positive",
    );
}

#[test]
fn mass_matrix_not_positive_definite() {
    expect_error(
        parse(&replaced("mu = 0.75", "mu = 0.0")),
        "members.beam.section.mu",
        "not positive definite",
    );
    expect_error(
        parse(&replaced("i22 = 5.0e-4", "i22 = 0.0")),
        "members.beam.section.i22",
        "not positive definite",
    );
    expect_error(
        parse(&replaced("i33 = 0.0995", "i33 = 0.0995\ni23 = 1.0")),
        "members.beam.section",
        "not positive definite",
    );
}

#[test]
fn coupling_out_of_range() {
    expect_error(
        parse(&replaced("EI3 = 4.0e6", "EI3 = 4.0e6\npsi = 1.5")),
        "members.beam.section.psi",
        "|psi| < 1",
    );
    expect_error(
        parse_with(BASE, &["beam.section.psi=-1"]),
        "members.beam.section.psi",
        "|psi| < 1",
    );
}

#[test]
fn shorthand_and_matrix_are_exclusive() {
    let identity =
        "[[1,0,0,0,0,0],[0,1,0,0,0,0],[0,0,1,0,0,0],[0,0,0,1,0,0],[0,0,0,0,1,0],[0,0,0,0,0,1]]";
    let err = expect_error(
        parse(&replaced(
            "mu = 0.75",
            &format!("stiffness = {identity}\nmu = 0.75"),
        )),
        "members.beam.section.stiffness",
        "cannot be combined with the shorthand",
    );
    assert!(err.message.contains("GJ, EI2, EI3"), "{err}");
    let only_matrices = replaced("GJ = 1.0e4\nEI2 = 2.0e4\nEI3 = 4.0e6\n", "");
    expect_error(
        parse(&only_matrices.replace(
            "mu = 0.75",
            &format!("stiffness = {identity}\ncompliance = {identity}\nmu = 0.75"),
        )),
        "members.beam.section.compliance",
        "not both",
    );
    expect_error(
        parse(&only_matrices.replace("mu = 0.75", "stiffness = [[1, 0], [0, 1]]\nmu = 0.75")),
        "members.beam.section.stiffness",
        "6x6",
    );
    let not_definite = identity.replacen("[1,0,0,0,0,0]", "[-1,0,0,0,0,0]", 1);
    expect_error(
        parse(&only_matrices.replace(
            "mu = 0.75",
            &format!("stiffness = {not_definite}\nmu = 0.75"),
        )),
        "members.beam.section.stiffness",
        "not positive definite",
    );
}

#[test]
fn unknown_point_names() {
    expect_error(
        parse(&replaced(
            "points = [\"root\", \"tip\"]",
            "points = [\"root\", \"tpi\"]",
        )),
        "members.beam.points[1]",
        "unknown point `tpi`",
    );
    expect_error(
        parse(&replaced("point = \"tip\"", "point = \"tpi\"")),
        "point_loads[0].point",
        "unknown point",
    );
    expect_error(
        parse(&replaced("root = \"clamped\"", "rot = \"clamped\"")),
        "supports.rot",
        "unknown point",
    );
    expect_error(
        parse(&format!(
            "{BASE}[[lumped_masses]]\npoint = \"nowhere\"\nmass = 1.0\n"
        )),
        "lumped_masses[0].point",
        "unknown point",
    );
    expect_error(
        parse(&format!("{BASE}[[distributed_loads]]\nmember = \"wing\"\n")),
        "distributed_loads[0].member",
        "unknown member `wing`",
    );
    // A defined point that no member uses has no node.
    expect_error(
        parse(
            &replaced(
                "tip = [4.0, 0.0, 0.0]",
                "tip = [4.0, 0.0, 0.0]\nspare = [9.0, 0.0, 0.0]",
            )
            .replace("point = \"tip\"", "point = \"spare\""),
        ),
        "point_loads[0].point",
        "not used by any member",
    );
}

#[test]
fn zero_length_member_or_segment() {
    expect_error(
        parse(&replaced(
            "points = [\"root\", \"tip\"]",
            "points = [\"root\", \"root\"]",
        )),
        "members.beam.points",
        "zero length",
    );
    expect_error(
        parse(&replaced("tip = [4.0, 0.0, 0.0]", "tip = [0.0, 0.0, 0.0]")),
        "members.beam.points",
        "zero length",
    );
    expect_error(
        parse(&replaced(
            "points = [\"root\", \"tip\"]",
            "points = [\"root\"]",
        )),
        "members.beam.points",
        "at least 2 points",
    );
}

#[test]
fn member_without_boundary_condition() {
    let err = expect_error(
        parse(&replaced("root = \"clamped\"", "root = \"free\"")),
        "members.beam",
        "member beam has no boundary condition",
    );
    assert!(err.message.contains("clamped"), "{err}");
    // Two connected members with no clamp, plus a clamped one elsewhere.
    let text = replaced("tip = [4.0, 0.0, 0.0]", "tip = [4.0, 0.0, 0.0]\na = [0.0, 5.0, 0.0]\nb = [1.0, 5.0, 0.0]\nc = [2.0, 5.0, 0.0]")
        + &["ab", "bc"]
            .iter()
            .map(|name| {
                let (p, q) = (&name[..1], &name[1..]);
                format!(
                    "[members.{name}]\npoints = [\"{p}\", \"{q}\"]\nelements = 1\nb2 = [0.0, 1.0, 0.0]\n\
                     [members.{name}.section]\nGJ = 1.0\nEI2 = 1.0\nEI3 = 1.0\nmu = 1.0\ni11 = 1.0\ni22 = 0.5\ni33 = 0.5\n"
                )
            })
            .collect::<String>();
    let err = expect_error(
        parse(&text),
        "members.ab",
        "member ab has no boundary condition",
    );
    assert!(err.message.contains("(ab, bc)"), "{err}");
}

#[test]
fn zero_elements() {
    expect_error(
        parse(&replaced("elements = 4", "elements = 0")),
        "members.beam.elements",
        "at least 1",
    );
    let three_points = replaced(
        "tip = [4.0, 0.0, 0.0]",
        "mid = [2.0, 0.0, 0.0]\ntip = [4.0, 0.0, 0.0]",
    )
    .replace(
        "points = [\"root\", \"tip\"]",
        "points = [\"root\", \"mid\", \"tip\"]",
    )
    .replace("elements = 4", "elements = 1");
    expect_error(
        parse(&three_points),
        "members.beam.elements",
        "at least one",
    );
}

#[test]
fn b2_parallel_to_the_member() {
    expect_error(
        parse(&replaced("b2 = [0.0, 1.0, 0.0]", "b2 = [2.0, 0.0, 0.0]")),
        "members.beam.b2",
        "parallel",
    );
    expect_error(
        parse(&replaced("b2 = [0.0, 1.0, 0.0]", "b2 = [-1.0, 1e-9, 0.0]")),
        "members.beam.b2",
        "parallel",
    );
    expect_error(
        parse(&replaced("b2 = [0.0, 1.0, 0.0]", "b2 = [0.0, 0.0, 0.0]")),
        "members.beam.b2",
        "nonzero",
    );
}

#[test]
fn invalid_support_string() {
    expect_error(
        parse(&replaced("root = \"clamped\"", "root = \"pinned\"")),
        "supports.root",
        "unknown variant `pinned`",
    );
    expect_error(
        parse(&replaced("root = \"clamped\"", "root = 1")),
        "supports.root",
        "invalid type",
    );
}

#[test]
fn bad_overrides() {
    expect_error(
        parse_with(BASE, &["nosuch.x=1"]),
        "nosuch.x",
        "neither a table of the deck nor the name of a member",
    );
    expect_error(
        parse_with(BASE, &["beam.nosuch.x=1"]),
        "beam.nosuch.x",
        "no table `members.beam.nosuch`",
    );
    expect_error(
        parse_with(BASE, &["point_loads[3].force=[0,0,1]"]),
        "point_loads[3].force",
        "out of range",
    );
    expect_error(
        parse_with(BASE, &["beam.elements"]),
        "--set",
        "malformed override",
    );
    expect_error(parse_with(BASE, &["=4"]), "--set", "empty path");
    expect_error(
        parse_with(BASE, &["beam..elements=4"]),
        "--set",
        "empty key",
    );
    expect_error(
        parse_with(BASE, &["point_loads[x].force=1"]),
        "--set",
        "not an array index",
    );
    // A value of the wrong type is caught by the schema, at the resolved path.
    expect_error(
        parse_with(BASE, &["beam.elements=many"]),
        "members.beam.elements",
        "invalid type",
    );
    // Appending a new array entry works, but it must then be complete.
    expect_error(
        parse_with(BASE, &["point_loads[1].force=[0,0,1]"]),
        "point_loads[1].point",
        "required field is missing",
    );
    let deck = parse_with(
        BASE,
        &["point_loads[1].point=root", "point_loads[1].moment=[1,0,0]"],
    )
    .unwrap();
    assert_eq!(deck.to_model().unwrap().point_loads.len(), 2);
}

#[test]
fn settings_are_validated() {
    expect_error(
        parse_with(BASE, &["solver.tolerance=0"]),
        "solver.tolerance",
        "must be positive",
    );
    expect_error(
        parse_with(BASE, &["solver.max_iterations=0"]),
        "solver.max_iterations",
        "at least 1",
    );
    expect_error(
        parse_with(BASE, &["flight.speed=20"]),
        "flight.density",
        "density",
    );
    expect_error(
        parse_with(BASE, &["flight.density=-1"]),
        "flight.density",
        "must be positive",
    );
    expect_error(
        parse_with(BASE, &["gravity.g=0"]),
        "gravity.g",
        "must be positive",
    );
    expect_error(
        parse_with(BASE, &["gravity.direction=[0,0,0]"]),
        "gravity.direction",
        "nonzero",
    );
    // A lifting member needs the air density from [flight].
    let no_air = format!("{BASE}[members.beam.aero]\nchord = 1.0\n");
    expect_error(parse(&no_air), "members.beam.aero", "air density");
    let aero = format!("{BASE}[members.beam.aero]\nchord = 1.0\n[flight]\ndensity = 1.2\n");
    assert!(parse(&aero).is_ok());
    expect_error(
        parse_with(&aero, &["beam.aero.chord=0"]),
        "members.beam.aero.chord",
        "must be positive",
    );
    expect_error(
        parse_with(&aero, &["beam.aero.reference_axis=1.5"]),
        "members.beam.aero.reference_axis",
        "between 0 and 1",
    );
    expect_error(
        parse_with(BASE, &["solver.max_step_halvings=64"]),
        "solver.max_step_halvings",
        "at most 50",
    );
    // 0 inflow states: quasi-steady airloads (no Peters states), a valid choice; 11 is not.
    assert!(parse_with(&aero, &["beam.aero.inflow_states=0"]).is_ok());
    expect_error(
        parse_with(&aero, &["beam.aero.inflow_states=11"]),
        "members.beam.aero.inflow_states",
        "between 0 (quasi-steady",
    );
    expect_error(
        parse(&aero.replace(
            "chord = 1.0\n",
            "chord = 1.0\nsuction_upwash = \"leading-edge\"\n",
        )),
        "members.beam.aero.suction_upwash",
        "mid-chord",
    );
    let m = parse(&aero.replace(
        "chord = 1.0\n",
        "chord = 1.0\nsuction_upwash = \"three-quarter-chord\"\n",
    ))
    .unwrap()
    .to_model()
    .unwrap();
    assert_eq!(
        m.elements[0].aero.as_ref().map(|a| a.suction_upwash),
        Some(flexwing::model::SuctionUpwash::ThreeQuarterChord)
    );
    expect_error(
        parse_with(BASE, &["beam.aero.chord=1"]),
        "beam.aero.chord",
        "no table `members.beam.aero`",
    );
    expect_error(
        parse(&format!(
            "{BASE}[[lumped_masses]]\npoint = \"tip\"\nmass = 1.0\ninertia = [1.0, 2.0]\n"
        )),
        "lumped_masses[0].inertia",
        "[Ixx, Iyy, Izz] or a 3x3 array",
    );
    expect_error(
        parse(&format!(
            "{BASE}[[lumped_masses]]\npoint = \"tip\"\nmass = 1.0\ninertia = [-1.0, 2.0, 2.0]\n"
        )),
        "lumped_masses[0].inertia",
        "positive semi-definite",
    );
    expect_error(
        parse(&format!(
            "{BASE}[[lumped_masses]]\npoint = \"tip\"\nmass = 0.0\n"
        )),
        "lumped_masses[0].mass",
        "must be positive",
    );
    expect_error(parse(&format!("{BASE}[points]\n")), "", "line");
    expect_error(
        parse(&replaced(
            "tip = [4.0, 0.0, 0.0]",
            "tip = [4.0, 0.0, 0.0]\n\"a.b\" = [1.0, 0.0, 0.0]",
        )),
        "points.a.b",
        "not allowed",
    );
}

#[test]
fn no_members() {
    expect_error(parse("title = \"empty\"\n"), "members", "no members");
}

// ---------------------------------------------------------------------------------------------
// The documentation's example decks must stay valid.

#[test]
fn examples_in_docs_parse() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/deck.md");
    let doc = std::fs::read_to_string(&path).expect("docs/deck.md is readable");
    let mut examples = Vec::new();
    let mut current: Option<String> = None;
    for line in doc.lines() {
        match current.as_mut() {
            None if line.trim() == "```toml" => current = Some(String::new()),
            None => {}
            Some(_) if line.trim() == "```" => {
                if let Some(block) = current.take() {
                    if block.starts_with("# Example deck") {
                        examples.push(block);
                    }
                }
            }
            Some(block) => {
                block.push_str(line);
                block.push('\n');
            }
        }
    }
    assert_eq!(
        examples.len(),
        2,
        "expected two complete example decks in docs/deck.md"
    );
    for text in &examples {
        let deck = deck::parse_str(text, "docs/deck.md", &[]).unwrap_or_else(|e| panic!("{e}"));
        deck.to_model().unwrap_or_else(|e| panic!("{e}"));
    }
    let model = deck::parse_str(&examples[1], "docs/deck.md", &[])
        .unwrap()
        .to_model()
        .unwrap();
    // arm (8 elements) + fin (2) + spar (4), joined at `joint`.
    assert_eq!(model.elements.len(), 14);
    assert_eq!(model.nodes.len(), 9 + 2 + 4); // `joint` is shared
    let arc_end = model.node_by_name("arc_end").unwrap();
    assert_relative_eq!(model.nodes[arc_end].position, Vector3::new(3.0, 1.0, 0.0));
    assert_eq!(model.distributed_loads.len(), 8);
    assert_relative_eq!(model.gravity, Vector3::new(0.0, 0.0, -9.80665));
}

#[test]
fn number_at_reads_a_parameter_after_the_overrides_or_names_what_is_wrong() {
    use flexwing::deck::{number_at, PATIL_WING, PATIL_WING_NAME};
    // models/patil-wing.toml: GJ = 1.0e4, elements = 8 (an integer), overridden density.
    let none: Vec<String> = Vec::new();
    assert_eq!(
        number_at(PATIL_WING, PATIL_WING_NAME, &none, "wing.section.GJ").unwrap(),
        1.0e4
    );
    assert_eq!(
        number_at(PATIL_WING, PATIL_WING_NAME, &none, "members.wing.elements").unwrap(),
        8.0
    );
    let set = vec!["flight.density=0.1".to_string()];
    assert_eq!(
        number_at(PATIL_WING, PATIL_WING_NAME, &set, "flight.density").unwrap(),
        0.1
    );
    let e = number_at(PATIL_WING, PATIL_WING_NAME, &none, "wing.section.EA").unwrap_err();
    assert_eq!(e.field, "wing.section.EA");
    assert!(e.message.contains("not a number"), "{}", e.message);
    let e = number_at(PATIL_WING, PATIL_WING_NAME, &none, "wing.section.GJX").unwrap_err();
    assert!(
        e.message.contains("has no `members.wing.section.GJX`"),
        "{}",
        e.message
    );
}
