//! `stickslip report`: the guideline report as HTML and Markdown with figures.

use std::path::PathBuf;

use clap::Args;

use stickslip::commands::guideline;
use stickslip::io::files;
use stickslip::problem::overrides::Override;

use super::shared::{load_spec, Verbosity};

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The problem file (TOML).
    pub file: PathBuf,
    /// Override a field of the problem file, e.g. --set friction.mu=0.2 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub overrides: Vec<Override>,
    /// Directory for report.html, report.md and the figures.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Computes the report and writes it with its figures into `--out`.
pub fn report(args: &ReportArgs, verbosity: Verbosity) -> anyhow::Result<()> {
    let spec = load_spec(&args.file, &args.overrides)?;
    spec.refuse_overrides_of_axes(&args.overrides, &["envelope", "uncertainty"])?;
    let command = guideline::command_line(&args.file.display().to_string(), &args.overrides, &args.out);
    let report = guideline::report(&spec, &command)?;
    let out_dir = files::OutputDir::create("--out", &args.out)?;
    let files: Vec<(PathBuf, Vec<u8>)> = report
        .files()
        .into_iter()
        .map(|(name, bytes)| (args.out.join(name), bytes))
        .collect();
    files::write_all(&files)?;
    out_dir.keep();
    verbosity.note(format!(
        "wrote {} and {} with {} figures",
        args.out.join("report.html").display(),
        args.out.join("report.md").display(),
        report.figures.len()
    ));
    Ok(())
}
