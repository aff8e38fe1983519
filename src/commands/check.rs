//! `stickslip check`: every section of a problem file checked by the resolver
//! its own command uses (the one home of each section's rules), every problem
//! reported at once (a field that depends on a bad one is not judged again).
//!
//! A section's resolver turns the parsed section into checked settings or an
//! [`InputError`](crate::error::InputError): `Design::validate_all` for `[system]` and `[friction]`,
//! [`Sweep::from_spec`], [`validate_figures`] (and [`Figure::field_errors`]
//! without a sweep), [`Advisor::from_spec`] for `[envelope]` and `[design]`,
//! `identify::Parameters::of`, `risk::Risk::from_spec`, [`ReportPlan::resolve`] (and
//! [`ReportPlan::section_errors`] without a design), and
//! [`safe_region::axis_range`] with [`safe_region::distinct_axes`]. `check` is
//! the loop over them, `SECTIONS` in the order of the summary.

use crate::engine::method::{Engine, Method};
use crate::error::{count, Error, Place};
use crate::model::design::Design;
use crate::problem::fields::Field;
use crate::problem::spec::ProblemSpec;
use crate::problem::tables::dotted_leaves;
use crate::query::advisor::Advisor;
use crate::query::figures::{validate_figures, Figure};
use crate::query::guideline::ReportPlan;
use crate::query::safe_region;
use crate::query::sweep::{Sweep, Workers};

/// Most sweep points `check` validates (an even sample of larger grids).
pub const MAX_CHECKED_POINTS: u64 = 1 << 20;

/// Bad sweep points `check` lists (it counts them all).
pub const MAX_LISTED_POINTS: usize = 20;

/// Every bad point of the points `check` validates, after the parallel check
/// found the first (`first`): the first [`MAX_LISTED_POINTS`] and the count.
fn every_bad_point(sweep: &Sweep, first: Error) -> Error {
    if !matches!(first, Error::SweepPoint { .. }) {
        return first;
    }
    let total = sweep.grid.len();
    let checked = total.min(MAX_CHECKED_POINTS);
    // The same points as `validate_sample`: all of them, or an even spread with both ends.
    let index = |k: u64| {
        if total <= MAX_CHECKED_POINTS {
            k
        } else {
            (u128::from(k) * u128::from(total - 1) / u128::from(MAX_CHECKED_POINTS - 1)) as u64
        }
    };
    let mut values = vec![0.0; sweep.grid.axes.len()];
    let mut listed = Vec::new();
    let mut bad = 0u64;
    for i in (0..checked).map(index) {
        if let Err(reason) = sweep.scenario_at(i, &mut values).validate_for_simulation() {
            bad += 1;
            if listed.len() < MAX_LISTED_POINTS {
                listed.push(Error::SweepPoint {
                    index: i,
                    parameters: sweep.describe(i),
                    reason: Box::new(reason.into()),
                });
            }
        }
    }
    match bad {
        // Nothing found again (cannot happen): the parallel check's point stands.
        0 => first,
        1 => listed.pop().unwrap_or(first),
        count => Error::SweepPoints {
            count,
            checked,
            total,
            first: listed,
        },
    }
}

/// What a section's resolver makes of a problem: lines of the summary, and
/// the problems it found.
#[derive(Default)]
struct Verdict {
    summary: Vec<String>,
    errors: Vec<Error>,
}

impl Verdict {
    fn says(&mut self, line: impl Into<String>) {
        self.summary.push(line.into());
    }

    fn refuses(&mut self, error: impl Into<Error>) {
        self.errors.push(error.into());
    }
}

/// A section's check: the problem, and its design when `[system]` and
/// `[friction]` resolved (a section that needs the design is not judged again
/// on a bad one).
type Resolver = fn(&ProblemSpec, Option<&Design>, &mut Verdict);

/// The sections after the design, in the order of the summary.
const SECTIONS: [Resolver; 7] = [compare, sweep, advisor, risk, identify, report, safe_region];

/// A summary of a valid problem, or every problem found.
pub fn check(spec: &ProblemSpec) -> Result<String, Vec<Error>> {
    let mut verdict = Verdict::default();
    let design = match spec.scenario().design.validate_all() {
        Ok(d) => Some(d),
        Err(list) => {
            verdict.errors.extend(list.into_iter().map(Error::from));
            None
        }
    };
    if let Some(d) = &design {
        verdict.says(match d.drive().motor() {
            None => format!("{} design", d.friction().model().name()),
            Some(_) => format!("{} design driven by a motor", d.friction().model().name()),
        });
        match spec.scenario().validate().and_then(|_| Method::of(&spec.simulation, d)) {
            Ok(method) => verdict.says(match method.engine() {
                Engine::Exact => "exact engine",
                Engine::Numerical => "numerical engine",
            }),
            Err(e) => verdict.refuses(e),
        }
    }
    for resolve in SECTIONS {
        resolve(spec, design.as_ref(), &mut verdict);
    }
    if verdict.errors.is_empty() {
        Ok(verdict.summary.join(", "))
    } else {
        Err(verdict.errors)
    }
}

/// `[compare]`: the values of the other models' keys, and no own-model keys there.
fn compare(spec: &ProblemSpec, _: Option<&Design>, verdict: &mut Verdict) {
    verdict
        .errors
        .extend(spec.compare_problems().into_iter().map(Error::from));
    if let Some(c) = &spec.compare {
        let given: Vec<&str> = [(c.stribeck.is_some(), "stribeck"), (c.lugre.is_some(), "lugre")]
            .into_iter()
            .filter_map(|(given, name)| given.then_some(name))
            .collect();
        if !given.is_empty() {
            verdict.says(format!("compare keys of {}", given.join(" and ")));
        }
    }
}

/// `[sweep]`: its grid, and its points (an even sample of a large grid); then
/// `[[figure]]` as `sweep --plot` checks them, or without a sweep that resolves
/// what can be checked without it.
fn sweep(spec: &ProblemSpec, _: Option<&Design>, verdict: &mut Verdict) {
    let sweep = match spec.sweep.as_ref().map(|_| Sweep::from_spec(spec)) {
        Some(Ok(sweep)) => sweep,
        unresolved => {
            if let Some(Err(e)) = unresolved {
                verdict.refuses(e);
            }
            for (i, figure) in spec.figure.iter().enumerate() {
                verdict
                    .errors
                    .extend(Figure::field_errors(figure, i + 1).into_iter().map(Error::from));
            }
            return;
        }
    };
    let total = sweep.grid.len();
    verdict.says(format!("a sweep of {total} points"));
    // Bounded work whatever the grid's size: beyond the limit an even sample of
    // the grid is checked, and the summary says so.
    match Workers::new(None) {
        Ok(workers) => {
            if let Err(e) = sweep.validate_sample(MAX_CHECKED_POINTS, &workers) {
                verdict.refuses(every_bad_point(&sweep, e));
            }
            if total > MAX_CHECKED_POINTS {
                verdict.says(format!(
                    "{MAX_CHECKED_POINTS} of its points checked, evenly spread (the limit of check; \
                     sweep checks every point of its range before it starts)"
                ));
            }
        }
        Err(e) => verdict.refuses(e),
    }
    if let Err(e) = validate_figures(&sweep, &spec.figure) {
        verdict.refuses(e);
    }
}

/// `[envelope]` and `[design]`, with a valid design.
fn advisor(spec: &ProblemSpec, design: Option<&Design>, verdict: &mut Verdict) {
    if !(spec.envelope.is_some() || spec.design.is_some()) || design.is_none() {
        return;
    }
    match Advisor::from_spec(spec) {
        Ok(a) => {
            let axes = a.envelope.axes.len();
            verdict.says(if axes == 0 {
                "no envelope (the nominal operating point)".to_string()
            } else {
                format!("an envelope of {}", count(axes, "parameter", "parameters"))
            });
            if !a.vary.is_empty() {
                verdict.says(count(a.vary.len(), "design variable", "design variables"));
            }
        }
        Err(e) => verdict.refuses(e),
    }
}

/// `[uncertainty]` and `[risk]`, with a valid design and a valid `[envelope]`/`[design]`
/// (whose errors the advisor's resolver has named).
fn risk(spec: &ProblemSpec, design: Option<&Design>, verdict: &mut Verdict) {
    let asked = spec.uncertainty.is_some()
        || spec.risk.is_some()
        || spec.design.as_ref().is_some_and(|d| d.max_probability.is_some());
    if !asked || design.is_none() || Advisor::from_spec(spec).is_err() {
        return;
    }
    match crate::query::risk::Risk::from_spec(spec) {
        Ok(r) => verdict.says(format!(
            "{} with a distribution",
            count(r.uncertainty().parameters.len(), "parameter", "parameters")
        )),
        Err(e) => verdict.refuses(e),
    }
    if spec.design.as_ref().is_some_and(|d| d.max_probability.is_some()) {
        if let Err(e) = crate::query::risk::target::max_probability(spec) {
            verdict.refuses(e);
        }
    }
}

/// `[measurement]` and `[identify]`, with a valid design: what identify fits,
/// and within which bounds (the record itself is read by identify).
fn identify(spec: &ProblemSpec, design: Option<&Design>, verdict: &mut Verdict) {
    if !(spec.measurement.is_some() || spec.identify.is_some()) || design.is_none() {
        return;
    }
    match crate::identify::Parameters::of(spec, &crate::identify::parameters::DEFAULT_FIT) {
        Ok(p) => verdict.says(format!(
            "{} to identify",
            count(p.paths().len(), "parameter", "parameters")
        )),
        Err(e) => verdict.refuses(e),
    }
}

/// `[report]`: the plan `report` resolves, or without a valid design what
/// needs none (the samples, the parameters named), and the table's parameters.
fn report(spec: &ProblemSpec, design: Option<&Design>, verdict: &mut Verdict) {
    let Some(section) = &spec.report else {
        return;
    };
    if let Some(design) = design {
        if let Err(e) = ReportPlan::resolve(spec, design) {
            verdict.refuses(e);
        }
        return;
    }
    verdict.errors.extend(
        ReportPlan::section_errors(section, spec.units())
            .into_iter()
            .map(Error::from),
    );
    let mut leaves = Vec::new();
    if let Some(t) = &section.damping_table {
        dotted_leaves(t, "", &mut leaves);
    }
    for (path, _) in leaves {
        if let Err(e) = Field::from_path(&path, "report.damping_table") {
            verdict.refuses(e);
        }
    }
}

/// `[safe_region]`: its axes as `safe-region` resolves them, and the ranges of
/// other parameters.
fn safe_region(spec: &ProblemSpec, design: Option<&Design>, verdict: &mut Verdict) {
    let Some(region) = &spec.safe_region else {
        return;
    };
    let mut fields = [None, None];
    for ((key, path), field) in [("x", &region.x), ("y", &region.y)].into_iter().zip(&mut fields) {
        if let Some(path) = path {
            let name = format!("safe_region.{key}");
            // With a valid design, the same check as safe-region (axis and its range).
            let checked = if design.is_some() {
                safe_region::axis_range(spec, path, &name).map(|a| a.field)
            } else {
                Field::from_value(path, &name)
            };
            match checked {
                Ok(f) => *field = Some(f),
                Err(e) => verdict.refuses(e),
            }
        }
    }
    if let ([Some(x), Some(y)], Some(x_path), Some(y_path)) = (fields, &region.x, &region.y) {
        let names = ("safe_region.x", "safe_region.y");
        if let Err(e) = safe_region::distinct_axes((x, y), (x_path, y_path), names, Place::Problem) {
            verdict.refuses(e);
        }
    }
    let mut leaves = Vec::new();
    if let Some(t) = &region.range {
        dotted_leaves(t, "", &mut leaves);
    }
    // Ranges of the axes were checked with them.
    let axes = [region.x.as_deref(), region.y.as_deref()];
    for (path, _) in leaves.into_iter().filter(|(p, _)| !axes.contains(&Some(p.as_str()))) {
        let name = format!("safe_region.range.{path}");
        let checked = match Field::from_path(&path, "safe_region.range") {
            Ok(_) if design.is_some() => safe_region::axis_range(spec, &path, &name).map(|_| ()),
            other => other.map(|_| ()),
        };
        if let Err(e) = checked {
            verdict.refuses(e);
        }
    }
}
