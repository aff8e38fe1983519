//! The same design under several friction models, side by side
//! (`stickslip compare`).
//!
//! Converting a design between models keeps `F_c`, `F_s` and the system, and
//! drops the keys the target model does not have. The target model's own keys
//! come from the file's `[compare.MODEL]` section
//! ([`crate::problem::spec::CompareSpec`]); the Stribeck velocity `v_s`, which
//! the Stribeck and LuGre laws share, carries over between them unless that
//! section gives it. The viscous friction term (LuGre's `σ2`, Stribeck's `σ_v`)
//! acts on a forward-sliding block exactly as a damper to ground does, so it
//! moves between the friction law and the system: to the stiction model it
//! becomes damping to ground (the reference paper's validation against the
//! LuGre paper, made measurable), to the other law it becomes that law's
//! viscous term unless `[compare.MODEL]` gives one.

use crate::engine::metrics::Metrics;
use crate::error::{Error, InputError};
use crate::model::friction::FrictionModel;
use crate::problem::spec::ProblemSpec;

pub use crate::problem::other_model::{as_model, missing_errors, missing_keys, missing_sentence};

/// Every friction model, in the order of the default comparison after the file's own.
pub const MODELS: [FrictionModel; 3] = [FrictionModel::Stiction, FrictionModel::Stribeck, FrictionModel::Lugre];

/// An error of the converted problem about a friction key the target model
/// took from `[compare.<target>]` (or its default there) names that key,
/// `compare.<target>.<key>`, not `friction.<key>`: the file has no such
/// `[friction]` key.
fn named_in_compare(spec: &ProblemSpec, target: FrictionModel, mut error: InputError) -> InputError {
    let source = spec.friction.model.unwrap_or_default();
    if source == target {
        return error;
    }
    let keys = spec.compare.unwrap_or_default().keys(target);
    if let Some(key) = error.field.strip_prefix("friction.") {
        let from_compare = keys.iter().any(|(k, given, _, _)| {
            *k == key
                // A Stribeck velocity carried over from the file's own law keeps its name.
                && (given.is_some() || !(key == "stribeck_velocity" && source != FrictionModel::Stiction))
        });
        if from_compare {
            error.field = format!("compare.{}.{key}", target.name());
        }
    }
    error
}

/// The metrics of the problem under each model, in order. The file's own
/// design is checked first; a model the problem lacks keys for is refused
/// with every missing key named ([`missing_errors`]).
pub fn compare(spec: &ProblemSpec, models: &[FrictionModel]) -> Result<Vec<(FrictionModel, Metrics)>, Error> {
    spec.scenario().validate()?;
    models
        .iter()
        .map(|&m| {
            let mut missing: Vec<Error> = missing_errors(spec, m).into_iter().map(Error::from).collect();
            match missing.len() {
                0 => {}
                1 => return Err(missing.remove(0)),
                _ => return Err(Error::Several(missing)),
            }
            let converted = as_model(spec, m).map_err(|e| named_in_compare(spec, m, e))?;
            let metrics = converted.scenario().metrics().map_err(|e| match e {
                Error::Input(e) => Error::Input(named_in_compare(spec, m, e)),
                other => other,
            })?;
            Ok((m, metrics))
        })
        .collect()
}

/// Refuse a model named twice in the list `name` (`--models`, `models`): its
/// column would only repeat, and against itself as the reference.
pub fn refuse_repeated(models: &[FrictionModel], name: &str) -> Result<(), InputError> {
    for (i, model) in models.iter().enumerate() {
        if models[..i].contains(model) {
            let names: Vec<&str> = models.iter().map(|m| m.name()).collect();
            return Err(InputError::new(
                name,
                names.join(","),
                format!("each friction model once ({} is named twice)", model.name()),
            ));
        }
    }
    Ok(())
}

/// A model left out of the default comparison, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct LeftOut {
    /// The model.
    pub model: FrictionModel,
    /// Why, as a sentence for a note: the keys it needs and how to add them,
    /// or why the design cannot be converted to it.
    pub reason: String,
}

/// The models of a comparison without `--models`: the file's own, then every
/// other (stiction, stribeck, lugre) that the problem can be run under; each
/// model left out comes with why, so that it is never dropped without a word.
pub fn default_models(spec: &ProblemSpec) -> (Vec<FrictionModel>, Vec<LeftOut>) {
    let own = spec.friction.model.unwrap_or_default();
    let mut models = vec![own];
    let mut left_out = Vec::new();
    for model in MODELS.into_iter().filter(|m| *m != own) {
        let missing = missing_keys(spec, model);
        let reason = if !missing.is_empty() {
            Some(missing_sentence(model, &missing))
        } else {
            as_model(spec, model)
                .and_then(|s| s.scenario().validate_for_simulation())
                .err()
                .map(|e| named_in_compare(spec, model, e).to_string())
        };
        match reason {
            Some(reason) => left_out.push(LeftOut { model, reason }),
            None => models.push(model),
        }
    }
    (models, left_out)
}

/// `(value − first) / first` where both are defined and the first is not 0.
pub fn relative_difference(value: Option<f64>, first: Option<f64>) -> Option<f64> {
    match (value, first) {
        (Some(v), Some(f)) if f != 0.0 => Some((v - f) / f),
        _ => None,
    }
}

/// Each model's metrics relative to the first model's, computed once for
/// every renderer: `differences[i][k]` belongs to model `i` and metric `k`
/// (in the order of [`Metrics::entries_with_drive`]). It is `None` for a
/// metric that is not a number (a count or a flag), else
/// [`relative_difference`] of the two (itself `None` where undefined).
pub fn relative_differences(results: &[(FrictionModel, Metrics)]) -> Vec<Vec<Option<Option<f64>>>> {
    use crate::engine::metrics::MetricValue;
    let Some((_, first)) = results.first() else {
        return Vec::new();
    };
    results
        .iter()
        .map(|(_, m)| {
            m.entries_with_drive()
                .into_iter()
                .zip(first.entries_with_drive())
                .map(|pair| match pair {
                    ((_, _, MetricValue::Number(v)), (_, _, MetricValue::Number(f))) => Some(relative_difference(v, f)),
                    _ => None,
                })
                .collect()
        })
        .collect()
}
