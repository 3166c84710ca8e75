//! `flexwing flutter-boundary`: flutter and divergence boundaries followed along a deck
//! parameter by pseudo-arclength continuation (folds, mode jumps), with the lowest onset
//! sampled on a grid of the parameter.

use std::path::Path;

use anyhow::{bail, Context, Result};
use flexwing::deck;
use flexwing::flutter::{InstabilityKind, StabilityParams};
use flexwing::flutter_boundary::{
    boundary_curves, BoundaryAt, BoundaryCurves, CurveEnd, CurveParams,
};
use flexwing::flutter_point::PointParams;
use flexwing::static_solve::SteadyParams;
use flexwing::system::SystemOptions;
use serde_json::json;

use crate::commands::{emit, load_with, out_dir, BUILTIN_WING};
use crate::flutter_cmd::parse_speeds;
use crate::plot::{self, Chart, Series, Style};
use crate::table;
use crate::BoundaryArgs;

/// Parse A:B (increasing, finite).
pub fn parse_range(spec: &str) -> Result<(f64, f64)> {
    let parts: Vec<&str> = spec.split(':').collect();
    let [a, b] = parts.as_slice() else {
        bail!("--range: expected FROM:TO, got `{spec}`");
    };
    let number = |s: &str| -> Result<f64> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .with_context(|| format!("--range: `{s}` is not a finite number"))
    };
    let (a, b) = (number(a)?, number(b)?);
    if b <= a {
        bail!("--range: FROM must be below TO, got {a}:{b}");
    }
    Ok((a, b))
}

/// The command-line checks that need no deck.
pub fn check_arguments(a: &BoundaryArgs) -> Result<()> {
    parse_range(&a.range)?;
    crate::commands::check_sweep(&a.speeds)?;
    crate::commands::check_mode_count("--modes", a.modes)?;
    if a.samples < 2 || a.samples > 10_000 {
        bail!("--samples: between 2 and 10000, not {}", a.samples);
    }
    if a.interior_sweeps > 1000 {
        bail!(
            "--interior-sweeps: at most 1000 (each is a full stability sweep), not {}",
            a.interior_sweeps
        );
    }
    Ok(())
}

/// The curve computation's settings from the command line and the deck.
fn curve_params(a: &BoundaryArgs, steady: SteadyParams) -> Result<CurveParams> {
    Ok(CurveParams {
        range: parse_range(&a.range)?,
        sweep: StabilityParams {
            speeds: parse_speeds(&a.speeds)?,
            modes: a.modes,
            linear: a.linear,
            steady,
            ..Default::default()
        },
        point: PointParams {
            linear: a.linear,
            steady: SteadyParams {
                check_stability: false,
                ..steady
            },
            ..Default::default()
        },
        interior_sweeps: a.interior_sweeps,
        ..Default::default()
    })
}

/// The boundaries at each sample of the parameter.
pub type Samples = Vec<(f64, Result<Vec<BoundaryAt>, String>)>;

/// The curves of a deck text and their samples at `samples` values of the range.
pub fn compute(
    text: &str,
    name: &str,
    overrides: &[String],
    path: &str,
    options: &SystemOptions,
    params: &CurveParams,
    samples: &[f64],
) -> Result<(BoundaryCurves, Samples)> {
    let family = deck::parameter_family(text, name, overrides, path)?;
    let curves = boundary_curves(&family, options, params)
        .with_context(|| format!("the boundary curves in {path} failed"))?;
    let at = samples
        .iter()
        .map(|&q| {
            (
                q,
                curves
                    .at(&family, options, params, q)
                    .map_err(|e| e.to_string()),
            )
        })
        .collect();
    Ok((curves, at))
}

/// The lowest onset (flutter or divergence) among the boundaries at one parameter value.
pub fn lowest_onset(at: &[BoundaryAt]) -> Option<&BoundaryAt> {
    at.iter()
        .filter(|b| b.onset)
        .min_by(|a, b| a.speed.total_cmp(&b.speed))
}

pub fn run(a: &BoundaryArgs) -> Result<()> {
    let l = load_with(&a.deck, true, |_| {})?;
    let (text, name) = match &a.deck.deck {
        Some(p) => (
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?,
            p.display().to_string(),
        ),
        None => (BUILTIN_WING.0.to_string(), BUILTIN_WING.1.to_string()),
    };
    let options = SystemOptions {
        bending_correction: l.deck.solver().bending_correction && !a.deck.plain_element,
        aerodynamics: true,
        ..Default::default()
    };
    let mut steady = l.deck.steady_params();
    if !a.linear {
        steady.load_steps = steady.load_steps.max(10);
    }
    let params = curve_params(a, steady)?;
    let (lo, hi) = params.range;
    let samples: Vec<f64> = (0..a.samples)
        .map(|i| lo + (hi - lo) * i as f64 / (a.samples - 1) as f64)
        .collect();
    let (curves, at) = compute(
        &text,
        &name,
        &a.deck.overrides,
        &a.param,
        &options,
        &params,
        &samples,
    )?;
    let dir = out_dir(&a.deck.out, "flutter-boundary")?;
    write_outputs(&dir, &a.param, &curves, &at, &l.model.title)?;
    table::commit_outputs()?;
    if a.deck.json {
        let v = json!({
            "parameter": a.param,
            "analysis": if a.linear { "linear" } else { "nonlinear" },
            "curves": curves,
            "samples": samples_json(&at),
            "output_dir": dir.display().to_string(),
        });
        emit(&format!("{}\n", serde_json::to_string_pretty(&v)?))?;
    } else {
        let mut text = format!(
            "{} ({}), {} analysis: boundaries in {} over {lo}..{hi}, speeds {:.2}-{:.2} m/s\n\n",
            l.model.title,
            l.deck.file_name(),
            if a.linear { "linear" } else { "nonlinear" },
            a.param,
            curves.speed_window.0,
            curves.speed_window.1,
        );
        text.push_str(&report(&a.param, &curves, &at));
        text.push_str(&format!("wrote {}\n", dir.display()));
        emit(&text)?;
    }
    let failed: Vec<String> = at
        .iter()
        .filter_map(|(q, r)| r.as_ref().err().map(|e| format!("{q}: {e}")))
        .collect();
    if !failed.is_empty() {
        bail!(
            "the boundaries could not be solved at {} of the samples (first: {})",
            failed.len(),
            failed[0]
        );
    }
    Ok(())
}

fn kind_name(k: InstabilityKind) -> &'static str {
    match k {
        InstabilityKind::Flutter => "flutter",
        InstabilityKind::Divergence => "divergence",
    }
}

fn end_name(e: &CurveEnd) -> String {
    match e {
        CurveEnd::ParameterRange => "range end".into(),
        CurveEnd::SpeedWindow => "speed window edge".into(),
        CurveEnd::Closed => "closed".into(),
        CurveEnd::ZeroFrequency => "frequency to zero".into(),
        CurveEnd::PointBudget => "point budget (cut)".into(),
        CurveEnd::Failed(_) => "FAILED (below)".into(),
    }
}

/// The text report: curves, folds, the lowest onset at each sample, and what was not settled.
pub fn report(param: &str, curves: &BoundaryCurves, at: &Samples) -> String {
    let mut text = String::new();
    let rows: Vec<Vec<String>> = curves
        .curves
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let first = c.points.first();
            let last = c.points.last();
            let fmt = |p: Option<&flexwing::flutter_boundary::CurvePoint>| {
                p.map_or("-".into(), |p| {
                    format!("{:.4} / {:.3}", p.parameter, p.speed)
                })
            };
            vec![
                i.to_string(),
                kind_name(c.kind).into(),
                c.points.len().to_string(),
                fmt(first),
                fmt(last),
                c.folds.len().to_string(),
                format!("{} / {}", end_name(&c.ends.0), end_name(&c.ends.1)),
            ]
        })
        .collect();
    text.push_str("curves (first and last point: parameter / speed [m/s]):\n");
    text.push_str(&table::markdown_table(
        &["curve", "kind", "points", "first", "last", "folds", "ends"],
        &rows,
    ));

    let folds: Vec<Vec<String>> = curves
        .curves
        .iter()
        .enumerate()
        .flat_map(|(i, c)| {
            c.folds.iter().map(move |f| {
                vec![
                    i.to_string(),
                    format!("{:.5}", f.parameter),
                    format!("{:.4}", f.speed),
                    format!("{:.4}", f.frequency),
                    if f.maximum {
                        format!("the range closes above this {param}")
                    } else {
                        format!("a range opens above this {param}")
                    },
                    if f.refined {
                        "exact".into()
                    } else {
                        "estimate".into()
                    },
                ]
            })
        })
        .collect();
    if !folds.is_empty() {
        text.push_str(
            "\nfolds (an onset and an offset meet; exact: the extremum of the parameter along \
             the curve, estimate: from the curve points only):\n",
        );
        text.push_str(&table::markdown_table(
            &[
                "curve",
                param,
                "speed [m/s]",
                "frequency [rad/s]",
                "meaning",
                "located",
            ],
            &folds,
        ));
    }
    let rows: Vec<Vec<String>> = at
        .iter()
        .map(|(q, r)| match r {
            Err(e) => vec![
                format!("{q:.4}"),
                format!("FAILED: {e}"),
                "".into(),
                "".into(),
            ],
            Ok(b) => {
                let low = lowest_onset(b);
                let all: Vec<String> = b
                    .iter()
                    .map(|p| {
                        format!(
                            "{} {} {:.3}",
                            kind_name(p.kind),
                            if p.onset { "on" } else { "off" },
                            p.speed
                        )
                    })
                    .collect();
                // Unstable from the bottom of the window: the lowest boundary is an offset.
                let unstable_below = b.first().is_some_and(|p| !p.onset);
                vec![
                    format!("{q:.4}"),
                    match (low, unstable_below) {
                        (_, true) => format!(
                            "UNSTABLE below {:.6} (the lowest boundary is an offset)",
                            b[0].speed
                        ),
                        (Some(p), false) => format!("{:.6}", p.speed),
                        (None, false) => "none in the window".into(),
                    },
                    low.map_or("-".into(), |p| format!("{:.5}", p.frequency)),
                    all.join(", "),
                ]
            }
        })
        .collect();
    text.push_str("\nlowest onset at each sample (solved on the curves):\n");
    text.push_str(&table::markdown_table(
        &[
            param,
            "lowest onset [m/s]",
            "frequency [rad/s]",
            "every boundary",
        ],
        &rows,
    ));
    for w in curves.warnings() {
        text.push_str(&format!("warning ({param} = q): {w}\n"));
    }
    text.push_str(&format!(
        "\nseeds: {} sweeps (both ends of the range, beyond every fold, and any \
         --interior-sweeps); a boundary curve that touches none of them (an instability born \
         and closed between the sweeps) is not found.\n",
        curves.sweeps.len()
    ));
    text
}

fn samples_json(at: &Samples) -> serde_json::Value {
    json!(at
        .iter()
        .map(|(q, r)| match r {
            Ok(b) => json!({"parameter": q, "boundaries": b, "lowest_onset": lowest_onset(b)}),
            Err(e) => json!({"parameter": q, "error": e}),
        })
        .collect::<Vec<_>>())
}

/// curves.csv (every point), folds.csv, samples.csv (the lowest onset), boundary.png/svg.
pub fn write_outputs(
    dir: &Path,
    param: &str,
    curves: &BoundaryCurves,
    at: &Samples,
    title: &str,
) -> Result<()> {
    let flag = |b: bool| f64::from(u8::from(b));
    let rows: Vec<Vec<f64>> = curves
        .curves
        .iter()
        .enumerate()
        .flat_map(|(i, c)| {
            c.points.iter().map(move |p| {
                vec![
                    i as f64,
                    flag(c.kind == InstabilityKind::Flutter),
                    flag(p.onset),
                    p.parameter,
                    p.speed,
                    p.frequency,
                    p.tip_u3,
                    p.element_u3,
                ]
            })
        })
        .collect();
    table::write_csv(
        &dir.join("curves.csv"),
        &[
            "curve",
            "flutter",
            "onset",
            "parameter",
            "speed_m_s",
            "frequency_rad_s",
            "tip_u3_m",
            "element_u3_m",
        ],
        &rows,
    )?;
    let folds: Vec<Vec<f64>> = curves
        .curves
        .iter()
        .enumerate()
        .flat_map(|(i, c)| {
            c.folds.iter().map(move |f| {
                vec![
                    i as f64,
                    f.parameter,
                    f.speed,
                    f.frequency,
                    flag(f.maximum),
                    flag(f.refined),
                ]
            })
        })
        .collect();
    table::write_csv(
        &dir.join("folds.csv"),
        &[
            "curve",
            "parameter",
            "speed_m_s",
            "frequency_rad_s",
            "maximum",
            "exact",
        ],
        &folds,
    )?;
    let nan = f64::NAN;
    let samples: Vec<Vec<f64>> = at
        .iter()
        .map(|(q, r)| {
            let low = r.as_ref().ok().and_then(|b| lowest_onset(b));
            vec![
                *q,
                low.map_or(nan, |p| p.speed),
                low.map_or(nan, |p| p.frequency),
                low.map_or(nan, |p| p.tip_u3),
                low.map_or(nan, |p| p.element_u3),
            ]
        })
        .collect();
    table::write_csv(
        &dir.join("samples.csv"),
        &[
            "parameter",
            "lowest_onset_m_s",
            "frequency_rad_s",
            "tip_u3_m",
            "element_u3_m",
        ],
        &samples,
    )?;
    let mut chart = Chart::new(
        format!("{title}: stability boundaries against {param}"),
        param,
        "boundary speed [m/s]",
    );
    for (i, c) in curves.curves.iter().enumerate() {
        chart.series.push(Series::new(
            format!("curve {i} ({})", kind_name(c.kind)),
            c.points.iter().map(|p| (p.parameter, p.speed)).collect(),
            if c.kind == InstabilityKind::Flutter {
                Style::Line
            } else {
                Style::Dashed
            },
        ));
    }
    let fold_points: Vec<(f64, f64)> = curves
        .curves
        .iter()
        .flat_map(|c| c.folds.iter().map(|f| (f.parameter, f.speed)))
        .collect();
    if !fold_points.is_empty() {
        chart
            .series
            .push(Series::new("folds", fold_points, Style::Points));
    }
    plot::draw_png_svg(dir, "boundary", &chart)?;
    Ok(())
}
