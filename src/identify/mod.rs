//! Identification: from a measurement to the parameters of the model.
//!
//! Four kinds of measurement (`problem::measurement`) are identified four ways:
//! - a **time record** (`record`): least squares of the simulated signals against
//!   the measured ones over the steady stick-slip cycle, whose phase in the record
//!   is a fitted nuisance parameter (the time offset), with the ideal drive or a
//!   motor under speed control, whose gains and inertia may be fitted too; or,
//!   when the record gives its drive as a measured input, from rest at its first
//!   sample under that drive (`engine::driven`), with no steady cycle;
//! - a **friction curve** (`curve`): least squares of the model's steady friction
//!   curve against the measured friction force at constant velocities;
//! - a **summary** of the cycle (`summary`): two unknowns solved exactly from the
//!   period and the sticking time by root finding on the exact engine;
//! - a **friction record** (`motion`): the friction model run along the measured
//!   motion against the measured friction force; several models may be fitted
//!   and compared (`models`).
//!
//! Every answer carries the identified problem, ready for `min-damping` and
//! `design`, and the identified design's metrics.

pub mod answer;
pub mod curve;
pub mod models;
pub mod motion;
pub mod parameters;
pub mod record;
pub mod summary;

use std::path::Path;

use crate::error::{Error, InputError};
use crate::problem::measurement::{Measurement, TimeRecord};
use crate::problem::spec::ProblemSpec;

pub use answer::{FitQuality, FitStatus, Identification, SideFit, SignalResidual};
pub use models::{Comparison, ModelFit};
pub use parameters::Parameters;

fn missing_measurement() -> Error {
    InputError::new(
        "measurement",
        "missing",
        "a [measurement] section: a record file, a friction curve or friction record file, or period and sticking_time",
    )
    .into()
}

/// Identify the model of `spec` from its `[measurement]`; a measurement file is
/// read relative to `base` (the problem file's folder).
pub fn identify(spec: &ProblemSpec, base: &Path) -> Result<Identification, Error> {
    let Some(measurement) = &spec.measurement else {
        return Err(missing_measurement());
    };
    let measurement = Measurement::read(measurement, base)?;
    let motor = spec.drive.model.unwrap_or_default() == crate::model::drive::DriveModel::Motor;
    if motor && matches!(measurement, Measurement::Summary(_)) {
        // The summary is solved on the exact engine, whose closed form is the ideal drive's.
        return Err(InputError::new(
            "drive.model",
            "\"motor\"",
            "\"ideal\" (or no [drive]) for a cycle summary, which identify solves on the exact engine of the ideal \
             drive; a time record is fitted with the motor, and a friction curve whatever the drive",
        )
        .into());
    }
    if let Measurement::Record(TimeRecord { drive: Some(drive), .. }) = &measurement {
        if motor {
            return Err(InputError::new(
                "drive.model",
                "\"motor\"",
                format!(
                    "\"ideal\" (or no [drive]) with a measured drive input (measurement.{}): the measured drive \
                     replaces the motor, whose loop would move the spring's far end",
                    drive.kind.key()
                ),
            )
            .into());
        }
    }
    let (answer, delimiter) = match measurement {
        Measurement::Record(record) => (record::identify_record(spec, &record)?, Some(record.delimiter)),
        Measurement::Curve(curve) => (curve::identify_curve(spec, &curve)?, Some(curve.delimiter)),
        Measurement::Summary(summary) => (summary::identify_summary(spec, &summary)?, None),
        Measurement::Friction(record) => (motion::identify_friction_record(spec, &record)?, Some(record.delimiter)),
    };
    Ok(Identification { delimiter, ..answer })
}

/// Fit each of `models` to `spec`'s friction record and compare them
/// ([`models::compare_models`]); other measurements are refused by name.
pub fn identify_models(
    spec: &ProblemSpec,
    base: &Path,
    models: &[crate::model::friction::FrictionModel],
) -> Result<Comparison, Error> {
    let Some(measurement) = &spec.measurement else {
        return Err(missing_measurement());
    };
    match Measurement::read(measurement, base)? {
        Measurement::Friction(record) => {
            let mut comparison = models::compare_models(spec, &record, models)?;
            for fit in &mut comparison.fits {
                fit.answer.delimiter = Some(record.delimiter);
            }
            Ok(comparison)
        }
        _ => Err(InputError::new(
            "identify.models",
            "given",
            "absent for this measurement: models are compared on a friction record (time, friction_force and \
             position or velocity); a time record, friction curve or summary is fitted with the file's own model",
        )
        .into()),
    }
}
