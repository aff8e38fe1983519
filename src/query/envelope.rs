//! Operating envelopes: parameters that vary in service, each
//! over an interval or a list of values. A design is safe only if its
//! velocity margin reaches the target at every point of the envelope.
//!
//! ```toml
//! [envelope]
//! system.drive_velocity = { from = 0.05, to = 0.3 }   # an interval
//! friction.mu = [0.10, 0.15]                          # a list
//! ```
//!
//! The worst point is found exactly where monotonicity is known. For the
//! stiction model the margin depends on `β = (F_s − F_c)/(u√(k m))` and `ζ`
//! only, falls as β rises and rises with ζ; both are separable power laws (or
//! differences) in every parameter, so the direction in which each moves
//! along an axis is the same everywhere. An axis along which β rises while ζ
//! does not fall (or the reverse) has its worst end known. Other axes are
//! searched: corners, then a scan and golden-section refinement per axis.
//!
//! The steady sticking time of the stiction model is `f(β, ζ)/ω` (see
//! [`Objective::StickingTime`]): along an axis that leaves `ω` unchanged it is
//! longest at the same end as the margin is lowest, where β is largest and ζ
//! smallest; an axis that moves `ω` is searched.

use crate::error::{Error, InputError};
use crate::problem::fields::Field;
use crate::problem::scenario::Scenario;
use crate::problem::tables::{dotted_leaves, interval, number, Ends};
use crate::query::margin::{margin, sliding_mode_damping};

/// How one envelope parameter varies.
#[derive(Debug, Clone, PartialEq)]
pub enum Extent {
    /// Every value in `[lo, hi]`.
    Interval(f64, f64),
    /// These values only.
    Values(Vec<f64>),
}

#[derive(Debug, Clone, PartialEq)]
/// One parameter of the envelope and how it varies.
pub struct EnvelopeAxis {
    /// The parameter.
    pub field: Field,
    /// Its interval or its values, in its unit.
    pub extent: Extent,
}

/// The operating envelope; empty for a single operating point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Envelope {
    /// The parameters that vary, in the order written.
    pub(crate) axes: Vec<EnvelopeAxis>,
    /// Points (values in axis order) that every worst-point search also
    /// evaluates: where a verification found an answer short of its target.
    pub(crate) probes: Vec<Vec<f64>>,
}

impl Envelope {
    /// The parameters that vary, in the order written.
    pub fn axes(&self) -> &[EnvelopeAxis] {
        &self.axes
    }

    /// Points (values in axis order) that every worst-point search also
    /// evaluates: where a verification found an answer short of its target.
    pub fn probes(&self) -> &[Vec<f64>] {
        &self.probes
    }
}

/// A parameter in JSON: its path, e.g. `"system.damping_ratio"`.
pub(crate) fn serialize_field<S: serde::Serializer>(field: &Field, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(field.path())
}

/// Parameter values in JSON: an object from each path to its value (in its unit).
pub(crate) fn serialize_field_values<S: serde::Serializer>(values: &[(Field, f64)], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut map = s.serialize_map(Some(values.len()))?;
    for (field, value) in values {
        map.serialize_entry(field.path(), value)?;
    }
    map.end()
}

/// The worst point of an envelope for one design.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WorstPoint {
    /// The envelope parameters at the worst point, in envelope order, each in its unit.
    #[serde(serialize_with = "serialize_field_values")]
    pub values: Vec<(Field, f64)>,
    /// The velocity margin there.
    pub margin: f64,
    /// The damping ratio of the least-damped mode of steady sliding there
    /// (–), for the steady-sliding objective and every friction model but
    /// stiction (whose mode is plain `min(ζ, 1)`): ≤ 0 means that, sticking or
    /// not, an oscillation lasts.
    pub mode_damping: Option<f64>,
    /// The objective's value there (the velocity margin for [`Objective::Margin`]).
    pub value: f64,
    /// Whether a velocity margin of exactly 0 here is stick-slip: the block
    /// touches `v = 0`, and stays there when `F_s > F_c`.
    pub sticks_at_zero: bool,
}

const FORM: &str = "an interval { from, to } or a non-empty list of finite numbers";

impl Envelope {
    /// The envelope of an `[envelope]` table.
    pub fn parse(table: &toml::Table) -> Result<Envelope, InputError> {
        let mut leaves = Vec::new();
        dotted_leaves(table, "", &mut leaves);
        let mut axes: Vec<EnvelopeAxis> = Vec::new();
        for (path, value) in leaves {
            let name = format!("envelope.{path}");
            let field = Field::design_path(&path, "envelope")?;
            let extent = match value {
                toml::Value::Array(items) if !items.is_empty() => {
                    Extent::Values(items.iter().map(|v| number(v, &name, FORM)).collect::<Result<_, _>>()?)
                }
                toml::Value::Table(range) => {
                    let (lo, hi) = interval(range, &name, FORM, Ends::MayMeet)?;
                    Extent::Interval(lo, hi)
                }
                other => return Err(InputError::new(name, other, FORM)),
            };
            if axes.iter().any(|a| a.field == field) {
                return Err(InputError::new(name, "given twice", "each parameter once"));
            }
            axes.push(EnvelopeAxis { field, extent });
        }
        let fields: Vec<Field> = axes.iter().map(|a| a.field).collect();
        crate::problem::fields::refuse_both_of_a_pair(&fields, "envelope")?;
        Ok(Envelope {
            axes,
            probes: Vec::new(),
        })
    }

    /// Whether `field` varies over the envelope.
    pub fn contains(&self, field: Field) -> bool {
        self.axes.iter().any(|a| a.field == field)
    }

    /// Check that every corner and listed value of the envelope is a valid design.
    pub fn validate(&self, scenario: &Scenario) -> Result<(), InputError> {
        for corner in self.grid(2) {
            if let Err(e) = self.point(scenario, &corner).validate() {
                return Err(InputError {
                    field: format!("envelope corner: {}", e.field),
                    ..e
                });
            }
        }
        Ok(())
    }

    /// The lowest velocity margin of `scenario` over the envelope and where it is.
    pub fn worst_point(&self, scenario: &Scenario) -> Result<WorstPoint, Error> {
        self.worst_point_of(scenario, Objective::Margin)
    }

    /// The lowest `objective` of `scenario` over the envelope and where it is.
    ///
    /// For the stiction model the worst end of an interval axis is known
    /// wherever `β` and `ζ` move against each other along it (see the module
    /// docs), and such an axis is pinned there. For any other model nothing of
    /// the kind is proven, so every axis is searched: a grid of
    /// [`SEARCH_POINTS`] per interval (the product over the axes, with every
    /// listed value), then coordinate searches from the lowest grid point.
    pub fn worst_point_of(&self, scenario: &Scenario, objective: Objective) -> Result<WorstPoint, Error> {
        if self.axes.is_empty() {
            return self.worst_at(scenario, objective, Vec::new());
        }
        let monotone = objective.ordering_known(scenario)?;
        // Axes whose worst end is known are pinned there; the others are searched.
        let mut base = *scenario;
        let mut searched = Vec::new();
        let mut pinned = Vec::new();
        for (k, axis) in self.axes.iter().enumerate() {
            let end = if monotone {
                known_worst_end(scenario, axis, objective)?
            } else {
                None
            };
            match (&axis.extent, end) {
                (Extent::Interval(..), Some(end)) => {
                    axis.field.set(&mut base, end);
                    pinned.push((k, end));
                }
                _ => searched.push(k),
            }
        }
        let sub = Envelope {
            axes: searched.iter().map(|&k| self.axes[k].clone()).collect(),
            probes: Vec::new(),
        };
        let points_per_interval = if monotone { 2 } else { SEARCH_POINTS };
        let (mut worst, mut at) = sub.lowest_on_grid(&base, objective, points_per_interval)?;
        // Coordinate search along the searched intervals: interior minima.
        for _pass in 0..3 {
            let mut improved = false;
            for (j, axis) in sub.axes.iter().enumerate() {
                let Extent::Interval(lo, hi) = axis.extent else {
                    continue;
                };
                let point = sub.point(&base, &at);
                let (v, m, _) = minimise_along(&point, objective, axis.field, lo, hi, SEARCH_POINTS)?;
                if m < worst - 1e-15 * worst.abs().max(1.0) {
                    worst = m;
                    at[j] = v;
                    improved = true;
                }
            }
            if !improved {
                break;
            }
        }
        let mut values = vec![0.0; self.axes.len()];
        for (&k, &v) in searched.iter().zip(&at) {
            values[k] = v;
        }
        for &(k, end) in &pinned {
            values[k] = end;
        }
        // Points found by an earlier verification (see `Advisor`) are kept in view.
        for probe in &self.probes {
            let value = objective.value(&self.point(scenario, probe))?;
            if value < worst {
                worst = value;
                values.clone_from(probe);
            }
        }
        self.worst_at(scenario, objective, values)
    }

    /// The worst point at the envelope parameters `values` (in axis order).
    fn worst_at(&self, scenario: &Scenario, objective: Objective, values: Vec<f64>) -> Result<WorstPoint, Error> {
        let point = self.point(scenario, &values);
        let (design, _) = point.validate()?;
        let velocity_margin = margin(&point)?;
        Ok(WorstPoint {
            values: self.axes.iter().map(|a| a.field).zip(values).collect(),
            margin: velocity_margin,
            mode_damping: match objective {
                Objective::Margin | Objective::StickingTime { .. } if design.is_ideal_stiction() => None,
                _ => Some(sliding_mode_damping(&design)),
            },
            value: objective.of(velocity_margin, &design),
            sticks_at_zero: design.friction().static_force() > design.friction().kinetic_force(),
        })
    }

    /// `scenario` with the envelope's parameters set to `values` (in axis order).
    fn point(&self, scenario: &Scenario, values: &[f64]) -> Scenario {
        let mut point = *scenario;
        for (axis, &v) in self.axes.iter().zip(values) {
            axis.field.set(&mut point, v);
        }
        point
    }

    /// Every point of a grid with `per_interval` evenly spaced values on each
    /// interval axis (ends included) and every listed value, last axis fastest.
    fn grid(&self, per_interval: usize) -> Vec<Vec<f64>> {
        let choices: Vec<Vec<f64>> = self
            .axes
            .iter()
            .map(|a| match &a.extent {
                Extent::Interval(lo, hi) if lo == hi => vec![*lo],
                Extent::Interval(lo, hi) => crate::numerics::spacing::linspace(*lo, *hi, per_interval).collect(),
                Extent::Values(v) => v.clone(),
            })
            .collect();
        crate::numerics::spacing::cartesian_product(&choices)
    }

    /// The lowest `objective` over [`Envelope::grid`] and where it is, evaluated in parallel.
    fn lowest_on_grid(
        &self,
        scenario: &Scenario,
        objective: Objective,
        per_interval: usize,
    ) -> Result<(f64, Vec<f64>), Error> {
        let values = self.evaluate(scenario, objective, &self.grid(per_interval))?;
        let (value, at) = values
            .into_iter()
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .expect("an envelope has at least one point");
        Ok((value, at))
    }

    /// `objective` at each of `points`, in parallel, with the points.
    fn evaluate(
        &self,
        scenario: &Scenario,
        objective: Objective,
        points: &[Vec<f64>],
    ) -> Result<Vec<(f64, Vec<f64>)>, Error> {
        use rayon::prelude::*;
        crate::numerics::cancel::check()?;
        let at = |p: &Vec<f64>| Ok((objective.value(&self.point(scenario, p))?, p.clone()));
        // A few exact (stiction) evaluations cost less than waking the thread pool.
        if points.len() < PARALLEL_POINTS && scenario.design.is_ideal_stiction() {
            return points.iter().map(at).collect();
        }
        // Rayon's workers run it under the caller's cancellation token.
        points.par_iter().map(crate::numerics::cancel::carried(at)).collect()
    }

    /// Per interval axis: [`VERIFY_POINTS`], fewer only where the product over
    /// three or more axes of a numerical model would pass [`VERIFY_BUDGET`].
    fn verification_points(&self, numerical: bool) -> usize {
        let intervals = self
            .axes
            .iter()
            .filter(|a| matches!(a.extent, Extent::Interval(lo, hi) if lo < hi))
            .count() as u32;
        let listed: usize = self
            .axes
            .iter()
            .map(|a| match &a.extent {
                Extent::Values(v) => v.len(),
                Extent::Interval(..) => 1,
            })
            .product();
        let mut n = VERIFY_POINTS;
        while numerical && n > SEARCH_POINTS && listed.saturating_mul(n.saturating_pow(intervals)) > VERIFY_BUDGET {
            n -= 1;
        }
        n
    }

    /// An independent check of an answer over the whole envelope: `objective`
    /// at every point of a dense grid ([`VERIFY_POINTS`] per interval axis,
    /// ends included, and every listed value), then coordinate searches from
    /// the lowest few of them, where a narrow dip between grid points would be.
    /// The returned point is the lowest found.
    pub fn verify(&self, scenario: &Scenario, objective: Objective) -> Result<Verification, Error> {
        if self.axes.is_empty() {
            let worst = self.worst_at(scenario, objective, Vec::new())?;
            return Ok(Verification {
                samples: 1,
                lowest: vec![(worst.value, Vec::new())],
                worst,
            });
        }
        let (_, method, _) = scenario.resolve()?;
        let numerical = method.engine() == crate::engine::method::Engine::Numerical;
        let per_interval = self.verification_points(numerical);
        let grid = self.grid(per_interval);
        let mut values = self.evaluate(scenario, objective, &grid)?;
        let mut samples = values.len();
        values.sort_by(|a, b| a.0.total_cmp(&b.0));
        let lowest: Vec<(f64, Vec<f64>)> = values.iter().take(LOWEST_KEPT).cloned().collect();
        let (mut worst, mut at) = values[0].clone();
        for (start_value, start) in values.into_iter().take(3) {
            let (mut value, mut here) = (start_value, start);
            for (j, axis) in self.axes.iter().enumerate() {
                let Extent::Interval(lo, hi) = axis.extent else {
                    continue;
                };
                if lo == hi {
                    continue;
                }
                // Within one grid cell either side of the point.
                let cell = (hi - lo) / (per_interval - 1) as f64;
                let (a, b) = ((here[j] - cell).max(lo), (here[j] + cell).min(hi));
                let (v, m, evaluations) = minimise_along(&self.point(scenario, &here), objective, axis.field, a, b, 5)?;
                samples += evaluations;
                if m < value {
                    (value, here[j]) = (m, v);
                }
            }
            if value < worst {
                (worst, at) = (value, here);
            }
        }
        Ok(Verification {
            samples,
            worst: self.worst_at(scenario, objective, at)?,
            lowest,
        })
    }
}

/// Fewer points than this of the stiction model (microseconds each) are
/// evaluated on the calling thread (the same values, in the same order).
pub const PARALLEL_POINTS: usize = 64;
/// Interval points of the worst-point search for models whose ordering is not known.
pub const SEARCH_POINTS: usize = 17;
/// Interval points of a verification (at least 64 intervals, ends included).
pub const VERIFY_POINTS: usize = 65;
/// The most points a verification of a numerical model evaluates before it
/// thins the grid (never below [`SEARCH_POINTS`] per interval).
pub const VERIFY_BUDGET: usize = 1 << 14;

/// The result of [`Envelope::verify`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Verification {
    /// How many points were evaluated.
    pub samples: usize,
    /// The lowest point found.
    pub worst: WorstPoint,
    /// The lowest points of the grid (at most [`LOWEST_KEPT`], lowest first),
    /// values in axis order with the objective there.
    pub lowest: Vec<(f64, Vec<f64>)>,
}

/// Grid points a verification hands back beside its worst point.
pub const LOWEST_KEPT: usize = 8;

/// What a worst point is worst in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Objective {
    /// The velocity margin `M`.
    Margin,
    /// `min(M − target, ζ_s)`, with `ζ_s` the damping ratio of the least-damped
    /// mode of steady sliding ([`sliding_mode_damping`]): negative where the block
    /// sticks or where steady sliding is unstable.
    SteadySliding {
        /// The required velocity margin.
        target: f64,
    },
    /// `limit − t_stick`, with `t_stick` the steady sticking time of the
    /// stiction model (0 without stick-slip, [`steady_sticking_time`]):
    /// negative where the stick lasts longer than `limit`, so that the lowest
    /// point is the one with the longest stick. In the reduced variables of
    /// the module docs `t_stick = f(β, ζ)/ω` with `f = β − ε′` and `ε′ ≤ 0`
    /// the reduced velocity rate at the stick; `f` grows with β and falls with
    /// ζ (both checked by the tests against a dense grid), so the worst end of
    /// an axis along which ω stays is the margin's.
    StickingTime {
        /// The longest tolerable sticking time (s); 0 makes the value `−t_stick`.
        limit: f64,
    },
}

/// The steady sticking time (s) of a design under its static and kinetic
/// forces alone (the stiction model; the advisor asks it of stiction designs
/// only): `(F_s − F_e)/(k u)` with `F_e` the applied force at the stick of the
/// steady cycle, 0 without stick-slip.
pub fn steady_sticking_time(design: &crate::model::design::Design) -> f64 {
    crate::engine::exact::Motion::of_stiction_forces(design)
        .steady_cycle()
        .map_or(0.0, |c| c.sticking_time)
}

/// The floor `ΔF/(k u) = (F_s − F_c)/(k u)` (s) of a design's sticking time
/// under damping alone: the stick that starts at `F_e = F_c`, the limit of the
/// sticking time as ζ rises to the stick-slip boundary.
pub fn sticking_floor(design: &crate::model::design::Design) -> f64 {
    let friction = design.friction();
    (friction.static_force() - friction.kinetic_force()) / (design.stiffness() * design.drive_velocity())
}

impl Objective {
    /// The objective's value at a scenario.
    pub fn value(self, scenario: &Scenario) -> Result<f64, Error> {
        if let Objective::StickingTime { limit } = self {
            // One exact motion, without the margin the value does not use.
            return Ok(limit - steady_sticking_time(&scenario.validate()?.0));
        }
        let velocity_margin = margin(scenario)?;
        match self {
            Objective::Margin => Ok(velocity_margin),
            Objective::SteadySliding { .. } | Objective::StickingTime { .. } => {
                Ok(self.of(velocity_margin, &scenario.validate()?.0))
            }
        }
    }

    /// The objective of a design whose velocity margin is `velocity_margin`.
    fn of(self, velocity_margin: f64, design: &crate::model::design::Design) -> f64 {
        match self {
            Objective::Margin => velocity_margin,
            // The target is added back so that the value stays a margin.
            Objective::SteadySliding { target } => {
                (velocity_margin - target).min(sliding_mode_damping(design)) + target
            }
            Objective::StickingTime { limit } => limit - steady_sticking_time(design),
        }
    }

    /// Whether the β/ζ ordering of the module docs holds for this objective at
    /// this scenario: the stiction model's margin, and `ζ_s = min(ζ, 1)`, which
    /// rises with ζ like the margin.
    fn ordering_known(self, scenario: &Scenario) -> Result<bool, InputError> {
        let (design, _) = scenario.validate()?;
        Ok(design.is_ideal_stiction())
    }
}

/// Most points [`Envelope::deciding_points`] lists.
const MAX_DECIDING_POINTS: usize = 4096;

impl Envelope {
    /// The points among which the stiction model's lowest margin over the
    /// envelope lies whatever values the parameters outside the envelope take:
    /// each interval axis at its known worst end (the directions in which β and
    /// ζ move along an axis do not depend on the other parameters: module docs),
    /// every combination of the listed values. `None` for any other model, or
    /// where an interval's worst end is not known or the lists multiply beyond
    /// 4096 points.
    pub(crate) fn deciding_points(&self, scenario: &Scenario) -> Result<Option<Vec<Scenario>>, InputError> {
        if !Objective::Margin.ordering_known(scenario)? || !self.probes.is_empty() {
            return Ok(None);
        }
        let mut base = *scenario;
        let mut listed = Envelope::default();
        for axis in &self.axes {
            match (&axis.extent, known_worst_end(scenario, axis, Objective::Margin)?) {
                (Extent::Interval(..), Some(end)) => axis.field.set(&mut base, end),
                (Extent::Interval(lo, hi), None) if lo == hi => axis.field.set(&mut base, *lo),
                (Extent::Interval(..), None) => return Ok(None),
                (Extent::Values(_), _) => listed.axes.push(axis.clone()),
            }
        }
        let grid = listed.grid(2);
        if grid.len() > MAX_DECIDING_POINTS {
            return Ok(None);
        }
        Ok(Some(grid.iter().map(|values| listed.point(&base, values)).collect()))
    }
}

/// The end of an interval axis where the margin is lowest, when the model
/// tells it (β up and ζ not up, or the reverse); `None` when it must be searched.
/// For the sticking time, only along an axis that leaves ω unchanged.
fn known_worst_end(scenario: &Scenario, axis: &EnvelopeAxis, objective: Objective) -> Result<Option<f64>, InputError> {
    let Extent::Interval(lo, hi) = axis.extent else {
        return Ok(None);
    };
    let reduced = |value: f64| -> Result<(f64, f64, f64), InputError> {
        let mut point = *scenario;
        axis.field.set(&mut point, value);
        let design = point.design.validate()?;
        Ok((
            design.friction_drop(),
            design.damping_ratio(),
            design.natural_frequency(),
        ))
    };
    let ((beta_lo, zeta_lo, omega_lo), (beta_hi, zeta_hi, omega_hi)) = (reduced(lo)?, reduced(hi)?);
    if matches!(objective, Objective::StickingTime { .. }) && omega_lo != omega_hi {
        return Ok(None);
    }
    Ok(if beta_hi >= beta_lo && zeta_hi <= zeta_lo {
        Some(hi)
    } else if beta_hi <= beta_lo && zeta_hi >= zeta_lo {
        Some(lo)
    } else {
        None
    })
}

/// The lowest `objective` along one parameter in `[lo, hi]`: a scan of
/// `scan` points, then golden-section search around the lowest. Returns the
/// value of the parameter there, the objective, and how many times it was evaluated.
fn minimise_along(
    scenario: &Scenario,
    objective: Objective,
    field: Field,
    lo: f64,
    hi: f64,
    scan: usize,
) -> Result<(f64, f64, usize), Error> {
    let evaluations = std::cell::Cell::new(0);
    let at = |v: f64| -> Result<f64, Error> {
        evaluations.set(evaluations.get() + 1);
        let mut point = *scenario;
        field.set(&mut point, v);
        objective.value(&point)
    };
    let n = scan - 1;
    let grid: Vec<f64> = crate::numerics::spacing::linspace(lo, hi, scan).collect();
    let values: Vec<f64> = grid.iter().map(|&v| at(v)).collect::<Result<_, _>>()?;
    let i = (0..=n).min_by(|&a, &b| values[a].total_cmp(&values[b])).unwrap_or(0);
    let (a, b) = (grid[i.saturating_sub(1)], grid[(i + 1).min(n)]);
    let mut best = (grid[i], values[i]);
    let refined = crate::numerics::minimum::golden_section_min(at, a, b, grid[i])?;
    if refined.1 < best.1 {
        best = refined;
    }
    Ok((best.0, best.1, evaluations.get()))
}
