//! Sweep rows: the CSV and JSON renderers a sweep writes through, and the
//! text around the rows.

use crate::engine::metrics::{Metrics, METRIC_NAMES};
use crate::query::sweep::{Grid, RowRenderer};
use crate::report::{csv::sweep_csv_row, json_sweep_row};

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

    /// The text before the rows of a sweep over `grid`.
    pub fn head(self, grid: &Grid) -> String {
        match self {
            RowFormat::Csv => csv_header(grid),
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
}

impl RowRenderer for RowFormat {
    fn row(&self, grid: &Grid, values: &[f64], metrics: &Metrics, more: bool, out: &mut String) {
        match self {
            RowFormat::Csv => sweep_csv_row(values, metrics, out),
            // Rows are separated by commas within a range, so that every shard
            // is a valid array once framed by `[` and `]`.
            RowFormat::Json => json_sweep_row(grid, values, metrics, more, out),
        }
    }
}

/// The header line of a sweep's CSV: the swept paths, then the metric names.
pub(crate) fn csv_header(grid: &Grid) -> String {
    let mut names: Vec<&str> = grid.axes.iter().map(|a| a.field.path()).collect();
    names.extend(METRIC_NAMES);
    names.join(",") + "\n"
}

/// The text before and after the rows of a JSON output.
pub fn json_frame() -> (&'static str, &'static str) {
    ("[\n", "]\n")
}
