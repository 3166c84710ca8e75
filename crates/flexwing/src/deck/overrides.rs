//! `--set path=value` overrides, applied to the parsed TOML tree before it is deserialized.
//!
//! * `value` is parsed as a TOML value (`32`, `1e4`, `"rigid"`, `[0, 0, 1]`, `true`); anything
//!   that does not parse is taken as a bare string, so `EA=rigid` works without quotes.
//! * `path` is a dotted key path with optional `[i]` indices into arrays
//!   (`point_loads[0].force`, `points.tip[0]`).
//! * If the first key is not a top-level key (of the schema or of the deck) but names a
//!   member, the path is resolved under `members.` (`wing.elements=32` means
//!   `members.wing.elements=32`).
//! * A key may be set in an existing table even if it is absent there; a typo is then caught as
//!   an unknown field by the schema. Intermediate tables must exist, except the optional
//!   top-level tables and arrays of tables of the schema (`[solver]`, `[gravity]`,
//!   `[[point_loads]]`, ...), which are created empty, and a new entry appended to an array of
//!   tables (index equal to its length).

use toml::{Table, Value};

use super::FieldError;

/// Every top-level key of the schema; these never resolve to a member of the same name.
const TOP_LEVEL_KEYS: &[&str] = &[
    "title",
    "points",
    "supports",
    "members",
    "point_loads",
    "distributed_loads",
    "lumped_masses",
    "gravity",
    "frame",
    "solver",
    "flight",
    "structure",
    "controls",
    "trim",
];

/// Optional top-level tables that an override may create.
const CREATABLE_TABLES: &[&str] = &[
    "points",
    "supports",
    "members",
    "gravity",
    "frame",
    "solver",
    "flight",
    "structure",
    "controls",
    "trim",
];

/// Optional top-level arrays of tables that an override may create (by appending entry 0).
const CREATABLE_ARRAYS: &[&str] = &["point_loads", "distributed_loads", "lumped_masses"];

/// One step of an override path.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// Apply every override in order.
pub(crate) fn apply(root: &mut Table, overrides: &[String]) -> Result<(), FieldError> {
    overrides.iter().try_for_each(|o| apply_one(root, o))
}

fn apply_one(root: &mut Table, text: &str) -> Result<(), FieldError> {
    let malformed = |why: &str| {
        FieldError::new(
            "--set",
            format!("malformed override `{text}`: {why}; expected `path=value`"),
        )
    };
    let (path, raw) = text.split_once('=').ok_or_else(|| malformed("no `=`"))?;
    let path = path.trim();
    let raw = raw.trim();
    if path.is_empty() {
        return Err(malformed("empty path"));
    }
    if raw.is_empty() {
        return Err(malformed("empty value"));
    }
    let mut steps = parse_path(path).map_err(|why| malformed(&why))?;
    let value = raw
        .parse::<Value>()
        .unwrap_or_else(|_| Value::String(raw.to_owned()));

    let bad_path =
        |why: String| FieldError::new(path, format!("cannot apply override `{text}`: {why}"));

    // Resolve `member.…` to `members.member.…`.
    resolve_member(root, &mut steps);

    let mut current = root;
    let mut walked = String::new();
    let mut i = 0;
    while i + 1 < steps.len() {
        let Step::Key(key) = &steps[i] else {
            return Err(bad_path("a path must start with a key".to_owned()));
        };
        let here = extend(&walked, &steps[i]);
        if !current.contains_key(key.as_str()) {
            let indexed = matches!(steps.get(i + 1), Some(Step::Index(_)));
            if walked.is_empty() && CREATABLE_TABLES.contains(&key.as_str()) && !indexed {
                current.insert(key.clone(), Value::Table(Table::new()));
            } else if walked.is_empty() && CREATABLE_ARRAYS.contains(&key.as_str()) && indexed {
                current.insert(key.clone(), Value::Array(Vec::new()));
            } else if walked.is_empty() {
                return Err(bad_path(format!(
                    "`{key}` is neither a table of the deck nor the name of a member"
                )));
            } else {
                return Err(bad_path(format!("there is no table `{here}` in the deck")));
            }
        }
        let mut slot = match current.get_mut(key.as_str()) {
            Some(v) => v,
            None => return Err(bad_path(format!("there is no table `{here}` in the deck"))),
        };
        walked = here;
        i += 1;
        // Follow any indices into arrays.
        while let Some(Step::Index(index)) = steps.get(i) {
            let index = *index;
            let here = extend(&walked, &steps[i]);
            let is_last = i + 1 == steps.len();
            let Value::Array(items) = slot else {
                return Err(bad_path(format!(
                    "`{walked}` is {}, not an array",
                    describe(slot)
                )));
            };
            if is_last {
                if index < items.len() {
                    items[index] = value;
                    return Ok(());
                }
                return Err(bad_path(format!(
                    "index {index} is out of range: `{walked}` has {} entries",
                    items.len()
                )));
            }
            let all_tables = items.iter().all(Value::is_table);
            if index == items.len() && all_tables {
                items.push(Value::Table(Table::new()));
            } else if index == items.len() {
                return Err(bad_path(format!(
                    "index {index} is out of range: `{walked}` has {} entries, and it is not an \
                     array of tables that a new entry could be appended to",
                    items.len()
                )));
            } else if index > items.len() {
                return Err(bad_path(format!(
                    "index {index} is out of range: `{walked}` has {} entries (an index equal to \
                     the count appends a new one)",
                    items.len()
                )));
            }
            slot = &mut items[index];
            walked = here;
            i += 1;
        }
        current = match slot {
            Value::Table(t) => t,
            other => {
                return Err(bad_path(format!(
                    "`{walked}` is {}, not a table",
                    describe(other)
                )))
            }
        };
    }
    match steps.last() {
        Some(Step::Key(key)) => {
            current.insert(key.clone(), value);
            Ok(())
        }
        _ => Err(bad_path(
            "a path must end with a key or an index".to_owned(),
        )),
    }
}

/// The number at `path` (the override path notation, `wing.section.GJ` resolved under
/// `members.` like an override) in a deck tree, and whether it is an integer.
pub(crate) fn number_at(root: &Table, path: &str) -> Result<(f64, bool), FieldError> {
    let bad = |why: String| FieldError::new(path, why);
    let mut steps = parse_path(path).map_err(|why| bad(format!("malformed path: {why}")))?;
    resolve_member(root, &mut steps);
    let mut here = String::new();
    let mut value: Option<&Value> = None;
    for step in &steps {
        let next = match (value, step) {
            (None, Step::Key(k)) => root.get(k.as_str()),
            (Some(Value::Table(t)), Step::Key(k)) => t.get(k.as_str()),
            (Some(Value::Array(a)), Step::Index(i)) => a.get(*i),
            (Some(v), _) => {
                return Err(bad(format!(
                    "`{here}` is {}, it has no `{}`",
                    describe(v),
                    extend("", step)
                )))
            }
            (None, Step::Index(_)) => return Err(bad("a path must start with a key".into())),
        };
        here = extend(&here, step);
        value = Some(next.ok_or_else(|| {
            bad(format!(
                "the deck has no `{here}` (a default value cannot be varied: set it in the deck \
                 or with --set first)"
            ))
        })?);
    }
    match value {
        Some(Value::Float(v)) => Ok((*v, false)),
        Some(Value::Integer(v)) => Ok((*v as f64, true)),
        Some(v) => Err(bad(format!("`{here}` is {}, not a number", describe(v)))),
        None => Err(bad("empty path".into())),
    }
}

/// A path whose first key is not a top-level key but names a member is resolved under
/// `members.` (`wing.elements` means `members.wing.elements`).
fn resolve_member(root: &Table, steps: &mut Vec<Step>) {
    if let Some(Step::Key(first)) = steps.first() {
        let is_member = root
            .get("members")
            .and_then(Value::as_table)
            .is_some_and(|m| m.contains_key(first.as_str()));
        let top_level =
            TOP_LEVEL_KEYS.contains(&first.as_str()) || root.contains_key(first.as_str());
        if !top_level && is_member {
            steps.insert(0, Step::Key("members".to_owned()));
        }
    }
}

/// `walked` followed by one more step, in the dotted/indexed notation.
fn extend(walked: &str, step: &Step) -> String {
    match step {
        Step::Key(k) if walked.is_empty() => k.clone(),
        Step::Key(k) => format!("{walked}.{k}"),
        Step::Index(i) => format!("{walked}[{i}]"),
    }
}

/// "an integer", "a table", ... for error messages.
fn describe(value: &Value) -> &'static str {
    match value {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// Split `a.b[2].c` into steps; every dotted segment is a non-empty key followed by indices.
fn parse_path(path: &str) -> Result<Vec<Step>, String> {
    let mut steps = Vec::new();
    for segment in path.split('.') {
        let (key, mut rest) = match segment.find('[') {
            Some(at) => segment.split_at(at),
            None => (segment, ""),
        };
        let key = key.trim();
        if key.is_empty() {
            return Err(format!("empty key in path `{path}`"));
        }
        if key.contains(']') || key.chars().any(char::is_whitespace) {
            return Err(format!("invalid key `{key}` in path `{path}`"));
        }
        steps.push(Step::Key(key.to_owned()));
        while !rest.is_empty() {
            let close = match (rest.strip_prefix('['), rest.find(']')) {
                (Some(_), Some(close)) => close,
                _ => return Err(format!("expected `[index]` after `{key}` in path `{path}`")),
            };
            let index = rest[1..close].trim().parse::<usize>().map_err(|_| {
                format!(
                    "`{}` is not an array index in path `{path}`",
                    &rest[1..close]
                )
            })?;
            steps.push(Step::Index(index));
            rest = &rest[close + 1..];
        }
    }
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Table {
        text.parse().expect("valid TOML")
    }

    #[test]
    fn paths_parse() {
        assert_eq!(
            parse_path("a.b[2][0].c").unwrap(),
            vec![
                Step::Key("a".into()),
                Step::Key("b".into()),
                Step::Index(2),
                Step::Index(0),
                Step::Key("c".into())
            ]
        );
        assert!(parse_path("a..b").is_err());
        assert!(parse_path("a[x]").is_err());
        assert!(parse_path("a[1").is_err());
        assert!(parse_path("a]").is_err());
        assert!(parse_path("[0]").is_err());
    }

    #[test]
    fn values_and_member_shortcut() {
        let mut t = table("[members.wing]\nelements = 8\n[members.wing.section]\nEA = 1.0\n[points]\ntip = [1, 2, 3]");
        let sets: Vec<String> = [
            "wing.elements=32",
            "wing.section.EA=rigid",
            "points.tip[1]=5.5",
            "title=\"x\"",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        apply(&mut t, &sets).unwrap();
        assert_eq!(t["members"]["wing"]["elements"].as_integer(), Some(32));
        assert_eq!(
            t["members"]["wing"]["section"]["EA"].as_str(),
            Some("rigid")
        );
        assert_eq!(t["points"]["tip"][1].as_float(), Some(5.5));
        assert_eq!(t["title"].as_str(), Some("x"));
    }

    #[test]
    fn arrays_of_tables_and_created_tables() {
        let mut t = table("[[point_loads]]\npoint = 'tip'");
        let sets: Vec<String> = [
            "point_loads[0].force=[0, 0, 5]",
            "point_loads[1].point=root",
            "solver.tolerance=1e-8",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        apply(&mut t, &sets).unwrap();
        assert_eq!(t["point_loads"][0]["force"][2].as_integer(), Some(5));
        assert_eq!(t["point_loads"][1]["point"].as_str(), Some("root"));
        assert_eq!(t["solver"]["tolerance"].as_float(), Some(1e-8));
    }

    #[test]
    fn bad_overrides() {
        let mut t = table("[[point_loads]]\npoint = 'tip'\n[gravity]\ng = 1.0");
        let err = |s: &str| apply(&mut t.clone(), &[s.to_string()]).unwrap_err();
        assert_eq!(err("no-equals").field, "--set");
        assert_eq!(err("=3").field, "--set");
        assert_eq!(err("a.b=").field, "--set");
        assert!(err("nosuch.x=1").message.contains("neither a table"));
        assert!(err("gravity.x.y=1")
            .message
            .contains("no table `gravity.x`"));
        assert!(err("point_loads[5].force=1")
            .message
            .contains("out of range"));
        assert!(err("gravity.g.x=1").message.contains("not a table"));
        assert!(err("gravity[0]=1").message.contains("not an array"));
        // Found by tests/fuzz_deck.rs: appending to an array that is not all tables panicked.
        let mut mixed = table("point_loads = [1.0]");
        let e = apply(&mut mixed, &["point_loads[1].force=1".to_string()]).unwrap_err();
        assert!(e.message.contains("out of range"), "{}", e.message);
        t.clear();
    }
}
