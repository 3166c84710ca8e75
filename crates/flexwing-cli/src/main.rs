//! `flexwing`: command-line front end. Results go to stdout (or JSON with `--json`) and files in
//! an output folder; status and errors go to stderr.

mod aircraft_cmd;
mod boundary_cmd;
mod commands;
mod flutter_cmd;
mod lco_cmd;
mod paper_data;
mod pitch_cmd;
mod plot;
mod reproduce;
mod simulate_cmd;
mod study_cmd;
mod table;
#[cfg(test)]
mod test_support;
mod vtk_out;

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Args, Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "flexwing",
    version,
    about = "Nonlinear aeroelastic beam solver (Patil, Hodges & Cesnik 2001)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Nonlinear static equilibrium of a deck under its loads and gravity.
    Static(StaticArgs),
    /// Natural frequencies and mode shapes about the undeformed or the deformed state.
    Modes(ModesArgs),
    /// Aeroelastic stability against flight speed: V-g-f data, flutter and divergence speeds.
    Flutter(FlutterArgs),
    /// Flutter and divergence boundaries followed along a deck parameter (any number an
    /// override path reaches) by pseudo-arclength continuation of the direct boundary solve:
    /// onsets and offsets, the folds where they meet, the jumps of the lowest onset to another
    /// mode, and the lowest onset on a grid of the parameter.
    FlutterBoundary(BoundaryArgs),
    /// Time marching from the steady state, released along an aeroelastic mode (decay, growth, LCO).
    Simulate(SimulateArgs),
    /// Limit-cycle oscillations against flight speed by time marching: amplitude, frequency,
    /// period-to-period convergence, beside the linearised growth rate (optionally with ONERA
    /// dynamic stall).
    Lco(LcoArgs),
    /// One section of a lifting member in prescribed sinusoidal pitch (the dynamic-stall
    /// experiment): lift, drag and moment loops with the member's Peters airloads and its ONERA
    /// stall tables, if any.
    Pitch(PitchArgs),
    /// Trim the free-flying aircraft (default: the built-in Patil aircraft) at one speed or a
    /// range of speeds: angle of attack, elevator, thrust, deformation.
    Trim(TrimArgs),
    /// Trim, then the flight-dynamics roots of the free aircraft, each classified from its
    /// eigenvector (phugoid, short period, Dutch roll, roll, spiral, elastic, aero, neutral).
    FlightModes(FlightModesArgs),
    /// Run every study of the paper implemented so far and write tables and figures.
    Reproduce(ReproduceArgs),
    /// Parameter study: one analysis (static, modes, flutter, trim) at every point of a grid,
    /// a list or a Latin hypercube over deck numbers, in parallel, each finished point
    /// appended to DIR/journal.csv at once (a rerun resumes), then DIR/results.csv and
    /// DIR/results.parquet in point order (docs/study.md). `study merge DIR...` joins shards.
    Study(StudyArgs),
}

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub merge: Option<StudyAction>,
    /// The study file (TOML, docs/study.md).
    pub study: Option<PathBuf>,
    /// Run only slice I of N (1 <= I <= N): the points whose index is I-1 modulo N, e.g. one
    /// task of a Slurm job array (`--shard $SLURM_ARRAY_TASK_ID/8` with `--array=1-8`), each
    /// with its own --out; `flexwing study merge` joins them.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Output folder (default: out/study); running again with the same folder resumes.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads, one point each (default 0: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Print a machine-readable JSON summary on stdout (and no progress bar).
    #[arg(long)]
    pub json: bool,
}

#[derive(Subcommand, Debug)]
pub enum StudyAction {
    /// Join the output folders of the shards of one study into one results.csv and
    /// results.parquet, the same as a one-process run's.
    Merge(StudyMergeArgs),
}

#[derive(Args, Debug)]
pub struct StudyMergeArgs {
    /// The --out folders of the shards.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Output folder (default: out/study-merged).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print a machine-readable JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct TrimArgs {
    #[command(flatten)]
    pub deck: DeckArgs,
    /// Speeds FROM:TO:STEP [m/s] (default: the deck's flight speed).
    #[arg(long)]
    pub speeds: Option<String>,
}

#[derive(Args, Debug)]
pub struct FlightModesArgs {
    #[command(flatten)]
    pub deck: DeckArgs,
    /// Flight speed [m/s] (overrides flight.speed).
    #[arg(long)]
    pub speed: Option<f64>,
    /// Speeds FROM:TO:STEP [m/s]: a root locus over speed.
    #[arg(long)]
    pub speeds: Option<String>,
    /// Number of roots nearest the origin to compute and classify (40 reach past the inflow-lag
    /// clusters to the roll subsidence of the Patil aircraft).
    #[arg(long, default_value_t = 40)]
    pub count: usize,
    /// List the aerodynamic lag roots too.
    #[arg(long)]
    pub all: bool,
}

/// Options shared by the commands that read a deck.
#[derive(Args, Debug, Clone)]
pub struct DeckArgs {
    /// Input deck (TOML). Default: the built-in Patil HALE wing (models/patil-wing.toml).
    pub deck: Option<PathBuf>,
    /// Override a deck value, e.g. `--set wing.elements=32` (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub overrides: Vec<String>,
    /// Use the plain weakest-form element (no ΔL²/12 bending correction; see docs/theory-notes.md).
    #[arg(long)]
    pub plain_element: bool,
    /// Print a machine-readable JSON result on stdout instead of the text report.
    #[arg(long)]
    pub json: bool,
    /// Output folder for CSV files and plots (default: out/<command>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Memory budget of the run, e.g. `4G`, `512M` (default: the smaller of 8 GiB and the
    /// memory available); a model whose estimated need exceeds it is refused before it is built.
    #[arg(long, value_name = "SIZE")]
    pub max_memory: Option<String>,
}

#[derive(Args, Debug)]
pub struct StaticArgs {
    #[command(flatten)]
    pub deck: DeckArgs,
    /// Also write ParaView files (VTK XML): the beam as a ribbon of its chord, `.vtu` per
    /// state and a `.pvd` collection, with `reference.vtu` (undeformed); see docs/paraview.md.
    #[arg(long)]
    pub vtk: bool,
}

#[derive(Args, Debug)]
pub struct ModesArgs {
    #[command(flatten)]
    pub deck: DeckArgs,
    /// Linearise about the nonlinear static equilibrium under the deck's loads instead of the undeformed state.
    #[arg(long)]
    pub deformed: bool,
    /// Number of modes.
    #[arg(long, default_value_t = 8)]
    pub count: usize,
    /// Include the airloads at the deck's flight condition (aeroelastic modes); default: in vacuo.
    #[arg(long)]
    pub aero: bool,
    /// Also write ParaView files (VTK XML): each mode as an animation over one period
    /// (`modeNN_PP.vtu`, `modeNN.pvd`) of the beam as a ribbon of its chord, with
    /// `reference.vtu` (undeformed); see docs/paraview.md.
    #[arg(long)]
    pub vtk: bool,
}

#[derive(Args, Debug)]
pub struct FlutterArgs {
    #[command(flatten)]
    pub deck: DeckArgs,
    /// Root angle of attack [deg] (overrides flight.root_aoa_deg).
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<f64>,
    /// Speeds FROM:TO:STEP [m/s].
    #[arg(long, default_value = "1:45:0.5")]
    pub speeds: String,
    /// Linearise about the undeformed state (every nonlinear effect suppressed; paper Table 3).
    #[arg(long)]
    pub linear: bool,
    /// Number of structural modes to track.
    #[arg(long, default_value_t = 6)]
    pub modes: usize,
    /// Solve each crossing the sweep found directly (Newton on the steady state, the
    /// eigen-condition and the mode together, from the sweep's bracket): the boundary to
    /// round-off, with its Newton iterations and an independent residual check.
    #[arg(long)]
    pub direct: bool,
    /// Derivatives of every boundary speed and frequency with respect to deck parameters, by
    /// the adjoint of the direct solve (implies --direct): override paths, comma-separated,
    /// e.g. `wing.section.GJ,wing.section.mu,wing.aero.lift_slope,flight.density`.
    #[arg(long, value_delimiter = ',', value_name = "PATH")]
    pub sensitivities: Vec<String>,
    /// Also write ParaView files (VTK XML): the mode of each crossing, solved directly, as an
    /// animation over one period about the steady state there (`crossingNN_PP.vtu`,
    /// `crossingNN.pvd`, in the order of the crossing table), with `reference.vtu`; see
    /// docs/paraview.md.
    #[arg(long)]
    pub vtk: bool,
}

#[derive(Args, Debug)]
pub struct BoundaryArgs {
    #[command(flatten)]
    pub deck: DeckArgs,
    /// The parameter: an override path to a number of the deck, e.g. `flight.root_aoa_deg`,
    /// `wing.section.GJ`, `wing.aero.lift_slope`.
    #[arg(long, value_name = "PATH")]
    pub param: String,
    /// Its range FROM:TO.
    #[arg(long, allow_hyphen_values = true)]
    pub range: String,
    /// Speeds FROM:TO:STEP [m/s] of the seeding sweeps; FROM and TO are also the speed window
    /// of the curves.
    #[arg(long, default_value = "5:40:0.5")]
    pub speeds: String,
    /// Linearise about the undeformed state (the paper's linear analysis).
    #[arg(long)]
    pub linear: bool,
    /// Number of structural modes the seeding sweeps track.
    #[arg(long, default_value_t = 5)]
    pub modes: usize,
    /// Number of equally spaced parameter values (ends included) where every boundary is
    /// solved on the curves and the lowest onset reported.
    #[arg(long, default_value_t = 21)]
    pub samples: usize,
    /// Further seeding sweeps at this many equally spaced values inside the range (for an
    /// instability that is born and closes inside it, touching neither end nor a fold sweep).
    #[arg(long, default_value_t = 0)]
    pub interior_sweeps: usize,
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub deck: DeckArgs,
    /// Root angle of attack [deg] (overrides flight.root_aoa_deg).
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<f64>,
    /// Flight speed [m/s] (overrides flight.speed).
    #[arg(long)]
    pub speed: Option<f64>,
    /// Time step [s] (20-40 steps per period of the fastest mode of interest).
    #[arg(long, default_value_t = 0.005)]
    pub dt: f64,
    /// Number of time steps.
    #[arg(long, default_value_t = 400)]
    pub steps: usize,
    /// Aeroelastic mode about the steady state to release along (1 = lowest frequency).
    #[arg(long, default_value_t = 1)]
    pub mode: usize,
    /// Largest element-centre displacement of the initial perturbation [m].
    #[arg(long, default_value_t = 0.01)]
    pub amplitude: f64,
    /// Step formula: `alpha` (default: generalised-α with ρ∞ = 0.8, second order, damps the
    /// frequencies the step does not resolve; robust on deformed models with rigid EA),
    /// `alpha=R` (ρ∞ = R in [0, 1]; 1 is the midpoint rule), `bdf2` (second order, more
    /// damping of resolved modes), `midpoint` (theory §8: no numerical damping, can grow
    /// spuriously with rigid EA), or `theta=T` with T in [0.5, 1]. A march stops with an
    /// error if a free motion grows faster than its linearised roots allow (with a damping
    /// scheme only while it is below 1 % of the structure's length: beyond, nonlinear growth
    /// can be physical, e.g. subcritical flutter).
    #[arg(long, default_value = "alpha")]
    pub scheme: String,
    /// A discrete 1-cos gust: `W0,H` or `W0,H,T0` (peak velocity [m/s], upward along a3;
    /// gradient length [m], the gust is 2H long; the time its edge reaches the origin of frame a
    /// [s], default 0.1). The march then starts from the undisturbed steady state (or trim)
    /// instead of a release. Overrides the deck's `[gust]` table.
    #[arg(long, allow_hyphen_values = true)]
    pub gust: Option<String>,
    /// Continuous vertical turbulence (spectrum: --turbulence-spectrum): `SIGMA,L` or `SIGMA,L,SEED` (RMS
    /// velocity [m/s], scale length [m], e.g. 533 m at altitude per MIL-F-8785C; seed of the
    /// random phases, default 1: the same seed gives the same field). Like --gust, the march
    /// starts from the undisturbed steady state; both may be given.
    #[arg(long)]
    pub turbulence: Option<String>,
    /// Spectrum of --turbulence: `dryden` (default) or `von-karman` (MIL-F-8785C, a = 1.339).
    #[arg(long, value_enum, default_value_t = TurbulenceSpectrum::Dryden)]
    pub turbulence_spectrum: TurbulenceSpectrum,
    /// Length of the march [s] (default: --steps times --dt).
    #[arg(long)]
    pub time: Option<f64>,
    /// Adaptive steps: the local error allowed per step in each element displacement and
    /// rotation parameter (relative to max(1, |x|) in the scaled units of theory §3.8, e.g.
    /// 1e-6); --dt is the first step.
    /// Still young: right after a large release the steps can shrink until Newton fails (the
    /// history up to there is kept); a looser tolerance or a fixed --dt then.
    #[arg(long)]
    pub tol: Option<f64>,
    /// Write the march state at its end (time, state and step history) to this JSON file, to
    /// continue it later with --restart.
    #[arg(long)]
    pub save_state: Option<std::path::PathBuf>,
    /// Continue the march saved with --save-state (same deck and options) instead of releasing
    /// a mode; --time or --steps give the length of the continuation.
    #[arg(long)]
    pub restart: Option<std::path::PathBuf>,
    /// ONERA dynamic stall of the lift and the moment on every lifting member without a
    /// `[members.NAME.stall]` table, with the generic static curves (attached flow to 12° from
    /// zero lift, then the flat plate; docs/theory-notes.md) and the default laws.
    #[arg(long)]
    pub stall: bool,
    /// Elements to watch, e.g. `0,3,7` (numbered from 0 along the mesh, as in the JSON's
    /// `watched_element`): watched.csv gets each one's displacement change, twist change and
    /// bending moment M2 change at every step.
    #[arg(long, value_delimiter = ',')]
    pub watch: Vec<usize>,
    /// Write the deformed shape every K steps (frames/frame_NNNNNN.csv: node positions in frame
    /// a; frames/index.csv: frame number and time), for animation; at most 10 000 frames.
    #[arg(long, value_name = "K")]
    pub frames: Option<usize>,
    /// Also write ParaView files (VTK XML): the ribbon of the chord every --vtk-every steps
    /// (`simulate_NNNNNN.vtu`, `simulate.pvd` with the times), with `reference.vtu`
    /// (undeformed); see docs/paraview.md.
    #[arg(long)]
    pub vtk: bool,
    /// Steps between two --vtk frames (default 10); at most 10 000 frames.
    #[arg(long, value_name = "K", requires = "vtk")]
    pub vtk_every: Option<usize>,
    /// For a free-flying aircraft: the flight mode to release along (phugoid, short_period,
    /// dutch_roll, roll, spiral; default phugoid); the march starts from the trim.
    #[arg(long)]
    pub flight_mode: Option<String>,
}

#[derive(Args, Debug)]
pub struct LcoArgs {
    #[command(flatten)]
    pub deck: DeckArgs,
    /// Root angle of attack [deg] (overrides flight.root_aoa_deg).
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<f64>,
    /// Speeds FROM:TO:STEP [m/s], marched in increasing order (or decreasing with --down), or
    /// one speed U.
    #[arg(long, default_value = "31:35:0.5")]
    pub speeds: String,
    /// March the speeds from TO down to FROM: starting each from the previous cycle, this follows
    /// a subcritical limit cycle below the flutter speed, to where it disappears.
    #[arg(long)]
    pub down: bool,
    /// Release every speed along its least-stable mode instead of starting from the previous
    /// speed's motion (its settled cycle, or the motion still going at its end).
    #[arg(long)]
    pub no_continue: bool,
    /// Time step [s] (20-40 steps per period of the cycle; the Patil wing's is about 0.28 s).
    #[arg(long, default_value_t = 0.005)]
    pub dt: f64,
    /// Longest march per speed [s]; a motion that has neither settled nor decayed by then is
    /// reported as not settled, with its growth rate.
    #[arg(long, default_value_t = 60.0)]
    pub max_time: f64,
    /// Period-to-period tolerance: a cycle is settled when 5 successive cycles each change their
    /// amplitude and period by less than this (relative).
    #[arg(long, default_value_t = 1e-3)]
    pub tol: f64,
    /// Amplitude of the release along the least-stable mode [m] (largest element-centre
    /// displacement).
    #[arg(long, default_value_t = 0.01)]
    pub amplitude: f64,
    /// ONERA dynamic stall of the lift and the moment on every lifting member without a
    /// `[members.NAME.stall]` table, with the generic static curves (attached flow to 12° from
    /// zero lift, then the flat plate; docs/theory-notes.md) and the default laws.
    #[arg(long)]
    pub stall: bool,
    /// Step formula (as for `simulate`): alpha (default), alpha=R, bdf2, midpoint, theta=T.
    #[arg(long, default_value = "alpha")]
    pub scheme: String,
}

#[derive(Args, Debug)]
pub struct PitchArgs {
    #[command(flatten)]
    pub deck: DeckArgs,
    /// The lifting member whose section pitches (default: the first lifting member).
    #[arg(long)]
    pub member: Option<String>,
    /// Mean angle of attack α_m [deg].
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    pub mean: f64,
    /// Amplitude of the pitch [deg]: α = α_m + A sin ωt, about the section's reference axis.
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    pub amplitude: f64,
    /// Reduced frequency k = ωb/U (b the semichord).
    #[arg(long, default_value_t = 0.1)]
    pub k: f64,
    /// Free-stream speed U [m/s] (default: the deck's flight speed).
    #[arg(long)]
    pub speed: Option<f64>,
    /// Cycles to march; the last is reported, with its change from the one before.
    #[arg(long, default_value_t = 6)]
    pub cycles: usize,
    /// Runge-Kutta steps per cycle (default: a reduced step of 0.03, at least 360).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Give the member the generic stall curves of lift and moment if it has no
    /// `[members.NAME.stall]` table (as `simulate --stall`).
    #[arg(long)]
    pub stall: bool,
}

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Run one study only: `wing` (Tables 2-3, Figs. 2-9, the cantilever wing), `dynamics`
    /// (limit cycles and a gust response of the wing, by time marching) or `aircraft` (Table 4,
    /// Figs. 10-14, the complete aircraft). Default: all three. `pazy`: the Pazy wing of the
    /// AePW3 working group against its experiments and UM/NAST (docs/pazy.md); run only when
    /// asked for (about a minute).
    #[arg(long, value_parser = ["wing", "dynamics", "aircraft", "pazy"])]
    pub study: Option<String>,
    /// Output folder (default: out/reproduce).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print a machine-readable JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Exit code of a run whose stdout was closed by its reader (as a shell reports SIGPIPE).
const EXIT_BROKEN_PIPE: u8 = 141;

/// Set by the panic hook when a `println!` found stdout closed (broken pipe).
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);
/// Set by the panic hook when a `println!` could not write stdout for another reason (full disk).
static STDOUT_FAILED: AtomicBool = AtomicBool::new(false);

/// A panic of `println!`/`eprintln!` (stdout closed by `| head`, a full disk) is not a bug of
/// the run: note it quietly, so that `main` can finish the run's files and exit cleanly. Every
/// other panic is reported as usual.
fn install_panic_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") {
            if message.contains("Broken pipe") || message.contains("os error 32") {
                STDOUT_CLOSED.store(true, Ordering::SeqCst);
            } else {
                STDOUT_FAILED.store(true, Ordering::SeqCst);
            }
            return;
        }
        if message.starts_with("failed printing to stderr") {
            return;
        }
        default(info);
    }));
}

/// The output folder of a command, and its name for the lock file.
fn output_folder(cli: &Command) -> (PathBuf, &'static str) {
    let (given, name) = match cli {
        Command::Static(a) => (&a.deck.out, "static"),
        Command::Modes(a) => (&a.deck.out, "modes"),
        Command::Flutter(a) => (&a.deck.out, "flutter"),
        Command::FlutterBoundary(a) => (&a.deck.out, "flutter-boundary"),
        Command::Simulate(a) => (&a.deck.out, "simulate"),
        Command::Lco(a) => (&a.deck.out, "lco"),
        Command::Pitch(a) => (&a.deck.out, "pitch"),
        Command::Trim(a) => (&a.deck.out, "trim"),
        Command::FlightModes(a) => (&a.deck.out, "flight-modes"),
        Command::Reproduce(a) => (&a.out, "reproduce"),
        Command::Study(a) => return (study_cmd::out_folder(a), "study"),
    };
    (
        given
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(name)),
        name,
    )
}

/// Checks of the command line that need no deck, before any work.
fn check_arguments(cli: &Command) -> anyhow::Result<()> {
    let (dir, _) = output_folder(cli);
    if dir.to_str().is_none() {
        anyhow::bail!(
            "--out: the folder name {} is not valid UTF-8; flexwing names the output folder in \
             its text and JSON results, so it needs a UTF-8 name",
            dir.display()
        );
    }
    let deck_args = match cli {
        Command::Static(a) => Some((&a.deck, commands::Work::Static)),
        Command::Modes(a) => Some((&a.deck, commands::Work::Eigen)),
        Command::Flutter(a) => Some((&a.deck, commands::Work::Eigen)),
        Command::FlutterBoundary(a) => Some((&a.deck, commands::Work::Eigen)),
        Command::Simulate(a) => Some((&a.deck, commands::Work::Simulate { steps: a.steps })),
        Command::Lco(a) => Some((&a.deck, commands::Work::Simulate { steps: 0 })),
        Command::Pitch(a) => Some((&a.deck, commands::Work::Static)),
        Command::Trim(a) => Some((&a.deck, commands::Work::Static)),
        Command::FlightModes(a) => Some((&a.deck, commands::Work::Eigen)),
        Command::Reproduce(_) | Command::Study(_) => None,
    };
    if let Some((d, work)) = deck_args {
        commands::set_budget(work, d.max_memory.as_deref())?;
    }
    match cli {
        Command::Flutter(a) => {
            commands::check_alpha(a.alpha)?;
            commands::check_sweep(&a.speeds)?;
            commands::check_mode_count("--modes", a.modes)?;
        }
        Command::Simulate(a) => {
            commands::check_alpha(a.alpha)?;
            simulate_cmd::check_arguments(a)?;
        }
        Command::Lco(a) => {
            commands::check_alpha(a.alpha)?;
            lco_cmd::check_arguments(a)?;
        }
        Command::Pitch(a) => pitch_cmd::check_arguments(a)?,
        Command::Study(a) => study_cmd::check_arguments(a)?,
        Command::FlutterBoundary(a) => boundary_cmd::check_arguments(a)?,
        Command::Modes(a) => commands::check_mode_count("--count", a.count)?,
        Command::Trim(a) => {
            if let Some(s) = &a.speeds {
                commands::check_sweep(s)?;
            }
        }
        Command::FlightModes(a) => {
            commands::check_mode_count("--count", a.count)?;
            if let Some(s) = &a.speeds {
                commands::check_sweep(s)?;
            }
            if let Some(u) = a.speed {
                if !(u.is_finite() && u > 0.0) {
                    anyhow::bail!("--speed must be a positive number of m/s, not {u}");
                }
            }
        }
        _ => {}
    }
    Ok(())
}

fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Static(a) => commands::run_static(&a),
        Command::Modes(a) => commands::run_modes(&a),
        Command::Trim(a) => aircraft_cmd::run_trim(&a),
        Command::FlightModes(a) => aircraft_cmd::run_flight_modes(&a),
        Command::Flutter(a) => flutter_cmd::run(&a),
        Command::FlutterBoundary(a) => boundary_cmd::run(&a),
        Command::Simulate(a) => simulate_cmd::run(&a),
        Command::Lco(a) => lco_cmd::run(&a),
        Command::Pitch(a) => pitch_cmd::run(&a),
        Command::Reproduce(a) => reproduce::run(&a),
        Command::Study(a) => study_cmd::run(&a),
    }
}

/// Print an error on stderr; a failing stderr is ignored (nothing else can be said).
fn report_error(e: &anyhow::Error) {
    let _ = writeln!(std::io::stderr(), "error: {e:#}");
}

fn main() -> ExitCode {
    install_panic_hook();
    // The library passes `Par::Seq` to its sparse kernels and parallelises sweeps with rayon;
    // faer's dense routines (the small eigenproblems inside Krylov-Schur, QR, products) take
    // the process-wide setting, whose default spins rayon workers beside the main thread: 12 %
    // of the CPU samples of a 64-element `simulate` were in `sched_yield`.
    faer::set_global_parallelism(faer::Par::Seq);
    let cli = Cli::parse();
    if let Err(e) = check_arguments(&cli.command) {
        report_error(&e);
        return ExitCode::from(1);
    }
    let (dir, name) = output_folder(&cli.command);
    let command_line: Vec<String> = std::env::args().map(|a| a.replace('\n', " ")).collect();
    let session = match table::OutputSession::begin(&dir, &command_line.join(" ")) {
        Ok(s) => s,
        Err(e) => {
            report_error(&e.context(format!("flexwing {name}")));
            return ExitCode::from(1);
        }
    };
    // `flutter` writes its whole set of files in one go after the sweep; an error after that is
    // the verdict "the stability answer is unknown" on a complete result, which is kept.
    let keeps_files_on_error = matches!(cli.command, Command::Flutter(_));
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(cli.command)));
    let closed = STDOUT_CLOSED.load(Ordering::SeqCst)
        || matches!(&outcome, Ok(Err(e)) if commands::is_broken_pipe(e));
    let result = match outcome {
        // A command commits its files itself before it prints; this commits what a command
        // that does not (or that wrote its files and then failed on purpose) left staged.
        Ok(Ok(())) => table::commit_outputs(),
        Ok(Err(e)) if closed => table::commit_outputs().and(Err(e)),
        Ok(Err(e)) if keeps_files_on_error && table::writes_succeeded() => {
            table::commit_outputs().and(Err(e))
        }
        // Otherwise a failed run leaves the old files: what it staged is discarded with the
        // session (a command whose partial result is complete, like a time history up to a
        // failed step, commits it itself before it fails).
        Ok(Err(e)) => Err(e),
        // stdout failed inside a `println!`: the files are complete, the printing is not.
        Err(_) if closed || STDOUT_FAILED.load(Ordering::SeqCst) => {
            table::commit_outputs().and(Err(anyhow::anyhow!("cannot write the results to stdout")))
        }
        // A bug: the staged files are discarded with the session.
        Err(_) => {
            drop(session);
            return ExitCode::from(101);
        }
    };
    drop(session);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(_) if closed => ExitCode::from(EXIT_BROKEN_PIPE),
        Err(e) => {
            report_error(&e);
            ExitCode::from(1)
        }
    }
}

/// The spectrum of `simulate --turbulence`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TurbulenceSpectrum {
    /// Dryden (MIL-F-8785C).
    Dryden,
    /// Von Kármán (MIL-F-8785C, a = 1.339).
    VonKarman,
}
