//! Readable text tables.

use crate::engine::metrics::Metrics;
use crate::model::design::Design;
use crate::model::drive::Drive;
use crate::model::units::Units;
use crate::report::{format_significant, metric_text, MetricStyle};

/// Numbers at 7 significant digits, flags as yes/no, `missing` for an undefined number.
fn readable(missing: &str) -> MetricStyle<'_> {
    MetricStyle {
        digits: 7,
        missing,
        flag: ["yes", "no"],
    }
}

/// The design's parameters and its metrics, as a table for a terminal.
pub fn simulation_table(title: Option<&str>, design: &Design, metrics: &Metrics) -> String {
    let friction = design.friction();
    let mut out = String::new();
    if let Some(title) = title {
        out.push_str(title);
        out.push('\n');
    }
    let units = design.units();
    let u = |unit| units.unit(unit);
    // The load's symbols: a block's mass and forces, or a rotor's inertia and torques.
    let [mass, speed, kinetic, static_] = match units {
        Units::Linear => ["m", "u", "F_c", "F_s"],
        Units::Rotary => ["J", "Ω", "T_c", "T_s"],
    };
    out.push_str(&format!(
        "design: {mass} = {} {}, k = {} {}, c = {} {} (ζ = {}), {speed} = {} {}, {kinetic} = {} {}, {static_} = {} {}, {} friction, damper {}\n",
        format_significant(design.mass(), 6),
        u("kg"),
        format_significant(design.stiffness(), 6),
        u("N/m"),
        format_significant(design.damping(), 6),
        u("N·s/m"),
        format_significant(design.damping_ratio(), 6),
        format_significant(design.drive_velocity(), 6),
        u("m/s"),
        format_significant(friction.kinetic_force(), 6),
        u("N"),
        format_significant(friction.static_force(), 6),
        u("N"),
        friction.model().name(),
        design.damper().name(),
    ));
    if let Some(drive) = drive_text(design.drive(), units) {
        out.push_str(&drive);
        out.push('\n');
    }
    out.push('\n');
    out.push_str(&metrics_lines(metrics, units));
    out
}

/// The motor of a motor drive in one line (its inertia, gains and torque
/// limit) in `units`; `None` for the ideal drive, which the design line already describes.
pub fn drive_text(drive: Drive, units: Units) -> Option<String> {
    let motor = drive.motor()?;
    let u = |unit| units.unit(unit);
    let limit = match motor.torque_limit {
        Some(limit) => format!("torque limit {} {}", format_significant(limit, 6), u("N")),
        None => "no torque limit".to_string(),
    };
    // A rotary load's inertia is `J` already.
    let inertia = match units {
        Units::Linear => "J",
        Units::Rotary => "J_m",
    };
    Some(format!(
        "drive: motor under PI speed control, {inertia} = {} {}, k_p = {} {}, k_i = {} {}, {limit}",
        format_significant(motor.inertia, 6),
        u("kg"),
        format_significant(motor.kp, 6),
        u("N·s/m"),
        format_significant(motor.ki, 6),
        u("N/m"),
    ))
}

/// One line per metric: name, value and unit, the names in a column as wide as the longest;
/// a motor drive's metrics after the oscillation's.
pub(crate) fn metrics_lines(metrics: &Metrics, units: Units) -> String {
    const STABILITY: &str = "sliding_stability_margin";
    let entries: Vec<_> = metrics
        .entries()
        .into_iter()
        .chain(metrics.oscillation_entries())
        .chain(metrics.drive.iter().flat_map(|d| d.entries()))
        .collect();
    let width = entries
        .iter()
        .map(|(name, _, _)| name.chars().count())
        .chain(metrics.sliding_stability_margin.map(|_| STABILITY.len()))
        .max()
        .unwrap_or(0);
    let mut out = String::new();
    for (name, unit, value) in entries {
        let missing = if metrics.is_undetermined(name) {
            "undetermined"
        } else {
            "—"
        };
        let text = metric_text(value, units.unit(unit), readable(missing));
        out.push_str(&format!("  {name:<width$} {}\n", text.trim_end()));
    }
    if let Some(m) = metrics.sliding_stability_margin {
        let verdict = if m < 0.0 {
            "steady sliding unstable"
        } else {
            "steady sliding stable"
        };
        out.push_str(&format!(
            "  {STABILITY:<width$} {} {} ({verdict})\n",
            format_significant(m, 7),
            units.unit("N·s/m")
        ));
    }
    out
}

/// A relative difference as a percentage to 3 decimals; one that rounds to
/// zero is `0.000%`, never `-0.000%`.
fn percent_text(difference: f64) -> String {
    let text = format!("{:+.3}%", 100.0 * difference);
    match text.trim_start_matches(['+', '-']) {
        "0.000%" => "0.000%".to_string(),
        _ => text,
    }
}

/// Metrics of several models side by side, with the relative difference of
/// each to the first model, their units named as `units` name them.
pub fn comparison_table(results: &[(crate::model::friction::FrictionModel, Metrics)], units: Units) -> String {
    let differences = crate::query::compare::relative_differences(results);
    let rows = results.first().map_or(Vec::new(), |(_, m)| m.entries_with_drive());
    let label = |name: &str, unit: &str| match unit {
        "" => name.to_string(),
        unit => format!("{name} [{}]", units.unit(unit)),
    };
    // The nine metrics' column as it always was; a drive's longer names get
    // room for the longest.
    let width = match results.first().and_then(|(_, m)| m.drive) {
        None => 18,
        Some(_) => rows
            .iter()
            .map(|(n, u, _)| label(n, u).chars().count() + 1)
            .max()
            .unwrap_or(18),
    };
    let mut out = format!("{:<width$}", "metric");
    for (i, (model, _)) in results.iter().enumerate() {
        out.push_str(&format!("{:>16}", model.name()));
        if i > 0 {
            out.push_str(&format!("{:>12}", "Δ rel"));
        }
    }
    out.push('\n');
    for (k, (name, unit, _)) in rows.into_iter().enumerate() {
        out.push_str(&format!("{:<width$}", label(name, unit)));
        for (i, (_, m)) in results.iter().enumerate() {
            let value = m.entries_with_drive()[k].2;
            out.push_str(&format!("{:>16}", metric_text(value, "", readable("—"))));
            if i > 0 {
                let diff = differences[i][k].flatten();
                out.push_str(&format!("{:>12}", diff.map_or("".into(), percent_text)));
            }
        }
        out.push('\n');
    }
    out
}
