//! Boundary curves by pseudo-arclength continuation (analysis::flutter_boundary): the Fig. 2
//! flutter speed against the root angle of attack through its jump, against the stability
//! sweeps; every boundary at one angle against an independent refined sweep; the folds; the
//! direct solve of a narrow flutter range's offset staying in its bracket; bad families.

mod common;
use common::wing;

use flexwing::deck;
use flexwing::error::SolveError;
use flexwing::flutter::{sweep, InstabilityKind, StabilityParams};
use flexwing::flutter_boundary::{boundary_curves, BoundaryCurves, CurveEnd, CurveParams};
use flexwing::flutter_point::{solve_crossings, PointParams};
use flexwing::static_solve::SteadyParams;
use flexwing::system::{System, SystemOptions};
use flexwing::Model;

fn speeds(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step).round() as usize;
    (0..=n).map(|i| from + step * i as f64).collect()
}

/// The settings of `flexwing flutter-boundary` on the gravity wing (Fig. 2): seeding sweeps of
/// 5-40 m/s every 0.5 m/s, 5 modes, 10 load steps to the first steady state.
fn fig2_params(range: (f64, f64)) -> CurveParams {
    let mut p = CurveParams {
        range,
        sweep: StabilityParams {
            speeds: speeds(5.0, 40.0, 0.5),
            modes: 5,
            ..Default::default()
        },
        point: PointParams::default(),
        ..Default::default()
    };
    p.sweep.steady.load_steps = 10;
    p.point.steady.load_steps = 10;
    p
}

fn gravity_wing_family() -> impl Fn(f64) -> Result<Model, SolveError> {
    deck::parameter_family(
        deck::PATIL_WING,
        deck::PATIL_WING_NAME,
        &["gravity.enabled=true".to_string()],
        "flight.root_aoa_deg",
    )
    .unwrap()
}

/// The lowest flutter onset at q, solved on the curves.
fn lowest_onset(curves: &BoundaryCurves, params: &CurveParams, q: f64) -> Option<f64> {
    let family = gravity_wing_family();
    curves
        .at(&family, &SystemOptions::default(), params, q)
        .unwrap()
        .iter()
        .filter(|b| b.onset && b.kind == InstabilityKind::Flutter)
        .map(|b| b.speed)
        .reduce(f64::min)
}

#[test]
fn fig2_curve_through_the_jump_matches_the_sweeps() {
    let params = fig2_params((0.0, 1.0));
    let family = gravity_wing_family();
    let curves = boundary_curves(&family, &SystemOptions::default(), &params).unwrap();
    // The lowest flutter onset of the stability sweeps (`flexwing reproduce`, Fig. 2 column
    // flutter_speed_m_s of scripts/reproduce-baseline/fig2.csv: 25 sweeps of 71 speeds, each
    // crossing refined by the sweep's root finding). The paper's curve (Fig. 2) jumps between
    // 0.61 and 0.63 deg; here between 0.6 and 0.65.
    let sweeps = [
        (0.0, 22.59485163589029),
        (0.25, 23.14826458599611),
        (0.5, 22.88676788004448),
        (0.55, 23.050010649097615),
        (0.6, 23.78483112116282),
        (0.65, 30.111168548083057),
        (0.7, 29.808612617832367),
        (0.75, 29.518145586606824),
        (1.0, 28.222091562093013),
    ];
    for (alpha, speed) in sweeps {
        let ours = lowest_onset(&curves, &params, alpha).unwrap();
        assert!(
            (ours - speed).abs() < 0.02,
            "{alpha} deg: curve {ours}, sweeps {speed}"
        );
    }
    // The jump is a fold of the low-speed curve: its onset and offset meet between 0.6 and
    // 0.65 deg, and no point of the curve lies beyond it.
    let closing: Vec<_> = curves
        .curves
        .iter()
        .flat_map(|c| c.folds.iter().map(move |f| (c, f)))
        .filter(|(_, f)| f.maximum && f.speed < 26.0)
        .collect();
    assert_eq!(closing.len(), 1, "{:?}", curves.curves);
    let (curve, fold) = closing[0];
    assert!(fold.parameter > 0.6 && fold.parameter < 0.65, "{fold:?}");
    let beyond = curve
        .points
        .iter()
        .filter(|p| p.speed < 26.0 && p.parameter > fold.parameter + 1e-4)
        .count();
    assert_eq!(beyond, 0, "curve points beyond the fold at {fold:?}");
    // Onset below the fold, offset above it: the labels turn there.
    let near: Vec<_> = curve
        .points
        .iter()
        .filter(|p| (p.parameter - fold.parameter).abs() < 0.02)
        .collect();
    assert!(near.iter().any(|p| p.onset && p.speed < fold.speed - 1e-3));
    assert!(near.iter().any(|p| !p.onset && p.speed > fold.speed + 1e-3));
    // Every point is a root on the axis (the corrector's own check) and a converged one.
    for c in &curves.curves {
        if c.kind == InstabilityKind::Flutter {
            assert!(c.points.iter().all(|p| p.eigen_residual < 1e-10));
        }
    }
}

#[test]
fn every_boundary_at_half_a_degree_matches_an_independent_refined_sweep() {
    // At 0.5 deg the wing has two flutter ranges (onset, offset, onset, offset below 40 m/s).
    // The sweep tracks the roots and refines each crossing to 1e-7 m/s by itself; the curves
    // solve them by Newton on the boundary system.
    let params = fig2_params((0.3, 0.7));
    let family = gravity_wing_family();
    let curves = boundary_curves(&family, &SystemOptions::default(), &params).unwrap();
    let at = curves
        .at(&family, &SystemOptions::default(), &params, 0.5)
        .unwrap();
    let sweep_params = StabilityParams {
        speed_tolerance: 1e-7,
        ..params.sweep.clone()
    };
    let r = sweep(
        &family(0.5).unwrap(),
        &SystemOptions::default(),
        &sweep_params,
    )
    .unwrap();
    let flutter: Vec<_> = r
        .crossings
        .iter()
        .filter(|c| c.kind == InstabilityKind::Flutter)
        .collect();
    assert_eq!(flutter.len(), 4, "{:?}", r.crossings);
    assert_eq!(at.len(), 4, "{at:?}");
    for (c, b) in flutter.iter().zip(&at) {
        assert_eq!(c.onset, b.onset, "{c:?} {b:?}");
        assert!((c.speed - b.speed).abs() < 1e-5, "{c:?} {b:?}");
        assert!((c.frequency - b.frequency).abs() < 1e-4, "{c:?} {b:?}");
    }
}

#[test]
fn the_direct_offset_of_a_narrow_flutter_range_stays_in_its_bracket() {
    // At 5 deg the flutter range is 19.45-19.89 m/s, narrower than a 0.5 m/s sweep step
    // brackets well: Newton from the bracket below the offset converged to the onset (both
    // reported, the offset with the onset's speed). The offset must be the sweep's offset.
    let model = wing(&["flight.root_aoa_deg=5", "gravity.enabled=true"]);
    let mut params = StabilityParams {
        speeds: speeds(15.0, 25.0, 0.5),
        modes: 5,
        speed_tolerance: 1e-7,
        ..Default::default()
    };
    params.steady.load_steps = 10;
    let r = sweep(&model, &SystemOptions::default(), &params).unwrap();
    let system = System::with_options(&model, &SystemOptions::default()).unwrap();
    let point = PointParams {
        steady: SteadyParams {
            load_steps: 10,
            check_stability: false,
            ..Default::default()
        },
        ..Default::default()
    };
    let solved = solve_crossings(&system, point, &r).unwrap();
    assert_eq!(solved.len(), 2, "{:?}", r.crossings);
    for (c, p) in r.crossings.iter().zip(&solved) {
        let p = p.as_ref().unwrap();
        assert!((p.speed - c.speed).abs() < 1e-5, "{c:?}: {}", p.speed);
    }
}

#[test]
fn a_family_that_changes_the_mesh_ends_its_curve_with_the_reason() {
    // 8 elements up to 1 deg, 9 above: the unknowns change, so no curve crosses 1 deg.
    let family = |q: f64| -> Result<Model, SolveError> {
        let elements = if q <= 1.0 {
            "wing.elements=8"
        } else {
            "wing.elements=9"
        };
        let aoa = format!("flight.root_aoa_deg={q:e}");
        Ok(wing(&["gravity.enabled=true", elements, &aoa]))
    };
    let params = fig2_params((0.9, 1.2));
    let curves = boundary_curves(&family, &SystemOptions::default(), &params).unwrap();
    let low = curves
        .curves
        .iter()
        .find(|c| c.points[0].parameter == 0.9 && c.points[0].speed < 30.0)
        .unwrap();
    match &low.ends.1 {
        CurveEnd::Failed(why) => assert!(why.contains("changes the mesh"), "{why}"),
        e => panic!("the curve should fail at the mesh change, ended {e:?}"),
    }
    assert!(low.points.iter().all(|p| p.parameter <= 1.0));
    // Reversed ranges and empty speed windows are refused.
    for bad in [(1.0, 0.5), (0.5, 0.5), (f64::NAN, 1.0)] {
        let p = fig2_params(bad);
        assert!(matches!(
            boundary_curves(&family, &SystemOptions::default(), &p),
            Err(SolveError::BadInput(_))
        ));
    }
}
