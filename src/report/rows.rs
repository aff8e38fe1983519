//! Sweep rows: the CSV and JSON renderers a sweep writes through, and the
//! text around the rows. Their columns are the sweep's
//! ([`Sweep::columns`]): the swept parameters as the problem file names them,
//! the metrics, and a motor drive's metrics after those.
//!
//! A row is written straight into the worker's reused byte buffer: numbers
//! by [`push_significant`] (CSV, 12 significant digits) or `ryu` (JSON,
//! shortest round trip), no `String` per number. The cells of the swept
//! parameters repeat from row to row, so each axis's cells are written once
//! per sweep ([`SweepRows`]) and copied into every row.

use crate::engine::metrics::{MetricValue, Metrics};
use crate::numerics::format::push_significant;
use crate::query::sweep::{Columns, GridPoint, RowRenderer, Sweep};
use crate::report::{push_metric_text, CSV_DIGITS, CSV_STYLE};

/// Output formats of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowFormat {
    /// One header line, then one line per point.
    Csv,
    /// One JSON array, one object per point on its own line.
    Json,
}

impl RowFormat {
    /// The file extension of its output (`csv`, `json`).
    pub fn extension(self) -> &'static str {
        match self {
            RowFormat::Csv => "csv",
            RowFormat::Json => "json",
        }
    }

    /// The text before the rows of `sweep`.
    pub fn head(self, sweep: &Sweep) -> String {
        match self {
            RowFormat::Csv => csv_header(&sweep.columns()),
            RowFormat::Json => json_frame().0.to_string(),
        }
    }

    /// The text after the rows.
    pub fn tail(self) -> &'static str {
        match self {
            RowFormat::Csv => "",
            RowFormat::Json => json_frame().1,
        }
    }

    /// The renderer of the rows of `sweep` in this format.
    pub fn rows(self, sweep: &Sweep) -> SweepRows {
        let columns = sweep.columns();
        let axes = sweep
            .grid()
            .axes()
            .iter()
            .zip(&columns.parameters)
            .map(|(axis, name)| {
                (axis.values.len() <= MAX_CACHED_VALUES).then(|| {
                    let mut cells = AxisCells::default();
                    for &v in &axis.values {
                        self.push_parameter(name, v, &mut cells.text);
                        cells.ends.push(cells.text.len());
                    }
                    cells
                })
            })
            .collect();
        SweepRows {
            format: self,
            columns,
            axes,
        }
    }

    /// The cell of one parameter value with its separator.
    fn push_parameter(self, path: &str, value: f64, out: &mut Vec<u8>) {
        match self {
            RowFormat::Csv => {
                push_significant(value, CSV_DIGITS, out);
                out.push(b',');
            }
            RowFormat::Json => {
                out.push(b'"');
                out.extend_from_slice(path.as_bytes());
                out.extend_from_slice(b"\":");
                push_json_number(Some(value), out);
                out.push(b',');
            }
        }
    }
}

/// An axis longer than this has its cells written in each row instead
/// (its cells would take more memory than they save time).
const MAX_CACHED_VALUES: usize = 1 << 16;

/// The cells of one axis's values, one after the other.
#[derive(Debug, Default)]
struct AxisCells {
    text: Vec<u8>,
    /// Where each value's cell ends in `text`.
    ends: Vec<usize>,
}

impl AxisCells {
    fn cell(&self, position: usize) -> &[u8] {
        let start = position.checked_sub(1).map_or(0, |p| self.ends[p]);
        &self.text[start..self.ends[position]]
    }
}

/// The rows of a sweep over one grid, in one format ([`RowFormat::rows`]).
#[derive(Debug)]
pub struct SweepRows {
    format: RowFormat,
    columns: Columns,
    /// Each axis's cells, written once; `None` for a long axis.
    axes: Vec<Option<AxisCells>>,
}

impl RowRenderer for SweepRows {
    fn row(&self, point: &GridPoint, metrics: &Metrics, more: bool, out: &mut Vec<u8>) {
        if self.format == RowFormat::Json {
            out.extend_from_slice(b"  {");
        }
        for (i, cells) in self.axes.iter().enumerate() {
            match cells {
                Some(cells) => out.extend_from_slice(cells.cell(point.positions[i])),
                None => self
                    .format
                    .push_parameter(&self.columns.parameters[i], point.values[i], out),
            }
        }
        match self.format {
            RowFormat::Csv => push_csv_metrics(&self.columns, metrics, out),
            // Rows are separated by commas within a range, so that every shard
            // is a valid array once framed by `[` and `]`.
            RowFormat::Json => push_json_metrics(&self.columns, metrics, more, out),
        }
    }
}

/// The metric cells of a CSV row, and the line's end.
fn push_csv_metrics(columns: &Columns, metrics: &Metrics, out: &mut Vec<u8>) {
    for (i, value) in columns.metric_values(metrics).enumerate() {
        if i > 0 {
            out.push(b',');
        }
        push_metric_text(value, "", CSV_STYLE, out);
    }
    out.push(b'\n');
}

/// A JSON number (shortest round-trip form) or `null`.
fn push_json_number(x: Option<f64>, out: &mut Vec<u8>) {
    match x {
        Some(x) if x.is_finite() => out.extend_from_slice(ryu::Buffer::new().format_finite(x).as_bytes()),
        _ => out.extend_from_slice(b"null"),
    }
}

/// The metrics of a JSON row and the object's end; a comma follows unless
/// it is the last row.
fn push_json_metrics(columns: &Columns, metrics: &Metrics, comma: bool, out: &mut Vec<u8>) {
    let cells = columns.metric_names().zip(columns.metric_values(metrics));
    for (i, (name, value)) in cells.enumerate() {
        if i > 0 {
            out.push(b',');
        }
        out.push(b'"');
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(b"\":");
        match value {
            MetricValue::Number(x) => push_json_number(x, out),
            MetricValue::Count(n) => out.extend_from_slice(itoa::Buffer::new().format(n).as_bytes()),
            MetricValue::Flag(b) => out.extend_from_slice(if b { b"true" } else { b"false" }),
        }
    }
    out.extend_from_slice(if comma { b"},\n" } else { b"}\n" });
}

/// The header line of a sweep's CSV: the swept parameters, then the metric names.
pub(crate) fn csv_header(columns: &Columns) -> String {
    let mut names: Vec<&str> = columns.parameters.iter().map(String::as_str).collect();
    for name in columns.metric_names() {
        names.push(name);
    }
    names.join(",") + "\n"
}

/// The text before and after the rows of a JSON output.
pub fn json_frame() -> (&'static str, &'static str) {
    ("[\n", "]\n")
}
