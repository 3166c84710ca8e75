//! The assembled analytic Jacobians dR/dx and dR/dxdot equal complex-step Jacobians
//! (theory.md §3.7: "Always check the analytic Jacobian against a complex-step Jacobian") at
//! random deformed states of a tree of curved, twisted, anisotropic members (psi != 0), with
//! Peters airloads and inflow on the main member, dead and follower point and distributed
//! loads, gravity, a lumped mass and a moving frame.

mod common;

use flexwing::model::{
    Airfoil, DistributedLoad, Element, FrameMotion, LumpedMass, Member, Model, Node, PointLoad,
    SuctionUpwash, Support,
};
use flexwing::rotation::{c_matrix, from_axis_angle, other_chart};
use flexwing::section::{Inertia, Section, Stiffness};
use flexwing::system::System;
use nalgebra::{Matrix3, Matrix6, Vector3};

struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// A curved and twisted main member (constant k = [k1, k2, k3], element frames from
/// C^ab(x) = C^ab(0) exp(k~ x), theory.md §2.6) with a straight branch at an interior joint.
fn tree_model(rng: &mut Rng) -> Model {
    let k = Vector3::new(0.15, 0.1, -0.2);
    let n_main = 5;
    let dl = 0.8;
    let frame_at = |s: f64| c_matrix(&from_axis_angle(&k, k.norm() * s)).transpose();
    let coupled = Section::from_properties(
        &Stiffness {
            ea: Some(5e5),
            ga2: Some(2e5),
            ga3: None,
            gj: 1.2e3,
            ei2: 2e3,
            ei3: 5e4,
            psi: 0.3,
        },
        &Inertia {
            mu: 1.1,
            cg: [0.05, -0.02],
            i11: 0.05,
            i22: 2e-3,
            i33: 0.048,
            i23: 1e-4,
        },
    )
    .unwrap();
    let mut stiff = Matrix6::<f64>::identity() * 1e3;
    for i in 0..6 {
        for j in 0..6 {
            stiff[(i, j)] += 80.0 * rng.uniform();
        }
    }
    let stiff = (stiff + stiff.transpose()) * 0.5 + Matrix6::identity() * 500.0;
    let full = Section::from_stiffness(stiff, coupled.mass).unwrap();
    let mut nodes = vec![Node {
        name: Some("root".into()),
        position: Vector3::zeros(),
        support: Support::Clamped,
    }];
    let mut elements = Vec::new();
    let mut r = Vector3::zeros();
    for e in 0..n_main {
        let c_mid = frame_at((e as f64 + 0.5) * dl);
        let mid = r + c_mid * Vector3::x() * (0.5 * dl);
        r = mid + c_mid * Vector3::x() * (0.5 * dl);
        nodes.push(Node {
            name: None,
            position: r,
            support: Support::Free,
        });
        elements.push(Element {
            nodes: [e, e + 1],
            length: dl,
            midpoint: mid,
            c_ab: c_mid,
            section: if e % 2 == 0 {
                coupled.clone()
            } else {
                full.clone()
            },
            member: 0,
            aero: Some(Airfoil {
                chord: 0.6,
                reference_axis: 0.4,
                aerodynamic_centre: 0.25,
                lift_slope: 6.0,
                cl0: 0.3,
                cd0: 0.02,
                cm0: -0.05,
                inflow_states: 2 + e % 4,
                suction_efficiency: if e % 2 == 0 { 1.0 } else { 0.4 },
                suction_upwash: if e % 3 == 0 {
                    SuctionUpwash::ThreeQuarterChord
                } else {
                    SuctionUpwash::MidChord
                },
                flap: None,
                stall: None,
            }),
        });
    }
    // Branch from node 2, along a rotated direction.
    let joint = 2;
    let cb = c_matrix(&Vector3::new(0.3, -0.5, 0.9)).transpose();
    let start = nodes[joint].position;
    for i in 0..2 {
        let mid = start + cb * Vector3::x() * (dl * (i as f64 + 0.5));
        nodes.push(Node {
            name: None,
            position: start + cb * Vector3::x() * (dl * (i + 1) as f64),
            support: Support::Free,
        });
        let a = if i == 0 { joint } else { nodes.len() - 2 };
        elements.push(Element {
            nodes: [a, nodes.len() - 1],
            length: dl,
            midpoint: mid,
            c_ab: cb,
            section: coupled.clone(),
            member: 1,
            aero: None,
        });
    }
    let ne = elements.len();
    let nn = nodes.len();
    Model {
        title: "jacobian test tree".into(),
        nodes,
        elements,
        members: vec![
            Member {
                name: "main".into(),
                elements: 0..n_main,
                nodes: (0..=n_main).collect(),
            },
            Member {
                name: "branch".into(),
                elements: n_main..ne,
                nodes: vec![joint, nn - 2, nn - 1],
            },
        ],
        point_loads: vec![
            PointLoad {
                node: n_main,
                force: Vector3::new(3.0, -2.0, 5.0),
                moment: Vector3::new(1.0, 0.5, -2.0),
                follower: true,
            },
            PointLoad {
                node: nn - 1,
                force: Vector3::new(-1.0, 4.0, 2.0),
                moment: Vector3::new(0.3, 0.0, 1.0),
                follower: false,
            },
            PointLoad {
                node: 3,
                force: Vector3::new(0.5, 0.5, -1.0),
                moment: Vector3::zeros(),
                follower: true,
            },
        ],
        distributed_loads: (0..ne)
            .map(|e| DistributedLoad {
                element: e,
                force: Vector3::new(0.2 * e as f64, -1.0, 2.0),
                moment: Vector3::new(0.1, 0.3, -0.2),
                follower: e % 2 == 1,
            })
            .collect(),
        lumped_masses: vec![LumpedMass {
            node: 4,
            mass: 3.0,
            offset: Vector3::new(0.1, 0.2, -0.1),
            inertia: Matrix3::new(0.4, 0.01, 0.0, 0.01, 0.3, 0.02, 0.0, 0.02, 0.5),
            shared: false,
        }],
        gravity: Vector3::new(0.0, 0.0, -9.81),
        frame: FrameMotion {
            velocity: Vector3::new(1.0, 20.0, -0.5),
            angular_velocity: Vector3::new(0.1, -0.2, 0.3),
        },
        air_density: 1.2,
        controls: Vec::new(),
        trim: None,
    }
}

fn check(seed: u64, rotation_scale: f64) {
    let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let model = tree_model(&mut rng);
    let sys = System::new(&model).unwrap();
    assert_eq!(
        sys.n_inflow(),
        2 + 3 + 4 + 5 + 2,
        "the main member carries inflow states"
    );
    let n = sys.len();
    let mut x = vec![0.0; n];
    let mut xd = vec![0.0; n];
    for i in 0..n {
        x[i] = rng.uniform()
            * if i % 18 >= 3 && i % 18 < 6 {
                rotation_scale
            } else {
                1.0
            };
        xd[i] = rng.uniform();
    }
    let inputs = sys.operating_point().at_load(0.7);
    let (rel_a, rel_b) = common::jacobian_errors(&sys, &inputs, &x, &xd);
    assert!(rel_a < 1e-8, "dR/dx: relative error {:e}", rel_a);
    assert!(rel_b < 1e-8, "dR/dxdot: relative error {:e}", rel_b);
    // Tighter than required: the analytic and complex-step derivatives agree to round-off.
    assert!(rel_a < 1e-12 && rel_b < 1e-12, "{:e} {:e}", rel_a, rel_b);
}

#[test]
fn assembled_jacobians_match_complex_step_at_random_states() {
    for seed in 1..4 {
        check(seed, 1.0);
    }
}

#[test]
fn assembled_jacobians_match_complex_step_beyond_180_degrees() {
    for seed in 7..9 {
        check(seed, 6.0);
    }
}

#[test]
fn assembled_jacobians_match_complex_step_with_nodes_in_the_other_chart() {
    // Rotations near a half turn, each free node held in the other chart (c* = -16 c / c^T c,
    // theory.md §1.3) from its first element: the compatibility equations compare the node with
    // the element in the element's chart, and their Jacobian carries d c*/dc.
    let mut rng = Rng(0x5EED_u64.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let model = tree_model(&mut rng);
    let sys = System::new(&model).unwrap();
    let n = sys.len();
    let mut x: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
    let xd: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
    let layout = sys.layout();
    let axis = Vector3::new(0.48, -0.6, 0.64);
    let mut twins = 0;
    for (e, el) in model.elements.iter().enumerate() {
        let th = layout.element(e).theta();
        let c = from_axis_angle(&(axis + Vector3::new(0.0, 0.0, 0.02 * e as f64)), 3.1);
        x[th..th + 3].copy_from_slice(c.as_slice());
        if let Some(nt) = layout.node(el.nodes[0]).rotation() {
            let near = c + Vector3::new(0.01, -0.02, 0.015);
            x[nt..nt + 3].copy_from_slice(other_chart(&near).as_slice());
            twins += 1;
        }
    }
    assert!(twins > 3, "the test needs nodes in the other chart");
    let inputs = sys.operating_point().at_load(0.7);
    let (rel_a, rel_b) = common::jacobian_errors(&sys, &inputs, &x, &xd);
    assert!(rel_a < 1e-12 && rel_b < 1e-12, "{rel_a:e} {rel_b:e}");
    // The residual does not depend on the chart a node is held in.
    let mut back = x.clone();
    for j in 0..model.nodes.len() {
        if let Some(nt) = layout.node(j).rotation() {
            let c = Vector3::new(back[nt], back[nt + 1], back[nt + 2]);
            back[nt..nt + 3].copy_from_slice(other_chart(&c).as_slice());
        }
    }
    let (mut r1, mut r2) = (vec![0.0; n], vec![0.0; n]);
    sys.residual(&x, &xd, &inputs, &mut r1);
    sys.residual(&back, &xd, &inputs, &mut r2);
    let size = r1.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = r1
        .iter()
        .zip(&r2)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        diff < 1e-12 * size,
        "residual changed by {diff:e} (size {size:e})"
    );
}
