//! Renderers of an identification: its table and JSON, the identified problem
//! file, and the record beside the fitted signals as CSV.

use serde_json::{json, Map, Value};

use crate::error::Error;
use crate::identify::record::FittedRecord;
use crate::identify::{Comparison, FitQuality, Identification, SideFit};
use crate::model::units::Units;
use crate::problem::measurement::Delimiter;
use crate::report::{format_significant, metrics_json_value, table::metrics_lines, CSV_DIGITS};

fn path_map(pairs: &[(String, f64)]) -> Value {
    Value::Object(pairs.iter().map(|(p, v)| (p.clone(), json!(v))).collect::<Map<_, _>>())
}

fn side_json(side: &SideFit) -> Value {
    json!({
        "side": side.side,
        "points": side.points,
        "parameters": path_map(&side.parameters),
        "standard_errors": path_map(&side.standard_errors),
    })
}

/// A measured signal's key (`spring_force`) as its file's units name it (`spring_torque`).
pub fn signal_name(units: Units, signal: &str) -> String {
    let path = format!("measurement.{signal}");
    units
        .path(&path)
        .strip_prefix("measurement.")
        .unwrap_or(signal)
        .to_string()
}

/// The identification as a JSON value (the keys of `identify --format json`),
/// with `"units"` for a problem in rotary units and its measured signals
/// named so; its paths are linear until the text is spoken
/// ([`crate::commands::identify::json`]).
pub fn identification_json_value(answer: &Identification) -> Value {
    let units = answer.identified.units();
    let mut out = Map::new();
    out.insert("status".into(), json!(answer.status.name()));
    if let Some(reason) = &answer.reason {
        out.insert("reason".into(), json!(reason));
    }
    out.insert("measurement".into(), json!(answer.kind));
    if let Some(d) = answer.delimiter.filter(|d| *d != Delimiter::Comma) {
        out.insert("delimiter".into(), json!(d.name()));
    }
    out.insert("parameters".into(), path_map(&answer.parameters));
    out.insert("standard_errors".into(), path_map(&answer.standard_errors));
    let names: Vec<&str> = answer.standard_errors.iter().map(|(p, _)| p.as_str()).collect();
    out.insert(
        "correlation".into(),
        json!({ "parameters": names, "matrix": answer.correlation }),
    );
    let rms: Map<String, Value> = answer
        .rms_residual
        .iter()
        .map(|r| (signal_name(units, &r.signal), json!(r.rms)))
        .collect();
    out.insert("rms_residual".into(), Value::Object(rms));
    let signal_units: Map<String, Value> = answer
        .rms_residual
        .iter()
        .map(|r| (signal_name(units, &r.signal), json!(units.unit(r.unit))))
        .collect();
    out.insert("rms_residual_units".into(), Value::Object(signal_units));
    out.insert("time_offset".into(), json!(answer.time_offset));
    if let Some(force) = answer.initial_spring_force {
        out.insert("initial_spring_force".into(), json!(force));
    }
    out.insert("cycles_used".into(), json!(answer.cycles_used));
    out.insert("iterations".into(), json!(answer.iterations));
    if let Some(m) = answer.sliding_stability_margin {
        out.insert("sliding_stability_margin".into(), json!(m));
    }
    if !answer.sides.is_empty() {
        out.insert(
            "sides".into(),
            Value::Array(answer.sides.iter().map(side_json).collect()),
        );
    }
    out.insert(
        "metrics".into(),
        answer.metrics.as_ref().map_or(Value::Null, metrics_json_value),
    );
    out.insert("velocity_margin".into(), json!(answer.velocity_margin));
    if let Some(q) = &answer.quality {
        out.insert("quality".into(), serde_json::to_value(q).unwrap_or(Value::Null));
    }
    let mut value = Value::Object(out);
    crate::report::name_units(&mut value, units);
    value
}

/// The identification as a table for the terminal, named as the problem's
/// units name its quantities.
pub fn identification_table(answer: &Identification) -> String {
    let units = answer.identified.units();
    units.speak_text(&identification_table_linear(answer, units))
}

fn identification_table_linear(answer: &Identification, units: Units) -> String {
    let mut out = format!(
        "identification from a {}: {}\n",
        kind_text(answer.kind),
        answer.status.name()
    );
    if let Some(reason) = &answer.reason {
        out.push_str(&format!("  {reason}\n"));
    }
    let width = answer
        .parameters
        .iter()
        .map(|(p, _)| units.path(p).chars().count())
        .max()
        .unwrap_or(0);
    out.push_str(if answer.standard_errors.is_empty() {
        "\nparameters\n"
    } else {
        "\nparameters (± 1 standard error)\n"
    });
    for (path, value) in &answer.parameters {
        let error = answer.standard_errors.iter().find(|(p, _)| p == path).map(|e| e.1);
        let error = match error {
            Some(e) => format!(" ± {}", format_significant(e, 3)),
            None => String::new(),
        };
        out.push_str(&format!("  {path:<width$} {}{error}\n", format_significant(*value, 7)));
    }
    if answer.correlation.len() > 1 {
        out.push_str("\ncorrelation\n");
        for (i, row) in answer.correlation.iter().enumerate() {
            let cells: Vec<String> = row.iter().map(|c| format!("{c:>7.3}")).collect();
            out.push_str(&format!("  {:<width$} {}\n", answer.parameters[i].0, cells.join(" ")));
        }
    }
    if !answer.rms_residual.is_empty() {
        out.push_str("\nrms residual\n");
        for r in &answer.rms_residual {
            out.push_str(&format!(
                "  {:<width$} {} {}\n",
                signal_name(units, &r.signal),
                format_significant(r.rms, 4),
                units.unit(r.unit)
            ));
        }
    }
    if let Some(q) = &answer.quality {
        out.push_str(&quality_lines(q));
    }
    let mut facts = Vec::new();
    if let Some(t) = answer.time_offset {
        facts.push(format!(
            "a break-away of the fitted cycle at record time {} s",
            format_significant(t, 7)
        ));
    }
    if let Some(f) = answer.initial_spring_force {
        facts.push(format!(
            "the block at rest at the record's start with a spring force of {} N",
            format_significant(f, 7)
        ));
    }
    if let Some(c) = answer.cycles_used {
        facts.push(format!("{c} whole stick-slip cycles used"));
    }
    // A comma is what a CSV file is taken to be; another separator is said.
    if let Some(d) = answer.delimiter.filter(|d| *d != Delimiter::Comma) {
        facts.push(format!("the file's cells separated by {}", d.plural()));
    }
    // A summary is solved, not fitted: its count is of the steady cycles its root finding evaluated.
    if answer.kind == "summary" {
        facts.push(format!(
            "solved exactly by root finding on the exact engine ({} steady cycles evaluated)",
            answer.iterations
        ));
    } else if answer.iterations > 0 {
        facts.push(format!("{} iterations", answer.iterations));
    }
    if !facts.is_empty() {
        out.push_str(&format!("\n{}\n", facts.join("; ")));
    }
    if let Some(m) = answer.sliding_stability_margin {
        let verdict = if m < 0.0 {
            "falling friction curve at the drive velocity: stick-slip is predicted"
        } else {
            "the friction curve does not fall faster than the damping holds it at the drive velocity"
        };
        out.push_str(&format!(
            "sliding stability margin {} N·s/m ({verdict})\n",
            format_significant(m, 4)
        ));
    }
    for side in &answer.sides {
        let values: Vec<String> = side
            .parameters
            .iter()
            .map(|(p, v)| format!("{p} = {}", format_significant(*v, 5)))
            .collect();
        out.push_str(&format!(
            "{} velocities ({} points): {}\n",
            side.side,
            side.points,
            values.join(", ")
        ));
    }
    if let (Some(metrics), Some(margin)) = (&answer.metrics, answer.velocity_margin) {
        out.push_str(&format!(
            "\nthe identified design (velocity margin {}):\n",
            format_significant(margin, 6)
        ));
        out.push_str(&metrics_lines(metrics, units));
    }
    out
}

/// A fit's quality on a friction record's sliding samples, as lines.
fn quality_lines(q: &FitQuality) -> String {
    format!(
        "\nover the {} sliding samples: rms residual {} N (the record's noise {} N), R² = {}, AIC {}, BIC {}, \
         lag-1 autocorrelation of the residual {}\n",
        q.samples,
        format_significant(q.rms, 4),
        format_significant(q.noise, 3),
        format_significant(q.r_squared, 5),
        format_significant(q.aic, 7),
        format_significant(q.bic, 7),
        format_significant(q.lag1_autocorrelation, 3),
    )
}

fn kind_text(kind: &str) -> &str {
    match kind {
        "friction_record" => "friction record",
        "record" => "time record",
        "curve" => "friction curve",
        "summary" => "cycle summary",
        other => other,
    }
}

/// The identified problem as a TOML file in the units of the problem it came
/// from, with a header saying where it came from.
pub fn identified_toml(answer: &Identification, source: &str) -> Result<String, Error> {
    let unwritable =
        |e: &dyn std::fmt::Display| Error::Internal(format!("the identified problem does not serialise as TOML: {e}"));
    let units = answer.identified.units();
    let mut table = toml::Table::try_from(&answer.identified).map_err(|e| unwritable(&e))?;
    units.name_table(&mut table);
    let body = toml::to_string(&table).map_err(|e| unwritable(&e))?;
    let fitted: Vec<String> = answer
        .parameters
        .iter()
        .map(|(p, v)| {
            let error = answer.standard_errors.iter().find(|(q, _)| q == p);
            match error {
                Some((_, e)) => format!(
                    "#   {} = {} ± {}",
                    units.path(p),
                    format_significant(*v, CSV_DIGITS),
                    format_significant(*e, 3)
                ),
                None => format!("#   {} = {}", units.path(p), format_significant(*v, CSV_DIGITS)),
            }
        })
        .collect();
    Ok(format!(
        "# Identified by `stickslip identify {source}` (status {}), ready for min-damping and design.\n# Fitted:\n{}\n\n{body}",
        answer.status.name(),
        fitted.join("\n")
    ))
}

/// The record beside the fitted signals: `t`, then per signal measured, fitted
/// and residual columns.
/// The signals are named as the problem's `units` name them.
pub fn fitted_record_csv(record: &FittedRecord, units: Units) -> String {
    let mut out = String::from("t");
    if record.velocity.is_some() {
        out.push(',');
        out.push_str(&signal_name(units, "velocity"));
    }
    for s in &record.signals {
        out.push_str(&format!(
            ",{0}_measured,{0}_fitted,{0}_residual",
            signal_name(units, s.key)
        ));
    }
    out.push('\n');
    for (i, &t) in record.time.iter().enumerate() {
        out.push_str(&format_significant(t, CSV_DIGITS));
        if let Some(v) = &record.velocity {
            out.push(',');
            out.push_str(&format_significant(v[i], CSV_DIGITS));
        }
        for s in &record.signals {
            for v in [s.measured[i], s.fitted[i], s.measured[i] - s.fitted[i]] {
                out.push(',');
                out.push_str(&format_significant(v, CSV_DIGITS));
            }
        }
        out.push('\n');
    }
    out
}

/// A comparison of friction models as a table for the terminal: the models side by
/// side, the verdict, then each model's own identification.
pub fn comparison_table(comparison: &Comparison) -> String {
    let Some(first) = comparison.fits.first() else {
        return String::new();
    };
    let units = first.answer.identified.units();
    let mut out = String::from("friction models compared");
    if let Some(q) = comparison.fits.iter().find_map(|f| f.answer.quality) {
        out.push_str(&format!(
            " on the {} sliding samples of the friction record (the record's noise {} N)",
            q.samples,
            format_significant(q.noise, 3)
        ));
    }
    out.push_str(":\n\n");
    let rms = format!("rms residual {}", units.unit("N"));
    let header = [
        "model",
        "k",
        "status",
        rms.as_str(),
        "R²",
        "AIC",
        "BIC",
        "ΔBIC",
        "lag-1 autocorr.",
    ];
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|h| h.to_string()).collect()];
    for f in &comparison.fits {
        let q = f.answer.quality;
        let cell = |x: Option<f64>, digits: usize| x.map_or("–".to_string(), |x| format_significant(x, digits));
        rows.push(vec![
            f.model.name().to_string(),
            f.answer.parameters.len().to_string(),
            f.answer.status.name().to_string(),
            cell(q.map(|q| q.rms), 4),
            cell(q.map(|q| q.r_squared), 5),
            cell(q.map(|q| q.aic), 7),
            cell(q.map(|q| q.bic), 7),
            cell(f.delta_bic, 4),
            cell(q.map(|q| q.lag1_autocorrelation), 3),
        ]);
    }
    let widths: Vec<usize> = (0..header.len())
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    for row in &rows {
        let cells: Vec<String> = row
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(c, (cell, w))| {
                let pad = w - cell.chars().count();
                if c == 0 || c == 2 {
                    format!("{cell}{}", " ".repeat(pad))
                } else {
                    format!("{}{cell}", " ".repeat(pad))
                }
            })
            .collect();
        out.push_str(&format!("  {}\n", cells.join("  ").trim_end()));
    }
    out.push_str(&format!("\nrecommended: {}\n", comparison.verdict));
    let structured: Vec<&str> = comparison
        .fits
        .iter()
        .filter(|f| f.structured)
        .map(|f| f.model.name())
        .collect();
    if !structured.is_empty() {
        out.push_str(&format!(
            "leaving structure in the residual (lag-1 autocorrelation above {}), so not explaining the record: {}\n",
            crate::identify::models::STRUCTURE_LIMIT,
            structured.join(", ")
        ));
    }
    for f in &comparison.fits {
        out.push_str(&format!("\n── {} ──\n", f.model.name()));
        out.push_str(&identification_table_linear(&f.answer, units));
    }
    units.speak_text(&out)
}

/// A comparison of friction models as a JSON value: `models` (each model's fit
/// with its ΔBIC and structure flag), `recommended` and `verdict`.
pub fn comparison_json_value(comparison: &Comparison) -> Value {
    let models: Vec<Value> = comparison
        .fits
        .iter()
        .map(|f| {
            json!({
                "model": f.model.name(),
                "delta_bic": f.delta_bic,
                "structured_residual": f.structured,
                "identification": identification_json_value(&f.answer),
            })
        })
        .collect();
    json!({
        "models": models,
        "recommended": comparison.recommended.map(|m| m.name()),
        "verdict": comparison.verdict,
    })
}

/// Friction records' measured and fitted forces of several models beside each
/// other: `t`, `velocity`, `friction_force_measured`, then `friction_force_MODEL`
/// per model.
pub fn fitted_models_csv(fits: &[(&str, FittedRecord)], units: Units) -> String {
    let Some((_, first)) = fits.first() else {
        return String::new();
    };
    let force = signal_name(units, "friction_force");
    let velocity = signal_name(units, "velocity");
    let mut out = format!("t,{velocity},{force}_measured");
    for (model, _) in fits {
        out.push_str(&format!(",{force}_{model}"));
    }
    out.push('\n');
    let measured = first.signals.first().map(|s| s.measured.as_slice()).unwrap_or_default();
    let v = first.velocity.as_deref().unwrap_or_default();
    for (i, &t) in first.time.iter().enumerate() {
        let mut cells = vec![t, v.get(i).copied().unwrap_or(f64::NAN), measured[i]];
        for (_, fit) in fits {
            cells.push(fit.signals.first().map_or(f64::NAN, |s| s.fitted[i]));
        }
        let text: Vec<String> = cells.iter().map(|c| format_significant(*c, CSV_DIGITS)).collect();
        out.push_str(&text.join(","));
        out.push('\n');
    }
    out
}
