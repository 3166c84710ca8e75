//! Benchmarks of the steady (Newton) and modal (shift-invert) solves of the HALE wing
//! with a 20 N tip load, for 8 to 1000 elements. Results: BENCHMARKS.md.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use flexwing::static_solve::{self, SteadyParams};
use flexwing::system::System;

/// The Newton solve alone, as measured before the stability check existed (BENCHMARKS.md); the
/// check is an eigen solve, timed by the stability benches.
fn newton_only() -> SteadyParams {
    SteadyParams {
        check_stability: false,
        ..Default::default()
    }
}

fn hale_wing(n: usize) -> System {
    let m = flexwing::presets::patil_wing_tip_load(n, 20.0);
    System::new(&m).unwrap()
}

fn bench(c: &mut Criterion) {
    faer::set_global_parallelism(faer::Par::Seq);
    let sizes = [8usize, 32, 128, 1000];
    let mut g = c.benchmark_group("steady_solve_hale_tip_load");
    for &n in &sizes {
        let sys = hale_wing(n);
        let st = static_solve::structure(&sys).unwrap();
        let p = newton_only();
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| static_solve::solve_with(&sys, &st, sys.operating_point(), &p, None).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("steady_solve_including_symbolic_analysis");
    for &n in &sizes {
        let sys = hale_wing(n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| static_solve::solve(&sys, &newton_only(), None).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("modes_6_deformed_hale");
    g.sample_size(10);
    for &n in &sizes {
        let sys = hale_wing(n);
        let sol = static_solve::solve(&sys, &newton_only(), None).unwrap();
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| flexwing::modes::modes(&sys, &sol.x, 6).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("residual_and_jacobian_assembly");
    for &n in &sizes {
        let sys = hale_wing(n);
        let x = sys.initial_state();
        let z = vec![0.0; sys.len()];
        let mut r = vec![0.0; sys.len()];
        let mut a = Vec::new();
        g.bench_with_input(BenchmarkId::new("residual", n), &n, |b, _| {
            b.iter(|| sys.residual(&x, &z, sys.operating_point(), &mut r))
        });
        g.bench_with_input(BenchmarkId::new("jacobian", n), &n, |b, _| {
            b.iter(|| sys.jacobian_a(&x, &z, sys.operating_point(), &mut a))
        });
    }
    g.finish();
}

fn wing_deck(overrides: &[String]) -> flexwing::Model {
    flexwing::deck::parse_str(flexwing::deck::PATIL_WING, "patil", overrides)
        .unwrap()
        .to_model()
        .unwrap()
}

fn bench_stability(c: &mut Criterion) {
    use flexwing::flutter::{sweep, StabilityParams};
    use flexwing::system::SystemOptions;
    faer::set_global_parallelism(faer::Par::Seq);
    let mut g = c.benchmark_group("stability");
    g.sample_size(10);
    // One nonlinear stability point from rest: steady state with airloads and gravity at 25 m/s,
    // 2 deg (4 load steps), pencil, 5 tracked modes, including the in-vacuo modes that seed the
    // tracking. Per-point costs inside a sweep, and 1000 elements: examples/stability_timing.rs.
    for n in [8usize, 64] {
        let m = wing_deck(&[
            format!("wing.elements={n}"),
            "flight.root_aoa_deg=2".into(),
            "gravity.enabled=true".into(),
        ]);
        let params = StabilityParams {
            speeds: vec![25.0],
            modes: 5,
            steady: SteadyParams {
                load_steps: 4,
                ..Default::default()
            },
            ..Default::default()
        };
        g.bench_with_input(BenchmarkId::new("one_nonlinear_point", n), &n, |b, _| {
            b.iter(|| sweep(&m, &SystemOptions::default(), &params).unwrap())
        });
    }
    // Full linear V-g sweep of the 8-element wing, 1-45 m/s every 0.5 m/s, with refinement.
    let m = wing_deck(&[]);
    let speeds: Vec<f64> = (2..=90).map(|i| i as f64 * 0.5).collect();
    let params = StabilityParams {
        speeds,
        modes: 5,
        linear: true,
        ..Default::default()
    };
    g.bench_function("linear_vg_sweep_8el_89_speeds", |b| {
        b.iter(|| sweep(&m, &SystemOptions::default(), &params).unwrap())
    });
    g.finish();
}

/// The free-flying Patil aircraft (issue 9): one trim, the Fig. 10 sweep (two curves, 0.5 m/s
/// steps), flight modes at one speed.
fn bench_aircraft(c: &mut Criterion) {
    use flexwing::flight::FreeFlight;
    let load = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let d = flexwing::deck::read_str(
            flexwing::deck::PATIL_AIRCRAFT,
            flexwing::deck::PATIL_AIRCRAFT_NAME,
            &sets,
        )
        .unwrap();
        let m = d.to_model().unwrap();
        let ff = FreeFlight::new(&m, &d.system_options(true)).unwrap();
        (m, ff)
    };
    let (flexible_model, flexible) = load(&[]);
    let (rigid_model, rigid) = load(&["structure.stiffness_factor=1e4"]);
    let params = SteadyParams::default();
    let mut g = c.benchmark_group("aircraft");
    g.sample_size(20);
    let at25 = flexible.trim_system.operating_point().clone();
    g.bench_function("trim_flexible_25ms", |b| {
        b.iter(|| flexible.trim(&at25, &params, None).unwrap())
    });
    let speeds: Vec<f64> = (0..=30).map(|i| 20.0 + 0.5 * i as f64).collect();
    g.bench_function("fig10_sweep_two_curves_31_speeds", |b| {
        b.iter(|| {
            let f = flexible.sweep(&flexible_model, &at25, &speeds, &params);
            let r = rigid.sweep(&rigid_model, &at25, &speeds, &params);
            (f.points.len(), r.points.len())
        })
    });
    let t = flexible.trim(&at25, &params, None).unwrap();
    g.bench_function("flight_modes_40_roots_25ms", |b| {
        b.iter(|| flexible.flight_modes(&t, 40).unwrap())
    });
    for (name, factor) in [("stiffened_x5", "5"), ("rigid_x1e4", "1e4")] {
        let (_, aircraft) = load(&[&format!("structure.stiffness_factor={factor}")]);
        let t = aircraft.trim(&at25, &params, None).unwrap();
        g.bench_function(format!("flight_modes_40_roots_25ms_{name}"), |b| {
            b.iter(|| aircraft.flight_modes(&t, 40).unwrap())
        });
    }
    g.finish();
}

/// Direct flutter points (issue 11): the Newton solve alone, from a guess whose steady state
/// and eigenpair are computed outside the timing (a sweep's bracket provides them), linear
/// (Table 3) and nonlinear (2°, gravity, the onset near 24.6 m/s); and the adjoint of a point.
fn bench_flutter_point(c: &mut Criterion) {
    use flexwing::flutter::InstabilityKind;
    use flexwing::flutter_point::{BoundarySolver, PointParams};
    use flexwing::system::SystemOptions;
    use num_complex::Complex64;
    let mut g = c.benchmark_group("flutter_point");
    g.sample_size(20);
    for n in [8usize, 64] {
        for (name, linear, u, s, extra) in [
            ("linear", true, 31.0, Complex64::new(-0.2, 22.6), vec![]),
            (
                "nonlinear_2deg_gravity",
                false,
                24.5,
                Complex64::new(-0.048, 18.84),
                vec![
                    "flight.root_aoa_deg=2".to_string(),
                    "gravity.enabled=true".into(),
                ],
            ),
        ] {
            let mut o = extra.clone();
            o.push(format!("wing.elements={n}"));
            let m = wing_deck(&o);
            let sys = System::with_options(&m, &SystemOptions::default()).unwrap();
            let mut p = PointParams {
                linear,
                ..Default::default()
            };
            p.steady.load_steps = 10;
            let solver = BoundarySolver::new(&sys, p).unwrap();
            let guess = solver.guess_at(u, s, None).unwrap();
            g.bench_with_input(BenchmarkId::new(format!("solve_{name}"), n), &n, |b, _| {
                b.iter(|| solver.solve(InstabilityKind::Flutter, &guess).unwrap())
            });
            let point = solver.solve(InstabilityKind::Flutter, &guess).unwrap();
            g.bench_with_input(
                BenchmarkId::new(format!("adjoint_{name}"), n),
                &n,
                |b, _| b.iter(|| solver.adjoint(&point).unwrap()),
            );
        }
    }
    g.finish();
}

/// The analyses as the front ends call them (`flexwing::jobs`), from the deck text: the Rust
/// side of the Python package's call overhead (crates/flexwing-py/bench/overhead.py times the
/// same calls from Python; BENCHMARKS.md).
fn bench_jobs(c: &mut Criterion) {
    use flexwing::{deck, jobs};
    faer::set_global_parallelism(faer::Par::Seq);
    let read = || deck::read_str(deck::PATIL_WING, deck::PATIL_WING_NAME, &[]).unwrap();
    let mut g = c.benchmark_group("jobs");
    g.sample_size(20);
    let request = jobs::FlutterRequest {
        speeds: jobs::speed_grid(20.0, 40.0, 1.0).unwrap(),
        linear: true,
        ..Default::default()
    };
    g.bench_function("flutter_linear_8el_20_40_1", |b| {
        b.iter(|| jobs::flutter_analysis(read(), &request, &mut |_, _| {}).unwrap())
    });
    g.bench_function("modes_8_8el", |b| {
        b.iter(|| {
            let l = jobs::load(read(), false, false).unwrap();
            jobs::modes_analysis(
                &l,
                jobs::ModesRequest {
                    count: 8,
                    deformed: false,
                },
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    bench_jobs,
    bench,
    bench_flutter_point,
    bench_stability,
    bench_time_step,
    bench_aircraft
);
criterion_main!(benches);

/// One implicit-midpoint time step of the wing with airloads at 25 m/s (6 inflow states per
/// element), from its steady state with the element centres pushed 1 cm times their span
/// fraction up (a few Newton iterations), 8 and 1000 elements.
fn bench_time_step(c: &mut Criterion) {
    use flexwing::newton::NewtonParams;
    use flexwing::transient::{Scheme, Transient};
    faer::set_global_parallelism(faer::Par::Seq);
    let mut g = c.benchmark_group("time_step");
    g.sample_size(10);
    for n in [8usize, 1000] {
        let m = wing_deck(&[format!("wing.elements={n}"), "flight.speed=25".into()]);
        let sys = System::new(&m).unwrap();
        let mut x0 = static_solve::solve(&sys, &newton_only(), None).unwrap().x;
        for e in 0..n {
            x0[sys.layout().element(e).u() + 2] += 0.01 * (e as f64 + 0.5) / n as f64;
        }
        let march = Transient::new(&sys).unwrap();
        let newton = NewtonParams::default();
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                let mut s = x0.clone();
                march
                    .step(0.0, &mut s, None, 0.005, Scheme::Theta(0.5), &newton)
                    .unwrap()
            })
        });
    }
    g.finish();
    // A whole march: the wing at 25 m/s released by 1 cm along its first mode, 200 steps of 5 ms
    // with the default scheme (per step: divide by 200).
    let mut g = c.benchmark_group("march_200_steps");
    g.sample_size(10);
    for n in [8usize, 64] {
        let m = wing_deck(&[format!("wing.elements={n}"), "flight.speed=25".into()]);
        let sys = System::new(&m).unwrap();
        let x0 = static_solve::solve(&sys, &newton_only(), None).unwrap().x;
        let modes = flexwing::modes::modes(&sys, &x0, 1).unwrap();
        let start = flexwing::transient::release_along(&sys, &x0, &modes[0].vector, 0.01).unwrap();
        let params = flexwing::transient::TransientParams {
            steps: 200,
            ..Default::default()
        };
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                let march = Transient::new(&sys).unwrap();
                march.run(&start, &params, &mut |_, _| {}).unwrap()
            })
        });
    }
    g.finish();
}
