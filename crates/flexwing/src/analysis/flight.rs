//! Flight dynamics of a trimmed free-flying aircraft (theory.md §4.2, §10.1): the eigenvalues of
//! the free-free system linearised about the trim, every root classified from its eigenvector.
//!
//! Classification: each eigenvector's node displacements δû_j and rotations δφ_j = Q(ĉ_j) δĉ_j
//! (a-components) are fitted by a rigid motion t + φ × (r_j − r_ref), φ in the least-squares
//! sense (rotations weighted by a length ℓ, the radius of gyration of the node cloud). The fit's
//! share of the motion separates rigid-body (flight) modes from elastic ones; its parts separate
//! longitudinal (t along the flight direction and the lift normal, φ about the span axis a1) from
//! lateral motion, and the speed change s t·d/U from the angle-of-attack change φ1 − s t·n/U
//! separates the phugoid from the short period (§10.1). Roots that hardly move the structure are
//! aerodynamic lag (inflow); roots at |s| ≈ 0 are the neutral translations and heading, never
//! instabilities.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use num_complex::Complex64;

use crate::eigen::{eigen_near, Pencil};
use crate::error::SolveError;
use crate::modes::{describe, describe_participation};
use crate::rotation::q_matrix;
use crate::system::{Inputs, System};

/// The flight-dynamics name of a root.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightModeKind {
    /// Long-period exchange of speed and height at almost constant angle of attack.
    Phugoid,
    /// Fast, well-damped pitch and angle-of-attack motion.
    ShortPeriod,
    /// Oscillatory yaw and sideslip with roll.
    DutchRoll,
    /// Roll subsidence: the fast real lateral root.
    Roll,
    /// The slow real lateral root (bank and heading).
    Spiral,
    /// A lateral rigid-body root that is neither roll nor spiral (a split Dutch roll).
    Lateral,
    /// Elastic: mostly deformation of the structure.
    Elastic,
    /// Aerodynamic lag: mostly inflow states.
    Aero,
    /// Neutral: translation or heading (|s| ≈ 0); not an instability.
    Neutral,
}

impl FlightModeKind {
    /// The snake-case name used in reports (e.g. "short_period").
    pub fn name(self) -> &'static str {
        match self {
            Self::Phugoid => "phugoid",
            Self::ShortPeriod => "short_period",
            Self::DutchRoll => "dutch_roll",
            Self::Roll => "roll",
            Self::Spiral => "spiral",
            Self::Lateral => "lateral",
            Self::Elastic => "elastic",
            Self::Aero => "aero",
            Self::Neutral => "neutral",
        }
    }
}

/// One classified root of the trimmed aircraft.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FlightMode {
    /// What the root is.
    pub name: FlightModeKind,
    /// Eigenvalue s [1/s] (Im s ≥ 0: one of each conjugate pair).
    pub eigenvalue: Complex64,
    /// Natural frequency |s| [rad/s].
    pub frequency_rad_s: f64,
    /// Damping ratio −Re s / |s| (1 for a stable real root, −1 for an unstable one).
    pub damping_ratio: f64,
    /// Words on the eigenvector: its rigid and longitudinal shares, speed and angle-of-attack
    /// content, or the wing-mode character of an elastic root.
    pub description: String,
    /// Share of the node motion that is a rigid-body motion (0..1).
    pub rigid_fraction: f64,
    /// Share of the rigid motion that is longitudinal (0..1).
    pub longitudinal_fraction: f64,
    /// Complex eigenvector (scaled state space).
    #[serde(skip)]
    pub vector: Vec<Complex64>,
    #[serde(skip)]
    bank_dominant: bool,
}

/// Roots with |s| below this are neutral (translations and heading) [rad/s]. The zero root is
/// defective (heading in a Jordan chain with the side translation), so the Krylov search returns
/// it split into a pair ±δ with δ of the order of the square root of its backward error: up to
/// 2.7e-5 rad/s measured on the stiffened (x5) aircraft at 27.5-30 m/s, where a threshold of
/// 1e-5 called that split root the spiral (and Fig. 13 drew it). A physical root below 1e-4
/// rad/s has a time constant above 2.8 hours: neutral for any flight.
pub const NEUTRAL_ROOT: f64 = 1e-4;

/// Two neutral eigenvectors are the same motion when the second is within this (relative) of
/// the span of the first: the two halves of the split Jordan pair differ by about δ/U.
const NEUTRAL_INDEPENDENCE: f64 = 1e-3;

/// Rigid share above which a root is a flight-dynamics root.
pub const RIGID_SHARE: f64 = 0.5;

/// Structure share ([`structure_share`]) below which a stable root is an aerodynamic lag.
pub const MIN_STRUCTURE_SHARE: f64 = 0.01;

/// Smallest rigid share of a short period that couples with wing bending.
pub const COUPLED_SHORT_PERIOD_SHARE: f64 = 0.2;

/// The rigid-motion part of an eigenvector.
struct RigidFit {
    translation: Vector3<Complex64>,
    rotation: Vector3<Complex64>,
    rigid_fraction: f64,
}

/// The least-squares rigid motion (t, φ) of a perturbation of the trim state `x` (see the module
/// notes).
struct RigidFitter {
    /// Free nodes: (index of û, position relative to the reference, Q(ĉ) at trim).
    nodes: Vec<(usize, Vector3<f64>, Matrix3<f64>)>,
    length2: f64,
    normal: Matrix6<f64>,
}

impl RigidFitter {
    fn new(system: &System, x: &[f64], reference: usize) -> Self {
        let positions = system.deformed_nodes(x);
        let r_ref = positions[reference];
        let layout = system.layout();
        let nodes: Vec<_> = (0..system.n_nodes())
            .filter_map(|j| {
                let o = layout.node(j).displacement()?;
                let q = q_matrix(&system.node_state(x, j).theta);
                Some((o, positions[j] - r_ref, q))
            })
            .collect();
        let n = nodes.len().max(1) as f64;
        let length2 = (nodes.iter().map(|(_, r, _)| r.norm_squared()).sum::<f64>() / n).max(1e-6);
        // Normal equations of min Σ |t + φ×r − δu|² + ℓ² |φ − δφ|².
        let mut normal = Matrix6::zeros();
        for (_, r, _) in &nodes {
            let g = Self::basis(r, length2);
            normal += g.transpose() * g;
        }
        Self {
            nodes,
            length2,
            normal,
        }
    }

    /// The 6x6 map from (t, φ) to (δu, ℓ δφ) at relative position r.
    fn basis(r: &Vector3<f64>, length2: f64) -> Matrix6<f64> {
        let mut g = Matrix6::zeros();
        g.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        // φ × r = −r̃ φ
        let rt = crate::scalar::skew(r);
        g.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-rt));
        g.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * length2.sqrt()));
        g
    }

    fn fit(&self, v: &[Complex64]) -> RigidFit {
        let ell = self.length2.sqrt();
        let mut rhs = Vector6::<Complex64>::zeros();
        let mut total = 0.0;
        let samples: Vec<_> = self
            .nodes
            .iter()
            .map(|(o, r, q)| {
                let du = Vector3::new(v[*o], v[o + 1], v[o + 2]);
                let dc = Vector3::new(v[o + 3], v[o + 4], v[o + 5]);
                let dphi = q.map(|a| Complex64::new(a, 0.0)) * dc;
                let mut y = Vector6::<Complex64>::zeros();
                y.fixed_rows_mut::<3>(0).copy_from(&du);
                y.fixed_rows_mut::<3>(3)
                    .copy_from(&(dphi * Complex64::new(ell, 0.0)));
                (Self::basis(r, self.length2), y)
            })
            .collect();
        for (g, y) in &samples {
            rhs += g.transpose().map(|a| Complex64::new(a, 0.0)) * y;
            total += y.iter().map(|c| c.norm_sqr()).sum::<f64>();
        }
        let sol = match self.normal.try_inverse() {
            Some(inv) => inv.map(|a| Complex64::new(a, 0.0)) * rhs,
            None => Vector6::zeros(),
        };
        let mut resid = 0.0;
        for (g, y) in &samples {
            let fit = g.map(|a| Complex64::new(a, 0.0)) * sol;
            resid += (y - fit).iter().map(|c| c.norm_sqr()).sum::<f64>();
        }
        RigidFit {
            translation: sol.fixed_rows::<3>(0).into_owned(),
            rotation: sol.fixed_rows::<3>(3).into_owned(),
            rigid_fraction: if total > 0.0 {
                (1.0 - resid / total).clamp(0.0, 1.0)
            } else {
                0.0
            },
        }
    }
}

/// The roots of the trimmed aircraft nearest the origin, classified (see the module notes):
/// `count` eigenvalues of the free-free `system` (built without the trim, every control an
/// input) linearised about the trimmed state `x` at `inputs` (the trim's inputs, controls at
/// their trim values), one of each conjugate pair, sorted by |s|. `reference` is the node whose
/// motion defines the rigid-body fit (the trim reference).
pub fn flight_modes(
    system: &System,
    inputs: &Inputs,
    x: &[f64],
    reference: usize,
    count: usize,
) -> Result<Vec<FlightMode>, SolveError> {
    if system.is_trim() {
        return Err(SolveError::BadInput(
            "flight modes need the free-free system (SystemOptions::trim = false), not the trim system"
                .into(),
        ));
    }
    let pencil = Pencil::at_steady_state(system, x, inputs)?;
    // A shift just off the origin: A itself is singular (the free translations).
    let shift = Complex64::new(-0.05, 0.0);
    let pairs = eigen_near(&pencil, shift, count)?;
    let fitter = RigidFitter::new(system, x, reference);
    let speed = inputs.flight.speed().max(f64::MIN_POSITIVE);
    let d = inputs.flight.direction();
    // Lift normal: perpendicular to the flight direction in the plane of symmetry (a2-a3).
    let n = (Vector3::z() - d * d.z)
        .try_normalize(0.0)
        .unwrap_or_else(Vector3::z);
    let c = |v: &Vector3<f64>| v.map(|a| Complex64::new(a, 0.0));
    let mut out = Vec::new();
    for p in pairs
        .into_iter()
        .filter(|p| p.value.im >= -1e-9 * (1.0 + p.value.norm()))
    {
        // The flight and elastic roots, away from the shift, polished to the residual of the
        // pencil itself (theory-notes, "Own Krylov-Schur": 1e-8 otherwise on the stiff
        // aircraft); the neutral roots sit at the shift and the lag roots are many.
        let p = if p.value.norm() >= NEUTRAL_ROOT
            && structure_share(system, &p.vector) >= MIN_STRUCTURE_SHARE
        {
            crate::eigen::polish(&pencil, &p).unwrap_or(p)
        } else {
            p
        };
        let s = p.value;
        let fit = fitter.fit(&p.vector);
        let ell2 = fitter.length2;
        let (t, phi) = (fit.translation, fit.rotation);
        let lon = t.dot(&c(&d)).norm_sqr() + t.dot(&c(&n)).norm_sqr() + ell2 * phi[0].norm_sqr();
        let lat = t[0].norm_sqr() + ell2 * (phi[1].norm_sqr() + phi[2].norm_sqr());
        let longitudinal_fraction = if lon + lat > 0.0 {
            lon / (lon + lat)
        } else {
            0.0
        };
        let speed_change = (s * t.dot(&c(&d))).norm() / speed;
        let aoa_change = (phi[0] - s * t.dot(&c(&n)) / speed).norm();
        let bank = phi[1].norm();
        let bank_dominant = bank >= (s * t[0] / speed + phi[2]).norm() && bank >= phi[2].norm();
        let (name, description) = if s.norm() < NEUTRAL_ROOT {
            (
                FlightModeKind::Neutral,
                "neutral: rigid translation or heading".to_string(),
            )
        } else if s.re <= 0.0 && structure_share(system, &p.vector) < MIN_STRUCTURE_SHARE {
            (
                FlightModeKind::Aero,
                "aerodynamic lag (inflow states)".to_string(),
            )
        } else if fit.rigid_fraction < RIGID_SHARE && !oscillatory(s) && s.re < 0.0 {
            (
                FlightModeKind::Aero,
                format!(
                    "inflow lag with deformation ({:.0} % rigid-body motion)",
                    100.0 * fit.rigid_fraction
                ),
            )
        } else if fit.rigid_fraction < RIGID_SHARE {
            let m = describe(system, p.clone());
            (
                FlightModeKind::Elastic,
                format!(
                    "elastic {} ({:.0} % rigid-body motion, {:.0} % of it longitudinal)",
                    describe_participation(&m.participation),
                    100.0 * fit.rigid_fraction,
                    100.0 * longitudinal_fraction
                ),
            )
        } else if longitudinal_fraction >= 0.5 {
            let oscillatory = oscillatory(s);
            let unstable = s.re > 0.0;
            let kind = match (oscillatory || unstable, speed_change > aoa_change) {
                (true, true) => FlightModeKind::Phugoid,
                (true, false) => FlightModeKind::ShortPeriod,
                // A stable real longitudinal root beside the short period: an inflow lag that
                // carries the pitch and heave of the aircraft with it (unsteady aerodynamics).
                // An unstable one is never put aside as a lag: it is a real (divergent)
                // phugoid or short period and is named so above.
                (false, _) => FlightModeKind::Aero,
            };
            let pitch = phi[0].norm();
            let norm = (speed_change.powi(2) + aoa_change.powi(2) + pitch.powi(2))
                .sqrt()
                .max(f64::MIN_POSITIVE);
            (
                kind,
                format!(
                    "longitudinal, {:.0} % rigid: speed change {:.2}, angle of attack {:.2}, pitch {:.2}{}",
                    100.0 * fit.rigid_fraction,
                    speed_change / norm,
                    aoa_change / norm,
                    pitch / norm,
                    match (oscillatory, unstable) {
                        (true, _) => "",
                        (false, true) => " (a real root: divergent motion)",
                        (false, false) => " (inflow lag with pitch and heave)",
                    }
                ),
            )
        } else {
            let oscillatory = oscillatory(s);
            let sideslip = ((s * t[0] + phi[2] * speed) / speed).norm();
            let (bank, heading) = (phi[1].norm(), phi[2].norm());
            let norm = (sideslip.powi(2) + bank.powi(2) + heading.powi(2))
                .sqrt()
                .max(f64::MIN_POSITIVE);
            let kind = if oscillatory {
                FlightModeKind::DutchRoll
            } else {
                FlightModeKind::Lateral
            };
            (
                kind,
                format!(
                    "lateral, {:.0} % rigid: sideslip {:.2}, bank {:.2}, heading {:.2}",
                    100.0 * fit.rigid_fraction,
                    sideslip / norm,
                    bank / norm,
                    heading / norm
                ),
            )
        };
        out.push(FlightMode {
            name,
            eigenvalue: s,
            frequency_rad_s: s.norm(),
            // A neutral root has no damping to speak of (its |s| is rounding).
            damping_ratio: if name == FlightModeKind::Neutral || s.norm() == 0.0 {
                0.0
            } else {
                -s.re / s.norm()
            },
            description,
            rigid_fraction: fit.rigid_fraction,
            longitudinal_fraction,
            vector: p.vector,
            bank_dominant,
        });
    }
    // In a flexible aircraft the short period couples with wing bending and may hold less than
    // half rigid motion: then the oscillatory root with the largest rigid share among those
    // whose rigid part is longitudinal is the short period (if at least a fifth of its motion
    // is rigid).
    if first_of(&out, FlightModeKind::ShortPeriod).is_none() {
        let candidate = (0..out.len())
            .filter(|&i| {
                let m = &out[i];
                m.name == FlightModeKind::Elastic
                    && oscillatory(m.eigenvalue)
                    && m.longitudinal_fraction >= 0.5
                    && m.rigid_fraction >= COUPLED_SHORT_PERIOD_SHARE
            })
            .max_by(|&a, &b| out[a].rigid_fraction.total_cmp(&out[b].rigid_fraction));
        if let Some(i) = candidate {
            out[i].name = FlightModeKind::ShortPeriod;
            out[i].description = format!(
                "short period coupled with wing bending ({:.0} % rigid-body motion, \
                 longitudinal); {}",
                100.0 * out[i].rigid_fraction,
                out[i].description
            );
        }
    }
    // The zero root is degenerate (three translations, and heading in a Jordan chain with the
    // side translation): keep only neutral eigenvectors that are independent of the earlier
    // ones, so the list holds one entry per independent neutral motion.
    let mut basis: Vec<Vec<Complex64>> = Vec::new();
    out.retain(|m| {
        if m.name != FlightModeKind::Neutral {
            return true;
        }
        let mut v = m.vector.clone();
        let norm0 = v.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
        for b in &basis {
            let dot: Complex64 = b.iter().zip(&v).map(|(p, q)| p.conj() * q).sum();
            for (vi, bi) in v.iter_mut().zip(b) {
                *vi -= dot * bi;
            }
        }
        let norm = v.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
        if norm <= NEUTRAL_INDEPENDENCE * norm0 {
            return false;
        }
        basis.push(v.into_iter().map(|c| c / norm).collect());
        true
    });
    out.sort_by(|a, b| a.frequency_rad_s.total_cmp(&b.frequency_rad_s));
    // Complex lateral roots: the slowest is the Dutch roll; a faster one is an inflow lag
    // oscillating with the roll.
    let mut dutch_roll_seen = false;
    for m in out
        .iter_mut()
        .filter(|m| m.name == FlightModeKind::DutchRoll)
    {
        if dutch_roll_seen && m.eigenvalue.re <= 0.0 {
            m.name = FlightModeKind::Aero;
            m.description
                .push_str(" (inflow lag oscillating with roll)");
        }
        dutch_roll_seen = true;
    }
    // Real lateral roots: the slowest is the spiral; the fastest that is mostly bank is the roll
    // subsidence; the others are inflow lags that carry lateral motion.
    let real_lateral: Vec<usize> = (0..out.len())
        .filter(|&i| out[i].name == FlightModeKind::Lateral)
        .collect();
    let spiral = real_lateral
        .iter()
        .copied()
        .min_by(|&a, &b| out[a].frequency_rad_s.total_cmp(&out[b].frequency_rad_s));
    let roll = real_lateral
        .iter()
        .copied()
        .filter(|&i| Some(i) != spiral && out[i].bank_dominant)
        .max_by(|&a, &b| out[a].frequency_rad_s.total_cmp(&out[b].frequency_rad_s));
    for i in real_lateral {
        out[i].name = if Some(i) == spiral || out[i].eigenvalue.re > 0.0 {
            // Every unstable real lateral root is a spiral divergence, never a lag.
            FlightModeKind::Spiral
        } else if Some(i) == roll {
            FlightModeKind::Roll
        } else {
            out[i]
                .description
                .push_str(" (inflow lag with lateral motion)");
            FlightModeKind::Aero
        };
    }
    for m in &mut out {
        if m.name != FlightModeKind::Neutral && m.eigenvalue.re > 0.0 {
            m.description = format!("UNSTABLE: {}", m.description);
        }
    }
    Ok(out)
}

/// Share of the element velocities in (element velocities + inflow), in velocity units (the
/// element velocities δV ≈ δP/μ against the inflow states). The inflow of a rigid-body mode is of
/// the order of U times its angle of attack, which dwarfs its displacements and rotations in a
/// plain norm, so the share of [`crate::modes`]' element-motion test would call it a lag.
pub fn structure_share(system: &System, v: &[Complex64]) -> f64 {
    let layout = system.layout();
    let cs = layout.column_scale();
    let mut structure = 0.0;
    let mut air = 0.0;
    for e in 0..system.n_elements() {
        let p = layout.element(e).p();
        let mu = system.element_mass_per_length(e).max(f64::MIN_POSITIVE);
        structure += (p..p + 3)
            .map(|i| (v[i] * cs[i] / mu).norm_sqr())
            .sum::<f64>();
        if let Some(r) = layout.inflow(e) {
            air += r.map(|i| (v[i] * cs[i]).norm_sqr()).sum::<f64>();
        }
    }
    structure / (structure + air).max(f64::MIN_POSITIVE)
}

/// True if the root is a complex one (|Im s| above rounding).
fn oscillatory(s: Complex64) -> bool {
    s.im.abs() > 1e-8 * (1.0 + s.re.abs())
}

/// The first root of a kind (lowest |s|), if any.
pub fn first_of(modes: &[FlightMode], kind: FlightModeKind) -> Option<&FlightMode> {
    modes.iter().find(|m| m.name == kind)
}

/// A free-flying model ready for trim and flight dynamics: the trim system (trimmed controls as
/// unknowns) and the free-free system of the dynamics (every control an input), built once from
/// the same model, so a trimmed state is a state of both.
#[derive(Debug, Clone)]
pub struct FreeFlight {
    /// The trim system.
    pub trim_system: System,
    /// The free-free system of the dynamics about a trim.
    pub dynamics: System,
    reference: usize,
    tip: Option<(String, usize)>,
}

/// One point of a trim sweep.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrimPoint {
    /// Flight speed [m/s].
    pub speed_m_s: f64,
    /// Angle of attack of the reference (wing root) section: pitch minus flight path [deg].
    pub root_aoa_deg: f64,
    /// Deflection of the control named "elevator" [deg], if the model has one.
    pub elevator_deg: Option<f64>,
    /// The control named "thrust" [N], if the model has one.
    pub thrust_n: Option<f64>,
    /// Every control at trim, by name (rad for flaps, N for forces).
    pub controls: Vec<(String, f64)>,
    /// The named key point farthest from the reference (the wing tip of an aircraft).
    pub tip_point: Option<String>,
    /// Its displacement relative to the reference node (a) [m].
    pub tip_displacement: Option<[f64; 3]>,
    /// Newton iterations of the trim.
    pub iterations: usize,
    /// Max-norm of the final scaled residual.
    pub residual_norm: f64,
}

/// A speed at which the trim failed, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrimFailure {
    /// Flight speed [m/s].
    pub speed_m_s: f64,
    /// The error.
    pub error: String,
}

/// A trim sweep over speed: the converged points and the failures, in speed order.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrimSweep {
    /// Converged trims.
    pub points: Vec<TrimPoint>,
    /// Speeds that did not trim (the sweep goes on past them).
    pub failures: Vec<TrimFailure>,
    /// The trimmed states, one per point (scaled, trim system), for further analysis.
    #[serde(skip)]
    pub states: Vec<crate::trim::TrimSolution>,
}

impl FreeFlight {
    /// Both systems of a free-flying model (it must have a trim); `options.trim` is ignored.
    pub fn new(
        model: &crate::model::Model,
        options: &crate::system::SystemOptions,
    ) -> Result<Self, crate::error::ModelError> {
        use crate::system::SystemOptions;
        let Some(trim) = &model.trim else {
            return Err(crate::error::ModelError::BadTrim(
                "the model has no trim: flight dynamics need a free-flying model with a trim"
                    .into(),
            ));
        };
        let trim_system = System::with_options(
            model,
            &SystemOptions {
                trim: true,
                ..*options
            },
        )?;
        let dynamics = System::with_options(
            model,
            &SystemOptions {
                trim: false,
                ..*options
            },
        )?;
        let reference = trim.reference_node;
        let r0 = model.nodes[reference].position;
        let tip = model
            .nodes
            .iter()
            .enumerate()
            .filter_map(|(j, n)| Some((n.name.clone()?, j, (n.position - r0).norm())))
            .fold(None::<(String, usize, f64)>, |best, c| match best {
                Some(b) if b.2 >= c.2 - 1e-12 => Some(b),
                _ => Some(c),
            })
            .map(|(n, j, _)| (n, j));
        Ok(Self {
            trim_system,
            dynamics,
            reference,
            tip,
        })
    }

    /// The trim reference node.
    pub fn reference(&self) -> usize {
        self.reference
    }

    /// Trim at `inputs` (see [`crate::trim::trim`]).
    pub fn trim(
        &self,
        inputs: &Inputs,
        params: &crate::static_solve::SteadyParams,
        x0: Option<&[f64]>,
    ) -> Result<crate::trim::TrimSolution, SolveError> {
        crate::trim::trim(&self.trim_system, inputs, params, x0)
    }

    /// The classified roots about a trim (see [`flight_modes`]).
    pub fn flight_modes(
        &self,
        trim: &crate::trim::TrimSolution,
        count: usize,
    ) -> Result<Vec<FlightMode>, SolveError> {
        flight_modes(
            &self.dynamics,
            &trim.inputs,
            &trim.steady.x,
            self.reference,
            count,
        )
    }

    /// The report of one trim.
    pub fn point(&self, model: &crate::model::Model, t: &crate::trim::TrimSolution) -> TrimPoint {
        let named = |name: &str| model.control_by_name(name).map(|k| t.controls[k]);
        let tip_displacement = self.tip.as_ref().map(|(_, j)| {
            let u = self.trim_system.node_state(&t.steady.x, *j).u
                - self.trim_system.node_state(&t.steady.x, self.reference).u;
            [u[0], u[1], u[2]]
        });
        TrimPoint {
            speed_m_s: t.inputs.flight.speed(),
            root_aoa_deg: t.angle_of_attack.to_degrees(),
            elevator_deg: named("elevator").map(f64::to_degrees),
            thrust_n: named("thrust"),
            controls: model
                .controls
                .iter()
                .zip(&t.controls)
                .map(|(c, v)| (c.name.clone(), *v))
                .collect(),
            tip_point: self.tip.as_ref().map(|(n, _)| n.clone()),
            tip_displacement,
            iterations: t.steady.iterations,
            residual_norm: t.steady.residual_norm,
        }
    }

    /// Trim at each speed of `speeds` (increasing or not), each from the previous converged trim;
    /// a failed speed is recorded and the next starts from the last converged state.
    pub fn sweep(
        &self,
        model: &crate::model::Model,
        base: &Inputs,
        speeds: &[f64],
        params: &crate::static_solve::SteadyParams,
    ) -> TrimSweep {
        let mut out = TrimSweep {
            points: Vec::new(),
            failures: Vec::new(),
            states: Vec::new(),
        };
        let mut previous: Option<Vec<f64>> = None;
        for &u in speeds {
            let inputs = base.at_speed(u);
            let result =
                self.trim(&inputs, params, previous.as_deref())
                    .or_else(|e| match previous {
                        // A neighbour's trim may be a poor start (e.g. across a jump): retry from
                        // the rigid estimate before giving up.
                        Some(_) => self.trim(&inputs, params, None),
                        None => Err(e),
                    });
            match result {
                Ok(t) => {
                    previous = Some(t.steady.x.clone());
                    out.points.push(self.point(model, &t));
                    out.states.push(t);
                }
                Err(e) => out.failures.push(TrimFailure {
                    speed_m_s: u,
                    error: e.to_string(),
                }),
            }
        }
        out
    }
}
