//! `flexwing flutter`: V-g-f sweep with flutter and divergence detection.

use std::path::Path;

use anyhow::{bail, Context, Result};
use flexwing::flutter::{self, InstabilityKind, StabilityParams, StabilityResult};
use flexwing::report::StabilityReport;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;

use flexwing::jobs;
use flexwing::system::System;

use crate::commands::{emit, out_dir, BUILTIN_WING};
use crate::plot::{self, Chart, Series, Style};
use crate::table;
use crate::vtk_out::VtkOutput;
use crate::FlutterArgs;
use flexwing::vtk::FieldValue;

/// Parse FROM:TO:STEP into a list of speeds.
pub fn parse_speeds(spec: &str) -> Result<Vec<f64>> {
    let (from, to, step) = crate::commands::check_sweep(spec)?;
    Ok(jobs::speed_grid(from, to, step)?)
}

/// A progress bar over `speeds` speeds on stderr (hidden when `quiet`).
fn progress_bar(speeds: usize, quiet: bool) -> ProgressBar {
    let bar = ProgressBar::new(speeds as u64);
    if quiet {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} speeds")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message("stability sweep");
    bar
}

/// Run a sweep with a progress bar on stderr.
pub fn run_sweep(
    model: &flexwing::Model,
    options: &flexwing::system::SystemOptions,
    params: &StabilityParams,
    quiet: bool,
) -> Result<StabilityResult> {
    let bar = progress_bar(params.speeds.len(), quiet);
    let r = flutter::sweep_with_progress(model, options, params, &mut |done, _| {
        bar.set_position(done as u64)
    })
    .context("stability sweep failed")?;
    bar.finish_and_clear();
    Ok(r)
}

pub fn run(args: &FlutterArgs) -> Result<()> {
    let deck = crate::commands::read_deck(&args.deck, BUILTIN_WING)?;
    crate::commands::check_memory(&deck)?;
    let request = jobs::FlutterRequest {
        speeds: parse_speeds(&args.speeds)?,
        modes: args.modes,
        linear: args.linear,
        root_aoa_deg: args.alpha,
        plain_element: args.deck.plain_element,
    };
    let bar = progress_bar(request.speeds.len(), args.deck.json);
    let run = jobs::flutter_analysis(deck, &request, &mut |done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    let (l, r) = (&run.loaded, &run.result);
    let dir = out_dir(&args.deck.out, "flutter")?;
    let shown = args.direct || !args.sensitivities.is_empty();
    let system = &l.system;
    let solved = if shown || args.vtk {
        Some(direct_points(args, &run, &request)?)
    } else {
        None
    };
    if args.vtk {
        if let Some(d) = &solved {
            write_crossing_vtk(&dir, &l.model, system, r, d)?;
        }
    }
    let direct = solved.filter(|_| shown);
    write_vg(
        &dir,
        "vg",
        &format!(
            "{} ({})",
            l.model.title,
            if args.linear { "linear" } else { "nonlinear" }
        ),
        r,
        &VgExtras::default(),
    )?;
    // Failures first: they say how far the rest can be trusted.
    for (u, e) in &r.failures {
        eprintln!("warning: speed {u} m/s failed and was skipped: {e}");
    }
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(d) = &direct {
        write_direct_csv(&dir, r, d)?;
    }
    crate::table::commit_outputs()?;
    if args.deck.json {
        let mut v = result_json(r, &dir);
        if let Some(d) = &direct {
            v["direct"] = direct_json(r, d);
        }
        emit(&format!("{}\n", serde_json::to_string_pretty(&v)?))?;
    } else {
        let mut text = format!(
            "{} ({}), {} analysis\n",
            l.model.title,
            l.deck.file_name(),
            if args.linear { "linear" } else { "nonlinear" }
        );
        if !r.failures.is_empty() {
            text.push_str(&format!(
                "{} of {} speeds FAILED (listed on stderr)\n",
                r.failures.len(),
                r.failures.len() + r.points.len()
            ));
        }
        if let Some(why) = r.unresolved() {
            text.push_str(&format!(
                "THE ANSWER IS UNKNOWN: {why}; the table below is what was found, not all there is\n"
            ));
        }
        text.push_str(&crossing_table(r));
        if let Some(d) = &direct {
            text.push_str(&direct_table(r, d));
        }
        if let Some(a) = r.range_advice() {
            text.push_str(&format!("{a}\n"));
        }
        text.push_str(&format!("wrote {}\n", dir.display()));
        emit(&text)?;
    }
    if let Some(why) = r.unresolved() {
        bail!("the stability answer is unknown: {why}");
    }
    Ok(())
}

/// A crossing solved directly, with its sensitivities ([`jobs::DirectPoint`]).
pub use flexwing::jobs::DirectPoint;

/// Solve each crossing of the sweep directly, and its sensitivities to `--sensitivities`
/// ([`jobs::direct_points`] on the deck's text).
fn direct_points(
    args: &FlutterArgs,
    run: &jobs::FlutterRun,
    request: &jobs::FlutterRequest,
) -> Result<Vec<DirectPoint>> {
    let (text, name) = match &args.deck.deck {
        Some(p) => (
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?,
            p.display().to_string(),
        ),
        None => (BUILTIN_WING.0.to_string(), BUILTIN_WING.1.to_string()),
    };
    let source = jobs::DeckSource {
        text,
        name,
        overrides: args.deck.overrides.clone(),
    };
    Ok(jobs::direct_points(
        run,
        request,
        &source,
        &args.sensitivities,
    )?)
}

/// `--vtk`: the mode of every crossing solved directly, as an animation about the steady state
/// at its speed (`crossingNN_PP.vtu`, `crossingNN.pvd`); a crossing whose direct solve failed is
/// reported on stderr and has no files.
fn write_crossing_vtk(
    dir: &Path,
    model: &flexwing::Model,
    system: &System,
    r: &StabilityResult,
    d: &[DirectPoint],
) -> Result<()> {
    let vtk = VtkOutput::new(dir, model, system)?;
    let width = crate::vtk_out::digits(d.len()).max(2);
    for (k, (c, p)) in r.crossings.iter().zip(d).enumerate() {
        let stem = format!("crossing{:0width$}", k + 1);
        match &p.point {
            Ok(b) => {
                let field = [
                    FieldValue::new("speed_m_s", &[b.speed]),
                    FieldValue::new("frequency_rad_s", &[b.frequency]),
                    FieldValue::new("onset", &[f64::from(u8::from(c.onset))]),
                ];
                let eigenvalue = nalgebra::Complex::new(0.0, b.frequency);
                vtk.mode(&stem, &b.state, &b.vector, eigenvalue, &field)?;
            }
            Err(e) => eprintln!(
                "warning: --vtk: no files for the {} at {:.2} m/s: its direct solve failed: {e}",
                crossing_label(c),
                c.speed
            ),
        }
    }
    Ok(())
}

fn crossing_label(c: &flutter::Crossing) -> String {
    jobs::boundary_label(c)
}

/// Markdown tables of the direct points and their sensitivities.
fn direct_table(r: &StabilityResult, d: &[DirectPoint]) -> String {
    let rows: Vec<Vec<String>> = r
        .crossings
        .iter()
        .zip(d)
        .map(|(c, p)| match &p.point {
            Ok(b) => vec![
                crossing_label(c),
                format!("{:.8}", b.speed),
                format!("{:.8}", b.frequency),
                b.iterations.to_string(),
                format!("{:.1e}", b.eigen_residual),
            ],
            Err(e) => vec![
                crossing_label(c),
                format!("FAILED: {e}"),
                "-".into(),
                "-".into(),
                "-".into(),
            ],
        })
        .collect();
    let mut text = String::from("\ndirect solve of each crossing:\n");
    text.push_str(&table::markdown_table(
        &[
            "boundary",
            "speed [m/s]",
            "frequency [rad/s]",
            "Newton iterations",
            "eigen residual",
        ],
        &rows,
    ));
    let rows: Vec<Vec<String>> = r
        .crossings
        .iter()
        .zip(d)
        .flat_map(|(c, p)| {
            let speed = p.point.as_ref().map_or(f64::NAN, |b| b.speed);
            p.sensitivities.iter().map(move |(path, value, s)| match s {
                Ok(s) => vec![
                    format!("{} at {speed:.4} m/s", crossing_label(c)),
                    format!("{path} = {value}"),
                    format!("{:.6e}", s.speed),
                    format!("{:.6e}", s.frequency),
                    format!("{:.4}", s.speed * value / speed),
                ],
                Err(e) => vec![
                    format!("{} at {speed:.4} m/s", crossing_label(c)),
                    format!("{path} = {value}"),
                    format!("FAILED: {e}"),
                    "-".into(),
                    "-".into(),
                ],
            })
        })
        .collect();
    if !rows.is_empty() {
        text.push_str("\nsensitivities (adjoint of the direct solve):\n");
        text.push_str(&table::markdown_table(
            &["boundary", "parameter q", "dU/dq", "dω/dq", "(q/U) dU/dq"],
            &rows,
        ));
    }
    text
}

fn direct_json(r: &StabilityResult, d: &[DirectPoint]) -> serde_json::Value {
    serde_json::to_value(jobs::direct_reports(r, d)).expect("a report serialises")
}

fn write_direct_csv(dir: &Path, r: &StabilityResult, d: &[DirectPoint]) -> Result<()> {
    let rows: Vec<Vec<f64>> = r
        .crossings
        .iter()
        .zip(d)
        .map(|(c, p)| {
            let (u, w, it) = p
                .point
                .as_ref()
                .map_or((f64::NAN, f64::NAN, f64::NAN), |b| {
                    (b.speed, b.frequency, b.iterations as f64)
                });
            vec![
                f64::from(u8::from(c.kind == InstabilityKind::Flutter)),
                f64::from(u8::from(c.onset)),
                c.speed,
                u,
                w,
                it,
            ]
        })
        .collect();
    table::write_csv(
        &dir.join("direct.csv"),
        &[
            "flutter",
            "onset",
            "sweep_speed_m_s",
            "speed_m_s",
            "frequency_rad_s",
            "iterations",
        ],
        &rows,
    )?;
    if d.iter().any(|p| !p.sensitivities.is_empty()) {
        let mut rows = Vec::new();
        for (c, p) in r.crossings.iter().zip(d) {
            let speed = p.point.as_ref().map_or(f64::NAN, |b| b.speed);
            for (path, value, s) in &p.sensitivities {
                let (du, dw) = s
                    .as_ref()
                    .map_or((f64::NAN, f64::NAN), |s| (s.speed, s.frequency));
                rows.push(vec![
                    crossing_label(c),
                    table::format_f64(speed),
                    path.clone(),
                    table::format_f64(*value),
                    table::format_f64(du),
                    table::format_f64(dw),
                ]);
            }
        }
        table::write_csv_strings(
            &dir.join("sensitivities.csv"),
            &[
                "boundary",
                "speed_m_s",
                "parameter",
                "value",
                "d_speed",
                "d_frequency",
            ],
            &rows,
        )?;
    }
    Ok(())
}

/// JSON of a sweep: the library's [`StabilityReport`] and the output folder.
pub fn result_json(r: &StabilityResult, dir: &Path) -> serde_json::Value {
    let mut v = serde_json::to_value(StabilityReport::from(r)).expect("a report serialises");
    v["output_folder"] = json!(dir.display().to_string());
    v
}

/// Markdown table of the stability boundaries.
pub fn crossing_table(r: &StabilityResult) -> String {
    if r.crossings.is_empty() {
        return "no flutter or divergence in the speed range\n".into();
    }
    let rows: Vec<Vec<String>> = r
        .crossings
        .iter()
        .map(|c| {
            vec![
                match c.kind {
                    InstabilityKind::Flutter => "flutter".into(),
                    InstabilityKind::Divergence => "divergence".into(),
                },
                if c.onset {
                    "onset".into()
                } else {
                    "offset".into()
                },
                if c.refined {
                    format!("{:.2}", c.speed)
                } else {
                    format!("{:.2} (grid, not refined)", c.speed)
                },
                if c.kind == InstabilityKind::Flutter {
                    format!("{:.2}", c.frequency)
                } else {
                    "-".into()
                },
                c.mode
                    .map(|m| {
                        format!(
                            "{} ({:.2} rad/s {})",
                            m + 1,
                            r.vacuum_modes[m].frequency,
                            r.vacuum_modes[m].describe()
                        )
                    })
                    .unwrap_or_else(|| match c.kind {
                        InstabilityKind::Divergence => "real root".into(),
                        InstabilityKind::Flutter => "the root tracked for divergence".into(),
                    }),
            ]
        })
        .collect();
    table::markdown_table(
        &[
            "instability",
            "",
            "speed [m/s]",
            "frequency [rad/s]",
            "tracked mode (in vacuo)",
        ],
        &rows,
    )
}

/// Reference points drawn over a V-g-f plot (e.g. a published figure, digitised).
pub struct VgReference<'a> {
    pub label: &'a str,
    /// (speed [m/s], frequency [rad/s]).
    pub frequency: &'a [(f64, f64)],
    /// (speed [m/s], Re s [1/s]).
    pub damping: &'a [(f64, f64)],
}

/// Optional additions to a V-g-f plot.
#[derive(Default)]
pub struct VgExtras<'a> {
    pub reference: Option<VgReference<'a>>,
    /// Fixed range of the damping axis (to show weak instabilities next to well-damped roots).
    pub damping_range: Option<(f64, f64)>,
}

/// V-g-f CSV and plots.
pub fn write_vg(
    dir: &Path,
    stem: &str,
    title: &str,
    r: &StabilityResult,
    extras: &VgExtras,
) -> Result<()> {
    let k = r.vacuum_modes.len();
    let mut header = vec![
        "speed_m_s".to_string(),
        "max_u1".into(),
        "max_u2".into(),
        "max_u3".into(),
        "max_element_u3".into(),
        "real_root".into(),
    ];
    for m in 0..k {
        header.push(format!("mode{}_re", m + 1));
        header.push(format!("mode{}_im", m + 1));
    }
    let rows: Vec<Vec<f64>> = r
        .points
        .iter()
        .map(|p| {
            let mut row = vec![
                p.speed,
                p.max_displacement[0],
                p.max_displacement[1],
                p.max_displacement[2],
                p.max_element_displacement[2],
                p.real_root.unwrap_or(f64::NAN),
            ];
            for s in &p.eigenvalues {
                row.push(s.re);
                row.push(s.im);
            }
            row
        })
        .collect();
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    table::write_csv(&dir.join(format!("{stem}.csv")), &h, &rows)?;
    let mut freq = Chart::new("frequency", "", "Im(s) [rad/s]");
    let mut damp = Chart::new("damping", "speed [m/s]", "Re(s) [1/s]");
    for m in 0..k {
        let label = format!(
            "mode {} ({:.1} rad/s {})",
            m + 1,
            r.vacuum_modes[m].frequency,
            r.vacuum_modes[m].describe()
        );
        freq.series.push(Series::new(
            label.clone(),
            r.points
                .iter()
                .map(|p| (p.speed, p.eigenvalues[m].im))
                .collect(),
            Style::Line,
        ));
        damp.series.push(Series::new(
            label,
            r.points
                .iter()
                .map(|p| (p.speed, p.eigenvalues[m].re))
                .collect(),
            Style::Line,
        ));
    }
    if let Some(reference) = &extras.reference {
        // An empty reference curve would only add a legend entry without points.
        for (chart, points) in [
            (&mut freq, reference.frequency),
            (&mut damp, reference.damping),
        ] {
            if !points.is_empty() {
                chart
                    .series
                    .push(Series::new(reference.label, points.to_vec(), Style::Points));
            }
        }
    }
    damp.y_range = extras.damping_range;
    damp.series.push(Series::new(
        "",
        vec![
            (r.points.first().map_or(0.0, |p| p.speed), 0.0),
            (r.points.last().map_or(1.0, |p| p.speed), 0.0),
        ],
        Style::Dashed,
    ));
    plot::draw_stacked_png_svg(dir, stem, title, &[freq, damp])?;
    Ok(())
}
