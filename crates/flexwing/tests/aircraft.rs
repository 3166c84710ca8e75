//! The complete free-flying aircraft (issue 9): trim, flight dynamics, invariance and symmetry.

use flexwing::analysis::flight;
use flexwing::prelude::*;
use flexwing::solve::trim;

fn aircraft(overrides: &[&str]) -> Model {
    let sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/patil-aircraft.toml"
    );
    deck::read_file(std::path::Path::new(path), &sets)
        .unwrap()
        .to_model()
        .unwrap()
}

#[test]
fn scratch_trim() {
    for sf in ["1e4", "1"] {
        let model = aircraft(&[&format!("structure.stiffness_factor={sf}")]);
        let sys = System::new(&model).unwrap();
        let inputs = sys.operating_point().clone();
        let t0 = std::time::Instant::now();
        let params = SteadyParams {
            load_steps: 1,
            ..Default::default()
        };
        let t = trim::trim(&sys, &inputs, &params, None).unwrap();
        println!(
            "sf {sf}: {:?} pitch {:.4} deg controls {:?} iters {} path {:?} in {:?}",
            t.attitude,
            t.pitch.to_degrees(),
            t.controls,
            t.steady.iterations,
            t.steady.load_path,
            t0.elapsed()
        );
        let dynamics = System::with_options(
            &model,
            &SystemOptions {
                trim: false,
                ..Default::default()
            },
        )
        .unwrap();
        let modes = flight::flight_modes(
            &dynamics,
            &t.inputs,
            &t.steady.x,
            sys.trim_reference().unwrap(),
            60,
        )
        .unwrap();
        for m in modes.iter() {
            println!(
                "  {:?} s = {:.5} |s| {:.4} zeta {:.4}  {}",
                m.name, m.eigenvalue, m.frequency_rad_s, m.damping_ratio, m.description
            );
        }
    }
}

#[test]
fn scratch_raw() {
    let model = aircraft(&[]);
    let sys = System::new(&model).unwrap();
    let inputs = sys.operating_point().clone();
    let t = trim::trim(&sys, &inputs, &SteadyParams::default(), None).unwrap();
    let dynamics = System::with_options(
        &model,
        &SystemOptions {
            trim: false,
            ..Default::default()
        },
    )
    .unwrap();
    let p = flexwing::eigen::Pencil::at_steady_state(&dynamics, &t.steady.x, &t.inputs).unwrap();
    for shift in [
        num_complex::Complex64::new(-0.05, 0.0),
        num_complex::Complex64::new(0.3, 0.1),
    ] {
        match flexwing::eigen::eigen_near(&p, shift, 12) {
            Ok(v) => {
                for e in v {
                    println!(
                        "{shift}: {:.6e} res {:.2e}",
                        e.value,
                        p.relative_residual(e.value, &e.vector)
                    );
                }
            }
            Err(e) => println!("{shift}: {e}"),
        }
    }
}
