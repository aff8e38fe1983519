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
use crate::model::design::DamperPlacement;
use crate::model::friction::FrictionModel;
use crate::problem::spec::ProblemSpec;

/// Every friction model, in the order of the default comparison after the file's own.
pub const MODELS: [FrictionModel; 3] = [FrictionModel::Stiction, FrictionModel::Stribeck, FrictionModel::Lugre];

/// The keys of `[compare.<target>]` that the problem lacks to run under
/// `target`: none for the file's own model (its `[friction]` speaks for it)
/// and none for stiction; the Stribeck velocity is not lacking when the file's
/// own model has one.
pub fn missing_keys(spec: &ProblemSpec, target: FrictionModel) -> Vec<&'static str> {
    let source = spec.friction.model.unwrap_or_default();
    if source == target {
        return Vec::new();
    }
    let keys = spec.compare.unwrap_or_default();
    let carried_velocity = source != FrictionModel::Stiction && spec.friction.stribeck_velocity.is_some();
    let needed: Vec<(&'static str, bool)> = match target {
        FrictionModel::Stiction => Vec::new(),
        FrictionModel::Stribeck => {
            let s = keys.stribeck.unwrap_or_default();
            vec![("stribeck_velocity", s.stribeck_velocity.is_some() || carried_velocity)]
        }
        FrictionModel::Lugre => {
            let l = keys.lugre.unwrap_or_default();
            vec![
                ("sigma0", l.sigma0.is_some()),
                ("sigma1", l.sigma1.is_some()),
                ("stribeck_velocity", l.stribeck_velocity.is_some() || carried_velocity),
            ]
        }
    };
    needed
        .into_iter()
        .filter(|(_, given)| !given)
        .map(|(key, _)| key)
        .collect()
}

/// How to give a missing key of `[compare.<target>]`.
fn how_to_add(target: FrictionModel, key: &str) -> String {
    let m = target.name();
    format!("add a [compare.{m}] section or --set compare.{m}.{key}=…")
}

/// One error per key the problem lacks to run under `target`
/// ([`missing_keys`]), named `compare.<target>.<key>`, saying how to add it.
pub fn missing_errors(spec: &ProblemSpec, target: FrictionModel) -> Vec<InputError> {
    // Each key's rule (> 0 or ≥ 0, its unit) from the one table that validates it.
    let rules = spec.compare.unwrap_or_default().keys(target);
    missing_keys(spec, target)
        .into_iter()
        .map(|key| {
            let &(_, _, positive, unit) = rules.iter().find(|(k, ..)| *k == key).expect("a key of the model");
            let sign = if positive { ">" } else { "≥" };
            InputError::new(
                format!("compare.{}.{key}", target.name()),
                "missing",
                format!(
                    "a finite number {sign} 0 ({unit}), needed to compare with model {} ({})",
                    target.name(),
                    how_to_add(target, key)
                ),
            )
        })
        .collect()
}

/// Why `target` is left out of a default comparison when the problem lacks
/// its keys: `needs compare.lugre.sigma0 and compare.lugre.sigma1 (add …)`.
fn missing_sentence(target: FrictionModel, keys: &[&str]) -> String {
    let paths: Vec<String> = keys.iter().map(|k| format!("compare.{}.{k}", target.name())).collect();
    let list = match paths.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        _ => paths.join(""),
    };
    format!(
        "needs {list} ({})",
        how_to_add(target, keys.first().copied().unwrap_or("…"))
    )
}

/// The problem under another friction model.
pub fn as_model(spec: &ProblemSpec, target: FrictionModel) -> Result<ProblemSpec, InputError> {
    let source = spec.friction.model.unwrap_or_default();
    let mut out = spec.clone();
    if source == target {
        return Ok(out);
    }
    if let Some(first) = missing_errors(spec, target).into_iter().next() {
        return Err(first);
    }
    let keys = spec.compare.unwrap_or_default();
    let f = &mut out.friction;
    let viscous = match source {
        FrictionModel::Lugre => f.sigma2.unwrap_or(0.0),
        FrictionModel::Stribeck => f.viscous.unwrap_or(0.0),
        FrictionModel::Stiction => 0.0,
    };
    let carried_velocity = f.stribeck_velocity.filter(|_| source != FrictionModel::Stiction);
    (f.stribeck_velocity, f.stribeck_exponent, f.viscous) = (None, None, None);
    (f.sigma0, f.sigma1, f.sigma2, f.stuck_velocity) = (None, None, None, None);
    f.model = Some(target);
    match target {
        FrictionModel::Stiction => {}
        FrictionModel::Stribeck => {
            let s = keys.stribeck.unwrap_or_default();
            f.stribeck_velocity = s.stribeck_velocity.or(carried_velocity);
            f.stribeck_exponent = s.stribeck_exponent;
            f.viscous = s.viscous.or((source == FrictionModel::Lugre).then_some(viscous));
        }
        FrictionModel::Lugre => {
            let l = keys.lugre.unwrap_or_default();
            (f.sigma0, f.sigma1, f.stuck_velocity) = (l.sigma0, l.sigma1, l.stuck_velocity);
            f.sigma2 = l.sigma2.or(Some(viscous));
            f.stribeck_velocity = l.stribeck_velocity.or(carried_velocity);
        }
    }
    // A viscous friction term leaving the friction law becomes damping to ground.
    if target == FrictionModel::Stiction && viscous > 0.0 {
        let s = &mut out.system;
        let has_damping = s.damping.unwrap_or(0.0) > 0.0 || s.damping_ratio.unwrap_or(0.0) > 0.0;
        if has_damping && s.damper.unwrap_or_default() == DamperPlacement::Drive {
            return Err(InputError::new(
                "system.damper",
                "drive",
                "\"ground\" (or no damping) to carry the viscous friction term to the stiction model",
            ));
        }
        let existing = match (s.damping, s.damping_ratio) {
            (Some(c), _) => c,
            (None, Some(z)) if z > 0.0 => {
                let (m, k) = (s.mass.unwrap_or(0.0), s.stiffness.unwrap_or(0.0));
                z * crate::model::design::critical_damping(k, m)
            }
            _ => 0.0,
        };
        (s.damping, s.damping_ratio, s.damper) = (Some(existing + viscous), None, Some(DamperPlacement::Ground));
    }
    Ok(out)
}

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
