//! Direct flutter and divergence points (analysis::flutter_point): against the sweeps' refined
//! crossings and the paper's Table 3, checked by an independent eigen solve at the answer; the
//! exact second derivatives against differences of the analytic Jacobian; the adjoint
//! sensitivities against central differences of converged flutter speeds.

mod common;
use common::wing;

use flexwing::eigen::{eigen_near, Pencil};
use flexwing::flutter::{sweep, Crossing, InstabilityKind, StabilityParams, StabilityResult};
use flexwing::flutter_point::{BoundaryGuess, BoundaryPoint, BoundarySolver, PointParams};
use flexwing::static_solve::SteadyParams;
use flexwing::system::{System, SystemOptions};
use flexwing::Model;
use num_complex::Complex64;

fn speeds(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step).round() as usize;
    (0..=n).map(|i| from + step * i as f64).collect()
}

fn system(model: &Model) -> System {
    System::with_options(model, &SystemOptions::default()).unwrap()
}

fn params(linear: bool) -> PointParams {
    let mut p = PointParams {
        linear,
        ..Default::default()
    };
    p.steady.load_steps = 10;
    p
}

/// A sweep whose crossings are refined to 1e-7 m/s (root finding on the tracked root).
fn fine_sweep(model: &Model, linear: bool, range: (f64, f64, f64)) -> StabilityResult {
    let params = StabilityParams {
        speeds: speeds(range.0, range.1, range.2),
        modes: 5,
        linear,
        speed_tolerance: 1e-7,
        steady: SteadyParams {
            load_steps: 10,
            ..Default::default()
        },
    };
    sweep(model, &SystemOptions::default(), &params).unwrap()
}

/// The guess a sweep's bracket gives for a flutter crossing: the tracked root at the last
/// speed below it.
fn bracket_guess(r: &StabilityResult, mode: usize, speed: f64) -> BoundaryGuess {
    let below = r.points.iter().rfind(|p| p.speed < speed).unwrap();
    BoundaryGuess {
        speed: below.speed,
        eigenvalue: below.eigenvalues[mode],
        state: None,
        vector: None,
    }
}

/// The independent check: a Krylov search of the pencil at the answer finds a root on the
/// imaginary axis at iω.
fn assert_root_on_axis(system: &System, p: &BoundaryPoint) {
    let inputs = system.operating_point().at_speed(p.speed);
    let pencil = Pencil::at_steady_state(system, &p.state, &inputs).unwrap();
    let target = Complex64::new(0.0, p.frequency);
    let shift = target + Complex64::new(1e-3, 1e-3);
    let root = eigen_near(&pencil, shift, 3)
        .unwrap()
        .into_iter()
        .map(|e| e.value)
        .min_by(|a, b| (a - target).norm().total_cmp(&(b - target).norm()))
        .unwrap();
    assert!(
        (root - target).norm() < 1e-7 * (1.0 + p.frequency),
        "the root at {} m/s is {root}, not {target}",
        p.speed
    );
}

/// The direct point equals the sweep's crossing refined to 1e-7 m/s.
fn assert_matches(p: &BoundaryPoint, c: &Crossing) {
    assert!(
        (p.speed - c.speed).abs() < 1e-6,
        "{} vs {}",
        p.speed,
        c.speed
    );
    assert!(
        (p.frequency - c.frequency).abs() < 1e-5,
        "{} vs {}",
        p.frequency,
        c.frequency
    );
}

/// The last Newton steps shrink quadratically (step k+1 below 10 (step k)²).
fn assert_quadratic(p: &BoundaryPoint) {
    let h = &p.step_history;
    let (a, b) = (h[h.len() - 3], h[h.len() - 2]);
    assert!(b < 10.0 * a * a, "not quadratic: {h:?}");
}

#[test]
fn linear_flutter_and_divergence_points_match_the_refined_sweep_and_table3() {
    let model = wing(&[]);
    let sys = system(&model);
    let solver = BoundarySolver::new(&sys, params(true)).unwrap();
    let r = fine_sweep(&model, true, (20.0, 42.0, 1.0));
    let crossing = |kind| {
        r.crossings
            .iter()
            .find(|c| c.kind == kind && c.onset)
            .unwrap()
    };
    let (cf, cd) = (
        crossing(InstabilityKind::Flutter),
        crossing(InstabilityKind::Divergence),
    );
    // From the sweep's bracket (the tracked root one speed step below).
    let f = solver
        .solve(
            InstabilityKind::Flutter,
            &bracket_guess(&r, cf.mode.unwrap(), cf.speed),
        )
        .unwrap();
    // Divergence from the real root nearest zero at 36 m/s.
    let g = solver
        .guess_at(36.0, Complex64::new(0.0, 0.0), None)
        .unwrap();
    let d = solver.solve(InstabilityKind::Divergence, &g).unwrap();
    // The sweep's root finding converges to the same points (to its 1e-7 m/s).
    assert_matches(&f, cf);
    assert_matches(&d, cd);
    // Paper Table 3: flutter 32.21 m/s at 22.61 rad/s, divergence 37.29 m/s (0.5 %, as the
    // sweep's own test in aeroelastic.rs).
    assert!((f.speed - 32.21).abs() / 32.21 < 0.005, "{}", f.speed);
    assert!(
        (f.frequency - 22.61).abs() / 22.61 < 0.01,
        "{}",
        f.frequency
    );
    assert!((d.speed - 37.29).abs() / 37.29 < 0.005, "{}", d.speed);
    // Newton: a handful of iterations, the last steps quadratic.
    for p in [&f, &d] {
        assert!(p.iterations <= 8, "{:?}", p.step_history);
        assert_quadratic(p);
        assert!(p.eigen_residual < 1e-12, "{}", p.eigen_residual);
        assert_root_on_axis(&sys, p);
    }
}

#[test]
fn nonlinear_flutter_onset_and_offset_match_the_refined_sweep() {
    // Fig. 7 case: root angle 2°, gravity. The sweep finds an onset near 24.6 m/s and an
    // offset near 29.4 m/s (aeroelastic.rs).
    let model = wing(&["flight.root_aoa_deg=2", "gravity.enabled=true"]);
    let sys = system(&model);
    let solver = BoundarySolver::new(&sys, params(false)).unwrap();
    let r = fine_sweep(&model, false, (2.0, 32.0, 0.5));
    let flutter: Vec<_> = r
        .crossings
        .iter()
        .filter(|c| c.kind == InstabilityKind::Flutter)
        .collect();
    assert_eq!(flutter.len(), 2, "{:?}", r.crossings);
    for c in flutter {
        let p = solver
            .solve(
                InstabilityKind::Flutter,
                &bracket_guess(&r, c.mode.unwrap(), c.speed),
            )
            .unwrap();
        assert_matches(&p, c);
        // Quadratic convergence is the test that the second derivatives are exact.
        assert_quadratic(&p);
        assert_root_on_axis(&sys, &p);
    }
}

#[test]
fn exact_second_derivatives_match_differences_of_the_analytic_jacobian() {
    // A deformed state (2°, gravity, 25 m/s) with a complex vector and root: the dual-number
    // complex step against central differences of the analytic pencil product.
    let model = wing(&["flight.root_aoa_deg=2", "gravity.enabled=true"]);
    let sys = system(&model);
    let solver = BoundarySolver::new(&sys, params(false)).unwrap();
    let g = solver
        .guess_at(25.0, Complex64::new(-0.1, 18.0), None)
        .unwrap();
    let (x, phi) = (g.state.unwrap(), g.vector.unwrap());
    let s = g.eigenvalue;
    let n = x.len();
    let w: Vec<f64> = (0..n).map(|i| ((i * 7 % 13) as f64 - 6.0) / 6.0).collect();
    let exact = solver.pencil_product_derivative(&x, 25.0, s, &phi, &w);
    let product = |t: f64| -> Vec<Complex64> {
        let xt: Vec<f64> = x.iter().zip(&w).map(|(a, b)| a + t * b).collect();
        let inputs = sys.operating_point().at_speed(25.0);
        let pencil = Pencil::at_steady_state(&sys, &xt, &inputs).unwrap();
        let av = pencil_apply(&pencil.a, &phi);
        let bv = pencil_apply(&pencil.b, &phi);
        av.iter().zip(&bv).map(|(a, b)| a + s * b).collect()
    };
    let h = 1e-5;
    let (up, down) = (product(h), product(-h));
    let fd: Vec<Complex64> = up
        .iter()
        .zip(&down)
        .map(|(a, b)| (a - b) / (2.0 * h))
        .collect();
    let scale = fd.iter().map(|c| c.norm()).fold(0.0, f64::max);
    let worst = exact
        .iter()
        .zip(&fd)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(scale > 1e-3, "a trivial check: {scale}");
    assert!(worst < 1e-7 * scale, "worst {worst:e}, scale {scale:e}");
}

fn pencil_apply(m: &faer::sparse::SparseColMat<usize, f64>, v: &[Complex64]) -> Vec<Complex64> {
    let mut y = vec![Complex64::new(0.0, 0.0); m.nrows()];
    for (j, vj) in v.iter().enumerate() {
        for (i, a) in m.row_idx_of_col(j).zip(m.val_of_col(j)) {
            y[i] += *a * vj;
        }
    }
    y
}

/// The flutter onset of the 2°/gravity wing (from a guess at 24.5 m/s near the tracked root)
/// with one more override.
fn onset_with(base: &[&str], extra: Option<String>, linear: bool) -> (System, BoundaryPoint) {
    let mut o: Vec<&str> = base.to_vec();
    if let Some(e) = &extra {
        o.push(e);
    }
    let sys = system(&wing(&o));
    let solver = BoundarySolver::new(&sys, params(linear)).unwrap();
    let (u, s) = if linear {
        (31.0, Complex64::new(-0.2, 22.6))
    } else {
        (24.5, Complex64::new(-0.048, 18.84))
    };
    let g = solver.guess_at(u, s, None).unwrap();
    let p = solver.solve(InstabilityKind::Flutter, &g).unwrap();
    (sys, p)
}

fn check_sensitivities(base: &[&str], linear: bool, parameters: &[(&str, f64)]) {
    let (sys, point) = onset_with(base, None, linear);
    let solver = BoundarySolver::new(&sys, params(linear)).unwrap();
    let adjoint = solver.adjoint(&point).unwrap();
    for &(path, value) in parameters {
        let at = |v: f64| format!("{path}={v}");
        // Adjoint: residuals of the systems at q ± 1e-6 q.
        let h = 1e-6 * value.abs();
        let minus = system(&wing(&[base, &[at(value - h).as_str()]].concat()));
        let plus = system(&wing(&[base, &[at(value + h).as_str()]].concat()));
        let sens = solver.sensitivity(&adjoint, &minus, &plus, h).unwrap();
        // Central differences of the converged flutter point (Richardson from steps 2e-4 q
        // and 1e-4 q, fourth order): independent of the adjoint.
        let fd = |step: f64| {
            let hi = onset_with(base, Some(at(value + step)), linear).1;
            let lo = onset_with(base, Some(at(value - step)), linear).1;
            (
                (hi.speed - lo.speed) / (2.0 * step),
                (hi.frequency - lo.frequency) / (2.0 * step),
            )
        };
        let (a, b) = (fd(2e-4 * value.abs()), fd(1e-4 * value.abs()));
        let du = (4.0 * b.0 - a.0) / 3.0;
        let dw = (4.0 * b.1 - a.1) / 3.0;
        eprintln!(
            "{path}: dU/dq adjoint {:.9e} fd {du:.9e}; dω/dq adjoint {:.9e} fd {dw:.9e}",
            sens.speed, sens.frequency
        );
        assert!(
            (sens.speed - du).abs() <= 1e-5 * du.abs(),
            "{path}: dU/dq {} vs {du}",
            sens.speed
        );
        assert!(
            (sens.frequency - dw).abs() <= 1e-5 * dw.abs(),
            "{path}: dω/dq {} vs {dw}",
            sens.frequency
        );
    }
}

#[test]
fn nonlinear_flutter_sensitivities_match_differences_of_the_flutter_speed() {
    check_sensitivities(
        &["flight.root_aoa_deg=2", "gravity.enabled=true"],
        false,
        &[
            ("wing.section.GJ", 1.0e4),
            ("wing.section.EI2", 2.0e4),
            ("wing.section.mu", 0.75),
            ("wing.section.i11", 0.1),
            ("wing.aero.lift_slope", std::f64::consts::TAU),
            ("flight.density", 0.0889),
        ],
    );
}

#[test]
fn linear_flutter_sensitivities_match_differences_of_the_flutter_speed() {
    check_sensitivities(
        &[],
        true,
        &[
            ("wing.section.GJ", 1.0e4),
            ("wing.section.i11", 0.1),
            ("wing.aero.chord", 1.0),
            ("flight.density", 0.0889),
        ],
    );
}

#[test]
fn nonlinear_divergence_point_matches_the_refined_sweep() {
    // The gravity wing at 0 deg diverges at about 37.84 m/s in the nonlinear analysis (a real
    // root through zero). The direct solve from the sweep's bracket must give the sweep's
    // crossing refined to 1e-7 m/s, with a root at zero at the answer.
    let model = wing(&["gravity.enabled=true"]);
    let sys = system(&model);
    let r = fine_sweep(&model, false, (30.0, 40.0, 0.5));
    let c = r
        .crossings
        .iter()
        .find(|c| c.kind == InstabilityKind::Divergence)
        .unwrap();
    let solved = flexwing::flutter_point::solve_crossings(&sys, params(false), &r).unwrap();
    let p = r
        .crossings
        .iter()
        .zip(&solved)
        .find(|(k, _)| k.kind == InstabilityKind::Divergence)
        .map(|(_, p)| p.as_ref().unwrap().clone())
        .unwrap();
    assert!(
        (p.speed - c.speed).abs() < 1e-6,
        "{} vs {}",
        p.speed,
        c.speed
    );
    assert_eq!(p.frequency, 0.0);
    assert!(p.eigen_residual < 1e-10, "{}", p.eigen_residual);
    // Independent: the pencil at the answer has a real root at zero.
    let inputs = sys.operating_point().at_speed(p.speed);
    let pencil = Pencil::at_steady_state(&sys, &p.state, &inputs).unwrap();
    let root = eigen_near(&pencil, Complex64::new(1e-3, 0.0), 3)
        .unwrap()
        .into_iter()
        .map(|e| e.value)
        .min_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap();
    assert!(root.norm() < 1e-7, "{root}");
}
