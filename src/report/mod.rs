//! Pure renderers: each turns results into text or bytes and touches no file
//! (files are written in one place, [`crate::output`]).

pub mod csv;
pub mod plot;
pub mod table;

use crate::metrics::{MetricValue, Metrics};

/// A number at `digits` significant digits, in its shortest form
/// (`7.158096`, `1.5e-7`); used wherever text is meant to be read or diffed.
pub fn format_significant(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let rounded: f64 = format!("{:.*e}", digits.saturating_sub(1), x).parse().unwrap_or(x);
    let magnitude = rounded.abs().log10();
    if (-5.0..15.0).contains(&magnitude) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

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
