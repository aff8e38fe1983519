//! Readers of the TOML tables that problem files write with dotted keys
//! (`[sweep]`, `[envelope]`, `[report] range`, `[safe_region] range`): their
//! leaves with full paths, numbers, and the one reader of an interval
//! `{ from, to }`. Every error names the key as written (`report.range.system.mass.to`),
//! the value, and what is allowed.

use crate::error::InputError;

/// Leaves of a TOML table written with dotted keys, with their full paths.
/// A table holding `from`, `to` or `steps` is a range, hence a leaf.
pub(crate) fn dotted_leaves<'a>(table: &'a toml::Table, prefix: &str, out: &mut Vec<(String, &'a toml::Value)>) {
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

/// The first value that `values` holds twice, if any (`-0` and `0` are one
/// value). An axis's repeated value adds only copies: rows twice over, a
/// figure axis of zero width, a table's row twice.
pub(crate) fn repeated(values: &[f64]) -> Option<f64> {
    let twice = |sorted: &[f64]| sorted.windows(2).find(|w| w[0] == w[1]).map(|w| w[0]);
    // Ranges come sorted (up to 10^7 values): no copy to sort then.
    if values.windows(2).all(|w| w[0] <= w[1]) || values.windows(2).all(|w| w[0] >= w[1]) {
        return twice(values);
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    twice(&sorted)
}

/// A list of numbers `name = [ … ]` read as an axis: each a finite number
/// (else an error saying `allowed`), none twice ([`repeated`]).
pub(crate) fn distinct_numbers(items: &[toml::Value], name: &str, allowed: &str) -> Result<Vec<f64>, InputError> {
    let values: Vec<f64> = items
        .iter()
        .map(|v| number(v, name, allowed))
        .collect::<Result<_, _>>()?;
    match repeated(&values) {
        Some(v) => Err(InputError::new(
            name,
            format!("{} listed twice", crate::numerics::format::format_shortest(v)),
            "a list of distinct numbers (a repeated value adds only a copy)",
        )),
        None => Ok(values),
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

    /// The raw value at `key`, if the table has it (e.g. an optional `scale`).
    pub fn get(&self, key: &str) -> Option<&'a toml::Value> {
        self.table.get(key)
    }
}

/// Whether an interval `{ from, to }` may be a single point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ends {
    /// `from < to`: a range to sample or search.
    Distinct,
    /// `from ≤ to`: an operating envelope may pin a parameter.
    MayMeet,
}

/// The interval `name = { from, to }` (both finite numbers, in the
/// parameter's unit; no other key). `form` says what the whole entry must be,
/// for the message when a key is missing.
pub fn interval(table: &toml::Table, name: &str, form: &str, ends: Ends) -> Result<(f64, f64), InputError> {
    let range = RangeTable::new(table, name, &["from", "to"])?;
    let (lo, hi) = (range.number("from", form)?, range.number("to", form)?);
    let (ordered, allowed) = match ends {
        Ends::Distinct => (lo < hi, format!("a number > from = {lo}")),
        Ends::MayMeet => (lo <= hi, format!("a number ≥ from = {lo}")),
    };
    if !ordered {
        return Err(InputError::new(format!("{name}.to"), hi, allowed));
    }
    Ok((lo, hi))
}

/// The interval `{ from, to }` (with `from < to`) that the dotted table of
/// `section` (e.g. `report.range`) gives for the parameter `path`; `None`
/// when the table or its entry for `path` is absent.
pub(crate) fn interval_for(
    table: Option<&toml::Table>,
    section: &str,
    path: &str,
) -> Result<Option<(f64, f64)>, InputError> {
    let Some(table) = table else {
        return Ok(None);
    };
    let mut leaves = Vec::new();
    dotted_leaves(table, "", &mut leaves);
    let name = format!("{section}.{path}");
    match leaves.into_iter().find(|(p, _)| p == path).map(|(_, v)| v) {
        None => Ok(None),
        Some(toml::Value::Table(range)) => interval(range, &name, "{ from, to }", Ends::Distinct).map(Some),
        Some(other) => Err(InputError::new(name, other, "{ from, to }")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    #[test]
    fn reads_an_interval_among_dotted_keys() {
        let t = table("system.mass = { from = 1, to = 2.5 }\nfriction.mu = { from = 0.1, to = 0.2 }");
        assert_eq!(interval_for(Some(&t), "s", "system.mass").unwrap(), Some((1.0, 2.5)));
        assert_eq!(interval_for(Some(&t), "s", "system.stiffness").unwrap(), None);
        assert_eq!(interval_for(None, "s", "system.mass").unwrap(), None);
    }

    #[test]
    fn names_the_key_that_is_wrong() {
        let t = table("system.mass = { from = 2, to = 2 }");
        assert_eq!(
            interval_for(Some(&t), "s", "system.mass").unwrap_err().field,
            "s.system.mass.to"
        );
        let pinned = table("from = 2\nto = 2");
        assert_eq!(interval(&pinned, "e", "f", Ends::MayMeet).unwrap(), (2.0, 2.0));
        let t = table("system.mass = { from = 1, upto = 2 }");
        assert_eq!(
            interval_for(Some(&t), "s", "system.mass").unwrap_err().field,
            "s.system.mass.upto"
        );
        let t = table("system.mass = 3");
        assert_eq!(
            interval_for(Some(&t), "s", "system.mass").unwrap_err().field,
            "s.system.mass"
        );
    }
}
