//! Pure renderers: each turns results into text or bytes and touches no file
//! (files are written in one place, the `io` layer above this one).

pub mod advice;
pub mod csv;
pub mod document;
pub mod parquet;
pub mod plot;
pub mod rows;
pub mod safe_region;
pub mod table;

use crate::engine::metrics::{MetricValue, Metrics};
pub use crate::numerics::format::format_significant;
use crate::query::sweep::Grid;

/// Significant digits of numbers in every CSV output (sweep rows, metrics,
/// series, comparisons, advisor answers) and of the values an advisor table
/// states exactly (parameters left unchanged); other table numbers have 7,
/// the report's 4 or 7.
pub const CSV_DIGITS: usize = 12;

/// How [`metric_text`] writes a metric value.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MetricStyle<'a> {
    /// Significant digits of a number.
    pub digits: usize,
    /// The text of an undefined number (no stick-slip, or not seen in the run).
    pub missing: &'a str,
    /// The texts of a flag that is set and one that is not.
    pub flag: [&'a str; 2],
}

/// CSV cells: 12 digits, empty where undefined, flags `true`/`false`.
pub(crate) const CSV_STYLE: MetricStyle<'static> = MetricStyle {
    digits: CSV_DIGITS,
    missing: "",
    flag: ["true", "false"],
};

/// A metric value as text: a number at `style.digits` significant digits
/// followed by ` unit` (when `unit` is not empty), a count as itself, a flag
/// as one of `style.flag`.
pub(crate) fn metric_text(value: MetricValue, unit: &str, style: MetricStyle) -> String {
    match value {
        MetricValue::Number(Some(x)) if unit.is_empty() => format_significant(x, style.digits),
        MetricValue::Number(Some(x)) => format!("{} {unit}", format_significant(x, style.digits)),
        MetricValue::Number(None) => style.missing.to_string(),
        MetricValue::Count(n) => n.to_string(),
        MetricValue::Flag(b) => style.flag[usize::from(!b)].to_string(),
    }
}

/// A metric value as CSV text: empty where undefined.
pub fn metric_cell(value: MetricValue) -> String {
    metric_text(value, "", CSV_STYLE)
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
pub(crate) fn json_sweep_row(grid: &Grid, values: &[f64], metrics: &Metrics, comma: bool, out: &mut String) {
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
pub(crate) fn metrics_json_value(metrics: &Metrics) -> serde_json::Value {
    serde_json::to_value(metrics).expect("metrics are plain numbers")
}

/// Metrics as one JSON object keyed by metric name (null where undefined).
pub fn metrics_json(metrics: &Metrics) -> String {
    serde_json::to_string_pretty(metrics).expect("metrics are plain numbers") + "\n"
}

/// Metrics of several models, and each one's relative differences to the first.
pub fn comparison_json(results: &[(crate::model::friction::FrictionModel, Metrics)]) -> String {
    let differences = crate::query::compare::relative_differences(results);
    let models: Vec<serde_json::Value> = results
        .iter()
        .zip(&differences)
        .map(|((model, m), differences)| {
            let diffs: serde_json::Map<String, serde_json::Value> = crate::engine::metrics::METRIC_NAMES
                .iter()
                .zip(differences)
                .filter_map(|(name, d)| d.map(|d| (name.to_string(), serde_json::json!(d))))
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
