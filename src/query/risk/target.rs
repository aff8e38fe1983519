//! Designs for a target probability: `design.max_probability` in
//! `min-damping` and `design`.
//!
//! **The requirement.** A design meets the target when the upper end of its
//! probability's 95 % interval is at most `design.max_probability`.
//!
//! **The search** evaluates each trial design on one fixed set of draws or
//! lines (`Risk::search_estimate`: the same uniform numbers for every
//! design, so that the estimate moves with the design and not with the
//! draws). `min-damping` bisects the damping between 0 and
//! `design.max_damping_ratio` (the probability falls as the damping rises:
//! every draw's margin does). `design` takes the cheapest point of a grid
//! over the `[[design.vary]]` bounds that meets the target (9 nodes per
//! parameter for one or two, 5 for three, 4 for four; more are refused),
//! then lowers its cost while it still meets: each parameter in turn back
//! towards its current value by bisection, then trades between pairs (one
//! parameter's change cut by a half or a quarter, the other's found by
//! bisection, kept where the cost falls by more than 1e-3 of itself), until a
//! sweep gains nothing (three sweeps at most); each bisection to 1e-3 of the change.
//! The answer is the cheaper of that point and each parameter changed alone
//! (the least change of it that meets, the others as they are).
//!
//! **The check.** The answer's probability is estimated again on an
//! independent set (another seed) to the file's `risk.tolerance`; the answer
//! is `optimal` only if that interval's upper end is below the target, else
//! the search is repeated asking for 0.8 times the target (three rounds at
//! most) and then the answer is `unverified`.

use serde::Serialize;

use crate::error::{Error, InputError};
use crate::numerics::roots::least_meeting;
use crate::problem::fields::Field;
use crate::problem::scenario::Scenario;
use crate::query::advisor::design::Change;
use crate::query::advisor::AdviceStatus;
use crate::query::risk::answer::RiskAnswer;
use crate::query::risk::{Estimate, Risk};

/// Rounds of search and check before an answer is `unverified`.
const ROUNDS: u32 = 3;

/// How much lower each new round asks for.
const STRICTER: f64 = 0.8;

/// Most `[[design.vary]]` parameters for a target probability.
pub const MAX_VARIED: usize = 4;

/// Most sweeps of the refinement of the grid's cheapest point.
const SWEEPS: usize = 3;

/// Relative precision of each bisection (of a parameter's change).
const PRECISION: f64 = 1e-3;

/// The seed's salt of the independent check.
const CHECK_SALT: u64 = 0x7e41_f1ed;

/// Which advisor query.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TargetQuery {
    /// The least damping.
    MinDamping,
    /// The cheapest change of the varied parameters.
    Design,
}

/// The answer of `min-damping` or `design` with `design.max_probability`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetAnswer {
    /// `optimal` (found and checked), `infeasible` (no design within the bounds
    /// meets the target) or `unverified` (found, but the check's interval does not lie below the target).
    pub status: AdviceStatus,
    /// Which query.
    pub query: TargetQuery,
    /// The target, `design.max_probability`.
    pub max_probability: f64,
    /// The changed parameters (for min-damping the damping).
    pub changes: Vec<Change>,
    /// The cost of the change (min-damping: none).
    pub cost: Option<f64>,
    /// The search's estimate at the answer.
    pub search: Estimate,
    /// The check at the answer: the probability on an independent set.
    pub checked: RiskAnswer,
    /// Designs the search evaluated.
    pub evaluations: usize,
    /// Rounds of search and check.
    pub rounds: u32,
}

/// The target of a problem: `design.max_probability`, in (0, 1).
pub fn max_probability(spec: &crate::problem::spec::ProblemSpec) -> Result<f64, InputError> {
    let target = spec
        .design
        .as_ref()
        .and_then(|d| d.max_probability)
        .ok_or_else(|| InputError::new("design.max_probability", "missing", "a probability in (0, 1)"))?;
    if !(target > 0.0 && target < 1.0) {
        return Err(InputError::new(
            "design.max_probability",
            target,
            "a probability in (0, 1)",
        ));
    }
    Ok(target)
}

/// Evaluations of a search, counted.
struct Search<'a> {
    risk: &'a Risk,
    limit: f64,
    evaluations: std::cell::Cell<usize>,
}

impl Search<'_> {
    /// The search's estimate of `scenario`.
    fn estimate(&self, scenario: Scenario) -> Result<Estimate, Error> {
        crate::numerics::cancel::check()?;
        self.evaluations.set(self.evaluations.get() + 1);
        self.risk.rebased(scenario)?.search_estimate()
    }

    /// Whether `scenario` meets the round's limit.
    fn meets(&self, scenario: Scenario) -> Result<bool, Error> {
        Ok(self.estimate(scenario)?.interval.1 <= self.limit)
    }
}

impl Risk {
    /// The least damping whose probability meets `target`, checked.
    pub fn min_damping_for(&self, target: f64) -> Result<TargetAnswer, Error> {
        let advisor = &self.advisor;
        let field = advisor.damping_field();
        if self.uncertainty.parameters.iter().any(|p| field.same_quantity(p.field)) {
            return Err(InputError::new(
                format!("uncertainty.{}", field.path()),
                "given",
                "absent for min-damping, which searches the damping itself",
            )
            .into());
        }
        let (per_ratio, _) = advisor.damping_scales()?;
        let hi = advisor.max_damping_ratio() * per_ratio;
        let (design, _) = advisor.base().validate()?;
        let old = field.value_in(&design, 0.0);
        self.rounds(target, TargetQuery::MinDamping, |search| {
            let at = |v: f64| advisor.with_damping(v);
            let v = if search.meets(at(0.0))? {
                0.0
            } else if !search.meets(at(hi))? {
                return Ok((AdviceStatus::Infeasible, at(hi), vec![change(field, old, hi)], None));
            } else {
                least_meeting::<Error>(|v| search.meets(at(v)), 0.0, hi)?
            };
            Ok((AdviceStatus::Optimal, at(v), vec![change(field, old, v)], None))
        })
    }

    /// The cheapest change of the varied parameters whose probability meets `target`, checked.
    pub fn design_for(&self, target: f64) -> Result<TargetAnswer, Error> {
        let advisor = &self.advisor;
        let vary = advisor.vary();
        if vary.is_empty() {
            return Err(InputError::new("design.vary", "none", "at least one [[design.vary]] entry").into());
        }
        if vary.len() > MAX_VARIED {
            return Err(InputError::new(
                "design.vary",
                format!("{} parameters", vary.len()),
                format!("at most {MAX_VARIED} with design.max_probability"),
            )
            .into());
        }
        for (i, v) in vary.iter().enumerate() {
            if self
                .uncertainty
                .parameters
                .iter()
                .any(|p| v.field().same_quantity(p.field))
            {
                return Err(InputError::new(
                    format!("design.vary[{}].param", i + 1),
                    v.field().path(),
                    "a parameter without a distribution in [uncertainty]",
                )
                .into());
            }
        }
        let changes_of = |y: &[f64]| -> Vec<Change> {
            let scenario = advisor.scenario_of(y);
            vary.iter()
                .map(|v| {
                    let design = scenario.design.validate().ok();
                    let new = design.map_or(f64::NAN, |d| v.field().value_in(&d, 0.0));
                    let mut c = change(v.field(), v.initial(), new);
                    c.cost = v.cost_of(new);
                    c
                })
                .collect()
        };
        self.rounds(target, TargetQuery::Design, |search| {
            let start = advisor.search_start();
            if search.meets(advisor.scenario_of(&start))? {
                return Ok((
                    AdviceStatus::Optimal,
                    advisor.scenario_of(&start),
                    changes_of(&start),
                    Some(0.0),
                ));
            }
            let (lo, hi) = advisor.bounds();
            let n = vary.len();
            let nodes: usize = match n {
                1 | 2 => 9,
                3 => 5,
                _ => 4,
            };
            // The grid, cheapest first: the first point that meets is the grid's cheapest.
            let mut grid: Vec<Vec<f64>> = (0..nodes.pow(n as u32))
                .map(|index| {
                    (0..n)
                        .map(|i| {
                            let node = index / nodes.pow(i as u32) % nodes;
                            lo[i] + (hi[i] - lo[i]) * node as f64 / (nodes - 1) as f64
                        })
                        .collect()
                })
                .collect();
            grid.sort_by(|a, b| advisor.cost_of(a).total_cmp(&advisor.cost_of(b)));
            let mut found = None;
            let mut least: Option<(f64, Vec<f64>)> = None;
            for y in grid {
                let estimate = search.estimate(advisor.scenario_of(&y))?;
                if estimate.interval.1 <= search.limit {
                    found = Some(y);
                    break;
                }
                if least.as_ref().is_none_or(|(p, _)| estimate.probability < *p) {
                    least = Some((estimate.probability, y));
                }
            }
            let Some(mut y) = found else {
                // Infeasible: the grid point of least probability.
                let (_, y) = least.expect("a grid has points");
                return Ok((
                    AdviceStatus::Infeasible,
                    advisor.scenario_of(&y),
                    changes_of(&y),
                    Some(advisor.cost_of(&y)),
                ));
            };
            let meets = |y: &[f64]| search.meets(advisor.scenario_of(y));
            for _ in 0..SWEEPS {
                let before = advisor.cost_of(&y);
                // Each parameter back towards its current value.
                for i in 0..n {
                    y[i] = least_change(|t| meets(&with(&y, i, start[i] + t * (y[i] - start[i]))), 1.0)
                        .map(|t| start[i] + t * (y[i] - start[i]))?;
                }
                // Trades: one parameter's change cut, another's found.
                for i in 0..n {
                    if y[i] == start[i] {
                        continue;
                    }
                    for j in (0..n).filter(|&j| j != i) {
                        // j's change grows from where it is towards the bound it moves to.
                        let bound = if y[j] >= start[j] { hi[j] } else { lo[j] };
                        if y[j] == bound {
                            continue;
                        }
                        for cut in [0.5, 0.25] {
                            let mut trial = with(&y, i, y[i] - cut * (y[i] - start[i]));
                            if !meets(&with(&trial, j, bound))? {
                                continue;
                            }
                            let from = trial[j];
                            let t = least_change(|t| meets(&with(&trial, j, from + t * (bound - from))), 1.0)?;
                            trial[j] = from + t * (bound - from);
                            if advisor.cost_of(&trial) < advisor.cost_of(&y) * (1.0 - PRECISION) {
                                y = trial;
                                break;
                            }
                        }
                    }
                }
                if advisor.cost_of(&y) >= before * (1.0 - PRECISION) {
                    break;
                }
            }
            // Each parameter alone, the others as they are: the refined point must beat these too.
            for i in 0..n {
                for bound in [lo[i], hi[i]] {
                    let alone = with(&start, i, bound);
                    if bound == start[i] || !meets(&alone)? {
                        continue;
                    }
                    let t = least_change(|t| meets(&with(&start, i, start[i] + t * (bound - start[i]))), 1.0)?;
                    let alone = with(&start, i, start[i] + t * (bound - start[i]));
                    if advisor.cost_of(&alone) < advisor.cost_of(&y) {
                        y = alone;
                    }
                }
            }
            Ok((
                AdviceStatus::Optimal,
                advisor.scenario_of(&y),
                changes_of(&y),
                Some(advisor.cost_of(&y)),
            ))
        })
    }

    /// Search (by `search`, returning the status, the design, its changes and
    /// cost) and check, in rounds that ask for less each time a check fails.
    fn rounds(
        &self,
        target: f64,
        query: TargetQuery,
        search: impl Fn(&Search) -> Result<(AdviceStatus, Scenario, Vec<Change>, Option<f64>), Error>,
    ) -> Result<TargetAnswer, Error> {
        let mut evaluations = 0;
        let mut limit = target;
        for round in 1..=ROUNDS {
            let s = Search {
                risk: self,
                limit,
                evaluations: std::cell::Cell::new(0),
            };
            let (mut status, scenario, changes, cost) = search(&s)?;
            evaluations += s.evaluations.get();
            let at = self.rebased(scenario)?;
            let estimate = at.search_estimate()?;
            let mut independent = at.clone();
            independent.uncertainty.seed ^= CHECK_SALT;
            let checked = independent.answer()?;
            let passes = checked.estimate.interval.1 < target;
            if status == AdviceStatus::Optimal && !passes {
                if round < ROUNDS {
                    limit *= STRICTER;
                    continue;
                }
                status = AdviceStatus::Unverified;
            }
            return Ok(TargetAnswer {
                status,
                query,
                max_probability: target,
                changes,
                cost: match query {
                    TargetQuery::MinDamping => None,
                    TargetQuery::Design => cost,
                },
                search: estimate,
                checked,
                evaluations,
                rounds: round,
            });
        }
        unreachable!("the last round returns")
    }
}

/// The change of `field` from `old` to `new`.
fn change(field: Field, old: f64, new: f64) -> Change {
    Change {
        param: field.path(),
        old,
        new,
        relative_change: new / old - 1.0,
        cost: 0.0,
    }
}

/// `y` with coordinate `i` set to `value`.
fn with(y: &[f64], i: usize, value: f64) -> Vec<f64> {
    let mut out = y.to_vec();
    out[i] = value;
    out
}

/// The least `t` in `[0, hi]` for which `meets(t)`, given that `meets(hi)`, to [`PRECISION`].
fn least_change(meets: impl Fn(f64) -> Result<bool, Error>, hi: f64) -> Result<f64, Error> {
    if meets(0.0)? {
        return Ok(0.0);
    }
    let (mut lo, mut hi) = (0.0, hi);
    while hi - lo > PRECISION * hi {
        let mid = 0.5 * (lo + hi);
        if meets(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(hi)
}
