//! The numbers of a guideline report: trends of sticking time and
//! frequency against each parameter with fitted slopes, the reference
//! paper's conclusions checked one by one, least damping over the envelope
//! and against two parameters, safe-region maps, the universal chart, and
//! ranked recommendations, and how they were computed (the engine and the
//! cost models used); with `[uncertainty]`, the probability of stick-slip as
//! `stickslip risk` finds it ([`RiskSection`]). Pure computation; `crate::report::document` renders it
//! (`html`, `markdown`).
//!
//! ```toml
//! [report]
//! range.system.damping_ratio = { from = 0.0, to = 1.1 }   # trend ranges
//! damping_table.friction.static_ratio = [1.1, 1.4, 1.8]   # two parameters,
//! damping_table.system.drive_velocity = [0.1, 0.2, 0.3]   # least damping over both
//! samples = 101
//! ```

use serde::Serialize;

use crate::engine::method::Method;
use crate::engine::metrics::Metrics;
use crate::engine::trajectory::State;
use crate::error::{Error, InputError};
use crate::model::design::Design;
use crate::model::units::Units;
use crate::numerics::roots::{brent_root, scan_for_roots, Scan};
use crate::problem::fields::Field;
use crate::problem::scenario::Scenario;
use crate::problem::spec::ProblemSpec;
use crate::problem::spec::{AdvisorSpec, CostModel, ReportSpec, VarySpec};
use crate::problem::tables::{distinct_numbers, dotted_leaves, interval_for};
use crate::query::advisor::design::DesignAnswer;
use crate::query::advisor::min_damping::MinDamping;
use crate::query::advisor::{AdviceStatus, Advisor};
use crate::query::risk::answer::RiskAnswer;
use crate::query::risk::target::{max_probability, TargetAnswer};
use crate::query::risk::{Risk, Uncertain};
use crate::query::safe_region::{
    boundary_2d, chart_friction_drop, critical_damping_ratio, universal_chart, AxisRange, Boundary2d,
};

/// The four parameters whose trends the reference paper discusses, in a
/// file's `units`. The paper's friction coefficient μ is a rotary file's
/// kinetic friction torque: rotary units have no normal force to make μ a
/// torque, and either trend, at a fixed F_s/F_c, scales the friction level
/// alike.
pub fn trend_fields(units: Units) -> [Field; 4] {
    let friction_level = match units {
        Units::Linear => Field::Mu,
        Units::Rotary => Field::KineticForce,
    };
    [
        Field::DampingRatio,
        Field::StaticRatio,
        Field::DriveVelocity,
        friction_level,
    ]
}

/// What the report's recommendations may change when the file's `[[design.vary]]` says
/// nothing: the parameters a designer controls (the damping, the drive's stiffness, the
/// moving mass, the drive velocity), not the friction, which is a property of the surfaces.
pub const DESIGNER_FIELDS: [Field; 4] = [Field::DampingRatio, Field::Stiffness, Field::Mass, Field::DriveVelocity];

/// The velocity margin the report's recommendations require when the file states no
/// `design.margin`: a fix on the boundary itself (margin 0) has no room for error.
pub const RECOMMENDATION_MARGIN: f64 = 0.1;

/// A least-squares line and how well it fits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// Slope, in the fitted quantity's unit per unit of the parameter.
    pub slope: f64,
    /// Intercept, in the fitted quantity's unit.
    pub intercept: f64,
    /// Coefficient of determination.
    pub r_squared: f64,
    /// Points fitted and the parameter range they cover.
    pub points: usize,
    /// The least parameter value fitted.
    pub from: f64,
    /// The greatest parameter value fitted.
    pub to: f64,
}

/// Least squares of `y` on `x`.
pub(crate) fn fit_line(x: &[f64], y: &[f64]) -> Option<Fit> {
    let n = x.len();
    if n < 3 {
        return None;
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / n as f64;
    let (mx, my) = (mean(x), mean(y));
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    if sxx == 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let r_squared = if syy == 0.0 { 1.0 } else { sxy * sxy / (sxx * syy) };
    Some(Fit {
        slope,
        intercept: my - slope * mx,
        r_squared,
        points: n,
        from: x.iter().copied().fold(f64::INFINITY, f64::min),
        to: x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    })
}

/// Direction of a sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Never falls (within rounding), and rises somewhere.
    Rising,
    /// Never rises (within rounding), and falls somewhere.
    Falling,
    /// Neither, or constant.
    Neither,
}

fn direction(y: &[f64]) -> Direction {
    let tolerance = 1e-12 * y.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
    let rising = y.windows(2).all(|w| w[1] >= w[0] - tolerance);
    let falling = y.windows(2).all(|w| w[1] <= w[0] + tolerance);
    match (rising, falling) {
        (true, false) => Direction::Rising,
        (false, true) => Direction::Falling,
        _ => Direction::Neither,
    }
}

/// Sticking time and frequency against one parameter, the others nominal.
#[derive(Debug, Clone, PartialEq)]
pub struct Trend {
    /// The parameter varied.
    pub field: Field,
    /// Its values, evenly spaced over the range, in its unit.
    pub values: Vec<f64>,
    /// Sticking time per cycle at each value (s); NaN where the run was too short to see a cycle.
    pub sticking_time: Vec<f64>,
    /// `None` without stick-slip.
    pub frequency: Vec<Option<f64>>,
    /// Whether each value shows stick-slip.
    pub stick_slip: Vec<bool>,
    /// Where stick-slip starts or stops inside the range (margin = 0), by root finding.
    pub boundary: Vec<f64>,
    /// Sticking time fitted over the points with stick-slip.
    pub fit: Option<Fit>,
    /// Direction of the sticking time over the points with stick-slip.
    pub sticking_direction: Direction,
    /// Direction of the frequency over the points with stick-slip.
    pub frequency_direction: Direction,
}

impl Trend {
    /// The trend of `field` over `samples` values from `lo` to `hi`, the others as in `base`; each change of verdict refined by root finding.
    pub fn compute(base: &Scenario, field: Field, lo: f64, hi: f64, samples: usize) -> Result<Trend, Error> {
        let values: Vec<f64> = crate::numerics::spacing::linspace(lo, hi, samples).collect();
        let at = |v: f64| -> Result<Metrics, Error> {
            let mut s = *base;
            field.set(&mut s, v);
            s.metrics()
        };
        let scanned = scan_for_roots(
            &values,
            at,
            |a: &Metrics, b: &Metrics| a.stick_slip != b.stick_slip,
            |a, b, before: &Metrics, after: &Metrics| {
                let m = |v: f64| at(v).map(|m| m.velocity_margin);
                // On the margin where it changes sign (always, for the exact engine);
                // otherwise (LuGre's margin follows its steady-state curve, which can
                // disagree with the bristle model near the boundary) on the verdict itself.
                if (before.velocity_margin < 0.0) != (after.velocity_margin < 0.0) {
                    return brent_root(m, a, b);
                }
                let (mut lo, mut hi) = (a, b);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if at(mid)?.stick_slip == before.stick_slip {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                Ok(0.5 * (lo + hi))
            },
            Scan::All,
        )?;
        let (metrics, boundary) = (scanned.states, scanned.roots);
        let stick_slip: Vec<bool> = metrics.iter().map(|m| m.stick_slip).collect();
        let on_side: Vec<usize> = (0..values.len())
            .filter(|&i| stick_slip[i] && metrics[i].sticking_time.is_some())
            .collect();
        let xs: Vec<f64> = on_side.iter().map(|&i| values[i]).collect();
        let ts: Vec<f64> = on_side.iter().filter_map(|&i| metrics[i].sticking_time).collect();
        let fs: Vec<f64> = on_side.iter().filter_map(|&i| metrics[i].frequency).collect();
        Ok(Trend {
            field,
            // NaN where a run was too short to see the cycle: the plot breaks the line there.
            sticking_time: metrics.iter().map(|m| m.sticking_time.unwrap_or(f64::NAN)).collect(),
            frequency: metrics.iter().map(|m| m.frequency).collect(),
            values,
            stick_slip,
            boundary,
            fit: fit_line(&xs, &ts),
            sticking_direction: direction(&ts),
            frequency_direction: direction(&fs),
        })
    }
}

/// A verdict on one of the reference paper's claims.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// This system bears the claim out.
    Holds,
    /// It does within part of the range.
    HoldsOnlyInRange,
    /// It does not.
    DoesNotHold,
}

impl Verdict {
    /// The verdict as the report writes it.
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::HoldsOnlyInRange => "holds only in a range",
            Verdict::DoesNotHold => "does not hold",
        }
    }
}

/// One claim of the reference paper, what this system shows, and the verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// The claim, as the reference paper makes it.
    pub claim: &'static str,
    /// What this system shows, in words with the numbers.
    pub shows: String,
    /// The verdict.
    pub verdict: Verdict,
    /// The numbers behind `shows`, for checking.
    pub slope: Option<f64>,
    /// Its coefficient of determination.
    pub r_squared: Option<f64>,
    /// Where stick-slip starts or ends in the range, if it does.
    pub stops_at: Option<f64>,
}

/// Fits at least this good count as "linear".
pub const LINEAR_R_SQUARED: f64 = 0.99;

fn n(x: f64) -> String {
    crate::numerics::format::format_significant(x, 4)
}

fn trend_claim(claim: &'static str, trend: &Trend, want: Direction, linear: bool) -> Claim {
    let name = trend.field.path();
    let stops = trend.boundary.first().copied();
    let (slope, r2) = (trend.fit.map(|f| f.slope), trend.fit.map(|f| f.r_squared));
    let Some(fit) = trend.fit else {
        return Claim {
            claim,
            shows: format!(
                "no stick-slip over enough of {name} ∈ [{}, {}] to judge",
                n(trend.values[0]),
                n(*trend.values.last().unwrap_or(&0.0))
            ),
            verdict: Verdict::DoesNotHold,
            slope,
            r_squared: r2,
            stops_at: stops,
        };
    };
    let word = |d: Direction| match d {
        Direction::Rising => "rises",
        Direction::Falling => "falls",
        Direction::Neither => "is not monotone",
    };
    let mut shows = format!(
        "sticking time {} with {name}: slope {} s per unit, R² = {} over {name} ∈ [{}, {}]",
        word(trend.sticking_direction),
        n(fit.slope),
        crate::numerics::format::format_significant(fit.r_squared, 4),
        n(fit.from),
        n(fit.to)
    );
    if let Some(b) = stops {
        shows.push_str(&format!(
            "; stick-slip {} at {name} = {}",
            if want == Direction::Falling { "ends" } else { "starts" },
            n(b)
        ));
    }
    let verdict = if trend.sticking_direction != want {
        Verdict::DoesNotHold
    } else if linear && fit.r_squared < 0.95 {
        shows.push_str(" — not linear");
        Verdict::DoesNotHold
    } else if (linear && fit.r_squared < LINEAR_R_SQUARED) || stops.is_some() {
        Verdict::HoldsOnlyInRange
    } else {
        Verdict::Holds
    };
    Claim {
        claim,
        shows,
        verdict,
        slope,
        r_squared: r2,
        stops_at: stops,
    }
}

/// The floor `ΔF/(k u)` of the sticking time along the damping trend and its
/// jump to 0 where stick-slip ends, with the numbers (the stiction model's
/// exact engine; `None` for another model or where stick-slip does not end
/// in the range): the sticking time just below the boundary (at `ζ*(1 − 1e-6)`)
/// is within `√(ζ* − ζ)` of the floor, not of 0.
fn floor_and_jump(base: &Scenario, trend: &Trend) -> Result<Option<String>, Error> {
    let (design, _) = base.validate()?;
    if !design.is_ideal_stiction() {
        return Ok(None);
    }
    let Some(&boundary) = trend.boundary.first() else {
        return Ok(None);
    };
    let below = boundary * (1.0 - 1e-6);
    let mut just_below = *base;
    trend.field.set(&mut just_below, below);
    let (below_design, _) = just_below.validate()?;
    let t_below = crate::query::envelope::steady_sticking_time(&below_design);
    let floor = crate::query::envelope::sticking_floor(&below_design);
    let name = trend.field.path();
    Ok(Some(format!(
        "; it falls not to 0 but to the floor ΔF/(k u) = {} s ({} s at {name} = {}, just below the \
         boundary) and then jumps to 0 at {name} = {}: damping alone cannot shorten a stick below \
         ΔF/(k u)",
        crate::numerics::format::format_significant(floor, 6),
        crate::numerics::format::format_significant(t_below, 6),
        crate::numerics::format::format_significant(below, 8),
        crate::numerics::format::format_significant(boundary, 8),
    )))
}

fn frequency_claim(trend: &Trend) -> Claim {
    let name = trend.field.path();
    let stops = trend.boundary.first().copied();
    let rises = trend.frequency_direction == Direction::Rising;
    let shows = match (rises, stops) {
        (true, Some(b)) => format!(
            "the stick-slip frequency rises with {name} up to {name} = {} where stick-slip ends; beyond it the block slides steadily, so there is no stick-slip frequency to fall",
            n(b)
        ),
        (true, None) => format!("the stick-slip frequency rises with {name} over the whole range, and stick-slip does not end in it"),
        (false, _) => format!("the stick-slip frequency does not rise steadily with {name}"),
    };
    Claim {
        claim: "The stick-slip frequency first rises with the damping ratio, up to the damping that removes stick-slip, then falls.",
        shows,
        verdict: if rises && stops.is_some() { Verdict::HoldsOnlyInRange } else { Verdict::DoesNotHold },
        slope: None,
        r_squared: None,
        stops_at: stops,
    }
}

/// An envelope parameter and its extent, as the report states it.
fn axis_text(axis: &crate::query::envelope::EnvelopeAxis) -> String {
    let path = axis.field.path();
    // A dimensionless parameter's "–" is a table cell elsewhere, not a unit to append.
    let unit = match axis.field.unit() {
        "–" => String::new(),
        unit => format!(" {unit}"),
    };
    match &axis.extent {
        crate::query::envelope::Extent::Interval(lo, hi) => format!("{path} from {} to {}{unit}", n(*lo), n(*hi)),
        crate::query::envelope::Extent::Values(v) => {
            let values: Vec<String> = v.iter().map(|x| n(*x)).collect();
            format!("{path} ∈ {{{}}}{unit}", values.join(", "))
        }
    }
}

/// Least damping over two parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct DampingTable {
    /// The rows' parameter and its values.
    pub rows: (Field, Vec<f64>),
    /// The columns' parameter and its values.
    pub columns: (Field, Vec<f64>),
    /// `cells[i][j]` at `rows.1[i]`, `columns.1[j]`.
    pub cells: Vec<Vec<MinDamping>>,
    /// The envelope's other parameters, each cell's worst case over them (one line each;
    /// empty when the cells are at the design's own values of everything else).
    pub worst_case_over: Vec<String>,
}

/// Everything a guideline report states.
pub struct Guideline {
    /// The report's title.
    pub title: String,
    /// The problem's design.
    pub design: Design,
    /// Its metrics, by its own engine.
    pub metrics: Metrics,
    /// Its time response.
    pub response: Vec<State>,
    /// One trend per parameter of [`trend_fields`].
    pub trends: Vec<Trend>,
    /// The reference paper's claims, checked.
    pub claims: Vec<Claim>,
    /// The least damping over the envelope.
    pub min_damping: MinDamping,
    /// Least damping against two parameters, if `[report] damping_table` asks.
    pub damping_table: Option<DampingTable>,
    /// Safe-region maps of F_s/F_c, the drive velocity and μ against the damping ratio.
    pub maps: Vec<Boundary2d>,
    /// The friction drop β = (F_s − F_c)/(u √(k m)) (–).
    pub beta: f64,
    /// The stiction model's critical damping ratio ζ*(β) at this β (–).
    pub critical_damping_ratio: f64,
    /// The universal chart: `(β, ζ*(β))`.
    pub chart: Vec<(f64, f64)>,
    /// The cheapest changes that remove stick-slip.
    pub recommendations: DesignAnswer,
    /// Whether the recommendations use the problem's own `[[design.vary]]`
    /// (else they vary [`DESIGNER_FIELDS`]).
    pub own_vary: bool,
    /// The required velocity margin of the least damping and the maps (–).
    pub margin_target: f64,
    /// The required velocity margin of the recommendations: the file's
    /// `design.margin`, else [`RECOMMENDATION_MARGIN`] (–).
    pub recommendation_margin: f64,
    /// Whether that margin is the default (the file states no `design.margin`).
    pub margin_is_default: bool,
    /// The envelope, one line per parameter.
    pub envelope_text: Vec<String>,
    /// How the design's metrics, trends, margins and maps were computed: the
    /// engine the problem's `[simulation]` section chooses for its model.
    pub method: Method,
    /// The parameters the recommendations vary, each with the cost model of
    /// its change (`log`: `cost · |ln(new/old)|`; `linear`: `cost · |new − old|`).
    pub recommendation_costs: Vec<(Field, CostModel)>,
    /// The probability of stick-slip, if the problem has `[uncertainty]`.
    pub risk: Option<RiskSection>,
}

/// The probability of missing the requirement when the parameters of
/// `[uncertainty]` are drawn: the answers of `stickslip risk` and, with
/// `design.max_probability`, of `stickslip min-damping`, by the same calls.
#[derive(Debug, Clone, PartialEq)]
pub struct RiskSection {
    /// The uncertain parameters and their distributions, in the order of `[uncertainty]`.
    pub parameters: Vec<Uncertain>,
    /// `stickslip risk`'s answer ([`Risk::answer`]).
    pub answer: RiskAnswer,
    /// The least damping for `design.max_probability`, if given ([`Risk::min_damping_for`]).
    pub target: Option<TargetAnswer>,
}

impl RiskSection {
    /// The section of `spec`: `None` without `[uncertainty]`.
    pub fn compute(spec: &ProblemSpec) -> Result<Option<RiskSection>, Error> {
        if spec.uncertainty.is_none() {
            return Ok(None);
        }
        let risk = Risk::from_spec(spec)?;
        let answer = risk.answer()?;
        let target = match spec.design.as_ref().and_then(|d| d.max_probability) {
            Some(_) => Some(risk.min_damping_for(max_probability(spec)?)?),
            None => None,
        };
        Ok(Some(RiskSection {
            parameters: risk.uncertainty().parameters.clone(),
            answer,
            target,
        }))
    }
}

/// Each varied parameter of `advisor` with its cost model.
fn cost_models(advisor: &Advisor) -> Vec<(Field, CostModel)> {
    advisor.vary.iter().map(|v| (v.field, v.model)).collect()
}

fn report_range(spec: &ProblemSpec, design: &Design, field: Field) -> Result<(f64, f64), InputError> {
    let given = interval_for(
        spec.report.as_ref().and_then(|r| r.range.as_ref()),
        "report.range",
        field.path(),
    )?;
    match given {
        Some(range) => Ok(range),
        None => {
            let value = field.value_in(design, 0.0);
            Ok(match field {
                Field::DampingRatio => (0.0, 1.2),
                Field::StaticRatio => (1.0 + 0.02 * (value - 1.0).max(0.5), (2.0 * value - 1.0).max(1.5)),
                _ => (value / 3.0, value * 3.0),
            })
        }
    }
}

/// Most cells of `[report] damping_table` (each a min-damping query).
pub const MAX_DAMPING_TABLE_CELLS: usize = 1024;

/// A parameter of the damping table and its values.
type TableAxis = (Field, Vec<f64>);

/// The two parameters of `[report] damping_table` and their values, checked.
fn damping_table_axes(spec: &ProblemSpec) -> Result<Option<[TableAxis; 2]>, InputError> {
    let Some(table) = spec.report.as_ref().and_then(|r| r.damping_table.as_ref()) else {
        return Ok(None);
    };
    let mut leaves = Vec::new();
    dotted_leaves(table, "", &mut leaves);
    if leaves.len() != 2 {
        return Err(InputError::new(
            "report.damping_table",
            format!("{} parameters", leaves.len()),
            "exactly two parameters with lists of values",
        ));
    }
    let mut axes = Vec::new();
    for (path, value) in leaves {
        let name = format!("report.damping_table.{path}");
        let field = Field::from_path(&path, "report.damping_table")?;
        let values: Vec<f64> = match value {
            toml::Value::Array(items) if !items.is_empty() => distinct_numbers(items, &name, "a finite number")?,
            other => return Err(InputError::new(name, other, "a non-empty list of finite numbers")),
        };
        axes.push((field, values));
    }
    let columns = axes.pop().expect("two axes");
    let rows = axes.pop().expect("two axes");
    if rows.0.partner() == Some(columns.0) {
        return Err(InputError::new(
            format!("report.damping_table.{}", columns.0),
            format!("given beside report.damping_table.{}", rows.0),
            "two parameters that are not one either-or pair",
        ));
    }
    let cells = rows.1.len().saturating_mul(columns.1.len());
    if cells > MAX_DAMPING_TABLE_CELLS {
        return Err(InputError::new(
            "report.damping_table",
            format!("{} × {} values", rows.1.len(), columns.1.len()),
            format!("at most {MAX_DAMPING_TABLE_CELLS} cells"),
        ));
    }
    // Every cell must be a design.
    let base = spec.scenario();
    for &r in &rows.1 {
        for &c in &columns.1 {
            let mut point = base;
            rows.0.set(&mut point, r);
            columns.0.set(&mut point, c);
            point.validate().map_err(|e| InputError {
                field: format!("report.damping_table: {}", e.field),
                ..e
            })?;
        }
    }
    Ok(Some([rows, columns]))
}

/// The scenario the trends vary: the others held as the reference paper
/// holds them, μ at a fixed F_s/F_c, F_s/F_c at a fixed μ, ζ as a ratio,
/// whatever form the file gives the design in.
fn trend_base(spec: &ProblemSpec, design: &Design) -> Scenario {
    let mut base = spec.scenario();
    for field in [Field::DampingRatio, Field::Mu, Field::StaticRatio] {
        field.set(&mut base, field.value_in(design, 0.0));
    }
    base
}

/// Points per trend when `report.samples` is not given.
const DEFAULT_SAMPLES: u32 = 101;

/// The `[report]` section, checked: what the guideline report computes. Built
/// once by [`ReportPlan::resolve`] (which `report` and `check` both call), so
/// that nothing is validated twice.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportPlan {
    /// Points per trend.
    pub samples: usize,
    /// Each parameter of [`trend_fields`] with the ends of its trend, in that order.
    pub ranges: [(Field, f64, f64); 4],
    /// The damping table's two parameters and their values.
    damping_table: Option<[TableAxis; 2]>,
}

impl ReportPlan {
    /// The problems of `section` that no design is needed to see: the samples
    /// and the parameters its ranges and table name (`check` lists them for a
    /// file whose design is bad).
    pub fn section_errors(section: &ReportSpec, units: Units) -> Vec<InputError> {
        let mut errors = Vec::new();
        if let Some(samples) = section.samples {
            if !(11..=1001).contains(&samples) {
                errors.push(InputError::new(
                    "report.samples",
                    samples,
                    "a whole number from 11 to 1001",
                ));
            }
        }
        let mut leaves = Vec::new();
        if let Some(table) = &section.range {
            dotted_leaves(table, "", &mut leaves);
        }
        for (path, _) in leaves {
            // A range of a parameter without a trend would be ignored.
            match Field::from_path(&path, "report.range") {
                Ok(field) if !trend_fields(units).contains(&field) => {
                    let trends: Vec<&str> = trend_fields(units).iter().map(|f| f.path()).collect();
                    errors.push(InputError::new(
                        format!("report.range.{path}"),
                        "not a trend parameter",
                        format!("one of {}", trends.join(", ")),
                    ));
                }
                Ok(_) => {}
                Err(e) => errors.push(e),
            }
        }
        errors
    }

    /// The plan of `spec`'s `[report]` for its validated `design`, or the first
    /// problem: [`ReportPlan::section_errors`], then each trend's ends and the
    /// damping table's cells as designs.
    pub fn resolve(spec: &ProblemSpec, design: &Design) -> Result<ReportPlan, InputError> {
        let section = spec.report.clone().unwrap_or_default();
        let fields = trend_fields(spec.units());
        if let Some(first) = ReportPlan::section_errors(&section, spec.units()).into_iter().next() {
            return Err(first);
        }
        let base = trend_base(spec, design);
        let mut ranges = fields.map(|field| (field, 0.0, 0.0));
        for (range, field) in ranges.iter_mut().zip(fields) {
            let (lo, hi) = report_range(spec, design, field)?;
            // A trend's ends must be designs (the constraints are bounds, so its inside is then too).
            for (key, value) in [("from", lo), ("to", hi)] {
                let mut point = base;
                field.set(&mut point, value);
                point.validate().map_err(|e| InputError {
                    field: if e.field == field.path() {
                        format!("report.range.{field}.{key}")
                    } else {
                        format!("report.range.{field}.{key}: {}", e.field)
                    },
                    ..e
                })?;
            }
            *range = (field, lo, hi);
        }
        Ok(ReportPlan {
            samples: section.samples.unwrap_or(DEFAULT_SAMPLES) as usize,
            ranges,
            damping_table: damping_table_axes(spec)?,
        })
    }
}

fn damping_table(axes: Option<[TableAxis; 2]>, advisor: &Advisor) -> Result<Option<DampingTable>, Error> {
    let Some([rows, columns]) = axes else {
        return Ok(None);
    };
    let worst_case_over = advisor
        .envelope
        .axes
        .iter()
        .filter(|axis| axis.field != rows.0 && axis.field != columns.0)
        .map(axis_text)
        .collect();
    let mut cells = Vec::new();
    for &r in &rows.1 {
        let mut row = Vec::new();
        for &c in &columns.1 {
            let mut a = advisor.clone();
            rows.0.set(&mut a.base, r);
            columns.0.set(&mut a.base, c);
            // The cell fixes its two parameters; the envelope must not vary them.
            a.envelope
                .axes
                .retain(|axis| axis.field != rows.0 && axis.field != columns.0);
            row.push(a.min_damping()?);
        }
        cells.push(row);
    }
    Ok(Some(DampingTable {
        rows,
        columns,
        cells,
        worst_case_over,
    }))
}

impl Guideline {
    /// Everything the guideline report of `spec` states (the problem validated first).
    pub fn compute(spec: &ProblemSpec) -> Result<Guideline, Error> {
        // Validated once: the design's own engine (numerical for Stribeck and
        // LuGre), and a time response of a size the series guard allows.
        let problem = spec.validate()?;
        let design = *problem.design();
        let plan = ReportPlan::resolve(spec, &design)?;
        let base = trend_base(spec, &design);
        problem.check_series_size()?;
        let metrics = problem.metrics()?;
        let response = problem.sample()?;
        let ranges = plan.ranges;
        let mut trends = Vec::new();
        for (field, lo, hi) in ranges {
            trends.push(Trend::compute(&base, field, lo, hi, plan.samples)?);
        }
        let [zeta, ratio, velocity, mu] = [0, 1, 2, 3].map(|i| &trends[i]);
        let advisor = Advisor::from_spec(spec)?;
        let min_damping = advisor.min_damping()?;
        let mut claims = vec![
            trend_claim(
                "Sticking time decreases as the damping ratio rises.",
                zeta,
                Direction::Falling,
                false,
            ),
            trend_claim(
                "Sticking time decreases linearly as the damping ratio rises.",
                zeta,
                Direction::Falling,
                true,
            ),
            frequency_claim(zeta),
            trend_claim(
                "Sticking time increases linearly with F_s/F_c.",
                ratio,
                Direction::Rising,
                true,
            ),
            trend_claim(
                "Sticking time decreases as the drive velocity rises.",
                velocity,
                Direction::Falling,
                false,
            ),
            trend_claim(
                match spec.units() {
                    Units::Linear => "Sticking time increases with the friction coefficient.",
                    // The trend is of the friction torque (`trend_fields`): say how it stands for μ.
                    Units::Rotary => {
                        "Sticking time increases with the friction coefficient (in rotary units its friction \
                         torque, at a fixed static to kinetic ratio)."
                    }
                },
                mu,
                Direction::Rising,
                false,
            ),
        ];
        if let Some(floor) = floor_and_jump(&base, zeta)? {
            claims[1].shows.push_str(&floor);
        }
        claims.push(Claim {
            claim: "Damping alone can remove stick-slip when nothing else may change.",
            shows: match min_damping.status {
                AdviceStatus::Optimal => format!(
                    "a damping ratio above {} (c = {} N·s/m) removes stick-slip{}{}",
                    n(min_damping.damping_ratio),
                    n(min_damping.damping),
                    if min_damping.criterion == crate::problem::spec::Criterion::SteadySliding {
                        " and leaves steady sliding stable"
                    } else {
                        ""
                    },
                    if advisor.envelope.axes.is_empty() {
                        String::new()
                    } else {
                        format!(
                            " over the whole envelope (checked at {} points)",
                            min_damping.checked.points
                        )
                    }
                ),
                AdviceStatus::Unverified => format!(
                    "the least damping found (ζ = {}) failed its check over the envelope",
                    n(min_damping.damping_ratio)
                ),
                _ if min_damping.criterion == crate::problem::spec::Criterion::SteadySliding => format!(
                    "no damping ratio up to {} both removes stick-slip and makes steady sliding stable",
                    n(advisor.max_damping_ratio)
                ),
                _ => format!(
                    "no damping ratio up to {} removes stick-slip",
                    n(advisor.max_damping_ratio)
                ),
            },
            verdict: if min_damping.status == AdviceStatus::Optimal {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            },
            slope: None,
            r_squared: None,
            stops_at: Some(min_damping.damping_ratio),
        });
        let damping_table = damping_table(plan.damping_table, &advisor)?;
        let risk = RiskSection::compute(spec)?;
        let axis = |field: Field| {
            let (_, lo, hi) = *ranges.iter().find(|(f, _, _)| *f == field).expect("a trend field");
            AxisRange {
                field,
                lo,
                hi,
                log: false,
            }
        };
        let maps = [Field::StaticRatio, Field::DriveVelocity, trend_fields(spec.units())[3]]
            .map(|f| boundary_2d(&base, axis(f), axis(Field::DampingRatio), advisor.target))
            .into_iter()
            .collect();
        let beta = chart_friction_drop(&design)?;
        let critical = critical_damping_ratio(beta)?;
        let chart = universal_chart((1.5 * beta).max(3.0), 301)?;
        let own_vary = spec.design.as_ref().is_some_and(|d| !d.vary.is_empty());
        // Recommendations need room: at the file's margin if it states one, else at
        // RECOMMENDATION_MARGIN, never on the boundary itself.
        let mut recommend = spec.clone();
        let section = recommend.design.get_or_insert_with(AdvisorSpec::default);
        let margin_is_default = section.margin.is_none();
        let recommendation_margin = *section.margin.get_or_insert(RECOMMENDATION_MARGIN);
        if !own_vary {
            // What a designer can change, each free within a range around its value, at the same cost
            // per relative change; friction properties only if the file's [[design.vary]] declares them.
            for field in DESIGNER_FIELDS {
                let value = field.value_in(&design, 0.0);
                if value > 0.0 && !advisor.envelope.contains(field) {
                    let (lo, hi) = match ranges.iter().find(|(f, _, _)| *f == field) {
                        Some(&(_, lo, hi)) => (lo, hi),
                        None => (value / 3.0, value * 3.0),
                    };
                    section.vary.push(VarySpec {
                        param: field.path().to_string(),
                        min: lo.max(value * 1e-3).min(value),
                        max: hi.max(value),
                        cost: Some(1.0),
                        cost_model: None,
                    });
                }
            }
        }
        let recommender = Advisor::from_spec(&recommend)?;
        let (recommendations, recommendation_costs) = (recommender.design()?, cost_models(&recommender));
        let envelope_text = advisor.envelope.axes.iter().map(axis_text).collect();
        Ok(Guideline {
            title: spec
                .title
                .clone()
                .unwrap_or_else(|| "Stick-slip guideline report".to_string()),
            design,
            metrics,
            response,
            trends,
            claims,
            min_damping,
            damping_table,
            maps,
            beta,
            critical_damping_ratio: critical,
            chart,
            recommendations,
            own_vary,
            margin_target: advisor.target,
            recommendation_margin,
            margin_is_default,
            envelope_text,
            method: *problem.method(),
            recommendation_costs,
            risk,
        })
    }
}
