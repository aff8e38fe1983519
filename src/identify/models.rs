//! Which friction model a friction record supports: each model of
//! `identify.models` fitted to it ([`super::motion`]) and compared on the sliding
//! samples, where every model predicts one force.
//!
//! Each model fits its law's parameters ([`model_parameters`]), or those of them
//! `identify.fit` lists, from the file's values (`[compare.MODEL]` for a model other
//! than the file's), within `identify.bounds` of the parameters it fits.
//!
//! The comparison is by the Bayesian criterion BIC `= n ln(RSS/n) + k ln n`: the
//! **simplest model within [`BIC_MARGIN`] of the best** (fewest parameters) is
//! recommended, among the models the record determines. A model whose residual is
//! correlated with itself one sample later by more than [`STRUCTURE_LIMIT`] leaves
//! structure in it and is flagged as not explaining the record. The recommended
//! model's status is the comparison's: `poor_fit` when even it leaves a residual
//! above the record's noise.

use crate::error::{Error, InputError};
use crate::identify::answer::{FitStatus, Identification};
use crate::identify::motion::{fit_model, model_parameters, prepare};
use crate::model::friction::FrictionModel;
use crate::problem::measurement::FrictionRecord;
use crate::problem::other_model::as_model;
use crate::problem::spec::ProblemSpec;

/// BIC units within which a simpler model is as well supported as the best.
pub const BIC_MARGIN: f64 = 2.0;

pub use crate::identify::answer::STRUCTURE_LIMIT;

/// One model's fit in a comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFit {
    /// The model.
    pub model: FrictionModel,
    /// Its identification (with [`Identification::quality`] unless not identifiable).
    pub answer: Identification,
    /// BIC minus the best BIC among the compared models (`None` when not compared).
    pub delta_bic: Option<f64>,
    /// Its residual has structure ([`STRUCTURE_LIMIT`]).
    pub structured: bool,
}

/// The models fitted to one record, side by side, and the verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Each model's fit, in the order asked.
    pub fits: Vec<ModelFit>,
    /// The recommended model, when any model is determined by the record.
    pub recommended: Option<FrictionModel>,
    /// The verdict in a sentence.
    pub verdict: String,
}

impl Comparison {
    /// The recommended model's fit.
    pub fn recommended_fit(&self) -> Option<&ModelFit> {
        self.fits.iter().find(|f| Some(f.model) == self.recommended)
    }
}

/// `models` as asked: `--models` over `identify.models`; `None` for one model.
pub fn asked_models(spec: &ProblemSpec, flag: Option<&[FrictionModel]>) -> Option<Vec<FrictionModel>> {
    flag.map(<[FrictionModel]>::to_vec)
        .or_else(|| spec.identify.as_ref().and_then(|i| i.models.clone()))
}

/// Fit each of `models` to `record` and compare them.
pub fn compare_models(
    spec: &ProblemSpec,
    record: &FrictionRecord,
    models: &[FrictionModel],
) -> Result<Comparison, Error> {
    if models.is_empty() {
        return Err(InputError::new(
            "identify.models",
            "[]",
            "a non-empty list of friction models (stiction, stribeck, lugre)",
        )
        .into());
    }
    for (i, m) in models.iter().enumerate() {
        if models[..i].contains(m) {
            return Err(InputError::new(format!("identify.models[{i}]"), m.name(), "a model not listed before").into());
        }
    }
    let listed = spec.identify.as_ref().and_then(|i| i.fit.clone());
    if let Some(listed) = &listed {
        let mut all: Vec<&str> = FrictionModel::ALL.iter().flat_map(|m| model_parameters(*m)).collect();
        let mut seen = Vec::new();
        all.retain(|p| {
            let new = !seen.contains(p);
            seen.push(*p);
            new
        });
        if let Some((i, path)) = listed.iter().enumerate().find(|(_, p)| !all.contains(&p.as_str())) {
            return Err(InputError::new(
                format!("identify.fit[{i}]"),
                path,
                format!("a parameter of a compared model's law: one of {}", all.join(", ")),
            )
            .into());
        }
    }
    // Each model's fitted parameters, and a bound no model's fit has refused by name
    // (the bounds of the models not compared in this run are left standing).
    let fitted_by = |model: FrictionModel| -> Vec<&'static str> {
        let own = model_parameters(model);
        match &listed {
            Some(listed) => own.into_iter().filter(|p| listed.iter().any(|q| q == p)).collect(),
            None => own,
        }
    };
    if let Some(bounds) = spec.identify.as_ref().and_then(|i| i.bounds.as_ref()) {
        for (section, keys) in bounds {
            let keys: Vec<String> = match keys {
                toml::Value::Table(t) => t.keys().map(|k| format!("{section}.{k}")).collect(),
                _ => vec![section.clone()],
            };
            for path in keys {
                if !FrictionModel::ALL
                    .iter()
                    .any(|m| fitted_by(*m).contains(&path.as_str()))
                {
                    return Err(InputError::new(
                        format!("identify.bounds.{path}"),
                        "given",
                        "a bound of a parameter a friction model fits",
                    )
                    .into());
                }
            }
        }
    }
    let data = prepare(spec, record)?;
    let file_model = spec.friction.model.unwrap_or_default();
    let mut fits = Vec::new();
    for &model in models {
        // Another law's fit starts from its own keys: the file's viscous term, a
        // starting value, is not carried into the system as damping.
        let mut source = spec.clone();
        if model != file_model {
            (source.friction.sigma2, source.friction.viscous) = (None, None);
        }
        let mut model_spec = as_model(&source, model)?;
        let mut identify = spec.identify.clone().unwrap_or_default();
        identify.models = None;
        // `identify.bounds` holds for the models that fit each parameter.
        if let Some(bounds) = &mut identify.bounds {
            let fitted = model_parameters(model);
            for (section, keys) in bounds.iter_mut() {
                if let toml::Value::Table(keys) = keys {
                    keys.retain(|key, _| fitted.contains(&format!("{section}.{key}").as_str()));
                }
            }
        }
        // `identify.fit` lists, for each model, those of its law's parameters it fits.
        if let Some(listed) = &listed {
            let own: Vec<String> = listed
                .iter()
                .filter(|p| model_parameters(model).contains(&p.as_str()))
                .cloned()
                .collect();
            if own.is_empty() {
                return Err(InputError::new(
                    "identify.fit",
                    format!("{listed:?}"),
                    format!(
                        "a list naming at least one parameter of each compared model: none of {}'s ({})",
                        model.name(),
                        model_parameters(model).join(", ")
                    ),
                )
                .into());
            }
            identify.fit = Some(own);
        }
        model_spec.identify = Some(identify);
        let answer = fit_model(&model_spec, record, &data)?;
        fits.push(ModelFit {
            model,
            answer,
            delta_bic: None,
            structured: false,
        });
    }
    let compared = |f: &ModelFit| f.answer.status != FitStatus::NotIdentifiable && f.answer.quality.is_some();
    let best = fits
        .iter()
        .filter(|f| compared(f))
        .filter_map(|f| f.answer.quality.map(|q| q.bic))
        .fold(f64::INFINITY, f64::min);
    for f in &mut fits {
        if let Some(q) = f
            .answer
            .quality
            .filter(|_| f.answer.status != FitStatus::NotIdentifiable)
        {
            f.delta_bic = Some(q.bic - best);
            f.structured = q.lag1_autocorrelation > STRUCTURE_LIMIT;
        }
    }
    let simplest = fits
        .iter()
        .filter(|f| f.delta_bic.is_some_and(|d| d <= BIC_MARGIN))
        .min_by_key(|f| {
            (
                f.answer.parameters.len(),
                FrictionModel::ALL.iter().position(|m| *m == f.model),
            )
        });
    let recommended = simplest.map(|f| f.model);
    let verdict = match simplest {
        None => "no model is determined by the record: none is recommended".to_string(),
        Some(f) => {
            let best_model = fits
                .iter()
                .find(|g| g.delta_bic == Some(0.0))
                .map_or(f.model, |g| g.model);
            let mut text = if best_model == f.model {
                format!("{}: the lowest BIC", f.model.name())
            } else {
                format!(
                    "{}: the simplest model within {BIC_MARGIN} BIC of the best ({}, {} lower)",
                    f.model.name(),
                    best_model.name(),
                    crate::numerics::format::format_significant(f.delta_bic.unwrap_or(0.0), 3)
                )
            };
            if f.answer.status == FitStatus::PoorFit {
                text.push_str(", yet it leaves a residual above the record's noise (poor_fit)");
            }
            if f.structured {
                text.push_str(", and structure in its residual: it does not explain the record");
            }
            text
        }
    };
    Ok(Comparison {
        fits,
        recommended,
        verdict,
    })
}
