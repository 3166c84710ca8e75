//! The raw deck: one serde type per TOML table, mirroring the file as written.
//!
//! Every table rejects unknown keys. Defaults are stated on each field and implemented with
//! `#[serde(default)]`; anything that needs more than a type check is validated later
//! (`validate.rs`, `mesh.rs`), so these types only describe the shape of a deck. Units are SI and
//! vectors are frame-a components unless a field says otherwise. `docs/deck.md` is the user
//! reference for the same fields.

use std::collections::BTreeMap;
use std::fmt;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;

/// A deserialized deck. Build one with [`super::parse_str`] or [`super::load_file`], which also
/// validate it; [`Deck::to_model`](super::Deck::to_model) turns it into a mesh.
///
/// Tables keyed by name (`points`, `supports`, `members`, `controls`) are kept in name order, so
/// members and their nodes are numbered alphabetically by member name, and the controls
/// ([`crate::model::Model::controls`]) are in alphabetical order of their names.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a deck (a TOML document)")]
pub struct Deck {
    /// Free-form title, copied to `Model::title` (default: empty).
    #[serde(default)]
    pub title: String,
    /// Named key points, frame-a coordinates [m].
    #[serde(default)]
    pub points: BTreeMap<String, [f64; 3]>,
    /// Support of each key point; unlisted points are free.
    #[serde(default)]
    pub supports: BTreeMap<String, SupportKind>,
    /// Beam members by name.
    #[serde(default)]
    pub members: BTreeMap<String, MemberInput>,
    /// Concentrated loads at key points.
    #[serde(default)]
    pub point_loads: Vec<PointLoadInput>,
    /// Uniform distributed loads over whole members.
    #[serde(default)]
    pub distributed_loads: Vec<DistributedLoadInput>,
    /// Rigid lumped masses at key points.
    #[serde(default)]
    pub lumped_masses: Vec<LumpedMassInput>,
    /// Gravity (default: absent, i.e. off).
    #[serde(default)]
    pub gravity: Option<GravityInput>,
    /// Prescribed motion of frame a (default: at rest).
    #[serde(default)]
    pub frame: Option<FrameInput>,
    /// Nonlinear solver settings (default: all defaults).
    #[serde(default)]
    pub solver: SolverSettings,
    /// Flight condition (optional): air density, flight speed along a2 and root angle of attack.
    #[serde(default)]
    pub flight: Option<FlightSettings>,
    /// Settings that apply to the whole structure (default: all defaults).
    #[serde(default)]
    pub structure: StructureSettings,
    /// Control inputs by name: flaps and forces (default: none).
    #[serde(default)]
    pub controls: BTreeMap<String, ControlInput>,
    /// Trim of a free-flying model (default: none; required when no point is clamped).
    #[serde(default)]
    pub trim: Option<TrimInput>,
    /// A discrete 1-cos gust for time marching (default: none; `simulate --gust` overrides it).
    #[serde(default)]
    pub gust: Option<GustInput>,
    /// Name the deck was loaded from, used in error messages.
    #[serde(skip)]
    pub(crate) file_name: String,
}

/// `[gust]`: a discrete 1-cos gust, frozen in the air and convected at the flight speed
/// ([`crate::gust::Gust`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [gust] table")]
pub struct GustInput {
    /// Peak gust velocity w₀ [m/s], along `direction`.
    pub amplitude: f64,
    /// Gradient length H [m] (the gust is 2H long; CS-25.341 uses 9-107 m).
    pub gradient_length: f64,
    /// Time at which the gust edge reaches the origin of frame a [s] (default 0.1).
    #[serde(default = "default_gust_start")]
    pub start_time: f64,
    /// Direction of the gust velocity, a-components, normalised (default [0, 0, 1]: upward).
    #[serde(default = "default_gust_direction")]
    pub direction: [f64; 3],
}

fn default_gust_start() -> f64 {
    0.1
}

fn default_gust_direction() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// Support condition of a key point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SupportKind {
    /// Displacement and rotation fixed to frame a.
    Clamped,
    /// No constraint (the default for unlisted points).
    Free,
}

/// `[members.NAME]`: a chain of straight elements along a polyline or an exact curve.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [members.NAME] table")]
pub struct MemberInput {
    /// Key points in order along the member (at least 2; exactly 2 for a curved member).
    pub points: Vec<String>,
    /// Total number of elements in the member (at least 1, and at least one per segment).
    pub elements: usize,
    /// Reference vector for the section axis b2 (a-components), projected orthogonal to b1.
    /// For a lifting surface it points toward the leading edge.
    pub b2: [f64; 3],
    /// Initial twist and curvature k = (k1, k2, k3) in b-components [1/m], constant along the
    /// member (default: 0).
    #[serde(default)]
    pub curvature: [f64; 3],
    /// b1 at the start of a curved member (a-components); only when k2 or k3 is nonzero.
    #[serde(default)]
    pub tangent: Option<[f64; 3]>,
    /// Arc length of a curved member [m]; only when k2 or k3 is nonzero.
    #[serde(default)]
    pub length: Option<f64>,
    /// Cross-section properties, constant along the member (required unless
    /// `segment_sections` is given).
    #[serde(default)]
    pub section: Option<SectionInput>,
    /// One cross-section per segment of `points` (`points.len() - 1` of them, in order),
    /// instead of `section`: the elements of segment i get section i (`[[members.NAME.
    /// segment_sections]]`, e.g. a beam model with a stiffness per element).
    #[serde(default)]
    pub segment_sections: Option<Vec<SectionInput>>,
    /// Airfoil data for a lifting member (optional; `enabled = false` switches its airloads off).
    #[serde(default)]
    pub aero: Option<AeroSettings>,
    /// ONERA dynamic stall of the lift on the member's lifting elements (optional; needs `aero`).
    #[serde(default)]
    pub stall: Option<StallSettings>,
}

/// `[members.NAME.stall]`: the static curves and the ONERA laws (theory.md §9). The lift
/// channel is required; the moment and drag channels are modelled when their tables are given.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [members.NAME.stall] table")]
pub struct StallSettings {
    /// Angles of attack of the static tables [deg], strictly increasing (at least 4).
    pub alpha_deg: Vec<f64>,
    /// Static lift coefficient at those angles.
    pub cl: Vec<f64>,
    /// Static moment coefficient about the aerodynamic centre (nose up) at those angles, if the
    /// moment stalls too.
    #[serde(default)]
    pub cm: Option<Vec<f64>>,
    /// Static drag coefficient at those angles, if the drag stalls too.
    #[serde(default)]
    pub cd: Option<Vec<f64>>,
    /// ONERA damping law a = a0 + a2 ΔC² of the lift (default 0.25, theory §9, NACA 0012).
    #[serde(default = "default_onera_a0")]
    pub a0: f64,
    /// (default 0.1)
    #[serde(default = "default_onera_a2")]
    pub a2: f64,
    /// ONERA stiffness law √r = r0 + r2 ΔC² of the lift (default 0.2).
    #[serde(default = "default_onera_r0")]
    pub r0: f64,
    /// (default 0.1)
    #[serde(default = "default_onera_a2")]
    pub r2: f64,
    /// ONERA forcing law e = e2 ΔC² of the lift (default −0.6; sources disagree, theory §9).
    #[serde(default = "default_onera_e2")]
    pub e2: f64,
    /// The laws of the moment channel (default: the lift's defaults).
    #[serde(default)]
    pub moment_laws: Option<OneraLawsInput>,
    /// The laws of the drag channel (default: the lift's defaults).
    #[serde(default)]
    pub drag_laws: Option<OneraLawsInput>,
}

/// `[members.NAME.stall.moment_laws]`, `[members.NAME.stall.drag_laws]`: ONERA laws of one
/// channel, a = a0 + a2 ΔC², √r = r0 + r2 ΔC², e = e2 ΔC² in the channel's own deficit.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a table of ONERA laws (a0, a2, r0, r2, e2)"
)]
pub struct OneraLawsInput {
    /// (default 0.25)
    #[serde(default = "default_onera_a0")]
    pub a0: f64,
    /// (default 0.1)
    #[serde(default = "default_onera_a2")]
    pub a2: f64,
    /// (default 0.2)
    #[serde(default = "default_onera_r0")]
    pub r0: f64,
    /// (default 0.1)
    #[serde(default = "default_onera_a2")]
    pub r2: f64,
    /// (default −0.6)
    #[serde(default = "default_onera_e2")]
    pub e2: f64,
}

impl Default for OneraLawsInput {
    fn default() -> Self {
        Self {
            a0: default_onera_a0(),
            a2: default_onera_a2(),
            r0: default_onera_r0(),
            r2: default_onera_a2(),
            e2: default_onera_e2(),
        }
    }
}

impl StallSettings {
    /// The lift table (`alpha_deg`, `cl`) with the default ONERA laws (theory.md §9).
    pub fn with_default_laws(alpha_deg: Vec<f64>, cl: Vec<f64>) -> Self {
        let d = OneraLawsInput::default();
        Self {
            alpha_deg,
            cl,
            cm: None,
            cd: None,
            a0: d.a0,
            a2: d.a2,
            r0: d.r0,
            r2: d.r2,
            e2: d.e2,
            moment_laws: None,
            drag_laws: None,
        }
    }

    /// The laws of the lift channel.
    pub fn lift_laws(&self) -> OneraLawsInput {
        OneraLawsInput {
            a0: self.a0,
            a2: self.a2,
            r0: self.r0,
            r2: self.r2,
            e2: self.e2,
        }
    }
}

fn default_onera_a0() -> f64 {
    0.25
}
fn default_onera_a2() -> f64 {
    0.1
}
fn default_onera_r0() -> f64 {
    0.2
}
fn default_onera_e2() -> f64 {
    -0.6
}

/// A stiffness that may be infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rigidity {
    /// Rigid direction: zero flexibility.
    Rigid,
    /// Finite stiffness value.
    Value(f64),
}

impl Rigidity {
    /// `None` for rigid, as used by [`crate::section::Stiffness`].
    pub fn value(self) -> Option<f64> {
        match self {
            Rigidity::Rigid => None,
            Rigidity::Value(x) => Some(x),
        }
    }
}

impl<'de> Deserialize<'de> for Rigidity {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct RigidityVisitor;
        impl Visitor<'_> for RigidityVisitor {
            type Value = Rigidity;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a positive number or \"rigid\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Rigidity, E> {
                Ok(Rigidity::Value(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Rigidity, E> {
                Ok(Rigidity::Value(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Rigidity, E> {
                Ok(Rigidity::Value(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Rigidity, E> {
                if v == "rigid" {
                    Ok(Rigidity::Rigid)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
        }
        deserializer.deserialize_any(RigidityVisitor)
    }
}

/// `[members.NAME.section]`: stiffness (shorthand, or one full 6x6 matrix) and inertia.
///
/// Matrices are in b-components, order (extension, shear 2, shear 3, torsion, flatwise bending
/// about b2, edgewise bending about b3), theory.md §2.2.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [members.NAME.section] table")]
pub struct SectionInput {
    /// Axial stiffness EA [N] or "rigid" (shorthand; default rigid).
    #[serde(rename = "EA", default)]
    pub ea: Option<Rigidity>,
    /// Shear stiffness GA2 [N] or "rigid" (shorthand; default rigid).
    #[serde(rename = "GA2", default)]
    pub ga2: Option<Rigidity>,
    /// Shear stiffness GA3 [N] or "rigid" (shorthand; default rigid).
    #[serde(rename = "GA3", default)]
    pub ga3: Option<Rigidity>,
    /// Torsional stiffness GJ [N m^2] or "rigid" (shorthand; required there).
    #[serde(rename = "GJ", default)]
    pub gj: Option<Rigidity>,
    /// Flatwise bending stiffness EI2, about b2 [N m^2] or "rigid" (shorthand; required there).
    #[serde(rename = "EI2", default)]
    pub ei2: Option<Rigidity>,
    /// Edgewise bending stiffness EI3, about b3 [N m^2] or "rigid" (shorthand; required there).
    #[serde(rename = "EI3", default)]
    pub ei3: Option<Rigidity>,
    /// Torsion/edgewise coupling on the flexibility, |psi| < 1 (shorthand; default 0).
    #[serde(default)]
    pub psi: Option<f64>,
    /// Full 6x6 stiffness matrix K (instead of the shorthand).
    #[serde(default)]
    pub stiffness: Option<Vec<Vec<f64>>>,
    /// Full 6x6 flexibility matrix S (instead of the shorthand).
    #[serde(default)]
    pub compliance: Option<Vec<Vec<f64>>>,
    /// 4x4 stiffness of (extension, torsion, bending about b2, bending about b3) with both
    /// shears rigid (instead of the shorthand): the strain-based beam stiffness of Su &
    /// Cesnik, K11 axial ... K44 in-plane bending with their couplings. S is its inverse in
    /// rows and columns 1, 4, 5, 6 and zero in the shear rows.
    #[serde(default)]
    pub stiffness4: Option<Vec<Vec<f64>>>,
    /// Mass per unit length [kg/m] (required unless `massless`).
    #[serde(default)]
    pub mu: Option<f64>,
    /// Torsional mass moment of inertia per length about the mass centre [kg m] (required
    /// unless `massless`).
    #[serde(default)]
    pub i11: Option<f64>,
    /// Flatwise rotary inertia per length about the mass centre [kg m] (required unless
    /// `massless`).
    #[serde(default)]
    pub i22: Option<f64>,
    /// Edgewise rotary inertia per length about the mass centre [kg m] (required unless
    /// `massless`).
    #[serde(default)]
    pub i33: Option<f64>,
    /// A section without distributed mass (default false): its inertia comes only from the
    /// `[[lumped_masses]]` smeared into its elements, which must make every element's mass
    /// matrix positive definite (checked). `mu`, the inertias and `cg` must then be absent.
    #[serde(default)]
    pub massless: bool,
    /// Product of inertia per length about the mass centre [kg m] (default 0).
    #[serde(default)]
    pub i23: f64,
    /// Mass-centre offset from the reference axis [m] (default 0): xi2 positive toward b2 (toward
    /// the leading edge of a lifting surface), xi3 positive toward b3.
    #[serde(default)]
    pub cg: Option<[f64; 2]>,
    /// Mass centre as a chord fraction aft of the leading edge (instead of `cg`; needs the
    /// member's `[aero]` table): cg = [(reference_axis - cg_chord) chord, 0].
    #[serde(default)]
    pub cg_chord: Option<f64>,
    /// Axis the inertias i11, i22, i33, i23 are given about (default: the mass centre).
    #[serde(default)]
    pub inertia_about: InertiaAxis,
}

/// Deck spelling of the axis that a section's inertias are given about (`inertia_about`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InertiaAxis {
    /// About the mass centre (the default; the solver's own convention).
    #[default]
    MassCentre,
    /// About the beam reference axis; converted by the parallel-axis theorem.
    ReferenceAxis,
}

/// `[members.NAME.aero]`: airfoil data of a lifting member (Peters airloads).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [members.NAME.aero] table")]
pub struct AeroSettings {
    /// Whether the member carries airloads (default true). `false` keeps the table (its chord
    /// and reference axis still place a `cg_chord`) but the member's elements get no airfoil,
    /// and any flap on them is inert.
    #[serde(default = "default_true")]
    pub enabled: bool,
    /// Chord [m].
    pub chord: f64,
    /// Beam reference axis, fraction of chord aft of the leading edge (default 0.5).
    #[serde(default = "default_reference_axis")]
    pub reference_axis: f64,
    /// Aerodynamic centre, fraction of chord aft of the leading edge (default 0.25).
    #[serde(default = "default_aerodynamic_centre")]
    pub aerodynamic_centre: f64,
    /// Lift-curve slope [1/rad] (default 2π).
    #[serde(default = "default_lift_slope")]
    pub lift_slope: f64,
    /// Lift coefficient at zero angle of attack (default 0).
    #[serde(default)]
    pub cl0: f64,
    /// Profile drag coefficient (default 0).
    #[serde(default)]
    pub cd0: f64,
    /// Pitching-moment coefficient about the aerodynamic centre (default 0).
    #[serde(default)]
    pub cm0: f64,
    /// Number of Peters finite-state inflow states per element (default 6).
    #[serde(default = "default_inflow_states")]
    pub inflow_states: usize,
    /// Leading-edge suction efficiency η in [0, 1]: fraction of the thin-airfoil suction force
    /// kept in the chordwise force (theory.md eq. 5.6; default 1).
    #[serde(default = "default_suction")]
    pub suction_efficiency: f64,
    /// Where the upwash driving the suction is taken: "mid-chord" (default, thin-airfoil /
    /// Garrick) or "three-quarter-chord" (f2 = Lc·αe).
    #[serde(default)]
    pub suction_upwash: SuctionUpwashSetting,
    /// Lift slope and quarter-chord moment slope varying along the member (default none):
    /// replaces `lift_slope` and `aerodynamic_centre` element by element.
    #[serde(default)]
    pub spanwise: Option<SpanwiseAeroInput>,
    /// Tip-loss factor on the lift slope toward the member's last point (default none).
    #[serde(default)]
    pub tip_loss: Option<TipLossInput>,
}

/// `[members.NAME.aero.spanwise]`: coefficients tabulated against the arc length from the
/// member's first point, linear between stations; each element gets the average over its
/// length (docs/deck.md).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a [members.NAME.aero.spanwise] table"
)]
pub struct SpanwiseAeroInput {
    /// Whether the table is used (default true); `false` keeps it checked but unused.
    #[serde(default = "default_true")]
    pub enabled: bool,
    /// Stations [m]: arc length from the member's first point, strictly increasing, covering
    /// the member.
    pub s: Vec<f64>,
    /// Lift-curve slope at each station [1/rad], zero or positive.
    pub lift_slope: Vec<f64>,
    /// Slope of the moment coefficient about the quarter chord, nose up, at each station
    /// [1/rad] (default: none, the deck's `aerodynamic_centre` stays): an aerodynamic centre
    /// 0.25 - cm_alpha / lift_slope per element.
    #[serde(default)]
    pub cm_alpha: Option<Vec<f64>>,
}

/// `[members.NAME.aero.tip_loss]`: the Prandtl-type factor F = (2/π) arccos(exp(-π d/ℓ)) on
/// the lift slope, d the arc length from an element's midpoint to the member's last point.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a [members.NAME.aero.tip_loss] table"
)]
pub struct TipLossInput {
    /// Whether the factor is applied (default true).
    #[serde(default = "default_true")]
    pub enabled: bool,
    /// Decay length ℓ [m] (default: the chord).
    #[serde(default)]
    pub decay_length: Option<f64>,
}

/// Deck spelling of [`crate::model::SuctionUpwash`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SuctionUpwashSetting {
    #[default]
    MidChord,
    ThreeQuarterChord,
}

fn default_true() -> bool {
    true
}

fn default_suction() -> f64 {
    1.0
}

fn default_reference_axis() -> f64 {
    0.5
}
fn default_aerodynamic_centre() -> f64 {
    0.25
}
fn default_lift_slope() -> f64 {
    2.0 * std::f64::consts::PI
}
fn default_inflow_states() -> usize {
    6
}

/// `[[point_loads]]`: a concentrated load at a key point.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [[point_loads]] table")]
pub struct PointLoadInput {
    /// Key point the load acts at.
    pub point: String,
    /// Force [N] (default 0): a-components if dead, deformed-section components if follower.
    #[serde(default)]
    pub force: [f64; 3],
    /// Moment [N m] (default 0), same frame as `force`.
    #[serde(default)]
    pub moment: [f64; 3],
    /// Whether the load follows the deformed section (default false: dead load).
    #[serde(default)]
    pub follower: bool,
}

/// `[[distributed_loads]]`: a load per unit length, uniform over a whole member.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [[distributed_loads]] table")]
pub struct DistributedLoadInput {
    /// Member the load acts on.
    pub member: String,
    /// Force per length [N/m] (default 0): a-components if dead, deformed-section if follower.
    #[serde(default)]
    pub force: [f64; 3],
    /// Moment per length [N] (default 0), same frame as `force`.
    #[serde(default)]
    pub moment: [f64; 3],
    /// Whether the load follows the deformed section (default false).
    #[serde(default)]
    pub follower: bool,
}

/// `[[lumped_masses]]`: a rigid body attached to a key point.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [[lumped_masses]] table")]
pub struct LumpedMassInput {
    /// Key point the body is attached to.
    pub point: String,
    /// Mass [kg].
    pub mass: f64,
    /// Offset from the point to the body's mass centre, a-components [m] (default 0).
    #[serde(default)]
    pub offset: [f64; 3],
    /// Inertia about the body's own mass centre, a-components [kg m^2] (default 0).
    #[serde(default)]
    pub inertia: Option<LumpedInertia>,
    /// How the body is smeared into the elements at its point (default "first"): "first",
    /// all into the first element that starts at the point (or ends there); "shared", split
    /// equally among all elements that meet there.
    #[serde(default)]
    pub smear: SmearSetting,
}

/// Deck spelling of [`crate::model::LumpedMass::shared`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SmearSetting {
    /// All into the first element that starts at the point, or else the first that ends there.
    #[default]
    First,
    /// Split equally among every element that meets at the point.
    Shared,
}

/// Inertia of a lumped mass: principal values along a1, a2, a3, or a full symmetric matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LumpedInertia {
    /// `[Ixx, Iyy, Izz]` [kg m^2].
    Diagonal([f64; 3]),
    /// `[[Ixx, Ixy, Ixz], [Iyx, Iyy, Iyz], [Izx, Izy, Izz]]` [kg m^2].
    Full([[f64; 3]; 3]),
}

/// One element of an inertia array: a number (diagonal form) or a row (full form).
enum NumberOrRow {
    Number(f64),
    Row(Vec<f64>),
}

impl<'de> Deserialize<'de> for NumberOrRow {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = NumberOrRow;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or an array of 3 numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<NumberOrRow, E> {
                Ok(NumberOrRow::Number(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<NumberOrRow, E> {
                Ok(NumberOrRow::Number(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<NumberOrRow, E> {
                Ok(NumberOrRow::Number(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<NumberOrRow, A::Error> {
                Vec::<f64>::deserialize(de::value::SeqAccessDeserializer::new(seq))
                    .map(NumberOrRow::Row)
            }
        }
        deserializer.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for LumpedInertia {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        const SHAPE: &str = "inertia must be [Ixx, Iyy, Izz] or a 3x3 array";
        let items = Vec::<NumberOrRow>::deserialize(deserializer)?;
        let numbers: Vec<f64> = items
            .iter()
            .filter_map(|x| match x {
                NumberOrRow::Number(v) => Some(*v),
                NumberOrRow::Row(_) => None,
            })
            .collect();
        let rows: Vec<&Vec<f64>> = items
            .iter()
            .filter_map(|x| match x {
                NumberOrRow::Row(r) => Some(r),
                NumberOrRow::Number(_) => None,
            })
            .collect();
        if numbers.len() == 3 && rows.is_empty() {
            return Ok(LumpedInertia::Diagonal([
                numbers[0], numbers[1], numbers[2],
            ]));
        }
        if rows.len() == 3 && numbers.is_empty() && rows.iter().all(|r| r.len() == 3) {
            let mut m = [[0.0; 3]; 3];
            for (i, row) in rows.iter().enumerate() {
                m[i].copy_from_slice(row);
            }
            return Ok(LumpedInertia::Full(m));
        }
        Err(de::Error::custom(SHAPE))
    }
}

/// `[gravity]`: uniform gravity field.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [gravity] table")]
pub struct GravityInput {
    /// Whether gravity acts (default false).
    #[serde(default)]
    pub enabled: bool,
    /// Gravitational acceleration [m/s^2] (default 9.80665, standard gravity).
    #[serde(default = "default_g")]
    pub g: f64,
    /// Direction of gravity in frame a, normalised on use (default [0, 0, -1]).
    #[serde(default = "default_gravity_direction")]
    pub direction: [f64; 3],
}

impl GravityInput {
    /// Standard gravity along -a3, on or off.
    pub fn enabled(enabled: bool) -> Self {
        Self {
            enabled,
            g: default_g(),
            direction: default_gravity_direction(),
        }
    }
}

fn default_g() -> f64 {
    9.80665
}
fn default_gravity_direction() -> [f64; 3] {
    [0.0, 0.0, -1.0]
}

/// `[frame]`: motion of frame a relative to the inertial frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [frame] table")]
pub struct FrameInput {
    /// Velocity of the origin of a, a-components [m/s] (default 0).
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Angular velocity of a, a-components [rad/s] (default 0).
    #[serde(default)]
    pub angular_velocity: [f64; 3],
}

/// `[solver]`: settings of the nonlinear (Newton) solution.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default, expecting = "a [solver] table")]
pub struct SolverSettings {
    /// Newton iterations allowed per load step (default 50).
    pub max_iterations: usize,
    /// Convergence tolerance on the scaled residual norm (default 1e-10).
    pub tolerance: f64,
    /// Number of equal load increments (default 1).
    pub load_steps: usize,
    /// How many times a failed load step may be halved (default 12).
    pub max_step_halvings: usize,
    /// Add the ΔL²/12 bending correction to each element's shear flexibility (default true);
    /// `false` gives the plain weakest-form element (see `docs/theory-notes.md`).
    pub bending_correction: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            tolerance: 1e-10,
            load_steps: 1,
            max_step_halvings: 12,
            bending_correction: true,
        }
    }
}

/// `[flight]`: flight condition: air density (or altitude, ISA), speed, root angle of attack.
/// The default (no density, no altitude) is not a valid table by itself: give one of them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [flight] table")]
pub struct FlightSettings {
    /// Flight speed [m/s].
    #[serde(default)]
    pub speed: Option<f64>,
    /// Air density [kg/m^3]; at least one of `density` and `altitude` is required.
    #[serde(default)]
    pub density: Option<f64>,
    /// Altitude [m].
    #[serde(default)]
    pub altitude: Option<f64>,
    /// Root angle of attack [deg] (default 0). Must be 0 for a trimmed (free-flying) model,
    /// whose attitude the trim finds.
    #[serde(default)]
    pub root_aoa_deg: f64,
    /// Flight-path angle γ [deg], positive climbing (default 0): frame a moves at
    /// speed·(0, cos γ, sin γ) (theory.md §4.2).
    #[serde(default)]
    pub flight_path_deg: f64,
}

/// `[structure]`: settings that apply to every member.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default, expecting = "a [structure] table")]
pub struct StructureSettings {
    /// Factor on every section stiffness (every flexibility is divided by it; rigid directions
    /// stay rigid), default 1. E.g. 5 for a stiffened aircraft, 1e4 for a nearly rigid one.
    pub stiffness_factor: f64,
}

impl Default for StructureSettings {
    fn default() -> Self {
        Self {
            stiffness_factor: 1.0,
        }
    }
}

/// Deck spelling of what a control moves (`kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControlKindInput {
    /// A trailing-edge flap on the elements of some lifting members; value = deflection [rad].
    Flap,
    /// A concentrated force at a key point; value = its magnitude [N].
    Force,
}

/// `[controls.NAME]`: one control input. Which fields apply depends on `kind`: a flap takes
/// `members`, `cl_delta`, `cm_delta`, `cd_delta` (all required); a force takes `point`,
/// `direction` (required) and `follower` (default false). A field of the other kind is an error.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [controls.NAME] table")]
pub struct ControlInput {
    /// What the control moves: "flap" or "force".
    pub kind: ControlKindInput,
    /// Flap: the lifting members whose every element carries this flap.
    #[serde(default)]
    pub members: Option<Vec<String>>,
    /// Flap: lift increment per radian of deflection [1/rad].
    #[serde(default)]
    pub cl_delta: Option<f64>,
    /// Flap: moment increment (about the aerodynamic centre, nose up) per radian [1/rad].
    #[serde(default)]
    pub cm_delta: Option<f64>,
    /// Flap: drag increment per radian of |deflection| [1/rad], at least 0.
    #[serde(default)]
    pub cd_delta: Option<f64>,
    /// Force: the key point it acts at.
    #[serde(default)]
    pub point: Option<String>,
    /// Force: its direction, a-components of the undeformed structure (normalised).
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
    /// Force: whether it turns with the node (follower, e.g. thrust) or keeps its direction in
    /// frame a (dead; default).
    #[serde(default)]
    pub follower: Option<bool>,
}

/// `[trim]`: the trim of a free-flying model (theory.md §4.2).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [trim] table")]
pub struct TrimInput {
    /// Whether the model is trimmed (default true); `false` lets a clamped variant of a free
    /// aircraft come from the same deck (`--set supports.root=clamped --set trim.enabled=false`).
    #[serde(default = "default_true")]
    pub enabled: bool,
    /// Key point whose displacement the trim holds at zero.
    pub reference: String,
    /// The three controls that are trim unknowns (names of `[controls.NAME]`).
    pub controls: Vec<String>,
}
