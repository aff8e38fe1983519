//! What each command answers, for every front end: the command line, the
//! Python package and the browser explorer's server all call these, so that
//! the same problem gives the same numbers, the same JSON and the same error
//! message whichever of them asked.
//!
//! A function here takes a parsed problem ([`ProblemSpec`](crate::problem::spec::ProblemSpec))
//! and the command's options, runs the queries and returns the answer with its
//! renderings. Nothing here reads or writes a file or prints: a front end
//! decides where the text and the figures go.
//!
//! - [`advice`]: the advisor with a margin given beside the file (min-damping, design).
//! - [`safe_region`]: safe intervals of one parameter, the boundary over two, or the universal chart.
//! - [`guideline`]: the guideline report as HTML and Markdown with its figures.
//! - [`identify`]: a query run on the identified model, the combined JSON, the fit's files.
//! - [`risk`]: the probability of stick-slip under uncertain parameters.
//! - [`origin`]: where a bad value came from, the prefix of every error message.

pub mod advice;
pub mod check;
pub mod guideline;
pub mod identify;
pub mod risk;
pub mod safe_region;

use crate::error::{Error, Place};
use crate::problem::overrides::Override;

/// Where the bad value of `error` came from, as the prefix of its message: the
/// problem file `file`, or the override that wrote the value
/// (`problems/x.toml: system.mass = -1: must be …`, `--set system.mass=-1: …`).
/// `None` when the error names its own origin already: a flag, an environment
/// variable, a syntax error's or an I/O error's file.
pub fn origin(error: &Error, file: &str, overrides: &[Override]) -> Option<String> {
    let written = |path: &str| overrides.iter().rev().find(|o| o.path() == path);
    match error {
        // Not a value of the problem: an option, an environment variable, a path name themselves.
        Error::Input(e) if e.place != Place::Problem => None,
        // Each field of the error (a derived quantity names several:
        // `system.damping_ratio, system.stiffness, system.mass`) from the
        // override that wrote it last, or from the file.
        Error::Input(e) => {
            let mut sources: Vec<String> = Vec::new();
            let mut from_file = false;
            for field in e.field.split(", ") {
                let wrote = |o: &&Override| {
                    let p = o.path();
                    field == p || field.starts_with(&format!("{p}.")) || field.starts_with(&format!("{p}["))
                };
                match overrides.iter().rev().find(wrote) {
                    Some(o) => {
                        let source = o.shown().to_string();
                        if !sources.contains(&source) {
                            sources.push(source);
                        }
                    }
                    None => from_file = true,
                }
            }
            if from_file {
                sources.insert(0, file.to_string());
            }
            Some(sources.join(", "))
        }
        // A bad point of an axis that a --set wrote (`--set sweep.friction.mu=[…]`).
        Error::SweepPoint { reason, .. } => Some(match reason.as_ref() {
            Error::Input(e) => match written(&format!("sweep.{}", e.field)) {
                Some(o) => o.shown().to_string(),
                None => file.to_string(),
            },
            _ => file.to_string(),
        }),
        Error::Several(_) => Some(file.to_string()),
        _ => None,
    }
}

/// The whole message of `error` as the command line prints it after `error: `:
/// [`origin`], then the error and its causes, joined by `: `.
pub fn message(error: &Error, file: &str, overrides: &[Override]) -> String {
    let mut text = origin(error, file, overrides).map(|o| o + ": ").unwrap_or_default();
    text.push_str(&error.to_string());
    let mut cause = std::error::Error::source(error);
    while let Some(c) = cause {
        text.push_str(&format!(": {c}"));
        cause = c.source();
    }
    text
}
