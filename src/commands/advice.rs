//! The advisor's answers: the least damping and the cheapest design change,
//! with a required margin given beside the problem (the CLI's `--margin`,
//! Python's `margin=`) in place of the file's `design.margin`.

use crate::error::Error;
use crate::model::units::Units;
use crate::problem::spec::ProblemSpec;
use crate::query::advisor::design::DesignAnswer;
use crate::query::advisor::min_damping::MinDamping;
use crate::query::advisor::{AdviceStatus, Advisor};
use crate::query::risk::target::{max_probability, TargetAnswer};
use crate::query::risk::Risk;
use crate::report::{advice, risk};

/// An advisor query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Query {
    /// The least damping that removes stick-slip over the envelope.
    MinDamping,
    /// The cheapest change of the `[[design.vary]]` parameters.
    Design,
}

impl Query {
    /// Every query, in the order of their names' lists.
    pub const ALL: [Query; 2] = [Query::MinDamping, Query::Design];

    /// The command's name, `min-damping` or `design`.
    pub fn name(self) -> &'static str {
        match self {
            Query::MinDamping => "min-damping",
            Query::Design => "design",
        }
    }
}

impl std::fmt::Display for Query {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A query from its command's name; the error lists every name.
impl std::str::FromStr for Query {
    type Err = String;

    fn from_str(name: &str) -> Result<Query, String> {
        Query::ALL.into_iter().find(|q| q.name() == name).ok_or_else(|| {
            let names: Vec<&str> = Query::ALL.map(Query::name).to_vec();
            format!("{name:?} is not an advisor query ({})", names.join(", "))
        })
    }
}

/// An advisor's answer, with the margin it was asked for and the units its
/// problem names the parameters in.
#[derive(Debug, Clone)]
pub enum Advice {
    /// The answer of `min-damping`.
    MinDamping(Box<MinDamping>, f64, Units),
    /// The answer of `design`.
    Design(Box<DesignAnswer>, f64, Units),
    /// The answer of either for a target probability (`design.max_probability`).
    Probability(Box<TargetAnswer>, Units),
}

impl Advice {
    /// Whether the answer passed its check over the envelope.
    pub fn status(&self) -> AdviceStatus {
        match self {
            Advice::MinDamping(a, ..) => a.status,
            Advice::Design(a, ..) => a.status,
            Advice::Probability(a, ..) => a.status,
        }
    }

    /// The units the answer names its parameters in.
    pub fn units(&self) -> Units {
        match self {
            Advice::MinDamping(.., units) | Advice::Design(.., units) | Advice::Probability(.., units) => *units,
        }
    }

    /// The answer as `--format json` prints it (with `"units"` in rotary units).
    pub fn json(&self) -> String {
        let units = self.units();
        units.speak_text(&match self {
            Advice::MinDamping(a, ..) => advice::min_damping_json(a, units),
            Advice::Design(a, ..) => advice::design_json(a, units),
            Advice::Probability(a, _) => risk::target_json(a),
        })
    }

    /// The answer as `--format table` prints it.
    pub fn table(&self) -> String {
        self.units().speak_text(&match self {
            Advice::MinDamping(a, target, _) => advice::min_damping_table(a, *target),
            Advice::Design(a, target, _) => advice::design_table(a, *target),
            Advice::Probability(a, _) => risk::target_table(a),
        })
    }

    /// The answer as `--format csv` prints it.
    pub fn csv(&self) -> String {
        self.units().speak_text(&match self {
            Advice::MinDamping(a, ..) => advice::min_damping_csv(a),
            Advice::Design(a, ..) => advice::design_csv(a),
            Advice::Probability(a, _) => risk::target_csv(a),
        })
    }
}

/// The advisor of `spec`, with `margin` (named `margin_name` in errors) in
/// place of `design.margin` when given.
pub fn advisor(spec: &ProblemSpec, margin: Option<f64>, margin_name: &str) -> Result<Advisor, Error> {
    Ok(Advisor::with_margin(spec, margin.map(|m| (m, margin_name)))?)
}

/// The answer of `query` for `spec` ([`advisor`] with its margin).
///
/// With `design.max_probability` the answer is the design for that
/// probability over `[uncertainty]` ([`crate::query::risk::target`]).
pub fn advise(spec: &ProblemSpec, query: Query, margin: Option<f64>, margin_name: &str) -> Result<Advice, Error> {
    let advisor = advisor(spec, margin, margin_name)?;
    if spec.design.as_ref().is_some_and(|d| d.max_probability.is_some()) {
        let units = advisor.base().design.system.units.unwrap_or_default();
        let target = max_probability(spec)?;
        let risk = Risk::of(spec, advisor)?;
        let answer = match query {
            Query::MinDamping => risk.min_damping_for(target)?,
            Query::Design => risk.design_for(target)?,
        };
        return Ok(Advice::Probability(Box::new(answer), units));
    }
    answer(&advisor, query)
}

/// The answer of `query` from a built advisor.
pub fn answer(advisor: &Advisor, query: Query) -> Result<Advice, Error> {
    let units = advisor.base().design.system.units.unwrap_or_default();
    Ok(match query {
        Query::MinDamping => Advice::MinDamping(Box::new(advisor.min_damping()?), advisor.target(), units),
        Query::Design => Advice::Design(Box::new(advisor.design()?), advisor.target(), units),
    })
}
