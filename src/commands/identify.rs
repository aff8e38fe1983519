//! `identify`: the fit (in [`crate::identify`]), a query run on the
//! identified model in the same call, their JSON together, and the fit's files.

use std::path::Path;

use serde_json::Value;

use crate::commands::advice::{self, Advice, Query};
use crate::error::Error;
use crate::identify::{motion, record, Comparison, FitStatus, Identification};
use crate::problem::measurement::Measurement;
use crate::problem::spec::ProblemSpec;
use crate::query::advisor::Advisor;
use crate::report;

/// `query` on the identified model of `answer`, which must have converged.
pub fn then(answer: &Identification, query: Query) -> Result<Advice, Error> {
    if answer.status != FitStatus::Converged {
        return Err(Error::NoAnswer(format!(
            "the identification is {}{}, so there is no identified model to run it on",
            answer.status.name(),
            answer.reason.as_ref().map(|r| format!(" ({r})")).unwrap_or_default()
        )));
    }
    advice::answer(&Advisor::from_spec(&answer.identified)?, query)
}

/// The JSON of `identify`: the identification alone, or with a follow-up query
/// `{"identify": …, "min_damping" | "design": …}`, named as the problem's units
/// name its quantities.
pub fn json(answer: &Identification, follow_up: Option<(Query, &Advice)>) -> String {
    let identification = report::identify::identification_json_value(answer);
    let value = match follow_up {
        None => identification,
        Some((query, advice)) => {
            let mut object = serde_json::Map::new();
            object.insert("identify".into(), identification);
            let answer: Value = serde_json::from_str(&advice.json()).unwrap_or(Value::Null);
            object.insert(query.name().replace('-', "_"), answer);
            Value::Object(object)
        }
    };
    let text = serde_json::to_string_pretty(&value).unwrap_or_default() + "\n";
    answer.identified.units().speak_text(&text)
}

/// The files of an identification, `(name, bytes)`: `identified.toml` (the
/// problem with the fitted values, `source` named in its header) and, for a
/// time record, `fit.csv` and `fit.svg` (measured and fitted signals,
/// residuals). None when the parameters are not identifiable.
pub fn files(
    spec: &ProblemSpec,
    base: &Path,
    answer: &Identification,
    source: &str,
) -> Result<Vec<(String, Vec<u8>)>, Error> {
    if answer.status == FitStatus::NotIdentifiable {
        return Ok(Vec::new());
    }
    let mut files = vec![(
        "identified.toml".to_string(),
        report::identify::identified_toml(answer, source)?.into_bytes(),
    )];
    let fitted = match spec
        .measurement
        .as_ref()
        .map(|m| Measurement::read(m, base))
        .transpose()?
    {
        Some(Measurement::Record(rec)) => record::fitted_signals(spec, &rec, answer)?,
        Some(Measurement::Friction(rec)) => motion::fitted_friction(spec, &rec, answer)?,
        _ => return Ok(files),
    };
    files.push((
        "fit.csv".into(),
        report::identify::fitted_record_csv(&fitted, spec.units()).into_bytes(),
    ));
    files.push(("fit.svg".into(), fit_svg(spec, &fitted, "measured and fitted")?));
    Ok(files)
}

fn fit_svg(spec: &ProblemSpec, fitted: &record::FittedRecord, what: &str) -> Result<Vec<u8>, Error> {
    let title = format!("{} — {what}", spec.title.as_deref().unwrap_or("identification"));
    let svg = report::plot::identification_svg(&title, fitted, spec.units()).map_err(Error::Figure)?;
    Ok(svg.into_bytes())
}

/// `query` on the recommended model of `comparison` (which must have converged).
pub fn then_recommended(comparison: &Comparison, query: Query) -> Result<Advice, Error> {
    match comparison.recommended_fit() {
        Some(fit) => then(&fit.answer, query),
        None => Err(Error::NoAnswer(format!(
            "no friction model is recommended ({}), so there is no identified model to run it on",
            comparison.verdict
        ))),
    }
}

/// The JSON of a comparison of friction models, alone or with a follow-up query
/// on the recommended model (`{"identify": …, "min_damping" | "design": …}`).
pub fn comparison_json(comparison: &Comparison, follow_up: Option<(Query, &Advice)>) -> String {
    let value = report::identify::comparison_json_value(comparison);
    let value = match follow_up {
        None => value,
        Some((query, advice)) => {
            let mut object = serde_json::Map::new();
            object.insert("identify".into(), value);
            let answer: Value = serde_json::from_str(&advice.json()).unwrap_or(Value::Null);
            object.insert(query.name().replace('-', "_"), answer);
            Value::Object(object)
        }
    };
    let text = serde_json::to_string_pretty(&value).unwrap_or_default() + "\n";
    spec_units(comparison).speak_text(&text)
}

fn spec_units(comparison: &Comparison) -> crate::model::units::Units {
    comparison
        .fits
        .first()
        .map_or(crate::model::units::Units::Linear, |f| f.answer.identified.units())
}

/// The files of a comparison: `identified.toml` (the recommended model's problem),
/// `identified-MODEL.toml` for every model the record determines, `fit.csv` (the
/// measured force and each model's) and `fit-MODEL.svg` per model.
pub fn comparison_files(
    spec: &ProblemSpec,
    base: &Path,
    comparison: &Comparison,
    source: &str,
) -> Result<Vec<(String, Vec<u8>)>, Error> {
    let Some(Measurement::Friction(rec)) = spec
        .measurement
        .as_ref()
        .map(|m| Measurement::read(m, base))
        .transpose()?
    else {
        return Ok(Vec::new());
    };
    let mut files = Vec::new();
    if let Some(fit) = comparison.recommended_fit() {
        files.push((
            "identified.toml".to_string(),
            report::identify::identified_toml(&fit.answer, source)?.into_bytes(),
        ));
    }
    let mut fitted = Vec::new();
    for fit in comparison
        .fits
        .iter()
        .filter(|f| f.answer.status != FitStatus::NotIdentifiable)
    {
        let name = fit.model.name();
        files.push((
            format!("identified-{name}.toml"),
            report::identify::identified_toml(&fit.answer, source)?.into_bytes(),
        ));
        let record = motion::fitted_friction(spec, &rec, &fit.answer)?;
        files.push((
            format!("fit-{name}.svg"),
            fit_svg(spec, &record, &format!("measured and fitted by {name}"))?,
        ));
        fitted.push((name, record));
    }
    if !fitted.is_empty() {
        files.push((
            "fit.csv".into(),
            report::identify::fitted_models_csv(&fitted, spec.units()).into_bytes(),
        ));
    }
    Ok(files)
}
