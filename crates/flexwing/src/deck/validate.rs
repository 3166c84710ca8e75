//! Checks on deck values that do not need the mesh: names, coordinates, gravity, frame motion,
//! solver, flight and airfoil settings. Each check names the field it is about.

use super::de::child;
use super::schema::{AeroSettings, Deck, FlightSettings, FrameInput, GravityInput, SolverSettings};
use super::FieldError;

/// Largest number of Peters inflow states accepted per element (the inflow matrix A of
/// theory.md §5.3 is already badly conditioned at N = 6, and its coefficients grow factorially).
use crate::aero::peters::MAX_INFLOW_STATES;

/// Validate everything that [`super::mesh`] does not check while building the model.
pub(crate) fn settings(deck: &Deck) -> Result<(), FieldError> {
    for (name, p) in &deck.points {
        let field = child("points", name);
        check_name(&field, name)?;
        finite3(&field, p)?;
    }
    for name in deck.members.keys() {
        check_name(&child("members", name), name)?;
    }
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

fn gravity(g: &GravityInput) -> Result<(), FieldError> {
    positive("gravity.g", g.g)?;
    direction("gravity.direction", &g.direction)
}

fn frame(f: &FrameInput) -> Result<(), FieldError> {
    finite3("frame.velocity", &f.velocity)?;
    finite3("frame.angular_velocity", &f.angular_velocity)
}

fn solver(s: &SolverSettings) -> Result<(), FieldError> {
    if s.max_iterations == 0 {
        return Err(FieldError::new(
            "solver.max_iterations",
            "must be at least 1",
        ));
    }
    positive("solver.tolerance", s.tolerance)?;
    if s.load_steps == 0 {
        return Err(FieldError::new("solver.load_steps", "must be at least 1"));
    }
    // Each halving divides the load increment by 2; past ~50 it is below f64 resolution.
    if s.max_step_halvings > 50 {
        return Err(FieldError::new(
            "solver.max_step_halvings",
            format!(
                "must be at most 50 (got {}); a load increment halved 50 times is already below 1e-15 of the load",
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
                format!("must be zero or positive (got {speed})"),
            ));
        }
    }
    if let Some(rho) = f.density {
        positive("flight.density", rho)?;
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
                "must be an angle in degrees between -90 and 90 (got {})",
                f.root_aoa_deg
            ),
        ));
    }
    Ok(())
}

fn aero(prefix: &str, a: &AeroSettings) -> Result<(), FieldError> {
    let field = |k: &str| child(prefix, k);
    positive(&field("chord"), a.chord)?;
    in_range(&field("reference_axis"), a.reference_axis, 0.0, 1.0)?;
    in_range(&field("aerodynamic_centre"), a.aerodynamic_centre, 0.0, 1.0)?;
    in_range(&field("suction_efficiency"), a.suction_efficiency, 0.0, 1.0)?;
    positive(&field("lift_slope"), a.lift_slope)?;
    finite(&field("cl0"), a.cl0)?;
    if !(a.cd0.is_finite() && a.cd0 >= 0.0) {
        return Err(FieldError::new(
            field("cd0"),
            format!("must be zero or positive (got {})", a.cd0),
        ));
    }
    finite(&field("cm0"), a.cm0)?;
    if !(1..=MAX_INFLOW_STATES).contains(&a.inflow_states) {
        return Err(FieldError::new(
            field("inflow_states"),
            format!(
                "must be between 1 and {MAX_INFLOW_STATES} (got {})",
                a.inflow_states
            ),
        ));
    }
    Ok(())
}
