//! Renderers of the design advisor's answers: tables, JSON, CSV.

use serde_json::{json, Map, Value};

use crate::model::units::Units;
use crate::problem::fields::Field;
use crate::problem::spec::Criterion;
use crate::query::advisor::design::{Change, DesignAnswer};
use crate::query::advisor::min_damping::MinDamping;
use crate::query::advisor::sticking::{Branch, Sticking};
use crate::query::advisor::{AdviceStatus, Checked, DesignObjective};
use crate::query::envelope::WorstPoint;
use crate::query::safe_region::AxisRange;
use crate::report::{format_significant, metrics_json_value, table::metrics_lines, CSV_DIGITS};

/// The changes that change something (a vary left at its start is no change),
/// and the parameters left as they were.
fn split_changes(answer: &DesignAnswer) -> (Vec<&Change>, Vec<&Change>) {
    answer.changes.iter().partition(|c| c.new != c.old)
}

/// The line naming the varied parameters left unchanged, with their exact values.
fn unchanged_text(unchanged: &[&Change]) -> String {
    if unchanged.is_empty() {
        return String::new();
    }
    let list: Vec<String> = unchanged
        .iter()
        .map(|c| format!("{} = {}", c.param, format_significant(c.old, CSV_DIGITS)))
        .collect();
    format!("  (unchanged: {})\n", list.join(", "))
}

fn status_name(status: AdviceStatus) -> &'static str {
    match status {
        AdviceStatus::Optimal => "optimal",
        AdviceStatus::Infeasible => "infeasible",
        AdviceStatus::MaxIterations => "max_iterations",
        AdviceStatus::Unverified => "unverified",
        AdviceStatus::LeastBad => "least_bad",
    }
}

/// The requirement a design answer was searched for, by name: the margin
/// criterion, `max_sticking_time`, or `least_sticking_time` (the objective).
fn requirement_name(answer: &DesignAnswer) -> &'static str {
    match answer.required_margin {
        Some(_) => answer.criterion.name(),
        None if answer.sticking.as_ref().is_some_and(|s| s.limit.is_some()) => "max_sticking_time",
        None => "least_sticking_time",
    }
}

/// The requirement a min-damping answer was searched for: `max_sticking_time`
/// where the problem sets a limit, else the margin criterion.
fn min_damping_criterion(answer: &MinDamping) -> &'static str {
    if answer.sticking.as_ref().is_some_and(|s| s.limit.is_some()) {
        "max_sticking_time"
    } else {
        answer.criterion.name()
    }
}

/// "required ≥ 0.1" to `digits` digits, or "required > 0" where any margin above 0 will do.
fn required_text(target: f64, digits: usize) -> String {
    if target == 0.0 {
        "required > 0".to_string()
    } else {
        format!("required ≥ {}", format_significant(target, digits))
    }
}

/// The first line of a design table after its status and cost: the measure of
/// the requirement the answer was searched for, against what was asked.
fn requirement_text(answer: &DesignAnswer, asked_margin: f64) -> String {
    let n = |x: f64| format_significant(x, 6);
    let margin = format!("worst-case margin {}", n(answer.margin));
    match (answer.required_margin, &answer.sticking) {
        (Some(target), _) if answer.objective == DesignObjective::StickingTime => {
            let note = if asked_margin > target {
                format!(
                    " (the margin {} asked for is out of reach within the budget; the sticking-time objective \
                     takes the cheapest design free of stick-slip)",
                    n(asked_margin)
                )
            } else {
                format!(" ({})", required_text(target, 6))
            };
            format!("worst-case sticking time 0 s, {margin}{note}")
        }
        (Some(target), _) => format!("{margin} ({})", required_text(target, 6)),
        (None, Some(s)) => match s.limit {
            Some(limit) => format!(
                "worst-case sticking time {} s (required ≤ {} s, or no stick-slip), {margin}",
                n(s.sticking_time),
                n(limit)
            ),
            None => format!(
                "worst-case sticking time {} s (the least found), {margin}",
                n(s.sticking_time)
            ),
        },
        (None, None) => margin,
    }
}

/// How an answer was checked, for a table.
fn checked_text(checked: &Checked) -> String {
    match checked.points {
        0 => "not checked (no answer to check)".to_string(),
        1 => "re-evaluated at the operating point".to_string(),
        n => format!(
            "re-evaluated at {n} points of the envelope{}",
            if checked.rounds > 1 {
                format!(" ({} search rounds)", checked.rounds)
            } else {
                String::new()
            }
        ),
    }
}

/// What damping alone can and cannot do to a stick, said once for every answer.
pub const FLOOR_NOTE: &str = "damping alone cannot shorten a stick below ΔF/(k u) = (F_s − F_c)/(k u): as the damping \
     ratio rises the stick shortens towards it and then vanishes at the stick-slip boundary; only the drive \
     velocity, the stiffness and the friction drop move the floor";

/// The sticking time of an answer as JSON.
fn sticking_json(sticking: Option<&Sticking>) -> Value {
    let Some(s) = sticking else { return Value::Null };
    json!({
        "max_sticking_time": s.limit,
        "sticking_time": s.sticking_time,
        "branch": s.branch.name(),
        "floor": s.floor,
        "below_floor": s.below_floor,
        "worst_point": worst_point_values_json(&s.worst_point),
        "samples": s.samples,
        "note": FLOOR_NOTE,
    })
}

/// Whether the floor ΔF/(k u) bears on the answer: a sticking-time limit was asked
/// for, or stick-slip remains. A design free of it everywhere, asked for no limit,
/// has no stick for the floor to bound.
fn floor_informs(s: &Sticking) -> bool {
    s.limit.is_some() || s.branch != Branch::NoStickSlip
}

/// The sticking time of an answer as lines of a table, with its floor where the
/// floor informs the answer, and what the floor means when `explain_floor`.
fn sticking_text(s: &Sticking, explain_floor: bool) -> String {
    let n = |x: f64| format_significant(x, 6);
    let mut out = match s.branch {
        Branch::NoStickSlip => "sticking time  0 s: no stick-slip anywhere over the envelope".to_string(),
        Branch::Tolerable => format!(
            "sticking time  {} s at most (tolerable: limit {} s), longest at {}",
            n(s.sticking_time),
            n(s.limit.unwrap_or(f64::NAN)),
            worst_point_text(&s.worst_point)
        ),
        Branch::TooLong => format!(
            "sticking time  {} s, longer than the limit {} s, at {}",
            n(s.sticking_time),
            n(s.limit.unwrap_or(f64::NAN)),
            worst_point_text(&s.worst_point)
        ),
        Branch::StickSlip => format!(
            "sticking time  {} s at most, longest at {}",
            n(s.sticking_time),
            worst_point_text(&s.worst_point)
        ),
    };
    out.push('\n');
    if !floor_informs(s) {
        return out;
    }
    out.push_str(&format!(
        "  floor          ΔF/(k u) = {} s at {}{}{}\n",
        n(s.floor),
        if s.branch == Branch::NoStickSlip {
            "the point of lowest margin, "
        } else {
            ""
        },
        worst_point_text(&s.worst_point),
        if explain_floor {
            ":\n                 damping alone cannot shorten a stick below it (only the drive velocity, the\n                 \
             stiffness and the friction drop move it); at the stick-slip boundary the stick\n                 \
             jumps from it to 0"
        } else {
            ""
        },
    ));
    if s.below_floor {
        out.push_str(&format!(
            "  the limit {} s is below that floor: no damping makes the stick that short, so the requirement is met\n  \
             only by removing stick-slip (the no-stick boundary)\n",
            n(s.limit.unwrap_or(f64::NAN))
        ));
    }
    out
}

fn checked_json(checked: &Checked) -> Value {
    json!({"points": checked.points, "rounds": checked.rounds})
}

/// The worst point's lines beyond its margin: the steady-sliding mode, and a
/// warning where an oscillation lasts although the block no longer sticks.
fn mode_text(worst: &WorstPoint, criterion: Criterion) -> String {
    let remedy = match criterion {
        // The criterion in use already asks for stable sliding: it is what is not met.
        Criterion::SteadySliding => "(design.criterion = \"steady_sliding\", in use, is not met there)",
        Criterion::NoSticking => "(design.criterion = \"steady_sliding\" removes it too)",
    };
    match worst.mode_damping {
        Some(z) if z > 0.0 => format!(
            "  sliding mode   damping ratio {} of steady sliding there (stable)\n",
            format_significant(z, 7)
        ),
        Some(z) => format!(
            "  sliding mode   damping ratio {} of steady sliding there (unstable: a lasting oscillation)\n  \
             warning        steady sliding is unstable there: even without sticking, a friction-induced\n                 \
             oscillation lasts {remedy}\n",
            format_significant(z, 7)
        ),
        None => String::new(),
    }
}

/// Whether the damping coefficient of a ratio held over an envelope that
/// varies the mass or stiffness is a value at the nominal point only.
fn coefficient_is_nominal(answer: &MinDamping) -> bool {
    answer.held == Field::DampingRatio
        && answer
            .worst_point
            .values
            .iter()
            .any(|(f, _)| matches!(f, Field::Mass | Field::Stiffness))
}

/// The worst point's parameters, and its sliding mode's damping where the criterion uses it.
fn worst_point_json(worst: &WorstPoint) -> Value {
    let mut point = worst_point_values_json(worst);
    if let (Some(z), Value::Object(map)) = (worst.mode_damping, &mut point) {
        map.insert("sliding_mode_damping".into(), json!(z));
    }
    point
}

fn worst_point_values_json(worst: &WorstPoint) -> Value {
    Value::Object(
        worst
            .values
            .iter()
            .map(|(f, v)| (f.path().to_string(), json!(v)))
            .collect::<Map<_, _>>(),
    )
}

fn worst_point_text(worst: &WorstPoint) -> String {
    if worst.values.is_empty() {
        return "the nominal operating point (no envelope)".to_string();
    }
    worst
        .values
        .iter()
        .map(|(f, v)| format!("{} = {}", f.path(), format_significant(*v, 7)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What would help an infeasible min-damping: the margin reached at the
/// bound, where it is lowest, and the bound that would do (or that none does).
fn infeasible_hint(answer: &MinDamping, target: f64) -> String {
    let n = |x: f64| format_significant(x, 7);
    let mut out = format!(
        "what would help: at design.max_damping_ratio = {} the worst-case margin is {} ({}{}),\n  \
         lowest at {}\n",
        n(answer.max_damping_ratio),
        n(answer.margin),
        required_text(target, 7),
        if answer.criterion == Criterion::SteadySliding {
            ", with stable steady sliding"
        } else {
            ""
        },
        worst_point_text(&answer.worst_point),
    );
    out.push_str(&match answer.would_meet_at {
        Some(z) => {
            // Shown to 7 digits, rounded up: a bound of the value shown still reaches it.
            let mut shown = n(z);
            if shown.parse::<f64>().is_ok_and(|s| s < z) {
                shown = n(z * (1.0 + 1e-6));
            }
            format!(
                "  raise design.max_damping_ratio to at least {shown} (--set design.max_damping_ratio={shown}):\n  \
                 the same search meets the requirement there; run min-damping again for a checked answer\n"
            )
        }
        None if answer.would_meet_searched => format!(
            "  no damping ratio up to {} meets it: lower the required margin (design.margin) or narrow the\n  \
             envelope where it is lowest\n",
            n(crate::query::advisor::min_damping::HINT_DAMPING_RATIO.max(answer.max_damping_ratio))
        ),
        // The numerical engine's search past the bound would cost a query of its own.
        None => "  raise design.max_damping_ratio (--set design.max_damping_ratio=…), lower the required margin\n  \
                 (design.margin) or narrow the envelope where it is lowest\n"
            .to_string(),
    });
    out
}

/// A min-damping answer as pretty JSON, with `"units"` for a problem in rotary `units`.
pub fn min_damping_json(answer: &MinDamping, units: Units) -> String {
    let mut value = json!({
        "status": status_name(answer.status),
        "criterion": min_damping_criterion(answer),
        "checked": checked_json(&answer.checked),
        "damping_ratio": answer.damping_ratio,
        "damping": answer.damping,
        "held": answer.held.path(),
        "damping_at_nominal_only": coefficient_is_nominal(answer),
        "margin": answer.margin,
        "worst_point": worst_point_json(&answer.worst_point),
        "max_damping_ratio": answer.max_damping_ratio,
        "would_meet_at_damping_ratio": answer.would_meet_at,
        "would_meet_searched": answer.would_meet_searched,
        "sticking": sticking_json(answer.sticking.as_ref()),
    });
    crate::report::name_units(&mut value, units);
    serde_json::to_string_pretty(&value).expect("plain values") + "\n"
}

/// A min-damping answer as a table for a terminal, against the required margin `target`.
pub fn min_damping_table(answer: &MinDamping, target: f64) -> String {
    let steady = answer.criterion == Criterion::SteadySliding;
    let limit = answer
        .sticking
        .as_ref()
        .and_then(|s| s.limit.map(|l| (l, s.branch, s.below_floor)));
    let verdict = match answer.status {
        AdviceStatus::Optimal if limit.is_some_and(|(_, b, _)| b == Branch::Tolerable) => format!(
            "least damping with every steady stick at most {} s (tolerable stick-slip)",
            format_significant(limit.map_or(f64::NAN, |l| l.0), 6)
        ),
        AdviceStatus::Optimal if limit.is_some_and(|(_, _, below)| below) => format!(
            "the sticking-time limit {} s is below the floor ΔF/(k u), so only removal meets it;\n\
             stick-slip vanishes for any damping above",
            format_significant(limit.map_or(f64::NAN, |l| l.0), 6)
        ),
        AdviceStatus::Optimal if limit.is_some() => format!(
            "least damping meeting the sticking-time limit {} s: stick-slip vanishes for any damping above",
            format_significant(limit.map_or(f64::NAN, |l| l.0), 6)
        ),
        AdviceStatus::Optimal if target == 0.0 && steady => {
            "stick-slip vanishes and steady sliding is stable for any damping above".to_string()
        }
        AdviceStatus::Optimal if target == 0.0 => "stick-slip vanishes for any damping above".to_string(),
        AdviceStatus::Optimal => format!(
            "least damping with a velocity margin ≥ {}{}",
            format_significant(target, 6),
            if steady { " and stable steady sliding" } else { "" }
        ),
        AdviceStatus::Infeasible | AdviceStatus::LeastBad => {
            "no damping within the bound meets the requirement; at the bound".to_string()
        }
        AdviceStatus::MaxIterations => "search stopped at its iteration limit at".to_string(),
        AdviceStatus::Unverified => {
            "UNVERIFIED: the search's answer misses the requirement at the worst point below".to_string()
        }
    };
    format!(
        "{verdict}:\n  damping_ratio  {}\n  damping        {} N·s/m{}\n  margin         {}\n  worst point    {}\n{}  criterion      {}\n  checked        {}\n{}",
        format_significant(answer.damping_ratio, 10),
        format_significant(answer.damping, 10),
        if coefficient_is_nominal(answer) {
            " at the nominal mass and stiffness only\n                 (the damping ratio is what holds over the envelope)"
        } else {
            ""
        },
        format_significant(answer.margin, 7)
            + if min_damping_criterion(answer) == "max_sticking_time" {
                " (informative: the sticking-time limit is the requirement)"
            } else {
                ""
            },
        worst_point_text(&answer.worst_point),
        mode_text(&answer.worst_point, answer.criterion),
        min_damping_criterion(answer),
        checked_text(&answer.checked),
        if answer.status == AdviceStatus::Infeasible {
            infeasible_hint(answer, target)
        } else {
            String::new()
        },
    ) + &answer
        .sticking
        .as_ref()
        .map_or(String::new(), |s| format!("  {}", sticking_text(s, true)))
}

/// A min-damping answer as CSV: a header and one row.
pub fn min_damping_csv(answer: &MinDamping) -> String {
    let mut header = vec![
        "status".to_string(),
        "damping_ratio".into(),
        "damping".into(),
        "margin".into(),
    ];
    let mut row = vec![
        status_name(answer.status).to_string(),
        format_significant(answer.damping_ratio, CSV_DIGITS),
        format_significant(answer.damping, CSV_DIGITS),
        format_significant(answer.margin, CSV_DIGITS),
    ];
    for (f, v) in &answer.worst_point.values {
        header.push(format!("worst.{}", f.path()));
        row.push(format_significant(*v, CSV_DIGITS));
    }
    if let Some(z) = answer.worst_point.mode_damping {
        header.push("worst.sliding_mode_damping".into());
        row.push(format_significant(z, CSV_DIGITS));
    }
    header.extend(["criterion".into(), "checked_points".into()]);
    row.extend([min_damping_criterion(answer).into(), answer.checked.points.to_string()]);
    format!("{}\n{}\n", header.join(","), row.join(","))
}

/// A design answer as pretty JSON, with `"units"` for a problem in rotary `units`.
pub fn design_json(answer: &DesignAnswer, units: Units) -> String {
    let mut value = json!({
        "status": status_name(answer.status),
        "criterion": requirement_name(answer),
        "required_margin": answer.required_margin,
        "checked": checked_json(&answer.checked),
        "parameters": parameters_json(answer, units),
        "changes": split_changes(answer).0,
        "unchanged": split_changes(answer).1.iter().map(|c| c.param).collect::<Vec<_>>(),
        "cost": answer.cost,
        "margin": answer.margin,
        "worst_point": worst_point_json(&answer.worst_point),
        "alternatives": answer.alternatives.iter().map(|a| json!({
            "param": a.param,
            "status": status_name(a.status),
            "new": a.new,
            "cost": a.cost,
            "margin": a.margin,
        })).collect::<Vec<_>>(),
        "metrics": metrics_json_value(&answer.metrics),
        "iterations": answer.iterations,
        "objective": answer.objective.name(),
        "budget": answer.budget,
        "sticking": sticking_json(answer.sticking.as_ref()),
        "least_bad": answer.least_bad.as_deref().map_or(Value::Null, |a| least_bad_json(a, units)),
    });
    crate::report::name_units(&mut value, units);
    serde_json::to_string_pretty(&value).expect("plain values") + "\n"
}

/// A design's parameters by path, those its `units` have (a rotary design
/// has no `friction.mu`, though its linear form carries one).
fn parameters_json(answer: &DesignAnswer, units: Units) -> Value {
    let had = answer.parameters.iter().filter(|(p, _)| units.has(p));
    Value::Object(had.map(|(p, v)| (p.to_string(), json!(v))).collect())
}

/// The least-bad design of an infeasible answer as JSON.
fn least_bad_json(answer: &DesignAnswer, units: Units) -> Value {
    json!({
        "status": status_name(answer.status),
        "checked": checked_json(&answer.checked),
        "parameters": parameters_json(answer, units),
        "changes": split_changes(answer).0,
        "cost": answer.cost,
        "margin": answer.margin,
        "sticking": sticking_json(answer.sticking.as_ref()),
    })
}

/// The changes of a design as table lines.
fn changes_text(answer: &DesignAnswer) -> String {
    let mut out = String::new();
    let (changes, unchanged) = split_changes(answer);
    if changes.is_empty() {
        out.push_str("  none\n");
    }
    for c in changes {
        out.push_str(&format!(
            "  {:<24} {:>12} → {:<12} ({:+.2}%)  cost {}\n",
            c.param,
            format_significant(c.old, 6),
            format_significant(c.new, 6),
            100.0 * c.relative_change,
            format_significant(c.cost, 6)
        ));
    }
    out.push_str(&unchanged_text(&unchanged));
    out
}

/// A design answer as a table for a terminal; `asked_margin` is the margin the
/// problem asked for (`design.margin` or `--margin`, 0 where it asked for none).
pub fn design_table(answer: &DesignAnswer, asked_margin: f64) -> String {
    let mut out = format!(
        "status: {}   cost {}   {}\nworst point: {}\n{}criterion: {}, checked: {}\n\nchanges:\n",
        status_name(answer.status),
        format_significant(answer.cost, 6),
        requirement_text(answer, asked_margin),
        worst_point_text(&answer.worst_point),
        mode_text(&answer.worst_point, answer.criterion).trim_start(),
        requirement_name(answer),
        checked_text(&answer.checked),
    );
    out.push_str(&changes_text(answer));
    out.push_str("\none-parameter alternatives, feasible ones first, each group cheapest first:\n");
    for a in &answer.alternatives {
        out.push_str(&format!(
            "  {:<24} {:<10} → {:<12} cost {:<10} margin {}\n",
            a.param,
            status_name(a.status),
            format_significant(a.new, 6),
            format_significant(a.cost, 6),
            format_significant(a.margin, 6)
        ));
    }
    out.push_str("\nthe new design, re-simulated at its nominal operating point:\n");
    out.push_str(&metrics_lines(&answer.metrics, Units::Linear));
    // The floor is explained once, where it first bears on the answer.
    let mut floor_explained = false;
    if let Some(s) = &answer.sticking {
        // The sticking time is re-simulated over the grid the margin was checked on
        // (its local searches differ): the count of points is the check's, said above.
        out.push_str(&format!(
            "\nobjective: {}{}; the sticking time, re-simulated {}:\n",
            answer.objective.name(),
            answer
                .budget
                .map_or(String::new(), |b| format!(" (budget {})", format_significant(b, 6))),
            if answer.checked.points > 1 {
                "over the envelope it was checked on"
            } else {
                "at the operating point"
            }
        ));
        out.push_str(&format!("  {}", sticking_text(s, true)));
        floor_explained = floor_informs(s);
    }
    if let Some(least) = &answer.least_bad {
        out.push_str(&format!(
            "\nleast-bad design within the bounds{} (it misses the requirement): {}   cost {}\n",
            if answer.budget.is_some() { " and the budget" } else { "" },
            status_name(least.status),
            format_significant(least.cost, 6)
        ));
        out.push_str(&changes_text(least));
        if let Some(s) = &least.sticking {
            out.push_str(&format!("  {}", sticking_text(s, !floor_explained)));
        }
    }
    out
}

/// A design answer as CSV: one row per varied parameter.
pub fn design_csv(answer: &DesignAnswer) -> String {
    let mut out =
        String::from("param,old,new,relative_change,cost,alternative_status,alternative_new,alternative_cost\n");
    // A row for every varied parameter, changed or not: its alternative is on the same row.
    for c in &answer.changes {
        let alt = answer.alternatives.iter().find(|a| a.param == c.param);
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            c.param,
            format_significant(c.old, CSV_DIGITS),
            format_significant(c.new, CSV_DIGITS),
            format_significant(c.relative_change, CSV_DIGITS),
            format_significant(c.cost, CSV_DIGITS),
            alt.map_or("", |a| status_name(a.status)),
            alt.map_or(String::new(), |a| format_significant(a.new, CSV_DIGITS)),
            alt.map_or(String::new(), |a| format_significant(a.cost, CSV_DIGITS)),
        ));
    }
    out
}

/// "safe for system.drive_velocity ≥ 0.182 m/s" and the like.
pub fn intervals_text(axis: &AxisRange, intervals: &[(f64, f64)], current: f64) -> String {
    let unit = match axis.field.unit() {
        "–" => String::new(),
        u => format!(" {u}"),
    };
    let path = axis.field.path();
    let n = |v: f64| format_significant(v, 6);
    let mut out = format!("searched {path} from {}{unit} to {}{unit}\n", n(axis.lo), n(axis.hi));
    if intervals.is_empty() {
        out.push_str(&format!("never safe for {path} in this range\n"));
    }
    for &(a, b) in intervals {
        let line = match (a <= axis.lo, b >= axis.hi) {
            (true, true) => format!("safe over the whole range of {path}"),
            (true, false) => format!("safe for {path} ≤ {}{unit}", n(b)),
            (false, true) => format!("safe for {path} ≥ {}{unit}", n(a)),
            (false, false) => format!("safe for {} ≤ {path} ≤ {}{unit}", n(a), n(b)),
        };
        out.push_str(&line);
        out.push('\n');
    }
    let safe_now = intervals.iter().any(|&(a, b)| a <= current && current <= b);
    out.push_str(&format!(
        "the design's {path} = {}{unit} is {}\n",
        n(current),
        if safe_now { "safe" } else { "not safe (stick-slip)" }
    ));
    out
}
