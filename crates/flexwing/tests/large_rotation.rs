//! Static solutions with rotations beyond a half turn (Wiener-Milenkovic |c| > 4), compared
//! with closed forms and with an independent shooting solution of the continuum rod equations
//! (`common/shooting.rs`, which has its own closed-form tests).
//!
//! Tolerances for every comparison: tip position within 0.1 % of the member length, tip
//! rotation within 1e-3 rad (angle of R_flexwing^T R_reference). Each case runs at two meshes
//! (64 and 128 elements) as separate tests, so a failure names its mesh. Why not 32: the
//! element is second-order accurate, and with a correct rotation treatment the 32-element
//! discretisation error alone is 1.1e-3 to 2.3e-3 L (or 1.1e-3 rad) in the 1.5- and 2-turn
//! cases and the large follower cases (measured against these references; it falls by 16x at
//! 128 elements), so a 32-element test would test the mesh, not the large-rotation handling.
//!
//! Units: the solver is unit-agnostic. The straight-beam cases are nondimensional (L = 1,
//! stiffnesses of order 1); the Bathe-Bolourchi bend is in inches and pounds (lb, in, lb in^2).

#[path = "common/shooting.rs"]
mod shooting;

use std::f64::consts::PI;
use std::sync::OnceLock;

use flexwing::prelude::*;
use flexwing::rotation;
use nalgebra::{Matrix3, Vector3};
use shooting::{Rod, Settings, Solution, TipLoad};

/// Tip position tolerance, fraction of the member length.
const POSITION_TOL: f64 = 1e-3;
/// Tip rotation tolerance [rad].
const ROTATION_TOL: f64 = 1e-3;

/// Active rotation (a-components) of a node, from its flexwing rotation parameters: the
/// rotation that carries the undeformed section frame into the deformed one.
///
/// The ONLY place that knows the library's rotation convention (rotation.rs / theory §1.2-1.3:
/// the node state holds WM parameters c, `C(c)` is the passive matrix and C^aB = C^T C^ab, so
/// C^T is the active rotation; `c_matrix` is valid in either chart). Adapt here if the
/// parameterisation changes (before the chart-switch fix the state was an unbounded theta and
/// this read `c_matrix(&rescale(theta)).transpose()`).
fn node_rotation(theta: &Vector3<f64>) -> Matrix3<f64> {
    rotation::c_matrix(theta).transpose()
}

/// Tip of a flexwing solution.
struct FlexTip {
    position: Vector3<f64>,
    rotation: Matrix3<f64>,
}

/// Parse the deck, solve the static problem with the deck's solver settings, and return the
/// deformed position and active rotation of the point named `tip`.
fn flexwing_tip(text: &str) -> FlexTip {
    let deck = deck::parse_str(text, "large_rotation.toml", &[]).unwrap_or_else(|e| panic!("{e}"));
    let model = deck.to_model().unwrap();
    let system = System::with_options(&model, &deck.system_options(false)).unwrap();
    let solution = static_solve::solve(&system, &deck.steady_params(), None)
        .unwrap_or_else(|e| panic!("flexwing static solve failed: {e:?}"));
    let tip = model.node_by_name("tip").unwrap();
    let state = system.node_state(&solution.x, tip);
    FlexTip {
        position: model.nodes[tip].position + state.u,
        rotation: node_rotation(&state.theta),
    }
}

/// Angle [0, pi] between two rotations.
fn rotation_error(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    shooting::rotation_angle(&(a.transpose() * b))
}

/// Accumulated rotation angle [deg] of a continuously tracked unit quaternion (above 180 once
/// the rotation has passed a half turn, i.e. WM |c| > 4).
fn rotation_degrees(q: &nalgebra::Quaternion<f64>) -> f64 {
    2.0 * q.w.clamp(-1.0, 1.0).acos().to_degrees()
}

/// Assert the flexwing tip against the reference; prints the errors either way.
fn assert_tip(
    case: &str,
    elements: usize,
    length: f64,
    flex: &FlexTip,
    position: &Vector3<f64>,
    rot: &Matrix3<f64>,
) {
    let e_pos = (flex.position - position).norm() / length;
    let e_rot = rotation_error(&flex.rotation, rot);
    println!(
        "{case} [{elements} el]: tip error / L = {e_pos:.3e}, rotation error = {e_rot:.3e} rad; \
         flexwing tip {:?}, reference {:?}",
        flex.position.as_slice(),
        position.as_slice()
    );
    assert!(
        e_pos < POSITION_TOL && e_rot < ROTATION_TOL,
        "{case} [{elements} elements]: tip position error {e_pos:.3e} L (tol {POSITION_TOL:e}), \
         rotation error {e_rot:.3e} rad (tol {ROTATION_TOL:e}); flexwing tip {}, reference {}",
        flex.position,
        position
    );
}

/// Shooting settings used for every reference (RK4 with 4000 steps: the step-halving change of
/// the tip is < 1e-12 L, see the shooting module's tests).
fn reference_settings(load_steps: usize) -> Settings {
    Settings {
        rk_steps: 4000,
        load_steps,
        ..Settings::default()
    }
}

/// `[members.beam.section]` body with the given stiffnesses and dummy (positive) inertia:
/// static solutions do not depend on it.
fn section(entries: &str) -> String {
    format!("{entries}\nmu = 1.0\ni11 = 0.02\ni22 = 0.01\ni33 = 0.01\n")
}

/// Straight cantilever of unit length along a1 (b2 = a2), clamped at `root`, free at `tip`,
/// with the section stiffness lines and the point-load tables given.
fn straight_deck(elements: usize, stiffness: &str, loads: &str, load_steps: usize) -> String {
    format!(
        r#"title = "straight unit cantilever"
[points]
root = [0.0, 0.0, 0.0]
tip = [1.0, 0.0, 0.0]
[supports]
root = "clamped"
[members.beam]
points = ["root", "tip"]
elements = {elements}
b2 = [0.0, 1.0, 0.0]
[members.beam.section]
{section}
{loads}
[solver]
load_steps = {load_steps}
"#,
        section = section(stiffness)
    )
}

fn vec_toml(v: &Vector3<f64>) -> String {
    format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2])
}

fn tip_load_toml(load: &TipLoad) -> String {
    format!(
        "[[point_loads]]\npoint = \"tip\"\nforce = {}\nmoment = {}\nfollower = {}\n",
        vec_toml(&load.force),
        vec_toml(&load.moment),
        load.follower
    )
}

/// (a) Straight cantilever under a tip moment with torsion and bending components.
mod a_torsion_and_bending {
    use super::*;

    // Section: GJ = 1, EI2 = EI3 = 2 (transversely isotropic, so the dead-moment case has the
    // closed-form helix of shooting.rs `torsion_and_bending_moment_gives_the_closed_form_helix`),
    // inextensible and shear-rigid (EA, GA rigid, the deck default).
    const GJ: f64 = 1.0;
    const EI: f64 = 2.0;

    fn stiffness() -> String {
        format!("GJ = {GJ:?}\nEI2 = {EI:?}\nEI3 = {EI:?}")
    }

    fn rod() -> Rod {
        Rod::uncoupled(1.0, [None, None, None, Some(GJ), Some(EI), Some(EI)])
    }

    /// Large dead moment: torsion 2 about a1 and bending 7 about a3. The section rotation
    /// passes a half turn (shooting tip quaternion scalar part < 0, i.e. WM |c| > 4).
    fn large() -> TipLoad {
        TipLoad::dead(Vector3::zeros(), Vector3::new(2.0, 0.0, 7.0))
    }

    /// Control: the same moment direction at 0.3 of its size (rotation well below a half turn).
    fn control() -> TipLoad {
        TipLoad::dead(Vector3::zeros(), Vector3::new(0.6, 0.0, 2.1))
    }

    /// Follower moment (tip section components) on an anisotropic section GJ = 1, EI2 = 1.5,
    /// EI3 = 4: torsion 2.5 and flatwise bending 6 about B2, past a half turn.
    fn follower() -> TipLoad {
        TipLoad::follower(Vector3::zeros(), Vector3::new(2.5, 6.0, 0.0))
    }

    fn follower_rod() -> Rod {
        Rod::uncoupled(1.0, [None, None, None, Some(1.0), Some(1.5), Some(4.0)])
    }

    fn reference(which: usize) -> &'static Solution {
        static REFS: [OnceLock<Solution>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
        REFS[which].get_or_init(|| {
            let (r, l) = match which {
                0 => (rod(), large()),
                1 => (rod(), control()),
                _ => (follower_rod(), follower()),
            };
            shooting::solve(&r, &l, &reference_settings(16)).unwrap()
        })
    }

    /// Closed-form helix (shooting.rs test): R(L) = exp(L m~/EI) exp(L (1/GJ - 1/EI) m1 e1~),
    /// r(L) = int_0^L exp(t m~/EI) dt e1.
    fn helix(load: &TipLoad) -> (Vector3<f64>, Matrix3<f64>) {
        let w = load.moment / EI;
        let rot = shooting::so3_exp(&w)
            * shooting::so3_exp(&Vector3::new(
                (1.0 / GJ - 1.0 / EI) * load.moment[0],
                0.0,
                0.0,
            ));
        let arc = Rod { k0: w, ..rod() };
        (arc.undeformed(1.0).0, rot)
    }

    fn run(which: usize, elements: usize) {
        let (rod, load, stiff, name) = match which {
            0 => (
                rod(),
                large(),
                stiffness(),
                "(a) dead torsion+bending moment, large",
            ),
            1 => (
                rod(),
                control(),
                stiffness(),
                "(a) dead torsion+bending moment, control",
            ),
            _ => (
                follower_rod(),
                follower(),
                "GJ = 1.0\nEI2 = 1.5\nEI3 = 4.0".to_string(),
                "(a) follower torsion+bending moment, large",
            ),
        };
        let reference = reference(which);
        // The case really is beyond (or, for the control, below) a half turn at the tip.
        let q = reference.deformation_quaternion(&rod);
        println!(
            "{name}: reference tip deformation rotation {:.1} deg",
            rotation_degrees(&q)
        );
        if which == 1 {
            assert!(q.w > 0.5, "{q}");
        } else {
            assert!(q.w < -0.2, "{q}");
        }
        if which < 2 {
            // The shooting reference agrees with the closed form (to 1e-9 L).
            let (p, r) = helix(&load);
            assert!((reference.tip_position - p).norm() < 1e-9);
            assert!((reference.tip_frame - r).norm() < 1e-9);
        }
        // 16 load steps: at most about 0.1 turn of the tip per step.
        let flex = flexwing_tip(&straight_deck(elements, &stiff, &tip_load_toml(&load), 16));
        assert_tip(
            name,
            elements,
            1.0,
            &flex,
            &reference.tip_position,
            &reference.tip_rotation(&rod),
        );
    }

    #[test]
    fn large_dead_moment_64() {
        run(0, 64);
    }
    #[test]
    fn large_dead_moment_128() {
        run(0, 128);
    }
    #[test]
    fn control_dead_moment_64() {
        run(1, 64);
    }
    #[test]
    fn control_dead_moment_128() {
        run(1, 128);
    }
    #[test]
    fn large_follower_moment_64() {
        run(2, 64);
    }
    #[test]
    fn large_follower_moment_128() {
        run(2, 128);
    }
}

/// (b) The 45-degree bend of Bathe & Bolourchi (1979).
///
/// Geometry: radius 100 in, 45-degree arc (length 25 pi in) in the horizontal a1-a2 plane,
/// starting at the origin along a1 and curving toward a2 (k3 = 1/100 per in, b2 = a2,
/// b3 = a3), clamped at the root, tip load along a3 (out of plane).
///
/// Section: 1 in x 1 in square, E = 1e7 psi, G = E/2 (nu = 0): EA = 1e7 lb, EI2 = EI3 =
/// 1e7/12 lb in^2, shear GA2 = GA3 = (5/6) G A = 4.1667e6 lb (Timoshenko shear coefficient 5/6
/// of a rectangle, as in the OpenFAST BeamDyn r-test of this benchmark), and GJ = G J with the
/// Saint-Venant torsion constant of a square J = 0.1406 a^4 (Timoshenko & Goodier), GJ =
/// 7.03e5 lb in^2: the physically right constant for a solid square (GXBeam's and BeamDyn's
/// examples of this benchmark use the polar moment a^4/6, GJ = 8.333e5, instead; the value of
/// the 1979 paper is not restated in the sources at hand). The flexwing model and the shooting
/// reference use the same data, so the strict comparison does not depend on the choice; the
/// published 600 lb tip displacement is a looser check (see below).
mod b_bathe_bolourchi_bend {
    use super::*;

    const RADIUS: f64 = 100.0;
    const EA: f64 = 1.0e7;
    const GA: f64 = 5.0 / 6.0 * 5.0e6;
    const GJ: f64 = 0.1406 * 5.0e6;
    const EI: f64 = 1.0e7 / 12.0;

    fn length() -> f64 {
        RADIUS * PI / 4.0
    }

    fn rod() -> Rod {
        let mut r = Rod::uncoupled(
            length(),
            [Some(EA), Some(GA), Some(GA), Some(GJ), Some(EI), Some(EI)],
        );
        r.k0 = Vector3::new(0.0, 0.0, 1.0 / RADIUS);
        r
    }

    fn deck(elements: usize, load: &TipLoad, load_steps: usize) -> String {
        let (tip, _) = rod().undeformed(length());
        format!(
            r#"title = "Bathe-Bolourchi 45-degree bend (in, lb)"
[points]
root = [0.0, 0.0, 0.0]
tip = {tip}
[supports]
root = "clamped"
[members.beam]
points = ["root", "tip"]
elements = {elements}
b2 = [0.0, 1.0, 0.0]
curvature = [0.0, 0.0, {k3:?}]
tangent = [1.0, 0.0, 0.0]
length = {length:?}
[members.beam.section]
{section}
{loads}
[solver]
load_steps = {load_steps}
"#,
            tip = vec_toml(&tip),
            k3 = 1.0 / RADIUS,
            length = length(),
            section = section(&format!(
                "EA = {EA:?}\nGA2 = {GA:?}\nGA3 = {GA:?}\nGJ = {GJ:?}\nEI2 = {EI:?}\nEI3 = {EI:?}"
            )),
            loads = tip_load_toml(load)
        )
    }

    /// Load cases: (tip load along a3 / B3 [lb], follower, load steps).
    const CASES: [(f64, bool, usize); 5] = [
        (300.0, false, 6),
        (450.0, false, 8),
        (600.0, false, 10),
        (2100.0, true, 30),
        (2700.0, true, 40),
    ];

    fn reference(case: usize) -> &'static Solution {
        static REFS: [OnceLock<Solution>; 5] = [
            OnceLock::new(),
            OnceLock::new(),
            OnceLock::new(),
            OnceLock::new(),
            OnceLock::new(),
        ];
        REFS[case].get_or_init(|| {
            let (p, follower, steps) = CASES[case];
            shooting::solve(&rod(), &load(p, follower), &reference_settings(steps)).unwrap()
        })
    }

    fn load(p: f64, follower: bool) -> TipLoad {
        let f = Vector3::new(0.0, 0.0, p);
        if follower {
            TipLoad::follower(f, Vector3::zeros())
        } else {
            TipLoad::dead(f, Vector3::zeros())
        }
    }

    #[test]
    fn shooting_reference_agrees_with_bathe_bolourchi_at_600_lb() {
        // Looser sanity check of the reference model and data. Bathe & Bolourchi (1979), 600 lb
        // dead load: tip displacement (-23.5, -13.4, 53.4) in (along the root tangent, in-plane
        // toward the centre of the arc, out of plane), as quoted by the OpenFAST r-test
        // `bd_curved_beam` README (their axes: (-13.4, 53.4, -23.5)) and the GXBeam curved-beam
        // example. Their value is an 8-element FE result printed to 0.1 in, with section data
        // not fully stated (GJ); with J = a^4/6 instead of 0.1406 a^4 the tip moves by 0.26 in
        // here. Hence 0.5 in (0.64 % of L) for this check only.
        let (tip0, _) = rod().undeformed(length());
        let u = reference(2).tip_position - tip0;
        let published = Vector3::new(-23.5, -13.4, 53.4);
        println!(
            "(b) 600 lb dead: shooting u = {:?}, Bathe-Bolourchi {:?}",
            u.as_slice(),
            published.as_slice()
        );
        assert!((u - published).amax() < 0.5, "{u} vs {published}");
    }

    fn run(case: usize, elements: usize) {
        let (p, follower, steps) = CASES[case];
        let reference = reference(case);
        println!(
            "(b) {p} lb: reference tip deformation rotation {:.1} deg",
            rotation_degrees(&reference.deformation_quaternion(&rod()))
        );
        let flex = flexwing_tip(&deck(elements, &load(p, follower), steps));
        let name = format!(
            "(b) 45-degree bend, {} tip load {p} lb",
            if follower { "follower" } else { "dead" }
        );
        assert_tip(
            &name,
            elements,
            length(),
            &flex,
            &reference.tip_position,
            &reference.tip_rotation(&rod()),
        );
    }

    #[test]
    fn dead_300_lb_64() {
        run(0, 64);
    }
    #[test]
    fn dead_300_lb_128() {
        run(0, 128);
    }
    #[test]
    fn dead_450_lb_64() {
        run(1, 64);
    }
    #[test]
    fn dead_450_lb_128() {
        run(1, 128);
    }
    #[test]
    fn dead_600_lb_64() {
        run(2, 64);
    }
    #[test]
    fn dead_600_lb_128() {
        run(2, 128);
    }
    // The follower cases use 128 and 256 elements: at 64 the discretisation error alone is
    // 1.13e-3 rad at 2700 lb (5.5e-4 L, falling 4x per mesh halving), above the rotation tolerance.
    #[test]
    fn follower_2100_lb_128() {
        run(3, 128);
    }
    #[test]
    fn follower_2100_lb_256() {
        run(3, 256);
    }
    #[test]
    fn follower_2700_lb_128() {
        run(4, 128);
    }
    #[test]
    fn follower_2700_lb_256() {
        run(4, 256);
    }
}

/// (c) A straight cantilever rolled through whole turns by a tip moment (closed forms).
mod c_whole_turns {
    use super::*;

    // Unit length, GJ = 1, EI2 = 3, EI3 = 2, inextensible and shear-rigid.
    const GJ: f64 = 1.0;
    const EI3: f64 = 2.0;

    fn stiffness() -> String {
        format!("GJ = {GJ:?}\nEI2 = 3.0\nEI3 = {EI3:?}")
    }

    /// Tip moment M = turns 2 pi EI3 / L about a3: the beam rolls into a circle of radius
    /// rho = EI3/M = L / (turns 2 pi) toward a2. Closed form: tip (rho sin phi, rho (1 - cos phi),
    /// 0), tip rotation exp(phi a3~), phi = turns 2 pi. For two turns the tip is back at the root
    /// and the rotation is 4 pi (identity).
    fn bending(turns: f64, elements: usize, load_steps: usize) {
        let phi = 2.0 * PI * turns;
        let m = phi * EI3;
        let rho = 1.0 / phi;
        let tip = Vector3::new(rho * phi.sin(), rho * (1.0 - phi.cos()), 0.0);
        let rot = shooting::so3_exp(&Vector3::new(0.0, 0.0, phi));
        let load = TipLoad::dead(Vector3::zeros(), Vector3::new(0.0, 0.0, m));
        let flex = flexwing_tip(&straight_deck(
            elements,
            &stiffness(),
            &tip_load_toml(&load),
            load_steps,
        ));
        assert_tip(
            &format!("(c) bending moment, {turns} turns"),
            elements,
            1.0,
            &flex,
            &tip,
            &rot,
        );
    }

    /// Tip torque T = turns 2 pi GJ / L about a1. Closed form: twist phi = T L / GJ, the tip
    /// stays at (L, 0, 0), tip rotation exp(phi a1~).
    fn torsion(turns: f64, elements: usize, load_steps: usize) {
        let phi = 2.0 * PI * turns;
        let load = TipLoad::dead(Vector3::zeros(), Vector3::new(phi * GJ, 0.0, 0.0));
        let flex = flexwing_tip(&straight_deck(
            elements,
            &stiffness(),
            &tip_load_toml(&load),
            load_steps,
        ));
        assert_tip(
            &format!("(c) torque, {turns} turns"),
            elements,
            1.0,
            &flex,
            &Vector3::x(),
            &shooting::so3_exp(&Vector3::new(phi, 0.0, 0.0)),
        );
    }

    // Load steps: 8 per turn (an eighth of a turn of the tip per step).
    #[test]
    fn bending_three_quarter_turn_64() {
        bending(0.75, 64, 6);
    }
    #[test]
    fn bending_three_quarter_turn_128() {
        bending(0.75, 128, 6);
    }
    #[test]
    fn bending_one_and_a_half_turns_64() {
        bending(1.5, 64, 12);
    }
    #[test]
    fn bending_one_and_a_half_turns_128() {
        bending(1.5, 128, 12);
    }
    #[test]
    fn bending_two_turns_64() {
        bending(2.0, 64, 16);
    }
    #[test]
    fn bending_two_turns_128() {
        bending(2.0, 128, 16);
    }
    #[test]
    fn torsion_three_quarter_turn_64() {
        torsion(0.75, 64, 6);
    }
    #[test]
    fn torsion_three_quarter_turn_128() {
        torsion(0.75, 128, 6);
    }
    #[test]
    fn torsion_one_and_a_half_turns_64() {
        torsion(1.5, 64, 12);
    }
    #[test]
    fn torsion_one_and_a_half_turns_128() {
        torsion(1.5, 128, 12);
    }
    #[test]
    fn torsion_two_turns_64() {
        torsion(2.0, 64, 16);
    }
    #[test]
    fn torsion_two_turns_128() {
        torsion(2.0, 128, 16);
    }
}
