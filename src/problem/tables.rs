//! Readers of the TOML tables that problem files write with dotted keys.

use crate::error::InputError;

/// Leaves of a TOML table written with dotted keys, with their full paths.
/// A table holding `from`, `to` or `steps` is a range, hence a leaf.
pub fn dotted_leaves<'a>(table: &'a toml::Table, prefix: &str, out: &mut Vec<(String, &'a toml::Value)>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(inner) if !["from", "to", "steps"].iter().any(|k| inner.contains_key(*k)) => {
                dotted_leaves(inner, &path, out)
            }
            _ => out.push((path, value)),
        }
    }
}

/// A TOML number as `f64`, or an error naming `field`.
pub fn number(value: &toml::Value, field: &str, allowed: &str) -> Result<f64, InputError> {
    let x = match value {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        other => return Err(InputError::new(field, other, allowed)),
    };
    if x.is_finite() {
        Ok(x)
    } else {
        Err(InputError::new(field, x, allowed))
    }
}

/// Check the keys of a range table `name = { ... }` and read its numbers.
pub struct RangeTable<'a> {
    table: &'a toml::Table,
    name: String,
}

impl<'a> RangeTable<'a> {
    /// A range table whose keys must all be among `allowed`.
    pub fn new(table: &'a toml::Table, name: &str, allowed: &[&str]) -> Result<Self, InputError> {
        if let Some(key) = table.keys().find(|k| !allowed.contains(&k.as_str())) {
            return Err(InputError::new(
                format!("{name}.{key}"),
                "unknown key",
                format!("one of {}", allowed.join(", ")),
            ));
        }
        Ok(RangeTable {
            table,
            name: name.to_string(),
        })
    }

    /// The number at `key`; `missing` tells what the whole table must be.
    pub fn number(&self, key: &str, missing: &str) -> Result<f64, InputError> {
        let field = format!("{}.{key}", self.name);
        self.table
            .get(key)
            .ok_or_else(|| InputError::new(&field, "missing", missing))
            .and_then(|v| number(v, &field, "a finite number"))
    }

    pub fn get(&self, key: &str) -> Option<&'a toml::Value> {
        self.table.get(key)
    }
}
