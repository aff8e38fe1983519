//! The problem under another friction model: converting a design between
//! models keeps `F_c`, `F_s` and the system, drops the keys the target model does
//! not have and takes its own from the file's `[compare.MODEL]` section
//! ([`crate::problem::spec::CompareSpec`]); the Stribeck velocity carries over
//! between Stribeck and LuGre, and a viscous friction term leaving the law becomes
//! damping to ground. `stickslip compare` runs a design so, and `identify` starts
//! another model's fit so.

use crate::error::InputError;
use crate::model::design::DamperPlacement;
use crate::model::friction::FrictionModel;
use crate::problem::spec::ProblemSpec;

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
pub fn missing_sentence(target: FrictionModel, keys: &[&str]) -> String {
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
