//! `stickslip min-damping` and `stickslip design`: the advisor's answers.

use clap::Args;

use stickslip::error::{Error, InputError};
use stickslip::query::advisor::{Advisor, Status};
use stickslip::report;

use super::shared::{Format, ProblemArgs};

#[derive(Debug, Args)]
pub struct MinDampingArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Required velocity margin v_min/u in [0, 1] (overrides [design] margin; 0 is the boundary itself).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub margin: Option<f64>,
}

#[derive(Debug, Args)]
pub struct DesignArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Required velocity margin v_min/u in [0, 1] (overrides [design] margin).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub margin: Option<f64>,
}

/// The advisor of a problem, with `--margin` applied as an override of `design.margin`.
fn advisor(problem: &ProblemArgs, margin: Option<f64>) -> Result<Advisor, Error> {
    let mut spec = problem.load_spec()?;
    spec.refuse_overrides_of_axes(&problem.overrides, &["envelope"])?;
    if let Some(m) = margin {
        spec.design.get_or_insert_with(Default::default).margin = Some(m);
    }
    Advisor::from_spec(&spec).map_err(|e| match margin {
        // The value came from the flag, not the file: name the flag, and the
        // number in the shortest form that reads back as it (`-1e-9`).
        Some(m) if e.field == "design.margin" => InputError {
            field: "--margin".into(),
            value: format!("{m:?}"),
            ..e
        }
        .into(),
        _ => e.into(),
    })
}

/// An answer that failed its check is printed (with the point where it
/// fails), but the run exits 1: there is no answer to trust.
pub fn refuse_unverified(status: Status) -> anyhow::Result<()> {
    if status == Status::Unverified {
        anyhow::bail!(
            "the answer failed its check over the envelope at the worst point printed; no answer can be trusted"
        );
    }
    Ok(())
}

/// The least damping as text in the chosen format, and whether it passed its check.
pub fn min_damping(args: &MinDampingArgs) -> anyhow::Result<(String, Status)> {
    let advisor = advisor(&args.problem, args.margin)?;
    let answer = advisor.min_damping()?;
    let text = match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report::advice::min_damping_table(&answer, advisor.target()),
        Format::Json => report::advice::min_damping_json(&answer),
        Format::Csv => report::advice::min_damping_csv(&answer),
    };
    Ok((text, answer.status))
}

/// The cheapest change as text in the chosen format, and whether it passed its check.
pub fn design(args: &DesignArgs) -> anyhow::Result<(String, Status)> {
    let advisor = advisor(&args.problem, args.margin)?;
    let answer = advisor.design()?;
    let text = match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report::advice::design_table(&answer, advisor.target()),
        Format::Json => report::advice::design_json(&answer),
        Format::Csv => report::advice::design_csv(&answer),
    };
    Ok((text, answer.status))
}
