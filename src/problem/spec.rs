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
use crate::engine::method::{Engine, SimulationSpec};
use crate::engine::metrics::Metrics;
use crate::engine::metrics::{DRIVE_METRICS, METRIC_NAMES};
use crate::error::{Error, InputError};
use crate::model::design::EXCLUSIVE_PAIRS;
use crate::model::design::{Design, DesignSpec, FrictionSpec, SystemSpec};
use crate::model::drive::DriveSpec;
use crate::model::friction::FrictionModel;
use crate::model::units::Units;
use crate::problem::fields::{Field, FIELDS};
use crate::problem::overrides::{set_path, set_path_in, Override};
use crate::problem::scenario::Scenario;
use crate::problem::tables::dotted_leaves;

/// Most rows a time series (`--series`, `--plot`) may have.
pub const MAX_SERIES_ROWS: f64 = 1e7;

/// A whole problem file as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    description = "A stickslip problem file (TOML). The schema checks the sections and keys, the type and \
                   range of each value, the either-or pairs and the keys of each friction model; \
                   `stickslip check` also checks what it cannot say: that every number is finite, the \
                   rules between fields named in their descriptions, and that the design's derived \
                   scales fit a double.",
    transform = problem_schema
)]
pub struct ProblemSpec {
    /// A title for outputs and reports.
    pub title: Option<String>,
    /// `[system]`: mass, spring, damper and drive.
    #[serde(default, skip_serializing_if = "is_default")]
    pub system: SystemSpec,
    /// `[friction]`: the friction model and its forces.
    #[serde(default, skip_serializing_if = "is_default")]
    pub friction: FrictionSpec,
    /// `[drive]`: what drives the spring, an ideal velocity source (the default) or a motor under PI speed control.
    #[serde(default, skip_serializing_if = "is_default")]
    pub drive: DriveSpec,
    /// `[simulation]`: duration, output step, engine and tolerances.
    #[serde(default, skip_serializing_if = "is_default")]
    pub simulation: SimulationSpec,
    /// `[sweep]`: parameter paths (TOML dotted keys) mapped to lists or ranges; see [`crate::query::sweep`].
    #[schemars(
        schema_with = "sweep_schema",
        description = "`[sweep]`: the parameters of a grid of designs, as dotted keys (`friction.mu = [0.1, 0.2]`), \
             each a non-empty list of distinct values or a range of distinct steps. The grid is every combination of them; at each \
             point a value replaces the fixed one of its parameter and of its either-or partner. Every \
             point must be a valid design (a rule the schema does not check)."
    )]
    pub sweep: Option<toml::Table>,
    /// `[envelope]`: parameters that vary in service; see [`crate::query::envelope`].
    #[schemars(
        schema_with = "envelope_schema",
        description = "`[envelope]`: the design parameters that vary in service, as dotted keys \
             (`system.drive_velocity = { from = 0.0005, to = 0.01 }`), each a non-empty list of values \
             or an interval. Advice must hold over all of it; every point must be a valid design \
             (a rule the schema does not check)."
    )]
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
    /// `[compare]`: the parameters of the other friction models, read by
    /// `stickslip compare` only (every other command checks its values and
    /// otherwise ignores it).
    pub compare: Option<CompareSpec>,
    /// `[measurement]`: a measured record (or its summary, or a friction curve)
    /// that `stickslip identify` fits the model to; every other command ignores it.
    pub measurement: Option<MeasurementSpec>,
    /// `[identify]`: what `stickslip identify` fits, within which bounds and window.
    pub identify: Option<IdentifySpec>,
    /// `[uncertainty]`: distributions of parameters; see [`crate::query::risk::uncertainty`].
    #[schemars(
        schema_with = "uncertainty_schema",
        description = "`[uncertainty]`: a probability distribution for design parameters, as dotted keys \
             (`friction.mu = { normal = { mean = 0.08, sd = 0.01 } }`), read by `stickslip risk`; \
             `samples` and `seed` choose the draws. A parameter here is neither in `[envelope]` nor given twice \
             (with its either-or partner); every draw must be a valid design (a rule the schema does not check)."
    )]
    pub uncertainty: Option<toml::Table>,
    /// `[risk]`: how `stickslip risk` estimates the probability.
    pub risk: Option<RiskSpec>,
}

/// How `stickslip risk` estimates the probability (`risk.method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum RiskMethod {
    /// The boundary where it applies (the stiction model's margin), direct draws elsewhere.
    Auto,
    /// The fraction of failing draws.
    Draws,
    /// Line sampling over the stick-slip boundary (the stiction model's margin only).
    Boundary,
}

/// The `[risk]` section as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RiskSpec {
    /// Largest half-width of the 95 % interval relative to the estimate, in (0, 1], default 0.1.
    #[schemars(range(max = 1), extend("exclusiveMinimum" = 0))]
    pub tolerance: Option<f64>,
    /// Most draws (or boundary lines), ≥ 100; default 10^7 draws or 10^5 lines for the exact engine, 10^4 draws for a simulated design.
    #[schemars(range(min = 100))]
    pub max_samples: Option<u64>,
    /// `"auto"` (default), `"draws"` or `"boundary"`.
    pub method: Option<RiskMethod>,
    /// Rows of the Sobol design, ≥ 64; default 2^14 for the exact engine, 256 for a simulated design.
    #[schemars(range(min = 64))]
    pub sensitivity_samples: Option<u64>,
}

/// Whether `value` is its type's default: a section (or list) that reads back
/// as its default when absent is not written (an empty `[simulation]` or a
/// `vary = []` would refuse a `[simulation]` or `[[design.vary]]` appended
/// to the text).
fn is_default<T: Default + PartialEq>(value: &T) -> bool {
    *value == T::default()
}

/// The `[measurement]` section as written: one of three kinds of measurement.
///
/// - A **time record**: `file` with a `time` column and at least one of
///   `spring_force`, `position` with `drive_position`, or `position` alone (then
///   the record starts with the spring relaxed and the drive starting at t = 0).
///   Its drive may be a measured input: `drive_velocity`, or `drive_position`
///   with `drive = "input"`.
/// - A **friction curve**: `file` with `velocity` and `friction_force` columns
///   (no `time`): the steady friction force at constant velocities.
/// - A **friction record**: `file` with `time`, `friction_force` and the sliding
///   body's `position` or `velocity` (optionally `normal_force`): the friction
///   model run along the measured motion.
/// - A **summary** of the cycle: `period` and `sticking_time` (and optionally
///   `peak_velocity`), no file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(transform = measurement_schema)]
pub struct MeasurementSpec {
    /// CSV file with a header row, relative to the problem file.
    pub file: Option<String>,
    /// Column of the time (s), strictly increasing.
    pub time: Option<String>,
    /// Column of the block's position `x` (m).
    pub position: Option<String>,
    /// Column of the force in the spring `k (y − x)` (N).
    pub spring_force: Option<String>,
    /// Column of the driver's position `y` (m).
    pub drive_position: Option<String>,
    /// Column of the driver's velocity `ẏ` (m/s): the measured drive, which then
    /// drives the model instead of `system.drive_velocity` (interpolated linearly in
    /// the velocity between samples).
    pub drive_velocity: Option<String>,
    /// What `drive_position` is: `"signal"` (default), fitted as `c + u t` like the
    /// other signals, or `"input"`, the measured drive that moves the model
    /// (interpolated linearly in the position between samples).
    pub drive: Option<DriveRole>,
    /// Column of the sliding velocity (m/s), for a friction curve or record.
    pub velocity: Option<String>,
    /// Column of the friction force (N), with the velocity's sign: a friction
    /// curve's steady force at that velocity, or a friction record's force.
    pub friction_force: Option<String>,
    /// Column of measured break-away forces (N), for a friction curve (optional).
    pub breakaway_force: Option<String>,
    /// Measured period of the stick-slip cycle (s), > 0, for a summary.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub period: Option<f64>,
    /// Measured sticking time per cycle (s), > 0, for a summary.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub sticking_time: Option<f64>,
    /// Measured peak sliding velocity (m/s), > 0, for a summary (optional).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub peak_velocity: Option<f64>,
    /// How the file separates its cells; detected from its header line when
    /// absent ([`Delimiter::detect`]).
    pub delimiter: Option<Delimiter>,
    /// Column of the normal force `N(t)` (N) of a friction record (optional): the
    /// friction law's forces, given at the file's load `m g`, scale with `N(t)/(m g)`.
    pub normal_force: Option<String>,
    /// Factors the columns are multiplied by after reading, by column key
    /// (`scale.friction_force = 1e-6` for µN, `scale.position = 1e-3` for mm, a
    /// negative factor for the opposite sign); each finite and ≠ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(schema_with = "scale_schema")]
    pub scale: Option<std::collections::BTreeMap<String, f64>>,
    /// Samples of the least-squares line whose slope is a friction record's velocity
    /// from its position: odd, ≥ 3, default 3 (central differences); more smooth.
    #[schemars(range(min = 3, max = 10001))]
    pub velocity_window: Option<u32>,
    /// A friction record's samples with `|v|` at most this (m/s) count as stuck,
    /// > 0; default a tenth of the record's 99th-percentile speed.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub stuck_velocity: Option<f64>,
}

fn scale_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "type": "object",
        "description": "Factors the columns are multiplied by after reading, by column key (`friction_force = 1e-6` \
                        for µN), each finite and ≠ 0.",
        "additionalProperties": { "type": "number" }
    })
}

/// What a record's measured drive position is to the fit (`measurement.drive`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum DriveRole {
    /// A fitted signal, `c + u t` (with a motor, `c + u t` plus its lead).
    #[default]
    Signal,
    /// The input that drives the model, in place of `u t`.
    Input,
}

/// How a measurement file separates its cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Delimiter {
    /// `,` (CSV).
    Comma,
    /// A tab (TSV, as instruments and spreadsheets export).
    Tab,
    /// `;` (CSV where the comma is the decimal mark).
    Semicolon,
}

impl Delimiter {
    /// Its name in `[measurement]` and in messages.
    pub fn name(self) -> &'static str {
        match self {
            Delimiter::Comma => "comma",
            Delimiter::Tab => "tab",
            Delimiter::Semicolon => "semicolon",
        }
    }

    /// Its name in a sentence, plural (`tabs`).
    pub fn plural(self) -> &'static str {
        match self {
            Delimiter::Comma => "commas",
            Delimiter::Tab => "tabs",
            Delimiter::Semicolon => "semicolons",
        }
    }

    pub(crate) fn byte(self) -> u8 {
        match self {
            Delimiter::Comma => b',',
            Delimiter::Tab => b'\t',
            Delimiter::Semicolon => b';',
        }
    }

    /// The delimiter of a file whose header line is `header`: a tab if it has
    /// one (a tab-separated header's names may hold commas), else a semicolon
    /// if it has one and no comma, else a comma.
    pub fn detect(header: &str) -> Delimiter {
        if header.contains('\t') {
            Delimiter::Tab
        } else if header.contains(';') && !header.contains(',') {
            Delimiter::Semicolon
        } else {
            Delimiter::Comma
        }
    }
}

/// The schema of `[measurement]`: its columns' rotary names beside the linear
/// ones (which units a key belongs to is `system.units`'s, checked by the reader).
fn measurement_schema(schema: &mut schemars::Schema) {
    crate::model::design::rotary_properties(schema, "measurement");
}

/// The `[identify]` section as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct IdentifySpec {
    /// The parameters to fit, as problem-file paths (numeric fields of `[system]` or
    /// `[friction]`); default `["friction.static_force", "friction.kinetic_force",
    /// "system.damping"]`. Their values in the file are the starting values.
    pub fit: Option<Vec<String>>,
    /// Bounds of fitted parameters, dotted keys: `bounds.friction.static_force = { from, to }`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(schema_with = "bounds_schema")]
    pub bounds: Option<toml::Table>,
    /// The part of the record to use (s of the record's time): `{ from, to }`.
    pub window: Option<Window>,
    /// Most iterations of the fit, ≥ 1, default 100.
    #[schemars(range(min = 1, max = u32::MAX))]
    pub max_iterations: Option<u32>,
    /// Friction models to fit each and compare (a friction record or curve):
    /// residual, R², AIC, BIC and a recommendation.
    pub models: Option<Vec<crate::model::friction::FrictionModel>>,
}

/// A time interval `{ from, to }` of a record (s), `from < to`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// Start (s).
    pub from: f64,
    /// End (s), > `from`.
    pub to: f64,
}

/// The `[compare]` section as written: for each friction model other than the
/// file's own, the keys of its friction law, so that `stickslip compare` can
/// run the design under that model. `F_c`, `F_s` and the system are shared and
/// stay in `[system]`/`[friction]`; the stiction model has no keys of its own,
/// so there is no `[compare.stiction]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CompareSpec {
    /// `[compare.stribeck]`: the Stribeck law's keys, for a file whose model is not `stribeck`.
    pub stribeck: Option<CompareStribeck>,
    /// `[compare.lugre]`: the LuGre law's keys, for a file whose model is not `lugre`.
    pub lugre: Option<CompareLugre>,
}

/// `[compare.stribeck]`: the keys of the Stribeck law, as in `[friction]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CompareStribeck {
    /// Stribeck velocity `v_s` (m/s), > 0; needed unless the file's model is
    /// `lugre`, whose `friction.stribeck_velocity` is taken otherwise.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub stribeck_velocity: Option<f64>,
    /// Stribeck exponent `δ` (–), > 0, default 2.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub stribeck_exponent: Option<f64>,
    /// Viscous friction `σ_v` (N·s/m), ≥ 0; default the file's own viscous
    /// friction term (LuGre's `friction.sigma2`, 0 from stiction).
    #[schemars(range(min = 0))]
    pub viscous: Option<f64>,
}

/// `[compare.lugre]`: the keys of the LuGre law, as in `[friction]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CompareLugre {
    /// Bristle stiffness `σ0` (N/m), > 0 (and at most 1e9 times the spring's stiffness); needed.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub sigma0: Option<f64>,
    /// Bristle damping `σ1` (N·s/m), ≥ 0; needed.
    #[schemars(range(min = 0))]
    pub sigma1: Option<f64>,
    /// Viscous friction `σ2` (N·s/m), ≥ 0; default the file's own viscous
    /// friction term (Stribeck's `friction.viscous`, 0 from stiction).
    #[schemars(range(min = 0))]
    pub sigma2: Option<f64>,
    /// Stribeck velocity `v_s` (m/s), > 0; needed unless the file's model is
    /// `stribeck`, whose `friction.stribeck_velocity` is taken otherwise.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub stribeck_velocity: Option<f64>,
    /// Below this `|v|` (m/s) a LuGre block counts as stuck, > 0, default 1e-4 (at most u/10).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub stuck_velocity: Option<f64>,
}

/// What a key of `[compare.MODEL]` may hold: `true` for > 0, `false` for ≥ 0, and its unit.
type KeyRule = (&'static str, Option<f64>, bool, &'static str);

impl CompareSpec {
    /// The keys written in `[compare.<model>]`, with their rule; none for stiction.
    pub(crate) fn keys(&self, model: FrictionModel) -> Vec<KeyRule> {
        match model {
            FrictionModel::Stiction => Vec::new(),
            FrictionModel::Stribeck => {
                let s = self.stribeck.unwrap_or_default();
                vec![
                    ("stribeck_velocity", s.stribeck_velocity, true, "m/s"),
                    ("stribeck_exponent", s.stribeck_exponent, true, "dimensionless"),
                    ("viscous", s.viscous, false, "N·s/m"),
                ]
            }
            FrictionModel::Lugre => {
                let l = self.lugre.unwrap_or_default();
                vec![
                    ("sigma0", l.sigma0, true, "N/m"),
                    ("sigma1", l.sigma1, false, "N·s/m"),
                    ("sigma2", l.sigma2, false, "N·s/m"),
                    ("stribeck_velocity", l.stribeck_velocity, true, "m/s"),
                    ("stuck_velocity", l.stuck_velocity, true, "m/s"),
                ]
            }
        }
    }

    /// Every bad value of the section for a file of model `own`: a key in the
    /// own model's section (`[friction]` holds those), or a value out of the
    /// range `[friction]` allows for it. Errors name `compare.<model>.<key>`.
    pub fn problems(&self, own: FrictionModel) -> Vec<InputError> {
        let mut errors = Vec::new();
        for model in [FrictionModel::Stribeck, FrictionModel::Lugre] {
            for (key, value, strict, unit) in self.keys(model) {
                let Some(v) = value else { continue };
                let field = format!("compare.{}.{key}", model.name());
                let shown = crate::numerics::format::format_shortest(v);
                if model == own {
                    errors.push(InputError::new(
                        field,
                        shown,
                        format!(
                            "absent with model = \"{}\": [friction] holds the file's own model's keys (friction.{key})",
                            own.name()
                        ),
                    ));
                } else if !(v.is_finite() && if strict { v > 0.0 } else { v >= 0.0 }) {
                    let sign = if strict { ">" } else { "≥" };
                    errors.push(InputError::new(
                        field,
                        shown,
                        format!("a finite number {sign} 0 ({unit})"),
                    ));
                }
            }
        }
        errors
    }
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
    /// Parameter path, e.g. `system.damping_ratio`: a design parameter
    /// (not `system.gravity` or `simulation.duration`), neither it nor its
    /// either-or partner in `[envelope]` or an earlier entry.
    #[schemars(schema_with = "vary_parameter")]
    pub param: String,
    /// Lower bound, in the parameter's unit: a valid value of the parameter,
    /// > 0 with `cost_model = "log"`.
    pub min: f64,
    /// Upper bound, in the parameter's unit: a valid value of the parameter, > `min`.
    pub max: f64,
    /// Weight of a change, > 0, default 1.
    #[schemars(extend("exclusiveMinimum" = 0))]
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
    #[schemars(range(min = 0, max = 1))]
    pub margin: Option<f64>,
    /// Largest damping ratio min-damping may propose, > 0, default 1.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub max_damping_ratio: Option<f64>,
    /// Most SQP iterations of `design`, ≥ 1, default 100.
    #[schemars(range(min = 1, max = u32::MAX))]
    pub max_iterations: Option<u32>,
    /// What counts as cured: `no_sticking` (the block never sticks again) or
    /// `steady_sliding` (it never sticks and steady sliding is stable, so any
    /// oscillation decays). Default `steady_sliding` for the models with a
    /// falling friction curve (stribeck, lugre), `no_sticking` for stiction.
    pub criterion: Option<Criterion>,
    /// Longest tolerable steady sticking time (s), ≥ 0, stiction model only:
    /// a point of the envelope meets the requirement when it has no
    /// stick-slip there or its sticking time is at most this. Replaces the
    /// margin requirement (`margin` must then be 0 or absent).
    #[schemars(range(min = 0))]
    pub max_sticking_time: Option<f64>,
    /// What `design` minimises: `"cost"` (default; the cheapest change that
    /// meets the requirement) or `"sticking_time"` (the worst-case sticking
    /// time over the envelope, within the bounds and `budget`; stiction model only).
    #[schemars(extend("enum" = ["cost", "sticking_time"]))]
    pub objective: Option<String>,
    /// The largest probability of missing the requirement that `min-damping` and `design`
    /// accept, in (0, 1), over the `[uncertainty]` distributions: the answer's 95 % interval,
    /// estimated again on independent draws, must lie below it.
    #[schemars(extend("exclusiveMinimum" = 0, "exclusiveMaximum" = 1))]
    pub max_probability: Option<f64>,
    /// Largest cost allowed for a change of `design`, ≥ 0; no limit when absent.
    #[schemars(range(min = 0))]
    pub budget: Option<f64>,
    /// The parameters `design` may change.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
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
    /// Ranges of the trends, dotted keys: `range.friction.mu = { from, to }`
    /// with `from < to`, for the trend parameters `system.damping_ratio`,
    /// `friction.static_ratio`, `system.drive_velocity` and `friction.mu`.
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub range: Option<toml::Table>,
    /// Two parameters (dotted keys, not one either-or pair) with lists of
    /// values: the least damping at each pair of values.
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub damping_table: Option<toml::Table>,
    /// Points per trend, 11 to 1001, default 101.
    #[schemars(range(min = 11, max = 1001))]
    pub samples: Option<u32>,
}

/// The `[safe_region]` section as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SafeRegionSpec {
    /// Parameter path of the first axis (`--x` overrides it): a design parameter.
    // Optional: a `schema_with` field is otherwise required.
    #[serde(default)]
    #[schemars(schema_with = "design_parameter")]
    pub x: Option<String>,
    /// Parameter path of the second axis (`--y` overrides it): a design parameter other than `x`.
    // Optional: a `schema_with` field is otherwise required.
    #[serde(default)]
    #[schemars(schema_with = "design_parameter")]
    pub y: Option<String>,
    /// Ranges of the axes as dotted keys: `range.system.drive_velocity = { from = 0.01, to = 1.0 }`,
    /// `from < to`.
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub range: Option<toml::Table>,
}

/// One `[[figure]]` of a sweep: a metric over two parameters, the others fixed.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FigureSpec {
    /// Parameter path of the horizontal axis: a parameter swept over at least two values.
    #[schemars(schema_with = "any_parameter")]
    pub x: String,
    /// Parameter path of the vertical axis (the depth axis of the surface),
    /// another parameter swept over at least two values.
    #[schemars(schema_with = "any_parameter")]
    pub y: String,
    /// Metric shown, default `sticking_time`.
    // Optional: a `schema_with` field is otherwise required.
    #[serde(default)]
    #[schemars(schema_with = "metric_name")]
    pub metric: Option<String>,
    /// Values of other swept parameters (dotted keys), default their first
    /// swept value; not the figure's axes or their either-or partners.
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub fixed: Option<toml::Table>,
}

/// The JSON Schema of a problem file (draft 2020-12), as `stickslip schema`
/// prints it.
pub fn json_schema() -> serde_json::Value {
    let mut schema = schemars::generate::SchemaSettings::draft2020_12()
        .into_generator()
        .into_root_schema_for::<ProblemSpec>()
        .to_value();
    without_null(&mut schema);
    schema
}

/// Drop what TOML cannot write or an editor needs not know: the `null` that
/// an absent optional key allows in JSON (and a default of `null`), and
/// number formats (`double`).
fn without_null(schema: &mut serde_json::Value) {
    use serde_json::Value;
    let Value::Object(map) = schema else {
        if let Value::Array(items) = schema {
            items.iter_mut().for_each(without_null);
        }
        return;
    };
    if let Some(Value::Array(types)) = map.get("type") {
        let kept: Vec<Value> = types.iter().filter(|t| *t != "null").cloned().collect();
        if let [only] = kept.as_slice() {
            map.insert("type".into(), only.clone());
        }
    }
    if let Some(Value::Array(alternatives)) = map.get("anyOf") {
        let kept: Vec<Value> = alternatives
            .iter()
            .filter(|a| a.get("type").is_none_or(|t| t != "null"))
            .cloned()
            .collect();
        if let [Value::Object(only)] = kept.as_slice() {
            let only = only.clone();
            map.remove("anyOf");
            map.extend(only);
        }
    }
    if map.get("format").is_some_and(Value::is_string) {
        map.remove("format");
    }
    if map.get("default").is_some_and(Value::is_null) {
        map.remove("default");
    }
    for (key, value) in map.iter_mut() {
        match (key.as_str(), value) {
            // Keys of a map of names: each value is a schema.
            ("properties" | "$defs", Value::Object(named)) => named.values_mut().for_each(without_null),
            (_, value) => without_null(value),
        }
    }
}

/// `[system]` and `[friction]` are required (`mass`, `stiffness`, a
/// friction force), the exact engine only with the stiction model; the
/// sections' defaults are no values a file could write.
fn problem_schema(schema: &mut schemars::Schema) {
    schema.insert("required".into(), serde_json::json!(["system", "friction"]));
    let exact = Engine::Exact;
    schema.insert(
        "allOf".into(),
        serde_json::json!([{
            "description": "The exact engine solves the stiction model on the ideal drive only.",
            "if": {
                "properties": { "simulation": { "properties": { "engine": { "const": exact } }, "required": ["engine"] } },
                "required": ["simulation"]
            },
            "then": {
                "properties": {
                    "friction": { "properties": { "model": { "const": FrictionModel::Stiction } } },
                    "drive": { "properties": { "model": { "const": crate::model::drive::DriveModel::Ideal } } }
                }
            }
        }]),
    );
    if let Some(serde_json::Value::Object(properties)) = schema.get_mut("properties") {
        for section in ["system", "friction", "drive", "simulation"] {
            if let Some(serde_json::Value::Object(property)) = properties.get_mut(section) {
                property.remove("default");
            }
        }
    }
}

/// A parameter path among `fields`, for a key such as `figure.x`.
/// A path in either units' name: which units a file is in is its `system.units`'s, checked by the reader.
fn parameter_among(fields: impl Iterator<Item = Field>) -> schemars::Schema {
    let mut paths: Vec<&str> = Vec::new();
    for field in fields {
        paths.push(field.path());
        let rotary = Units::Rotary.path(field.path());
        if rotary != field.path() {
            paths.push(rotary);
        }
    }
    schemars::json_schema!({ "type": "string", "enum": paths })
}

fn any_parameter(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    parameter_among(FIELDS.iter().map(|f| f.0))
}

fn design_parameter(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    parameter_among(FIELDS.iter().map(|f| f.0).filter(|&f| f != Field::Duration))
}

fn vary_parameter(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    parameter_among(
        FIELDS
            .iter()
            .map(|f| f.0)
            .filter(|&f| f != Field::Duration && f != Field::Gravity),
    )
}

/// A figure's metric: one of the nine, or a motor drive's (which only a sweep
/// of a motor drive has; the reader says so for another).
fn metric_name(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    let names: Vec<&str> = METRIC_NAMES.into_iter().chain(DRIVE_METRICS.map(|m| m.0)).collect();
    schemars::json_schema!({ "type": "string", "enum": names })
}

/// `[sweep]`: each parameter a list of values or `{ from, to, steps, scale }`.
fn sweep_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    let range = serde_json::json!({
        "description": "`{ from, to, steps }`: `steps` values from `from` to `to`, evenly spaced, \
                        or logarithmically with `scale = \"log\"` (then `from` and `to` > 0).",
        "type": "object",
        "properties": {
            "from": { "type": "number" },
            "to": { "type": "number" },
            "steps": { "description": "A whole number from 1 to 10^7.", "type": "number", "minimum": 1, "maximum": 1e7, "multipleOf": 1 },
            "scale": { "description": "Default `linear`.", "enum": ["linear", "log"] }
        },
        "required": ["from", "to", "steps"],
        "additionalProperties": false,
        "if": { "properties": { "scale": { "const": "log" } }, "required": ["scale"] },
        "then": { "properties": { "from": { "exclusiveMinimum": 0 }, "to": { "exclusiveMinimum": 0 } } }
    });
    let mut schema = dotted_schema(FIELDS.iter().map(|f| f.0), range);
    schema.insert("minProperties".into(), 1.into());
    schema
}

/// `[envelope]`: each design parameter a list of values or `{ from, to }`.
fn envelope_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    let interval = serde_json::json!({
        "description": "`{ from, to }`, every value between them (`from` ≤ `to`, a rule the schema does not check).",
        "type": "object",
        "properties": { "from": { "type": "number" }, "to": { "type": "number" } },
        "required": ["from", "to"],
        "additionalProperties": false
    });
    dotted_schema(FIELDS.iter().map(|f| f.0).filter(|&f| f != Field::Duration), interval)
}

/// `[identify] bounds`: fitted parameters' paths as dotted keys, each `{ from, to }`.
fn bounds_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "description": "Bounds of fitted parameters as dotted keys (`bounds.friction.static_force = { from = 1, to = 20 }`), \
                        each `{ from, to }` with `from < to` in the parameter's unit; the path must be one of `fit`.",
        "type": "object"
    })
}

/// A table of dotted parameter paths (`system.mass`) among `fields`, each a
/// non-empty list of numbers or a table of the form `range`; at most one
/// field of each either-or pair.
fn dotted_schema(fields: impl Iterator<Item = Field>, range: serde_json::Value) -> schemars::Schema {
    let list = serde_json::json!({
        "description": "A non-empty list of values, in the parameter's unit.",
        "type": "array",
        "minItems": 1,
        "items": { "type": "number" }
    });
    // An empty table at a parameter's path holds no axis: the tool ignores it.
    let empty = serde_json::json!({ "type": "object", "maxProperties": 0 });
    dotted_schema_of(fields, serde_json::json!({ "anyOf": [list, range, empty] }))
}

/// `[uncertainty]`: each design parameter a distribution, and the draws' `samples` and `seed`.
fn uncertainty_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    let number = serde_json::json!({ "type": "number" });
    let positive = serde_json::json!({ "type": "number", "exclusiveMinimum": 0 });
    let table = |properties: serde_json::Value, required: &[&str]| serde_json::json!({ "type": "object", "properties": properties, "required": required, "additionalProperties": false });
    let interval = table(serde_json::json!({ "from": number, "to": number }), &["from", "to"]);
    let lognormal = serde_json::json!({
        "description": "By `median` (> 0) and `sigma`, the sd of the log, or by the distribution's own `mean` and `sd` (both > 0).",
        "type": "object",
        "properties": { "median": positive, "sigma": positive, "mean": positive, "sd": positive },
        "additionalProperties": false,
        "oneOf": [{ "required": ["median", "sigma"] }, { "required": ["mean", "sd"] }]
    });
    let distribution = serde_json::json!({
        "description": "Exactly one law, optionally `truncated = { from, to }` (renormalised to the part between).",
        "type": "object",
        "properties": {
            "normal": table(serde_json::json!({ "mean": number, "sd": positive }), &["mean", "sd"]),
            "lognormal": lognormal,
            "uniform": interval,
            "truncated": interval
        },
        "additionalProperties": false,
        "oneOf": [{ "required": ["normal"] }, { "required": ["lognormal"] }, { "required": ["uniform"] }]
    });
    let mut schema = dotted_schema_of(
        FIELDS.iter().map(|f| f.0).filter(|&f| f != Field::Duration),
        distribution,
    );
    schema.insert("minProperties".into(), 1.into());
    if let Some(serde_json::Value::Object(properties)) = schema.get_mut("properties") {
        properties.insert(
            "samples".into(),
            serde_json::json!({ "description": "Default `halton` (scrambled).", "enum": ["halton", "random"] }),
        );
        properties.insert(
            "seed".into(),
            serde_json::json!({ "description": "Default 1.", "type": "integer", "minimum": 0 }),
        );
    }
    schema
}

/// A table of dotted parameter paths (`system.mass`) among `fields`, each of the form `leaf`;
/// at most one field of each either-or pair.
fn dotted_schema_of(fields: impl Iterator<Item = Field>, leaf: serde_json::Value) -> schemars::Schema {
    let mut sections = serde_json::Map::new();
    for field in fields {
        let (section, key) = field.path().split_once('.').expect("a parameter path is section.key");
        let table = sections.entry(section).or_insert_with(|| {
            let pairs: Vec<serde_json::Value> = EXCLUSIVE_PAIRS
                .iter()
                .filter_map(|&(a, b)| {
                    let (a, b) = (
                        a.strip_prefix(section)?.strip_prefix('.')?,
                        b.strip_prefix(section)?.strip_prefix('.')?,
                    );
                    Some(serde_json::json!({ "not": { "required": [a, b] } }))
                })
                .collect();
            let mut table = serde_json::json!({ "type": "object", "properties": {}, "additionalProperties": false });
            if !pairs.is_empty() {
                table["description"] = "At most one field of each either-or pair.".into();
                table["allOf"] = pairs.into();
            }
            table
        });
        table["properties"][key] = leaf.clone();
        // Its rotary name too ([`parameter_among`]).
        if let Some(rotary) = Units::Rotary
            .path(field.path())
            .strip_prefix(section)
            .and_then(|k| k.strip_prefix('.'))
        {
            table["properties"][rotary] = leaf.clone();
        }
    }
    schemars::json_schema!({ "type": "object", "properties": sections, "additionalProperties": false })
}

/// A validated problem: the design, how to simulate it and for how long.
/// Built only by [`ProblemSpec::validate`], so every field is in range.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    title: Option<String>,
    design: Design,
    method: Method,
    duration: f64,
    /// Whether `simulation.duration` was given (else `duration` is the default).
    duration_given: bool,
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
        self.named(self.method.metrics(&self.design, self.duration))
    }

    /// The time series of the problem's design every `output_step`, with
    /// every event instant (what `stickslip simulate --series` writes).
    pub fn sample(&self) -> Result<Vec<crate::engine::trajectory::State>, Error> {
        self.named(self.method.sample(&self.design, self.duration, self.output_step))
    }

    /// `result` with a refusal of the default duration named as the default.
    fn named<T>(&self, result: Result<T, Error>) -> Result<T, Error> {
        match self.duration_given {
            true => result,
            false => result.map_err(crate::engine::method::default_duration_named),
        }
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
        for (section, table) in [
            ("sweep", &self.sweep),
            ("envelope", &self.envelope),
            ("uncertainty", &self.uncertainty),
        ] {
            if let (true, Some(table)) = (sections.contains(&section), table) {
                let mut leaves = Vec::new();
                dotted_leaves(table, "", &mut leaves);
                for (path, _) in leaves {
                    // A distribution's path is its parameter's and the law's keys (`friction.mu.normal.mean`).
                    let path = match path.splitn(3, '.').collect::<Vec<_>>()[..] {
                        [a, b, _] if section == "uncertainty" => format!("{a}.{b}"),
                        _ => path,
                    };
                    if axes.iter().any(|(s, p, _)| *s == section && *p == path) {
                        continue;
                    }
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
                let hint = if *section == "uncertainty" {
                    format!(
                        "change its distribution instead, e.g. --set uncertainty.{path}.normal.mean={}",
                        o.value()
                    )
                } else if *axis == field {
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
                    assignment: o.shown().to_string(),
                    message: format!(
                        "[{section}] {path} {} this parameter at every point, so the value would be ignored; {hint}",
                        if *section == "uncertainty" { "draws" } else { "varies" }
                    ),
                });
            }
        }
        Ok(())
    }
}

/// A problem table renamed to the linear names the format reads ([`Units::translate`]), and its units.
fn in_linear_names(table: &toml::Table) -> Result<(Units, toml::Table), InputError> {
    let mut linear = table.clone();
    let units = Units::translate(&mut linear)?;
    Ok((units, linear))
}

/// The problem of a table in linear names; the message of a bad one names
/// the keys as a file of `units` writes them, and where the file's `text`
/// (none for an override) has the value.
fn read_table(table: toml::Table, units: Units, text: Option<&str>) -> Result<ProblemSpec, String> {
    ProblemSpec::deserialize(toml::Value::Table(table)).map_err(|e| match units {
        Units::Linear => e.message().trim_end().to_string(),
        // The key renamed from the file's, named as the file wrote it.
        Units::Rotary => {
            let spoken = units.speak_text(e.to_string().trim_end());
            let path = spoken.rsplit_once("\nin `").and_then(|(_, p)| p.strip_suffix('`'));
            // A key the format does not know is named as written, in its section (`path`).
            let unknown = e
                .message()
                .strip_prefix("unknown field `")
                .and_then(|m| Some(m.split_once('`')?.0));
            let (at, message) = match (path, unknown) {
                (Some(section), Some(key)) => (
                    Some(Spot::Key(format!("{section}.{key}"))),
                    expected_in(units, section, e.message().trim_end()),
                ),
                (path, _) => (
                    path.map(|p| Spot::Value(p.to_string())),
                    units.speak_text(e.message().trim_end()),
                ),
            };
            text.zip(at)
                .and_then(|(text, at)| located(text, &at, &message))
                .unwrap_or(spoken)
        }
    })
}

/// The message of an unknown key of `[section]` with the keys it could be
/// named as `units` name them (those the units have).
fn expected_in(units: Units, section: &str, message: &str) -> String {
    let Some((head, list)) = message.split_once(", expected one of ") else {
        return units.speak_text(message);
    };
    let named: Vec<String> = list
        .split(", ")
        .filter_map(|item| {
            let path = format!("{section}.{}", item.trim_matches('`'));
            let name = units.path(&path).strip_prefix(&format!("{section}."))?.to_string();
            units.has(&path).then(|| format!("`{name}`"))
        })
        .collect();
    format!("{head}, expected one of {}", named.join(", "))
}

/// What a message points at in a file: the value at a dotted path, or the key.
enum Spot {
    Value(String),
    Key(String),
}

/// `message` at its [`Spot`] in `text`, as TOML's own errors show a position
/// (line, column, the line, carets under the value or key): the typed reading
/// of a renamed table has no positions. `None` where the text has no such
/// value (a drive speed given in rpm).
fn located(text: &str, at: &Spot, message: &str) -> Option<String> {
    let document = toml_edit::ImDocument::parse(text).ok()?;
    let item = |path: &str| path.split('.').try_fold(document.as_item(), |item, key| item.get(key));
    let span = match at {
        Spot::Value(path) => item(path)?.span()?,
        Spot::Key(path) => {
            let (parent, key) = path.rsplit_once('.')?;
            item(parent)?.as_table_like()?.get_key_value(key)?.0.span()?
        }
    };
    let line_start = text[..span.start].rfind('\n').map_or(0, |n| n + 1);
    let line_number = text[..line_start].matches('\n').count() + 1;
    let line = text[line_start..]
        .split('\n')
        .next()
        .unwrap_or_default()
        .trim_end_matches('\r');
    let column = text[line_start..span.start].chars().count();
    let carets = text[span.clone()]
        .chars()
        .count()
        .clamp(1, line.chars().count().saturating_sub(column).max(1));
    let gutter = " ".repeat(line_number.to_string().len());
    Some(format!(
        "TOML parse error at line {line_number}, column {}\n{gutter} |\n{line_number} | {line}\n{gutter} | {}{}\n{message}",
        column + 1,
        " ".repeat(column),
        "^".repeat(carets),
    ))
}

fn syntax(origin: &str, error: toml::de::Error) -> Error {
    Error::Syntax {
        origin: origin.to_string(),
        message: error.to_string().trim_end().to_string(),
    }
}

impl ProblemSpec {
    /// Parse problem text and apply the overrides in order. `origin` names the
    /// text in messages (usually the file name). The values of `[compare]` are
    /// checked here, since no later step of the other commands reads them.
    pub fn parse(text: &str, origin: &str, overrides: &[Override]) -> Result<Self, Error> {
        let spec = Self::parse_unchecked(text, origin, overrides)?;
        let mut problems: Vec<Error> = spec.compare_problems().into_iter().map(Error::from).collect();
        match problems.len() {
            0 => Ok(spec),
            1 => Err(problems.remove(0)),
            _ => Err(Error::Several(problems)),
        }
    }

    /// Every bad value of `[compare]` ([`CompareSpec::problems`] for the file's model).
    pub fn compare_problems(&self) -> Vec<InputError> {
        self.compare
            .map(|c| c.problems(self.friction.model.unwrap_or_default()))
            .unwrap_or_default()
    }

    /// [`ProblemSpec::parse`] without the check of `[compare]`'s values, for
    /// `stickslip check`, which reports them beside every other problem.
    pub fn parse_unchecked(text: &str, origin: &str, overrides: &[Override]) -> Result<Self, Error> {
        let Ok(mut table) = toml::from_str::<toml::Table>(text) else {
            // Not TOML: the typed reading names the line and column.
            return toml::from_str::<ProblemSpec>(text).map_err(|e| syntax(origin, e));
        };
        let written = |message: String| Error::Syntax {
            origin: origin.to_string(),
            message,
        };
        let mut spec = match in_linear_names(&table).map_err(|e| written(e.to_string()))? {
            // Read from the text, so that an error names its line and column.
            (Units::Linear, _) => toml::from_str(text).map_err(|e| syntax(origin, e))?,
            (units, linear) => read_table(linear, units, Some(text)).map_err(written)?,
        };
        for o in overrides {
            let fail = |message: String| Error::Override {
                assignment: o.shown().to_string(),
                message,
            };
            let units = Units::of_table(&table);
            set_path_in(&mut table, o.path(), o.value().clone(), units).map_err(fail)?;
            let (units, linear) = in_linear_names(&table).map_err(|e| fail(e.to_string()))?;
            spec = read_table(linear, units, None).map_err(fail)?;
        }
        Ok(spec)
    }

    /// The units the problem names its quantities in (`system.units`).
    pub fn units(&self) -> Units {
        self.system.units.unwrap_or_default()
    }

    /// The units of problem text with its overrides, as far as they can be
    /// read: linear for text that is no TOML. For a front end that names a
    /// bad value as its file wrote it ([`Units::speak_error`]).
    pub fn units_of(text: &str, overrides: &[Override]) -> Units {
        let Ok(mut table) = toml::from_str::<toml::Table>(text) else {
            return Units::Linear;
        };
        for o in overrides.iter().filter(|o| o.path() == "system.units") {
            let _ = set_path(&mut table, o.path(), o.value().clone());
        }
        Units::of_table(&table)
    }

    /// The numeric part of the problem: what sweeps and design queries vary.
    pub fn scenario(&self) -> Scenario {
        Scenario {
            design: DesignSpec {
                system: self.system,
                friction: self.friction,
                drive: self.drive,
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
            duration_given: self.simulation.duration.is_some(),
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
        let checked = self.check_series_rows();
        match self.duration_given {
            true => checked,
            false => checked.map_err(crate::engine::method::default_duration_input),
        }
    }

    fn check_series_rows(&self) -> Result<(), InputError> {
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
pub fn read_capped(path: &Path, limit: u64) -> Result<String, Error> {
    // A missing file, a directory or one without permission is the user's
    // naming of it: bad input, with the path and the system's reason.
    let file = std::fs::File::open(path).map_err(|source| Error::unreadable(path, source))?;
    let mut bytes = Vec::new();
    use std::io::Read;
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|source| Error::unreadable(path, source))?;
    if bytes.len() as u64 > limit {
        return Err(InputError::path(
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
