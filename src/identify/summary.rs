//! Identification from a summary of the cycle: two unknowns solved exactly from
//! the measured period `T` and sticking time `t_st` by root finding on the
//! exact engine.
//!
//! **Why two.** The steady cycle of the stiction model starts every slip from
//! rest at `F_e = F_s`, so (see `engine::exact`) the slip is the free
//! oscillator `e = v − u` from `e(0) = −u`, `ė(0) = (F_s − F_c)/m`, and the
//! stick lasts `(F_s − F_e)/(k u)` with `F_e = F_c + m ė` at the stick. In
//! units of `1/ω` both durations depend only on the damping ratio `ζ` and the
//! drop `β = (F_s − F_c)/(u √(k m))`: with `m`, `k`, `u` known, the two
//! measured times fix `ζ` and `β`, that is `c` and `F_s − F_c`. `F_c` itself
//! does not enter the cycle's times (nor its velocities), so it stays as
//! given. The default unknowns are therefore `friction.static_force` and
//! `system.damping`; `identify.fit` may name any two others.
//!
//! **How.** A nested 1-D solve. For a value of the second unknown, the first is
//! found where the sticking fraction `t_st/T` of the design's steady cycle
//! equals the measured one (for the defaults: for fixed ζ the fraction is a
//! function of the drop alone, rising from its value at the onset of
//! stick-slip towards 1 as the drop grows); the outer solve then finds the
//! second unknown where the period matches. Both scan their parameter's range
//! for brackets (a point without stick-slip has no cycle; the edge of the
//! stick-slip region is located by bisection, so no bracket next to it is
//! lost) and refine them by Brent's method. With several solutions the one
//! nearest the starting values is taken and the answer says so.
//!
//! **Check.** The identified problem is simulated again (`metrics_of`): the
//! `rms_residual` of `period` and `sticking_time` is the identified design's
//! value minus the measured one. A measured `peak_velocity` is a third number
//! that the two unknowns already fix: it is checked, not fitted (its residual
//! is reported too, and a mismatch above 5 % makes the answer `poor_fit`, named
//! in `reason`).

use std::cell::Cell;

use crate::engine::exact::Motion;
use crate::error::{Error, InputError};
use crate::identify::answer::{metrics_of, FitStatus, Identification, SignalResidual};
use crate::identify::parameters::Parameters;
use crate::model::friction::FrictionModel;
use crate::numerics::format::format_significant;
use crate::numerics::least_squares::{conditioning, jacobian, Residuals, Setup};
use crate::numerics::roots::{brent_root, least_meeting, Failure};
use crate::problem::measurement::CycleSummary;
use crate::problem::spec::ProblemSpec;

/// What a summary solves for when `identify.fit` is absent.
pub const SUMMARY_FIT: [&str; 2] = ["friction.static_force", "system.damping"];

/// Points of each scan of a parameter's range.
const SCAN_POINTS: usize = 120;

/// A residual this small (relative) is a root to rounding.
const ZERO: f64 = 1e-12;

/// A peak velocity this far (relative) from the identified design's is named in `reason`.
const PEAK_VELOCITY_TOLERANCE: f64 = 0.05;

/// Above this condition number of the (period, sticking time) Jacobian the two
/// unknowns are not both determined by the summary.
const CONDITION_LIMIT: f64 = 1e8;

/// The steady cycle of the design at `values` as `(period, sticking_time)`;
/// `None` for an invalid design or one without stick-slip.
fn cycle(parameters: &Parameters, values: &[f64], count: &Cell<u64>) -> Option<(f64, f64)> {
    count.set(count.get() + 1);
    let design = parameters.design_with(values).ok()?;
    let cycle = Motion::new(&design).ok()?.steady_cycle()?;
    let period = cycle.period();
    (period.is_finite() && period > 0.0).then_some((period, cycle.sticking_time))
}

/// The sample points of parameter `i`'s range: its lower bound (when finite)
/// and a log-spaced scan up to its upper bound, or up to 1000 times its
/// typical size when unbounded.
fn range_points(parameters: &Parameters, i: usize) -> Vec<f64> {
    let (lo, up) = (parameters.lower()[i], parameters.upper()[i]);
    let size = parameters.start()[i].abs().max(parameters.scale()[i]);
    let hi = if up.is_finite() { up } else { size * 1e3 };
    let from = if lo > 0.0 { lo } else { (size * 1e-3).min(hi * 1e-6) };
    let mut points = Vec::with_capacity(SCAN_POINTS + 1);
    if lo.is_finite() && lo < from {
        points.push(lo);
    }
    let (a, b) = (from.ln(), hi.ln());
    for k in 0..SCAN_POINTS {
        let x = (a + (b - a) * k as f64 / (SCAN_POINTS - 1) as f64).exp();
        if points.last().is_none_or(|&p| x > p) {
            points.push(x);
        }
    }
    points
}

/// Every root of `f` over `points`, where `f` is `None` outside its domain:
/// sign changes between neighbours are refined by Brent's method, and an edge
/// of the domain between neighbours is located by bisection first, so that a
/// root between the edge and the next point is bracketed too.
fn roots_of(f: &dyn Fn(f64) -> Option<f64>, points: &[f64]) -> Result<Vec<f64>, Error> {
    let mut samples: Vec<(f64, Option<f64>)> = Vec::with_capacity(points.len() + 8);
    let mut previous: Option<(f64, Option<f64>)> = None;
    for &x in points {
        let value = f(x);
        if let Some((x0, v0)) = previous {
            if v0.is_some() != value.is_some() {
                // The edge of the domain: the least point inside (or the last one).
                let inside_at_hi = value.is_some();
                let edge = if inside_at_hi {
                    least_meeting(|t| Ok::<_, Error>(f(t).is_some()), x0, x)?
                } else {
                    let last = least_meeting(|t| Ok::<_, Error>(f(t).is_none()), x0, x)?;
                    // The largest point still inside, just below the first point outside.
                    let mut t = last;
                    for _ in 0..64 {
                        t = x0 + (t - x0) * (1.0 - 1e-12);
                        if f(t).is_some() {
                            break;
                        }
                    }
                    t
                };
                if let Some(v) = f(edge) {
                    if edge > x0 && edge < x {
                        samples.push((edge, Some(v)));
                    }
                }
            }
        }
        samples.push((x, value));
        previous = Some((x, value));
    }
    // A sample on a root (to rounding) is one; a root at an end of the range
    // (a damping of 0) has no bracket.
    let on_root = |v: Option<f64>| v.is_some_and(|v| v.abs() <= ZERO);
    let mut roots: Vec<f64> = samples.iter().filter(|(_, v)| on_root(*v)).map(|(x, _)| *x).collect();
    for pair in samples.windows(2) {
        let ((x0, v0), (x1, v1)) = (pair[0], pair[1]);
        let (Some(v0), Some(v1)) = (v0, v1) else { continue };
        if on_root(Some(v0)) || on_root(Some(v1)) || v0.signum() == v1.signum() {
            continue;
        }
        let g = |t: f64| f(t).ok_or_else(|| Error::from(Failure(format!("no cycle at {t}"))));
        if let Ok(root) = brent_root(g, x0, x1) {
            roots.push(root);
        }
    }
    Ok(roots)
}

/// The root nearest `target` on a log scale (values > 0) or a linear one.
fn nearest(roots: &[f64], target: f64, scale: f64) -> Option<f64> {
    let distance = |x: f64| {
        if x > 0.0 && target > 0.0 {
            (x / target).ln().abs()
        } else {
            (x - target).abs() / scale
        }
    };
    roots
        .iter()
        .copied()
        .min_by(|a, b| distance(*a).total_cmp(&distance(*b)))
}

/// What the scans saw, for an error that says what is achievable.
#[derive(Debug, Default)]
struct Seen {
    fraction: Option<(f64, f64)>,
    period: Option<(f64, f64)>,
}

fn widen(range: &mut Option<(f64, f64)>, x: f64) {
    *range = Some(match *range {
        Some((lo, hi)) => (lo.min(x), hi.max(x)),
        None => (x, x),
    });
}

/// The residuals `(T − T_measured)/T_measured`, `(t_st − t_measured)/T_measured`
/// of the two unknowns, for the Jacobian at the solution.
struct CycleResiduals<'a> {
    parameters: &'a Parameters,
    summary: &'a CycleSummary,
    count: &'a Cell<u64>,
}

impl Residuals for CycleResiduals<'_> {
    type Error = Error;
    fn residuals(&self, p: &[f64]) -> Result<Option<Vec<f64>>, Error> {
        let m = self.summary;
        Ok(cycle(self.parameters, p, self.count)
            .map(|(t, s)| vec![(t - m.period) / m.period, (s - m.sticking_time) / m.period]))
    }
}

/// Solve the summary's two unknowns.
pub(crate) fn identify_summary(spec: &ProblemSpec, summary: &CycleSummary) -> Result<Identification, Error> {
    let model = spec.friction.model.unwrap_or_default();
    if model != FrictionModel::Stiction {
        return Err(InputError::new(
            "friction.model",
            model.name(),
            "\"stiction\" for a summary of the cycle (period, sticking_time), which is solved on the exact engine; \
             identify a stribeck or lugre model from a time record or a friction curve",
        )
        .into());
    }
    let (period, sticking) = (summary.period, summary.sticking_time);
    if sticking >= period {
        return Err(InputError::new(
            "measurement.sticking_time",
            format_significant(sticking, 6),
            format!(
                "a time < measurement.period = {} s: the sticking time is part of the period, and every stiction cycle slips for a while",
                format_significant(period, 6)
            ),
        )
        .into());
    }
    let parameters = Parameters::of(spec, &SUMMARY_FIT)?;
    if parameters.paths().len() != 2 {
        return Err(InputError::new(
            "identify.fit",
            format!("[{}]", parameters.paths().join(", ")),
            format!(
                "exactly two parameter paths (default {}): a summary gives two numbers, period and sticking_time \
                 (a peak_velocity is checked, not fitted)",
                SUMMARY_FIT.join(" and ")
            ),
        )
        .into());
    }
    let paths = parameters.paths().to_vec();
    let start = parameters.start().to_vec();
    let count = Cell::new(0u64);
    let fraction = sticking / period;
    let seen = std::cell::RefCell::new(Seen::default());
    let inner_points = range_points(&parameters, 0);
    let outer_points = range_points(&parameters, 1);

    // Inner: the first unknown at which the sticking fraction matches, for a value of the second.
    let inner = |b: f64| -> Result<Option<f64>, Error> {
        let f = |a: f64| {
            let (t, s) = cycle(&parameters, &[a, b], &count)?;
            widen(&mut seen.borrow_mut().fraction, s / t);
            Some(s / t - fraction)
        };
        let roots = roots_of(&f, &inner_points)?;
        Ok(nearest(&roots, start[0], parameters.scale()[0]))
    };
    // Outer: the period at the inner solution, minus the measured one.
    let outer = |b: f64| -> Option<f64> {
        let a = inner(b).ok()??;
        let (t, _) = cycle(&parameters, &[a, b], &count)?;
        widen(&mut seen.borrow_mut().period, t);
        Some(t / period - 1.0)
    };
    let mut solutions: Vec<[f64; 2]> = Vec::new();
    for b in roots_of(&outer, &outer_points)? {
        let Some(a) = inner(b)? else { continue };
        // A jump between branches of the inner solution is no root: check the cycle.
        if let Some((t, s)) = cycle(&parameters, &[a, b], &count) {
            if (t - period).abs() <= 1e-8 * period && (s - sticking).abs() <= 1e-8 * period {
                solutions.push([a, b]);
            }
        }
    }
    let Some(solution) = nearest_solution(&solutions, &start, parameters.scale()) else {
        return Err(inconsistent(summary, &paths, &parameters, &seen.into_inner()).into());
    };

    let identified = parameters.problem_with(&solution)?;
    let setup = Setup {
        start: solution.to_vec(),
        lower: parameters.lower().to_vec(),
        upper: parameters.upper().to_vec(),
        scale: parameters.scale().to_vec(),
        max_iterations: 1,
    };
    let problem = CycleResiduals {
        parameters: &parameters,
        summary,
        count: &count,
    };
    let at = problem.residuals(&solution)?.unwrap_or_default();
    let condition = jacobian(&problem, &solution, &at, &setup, true)?
        .map(|j| conditioning(&j).condition)
        .unwrap_or(f64::INFINITY);
    let mut notes = Vec::new();
    let mut status = FitStatus::Converged;
    // On a bound (a damping of 0) the cycle's first derivatives may vanish
    // while the solution is still unique: the scans found it, the check holds.
    let on_bound = (0..2).any(|i| solution[i] <= parameters.lower()[i] || solution[i] >= parameters.upper()[i]);
    if (condition.is_nan() || condition > CONDITION_LIMIT) && !on_bound {
        status = FitStatus::NotIdentifiable;
        notes.push(format!(
            "the period and the sticking time do not determine {} and {} separately (condition number {}); \
             only a combination of them is fixed",
            paths[0],
            paths[1],
            format_significant(condition, 3)
        ));
    }
    if solutions.len() > 1 {
        notes.push(format!(
            "{} designs give this period and sticking time; the one nearest the starting values is reported",
            solutions.len()
        ));
    }
    let (metrics, margin) = metrics_of(&identified)?;
    let mut rms_residual = vec![
        SignalResidual {
            signal: "period".into(),
            rms: (metrics.period.unwrap_or(f64::NAN) - period).abs(),
            unit: "s",
        },
        SignalResidual {
            signal: "sticking_time".into(),
            rms: (metrics.sticking_time.unwrap_or(f64::NAN) - sticking).abs(),
            unit: "s",
        },
    ];
    if let Some(measured) = summary.peak_velocity {
        let predicted = metrics.peak_velocity.unwrap_or(f64::NAN);
        rms_residual.push(SignalResidual {
            signal: "peak_velocity".into(),
            rms: (predicted - measured).abs(),
            unit: "m/s",
        });
        let off = (predicted - measured).abs();
        if off.is_nan() || off > PEAK_VELOCITY_TOLERANCE * measured {
            // Two numbers fix the design; a third that it does not have is not reproduced.
            if status == FitStatus::Converged {
                status = FitStatus::PoorFit;
            }
            notes.push(format!(
                "measurement.peak_velocity = {} m/s, but the design with this period and sticking time peaks at {} m/s: \
                 the three numbers are not of one stiction design with these m, k, u (F_c does not enter the cycle, so \
                 nothing can take up the difference)",
                format_significant(measured, 6),
                format_significant(predicted, 6)
            ));
        }
    }
    let not_identifiable = status == FitStatus::NotIdentifiable;
    Ok(Identification {
        kind: "summary",
        status,
        reason: (!notes.is_empty()).then(|| notes.join("; ")),
        parameters: paths.iter().cloned().zip(solution).collect(),
        standard_errors: Vec::new(),
        correlation: Vec::new(),
        rms_residual,
        time_offset: None,
        initial_spring_force: None,
        cycles_used: None,
        iterations: count.get(),
        sliding_stability_margin: None,
        sides: Vec::new(),
        identified,
        metrics: (!not_identifiable).then_some(metrics),
        velocity_margin: (!not_identifiable).then_some(margin),
        delimiter: None,
        quality: None,
    })
}

fn nearest_solution(solutions: &[[f64; 2]], start: &[f64], scale: &[f64]) -> Option<[f64; 2]> {
    let distance = |s: &[f64; 2]| -> f64 {
        (0..2)
            .map(|i| ((s[i] - start[i]) / start[i].abs().max(scale[i])).powi(2))
            .sum()
    };
    solutions
        .iter()
        .copied()
        .min_by(|a, b| distance(a).total_cmp(&distance(b)))
}

/// The error for a summary no stiction design (over the scanned ranges) produces.
fn inconsistent(summary: &CycleSummary, paths: &[String], parameters: &Parameters, seen: &Seen) -> InputError {
    let range = |i: usize| {
        let points = range_points(parameters, i);
        format!(
            "{} in [{}, {}]",
            paths[i],
            format_significant(points[0], 4),
            format_significant(points[points.len() - 1], 4)
        )
    };
    let over = format!("over {} and {}", range(0), range(1));
    let (period, sticking) = (summary.period, summary.sticking_time);
    let fraction = sticking / period;
    let reached = |r: Option<(f64, f64)>| r.is_some_and(|(lo, hi)| lo <= fraction && fraction <= hi);
    match (seen.fraction, seen.period) {
        (Some(_), Some((lo, hi))) if reached(seen.fraction) => InputError::new(
            "measurement.period",
            format_significant(period, 6),
            format!(
                "a period that a stiction design with sticking fraction {} (sticking_time {} s / period) has: \
                 between {} and {} s {over}, the other parameters as given",
                format_significant(fraction, 4),
                format_significant(sticking, 6),
                format_significant(lo, 4),
                format_significant(hi, 4)
            ),
        ),
        (Some((lo, hi)), _) => InputError::new(
            "measurement.sticking_time",
            format_significant(sticking, 6),
            format!(
                "a sticking time that a stiction design with period {} s can have: the sticking fraction \
                 (sticking_time/period) is between {} and {} {over}, i.e. a sticking time between {} and {} s",
                format_significant(period, 6),
                format_significant(lo, 4),
                format_significant(hi, 4),
                format_significant(lo * period, 4),
                format_significant(hi * period, 4)
            ),
        ),
        (None, _) => InputError::new(
            "measurement.period",
            format_significant(period, 6),
            format!(
                "a cycle of a stiction design, but no design {over} (the other parameters as given) sticks and slips at all"
            ),
        ),
    }
}
