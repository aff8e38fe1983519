//! The answer of `stickslip risk`: the estimate by the query's method, its
//! check by direct draws beside the boundary method, and the sensitivity.

use crate::error::Error;
use crate::problem::fields::Field;
use crate::query::risk::sensitivity::{self, Sensitivity};
use crate::query::risk::{Estimate, Estimator, Risk, Sampling, CHECK_DRAWS};

/// The answer of `stickslip risk`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RiskAnswer {
    /// What a failing draw misses.
    pub criterion: String,
    /// `"draws"` or `"boundary"`.
    pub method: &'static str,
    /// The boundary method's line parameter.
    #[serde(serialize_with = "serialize_optional_field")]
    pub line_parameter: Option<Field>,
    /// How the draws were chosen.
    pub sampling: Sampling,
    /// Their seed.
    pub seed: u64,
    /// The relative half-width asked for.
    pub tolerance: f64,
    /// The estimate.
    #[serde(flatten)]
    pub estimate: Estimate,
    /// The boundary method's check by direct draws.
    pub check: Option<Estimate>,
    /// Whether the check's interval meets the estimate's.
    pub agrees: Option<bool>,
    /// Which spreads matter.
    pub sensitivity: Sensitivity,
}

fn serialize_optional_field<S: serde::Serializer>(field: &Option<Field>, s: S) -> Result<S::Ok, S::Error> {
    match field {
        Some(f) => s.serialize_str(f.path()),
        None => s.serialize_none(),
    }
}

impl Risk {
    /// The probability of failing the requirement, its check and the sensitivity.
    pub fn answer(&self) -> Result<RiskAnswer, Error> {
        let (estimate, check, line) = match self.estimator {
            Estimator::Draws => (self.estimate()?, None, None),
            Estimator::Boundary { line, .. } => {
                let estimate = self.estimate()?;
                // An independent route: direct draws, another scramble.
                let check = self.by_draws(self.uncertainty.seed ^ 0x5eed_c4ec, CHECK_DRAWS)?;
                (estimate, Some(check), Some(self.uncertainty.parameters[line].field))
            }
        };
        let agrees = check
            .as_ref()
            .map(|c| c.interval.0 <= estimate.interval.1 && estimate.interval.0 <= c.interval.1);
        let sensitivity = sensitivity::of(self, &estimate)?;
        Ok(RiskAnswer {
            criterion: self.criterion(),
            method: match self.estimator {
                Estimator::Draws => "draws",
                Estimator::Boundary { .. } => "boundary",
            },
            line_parameter: line,
            sampling: self.uncertainty.sampling,
            seed: self.uncertainty.seed,
            tolerance: self.tolerance,
            estimate,
            check,
            agrees,
            sensitivity,
        })
    }
}
