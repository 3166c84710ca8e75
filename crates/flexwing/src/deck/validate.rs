//! Checks on deck values that do not need the mesh: names, coordinates, gravity, frame motion,
//! solver, flight and airfoil settings, sizes. Each check names the field it is about.

use super::de::child;
use super::schema::{
    AeroSettings, Deck, FlightSettings, FrameInput, GravityInput, SolverSettings, StructureSettings,
};
use super::FieldError;

/// Limits on deck values and sizes (documented in `docs/deck.md`, "Limits").
///
/// The magnitude limits are many orders of magnitude beyond any real structure, so no physical
/// deck meets them; a value outside is almost always a unit or typing error (a total inertia
/// in kg m² entered for one per length, millimetres for metres), and it keeps every product the
/// solver forms far from the overflow and underflow of `f64` (beyond them the residual turns
/// non-finite with no field to blame). The count limits bound the work and memory of a run.
pub mod limits {
    /// Largest magnitude of a coordinate, chord, arc length or offset [m] (1000 km).
    pub const MAX_LENGTH: f64 = 1e6;
    /// Smallest chord [m] (1 micrometre).
    pub const MIN_CHORD: f64 = 1e-6;
    /// Range of a finite stiffness: EA, GA2, GA3 [N]; GJ, EI2, EI3 [N m²]. The lower end is
    /// below an atomic-force-microscope cantilever (EI ~ 1e-12 N m²), the upper above any
    /// bridge girder (~1e12 N m²).
    pub const STIFFNESS_RANGE: (f64, f64) = (1e-15, 1e20);
    /// Largest entry of a section's flexibility matrix (the reciprocal of the smallest stiffness).
    pub const MAX_FLEXIBILITY: f64 = 1e15;
    /// Range of the mass per length mu [kg/m] (a spider thread is ~1e-8, a solid steel beam of
    /// 10 m x 10 m section ~8e5).
    pub const MU_RANGE: (f64, f64) = (1e-12, 1e8);
    /// Range of a section's radius of gyration sqrt(i/mu) as a fraction of its member's length
    /// (i11, i22, i33 are per unit length, in kg m; larger means a total inertia or a unit slip).
    pub const GYRATION_RANGE: (f64, f64) = (1e-9, 1.0);
    /// Largest |lift_slope| [1/rad] (thin-airfoil theory: 2 pi).
    pub const MAX_LIFT_SLOPE: f64 = 100.0;
    /// Largest |cl0|, |cm0|, cd0.
    pub const MAX_AERO_COEFFICIENT: f64 = 10.0;
    /// Range of the air density [kg/m³] (the ISA gives 7e-6 at 86 km; mercury is 1.35e4).
    pub const DENSITY_RANGE: (f64, f64) = (1e-9, 2e4);
    /// Largest flight speed or frame velocity [m/s].
    pub const MAX_SPEED: f64 = 1e6;
    /// Smallest flight speed of an analysis that needs the airflow (modes with airloads, time
    /// marching) [m/s]: the stability sweep resolves speeds to 0.01 m/s.
    pub const MIN_AIRSPEED: f64 = 0.01;
    /// Largest frame angular velocity [rad/s] (a dental drill turns at ~4e4 rad/s).
    pub const MAX_ANGULAR_VELOCITY: f64 = 1e5;
    /// Largest gravitational acceleration [m/s²] (1e5 g).
    pub const MAX_GRAVITY: f64 = 1e6;
    /// Largest force or moment component of a point load [N, N m] or distributed load
    /// [N/m, N] (squares and products stay finite).
    pub const MAX_LOAD: f64 = 1e20;
    /// Largest lumped mass [kg] and lumped inertia entry [kg m²].
    pub const MAX_LUMPED_MASS: f64 = 1e12;
    /// Largest lumped inertia entry [kg m²].
    pub const MAX_LUMPED_INERTIA: f64 = 1e20;
    /// Largest |curvature| or twist rate component [1/m].
    pub const MAX_CURVATURE: f64 = 1e6;
    /// Most elements in one member.
    pub const MAX_ELEMENTS_PER_MEMBER: usize = 1_000_000;
    /// Most elements in the whole deck (the mesh alone then takes about 1 GB).
    pub const MAX_ELEMENTS: usize = 1_000_000;
    /// Most distributed-load entries (each distributed load is one entry per element of its
    /// member).
    pub const MAX_DISTRIBUTED_ENTRIES: usize = 10_000_000;
    /// Most Newton iterations per load step (Newton converges in a handful or not at all).
    pub const MAX_NEWTON_ITERATIONS: usize = 1_000;
    /// Most load steps (each is a nonlinear solve).
    pub const MAX_LOAD_STEPS: usize = 10_000;
    /// Most step halvings of a failed load step (past ~50 the increment is below f64
    /// resolution).
    pub const MAX_STEP_HALVINGS: usize = 50;
    /// Loosest Newton tolerance on the scaled residual: a looser one accepts unconverged states.
    pub const MAX_TOLERANCE: f64 = 1e-3;
    /// Range of `[structure] stiffness_factor`: from a structure a million times softer to one
    /// 1e12 times stiffer (the "rigid" aircraft of theory.md §10.2 uses 1e4).
    pub const STIFFNESS_FACTOR_RANGE: (f64, f64) = (1e-6, 1e12);
    /// Largest |cl_delta|, |cm_delta|, cd_delta of a flap [1/rad] (as for the lift slope;
    /// thin-airfoil theory gives cl_delta of about 3.8 for a 25 % chord flap).
    pub const MAX_FLAP_COEFFICIENT: f64 = 100.0;
}

use limits::*;

/// Largest number of Peters inflow states accepted per element (the inflow matrix A of
/// theory.md §5.3 is already badly conditioned at N = 6, and its coefficients grow factorially).
use crate::aero::peters::MAX_INFLOW_STATES;

/// Validate everything that [`super::mesh`] does not check while building the model.
pub(crate) fn settings(deck: &Deck) -> Result<(), FieldError> {
    for (name, p) in &deck.points {
        let field = child("points", name);
        check_name(&field, name)?;
        finite3(&field, p)?;
        bounded3(&field, p, MAX_LENGTH, "m")?;
    }
    for name in deck.members.keys() {
        check_name(&child("members", name), name)?;
    }
    for name in deck.controls.keys() {
        check_name(&child("controls", name), name)?;
    }
    structure(&deck.structure)?;
    sizes(deck)?;
    for (name, member) in &deck.members {
        if let Some(aero) = &member.aero {
            self::aero(&format!("members.{name}.aero"), aero)?;
        }
    }
    if let Some(g) = &deck.gravity {
        gravity(g)?;
    }
    if let Some(f) = &deck.frame {
        frame(f)?;
    }
    solver(&deck.solver)?;
    if let Some(f) = &deck.flight {
        flight(f)?;
    }
    Ok(())
}

/// Names appear in field paths and `--set` overrides, so they may not contain path syntax.
fn check_name(field: &str, name: &str) -> Result<(), FieldError> {
    let bad = |c: char| matches!(c, '.' | '[' | ']' | '=' | '"' | '\'') || c.is_whitespace();
    if name.is_empty() || name.chars().any(bad) {
        return Err(FieldError::new(
            field,
            format!(
                "name `{name}` is not allowed: names must be non-empty and contain no `.`, `[`, \
                 `]`, `=`, quotes or whitespace"
            ),
        ));
    }
    Ok(())
}

/// A finite number.
pub(crate) fn finite(field: &str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("must be a finite number (got {value})"),
        ))
    }
}

/// A finite, strictly positive number.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("must be positive (got {value})"),
        ))
    }
}

/// A vector of finite numbers.
pub(crate) fn finite3(field: &str, v: &[f64; 3]) -> Result<(), FieldError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("all components must be finite (got {v:?})"),
        ))
    }
}

/// A finite, nonzero direction vector that can be normalised.
pub(crate) fn direction(field: &str, v: &[f64; 3]) -> Result<(), FieldError> {
    finite3(field, v)?;
    if v.iter().all(|&x| x == 0.0) {
        return Err(FieldError::new(
            field,
            "must be a nonzero vector (got [0, 0, 0])",
        ));
    }
    // Must survive normalisation: the squared components must neither overflow nor vanish.
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(FieldError::new(
            field,
            format!("the length of {v:?} overflows or underflows; scale the vector"),
        ));
    }
    Ok(())
}

/// A vector whose components are at most `max` in magnitude (`unit` for the message).
pub(crate) fn bounded3(field: &str, v: &[f64; 3], max: f64, unit: &str) -> Result<(), FieldError> {
    match v.iter().find(|x| x.abs() > max) {
        None => Ok(()),
        Some(x) => Err(FieldError::new(
            field,
            format!(
                "component {x:e}{u} is beyond the limit of {max:e}{u} (got {v:?}); check the \
                 units (SI)",
                u = spaced(unit)
            ),
        )),
    }
}

/// A finite number of magnitude at most `max` (`unit` for the message).
pub(crate) fn bounded(field: &str, value: f64, max: f64, unit: &str) -> Result<(), FieldError> {
    finite(field, value)?;
    if value.abs() > max {
        return Err(FieldError::new(
            field,
            format!(
                "{value:e}{u} is beyond the limit of {max:e}{u}; check the units (SI)",
                u = spaced(unit)
            ),
        ));
    }
    Ok(())
}

/// A positive number within `[lo, hi]` (`unit` for the message), e.g. a stiffness.
pub(crate) fn magnitude(
    field: &str,
    value: f64,
    (lo, hi): (f64, f64),
    unit: &str,
) -> Result<(), FieldError> {
    positive(field, value)?;
    if !(lo..=hi).contains(&value) {
        return Err(FieldError::new(
            field,
            format!(
                "{value:e}{u} is outside the accepted range {lo:e} to {hi:e}{u}; no real \
                 structure comes near it, so it is most likely a unit or typing error (SI units)",
                u = spaced(unit)
            ),
        ));
    }
    Ok(())
}

/// ` unit`, or nothing for a dimensionless value.
fn spaced(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// Sizes: elements per member and in all, distributed-load entries; checked before any mesh
/// is built, so a huge deck is refused before it allocates.
fn sizes(deck: &Deck) -> Result<(), FieldError> {
    let mut total: usize = 0;
    for (name, m) in &deck.members {
        if m.elements > MAX_ELEMENTS_PER_MEMBER {
            return Err(FieldError::new(
                format!("members.{name}.elements"),
                format!(
                    "{} elements is more than the limit of {MAX_ELEMENTS_PER_MEMBER} per member",
                    m.elements
                ),
            ));
        }
        total = total.saturating_add(m.elements);
        if total > MAX_ELEMENTS {
            return Err(FieldError::new(
                format!("members.{name}.elements"),
                format!(
                    "the members up to `{name}` have {total} elements in all, more than the \
                     limit of {MAX_ELEMENTS} for one deck"
                ),
            ));
        }
    }
    let mut entries: usize = 0;
    for (i, load) in deck.distributed_loads.iter().enumerate() {
        let n = deck.members.get(&load.member).map_or(0, |m| m.elements);
        entries = entries.saturating_add(n);
        if entries > MAX_DISTRIBUTED_ENTRIES {
            return Err(FieldError::new(
                format!("distributed_loads[{i}]"),
                format!(
                    "the distributed loads up to this one make {entries} element loads (one per \
                     element of their member), more than the limit of {MAX_DISTRIBUTED_ENTRIES}; \
                     combine the loads on one member into one"
                ),
            ));
        }
    }
    Ok(())
}

fn in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), FieldError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("must lie between {lo} and {hi} (got {value})"),
        ))
    }
}

fn structure(s: &StructureSettings) -> Result<(), FieldError> {
    let field = "structure.stiffness_factor";
    positive(field, s.stiffness_factor)?;
    let (lo, hi) = STIFFNESS_FACTOR_RANGE;
    if !(lo..=hi).contains(&s.stiffness_factor) {
        return Err(FieldError::new(
            field,
            format!(
                "{:e} is outside the accepted range {lo:e} to {hi:e}; it multiplies every \
                 section stiffness (1 = as given, 1e4 = nearly rigid)",
                s.stiffness_factor
            ),
        ));
    }
    Ok(())
}

fn gravity(g: &GravityInput) -> Result<(), FieldError> {
    positive("gravity.g", g.g)?;
    bounded("gravity.g", g.g, MAX_GRAVITY, "m/s^2")?;
    direction("gravity.direction", &g.direction)
}

fn frame(f: &FrameInput) -> Result<(), FieldError> {
    finite3("frame.velocity", &f.velocity)?;
    bounded3("frame.velocity", &f.velocity, MAX_SPEED, "m/s")?;
    finite3("frame.angular_velocity", &f.angular_velocity)?;
    bounded3(
        "frame.angular_velocity",
        &f.angular_velocity,
        MAX_ANGULAR_VELOCITY,
        "rad/s",
    )
}

fn solver(s: &SolverSettings) -> Result<(), FieldError> {
    if s.max_iterations == 0 {
        return Err(FieldError::new(
            "solver.max_iterations",
            "must be at least 1",
        ));
    }
    if s.max_iterations > MAX_NEWTON_ITERATIONS {
        return Err(FieldError::new(
            "solver.max_iterations",
            format!(
                "must be at most {MAX_NEWTON_ITERATIONS} (got {}); Newton converges in a handful of \
                 iterations or not at all: use more load_steps instead",
                s.max_iterations
            ),
        ));
    }
    positive("solver.tolerance", s.tolerance)?;
    if s.tolerance > MAX_TOLERANCE {
        return Err(FieldError::new(
            "solver.tolerance",
            format!(
                "must be at most {MAX_TOLERANCE:e} (got {:e}); the tolerance is on the scaled \
                 residual (every entry O(1) in its own units), and a looser one accepts states \
                 that are not equilibria",
                s.tolerance
            ),
        ));
    }
    if s.load_steps == 0 {
        return Err(FieldError::new("solver.load_steps", "must be at least 1"));
    }
    if s.load_steps > MAX_LOAD_STEPS {
        return Err(FieldError::new(
            "solver.load_steps",
            format!(
                "must be at most {MAX_LOAD_STEPS} (got {}); each load step is a nonlinear solve, \
                 and a failed step is halved automatically (max_step_halvings)",
                s.load_steps
            ),
        ));
    }
    // Each halving divides the load increment by 2; past ~50 it is below f64 resolution.
    if s.max_step_halvings > MAX_STEP_HALVINGS {
        return Err(FieldError::new(
            "solver.max_step_halvings",
            format!(
                "must be at most {MAX_STEP_HALVINGS} (got {}); a load increment halved 50 times is already below 1e-15 of the load",
                s.max_step_halvings
            ),
        ));
    }
    Ok(())
}

fn flight(f: &FlightSettings) -> Result<(), FieldError> {
    if let Some(speed) = f.speed {
        if !(speed.is_finite() && speed >= 0.0) {
            return Err(FieldError::new(
                "flight.speed",
                format!("must be zero or positive (got {speed}) [m/s, forward along a2]"),
            ));
        }
        bounded("flight.speed", speed, MAX_SPEED, "m/s")?;
    }
    if let Some(rho) = f.density {
        magnitude("flight.density", rho, DENSITY_RANGE, "kg/m^3")?;
    }
    if let Some(h) = f.altitude {
        in_range("flight.altitude", h, -2000.0, 86000.0)?;
    }
    if f.density.is_none() && f.altitude.is_none() {
        return Err(FieldError::new(
            "flight.density",
            "the flight condition needs the air density, or an altitude to take it from",
        ));
    }
    if !(f.root_aoa_deg.is_finite() && f.root_aoa_deg.abs() < 90.0) {
        return Err(FieldError::new(
            "flight.root_aoa_deg",
            format!(
                "must be an angle in degrees between -90 and 90, positive nose-up (got {})",
                f.root_aoa_deg
            ),
        ));
    }
    if !(f.flight_path_deg.is_finite() && f.flight_path_deg.abs() < 90.0) {
        return Err(FieldError::new(
            "flight.flight_path_deg",
            format!(
                "must be an angle in degrees between -90 and 90, positive climbing (got {})",
                f.flight_path_deg
            ),
        ));
    }
    Ok(())
}

fn aero(prefix: &str, a: &AeroSettings) -> Result<(), FieldError> {
    let field = |k: &str| child(prefix, k);
    magnitude(&field("chord"), a.chord, (MIN_CHORD, MAX_LENGTH), "m")?;
    in_range(&field("reference_axis"), a.reference_axis, 0.0, 1.0)
        .map_err(|e| with_note(e, "(chord fraction aft of the leading edge)"))?;
    in_range(&field("aerodynamic_centre"), a.aerodynamic_centre, 0.0, 1.0)
        .map_err(|e| with_note(e, "(chord fraction aft of the leading edge)"))?;
    in_range(&field("suction_efficiency"), a.suction_efficiency, 0.0, 1.0)?;
    positive(&field("lift_slope"), a.lift_slope)?;
    bounded(&field("lift_slope"), a.lift_slope, MAX_LIFT_SLOPE, "1/rad")?;
    bounded(&field("cl0"), a.cl0, MAX_AERO_COEFFICIENT, "")?;
    if !(a.cd0.is_finite() && a.cd0 >= 0.0) {
        return Err(FieldError::new(
            field("cd0"),
            format!("must be zero or positive (got {})", a.cd0),
        ));
    }
    bounded(&field("cd0"), a.cd0, MAX_AERO_COEFFICIENT, "")?;
    bounded(&field("cm0"), a.cm0, MAX_AERO_COEFFICIENT, "")?;
    if a.inflow_states > MAX_INFLOW_STATES {
        return Err(FieldError::new(
            field("inflow_states"),
            format!(
                "must be between 0 (quasi-steady airloads, no inflow) and {MAX_INFLOW_STATES} (got {})",
                a.inflow_states
            ),
        ));
    }
    Ok(())
}

/// The error with `note` appended to its message.
fn with_note(mut e: FieldError, note: &str) -> FieldError {
    e.message = format!("{} {note}", e.message);
    e
}
