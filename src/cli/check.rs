//! `stickslip check`: every problem of a problem file at once.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;

use stickslip::error::Error;
use stickslip::problem::overrides::Override;

use stickslip::problem::spec::ProblemSpec;

use super::shared::{read_problem, stdout_error};

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The problem file (TOML).
    pub file: PathBuf,
    /// Override a field of the problem file, e.g. --set friction.mu=0.2 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub overrides: Vec<Override>,
}

/// Checks the file and prints one line saying it is valid (with what it holds).
pub fn check(args: &CheckArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    // [compare]'s values are reported by check beside every other problem.
    let spec = ProblemSpec::parse_unchecked(
        &read_problem(&args.file)?,
        &args.file.display().to_string(),
        &args.overrides,
    )?;
    spec.refuse_overrides_of_axes(&args.overrides, &["sweep", "envelope"])?;
    let summary = stickslip::commands::check::check(&spec).map_err(Error::Several)?;
    writeln!(stdout, "{}: valid ({summary})", args.file.display()).map_err(stdout_error)?;
    Ok(())
}
