//! TOML input decks: parse, override, validate, and mesh into a [`Model`].
//!
//! A deck describes a beam structure by named key points and members between them, plus
//! sections, supports, loads, lumped masses, gravity, the motion of frame a and solver settings
//! (SI units, frame-a components; the format is documented in `docs/deck.md`). Reading happens
//! in two levels, like ripgrep's low/high-level arguments:
//!
//! 1. [`parse_str`] parses the TOML, applies `--set path=value` overrides to the parsed tree,
//!    deserializes it into the raw [`Deck`] (unknown keys are errors) and validates everything,
//!    including a trial mesh, so that any deck error appears before the first solve;
//! 2. [`Deck::to_model`] builds the mesh: members become chains of straight elements, key points
//!    become shared nodes, and initial twist/curvature enters through exact element frames
//!    (theory.md §2.6).
//!
//! Every error is a [`DeckError`] naming the file, the field path (`members.wing.section.GJ`,
//! `point_loads[0].point`) and what is wrong.
//!
//! ```
//! use flexwing::deck;
//!
//! let deck = deck::parse_str(deck::PATIL_WING, deck::PATIL_WING_NAME, &["wing.elements=16".into()])?;
//! let model = deck.to_model()?;
//! assert_eq!(model.elements.len(), 16);
//! # Ok::<(), deck::DeckError>(())
//! ```

pub(crate) mod de;
mod mesh;
mod overrides;
mod schema;
mod sections;
mod validate;

use std::fmt;
use std::path::Path;

use crate::model::Model;

pub use validate::limits;

pub use sections::{SectionInertias, SectionStiffness, SectionSummary};

pub use schema::{
    AeroSettings, ControlInput, ControlKindInput, Deck, DistributedLoadInput, FlightSettings,
    FrameInput, GravityInput, GustInput, InertiaAxis, LumpedInertia, LumpedMassInput, MemberInput,
    OneraLawsInput, PointLoadInput, Rigidity, SectionInput, SmearSetting, SolverSettings,
    SpanwiseAeroInput, StallSettings, StructureSettings, SupportKind, TipLossInput, TrimInput,
};

/// The shipped deck of the Patil, Hodges & Cesnik (2001) HALE wing (`models/patil-wing.toml`).
pub const PATIL_WING: &str = include_str!("../../../models/patil-wing.toml");

/// File name used in error messages for [`PATIL_WING`].
pub const PATIL_WING_NAME: &str = "models/patil-wing.toml";

/// The shipped Pazy wing deck with skin (`models/pazy-wing.toml`, docs/pazy.md).
pub const PAZY_WING: &str = include_str!("../../../models/pazy-wing.toml");

/// File name used in error messages for [`PAZY_WING`].
pub const PAZY_WING_NAME: &str = "models/pazy-wing.toml";

/// The shipped Pazy wing deck without skin (`models/pazy-wing-noskin.toml`, docs/pazy.md).
pub const PAZY_WING_NOSKIN: &str = include_str!("../../../models/pazy-wing-noskin.toml");

/// File name used in error messages for [`PAZY_WING_NOSKIN`].
pub const PAZY_WING_NOSKIN_NAME: &str = "models/pazy-wing-noskin.toml";

/// The shipped deck of the complete, free-flying Patil, Hodges & Cesnik (2001) HALE aircraft
/// (`models/patil-aircraft.toml`): wing, tail boom, tails, payload, thrust, elevator and trim.
pub const PATIL_AIRCRAFT: &str = include_str!("../../../models/patil-aircraft.toml");

/// File name used in error messages for [`PATIL_AIRCRAFT`].
pub const PATIL_AIRCRAFT_NAME: &str = "models/patil-aircraft.toml";

/// Size of a deck's model, from [`Deck::size`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ModelSize {
    /// Beam elements.
    pub elements: usize,
    /// Nodes (an upper bound: shared key points are counted once per member).
    pub nodes: usize,
    /// Peters inflow states of the lifting elements, in all.
    pub inflow_states: usize,
}

impl ModelSize {
    /// Unknowns of the assembled system: 18 per element (u, θ, F, M, P, H), 6 per node
    /// (displacement and rotation, or the reactions), and the inflow states if `aerodynamics`.
    pub fn unknowns(&self, aerodynamics: bool) -> usize {
        let structure = self
            .elements
            .saturating_mul(18)
            .saturating_add(self.nodes.saturating_mul(6));
        if aerodynamics {
            structure.saturating_add(self.inflow_states)
        } else {
            structure
        }
    }
}

/// A deck error: which file, which field, and what is wrong.
///
/// Displays as `{file}: {field}: {message}`, or `{file}: {message}` when the error is not about
/// one field (TOML syntax errors, which then give the line and column in `message`, and file
/// read errors).
#[derive(Debug, Clone, PartialEq)]
pub struct DeckError {
    /// File name as given to [`parse_str`] or [`load_file`].
    pub file: String,
    /// Dotted field path such as `members.wing.section.GJ` or `point_loads[0].point`; empty for
    /// syntax and read errors; `--set` for a malformed override.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for DeckError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: {}: {}", self.file, self.field, self.message)
        }
    }
}

impl std::error::Error for DeckError {}

/// An error about one field, before the file name is attached.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FieldError {
    pub field: String,
    pub message: String,
}

impl FieldError {
    pub(crate) fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }

    fn in_file(self, file: &str) -> DeckError {
        DeckError {
            file: file.to_owned(),
            field: self.field,
            message: self.message,
        }
    }
}

/// Parse, override and validate a deck held in memory.
///
/// `file_name` is only used in error messages. Each entry of `overrides` is a `path=value`
/// string, applied in order to the parsed TOML before it is checked (see `docs/deck.md`):
/// `wing.elements=32`, `point_loads[0].force=[0,0,5]`, `members.wing.section.EA=rigid`.
///
/// The returned deck has passed every check, including building its mesh, so
/// [`Deck::to_model`] will succeed on it.
pub fn parse_str(text: &str, file_name: &str, overrides: &[String]) -> Result<Deck, DeckError> {
    let deck = read_str(text, file_name, overrides)?;
    deck.to_model()?;
    Ok(deck)
}

/// Parse and override a deck held in memory, checking its syntax and the types of its fields
/// but not yet its consistency: edit it in code if needed (e.g. [`Deck::set_root_aoa_deg`]),
/// then [`Deck::to_model`] checks everything and builds the mesh, once.
pub fn read_str(text: &str, file_name: &str, overrides: &[String]) -> Result<Deck, DeckError> {
    let root = overridden_tree(text, file_name, overrides)?;
    let value = toml::Value::Table(root);
    let mut deck: Deck =
        de::from_value(&value).map_err(|e| FieldError::from(e).in_file(file_name))?;
    deck.file_name = file_name.to_owned();
    Ok(deck)
}

/// The number at an override path (`wing.section.GJ`, `flight.density`) of a deck held in
/// memory after its overrides: the value a parameter study or a sensitivity varies.
pub fn number_at(
    text: &str,
    file_name: &str,
    overrides: &[String],
    path: &str,
) -> Result<f64, DeckError> {
    number_and_kind_at(text, file_name, overrides, path).map(|(v, _)| v)
}

/// The number at an override path like [`number_at`], and whether the deck writes it as an
/// integer (`elements = 8`; such a field takes only integers, so a study varies it through
/// whole values).
pub fn number_and_kind_at(
    text: &str,
    file_name: &str,
    overrides: &[String],
    path: &str,
) -> Result<(f64, bool), DeckError> {
    let root = overridden_tree(text, file_name, overrides)?;
    overrides::number_at(&root, path).map_err(|e| e.in_file(file_name))
}

/// The models of a deck held in memory as one of its numbers varies: `family(q)` is the deck
/// after its overrides with `path = q` (the parameter of a boundary curve,
/// [`crate::flutter_boundary`]). The path is checked once here; a value the deck refuses is a
/// [`crate::error::SolveError::BadInput`] naming the file and the field.
pub fn parameter_family(
    text: &str,
    file_name: &str,
    overrides: &[String],
    path: &str,
) -> Result<impl Fn(f64) -> Result<Model, crate::error::SolveError>, DeckError> {
    number_at(text, file_name, overrides, path)?;
    let (text, file_name, overrides, path) = (
        text.to_owned(),
        file_name.to_owned(),
        overrides.to_vec(),
        path.to_owned(),
    );
    Ok(move |q: f64| {
        let mut o = overrides.clone();
        // {:e} writes every digit of q (and a form TOML reads for any magnitude).
        o.push(format!("{path}={q:e}"));
        read_str(&text, &file_name, &o)
            .and_then(|d| d.to_model())
            .map_err(|e| crate::error::SolveError::BadInput(e.to_string()))
    })
}

/// Read a deck file, then [`parse_str`] it with the file's path as its name.
///
/// A read error is a [`DeckError`] with an empty `field`.
pub fn load_file(path: &Path, overrides: &[String]) -> Result<Deck, DeckError> {
    let deck = read_file(path, overrides)?;
    deck.to_model()?;
    Ok(deck)
}

/// Read a deck file, then [`read_str`] it with the file's path as its name.
pub fn read_file(path: &Path, overrides: &[String]) -> Result<Deck, DeckError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| DeckError {
        file: name.clone(),
        field: String::new(),
        message: format!("cannot read the deck: {e}"),
    })?;
    read_str(&text, &name, overrides)
}

/// The TOML tree of a deck text with its overrides applied.
fn overridden_tree(
    text: &str,
    file_name: &str,
    overrides: &[String],
) -> Result<toml::Table, DeckError> {
    let mut root: toml::Table = text.parse().map_err(|e: toml::de::Error| DeckError {
        file: file_name.to_owned(),
        field: String::new(),
        message: syntax_message(text, &e),
    })?;
    overrides::apply(&mut root, overrides).map_err(|e| e.in_file(file_name))?;
    Ok(root)
}

/// `TOML syntax error at line L, column C: ...`, with 1-based line and column.
fn syntax_message(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim_end();
    match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            format!("TOML syntax error at line {line}, column {column}: {message}")
        }
        None => format!("TOML syntax error: {message}"),
    }
}

/// 1-based line and column (in characters) of byte offset `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

impl Deck {
    /// Build the mesh: nodes, elements, members, loads, lumped masses, gravity and frame motion.
    ///
    /// Validates every field first, so this also checks a deck assembled in code.
    pub fn to_model(&self) -> Result<Model, DeckError> {
        let model = mesh::build(self).map_err(|e| e.in_file(&self.file_name))?;
        // The [gust] table is an input of the march, not of the model: checked here too, so
        // that a bad one is reported when the deck is loaded.
        self.gust()?;
        Ok(model)
    }

    /// Solver settings from `[solver]`, with defaults for absent keys.
    pub fn solver(&self) -> SolverSettings {
        self.solver
    }

    /// Flight condition from `[flight]`, if given.
    pub fn flight(&self) -> Option<&FlightSettings> {
        self.flight.as_ref()
    }

    /// Airfoil data of member `name` from `[members.NAME.aero]`, if given (also when its
    /// airloads are off, `enabled = false`).
    pub fn member_aero(&self, name: &str) -> Option<&AeroSettings> {
        self.members.get(name).and_then(|m| m.aero.as_ref())
    }

    /// The `[controls.NAME]` tables, in name order (the order of `Model::controls`).
    pub fn controls(&self) -> &std::collections::BTreeMap<String, ControlInput> {
        &self.controls
    }

    /// The gust of the `[gust]` table, if given, checked (the error names the field).
    pub fn gust(&self) -> Result<Option<crate::gust::Gust>, DeckError> {
        let Some(g) = &self.gust else {
            return Ok(None);
        };
        let error = |field: &str, message: String| DeckError {
            file: self.file_name.clone(),
            field: format!("gust.{field}"),
            message,
        };
        let d = nalgebra::Vector3::from(g.direction);
        if !(d.iter().all(|v| v.is_finite()) && d.norm() > 0.0) {
            return Err(error(
                "direction",
                format!("must be a finite, nonzero vector (got {:?})", g.direction),
            ));
        }
        let gust = crate::gust::Gust {
            amplitude: g.amplitude,
            gradient_length: g.gradient_length,
            direction: d.normalize(),
            start_time: g.start_time,
        };
        gust.check().map_err(|e| error(e.field, e.message))?;
        Ok(Some(gust))
    }

    /// The `[trim]` table, if given.
    pub fn trim(&self) -> Option<&TrimInput> {
        self.trim.as_ref()
    }

    /// The factor on every section stiffness, `structure.stiffness_factor` (default 1).
    pub fn stiffness_factor(&self) -> f64 {
        self.structure.stiffness_factor
    }

    /// Set `structure.stiffness_factor`; checked by [`Deck::to_model`] like any field.
    pub fn set_stiffness_factor(&mut self, factor: f64) {
        self.structure.stiffness_factor = factor;
    }

    /// The derived section values of every member (mass per length, c.g. offset, inertias about
    /// the mass centre and the reference axis, stiffness), in member-name order, after the
    /// conversions of `cg_chord` and `inertia_about`.
    pub fn section_summaries(&self) -> Result<Vec<SectionSummary>, DeckError> {
        let mut out = Vec::new();
        for (name, member) in &self.members {
            let given = mesh::member_sections(&format!("members.{name}"), member)
                .map_err(|e| e.in_file(&self.file_name))?;
            let segmented = member.segment_sections.is_some();
            for (i, (prefix, input)) in given.into_iter().enumerate() {
                let summary = (|| {
                    let inertia = sections::inertia(&prefix, input, member.aero.as_ref())?;
                    let section = sections::build(&prefix, input, &inertia)?;
                    let section = sections::scaled(section, self.structure.stiffness_factor)?;
                    let mut summary = sections::summary(name, input, &inertia, &section);
                    summary.segment = segmented.then_some(i);
                    Ok::<_, FieldError>(summary)
                })()
                .map_err(|e| e.in_file(&self.file_name))?;
                out.push(summary);
            }
        }
        Ok(out)
    }

    /// File name the deck was parsed under (used in error messages).
    pub fn file_name(&self) -> &str {
        &self.file_name
    }

    /// Steady-solver settings from `[solver]`: Newton tolerance and iteration cap, load steps,
    /// step halvings.
    pub fn steady_params(&self) -> crate::static_solve::SteadyParams {
        let s = self.solver;
        crate::static_solve::SteadyParams {
            newton: crate::newton::NewtonParams {
                tolerance: s.tolerance,
                max_iterations: s.max_iterations,
                ..Default::default()
            },
            load_steps: s.load_steps,
            max_halvings: s.max_step_halvings,
            check_stability: true,
        }
    }

    /// Discretisation options from `[solver]` (the bending correction), with or without the
    /// airloads.
    pub fn system_options(&self, aerodynamics: bool) -> crate::system::SystemOptions {
        crate::system::SystemOptions {
            bending_correction: self.solver.bending_correction,
            aerodynamics,
            ..Default::default()
        }
    }

    /// Set `flight.root_aoa_deg` [deg], adding a `[flight]` table if there is none. Checked by
    /// [`Deck::to_model`] like any field.
    pub fn set_root_aoa_deg(&mut self, degrees: f64) {
        self.flight_mut().root_aoa_deg = degrees;
    }

    /// Set `flight.speed` [m/s], adding a `[flight]` table if there is none.
    pub fn set_flight_speed(&mut self, speed: f64) {
        self.flight_mut().speed = Some(speed);
    }

    /// Switch gravity on (standard g along -a3 unless the deck says otherwise) or off.
    pub fn set_gravity(&mut self, enabled: bool) {
        match &mut self.gravity {
            Some(g) => g.enabled = enabled,
            None => self.gravity = Some(GravityInput::enabled(enabled)),
        }
    }

    /// ONERA dynamic stall of the lift and the moment with the generic static curves
    /// ([`crate::aero::stall::generic_lift_table`] and
    /// [`crate::aero::stall::generic_moment_table`], for the member's own lift slope, c_l0 and
    /// c_m0) and the default laws on every member with enabled airloads and no
    /// `[members.NAME.stall]` table of its own. Returns the names of the members it gave tables.
    pub fn enable_generic_stall(&mut self) -> Vec<String> {
        let mut named = Vec::new();
        for (name, member) in self.members.iter_mut() {
            let Some(aero) = member.aero.as_ref().filter(|a| a.enabled) else {
                continue;
            };
            if member.stall.is_some() {
                continue;
            }
            let (alpha_deg, cl) = crate::aero::stall::generic_lift_table(aero.lift_slope, aero.cl0);
            let (_, cm) =
                crate::aero::stall::generic_moment_table(aero.lift_slope, aero.cl0, aero.cm0);
            let mut stall = StallSettings::with_default_laws(alpha_deg, cl);
            stall.cm = Some(cm);
            member.stall = Some(stall);
            named.push(name.clone());
        }
        named
    }

    /// Member `name`, to edit in code (mesh, section, airfoil); checked by [`Deck::to_model`].
    pub fn member_mut(&mut self, name: &str) -> Option<&mut MemberInput> {
        self.members.get_mut(name)
    }

    /// Size of the model this deck will mesh into, counted from the deck alone (nothing is
    /// built), so that a caller can estimate the memory of a run before it allocates.
    ///
    /// `nodes` is an upper bound (members that share key points share their nodes).
    pub fn size(&self) -> ModelSize {
        let mut size = ModelSize::default();
        for m in self.members.values() {
            size.elements = size.elements.saturating_add(m.elements);
            size.nodes = size.nodes.saturating_add(m.elements.saturating_add(1));
            if let Some(a) = m.aero.as_ref().filter(|a| a.enabled) {
                size.inflow_states = size
                    .inflow_states
                    .saturating_add(m.elements.saturating_mul(a.inflow_states));
            }
        }
        size
    }

    /// The flight speed [m/s] of an analysis that needs the airflow (modes with airloads, time
    /// marching), checked: a deck with a lifting member needs `flight.speed` of at least
    /// [`limits::MIN_AIRSPEED`]. `None` if the deck has no lifting member (in vacuo).
    pub fn require_airspeed(&self) -> Result<Option<f64>, DeckError> {
        let Some((name, _)) = self
            .members
            .iter()
            .find(|(_, m)| m.aero.as_ref().is_some_and(|a| a.enabled))
        else {
            return Ok(None);
        };
        let error = |message: String| DeckError {
            file: self.file_name.clone(),
            field: "flight.speed".into(),
            message,
        };
        match self.flight.and_then(|f| f.speed) {
            Some(u) if u >= limits::MIN_AIRSPEED => Ok(Some(u)),
            Some(u) => Err(error(format!(
                "{u} m/s is below {} m/s: member `{name}` carries airloads, and this analysis \
                 needs the airflow (the inflow equations are singular at zero speed); give the \
                 flight speed [m/s, forward along a2]",
                limits::MIN_AIRSPEED
            ))),
            None => Err(error(format!(
                "required: member `{name}` carries airloads, and this analysis needs a flight \
                 speed of at least {} m/s [forward along a2]",
                limits::MIN_AIRSPEED
            ))),
        }
    }

    fn flight_mut(&mut self) -> &mut FlightSettings {
        self.flight.get_or_insert_with(FlightSettings::default)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_from_one() {
        let text = "a = 1\nbé = [\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        assert_eq!(line_column(text, 9), (2, 3));
        assert_eq!(line_column(text, 999), (3, 1));
    }

    #[test]
    fn display_omits_an_empty_field() {
        let e = DeckError {
            file: "f.toml".into(),
            field: String::new(),
            message: "m".into(),
        };
        assert_eq!(e.to_string(), "f.toml: m");
        let e = DeckError {
            field: "x.y".into(),
            ..e
        };
        assert_eq!(e.to_string(), "f.toml: x.y: m");
    }
}
