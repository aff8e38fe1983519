//! `stickslip compare`: one design under several friction models.

use clap::Args;

use stickslip::model::friction::FrictionModel;
use stickslip::report;

use super::shared::{named, Format, ProblemArgs, Verbosity};

#[derive(Debug, Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Friction models to run, the first being the reference [default: the file's model, then every other it has the keys for].
    #[arg(long, value_delimiter = ',', value_parser = named::<FrictionModel>(FrictionModel::ALL.map(FrictionModel::name)))]
    pub models: Vec<FrictionModel>,
}

/// The comparison as text in the chosen format. Without `--models`, each
/// model the file cannot be run under is named in a note, with why.
pub fn compare(args: &CompareArgs, verbosity: Verbosity) -> anyhow::Result<String> {
    let spec = args.problem.load_spec()?;
    let models: Vec<FrictionModel> = if args.models.is_empty() {
        let (models, left_out) = stickslip::query::compare::default_models(&spec);
        for l in left_out {
            verbosity.note(format!("compare: {} left out: {}", l.model.name(), l.reason));
        }
        models
    } else {
        stickslip::query::compare::refuse_repeated(&args.models, "--models").map_err(stickslip::error::Error::from)?;
        args.models.clone()
    };
    let results = stickslip::query::compare::compare(&spec, &models)?;
    let units = spec.units();
    Ok(units.speak_text(&match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report::table::comparison_table(&results, units),
        Format::Json => report::comparison_json(&results, units),
        Format::Csv => report::csv::comparison_csv(&results),
    }))
}
