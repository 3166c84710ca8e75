//! `flexwing flutter`: V-g-f sweep with flutter and divergence detection.

use std::path::Path;

use anyhow::{bail, Context, Result};
use flexwing::flutter::{self, InstabilityKind, StabilityParams, StabilityResult};
use flexwing::report::StabilityReport;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;

use flexwing::deck;
use flexwing::flutter_point::{
    self, BoundaryPoint, BoundarySensitivity, BoundarySolver, PointParams,
};
use flexwing::static_solve::SteadyParams;
use flexwing::system::{System, SystemOptions};

use crate::commands::{emit, load_with, out_dir, BUILTIN_WING};
use crate::plot::{self, Chart, Series, Style};
use crate::table;
use crate::FlutterArgs;

/// Parse FROM:TO:STEP into a list of speeds.
pub fn parse_speeds(spec: &str) -> Result<Vec<f64>> {
    let (from, to, step) = crate::commands::check_sweep(spec)?;
    Ok(flutter::speed_grid(from, to, step))
}

/// Run a sweep with a progress bar on stderr.
pub fn run_sweep(
    model: &flexwing::Model,
    options: &flexwing::system::SystemOptions,
    params: &StabilityParams,
    quiet: bool,
) -> Result<StabilityResult> {
    let bar = ProgressBar::new(params.speeds.len() as u64);
    if quiet {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} speeds")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message("stability sweep");
    let r = flutter::sweep_with_progress(model, options, params, &mut |done, _| {
        bar.set_position(done as u64)
    })
    .context("stability sweep failed")?;
    bar.finish_and_clear();
    Ok(r)
}

pub fn run(args: &FlutterArgs) -> Result<()> {
    let l = load_with(&args.deck, true, |d| {
        if let Some(a) = args.alpha {
            d.set_root_aoa_deg(a);
        }
    })?;
    let params = StabilityParams {
        speeds: parse_speeds(&args.speeds)?,
        modes: args.modes,
        linear: args.linear,
        steady: l.deck.steady_params(),
        ..Default::default()
    };
    let options = flexwing::system::SystemOptions {
        bending_correction: l.deck.solver().bending_correction && !args.deck.plain_element,
        aerodynamics: true,
        ..Default::default()
    };
    let r = run_sweep(&l.model, &options, &params, args.deck.json)?;
    let dir = out_dir(&args.deck.out, "flutter")?;
    let direct = if args.direct || !args.sensitivities.is_empty() {
        Some(direct_points(args, &l, &options, &r)?)
    } else {
        None
    };
    write_vg(
        &dir,
        "vg",
        &format!(
            "{} ({})",
            l.model.title,
            if args.linear { "linear" } else { "nonlinear" }
        ),
        &r,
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
        write_direct_csv(&dir, &r, d)?;
    }
    crate::table::commit_outputs()?;
    if args.deck.json {
        let mut v = result_json(&r, &dir);
        if let Some(d) = &direct {
            v["direct"] = direct_json(&r, d);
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
        text.push_str(&crossing_table(&r));
        if let Some(d) = &direct {
            text.push_str(&direct_table(&r, d));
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

/// A crossing solved directly, with its sensitivities (if asked).
pub struct DirectPoint {
    pub point: Result<BoundaryPoint, String>,
    /// (parameter path, its value, derivatives or why not).
    pub sensitivities: Vec<(String, f64, Result<BoundarySensitivity, String>)>,
}

/// Relative step of the parameter neighbours of the adjoint (central differences of exact
/// residuals; 1e-6 keeps truncation and rounding both below 1e-9 relative on the wing).
const PARAMETER_STEP: f64 = 1e-6;

/// Solve each crossing of the sweep directly, and its sensitivities to `--sensitivities`.
fn direct_points(
    args: &FlutterArgs,
    l: &crate::commands::Loaded,
    options: &SystemOptions,
    r: &StabilityResult,
) -> Result<Vec<DirectPoint>> {
    let system = System::with_options(&l.model, options)?;
    let point_params = PointParams {
        linear: args.linear,
        steady: SteadyParams {
            check_stability: false,
            ..l.deck.steady_params()
        },
        ..Default::default()
    };
    let points = flutter_point::solve_crossings(&system, point_params, r)?;
    let solver = BoundarySolver::new(&system, point_params)?;
    // The deck text, for the parameters' values and their neighbours.
    let (text, name) = match &args.deck.deck {
        Some(p) => (
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?,
            p.display().to_string(),
        ),
        None => (BUILTIN_WING.0.to_string(), BUILTIN_WING.1.to_string()),
    };
    // --alpha is one more override, before the parameter's: a sensitivity to the root angle
    // itself perturbs it about --alpha (set after the overrides, it overwrote the perturbation
    // and the derivative came out zero).
    let mut base = args.deck.overrides.clone();
    if let Some(a) = args.alpha {
        base.push(format!("flight.root_aoa_deg={a:e}"));
    }
    let system_at = |path: &str, value: f64| -> Result<System> {
        let mut o = base.clone();
        o.push(format!("{path}={value:e}"));
        let deck = deck::read_str(&text, &name, &o)?;
        Ok(System::with_options(&deck.to_model()?, options)?)
    };
    let mut values = Vec::new();
    for path in &args.sensitivities {
        values.push((path.clone(), deck::number_at(&text, &name, &base, path)?));
    }
    let mut out = Vec::new();
    for p in points {
        let mut sens = Vec::new();
        if let Ok(point) = &p {
            let adjoint = solver.adjoint(point).map_err(|e| e.to_string());
            for (path, value) in &values {
                let h = PARAMETER_STEP * if *value == 0.0 { 1.0 } else { value.abs() };
                let d = adjoint.as_ref().map_err(Clone::clone).and_then(|a| {
                    let minus = system_at(path, value - h).map_err(|e| format!("{e:#}"))?;
                    let plus = system_at(path, value + h).map_err(|e| format!("{e:#}"))?;
                    solver
                        .sensitivity(a, &minus, &plus, h)
                        .map_err(|e| e.to_string())
                });
                sens.push((path.clone(), *value, d));
            }
        }
        out.push(DirectPoint {
            point: p.map_err(|e| e.to_string()),
            sensitivities: sens,
        });
    }
    Ok(out)
}

fn crossing_label(c: &flutter::Crossing) -> String {
    format!(
        "{} {}",
        match c.kind {
            InstabilityKind::Flutter => "flutter",
            InstabilityKind::Divergence => "divergence",
        },
        if c.onset { "onset" } else { "offset" }
    )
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
    json!(r
        .crossings
        .iter()
        .zip(d)
        .map(|(c, p)| {
            let sens: Vec<serde_json::Value> = p
                .sensitivities
                .iter()
                .map(|(path, value, s)| match s {
                    Ok(s) => json!({"parameter": path, "value": value,
                        "d_speed": s.speed, "d_frequency": s.frequency}),
                    Err(e) => json!({"parameter": path, "value": value, "error": e}),
                })
                .collect();
            match &p.point {
                Ok(b) => json!({"boundary": crossing_label(c), "point": b, "sensitivities": sens}),
                Err(e) => json!({"boundary": crossing_label(c), "error": e}),
            }
        })
        .collect::<Vec<_>>())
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
