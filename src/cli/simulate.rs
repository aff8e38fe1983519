//! `stickslip simulate`: one design's metrics, its time series and figure.

use std::path::{Path, PathBuf};

use clap::Args;

use stickslip::engine::method::Engine;
use stickslip::error::{Error, InputError};
use stickslip::io::files;
use stickslip::numerics::format::{format_shortest, format_significant};
use stickslip::report;

use super::shared::{Format, ProblemArgs, Verbosity};

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Write the time series (t, x, v, friction force, mode; with a motor drive also
    /// the motor's speed and torque) as CSV.
    #[arg(long, value_name = "PATH.csv")]
    pub series: Option<PathBuf>,
    /// Write displacement, velocity and friction force against time (with a motor
    /// drive also the motor's speed and its torque) as SVG: a name
    /// ending in .svg (any case), or one without an extension such as /dev/stdout; any
    /// other extension (.png, .pdf, …) is refused.
    #[arg(long, value_name = "PATH.svg")]
    pub plot: Option<PathBuf>,
}

/// The plot is SVG: a name that promises another format (`out.png`) is
/// refused rather than filled with SVG bytes.
fn refuse_other_than_svg(path: &Path) -> Result<(), Error> {
    match path.extension() {
        Some(ext) if !ext.eq_ignore_ascii_case("svg") => Err(InputError::option(
            "--plot",
            path.display(),
            "a name ending in .svg, or one without an extension (the plot is written as SVG only)",
        )
        .into()),
        _ => Ok(()),
    }
}

/// The metrics as text in the chosen format; writes the series and figure when asked.
pub fn simulate(args: &SimulateArgs, verbosity: Verbosity) -> anyhow::Result<String> {
    if let Some(path) = &args.plot {
        refuse_other_than_svg(path)?;
    }
    let problem = args.problem.load()?;
    let tolerances = problem.method().tolerances();
    let engine = match problem.method().engine() {
        Engine::Exact => "exact engine (closed form, no tolerances)".to_string(),
        Engine::Numerical => format!(
            "numerical engine (rtol {}, atol {})",
            format_shortest(tolerances.rtol),
            format_shortest(tolerances.atol)
        ),
    };
    verbosity.detail(format!(
        "{} friction, {engine}, simulated for {} s",
        problem.design().friction().model().name(),
        format_significant(problem.duration(), 7)
    ));
    if let Some(drive) = report::table::drive_text(problem.design().drive(), problem.design().units()) {
        verbosity.detail(drive);
    }
    let metrics = problem.metrics()?;
    metrics
        .undetermined_reason()
        .into_iter()
        .for_each(|reason| verbosity.detail(reason));
    let mut files: Vec<(&Path, Vec<u8>)> = Vec::new();
    if args.series.is_some() || args.plot.is_some() {
        problem.check_series_size().map_err(Error::from)?;
        let samples = problem.sample()?;
        if let Some(path) = &args.series {
            files.push((
                path,
                report::csv::series_csv(&samples, problem.design().units()).into_bytes(),
            ));
        }
        if let Some(path) = &args.plot {
            let title = problem.title().unwrap_or("time response");
            let svg = report::plot::time_response_svg(title, &samples, problem.design()).map_err(anyhow::Error::msg)?;
            files.push((path, svg.into_bytes()));
        }
    }
    files::write_all(&files)?;
    Ok(match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report::table::simulation_table(problem.title(), problem.design(), &metrics),
        Format::Json => report::metrics_json(&metrics),
        Format::Csv => report::csv::metrics_csv(&metrics),
    })
}
