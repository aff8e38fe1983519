//! Problem files: TOML text → overrides → typed sections → a
//! validated [`Problem`].
//!
//! Parsing is done twice on purpose: once from the text, so that type errors
//! and unknown keys point at a line and column of the file, and once more
//! after each `--set` override, so that an error names the override at fault.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::engine::exact::Motion;
use crate::engine::method::Method;
use crate::engine::metrics::Metrics;
use crate::error::{Error, InputError};
use crate::model::design::{Design, DesignSpec, FrictionSpec, SystemSpec, EXCLUSIVE_PAIRS};
use crate::problem::fields::Field;
use crate::query::sweep::dotted_leaves;

/// Most rows a time series (`--series`, `--plot`) may have.
pub const MAX_SERIES_ROWS: f64 = 1e7;

/// The `[simulation]` section as written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Simulated time (s), > 0. Default: five steady cycles after the first
    /// break-away, or 200 s after the last break-away without stick-slip.
    pub duration: Option<f64>,
    /// Time step of the time series (s), > 0. Default: duration / 2000.
    pub output_step: Option<f64>,
    /// `exact` (stiction only, the default there) or `numerical` (always for stribeck and lugre).
    pub engine: Option<Engine>,
    /// Relative tolerance of the numerical engine, in (0, 0.01], default 1e-8.
    pub rtol: Option<f64>,
    /// Absolute tolerance of the numerical engine, relative to each state's scale, in (0, 0.01], default 1e-8.
    pub atol: Option<f64>,
}

/// Which engine simulates a design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// The closed-form solution of the stiction model.
    Exact,
    /// Integration with event location (diffsol).
    Numerical,
}

/// A whole problem file as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProblemSpec {
    /// A title for outputs and reports.
    pub title: Option<String>,
    #[serde(default)]
    pub system: SystemSpec,
    #[serde(default)]
    pub friction: FrictionSpec,
    #[serde(default)]
    pub simulation: SimulationSpec,
    /// `[sweep]`: parameter paths (TOML dotted keys) mapped to lists or ranges; see [`crate::query::sweep`].
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub sweep: Option<toml::Table>,
    /// `[envelope]`: parameters that vary in service; see [`crate::query::envelope`].
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub envelope: Option<toml::Table>,
    /// `[design]`: the required margin and what the design advisor may change.
    pub design: Option<crate::query::advisor::AdvisorSpec>,
    /// `[report]`: ranges and tables of the guideline report.
    pub report: Option<crate::query::guideline::ReportSpec>,
    /// `[safe_region]`: axes and ranges of safe-region maps.
    pub safe_region: Option<SafeRegionSpec>,
    /// `[[figure]]`: figures of a sweep.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub figure: Vec<FigureSpec>,
}

/// The `[safe_region]` section as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SafeRegionSpec {
    /// Parameter path of the first axis (`--x` overrides it).
    pub x: Option<String>,
    /// Parameter path of the second axis (`--y` overrides it).
    pub y: Option<String>,
    /// Ranges of the axes as dotted keys: `range.system.drive_velocity = { from = 0.01, to = 1.0 }`.
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub range: Option<toml::Table>,
}

/// One `[[figure]]` of a sweep: a metric over two parameters, the others fixed.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FigureSpec {
    /// Parameter path of the horizontal axis.
    pub x: String,
    /// Parameter path of the vertical axis (the depth axis of the surface).
    pub y: String,
    /// Metric shown, default `sticking_time`.
    pub metric: Option<String>,
    /// Values of other swept parameters (dotted keys), default their first swept value.
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub fixed: Option<toml::Table>,
}

/// A validated problem: the design and how long to simulate it.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub title: Option<String>,
    pub design: Design,
    /// The engine and its tolerances.
    pub method: Method,
    /// Simulated time (s), finite and > 0.
    pub duration: f64,
    /// Time step of the time series (s), finite and > 0.
    pub output_step: f64,
}

/// One `--set path=value` override. The value is read as a TOML value
/// (`0.2`, `"ground"`, `true`); text that is not TOML is taken as a string.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    pub path: String,
    pub value: toml::Value,
    /// The override as the user wrote it, for messages.
    pub written: String,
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
        })
    }
}

/// A TOML value from its text; text that is no TOML value is a string.
pub fn parse_value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("value = {text}"))
        .ok()
        .and_then(|mut table| table.remove("value"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

/// Set `path` (dotted, e.g. `friction.mu`) to `value` in a TOML table, making
/// the tables on the way. Setting one field of an either-or pair removes the other.
pub fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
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
    for (first, second) in EXCLUSIVE_PAIRS {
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

impl ProblemSpec {
    /// Refuse a `--set` of a parameter that one of `sections` (`"sweep"`,
    /// `"envelope"`) varies, or of its either-or partner: for a command that
    /// reads that section the axis replaces the value at every point, so the
    /// override would be silently ignored. (Commands that work on the nominal
    /// design, such as `simulate`, take such a `--set` as it is.)
    pub fn refuse_overrides_of_axes(&self, overrides: &[Override], sections: &[&str]) -> Result<(), Error> {
        let mut axes = Vec::new();
        for (section, table) in [("sweep", &self.sweep), ("envelope", &self.envelope)] {
            if let (true, Some(table)) = (sections.contains(&section), table) {
                let mut leaves = Vec::new();
                dotted_leaves(table, "", &mut leaves);
                for (path, _) in leaves {
                    if let Ok(axis) = Field::from_path(&path, section) {
                        axes.push((section, path, axis));
                    }
                }
            }
        }
        for o in overrides {
            let Ok(field) = Field::from_path(&o.path, "--set") else {
                continue;
            };
            let held = axes
                .iter()
                .find(|(_, _, axis)| *axis == field || Some(*axis) == field.partner());
            if let Some((section, path, axis)) = held {
                let hint = if *axis == field {
                    format!(
                        "change the {section} entry instead, e.g. --set {section}.{path}=[{}]",
                        o.value
                    )
                } else {
                    format!(
                        "{path} and {} are one either-or pair; change the {section} entry instead",
                        o.path
                    )
                };
                return Err(Error::Override {
                    assignment: o.written.clone(),
                    message: format!(
                        "[{section}] {path} varies this parameter at every point, so the value would be ignored; {hint}"
                    ),
                });
            }
        }
        Ok(())
    }
}

fn syntax(origin: &str, error: toml::de::Error) -> Error {
    Error::Syntax {
        origin: origin.to_string(),
        message: error.to_string().trim_end().to_string(),
    }
}

impl ProblemSpec {
    /// Parse problem text and apply the overrides in order. `origin` names the
    /// text in messages (usually the file name).
    pub fn parse(text: &str, origin: &str, overrides: &[Override]) -> Result<Self, Error> {
        let mut spec: ProblemSpec = toml::from_str(text).map_err(|e| syntax(origin, e))?;
        if overrides.is_empty() {
            return Ok(spec);
        }
        let mut table: toml::Table = toml::from_str(text).map_err(|e| syntax(origin, e))?;
        for o in overrides {
            let fail = |message: String| Error::Override {
                assignment: o.written.clone(),
                message,
            };
            set_path(&mut table, &o.path, o.value.clone()).map_err(fail)?;
            spec = ProblemSpec::deserialize(toml::Value::Table(table.clone()))
                .map_err(|e| fail(e.message().trim_end().to_string()))?;
        }
        Ok(spec)
    }

    /// The numeric part of the problem: what sweeps and design queries vary.
    pub fn scenario(&self) -> Scenario {
        Scenario {
            design: DesignSpec {
                system: self.system,
                friction: self.friction,
            },
            simulation: self.simulation,
        }
    }

    /// Check every field and build the [`Problem`].
    pub fn validate(&self) -> Result<Problem, InputError> {
        let (design, method, duration) = self.scenario().resolve()?;
        Ok(Problem {
            title: self.title.clone(),
            design,
            method,
            duration,
            output_step: self.simulation.output_step.unwrap_or(duration / 2000.0),
        })
    }
}

/// The numeric part of a problem — design and simulation settings — as
/// written, cheap to copy: one per sweep point or trial design.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Scenario {
    pub design: DesignSpec,
    pub simulation: SimulationSpec,
}

impl Scenario {
    /// Check the design and the simulation settings; the duration stays
    /// `None` when it is to be the motion's default.
    pub fn validate(&self) -> Result<(Design, Option<f64>), InputError> {
        let design = self.design.validate()?;
        let positive = |value: Option<f64>, field: &str| match value {
            Some(v) if !(v.is_finite() && v > 0.0) => Err(InputError::new(field, v, "a finite number > 0 (s)")),
            _ => Ok(value),
        };
        let duration = positive(self.simulation.duration, "simulation.duration")?;
        positive(self.simulation.output_step, "simulation.output_step")?;
        Ok((design, duration))
    }

    /// The design, its simulation method and duration.
    pub fn resolve(&self) -> Result<(Design, Method, f64), InputError> {
        let (design, duration) = self.validate()?;
        let method = Method::of(&self.simulation, &design)?;
        let duration = duration.unwrap_or_else(|| method.default_duration(&design));
        Ok((design, method, duration))
    }

    /// [`Scenario::resolve`], and the limits of simulating it: derived time
    /// scales that fit a double, and for the numerical engine what its solvers
    /// resolve. `sweep` and `check` run this on every point before any work,
    /// so a point the engine would refuse is refused up front.
    pub fn validate_for_simulation(&self) -> Result<(), InputError> {
        let (design, method, _) = self.resolve()?;
        design.check_time_scales()?;
        if method.engine == Engine::Numerical {
            crate::engine::numerical::check_resolution(&design)?;
        }
        Ok(())
    }

    /// The metrics of this scenario.
    pub fn metrics(&self) -> Result<Metrics, Error> {
        let (design, method, duration) = self.resolve()?;
        method.metrics(&design, duration)
    }
}

impl Problem {
    /// Parse and validate problem text.
    pub fn from_toml_str(text: &str, origin: &str, overrides: &[Override]) -> Result<Self, Error> {
        Ok(ProblemSpec::parse(text, origin, overrides)?.validate()?)
    }

    /// Read, parse and validate a problem file.
    pub fn load(path: &Path, overrides: &[Override]) -> Result<Self, Error> {
        Self::from_toml_str(
            &read_capped(path, MAX_PROBLEM_FILE)?,
            &path.display().to_string(),
            overrides,
        )
    }

    /// Check that a time series of this problem stays within [`MAX_SERIES_ROWS`].
    pub fn check_series_size(&self) -> Result<(), InputError> {
        // Every stick and break-away adds a row beside the grid; the stiction
        // model's count estimates it for every friction model.
        let events = 2.0 * Motion::new(&self.design).stick_count(self.duration) as f64 + 2.0;
        if events > MAX_SERIES_ROWS / 2.0 {
            return Err(InputError::new(
                "simulation.duration",
                crate::numerics::format::format_significant(self.duration, 6),
                format!(
                    "short enough for a series of at most {MAX_SERIES_ROWS} rows (this one has about {} stick-slip events)",
                    crate::numerics::format::format_significant(events, 3)
                ),
            ));
        }
        let rows = self.duration / self.output_step;
        if rows > MAX_SERIES_ROWS / 2.0 {
            return Err(InputError::new(
                "simulation.output_step",
                self.output_step,
                format!(
                    "a step ≥ {} s, so that the series of {} s has at most {} rows",
                    crate::numerics::format::format_significant(2.0 * self.duration / MAX_SERIES_ROWS, 6),
                    crate::numerics::format::format_significant(self.duration, 6),
                    MAX_SERIES_ROWS
                ),
            ));
        }
        Ok(())
    }
}

/// The largest problem file read: far beyond any real one, and a bound on
/// the memory a wrong path such as /dev/zero can take.
pub const MAX_PROBLEM_FILE: u64 = 16 << 20;

/// The UTF-8 text of the file at `path`, which may hold at most `limit` bytes.
pub fn read_capped(path: &Path, limit: u64) -> Result<String, Error> {
    let file = std::fs::File::open(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut bytes = Vec::new();
    use std::io::Read;
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
    if bytes.len() as u64 > limit {
        return Err(InputError::new(
            path.display().to_string(),
            format!("more than {} bytes", limit),
            format!("a file of at most {} bytes ({} MiB)", limit, limit >> 20),
        )
        .into());
    }
    String::from_utf8(bytes).map_err(|e| Error::Syntax {
        origin: path.display().to_string(),
        message: format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ),
    })
}
