//! The command line: raw arguments (clap) → a validated problem → results →
//! rendered text on stdout and files written atomically.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::error::{Error, InputError};
use crate::exact::Motion;
use crate::figures::{default_figures, FigureData};
use crate::metrics::Metrics;
use crate::output::{self, AtomicFile};
use crate::problem::{read_text, Override, Problem, ProblemSpec};
use crate::report;
use crate::sweep::{json_frame, RowFormat, Shard, Sweep};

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
    /// Evaluate every point of the problem's [sweep] grid; CSV or JSON rows, optional figures.
    #[command(
        after_help = "Examples:\n  stickslip sweep problems/seed-sweep.toml --out results --plot\n  stickslip sweep problems/seed-sweep.toml --shard 2/4 --out results/shard-2\n  stickslip merge results/shard-* --out results/all"
    )]
    Sweep(SweepArgs),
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

impl ProblemArgs {
    fn load(&self) -> Result<Problem, Error> {
        Problem::load(&self.file, &self.overrides)
    }

    fn load_spec(&self) -> Result<ProblemSpec, Error> {
        ProblemSpec::parse(
            &read_text(&self.file)?,
            &self.file.display().to_string(),
            &self.overrides,
        )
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
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Number of parts when a job array picks the part (SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX).
    #[arg(long, value_name = "N")]
    pub shards: Option<u64>,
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
    match &cli.command {
        Command::Simulate(args) => {
            let text = simulate(args)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
        }
        Command::Sweep(args) => sweep(args, stdout)?,
        Command::Merge(args) => merge(args)?,
    }
    Ok(())
}

fn stdout_error(source: std::io::Error) -> Error {
    Error::Io {
        path: "standard output".into(),
        source,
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
    Ok(match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report::table::simulation_table(problem.title.as_deref(), &problem.design, &metrics),
        Format::Json => report::metrics_json(&metrics),
        Format::Csv => report::csv::metrics_csv(&metrics),
    })
}

/// A progress bar on stderr for long sweeps; hidden when stderr is not a terminal.
fn progress_bar(points: u64) -> ProgressBar {
    if points < 200_000 {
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
struct ShardManifest {
    shard: u64,
    shards: u64,
    points: u64,
    first_point: u64,
    end_point: u64,
    format: String,
    /// FNV-1a hash of the effective problem (after --set), so parts of different sweeps are not joined.
    problem_hash: String,
}

fn fnv1a(text: &str) -> String {
    let hash = text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    format!("{hash:016x}")
}

fn sweep(args: &SweepArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    let spec = args.problem.load_spec()?;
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
    if args.threads == Some(0) {
        return Err(Error::from(InputError::new("--threads", 0, "a whole number ≥ 1")).into());
    }
    let total = sweep.grid.len();
    let range = shard.map_or(0..total, |s| s.range(total));
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        pool = pool.num_threads(n);
    }
    let pool = pool.build()?;
    {
        sweep.validate(range.clone(), &pool)?;
        // Figures are computed before any rows, so that a bad figure fails the run early.
        let mut figures = Vec::new();
        if args.plot {
            let specs = if spec.figure.is_empty() {
                default_figures(&sweep)
            } else {
                spec.figure.clone()
            };
            for (i, figure) in specs.iter().enumerate() {
                let data = FigureData::compute(&sweep, figure, i + 1).map_err(Error::from)?;
                let surface = report::plot::sweep_surface_svg(&data).map_err(anyhow::Error::msg)?;
                let map = report::plot::sweep_map_svg(&data).map_err(anyhow::Error::msg)?;
                figures.push((format!("{}-surface.svg", data.name), surface));
                figures.push((format!("{}-map.svg", data.name), map));
            }
        }
        let bar = progress_bar(range.end - range.start);
        let progress = |n: u64| bar.inc(n);
        let write_rows = |sink: &mut dyn Write| -> Result<(), Error> {
            let (open, close) = json_frame();
            let frame = |sink: &mut dyn Write, text: &str| {
                sink.write_all(text.as_bytes()).map_err(|source| Error::Io {
                    path: "sweep output".into(),
                    source,
                })
            };
            match format {
                RowFormat::Csv => frame(sink, &sweep.csv_header())?,
                RowFormat::Json => frame(sink, open)?,
            }
            sweep.write_rows(range.clone(), format, sink, &progress, &pool)?;
            if format == RowFormat::Json {
                frame(sink, close)?;
            }
            Ok(())
        };
        match &args.out {
            None => {
                let mut buffered = std::io::BufWriter::with_capacity(1 << 20, stdout);
                write_rows(&mut buffered)?;
                buffered.flush().map_err(stdout_error)?;
            }
            Some(dir) => {
                output::create_dir(dir)?;
                let rows_path = dir.join(format!("sweep.{}", format.extension()));
                let mut file = AtomicFile::create(&rows_path)?;
                write_rows(&mut file)?;
                file.commit()?;
                for (name, svg) in &figures {
                    output::write_atomic(&dir.join(name), svg.as_bytes())?;
                }
                if let Some(shard) = shard {
                    let manifest = ShardManifest {
                        shard: shard.index,
                        shards: shard.count,
                        points: total,
                        first_point: range.start,
                        end_point: range.end,
                        format: format.extension().to_string(),
                        problem_hash: fnv1a(&toml::to_string(&spec).unwrap_or_default()),
                    };
                    let json = serde_json::to_string_pretty(&manifest)? + "\n";
                    output::write_atomic(&dir.join("shard.json"), json.as_bytes())?;
                }
                eprintln!(
                    "wrote {} ({} points){}",
                    rows_path.display(),
                    range.end - range.start,
                    if figures.is_empty() {
                        String::new()
                    } else {
                        format!(" and {} figures", figures.len())
                    }
                );
            }
        }
        bar.finish_and_clear();
        Ok(())
    }
}

fn merge(args: &MergeArgs) -> anyhow::Result<()> {
    let mut parts = Vec::new();
    for dir in &args.shards {
        let manifest_path = dir.join("shard.json");
        let manifest: ShardManifest = serde_json::from_str(&read_text(&manifest_path)?).map_err(|e| Error::Syntax {
            origin: manifest_path.display().to_string(),
            message: format!("not a shard manifest: {e}"),
        })?;
        parts.push((manifest, dir));
    }
    parts.sort_by_key(|(m, _)| m.shard);
    let first = &parts[0].0;
    let bad = |value: String, allowed: &str| -> anyhow::Error {
        Error::from(InputError::new("merge", value, allowed)).into()
    };
    for (m, dir) in &parts {
        if (m.shards, m.points, &m.format, &m.problem_hash)
            != (first.shards, first.points, &first.format, &first.problem_hash)
        {
            return Err(bad(
                dir.display().to_string(),
                "shards of the same sweep (same problem, --set, format and shard count)",
            ));
        }
    }
    let indices: Vec<u64> = parts.iter().map(|(m, _)| m.shard).collect();
    if indices != (1..=first.shards).collect::<Vec<_>>() {
        return Err(bad(
            format!("shards {indices:?}"),
            &format!("each of the shards 1 to {} exactly once", first.shards),
        ));
    }
    output::create_dir(&args.out)?;
    let name = format!("sweep.{}", first.format);
    let out_path = args.out.join(&name);
    let mut out = AtomicFile::create(&out_path)?;
    let io = |source| Error::Io {
        path: out_path.clone(),
        source,
    };
    let json = first.format == "json";
    let (open, close) = json_frame();
    let mut rows_written = 0u64;
    for (k, (_, dir)) in parts.iter().enumerate() {
        let text = read_text(&dir.join(&name))?;
        if json {
            let body = text
                .strip_prefix(open)
                .and_then(|t| t.strip_suffix(close))
                .unwrap_or(&text);
            if k == 0 {
                out.write_all(open.as_bytes()).map_err(io)?;
            }
            for line in body.lines() {
                let row = line.strip_suffix(',').unwrap_or(line);
                rows_written += 1;
                let comma = if rows_written < first.points { "," } else { "" };
                writeln!(out, "{row}{comma}").map_err(io)?;
            }
        } else {
            let mut lines = text.split_inclusive('\n');
            let header = lines.next().unwrap_or("");
            if k == 0 {
                out.write_all(header.as_bytes()).map_err(io)?;
            }
            for line in lines {
                rows_written += 1;
                out.write_all(line.as_bytes()).map_err(io)?;
            }
        }
    }
    if json {
        out.write_all(close.as_bytes()).map_err(io)?;
    }
    if rows_written != first.points {
        return Err(bad(
            format!("{rows_written} rows"),
            &format!("{} rows, one per point", first.points),
        ));
    }
    out.commit()?;
    eprintln!(
        "wrote {} ({rows_written} points from {} shards)",
        out_path.display(),
        parts.len()
    );
    Ok(())
}

/// The exit code for an error: 2 for bad input, 1 for anything else.
pub fn exit_code(error: &anyhow::Error) -> i32 {
    match error.downcast_ref::<Error>() {
        Some(e) if e.is_input_error() => 2,
        _ => 1,
    }
}
