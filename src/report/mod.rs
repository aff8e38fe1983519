//! Pure renderers: each turns results into text or bytes and touches no file
//! (files are written in one place, [`crate::output`]).

pub mod csv;
pub mod plot;
pub mod table;

use crate::metrics::{MetricValue, Metrics};
pub use crate::numbers::format_significant;

/// Significant digits of numbers in CSV and table outputs.
pub const CSV_DIGITS: usize = 12;

/// A metric value as CSV text: empty where undefined.
pub fn metric_cell(value: MetricValue) -> String {
    match value {
        MetricValue::Number(Some(x)) => format_significant(x, CSV_DIGITS),
        MetricValue::Number(None) => String::new(),
        MetricValue::Count(n) => n.to_string(),
        MetricValue::Flag(b) => b.to_string(),
    }
}

/// Metrics as one JSON object keyed by metric name (null where undefined).
pub fn metrics_json(metrics: &Metrics) -> String {
    serde_json::to_string_pretty(metrics).expect("metrics are plain numbers") + "\n"
}
