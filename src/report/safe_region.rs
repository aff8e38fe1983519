//! The safe-region answers as text: the safe intervals of one parameter,
//! the boundary over two, and the universal chart ζ*(β) of the stiction
//! model with where a design lies on it. CSV numbers carry
//! [`CSV_DIGITS`] significant digits; JSON numbers are in their shortest
//! round-trip form. The figures are in [`crate::report::plot`].

use crate::numerics::format::format_significant;
use crate::query::safe_region::{AxisRange, Boundary2d};
use crate::report::CSV_DIGITS;

/// `, written to DIR` (or the empty text) for a table that says where its files went.
/// The safe intervals of `axis` as CSV: one `from,to` row per interval.
pub fn intervals_csv(axis: &AxisRange, intervals: &[(f64, f64)]) -> String {
    let mut csv = format!("{0}.safe_from,{0}.safe_to\n", axis.field.path());
    push_pairs("", intervals, &mut csv);
    csv
}

/// One `prefix a,b` CSV row per pair.
fn push_pairs(prefix: &str, pairs: &[(f64, f64)], csv: &mut String) {
    for (a, b) in pairs {
        csv.push_str(&format!(
            "{prefix}{},{}\n",
            format_significant(*a, CSV_DIGITS),
            format_significant(*b, CSV_DIGITS)
        ));
    }
}

/// The safe intervals of `axis` as a JSON object: the parameter, its range,
/// the intervals, the design's `current` value and the margin `target`.
pub fn intervals_json(axis: &AxisRange, intervals: &[(f64, f64)], current: f64, target: f64) -> String {
    let value = serde_json::json!({
        "param": axis.field.path(),
        "range": [axis.lo, axis.hi],
        "safe": intervals.iter().map(|(a, b)| [*a, *b]).collect::<Vec<_>>(),
        "current": current,
        "margin_target": target,
    });
    serde_json::to_string_pretty(&value).expect("plain values") + "\n"
}

/// The safe intervals of `axis` as text for a terminal.
pub fn intervals_table(axis: &AxisRange, intervals: &[(f64, f64)], current: f64) -> String {
    crate::report::advice::intervals_text(axis, intervals, current)
}

/// The title of the safe intervals' figure.
pub fn intervals_title(axis: &AxisRange, target: f64) -> String {
    format!(
        "safe intervals of {} (velocity margin > {})",
        axis.field.path(),
        format_significant(target, 6)
    )
}

/// The boundary of the safe region as CSV: `branch,x,y` rows, branches numbered from 1.
pub fn boundary_csv(region: &Boundary2d) -> String {
    let mut csv = format!("branch,{},{}\n", region.x.field.path(), region.y.field.path());
    for (k, branch) in region.branches.iter().enumerate() {
        push_pairs(&format!("{},", k + 1), branch, &mut csv);
    }
    csv
}

/// The boundary of the safe region as a JSON object: the parameters, the
/// margin `target` and the branches as lists of `[x, y]`.
pub fn boundary_json(region: &Boundary2d, target: f64) -> String {
    let branches: Vec<Vec<[f64; 2]>> = region
        .branches
        .iter()
        .map(|b| b.iter().map(|&(a, c)| [a, c]).collect())
        .collect();
    serde_json::to_string_pretty(&serde_json::json!({
        "x": region.x.field.path(), "y": region.y.field.path(), "margin_target": target, "branches": branches,
    }))
    .expect("plain values")
        + "\n"
}

/// One line on the boundary for a terminal: its points and branches.
pub fn boundary_table(region: &Boundary2d) -> String {
    let points: usize = region.branches.iter().map(Vec::len).sum();
    format!(
        "boundary of the safe region over {} and {}: {} points on {} branch(es)\n",
        region.x.field.path(),
        region.y.field.path(),
        points,
        region.branches.len(),
    )
}

/// The title of the safe region's figure.
pub fn boundary_title(region: &Boundary2d, target: f64) -> String {
    format!(
        "safe region over {} and {} (velocity margin > {})",
        region.x.field.path(),
        region.y.field.path(),
        format_significant(target, 6)
    )
}

/// The title of the universal chart's figure.
pub const CHART_TITLE: &str = "universal stick-slip chart of the stiction model";

/// The universal chart's curve as CSV: `(β, ζ*)` rows.
pub fn chart_csv(curve: &[(f64, f64)]) -> String {
    let mut csv = String::from("beta,critical_damping_ratio\n");
    push_pairs("", curve, &mut csv);
    csv
}

/// Where a design lies on the universal chart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartPoint {
    /// The design's friction drop β = (F_s − F_c)/(u √(k m)) (–).
    pub beta: f64,
    /// The design's damping ratio ζ (–).
    pub damping_ratio: f64,
    /// The critical damping ratio ζ*(β) of the chart (–).
    pub critical_damping_ratio: f64,
    /// The design's velocity margin v_min/u (–).
    pub velocity_margin: f64,
}

/// A design on the universal chart as a JSON object.
pub fn chart_point_json(p: &ChartPoint) -> String {
    serde_json::to_string_pretty(&serde_json::json!({
        "beta": p.beta, "damping_ratio": p.damping_ratio, "critical_damping_ratio": p.critical_damping_ratio,
        "velocity_margin": p.velocity_margin, "stick_slip": p.damping_ratio < p.critical_damping_ratio,
    }))
    .expect("plain values")
        + "\n"
}

/// A design on the universal chart as CSV: a header and one row.
pub fn chart_point_csv(p: &ChartPoint) -> String {
    format!(
        "beta,damping_ratio,critical_damping_ratio,velocity_margin\n{},{},{},{}\n",
        format_significant(p.beta, CSV_DIGITS),
        format_significant(p.damping_ratio, CSV_DIGITS),
        format_significant(p.critical_damping_ratio, CSV_DIGITS),
        format_significant(p.velocity_margin, CSV_DIGITS)
    )
}

/// A design on the universal chart as text for a terminal.
pub fn chart_point_table(p: &ChartPoint) -> String {
    format!(
        "this design: β = {} (friction drop), ζ = {}\ncritical damping ratio ζ*(β) = {}: {}\n",
        format_significant(p.beta, 7),
        format_significant(p.damping_ratio, 7),
        format_significant(p.critical_damping_ratio, 10),
        if p.damping_ratio > p.critical_damping_ratio {
            "no stick-slip (above the curve)"
        } else {
            "stick-slip (below the curve)"
        }
    )
}
