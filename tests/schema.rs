//! The JSON Schema that `stickslip schema` prints: every shipped problem
//! validates against it, and each file it rejects (a missing mass, a negative
//! stiffness, both forms of an either-or pair, an unknown key or model, a
//! margin above 1, …) `stickslip check` rejects too, with exit code 2; the
//! files it accepts at the ends of the ranges the tool accepts as well.
//!
//! The validator below knows exactly the keywords the schema uses and panics
//! on any other, so that it cannot pass a schema it does not understand.

use crate::common;

use common::{problem, stickslip};
use serde_json::{json, Value};

// ---------------------------------------------------------------- validator

/// Keywords that only annotate: they never make an instance invalid.
const ANNOTATIONS: [&str; 5] = ["$schema", "title", "description", "default", "examples"];

/// Whether `instance` is valid against `schema`, whose `$ref`s point into
/// `root`; `Err` says where and why not. Panics on a keyword it does not know.
fn validate(root: &Value, schema: &Value, instance: &Value, at: &str) -> Result<(), String> {
    let map = match schema {
        Value::Bool(true) => return Ok(()),
        Value::Bool(false) => return Err(format!("{at}: not allowed here")),
        Value::Object(map) => map,
        other => panic!("{at}: a schema must be an object or a boolean, not {other}"),
    };
    let fail = |why: String| Err(format!("{at}: {why}"));
    for (key, rule) in map {
        match key.as_str() {
            k if ANNOTATIONS.contains(&k) => {}
            // Read by "properties", and by "if" below.
            "$defs" | "additionalProperties" | "then" | "else" => {}
            "$ref" => {
                let name = rule
                    .as_str()
                    .and_then(|r| r.strip_prefix("#/$defs/"))
                    .unwrap_or_else(|| panic!("{at}: a $ref this validator cannot follow: {rule}"));
                let target = root["$defs"]
                    .get(name)
                    .unwrap_or_else(|| panic!("{at}: $ref to a missing definition {name}"));
                validate(root, target, instance, at)?;
            }
            "type" => {
                let types: Vec<&str> = match rule {
                    Value::String(t) => vec![t.as_str()],
                    Value::Array(ts) => ts.iter().map(|t| t.as_str().expect("type names")).collect(),
                    other => panic!("{at}: type {other}"),
                };
                if !types.iter().any(|t| has_type(instance, t, at)) {
                    return fail(format!("{instance} is not of type {}", types.join(" or ")));
                }
            }
            "enum" => {
                let options = rule.as_array().expect("enum is a list");
                if !options.iter().any(|o| same(o, instance)) {
                    return fail(format!("{instance} is not one of {rule}"));
                }
            }
            "const" => {
                if !same(rule, instance) {
                    return fail(format!("{instance} is not {rule}"));
                }
            }
            "minimum" | "maximum" | "exclusiveMinimum" | "exclusiveMaximum" | "multipleOf" => {
                let bound = rule.as_f64().unwrap_or_else(|| panic!("{at}: {key} {rule}"));
                let Some(x) = instance.as_f64() else { continue };
                let ok = match key.as_str() {
                    "minimum" => x >= bound,
                    "maximum" => x <= bound,
                    "exclusiveMinimum" => x > bound,
                    "exclusiveMaximum" => x < bound,
                    _ => (x / bound).fract() == 0.0,
                };
                if !ok {
                    return fail(format!("{x} breaks {key} {bound}"));
                }
            }
            "minItems" | "maxItems" => {
                let bound = rule.as_u64().expect("a count") as usize;
                let Some(items) = instance.as_array() else { continue };
                if (key == "minItems" && items.len() < bound) || (key == "maxItems" && items.len() > bound) {
                    return fail(format!("{} items break {key} {bound}", items.len()));
                }
            }
            "minProperties" | "maxProperties" => {
                let bound = rule.as_u64().expect("a count") as usize;
                let Some(object) = instance.as_object() else { continue };
                let n = object.len();
                if (key == "minProperties" && n < bound) || (key == "maxProperties" && n > bound) {
                    return fail(format!("{n} keys break {key} {bound}"));
                }
            }
            "required" => {
                let Some(object) = instance.as_object() else { continue };
                for name in rule.as_array().expect("required is a list") {
                    let name = name.as_str().expect("a key");
                    if !object.contains_key(name) {
                        return fail(format!("missing required key {name}"));
                    }
                }
            }
            "properties" => {
                let Some(object) = instance.as_object() else { continue };
                let properties = rule.as_object().expect("properties is an object");
                for (name, value) in object {
                    let inner = format!("{at}.{name}");
                    match properties.get(name) {
                        Some(property) => validate(root, property, value, &inner)?,
                        None => {
                            if let Some(extra) = map.get("additionalProperties") {
                                validate(root, extra, value, &inner).map_err(|_| format!("{inner}: unknown key"))?;
                            }
                        }
                    }
                }
            }
            "items" => {
                let Some(items) = instance.as_array() else { continue };
                for (i, item) in items.iter().enumerate() {
                    validate(root, rule, item, &format!("{at}[{i}]"))?;
                }
            }
            "allOf" => {
                for sub in rule.as_array().expect("allOf is a list") {
                    validate(root, sub, instance, at)?;
                }
            }
            "anyOf" => {
                let subs = rule.as_array().expect("anyOf is a list");
                if !subs.iter().any(|s| validate(root, s, instance, at).is_ok()) {
                    return fail(format!("{instance} matches none of anyOf"));
                }
            }
            "oneOf" => {
                let subs = rule.as_array().expect("oneOf is a list");
                let n = subs.iter().filter(|s| validate(root, s, instance, at).is_ok()).count();
                if n != 1 {
                    return fail(format!("matches {n} of oneOf, not exactly one"));
                }
            }
            "not" => {
                if validate(root, rule, instance, at).is_ok() {
                    return fail(format!("matches a schema it must not ({rule})"));
                }
            }
            "if" => {
                let branch = if validate(root, rule, instance, at).is_ok() {
                    map.get("then")
                } else {
                    map.get("else")
                };
                if let Some(branch) = branch {
                    validate(root, branch, instance, at)?;
                }
            }
            unknown => panic!("{at}: the validator does not know the keyword {unknown:?}"),
        }
    }
    if (map.contains_key("then") || map.contains_key("else")) && !map.contains_key("if") {
        panic!("{at}: then/else without if");
    }
    Ok(())
}

/// Whether `instance` has the JSON Schema type `name`.
fn has_type(instance: &Value, name: &str, at: &str) -> bool {
    match name {
        "object" => instance.is_object(),
        "array" => instance.is_array(),
        "string" => instance.is_string(),
        "number" => instance.is_number(),
        "integer" => instance.as_f64().is_some_and(|x| x.fract() == 0.0),
        "boolean" => instance.is_boolean(),
        "null" => instance.is_null(),
        other => panic!("{at}: unknown type {other}"),
    }
}

/// JSON Schema equality: numbers by value (1 = 1.0), the rest structurally.
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q)),
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        _ => a == b,
    }
}

fn check_against(schema: &Value, instance: &Value) -> Result<(), String> {
    validate(schema, schema, instance, "$")
}

// ------------------------------------------------------ the validator itself

#[test]
fn the_validator_rejects_a_wrong_type_and_honours_each_bound_at_its_end() {
    let number = json!({ "type": "number" });
    assert!(check_against(&number, &json!(1.5)).is_ok());
    assert!(check_against(&number, &json!(2)).is_ok());
    assert!(check_against(&number, &json!("1.5")).is_err());
    assert!(check_against(&number, &json!([1.5])).is_err());
    let integer = json!({ "type": "integer" });
    assert!(check_against(&integer, &json!(5.0)).is_ok());
    assert!(check_against(&integer, &json!(5.5)).is_err());
    // At the boundary value: exclusiveMinimum refuses it, minimum takes it.
    let exclusive = json!({ "type": "number", "exclusiveMinimum": 0 });
    let inclusive = json!({ "type": "number", "minimum": 0 });
    assert!(check_against(&exclusive, &json!(0.0)).is_err());
    assert!(check_against(&exclusive, &json!(1e-300)).is_ok());
    assert!(check_against(&inclusive, &json!(0.0)).is_ok());
    assert!(check_against(&inclusive, &json!(-1e-300)).is_err());
    let upper = json!({ "maximum": 1, "exclusiveMaximum": 2 });
    assert!(check_against(&upper, &json!(1)).is_ok());
    assert!(check_against(&upper, &json!(1.0000001)).is_err());
    let whole = json!({ "multipleOf": 1 });
    assert!(check_against(&whole, &json!(3.0)).is_ok());
    assert!(check_against(&whole, &json!(3.5)).is_err());
}

#[test]
fn the_validator_follows_refs_and_the_combinators() {
    let schema = json!({
        "$defs": { "Positive": { "type": "number", "exclusiveMinimum": 0 } },
        "type": "object",
        "properties": { "a": { "$ref": "#/$defs/Positive" }, "b": { "enum": ["x", 2] } },
        "additionalProperties": false,
        "oneOf": [{ "required": ["a"] }, { "required": ["b"] }],
        "not": { "required": ["c"] },
        "if": { "properties": { "b": { "const": 2 } }, "required": ["b"] },
        "then": { "properties": { "a": false } }
    });
    assert!(check_against(&schema, &json!({ "a": 1 })).is_ok());
    assert!(check_against(&schema, &json!({ "a": -1 })).is_err(), "through the $ref");
    assert!(check_against(&schema, &json!({ "b": "x" })).is_ok());
    assert!(
        check_against(&schema, &json!({ "b": 2.0 })).is_ok(),
        "numbers compare by value"
    );
    assert!(check_against(&schema, &json!({ "b": "y" })).is_err(), "enum");
    assert!(
        check_against(&schema, &json!({ "a": 1, "b": "x" })).is_err(),
        "both of oneOf"
    );
    assert!(check_against(&schema, &json!({})).is_err(), "neither of oneOf");
    assert!(
        check_against(&schema, &json!({ "a": 1, "z": 0 })).is_err(),
        "additionalProperties"
    );
    let any = json!({ "anyOf": [{ "type": "array", "minItems": 1 }, { "type": "object", "maxProperties": 0 }] });
    assert!(check_against(&any, &json!([1])).is_ok());
    assert!(check_against(&any, &json!([])).is_err());
    assert!(check_against(&any, &json!({})).is_ok());
    assert!(check_against(&any, &json!({ "k": 1 })).is_err());
}

#[test]
#[should_panic(expected = "does not know the keyword \"pattern\"")]
fn the_validator_refuses_a_keyword_it_does_not_know() {
    let _ = check_against(&json!({ "type": "string", "pattern": "^a" }), &json!("a"));
}

// ----------------------------------------------------------- schema vs tool

fn schema() -> Value {
    let out = stickslip().arg("schema").output().unwrap();
    assert!(out.status.success());
    serde_json::from_slice(&out.stdout).expect("the schema is JSON")
}

/// A problem file as the JSON an editor validates.
fn as_json(text: &str) -> Value {
    let table: toml::Table = toml::from_str(text).expect("TOML");
    serde_json::to_value(table).unwrap()
}

fn shipped(name: &str) -> toml::Table {
    toml::from_str(&std::fs::read_to_string(problem(name)).unwrap()).unwrap()
}

/// The table at a dotted path, created when absent; a number is an index
/// into an array of tables (`design.vary.0`).
fn table_at<'a>(table: &'a mut toml::Table, path: &[&str]) -> &'a mut toml::Table {
    let Some((key, rest)) = path.split_first() else {
        return table;
    };
    let next = table
        .entry(key.to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if next.is_array() {
        let index: usize = rest[0].parse().expect("an index into an array of tables");
        let entry = &mut next.as_array_mut().unwrap()[index];
        return table_at(entry.as_table_mut().expect("an array of tables"), &rest[1..]);
    }
    table_at(next.as_table_mut().expect("a table"), rest)
}

fn set(table: &mut toml::Table, path: &str, value: impl Into<toml::Value>) {
    let keys: Vec<&str> = path.split('.').collect();
    let (last, parents) = keys.split_last().unwrap();
    table_at(table, parents).insert(last.to_string(), value.into());
}

fn remove(table: &mut toml::Table, path: &str) {
    let keys: Vec<&str> = path.split('.').collect();
    let (last, parents) = keys.split_last().unwrap();
    assert!(table_at(table, parents).remove(*last).is_some(), "{path} was there");
}

/// `stickslip check` of `text`: its exit code and stderr.
fn tool_check(text: &str) -> (i32, String) {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("problem.toml");
    std::fs::write(&file, text).unwrap();
    let out = stickslip().arg("check").arg(&file).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8(out.stderr).unwrap())
}

#[test]
fn every_shipped_problem_validates() {
    let schema = schema();
    let mut names: Vec<String> = common::names(&problem(""))
        .into_iter()
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 10, "the problems: {names:?}");
    for name in names {
        let text = std::fs::read_to_string(problem(&name)).unwrap();
        check_against(&schema, &as_json(&text)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(tool_check(&text).0, 0, "{name}: check accepts it");
    }
}

/// A change to a shipped problem.
struct Case {
    what: &'static str,
    base: &'static str,
    edit: fn(&mut toml::Table),
    /// What the tool's message names.
    names: &'static str,
}

const REJECTED: &[Case] = &[
    Case {
        what: "mass removed",
        base: "seed-sample.toml",
        edit: |t| remove(t, "system.mass"),
        names: "system.mass",
    },
    Case {
        what: "[system] removed",
        base: "seed-sample.toml",
        edit: |t| remove(t, "system"),
        names: "system.mass",
    },
    Case {
        what: "stiffness = -1",
        base: "seed-sample.toml",
        edit: |t| set(t, "system.stiffness", -1.0),
        names: "system.stiffness",
    },
    Case {
        what: "mass = 0",
        base: "seed-sample.toml",
        edit: |t| set(t, "system.mass", 0.0),
        names: "system.mass",
    },
    Case {
        what: "drive_velocity = 0",
        base: "seed-sample.toml",
        edit: |t| set(t, "system.drive_velocity", 0),
        names: "system.drive_velocity",
    },
    Case {
        what: "damping_ratio < 0",
        base: "seed-sample.toml",
        edit: |t| set(t, "system.damping_ratio", -0.1),
        names: "system.damping_ratio",
    },
    Case {
        what: "gravity = 0",
        base: "seed-sample.toml",
        edit: |t| set(t, "system.gravity", 0.0),
        names: "system.gravity",
    },
    Case {
        what: "both damping_ratio and damping",
        base: "seed-sample.toml",
        edit: |t| set(t, "system.damping", 0.4),
        names: "both given",
    },
    Case {
        what: "neither damping_ratio nor damping",
        base: "seed-sample.toml",
        edit: |t| remove(t, "system.damping_ratio"),
        names: "neither given",
    },
    Case {
        what: "both mu and kinetic_force",
        base: "seed-sample.toml",
        edit: |t| set(t, "friction.kinetic_force", 1.0),
        names: "friction.mu / friction.kinetic_force",
    },
    Case {
        what: "both static_ratio and static_force",
        base: "seed-sample.toml",
        edit: |t| set(t, "friction.static_force", 2.0),
        names: "friction.static_ratio / friction.static_force",
    },
    Case {
        what: "static_ratio < 1",
        base: "seed-sample.toml",
        edit: |t| set(t, "friction.static_ratio", 0.9),
        names: "friction.static_ratio",
    },
    Case {
        what: "mu = 0",
        base: "seed-sample.toml",
        edit: |t| set(t, "friction.mu", 0.0),
        names: "friction.mu",
    },
    Case {
        what: "an unknown key",
        base: "seed-sample.toml",
        edit: |t| set(t, "system.colour", "red"),
        names: "colour",
    },
    Case {
        what: "an unknown section",
        base: "seed-sample.toml",
        edit: |t| set(t, "solver.order", 4),
        names: "solver",
    },
    Case {
        what: "a number as text",
        base: "seed-sample.toml",
        edit: |t| set(t, "system.mass", "1.0"),
        names: "mass",
    },
    Case {
        what: "compare.stribeck.stribeck_velocity = -1",
        base: "compare-models.toml",
        edit: |t| set(t, "compare.stribeck.stribeck_velocity", -1.0),
        names: "compare.stribeck.stribeck_velocity",
    },
    Case {
        what: "compare.lugre.sigma1 = -1",
        base: "compare-models.toml",
        edit: |t| set(t, "compare.lugre.sigma1", -1.0),
        names: "compare.lugre.sigma1",
    },
    Case {
        what: "a Stribeck key in [compare.lugre]",
        base: "compare-models.toml",
        edit: |t| set(t, "compare.lugre.viscous", 0.1),
        names: "viscous",
    },
    Case {
        what: "friction.model = \"coulomb\"",
        base: "seed-sample.toml",
        edit: |t| set(t, "friction.model", "coulomb"),
        names: "coulomb",
    },
    Case {
        what: "damper = \"wall\"",
        base: "seed-sample.toml",
        edit: |t| set(t, "system.damper", "wall"),
        names: "wall",
    },
    Case {
        what: "design.margin = 2",
        base: "min-damping.toml",
        edit: |t| set(t, "design.margin", 2.0),
        names: "design.margin",
    },
    Case {
        what: "design.margin < 0",
        base: "min-damping.toml",
        edit: |t| set(t, "design.margin", -0.1),
        names: "design.margin",
    },
    Case {
        what: "max_damping_ratio = 0",
        base: "min-damping.toml",
        edit: |t| set(t, "design.max_damping_ratio", 0.0),
        names: "design.max_damping_ratio",
    },
    Case {
        what: "criterion = \"never\"",
        base: "min-damping.toml",
        edit: |t| set(t, "design.criterion", "never"),
        names: "never",
    },
    Case {
        what: "a stribeck key with stiction",
        base: "seed-sample.toml",
        edit: |t| set(t, "friction.viscous", 0.0),
        names: "friction.viscous",
    },
    Case {
        what: "lugre without sigma0",
        base: "lugre-1995.toml",
        edit: |t| remove(t, "friction.sigma0"),
        names: "friction.sigma0",
    },
    Case {
        what: "lugre without sigma1",
        base: "lugre-1995.toml",
        edit: |t| remove(t, "friction.sigma1"),
        names: "friction.sigma1",
    },
    Case {
        what: "lugre without stribeck_velocity",
        base: "lugre-1995.toml",
        edit: |t| remove(t, "friction.stribeck_velocity"),
        names: "friction.stribeck_velocity",
    },
    Case {
        what: "a stribeck key with lugre",
        base: "lugre-1995.toml",
        edit: |t| set(t, "friction.stribeck_exponent", 2.0),
        names: "friction.stribeck_exponent",
    },
    Case {
        what: "stribeck without stribeck_velocity",
        base: "stribeck-unstable.toml",
        edit: |t| remove(t, "friction.stribeck_velocity"),
        names: "friction.stribeck_velocity",
    },
    Case {
        what: "a lugre key with stribeck",
        base: "stribeck-unstable.toml",
        edit: |t| set(t, "friction.sigma0", 1e5),
        names: "friction.sigma0",
    },
    Case {
        what: "the exact engine for lugre",
        base: "lugre-1995.toml",
        edit: |t| set(t, "simulation.engine", "exact"),
        names: "simulation.engine",
    },
    Case {
        what: "rtol above 0.01",
        base: "lugre-1995.toml",
        edit: |t| set(t, "simulation.rtol", 0.02),
        names: "simulation.rtol",
    },
    Case {
        what: "duration = 0",
        base: "seed-sample.toml",
        edit: |t| set(t, "simulation.duration", 0.0),
        names: "simulation.duration",
    },
    Case {
        what: "output_step < 0",
        base: "seed-sample.toml",
        edit: |t| set(t, "simulation.output_step", -1.0),
        names: "simulation.output_step",
    },
    Case {
        what: "report.samples = 5",
        base: "guideline-report.toml",
        edit: |t| set(t, "report.samples", 5),
        names: "report.samples",
    },
    Case {
        what: "an unknown sweep parameter",
        base: "seed-sweep.toml",
        edit: |t| set(t, "sweep.system.colour", toml::Value::Array(vec![1.into()])),
        names: "sweep.system.colour",
    },
    Case {
        what: "an empty sweep list",
        base: "seed-sweep.toml",
        edit: |t| set(t, "sweep.system.mass", toml::Value::Array(vec![])),
        names: "sweep.system.mass",
    },
    Case {
        what: "sweep steps = 0",
        base: "seed-sweep.toml",
        edit: |t| {
            set(
                t,
                "sweep.system.mass",
                toml::toml! { from = 1.0
                to = 2.0
                steps = 0 },
            )
        },
        names: "sweep.system.mass.steps",
    },
    Case {
        what: "sweep steps = 2.5",
        base: "seed-sweep.toml",
        edit: |t| {
            set(
                t,
                "sweep.system.mass",
                toml::toml! { from = 1.0
                to = 2.0
                steps = 2.5 },
            )
        },
        names: "sweep.system.mass.steps",
    },
    Case {
        what: "a log sweep from 0",
        base: "seed-sweep.toml",
        edit: |t| {
            set(
                t,
                "sweep.system.mass",
                toml::toml! { from = 0.0
                to = 2.0
                steps = 3
                scale = "log" },
            )
        },
        names: "sweep.system.mass.from",
    },
    Case {
        what: "a sweep scale \"cubic\"",
        base: "seed-sweep.toml",
        edit: |t| {
            set(
                t,
                "sweep.system.mass",
                toml::toml! { from = 1.0
                to = 2.0
                steps = 3
                scale = "cubic" },
            )
        },
        names: "sweep.system.mass.scale",
    },
    Case {
        what: "both forms of a pair in [sweep]",
        base: "seed-sweep.toml",
        edit: |t| set(t, "sweep.friction.kinetic_force", toml::Value::Array(vec![1.0.into()])),
        names: "sweep.friction.kinetic_force",
    },
    Case {
        what: "a sweep without the fixed damping",
        base: "seed-sweep.toml",
        edit: |t| remove(t, "system.damping_ratio"),
        names: "neither given",
    },
    Case {
        what: "an empty [sweep]",
        base: "seed-sample.toml",
        edit: |t| set(t, "sweep", toml::Table::new()),
        names: "sweep",
    },
    Case {
        what: "the duration in [envelope]",
        base: "design-slideway.toml",
        edit: |t| set(t, "envelope.simulation.duration", toml::Value::Array(vec![10.0.into()])),
        names: "envelope.simulation.duration",
    },
    Case {
        what: "an envelope interval with steps",
        base: "design-slideway.toml",
        edit: |t| {
            set(
                t,
                "envelope.system.mass",
                toml::toml! { from = 1.0
                to = 2.0
                steps = 3 },
            )
        },
        names: "envelope.system.mass.steps",
    },
    Case {
        what: "vary of gravity",
        base: "design-slideway.toml",
        edit: |t| set(t, "design.vary.0.param", "system.gravity"),
        names: "design.vary[1].param",
    },
    Case {
        what: "vary of an unknown parameter",
        base: "design-slideway.toml",
        edit: |t| set(t, "design.vary.0.param", "system.colour"),
        names: "system.colour",
    },
    Case {
        what: "vary cost = 0",
        base: "design-slideway.toml",
        edit: |t| set(t, "design.vary.0.cost", 0.0),
        names: "design.vary[1].cost",
    },
    Case {
        what: "a figure of an unknown metric",
        base: "seed-sweep.toml",
        edit: |t| set(t, "figure.0.metric", "loudness"),
        names: "loudness",
    },
    Case {
        what: "a safe_region axis of the duration",
        base: "safe-region.toml",
        edit: |t| set(t, "safe_region.x", "simulation.duration"),
        names: "safe_region.x",
    },
];

#[test]
fn the_schema_and_check_reject_the_same_files() {
    let schema = schema();
    for case in REJECTED {
        let mut table = shipped(case.base);
        (case.edit)(&mut table);
        let text = toml::to_string(&table).unwrap();
        let verdict = check_against(&schema, &as_json(&text));
        assert!(verdict.is_err(), "{}: the schema accepts\n{text}", case.what);
        let (code, stderr) = tool_check(&text);
        assert_eq!(code, 2, "{}: check exits {code}: {stderr}", case.what);
        assert!(
            stderr.contains(case.names),
            "{}: check's message does not name {}: {stderr}",
            case.what,
            case.names
        );
    }
}

/// Files at the ends of the ranges, and the forms the tool takes: the schema
/// must accept each one that check accepts.
const ACCEPTED: &[Case] = &[
    Case {
        what: "damping_ratio = 0",
        base: "seed-sample.toml",
        edit: |t| set(t, "system.damping_ratio", 0.0),
        names: "",
    },
    Case {
        what: "static_ratio = 1",
        base: "seed-sample.toml",
        edit: |t| set(t, "friction.static_ratio", 1),
        names: "",
    },
    Case {
        what: "integer mass",
        base: "seed-sample.toml",
        edit: |t| set(t, "system.mass", 2),
        names: "",
    },
    Case {
        what: "damping instead of damping_ratio",
        base: "seed-sample.toml",
        edit: |t| {
            remove(t, "system.damping_ratio");
            set(t, "system.damping", 0.0)
        },
        names: "",
    },
    Case {
        what: "forces instead of mu and static_ratio",
        base: "seed-sample.toml",
        edit: |t| {
            remove(t, "friction.mu");
            remove(t, "friction.static_ratio");
            set(t, "friction.kinetic_force", 1.0);
            set(t, "friction.static_force", 1.0);
        },
        names: "",
    },
    Case {
        what: "no friction.model, gravity set",
        base: "seed-sample.toml",
        edit: |t| {
            remove(t, "friction.model");
            set(t, "system.gravity", 1.62)
        },
        names: "",
    },
    Case {
        what: "margin = 1",
        base: "min-damping.toml",
        edit: |t| set(t, "design.margin", 1.0),
        names: "",
    },
    Case {
        what: "margin = 0, criterion",
        base: "min-damping.toml",
        edit: |t| {
            set(t, "design.margin", 0);
            set(t, "design.criterion", "steady_sliding")
        },
        names: "",
    },
    Case {
        what: "rtol = atol = 0.01",
        base: "lugre-1995.toml",
        edit: |t| {
            set(t, "simulation.rtol", 0.01);
            set(t, "simulation.atol", 0.01)
        },
        names: "",
    },
    Case {
        what: "the numerical engine for stiction",
        base: "seed-sample.toml",
        edit: |t| set(t, "simulation.engine", "numerical"),
        names: "",
    },
    Case {
        what: "stribeck defaults",
        base: "stribeck-unstable.toml",
        edit: |t| {
            remove(t, "friction.viscous");
            remove(t, "friction.stribeck_exponent")
        },
        names: "",
    },
    Case {
        what: "report.samples = 11",
        base: "guideline-report.toml",
        edit: |t| set(t, "report.samples", 11),
        names: "",
    },
    Case {
        what: "a log sweep range with steps as a float",
        base: "seed-sweep.toml",
        edit: |t| {
            set(
                t,
                "sweep.system.mass",
                toml::toml! { from = 1.0
                to = 2.0
                steps = 3.0
                scale = "log" },
            )
        },
        names: "",
    },
    Case {
        what: "a sweep of the damping beside a fixed damping_ratio",
        base: "seed-sample.toml",
        edit: |t| {
            set(
                t,
                "sweep.system.damping",
                toml::Value::Array(vec![0.1.into(), 0.2.into()]),
            )
        },
        names: "",
    },
    Case {
        what: "a sweep of the duration",
        base: "seed-sample.toml",
        edit: |t| {
            set(
                t,
                "sweep.simulation.duration",
                toml::toml! { from = 10
                to = 20
                steps = 2 },
            )
        },
        names: "",
    },
    Case {
        what: "an envelope interval that meets",
        base: "design-slideway.toml",
        edit: |t| {
            set(
                t,
                "envelope.system.gravity",
                toml::toml! { from = 9.81
                to = 9.81 },
            )
        },
        names: "",
    },
    Case {
        what: "vary with a linear cost",
        base: "design-slideway.toml",
        edit: |t| set(t, "design.vary.0.cost_model", "linear"),
        names: "",
    },
    Case {
        what: "a figure of a motor drive's metric over its gains",
        base: "drill-string.toml",
        edit: |t| {
            set(t, "sweep.drive.kp", vec![1000.0, 38000.0]);
            set(t, "sweep.drive.ki", vec![100.0, 100000.0]);
            let figure: toml::Table =
                toml::from_str("x = \"drive.kp\"\ny = \"drive.ki\"\nmetric = \"severity\"").unwrap();
            t.insert("figure".into(), toml::Value::Array(vec![toml::Value::Table(figure)]));
        },
        names: "",
    },
];

#[test]
fn the_schema_accepts_what_check_accepts_at_the_ends_of_the_ranges() {
    let schema = schema();
    for case in ACCEPTED {
        let mut table = shipped(case.base);
        (case.edit)(&mut table);
        let text = toml::to_string(&table).unwrap();
        let (code, stderr) = tool_check(&text);
        assert_eq!(code, 0, "{}: check refuses it: {stderr}\n{text}", case.what);
        check_against(&schema, &as_json(&text)).unwrap_or_else(|e| panic!("{}: the schema refuses it: {e}", case.what));
    }
}

#[test]
fn the_schema_names_no_internal_paths_and_keeps_no_null() {
    let text = serde_json::to_string(&schema()).unwrap();
    for internal in ["crate::", "null", "\"format\""] {
        assert!(!text.contains(internal), "the schema holds {internal}");
    }
}

#[test]
fn every_friction_model_has_its_rule_of_keys() {
    let schema = schema();
    let models: Vec<&str> = schema["$defs"]["FrictionModel"]["oneOf"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["const"].as_str().unwrap())
        .collect();
    assert_eq!(models, ["stiction", "stribeck", "lugre"]);
    let rules = schema["$defs"]["FrictionSpec"]["allOf"].as_array().unwrap();
    for model in models {
        let ruled = rules
            .iter()
            .any(|r| r["if"]["properties"]["model"]["const"] == model && r["then"]["properties"].is_object());
        assert!(ruled, "no rule of keys for {model}");
    }
}
