//! The command line: raw arguments (clap) → a validated problem → results →
//! rendered text on stdout and files written atomically. This file holds the
//! arguments and the dispatch; what the commands share is in `shared.rs`, and
//! each command lives in its own file, over the library's queries, renderers
//! and file writer.

mod advise;
mod check;
mod compare;
mod identify;
mod merge;
mod report;
mod risk;
mod safe_region;
#[cfg(feature = "serve")]
mod serve;
mod shared;
mod simulate;
mod sweep;

use std::io::Write;
use std::path::Path;

use clap::{Parser, Subcommand};

use stickslip::error::Error;
use stickslip::model::units::Units;
use stickslip::problem::overrides::Override;
use stickslip::problem::spec::ProblemSpec;

use shared::{stdout_error, Verbosity};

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

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate one design and print its stick-slip metrics.
    #[command(
        after_help = "Example:\n  stickslip simulate problems/seed-sample.toml --set system.damping_ratio=0.3 --format json"
    )]
    Simulate(simulate::SimulateArgs),
    /// Evaluate every point of the problem's [sweep] grid; CSV or JSON rows, optional figures.
    #[command(
        after_help = "Examples:\n  stickslip sweep problems/seed-sweep.toml --out results --plot\n  stickslip sweep problems/seed-sweep.toml --shard 2/4 --out results/shard-2\n  stickslip merge results/shard-* --out results/all"
    )]
    Sweep(sweep::SweepArgs),
    /// The same design under several friction models, metrics side by side with relative differences to the first.
    #[command(after_help = "Example:\n  stickslip compare problems/lugre-1995.toml --models lugre,stiction,stribeck")]
    Compare(compare::CompareArgs),
    /// The least damping that removes stick-slip, with a required margin, over the envelope.
    #[command(after_help = "Example:\n  stickslip min-damping problems/min-damping.toml --margin 0.1 --format json")]
    MinDamping(advise::MinDampingArgs),
    /// The cheapest change of the [[design.vary]] parameters that removes stick-slip over the envelope.
    #[command(after_help = "Example:\n  stickslip design problems/design-slideway.toml --format json")]
    Design(advise::DesignArgs),
    /// Safe intervals of one parameter (--x), the boundary in two (--x, --y), or the universal ζ*(β) chart.
    #[command(
        after_help = "Examples:\n  stickslip safe-region problems/safe-region.toml --x system.drive_velocity\n  stickslip safe-region problems/safe-region.toml --x friction.static_ratio --y system.damping_ratio --out maps\n  stickslip safe-region problems/safe-region.toml --out maps"
    )]
    SafeRegion(safe_region::SafeRegionArgs),
    /// The probability of stick-slip when parameters follow the [uncertainty] distributions, and which spread matters.
    #[command(
        after_help = "Examples:\n  stickslip risk problems/risk-slideway.toml --format json\n  stickslip risk problems/risk-slideway.toml --out figures"
    )]
    Risk(risk::RiskArgs),
    /// A guideline report (self-contained HTML and Markdown with SVG figures) that checks the paper's conclusions.
    #[command(after_help = "Example:\n  stickslip report problems/guideline-report.toml --out report")]
    Report(report::ReportArgs),
    /// Fit friction and damping to a measurement (a time record, a friction curve or the cycle's period and sticking time).
    #[command(
        after_help = "Examples:\n  stickslip identify problems/identify-rig.toml --out fitted\n  stickslip identify problems/identify-rig.toml --then min-damping --format json"
    )]
    Identify(identify::IdentifyArgs),
    /// Check a problem file and report every problem at once.
    #[command(after_help = "Example:\n  stickslip check problems/design-slideway.toml --set design.margin=0.2")]
    Check(check::CheckArgs),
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
    Merge(merge::MergeArgs),
    /// The design explorer in the browser: a local HTTP server with the page and its JSON API.
    #[cfg(feature = "serve")]
    #[command(after_help = "Example:\n  stickslip serve problems/seed-sample.toml --port 8765")]
    Serve(serve::ServeArgs),
}

/// Run a parsed command line, writing results to `stdout` and files atomically.
pub fn run(cli: &Cli, stdout: &mut dyn Write) -> anyhow::Result<()> {
    let verbosity = if cli.quiet {
        Verbosity::Quiet
    } else if cli.verbose {
        Verbosity::Verbose
    } else {
        Verbosity::Notes
    };
    let started = std::time::Instant::now();
    let result = run_command(cli, verbosity, stdout).map_err(|e| located(e, cli.command.problem()));
    verbosity.detail(format!(
        "took {} s",
        stickslip::numerics::format::format_significant(started.elapsed().as_secs_f64(), 3)
    ));
    result
}

fn run_command(cli: &Cli, verbosity: Verbosity, stdout: &mut dyn Write) -> anyhow::Result<()> {
    match &cli.command {
        Command::Simulate(args) => {
            let text = simulate::simulate(args, verbosity)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
        }
        Command::Sweep(args) => sweep::sweep(args, verbosity, stdout)?,
        Command::Merge(args) => merge::merge(args, verbosity)?,
        Command::Report(args) => report::report(args, verbosity)?,
        Command::Check(args) => check::check(args, stdout)?,
        Command::Completions { shell } => {
            let mut command = <Cli as clap::CommandFactory>::command();
            // clap_complete panics on a failed write: generate into memory, then write.
            let mut script = Vec::new();
            clap_complete::generate(*shell, &mut command, "stickslip", &mut script);
            stdout.write_all(&script).map_err(stdout_error)?;
        }
        Command::Schema => {
            let schema = stickslip::problem::spec::json_schema();
            writeln!(stdout, "{}", serde_json::to_string_pretty(&schema)?).map_err(stdout_error)?;
        }
        Command::Compare(args) => {
            let text = compare::compare(args, verbosity)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
        }
        Command::MinDamping(args) => {
            let (text, status) = advise::min_damping(args)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
            advise::refuse_unverified(status)?;
        }
        Command::Design(args) => {
            let (text, status) = advise::design(args)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
            advise::refuse_unverified(status)?;
        }
        Command::Identify(args) => {
            let (text, status) = identify::identify(args, verbosity)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
            if let Some(status) = status {
                advise::refuse_unverified(status)?;
            }
        }
        Command::Risk(args) => {
            let text = risk::risk(args, verbosity)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
        }
        Command::SafeRegion(args) => {
            let text = safe_region::safe_region(args, verbosity)?;
            stdout.write_all(text.as_bytes()).map_err(stdout_error)?;
        }
        #[cfg(feature = "serve")]
        Command::Serve(args) => serve::serve(args)?,
    }
    Ok(())
}

impl Command {
    /// Whether the command stops on Ctrl-C by itself (`serve` shuts down gracefully and
    /// writes no files), so that the process-wide signal clean-up must not take the signal.
    pub fn handles_signals(&self) -> bool {
        #[cfg(feature = "serve")]
        if matches!(self, Command::Serve(_)) {
            return true;
        }
        false
    }

    /// The problem file and `--set` overrides of a command that reads one.
    fn problem(&self) -> Option<(&Path, &[Override])> {
        let (file, overrides) = match self {
            Command::Simulate(a) => (&a.problem.file, &a.problem.overrides),
            Command::Sweep(a) => (&a.problem.file, &a.problem.overrides),
            Command::Compare(a) => (&a.problem.file, &a.problem.overrides),
            Command::MinDamping(a) => (&a.problem.file, &a.problem.overrides),
            Command::Design(a) => (&a.problem.file, &a.problem.overrides),
            Command::SafeRegion(a) => (&a.problem.file, &a.problem.overrides),
            Command::Risk(a) => (&a.problem.file, &a.problem.overrides),
            Command::Identify(a) => (&a.problem.file, &a.problem.overrides),
            Command::Report(a) => (&a.file, &a.overrides),
            Command::Check(a) => (&a.file, &a.overrides),
            #[cfg(feature = "serve")]
            Command::Serve(a) => return a.file.as_deref().map(|file| (file, &[] as &[Override])),
            Command::Completions { .. } | Command::Schema | Command::Merge(_) => return None,
        };
        Some((file.as_path(), overrides.as_slice()))
    }
}

/// A bad value says where it came from: the problem file, or the `--set`
/// that wrote it ([`stickslip::commands::origin`]), named as the file's units
/// name it ([`stickslip::model::units::Units::speak_error`]).
fn located(error: anyhow::Error, problem: Option<(&Path, &[Override])>) -> anyhow::Error {
    let Some((file, overrides)) = problem else {
        return error;
    };
    // The file is read again only to name its units; a file that cannot be read is linear.
    let units = shared::read_problem(file).map_or(Units::Linear, |text| ProblemSpec::units_of(&text, overrides));
    // Only an error of the library's own at the top: a context around one is kept as it is.
    let is_own = error.chain().next().is_some_and(|e| e.is::<Error>());
    let error = match units {
        Units::Rotary if is_own => match error.downcast::<Error>() {
            Ok(e) => anyhow::Error::from(units.speak_error(e)),
            Err(error) => error,
        },
        _ => error,
    };
    let origin = error
        .downcast_ref::<Error>()
        .and_then(|e| stickslip::commands::origin(e, &file.display().to_string(), overrides));
    match origin {
        Some(origin) => error.context(origin),
        None => error,
    }
}

/// The exit code for an error: 2 for bad input, 1 for anything else.
pub fn exit_code(error: &anyhow::Error) -> i32 {
    match error.downcast_ref::<Error>() {
        Some(e) if e.is_input_error() => 2,
        _ => 1,
    }
}
