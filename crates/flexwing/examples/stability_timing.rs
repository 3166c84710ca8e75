//! Wall-clock cost of stability sweeps (for BENCHMARKS.md): total and per speed point.
use flexwing::flutter::{sweep, StabilityParams};
use flexwing::static_solve::SteadyParams;
use flexwing::system::SystemOptions;
use std::time::Instant;

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    // Extra deck overrides from the command line, e.g. `wing.aero.suction_upwash=three-quarter-chord`;
    // a first argument `1000` runs only the 1000-element cases.
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let only_large = args.first().is_some_and(|a| a == "1000");
    if only_large {
        args.remove(0);
    }
    for (n, linear) in [(8usize, true), (8, false), (1000, true), (1000, false)] {
        if only_large && n != 1000 {
            continue;
        }
        let mut o = vec![format!("wing.elements={n}")];
        o.extend(args.iter().cloned());
        if !linear {
            o.push("flight.root_aoa_deg=2".into());
            o.push("gravity.enabled=true".into());
        }
        let m = flexwing::deck::parse_str(flexwing::deck::PATIL_WING, "p", &o)
            .unwrap()
            .to_model()
            .unwrap();
        let steady = SteadyParams {
            load_steps: 4,
            ..Default::default()
        };
        let one = StabilityParams {
            speeds: vec![20.0],
            modes: 5,
            linear,
            steady,
            ..Default::default()
        };
        let t = Instant::now();
        sweep(&m, &SystemOptions::default(), &one).unwrap();
        let t1 = t.elapsed();
        let speeds: Vec<f64> = (0..=20).map(|i| 20.0 + 0.25 * i as f64).collect();
        let many = StabilityParams {
            speeds,
            ..one.clone()
        };
        let t = Instant::now();
        let r = sweep(&m, &SystemOptions::default(), &many).unwrap();
        let t2 = t.elapsed();
        println!(
            "{n:5} elements, {}: first point (setup + steady from rest + seed modes) {:.1} ms; 21-point sweep {:.1} ms -> {:.1} ms per further point; crossings {}",
            if linear { "linear   " } else { "nonlinear" },
            t1.as_secs_f64() * 1e3,
            t2.as_secs_f64() * 1e3,
            (t2.as_secs_f64() - t1.as_secs_f64()) * 1e3 / 20.0,
            r.crossings.len()
        );
    }
}
