//! The Technion Pazy wing (AePW3 Large Deflection Working Group): the shipped decks
//! `models/pazy-wing.toml` (skin1) and `models/pazy-wing-noskin.toml` (skin0) against the data
//! of the public repository UM-A2SRL/AePW3-LDWG (commit 396710a, re-tabulated in
//! shared/data/pazy/, "AP" below), and the deck fields they brought (`segment_sections`,
//! `stiffness4`, `massless`, `smear`, `aero.spanwise`, `aero.tip_loss`). docs/pazy.md explains
//! the mapping and the choices.

mod common;

use std::path::Path;

use flexwing::deck::{self, Deck, DeckError};
use flexwing::flutter::InstabilityKind;
use flexwing::jobs::{self, FlutterRequest, ModesRequest};
use flexwing::modes::ModeKind;
use nalgebra::{Matrix4, Vector4};

fn load(name: &str, overrides: &[&str]) -> Deck {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(name);
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    deck::load_file(&path, &overrides).unwrap_or_else(|e| panic!("{e}"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b) / b
}

/// The 4x4 stiffness (K11 axial, K22 torsion, K33 out-of-plane bending, K44 in-plane bending,
/// symmetric couplings) of element `e` of `skin`, as the rows of AP pazy_beam_stiffness.csv give
/// it: (K11, K22, K33, K44, K12, K13, K14, K23, K24, K34).
fn data_stiffness(skin: u8, e: usize) -> Matrix4<f64> {
    // AP 00_Models/01_Pazy_Technion/02_Models_Beam/03_Stiffness_Distributions/stiffness_skin*.xlsx
    // as pazy_beam_stiffness.csv: skin 1 elements 1, 8, 15 and skin 0 element 15.
    let k = match (skin, e) {
        (1, 1) => [
            9794492.59,
            7.58259714,
            5.24743501,
            3317.57932,
            -0.569828967,
            -1.37141817,
            54485.5583,
            0.0933080027,
            0.0152918906,
            -0.11714116,
        ],
        (1, 8) => [
            9650920.85,
            6.51183018,
            4.47492905,
            3290.71311,
            -0.244730557,
            -2.31978268,
            53020.9363,
            4.22659591e-05,
            0.00394787982,
            -0.121652571,
        ],
        (1, 15) => [
            10019632.8,
            17.3730728,
            4.77037999,
            3373.72291,
            6.1133995,
            -2.28331802,
            54451.9115,
            -1.39455813,
            0.424981724,
            -0.114249441,
        ],
        (0, 15) => [
            10017667.0,
            17.16135,
            4.71030765,
            3371.07386,
            7.59417629,
            -2.25638237,
            54468.8584,
            -1.40414551,
            0.497322141,
            -0.106233831,
        ],
        _ => unreachable!(),
    };
    let [k11, k22, k33, k44, k12, k13, k14, k23, k24, k34] = k;
    Matrix4::new(
        k11, k12, k13, k14, //
        k12, k22, k23, k24, //
        k13, k23, k33, k34, //
        k14, k24, k34, k44,
    )
}

/// The 4x4 stiffness the solver uses for element `e` (0-based): the inverse of the flexibility
/// in rows and columns (extension, torsion, bending about b2, bending about b3), after checking
/// that both shears are rigid (zero rows and columns).
fn solver_stiffness(deck: &Deck, e: usize) -> Matrix4<f64> {
    let model = deck.to_model().unwrap();
    let s = model.elements[e].section.compliance;
    for j in 0..6 {
        for shear in [1, 2] {
            assert_eq!(s[(shear, j)], 0.0, "shear {shear} must be rigid");
            assert_eq!(s[(j, shear)], 0.0, "shear {shear} must be rigid");
        }
    }
    let idx = [0, 3, 4, 5];
    Matrix4::from_fn(|i, j| s[(idx[i], idx[j])])
        .try_inverse()
        .unwrap()
}

/// The strain energy of the solver's section equals the data's ½ eᵀ K₄ e for arbitrary
/// (axial, twist, out-of-plane and in-plane curvature) strains, couplings included: the Su &
/// Cesnik element frame (x along the beam, y toward the leading edge, z normal) is flexwing's b
/// frame, so no coupling changes sign (docs/pazy.md).
#[test]
fn strain_energy_of_the_section_is_the_four_by_four_energy_of_the_data() {
    let strains = [
        Vector4::new(1e-4, 0.0, 0.0, 0.0),
        Vector4::new(0.0, 0.1, 0.0, 0.0),
        Vector4::new(0.0, 0.0, 0.2, 0.0),
        Vector4::new(0.0, 0.0, 0.0, 0.01),
        // each coupling on its own sign: axial with in-plane bending (K14) of both signs, etc.
        Vector4::new(1e-4, 0.0, 0.0, -0.01),
        Vector4::new(-2e-5, 0.3, -0.1, 0.004),
        Vector4::new(3e-5, -0.2, 0.15, 0.002),
    ];
    for (skin, file, e) in [
        (1, "pazy-wing.toml", 1),
        (1, "pazy-wing.toml", 8),
        (1, "pazy-wing.toml", 15),
        (0, "pazy-wing-noskin.toml", 15),
    ] {
        let k4 = data_stiffness(skin, e);
        let k = solver_stiffness(&load(file, &[]), e - 1);
        for eps in &strains {
            let data = 0.5 * (eps.transpose() * k4 * eps)[0];
            let solver = 0.5 * (eps.transpose() * k * eps)[0];
            assert!(
                rel(solver, data).abs() < 1e-9,
                "skin {skin} element {e}, strains {eps:?}: energy {solver} vs data {data}"
            );
        }
    }
}

/// The large axial/in-plane-bending coupling K14 > 0 puts the tension centre aft of the
/// reference axis in flexwing's frame (b2 toward the leading edge: ε11 = γ11 − x2 κ3, so
/// K[0][5] = −EA x2_tc). The aluminium plate that carries the axial load (AP GFEM
/// fem_skin_stiftip.bdf, PSHELL 100003, 2.25 mm) spans x = 0.0193-0.0793 m of a 0.0989 m chord
/// (x aft from the leading edge), centroid 0.0493 m, i.e. 5.8 mm aft of the 44 % axis
/// (0.0435 m): the sign and size the mapping must give.
#[test]
fn tension_centre_is_aft_of_the_reference_axis_as_the_plate_of_the_gfem() {
    let deck = load("pazy-wing.toml", &[]);
    for e in 0..15 {
        let k = solver_stiffness(&deck, e);
        let x2_tc = -k[(0, 3)] / k[(0, 0)];
        assert!(
            (-0.0065..-0.0050).contains(&x2_tc),
            "element {e}: tension centre {x2_tc} m from the axis"
        );
    }
}

/// Undeformed modes without gravity against the UM/NAST beam model (the same beam data),
/// AP 03_2023_JA_Riso_Cesnik/01_Modal_Undeformed/00_Comparisons/*.xlsx as
/// pazy_modal_frequencies.csv: skin1 4.190633791, 28.49324108, 41.8789275, 83.06458617,
/// 105.8919038 Hz (OOP1, OOP2, T1, OOP3, IP1); skin0 4.22224611, 28.38901543, 41.4655229,
/// 82.52158594, 108.6508068 Hz. Issue 13: within 1 %.
#[test]
fn undeformed_modes_match_um_nast_within_one_percent() {
    let kinds = [
        ModeKind::Flatwise,
        ModeKind::Flatwise,
        ModeKind::Torsion,
        ModeKind::Flatwise,
        ModeKind::Edgewise,
    ];
    let names = ["OOP1", "OOP2", "T1", "OOP3", "IP1"];
    // GVT (skin1 only), same source: 4.26, 28.5, 42 Hz (OOP1, OOP2, T1); the GVT's IP1 is
    // 60.7 Hz and its OOP3 81.5 Hz (the wing on its test stand).
    let gvt = [Some(4.26), Some(28.5), Some(42.0), Some(81.5), Some(60.7)];
    for (file, reference) in [
        (
            "pazy-wing.toml",
            [
                4.190633791,
                28.49324108,
                41.8789275,
                83.06458617,
                105.8919038,
            ],
        ),
        (
            "pazy-wing-noskin.toml",
            [
                4.22224611,
                28.38901543,
                41.4655229,
                82.52158594,
                108.6508068,
            ],
        ),
    ] {
        let loaded = jobs::load(load(file, &[]), false, false).unwrap();
        let run = jobs::modes_analysis(
            &loaded,
            ModesRequest {
                count: 5,
                deformed: false,
            },
        )
        .unwrap();
        println!("{file}: mode, flexwing [Hz], UM/NAST [Hz], error, GVT [Hz]");
        for (k, m) in run.modes.iter().enumerate() {
            let f = m.frequency / (2.0 * std::f64::consts::PI);
            let err = rel(f, reference[k]);
            let g = if file == "pazy-wing.toml" {
                gvt[k].map_or("-".into(), |g| format!("{g} ({:+.2} %)", 100.0 * rel(f, g)))
            } else {
                "-".into()
            };
            println!(
                "  {:4}  {f:9.4}  {:9.4}  {:+.3} %  {g}",
                names[k],
                reference[k],
                100.0 * err
            );
            assert_eq!(m.kind, kinds[k], "{file} mode {}", k + 1);
            assert!(
                err.abs() < 0.01,
                "{file} {}: {f} Hz vs UM/NAST {}",
                names[k],
                reference[k]
            );
        }
    }
}

/// Linear flutter and divergence of the undeformed wing, no tip mass, no gravity, against
/// UM/NAST's strip theory without tip loss (AP 05_Flutter_Undeformed/00_Comparisons/
/// GFEM_vs_Beam.xlsx as pazy_flutter_undeformed.csv, with_tip_mass 0, 2D rows): flutter
/// 83.6014 m/s at 17.7247 Hz, divergence 83.6168 m/s. Both codes use 2π strip theory with
/// Peters-type unsteady loads on the same beam, so the differences are the beam discretisation
/// (T1 +0.3 %, above) and the inflow states. Tolerance: 2 % on the speeds and 3 % on the
/// frequency, about the spread of the two strip-theory codes on this case (SOL145 Theodorsen
/// strip, same file: 82.9041 m/s, 18.1703 Hz, 85.4947 m/s, i.e. -0.8 %, +2.5 %, +2.2 %).
#[test]
fn undeformed_flutter_matches_the_strip_theory_rows() {
    let run = jobs::flutter_analysis(
        load("pazy-wing.toml", &[]),
        &FlutterRequest {
            speeds: jobs::speed_grid(40.0, 100.0, 2.0).unwrap(),
            linear: true,
            ..FlutterRequest::default()
        },
        &mut |_, _| {},
    )
    .unwrap();
    let first = |kind: InstabilityKind| {
        run.result
            .crossings
            .iter()
            .find(|c| c.kind == kind && c.onset)
            .unwrap_or_else(|| panic!("no {kind:?} onset in {:?}", run.result.crossings))
            .clone()
    };
    let flutter = first(InstabilityKind::Flutter);
    let divergence = first(InstabilityKind::Divergence);
    let f_hz = flutter.frequency / (2.0 * std::f64::consts::PI);
    println!(
        "undeformed: flutter {:.2} m/s ({:+.2} %) at {f_hz:.3} Hz ({:+.2} %), divergence {:.2} m/s ({:+.2} %)",
        flutter.speed,
        100.0 * rel(flutter.speed, 83.6014),
        100.0 * rel(f_hz, 17.7247),
        divergence.speed,
        100.0 * rel(divergence.speed, 83.6168)
    );
    assert!(rel(flutter.speed, 83.6014).abs() < 0.02, "{flutter:?}");
    assert!(rel(f_hz, 17.7247).abs() < 0.03, "{flutter:?}");
    assert!(
        rel(divergence.speed, 83.6168).abs() < 0.02,
        "{divergence:?}"
    );
}

/// Hump-mode flutter of the wing deformed by its own airloads at root angles of attack of 3, 5
/// and 7 degrees (nonlinear steady state at each speed, then stability), no gravity, with the
/// JFS-2023 spanwise coefficients. References (AP, as pazy_flutter_deformed_vs_aoa.csv): the
/// experiment (Drachinsky & Raveh 2022, up-sweep onset) 49, 43, 38 m/s at 30, 29.9, 29.4 Hz,
/// issue 13: within 10 %; UM/NAST with the same spanwise coefficients and follower airloads
/// (JFS 2023) 50.584, 43.1374, 38.4865 m/s: within 3 % (its follower and non-follower rows
/// differ by 1.3-1.8 %, the size of a modelling difference between two strip codes), and the
/// onset falls with the angle of attack, as in both.
#[test]
fn hump_flutter_onset_against_the_experiment_and_um_nast() {
    let cases = [
        (3.0, 49.0, 30.0, 50.584),
        (5.0, 43.0, 29.9, 43.1374),
        (7.0, 38.0, 29.4, 38.4865),
    ];
    let mut previous = f64::INFINITY;
    for (alpha, experiment, f_experiment, um_nast) in cases {
        let run = jobs::flutter_analysis(
            load("pazy-wing.toml", &["wing.aero.spanwise.enabled=true"]),
            &FlutterRequest {
                speeds: jobs::speed_grid(30.0, 64.0, 2.0).unwrap(),
                root_aoa_deg: Some(alpha),
                ..FlutterRequest::default()
            },
            &mut |_, _| {},
        )
        .unwrap();
        let onset = run
            .result
            .crossings
            .iter()
            .find(|c| c.kind == InstabilityKind::Flutter && c.onset)
            .unwrap_or_else(|| panic!("{alpha} deg: no flutter onset"));
        let offset = run
            .result
            .crossings
            .iter()
            .find(|c| c.kind == InstabilityKind::Flutter && !c.onset && c.speed > onset.speed);
        let f_hz = onset.frequency / (2.0 * std::f64::consts::PI);
        println!(
            "{alpha} deg: onset {:.2} m/s (experiment {experiment}: {:+.1} %, UM/NAST JFS {um_nast}: \
             {:+.1} %) at {f_hz:.2} Hz (experiment {f_experiment}); offset {:?}",
            onset.speed,
            100.0 * rel(onset.speed, experiment),
            100.0 * rel(onset.speed, um_nast),
            offset.map(|c| c.speed)
        );
        assert!(onset.refined);
        assert!(
            rel(onset.speed, experiment).abs() < 0.10,
            "{alpha} deg: {onset:?}"
        );
        assert!(
            rel(onset.speed, um_nast).abs() < 0.03,
            "{alpha} deg: {onset:?}"
        );
        assert!(
            rel(f_hz, f_experiment).abs() < 0.05,
            "{alpha} deg: {onset:?}"
        );
        assert!(onset.speed < previous, "the onset must fall with the angle");
        previous = onset.speed;
    }
}

/// The assembled analytic Jacobians of the Pazy model as flown (massless sections with shared
/// lumped masses, the spanwise coefficients and the tip loss, gravity, airloads at 40 m/s and
/// 5°) equal complex-step Jacobians at a random state (theory.md §3.7), to round-off.
#[test]
fn jacobians_of_the_pazy_model_match_complex_step() {
    let deck = load(
        "pazy-wing.toml",
        &[
            "wing.aero.spanwise.enabled=true",
            "wing.aero.tip_loss.enabled=true",
            "gravity.enabled=true",
            "flight.speed=40",
            "flight.root_aoa_deg=5",
        ],
    );
    let model = deck.to_model().unwrap();
    let sys = flexwing::system::System::with_options(&model, &deck.system_options(true)).unwrap();
    assert!(sys.n_inflow() > 0);
    let n = sys.len();
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let x: Vec<f64> = (0..n).map(|_| 0.1 * uniform()).collect();
    let xd: Vec<f64> = (0..n).map(|_| uniform()).collect();
    let inputs = sys.operating_point().at_load(0.7);
    let (rel_a, rel_b) = common::jacobian_errors(&sys, &inputs, &x, &xd);
    assert!(rel_a < 1e-12 && rel_b < 1e-12, "{rel_a:e} {rel_b:e}");
}

// ---------------------------------------------------------------------------------------------
// The new deck fields: what they do, and errors naming file, field and problem.

const BASE: &str = r#"
[points]
a = [0.0, 0.0, 0.0]
b = [1.0, 0.0, 0.0]
c = [2.0, 0.0, 0.0]
[supports]
a = "clamped"
[members.wing]
points = ["a", "b", "c"]
elements = 2
b2 = [0.0, 1.0, 0.0]
[[members.wing.segment_sections]]
stiffness4 = [[1e6, 0, 0, 100], [0, 10, 0, 0], [0, 0, 20, 0], [100, 0, 0, 400]]
mu = 1.0
i11 = 0.01
i22 = 0.005
i33 = 0.005
[[members.wing.segment_sections]]
GJ = 5.0
EI2 = 10.0
EI3 = 200.0
mu = 0.5
i11 = 0.01
i22 = 0.005
i33 = 0.005
"#;

fn parse(text: &str) -> Result<Deck, DeckError> {
    deck::parse_str(text, "test.toml", &[])
}

fn expect_error(text: &str, field: &str, phrase: &str) {
    match parse(text) {
        Ok(_) => panic!("deck should be rejected ({field}: ...{phrase}...)"),
        Err(e) => {
            assert_eq!(e.file, "test.toml");
            assert_eq!(e.field, field, "wrong field in: {e}");
            assert!(e.message.contains(phrase), "message lacks `{phrase}`: {e}");
        }
    }
}

fn replaced(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "test setup: `{from}` not in BASE");
    BASE.replacen(from, to, 1)
}

/// Each segment gets its own section: segment 0 the 4x4 (inverse in rows 0, 3, 4, 5), segment
/// 1 the shorthand (1/GJ, 1/EI2, 1/EI3 on the diagonal).
#[test]
fn segment_sections_give_each_segment_its_section() {
    let model = parse(BASE).unwrap().to_model().unwrap();
    let s0 = model.elements[0].section.compliance;
    let s1 = model.elements[1].section.compliance;
    // 2x2 block of extension and in-plane bending: inverse of [[1e6, 100], [100, 400]].
    let det = 1e6 * 400.0 - 100.0 * 100.0;
    assert!((s0[(0, 0)] - 400.0 / det).abs() < 1e-15);
    assert!((s0[(0, 5)] + 100.0 / det).abs() < 1e-15);
    assert!((s0[(3, 3)] - 0.1).abs() < 1e-15);
    assert!((s0[(4, 4)] - 0.05).abs() < 1e-15);
    assert_eq!(s0[(1, 1)], 0.0);
    assert!((s1[(3, 3)] - 0.2).abs() < 1e-15);
    assert!((s1[(5, 5)] - 1.0 / 200.0).abs() < 1e-15);
    assert_eq!(model.elements[0].section.mass[(0, 0)], 1.0);
    assert_eq!(model.elements[1].section.mass[(0, 0)], 0.5);
}

#[test]
fn segment_sections_errors_name_the_field() {
    expect_error(
        &BASE.replacen(
            "[[members.wing.segment_sections]]\nGJ",
            "[members.wing.section]\nGJ",
            1,
        ),
        "members.wing.segment_sections",
        "not both",
    );
    let one = BASE
        .split("[[members.wing.segment_sections]]\nGJ")
        .next()
        .unwrap();
    expect_error(
        one,
        "members.wing.segment_sections",
        "3 points make 2 segments",
    );
    let none = BASE
        .split("[[members.wing.segment_sections]]")
        .next()
        .unwrap();
    expect_error(none, "members.wing.section", "required field is missing");
    expect_error(
        &replaced("mu = 0.5\n", ""),
        "members.wing.segment_sections[1].mu",
        "required field is missing",
    );
}

#[test]
fn stiffness4_errors_name_the_field() {
    expect_error(
        &replaced("[0, 0, 20, 0], [100", "[0, 0, 20], [100"),
        "members.wing.segment_sections[0].stiffness4",
        "4x4",
    );
    expect_error(
        &replaced("[100, 0, 0, 400]", "[101, 0, 0, 400]"),
        "members.wing.segment_sections[0].stiffness4[3][0]",
        "symmetric",
    );
    expect_error(
        &replaced("[100, 0, 0, 400]", "[100, 0, 0, 0.001]"),
        "members.wing.segment_sections[0].stiffness4",
        "not positive definite",
    );
    expect_error(
        &replaced("stiffness4 = [", "GJ = 1.0\nstiffness4 = ["),
        "members.wing.segment_sections[0].stiffness4",
        "cannot be combined with GJ",
    );
}

const MASSLESS: &str = r#"
[points]
a = [0.0, 0.0, 0.0]
b = [1.0, 0.0, 0.0]
c = [2.0, 0.0, 0.0]
[supports]
a = "clamped"
[members.wing]
points = ["a", "b", "c"]
elements = 2
b2 = [0.0, 1.0, 0.0]
[members.wing.section]
GJ = 5.0
EI2 = 10.0
EI3 = 200.0
massless = true
[[lumped_masses]]
point = "a"
mass = 1.0
inertia = [0.1, 0.1, 0.1]
smear = "shared"
[[lumped_masses]]
point = "b"
mass = 2.0
offset = [0.0, -0.1, 0.0]
inertia = [0.2, 0.2, 0.2]
smear = "shared"
[[lumped_masses]]
point = "c"
mass = 1.0
inertia = [0.1, 0.1, 0.1]
smear = "shared"
"#;

/// A massless section's elements carry only the lumped masses: "shared" splits each one
/// between the elements at its point, so each element holds half of b's and all of its other
/// end's (mu = (2/2 + 1) / 1 m = 2 kg/m), the total is 4 kg, and the first moment of b's
/// offset (-0.1 m along b2) appears in both.
#[test]
fn massless_sections_take_their_mass_from_shared_lumped_masses() {
    let model = parse(MASSLESS).unwrap().to_model().unwrap();
    assert_eq!(model.elements[0].section.mass, nalgebra::Matrix6::zeros());
    let m = model.element_masses();
    assert!((m[0][(0, 0)] - 2.0).abs() < 1e-12 && (m[1][(0, 0)] - 2.0).abs() < 1e-12);
    let total: f64 = m
        .iter()
        .zip(&model.elements)
        .map(|(m, e)| m[(0, 0)] * e.length)
        .sum();
    assert!((total - 4.0).abs() < 1e-12);
    // First moment per length: mu xi2 = (2/2 kg)(-0.1 m)/(1 m) = -0.1 kg in both elements;
    // the (5, 0) entry of M21 = (mu xi)~ (theory §2.3) is -mu xi2.
    for mm in &m {
        assert!((mm[(5, 0)] - 0.1).abs() < 1e-12, "{mm}");
    }
    // Without "shared", a's mass goes to the element starting there, b's to the next, c's to
    // the last (the element ending at c): element 1 gets 3 kg.
    let first = parse(&MASSLESS.replace("smear = \"shared\"\n", "")).unwrap();
    let m = first.to_model().unwrap().element_masses();
    assert!((m[0][(0, 0)] - 1.0).abs() < 1e-12 && (m[1][(0, 0)] - 3.0).abs() < 1e-12);
}

#[test]
fn massless_errors_name_the_field() {
    expect_error(
        &MASSLESS.replace("massless = true\n", "massless = true\nmu = 1.0\n"),
        "members.wing.section.mu",
        "massless section",
    );
    expect_error(
        &MASSLESS.replace("massless = true\n", "massless = true\ncg = [0.1, 0.0]\n"),
        "members.wing.section.cg",
        "massless section",
    );
    // Without a lumped mass at a or b the first element has no mass at all ...
    let without_a = MASSLESS.replacen(
        "[[lumped_masses]]\npoint = \"a\"\nmass = 1.0\ninertia = [0.1, 0.1, 0.1]\nsmear = \"shared\"\n",
        "",
        1,
    );
    let only_c = without_a.replacen(
        "[[lumped_masses]]\npoint = \"b\"\nmass = 2.0\noffset = [0.0, -0.1, 0.0]\ninertia = [0.2, 0.2, 0.2]\nsmear = \"shared\"\n",
        "",
        1,
    );
    expect_error(
        &only_c,
        "members.wing.section.massless",
        "gets no lumped mass",
    );
    // ... and a point mass without inertia leaves a singular mass matrix.
    let point_masses = MASSLESS
        .replace("inertia = [0.1, 0.1, 0.1]\n", "")
        .replace("inertia = [0.2, 0.2, 0.2]\n", "");
    expect_error(
        &point_masses,
        "members.wing.section.massless",
        "not positive definite",
    );
    expect_error(
        &MASSLESS.replacen("smear = \"shared\"", "smear = \"split\"", 1),
        "lumped_masses[0].smear",
        "shared",
    );
}

const AERO: &str = r#"
[points]
a = [0.0, 0.0, 0.0]
b = [1.0, 0.0, 0.0]
[supports]
a = "clamped"
[members.wing]
points = ["a", "b"]
elements = 4
b2 = [0.0, 1.0, 0.0]
[members.wing.section]
GJ = 5.0
EI2 = 10.0
EI3 = 200.0
mu = 0.5
i11 = 0.01
i22 = 0.005
i33 = 0.005
[members.wing.aero]
chord = 0.1
reference_axis = 0.44
[members.wing.aero.spanwise]
s = [0.0, 0.5, 1.0]
lift_slope = [6.0, 5.0, 2.0]
cm_alpha = [-0.06, -0.05, 0.04]
[flight]
density = 1.225
"#;

/// Each element's lift slope is the exact mean of the piecewise-linear table over it (the
/// table is linear on each element here, so the mean is the midpoint value), and its
/// aerodynamic centre is 0.25 - mean(cm_alpha)/mean(lift slope) (a moment slope about the
/// quarter chord is a shift of the aerodynamic centre: cm_c/4 = -cl (x_ac - 1/4)).
#[test]
fn spanwise_coefficients_are_element_means_and_shift_the_aerodynamic_centre() {
    let model = parse(AERO).unwrap().to_model().unwrap();
    let expect = [
        (5.75, -0.0575),
        (5.25, -0.0525),
        (4.25, -0.0275),
        (2.75, 0.0175),
    ];
    for (el, (cl, cm)) in model.elements.iter().zip(expect) {
        let af = el.aero.as_ref().unwrap();
        assert!((af.lift_slope - cl).abs() < 1e-12, "{}", af.lift_slope);
        assert!((af.aerodynamic_centre - (0.25 - cm / cl)).abs() < 1e-12);
    }
    // An element across a breakpoint: 2 elements of 0.5 m hold [6, 5] and [5, 2] exactly,
    // 3 elements of 1/3 m: the middle one spans the breakpoint 0.5, mean of the two lines.
    let model = parse(&AERO.replace("elements = 4", "elements = 3"))
        .unwrap()
        .to_model()
        .unwrap();
    let at = |s: f64| {
        if s <= 0.5 {
            6.0 - 2.0 * s
        } else {
            5.0 - 6.0 * (s - 0.5)
        }
    };
    let (a, b) = (1.0 / 3.0, 2.0 / 3.0);
    let mean =
        (0.5 * (at(a) + at(0.5)) * (0.5 - a) + 0.5 * (at(0.5) + at(b)) * (b - 0.5)) / (b - a);
    let af = model.elements[1].aero.as_ref().unwrap();
    assert!((af.lift_slope - mean).abs() < 1e-12);
    // Switched off, the member's own lift slope and aerodynamic centre stay.
    let off = parse(&AERO.replace("s = [0.0", "enabled = false\ns = [0.0"))
        .unwrap()
        .to_model()
        .unwrap();
    for el in &off.elements {
        let af = el.aero.as_ref().unwrap();
        assert_eq!(af.lift_slope, 2.0 * std::f64::consts::PI);
        assert_eq!(af.aerodynamic_centre, 0.25);
    }
}

/// The tip loss multiplies each element's lift slope by F = (2/π) arccos(exp(-π d/ℓ)), d the
/// distance from its midpoint to the tip (docs/deck.md).
#[test]
fn tip_loss_is_the_prandtl_type_factor_at_the_element_midpoint() {
    let text = AERO.replace(
        "[flight]",
        "[members.wing.aero.tip_loss]\ndecay_length = 0.2\n[flight]",
    );
    let model = parse(&text).unwrap().to_model().unwrap();
    let plain = parse(AERO).unwrap().to_model().unwrap();
    for (k, (el, p)) in model.elements.iter().zip(&plain.elements).enumerate() {
        let d = 1.0 - 0.25 * (k as f64 + 0.5);
        let f = 2.0 / std::f64::consts::PI * (-std::f64::consts::PI * d / 0.2).exp().acos();
        let (a, b) = (el.aero.as_ref().unwrap(), p.aero.as_ref().unwrap());
        assert!((a.lift_slope - f * b.lift_slope).abs() < 1e-12);
        assert_eq!(a.aerodynamic_centre, b.aerodynamic_centre);
    }
}

#[test]
fn spanwise_and_tip_loss_errors_name_the_field() {
    expect_error(
        &AERO.replace("s = [0.0, 0.5, 1.0]", "s = [0.0, 0.5, 0.9]"),
        "members.wing.aero.spanwise.s",
        "cover the member",
    );
    expect_error(
        &AERO.replace("s = [0.0, 0.5, 1.0]", "s = [0.0, 0.5, 0.5]"),
        "members.wing.aero.spanwise.s[2]",
        "strictly increasing",
    );
    expect_error(
        &AERO.replace("lift_slope = [6.0, 5.0, 2.0]", "lift_slope = [6.0, 5.0]"),
        "members.wing.aero.spanwise.lift_slope",
        "one value per station",
    );
    expect_error(
        &AERO.replace(
            "lift_slope = [6.0, 5.0, 2.0]",
            "lift_slope = [6.0, -5.0, 2.0]",
        ),
        "members.wing.aero.spanwise.lift_slope[1]",
        "between 0 and",
    );
    expect_error(
        &AERO.replace(
            "lift_slope = [6.0, 5.0, 2.0]",
            "lift_slope = [6.0, 0.0, 0.0]",
        ),
        "members.wing.aero.spanwise.lift_slope",
        "must be positive",
    );
    expect_error(
        &AERO.replace(
            "cm_alpha = [-0.06, -0.05, 0.04]",
            "cm_alpha = [-0.06, -0.05, 9.0]",
        ),
        "members.wing.aero.spanwise.cm_alpha",
        "outside the chord",
    );
    expect_error(
        &AERO.replace(
            "[flight]",
            "[members.wing.aero.tip_loss]\ndecay_length = -1.0\n[flight]",
        ),
        "members.wing.aero.tip_loss.decay_length",
        "positive length",
    );
    expect_error(
        &AERO.replace("s = [0.0", "sx = 1\ns = [0.0"),
        "members.wing.aero.spanwise.sx",
        "unknown field",
    );
}
