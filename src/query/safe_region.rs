//! Safe regions: where the velocity margin exceeds its target.
//!
//! - one parameter: the safe intervals, their ends found by root finding;
//! - two parameters: the boundary curve, traced by root finding
//!   ([`crate::query::boundary`]), with a coarse map of which side is safe;
//! - none: the universal chart. For the stiction model the margin depends on
//!   `β = (F_s − F_c)/(u √(k m))` and `ζ` only, so one curve `ζ*(β)` — the
//!   root of `M(ζ; β) = 0` — separates stick-slip (below) from smooth
//!   sliding (above) for every design.

use crate::error::{Error, InputError, Place};
use crate::model::design::{Design, DesignSpec, FrictionSpec, SystemSpec};
use crate::numerics::format::format_significant;
use crate::numerics::roots::{brent_root, scan_for_roots, Scan};
use crate::numerics::spacing::{linspace, spaced, Ends, Scale};
use crate::problem::fields::Field;
use crate::problem::scenario::Scenario;
use crate::problem::spec::ProblemSpec;
use crate::problem::tables::interval_for;
use crate::query::boundary::{costly, trace, Branches};
use crate::query::margin::{margin, margin_with};

/// The range of a safe-region axis.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AxisRange {
    /// The parameter on the axis.
    #[serde(serialize_with = "crate::query::envelope::serialize_field")]
    pub field: Field,
    /// The lower end, in the parameter's unit.
    pub lo: f64,
    /// The upper end, in the parameter's unit.
    pub hi: f64,
    /// Sample logarithmically (positive ranges spanning more than a factor 20).
    pub log: bool,
}

impl AxisRange {
    /// `count` points spanning the range, on a log scale when [`AxisRange::log`].
    pub fn samples(&self, count: usize) -> Vec<f64> {
        let scale = if self.log { Scale::Log } else { Scale::Linear };
        spaced(self.lo, self.hi, count, scale, Ends::Computed).collect()
    }
}

/// Two axes of a map, refused when they set one quantity: the same parameter,
/// or the two fields of an either-or pair (setting one clears the other, so a
/// map over both would move along one line). `paths` are the axes as written,
/// `names` what the caller calls them, `place` where the second came from.
pub fn distinct_axes(
    fields: (Field, Field),
    paths: (&str, &str),
    names: (&str, &str),
    place: Place,
) -> Result<(), InputError> {
    if !fields.0.same_quantity(fields.1) {
        return Ok(());
    }
    let other = match fields.0.partner() {
        Some(partner) if partner == fields.1 => format!(
            "a parameter other than {} = {} and its either-or partner {partner} (either sets the same quantity)",
            names.0, paths.0
        ),
        _ => format!("a parameter other than {}", names.0),
    };
    Err(InputError::at(place, names.1, paths.1, other))
}

/// The axis range for `path`, named `name` in errors: from `[safe_region]
/// range`, else around the design's value.
pub fn axis_range(spec: &ProblemSpec, path: &str, name: &str) -> Result<AxisRange, InputError> {
    axis_range_at(spec, path, name, Place::Problem)
}

/// [`axis_range`] for an axis named `name` of `place` (the file's
/// `safe_region.x`, a front end's option `--x`).
pub fn axis_range_at(spec: &ProblemSpec, path: &str, name: &str, place: Place) -> Result<AxisRange, InputError> {
    let field = Field::from_value_at(path, name, place)?;
    if field == Field::Duration {
        return Err(InputError::at(place, name, path, "a design parameter"));
    }
    let given = interval_for(
        spec.safe_region.as_ref().and_then(|s| s.range.as_ref()),
        "safe_region.range",
        path,
    )?;
    let (lo, hi) = match given {
        Some(range) => range,
        None => {
            let (design, duration) = spec.scenario().validate()?;
            let value = field.value_in(&design, duration.unwrap_or(0.0));
            match field {
                Field::DampingRatio => (0.0, 1.2),
                Field::Damping => (
                    0.0,
                    1.2 * crate::model::design::critical_damping(design.stiffness(), design.mass()),
                ),
                Field::StaticRatio => (1.0, (2.0 * value).max(2.0)),
                Field::StaticForce => {
                    let fc = design.friction().kinetic_force();
                    (fc, (2.0 * value).max(2.0 * fc))
                }
                _ => (value / 10.0, value * 10.0),
            }
        }
    };
    Ok(AxisRange {
        field,
        lo,
        hi,
        log: lo > 0.0 && hi / lo > 20.0,
    })
}

/// The safe intervals of one parameter: where the margin exceeds `target`.
pub fn safe_intervals(scenario: &Scenario, axis: &AxisRange, target: f64) -> Result<Vec<(f64, f64)>, Error> {
    Ok(safe_intervals_sampled(scenario, axis, target)?.intervals)
}

/// The safe intervals of one parameter and the margin they were found on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SafeIntervals {
    /// `(from, to)`: the margin exceeds the target in between.
    pub intervals: Vec<(f64, f64)>,
    /// `(value, margin)` at the samples of the axis that were scanned for sign changes.
    pub samples: Vec<(f64, f64)>,
}

/// [`safe_intervals`] with the scanned margin, for a figure.
pub fn safe_intervals_sampled(scenario: &Scenario, axis: &AxisRange, target: f64) -> Result<SafeIntervals, Error> {
    let points = axis.samples(401);
    let g = |v: f64| margin_with(scenario, axis.field, v).map(|m| m - target);
    let scanned = scan_for_roots(
        &points,
        g,
        |a: &f64, b: &f64| (*a > 0.0) != (*b > 0.0),
        |lo, hi, _, _| brent_root(g, lo, hi),
        Scan::All,
    )?;
    let values = scanned.states;
    // The edges alternate between entering and leaving the safe side.
    let mut intervals = Vec::new();
    let mut start = (values[0] > 0.0).then_some(points[0]);
    for edge in scanned.roots {
        match start.take() {
            Some(s) => intervals.push((s, edge)),
            None => start = Some(edge),
        }
    }
    if let Some(s) = start {
        intervals.push((s, axis.hi));
    }
    let samples = points.into_iter().zip(values).map(|(v, g)| (v, g + target)).collect();
    Ok(SafeIntervals { intervals, samples })
}

/// The boundary in two parameters and the map of the safe side, on one grid:
/// `safe[i][j]` is whether the margin exceeds the target at `xs[i]`, `ys[j]`
/// (`None`: not a valid design), and every boundary segment lies in a cell
/// of that grid whose corners differ.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Boundary2d {
    /// The first parameter's range.
    pub x: AxisRange,
    /// The second parameter's range.
    pub y: AxisRange,
    /// The curves where the margin equals the target, as `(x, y)` polylines.
    pub branches: Branches,
    /// The grid's values of the first parameter, increasing.
    pub xs: Vec<f64>,
    /// The grid's values of the second parameter, increasing.
    pub ys: Vec<f64>,
    /// `safe[i][j]`: whether the margin exceeds the target at `xs[i]`, `ys[j]`.
    pub safe: Vec<Vec<Option<bool>>>,
}

/// Nodes per axis of a safe-region map: fine for closed-form margins, coarse
/// where each margin is an integration.
const MAP_NODES: usize = 121;
const COSTLY_MAP_NODES: usize = 81;

/// The boundary of `M = target` over `x × y` and the map of the safe side, on a grid as fine as the engine's cost allows.
pub fn boundary_2d(scenario: &Scenario, x: AxisRange, y: AxisRange, target: f64) -> Boundary2d {
    let nodes = if costly(scenario) { COSTLY_MAP_NODES } else { MAP_NODES };
    boundary_2d_on(scenario, x, y, target, nodes)
}

/// [`boundary_2d`] on a grid of `nodes × nodes` samples of the two ranges.
pub fn boundary_2d_on(scenario: &Scenario, x: AxisRange, y: AxisRange, target: f64, nodes: usize) -> Boundary2d {
    let (xs, ys) = (x.samples(nodes.max(2)), y.samples(nodes.max(2)));
    let traced = trace(scenario, (x.field, &xs), (y.field, &ys), target);
    let safe = traced
        .excess
        .iter()
        .map(|column| column.iter().map(|g| g.map(|g| g > 0.0)).collect())
        .collect();
    Boundary2d {
        x,
        y,
        branches: traced.branches,
        xs,
        ys,
        safe,
    }
}

/// The critical damping ratio `ζ*(β)` of the stiction model: the root of
/// `M(ζ; β) = 0` (0 at β = 0, where the block never sticks again).
pub fn critical_damping_ratio(beta: f64) -> Result<f64, Error> {
    damping_ratio_for_margin(beta, 0.0)
}

/// The damping ratio at which the stiction model's margin is `target` (in
/// `[0, 1)`) for the friction drop β: the root of `M(ζ; β) = target` in
/// `[0, 1]` (a slip at ζ ≥ 1 never slows below u, `M = 1`); 0 at β = 0 for
/// the target 0.
pub fn damping_ratio_for_margin(beta: f64, target: f64) -> Result<f64, Error> {
    if beta <= 0.0 && target <= 0.0 {
        return Ok(0.0);
    }
    // A dimensionless design: m = k = u = F_c = 1, F_s = 1 + β.
    let unit = |zeta: f64| Scenario {
        design: DesignSpec {
            system: SystemSpec {
                mass: Some(1.0),
                stiffness: Some(1.0),
                damping_ratio: Some(zeta),
                drive_velocity: Some(1.0),
                ..Default::default()
            },
            friction: FrictionSpec {
                kinetic_force: Some(1.0),
                static_force: Some(1.0 + beta),
                ..Default::default()
            },
            ..Default::default()
        },
        simulation: Default::default(),
    };
    brent_root(|zeta| Ok(margin(&unit(zeta))? - target), 0.0, 1.0)
}

/// The friction drop `β = (F_s − F_c)/(u √(k m))` that places a design on
/// the universal chart; an error naming the values it comes from when it
/// overflows (a tiny `u √(k m)`), since the chart cannot place the design then.
pub fn chart_friction_drop(design: &Design) -> Result<f64, InputError> {
    let beta = design.friction_drop();
    if beta.is_finite() {
        return Ok(beta);
    }
    let f = design.friction();
    let n = |v: f64| format_significant(v, 6);
    Err(InputError::new(
        "the friction drop β = (F_s − F_c)/(u √(k m))",
        format!(
            "{beta} (F_s − F_c = {} N, system.drive_velocity = {} m/s, system.stiffness = {} N/m, system.mass = {} kg)",
            n(f.static_force() - f.kinetic_force()),
            n(design.drive_velocity()),
            n(design.stiffness()),
            n(design.mass())
        ),
        "finite for the universal chart: u √(k m) is too small next to F_s − F_c to place this design",
    ))
}

/// `(β, ζ*(β))` on `count` points of `[0, beta_max]`.
pub fn universal_chart(beta_max: f64, count: usize) -> Result<Vec<(f64, f64)>, Error> {
    linspace(0.0, beta_max, count)
        .map(|b| Ok((b, critical_damping_ratio(b)?)))
        .collect()
}
