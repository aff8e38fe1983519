//! `stickslip identify`: fit the model to a measurement, write the identified
//! problem (and the fit's record and figure), and optionally run min-damping or
//! design on the identified model in the same call.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use anyhow::Context;

use stickslip::commands::advice::Query;
use stickslip::commands::identify;
use stickslip::io::files;
use stickslip::model::friction::FrictionModel;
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
    /// Fit each of these friction models to a friction record and compare them
    /// (comma-separated; overrides identify.models).
    #[arg(long, value_name = "MODELS", value_delimiter = ',',
          value_parser = named::<FrictionModel>(FrictionModel::ALL.map(FrictionModel::name)))]
    pub models: Option<Vec<FrictionModel>>,
}

/// The identification (and the follow-up query's answer) as text, with the
/// follow-up's status when there is one; writes `--out`.
pub fn identify(args: &IdentifyArgs, verbosity: Verbosity) -> anyhow::Result<(String, Option<AdviceStatus>)> {
    let spec = args.problem.load_spec()?;
    let base = args.problem.file.parent().unwrap_or(Path::new(""));
    if let Some(file) = spec.measurement.as_ref().and_then(|m| m.file.as_ref()) {
        files::protect_input(&base.join(file));
    }
    if let Some(models) = stickslip::identify::models::asked_models(&spec, args.models.as_deref()) {
        return compare(args, verbosity, &spec, base, &models);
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
        write_out(dir, identify::files(&spec, base, &answer, &source)?, verbosity)?;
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

/// Write `written` into `dir`, all or nothing, and say so.
fn write_out(dir: &Path, written: Vec<(String, Vec<u8>)>, verbosity: Verbosity) -> anyhow::Result<()> {
    if written.is_empty() {
        verbosity.note(format!(
            "nothing written to {}: the parameters are not identifiable",
            dir.display()
        ));
        return Ok(());
    }
    let out_dir = files::OutputDir::create("--out", dir)?;
    let paths: Vec<(PathBuf, Vec<u8>)> = written.into_iter().map(|(n, b)| (dir.join(n), b)).collect();
    files::write_all(&paths)?;
    out_dir.keep();
    let names: Vec<String> = paths.iter().map(|(p, _)| p.display().to_string()).collect();
    verbosity.note(format!("wrote {}", names.join(", ")));
    Ok(())
}

/// `identify` comparing friction models: their table (or JSON), the follow-up on
/// the recommended model, and `--out`.
fn compare(
    args: &IdentifyArgs,
    verbosity: Verbosity,
    spec: &stickslip::ProblemSpec,
    base: &Path,
    models: &[FrictionModel],
) -> anyhow::Result<(String, Option<AdviceStatus>)> {
    let comparison = stickslip::identify::identify_models(spec, base, models)?;
    let follow_up = match args.then {
        Some(query) => {
            let advice =
                identify::then_recommended(&comparison, query).with_context(|| format!("--then {}", query.name()))?;
            Some((query, advice))
        }
        None => None,
    };
    if let Some(dir) = &args.out {
        let source = args.problem.file.display().to_string();
        write_out(
            dir,
            identify::comparison_files(spec, base, &comparison, &source)?,
            verbosity,
        )?;
    }
    let text = match args.problem.format.unwrap_or(IdentifyFormat::Table) {
        IdentifyFormat::Table => {
            let mut text = report::identify::comparison_table(&comparison);
            if let Some((query, advice)) = &follow_up {
                text.push_str(&format!(
                    "\n{} on the recommended model:\n{}",
                    query.name(),
                    advice.table()
                ));
            }
            text
        }
        IdentifyFormat::Json => identify::comparison_json(&comparison, follow_up.as_ref().map(|(q, a)| (*q, a))),
    };
    Ok((text, follow_up.map(|(_, advice)| advice.status())))
}
