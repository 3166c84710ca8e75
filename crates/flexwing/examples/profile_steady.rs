//! Timing breakdown of one steady solve of the 8-element HALE wing (for BENCHMARKS.md).
use flexwing::newton::SparseStructure;
use flexwing::system::System;
use std::time::Instant;

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(8);
    let m = flexwing::presets::patil_wing_tip_load(n, 20.0);
    let sys = System::new(&m).unwrap();
    let st = SparseStructure::new(sys.len(), sys.pattern_a()).unwrap();
    let x = sys.initial_state();
    let z = vec![0.0; sys.len()];
    let mut vals = Vec::new();
    let reps = 200;
    let t = Instant::now();
    for _ in 0..reps {
        sys.jacobian_a(&x, &z, sys.operating_point(), &mut vals);
    }
    let tj = t.elapsed() / reps;
    let t = Instant::now();
    for _ in 0..reps {
        let _ = st.matrix(&vals).unwrap();
    }
    let tm = t.elapsed() / reps;
    let t = Instant::now();
    for _ in 0..reps {
        let _ = st.factor(&vals).unwrap();
    }
    let tf = t.elapsed() / reps;
    println!(
        "n_el={n} unknowns={} nnz={} jacobian {tj:?} matrix {tm:?} factor(incl matrix) {tf:?}",
        sys.len(),
        vals.len()
    );
}
