//! The design advisor: the least damping that removes
//! stick-slip, and the cheapest change of parameters within bounds, both
//! with a required velocity margin over an operating envelope.
//!
//! **min-damping** solves `min_envelope M(ζ) = M_target` with argmin's
//! `BrentRoot` (the worst-case margin rises with ζ at every point).
//!
//! **design** minimises `Σ cost_i · |y_i − y_i⁰|` with `y = ln p` (default) or
//! `y = p` (`cost_model = "linear"`), subject to the worst-case margin
//! `g(y) = min_envelope M − M_target ≥ 0` and the bounds, by sequential
//! linear-quadratic programming: each step solves, with clarabel,
//!
//! ```text
//!   min  Σ w_i (s⁺_i + s⁻_i) + π t + ½ ε |d|²
//!   s.t. y + d − y⁰ = s⁺ − s⁻,   s⁺, s⁻, t ≥ 0,
//!        g + ∇g·d + t ≥ 0,       |d_i| ≤ Δ,   y_min ≤ y + d ≤ y_max,
//! ```
//!
//! the `|·|` cost exact through the split `s⁺ − s⁻`, the constraint made
//! elastic by `t` with penalty `π`, and a trust region `Δ` steered by the
//! ratio of actual to predicted decrease of `cost + π max(0, −g)`. The step
//! stops when the predicted decrease vanishes (the linearised KKT conditions
//! hold). Every one-parameter change that reaches the margin is found exactly
//! by root finding and reported, ranked by cost; the answer is never costlier
//! than the best of them.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use serde::Serialize;

use crate::engine::metrics::Metrics;
use crate::error::{Error, InputError};
use crate::numerics::roots::{least_meeting, scan_for_roots, Scan};
use crate::problem::fields::{Field, FIELDS};
use crate::problem::scenario::Scenario;
use crate::problem::spec::{CostModel, Criterion, ProblemSpec};
use crate::query::envelope::{Envelope, Objective, Verification, WorstPoint};
use crate::query::margin::central_differences;

/// A result's status: outcomes, not errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The margin is reached; for `design`, at a KKT point of least cost.
    Optimal,
    /// No change within the bounds reaches the margin.
    Infeasible,
    /// The iteration limit stopped the search.
    MaxIterations,
    /// The search ended, but an independent check over the envelope found a
    /// point that misses the requirement (reported as the worst point).
    Unverified,
}

/// A parameter the design search may change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable {
    /// The parameter.
    pub(crate) field: Field,
    /// Lower bound, in the parameter's unit.
    pub(crate) min: f64,
    /// Upper bound, in the parameter's unit.
    pub(crate) max: f64,
    /// Weight of a change (`[[design.vary]] cost`), > 0.
    pub(crate) cost: f64,
    /// How the cost grows with the change.
    pub(crate) model: CostModel,
    /// The design's current value.
    pub(crate) initial: f64,
}

impl Variable {
    /// The parameter.
    pub fn field(&self) -> Field {
        self.field
    }

    /// Lower bound, in the parameter's unit.
    pub fn min(&self) -> f64 {
        self.min
    }

    /// Upper bound, in the parameter's unit.
    pub fn max(&self) -> f64 {
        self.max
    }

    /// Weight of a change (`[[design.vary]] cost`), > 0.
    pub fn cost(&self) -> f64 {
        self.cost
    }

    /// How the cost grows with the change.
    pub fn model(&self) -> CostModel {
        self.model
    }

    /// The design's current value.
    pub fn initial(&self) -> f64 {
        self.initial
    }
}

impl Variable {
    /// The search coordinate of a value: `ln p`, or `p` scaled to order one.
    fn coordinate(&self, p: f64) -> f64 {
        match self.model {
            CostModel::Log => p.ln(),
            CostModel::Linear => p / self.scale(),
        }
    }
    /// The value of a coordinate, held to the bounds (`y · scale` of a bound
    /// can round past it, or underflow to 0 over a range of 1e-300 to 1e300).
    fn value(&self, y: f64) -> f64 {
        // The start itself, exactly (exp(ln p) need not give p back).
        if y == self.coordinate(self.initial) {
            return self.initial;
        }
        let p = match self.model {
            CostModel::Log => y.exp(),
            CostModel::Linear => y * self.scale(),
        };
        p.clamp(self.min, self.max)
    }
    fn scale(&self) -> f64 {
        self.initial.abs().max(self.max - self.min).max(f64::MIN_POSITIVE)
    }
    /// Cost weight per unit of the coordinate.
    fn weight(&self) -> f64 {
        match self.model {
            CostModel::Log => self.cost,
            CostModel::Linear => self.cost * self.scale(),
        }
    }
    /// The cost of changing this parameter to `p`.
    pub fn cost_of(&self, p: f64) -> f64 {
        self.weight() * (self.coordinate(p) - self.coordinate(self.initial)).abs()
    }
}

/// A validated design query.
#[derive(Debug, Clone, PartialEq)]
pub struct Advisor {
    /// The problem's design and simulation settings, the point every query starts from.
    pub(crate) base: Scenario,
    /// Where the requirement must hold.
    pub(crate) envelope: Envelope,
    /// Required velocity margin.
    pub(crate) target: f64,
    /// Largest damping ratio min-damping may propose (–).
    pub(crate) max_damping_ratio: f64,
    /// Most SQP iterations of `design`.
    pub(crate) max_iterations: u32,
    /// The parameters `design` may change, in the order written.
    pub(crate) vary: Vec<Variable>,
    /// What counts as cured.
    pub(crate) criterion: Criterion,
    /// How much more than the requirement the search asks for: 0, raised
    /// when a check fails by a hair (an interior minimum over the envelope
    /// that the search resolves to its rounding).
    pub(crate) search_slack: f64,
}

impl Advisor {
    /// The problem's design and simulation settings, the point every query starts from.
    pub fn base(&self) -> Scenario {
        self.base
    }

    /// Where the requirement must hold.
    pub fn envelope(&self) -> &Envelope {
        &self.envelope
    }

    /// Required velocity margin.
    pub fn target(&self) -> f64 {
        self.target
    }

    /// Largest damping ratio min-damping may propose (–).
    pub fn max_damping_ratio(&self) -> f64 {
        self.max_damping_ratio
    }

    /// Most SQP iterations of `design`.
    pub fn max_iterations(&self) -> u32 {
        self.max_iterations
    }

    /// The parameters `design` may change, in the order written.
    pub fn vary(&self) -> &[Variable] {
        &self.vary
    }

    /// What counts as cured.
    pub fn criterion(&self) -> Criterion {
        self.criterion
    }

    /// How much more than the requirement the search asks for: 0, raised
    /// when a check fails by a hair (an interior minimum over the envelope
    /// that the search resolves to its rounding).
    pub fn search_slack(&self) -> f64 {
        self.search_slack
    }
}

/// How an answer was checked: an independent re-evaluation over the envelope.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Checked {
    /// Points of the envelope at which the answer was re-evaluated.
    pub points: usize,
    /// Rounds of search: each failed check adds its worst point to the search.
    pub rounds: u32,
}

/// The required velocity margin `v_min/u` of a problem: `[design] margin`,
/// 0 (the boundary itself) when not given, refused outside [0, 1].
pub fn required_margin(spec: &ProblemSpec) -> Result<f64, InputError> {
    let target = spec.design.as_ref().and_then(|d| d.margin).unwrap_or(0.0);
    if !(target.is_finite() && (0.0..=1.0).contains(&target)) {
        return Err(InputError::new(
            "design.margin",
            target,
            "a number from 0 to 1 (the velocity margin v_min/u)",
        ));
    }
    Ok(target)
}

impl Advisor {
    /// The query of a problem: its design, envelope and `[design]` section.
    pub fn from_spec(spec: &ProblemSpec) -> Result<Advisor, InputError> {
        let base = spec.scenario();
        let (design, duration) = base.validate()?;
        let envelope = match &spec.envelope {
            Some(table) => Envelope::parse(table)?,
            None => Envelope::default(),
        };
        envelope.validate(&base)?;
        let section = spec.design.clone().unwrap_or_default();
        let target = required_margin(spec)?;
        let max_damping_ratio = section.max_damping_ratio.unwrap_or(1.0);
        if !(max_damping_ratio.is_finite() && max_damping_ratio > 0.0) {
            return Err(InputError::new(
                "design.max_damping_ratio",
                max_damping_ratio,
                "a finite number > 0",
            ));
        }
        let criterion = section.criterion.unwrap_or(match design.friction().model() {
            crate::model::friction::FrictionModel::Stiction => Criterion::NoSticking,
            _ => Criterion::SteadySliding,
        });
        let max_iterations = section.max_iterations.unwrap_or(100);
        if max_iterations == 0 {
            return Err(InputError::new("design.max_iterations", 0, "a whole number ≥ 1"));
        }
        let mut vary: Vec<Variable> = Vec::new();
        for (i, v) in section.vary.iter().enumerate() {
            let name = |key: &str| format!("design.vary[{}].{key}", i + 1);
            let field = Field::from_value(&v.param, &format!("design.vary[{}].param", i + 1))?;
            if field == Field::Duration || field == Field::Gravity {
                return Err(InputError::new(
                    name("param"),
                    &v.param,
                    "a design parameter (not simulation.duration or system.gravity)",
                ));
            }
            if let Some(held) = [Some(field), field.partner()]
                .into_iter()
                .flatten()
                .find(|&f| envelope.contains(f))
            {
                return Err(InputError::new(
                    name("param"),
                    &v.param,
                    if held == field {
                        "a parameter that is not also in [envelope]".to_string()
                    } else {
                        format!("a parameter whose other form ({}) is not in [envelope]", held.path())
                    },
                ));
            }
            if let Some(other) = vary.iter().find(|w| field.same_quantity(w.field)) {
                return Err(InputError::new(
                    name("param"),
                    &v.param,
                    format!("a parameter not varied already (as {})", other.field),
                ));
            }
            let model = v.cost_model.unwrap_or_default();
            let cost = v.cost.unwrap_or(1.0);
            if !(v.min.is_finite() && v.max.is_finite() && v.min < v.max) {
                return Err(InputError::new(
                    name("max"),
                    v.max,
                    format!("a finite number > min = {}", v.min),
                ));
            }
            if model == CostModel::Log && v.min <= 0.0 {
                return Err(InputError::new(
                    name("min"),
                    v.min,
                    "a number > 0 with cost_model = \"log\" (or use cost_model = \"linear\")",
                ));
            }
            if !(cost.is_finite() && cost > 0.0) {
                return Err(InputError::new(name("cost"), cost, "a finite number > 0"));
            }
            // Each bound must itself be a valid value of the parameter, so that
            // the search never meets a value the user did not write.
            for (key, bound) in [("min", v.min), ("max", v.max)] {
                let mut at_bound = base;
                field.set(&mut at_bound, bound);
                if let Err(e) = at_bound.validate() {
                    if e.field == field.path() {
                        return Err(InputError::new(name(key), bound, e.allowed));
                    }
                }
            }
            let initial = field.value_in(&design, duration.unwrap_or(0.0));
            if model == CostModel::Log && initial <= 0.0 {
                return Err(InputError::new(
                    name("param"),
                    format!("{} = {initial}", v.param),
                    "a current value > 0 with cost_model = \"log\" (or use cost_model = \"linear\")",
                ));
            }
            vary.push(Variable {
                field,
                min: v.min,
                max: v.max,
                cost,
                model,
                initial,
            });
        }
        Ok(Advisor {
            base,
            envelope,
            target,
            max_damping_ratio,
            max_iterations,
            vary,
            criterion,
            search_slack: 0.0,
        })
    }

    /// What the worst-point search minimises.
    pub fn objective(&self) -> Objective {
        match self.criterion {
            Criterion::NoSticking => Objective::Margin,
            Criterion::SteadySliding => Objective::SteadySliding { target: self.target },
        }
    }

    /// The worst point over the envelope (and any probes) of `scenario`.
    fn worst(&self, scenario: &Scenario) -> Result<WorstPoint, Error> {
        self.envelope.worst_point_of(scenario, self.objective())
    }

    /// Run `query` until an independent check over the envelope agrees with it:
    /// a failed check adds the point it found to the search (an outer
    /// approximation of the semi-infinite constraint) and runs again, asking
    /// for a hair more than the requirement (`search_slack`: 1e-12, then ten
    /// times the last, at most 1e-8) so that an interior minimum
    /// resolved to its rounding is not missed again; after [`CHECK_ROUNDS`]
    /// rounds the answer is `unverified` at that point.
    /// `scenario_of(answer)` gives the answer's design and simulation settings.
    fn verified<T: Checkable>(
        &self,
        query: impl Fn(&Advisor) -> Result<T, Error>,
        scenario_of: impl Fn(&T) -> Scenario,
    ) -> Result<T, Error> {
        let mut advisor = self.clone();
        for round in 1..=CHECK_ROUNDS {
            let mut answer = query(&advisor)?;
            if !matches!(answer.status(), Status::Optimal | Status::MaxIterations) {
                answer.record(
                    Checked {
                        points: 0,
                        rounds: round,
                    },
                    None,
                );
                return Ok(answer);
            }
            let check = self.envelope.verify(&scenario_of(&answer), self.objective())?;
            let checked = Checked {
                points: check.samples,
                rounds: round,
            };
            if self.accepts(&check.worst) {
                answer.record(checked, None);
                return Ok(answer);
            }
            if round == CHECK_ROUNDS || self.envelope.axes.is_empty() {
                answer.record(checked, Some(check.worst));
                return Ok(answer);
            }
            // The check's worst point and every grid point that misses join the search.
            let missing = check
                .lowest
                .iter()
                .filter(|(value, _)| !self.meets(value - self.target))
                .map(|(_, values)| values.clone());
            advisor
                .envelope
                .probes
                .extend(std::iter::once(check.worst.values.iter().map(|&(_, v)| v).collect()).chain(missing));
            advisor.search_slack = (10.0 * advisor.search_slack).clamp(1e-12, 1e-8);
        }
        unreachable!("the last round returns")
    }

    /// Whether a worst point meets the requirement: [`Advisor::meets`], or a
    /// margin of exactly 0 where that does not stick (`F_s = F_c`).
    pub fn accepts(&self, worst: &WorstPoint) -> bool {
        let slack = worst.value - self.target;
        slack > 0.0 || (slack == 0.0 && (self.target > 0.0 || !worst.sticks_at_zero))
    }

    /// Whether a margin slack `g = M − M_target` meets the requirement: `M ≥ M_target`,
    /// strictly for the default target 0 (at `M = 0` the block touches `v = 0` and sticks).
    /// The search asks for `search_slack` more (raised by the checked search rounds).
    pub fn meets(&self, slack: f64) -> bool {
        let slack = slack - self.search_slack;
        slack > 0.0 || (slack == 0.0 && self.target > 0.0)
    }
}

/// What [`Advisor::verified`] needs of an answer: its status, and where to
/// record how it was checked.
trait Checkable {
    fn status(&self) -> Status;
    /// Record the check; one that failed makes the answer `unverified`, with
    /// the point where it failed as its worst point.
    fn record(&mut self, checked: Checked, failed: Option<WorstPoint>);
}

macro_rules! checkable {
    ($answer:ty) => {
        impl Checkable for $answer {
            fn status(&self) -> Status {
                self.status
            }
            fn record(&mut self, checked: Checked, failed: Option<WorstPoint>) {
                self.checked = checked;
                if let Some(worst) = failed {
                    self.status = Status::Unverified;
                    self.margin = worst.margin;
                    self.worst_point = worst;
                }
            }
        }
    };
}
checkable!(MinDamping);
checkable!(DesignAnswer);

/// Search rounds before an answer that still fails its check is `unverified`.
pub const CHECK_ROUNDS: u32 = 6;

/// The answer of min-damping.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinDamping {
    /// Whether the least damping was found and passed its check.
    pub status: Status,
    /// The form of the damping held over the envelope: [`Field::DampingRatio`]
    /// or [`Field::Damping`], as the problem gives it. Where the envelope varies
    /// the mass or stiffness, only this form is valid over all of it.
    #[serde(serialize_with = "crate::query::envelope::serialize_field")]
    pub held: Field,
    /// What the damping had to achieve.
    pub criterion: Criterion,
    /// How the answer was checked.
    pub checked: Checked,
    /// Least damping ratio at the nominal design (–).
    pub damping_ratio: f64,
    /// The same as a damping coefficient (N·s/m).
    pub damping: f64,
    /// Worst-case velocity margin over the envelope with this damping (–).
    pub margin: f64,
    /// Where over the envelope the margin is lowest with this damping.
    pub worst_point: WorstPoint,
}

impl Advisor {
    /// The least damping with the required margin over the envelope. The
    /// damping varies in the form the problem gives it (ratio or coefficient).
    /// An `optimal` answer has passed [`Envelope::verify`].
    pub fn min_damping(&self) -> Result<MinDamping, Error> {
        if let Some(held) = [Field::Damping, Field::DampingRatio]
            .into_iter()
            .find(|&f| self.envelope.contains(f))
        {
            return Err(InputError::new(
                format!("envelope.{}", held.path()),
                "given",
                "absent for min-damping, which searches the damping itself (design can keep it in [envelope])",
            )
            .into());
        }
        // The value printed is the value checked.
        let answer = self.verified(Advisor::min_damping_once, |answer| {
            self.with_damping(answer.searched_value())
        })?;
        if answer.status == Status::Unverified {
            return self.min_damping_by_checks(answer);
        }
        Ok(answer)
    }

    /// The damping field min-damping varies: the form the problem gives.
    fn damping_field(&self) -> Field {
        if self.base.design.system.damping.is_some() {
            Field::Damping
        } else {
            Field::DampingRatio
        }
    }

    /// The damping ratio per unit of the searched field, and the coefficient per ratio.
    fn damping_scales(&self) -> Result<(f64, f64), Error> {
        let (design, _) = self.base.validate()?;
        let coefficient_per_ratio = crate::model::design::critical_damping(design.stiffness(), design.mass());
        let per_ratio = if self.damping_field() == Field::Damping {
            coefficient_per_ratio
        } else {
            1.0
        };
        Ok((per_ratio, coefficient_per_ratio))
    }

    /// A min-damping answer at `v` (in the searched field's unit).
    fn damping_answer(&self, status: Status, v: f64, worst: WorstPoint) -> Result<MinDamping, Error> {
        let (per_ratio, coefficient_per_ratio) = self.damping_scales()?;
        let ratio = v / per_ratio;
        let field = self.damping_field();
        Ok(MinDamping {
            status,
            criterion: self.criterion,
            checked: Checked { points: 0, rounds: 0 },
            damping_ratio: ratio,
            damping: if field == Field::Damping {
                v
            } else {
                ratio * coefficient_per_ratio
            },
            held: field,
            margin: worst.margin,
            worst_point: worst,
        })
    }

    /// `self.base` with the searched damping field at `v`.
    fn with_damping(&self, v: f64) -> Scenario {
        let mut s = self.base;
        self.damping_field().set(&mut s, v);
        s
    }

    fn min_damping_once(&self) -> Result<MinDamping, Error> {
        let (per_ratio, _) = self.damping_scales()?;
        let hi = self.max_damping_ratio * per_ratio;
        let at = |v: f64| self.worst(&self.with_damping(v));
        let at_zero = at(0.0)?;
        if self.accepts(&at_zero) {
            return self.damping_answer(Status::Optimal, 0.0, at_zero);
        }
        let at_hi = at(hi)?;
        if !self.meets(at_hi.value - self.target) {
            return self.damping_answer(Status::Infeasible, hi, at_hi);
        }
        let v = least_meeting::<Error>(|v| Ok(self.meets(at(v)?.value - self.target)), 0.0, hi)?;
        self.damping_answer(Status::Optimal, v, at(v)?)
    }

    /// When the search's answers keep failing their check (a margin that is
    /// not monotone in the damping across the envelope: a sticking band that
    /// moves with it), the check itself decides: bisection on "passes the
    /// check" between the last damping that failed it and the bound.
    fn min_damping_by_checks(&self, failed: MinDamping) -> Result<MinDamping, Error> {
        let (per_ratio, _) = self.damping_scales()?;
        let hi = self.max_damping_ratio * per_ratio;
        let lo = failed.searched_value();
        let check = |v: f64| self.envelope.verify(&self.with_damping(v), self.objective());
        let mut points = failed.checked.points;
        let mut count = |c: &Verification| {
            points += c.samples;
        };
        let at_hi = check(hi)?;
        count(&at_hi);
        let (status, v, worst) = if !self.accepts(&at_hi.worst) {
            (Status::Infeasible, hi, at_hi.worst)
        } else {
            let v = least_meeting::<Error>(
                |v| {
                    let c = check(v)?;
                    count(&c);
                    Ok(self.accepts(&c.worst))
                },
                lo,
                hi,
            )?;
            let last = check(v)?;
            count(&last);
            (Status::Optimal, v, last.worst)
        };
        let mut answer = self.damping_answer(status, v, worst)?;
        answer.checked = Checked {
            points,
            rounds: CHECK_ROUNDS + 1,
        };
        Ok(answer)
    }
}

impl MinDamping {
    /// The answer in the form the search varied: the coefficient where the
    /// problem gives `damping`, else the ratio.
    pub fn searched_value(&self) -> f64 {
        match self.held {
            Field::Damping => self.damping,
            _ => self.damping_ratio,
        }
    }
}

/// One changed parameter of a design answer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Change {
    /// The parameter's path, e.g. `system.stiffness`.
    pub param: &'static str,
    /// Its value before, in its unit.
    pub old: f64,
    /// Its value after, in its unit.
    pub new: f64,
    /// `new/old − 1`.
    pub relative_change: f64,
    /// This change's share of the answer's cost.
    pub cost: f64,
}

/// A change of one parameter alone, found by root finding.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Alternative {
    /// The parameter's path.
    pub param: &'static str,
    /// Whether changing it alone reaches the margin within its bounds.
    pub status: Status,
    /// The value that reaches the margin (or the bound with the best margin when infeasible).
    pub new: f64,
    /// The cost of the change (as [`Variable::cost_of`]).
    pub cost: f64,
    /// Worst-case velocity margin over the envelope after the change (–).
    pub margin: f64,
}

/// The answer of `design`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignAnswer {
    /// Whether a change was found and passed its check.
    pub status: Status,
    /// What the design had to achieve.
    pub criterion: Criterion,
    /// How the answer was checked.
    pub checked: Checked,
    /// The answer's design and simulation settings (in JSON as `parameters`).
    #[serde(skip)]
    pub scenario: Scenario,
    /// Every design parameter of the answer, by path.
    pub parameters: Vec<(&'static str, f64)>,
    /// Each varied parameter, changed or not.
    pub changes: Vec<Change>,
    /// Total cost of the changes.
    pub cost: f64,
    /// Worst-case velocity margin over the envelope of the answer (–).
    pub margin: f64,
    /// Where over the envelope the answer's margin is lowest.
    pub worst_point: WorstPoint,
    /// One-parameter changes, cheapest first (infeasible ones last).
    pub alternatives: Vec<Alternative>,
    /// The answer re-simulated at its nominal operating point.
    pub metrics: Metrics,
    /// SQP iterations taken.
    pub iterations: u32,
}

/// Where the SQP ends.
struct SqpEnd {
    y: Vec<f64>,
    iterations: u32,
    converged: bool,
}

impl Advisor {
    fn scenario_of(&self, y: &[f64]) -> Scenario {
        let mut s = self.base;
        for (v, &yi) in self.vary.iter().zip(y) {
            v.field.set(&mut s, v.value(yi));
        }
        s
    }

    fn cost_of(&self, y: &[f64]) -> f64 {
        self.vary
            .iter()
            .zip(y)
            .map(|(v, &yi)| v.weight() * (yi - v.coordinate(v.initial)).abs())
            .sum()
    }

    /// Worst-case margin minus the target.
    fn slack(&self, y: &[f64]) -> Result<f64, Error> {
        Ok(self.worst(&self.scenario_of(y))?.value - self.target)
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (
            self.vary.iter().map(|v| v.coordinate(v.min)).collect(),
            self.vary.iter().map(|v| v.coordinate(v.max)).collect(),
        )
    }

    /// `(g, ∇g)` by central differences inside the bounds, one-sided at them.
    fn slack_and_gradient(&self, y: &[f64]) -> Result<(f64, Vec<f64>), Error> {
        let g = self.slack(y)?;
        let (lo, hi) = self.bounds();
        Ok((g, central_differences(|y| self.slack(y), y, g, (&lo, &hi))?))
    }

    /// One subproblem: the step `d`, or `None` where clarabel ends it unsolved.
    fn step(&self, y: &[f64], g: f64, gradient: &[f64], radius: f64, penalty: f64) -> Result<Option<Vec<f64>>, Error> {
        let n = y.len();
        let (lo, hi) = self.bounds();
        let y0: Vec<f64> = self.vary.iter().map(|v| v.coordinate(v.initial)).collect();
        // Unknowns: d (n), s⁺ (n), s⁻ (n), t (1).
        let size = 3 * n + 1;
        let mut p = vec![vec![0.0; size]; size];
        for (i, row) in p.iter_mut().enumerate().take(n) {
            row[i] = 1e-8;
        }
        // The step does not depend on a common factor of the costs; dividing
        // it out keeps the QP's data of order one (costs of 1e10 made clarabel
        // report an infeasible subproblem).
        let unit = self.vary.iter().map(|v| v.weight()).fold(f64::MIN_POSITIVE, f64::max);
        let mut q = vec![0.0; size];
        for (i, v) in self.vary.iter().enumerate() {
            q[n + i] = v.weight() / unit;
            q[2 * n + i] = v.weight() / unit;
        }
        q[3 * n] = penalty / unit;
        let mut a: Vec<Vec<f64>> = Vec::new();
        let mut b = Vec::new();
        // Equalities: d − s⁺ + s⁻ = y⁰ − y.
        for i in 0..n {
            let mut row = vec![0.0; size];
            row[i] = 1.0;
            row[n + i] = -1.0;
            row[2 * n + i] = 1.0;
            a.push(row);
            b.push(y0[i] - y[i]);
        }
        // Non-negativity of s⁺, s⁻, t.
        for j in n..size {
            let mut row = vec![0.0; size];
            row[j] = -1.0;
            a.push(row);
            b.push(0.0);
        }
        // Linearised margin: −∇g·d − t ≤ g.
        let mut row = vec![0.0; size];
        for i in 0..n {
            row[i] = -gradient[i];
        }
        row[3 * n] = -1.0;
        a.push(row);
        b.push(g);
        // Trust region and bounds on d.
        for i in 0..n {
            let mut up = vec![0.0; size];
            up[i] = 1.0;
            a.push(up);
            b.push(radius.min(hi[i] - y[i]).max(0.0));
            let mut down = vec![0.0; size];
            down[i] = -1.0;
            a.push(down);
            b.push(radius.min(y[i] - lo[i]).max(0.0));
        }
        let cones = [
            SupportedConeT::ZeroConeT(n),
            SupportedConeT::NonnegativeConeT(a.len() - n),
        ];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .build()
            .map_err(|e| Error::Numerical(format!("clarabel settings: {e:?}")))?;
        let p: CscMatrix<f64> = CscMatrix::from(&p);
        let a: CscMatrix<f64> = CscMatrix::from(&a);
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
            .map_err(|e| Error::Numerical(format!("clarabel setup: {e:?}")))?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Some(solver.solution.x[..n].to_vec())),
            // A subproblem the solver could not finish only proposes no step:
            // the trust region shrinks, as for a rejected step.
            _ => Ok(None),
        }
    }

    /// The SQP from `start` (coordinates).
    fn sqp(&self, start: Vec<f64>) -> Result<SqpEnd, Error> {
        let mut y = start;
        let mut radius = 0.5;
        let total_weight: f64 = self.vary.iter().map(|v| v.weight()).sum();
        let mut penalty = 0.0f64;
        for iteration in 1..=self.max_iterations {
            let (g, gradient) = self.slack_and_gradient(&y)?;
            let steepest = gradient.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            penalty = penalty.max(100.0 * total_weight / steepest.max(1e-6));
            let merit = |y: &[f64], g: f64| self.cost_of(y) + penalty * (-g).max(0.0);
            let Some(d) = self.step(&y, g, &gradient, radius, penalty)? else {
                radius *= 0.25;
                if radius < 1e-12 {
                    return Ok(SqpEnd {
                        y,
                        iterations: iteration,
                        converged: false,
                    });
                }
                continue;
            };
            let trial: Vec<f64> = y.iter().zip(&d).map(|(a, b)| a + b).collect();
            let linear_g = g + gradient.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>();
            let predicted = merit(&y, g) - (self.cost_of(&trial) + penalty * (-linear_g).max(0.0));
            let step_size = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if predicted <= 1e-12 * (1.0 + merit(&y, g)) || step_size < 1e-12 {
                return Ok(SqpEnd {
                    y,
                    iterations: iteration,
                    converged: true,
                });
            }
            let actual = merit(&y, g) - merit(&trial, self.slack(&trial)?);
            let ratio = actual / predicted;
            if ratio > 0.1 {
                y = trial;
                if ratio > 0.75 && step_size > 0.99 * radius {
                    radius = (2.0 * radius).min(4.0);
                }
            } else {
                radius = 0.25 * step_size;
            }
            if radius < 1e-12 {
                return Ok(SqpEnd {
                    y,
                    iterations: iteration,
                    converged: true,
                });
            }
        }
        Ok(SqpEnd {
            y,
            iterations: self.max_iterations,
            converged: false,
        })
    }

    /// Make `y` feasible by the shortest move along ∇g, when it is just short
    /// of the margin (the SQP ends on the constraint to its tolerance).
    fn polish(&self, y: Vec<f64>) -> Result<Vec<f64>, Error> {
        let (g, gradient) = self.slack_and_gradient(&y)?;
        if self.meets(g) {
            return Ok(y);
        }
        let norm = gradient.iter().map(|d| d * d).sum::<f64>().sqrt();
        if norm == 0.0 {
            return Ok(y);
        }
        let (lo, hi) = self.bounds();
        let along = |s: f64| -> Vec<f64> {
            y.iter()
                .zip(&gradient)
                .enumerate()
                .map(|(i, (a, d))| (a + s * d / norm).clamp(lo[i], hi[i]))
                .collect()
        };
        let mut reach = 1e-9;
        while !self.meets(self.slack(&along(reach))?) {
            reach *= 4.0;
            if reach > 10.0 {
                return Ok(y);
            }
        }
        let s = least_meeting::<Error>(|s| Ok(self.meets(self.slack(&along(s))?)), 0.0, reach)?;
        Ok(along(s))
    }

    /// The change of one variable alone that reaches the margin at least cost:
    /// from the current value towards each bound, the first point that meets
    /// the requirement, found on a scan in the search coordinate (32 even steps,
    /// and steps halving towards the current value, so that a bound decades
    /// away does not hide a nearby answer), then [`least_meeting`].
    fn alternative(&self, index: usize) -> Result<Alternative, Error> {
        let v = self.vary[index];
        let worst_at = |p: f64| -> Result<WorstPoint, Error> {
            let mut s = self.base;
            v.field.set(&mut s, p);
            self.worst(&s)
        };
        let at = |p: f64| -> Result<f64, Error> { Ok(worst_at(p)?.value - self.target) };
        let p0 = v.initial.clamp(v.min, v.max);
        let g0 = at(p0)?;

        let mut fractions: Vec<f64> = std::iter::once(0.0)
            .chain((1..=32).map(|k| k as f64 / 32.0))
            .chain((6..=52).map(|j| 0.5f64.powi(j)))
            .collect();
        fractions.sort_by(f64::total_cmp);
        let y0 = v.coordinate(p0);
        let mut best: Option<(f64, f64)> = self.meets(g0).then(|| (p0, v.cost_of(p0)));
        let mut best_infeasible = (p0, g0);
        for end in [v.min, v.max] {
            if end == p0 || best.is_some_and(|(p, _)| p == p0) {
                continue;
            }
            let span = v.coordinate(end) - y0;
            let value_at = |t: f64| v.value(y0 + t * span);
            // From the current value (t = 0, known not to meet) outwards to the first point that meets.
            let scanned = scan_for_roots(
                &fractions,
                |t| {
                    if t == 0.0 {
                        return Ok(false);
                    }
                    let p = value_at(t);
                    let g = at(p)?;
                    if g > best_infeasible.1 {
                        best_infeasible = (p, g);
                    }
                    Ok(self.meets(g))
                },
                |a: &bool, b: &bool| a != b,
                |lo, hi, _, _| least_meeting::<Error>(|t| Ok(self.meets(at(value_at(t))?)), lo, hi),
                Scan::UntilFirst,
            )?;
            if let Some(&t) = scanned.roots.first() {
                let p = value_at(t);
                if best.is_none_or(|(_, c)| v.cost_of(p) < c) {
                    best = Some((p, v.cost_of(p)));
                }
            }
        }
        let (status, p) = match best {
            Some((p, _)) => (Status::Optimal, p),
            None => (Status::Infeasible, best_infeasible.0),
        };
        Ok(Alternative {
            param: v.field.path(),
            status,
            new: p,
            cost: v.cost_of(p),
            margin: worst_at(p)?.margin,
        })
    }

    /// The cheapest change of the varied parameters that reaches the margin
    /// over the envelope. An `optimal` answer has passed [`Envelope::verify`].
    pub fn design(&self) -> Result<DesignAnswer, Error> {
        self.verified(Advisor::design_once, |answer| answer.scenario)
    }

    fn design_once(&self) -> Result<DesignAnswer, Error> {
        if self.vary.is_empty() {
            return Err(InputError::new("design.vary", "none", "at least one [[design.vary]] entry").into());
        }
        let mut alternatives: Vec<Alternative> = (0..self.vary.len())
            .map(|i| self.alternative(i))
            .collect::<Result<_, _>>()?;
        alternatives.sort_by(|a, b| {
            (a.status != Status::Optimal)
                .cmp(&(b.status != Status::Optimal))
                .then(a.cost.total_cmp(&b.cost))
        });
        let start: Vec<f64> = self
            .vary
            .iter()
            .map(|v| v.coordinate(v.initial.clamp(v.min, v.max)))
            .collect();
        let best_alternative = alternatives.iter().find(|a| a.status == Status::Optimal);
        // The start with the best one-parameter change made.
        let with_best = |alternative: &Alternative| -> Vec<f64> {
            let mut y = start.clone();
            let i = self
                .vary
                .iter()
                .position(|v| v.field.path() == alternative.param)
                .expect("a variable's alternative");
            y[i] = self.vary[i].coordinate(alternative.new);
            y
        };
        let mut candidates = vec![self.sqp(start.clone())?];
        if let Some(best) = best_alternative {
            candidates.push(self.sqp(with_best(best))?);
        }
        let mut chosen: Option<(Vec<f64>, f64, u32, bool)> = None;
        let mut iterations = 0;
        for end in candidates {
            iterations += end.iterations;
            let y = self.polish(end.y)?;
            if !self.meets(self.slack(&y)?) {
                continue;
            }
            let cost = self.cost_of(&y);
            if chosen.as_ref().is_none_or(|c| cost < c.1) {
                chosen = Some((y, cost, end.iterations, end.converged));
            }
        }
        // Never costlier than the best one-parameter change.
        if let Some(best) = best_alternative {
            if chosen.as_ref().is_none_or(|c| best.cost <= c.1) {
                chosen = Some((with_best(best), best.cost, 0, true));
            }
        }
        let (y, status) = match chosen {
            Some((y, _, _, converged)) => (
                y,
                if converged {
                    Status::Optimal
                } else {
                    Status::MaxIterations
                },
            ),
            None => (self.most_margin(&start)?, Status::Infeasible),
        };
        let scenario = self.scenario_of(&y);
        let worst = self.worst(&scenario)?;
        let (design, duration) = scenario.validate()?;
        let metrics = scenario.metrics()?;
        let duration = duration.unwrap_or(0.0);
        let parameters = FIELDS
            .iter()
            .filter(|(f, _, _)| *f != Field::Duration)
            .map(|(f, path, _)| (*path, f.value_in(&design, duration)))
            .collect();
        let changes = self
            .vary
            .iter()
            .zip(&y)
            .map(|(v, &yi)| {
                let new = v.value(yi);
                Change {
                    param: v.field.path(),
                    old: v.initial,
                    new,
                    relative_change: new / v.initial - 1.0,
                    cost: v.cost_of(new),
                }
            })
            .collect();
        Ok(DesignAnswer {
            status,
            criterion: self.criterion,
            checked: Checked { points: 0, rounds: 0 },
            scenario,
            parameters,
            changes,
            cost: self.cost_of(&y),
            margin: worst.margin,
            worst_point: worst,
            alternatives,
            metrics,
            iterations,
        })
    }

    /// The largest worst-case margin within the bounds: the corners of the
    /// bounds box (at most 2^10 of them) and the start.
    fn most_margin(&self, start: &[f64]) -> Result<Vec<f64>, Error> {
        let (lo, hi) = self.bounds();
        let mut best = (self.slack(start)?, start.to_vec());
        let n = self.vary.len().min(10);
        for mask in 0u32..(1 << n) {
            let y: Vec<f64> = (0..self.vary.len())
                .map(|i| {
                    if i < n && mask & (1 << i) != 0 {
                        hi[i]
                    } else if i < n {
                        lo[i]
                    } else {
                        start[i]
                    }
                })
                .collect();
            let g = self.slack(&y)?;
            if g > best.0 {
                best = (g, y);
            }
        }
        Ok(best.1)
    }
}
