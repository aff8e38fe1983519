//! `stickslip sweep`: every point of the `[sweep]` grid as CSV or JSON rows,
//! all or one shard of them, with figures on request.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use stickslip::error::{Error, InputError};
use stickslip::io::files::{self, AtomicFile};
use stickslip::problem::spec::ProblemSpec;
use stickslip::query::figures::{default_figures, validate_figures};
use stickslip::query::sweep::{EvaluatedPoints, Sweep, Workers};
use stickslip::report;
use stickslip::report::parquet::{sweep_metadata, write_parquet};
use stickslip::report::rows::RowFormat;
use stickslip::report::shard::{Checksummed, Shard, ShardManifest, MANIFEST_FILE};

use super::shared::{stdout_error, ProblemArgs, SweepFormat, Verbosity};

#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub problem: ProblemArgs<SweepFormat>,
    /// Write DIR/sweep.csv (or sweep.json, sweep.parquet) instead of printing rows, and the figures with --plot.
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

/// A progress bar on stderr for long sweeps; hidden when stderr is not a terminal.
fn progress_bar(points: u64, verbosity: Verbosity) -> ProgressBar {
    if points < 200_000 || verbosity == Verbosity::Quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(points), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} points, {per_sec}, eta {eta}") {
        bar.set_style(style);
    }
    bar
}

/// What a sweep writes its rows as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Output {
    /// Text rows, on stdout or in `--out`.
    Rows(RowFormat),
    /// `--out DIR/sweep.parquet`.
    Parquet,
}

impl Output {
    fn extension(self) -> &'static str {
        match self {
            Output::Rows(format) => format.extension(),
            Output::Parquet => "parquet",
        }
    }
}

/// The error for `--format parquet` without `--out`.
fn parquet_needs_out() -> Error {
    Error::from(InputError::option(
        "--out",
        "missing",
        "a directory for --format parquet: it writes DIR/sweep.parquet (binary columns, not for standard output)",
    ))
}

/// What the options ask of a sweep, checked before anything is computed.
struct SweepPlan {
    output: Output,
    /// The part to run: `--shard`, or the one a job array's variables pick.
    shard: Option<Shard>,
    workers: Workers,
}

/// The options checked together: the format, the part, what needs `--out`, the threads.
fn plan(args: &SweepArgs) -> anyhow::Result<SweepPlan> {
    let output = match args.problem.format.unwrap_or(SweepFormat::Csv) {
        SweepFormat::Csv => Output::Rows(RowFormat::Csv),
        SweepFormat::Json => Output::Rows(RowFormat::Json),
        SweepFormat::Parquet => Output::Parquet,
        SweepFormat::Table => {
            return Err(Error::from(InputError::option(
                "--format",
                "table",
                "csv, json or parquet (a sweep writes rows)",
            ))
            .into())
        }
    };
    if output == Output::Parquet && args.out.is_none() {
        return Err(parquet_needs_out().into());
    }
    let shard = match args.shard {
        Some(shard) => Some(shard),
        None => Shard::from_environment(args.shards, |name| std::env::var(name).ok()).map_err(Error::from)?,
    };
    if let (None, Some(n)) = (shard, args.shards) {
        // Outside a job array no variable picks the part: running all of them is not what was asked.
        return Err(Error::from(InputError::option(
            "--shards",
            n,
            "given inside a job array only (JOB_COMPLETION_INDEX or SLURM_ARRAY_TASK_ID set); use --shard K/N to run one part by hand",
        ))
        .into());
    }
    if let (Some(picked), None) = (shard, &args.out) {
        let allowed = match (args.shard, std::env::var_os("SLURM_ARRAY_TASK_ID")) {
            (Some(_), _) => "a directory: merge joins the shards' directories".to_string(),
            // A job array picked the part: say how each task runs its part.
            (None, slurm) => {
                let id = if slurm.is_some() {
                    "$SLURM_ARRAY_TASK_ID"
                } else {
                    "$JOB_COMPLETION_INDEX"
                };
                format!(
                    "a directory for this task's part (the job array picks shard {}/{} here): run each task as \
                     `stickslip sweep {} --out results/shard-{id}`, then `stickslip merge results/shard-* --out results/all`",
                    picked.index,
                    picked.count,
                    args.problem.file.display(),
                )
            }
        };
        return Err(Error::from(InputError::option("--out", "missing", allowed)).into());
    }
    if args.plot && args.out.is_none() {
        return Err(Error::from(InputError::option(
            "--out",
            "missing",
            "a directory for the figures of --plot",
        ))
        .into());
    }
    let workers = Workers::for_option(args.threads, "--threads")?;
    Ok(SweepPlan { output, shard, workers })
}

/// The figures of `--plot` (the file's `[[figure]]`s, else the default pair),
/// as (file name, SVG) pairs.
fn plot_figures(spec: &ProblemSpec, sweep: &Sweep) -> anyhow::Result<Vec<(String, String)>> {
    let specs = if spec.figure.is_empty() {
        default_figures(sweep)
    } else {
        spec.figure.clone()
    };
    let mut figures = Vec::new();
    for figure in validate_figures(sweep, &specs).map_err(Error::from)? {
        let data = figure.data();
        let surface = report::plot::sweep_surface_svg(&data).map_err(anyhow::Error::msg)?;
        let map = report::plot::sweep_map_svg(&data).map_err(anyhow::Error::msg)?;
        figures.push((format!("{}-surface.svg", data.name), surface));
        figures.push((format!("{}-map.svg", data.name), map));
    }
    Ok(figures)
}

/// Writes the rows to `stdout`, or the rows, figures and shard manifest into `--out`.
pub fn sweep(args: &SweepArgs, verbosity: Verbosity, stdout: &mut dyn Write) -> anyhow::Result<()> {
    // The text is read once: it is parsed and, for Parquet, kept in the file's metadata.
    let (text, spec) = args.problem.load_text_and_spec()?;
    spec.refuse_overrides_of_axes(&args.problem.overrides, &["sweep"])?;
    let sweep = Sweep::from_spec(&spec).map_err(Error::from)?;
    let SweepPlan { output, shard, workers } = plan(args)?;
    let total = sweep.grid().len();
    let range = shard.map_or(0..total, |s| s.range(total));
    {
        sweep.validate(range.clone(), &workers)?;
        // Figures are computed before any rows, so that a bad figure fails the run early.
        let figures = if args.plot {
            plot_figures(&spec, &sweep)?
        } else {
            Vec::new()
        };
        let bar = progress_bar(range.end - range.start, verbosity);
        let progress = |n: u64| bar.inc(n);
        // `io_error` names the destination in a failed write (a full disk, a closed pipe).
        let write_rows = |sink: &mut dyn Write, format: RowFormat, io_error: &dyn Fn(std::io::Error) -> Error| {
            let frame = |sink: &mut dyn Write, text: &str| sink.write_all(text.as_bytes()).map_err(io_error);
            frame(sink, &format.head(&sweep))?;
            // The library writes nothing but the sink, so its I/O errors are the sink's.
            sweep
                .write_rows(range.clone(), &format.rows(&sweep), sink, &progress, &workers)
                .map_err(|e| match e {
                    Error::Io { source, .. } => io_error(source),
                    e => e,
                })?;
            frame(sink, format.tail())
        };
        let write_parquet = |file: &mut (dyn Write + Send), path: &Path| -> Result<(), Error> {
            let overrides: Vec<&str> = args.problem.overrides.iter().map(|o| o.written()).collect();
            write_parquet(
                file,
                path,
                &sweep.columns(),
                &sweep_metadata(&text, &overrides),
                |rows| {
                    let mut drain = |points: &EvaluatedPoints| {
                        points
                            .iter()
                            .try_for_each(|(values, metrics)| rows.push(values, metrics))
                    };
                    sweep.evaluate_points(range.clone(), &workers, &mut drain, &progress)
                },
            )?;
            Ok(())
        };
        match (&args.out, output) {
            (None, Output::Parquet) => return Err(parquet_needs_out().into()),
            (None, Output::Rows(format)) => {
                let mut buffered = std::io::BufWriter::with_capacity(1 << 20, stdout);
                write_rows(&mut buffered, format, &stdout_error)?;
                buffered.flush().map_err(stdout_error)?;
            }
            (Some(dir), output) => {
                let rows_path = dir.join(format!("sweep.{}", output.extension()));
                let manifest_path = dir.join(MANIFEST_FILE);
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
                let write = |sink: &mut (dyn Write + Send)| match output {
                    Output::Rows(format) => write_rows(sink, format, &|source| Error::io(&rows_path, source)),
                    Output::Parquet => write_parquet(sink, &rows_path),
                };
                // Only a shard's manifest needs the checksum, and hashing is serial.
                let checksum = match shard {
                    Some(_) => {
                        let mut hashed = Checksummed::new(&mut rows);
                        write(&mut hashed)?;
                        Some(hashed.hash())
                    }
                    None => {
                        write(&mut rows)?;
                        None
                    }
                };
                // Rows, figures and manifest replace the earlier ones together or not at all.
                let mut files = vec![rows];
                for ((_, svg), path) in figures.iter().zip(&figure_paths) {
                    files.push(AtomicFile::with_bytes(path, svg.as_bytes())?);
                }
                if let (Some(shard), Some(checksum)) = (shard, checksum) {
                    let manifest = ShardManifest::new(shard, total, output.extension(), &spec, checksum);
                    let json = manifest.to_json();
                    files.push(AtomicFile::with_bytes(&manifest_path, json.as_bytes())?);
                }
                files::commit_all(files)?;
                out_dir.keep();
                let points = range.end - range.start;
                verbosity.note(format!(
                    "wrote {} ({}){}",
                    rows_path.display(),
                    match shard {
                        Some(s) => format!("shard {}/{}: {points} of {total} points", s.index, s.count),
                        None => format!("{points} points"),
                    },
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
