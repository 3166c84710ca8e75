//! The complete free-flying aircraft (issue 9): trim, flight dynamics, symmetry, invariance,
//! analytic Jacobians of the new terms.

mod common;

use flexwing::flight::{FlightModeKind, FreeFlight};
use flexwing::prelude::*;
use flexwing::trim::TrimSolution;
use nalgebra::{Matrix3, Rotation3, Vector3};

use common::aircraft;

fn trimmed(model: &Model) -> (FreeFlight, TrimSolution) {
    let ff = FreeFlight::new(model, &SystemOptions::default()).unwrap();
    let inputs = ff.trim_system.operating_point().clone();
    let t = ff.trim(&inputs, &SteadyParams::default(), None).unwrap();
    (ff, t)
}

/// Every lifting member quasi-steady (no Peters inflow states).
const QUASI_STEADY: [&str; 4] = [
    "members.left_wing.aero.inflow_states=0",
    "members.right_wing.aero.inflow_states=0",
    "members.htail.aero.inflow_states=0",
    "members.vtail.aero.inflow_states=0",
];

/// Phugoid and short period (ω_n, ζ) of the trimmed free aircraft.
fn flight_pairs(ff: &FreeFlight, t: &TrimSolution) -> [f64; 4] {
    let modes = ff.flight_modes(t, 40).unwrap();
    let get = |k| {
        let m = flexwing::flight::first_of(&modes, k).unwrap();
        [m.frequency_rad_s, m.damping_ratio]
    };
    let (ph, sp) = (
        get(FlightModeKind::Phugoid),
        get(FlightModeKind::ShortPeriod),
    );
    [ph[0], ph[1], sp[0], sp[1]]
}

#[test]
fn free_flight_of_the_stiff_aircraft_is_the_rigid_aircraft() {
    // The proof of the free-flight formulation (issue 9, Table 4): the nearly rigid aircraft
    // (x1e4), quasi-steady airloads, trimmed and linearised as a free beam assembly, against the
    // independent rigid-body model of flexwing::aircraft::rigid (body-axis equations about the
    // c.g., the same section loads, apparent mass as a mass matrix; no beam, no state layout).
    use flexwing::aircraft::rigid::{self, Airloads, ConsistentOptions, SteadyFlight, TrimSetup};
    let mut gaps = Vec::new();
    for sf in ["1e4", "1e5"] {
        let mut sets = vec![format!("structure.stiffness_factor={sf}")];
        sets.extend(QUASI_STEADY.iter().map(|s| s.to_string()));
        let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
        let model = aircraft(&refs);
        let (ff, t) = trimmed(&model);
        let setup = TrimSetup::by_name(&model, "elevator", "thrust").unwrap();
        let flight = SteadyFlight::from_model(&model);
        let rt = rigid::rigid_trim_with(&model, &flight, &setup, Airloads::QuasiSteady).unwrap();
        // The same trim: attitude, elevator and thrust to 1e-4 (the residual flexibility).
        let elevator = model.control_by_name("elevator").unwrap();
        let thrust = model.control_by_name("thrust").unwrap();
        assert!(
            (t.pitch - rt.alpha).abs() < 1e-4 * rt.alpha,
            "{} {}",
            t.pitch,
            rt.alpha
        );
        assert!((t.controls[elevator] - rt.elevator).abs() < 1e-4 * rt.elevator.abs());
        assert!((t.controls[thrust] - rt.thrust).abs() < 1e-4 * rt.thrust);
        let c = rigid::consistent_longitudinal(&model, &rt, &ConsistentOptions::default()).unwrap();
        let reference = [
            c.phugoid.omega_n,
            c.phugoid.zeta,
            c.short_period.omega_n,
            c.short_period.zeta,
        ];
        let full = flight_pairs(&ff, &t);
        let gap = (0..4)
            .map(|k| ((full[k] - reference[k]) / reference[k]).abs())
            .fold(0.0f64, f64::max);
        // The issue asks for 2 %; the two agree to 0.1 %.
        assert!(gap < 1e-3, "x{sf}: full {full:?} vs rigid {reference:?}");
        gaps.push(gap);
    }
    // What is left is the residual flexibility: ten times stiffer, several times closer.
    assert!(gaps[1] < 0.3 * gaps[0], "{gaps:?}");
}

#[test]
fn the_symmetric_trim_has_no_side_force_roll_or_yaw() {
    for sf in ["1e4", "1"] {
        let model = aircraft(&[&format!("structure.stiffness_factor={sf}")]);
        let (ff, t) = trimmed(&model);
        let side = model.control_by_name("side_force").unwrap();
        // Exact symmetry: the lateral trim force, the roll and the yaw vanish to round-off.
        assert!(
            t.controls[side].abs() < 1e-9,
            "side force {}",
            t.controls[side]
        );
        assert!(
            t.attitude[1].abs() < 1e-12 && t.attitude[2].abs() < 1e-12,
            "{:?}",
            t.attitude
        );
        // The two wing tips mirror each other.
        let s = &ff.trim_system;
        let l = s
            .node_state(&t.steady.x, model.node_by_name("left_tip").unwrap())
            .u;
        let r = s
            .node_state(&t.steady.x, model.node_by_name("right_tip").unwrap())
            .u;
        assert!(
            (l[0] + r[0]).abs() < 1e-9 && (l[1] - r[1]).abs() < 1e-9 && (l[2] - r[2]).abs() < 1e-9
        );
        // The trim converged to the Newton tolerance at full load.
        assert!(t.steady.residual_norm < 1e-9);
    }
}

#[test]
fn the_flexible_aircraft_needs_more_angle_of_attack_than_the_rigid_one() {
    // Paper, Fig. 10 and its text: the bent wing tilts its lift inward, so the flexible aircraft
    // trims at a larger angle; the tip rises several metres at 25 m/s (Fig. 11).
    let (_, rigid) = trimmed(&aircraft(&["structure.stiffness_factor=1e4"]));
    let model = aircraft(&[]);
    let (ff, flexible) = trimmed(&model);
    assert!(flexible.angle_of_attack > rigid.angle_of_attack + 0.01);
    let tip = ff.point(&model, &flexible).tip_displacement.unwrap();
    assert!(tip[2] > 3.0, "tip rise {tip:?}");
}

/// The model rigidly moved: every point turned by `r` about the origin and shifted by `shift`,
/// frames, force directions and the flight velocity turned with it.
fn moved(model: &Model, r: &Matrix3<f64>, shift: Vector3<f64>) -> Model {
    let mut m = model.clone();
    for n in &mut m.nodes {
        n.position = r * n.position + shift;
    }
    for e in &mut m.elements {
        e.midpoint = r * e.midpoint + shift;
        e.c_ab = r * e.c_ab;
    }
    for lm in &mut m.lumped_masses {
        lm.offset = r * lm.offset;
        lm.inertia = r * lm.inertia * r.transpose();
    }
    for c in &mut m.controls {
        if let flexwing::model::ControlKind::Force { direction, .. } = &mut c.kind {
            *direction = r * *direction;
        }
    }
    m.frame.velocity = r * m.frame.velocity;
    m
}

#[test]
fn moving_or_yawing_the_whole_aircraft_changes_no_result() {
    let model = aircraft(&[]);
    let (ff0, t0) = trimmed(&model);
    let modes0 = ff0.flight_modes(&t0, 40).unwrap();
    let yaw = *Rotation3::from_axis_angle(&Vector3::z_axis(), 0.6).matrix();
    for (r, shift) in [
        (Matrix3::identity(), Vector3::new(3.0, -7.0, 2.0)),
        (yaw, Vector3::new(-1.0, 4.0, 0.5)),
    ] {
        let m = moved(&model, &r, shift);
        let (ff, t) = trimmed(&m);
        for (a, b) in t.controls.iter().zip(&t0.controls) {
            assert!(
                (a - b).abs() < 1e-8 * (1.0 + b.abs()),
                "controls {:?} vs {:?}",
                t.controls,
                t0.controls
            );
        }
        // The attitude turns with the aircraft: same rotation angle.
        assert!((t.attitude.norm() - t0.attitude.norm()).abs() < 1e-10);
        let modes = ff.flight_modes(&t, 40).unwrap();
        for kind in [
            FlightModeKind::Phugoid,
            FlightModeKind::DutchRoll,
            FlightModeKind::Spiral,
        ] {
            let a = flexwing::flight::first_of(&modes, kind).unwrap().eigenvalue;
            let b = flexwing::flight::first_of(&modes0, kind)
                .unwrap()
                .eigenvalue;
            assert!(
                (a - b).norm() < 1e-7 * (1.0 + b.norm()),
                "{kind:?}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn the_free_spectrum_has_three_neutral_motions_and_no_false_instability() {
    // Formulation A (theory.md §4.2): the free-free system has the three rigid translations as
    // exact null vectors; heading forms a Jordan chain with the side translation (a defective
    // zero root: no fourth eigenvector). Every zero root is reported as neutral.
    for sf in ["1e4", "1"] {
        let model = aircraft(&[&format!("structure.stiffness_factor={sf}")]);
        let (ff, t) = trimmed(&model);
        let modes = ff.flight_modes(&t, 40).unwrap();
        let neutral: Vec<_> = modes
            .iter()
            .filter(|m| m.name == FlightModeKind::Neutral)
            .collect();
        assert_eq!(neutral.len(), 3, "stiffness x{sf}: {neutral:?}");
        assert!(neutral.iter().all(|m| m.damping_ratio == 0.0));
        // The translations are exact null vectors of A (|s| ~ 1e-15 computed); the heading's
        // defective double root splits by rounding to O(sqrt(eps)) (8e-8 i seen at x1e4), still
        // far below every flight root (the spiral, the slowest, is at 1.7e-3).
        assert!(
            neutral.iter().all(|m| m.frequency_rad_s < 1e-6),
            "{neutral:?}"
        );
        for kind in [
            FlightModeKind::Phugoid,
            FlightModeKind::DutchRoll,
            FlightModeKind::Spiral,
        ] {
            assert!(
                flexwing::flight::first_of(&modes, kind).is_some(),
                "x{sf}: no {kind:?}"
            );
        }
    }
}

#[test]
fn the_split_zero_root_is_never_the_spiral() {
    // The stiffened (x5) aircraft at 27.5-32.5 m/s: the defective zero root comes out of the
    // Krylov search split by up to 5e-5 rad/s, which a neutral threshold of 1e-5 once filed as
    // the spiral (Fig. 13 drew -2.7e-5 at 30 m/s instead of +0.0158). Three neutral roots, and a
    // spiral of the size the corrected run gives (+0.0236, +0.0158, +0.0097; unstable, slow).
    let model = aircraft(&["structure.stiffness_factor=5"]);
    let ff = FreeFlight::new(&model, &SystemOptions::default()).unwrap();
    let inputs = ff.trim_system.operating_point().clone();
    for (speed, spiral) in [(27.5, 0.0236), (30.0, 0.0158), (32.5, 0.0097)] {
        let t = ff
            .trim(&inputs.at_speed(speed), &SteadyParams::default(), None)
            .unwrap();
        let modes = ff.flight_modes(&t, 40).unwrap();
        let neutral = modes
            .iter()
            .filter(|m| m.name == FlightModeKind::Neutral)
            .count();
        assert_eq!(neutral, 3, "{speed} m/s");
        let s = flexwing::flight::first_of(&modes, FlightModeKind::Spiral)
            .unwrap()
            .eigenvalue;
        assert!(
            (s.re - spiral).abs() < 5e-4 && s.im.abs() < 1e-9,
            "{speed} m/s: spiral {s}"
        );
    }
}

#[test]
fn trim_and_dynamics_jacobians_match_complex_step() {
    // The new terms (control equations, trim rows, the follower thrust and the dead side force,
    // the elevator flap in the tail airloads, the free nodes) at a perturbed trimmed state.
    let model = aircraft(&[]);
    let (ff, t) = trimmed(&model);
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for system in [&ff.trim_system, &ff.dynamics] {
        let n = system.len();
        let x: Vec<f64> = t.steady.x.iter().map(|v| v + 0.05 * uniform()).collect();
        let xd: Vec<f64> = (0..n).map(|_| 0.1 * uniform()).collect();
        let mut inputs = t.inputs.at_load(0.8);
        inputs.controls = inputs
            .controls
            .iter()
            .map(|c| c + 0.3 * uniform())
            .collect();
        let (rel_a, rel_b) = common::jacobian_errors(system, &inputs, &x, &xd);
        assert!(rel_a < 1e-12 && rel_b < 1e-12, "{rel_a:e} {rel_b:e}");
    }
}

#[test]
fn a_trim_that_cannot_converge_says_so() {
    // At 2 m/s the wing would need far more lift than it has (a trim angle beyond any
    // sensible range): the trim fails and says which condition it could not meet.
    let model = aircraft(&[]);
    let ff = FreeFlight::new(&model, &SystemOptions::default()).unwrap();
    let inputs = ff.trim_system.operating_point().at_speed(2.0);
    let params = SteadyParams {
        max_halvings: 3,
        ..Default::default()
    };
    let err = ff.trim(&inputs, &params, None).unwrap_err();
    // Newton finds a "trim" hanging nose-up at 90 deg on a huge elevator: outside the models, so
    // an error, not an answer.
    assert!(matches!(err, SolveError::TrimFailed { .. }), "{err}");
    assert!(err.to_string().contains("angle of attack"), "{err}");
}

/// The shipped aircraft with a rudder (a flap on the fin) as the lateral trim control and the
/// payload `offset` m to starboard.
fn asymmetric(offset: f64) -> Model {
    asymmetric_with(offset, &[])
}

/// [`asymmetric`] with `--set` overrides.
fn asymmetric_with(offset: f64, sets: &[String]) -> Model {
    let text = deck::PATIL_AIRCRAFT
        .replace(
            r#"controls = ["thrust", "elevator", "side_force"]"#,
            r#"controls = ["thrust", "elevator", "rudder"]"#,
        )
        .replace(
            "inertia = [200.0, 200.0, 200.0]",
            &format!("offset = [{offset}, 0.0, 0.0]\ninertia = [200.0, 200.0, 200.0]"),
        )
        + "\n[controls.rudder]\nkind = \"flap\"\nmembers = [\"vtail\"]\ncl_delta = 2.5\ncm_delta = -0.35\ncd_delta = 0.15\n";
    deck::read_str(&text, "asymmetric.toml", sets)
        .unwrap()
        .to_model()
        .unwrap()
}

#[test]
fn an_asymmetric_aircraft_trims_with_its_rudder_and_mirrors() {
    // Payload 0.3 m to starboard: the lateral trim (side force, roll and yaw moments) is met by
    // bank, sideslip and rudder. Mirroring the offset mirrors the trim: rudder, bank and yaw
    // change sign, elevator and thrust do not (an exact symmetry of the equations).
    let (_, right) = trimmed(&asymmetric(0.3));
    let (_, left) = trimmed(&asymmetric(-0.3));
    let model = asymmetric(0.3);
    let rudder = model.control_by_name("rudder").unwrap();
    let elevator = model.control_by_name("elevator").unwrap();
    let thrust = model.control_by_name("thrust").unwrap();
    assert!(
        right.controls[rudder].abs() > 1e-3,
        "the rudder works: {:?}",
        right.controls
    );
    assert!((right.controls[rudder] + left.controls[rudder]).abs() < 1e-8);
    for k in [elevator, thrust] {
        assert!(
            (right.controls[k] - left.controls[k]).abs() < 1e-8 * (1.0 + right.controls[k].abs())
        );
    }
    assert!(
        right.attitude[1].abs() > 1e-4,
        "it banks: {:?}",
        right.attitude
    );
    assert!((right.attitude[0] - left.attitude[0]).abs() < 1e-10);
    assert!((right.attitude[1] + left.attitude[1]).abs() < 1e-10);
    assert!((right.attitude[2] + left.attitude[2]).abs() < 1e-10);
}

#[test]
fn a_stiff_asymmetric_aircraft_without_ailerons_is_a_trim_error() {
    // At x1e4 the wing has no dihedral: the fin's side force (sideslip and rudder) must vanish
    // for yaw balance, so nothing balances the payload's roll moment, and no trim exists at any
    // rudder angle (the x1 wing's bent-up dihedral is what trims it above). An error naming the
    // unmet equation, not a "trim".
    let model = asymmetric_with(0.3, &["structure.stiffness_factor=1e4".to_string()]);
    let ff = FreeFlight::new(&model, &SystemOptions::default()).unwrap();
    let inputs = ff.trim_system.operating_point().clone();
    let err = ff
        .trim(&inputs, &SteadyParams::default(), None)
        .unwrap_err();
    assert!(matches!(err, SolveError::TrimFailed { .. }), "{err}");
    assert!(err.to_string().contains("worst unmet equation"), "{err}");
}

#[test]
fn flight_roots_do_not_depend_on_how_many_roots_are_asked_for() {
    // The stiff aircraft (x1e4) at 22.5 m/s (a Fig. 13 point). Krylov-Schur at the shift -0.05,
    // beside the defective zero roots, gives the short period only to about 1e-8: -3.505261759269
    // asking for 40 roots, -3.505261772 for 60 (theory-notes, "Own Krylov-Schur"). Polished by
    // inverse iteration at its own value, it is the same to rounding either way.
    let model = aircraft(&["structure.stiffness_factor=1e4", "flight.speed=22.5"]);
    let (ff, t) = trimmed(&model);
    let roots = |count| {
        let modes = ff.flight_modes(&t, count).unwrap();
        [FlightModeKind::ShortPeriod, FlightModeKind::Phugoid]
            .map(|k| flexwing::flight::first_of(&modes, k).unwrap().eigenvalue)
    };
    let (a, b) = (roots(40), roots(60));
    for (x, y) in a.iter().zip(&b) {
        assert!(
            (x - y).norm() <= 1e-11 * x.norm(),
            "{x} asking for 40 roots, {y} for 60"
        );
    }
}
