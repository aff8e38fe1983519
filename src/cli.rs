//! The command line: raw arguments (clap) → a validated problem → results →
//! rendered text on stdout and files written atomically.

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::error::Error;
use crate::exact::Motion;
use crate::metrics::Metrics;
use crate::output;
use crate::problem::{Override, Problem};
use crate::report;

#[derive(Debug, Parser)]
#[command(
    name = "stickslip",
    version,
    about = "Design advisor for friction-induced stick-slip vibration"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate one design and print its stick-slip metrics.
    #[command(
        after_help = "Example:\n  stickslip simulate problems/seed-sample.toml --set system.damping_ratio=0.3 --format json"
    )]
    Simulate(SimulateArgs),
}

/// Output formats on stdout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Table,
    Json,
    Csv,
}

/// Arguments shared by every command that reads a problem file.
#[derive(Debug, Args)]
pub struct ProblemArgs {
    /// The problem file (TOML).
    pub file: PathBuf,
    /// Override a field of the problem file, e.g. --set friction.mu=0.2 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub overrides: Vec<Override>,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

impl ProblemArgs {
    fn load(&self) -> Result<Problem, Error> {
        Problem::load(&self.file, &self.overrides)
    }
}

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

/// Run a parsed command line: text for stdout, files written atomically.
pub fn run(cli: &Cli) -> anyhow::Result<String> {
    match &cli.command {
        Command::Simulate(args) => simulate(args),
    }
}

fn simulate(args: &SimulateArgs) -> anyhow::Result<String> {
    let problem = args.problem.load()?;
    let motion = Motion::new(&problem.design);
    let metrics = Metrics::of_motion(&motion, problem.duration);
    let mut files: Vec<(&Path, Vec<u8>)> = Vec::new();
    if args.series.is_some() || args.plot.is_some() {
        problem.check_series_size().map_err(Error::from)?;
        let samples = motion.sample(problem.duration, problem.output_step);
        if let Some(path) = &args.series {
            files.push((path, report::csv::series_csv(&samples).into_bytes()));
        }
        if let Some(path) = &args.plot {
            let title = problem.title.as_deref().unwrap_or("time response");
            let svg = report::plot::time_response_svg(title, &samples, problem.design.drive_velocity())
                .map_err(anyhow::Error::msg)?;
            files.push((path, svg.into_bytes()));
        }
    }
    output::write_all(&files)?;
    Ok(match args.problem.format {
        Format::Table => report::table::simulation_table(problem.title.as_deref(), &problem.design, &metrics),
        Format::Json => report::metrics_json(&metrics),
        Format::Csv => report::csv::metrics_csv(&metrics),
    })
}

/// The exit code for an error: 2 for bad input, 1 for anything else.
pub fn exit_code(error: &anyhow::Error) -> i32 {
    match error.downcast_ref::<Error>() {
        Some(e) if e.is_input_error() => 2,
        _ => 1,
    }
}
