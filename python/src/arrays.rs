//! numpy in and out: the columns of a time series, of a sweep and of
//! `simulate_many`, and the broadcasting of `simulate_many`'s arguments.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyMemoryError, PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rayon::prelude::*;

use stickslip_core::engine::metrics::{MetricValue, Metrics, DRIVE_METRICS, METRIC_NAMES, OSCILLATION_METRICS};
use stickslip_core::engine::trajectory::State;
use stickslip_core::error::{Error, InputError};
use stickslip_core::model::design::{DamperPlacement, DesignSpec, FrictionSpec, SystemSpec};
use stickslip_core::model::drive::{DriveModel, DriveSpec};
use stickslip_core::model::friction::FrictionModel;
use stickslip_core::numerics::cancel;
use stickslip_core::problem::overrides::Override;
use stickslip_core::problem::scenario::Scenario;
use stickslip_core::problem::spec::ProblemSpec;
use stickslip_core::query::sweep::{corners_prove_valid, ProvenValid, Sweep, Workers};

use crate::ProblemError;

/// The most points `sweep` returns as arrays (about 1.5 GB with a few axes):
/// beyond it, `simulate_many` in chunks or `stickslip sweep --format parquet`.
const MAX_SWEEP_POINTS: u64 = 10_000_000;

/// The most designs of one `simulate_many` call: at most 14 inputs and 15
/// results of 8 bytes each, about 7 GB (call it on chunks for more).
const MAX_ELEMENTS: usize = 30_000_000;

/// Designs of `simulate_many` computed between two checks of its cancellation (about 0.1 s of work).
const BATCH: usize = 1 << 18;

/// One column of numbers, counts, flags or names.
pub enum Column {
    /// Times, velocities, ratios; NaN where a metric is undetermined.
    Float(Vec<f64>),
    /// Counts.
    Count(Vec<u64>),
    /// Yes/no.
    Flag(Vec<bool>),
    /// Names (a series' mode).
    Text(Vec<&'static str>),
}

impl Column {
    /// Room for `more` values, or a MemoryError (not an abort) when there is none.
    fn reserve(&mut self, more: usize) -> PyResult<()> {
        let reserved = match self {
            Column::Float(v) => v.try_reserve_exact(more),
            Column::Count(v) => v.try_reserve_exact(more),
            Column::Flag(v) => v.try_reserve_exact(more),
            Column::Text(v) => v.try_reserve_exact(more),
        };
        reserved.map_err(|_| PyMemoryError::new_err(format!("no memory for {more} results")))
    }
}

/// A column for each metric of `names` (counts and flags as such, the rest
/// numbers), filled one design at a time.
fn metric_columns<'a>(names: impl IntoIterator<Item = &'a str>, capacity: usize) -> Vec<Column> {
    names
        .into_iter()
        .map(|name| match name {
            "stick_count" => Column::Count(Vec::with_capacity(capacity)),
            "stick_slip" => Column::Flag(Vec::with_capacity(capacity)),
            _ => Column::Float(Vec::with_capacity(capacity)),
        })
        .collect()
}

/// One design's metric `values` onto the end of `columns`, in the same order.
fn push_metrics(columns: &mut [Column], values: impl IntoIterator<Item = MetricValue>) {
    for (column, value) in columns.iter_mut().zip(values) {
        match (column, value) {
            (Column::Float(c), MetricValue::Number(x)) => c.push(x.unwrap_or(f64::NAN)),
            (Column::Count(c), MetricValue::Count(n)) => c.push(n),
            (Column::Flag(c), MetricValue::Flag(b)) => c.push(b),
            // `metric_columns` gives each metric the kind of its value.
            _ => unreachable!("a metric column of another kind"),
        }
    }
}

/// `columns` as a dict of numpy arrays named `names`, each of `shape` (1-D when empty and
/// the columns are not scalars).
pub fn columns_dict<'py>(
    py: Python<'py>,
    names: &[String],
    columns: Vec<Column>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    let numpy = py.import("numpy")?;
    for (name, column) in names.iter().zip(columns) {
        let array: Bound<'py, PyAny> = match column {
            Column::Float(v) => PyArray1::from_vec(py, v).into_any(),
            Column::Count(v) => PyArray1::from_vec(py, v.into_iter().map(|n| n as i64).collect()).into_any(),
            Column::Flag(v) => PyArray1::from_vec(py, v).into_any(),
            Column::Text(v) => numpy.call_method1("asarray", (PyList::new(py, v)?,))?,
        };
        let array = if shape.is_empty() && array.len()? != 1 {
            array
        } else {
            array.call_method1("reshape", (PyTuple::new(py, shape)?,))?
        };
        dict.set_item(name, array)?;
    }
    Ok(dict)
}

/// A time series as arrays t, x, v, friction, mode, and motor_speed, motor_torque
/// where the samples carry a motor (`--series` names them so).
pub fn series<'py>(py: Python<'py>, samples: &[State]) -> PyResult<Bound<'py, PyDict>> {
    let mut names: Vec<String> = ["t", "x", "v", "friction", "mode"].map(String::from).to_vec();
    let mut columns = vec![
        Column::Float(samples.iter().map(|s| s.t).collect()),
        Column::Float(samples.iter().map(|s| s.x).collect()),
        Column::Float(samples.iter().map(|s| s.v).collect()),
        Column::Float(samples.iter().map(|s| s.friction_force).collect()),
        Column::Text(samples.iter().map(|s| s.mode.name()).collect()),
    ];
    if samples.first().is_some_and(|s| s.motor.is_some()) {
        let motor = |value: fn(&stickslip_core::engine::trajectory::MotorState) -> f64| {
            Column::Float(
                samples
                    .iter()
                    .map(|s| s.motor.as_ref().map_or(f64::NAN, value))
                    .collect(),
            )
        };
        names.extend(["motor_speed", "motor_torque"].map(String::from));
        columns.extend([motor(|m| m.speed), motor(|m| m.torque)]);
    }
    columns_dict(py, &names, columns, &[])
}

/// Every point of the problem's sweep: the names of the CSV's columns ([`Sweep::columns`]) and the columns.
/// Under a cancellation token ([`crate::interruptible`]) it stops at the next chunk of points.
pub fn sweep_columns(
    spec: &ProblemSpec,
    overrides: &[Override],
    threads: Option<usize>,
) -> Result<(Vec<String>, Vec<Column>), Error> {
    spec.refuse_overrides_of_axes(overrides, &["sweep"])?;
    let sweep = Sweep::from_spec(spec)?;
    let workers = Workers::new(threads)?;
    let total = sweep.grid().len();
    if total > MAX_SWEEP_POINTS {
        return Err(InputError::new(
            "sweep",
            format!("{total} points"),
            format!(
                "at most {MAX_SWEEP_POINTS} points as arrays in memory; for more, simulate_many in chunks or \
                 `stickslip sweep --format parquet`"
            ),
        )
        .into());
    }
    sweep.validate(0..total, &workers)?;
    // The CLI's columns: the parameters as the file names them, the metrics, a motor's after them.
    let row_columns = sweep.columns();
    let mut names = row_columns.parameters.clone();
    names.extend(row_columns.metric_names().map(String::from));
    let mut parameters: Vec<Vec<f64>> = row_columns
        .parameters
        .iter()
        .map(|_| Vec::with_capacity(total as usize))
        .collect();
    let mut metrics = metric_columns(row_columns.metric_names(), total as usize);
    let mut drain = |points: &stickslip_core::query::sweep::EvaluatedPoints| {
        for (values, m) in points.iter() {
            parameters
                .iter_mut()
                .zip(values)
                .for_each(|(column, &v)| column.push(v));
            push_metrics(&mut metrics, row_columns.metric_values(m));
        }
        Ok(())
    };
    sweep.evaluate_points(0..total, &workers, &mut drain, &|_| {})?;
    let mut columns: Vec<Column> = parameters.into_iter().map(Column::Float).collect();
    columns.extend(metrics);
    Ok((names, columns))
}

/// The design parameters `simulate_many` takes, in the order its callers give them:
/// each named as its key in the problem file, the motor's with its section
/// (`drive_inertia` for `drive.inertia`), as `inertia` alone would not say whose.
pub const ARGUMENTS: [&str; 14] = [
    "mass",
    "stiffness",
    "damping_ratio",
    "damping",
    "drive_velocity",
    "kinetic_force",
    "mu",
    "gravity",
    "static_ratio",
    "static_force",
    "drive_inertia",
    "drive_kp",
    "drive_ki",
    "drive_torque_limit",
];

/// The [`ARGUMENTS`] a motor drive cannot go without.
const MOTOR_REQUIRED: [&str; 3] = ["drive_inertia", "drive_kp", "drive_ki"];
/// The [`ARGUMENTS`] a motor drive may go without (no torque limit).
const MOTOR_OPTIONAL: &str = "drive_torque_limit";

/// Whether the arguments given (by name) build a motor drive: all of
/// [`MOTOR_REQUIRED`] (with [`MOTOR_OPTIONAL`] or not), or none of the four.
fn motor_given(given: &[&str]) -> PyResult<bool> {
    let required: Vec<&str> = MOTOR_REQUIRED.iter().copied().filter(|n| given.contains(n)).collect();
    let limit = given.contains(&MOTOR_OPTIONAL);
    if required.len() == MOTOR_REQUIRED.len() {
        return Ok(true);
    }
    if required.is_empty() && !limit {
        return Ok(false);
    }
    let missing: Vec<&str> = MOTOR_REQUIRED.iter().copied().filter(|n| !given.contains(n)).collect();
    let present: Vec<&str> = required.into_iter().chain(limit.then_some(MOTOR_OPTIONAL)).collect();
    Err(ProblemError::new_err(format!(
        "simulate_many: {} without {}: a motor drive takes drive_inertia, drive_kp and drive_ki together \
         (drive_torque_limit optional); give none of them for the ideal drive",
        present.join(", "),
        missing.join(", ")
    )))
}

/// A design parameter of `simulate_many`: its values, one per element after
/// broadcasting, or absent.
struct Argument {
    values: Option<Vec<f64>>,
}

impl Argument {
    fn at(&self, i: usize) -> Option<f64> {
        self.values.as_ref().map(|v| v[i])
    }
}

/// The arguments given, as float64 arrays broadcast together, and their shape.
fn broadcast<'py>(
    py: Python<'py>,
    given: &[(&'static str, Option<Bound<'py, PyAny>>)],
) -> PyResult<(Vec<Argument>, Vec<usize>)> {
    let numpy = py.import("numpy")?;
    let mut arrays = Vec::new();
    for (name, value) in given {
        if let Some(value) = value {
            if numpy
                .getattr("ma")?
                .call_method1("isMaskedArray", (value,))?
                .is_truthy()?
            {
                return Err(PyTypeError::new_err(format!(
                    "simulate_many: {name} is a masked array: fill it first ({name}.filled(...)), its mask would be lost"
                )));
            }
            let array = numpy.call_method1("asarray", (value,))?;
            let dtype = array.getattr("dtype")?;
            let kind: String = dtype.getattr("kind")?.extract()?;
            if !"biuf".contains(kind.as_str()) || kind.is_empty() {
                return Err(PyTypeError::new_err(format!(
                    "simulate_many: {name} must be numbers (a float or an array of them), not an array of dtype {}",
                    dtype.str()?
                )));
            }
            arrays.push((*name, array));
        }
    }
    let shapes = || {
        arrays
            .iter()
            .map(|(name, a)| {
                format!(
                    "{name} {}",
                    a.getattr("shape")
                        .and_then(|s| s.str())
                        .map(|s| s.to_string())
                        .unwrap_or_default()
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let broadcast = numpy
        .call_method1("broadcast_arrays", PyTuple::new(py, arrays.iter().map(|(_, a)| a))?)
        .map_err(|_| {
            ProblemError::new_err(format!(
                "simulate_many: the arrays do not broadcast together: {}",
                shapes()
            ))
        })?;
    let shape: Vec<usize> = match arrays.is_empty() {
        true => Vec::new(),
        false => broadcast.get_item(0)?.getattr("shape")?.extract()?,
    };
    let count: usize = shape.iter().product();
    if count > MAX_ELEMENTS {
        return Err(ProblemError::new_err(format!(
            "simulate_many: {count} designs (shape {shape:?}) at once: at most {MAX_ELEMENTS}; call it on chunks"
        )));
    }
    let mut values: Vec<(&str, Vec<f64>)> = Vec::new();
    for (k, (name, _)) in arrays.iter().enumerate() {
        let b = broadcast.get_item(k)?;
        let flat = numpy
            .call_method1("ascontiguousarray", (b, numpy.getattr("float64")?))?
            .call_method0("ravel")?;
        let flat: PyReadonlyArray1<f64> = flat.extract()?;
        let mut copy = Vec::new();
        copy.try_reserve_exact(count)
            .map_err(|_| PyMemoryError::new_err(format!("simulate_many: no memory for {count} values of {name}")))?;
        copy.extend_from_slice(flat.as_slice()?);
        values.push((*name, copy));
    }
    let arguments = given
        .iter()
        .map(|(name, _)| Argument {
            values: values
                .iter()
                .position(|(n, _)| n == name)
                .map(|k| std::mem::take(&mut values[k].1)),
        })
        .collect();
    Ok((arguments, shape))
}

/// The design whose [`ARGUMENTS`] take `values`: a motor drive where its gains are given.
fn scenario_of(values: [Option<f64>; 14], damper: DamperPlacement) -> Scenario {
    let [mass, stiffness, damping_ratio, damping, drive_velocity, kinetic_force, mu, gravity, static_ratio, static_force, inertia, kp, ki, torque_limit] =
        values;
    let motor = inertia.is_some() || kp.is_some() || ki.is_some();
    Scenario {
        design: DesignSpec {
            system: SystemSpec {
                mass,
                stiffness,
                damping_ratio,
                damping,
                drive_velocity,
                damper: Some(damper),
                gravity,
                units: None,
            },
            friction: FrictionSpec {
                model: Some(FrictionModel::Stiction),
                kinetic_force,
                mu,
                static_ratio,
                static_force,
                ..Default::default()
            },
            drive: DriveSpec {
                model: motor.then_some(DriveModel::Motor),
                inertia,
                kp,
                ki,
                torque_limit,
            },
        },
        simulation: Default::default(),
    }
}

/// The design of element `i`; `arguments` are in the order of [`ARGUMENTS`].
fn scenario_at(arguments: &[Argument], damper: DamperPlacement, i: usize) -> Scenario {
    scenario_of(std::array::from_fn(|k| arguments[k].at(i)), damper)
}

/// What every design of the call shares when the corners of the box its
/// arguments span are valid ([`corners_prove_valid`], as for a sweep's grid):
/// then each design is built without checks.
fn proven_valid(arguments: &[Argument], damper: DamperPlacement, count: usize) -> Option<ProvenValid> {
    let given: Vec<usize> = (0..arguments.len())
        .filter(|&k| arguments[k].values.is_some())
        .collect();
    let axes: Vec<&[f64]> = given.iter().filter_map(|&k| arguments[k].values.as_deref()).collect();
    corners_prove_valid(&axes, count as u64, |values| {
        let mut all = [None; 14];
        for (&k, &v) in given.iter().zip(values) {
            all[k] = Some(v);
        }
        scenario_of(all, damper)
    })
}

/// The metrics of element `i`: built without checks where the call is proven
/// valid, else checked as a sweep checks each point.
fn metrics_at(
    arguments: &[Argument],
    damper: DamperPlacement,
    proven: Option<ProvenValid>,
    i: usize,
) -> Result<Metrics, Error> {
    let scenario = scenario_at(arguments, damper, i);
    match proven.and_then(|p| p.metrics(&scenario)) {
        Some(metrics) => metrics,
        None => {
            scenario.validate_for_simulation()?;
            scenario.metrics()
        }
    }
}

/// The metrics of the designs of `range` into `out`, in order (a buffer reused from
/// batch to batch: no allocation, and no page faults, per batch).
fn evaluate(
    workers: &Workers,
    arguments: &[Argument],
    damper: DamperPlacement,
    proven: Option<ProvenValid>,
    range: std::ops::Range<usize>,
    out: &mut Vec<Result<Metrics, Error>>,
) {
    workers.install(|| {
        range
            .into_par_iter()
            .map(cancel::carried(|i| metrics_at(arguments, damper, proven, i)))
            .collect_into_vec(out)
    });
}

/// The index of flat element `i` in an array of `shape`, as numpy writes it.
fn index_in(shape: &[usize], mut i: usize) -> String {
    if shape.len() <= 1 {
        return i.to_string();
    }
    let mut index = vec![0; shape.len()];
    for (k, &n) in shape.iter().enumerate().rev() {
        index[k] = i % n.max(1);
        i /= n.max(1);
    }
    format!(
        "({})",
        index.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")
    )
}

/// A `threads=` argument: `None` for all cores, else a whole number the workers accept.
pub fn threads_of(threads: Option<Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(threads) = threads else {
        return Ok(None);
    };
    let count = match threads.is_instance_of::<pyo3::types::PyBool>() {
        true => None,
        false => threads.extract::<i128>().ok(),
    };
    match count.and_then(|n| usize::try_from(n).ok()) {
        Some(n) if n >= 1 => Ok(Some(n)),
        _ => {
            // The workers' own message for a bad count, with the value as given.
            let value = crate::shown(&threads);
            Err(match Workers::new(Some(0)) {
                Err(Error::Input(e)) => ProblemError::new_err(InputError { value, ..e }.to_string()),
                _ => ProblemError::new_err(format!("threads = {value}: a whole number ≥ 1")),
            })
        }
    }
}

/// `stickslip.simulate_many`: every metric of every element.
pub fn simulate_many<'py>(
    py: Python<'py>,
    given: &[(&'static str, Option<Bound<'py, PyAny>>)],
    damper: &str,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let damper: DamperPlacement = serde_json::from_value(serde_json::Value::String(damper.to_string()))
        .map_err(|_| ProblemError::new_err(format!("simulate_many: damper = {damper:?}: drive or ground")))?;
    debug_assert!(given.iter().map(|(n, _)| *n).eq(ARGUMENTS));
    let motor = motor_given(
        &given
            .iter()
            .filter(|(_, v)| v.is_some())
            .map(|(n, _)| *n)
            .collect::<Vec<_>>(),
    )?;
    let (arguments, shape) = broadcast(py, given)?;
    let count: usize = shape.iter().product();
    let workers = Workers::new(threads).map_err(|e| ProblemError::new_err(e.to_string()))?;
    // Every metric, then the steady oscillation's as `simulate` gives them:
    // whether the motion settles to sliding is 1.0 or 0.0, NaN where undetermined;
    // then a motor drive's.
    let mut columns = metric_columns(METRIC_NAMES, 0);
    let extra = OSCILLATION_METRICS.len() + if motor { DRIVE_METRICS.len() } else { 0 };
    columns.extend((0..extra).map(|_| Column::Float(Vec::new())));
    for column in &mut columns {
        column.reserve(count)?;
    }
    // The designs in batches, without the GIL and under the call's cancellation
    // token: Ctrl-C stops a long call at the next batch (or numerical run).
    crate::interruptible(py, || {
        let proven = proven_valid(&arguments, damper, count);
        let mut done = Vec::new();
        for start in (0..count).step_by(BATCH) {
            cancel::check().map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
            let batch = start..(start + BATCH).min(count);
            evaluate(&workers, &arguments, damper, proven, batch, &mut done);
            let (metrics, further) = columns.split_at_mut(METRIC_NAMES.len());
            let (oscillation, drive) = further.split_at_mut(OSCILLATION_METRICS.len());
            for (k, m) in done.drain(..).enumerate() {
                let m = m.map_err(|e| {
                    let message = format!("simulate_many: element {}: {e}", index_in(&shape, start + k));
                    match e.is_input_error() {
                        true => ProblemError::new_err(message),
                        false => PyRuntimeError::new_err(message),
                    }
                })?;
                push_metrics(metrics, m.values());
                if let [Column::Float(amplitude), Column::Float(settles)] = oscillation {
                    amplitude.push(m.velocity_amplitude.unwrap_or(f64::NAN));
                    settles.push(m.steady_sliding.map_or(f64::NAN, |s| f64::from(u8::from(s))));
                }
                if let Some(d) = m.drive {
                    push_metrics(drive, d.values());
                }
            }
        }
        Ok(())
    })?;
    let drive_names = DRIVE_METRICS.iter().take(if motor { DRIVE_METRICS.len() } else { 0 });
    let names: Vec<String> = METRIC_NAMES
        .iter()
        .chain(OSCILLATION_METRICS.iter().chain(drive_names).map(|(n, _)| n))
        .map(|n| n.to_string())
        .collect();
    columns_dict(py, &names, columns, &shape)
}
