//! `stickslip check`: every section of a problem file checked on its own,
//! every problem reported at once (a field that depends on a bad one is not
//! judged again).

use crate::advisor::Advisor;
use crate::engine::Method;
use crate::error::{Error, InputError};
use crate::fields::Field;
use crate::metrics::METRIC_NAMES;
use crate::problem::ProblemSpec;
use crate::sweep::{dotted_leaves, Sweep};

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
        summary.push(format!("{} design", d.friction().model.name()));
        match spec.scenario().validate().and_then(|_| Method::of(&spec.simulation, d)) {
            Ok(method) => summary.push(format!("{:?} engine", method.engine).to_lowercase()),
            Err(e) => errors.push(e.into()),
        }
    }
    if spec.sweep.is_some() {
        match Sweep::from_spec(spec) {
            Ok(sweep) => {
                summary.push(format!("a sweep of {} points", sweep.grid.len()));
                if design.is_some() || sweep.grid.len() <= 1 << 24 {
                    match rayon::ThreadPoolBuilder::new().build() {
                        Ok(pool) => {
                            if let Err(e) = sweep.validate(0..sweep.grid.len(), &pool) {
                                errors.push(e);
                            }
                        }
                        Err(e) => errors.push(Error::Numerical(format!("no thread pool: {e}"))),
                    }
                }
            }
            Err(e) => errors.push(e.into()),
        }
    }
    for (i, figure) in spec.figure.iter().enumerate() {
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
            Ok(a) => summary.push(format!(
                "an envelope of {} parameters, {} design variables",
                a.envelope.axes.len(),
                a.vary.len()
            )),
            Err(e) => errors.push(e.into()),
        }
    }
    if let Some(report) = &spec.report {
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
    if let Some(region) = &spec.safe_region {
        for (key, path) in [("x", &region.x), ("y", &region.y)] {
            if let Some(path) = path {
                if let Err(e) = Field::from_value(path, &format!("safe_region.{key}")) {
                    errors.push(e.into());
                }
            }
        }
    }
    if errors.is_empty() {
        Ok(summary.join(", "))
    } else {
        Err(errors)
    }
}
