//! `stickslip simulate`: one design's metrics, its time series and figure.

use std::path::{Path, PathBuf};

use clap::Args;

use stickslip::error::Error;
use stickslip::io::files;
use stickslip::numerics::format::format_significant;
use stickslip::report;

use super::shared::{Format, ProblemArgs, Verbosity};

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Write the time series (t, x, v, friction force, mode) as CSV.
    #[arg(long, value_name = "PATH.csv")]
    pub series: Option<PathBuf>,
    /// Write displacement, velocity and friction force against time as SVG.
    #[arg(long, value_name = "PATH.svg")]
    pub plot: Option<PathBuf>,
}

/// The metrics as text in the chosen format; writes the series and figure when asked.
pub fn simulate(args: &SimulateArgs, verbosity: Verbosity) -> anyhow::Result<String> {
    let problem = args.problem.load()?;
    verbosity.detail(format!(
        "{} friction, {:?} engine (rtol {}, atol {}), simulated for {} s",
        problem.design().friction().model().name(),
        problem.method().engine(),
        stickslip::numerics::format::format_shortest(problem.method().tolerances().rtol),
        stickslip::numerics::format::format_shortest(problem.method().tolerances().atol),
        format_significant(problem.duration(), 7)
    ));
    let metrics = problem.method().metrics(problem.design(), problem.duration())?;
    metrics
        .undetermined_reason()
        .into_iter()
        .for_each(|reason| verbosity.detail(reason));
    let mut files: Vec<(&Path, Vec<u8>)> = Vec::new();
    if args.series.is_some() || args.plot.is_some() {
        problem.check_series_size().map_err(Error::from)?;
        let samples = problem
            .method()
            .sample(problem.design(), problem.duration(), problem.output_step())?;
        if let Some(path) = &args.series {
            files.push((path, report::csv::series_csv(&samples).into_bytes()));
        }
        if let Some(path) = &args.plot {
            let title = problem.title().unwrap_or("time response");
            let svg = report::plot::time_response_svg(title, &samples, problem.design().drive_velocity())
                .map_err(anyhow::Error::msg)?;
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
