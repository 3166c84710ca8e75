//! The classical rigid-aircraft reference (theory.md §10.2): what a rigid version of a [`Model`]
//! does in steady symmetric flight, computed by hand-book methods, to check the full
//! (flexible, free-flying) solution against.
//!
//! Everything is computed from the model's **undeformed** geometry, in the level-flight axes of
//! theory.md §4.1 (a1 right, a2 forward, a3 up), with the aircraft rigid:
//!
//! 1. [`mass_properties`]: total mass, centre of gravity and inertia tensor about it, from the
//!    elements' 6x6 section mass matrices and the lumped masses.
//! 2. [`rigid_trim`]: steady level or climbing flight. Quasi-steady strip theory on every lifting
//!    element (no downwash), the whole aircraft pitched by the angle of attack α; unknowns α,
//!    elevator δ and thrust T; conditions: the force along and normal to the flight path and the
//!    pitching moment about the c.g.
//! 3. [`longitudinal`]: the stability-axis dimensional derivatives of theory.md §10.2, the 4x4
//!    longitudinal matrix in (u, α, q, ϑ), its eigenvalues, the phugoid and short period, and the
//!    closed forms (10.1)-(10.3).
//! 4. [`consistent_longitudinal`]: the linear rigid-aircraft model with exactly the full solver's
//!    quasi-steady airloads ([`crate::airloads::section_loads`] with λ0 = 0, complex-step
//!    derivatives, apparent mass in a mass matrix), about the trim of those loads
//!    ([`rigid_trim_with`], [`Airloads::QuasiSteady`]), with the beam elements' mass
//!    ([`beam_mass_properties`]): what the full free-flight analysis of a (nearly) rigid
//!    aircraft must reproduce.
//!
//! ```
//! # use flexwing::aircraft::rigid::*;
//! # fn check(model: &flexwing::Model) -> Result<(), RigidError> {
//! let flight = SteadyFlight { speed: 25.0, density: 0.0889, gravity: 9.7454, flight_path: 0.0 };
//! let setup = TrimSetup::by_name(model, "elevator", "thrust")?;
//! let trim = rigid_trim(model, &flight, &setup)?;
//! let lon = longitudinal(model, &trim, &LongitudinalOptions::default())?;
//! println!("phugoid {:.3} rad/s, zeta {:.3}", lon.phugoid.omega_n, lon.phugoid.zeta);
//! # Ok(()) }
//! ```
//!
//! Conventions. The stability axes s have s2 along the flight velocity, s3 normal to it and up,
//! s1 = a1 (right). The body (the undeformed model, frame a) is pitched nose-up by α relative to
//! s: a vector with body components `r_b` has s-components `R(α) r_b`, `R` the rotation about a1.
//! The pitch attitude relative to the horizon is ϑ = α + γ (γ the flight-path angle). In the
//! stability derivatives "x" is the position **forward** of the c.g. along the body a2 axis, and
//! Z is positive **down** (Z_α < 0), as in theory.md §10.2. "I_yy", the pitch inertia of the
//! hand-books, is the inertia about a1 through the c.g. here, `inertia_cg[(0, 0)]`.
//!
//! What is not in it: downwash, induced drag, unsteady and apparent-mass airloads (M_α̇ = 0),
//! the model's applied loads (`point_loads`, `distributed_loads`) and any control other than
//! the trimmed elevator and thrust (held at zero). The lift coefficient is `a0 α_l`; the Peters
//! loads of [`crate::airloads`] with full leading-edge suction give `a0 sin α_l` normal to the
//! air (0.27 % less at 7.25°) and put the profile drag along the chord, so a rigid trim of the
//! full code differs from this one in the third digit of α. Items 2 and 3 with
//! [`Airloads::QuasiSteady`] use those loads instead (still without the rate terms); item 4
//! adds the apparent mass, and agrees with the full solver to 2e-4 (see
//! [`consistent_longitudinal`]).
//!
//! # Against theory.md §10.2 (the aircraft of §4.1, §4.4 at 25 m/s; module tests)
//!
//! - Mass: m = 75.4 kg, c.g. 10/75.4 = 0.13263 m aft of the wing reference axis and
//!   0.25/75.4 = 3.3 mm up; I_yy = 289.031 kg m² (payload 200.880, wing 3.622, boom 25.620,
//!   horizontal tail 38.996, fin 19.913, each with its own section and μL³/12 terms).
//! - Trim: see [`rigid_trim`] (0.7938 and 27.74 N; the lift-only balance gives theory's 0.795 and
//!   27.8 N).
//! - Derivatives and modes: every quoted digit with I_yy = 289 (theory's rounded estimate; any
//!   I_yy in 288.63-289.006 does). With the exact 289.031, M_α = −7.3147, M_q = −5.8445 and the
//!   short period 5.0848 rad/s fall 0.0003-0.0005 outside the quoted −7.32, −5.85, 5.09; the
//!   rest (Z_α −79.87, Z_u −0.7796, X_u −0.01017, ζ_sp 0.8850, phugoid 0.2932 rad/s ζ 0.0835,
//!   (10.1) 5.098/0.8866, (10.2) 0.5513/0.0092, (10.3) 0.2925) match.
//! - X_u: theory's −0.0102 is `−ρU S C_D/m` with S C_D = Σ S_i c_d0,i of the wing and the
//!   horizontal tail (0.345 m²): no fin, no elevator drag ([`DragReference::HorizontalProfile`]).
//!   The trim's total drag (0.4164 m², [`DragReference::TrimTotal`]) gives −0.01227 and a phugoid
//!   damping of 0.0871.
//!
//! # Against the paper's Table 4 (phugoid 0.320 rad/s, ζ 0.0702; short period 5.47, ζ 0.910)
//!
//! Sensitivities of the 4x4 at the worked example (test `table4_sensitivities`):
//! dω_sp/dI_yy = −8.73e-3 rad/s per kg m² (ω_sp ∝ I_yy^−½), and ω_sp = 5.47 needs I_yy = 249.5
//! (−39.5 kg m², −13.7 %; the phugoid does not move: (10.3) holds M_α/M_q). dζ_ph/dC_D = +1.62
//! (C_D on S_w; +1.74 per unit c_d0 of wing and tail): ζ_ph = 0.0702 by the drag alone would
//! need C_D = 0.0025 (−76 %), so the drag is not what differs. The phugoid is set by the static
//! margin: per metre of forward c.g. shift dω_ph = +0.278 rad/s, dζ_ph = −0.226, and ω_ph = 0.320
//! needs the c.g. 0.112 m further forward (0.021 m aft of the wing axis). Table 1 gives neither
//! the c.g. nor a boom mass ("payload and tailboom: 50 kg, 200 kg m²"): without the boom's 0.8 kg
//! the c.g. is 0.080 m aft, I_yy = 263.2, and the 4x4 gives 0.306/0.0749 and 5.478/0.883.

use nalgebra::{Matrix3, Matrix4, Vector3};
use num_complex::Complex64;
use serde::Serialize;

use crate::airloads::{section_loads, AeroConstants, FlapCoefficients};
use crate::model::{ControlKind, Model};
use crate::scalar::{mat3, vec3, Scalar};

/// Why a rigid-aircraft computation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize)]
pub enum RigidError {
    /// No control of that name.
    #[error("the model has no control named \"{0}\"")]
    UnknownControl(String),
    /// A control index past the end of [`Model::controls`].
    #[error("control index {index} is out of range (the model has {count} controls)")]
    ControlOutOfRange {
        /// The index asked for.
        index: usize,
        /// How many controls the model has.
        count: usize,
    },
    /// The control has the wrong kind (a force where a flap is needed, or the reverse).
    #[error("control \"{name}\" is not a {expected}")]
    WrongControlKind {
        /// The control's name.
        name: String,
        /// The kind required: "flap" or "force".
        expected: &'static str,
    },
    /// The elevator control moves no lifting element.
    #[error("no lifting element carries a flap of control \"{0}\"")]
    FlapNotUsed(String),
    /// The model has no mass, or no lifting element.
    #[error("the model has {0}")]
    Degenerate(&'static str),
    /// Speed, density or gravity not positive and finite, or a bad thrust direction.
    #[error("bad input: {0}")]
    BadInput(String),
    /// Newton on the three trim conditions did not converge.
    #[error(
        "the rigid trim did not converge in {iterations} iterations (scaled residual \
         {residual:.3e}); last iterate alpha = {alpha:.4} rad, elevator = {elevator:.4} rad"
    )]
    NoConvergence {
        /// Iterations spent.
        iterations: usize,
        /// Max-norm of the scaled residual (forces / weight, moment / (weight x span)).
        residual: f64,
        /// Last angle of attack [rad].
        alpha: f64,
        /// Last elevator deflection [rad].
        elevator: f64,
    },
    /// The eigenvalue solver failed on the 4x4 matrix.
    #[error("the eigenvalues of the longitudinal matrix did not converge")]
    Eigenvalues,
}

// ------------------------------------------------------------------------------------------------
// 1. Mass properties
// ------------------------------------------------------------------------------------------------

/// Mass properties of the rigid (undeformed) model, a-components.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MassProperties {
    /// Total mass [kg].
    pub mass: f64,
    /// Centre of gravity, frame a [m].
    pub cg: Vector3<f64>,
    /// Inertia tensor about the c.g., a-components [kg m^2] (products of inertia with the minus
    /// sign, i.e. the matrix J with angular momentum h = J ω).
    pub inertia_cg: Matrix3<f64>,
}

impl MassProperties {
    /// Pitch inertia about the lateral axis a1 through the c.g. (the "I_yy" of theory.md §10.2).
    pub fn pitch_inertia(&self) -> f64 {
        self.inertia_cg[(0, 0)]
    }
}

/// True if `x` is positive and finite.
fn positive(x: f64) -> bool {
    x > 0.0 && x.is_finite()
}

/// Inertia tensor of a point mass `m` at `r` about the origin: m (|r|² I − r rᵀ).
fn point_inertia(m: f64, r: &Vector3<f64>) -> Matrix3<f64> {
    m * (Matrix3::identity() * r.norm_squared() - r * r.transpose())
}

/// Mass, c.g. and inertia about the c.g. of the rigid undeformed model (theory.md §2.3, §3.4).
///
/// Each element is a straight uniform bar: its section mass matrix (eq. 2.3, b-components,
/// about the reference axis, per unit length) `[[μ I, −μ ξ̃], [μ ξ̃, J_ref]]` gives the mass per
/// length μ, the mass-centre offset ξ and, with `J_cg = J_ref + μ ξ̃ ξ̃`, the rotary inertia per
/// length about the section's mass centre. Over its length L the element contributes mass μL at
/// `r_e + C^{ab} ξ`, its own inertia `L C^{ab} J_cg C^{abT} + μ L³/12 (I − b1 b1ᵀ)` (the
/// distribution along the axis b1) and the parallel-axis term of that centre. A lumped mass
/// contributes its mass at `node + offset` and its own inertia. Every element and lumped mass
/// counts, lifting or not.
pub fn mass_properties(model: &Model) -> MassProperties {
    mass_properties_with(model, true)
}

/// The mass properties as the beam elements of the full solver carry them (theory.md §3.3,
/// §3.4): one velocity per element, so each element is its mass `μL` at `r_e + C^{ab} ξ` with
/// the rotary inertia `L C^{ab} J_cg C^{abT}` only, without the `μ L³/12` of its length that
/// [`mass_properties`] adds; lumped masses are smeared rigidly into an element (exact). Mass and
/// c.g. are those of [`mass_properties`]; the inertia differs by `Σ μ L³/12 (I − b1 b1ᵀ)` (for
/// the aircraft of theory.md §4.1 with 4 boom and 2 fin elements, 0.443 kg m² of I_yy, 0.15 %).
pub fn beam_mass_properties(model: &Model) -> MassProperties {
    mass_properties_with(model, false)
}

fn mass_properties_with(model: &Model, distributed: bool) -> MassProperties {
    // (mass, centre, own inertia about its centre), all a-components.
    let mut bodies: Vec<(f64, Vector3<f64>, Matrix3<f64>)> = Vec::new();
    for el in &model.elements {
        let mm = &el.section.mass;
        let mu = mm[(0, 0)];
        let l = el.length;
        // Lower-left block μ ξ̃ (antisymmetric part, in case of round-off).
        let k = mm.fixed_view::<3, 3>(3, 0);
        let mu_xi = Vector3::new(
            0.5 * (k[(2, 1)] - k[(1, 2)]),
            0.5 * (k[(0, 2)] - k[(2, 0)]),
            0.5 * (k[(1, 0)] - k[(0, 1)]),
        );
        let xi = if mu > 0.0 {
            mu_xi / mu
        } else {
            Vector3::zeros()
        };
        let xt = xi.cross_matrix();
        let j_ref: Matrix3<f64> = mm.fixed_view::<3, 3>(3, 3).into_owned();
        let j_cg = j_ref + mu * xt * xt;
        let c = &el.c_ab;
        let b1 = c.column(0).into_owned();
        let spread = if distributed {
            mu * l.powi(3) / 12.0 * (Matrix3::identity() - b1 * b1.transpose())
        } else {
            Matrix3::zeros()
        };
        let own = l * (c * j_cg * c.transpose()) + spread;
        bodies.push((mu * l, el.midpoint + c * xi, own));
    }
    for lm in &model.lumped_masses {
        bodies.push((
            lm.mass,
            model.nodes[lm.node].position + lm.offset,
            lm.inertia,
        ));
    }
    let mass: f64 = bodies.iter().map(|b| b.0).sum();
    let cg = if mass > 0.0 {
        bodies.iter().map(|b| b.0 * b.1).sum::<Vector3<f64>>() / mass
    } else {
        Vector3::zeros()
    };
    let inertia_cg = bodies
        .iter()
        .map(|(m, r, j)| j + point_inertia(*m, &(r - cg)))
        .sum();
    MassProperties {
        mass,
        cg,
        inertia_cg,
    }
}

// ------------------------------------------------------------------------------------------------
// 2. Trim
// ------------------------------------------------------------------------------------------------

/// A steady symmetric flight condition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SteadyFlight {
    /// True air speed U [m/s].
    pub speed: f64,
    /// Air density ρ [kg/m^3].
    pub density: f64,
    /// Magnitude of the gravitational acceleration g [m/s^2].
    pub gravity: f64,
    /// Flight-path angle γ [rad], positive climbing (0 = level flight).
    pub flight_path: f64,
}

impl SteadyFlight {
    /// The model's own flight condition: speed and flight-path angle from the frame velocity
    /// (a2 forward, a3 up), its air density and |gravity|.
    pub fn from_model(model: &Model) -> Self {
        let v = model.frame.velocity;
        Self {
            speed: v.norm(),
            density: model.air_density,
            gravity: model.gravity.norm(),
            flight_path: v.z.atan2(v.y),
        }
    }

    /// Dynamic pressure q̄ = ½ ρ U² [Pa].
    pub fn dynamic_pressure(&self) -> f64 {
        0.5 * self.density * self.speed * self.speed
    }

    fn check(&self) -> Result<(), RigidError> {
        if !positive(self.speed) || !positive(self.density) || !positive(self.gravity) {
            return Err(RigidError::BadInput(format!(
                "speed {}, density {} and gravity {} must be positive and finite",
                self.speed, self.density, self.gravity
            )));
        }
        if !self.flight_path.is_finite() || self.flight_path.abs() >= 0.5 * std::f64::consts::PI {
            return Err(RigidError::BadInput(format!(
                "flight-path angle {} rad",
                self.flight_path
            )));
        }
        Ok(())
    }
}

/// Where the thrust acts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum ThrustLine {
    /// The force control of [`Model::controls`] with this index: at its node (undeformed
    /// position) along its direction. A follower force turns with the body (thrust along the
    /// body axis); a dead one keeps its direction in the level-flight axes a.
    Control(usize),
    /// Through `point` along the unit vector `direction` (body axes), turning with the body.
    Body {
        /// Point on the thrust line, frame a [m].
        point: Vector3<f64>,
        /// Direction, body axes (normalised on use).
        direction: Vector3<f64>,
    },
}

/// What the trim moves: the elevator (a flap control) and the thrust.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrimSetup {
    /// Index in [`Model::controls`] of the elevator, a [`ControlKind::Flap`] control carried by
    /// the horizontal tail. Every lifting element whose flap names it is "tail"; the other
    /// lifting elements that are not vertical are "wing".
    pub elevator: usize,
    /// Where the thrust acts. For the aircraft of theory.md §4.1 this is the force control at
    /// the wing root, along a2 (the thrust line passes 3.3 mm below the c.g.).
    pub thrust: ThrustLine,
}

impl TrimSetup {
    /// The setup from control names: `elevator` a flap control, `thrust` a force control.
    pub fn by_name(model: &Model, elevator: &str, thrust: &str) -> Result<Self, RigidError> {
        let find = |n: &str| {
            model
                .control_by_name(n)
                .ok_or_else(|| RigidError::UnknownControl(n.to_string()))
        };
        Ok(Self {
            elevator: find(elevator)?,
            thrust: ThrustLine::Control(find(thrust)?),
        })
    }
}

/// The thrust line resolved from a [`ThrustLine`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ResolvedThrust {
    /// Point of application, frame a [m].
    pub point: Vector3<f64>,
    /// Unit direction: body axes if `follows_body`, level-flight axes otherwise.
    pub direction: Vector3<f64>,
    /// True if the thrust turns with the body.
    pub follows_body: bool,
}

/// The airload law of a rigid trim (and of the linear models about it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub enum Airloads {
    /// The hand-book strip theory of [`rigid_trim`]: with the section velocity `V` (b-components)
    /// `α_l = atan2(−V3, V2)`, `q_l = ½ρ(V2² + V3²)`, lift `q_l c (a0 α_l + c_l0 + c_lδ δ)`
    /// normal to the relative air at the aerodynamic centre, drag `q_l c (c_d0 + c_dδ |δ|)`
    /// along it, moment `q_l c² (c_m0 + c_mδ δ)`; the pitch rate counts at the 3/4-chord point.
    /// No rates (no apparent mass).
    #[default]
    Strip,
    /// The loads of the full solver: [`crate::airloads::section_loads`] (theory.md eqs.
    /// 5.2-5.7) with the induced inflow λ0 = 0, i.e. the Peters airloads of a lifting element
    /// with `inflow_states = 0`. Per unit span `L_c = ρ b V2 [a0 w_3/4 + V2 (c_l0 + c_lδ δ)]`
    /// along b3 (so `q c a0 sin α cos α` in steady flight, normal to the chord), the leading-edge
    /// suction `η ρ b w_s (a0 w_s + V2 c_l)` (w_s the upwash at the suction point of the airfoil,
    /// mid-chord by default) and the profile drag `−ρ b V2² (c_d0 + c_dδ |δ|_ε)` along the chord
    /// b2, the apparent-mass lift `L_nc` and the moment `M_ref` about the reference axis with
    /// its apparent-mass part. The AeroConstants are built from each [`crate::model::Airfoil`]
    /// exactly as [`crate::system`] builds them; every flap other than the trimmed elevator is at
    /// zero. In steady flight the lift-induced part has no drag: lift `q c a0 sin α`, drag
    /// `q c c_d cos³α` (with full suction).
    QuasiSteady,
}

/// Lift, drag and pitching moment of one member at the trim.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfaceLoads {
    /// Member name.
    pub member: String,
    /// Planform area Σ chord x length of its lifting elements [m^2].
    pub area: f64,
    /// Lift: aerodynamic force normal to the flight path, up [N].
    pub lift: f64,
    /// Drag: aerodynamic force along the flight path, backwards [N].
    pub drag: f64,
    /// Aerodynamic pitching moment about the c.g., nose up [N m].
    pub moment: f64,
}

/// The rigid-aircraft trim (theory.md §10.2, the start of the flexible trim of §4.2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RigidTrim {
    /// The flight condition.
    pub flight: SteadyFlight,
    /// The controls used.
    pub setup: TrimSetup,
    /// The airload law of the trim.
    pub airloads: Airloads,
    /// The thrust line used.
    pub thrust_line: ResolvedThrust,
    /// Mass properties of the model.
    pub mass: MassProperties,
    /// Angle of attack α of the body (undeformed a2 axis) to the flight path [rad]; the angle of
    /// attack of every lifting surface of zero incidence.
    pub alpha: f64,
    /// Pitch attitude ϑ = α + γ to the horizon [rad].
    pub pitch_attitude: f64,
    /// Elevator deflection δ [rad], trailing edge down positive.
    pub elevator: f64,
    /// Thrust T [N].
    pub thrust: f64,
    /// Dynamic pressure q̄ = ½ρU² [Pa].
    pub dynamic_pressure: f64,
    /// Wing reference area S_w: planform area of the "wing" elements (lifting, not vertical,
    /// no elevator flap) [m^2].
    pub wing_area: f64,
    /// Wing lift [N].
    pub wing_lift: f64,
    /// Wing lift coefficient C_L,w = wing lift / (q̄ S_w).
    pub wing_cl: f64,
    /// Planform area of the "tail" elements (those carrying the elevator) [m^2].
    pub tail_area: f64,
    /// Lift of the tail elements [N] (theory.md §10.2 worked example: 27.8 N).
    pub tail_lift: f64,
    /// Total aerodynamic drag [N] (profile drag of every lifting element and the elevator's
    /// c_dδ |δ|; strip theory has no induced drag).
    pub drag: f64,
    /// Drag area D / q̄ [m^2].
    pub drag_area: f64,
    /// Lift, drag and moment per member (members with lifting elements).
    pub surfaces: Vec<SurfaceLoads>,
    /// Newton iterations.
    pub iterations: usize,
    /// Max-norm of the scaled residual at the solution.
    pub residual: f64,
}

/// Role of a lifting element.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Wing,
    Tail,
    Vertical,
}

/// A lifting element as a strip: its geometry in body axes and its airfoil data.
#[derive(Debug, Clone)]
struct Strip {
    member: usize,
    role: Role,
    c_ab: Matrix3<f64>,
    length: f64,
    chord: f64,
    /// Aerodynamic centre, frame a.
    ac: Vector3<f64>,
    /// Three-quarter-chord point, frame a (where the downwash of a pitch rate counts).
    three_quarter: Vector3<f64>,
    lift_slope: f64,
    cl0: f64,
    cd0: f64,
    cm0: f64,
    /// Flap increments (c_lδ, c_mδ, c_dδ) if the flap is the trimmed elevator.
    flap: Option<[f64; 3]>,
    /// (b3 · a3)²: share of the section lift slope seen in pitch (cos² of the dihedral).
    weight: f64,
    /// Element midpoint (on the beam reference axis), frame a: where the full solver's loads
    /// act.
    midpoint: Vector3<f64>,
    /// The airfoil as the full solver's airloads see it (no inflow states; the flap only if it is
    /// the trimmed elevator's).
    aero: AeroConstants,
}

impl Strip {
    fn area(&self) -> f64 {
        self.chord * self.length
    }
}

fn strips(model: &Model, elevator: usize) -> Vec<Strip> {
    model
        .elements
        .iter()
        .filter_map(|el| {
            let a = el.aero.as_ref()?;
            let b2 = el.c_ab.column(1).into_owned();
            let n = el.c_ab[(2, 2)];
            let at = |x: f64| el.midpoint + b2 * ((a.reference_axis - x) * a.chord);
            let flap = a
                .flap
                .as_ref()
                .filter(|f| f.control == elevator)
                .map(|f| [f.cl_delta, f.cm_delta, f.cd_delta]);
            // Tail: carries the elevator; wing: |b3·a3|² >= 1/2 (dihedral up to 45°).
            let role = if flap.is_some() {
                Role::Tail
            } else if n * n >= 0.5 {
                Role::Wing
            } else {
                Role::Vertical
            };
            // As crate::system builds them, with the elevator's flap only, quasi-steady.
            let mut aero = AeroConstants::of(a, 0);
            aero.flap = flap.map(|[cl_delta, cm_delta, cd_delta]| FlapCoefficients {
                cl_delta,
                cm_delta,
                cd_delta,
            });
            Some(Strip {
                midpoint: el.midpoint,
                aero,
                member: el.member,
                role,
                c_ab: el.c_ab,
                length: el.length,
                chord: a.chord,
                ac: at(a.aerodynamic_centre),
                three_quarter: at(0.75),
                lift_slope: a.lift_slope,
                cl0: a.cl0,
                cd0: a.cd0,
                cm0: a.cm0,
                flap,
                weight: n * n,
            })
        })
        .collect()
}

/// Rotation about a1 by `angle` (nose up): body components to axes pitched down by `angle`.
fn rot1(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Aerodynamic force and moment of one strip, body axes: (force, moment about `cg`, in body
/// axes). The body moves at `speed` with angle of attack `alpha` and pitch rate `q` (steady:
/// no rates), the loads by the law `law`.
#[allow(clippy::too_many_arguments)]
fn strip_loads(
    s: &Strip,
    law: Airloads,
    cg: &Vector3<f64>,
    alpha: f64,
    speed: f64,
    q: f64,
    delta: f64,
    density: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let v_body = speed * Vector3::new(0.0, alpha.cos(), -alpha.sin());
    match law {
        Airloads::Strip => strip_theory_loads(s, cg, &v_body, q, delta, density),
        Airloads::QuasiSteady => {
            let z = Vector3::zeros();
            let omega = Vector3::new(q, 0.0, 0.0);
            peters_loads(
                s,
                cg,
                density,
                &v_body,
                &omega,
                &z,
                &z,
                delta,
                PetersTerms::ALL,
            )
        }
    }
}

/// [`Airloads::Strip`] loads of one strip, body axes (force, moment about `cg`), for the c.g.
/// velocity `v_body` (body axes) and pitch rate `q`.
fn strip_theory_loads(
    s: &Strip,
    cg: &Vector3<f64>,
    v_body: &Vector3<f64>,
    q: f64,
    delta: f64,
    density: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let omega = Vector3::new(q, 0.0, 0.0);
    let v = s.c_ab.transpose() * (v_body + omega.cross(&(s.three_quarter - cg)));
    let vp2 = v.y * v.y + v.z * v.z;
    if vp2 == 0.0 {
        return (Vector3::zeros(), Vector3::zeros());
    }
    let vp = vp2.sqrt();
    let qd = 0.5 * density * vp2;
    let a_loc = (-v.z).atan2(v.y);
    let (mut cl, mut cd, mut cm) = (s.lift_slope * a_loc + s.cl0, s.cd0, s.cm0);
    if let Some([cld, cmd, cdd]) = s.flap {
        cl += cld * delta;
        cm += cmd * delta;
        cd += cdd * delta.abs();
    }
    // Relative air (b-components, in the section plane) and the lift direction normal to it.
    let w = Vector3::new(0.0, -v.y / vp, -v.z / vp);
    let l = Vector3::new(0.0, w.z, -w.y);
    let f_b = (s.length * qd * s.chord) * (cl * l + cd * w);
    let f = s.c_ab * f_b;
    let m = (s.ac - cg).cross(&f)
        + s.c_ab * Vector3::new(s.length * qd * s.chord * s.chord * cm, 0.0, 0.0);
    (f, m)
}

/// Which parts of the [`Airloads::QuasiSteady`] loads count (all of them in the full solver).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct PetersTerms {
    /// The rate terms (V̇3, Ω̇1) of L_nc and M_ref: the apparent mass.
    rates: bool,
    /// The −πρb² (b/2) V2 Ω1 of M_ref.
    rate_moment: bool,
}

impl PetersTerms {
    const ALL: Self = Self {
        rates: true,
        rate_moment: true,
    };
}

/// [`Airloads::QuasiSteady`] loads of one strip, body axes: (force, moment about `cg`), the full
/// solver's [`section_loads`] with λ0 = 0 at the element midpoint for the rigid-body motion
/// with c.g. velocity `v` and angular velocity `w` (body axes) and their rates `vd`, `wd`:
/// `V = C^{abT} (v + w × r)`, `Ω = C^{abT} w`, `V̇ = C^{abT} (v̇ + ẇ × r)`, `Ω̇ = C^{abT} ẇ`
/// (r from the c.g. to the midpoint; the rates of the B-components, theory.md §5.1). The force
/// `L C^{ab} f_B` acts at the midpoint, the moment adds `L C^{ab} m_B`.
#[allow(clippy::too_many_arguments)]
fn peters_loads<T: Scalar>(
    s: &Strip,
    cg: &Vector3<f64>,
    density: f64,
    v: &Vector3<T>,
    w: &Vector3<T>,
    vd: &Vector3<T>,
    wd: &Vector3<T>,
    delta: T,
    terms: PetersTerms,
) -> (Vector3<T>, Vector3<T>) {
    let c = mat3::<T>(&s.c_ab);
    let ct = c.transpose();
    let r = vec3::<T>(&(s.midpoint - cg));
    let vel = ct * (v + w.cross(&r));
    let omg = ct * w;
    let (veld, omgd) = if terms.rates {
        (ct * (vd + wd.cross(&r)), ct * wd)
    } else {
        (Vector3::zeros(), Vector3::zeros())
    };
    let (fb, mut mb) = section_loads(&s.aero, density, &vel, &omg, &veld, &omgd, T::zero(), delta);
    if !terms.rate_moment {
        let b = s.aero.semichord;
        mb[0] += T::of(std::f64::consts::PI * density * b * b * 0.5 * b) * vel[1] * omg[0];
    }
    let l = T::of(s.length);
    let f = c * fb * l;
    let m = r.cross(&f) + c * mb * l;
    (f, m)
}

/// Sum of the aerodynamic loads: force in stability axes, moment about the c.g. about s1 = a1.
#[derive(Debug, Clone)]
struct AeroSum {
    force: Vector3<f64>,
    moment: f64,
}

/// The aerodynamic loads of all strips, and per member (lift, drag, moment) if asked.
#[allow(clippy::too_many_arguments)]
fn aero_sum(
    strips: &[Strip],
    law: Airloads,
    cg: &Vector3<f64>,
    alpha: f64,
    speed: f64,
    q: f64,
    delta: f64,
    density: f64,
    mut per_member: Option<&mut Vec<[f64; 3]>>,
) -> AeroSum {
    let r = rot1(alpha);
    let mut force = Vector3::zeros();
    let mut moment = 0.0;
    for s in strips {
        let (f, m) = strip_loads(s, law, cg, alpha, speed, q, delta, density);
        let fs = r * f;
        // R(α) turns about a1: the a1 component of the moment is unchanged.
        force += fs;
        moment += m.x;
        if let Some(pm) = per_member.as_deref_mut() {
            let e = &mut pm[s.member];
            e[0] += fs.z;
            e[1] -= fs.y;
            e[2] += m.x;
        }
    }
    AeroSum { force, moment }
}

fn resolve_thrust(model: &Model, line: &ThrustLine) -> Result<ResolvedThrust, RigidError> {
    let (point, direction, follows_body) = match *line {
        ThrustLine::Control(i) => {
            let c = model.controls.get(i).ok_or(RigidError::ControlOutOfRange {
                index: i,
                count: model.controls.len(),
            })?;
            match c.kind {
                ControlKind::Force {
                    node,
                    direction,
                    follower,
                } => (model.nodes[node].position, direction, follower),
                ControlKind::Flap => {
                    return Err(RigidError::WrongControlKind {
                        name: c.name.clone(),
                        expected: "force",
                    })
                }
            }
        }
        ThrustLine::Body { point, direction } => (point, direction, true),
    };
    let direction = direction
        .try_normalize(1e-300)
        .filter(|d| d.iter().all(|x| x.is_finite()))
        .ok_or_else(|| RigidError::BadInput("zero or non-finite thrust direction".into()))?;
    Ok(ResolvedThrust {
        point,
        direction,
        follows_body,
    })
}

impl ResolvedThrust {
    /// Thrust force per newton in stability axes and its moment arm about the c.g. (s-axes).
    fn unit_load(&self, cg: &Vector3<f64>, alpha: f64, gamma: f64) -> (Vector3<f64>, f64) {
        let d = if self.follows_body {
            rot1(alpha) * self.direction
        } else {
            rot1(-gamma) * self.direction
        };
        let r = rot1(alpha) * (self.point - cg);
        (d, r.cross(&d).x)
    }
}

/// Everything the trim and the derivatives evaluate: the strips, the thrust and the masses.
struct Aircraft<'a> {
    strips: Vec<Strip>,
    thrust: ResolvedThrust,
    mass: &'a MassProperties,
    flight: SteadyFlight,
    law: Airloads,
}

impl Aircraft<'_> {
    /// Total force along s2, s3 (aero + thrust, no gravity) and moment about the c.g., at
    /// speed U, angle of attack α, pitch rate q, elevator δ and thrust T.
    fn loads(&self, speed: f64, alpha: f64, q: f64, delta: f64, thrust: f64) -> [f64; 3] {
        let a = aero_sum(
            &self.strips,
            self.law,
            &self.mass.cg,
            alpha,
            speed,
            q,
            delta,
            self.flight.density,
            None,
        );
        let (d, arm) = self
            .thrust
            .unit_load(&self.mass.cg, alpha, self.flight.flight_path);
        [
            a.force.y + thrust * d.y,
            a.force.z + thrust * d.z,
            a.moment + thrust * arm,
        ]
    }

    /// The three trim conditions, scaled: forces / W, moment / (W ℓ).
    fn residual(&self, x: &Vector3<f64>, length: f64) -> Vector3<f64> {
        let w = self.mass.mass * self.flight.gravity;
        let (sg, cg) = self.flight.flight_path.sin_cos();
        let l = self.loads(self.flight.speed, x[0], 0.0, x[1], x[2]);
        Vector3::new(
            (l[0] - w * sg) / w,
            (l[1] - w * cg) / w,
            l[2] / (w * length),
        )
    }
}

/// Largest distance of a node from the c.g. (the length scale of the moment condition).
fn extent(model: &Model, cg: &Vector3<f64>) -> f64 {
    model
        .nodes
        .iter()
        .map(|n| (n.position - cg).norm())
        .fold(0.0, f64::max)
        .max(1e-3)
}

/// Rigid trim in steady symmetric flight (theory.md §10.2; the starting point of §4.2).
///
/// Quasi-steady strip theory on each lifting element, in its undeformed position with the
/// aircraft pitched nose-up by α about a1: with the section velocity `V = C^{abT} v` (the
/// body's velocity `U [0, cos α, −sin α]` plus the pitch-rate term at the 3/4-chord point) the
/// local angle of attack is `α_l = atan2(−V3, V2)`, the in-plane dynamic pressure `q_l = ½ρ(V2² +
/// V3²)`; per unit span the lift `q_l c (a0 α_l + c_l0 + c_lδ δ)` acts at the aerodynamic centre,
/// normal to the relative air in the section plane, the drag `q_l c (c_d0 + c_dδ |δ|)` along it,
/// and the moment `q_l c² (c_m0 + c_mδ δ)` about b1. The flap increments count only for the
/// elevator (`setup.elevator`); other flaps are at zero. A surface with b3 = −a1 (a vertical
/// tail) sees no angle of attack and gives only drag. Incidence and dihedral enter through
/// `C^{ab}`. No downwash, no induced drag.
///
/// Thrust T acts at and along `setup.thrust`. Conditions: force along the flight path
/// `T_s2 − D − W sin γ = 0`, normal to it `L + T_s3 − W cos γ = 0`, and the pitching moment about
/// the c.g. (lift, drag, section moments and thrust). All arms are the exact ones of the pitched
/// body. Solved by Newton on (α, δ, T) with a finite-difference 3x3 Jacobian.
///
/// With the §4.4 aircraft (U = 25 m/s, 20 km, thrust at the wing root along the body a2 axis)
/// this gives α = 7.238°, δ = −9.04°, T = 11.66 N, C_L,w = 0.7938 and a tail lift of 27.74 N.
/// theory.md §10.2 quotes 0.795 and 27.8 N, the lift-only balance ([`lift_only_balance`]:
/// 0.7953, 27.77 N). C_L,w differs by the thrust tilt `T sin α` = 1.47 N, which carries 0.2 %
/// of the weight (−0.0016); the tail lift by the arms of the pitched body (+0.03 N), the elevator
/// moment c_mδ δ (+0.19 N), the drag moments of the pitched tail and the fin (−0.20 N) and the
/// thrust (−0.05 N) (module test `trim_departures_from_the_lift_only_balance`).
pub fn rigid_trim(
    model: &Model,
    flight: &SteadyFlight,
    setup: &TrimSetup,
) -> Result<RigidTrim, RigidError> {
    rigid_trim_with(model, flight, setup, Airloads::Strip)
}

/// [`rigid_trim`] with the airload law `airloads`. With [`Airloads::QuasiSteady`] this is the
/// rigid trim of the full solver's own airloads ([`crate::airloads::section_loads`], λ0 = 0):
/// the starting point of [`consistent_longitudinal`]. For the aircraft of
/// models/patil-aircraft.toml at 25 m/s it gives α = 7.26921°, δ = −9.04397°, T = 11.38068 N
/// against the full solver's 7.26895°, −9.04373°, 11.38064 N for the nearly rigid aircraft
/// (stiffness x1e4; x1e5: 7.26918°, −9.04394°, 11.38068 N); the strip law gives 7.2381°,
/// −9.0392°, 11.6600 N (module test `consistent_model_against_the_full_solver`).
pub fn rigid_trim_with(
    model: &Model,
    flight: &SteadyFlight,
    setup: &TrimSetup,
    airloads: Airloads,
) -> Result<RigidTrim, RigidError> {
    flight.check()?;
    let elev = model
        .controls
        .get(setup.elevator)
        .ok_or(RigidError::ControlOutOfRange {
            index: setup.elevator,
            count: model.controls.len(),
        })?;
    if elev.kind != ControlKind::Flap {
        return Err(RigidError::WrongControlKind {
            name: elev.name.clone(),
            expected: "flap",
        });
    }
    let mass = mass_properties(model);
    if !positive(mass.mass) {
        return Err(RigidError::Degenerate("no mass"));
    }
    let thrust_line = resolve_thrust(model, &setup.thrust)?;
    let strips = strips(model, setup.elevator);
    if strips.is_empty() {
        return Err(RigidError::Degenerate("no lifting element"));
    }
    if !strips.iter().any(|s| s.role == Role::Tail) {
        return Err(RigidError::FlapNotUsed(elev.name.clone()));
    }
    let ac = Aircraft {
        strips,
        thrust: thrust_line,
        mass: &mass,
        flight: *flight,
        law: airloads,
    };
    let qd = flight.dynamic_pressure();
    let w = mass.mass * flight.gravity;
    let length = extent(model, &mass.cg);
    // Start: the lift slope of the horizontal surfaces carries the weight, no elevator, thrust
    // = profile drag.
    let sa: f64 = ac
        .strips
        .iter()
        .map(|s| s.weight * s.area() * s.lift_slope)
        .sum();
    let scl0: f64 = ac
        .strips
        .iter()
        .map(|s| s.c_ab[(2, 2)] * s.area() * s.cl0)
        .sum();
    if !positive(sa) {
        return Err(RigidError::Degenerate(
            "no lifting surface that sees the angle of attack",
        ));
    }
    let cd0: f64 = ac.strips.iter().map(|s| s.area() * s.cd0).sum();
    let mut x = Vector3::new(
        (w * flight.flight_path.cos() / qd - scl0) / sa,
        0.0,
        qd * cd0 + w * flight.flight_path.sin(),
    );
    let tol = 1e-12;
    let mut r = ac.residual(&x, length);
    let mut iterations = 0;
    let max_iter = 50;
    while r.amax() > tol {
        if iterations == max_iter || !r.amax().is_finite() {
            return Err(RigidError::NoConvergence {
                iterations,
                residual: r.amax(),
                alpha: x[0],
                elevator: x[1],
            });
        }
        iterations += 1;
        let steps = [1e-6, 1e-6, 1e-6 * (1.0 + x[2].abs())];
        let mut jac = Matrix3::zeros();
        for (j, h) in steps.iter().enumerate() {
            let (mut xp, mut xm) = (x, x);
            xp[j] += h;
            xm[j] -= h;
            let col = (ac.residual(&xp, length) - ac.residual(&xm, length)) / (2.0 * h);
            jac.set_column(j, &col);
        }
        let dx = jac
            .lu()
            .solve(&(-r))
            .ok_or_else(|| RigidError::NoConvergence {
                iterations,
                residual: r.amax(),
                alpha: x[0],
                elevator: x[1],
            })?;
        // Halve the step until the residual decreases (the |δ| kink, large angles).
        let mut t = 1.0;
        loop {
            let xn = x + t * dx;
            let rn = ac.residual(&xn, length);
            if rn.amax() < r.amax() || t < 1e-3 {
                x = xn;
                r = rn;
                break;
            }
            t *= 0.5;
        }
    }
    let (alpha, delta, thrust) = (x[0], x[1], x[2]);
    // Indexed by element.member (room for a hand-built model whose member list is short).
    let n_members = ac.strips.iter().map(|s| s.member + 1).max().unwrap_or(0);
    let mut per_member = vec![[0.0; 3]; model.members.len().max(n_members)];
    let sum = aero_sum(
        &ac.strips,
        airloads,
        &mass.cg,
        alpha,
        flight.speed,
        0.0,
        delta,
        flight.density,
        Some(&mut per_member),
    );
    let mut area = vec![0.0; per_member.len()];
    let (mut wing_area, mut wing_lift, mut tail_area, mut tail_lift) = (0.0, 0.0, 0.0, 0.0);
    for s in &ac.strips {
        area[s.member] += s.area();
        let (f, _) = strip_loads(
            s,
            airloads,
            &mass.cg,
            alpha,
            flight.speed,
            0.0,
            delta,
            flight.density,
        );
        let lift = (rot1(alpha) * f).z;
        match s.role {
            Role::Wing => {
                wing_area += s.area();
                wing_lift += lift;
            }
            Role::Tail => {
                tail_area += s.area();
                tail_lift += lift;
            }
            Role::Vertical => {}
        }
    }
    let surfaces = per_member
        .iter()
        .enumerate()
        .filter(|(i, _)| area[*i] > 0.0)
        .map(|(i, p)| SurfaceLoads {
            member: model
                .members
                .get(i)
                .map_or_else(|| format!("member {i}"), |m| m.name.clone()),
            area: area[i],
            lift: p[0],
            drag: p[1],
            moment: p[2],
        })
        .collect();
    let drag = -sum.force.y;
    Ok(RigidTrim {
        flight: *flight,
        setup: *setup,
        airloads,
        thrust_line,
        alpha,
        pitch_attitude: alpha + flight.flight_path,
        elevator: delta,
        thrust,
        dynamic_pressure: qd,
        wing_area,
        wing_lift,
        wing_cl: if wing_area > 0.0 {
            wing_lift / (qd * wing_area)
        } else {
            f64::NAN
        },
        tail_area,
        tail_lift,
        drag,
        drag_area: drag / qd,
        surfaces,
        iterations,
        residual: r.amax(),
        mass,
    })
}

/// The lift split of the simplest trim, the one of theory.md §10.2's worked example: the wing
/// and tail lifts alone balance the weight and the pitching moment about the c.g., with their
/// arms along the body a2 axis (no drag, thrust or section moments, no flap moment, small
/// angles): `L_w + L_t = W cos γ`, `L_w x_w + L_t x_t = 0`, with `x_w`, `x_t` the lift-weighted
/// aerodynamic-centre positions forward of the c.g. of the wing and tail elements. Returns
/// (C_L,w, tail lift [N]).
pub fn lift_only_balance(model: &Model, trim: &RigidTrim) -> (f64, f64) {
    let strips = strips(model, trim.setup.elevator);
    let cg = &trim.mass.cg;
    // Lift-slope-weighted arms: a uniform angle of attack loads every strip in proportion to
    // its S a0 (the elevator adds to the tail only, whose arm is taken the same way).
    let arm = |role: Role| {
        let (sa, sax) = strips
            .iter()
            .filter(|s| s.role == role)
            .fold((0.0, 0.0), |(a, b), s| {
                let k = s.weight * s.area() * s.lift_slope;
                (a + k, b + k * (s.ac - cg).y)
            });
        sax / sa
    };
    let (xw, xt) = (arm(Role::Wing), arm(Role::Tail));
    let w = trim.mass.mass * trim.flight.gravity * trim.flight.flight_path.cos();
    let lt = -w * xw / (xt - xw);
    let lw = w - lt;
    (lw / (trim.dynamic_pressure * trim.wing_area), lt)
}

// ------------------------------------------------------------------------------------------------
// 3. Longitudinal stability
// ------------------------------------------------------------------------------------------------

/// Which drag sets X_u = −ρ U S C_D / m in the closed-form derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub enum DragReference {
    /// S C_D = Σ S_i c_d0,i over the wing and tail elements (the horizontal lifting surfaces of
    /// the sums of theory.md §10.2): profile drag only, no vertical tail, no elevator drag. This
    /// is what reproduces the worked example's X_u = −0.0102 (S C_D = 0.345 m², C_D = 0.01078
    /// on S_w = 32 m²).
    #[default]
    HorizontalProfile,
    /// S C_D = D / q̄, the total drag of the trim (all lifting elements, c_dδ |δ| of the
    /// elevator): the consistent value for constant thrust, X_u = −2 D / (m U).
    TrimTotal,
    /// A given drag area S C_D [m^2] (sensitivity studies).
    Area(f64),
}

/// How the derivatives are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum DerivativeModel {
    /// The formulas of theory.md §10.2 with x measured along the body a2 axis:
    /// `Z_α = −q̄ Σ S_i a0_i / m`, `M_α = q̄ Σ S_i a0_i x_ac,i / I_yy`,
    /// `M_q = −q̄ Σ S_i a0_i x_ac,i x_3/4,i / (U I_yy)`, `Z_u = −2 g cos γ / U`,
    /// `X_u = −ρ U S C_D / m` (constant thrust), `X_α = g cos γ` ("X_α ≈ g" of §10.2: the
    /// lift tilt, dropping −(T sin α + ∂D/∂α)/m, here 0.2 % of g), `M_u = 0` (the trimmed
    /// aerodynamic moment is zero up to the thrust-offset moment and strip-theory coefficients do
    /// not depend on speed), `M_α̇ = X_q = Z_q = 0`. Sums over the lifting elements, each
    /// weighted by (b3·a3)² (so a vertical tail drops out).
    ClosedForm {
        /// The drag in X_u.
        drag: DragReference,
    },
    /// Central differences of the loads of the trim's airload law ([`RigidTrim::airloads`]:
    /// the strip theory of [`rigid_trim`], or the full solver's of [`rigid_trim_with`]) about the
    /// trim (α, U and pitch rate q, at constant elevator and thrust): the exact derivatives of
    /// that model, with the arms of the pitched body, X_α = g cos γ + ∂(T_s2 − D)/∂α / m,
    /// X_u = −2D/(mU) (i.e. the total drag), Z_u = −2 L_aero/(mU), M_u from the thrust-offset
    /// moment, and the pitch-rate terms X_q, Z_q. M_α̇ = 0: no rate terms, so no apparent mass
    /// with [`Airloads::QuasiSteady`] either (that is [`consistent_longitudinal`]).
    StripTheory,
}

impl Default for DerivativeModel {
    fn default() -> Self {
        Self::ClosedForm {
            drag: DragReference::default(),
        }
    }
}

/// Options of [`longitudinal`]. The default reproduces theory.md §10.2.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct LongitudinalOptions {
    /// Closed forms of §10.2 (default) or exact strip-theory derivatives.
    pub derivatives: DerivativeModel,
    /// Mass properties to use instead of the trim's (sensitivity to I_yy or the c.g.); the
    /// trim itself (its drag, thrust and α) is not recomputed.
    pub mass: Option<MassProperties>,
}

impl LongitudinalOptions {
    /// The default options with the pitch inertia I_yy replaced by `pitch_inertia` [kg m^2].
    pub fn with_pitch_inertia(trim: &RigidTrim, pitch_inertia: f64) -> Self {
        let mut mass = trim.mass.clone();
        mass.inertia_cg[(0, 0)] = pitch_inertia;
        Self {
            mass: Some(mass),
            ..Self::default()
        }
    }
}

/// Stability-axis dimensional derivatives (per unit mass or pitch inertia), theory.md §10.2.
/// Z is positive down, x forward of the c.g.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Derivatives {
    /// X_u [1/s].
    pub x_u: f64,
    /// X_α [m/s^2].
    pub x_alpha: f64,
    /// X_q [m/s].
    pub x_q: f64,
    /// Z_u [1/s].
    pub z_u: f64,
    /// Z_α [m/s^2].
    pub z_alpha: f64,
    /// Z_q [m/s].
    pub z_q: f64,
    /// M_u [1/(m s)].
    pub m_u: f64,
    /// M_α [1/s^2].
    pub m_alpha: f64,
    /// M_α̇ [1/s] (0 in quasi-steady strip theory).
    pub m_alpha_dot: f64,
    /// M_q [1/s].
    pub m_q: f64,
}

/// Natural frequency and damping ratio of a mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeEstimate {
    /// Natural frequency ω_n [rad/s].
    pub omega_n: f64,
    /// Damping ratio ζ.
    pub zeta: f64,
}

/// A pair of roots of the 4x4 matrix (a complex pair, or two real roots).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModePair {
    /// The two roots s [1/s].
    pub roots: [Complex64; 2],
    /// ω_n = √|s1 s2| (= |s| for a complex pair) [rad/s].
    pub omega_n: f64,
    /// ζ = −Re(s1 + s2) / (2 ω_n) (= −Re s / |s| for a complex pair; > 1 for two stable real
    /// roots).
    pub zeta: f64,
}

impl ModePair {
    fn new(a: Complex64, b: Complex64) -> Self {
        let omega_n = (a * b).norm().sqrt();
        Self {
            roots: [a, b],
            omega_n,
            zeta: -(a + b).re / (2.0 * omega_n),
        }
    }
}

/// The closed forms of theory.md (10.1)-(10.3) from the same derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ClosedForms {
    /// Short-period approximation (10.1): ω = √(Z_α M_q / U − M_α),
    /// ζ = −(M_q + Z_α/U + M_α̇) / (2ω).
    pub short_period: ModeEstimate,
    /// Lanchester's phugoid (10.2): ω = √(−g Z_u / U), ζ = −X_u / (2ω).
    pub lanchester_phugoid: ModeEstimate,
    /// Refined three-degree-of-freedom phugoid frequency (10.3):
    /// ω² = g (Z_α M_u − M_α Z_u) / (U M_α − Z_α M_q) [rad/s].
    pub refined_phugoid_omega: f64,
}

/// The rigid aircraft's longitudinal dynamics about a trim (theory.md §10.2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Longitudinal {
    /// How the derivatives were obtained.
    pub model: DerivativeModel,
    /// Flight speed U [m/s].
    pub speed: f64,
    /// Gravity g [m/s^2].
    pub gravity: f64,
    /// Mass m [kg].
    pub mass: f64,
    /// Pitch inertia I_yy about the c.g. [kg m^2].
    pub pitch_inertia: f64,
    /// Wing reference area S_w [m^2].
    pub wing_area: f64,
    /// Drag area S C_D of X_u [m^2] (for [`DerivativeModel::StripTheory`]: −m X_u / (ρU)).
    pub drag_area: f64,
    /// C_D = drag_area / S_w.
    pub drag_coefficient: f64,
    /// The dimensional derivatives.
    pub derivatives: Derivatives,
    /// The 4x4 matrix A of ẋ = A x, x = (u, α, q, ϑ): in level flight with X_q = Z_q = M_α̇ = 0
    /// it is theory.md §10.2's `[[X_u, X_α, 0, −g], [Z_u/U, Z_α/U, 1, 0], [0, M_α, M_q, 0],
    /// [0, 0, 1, 0]]` (plus M_u). In general row 1 is `[X_u, X_α, X_q, −g cos γ]`, row 2
    /// `[Z_u/U, (Z_α + g sin γ)/U, 1 + Z_q/U, −g sin γ/U]`, row 3 `[M_u, M_α, M_q, 0]` plus
    /// M_α̇ times row 2.
    pub matrix: Matrix4<f64>,
    /// Its eigenvalues, sorted by |s|.
    pub eigenvalues: Vec<Complex64>,
    /// The phugoid: the pair of eigenvalues of smaller |s|.
    pub phugoid: ModePair,
    /// The short period: the pair of larger |s|.
    pub short_period: ModePair,
    /// The closed forms (10.1)-(10.3).
    pub closed_form: ClosedForms,
}

/// The 4x4 matrix of ẋ = A x, x = (u, α, q, ϑ), from the derivatives (see
/// [`Longitudinal::matrix`]).
pub fn longitudinal_matrix(
    d: &Derivatives,
    speed: f64,
    gravity: f64,
    flight_path: f64,
) -> Matrix4<f64> {
    let (sg, cg) = flight_path.sin_cos();
    let u = speed;
    let mut a = Matrix4::new(
        d.x_u,
        d.x_alpha,
        d.x_q,
        -gravity * cg,
        d.z_u / u,
        (d.z_alpha + gravity * sg) / u,
        1.0 + d.z_q / u,
        -gravity * sg / u,
        d.m_u,
        d.m_alpha,
        d.m_q,
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
    );
    let row1 = a.row(1).into_owned();
    let mut row2 = a.row_mut(2);
    row2 += d.m_alpha_dot * row1;
    a
}

/// Eigenvalues of a 4x4 matrix sorted by |s| (then by imaginary part), split into the lower pair
/// (phugoid) and the upper pair (short period).
pub fn longitudinal_modes(
    a: &Matrix4<f64>,
) -> Result<(Vec<Complex64>, ModePair, ModePair), RigidError> {
    let m = faer::Mat::<f64>::from_fn(4, 4, |i, j| a[(i, j)]);
    let mut ev: Vec<Complex64> = m
        .eigenvalues()
        .map_err(|_| RigidError::Eigenvalues)?
        .into_iter()
        .map(|z| Complex64::new(z.re, z.im))
        .collect();
    if ev.len() != 4 || ev.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
        return Err(RigidError::Eigenvalues);
    }
    ev.sort_by(|x, y| x.norm().total_cmp(&y.norm()).then(x.im.total_cmp(&y.im)));
    let ph = ModePair::new(ev[0], ev[1]);
    let sp = ModePair::new(ev[2], ev[3]);
    Ok((ev, ph, sp))
}

/// Closed forms (10.1)-(10.3) from the derivatives.
pub fn closed_forms(d: &Derivatives, speed: f64, gravity: f64) -> ClosedForms {
    let u = speed;
    let w_sp = (d.z_alpha * d.m_q / u - d.m_alpha).sqrt();
    let w_ph = (-gravity * d.z_u / u).sqrt();
    ClosedForms {
        short_period: ModeEstimate {
            omega_n: w_sp,
            zeta: -(d.m_q + d.z_alpha / u + d.m_alpha_dot) / (2.0 * w_sp),
        },
        lanchester_phugoid: ModeEstimate {
            omega_n: w_ph,
            zeta: -d.x_u / (2.0 * w_ph),
        },
        refined_phugoid_omega: (gravity * (d.z_alpha * d.m_u - d.m_alpha * d.z_u)
            / (u * d.m_alpha - d.z_alpha * d.m_q))
            .sqrt(),
    }
}

/// Longitudinal stability of the rigid aircraft about `trim` (theory.md §10.2): derivatives,
/// the 4x4 matrix, its phugoid and short period, and the closed forms (10.1)-(10.3).
///
/// With the default options and the §4.4 aircraft at 25 m/s this reproduces theory.md §10.2:
/// Z_α = −79.9, M_α = −7.32, M_q = −5.85, Z_u = −0.780, X_u = −0.0102; short period 5.09 rad/s,
/// ζ 0.885; phugoid 0.293 rad/s, ζ 0.084 (module tests).
pub fn longitudinal(
    model: &Model,
    trim: &RigidTrim,
    options: &LongitudinalOptions,
) -> Result<Longitudinal, RigidError> {
    let mass = options.mass.as_ref().unwrap_or(&trim.mass);
    let fl = trim.flight;
    let (u, g, rho, gam) = (fl.speed, fl.gravity, fl.density, fl.flight_path);
    let m = mass.mass;
    let iyy = mass.pitch_inertia();
    if !positive(m) || !positive(iyy) {
        return Err(RigidError::Degenerate("no mass or no pitch inertia"));
    }
    let strips = strips(model, trim.setup.elevator);
    let qd = fl.dynamic_pressure();
    let (d, drag_area) = match options.derivatives {
        DerivativeModel::ClosedForm { drag } => {
            let cg = &mass.cg;
            let (mut sa, mut sax, mut saxx) = (0.0, 0.0, 0.0);
            for s in &strips {
                let k = s.weight * s.area() * s.lift_slope;
                let (xac, x34) = ((s.ac - cg).y, (s.three_quarter - cg).y);
                sa += k;
                sax += k * xac;
                saxx += k * xac * x34;
            }
            let drag_area = match drag {
                DragReference::HorizontalProfile => strips
                    .iter()
                    .filter(|s| s.role != Role::Vertical)
                    .map(|s| s.area() * s.cd0)
                    .sum(),
                DragReference::TrimTotal => trim.drag_area,
                DragReference::Area(a) => a,
            };
            (
                Derivatives {
                    x_u: -rho * u * drag_area / m,
                    x_alpha: g * gam.cos(),
                    x_q: 0.0,
                    z_u: -2.0 * g * gam.cos() / u,
                    z_alpha: -qd * sa / m,
                    z_q: 0.0,
                    m_u: 0.0,
                    m_alpha: qd * sax / iyy,
                    m_alpha_dot: 0.0,
                    m_q: -qd * saxx / (u * iyy),
                },
                drag_area,
            )
        }
        DerivativeModel::StripTheory => {
            let ac = Aircraft {
                strips,
                thrust: trim.thrust_line,
                mass,
                flight: fl,
                law: trim.airloads,
            };
            let (a0, de, t) = (trim.alpha, trim.elevator, trim.thrust);
            let diff = |f: &dyn Fn(f64) -> [f64; 3], x: f64, h: f64| {
                let (p, n) = (f(x + h), f(x - h));
                [0, 1, 2].map(|i| (p[i] - n[i]) / (2.0 * h))
            };
            let du = diff(&|s| ac.loads(s, a0, 0.0, de, t), u, 1e-5 * u);
            let da = diff(&|a| ac.loads(u, a, 0.0, de, t), a0, 1e-6);
            let dq = diff(&|q| ac.loads(u, a0, q, de, t), 0.0, 1e-6);
            let d = Derivatives {
                x_u: du[0] / m,
                x_alpha: da[0] / m + g * gam.cos(),
                x_q: dq[0] / m,
                z_u: -du[1] / m,
                z_alpha: -da[1] / m,
                z_q: -dq[1] / m,
                m_u: du[2] / iyy,
                m_alpha: da[2] / iyy,
                m_alpha_dot: 0.0,
                m_q: dq[2] / iyy,
            };
            (d, -m * d.x_u / (rho * u))
        }
    };
    let matrix = longitudinal_matrix(&d, u, g, gam);
    let (eigenvalues, phugoid, short_period) = longitudinal_modes(&matrix)?;
    Ok(Longitudinal {
        model: options.derivatives,
        speed: u,
        gravity: g,
        mass: m,
        pitch_inertia: iyy,
        wing_area: trim.wing_area,
        drag_area,
        drag_coefficient: drag_area / trim.wing_area,
        derivatives: d,
        matrix,
        eigenvalues,
        phugoid,
        short_period,
        closed_form: closed_forms(&d, u, g),
    })
}

// ------------------------------------------------------------------------------------------------
// 4. The consistent linear model: the full solver's airloads on the rigid aircraft
// ------------------------------------------------------------------------------------------------

/// Options of [`consistent_longitudinal`]. The default is the physics of the full solver.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConsistentOptions {
    /// The apparent mass: the rate terms of `L_nc` (eq. 5.4), `−πρb² (V̇3 + d Ω̇1)`, and of
    /// `M_ref` (eq. 5.5), `−πρb² (d V̇3 + (b²/8 + d²) Ω̇1)`, i.e. the aerodynamic part of the
    /// mass matrix. Default true. Only [`Airloads::QuasiSteady`] has them.
    pub apparent_mass: bool,
    /// The `−πρb² (b/2) V2 Ω1` of `M_ref` (eq. 5.5), a pitch-rate damping of each section (the
    /// non-circulatory part of Theodorsen's moment that is not an acceleration). Default true.
    pub apparent_mass_damping: bool,
    /// Mass properties; `None`: [`beam_mass_properties`], the full solver's (the elements
    /// without their `μL³/12`). The trim is not recomputed.
    pub mass: Option<MassProperties>,
}

impl Default for ConsistentOptions {
    fn default() -> Self {
        Self {
            apparent_mass: true,
            apparent_mass_damping: true,
            mass: None,
        }
    }
}

/// Dimensional derivatives of the aerodynamic loads of the rigid aircraft (sum over the lifting
/// elements): rows the force along the body a2 axis (forward) and a3 (up) [N] and the moment
/// about a1 through the c.g. (nose up) [N m]; columns the body-axis c.g. velocity
/// perturbations u (along a2), w (along a3, up) and the pitch rate q.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AeroDerivatives {
    /// With respect to (u, w, q) [N s/m, N s/m, N s; N s, N s, N m s].
    pub state: Matrix3<f64>,
    /// With respect to the rates (u̇, ẇ, q̇): minus the apparent mass [kg, kg m; kg m, kg m²].
    pub rate: Matrix3<f64>,
}

/// The consistent linear longitudinal model of the rigid aircraft about a trim: rigid-body
/// equations in body axes with the full solver's airloads, `E ẋ = A x`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConsistentLongitudinal {
    /// The airload law (that of the trim).
    pub airloads: Airloads,
    /// The options used.
    pub options: ConsistentOptions,
    /// Flight speed U [m/s].
    pub speed: f64,
    /// Gravity g [m/s^2].
    pub gravity: f64,
    /// Mass m [kg].
    pub mass: f64,
    /// Pitch inertia I_yy about the c.g. [kg m^2].
    pub pitch_inertia: f64,
    /// The aerodynamic derivatives.
    pub aero: AeroDerivatives,
    /// E of `E ẋ = A x`, state x = (u, w, q, ϑ): u, w the perturbations of the c.g. velocity
    /// along the body a2 (forward) and a3 (up) axes [m/s], q the pitch rate about a1 (nose up)
    /// [rad/s], ϑ the pitch attitude [rad]. `diag(m, m, I_yy, 1)` minus the rate derivatives
    /// of the aerodynamic loads (the apparent mass) in the upper 3x3.
    pub mass_matrix: Matrix4<f64>,
    /// A of `E ẋ = A x`: the aerodynamic state derivatives plus the rigid-body terms (the
    /// `ω × v` of the body axes, gravity `−m g (cos ϑ, −sin ϑ)` per radian of ϑ, a dead thrust's
    /// turn), and `ϑ̇ = q`.
    pub stiffness_matrix: Matrix4<f64>,
    /// `E⁻¹ A`.
    pub matrix: Matrix4<f64>,
    /// Its eigenvalues (those of `det(A − s E) = 0`), sorted by |s|.
    pub eigenvalues: Vec<Complex64>,
    /// The phugoid: the pair of smaller |s|.
    pub phugoid: ModePair,
    /// The short period: the pair of larger |s|.
    pub short_period: ModePair,
}

/// The rigid-body residual `f(x, ẋ) − M ẋ` of the four longitudinal equations in body axes:
/// force along a2, a3, moment about a1 through the c.g., and `q − ϑ̇`; `x = (v2, v3, q, ϑ)` the
/// c.g. velocity (body axes), pitch rate and attitude, `aero` the aerodynamic (force, moment).
#[allow(clippy::too_many_arguments)]
fn body_residual<T: Scalar>(
    aero: &(Vector3<T>, Vector3<T>),
    x: &[T; 4],
    xd: &[T; 4],
    mass: &MassProperties,
    gravity: f64,
    thrust_line: &ResolvedThrust,
    thrust: f64,
) -> [T; 4] {
    let (m, iyy) = (T::of(mass.mass), T::of(mass.pitch_inertia()));
    let (v2, v3, q, th) = (x[0], x[1], x[2], x[3]);
    let (s, c) = (th.sin(), th.cos());
    let d = thrust_line.direction.map(T::of);
    // Body components of the thrust direction: a follower turns with the body, a dead force
    // keeps its level-flight-axes direction (body = R(ϑ)ᵀ level).
    let db = if thrust_line.follows_body {
        d
    } else {
        Vector3::new(d[0], c * d[1] + s * d[2], -s * d[1] + c * d[2])
    };
    let r = vec3::<T>(&(thrust_line.point - mass.cg));
    let t = T::of(thrust);
    let arm = r[1] * db[2] - r[2] * db[1];
    let g = T::of(gravity);
    [
        aero.0[1] + t * db[1] - m * g * s - m * (xd[0] - q * v3),
        aero.0[2] + t * db[2] - m * g * c - m * (xd[1] + q * v2),
        aero.1[0] + t * arm - iyy * xd[2],
        q - xd[3],
    ]
}

/// The consistent linear longitudinal model of the rigid aircraft about `trim` (theory.md
/// §10.2, with the loads of the full solver): the rigid-body equations in body axes about the
/// c.g., `m (v̇ + ω × v) = F_aero + T + m g`, `I_yy q̇ = M_aero + M_T`, `ϑ̇ = q`, linearised about
/// the trim (constant elevator and thrust), with the airloads of the trim's law summed over the
/// lifting elements at their undeformed midpoints.
///
/// With [`Airloads::QuasiSteady`] (a trim by [`rigid_trim_with`]) every element's loads are
/// [`crate::airloads::section_loads`], the function the full solver uses, with λ0 = 0 and the
/// velocities, angular velocity and their rates of a rigid-body perturbation (u, w, q, ϑ and
/// their rates) of the trimmed aircraft (see [`Airloads::QuasiSteady`]); their derivatives are
/// taken by complex step, so the model has exactly the full solver's quasi-steady physics on a
/// rigid structure: the lift `a0 w_3/4 V2` through the B-frame components, the suction and the
/// profile drag along the chord, the flap terms at the trim deflection, the apparent mass
/// (L_nc, the rate terms of M_ref) in the mass matrix E, the `(b/2) V2 Ω1` moment, the thrust
/// along the body. With [`Airloads::Strip`] (a trim by [`rigid_trim`]) the strip loads by
/// central differences, no rate terms: the eigenvalues are then those of [`longitudinal`] with
/// [`DerivativeModel::StripTheory`] (the same model in other axes).
///
/// The eigenvalues solve `det(A − s E) = 0` (`E⁻¹ A`, 4x4).
///
/// For the Patil aircraft (models/patil-aircraft.toml, 25 m/s) this gives the phugoid
/// s = −0.025556 ± 0.296917i (0.29802 rad/s, ζ 0.08575) and the short period
/// s = −4.380907 ± 2.078049i (4.84878 rad/s, ζ 0.90351). The full solver with quasi-steady
/// airloads (`inflow_states = 0`) gives −0.025553 ± 0.296929i and −4.381355 ± 2.078015i for the
/// nearly rigid aircraft (stiffness x1e4), −0.025556 ± 0.296918i and −4.380952 ± 2.078045i at
/// x1e5: it converges to this model as the structure stiffens (the differences fall as
/// 1/stiffness). What each term does (module test `consistent_model_against_the_full_solver`;
/// ω_ph, ζ_ph, ω_sp, ζ_sp):
///
/// | model | ω_ph | ζ_ph | ω_sp | ζ_sp |
/// |---|---|---|---|---|
/// | §10.2 closed forms ([`longitudinal`] default) | 0.2932 | 0.0835 | 5.0848 | 0.8850 |
/// | exact strip derivatives ([`DerivativeModel::StripTheory`]) | 0.2974 | 0.0829 | 5.0054 | 0.8983 |
/// | full solver's loads, no rate terms, `μL³/12` in I_yy | 0.2989 | 0.0855 | 4.9770 | 0.8971 |
/// | + the beam elements' I_yy (288.589, not 289.032) | 0.2989 | 0.0855 | 4.9808 | 0.8973 |
/// | + the `(b/2) V2 Ω1` moment | 0.2980 | 0.0864 | 4.9959 | 0.8994 |
/// | + the apparent mass: this model | 0.2980 | 0.0858 | 4.8488 | 0.9035 |
/// | full solver, stiffness x1e4 | 0.2980 | 0.0857 | 4.8492 | 0.9035 |
///
/// Of the apparent mass (E − diag(m, m, I_yy, 1)): heave `−∂F3/∂ẇ` = 2.322 kg (wing and tail
/// πρb² per span) alone takes ω_sp from 4.996 to 4.920, the pitch `−∂M/∂q̇` = 8.608 kg m²
/// (mostly the tail's 0.087 kg at its 9.9 m arm) alone to 4.924, the coupling (−0.565 kg m)
/// nothing. The suction point matters for the phugoid damping through X_q: at the 3/4 chord
/// instead of mid-chord ζ_ph is 0.0828.
pub fn consistent_longitudinal(
    model: &Model,
    trim: &RigidTrim,
    options: &ConsistentOptions,
) -> Result<ConsistentLongitudinal, RigidError> {
    let mass = options
        .mass
        .clone()
        .unwrap_or_else(|| beam_mass_properties(model));
    if !positive(mass.mass) || !positive(mass.pitch_inertia()) {
        return Err(RigidError::Degenerate("no mass or no pitch inertia"));
    }
    let fl = trim.flight;
    let (u, g, rho) = (fl.speed, fl.gravity, fl.density);
    let strips = strips(model, trim.setup.elevator);
    let cg = mass.cg;
    let (alpha, delta, thrust) = (trim.alpha, trim.elevator, trim.thrust);
    // Trim point: y = (v2, v3, q, ϑ, v̇2, v̇3, q̇, ϑ̇).
    let mut y0 = [0.0; 8];
    y0[0] = u * alpha.cos();
    y0[1] = -u * alpha.sin();
    y0[3] = trim.pitch_attitude;
    let terms = PetersTerms {
        rates: options.apparent_mass,
        rate_moment: options.apparent_mass_damping,
    };
    let split = |y: &[f64; 8]| ([y[0], y[1], y[2], y[3]], [y[4], y[5], y[6], y[7]]);
    // ∂R/∂y (4 x 8) and the aerodynamic part (3 x 6).
    let mut jac = nalgebra::SMatrix::<f64, 4, 8>::zeros();
    let mut jac_aero = nalgebra::SMatrix::<f64, 3, 6>::zeros();
    match trim.airloads {
        Airloads::QuasiSteady => {
            let h = 1e-30;
            for j in 0..8 {
                let mut y = y0.map(|v| Complex64::new(v, 0.0));
                y[j].im = h;
                let v = Vector3::new(Complex64::new(0.0, 0.0), y[0], y[1]);
                let w = Vector3::new(y[2], Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
                let vd = Vector3::new(Complex64::new(0.0, 0.0), y[4], y[5]);
                let wd = Vector3::new(y[6], Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
                let mut aero = (Vector3::zeros(), Vector3::zeros());
                for s in &strips {
                    let (f, m) = peters_loads(
                        s,
                        &cg,
                        rho,
                        &v,
                        &w,
                        &vd,
                        &wd,
                        Complex64::new(delta, 0.0),
                        terms,
                    );
                    aero.0 += f;
                    aero.1 += m;
                }
                let x = [y[0], y[1], y[2], y[3]];
                let xd = [y[4], y[5], y[6], y[7]];
                let r = body_residual(&aero, &x, &xd, &mass, g, &trim.thrust_line, thrust);
                for i in 0..4 {
                    jac[(i, j)] = r[i].im / h;
                }
                if j != 3 && j != 7 {
                    let k = if j < 3 { j } else { j - 1 };
                    for (i, val) in [aero.0[1], aero.0[2], aero.1[0]].iter().enumerate() {
                        jac_aero[(i, k)] = val.im / h;
                    }
                }
            }
        }
        Airloads::Strip => {
            let aero_at = |y: &[f64; 8]| {
                let v = Vector3::new(0.0, y[0], y[1]);
                strips
                    .iter()
                    .fold((Vector3::zeros(), Vector3::zeros()), |(fa, ma), s| {
                        let (f, m) = strip_theory_loads(s, &cg, &v, y[2], delta, rho);
                        (fa + f, ma + m)
                    })
            };
            let eval = |y: &[f64; 8]| {
                let (x, xd) = split(y);
                let aero = aero_at(y);
                (
                    body_residual(&aero, &x, &xd, &mass, g, &trim.thrust_line, thrust),
                    [aero.0[1], aero.0[2], aero.1[0]],
                )
            };
            for j in 0..8 {
                let h = if j < 2 { 1e-6 * u } else { 1e-6 };
                let (mut yp, mut ym) = (y0, y0);
                yp[j] += h;
                ym[j] -= h;
                let ((rp, ap), (rm, am)) = (eval(&yp), eval(&ym));
                for i in 0..4 {
                    jac[(i, j)] = (rp[i] - rm[i]) / (2.0 * h);
                }
                if j < 3 {
                    for i in 0..3 {
                        jac_aero[(i, j)] = (ap[i] - am[i]) / (2.0 * h);
                    }
                }
            }
        }
    }
    let stiffness_matrix: Matrix4<f64> = jac.fixed_view::<4, 4>(0, 0).into_owned();
    let mass_matrix: Matrix4<f64> = -jac.fixed_view::<4, 4>(0, 4).into_owned();
    let matrix = mass_matrix
        .try_inverse()
        .ok_or(RigidError::Degenerate("a singular mass matrix"))?
        * stiffness_matrix;
    let (eigenvalues, phugoid, short_period) = longitudinal_modes(&matrix)?;
    Ok(ConsistentLongitudinal {
        airloads: trim.airloads,
        options: options.clone(),
        speed: u,
        gravity: g,
        mass: mass.mass,
        pitch_inertia: mass.pitch_inertia(),
        aero: AeroDerivatives {
            state: jac_aero.fixed_view::<3, 3>(0, 0).into_owned(),
            rate: jac_aero.fixed_view::<3, 3>(0, 3).into_owned(),
        },
        mass_matrix,
        stiffness_matrix,
        matrix,
        eigenvalues,
        phugoid,
        short_period,
    })
}

/// The classical checks of a free-flying model at one flight condition, from its own rigid
/// trims (theory.md §10.2): the strip-theory trim with its derivatives and 4x4, and the
/// quasi-steady trim with the rigid-body model of the same section loads and apparent mass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassicalCheck {
    /// The strip-theory trim ([`rigid_trim`]).
    pub strip_trim: RigidTrim,
    /// Its derivatives and 4x4 longitudinal model ([`longitudinal`], default options).
    pub longitudinal: Longitudinal,
    /// The trim with the full solver's quasi-steady section loads ([`Airloads::QuasiSteady`]).
    pub quasi_steady_trim: RigidTrim,
    /// The rigid-body model of those loads ([`consistent_longitudinal`], default options).
    pub consistent: ConsistentLongitudinal,
}

/// [`ClassicalCheck`] of `model` at `flight`, trimmed with the controls named `elevator` and
/// `thrust`.
pub fn classical_check(
    model: &Model,
    flight: &SteadyFlight,
    elevator: &str,
    thrust: &str,
) -> Result<ClassicalCheck, RigidError> {
    let setup = TrimSetup::by_name(model, elevator, thrust)?;
    let strip_trim = rigid_trim(model, flight, &setup)?;
    let longitudinal = longitudinal(model, &strip_trim, &LongitudinalOptions::default())?;
    let quasi_steady_trim = rigid_trim_with(model, flight, &setup, Airloads::QuasiSteady)?;
    let consistent =
        consistent_longitudinal(model, &quasi_steady_trim, &ConsistentOptions::default())?;
    Ok(ClassicalCheck {
        strip_trim,
        longitudinal,
        quasi_steady_trim,
        consistent,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Airfoil, Control, Element, Flap, LumpedMass, Member, Node, Support};
    use crate::section::{Inertia, Section, Stiffness};
    use proptest::prelude::*;

    const U: f64 = 25.0;
    const RHO: f64 = 0.0889;
    const G: f64 = 9.7454;

    fn flight() -> SteadyFlight {
        SteadyFlight {
            speed: U,
            density: RHO,
            gravity: G,
            flight_path: 0.0,
        }
    }

    /// A "rigid" member section (stiff, 0.08 kg/m): polar inertia i11 per length, split like a
    /// thin plate (i22 small, i33 = i11 − i22).
    fn stiff_section(mu: f64, i11: f64) -> Section {
        Section::from_properties(
            &Stiffness {
                ea: None,
                ga2: None,
                ga3: None,
                gj: 1e8,
                ei2: 1e8,
                ei3: 1e8,
                psi: 0.0,
            },
            &Inertia {
                mu,
                cg: [0.0, 0.0],
                i11,
                i22: 0.005 * i11,
                i33: 0.995 * i11,
                i23: 0.0,
            },
        )
        .unwrap()
    }

    fn airfoil(chord: f64, flap: Option<Flap>) -> Airfoil {
        Airfoil {
            chord,
            reference_axis: 0.5,
            aerodynamic_centre: 0.25,
            lift_slope: 2.0 * std::f64::consts::PI,
            cl0: 0.0,
            cd0: 0.01,
            cm0: 0.0,
            inflow_states: 6,
            suction_efficiency: 1.0,
            suction_upwash: Default::default(),
            flap,
            stall: None,
        }
    }

    struct Builder {
        model: Model,
    }

    impl Builder {
        fn new() -> Self {
            let mut model = Model::cantilever(
                Vector3::zeros(),
                Vector3::x(),
                Vector3::y(),
                1,
                stiff_section(1.0, 1.0),
            );
            model.title = "theory.md §4.1 HALE aircraft".into();
            model.nodes.clear();
            model.elements.clear();
            model.members.clear();
            Self { model }
        }

        fn node(&mut self, p: Vector3<f64>, name: Option<&str>) -> usize {
            if let Some(i) = self
                .model
                .nodes
                .iter()
                .position(|n| (n.position - p).norm() < 1e-12)
            {
                return i;
            }
            self.model.nodes.push(Node {
                name: name.map(str::to_string),
                position: p,
                support: Support::Free,
            });
            self.model.nodes.len() - 1
        }

        /// A straight member of `n` elements; nodes at the same place are shared (joints).
        #[allow(clippy::too_many_arguments)]
        fn member(
            &mut self,
            name: &str,
            a: [f64; 3],
            b: [f64; 3],
            n: usize,
            c_ab: Matrix3<f64>,
            section: Section,
            aero: Option<Airfoil>,
        ) {
            let (a, b) = (Vector3::from(a), Vector3::from(b));
            assert!(((b - a).normalize() - c_ab.column(0)).norm() < 1e-12);
            let mi = self.model.members.len();
            let e0 = self.model.elements.len();
            let nodes: Vec<usize> = (0..=n)
                .map(|i| self.node(a + (b - a) * (i as f64 / n as f64), None))
                .collect();
            for i in 0..n {
                self.model.elements.push(Element {
                    nodes: [nodes[i], nodes[i + 1]],
                    length: (b - a).norm() / n as f64,
                    midpoint: a + (b - a) * ((i as f64 + 0.5) / n as f64),
                    c_ab,
                    section: section.clone(),
                    member: mi,
                    aero: aero.clone(),
                });
            }
            self.model.members.push(Member {
                name: name.into(),
                elements: e0..e0 + n,
                nodes,
            });
        }
    }

    /// The aircraft of theory.md §4.1 with the data of §4.4 (payload 50 kg, 200 kg m² about each
    /// axis at the root; tail inertia 0.01 kg m of the paper's Table 1; boom 1e-4 kg m), an
    /// elevator over the full horizontal tail and the thrust at the root along a2 (follower).
    fn hale_aircraft(n_wing: usize) -> Model {
        let mut b = Builder::new();
        let (e1, e2, e3) = (Vector3::x(), Vector3::y(), Vector3::z());
        let ident = Matrix3::identity();
        let wing = crate::presets::patil_wing_section();
        let tail = stiff_section(0.08, 0.01);
        let elevator = Flap {
            control: 0,
            cl_delta: 2.5,
            cm_delta: -0.35,
            cd_delta: 0.15,
        };
        b.node(Vector3::zeros(), Some("root"));
        b.member(
            "left_wing",
            [-16.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            n_wing,
            ident,
            wing.clone(),
            Some(airfoil(1.0, None)),
        );
        b.member(
            "right_wing",
            [0.0, 0.0, 0.0],
            [16.0, 0.0, 0.0],
            n_wing,
            ident,
            wing,
            Some(airfoil(1.0, None)),
        );
        b.member(
            "boom",
            [0.0, 0.0, 0.0],
            [0.0, -10.0, 0.0],
            4,
            Matrix3::from_columns(&[-e2, e1, e3]),
            stiff_section(0.08, 1e-4),
            None,
        );
        let ht = Some(airfoil(0.5, Some(elevator)));
        b.member(
            "left_tail",
            [-2.5, -10.0, 0.0],
            [0.0, -10.0, 0.0],
            2,
            ident,
            tail.clone(),
            ht.clone(),
        );
        b.member(
            "right_tail",
            [0.0, -10.0, 0.0],
            [2.5, -10.0, 0.0],
            2,
            ident,
            tail.clone(),
            ht,
        );
        b.member(
            "fin",
            [0.0, -10.0, 0.0],
            [0.0, -10.0, 2.5],
            2,
            Matrix3::from_columns(&[e3, e2, -e1]),
            tail,
            Some(airfoil(0.5, None)),
        );
        let mut m = b.model;
        m.lumped_masses.push(LumpedMass {
            node: 0,
            mass: 50.0,
            offset: Vector3::zeros(),
            inertia: Matrix3::identity() * 200.0,
            shared: false,
        });
        m.controls = vec![
            Control {
                name: "elevator".into(),
                kind: ControlKind::Flap,
            },
            Control {
                name: "thrust".into(),
                kind: ControlKind::Force {
                    node: 0,
                    direction: e2,
                    follower: true,
                },
            },
        ];
        m.gravity = Vector3::new(0.0, 0.0, -G);
        m.air_density = RHO;
        m.frame.velocity = Vector3::new(0.0, U, 0.0);
        m
    }

    fn hale_trim(model: &Model) -> RigidTrim {
        let setup = TrimSetup::by_name(model, "elevator", "thrust").unwrap();
        rigid_trim(model, &SteadyFlight::from_model(model), &setup).unwrap()
    }

    /// |x − expected| within half a unit of the last quoted digit (`digits` after the point).
    fn quoted(what: &str, x: f64, expected: f64, digits: i32) {
        let tol = 0.5 * 10f64.powi(-digits);
        assert!(
            (x - expected).abs() <= tol,
            "{what}: got {x:.6}, theory.md quotes {expected} (±{tol})"
        );
    }

    #[test]
    fn bar_and_point_mass_closed_form() {
        // A bar along a1 from 0 to L (4 elements), mass centre offset e along b2 = a2, and a
        // point body at the tip node, offset h along a3, own inertia diag(j1, j2, j3).
        let (mu, l, e, i11, i22, i33) = (2.0, 3.0, 0.1, 0.05, 0.01, 0.04);
        let (pm, h, j) = (5.0, 0.2, [0.3, 0.4, 0.5]);
        let sec = Section::from_properties(
            &Stiffness {
                ea: None,
                ga2: None,
                ga3: None,
                gj: 1.0,
                ei2: 1.0,
                ei3: 1.0,
                psi: 0.0,
            },
            &Inertia {
                mu,
                cg: [e, 0.0],
                i11,
                i22,
                i33,
                i23: 0.0,
            },
        )
        .unwrap();
        let mut model = Model::cantilever(Vector3::zeros(), l * Vector3::x(), Vector3::y(), 4, sec);
        model.lumped_masses.push(LumpedMass {
            node: 4,
            mass: pm,
            offset: Vector3::new(0.0, 0.0, h),
            inertia: Matrix3::from_diagonal(&Vector3::from(j)),
            shared: false,
        });
        let mp = mass_properties(&model);
        let mb = mu * l;
        let m = mb + pm;
        let cg = Vector3::new((mb * l / 2.0 + pm * l) / m, mb * e / m, pm * h / m);
        // Inertia about the origin (bar: ∫ over x in [0, L] at y = e; point at (L, 0, h)).
        let io = Matrix3::new(
            mb * e * e + l * i11 + pm * h * h + j[0],
            -mb * e * l / 2.0,
            -pm * l * h,
            -mb * e * l / 2.0,
            mu * l.powi(3) / 3.0 + l * i22 + pm * (l * l + h * h) + j[1],
            0.0,
            -pm * l * h,
            0.0,
            mu * l.powi(3) / 3.0 + mb * e * e + l * i33 + pm * l * l + j[2],
        );
        let icg = io - m * (Matrix3::identity() * cg.norm_squared() - cg * cg.transpose());
        assert!((mp.mass - m).abs() < 1e-12);
        assert!((mp.cg - cg).norm() < 1e-12);
        assert!(
            (mp.inertia_cg - icg).norm() < 1e-11,
            "{} vs {icg}",
            mp.inertia_cg
        );
        // The same bar pitched by 30° (a rotated tensor, same mass).
        let mut tilted = model.clone();
        tilted.pitch_about_a1(std::f64::consts::FRAC_PI_6);
        let mt = mass_properties(&tilted);
        let r = rot1(std::f64::consts::FRAC_PI_6);
        assert!((mt.inertia_cg - r * icg * r.transpose()).norm() < 1e-11);
    }

    #[test]
    fn hale_mass_properties() {
        let mp = mass_properties(&hale_aircraft(8));
        // m = 24 (wing) + 50 (payload) + 0.8 (boom) + 0.4 + 0.2 (tails) = 75.4 kg.
        assert!((mp.mass - 75.4).abs() < 1e-12);
        // c.g.: boom 0.8 kg at −5 m, tails 0.6 kg at −10 m → 10/75.4 = 0.13263 m aft of the
        // wing reference axis (theory.md: 0.133); fin 0.2 kg at 1.25 m up → 3.3 mm up.
        assert!((mp.cg - Vector3::new(0.0, -10.0 / 75.4, 0.25 / 75.4)).norm() < 1e-12);
        // Pitch inertia about a1 through the c.g., term by term.
        let (ycg, zcg) = (-10.0 / 75.4, 0.25 / 75.4);
        let d2 = |m: f64, y: f64, z: f64| m * ((y - ycg).powi(2) + (z - zcg).powi(2));
        let payload = 200.0 + d2(50.0, 0.0, 0.0);
        let wing = 32.0 * 0.1 + d2(24.0, 0.0, 0.0);
        let boom = 0.8 * 100.0 / 12.0 + d2(0.8, -5.0, 0.0) + 10.0 * 0.005e-4;
        let htail = 5.0 * 0.01 + d2(0.4, -10.0, 0.0);
        let fin = 0.2 * 2.5 * 2.5 / 12.0 + 2.5 * 0.995 * 0.01 + d2(0.2, -10.0, 1.25);
        let iyy = payload + wing + boom + htail + fin;
        assert!(
            (mp.pitch_inertia() - iyy).abs() < 1e-9,
            "{}",
            mp.pitch_inertia()
        );
        // theory.md §10.2: "I_yy ≈ 289 (payload 200 plus parallel-axis terms)".
        quoted("I_yy", mp.pitch_inertia(), 289.0, 0);
        println!(
            "I_yy = {:.4}: payload {payload:.4}, wing {wing:.4}, boom {boom:.4}, horizontal tail \
             {htail:.4}, fin {fin:.4}; I = {:.4?}",
            mp.pitch_inertia(),
            mp.inertia_cg
        );
    }

    #[test]
    fn hale_trim_matches_theory() {
        let model = hale_aircraft(8);
        let t = hale_trim(&model);
        let (cl_simple, lt_simple) = lift_only_balance(&model, &t);
        println!(
            "trim: alpha {:.4}° elevator {:.4}° thrust {:.4} N, C_L,w {:.5}, tail lift {:.4} N, \
             drag {:.4} N (D/q {:.5} m²), {} iterations, residual {:.1e}",
            t.alpha.to_degrees(),
            t.elevator.to_degrees(),
            t.thrust,
            t.wing_cl,
            t.tail_lift,
            t.drag,
            t.drag_area,
            t.iterations,
            t.residual
        );
        println!("lift-only balance: C_L,w {cl_simple:.5}, tail lift {lt_simple:.4} N");
        for s in &t.surfaces {
            println!("  {s:?}");
        }
        quoted("lift-only C_L,w", cl_simple, 0.795, 3);
        quoted("lift-only tail lift", lt_simple, 27.8, 1);
        assert!(t.residual < 1e-12);
    }

    /// The trim with parts of the model switched off, to show where the full trim departs from
    /// the lift-only balance of theory.md §10.2.
    fn trim_variant(dead_thrust_at_cg: bool, no_drag: bool, no_flap_moment: bool) -> RigidTrim {
        let mut model = hale_aircraft(8);
        for el in &mut model.elements {
            if let Some(a) = el.aero.as_mut() {
                if no_drag {
                    a.cd0 = 0.0;
                }
                if let Some(f) = a.flap.as_mut() {
                    if no_drag {
                        f.cd_delta = 0.0;
                    }
                    if no_flap_moment {
                        f.cm_delta = 0.0;
                    }
                }
            }
        }
        let mut setup = TrimSetup::by_name(&model, "elevator", "thrust").unwrap();
        if dead_thrust_at_cg {
            // Along the flight path (level: a2 of the level axes) through the c.g.
            let cg = mass_properties(&model).cg;
            model.nodes.push(Node {
                name: Some("cg".into()),
                position: cg,
                support: Support::Free,
            });
            let n = model.nodes.len() - 1;
            model.controls[1].kind = ControlKind::Force {
                node: n,
                direction: Vector3::y(),
                follower: false,
            };
            setup = TrimSetup::by_name(&model, "elevator", "thrust").unwrap();
        }
        rigid_trim(&model, &flight(), &setup).unwrap()
    }

    #[test]
    fn trim_departures_from_the_lift_only_balance() {
        let full = trim_variant(false, false, false);
        let no_thrust_tilt = trim_variant(true, false, false);
        let no_drag = trim_variant(true, true, false);
        let lift_only = trim_variant(true, true, true);
        let (cl_simple, lt_simple) = lift_only_balance(&hale_aircraft(8), &full);
        for (name, t) in [
            ("full", &full),
            (
                "thrust along the flight path through the c.g.",
                &no_thrust_tilt,
            ),
            ("  and no drag", &no_drag),
            ("  and no elevator moment", &lift_only),
        ] {
            println!(
                "{name:48}: alpha {:.4}° elevator {:+.4}° C_L,w {:.5} tail lift {:.4} N",
                t.alpha.to_degrees(),
                t.elevator.to_degrees(),
                t.wing_cl,
                t.tail_lift
            );
        }
        // Full trim: the thrust tilt T sin α carries 1.47 N of the 734.8 N weight, the elevator
        // moment c_mδ δ q̄ c² b (+1.92 N m) and the drag moments change the split.
        assert!((full.wing_cl - 0.79375).abs() < 5e-6, "{}", full.wing_cl);
        assert!((full.tail_lift - 27.735).abs() < 5e-4, "{}", full.tail_lift);
        // With all of these switched off, the full strip theory is the lift-only balance with
        // the arms of the pitched body: x_s = (y − y_cg) cos α − (z − z_cg) sin α (the c.g. is
        // 3.3 mm above the lifting surfaces), instead of y − y_cg.
        let cg = &full.mass.cg;
        let (sa, ca) = lift_only.alpha.sin_cos();
        let arm = |y: f64| (y - cg.y) * ca - (0.0 - cg.z) * sa;
        let (xw, xt) = (arm(0.25), arm(-9.875));
        let w = full.mass.mass * G;
        let lt = w * xw / (xw - xt);
        assert!((lift_only.tail_lift - lt).abs() < 1e-9 * w);
        assert!((lift_only.wing_cl - (w - lt) / (full.dynamic_pressure * 32.0)).abs() < 1e-11);
        // The simplest balance (arms along a2) is what theory.md quotes.
        quoted("lift-only balance: C_L,w", cl_simple, 0.795, 3);
        quoted("lift-only balance: tail lift", lt_simple, 27.8, 1);
        quoted(
            "strip theory, lifts only: C_L,w",
            lift_only.wing_cl,
            0.795,
            3,
        );
        quoted(
            "strip theory, lifts only: tail lift",
            lift_only.tail_lift,
            27.8,
            1,
        );
    }

    #[test]
    fn hale_longitudinal_matches_theory() {
        let model = hale_aircraft(8);
        let t = hale_trim(&model);
        let lon = longitudinal(&model, &t, &LongitudinalOptions::default()).unwrap();
        let d = &lon.derivatives;
        let cf = &lon.closed_form;
        println!("{:#?}", d);
        println!(
            "S C_D {:.5} m², C_D {:.6}; eigenvalues {:?}",
            lon.drag_area, lon.drag_coefficient, lon.eigenvalues
        );
        println!(
            "4x4: short period {:.4} / {:.4}, phugoid {:.4} / {:.4}",
            lon.short_period.omega_n, lon.short_period.zeta, lon.phugoid.omega_n, lon.phugoid.zeta
        );
        println!("{cf:#?}");
        quoted("Z_alpha", d.z_alpha, -79.9, 1);
        // With the exact I_yy = 289.031 of the data, M_α = −7.3147 (−7.31 to the digits
        // quoted); theory.md's −7.32 uses its rounded estimate I_yy = 289 (below).
        assert!((d.m_alpha + 7.3147).abs() < 5e-5, "{}", d.m_alpha);
        // Likewise M_q = −5.8445 (−5.84) with 289.031, −5.8451 (−5.85) with 289.
        assert!((d.m_q + 5.8445).abs() < 5e-5, "{}", d.m_q);
        quoted("Z_u", d.z_u, -0.780, 3);
        quoted("X_u", d.x_u, -0.0102, 4);
        // ω_sp = 5.0848 (5.08) with 289.031, 5.0851 (5.09) with 289.
        assert!((lon.short_period.omega_n - 5.0848).abs() < 5e-5);
        quoted("4x4 short-period zeta", lon.short_period.zeta, 0.885, 3);
        quoted("4x4 phugoid omega", lon.phugoid.omega_n, 0.293, 3);
        quoted("4x4 phugoid zeta", lon.phugoid.zeta, 0.084, 3);
        quoted("(10.1) omega", cf.short_period.omega_n, 5.10, 2);
        quoted("(10.1) zeta", cf.short_period.zeta, 0.887, 3);
        quoted("(10.2) omega", cf.lanchester_phugoid.omega_n, 0.551, 3);
        quoted("(10.2) zeta", cf.lanchester_phugoid.zeta, 0.009, 3);
        quoted("(10.3) omega", cf.refined_phugoid_omega, 0.292, 3);
        // The matrix is the one printed in theory.md §10.2.
        let a = &lon.matrix;
        let expect = Matrix4::new(
            d.x_u,
            G,
            0.0,
            -G,
            d.z_u / U,
            d.z_alpha / U,
            1.0,
            0.0,
            0.0,
            d.m_alpha,
            d.m_q,
            0.0,
            0.0,
            0.0,
            1.0,
            0.0,
        );
        assert_eq!(*a, expect);
    }

    #[test]
    fn hale_longitudinal_with_the_rounded_inertia_289() {
        // theory.md §10.2 computed with its estimate "I_yy ≈ 289": with 289.000 every quoted
        // digit is reproduced, M_α = −7.3155 included.
        let model = hale_aircraft(8);
        let t = hale_trim(&model);
        let lon = longitudinal(
            &model,
            &t,
            &LongitudinalOptions::with_pitch_inertia(&t, 289.0),
        )
        .unwrap();
        let (d, cf) = (&lon.derivatives, &lon.closed_form);
        println!(
            "I_yy 289: M_alpha {:.5} M_q {:.5}; short period {:.4} / {:.4}, phugoid {:.4} / {:.4}; \
             (10.1) {:.4} / {:.4}, (10.3) {:.4}",
            d.m_alpha,
            d.m_q,
            lon.short_period.omega_n,
            lon.short_period.zeta,
            lon.phugoid.omega_n,
            lon.phugoid.zeta,
            cf.short_period.omega_n,
            cf.short_period.zeta,
            cf.refined_phugoid_omega
        );
        quoted("Z_alpha", d.z_alpha, -79.9, 1);
        quoted("M_alpha", d.m_alpha, -7.32, 2);
        quoted("M_q", d.m_q, -5.85, 2);
        quoted("Z_u", d.z_u, -0.780, 3);
        quoted("X_u", d.x_u, -0.0102, 4);
        quoted("4x4 short-period omega", lon.short_period.omega_n, 5.09, 2);
        quoted("4x4 short-period zeta", lon.short_period.zeta, 0.885, 3);
        quoted("4x4 phugoid omega", lon.phugoid.omega_n, 0.293, 3);
        quoted("4x4 phugoid zeta", lon.phugoid.zeta, 0.084, 3);
        quoted("(10.1) omega", cf.short_period.omega_n, 5.10, 2);
        quoted("(10.1) zeta", cf.short_period.zeta, 0.887, 3);
        quoted("(10.2) omega", cf.lanchester_phugoid.omega_n, 0.551, 3);
        quoted("(10.2) zeta", cf.lanchester_phugoid.zeta, 0.009, 3);
        quoted("(10.3) omega", cf.refined_phugoid_omega, 0.292, 3);
    }

    #[test]
    fn hale_short_period_with_iyy_250() {
        // theory.md §10.2: "with I_yy = 250 kg m² the full 4x4 gives ω_n = 5.465, ζ = 0.907
        // (phugoid unchanged, 0.293/0.086)".
        let model = hale_aircraft(8);
        let t = hale_trim(&model);
        let lon = longitudinal(
            &model,
            &t,
            &LongitudinalOptions::with_pitch_inertia(&t, 250.0),
        )
        .unwrap();
        println!(
            "I_yy 250: short period {:.4} / {:.4}, phugoid {:.4} / {:.4}",
            lon.short_period.omega_n, lon.short_period.zeta, lon.phugoid.omega_n, lon.phugoid.zeta
        );
        quoted("short-period omega", lon.short_period.omega_n, 5.465, 3);
        quoted("short-period zeta", lon.short_period.zeta, 0.907, 3);
        quoted("phugoid omega", lon.phugoid.omega_n, 0.293, 3);
        quoted("phugoid zeta", lon.phugoid.zeta, 0.086, 3);
    }

    #[test]
    fn strip_theory_derivatives_near_the_closed_forms() {
        let model = hale_aircraft(8);
        let t = hale_trim(&model);
        let opts = |derivatives| LongitudinalOptions {
            derivatives,
            mass: None,
        };
        let cf = longitudinal(&model, &t, &LongitudinalOptions::default()).unwrap();
        let total = longitudinal(
            &model,
            &t,
            &opts(DerivativeModel::ClosedForm {
                drag: DragReference::TrimTotal,
            }),
        )
        .unwrap();
        let st = longitudinal(&model, &t, &opts(DerivativeModel::StripTheory)).unwrap();
        for (name, l) in [
            ("closed form (§10.2)", &cf),
            ("closed form, X_u from the trim drag", &total),
            ("strip theory (exact derivatives)", &st),
        ] {
            println!("{name}: {:?}", l.derivatives);
            println!(
                "    S C_D {:.4} m²; short period {:.4} / {:.4}; phugoid {:.4} / {:.4}",
                l.drag_area,
                l.short_period.omega_n,
                l.short_period.zeta,
                l.phugoid.omega_n,
                l.phugoid.zeta
            );
        }
        // Constant thrust: X_u = −2 D / (m U) exactly, the same as the closed form on the trim
        // drag; Z_u = −2 (W − T sin α) / (m U).
        let (dc, ds) = (&total.derivatives, &st.derivatives);
        assert!((ds.x_u - dc.x_u).abs() < 1e-8);
        let w = t.mass.mass * G;
        let lift = w - t.thrust * t.alpha.sin();
        assert!((ds.z_u + 2.0 * lift / (t.mass.mass * U)).abs() < 1e-7);
        // X_α = g − T sin α / m + ∂(aero s2)/∂α / m. The only α-dependent drag is the fin's:
        // strip theory sees the in-plane speed U cos α of a surface with b1 = a3, so its drag
        // along the body axis is q̄ cos²α S_f c_d0, with the s2 component −q̄ cos³α S_f c_d0.
        let fin = t.dynamic_pressure * 1.25 * 0.01 * 3.0 * t.alpha.cos().powi(2) * t.alpha.sin();
        let x_alpha = G + (fin - t.thrust * t.alpha.sin()) / t.mass.mass;
        assert!(
            (ds.x_alpha - x_alpha).abs() < 1e-7,
            "{} vs {x_alpha}",
            ds.x_alpha
        );
        // The α and q derivatives within 2 % of the closed forms (cos α of the arms, lift tilt).
        for (x, y) in [
            (ds.z_alpha, dc.z_alpha),
            (ds.m_alpha, dc.m_alpha),
            (ds.m_q, dc.m_q),
        ] {
            assert!((x / y - 1.0).abs() < 0.02, "{x} vs {y}");
        }
    }

    /// Characteristic polynomial det(sI − A) = s⁴ + c3 s³ + c2 s² + c1 s + c0 (Faddeev-LeVerrier),
    /// coefficients from c0 up.
    fn characteristic_polynomial(a: &Matrix4<f64>) -> [f64; 5] {
        let mut c = [0.0; 5];
        c[4] = 1.0;
        let mut m = Matrix4::zeros();
        for k in 1..=4 {
            m = a * m + c[5 - k] * Matrix4::identity();
            c[4 - k] = -(a * m).trace() / k as f64;
        }
        c
    }

    proptest! {
        #[test]
        fn eigenvalues_are_the_roots_of_the_characteristic_polynomial(
            v in proptest::collection::vec(-10.0f64..10.0, 16)
        ) {
            let a = Matrix4::from_iterator(v);
            let (ev, ph, sp) = longitudinal_modes(&a).unwrap();
            let c = characteristic_polynomial(&a);
            let scale = a.norm().max(1.0);
            for s in &ev {
                let p = c.iter().rev().fold(Complex64::new(0.0, 0.0), |acc, &ck| acc * s + ck);
                // |p(s)| relative to the size of its terms at |s|.
                let size: f64 = c.iter().enumerate().map(|(k, ck)| ck.abs() * s.norm().powi(k as i32)).sum();
                prop_assert!(p.norm() <= 1e-9 * size.max(scale.powi(4)), "p({s}) = {p}");
            }
            let sum: Complex64 = ev.iter().sum();
            let prod: Complex64 = ev.iter().product();
            prop_assert!((sum.re - a.trace()).abs() < 1e-9 * scale && sum.im.abs() < 1e-9 * scale);
            prop_assert!((prod.re - a.determinant()).abs() < 1e-8 * scale.powi(4));
            // The pairs: ω_n² = s1 s2 in magnitude, sorted.
            prop_assert!(ph.omega_n <= sp.omega_n * (1.0 + 1e-12));
        }
    }

    #[test]
    fn characteristic_polynomial_of_a_companion_matrix() {
        // Companion matrix of (s+1)(s+2)(s²+2s+5) = s⁴ + 5s³ + 13s² + 19s + 10.
        let a = Matrix4::new(
            -5.0, -13.0, -19.0, -10.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
        );
        assert_eq!(characteristic_polynomial(&a), [10.0, 19.0, 13.0, 5.0, 1.0]);
        let (ev, ph, sp) = longitudinal_modes(&a).unwrap();
        assert!((ev[0] - Complex64::new(-1.0, 0.0)).norm() < 1e-12);
        // Lower pair: two real roots −1, −2: ω_n = √2, ζ = 3/(2√2).
        assert!((ph.omega_n - 2f64.sqrt()).abs() < 1e-12);
        assert!((ph.zeta - 3.0 / (2.0 * 2f64.sqrt())).abs() < 1e-12);
        // Upper pair −1 ± 2i: ω_n = √5, ζ = 1/√5.
        assert!((sp.omega_n - 5f64.sqrt()).abs() < 1e-12);
        assert!((sp.zeta - 1.0 / 5f64.sqrt()).abs() < 1e-12);
    }

    /// The four numbers of a longitudinal analysis: (ω_ph, ζ_ph, ω_sp, ζ_sp).
    fn modes4(l: &Longitudinal) -> [f64; 4] {
        [
            l.phugoid.omega_n,
            l.phugoid.zeta,
            l.short_period.omega_n,
            l.short_period.zeta,
        ]
    }

    /// Closed-form analysis with pitch inertia `iyy`, the c.g. moved forward by `dx` (inertia
    /// kept) and the drag area `scd` in X_u.
    fn variant(model: &Model, t: &RigidTrim, iyy: f64, dx: f64, scd: f64) -> Longitudinal {
        let mut mass = t.mass.clone();
        mass.inertia_cg[(0, 0)] = iyy;
        mass.cg.y += dx;
        let opts = LongitudinalOptions {
            derivatives: DerivativeModel::ClosedForm {
                drag: DragReference::Area(scd),
            },
            mass: Some(mass),
        };
        longitudinal(model, t, &opts).unwrap()
    }

    #[test]
    fn table4_sensitivities() {
        // The paper's Table 4 (rigid aircraft, 25 m/s): phugoid 0.320 rad/s, ζ 0.0702; short
        // period 5.47 rad/s, ζ 0.910. Which data of the worked example would have to change?
        let model = hale_aircraft(8);
        let t = hale_trim(&model);
        let base = longitudinal(&model, &t, &LongitudinalOptions::default()).unwrap();
        let (i0, s0) = (base.pitch_inertia, base.drag_area);
        let f = |iyy: f64, dx: f64, scd: f64| modes4(&variant(&model, &t, iyy, dx, scd));
        let b = f(i0, 0.0, s0);
        let table4 = [0.320, 0.0702, 5.47, 0.910];
        println!(
            "base (I_yy {i0:.3}, c.g. {:.4} m aft, S C_D {s0:.4}): {b:.4?}",
            -t.mass.cg.y
        );
        println!("Table 4: {table4:?}");
        // Derivatives by central differences.
        let d = |g: &dyn Fn(f64) -> [f64; 4], h: f64| {
            let (p, m) = (g(h), g(-h));
            [0, 1, 2, 3].map(|k| (p[k] - m[k]) / (2.0 * h))
        };
        let d_i = d(&|h| f(i0 + h, 0.0, s0), 0.5);
        let d_x = d(&|h| f(i0, h, s0), 1e-3);
        let d_s = d(&|h| f(i0, 0.0, s0 + h), 1e-3);
        let sw = base.wing_area;
        let e = |v: [f64; 4]| v.map(|x| format!("{x:+.4e}")).join(", ");
        println!("(d ω_ph, d ζ_ph, d ω_sp, d ζ_sp)");
        println!("  / d I_yy [per kg m²]       : {}", e(d_i));
        println!("  / d x_cg [per m forward]   : {}", e(d_x));
        println!("  / d C_D  [on S_w = {sw}]   : {}", e(d_s.map(|x| x * sw)));
        println!(
            "  / d c_d0 [wing and tail]   : {}",
            e(d_s.map(|x| x * 34.5))
        );
        // One parameter at a time to its Table-4 target (secant).
        let solve = |g: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64| {
            let (mut fa, mut fb) = (g(a), g(b));
            for _ in 0..50 {
                if fb.abs() < 1e-12 {
                    break;
                }
                let c = b - fb * (b - a) / (fb - fa);
                (a, fa, b) = (b, fb, c);
                fb = g(b);
            }
            b
        };
        let i_sp = solve(&|x| f(x, 0.0, s0)[2] - table4[2], 250.0, 260.0);
        let dx_ph = solve(&|x| f(i0, x, s0)[0] - table4[0], 0.0, 0.05);
        let s_ph = solve(&|x| f(i0, 0.0, x)[1] - table4[1], s0, 0.9 * s0);
        println!(
            "ω_sp = 5.47 needs I_yy = {i_sp:.2} ({:+.1} %): {:.4?}",
            100.0 * (i_sp / i0 - 1.0),
            f(i_sp, 0.0, s0)
        );
        println!(
            "ω_ph = 0.320 needs the c.g. {dx_ph:.4} m further forward ({:.4} m aft of the wing \
             reference axis): {:.4?}",
            -(t.mass.cg.y + dx_ph),
            f(i0, dx_ph, s0)
        );
        println!(
            "ζ_ph = 0.0702 needs S C_D = {s_ph:.4} m² (C_D = {:.5} on S_w, {:+.1} %): {:.4?}",
            s_ph / sw,
            100.0 * (s_ph / s0 - 1.0),
            f(i0, 0.0, s_ph)
        );
        // All three together (Newton on ω_sp, ω_ph, ζ_ph); ζ_sp is then a prediction.
        let mut p = Vector3::new(i_sp, dx_ph, s_ph);
        let res = |p: &Vector3<f64>| {
            let m = f(p[0], p[1], p[2]);
            Vector3::new(m[2] - table4[2], m[0] - table4[0], m[1] - table4[1])
        };
        for _ in 0..20 {
            let r = res(&p);
            if r.amax() < 1e-12 {
                break;
            }
            let hs = [0.01, 1e-5, 1e-6];
            let mut jac = Matrix3::zeros();
            for (k, h) in hs.iter().enumerate() {
                let (mut pp, mut pm) = (p, p);
                pp[k] += h;
                pm[k] -= h;
                jac.set_column(k, &((res(&pp) - res(&pm)) / (2.0 * h)));
            }
            p -= jac.lu().solve(&r).unwrap();
        }
        let fit = f(p[0], p[1], p[2]);
        println!(
            "all three: I_yy {:.2}, c.g. {:.4} m aft, S C_D {:.4} m² (C_D {:.5}): {fit:.4?}",
            p[0],
            -(t.mass.cg.y + p[1]),
            p[2],
            p[2] / sw
        );
        // What the paper's Table 1 leaves out, one at a time: no fin (the paper lists one tail),
        // no boom mass (Table 1 gives its length only), the boom inside the payload's 200 kg m².
        let mut no_fin = hale_aircraft(8);
        let fin = no_fin.member_by_name("fin").unwrap().elements.clone();
        no_fin.elements.drain(fin);
        let mut no_boom_mass = hale_aircraft(8);
        let boom = no_boom_mass
            .member_by_name("boom")
            .unwrap()
            .elements
            .clone();
        for e in boom {
            no_boom_mass.elements[e].section = stiff_section(1e-9, 1e-12);
        }
        // Table 1 read literally: "payload and tailboom: mass 50 kg, moment of inertia 200 kg
        // m²" (the boom inside the payload body) and one (horizontal) tail.
        let mut literal = no_boom_mass.clone();
        let fin = literal.member_by_name("fin").unwrap().elements.clone();
        literal.elements.drain(fin);
        for (name, m) in [
            ("no fin", &no_fin),
            ("massless boom", &no_boom_mass),
            ("both (Table 1)", &literal),
        ] {
            let tv = hale_trim(m);
            let l = longitudinal(m, &tv, &LongitudinalOptions::default()).unwrap();
            println!(
                "{name:14}: m {:.3}, c.g. {:.4} m aft, I_yy {:.3}, S C_D {:.4}: {:.4?}; \
                 trim C_L,w {:.4}, tail lift {:.2} N",
                tv.mass.mass,
                -tv.mass.cg.y,
                tv.mass.pitch_inertia(),
                l.drag_area,
                modes4(&l),
                tv.wing_cl,
                tv.tail_lift
            );
        }
        // Table 1 literal, with the phugoid damping fitted by C_D.
        let tl = hale_trim(&literal);
        let fl = |iyy: f64, scd: f64| modes4(&variant(&literal, &tl, iyy, 0.0, scd));
        let il = tl.mass.pitch_inertia();
        let sl = solve(&|x| fl(il, x)[1] - table4[1], s0, 0.9 * s0);
        println!(
            "Table 1 literal, ζ_ph = 0.0702 needs S C_D = {sl:.4} m² (C_D {:.5}, c_d0 {:.5} on \
             wing and tail): {:.4?}",
            sl / sw,
            sl / 34.5,
            fl(il, sl)
        );
        let li = solve(&|x| fl(x, sl)[2] - table4[2], il, il - 5.0);
        println!("  and ω_sp = 5.47 needs I_yy = {li:.2}: {:.4?}", fl(li, sl));
        let boom_inside = i0 - 25.6197;
        println!(
            "boom inside the 200 kg m²: I_yy {boom_inside:.3}: {:.4?}",
            f(boom_inside, 0.0, s0)
        );
        // The interval of I_yy that reproduces every digit theory.md §10.2 quotes.
        let digits_ok = |iyy: f64| {
            let l = variant(&model, &t, iyy, 0.0, s0);
            let (d, c) = (&l.derivatives, &l.closed_form);
            let ok = |x: f64, e: f64, n: i32| (x - e).abs() <= 0.5 * 10f64.powi(-n);
            ok(d.m_alpha, -7.32, 2)
                && ok(d.m_q, -5.85, 2)
                && ok(l.short_period.omega_n, 5.09, 2)
                && ok(l.short_period.zeta, 0.885, 3)
                && ok(l.phugoid.omega_n, 0.293, 3)
                && ok(l.phugoid.zeta, 0.084, 3)
                && ok(c.short_period.omega_n, 5.10, 2)
                && ok(c.short_period.zeta, 0.887, 3)
                && ok(c.refined_phugoid_omega, 0.292, 3)
        };
        let range: Vec<f64> = (0..=3000)
            .map(|k| 287.5 + 0.001 * k as f64)
            .filter(|&x| digits_ok(x))
            .collect();
        println!(
            "I_yy reproducing every quoted digit: {:.3} to {:.3}",
            range.first().unwrap(),
            range.last().unwrap()
        );
        assert!(digits_ok(289.0) && !digits_ok(i0));
        // The short period is set by I_yy (ω_sp ∝ I_yy^-1/2 through M_α, M_q), the phugoid
        // frequency not at all (10.3 has M_α/M_q), its damping by C_D.
        assert!(d_i[0].abs() < 1e-4 && d_i[2] < 0.0);
        assert!((i_sp - 249.5).abs() < 0.1);
    }

    #[test]
    fn climbing_flight_and_bad_inputs() {
        let model = hale_aircraft(4);
        let setup = TrimSetup::by_name(&model, "elevator", "thrust").unwrap();
        let level = rigid_trim(&model, &flight(), &setup).unwrap();
        let gamma = 3f64.to_radians();
        let climb = rigid_trim(
            &model,
            &SteadyFlight {
                flight_path: gamma,
                ..flight()
            },
            &setup,
        )
        .unwrap();
        // Exact balances along and normal to the flight path.
        let w = level.mass.mass * G;
        let (a, t) = (climb.alpha, climb.thrust);
        assert!((t * a.cos() - climb.drag - w * gamma.sin()).abs() < 1e-9 * w);
        let lift: f64 = climb.surfaces.iter().map(|s| s.lift).sum();
        assert!((lift + t * a.sin() - w * gamma.cos()).abs() < 1e-9 * w);
        assert!((climb.pitch_attitude - a - gamma).abs() < 1e-15);
        // The thrust grows by about W sin γ, the wing lift coefficient drops by about cos γ.
        assert!(((t - level.thrust) / (w * gamma.sin()) - 1.0).abs() < 0.01);
        assert!((climb.wing_cl / level.wing_cl / gamma.cos() - 1.0).abs() < 0.01);
        let lon = longitudinal(&model, &climb, &LongitudinalOptions::default()).unwrap();
        assert!((lon.matrix[(0, 3)] + G * gamma.cos()).abs() < 1e-12);
        assert!((lon.matrix[(1, 3)] + G * gamma.sin() / U).abs() < 1e-12);

        // Bad inputs are errors, not panics.
        assert_eq!(
            TrimSetup::by_name(&model, "rudder", "thrust"),
            Err(RigidError::UnknownControl("rudder".into()))
        );
        let swapped = TrimSetup {
            elevator: 1,
            thrust: ThrustLine::Control(0),
        };
        assert!(matches!(
            rigid_trim(&model, &flight(), &swapped),
            Err(RigidError::WrongControlKind {
                expected: "flap",
                ..
            })
        ));
        let no_thrust = TrimSetup {
            thrust: ThrustLine::Control(0),
            ..setup
        };
        assert!(matches!(
            rigid_trim(&model, &flight(), &no_thrust),
            Err(RigidError::WrongControlKind {
                expected: "force",
                ..
            })
        ));
        let still = SteadyFlight {
            speed: 0.0,
            ..flight()
        };
        assert!(matches!(
            rigid_trim(&model, &still, &setup),
            Err(RigidError::BadInput(_))
        ));
        // A thrust line of our own through the c.g. along the body axis.
        let through_cg = TrimSetup {
            thrust: ThrustLine::Body {
                point: level.mass.cg,
                direction: Vector3::new(0.0, 2.0, 0.0),
            },
            ..setup
        };
        let t2 = rigid_trim(&model, &flight(), &through_cg).unwrap();
        assert!((t2.thrust_line.direction - Vector3::y()).norm() < 1e-15);
        assert!((t2.thrust - level.thrust).abs() < 0.01);
    }

    /// The Patil aircraft of models/patil-aircraft.toml with deck overrides.
    fn patil(overrides: &[&str]) -> Model {
        let sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        crate::deck::read_str(
            crate::deck::PATIL_AIRCRAFT,
            crate::deck::PATIL_AIRCRAFT_NAME,
            &sets,
        )
        .unwrap()
        .to_model()
        .unwrap()
    }

    /// The nearly rigid aircraft with quasi-steady airloads, as the full solver's numbers of
    /// `consistent_model_against_the_full_solver` were computed.
    const RIGID_QUASI_STEADY: [&str; 5] = [
        "structure.stiffness_factor=1e4",
        "members.left_wing.aero.inflow_states=0",
        "members.right_wing.aero.inflow_states=0",
        "members.htail.aero.inflow_states=0",
        "members.vtail.aero.inflow_states=0",
    ];

    fn trim_of(model: &Model, law: Airloads) -> RigidTrim {
        let setup = TrimSetup::by_name(model, "elevator", "thrust").unwrap();
        rigid_trim_with(model, &SteadyFlight::from_model(model), &setup, law).unwrap()
    }

    /// Eigenvalues of two models, sorted alike, within `tol` of each other relative to |s|.
    fn same_roots(a: &[Complex64], b: &[Complex64], tol: f64) -> f64 {
        let worst = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).norm() / y.norm().max(1e-3))
            .fold(0.0, f64::max);
        assert!(worst < tol, "{a:?} vs {b:?}");
        worst
    }

    fn pair4(ph: &ModePair, sp: &ModePair) -> [f64; 4] {
        [ph.omega_n, ph.zeta, sp.omega_n, sp.zeta]
    }

    #[test]
    fn consistent_model_reproduces_the_strip_theory_4x4() {
        // Two code paths for one model: the body-axis E ẋ = A x of consistent_longitudinal
        // (derivatives of the loads in v2, v3, q, gravity and ω × v as rigid-body terms) and the
        // stability-axis 4x4 of longitudinal (derivatives in U, α, q) agree to the differencing
        // error when they linearise the same loads with the same mass.
        for law in [Airloads::Strip, Airloads::QuasiSteady] {
            let model = hale_aircraft(8);
            let t = trim_of(&model, law);
            let st = longitudinal(
                &model,
                &t,
                &LongitudinalOptions {
                    derivatives: DerivativeModel::StripTheory,
                    mass: None,
                },
            )
            .unwrap();
            let c = consistent_longitudinal(
                &model,
                &t,
                &ConsistentOptions {
                    apparent_mass: false,
                    mass: Some(t.mass.clone()),
                    ..ConsistentOptions::default()
                },
            )
            .unwrap();
            let worst = same_roots(&c.eigenvalues, &st.eigenvalues, 1e-7);
            println!(
                "{law:?}: consistent {:?}, strip 4x4 {:?}, worst {worst:.1e}",
                c.eigenvalues, st.eigenvalues
            );
            // Without apparent mass E is the rigid-body mass.
            let e = Matrix4::from_diagonal(&nalgebra::Vector4::new(
                t.mass.mass,
                t.mass.mass,
                t.mass.pitch_inertia(),
                1.0,
            ));
            assert!((c.mass_matrix - e).norm() < 1e-12 * e.norm());
        }
        // Small angles (a light aircraft, α ≈ 0.5°, no drag): the full solver's loads are the
        // strip theory to first order in α, and so are the two linear models.
        let mut model = hale_aircraft(8);
        model.gravity /= 16.0;
        for el in &mut model.elements {
            if let Some(a) = el.aero.as_mut() {
                a.cd0 = 0.0;
                if let Some(f) = a.flap.as_mut() {
                    f.cd_delta = 0.0;
                }
            }
        }
        let ts = trim_of(&model, Airloads::Strip);
        let tq = trim_of(&model, Airloads::QuasiSteady);
        let opts = ConsistentOptions {
            apparent_mass: false,
            apparent_mass_damping: false,
            mass: Some(ts.mass.clone()),
        };
        let cs = consistent_longitudinal(&model, &ts, &opts).unwrap();
        let cq = consistent_longitudinal(&model, &tq, &opts).unwrap();
        println!(
            "small angle: alpha {:.4}° / {:.4}°; strip {:?}; quasi-steady {:?}",
            ts.alpha.to_degrees(),
            tq.alpha.to_degrees(),
            pair4(&cs.phugoid, &cs.short_period),
            pair4(&cq.phugoid, &cq.short_period)
        );
        let worst = same_roots(&cq.eigenvalues, &cs.eigenvalues, 1e-3);
        println!("small angle: worst root difference {worst:.2e}");
    }

    #[test]
    fn consistent_model_against_the_full_solver() {
        let model = patil(&RIGID_QUASI_STEADY);
        let ts = trim_of(&model, Airloads::Strip);
        let tq = trim_of(&model, Airloads::QuasiSteady);
        for (name, t) in [("strip", &ts), ("quasi-steady", &tq)] {
            println!(
                "{name:12} trim: alpha {:.4}° elevator {:.4}° thrust {:.4} N (residual {:.1e})",
                t.alpha.to_degrees(),
                t.elevator.to_degrees(),
                t.thrust,
                t.residual
            );
        }
        println!("full solver trim: pitch 7.2690° elevator -9.0437° thrust 11.3806 N");
        let full = [0.2980, 0.0857, 4.8492, 0.9035];
        let c = consistent_longitudinal(&model, &tq, &ConsistentOptions::default()).unwrap();
        let got = pair4(&c.phugoid, &c.short_period);
        println!("consistent: {got:.4?}; eigenvalues {:?}", c.eigenvalues);
        println!("full solver: {full:?}");
        println!("E = {}A = {}", c.mass_matrix, c.stiffness_matrix);
        println!("aero state {} aero rate {}", c.aero.state, c.aero.rate);
        println!(
            "mass {:.4} I_yy beam {:.4} distributed {:.4}",
            c.mass,
            c.pitch_inertia,
            tq.mass.pitch_inertia()
        );
        // The beam elements carry no μL³/12: 4 boom elements of 2.5 m and 2 fin elements of
        // 1.25 m (0.08 kg/m) lack 0.08 (4 x 2.5³ + 2 x 1.25³) / 12 kg m² of I_yy.
        let spread = 0.08 * (4.0 * 2.5f64.powi(3) + 2.0 * 1.25f64.powi(3)) / 12.0;
        assert!((tq.mass.pitch_inertia() - c.pitch_inertia - spread).abs() < 1e-9);
        // The terms, one at a time.
        let dev = |x: [f64; 4]| {
            let d = [0, 1, 2, 3].map(|k| 100.0 * (x[k] / full[k] - 1.0));
            format!(
                "{:.4} {:.4} {:.4} {:.4}   ({:+.2} {:+.2} {:+.2} {:+.2}) %",
                x[0], x[1], x[2], x[3], d[0], d[1], d[2], d[3]
            )
        };
        let row = |name: &str, x: [f64; 4]| println!("{name:58} {}", dev(x));
        let lon = |t: &RigidTrim, d| {
            let l = longitudinal(
                &model,
                t,
                &LongitudinalOptions {
                    derivatives: d,
                    mass: None,
                },
            )
            .unwrap();
            pair4(&l.phugoid, &l.short_period)
        };
        let cons = |m: &Model, t: &RigidTrim, am: bool, amd: bool, beam: bool| {
            let o = ConsistentOptions {
                apparent_mass: am,
                apparent_mass_damping: amd,
                mass: if beam { None } else { Some(t.mass.clone()) },
            };
            let l = consistent_longitudinal(m, t, &o).unwrap();
            pair4(&l.phugoid, &l.short_period)
        };
        println!(
            "{:58} w_ph   z_ph   w_sp   z_sp    (against the full solver)",
            ""
        );
        row("full solver", full);
        row(
            "§10.2 closed forms, strip trim",
            lon(&ts, DerivativeModel::default()),
        );
        row(
            "exact strip derivatives, strip trim",
            lon(&ts, DerivativeModel::StripTheory),
        );
        println!("cumulative:");
        row(
            "strip law (consistent, no rates, distributed I_yy)",
            cons(&model, &ts, false, false, false),
        );
        row(
            "+ the full solver's loads (quasi-steady law, its trim)",
            cons(&model, &tq, false, false, false),
        );
        row(
            "+ the beam elements' I_yy (no μL³/12)",
            cons(&model, &tq, false, false, true),
        );
        row(
            "+ the (b/2) V2 Ω1 moment",
            cons(&model, &tq, false, true, true),
        );
        row(
            "+ the apparent mass = consistent model",
            cons(&model, &tq, true, true, true),
        );
        // The apparent mass, entry by entry of E (the rest as in the consistent model).
        let e_rb = Matrix4::from_diagonal(&nalgebra::Vector4::new(
            c.mass,
            c.mass,
            c.pitch_inertia,
            1.0,
        ));
        let added = c.mass_matrix - e_rb;
        let with = |keep: &[(usize, usize)]| {
            let mut e = e_rb;
            for &(i, j) in keep {
                e[(i, j)] += added[(i, j)];
            }
            let (_, ph, sp) =
                longitudinal_modes(&(e.try_inverse().unwrap() * c.stiffness_matrix)).unwrap();
            pair4(&ph, &sp)
        };
        println!("apparent mass alone, entry by entry:");
        row("no apparent mass", with(&[]));
        row(
            &format!("heave only, -Z_wdot = {:.4} kg", added[(1, 1)]),
            with(&[(1, 1)]),
        );
        row(
            &format!("pitch only, -M_qdot = {:.4} kg m²", added[(2, 2)]),
            with(&[(2, 2)]),
        );
        row(
            &format!("coupling only, {:.4} kg m", added[(1, 2)]),
            with(&[(1, 2), (2, 1)]),
        );
        row("all", with(&[(1, 1), (2, 2), (1, 2), (2, 1)]));
        // The lift law: what of "strip -> quasi-steady" is the suction (re-trimmed).
        let mut no_suction = model.clone();
        for el in &mut no_suction.elements {
            if let Some(a) = el.aero.as_mut() {
                a.suction_efficiency = 0.0;
            }
        }
        let tn = trim_of(&no_suction, Airloads::QuasiSteady);
        println!(
            "without suction: trim alpha {:.4}° elevator {:.4}° thrust {:.4} N",
            tn.alpha.to_degrees(),
            tn.elevator.to_degrees(),
            tn.thrust
        );
        row(
            "quasi-steady, no suction, no rates, distributed",
            cons(&no_suction, &tn, false, false, false),
        );
        row(
            "quasi-steady, no suction, everything else",
            cons(&no_suction, &tn, true, true, true),
        );
        let mut quarter = model.clone();
        for el in &mut quarter.elements {
            if let Some(a) = el.aero.as_mut() {
                a.suction_upwash = crate::model::SuctionUpwash::ThreeQuarterChord;
            }
        }
        let t34 = trim_of(&quarter, Airloads::QuasiSteady);
        row(
            "quasi-steady, suction at 3/4 chord, no rates, distributed",
            cons(&quarter, &t34, false, false, false),
        );
        row(
            "quasi-steady, suction at 3/4 chord, everything else",
            cons(&quarter, &t34, true, true, true),
        );
        println!(
            "consistent, more digits: {got:.6?}; quasi-steady trim {:.5}° {:.5}° {:.5} N",
            tq.alpha.to_degrees(),
            tq.elevator.to_degrees(),
            tq.thrust
        );

        // The trim of the full solver's loads is the full solver's trim of the nearly rigid
        // aircraft to 3e-5 (its remaining flexibility); the strip law's is 0.4 % off in α and
        // 2.5 % in thrust (lift a0 α normal to the air, drag along it).
        for (x, y) in [
            (tq.alpha.to_degrees(), 7.2690),
            (tq.elevator.to_degrees(), -9.0437),
            (tq.thrust, 11.3806),
        ] {
            assert!((x / y - 1.0).abs() < 1e-4, "{x} vs {y}");
        }
        assert!((ts.alpha.to_degrees() / 7.2690 - 1.0).abs() > 3e-3);
        // The issue: the full analysis and the linear model of the same trimmed state agree
        // within 2 % on each number. They agree within 0.1 %, so within 2 % (the numbers are
        // given to four digits; its ζ_ph 0.0857 is 0.08574).
        for k in 0..4 {
            let e = (got[k] / full[k] - 1.0).abs();
            assert!(e < 1e-3, "{got:?} vs {full:?}");
        }
        // What closes the 3 % gap of the exact strip derivatives on ω_sp is the apparent mass:
        // without it the full solver's loads still give 5.00 rad/s.
        let no_am = cons(&model, &tq, false, true, true);
        assert!(no_am[2] / full[2] - 1.0 > 0.025, "{no_am:?}");
    }
}
