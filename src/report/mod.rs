//! Pure renderers: each turns results into text or bytes and touches no file
//! (files are written in one place, [`crate::io::files`]).

pub mod advice;
pub mod csv;
pub mod document;
pub mod plot;
pub mod rows;
pub mod safe_region;
pub mod table;

use crate::engine::metrics::{MetricValue, Metrics};
pub use crate::numerics::format::format_significant;
use crate::query::sweep::Grid;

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

/// A JSON number (shortest round-trip form) or `null`.
fn push_json_number(x: Option<f64>, out: &mut String) {
    match x {
        Some(x) if x.is_finite() => out.push_str(ryu::Buffer::new().format_finite(x)),
        _ => out.push_str("null"),
    }
}

/// One sweep point as a JSON object on one line: parameter paths, then
/// metrics; a comma follows unless it is the last row.
pub fn json_sweep_row(grid: &Grid, values: &[f64], metrics: &Metrics, comma: bool, out: &mut String) {
    out.push_str("  {");
    for (axis, &v) in grid.axes.iter().zip(values) {
        out.push('"');
        out.push_str(axis.field.path());
        out.push_str("\":");
        push_json_number(Some(v), out);
        out.push(',');
    }
    for (i, (name, _, value)) in metrics.entries().into_iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push('"');
        out.push_str(name);
        out.push_str("\":");
        match value {
            MetricValue::Number(x) => push_json_number(x, out),
            MetricValue::Count(n) => out.push_str(itoa::Buffer::new().format(n)),
            MetricValue::Flag(b) => out.push_str(if b { "true" } else { "false" }),
        }
    }
    out.push_str(if comma { "},\n" } else { "}\n" });
}

/// Metrics as a JSON value keyed by metric name (null where undefined).
pub fn metrics_json_value(metrics: &Metrics) -> serde_json::Value {
    serde_json::to_value(metrics).expect("metrics are plain numbers")
}

/// Metrics as one JSON object keyed by metric name (null where undefined).
pub fn metrics_json(metrics: &Metrics) -> String {
    serde_json::to_string_pretty(metrics).expect("metrics are plain numbers") + "\n"
}

/// Metrics of several models, and each one's relative differences to the first.
pub fn comparison_json(results: &[(crate::model::friction::FrictionModel, Metrics)]) -> String {
    use crate::query::compare::relative_difference;
    let first = results.first().map(|r| r.1.values());
    let models: Vec<serde_json::Value> = results
        .iter()
        .map(|(model, m)| {
            let diffs: serde_json::Map<String, serde_json::Value> = m
                .entries()
                .into_iter()
                .zip(first.unwrap_or(m.values()))
                .filter_map(|((name, _, v), f)| match (v, f) {
                    (MetricValue::Number(v), MetricValue::Number(f)) => {
                        Some((name.to_string(), serde_json::json!(relative_difference(v, f))))
                    }
                    _ => None,
                })
                .collect();
            serde_json::json!({ "model": model.name(), "metrics": metrics_json_value(m), "relative_difference": diffs })
        })
        .collect();
    serde_json::to_string_pretty(
        &serde_json::json!({ "reference": results.first().map(|r| r.0.name()), "models": models }),
    )
    .expect("plain values")
        + "\n"
}
