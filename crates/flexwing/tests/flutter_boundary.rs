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
    let params = fig2_params((0.0, 6.0));
    let family = gravity_wing_family();
    let curves = boundary_curves(&family, &SystemOptions::default(), &params).unwrap();
    // The lowest flutter onset of the stability sweeps (`flexwing reproduce` before the curves,
    // Fig. 2, column flutter_speed_m_s of scripts/reproduce-baseline/fig2.csv at commit
    // 1233c4f: 25 sweeps of 71 speeds, each crossing refined to 0.01 m/s by the sweep's root
    // finding). The paper's curve (Fig. 2) jumps between 0.61 and 0.63 deg; here between 0.6
    // and 0.65.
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
        (1.5, 26.193905737389787),
        (2.0, 24.642559745648143),
        (2.5, 23.393435818349595),
        (3.0, 22.353461397847173),
        (3.5, 21.46767376225783),
        (4.0, 20.701569858332896),
        (4.5, 20.0334419409476),
        (5.0, 19.453148512328852),
    ];
    for (alpha, speed) in sweeps {
        let ours = lowest_onset(&curves, &params, alpha).unwrap();
        assert!(
            (ours - speed).abs() < 0.02,
            "{alpha} deg: curve {ours}, sweeps {speed}"
        );
    }
    // The nonlinear divergence at 0 deg (37.84 m/s) is a turning point of the steady state
    // that the corrector cannot continue: between it and the sweep that checked beyond it the
    // boundaries are unknown, an error, not an answer without it.
    let unknown = curves.at(&family, &SystemOptions::default(), &params, 0.05);
    assert!(
        matches!(&unknown, Err(SolveError::Eigen(m)) if m.contains("unknown")),
        "{unknown:?}"
    );
    // The flutter range closes between 5.5 deg (a sweep still finds 19.00-19.09 m/s there)
    // and 5.75 deg (none below 37 m/s).
    assert!(lowest_onset(&curves, &params, 5.5).unwrap() < 19.1);
    assert!(lowest_onset(&curves, &params, 5.75).unwrap() > 37.0);
    // The jump is a fold of the low-speed curve: its onset and offset meet between 0.6 and
    // 0.65 deg, and no point of its low-speed part lies beyond it (up to 0.7 deg).
    let closing: Vec<_> = curves
        .curves
        .iter()
        .flat_map(|c| c.folds.iter().map(move |f| (c, f)))
        .filter(|(_, f)| f.maximum && f.speed < 26.0)
        .collect();
    assert_eq!(closing.len(), 2, "{:?}", curves.curves);
    assert!(closing[1].1.parameter > 5.5 && closing[1].1.parameter < 5.75);
    let (curve, fold) = closing[0];
    assert!(fold.parameter > 0.6 && fold.parameter < 0.65, "{fold:?}");
    let beyond = curve
        .points
        .iter()
        .filter(|p| p.speed < 26.0 && p.parameter > fold.parameter + 1e-4 && p.parameter < 0.7)
        .count();
    assert_eq!(beyond, 0, "curve points beyond the fold at {fold:?}");
    // The fold is located exactly (the extremum of q along the curve): just below it the
    // onset and the offset are both there, just above it neither.
    assert!(closing.iter().all(|(_, f)| f.refined), "{closing:?}");
    let low_boundaries = |q: f64| {
        curves
            .at(&family, &SystemOptions::default(), &params, q)
            .unwrap()
            .iter()
            .filter(|b| b.speed < 26.0)
            .map(|b| b.onset)
            .collect::<Vec<_>>()
    };
    assert_eq!(low_boundaries(fold.parameter - 1e-5), [true, false]);
    assert!(low_boundaries(fold.parameter + 1e-5).is_empty());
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
fn a_fold_sharper_than_the_smallest_step_is_turned() {
    // From 5 deg the narrow flutter range (19.45-19.89 m/s) closes at 5.526 deg, where the
    // fold's radius in the scaled plane is about 2e-6, below the smallest step (1e-5): the
    // curve must turn there (located with the speed fixed), as one curve.
    let params = fig2_params((5.0, 5.6));
    let family = gravity_wing_family();
    let curves = boundary_curves(&family, &SystemOptions::default(), &params).unwrap();
    let low: Vec<_> = curves
        .curves
        .iter()
        .filter(|c| c.points.iter().any(|p| p.speed < 25.0))
        .collect();
    assert_eq!(low.len(), 1, "{:?}", curves.curves);
    assert_eq!(low[0].folds.len(), 1);
    let fold = low[0].folds[0];
    assert!(fold.refined && fold.maximum, "{fold:?}");
    // The fold of the 0-6 deg curve (fig2 test), found from the other side.
    assert!((fold.parameter - 5.525_986_5).abs() < 1e-6, "{fold:?}");
    // 5.4 deg: the onset and the offset of the narrow range and the onset at 38 m/s, once each.
    let at = curves
        .at(&family, &SystemOptions::default(), &params, 5.4)
        .unwrap();
    let speeds: Vec<(bool, f64)> = at.iter().map(|b| (b.onset, b.speed)).collect();
    assert_eq!(speeds.len(), 3, "{speeds:?}");
    assert!(speeds[0].0 && !speeds[1].0 && speeds[2].0, "{speeds:?}");
    assert!(speeds[1].1 - speeds[0].1 < 0.25, "{speeds:?}");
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
fn tip_load_curves_match_the_sweeps_of_figs_8_and_9() {
    // Figs. 8 and 9: the wing bent by a dead tip load, root AoA 0, no gravity, sweeps of 10-40
    // m/s, for psi = 0, +0.2 and -0.2. Reference: the lowest flutter onset of the stability sweeps, scripts/reproduce-
    // baseline/fig8_fig9.csv at commit 1233c4f (refined to 0.01 m/s by the sweeps).
    let cases: [(&str, &[(f64, f64)]); 3] = [
        (
            "wing.section.psi=0",
            &[
                (0.0, 32.19246636324853),
                (10.0, 29.757052744202554),
                (20.0, 25.173469759746368),
                (30.0, 22.26372417203766),
                (40.0, 22.457472283835248),
            ],
        ),
        (
            "wing.section.psi=0.2",
            &[
                (0.0, 31.62149428080043),
                (10.0, 31.408360377587407),
                (20.0, 27.28022523123997),
                (30.0, 22.948381245527223),
                (40.0, 22.918546902205723),
            ],
        ),
        (
            "wing.section.psi=-0.2",
            &[
                (0.0, 31.62149428080343),
                (10.0, 27.872006352769667),
                (20.0, 23.47559955128809),
                (30.0, 22.660085813245956),
                (40.0, 21.445123457844353),
            ],
        ),
    ];
    for (psi, reference) in cases {
        let family = move |load: f64| -> Result<Model, SolveError> {
            let mut d = deck::read_str(deck::PATIL_WING, deck::PATIL_WING_NAME, &[psi.into()])
                .map_err(|e| SolveError::BadInput(e.to_string()))?;
            d.point_loads.push(deck::PointLoadInput {
                point: "tip".into(),
                force: [0.0, 0.0, load],
                moment: [0.0; 3],
                follower: false,
            });
            d.to_model()
                .map_err(|e| SolveError::BadInput(e.to_string()))
        };
        let mut params = fig2_params((0.0, 40.0));
        params.sweep.speeds = speeds(10.0, 40.0, 0.5);
        let curves = boundary_curves(&family, &SystemOptions::default(), &params).unwrap();
        for &(load, speed) in reference {
            let ours = curves
                .at(&family, &SystemOptions::default(), &params, load)
                .unwrap()
                .iter()
                .filter(|b| b.onset && b.kind == InstabilityKind::Flutter)
                .map(|b| b.speed)
                .reduce(f64::min)
                .unwrap();
            assert!(
                (ours - speed).abs() < 0.02,
                "{psi}, {load} N: curve {ours}, sweeps {speed}"
            );
        }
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

#[test]
fn the_curve_slope_in_the_root_angle_is_the_adjoint_sensitivity() {
    // Two independent derivatives of the 2 deg gravity-wing flutter onset with respect to the
    // root angle: the central difference of two boundaries solved on the curve (±0.001 deg;
    // truncation ~1e-8 relative) and the adjoint of the direct point (flutter_point, checked
    // there against Richardson differences of converged points).
    let params = fig2_params((1.9, 2.1));
    let family = gravity_wing_family();
    let curves = boundary_curves(&family, &SystemOptions::default(), &params).unwrap();
    let onset = |q: f64| {
        curves
            .at(&family, &SystemOptions::default(), &params, q)
            .unwrap()
            .into_iter()
            .find(|b| b.onset && b.kind == InstabilityKind::Flutter)
            .unwrap()
    };
    let h = 1e-3;
    let (lo, hi) = (onset(2.0 - h), onset(2.0 + h));
    let slope = (
        (hi.speed - lo.speed) / (2.0 * h),
        (hi.frequency - lo.frequency) / (2.0 * h),
    );
    // The adjoint at 2 deg, from the direct point solved from the curve's boundary there.
    let system = System::with_options(&family(2.0).unwrap(), &SystemOptions::default()).unwrap();
    let solver = flexwing::flutter_point::BoundarySolver::new(&system, params.point).unwrap();
    let at2 = onset(2.0);
    let guess = solver
        .guess_at(
            at2.speed,
            num_complex::Complex64::new(0.0, at2.frequency),
            None,
        )
        .unwrap();
    let point = solver.solve(InstabilityKind::Flutter, &guess).unwrap();
    assert!((point.speed - at2.speed).abs() < 1e-8 * at2.speed);
    let adjoint = solver.adjoint(&point).unwrap();
    let dq = 2e-6;
    let minus =
        System::with_options(&family(2.0 - dq).unwrap(), &SystemOptions::default()).unwrap();
    let plus = System::with_options(&family(2.0 + dq).unwrap(), &SystemOptions::default()).unwrap();
    let sens = solver.sensitivity(&adjoint, &minus, &plus, dq).unwrap();
    assert!(
        (sens.speed - slope.0).abs() < 1e-5 * slope.0.abs(),
        "dU/dalpha: adjoint {} curve {}",
        sens.speed,
        slope.0
    );
    assert!(
        (sens.frequency - slope.1).abs() < 1e-5 * slope.1.abs(),
        "domega/dalpha: adjoint {} curve {}",
        sens.frequency,
        slope.1
    );
}

#[test]
fn a_parameter_bounded_at_the_range_end_uses_one_sided_differences() {
    // A family that refuses q > 0.1 (a bound at the end of the range): the curve followed
    // from q = 0 must land on 0.1 with one-sided differences in q there instead of failing.
    // At q = 0 the boundary is the linear flutter point of the unmodified wing, 32.19246637
    // m/s (tests/flutter_point.rs: the sweep refined to 1e-7 m/s; paper Table 3 32.21 m/s).
    let family = |q: f64| -> Result<Model, SolveError> {
        if q > 0.1 {
            return Err(SolveError::BadInput(format!(
                "psi must be <= 0.1 here, not {q}"
            )));
        }
        Ok(wing(&[&format!("wing.section.psi={q:e}")]))
    };
    let mut params = fig2_params((0.0, 0.1));
    params.sweep.speeds = speeds(25.0, 40.0, 1.0);
    params.sweep.modes = 4;
    params.sweep.linear = true;
    params.point.linear = true;
    let curves = boundary_curves(&family, &SystemOptions::default(), &params).unwrap();
    assert!(curves.warnings().is_empty(), "{:?}", curves.warnings());
    assert!(curves
        .curves
        .iter()
        .all(|c| c.ends == (CurveEnd::ParameterRange, CurveEnd::ParameterRange)));
    let at0 = curves
        .at(&family, &SystemOptions::default(), &params, 0.0)
        .unwrap();
    let flutter = at0
        .iter()
        .find(|b| b.kind == InstabilityKind::Flutter)
        .unwrap();
    assert!(
        (flutter.speed - 32.19246637).abs() < 1e-6,
        "{}",
        flutter.speed
    );
}
