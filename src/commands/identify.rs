//! `identify`: the fit (in [`crate::identify`]), a query run on the
//! identified model in the same call, their JSON together, and the fit's files.

use std::path::Path;

use serde_json::Value;

use crate::commands::advice::{self, Advice, Query};
use crate::error::Error;
use crate::identify::{record, FitStatus, Identification};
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
    if let Some(measurement) = &spec.measurement {
        if let Measurement::Record(rec) = Measurement::read(measurement, base)? {
            let fitted = record::fitted_signals(spec, &rec, answer)?;
            files.push((
                "fit.csv".into(),
                report::identify::fitted_record_csv(&fitted, spec.units()).into_bytes(),
            ));
            let title = format!(
                "{} — measured and fitted",
                spec.title.as_deref().unwrap_or("identification")
            );
            let svg = report::plot::identification_svg(&title, &fitted, spec.units()).map_err(Error::Figure)?;
            files.push(("fit.svg".into(), svg.into_bytes()));
        }
    }
    Ok(files)
}
