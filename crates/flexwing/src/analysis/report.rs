//! What users and bindings read: serializable reports of the results, with units in the field
//! names, one-based mode numbers, unambiguous rotations and error messages as text. The CLI's
//! `--json` output is the serialisation of these types (docs in README.md).
//!
//! The result types themselves (e.g. [`SteadySolution`], [`Mode`], [`StabilityResult`]) are
//! `Serialize` too and keep everything (state vectors, eigenvectors); a report is the part a
//! user reads, computed from them without any choice of its own.

use serde::Serialize;

use crate::flutter::{Crossing, InstabilityKind, SpeedPoint, StabilityResult, VacuumMode};
use crate::model::Model;
use crate::modes::{describe_participation, Mode};
use crate::rotation::{principal, rotation_vector};
use crate::static_solve::SteadySolution;
use crate::system::System;

/// Fractions of flatwise, edgewise, torsion and axial motion of a mode (sum 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Participation {
    /// Bending out of the plane of the section's b1-b2 axes.
    pub flatwise: f64,
    /// Bending in the plane of the section.
    pub edgewise: f64,
    /// Twist about b1.
    pub torsion: f64,
    /// Stretching along b1.
    pub axial: f64,
}

impl From<[f64; 4]> for Participation {
    fn from(p: [f64; 4]) -> Self {
        Self {
            flatwise: p[0],
            edgewise: p[1],
            torsion: p[2],
            axial: p[3],
        }
    }
}

/// The displacement and rotation of a named node of a steady state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyPoint {
    /// The node's name in the deck (e.g. "tip").
    pub point: String,
    /// Node index.
    pub node: usize,
    /// Displacement (a) [m].
    pub displacement: [f64; 3],
    /// Rotation vector φ n (a) [rad], angle φ in [0, π]: the active rotation of the section.
    pub rotation_vector: [f64; 3],
    /// Wiener-Milenkovic parameters 4 tan(φ/4) n (a) in their principal range |c| ≤ 4.
    pub rotation_parameters: [f64; 3],
}

/// The support reactions at a clamped node.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reaction {
    /// Node index.
    pub node: usize,
    /// The node's name in the deck, if it has one.
    pub name: Option<String>,
    /// Force of the support on the structure (a) [N].
    pub force: [f64; 3],
    /// Moment of the support on the structure (a) [N m].
    pub moment: [f64; 3],
}

/// A converged steady state as a user reads it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticReport {
    /// Always true: a solve that did not converge returns an error, not a report.
    pub converged: bool,
    /// Newton iterations over all load increments.
    pub iterations: usize,
    /// Max-norm of the final scaled residual.
    pub residual_norm: f64,
    /// Load factors of the converged increments (ends with 1).
    pub load_path: Vec<f64>,
    /// Every named node.
    pub points: Vec<KeyPoint>,
    /// Every clamped node.
    pub reactions: Vec<Reaction>,
    /// Set if the equilibrium is statically unstable (buckled, diverged): what and where.
    pub instability: Option<String>,
}

impl StaticReport {
    /// The report of `solution`, a steady state of `system` built from `model`.
    pub fn new(model: &Model, system: &System, solution: &SteadySolution) -> Self {
        let x = &solution.x;
        let points = model
            .nodes
            .iter()
            .enumerate()
            .filter_map(|(j, n)| n.name.clone().map(|name| (name, j)))
            .map(|(point, node)| {
                let s = system.node_state(x, node);
                KeyPoint {
                    point,
                    node,
                    displacement: s.u.into(),
                    rotation_vector: rotation_vector(&s.theta).into(),
                    rotation_parameters: principal(&s.theta).into(),
                }
            })
            .collect();
        let reactions = (0..system.n_nodes())
            .filter(|&j| system.is_clamped(j))
            .map(|node| {
                let s = system.node_state(x, node);
                Reaction {
                    node,
                    name: model.nodes[node].name.clone(),
                    force: s.reaction_force.into(),
                    moment: s.reaction_moment.into(),
                }
            })
            .collect();
        Self {
            converged: true,
            iterations: solution.iterations,
            residual_norm: solution.residual_norm,
            load_path: solution.load_path.clone(),
            points,
            reactions,
            instability: solution.instability.as_ref().map(|i| i.to_string()),
        }
    }
}

/// One vibration mode as a user reads it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeReport {
    /// Mode number, from 1, in order of frequency.
    pub mode: usize,
    /// Damped frequency Im(s) [rad/s].
    pub frequency_rad_s: f64,
    /// The same in Hz.
    pub frequency_hz: f64,
    /// Eigenvalue s = [Re, Im] [1/s].
    pub eigenvalue: [f64; 2],
    /// Damping ratio −Re(s)/|s|.
    pub damping_ratio: f64,
    /// Dominant kind: flatwise, edgewise, torsion or axial.
    pub kind: &'static str,
    /// The dominant kind, and the second after a slash when it holds at least a fifth.
    pub description: String,
    /// Fractions of each kind of motion.
    pub participation: Participation,
}

impl ModeReport {
    /// The report of mode number `number` (from 1).
    pub fn new(number: usize, m: &Mode) -> Self {
        Self {
            mode: number,
            frequency_rad_s: m.frequency,
            frequency_hz: m.frequency / std::f64::consts::TAU,
            eigenvalue: [m.eigenvalue.re, m.eigenvalue.im],
            damping_ratio: -m.eigenvalue.re / m.eigenvalue.norm(),
            kind: m.kind.name(),
            description: describe_participation(&m.participation),
            participation: m.participation.into(),
        }
    }

    /// Reports of a list of modes, numbered from 1.
    pub fn list(modes: &[Mode]) -> Vec<Self> {
        modes
            .iter()
            .enumerate()
            .map(|(k, m)| Self::new(k + 1, m))
            .collect()
    }
}

/// A tracked mode of a stability sweep, in vacuo.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackedModeReport {
    /// Frequency [rad/s].
    pub frequency_rad_s: f64,
    /// Dominant kind.
    pub kind: &'static str,
    /// Dominant and second kind, e.g. "edgewise/torsion".
    pub description: String,
    /// Fractions of each kind of motion.
    pub participation: Participation,
}

impl From<&VacuumMode> for TrackedModeReport {
    fn from(m: &VacuumMode) -> Self {
        Self {
            frequency_rad_s: m.frequency,
            kind: m.kind.name(),
            description: m.describe(),
            participation: m.participation.into(),
        }
    }
}

/// A stability boundary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrossingReport {
    /// "flutter" or "divergence".
    pub kind: &'static str,
    /// Tracked mode number (from 1) of a flutter crossing.
    pub mode: Option<usize>,
    /// True if the root becomes unstable with increasing speed.
    pub onset: bool,
    /// Speed [m/s].
    pub speed_m_s: f64,
    /// Frequency at the crossing [rad/s] (0 for divergence).
    pub frequency_rad_s: f64,
    /// False if the root finding failed and the speed is the grid point after the crossing.
    pub refined: bool,
}

impl From<&Crossing> for CrossingReport {
    fn from(c: &Crossing) -> Self {
        Self {
            kind: match c.kind {
                InstabilityKind::Flutter => "flutter",
                InstabilityKind::Divergence => "divergence",
            },
            mode: c.mode.map(|m| m + 1),
            onset: c.onset,
            speed_m_s: c.speed,
            frequency_rad_s: c.frequency,
            refined: c.refined,
        }
    }
}

/// The linearised state at one speed of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedPointReport {
    /// Speed [m/s].
    pub speed: f64,
    /// Eigenvalues [Re, Im] of the tracked modes [1/s].
    pub eigenvalues: Vec<[f64; 2]>,
    /// The real eigenvalue nearest zero, if any [1/s].
    pub real_root: Option<f64>,
    /// Largest node displacement of the steady state (a) [m].
    pub max_displacement: [f64; 3],
    /// Largest element-centre displacement (a) [m] (the paper's "tip displacement").
    pub max_element_displacement: [f64; 3],
}

impl From<&SpeedPoint> for SpeedPointReport {
    fn from(p: &SpeedPoint) -> Self {
        Self {
            speed: p.speed,
            eigenvalues: p.eigenvalues.iter().map(|s| [s.re, s.im]).collect(),
            real_root: p.real_root,
            max_displacement: p.max_displacement,
            max_element_displacement: p.max_element_displacement,
        }
    }
}

/// A speed of a sweep that failed, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailureReport {
    /// Speed [m/s].
    pub speed: f64,
    /// The error message.
    pub error: String,
}

/// A stability sweep as a user reads it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityReport {
    /// The tracked modes, in vacuo.
    pub vacuum_modes: Vec<TrackedModeReport>,
    /// Flutter and divergence onsets and offsets, by speed.
    pub crossings: Vec<CrossingReport>,
    /// Every speed that succeeded.
    pub points: Vec<SpeedPointReport>,
    /// Every speed that failed.
    pub failures: Vec<FailureReport>,
    /// What the sweep could not settle (uncertain tracking, roots changing kind).
    pub warnings: Vec<String>,
    /// Why the answer is unknown (failed speeds where an instability could hide), if it is.
    pub unresolved: Option<String>,
    /// When no instability was found: the range a sweep would need.
    pub advice: Option<String>,
}

impl From<&StabilityResult> for StabilityReport {
    fn from(r: &StabilityResult) -> Self {
        Self {
            vacuum_modes: r.vacuum_modes.iter().map(Into::into).collect(),
            crossings: r.crossings.iter().map(Into::into).collect(),
            points: r.points.iter().map(Into::into).collect(),
            failures: r
                .failures
                .iter()
                .map(|(speed, e)| FailureReport {
                    speed: *speed,
                    error: e.to_string(),
                })
                .collect(),
            warnings: r.warnings.clone(),
            unresolved: r.unresolved(),
            advice: r.range_advice(),
        }
    }
}

/// A number for a message: plain when ordinary, in exponent form when very large or small.
pub fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
