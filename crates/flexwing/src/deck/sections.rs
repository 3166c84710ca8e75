//! `[members.NAME.section]` to [`Section`]: pick the stiffness form, build the mass matrix and
//! translate [`SectionError`]s into errors on the deck field that caused them.

use nalgebra::Matrix6;

use super::schema::{Rigidity, SectionInput};
use super::validate::limits::{MAX_FLEXIBILITY, MU_RANGE, STIFFNESS_RANGE};
use super::validate::magnitude;
use super::FieldError;
use crate::section::{Inertia, Section, SectionError, Stiffness};

/// Deck keys of the stiffness shorthand.
const SHORTHAND_KEYS: [&str; 7] = ["EA", "GA2", "GA3", "GJ", "EI2", "EI3", "psi"];

/// Build the section of member `member`; `prefix` is its field path (`members.NAME.section`).
pub(crate) fn build(prefix: &str, s: &SectionInput) -> Result<Section, FieldError> {
    let field = |k: &str| format!("{prefix}.{k}");
    let inertia = Inertia {
        mu: s.mu,
        cg: s.cg,
        i11: s.i11,
        i22: s.i22,
        i33: s.i33,
        i23: s.i23,
    };
    for (key, v) in [("i23", s.i23), ("cg", s.cg[0]), ("cg", s.cg[1])] {
        if !v.is_finite() {
            return Err(FieldError::new(
                field(key),
                format!("must be finite (got {v})"),
            ));
        }
    }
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
        ("GJ", s.gj),
        ("EI2", s.ei2),
        ("EI3", s.ei3),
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
            let required = |v: Option<f64>, key: &str| {
                v.ok_or_else(|| {
                    FieldError::new(
                        field(key),
                        "required field is missing (the stiffness shorthand needs GJ, EI2 and \
                         EI3; or give a 6x6 `stiffness` or `compliance` matrix)",
                    )
                })
            };
            let stiffness = Stiffness {
                ea: s.ea.and_then(Rigidity::value),
                ga2: s.ga2.and_then(Rigidity::value),
                ga3: s.ga3.and_then(Rigidity::value),
                gj: required(s.gj, "GJ")?,
                ei2: required(s.ei2, "EI2")?,
                ei3: required(s.ei3, "EI3")?,
                psi: s.psi.unwrap_or(0.0),
            };
            Section::from_properties(&stiffness, &inertia)
                .map_err(|e| section_error(prefix, None, e))
        }
    }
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
