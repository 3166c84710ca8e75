//! `flexwing simulate`: time marching from the steady state, released along an aeroelastic mode.

use anyhow::{bail, Context, Result};
use flexwing::modes;
use flexwing::transient::{release_along, Scheme, Transient, TransientParams};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;

use crate::commands::{load_with, out_dir, solve_static};
use crate::plot::{self, Chart, Series, Style};
use crate::table;
use crate::SimulateArgs;

/// Parse `--scheme`: midpoint, bdf2 or theta=T.
fn parse_scheme(spec: &str) -> Result<Scheme> {
    match spec.trim() {
        "midpoint" => Ok(Scheme::Theta(0.5)),
        "bdf2" => Ok(Scheme::Bdf2),
        other => {
            let Some(t) = other.strip_prefix("theta=") else {
                bail!("--scheme: expected midpoint, bdf2 or theta=T, got `{other}`");
            };
            let t: f64 = t
                .parse()
                .with_context(|| format!("--scheme: `{t}` is not a number"))?;
            if !(0.5..=1.0).contains(&t) {
                bail!("--scheme: theta must be between 0.5 and 1 (got {t})");
            }
            Ok(Scheme::Theta(t))
        }
    }
}

pub fn run(args: &SimulateArgs) -> Result<()> {
    let scheme = parse_scheme(&args.scheme)?;
    if args.mode == 0 {
        bail!("--mode: modes are numbered from 1");
    }
    if !(args.dt.is_finite() && args.dt > 0.0) {
        bail!(
            "--dt: the time step dt must be positive and finite (got {})",
            args.dt
        );
    }
    if !(args.amplitude.is_finite() && args.amplitude > 0.0) {
        bail!(
            "--amplitude: must be positive and finite (got {}) [m]",
            args.amplitude
        );
    }
    let l = load_with(&args.deck, true, |d| {
        if let Some(a) = args.alpha {
            d.set_root_aoa_deg(a);
        }
        if let Some(u) = args.speed {
            d.set_flight_speed(u);
        }
    })?;
    let x0 = solve_static(&l)?.x;
    let ms =
        modes::modes(&l.system, &x0, args.mode).context("modes about the steady state failed")?;
    let mode = ms
        .get(args.mode - 1)
        .with_context(|| format!("--mode {}: only {} modes found", args.mode, ms.len()))?;
    let start = release_along(&l.system, &x0, &mode.vector, args.amplitude)?;
    // Watch the element centre the release moves most.
    let dx: Vec<f64> = start.iter().zip(&x0).map(|(a, b)| a - b).collect();
    let watch = (0..l.system.n_elements())
        .max_by(|&a, &b| {
            let ua = l.system.element_state(&dx, a).u.norm();
            let ub = l.system.element_state(&dx, b).u.norm();
            ua.total_cmp(&ub)
        })
        .unwrap_or(0);
    let params = TransientParams {
        dt: args.dt,
        steps: args.steps,
        newton: l.deck.steady_params().newton,
        scheme,
    };
    let march = Transient::new(&l.system)?;
    let bar = if args.deck.json {
        ProgressBar::with_draw_target(Some(args.steps as u64), ProgressDrawTarget::hidden())
    } else {
        ProgressBar::new(args.steps as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} steps {elapsed_precise}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(args.steps + 1);
    let report = march.run(&start, &params, &mut |t, x| {
        let e = l.system.element_state(x, watch);
        let e0 = l.system.element_state(&x0, watch);
        let du = e.u - e0.u;
        let dth = e.theta - e0.theta;
        rows.push(vec![t, du[0], du[1], du[2], dth[0], dth[1], dth[2]]);
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    let dir = out_dir(&args.deck.out, "simulate")?;
    let header = [
        "time_s", "du1_m", "du2_m", "du3_m", "dtheta1", "dtheta2", "dtheta3",
    ];
    table::write_csv(&dir.join("history.csv"), &header, &rows)?;
    let series = |k: usize| rows.iter().map(|r| (r[0], r[k])).collect::<Vec<_>>();
    let mut u3 = Chart::new("", "", "u3 - steady [m]");
    u3.series.push(Series::new("", series(3), Style::Line));
    let mut th = Chart::new("", "time [s]", "theta1 - steady (WM)");
    th.series.push(Series::new("", series(4), Style::Line));
    let title = format!(
        "{}: release along mode {} ({:.2} rad/s, Re s = {:.3} 1/s), element {}",
        l.model.title, args.mode, mode.frequency, mode.eigenvalue.re, watch
    );
    plot::draw_stacked_png_svg(&dir, "history", &title, &[u3, th])?;
    let peak = |from: usize| {
        rows[from..]
            .iter()
            .fold(0.0_f64, |m, r| m.max(r[3].abs().max(r[4].abs())))
    };
    let tail = rows.len().saturating_sub((rows.len() / 10).max(1));
    let head = (rows.len() / 10).max(1).min(rows.len());
    let peak_between = |from: usize, to: usize| {
        rows[from..to]
            .iter()
            .fold(0.0_f64, |m, r| m.max(r[3].abs().max(r[4].abs())))
    };
    if args.deck.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "mode": {"number": args.mode, "eigenvalue": [mode.eigenvalue.re, mode.eigenvalue.im], "kind": mode.kind.name()},
                "watched_element": watch,
                "dt": args.dt,
                "steps_done": report.steps,
                "newton_iterations": report.iterations,
                "steps_at_roundoff": report.steps_at_roundoff,
                "failure": report.failure.as_ref().map(|(k, e)| json!({"step": k, "time": *k as f64 * args.dt, "error": e.to_string()})),
                "peak_u3_or_theta1_first_tenth": peak_between(0, head),
                "peak_u3_or_theta1_last_tenth": peak(tail),
                "output_folder": dir,
            }))?
        );
    } else {
        println!("{title}");
        println!(
            "{} steps of {} s, {} Newton iterations; largest |du3|, |dtheta1| over the last tenth: {:.4e} (start {:.4e})",
            report.steps,
            args.dt,
            report.iterations,
            peak(tail),
            peak(0)
        );
        println!("wrote {}", dir.display());
    }
    if let Some((k, e)) = &report.failure {
        let hint = if scheme == Scheme::Theta(0.5) {
            " (if the motion grew without a physical reason: on a deformed model with rigid EA \
             the pure midpoint rule can be unstable; try --scheme bdf2 or a finite EA, e.g. \
             --set wing.section.EA=1e8, see the time-marching notes in docs/theory-notes.md; \
             a flutter above the flutter speed grows physically)"
        } else {
            " (try a smaller --dt)"
        };
        bail!(
            "time step {k} (t = {:.4} s) did not converge: {e}; the history up to it is in {}{hint}",
            *k as f64 * args.dt,
            dir.join("history.csv").display()
        );
    }
    Ok(())
}
