//! The numbers behind `risk --out`'s figures: the probability against the
//! damping, and the stick-slip boundary over the two parameters whose spread
//! matters most, with draws on it.

use crate::error::Error;
use crate::problem::fields::Field;
use crate::query::risk::answer::RiskAnswer;
use crate::query::risk::{Estimate, Risk};
use crate::query::safe_region::{boundary_2d, AxisRange, Boundary2d};

/// Damping values of the probability curve.
const CURVE_POINTS: usize = 25;

/// Draws shown on the boundary.
const SHOWN_DRAWS: u64 = 1000;

/// The probability against the damping, on the search's fixed set of draws.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbabilityCurve {
    /// The damping's form (ratio or coefficient, as the file gives it).
    pub field: Field,
    /// Each damping value with its estimate.
    pub points: Vec<(f64, Estimate)>,
    /// The design's own damping.
    pub current: f64,
    /// `design.max_probability`, and the least damping found for it.
    pub target: Option<(f64, Option<f64>)>,
}

/// The boundary over two parameters with draws.
#[derive(Debug, Clone, PartialEq)]
pub struct RiskBoundary {
    /// The boundary of `M = M_target` over the two, the other uncertain parameters at their medians.
    pub map: Boundary2d,
    /// Draws: their values of the two parameters and whether the draw fails.
    pub draws: Vec<(f64, f64, bool)>,
    /// Why these two: `"Sobol total index"`, `"derivative per sd"`, or the order written.
    pub chosen_by: &'static str,
}

impl Risk {
    /// [`ProbabilityCurve`] from 0 to twice the larger of the design's damping and
    /// `least` (the least damping for the target), within `design.max_damping_ratio`.
    pub fn probability_curve(&self, target: Option<(f64, Option<f64>)>) -> Result<ProbabilityCurve, Error> {
        let advisor = &self.advisor;
        let field = advisor.damping_field();
        let (design, _) = advisor.base().validate()?;
        let current = field.value_in(&design, 0.0);
        let (per_ratio, _) = advisor.damping_scales()?;
        let least = target.and_then(|(_, least)| least).unwrap_or(0.0);
        let hi = (2.0 * current.max(least)).min(advisor.max_damping_ratio() * per_ratio);
        let hi = if hi > 0.0 {
            hi
        } else {
            advisor.max_damping_ratio() * per_ratio
        };
        let points = (0..CURVE_POINTS)
            .map(|i| {
                let v = hi * i as f64 / (CURVE_POINTS - 1) as f64;
                Ok((v, self.rebased(advisor.with_damping(v))?.search_estimate()?))
            })
            .collect::<Result<_, Error>>()?;
        Ok(ProbabilityCurve {
            field,
            points,
            current,
            target,
        })
    }

    /// [`RiskBoundary`] over the two uncertain parameters that matter most (by
    /// their Sobol total index, else their derivative per sd), or the one
    /// parameter and the damping; `None` where the requirement is not the
    /// margin of one scenario (a sticking time, or an envelope whose worst
    /// point is not one known point).
    pub fn boundary_figure(&self, answer: &RiskAnswer) -> Result<Option<RiskBoundary>, Error> {
        let parameters = &self.uncertainty.parameters;
        let scenario = match (&self.stiction, self.advisor.envelope().axes().is_empty()) {
            (_, true) => self.advisor.base(),
            (Some(s), false) if s.points.len() == 1 => s.points[0],
            _ => return Ok(None),
        };
        if self.advisor.max_sticking_time().is_some() {
            return Ok(None);
        }
        let s = &answer.sensitivity;
        let mut order: Vec<usize> = (0..parameters.len()).collect();
        let chosen_by = if s.sobol.len() == parameters.len() {
            order.sort_by(|&a, &b| s.sobol[b].total.total_cmp(&s.sobol[a].total));
            "Sobol total index"
        } else if s.derivatives.len() == parameters.len() {
            let effect = |k: usize| (s.derivatives[k].mean * s.derivatives[k].spread).abs();
            order.sort_by(|&a, &b| effect(b).total_cmp(&effect(a)));
            "derivative per sd"
        } else {
            "the order written"
        };
        // The other uncertain parameters at their medians.
        let mut base = scenario;
        for p in parameters {
            p.field.set(&mut base, p.distribution.at(0.5));
        }
        let range = |k: usize| {
            let d = &parameters[k].distribution;
            AxisRange {
                field: parameters[k].field,
                lo: d.at(5e-4),
                hi: d.at(1.0 - 5e-4),
                log: false,
            }
        };
        let x = range(order[0]);
        let y = match order.get(1) {
            Some(&k) => range(k),
            None => {
                let (per_ratio, _) = self.advisor.damping_scales()?;
                AxisRange {
                    field: self.advisor.damping_field(),
                    lo: 0.0,
                    hi: self.advisor.max_damping_ratio() * per_ratio,
                    log: false,
                }
            }
        };
        let map = boundary_2d(&base, x, y, self.advisor.target());
        let (design, _) = scenario.validate()?;
        let d = parameters.len();
        let sampler = self.sampler(d, self.uncertainty.seed);
        let (mut w, mut values) = (vec![0.0; d], vec![0.0; d]);
        let mut draws = Vec::with_capacity(SHOWN_DRAWS as usize);
        for index in 0..SHOWN_DRAWS {
            crate::numerics::cancel::check()?;
            sampler.point(index, &mut w);
            self.values(&w, &mut values);
            let fails = self.fails(&values)?;
            let y_value = match order.get(1) {
                Some(&k) => values[k],
                None => y.field.value_in(&design, 0.0),
            };
            draws.push((values[order[0]], y_value, fails));
        }
        Ok(Some(RiskBoundary { map, draws, chosen_by }))
    }
}
