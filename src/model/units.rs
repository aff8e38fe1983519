//! Units: the names a problem file gives its quantities.
//!
//! The model is one degree of freedom; its mathematics does not care whether
//! the block slides or turns. `[system] units = "rotary"` names the same
//! quantities as a rotating system: the mass is an inertia (kg·m²), the
//! stiffness torsional (N·m/rad), the drive velocity a drive speed (rad/s, or
//! `drive_speed_rpm` in rpm), the friction forces torques (N·m). The engines
//! work on the SI-linear [`Design`](crate::model::design::Design) in either
//! case: a radian plays the metre and a torque the force, so every number is
//! the same and only names and units change.
//!
//! This module is the one table of those names ([`QUANTITIES`]): the problem
//! reader renames a rotary file's keys and parameter paths to the linear ones
//! ([`Units::translate`]) before it reads them, and everything said back
//! (messages, tables, labels) maps a linear path or unit to the file's
//! ([`Units::path`], [`Units::unit`], [`Units::speak`]).

use serde::{Deserialize, Serialize};

use crate::error::{Error, InputError};
use crate::numerics::format::format_shortest;

/// The units a problem file is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// A block on a surface: kg, N/m, N·s/m, m/s, N.
    #[default]
    Linear,
    /// A rotating inertia on a shaft: kg·m², N·m/rad, N·m·s/rad, rad/s, N·m.
    Rotary,
}

/// One quantity's path in a linear file, its path in a rotary file (`None`
/// where rotary units have no such key), and its unit in each.
pub type Quantity = (&'static str, Option<&'static str>, &'static str, &'static str);

/// Every numeric key of `[system]`, `[friction]` and `[drive]`, and every
/// column of `[measurement]` that holds a quantity ([`Quantity`]). A key whose
/// two paths are equal takes the same name in both units.
pub const QUANTITIES: [Quantity; 31] = [
    ("system.mass", Some("system.inertia"), "kg", "kg·m²"),
    ("system.stiffness", Some("system.stiffness"), "N/m", "N·m/rad"),
    ("system.damping_ratio", Some("system.damping_ratio"), "–", "–"),
    ("system.damping", Some("system.damping"), "N·s/m", "N·m·s/rad"),
    ("system.drive_velocity", Some("system.drive_speed"), "m/s", "rad/s"),
    ("system.gravity", None, "m/s²", ""),
    ("friction.mu", None, "–", ""),
    ("friction.kinetic_force", Some("friction.kinetic_torque"), "N", "N·m"),
    ("friction.static_ratio", Some("friction.static_ratio"), "–", "–"),
    ("friction.static_force", Some("friction.static_torque"), "N", "N·m"),
    (
        "friction.stribeck_velocity",
        Some("friction.stribeck_speed"),
        "m/s",
        "rad/s",
    ),
    (
        "friction.stribeck_exponent",
        Some("friction.stribeck_exponent"),
        "–",
        "–",
    ),
    ("friction.viscous", Some("friction.viscous"), "N·s/m", "N·m·s/rad"),
    ("friction.sigma0", Some("friction.sigma0"), "N/m", "N·m/rad"),
    ("friction.sigma1", Some("friction.sigma1"), "N·s/m", "N·m·s/rad"),
    ("friction.sigma2", Some("friction.sigma2"), "N·s/m", "N·m·s/rad"),
    ("friction.stuck_velocity", Some("friction.stuck_speed"), "m/s", "rad/s"),
    ("drive.inertia", Some("drive.inertia"), "kg", "kg·m²"),
    ("drive.kp", Some("drive.kp"), "N·s/m", "N·m·s/rad"),
    ("drive.ki", Some("drive.ki"), "N/m", "N·m/rad"),
    ("drive.torque_limit", Some("drive.torque_limit"), "N", "N·m"),
    ("measurement.position", Some("measurement.angle"), "m", "rad"),
    (
        "measurement.spring_force",
        Some("measurement.spring_torque"),
        "N",
        "N·m",
    ),
    (
        "measurement.drive_position",
        Some("measurement.drive_angle"),
        "m",
        "rad",
    ),
    (
        "measurement.drive_velocity",
        Some("measurement.drive_speed"),
        "m/s",
        "rad/s",
    ),
    ("measurement.velocity", Some("measurement.speed"), "m/s", "rad/s"),
    (
        "measurement.friction_force",
        Some("measurement.friction_torque"),
        "N",
        "N·m",
    ),
    (
        "measurement.breakaway_force",
        Some("measurement.breakaway_torque"),
        "N",
        "N·m",
    ),
    ("measurement.normal_force", None, "N", ""),
    (
        "measurement.stuck_velocity",
        Some("measurement.stuck_speed"),
        "m/s",
        "rad/s",
    ),
    (
        "measurement.peak_velocity",
        Some("measurement.peak_speed"),
        "m/s",
        "rad/s",
    ),
];

/// The rotary drive speed in revolutions per minute: `system.drive_speed`'s
/// alternative form, read as `drive_speed = drive_speed_rpm · 2π/60`.
pub const DRIVE_SPEED_RPM: &str = "system.drive_speed_rpm";

/// How a refused path's message begins: it names what was written, so it is
/// never spoken again ([`Units::speak`]).
const PATH_OF_UNITS: &str = "a parameter path of ";

/// rad/s per rpm.
pub const RAD_PER_S_PER_RPM: f64 = 2.0 * std::f64::consts::PI / 60.0;

/// Each linear unit's rotary unit: a radian for the metre, a torque for the
/// force. Longer units first, so that no unit is found inside another.
const UNIT_NAMES: [(&str, &str); 6] = [
    ("N·s/m", "N·m·s/rad"),
    ("N/m", "N·m/rad"),
    ("m/s", "rad/s"),
    ("kg", "kg·m²"),
    ("N", "N·m"),
    ("m", "rad"),
];

/// Phrases of messages that name a linear quantity, and their rotary names.
const PHRASES: [(&str, &str); 8] = [
    ("friction force", "friction torque"),
    ("spring force", "spring torque"),
    ("driver velocity", "drive speed"),
    ("drive velocity", "drive speed"),
    ("block position and velocity", "load angle and speed"),
    ("block velocity", "load speed"),
    ("the block", "the load"),
    ("break-away forces", "break-away torques"),
];

/// Which way [`Units::rename_table`] renames: from a file's names to the
/// linear ones the format reads, or back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Way {
    ToLinear,
    ToUnits,
}

/// The sections whose keys are quantities of [`QUANTITIES`].
const SECTIONS: [&str; 4] = ["system", "friction", "drive", "measurement"];

impl Units {
    /// Its name in problem files and output (`linear`, `rotary`).
    pub fn name(self) -> &'static str {
        match self {
            Units::Linear => "linear",
            Units::Rotary => "rotary",
        }
    }

    /// The units a problem table is written in: `system.units`, linear
    /// when it is absent (a value that is neither name is left to the typed
    /// reading, which names the allowed values).
    pub fn of_table(table: &toml::Table) -> Units {
        match table.get("system").and_then(|s| s.get("units")) {
            Some(toml::Value::String(name)) if name == Units::Rotary.name() => Units::Rotary,
            _ => Units::Linear,
        }
    }

    /// The path in these units of the quantity at the linear path `linear`
    /// (`system.mass` is `system.inertia` in rotary units); any other path,
    /// and every path in linear units, as it is.
    pub fn path(self, linear: &str) -> &str {
        match self {
            Units::Linear => linear,
            Units::Rotary => QUANTITIES
                .iter()
                .find(|q| q.0 == linear)
                .and_then(|q| q.1)
                .unwrap_or(linear),
        }
    }

    /// The unit in these units of the linear unit `linear` (`N` is `N·m` in
    /// rotary units); a unit without a rotary form as it is.
    pub fn unit(self, linear: &str) -> &str {
        match self {
            Units::Linear => linear,
            Units::Rotary => UNIT_NAMES.iter().find(|(l, _)| *l == linear).map_or(linear, |(_, r)| r),
        }
    }

    /// The linear path of a parameter path written in these units, for the
    /// key `key` that holds it (`safe_region.x`, `--x`): a rotary name is
    /// renamed, a path of the other units refused with its counterpart, any
    /// other path returned as it is for its reader to judge.
    pub fn linear_path(self, written: &str, key: &str) -> Result<String, InputError> {
        self.linear_of(written)
            .map_err(|why| InputError::new(key, written, format!("{PATH_OF_UNITS}{} units: {why}", self.name())))
    }

    /// [`Units::linear_path`] without the key: the path, or why these units refuse it.
    fn linear_of(self, written: &str) -> Result<String, String> {
        let linear_counterpart = |linear: &str| {
            Err(format!(
                "{written} is a rotary name (system.units = \"rotary\"), its linear counterpart is {linear}"
            ))
        };
        match self {
            Units::Linear => match QUANTITIES.iter().find(|q| q.1 == Some(written) && q.0 != written) {
                Some(q) => linear_counterpart(q.0),
                None if written == DRIVE_SPEED_RPM => linear_counterpart("system.drive_velocity"),
                None => Ok(written.to_string()),
            },
            Units::Rotary => {
                if let Some(q) = QUANTITIES.iter().find(|q| q.1 == Some(written)) {
                    return Ok(q.0.to_string());
                }
                match QUANTITIES.iter().find(|q| q.0 == written) {
                    Some(q) => Err(rotary_counterpart(q)),
                    None if written == DRIVE_SPEED_RPM => Err(
                        "drive_speed_rpm is read in [system] and by --set only; a parameter path takes \
                         system.drive_speed (rad/s)"
                            .to_string(),
                    ),
                    None => Ok(written.to_string()),
                }
            }
        }
    }

    /// Rename the keys and parameter paths of a problem table written in its
    /// units ([`Units::of_table`]) to the linear ones the problem format reads,
    /// `drive_speed_rpm` to `drive_velocity` in rad/s; refuse a key of the other
    /// units by name, with its counterpart. Returns the table's units.
    pub fn translate(table: &mut toml::Table) -> Result<Units, InputError> {
        let written = table.get("system").and_then(|s| s.get("units"));
        if let Some(value) = written.filter(|v| !matches!(v.as_str(), Some("linear" | "rotary"))) {
            return Err(InputError::new(
                "system.units",
                shown(value),
                "\"linear\" (the default: kg, N/m, N·s/m, m/s, N) or \"rotary\" (kg·m², N·m/rad, N·m·s/rad, rad/s, N·m)",
            ));
        }
        let units = Units::of_table(table);
        units.rename_table(table, Way::ToLinear)?;
        Ok(units)
    }

    /// Rename the keys and parameter paths of a problem table in linear names
    /// to these units' names: [`Units::translate`]'s inverse, for a problem
    /// written back (identify's `identified.toml`). A quantity these units
    /// lack keeps its linear name.
    pub fn name_table(self, table: &mut toml::Table) {
        self.rename_table(table, Way::ToUnits)
            .expect("every linear name has a name in these units or keeps its own");
    }

    /// Rename every key and parameter path of `table` the `way` given.
    fn rename_table(self, table: &mut toml::Table, way: Way) -> Result<(), InputError> {
        for section in SECTIONS {
            if let Some(toml::Value::Table(keys)) = table.get_mut(section) {
                self.translate_keys(keys, section, section, way)?;
            }
        }
        // Parameter paths as dotted keys of a section.
        for (section, sub) in [
            ("sweep", None),
            ("envelope", None),
            ("safe_region", Some("range")),
            ("report", Some("range")),
            ("report", Some("damping_table")),
            ("identify", Some("bounds")),
        ] {
            let (prefix, holder) = match sub {
                None => (section.to_string(), table.get_mut(section)),
                Some(sub) => (
                    format!("{section}.{sub}"),
                    table.get_mut(section).and_then(|s| s.get_mut(sub)),
                ),
            };
            if let Some(toml::Value::Table(paths)) = holder {
                self.translate_paths(paths, &prefix, way)?;
            }
        }
        // Parameter paths as values.
        let design = table.get_mut("design").and_then(|d| d.get_mut("vary"));
        if let Some(toml::Value::Array(entries)) = design {
            for (i, entry) in entries.iter_mut().enumerate() {
                self.translate_value(entry.get_mut("param"), &format!("design.vary[{i}].param"), way)?;
            }
        }
        if let Some(toml::Value::Table(region)) = table.get_mut("safe_region") {
            for key in ["x", "y"] {
                self.translate_value(region.get_mut(key), &format!("safe_region.{key}"), way)?;
            }
        }
        if let Some(toml::Value::Array(figures)) = table.get_mut("figure") {
            for (i, figure) in figures.iter_mut().enumerate() {
                for key in ["x", "y"] {
                    self.translate_value(figure.get_mut(key), &format!("figure[{i}].{key}"), way)?;
                }
                if let Some(toml::Value::Table(fixed)) = figure.get_mut("fixed") {
                    self.translate_paths(fixed, &format!("figure[{i}].fixed"), way)?;
                }
            }
        }
        let fit = table.get_mut("identify").and_then(|i| i.get_mut("fit"));
        if let Some(toml::Value::Array(paths)) = fit {
            for (i, path) in paths.iter_mut().enumerate() {
                self.translate_value(Some(path), &format!("identify.fit[{i}]"), way)?;
            }
        }
        Ok(())
    }

    /// Rename the keys of `[section]` (`keys`), named `prefix.key` in messages.
    fn translate_keys(self, keys: &mut toml::Table, section: &str, prefix: &str, way: Way) -> Result<(), InputError> {
        if way == Way::ToUnits {
            let named = |key: &String| {
                self.path(&format!("{section}.{key}"))
                    .strip_prefix(&format!("{section}."))
                    .map(str::to_string)
            };
            *keys = std::mem::take(keys)
                .into_iter()
                .map(|(k, v)| (named(&k).unwrap_or(k), v))
                .collect();
            return Ok(());
        }
        // rpm in `[system]` only: a parameter path's values are in rad/s.
        let rpm = DRIVE_SPEED_RPM.strip_prefix("system.").filter(|_| prefix == "system");
        if let (Units::Rotary, Some(rpm)) = (self, rpm) {
            if let Some(value) = keys.remove(rpm) {
                if keys.contains_key("drive_speed") {
                    return Err(InputError::new(
                        format!("{prefix}.drive_speed / {prefix}.{rpm}"),
                        "both given",
                        "exactly one of drive_speed (rad/s) or drive_speed_rpm (rpm)",
                    ));
                }
                let number = match value {
                    toml::Value::Float(x) => Some(x),
                    toml::Value::Integer(n) => Some(n as f64),
                    _ => None,
                };
                // Judged as written: its value in rad/s is no number the user gave.
                let rpm_value = number.filter(|x| x.is_finite() && *x > 0.0).ok_or_else(|| {
                    InputError::new(format!("{prefix}.{rpm}"), shown(&value), "a finite number > 0 (rpm)")
                })?;
                keys.insert(
                    "drive_speed".to_string(),
                    toml::Value::Float(rpm_value * RAD_PER_S_PER_RPM),
                );
            }
        }
        // Every key judged before any is renamed, so that a renamed key never
        // replaces one of the other units' written beside it.
        let mut linear_keys = Vec::with_capacity(keys.len());
        for (key, value) in keys.iter() {
            let linear = self.linear_of(&format!("{section}.{key}")).map_err(|why| {
                let absent = match self {
                    Units::Linear => "absent in linear units (the default)",
                    Units::Rotary => "absent in rotary units",
                };
                InputError::new(format!("{prefix}.{key}"), shown(value), format!("{absent}: {why}"))
            })?;
            linear_keys.push(
                linear
                    .strip_prefix(&format!("{section}."))
                    .map_or(key.clone(), str::to_string),
            );
        }
        *keys = linear_keys
            .into_iter()
            .zip(std::mem::take(keys).into_iter().map(|(_, v)| v))
            .collect();
        Ok(())
    }

    /// Rename the parameter paths that are dotted keys of `paths` (`[sweep]`'s
    /// `system.inertia = [...]`), named `prefix.path` in messages.
    /// A path may also be one quoted key (`"system.inertia" = [...]`).
    fn translate_paths(self, paths: &mut toml::Table, prefix: &str, way: Way) -> Result<(), InputError> {
        for section in SECTIONS {
            if let Some(toml::Value::Table(keys)) = paths.get_mut(section) {
                self.translate_keys(keys, section, &format!("{prefix}.{section}"), way)?;
            }
        }
        let mut renamed = Vec::with_capacity(paths.len());
        for key in paths.keys() {
            renamed.push(match key.contains('.') {
                true => self.renamed_path(key, &format!("{prefix}.\"{key}\""), way)?,
                false => key.clone(),
            });
        }
        *paths = renamed
            .into_iter()
            .zip(std::mem::take(paths).into_iter().map(|(_, v)| v))
            .collect();
        Ok(())
    }

    /// Rename a parameter path given as a string value (`param = "system.inertia"`).
    fn translate_value(self, value: Option<&mut toml::Value>, key: &str, way: Way) -> Result<(), InputError> {
        if let Some(toml::Value::String(path)) = value {
            *path = self.renamed_path(path, key, way)?;
        }
        Ok(())
    }

    /// A parameter path renamed the `way` given (`key` holds it, for a refusal).
    fn renamed_path(self, path: &str, key: &str, way: Way) -> Result<String, InputError> {
        match way {
            Way::ToLinear => self.linear_path(path, key),
            Way::ToUnits => Ok(self.path(path).to_string()),
        }
    }

    /// `error` as the file's units name it: every linear path with a rotary
    /// name renamed, every linear unit and phrase in its rotary form.
    pub fn speak(self, error: InputError) -> InputError {
        match self {
            Units::Linear => error,
            Units::Rotary if error.allowed.starts_with(PATH_OF_UNITS) => error,
            Units::Rotary => InputError {
                field: self.speak_text(&error.field),
                value: self.speak_text(&error.value),
                allowed: self.speak_text(&error.allowed),
                ..error
            },
        }
    }

    /// [`Units::speak`] for every bad value of `error`.
    pub fn speak_error(self, error: Error) -> Error {
        match (self, error) {
            (Units::Linear, error) => error,
            (_, Error::Input(e)) => Error::Input(self.speak(e)),
            (
                _,
                Error::SweepPoint {
                    index,
                    parameters,
                    reason,
                },
            ) => Error::SweepPoint {
                index,
                parameters: self.speak_text(&parameters),
                reason: Box::new(self.speak_error(*reason)),
            },
            (
                _,
                Error::SweepPoints {
                    count,
                    checked,
                    total,
                    first,
                },
            ) => Error::SweepPoints {
                count,
                checked,
                total,
                first: first.into_iter().map(|e| self.speak_error(e)).collect(),
            },
            (_, Error::Several(errors)) => Error::Several(errors.into_iter().map(|e| self.speak_error(e)).collect()),
            // A syntax error, or a key refused by its name, names what was written already.
            (_, error) => error,
        }
    }

    /// Whether these units have the quantity at the linear path `linear`
    /// (rotary units have no `friction.mu` or `system.gravity`); any other path is had.
    pub fn has(self, linear: &str) -> bool {
        self == Units::Linear || !QUANTITIES.iter().any(|q| q.0 == linear && q.1.is_none())
    }

    /// `text` with every linear path, unit and phrase named as these units
    /// name it, and a path these units lack left out of a comma-separated list.
    pub fn speak_text(self, text: &str) -> String {
        if self == Units::Linear {
            return text.to_string();
        }
        let mut out = text.to_string();
        for q in QUANTITIES.iter().filter(|q| q.1.is_none()) {
            out = out
                .replace(&format!(", {}", q.0), "")
                .replace(&format!("{}, ", q.0), "");
        }
        for q in &QUANTITIES {
            if let Some(rotary) = q.1.filter(|r| *r != q.0) {
                out = replace_bounded(&out, q.0, rotary, |before, after| {
                    !before.chars().next_back().is_some_and(is_name_char) && !after.is_some_and(is_name_char)
                });
            }
        }
        for (linear, rotary) in UNIT_NAMES {
            out = replace_units(&out, linear, rotary);
        }
        for (linear, rotary) in PHRASES {
            out = out.replace(linear, rotary);
        }
        out
    }
}

/// How a rotary file names a linear key's quantity, for a message.
fn rotary_counterpart(q: &Quantity) -> String {
    match q.1 {
        Some(rotary) => format!("{} is a linear name, its rotary counterpart is {rotary}", q.0),
        None if q.0 == "system.gravity" => format!(
            "{} is a linear key: it only turns friction.mu into a force, and rotary units give the \
             friction torques (friction.kinetic_torque, N·m)",
            q.0
        ),
        None => format!(
            "{} is a linear key: a friction coefficient needs a normal force and a radius to be a torque, \
             give friction.kinetic_torque (N·m) instead",
            q.0
        ),
    }
}

/// A TOML value as a message shows it.
fn shown(value: &toml::Value) -> String {
    match value {
        toml::Value::Float(x) => format_shortest(*x),
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn is_name_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// `text` with each occurrence of `from` for which `keep(text before it,
/// char after it)` holds replaced by `to`.
fn replace_bounded(text: &str, from: &str, to: &str, keep: impl Fn(&str, Option<char>) -> bool) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = 0;
    for (at, _) in text.match_indices(from) {
        let after = text[at + from.len()..].chars().next();
        if at >= rest && keep(&text[..at], after) {
            out.push_str(&text[rest..at]);
            out.push_str(to);
            rest = at + from.len();
        }
    }
    out.push_str(&text[rest..]);
    out
}

/// `text` with the unit `from` replaced by `to` where it stands as a unit:
/// in brackets (`(N)`, `[N]`) or after a number and a space (`1e400 N`),
/// and followed by nothing, a space, a closing bracket or a comma.
fn replace_units(text: &str, from: &str, to: &str) -> String {
    replace_bounded(text, from, to, |before, after| {
        let ends = matches!(after, None | Some(' ' | ')' | ']' | ',' | '\n'));
        let opened = before.ends_with(['(', '[']);
        let after_number = before
            .strip_suffix(' ')
            .and_then(|b| b.chars().next_back())
            .is_some_and(|c| c.is_ascii_digit());
        ends && (opened || after_number)
    })
}
