//! `[members.NAME.section]` to [`Section`]: pick the stiffness form, build the mass matrix and
//! translate [`SectionError`]s into errors on the deck field that caused them.

use nalgebra::Matrix6;
use serde::Serialize;

use super::schema::{AeroSettings, InertiaAxis, Rigidity, SectionInput};
use super::validate::limits::{MAX_FLEXIBILITY, MU_RANGE, STIFFNESS_RANGE};
use super::validate::magnitude;
use super::FieldError;
use crate::section::{Inertia, Section, SectionError, Stiffness};

/// Deck keys of the stiffness shorthand.
const SHORTHAND_KEYS: [&str; 7] = ["EA", "GA2", "GA3", "GJ", "EI2", "EI3", "psi"];

/// The sectional inertia of a member about its mass centre, as the solver wants it: the c.g.
/// offset from `cg` (metres) or `cg_chord` (chord fraction, needs `aero`), and the inertias
/// converted from the reference axis by the parallel-axis theorem when `inertia_about =
/// "reference_axis"`. `prefix` is the section's field path (`members.NAME.section`).
///
/// Conversion (b-components, cg = [cg2, cg3]; see `Inertia::mass_matrix`):
/// i11 = i11_ref - mu (cg2^2 + cg3^2), i22 = i22_ref - mu cg3^2, i33 = i33_ref - mu cg2^2,
/// i23 = i23_ref - mu cg2 cg3.
pub(crate) fn inertia(
    prefix: &str,
    s: &SectionInput,
    aero: Option<&AeroSettings>,
) -> Result<Inertia, FieldError> {
    let field = |k: &str| format!("{prefix}.{k}");
    let cg_words = CG_CONVENTION;
    let cg = match (s.cg, s.cg_chord) {
        (Some(_), Some(_)) => {
            return Err(FieldError::new(
                field("cg_chord"),
                format!(
                    "give either `cg` or `cg_chord`, not both ({cg_words}; cg_chord is the mass \
                     centre as a chord fraction aft of the leading edge)"
                ),
            ))
        }
        (Some(cg), None) => cg,
        (None, None) => [0.0, 0.0],
        (None, Some(x)) => {
            let aero_field = match prefix.strip_suffix(".section") {
                Some(member) => format!("{member}.aero"),
                None => "aero".to_owned(),
            };
            let Some(a) = aero else {
                return Err(FieldError::new(
                    field("cg_chord"),
                    format!(
                        "a chord fraction needs the chord and the reference axis: add a \
                         `[{aero_field}]` table with `chord` and `reference_axis`, or give `cg` \
                         in metres ({cg_words})"
                    ),
                ));
            };
            if !(x.is_finite() && (0.0..=1.0).contains(&x)) {
                return Err(FieldError::new(
                    field("cg_chord"),
                    format!(
                        "must be between 0 (leading edge) and 1 (trailing edge) (got {x}); it is \
                         the mass centre as a chord fraction aft of the leading edge; for a mass \
                         centre outside the chord give `cg` in metres ({cg_words})"
                    ),
                ));
            }
            // reference_axis and cg_chord are both chord fractions aft of the leading edge, and
            // cg2 is positive toward the leading edge: cg2 = (reference_axis - cg_chord) chord.
            [(a.reference_axis - x) * a.chord, 0.0]
        }
    };
    for (key, v) in [("i23", s.i23), ("cg", cg[0]), ("cg", cg[1])] {
        if !v.is_finite() {
            return Err(FieldError::new(
                field(key),
                format!("must be finite (got {v})"),
            ));
        }
    }
    let mut inertia = Inertia {
        mu: s.mu,
        cg,
        i11: s.i11,
        i22: s.i22,
        i33: s.i33,
        i23: s.i23,
    };
    // Convert only a sensible input: a non-positive mu or inertia is reported as given by the
    // mass-matrix checks.
    if s.inertia_about == InertiaAxis::ReferenceAxis && s.mu.is_finite() && s.mu > 0.0 {
        let [c2, c3] = cg;
        let mu = s.mu;
        for (key, given, d2, what, slot) in [
            (
                "i11",
                s.i11,
                c2 * c2 + c3 * c3,
                "cg2^2 + cg3^2",
                &mut inertia.i11,
            ),
            ("i22", s.i22, c3 * c3, "cg3^2", &mut inertia.i22),
            ("i33", s.i33, c2 * c2, "cg2^2", &mut inertia.i33),
        ] {
            let converted = given - mu * d2;
            if given.is_finite() && given > 0.0 && converted <= 0.0 {
                return Err(FieldError::new(
                    field(key),
                    format!(
                        "is given about the reference axis (inertia_about = \"reference_axis\"), \
                         so about the mass centre it is {key} - mu ({what}) = {given} - {mu} * \
                         {d2} = {converted} kg m, not positive: the given inertia is smaller \
                         than mu d^2, the parallel-axis term of the c.g. offset (cg = [{c2}, \
                         {c3}] m); check the offset and its sign, mu, and whether {key} is \
                         really about the reference axis ({cg_words})"
                    ),
                ));
            }
            *slot = converted;
        }
        inertia.i23 = s.i23 - mu * c2 * c3;
    }
    Ok(inertia)
}

/// Build the section of member `member`; `prefix` is its field path (`members.NAME.section`),
/// `inertia` its inertia from [`inertia`].
pub(crate) fn build(
    prefix: &str,
    s: &SectionInput,
    inertia: &Inertia,
) -> Result<Section, FieldError> {
    let field = |k: &str| format!("{prefix}.{k}");
    let inertia = *inertia;
    let mass = inertia
        .mass_matrix()
        .map_err(|e| section_error(prefix, None, e))?;
    magnitude(&field("mu"), s.mu, MU_RANGE, "kg/m")?;
    // The shorthand stiffnesses: positive (checked with their own message when the section is
    // built) and within the plausible range, so that their reciprocals stay finite.
    for (key, v) in [
        ("EA", s.ea.and_then(Rigidity::value)),
        ("GA2", s.ga2.and_then(Rigidity::value)),
        ("GA3", s.ga3.and_then(Rigidity::value)),
        ("GJ", s.gj.and_then(Rigidity::value)),
        ("EI2", s.ei2.and_then(Rigidity::value)),
        ("EI3", s.ei3.and_then(Rigidity::value)),
    ] {
        if let Some(v) = v {
            if v.is_finite() && v > 0.0 {
                let unit = if key.starts_with('E') && key != "EA" || key == "GJ" {
                    "N m^2"
                } else {
                    "N"
                };
                magnitude(&field(key), v, STIFFNESS_RANGE, unit)?;
            }
        }
    }

    let given: Vec<&str> = SHORTHAND_KEYS
        .iter()
        .zip([
            s.ea.is_some(),
            s.ga2.is_some(),
            s.ga3.is_some(),
            s.gj.is_some(),
            s.ei2.is_some(),
            s.ei3.is_some(),
            s.psi.is_some(),
        ])
        .filter_map(|(k, present)| present.then_some(*k))
        .collect();

    match (&s.stiffness, &s.compliance) {
        (Some(_), Some(_)) => Err(FieldError::new(
            field("compliance"),
            "give either `stiffness` or `compliance`, not both",
        )),
        (Some(k), None) | (None, Some(k)) => {
            let key = if s.stiffness.is_some() {
                "stiffness"
            } else {
                "compliance"
            };
            if !given.is_empty() {
                return Err(FieldError::new(
                    field(key),
                    format!(
                        "a full `{key}` matrix cannot be combined with the shorthand keys ({}); \
                         give either the shorthand or one 6x6 matrix",
                        given.join(", ")
                    ),
                ));
            }
            let matrix = matrix6(&field(key), k)?;
            let section = if key == "stiffness" {
                Section::from_stiffness(matrix, mass)
            } else {
                Section::from_compliance(matrix, mass)
            };
            let section = section.map_err(|e| section_error(prefix, Some(key), e))?;
            flexibility_bounded(&field(key), &section)?;
            Ok(section)
        }
        (None, None) => {
            let required = |v: Option<Rigidity>, key: &str| {
                v.ok_or_else(|| {
                    FieldError::new(
                        field(key),
                        "required field is missing (the stiffness shorthand needs GJ, EI2 and \
                         EI3, each a number or \"rigid\"; or give a 6x6 `stiffness` or \
                         `compliance` matrix)",
                    )
                })
            };
            let (gj, ei2, ei3) = (
                required(s.gj, "GJ")?,
                required(s.ei2, "EI2")?,
                required(s.ei3, "EI3")?,
            );
            let psi = s.psi.unwrap_or(0.0);
            if psi != 0.0 && (gj == Rigidity::Rigid || ei3 == Rigidity::Rigid) {
                return Err(FieldError::new(
                    field("psi"),
                    format!(
                        "psi = {psi} couples torsion and edgewise bending, but GJ or EI3 is \
                         \"rigid\"; give both a finite value or set psi = 0"
                    ),
                ));
            }
            // `Stiffness` has no rigid GJ, EI2, EI3: build with a placeholder of 1 and zero the
            // row and column of each rigid direction afterwards (a principal submatrix of a
            // positive semi-definite matrix bordered by zeros stays semi-definite).
            let placeholder = |r: Rigidity| r.value().unwrap_or(1.0);
            let stiffness = Stiffness {
                ea: s.ea.and_then(Rigidity::value),
                ga2: s.ga2.and_then(Rigidity::value),
                ga3: s.ga3.and_then(Rigidity::value),
                gj: placeholder(gj),
                ei2: placeholder(ei2),
                ei3: placeholder(ei3),
                psi,
            };
            let mut section = Section::from_properties(&stiffness, &inertia)
                .map_err(|e| section_error(prefix, None, e))?;
            for (i, r) in [(3, gj), (4, ei2), (5, ei3)] {
                if r == Rigidity::Rigid {
                    for j in 0..6 {
                        section.compliance[(i, j)] = 0.0;
                        section.compliance[(j, i)] = 0.0;
                    }
                }
            }
            Ok(section)
        }
    }
}

/// The section with every stiffness multiplied by `factor` (`[structure] stiffness_factor`): the
/// flexibility divided by it, so rigid (zero) entries stay rigid. The scaled flexibility is
/// checked against [`MAX_FLEXIBILITY`], naming the factor.
pub(crate) fn scaled(mut section: Section, factor: f64) -> Result<Section, FieldError> {
    if factor == 1.0 {
        return Ok(section);
    }
    section.compliance /= factor;
    flexibility_bounded("structure.stiffness_factor", &section)?;
    Ok(section)
}

/// Every flexibility entry finite and at most [`MAX_FLEXIBILITY`] (a stiffness matrix with a
/// tiny eigenvalue has a huge inverse).
fn flexibility_bounded(field: &str, section: &Section) -> Result<(), FieldError> {
    let worst = section.compliance.iter().fold(0.0f64, |m, x| {
        if x.is_finite() {
            m.max(x.abs())
        } else {
            f64::INFINITY
        }
    });
    if worst > MAX_FLEXIBILITY {
        return Err(FieldError::new(
            field,
            format!(
                "the flexibility matrix (the inverse of the stiffness) has an entry of {worst:e}, \
                 beyond the limit of {MAX_FLEXIBILITY:e}: a stiffness below {:e} in some \
                 direction is most likely a unit or typing error",
                1.0 / MAX_FLEXIBILITY
            ),
        ));
    }
    Ok(())
}

/// A 6x6 matrix from nested arrays, checking the shape and that all entries are finite.
fn matrix6(field: &str, rows: &[Vec<f64>]) -> Result<Matrix6<f64>, FieldError> {
    if rows.len() != 6 || rows.iter().any(|r| r.len() != 6) {
        let shape: Vec<String> = rows.iter().map(|r| r.len().to_string()).collect();
        return Err(FieldError::new(
            field,
            format!(
                "must be a 6x6 array of numbers (got {} rows of lengths [{}])",
                rows.len(),
                shape.join(", ")
            ),
        ));
    }
    let mut m = Matrix6::zeros();
    for (i, row) in rows.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(FieldError::new(
                    format!("{field}[{i}][{j}]"),
                    format!("must be finite (got {v})"),
                ));
            }
            m[(i, j)] = v;
        }
    }
    Ok(m)
}

/// Map a [`SectionError`] to the deck field it concerns. `matrix` is the key of a full
/// stiffness/compliance matrix if one was given.
fn section_error(prefix: &str, matrix: Option<&str>, e: SectionError) -> FieldError {
    let field = |k: &str| format!("{prefix}.{k}");
    match &e {
        SectionError::NotPositive { what, .. } => {
            let is_mass = matches!(*what, "mass per length mu" | "i11" | "i22" | "i33");
            let key = if *what == "mass per length mu" {
                "mu"
            } else {
                what
            };
            if is_mass {
                FieldError::new(
                    field(key),
                    format!("{e}: the sectional mass matrix is not positive definite"),
                )
            } else {
                FieldError::new(field(key), e.to_string())
            }
        }
        SectionError::CouplingOutOfRange(_) => FieldError::new(field("psi"), e.to_string()),
        SectionError::NotSymmetric { what, .. }
        | SectionError::NotPositiveDefinite { what, .. } => match (*what, matrix) {
            ("mass", _) => FieldError::new(
                prefix,
                format!("{e} (check i23 and the inertias i11, i22, i33)"),
            ),
            (_, Some(key)) => FieldError::new(field(key), e.to_string()),
            (_, None) => FieldError::new(prefix, e.to_string()),
        },
    }
}

/// Inertias of a section per unit length [kg m], b-components.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SectionInertias {
    /// Torsional inertia (about b1).
    pub i11: f64,
    /// Flatwise rotary inertia (about b2).
    pub i22: f64,
    /// Edgewise rotary inertia (about b3).
    pub i33: f64,
    /// Product of inertia in the b2-b3 plane (enters the inertia matrix as -i23).
    pub i23: f64,
}

/// Stiffness of a section as the deck gave it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SectionStiffness {
    /// The shorthand; `None` means rigid.
    Shorthand {
        /// Axial stiffness EA [N] (`None`: rigid).
        #[serde(rename = "EA")]
        ea: Option<f64>,
        /// Shear stiffness GA2 [N] (`None`: rigid).
        #[serde(rename = "GA2")]
        ga2: Option<f64>,
        /// Shear stiffness GA3 [N] (`None`: rigid).
        #[serde(rename = "GA3")]
        ga3: Option<f64>,
        /// Torsional stiffness GJ [N m^2] (`None`: rigid).
        #[serde(rename = "GJ")]
        gj: Option<f64>,
        /// Flatwise bending stiffness EI2 [N m^2] (`None`: rigid).
        #[serde(rename = "EI2")]
        ei2: Option<f64>,
        /// Edgewise bending stiffness EI3 [N m^2] (`None`: rigid).
        #[serde(rename = "EI3")]
        ei3: Option<f64>,
        /// Torsion/edgewise coupling on the flexibility.
        psi: f64,
    },
    /// A full 6x6 stiffness matrix K (rows).
    Stiffness(Vec<Vec<f64>>),
    /// A full 6x6 flexibility matrix S (rows).
    Compliance(Vec<Vec<f64>>),
}

/// The derived values of one member's section, as the solver uses them (`static --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionSummary {
    /// Member name.
    pub member: String,
    /// Mass per unit length mu [kg/m].
    pub mu: f64,
    /// Mass-centre offset from the reference axis [m], b-components [cg2, cg3].
    pub cg: [f64; 2],
    /// The sign convention of `cg`, in words.
    pub cg_convention: &'static str,
    /// Inertias about the mass centre (what the mass matrix is built from).
    pub inertia_about_mass_centre: SectionInertias,
    /// Inertias about the reference axis (parallel-axis theorem).
    pub inertia_about_reference_axis: SectionInertias,
    /// The stiffness used.
    pub stiffness: SectionStiffness,
    /// The 6x6 flexibility matrix S used by the solver (rows; 0 = rigid direction).
    pub compliance: Vec<Vec<f64>>,
}

/// Words for the sign convention of `cg`.
pub(crate) const CG_CONVENTION: &str = "cg = [cg2, cg3] is the offset of the mass centre from \
     the beam reference axis in metres; cg2 positive toward b2 (toward the leading edge of a \
     lifting surface), cg3 positive toward b3";

/// The summary of member `name`'s section; `inertia` and `section` as built by the mesh.
pub(crate) fn summary(
    name: &str,
    s: &SectionInput,
    inertia: &Inertia,
    section: &Section,
) -> SectionSummary {
    let [c2, c3] = inertia.cg;
    let mu = inertia.mu;
    let rows = |m: &Matrix6<f64>| -> Vec<Vec<f64>> {
        (0..6)
            .map(|i| (0..6).map(|j| m[(i, j)]).collect())
            .collect()
    };
    let stiffness = match (&s.stiffness, &s.compliance) {
        (Some(k), _) => SectionStiffness::Stiffness(k.clone()),
        (None, Some(c)) => SectionStiffness::Compliance(c.clone()),
        (None, None) => SectionStiffness::Shorthand {
            ea: s.ea.and_then(Rigidity::value),
            ga2: s.ga2.and_then(Rigidity::value),
            ga3: s.ga3.and_then(Rigidity::value),
            gj: s.gj.and_then(Rigidity::value),
            ei2: s.ei2.and_then(Rigidity::value),
            ei3: s.ei3.and_then(Rigidity::value),
            psi: s.psi.unwrap_or(0.0),
        },
    };
    SectionSummary {
        member: name.to_owned(),
        mu,
        cg: inertia.cg,
        cg_convention: CG_CONVENTION,
        inertia_about_mass_centre: SectionInertias {
            i11: inertia.i11,
            i22: inertia.i22,
            i33: inertia.i33,
            i23: inertia.i23,
        },
        inertia_about_reference_axis: SectionInertias {
            i11: inertia.i11 + mu * (c2 * c2 + c3 * c3),
            i22: inertia.i22 + mu * c3 * c3,
            i33: inertia.i33 + mu * c2 * c2,
            i23: inertia.i23 + mu * c2 * c3,
        },
        stiffness,
        compliance: rows(&section.compliance),
    }
}
