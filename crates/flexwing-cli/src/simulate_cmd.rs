//! `flexwing simulate`: time marching from the steady state, released along an aeroelastic mode.

use anyhow::{bail, Context, Result};
use flexwing::modes;
use flexwing::transient::{
    largest_growth_rate, release_along, MarchState, Scheme, StepControl, Transient, TransientParams,
};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;

use crate::commands::{
    check_mode_count, emit, load_deck, num, out_dir, read_deck, solve_static, BUILTIN_WING,
};
use crate::plot::{self, Chart, Series, Style};
use crate::table;
use crate::vtk_out::VtkOutput;
use crate::SimulateArgs;
use flexwing::vtk::FieldValue;

/// Parse `--scheme`: alpha, alpha=R, midpoint, bdf2 or theta=T.
pub fn parse_scheme(spec: &str) -> Result<Scheme> {
    match spec.trim() {
        "midpoint" => Ok(Scheme::Theta(0.5)),
        "bdf2" => Ok(Scheme::Bdf2),
        "alpha" => Ok(flexwing::transient::DEFAULT_SCHEME),
        other if other.starts_with("alpha=") => {
            let r = &other["alpha=".len()..];
            let rho_inf: f64 = r
                .parse()
                .with_context(|| format!("--scheme: `{r}` is not a number"))?;
            if !(0.0..=1.0).contains(&rho_inf) {
                bail!("--scheme: the generalised-alpha rho_inf must be between 0 and 1 (got {rho_inf})");
            }
            Ok(Scheme::GeneralizedAlpha { rho_inf })
        }
        other => {
            let Some(t) = other.strip_prefix("theta=") else {
                bail!(
                    "--scheme: expected alpha, alpha=R, midpoint, bdf2 or theta=T, got `{other}`"
                );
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

/// Most time steps of one run (the history is streamed to disk, but the run time grows with
/// the steps: 1e7 steps of the 8-element wing take hours).
pub const MAX_STEPS: usize = 10_000_000;

/// Steps between two ParaView frames when `--vtk` is given without `--vtk-every`.
const DEFAULT_VTK_EVERY: usize = 10;

/// Most shape frames of one run (`--frames`, and `--vtk` frames).
const MAX_FRAMES: usize = 10_000;

/// Most points drawn per curve of the history plot; a longer history is thinned evenly (every
/// k-th step), the CSV file keeps every step.
const MAX_PLOT_POINTS: usize = 20_000;

/// Where a march starts: the steady state (or trim) of its system, the released state, and
/// words on the mode for the report.
struct StartPoint {
    system: flexwing::system::System,
    /// The model of `system` (for the --vtk ribbon).
    model: flexwing::model::Model,
    inputs: flexwing::system::Inputs,
    x0: Vec<f64>,
    start: Vec<f64>,
    title_mode: String,
    json_mode: serde_json::Value,
    title_model: String,
    newton: flexwing::newton::NewtonParams,
}

/// The cantilever path: steady state, the aeroelastic mode `--mode`.
fn wing_start(args: &SimulateArgs, mut deck: flexwing::deck::Deck) -> Result<StartPoint> {
    if args.flight_mode.is_some() {
        bail!("--flight-mode: only for a free-flying aircraft (a deck with [trim] and no support); a supported structure is released along --mode");
    }
    if let Some(a) = args.alpha {
        deck.set_root_aoa_deg(a);
    }
    if let Some(u) = args.speed {
        deck.set_flight_speed(u);
    }
    let l = load_deck(deck, &args.deck, true)?;
    l.deck.require_airspeed()?;
    check_amplitude(args, &l.model)?;
    let x0 = solve_static(&l)?.x;
    let ms =
        modes::modes(&l.system, &x0, args.mode).context("modes about the steady state failed")?;
    let mode = ms
        .get(args.mode - 1)
        .with_context(|| format!("--mode {}: only {} modes found", args.mode, ms.len()))?;
    let start = release_along(&l.system, &x0, &mode.vector, args.amplitude)?;
    Ok(StartPoint {
        inputs: l.system.operating_point().clone(),
        title_mode: format!(
            "mode {} ({:.2} rad/s, Re s = {:.3} 1/s)",
            args.mode, mode.frequency, mode.eigenvalue.re
        ),
        json_mode: json!({"number": args.mode, "eigenvalue": [mode.eigenvalue.re, mode.eigenvalue.im], "kind": mode.kind.name()}),
        title_model: l.model.title.clone(),
        newton: l.deck.steady_params().newton,
        system: l.system,
        model: l.model,
        x0,
        start,
    })
}

/// The free-flight path: trim, the free-free dynamics, the flight mode `--flight-mode`.
fn free_flight_start(args: &SimulateArgs, deck: flexwing::deck::Deck) -> Result<StartPoint> {
    if args.alpha.is_some() {
        bail!(
            "--alpha: a free-flying aircraft finds its angle of attack by the trim; give --speed"
        );
    }
    let l = crate::aircraft_cmd::aircraft_from(deck, &args.deck)?;
    check_amplitude(args, &l.model)?;
    let mut inputs = l.flight.trim_system.operating_point().clone();
    if let Some(u) = args.speed {
        inputs = inputs.at_speed(u);
    }
    let params = l.deck.steady_params();
    let trim = l
        .flight
        .trim(&inputs, &params, None)
        .with_context(|| format!("{}: the trim failed", l.deck.file_name()))?;
    let modes = l.flight.flight_modes(&trim, 40)?;
    let wanted = args.flight_mode.as_deref().unwrap_or("phugoid");
    let mode = modes
        .iter()
        .find(|m| m.name.name() == wanted)
        .with_context(|| {
            let mut names: Vec<&str> = modes.iter().map(|m| m.name.name()).collect();
            names.dedup();
            format!(
                "--flight-mode {wanted}: no such root among the 40 nearest the origin (found: {})",
                names.join(", ")
            )
        })?;
    let start = release_along(
        &l.flight.dynamics,
        &trim.steady.x,
        &mode.vector,
        args.amplitude,
    )?;
    Ok(StartPoint {
        inputs: trim.inputs.clone(),
        title_mode: format!(
            "the {wanted} ({:.3} rad/s, damping {:.3}) from the {} m/s trim",
            mode.frequency_rad_s,
            mode.damping_ratio,
            num(trim.inputs.flight.speed())
        ),
        json_mode: json!({"flight_mode": wanted, "eigenvalue": [mode.eigenvalue.re, mode.eigenvalue.im]}),
        title_model: l.model.title.clone(),
        newton: params.newton,
        system: l.flight.dynamics.clone(),
        model: l.model.clone(),
        x0: trim.steady.x.clone(),
        start,
    })
}

/// The release is a perturbation of the steady state: its largest element-centre displacement
/// cannot exceed the length of the structure.
fn check_amplitude(args: &SimulateArgs, model: &flexwing::model::Model) -> Result<()> {
    let structure_length: f64 = model.elements.iter().map(|e| e.length).sum();
    if args.amplitude > structure_length {
        bail!(
            "--amplitude: {} m is more than the length of the whole structure ({} m); the \
             release is a perturbation along a mode: give a fraction of the span, e.g. 0.01",
            num(args.amplitude),
            num(structure_length)
        );
    }
    Ok(())
}

/// Checks of the command line before any work.
pub fn check_arguments(args: &SimulateArgs) -> Result<()> {
    parse_scheme(&args.scheme)?;
    if args.mode == 0 {
        bail!("--mode: modes are numbered from 1");
    }
    check_mode_count("--mode", args.mode)?;
    if args.steps == 0 {
        bail!("--steps: must be at least 1");
    }
    if args.steps > MAX_STEPS {
        bail!(
            "--steps: {} steps is more than the limit of {MAX_STEPS} for one run (the history \
             is written to disk as it goes, about 150 bytes a step; the run time grows with the \
             steps); run in parts from the end state or use a larger --dt",
            args.steps
        );
    }
    if !(args.dt.is_finite() && args.dt > 0.0) {
        bail!(
            "--dt: the time step dt must be positive and finite (got {})",
            args.dt
        );
    }
    if let Some(k) = args.frames {
        if k == 0 {
            bail!("--frames: the frame interval must be at least 1 step");
        }
        let steps = march_length(args)?.0;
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
        let steps = march_length(args)?.0;
        if args.tol.is_none() && steps / k + 1 > MAX_FRAMES {
            bail!(
                "--vtk-every: {steps} steps every {k} steps is more than {MAX_FRAMES} ParaView \
                 frames; use a larger --vtk-every"
            );
        }
    }
    if let Some(tol) = args.tol {
        if !(tol.is_finite() && tol > 0.0 && tol < 1.0) {
            bail!(
                "--tol: the local error tolerance must be positive and below 1 (got {}), e.g. 1e-6",
                num(tol)
            );
        }
    }
    if !(args.amplitude.is_finite() && args.amplitude > 0.0) {
        bail!(
            "--amplitude: must be positive and finite (got {}) [m]",
            num(args.amplitude)
        );
    }
    if let Some(u) = args.speed {
        let (min, max) = (
            flexwing::deck::limits::MIN_AIRSPEED,
            flexwing::deck::limits::MAX_SPEED,
        );
        if !(u.is_finite() && (min..=max).contains(&u)) {
            bail!(
                "--speed: the flight speed must be between {min} and {max:e} m/s (got {}); time \
                 marching with airloads needs the airflow",
                num(u)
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

/// The number of fixed steps and the length [s] of the march: --time over --dt, or --steps.
fn march_length(args: &SimulateArgs) -> Result<(usize, f64)> {
    let Some(time) = args.time else {
        return Ok((args.steps, args.steps as f64 * args.dt));
    };
    if !(time.is_finite() && time > 0.0) {
        bail!(
            "--time: the length of the march must be positive and finite (got {})",
            num(time)
        );
    }
    let steps = (time / args.dt - 1e-9).ceil().max(1.0);
    if args.tol.is_none() && steps > MAX_STEPS as f64 {
        bail!(
            "--time: {} s in steps of {} s is more than the limit of {MAX_STEPS} steps for one \
             run; use a larger --dt, --tol, or run in parts with --save-state and --restart",
            num(time),
            args.dt
        );
    }
    Ok((steps as usize, time))
}

/// Read a march state saved by --save-state, for a system of `n` unknowns.
fn read_march_state(
    path: &std::path::Path,
    n: usize,
    inputs: &flexwing::system::Inputs,
) -> Result<MarchState> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("--restart: cannot read {}", path.display()))?;
    let state: MarchState = serde_json::from_str(&text).with_context(|| {
        format!(
            "--restart: {} is not a march state written by --save-state",
            path.display()
        )
    })?;
    let lengths_ok = state.state.len() == n
        && state
            .previous
            .as_ref()
            .is_none_or(|(p, h)| p.len() == n && *h > 0.0)
        && state.rate.as_ref().is_none_or(|r| r.len() == n);
    if !lengths_ok || !state.time.is_finite() || state.time < inputs.time {
        bail!(
            "--restart: the march state in {} does not fit this model ({} unknowns, the state \
             has {}): restart with the deck and options of the saved run",
            path.display(),
            n,
            state.state.len()
        );
    }
    Ok(state)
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
    let scheme = parse_scheme(&args.scheme)?;
    let gust = args.gust.as_deref().map(parse_gust).transpose()?;
    let turbulence = args
        .turbulence
        .as_deref()
        .map(|spec| parse_turbulence(spec, args.turbulence_spectrum))
        .transpose()?;
    // One read of the deck; an enabled [trim] makes it a free-flying aircraft (with a clamped
    // support that is a deck error, which the aircraft path reports).
    let mut deck = read_deck(&args.deck, BUILTIN_WING)?;
    // --gust overrides the deck's [gust] table.
    let gust = match gust {
        Some(g) => Some(g),
        None => deck.gust()?,
    };
    if args.stall && deck.enable_generic_stall().is_empty() {
        eprintln!(
            "note: --stall: no lifting member of {} without a stall table of its own",
            deck.file_name()
        );
    }
    let start_point = if deck.trim().is_some_and(|t| t.enabled) {
        free_flight_start(args, deck)?
    } else {
        wing_start(args, deck)?
    };
    let StartPoint {
        system,
        model,
        inputs,
        x0,
        start,
        title_mode,
        json_mode,
        title_model,
        newton,
    } = start_point;
    // Watch the element centre the release moves most.
    let dx: Vec<f64> = start.iter().zip(&x0).map(|(a, b)| a - b).collect();
    let watch = (0..system.n_elements())
        .max_by(|&a, &b| {
            let ua = system.element_state(&dx, a).u.norm();
            let ub = system.element_state(&dx, b).u.norm();
            ua.total_cmp(&ub)
        })
        .unwrap_or(0);
    if let Some(&e) = args.watch.iter().find(|&&e| e >= system.n_elements()) {
        bail!(
            "--watch: element {e} does not exist (the model has {} elements, numbered from 0)",
            system.n_elements()
        );
    }
    let (steps, duration) = march_length(args)?;
    let adaptive = args.tol.map(|tolerance| StepControl {
        tolerance,
        duration,
        // A step may shrink to 1e-4 of the first one and grow to 100 times it.
        dt_min: args.dt * 1e-4,
        dt_max: (args.dt * 100.0).min(duration),
    });
    let params = TransientParams {
        dt: args.dt,
        steps,
        newton,
        scheme,
        adaptive,
    };
    let forced = gust.is_some() || turbulence.is_some();
    let inputs = flexwing::system::Inputs {
        gust,
        turbulence,
        ..inputs
    };
    // A gust run starts from the undisturbed steady state: the gust is the disturbance.
    let start = if forced { x0.clone() } else { start };
    let march = Transient::at(&system, &inputs)?;
    let mut state = match &args.restart {
        Some(path) => read_march_state(path, system.len(), &inputs)?,
        None => MarchState::start(inputs.time, start.clone()),
    };
    // The growth a free motion about the steady state may have: anything faster is numerical
    // and stops the march (transient::run_checked).
    let rate = largest_growth_rate(&system, &inputs, &x0, args.mode.max(6))
        .context("the roots about the steady state (for the spurious-growth check) failed")?;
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
    let t_start = state.time - inputs.time;
    let dir = out_dir(&args.deck.out, "simulate")?;
    let header = [
        "time_s",
        "du1_m",
        "du2_m",
        "du3_m",
        "dtheta1",
        "dtheta2",
        "dtheta3",
        "tip_du3_m",
        "tip_twist_rad",
        "root_dm2_n_m",
    ];
    // Besides the watched element: the last element's u3 and rotation about a1 (the tip of a
    // wing) and the first element's bending moment M2 (B, the root of a wing), from the steady
    // state.
    let tip = system.n_elements() - 1;
    let twist_of =
        |x: &[f64]| flexwing::rotation::rotation_vector(&system.element_state(x, tip).theta)[0];
    let (tip0, twist0, root0) = (
        system.element_state(&x0, tip).u[2],
        twist_of(&x0),
        system.element_state(&x0, 0).moment[1],
    );
    // The history goes to disk as it is computed; memory keeps one peak value per step and at
    // most MAX_PLOT_POINTS rows for the plot.
    let mut csv = table::CsvStream::create(&dir.join("history.csv"), &header)?;
    let thin = (steps + 1).div_ceil(MAX_PLOT_POINTS).max(1);
    let watched_header: Vec<String> = std::iter::once("time_s".to_string())
        .chain(args.watch.iter().flat_map(|e| {
            ["du1_m", "du2_m", "du3_m", "dtwist_rad", "dm2_n_m"].map(|c| format!("e{e}_{c}"))
        }))
        .collect();
    let mut watched = if args.watch.is_empty() {
        None
    } else {
        let names: Vec<&str> = watched_header.iter().map(String::as_str).collect();
        Some(table::CsvStream::create(&dir.join("watched.csv"), &names)?)
    };
    let watched0: Vec<(nalgebra::Vector3<f64>, f64, f64)> = args
        .watch
        .iter()
        .map(|&e| {
            let s = system.element_state(&x0, e);
            (
                s.u,
                flexwing::rotation::rotation_vector(&s.theta)[0],
                s.moment[1],
            )
        })
        .collect();
    let frames_dir = dir.join("frames");
    if args.frames.is_some() {
        std::fs::create_dir_all(&frames_dir)
            .with_context(|| format!("--frames: cannot create {}", frames_dir.display()))?;
    }
    let mut frame_index: Vec<Vec<f64>> = Vec::new();
    let vtk = if args.vtk {
        Some(VtkOutput::new(&dir, &model, &system)?)
    } else {
        None
    };
    let vtk_every = args.vtk_every.unwrap_or(DEFAULT_VTK_EVERY);
    let mut vtk_index: Vec<(f64, String)> = Vec::new();
    let mut plotted: Vec<[f64; 3]> = Vec::new();
    let mut peaks: Vec<f64> = Vec::new();
    let mut write_error: Option<anyhow::Error> = None;
    let e0 = system.element_state(&x0, watch);
    let mut observe = |t: f64, x: &[f64]| {
        let e = system.element_state(x, watch);
        let du = e.u - e0.u;
        let dth = e.theta - e0.theta;
        let row = [
            t,
            du[0],
            du[1],
            du[2],
            dth[0],
            dth[1],
            dth[2],
            system.element_state(x, tip).u[2] - tip0,
            twist_of(x) - twist0,
            system.element_state(x, 0).moment[1] - root0,
        ];
        if write_error.is_none() {
            if let Err(err) = csv.push(&row) {
                write_error = Some(err);
            }
        }
        if let Some(w) = watched.as_mut() {
            let mut row = vec![t];
            for (&e, (u0, w0, m0)) in args.watch.iter().zip(&watched0) {
                let s = system.element_state(x, e);
                let du = s.u - u0;
                row.extend([
                    du[0],
                    du[1],
                    du[2],
                    flexwing::rotation::rotation_vector(&s.theta)[0] - w0,
                    s.moment[1] - m0,
                ]);
            }
            if write_error.is_none() {
                if let Err(err) = w.push(&row) {
                    write_error = Some(err);
                }
            }
        }
        // `peaks` has one entry per state observed before this one: its length is the step.
        if let Some(k) = args.frames {
            if peaks.len().is_multiple_of(k)
                && frame_index.len() < MAX_FRAMES
                && write_error.is_none()
            {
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
            if peaks.len().is_multiple_of(vtk_every)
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
        if peaks.len().is_multiple_of(thin) {
            plotted.push([t, du[2], dth[0]]);
        }
        peaks.push(du[2].abs().max(dth[0].abs()));
        bar.set_position((1000.0 * (t - t_start) / duration).clamp(0.0, 1000.0) as u64);
    };
    // A gust forces the motion, so the spurious-growth bound of a free motion does not apply.
    let report = if forced {
        march.run_from(&mut state, &params, &mut |t, x| {
            observe(t, x);
            true
        })?
    } else {
        march.run_checked_from(&mut state, &x0, rate, &params, &mut observe)?
    };
    bar.finish_and_clear();
    // The march's end: the last completed step (also after a failure).
    let end_time = state.time - inputs.time;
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
    let title = match (&inputs.gust, &inputs.turbulence) {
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
        (None, None) => format!("{title_model}: release along {title_mode}, element {watch}"),
    };
    plot::draw_stacked_png_svg(&dir, "history", &title, &[u3, th])?;
    // The history is complete up to the last step done, also when a step failed.
    table::commit_outputs()?;
    let peak_between = |from: usize, to: usize| {
        peaks[from.min(peaks.len())..to.min(peaks.len())]
            .iter()
            .fold(0.0_f64, |m, &p| m.max(p))
    };
    let n = peaks.len();
    let tail = n.saturating_sub((n / 10).max(1));
    let head = (n / 10).max(1).min(n);
    if args.deck.json {
        emit(&format!(
            "{}\n",
            serde_json::to_string_pretty(&json!({
                "mode": json_mode,
                "watched_element": watch,
                "dt": args.dt,
                "scheme": format!("{scheme:?}"),
                "adaptive_tolerance": args.tol,
                "start_time_s": t_start,
                "end_time_s": end_time,
                "rejected_steps": report.rejected_steps,
                "steps_done": report.steps,
                "newton_iterations": report.iterations,
                "steps_at_roundoff": report.steps_at_roundoff,
                "failure": report.failure.as_ref().map(|(k, e)| json!({"step": k, "time": end_time, "error": e.to_string()})),
                "peak_u3_or_theta1_first_tenth": peak_between(0, head),
                "peak_u3_or_theta1_last_tenth": peak_between(tail, n),
                "output_folder": dir.display().to_string(),
            }))?
        ))?;
    } else {
        emit(&format!(
            "{title}\n{} steps{} from t = {t_start} s to {end_time:.6} s, {} Newton iterations; largest |du3|, |dtheta1| over the last tenth: {:.4e} (start {:.4e})\nwrote {}\n",
            report.steps,
            match args.tol {
                Some(tol) => format!(
                    " (adaptive, tolerance {tol:e}, {} rejected)",
                    report.rejected_steps
                ),
                None => format!(" of {} s", args.dt),
            },
            report.iterations,
            peak_between(tail, n),
            peak_between(0, n),
            dir.display()
        ))?;
    }
    if let Some((k, e)) = &report.failure {
        if let flexwing::SolveError::SpuriousGrowth { .. } = e {
            bail!(
                "the march was stopped at step {k} (t = {end_time:.4} s): {e}; the history up to \
                 it is in {}",
                dir.join("history.csv").display()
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
            "time step {k} (from t = {end_time:.4} s) did not converge: {e}; the history up to it \
             is in {}{hint}",
            dir.join("history.csv").display()
        );
    }
    Ok(())
}
