//! The free-flying aircraft in time (issue 9): the histories of the nearly rigid aircraft
//! released along its phugoid and short period against their eigenvalues, the response to a small
//! elevator step, and full turns of a free body without air or gravity (chart switches, conserved
//! momentum and energy).
//!
//! Formulation A (theory.md §4.2): frame a translates at the flight velocity, the structure's own
//! u, θ carry the rigid-body motion, every control is an input of the free-free dynamics system
//! (its row s_k − inputs.controls[k] = 0), so a control is moved through `Inputs.controls`.
//!
//! How the period and the decay rate are measured ([`fit_damped_sinusoid`]): a least-squares fit
//! of y(t) = c + e^{σt} (A cos ωt + B sin ωt) to the sampled history, all five parameters by
//! Levenberg-Marquardt, started from a Prony estimate (the two-term recurrence
//! y_{n+1} = a y_n + b y_{n−1} + d, exact for one damped sinusoid plus a constant) so that the
//! eigenvalue is never used as a start. σ is compared with Re s, ω (period 2π/ω) with Im s.

mod common;

use common::aircraft;
use flexwing::flight::{first_of, FlightMode, FlightModeKind, FreeFlight};
use flexwing::prelude::*;
use flexwing::rotation::{c_matrix, rotation_vector, CHART_SWITCH};
use flexwing::transient::release_along;
use flexwing::trim::TrimSolution;
use nalgebra::{Matrix3, Matrix5, Matrix6, Rotation3, Vector3, Vector5, Vector6};
use num_complex::Complex64;

/// The nearly rigid aircraft (every stiffness x1e4, theory.md §10.2 step (i); the deck's own
/// variant) trimmed at the deck's 25 m/s, level, 20 km, with its classified flight roots.
fn nearly_rigid_trim() -> (Model, FreeFlight, TrimSolution, Vec<FlightMode>) {
    let model = aircraft(&["structure.stiffness_factor=1e4"]);
    let ff = FreeFlight::new(&model, &SystemOptions::default()).unwrap();
    let inputs = ff.trim_system.operating_point().clone();
    let trim = ff.trim(&inputs, &SteadyParams::default(), None).unwrap();
    let modes = ff.flight_modes(&trim, 40).unwrap();
    (model, ff, trim, modes)
}

/// The largest real part of the flight roots (neutral translations and heading left out): the
/// growth rate a free motion about the trim may have to first order, for `run_checked`, from
/// the classified roots (the spiral of the rigid aircraft is unstable, +0.088 1/s).
fn flight_growth_rate(modes: &[FlightMode]) -> f64 {
    modes
        .iter()
        .filter(|m| m.name != FlightModeKind::Neutral)
        .map(|m| m.eigenvalue.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Pitch attitude of node `j`: first component of its rotation vector (trim.rs `attitude`).
fn pitch_of(system: &System, x: &[f64], j: usize) -> f64 {
    rotation_vector(&system.node_state(x, j).theta)[0]
}

/// Prony estimate of the root s of a sampled damped sinusoid plus a constant (samples spaced
/// `h`): least squares for y_{n+1} = a y_n + b y_{n−1} + d, then z² = a z + b, s = ln z / h.
fn prony(h: f64, y: &[f64]) -> Complex64 {
    let mut n3 = Matrix3::zeros();
    let mut r3 = Vector3::zeros();
    for w in y.windows(3) {
        let row = Vector3::new(w[1], w[0], 1.0);
        n3 += row * row.transpose();
        r3 += row * w[2];
    }
    let sol = n3.lu().solve(&r3).expect("Prony normal equations");
    let (a, b) = (sol[0], sol[1]);
    let z = (Complex64::new(a, 0.0) + Complex64::new(a * a + 4.0 * b, 0.0).sqrt()) / 2.0;
    let z = if z.im < 0.0 { z.conj() } else { z };
    z.ln() / h
}

/// A damped-sinusoid fit of a history.
#[derive(Debug, Clone, Copy)]
struct Fit {
    /// Decay rate σ [1/s].
    sigma: f64,
    /// Angular frequency ω [rad/s].
    omega: f64,
    /// RMS residual over the largest excursion from the fitted constant.
    misfit: f64,
}

/// Least-squares fit of y(t) = c + e^{σ(t−t0)} (A cos ω(t−t0) + B sin ω(t−t0)) to uniformly
/// sampled (t, y), see the module notes.
fn fit_damped_sinusoid(t: &[f64], y: &[f64]) -> Fit {
    // Prony on about 50 of the samples, so that one step is a fair fraction of a period.
    let k = (t.len() / 50).max(1);
    let sub: Vec<f64> = y.iter().step_by(k).copied().collect();
    let s0 = prony(t[k] - t[0], &sub);
    let t0 = t[0];
    let model = |p: &[f64; 5], tt: f64| {
        let e = (p[3] * tt).exp();
        let (c, s) = ((p[4] * tt).cos(), (p[4] * tt).sin());
        let osc = p[1] * c + p[2] * s;
        let gradient = Vector5::new(
            1.0,
            e * c,
            e * s,
            tt * e * osc,
            tt * e * (p[2] * c - p[1] * s),
        );
        (p[0] + e * osc, gradient)
    };
    let cost = |p: &[f64; 5]| -> f64 {
        t.iter()
            .zip(y)
            .map(|(&ti, &yi)| (yi - model(p, ti - t0).0).powi(2))
            .sum()
    };
    // The linear coefficients (c, A, B) at the Prony root.
    let mut p = [0.0, 0.0, 0.0, s0.re, s0.im];
    let mut n3 = Matrix3::zeros();
    let mut r3 = Vector3::zeros();
    for (&ti, &yi) in t.iter().zip(y) {
        let g = model(&p, ti - t0).1;
        let row = Vector3::new(g[0], g[1], g[2]);
        n3 += row * row.transpose();
        r3 += row * yi;
    }
    let l = n3.lu().solve(&r3).expect("linear coefficients");
    p[..3].copy_from_slice(l.as_slice());
    // Levenberg-Marquardt on all five parameters.
    let mut mu = 1e-6;
    let mut c0 = cost(&p);
    for _ in 0..200 {
        let mut jtj = Matrix5::zeros();
        let mut jtr = Vector5::zeros();
        for (&ti, &yi) in t.iter().zip(y) {
            let (f, g) = model(&p, ti - t0);
            jtj += g * g.transpose();
            jtr += g * (yi - f);
        }
        let mut damped = jtj;
        for i in 0..5 {
            damped[(i, i)] *= 1.0 + mu;
        }
        let Some(dp) = damped.cholesky().map(|c| c.solve(&jtr)) else {
            mu *= 10.0;
            continue;
        };
        let trial: [f64; 5] = std::array::from_fn(|i| p[i] + dp[i]);
        let c1 = cost(&trial);
        if c1.is_finite() && c1 <= c0 {
            let converged = dp[3].abs() + dp[4].abs() < 1e-14 * (1.0 + p[3].abs() + p[4].abs());
            p = trial;
            c0 = c1;
            mu = (mu * 0.1).max(1e-12);
            if converged {
                break;
            }
        } else {
            mu *= 10.0;
            if mu > 1e12 {
                break;
            }
        }
    }
    let big = y.iter().map(|v| (v - p[0]).abs()).fold(0.0, f64::max);
    Fit {
        sigma: p[3],
        omega: p[4],
        misfit: (c0 / t.len() as f64).sqrt() / big,
    }
}

/// Relative differences (σ/Re s − 1, ω/Im s − 1) of a fit from an eigenvalue.
fn relative_errors(fit: &Fit, s: Complex64) -> (f64, f64) {
    (fit.sigma / s.re - 1.0, fit.omega / s.im - 1.0)
}

/// Release the trim along `mode` (largest element-centre displacement `amplitude` [m]), march
/// `duration` s with `scheme` and step `dt` (checked for spurious growth against the flight
/// roots), and fit the pitch attitude and the forward displacement of the reference node over
/// [from, duration].
#[allow(clippy::too_many_arguments)]
fn release_and_fit(
    ff: &FreeFlight,
    trim: &TrimSolution,
    modes: &[FlightMode],
    mode: &FlightMode,
    amplitude: f64,
    scheme: Scheme,
    dt: f64,
    duration: f64,
    from: f64,
) -> (Fit, Fit) {
    let system = &ff.dynamics;
    let reference = ff.reference();
    let x0 = release_along(system, &trim.steady.x, &mode.vector, amplitude).unwrap();
    let march = Transient::at(system, &trim.inputs).unwrap();
    let params = TransientParams {
        dt,
        steps: (duration / dt).round() as usize,
        scheme,
        ..Default::default()
    };
    let (mut t, mut pitch, mut forward) = (Vec::new(), Vec::new(), Vec::new());
    let clock = std::time::Instant::now();
    let rate = flight_growth_rate(modes);
    let report = march
        .run_checked(&x0, &trim.steady.x, rate, &params, &mut |time, x| {
            // From `from` on: the node unknowns are algebraic, the t = 0 sample holds the trim's
            // (release_along perturbs the differential unknowns only), and the fast inflow lags
            // (Re s ≈ −3 1/s and faster) need a moment to die out. With the midpoint rule the
            // algebraic unknowns are mid-step values (time − dt/2): a constant shift of the time
            // axis, which changes neither σ nor ω.
            if time >= from - 1e-9 {
                t.push(time);
                pitch.push(pitch_of(system, x, reference));
                forward.push(system.node_state(x, reference).u[1]);
            }
        })
        .unwrap();
    assert!(
        report.failure.is_none() && report.steps == params.steps,
        "{:?} release along the {:?}: {report:?}",
        scheme,
        mode.name
    );
    let fits = (
        fit_damped_sinusoid(&t, &pitch),
        fit_damped_sinusoid(&t, &forward),
    );
    println!(
        "{:?} s = {:.6}: {scheme:?} dt {dt} s, {} steps, {} Newton iterations, {:.2?} (growth bound rate {rate:.4} 1/s)",
        mode.name,
        mode.eigenvalue,
        report.steps,
        report.iterations,
        clock.elapsed()
    );
    for (what, f) in [("pitch", &fits.0), ("forward u", &fits.1)] {
        let (es, ew) = relative_errors(f, mode.eigenvalue);
        println!(
            "  {what:9}: sigma {:.6} ({:+.3} %), omega {:.6} ({:+.3} %), period {:.4} s, misfit {:.1e}",
            f.sigma,
            100.0 * es,
            f.omega,
            100.0 * ew,
            std::f64::consts::TAU / f.omega,
            f.misfit
        );
    }
    fits
}

/// The tolerance: "period and decay rate of the history match the eigenvalues within 2 %".
const HISTORY_TOLERANCE: f64 = 0.02;

#[test]
fn the_phugoid_history_has_the_period_and_decay_rate_of_its_eigenvalue() {
    let (_, ff, trim, modes) = nearly_rigid_trim();
    let phugoid = first_of(&modes, FlightModeKind::Phugoid).unwrap();
    let s = phugoid.eigenvalue;
    // The root is the phugoid of theory.md §10.1-10.2 (|s| about 0.3 rad/s at 25 m/s; the rigid
    // 4x4 of §10.2 gives 0.293 rad/s, ζ = 0.084; computed: s = −0.0278 + 0.2975i, ζ = 0.093).
    assert!((0.25..0.35).contains(&s.norm()) && s.re < 0.0, "{s}");
    // Period 2π/Im s ≈ 21.1 s: 65 s are three periods, over which it decays to e^{65 Re s} ≈
    // 16 %. The first 2 s are left out of the fit (see release_and_fit). Amplitude 0.1 m: the
    // speed change is then ≈ 0.03 m/s, so nonlinear effects (second order) stay far below 2 %.
    // dt = 0.05 s resolves the phugoid (420 steps a period) and both schemes converged to 0.02 %
    // at it (halving dt changed σ and ω by less than 0.02 %); BDF2 damps the unresolved inflow
    // and elastic roots, the midpoint rule does not but is not disturbed by them here.
    for scheme in [Scheme::Bdf2, Scheme::Theta(0.5)] {
        let (pitch, forward) =
            release_and_fit(&ff, &trim, &modes, phugoid, 0.1, scheme, 0.05, 65.0, 2.0);
        for (what, f) in [("pitch", pitch), ("forward displacement", forward)] {
            let (es, ew) = relative_errors(&f, s);
            assert!(
                es.abs() < HISTORY_TOLERANCE && ew.abs() < HISTORY_TOLERANCE,
                "{scheme:?}, {what}: decay rate {} and frequency {} against the eigenvalue {s}",
                f.sigma,
                f.omega
            );
            // The history is one damped sinusoid (nothing else left after 2 s).
            assert!(f.misfit < 1e-3, "{scheme:?}, {what}: misfit {}", f.misfit);
        }
    }
}

#[test]
fn the_short_period_history_has_the_frequency_and_decay_rate_of_its_eigenvalue() {
    let (_, ff, trim, modes) = nearly_rigid_trim();
    let short = first_of(&modes, FlightModeKind::ShortPeriod).unwrap();
    let s = short.eigenvalue;
    // The root is the short period of theory.md §10.1 (|s| about 5 rad/s, heavily damped;
    // computed: s = −3.918 + 3.513i, |s| = 5.26 rad/s, ζ = 0.745).
    assert!(
        (4.0..6.5).contains(&s.norm()) && short.damping_ratio > 0.6,
        "{s}"
    );
    // Heavily damped: over its first 1.5 s (0.84 of a period of 1.79 s) the motion falls to
    // e^{1.5 Re s} ≈ 0.3 % of its start, so the fit of a damped sinusoid over [0.05, 1.5] s is
    // dominated by the first half-cycle and measures both σ and ω. Amplitude 1 mm (pitch about
    // 1e-4 rad): at 1 cm the fitted ω is off by 0.06 %, at 1 mm by 0.01 % (the tail of the
    // window is where a second-order contamination shows against a decayed signal).
    // dt = 0.01 s: |s| Δt = 0.05. Halving dt (0.02, 0.01, 0.005, 0.0025 s) takes the error in
    // ω from 0.48 to 0.12, 0.034 and 0.013 % with BDF2 (second order), from 0.12 to 0.033, 0.012
    // and 0.007 % with the midpoint rule. Only the pitch is fitted: the short period hardly
    // changes the speed (its forward displacement is 4 % off a damped sinusoid).
    for scheme in [Scheme::Bdf2, Scheme::Theta(0.5)] {
        let (pitch, _) = release_and_fit(&ff, &trim, &modes, short, 0.001, scheme, 0.01, 1.5, 0.05);
        let (es, ew) = relative_errors(&pitch, s);
        assert!(
            es.abs() < HISTORY_TOLERANCE && ew.abs() < HISTORY_TOLERANCE,
            "{scheme:?}: decay rate {} and frequency {} against the eigenvalue {s}",
            pitch.sigma,
            pitch.omega
        );
        assert!(pitch.misfit < 1e-3, "{scheme:?}: misfit {}", pitch.misfit);
    }
}

/// Vertical (a3) airload on the nodes of `member` [N] at the state `x` with rates `xdot`: the
/// residual minus the residual at zero air density, in the node force rows, unscaled and with
/// the sign of a load (the airloads are the only terms of the residual that depend on the
/// density, and they enter the end-node rows as −ΔL/2 T f_B). A node shared with another lifting
/// member also carries that member's share: the horizontal tail's centre node (the boom end)
/// carries half of the fin's lowest element, whose vertical airload is of order 0.01 N (its drag
/// tilted by the pitch).
fn vertical_airload(
    system: &System,
    model: &Model,
    member: &str,
    x: &[f64],
    xdot: &[f64],
    inputs: &Inputs,
) -> f64 {
    let n = system.len();
    let (mut with_air, mut without) = (vec![0.0; n], vec![0.0; n]);
    system.residual(x, xdot, inputs, &mut with_air);
    let mut vacuum = inputs.clone();
    vacuum.flight.air_density = 0.0;
    system.residual(x, xdot, &vacuum, &mut without);
    let weights = system.layout().row_scale();
    let m = model.members.iter().find(|m| m.name == member).unwrap();
    m.nodes
        .iter()
        .map(|&j| {
            let row = system.layout().node(j).start() + 2;
            -(with_air[row] - without[row]) / weights[row]
        })
        .sum()
}

/// The response to an elevator step of `step` [rad] from the trim, marched `steps` × `dt` with
/// BDF2: (time, pitch change [rad], horizontal-tail vertical airload [N]) after every step.
fn elevator_step(
    model: &Model,
    ff: &FreeFlight,
    trim: &TrimSolution,
    step: f64,
    dt: f64,
    steps: usize,
) -> Vec<(f64, f64, f64)> {
    let system = &ff.dynamics;
    let elevator = model.control_by_name("elevator").unwrap();
    let mut inputs = trim.inputs.clone();
    inputs.controls[elevator] += step;
    let march = Transient::at(system, &inputs).unwrap();
    let params = TransientParams {
        dt,
        steps,
        scheme: Scheme::Bdf2,
        ..Default::default()
    };
    let differential = march.differential().to_vec();
    let mut states: Vec<Vec<f64>> = Vec::new();
    let mut out = Vec::new();
    let report = march
        .run(&trim.steady.x, &params, &mut |t, x| {
            // The rates the scheme used: backward Euler for the first step, BDF2 after.
            let rate = |i: usize| match states.as_slice() {
                [] => 0.0,
                [p] => (x[i] - p[i]) / dt,
                [.., q, p] => (3.0 * x[i] - 4.0 * p[i] + q[i]) / (2.0 * dt),
            };
            let xdot: Vec<f64> = (0..x.len())
                .map(|i| if differential[i] { rate(i) } else { 0.0 })
                .collect();
            if !states.is_empty() {
                out.push((
                    t,
                    pitch_of(system, x, ff.reference()) - trim.pitch,
                    vertical_airload(system, model, "htail", x, &xdot, &inputs),
                ));
            }
            states.push(x.to_vec());
        })
        .unwrap();
    assert!(report.failure.is_none(), "{report:?}");
    out
}

#[test]
fn a_small_elevator_step_gives_the_expected_pitch_response() {
    let (model, ff, trim, _) = nearly_rigid_trim();
    let system = &ff.dynamics;
    let zero = vec![0.0; system.len()];
    let tail_lift = vertical_airload(system, &model, "htail", &trim.steady.x, &zero, &trim.inputs);
    // The measured quantity is the tail lift: at trim it is that of the independent strip-theory
    // trim of the rigid aircraft (flexwing::aircraft::rigid, 27.735 N; theory.md §10.2 quotes
    // 27.8 N for these data). Computed: 27.728 N.
    let setup =
        flexwing::aircraft::rigid::TrimSetup::by_name(&model, "elevator", "thrust").unwrap();
    let flight = flexwing::aircraft::rigid::SteadyFlight::from_model(&model);
    let rigid = flexwing::aircraft::rigid::rigid_trim(&model, &flight, &setup).unwrap();
    assert!(
        (tail_lift - rigid.tail_lift).abs() < 0.01 * rigid.tail_lift.abs(),
        "tail lift at trim {tail_lift} N, rigid trim {} N",
        rigid.tail_lift
    );
    // The instantaneous change of the tail lift: ½ρU² S_h c_lδ Δδ with the deck's ρ = 0.0889
    // kg/m^3, U = 25 m/s, S_h = 5 m × 0.5 m and c_lδ = 2.5 /rad (models/patil-aircraft.toml):
    // 3.03 N per degree (to a few % more or less: the chordwise speed is U cos α, the lift
    // tilted by α, the flap also changes the drag and the suction). After the first step
    // (0.01 s) the tail has begun to move (the pitch rate and its heave raise its angle of
    // attack), which gives some of it back (computed: 0.936 of it).
    let one_degree = 1f64.to_radians();
    let per_degree = 0.5 * 0.0889 * 25.0f64.powi(2) * (5.0 * 0.5) * 2.5 * one_degree;
    let (dt, steps) = (0.01, 200);
    // Trailing edge up (negative in flexwing's convention) and down.
    let up = elevator_step(&model, &ff, &trim, -one_degree, dt, steps);
    let down = elevator_step(&model, &ff, &trim, one_degree, dt, steps);
    for (history, sign, what) in [
        (&up, 1.0, "trailing edge up"),
        (&down, -1.0, "trailing edge down"),
    ] {
        // At first the tail lift falls (rises) by about the flap increment.
        let first = (history[0].2 - tail_lift) / (-sign * per_degree);
        assert!(
            (0.8..1.05).contains(&first),
            "{what}: the tail lift changed by {} N after the first step, expected about {} N",
            history[0].2 - tail_lift,
            -sign * per_degree
        );
        // Nose up (down) from the first step on (computed: 5e-4 deg after 0.01 s), and by far
        // more than noise after 2 s: at least 0.5 deg (computed: 1.36 deg; the march's lateral
        // round-off drift is 1e-11 m).
        assert!(
            history.iter().all(|&(_, pitch, _)| sign * pitch > 0.0),
            "{what}: the pitch change has the wrong sign somewhere"
        );
        let (t_end, pitch_end, _) = *history.last().unwrap();
        assert!((t_end - 2.0).abs() < 1e-9);
        assert!(
            sign * pitch_end > 0.5f64.to_radians(),
            "{what}: pitch change {} deg after 2 s",
            pitch_end.to_degrees()
        );
        println!(
            "{what}: tail lift {tail_lift:.4} -> {:.4} N after {dt} s ({first:.3} of {per_degree:.3} N), \
             pitch change {:+.4} deg after 2 s",
            history[0].2,
            pitch_end.to_degrees()
        );
    }
    // A 1 degree step is small: the two responses mirror each other (computed: 0.4 %).
    let (a, b) = (up.last().unwrap().1, down.last().unwrap().1);
    assert!((a + b).abs() < 0.02 * a.abs(), "{a} vs {b}");
}

/// B → a rotation of element `e` at the state `x`.
fn element_rotation(system: &System, x: &[f64], e: usize) -> Matrix3<f64> {
    c_matrix(&system.element_state(x, e).theta).transpose() * system.element_frame(e)
}

/// Each element's 6x6 mass matrix per unit length (B-components, lumped masses smeared in as
/// the system does), read off the momenta [P; H] = M [V; Ω] that `System::initial_state_at`
/// gives the rigid motions of frame a with unit velocities and unit angular velocities.
fn element_mass_matrices(system: &System, model: &Model) -> Vec<Matrix6<f64>> {
    let probe = |v: Vector3<f64>, w: Vector3<f64>| {
        let mut inputs = system.operating_point().clone();
        inputs.flight.velocity = v;
        inputs.flight.angular_velocity = w;
        system.initial_state_at(&inputs)
    };
    let zero = Vector3::zeros();
    let linear: Vec<Vec<f64>> = (0..3).map(|k| probe(Vector3::ith(k, 1.0), zero)).collect();
    let angular: Vec<Vec<f64>> = (0..3).map(|k| probe(zero, Vector3::ith(k, 1.0))).collect();
    (0..system.n_elements())
        .map(|e| {
            let cba = system.element_frame(e).transpose();
            let r = model.elements[e].midpoint;
            let momenta = |x: &[f64]| {
                let s = system.element_state(x, e);
                Vector6::new(s.p[0], s.p[1], s.p[2], s.h[0], s.h[1], s.h[2])
            };
            // Columns: [V; Ω] = [Cᵀe_k; 0] and [Cᵀ(e_k × r); Cᵀe_k], and their momenta.
            let (mut vw, mut ph) = (Matrix6::zeros(), Matrix6::zeros());
            for k in 0..3 {
                let ek = Vector3::ith(k, 1.0);
                vw.fixed_view_mut::<3, 1>(0, k).copy_from(&(cba * ek));
                vw.fixed_view_mut::<3, 1>(0, 3 + k)
                    .copy_from(&(cba * ek.cross(&r)));
                vw.fixed_view_mut::<3, 1>(3, 3 + k).copy_from(&(cba * ek));
                ph.column_mut(k).copy_from(&momenta(&linear[k]));
                ph.column_mut(3 + k).copy_from(&momenta(&angular[k]));
            }
            ph * vw.try_inverse().unwrap()
        })
        .collect()
}

/// Linear momentum, angular momentum about `point` (a) and energy (kinetic plus strain) of the
/// structure at the state `x`.
fn invariants(
    system: &System,
    model: &Model,
    inverse_masses: &[Matrix6<f64>],
    point: &Vector3<f64>,
    x: &[f64],
) -> (Vector3<f64>, Vector3<f64>, f64) {
    let (mut linear, mut angular, mut energy) = (Vector3::zeros(), Vector3::zeros(), 0.0);
    for (e, inverse_mass) in inverse_masses.iter().enumerate() {
        let s = system.element_state(x, e);
        let t = element_rotation(system, x, e);
        let dl = system.element_length(e);
        let r = model.elements[e].midpoint + s.u - point;
        linear += dl * t * s.p;
        angular += dl * (r.cross(&(t * s.p)) + t * s.h);
        let (kinetic, strain) =
            common::energy_densities(&s, inverse_mass, &model.elements[e].section.compliance);
        energy += dl * (kinetic + strain);
    }
    (linear, angular, energy)
}

/// What a spin march measured.
#[derive(Debug)]
struct Spin {
    /// Largest |ΔL| over M |ω| ℓ (ℓ = 16 m, the half span).
    linear: f64,
    /// Largest |Δh| / |h0|.
    angular: f64,
    /// Largest |ΔE| / E0.
    energy: f64,
    /// Total angle turned by the first element (sum of the step increments) [rad].
    turned: f64,
    /// Largest |c| of the reference node's WM parameters.
    largest_parameter: f64,
    /// Chart switches of the reference node's parameters seen.
    switches: usize,
    /// Rotation of the reference node at the end (a).
    end_rotation: Matrix3<f64>,
    /// Largest change of the first element's angular velocity (a), over |ω|.
    spin_change: f64,
}

/// March the stiff aircraft without air or gravity, released spinning at `omega` (a) about its
/// centre of mass, for `duration` s with BDF2 and step `dt`.
fn spin(omega: Vector3<f64>, dt: f64, duration: f64) -> Spin {
    let model = aircraft(&["structure.stiffness_factor=1e4", "gravity.enabled=false"]);
    let system = System::with_options(
        &model,
        &SystemOptions {
            aerodynamics: false,
            trim: false,
            ..Default::default()
        },
    )
    .unwrap();
    let inverse_masses: Vec<Matrix6<f64>> = element_mass_matrices(&system, &model)
        .iter()
        .map(|m| m.try_inverse().unwrap())
        .collect();
    let mass = flexwing::aircraft::rigid::mass_properties(&model);
    let cg = mass.cg;
    // The momenta of the rigid motion V = ω × (r − r_cg), Ω = ω: those of frame a moving at
    // v_a = −ω × r_cg and turning at ω; the internal loads follow in the first step.
    let mut start = system.operating_point().clone();
    start.flight.velocity = -omega.cross(&cg);
    start.flight.angular_velocity = omega;
    let x0 = system.initial_state_at(&start);
    // The march: frame a at rest (inertial), no controls.
    let mut inputs = system.operating_point().clone();
    inputs.flight.velocity = Vector3::zeros();
    inputs.flight.angular_velocity = Vector3::zeros();
    inputs.flight.air_density = 0.0;
    let march = Transient::at(&system, &inputs).unwrap();
    let params = TransientParams {
        dt,
        steps: (duration / dt).round() as usize,
        scheme: Scheme::Bdf2,
        ..Default::default()
    };
    let (l0, h0, e0) = invariants(&system, &model, &inverse_masses, &cg, &x0);
    let reference = model.trim.as_ref().unwrap().reference_node;
    let angular_velocity = |x: &[f64]| {
        let s = system.element_state(x, 0);
        let vw = inverse_masses[0] * Vector6::new(s.p[0], s.p[1], s.p[2], s.h[0], s.h[1], s.h[2]);
        element_rotation(&system, x, 0) * Vector3::new(vw[3], vw[4], vw[5])
    };
    let mut out = Spin {
        linear: 0.0,
        angular: 0.0,
        energy: 0.0,
        turned: 0.0,
        largest_parameter: 0.0,
        switches: 0,
        end_rotation: Matrix3::identity(),
        spin_change: 0.0,
    };
    let mut previous: Option<(Matrix3<f64>, Vector3<f64>)> = None;
    let scale = mass.mass * omega.norm() * 16.0;
    let clock = std::time::Instant::now();
    let report = march
        .run(&x0, &params, &mut |_, x| {
            let (l, h, e) = invariants(&system, &model, &inverse_masses, &cg, x);
            out.linear = out.linear.max((l - l0).norm() / scale);
            out.angular = out.angular.max((h - h0).norm() / h0.norm());
            out.energy = out.energy.max((e - e0).abs() / e0);
            out.spin_change = out
                .spin_change
                .max((angular_velocity(x) - omega).norm() / omega.norm());
            let rotation = element_rotation(&system, x, 0);
            let c = system.node_state(x, reference).theta;
            out.largest_parameter = out.largest_parameter.max(c.norm());
            if let Some((r, c_prev)) = previous {
                out.turned += Rotation3::from_matrix(&(rotation * r.transpose())).angle();
                // A switch flips the parameters (c* = −16 c / |c|², |c*| = 16/|c| ≈ 3.2) between
                // nearby rotations (passing through c = 0 flips them too, with |c| small).
                if c.dot(&c_prev) < 0.0 && c_prev.norm() > 4.0 {
                    out.switches += 1;
                }
            }
            previous = Some((rotation, c));
            out.end_rotation = c_matrix(&c).transpose();
        })
        .unwrap();
    assert!(
        report.failure.is_none() && report.steps == params.steps,
        "{report:?}"
    );
    println!(
        "spin {omega:?} rad/s, dt {dt} s: {} steps, {} iterations, {:.2?}: {out:?}",
        report.steps,
        report.iterations,
        clock.elapsed()
    );
    out
}

#[test]
fn a_free_body_turns_through_full_turns_and_keeps_its_momentum_and_energy() {
    // The stiff aircraft (x1e4) without air (aerodynamics off) or gravity, released spinning
    // about its centre of mass at π/2 rad/s (a full turn in 4 s), marched 5 s with BDF2. About
    // a1 (pitch): a principal axis by the symmetry of the aircraft, a steady spin. About a2
    // (roll): the intermediate axis (flexwing::aircraft::rigid::mass_properties: J11 = 289,
    // J22 = 2249, J33 = 2338 kg m^2) and not quite principal (the fin makes J23 = 2.5 kg m^2,
    // the principal axis 0.03 rad off a2): an unstable spin (growth about
    // ω √((J33−J22)(J22−J11)/(J11 J33)) = 0.8 1/s), and the angular velocity wobbles by 34 %
    // within 5 s. Torque-free either way: linear momentum, angular momentum about the centre
    // of mass and energy (kinetic plus strain) are constants of the motion.
    let w = std::f64::consts::FRAC_PI_2;
    let duration = 5.0;
    let mut pitching = None;
    for omega in [Vector3::new(w, 0.0, 0.0), Vector3::new(0.0, w, 0.0)] {
        let coarse = spin(omega, 0.01, duration);
        let fine = spin(omega, 0.005, duration);
        let wdt = w * 0.01;
        // Through a full turn and past the chart switch (|c| = 5, i.e. 204 deg) without a
        // singularity: the parameters stay bounded and switched at least once.
        assert!(coarse.turned > std::f64::consts::TAU, "{coarse:?}");
        assert!(
            coarse.switches >= 1 && coarse.largest_parameter <= CHART_SWITCH,
            "{coarse:?}"
        );
        // Linear momentum: the node equilibrium rows balance every force in every step, so it
        // is kept to round-off (computed: below 3e-11 of M ω ℓ).
        assert!(
            coarse.linear < 1e-9 && fine.linear < 1e-9,
            "{coarse:?} {fine:?}"
        );
        // Angular momentum and energy: a time-step error. BDF2 starts with one backward-Euler
        // step, first order (it shrinks a vector turning at ω by (ωΔt)²/2, its energy by
        // (ωΔt)² = 2.5e-4); the offset that step leaves is reached within three steps and
        // hardly moves after (the BDF2 steps are second order, their damping ω⁴Δt³/4 = 1.5e-6
        // per second). Tolerance 2(ωΔt)² = 4.9e-4 (computed: 5.2e-5 and 1.0e-4 pitching,
        // 1.9e-4 and 3.8e-4 rolling), and the error must fall as Δt² (computed: ratio 0.245 on
        // halving, also from 0.02 to 0.01 s).
        let tolerance = 2.0 * wdt * wdt;
        for (what, c, f) in [
            ("angular momentum", coarse.angular, fine.angular),
            ("energy", coarse.energy, fine.energy),
        ] {
            assert!(c < tolerance, "{what}: {c:e} at dt = 0.01 s");
            assert!(f < 0.35 * c, "{what}: {c:e} at dt = 0.01 s, {f:e} at dt/2");
        }
        pitching.get_or_insert(coarse);
    }
    // The pitch spin is steady (a principal axis): the angular velocity keeps its value and the
    // aircraft ends turned by ω t = 450 deg about a1, to BDF2's phase error (2/9)(ωΔt)² ω t =
    // 4.3e-4 rad (BDF2's error constant; computed 4.6e-4 rad); allowed twice that.
    let pitching = pitching.unwrap();
    let expected = Rotation3::from_axis_angle(&Vector3::x_axis(), w * duration);
    let error = Rotation3::from_matrix(&(pitching.end_rotation * expected.matrix().transpose()));
    let phase = 2.0 / 9.0 * (w * 0.01).powi(2) * w * duration;
    assert!(error.angle() < 2.0 * phase, "{} rad", error.angle());
    assert!(
        pitching.spin_change < 2.0 * (w * 0.01).powi(2),
        "{pitching:?}"
    );
}
