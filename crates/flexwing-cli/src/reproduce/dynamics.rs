//! The dynamics section (issue 10): limit cycles of the wing above its flutter speed, and the
//! response to a 1-cos gust with its step convergence.

use super::*;
use flexwing::gust::Gust;
use flexwing::lco::{lco_sweep, LcoParams};
use flexwing::system::{Inputs, System};
use flexwing::transient::{Transient, TransientParams};

/// Released (not continued) LCO points: below flutter they decay, above they settle.
const LCO_SPEEDS: [f64; 4] = [31.0, 32.0, 34.0, 35.0];

pub(super) fn lco(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let model = wing(8)?;
    let system = System::new(&model)?;
    let steady = flexwing::static_solve::SteadyParams::default();
    let points = lco_sweep(
        &system,
        system.operating_point(),
        &LCO_SPEEDS,
        &steady,
        &LcoParams::default(),
        false,
        &mut |_| {},
    )?;
    crate::lco_cmd::write_outputs(
        dir,
        "dynamics_lco",
        "Limit cycles of the Patil wing (8 elements, 0°, no gravity), released 1 cm along the least-stable mode",
        &points,
    )?;
    let eigen_onset = crate::lco_cmd::eigen_flutter_onset(
        &model,
        &SystemOptions::default(),
        speeds(30.0, 36.0, 0.5),
        steady,
    )?;
    let marched = crate::lco_cmd::marched_onset(&points);
    let _ = writeln!(
        report,
        "## Dynamics: limit cycles (time marching, issue 10)\n\nThe 8-element wing at 0°, no \
         gravity, Δt = 5 ms, generalised-α (ρ∞ = 0.8); each speed released 1 cm along its \
         least-stable mode and marched until 5 cycles each change by less than 1e-3 (at most \
         60 s). Amplitudes are half the peak-to-peak motion of the tip element's centre. The \
         paper's Ref. 13 studies these cycles; it gives no table to compare with.\n"
    );
    report.push_str(&crate::lco_cmd::summary_table(&points));
    let _ = writeln!(
        report,
        "\nFlutter onset from the eigenvalues: {}; from the marched growth of the releases: {}.\n",
        eigen_onset.map_or("-".into(), |u| format!("{u:.2} m/s")),
        marched.map_or("-".into(), |m| format!(
            "{:.2} m/s (between {} and {} m/s)",
            m.0, m.1, m.2
        )),
    );
    Ok(json!({
        "points": points,
        "eigen_flutter_onset": eigen_onset,
        "marched_onset": marched.map(|m| m.0),
    }))
}

/// Peaks of the gust response: tip element u3 [m], tip twist [rad], root M2 [N m].
type Peaks = [f64; 3];

/// The wing at 25 m/s, 2°, no gravity, through an upward 1-cos gust of 1 m/s peak and 10 m
/// gradient length, for 1.5 s with step `dt`: the (time, tip u3, twist, root M2) history
/// relative to the steady state, and its peaks.
fn gust_response(dt: f64) -> Result<(Vec<[f64; 4]>, Peaks)> {
    let mut d = builtin_wing()?;
    d.set_root_aoa_deg(2.0);
    let model = d.to_model()?;
    let system = System::new(&model)?;
    let x0 = flexwing::static_solve::solve(&system, &nonlinear_steady(&d), None)?.x;
    let inputs = Inputs {
        gust: Some(Gust::vertical(1.0, 10.0, 0.1)),
        ..system.operating_point().clone()
    };
    let march = Transient::at(&system, &inputs)?;
    let params = TransientParams {
        dt,
        steps: (1.5 / dt).round() as usize,
        ..Default::default()
    };
    let tip = system.n_elements() - 1;
    let read = |x: &[f64]| {
        let e = system.element_state(x, tip);
        [
            e.u[2],
            flexwing::rotation::rotation_vector(&e.theta)[0],
            system.element_state(x, 0).moment[1],
        ]
    };
    let r0 = read(&x0);
    let mut history = Vec::new();
    let mut peaks = [0.0_f64; 3];
    let report = march.run(&x0, &params, &mut |t, x| {
        let r = read(x);
        let d = [r[0] - r0[0], r[1] - r0[1], r[2] - r0[2]];
        for k in 0..3 {
            peaks[k] = peaks[k].max(d[k].abs());
        }
        history.push([t, d[0], d[1], d[2]]);
    })?;
    if let Some((k, e)) = report.failure {
        anyhow::bail!("gust response, dt = {dt} s: step {k} failed: {e}");
    }
    Ok((history, peaks))
}

pub(super) fn gust(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    let (coarse, pc) = gust_response(0.01)?;
    let (fine, pf) = gust_response(0.005)?;
    let rows: Vec<Vec<f64>> = fine.iter().map(|r| r.to_vec()).collect();
    table::write_csv(
        &dir.join("dynamics_gust.csv"),
        &["time_s", "tip_du3_m", "tip_twist_rad", "root_dm2_n_m"],
        &rows,
    )?;
    let chart = |k: usize, y: &str, x: &str| {
        let mut c = Chart::new("", x, y);
        for (label, h) in [("dt = 10 ms", &coarse), ("dt = 5 ms", &fine)] {
            c.series.push(Series::new(
                label,
                h.iter().map(|r| (r[0], r[k])).collect(),
                Style::Line,
            ));
        }
        c
    };
    plot::draw_stacked_png_svg(
        dir,
        "dynamics_gust",
        "1-cos gust (1 m/s, H = 10 m) on the Patil wing at 25 m/s, 2°",
        &[
            chart(1, "tip u3 [m]", ""),
            chart(2, "tip twist [rad]", ""),
            chart(3, "root M2 [N m]", "time [s]"),
        ],
    )?;
    let names = [
        "Tip deflection u3, m",
        "Tip twist, rad",
        "Root bending moment M2, N m",
    ];
    let table_rows: Vec<Vec<String>> = (0..3)
        .map(|k| {
            vec![
                names[k].to_string(),
                format!("{:.5e}", pc[k]),
                format!("{:.5e}", pf[k]),
                format!("{:.1e}", (pc[k] - pf[k]).abs() / pf[k]),
            ]
        })
        .collect();
    let _ = writeln!(
        report,
        "## Dynamics: 1-cos gust\n\nThe 8-element wing at 25 m/s and 2° (no gravity) flies \
         through an upward 1-cos gust of 1 m/s peak and 10 m gradient length (its edge at the \
         root at 0.1 s), convected at the flight speed. Largest changes from the steady state \
         over 1.5 s (issue 10 asks that halving Δt change them by less than 0.5 %):\n"
    );
    report.push_str(&table::markdown_table(
        &["peak", "dt = 10 ms", "dt = 5 ms", "relative change"],
        &table_rows,
    ));
    report.push('\n');
    Ok(json!({"peaks_dt_10ms": pc, "peaks_dt_5ms": pf}))
}
