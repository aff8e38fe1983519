//! `stickslip risk`: the probability of stick-slip under the problem's
//! `[uncertainty]`, with its interval, how it was found, and which spread
//! matters; with `--out`, its figures.

use clap::Args;

use stickslip::io::files;

use super::shared::{Format, ProblemArgs, Verbosity};

#[derive(Debug, Args)]
pub struct RiskArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Directory for the figures: probability.svg (against the damping) and boundary.svg (the boundary with draws).
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
}

/// The answer as text in the chosen format (table or JSON); with `--out`, its figures written there.
pub fn risk(args: &RiskArgs, verbosity: Verbosity) -> anyhow::Result<String> {
    let spec = args.problem.load_spec()?;
    let units = spec.units();
    let report = stickslip::commands::risk::risk(&spec, &args.problem.overrides).map_err(|e| units.speak_error(e))?;
    let text = match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report.table(),
        Format::Json => report.json(),
        Format::Csv => anyhow::bail!(stickslip::error::InputError::option(
            "--format",
            "csv",
            "table or json for risk"
        )),
    };
    if let Some(dir) = args.out.as_deref() {
        let figures = report.figures(&spec).map_err(|e| units.speak_error(e))?;
        let paths: Vec<(std::path::PathBuf, Vec<u8>)> = figures
            .into_iter()
            .map(|(name, bytes)| (dir.join(name), bytes))
            .collect();
        files::create_dir("--out", dir)?;
        files::write_all(&paths)?;
        for (path, _) in &paths {
            verbosity.note(format!("wrote {}", path.display()));
        }
    }
    Ok(text)
}
