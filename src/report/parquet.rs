//! Sweep rows as an Apache Parquet file, written and read through the
//! `parquet` crate's column writers and readers (no Arrow).
//!
//! A sweep file has one column per swept parameter, named by its path
//! (`friction.mu`, a required `DOUBLE`, in the order of the grid's axes, as
//! the CSV header), then one per metric in
//! [`METRICS`] order:
//!
//! | metric | Parquet type | |
//! |---|---|---|
//! | `freezing_time`, `velocity_margin` | `DOUBLE` | required |
//! | `sticking_time`, `slip_time`, `period`, `frequency`, `peak_velocity` | `DOUBLE` | optional: null exactly where the CSV cell is empty |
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

use crate::engine::metrics::{Metrics, METRICS};
use crate::error::Error;
use crate::query::sweep::Grid;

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

/// The column names of the parameters of `grid`, in axis order.
pub fn parameter_names(grid: &Grid) -> Vec<String> {
    grid.axes().iter().map(|a| a.field.path().to_string()).collect()
}

/// The schema of a sweep file over the parameters `parameters`.
fn schema(parameters: &[String]) -> Result<Type, ParquetError> {
    let mut fields = Vec::with_capacity(parameters.len() + KINDS.len());
    for name in parameters {
        fields.push(Arc::new(
            Type::primitive_type_builder(name, PhysicalType::DOUBLE)
                .with_repetition(Repetition::REQUIRED)
                .build()?,
        ));
    }
    for ((name, _), kind) in METRICS.iter().zip(KINDS) {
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
fn properties(parameters: &[String], metadata: &[(String, String)]) -> WriterProperties {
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
    for name in parameters.iter().map(String::as_str).chain(["stick_count"]) {
        builder = builder.set_column_dictionary_enabled(ColumnPath::from(name), true);
    }
    builder.build()
}

/// One row group's values, column by column.
#[derive(Debug, Default)]
struct Buffers {
    parameters: Vec<Vec<f64>>,
    /// `freezing_time` and `velocity_margin`.
    numbers: [Vec<f64>; 2],
    /// The non-null values of each optional metric and its definition levels (1 set, 0 null).
    optional: [(Vec<f64>, Vec<i16>); 5],
    counts: Vec<i64>,
    flags: Vec<bool>,
    rows: usize,
}

impl Buffers {
    fn new(parameters: usize) -> Buffers {
        let mut b = Buffers {
            parameters: (0..parameters).map(|_| Vec::with_capacity(ROW_GROUP)).collect(),
            ..Buffers::default()
        };
        for v in &mut b.numbers {
            v.reserve(ROW_GROUP);
        }
        for (v, d) in &mut b.optional {
            v.reserve(ROW_GROUP);
            d.reserve(ROW_GROUP);
        }
        b.counts.reserve(ROW_GROUP);
        b.flags.reserve(ROW_GROUP);
        b
    }

    fn clear(&mut self) {
        self.parameters.iter_mut().for_each(Vec::clear);
        self.numbers.iter_mut().for_each(Vec::clear);
        for (v, d) in &mut self.optional {
            v.clear();
            d.clear();
        }
        self.counts.clear();
        self.flags.clear();
        self.rows = 0;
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
/// one column per name of `parameters` (see [`parameter_names`]) before the
/// metrics and the key-value `metadata` (see [`sweep_metadata`]): `rows` pushes
/// the rows in order; row groups are encoded on a thread of their own
/// meanwhile. Returns the sink once the footer is written.
pub fn write_parquet<W: Write + Send>(
    sink: W,
    origin: &Path,
    parameters: &[String],
    metadata: &[(String, String)],
    rows: impl FnOnce(&mut ParquetRows<'_>) -> Result<(), Error>,
) -> Result<W, Error> {
    let schema = schema(parameters).map_err(|e| write_error(origin, e))?;
    let mut writer = SerializedFileWriter::new(sink, Arc::new(schema), Arc::new(properties(parameters, metadata)))
        .map_err(|e| write_error(origin, e))?;
    std::thread::scope(|scope| {
        let (full_tx, full_rx) = mpsc::sync_channel::<Buffers>(1);
        let (empty_tx, empty_rx) = mpsc::channel::<Buffers>();
        // Two sets of buffers: one filling while the other is encoded.
        empty_tx
            .send(Buffers::new(parameters.len()))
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
            buffers: Buffers::new(parameters.len()),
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
        // In METRICS order, as KINDS says (a unit test holds them together).
        let m = metrics;
        b.numbers[0].push(m.freezing_time);
        let optional = [m.sticking_time, m.slip_time, m.period, m.frequency, m.peak_velocity];
        for ((values, levels), x) in b.optional.iter_mut().zip(optional) {
            levels.push(i16::from(x.is_some()));
            if let Some(x) = x {
                values.push(x);
            }
        }
        b.counts.push(m.stick_count as i64);
        b.numbers[1].push(m.velocity_margin);
        b.flags.push(m.stick_slip);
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
    let mut columns: Vec<Slice<'_>> = b.parameters.iter().map(|c| Slice::Doubles(c, None)).collect();
    let (mut numbers, mut optional) = (b.numbers.iter(), b.optional.iter());
    for kind in KINDS {
        columns.push(match kind {
            Kind::Number => Slice::Doubles(numbers.next().expect("two numbers"), None),
            Kind::Optional => {
                let (values, levels) = optional.next().expect("five optional metrics");
                Slice::Doubles(values, Some(levels))
            }
            Kind::Count => Slice::Counts(&b.counts),
            Kind::Flag => Slice::Flags(&b.flags),
        });
    }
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
    parameters: Vec<String>,
    metadata: Vec<(String, String)>,
    rows: u64,
}

impl std::fmt::Debug for ParquetSweep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParquetSweep")
            .field("path", &self.path)
            .field("parameters", &self.parameters)
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

impl ParquetSweep {
    /// Reads `file` (opened by the caller from `path`, which messages name)
    /// and checks that it holds a sweep's columns: doubles named by parameter
    /// paths, then the metric columns exactly as [`ParquetRows`] writes them,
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
        let fields = file_meta.schema().get_fields();
        if fields.len() < KINDS.len() {
            return Err(bad_file(path, format!("{} columns", fields.len())));
        }
        let parameters: Vec<String> = fields[..fields.len() - KINDS.len()]
            .iter()
            .map(|f| f.name().to_string())
            .collect();
        let expected = schema(&parameters).map_err(|e| bad_file(path, e))?;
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
            parameters,
            metadata,
            rows,
        })
    }

    /// The parameter columns' names, in order.
    pub fn parameters(&self) -> &[String] {
        &self.parameters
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
    /// `velocity_amplitude`, `steady_sliding` and `undetermined` are `None`).
    /// Stops at the first error, of the file or of `each`.
    pub fn for_each_row(&self, mut each: impl FnMut(&[f64], &Metrics) -> Result<(), Error>) -> Result<(), Error> {
        let path = &self.path;
        let mut values = vec![0.0; self.parameters.len()];
        for g in 0..self.reader.num_row_groups() {
            let group = self.reader.get_row_group(g).map_err(|e| bad_file(path, e))?;
            let rows = group.metadata().num_rows() as usize;
            let columns = read_group(&*group, self.parameters.len(), rows).map_err(|e| bad_file(path, e))?;
            for r in 0..rows {
                for (v, column) in values.iter_mut().zip(&columns.parameters) {
                    *v = column[r];
                }
                each(&values, &columns.metrics(r))?;
            }
        }
        Ok(())
    }
}

/// One row group decoded: each column's values, an optional column with a value per row.
struct Decoded {
    parameters: Vec<Vec<f64>>,
    numbers: Vec<Vec<f64>>,
    optional: Vec<Vec<Option<f64>>>,
    counts: Vec<i64>,
    flags: Vec<bool>,
}

impl Decoded {
    fn metrics(&self, r: usize) -> Metrics {
        let optional = |i: usize| self.optional[i][r];
        Metrics {
            freezing_time: self.numbers[0][r],
            sticking_time: optional(0),
            slip_time: optional(1),
            period: optional(2),
            frequency: optional(3),
            peak_velocity: optional(4),
            stick_count: self.counts[r] as u64,
            velocity_margin: self.numbers[1][r],
            stick_slip: self.flags[r],
            sliding_stability_margin: None,
            velocity_amplitude: None,
            steady_sliding: None,
            drive: None,
            undetermined: None,
        }
    }
}

/// Reads every column of a row group of `rows` rows (at most [`ROW_GROUP`]),
/// refusing a column that holds another number of rows.
fn read_group(group: &dyn RowGroupReader, parameters: usize, rows: usize) -> Result<Decoded, ParquetError> {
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
    let mut decoded = Decoded {
        parameters: Vec::with_capacity(parameters),
        numbers: Vec::new(),
        optional: Vec::new(),
        counts: Vec::new(),
        flags: Vec::new(),
    };
    for column in 0..parameters {
        decoded.parameters.push(doubles(column, false)?.0);
    }
    for (i, kind) in KINDS.into_iter().enumerate() {
        let column = parameters + i;
        match kind {
            Kind::Number => decoded.numbers.push(doubles(column, false)?.0),
            Kind::Optional => {
                let (values, levels) = doubles(column, true)?;
                let mut values = values.into_iter();
                let cells: Vec<Option<f64>> = levels
                    .iter()
                    .map(|&l| if l == 1 { values.next() } else { None })
                    .collect();
                if values.next().is_some() || levels.iter().zip(&cells).any(|(&l, c)| l == 1 && c.is_none()) {
                    return Err(ParquetError::General(format!(
                        "column {column}: values and definition levels disagree"
                    )));
                }
                decoded.optional.push(cells);
            }
            Kind::Count => {
                let mut values = Vec::new();
                let read = match group.get_column_reader(column)? {
                    ColumnReader::Int64ColumnReader(mut r) => r.read_records(rows + 1, None, None, &mut values)?.0,
                    _ => return Err(ParquetError::General(format!("column {column} is not INT64"))),
                };
                count(column, read)?;
                decoded.counts = values;
            }
            Kind::Flag => {
                let mut values = Vec::new();
                let read = match group.get_column_reader(column)? {
                    ColumnReader::BoolColumnReader(mut r) => r.read_records(rows + 1, None, None, &mut values)?.0,
                    _ => return Err(ParquetError::General(format!("column {column} is not BOOLEAN"))),
                };
                count(column, read)?;
                decoded.flags = values;
            }
        }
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
    use crate::engine::metrics::MetricValue;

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

    /// The optional columns are exactly the `Option` fields of `Metrics` among `METRICS`.
    #[test]
    fn kinds_follow_the_metrics_type() {
        let mut none = metrics(0);
        none.sticking_time = None;
        none.peak_velocity = None;
        for ((kind, value), (name, _)) in KINDS.into_iter().zip(none.values()).zip(METRICS) {
            let expected = match value {
                MetricValue::Number(None) => Kind::Optional,
                MetricValue::Number(Some(_)) => Kind::Number,
                MetricValue::Count(_) => Kind::Count,
                MetricValue::Flag(_) => Kind::Flag,
            };
            assert_eq!(kind, expected, "{name}");
        }
    }

    #[test]
    fn rows_read_back_as_written_over_several_row_groups() {
        let dir = std::env::temp_dir().join(format!("stickslip-parquet-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("rows.parquet");
        let names = vec!["friction.mu".to_string(), "system.mass".to_string()];
        let meta = sweep_metadata("a = 1\n", &["friction.mu=0.2"]);
        let n = ROW_GROUP as u64 * 2 + 17;
        let file = write_parquet(File::create(&path).unwrap(), &path, &names, &meta, |rows| {
            for k in 0..n {
                rows.push(&[k as f64 * 0.5, -(k as f64)], &metrics(k))?;
            }
            assert!(rows.push(&[1.0], &metrics(0)).is_err());
            Ok(())
        })
        .unwrap();
        file.sync_all().unwrap();
        // An error of the rows is the writer's.
        let failed = write_parquet(Vec::new(), &path, &names, &meta, |rows| {
            rows.push(&[0.0, 0.0], &metrics(1))?;
            Err(Error::Numerical("stop".into()))
        });
        assert_eq!(failed.unwrap_err().to_string(), "numerical failure: stop");

        let file = ParquetSweep::read(File::open(&path).unwrap(), &path).unwrap();
        assert_eq!(file.parameters(), names.as_slice());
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
}
