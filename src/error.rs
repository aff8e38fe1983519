//! Errors of the library. Bad input is an [`InputError`] that names the field,
//! the value and the allowed range; everything else is an [`Error`] variant.
//! Outcomes such as "no stick-slip" are results, never errors.

use std::fmt;
use std::path::PathBuf;

/// A value that is not allowed: where it came from, its name there, the value
/// and what is allowed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    /// Where the value came from; a front end prefixes a problem field's error
    /// with the file or the override that wrote it (`commands::message`).
    pub place: Place,
    /// The value's name where it came from: a problem-file path (`system.mass`,
    /// `design.vary[1].min`, a derived quantity naming its fields), an option
    /// (`--margin`, `threads`), an environment variable or a file's path.
    pub field: String,
    /// The value as given (or a short description such as `both given`).
    pub value: String,
    /// What is allowed, with the unit, e.g. `a finite number > 0 (kg)`.
    pub allowed: String,
}

/// Where a bad value came from, set where it is read (never guessed from its name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Place {
    /// A field of the problem, or a quantity derived from the fields it names:
    /// written by its file or by an override (`--set`, Python's `set=`), which
    /// the front end tells from its list of overrides.
    #[default]
    Problem,
    /// An option a front end takes beside the problem (`--margin`, `--out`,
    /// Python's `threads=`), named as that front end spells it.
    Option,
    /// An environment variable (`SLURM_ARRAY_TASK_ID`).
    Environment,
    /// A file or directory named by the user, as the field (an output refused
    /// for what it is, a shard's directory).
    Path,
}

impl InputError {
    /// The error for the problem field `field` holding `value`, with what is `allowed` there.
    pub fn new(field: impl Into<String>, value: impl fmt::Display, allowed: impl Into<String>) -> Self {
        InputError::at(Place::Problem, field, value, allowed)
    }

    /// The error for `field` of `place` holding `value`, with what is `allowed` there.
    pub fn at(place: Place, field: impl Into<String>, value: impl fmt::Display, allowed: impl Into<String>) -> Self {
        InputError {
            place,
            field: field.into(),
            value: readable_number(value.to_string()),
            allowed: allowed.into(),
        }
    }

    /// The error for the option `name` of a front end.
    pub fn option(name: impl Into<String>, value: impl fmt::Display, allowed: impl Into<String>) -> Self {
        InputError::at(Place::Option, name, value, allowed)
    }

    /// The error for a file or directory `path` named by the user.
    pub fn path(path: impl Into<String>, value: impl fmt::Display, allowed: impl Into<String>) -> Self {
        InputError::at(Place::Path, path, value, allowed)
    }
}

/// `f64`'s `Display` writes every digit of a huge or tiny number (`-1e300`
/// as 301 digits); such a value is shown in its shortest exponent form. The
/// number read back is the same, so nothing the user wrote is changed.
fn readable_number(text: String) -> String {
    const LONGEST_PLAIN: usize = 22;
    match text.parse::<f64>() {
        Ok(x) if text.len() > LONGEST_PLAIN && x.is_finite() => crate::numerics::format::format_shortest(x),
        _ => text,
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: must be {}", self.field, self.value, self.allowed)
    }
}

impl std::error::Error for InputError {}

/// Every failure of the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A field holds a value outside its allowed range.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The problem text is not valid TOML or does not fit the problem format.
    #[error("{origin}: {message}")]
    Syntax {
        /// Where the text came from, usually the file name.
        origin: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A measured record or curve that holds nothing to identify from (too few
    /// samples, a constant signal, no stick-slip in it): bad input, named by its file.
    #[error("{origin}: {message}")]
    Measurement {
        /// The measurement's file.
        origin: String,
        /// What the data lack.
        message: String,
    },
    /// An override of a problem's field that cannot be applied.
    #[error("{assignment}: {message}")]
    Override {
        /// The override as its front end names it ([`Override::shown`](crate::problem::overrides::Override::shown)):
        /// `--set path=value`, Python's `set={"path": value}`.
        assignment: String,
        /// Why it cannot be applied.
        message: String,
    },
    /// A point of a sweep holds a bad value.
    #[error("sweep point {index} ({parameters}): {reason}")]
    SweepPoint {
        /// The point's index in the sweep's row order, from 0.
        index: u64,
        /// The point's parameter values, `path=value` joined by commas.
        parameters: String,
        /// What is wrong with the point.
        reason: Box<Error>,
    },
    /// Several bad points of a sweep: how many, and the first of them.
    #[error("{}{}{}:\n{}", crate::error::count(*.count as usize, "bad sweep point", "bad sweep points"),
        if .checked < .total { format!(" among the {} checked of {} (an even sample)", .checked, .total) } else { String::new() },
        if (.first.len() as u64) < *.count { format!(", the first {} of them", .first.len()) } else { String::new() },
        .first.iter().map(|e| format!("    {e}")).collect::<Vec<_>>().join("\n"))]
    SweepPoints {
        /// How many points are bad.
        count: u64,
        /// How many points were checked.
        checked: u64,
        /// How many points the sweep has.
        total: u64,
        /// The first of them ([`Error::SweepPoint`]s), in row order.
        first: Vec<Error>,
    },
    /// Several problems, reported at once (`stickslip check`).
    #[error("{}:\n{}", crate::error::count(.0.len(), "problem", "problems"), .0.iter().map(|e| format!("  {e}")).collect::<Vec<_>>().join("\n"))]
    Several(Vec<Error>),
    /// A numerical method failed where it should not have.
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// An invariant of the library itself failed (a bug, not bad input): a value of
    /// its own that does not serialise, a caller passing mismatched arguments.
    #[error("internal error: {0}")]
    Internal(String),
    /// A question that has no answer for this input (a query on a model that could not be identified).
    #[error("{0}")]
    NoAnswer(String),
    /// The computation was stopped by its caller ([`crate::numerics::cancel`]):
    /// a time limit or a shutdown, not bad input.
    #[error("{}", crate::numerics::cancel::Cancelled)]
    Cancelled,
    /// A figure could not be drawn (the plotting backend's message).
    #[error("figure: {0}")]
    Figure(String),
    /// An input file named by the user (a problem file, a shard's manifest)
    /// that cannot be read: missing, a directory, no permission. Bad input.
    #[error("{}", path.display())]
    Unreadable {
        /// The file as named.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A file could not be read or written.
    #[error("{}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
}

/// `1 problem`, `3 problems`: a count with the noun in its number.
pub fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

impl From<crate::numerics::roots::Failure> for Error {
    fn from(failure: crate::numerics::roots::Failure) -> Self {
        Error::Numerical(failure.0)
    }
}

impl From<crate::numerics::cancel::Cancelled> for Error {
    fn from(_: crate::numerics::cancel::Cancelled) -> Self {
        Error::Cancelled
    }
}

impl Error {
    /// A failure reading or writing `path`: a file, or a stream named in its
    /// place (`standard output`).
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// An input file named by the user that cannot be read (bad input, exit code 2).
    pub fn unreadable(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Unreadable {
            path: path.into(),
            source,
        }
    }

    /// True when the user's input is at fault (exit code 2), false for
    /// environment failures such as I/O (exit code 1).
    pub fn is_input_error(&self) -> bool {
        match self {
            Error::Io { .. }
            | Error::Numerical(_)
            | Error::Internal(_)
            | Error::Figure(_)
            | Error::NoAnswer(_)
            | Error::Cancelled => false,
            Error::SweepPoint { reason, .. } => reason.is_input_error(),
            Error::Several(errors) | Error::SweepPoints { first: errors, .. } => {
                errors.iter().all(Error::is_input_error)
            }
            _ => true,
        }
    }
}
