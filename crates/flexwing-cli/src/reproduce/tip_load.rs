//! Flutter of the wing bent by a tip load: Figs. 5, 8, 9 and the flutter line of Fig. 6.

use super::*;

/// One variant of the tip-load flutter study (paper Figs. 5, 8 and 9).
struct TipLoadVariant {
    label: &'static str,
    /// How the variant changes the built-in wing deck.
    edit: fn(&mut deck::Deck),
    paper: &'static [(f64, f64)],
}

/// Precurve the 16 m wing with constant curvature k2 [1/m] about b2 (k2 > 0 bends it down,
/// toward -b3): the tip key point moves to the end of the arc.
fn precurve_wing(d: &mut deck::Deck, k2: f64) {
    let l: f64 = 16.0;
    let (x, z) = ((k2 * l).sin() / k2, -(1.0 - (k2 * l).cos()) / k2);
    let wing = wing_member(d);
    wing.curvature = [0.0, k2, 0.0];
    wing.tangent = Some([1.0, 0.0, 0.0]);
    wing.length = Some(l);
    d.points.insert("tip".into(), [x, 0.0, z]);
}

/// The wing with a dead vertical tip load [N], root AoA 0, no gravity, edited by `edit`.
fn tip_load_case(
    load: f64,
    edit: fn(&mut deck::Deck),
) -> Result<(flexwing::Model, flutter::StabilityParams)> {
    let mut d = builtin_wing()?;
    d.point_loads.push(deck::PointLoadInput {
        point: "tip".into(),
        force: [0.0, 0.0, load],
        moment: [0.0; 3],
        follower: false,
    });
    edit(&mut d);
    let steady = nonlinear_steady(&d);
    let params = flutter::StabilityParams {
        speeds: speeds(10.0, 40.0, 0.5),
        modes: 5,
        linear: false,
        steady,
        ..Default::default()
    };
    Ok((d.to_model()?, params))
}

/// Paper Figs. 5, 8 and 9: flutter speed of the wing deformed by a tip load (root AoA 0, no
/// gravity), for the baseline wing, torsion/edgewise coupling psi = +-0.2 and a precurved wing.
pub(super) fn tip_load_flutter(dir: &Path, report: &mut String) -> Result<TipLoadOnsets> {
    use crate::paper_data::*;
    let variants = [
        TipLoadVariant {
            label: "baseline (psi = 0, straight)",
            edit: |_| {},
            paper: &FIG9_FLUTTER_VS_TIP_LOAD,
        },
        TipLoadVariant {
            label: "psi = +0.2",
            edit: |d| {
                wing_member(d)
                    .section
                    .as_mut()
                    .expect("the Patil wing has one section")
                    .psi = Some(0.2)
            },
            paper: &FIG8_FLUTTER_VS_TIP_LOAD_PSI_PLUS,
        },
        TipLoadVariant {
            label: "psi = -0.2",
            edit: |d| {
                wing_member(d)
                    .section
                    .as_mut()
                    .expect("the Patil wing has one section")
                    .psi = Some(-0.2)
            },
            paper: &FIG8_FLUTTER_VS_TIP_LOAD_PSI_MINUS,
        },
        TipLoadVariant {
            label: "precurved, k2 = 0.018 1/m",
            edit: |d| precurve_wing(d, 0.018),
            paper: &FIG9_FLUTTER_VS_TIP_LOAD_PRECURVED,
        },
    ];
    let loads: Vec<f64> = (0..=16).map(|i| 2.5 * i as f64).collect();
    // Fig. 6's downward loads ride on the baseline curves (one range, -45 to 40 N).
    let downward: Vec<f64> = (1..=18).map(|i| -2.5 * i as f64).collect();
    let found: Vec<Result<study::OnsetsOnCurves>> = {
        use rayon::prelude::*;
        variants
            .par_iter()
            .enumerate()
            .map(|(v, variant)| {
                if v == 0 {
                    let samples: Vec<f64> = downward.iter().chain(&loads).copied().collect();
                    onsets_in_tip_load(variant.edit, (-45.0, 40.0), &samples)
                } else {
                    onsets_in_tip_load(variant.edit, (0.0, 40.0), &loads)
                }
            })
            .collect()
    };
    let mut found = found.into_iter().collect::<Result<Vec<_>>>()?;
    // The baseline's downward part, for Fig. 6.
    let below: Vec<Option<FlutterOnset>> = found[0].onsets.drain(..downward.len()).collect();
    let downward: Vec<(f64, Option<FlutterOnset>)> = downward.into_iter().zip(below).collect();
    let problems: Vec<String> = variants
        .iter()
        .zip(&found)
        .flat_map(|(v, f)| f.problems.iter().map(move |p| format!("{}: {p}", v.label)))
        .collect();
    let results: Vec<Option<FlutterOnset>> = found
        .iter()
        .flat_map(|f| f.onsets.iter().copied())
        .collect();
    let _ = writeln!(
        report,
        "## Figs. 5, 8, 9: flutter speed of the wing bent by a dead tip load (root AoA 0, no gravity)\n"
    );
    let mut header = vec!["tip load [N]".to_string()];
    for v in &variants {
        header.push(format!("{}: flexwing [m/s]", v.label));
        header.push("paper [m/s]".into());
    }
    header.push("baseline tip u3 [m]".into());
    header.push("baseline frequency [rad/s]".into());
    let mut rows = Vec::new();
    let mut csv = Vec::new();
    let mut chart = Chart::new(
        "Figs. 8 and 9: flutter speed against tip load (root AoA 0, no gravity)",
        "tip load [N]",
        "flutter speed [m/s]",
    );
    for (i, &load) in loads.iter().enumerate() {
        let mut row = vec![format!("{load:.1}")];
        let mut crow = vec![load];
        for (v, variant) in variants.iter().enumerate() {
            let p = results[v * loads.len() + i];
            row.push(p.map_or("none".into(), |p| format!("{:.2}", p.speed)));
            row.push(interpolate(variant.paper, load).map_or("-".into(), |u| format!("{u:.1}")));
            crow.push(p.map_or(f64::NAN, |p| p.speed));
        }
        let base = results[i];
        row.push(base.map_or("-".into(), |p| {
            format!(
                "{:.3}",
                if p.tip_node.abs() < 1e-9 {
                    0.0
                } else {
                    p.tip_node
                }
            )
        }));
        row.push(base.map_or("-".into(), |p| format!("{:.2}", p.frequency)));
        crow.push(base.map_or(f64::NAN, |p| p.tip_node));
        crow.push(base.map_or(f64::NAN, |p| p.frequency));
        rows.push(row);
        csv.push(crow);
    }
    for (v, variant) in variants.iter().enumerate() {
        chart.series.push(
            Series::new(
                format!("flexwing, {}", variant.label),
                loads
                    .iter()
                    .enumerate()
                    .map(|(i, &l)| {
                        (
                            l,
                            results[v * loads.len() + i].map_or(f64::NAN, |p| p.speed),
                        )
                    })
                    .collect(),
                Style::Line,
            )
            .colored(v),
        );
        chart.series.push(
            Series::new(
                format!("paper, {}", variant.label),
                variant.paper.to_vec(),
                Style::Points,
            )
            .colored(v),
        );
    }
    chart.y_range = Some((15.0, 35.0));
    plot::draw_png_svg(dir, "fig8_fig9", &chart)?;
    // Fig. 5: the baseline against the static tip displacement (last element's centre).
    let baseline: Vec<FlutterOnset> = results[..loads.len()].iter().flatten().copied().collect();
    let mut speed = Chart::new("flutter speed", "", "flutter speed [m/s]");
    speed.series.push(Series::new(
        "flexwing (8 el)",
        baseline.iter().map(|p| (p.tip_element, p.speed)).collect(),
        Style::LinePoints,
    ));
    speed.series.push(Series::new(
        "paper (digitised)",
        FIG5_FLUTTER_SPEED.to_vec(),
        Style::Points,
    ));
    let mut frequency = Chart::new(
        "flutter frequency",
        "static tip displacement u3 at the last element's centre [m]",
        "frequency [rad/s]",
    );
    frequency.series.push(Series::new(
        "flexwing (8 el)",
        baseline
            .iter()
            .map(|p| (p.tip_element, p.frequency))
            .collect(),
        Style::LinePoints,
    ));
    frequency.series.push(Series::new(
        "paper (digitised)",
        FIG5_FLUTTER_FREQUENCY.to_vec(),
        Style::Points,
    ));
    let title =
        "Fig. 5: flutter speed and frequency vs static tip displacement (root AoA 0, no gravity)";
    plot::draw_stacked_png_svg(dir, "fig5", title, &[speed, frequency])?;
    let fig5_rows: Vec<Vec<String>> = loads
        .iter()
        .zip(&results[..loads.len()])
        .filter_map(|(l, p)| p.map(|p| (l, p)))
        .map(|(l, p)| {
            vec![
                format!("{l:.1}"),
                format!("{:.3}", at_rest(p.tip_element)),
                format!("{:.2}", p.speed),
                interpolate(&FIG5_FLUTTER_SPEED, p.tip_element)
                    .map_or("-".into(), |u| format!("{u:.2}")),
                format!("{:.2}", p.frequency),
                interpolate(&FIG5_FLUTTER_FREQUENCY, p.tip_element)
                    .map_or("-".into(), |w| format!("{w:.2}")),
            ]
        })
        .collect();
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    report.push_str(&table::markdown_table(&h, &rows));
    let mut csv_header = vec!["tip_load_N".to_string()];
    csv_header.extend(
        variants
            .iter()
            .map(|v| format!("flutter_speed_m_s [{}]", v.label)),
    );
    csv_header.push("baseline_tip_u3_m".into());
    csv_header.push("baseline_flutter_frequency_rad_s".into());
    let ch: Vec<&str> = csv_header.iter().map(String::as_str).collect();
    table::write_csv(&dir.join("fig8_fig9.csv"), &ch, &csv)?;
    let _ = writeln!(
        report,
        "\nPaper values: Figs. 8 and 9 as digitised by AeroBeams.jl, interpolated linearly; the baseline curve is \
         the psi = 0 curve of Fig. 8 and the straight-wing curve of Fig. 9 (Fig. 5 plots it against the tip displacement). \
         The precurvature is AeroBeams' reading of Fig. 9 (constant k2 = 0.018 1/m, bent down). Figure: fig8_fig9.png.\n"
    );
    let _ = writeln!(
        report,
        "### Fig. 5: baseline flutter against the static tip displacement (last element's centre)\n"
    );
    report.push_str(&table::markdown_table(
        &[
            "tip load [N]",
            "tip u3 [m]",
            "flutter speed [m/s]",
            "paper [m/s]",
            "frequency [rad/s]",
            "paper [rad/s]",
        ],
        &fig5_rows,
    ));
    let _ = writeln!(report, "\nFigure: fig5.png.\n");
    report_problems(report, &problems);
    Ok((
        json!({
            "variants": variants
                .iter()
                .enumerate()
                .map(|(v, variant)| json!({
                    "variant": variant.label,
                    "points": loads.iter().enumerate().map(|(i, &l)| json!({
                        "tip_load_N": l,
                        "flutter": results[v * loads.len() + i].map(|p| json!({"speed": p.speed, "frequency": p.frequency, "tip_u3": p.tip_node, "last_element_centre_u3": p.tip_element, "refined": p.refined})),
                    })).collect::<Vec<_>>(),
                }))
                .collect::<Vec<_>>(),
            "folds": variants.iter().zip(&found).map(|(v, f)| json!({
                "variant": v.label,
                "folds": f.curves.curves.iter().flat_map(|c| c.folds.iter()).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "problems": problems,
        }),
        baseline,
        downward,
    ))
}

/// What the tip-load study gives Fig. 6: its JSON, the baseline's onsets under upward loads,
/// and under downward loads (load [N], onset).
type TipLoadOnsets = (
    serde_json::Value,
    Vec<FlutterOnset>,
    Vec<(f64, Option<FlutterOnset>)>,
);

/// The lowest flutter onset of a tip-load variant at each load, solved on its boundary curves
/// in the tip load over `range` [N] (flutter_boundary).
fn onsets_in_tip_load(
    edit: fn(&mut deck::Deck),
    range: (f64, f64),
    loads: &[f64],
) -> Result<study::OnsetsOnCurves> {
    let family = move |load: f64| -> Result<flexwing::Model, flexwing::error::SolveError> {
        tip_load_case(load, edit)
            .map(|(m, _)| m)
            .map_err(|e| flexwing::error::SolveError::BadInput(format!("{e:#}")))
    };
    let (_, sweep) = tip_load_case(0.0, edit)?;
    let params = boundary_params(range, &sweep);
    study::lowest_onsets_on_curves(&family, &SystemOptions::default(), &params, loads)
        .context("the tip-load boundary curves failed")
}

/// Paper Fig. 6: the flutter speed of the wing bent up or down by a tip load (root AoA 0, no
/// gravity) against its tip displacement, crossed with the static tip displacement against
/// speed at root AoA 0, 0.5, 1 and 2 deg (gravity on). Where the curves cross, the wing at that
/// root AoA flutters (the paper's explanation of Fig. 2).
pub(super) fn fig6(
    dir: &Path,
    report: &mut String,
    curves: &TipCurves,
    upward: &[FlutterOnset],
    downward: &[(f64, Option<FlutterOnset>)],
) -> Result<serde_json::Value> {
    use crate::paper_data::*;
    let mut line: Vec<(f64, f64)> = downward
        .iter()
        .filter_map(|(_, p)| *p)
        .chain(upward.iter().copied())
        .map(|p| (p.tip_element, p.speed))
        .collect();
    line.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut chart = Chart::new(
        "Fig. 6: flutter speed and static tip displacement (root AoA 0-2 deg)",
        "tip displacement u3 at the last element's centre [m]",
        "speed [m/s]",
    );
    chart.series.push(
        Series::new(
            "flexwing: flutter speed (tip load, AoA 0)",
            line.clone(),
            Style::Line,
        )
        .colored(0),
    );
    chart
        .series
        .push(Series::new("paper", FIG6_FLUTTER_VS_TIP_DISP.to_vec(), Style::Points).colored(0));
    let paper_curves: [(f64, &[(f64, f64)]); 4] = [
        (0.0, &FIG6_TIP_VS_SPEED_0DEG),
        (0.5, &FIG6_TIP_VS_SPEED_0_5DEG),
        (1.0, &FIG6_TIP_VS_SPEED_1DEG),
        (2.0, &FIG6_TIP_VS_SPEED_2DEG),
    ];
    for (k, (alpha, paper)) in paper_curves.iter().enumerate() {
        if let Some((_, ours)) = curves.iter().find(|(a, _)| a == alpha) {
            chart.series.push(
                Series::new(
                    format!("flexwing: static tip, AoA {alpha} deg"),
                    ours.iter().map(|&(u, d)| (d, u)).collect(),
                    Style::Line,
                )
                .colored(k + 1),
            );
        }
        chart.series.push(
            Series::new(
                "",
                paper.iter().map(|&(u, d)| (d, u)).collect(),
                Style::Points,
            )
            .colored(k + 1),
        );
    }
    chart.x_range = Some((-3.0, 3.0));
    chart.y_range = Some((0.0, 40.0));
    plot::draw_png_svg(dir, "fig6", &chart)?;
    let rows: Vec<Vec<String>> = downward
        .iter()
        .filter_map(|(l, p)| p.map(|p| (l, p)))
        .map(|(l, p)| {
            vec![
                format!("{l:.1}"),
                format!("{:.3}", at_rest(p.tip_element)),
                format!("{:.2}", p.speed),
                interpolate(&FIG6_FLUTTER_VS_TIP_DISP, p.tip_element)
                    .map_or("-".into(), |u| format!("{u:.2}")),
            ]
        })
        .rev()
        .collect();
    let _ = writeln!(
        report,
        "## Fig. 6: flutter speed against tip displacement, crossed with the static tip displacement against speed\n"
    );
    let _ = writeln!(
        report,
        "Downward tip loads (the upward ones are in the Fig. 5 table):\n"
    );
    report.push_str(&table::markdown_table(
        &[
            "tip load [N]",
            "tip u3 [m]",
            "flutter speed [m/s]",
            "paper [m/s]",
        ],
        &rows,
    ));
    let _ = writeln!(
        report,
        "\nThe static tip curves at 2 deg are compared in the Fig. 7 section; the others are drawn in fig6.png beside the \
         paper's (digitised by AeroBeams.jl). Where a static curve crosses the flutter line the wing at that root AoA \
         flutters. The downward loads are solved on the baseline's boundary curves of Figs. 5, 8, 9 (their problems \
         are listed there).\n"
    );
    Ok(json!({
        "flutter_line": line,
        "static_tip_curves": curves.iter().map(|(a, c)| json!({"alpha_deg": a, "speed_tip_u3": c})).collect::<Vec<_>>(),
    }))
}

/// A displacement of the unloaded wing, at rest to round-off of either sign, printed as 0.
fn at_rest(u: f64) -> f64 {
    if u.abs() < 1e-9 {
        0.0
    } else {
        u
    }
}
