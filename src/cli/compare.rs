//! `stickslip compare`: one design under several friction models.

use clap::{Args, ValueEnum};

use stickslip::report;

use super::shared::{Format, ProblemArgs, Verbosity};

#[derive(Debug, Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Friction models to run, the first being the reference [default: the file's model, then every other it has the keys for].
    #[arg(long, value_delimiter = ',', value_enum)]
    pub models: Vec<ModelArg>,
}

/// Friction models on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    Stiction,
    Stribeck,
    Lugre,
}

impl From<ModelArg> for stickslip::model::friction::FrictionModel {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Stiction => Self::Stiction,
            ModelArg::Stribeck => Self::Stribeck,
            ModelArg::Lugre => Self::Lugre,
        }
    }
}

/// The comparison as text in the chosen format. Without `--models`, each
/// model the file cannot be run under is named in a note, with why.
pub fn compare(args: &CompareArgs, verbosity: Verbosity) -> anyhow::Result<String> {
    use stickslip::model::friction::FrictionModel;
    let spec = args.problem.load_spec()?;
    let models: Vec<FrictionModel> = if args.models.is_empty() {
        let (models, left_out) = stickslip::query::compare::default_models(&spec);
        for l in left_out {
            verbosity.note(format!("compare: {} left out: {}", l.model.name(), l.reason));
        }
        models
    } else {
        let models: Vec<FrictionModel> = args.models.iter().map(|&m| m.into()).collect();
        stickslip::query::compare::refuse_repeated(&models, "--models").map_err(stickslip::error::Error::from)?;
        models
    };
    let results = stickslip::query::compare::compare(&spec, &models)?;
    Ok(match args.problem.format.unwrap_or(Format::Table) {
        Format::Table => report::table::comparison_table(&results),
        Format::Json => report::comparison_json(&results),
        Format::Csv => report::csv::comparison_csv(&results),
    })
}
