//! The analyses as every front end runs them: from a deck to a result and its report.
//!
//! The CLI (`flexwing static|modes|flutter`) and the Python package call these functions and
//! nothing else, so that the system options, the parameters read from the deck and the refusals
//! are decided once, and the CLI's `--json` and Python's `to_dict()` are one schema: the
//! serialisation of the `*Output` types here (the CLI adds only `output_folder`).

use serde::Serialize;

mod simulate;
pub use simulate::{
    parse_scheme, prepare_simulation, HistoryRow, Observer, ReleaseReport, SimulateOutput,
    SimulateRequest, SimulateRun, Simulation, StepFailure, HISTORY_COLUMNS, MAX_STEPS,
    WATCHED_COLUMNS,
};

use crate::aircraft::rigid;
use crate::analysis::flight::{FlightMode, FreeFlight, TrimFailure, TrimPoint, TrimSweep};
use crate::deck::{self, Deck, DeckError, SectionSummary};
use crate::error::SolveError;
use crate::flutter::{self, StabilityParams, StabilityResult};
use crate::flutter_point::{self, BoundaryPoint, BoundarySensitivity, BoundarySolver, PointParams};
use crate::model::Model;
use crate::modes::{self, Mode};
use crate::report::{ModeReport, StabilityReport, StaticReport};
use crate::static_solve::SteadyParams;
use crate::static_solve::{self, SteadySolution};
use crate::system::{System, SystemOptions};

/// Why an analysis gave no result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JobError {
    /// The deck is wrong: which file, which field, what is wrong.
    #[error(transparent)]
    Deck(#[from] DeckError),
    /// The analysis does not apply to this model or request (e.g. a free-flying model in a
    /// cantilever analysis, more modes than the model has).
    #[error("{0}")]
    Refused(String),
    /// A value of the request is invalid: which one (the name of the request field, which is
    /// also the command-line option and the Python keyword) and why.
    #[error("{field}: {message}")]
    Invalid {
        /// The request field.
        field: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// A solver failed: what was being done, and the solver's error.
    #[error("{what}: {source}")]
    Solve {
        /// What was being computed, with the deck's name.
        what: String,
        /// The solver's error.
        source: SolveError,
    },
}

impl JobError {
    fn solve(what: impl Into<String>) -> impl FnOnce(SolveError) -> Self {
        let what = what.into();
        move |source| Self::Solve { what, source }
    }
}

/// A checked deck with its model and assembled system.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The deck as read (after overrides and edits).
    pub deck: Deck,
    /// The model meshed from it.
    pub model: Model,
    /// The system: layout, components and operating point.
    pub system: System,
    /// The options it was assembled with.
    pub options: SystemOptions,
}

/// Check `deck`, mesh its model and assemble the system of a supported structure (a clamped
/// one: a free-flying model's steady state is a trim, [`crate::trim`]), with or without the
/// airloads; `plain_element` switches off the bending correction of `[solver]`.
pub fn load(deck: Deck, aerodynamics: bool, plain_element: bool) -> Result<Loaded, JobError> {
    let model = deck.to_model()?;
    if model.is_free_flying() {
        return Err(JobError::Refused(format!(
            "{}: the model flies free (no clamped support, a [trim] table): its steady state is \
             a trim. Use `flexwing trim` or `flexwing flight-modes`, or clamp it for a wing \
             analysis (e.g. --set supports.root=clamped --set trim.enabled=false)",
            deck.file_name()
        )));
    }
    let mut options = deck.system_options(aerodynamics);
    options.bending_correction &= !plain_element;
    let system = System::with_options(&model, &options).map_err(|e| JobError::Solve {
        what: format!("{}: cannot assemble the model", deck.file_name()),
        source: SolveError::Model(e),
    })?;
    Ok(Loaded {
        deck,
        model,
        system,
        options,
    })
}

/// The nonlinear steady state of a loaded deck under its loads, gravity and flight condition,
/// with the deck's `[solver]` settings.
pub fn steady_state(l: &Loaded) -> Result<SteadySolution, JobError> {
    static_solve::solve(&l.system, &l.deck.steady_params(), None).map_err(JobError::solve(format!(
        "{}: static solution failed",
        l.deck.file_name()
    )))
}

// ---------------------------------------------------------------------------------------------
// static

/// `static` as a user reads it: the deck's name, the [`StaticReport`] and the sections.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticOutput {
    /// The deck's file name.
    pub deck: String,
    /// The steady state.
    #[serde(flatten)]
    pub report: StaticReport,
    /// Each member's section as the solver uses it (after the deck's conversions).
    pub sections: Vec<SectionSummary>,
}

/// The result of [`static_analysis`]: the solution (state vector and all) and its report.
#[derive(Debug, Clone)]
pub struct StaticRun {
    /// The converged steady state.
    pub solution: SteadySolution,
    /// What a user reads.
    pub output: StaticOutput,
}

/// The nonlinear static equilibrium of a loaded deck ([`load`] with or without airloads).
///
/// A statically unstable equilibrium is a result, with `output.report.instability` set: the
/// caller decides whether that is an error (the CLI exits non-zero).
pub fn static_analysis(l: &Loaded) -> Result<StaticRun, JobError> {
    let solution = steady_state(l)?;
    let output = StaticOutput {
        deck: l.deck.file_name().to_owned(),
        report: StaticReport::new(&l.model, &l.system, &solution),
        sections: l.deck.section_summaries()?,
    };
    Ok(StaticRun { solution, output })
}

// ---------------------------------------------------------------------------------------------
// modes

/// What [`modes_analysis`] computes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModesRequest {
    /// Number of oscillatory modes, lowest first.
    pub count: usize,
    /// Linearise about the nonlinear static equilibrium instead of the undeformed state.
    pub deformed: bool,
}

/// `modes` as a user reads it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModesOutput {
    /// The deck's file name.
    pub deck: String,
    /// "undeformed state" or "deformed static equilibrium".
    pub about: &'static str,
    /// Unknowns of the system.
    pub unknowns: usize,
    /// How many of `modes` (the first ones) are statically unstable real roots.
    pub unstable_roots: usize,
    /// The unstable real roots first, then the oscillatory modes by frequency.
    pub modes: Vec<ModeReport>,
}

/// The result of [`modes_analysis`].
#[derive(Debug, Clone)]
pub struct ModesRun {
    /// The state the system was linearised about.
    pub x: Vec<f64>,
    /// The unstable real roots first, then the oscillatory modes by frequency.
    pub modes: Vec<Mode>,
    /// What a user reads.
    pub output: ModesOutput,
}

/// Natural (in vacuo) or aeroelastic (a system loaded with airloads) modes of a loaded deck.
///
/// Statically unstable real roots (s > 0) are not oscillatory modes; they are listed first and
/// never dropped.
pub fn modes_analysis(l: &Loaded, request: ModesRequest) -> Result<ModesRun, JobError> {
    if l.options.aerodynamics {
        l.deck.require_airspeed()?;
    }
    let count = request.count;
    if count == 0 {
        return Err(JobError::Refused("modes: ask for at least 1 mode".into()));
    }
    if 2 * count > l.system.len() {
        return Err(JobError::Refused(format!(
            "--count {count}: the model has only {} unknowns, so at most {} modes",
            l.system.len(),
            l.system.len() / 2
        )));
    }
    let (x, about) = if request.deformed {
        (steady_state(l)?.x, "deformed static equilibrium")
    } else {
        (l.system.initial_state(), "undeformed state")
    };
    let ms = modes::modes(&l.system, &x, count).map_err(JobError::solve(format!(
        "modal solution failed (--count {count} modes of a mesh of {} elements{})",
        l.system.n_elements(),
        if l.system.n_elements() < count {
            "; a coarse mesh has few modes: ask for fewer with --count or refine the mesh, \
             e.g. --set MEMBER.elements=8"
        } else {
            ""
        }
    )))?;
    let unstable = modes::unstable_real_roots_at(&l.system, l.system.operating_point(), &x)
        .map_err(JobError::solve("the search for unstable real roots failed"))?;
    let unstable_roots = unstable.len();
    let modes: Vec<Mode> = unstable.into_iter().chain(ms).collect();
    let output = ModesOutput {
        deck: l.deck.file_name().to_owned(),
        about,
        unknowns: l.system.len(),
        unstable_roots,
        modes: ModeReport::list(&modes),
    };
    Ok(ModesRun { x, modes, output })
}

// ---------------------------------------------------------------------------------------------
// flutter

/// What [`flutter_analysis`] computes.
#[derive(Debug, Clone, PartialEq)]
pub struct FlutterRequest {
    /// Flight speeds of the sweep [m/s], increasing.
    pub speeds: Vec<f64>,
    /// Structural modes to track (the lowest in vacuo).
    pub modes: usize,
    /// Linearise about the undeformed state (the paper's linear analysis).
    pub linear: bool,
    /// Root angle of attack [deg] in place of the deck's `flight.root_aoa_deg`.
    pub root_aoa_deg: Option<f64>,
    /// The plain element (no bending correction).
    pub plain_element: bool,
}

impl Default for FlutterRequest {
    fn default() -> Self {
        Self {
            speeds: Vec::new(),
            modes: StabilityParams::default().modes,
            linear: false,
            root_aoa_deg: None,
            plain_element: false,
        }
    }
}

/// The result of [`flutter_analysis`].
#[derive(Debug, Clone)]
pub struct FlutterRun {
    /// The deck with the request's edits, checked.
    pub loaded: Loaded,
    /// The sweep: tracked roots at every speed, crossings, failures.
    pub result: StabilityResult,
    /// What a user reads.
    pub output: StabilityReport,
}

/// The speeds `from, from + step, ...` up to `to` (within 1e-9 of a step), checked:
/// `from < to`, `step > 0`, all finite.
pub fn speed_grid(from: f64, to: f64, step: f64) -> Result<Vec<f64>, JobError> {
    if !(from.is_finite() && to.is_finite() && step.is_finite() && to > from && step > 0.0) {
        return Err(JobError::Refused(format!(
            "speeds: need finite FROM < TO and STEP > 0 (got {from}:{to}:{step})"
        )));
    }
    Ok(flutter::speed_grid(from, to, step))
}

/// A stability sweep over flight speed with flutter and divergence detection, calling
/// `progress(done, total)` after every speed.
pub fn flutter_analysis(
    mut deck: Deck,
    request: &FlutterRequest,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<FlutterRun, JobError> {
    if let Some(a) = request.root_aoa_deg {
        deck.set_root_aoa_deg(a);
    }
    let loaded = load(deck, true, request.plain_element)?;
    let params = StabilityParams {
        speeds: request.speeds.clone(),
        modes: request.modes,
        linear: request.linear,
        steady: loaded.deck.steady_params(),
        ..Default::default()
    };
    let result = flutter::sweep_with_progress(&loaded.model, &loaded.options, &params, progress)
        .map_err(JobError::solve("stability sweep failed"))?;
    let output = StabilityReport::from(&result);
    Ok(FlutterRun {
        loaded,
        result,
        output,
    })
}

// ---------------------------------------------------------------------------------------------
// the free-flying aircraft: trim and flight modes

/// A checked free-flying deck with its model and both systems (trim, dynamics).
#[derive(Debug, Clone)]
pub struct LoadedAircraft {
    /// The deck as read.
    pub deck: Deck,
    /// The model meshed from it.
    pub model: Model,
    /// The trim system and the free-free system of the dynamics.
    pub flight: FreeFlight,
}

/// Check `deck`, mesh its model, check that it flies free (a `[trim]` table) and assemble both
/// systems; `plain_element` switches off the bending correction.
pub fn load_aircraft(deck: Deck, plain_element: bool) -> Result<LoadedAircraft, JobError> {
    let model = deck.to_model()?;
    if model.trim.is_none() {
        return Err(JobError::Refused(format!(
            "{}: the model has no [trim]: trim and flight modes need a free-flying aircraft \
             (no clamped support, a [trim] table naming the reference point and three controls)",
            deck.file_name()
        )));
    }
    let mut options = deck.system_options(true);
    options.bending_correction &= !plain_element;
    let flight = FreeFlight::new(&model, &options).map_err(|e| JobError::Solve {
        what: format!("{}: cannot assemble the aircraft", deck.file_name()),
        source: SolveError::Model(e),
    })?;
    Ok(LoadedAircraft {
        deck,
        model,
        flight,
    })
}

/// `trim` as a user reads it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrimOutput {
    /// The deck's file name.
    pub deck: String,
    /// Every speed that trimmed.
    pub points: Vec<TrimPoint>,
    /// Every speed that did not, with the reason.
    pub failures: Vec<TrimFailure>,
}

/// The result of [`trim_analysis`].
#[derive(Debug, Clone)]
pub struct TrimRun {
    /// The sweep, with the trimmed states.
    pub sweep: TrimSweep,
    /// What a user reads.
    pub output: TrimOutput,
}

/// Trim the aircraft at each of `speeds` (the deck's flight speed if `None`), each speed
/// continued from the last; a speed that fails is recorded and the sweep goes on.
pub fn trim_analysis(a: &LoadedAircraft, speeds: Option<&[f64]>) -> TrimRun {
    let base = a.flight.trim_system.operating_point().clone();
    let speeds = speeds.map_or_else(|| vec![base.flight.speed()], <[f64]>::to_vec);
    let sweep = a
        .flight
        .sweep(&a.model, &base, &speeds, &a.deck.steady_params());
    let output = TrimOutput {
        deck: a.deck.file_name().to_owned(),
        points: sweep.points.clone(),
        failures: sweep.failures.clone(),
    };
    TrimRun { sweep, output }
}

/// A flight-dynamics root as a user reads it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightModeReport {
    /// phugoid, short_period, dutch_roll, roll, spiral, elastic, aero or neutral.
    pub name: &'static str,
    /// |s| [rad/s].
    pub frequency_rad_s: f64,
    /// −Re(s)/|s|.
    pub damping_ratio: f64,
    /// s [1/s].
    pub eigenvalue: ComplexReport,
    /// What the eigenvector shows.
    pub description: String,
    /// Share of the rigid-body states in the eigenvector.
    pub rigid_fraction: f64,
}

/// A complex number as `{re, im}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ComplexReport {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl From<&FlightMode> for FlightModeReport {
    fn from(m: &FlightMode) -> Self {
        Self {
            name: m.name.name(),
            frequency_rad_s: m.frequency_rad_s,
            damping_ratio: m.damping_ratio,
            eigenvalue: ComplexReport {
                re: m.eigenvalue.re,
                im: m.eigenvalue.im,
            },
            description: m.description.clone(),
            rigid_fraction: m.rigid_fraction,
        }
    }
}

/// Frequency and damping of a rigid-aircraft root pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairReport {
    /// Natural frequency [rad/s].
    pub frequency_rad_s: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
}

/// Phugoid and short period of a rigid-aircraft model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LongitudinalReport {
    /// The phugoid.
    pub phugoid: PairReport,
    /// The short period.
    pub short_period: PairReport,
}

/// The strip-theory trim of the rigid aircraft.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RigidTrimReport {
    /// Angle of attack [deg].
    pub alpha_deg: f64,
    /// Elevator [deg].
    pub elevator_deg: f64,
    /// Thrust [N].
    pub thrust_n: f64,
}

/// The classical check of an aircraft (theory §10.2): the rigid aircraft's quasi-steady trim,
/// its stability derivatives and 4x4 longitudinal model, and the rigid-body model with the same
/// section loads and the apparent mass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RigidAircraftReport {
    /// The strip-theory trim.
    pub trim: RigidTrimReport,
    /// The longitudinal stability derivatives.
    pub derivatives: rigid::Derivatives,
    /// The classical 4x4 longitudinal model.
    pub four_by_four: LongitudinalReport,
    /// The rigid body with the same loads as the beam model.
    pub same_loads_rigid_body: LongitudinalReport,
}

/// [`RigidAircraftReport`] at `speed`, if the model has controls named "elevator" and "thrust".
pub fn rigid_reference(model: &Model, speed: f64) -> Option<RigidAircraftReport> {
    let mut flight = rigid::SteadyFlight::from_model(model);
    flight.speed = speed;
    let check = rigid::classical_check(model, &flight, "elevator", "thrust").ok()?;
    let (strip, lon, con) = (&check.strip_trim, &check.longitudinal, &check.consistent);
    let pair = |w: f64, z: f64| PairReport {
        frequency_rad_s: w,
        damping_ratio: z,
    };
    let longitudinal = |p: &rigid::ModePair, s: &rigid::ModePair| LongitudinalReport {
        phugoid: pair(p.omega_n, p.zeta),
        short_period: pair(s.omega_n, s.zeta),
    };
    Some(RigidAircraftReport {
        trim: RigidTrimReport {
            alpha_deg: strip.alpha.to_degrees(),
            elevator_deg: strip.elevator.to_degrees(),
            thrust_n: strip.thrust,
        },
        derivatives: lon.derivatives,
        four_by_four: longitudinal(&lon.phugoid, &lon.short_period),
        same_loads_rigid_body: longitudinal(&con.phugoid, &con.short_period),
    })
}

/// The flight modes about one trim.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightModesPoint {
    /// The trim.
    pub trim: TrimPoint,
    /// Its roots, classified.
    pub modes: Vec<FlightModeReport>,
    /// The rigid-aircraft reference at the same speed, if it applies.
    pub rigid_aircraft: Option<RigidAircraftReport>,
}

/// A speed that did not trim, or whose roots failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedFailure {
    /// Flight speed [m/s].
    pub speed_m_s: f64,
    /// Why.
    pub error: String,
}

/// `flight-modes` as a user reads it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum FlightModesOutput {
    /// One speed (the deck's, or the one asked for): the point's fields at the top level.
    One {
        /// The trim, its roots and the rigid reference.
        #[serde(flatten)]
        point: Box<FlightModesPoint>,
        /// The deck's file name.
        deck: String,
        /// The speed, if it failed, with the reason.
        failures: Vec<SpeedFailure>,
    },
    /// A range of speeds (or one speed that failed).
    Many {
        /// The deck's file name.
        deck: String,
        /// One entry per speed analysed.
        points: Vec<FlightModesPoint>,
        /// Speeds that failed, with the reason.
        failures: Vec<SpeedFailure>,
    },
}

impl FlightModesOutput {
    /// The speeds that failed.
    pub fn failures(&self) -> &[SpeedFailure] {
        match self {
            Self::One { failures, .. } | Self::Many { failures, .. } => failures,
        }
    }
}

/// The result of [`flight_modes_analysis`].
#[derive(Debug, Clone)]
pub struct FlightModesRun {
    /// Each analysed trim with its roots (eigenvectors kept).
    pub points: Vec<(TrimPoint, Vec<FlightMode>)>,
    /// What a user reads.
    pub output: FlightModesOutput,
}

/// Trim at each of `speeds` (default: the deck's flight speed), then the `count` roots nearest
/// the origin of the free aircraft about each trim, classified from their eigenvectors. With
/// `single` (one speed asked for, not a range) and a successful trim, the output is
/// [`FlightModesOutput::One`].
pub fn flight_modes_analysis(
    a: &LoadedAircraft,
    speeds: Option<&[f64]>,
    count: usize,
    single: bool,
) -> FlightModesRun {
    let trims = trim_analysis(a, speeds);
    let mut failures: Vec<SpeedFailure> = trims
        .sweep
        .failures
        .iter()
        .map(|f| SpeedFailure {
            speed_m_s: f.speed_m_s,
            error: f.error.clone(),
        })
        .collect();
    let mut points = Vec::new();
    for (p, t) in trims.sweep.points.iter().zip(&trims.sweep.states) {
        match a.flight.flight_modes(t, count) {
            Ok(ms) => points.push((p.clone(), ms)),
            Err(e) => failures.push(SpeedFailure {
                speed_m_s: p.speed_m_s,
                error: e.to_string(),
            }),
        }
    }
    let mut reports: Vec<FlightModesPoint> = points
        .iter()
        .map(|(p, ms)| FlightModesPoint {
            trim: p.clone(),
            modes: ms.iter().map(Into::into).collect(),
            rigid_aircraft: rigid_reference(&a.model, p.speed_m_s),
        })
        .collect();
    let deck = a.deck.file_name().to_owned();
    let output = if single && reports.len() == 1 {
        FlightModesOutput::One {
            point: Box::new(reports.remove(0)),
            deck,
            failures,
        }
    } else {
        FlightModesOutput::Many {
            deck,
            points: reports,
            failures,
        }
    };
    FlightModesRun { points, output }
}

// ---------------------------------------------------------------------------------------------
// direct flutter and divergence points, and their sensitivities

/// A deck as its text, file name and overrides: what a sensitivity perturbs (each parameter's
/// neighbours are the same deck with one more override).
#[derive(Debug, Clone, PartialEq)]
pub struct DeckSource {
    /// The TOML text.
    pub text: String,
    /// The file name its errors carry.
    pub name: String,
    /// The overrides (`path=value`), before the request's own edits.
    pub overrides: Vec<String>,
}

/// Relative step of the parameter neighbours of the adjoint (central differences of exact
/// residuals; 1e-6 keeps truncation and rounding both below 1e-9 relative on the wing).
pub const PARAMETER_STEP: f64 = 1e-6;

/// A crossing of a sweep solved directly, with its sensitivities.
#[derive(Debug, Clone)]
pub struct DirectPoint {
    /// The boundary point, or why the direct solve failed.
    pub point: Result<BoundaryPoint, String>,
    /// (parameter path, its value, the derivatives of speed and frequency or why not).
    pub sensitivities: Vec<(String, f64, Result<BoundarySensitivity, String>)>,
}

/// Solve every crossing of a sweep directly (Newton on the steady state, the eigen-condition
/// and the vector together) on the sweep's system, and the derivatives of its speed and
/// frequency with respect to each of `parameters` (override paths of `source`) by the adjoint.
pub fn direct_points(
    run: &FlutterRun,
    request: &FlutterRequest,
    source: &DeckSource,
    parameters: &[String],
) -> Result<Vec<DirectPoint>, JobError> {
    let system = &run.loaded.system;
    let point_params = PointParams {
        linear: request.linear,
        steady: SteadyParams {
            check_stability: false,
            ..run.loaded.deck.steady_params()
        },
        ..Default::default()
    };
    let failed = JobError::solve("direct boundary solve failed");
    let points =
        flutter_point::solve_crossings(system, point_params, &run.result).map_err(failed)?;
    let solver = BoundarySolver::new(system, point_params)
        .map_err(JobError::solve("direct boundary solve failed"))?;
    // The root angle of the request is one more override, before the parameter's: a
    // sensitivity to the root angle itself perturbs it about the request's value.
    let mut base = source.overrides.clone();
    if let Some(a) = request.root_aoa_deg {
        base.push(format!("flight.root_aoa_deg={a:e}"));
    }
    let options = run.loaded.options;
    let system_at = |path: &str, value: f64| -> Result<System, String> {
        let mut o = base.clone();
        o.push(format!("{path}={value:e}"));
        let deck = deck::read_str(&source.text, &source.name, &o).map_err(|e| e.to_string())?;
        let model = deck.to_model().map_err(|e| e.to_string())?;
        System::with_options(&model, &options).map_err(|e| e.to_string())
    };
    let mut values = Vec::new();
    for path in parameters {
        values.push((
            path.clone(),
            deck::number_at(&source.text, &source.name, &base, path)?,
        ));
    }
    let mut out = Vec::new();
    for p in points {
        let mut sensitivities = Vec::new();
        if let Ok(point) = &p {
            let adjoint = solver.adjoint(point).map_err(|e| e.to_string());
            for (path, value) in &values {
                let h = PARAMETER_STEP * if *value == 0.0 { 1.0 } else { value.abs() };
                let d = adjoint.as_ref().map_err(Clone::clone).and_then(|a| {
                    let minus = system_at(path, value - h)?;
                    let plus = system_at(path, value + h)?;
                    solver
                        .sensitivity(a, &minus, &plus, h)
                        .map_err(|e| e.to_string())
                });
                sensitivities.push((path.clone(), *value, d));
            }
        }
        out.push(DirectPoint {
            point: p.map_err(|e| e.to_string()),
            sensitivities,
        });
    }
    Ok(out)
}

/// "flutter onset", "divergence offset", ...: the name of a crossing.
pub fn boundary_label(c: &flutter::Crossing) -> String {
    format!(
        "{} {}",
        match c.kind {
            flutter::InstabilityKind::Flutter => "flutter",
            flutter::InstabilityKind::Divergence => "divergence",
        },
        if c.onset { "onset" } else { "offset" }
    )
}

/// A direct point as a user reads it (the `direct` entries of `flutter --direct --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DirectReport {
    /// The crossing it refines ([`boundary_label`]).
    pub boundary: String,
    /// The converged point (state and eigenvector included), if the solve converged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point: Option<BoundaryPoint>,
    /// The derivatives, if the solve converged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensitivities: Option<Vec<SensitivityReport>>,
    /// Why the solve failed, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The derivatives of a boundary's speed and frequency with respect to one deck number.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensitivityReport {
    /// The override path.
    pub parameter: String,
    /// Its value.
    pub value: f64,
    /// dU/dp [m/s per unit of p].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub d_speed: Option<f64>,
    /// dω/dp [rad/s per unit of p].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub d_frequency: Option<f64>,
    /// Why there is no derivative, if there is none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The reports of the direct points of a sweep's crossings.
pub fn direct_reports(result: &StabilityResult, points: &[DirectPoint]) -> Vec<DirectReport> {
    result
        .crossings
        .iter()
        .zip(points)
        .map(|(c, p)| match &p.point {
            Ok(b) => DirectReport {
                boundary: boundary_label(c),
                point: Some(b.clone()),
                sensitivities: Some(
                    p.sensitivities
                        .iter()
                        .map(|(path, value, s)| SensitivityReport {
                            parameter: path.clone(),
                            value: *value,
                            d_speed: s.as_ref().ok().map(|s| s.speed),
                            d_frequency: s.as_ref().ok().map(|s| s.frequency),
                            error: s.as_ref().err().cloned(),
                        })
                        .collect(),
                ),
                error: None,
            },
            Err(e) => DirectReport {
                boundary: boundary_label(c),
                point: None,
                sensitivities: None,
                error: Some(e.clone()),
            },
        })
        .collect()
}
