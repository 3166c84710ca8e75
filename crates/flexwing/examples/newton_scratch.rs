use flexwing::newton::Problem;
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let d = flexwing::deck::parse_str(
        flexwing::deck::PATIL_WING,
        "p",
        &[format!("wing.elements={n}"), "flight.root_aoa_deg=2".into()],
    )
    .unwrap();
    let m = d.to_model().unwrap();
    let sys = flexwing::system::System::new(&m).unwrap();
    let st = flexwing::static_solve::structure(&sys).unwrap();
    let p = flexwing::static_solve::SteadyProblem::new(&sys, sys.operating_point().clone());
    let mut x = sys.initial_state();
    let nn = sys.len();
    let mut r = vec![0.0; nn];
    let mut vals = Vec::new();
    for it in 0..40 {
        p.residual(&x, &mut r);
        let n2: f64 = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        let (imax, nmax) =
            r.iter().enumerate().fold(
                (0, 0.0f64),
                |a, (i, v)| if v.abs() > a.1 { (i, v.abs()) } else { a },
            );
        if nmax < 1e-10 {
            println!("converged at {it}");
            break;
        }
        p.jacobian(&x, &mut vals);
        let lu = st.factor(&vals).unwrap();
        let mut dx = faer::Mat::<f64>::from_fn(nn, 1, |i, _| -r[i]);
        lu.solve_in_place(dx.as_mut());
        // check solve accuracy: J dx + r
        let jm = st.matrix(&vals).unwrap();
        let jd = &jm * &dx;
        let lin_res: f64 = (0..nn)
            .map(|i| (jd[(i, 0)] + r[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let (dimax, dmax) = (0..nn).fold((0, 0.0f64), |a, i| {
            if dx[(i, 0)].abs() > a.1 {
                (i, dx[(i, 0)].abs())
            } else {
                a
            }
        });
        let rot = sys
            .rotation_indices()
            .map(|i| dx[(i, 0)].abs())
            .fold(0.0, f64::max);
        let mut alpha = 1.0;
        let mut trial = x.clone();
        let mut rt = vec![0.0; nn];
        for _ in 0..12 {
            for i in 0..nn {
                trial[i] = x[i] + alpha * dx[(i, 0)];
            }
            p.residual(&trial, &mut rt);
            let t2: f64 = rt.iter().map(|v| v * v).sum::<f64>().sqrt();
            if t2 < (1.0 - 1e-4 * alpha) * n2 {
                break;
            }
            alpha *= 0.5;
        }
        println!("it {it}: |r|2 {n2:.3e} max {nmax:.3e} at {} | lin-res {lin_res:.1e} |dx|max {dmax:.2e} at {} rot {rot:.2e} alpha {alpha}", sys.unknown_name(imax), sys.unknown_name(dimax));
        x = trial;
    }
}
