//! Readable text tables.

use crate::metrics::{MetricValue, Metrics};
use crate::params::Design;
use crate::report::format_significant;

/// The design's parameters and its metrics, as a table for a terminal.
pub fn simulation_table(title: Option<&str>, design: &Design, metrics: &Metrics) -> String {
    let friction = design.friction();
    let mut out = String::new();
    if let Some(title) = title {
        out.push_str(title);
        out.push('\n');
    }
    out.push_str(&format!(
        "design: m = {} kg, k = {} N/m, c = {} N·s/m (ζ = {}), u = {} m/s, F_c = {} N, F_s = {} N, {} friction, damper {}\n\n",
        format_significant(design.mass(), 6),
        format_significant(design.stiffness(), 6),
        format_significant(design.damping(), 6),
        format_significant(design.damping_ratio(), 6),
        format_significant(design.drive_velocity(), 6),
        format_significant(friction.kinetic_force, 6),
        format_significant(friction.static_force, 6),
        friction.model.name(),
        design.damper().name(),
    ));
    out.push_str(&metrics_lines(metrics));
    out
}

/// One line per metric: name, value and unit.
pub fn metrics_lines(metrics: &Metrics) -> String {
    let mut out = String::new();
    for (name, unit, value) in metrics.entries() {
        let text = match value {
            MetricValue::Number(Some(x)) => format!("{} {unit}", format_significant(x, 7)),
            MetricValue::Number(None) => "—".to_string(),
            MetricValue::Count(n) => n.to_string(),
            MetricValue::Flag(true) => "yes".to_string(),
            MetricValue::Flag(false) => "no".to_string(),
        };
        out.push_str(&format!("  {name:<16} {}\n", text.trim_end()));
    }
    out
}
