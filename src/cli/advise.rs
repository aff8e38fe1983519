//! `stickslip min-damping` and `stickslip design`: the advisor's answers.

use clap::Args;

use stickslip::commands::advice::{self, Query};
use stickslip::query::advisor::AdviceStatus;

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

/// An answer that failed its check is printed (with the point where it
/// fails), but the run exits 1: there is no answer to trust.
pub fn refuse_unverified(status: AdviceStatus) -> anyhow::Result<()> {
    if status == AdviceStatus::Unverified {
        anyhow::bail!(
            "the answer failed its check over the envelope at the worst point printed; no answer can be trusted"
        );
    }
    Ok(())
}

/// The answer of `query` as text in the chosen format, and whether it passed its check.
fn advise(problem: &ProblemArgs, query: Query, margin: Option<f64>) -> anyhow::Result<(String, AdviceStatus)> {
    let spec = problem.load_spec()?;
    spec.refuse_overrides_of_axes(&problem.overrides, &["envelope"])?;
    let answer = advice::advise(&spec, query, margin, "--margin")?;
    let text = match problem.format.unwrap_or(Format::Table) {
        Format::Table => answer.table(),
        Format::Json => answer.json(),
        Format::Csv => answer.csv(),
    };
    Ok((text, answer.status()))
}

/// The least damping as text in the chosen format, and whether it passed its check.
pub fn min_damping(args: &MinDampingArgs) -> anyhow::Result<(String, AdviceStatus)> {
    advise(&args.problem, Query::MinDamping, args.margin)
}

/// The cheapest change as text in the chosen format, and whether it passed its check.
pub fn design(args: &DesignArgs) -> anyhow::Result<(String, AdviceStatus)> {
    advise(&args.problem, Query::Design, args.margin)
}
