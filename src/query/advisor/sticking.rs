//! The sticking time as a requirement and as an objective (stiction model).
//!
//! **The physics.** After the first break-away every cycle of the stiction
//! model is the same, and its stick lasts `t = (F_s − F_e)/(k u)` with `F_e ≤
//! F_c` the applied force at the stick. In the reduced variables of
//! [`crate::query::envelope`] `t = f(β, ζ)/ω`: as ζ rises `t` falls from
//! `2ΔF/(k u)` (ζ = 0) towards `ΔF/(k u)` (the stick that starts at `F_e =
//! F_c`, reached as the velocity minimum only touches 0), the excess shrinking
//! like `√(ζ* − ζ)`, and at the least damping without stick-slip `ζ*` it
//! jumps to 0. Damping alone can never make a stick shorter than the floor
//! `ΔF/(k u)` ([`sticking_floor`]); only the drive velocity, the stiffness and
//! the friction drop move it.
//!
//! **A limit `L` (`design.max_sticking_time`).** A point meets it when it has
//! no stick-slip or its stick lasts at most `L` ([`Objective::StickingTime`]).
//! At each point this holds for every ζ above one value, so min-damping keeps
//! its bisection on the requirement over the whole envelope
//! (`numerics::roots::least_meeting`): it brackets
//! both branches and the jump between them without assuming where the root
//! is, and ends on the root of `t(ζ) = L` when `L` is above the floor or on
//! the no-stick boundary `ζ*` when it is below (no damping makes the stick
//! that short). `design` with a limit runs the SQP on the constraint
//! `L − max t ≥ 0`, which is smooth wherever the envelope still sticks (its
//! one-parameter changes are found by a scan and bisection, which the jump
//! does not mislead); every design free of stick-slip meets the limit, so its
//! optimum is never costlier than removal's, and the cost-optimal removal (the
//! margin constraint) is run only where that search finds no checked optimum
//! (a limit below the floor, where the constraint jumps at the boundary), the
//! cheaper found answer taken.
//!
//! **The objective (`design.objective = "sticking_time"`).** Two branches, as
//! the sticking time is discontinuous at the stick-slip boundary: (a) removal,
//! the cost-optimal design with the margin constraint; if it is within the
//! budget its worst-case sticking time is 0 and it is the answer (a limit, if
//! also given, only says whether the answer meets it). (b) Else the
//! worst-case sticking time is minimised inside the stick-slip region, where it
//! is smooth, by [`Advisor::least_sticking`]: a coarse grid over the bounds box
//! in the search coordinates (the points within the budget), then a compass
//! search from the best grid point that halves its steps and never leaves the
//! box or the budget. The same search gives the least-bad design of an
//! `infeasible` answer.
//!
//! Every sticking time reported is re-simulated over the envelope
//! ([`Advisor::sticking_of`], by [`Envelope::verify`](crate::query::envelope::Envelope::verify)).

use serde::Serialize;

use crate::error::Error;
use crate::problem::scenario::Scenario;
use crate::query::envelope::{sticking_floor, Objective, WorstPoint};

use crate::query::advisor::Advisor;

/// Which branch of the requirement the worst point of an answer is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Branch {
    /// No stick-slip anywhere over the envelope.
    NoStickSlip,
    /// Stick-slip, with every stick at most `design.max_sticking_time`.
    Tolerable,
    /// Stick-slip with a stick longer than `design.max_sticking_time`.
    TooLong,
    /// Stick-slip, and no limit was asked for.
    StickSlip,
}

impl Branch {
    /// Its name in output.
    pub fn name(self) -> &'static str {
        match self {
            Branch::NoStickSlip => "no_stick_slip",
            Branch::Tolerable => "tolerable",
            Branch::TooLong => "too_long",
            Branch::StickSlip => "stick_slip",
        }
    }
}

/// The sticking time of an answer over the envelope, re-simulated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sticking {
    /// `design.max_sticking_time` (s), if asked for.
    pub limit: Option<f64>,
    /// The longest steady sticking time over the envelope (s), 0 without stick-slip.
    pub sticking_time: f64,
    /// Which branch the worst point is on.
    pub branch: Branch,
    /// `ΔF/(k u)` at the worst point (s): no damping makes a stick there shorter.
    pub floor: f64,
    /// The limit is below the floor: damping alone cannot meet it by a
    /// tolerable stick, only by removing stick-slip.
    pub below_floor: bool,
    /// Where the stick is longest; where the margin is lowest (the point that
    /// sticks first as the design worsens) when nothing sticks.
    pub worst_point: WorstPoint,
    /// Points of the envelope re-simulated.
    pub samples: usize,
}

/// Designs of the coarse grid of [`Advisor::least_sticking`] (at most; at least 3 per parameter).
pub const COARSE_DESIGNS: usize = 1000;
/// Rounds of the compass search of [`Advisor::least_sticking`].
pub const COMPASS_ROUNDS: usize = 400;
/// A change of the least-sticking design that shortens the worst stick by less than
/// this (relative) is left out: six digits, as the tables print it.
pub const NEEDLESS_CHANGE: f64 = 1e-6;

/// `scenario` with the envelope parameters of `worst` set.
pub(crate) fn at_point(scenario: &Scenario, worst: &WorstPoint) -> Scenario {
    let mut point = *scenario;
    for &(field, v) in &worst.values {
        field.set(&mut point, v);
    }
    point
}

impl Advisor {
    /// Whether the design is the stiction model on the ideal drive (the sticking time is exact).
    pub(crate) fn stiction(&self) -> bool {
        self.base.design.is_ideal_stiction()
    }

    /// The sticking time of `scenario` over the envelope, re-simulated on the
    /// dense grid of [`Envelope::verify`](crate::query::envelope::Envelope::verify);
    /// `None` for a model other than stiction.
    pub fn sticking_of(&self, scenario: &Scenario) -> Result<Option<Sticking>, Error> {
        if !self.stiction() {
            return Ok(None);
        }
        let check = self.envelope.verify(scenario, Objective::StickingTime { limit: 0.0 })?;
        let mut samples = check.samples;
        let sticking_time = (-check.worst.value).max(0.0);
        let worst_point = if sticking_time > 0.0 {
            check.worst
        } else {
            samples += 1;
            self.envelope.worst_point_of(scenario, Objective::Margin)?
        };
        let (design, _) = at_point(scenario, &worst_point).validate()?;
        let floor = sticking_floor(&design);
        let branch = match self.max_sticking_time {
            _ if sticking_time == 0.0 => Branch::NoStickSlip,
            Some(l) if sticking_time <= l => Branch::Tolerable,
            Some(_) => Branch::TooLong,
            None => Branch::StickSlip,
        };
        Ok(Some(Sticking {
            limit: self.max_sticking_time,
            sticking_time,
            branch,
            floor,
            below_floor: self.max_sticking_time.is_some_and(|l| l < floor),
            worst_point,
            samples,
        }))
    }

    /// The worst-case sticking time over the envelope at search coordinates `y`
    /// (the worst-point search, [`Envelope::worst_point_of`](crate::query::envelope::Envelope::worst_point_of)).
    pub(crate) fn worst_sticking_time(&self, y: &[f64]) -> Result<f64, Error> {
        let worst = self
            .envelope
            .worst_point_of(&self.scenario_of(y), Objective::StickingTime { limit: 0.0 })?;
        Ok((-worst.value).max(0.0))
    }

    /// `y` with every coordinate but `i` moved back towards its start by one
    /// common factor so that the cost is the budget (cost is linear in that
    /// factor): `None` where coordinate `i` alone costs more than the budget.
    fn within_budget_along(&self, y: &[f64], i: usize) -> Option<Vec<f64>> {
        let budget = self.budget?;
        let start: Vec<f64> = self.vary.iter().map(|v| v.coordinate(v.initial)).collect();
        let part = |j: usize| self.vary[j].weight() * (y[j] - start[j]).abs();
        let own = part(i);
        let rest: f64 = (0..y.len()).filter(|&j| j != i).map(part).sum();
        if own > budget || rest <= 0.0 {
            return None;
        }
        let factor = ((budget - own) / rest).clamp(0.0, 1.0) * (1.0 - 1e-12);
        let (lo, hi) = self.bounds();
        Some(
            (0..y.len())
                .map(|j| {
                    if j == i {
                        y[j]
                    } else {
                        (start[j] + factor * (y[j] - start[j])).clamp(lo[j], hi[j])
                    }
                })
                .collect(),
        )
    }

    /// `y` with its changes from `start` scaled up by one common factor until they
    /// cost the budget (each held to its bounds); `y` itself without a budget.
    fn spend_budget(&self, y: Vec<f64>, start: &[f64]) -> Vec<f64> {
        let Some(budget) = self.budget else { return y };
        let spent = self.cost_of(&y);
        if !(spent > 0.0 && spent < budget) {
            return y;
        }
        let factor = budget / spent * (1.0 - 1e-12);
        let (lo, hi) = self.bounds();
        (0..y.len())
            .map(|j| (start[j] + factor * (y[j] - start[j])).clamp(lo[j], hi[j]))
            .collect()
    }

    /// The design within the bounds and the budget with the least worst-case
    /// sticking time, in search coordinates, with that time (by the
    /// worst-point search): a grid of at most [`COARSE_DESIGNS`] designs over
    /// the bounds box (and the start), then a compass search from the best of
    /// them (a step that would pass the budget moves along it instead, the
    /// other parameters drawn back towards their start), and each parameter
    /// that can return to its start, its cost spent on the others, without a
    /// longer stick (by more than a relative [`NEEDLESS_CHANGE`]) does. Ties go to
    /// the cheaper design. `None` when no point of the grid
    /// nor the start is within the budget.
    pub fn least_sticking(&self) -> Result<Option<(Vec<f64>, f64)>, Error> {
        use rayon::prelude::*;
        let n = self.vary.len();
        if n == 0 {
            return Ok(None);
        }
        let (lo, hi) = self.bounds();
        let per = ((COARSE_DESIGNS as f64).powf(1.0 / n as f64).floor() as usize).max(3);
        let axes: Vec<Vec<f64>> = (0..n)
            .map(|i| crate::numerics::spacing::linspace(lo[i], hi[i], per).collect())
            .collect();
        let mut grid = crate::numerics::spacing::cartesian_product(&axes);
        let start = self.search_start();
        grid.push(start.clone());
        let better = |a: &(f64, f64), b: &(f64, f64)| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
        let evaluated: Vec<(Vec<f64>, f64, f64)> = grid
            .into_par_iter()
            .filter(|y| self.affordable(self.cost_of(y)))
            .map(crate::numerics::cancel::carried(|y: Vec<f64>| {
                let w = self.worst_sticking_time(&y)?;
                let c = self.cost_of(&y);
                Ok((y, w, c))
            }))
            .collect::<Result<_, Error>>()?;
        let Some((mut y, mut w, mut c)) =
            evaluated
                .into_iter()
                .reduce(|a, b| if better(&(b.1, b.2), &(a.1, a.2)) { b } else { a })
        else {
            return Ok(None);
        };
        let mut step: Vec<f64> = (0..n).map(|i| (hi[i] - lo[i]) / (per - 1) as f64).collect();
        for _ in 0..COMPASS_ROUNDS {
            crate::numerics::cancel::check()?;
            let mut moved = false;
            for i in 0..n {
                for sign in [-1.0, 1.0] {
                    let mut trial = y.clone();
                    trial[i] = (y[i] + sign * step[i]).clamp(lo[i], hi[i]);
                    if trial[i] == y[i] {
                        continue;
                    }
                    let mut ct = self.cost_of(&trial);
                    if !self.affordable(ct) {
                        // Along the budget: the other parameters move back towards
                        // their start until the cost is the budget again.
                        match self.within_budget_along(&trial, i) {
                            Some(t) => trial = t,
                            None => continue,
                        }
                        ct = self.cost_of(&trial);
                        if !self.affordable(ct) {
                            continue;
                        }
                    }
                    let wt = self.worst_sticking_time(&trial)?;
                    if better(&(wt, ct), &(w, c)) {
                        (y, w, c) = (trial, wt, ct);
                        moved = true;
                    }
                }
            }
            if !moved {
                for s in step.iter_mut() {
                    *s *= 0.5;
                }
                if (0..n).all(|i| step[i] <= 1e-10 * (hi[i] - lo[i]).abs().max(1e-300)) {
                    break;
                }
            }
        }
        // A change that shortens the worst stick by less than a relative
        // [`NEEDLESS_CHANGE`] is not worth its cost: it goes back to its start and what
        // it cost is spent on the other changes (the compass stops at a kink of the
        // budget's boundary with a trace of every parameter changed). Smallest share first.
        let share = |y: &[f64], i: usize| self.vary[i].weight() * (y[i] - start[i]).abs();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| share(&y, a).total_cmp(&share(&y, b)));
        for i in order {
            if y[i] == start[i] {
                continue;
            }
            let mut trial = y.clone();
            trial[i] = start[i];
            let trial = self.spend_budget(trial, &start);
            let wt = self.worst_sticking_time(&trial)?;
            if wt <= w * (1.0 + NEEDLESS_CHANGE) {
                (y, w) = (trial, wt);
            }
        }
        Ok(Some((y, w)))
    }
}
