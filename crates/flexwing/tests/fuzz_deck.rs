//! Property-based test (proptest) of the deck reader, the `--set` overrides, validation and
//! meshing: random mutations of the shipped deck `models/patil-wing.toml` (fields removed,
//! duplicated, renamed, retyped; numbers replaced by NaN, infinities, huge, tiny, negative and
//! random values; lines of the text duplicated, cut or garbled) and random override strings go
//! through `deck::read_str`, `deck::parse_str` and `Deck::to_model`. No solves.
//!
//! Asserted for every case: no panic; every error names the file and has a non-empty message;
//! `parse_str` succeeds exactly when `read_str` and `to_model` do; a model that meshes has the
//! element count of `Deck::size`, at most its node count, and finite, positive element lengths
//! and finite node positions.
//!
//! Cases: `FLEXWING_FUZZ_CASES` (default 3000, a few seconds). The full run of issue 8 is
//! `FLEXWING_FUZZ_CASES=100000 cargo test --release -p flexwing --test fuzz_deck`. Failures are
//! kept (and replayed first on every run) in `tests/fuzz_deck/proptest-regressions.txt`.

use flexwing::deck;
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence};
use toml::{Table, Value};

/// File name given to the reader, checked in every error.
const FILE: &str = "fuzz.toml";

/// One step of a path into the TOML tree.
#[derive(Debug, Clone)]
enum Step {
    Key(String),
    Index(usize),
}

/// Every value in the tree, by path (tables and arrays too, not the root).
fn paths(table: &Table) -> Vec<Vec<Step>> {
    fn walk(value: &Value, here: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
        match value {
            Value::Table(t) => {
                for (k, v) in t {
                    here.push(Step::Key(k.clone()));
                    out.push(here.clone());
                    walk(v, here, out);
                    here.pop();
                }
            }
            Value::Array(items) => {
                for (i, v) in items.iter().enumerate() {
                    here.push(Step::Index(i));
                    out.push(here.clone());
                    walk(v, here, out);
                    here.pop();
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(&Value::Table(table.clone()), &mut Vec::new(), &mut out);
    out
}

/// The container holding the last step of `path`, and that step.
fn parent_mut<'a>(root: &'a mut Value, path: &[Step]) -> Option<(&'a mut Value, Step)> {
    let (last, init) = path.split_last()?;
    let mut v = root;
    for step in init {
        v = match (step, v) {
            (Step::Key(k), Value::Table(t)) => t.get_mut(k)?,
            (Step::Index(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some((v, last.clone()))
}

/// A replacement value of any type.
#[derive(Debug, Clone)]
enum NewValue {
    Float(f64),
    Int(i64),
    Text(String),
    Bool(bool),
    Floats(Vec<f64>),
    EmptyTable,
    Date,
}

impl NewValue {
    fn to_toml(&self) -> Value {
        match self {
            NewValue::Float(x) => Value::Float(*x),
            NewValue::Int(i) => Value::Integer(*i),
            NewValue::Text(s) => Value::String(s.clone()),
            NewValue::Bool(b) => Value::Boolean(*b),
            NewValue::Floats(v) => Value::Array(v.iter().map(|&x| Value::Float(x)).collect()),
            NewValue::EmptyTable => Value::Table(Table::new()),
            NewValue::Date => "1979-05-27T07:32:00Z"
                .parse::<toml::value::Datetime>()
                .map(Value::Datetime)
                .unwrap_or(Value::Boolean(false)),
        }
    }
}

/// A mutation of the tree; `usize` fields pick a path modulo the current number of paths.
#[derive(Debug, Clone)]
enum Op {
    Remove(usize),
    /// Copy the value to a sibling key `NAME_copy` (an unknown field) or append it to its array.
    Duplicate(usize),
    Replace(usize, NewValue),
    /// Replace a number in place (keeps the structure valid, so checks deeper down are reached).
    Number(usize, f64),
    Rename(usize, String),
}

/// A mutation of the serialised text.
#[derive(Debug, Clone)]
enum TextOp {
    Keep,
    DuplicateLine(usize),
    DeleteLine(usize),
    Truncate(usize),
    Insert(usize, char),
}

fn special_float() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(f64::MAX),
        Just(-f64::MAX),
        Just(5e-324),
        Just(1e-300),
        Just(1e300),
        Just(1e20),
        Just(-1.0),
        Just(1.0),
        Just(0.5),
        Just(1e6),
        Just(1e-9),
        any::<f64>(),
        -1e3..1e3f64,
    ]
}

fn special_int() -> impl Strategy<Value = i64> {
    prop_oneof![
        Just(0i64),
        Just(1),
        Just(2),
        Just(3),
        Just(8),
        Just(-1),
        Just(i64::MAX),
        Just(i64::MIN),
        Just(1_000_001),
        Just(10_000_000),
        Just(1 << 53),
        -20..200i64,
    ]
}

fn new_value() -> impl Strategy<Value = NewValue> {
    prop_oneof![
        special_float().prop_map(NewValue::Float),
        special_int().prop_map(NewValue::Int),
        prop_oneof![
            Just("rigid".to_owned()),
            Just("clamped".to_owned()),
            Just("free".to_owned()),
            Just("tip".to_owned()),
            Just("root".to_owned()),
            Just("".to_owned()),
            "\\PC{0,12}",
        ]
        .prop_map(NewValue::Text),
        any::<bool>().prop_map(NewValue::Bool),
        prop::collection::vec(special_float(), 0..8).prop_map(NewValue::Floats),
        Just(NewValue::EmptyTable),
        Just(NewValue::Date),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        any::<usize>().prop_map(Op::Remove),
        any::<usize>().prop_map(Op::Duplicate),
        (any::<usize>(), new_value()).prop_map(|(i, v)| Op::Replace(i, v)),
        (any::<usize>(), special_float()).prop_map(|(i, x)| Op::Number(i, x)),
        (any::<usize>(), Just(0.0)).prop_map(|(i, x)| Op::Number(i, x)),
        (
            any::<usize>(),
            prop_oneof![
                Just("x".to_owned()),
                Just("tip".to_owned()),
                "[a-zA-Z_.]{0,8}"
            ]
        )
            .prop_map(|(i, s)| Op::Rename(i, s)),
    ]
}

fn text_op() -> impl Strategy<Value = TextOp> {
    prop_oneof![
        4 => Just(TextOp::Keep),
        1 => any::<usize>().prop_map(TextOp::DuplicateLine),
        1 => any::<usize>().prop_map(TextOp::DeleteLine),
        1 => any::<usize>().prop_map(TextOp::Truncate),
        1 => (any::<usize>(), any::<char>()).prop_map(|(i, c)| TextOp::Insert(i, c)),
    ]
}

/// A `--set` string: a known or random path, and a special or random value.
fn override_string() -> impl Strategy<Value = String> {
    let path = prop_oneof![
        Just("wing.elements"),
        Just("members.wing.section.GJ"),
        Just("wing.section.EA"),
        Just("wing.section.mu"),
        Just("wing.section.cg"),
        Just("wing.section.cg[0]"),
        Just("wing.aero.chord"),
        Just("wing.aero.inflow_states"),
        Just("wing.points[1]"),
        Just("wing.b2"),
        Just("wing.curvature"),
        Just("points.tip"),
        Just("points.tip[0]"),
        Just("points.root[2]"),
        Just("supports.tip"),
        Just("point_loads[0].point"),
        Just("point_loads[0].force"),
        Just("point_loads[1].force"),
        Just("lumped_masses[0].mass"),
        Just("distributed_loads[0].member"),
        Just("solver.load_steps"),
        Just("solver.max_iterations"),
        Just("solver.tolerance"),
        Just("flight.speed"),
        Just("flight.density"),
        Just("flight.root_aoa_deg"),
        Just("gravity.g"),
        Just("gravity.direction"),
        Just("frame.velocity"),
        Just("title"),
        Just("nosuch.key"),
        Just("wing[0]"),
        Just("points.tip[99999999999999999999]"),
    ]
    .prop_map(str::to_owned);
    let path = prop_oneof![4 => path, 1 => "[a-z_.\\[\\]0-9 ]{0,14}"];
    let value = prop_oneof![
        Just("nan".to_owned()),
        Just("inf".to_owned()),
        Just("-inf".to_owned()),
        Just("1e999".to_owned()),
        Just("-0".to_owned()),
        Just("0".to_owned()),
        Just("1e308".to_owned()),
        Just("5e-324".to_owned()),
        Just("rigid".to_owned()),
        Just("[1,2".to_owned()),
        Just("[0,0,1]".to_owned()),
        Just("[0,0,1e300]".to_owned()),
        Just("true".to_owned()),
        Just("\"x\"".to_owned()),
        Just("{a=1}".to_owned()),
        Just("99999999999999999999".to_owned()),
        Just("1000001".to_owned()),
        Just("".to_owned()),
        special_float().prop_map(|x| format!("{x:?}")),
        special_int().prop_map(|i| i.to_string()),
        "\\PC{0,10}",
    ];
    prop_oneof![
        9 => (path, value).prop_map(|(p, v)| format!("{p}={v}")),
        1 => "\\PC{0,16}",
    ]
}

fn apply(root: &mut Value, op: &Op) {
    let Value::Table(t) = &*root else { return };
    let all = paths(t);
    if all.is_empty() {
        return;
    }
    let pick = |i: usize| &all[i % all.len()];
    match op {
        Op::Remove(i) => {
            if let Some((parent, last)) = parent_mut(root, pick(*i)) {
                match (parent, last) {
                    (Value::Table(t), Step::Key(k)) => {
                        t.remove(&k);
                    }
                    (Value::Array(a), Step::Index(j)) if j < a.len() => {
                        a.remove(j);
                    }
                    _ => {}
                }
            }
        }
        Op::Duplicate(i) => {
            if let Some((parent, last)) = parent_mut(root, pick(*i)) {
                match (parent, last) {
                    (Value::Table(t), Step::Key(k)) => {
                        if let Some(v) = t.get(&k).cloned() {
                            t.insert(format!("{k}_copy"), v);
                        }
                    }
                    (Value::Array(a), Step::Index(j)) => {
                        if let Some(v) = a.get(j).cloned() {
                            a.push(v);
                        }
                    }
                    _ => {}
                }
            }
        }
        Op::Replace(i, v) => set(root, pick(*i), v.to_toml()),
        Op::Number(i, x) => {
            // The first number at or after the picked path.
            let numbers: Vec<&Vec<Step>> = (0..all.len())
                .map(|k| &all[(i % all.len() + k) % all.len()])
                .filter(|p| {
                    get(root, p).is_some_and(|v| matches!(v, Value::Float(_) | Value::Integer(_)))
                })
                .collect();
            if let Some(p) = numbers.first() {
                let p = (*p).clone();
                set(root, &p, Value::Float(*x));
            }
        }
        Op::Rename(i, name) => {
            if let Some((Value::Table(t), Step::Key(k))) = parent_mut(root, pick(*i)) {
                if let Some(v) = t.remove(&k) {
                    t.insert(name.clone(), v);
                }
            }
        }
    }
}

fn get<'a>(root: &'a Value, path: &[Step]) -> Option<&'a Value> {
    let mut v = root;
    for step in path {
        v = match (step, v) {
            (Step::Key(k), Value::Table(t)) => t.get(k)?,
            (Step::Index(i), Value::Array(a)) => a.get(*i)?,
            _ => return None,
        };
    }
    Some(v)
}

fn set(root: &mut Value, path: &[Step], new: Value) {
    if let Some((parent, last)) = parent_mut(root, path) {
        match (parent, last) {
            (Value::Table(t), Step::Key(k)) => {
                t.insert(k, new);
            }
            (Value::Array(a), Step::Index(j)) if j < a.len() => a[j] = new,
            _ => {}
        }
    }
}

fn mutate_text(text: &str, op: &TextOp) -> String {
    let lines: Vec<&str> = text.lines().collect();
    match op {
        TextOp::Keep => text.to_owned(),
        TextOp::DuplicateLine(i) if !lines.is_empty() => {
            let i = i % lines.len();
            let mut out: Vec<&str> = lines.clone();
            out.insert(i, lines[i]);
            out.join("\n")
        }
        TextOp::DeleteLine(i) if !lines.is_empty() => {
            let i = i % lines.len();
            let mut out = lines.clone();
            out.remove(i);
            out.join("\n")
        }
        TextOp::Truncate(i) => {
            let mut at = i % (text.len() + 1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            text[..at].to_owned()
        }
        TextOp::Insert(i, c) => {
            let mut at = i % (text.len() + 1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            format!("{}{c}{}", &text[..at], &text[at..])
        }
        _ => text.to_owned(),
    }
}

fn check_error(e: &deck::DeckError) -> Result<(), TestCaseError> {
    prop_assert_eq!(&e.file, FILE, "error without the file name: {}", e);
    prop_assert!(!e.message.trim().is_empty(), "empty message: {:?}", e);
    prop_assert!(e.to_string().starts_with(FILE), "display: {}", e);
    Ok(())
}

/// Run one deck text with its overrides through every reading level and check the outcome.
fn check(text: &str, overrides: &[String]) -> Result<(), TestCaseError> {
    let full = deck::parse_str(text, FILE, overrides);
    match deck::read_str(text, FILE, overrides) {
        Err(e) => {
            check_error(&e)?;
            prop_assert_eq!(full.err(), Some(e));
        }
        Ok(d) => {
            let size = d.size();
            match d.to_model() {
                Err(e) => {
                    check_error(&e)?;
                    prop_assert_eq!(full.err(), Some(e));
                }
                Ok(model) => {
                    prop_assert!(full.is_ok(), "parse_str failed where to_model succeeded");
                    prop_assert_eq!(model.elements.len(), size.elements);
                    prop_assert!(model.nodes.len() <= size.nodes);
                    for el in &model.elements {
                        prop_assert!(el.length.is_finite() && el.length > 0.0);
                    }
                    for n in &model.nodes {
                        prop_assert!(n.position.iter().all(|x| x.is_finite()));
                    }
                }
            }
        }
    }
    Ok(())
}

fn cases() -> u32 {
    std::env::var("FLEXWING_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000)
}

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "tests/fuzz_deck/proptest-regressions.txt",
        ))),
        ..Config::default()
    }
}

/// The shipped deck, with a point load, a distributed load and a lumped mass added so that
/// those tables are mutated too.
fn base() -> Table {
    let text = format!(
        "{}\n[[point_loads]]\npoint = \"tip\"\nforce = [0.0, 0.0, 10.0]\n\
         [[distributed_loads]]\nmember = \"wing\"\nforce = [0.0, 0.0, 1.0]\n\
         [[lumped_masses]]\npoint = \"tip\"\nmass = 1.0\ninertia = [0.1, 0.1, 0.1]\n",
        deck::PATIL_WING
    );
    text.parse().expect("the shipped deck is valid TOML")
}

proptest! {
    #![proptest_config(config(cases() * 2 / 3))]

    /// Tree and text mutations of the deck, each with up to three overrides.
    #[test]
    fn mutated_decks_never_panic(
        ops in prop::collection::vec(op(), 0..5),
        text_op in text_op(),
        overrides in prop::collection::vec(override_string(), 0..3),
    ) {
        let mut root = Value::Table(base());
        for op in &ops {
            apply(&mut root, op);
        }
        let Value::Table(table) = root else { unreachable!() };
        let text = toml::to_string(&table).unwrap_or_default();
        let text = mutate_text(&text, &text_op);
        check(&text, &overrides)?;
    }
}

proptest! {
    #![proptest_config(config(cases() / 3))]

    /// The unmodified deck with up to six random overrides.
    #[test]
    fn random_overrides_never_panic(
        overrides in prop::collection::vec(override_string(), 1..7),
    ) {
        let text = toml::to_string(&base()).expect("serialises");
        check(&text, &overrides)?;
    }
}

/// The unmutated base deck must itself pass, so that the mutations start from a valid deck.
#[test]
fn the_base_deck_is_valid() {
    let text = toml::to_string(&base()).expect("serialises");
    let d = deck::parse_str(&text, FILE, &[]).expect("valid");
    assert_eq!(d.to_model().expect("meshes").elements.len(), 8);
}
