//! `risk`: the probability of stick-slip under `[uncertainty]`, in the
//! problem's units, for every front end.

use crate::error::Error;
use crate::problem::spec::ProblemSpec;
use crate::query::risk::answer::RiskAnswer;
use crate::query::risk::Risk;
use crate::report;

/// The answer of `risk` with its renderings.
#[derive(Debug, Clone)]
pub struct RiskReport {
    /// The checked query.
    pub query: Risk,
    /// Its answer.
    pub answer: RiskAnswer,
    units: crate::model::units::Units,
}

/// The risk of `spec`; an override of a drawn parameter is refused (the draws would ignore it).
pub fn risk(spec: &ProblemSpec, overrides: &[crate::problem::overrides::Override]) -> Result<RiskReport, Error> {
    spec.refuse_overrides_of_axes(overrides, &["envelope", "uncertainty"])?;
    let query = Risk::from_spec(spec)?;
    let answer = query.answer()?;
    Ok(RiskReport {
        query,
        answer,
        units: spec.units(),
    })
}

impl RiskReport {
    /// As `--format table` prints it.
    pub fn table(&self) -> String {
        self.units.speak_text(&report::risk::risk_table(
            &self.answer,
            &self.query.uncertainty().parameters,
        ))
    }

    /// As `--format json` prints it.
    pub fn json(&self) -> String {
        self.units.speak_text(&report::risk::risk_json(&self.answer))
    }
}
