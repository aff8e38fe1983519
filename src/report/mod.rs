//! Pure renderers: each turns results into text or bytes and opens no file
//! (files are written in one place, the `io` layer above this one).

pub mod advice;
pub mod csv;
pub mod document;
pub mod identify;
#[cfg(feature = "parquet")]
pub mod parquet;
pub mod plot;
pub mod risk;
pub mod rows;
pub mod safe_region;
pub mod shard;
pub mod table;

use crate::engine::metrics::{MetricValue, Metrics};
pub use crate::numerics::format::format_significant;
use crate::numerics::format::push_significant;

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
    let mut out = Vec::new();
    push_metric_text(value, unit, style, &mut out);
    String::from_utf8(out).expect("metric text is UTF-8")
}

/// [`metric_text`] appended to `out`, without allocating.
pub(crate) fn push_metric_text(value: MetricValue, unit: &str, style: MetricStyle, out: &mut Vec<u8>) {
    match value {
        MetricValue::Number(Some(x)) => {
            push_significant(x, style.digits, out);
            if !unit.is_empty() {
                out.push(b' ');
                out.extend_from_slice(unit.as_bytes());
            }
        }
        // Empty in CSV: nothing to copy.
        MetricValue::Number(None) if style.missing.is_empty() => {}
        MetricValue::Number(None) => out.extend_from_slice(style.missing.as_bytes()),
        MetricValue::Count(n) => out.extend_from_slice(itoa::Buffer::new().format(n).as_bytes()),
        MetricValue::Flag(b) => out.extend_from_slice(style.flag[usize::from(!b)].as_bytes()),
    }
}

/// A metric value as a CSV cell: 12 digits, empty where undefined, flags `true`/`false`.
pub fn metric_cell(value: MetricValue) -> String {
    metric_text(value, "", CSV_STYLE)
}

/// Metrics as a JSON value keyed by metric name (null where undefined).
pub(crate) fn metrics_json_value(metrics: &Metrics) -> serde_json::Value {
    serde_json::to_value(metrics).expect("metrics are plain numbers")
}

/// Metrics as one JSON object keyed by metric name (null where undefined).
pub fn metrics_json(metrics: &Metrics) -> String {
    serde_json::to_string_pretty(metrics).expect("metrics are plain numbers") + "\n"
}

/// Metrics of several models, and each one's relative differences to the
/// first, with `"units"` for a problem in rotary `units`.
pub fn comparison_json(
    results: &[(crate::model::friction::FrictionModel, Metrics)],
    units: crate::model::units::Units,
) -> String {
    let differences = crate::query::compare::relative_differences(results);
    let models: Vec<serde_json::Value> = results
        .iter()
        .zip(&differences)
        .map(|((model, m), differences)| {
            let diffs: serde_json::Map<String, serde_json::Value> = m
                .entries_with_drive()
                .into_iter()
                .zip(differences)
                .filter_map(|((name, ..), d)| d.map(|d| (name.to_string(), serde_json::json!(d))))
                .collect();
            serde_json::json!({ "model": model.name(), "metrics": metrics_json_value(m), "relative_difference": diffs })
        })
        .collect();
    let mut value = serde_json::json!({ "reference": results.first().map(|r| r.0.name()), "models": models });
    name_units(&mut value, units);
    serde_json::to_string_pretty(&value).expect("plain values") + "\n"
}

/// Name the units of an answer's parameters in its JSON object: `"units":
/// "rotary"` for a rotary problem; a linear problem's JSON is as it always was.
pub(crate) fn name_units(value: &mut serde_json::Value, units: crate::model::units::Units) {
    if let (crate::model::units::Units::Rotary, Some(object)) = (units, value.as_object_mut()) {
        object.insert("units".to_string(), units.name().into());
    }
}
