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
use crate::engine::method::SimulationSpec;
use crate::engine::metrics::Metrics;
use crate::error::{Error, InputError};
use crate::model::design::{Design, DesignSpec, FrictionSpec, SystemSpec};
use crate::problem::fields::Field;
use crate::problem::overrides::{set_path, Override};
use crate::problem::scenario::Scenario;
use crate::problem::tables::dotted_leaves;

/// Most rows a time series (`--series`, `--plot`) may have.
pub const MAX_SERIES_ROWS: f64 = 1e7;

/// A whole problem file as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProblemSpec {
    /// A title for outputs and reports.
    pub title: Option<String>,
    /// `[system]`: mass, spring, damper and drive.
    // Without a description in the schema, as before these docs.
    #[schemars(description = "")]
    #[serde(default)]
    pub system: SystemSpec,
    /// `[friction]`: the friction model and its forces.
    #[schemars(description = "")]
    #[serde(default)]
    pub friction: FrictionSpec,
    /// `[simulation]`: duration, output step, engine and tolerances.
    #[schemars(description = "")]
    #[serde(default)]
    pub simulation: SimulationSpec,
    /// `[sweep]`: parameter paths (TOML dotted keys) mapped to lists or ranges; see [`crate::query::sweep`].
    // The schema's text predates the layers; it changes with the schema's own issue, not here.
    #[schemars(
        description = "`[sweep]`: parameter paths (TOML dotted keys) mapped to lists or ranges; see [`crate::sweep`]."
    )]
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub sweep: Option<toml::Table>,
    /// `[envelope]`: parameters that vary in service; see [`crate::query::envelope`].
    #[schemars(description = "`[envelope]`: parameters that vary in service; see [`crate::envelope`].")]
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub envelope: Option<toml::Table>,
    /// `[design]`: the required margin and what the design advisor may change.
    pub design: Option<AdvisorSpec>,
    /// `[report]`: ranges and tables of the guideline report.
    pub report: Option<ReportSpec>,
    /// `[safe_region]`: axes and ranges of safe-region maps.
    pub safe_region: Option<SafeRegionSpec>,
    /// `[[figure]]`: figures of a sweep.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub figure: Vec<FigureSpec>,
}

/// How the cost of changing a parameter grows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum CostModel {
    /// `cost · |ln(new/old)|`: relative change.
    #[default]
    Log,
    /// `cost · |new − old|`, in the parameter's unit.
    Linear,
}

/// One `[[design.vary]]` entry as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VarySpec {
    /// Parameter path, e.g. `system.damping_ratio`.
    pub param: String,
    /// Lower bound, in the parameter's unit.
    pub min: f64,
    /// Upper bound, in the parameter's unit.
    pub max: f64,
    /// Weight of a change, > 0, default 1.
    pub cost: Option<f64>,
    /// Default `log`.
    pub cost_model: Option<CostModel>,
}

/// The `[design]` section as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AdvisorSpec {
    /// Required velocity margin `M_target` in `[0, 1]`, default 0: the
    /// stick-slip boundary itself (every design strictly above it is free of stick-slip).
    pub margin: Option<f64>,
    /// Largest damping ratio min-damping may propose, > 0, default 1.
    pub max_damping_ratio: Option<f64>,
    /// Most SQP iterations of `design`, default 100.
    pub max_iterations: Option<u32>,
    /// What counts as cured: `no_sticking` (the block never sticks again) or
    /// `steady_sliding` (it never sticks and steady sliding is stable, so any
    /// oscillation decays). Default `steady_sliding` for the models with a
    /// falling friction curve (stribeck, lugre), `no_sticking` for stiction.
    pub criterion: Option<Criterion>,
    /// The parameters `design` may change.
    #[serde(default)]
    pub vary: Vec<VarySpec>,
}

/// What a design must achieve at every point of the envelope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    /// The velocity margin reaches the target: the block never sticks again.
    NoSticking,
    /// As `no_sticking`, and steady sliding is linearly stable (the damping
    /// ratio of its least-damped mode is > 0): a friction-induced oscillation
    /// without sticking decays instead of lasting for ever.
    SteadySliding,
}

impl Criterion {
    /// Its name in problem files and output.
    pub fn name(self) -> &'static str {
        match self {
            Criterion::NoSticking => "no_sticking",
            Criterion::SteadySliding => "steady_sliding",
        }
    }
}

/// The `[report]` section as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReportSpec {
    /// Ranges of the trends, dotted keys: `range.friction.mu = { from, to }`.
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub range: Option<toml::Table>,
    /// Two parameters with lists of values: least damping over both.
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub damping_table: Option<toml::Table>,
    /// Points per trend, 11 to 1001, default 101.
    pub samples: Option<u32>,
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

/// A validated problem: the design, how to simulate it and for how long.
/// Built only by [`ProblemSpec::validate`], so every field is in range.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    title: Option<String>,
    design: Design,
    method: Method,
    duration: f64,
    output_step: f64,
}

impl Problem {
    /// The problem's `title`, if it has one.
    pub fn title(&self) -> Option<&str> {
        self.title.as_deref()
    }
    /// The validated design (SI units).
    pub fn design(&self) -> &Design {
        &self.design
    }
    /// The engine and its tolerances, from `[simulation]` and the friction model.
    pub fn method(&self) -> &Method {
        &self.method
    }
    /// Simulated time (s), finite and > 0: `simulation.duration`, or the
    /// method's default for the design when that is absent.
    pub fn duration(&self) -> f64 {
        self.duration
    }
    /// Time step of the time series (s), finite and > 0: `simulation.output_step`,
    /// default the duration / 2000.
    pub fn output_step(&self) -> f64 {
        self.output_step
    }

    /// The metrics of the problem's design as its file asks: its engine and
    /// tolerances, for its duration (what `stickslip simulate` prints).
    pub fn metrics(&self) -> Result<Metrics, Error> {
        self.method.metrics(&self.design, self.duration)
    }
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
            let Ok(field) = Field::from_path(o.path(), "--set") else {
                continue;
            };
            let held = axes.iter().find(|(_, _, axis)| field.same_quantity(*axis));
            if let Some((section, path, axis)) = held {
                let hint = if *axis == field {
                    format!(
                        "change the {section} entry instead, e.g. --set {section}.{path}=[{}]",
                        o.value()
                    )
                } else {
                    format!(
                        "{path} and {} are one either-or pair; change the {section} entry instead",
                        o.path()
                    )
                };
                return Err(Error::Override {
                    assignment: o.written().to_string(),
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
                assignment: o.written().to_string(),
                message,
            };
            set_path(&mut table, o.path(), o.value().clone()).map_err(fail)?;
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
        let events = 2.0 * Motion::of_stiction_forces(&self.design).stick_count(self.duration) as f64 + 2.0;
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
pub(crate) fn read_capped(path: &Path, limit: u64) -> Result<String, Error> {
    // A missing file, a directory or one without permission is the user's
    // naming of it: bad input, with the path and the system's reason.
    let file = std::fs::File::open(path).map_err(|source| Error::unreadable(path, source))?;
    let mut bytes = Vec::new();
    use std::io::Read;
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|source| Error::unreadable(path, source))?;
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
