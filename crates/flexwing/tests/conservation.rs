//! Conservation in free motion (issue 10): the energy of the undamped beam in vacuo, marched by
//! the midpoint rule (the conservative scheme).

mod common;

use flexwing::static_solve::{self, SteadyParams};
use flexwing::system::{System, SystemOptions};
use flexwing::transient::{Scheme, Transient, TransientParams};
use flexwing::Model;

/// Kinetic energy ½ [P;H]ᵀ M⁻¹ [P;H] ΔL of the elements of `x` and their strain energy
/// ½ [F;M]ᵀ S [F;M] ΔL (theory §2.2-2.3), each summed over the elements.
fn energies(model: &Model, system: &System, x: &[f64]) -> (f64, f64) {
    let mut kinetic = 0.0;
    let mut strain = 0.0;
    for (e, el) in model.elements.iter().enumerate() {
        let minv = el.section.mass.try_inverse().unwrap();
        let (k, s) =
            common::energy_densities(&system.element_state(x, e), &minv, &el.section.compliance);
        kinetic += k * el.length;
        strain += s * el.length;
    }
    (kinetic, strain)
}

/// The built-in wing without flight speed and with a dead tip force `force` (TOML array).
fn loaded(force: &str) -> Model {
    let text = format!(
        "{}\n[[point_loads]]\npoint = \"tip\"\nforce = {force}\n",
        flexwing::deck::PATIL_WING
    );
    flexwing::deck::parse_str(&text, "tip.toml", &["flight.speed=0".to_string()])
        .unwrap()
        .to_model()
        .unwrap()
}

#[test]
fn in_vacuo_the_midpoint_rule_keeps_the_energy_of_a_plucked_wing() {
    // The wing (plain element, in vacuo, no flight speed) held by a 1 N tip load, then released:
    // a consistent start (the static state, at rest, strains compatible with the geometry).
    // The energy of the free motion, kinetic from the momenta at the middle of each step (the
    // mean of its ends) and strain from the internal forces there (where the midpoint rule
    // holds them), stays constant: measured 1.9e-8 relative over 1000 steps of 10 ms
    // (4.4 periods of the first bending mode). The issue asks for 1e-6.
    let free = common::wing(&["flight.speed=0"]);
    let options = SystemOptions {
        bending_correction: false,
        ..SystemOptions::in_vacuo()
    };
    let held = System::with_options(&loaded("[0.0, 0.0, 1.0]"), &options).unwrap();
    let system = System::with_options(&free, &options).unwrap();
    let start = static_solve::solve(&held, &SteadyParams::default(), None)
        .unwrap()
        .x;
    let march = Transient::new(&system).unwrap();
    let params = TransientParams {
        dt: 0.01,
        steps: 1000,
        scheme: Scheme::Theta(0.5),
        ..Default::default()
    };
    let mut previous: Option<Vec<f64>> = None;
    let mut energy = Vec::new();
    let report = march
        .run(&start, &params, &mut |_, x| {
            if let Some(p) = &previous {
                let middle: Vec<f64> = p.iter().zip(x).map(|(a, b)| 0.5 * (a + b)).collect();
                let (kinetic, _) = energies(&free, &system, &middle);
                let (_, strain) = energies(&free, &system, x);
                energy.push(kinetic + strain);
            }
            previous = Some(x.to_vec());
        })
        .unwrap();
    assert!(report.failure.is_none(), "{:?}", report.failure);
    assert_eq!(energy.len(), 1000);
    let e0 = energy[0];
    // The motion is not trivial: the energy moves between strain and motion (the strain
    // energy of the held wing is 0.0340 J).
    assert!(e0 > 0.03, "{e0}");
    let drift = energy
        .iter()
        .map(|e| (e / e0 - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-6, "{drift:e}");
}
