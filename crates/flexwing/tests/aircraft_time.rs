//! scratch exploration

use flexwing::flight::{first_of, FlightModeKind, FreeFlight};
use flexwing::prelude::*;
use flexwing::rotation::rotation_vector;
use flexwing::transient::release_along;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

fn aircraft(overrides: &[&str]) -> Model {
    let sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    deck::read_str(deck::PATIL_AIRCRAFT, deck::PATIL_AIRCRAFT_NAME, &sets)
        .unwrap()
        .to_model()
        .unwrap()
}

/// Prony start: y_{n+1} = a y_n + b y_{n-1} + d on uniform samples spaced h.
fn prony(h: f64, y: &[f64]) -> Complex64 {
    let mut n3 = nalgebra::Matrix3::zeros();
    let mut r3 = nalgebra::Vector3::zeros();
    for w in y.windows(3) {
        let row = nalgebra::Vector3::new(w[1], w[0], 1.0);
        n3 += row * row.transpose();
        r3 += row * w[2];
    }
    let sol = n3.lu().solve(&r3).unwrap();
    let (a, b) = (sol[0], sol[1]);
    let disc = Complex64::new(a * a + 4.0 * b, 0.0).sqrt();
    let z = (Complex64::new(a, 0.0) + disc) / 2.0;
    let z = if z.im < 0.0 { z.conj() } else { z };
    z.ln() / h
}

/// Least-squares fit of y = c + e^{σ t}(A cos ωt + B sin ωt): (σ, ω, rms residual / max |y - c|).
fn fit(t: &[f64], y: &[f64]) -> (f64, f64, f64) {
    // Prony on about 50 of the samples (a step of a few hundredths of a period or more).
    let k = (t.len() / 50).max(1);
    let sub: Vec<f64> = y.iter().step_by(k).copied().collect();
    let s0 = prony(t[k] - t[0], &sub);
    let t0 = t[0];
    let model = |p: &[f64; 5], tt: f64| {
        let e = (p[3] * tt).exp();
        let (c, s) = ((p[4] * tt).cos(), (p[4] * tt).sin());
        (
            p[0] + e * (p[1] * c + p[2] * s),
            nalgebra::Vector5::new(
                1.0,
                e * c,
                e * s,
                tt * e * (p[1] * c + p[2] * s),
                tt * e * (-p[1] * s + p[2] * c),
            ),
        )
    };
    let cost = |p: &[f64; 5]| {
        t.iter()
            .zip(y)
            .map(|(&ti, &yi)| (yi - model(p, ti - t0).0).powi(2))
            .sum::<f64>()
    };
    // Linear coefficients at the Prony roots.
    let mut p = [0.0, 0.0, 0.0, s0.re, s0.im];
    let mut n3 = nalgebra::Matrix3::zeros();
    let mut r3 = nalgebra::Vector3::zeros();
    for (&ti, &yi) in t.iter().zip(y) {
        let g = model(&p, ti - t0).1;
        let row = nalgebra::Vector3::new(g[0], g[1], g[2]);
        n3 += row * row.transpose();
        r3 += row * yi;
    }
    let l = n3.lu().solve(&r3).unwrap();
    p[0] = l[0];
    p[1] = l[1];
    p[2] = l[2];
    // Levenberg-Marquardt on all five.
    let mut mu = 1e-6;
    let mut c0 = cost(&p);
    for _ in 0..200 {
        let mut jtj = nalgebra::Matrix5::zeros();
        let mut jtr = nalgebra::Vector5::zeros();
        for (&ti, &yi) in t.iter().zip(y) {
            let (f, g) = model(&p, ti - t0);
            jtj += g * g.transpose();
            jtr += g * (yi - f);
        }
        let mut damped = jtj;
        for k in 0..5 {
            damped[(k, k)] *= 1.0 + mu;
        }
        let Some(dp) = damped.cholesky().map(|c| c.solve(&jtr)) else {
            mu *= 10.0;
            continue;
        };
        let trial = std::array::from_fn(|k| p[k] + dp[k]);
        let c1 = cost(&trial);
        if c1.is_finite() && c1 <= c0 {
            let small = dp[3].abs() + dp[4].abs() < 1e-14 * (1.0 + p[3].abs() + p[4].abs());
            p = trial;
            c0 = c1;
            mu = (mu * 0.1).max(1e-12);
            if small {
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
    (p[3], p[4], (c0 / t.len() as f64).sqrt() / big)
}

/// Vertical (a3) airload on the nodes of member `member` [N] at state x with rates xd: the
/// residual with the air minus the residual at zero density, node force rows, unscaled.
fn member_vertical_airload(
    sys: &System,
    model: &Model,
    member: &str,
    x: &[f64],
    xd: &[f64],
    inputs: &Inputs,
) -> f64 {
    let n = sys.len();
    let (mut r1, mut r0) = (vec![0.0; n], vec![0.0; n]);
    sys.residual(x, xd, inputs, &mut r1);
    let mut vac = inputs.clone();
    vac.flight.air_density = 0.0;
    sys.residual(x, xd, &vac, &mut r0);
    let w = sys.layout().row_scale();
    let m = model.members.iter().find(|m| m.name == member).unwrap();
    m.nodes
        .iter()
        .map(|&j| {
            let row = sys.layout().node(j).start() + 2;
            -(r1[row] - r0[row]) / w[row]
        })
        .sum()
}

#[test]
fn scratch_elevator() {
    let model = aircraft(&["structure.stiffness_factor=1e4"]);
    let ff = FreeFlight::new(&model, &SystemOptions::default()).unwrap();
    let inputs = ff.trim_system.operating_point().clone();
    let trim = ff.trim(&inputs, &SteadyParams::default(), None).unwrap();
    let sys = &ff.dynamics;
    let reference = ff.reference();
    let zero = vec![0.0; sys.len()];
    for member in ["htail", "vtail", "left_wing", "right_wing"] {
        println!(
            "trim {member} vertical airload {:.4} N",
            member_vertical_airload(sys, &model, member, &trim.steady.x, &zero, &trim.inputs)
        );
    }
    let setup =
        flexwing::aircraft::rigid::TrimSetup::by_name(&model, "elevator", "thrust").unwrap();
    let flight = flexwing::aircraft::rigid::SteadyFlight::from_model(&model);
    let rigid = flexwing::aircraft::rigid::rigid_trim(&model, &flight, &setup).unwrap();
    println!(
        "rigid trim tail lift {} wing lift {}",
        rigid.tail_lift, rigid.wing_lift
    );
    let elevator = model.control_by_name("elevator").unwrap();
    for step_deg in [-1.0f64, 1.0] {
        let mut inp = trim.inputs.clone();
        inp.controls[elevator] += step_deg.to_radians();
        let march = Transient::at(sys, &inp).unwrap();
        let dt = 0.01;
        let params = TransientParams {
            dt,
            steps: 200,
            ..Default::default()
        };
        let diff = march.differential().to_vec();
        let mut prev: Vec<Vec<f64>> = Vec::new();
        let rep = march.run(&trim.steady.x, &params, &mut |t, x| {
            let xd: Vec<f64> = match prev.len() {
                0 => vec![0.0; x.len()],
                1 => (0..x.len()).map(|i| if diff[i] { (x[i] - prev[0][i]) / dt } else { 0.0 }).collect(),
                k => (0..x.len()).map(|i| if diff[i] { (3.0 * x[i] - 4.0 * prev[k-1][i] + prev[k-2][i]) / (2.0 * dt) } else { 0.0 }).collect(),
            };
            let lift = member_vertical_airload(sys, &model, "htail", x, &xd, &inp);
            let n = sys.node_state(x, reference);
            let pitch = rotation_vector(&n.theta)[0] - trim.pitch;
            let k = prev.len();
            if k < 5 || k % 10 == 0 {
                println!("{step_deg}: t {t:.2} pitch {:.5} deg  tail lift {lift:.4}  heave {:.4e} elev {:.4}", pitch.to_degrees(), n.u[2], sys.control_values(x)[elevator].to_degrees());
            }
            prev.push(x.to_vec());
        }).unwrap();
        println!("{rep:?}");
    }
}

/// B -> a rotation of element e at state x.
fn element_rotation(sys: &System, x: &[f64], e: usize) -> nalgebra::Matrix3<f64> {
    flexwing::rotation::c_matrix(&sys.element_state(x, e).theta).transpose() * sys.element_frame(e)
}

/// Each element's 6x6 mass matrix per unit length (B), probed from the momenta that
/// System::initial_state_at gives to rigid motions of frame a.
fn element_masses(sys: &System, model: &Model) -> Vec<nalgebra::Matrix6<f64>> {
    let base = sys.operating_point().clone();
    let probe = |v: nalgebra::Vector3<f64>, w: nalgebra::Vector3<f64>| {
        let mut i = base.clone();
        i.flight.velocity = v;
        i.flight.angular_velocity = w;
        sys.initial_state_at(&i)
    };
    let zero = nalgebra::Vector3::zeros();
    let lin: Vec<Vec<f64>> = (0..3)
        .map(|k| probe(nalgebra::Vector3::ith(k, 1.0), zero))
        .collect();
    let ang: Vec<Vec<f64>> = (0..3)
        .map(|k| probe(zero, nalgebra::Vector3::ith(k, 1.0)))
        .collect();
    (0..sys.n_elements())
        .map(|e| {
            let cba = sys.element_frame(e).transpose();
            let r = model.elements[e].midpoint;
            let ph = |x: &[f64]| {
                let s = sys.element_state(x, e);
                nalgebra::Vector6::new(s.p[0], s.p[1], s.p[2], s.h[0], s.h[1], s.h[2])
            };
            // columns: PH(v = e_k) = M [C^T e_k; 0]; PH(w = e_k) = M [C^T (e_k x r); C^T e_k]
            let mut a = nalgebra::Matrix6::zeros();
            let mut b = nalgebra::Matrix6::zeros();
            for k in 0..3 {
                let ek = nalgebra::Vector3::ith(k, 1.0);
                let v1 = cba * ek;
                a.fixed_view_mut::<3, 1>(0, k).copy_from(&v1);
                b.column_mut(k).copy_from(&ph(&lin[k]));
                let v2 = cba * ek.cross(&r);
                a.fixed_view_mut::<3, 1>(0, 3 + k).copy_from(&v2);
                a.fixed_view_mut::<3, 1>(3, 3 + k).copy_from(&v1);
                b.column_mut(3 + k).copy_from(&ph(&ang[k]));
            }
            b * a.try_inverse().unwrap()
        })
        .collect()
}

#[test]
fn scratch_spin() {
    let model = aircraft(&["structure.stiffness_factor=1e4", "gravity.enabled=false"]);
    let sys = System::with_options(
        &model,
        &SystemOptions {
            aerodynamics: false,
            trim: false,
            ..Default::default()
        },
    )
    .unwrap();
    let masses = element_masses(&sys, &model);
    let mp = flexwing::aircraft::rigid::mass_properties(&model);
    println!("mass {} cg {:?} J {}", mp.mass, mp.cg, mp.inertia_cg);
    let cg = mp.cg;
    for (label, w) in [
        (
            "pitch",
            nalgebra::Vector3::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
        ),
        (
            "roll",
            nalgebra::Vector3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0),
        ),
    ] {
        let mut init = sys.operating_point().clone();
        init.flight.velocity = -w.cross(&cg);
        init.flight.angular_velocity = w;
        let x0 = sys.initial_state_at(&init);
        let mut inputs = sys.operating_point().clone();
        inputs.flight.velocity = nalgebra::Vector3::zeros();
        inputs.flight.angular_velocity = nalgebra::Vector3::zeros();
        inputs.flight.air_density = 0.0;
        let march = Transient::at(&sys, &inputs).unwrap();
        let invariants = |x: &[f64]| {
            let mut l = nalgebra::Vector3::zeros();
            let mut h = nalgebra::Vector3::zeros();
            let mut ke = 0.0;
            for e in 0..sys.n_elements() {
                let s = sys.element_state(x, e);
                let t = element_rotation(&sys, x, e);
                let dl = sys.element_length(e);
                let r = model.elements[e].midpoint + s.u - cg;
                l += dl * t * s.p;
                h += dl * (r.cross(&(t * s.p)) + t * s.h);
                let ph = nalgebra::Vector6::new(s.p[0], s.p[1], s.p[2], s.h[0], s.h[1], s.h[2]);
                let vw = masses[e].try_inverse().unwrap() * ph;
                ke += 0.5 * dl * vw.dot(&ph);
            }
            (l, h, ke)
        };
        let (l0, h0, k0) = invariants(&x0);
        println!(
            "{label}: L0 {l0:?} h0 {h0:?} (J w = {:?}) KE0 {k0}",
            mp.inertia_cg * w
        );
        for scheme in [Scheme::Bdf2, Scheme::Theta(0.5)] {
            for dt in [0.01] {
                let params = TransientParams {
                    dt,
                    steps: (5.0 / dt) as usize,
                    scheme,
                    ..Default::default()
                };
                let mut worst = (0.0f64, 0.0f64, 0.0f64);
                let mut turned = 0.0;
                let mut prev_r: Option<nalgebra::Matrix3<f64>> = None;
                let t0 = std::time::Instant::now();
                let mut last = None;
                let rep = march
                    .run(&x0, &params, &mut |t, x| {
                        let (l, h, k) = invariants(x);
                        let c = sys.node_state(x, 0).theta;
                        let step = (t / dt).round() as usize;
                        if step % 50 == 1 || step < 4 {
                            println!(
                                "      t {t:.3} dh/h {:.3e} dKE/KE {:.3e} |c| {:.3} c {:?}",
                                (h - h0).norm() / h0.norm(),
                                (k - k0) / k0,
                                c.norm(),
                                c.as_slice()
                            );
                        }
                        if matches!(scheme, Scheme::Theta(_)) && step == params.steps {
                            for m in &model.members {
                                let ke: f64 = m
                                    .elements
                                    .clone()
                                    .map(|e| {
                                        let s = sys.element_state(x, e);
                                        let ph = nalgebra::Vector6::new(
                                            s.p[0], s.p[1], s.p[2], s.h[0], s.h[1], s.h[2],
                                        );
                                        let ph0 = {
                                            let s = sys.element_state(&x0, e);
                                            nalgebra::Vector6::new(
                                                s.p[0], s.p[1], s.p[2], s.h[0], s.h[1], s.h[2],
                                            )
                                        };
                                        let m = masses[e].try_inverse().unwrap();
                                        0.5 * sys.element_length(e)
                                            * ((m * ph).dot(&ph) - (m * ph0).dot(&ph0))
                                    })
                                    .sum();
                                println!("      member {} dKE {ke:.4}", m.name);
                            }
                        }
                        if t == 0.0 {
                            return;
                        }
                        worst.0 = worst.0.max((l - l0).norm() / (mp.mass * 1.0));
                        worst.1 = worst.1.max((h - h0).norm() / h0.norm());
                        worst.2 = worst.2.max((k - k0).abs() / k0);
                        let r = element_rotation(&sys, x, 0);
                        if let Some(p) = prev_r {
                            turned +=
                                nalgebra::Rotation3::from_matrix(&(r * p.transpose())).angle();
                        }
                        prev_r = Some(r);
                        last = Some((
                            t,
                            h,
                            k,
                            flexwing::rotation::rotation_vector(&sys.node_state(x, 0).theta),
                        ));
                    })
                    .unwrap();
                println!("  {scheme:?} dt {dt}: {:?} {rep:?}\n    dL/m {:.2e} dh/h {:.2e} dKE/KE {:.2e} turned {:.4} rad (w t = {:.4}) last {:?}", t0.elapsed(), worst.0, worst.1, worst.2, turned, w.norm() * 5.0, last);
            }
        }
    }
}

#[test]
fn scratch_sp() {
    let model = aircraft(&["structure.stiffness_factor=1e4"]);
    let ff = FreeFlight::new(&model, &SystemOptions::default()).unwrap();
    let inputs = ff.trim_system.operating_point().clone();
    let trim = ff.trim(&inputs, &SteadyParams::default(), None).unwrap();
    let modes = ff.flight_modes(&trim, 40).unwrap();
    let sys = &ff.dynamics;
    let reference = ff.reference();
    let march = Transient::at(sys, &trim.inputs).unwrap();
    let m = first_of(&modes, FlightModeKind::ShortPeriod).unwrap();
    for amp in [0.0005, 0.001, 0.01] {
        for (a, b) in [(0.1, 2.0), (0.1, 1.2), (0.3, 2.0), (0.05, 0.9), (0.05, 1.5)] {
            let x0 = release_along(sys, &trim.steady.x, &m.vector, amp).unwrap();
            let params = TransientParams {
                dt: 0.0025,
                steps: 800,
                ..Default::default()
            };
            let (mut ts, mut pitch) = (Vec::new(), Vec::new());
            march
                .run(&x0, &params, &mut |t, x| {
                    if t >= a - 1e-9 && t <= b + 1e-9 {
                        ts.push(t);
                        pitch.push(rotation_vector(&sys.node_state(x, reference).theta)[0]);
                    }
                })
                .unwrap();
            let (s1, w1, r1) = fit(&ts, &pitch);
            let e = m.eigenvalue;
            println!(
                "amp {amp} window {a}-{b}: σ {s1:.5} ({:+.3}%) ω {w1:.5} ({:+.3}%) rms {r1:.1e}",
                100.0 * (s1 / e.re - 1.0),
                100.0 * (w1 / e.im - 1.0)
            );
        }
    }
    // phugoid with rate 0 in run_checked
    let m = first_of(&modes, FlightModeKind::Phugoid).unwrap();
    let x0 = release_along(sys, &trim.steady.x, &m.vector, 0.1).unwrap();
    let params = TransientParams {
        dt: 0.05,
        steps: 1300,
        ..Default::default()
    };
    let mut maxlat: f64 = 0.0;
    let rep = march
        .run_checked(&x0, &trim.steady.x, 0.0, &params, &mut |_, x| {
            maxlat = maxlat.max(sys.node_state(x, reference).u[0].abs());
        })
        .unwrap();
    println!("rate 0: {rep:?} max lateral {maxlat:e}");
}

#[test]
fn scratch() {
    let model = aircraft(&["structure.stiffness_factor=1e4"]);
    let ff = FreeFlight::new(&model, &SystemOptions::default()).unwrap();
    let inputs = ff.trim_system.operating_point().clone();
    let trim = ff.trim(&inputs, &SteadyParams::default(), None).unwrap();
    let modes = ff.flight_modes(&trim, 40).unwrap();
    let sys = &ff.dynamics;
    let reference = ff.reference();
    let rate = modes
        .iter()
        .filter(|m| m.name != FlightModeKind::Neutral)
        .map(|m| m.eigenvalue.re)
        .fold(f64::NEG_INFINITY, f64::max);
    println!("rate {rate}");
    let march = Transient::at(sys, &trim.inputs).unwrap();
    for (kind, amp, tend, t_from, t_to, dts) in [
        (
            FlightModeKind::Phugoid,
            0.1,
            65.0,
            2.0,
            65.0,
            vec![0.1, 0.05, 0.025],
        ),
        (
            FlightModeKind::ShortPeriod,
            0.01,
            2.5,
            0.1,
            2.0,
            vec![0.02, 0.01, 0.005],
        ),
    ] {
        let m = first_of(&modes, kind).unwrap();
        println!("{kind:?}: s = {}", m.eigenvalue);
        let x0 = release_along(sys, &trim.steady.x, &m.vector, amp).unwrap();
        for scheme in [Scheme::Bdf2, Scheme::Theta(0.5)] {
            for &dt in &dts {
                let params = TransientParams {
                    dt,
                    steps: (tend / dt as f64).round() as usize,
                    scheme,
                    ..Default::default()
                };
                let mut ts = Vec::new();
                let mut pitch = Vec::new();
                let mut fwd = Vec::new();
                let mut el = Vec::new();
                let t0 = std::time::Instant::now();
                let rep = march
                    .run_checked(&x0, &trim.steady.x, rate.max(0.0), &params, &mut |t, x| {
                        if t >= t_from - 1e-9 && t <= t_to + 1e-9 {
                            let n = sys.node_state(x, reference);
                            ts.push(t);
                            pitch.push(rotation_vector(&n.theta)[0]);
                            fwd.push(n.u[1]);
                            el.push(rotation_vector(&sys.element_state(x, 0).theta)[0]);
                        }
                    })
                    .unwrap();
                let el_t = t0.elapsed();
                let (s1, w1, r1) = fit(&ts, &pitch);
                let (s2, w2, r2) = fit(&ts, &fwd);
                let (s3, w3, r3) = fit(&ts, &el);
                let e = m.eigenvalue;
                println!(
                    "  {scheme:?} dt {dt}: {el_t:?} iters {} fail {:?}\n    pitch σ {s1:.6} ({:+.3}%) ω {w1:.6} ({:+.3}%) rms {r1:.1e}\n    fwd   σ {s2:.6} ({:+.3}%) ω {w2:.6} ({:+.3}%) rms {r2:.1e}\n    elem  σ {s3:.6} ({:+.3}%) ω {w3:.6} ({:+.3}%) rms {r3:.1e}",
                    rep.iterations, rep.failure,
                    100.0 * (s1 / e.re - 1.0), 100.0 * (w1 / e.im - 1.0),
                    100.0 * (s2 / e.re - 1.0), 100.0 * (w2 / e.im - 1.0),
                    100.0 * (s3 / e.re - 1.0), 100.0 * (w3 / e.im - 1.0),
                );
            }
        }
    }
}
