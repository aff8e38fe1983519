use std::io::Write;
use std::process::ExitCode;

use clap::Parser;

mod cli;
use cli::{exit_code, run, Cli};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version go to stdout: a failure to write them is a failure.
        Err(e) if !e.use_stderr() => {
            let written = e.print().and_then(|()| std::io::stdout().flush());
            return match written {
                Ok(()) => ExitCode::SUCCESS,
                Err(source) if source.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(source) => {
                    eprintln!("error: standard output: {source}");
                    ExitCode::FAILURE
                }
            };
        }
        Err(e) => e.exit(),
    };
    // Before any thread starts, so that every thread inherits the blocked signals.
    if !cli.command.handles_signals() {
        stickslip::io::files::clean_up_on_signals();
    }
    let mut stdout = std::io::stdout().lock();
    // The last line may still sit in stdout's buffer: a failure to flush it is a failure to write.
    let result = run(&cli, &mut stdout).and_then(|()| {
        stdout
            .flush()
            .map_err(|source| stickslip::Error::io("standard output", source).into())
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that stops early (`| head`) is not an error of ours.
        Err(error) if is_broken_pipe(&error) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::from(exit_code(&error) as u8)
        }
    }
}

fn is_broken_pipe(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
