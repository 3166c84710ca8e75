//! The study file (TOML) as written, and its checks into the typed [`StudySpec`].
//!
//! The raw tables are deserialized with the deck's path-aware deserializer (so a wrong type
//! names its field), then each design and analysis is checked by hand: a field that the chosen
//! `type` does not use is an error, not silently ignored.

use serde::Deserialize;

use super::{Analysis, Design, GridAxis, LhsRange, StudyError};
use crate::deck::limits;

/// Most points one study may have (a grid's product of counts included).
pub const MAX_POINTS: usize = 1_000_000;
/// Most speeds of one flutter sweep (as `flexwing flutter --speeds`).
pub const MAX_SWEEP_SPEEDS: usize = 10_000;
/// Most modes a `modes` analysis or a flutter sweep may track.
pub const MAX_MODES: usize = 500;

/// A study file, checked: which deck, the fixed overrides, the design, the analysis.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StudySpec {
    /// File name used in error messages.
    pub file_name: String,
    /// `title`, for reports.
    pub title: String,
    /// `deck`: the deck file, relative to the study file; None for the built-in deck (the
    /// Patil wing, or the Patil aircraft for a `trim` analysis).
    pub deck: Option<String>,
    /// `set`: overrides applied to the deck before the design's values (`--set` notation).
    pub set: Vec<String>,
    /// The points.
    pub design: Design,
    /// What is computed at each point.
    pub analysis: Analysis,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a study (a TOML document)")]
struct StudyInput {
    title: Option<String>,
    deck: Option<String>,
    set: Option<Vec<String>>,
    design: DesignInput,
    analysis: AnalysisInput,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [design] table")]
struct DesignInput {
    #[serde(rename = "type")]
    kind: String,
    params: Option<Vec<ParamInput>>,
    count: Option<i64>,
    seed: Option<i64>,
    paths: Option<Vec<String>>,
    points: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [[design.params]] table")]
struct ParamInput {
    path: String,
    values: Option<Vec<f64>>,
    from: Option<f64>,
    to: Option<f64>,
    count: Option<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "an [analysis] table")]
struct AnalysisInput {
    #[serde(rename = "type")]
    kind: String,
    points: Option<Vec<String>>,
    count: Option<i64>,
    deformed: Option<bool>,
    aero: Option<bool>,
    speeds: Option<String>,
    linear: Option<bool>,
    modes: Option<i64>,
    speed: Option<f64>,
}

impl StudySpec {
    /// Parse and check a study file held in memory (`file_name` is for messages only). The
    /// deck itself is checked by [`super::Study::new`].
    pub fn from_toml(text: &str, file_name: &str) -> Result<Self, StudyError> {
        let err = |field: &str, message: String| StudyError::new(file_name, field, message);
        let value: toml::Value = text
            .parse::<toml::Table>()
            .map(toml::Value::Table)
            .map_err(|e: toml::de::Error| {
                let at = e
                    .span()
                    .map(|s| {
                        let line = text[..s.start].matches('\n').count() + 1;
                        format!(" at line {line}")
                    })
                    .unwrap_or_default();
                err(
                    "",
                    format!("TOML syntax error{at}: {}", e.message().trim_end()),
                )
            })?;
        let input: StudyInput = crate::deck::de::from_value(&value).map_err(|e| {
            let e = crate::deck::FieldError::from(e);
            err(&e.field, e.message)
        })?;
        let set = input.set.unwrap_or_default();
        for (i, s) in set.iter().enumerate() {
            if !s.contains('=') {
                return Err(err(
                    &format!("set[{i}]"),
                    format!("`{s}` is not an override; expected `path=value`"),
                ));
            }
        }
        Ok(Self {
            file_name: file_name.to_owned(),
            title: input.title.unwrap_or_default(),
            deck: input.deck,
            set,
            design: design(input.design, &err)?,
            analysis: analysis(input.analysis, &err)?,
        })
    }
}

type Err<'a> = &'a dyn Fn(&str, String) -> StudyError;

/// A count field: at least `min`, at most `max`.
fn count(field: &str, v: i64, min: i64, max: usize, err: Err) -> Result<usize, StudyError> {
    if v < min || v as u64 > max as u64 {
        return Err(err(
            field,
            format!("must be between {min} and {max} (got {v})"),
        ));
    }
    Ok(v as usize)
}

/// Refuse the fields of `present` (name, given) that the kind does not use.
fn unused(
    table: &str,
    kind: &str,
    fields: &str,
    present: &[(&str, bool)],
    err: Err,
) -> Result<(), StudyError> {
    match present.iter().find(|(_, given)| *given) {
        Some((name, _)) => Err(err(
            &format!("{table}.{name}"),
            format!("a `{kind}` {table} has no such field (its fields: {fields})"),
        )),
        None => Ok(()),
    }
}

fn finite(field: &str, v: f64, err: Err) -> Result<f64, StudyError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(field, format!("must be a finite number (got {v})")))
    }
}

fn design(d: DesignInput, err: Err) -> Result<Design, StudyError> {
    let missing = |f: &str| err(&format!("design.{f}"), "required field is missing".into());
    match d.kind.as_str() {
        "grid" => {
            unused(
                "design",
                "grid",
                "type, params",
                &[
                    ("count", d.count.is_some()),
                    ("seed", d.seed.is_some()),
                    ("paths", d.paths.is_some()),
                    ("points", d.points.is_some()),
                ],
                err,
            )?;
            let params = d.params.ok_or_else(|| missing("params"))?;
            if params.is_empty() {
                return Err(err(
                    "design.params",
                    "a grid needs at least one parameter".into(),
                ));
            }
            let mut axes = Vec::new();
            let mut total: usize = 1;
            for (i, p) in params.into_iter().enumerate() {
                let at = format!("design.params[{i}]");
                let values = grid_values(&at, &p, err)?;
                total = total.saturating_mul(values.len());
                axes.push(GridAxis {
                    path: p.path,
                    values,
                });
            }
            if total > MAX_POINTS {
                return Err(err(
                    "design.params",
                    format!("the grid has {total} points, more than the limit of {MAX_POINTS}"),
                ));
            }
            Ok(Design::Grid(axes))
        }
        "list" => {
            unused(
                "design",
                "list",
                "type, paths, points",
                &[
                    ("count", d.count.is_some()),
                    ("seed", d.seed.is_some()),
                    ("params", d.params.is_some()),
                ],
                err,
            )?;
            let paths = d.paths.ok_or_else(|| missing("paths"))?;
            let points = d.points.ok_or_else(|| missing("points"))?;
            if paths.is_empty() {
                return Err(err("design.paths", "a list needs at least one path".into()));
            }
            if points.is_empty() || points.len() > MAX_POINTS {
                return Err(err(
                    "design.points",
                    format!(
                        "a list needs between 1 and {MAX_POINTS} points (got {})",
                        points.len()
                    ),
                ));
            }
            for (k, p) in points.iter().enumerate() {
                if p.len() != paths.len() {
                    return Err(err(
                        &format!("design.points[{k}]"),
                        format!(
                            "has {} values but `paths` names {} ({})",
                            p.len(),
                            paths.len(),
                            paths.join(", ")
                        ),
                    ));
                }
                for (j, &v) in p.iter().enumerate() {
                    finite(&format!("design.points[{k}][{j}]"), v, err)?;
                }
            }
            Ok(Design::List { paths, points })
        }
        "lhs" => {
            unused(
                "design",
                "lhs",
                "type, count, seed, params",
                &[("paths", d.paths.is_some()), ("points", d.points.is_some())],
                err,
            )?;
            let n = count(
                "design.count",
                d.count.ok_or_else(|| missing("count"))?,
                1,
                MAX_POINTS,
                err,
            )?;
            let seed = d.seed.ok_or_else(|| missing("seed"))?;
            if seed < 0 {
                return Err(err(
                    "design.seed",
                    format!("must be a non-negative integer (got {seed})"),
                ));
            }
            let params = d.params.ok_or_else(|| missing("params"))?;
            if params.is_empty() {
                return Err(err(
                    "design.params",
                    "a Latin hypercube needs at least one parameter".into(),
                ));
            }
            let mut ranges = Vec::new();
            for (i, p) in params.into_iter().enumerate() {
                let at = format!("design.params[{i}]");
                unused(
                    &at,
                    "lhs",
                    "path, from, to",
                    &[("values", p.values.is_some()), ("count", p.count.is_some())],
                    err,
                )?;
                let from = finite(
                    &format!("{at}.from"),
                    p.from.ok_or_else(|| {
                        err(&format!("{at}.from"), "required field is missing".into())
                    })?,
                    err,
                )?;
                let to = finite(
                    &format!("{at}.to"),
                    p.to.ok_or_else(|| {
                        err(&format!("{at}.to"), "required field is missing".into())
                    })?,
                    err,
                )?;
                if to <= from {
                    return Err(err(
                        &format!("{at}.to"),
                        format!("must be greater than `from` ({from}; got {to})"),
                    ));
                }
                ranges.push(LhsRange {
                    path: p.path,
                    from,
                    to,
                });
            }
            Ok(Design::Lhs {
                count: n,
                seed: seed as u64,
                ranges,
            })
        }
        other => Err(err(
            "design.type",
            format!("unknown design `{other}`; expected one of grid, list, lhs"),
        )),
    }
}

/// The values of one grid parameter: `values`, or `count` equally spaced from `from` to `to`.
fn grid_values(at: &str, p: &ParamInput, err: Err) -> Result<Vec<f64>, StudyError> {
    match (&p.values, p.from, p.to, p.count) {
        (Some(values), None, None, None) => {
            if values.is_empty() {
                return Err(err(&format!("{at}.values"), "must not be empty".into()));
            }
            for (k, &v) in values.iter().enumerate() {
                finite(&format!("{at}.values[{k}]"), v, err)?;
            }
            Ok(values.clone())
        }
        (None, Some(from), Some(to), Some(n)) => {
            let from = finite(&format!("{at}.from"), from, err)?;
            let to = finite(&format!("{at}.to"), to, err)?;
            let n = count(&format!("{at}.count"), n, 2, MAX_POINTS, err)?;
            if to <= from {
                return Err(err(
                    &format!("{at}.to"),
                    format!("must be greater than `from` ({from}; got {to})"),
                ));
            }
            // The ends exactly, the inside by linear interpolation.
            Ok((0..n)
                .map(|k| match k {
                    0 => from,
                    k if k + 1 == n => to,
                    k => from + (to - from) * (k as f64 / (n - 1) as f64),
                })
                .collect())
        }
        _ => Err(err(
            at,
            "give either `values = [...]` or all three of `from`, `to` and `count`".into(),
        )),
    }
}

fn analysis(a: AnalysisInput, err: Err) -> Result<Analysis, StudyError> {
    let kind = a.kind.as_str();
    match kind {
        "static" => {
            unused(
                "analysis",
                kind,
                "type, points",
                &[
                    ("count", a.count.is_some()),
                    ("deformed", a.deformed.is_some()),
                    ("aero", a.aero.is_some()),
                    ("speeds", a.speeds.is_some()),
                    ("linear", a.linear.is_some()),
                    ("modes", a.modes.is_some()),
                    ("speed", a.speed.is_some()),
                ],
                err,
            )?;
            Ok(Analysis::Static { points: a.points })
        }
        "modes" => {
            unused(
                "analysis",
                kind,
                "type, count, deformed, aero",
                &[
                    ("points", a.points.is_some()),
                    ("speeds", a.speeds.is_some()),
                    ("linear", a.linear.is_some()),
                    ("modes", a.modes.is_some()),
                    ("speed", a.speed.is_some()),
                ],
                err,
            )?;
            Ok(Analysis::Modes {
                count: count("analysis.count", a.count.unwrap_or(6), 1, MAX_MODES, err)?,
                deformed: a.deformed.unwrap_or(false),
                aero: a.aero.unwrap_or(false),
            })
        }
        "flutter" => {
            unused(
                "analysis",
                kind,
                "type, speeds, linear, modes",
                &[
                    ("points", a.points.is_some()),
                    ("count", a.count.is_some()),
                    ("deformed", a.deformed.is_some()),
                    ("aero", a.aero.is_some()),
                    ("speed", a.speed.is_some()),
                ],
                err,
            )?;
            let spec = a.speeds.ok_or_else(|| {
                err(
                    "analysis.speeds",
                    "required field is missing (FROM:TO:STEP in m/s)".into(),
                )
            })?;
            let (from, to, step) = speeds(&spec).map_err(|m| err("analysis.speeds", m))?;
            Ok(Analysis::Flutter {
                from,
                to,
                step,
                linear: a.linear.unwrap_or(false),
                modes: count("analysis.modes", a.modes.unwrap_or(6), 1, MAX_MODES, err)?,
            })
        }
        "trim" => {
            unused(
                "analysis",
                kind,
                "type, speed",
                &[
                    ("points", a.points.is_some()),
                    ("count", a.count.is_some()),
                    ("deformed", a.deformed.is_some()),
                    ("aero", a.aero.is_some()),
                    ("speeds", a.speeds.is_some()),
                    ("linear", a.linear.is_some()),
                    ("modes", a.modes.is_some()),
                ],
                err,
            )?;
            if let Some(u) = a.speed {
                if !(u.is_finite() && (limits::MIN_AIRSPEED..=limits::MAX_SPEED).contains(&u)) {
                    return Err(err(
                        "analysis.speed",
                        format!(
                            "must be a flight speed between {} and {:e} m/s (got {u})",
                            limits::MIN_AIRSPEED,
                            limits::MAX_SPEED
                        ),
                    ));
                }
            }
            Ok(Analysis::Trim { speed: a.speed })
        }
        other => Err(err(
            "analysis.type",
            format!("unknown analysis `{other}`; expected one of static, modes, flutter, trim"),
        )),
    }
}

/// `FROM:TO:STEP` [m/s], with the limits of `flexwing flutter --speeds`.
fn speeds(spec: &str) -> Result<(f64, f64, f64), String> {
    let parts: Vec<&str> = spec.split(':').collect();
    let [from, to, step] = parts.as_slice() else {
        return Err(format!("expected FROM:TO:STEP in m/s, got `{spec}`"));
    };
    let number = |s: &str, what: &str| -> Result<f64, String> {
        match s.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!("{what} `{s}` is not a finite number")),
        }
    };
    let (from, to, step) = (
        number(from, "FROM")?,
        number(to, "TO")?,
        number(step, "STEP")?,
    );
    if from < limits::MIN_AIRSPEED {
        return Err(format!(
            "FROM must be at least {} m/s (got {from}); the airloads need a nonzero airspeed",
            limits::MIN_AIRSPEED
        ));
    }
    if to > limits::MAX_SPEED {
        return Err(format!(
            "TO must be at most {:e} m/s (got {to})",
            limits::MAX_SPEED
        ));
    }
    if !(to > from && step > 0.0) {
        return Err(format!("need FROM < TO and STEP > 0 (got {spec})"));
    }
    if (to - from) / step + 1.0 > MAX_SWEEP_SPEEDS as f64 {
        return Err(format!(
            "{spec} is more than {MAX_SWEEP_SPEEDS} speeds; every crossing is refined to \
             0.01 m/s anyway: use a coarser STEP"
        ));
    }
    Ok((from, to, step))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(text: &str) -> String {
        StudySpec::from_toml(text, "s.toml")
            .unwrap_err()
            .to_string()
    }

    const FLUTTER: &str = "[analysis]\ntype = \"flutter\"\nspeeds = \"5:40:1\"\n";

    #[test]
    fn a_grid_with_count_values_has_its_ends_exactly() {
        let text = format!(
            "[design]\ntype = \"grid\"\nparams = [{{ path = \"a\", from = 0.1, to = 0.7, count = 4 }}]\n{FLUTTER}"
        );
        let spec = StudySpec::from_toml(&text, "s.toml").unwrap();
        let Design::Grid(axes) = &spec.design else {
            panic!("{:?}", spec.design)
        };
        assert_eq!(axes[0].values.len(), 4);
        assert_eq!((axes[0].values[0], axes[0].values[3]), (0.1, 0.7));
        assert!((axes[0].values[1] - 0.3).abs() < 1e-15);
        assert_eq!(
            spec.analysis,
            Analysis::Flutter {
                from: 5.0,
                to: 40.0,
                step: 1.0,
                linear: false,
                modes: 6
            }
        );
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        let list = |points: &str| {
            format!(
                "[design]\ntype = \"list\"\npaths = [\"a\", \"b\"]\npoints = {points}\n{FLUTTER}"
            )
        };
        assert_eq!(
            error(&list("[[1.0, 2.0], [3.0]]")),
            "s.toml: design.points[1]: has 1 values but `paths` names 2 (a, b)"
        );
        assert!(error(&format!("colour = 1\n{}", list("[[1.0, 2.0]]")))
            .starts_with("s.toml: colour: unknown field `colour`"));
        assert!(error(&list("[[1.0, 2.0]]").replace("\"list\"", "\"lhs\""))
            .starts_with("s.toml: design.paths: a `lhs` design has no such field"));
        assert!(error(&list("[[1.0, 2.0]]").replace("5:40:1", "0:40:1"))
            .starts_with("s.toml: analysis.speeds: FROM must be at least 0.01 m/s"));
        assert!(error("[design]\ntype = \"grid\"\n").starts_with("s.toml: analysis:"));
        assert!(
            error(&list("[[1.0, 2.0]]").replace("[design]", "[design]\nseed = 1"))
                .starts_with("s.toml: design.seed: a `list` design has no such field")
        );
        assert!(error("[design\n").starts_with("s.toml: TOML syntax error at line 1"));
    }
}
