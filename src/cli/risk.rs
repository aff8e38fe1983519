//! `stickslip risk`: the probability of stick-slip under the problem's
//! `[uncertainty]`, with its interval, how it was found, and which spread matters.

use clap::Args;

use super::shared::{Format, ProblemArgs};

#[derive(Debug, Args)]
pub struct RiskArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
}

/// The answer as text in the chosen format (table or JSON).
pub fn risk(args: &RiskArgs) -> anyhow::Result<String> {
    let spec = args.problem.load_spec()?;
    let report =
        stickslip::commands::risk::risk(&spec, &args.problem.overrides).map_err(|e| spec.units().speak_error(e))?;
    Ok(match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report.table(),
        Format::Json => report.json(),
        Format::Csv => anyhow::bail!(stickslip::error::InputError::option(
            "--format",
            "csv",
            "table or json for risk"
        )),
    })
}
