//! Nonlinear flutter of the wing at a root angle of attack with gravity: Fig. 7 (V-g plots, with the Fig. 6 tip curve at 2 deg) and Figs. 2-3.

use super::*;

pub(super) fn fig7(dir: &Path, report: &mut String) -> Result<serde_json::Value> {
    use crate::paper_data::*;
    let _ = writeln!(
        report,
        "## Fig. 7: frequency and damping against speed, root AoA 2, 3 and 5 deg, with gravity\n"
    );
    // (root AoA [deg], paper damping, paper frequency).
    type Curve = &'static [(f64, f64)];
    let cases: [(f64, Curve, Curve); 3] = [
        (2.0, &FIG7_DAMPING_2DEG, &FIG7_FREQUENCY_2DEG),
        (3.0, &FIG7_DAMPING_3DEG, &FIG7_FREQUENCY_3DEG),
        (5.0, &FIG7_DAMPING_5DEG, &FIG7_FREQUENCY_5DEG),
    ];
    let mut out = Vec::new();
    let mut summary = Vec::new();
    for (alpha, paper_damping, paper_frequency) in cases {
        let (m, params) = nonlinear_case(alpha, speeds(2.0, 40.0, 0.25))?;
        let r = run_sweep(&m, &SystemOptions::default(), &params, true)?;
        let stem = format!("fig7_alpha{alpha:.0}");
        write_vg(
            dir,
            &stem,
            &format!("Fig. 7: root AoA {alpha} deg, with gravity (nonlinear)"),
            &r,
            &VgExtras {
                reference: Some(VgReference {
                    label: "paper (digitised)",
                    frequency: paper_frequency,
                    damping: paper_damping,
                }),
                damping_range: Some((-1.5, 0.5)),
            },
        )?;
        let _ = writeln!(
            report,
            "### root AoA {alpha} deg ({stem}.png, {stem}.csv)\n"
        );
        report.push_str(&crossing_table(&r));
        // The weak instability of the paper's plot range (15-30 m/s): least-damped oscillatory root.
        let least = r
            .points
            .iter()
            .filter(|p| (14.0..=30.0).contains(&p.speed))
            .flat_map(|p| p.eigenvalues.iter().map(move |s| (p.speed, *s)))
            .filter(|(_, s)| s.im > 1.0 && s.re.abs() > 1e-7 * s.norm())
            .max_by(|a, b| a.1.re.total_cmp(&b.1.re));
        let paper_peak = paper_damping
            .iter()
            .copied()
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let (Some((u, s)), Some((pu, ps))) = (least, paper_peak) {
            let _ = writeln!(
                report,
                "\nleast-damped root in 14-30 m/s: Re s = {:.3} 1/s at {:.2} m/s ({:.2} rad/s); paper: {:.3} 1/s at {:.1} m/s\n",
                s.re, u, s.im, ps, pu
            );
        }
        let ours: Vec<String> = r
            .crossings
            .iter()
            .filter(|c| c.kind == flutter::InstabilityKind::Flutter && c.speed <= 30.0)
            .map(|c| format!("{:.2}", c.speed))
            .collect();
        let paper: Vec<String> = zero_crossings(paper_damping)
            .iter()
            .map(|(u, _)| format!("{u:.2}"))
            .collect();
        summary.push(vec![
            format!("{alpha}"),
            if ours.is_empty() {
                "none".into()
            } else {
                ours.join(" - ")
            },
            if paper.is_empty() {
                "none".into()
            } else {
                paper.join(" - ")
            },
        ]);
        if alpha == 2.0 {
            // Fig. 6: tip displacement against speed, as the paper measures it (element centre).
            let rows: Vec<Vec<String>> = FIG6_TIP_VS_SPEED_2DEG
                .iter()
                .filter_map(|&(u, tip)| {
                    let pts: Vec<(f64, f64)> = r
                        .points
                        .iter()
                        .map(|p| (p.speed, p.max_element_displacement[2]))
                        .collect();
                    interpolate(&pts, u).map(|ours| {
                        vec![format!("{u:.2}"), format!("{ours:.3}"), format!("{tip:.3}")]
                    })
                })
                .collect();
            let _ = writeln!(
                report,
                "Fig. 6 at 2 deg: static tip displacement against speed (centre of the last element, the paper's measure; see docs/theory-notes.md)\n"
            );
            report.push_str(&table::markdown_table(
                &["speed [m/s]", "flexwing u3 [m]", "paper (digitised) [m]"],
                &rows,
            ));
            report.push('\n');
        }
        for (u, e) in &r.failures {
            let _ = writeln!(report, "- failed at {u} m/s: {e}");
        }
        out.push(json!({"alpha_deg": alpha, "result": result_json(&r, dir)}));
    }
    let _ = writeln!(
        report,
        "### Fig. 7 summary: flutter ranges below 30 m/s [m/s]\n"
    );
    report.push_str(&table::markdown_table(
        &[
            "root AoA [deg]",
            "flexwing",
            "paper (zero crossings of the digitised damping)",
        ],
        &summary,
    ));
    let _ = writeln!(
        report,
        "\nPaper: flutter occurs in a small speed range above the critical speed; the range and strength \
         shrink with the angle of attack, and near 4.5 deg the damping turns back before reaching zero. \
         Here the range closes at 5.53 deg (the fold of the Fig. 2 boundary curve below; docs/theory-notes.md).\n"
    );
    Ok(json!(out))
}

pub(super) fn fig2(dir: &Path, report: &mut String) -> Result<(serde_json::Value, TipCurves)> {
    use crate::paper_data::{FIG2_FLUTTER_SPEED, FIG3_TIP_AT_FLUTTER};
    // 0.25 deg steps, finer where the paper's curve jumps (0.61-0.63 deg).
    let mut alphas: Vec<f64> = (0..=20).map(|i| 0.25 * i as f64).collect();
    alphas.extend([0.55, 0.6, 0.65, 0.7]);
    alphas.sort_by(f64::total_cmp);
    // The boundary curves in the root AoA (flutter_boundary), over 0-6 deg to show where the
    // flutter range closes; the onsets solved on them at each angle.
    let family = |alpha: f64| -> Result<flexwing::Model, flexwing::error::SolveError> {
        gravity_wing_deck(alpha)
            .and_then(|d| Ok(d.to_model()?))
            .map_err(|e| flexwing::error::SolveError::BadInput(format!("{e:#}")))
    };
    let (_, sweep) = nonlinear_case(0.0, speeds(5.0, 40.0, 0.5))?;
    let params = boundary_params((0.0, 6.0), &sweep);
    let found =
        study::lowest_onsets_on_curves(&family, &SystemOptions::default(), &params, &alphas)
            .context("the Fig. 2 boundary curves failed")?;
    let mut problems = found.problems.clone();
    let points: Vec<(f64, Option<FlutterOnset>)> = alphas
        .iter()
        .copied()
        .zip(found.onsets.iter().copied())
        .collect();
    // Fig. 6 draws the static tip displacement against speed at four of the angles.
    let mut curves: TipCurves = Vec::new();
    for alpha in [0.0, 0.5, 1.0, 2.0] {
        let tip = study::static_tip_curve(
            &family(alpha)?,
            &SystemOptions::default(),
            &sweep.speeds,
            &sweep.steady,
        )?;
        problems.extend(
            tip.failures
                .iter()
                .map(|(u, e)| format!("static tip curve at {alpha} deg: {u} m/s failed: {e}")),
        );
        curves.push((alpha, tip.points));
    }
    let nan = FlutterOnset {
        speed: f64::NAN,
        frequency: f64::NAN,
        tip_node: f64::NAN,
        tip_element: f64::NAN,
        refined: false,
    };
    let rows: Vec<Vec<f64>> = points
        .iter()
        .map(|(a, p)| {
            let p = p.unwrap_or(nan);
            vec![*a, p.speed, p.frequency, p.tip_node, p.tip_element]
        })
        .collect();
    table::write_csv(
        &dir.join("fig2.csv"),
        &[
            "root_aoa_deg",
            "flutter_speed_m_s",
            "flutter_frequency_rad_s",
            "tip_u3_m",
            "last_element_centre_u3_m",
        ],
        &rows,
    )?;
    // NaN where no flutter was found: the plot breaks the line there.
    let series = |f: fn(&FlutterOnset) -> f64| -> Vec<(f64, f64)> {
        points
            .iter()
            .map(|(a, p)| (*a, p.as_ref().map_or(f64::NAN, f)))
            .collect()
    };
    let mut chart = Chart::new(
        "Fig. 2: nonlinear flutter speed vs root angle of attack (gravity on)",
        "root angle of attack [deg]",
        "flutter speed [m/s]",
    );
    chart.series.push(Series::new(
        "flexwing (8 el, Peters 6)",
        series(|p| p.speed),
        Style::LinePoints,
    ));
    chart.series.push(Series::new(
        "paper (digitised)",
        FIG2_FLUTTER_SPEED.to_vec(),
        Style::Points,
    ));
    plot::draw_png_svg(dir, "fig2", &chart)?;
    let mut chart3 = Chart::new(
        "Fig. 3: static tip displacement at the flutter speed (gravity on)",
        "root angle of attack [deg]",
        "tip displacement u3 [m]",
    );
    chart3.series.push(Series::new(
        "flexwing, last element centre (paper's measure)",
        series(|p| p.tip_element),
        Style::LinePoints,
    ));
    chart3.series.push(Series::new(
        "flexwing, tip node",
        series(|p| p.tip_node),
        Style::Line,
    ));
    chart3.series.push(Series::new(
        "paper (digitised)",
        FIG3_TIP_AT_FLUTTER.to_vec(),
        Style::Points,
    ));
    plot::draw_png_svg(dir, "fig3", &chart3)?;
    let _ = writeln!(report, "## Fig. 2 / Fig. 3: nonlinear flutter speed and tip deflection vs root angle of attack (gravity on)\n");
    let paper_speed = |a: f64| {
        // The digitised curve jumps between 0.61 and 0.63 deg; interpolate only on either side.
        if (0.61..0.63).contains(&a) {
            None
        } else {
            interpolate(&FIG2_FLUTTER_SPEED, a)
        }
    };
    let opt = |v: Option<f64>, digits: usize| v.map_or("-".into(), |v| format!("{v:.digits$}"));
    let trows: Vec<Vec<String>> = points
        .iter()
        .map(|(a, p)| match p {
            Some(p) => vec![
                format!("{a:.2}"),
                format!("{:.2}", p.speed),
                opt(paper_speed(*a), 1),
                format!("{:.2}", p.frequency),
                format!("{:.3}", p.tip_node),
                format!("{:.3}", p.tip_element),
                opt(interpolate(&FIG3_TIP_AT_FLUTTER, *a), 2),
            ],
            None => vec![
                format!("{a:.2}"),
                "none in 5-40 m/s".into(),
                opt(paper_speed(*a), 1),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
            ],
        })
        .collect();
    report.push_str(&table::markdown_table(
        &[
            "root AoA [deg]",
            "flutter speed [m/s]",
            "paper [m/s]",
            "frequency [rad/s]",
            "tip u3 [m]",
            "last element centre u3 [m]",
            "paper Fig. 3 [m]",
        ],
        &trows,
    ));
    let _ = writeln!(
        report,
        "\nPaper values: Fig. 2 and Fig. 3 as digitised by AeroBeams.jl, interpolated linearly (the paper's points end at 4.48 deg, \
         where its flutter speed jumps off the plot). The paper's tip displacement matches the centre of the last element \
         (15 m from the root) rather than the tip node. Figures: fig2.png, fig3.png.\n"
    );
    let folds: Vec<String> = found
        .curves
        .curves
        .iter()
        .filter(|c| c.kind == flutter::InstabilityKind::Flutter)
        .flat_map(|c| c.folds.iter())
        .map(|f| {
            format!(
                "{:.4} deg at {:.3} m/s ({})",
                f.parameter,
                f.speed,
                if f.maximum {
                    "a flutter range closes above"
                } else {
                    "a range opens above"
                }
            )
        })
        .collect();
    let _ = writeln!(
        report,
        "Computed by following the flutter boundary in the root AoA (pseudo-arclength continuation of the direct \
         flutter point, `flexwing flutter-boundary --param flight.root_aoa_deg`), seeded by sweeps of 5-40 m/s at \
         0 and 6 deg and beyond every fold; each angle solved on the curves. Folds, where an onset and an offset \
         meet (the extremum of the angle along the curve): {}. The lowest onset jumps at the first (the paper: between 0.61 \
         and 0.63 deg).\n",
        folds.join("; ")
    );
    report_problems(report, &problems);
    Ok((
        json!({
            "folds": found.curves.curves.iter().flat_map(|c| c.folds.iter()).collect::<Vec<_>>(),
            "points": points.iter().map(|(a, p)| json!({"alpha_deg": a, "flutter": p.map(|p| json!({"speed": p.speed, "frequency": p.frequency, "tip_u3": p.tip_node, "last_element_centre_u3": p.tip_element, "refined": p.refined}))})).collect::<Vec<_>>(),
            "problems": problems,
        }),
        curves,
    ))
}
