//! `stickslip safe-region`: the safe intervals of one parameter, the
//! boundary over two, or the universal chart; with `--out`, their CSV and SVG.

use std::path::PathBuf;

use clap::Args;

use stickslip::commands::safe_region::safe_region as answer;
use stickslip::io::files;

use super::shared::{Format, ProblemArgs, Verbosity};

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
/// (`STEM.csv` and `STEM.svg`, both or neither) and names them on stderr.
pub fn safe_region(args: &SafeRegionArgs, verbosity: Verbosity) -> anyhow::Result<String> {
    let spec = args.problem.load_spec()?;
    let region = answer(&spec, args.x.as_deref(), args.y.as_deref(), ("--x", "--y"))?;
    if let Some(dir) = args.out.as_deref() {
        let (csv, svg) = (region.file_csv(), region.svg()?);
        let (csv_path, svg_path) = (
            dir.join(format!("{}.csv", region.stem())),
            dir.join(format!("{}.svg", region.stem())),
        );
        files::create_dir("--out", dir)?;
        files::write_all(&[(&csv_path, csv.into_bytes()), (&svg_path, svg.into_bytes())])?;
        verbosity.note(format!("wrote {} and {}", csv_path.display(), svg_path.display()));
    }
    Ok(match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => region.table(),
        Format::Json => region.json(),
        Format::Csv => region.csv(),
    })
}
