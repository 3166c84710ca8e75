//! Deck usability: section inertias about the reference axis (`inertia_about`) and the c.g. as
//! a chord fraction (`cg_chord`), docs/deck.md "Sections".

use flexwing::deck::{self, DeckError};
use flexwing::modes;
use flexwing::system::System;

fn parse(text: &str) -> Result<deck::Deck, DeckError> {
    deck::parse_str(text, "test.toml", &[])
}

/// A 4 m cantilever with the section lines `section` (mass and c.g. keys) and an optional
/// `[members.beam.aero]` table.
fn cantilever(section: &str, aero: &str) -> String {
    format!(
        r#"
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
{section}
{aero}
"#
    )
}

fn err(text: &str) -> DeckError {
    parse(text).expect_err("the deck must be refused")
}

/// Goland's wing (Goland 1945; the numbers of Patil, Hodges & Cesnik 2001 Table 1): span
/// 6.096 m, chord 1.8288 m, elastic axis at 33 % chord, c.g. at 43 % chord, mu = 35.71 kg/m,
/// I_alpha = 8.64 kg m about the elastic axis, GJ = 9.88e5 N m^2, EI = 9.77e6 N m^2.
fn goland(section_mass: &str) -> String {
    format!(
        r#"
[points]
root = [0.0, 0.0, 0.0]
tip = [0.0, 6.096, 0.0]
[supports]
root = "clamped"
[members.wing]
points = ["root", "tip"]
elements = 16
b2 = [-1.0, 0.0, 0.0]
[members.wing.section]
GJ = 9.88e5
EI2 = 9.77e6
EI3 = 9.77e8
mu = 35.71
{section_mass}
"#
    )
}

fn first_frequencies(text: &str, count: usize) -> Vec<f64> {
    let model = parse(text).unwrap().to_model().unwrap();
    let system = System::new(&model).unwrap();
    modes::modes(&system, &system.initial_state(), count)
        .unwrap()
        .iter()
        .map(|m| m.frequency)
        .collect()
}

#[test]
fn inertia_about_the_reference_axis_gives_the_same_mass_matrix() {
    // Dyadic numbers so that the parallel-axis conversion is exact in floating point.
    // mu = 32, cg = [-0.25, 0.125]: mu (cg2^2 + cg3^2) = 32 * 0.078125 = 2.5,
    // mu cg3^2 = 32 * 0.015625 = 0.5, mu cg2^2 = 32 * 0.0625 = 2, mu cg2 cg3 = -1.
    // About the mass centre: i11 = 7.5, i22 = 0.5, i33 = 4, i23 = 0.25; so about the reference
    // axis: i11 = 10, i22 = 1, i33 = 6, i23 = 0.25 + (-1) = -0.75.
    let about_cg = cantilever(
        "mu = 32.0\ncg = [-0.25, 0.125]\ni11 = 7.5\ni22 = 0.5\ni33 = 4.0\ni23 = 0.25",
        "",
    );
    let about_ref = cantilever(
        "mu = 32.0\ncg = [-0.25, 0.125]\ninertia_about = \"reference_axis\"\n\
         i11 = 10.0\ni22 = 1.0\ni33 = 6.0\ni23 = -0.75",
        "",
    );
    let explicit_default = cantilever(
        "mu = 32.0\ncg = [-0.25, 0.125]\ninertia_about = \"mass_centre\"\n\
         i11 = 7.5\ni22 = 0.5\ni33 = 4.0\ni23 = 0.25",
        "",
    );
    let a = parse(&about_cg).unwrap().to_model().unwrap();
    let b = parse(&about_ref).unwrap().to_model().unwrap();
    let c = parse(&explicit_default).unwrap().to_model().unwrap();
    assert_eq!(a.elements.len(), 4);
    for ((ea, eb), ec) in a.elements.iter().zip(&b.elements).zip(&c.elements) {
        assert_eq!(ea.section.mass, eb.section.mass);
        assert_eq!(ea.section.mass, ec.section.mass);
    }
    // The mass matrix about the reference point holds the reference-axis inertias
    // (section.rs rigid_body_mass: J_ref = J_cg - mu xi~ xi~): M44 = 10, M55 = 1, M66 = 6,
    // M56 = -i23_ref = 0.75.
    let m = &b.elements[0].section.mass;
    assert_eq!(m[(3, 3)], 10.0);
    assert_eq!(m[(4, 4)], 1.0);
    assert_eq!(m[(5, 5)], 6.0);
    assert_eq!(m[(4, 5)], 0.75);
}

#[test]
fn goland_frequencies_are_the_same_with_i_alpha_about_either_axis() {
    // c.g. 0.1 chord aft of the elastic axis: cg2 = (0.33 - 0.43) * 1.8288 = -0.18288 m.
    // i11 about the mass centre = 8.64 - 35.71 * 0.18288^2 = 8.64 - 1.194324... = 7.445676 kg m.
    let d2: f64 = 0.18288;
    let i11_cg = 8.64 - 35.71 * d2 * d2;
    assert!((i11_cg - 7.445676).abs() < 1e-6);
    let i33_cg = 1.0;
    let i33_ref = i33_cg + 35.71 * d2 * d2;
    let about_ref = goland(&format!(
        "cg = [-0.18288, 0.0]\ninertia_about = \"reference_axis\"\n\
         i11 = 8.64\ni22 = 0.01\ni33 = {i33_ref}"
    ));
    let about_cg = goland(&format!(
        "cg = [-0.18288, 0.0]\ni11 = {i11_cg}\ni22 = 0.01\ni33 = {i33_cg}"
    ));
    let fa = first_frequencies(&about_ref, 3);
    let fb = first_frequencies(&about_cg, 3);
    for (a, b) in fa.iter().zip(&fb) {
        assert!((a - b).abs() < 1e-9 * b, "{fa:?} vs {fb:?}");
    }
    // Goland's first (bending) frequency 49.6 rad/s (Patil, Hodges & Cesnik 2001, Table 2),
    // within 3 %; and below the uncoupled Euler-Bernoulli value 1.8751^2 sqrt(EI / (mu L^4))
    // = 3.5160 * sqrt(9.77e6 / (35.71 * 6.096^4)) = 49.49 rad/s, which the bending-torsion
    // coupling of the c.g. offset lowers.
    assert!((fa[0] - 49.6).abs() < 0.03 * 49.6, "{fa:?}");
    assert!(fa[0] < 49.49, "{fa:?}");
    // Entering I_alpha as if about the mass centre (the mistake the option removes) lowers the
    // torsion-dominated frequency: the two decks must differ there.
    let wrong = first_frequencies(
        &goland("cg = [-0.18288, 0.0]\ni11 = 8.64\ni22 = 0.01\ni33 = 1.0"),
        3,
    );
    assert!(wrong[1] < fa[1] * 0.99, "{wrong:?} vs {fa:?}");
}

#[test]
fn an_inertia_smaller_than_its_parallel_axis_term_is_refused() {
    // mu cg2^2 = 32 * 0.0625 = 2 > i33 = 1.5 about the reference axis.
    let e = err(&cantilever(
        "mu = 32.0\ncg = [-0.25, 0.0]\ninertia_about = \"reference_axis\"\n\
         i11 = 7.5\ni22 = 0.5\ni33 = 1.5",
        "",
    ));
    assert_eq!(e.field, "members.beam.section.i33");
    assert!(e.message.contains("smaller than mu d^2"), "{e}");
    assert!(e.message.contains("= -0.5 kg m"), "{e}");
    assert!(e.message.contains("toward the leading edge"), "{e}");
    // mu (cg2^2 + cg3^2) = 32 * (0.0625 + 0.015625) = 2.5 = i11: zero is not positive either.
    let e = err(&cantilever(
        "mu = 32.0\ncg = [-0.25, 0.125]\ninertia_about = \"reference_axis\"\n\
         i11 = 2.5\ni22 = 1.0\ni33 = 6.0",
        "",
    ));
    assert_eq!(e.field, "members.beam.section.i11");
    let e = err(&cantilever(
        "mu = 32.0\ninertia_about = \"elastic_axis\"\ni11 = 7.5\ni22 = 0.5\ni33 = 4.0",
        "",
    ));
    assert_eq!(e.field, "members.beam.section.inertia_about");
}

#[test]
fn cg_chord_is_converted_to_metres_toward_the_leading_edge() {
    // chord 2 m, reference axis at 0.25 chord, c.g. at 0.375 chord (aft of the axis):
    // cg2 = (0.25 - 0.375) * 2 = -0.25 m (negative: aft, away from the leading edge).
    let aero = "[members.beam.aero]\nchord = 2.0\nreference_axis = 0.25\n[flight]\ndensity = 1.225";
    let by_chord = cantilever(
        "mu = 32.0\ncg_chord = 0.375\ni11 = 7.5\ni22 = 0.5\ni33 = 4.0",
        aero,
    );
    let by_metres = cantilever(
        "mu = 32.0\ncg = [-0.25, 0.0]\ni11 = 7.5\ni22 = 0.5\ni33 = 4.0",
        aero,
    );
    let a = parse(&by_chord).unwrap();
    let b = parse(&by_metres).unwrap();
    let sa = a.section_summaries().unwrap();
    assert_eq!(sa[0].cg, [-0.25, 0.0]);
    let (ma, mb) = (a.to_model().unwrap(), b.to_model().unwrap());
    assert_eq!(ma.elements[0].section.mass, mb.elements[0].section.mass);
    // Translation-rotation coupling of the c.g. offset (section.rs rigid_body_mass: the (0,3)
    // block is -mu xi~ with xi = (0, cg2, cg3), so M(0,5) = -mu cg2 = -32 * -0.25 = 8).
    let m = &ma.elements[0].section.mass;
    assert_eq!(m[(0, 5)], 8.0);
    // Together with inertias about the reference axis: i11_ref = 7.5 + 32 * 0.0625 = 9.5.
    let both = cantilever(
        "mu = 32.0\ncg_chord = 0.375\ninertia_about = \"reference_axis\"\n\
         i11 = 9.5\ni22 = 0.5\ni33 = 6.0",
        aero,
    );
    let mc = parse(&both).unwrap().to_model().unwrap();
    assert_eq!(mc.elements[0].section.mass, mb.elements[0].section.mass);
}

#[test]
fn cg_chord_errors_name_the_field_and_the_sign() {
    let aero = "[members.beam.aero]\nchord = 2.0\nreference_axis = 0.25\n[flight]\ndensity = 1.225";
    let e = err(&cantilever(
        "mu = 32.0\ncg = [-0.25, 0.0]\ncg_chord = 0.375\ni11 = 7.5\ni22 = 0.5\ni33 = 4.0",
        aero,
    ));
    assert_eq!(e.field, "members.beam.section.cg_chord");
    assert!(e.message.contains("not both"), "{e}");
    let e = err(&cantilever(
        "mu = 32.0\ncg_chord = 0.375\ni11 = 7.5\ni22 = 0.5\ni33 = 4.0",
        "",
    ));
    assert_eq!(e.field, "members.beam.section.cg_chord");
    assert!(e.message.contains("[members.beam.aero]"), "{e}");
    assert!(e.message.contains("toward the leading edge"), "{e}");
    for bad in ["1.5", "-0.1", "nan"] {
        let e = err(&cantilever(
            &format!("mu = 32.0\ncg_chord = {bad}\ni11 = 7.5\ni22 = 0.5\ni33 = 4.0"),
            aero,
        ));
        assert_eq!(e.field, "members.beam.section.cg_chord", "{bad}");
        assert!(e.message.contains("aft of the leading edge"), "{e}");
    }
}

#[test]
fn section_summary_reports_both_inertias() {
    // The dyadic section of the first test: about the mass centre i11 = 7.5, i22 = 0.5,
    // i33 = 4, i23 = 0.25; about the reference axis 10, 1, 6, -0.75.
    let d = parse(&cantilever(
        "mu = 32.0\ncg = [-0.25, 0.125]\ninertia_about = \"reference_axis\"\n\
         i11 = 10.0\ni22 = 1.0\ni33 = 6.0\ni23 = -0.75",
        "",
    ))
    .unwrap();
    let s = &d.section_summaries().unwrap()[0];
    assert_eq!(s.member, "beam");
    assert_eq!(s.mu, 32.0);
    assert_eq!(s.cg, [-0.25, 0.125]);
    let c = s.inertia_about_mass_centre;
    assert_eq!([c.i11, c.i22, c.i33, c.i23], [7.5, 0.5, 4.0, 0.25]);
    let r = s.inertia_about_reference_axis;
    assert_eq!([r.i11, r.i22, r.i33, r.i23], [10.0, 1.0, 6.0, -0.75]);
    // Shorthand flexibility: S44 = 1/GJ = 1e-4, S55 = 1/EI2 = 5e-5, S66 = 1/EI3 = 2.5e-7.
    assert_eq!(s.compliance[3][3], 1.0 / 1.0e4);
    assert_eq!(s.compliance[4][4], 1.0 / 2.0e4);
    assert_eq!(s.compliance[5][5], 1.0 / 4.0e6);
    assert_eq!(s.compliance[0][0], 0.0);
}

#[test]
fn a_curved_member_takes_its_length_from_its_end_point() {
    // Issue 8: a curved member needed `length` consistent with its end point to 1e-6 of the
    // length. Without `length`, it is found from the end point. The precurved wing of the
    // paper's Fig. 9 (k2 = 0.018 1/m, 16 m): tip at (sin(kL)/k, 0, -(1 - cos kL)/k).
    let (k, l): (f64, f64) = (0.018, 16.0);
    let tip = [(k * l).sin() / k, 0.0, -(1.0 - (k * l).cos()) / k];
    let deck = |with_length: bool| {
        let mut d = flexwing::deck::read_str(
            flexwing::deck::PATIL_WING,
            flexwing::deck::PATIL_WING_NAME,
            &[],
        )
        .unwrap();
        let w = d.member_mut("wing").unwrap();
        w.curvature = [0.0, k, 0.0];
        w.tangent = Some([1.0, 0.0, 0.0]);
        w.length = with_length.then_some(l);
        d.points.insert("tip".into(), tip);
        d.to_model().unwrap()
    };
    let (given, found) = (deck(true), deck(false));
    for (a, b) in given.nodes.iter().zip(&found.nodes) {
        assert!((a.position - b.position).norm() < 1e-9 * l, "{a:?} {b:?}");
    }
    for (a, b) in given.elements.iter().zip(&found.elements) {
        assert!((a.length - b.length).abs() < 1e-9 * l);
    }
}
