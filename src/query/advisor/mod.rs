//! The design advisor: the least damping that removes
//! stick-slip, and the cheapest change of parameters within bounds, both
//! with a required velocity margin over an operating envelope.
//!
//! **min-damping** ([`min_damping`]) finds the least damping whose
//! worst-case margin over the envelope reaches `M_target`, by bisection on
//! that requirement (robust where a steep Stribeck curve makes the margin
//! jump).
//!
//! **design** ([`design`]) minimises `Σ cost_i · |y_i − y_i⁰|` with `y = ln p` (default) or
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

//!
//! **Sticking time** ([`sticking`]): `design.max_sticking_time` replaces the
//! margin requirement by "no stick-slip, or a steady stick of at most the
//! limit" at every point of the envelope (the objective
//! [`Objective::StickingTime`]); `design.objective = "sticking_time"` minimises
//! the worst-case sticking time itself, and an infeasible `design` reports the
//! least-bad design beside its answer. Both need the stiction model, whose
//! exact engine gives the sticking time in closed form.
//!
//! Every `optimal` answer is checked over the envelope before it is returned
//! (`Advisor::verified` here; the grid check is `Envelope::verify`): a point
//! that misses the requirement joins the search, and an answer still failing
//! after [`CHECK_ROUNDS`] rounds is `unverified`.

use serde::Serialize;

use crate::error::{Error, InputError, Place};
use crate::problem::fields::Field;
use crate::problem::scenario::Scenario;
use crate::problem::spec::{AdvisorSpec, CostModel, Criterion, ProblemSpec};
use crate::query::envelope::{Envelope, Objective, WorstPoint};

/// A result's status: outcomes, not errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AdviceStatus {
    /// The margin is reached; for `design`, at a KKT point of least cost.
    Optimal,
    /// No change within the bounds reaches the margin.
    Infeasible,
    /// The iteration limit stopped the search.
    MaxIterations,
    /// The search ended, but an independent check over the envelope found a
    /// point that misses the requirement (reported as the worst point).
    Unverified,
    /// The design within the bounds (and the budget) with the least worst-case
    /// sticking time, re-simulated: it still misses the requirement.
    LeastBad,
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
        // The start and the bounds themselves, exactly (exp(ln p) need not give p back).
        for exact in [self.initial, self.min, self.max] {
            if y == self.coordinate(exact) {
                return exact;
            }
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
    /// `design.max_sticking_time` (s): the requirement is a tolerable stick.
    pub(crate) max_sticking_time: Option<f64>,
    /// What `design` minimises.
    pub(crate) goal: DesignObjective,
    /// `design.budget`: the largest cost allowed.
    pub(crate) budget: Option<f64>,
}

/// What `design` minimises (`design.objective`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignObjective {
    /// The cost of the change, subject to the requirement (the default).
    Cost,
    /// The worst-case steady sticking time over the envelope.
    StickingTime,
}

impl DesignObjective {
    /// Its name in problem files and output.
    pub fn name(self) -> &'static str {
        match self {
            DesignObjective::Cost => "cost",
            DesignObjective::StickingTime => "sticking_time",
        }
    }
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

    /// `design.max_sticking_time` (s), when the requirement is a tolerable stick.
    pub fn max_sticking_time(&self) -> Option<f64> {
        self.max_sticking_time
    }

    /// What `design` minimises.
    pub fn goal(&self) -> DesignObjective {
        self.goal
    }

    /// `design.budget`: the largest cost allowed, if any.
    pub fn budget(&self) -> Option<f64> {
        self.budget
    }

    /// Whether a change of cost `cost` is within the budget.
    pub fn affordable(&self, cost: f64) -> bool {
        self.budget.is_none_or(|b| cost <= b)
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
    Ok(RequiredMargin::of(spec, None)?.value)
}

/// The required margin and where it came from: the file's `design.margin`, or
/// an option a front end takes in its place (`--margin`, Python's `margin=`),
/// so that an error about it names the one the user wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct RequiredMargin {
    /// The margin, checked to be in [0, 1].
    pub value: f64,
    place: Place,
    name: String,
}

impl RequiredMargin {
    /// The margin of `spec`, or `option` = (value, the option's name) in its place.
    pub fn of(spec: &ProblemSpec, option: Option<(f64, &str)>) -> Result<RequiredMargin, InputError> {
        let (value, place, name) = match option {
            Some((value, name)) => (value, Place::Option, name.to_string()),
            None => (
                spec.design.as_ref().and_then(|d| d.margin).unwrap_or(0.0),
                Place::Problem,
                "design.margin".to_string(),
            ),
        };
        let margin = RequiredMargin { value, place, name };
        if !(value.is_finite() && (0.0..=1.0).contains(&value)) {
            return Err(margin.error("a number from 0 to 1 (the velocity margin v_min/u)"));
        }
        Ok(margin)
    }

    /// The error for this margin, with what is `allowed`. An option's value is
    /// shown in the shortest form that reads back as it (`-1e-9`, `2.0`).
    fn error(&self, allowed: &str) -> InputError {
        match self.place {
            Place::Problem => InputError::new(&self.name, self.value, allowed),
            place => InputError {
                place,
                field: self.name.clone(),
                value: format!("{:?}", self.value),
                allowed: allowed.into(),
            },
        }
    }
}

/// `design.max_sticking_time`, `design.objective` and `design.budget`, checked:
/// the sticking time needs the stiction model, and a limit on it replaces the
/// margin requirement (`target`, which must then be 0).
fn sticking_settings(
    section: &AdvisorSpec,
    target: &RequiredMargin,
    design: &crate::model::design::Design,
) -> Result<(Option<f64>, DesignObjective, Option<f64>), InputError> {
    let stiction_only = if design.drive().is_ideal() {
        "absent unless friction.model = \"stiction\" (whose exact engine gives the sticking time)"
    } else {
        "absent with a motor drive: the sticking time is exact for the stiction model on the ideal drive only"
    };
    let exact = design.is_ideal_stiction();
    let limit = section.max_sticking_time;
    if let Some(l) = limit {
        if !(l.is_finite() && l >= 0.0) {
            return Err(InputError::new(
                "design.max_sticking_time",
                l,
                "a finite number ≥ 0 (s)",
            ));
        }
        if !exact {
            return Err(InputError::new("design.max_sticking_time", l, stiction_only));
        }
        if target.value != 0.0 {
            return Err(
                target.error("0 or absent with design.max_sticking_time (the limit on the stick is the requirement)")
            );
        }
    }
    let goal = match section.objective.as_deref() {
        None | Some("cost") => DesignObjective::Cost,
        Some("sticking_time") => DesignObjective::StickingTime,
        Some(other) => {
            return Err(InputError::new(
                "design.objective",
                format!("\"{other}\""),
                "\"cost\" or \"sticking_time\"",
            ))
        }
    };
    if goal == DesignObjective::StickingTime && !exact {
        return Err(InputError::new("design.objective", "\"sticking_time\"", stiction_only));
    }
    if let Some(b) = section.budget {
        if !(b.is_finite() && b >= 0.0) {
            return Err(InputError::new(
                "design.budget",
                b,
                "a finite number ≥ 0 (the largest cost allowed)",
            ));
        }
    }
    Ok((limit, goal, section.budget))
}

impl Advisor {
    /// The query of a problem: its design, envelope and `[design]` section.
    pub fn from_spec(spec: &ProblemSpec) -> Result<Advisor, InputError> {
        Advisor::with_margin(spec, None)
    }

    /// The query of a problem with `margin` = (value, the option's name) given
    /// beside it in place of `design.margin`.
    pub fn with_margin(spec: &ProblemSpec, margin: Option<(f64, &str)>) -> Result<Advisor, InputError> {
        let base = spec.scenario();
        let (design, duration) = base.validate()?;
        let envelope = match &spec.envelope {
            Some(table) => Envelope::parse(table)?,
            None => Envelope::default(),
        };
        envelope.validate(&base)?;
        let section = spec.design.clone().unwrap_or_default();
        let required = RequiredMargin::of(spec, margin)?;
        let target = required.value;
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
        let (max_sticking_time, goal, budget) = sticking_settings(&section, &required, &design)?;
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
        // Every cost the search can meet is finite: the largest change of each
        // parameter (to a bound), summed over all of them, does not overflow.
        let count = vary.len() as f64;
        for (i, v) in vary.iter().enumerate() {
            let per_weight = v.cost_of(v.min).max(v.cost_of(v.max)) / v.cost;
            let most = f64::MAX / count / per_weight.max(1.0);
            if v.cost > most || most.is_nan() {
                return Err(InputError::new(
                    format!("design.vary[{}].cost", i + 1),
                    v.cost,
                    format!(
                        "a weight of at most {} (so that every change within the bounds has a finite cost)",
                        crate::numerics::format::format_significant(most, 3)
                    ),
                ));
            }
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
            max_sticking_time,
            goal,
            budget,
        })
    }

    /// What the worst-point search minimises.
    pub fn objective(&self) -> Objective {
        if let Some(limit) = self.max_sticking_time {
            return Objective::StickingTime { limit };
        }
        match self.criterion {
            Criterion::NoSticking => Objective::Margin,
            Criterion::SteadySliding => Objective::SteadySliding { target: self.target },
        }
    }

    /// The worst point over the envelope (and any probes) of `scenario`.
    fn worst(&self, scenario: &Scenario) -> Result<WorstPoint, Error> {
        // Every round of every search asks for a worst point: where a cancelled caller stops it.
        crate::numerics::cancel::check()?;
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
            crate::numerics::cancel::check()?;
            let mut answer = query(&advisor)?;
            if !matches!(answer.status(), AdviceStatus::Optimal | AdviceStatus::MaxIterations) {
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
        if self.max_sticking_time.is_some() {
            // `limit − t_stick ≥ 0`: a stick of exactly the limit is tolerable.
            return worst.value >= 0.0;
        }
        let slack = worst.value - self.target;
        slack > 0.0 || (slack == 0.0 && (self.target > 0.0 || !worst.sticks_at_zero))
    }

    /// Whether a margin slack `g = M − M_target` meets the requirement: `M ≥ M_target`,
    /// strictly for the default target 0 (at `M = 0` the block touches `v = 0` and sticks).
    /// The search asks for `search_slack` more (raised by the checked search rounds).
    /// With `max_sticking_time` the slack is `limit − t_stick`, met at 0.
    pub fn meets(&self, slack: f64) -> bool {
        let slack = slack - self.search_slack;
        if self.max_sticking_time.is_some() {
            return slack >= 0.0;
        }
        slack > 0.0 || (slack == 0.0 && self.target > 0.0)
    }
}

/// What [`Advisor::verified`] needs of an answer: its status, and where to
/// record how it was checked.
trait Checkable {
    fn status(&self) -> AdviceStatus;
    /// Record the check; one that failed makes the answer `unverified`, with
    /// the point where it failed as its worst point.
    fn record(&mut self, checked: Checked, failed: Option<WorstPoint>);
}

macro_rules! checkable {
    ($answer:ty) => {
        impl Checkable for $answer {
            fn status(&self) -> AdviceStatus {
                self.status
            }
            fn record(&mut self, checked: Checked, failed: Option<WorstPoint>) {
                self.checked = checked;
                if let Some(worst) = failed {
                    self.status = AdviceStatus::Unverified;
                    self.margin = worst.margin;
                    self.worst_point = worst;
                }
            }
        }
    };
}

/// Search rounds before an answer that still fails its check is `unverified`.
pub const CHECK_ROUNDS: u32 = 6;

// After the macro, so that both answers' modules can use it.
pub mod design;
pub mod min_damping;
pub mod sticking;
