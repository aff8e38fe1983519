//! design: the cheapest change of the varied parameters, by sequential
//! linear-quadratic programming on clarabel, and every one-parameter change.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use serde::Serialize;

use crate::engine::metrics::Metrics;
use crate::error::{Error, InputError};
use crate::numerics::roots::{least_meeting, scan_for_roots, Scan};
use crate::problem::fields::{Field, FIELDS};
use crate::problem::scenario::Scenario;
use crate::problem::spec::Criterion;
use crate::query::envelope::WorstPoint;
use crate::query::margin::central_differences;

use crate::query::advisor::sticking::{Branch, Sticking};
use crate::query::advisor::{AdviceStatus, Advisor, Checkable, Checked, DesignObjective};

checkable!(DesignAnswer);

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
    pub status: AdviceStatus,
    /// The value that reaches the margin (or the bound with the best margin when infeasible).
    pub new: f64,
    /// The cost of the change (as [`Variable::cost_of`](crate::query::advisor::Variable::cost_of)).
    pub cost: f64,
    /// Worst-case velocity margin over the envelope after the change (–).
    pub margin: f64,
}

/// The answer of `design`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignAnswer {
    /// Whether a change was found and passed its check.
    pub status: AdviceStatus,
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
    /// The worst-case velocity margin the answer was searched to meet (above 0
    /// where it is 0); `None` where the requirement was a sticking time.
    pub required_margin: Option<f64>,
    /// The answer re-simulated at its nominal operating point.
    pub metrics: Metrics,
    /// SQP iterations taken.
    pub iterations: u32,
    /// What the design minimised.
    pub objective: DesignObjective,
    /// `design.budget`, the largest cost allowed, if any.
    pub budget: Option<f64>,
    /// The answer's sticking time over the envelope, re-simulated, and the
    /// floor `ΔF/(k u)` at its worst point (stiction model only).
    pub sticking: Option<Sticking>,
    /// For an `infeasible` answer: the design within the bounds and the
    /// budget with the least worst-case sticking time (stiction model only).
    pub least_bad: Option<Box<DesignAnswer>>,
}

/// Where the SQP ends.
struct SqpEnd {
    y: Vec<f64>,
    iterations: u32,
    converged: bool,
}

impl Advisor {
    pub(crate) fn scenario_of(&self, y: &[f64]) -> Scenario {
        let mut s = self.base;
        for (v, &yi) in self.vary.iter().zip(y) {
            v.field.set(&mut s, v.value(yi));
        }
        s
    }

    /// The search coordinates of the design's current values, held to the bounds.
    pub(crate) fn search_start(&self) -> Vec<f64> {
        self.vary
            .iter()
            .map(|v| v.coordinate(v.initial.clamp(v.min, v.max)))
            .collect()
    }

    pub(crate) fn cost_of(&self, y: &[f64]) -> f64 {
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

    pub(crate) fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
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
            crate::numerics::cancel::check()?;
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
            Some((p, _)) => (AdviceStatus::Optimal, p),
            None => (AdviceStatus::Infeasible, best_infeasible.0),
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
    /// over the envelope. An `optimal` answer has passed [`Envelope::verify`](crate::query::envelope::Envelope::verify).
    ///
    /// With `design.max_sticking_time` the answer is the checked
    /// tolerable-stick search, or, where it finds no optimum, the cheaper of
    /// it and the checked removal (margin constraint); with `design.objective = "sticking_time"` it is the design of
    /// least worst-case sticking time (see [`crate::query::advisor::sticking`]).
    /// An answer costlier than `design.budget` is `infeasible`; an
    /// `infeasible` answer carries the least-bad design.
    pub fn design(&self) -> Result<DesignAnswer, Error> {
        if self.vary.is_empty() {
            return Err(InputError::new("design.vary", "none", "at least one [[design.vary]] entry").into());
        }
        if self.goal == DesignObjective::StickingTime {
            return self.design_for_sticking();
        }
        let mut answer = self.verified(Advisor::design_once, |answer| answer.scenario)?;
        // Every design free of stick-slip meets the limit, so the tolerable
        // search's optimum is never costlier than removal's; removal is the
        // fallback where that search fails (a limit below the floor, where
        // the constraint jumps at the stick-slip boundary).
        if self.max_sticking_time.is_some() && answer.status != AdviceStatus::Optimal {
            let mut removal = self.clone();
            removal.max_sticking_time = None;
            let by_removal = removal.verified(Advisor::design_once, |answer| answer.scenario)?;
            let found = |a: &DesignAnswer| matches!(a.status, AdviceStatus::Optimal | AdviceStatus::MaxIterations);
            if found(&by_removal) && (!found(&answer) || by_removal.cost < answer.cost) {
                answer = by_removal;
            }
        }
        if found_within(&answer, self) {
            answer.sticking = self.sticking_of(&answer.scenario)?;
            if answer.sticking.as_ref().is_some_and(|s| s.branch == Branch::TooLong) {
                // The re-simulation found a stick the check did not: nothing to trust.
                answer.status = AdviceStatus::Unverified;
            }
            return Ok(answer);
        }
        if matches!(answer.status, AdviceStatus::Optimal | AdviceStatus::MaxIterations) {
            // Found, but over the budget.
            answer.status = AdviceStatus::Infeasible;
        }
        answer.sticking = self.sticking_of(&answer.scenario)?;
        if answer.status == AdviceStatus::Infeasible {
            answer.least_bad = self.least_bad()?.map(Box::new);
        }
        Ok(answer)
    }

    /// The least-bad design ([`Advisor::least_sticking`]) as an answer, its
    /// sticking time re-simulated over the envelope: `least_bad` when the
    /// re-simulation finds no longer stick than the search, else `unverified`.
    /// `None` for a model other than stiction or when nothing is within the budget.
    fn least_bad(&self) -> Result<Option<DesignAnswer>, Error> {
        if !self.stiction() {
            return Ok(None);
        }
        let Some((y, searched)) = self.least_sticking()? else {
            return Ok(None);
        };
        let mut answer = self.answer_at(&y, AdviceStatus::LeastBad, Vec::new(), 0)?;
        answer.required_margin = None;
        let sticking = self.sticking_of(&answer.scenario)?.expect("a stiction design");
        answer.checked = Checked {
            points: sticking.samples,
            rounds: 1,
        };
        if sticking.sticking_time > searched * (1.0 + 1e-9) + 1e-15 {
            answer.status = AdviceStatus::Unverified;
        }
        answer.objective = DesignObjective::StickingTime;
        answer.sticking = Some(sticking);
        Ok(Some(answer))
    }

    /// `design.objective = "sticking_time"`: (a) the cost-optimal removal within the
    /// budget — with the file's `design.margin` where it asks for one, else (or where
    /// that is out of the budget's reach) with none, so that a design free of
    /// stick-slip always beats one that still sticks — else (b) the least-bad design.
    fn design_for_sticking(&self) -> Result<DesignAnswer, Error> {
        let targets: &[f64] = if self.target > 0.0 { &[self.target, 0.0] } else { &[0.0] };
        let mut removal = None;
        for &target in targets {
            let mut by_margin = self.clone();
            by_margin.max_sticking_time = None;
            by_margin.target = target;
            let mut answer = by_margin.verified(Advisor::design_once, |answer| answer.scenario)?;
            answer.objective = DesignObjective::StickingTime;
            if found_within(&answer, self) {
                answer.sticking = self.sticking_of(&answer.scenario)?;
                if answer.sticking.as_ref().is_some_and(|s| s.sticking_time > 0.0) {
                    answer.status = AdviceStatus::Unverified;
                }
                return Ok(answer);
            }
            // The removal with the least demand is the one to report beside a least-bad design.
            removal = Some(answer);
        }
        let mut removal = removal.expect("at least one removal target");
        match self.least_bad()? {
            Some(mut answer) => {
                // The objective's answer is the least worst-case sticking time itself.
                if answer.status == AdviceStatus::LeastBad {
                    answer.status = AdviceStatus::Optimal;
                }
                answer.alternatives = removal.alternatives;
                answer.iterations = removal.iterations;
                Ok(answer)
            }
            None => {
                removal.status = AdviceStatus::Infeasible;
                removal.sticking = self.sticking_of(&removal.scenario)?;
                Ok(removal)
            }
        }
    }

    fn design_once(&self) -> Result<DesignAnswer, Error> {
        if self.vary.is_empty() {
            return Err(InputError::new("design.vary", "none", "at least one [[design.vary]] entry").into());
        }
        let mut alternatives: Vec<Alternative> = (0..self.vary.len())
            .map(|i| self.alternative(i))
            .collect::<Result<_, _>>()?;
        alternatives.sort_by(|a, b| {
            (a.status != AdviceStatus::Optimal)
                .cmp(&(b.status != AdviceStatus::Optimal))
                .then(a.cost.total_cmp(&b.cost))
        });
        let start = self.search_start();
        let best_alternative = alternatives.iter().find(|a| a.status == AdviceStatus::Optimal);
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
        if let Some(cheapest) = self.cheapest_on_a_grid()? {
            candidates.push(self.sqp(cheapest)?);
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
                    AdviceStatus::Optimal
                } else {
                    AdviceStatus::MaxIterations
                },
            ),
            None => {
                // Neither start reached the requirement (the margin can be flat far from the
                // boundary, as a stiff speed loop's is in its gains): the corner of most
                // margin, and where it meets, a search that starts there, inside the feasible set.
                let corner = self.most_margin(&start)?;
                if self.meets(self.slack(&corner)?) {
                    let end = self.sqp(corner.clone())?;
                    iterations += end.iterations;
                    let y = self.polish(end.y)?;
                    match (self.meets(self.slack(&y)?), end.converged) {
                        (true, true) => (y, AdviceStatus::Optimal),
                        (true, false) => (y, AdviceStatus::MaxIterations),
                        (false, _) => (corner, AdviceStatus::MaxIterations),
                    }
                } else {
                    (corner, AdviceStatus::Infeasible)
                }
            }
        };
        self.answer_at(&y, status, alternatives, iterations)
    }

    /// The answer at search coordinates `y`, not yet checked.
    fn answer_at(
        &self,
        y: &[f64],
        status: AdviceStatus,
        alternatives: Vec<Alternative>,
        iterations: u32,
    ) -> Result<DesignAnswer, Error> {
        let scenario = self.scenario_of(y);
        let worst = self.worst(&scenario)?;
        let (design, duration) = scenario.validate()?;
        let metrics = scenario.metrics()?;
        let duration = duration.unwrap_or(0.0);
        let parameters = FIELDS
            .iter()
            .filter(|(f, _, _)| *f != Field::Duration)
            .map(|(f, path, _)| (*path, f.value_in(&design, duration)))
            // A motor's fields where the design has no motor (or no torque limit).
            .filter(|(_, value)| !value.is_nan())
            .collect();
        let changes = self
            .vary
            .iter()
            .zip(y)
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
            cost: self.cost_of(y),
            margin: worst.margin,
            worst_point: worst,
            alternatives,
            required_margin: self.max_sticking_time.is_none().then_some(self.target),
            metrics,
            iterations,
            objective: self.goal,
            budget: self.budget,
            sticking: None,
            least_bad: None,
        })
    }

    /// For a model whose margin is not proven to have one valley in the varied
    /// parameters (anything but the ideal drive's stiction model: a drive
    /// train's feed drive has two, damping alone and damping with a softer
    /// integral gain), the cheapest point meeting the requirement on a grid of
    /// [`GRID_NODES`] per variable over the bounds (search coordinates, ends
    /// included), as a further start; `None` for the stiction model, for more
    /// than [`GRID_VARIABLES`] variables, or where no grid point meets.
    fn cheapest_on_a_grid(&self) -> Result<Option<Vec<f64>>, Error> {
        let n = self.vary.len();
        if self.stiction() || n > GRID_VARIABLES {
            return Ok(None);
        }
        let (lo, hi) = self.bounds();
        let mut cheapest: Option<(f64, Vec<f64>)> = None;
        for index in 0..GRID_NODES.pow(n as u32) {
            let y = grid_point(&lo, &hi, GRID_NODES, index, &lo);
            let cost = self.cost_of(&y);
            if cheapest.as_ref().is_some_and(|(c, _)| cost >= *c) {
                continue;
            }
            if self.meets(self.slack(&y)?) {
                cheapest = Some((cost, y));
            }
        }
        Ok(cheapest.map(|(_, y)| y))
    }

    /// The largest worst-case margin within the bounds: the corners of the
    /// bounds box (at most 2^10 of them) and the start.
    fn most_margin(&self, start: &[f64]) -> Result<Vec<f64>, Error> {
        let (lo, hi) = self.bounds();
        let mut best = (self.slack(start)?, start.to_vec());
        let n = self.vary.len().min(10);
        for mask in 0usize..(1 << n) {
            let y = grid_point(&lo[..n], &hi[..n], 2, mask, start);
            let g = self.slack(&y)?;
            if g > best.0 {
                best = (g, y);
            }
        }
        Ok(best.1)
    }
}

/// Point `index` of the grid of `nodes` per variable (ends included) over the
/// box `lo..hi` of the first `lo.len()` variables, the first varying fastest;
/// the rest of the variables as in `fill`.
fn grid_point(lo: &[f64], hi: &[f64], nodes: usize, index: usize, fill: &[f64]) -> Vec<f64> {
    let mut y = fill.to_vec();
    for (i, yi) in y.iter_mut().enumerate().take(lo.len()) {
        let node = index / nodes.pow(i as u32) % nodes;
        *yi = match node {
            0 => lo[i],
            _ if node == nodes - 1 => hi[i],
            _ => lo[i] + (hi[i] - lo[i]) * node as f64 / (nodes - 1) as f64,
        };
    }
    y
}

/// Nodes per variable of [`Advisor::cheapest_on_a_grid`].
const GRID_NODES: usize = 5;

/// Most varied parameters for which [`Advisor::cheapest_on_a_grid`] runs (5⁴ = 625 points).
const GRID_VARIABLES: usize = 4;

/// Whether an answer was found (and checked) within the budget.
fn found_within(answer: &DesignAnswer, advisor: &Advisor) -> bool {
    matches!(answer.status, AdviceStatus::Optimal | AdviceStatus::MaxIterations) && advisor.affordable(answer.cost)
}
