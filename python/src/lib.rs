//! The Python package `stickslip`: the library's commands on problems and on
//! numpy arrays. Each function answers as the command line does — the same
//! numbers, dictionaries whose keys are the JSON keys of `--format json`, and
//! errors whose message is the CLI's — because each goes through the same
//! library function (`stickslip::commands`, `stickslip::query`, `stickslip::report`).
//!
//! Errors: bad input raises `stickslip.ProblemError` (a `ValueError`), an
//! unreadable or unwritable file `OSError`, anything else `RuntimeError`; a
//! panic is caught at the boundary and raised as `RuntimeError`.

mod arrays;
mod files;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyUnicodeEncodeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use stickslip_core::commands::{self, advice, advice::Query, guideline, safe_region as regions};
use stickslip_core::error::Error;
use stickslip_core::model::friction::FrictionModel;
use stickslip_core::numerics::cancel::{self, Cancel};
use stickslip_core::problem::overrides::Override;
use stickslip_core::problem::spec::{read_capped, ProblemSpec, MAX_PROBLEM_FILE};
use stickslip_core::query;
use stickslip_core::report as render;

create_exception!(
    stickslip,
    ProblemError,
    PyValueError,
    "A problem, an argument or a file's content that is not valid; the message names the field, the value and the allowed range, as the command line prints it."
);

/// A problem: the text of a problem file, where it came from, and the
/// overrides applied to it (`set=` of `load`, `with_`), in order. It is
/// parsed again by each call, exactly as the command line parses a file with
/// its `--set` flags, so that errors read the same.
#[pyclass(module = "stickslip", frozen)]
#[derive(Clone)]
struct Problem {
    text: String,
    origin: String,
    base: PathBuf,
    overrides: Vec<Override>,
}

impl Problem {
    fn spec(&self) -> Result<ProblemSpec, Error> {
        ProblemSpec::parse(&self.text, &self.origin, &self.overrides)
    }

    /// The Python exception for `error`, with the CLI's message (in the file's units).
    fn error(&self, error: Error) -> PyErr {
        let error = ProblemSpec::units_of(&self.text, &self.overrides).speak_error(error);
        let message = commands::message(&error, &self.origin, &self.overrides);
        to_python(error, message)
    }

    /// `work` on the parsed problem, its errors raised with the CLI's message.
    fn with_spec<T>(&self, work: impl FnOnce(&ProblemSpec) -> Result<T, Error>) -> PyResult<T> {
        self.spec().and_then(|spec| work(&spec)).map_err(|e| self.error(e))
    }

    /// What makes two problems the same problem: text, origin, base and overrides as written.
    fn identity(&self) -> (&str, &str, &Path, Vec<&str>) {
        let set = self.overrides.iter().map(Override::written).collect();
        (&self.text, &self.origin, &self.base, set)
    }

    /// The problem with `overrides` appended, checked by parsing and, where
    /// this problem's design is valid, by validating the new one: an override
    /// that breaks the design is refused where it is given (`load`, `with_`),
    /// with the message a computation would raise. A problem whose design is
    /// not yet complete (completed by a later `with_`) is only parsed.
    fn overridden(&self, overrides: Vec<Override>) -> PyResult<Problem> {
        let designed = self.spec().is_ok_and(|spec| spec.validate().is_ok());
        let mut problem = self.clone();
        problem.overrides.extend(overrides);
        problem.with_spec(|spec| match designed {
            true => spec.validate().map(drop).map_err(Error::from),
            false => Ok(()),
        })?;
        Ok(problem)
    }
}

/// What a pickled [`Problem`] holds: its text, origin, base directory and overrides as written.
type Parts = (String, String, PathBuf, Vec<String>);

#[pymethods]
impl Problem {
    /// A problem from the text of a problem file (TOML); relative paths in it
    /// (a measurement's `file`) are taken from the current directory.
    #[staticmethod]
    fn from_toml(text: &Bound<'_, PyAny>) -> PyResult<Problem> {
        let text = text_of(text, "text")?;
        if text.len() as u64 > MAX_PROBLEM_FILE {
            return Err(ProblemError::new_err(format!(
                "problem text of {} bytes: at most {MAX_PROBLEM_FILE} bytes, as for a problem file",
                text.len()
            )));
        }
        let problem = Problem {
            text,
            origin: "<problem text>".into(),
            base: PathBuf::new(),
            overrides: Vec::new(),
        };
        problem.with_spec(|_| Ok(()))?;
        Ok(problem)
    }

    /// The problem as TOML text, with every override applied.
    fn to_toml(&self) -> PyResult<String> {
        self.with_spec(|spec| {
            toml::to_string(spec).map_err(|e| Error::Internal(format!("the problem does not serialise as TOML: {e}")))
        })
    }

    /// A copy with fields changed: `p.with_(**{"system.mass": 2.0})`.
    #[pyo3(signature = (**fields))]
    fn with_(&self, fields: Option<&Bound<'_, PyDict>>) -> PyResult<Problem> {
        self.overridden(overrides_of(fields)?)
    }

    /// Where the problem came from: its file, or `<problem text>`.
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }

    /// Pickling (a Problem sent to a Dask or multiprocessing worker): its text, origin,
    /// base directory and overrides as written.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Parts)> {
        let p = slf.get();
        let set = p.overrides.iter().map(|o| o.written().to_string()).collect();
        Ok((
            slf.getattr("_restore")?,
            (p.text.clone(), p.origin.clone(), p.base.clone(), set),
        ))
    }

    /// The inverse of `__reduce__`.
    #[staticmethod]
    fn _restore(text: String, origin: String, base: PathBuf, set: Vec<String>) -> PyResult<Problem> {
        let overrides = set
            .iter()
            .map(|s| {
                s.parse::<Override>()
                    .map(shown_in_python)
                    .map_err(|message: String| ProblemError::new_err(format!("{s}: {message}")))
            })
            .collect::<PyResult<_>>()?;
        Ok(Problem {
            text,
            origin,
            base,
            overrides,
        })
    }

    /// Problems are equal when they hold the same text, origin, base directory
    /// and overrides, in order: two `load`s of one file are equal.
    fn __eq__(&self, other: &Self) -> bool {
        self.identity() == other.identity()
    }

    /// The hash of what [`Problem::__eq__`] compares (a `Problem` is immutable).
    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut hasher = std::collections::hash_map::DefaultHasher::new();
        self.identity().hash(&mut hasher);
        hasher.finish()
    }

    fn __repr__(&self) -> String {
        let set: Vec<&str> = self.overrides.iter().map(Override::written).collect();
        if set.is_empty() {
            format!("Problem({:?})", self.origin)
        } else {
            format!("Problem({:?}, set={:?})", self.origin, set)
        }
    }
}

/// The exception for an error: `OSError` for a file, `ProblemError` for bad
/// input, `RuntimeError` otherwise.
fn to_python(error: Error, message: String) -> PyErr {
    match &error {
        Error::Io { source, path } | Error::Unreadable { source, path } => match source.raw_os_error() {
            // OSError(errno, text, filename) becomes FileNotFoundError, PermissionError, …
            Some(errno) => PyOSError::new_err((errno, message, path.display().to_string())),
            None => PyOSError::new_err(message),
        },
        e if e.is_input_error() => ProblemError::new_err(message),
        _ => PyRuntimeError::new_err(message),
    }
}

/// The exception for an error that names its own origin (an argument).
fn raised(error: Error) -> PyErr {
    let message = error.to_string();
    to_python(error, message)
}

/// `work`, with a panic raised as `RuntimeError` rather than crossing into Python.
fn guarded<T>(work: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(work)).unwrap_or_else(|panic| {
        let text = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(PyRuntimeError::new_err(format!(
            "internal error (please report it): {text}"
        )))
    })
}

/// How often a computation's caller looks for a signal (Ctrl-C) while it waits.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(20);

/// `work` without the GIL on a thread of its own, under a cancellation token
/// ([`cancel`], the library's one mechanism, as the server's time limit uses it),
/// while this thread waits for it and looks for a signal every [`SIGNAL_POLL`]:
/// on one (Ctrl-C), the token is cancelled, the computation stops at its next
/// check (a sweep's chunk, an advisor's round, the numerical engine's steps),
/// and the signal's exception (`KeyboardInterrupt`) is raised. A panic of
/// `work` goes on here, for [`guarded`].
fn interruptible<T: Send>(py: Python<'_>, work: impl FnOnce() -> PyResult<T> + Send) -> PyResult<T> {
    let token = Cancel::new();
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        let worker_token = token.clone();
        let worker = scope.spawn(move || {
            let result = catch_unwind(AssertUnwindSafe(|| cancel::scope(Some(&worker_token), work)));
            let _ = done_tx.send(());
            result
        });
        // A receiver is not Sync: the waits without the GIL take it through a lock.
        let done_rx = std::sync::Mutex::new(done_rx);
        let waited = || {
            done_rx
                .lock()
                .map_or(Ok(()), |rx| rx.recv_timeout(SIGNAL_POLL).map_err(drop))
        };
        let mut signal = None;
        while py.detach(waited).is_err() {
            if signal.is_none() {
                if let Err(e) = py.check_signals() {
                    token.cancel();
                    signal = Some(e);
                }
            }
        }
        let result = worker
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        signal.map_or(result, Err)
    })
}

/// `--set path=value` overrides from a dict of paths and Python values.
fn overrides_of(fields: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<Override>> {
    let Some(fields) = fields else {
        return Ok(Vec::new());
    };
    fields
        .iter()
        .map(|(path, value)| {
            let path = text_of(&path, "a parameter path")?;
            override_of(&path, to_toml(&value, &path)?)
        })
        .collect()
}

/// The error of a str argument `name` that no UTF-8 text can hold (a lone
/// surrogate such as "\ud800"): a `ProblemError` naming where, in place of
/// Python's `UnicodeEncodeError`; any other error as it is.
fn not_unicode(error: PyErr, value: &Bound<'_, PyAny>, name: &str) -> PyErr {
    let py = value.py();
    if !error.is_instance_of::<PyUnicodeEncodeError>(py) {
        return error;
    }
    let at = error
        .value(py)
        .getattr("start")
        .and_then(|s| s.extract::<usize>())
        .map(|i| format!(" at character {i}"))
        .unwrap_or_default();
    ProblemError::new_err(format!(
        "{name}: not Unicode text (a lone surrogate{at}, which no UTF-8 text or file holds)"
    ))
}

/// The str `value` (the argument `name`) as Rust text: a `TypeError` for
/// another type, a `ProblemError` for a str that is not Unicode text.
fn text_of(value: &Bound<'_, PyAny>, name: &str) -> PyResult<String> {
    if !value.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{name}: a str, not {}",
            shown(&value.get_type().into_any())
        )));
    }
    value.extract::<String>().map_err(|e| not_unicode(e, value, name))
}

/// A path argument `name` (a str or an `os.PathLike`), as `open()` takes it;
/// a str that is not Unicode text is a `ProblemError`.
fn path_of(value: &Bound<'_, PyAny>, name: &str) -> PyResult<PathBuf> {
    value.extract::<PathBuf>().map_err(|e| not_unicode(e, value, name))
}

/// Longest text of a Python value in a message: a repr beyond it is cut.
const LONGEST_SHOWN: usize = 60;

/// A Python value as a message shows it: its repr, an integer too long for
/// one in the shortest exponent form (`1e400`, not 401 digits), anything
/// else cut at [`LONGEST_SHOWN`] characters.
fn shown(value: &Bound<'_, PyAny>) -> String {
    let Ok(repr) = value.repr().map(|r| r.to_string()) else {
        // Python refuses to write an integer of more than 4300 digits.
        let bits = value.call_method0("bit_length").and_then(|b| b.extract::<f64>());
        return match bits {
            Ok(bits) => format!(
                "an integer of about {} digits",
                (bits * std::f64::consts::LOG10_2).ceil()
            ),
            Err(_) => "a value without a repr".to_string(),
        };
    };
    if repr.chars().count() <= LONGEST_SHOWN {
        return repr;
    }
    if value.is_instance_of::<pyo3::types::PyInt>() {
        let (sign, digits) = match repr.strip_prefix('-') {
            Some(digits) => ("-", digits),
            None => ("", repr.as_str()),
        };
        let kept = digits[1..4].trim_end_matches('0');
        let point = if kept.is_empty() { "" } else { "." };
        return format!("{sign}{}{point}{kept}e{}", &digits[..1], digits.len() - 1);
    }
    let cut: String = repr.chars().take(LONGEST_SHOWN).collect();
    format!("{cut}…")
}

/// The override `path=value`, named in messages as a Python caller wrote it.
fn override_of(path: &str, value: toml::Value) -> PyResult<Override> {
    if path.contains('=') || path.chars().any(char::is_whitespace) {
        return Err(ProblemError::new_err(format!(
            "{path:?}: not a parameter path such as system.mass (no `=`, no spaces)"
        )));
    }
    format!("{path}={value}")
        .parse::<Override>()
        .map(shown_in_python)
        .map_err(|message| ProblemError::new_err(format!("{}: {message}", python_entry(path, &value.to_string()))))
}

/// An override named as the dict entry a caller gives `set=` or `with_`:
/// `set={"system.mass": -1}`.
fn python_entry(path: &str, value: &str) -> String {
    format!("set={{{path:?}: {value}}}")
}

/// `o` named in messages as Python writes it.
fn shown_in_python(o: Override) -> Override {
    let shown = python_entry(o.path(), &o.value().to_string());
    o.shown_as(shown)
}

/// A Python value as a TOML value: numbers, booleans, strings and lists of
/// them; `path` names the parameter it is for in messages.
fn to_toml(value: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    if let Ok(b) = value.extract::<bool>() {
        if value.is_instance_of::<pyo3::types::PyBool>() {
            return Ok(toml::Value::Boolean(b));
        }
    }
    if value.is_instance_of::<pyo3::types::PyInt>() {
        if let Ok(i) = value.extract::<i64>() {
            return Ok(toml::Value::Integer(i));
        }
    }
    if let Ok(x) = value.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    if value.is_instance_of::<pyo3::types::PyInt>() {
        // Beyond a double (10**400): refused here, not read as an infinity the user did not write.
        return Err(ProblemError::new_err(format!(
            "{path} = {}: must be a number within a double's range (at most about 1.8e308 in size)",
            shown(value)
        )));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(text_of(value, path)?));
    }
    if let Ok(table) = value.cast::<PyDict>() {
        let mut out = toml::Table::new();
        for (k, v) in table.iter() {
            let key = text_of(&k, path)?;
            let inner = format!("{path}.{key}");
            out.insert(key, to_toml(&v, &inner)?);
        }
        return Ok(toml::Value::Table(out));
    }
    if let Ok(list) = value.cast::<PyList>() {
        return Ok(toml::Value::Array(
            list.iter()
                .enumerate()
                .map(|(i, v)| to_toml(&v, &format!("{path}[{i}]")))
                .collect::<PyResult<_>>()?,
        ));
    }
    Err(ProblemError::new_err(format!(
        "{path} = {}: not a number, a boolean, a string, or a list or dict of them",
        shown(value)
    )))
}

/// A JSON text as Python objects (`json.loads`).
fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// Read a problem file, with `set` applied as `--set` overrides in order.
#[pyfunction]
#[pyo3(signature = (path, set = None))]
fn load(py: Python<'_>, path: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyDict>>) -> PyResult<Problem> {
    let path = path_of(path, "path")?;
    guarded(|| {
        let origin = path.display().to_string();
        // Without the GIL: a path that blocks (a FIFO) holds up no other thread.
        let text = py.detach(|| read_capped(&path, MAX_PROBLEM_FILE)).map_err(|e| {
            let message = commands::message(&e, &origin, &[]);
            to_python(e, message)
        })?;
        let problem = Problem {
            text,
            origin,
            base: path.parent().unwrap_or(Path::new("")).to_path_buf(),
            overrides: Vec::new(),
        };
        problem.overridden(overrides_of(set)?)
    })
}

/// The metrics of the problem's design: `stickslip simulate --format json`.
#[pyfunction]
fn simulate<'py>(py: Python<'py>, problem: &Problem) -> PyResult<Bound<'py, PyAny>> {
    guarded(|| {
        let metrics = interruptible(py, || problem.with_spec(|spec| spec.validate()?.metrics()))?;
        from_json(py, &render::metrics_json(&metrics))
    })
}

/// The time series of `simulate --series`: arrays t, x, v, friction, mode
/// (`"stick"` or `"slip"`), and motor_speed, motor_torque for a motor drive,
/// one sample every `step` seconds (default the file's `simulation.output_step`)
/// plus every stick and break-away.
#[pyfunction]
#[pyo3(signature = (problem, step = None))]
fn series<'py>(py: Python<'py>, problem: &Problem, step: Option<f64>) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let problem = match step {
            // Named as the argument the caller gave, not as a field of the problem.
            Some(step) => problem.overridden(vec![override_of("simulation.output_step", toml::Value::Float(step))?
                .shown_as(format!("step={}", toml::Value::Float(step)))])?,
            None => problem.clone(),
        };
        let samples = interruptible(py, || {
            problem.with_spec(|spec| {
                let p = spec.validate()?;
                p.check_series_size()?;
                p.sample()
            })
        })?;
        arrays::series(py, &samples)
    })
}

/// Every point of the problem's `[sweep]` grid: a dict of arrays, one per
/// column of `stickslip sweep`'s CSV (the swept parameters as the file names
/// them, then the metrics, a motor drive's after them).
#[pyfunction]
#[pyo3(signature = (problem, threads = None))]
fn sweep<'py>(py: Python<'py>, problem: &Problem, threads: Option<Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let threads = arrays::threads_of(threads)?;
        let (names, columns) = interruptible(py, || {
            problem.with_spec(|spec| arrays::sweep_columns(spec, &problem.overrides, threads))
        })?;
        arrays::columns_dict(py, &names, columns, &[])
    })
}

/// The velocity margin v_min/u of the problem's design (`safe-region` prints it with the chart).
#[pyfunction]
fn margin(py: Python<'_>, problem: &Problem) -> PyResult<f64> {
    guarded(|| interruptible(py, || problem.with_spec(|spec| query::margin::margin(&spec.scenario()))))
}

/// An advisor query as `stickslip QUERY --format json`; `margin` in place of
/// the file's `design.margin` when given.
fn advise<'py>(py: Python<'py>, problem: &Problem, query: Query, margin: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
    guarded(|| {
        let json = interruptible(py, || {
            problem.with_spec(|spec| {
                spec.refuse_overrides_of_axes(&problem.overrides, &["envelope"])?;
                Ok(advice::advise(spec, query, margin, "margin")?.json())
            })
        })?;
        from_json(py, &json)
    })
}

/// The least damping that removes stick-slip over the envelope: `min-damping --format json`.
#[pyfunction]
#[pyo3(signature = (problem, margin = None))]
fn min_damping<'py>(py: Python<'py>, problem: &Problem, margin: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
    advise(py, problem, Query::MinDamping, margin)
}

/// The cheapest change of the `[[design.vary]]` parameters: `design --format json`.
#[pyfunction]
#[pyo3(signature = (problem, margin = None))]
fn design<'py>(py: Python<'py>, problem: &Problem, margin: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
    advise(py, problem, Query::Design, margin)
}

/// The probability of stick-slip under the problem's `[uncertainty]`, its
/// interval and sensitivity: `risk --format json`.
#[pyfunction]
fn risk<'py>(py: Python<'py>, problem: &Problem) -> PyResult<Bound<'py, PyAny>> {
    guarded(|| {
        let json = interruptible(py, || {
            problem.with_spec(|spec| Ok(commands::risk::risk(spec, &problem.overrides)?.json()))
        })?;
        from_json(py, &json)
    })
}

/// Safe intervals of one parameter (`x`), the boundary over two (`x`, `y`),
/// or the design on the universal chart (neither): `safe-region --format json`.
#[pyfunction]
#[pyo3(signature = (problem, x = None, y = None))]
fn safe_region<'py>(
    py: Python<'py>,
    problem: &Problem,
    x: Option<Bound<'py, PyAny>>,
    y: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let x = x.map(|x| text_of(&x, "x")).transpose()?;
    let y = y.map(|y| text_of(&y, "y")).transpose()?;
    guarded(|| {
        let json = interruptible(py, || {
            problem.with_spec(|spec| Ok(regions::safe_region(spec, x.as_deref(), y.as_deref(), ("x", "y"))?.json()))
        })?;
        from_json(py, &json)
    })
}

/// The design under several friction models (the first is the reference):
/// `compare --format json`. Without `models`, the file's model and every
/// other it has the keys for.
#[pyfunction]
#[pyo3(signature = (problem, models = None))]
fn compare<'py>(py: Python<'py>, problem: &Problem, models: Option<Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
    guarded(|| {
        let models: Option<Vec<FrictionModel>> = models.map(|m| models_of(&m)).transpose()?;
        if models.as_ref().is_some_and(Vec::is_empty) {
            return Err(ProblemError::new_err(
                "models = []: at least one friction model (stiction, stribeck, lugre); None for the file's own and every other it has the keys for",
            ));
        }
        if let Some(models) = &models {
            query::compare::refuse_repeated(models, "models").map_err(|e| raised(e.into()))?;
        }
        let json = interruptible(py, || {
            problem.with_spec(|spec| {
                let models = models.unwrap_or_else(|| query::compare::default_models(spec).0);
                Ok(render::comparison_json(
                    &query::compare::compare(spec, &models)?,
                    spec.units(),
                ))
            })
        })?;
        from_json(py, &json)
    })
}

/// The `models=` argument: a list (or tuple) of model names. A str alone is
/// refused rather than read as a sequence of letters.
fn models_of(models: &Bound<'_, PyAny>) -> PyResult<Vec<FrictionModel>> {
    let names: Vec<&str> = FrictionModel::ALL.iter().map(|m| m.name()).collect();
    let not_a_list = || {
        ProblemError::new_err(format!(
            "models = {}: a list of friction model names ({}), e.g. [\"stiction\"]",
            shown(models),
            names.join(", ")
        ))
    };
    if models.is_instance_of::<PyString>() {
        return Err(not_a_list());
    }
    let items: Vec<Bound<'_, PyAny>> = match (models.cast::<PyList>(), models.cast::<pyo3::types::PyTuple>()) {
        (Ok(list), _) => list.iter().collect(),
        (_, Ok(tuple)) => tuple.iter().collect(),
        _ => return Err(not_a_list()),
    };
    items
        .iter()
        .map(|item| {
            if !item.is_instance_of::<PyString>() {
                return Err(ProblemError::new_err(format!(
                    "models: {} is not a friction model ({})",
                    shown(item),
                    names.join(", ")
                )));
            }
            text_of(item, "models")?
                .parse()
                .map_err(|message: String| ProblemError::new_err(format!("models: {message}")))
        })
        .collect()
}

/// Write the guideline report (report.html, report.md and the figures) into
/// the directory `out`, as `stickslip report FILE --out OUT` does; returns the
/// paths written.
#[pyfunction]
#[pyo3(signature = (problem, out = None))]
fn report(py: Python<'_>, problem: &Problem, out: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let out = match out {
        Some(out) => path_of(out, "out")?,
        None => PathBuf::from("report"),
    };
    guarded(|| {
        files::refuse_empty(&out).map_err(raised)?;
        let command = guideline::command_line(&problem.origin, &problem.overrides, &out);
        interruptible(py, || {
            problem.with_spec(|spec| {
                spec.refuse_overrides_of_axes(&problem.overrides, &["envelope"])?;
                let report = guideline::report(spec, &command)?;
                files::write_into(&out, report.files())
            })
        })
    })
}

/// Fit the model to the problem's `[measurement]`: `identify --format json`.
/// With `then="min-damping"` or `"design"`, that query on the identified model
/// too (`{"identify": …, "min_damping": …}`); with `out`, identified.toml and
/// (for a time record) fit.csv and fit.svg written there. With `models` (or
/// the file's `identify.models`) each friction model fitted to a friction
/// record and compared, as `identify --models`.
#[pyfunction]
#[pyo3(signature = (problem, then = None, out = None, models = None))]
fn identify<'py>(
    py: Python<'py>,
    problem: &Problem,
    then: Option<Bound<'py, PyAny>>,
    out: Option<Bound<'py, PyAny>>,
    models: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyAny>> {
    let then = then.map(|t| text_of(&t, "then")).transpose()?;
    let out = out.map(|o| path_of(&o, "out")).transpose()?;
    let models: Option<Vec<stickslip_core::model::friction::FrictionModel>> = models
        .map(|names| {
            names
                .iter()
                .map(|n| {
                    n.parse()
                        .map_err(|message: String| ProblemError::new_err(format!("models: {message}")))
                })
                .collect::<PyResult<_>>()
        })
        .transpose()?;
    guarded(|| {
        let query: Option<Query> = then
            .as_deref()
            .map(|name| {
                name.parse()
                    .map_err(|message: String| ProblemError::new_err(format!("then: {message}")))
            })
            .transpose()?;
        if let Some(dir) = &out {
            files::refuse_empty(dir).map_err(raised)?;
        }
        let json = interruptible(py, || {
            problem.with_spec(|spec| {
                if let Some(models) = stickslip_core::identify::models::asked_models(spec, models.as_deref()) {
                    let comparison = stickslip_core::identify::identify_models(spec, &problem.base, &models)?;
                    let follow_up = match query {
                        Some(q) => Some((
                            q,
                            commands::identify::then_recommended(&comparison, q)
                                .map_err(|e| Error::NoAnswer(format!("then={:?}: {e}", q.name())))?,
                        )),
                        None => None,
                    };
                    if let Some(dir) = &out {
                        let written =
                            commands::identify::comparison_files(spec, &problem.base, &comparison, &problem.origin)?;
                        if !written.is_empty() {
                            files::write_into(dir, written)?;
                        }
                    }
                    return Ok(commands::identify::comparison_json(
                        &comparison,
                        follow_up.as_ref().map(|(q, a)| (*q, a)),
                    ));
                }
                let answer = stickslip_core::identify::identify(spec, &problem.base)?;
                let follow_up = match query {
                    Some(q) => Some((
                        q,
                        commands::identify::then(&answer, q)
                            .map_err(|e| Error::NoAnswer(format!("then={:?}: {e}", q.name())))?,
                    )),
                    None => None,
                };
                if let Some(dir) = &out {
                    let written = commands::identify::files(spec, &problem.base, &answer, &problem.origin)?;
                    if !written.is_empty() {
                        files::write_into(dir, written)?;
                    }
                }
                Ok(commands::identify::json(
                    &answer,
                    follow_up.as_ref().map(|(q, a)| (*q, a)),
                ))
            })
        })?;
        from_json(py, &json)
    })
}

/// The metrics of many stiction designs at once, from numpy arrays (or
/// scalars) of the design parameters broadcast together, driven by a motor
/// where its parameters are given; see `stickslip.pyi`.
#[pyfunction]
#[pyo3(signature = (*, mass = None, stiffness = None, damping_ratio = None, damping = None,
    drive_velocity = None, kinetic_force = None, mu = None, gravity = None, static_ratio = None,
    static_force = None, drive_inertia = None, drive_kp = None, drive_ki = None, drive_torque_limit = None,
    damper = None, threads = None))]
#[allow(clippy::too_many_arguments)]
fn simulate_many<'py>(
    py: Python<'py>,
    mass: Option<Bound<'py, PyAny>>,
    stiffness: Option<Bound<'py, PyAny>>,
    damping_ratio: Option<Bound<'py, PyAny>>,
    damping: Option<Bound<'py, PyAny>>,
    drive_velocity: Option<Bound<'py, PyAny>>,
    kinetic_force: Option<Bound<'py, PyAny>>,
    mu: Option<Bound<'py, PyAny>>,
    gravity: Option<Bound<'py, PyAny>>,
    static_ratio: Option<Bound<'py, PyAny>>,
    static_force: Option<Bound<'py, PyAny>>,
    drive_inertia: Option<Bound<'py, PyAny>>,
    drive_kp: Option<Bound<'py, PyAny>>,
    drive_ki: Option<Bound<'py, PyAny>>,
    drive_torque_limit: Option<Bound<'py, PyAny>>,
    damper: Option<Bound<'py, PyAny>>,
    threads: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let damper = match damper {
        Some(d) => text_of(&d, "damper")?,
        None => "drive".to_string(),
    };
    guarded(|| {
        let threads = arrays::threads_of(threads)?;
        let given = [
            ("mass", mass),
            ("stiffness", stiffness),
            ("damping_ratio", damping_ratio),
            ("damping", damping),
            ("drive_velocity", drive_velocity),
            ("kinetic_force", kinetic_force),
            ("mu", mu),
            ("gravity", gravity),
            ("static_ratio", static_ratio),
            ("static_force", static_force),
            ("drive_inertia", drive_inertia),
            ("drive_kp", drive_kp),
            ("drive_ki", drive_ki),
            ("drive_torque_limit", drive_torque_limit),
        ];
        arrays::simulate_many(py, &given, &damper, threads)
    })
}

/// The package: `import stickslip as ss`.
#[pymodule]
fn stickslip(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ProblemError", m.py().get_type::<ProblemError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Problem>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(series, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(margin, m)?)?;
    m.add_function(wrap_pyfunction!(min_damping, m)?)?;
    m.add_function(wrap_pyfunction!(design, m)?)?;
    m.add_function(wrap_pyfunction!(risk, m)?)?;
    m.add_function(wrap_pyfunction!(safe_region, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    Ok(())
}
