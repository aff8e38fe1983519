//! Renderers of `stickslip risk`'s answer: a table and JSON.

use crate::query::advisor::AdviceStatus;
use crate::query::risk::answer::RiskAnswer;
use crate::query::risk::target::{TargetAnswer, TargetQuery};
use crate::query::risk::uncertainty::Uncertain;
use crate::query::risk::{Estimate, Stop};
use crate::report::format_significant;

/// A probability with four significant digits.
pub(crate) fn p(x: f64) -> String {
    format_significant(x, 4)
}

pub(crate) fn interval((lo, hi): (f64, f64)) -> String {
    format!("{} … {}", p(lo), p(hi))
}

pub(crate) fn stop_text(estimate: &Estimate, tolerance: f64) -> String {
    match estimate.stopped {
        Stop::Tolerance => format!("tolerance: half-width ≤ {} of the estimate", p(tolerance)),
        Stop::MaxSamples => "max_samples: the draws ran out before the tolerance was reached (risk.max_samples)".into(),
        Stop::Exact => "exact: one uncertain parameter, the boundary's tail itself".into(),
        Stop::Bound => "bound: the boundary lies beyond every draw (the line through the other parameters' \
                        extreme quantiles on the failing side never fails, or on the other side always fails)"
            .into(),
    }
}

/// How a distribution was written, in words.
pub fn distribution_text(u: &Uncertain) -> String {
    use crate::query::risk::Law;
    let n = |x: f64| format_significant(x, 6);
    let law = match u.distribution.law() {
        Law::Normal { mean, sd } => format!("normal, mean {}, sd {}", n(mean), n(sd)),
        Law::LogNormal { mu, sigma } => format!("lognormal, median {}, σ of the log {}", n(mu.exp()), n(sigma)),
        Law::Uniform { from, to } => format!("uniform, {} … {}", n(from), n(to)),
    };
    match u.distribution.truncated() {
        Some((from, to)) => format!("{law}, truncated to {} … {}", n(from), n(to)),
        None => law,
    }
}

/// The answer as a table.
pub fn risk_table(answer: &RiskAnswer, parameters: &[Uncertain]) -> String {
    let e = &answer.estimate;
    let mut out = format!("probability of {}:\n", answer.criterion);
    out += &format!("  probability    {}\n", p(e.probability));
    out += &format!("  95 % interval  {}\n", interval(e.interval));
    let draws = format!("{:?}, seed {}", answer.sampling, answer.seed).to_lowercase();
    out += &match (answer.line_parameter, e.failures) {
        (Some(line), _) => format!(
            "  method         boundary: the tail beyond the stick-slip boundary along {}, {} lines ({draws})\n",
            line.path(),
            e.samples
        ),
        (None, Some(failures)) => format!("  method         draws: {failures} of {} fail ({draws})\n", e.samples),
        (None, None) => String::new(),
    };
    out += &format!("  stopped        {}\n", stop_text(e, answer.tolerance));
    if let (Some(check), Some(agrees)) = (&answer.check, answer.agrees) {
        out += &format!(
            "  checked        by {} direct draws: {} fail, {} ({}): {}\n",
            check.samples,
            check.failures.unwrap_or(0),
            p(check.probability),
            interval(check.interval),
            if agrees {
                "the intervals meet"
            } else {
                "DISAGREES: the intervals do not meet"
            }
        );
    }
    out += "distributions:\n";
    for u in parameters {
        out += &format!("  {:<24} {}\n", u.field.path(), distribution_text(u));
    }
    let s = &answer.sensitivity;
    if !s.sobol.is_empty() {
        out += &format!(
            "sensitivity: Sobol indices of the failure indicator ({} rows, 95 % intervals):\n",
            s.rows
        );
        out += &format!("  {:<24} {:<28} {}\n", "parameter", "first order", "total");
        for i in &s.sobol {
            let cell = |v: f64, range: (f64, f64)| {
                format!(
                    "{} ({} … {})",
                    format_significant(v, 3),
                    format_significant(range.0, 3),
                    format_significant(range.1, 3)
                )
            };
            out += &format!(
                "  {:<24} {:<28} {}\n",
                i.parameter.path(),
                cell(i.first_order, i.first_order_interval),
                cell(i.total, i.total_interval)
            );
        }
    } else if let Some(note) = &s.sobol_note {
        out += &format!("sensitivity: Sobol indices {note}\n");
    }
    if !s.derivatives.is_empty() {
        out += &format!(
            "derivatives of the probability ({} lines, 95 % intervals; per sd: the change for a shift of one sd):\n",
            s.derivative_lines
        );
        out += &format!("  {:<24} {:<36} {}\n", "parameter", "∂P/∂mean per sd", "∂P/∂sd per sd");
        for d in &s.derivatives {
            let cell = |v: f64, range: (f64, f64)| {
                format!(
                    "{} ({} … {})",
                    p(v * d.spread),
                    p(range.0 * d.spread),
                    p(range.1 * d.spread)
                )
            };
            out += &format!(
                "  {:<24} {:<36} {}\n",
                d.parameter.path(),
                cell(d.mean, d.mean_interval),
                cell(d.sd, d.sd_interval)
            );
        }
    }
    out
}

/// The answer as JSON.
pub fn risk_json(answer: &RiskAnswer) -> String {
    let mut text = serde_json::to_string_pretty(answer).expect("a risk answer serialises");
    text.push('\n');
    text
}

fn status_text(status: AdviceStatus) -> &'static str {
    match status {
        AdviceStatus::Optimal => "optimal",
        AdviceStatus::Infeasible => "infeasible: no design within the bounds meets the target",
        AdviceStatus::Unverified => "unverified: the independent check's interval does not lie below the target",
        _ => "not found",
    }
}

/// A design for a target probability as a table.
pub fn target_table(a: &TargetAnswer) -> String {
    let mut out = match a.query {
        TargetQuery::MinDamping => format!(
            "least damping with a probability of {} at most {}:\n",
            a.checked.criterion,
            p(a.max_probability)
        ),
        TargetQuery::Design => format!(
            "cheapest change with a probability of {} at most {}:\n",
            a.checked.criterion,
            p(a.max_probability)
        ),
    };
    out += &format!("  status         {}\n", status_text(a.status));
    for c in &a.changes {
        out += &format!(
            "  {:<24} {} → {} ({:+.1} %)\n",
            c.param,
            format_significant(c.old, 10),
            format_significant(c.new, 10),
            100.0 * c.relative_change
        );
    }
    if let Some(cost) = a.cost {
        out += &format!("  cost           {}\n", format_significant(cost, 6));
    }
    let e = &a.checked.estimate;
    out += &format!(
        "  probability    {} (95 % {}), checked on an independent set of {} {}\n",
        p(e.probability),
        interval(e.interval),
        e.samples,
        if a.checked.line_parameter.is_some() {
            "lines"
        } else {
            "draws"
        }
    );
    out += &format!(
        "  searched       {} designs on a fixed set ({} at the answer: {}), {} round{}\n",
        a.evaluations,
        a.search.samples,
        p(a.search.probability),
        a.rounds,
        if a.rounds == 1 { "" } else { "s" }
    );
    out
}

/// A design for a target probability as JSON.
pub fn target_json(a: &TargetAnswer) -> String {
    let mut text = serde_json::to_string_pretty(a).expect("a target answer serialises");
    text.push('\n');
    text
}

/// A design for a target probability as CSV: one row per changed parameter, with the checked probability.
pub fn target_csv(a: &TargetAnswer) -> String {
    let e = &a.checked.estimate;
    let mut out =
        String::from("param,old,new,relative_change,cost,probability,probability_low,probability_high,status\n");
    for c in &a.changes {
        out += &format!(
            "{},{},{},{},{},{},{},{},{}\n",
            c.param,
            c.old,
            c.new,
            c.relative_change,
            c.cost,
            e.probability,
            e.interval.0,
            e.interval.1,
            status_text(a.status).split(':').next().unwrap_or_default()
        );
    }
    out
}
