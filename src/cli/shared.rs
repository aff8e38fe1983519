//! What the commands share: the output format, the problem-file arguments
//! and their loading, how much goes to stderr, and the errors of writing.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use stickslip::error::Error;
use stickslip::io::files;
use stickslip::problem::overrides::Override;
use stickslip::problem::spec::{Problem, ProblemSpec};

/// The value parser of an argument naming one of the library's named values
/// (`FromStr`): clap lists `names` in `--help` and in its errors, and the
/// library's own parsing turns the name given into the value.
pub fn named<T>(names: impl IntoIterator<Item = &'static str>) -> impl clap::builder::TypedValueParser<Value = T>
where
    T: std::str::FromStr<Err = String> + Clone + Send + Sync + 'static,
{
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(names).map(|name| name.parse().expect("every listed name parses"))
}

/// How much goes to stderr besides errors, as the flags chose it; handed to each command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verbosity {
    /// `--quiet`: errors only.
    Quiet,
    /// The default: notes of what was written.
    Notes,
    /// `--verbose`: also how the numbers were obtained.
    Verbose,
}

impl Verbosity {
    /// A note on stderr (what was written), unless --quiet.
    pub fn note(self, text: impl AsRef<str>) {
        if self >= Verbosity::Notes {
            eprintln!("{}", text.as_ref());
        }
    }

    /// A detail on stderr, with --verbose only.
    pub fn detail(self, text: impl AsRef<str>) {
        if self >= Verbosity::Verbose {
            eprintln!("{}", text.as_ref());
        }
    }
}

/// Output formats on stdout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Table,
    Json,
    Csv,
}

/// Output formats of `sweep`: rows as text on stdout or in `--out`, or a
/// Parquet file in `--out` only (binary columns are no terminal's text).
/// A command of its own, so the others' `--format` does not list Parquet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SweepFormat {
    Table,
    Json,
    Csv,
    Parquet,
}

/// Arguments shared by every command that reads a problem file; `F` is
/// the command's `--format` ([`Format`], or [`SweepFormat`] for `sweep`).
#[derive(Debug, Args)]
pub struct ProblemArgs<F: ValueEnum + Clone + Send + Sync + 'static = Format> {
    /// The problem file (TOML).
    pub file: PathBuf,
    /// Override a field of the problem file, e.g. --set friction.mu=0.2 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub overrides: Vec<Override>,
    /// Output format [default: table; csv for sweep; parquet for sweep --out only].
    #[arg(long, value_enum)]
    pub format: Option<F>,
}

/// The text of a problem file, at most [`stickslip::problem::spec::MAX_PROBLEM_FILE`] bytes.
pub fn read_problem(path: &Path) -> Result<String, Error> {
    files::read_input(path, stickslip::problem::spec::MAX_PROBLEM_FILE)
}

/// The problem of `file` with `overrides` applied, parsed but not yet validated.
pub fn load_spec(file: &Path, overrides: &[Override]) -> Result<ProblemSpec, Error> {
    Ok(load_text_and_spec(file, overrides)?.1)
}

/// The text of `file` as read, and [`load_spec`] of it.
pub fn load_text_and_spec(file: &Path, overrides: &[Override]) -> Result<(String, ProblemSpec), Error> {
    let text = read_problem(file)?;
    let spec = ProblemSpec::parse(&text, &file.display().to_string(), overrides)?;
    Ok((text, spec))
}

impl<F: ValueEnum + Clone + Send + Sync + 'static> ProblemArgs<F> {
    /// The validated problem of the file with the overrides applied.
    pub fn load(&self) -> Result<Problem, Error> {
        Problem::from_toml_str(
            &read_problem(&self.file)?,
            &self.file.display().to_string(),
            &self.overrides,
        )
    }

    /// The problem of the file with the overrides applied, parsed but not yet validated.
    pub fn load_spec(&self) -> Result<ProblemSpec, Error> {
        load_spec(&self.file, &self.overrides)
    }

    /// The file's text as read, and [`ProblemArgs::load_spec`] of it.
    pub fn load_text_and_spec(&self) -> Result<(String, ProblemSpec), Error> {
        load_text_and_spec(&self.file, &self.overrides)
    }
}

/// An error writing standard output.
pub fn stdout_error(source: std::io::Error) -> Error {
    Error::io("standard output", source)
}
