//! `stickslip safe-region`: the safe intervals of one parameter, the
//! boundary over two, or the universal chart; with `--out`, their CSV and SVG.

use std::path::PathBuf;

use clap::Args;

use stickslip::commands::safe_region::safe_region as answer;
use stickslip::io::files;

use super::shared::{Format, ProblemArgs};

#[derive(Debug, Args)]
pub struct SafeRegionArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// First parameter (overrides [safe_region] x).
    #[arg(long, value_name = "PATH")]
    pub x: Option<String>,
    /// Second parameter (overrides [safe_region] y).
    #[arg(long, value_name = "PATH")]
    pub y: Option<String>,
    /// Directory for the safe intervals' CSV and SVG (one parameter), the boundary's (two) or the universal chart's (none).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The answer as text in the chosen format; writes its CSV and SVG into `--out` when given
/// (`STEM.csv` and `STEM.svg`, both or neither).
pub fn safe_region(args: &SafeRegionArgs) -> anyhow::Result<String> {
    let spec = args.problem.load_spec()?;
    let region = answer(&spec, args.x.as_deref(), args.y.as_deref(), ("--x", "--y"))?;
    let out = args.out.as_deref();
    if let Some(dir) = out {
        let (csv, svg) = (region.file_csv(), region.svg()?);
        files::create_dir("--out", dir)?;
        files::write_all(&[
            (&dir.join(format!("{}.csv", region.stem())), csv.into_bytes()),
            (&dir.join(format!("{}.svg", region.stem())), svg.into_bytes()),
        ])?;
    }
    Ok(match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => region.table(out),
        Format::Json => region.json(),
        Format::Csv => region.csv(),
    })
}
