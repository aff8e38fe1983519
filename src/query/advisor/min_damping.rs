//! min-damping: the least damping with the required margin over the envelope.

use serde::Serialize;

use crate::error::{Error, InputError};
use crate::numerics::roots::least_meeting;
use crate::problem::fields::Field;
use crate::problem::scenario::Scenario;
use crate::problem::spec::Criterion;
use crate::query::envelope::{Verification, WorstPoint};

use crate::query::advisor::sticking::Sticking;
use crate::query::advisor::{AdviceStatus, Advisor, Checkable, Checked, CHECK_ROUNDS};

checkable!(MinDamping);

/// The answer of min-damping.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinDamping {
    /// Whether the least damping was found and passed its check.
    pub status: AdviceStatus,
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
    /// The bound searched up to, `design.max_damping_ratio` (–).
    pub max_damping_ratio: f64,
    /// For an infeasible answer: the least damping ratio that would meet the
    /// requirement with the bound raised, found by the same search up to
    /// [`HINT_DAMPING_RATIO`] (not checked over the envelope); `None` when no
    /// ratio up to it does, or it was not searched.
    pub would_meet_at: Option<f64>,
    /// Whether [`would_meet_at`](Self::would_meet_at) was searched: for an
    /// infeasible answer of the stiction model, whose exact engine makes the
    /// search cheap; the numerical engine's would cost a query of its own.
    pub would_meet_searched: bool,
    /// The sticking time over the envelope with this damping, re-simulated,
    /// and the floor `ΔF/(k u)` at its worst point (stiction model only).
    pub sticking: Option<Sticking>,
}

/// How far past its bound an infeasible min-damping looks for a damping
/// ratio that would meet the requirement (the numerical engine's limit of ζ).
pub const HINT_DAMPING_RATIO: f64 = 1e4;

impl Advisor {
    /// The least damping with the required margin over the envelope. The
    /// damping varies in the form the problem gives it (ratio or coefficient).
    /// An `optimal` answer has passed [`Envelope::verify`](crate::query::envelope::Envelope::verify).
    ///
    /// With `design.max_sticking_time` the requirement is a tolerable stick
    /// (see [`crate::query::advisor::sticking`]): the answer is the root of
    /// `t(ζ) = L` at the worst point, or the no-stick boundary when `L` is
    /// below the floor `ΔF/(k u)` there.
    pub fn min_damping(&self) -> Result<MinDamping, Error> {
        let mut answer = self.min_damping_checked()?;
        answer.sticking = self.sticking_of(&self.with_damping(answer.searched_value()))?;
        if answer.status == AdviceStatus::Optimal
            && answer
                .sticking
                .as_ref()
                .is_some_and(|s| s.branch == crate::query::advisor::sticking::Branch::TooLong)
        {
            // The re-simulation found a stick the check did not: nothing to trust.
            answer.status = AdviceStatus::Unverified;
        }
        Ok(answer)
    }

    fn min_damping_checked(&self) -> Result<MinDamping, Error> {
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
        if answer.status == AdviceStatus::Unverified {
            return self.min_damping_by_checks(answer);
        }
        let mut answer = answer;
        if answer.status == AdviceStatus::Infeasible && self.base.design.is_ideal_stiction() {
            let (per_ratio, _) = self.damping_scales()?;
            answer.would_meet_at = self.would_meet_at(self.max_damping_ratio * per_ratio, per_ratio);
            answer.would_meet_searched = true;
        }
        Ok(answer)
    }

    /// The damping field min-damping varies: the form the problem gives.
    pub(crate) fn damping_field(&self) -> Field {
        if self.base.design.system.damping.is_some() {
            Field::Damping
        } else {
            Field::DampingRatio
        }
    }

    /// The damping ratio per unit of the searched field, and the coefficient per ratio.
    pub(crate) fn damping_scales(&self) -> Result<(f64, f64), Error> {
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
    fn damping_answer(&self, status: AdviceStatus, v: f64, worst: WorstPoint) -> Result<MinDamping, Error> {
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
            max_damping_ratio: self.max_damping_ratio,
            would_meet_at: None,
            would_meet_searched: false,
            sticking: None,
        })
    }

    /// `self.base` with the searched damping field at `v`.
    pub(crate) fn with_damping(&self, v: f64) -> Scenario {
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
            return self.damping_answer(AdviceStatus::Optimal, 0.0, at_zero);
        }
        let at_hi = at(hi)?;
        if !self.meets(at_hi.value - self.target) {
            return self.damping_answer(AdviceStatus::Infeasible, hi, at_hi);
        }
        let v = least_meeting::<Error>(|v| Ok(self.meets(at(v)?.value - self.target)), 0.0, hi)?;
        self.damping_answer(AdviceStatus::Optimal, v, at(v)?)
    }

    /// The least damping ratio above the bound `hi` (in the searched field's
    /// unit) that meets the requirement, up to [`HINT_DAMPING_RATIO`]; `None`
    /// where none does or a damping that high cannot be evaluated.
    fn would_meet_at(&self, hi: f64, per_ratio: f64) -> Option<f64> {
        let limit = HINT_DAMPING_RATIO * per_ratio;
        if limit <= hi {
            return None;
        }
        let meets =
            |v: f64| -> Result<bool, Error> { Ok(self.meets(self.worst(&self.with_damping(v))?.value - self.target)) };
        if !meets(limit).ok()? {
            return None;
        }
        least_meeting(meets, hi, limit).ok().map(|v| v / per_ratio)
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
            (AdviceStatus::Infeasible, hi, at_hi.worst)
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
            (AdviceStatus::Optimal, v, last.worst)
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
