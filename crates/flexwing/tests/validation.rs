//! Validation of the beam core against exact solutions and published numbers.
//! Each reference value names its source.

use flexwing::model::{Model, PointLoad};
use flexwing::section::{Inertia, Section, Stiffness};
use flexwing::static_solve::{self, SteadyParams};
use flexwing::study::{undeformed_frequencies, CantileverFrequencies};
use flexwing::system::{System, SystemOptions};
use nalgebra::Vector3;

fn hale_wing(n: usize) -> Model {
    flexwing::presets::patil_wing(n)
}

const PLAIN: SystemOptions = SystemOptions {
    bending_correction: false,
    aerodynamics: false,
    trim: true,
};
const CORRECTED: SystemOptions = SystemOptions {
    bending_correction: true,
    aerodynamics: false,
    trim: true,
};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

mod table2 {
    use super::*;

    /// Exact frequencies of the HALE wing, theory.md §11.1 (closed form): 2.243, 14.056, 39.356, 31.046, 31.718.
    fn exact() -> [f64; 5] {
        CantileverFrequencies::exact(16.0, 2e4, 4e6, 1e4, 0.75, 0.1).as_table2()
    }

    #[test]
    fn closed_form_matches_the_paper_exact_column() {
        // Paper Table 2 "Exact" column.
        let paper = [2.243, 14.056, 39.356, 31.046, 31.718];
        for (e, p) in exact().iter().zip(paper) {
            assert!((e - p).abs() < 6e-4, "{e} vs {p}");
        }
    }

    #[test]
    fn eight_elements_reproduce_the_paper_table() {
        // Paper Table 2 "Present analysis": 2.247, 14.606, 44.012, 31.146, 31.739 rad/s.
        let f = undeformed_frequencies(&hale_wing(8), &CORRECTED)
            .unwrap()
            .as_table2();
        let paper = [2.247, 14.606, 44.012, 31.146, 31.739];
        for (k, (a, p)) in f.iter().zip(paper).enumerate() {
            // printed to 3 decimals; the 3rd flatwise mode is 44.008 here (see the issue note)
            let tol = if k == 2 { 1.5e-4 } else { 3e-5 };
            assert!(rel(*a, p) < tol, "mode {k}: {a} vs paper {p}");
        }
        // Issue requirement: 1st flatwise, torsion and edgewise within 0.6 % of exact.
        let ex = exact();
        for k in [0, 3, 4] {
            assert!(
                rel(f[k], ex[k]) < 0.006,
                "mode {k}: {} vs exact {}",
                f[k],
                ex[k]
            );
        }
    }

    #[test]
    fn plain_element_matches_its_discrete_regression_values() {
        // theory.md §11.1, discrete values of the plain element (prototype): 8 elements
        // 2.2538, 14.935, 31.146, 31.836, 46.65; 16 elements 2.2456, 14.267, 31.071, 31.719, 40.99.
        let f8 = undeformed_frequencies(&hale_wing(8), &PLAIN)
            .unwrap()
            .as_table2();
        for (a, r) in f8.iter().zip([2.2538, 14.935, 46.65, 31.146, 31.836]) {
            assert!(rel(*a, r) < 1.1e-4, "{a} vs {r}");
        }
        let f16 = undeformed_frequencies(&hale_wing(16), &PLAIN)
            .unwrap()
            .as_table2();
        for (a, r) in f16.iter().zip([2.2456, 14.267, 40.99, 31.071, 31.719]) {
            assert!(rel(*a, r) < 1.1e-4, "{a} vs {r}");
        }
        let ex = exact();
        for k in [0, 3, 4] {
            assert!(rel(f8[k], ex[k]) < 0.006);
        }
    }

    #[test]
    fn sixty_four_elements_converge_within_half_a_percent() {
        let ex = exact();
        for opts in [PLAIN, CORRECTED] {
            let f = undeformed_frequencies(&hale_wing(64), &opts)
                .unwrap()
                .as_table2();
            for k in 0..5 {
                assert!(
                    rel(f[k], ex[k]) < 0.005,
                    "{opts:?} mode {k}: {} vs {}",
                    f[k],
                    ex[k]
                );
            }
        }
    }

    #[test]
    fn convergence_is_second_order() {
        // Property: the error of the 2nd flatwise mode falls by ~4 per mesh halving.
        let ex = exact()[1];
        let e: Vec<f64> = [16, 32]
            .iter()
            .map(|&n| {
                undeformed_frequencies(&hale_wing(n), &PLAIN)
                    .unwrap()
                    .flatwise[1]
                    - ex
            })
            .collect();
        let order = (e[0] / e[1]).log2();
        assert!((order - 2.0).abs() < 0.15, "observed order {order}");
    }
}

mod tip_load {
    use super::*;

    fn tip_deflection(n: usize, p: f64, opts: &SystemOptions) -> f64 {
        let mut m = hale_wing(n);
        m.point_loads.push(PointLoad {
            node: n,
            force: Vector3::new(0.0, 0.0, p),
            moment: Vector3::zeros(),
            follower: false,
        });
        let sys = System::with_options(&m, opts).unwrap();
        let sol = static_solve::solve(&sys, &SteadyParams::default(), None).unwrap();
        sys.node_state(&sol.x, n).u[2]
    }

    #[test]
    fn small_load_deflection_matches_the_discrete_and_exact_formulas() {
        // theory.md §11.2: plain element delta_N = P L^3/(3 EI) (1 - 1/(4 N^2)); exact P L^3/(3EI).
        let p = 1e-3;
        let exact = p * 16f64.powi(3) / (3.0 * 2e4);
        for n in [4, 8] {
            let plain = tip_deflection(n, p, &PLAIN);
            assert!(
                rel(plain, exact * (1.0 - 1.0 / (4.0 * (n * n) as f64))) < 1e-6,
                "{plain}"
            );
            let corrected = tip_deflection(n, p, &CORRECTED);
            assert!(rel(corrected, exact) < 1e-6, "{corrected}");
        }
    }

    #[test]
    fn root_reactions_balance_the_tip_load() {
        // theory.md §3.5: cantilever along a1 with tip load P e3: F^r = [0,0,-P], M^r = [0, +P L', 0]
        // where L' is the deformed lever arm (x_tip).
        let (n, p) = (8, 40.0);
        let mut m = hale_wing(n);
        m.point_loads.push(PointLoad {
            node: n,
            force: Vector3::new(0.0, 0.0, p),
            moment: Vector3::zeros(),
            follower: false,
        });
        let sys = System::new(&m).unwrap();
        let sol = static_solve::solve(&sys, &SteadyParams::default(), None).unwrap();
        let root = sys.node_state(&sol.x, 0);
        let x_tip = 16.0 + sys.node_state(&sol.x, n).u[0];
        assert!((root.reaction_force - Vector3::new(0.0, 0.0, -p)).norm() < 1e-9 * p);
        assert!(
            (root.reaction_moment - Vector3::new(0.0, p * x_tip, 0.0)).norm() < 1e-9 * p * 16.0
        );
    }

    #[test]
    fn fig4_torsion_frequency_against_tip_displacement_matches_the_paper() {
        // Paper Fig. 4 as digitised by AeroBeams.jl (test/referenceData/SMW/freqsVsTipOOP.txt),
        // torsion branch, against the static displacement of the last element's centre (the
        // paper's "tip displacement", docs/theory-notes.md), interpolated linearly:
        // 0.4322 m -> 27.08 rad/s, 0.8289 m -> 23.35, 1.2726 m -> 19.77.
        let paper: [(f64, f64); 3] = [(0.4322, 27.08), (0.8289, 23.35), (1.2726, 19.77)];
        let m = hale_wing(8);
        let loads: Vec<f64> = (0..=22).map(|i| i as f64).collect();
        let sweep = flexwing::study::tip_load_sweep(
            &m,
            &CORRECTED,
            8,
            Vector3::z(),
            &loads,
            5,
            &SteadyParams::default(),
        )
        .unwrap();
        assert!(sweep.failures.is_empty());
        // Our torsion branch (mode 3) against the element-centre displacement.
        let curve: Vec<(f64, f64)> = sweep
            .points
            .iter()
            .map(|p| (p.tip_element_displacement[2], p.frequencies[2]))
            .collect();
        for (u, f_paper) in paper {
            let w = curve
                .windows(2)
                .find(|w| w[0].0 <= u && u <= w[1].0)
                .expect("displacement inside the sweep");
            let f = w[0].1 + (w[1].1 - w[0].1) * (u - w[0].0) / (w[1].0 - w[0].0);
            assert!(rel(f, f_paper) < 0.01, "at {u} m: {f} vs paper {f_paper}");
        }
        // The element centre (15 m of 16) carries 0.906 of the tip deflection of a tip-loaded
        // cantilever: (15/16)^2 (3 - 15/16) / 2.
        let p = sweep.points.last().unwrap();
        let ratio = p.tip_element_displacement[2] / p.tip_displacement[2];
        assert!((ratio - 0.9064).abs() < 0.005, "{ratio}");
    }
}

mod elastica {
    use super::*;

    /// Exact planar elastica of an inextensible cantilever (L = EI = 1) under a tip force of
    /// magnitude `alpha` = P L^2/EI, perpendicular to the undeformed beam (dead) or to the
    /// deformed tip (follower). Returns (tip deflection, shortening, tip rotation), by shooting
    /// on EI theta'' = -P cos(theta - phi) with phi = 0 (dead) or phi = theta(L) (follower),
    /// theta(0) = 0, theta'(L) = 0, integrated with RK4 on 20 000 steps (error ~1e-12).
    fn exact(alpha: f64, follower: bool) -> (f64, f64, f64) {
        // Continuation in the load from a small value, so Newton stays on the physical branch.
        let (mut k0, mut phi) = (0.0, 0.0);
        let steps = 40;
        let mut y = [0.0; 4];
        for s in 1..=steps {
            let a = alpha * s as f64 / steps as f64;
            let sol = newton_shoot(a, follower, k0, phi);
            (k0, phi, y) = sol;
        }
        (y[2], 1.0 - y[3], y[0])
    }

    fn newton_shoot(
        alpha: f64,
        follower: bool,
        k_init: f64,
        phi_init: f64,
    ) -> (f64, f64, [f64; 4]) {
        let shoot = |k0: f64, phi: f64| {
            let n = 20_000;
            let h = 1.0 / n as f64;
            let f = |y: [f64; 4]| [y[1], -alpha * (y[0] - phi).cos(), y[0].sin(), y[0].cos()];
            let mut y = [0.0, k0, 0.0, 0.0];
            for _ in 0..n {
                let k1 = f(y);
                let k2 = f(std::array::from_fn(|i| y[i] + 0.5 * h * k1[i]));
                let k3 = f(std::array::from_fn(|i| y[i] + 0.5 * h * k2[i]));
                let k4 = f(std::array::from_fn(|i| y[i] + h * k3[i]));
                y = std::array::from_fn(|i| {
                    y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                });
            }
            y
        };
        let res = |k0: f64, phi: f64| {
            let y = shoot(k0, phi);
            (y[1], if follower { phi - y[0] } else { phi })
        };
        let (mut k0, mut phi) = (k_init, phi_init);
        for _ in 0..60 {
            let (r1, r2) = res(k0, phi);
            if r1.abs() + r2.abs() < 1e-13 {
                break;
            }
            let d = 1e-7;
            let (a1, a2) = res(k0 + d, phi);
            let (b1, b2) = res(k0, phi + d);
            let j = [
                [(a1 - r1) / d, (b1 - r1) / d],
                [(a2 - r2) / d, (b2 - r2) / d],
            ];
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            let dk = (r1 * j[1][1] - r2 * j[0][1]) / det;
            let dp = (j[0][0] * r2 - j[1][0] * r1) / det;
            k0 -= dk;
            phi -= dp;
        }
        (k0, phi, shoot(k0, phi))
    }

    /// A unit cantilever (L = 1, GJ = EI2 = 1, EI3 = 10, rigid EA and GA) of `n` elements.
    pub(super) fn unit_beam(n: usize) -> Model {
        let sec = Section::from_properties(
            &Stiffness {
                ea: None,
                ga2: None,
                ga3: None,
                gj: 1.0,
                ei2: 1.0,
                ei3: 10.0,
                psi: 0.0,
            },
            &Inertia {
                mu: 1.0,
                cg: [0.0, 0.0],
                i11: 1e-2,
                i22: 5e-3,
                i33: 5e-3,
                i23: 0.0,
            },
        )
        .unwrap();
        Model::cantilever(Vector3::zeros(), Vector3::x(), Vector3::y(), n, sec)
    }

    fn solve_tip(
        n: usize,
        force: Vector3<f64>,
        moment: Vector3<f64>,
        follower: bool,
        steps: usize,
    ) -> (System, Vec<f64>) {
        let mut m = unit_beam(n);
        m.point_loads.push(PointLoad {
            node: n,
            force,
            moment,
            follower,
        });
        let sys = System::new(&m).unwrap();
        let params = SteadyParams {
            load_steps: steps,
            ..Default::default()
        };
        let sol = static_solve::solve(&sys, &params, None).unwrap();
        (sys, sol.x)
    }

    #[test]
    fn exact_elastica_reference_agrees_with_the_literature() {
        // Sanity check of the shooting reference against Mattiasson (1981), Table 1
        // (tip deflection / shortening for P L^2/EI = 1: 0.30172 / 0.05643; 10: 0.81061 / 0.55500).
        let (v1, h1, _) = exact(1.0, false);
        assert!(
            (v1 - 0.30172).abs() < 2e-5 && (h1 - 0.05643).abs() < 2e-5,
            "{v1} {h1}"
        );
        let (v10, h10, _) = exact(10.0, false);
        assert!(
            (v10 - 0.81061).abs() < 2e-5 && (h10 - 0.55500).abs() < 2e-5,
            "{v10} {h10}"
        );
    }

    #[test]
    fn dead_tip_load_matches_the_exact_elastica() {
        let n = 32;
        for alpha in [1.0, 2.0, 5.0, 10.0] {
            let (sys, x) = solve_tip(n, Vector3::new(0.0, 0.0, alpha), Vector3::zeros(), false, 4);
            let u = sys.node_state(&x, n).u;
            let (v, h, _) = exact(alpha, false);
            assert!(
                rel(u[2], v) < 0.005,
                "PL^2/EI = {alpha}: deflection {} vs exact {v}",
                u[2]
            );
            assert!(
                rel(-u[0], h) < 0.005,
                "PL^2/EI = {alpha}: shortening {} vs exact {h}",
                -u[0]
            );
        }
    }

    #[test]
    fn follower_tip_load_matches_its_own_exact_solution_and_differs_from_dead() {
        // The follower force stays normal to the deformed tip: it bends the beam further than
        // the dead load of the same magnitude, and the solutions must match the follower elastica.
        let n = 32;
        for alpha in [2.0, 5.0] {
            let (sys, x) = solve_tip(n, Vector3::new(0.0, 0.0, alpha), Vector3::zeros(), true, 4);
            let u = sys.node_state(&x, n).u;
            let (v, h, _) = exact(alpha, true);
            let (vd, hd, _) = exact(alpha, false);
            assert!(
                rel(u[2], v) < 0.005,
                "follower {alpha}: deflection {} vs exact {v}",
                u[2]
            );
            assert!(
                rel(-u[0], h) < 0.005,
                "follower {alpha}: shortening {} vs exact {h}",
                -u[0]
            );
            assert!(
                h > hd * 1.05 && (v - vd).abs() > 0.01,
                "follower and dead solutions should differ"
            );
        }
    }

    #[test]
    fn tip_moment_rolls_the_beam_into_a_full_circle() {
        // M = 2 pi EI / L bends a beam into a closed circle: the tip returns to the root
        // (exact: radius EI/M = L/(2 pi)); the rotation passes 180 and reaches 360 degrees.
        let n = 40;
        let m = 2.0 * std::f64::consts::PI;
        let (sys, x) = solve_tip(n, Vector3::zeros(), Vector3::new(0.0, -m, 0.0), false, 8);
        let tip = sys.deformed_nodes(&x)[n];
        assert!(
            tip.norm() < 0.005,
            "tip at {tip} (should be back at the root)"
        );
        // Mid-span node: diametrically opposite the root, at distance 2R = L/pi.
        let mid = sys.deformed_nodes(&x)[n / 2];
        assert!(rel(mid.norm(), 1.0 / std::f64::consts::PI) < 0.005, "{mid}");
    }
}

mod failures {
    use super::*;
    use flexwing::newton::NewtonParams;
    use flexwing::SolveError;

    #[test]
    fn absurd_load_reports_failure_not_a_result() {
        let mut m = hale_wing(8);
        m.point_loads.push(PointLoad {
            node: 8,
            force: Vector3::new(0.0, 0.0, 1e9),
            moment: Vector3::zeros(),
            follower: true,
        });
        let sys = System::new(&m).unwrap();
        let params = SteadyParams {
            newton: NewtonParams {
                max_iterations: 15,
                ..Default::default()
            },
            load_steps: 1,
            max_halvings: 2,
            check_stability: true,
        };
        match static_solve::solve(&sys, &params, None) {
            Err(SolveError::NotConverged {
                residual_norm,
                load_factor,
                ..
            }) => {
                assert!(residual_norm > 1e-10);
                assert!(load_factor < 1.0);
            }
            other => panic!("expected NotConverged, got {other:?}"),
        }
    }

    #[test]
    fn non_finite_load_is_reported() {
        let mut m = hale_wing(4);
        m.point_loads.push(PointLoad {
            node: 4,
            force: Vector3::new(0.0, 0.0, f64::NAN),
            moment: Vector3::zeros(),
            follower: false,
        });
        let sys = System::new(&m).unwrap();
        assert!(static_solve::solve(&sys, &SteadyParams::default(), None).is_err());
    }
}

/// An inextensible member (rigid EA and GA) is never longer than itself: issue 8 found the
/// bending correction, then a shear flexibility, putting the tip of a 16 m wing 108.7 m from
/// its root. The correction is now a rotation of the chord (it keeps the chord length) and is
/// refused beyond its range (`SolveError::MeshTooCoarse`).
mod inextensible {
    use super::*;
    use flexwing::beam::element::CHORD_CORRECTION_LIMIT;
    use flexwing::SolveError;

    /// Largest element chord |r_{j+1} − r_j| / ΔL of a solution (1 for an inextensible member).
    fn largest_chord_ratio(m: &Model, sys: &System, x: &[f64]) -> f64 {
        let r = sys.deformed_nodes(x);
        m.elements
            .iter()
            .map(|el| (r[el.nodes[1]] - r[el.nodes[0]]).norm() / el.length)
            .fold(0.0, f64::max)
    }

    /// Solve the shipped wing (rigid EA and GA) under gravity `g` [m/s^2] and a tip force.
    fn loaded_wing(
        n: usize,
        g: f64,
        tip: Vector3<f64>,
        follower: bool,
        options: &SystemOptions,
    ) -> (
        Model,
        System,
        Result<flexwing::static_solve::SteadySolution, SolveError>,
    ) {
        let mut m = hale_wing(n);
        m.gravity = Vector3::new(0.0, 0.0, -g);
        m.point_loads.push(PointLoad {
            node: n,
            force: tip,
            moment: Vector3::zeros(),
            follower,
        });
        let sys = System::with_options(&m, options).unwrap();
        let params = SteadyParams {
            load_steps: 20,
            ..Default::default()
        };
        let sol = static_solve::solve(&sys, &params, None);
        (m, sys, sol)
    }

    #[test]
    fn huge_gravity_is_refused_on_a_coarse_mesh_and_hangs_within_the_length_on_a_fine_one() {
        // The case: gravity.g = 1e5 on the shipped 8-element wing.
        let (_, _, sol) = loaded_wing(8, 1e5, Vector3::zeros(), false, &CORRECTED);
        match sol {
            Err(SolveError::MeshTooCoarse { angle, limit, .. }) => {
                assert!(angle > limit && limit == CHORD_CORRECTION_LIMIT)
            }
            other => panic!("expected MeshTooCoarse, got {other:?}"),
        }
        // The plain element and a fine corrected mesh give a wing hanging almost straight down
        // (10^4 g: the root boundary layer sqrt(EI/(mu g L)) is 5 cm), never longer than 16 m.
        for (n, options) in [(8, PLAIN), (32, PLAIN), (256, CORRECTED)] {
            let (m, sys, sol) = loaded_wing(n, 1e5, Vector3::zeros(), false, &options);
            let sol = sol.unwrap_or_else(|e| panic!("{n} elements: {e}"));
            assert!(largest_chord_ratio(&m, &sys, &sol.x) <= 1.0 + 1e-9);
            let tip = sys.deformed_nodes(&sol.x)[n];
            assert!(tip.norm() <= 16.0 * (1.0 + 1e-9), "{n}: tip {tip}");
            assert!(tip[2] < -15.8 && tip[0].abs() < 0.3, "{n}: tip {tip}");
        }
    }

    #[test]
    fn no_load_makes_an_inextensible_member_longer_than_itself() {
        // Tip forces from 1e-2 to 1e9 N in several directions, dead and follower, on both
        // elements: every solve either is an error or keeps every chord within its length.
        let mut solved = 0;
        let mut refused = 0;
        for k in -2..=9 {
            for dir in [
                Vector3::new(0.0, 0.0, 1.0),
                Vector3::new(1.0, 0.0, 0.0),
                Vector3::new(-0.3, 0.5, 0.8),
            ] {
                for follower in [false, true] {
                    for options in [PLAIN, CORRECTED] {
                        let f = dir.normalize() * 10f64.powi(k);
                        let (m, sys, sol) = loaded_wing(8, 0.0, f, follower, &options);
                        match sol {
                            Ok(sol) => {
                                solved += 1;
                                let ratio = largest_chord_ratio(&m, &sys, &sol.x);
                                assert!(ratio <= 1.0 + 1e-9, "{f} {follower} {options:?}: {ratio}");
                            }
                            Err(_) => refused += 1,
                        }
                    }
                }
            }
        }
        // Most cases solve (both elements up to moderate loads, the plain one further).
        assert!(solved > 80, "{solved} solved, {refused} refused");
    }
}

/// Issue 8: past the Euler load the straight column is still an equilibrium, and Newton finds
/// it; the solution must say that it is unstable and where it became so.
mod buckling {
    use super::*;

    /// A 32-element cantilever column (L = 1, EI2 = 1, EI3 = 10, rigid EA and GA) under a dead
    /// compressive tip load `p` [N] along −a1.
    fn column(p: f64) -> (System, flexwing::static_solve::SteadySolution) {
        let n = 32;
        let mut m = super::elastica::unit_beam(n);
        m.point_loads.push(PointLoad {
            node: n,
            force: Vector3::new(-p, 0.0, 0.0),
            moment: Vector3::zeros(),
            follower: false,
        });
        let sys = System::new(&m).unwrap();
        let sol = static_solve::solve(&sys, &SteadyParams::default(), None).unwrap();
        (sys, sol)
    }

    #[test]
    fn a_column_past_the_euler_load_is_reported_unstable_at_the_euler_load() {
        // Euler: P_cr = pi^2 EI / (4 L^2) for a cantilever (Timoshenko & Gere, Theory of Elastic
        // Stability, §2.1), the weak axis EI2 = 1: 2.4674.
        let p_cr = std::f64::consts::PI.powi(2) / 4.0;
        let (_, below) = column(0.8 * p_cr);
        assert!(below.instability.is_none(), "{:?}", below.instability);
        let (sys, above) = column(1.5 * p_cr);
        // The straight state is the converged equilibrium...
        let tip = sys.deformed_nodes(&above.x)[32];
        assert!(tip[1].abs() < 1e-9 && tip[2].abs() < 1e-9, "{tip}");
        // ...and it is reported unstable, with the load where it became so.
        let inst = above.instability.expect("reported unstable");
        let p_found = inst.critical_load_factor * 1.5 * p_cr;
        assert!((p_found - p_cr).abs() / p_cr < 2e-3, "{p_found} vs {p_cr}");
        assert!(inst.root > 0.0);
        assert_eq!(inst.mode.kind, flexwing::modes::ModeKind::Flatwise);
    }
}

#[test]
fn a_one_element_wing_gives_the_modes_it_has() {
    // Issue 8: the eigen solve asked a margin of 2 count + 6 roots, more than a 1-element wing
    // has finite ones, and rejected its own results. Three modes exist; the first flatwise one
    // is the Euler-Bernoulli 1.8751^2 sqrt(EI/(mu L^4)) = 2.2466 rad/s (theory.md §11.1) within
    // the 1-element discretisation error (measured 2.2097, -1.6 %).
    let m = hale_wing(1);
    let sys = System::with_options(&m, &CORRECTED).unwrap();
    let ms = flexwing::modes::modes(&sys, &sys.initial_state(), 3).unwrap();
    assert_eq!(ms.len(), 3);
    assert!(
        (ms[0].frequency - 2.2466).abs() / 2.2466 < 0.02,
        "{}",
        ms[0].frequency
    );
    assert!(ms.windows(2).all(|w| w[0].frequency <= w[1].frequency));
    // Asking for more than the model has is an error that says how many it has.
    let e = flexwing::modes::modes(&sys, &sys.initial_state(), 40).unwrap_err();
    assert!(e.to_string().contains("at most"), "{e}");
}
