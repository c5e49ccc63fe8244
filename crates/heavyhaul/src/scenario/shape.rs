//! The first pass over a scenario file's table, before serde sees it: which keys are unknown and
//! which values serde would refuse (wrong type, negative count, unknown word). Both are judged
//! against [`ScenarioConfig::schema`], not a hand-kept list: a key is known when the serialized
//! configuration has it, a value is accepted when the configuration deserializes with it. What
//! remains deserializes in one go, so serde's stop at the first error never hides a problem; the
//! messages are written by the sections' checks, which know each key's rule.

use super::config::ScenarioConfig;
use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};
use toml::{Table, Value};

/// What the first pass found.
#[derive(Debug, Default)]
pub(super) struct Shape {
    /// Dotted paths of values serde refuses.
    pub rejected: BTreeSet<String>,
    /// Unknown keys per section path ("" is the root), in file order, with their values.
    pub unknown: BTreeMap<String, Vec<(String, Value)>>,
    /// Keys the schema allows per section path, sorted.
    pub allowed: BTreeMap<String, Vec<String>>,
}

/// Splits `raw` into what deserializes (returned) and what does not (recorded in the shape).
pub(super) fn sift(raw: &Table) -> (Table, Shape) {
    let schema = Value::Table(ScenarioConfig::schema());
    let mut shape = Shape::default();
    let mut kept = Table::new();
    sift_table(raw, &schema, &mut Vec::new(), &mut kept, &mut shape);
    (kept, shape)
}

fn sift_table(
    raw: &Table,
    schema: &Value,
    path: &mut Vec<String>,
    kept: &mut Table,
    shape: &mut Shape,
) {
    let Value::Table(known) = lookup(schema, path) else {
        return;
    };
    let dotted = path.join(".");
    let mut allowed: Vec<String> = known.keys().cloned().collect();
    allowed.sort_unstable();
    shape.allowed.insert(dotted.clone(), allowed);
    for (key, value) in raw {
        path.push(key.clone());
        match (known.get(key), value) {
            (None, _) => shape
                .unknown
                .entry(dotted.clone())
                .or_default()
                .push((key.clone(), value.clone())),
            (Some(Value::Table(_)), Value::Table(sub)) => {
                let mut kept_sub = Table::new();
                sift_table(sub, schema, path, &mut kept_sub, shape);
                kept.insert(key.clone(), Value::Table(kept_sub));
            }
            (Some(expected), _) if same_kind(expected, value) && accepts(schema, path, value) => {
                kept.insert(key.clone(), value.clone());
            }
            (Some(_), _) => {
                shape.rejected.insert(path.join("."));
            }
        }
        path.pop();
    }
}

/// Whether a TOML value has the kind the schema has there (serde alone would read a date as a
/// string, or an integer as a float, which is fine).
fn same_kind(expected: &Value, value: &Value) -> bool {
    match expected {
        Value::Float(_) => matches!(value, Value::Float(_) | Value::Integer(_)),
        other => other.type_str() == value.type_str(),
    }
}

fn lookup<'v>(v: &'v Value, path: &[String]) -> &'v Value {
    path.iter().fold(v, |v, k| &v[k.as_str()])
}

/// Whether the schema, with `path` set to `value`, still deserializes.
fn accepts(schema: &Value, path: &[String], value: &Value) -> bool {
    let mut probe = schema.clone();
    let (last, parents) = path.split_last().expect("a key path is never empty");
    let mut table = &mut probe;
    for k in parents {
        table = &mut table[k.as_str()];
    }
    if let Value::Table(t) = table {
        t.insert(last.clone(), value.clone());
    }
    ScenarioConfig::deserialize(probe).is_ok()
}
