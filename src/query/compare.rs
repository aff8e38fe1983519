//! The same design under several friction models, side by side
//! (`stickslip compare`).
//!
//! Converting a design between models keeps `F_c`, `F_s` and the system, and
//! drops the keys the target model does not have. The viscous friction term
//! (LuGre's `σ2`, Stribeck's `σ_v`) acts on a forward-sliding block exactly as
//! a damper to ground does, so it moves between the friction law and the
//! system: to the stiction model it becomes damping to ground (the reference
//! paper's validation against the LuGre paper, made measurable).

use crate::engine::metrics::Metrics;
use crate::error::{Error, InputError};
use crate::model::design::DamperPlacement;
use crate::model::friction::FrictionModel;
use crate::problem::spec::ProblemSpec;

/// The problem under another friction model.
pub fn as_model(spec: &ProblemSpec, target: FrictionModel) -> Result<ProblemSpec, InputError> {
    let source = spec.friction.model.unwrap_or_default();
    let mut out = spec.clone();
    if source == target {
        return Ok(out);
    }
    let f = &mut out.friction;
    let viscous = match source {
        FrictionModel::Lugre => f.sigma2.unwrap_or(0.0),
        FrictionModel::Stribeck => f.viscous.unwrap_or(0.0),
        FrictionModel::Stiction => 0.0,
    };
    f.model = Some(target);
    match target {
        FrictionModel::Stiction => {
            (f.stribeck_velocity, f.stribeck_exponent, f.viscous) = (None, None, None);
            (f.sigma0, f.sigma1, f.sigma2, f.stuck_velocity) = (None, None, None, None);
        }
        FrictionModel::Stribeck => {
            (f.sigma0, f.sigma1, f.sigma2, f.stuck_velocity) = (None, None, None, None);
            if f.stribeck_velocity.is_none() {
                return Err(InputError::new(
                    "friction.stribeck_velocity",
                    "missing",
                    "a finite number > 0 (m/s), needed to compare with model stribeck",
                ));
            }
            if source == FrictionModel::Lugre {
                f.viscous = Some(viscous);
            }
        }
        FrictionModel::Lugre => {
            (f.stribeck_exponent, f.viscous) = (None, None);
            if source == FrictionModel::Stribeck {
                f.sigma2 = Some(viscous + f.sigma2.unwrap_or(0.0));
            }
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

/// The metrics of the problem under each model, in order.
pub fn compare(spec: &ProblemSpec, models: &[FrictionModel]) -> Result<Vec<(FrictionModel, Metrics)>, Error> {
    models
        .iter()
        .map(|&m| {
            let converted = as_model(spec, m)?;
            Ok((m, converted.scenario().metrics()?))
        })
        .collect()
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
/// (in the order of `crate::engine::metrics::METRICS`). It is `None` for a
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
            m.values()
                .into_iter()
                .zip(first.values())
                .map(|pair| match pair {
                    (MetricValue::Number(v), MetricValue::Number(f)) => Some(relative_difference(v, f)),
                    _ => None,
                })
                .collect()
        })
        .collect()
}
