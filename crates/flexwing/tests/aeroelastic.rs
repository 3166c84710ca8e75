//! Aeroelastic validation of the Patil HALE wing: linear flutter and divergence (paper Table 3),
//! the linearised eigenvalue and nonlinear steady states of theory.md §8 and §11.3, and a
//! nonlinear flutter point.

mod common;
use common::wing;

use flexwing::deck;
use flexwing::eigen::{eigen_near, Pencil};
use flexwing::flutter::{sweep, InstabilityKind, StabilityParams};
use flexwing::static_solve::{self, SteadyParams};
use flexwing::system::{System, SystemOptions};
use flexwing::Model;
use num_complex::Complex64;

const PLAIN: SystemOptions = SystemOptions {
    bending_correction: false,
    aerodynamics: true,
    trim: true,
};

fn speeds(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step).round() as usize;
    (0..=n).map(|i| from + step * i as f64).collect()
}

fn linear_boundaries(model: &Model, opts: &SystemOptions) -> (f64, f64, f64) {
    let params = StabilityParams {
        speeds: speeds(20.0, 42.0, 1.0),
        modes: 5,
        linear: true,
        ..Default::default()
    };
    let r = sweep(model, opts, &params).unwrap();
    let flutter = r
        .crossings
        .iter()
        .find(|c| c.kind == InstabilityKind::Flutter && c.onset)
        .expect("flutter");
    let div = r
        .crossings
        .iter()
        .find(|c| c.kind == InstabilityKind::Divergence && c.onset)
        .expect("divergence");
    (flutter.speed, flutter.frequency, div.speed)
}

#[test]
fn table3_linear_flutter_and_divergence() {
    // Paper Table 3 (8 elements, 6 inflow states): flutter 32.21 m/s at 22.61 rad/s, divergence 37.29 m/s.
    let (uf, wf, ud) = linear_boundaries(&wing(&[]), &SystemOptions::default());
    assert!((uf - 32.21).abs() / 32.21 < 0.005, "flutter speed {uf}");
    assert!((wf - 22.61).abs() / 22.61 < 0.01, "flutter frequency {wf}");
    assert!((ud - 37.29).abs() / 37.29 < 0.005, "divergence speed {ud}");
}

#[test]
fn plain_element_matches_the_prototype_flutter_values() {
    // theory.md §11.3, prototype with the plain element, 8 elements: 32.18 m/s, 22.64 rad/s, 37.27 m/s.
    let (uf, wf, ud) = linear_boundaries(&wing(&[]), &PLAIN);
    assert!((uf - 32.18).abs() < 0.02, "{uf}");
    assert!((wf - 22.64).abs() < 0.02, "{wf}");
    assert!((ud - 37.27).abs() < 0.02, "{ud}");
    // Analytic strip-theory divergence (theory.md §11.3): pi/(2L) sqrt(2 GJ / (rho c e a0)), e = 0.25 m.
    let analytic = std::f64::consts::PI / 32.0
        * (2.0 * 1e4 / (0.0889 * 1.0 * 0.25 * 2.0 * std::f64::consts::PI)).sqrt();
    assert!(
        (ud - analytic).abs() / analytic < 0.005,
        "{ud} vs strip theory {analytic}"
    );
}

#[test]
fn torsion_eigenvalue_at_20_m_s() {
    // theory.md §8: the linearised 8-element wing at 20 m/s has the torsion root -0.927 + 28.219i.
    let model = wing(&[]);
    let sys = System::with_options(&model, &PLAIN).unwrap();
    let at_20 = sys.operating_point().at_speed(20.0);
    let x = sys.initial_state_at(&at_20);
    let p = Pencil::at_steady_state(&sys, &x, &at_20).unwrap();
    let s = eigen_near(&p, Complex64::new(-1.0, 28.0), 1).unwrap()[0].value;
    assert!((s - Complex64::new(-0.927, 28.219)).norm() < 2e-3, "{s}");
}

#[test]
fn nonlinear_steady_states_match_the_prototype() {
    // theory.md §11.3 regression point: 16 elements, U = 25 m/s, root AoA 2 deg, cd0 = cm0 = 0:
    // tip u3 = 3.967 m without gravity, 1.630 m with gravity (g = 9.7454).
    for (gravity, expect) in [("false", 3.967), ("true", 1.630)] {
        let model = wing(&[
            "wing.elements=16",
            "flight.speed=25",
            "flight.root_aoa_deg=2",
            &format!("gravity.enabled={gravity}"),
        ]);
        let sys = System::with_options(&model, &PLAIN).unwrap();
        let sol = static_solve::solve(
            &sys,
            &SteadyParams {
                load_steps: 4,
                ..Default::default()
            },
            None,
        )
        .unwrap();
        let tip = model.node_by_name("tip").unwrap();
        let u3 = sys.node_state(&sol.x, tip).u[2];
        assert!(
            (u3 - expect).abs() < 2e-3,
            "gravity {gravity}: tip u3 = {u3}, prototype {expect}"
        );
    }
}

/// Nonlinear stability sweep (10 load steps for the first steady state); no failed speeds allowed.
fn nonlinear_sweep(model: &Model, speeds: Vec<f64>) -> flexwing::flutter::StabilityResult {
    let params = StabilityParams {
        speeds,
        modes: 5,
        linear: false,
        steady: SteadyParams {
            load_steps: 10,
            ..Default::default()
        },
        ..Default::default()
    };
    let r = sweep(model, &SystemOptions::default(), &params).unwrap();
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    r
}

/// Nonlinear sweep at root angle of attack `alpha` [deg] with gravity (the paper's Fig. 7 case).
fn fig7_sweep(alpha: f64, from: f64, to: f64) -> flexwing::flutter::StabilityResult {
    let a = format!("flight.root_aoa_deg={alpha}");
    nonlinear_sweep(
        &wing(&[a.as_str(), "gravity.enabled=true"]),
        speeds(from, to, 0.25),
    )
}

#[test]
fn nonlinear_flutter_is_well_below_the_linear_flutter_speed() {
    // Paper, "Nonlinear Flutter Results": with the wing bent by lift and gravity the flutter speed
    // drops far below the linear 32.2 m/s (Fig. 2).
    let r = fig7_sweep(2.0, 2.0, 32.0);
    let first = r
        .crossings
        .iter()
        .find(|c| c.kind == InstabilityKind::Flutter && c.onset)
        .expect("a flutter onset");
    assert!(
        first.speed < 0.9 * 32.21,
        "nonlinear flutter at {} m/s",
        first.speed
    );
}

#[test]
fn fig7_flutter_ranges_match_the_paper() {
    // Paper Fig. 7 (8 elements, 6 inflow states, gravity), as digitised by AeroBeams.jl
    // (test/referenceData/SMW/V-g-RootAoA{2,3}.txt and V-f-RootAoA{2,3}.txt); the zero crossings
    // and frequencies below are linear interpolations between the digitised points:
    //   2 deg: unstable from 24.64 to 29.23 m/s, 18.7 rad/s at onset;
    //   3 deg: unstable from 22.37 to 23.97 m/s, 17.4 rad/s at onset.
    // Digitising resolution is about 0.1-0.2 m/s on the speeds and 0.4 rad/s on the steep
    // frequency curves, hence 1 % and 2.5 %.
    for (alpha, onset, offset, freq) in [(2.0, 24.64, 29.23, 18.7), (3.0, 22.37, 23.97, 17.4)] {
        let r = fig7_sweep(alpha, 14.0, 31.0);
        let flutter: Vec<_> = r
            .crossings
            .iter()
            .filter(|c| c.kind == InstabilityKind::Flutter)
            .collect();
        assert_eq!(flutter.len(), 2, "{alpha} deg: {flutter:?}");
        let (on, off) = (flutter[0], flutter[1]);
        assert!(on.onset && !off.onset && on.mode == off.mode, "{flutter:?}");
        assert!(
            (on.speed - onset).abs() / onset < 0.01,
            "{alpha} deg onset {}",
            on.speed
        );
        assert!(
            (off.speed - offset).abs() / offset < 0.01,
            "{alpha} deg offset {}",
            off.speed
        );
        assert!(
            (on.frequency - freq).abs() / freq < 0.025,
            "{alpha} deg {}",
            on.frequency
        );
    }
}

#[test]
fn the_weak_instability_at_5_degrees_barely_reaches_zero() {
    // Paper Fig. 7 at 5 deg (AeroBeams.jl digitisation, V-g-RootAoA5.txt): the damping hump peaks
    // at -0.008 1/s near 19.8 m/s, "the damping does not reach zero before reversing". Here it
    // peaks at about +0.008 1/s (docs/theory-notes.md: the range closes between 5.25 and 5.5 deg
    // instead of near 4.5 deg); within 0.02 1/s, the reading accuracy of the printed plot. With
    // the 3/4-chord suction the peak is about -0.2 1/s.
    let r = fig7_sweep(5.0, 14.0, 30.0);
    let peak = r
        .points
        .iter()
        .flat_map(|p| p.eigenvalues.iter().map(move |s| (p.speed, *s)))
        .filter(|(_, s)| s.im > 1.0 && s.re.abs() > 1e-7 * s.norm())
        .max_by(|a, b| a.1.re.total_cmp(&b.1.re))
        .unwrap();
    assert!((peak.1.re + 0.008).abs() < 0.02, "{peak:?}");
    assert!((peak.0 - 19.8).abs() < 0.6, "{peak:?}");
    // And at 6 deg no root crosses between 14 and 30 m/s.
    assert!(fig7_sweep(6.0, 14.0, 30.0).crossings.is_empty());
}

/// First flutter onset of the wing under a dead vertical tip load [N] (root AoA 0, no gravity),
/// with extra deck overrides: (speed [m/s], frequency [rad/s], static u3 of the last element's
/// centre there [m]).
fn tip_load_flutter(load: f64, overrides: &[String]) -> (f64, f64, f64) {
    let text = format!(
        "{}\n[[point_loads]]\npoint = \"tip\"\nforce = [0.0, 0.0, {load:?}]\n",
        deck::PATIL_WING
    );
    let model = deck::parse_str(&text, "patil-wing + tip load", overrides)
        .unwrap()
        .to_model()
        .unwrap();
    let r = nonlinear_sweep(&model, speeds(15.0, 35.0, 0.5));
    let c = r
        .crossings
        .iter()
        .filter(|c| c.kind == InstabilityKind::Flutter && c.onset)
        .min_by(|a, b| a.speed.total_cmp(&b.speed))
        .expect("a flutter onset");
    // The tip load does not depend on the speed and there is no lift at zero AoA: the
    // deformation is the same at every speed.
    (
        c.speed,
        c.frequency,
        r.points[0].max_element_displacement[2],
    )
}

#[test]
fn tip_load_flutter_matches_the_paper_figs_5_8_and_9() {
    // Paper Figs. 5, 8 and 9 as digitised by AeroBeams.jl (test/referenceData/SMW/
    // flutterSpeedVsTipDisp.txt, flutterFreqVsTipDisp.txt, flutterSpeedVsTipLoadk0.txt, ...k2.txt,
    // ...Psi0_2.txt, ...Psi-0_2.txt), interpolated linearly. At zero AoA there is no steady lift,
    // so these cases do not depend on the suction form.
    // Fig. 5, against the deformation (element-centre tip displacement 1.229 m at 20 N):
    // 25.01 m/s and 18.13 rad/s.
    let (u, w, tip) = tip_load_flutter(20.0, &[]);
    assert!((tip - 1.229).abs() < 0.002, "{tip}");
    assert!((u - 25.01).abs() / 25.01 < 0.01, "{u}");
    assert!((w - 18.13).abs() / 18.13 < 0.01, "{w}");
    // Figs. 8/9 against the load: straight wing, minimum 22.31 m/s at 30 N.
    let straight = tip_load_flutter(30.0, &[]).0;
    assert!((straight - 22.31).abs() / 22.31 < 0.01, "{straight}");
    // Wing precurved down (k2 = 0.018 1/m), 31.89 m/s at 37.5 N.
    let (k2, l) = (0.018_f64, 16.0_f64);
    let precurved = [
        format!("wing.curvature=[0.0, {k2:?}, 0.0]"),
        "wing.tangent=[1.0, 0.0, 0.0]".into(),
        format!("wing.length={l:?}"),
        format!(
            "points.tip=[{:?}, 0.0, {:?}]",
            (k2 * l).sin() / k2,
            -(1.0 - (k2 * l).cos()) / k2
        ),
    ];
    let curved = tip_load_flutter(37.5, &precurved).0;
    assert!((curved - 31.89).abs() / 31.89 < 0.01, "{curved}");
    // Fig. 8 at 15 N: psi = +0.2, 0, -0.2 give 30.1, 28.0, 26.1 m/s. Between 10 and 25 N all our
    // curves sit 1-2 % below Figs. 8/9 although they match Fig. 5 within 1 % against the
    // deformation (docs/theory-notes.md: the offset is in the paper's load axis), hence 2.5 %.
    for (psi, paper) in [(0.2, 30.1), (0.0, 28.0), (-0.2, 26.1)] {
        let u = tip_load_flutter(15.0, &[format!("wing.section.psi={psi}")]).0;
        assert!((u - paper).abs() / paper < 0.025, "psi {psi}: {u}");
    }
}

#[test]
fn krylov_returns_only_true_eigenpairs_of_the_aeroelastic_pencil() {
    // On the bent wing (3 deg, gravity, 23 m/s) faer's Krylov-Schur at shift 0 with 32 wanted
    // roots reported spurious "converged" pairs (e.g. +1.554+0.643i with relative residual
    // 2.6e-2; the dense QZ spectrum has no root there, the most unstable is the flutter root
    // 0.091+15.413i). Every pair eigen_near returns must satisfy (A + sB)v = 0 to round-off, and
    // inverse iteration started near it must come back to it.
    let model = wing(&[
        "flight.root_aoa_deg=3",
        "flight.speed=23",
        "gravity.enabled=true",
    ]);
    let system = System::new(&model).unwrap();
    let steady = SteadyParams {
        load_steps: 10,
        ..Default::default()
    };
    let x = static_solve::solve(&system, &steady, None).unwrap().x;
    let pencil = Pencil::at_steady_state(&system, &x, system.operating_point()).unwrap();
    for count in [16, 32, 48] {
        let pairs = eigen_near(&pencil, Complex64::new(0.0, 0.0), count).unwrap();
        assert_eq!(pairs.len(), count);
        for p in &pairs {
            let r = pencil.relative_residual(p.value, &p.vector);
            assert!(r < 1e-9, "{count}: {} has relative residual {r:e}", p.value);
            assert!(
                p.value.re < 0.1,
                "{count}: {} is more unstable than flutter",
                p.value
            );
        }
    }
    let flutter = eigen_near(&pencil, Complex64::new(0.0, 15.0), 1).unwrap();
    assert!((flutter[0].value - Complex64::new(0.0911, 15.4131)).norm() < 1e-3);
    let back = flexwing::eigen::inverse_iteration(
        &pencil,
        flutter[0].value + Complex64::new(0.01, 0.01),
        &flutter[0].vector,
        1e-12,
        50,
    )
    .unwrap();
    assert!((back.value - flutter[0].value).norm() < 1e-9);
}

#[test]
fn sweep_input_errors_and_coarse_grids() {
    let model = wing(&[]);
    // A zero speed would make the inflow equations singular: rejected, not a hang.
    let bad = StabilityParams {
        speeds: vec![0.0, 10.0],
        modes: 3,
        linear: true,
        ..Default::default()
    };
    assert!(matches!(
        sweep(&model, &SystemOptions::default(), &bad),
        Err(flexwing::SolveError::BadInput(_))
    ));
    // Speeds below the 0.01 m/s resolution (the 1e-20:2e-20 hung) and speeds out of
    // order are input errors too.
    for speeds in [vec![1e-20, 2e-20], vec![20.0, 10.0]] {
        let p = StabilityParams {
            speeds,
            modes: 3,
            linear: true,
            ..Default::default()
        };
        assert!(matches!(
            sweep(&model, &SystemOptions::default(), &p),
            Err(flexwing::SolveError::BadInput(_))
        ));
    }
    let none = StabilityParams {
        speeds: vec![10.0],
        modes: 0,
        linear: true,
        ..Default::default()
    };
    assert!(matches!(
        sweep(&model, &SystemOptions::default(), &none),
        Err(flexwing::SolveError::BadInput(_))
    ));
    // A very coarse grid may miss the flutter bracket, but a real root must never be reported as
    // flutter; divergence (37.29 m/s, paper Table 3) is still found.
    let coarse = StabilityParams {
        speeds: vec![20.0, 42.0],
        modes: 5,
        linear: true,
        ..Default::default()
    };
    let r = sweep(&model, &SystemOptions::default(), &coarse).unwrap();
    for c in &r.crossings {
        if c.kind == InstabilityKind::Flutter {
            assert!(
                c.frequency > 1.0,
                "flutter crossing with frequency {}",
                c.frequency
            );
        }
    }
    let div = r
        .crossings
        .iter()
        .find(|c| c.kind == InstabilityKind::Divergence)
        .expect("divergence");
    assert!((div.speed - 37.29).abs() / 37.29 < 0.005, "{}", div.speed);
}

/// Issue 8: the sweep tracks real roots by continuity and refines its step where tracking is
/// uncertain, so a coarse grid finds what a fine one finds, a divergent root that joins a
/// complex pair is not a divergence "offset", and a failed sweep says that its answer is unknown.
mod honest_sweeps {
    use super::*;
    use flexwing::flutter::StabilityResult;

    fn linear_sweep(model: &Model, speeds: Vec<f64>) -> StabilityResult {
        let params = StabilityParams {
            speeds,
            modes: 6,
            linear: true,
            ..Default::default()
        };
        sweep(model, &SystemOptions::default(), &params).unwrap()
    }

    fn onsets(r: &StabilityResult, kind: InstabilityKind) -> Vec<f64> {
        r.crossings
            .iter()
            .filter(|c| c.kind == kind && c.onset)
            .map(|c| c.speed)
            .collect()
    }

    #[test]
    fn a_coarse_grid_finds_the_boundaries_of_a_fine_one() {
        // Paper Table 3: flutter 32.21 m/s at 22.61 rad/s, divergence 37.29 m/s. The issue's
        // grid 20:1020:100 used to report the divergence as "flutter at -0.00 rad/s" and miss the
        // flutter; 1 m/s steps find flutter 32.19 and divergence 37.27.
        let model = wing(&[]);
        let fine = linear_sweep(&model, speeds(1.0, 45.0, 1.0));
        let coarse = linear_sweep(&model, speeds(20.0, 1020.0, 100.0));
        for r in [&fine, &coarse] {
            let flutter = onsets(r, InstabilityKind::Flutter);
            let divergence = onsets(r, InstabilityKind::Divergence);
            assert!((flutter[0] - 32.21).abs() < 0.1, "{flutter:?}");
            assert!((divergence[0] - 37.29).abs() < 0.1, "{divergence:?}");
            // Every flutter crossing oscillates.
            for c in r.crossings.iter() {
                if c.kind == InstabilityKind::Flutter {
                    assert!(c.frequency > 1.0, "{c:?}");
                }
            }
        }
        // The coarse sweep's refined boundaries agree with the fine sweep's to the tolerance.
        assert!(
            (onsets(&fine, InstabilityKind::Flutter)[0]
                - onsets(&coarse, InstabilityKind::Flutter)[0])
                .abs()
                < 0.02
        );
        assert!(
            (onsets(&fine, InstabilityKind::Divergence)[0]
                - onsets(&coarse, InstabilityKind::Divergence)[0])
                .abs()
                < 0.02
        );
    }

    #[test]
    fn a_divergent_root_joining_a_complex_pair_is_not_a_divergence_offset() {
        // The shipped wing diverges at 37.3 m/s; near 89 m/s the divergent root meets another
        // real root and the two leave the axis as an unstable complex pair. The sweep used to
        // report a divergence "offset" at 86-88 m/s.
        let r = linear_sweep(&wing(&[]), speeds(30.0, 100.0, 1.0));
        assert!(
            !r.crossings
                .iter()
                .any(|c| c.kind == InstabilityKind::Divergence && !c.onset),
            "{:?}",
            r.crossings
        );
        assert!(
            r.warnings
                .iter()
                .any(|w| w.contains("joins a complex pair (unstable")),
            "{:?}",
            r.warnings
        );
    }

    #[test]
    fn a_swept_back_wing_is_not_reported_divergent_at_85_m_s() {
        // The shipped wing swept back 5 degrees (tip moved aft, b2 turned with it). Sweep-back
        // couples bending into nose-down twist and raises the divergence speed far above the
        // unswept 37 m/s (the issue quotes 515 m/s from swept strip theory); the old tracking
        // reported divergence at 85 m/s. A low-frequency pair does cross near 113.7 m/s: checked
        // here against the modes of the pencil at 113 and 115 m/s (an independent path).
        let (c5, s5) = (5f64.to_radians().cos(), 5f64.to_radians().sin());
        let tip = format!("points.tip=[{}, {}, 0.0]", 16.0 * c5, -16.0 * s5);
        let b2 = format!("members.wing.b2=[{s5}, {c5}, 0.0]");
        let model = wing(&[&tip, &b2]);
        let r = linear_sweep(&model, speeds(5.0, 200.0, 5.0));
        assert!(
            onsets(&r, InstabilityKind::Divergence).is_empty(),
            "{:?}",
            r.crossings
        );
        let low = r
            .crossings
            .iter()
            .find(|c| c.onset && c.frequency > 0.5 && c.frequency < 5.0)
            .expect("the low-frequency pair crossing");
        assert!((low.speed - 113.7).abs() < 0.5, "{low:?}");
        let sys = System::new(&model).unwrap();
        let least_damped_low_pair = |speed: f64| {
            let inputs = sys.operating_point().at_speed(speed);
            let ms = flexwing::modes::modes_at(&sys, &inputs, &sys.initial_state_at(&inputs), 4)
                .unwrap();
            ms.iter()
                .find(|m| m.frequency > 0.5 && m.frequency < 5.0)
                .expect("a low-frequency pair")
                .eigenvalue
        };
        assert!(least_damped_low_pair(113.0).re < 0.0);
        assert!(least_damped_low_pair(115.0).re > 0.0);
    }

    #[test]
    fn a_sweep_whose_speeds_fail_says_its_answer_is_unknown() {
        // The grid 20:100020:10000. The Krylov eigen solves fail beyond 10 km/s; since
        // the dense fallback of eigen_near they succeed, and the sweep then refines only down
        // to 1e-3 of its span (100 m/s steps), where tracking stays uncertain from 20 m/s on
        // and it reported a flutter onset at 98 m/s (the true one is 32.2 m/s). Either way the
        // answer below its first onset is not known, and it says so.
        let r = linear_sweep(&wing(&[]), speeds(20.0, 100_020.0, 10_000.0));
        assert!(!r.failures.is_empty() || !r.uncertain.is_empty());
        let why = r.unresolved().expect("an unknown answer");
        assert!(why.contains("failed") || why.contains("uncertain"), "{why}");
        // A clean sweep below the flutter speed is resolved, and says what range it would need.
        let short = linear_sweep(&wing(&[]), speeds(1.0, 30.0, 1.0));
        assert!(short.unresolved().is_none() && short.crossings.is_empty());
        let advice = short.range_advice().expect("range advice");
        assert!(
            advice.contains("no flutter or divergence up to 30 m/s"),
            "{advice}"
        );
    }
}

#[test]
fn more_inflow_states_than_peters_supports_are_refused_with_the_field() {
    // Peters' C(k) is most accurate at 10 states and diverges past them
    // (aero::peters::MAX_INFLOW_STATES): 11 is an input error naming the field.
    let e = deck::parse_str(
        deck::PATIL_WING,
        deck::PATIL_WING_NAME,
        &["wing.aero.inflow_states=11".to_string()],
    )
    .and_then(|d| d.to_model().map(|_| ()))
    .expect_err("11 inflow states accepted")
    .to_string();
    assert!(
        e.contains("inflow_states")
            && e.contains("between 0 (quasi-steady airloads, no inflow) and 10"),
        "{e}"
    );
    let ok = deck::parse_str(
        deck::PATIL_WING,
        deck::PATIL_WING_NAME,
        &["wing.aero.inflow_states=10".to_string()],
    );
    assert!(ok.is_ok_and(|d| d.to_model().is_ok()));
}
