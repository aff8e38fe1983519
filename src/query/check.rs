//! `stickslip check`: every section of a problem file checked on its own,
//! every problem reported at once (a field that depends on a bad one is not
//! judged again).

use crate::engine::method::{Engine, Method};
use crate::engine::metrics::METRIC_NAMES;
use crate::error::{count, Error, InputError, Place};
use crate::problem::fields::Field;
use crate::problem::spec::ProblemSpec;
use crate::problem::tables::dotted_leaves;
use crate::query::advisor::Advisor;
use crate::query::figures::validate_figures;
use crate::query::guideline::validate_report;
use crate::query::sweep::{Sweep, Workers};

/// Most sweep points `check` validates (an even sample of larger grids).
pub const MAX_CHECKED_POINTS: u64 = 1 << 20;

/// Bad sweep points `check` lists (it counts them all).
pub const MAX_LISTED_POINTS: usize = 20;

/// Every bad point of the points `check` validates, after the parallel check
/// found the first (`first`): the first [`MAX_LISTED_POINTS`] and the count.
fn every_bad_point(sweep: &Sweep, first: Error) -> Error {
    if !matches!(first, Error::SweepPoint { .. }) {
        return first;
    }
    let total = sweep.grid.len();
    let checked = total.min(MAX_CHECKED_POINTS);
    // The same points as `validate_sample`: all of them, or an even spread with both ends.
    let index = |k: u64| {
        if total <= MAX_CHECKED_POINTS {
            k
        } else {
            (u128::from(k) * u128::from(total - 1) / u128::from(MAX_CHECKED_POINTS - 1)) as u64
        }
    };
    let mut values = vec![0.0; sweep.grid.axes.len()];
    let mut listed = Vec::new();
    let mut bad = 0u64;
    for i in (0..checked).map(index) {
        if let Err(reason) = sweep.scenario_at(i, &mut values).validate_for_simulation() {
            bad += 1;
            if listed.len() < MAX_LISTED_POINTS {
                listed.push(Error::SweepPoint {
                    index: i,
                    parameters: sweep.describe(i),
                    reason: Box::new(reason.into()),
                });
            }
        }
    }
    match bad {
        // Nothing found again (cannot happen): the parallel check's point stands.
        0 => first,
        1 => listed.pop().unwrap_or(first),
        count => Error::SweepPoints {
            count,
            checked,
            total,
            first: listed,
        },
    }
}

/// A summary of a valid problem, or every problem found.
pub fn check(spec: &ProblemSpec) -> Result<String, Vec<Error>> {
    let mut errors: Vec<Error> = Vec::new();
    let mut summary = Vec::new();
    let design = match spec.scenario().design.validate_all() {
        Ok(d) => Some(d),
        Err(list) => {
            errors.extend(list.into_iter().map(Error::from));
            None
        }
    };
    if let Some(d) = &design {
        summary.push(format!("{} design", d.friction().model().name()));
        match spec.scenario().validate().and_then(|_| Method::of(&spec.simulation, d)) {
            Ok(method) => summary.push(
                match method.engine() {
                    Engine::Exact => "exact engine",
                    Engine::Numerical => "numerical engine",
                }
                .to_string(),
            ),
            Err(e) => errors.push(e.into()),
        }
    }
    // [compare]: the values of the other models' keys, and no own-model keys there.
    errors.extend(spec.compare_problems().into_iter().map(Error::from));
    if let Some(c) = &spec.compare {
        let given: Vec<&str> = [(c.stribeck.is_some(), "stribeck"), (c.lugre.is_some(), "lugre")]
            .into_iter()
            .filter_map(|(given, name)| given.then_some(name))
            .collect();
        if !given.is_empty() {
            summary.push(format!("compare keys of {}", given.join(" and ")));
        }
    }
    let mut figures_checked = false;
    if spec.sweep.is_some() {
        match Sweep::from_spec(spec) {
            Ok(sweep) => {
                let total = sweep.grid.len();
                summary.push(format!("a sweep of {total} points"));
                // Bounded work whatever the grid's size: beyond the limit an
                // even sample of the grid is checked, and the summary says so.
                match Workers::new(None) {
                    Ok(workers) => {
                        if let Err(e) = sweep.validate_sample(MAX_CHECKED_POINTS, &workers) {
                            errors.push(every_bad_point(&sweep, e));
                        }
                        if total > MAX_CHECKED_POINTS {
                            summary.push(format!(
                                "{MAX_CHECKED_POINTS} of its points checked, evenly spread (the limit of check; \
                                 sweep checks every point of its range before it starts)"
                            ));
                        }
                    }
                    Err(e) => errors.push(e),
                }
                // The same checks as sweep --plot.
                if let Err(e) = validate_figures(&sweep, &spec.figure) {
                    errors.push(e.into());
                }
                figures_checked = true;
            }
            Err(e) => errors.push(e.into()),
        }
    }
    for (i, figure) in spec.figure.iter().enumerate().filter(|_| !figures_checked) {
        let at = |key: &str| format!("figure[{}].{key}", i + 1);
        for (key, path) in [("x", &figure.x), ("y", &figure.y)] {
            if let Err(e) = Field::from_value(path, &at(key)) {
                errors.push(e.into());
            }
        }
        if let Some(metric) = &figure.metric {
            if !METRIC_NAMES.contains(&metric.as_str()) {
                errors
                    .push(InputError::new(at("metric"), metric, format!("one of {}", METRIC_NAMES.join(", "))).into());
            }
        }
    }
    if (spec.envelope.is_some() || spec.design.is_some()) && design.is_some() {
        match Advisor::from_spec(spec) {
            Ok(a) => {
                let axes = a.envelope.axes.len();
                summary.push(if axes == 0 {
                    "no envelope (the nominal operating point)".to_string()
                } else {
                    format!("an envelope of {}", count(axes, "parameter", "parameters"))
                });
                if !a.vary.is_empty() {
                    summary.push(count(a.vary.len(), "design variable", "design variables"));
                }
            }
            Err(e) => errors.push(e.into()),
        }
    }
    if (spec.measurement.is_some() || spec.identify.is_some()) && design.is_some() {
        // What identify fits, and within which bounds (the record itself is read by identify).
        match crate::identify::Parameters::of(spec, &crate::identify::parameters::DEFAULT_FIT) {
            Ok(p) => summary.push(format!(
                "{} to identify",
                count(p.paths().len(), "parameter", "parameters")
            )),
            Err(e) => errors.push(e.into()),
        }
    }
    if let Some(report) = &spec.report {
        if design.is_some() {
            // The same checks as report.
            if let Err(e) = validate_report(spec) {
                errors.push(e.into());
            }
        } else {
            if let Some(n) = report.samples {
                if !(11..=1001).contains(&n) {
                    errors.push(InputError::new("report.samples", n, "a whole number from 11 to 1001").into());
                }
            }
            for (section, table) in [
                ("report.range", &report.range),
                ("report.damping_table", &report.damping_table),
            ] {
                let mut leaves = Vec::new();
                if let Some(t) = table {
                    dotted_leaves(t, "", &mut leaves);
                }
                for (path, _) in leaves {
                    if let Err(e) = Field::from_path(&path, section) {
                        errors.push(e.into());
                    }
                }
            }
        }
    }
    if let Some(region) = &spec.safe_region {
        for (key, path) in [("x", &region.x), ("y", &region.y)] {
            if let Some(path) = path {
                let flag = format!("safe_region.{key}");
                // With a valid design, the same check as safe-region (axis and its range).
                let checked = if design.is_some() {
                    crate::query::safe_region::axis_range(spec, path, &flag, Place::Problem).map(|_| ())
                } else {
                    Field::from_value(path, &flag).map(|_| ())
                };
                if let Err(e) = checked {
                    errors.push(e.into());
                }
            }
        }
        if let (Some(x), Some(y)) = (&region.x, &region.y) {
            if x == y {
                errors.push(InputError::new("safe_region.y", y, "a parameter other than safe_region.x").into());
            }
        }
        let mut leaves = Vec::new();
        if let Some(t) = &region.range {
            dotted_leaves(t, "", &mut leaves);
        }
        // Ranges of the axes were checked with them.
        let axes = [region.x.as_deref(), region.y.as_deref()];
        for (path, _) in leaves.into_iter().filter(|(p, _)| !axes.contains(&Some(p.as_str()))) {
            let name = format!("safe_region.range.{path}");
            let checked = match Field::from_path(&path, "safe_region.range") {
                Ok(_) if design.is_some() => {
                    crate::query::safe_region::axis_range(spec, &path, &name, Place::Problem).map(|_| ())
                }
                other => other.map(|_| ()),
            };
            if let Err(e) = checked {
                errors.push(e.into());
            }
        }
    }
    if errors.is_empty() {
        Ok(summary.join(", "))
    } else {
        Err(errors)
    }
}
