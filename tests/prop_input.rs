//! Arbitrary input never panics, and every refusal names what is wrong (proptest, 10⁴ cases
//! each): scenario files with random values, unknown keys, wrong types and missing sections
//! are refused with the key at fault; `plan` command lines with random values are refused by
//! clap naming the flag, or by the checks before planning naming the field.
use std::f64::consts::PI;

use clap::Parser;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use proptest::test_runner::{Config, TestCaseError};
use slidegrasp::Error;
use slidegrasp::cli::{Cli, CliError, Command};
use slidegrasp::scenario::Scenario;

/// The cases' seed: CI sees the same cases every run (set another to explore).
const SEED: u64 = 0x51_1de;

/// A scalar key of the scenario schema, its section and a valid value.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Float(f64),
    Int(i64),
    Enum(&'static [&'static str]),
    Array([f64; 3]),
}

const KEYS: &[(&str, &str, Kind)] = &[
    ("grasp", "initial", Kind::Array([-0.011, -0.022, 164.0])),
    ("grasp", "goal", Kind::Array([0.0, 0.0, 180.0])),
    ("friction", "mu_plan", Kind::Float(0.16)),
    ("friction", "mu_true", Kind::Float(0.15)),
    ("loop", "max_iterations", Kind::Int(3)),
    ("loop", "tolerance_mm", Kind::Float(1.0)),
    ("loop", "tolerance_deg", Kind::Float(1.0)),
    (
        "loop",
        "estimator",
        Kind::Enum(&["contact", "slip", "none"]),
    ),
    ("loop", "c_sigma", Kind::Float(0.1)),
    ("noise", "vision_mm", Kind::Float(0.1)),
    ("planner", "objective", Kind::Enum(&["time", "robust"])),
    ("planner", "margin", Kind::Float(0.1)),
    ("planner", "rate", Kind::Float(500.0)),
    (
        "simulation",
        "pad_model",
        Kind::Enum(&["sheared-sphere", "soft-sphere", "patch"]),
    ),
    ("simulation", "timestep", Kind::Float(0.001)),
    (
        "simulation",
        "integrator",
        Kind::Enum(&["rk4", "implicitfast"]),
    ),
    ("simulation", "kp", Kind::Float(2500.0)),
    ("simulation", "kd", Kind::Float(100.0)),
    ("simulation", "settle", Kind::Float(0.3)),
    ("simulation", "hold", Kind::Float(0.3)),
    ("object", "m", Kind::Float(0.049)),
    ("object", "inertia", Kind::Float(2.78e-4)),
    ("object", "alpha_deg", Kind::Float(10.0)),
    ("gripper", "l", Kind::Float(0.17)),
    ("gripper", "l_s", Kind::Float(0.05)),
    ("gripper", "s", Kind::Float(-7.0)),
    ("gripper", "a", Kind::Float(0.0254)),
    ("gripper", "c", Kind::Float(0.63)),
    ("batch", "trials", Kind::Int(10)),
    ("batch", "spread_mm", Kind::Float(3.0)),
    ("batch", "spread_deg", Kind::Float(3.0)),
    ("arm", "links", Kind::Array([0.552, 0.303, 0.287])),
    ("arm", "base", Kind::Array([0.0, 0.0, 0.0])),
    ("arm", "tool_angle", Kind::Float(PI)),
    ("arm", "q_min", Kind::Array([-2.6, -0.9, -1.6])),
    ("arm", "q_max", Kind::Array([2.6, 3.1, 1.6])),
    ("arm", "qd_max", Kind::Array([2.0, 5.0, 20.0])),
    ("arm", "qdd_max", Kind::Array([12.0, 80.0, 100.0])),
    ("arm", "elbow", Kind::Enum(&["positive", "negative"])),
    ("arm", "singular_sin", Kind::Float(1e-3)),
];

/// Whether `field` is a key of the schema: `section.key`, or an element `section.key[i]`.
fn is_schema_key(field: &str) -> bool {
    let base = field.split('[').next().unwrap_or(field);
    KEYS.iter().any(|(s, k, _)| base == format!("{s}.{k}"))
}

/// A number as TOML writes it.
fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{v:?}")
    }
}

/// A number near `typical` (its scale, its sign flipped, zero) or far from it (huge, tiny,
/// non-finite).
fn float_near(typical: f64) -> impl Strategy<Value = f64> {
    let t = if typical == 0.0 { 1.0 } else { typical };
    prop_oneof![
        6 => (0.5f64..2.0).prop_map(move |k| k * t),
        2 => (-3.0f64..3.0).prop_map(move |k| k * t),
        1 => Just(0.0),
        1 => Just(-t),
        1 => prop::sample::select(vec![1e300, -1e300, 1e-300, f64::NAN, f64::INFINITY, -f64::INFINITY]),
        1 => any::<f64>(),
    ]
}

/// A value for a key of `kind`: mostly the right type, sometimes out of range.
fn value(kind: Kind) -> BoxedStrategy<String> {
    match kind {
        Kind::Float(t) => float_near(t).prop_map(toml_float).boxed(),
        Kind::Int(t) => prop_oneof![
            4 => (0i64..=2 * t).prop_map(|v| v.to_string()),
            1 => Just("0".to_string()),
        ]
        .boxed(),
        Kind::Enum(names) => prop::sample::select(names.to_vec())
            .prop_map(|n| format!("{n:?}"))
            .boxed(),
        Kind::Array(t) => (float_near(t[0]), float_near(t[1]), float_near(t[2]))
            .prop_map(|(a, b, c)| {
                format!("[{}, {}, {}]", toml_float(a), toml_float(b), toml_float(c))
            })
            .boxed(),
    }
}

/// A structural fault of a scenario file, whose refusal must name `key`.
#[derive(Debug, Clone)]
enum Fault {
    /// A key the schema does not have, in a section it has (or at the top).
    UnknownKey {
        section: Option<&'static str>,
        key: String,
    },
    /// A section the schema does not have.
    UnknownSection(String),
    /// A value of the wrong type for a key.
    WrongType { index: usize, text: &'static str },
    /// `[grasp]` without one of its keys (or without the section).
    Missing(&'static str),
}

impl Fault {
    /// The name the refusal must mention.
    fn key(&self) -> String {
        match self {
            Fault::UnknownKey { key, .. } | Fault::UnknownSection(key) => key.clone(),
            Fault::WrongType { index, .. } => KEYS[*index].1.to_string(),
            Fault::Missing(k) => k.to_string(),
        }
    }
}

fn ident() -> impl Strategy<Value = String> {
    "[a-z][a-z_]{2,10}".prop_filter("not a schema name", |s| {
        !KEYS.iter().any(|(sec, k, _)| s == sec || s == k) && s != "seed" && s != "name"
    })
}

fn fault() -> impl Strategy<Value = Fault> {
    let sections: Vec<Option<&'static str>> = std::iter::once(None)
        .chain(KEYS.iter().map(|(s, _, _)| Some(*s)))
        .collect();
    prop_oneof![
        (prop::sample::select(sections), ident())
            .prop_map(|(section, key)| Fault::UnknownKey { section, key }),
        ident().prop_map(Fault::UnknownSection),
        (
            0..KEYS.len(),
            prop::sample::select(vec!["\"fast\"", "true", "[1, 2]", "{ x = 1 }", "-1", "1.5"])
        )
            // an integer or a float is a number to a float key; every text is a wrong type
            // for the other kinds
            .prop_filter("a wrong type for the key", |(i, text)| {
                !matches!(KEYS[*i].2, Kind::Float(_)) || !matches!(*text, "-1" | "1.5")
            })
            .prop_map(|(index, text)| Fault::WrongType { index, text }),
        prop::sample::select(vec!["grasp", "initial", "goal"]).prop_map(Fault::Missing),
    ]
}

/// A scenario file: `[grasp]` and a random subset of the other keys with random values, and
/// optionally one structural fault.
fn document() -> impl Strategy<Value = (String, Option<Fault>)> {
    let values: Vec<BoxedStrategy<Option<String>>> = KEYS
        .iter()
        .map(|&(section, _, kind)| {
            if section == "grasp" {
                value(kind).prop_map(Some).boxed()
            } else {
                prop::option::weighted(0.3, value(kind)).boxed()
            }
        })
        .collect();
    (values, prop::option::weighted(0.3, fault())).prop_map(|(values, fault)| {
        let mut text = String::from("seed = 7\n");
        if let Some(Fault::UnknownKey { section: None, key }) = &fault {
            text.push_str(&format!("{key} = 1.0\n"));
        }
        let mut sections: Vec<&str> = KEYS.iter().map(|(s, _, _)| *s).collect();
        sections.dedup();
        for section in sections {
            if section == "grasp" && matches!(fault, Some(Fault::Missing("grasp"))) {
                continue;
            }
            text.push_str(&format!("[{section}]\n"));
            for (i, ((s, key, _), v)) in KEYS.iter().zip(&values).enumerate() {
                if *s != section || matches!(&fault, Some(Fault::Missing(k)) if k == key) {
                    continue;
                }
                match &fault {
                    Some(Fault::WrongType { index, text: t }) if *index == i => {
                        text.push_str(&format!("{key} = {t}\n"));
                    }
                    _ => {
                        if let Some(v) = v {
                            text.push_str(&format!("{key} = {v}\n"));
                        }
                    }
                }
            }
            if let Some(Fault::UnknownKey {
                section: Some(s),
                key,
            }) = &fault
                && *s == section
            {
                text.push_str(&format!("{key} = 1.0\n"));
            }
        }
        if let Some(Fault::UnknownSection(name)) = &fault {
            text.push_str(&format!("[{name}]\nx = 1\n"));
        }
        (text, fault)
    })
}

proptest! {
    #![proptest_config(Config { cases: 10_000, rng_seed: RngSeed::Fixed(SEED), ..Config::default() })]

    /// A scenario file is accepted or refused, never a panic; a refusal is an invalid-input
    /// error naming a key of the schema, or, for a file that does not fit the schema, the
    /// parser's report quoting the key, section or missing field at fault.
    #[test]
    fn scenario_files_are_accepted_or_refused_with_the_key(doc in document()) {
        let (text, fault) = doc;
        match (Scenario::from_toml(&text, "prop"), &fault) {
            (Ok(s), None) => prop_assert_eq!(s.seed, 7),
            (Ok(_), Some(f)) => prop_assert!(false, "{f:?} accepted:\n{text}"),
            // the parser's report (field "scenario") quotes the key, or the check names it
            (Err(Error::InvalidInput { field, value, .. }), Some(f)) => {
                let named = if field == "scenario" { &value } else { &field };
                prop_assert!(named.contains(&f.key()), "{f:?}: {field} = {value}\n{text}");
            }
            (Err(Error::InvalidInput { field, .. }), None) => {
                prop_assert!(is_schema_key(&field), "refusal names {field:?}:\n{text}");
            }
            (Err(e), _) => prop_assert!(false, "not an input error: {e}\n{text}"),
        }
    }

    /// Every key at a valid value is read as given.
    #[test]
    fn valid_scenario_values_are_read_as_given(
        mu_plan in 0.05f64..1.0,
        mu_true in 0.05f64..1.0,
        trials in 1usize..100,
        tolerance_mm in 0.1f64..10.0,
        margin in 0.0f64..0.9,
        k in 1u32..5,
    ) {
        // 500 Hz / k: every plan sample a control tick
        let rate = 500.0 / f64::from(k);
        let text = format!(
            "[grasp]\ninitial = [0.001, -0.002, 170.0]\ngoal = [0.0, 0.0, 180.0]\n\
             [friction]\nmu_plan = {mu_plan:?}\nmu_true = {mu_true:?}\n[batch]\ntrials = {trials}\n\
             [loop]\ntolerance_mm = {tolerance_mm:?}\n[planner]\nmargin = {margin:?}\nrate = {rate:?}\n"
        );
        match Scenario::from_toml(&text, "prop") {
            Ok(s) => {
                prop_assert_eq!(s.mu_plan, mu_plan);
                prop_assert_eq!(s.mu_true, mu_true);
                prop_assert_eq!(s.batch.trials, trials);
                prop_assert_eq!(s.tolerance_mm, tolerance_mm);
                prop_assert_eq!(s.margin, margin);
                prop_assert_eq!(s.rate, rate);
                prop_assert_eq!(s.name, "prop");
            }
            Err(e) => prop_assert!(false, "{e}\n{text}"),
        }
    }
}

/// A command-line value and whether it is well formed for its flag (parses to its type).
type Arg = (String, bool);

/// A number as a user might type it: plain, signed, exponent, or not finite.
fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2.0f64..2.0,
        2 => 0.0f64..1000.0,
        1 => prop::sample::select(vec![0.0, -0.0, 1e300, -1e300, 1e-300, f64::NAN, f64::INFINITY]),
    ]
}

/// Text that is not a number (and does not start with '-', which would make it a flag).
fn junk() -> impl Strategy<Value = String> {
    "[a-z.,e ]{0,6}".prop_filter("not a number", |s| s.trim().parse::<f64>().is_err())
}

fn scalar() -> impl Strategy<Value = Arg> {
    prop_oneof![
        5 => number().prop_map(|v| (format!("{v}"), true)),
        1 => junk().prop_map(|s| (s, false)),
    ]
}

/// `x,y,deg`: well formed with three finite numbers.
fn pose() -> impl Strategy<Value = Arg> {
    let part = prop_oneof![
        5 => (-0.03f64..0.03).prop_map(|v| (format!("{v}"), true)),
        2 => (-400.0f64..400.0).prop_map(|v| (format!("{v}"), true)),
        1 => prop::sample::select(vec!["nan", "inf", "1e400"]).prop_map(|s| (s.to_string(), false)),
        1 => junk().prop_map(|s| (s, false)),
    ];
    prop::collection::vec(part, 1..=4).prop_map(|parts| {
        let ok = parts.len() == 3 && parts.iter().all(|p| p.1);
        let text: Vec<String> = parts.into_iter().map(|p| p.0).collect();
        (text.join(","), ok)
    })
}

fn objective() -> impl Strategy<Value = Arg> {
    prop_oneof![
        4 => prop::sample::select(vec!["time", "robust"]).prop_map(|s| (s.to_string(), true)),
        1 => junk().prop_map(|s| (s, false)),
    ]
}

/// The flags the planner's checks name, as their fields.
const PLAN_FIELDS: &[&str] = &["init", "goal", "mu", "margin", "rate"];

proptest! {
    #![proptest_config(Config { cases: 10_000, rng_seed: RngSeed::Fixed(SEED), ..Config::default() })]

    /// `plan` with random values: clap refuses a malformed value naming its flag; a well
    /// formed command line gives a request, or a refusal naming the flag whose value is out
    /// of its domain, and the planner's own input checks (run before any planning) name one.
    #[test]
    fn plan_command_lines_are_refused_with_the_flag(
        init in pose(),
        goal in pose(),
        mu in prop::option::of(scalar()),
        margin in prop::option::of(scalar()),
        rate in prop::option::of(scalar()),
        objective in prop::option::of(objective()),
    ) {
        let mut args = vec!["slidegrasp".to_string(), "plan".into()];
        let mut malformed = Vec::new();
        for (flag, arg) in [
            ("init", Some(init)),
            ("goal", Some(goal)),
            ("mu", mu),
            ("margin", margin),
            ("rate", rate),
            ("objective", objective),
        ] {
            if let Some((text, ok)) = arg {
                args.push(format!("--{flag}"));
                args.push(text);
                if !ok {
                    malformed.push(format!("--{flag}"));
                }
            }
        }
        let cli = match Cli::try_parse_from(&args) {
            Ok(cli) => cli,
            Err(e) => {
                let message = e.to_string();
                prop_assert!(
                    malformed.iter().any(|f| message.contains(f.as_str())),
                    "{args:?}: {message}"
                );
                return Ok(());
            }
        };
        prop_assert!(malformed.is_empty(), "{args:?} accepted with {malformed:?}");
        let Command::Plan(plan) = cli.command else {
            panic!("parsed as another command: {args:?}");
        };
        let field = match plan.request() {
            Err(CliError::Input(message)) => {
                let field = message.strip_prefix("invalid ").and_then(|m| m.split(" = ").next());
                prop_assert!(
                    field.is_some_and(|f| f == "mu" || f == "rate"),
                    "{args:?}: {message}"
                );
                return Ok(());
            }
            Err(CliError::Failed(message)) => {
                return Err(TestCaseError::fail(format!("{args:?}: not an input error: {message}")));
            }
            Ok(req) => match req.validate() {
                Ok(()) => return Ok(()),
                Err(Error::InvalidInput { field, .. }) => field,
                Err(e) => {
                    return Err(TestCaseError::fail(format!("{args:?}: not an input error: {e}")));
                }
            },
        };
        let first = field.split_whitespace().next().unwrap_or("");
        prop_assert!(PLAN_FIELDS.contains(&first), "{args:?}: refusal names {field:?}");
    }
}
