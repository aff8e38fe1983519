//! `stickslip identify`: fit the model to a measurement, write the identified
//! problem (and the fit's record and figure), and optionally run min-damping or
//! design on the identified model in the same call.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use anyhow::Context;

use stickslip::commands::advice::Query;
use stickslip::commands::identify;
use stickslip::io::files;
use stickslip::query::advisor::AdviceStatus;
use stickslip::report;

use super::shared::{named, ProblemArgs, Verbosity};

/// Output formats of `identify`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IdentifyFormat {
    Table,
    Json,
}

#[derive(Debug, Args)]
pub struct IdentifyArgs {
    #[command(flatten)]
    pub problem: ProblemArgs<IdentifyFormat>,
    /// Directory for identified.toml (the problem with the fitted values), and for a
    /// time record fit.csv and fit.svg (measured and fitted signals, residuals).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run this query on the identified model and print its answer too.
    #[arg(long, value_name = "QUERY", value_parser = named::<Query>(Query::ALL.map(Query::name)))]
    pub then: Option<Query>,
}

/// The identification (and the follow-up query's answer) as text, with the
/// follow-up's status when there is one; writes `--out`.
pub fn identify(args: &IdentifyArgs, verbosity: Verbosity) -> anyhow::Result<(String, Option<AdviceStatus>)> {
    let spec = args.problem.load_spec()?;
    let base = args.problem.file.parent().unwrap_or(Path::new(""));
    if let Some(file) = spec.measurement.as_ref().and_then(|m| m.file.as_ref()) {
        files::protect_input(&base.join(file));
    }
    let answer = stickslip::identify::identify(&spec, base)?;
    let follow_up = match args.then {
        Some(query) => {
            let advice = identify::then(&answer, query).with_context(|| format!("--then {}", query.name()))?;
            Some((query, advice))
        }
        None => None,
    };
    if let Some(dir) = &args.out {
        let source = args.problem.file.display().to_string();
        let written = identify::files(&spec, base, &answer, &source)?;
        if written.is_empty() {
            verbosity.note(format!(
                "nothing written to {}: the parameters are not identifiable",
                dir.display()
            ));
        } else {
            let out_dir = files::OutputDir::create("--out", dir)?;
            let paths: Vec<(PathBuf, Vec<u8>)> = written.into_iter().map(|(n, b)| (dir.join(n), b)).collect();
            files::write_all(&paths)?;
            out_dir.keep();
            let names: Vec<String> = paths.iter().map(|(p, _)| p.display().to_string()).collect();
            verbosity.note(format!("wrote {}", names.join(", ")));
        }
    }
    let text = match args.problem.format.unwrap_or(IdentifyFormat::Table) {
        IdentifyFormat::Table => {
            let mut text = report::identify::identification_table(&answer);
            if let Some((query, advice)) = &follow_up {
                text.push_str(&format!(
                    "\n{} on the identified model:\n{}",
                    query.name(),
                    advice.table()
                ));
            }
            text
        }
        IdentifyFormat::Json => identify::json(&answer, follow_up.as_ref().map(|(q, a)| (*q, a))),
    };
    Ok((text, follow_up.map(|(_, advice)| advice.status())))
}
