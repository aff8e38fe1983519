//! Parameter sweeps: a Cartesian grid over any numeric
//! parameters, evaluated in parallel, streamed in a fixed order so that the
//! output is byte-identical for any thread count and any sharding.
//!
//! ```toml
//! [sweep]
//! friction.mu = [0.1, 0.2, 0.3]                                     # a list
//! system.damping_ratio = { from = 0.0, to = 1.1, steps = 12 }       # linear
//! system.drive_velocity = { from = 0.01, to = 1.0, steps = 5, scale = "log" }
//! ```
//!
//! Axes keep the order of the file as TOML groups dotted keys: sections
//! (`system`, `friction`, …) in the order they first appear, keys within a
//! section in the order written. The last axis varies fastest.

use std::io::Write;
use std::ops::Range;
use std::sync::mpsc;

use rayon::prelude::*;

use crate::engine::method::Method;
use crate::engine::metrics::{MetricValue, Metrics, DRIVE_METRICS, METRICS};
use crate::error::{Error, InputError};
use crate::model::drive::DriveModel;
use crate::model::friction::FrictionLaw;
use crate::model::units::Units;
use crate::numerics::cancel;
use crate::numerics::format::format_significant;
use crate::numerics::spacing::{spaced, Ends};
use crate::problem::fields::Field;
use crate::problem::scenario::Scenario;
use crate::problem::spec::ProblemSpec;
use crate::problem::tables::{distinct_numbers, dotted_leaves, repeated, RangeTable};

/// How an axis's values were spaced (figures use it for their sampling).
pub use crate::numerics::spacing::Scale;

/// One swept parameter and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The parameter.
    pub field: Field,
    /// Its values, in its unit, in the order swept.
    pub values: Vec<f64>,
    /// How `{ from, to, steps }` spaced them (linear for a list).
    pub scale: Scale,
}

/// The Cartesian product of the axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The axes, in the order written; the last varies fastest.
    pub(crate) axes: Vec<Axis>,
    points: u64,
}

impl Grid {
    /// The axes, in the order written; the last varies fastest.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }
}

const AXIS_FORM: &str = "a non-empty list of finite numbers, or { from, to, steps } with an optional scale = \"log\"";

fn parse_axis(path: &str, value: &toml::Value) -> Result<Axis, InputError> {
    let name = format!("sweep.{path}");
    let field = Field::from_path(path, "sweep")?;
    match value {
        toml::Value::Array(items) if !items.is_empty() => Ok(Axis {
            field,
            values: distinct_numbers(items, &name, AXIS_FORM)?,
            scale: Scale::Linear,
        }),
        toml::Value::Table(range) => {
            let range = RangeTable::new(range, &name, &["from", "to", "steps", "scale"])?;
            let get = |key: &str| range.number(key, AXIS_FORM);
            let (from, to, steps) = (get("from")?, get("to")?, get("steps")?);
            // Values are held per axis: at most 1e7 (80 MB); large grids come
            // from the product of axes, which may reach 2^64 points.
            if !(1.0..=1e7).contains(&steps) || steps.fract() != 0.0 {
                return Err(InputError::new(
                    format!("{name}.steps"),
                    steps,
                    "a whole number from 1 to 10^7",
                ));
            }
            let scale = match range.get("scale").map(|v| v.as_str()) {
                None | Some(Some("linear")) => Scale::Linear,
                Some(Some("log")) => Scale::Log,
                Some(_) => {
                    let written = range.get("scale").expect("matched a scale");
                    return Err(InputError::new(
                        format!("{name}.scale"),
                        written,
                        "\"linear\" or \"log\"",
                    ));
                }
            };
            if scale == Scale::Log && !(from > 0.0 && to > 0.0) {
                let bad = if from > 0.0 { ("to", to) } else { ("from", from) };
                return Err(InputError::new(
                    format!("{name}.{}", bad.0),
                    bad.1,
                    "a number > 0 on a log scale",
                ));
            }
            let steps = steps as usize;
            let values: Vec<f64> = spaced(from, to, steps, scale, Ends::AsGiven).collect();
            if let Some(v) = repeated(&values) {
                return Err(InputError::new(
                    format!("{name}.steps"),
                    steps,
                    format!(
                        "1 or as few steps as give distinct values from {from} to {to} (these repeat {})",
                        crate::numerics::format::format_shortest(v)
                    ),
                ));
            }
            Ok(Axis { field, values, scale })
        }
        other => Err(InputError::new(name, other, AXIS_FORM)),
    }
}

impl Grid {
    /// The grid of a `[sweep]` table.
    pub fn parse(table: &toml::Table) -> Result<Grid, InputError> {
        let mut leaves = Vec::new();
        dotted_leaves(table, "", &mut leaves);
        if leaves.is_empty() {
            return Err(InputError::new(
                "sweep",
                "empty",
                "at least one parameter path with its values",
            ));
        }
        let axes: Vec<Axis> = leaves
            .iter()
            .map(|(path, v)| parse_axis(path, v))
            .collect::<Result<_, _>>()?;
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.field == a.field) {
                return Err(InputError::new(
                    format!("sweep.{}", a.field),
                    "given twice",
                    "each parameter once",
                ));
            }
        }
        let fields: Vec<Field> = axes.iter().map(|a| a.field).collect();
        crate::problem::fields::refuse_both_of_a_pair(&fields, "sweep")?;
        let points = axes
            .iter()
            .try_fold(1u64, |n, a| n.checked_mul(a.values.len() as u64))
            .ok_or_else(|| InputError::new("sweep", "more than 2^64 points", "a grid of at most 2^64 points"))?;
        Ok(Grid { axes, points })
    }

    /// Number of points.
    pub fn len(&self) -> u64 {
        self.points
    }

    /// Whether the grid has no point.
    pub fn is_empty(&self) -> bool {
        self.points == 0
    }

    /// The value of each axis at point `index` (last axis fastest).
    pub fn values_at(&self, index: u64, out: &mut [f64]) {
        for ((axis, position), slot) in self.positions_at(index).zip(out.iter_mut().rev()) {
            *slot = axis.values[position];
        }
    }

    /// Each axis with the position of its value at point `index` (last axis
    /// fastest), the last axis first.
    fn positions_at(&self, mut index: u64) -> impl Iterator<Item = (&Axis, usize)> {
        self.axes.iter().rev().map(move |axis| {
            let n = axis.values.len() as u64;
            let position = (index % n) as usize;
            index /= n;
            (axis, position)
        })
    }

    /// A cursor at point `index` that steps through the following points
    /// without dividing the index again for each.
    fn cursor(&self, index: u64) -> Cursor<'_> {
        let mut positions = vec![0; self.axes.len()];
        for ((_, at), position) in self.positions_at(index).zip(positions.iter_mut().rev()) {
            *position = at;
        }
        let values = self.axes.iter().zip(&positions).map(|(a, &p)| a.values[p]).collect();
        Cursor {
            axes: &self.axes,
            positions,
            values,
        }
    }

    /// The axis of `field`, if it is swept.
    pub fn axis(&self, field: Field) -> Option<&Axis> {
        self.axes.iter().find(|a| a.field == field)
    }
}

/// A point of a grid and its values; [`Cursor::advance`] moves to the next
/// point as an odometer does (last axis fastest).
struct Cursor<'a> {
    axes: &'a [Axis],
    positions: Vec<usize>,
    values: Vec<f64>,
}

impl Cursor<'_> {
    fn point(&self) -> GridPoint<'_> {
        GridPoint {
            values: &self.values,
            positions: &self.positions,
        }
    }

    fn advance(&mut self) {
        for ((axis, position), value) in self.axes.iter().zip(&mut self.positions).zip(&mut self.values).rev() {
            *position += 1;
            if *position < axis.values.len() {
                *value = axis.values[*position];
                return;
            }
            *position = 0;
            *value = axis.values[0];
        }
    }
}

/// A sweep: the problem's scenario and the grid of values that replace its fields.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The problem's design and simulation settings.
    pub(crate) base: Scenario,
    /// The values that replace its fields, point by point.
    pub(crate) grid: Grid,
}

impl Sweep {
    /// The problem's design and simulation settings.
    pub fn base(&self) -> Scenario {
        self.base
    }

    /// The values that replace its fields, point by point.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The units the problem file names its quantities in.
    pub fn units(&self) -> Units {
        self.base.design.system.units.unwrap_or_default()
    }

    /// The columns of this sweep's rows: the swept parameters as the file
    /// names them, then the metrics, with the drive train's where the base
    /// design has a motor (a sweep's axes are numbers, never the drive model,
    /// so every point has one then).
    pub fn columns(&self) -> Columns {
        let units = self.units();
        Columns {
            parameters: self
                .grid
                .axes
                .iter()
                .map(|a| units.path(a.field.path()).to_string())
                .collect(),
            drive: self.base.design.drive.model == Some(DriveModel::Motor),
        }
    }
}

/// The columns of a sweep's rows, in order: one per swept parameter, then
/// one per metric. The one list that CSV and JSON rows, Parquet files, their
/// merge and a sweep's figures all take.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Columns {
    /// The swept parameters' names in the file's units (`system.inertia` in a
    /// rotary file), in the grid's axis order.
    pub parameters: Vec<String>,
    /// Whether the drive train's metrics ([`DRIVE_METRICS`]) follow [`METRICS`].
    pub drive: bool,
}

impl Columns {
    /// The metric columns' names and (linear) units, in order.
    pub fn metrics(&self) -> impl Iterator<Item = (&'static str, &'static str)> + use<> {
        let drive: &[(&str, &str)] = if self.drive { &DRIVE_METRICS } else { &[] };
        METRICS.iter().chain(drive).copied()
    }

    /// The metric columns' names, in order.
    pub fn metric_names(&self) -> impl Iterator<Item = &'static str> + use<> {
        self.metrics().map(|(name, _)| name)
    }

    /// The name and (linear) unit of the metric column `name`, if this sweep has it.
    pub fn metric(&self, name: &str) -> Option<(&'static str, &'static str)> {
        self.metrics().find(|(n, _)| *n == name)
    }

    /// The values of `metrics` in the metric columns' order; the drive
    /// train's are `None` where the design has no motor.
    pub fn metric_values(&self, metrics: &Metrics) -> impl Iterator<Item = MetricValue> + use<> {
        let drive = self.drive.then(|| {
            metrics
                .drive
                .map_or([MetricValue::Number(None); DRIVE_METRICS.len()], |d| d.values())
        });
        metrics.values().into_iter().chain(drive.into_iter().flatten())
    }

    /// The metric column `name` of `metrics` as a number ([`Metrics::value`]);
    /// `None` where it is undefined or this sweep has no such column.
    pub fn metric_value(&self, metrics: &Metrics, name: &str) -> Option<f64> {
        self.metric(name)?;
        metrics.value(name)
    }
}

/// A point of a grid: each axis's value and its position among that axis's values.
#[derive(Debug, Clone, Copy)]
pub struct GridPoint<'a> {
    /// The value of each axis, in the grid's order.
    pub values: &'a [f64],
    /// The position of each value in its axis's [`Axis::values`].
    pub positions: &'a [usize],
}

/// Renders one evaluated point of a sweep as text; the renderers of
/// `report` implement it, so that a sweep knows no output format.
pub trait RowRenderer: Sync {
    /// Append the row of `point` with its `metrics` to `out`; `more` tells
    /// whether rows follow in this range.
    fn row(&self, point: &GridPoint, metrics: &Metrics, more: bool, out: &mut Vec<u8>);
}

/// The worker threads a sweep runs on.
pub struct Workers {
    pool: rayon::ThreadPool,
}

impl Workers {
    /// The most workers: a CPU-bound sweep gains nothing from more than a few
    /// per core, and every thread costs a stack (100 000 of them hung).
    pub fn most() -> usize {
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
        (4 * cores).max(64)
    }

    /// `threads` workers, or one per core when `None`.
    pub fn new(threads: Option<usize>) -> Result<Workers, Error> {
        Workers::for_option(threads, "threads")
    }

    /// [`Workers::new`] for the count a front end's option `name` gave (`--threads`).
    pub fn for_option(threads: Option<usize>, name: &str) -> Result<Workers, Error> {
        if let Some(n) = threads.filter(|&n| n == 0 || n > Workers::most()) {
            return Err(InputError::option(
                name,
                n,
                format!("a whole number from 1 to {} (4 per core, at least 64)", Workers::most()),
            )
            .into());
        }
        let mut builder = rayon::ThreadPoolBuilder::new();
        if let Some(n) = threads {
            builder = builder.num_threads(n);
        }
        let pool = builder
            .build()
            .map_err(|e| Error::Internal(format!("no thread pool: {e}")))?;
        Ok(Workers { pool })
    }

    /// Run `work` on these workers: rayon's parallel iterators inside it use them.
    pub fn install<R: Send>(&self, work: impl FnOnce() -> R + Send) -> R {
        self.pool.install(work)
    }
}

/// Points evaluated and formatted by one task.
const CHUNK: u64 = 1024;
/// Chunks handed out at once; two such sets are in memory (one being
/// filled, one being written), so memory stays flat however large the sweep.
const CHUNKS_IN_FLIGHT: u64 = 32;

/// What [`corners_prove_valid`] found, shared by every point of the box.
#[derive(Debug, Clone, Copy)]
pub struct ProvenValid {
    law: FrictionLaw,
    method: Method,
}

impl ProvenValid {
    /// The metrics of `scenario`, a point of the proven box, built without
    /// checks; `None` where its design cannot be derived so.
    pub fn metrics(&self, scenario: &Scenario) -> Option<Result<Metrics, Error>> {
        let design = scenario.design.derive(self.law)?;
        Some(self.method.metrics_until(&design, scenario.simulation.duration))
    }
}

/// The friction law and method every point of a box shares, when every point
/// is proven valid from the box's corners; `None` otherwise. The box spans
/// `axes` (each field's values), `points` is how many points it holds, and
/// `scenario_of` builds the point whose fields take the values given (one per axis).
///
/// Every rule a point must meet ([`Scenario::validate_for_simulation`])
/// bounds a quantity that, with the other fields fixed, is monotone in
/// each field: a field itself (> 0, ≥ 1), `F_s − F_c`, or a derived
/// scale that is a product of powers of the fields (`F_s/(k u)`,
/// `c/(2√(k m))`, `(F_s − F_c)/(u √(k m))`, …). A monotone quantity takes
/// its extremes over a box at corners, so rules met at every corner are met
/// at every point. Only worth it when the corners are far fewer than the
/// points; a NaN or a failing corner leaves the decision (and the message
/// naming the first bad point) to the check of every point.
pub fn corners_prove_valid(
    axes: &[&[f64]],
    points: u64,
    scenario_of: impl Fn(&[f64]) -> Scenario,
) -> Option<ProvenValid> {
    if axes.iter().any(|values| values.iter().any(|v| v.is_nan())) {
        return None;
    }
    let extremes: Vec<(f64, f64)> = axes
        .iter()
        .map(|values| {
            values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
        })
        .collect();
    let varying: Vec<usize> = (0..extremes.len())
        .filter(|&i| extremes[i].0 != extremes[i].1)
        .collect();
    if varying.len() > MAX_CORNER_AXES || 1u64 << varying.len() >= points {
        return None;
    }
    let mut values: Vec<f64> = extremes.iter().map(|e| e.0).collect();
    let valid = (0..1u64 << varying.len()).all(|corner| {
        for (bit, &axis) in varying.iter().enumerate() {
            values[axis] = if corner >> bit & 1 == 0 {
                extremes[axis].0
            } else {
                extremes[axis].1
            };
        }
        scenario_of(&values).validate_for_simulation().is_ok()
    });
    if !valid {
        return None;
    }
    // No field of the box is a key of the friction law or the method, so any
    // point's serve for all.
    let (design, method, _) = scenario_of(&values).resolve().ok()?;
    Some(ProvenValid {
        law: design.friction().law(),
        method,
    })
}

/// The most axes whose corners [`Sweep::validate`] checks instead of every point.
const MAX_CORNER_AXES: usize = 12;

/// What the workers record a chunk of points into; reused from chunk to chunk.
pub trait ChunkBuffer: Default + Send {
    /// Empty it for the next chunk, keeping its memory.
    fn clear(&mut self);
}

impl ChunkBuffer for Vec<u8> {
    fn clear(&mut self) {
        Vec::clear(self);
    }
}

/// The evaluated points of one chunk of a sweep, in index order.
#[derive(Debug, Default)]
pub struct EvaluatedPoints {
    /// Each point's axis values, one after the other.
    values: Vec<f64>,
    metrics: Vec<Metrics>,
}

impl ChunkBuffer for EvaluatedPoints {
    fn clear(&mut self) {
        self.values.clear();
        self.metrics.clear();
    }
}

impl EvaluatedPoints {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.metrics.len()
    }

    /// Whether the chunk has no point.
    pub fn is_empty(&self) -> bool {
        self.metrics.is_empty()
    }

    /// Each point's axis values (one per axis of the grid, in its order) and metrics.
    pub fn iter(&self) -> impl Iterator<Item = (&[f64], &Metrics)> {
        let axes = self.values.len() / self.metrics.len().max(1);
        // A grid has at least one axis, so `axes` ≥ 1 whenever there are points.
        self.values.chunks_exact(axes.max(1)).zip(&self.metrics)
    }
}

/// `range` cut into chunks of [`CHUNK`] points, handed out
/// [`CHUNKS_IN_FLIGHT`] chunks at a time.
fn batches(range: Range<u64>) -> impl Iterator<Item = Vec<Range<u64>>> {
    let batch_points = CHUNK * CHUNKS_IN_FLIGHT;
    (range.start..range.end)
        .step_by(batch_points as usize)
        .map(move |batch_start| {
            let batch_end = (batch_start + batch_points).min(range.end);
            (batch_start..batch_end)
                .step_by(CHUNK as usize)
                .map(|start| start..(start + CHUNK).min(batch_end))
                .collect()
        })
}

impl Sweep {
    /// The sweep of a problem; an error when it has no `[sweep]` section.
    pub fn from_spec(spec: &ProblemSpec) -> Result<Sweep, InputError> {
        let table = spec.sweep.as_ref().ok_or_else(|| {
            InputError::new(
                "sweep",
                "missing",
                "a [sweep] section mapping parameter paths to values",
            )
        })?;
        Ok(Sweep {
            base: spec.scenario(),
            grid: Grid::parse(table)?,
        })
    }

    /// The scenario at point `index`.
    pub fn scenario_at(&self, index: u64, values: &mut [f64]) -> Scenario {
        self.grid.values_at(index, values);
        self.scenario_of(values)
    }

    /// The scenario whose swept fields take `values` (one per axis).
    fn scenario_of(&self, values: &[f64]) -> Scenario {
        let mut scenario = self.base;
        for (axis, &v) in self.grid.axes.iter().zip(values) {
            axis.field.set(&mut scenario, v);
        }
        scenario
    }

    /// `path = value, ...` of point `index`, for messages.
    pub fn describe(&self, index: u64) -> String {
        let mut values = vec![0.0; self.grid.axes.len()];
        self.grid.values_at(index, &mut values);
        self.grid
            .axes
            .iter()
            .zip(values)
            .map(|(a, v)| format!("{} = {}", a.field, format_significant(v, 12)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Check every point of `range` before any work starts; the first invalid
    /// point (lowest index) is reported with its parameters.
    pub fn validate(&self, range: Range<u64>, workers: &Workers) -> Result<(), Error> {
        self.check_range(&range)?;
        if self.corners_prove_valid().is_some() {
            return Ok(());
        }
        let start = range.start;
        self.validate_points(range.end - range.start, |k| start + k, workers)
    }

    /// [`corners_prove_valid`] for the grid's box.
    fn corners_prove_valid(&self) -> Option<ProvenValid> {
        let axes: Vec<&[f64]> = self.grid.axes.iter().map(|a| a.values.as_slice()).collect();
        corners_prove_valid(&axes, self.grid.len(), |values| self.scenario_of(values))
    }

    /// The metrics at the point whose swept fields take `values`: built
    /// without checks where the grid is `proven` valid, checked otherwise.
    fn metrics_of(&self, values: &[f64], proven: Option<&ProvenValid>) -> Result<Metrics, Error> {
        let scenario = self.scenario_of(values);
        match proven.and_then(|p| p.metrics(&scenario)) {
            Some(metrics) => metrics,
            None => scenario.metrics(),
        }
    }

    /// Check `count` points spread evenly over the grid, both ends included
    /// (every point when the grid has no more): bounded work for any grid.
    pub(crate) fn validate_sample(&self, count: u64, workers: &Workers) -> Result<(), Error> {
        let total = self.grid.len();
        if total <= count || count < 2 {
            return self.validate(0..total.min(count), workers);
        }
        let last = u128::from(total - 1);
        let spacing = u128::from(count - 1);
        self.validate_points(count, |k| (u128::from(k) * last / spacing) as u64, workers)
    }

    /// Check points `index(0), …, index(count − 1)` in that order.
    fn validate_points(&self, count: u64, index: impl Fn(u64) -> u64 + Sync, workers: &Workers) -> Result<(), Error> {
        for batch in batches(0..count) {
            let first_bad = workers.pool.install(|| {
                batch.par_iter().find_map_first(|chunk| {
                    let mut values = vec![0.0; self.grid.axes.len()];
                    chunk.clone().map(&index).find_map(|i| {
                        self.scenario_at(i, &mut values)
                            .validate_for_simulation()
                            .err()
                            .map(|e| (i, e))
                    })
                })
            });
            if let Some((index, reason)) = first_bad {
                return Err(Error::SweepPoint {
                    index,
                    parameters: self.describe(index),
                    reason: Box::new(reason.into()),
                });
            }
        }
        Ok(())
    }

    /// Metrics at one point.
    pub fn metrics_at(&self, index: u64) -> Result<Metrics, Error> {
        self.check_range(&(index..index.saturating_add(1)))?;
        let mut values = vec![0.0; self.grid.axes.len()];
        self.scenario_at(index, &mut values).metrics()
    }

    /// Refuse a range of point indices that is reversed or runs past the grid.
    fn check_range(&self, range: &Range<u64>) -> Result<(), InputError> {
        if range.start <= range.end && range.end <= self.grid.len() {
            Ok(())
        } else {
            Err(InputError::new(
                "sweep points",
                format!("{}..{}", range.start, range.end),
                format!("a range of point indices within 0..{}", self.grid.len()),
            ))
        }
    }

    /// Evaluate the points of `range` into `buffer` through `fill` (told whether
    /// rows follow up to `last`); the first point that fails stops the chunk.
    fn fill_chunk<B>(
        &self,
        range: Range<u64>,
        fill: &(dyn Fn(&mut B, &GridPoint, &Metrics, bool) + Sync),
        last: u64,
        proven: Option<&ProvenValid>,
        buffer: &mut B,
    ) -> Result<(), Error> {
        let mut cursor = self.grid.cursor(range.start);
        for i in range {
            let point = cursor.point();
            let metrics = self
                .metrics_of(point.values, proven)
                .map_err(|reason| Error::SweepPoint {
                    index: i,
                    parameters: self.describe(i),
                    reason: Box::new(reason),
                })?;
            fill(buffer, &point, &metrics, i < last);
            cursor.advance();
        }
        Ok(())
    }

    /// Evaluate the points of `range` on `workers`, chunk by chunk: the workers
    /// record each point into a chunk's buffer through `fill`, and `drain` gets
    /// the buffers in index order on the calling thread while the workers go
    /// on with the next chunks. Two sets of [`CHUNKS_IN_FLIGHT`] buffers are
    /// reused throughout, so memory stays flat and the hot path allocates
    /// nothing once they have grown. The caller's cancellation token
    /// ([`cancel`]) stops it at the next chunk with [`Error::Cancelled`].
    fn evaluate<B: ChunkBuffer>(
        &self,
        range: Range<u64>,
        workers: &Workers,
        fill: &(dyn Fn(&mut B, &GridPoint, &Metrics, bool) + Sync),
        drain: &mut dyn FnMut(&B) -> Result<(), Error>,
        progress: &dyn Fn(u64),
    ) -> Result<(), Error> {
        self.check_range(&range)?;
        let last = range.end.saturating_sub(1);
        let proven = self.corners_prove_valid();
        let proven = proven.as_ref();
        // The caller's cancellation, installed on the workers for each chunk and checked there.
        let token = cancel::current();
        let token = token.as_ref();
        type Filled<B> = (Vec<Range<u64>>, Vec<B>, Result<(), Error>);
        std::thread::scope(|scope| {
            let (filled_tx, filled_rx) = mpsc::sync_channel::<Filled<B>>(1);
            let (empty_tx, empty_rx) = mpsc::channel::<Vec<B>>();
            for _ in 0..2 {
                let set = (0..CHUNKS_IN_FLIGHT).map(|_| B::default()).collect();
                empty_tx.send(set).expect("the receiver is alive");
            }
            scope.spawn(move || {
                for batch in batches(range) {
                    // Fails once the caller stopped (it drops its ends of the channels).
                    let Ok(mut buffers) = empty_rx.recv() else { return };
                    let results: Vec<Result<(), Error>> = workers.pool.install(|| {
                        batch
                            .par_iter()
                            .zip(buffers.par_iter_mut())
                            .map(|(chunk, buffer)| {
                                buffer.clear();
                                cancel::scope(token, || {
                                    cancel::check()?;
                                    self.fill_chunk(chunk.clone(), fill, last, proven, buffer)
                                })
                            })
                            .collect()
                    });
                    // The first failure in index order.
                    let result: Result<(), Error> = results.into_iter().collect();
                    let failed = result.is_err();
                    if filled_tx.send((batch, buffers, result)).is_err() || failed {
                        return;
                    }
                }
            });
            for (batch, buffers, result) in filled_rx {
                result?;
                for (chunk, buffer) in batch.iter().zip(&buffers) {
                    drain(buffer)?;
                    progress(chunk.end - chunk.start);
                }
                // Refused only when the workers are done.
                let _ = empty_tx.send(buffers);
            }
            Ok(())
        })
    }

    /// Evaluate the points of `range` and write their rows, rendered by
    /// `rows`, in index order to `sink`; `progress` is told how many points
    /// are done. The output is the same for any number of workers.
    pub fn write_rows(
        &self,
        range: Range<u64>,
        rows: &dyn RowRenderer,
        sink: &mut dyn Write,
        progress: &dyn Fn(u64),
        workers: &Workers,
    ) -> Result<(), Error> {
        let fill = |text: &mut Vec<u8>, point: &GridPoint, metrics: &Metrics, more: bool| {
            rows.row(point, metrics, more, text);
        };
        let mut drain = |text: &Vec<u8>| sink.write_all(text).map_err(|source| Error::io("sweep output", source));
        self.evaluate(range, workers, &fill, &mut drain, progress)
    }

    /// Evaluate the points of `range` on `workers`; `drain` gets them in
    /// index order, a chunk at a time, on the calling thread. The points are
    /// the same for any number of workers.
    pub fn evaluate_points(
        &self,
        range: Range<u64>,
        workers: &Workers,
        drain: &mut dyn FnMut(&EvaluatedPoints) -> Result<(), Error>,
        progress: &dyn Fn(u64),
    ) -> Result<(), Error> {
        let fill = |points: &mut EvaluatedPoints, point: &GridPoint, metrics: &Metrics, _: bool| {
            points.values.extend_from_slice(point.values);
            points.metrics.push(*metrics);
        };
        self.evaluate(range, workers, &fill, drain, progress)
    }
}
