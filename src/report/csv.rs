//! CSV renderers. Numbers at [`CSV_DIGITS`] significant digits.

use crate::engine::metrics::{Metrics, METRIC_NAMES};
use crate::engine::trajectory::State;
use crate::model::units::Units;
use crate::numerics::format::push_significant;
use crate::report::{format_significant, metric_cell, CSV_DIGITS};

/// Header and one row of metrics.
/// The steady-oscillation metrics follow the others (sweep rows leave them out),
/// then a motor drive's.
pub fn metrics_csv(metrics: &Metrics) -> String {
    let entries = metrics
        .entries()
        .into_iter()
        .chain(metrics.oscillation_entries())
        .chain(metrics.drive.iter().flat_map(|d| d.entries()));
    let (names, row): (Vec<&str>, Vec<String>) = entries.map(|(name, _, v)| (name, metric_cell(v))).unzip();
    format!("{}\n{}\n", names.join(","), row.join(","))
}

/// A time series: `t,x,v,friction_force,mode`, one row per sample, then
/// `motor_speed,motor_torque` where the samples carry a motor; in rotary
/// `units` the load's columns are `t,angle,speed,friction_torque,mode`.
pub fn series_csv(samples: &[State], units: Units) -> String {
    let motor = samples.first().is_some_and(|s| s.motor.is_some());
    let mut out = Vec::with_capacity(if motor { 104 } else { 64 } * samples.len() + 48);
    out.extend_from_slice(match units {
        Units::Linear => b"t,x,v,friction_force,mode",
        Units::Rotary => b"t,angle,speed,friction_torque,mode".as_slice(),
    });
    if motor {
        out.extend_from_slice(b",motor_speed,motor_torque");
    }
    out.push(b'\n');
    for s in samples {
        for value in [s.t, s.x, s.v, s.friction_force] {
            push_significant(value, CSV_DIGITS, &mut out);
            out.push(b',');
        }
        out.extend_from_slice(s.mode.name().as_bytes());
        if let Some(m) = s.motor {
            for value in [m.speed, m.torque] {
                out.push(b',');
                push_significant(value, CSV_DIGITS, &mut out);
            }
        }
        out.push(b'\n');
    }
    String::from_utf8(out).expect("numbers and mode names are ASCII")
}

/// One row of metrics per model, then one row of relative differences to the first model per model.
pub fn comparison_csv(results: &[(crate::model::friction::FrictionModel, Metrics)]) -> String {
    let names: Vec<&str> = results.first().map_or(METRIC_NAMES.to_vec(), |(_, m)| {
        m.entries_with_drive().iter().map(|e| e.0).collect()
    });
    let mut out = format!("model,row,{}\n", names.join(","));
    for (model, m) in results {
        let cells: Vec<String> = m
            .entries_with_drive()
            .into_iter()
            .map(|(_, _, v)| metric_cell(v))
            .collect();
        out.push_str(&format!("{},value,{}\n", model.name(), cells.join(",")));
    }
    let differences = crate::query::compare::relative_differences(results);
    for ((model, _), differences) in results.iter().zip(differences) {
        let cells: Vec<String> = differences
            .into_iter()
            .map(|d| d.flatten().map_or(String::new(), |d| format_significant(d, CSV_DIGITS)))
            .collect();
        out.push_str(&format!("{},relative_difference,{}\n", model.name(), cells.join(",")));
    }
    out
}
