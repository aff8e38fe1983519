//! Measurements that `stickslip identify` fits a model to, as `[measurement]`
//! names them: a time record of a stick-slip motion, a friction curve (the
//! steady friction force at constant velocities) or a summary of the cycle.
//!
//! Files are CSV with a header row, read by column name; blank lines and
//! lines starting with `#` are skipped. Cells are separated by commas, tabs
//! or semicolons: `measurement.delimiter`, else detected from the header line
//! ([`Delimiter::detect`]). Every error names the file, the row (its line
//! number in the file) and the column.

use std::path::{Path, PathBuf};

use crate::error::{Error, InputError};
pub use crate::problem::spec::Delimiter;
use crate::problem::spec::{read_capped, DriveRole, MeasurementSpec};

/// The largest measurement file read (a bound on memory for a wrong path).
pub const MAX_MEASUREMENT_FILE: u64 = 256 << 20;

/// Fewest samples a record or curve may have.
pub const MIN_SAMPLES: usize = 20;

/// What a column of a time record measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalKind {
    /// The force in the spring `k (y − x)` (N).
    SpringForce,
    /// The block's position `x` (m).
    Position,
    /// The driver's position `y` (m).
    DrivePosition,
}

impl SignalKind {
    /// Its key in `[measurement]` and in output.
    pub fn key(self) -> &'static str {
        match self {
            SignalKind::SpringForce => "spring_force",
            SignalKind::Position => "position",
            SignalKind::DrivePosition => "drive_position",
        }
    }

    /// Its SI unit.
    pub fn unit(self) -> &'static str {
        match self {
            SignalKind::SpringForce => "N",
            _ => "m",
        }
    }
}

/// One measured signal of a time record.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    /// What it measures.
    pub kind: SignalKind,
    /// Its column's name in the file.
    pub column: String,
    /// One value per sample.
    pub values: Vec<f64>,
}

/// A measured time record.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeRecord {
    /// The file it was read from.
    pub file: PathBuf,
    /// Sample times (s), strictly increasing, not necessarily uniform.
    pub time: Vec<f64>,
    /// The measured signals, in the order spring force, position, drive position.
    pub signals: Vec<Signal>,
    /// True when only `position` is given: the record then starts with the spring
    /// relaxed and the drive starting at t = 0, so model and record share their time.
    pub relaxed_start: bool,
    /// The measured drive that moves the model, when the record gives one as an input
    /// (`drive_velocity`, or `drive_position` with `drive = "input"`); it is then not
    /// among `signals`.
    pub drive: Option<MeasuredDrive>,
    /// How its cells were separated.
    pub delimiter: Delimiter,
}

/// What a record's measured drive input gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveInput {
    /// Its velocity `ẏ` (m/s), `measurement.drive_velocity`.
    Velocity,
    /// Its position `y` (m), `measurement.drive_position` with `drive = "input"`.
    Position,
}

impl DriveInput {
    /// Its key in `[measurement]`.
    pub fn key(self) -> &'static str {
        match self {
            DriveInput::Velocity => "drive_velocity",
            DriveInput::Position => "drive_position",
        }
    }
}

/// A record's measured drive, an input of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredDrive {
    /// Velocity or position.
    pub kind: DriveInput,
    /// Its column's name in the file.
    pub column: String,
    /// One value per sample.
    pub values: Vec<f64>,
}

/// A measured friction curve: the steady friction force at constant velocities.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionCurve {
    /// The file it was read from.
    pub file: PathBuf,
    /// Sliding velocities (m/s), either sign.
    pub velocity: Vec<f64>,
    /// The friction force at each velocity (N), with the velocity's sign.
    pub friction_force: Vec<f64>,
    /// Measured break-away forces (N), when the file has such a column
    /// (cells may be empty; only the non-empty ones are kept).
    pub breakaway_force: Option<Vec<f64>>,
    /// The normal force over the load the friction law's forces are given at, per
    /// point: a friction record's sliding samples under a measured normal force;
    /// `None` for a curve measured at one load.
    pub load: Option<Vec<f64>>,
    /// How its cells were separated.
    pub delimiter: Delimiter,
}

/// How a friction record measures the sliding body's motion.
#[derive(Debug, Clone, PartialEq)]
pub enum MeasuredMotion {
    /// Its position (m): the velocity is its derivative. Only differences of
    /// positions enter, so no offset is removed or fitted.
    Position(Vec<f64>),
    /// Its velocity (m/s).
    Velocity(Vec<f64>),
}

/// A friction record: the measured friction force beside the sliding body's
/// measured motion, at times.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionRecord {
    /// The file it was read from.
    pub file: PathBuf,
    /// Sample times (s), strictly increasing.
    pub time: Vec<f64>,
    /// The body's position or velocity.
    pub motion: MeasuredMotion,
    /// The friction force (N), with the velocity's sign.
    pub friction_force: Vec<f64>,
    /// The normal force (N) at each sample, when measured: every one > 0.
    pub normal_force: Option<Vec<f64>>,
    /// `measurement.velocity_window` (odd, ≥ 3).
    pub velocity_window: usize,
    /// `measurement.stuck_velocity`, when given (m/s).
    pub stuck_velocity: Option<f64>,
    /// The column keys scaled on reading, with their factors.
    pub scaled: Vec<(String, f64)>,
    /// Each sample's line in the file.
    pub lines: Vec<usize>,
    /// `(key, column name)` of each column read.
    pub columns: Vec<(String, String)>,
    /// How its cells were separated.
    pub delimiter: Delimiter,
}

/// A summary of the measured cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleSummary {
    /// Period of the stick-slip cycle (s).
    pub period: f64,
    /// Sticking time per cycle (s).
    pub sticking_time: f64,
    /// Peak sliding velocity (m/s), when measured.
    pub peak_velocity: Option<f64>,
}

/// One of the three kinds of measurement.
#[derive(Debug, Clone, PartialEq)]
pub enum Measurement {
    /// A time record.
    Record(TimeRecord),
    /// A friction curve.
    Curve(FrictionCurve),
    /// A summary of the cycle.
    Summary(CycleSummary),
    /// A friction record.
    Friction(FrictionRecord),
}

const RECORD_COLUMNS: [&str; 5] = ["time", "position", "spring_force", "drive_position", "drive_velocity"];
const CURVE_COLUMNS: [&str; 3] = ["velocity", "friction_force", "breakaway_force"];
const SUMMARY_KEYS: [&str; 3] = ["period", "sticking_time", "peak_velocity"];
/// The column keys scaled on reading, with their factors.
type Scaled = Vec<(String, f64)>;

/// The keys only a friction record reads.
const FRICTION_RECORD_KEYS: [&str; 3] = ["normal_force", "velocity_window", "stuck_velocity"];

impl MeasurementSpec {
    fn column(&self, key: &str) -> Option<&str> {
        match key {
            "time" => self.time.as_deref(),
            "position" => self.position.as_deref(),
            "spring_force" => self.spring_force.as_deref(),
            "drive_position" => self.drive_position.as_deref(),
            "drive_velocity" => self.drive_velocity.as_deref(),
            "velocity" => self.velocity.as_deref(),
            "friction_force" => self.friction_force.as_deref(),
            "breakaway_force" => self.breakaway_force.as_deref(),
            "normal_force" => self.normal_force.as_deref(),
            _ => None,
        }
    }

    fn friction_key_given(&self, key: &str) -> bool {
        match key {
            "velocity_window" => self.velocity_window.is_some(),
            "stuck_velocity" => self.stuck_velocity.is_some(),
            _ => self.column(key).is_some(),
        }
    }

    /// The columns `wanted` (`(key, column name)`) of `table`, each multiplied by its
    /// `scale` factor; a factor for a key not read, or not finite and ≠ 0, is refused.
    fn scaled_columns(&self, table: &Table, wanted: &[(&str, &str)]) -> Result<(Vec<Vec<f64>>, Scaled), Error> {
        let scale = self.checked_scale(wanted.iter().map(|w| w.0))?;
        let mut columns = table.columns(wanted)?;
        for ((key, _), values) in wanted.iter().zip(&mut columns) {
            if let Some((_, factor)) = scale.iter().find(|(k, _)| k == key) {
                values.iter_mut().for_each(|v| *v *= factor);
                refuse_unphysical(key, *factor, values)?;
            }
        }
        Ok((columns, scale))
    }

    /// `scale` by linear column key, checked against the keys this measurement reads
    /// (a rotary file may name them as rotary columns: `angle`, `friction_torque`).
    fn checked_scale<'a>(&self, read: impl Iterator<Item = &'a str> + Clone) -> Result<Vec<(String, f64)>, InputError> {
        let Some(scale) = &self.scale else {
            return Ok(Vec::new());
        };
        let rotary = |key: &str| {
            let path = format!("measurement.{key}");
            crate::model::units::Units::Rotary
                .path(&path)
                .strip_prefix("measurement.")
                .unwrap_or(key)
                .to_string()
        };
        let mut out: Vec<(String, f64)> = Vec::new();
        for (written, &factor) in scale {
            let field = format!("measurement.scale.{written}");
            let Some(key) = read.clone().find(|k| k == written || rotary(k) == *written) else {
                let keys: Vec<&str> = read.clone().collect();
                return Err(InputError::new(
                    field,
                    factor,
                    format!(
                        "absent: a factor for a column this measurement reads ({})",
                        keys.join(", ")
                    ),
                ));
            };
            if !(factor.is_finite() && factor != 0.0) {
                return Err(InputError::new(
                    field,
                    factor,
                    "a finite number ≠ 0 (the column's values are multiplied by it)",
                ));
            }
            if out.iter().any(|(k, _)| k == key) {
                return Err(InputError::new(
                    field,
                    factor,
                    format!("absent: the column {key} has a factor already (under its other name)"),
                ));
            }
            out.push((key.to_string(), factor));
        }
        Ok(out)
    }

    fn summary_value(&self, key: &str) -> Option<f64> {
        match key {
            "period" => self.period,
            "sticking_time" => self.sticking_time,
            "peak_velocity" => self.peak_velocity,
            _ => None,
        }
    }
}

/// Largest magnitude a scaled column may reach, and smallest non-zero one: beyond,
/// it is no quantity in SI units (and its squares overflow or vanish).
const SCALED_RANGE: (f64, f64) = (1e-100, 1e100);

/// A column scaled out of [`SCALED_RANGE`] is refused by its factor.
fn refuse_unphysical(key: &str, factor: f64, values: &[f64]) -> Result<(), InputError> {
    let largest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if largest.is_finite() && (largest == 0.0 || (SCALED_RANGE.0..=SCALED_RANGE.1).contains(&largest)) {
        return Ok(());
    }
    Err(InputError::new(
        format!("measurement.scale.{key}"),
        factor,
        format!(
            "a factor that leaves the column within {:e} to {:e} in size (in SI units); it makes its largest value {}",
            SCALED_RANGE.0,
            SCALED_RANGE.1,
            crate::numerics::format::format_significant(largest, 3)
        ),
    ))
}

/// `measurement.KEY` is given where it does not belong.
fn misplaced(key: &str, why: &str) -> InputError {
    InputError::new(format!("measurement.{key}"), "given", format!("absent: {why}"))
}

impl Measurement {
    /// Read the measurement `spec` describes; a file is found relative to `base` (the
    /// problem file's folder).
    pub fn read(spec: &MeasurementSpec, base: &Path) -> Result<Measurement, Error> {
        if spec.drive.is_some() && (spec.file.is_none() || spec.time.is_none()) {
            return Err(misplaced("drive", "a measured drive is an input of a time record (with `time`)").into());
        }
        let Some(file) = &spec.file else {
            if spec.delimiter.is_some() || spec.scale.is_some() {
                let key = if spec.delimiter.is_some() { "delimiter" } else { "scale" };
                return Err(misplaced(key, "a summary of the cycle has no file").into());
            }
            if let Some(key) = FRICTION_RECORD_KEYS.iter().find(|k| spec.friction_key_given(k)) {
                return Err(misplaced(key, "a summary of the cycle has no file").into());
            }
            return Self::summary(spec).map(Measurement::Summary).map_err(Error::from);
        };
        if let Some(key) = SUMMARY_KEYS.iter().find(|k| spec.summary_value(k).is_some()) {
            return Err(misplaced(
                key,
                "a summary of the cycle has no file; a file's cycle is measured from it",
            )
            .into());
        }
        let path = base.join(file);
        if spec.time.is_some() && spec.friction_force.is_some() {
            if spec.drive.is_some() {
                return Err(misplaced("drive", "a friction record has no drive: the body's motion is measured").into());
            }
            let foreign = ["spring_force", "drive_position", "drive_velocity", "breakaway_force"];
            if let Some(key) = foreign.iter().find(|k| spec.column(k).is_some()) {
                return Err(misplaced(
                    key,
                    "a friction record (time with friction_force) is the friction beside the body's motion: its \
                     columns are time, friction_force, position or velocity, and normal_force",
                )
                .into());
            }
            return Self::friction_record(spec, path).map(Measurement::Friction);
        }
        if let Some(key) = FRICTION_RECORD_KEYS.iter().find(|k| spec.friction_key_given(k)) {
            return Err(misplaced(key, "only a friction record (time with friction_force) reads it").into());
        }
        if spec.time.is_some() {
            if let Some(key) = CURVE_COLUMNS.iter().find(|k| spec.column(k).is_some()) {
                return Err(misplaced(
                    key,
                    "a time record (with `time`) is fitted by its motion, not as a friction curve",
                )
                .into());
            }
            Self::record(spec, path).map(Measurement::Record)
        } else if spec.velocity.is_some() || spec.friction_force.is_some() {
            if let Some(key) = RECORD_COLUMNS.iter().find(|k| spec.column(k).is_some()) {
                return Err(misplaced(key, "a friction curve (with `velocity`) has no time signals").into());
            }
            Self::curve(spec, path).map(Measurement::Curve)
        } else {
            Err(InputError::new(
                "measurement.time",
                "missing",
                "the time column of a record (with spring_force and/or position), or velocity and friction_force columns of a friction curve",
            )
            .into())
        }
    }

    fn summary(spec: &MeasurementSpec) -> Result<CycleSummary, InputError> {
        if let Some(key) = RECORD_COLUMNS
            .iter()
            .chain(&CURVE_COLUMNS)
            .find(|k| spec.column(k).is_some())
        {
            return Err(InputError::new(
                format!("measurement.{key}"),
                "given",
                "absent without measurement.file (or name the file the column is in)",
            ));
        }
        let positive = |key: &str, value: Option<f64>| -> Result<Option<f64>, InputError> {
            match value {
                Some(v) if !(v.is_finite() && v > 0.0) => Err(InputError::new(
                    format!("measurement.{key}"),
                    crate::numerics::format::format_shortest(v),
                    format!(
                        "a finite number > 0 ({})",
                        if key == "peak_velocity" { "m/s" } else { "s" }
                    ),
                )),
                v => Ok(v),
            }
        };
        let missing = |key: &str| {
            InputError::new(
                format!("measurement.{key}"),
                "missing",
                "a number > 0 (s): a summary of the cycle gives period and sticking_time (or name a measurement.file)",
            )
        };
        let period = positive("period", spec.period)?.ok_or_else(|| missing("period"))?;
        let sticking_time = positive("sticking_time", spec.sticking_time)?.ok_or_else(|| missing("sticking_time"))?;
        let peak_velocity = positive("peak_velocity", spec.peak_velocity)?;
        Ok(CycleSummary {
            period,
            sticking_time,
            peak_velocity,
        })
    }

    fn record(spec: &MeasurementSpec, path: PathBuf) -> Result<TimeRecord, Error> {
        let input = Self::drive_input(spec)?;
        let kinds = [SignalKind::SpringForce, SignalKind::Position, SignalKind::DrivePosition];
        let given: Vec<SignalKind> = kinds
            .into_iter()
            .filter(|k| spec.column(k.key()).is_some())
            .filter(|k| !(input == Some(DriveInput::Position) && *k == SignalKind::DrivePosition))
            .collect();
        if given.is_empty() {
            return Err(InputError::new(
                "measurement.spring_force",
                "missing",
                if input.is_some() {
                    "a column name: the measured drive moves the model, and spring_force or position shows how the \
                     block follows"
                } else {
                    "a column name: a record needs spring_force, or position (with or without drive_position)"
                },
            )
            .into());
        }
        if given == [SignalKind::DrivePosition] {
            return Err(InputError::new(
                "measurement.position",
                "missing",
                "a column name: the drive's position alone says nothing of the block (give position or spring_force too)",
            )
            .into());
        }
        if input == Some(DriveInput::Velocity) && given == [SignalKind::Position] {
            return Err(InputError::new(
                "measurement.spring_force",
                "missing",
                "a column name: a drive measured by its velocity has no zero shared with the block's position, so \
                 position alone leaves the friction level unknown (give spring_force, or the drive's position with \
                 measurement.drive = \"input\")",
            )
            .into());
        }
        let mut wanted = vec![("time", spec.time.as_deref().unwrap_or_default())];
        wanted.extend(
            given
                .iter()
                .map(|k| (k.key(), spec.column(k.key()).unwrap_or_default())),
        );
        if let Some(kind) = input {
            wanted.push((kind.key(), spec.column(kind.key()).unwrap_or_default()));
        }
        let table = Table::read(&path, spec.delimiter)?;
        let (mut columns, _) = spec.scaled_columns(&table, &wanted)?;
        let time = columns.remove(0);
        table.refuse_unordered_time(wanted[0].1, &time)?;
        // A drive at constant speed is a drive all the same: only the fitted signals must vary.
        let drive = input.map(|kind| MeasuredDrive {
            kind,
            column: spec.column(kind.key()).unwrap_or_default().to_string(),
            values: columns.pop().unwrap_or_default(),
        });
        for (&(_, column), values) in wanted[1..].iter().zip(&columns) {
            table.refuse_uninformative(column, values)?;
        }
        let signals = given
            .iter()
            .zip(columns)
            .map(|(&kind, values)| Signal {
                kind,
                column: spec.column(kind.key()).unwrap_or_default().to_string(),
                values,
            })
            .collect();
        Ok(TimeRecord {
            file: path,
            time,
            signals,
            relaxed_start: drive.is_none() && given == [SignalKind::Position],
            drive,
            delimiter: table.delimiter,
        })
    }

    /// The record's measured drive input, if it names one: `drive_velocity`, or
    /// `drive_position` with `drive = "input"` (not both).
    fn drive_input(spec: &MeasurementSpec) -> Result<Option<DriveInput>, InputError> {
        if let Some(role) = spec.drive {
            if spec.drive_position.is_none() {
                return Err(InputError::new(
                    "measurement.drive",
                    format!("\"{}\"", if role == DriveRole::Input { "input" } else { "signal" }),
                    "absent without measurement.drive_position: it says what the drive's position column is (a \
                     drive measured by its velocity, measurement.drive_velocity, is always the input)",
                ));
            }
        }
        match (spec.drive_velocity.is_some(), spec.drive.unwrap_or_default()) {
            (true, _) if spec.drive_position.is_some() => Err(InputError::new(
                "measurement.drive_position",
                "given",
                "absent with measurement.drive_velocity: one measured drive moves the model (its velocity, or its \
                 position with measurement.drive = \"input\")",
            )),
            (true, _) => Ok(Some(DriveInput::Velocity)),
            (false, DriveRole::Input) => Ok(Some(DriveInput::Position)),
            (false, DriveRole::Signal) => Ok(None),
        }
    }

    fn curve(spec: &MeasurementSpec, path: PathBuf) -> Result<FrictionCurve, Error> {
        let name = |key: &str| {
            spec.column(key).ok_or_else(|| {
                InputError::new(
                    format!("measurement.{key}"),
                    "missing",
                    "a column name: a friction curve needs velocity and friction_force",
                )
            })
        };
        let wanted = [
            ("velocity", name("velocity")?),
            ("friction_force", name("friction_force")?),
        ];
        let table = Table::read(&path, spec.delimiter)?;
        let read = ["velocity", "friction_force", "breakaway_force"];
        let scale = spec.checked_scale(read[..2 + usize::from(spec.breakaway_force.is_some())].iter().copied())?;
        let (mut columns, _) = spec.scaled_columns(&table, &wanted)?;
        let friction_force = columns.pop().unwrap_or_default();
        let velocity = columns.pop().unwrap_or_default();
        let breakaway_force = match spec.breakaway_force.as_deref() {
            Some(column) => {
                let factor = scale.iter().find(|(k, _)| k == "breakaway_force").map_or(1.0, |s| s.1);
                let values = table.optional_column("breakaway_force", column)?;
                Some(values.into_iter().map(|v| v * factor).collect())
            }
            None => None,
        };
        Ok(FrictionCurve {
            file: path,
            velocity,
            friction_force,
            breakaway_force,
            load: None,
            delimiter: table.delimiter,
        })
    }
}

impl Measurement {
    fn friction_record(spec: &MeasurementSpec, path: PathBuf) -> Result<FrictionRecord, Error> {
        let motion_key = match (spec.position.is_some(), spec.velocity.is_some()) {
            (true, false) => "position",
            (false, true) => "velocity",
            (both, _) => {
                return Err(InputError::new(
                    if both {
                        "measurement.velocity"
                    } else {
                        "measurement.position"
                    },
                    if both { "given with position" } else { "missing" },
                    "one column of the sliding body's motion: position (its velocity then by a stated \
                     differentiation) or velocity",
                )
                .into())
            }
        };
        let window = match spec.velocity_window {
            None => 3,
            Some(w) if w >= 3 && w % 2 == 1 && w <= 10001 => w as usize,
            Some(w) => {
                return Err(InputError::new(
                    "measurement.velocity_window",
                    w,
                    "an odd whole number of samples from 3 to 10001 (3: central differences)",
                )
                .into())
            }
        };
        if spec.velocity_window.is_some() && motion_key == "velocity" {
            return Err(misplaced(
                "velocity_window",
                "the velocity is measured, not taken from the position",
            )
            .into());
        }
        if let Some(v) = spec.stuck_velocity.filter(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(InputError::new("measurement.stuck_velocity", v, "a finite speed > 0 (m/s)").into());
        }
        let mut wanted = vec![
            ("time", spec.time.as_deref().unwrap_or_default()),
            (motion_key, spec.column(motion_key).unwrap_or_default()),
            ("friction_force", spec.friction_force.as_deref().unwrap_or_default()),
        ];
        if let Some(column) = spec.normal_force.as_deref() {
            wanted.push(("normal_force", column));
        }
        let table = Table::read(&path, spec.delimiter)?;
        let (mut columns, scaled) = spec.scaled_columns(&table, &wanted)?;
        table.refuse_unordered_time(wanted[0].1, &columns[0])?;
        table.refuse_uninformative(wanted[1].1, &columns[1])?;
        table.refuse_uninformative(wanted[2].1, &columns[2])?;
        let normal_force = (columns.len() == 4).then(|| columns.remove(3));
        let friction_force = columns.remove(2);
        let motion = match (motion_key, columns.remove(1)) {
            ("position", values) => MeasuredMotion::Position(values),
            (_, values) => MeasuredMotion::Velocity(values),
        };
        Ok(FrictionRecord {
            file: path,
            time: columns.remove(0),
            motion,
            friction_force,
            normal_force,
            velocity_window: window,
            stuck_velocity: spec.stuck_velocity,
            scaled,
            lines: table.rows.iter().map(|r| r.line).collect(),
            columns: wanted.iter().map(|(k, c)| (k.to_string(), c.to_string())).collect(),
            delimiter: table.delimiter,
        })
    }
}

impl FrictionRecord {
    /// The error for sample `i` of the column read as `key`: its file, row and column.
    pub fn bad_sample(&self, i: usize, key: &str, value: f64, allowed: &str) -> Error {
        let column = self
            .columns
            .iter()
            .find(|(k, _)| k == key)
            .map_or(key, |(_, c)| c.as_str());
        Error::Syntax {
            origin: self.file.display().to_string(),
            message: format!(
                "row {}, column \"{column}\" = {}: must be {allowed}",
                self.lines.get(i).copied().unwrap_or(0),
                crate::numerics::format::format_shortest(value)
            ),
        }
    }
}

/// How many times a column's own magnitude a cell may be (see `Table::refuse_far_outside`).
const FAR_OUTSIDE: f64 = 1e6;

/// One data row of a CSV file: its line number and its cells.
struct Row {
    line: usize,
    cells: Vec<String>,
}

/// A CSV file as text cells under its header.
struct Table {
    path: PathBuf,
    header: Vec<String>,
    rows: Vec<Row>,
    delimiter: Delimiter,
}

impl Table {
    /// The file as CSV (RFC 4180, by the `csv` crate: a quoted cell may hold commas,
    /// quotes and line breaks), cells trimmed, lines starting with `#` and blank lines
    /// skipped, a UTF-8 byte-order mark ignored; a header with a name twice is refused.
    /// Cells are separated by `delimiter`, else by the one the header line shows.
    fn read(path: &Path, delimiter: Option<Delimiter>) -> Result<Table, Error> {
        let text = read_capped(path, MAX_MEASUREMENT_FILE)?;
        let text = text.trim_start_matches('\u{feff}');
        let syntax = |message: String| Error::Syntax {
            origin: path.display().to_string(),
            message,
        };
        let delimiter = delimiter.unwrap_or_else(|| {
            let header = text.lines().find(|l| !l.trim().is_empty() && !l.starts_with('#'));
            Delimiter::detect(header.unwrap_or_default())
        });
        let mut reader = csv::ReaderBuilder::new()
            .delimiter(delimiter.byte())
            .has_headers(false)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text.as_bytes());
        let mut records = reader.records().filter(|r| {
            // A line of blanks is no row (the reader skips only empty lines).
            r.as_ref().map_or(true, |r| r.iter().any(|c| !c.is_empty()))
        });
        let line_of = |r: &csv::StringRecord| r.position().map_or(0, |p| p.line() as usize);
        let bad = |e: csv::Error| {
            let line = e.position().map_or(0, |p| p.line());
            syntax(format!("line {line} is not CSV: {e}"))
        };
        let Some(header) = records.next().transpose().map_err(bad)? else {
            return Err(syntax(
                "no header row: a measurement file is CSV with the column names on its first line".into(),
            ));
        };
        let header: Vec<String> = header.iter().map(str::to_string).collect();
        for (i, name) in header.iter().enumerate() {
            if let Some(j) = header[..i].iter().position(|h| h == name) {
                return Err(syntax(format!(
                    "the header names \"{name}\" twice (columns {} and {}): every column needs a name of its own",
                    j + 1,
                    i + 1
                )));
            }
        }
        let mut rows = Vec::new();
        for record in records {
            let record = record.map_err(bad)?;
            let line = line_of(&record);
            if record.len() != header.len() {
                return Err(syntax(format!(
                    "row {line} has {} cells but the header has {} columns ({})",
                    record.len(),
                    header.len(),
                    header.join(", ")
                )));
            }
            rows.push(Row {
                line,
                cells: record.iter().map(str::to_string).collect(),
            });
        }
        Ok(Table {
            path: path.to_path_buf(),
            header,
            rows,
            delimiter,
        })
    }

    fn bad_cell(&self, line: usize, column: &str, cell: &str, allowed: &str) -> Error {
        Error::Syntax {
            origin: self.path.display().to_string(),
            message: format!("row {line}, column \"{column}\" = `{cell}`: must be {allowed}"),
        }
    }

    fn index(&self, key: &str, column: &str) -> Result<usize, InputError> {
        self.header.iter().position(|h| h == column).ok_or_else(|| {
            InputError::new(
                format!("measurement.{key}"),
                format!("\"{column}\""),
                format!(
                    "a column of {} (its columns: {})",
                    self.path.display(),
                    self.header.join(", ")
                ),
            )
        })
    }

    fn number(&self, row: &Row, index: usize) -> Result<f64, Error> {
        let cell = &row.cells[index];
        match cell.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.bad_cell(row.line, &self.header[index], cell, "a finite number")),
        }
    }

    /// The named columns (`(key in [measurement], column name)`), every cell a finite
    /// number, with at least [`MIN_SAMPLES`] rows.
    fn columns(&self, wanted: &[(&str, &str)]) -> Result<Vec<Vec<f64>>, Error> {
        let indices = wanted
            .iter()
            .map(|(key, column)| self.index(key, column))
            .collect::<Result<Vec<_>, _>>()?;
        if self.rows.len() < MIN_SAMPLES {
            return Err(Error::Measurement {
                origin: self.path.display().to_string(),
                message: format!(
                    "{} data rows: must have at least {MIN_SAMPLES} samples to identify from",
                    self.rows.len()
                ),
            });
        }
        let columns: Vec<Vec<f64>> = indices
            .iter()
            .map(|&i| self.rows.iter().map(|r| self.number(r, i)).collect())
            .collect::<Result<_, _>>()?;
        let rows: Vec<&Row> = self.rows.iter().collect();
        for (&i, values) in indices.iter().zip(&columns) {
            self.refuse_far_outside(i, values, &rows)?;
        }
        Ok(columns)
    }

    /// Sample times must increase strictly, row by row.
    fn refuse_unordered_time(&self, column: &str, time: &[f64]) -> Result<(), Error> {
        match time.windows(2).position(|pair| pair[1] <= pair[0]) {
            Some(i) => {
                let row = &self.rows[i + 1];
                let cell = self
                    .header
                    .iter()
                    .position(|h| h == column)
                    .map_or("", |c| row.cells[c].as_str());
                Err(self.bad_cell(
                    row.line,
                    column,
                    cell,
                    "a time later than the row before (strictly increasing)",
                ))
            }
            None => Ok(()),
        }
    }

    /// A signal of a time record whose every value is the same carries nothing to
    /// fit (a friction curve's constant force is Coulomb friction, and is kept).
    fn refuse_uninformative(&self, column: &str, values: &[f64]) -> Result<(), Error> {
        if values.windows(2).all(|w| w[0] == w[1]) {
            return Err(Error::Measurement {
                origin: self.path.display().to_string(),
                message: format!(
                    "column \"{column}\" holds {} in every one of its {} rows: a constant signal carries nothing to \
                     fit (is it the right column?)",
                    crate::numerics::format::format_shortest(values[0]),
                    values.len()
                ),
            });
        }
        Ok(())
    }

    /// A cell whose magnitude is more than [`FAR_OUTSIDE`] times the column's own
    /// (its 99th-percentile magnitude, at least its second largest) is a unit or a
    /// sensor fault, not a sample: a `1e300` among forces of 1 N started the fit at
    /// F_c = 1e299. The rows are those the values came from.
    fn refuse_far_outside(&self, index: usize, values: &[f64], rows: &[&Row]) -> Result<(), Error> {
        let mut magnitudes: Vec<f64> = values.iter().map(|v| v.abs()).collect();
        let k = (values.len() / 100).max(2).min(values.len());
        let reference = *magnitudes.select_nth_unstable_by(values.len() - k, f64::total_cmp).1;
        if reference == 0.0 {
            return Ok(());
        }
        match values.iter().position(|v| v.abs() > FAR_OUTSIDE * reference) {
            Some(at) => Err(self.bad_cell(
                rows[at].line,
                &self.header[index],
                &rows[at].cells[index],
                &format!(
                    "within the column's own range (its values are at most about {} in size; this one is more than \
                     {FAR_OUTSIDE:e} times that)",
                    crate::numerics::format::format_significant(reference, 3)
                ),
            )),
            None => Ok(()),
        }
    }

    /// A column whose empty cells are skipped.
    fn optional_column(&self, key: &str, column: &str) -> Result<Vec<f64>, Error> {
        let i = self.index(key, column)?;
        let rows: Vec<&Row> = self.rows.iter().filter(|r| !r.cells[i].is_empty()).collect();
        let values: Vec<f64> = rows.iter().map(|r| self.number(r, i)).collect::<Result<_, _>>()?;
        if !values.is_empty() {
            self.refuse_far_outside(i, &values, &rows)?;
        }
        Ok(values)
    }
}
