//! `--set path=value` overrides of a problem file.

use crate::model::design::EXCLUSIVE_PAIRS;
use crate::model::units::{Units, DRIVE_SPEED_RPM};

/// One `--set path=value` override. The value is read as a TOML value
/// (`0.2`, `"ground"`, `true`); text that is not TOML is taken as a string.
/// Built only by parsing (`"friction.mu=0.2".parse()`), so the path is a
/// dotted path without empty parts.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    path: String,
    value: toml::Value,
    written: String,
    shown: String,
}

impl Override {
    /// The dotted path of the value, e.g. `friction.mu`.
    pub fn path(&self) -> &str {
        &self.path
    }
    /// The new value.
    pub fn value(&self) -> &toml::Value {
        &self.value
    }
    /// The override as `path=value`, the form it is parsed from.
    pub fn written(&self) -> &str {
        &self.written
    }
    /// The override as its front end names it in messages: `--set path=value`
    /// on the command line, or what [`Override::shown_as`] gave.
    pub fn shown(&self) -> &str {
        &self.shown
    }
    /// The same override, named `shown` in messages (a front end that does not
    /// take `--set`, such as Python's `set={"friction.mu": 0.2}`).
    pub fn shown_as(self, shown: String) -> Override {
        Override { shown, ..self }
    }
}

impl std::str::FromStr for Override {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (path, text) = s
            .split_once('=')
            .ok_or_else(|| format!("`{s}` is not of the form path=value (e.g. friction.mu=0.2)"))?;
        let path = path.trim();
        if path.is_empty() || path.split('.').any(|part| part.trim().is_empty()) {
            return Err(format!("`{path}` is not a parameter path such as system.mass"));
        }
        let value = parse_value(text.trim());
        // TOML has no float beyond f64's range: such a number would be read as a string.
        if let toml::Value::String(t) = &value {
            if t.parse::<f64>().is_ok_and(f64::is_infinite) && !t.to_ascii_lowercase().contains("inf") {
                return Err(format!(
                    "`{t}` is a number out of the range of double precision (magnitude at most 1.8e308)"
                ));
            }
        }
        Ok(Override {
            path: path.to_string(),
            value,
            written: s.to_string(),
            shown: format!("--set {s}"),
        })
    }
}

/// A TOML value from its text; text that is no TOML value is a string.
fn parse_value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("value = {text}"))
        .ok()
        .and_then(|mut table| table.remove("value"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

/// Set `path` (dotted, e.g. `friction.mu`) to `value` in a TOML table, making
/// the tables on the way. Setting one field of an either-or pair removes the other.
pub(crate) fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    set_path_in(table, path, value, Units::Linear)
}

/// [`set_path`] in a table written in `units`, whose either-or pairs have
/// that units' names (and rotary units the pair `drive_speed`, `drive_speed_rpm`).
pub(crate) fn set_path_in(table: &mut toml::Table, path: &str, value: toml::Value, units: Units) -> Result<(), String> {
    let parts: Vec<&str> = path.split('.').map(str::trim).collect();
    let (last, parents) = parts.split_last().ok_or("empty path")?;
    let mut current = table;
    for (depth, part) in parents.iter().enumerate() {
        let entry = current
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        current = entry
            .as_table_mut()
            .ok_or_else(|| format!("`{}` is not a section", parts[..=depth].join(".")))?;
    }
    let rpm = (units == Units::Rotary).then_some(("system.drive_speed", DRIVE_SPEED_RPM));
    let pairs = EXCLUSIVE_PAIRS
        .iter()
        .map(|&(first, second)| (units.path(first), units.path(second)))
        .chain(rpm);
    for (first, second) in pairs {
        let other = if path == first {
            second
        } else if path == second {
            first
        } else {
            continue;
        };
        current.remove(other.rsplit('.').next().unwrap_or(other));
    }
    current.insert(last.to_string(), value);
    Ok(())
}
