//! `flexwing static` and `flexwing modes`.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{bail, Context, Result};
use flexwing::deck::{self, limits, Deck};
use flexwing::jobs;
use flexwing::modes::{self, Mode};
use serde_json::json;

use crate::plot::{self, Chart, Series, Style};
use crate::table;
use crate::vtk_out::{self, VtkOutput};
use crate::{DeckArgs, ModesArgs, StaticArgs};
use flexwing::vtk::FieldValue;

/// A loaded deck with its model and system ([`flexwing::jobs::Loaded`]).
pub use flexwing::jobs::Loaded;

// ---------------------------------------------------------------------------------------------
// Limits of the command line and the memory budget

/// Most modes one run may ask for (`--count`, `--modes`, `--mode`).
pub const MAX_MODES: usize = 500;
/// Most speeds in one stability sweep (each is a nonlinear steady state and an eigen solve;
/// the sweep refines every crossing to 0.01 m/s by itself, so a finer grid buys nothing).
pub const MAX_SWEEP_POINTS: usize = 10_000;
/// Default memory budget [bytes] when `--max-memory` is not given (also capped by the memory
/// available).
pub const DEFAULT_MEMORY_LIMIT: u64 = 8 << 30;

/// What a command will do, for its memory estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Work {
    /// Steady solves only.
    Static,
    /// Eigen solves (modes, stability sweeps).
    Eigen,
    /// Eigen solve and time marching of `steps` steps.
    Simulate { steps: usize },
}

/// Bytes per unknown of the system, measured with /usr/bin/time on the Patil wing meshed
/// with 2500 and 5000 elements (6 inflow states): steady solve 1.7 kB, modes in vacuo 6.3 kB,
/// modes with airloads, flutter and simulate 8.5-9.6 kB. The estimates take about twice that.
const BYTES_PER_UNKNOWN_STATIC: u64 = 4_000;
const BYTES_PER_UNKNOWN_EIGEN: u64 = 16_000;
/// The model itself (sections and frames of each element).
const BYTES_PER_ELEMENT: u64 = 2_000;
/// The program, its tables and plots.
const BASE_BYTES: u64 = 64 << 20;
/// Per time step: its peak value, kept for the report (the history itself is streamed).
const BYTES_PER_STEP: u64 = 8;

/// The work of this run and its memory budget, set once by `main` before any work.
static BUDGET: OnceLock<(Work, u64, String)> = OnceLock::new();

/// Parse `4G`, `512M`, `100k`, `1000000` (bytes; binary multiples).
pub fn parse_size(text: &str) -> Result<u64> {
    let t = text.trim();
    let (number, unit) = t
        .find(|c: char| c.is_ascii_alphabetic())
        .map_or((t, ""), |i| t.split_at(i));
    let multiple: u64 = match unit.to_ascii_lowercase().trim_end_matches(['b', 'i']) {
        "" => 1,
        "k" => 1 << 10,
        "m" => 1 << 20,
        "g" => 1 << 30,
        "t" => 1 << 40,
        _ => bail!("--max-memory: unknown unit in `{text}` (use e.g. 4G, 512M)"),
    };
    let value: f64 = number
        .trim()
        .parse()
        .with_context(|| format!("--max-memory: `{text}` is not a size (use e.g. 4G, 512M)"))?;
    let bytes = value * multiple as f64;
    if !(bytes.is_finite() && (1.0..1.8e19).contains(&bytes)) {
        bail!("--max-memory: `{text}` is not a usable size (use e.g. 4G, 512M)");
    }
    Ok(bytes as u64)
}

/// Memory available to a new process [bytes] (`MemAvailable` of /proc/meminfo), if known.
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb.saturating_mul(1024))
}

pub use flexwing::report::num;

/// `1.5 GB` style.
fn gigabytes(bytes: u64) -> String {
    format!("{:.2} GB", bytes as f64 / 1e9)
}

/// Record the work and the memory budget of this run (from `--max-memory`).
pub fn set_budget(work: Work, max_memory: Option<&str>) -> Result<()> {
    let available = available_memory();
    let (limit, how) = match max_memory {
        Some(text) => {
            let limit = parse_size(text)?;
            (limit, format!("--max-memory {text}"))
        }
        None => {
            let limit = available.map_or(DEFAULT_MEMORY_LIMIT, |a| a.min(DEFAULT_MEMORY_LIMIT));
            (
                limit,
                format!(
                    "the default: the smaller of 8 GiB and the memory available{}; raise it \
                     with --max-memory",
                    available.map_or(String::new(), |a| format!(", {}", gigabytes(a)))
                ),
            )
        }
    };
    let _ = BUDGET.set((work, limit, how));
    Ok(())
}

/// Estimated peak memory of `work` on a model of this size [bytes].
pub fn estimate_memory(size: &deck::ModelSize, work: Work) -> u64 {
    let unknowns = size.unknowns(true) as u64;
    let per_unknown = match work {
        Work::Static => BYTES_PER_UNKNOWN_STATIC,
        Work::Eigen | Work::Simulate { .. } => BYTES_PER_UNKNOWN_EIGEN,
    };
    let steps = match work {
        Work::Simulate { steps } => steps as u64,
        _ => 0,
    };
    BASE_BYTES
        .saturating_add(unknowns.saturating_mul(per_unknown))
        .saturating_add((size.elements as u64).saturating_mul(BYTES_PER_ELEMENT))
        .saturating_add(steps.saturating_mul(BYTES_PER_STEP))
}

/// Refuse a model whose estimated memory exceeds the budget, before it is built.
pub fn check_memory(deck: &Deck) -> Result<()> {
    let Some((work, limit, how)) = BUDGET.get() else {
        return Ok(());
    };
    let size = deck.size();
    let need = estimate_memory(&size, *work);
    if need > *limit {
        let field = deck
            .members
            .iter()
            .max_by_key(|(_, m)| m.elements)
            .map(|(name, _)| format!("members.{name}.elements: "))
            .unwrap_or_default();
        bail!(
            "{}: {field}the model has {} elements and about {} unknowns; this run would need \
             about {} of memory, more than the limit of {} ({how}); use fewer elements",
            deck.file_name(),
            size.elements,
            size.unknowns(true),
            gigabytes(need),
            gigabytes(*limit)
        );
    }
    Ok(())
}

/// `--alpha`: a root angle of attack in degrees, positive nose-up.
pub fn check_alpha(alpha: Option<f64>) -> Result<()> {
    if let Some(a) = alpha {
        if !(a.is_finite() && a.abs() < 90.0) {
            bail!(
                "--alpha: the root angle of attack must be between -90 and 90 degrees, positive \
                 nose-up (got {})",
                num(a)
            );
        }
    }
    Ok(())
}

/// `--count`, `--modes`: at least 1, at most [`MAX_MODES`].
pub fn check_mode_count(flag: &str, n: usize) -> Result<()> {
    if n == 0 {
        bail!("{flag}: must be at least 1");
    }
    if n > MAX_MODES {
        bail!("{flag}: {n} modes is more than the limit of {MAX_MODES}");
    }
    Ok(())
}

/// `--speeds FROM:TO:STEP`: the speeds must be airspeeds (at least [`limits::MIN_AIRSPEED`],
/// at most [`limits::MAX_SPEED`]) and the grid at most [`MAX_SWEEP_POINTS`] points. Returns
/// (FROM, TO, STEP).
pub fn check_sweep(spec: &str) -> Result<(f64, f64, f64)> {
    let parts: Vec<&str> = spec.split(':').collect();
    let [from, to, step] = parts.as_slice() else {
        bail!("--speeds: expected FROM:TO:STEP in m/s, got `{spec}`");
    };
    let number = |s: &str, what: &str| -> Result<f64> {
        let v: f64 = s
            .trim()
            .parse()
            .with_context(|| format!("--speeds: {what} `{s}` is not a number"))?;
        if !v.is_finite() {
            bail!("--speeds: {what} must be finite (got {v})");
        }
        Ok(v)
    };
    let (from, to, step) = (
        number(from, "FROM")?,
        number(to, "TO")?,
        number(step, "STEP")?,
    );
    let (min, max) = (limits::MIN_AIRSPEED, limits::MAX_SPEED);
    if from < min {
        bail!(
            "--speeds: FROM must be at least {min} m/s (got {}); the airloads need a nonzero \
             airspeed, and the sweep resolves speeds to 0.01 m/s",
            num(from)
        );
    }
    if to > max {
        bail!("--speeds: TO must be at most {max:e} m/s (got {})", num(to));
    }
    if !(to > from && step > 0.0) {
        bail!(
            "--speeds: need FROM < TO and STEP > 0 (got {}:{}:{})",
            num(from),
            num(to),
            num(step)
        );
    }
    let points = (to - from) / step + 1.0;
    if points > MAX_SWEEP_POINTS as f64 {
        bail!(
            "--speeds: {spec} is {points:.0} speeds, more than the limit of \
             {MAX_SWEEP_POINTS}; each is a steady solve and an eigen solve, and every crossing \
             is refined to 0.01 m/s anyway: use a coarser STEP"
        );
    }
    Ok((from, to, step))
}

// ---------------------------------------------------------------------------------------------
// Printing results

/// Write `text` to stdout; an error (stdout closed by its reader, a full disk) is returned, not
/// a panic. [`is_broken_pipe`] tells the closed stdout.
pub fn emit(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| anyhow::Error::new(e).context("cannot write the results to stdout"))
}

/// Whether `e` is a write to a stdout that its reader closed (`flexwing ... | head -1`).
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Read the deck given on the command line, or the built-in deck `builtin` (its text and file
/// name), with the `--set` overrides.
pub fn read_deck(args: &DeckArgs, builtin: (&str, &str)) -> Result<Deck> {
    Ok(match &args.deck {
        Some(p) => deck::read_file(p, &args.overrides)?,
        None => deck::read_str(builtin.0, builtin.1, &args.overrides)?,
    })
}

/// The built-in wing, the default deck of the wing commands.
pub const BUILTIN_WING: (&str, &str) = (deck::PATIL_WING, deck::PATIL_WING_NAME);

/// Read the deck (or the built-in wing), apply the `--set` overrides and then the typed edits
/// of `edit` (e.g. the value of `--alpha`), and load it ([`load_deck`]).
pub fn load_with(
    args: &DeckArgs,
    aerodynamics: bool,
    edit: impl FnOnce(&mut Deck),
) -> Result<Loaded> {
    let mut deck = read_deck(args, BUILTIN_WING)?;
    edit(&mut deck);
    load_deck(deck, args, aerodynamics)
}

/// Check the memory the run would need, then build the model (checking the deck, once) and the
/// system of a supported structure ([`flexwing::jobs::load`]: a free-flying model is refused
/// with a pointer to the commands that trim it).
pub fn load_deck(deck: Deck, args: &DeckArgs, aerodynamics: bool) -> Result<Loaded> {
    check_memory(&deck)?;
    Ok(jobs::load(deck, aerodynamics, args.plain_element)?)
}

/// [`load_with`] without edits.
pub fn load(args: &DeckArgs, aerodynamics: bool) -> Result<Loaded> {
    load_with(args, aerodynamics, |_| {})
}

pub fn out_dir(given: &Option<PathBuf>, command: &str) -> Result<PathBuf> {
    let dir = given
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(command));
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))?;
    Ok(dir)
}

/// Node table: index, name, undeformed position, displacement, rotation parameters.
fn node_rows(l: &Loaded, x: &[f64]) -> Vec<Vec<f64>> {
    (0..l.system.n_nodes())
        .map(|j| {
            let p = l.system.node_positions()[j];
            let s = l.system.node_state(x, j);
            vec![
                j as f64, p[0], p[1], p[2], s.u[0], s.u[1], s.u[2], s.theta[0], s.theta[1],
                s.theta[2],
            ]
        })
        .collect()
}

/// Deformed and undeformed shape in the x1-x3 and x1-x2 planes.
fn shape_charts(l: &Loaded, x: &[f64], title: &str) -> Vec<Chart> {
    let und = l.system.node_positions();
    let def = l.system.deformed_nodes(x);
    let mut side = Chart::new(format!("{title}: side view"), "", "x3 [m]");
    let mut top = Chart::new("top view", "x1 [m]", "x2 [m]");
    for m in &l.model.members {
        let pick = |pts: &[nalgebra::Vector3<f64>], a: usize, b: usize| {
            m.nodes
                .iter()
                .map(|&j| (pts[j][a], pts[j][b]))
                .collect::<Vec<_>>()
        };
        side.series.push(Series::new(
            format!("{} undeformed", m.name),
            pick(und, 0, 2),
            Style::Dashed,
        ));
        side.series.push(Series::new(
            format!("{} deformed", m.name),
            pick(&def, 0, 2),
            Style::LinePoints,
        ));
        top.series.push(Series::new(
            format!("{} undeformed", m.name),
            pick(und, 0, 1),
            Style::Dashed,
        ));
        top.series.push(Series::new(
            format!("{} deformed", m.name),
            pick(&def, 0, 1),
            Style::LinePoints,
        ));
    }
    let named: Vec<usize> = l
        .model
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.name.is_some())
        .map(|(j, _)| j)
        .collect();
    side.series.push(Series::new(
        "key points",
        named.iter().map(|&j| (def[j][0], def[j][2])).collect(),
        Style::Points,
    ));
    vec![side, top]
}

pub fn run_static(args: &StaticArgs) -> Result<()> {
    let l = load(&args.deck, true)?;
    let run = jobs::static_analysis(&l)?;
    let sol = &run.solution;
    let dir = out_dir(&args.deck.out, "static")?;
    let header = [
        "node", "x1", "x2", "x3", "u1", "u2", "u3", "theta1", "theta2", "theta3",
    ];
    table::write_csv(&dir.join("nodes.csv"), &header, &node_rows(&l, &sol.x))?;
    let el_rows: Vec<Vec<f64>> = (0..l.system.n_elements())
        .map(|e| {
            let s = l.system.element_state(&sol.x, e);
            let mut r = vec![e as f64];
            r.extend(s.force.iter().chain(s.moment.iter()));
            r
        })
        .collect();
    table::write_csv(
        &dir.join("elements.csv"),
        &["element", "F1", "F2", "F3", "M1", "M2", "M3"],
        &el_rows,
    )?;
    plot::draw_stacked(
        &dir.join("shape.png"),
        &l.model.title,
        &shape_charts(&l, &sol.x, "static shape"),
    )?;
    if args.vtk {
        let vtk = VtkOutput::new(&dir, &l.model, &l.system)?;
        vtk.state("static.vtu", &sol.x, &[])?;
        vtk.collection("static", &[(0.0, "static.vtu".into())])?;
    }
    table::commit_outputs()?;
    let tips: Vec<(String, usize)> = l
        .model
        .nodes
        .iter()
        .enumerate()
        .filter_map(|(j, n)| n.name.clone().map(|nm| (nm, j)))
        .collect();
    if args.deck.json {
        let mut out = serde_json::to_value(&run.output)?;
        out["output_folder"] = json!(dir.display().to_string());
        emit(&format!("{}\n", serde_json::to_string_pretty(&out)?))?;
    } else {
        let mut text = format!("{} ({})\n", l.model.title, l.deck.file_name());
        text.push_str(&format!(
            "static equilibrium: converged in {} Newton iterations, scaled residual {:.2e}, {} unknowns\n",
            sol.iterations,
            sol.residual_norm,
            l.system.len()
        ));
        let rows: Vec<Vec<String>> = tips
            .iter()
            .map(|(nm, j)| {
                let u = l.system.node_state(&sol.x, *j).u;
                vec![
                    nm.clone(),
                    format!("{:.6}", u[0]),
                    format!("{:.6}", u[1]),
                    format!("{:.6}", u[2]),
                ]
            })
            .collect();
        text.push_str(&table::markdown_table(
            &["point", "u1 [m]", "u2 [m]", "u3 [m]"],
            &rows,
        ));
        text.push_str(&format!("wrote {}\n", dir.display()));
        emit(&text)?;
    }
    if let Some(i) = &sol.instability {
        bail!("{i}");
    }
    Ok(())
}

/// Mode-shape panels along the members: flatwise (u3), edgewise (u2) and twist (theta1) per mode.
fn mode_charts(l: &Loaded, ms: &[Mode]) -> Vec<Chart> {
    let mut charts = vec![
        Chart::new("flatwise displacement u3", "", "u3 (normalised)"),
        Chart::new("edgewise displacement u2", "", "u2 (normalised)"),
        Chart::new("twist theta1", "x1 [m]", "theta1 (normalised)"),
    ];
    for (k, m) in ms.iter().enumerate() {
        for mem in &l.model.members {
            let pts = |c: usize| {
                mem.nodes
                    .iter()
                    .map(|&j| (l.system.node_positions()[j][0], m.node_shapes[j][c]))
                    .collect::<Vec<_>>()
            };
            let label = format!("{} {:.2} rad/s {}", k + 1, m.frequency, m.kind.name());
            for (chart, c) in charts.iter_mut().zip([2, 1, 3]) {
                chart
                    .series
                    .push(Series::new(label.clone(), pts(c), Style::Line));
            }
        }
    }
    charts
}

pub fn run_modes(args: &ModesArgs) -> Result<()> {
    let l = load(&args.deck, args.aero)?;
    let run = jobs::modes_analysis(
        &l,
        jobs::ModesRequest {
            count: args.count,
            deformed: args.deformed,
        },
    )?;
    let (ms, state, n_unstable) = (&run.modes, run.output.about, run.output.unstable_roots);
    let dir = out_dir(&args.deck.out, "modes")?;
    write_modes(&dir, &l, ms)?;
    if args.vtk {
        write_mode_vtk(&dir, &l, &run.x, ms)?;
    }
    table::commit_outputs()?;
    if args.deck.json {
        let mut out = serde_json::to_value(&run.output)?;
        out["output_folder"] = json!(dir.display().to_string());
        emit(&format!("{}\n", serde_json::to_string_pretty(&out)?))?;
    } else {
        let mut text = format!(
            "{} ({}), modes about the {state}\n",
            l.model.title,
            l.deck.file_name()
        );
        let rows: Vec<Vec<String>> = ms
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let kind = modes::describe_participation(&m.participation);
                vec![
                    (k + 1).to_string(),
                    format!("{:.4}", m.frequency),
                    format!("{:.4}", m.frequency / (2.0 * std::f64::consts::PI)),
                    if k < n_unstable {
                        format!(
                            "UNSTABLE real root s = {:.4e} 1/s ({kind})",
                            m.eigenvalue.re
                        )
                    } else {
                        kind
                    },
                ]
            })
            .collect();
        if n_unstable > 0 {
            text.push_str(&format!(
                "{n_unstable} statically UNSTABLE root(s): the state is not a stable equilibrium \
                 (buckling or divergence)\n"
            ));
        }
        text.push_str(&table::markdown_table(
            &["mode", "omega [rad/s]", "f [Hz]", "kind"],
            &rows,
        ));
        text.push_str(&format!("wrote {}\n", dir.display()));
        emit(&text)?;
    }
    Ok(())
}

/// `--vtk`: every mode as an animation about the state `x` (`modeNN_PP.vtu`, `modeNN.pvd`).
fn write_mode_vtk(dir: &Path, l: &Loaded, x: &[f64], ms: &[Mode]) -> Result<()> {
    let vtk = VtkOutput::new(dir, &l.model, &l.system)?;
    let width = vtk_out::digits(ms.len()).max(2);
    for (k, m) in ms.iter().enumerate() {
        let field = [FieldValue::new("frequency_rad_s", &[m.frequency])];
        vtk.mode(
            &format!("mode{:0width$}", k + 1),
            x,
            &m.vector,
            m.eigenvalue,
            &field,
        )?;
    }
    Ok(())
}

fn write_modes(dir: &Path, l: &Loaded, ms: &[Mode]) -> Result<()> {
    let rows: Vec<Vec<String>> = ms
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let mut r = vec![
                (k + 1).to_string(),
                format!("{}", m.frequency),
                format!("{}", m.eigenvalue.re),
                m.kind.name().into(),
            ];
            r.extend(m.participation.iter().map(|p| format!("{p}")));
            r
        })
        .collect();
    table::write_csv_strings(
        &dir.join("modes.csv"),
        &[
            "mode",
            "omega_rad_s",
            "real_part_1_s",
            "kind",
            "flatwise",
            "edgewise",
            "torsion",
            "axial",
        ],
        &rows,
    )?;
    let mut shape_rows = Vec::new();
    for (k, m) in ms.iter().enumerate() {
        for (j, s) in m.node_shapes.iter().enumerate() {
            let p = l.system.node_positions()[j];
            let mut r = vec![(k + 1) as f64, j as f64, p[0], p[1], p[2]];
            r.extend_from_slice(s);
            shape_rows.push(r);
        }
    }
    table::write_csv(
        &dir.join("shapes.csv"),
        &[
            "mode", "node", "x1", "x2", "x3", "u1", "u2", "u3", "theta1", "theta2", "theta3",
        ],
        &shape_rows,
    )?;
    plot::draw_stacked(
        &dir.join("modes.png"),
        &format!("{}: mode shapes", l.model.title),
        &mode_charts(l, ms),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_in_binary_multiples() {
        assert_eq!(parse_size("4G").unwrap(), 4 << 30);
        assert_eq!(parse_size("512M").unwrap(), 512 << 20);
        assert_eq!(parse_size("1.5GiB").unwrap(), 3 << 29);
        assert_eq!(parse_size("1000").unwrap(), 1000);
        assert!(parse_size("12Q").is_err());
        assert!(parse_size("-1G").is_err());
        assert!(parse_size("nanG").is_err());
        assert!(parse_size("1e30T").is_err());
    }

    #[test]
    fn sweep_limits() {
        assert!(check_sweep("1:45:0.5").is_ok());
        assert!(check_sweep("0.01:10:0.001").is_ok()); // 9991 speeds
        let e = check_sweep("0.01:11:0.001").unwrap_err().to_string();
        assert!(e.contains("limit of 10000"), "{e}");
        assert!(check_sweep("0.009:1:0.1").is_err());
        assert!(check_sweep("1:1e7:1e3").is_err());
    }

    #[test]
    fn memory_estimate_grows_with_the_model_and_the_work() {
        let size = deck::ModelSize {
            elements: 1000,
            nodes: 1001,
            inflow_states: 6000,
        };
        // 1000 * 18 + 1001 * 6 + 6000 = 30006 unknowns.
        assert_eq!(size.unknowns(true), 30006);
        let s = estimate_memory(&size, Work::Static);
        assert_eq!(s, BASE_BYTES + 30006 * 4_000 + 1000 * 2_000);
        let e = estimate_memory(&size, Work::Eigen);
        assert_eq!(e, BASE_BYTES + 30006 * 16_000 + 1000 * 2_000);
        assert_eq!(
            estimate_memory(&size, Work::Simulate { steps: 1000 }),
            e + 8000
        );
    }
}
