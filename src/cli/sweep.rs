//! `stickslip sweep`: every point of the `[sweep]` grid as CSV or JSON rows,
//! all or one shard of them, with figures on request.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use stickslip::error::{Error, InputError};
use stickslip::io::files::{self, AtomicFile};
use stickslip::query::figures::{default_figures, validate_figures};
use stickslip::query::shard::{Checksummed, Shard, ShardManifest, MANIFEST_FILE};
use stickslip::query::sweep::{Sweep, Workers};
use stickslip::report;
use stickslip::report::rows::RowFormat;

use super::shared::{stdout_error, Format, ProblemArgs, Verbosity};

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

/// Writes the rows to `stdout`, or the rows, figures and shard manifest into `--out`.
pub fn sweep(args: &SweepArgs, verbosity: Verbosity, stdout: &mut dyn Write) -> anyhow::Result<()> {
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
        return Err(Error::from(InputError::new("--out", "missing", allowed)).into());
    }
    if args.plot && args.out.is_none() {
        return Err(Error::from(InputError::new(
            "--out",
            "missing",
            "a directory for the figures of --plot",
        ))
        .into());
    }
    // The library checks the count; the user wrote it as --threads.
    let workers = Workers::new(args.threads).map_err(|e| match e {
        Error::Input(e) if e.field == "threads" => Error::from(InputError {
            field: "--threads".into(),
            ..e
        }),
        e => e,
    })?;
    let total = sweep.grid().len();
    let range = shard.map_or(0..total, |s| s.range(total));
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
        let rows = format.rows(sweep.grid());
        let bar = progress_bar(range.end - range.start, verbosity);
        let progress = |n: u64| bar.inc(n);
        let write_rows = |sink: &mut dyn Write| -> Result<(), Error> {
            let frame = |sink: &mut dyn Write, text: &str| {
                sink.write_all(text.as_bytes())
                    .map_err(|source| Error::io("sweep output", source))
            };
            frame(sink, &format.head(sweep.grid()))?;
            sweep.write_rows(range.clone(), &rows, sink, &progress, &workers)?;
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
                // Only a shard's manifest needs the checksum, and hashing is serial.
                let checksum = match shard {
                    Some(_) => {
                        let mut hashed = Checksummed::new(&mut rows);
                        write_rows(&mut hashed)?;
                        Some(hashed.hash())
                    }
                    None => {
                        write_rows(&mut rows)?;
                        None
                    }
                };
                // Rows, figures and manifest replace the earlier ones together or not at all.
                let mut files = vec![rows];
                for ((_, svg), path) in figures.iter().zip(&figure_paths) {
                    files.push(AtomicFile::with_bytes(path, svg.as_bytes())?);
                }
                if let (Some(shard), Some(checksum)) = (shard, checksum) {
                    let manifest = ShardManifest::new(shard, total, format.extension(), &spec, checksum);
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
