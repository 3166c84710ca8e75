//! Limit cycles of the shipped Patil wing by time marching (flexwing::lco): the marched flutter
//! onset against the eigenvalues, and a settled cycle that is a property of the wing, not of
//! the search (it repeats, and it does not move when the step is halved).

mod common;

use flexwing::lco::{lco_sweep, limit_cycle, LcoOutcome, LcoParams};
use flexwing::static_solve::{self, SteadyParams};
use flexwing::system::System;
use flexwing::transient::{MarchState, Transient, TransientParams};

fn params(dt: f64, max_time: f64) -> LcoParams {
    LcoParams {
        march: TransientParams {
            dt,
            ..TransientParams::default()
        },
        max_time,
        ..LcoParams::default()
    }
}

#[test]
fn the_marched_flutter_onset_is_the_eigen_flutter_speed() {
    // The issue asks for the time-marched onset within 0.5 m/s of the eigen flutter speed. The
    // eigen one of this mesh: 32.19 m/s (flexwing flutter; theory §11.3: 32.18 for the 8-element
    // prototype, 32.21 in the literature). Each speed releases 1 cm along the least-stable mode
    // and measures the growth over the third to fifth cycles; 4 s hold 14 cycles.
    let model = common::wing(&[]);
    let system = System::new(&model).unwrap();
    let speeds = [31.5, 32.0, 32.5, 33.0];
    let points = lco_sweep(
        &system,
        system.operating_point(),
        &speeds,
        &SteadyParams::default(),
        &params(0.005, 4.0),
        false,
        &mut |_| {},
    )
    .unwrap();
    let rates: Vec<(f64, f64, f64)> = points
        .iter()
        .map(|p| {
            let r = p.result.as_ref().expect("a march at every speed");
            (
                p.speed,
                r.early_growth_rate.expect("five cycles"),
                p.linear_growth_rate.unwrap(),
            )
        })
        .collect();
    // A 1 cm motion is linear: its growth is the least-stable root's (issue: within 1 %; this
    // is over three cycles of a probe, so 2 % of the largest rate, 0.27 1/s at 33 m/s).
    for &(u, marched, linear) in &rates {
        assert!(
            (marched - linear).abs() < 0.02 * 0.27,
            "{u} m/s: marched {marched}, linear {linear}"
        );
    }
    let curve: Vec<(f64, f64)> = rates.iter().map(|r| (r.0, r.1)).collect();
    let onset = flexwing::study::zero_crossings(&curve)
        .into_iter()
        .find(|c| c.1)
        .expect("an onset between 31.5 and 33 m/s")
        .0;
    let eigen = flexwing::flutter::sweep(
        &model,
        &Default::default(),
        &flexwing::flutter::StabilityParams {
            speeds: (0..=8).map(|k| 30.0 + 0.5 * k as f64).collect(),
            ..Default::default()
        },
    )
    .unwrap();
    let flutter = flexwing::study::first_flutter_onset(&eigen).unwrap().speed;
    assert!((flutter - 32.19).abs() < 0.02, "{flutter}");
    // Measured 32.18 against 32.19.
    assert!(
        (onset - flutter).abs() < 0.1,
        "marched {onset}, eigen {flutter}"
    );
}

/// The limit cycle at 35 m/s (above flutter) from a 1 cm release, with step `dt`.
fn cycle_at_35(dt: f64) -> (flexwing::lco::LimitCycle, System, Vec<f64>) {
    let model = common::wing(&["flight.speed=35"]);
    let system = System::new(&model).unwrap();
    let x0 = static_solve::solve(&system, &SteadyParams::default(), None)
        .unwrap()
        .x;
    let points = lco_sweep(
        &system,
        system.operating_point(),
        &[35.0],
        &SteadyParams::default(),
        &params(dt, 40.0),
        false,
        &mut |_| {},
    )
    .unwrap();
    let r = points[0].result.clone().unwrap();
    (r, system, x0)
}

#[test]
fn a_settled_cycle_repeats_and_does_not_depend_on_the_step() {
    let (r, system, x0) = cycle_at_35(0.005);
    assert_eq!(r.outcome, LcoOutcome::LimitCycle, "{:?}", r.cycles.last());
    let c = *r.last().unwrap();
    assert!(r.convergence.unwrap() < 1e-3);
    // Measured: 0.286 m of tip deflection, 36.7° of twist, 23.24 rad/s.
    assert!(c.amplitude > 0.2 && c.amplitude < 0.4, "{c:?}");
    // It repeats: marching on from its end (the whole march state: an exact continuation),
    // the next cycles have its amplitude and period.
    let march = Transient::new(&system).unwrap();
    let again = limit_cycle(
        &march,
        r.end.clone(),
        &x0,
        &params(0.005, 3.0),
        &mut |_, _| {},
    )
    .unwrap();
    // Measured: 3.3e-4 in amplitude and 1e-4 in period after 7 more cycles (the settling
    // tolerance is 1e-3 per cycle).
    for k in &again.cycles[1..] {
        assert!(
            (k.amplitude / c.amplitude - 1.0).abs() < 2e-3,
            "{k:?} {c:?}"
        );
        assert!((k.period / c.period - 1.0).abs() < 1e-3, "{k:?} {c:?}");
    }
    // Halving the step moves the amplitude and the frequency by little (second order: the
    // error at 5 ms is about 4/3 of the difference). Measured: 0.60 % in amplitude (0.2858 m
    // at 5 ms, 0.2841 m at 2.5 ms), 0.10 % in period.
    let (half, _, _) = cycle_at_35(0.0025);
    assert_eq!(half.outcome, LcoOutcome::LimitCycle);
    let h = *half.last().unwrap();
    assert!(
        (h.amplitude / c.amplitude - 1.0).abs() < 0.01,
        "{h:?} {c:?}"
    );
    assert!((h.period / c.period - 1.0).abs() < 3e-3, "{h:?} {c:?}");
}

#[test]
fn below_flutter_a_small_release_decays() {
    // 30 m/s, 2.2 m/s below flutter: the least-stable root is −0.57 1/s, so 1 cm decays by 1e-3
    // within about 12 s.
    let model = common::wing(&[]);
    let system = System::new(&model).unwrap();
    let points = lco_sweep(
        &system,
        system.operating_point(),
        &[30.0],
        &SteadyParams::default(),
        &params(0.005, 20.0),
        false,
        &mut |_| {},
    )
    .unwrap();
    let r = points[0].result.as_ref().unwrap();
    assert_eq!(r.outcome, LcoOutcome::Decayed);
    assert!(points[0].linear_growth_rate.unwrap() < -0.5);
}

#[test]
fn bad_limit_cycle_settings_are_errors() {
    let model = common::wing(&[]);
    let system = System::new(&model).unwrap();
    for p in [
        LcoParams {
            max_time: -1.0,
            ..LcoParams::default()
        },
        LcoParams {
            tolerance: 0.0,
            ..LcoParams::default()
        },
        LcoParams {
            settle_cycles: 1,
            ..LcoParams::default()
        },
        LcoParams {
            probe: Some(flexwing::lco::Probe { element: 99 }),
            ..LcoParams::default()
        },
    ] {
        let march = Transient::new(&system).unwrap();
        let x = system.initial_state_at(system.operating_point());
        let r = limit_cycle(
            &march,
            MarchState::start(0.0, x.clone()),
            &x,
            &p,
            &mut |_, _| {},
        );
        assert!(r.is_err(), "{p:?}");
    }
}
