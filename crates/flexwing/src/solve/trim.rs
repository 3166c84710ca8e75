//! Trim of a free-flying model (theory.md §4.2, formulation A): the steady state in which the
//! whole structure translates rigidly with frame a, solved monolithically by Newton together
//! with the trimmed controls (thrust, elevator, a lateral control), not by an outer loop around
//! a static solve.
//!
//! The system must be built with the model's trim ([`crate::system::SystemOptions::trim`]): its
//! trimmed controls are then unknowns whose equations hold the reference node in place. The
//! attitude of the aircraft is the rotation of the structure itself; Newton starts from the
//! undeformed aircraft pitched to a strip-theory estimate of the angle of attack and continues in
//! the load factor (gravity, airloads and control forces together) when a full step fails.

use nalgebra::{Rotation3, Vector3};

use crate::error::SolveError;
use crate::rotation::rotation_vector;
use crate::static_solve::{self, SteadyParams, SteadySolution};
use crate::system::{Inputs, System};

/// A converged trim.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrimSolution {
    /// The steady state (scaled state vector, load path, iterations, residual).
    pub steady: SteadySolution,
    /// The inputs of the trimmed flight: those of the solve, with every control at its trim
    /// value (the operating point of the dynamics about this trim).
    pub inputs: Inputs,
    /// Control values at trim, in the model's order [rad for flaps, N for forces].
    pub controls: Vec<f64>,
    /// Rotation vector of the reference node's section (a-components) [rad]: the attitude of the
    /// aircraft (its first component is the pitch, nose up, for a level wing along a1).
    pub attitude: Vector3<f64>,
    /// Pitch attitude of the reference section about a1, nose up [rad].
    pub pitch: f64,
    /// Angle of attack of the reference section: pitch minus the flight-path angle [rad].
    pub angle_of_attack: f64,
}

/// Largest root angle of attack of a trim [rad] (25°): beyond it the attached-flow airloads are
/// meaningless (stall; ONERA dynamic stall is not in the trim).
pub const MAX_TRIM_ANGLE_OF_ATTACK: f64 = 25.0 * std::f64::consts::PI / 180.0;

/// Largest flap deflection of a trim [rad] (30°): the table-form flap increments are linear.
pub const MAX_FLAP_DEFLECTION: f64 = 30.0 * std::f64::consts::PI / 180.0;

/// Strip-theory estimate of the trim angle of attack [rad]: the weight over q Σ a0 S cos² of the
/// lifting elements whose lift direction is near the vertical, without camber or tail download;
/// 0 without air or lift. A start for Newton, nothing more.
pub fn estimated_angle_of_attack(system: &System, inputs: &Inputs) -> f64 {
    let f = &inputs.flight;
    let q = 0.5 * f.air_density * f.speed().powi(2);
    let up = -f.gravity.try_normalize(0.0).unwrap_or_else(Vector3::z);
    let lift: f64 = system
        .lifting_areas()
        .map(|(a0s, b3)| a0s * b3.dot(&up).max(0.0).powi(2))
        .sum();
    let weight = system.total_mass() * f.gravity.norm();
    if q * lift > 0.0 {
        (weight / (q * lift)).clamp(-0.3, 0.3)
    } else {
        0.0
    }
}

/// Trim `system` (built with the model's trim) at `inputs` (flight speed and path, density,
/// gravity; the untrimmed controls at their values). Starts from `x0` if given (e.g. the trim
/// at a neighbouring speed), else from the undeformed aircraft pitched to
/// [`estimated_angle_of_attack`] about the reference node.
///
/// A trim that does not converge is an error naming the worst unmet equation.
pub fn trim(
    system: &System,
    inputs: &Inputs,
    params: &SteadyParams,
    x0: Option<&[f64]>,
) -> Result<TrimSolution, SolveError> {
    let Some(reference) = system.trim_reference() else {
        return Err(SolveError::BadInput(
            "the system has no trim: build it from a model with a trim, with SystemOptions::trim"
                .into(),
        ));
    };
    let params = SteadyParams {
        check_stability: false,
        ..*params
    };
    let start;
    let x0 = match x0 {
        Some(x) => x,
        None => {
            let gamma = flight_path_angle(inputs);
            let alpha = estimated_angle_of_attack(system, inputs);
            let pitch = Rotation3::from_axis_angle(&Vector3::x_axis(), alpha + gamma);
            start = system.rigid_motion_state(
                inputs,
                pitch.matrix(),
                &system.node_positions()[reference],
            );
            &start
        }
    };
    let steady =
        static_solve::solve_at(system, inputs, &params, Some(x0)).map_err(|e| match e {
            SolveError::NotConverged { .. } | SolveError::SingularJacobian { .. } => {
                SolveError::TrimFailed {
                    detail: format!("{e}; {}", unmet_condition(system, inputs, &params, x0)),
                }
            }
            e => e,
        })?;
    let controls = system.control_values(&steady.x);
    let attitude = rotation_vector(&system.node_state(&steady.x, reference).theta);
    let pitch = attitude[0];
    let angle_of_attack = pitch - flight_path_angle(inputs);
    // A converged trim outside the range of the models is not an answer.
    if angle_of_attack.abs() > MAX_TRIM_ANGLE_OF_ATTACK {
        return Err(SolveError::TrimFailed {
            detail: format!(
                "Newton converged, but at a root angle of attack of {:.1} deg, beyond the \
                 ±{:.0} deg in which the attached-flow airloads hold (the aircraft cannot fly \
                 level at {:.3} m/s)",
                angle_of_attack.to_degrees(),
                MAX_TRIM_ANGLE_OF_ATTACK.to_degrees(),
                inputs.flight.speed()
            ),
        });
    }
    for (k, &v) in controls.iter().enumerate() {
        if system.control_is_flap(k) && v.abs() > MAX_FLAP_DEFLECTION {
            return Err(SolveError::TrimFailed {
                detail: format!(
                    "Newton converged, but with {} at {:.1} deg, beyond the ±{:.0} deg in which \
                     the table-form flap model holds",
                    system.control_name(k),
                    v.to_degrees(),
                    MAX_FLAP_DEFLECTION.to_degrees()
                ),
            });
        }
    }
    Ok(TrimSolution {
        inputs: Inputs {
            controls: controls.clone(),
            ..inputs.clone()
        },
        controls,
        attitude,
        pitch,
        angle_of_attack,
        steady,
    })
}

/// The worst equation after one full-load Newton attempt from `x0`, and the trimmed controls
/// there: what a failed trim could not meet.
fn unmet_condition(system: &System, inputs: &Inputs, params: &SteadyParams, x0: &[f64]) -> String {
    use crate::newton::Problem;
    let problem = static_solve::SteadyProblem::new(system, inputs.clone());
    let Ok(st) = static_solve::structure(system) else {
        return "no Jacobian structure".into();
    };
    let mut x = x0.to_vec();
    let _ = crate::newton::solve(&problem, &st, &mut x, &params.newton);
    let mut r = vec![0.0; system.len()];
    problem.residual(&x, &mut r);
    let (worst, size) =
        r.iter().enumerate().fold(
            (0, 0.0f64),
            |b, (i, v)| if v.abs() > b.1 { (i, v.abs()) } else { b },
        );
    let controls: Vec<String> = system
        .control_values(&x)
        .iter()
        .enumerate()
        .map(|(k, v)| format!("{} = {v:.4e}", system.control_name(k)))
        .collect();
    format!(
        "the worst unmet equation is that of {} (scaled residual {size:.2e}), with {}",
        system.unknown_name(worst),
        controls.join(", ")
    )
}

/// Flight-path angle of the frame velocity above the horizontal plane a1-a2 [rad].
pub fn flight_path_angle(inputs: &Inputs) -> f64 {
    let v = inputs.flight.velocity;
    v[2].atan2(v[0].hypot(v[1]))
}
