//! The command line: raw arguments (clap) → a validated problem → results →
//! rendered text on stdout and files written atomically.

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use stickslip::error::{Error, InputError};
use stickslip::io::files::{self, AtomicFile};
use stickslip::numerics::format::format_significant;
use stickslip::problem::overrides::Override;
use stickslip::problem::spec::{Problem, ProblemSpec};
use stickslip::query::advisor::Advisor;
use stickslip::query::figures::{default_figures, validate_figures};
use stickslip::query::guideline::Guideline;
use stickslip::query::safe_region;
use stickslip::query::sweep::{Shard, Sweep, Workers};
use stickslip::report;
use stickslip::report::document;
use stickslip::report::rows::{json_frame, RowFormat};

#[derive(Debug, Parser)]
#[command(
    name = "stickslip",
    version,
    about = "Design advisor for friction-induced stick-slip vibration"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Print nothing on stderr but errors (no progress, no notes).
    #[arg(long, short, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Also print how the numbers were obtained (engine, tolerances, durations, times).
    #[arg(long, short, global = true)]
    pub verbose: bool,
}

/// How much goes to stderr besides errors: 0 quiet, 1 notes, 2 verbose.
static VERBOSITY: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(1);

fn verbosity() -> u8 {
    VERBOSITY.load(std::sync::atomic::Ordering::Relaxed)
}

/// A note on stderr (what was written), unless --quiet.
fn note(text: impl AsRef<str>) {
    if verbosity() >= 1 {
        eprintln!("{}", text.as_ref());
    }
}

/// A detail on stderr, with --verbose only.
fn detail(text: impl AsRef<str>) {
    if verbosity() >= 2 {
        eprintln!("{}", text.as_ref());
    }
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate one design and print its stick-slip metrics.
    #[command(
        after_help = "Example:\n  stickslip simulate problems/seed-sample.toml --set system.damping_ratio=0.3 --format json"
    )]
    Simulate(SimulateArgs),
    /// Evaluate every point of the problem's [sweep] grid; CSV or JSON rows, optional figures.
    #[command(
        after_help = "Examples:\n  stickslip sweep problems/seed-sweep.toml --out results --plot\n  stickslip sweep problems/seed-sweep.toml --shard 2/4 --out results/shard-2\n  stickslip merge results/shard-* --out results/all"
    )]
    Sweep(SweepArgs),
    /// The same design under several friction models, metrics side by side with relative differences to the first.
    #[command(after_help = "Example:\n  stickslip compare problems/lugre-1995.toml --models lugre,stiction,stribeck")]
    Compare(CompareArgs),
    /// The least damping that removes stick-slip, with a required margin, over the envelope.
    #[command(after_help = "Example:\n  stickslip min-damping problems/min-damping.toml --margin 0.1 --format json")]
    MinDamping(MinDampingArgs),
    /// The cheapest change of the [[design.vary]] parameters that removes stick-slip over the envelope.
    #[command(after_help = "Example:\n  stickslip design problems/design-slideway.toml --format json")]
    Design(DesignArgs),
    /// Safe intervals of one parameter (--x), the boundary in two (--x, --y), or the universal ζ*(β) chart.
    #[command(
        after_help = "Examples:\n  stickslip safe-region problems/safe-region.toml --x system.drive_velocity\n  stickslip safe-region problems/safe-region.toml --x friction.static_ratio --y system.damping_ratio --out maps\n  stickslip safe-region problems/safe-region.toml --out maps"
    )]
    SafeRegion(SafeRegionArgs),
    /// A guideline report (self-contained HTML and Markdown with SVG figures) that checks the paper's conclusions.
    #[command(after_help = "Example:\n  stickslip report problems/guideline-report.toml --out report")]
    Report(ReportArgs),
    /// Check a problem file and report every problem at once.
    #[command(after_help = "Example:\n  stickslip check problems/design-slideway.toml --set design.margin=0.2")]
    Check(CheckArgs),
    /// Print a shell completion script (bash, zsh, fish, powershell, elvish).
    #[command(
        after_help = "Example:\n  stickslip completions bash > ~/.local/share/bash-completion/completions/stickslip"
    )]
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the JSON Schema of the problem-file format (for editors that validate TOML against it).
    #[command(after_help = "Example:\n  stickslip schema > stickslip.schema.json")]
    Schema,
    /// Join the outputs of a sharded sweep (`sweep --shard K/N --out DIR`) into one.
    #[command(after_help = "Example:\n  stickslip merge out/shard-1 out/shard-2 out/shard-3 --out out/all")]
    Merge(MergeArgs),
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
    /// Output format on stdout [default: table; csv for sweep].
    #[arg(long, value_enum)]
    pub format: Option<Format>,
}

/// The text of a problem file, at most [`stickslip::problem::spec::MAX_PROBLEM_FILE`] bytes.
fn read_problem(path: &Path) -> Result<String, Error> {
    files::read_input(path, stickslip::problem::spec::MAX_PROBLEM_FILE)
}

/// The problem of `file` with `overrides` applied, parsed but not yet validated.
fn load_spec(file: &Path, overrides: &[Override]) -> Result<ProblemSpec, Error> {
    ProblemSpec::parse(&read_problem(file)?, &file.display().to_string(), overrides)
}

impl ProblemArgs {
    fn load(&self) -> Result<Problem, Error> {
        Problem::from_toml_str(
            &read_problem(&self.file)?,
            &self.file.display().to_string(),
            &self.overrides,
        )
    }

    fn load_spec(&self) -> Result<ProblemSpec, Error> {
        load_spec(&self.file, &self.overrides)
    }
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Write DIR/sweep.csv (or sweep.json) instead of printing rows, and the figures with --plot.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Also write the figures (3-D surface and heat map with the exact boundary) as SVG into --out.
    #[arg(long)]
    pub plot: bool,
    /// Run only the K-th of N deterministic parts (K from 1).
    #[arg(long, value_name = "K/N", conflicts_with = "shards")]
    pub shard: Option<Shard>,
    /// Number of parts when a job array picks the part (SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX).
    #[arg(long, value_name = "N")]
    pub shards: Option<u64>,
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Friction models to run, the first being the reference [default: the file's model, then the others].
    #[arg(long, value_delimiter = ',', value_enum)]
    pub models: Vec<ModelArg>,
}

/// Friction models on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    Stiction,
    Stribeck,
    Lugre,
}

impl From<ModelArg> for stickslip::model::friction::FrictionModel {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Stiction => Self::Stiction,
            ModelArg::Stribeck => Self::Stribeck,
            ModelArg::Lugre => Self::Lugre,
        }
    }
}

#[derive(Debug, Args)]
pub struct MinDampingArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Required velocity margin v_min/u in [0, 1] (overrides [design] margin; 0 is the boundary itself).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub margin: Option<f64>,
}

#[derive(Debug, Args)]
pub struct DesignArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Required velocity margin v_min/u in [0, 1] (overrides [design] margin).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub margin: Option<f64>,
}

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

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The problem file (TOML).
    pub file: PathBuf,
    /// Override a field of the problem file, e.g. --set friction.mu=0.2 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub overrides: Vec<Override>,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Output directories of the shards (each holds shard.json).
    #[arg(required = true, value_name = "DIR")]
    pub shards: Vec<PathBuf>,
    /// Directory for the joined output.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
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

/// Run a parsed command line, writing results to `stdout` and files atomically.
pub fn run(cli: &Cli, stdout: &mut dyn Write) -> anyhow::Result<()> {
    let level = if cli.quiet {
        0
    } else if cli.verbose {
        2
    } else {
        1
    };
    VERBOSITY.store(level, std::sync::atomic::Ordering::Relaxed);
    let started = std::time::Instant::now();
    let result = run_command(cli, stdout);
    detail(format!("took {:.3} s", started.elapsed().as_secs_f64()));
    result
}

fn run_command(cli: &Cli, stdout: &mut dyn Write) -> anyhow::Result<()> {
    match &cli.command {
        Command::Simulate(args) => {
            let text = simulate(args)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
        }
        Command::Sweep(args) => sweep(args, stdout)?,
        Command::Merge(args) => merge(args)?,
        Command::Report(args) => report(args)?,
        Command::Check(args) => {
            let spec = load_spec(&args.file, &args.overrides)?;
            spec.refuse_overrides_of_axes(&args.overrides, &["sweep", "envelope"])?;
            let summary = stickslip::query::check::check(&spec).map_err(Error::Several)?;
            writeln!(stdout, "{}: valid ({summary})", args.file.display()).map_err(stdout_error)?;
        }
        Command::Completions { shell } => {
            let mut command = <Cli as clap::CommandFactory>::command();
            // clap_complete panics on a failed write: generate into memory, then write.
            let mut script = Vec::new();
            clap_complete::generate(*shell, &mut command, "stickslip", &mut script);
            stdout.write_all(&script).map_err(stdout_error)?;
        }
        Command::Schema => {
            let schema = schemars::schema_for!(ProblemSpec);
            writeln!(stdout, "{}", serde_json::to_string_pretty(&schema)?).map_err(stdout_error)?;
        }
        Command::Compare(args) => {
            let text = compare(args)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
        }
        Command::MinDamping(args) => {
            let (text, status) = min_damping(args)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
            refuse_unverified(status)?;
        }
        Command::Design(args) => {
            let (text, status) = design(args)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
            refuse_unverified(status)?;
        }
        Command::SafeRegion(args) => {
            let text = safe_region(args)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
        }
    }
    Ok(())
}

/// The advisor of a problem, with `--margin` applied as an override of `design.margin`.
fn advisor(problem: &ProblemArgs, margin: Option<f64>) -> Result<Advisor, Error> {
    let mut spec = problem.load_spec()?;
    spec.refuse_overrides_of_axes(&problem.overrides, &["envelope"])?;
    if let Some(m) = margin {
        spec.design.get_or_insert_with(Default::default).margin = Some(m);
    }
    Advisor::from_spec(&spec).map_err(|e| match margin {
        // The value came from the flag, not the file: name the flag, and the
        // number in the shortest form that reads back as it (`-1e-9`).
        Some(m) if e.field == "design.margin" => InputError {
            field: "--margin".into(),
            value: format!("{m:?}"),
            ..e
        }
        .into(),
        _ => e.into(),
    })
}

fn compare(args: &CompareArgs) -> anyhow::Result<String> {
    use stickslip::model::friction::FrictionModel;
    let spec = args.problem.load_spec()?;
    let models: Vec<FrictionModel> = if args.models.is_empty() {
        let own = spec.friction.model.unwrap_or_default();
        let mut all = vec![own];
        all.extend(
            [FrictionModel::Stiction, FrictionModel::Stribeck, FrictionModel::Lugre]
                .into_iter()
                .filter(|m| *m != own),
        );
        // Only the models the file has the parameters for.
        all.into_iter()
            .filter(|m| {
                stickslip::query::compare::as_model(&spec, *m)
                    .and_then(|s| s.scenario().validate())
                    .is_ok()
            })
            .collect()
    } else {
        args.models.iter().map(|&m| m.into()).collect()
    };
    let results = stickslip::query::compare::compare(&spec, &models)?;
    Ok(match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report::table::comparison_table(&results),
        Format::Json => report::comparison_json(&results),
        Format::Csv => report::csv::comparison_csv(&results),
    })
}

/// An answer that failed its check is printed (with the point where it
/// fails), but the run exits 1: there is no answer to trust.
fn refuse_unverified(status: stickslip::query::advisor::Status) -> anyhow::Result<()> {
    if status == stickslip::query::advisor::Status::Unverified {
        anyhow::bail!(
            "the answer failed its check over the envelope at the worst point printed; no answer can be trusted"
        );
    }
    Ok(())
}

fn min_damping(args: &MinDampingArgs) -> anyhow::Result<(String, stickslip::query::advisor::Status)> {
    let advisor = advisor(&args.problem, args.margin)?;
    let answer = advisor.min_damping()?;
    let text = match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report::advice::min_damping_table(&answer, advisor.target()),
        Format::Json => report::advice::min_damping_json(&answer),
        Format::Csv => report::advice::min_damping_csv(&answer),
    };
    Ok((text, answer.status))
}

fn design(args: &DesignArgs) -> anyhow::Result<(String, stickslip::query::advisor::Status)> {
    let advisor = advisor(&args.problem, args.margin)?;
    let answer = advisor.design()?;
    let text = match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report::advice::design_table(&answer, advisor.target()),
        Format::Json => report::advice::design_json(&answer),
        Format::Csv => report::advice::design_csv(&answer),
    };
    Ok((text, answer.status))
}

fn safe_region(args: &SafeRegionArgs) -> anyhow::Result<String> {
    let spec = args.problem.load_spec()?;
    let scenario = spec.scenario();
    let (design, duration) = scenario.validate().map_err(Error::from)?;
    let target = spec.design.as_ref().and_then(|d| d.margin).unwrap_or(0.0);
    if !(target.is_finite() && (0.0..=1.0).contains(&target)) {
        return Err(Error::from(InputError::new(
            "design.margin",
            target,
            "a number from 0 to 1 (the velocity margin v_min/u)",
        ))
        .into());
    }
    let section = spec.safe_region.clone().unwrap_or_default();
    let x = args.x.clone().or(section.x);
    let y = args.y.clone().or(section.y);
    let format = args.problem.format.unwrap_or(Format::Table);
    let current = |field: stickslip::problem::fields::Field| field.value_in(&design, duration.unwrap_or(0.0));
    match (x, y) {
        (Some(x), None) => {
            let axis = safe_region::axis_range(&spec, &x, "--x").map_err(Error::from)?;
            let sampled = safe_region::safe_intervals_sampled(&scenario, &axis, target)?;
            let intervals = &sampled.intervals;
            let mut csv = format!("{0}.safe_from,{0}.safe_to\n", axis.field.path());
            for (a, b) in intervals {
                csv.push_str(&format!(
                    "{},{}\n",
                    format_significant(*a, 12),
                    format_significant(*b, 12)
                ));
            }
            if let Some(dir) = &args.out {
                let title = format!(
                    "safe intervals of {} (velocity margin > {})",
                    axis.field.path(),
                    format_significant(target, 6)
                );
                let svg = report::plot::safe_intervals_svg(&sampled, &axis, target, current(axis.field), &title)
                    .map_err(anyhow::Error::msg)?;
                files::create_dir("--out", dir)?;
                files::write_all(&[
                    (&dir.join("safe-intervals.csv"), csv.clone().into_bytes()),
                    (&dir.join("safe-intervals.svg"), svg.into_bytes()),
                ])?;
            }
            Ok(match format {
                Format::Table => {
                    let mut text = report::advice::intervals_text(&axis, intervals, current(axis.field));
                    if let Some(dir) = &args.out {
                        text.push_str(&format!("written to {}\n", dir.display()));
                    }
                    text
                }
                Format::Json => {
                    let value = serde_json::json!({
                        "param": axis.field.path(),
                        "range": [axis.lo, axis.hi],
                        "safe": intervals.iter().map(|(a, b)| [*a, *b]).collect::<Vec<_>>(),
                        "current": current(axis.field),
                        "margin_target": target,
                    });
                    serde_json::to_string_pretty(&value)? + "\n"
                }
                Format::Csv => csv,
            })
        }
        (Some(x), Some(y)) => {
            let x_axis = safe_region::axis_range(&spec, &x, "--x").map_err(Error::from)?;
            let y_axis = safe_region::axis_range(&spec, &y, "--y").map_err(Error::from)?;
            if x_axis.field == y_axis.field {
                return Err(Error::from(InputError::new("--y", y, "a parameter other than --x")).into());
            }
            let region = safe_region::boundary_2d(&scenario, x_axis, y_axis, target);
            let mut csv = format!("branch,{},{}\n", x_axis.field.path(), y_axis.field.path());
            for (k, branch) in region.branches.iter().enumerate() {
                for (xv, yv) in branch {
                    csv.push_str(&format!(
                        "{},{},{}\n",
                        k + 1,
                        format_significant(*xv, 12),
                        format_significant(*yv, 12)
                    ));
                }
            }
            let points: usize = region.branches.iter().map(Vec::len).sum();
            if let Some(dir) = &args.out {
                let title = format!(
                    "safe region over {} and {} (velocity margin > {})",
                    x_axis.field.path(),
                    y_axis.field.path(),
                    format_significant(target, 6)
                );
                let svg =
                    report::plot::safe_region_svg(&region, (current(x_axis.field), current(y_axis.field)), &title)
                        .map_err(anyhow::Error::msg)?;
                files::create_dir("--out", dir)?;
                files::write_all(&[
                    (&dir.join("safe-region.csv"), csv.clone().into_bytes()),
                    (&dir.join("safe-region.svg"), svg.into_bytes()),
                ])?;
            }
            Ok(match format {
                Format::Csv => csv,
                Format::Json => {
                    let branches: Vec<Vec<[f64; 2]>> = region
                        .branches
                        .iter()
                        .map(|b| b.iter().map(|&(a, c)| [a, c]).collect())
                        .collect();
                    serde_json::to_string_pretty(&serde_json::json!({
                        "x": x_axis.field.path(), "y": y_axis.field.path(), "margin_target": target, "branches": branches,
                    }))? + "\n"
                }
                Format::Table => format!(
                    "boundary of the safe region over {} and {}: {} points on {} branch(es){}\n",
                    x_axis.field.path(),
                    y_axis.field.path(),
                    points,
                    region.branches.len(),
                    args.out
                        .as_ref()
                        .map_or(String::new(), |d| format!(", written to {}", d.display()))
                ),
            })
        }
        (None, Some(_)) => Err(Error::from(InputError::new("--y", "given without --x", "--x PATH first")).into()),
        (None, None) => {
            let beta = safe_region::chart_friction_drop(&design).map_err(Error::from)?;
            let zeta = design.damping_ratio();
            let critical = safe_region::critical_damping_ratio(beta)?;
            let curve = safe_region::universal_chart((1.5 * beta).max(3.0), 301)?;
            if let Some(dir) = &args.out {
                let mut csv = String::from("beta,critical_damping_ratio\n");
                for (b, z) in &curve {
                    csv.push_str(&format!(
                        "{},{}\n",
                        format_significant(*b, 12),
                        format_significant(*z, 12)
                    ));
                }
                let svg = report::plot::universal_chart_svg(
                    &curve,
                    (beta, zeta),
                    "universal stick-slip chart of the stiction model",
                )
                .map_err(anyhow::Error::msg)?;
                files::create_dir("--out", dir)?;
                files::write_all(&[
                    (&dir.join("universal-chart.csv"), csv.into_bytes()),
                    (&dir.join("universal-chart.svg"), svg.into_bytes()),
                ])?;
            }
            let margin = stickslip::query::margin::margin(&scenario)?;
            Ok(match format {
                Format::Json => {
                    serde_json::to_string_pretty(&serde_json::json!({
                        "beta": beta, "damping_ratio": zeta, "critical_damping_ratio": critical,
                        "velocity_margin": margin, "stick_slip": zeta < critical,
                    }))? + "\n"
                }
                Format::Csv => format!(
                    "beta,damping_ratio,critical_damping_ratio,velocity_margin\n{},{},{},{}\n",
                    format_significant(beta, 12),
                    format_significant(zeta, 12),
                    format_significant(critical, 12),
                    format_significant(margin, 12)
                ),
                Format::Table => format!(
                    "this design: β = {} (friction drop), ζ = {}\ncritical damping ratio ζ*(β) = {}: {}\n",
                    format_significant(beta, 7),
                    format_significant(zeta, 7),
                    format_significant(critical, 10),
                    if zeta > critical {
                        "no stick-slip (above the curve)"
                    } else {
                        "stick-slip (below the curve)"
                    }
                ),
            })
        }
    }
}

fn stdout_error(source: std::io::Error) -> Error {
    Error::Io {
        path: "standard output".into(),
        source,
    }
}

fn simulate(args: &SimulateArgs) -> anyhow::Result<String> {
    let problem = args.problem.load()?;
    detail(format!(
        "{} friction, {:?} engine (rtol {}, atol {}), simulated for {} s",
        problem.design.friction().model.name(),
        problem.method.engine,
        stickslip::numerics::format::format_shortest(problem.method.tolerances.rtol),
        stickslip::numerics::format::format_shortest(problem.method.tolerances.atol),
        format_significant(problem.duration, 7)
    ));
    let metrics = problem.method.metrics(&problem.design, problem.duration)?;
    metrics.undetermined_reason().into_iter().for_each(detail);
    let mut files: Vec<(&Path, Vec<u8>)> = Vec::new();
    if args.series.is_some() || args.plot.is_some() {
        problem.check_series_size().map_err(Error::from)?;
        let samples = problem
            .method
            .sample(&problem.design, problem.duration, problem.output_step)?;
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
    files::write_all(&files)?;
    Ok(match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report::table::simulation_table(problem.title.as_deref(), &problem.design, &metrics),
        Format::Json => report::metrics_json(&metrics),
        Format::Csv => report::csv::metrics_csv(&metrics),
    })
}

/// A progress bar on stderr for long sweeps; hidden when stderr is not a terminal.
fn progress_bar(points: u64) -> ProgressBar {
    if points < 200_000 || verbosity() == 0 {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(points), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} points, {per_sec}, eta {eta}") {
        bar.set_style(style);
    }
    bar
}

/// What `sweep --shard` writes beside its rows so that `merge` can check and order the parts.
#[derive(Debug, serde::Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct ShardManifest {
    shard: u64,
    shards: u64,
    points: u64,
    first_point: u64,
    end_point: u64,
    format: String,
    /// FNV-1a hash of the effective problem (after --set), so parts of different sweeps are not joined.
    problem_hash: String,
    /// Rows in the rows file (`end_point - first_point`).
    rows: u64,
    /// FNV-1a hash of the rows file's bytes, so a damaged or replaced file is refused.
    checksum: String,
}

/// A 64-bit FNV-1a hash in the 16 hex digits of a manifest.
fn hex_fnv1a(bytes: &[u8]) -> String {
    format!("{:016x}", files::fnv1a(files::FNV1A_START, bytes))
}

/// The most worker threads: a CPU-bound sweep gains nothing from more than a
/// few per core, and every thread costs a stack (100 000 of them hung).
fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    (4 * cores).max(64)
}

fn sweep(args: &SweepArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    let spec = args.problem.load_spec()?;
    spec.refuse_overrides_of_axes(&args.problem.overrides, &["sweep"])?;
    let sweep = Sweep::from_spec(&spec).map_err(Error::from)?;
    let format = match args.problem.format.unwrap_or(Format::Csv) {
        Format::Csv => RowFormat::Csv,
        Format::Json => RowFormat::Json,
        Format::Table => {
            return Err(Error::from(InputError::new(
                "--format",
                "table",
                "csv or json (a sweep writes rows)",
            ))
            .into())
        }
    };
    let shard = match args.shard {
        Some(shard) => Some(shard),
        None => Shard::from_environment(args.shards, |name| std::env::var(name).ok()).map_err(Error::from)?,
    };
    if let (None, Some(n)) = (shard, args.shards) {
        // Outside a job array no variable picks the part: running all of them is not what was asked.
        return Err(Error::from(InputError::new(
            "--shards",
            n,
            "given inside a job array only (JOB_COMPLETION_INDEX or SLURM_ARRAY_TASK_ID set); use --shard K/N to run one part by hand",
        ))
        .into());
    }
    if shard.is_some() && args.out.is_none() {
        return Err(Error::from(InputError::new(
            "--out",
            "missing",
            "a directory: merge joins the shards' directories",
        ))
        .into());
    }
    if args.plot && args.out.is_none() {
        return Err(Error::from(InputError::new(
            "--out",
            "missing",
            "a directory for the figures of --plot",
        ))
        .into());
    }
    if let Some(n) = args.threads.filter(|&n| n == 0 || n > max_threads()) {
        return Err(Error::from(InputError::new(
            "--threads",
            n,
            format!("a whole number from 1 to {} (4 per core, at least 64)", max_threads()),
        ))
        .into());
    }
    let total = sweep.grid().len();
    let range = shard.map_or(0..total, |s| s.range(total));
    let workers = Workers::new(args.threads)?;
    {
        sweep.validate(range.clone(), &workers)?;
        // Figures are computed before any rows, so that a bad figure fails the run early.
        let mut figures = Vec::new();
        if args.plot {
            let specs = if spec.figure.is_empty() {
                default_figures(&sweep)
            } else {
                spec.figure.clone()
            };
            for figure in validate_figures(&sweep, &specs).map_err(Error::from)? {
                let data = figure.data();
                let surface = report::plot::sweep_surface_svg(&data).map_err(anyhow::Error::msg)?;
                let map = report::plot::sweep_map_svg(&data).map_err(anyhow::Error::msg)?;
                figures.push((format!("{}-surface.svg", data.name), surface));
                figures.push((format!("{}-map.svg", data.name), map));
            }
        }
        let bar = progress_bar(range.end - range.start);
        let progress = |n: u64| bar.inc(n);
        let write_rows = |sink: &mut dyn Write| -> Result<(), Error> {
            let frame = |sink: &mut dyn Write, text: &str| {
                sink.write_all(text.as_bytes()).map_err(|source| Error::Io {
                    path: "sweep output".into(),
                    source,
                })
            };
            frame(sink, &format.head(sweep.grid()))?;
            sweep.write_rows(range.clone(), &format, sink, &progress, &workers)?;
            frame(sink, format.tail())
        };
        match &args.out {
            None => {
                let mut buffered = std::io::BufWriter::with_capacity(1 << 20, stdout);
                write_rows(&mut buffered)?;
                buffered.flush().map_err(stdout_error)?;
            }
            Some(dir) => {
                let rows_path = dir.join(format!("sweep.{}", format.extension()));
                let manifest_path = dir.join("shard.json");
                // Every output is checked before the rows are computed (a figure or the
                // manifest may be a link to the problem file); a directory created
                // for them is removed again on failure.
                let figure_paths: Vec<PathBuf> = figures.iter().map(|(name, _)| dir.join(name)).collect();
                let mut paths: Vec<&Path> = vec![&rows_path];
                paths.extend(figure_paths.iter().map(PathBuf::as_path));
                if shard.is_some() {
                    paths.push(&manifest_path);
                }
                let out_dir = files::OutputDir::create("--out", dir)?;
                files::check_outputs(&paths)?;
                let mut rows = AtomicFile::create(&rows_path)?;
                write_rows(&mut rows)?;
                let checksum = format!("{:016x}", rows.fnv1a());
                // Rows, figures and manifest replace the earlier ones together or not at all.
                let mut files = vec![rows];
                for ((_, svg), path) in figures.iter().zip(&figure_paths) {
                    files.push(AtomicFile::with_bytes(path, svg.as_bytes())?);
                }
                if let Some(shard) = shard {
                    let manifest = ShardManifest {
                        shard: shard.index,
                        shards: shard.count,
                        points: total,
                        first_point: range.start,
                        end_point: range.end,
                        format: format.extension().to_string(),
                        problem_hash: hex_fnv1a(toml::to_string(&spec).unwrap_or_default().as_bytes()),
                        rows: range.end - range.start,
                        checksum,
                    };
                    let json = serde_json::to_string_pretty(&manifest)? + "\n";
                    files.push(AtomicFile::with_bytes(&manifest_path, json.as_bytes())?);
                }
                files::commit_all(files)?;
                out_dir.keep();
                note(format!(
                    "wrote {} ({} points){}",
                    rows_path.display(),
                    range.end - range.start,
                    if figures.is_empty() {
                        String::new()
                    } else {
                        format!(" and {} figures", figures.len())
                    }
                ));
            }
        }
        bar.finish_and_clear();
        Ok(())
    }
}

fn report(args: &ReportArgs) -> anyhow::Result<()> {
    let spec = load_spec(&args.file, &args.overrides)?;
    spec.refuse_overrides_of_axes(&args.overrides, &["envelope"])?;
    let guideline = Guideline::compute(&spec)?;
    let mut command = format!("stickslip report {}", args.file.display());
    for o in &args.overrides {
        command.push_str(&format!(" --set {}", o.written));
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
    note(format!(
        "wrote {} and {} with {} figures",
        args.out.join("report.html").display(),
        args.out.join("report.md").display(),
        figures.len()
    ));
    Ok(())
}

/// The largest `shard.json` merge reads: a real one is a few hundred bytes.
const MAX_MANIFEST: u64 = 64 << 10;
/// The longest line of a rows file merge reads: a row of every field and
/// metric is well under 4 KiB; a longer line is damage, not data.
const MAX_ROW: usize = 1 << 20;

/// `path` made absolute, with symbolic links and `..` resolved as far as it exists.
fn resolved(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut existing = absolute.as_path();
    let mut rest = Vec::new();
    loop {
        if let Ok(canonical) = std::fs::canonicalize(existing) {
            return rest.iter().rev().fold(canonical, |p, name| p.join(name));
        }
        match (existing.file_name(), existing.parent()) {
            (Some(name), Some(parent)) => {
                rest.push(name.to_owned());
                existing = parent;
            }
            _ => return absolute,
        }
    }
}

/// An error of merge that names the shard directory and what is wrong with it.
fn bad_shard(dir: &Path, what: impl std::fmt::Display, allowed: impl Into<String>) -> anyhow::Error {
    Error::from(InputError::new("merge", format!("{}: {what}", dir.display()), allowed)).into()
}

/// A manifest that cannot describe a part of a real sweep.
fn check_manifest(m: &ShardManifest, dir: &Path) -> anyhow::Result<()> {
    if m.shards == 0 || !(1..=m.shards).contains(&m.shard) {
        return Err(bad_shard(
            dir,
            format!("shard {} of {}", m.shard, m.shards),
            "a shard K of N with 1 ≤ K ≤ N, as sweep --shard K/N wrote it",
        ));
    }
    if m.format != "csv" && m.format != "json" {
        return Err(bad_shard(dir, format!("format {:?}", m.format), "\"csv\" or \"json\""));
    }
    let range = Shard {
        index: m.shard,
        count: m.shards,
    }
    .range(m.points);
    if (m.first_point, m.end_point) != (range.start, range.end) || m.rows != range.end - range.start {
        return Err(bad_shard(
            dir,
            format!("points {} to {} ({} rows)", m.first_point, m.end_point, m.rows),
            format!(
                "points {} to {} ({} rows), shard {} of {} of a sweep of {} points",
                range.start,
                range.end,
                range.end - range.start,
                m.shard,
                m.shards,
                m.points
            ),
        ));
    }
    Ok(())
}

fn merge(args: &MergeArgs) -> anyhow::Result<()> {
    let mut parts = Vec::new();
    for dir in &args.shards {
        let manifest_path = dir.join("shard.json");
        if !manifest_path.exists() {
            return Err(Error::from(InputError::new(
                "merge",
                dir.display(),
                "an output directory of `sweep --shard K/N --out DIR` (it holds shard.json)",
            ))
            .into());
        }
        let text = files::read_input(&manifest_path, MAX_MANIFEST)?;
        let manifest: ShardManifest = serde_json::from_str(&text).map_err(|e| Error::Syntax {
            origin: manifest_path.display().to_string(),
            message: format!("not a shard manifest: {e}"),
        })?;
        check_manifest(&manifest, dir)?;
        parts.push((manifest, dir.as_path()));
    }
    // Checked before anything is created: --out among the shards would overwrite one.
    let out = resolved(&args.out);
    for dir in &args.shards {
        let shard = resolved(dir);
        if out.starts_with(&shard) || shard.starts_with(&out) {
            return Err(Error::from(InputError::new(
                "--out",
                args.out.display(),
                format!(
                    "a directory apart from the shards' (it is, lies in or holds the shard directory {})",
                    dir.display()
                ),
            ))
            .into());
        }
    }
    parts.sort_by_key(|(m, _)| m.shard);
    let first = &parts[0].0;
    for (m, dir) in &parts {
        if (m.shards, m.points, &m.format, &m.problem_hash)
            != (first.shards, first.points, &first.format, &first.problem_hash)
        {
            return Err(Error::from(InputError::new(
                "merge",
                dir.display(),
                "shards of the same sweep (same problem, --set, format and shard count)",
            ))
            .into());
        }
    }
    // Compared without building 1..=N: N comes from a file and may be 2^64 - 1.
    let indices: Vec<u64> = parts.iter().map(|(m, _)| m.shard).collect();
    if !indices.iter().copied().eq(1..=first.shards) {
        return Err(Error::from(InputError::new(
            "merge",
            format!("shards {indices:?}"),
            format!("each of the shards 1 to {} exactly once", first.shards),
        ))
        .into());
    }
    let name = format!("sweep.{}", first.format);
    // The shards' rows are read only after the output is created: protect them now.
    for (_, dir) in &parts {
        files::protect_input(&dir.join(&name));
    }
    let out_dir = files::OutputDir::create("--out", &args.out)?;
    let out_path = args.out.join(&name);
    let mut out = AtomicFile::create(&out_path)?;
    let json = first.format == "json";
    let (open, close) = json_frame();
    if json {
        out.write_all(open.as_bytes()).map_err(|e| io_error(&out_path, e))?;
    }
    let mut header: Option<Vec<u8>> = None;
    let mut written = 0u64;
    for (m, dir) in &parts {
        let rows_path = dir.join(&name);
        let file = match std::fs::File::open(&rows_path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(bad_shard(
                    dir,
                    format!("no {name}"),
                    "a shard directory as the sweep wrote it",
                ))
            }
            opened => opened.map_err(|e| io_error(&rows_path, e))?,
        };
        let mut reader = std::io::BufReader::with_capacity(1 << 20, file);
        let mut line = Vec::new();
        let mut hash = files::FNV1A_START;
        let (mut rows, mut lines, mut closed) = (0u64, 0u64, false);
        loop {
            line.clear();
            let n = std::io::Read::take(&mut reader, MAX_ROW as u64 + 1)
                .read_until(b'\n', &mut line)
                .map_err(|e| io_error(&rows_path, e))?;
            if n == 0 {
                break;
            }
            hash = files::fnv1a(hash, &line);
            lines += 1;
            if line.len() > MAX_ROW {
                return Err(bad_shard(
                    dir,
                    format!("line {lines} of {name} is longer than {MAX_ROW} bytes"),
                    "rows as the sweep wrote them",
                ));
            }
            if line.last() != Some(&b'\n') {
                return Err(bad_shard(
                    dir,
                    format!("{name} ends inside line {lines}"),
                    "a whole rows file as the sweep wrote it (this one was cut short)",
                ));
            }
            if closed {
                return Err(bad_shard(
                    dir,
                    format!("line {lines} of {name} follows the closing ]"),
                    "a JSON array and nothing after it",
                ));
            }
            if lines == 1 {
                let expected = if json { open.as_bytes() } else { line.as_slice() };
                match &header {
                    _ if line != expected => {
                        return Err(bad_shard(
                            dir,
                            format!("{name} does not begin with \"[\""),
                            "a JSON array",
                        ))
                    }
                    Some(h) if !json && *h != line => {
                        return Err(bad_shard(
                            dir,
                            format!("the header of {name} differs from the first shard's"),
                            "the same columns in every shard",
                        ))
                    }
                    Some(_) => {}
                    None => {
                        if !json {
                            out.write_all(&line).map_err(|e| io_error(&out_path, e))?;
                        }
                        header = Some(line.clone());
                    }
                }
                continue;
            }
            if json && line == close.as_bytes() {
                closed = true;
                continue;
            }
            rows += 1;
            if rows > m.rows {
                return Err(bad_shard(
                    dir,
                    format!("{name} has more than {} rows", m.rows),
                    format!("{} rows, as its shard.json says", m.rows),
                ));
            }
            let body = &line[..line.len() - 1];
            if json {
                let row = body.strip_suffix(b",").unwrap_or(body);
                if !serde_json::from_slice::<serde_json::Value>(row).is_ok_and(|v| v.is_object()) {
                    return Err(bad_shard(
                        dir,
                        format!("line {lines} of {name} is not a JSON object"),
                        "one JSON object per row",
                    ));
                }
                written += 1;
                let comma = if written < first.points { ",\n" } else { "\n" };
                out.write_all(row).map_err(|e| io_error(&out_path, e))?;
                out.write_all(comma.as_bytes()).map_err(|e| io_error(&out_path, e))?;
            } else {
                let columns = |l: &[u8]| l.iter().filter(|&&b| b == b',').count();
                if header.as_deref().map(columns) != Some(columns(&line)) {
                    return Err(bad_shard(
                        dir,
                        format!("line {lines} of {name} has another number of columns than the header"),
                        "one value per column in every row",
                    ));
                }
                written += 1;
                out.write_all(&line).map_err(|e| io_error(&out_path, e))?;
            }
        }
        if json && !closed && lines > 0 {
            return Err(bad_shard(
                dir,
                format!("{name} has no closing \"]\""),
                "a whole JSON array",
            ));
        }
        if rows != m.rows {
            return Err(bad_shard(
                dir,
                format!("{name} has {rows} rows"),
                format!("{} rows, as its shard.json says (a truncated or edited shard)", m.rows),
            ));
        }
        let checksum = format!("{hash:016x}");
        if checksum != m.checksum {
            return Err(bad_shard(
                dir,
                format!("{name} has checksum {checksum}"),
                format!(
                    "the checksum {} of its shard.json (the file changed after the sweep wrote it)",
                    m.checksum
                ),
            ));
        }
    }
    if json {
        out.write_all(close.as_bytes()).map_err(|e| io_error(&out_path, e))?;
    }
    out.commit()?;
    out_dir.keep();
    note(format!(
        "wrote {} ({written} points from {} shards)",
        out_path.display(),
        parts.len()
    ));
    Ok(())
}

fn io_error(path: &Path, source: std::io::Error) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The exit code for an error: 2 for bad input, 1 for anything else.
pub fn exit_code(error: &anyhow::Error) -> i32 {
    match error.downcast_ref::<Error>() {
        Some(e) if e.is_input_error() => 2,
        _ => 1,
    }
}
