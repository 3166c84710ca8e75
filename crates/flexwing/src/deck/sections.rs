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
    if s.massless {
        for (key, present) in [
            ("mu", s.mu.is_some()),
            ("i11", s.i11.is_some()),
            ("i22", s.i22.is_some()),
            ("i33", s.i33.is_some()),
            ("i23", s.i23 != 0.0),
            ("cg", s.cg.is_some()),
            ("cg_chord", s.cg_chord.is_some()),
            ("inertia_about", s.inertia_about != InertiaAxis::MassCentre),
        ] {
            if present {
                return Err(FieldError::new(
                    field(key),
                    format!(
                        "a massless section (massless = true) has no distributed mass: remove \
                         `{key}` (its inertia is that of the [[lumped_masses]] smeared into its \
                         elements), or set massless = false"
                    ),
                ));
            }
        }
        return Ok(Inertia {
            mu: 0.0,
            cg: [0.0, 0.0],
            i11: 0.0,
            i22: 0.0,
            i33: 0.0,
            i23: 0.0,
        });
    }
    let required = |v: Option<f64>, key: &str| {
        v.ok_or_else(|| {
            FieldError::new(
                field(key),
                "required field is missing (a section needs mu, i11, i22 and i33; or \
                 `massless = true` for one whose mass is all in [[lumped_masses]])",
            )
        })
    };
    let (mu, i11, i22, i33) = (
        required(s.mu, "mu")?,
        required(s.i11, "i11")?,
        required(s.i22, "i22")?,
        required(s.i33, "i33")?,
    );
    for (key, v) in [("i23", s.i23), ("cg", cg[0]), ("cg", cg[1])] {
        if !v.is_finite() {
            return Err(FieldError::new(
                field(key),
                format!("must be finite (got {v})"),
            ));
        }
    }
    let mut inertia = Inertia {
        mu,
        cg,
        i11,
        i22,
        i33,
        i23: s.i23,
    };
    // Convert only a sensible input: a non-positive mu or inertia is reported as given by the
    // mass-matrix checks.
    if s.inertia_about == InertiaAxis::ReferenceAxis && mu.is_finite() && mu > 0.0 {
        let [c2, c3] = cg;
        for (key, given, d2, what, slot) in [
            (
                "i11",
                i11,
                c2 * c2 + c3 * c3,
                "cg2^2 + cg3^2",
                &mut inertia.i11,
            ),
            ("i22", i22, c3 * c3, "cg3^2", &mut inertia.i22),
            ("i33", i33, c2 * c2, "cg2^2", &mut inertia.i33),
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
    // A massless section is built with a placeholder (unit) inertia, which passes the mass
    // checks, and its mass matrix zeroed at the end; the model-wide check in the mesh makes
    // sure the lumped masses give each of its elements a positive definite mass matrix.
    let inertia = if s.massless {
        Inertia {
            mu: 1.0,
            cg: [0.0, 0.0],
            i11: 1.0,
            i22: 1.0,
            i33: 1.0,
            i23: 0.0,
        }
    } else {
        *inertia
    };
    let mass = inertia
        .mass_matrix()
        .map_err(|e| section_error(prefix, None, e))?;
    if !s.massless {
        magnitude(&field("mu"), inertia.mu, MU_RANGE, "kg/m")?;
    }
    let mut section = stiffness_section(prefix, s, &inertia, mass)?;
    if s.massless {
        section.mass = Matrix6::zeros();
    }
    Ok(section)
}

/// The section of `s` with the mass matrix `mass` (of `inertia`): the stiffness shorthand or
/// the full matrix, checked.
fn stiffness_section(
    prefix: &str,
    s: &SectionInput,
    inertia: &Inertia,
    mass: Matrix6<f64>,
) -> Result<Section, FieldError> {
    let field = |k: &str| format!("{prefix}.{k}");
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

    if let Some(k4) = &s.stiffness4 {
        let others: Vec<&str> = given
            .iter()
            .copied()
            .chain(s.stiffness.as_ref().map(|_| "stiffness"))
            .chain(s.compliance.as_ref().map(|_| "compliance"))
            .collect();
        if !others.is_empty() {
            return Err(FieldError::new(
                field("stiffness4"),
                format!(
                    "a `stiffness4` matrix cannot be combined with {}; give one form of the \
                     stiffness",
                    others.join(", ")
                ),
            ));
        }
        let compliance = compliance_of_stiffness4(&field("stiffness4"), k4)?;
        let section = Section::from_compliance(compliance, mass)
            .map_err(|e| section_error(prefix, Some("stiffness4"), e))?;
        flexibility_bounded(&field("stiffness4"), &section)?;
        return Ok(section);
    }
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
            let mut section = Section::from_properties(&stiffness, inertia)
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

/// Rows and columns of the 6x6 section (extension, shear 2, shear 3, torsion, bending about
/// b2, bending about b3) that the 4x4 `stiffness4` (extension, torsion, bending about b2,
/// bending about b3) fills.
pub const STIFFNESS4_INDICES: [usize; 4] = [0, 3, 4, 5];

/// The 6x6 flexibility of a 4x4 stiffness with rigid shears: the inverse of the 4x4 in rows and
/// columns [`STIFFNESS4_INDICES`], zero elsewhere. Checks the shape, finiteness, symmetry (to
/// 1e-9 relative) and positive definiteness of the 4x4, each error naming `field`.
pub(crate) fn compliance_of_stiffness4(
    field: &str,
    rows: &[Vec<f64>],
) -> Result<Matrix6<f64>, FieldError> {
    let k: nalgebra::Matrix4<f64> = square_matrix(
        field,
        rows,
        "extension, torsion, bending about b2, bending about b3; ",
    )?;
    for i in 0..4 {
        for j in 0..i {
            let scale = (k[(i, i)].abs() * k[(j, j)].abs())
                .sqrt()
                .max(f64::MIN_POSITIVE);
            if (k[(i, j)] - k[(j, i)]).abs() > 1e-9 * scale {
                return Err(FieldError::new(
                    format!("{field}[{i}][{j}]"),
                    format!(
                        "the 4x4 stiffness must be symmetric: entry [{i}][{j}] = {} differs from \
                         [{j}][{i}] = {}",
                        k[(i, j)],
                        k[(j, i)]
                    ),
                ));
            }
        }
    }
    let k = (k + k.transpose()) * 0.5;
    let inverse = k
        .cholesky()
        .map(|c| c.inverse())
        .filter(|s| s.iter().all(|x| x.is_finite()))
        .ok_or_else(|| {
            FieldError::new(
                field,
                "the 4x4 stiffness is not positive definite (a coupling larger than the \
                 stiffnesses it couples allow, or a non-positive diagonal)",
            )
        })?;
    let mut s = Matrix6::zeros();
    for (a, &i) in STIFFNESS4_INDICES.iter().enumerate() {
        for (b, &j) in STIFFNESS4_INDICES.iter().enumerate() {
            s[(i, j)] = inverse[(a, b)];
        }
    }
    // Exactly symmetric, as the section checks want it.
    Ok((s + s.transpose()) * 0.5)
}

/// A 6x6 matrix from nested arrays, checking the shape and that all entries are finite.
fn matrix6(field: &str, rows: &[Vec<f64>]) -> Result<Matrix6<f64>, FieldError> {
    square_matrix(field, rows, "")
}

/// An N x N matrix from nested arrays, checking the shape and that all entries are finite;
/// `meaning` (empty, or e.g. "extension, torsion, ...; ") starts the parenthesis of the shape
/// error.
fn square_matrix<const N: usize>(
    field: &str,
    rows: &[Vec<f64>],
    meaning: &str,
) -> Result<nalgebra::SMatrix<f64, N, N>, FieldError> {
    if rows.len() != N || rows.iter().any(|r| r.len() != N) {
        let shape: Vec<String> = rows.iter().map(|r| r.len().to_string()).collect();
        return Err(FieldError::new(
            field,
            format!(
                "must be a {N}x{N} array of numbers ({meaning}got {} rows of lengths [{}])",
                rows.len(),
                shape.join(", ")
            ),
        ));
    }
    let mut m = nalgebra::SMatrix::<f64, N, N>::zeros();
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
    /// A 4x4 stiffness of extension, torsion and the two bendings, shears rigid (rows).
    Stiffness4(Vec<Vec<f64>>),
}

/// The derived values of one member's section, as the solver uses them (`static --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionSummary {
    /// Member name.
    pub member: String,
    /// The segment of the member's polyline, for a member with `segment_sections` (absent
    /// otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub segment: Option<usize>,
    /// Whether the section is massless (`massless = true`: mu and the inertias are zero, the
    /// lumped masses carry the inertia).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub massless: bool,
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
        _ if s.stiffness4.is_some() => {
            SectionStiffness::Stiffness4(s.stiffness4.clone().unwrap_or_default())
        }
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
        segment: None,
        massless: s.massless,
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
