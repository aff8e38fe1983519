//! Sweep rows as an Apache Parquet file, written and read through the
//! `parquet` crate's column writers and readers (no Arrow).
//!
//! A sweep file has the columns of its sweep's rows ([`Columns`]): one per
//! swept parameter, named by its path as the problem file names it
//! (`friction.mu`, `system.inertia` in a rotary file; a required `DOUBLE`, in
//! the order of the grid's axes, as the CSV header), then one per metric in
//! [`METRICS`] order, and for a motor drive one per drive-train metric in
//! [`DRIVE_METRICS`] order:
//!
//! | metric | Parquet type | |
//! |---|---|---|
//! | `freezing_time`, `velocity_margin`, `sliding_mode_damping` | `DOUBLE` | required |
//! | `sticking_time`, `slip_time`, `period`, `frequency`, `peak_velocity`, `severity`, `motor_speed_amplitude`, `peak_motor_torque` | `DOUBLE` | optional: null exactly where the CSV cell is empty |
//! | `stick_count` | `INT64`, logical type unsigned 64-bit integer | required |
//! | `stick_slip` | `BOOLEAN` | required |
//!
//! Rows go in row groups of [`ROW_GROUP`] rows (the last one shorter), so
//! that memory stays flat and the bytes depend only on the rows, not on how
//! many threads computed them or how the sweep cut its work. A full row
//! group is encoded on a thread of its own while the next one fills
//! ([`write_parquet`]): encoding a group at once on the thread that takes
//! the rows stalled the sweep's workers, whose output it stopped draining. The file's
//! key-value metadata holds `stickslip.version`, `stickslip.problem` (the
//! problem file's text as read) and, when overrides were given,
//! `stickslip.set` (a JSON list of `"PATH=VALUE"`).
//!
//! Encodings, chosen by measuring the 10^6-design sweep: dictionary for the
//! parameter columns and `stick_count` (few distinct values in a grid; the
//! file is half the size of a plain one, 38.5 MB against 77.6 MB, for about
//! the same time), plain for the measured metrics; no compression (snappy
//! made the file 19 % smaller and the run slower). Statistics per column
//! chunk (min/max of each row group, for readers that skip row groups), not
//! per page.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{mpsc, Arc};

use parquet::basic::{Compression, LogicalType, Repetition, Type as PhysicalType};
use parquet::column::reader::ColumnReader;
use parquet::column::writer::ColumnWriter;
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties, WriterVersion};
use parquet::file::reader::{FileReader, RowGroupReader};
use parquet::file::serialized_reader::SerializedFileReader;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::{ColumnPath, Type};

use crate::engine::metrics::{DriveMetrics, MetricValue, Metrics, DRIVE_METRICS, METRICS};
use crate::error::Error;
use crate::query::sweep::Columns;

/// Rows per row group (the last one of a file may hold fewer).
pub const ROW_GROUP: usize = 1 << 16;

/// The file name of a sweep's Parquet rows.
pub const FILE_NAME: &str = "sweep.parquet";

/// Metadata key of the tool's version.
pub const VERSION_KEY: &str = "stickslip.version";
/// Metadata key of the problem file's text.
pub const PROBLEM_KEY: &str = "stickslip.problem";
/// Metadata key of the `--set` overrides (a JSON list of `"PATH=VALUE"`), present only when given.
pub const SET_KEY: &str = "stickslip.set";

/// How a metric is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// A required `DOUBLE`.
    Number,
    /// An optional `DOUBLE`, null where the metric is undefined.
    Optional,
    /// A required `INT64` holding an unsigned 64-bit count.
    Count,
    /// A required `BOOLEAN`.
    Flag,
}

/// The column kind of each metric, in [`METRICS`] order.
const KINDS: [Kind; 9] = {
    use Kind::*;
    [
        Number, Optional, Optional, Optional, Optional, Optional, Count, Number, Flag,
    ]
};

/// The column kind of each drive-train metric, in [`DRIVE_METRICS`] order.
const DRIVE_KINDS: [Kind; 4] = [Kind::Optional, Kind::Optional, Kind::Optional, Kind::Number];

/// The kind of each metric column of a sweep with `columns`, in order.
fn kinds(columns: &Columns) -> impl Iterator<Item = Kind> {
    let drive: &[Kind] = if columns.drive { &DRIVE_KINDS } else { &[] };
    KINDS.iter().chain(drive).copied()
}

/// The key-value metadata of a sweep of the problem `text` with the `--set` overrides `overrides` (as written).
pub fn sweep_metadata(text: &str, overrides: &[&str]) -> Vec<(String, String)> {
    let mut pairs = vec![
        (VERSION_KEY.to_string(), env!("CARGO_PKG_VERSION").to_string()),
        (PROBLEM_KEY.to_string(), text.to_string()),
    ];
    if !overrides.is_empty() {
        pairs.push((
            SET_KEY.to_string(),
            serde_json::to_string(overrides).expect("a list of strings"),
        ));
    }
    pairs
}

/// The schema of a sweep file with `columns`.
fn schema(columns: &Columns) -> Result<Type, ParquetError> {
    let mut fields = Vec::with_capacity(columns.parameters.len() + KINDS.len() + DRIVE_KINDS.len());
    for name in &columns.parameters {
        fields.push(Arc::new(
            Type::primitive_type_builder(name, PhysicalType::DOUBLE)
                .with_repetition(Repetition::REQUIRED)
                .build()?,
        ));
    }
    for (name, kind) in columns.metric_names().zip(kinds(columns)) {
        let column = match kind {
            Kind::Number => {
                Type::primitive_type_builder(name, PhysicalType::DOUBLE).with_repetition(Repetition::REQUIRED)
            }
            Kind::Optional => {
                Type::primitive_type_builder(name, PhysicalType::DOUBLE).with_repetition(Repetition::OPTIONAL)
            }
            Kind::Count => Type::primitive_type_builder(name, PhysicalType::INT64)
                .with_repetition(Repetition::REQUIRED)
                .with_logical_type(Some(LogicalType::integer(64, false))),
            Kind::Flag => {
                Type::primitive_type_builder(name, PhysicalType::BOOLEAN).with_repetition(Repetition::REQUIRED)
            }
        };
        fields.push(Arc::new(column.build()?));
    }
    Type::group_type_builder("stickslip_sweep").with_fields(fields).build()
}

/// The writer's settings: one fixed set, so that equal rows give equal bytes.
fn properties(columns: &Columns, metadata: &[(String, String)]) -> WriterProperties {
    let mut builder = WriterProperties::builder()
        .set_writer_version(WriterVersion::PARQUET_1_0)
        .set_compression(Compression::UNCOMPRESSED)
        .set_dictionary_enabled(false)
        .set_statistics_enabled(EnabledStatistics::Chunk)
        .set_created_by(format!("stickslip {}", env!("CARGO_PKG_VERSION")))
        .set_key_value_metadata(Some(
            metadata
                .iter()
                .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                .collect(),
        ));
    // A grid has few distinct values per parameter, a sweep few stick counts.
    for name in columns.parameters.iter().map(String::as_str).chain(["stick_count"]) {
        builder = builder.set_column_dictionary_enabled(ColumnPath::from(name), true);
    }
    builder.build()
}

/// One row group's values, column by column.
#[derive(Debug)]
struct Buffers {
    parameters: Vec<Vec<f64>>,
    /// One per metric column, in order.
    metrics: Vec<MetricColumn>,
    rows: usize,
}

impl Buffers {
    fn new(columns: &Columns) -> Buffers {
        Buffers {
            parameters: columns
                .parameters
                .iter()
                .map(|_| Vec::with_capacity(ROW_GROUP))
                .collect(),
            metrics: kinds(columns).map(MetricColumn::new).collect(),
            rows: 0,
        }
    }

    fn clear(&mut self) {
        self.parameters.iter_mut().for_each(Vec::clear);
        self.metrics.iter_mut().for_each(MetricColumn::clear);
        self.rows = 0;
    }
}

/// One metric column's values of a row group, as its [`Kind`] stores them.
#[derive(Debug)]
enum MetricColumn {
    Numbers(Vec<f64>),
    /// The non-null values and each row's definition level (1 set, 0 null).
    Optional(Vec<f64>, Vec<i16>),
    Counts(Vec<i64>),
    Flags(Vec<bool>),
}

impl MetricColumn {
    fn new(kind: Kind) -> MetricColumn {
        match kind {
            Kind::Number => MetricColumn::Numbers(Vec::with_capacity(ROW_GROUP)),
            Kind::Optional => MetricColumn::Optional(Vec::with_capacity(ROW_GROUP), Vec::with_capacity(ROW_GROUP)),
            Kind::Count => MetricColumn::Counts(Vec::with_capacity(ROW_GROUP)),
            Kind::Flag => MetricColumn::Flags(Vec::with_capacity(ROW_GROUP)),
        }
    }

    fn clear(&mut self) {
        match self {
            MetricColumn::Numbers(v) => v.clear(),
            MetricColumn::Optional(v, d) => {
                v.clear();
                d.clear();
            }
            MetricColumn::Counts(v) => v.clear(),
            MetricColumn::Flags(v) => v.clear(),
        }
    }

    /// Appends `value`; false when the column's kind cannot hold it.
    fn push(&mut self, value: MetricValue) -> bool {
        match (self, value) {
            (MetricColumn::Numbers(v), MetricValue::Number(Some(x))) => v.push(x),
            (MetricColumn::Optional(v, d), MetricValue::Number(x)) => {
                d.push(i16::from(x.is_some()));
                v.extend(x);
            }
            (MetricColumn::Counts(v), MetricValue::Count(n)) => v.push(n as i64),
            (MetricColumn::Flags(v), MetricValue::Flag(b)) => v.push(b),
            _ => return false,
        }
        true
    }

    fn slice(&self) -> Slice<'_> {
        match self {
            MetricColumn::Numbers(v) => Slice::Doubles(v, None),
            MetricColumn::Optional(v, d) => Slice::Doubles(v, Some(d)),
            MetricColumn::Counts(v) => Slice::Counts(v),
            MetricColumn::Flags(v) => Slice::Flags(v),
        }
    }
}

/// One column's values of a row group, as the column writers take them.
enum Slice<'a> {
    /// Doubles, with definition levels for an optional column.
    Doubles(&'a [f64], Option<&'a [i16]>),
    Counts(&'a [i64]),
    Flags(&'a [bool]),
}

/// Sweep rows streamed into a Parquet file, given to the closure of
/// [`write_parquet`]: [`push`](ParquetRows::push) each point in index order.
/// A full row group goes to an encoder thread while the next one fills.
pub struct ParquetRows<'a> {
    origin: &'a Path,
    columns: &'a Columns,
    buffers: Buffers,
    /// Full row groups, to the encoder.
    full: mpsc::SyncSender<Buffers>,
    /// Encoded row groups' buffers, back for reuse.
    empty: mpsc::Receiver<Buffers>,
    rows: u64,
}

impl std::fmt::Debug for ParquetRows<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParquetRows")
            .field("origin", &self.origin)
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

/// A failure writing the file `origin`.
fn write_error(origin: &Path, e: ParquetError) -> Error {
    match e {
        ParquetError::External(e) => match e.downcast::<std::io::Error>() {
            Ok(io) => Error::io(origin, *io),
            Err(e) => Error::io(origin, std::io::Error::other(e)),
        },
        e => Error::io(origin, std::io::Error::other(e)),
    }
}

/// The error of a push once the encoder has stopped (its own error is the one reported).
fn encoder_stopped(origin: &Path) -> Error {
    Error::io(origin, std::io::Error::other("the Parquet encoder stopped"))
}

/// Writes a sweep's Parquet file to `sink` (named `origin` in errors), with
/// the sweep's `columns` (see [`Sweep::columns`](crate::query::sweep::Sweep::columns))
/// and the key-value `metadata` (see [`sweep_metadata`]): `rows` pushes
/// the rows in order; row groups are encoded on a thread of their own
/// meanwhile. Returns the sink once the footer is written.
pub fn write_parquet<W: Write + Send>(
    sink: W,
    origin: &Path,
    columns: &Columns,
    metadata: &[(String, String)],
    rows: impl FnOnce(&mut ParquetRows<'_>) -> Result<(), Error>,
) -> Result<W, Error> {
    let schema = schema(columns).map_err(|e| write_error(origin, e))?;
    let mut writer = SerializedFileWriter::new(sink, Arc::new(schema), Arc::new(properties(columns, metadata)))
        .map_err(|e| write_error(origin, e))?;
    std::thread::scope(|scope| {
        let (full_tx, full_rx) = mpsc::sync_channel::<Buffers>(1);
        let (empty_tx, empty_rx) = mpsc::channel::<Buffers>();
        // Two sets of buffers: one filling while the other is encoded.
        empty_tx
            .send(Buffers::new(columns))
            .map_err(|_| encoder_stopped(origin))?;
        let encoder = scope.spawn(move || -> Result<SerializedFileWriter<W>, Error> {
            for mut group in full_rx {
                write_group(&mut writer, &group, origin)?;
                group.clear();
                // Refused only once the rows are all pushed.
                let _ = empty_tx.send(group);
            }
            Ok(writer)
        });
        let mut pushed = ParquetRows {
            origin,
            columns,
            buffers: Buffers::new(columns),
            full: full_tx,
            empty: empty_rx,
            rows: 0,
        };
        let result = rows(&mut pushed).and_then(|()| {
            if pushed.buffers.rows > 0 {
                pushed.send()?;
            }
            Ok(())
        });
        // Ends the encoder's loop.
        drop(pushed);
        let encoded = encoder
            .join()
            .map_err(|_| Error::io(origin, std::io::Error::other("the Parquet encoder panicked")))?;
        // The encoder's error is the cause of a push's.
        let writer = encoded?;
        result?;
        writer.into_inner().map_err(|e| write_error(origin, e))
    })
}

impl ParquetRows<'_> {
    /// Rows pushed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Appends the row of a point: its `values` (one per parameter column) and `metrics`.
    pub fn push(&mut self, values: &[f64], metrics: &Metrics) -> Result<(), Error> {
        let b = &mut self.buffers;
        if values.len() != b.parameters.len() {
            return Err(Error::Internal(format!(
                "a row of {} parameter values for the {} parameter columns of {}",
                values.len(),
                b.parameters.len(),
                self.origin.display()
            )));
        }
        for (column, &v) in b.parameters.iter_mut().zip(values) {
            column.push(v);
        }
        for ((column, value), name) in b
            .metrics
            .iter_mut()
            .zip(self.columns.metric_values(metrics))
            .zip(self.columns.metric_names())
        {
            if !column.push(value) {
                return Err(Error::Internal(format!(
                    "{value:?} for the column {name} of {}",
                    self.origin.display()
                )));
            }
        }
        b.rows += 1;
        self.rows += 1;
        if b.rows == ROW_GROUP {
            self.send()?;
        }
        Ok(())
    }

    /// Hands the buffered rows to the encoder and takes an empty set back.
    fn send(&mut self) -> Result<(), Error> {
        let empty = self.empty.recv().map_err(|_| encoder_stopped(self.origin))?;
        let full = std::mem::replace(&mut self.buffers, empty);
        self.full.send(full).map_err(|_| encoder_stopped(self.origin))
    }
}

/// Writes the rows of `b` as one row group of `writer` (the file `origin`).
fn write_group<W: Write + Send>(writer: &mut SerializedFileWriter<W>, b: &Buffers, origin: &Path) -> Result<(), Error> {
    let fail = |e| write_error(origin, e);
    let columns = b
        .parameters
        .iter()
        .map(|c| Slice::Doubles(c, None))
        .chain(b.metrics.iter().map(MetricColumn::slice));
    let mut group = writer.next_row_group().map_err(fail)?;
    for slice in columns {
        let mut column = group
            .next_column()
            .map_err(fail)?
            .ok_or_else(|| fail(ParquetError::General("fewer columns than the schema's".into())))?;
        match (column.untyped(), slice) {
            (ColumnWriter::DoubleColumnWriter(w), Slice::Doubles(values, levels)) => {
                w.write_batch(values, levels, None)
            }
            (ColumnWriter::Int64ColumnWriter(w), Slice::Counts(values)) => w.write_batch(values, None, None),
            (ColumnWriter::BoolColumnWriter(w), Slice::Flags(values)) => w.write_batch(values, None, None),
            _ => Err(ParquetError::General(
                "a column of another type than the schema's".into(),
            )),
        }
        .map_err(fail)?;
        column.close().map_err(fail)?;
    }
    group.close().map_err(fail)?;
    Ok(())
}

/// The error for a file that is not a sweep's Parquet file as the sweep wrote it.
fn bad_file(path: &Path, what: impl std::fmt::Display) -> Error {
    Error::Syntax {
        origin: path.display().to_string(),
        message: format!("not a Parquet file of `stickslip sweep --format parquet`: {what}"),
    }
}

/// A sweep's Parquet file opened for reading, its schema checked.
pub struct ParquetSweep {
    path: PathBuf,
    reader: SerializedFileReader<File>,
    columns: Columns,
    metadata: Vec<(String, String)>,
    rows: u64,
}

impl std::fmt::Debug for ParquetSweep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParquetSweep")
            .field("path", &self.path)
            .field("columns", &self.columns)
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

impl ParquetSweep {
    /// Reads `file` (opened by the caller from `path`, which messages name)
    /// and checks that it holds a sweep's columns: doubles named by parameter
    /// paths, then the metric columns (the drive train's too when its last
    /// columns are theirs) exactly as [`ParquetRows`] writes them,
    /// in row groups of at most [`ROW_GROUP`] rows. A damaged or foreign file
    /// is an [`Error::Syntax`] naming it.
    pub fn read(file: File, path: &Path) -> Result<ParquetSweep, Error> {
        // The parquet crate trusts sizes in a footer and page headers (a list
        // of 2^31 row groups is allocated before it is read, and offsets are
        // asserted): they are checked here first.
        let footer = guard::footer(&file).map_err(|e| bad_file(path, e))?;
        let reader = SerializedFileReader::new(file.try_clone().map_err(|e| Error::unreadable(path, e))?)
            .map_err(|e| bad_file(path, e))?;
        let meta = reader.metadata();
        let file_meta = meta.file_metadata();
        let names: Vec<&str> = file_meta.schema().get_fields().iter().map(|f| f.name()).collect();
        // A parameter is a dotted path, so no parameter column takes a drive metric's name.
        let drive = names.len() >= KINDS.len() + DRIVE_KINDS.len()
            && names[names.len() - DRIVE_METRICS.len()..]
                .iter()
                .eq(DRIVE_METRICS.iter().map(|(name, _)| name));
        let metrics = KINDS.len() + if drive { DRIVE_KINDS.len() } else { 0 };
        if names.len() < metrics {
            return Err(bad_file(path, format!("{} columns", names.len())));
        }
        let columns = Columns {
            parameters: names[..names.len() - metrics].iter().map(|n| n.to_string()).collect(),
            drive,
        };
        let expected = schema(&columns).map_err(|e| bad_file(path, e))?;
        if file_meta.schema() != &expected {
            return Err(bad_file(
                path,
                "its columns are not a sweep's (parameter doubles, then the metrics)",
            ));
        }
        if file_meta.num_rows() < 0 {
            return Err(bad_file(path, format!("{} rows", file_meta.num_rows())));
        }
        let mut rows = 0u64;
        for (i, group) in meta.row_groups().iter().enumerate() {
            let n = group.num_rows();
            if !(0..=ROW_GROUP as i64).contains(&n) {
                return Err(bad_file(
                    path,
                    format!("row group {i} has {n} rows (at most {ROW_GROUP} are written)"),
                ));
            }
            rows += n as u64;
            for column in group.columns() {
                let start = column.dictionary_page_offset().unwrap_or(column.data_page_offset());
                guard::pages(&file, start, column.compressed_size(), footer)
                    .map_err(|e| bad_file(path, format!("row group {i}, column {}: {e}", column.column_path())))?;
            }
        }
        if rows != file_meta.num_rows() as u64 {
            return Err(bad_file(
                path,
                format!(
                    "its row groups hold {rows} rows, its footer says {}",
                    file_meta.num_rows()
                ),
            ));
        }
        let metadata = file_meta
            .key_value_metadata()
            .map(|kv| {
                kv.iter()
                    .map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default()))
                    .collect()
            })
            .unwrap_or_default();
        Ok(ParquetSweep {
            path: path.to_path_buf(),
            reader,
            columns,
            metadata,
            rows,
        })
    }

    /// The file's columns.
    pub fn columns(&self) -> &Columns {
        &self.columns
    }

    /// The parameter columns' names, in order.
    pub fn parameters(&self) -> &[String] {
        &self.columns.parameters
    }

    /// The key-value metadata, in the file's order.
    pub fn metadata(&self) -> &[(String, String)] {
        &self.metadata
    }

    /// The value of metadata `key`, if present.
    pub fn metadata_value(&self, key: &str) -> Option<&str> {
        self.metadata.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    /// Rows in the file.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Calls `each` with every row in order: its parameter values and its
    /// metrics (those the file holds; `sliding_stability_margin`,
    /// `velocity_amplitude`, `steady_sliding` and `undetermined` are `None`,
    /// and `drive` unless the file has the drive train's columns).
    /// Stops at the first error, of the file or of `each`.
    pub fn for_each_row(&self, mut each: impl FnMut(&[f64], &Metrics) -> Result<(), Error>) -> Result<(), Error> {
        let path = &self.path;
        let mut values = vec![0.0; self.columns.parameters.len()];
        let mut row = Vec::new();
        for g in 0..self.reader.num_row_groups() {
            let group = self.reader.get_row_group(g).map_err(|e| bad_file(path, e))?;
            let rows = group.metadata().num_rows() as usize;
            let decoded = read_group(&*group, &self.columns, rows).map_err(|e| bad_file(path, e))?;
            for r in 0..rows {
                for (v, column) in values.iter_mut().zip(&decoded.parameters) {
                    *v = column[r];
                }
                row.clear();
                row.extend(decoded.metrics.iter().map(|column| column[r]));
                each(&values, &metrics_of(&row))?;
            }
        }
        Ok(())
    }
}

/// One row group decoded: each column's values, a metric column's a value per row.
struct Decoded {
    parameters: Vec<Vec<f64>>,
    metrics: Vec<Vec<MetricValue>>,
}

/// The metrics of a row whose metric columns hold `row`, in [`METRICS`]
/// order, then [`DRIVE_METRICS`] order when there are more.
fn metrics_of(row: &[MetricValue]) -> Metrics {
    let number = |i: usize| match row[i] {
        MetricValue::Number(x) => x,
        _ => None,
    };
    let count = match row[6] {
        MetricValue::Count(n) => n,
        _ => 0,
    };
    Metrics {
        freezing_time: number(0).unwrap_or(f64::NAN),
        sticking_time: number(1),
        slip_time: number(2),
        period: number(3),
        frequency: number(4),
        peak_velocity: number(5),
        stick_count: count,
        velocity_margin: number(7).unwrap_or(f64::NAN),
        stick_slip: row[8] == MetricValue::Flag(true),
        sliding_stability_margin: None,
        velocity_amplitude: None,
        steady_sliding: None,
        drive: (row.len() > METRICS.len()).then(|| DriveMetrics {
            severity: number(9),
            motor_speed_amplitude: number(10),
            peak_motor_torque: number(11),
            sliding_mode_damping: number(12).unwrap_or(f64::NAN),
        }),
        undetermined: None,
    }
}

/// Reads every column of a row group of `rows` rows (at most [`ROW_GROUP`])
/// of a file with `columns`, refusing a column that holds another number of rows.
fn read_group(group: &dyn RowGroupReader, columns: &Columns, rows: usize) -> Result<Decoded, ParquetError> {
    let count = |column: usize, read: usize| {
        if read == rows {
            Ok(())
        } else {
            Err(ParquetError::General(format!(
                "column {column} holds {read} rows of its row group's {rows}"
            )))
        }
    };
    // Read past `rows` by one, so that a column holding more rows than its group says is seen.
    let doubles = |column: usize, optional: bool| -> Result<(Vec<f64>, Vec<i16>), ParquetError> {
        let (mut values, mut levels) = (Vec::new(), Vec::new());
        let read = match group.get_column_reader(column)? {
            ColumnReader::DoubleColumnReader(mut r) => {
                r.read_records(rows + 1, optional.then_some(&mut levels), None, &mut values)?
                    .0
            }
            _ => return Err(ParquetError::General(format!("column {column} is not DOUBLE"))),
        };
        count(column, read)?;
        Ok((values, levels))
    };
    let parameters = columns.parameters.len();
    let mut decoded = Decoded {
        parameters: Vec::with_capacity(parameters),
        metrics: Vec::new(),
    };
    for column in 0..parameters {
        decoded.parameters.push(doubles(column, false)?.0);
    }
    for (i, kind) in kinds(columns).enumerate() {
        let column = parameters + i;
        let cells: Vec<MetricValue> = match kind {
            Kind::Number => doubles(column, false)?
                .0
                .into_iter()
                .map(|x| MetricValue::Number(Some(x)))
                .collect(),
            Kind::Optional => {
                let (values, levels) = doubles(column, true)?;
                let mut values = values.into_iter();
                let cells: Vec<MetricValue> = levels
                    .iter()
                    .map(|&l| MetricValue::Number(if l == 1 { values.next() } else { None }))
                    .collect();
                if values.next().is_some()
                    || levels
                        .iter()
                        .zip(&cells)
                        .any(|(&l, c)| l == 1 && *c == MetricValue::Number(None))
                {
                    return Err(ParquetError::General(format!(
                        "column {column}: values and definition levels disagree"
                    )));
                }
                cells
            }
            Kind::Count => {
                let mut values = Vec::new();
                let read = match group.get_column_reader(column)? {
                    ColumnReader::Int64ColumnReader(mut r) => r.read_records(rows + 1, None, None, &mut values)?.0,
                    _ => return Err(ParquetError::General(format!("column {column} is not INT64"))),
                };
                count(column, read)?;
                values.into_iter().map(|n| MetricValue::Count(n as u64)).collect()
            }
            Kind::Flag => {
                let mut values = Vec::new();
                let read = match group.get_column_reader(column)? {
                    ColumnReader::BoolColumnReader(mut r) => r.read_records(rows + 1, None, None, &mut values)?.0,
                    _ => return Err(ParquetError::General(format!("column {column} is not BOOLEAN"))),
                };
                count(column, read)?;
                values.into_iter().map(MetricValue::Flag).collect()
            }
        };
        decoded.metrics.push(cells);
    }
    Ok(decoded)
}

/// Checks of the sizes the `parquet` crate trusts, made before it reads them:
/// a walk of the footer's Thrift (compact protocol) bounding every list and
/// string by the bytes left, and of each column chunk's page headers.
mod guard {
    use std::fs::File;
    use std::os::unix::fs::FileExt;

    use super::ROW_GROUP;

    /// The largest footer read: a sweep's is a few KiB per row group.
    const MAX_FOOTER: u64 = 64 << 20;
    /// The largest page read: the writer's pages are about 1 MiB.
    const MAX_PAGE: i64 = 64 << 20;
    /// Nesting of Thrift structures (a footer's is 4 deep).
    const MAX_DEPTH: usize = 16;

    /// An integer field: `(outer field, inner field or 0, value)`.
    type Int = (i16, i16, i64);

    /// A compact-protocol reader over `bytes` that only checks and skips,
    /// keeping the integers of the outer structure and its members.
    struct Walk<'a> {
        bytes: &'a [u8],
        at: usize,
        /// The integer fields at depth 1 and 2.
        ints: Vec<Int>,
    }

    impl Walk<'_> {
        fn byte(&mut self) -> Result<u8, String> {
            let b = *self.bytes.get(self.at).ok_or("Thrift data cut short")?;
            self.at += 1;
            Ok(b)
        }

        fn varint(&mut self) -> Result<u64, String> {
            let mut value = 0u64;
            for shift in (0..70).step_by(7) {
                let b = self.byte()?;
                value |= u64::from(b & 0x7f) << shift;
                if b & 0x80 == 0 {
                    return Ok(value);
                }
            }
            Err("a Thrift integer of more than 10 bytes".into())
        }

        fn zigzag(&mut self) -> Result<i64, String> {
            let v = self.varint()?;
            Ok((v >> 1) as i64 ^ -((v & 1) as i64))
        }

        /// A count of elements of at least one byte each: no more than the bytes left.
        fn count(&mut self, n: u64) -> Result<usize, String> {
            let left = (self.bytes.len() - self.at) as u64;
            if n > left {
                return Err(format!("a Thrift list of {n} elements in {left} bytes"));
            }
            Ok(n as usize)
        }

        fn skip(&mut self, n: usize) -> Result<(), String> {
            if n > self.bytes.len() - self.at {
                return Err("Thrift data cut short".into());
            }
            self.at += n;
            Ok(())
        }

        /// A value of compact type `kind`; `path` names the fields above it.
        fn value(&mut self, kind: u8, depth: usize, path: (i16, i16), in_list: bool) -> Result<(), String> {
            match kind {
                1 | 2 if !in_list => Ok(()),
                1..=3 => self.skip(1),
                4..=6 => {
                    let v = self.zigzag()?;
                    if depth <= 2 {
                        self.ints.push((path.0, path.1, v));
                    }
                    Ok(())
                }
                7 => self.skip(8),
                8 => {
                    let n = self.varint()?;
                    let n = self.count(n)?;
                    self.skip(n)
                }
                9 | 10 => {
                    let header = self.byte()?;
                    let n = match header >> 4 {
                        15 => self.varint()?,
                        n => u64::from(n),
                    };
                    let n = self.count(n)?;
                    for _ in 0..n {
                        self.value(header & 0x0f, depth + 1, (-1, -1), true)?;
                    }
                    Ok(())
                }
                11 => {
                    let n = self.varint()?;
                    let n = self.count(n)?;
                    if n > 0 {
                        let kinds = self.byte()?;
                        for _ in 0..n {
                            self.value(kinds >> 4, depth + 1, (-1, -1), true)?;
                            self.value(kinds & 0x0f, depth + 1, (-1, -1), true)?;
                        }
                    }
                    Ok(())
                }
                12 => self.structure(depth + 1, path.0),
                other => Err(format!("Thrift type {other}")),
            }
        }

        /// A structure at `depth` (1 for the outer one), a member of field `outer`.
        fn structure(&mut self, depth: usize, outer: i16) -> Result<(), String> {
            if depth > MAX_DEPTH {
                return Err(format!("Thrift structures nested more than {MAX_DEPTH} deep"));
            }
            let mut id: i16 = 0;
            loop {
                let header = self.byte()?;
                if header == 0 {
                    return Ok(());
                }
                id = match header >> 4 {
                    0 => i16::try_from(self.zigzag()?).map_err(|_| "a Thrift field id out of range")?,
                    delta => id.wrapping_add(i16::from(delta)),
                };
                let path = if depth == 1 { (id, 0) } else { (outer, id) };
                self.value(header & 0x0f, depth, path, false)?;
            }
        }
    }

    /// Walks the Thrift structure at the start of `bytes`: its length and integer fields.
    fn walk(bytes: &[u8]) -> Result<(usize, Vec<Int>), String> {
        let mut w = Walk {
            bytes,
            at: 0,
            ints: Vec::new(),
        };
        w.structure(1, 0)?;
        Ok((w.at, w.ints))
    }

    fn read_at(file: &File, at: u64, n: usize) -> Result<Vec<u8>, String> {
        let mut buffer = vec![0; n];
        file.read_exact_at(&mut buffer, at)
            .map_err(|e| format!("reading {n} bytes at {at}: {e}"))?;
        Ok(buffer)
    }

    /// Checks the footer of `file`; returns where it starts (the end of the column data).
    pub(super) fn footer(file: &File) -> Result<u64, String> {
        let len = file.metadata().map_err(|e| e.to_string())?.len();
        if len < 12 {
            return Err(format!("{len} bytes, fewer than a Parquet file's frame"));
        }
        let tail = read_at(file, len - 8, 8)?;
        if read_at(file, 0, 4)? != b"PAR1" || &tail[4..] != b"PAR1" {
            return Err("no PAR1 at its start and end".into());
        }
        let footer = u64::from(u32::from_le_bytes(tail[..4].try_into().expect("4 bytes")));
        if footer > len - 12 || footer > MAX_FOOTER {
            return Err(format!("a footer of {footer} bytes in a file of {len}"));
        }
        let start = len - 8 - footer;
        let bytes = read_at(file, start, footer as usize)?;
        walk(&bytes).map_err(|e| format!("its footer: {e}"))?;
        Ok(start)
    }

    /// Checks the page headers of the column chunk of `size` bytes at `start`,
    /// which must lie between the leading PAR1 and `end`, the footer's start.
    pub(super) fn pages(file: &File, start: i64, size: i64, end: u64) -> Result<(), String> {
        if start < 4 || size < 0 || (start as u64).checked_add(size as u64).is_none_or(|e| e > end) {
            return Err(format!("bytes {start} to {start} + {size}, outside the column data"));
        }
        let (mut at, stop) = (start as u64, start as u64 + size as u64);
        while at < stop {
            let window = read_at(file, at, (stop - at).min(64 << 10) as usize)?;
            let (length, ints) = walk(&window).map_err(|e| format!("the page header at {at}: {e}"))?;
            let int = |outer: i16, inner: i16| ints.iter().find(|i| (i.0, i.1) == (outer, inner)).map(|i| i.2);
            let (uncompressed, compressed) = (int(2, 0).unwrap_or(-1), int(3, 0).unwrap_or(-1));
            if !(0..=MAX_PAGE).contains(&uncompressed) || !(0..=MAX_PAGE).contains(&compressed) {
                return Err(format!(
                    "the page at {at} claims {compressed} bytes ({uncompressed} uncompressed)"
                ));
            }
            // Data page (5), dictionary page (7), data page v2 (8): their value counts.
            for header in [5, 7, 8] {
                if let Some(n) = int(header, 1) {
                    if !(0..=ROW_GROUP as i64).contains(&n) {
                        return Err(format!("the page at {at} claims {n} values"));
                    }
                }
            }
            at += length as u64 + compressed as u64;
        }
        if at != stop {
            return Err(format!("its last page ends at {at}, past the chunk's end {stop}"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics(k: u64) -> Metrics {
        let cycle = k % 3 != 0;
        let x = k as f64;
        Metrics {
            freezing_time: 0.5 + x,
            sticking_time: (k % 5 != 0).then_some(x * 0.25),
            slip_time: cycle.then_some(x * 0.125),
            period: cycle.then_some(x * 0.375),
            frequency: cycle.then(|| 1.0 / (x + 1.0)),
            peak_velocity: (k % 7 != 0).then_some(-x),
            stick_count: k * 0x1_0000_0001 + (u64::MAX - 1000),
            velocity_margin: f64::from_bits(0x3ff0_0000_0000_0000 + k),
            stick_slip: cycle,
            sliding_stability_margin: None,
            velocity_amplitude: None,
            steady_sliding: None,
            drive: None,
            undetermined: None,
        }
    }

    /// A motor drive's metrics of row `k`, some of them undefined.
    fn drive_metrics(k: u64) -> Metrics {
        let x = k as f64;
        Metrics {
            drive: Some(DriveMetrics {
                severity: (k % 4 != 0).then_some(x * 0.5),
                motor_speed_amplitude: (k % 6 != 0).then_some(x * 1e-3),
                peak_motor_torque: (k % 5 != 1).then_some(x + 0.75),
                sliding_mode_damping: -0.5 + x * 1e-6,
            }),
            ..metrics(k)
        }
    }

    /// The optional columns are exactly the `Option` fields of `Metrics` among
    /// `METRICS`, and of `DriveMetrics` among `DRIVE_METRICS`.
    #[test]
    fn kinds_follow_the_metrics_type() {
        let mut none = drive_metrics(0);
        none.sticking_time = None;
        none.peak_velocity = None;
        none.drive = Some(DriveMetrics {
            severity: None,
            motor_speed_amplitude: None,
            peak_motor_torque: None,
            sliding_mode_damping: 0.1,
        });
        let columns = Columns {
            parameters: Vec::new(),
            drive: true,
        };
        let cells: Vec<_> = kinds(&columns)
            .zip(columns.metric_values(&none))
            .zip(columns.metric_names())
            .collect();
        assert_eq!(cells.len(), METRICS.len() + DRIVE_METRICS.len());
        for ((kind, value), name) in cells {
            let expected = match value {
                MetricValue::Number(None) => Kind::Optional,
                MetricValue::Number(Some(_)) => Kind::Number,
                MetricValue::Count(_) => Kind::Count,
                MetricValue::Flag(_) => Kind::Flag,
            };
            assert_eq!(kind, expected, "{name}");
        }
    }

    /// Rows of `metrics` over two parameters written into a file of
    /// several row groups and read back: the same columns, rows and metadata.
    fn read_back_as_written(name: &str, drive: bool, metrics: fn(u64) -> Metrics) {
        let dir = std::env::temp_dir().join(format!("stickslip-parquet-unit-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("rows.parquet");
        let columns = Columns {
            parameters: vec!["friction.mu".to_string(), "system.mass".to_string()],
            drive,
        };
        let meta = sweep_metadata("a = 1\n", &["friction.mu=0.2"]);
        let n = ROW_GROUP as u64 * 2 + 17;
        let file = write_parquet(File::create(&path).unwrap(), &path, &columns, &meta, |rows| {
            for k in 0..n {
                rows.push(&[k as f64 * 0.5, -(k as f64)], &metrics(k))?;
            }
            assert!(rows.push(&[1.0], &metrics(0)).is_err());
            Ok(())
        })
        .unwrap();
        file.sync_all().unwrap();
        // An error of the rows is the writer's.
        let failed = write_parquet(Vec::new(), &path, &columns, &meta, |rows| {
            rows.push(&[0.0, 0.0], &metrics(1))?;
            Err(Error::Numerical("stop".into()))
        });
        assert_eq!(failed.unwrap_err().to_string(), "numerical failure: stop");

        let file = ParquetSweep::read(File::open(&path).unwrap(), &path).unwrap();
        assert_eq!(file.columns(), &columns);
        assert_eq!(file.rows(), n);
        assert_eq!(file.reader.num_row_groups(), 3);
        assert_eq!(file.metadata_value(PROBLEM_KEY), Some("a = 1\n"));
        assert_eq!(file.metadata_value(SET_KEY), Some("[\"friction.mu=0.2\"]"));
        assert_eq!(file.metadata_value(VERSION_KEY), Some(env!("CARGO_PKG_VERSION")));
        let mut k = 0u64;
        file.for_each_row(|values, m| {
            assert_eq!(values, [k as f64 * 0.5, -(k as f64)]);
            assert_eq!(*m, metrics(k), "row {k}");
            k += 1;
            Ok(())
        })
        .unwrap();
        assert_eq!(k, n);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn rows_read_back_as_written_over_several_row_groups() {
        read_back_as_written("ideal", false, metrics);
    }

    #[test]
    fn drive_train_rows_read_back_as_written() {
        read_back_as_written("drive", true, drive_metrics);
    }

    /// A drive-train column without its metrics is refused, not written as 0.
    #[test]
    fn a_row_without_the_drive_metrics_of_its_columns_is_refused() {
        let columns = Columns {
            parameters: vec!["drive.kp".to_string()],
            drive: true,
        };
        let failed = write_parquet(Vec::new(), Path::new("rows.parquet"), &columns, &[], |rows| {
            rows.push(&[1.0], &metrics(1))
        });
        let message = failed.unwrap_err().to_string();
        assert!(message.contains("sliding_mode_damping"), "{message}");
    }
}
