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

impl RiskReport {
    /// The figures of `--out`: `probability.svg` (the probability against the
    /// damping, with `design.max_probability` and the least damping for it when
    /// the file asks for one) and, where the requirement is one scenario's
    /// margin, `boundary.svg` (the boundary over the two parameters that matter
    /// most, with draws on it).
    pub fn figures(&self, spec: &ProblemSpec) -> Result<Vec<(String, Vec<u8>)>, Error> {
        let target = match spec.design.as_ref().and_then(|d| d.max_probability) {
            Some(_) => {
                let target = crate::query::risk::target::max_probability(spec)?;
                let least = self.query.min_damping_for(target)?;
                let found = least.status == crate::query::advisor::AdviceStatus::Optimal;
                Some((target, found.then(|| least.changes[0].new)))
            }
            None => None,
        };
        let curve = self.query.probability_curve(target)?;
        let svg = |text: Result<String, String>| -> Result<Vec<u8>, Error> {
            Ok(self.units.speak_text(&text.map_err(Error::Figure)?).into_bytes())
        };
        let mut files = vec![(
            "probability.svg".to_string(),
            svg(report::plot::probability_curve_svg(
                &curve,
                &format!("probability of {} against the damping", self.answer.criterion),
            ))?,
        )];
        if let Some(boundary) = self.query.boundary_figure(&self.answer)? {
            let title = format!(
                "the boundary over {} and {} (chosen by {}), with {} draws",
                boundary.map.x.field.path(),
                boundary.map.y.field.path(),
                boundary.chosen_by,
                boundary.draws.len()
            );
            files.push((
                "boundary.svg".to_string(),
                svg(report::plot::risk_boundary_svg(&boundary, &title))?,
            ));
        }
        Ok(files)
    }
}
