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

use rayon::prelude::*;

use crate::engine::metrics::Metrics;
use crate::error::{Error, InputError};
use crate::numerics::format::format_significant;
use crate::numerics::spacing::{spaced, Ends};
use crate::problem::fields::Field;
use crate::problem::scenario::Scenario;
use crate::problem::spec::ProblemSpec;
use crate::problem::tables::{dotted_leaves, number, RangeTable};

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
            values: items
                .iter()
                .map(|v| number(v, &name, AXIS_FORM))
                .collect::<Result<_, _>>()?,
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
            let values = spaced(from, to, steps, scale, Ends::AsGiven).collect();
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
    pub fn values_at(&self, mut index: u64, out: &mut [f64]) {
        for (axis, slot) in self.axes.iter().zip(out.iter_mut()).rev() {
            let n = axis.values.len() as u64;
            *slot = axis.values[(index % n) as usize];
            index /= n;
        }
    }

    /// The axis of `field`, if it is swept.
    pub fn axis(&self, field: Field) -> Option<&Axis> {
        self.axes.iter().find(|a| a.field == field)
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
}

/// Renders one evaluated point of a sweep as text; the renderers of
/// `report` implement it, so that a sweep knows no output format.
pub trait RowRenderer: Sync {
    /// Append the row of point `values` (one per axis of `grid`) with its
    /// `metrics` to `out`; `more` tells whether rows follow in this range.
    fn row(&self, grid: &Grid, values: &[f64], metrics: &Metrics, more: bool, out: &mut String);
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
        if let Some(n) = threads.filter(|&n| n == 0 || n > Workers::most()) {
            return Err(InputError::new(
                "threads",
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
            .map_err(|e| Error::Numerical(format!("no thread pool: {e}")))?;
        Ok(Workers { pool })
    }
}

/// Points evaluated and formatted by one task.
const CHUNK: u64 = 2048;
/// Chunks held in memory at once, so memory stays flat however large the sweep.
const CHUNKS_IN_FLIGHT: u64 = 64;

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
        let mut scenario = self.base;
        for (axis, &v) in self.grid.axes.iter().zip(values.iter()) {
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
        let start = range.start;
        self.validate_points(range.end - range.start, |k| start + k, workers)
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

    fn render_chunk(&self, range: Range<u64>, rows: &dyn RowRenderer, last: u64) -> Result<String, Error> {
        let mut text = String::with_capacity(160 * (range.end - range.start) as usize);
        let mut values = vec![0.0; self.grid.axes.len()];
        for i in range {
            let metrics = self
                .scenario_at(i, &mut values)
                .metrics()
                .map_err(|reason| Error::SweepPoint {
                    index: i,
                    parameters: self.describe(i),
                    reason: Box::new(reason),
                })?;
            rows.row(&self.grid, &values, &metrics, i < last, &mut text);
        }
        Ok(text)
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
        self.check_range(&range)?;
        let io = |source| Error::io("sweep output", source);
        let last = range.end.saturating_sub(1);
        for batch in batches(range) {
            let texts: Vec<Result<String, Error>> = workers.pool.install(|| {
                batch
                    .par_iter()
                    .map(|r| self.render_chunk(r.clone(), rows, last))
                    .collect()
            });
            for (text, r) in texts.into_iter().zip(&batch) {
                sink.write_all(text?.as_bytes()).map_err(io)?;
                progress(r.end - r.start);
            }
        }
        Ok(())
    }
}
