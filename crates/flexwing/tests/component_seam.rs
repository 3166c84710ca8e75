//! The component seam: a component written outside the library (a grounded spring-damper with a
//! state of its own, on one node) joins a system without any change to `System`, the assembly
//! loop or the solvers, and the steady, modal and Jacobian results are those of the exact
//! solutions.

mod common;

use flexwing::error::ModelError;
use flexwing::modes;
use flexwing::presets;
use flexwing::scalar::Scalar;
use flexwing::static_solve::{self, SteadyParams};
use flexwing::system::component::{JacobianSink, Rows, StateView};
use flexwing::system::{Component, Inputs, LayoutBuilder, NodeBlock, SystemBuilder};
use nalgebra::Vector3;

/// A grounded linear spring (stiffness k) and damper (c) on node `node`, acting along the unit
/// vector `d` (a). Its state is the spring-damper force F = k d·û + c d·û̇ [N]; its equation
/// is F − k d·û − c d·û̇ = 0, and it pulls the node back with −F d (added to the node's
/// equilibrium rows, whose applied loads enter with a minus sign).
#[derive(Debug, Clone)]
struct GroundedSpringDamper {
    node: usize,
    d: Vector3<f64>,
    k: f64,
    c: f64,
    /// Filled in by `declare`: the node's displacement unknowns and rows, and the force state.
    at: Option<(NodeBlock, usize)>,
}

impl GroundedSpringDamper {
    fn new(node: usize, d: Vector3<f64>, k: f64, c: f64) -> Self {
        Self {
            node,
            d,
            k,
            c,
            at: None,
        }
    }

    fn blocks(&self) -> (NodeBlock, usize, usize) {
        let (node, force) = self.at.expect("declared when the system was built");
        let u = node.displacement().expect("the spring is on a free node");
        (node, u, force)
    }
}

impl Component for GroundedSpringDamper {
    fn name(&self) -> String {
        format!("grounded spring-damper at node {}", self.node)
    }

    fn declare(&mut self, layout: &mut LayoutBuilder) -> Result<(), ModelError> {
        let node = layout.layout().node(self.node);
        if node.displacement().is_none() {
            return Err(ModelError::BadNode {
                what: "the spring-damper (the node is clamped)".into(),
                node: self.node,
                count: layout.layout().n_nodes(),
            });
        }
        // The force is carried in units of s_F and its equation weighted by 1/s_F, like the
        // beam's own forces and equilibrium rows.
        let s = layout.force_scale();
        let force = layout.add_states(self.name(), &["F"], &[s], &[1.0 / s]);
        self.at = Some((node, force.start));
        Ok(())
    }

    fn residual<T: Scalar>(
        &self,
        x: &StateView<'_, T>,
        xdot: &StateView<'_, T>,
        _inputs: &Inputs,
        r: &mut Rows<'_, T>,
    ) {
        let (node, u, force) = self.blocks();
        let d = self.d.map(T::of);
        let f = x.get(force);
        r.add(
            force,
            f - T::of(self.k) * d.dot(&x.vec3(u)) - T::of(self.c) * d.dot(&xdot.vec3(u)),
        );
        r.add_vec3(node.start(), &(d * f));
    }

    fn jacobians(
        &self,
        _x: &StateView<'_, f64>,
        _xdot: &StateView<'_, f64>,
        _inputs: &Inputs,
        jac: &mut JacobianSink<'_>,
    ) {
        let (node, u, force) = self.blocks();
        jac.dx(force, force, 1.0);
        for i in 0..3 {
            jac.dx(force, u + i, -self.k * self.d[i]);
            jac.dxdot(force, u + i, -self.c * self.d[i]);
            jac.dx(node.start() + i, force, self.d[i]);
        }
    }
}

// Patil wing section (paper Table 1): flatwise EI = 2e4 N m^2, mu = 0.75 kg/m, L = 16 m.
const EI: f64 = 2e4;
const MU: f64 = 0.75;
const L: f64 = 16.0;

#[test]
fn a_tip_spring_carries_its_exact_share_of_a_tip_load() {
    // Euler-Bernoulli cantilever with a tip spring k under a tip load P (linear range):
    // δ = P / (k + 3 EI / L^3) exactly; the default element's nodal deflections are exact for a
    // tip load (docs/theory-notes.md), and P is small enough (δ/L ~ 2e-6) that the geometric
    // nonlinearity is below 1e-10.
    let (k, p) = (20.0, 1e-3);
    for n in [4, 16] {
        let model = presets::patil_wing_tip_load(n, p);
        let sys = SystemBuilder::new(&model)
            .component(GroundedSpringDamper::new(n, Vector3::z(), k, 0.0))
            .build()
            .unwrap();
        assert_eq!(sys.len(), 18 * n + 6 * (n + 1) + 1);
        assert!(sys
            .component_names()
            .last()
            .unwrap()
            .contains("spring-damper"));
        assert_eq!(
            sys.unknown_name(sys.len() - 1),
            format!("grounded spring-damper at node {n} F")
        );
        let sol = static_solve::solve(&sys, &SteadyParams::default(), None).unwrap();
        let tip = sys.node_state(&sol.x, n).u[2];
        let exact = p / (k + 3.0 * EI / L.powi(3));
        assert!(
            (tip - exact).abs() < 1e-9 * exact,
            "{n} elements: {tip} vs {exact}"
        );
        // The spring's force is its state: k δ, and the root reaction carries the rest.
        let f = sol.x[sys.len() - 1] * sys.column_scale()[sys.len() - 1];
        assert!((f - k * exact).abs() < 1e-9 * p, "{f} vs {}", k * exact);
        let root = sys.node_state(&sol.x, 0).reaction_force[2];
        assert!(
            (root + p - f).abs() < 1e-12 + 1e-9 * p,
            "root reaction {root}"
        );
    }
}

/// First root βL of the clamped beam with a tip spring. The mode shape
/// W = A (cosh βx − cos βx) + B (sinh βx − sin βx) is clamped at x = 0; W''(L) = 0 and
/// EI W'''(L) = k W(L) give a 2x2 determinant, bisected between the free (1.875) and pinned
/// (3.927) tip roots.
fn tip_spring_root(k: f64) -> f64 {
    let det = |bl: f64| {
        let b = bl / L;
        let (ch, sh, c, s) = (bl.cosh(), bl.sinh(), bl.cos(), bl.sin());
        let (m_a, m_b) = (ch + c, sh + s);
        let q_a = EI * b.powi(3) * (sh - s) - k * (ch - c);
        let q_b = EI * b.powi(3) * (ch + c) - k * (sh - s);
        m_a * q_b - m_b * q_a
    };
    let (mut lo, mut hi) = (1.8, 3.9);
    assert!(det(lo) * det(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if det(lo) * det(mid) <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn a_tip_spring_raises_the_first_bending_frequency_to_the_closed_form() {
    // Closed form: ω = (βL)^2 sqrt(EI / (μ L^4)) with βL from `tip_spring_root`. Without the
    // spring βL = 1.8751 (the classical cantilever root, a check of the closed form itself).
    assert!((tip_spring_root(0.0) - 1.875104).abs() < 1e-6);
    let k = 20.0;
    let bl = tip_spring_root(k);
    let exact = bl * bl * (EI / (MU * L.powi(4))).sqrt();
    // The element is second order: Richardson extrapolation of 32 and 64 elements. What is left
    // is the rotary inertia the closed form leaves out (i22/μ (βL/L)^2 / 2 ≈ 7e-6).
    let first = |n: usize| {
        let model = presets::patil_wing(n);
        let sys = SystemBuilder::new(&model)
            .component(GroundedSpringDamper::new(n, Vector3::z(), k, 0.0))
            .build()
            .unwrap();
        let ms = modes::modes(&sys, &sys.initial_state(), 1).unwrap();
        ms[0].frequency
    };
    let (w32, w64) = (first(32), first(64));
    let extrapolated = (4.0 * w64 - w32) / 3.0;
    assert!(
        (extrapolated - exact).abs() < 1e-4 * exact,
        "{extrapolated} (32: {w32}, 64: {w64}) vs closed form {exact}"
    );
    assert!(
        exact > 1.5 * 2.2427,
        "the spring stiffens the first mode noticeably"
    );
}

#[test]
fn a_damper_damps_and_the_added_jacobians_match_complex_step() {
    // Jacobians of the whole system with the added component (x and ẋ columns, including the
    // damper's ẋ entries) against complex-step derivatives at a random state.
    let model = presets::patil_wing_tip_load(3, 50.0);
    let sys = SystemBuilder::new(&model)
        .component(GroundedSpringDamper::new(
            2,
            Vector3::new(0.0, 0.6, 0.8),
            30.0,
            4.0,
        ))
        .build()
        .unwrap();
    let mut seed = 12345u64;
    let mut uniform = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let x: Vec<f64> = (0..sys.len()).map(|_| uniform()).collect();
    let xd: Vec<f64> = (0..sys.len()).map(|_| uniform()).collect();
    let (ea, eb) = common::jacobian_errors(&sys, sys.operating_point(), &x, &xd);
    assert!(ea < 1e-12 && eb < 1e-12, "{ea:e} {eb:e}");
    // With the damper on the tip (k = 0), the first mode decays; without it it is undamped.
    let decay = |c: f64| {
        let model = presets::patil_wing(8);
        let sys = SystemBuilder::new(&model)
            .component(GroundedSpringDamper::new(8, Vector3::z(), 0.0, c))
            .build()
            .unwrap();
        modes::modes(&sys, &sys.initial_state(), 1).unwrap()[0]
            .eigenvalue
            .re
    };
    assert!(decay(0.0).abs() < 1e-9, "{}", decay(0.0));
    assert!(decay(0.5) < -1e-3, "{}", decay(0.5));
}

#[test]
fn a_component_on_a_clamped_node_is_refused_with_its_reason() {
    let model = presets::patil_wing(2);
    let err = SystemBuilder::new(&model)
        .component(GroundedSpringDamper::new(0, Vector3::z(), 1.0, 0.0))
        .build()
        .unwrap_err();
    assert!(err.to_string().contains("clamped"), "{err}");
}
