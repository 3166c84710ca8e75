//! `simulate`: time marching from the steady state (or the trim), released along a mode or
//! driven by a gust or turbulence, as every front end runs it.
//!
//! [`prepare_simulation`] reads the request against the deck (start point, released state,
//! step parameters, restart); [`Simulation::run`] marches and hands each state with its
//! [`HistoryRow`] to the caller, who keeps or writes what it wants (the CLI streams CSV files,
//! Python fills numpy arrays). The report of the march is [`SimulateOutput`], the CLI's
//! `--json` without its `output_folder`.

use nalgebra::Vector3;
use serde::Serialize;

use super::{load, load_aircraft, steady_state, JobError};
use crate::deck::{limits, Deck};
use crate::error::SolveError;
use crate::gust::Gust;
use crate::model::Model;
use crate::modes;
use crate::newton::NewtonParams;
use crate::report::num;
use crate::rotation::rotation_vector;
use crate::system::{Inputs, System};
use crate::transient::{
    largest_growth_rate, release_along, MarchState, Scheme, StepControl, Transient,
    TransientParams, TransientReport, DEFAULT_SCHEME,
};
use crate::turbulence::Turbulence;

/// Most time steps of one run (the run time grows with the steps: 1e7 steps of the 8-element
/// wing take hours).
pub const MAX_STEPS: usize = 10_000_000;

/// Most modes one request may ask for (the release mode number).
const MAX_MODE_NUMBER: usize = 500;

/// Flight modes searched for the release of a free-flying aircraft (the roots nearest the
/// origin).
const FLIGHT_MODE_SEARCH: usize = 40;

/// What to march: the operating point, the step, the length, the start and the disturbances.
///
/// The field names are those of the command line's options (`--dt`, `--time`, ...) and of the
/// Python keywords; an invalid value is a [`JobError::Invalid`] naming the field.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateRequest {
    /// Root angle of attack [deg] in place of the deck's (a supported wing only).
    pub alpha: Option<f64>,
    /// Flight speed [m/s] in place of the deck's.
    pub speed: Option<f64>,
    /// Time step [s] (the first step with `tol`).
    pub dt: f64,
    /// Number of steps (when `time` is not given).
    pub steps: usize,
    /// Length of the march [s] (in place of `steps` x `dt`).
    pub time: Option<f64>,
    /// Adaptive steps with this local error tolerance.
    pub tol: Option<f64>,
    /// The aeroelastic mode about the steady state to release along (1 = lowest).
    pub mode: usize,
    /// For a free-flying aircraft: the flight mode to release along (default phugoid).
    pub flight_mode: Option<String>,
    /// Largest element-centre displacement of the release [m].
    pub amplitude: f64,
    /// The step formula.
    pub scheme: Scheme,
    /// A 1-cos gust (in place of the deck's `[gust]`); the march then starts undisturbed.
    pub gust: Option<Gust>,
    /// Continuous turbulence; the march then starts undisturbed.
    pub turbulence: Option<Turbulence>,
    /// ONERA dynamic stall with the generic curves on every lifting member without a stall
    /// table of its own.
    pub stall: bool,
    /// Elements whose motion [`HistoryRow::watched`] reports.
    pub watch: Vec<usize>,
    /// Continue this saved march instead of releasing a mode.
    pub restart: Option<MarchState>,
    /// Switch off the bending correction of `[solver]`.
    pub plain_element: bool,
}

impl Default for SimulateRequest {
    /// The command line's defaults: 400 steps of 5 ms, released along mode 1 by 1 cm, with the
    /// default generalised-α scheme.
    fn default() -> Self {
        Self {
            alpha: None,
            speed: None,
            dt: 0.005,
            steps: 400,
            time: None,
            tol: None,
            mode: 1,
            flight_mode: None,
            amplitude: 0.01,
            scheme: DEFAULT_SCHEME,
            gust: None,
            turbulence: None,
            stall: false,
            watch: Vec::new(),
            restart: None,
            plain_element: false,
        }
    }
}

fn invalid(field: &'static str, message: impl Into<String>) -> JobError {
    JobError::Invalid {
        field,
        message: message.into(),
    }
}

/// The step formula named `spec`: `alpha` (the default generalised-α), `alpha=R` (ρ∞ = R in
/// [0, 1]), `midpoint`, `bdf2` or `theta=T` (T in [0.5, 1]).
pub fn parse_scheme(spec: &str) -> Result<Scheme, JobError> {
    let number = |s: &str| {
        s.parse::<f64>()
            .map_err(|_| invalid("scheme", format!("`{s}` is not a number")))
    };
    match spec.trim() {
        "midpoint" => Ok(Scheme::Theta(0.5)),
        "bdf2" => Ok(Scheme::Bdf2),
        "alpha" => Ok(DEFAULT_SCHEME),
        other => {
            if let Some(r) = other.strip_prefix("alpha=") {
                let rho_inf = number(r)?;
                if !(0.0..=1.0).contains(&rho_inf) {
                    return Err(invalid(
                        "scheme",
                        format!(
                            "the generalised-alpha rho_inf must be between 0 and 1 (got {rho_inf})"
                        ),
                    ));
                }
                return Ok(Scheme::GeneralizedAlpha { rho_inf });
            }
            let Some(t) = other.strip_prefix("theta=") else {
                return Err(invalid(
                    "scheme",
                    format!("expected alpha, alpha=R, midpoint, bdf2 or theta=T, got `{other}`"),
                ));
            };
            let t = number(t)?;
            if !(0.5..=1.0).contains(&t) {
                return Err(invalid(
                    "scheme",
                    format!("theta must be between 0.5 and 1 (got {t})"),
                ));
            }
            Ok(Scheme::Theta(t))
        }
    }
}

impl SimulateRequest {
    /// Check the values that need no model: the step, the length, the tolerance, the release,
    /// the speed.
    pub fn check(&self) -> Result<(), JobError> {
        if self.mode == 0 {
            return Err(invalid("mode", "modes are numbered from 1"));
        }
        if self.mode > MAX_MODE_NUMBER {
            return Err(invalid(
                "mode",
                format!(
                    "{} modes is more than the limit of {MAX_MODE_NUMBER}",
                    self.mode
                ),
            ));
        }
        if self.steps == 0 {
            return Err(invalid("steps", "must be at least 1"));
        }
        if self.steps > MAX_STEPS {
            return Err(invalid(
                "steps",
                format!(
                    "{} steps is more than the limit of {MAX_STEPS} for one run (the run time \
                     grows with the steps); run in parts from the saved end state or use a \
                     larger dt",
                    self.steps
                ),
            ));
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(invalid(
                "dt",
                format!(
                    "the time step dt must be positive and finite (got {})",
                    self.dt
                ),
            ));
        }
        if let Some(tol) = self.tol {
            if !(tol.is_finite() && tol > 0.0 && tol < 1.0) {
                return Err(invalid(
                    "tol",
                    format!(
                        "the local error tolerance must be positive and below 1 (got {}), e.g. \
                         1e-6",
                        num(tol)
                    ),
                ));
            }
        }
        if !(self.amplitude.is_finite() && self.amplitude > 0.0) {
            return Err(invalid(
                "amplitude",
                format!(
                    "must be positive and finite (got {}) [m]",
                    num(self.amplitude)
                ),
            ));
        }
        if let Some(u) = self.speed {
            let (min, max) = (limits::MIN_AIRSPEED, limits::MAX_SPEED);
            if !(u.is_finite() && (min..=max).contains(&u)) {
                return Err(invalid(
                    "speed",
                    format!(
                        "the flight speed must be between {min} and {max:e} m/s (got {}); time \
                         marching with airloads needs the airflow",
                        num(u)
                    ),
                ));
            }
        }
        if let Some(g) = &self.gust {
            g.check().map_err(|e| invalid("gust", e.to_string()))?;
        }
        self.march_length().map(|_| ())
    }

    /// The number of fixed steps and the length [s] of the march: `time` over `dt`, or
    /// `steps`.
    pub fn march_length(&self) -> Result<(usize, f64), JobError> {
        let Some(time) = self.time else {
            return Ok((self.steps, self.steps as f64 * self.dt));
        };
        if !(time.is_finite() && time > 0.0) {
            return Err(invalid(
                "time",
                format!(
                    "the length of the march must be positive and finite (got {})",
                    num(time)
                ),
            ));
        }
        let steps = (time / self.dt - 1e-9).ceil().max(1.0);
        if self.tol.is_none() && steps > MAX_STEPS as f64 {
            return Err(invalid(
                "time",
                format!(
                    "{} s in steps of {} s is more than the limit of {MAX_STEPS} steps for one \
                     run; use a larger dt, a tolerance (tol), or run in parts from the saved end \
                     state",
                    num(time),
                    self.dt
                ),
            ));
        }
        Ok((steps as usize, time))
    }
}

/// The mode a march was released along, as the report gives it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ReleaseReport {
    /// An aeroelastic mode of a supported structure.
    Mode {
        /// Its number (1 = lowest frequency).
        number: usize,
        /// Its root [re, im] [1/s].
        eigenvalue: [f64; 2],
        /// Its dominant kind (flatwise, edgewise, torsion, axial).
        kind: String,
    },
    /// A flight mode of a free-flying aircraft.
    FlightMode {
        /// Its name (phugoid, short_period, ...).
        flight_mode: String,
        /// Its root [re, im] [1/s].
        eigenvalue: [f64; 2],
    },
}

/// A failed step, as the report gives it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepFailure {
    /// The step that failed (numbered from 0 in this run).
    pub step: usize,
    /// The time the failed step started from, from the start of the march [s].
    pub time: f64,
    /// The solver's error.
    pub error: String,
}

/// `simulate` as a user reads it (the CLI's `--json` without `output_folder`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulateOutput {
    /// The release mode (also for a gust run: the mode the release would have used).
    pub mode: ReleaseReport,
    /// The element of the history's first columns: the one the release moves most.
    pub watched_element: usize,
    /// The (first) time step [s].
    pub dt: f64,
    /// The step formula.
    pub scheme: String,
    /// The local error tolerance of adaptive steps, if any.
    pub adaptive_tolerance: Option<f64>,
    /// Time of the first state, from the start of the march (non-zero on a restart) [s].
    pub start_time_s: f64,
    /// Time of the last completed step [s].
    pub end_time_s: f64,
    /// Adaptive steps rejected and retried shorter.
    pub rejected_steps: usize,
    /// Steps completed.
    pub steps_done: usize,
    /// Newton iterations over all steps.
    pub newton_iterations: usize,
    /// Steps whose Newton solve ended at the round-off floor.
    pub steps_at_roundoff: usize,
    /// The step that failed, if one did (the history up to it is kept).
    pub failure: Option<StepFailure>,
    /// Largest |du3| or |dθ1| of the watched element over the first tenth of the states.
    pub peak_u3_or_theta1_first_tenth: f64,
    /// The same over the last tenth: a decaying motion has it below the first.
    pub peak_u3_or_theta1_last_tenth: f64,
}

/// One state of the march as the history reports it: changes from the steady state (or trim).
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryRow {
    /// [`HISTORY_COLUMNS`]: time, the watched element's displacement change (a) and rotation
    /// parameter change, the last element's u3 change, its twist (rotation about a1) change,
    /// and the first element's bending moment M2 change (B).
    pub values: [f64; 10],
    /// Per requested watched element: du1, du2, du3 [m], twist change [rad], M2 change [N m]
    /// ([`Simulation::watched_columns`]).
    pub watched: Vec<[f64; 5]>,
}

/// Names (and units) of [`HistoryRow::values`].
pub const HISTORY_COLUMNS: [&str; 10] = [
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

/// Names of the columns of each watched element, after its number (`e3_du1_m`).
pub const WATCHED_COLUMNS: [&str; 5] = ["du1_m", "du2_m", "du3_m", "dtwist_rad", "dm2_n_m"];

/// The steady-state values the history subtracts.
#[derive(Debug, Clone)]
struct Probe {
    watch: usize,
    tip: usize,
    watch_u: Vector3<f64>,
    watch_theta: Vector3<f64>,
    tip_u3: f64,
    tip_twist: f64,
    root_m2: f64,
    /// Per watched element: (u, twist, M2).
    watched: Vec<(usize, Vector3<f64>, f64, f64)>,
}

impl Probe {
    fn new(system: &System, x0: &[f64], watch: usize, watched: &[usize]) -> Self {
        let tip = system.n_elements() - 1;
        let w = system.element_state(x0, watch);
        Self {
            watch,
            tip,
            watch_u: w.u,
            watch_theta: w.theta,
            tip_u3: system.element_state(x0, tip).u[2],
            tip_twist: Self::twist(system, x0, tip),
            root_m2: system.element_state(x0, 0).moment[1],
            watched: watched
                .iter()
                .map(|&e| {
                    let s = system.element_state(x0, e);
                    (e, s.u, rotation_vector(&s.theta)[0], s.moment[1])
                })
                .collect(),
        }
    }

    fn twist(system: &System, x: &[f64], e: usize) -> f64 {
        rotation_vector(&system.element_state(x, e).theta)[0]
    }

    fn row(&self, system: &System, t: f64, x: &[f64]) -> HistoryRow {
        let e = system.element_state(x, self.watch);
        let du = e.u - self.watch_u;
        let dth = e.theta - self.watch_theta;
        HistoryRow {
            values: [
                t,
                du[0],
                du[1],
                du[2],
                dth[0],
                dth[1],
                dth[2],
                system.element_state(x, self.tip).u[2] - self.tip_u3,
                Self::twist(system, x, self.tip) - self.tip_twist,
                system.element_state(x, 0).moment[1] - self.root_m2,
            ],
            watched: self
                .watched
                .iter()
                .map(|&(e, u0, w0, m0)| {
                    let s = system.element_state(x, e);
                    let du = s.u - u0;
                    [
                        du[0],
                        du[1],
                        du[2],
                        rotation_vector(&s.theta)[0] - w0,
                        s.moment[1] - m0,
                    ]
                })
                .collect(),
        }
    }
}

/// A march ready to run: its system, start and parameters.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The system marched (the cantilever's, or the free-free dynamics of an aircraft).
    pub system: System,
    /// Its model.
    pub model: Model,
    /// The operating point of the march, with the gust and turbulence.
    pub inputs: Inputs,
    /// The steady state (or trim) the history is measured from.
    pub steady: Vec<f64>,
    /// The march state it starts from: the released state, or the restart (a copy is what
    /// [`Simulation::run`] advances).
    pub start: MarchState,
    /// The step parameters.
    pub params: TransientParams,
    /// The release mode, as the report gives it.
    pub release: ReleaseReport,
    /// The release mode in words, for a title ("mode 1 (2.25 rad/s, Re s = -0.101 1/s)").
    pub release_title: String,
    /// Whether a gust or turbulence drives the march (it then starts undisturbed, and the
    /// spurious-growth check of a free motion does not apply).
    pub forced: bool,
    /// The largest growth rate of the roots about the steady state [1/s], which a free motion
    /// may not exceed ([`Transient::run_checked_from`]).
    pub growth_rate: f64,
    /// Notes for the user (e.g. `stall` found no member to act on).
    pub notes: Vec<String>,
    probe: Probe,
    duration: f64,
}

/// The steady state, the released state and the words on the mode.
struct Start {
    system: System,
    model: Model,
    inputs: Inputs,
    x0: Vec<f64>,
    released: Vec<f64>,
    release: ReleaseReport,
    release_title: String,
    newton: NewtonParams,
}

/// The release is a perturbation of the steady state: its largest element-centre displacement
/// cannot exceed the length of the structure.
fn check_amplitude(request: &SimulateRequest, model: &Model) -> Result<(), JobError> {
    let structure_length: f64 = model.elements.iter().map(|e| e.length).sum();
    if request.amplitude > structure_length {
        return Err(invalid(
            "amplitude",
            format!(
                "{} m is more than the length of the whole structure ({} m); the release is a \
                 perturbation along a mode: give a fraction of the span, e.g. 0.01",
                num(request.amplitude),
                num(structure_length)
            ),
        ));
    }
    Ok(())
}

/// The cantilever: steady state, then the aeroelastic mode `request.mode`.
fn wing_start(mut deck: Deck, request: &SimulateRequest) -> Result<Start, JobError> {
    if request.flight_mode.is_some() {
        return Err(invalid(
            "flight_mode",
            "only for a free-flying aircraft (a deck with [trim] and no support); a supported \
             structure is released along a mode",
        ));
    }
    if let Some(a) = request.alpha {
        deck.set_root_aoa_deg(a);
    }
    if let Some(u) = request.speed {
        deck.set_flight_speed(u);
    }
    let l = load(deck, true, request.plain_element)?;
    l.deck.require_airspeed()?;
    check_amplitude(request, &l.model)?;
    let x0 = steady_state(&l)?.x;
    let name = l.deck.file_name().to_owned();
    let ms = modes::modes(&l.system, &x0, request.mode).map_err(JobError::solve(format!(
        "{name}: modes about the steady state failed"
    )))?;
    let Some(mode) = ms.get(request.mode - 1) else {
        return Err(invalid(
            "mode",
            format!("{}: only {} modes found", request.mode, ms.len()),
        ));
    };
    let released = release_along(&l.system, &x0, &mode.vector, request.amplitude)
        .map_err(JobError::solve(format!("{name}: the release failed")))?;
    Ok(Start {
        inputs: l.system.operating_point().clone(),
        release_title: format!(
            "mode {} ({:.2} rad/s, Re s = {:.3} 1/s)",
            request.mode, mode.frequency, mode.eigenvalue.re
        ),
        release: ReleaseReport::Mode {
            number: request.mode,
            eigenvalue: [mode.eigenvalue.re, mode.eigenvalue.im],
            kind: mode.kind.name().to_owned(),
        },
        newton: l.deck.steady_params().newton,
        system: l.system,
        model: l.model,
        x0,
        released,
    })
}

/// The free aircraft: trim, the free-free dynamics, the flight mode `request.flight_mode`.
fn free_flight_start(deck: Deck, request: &SimulateRequest) -> Result<Start, JobError> {
    if request.alpha.is_some() {
        return Err(invalid(
            "alpha",
            "a free-flying aircraft finds its angle of attack by the trim; give the speed",
        ));
    }
    let a = load_aircraft(deck, request.plain_element)?;
    check_amplitude(request, &a.model)?;
    let name = a.deck.file_name().to_owned();
    let mut inputs = a.flight.trim_system.operating_point().clone();
    if let Some(u) = request.speed {
        inputs = inputs.at_speed(u);
    }
    let params = a.deck.steady_params();
    let trim = a
        .flight
        .trim(&inputs, &params, None)
        .map_err(JobError::solve(format!("{name}: the trim failed")))?;
    let modes = a
        .flight
        .flight_modes(&trim, FLIGHT_MODE_SEARCH)
        .map_err(JobError::solve(format!(
            "{name}: the flight modes about the trim failed"
        )))?;
    let wanted = request.flight_mode.as_deref().unwrap_or("phugoid");
    let Some(mode) = modes.iter().find(|m| m.name.name() == wanted) else {
        let mut names: Vec<&str> = modes.iter().map(|m| m.name.name()).collect();
        names.dedup();
        return Err(invalid(
            "flight_mode",
            format!(
                "{wanted}: no such root among the {FLIGHT_MODE_SEARCH} nearest the origin \
                 (found: {})",
                names.join(", ")
            ),
        ));
    };
    let released = release_along(
        &a.flight.dynamics,
        &trim.steady.x,
        &mode.vector,
        request.amplitude,
    )
    .map_err(JobError::solve(format!("{name}: the release failed")))?;
    Ok(Start {
        release_title: format!(
            "the {wanted} ({:.3} rad/s, damping {:.3}) from the {} m/s trim",
            mode.frequency_rad_s,
            mode.damping_ratio,
            trim.inputs.flight.speed()
        ),
        release: ReleaseReport::FlightMode {
            flight_mode: wanted.to_owned(),
            eigenvalue: [mode.eigenvalue.re, mode.eigenvalue.im],
        },
        inputs: trim.inputs,
        newton: params.newton,
        system: a.flight.dynamics,
        model: a.model,
        x0: trim.steady.x,
        released,
    })
}

/// Check a saved march state against the system it is to continue on.
fn check_restart(state: &MarchState, system: &System, inputs: &Inputs) -> Result<(), JobError> {
    let n = system.len();
    let lengths_ok = state.state.len() == n
        && state
            .previous
            .as_ref()
            .is_none_or(|(p, h)| p.len() == n && *h > 0.0)
        && state.rate.as_ref().is_none_or(|r| r.len() == n);
    if !lengths_ok || !state.time.is_finite() || state.time < inputs.time {
        return Err(invalid(
            "restart",
            format!(
                "the saved march state does not fit this model ({n} unknowns, the state has \
                 {}): restart with the deck and options of the saved run",
                state.state.len()
            ),
        ));
    }
    Ok(())
}

/// Read the request against the deck: the steady state (a supported structure) or the trim
/// (a deck with an enabled `[trim]`), the mode and the released state, the disturbances, the
/// step parameters and the growth bound of a free motion.
pub fn prepare_simulation(
    mut deck: Deck,
    request: &SimulateRequest,
) -> Result<Simulation, JobError> {
    request.check()?;
    let gust = match request.gust {
        Some(g) => Some(g),
        None => deck.gust()?,
    };
    let mut notes = Vec::new();
    if request.stall && deck.enable_generic_stall().is_empty() {
        notes.push(format!(
            "stall: no lifting member of {} without a stall table of its own",
            deck.file_name()
        ));
    }
    let start = if deck.trim().is_some_and(|t| t.enabled) {
        free_flight_start(deck, request)?
    } else {
        wing_start(deck, request)?
    };
    let system = start.system;
    if let Some(&e) = request.watch.iter().find(|&&e| e >= system.n_elements()) {
        return Err(invalid(
            "watch",
            format!(
                "element {e} does not exist (the model has {} elements, numbered from 0)",
                system.n_elements()
            ),
        ));
    }
    // Watch the element centre the release moves most.
    let dx: Vec<f64> = start
        .released
        .iter()
        .zip(&start.x0)
        .map(|(a, b)| a - b)
        .collect();
    let watch = (0..system.n_elements())
        .max_by(|&a, &b| {
            let ua = system.element_state(&dx, a).u.norm();
            let ub = system.element_state(&dx, b).u.norm();
            ua.total_cmp(&ub)
        })
        .unwrap_or(0);
    let (steps, duration) = request.march_length()?;
    let adaptive = request.tol.map(|tolerance| StepControl {
        tolerance,
        duration,
        // A step may shrink to 1e-4 of the first one and grow to 100 times it.
        dt_min: request.dt * 1e-4,
        dt_max: (request.dt * 100.0).min(duration),
    });
    let params = TransientParams {
        dt: request.dt,
        steps,
        newton: start.newton,
        scheme: request.scheme,
        adaptive,
    };
    let forced = gust.is_some() || request.turbulence.is_some();
    let inputs = Inputs {
        gust,
        turbulence: request.turbulence.clone(),
        ..start.inputs
    };
    // A gust run starts from the undisturbed steady state: the gust is the disturbance.
    let first = if forced {
        start.x0.clone()
    } else {
        start.released
    };
    let state = match &request.restart {
        Some(saved) => {
            check_restart(saved, &system, &inputs)?;
            saved.clone()
        }
        None => MarchState::start(inputs.time, first),
    };
    // The growth a free motion about the steady state may have: anything faster is numerical
    // and stops the march (transient::run_checked_from).
    let growth_rate = largest_growth_rate(&system, &inputs, &start.x0, request.mode.max(6))
        .map_err(JobError::solve(
            "the roots about the steady state (for the spurious-growth check) failed",
        ))?;
    let probe = Probe::new(&system, &start.x0, watch, &request.watch);
    Ok(Simulation {
        system,
        model: start.model,
        inputs,
        steady: start.x0,
        start: state,
        params,
        release: start.release,
        release_title: start.release_title,
        forced,
        growth_rate,
        notes,
        probe,
        duration,
    })
}

/// What [`Simulation::run`] calls at every state: `(system, t, x, row)`.
pub type Observer<'a> = dyn FnMut(&System, f64, &[f64], &HistoryRow) + 'a;

/// The result of [`Simulation::run`].
#[derive(Debug, Clone)]
pub struct SimulateRun {
    /// What a user reads.
    pub output: SimulateOutput,
    /// The march's own report (with the failed step's error, if one failed).
    pub report: TransientReport,
    /// Largest |du3| or |dθ1| of the watched element over the whole march.
    pub peak: f64,
}

impl SimulateRun {
    /// The failed step and its error, if one failed.
    pub fn failure(&self) -> Option<&(usize, SolveError)> {
        self.report.failure.as_ref()
    }

    /// What went wrong, in words, if a step failed: the step, its time and the error (a
    /// spurious growth of a free motion stops the march; any other error is a step that did
    /// not converge).
    pub fn failure_message(&self) -> Option<String> {
        let (k, e) = self.failure()?;
        let t = self.output.end_time_s;
        Some(match e {
            SolveError::SpuriousGrowth { .. } => {
                format!("the march was stopped at step {k} (t = {t:.4} s): {e}")
            }
            _ => format!("time step {k} (from t = {t:.4} s) did not converge: {e}"),
        })
    }
}

impl Simulation {
    /// The element of the history's first columns.
    pub fn watched_element(&self) -> usize {
        self.probe.watch
    }

    /// The column names of [`HistoryRow::watched`], flattened: `e3_du1_m`, ...
    pub fn watched_columns(&self) -> Vec<String> {
        self.probe
            .watched
            .iter()
            .flat_map(|&(e, ..)| WATCHED_COLUMNS.map(|c| format!("e{e}_{c}")))
            .collect()
    }

    /// Time of the first state from the start of the march [s] (non-zero on a restart).
    pub fn start_time(&self) -> f64 {
        self.start.time - self.inputs.time
    }

    /// Length of the march [s].
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The history of one state `x` at time `t` (the inputs' time).
    pub fn history_row(&self, t: f64, x: &[f64]) -> HistoryRow {
        self.probe.row(&self.system, t, x)
    }

    /// March `state` (a copy of [`Simulation::start`], or a state this march left), calling
    /// `observe(system, t, x, row)` at every state (the first one too; `system` is
    /// [`Simulation::system`], for shapes of `x`); `state` ends at the last completed step. A step that fails ends
    /// the march: it is a result (with `output.failure`), with the history up to it; an error
    /// here means the march could not start.
    pub fn run(
        &self,
        state: &mut MarchState,
        observe: &mut Observer<'_>,
    ) -> Result<SimulateRun, JobError> {
        let t_start = state.time - self.inputs.time;
        let march = Transient::at(&self.system, &self.inputs)
            .map_err(JobError::solve("the march cannot start"))?;
        let mut peaks: Vec<f64> = Vec::new();
        let probe = &self.probe;
        let system = &self.system;
        let mut see = |t: f64, x: &[f64]| {
            let row = probe.row(system, t, x);
            peaks.push(row.values[3].abs().max(row.values[4].abs()));
            observe(system, t, x, &row);
        };
        let report = if self.forced {
            march.run_from(state, &self.params, &mut |t, x| {
                see(t, x);
                true
            })
        } else {
            march.run_checked_from(
                state,
                &self.steady,
                self.growth_rate,
                &self.params,
                &mut see,
            )
        }
        .map_err(JobError::solve("the march cannot start"))?;
        let end_time = state.time - self.inputs.time;
        let peak_between = |from: usize, to: usize| {
            peaks[from.min(peaks.len())..to.min(peaks.len())]
                .iter()
                .fold(0.0_f64, |m, &p| m.max(p))
        };
        let n = peaks.len();
        let tail = n.saturating_sub((n / 10).max(1));
        let head = (n / 10).max(1).min(n);
        let output = SimulateOutput {
            mode: self.release.clone(),
            watched_element: self.probe.watch,
            dt: self.params.dt,
            scheme: format!("{:?}", self.params.scheme),
            adaptive_tolerance: self.params.adaptive.map(|c| c.tolerance),
            start_time_s: t_start,
            end_time_s: end_time,
            rejected_steps: report.rejected_steps,
            steps_done: report.steps,
            newton_iterations: report.iterations,
            steps_at_roundoff: report.steps_at_roundoff,
            failure: report.failure.as_ref().map(|(k, e)| StepFailure {
                step: *k,
                time: end_time,
                error: e.to_string(),
            }),
            peak_u3_or_theta1_first_tenth: peak_between(0, head),
            peak_u3_or_theta1_last_tenth: peak_between(tail, n),
        };
        Ok(SimulateRun {
            output,
            report,
            peak: peak_between(0, n),
        })
    }
}
