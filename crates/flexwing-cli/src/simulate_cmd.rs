//! `flexwing simulate`: time marching from the steady state, released along an aeroelastic mode.
//!
//! The march is [`flexwing::jobs::prepare_simulation`] and [`flexwing::jobs::Simulation::run`];
//! this module reads the options into a [`SimulateRequest`] and writes what the march hands it
//! (history CSV, watched elements, frames, ParaView files, the plot, the report).

use anyhow::{bail, Context, Result};
use flexwing::jobs::{self, JobError, SimulateRequest, HISTORY_COLUMNS};
use flexwing::transient::{MarchState, Scheme};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::commands::{check_memory, emit, out_dir, read_deck, BUILTIN_WING};
use crate::plot::{self, Chart, Series, Style};
use crate::table;
use crate::vtk_out::VtkOutput;
use crate::SimulateArgs;
use flexwing::vtk::FieldValue;

/// A request error as the command line names it: the request field `dt` is the option
/// `--dt`, `flight_mode` is `--flight-mode`.
pub fn flag_error(e: JobError) -> anyhow::Error {
    match e {
        JobError::Invalid { field, message } => {
            anyhow::anyhow!("--{}: {message}", field.replace('_', "-"))
        }
        other => other.into(),
    }
}

/// Parse `--scheme`: alpha, alpha=R, midpoint, bdf2 or theta=T.
pub fn parse_scheme(spec: &str) -> Result<Scheme> {
    jobs::parse_scheme(spec).map_err(flag_error)
}

/// Steps between two ParaView frames when `--vtk` is given without `--vtk-every`.
const DEFAULT_VTK_EVERY: usize = 10;

/// Most shape frames of one run (`--frames`, and `--vtk` frames).
const MAX_FRAMES: usize = 10_000;

/// Most points drawn per curve of the history plot; a longer history is thinned evenly (every
/// k-th step), the CSV file keeps every step.
const MAX_PLOT_POINTS: usize = 20_000;

/// The request of the options (without the restart, read in [`run`]).
fn request_of(args: &SimulateArgs) -> Result<SimulateRequest> {
    Ok(SimulateRequest {
        alpha: args.alpha,
        speed: args.speed,
        dt: args.dt,
        steps: args.steps,
        time: args.time,
        tol: args.tol,
        mode: args.mode,
        flight_mode: args.flight_mode.clone(),
        amplitude: args.amplitude,
        scheme: parse_scheme(&args.scheme)?,
        gust: args.gust.as_deref().map(parse_gust).transpose()?,
        turbulence: args
            .turbulence
            .as_deref()
            .map(|spec| parse_turbulence(spec, args.turbulence_spectrum))
            .transpose()?,
        stall: args.stall,
        watch: args.watch.clone(),
        restart: None,
        plain_element: args.deck.plain_element,
    })
}

/// Checks of the command line before any work.
pub fn check_arguments(args: &SimulateArgs) -> Result<()> {
    let request = request_of(args)?;
    request.check().map_err(flag_error)?;
    let steps = request.march_length().map_err(flag_error)?.0;
    if let Some(k) = args.frames {
        if k == 0 {
            bail!("--frames: the frame interval must be at least 1 step");
        }
        if args.tol.is_none() && steps / k + 1 > MAX_FRAMES {
            bail!(
                "--frames: {steps} steps every {k} steps is more than {MAX_FRAMES} frames; use a \
                 larger interval"
            );
        }
    }
    if args.vtk {
        let k = args.vtk_every.unwrap_or(DEFAULT_VTK_EVERY);
        if k == 0 {
            bail!("--vtk-every: the interval between two ParaView frames must be at least 1 step");
        }
        if args.tol.is_none() && steps / k + 1 > MAX_FRAMES {
            bail!(
                "--vtk-every: {steps} steps every {k} steps is more than {MAX_FRAMES} ParaView \
                 frames; use a larger --vtk-every"
            );
        }
    }
    Ok(())
}

/// The two or three comma-separated fields of `flag`'s value `spec`; the error shows the
/// expected `form`.
fn spec_fields<'a>(flag: &'a str, spec: &'a str, form: &str) -> Result<Vec<&'a str>> {
    let parts: Vec<&str> = spec.split(',').map(str::trim).collect();
    if !(2..=3).contains(&parts.len()) {
        bail!("{flag}: expected {form}, got `{spec}`");
    }
    Ok(parts)
}

/// Field `s` of `flag` as a number, named `what` in the error.
fn spec_number(flag: &str, what: &str, s: &str) -> Result<f64> {
    s.parse::<f64>()
        .with_context(|| format!("{flag}: the {what} `{s}` is not a number"))
}

/// Parse `--gust W0,H[,T0]` into an upward 1-cos gust.
fn parse_gust(spec: &str) -> Result<flexwing::gust::Gust> {
    let flag = "--gust";
    let parts = spec_fields(
        flag,
        spec,
        "W0,H or W0,H,T0 (peak m/s, gradient length m, start s)",
    )?;
    let amplitude = spec_number(flag, "peak velocity", parts[0])?;
    let length = spec_number(flag, "gradient length", parts[1])?;
    let start = match parts.get(2) {
        Some(t) => spec_number(flag, "start time", t)?,
        None => 0.1,
    };
    let gust = flexwing::gust::Gust::vertical(amplitude, length, start);
    gust.check().map_err(|e| anyhow::anyhow!("{flag}: {e}"))?;
    Ok(gust)
}

/// Parse `--turbulence SIGMA,L[,SEED]` into vertical turbulence of `spectrum`.
fn parse_turbulence(
    spec: &str,
    spectrum: crate::TurbulenceSpectrum,
) -> Result<flexwing::turbulence::Turbulence> {
    let flag = "--turbulence";
    let parts = spec_fields(
        flag,
        spec,
        "SIGMA,L or SIGMA,L,SEED (RMS m/s, scale length m, seed)",
    )?;
    let sigma = spec_number(flag, "RMS velocity", parts[0])?;
    let length = spec_number(flag, "scale length", parts[1])?;
    let seed = match parts.get(2) {
        Some(s) => s
            .parse::<u64>()
            .with_context(|| format!("{flag}: the seed `{s}` is not a whole number"))?,
        None => 1,
    };
    let spectrum = match spectrum {
        crate::TurbulenceSpectrum::Dryden => flexwing::turbulence::Spectrum::Dryden,
        crate::TurbulenceSpectrum::VonKarman => flexwing::turbulence::Spectrum::VonKarman,
    };
    flexwing::turbulence::Turbulence::new(spectrum, sigma, length, seed)
        .map_err(|e| anyhow::anyhow!("{flag}: {e}"))
}

/// Read a march state saved by --save-state (the library checks that it fits the model).
fn read_march_state(path: &std::path::Path) -> Result<MarchState> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("--restart: cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| {
        format!(
            "--restart: {} is not a march state written by --save-state",
            path.display()
        )
    })
}

/// Write a march state (JSON) atomically: a temporary file beside it, then a rename.
fn write_march_state(path: &std::path::Path, state: &MarchState) -> Result<()> {
    let text = serde_json::to_string(state)?;
    let tmp = path.with_extension("json.partial");
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, path))
        .with_context(|| format!("--save-state: cannot write {}", path.display()))
}

pub fn run(args: &SimulateArgs) -> Result<()> {
    check_arguments(args)?;
    let mut request = request_of(args)?;
    if let Some(path) = &args.restart {
        request.restart = Some(read_march_state(path)?);
    }
    // One read of the deck; an enabled [trim] makes it a free-flying aircraft (with a clamped
    // support that is a deck error, which the aircraft path reports).
    let deck = read_deck(&args.deck, BUILTIN_WING)?;
    check_memory(&deck)?;
    let sim = jobs::prepare_simulation(deck, &request).map_err(flag_error)?;
    for note in &sim.notes {
        eprintln!("note: --{note}");
    }
    let scheme = sim.params.scheme;
    let watch = sim.watched_element();
    let duration = sim.duration();
    let t_start = sim.start_time();
    let title_model = sim.model.title.clone();
    // Progress in thousandths of the march's time (adaptive steps have no known count).
    let bar = if args.deck.json {
        ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden())
    } else {
        ProgressBar::new(1000)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {percent} % of the march {elapsed_precise}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let dir = out_dir(&args.deck.out, "simulate")?;
    // The history goes to disk as it is computed; memory keeps at most MAX_PLOT_POINTS rows
    // for the plot.
    let mut csv = table::CsvStream::create(&dir.join("history.csv"), &HISTORY_COLUMNS)?;
    let thin = (sim.params.steps + 1).div_ceil(MAX_PLOT_POINTS).max(1);
    let watched_header: Vec<String> = std::iter::once("time_s".to_string())
        .chain(sim.watched_columns())
        .collect();
    let mut watched = if args.watch.is_empty() {
        None
    } else {
        let names: Vec<&str> = watched_header.iter().map(String::as_str).collect();
        Some(table::CsvStream::create(&dir.join("watched.csv"), &names)?)
    };
    let frames_dir = dir.join("frames");
    if args.frames.is_some() {
        std::fs::create_dir_all(&frames_dir)
            .with_context(|| format!("--frames: cannot create {}", frames_dir.display()))?;
    }
    let mut frame_index: Vec<Vec<f64>> = Vec::new();
    let vtk = if args.vtk {
        Some(VtkOutput::new(&dir, &sim.model, &sim.system)?)
    } else {
        None
    };
    let vtk_every = args.vtk_every.unwrap_or(DEFAULT_VTK_EVERY);
    let mut vtk_index: Vec<(f64, String)> = Vec::new();
    let mut plotted: Vec<[f64; 3]> = Vec::new();
    let mut write_error: Option<anyhow::Error> = None;
    // The number of states observed so far: the step of the current one.
    let mut step = 0_usize;
    let mut state = sim.start.clone();
    let run = sim.run(&mut state, &mut |system, t, x, row| {
        if write_error.is_none() {
            if let Err(err) = csv.push(&row.values) {
                write_error = Some(err);
            }
        }
        if let Some(w) = watched.as_mut() {
            let line: Vec<f64> = std::iter::once(t)
                .chain(row.watched.iter().flatten().copied())
                .collect();
            if write_error.is_none() {
                if let Err(err) = w.push(&line) {
                    write_error = Some(err);
                }
            }
        }
        if let Some(k) = args.frames {
            if step.is_multiple_of(k) && frame_index.len() < MAX_FRAMES && write_error.is_none() {
                let rows: Vec<Vec<f64>> = system
                    .deformed_nodes(x)
                    .iter()
                    .enumerate()
                    .map(|(j, p)| vec![j as f64, p[0], p[1], p[2]])
                    .collect();
                let name = frames_dir.join(format!("frame_{:06}.csv", frame_index.len()));
                match table::write_csv(&name, &["node", "x_m", "y_m", "z_m"], &rows) {
                    Ok(()) => frame_index.push(vec![frame_index.len() as f64, t]),
                    Err(err) => write_error = Some(err),
                }
            }
        }
        if let Some(v) = &vtk {
            if step.is_multiple_of(vtk_every)
                && vtk_index.len() < MAX_FRAMES
                && write_error.is_none()
            {
                let name = format!("simulate_{:06}.vtu", vtk_index.len());
                match v.state(&name, x, &[FieldValue::new("TimeValue", &[t])]) {
                    Ok(()) => vtk_index.push((t, name)),
                    Err(err) => write_error = Some(err),
                }
            }
        }
        if step.is_multiple_of(thin) {
            plotted.push([t, row.values[3], row.values[4]]);
        }
        step += 1;
        bar.set_position((1000.0 * (t - t_start) / duration).clamp(0.0, 1000.0) as u64);
    })?;
    bar.finish_and_clear();
    let end_time = run.output.end_time_s;
    if let Some(path) = &args.save_state {
        write_march_state(path, &state)?;
    }
    if let Some(err) = write_error {
        return Err(err);
    }
    csv.finish()?;
    if let Some(w) = watched {
        w.finish()?;
    }
    if let Some(v) = &vtk {
        v.collection("simulate", &vtk_index)?;
    }
    if args.frames.is_some() {
        table::write_csv(
            &frames_dir.join("index.csv"),
            &["frame", "time_s"],
            &frame_index,
        )?;
    }
    let mut u3 = Chart::new("", "", "u3 - steady [m]");
    u3.series.push(Series::new(
        "",
        plotted.iter().map(|r| (r[0], r[1])).collect(),
        Style::Line,
    ));
    let mut th = Chart::new("", "time [s]", "theta1 - steady (WM)");
    th.series.push(Series::new(
        "",
        plotted.iter().map(|r| (r[0], r[2])).collect(),
        Style::Line,
    ));
    let title = match (&sim.inputs.gust, &sim.inputs.turbulence) {
        (Some(g), _) => format!(
            "{title_model}: 1-cos gust of {} m/s, gradient length {} m, element {watch}",
            g.amplitude, g.gradient_length
        ),
        (None, Some(t)) => format!(
            "{title_model}: {} turbulence, RMS {} m/s, scale {} m, seed {}, element {watch}",
            t.spectrum.name(),
            t.intensity,
            t.length_scale,
            t.seed
        ),
        (None, None) => format!(
            "{title_model}: release along {}, element {watch}",
            sim.release_title
        ),
    };
    plot::draw_stacked_png_svg(&dir, "history", &title, &[u3, th])?;
    // The history is complete up to the last step done, also when a step failed.
    table::commit_outputs()?;
    if args.deck.json {
        let mut out = serde_json::to_value(&run.output)?;
        out["output_folder"] = serde_json::json!(dir.display().to_string());
        emit(&format!("{}\n", serde_json::to_string_pretty(&out)?))?;
    } else {
        emit(&format!(
            "{title}\n{} steps{} from t = {t_start} s to {end_time:.6} s, {} Newton iterations; largest |du3|, |dtheta1| over the last tenth: {:.4e} (start {:.4e})\nwrote {}\n",
            run.report.steps,
            match args.tol {
                Some(tol) => format!(
                    " (adaptive, tolerance {tol:e}, {} rejected)",
                    run.report.rejected_steps
                ),
                None => format!(" of {} s", args.dt),
            },
            run.report.iterations,
            run.output.peak_u3_or_theta1_last_tenth,
            run.peak,
            dir.display()
        ))?;
    }
    if let Some(message) = run.failure_message() {
        let history = dir.join("history.csv");
        if let Some((_, flexwing::SolveError::SpuriousGrowth { .. })) = run.failure() {
            bail!(
                "{message}; the history up to it is in {}",
                history.display()
            );
        }
        let hint = if scheme == Scheme::Theta(0.5) {
            " (if the motion grew without a physical reason: on a deformed model with rigid EA \
             the pure midpoint rule can be unstable; try --scheme bdf2 or a finite EA, e.g. \
             --set wing.section.EA=1e8, see the time-marching notes in docs/theory-notes.md; \
             a flutter above the flutter speed grows physically)"
        } else {
            " (try a smaller --dt)"
        };
        bail!(
            "{message}; the history up to it is in {}{hint}",
            history.display()
        );
    }
    Ok(())
}
