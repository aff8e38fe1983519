//! `stickslip report`: the guideline report as HTML and Markdown with figures.

use std::path::{Path, PathBuf};

use clap::Args;

use stickslip::io::files;
use stickslip::problem::overrides::Override;
use stickslip::query::guideline::Guideline;
use stickslip::report::document;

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
    spec.refuse_overrides_of_axes(&args.overrides, &["envelope"])?;
    let guideline = Guideline::compute(&spec)?;
    let mut command = format!("stickslip report {}", args.file.display());
    for o in &args.overrides {
        command.push_str(&format!(" --set {}", o.written()));
    }
    command.push_str(&format!(" --out {}", args.out.display()));
    let figures = document::figures(&guideline).map_err(anyhow::Error::msg)?;
    let blocks = document::blocks(&guideline, &command);
    let html = document::html(&guideline, &figures, &blocks);
    let markdown = document::markdown(&guideline, &figures, &blocks);
    let out_dir = files::OutputDir::create("--out", &args.out)?;
    let mut files: Vec<(PathBuf, Vec<u8>)> = figures
        .iter()
        .map(|f| (args.out.join(&f.file), f.svg.clone().into_bytes()))
        .collect();
    files.push((args.out.join("report.md"), markdown.into_bytes()));
    files.push((args.out.join("report.html"), html.into_bytes()));
    let borrowed: Vec<(&Path, Vec<u8>)> = files.iter().map(|(p, b)| (p.as_path(), b.clone())).collect();
    files::write_all(&borrowed)?;
    out_dir.keep();
    verbosity.note(format!(
        "wrote {} and {} with {} figures",
        args.out.join("report.html").display(),
        args.out.join("report.md").display(),
        figures.len()
    ));
    Ok(())
}
