//! `report`: the guideline report of a problem as self-contained HTML and as
//! Markdown beside its SVG figures.

use std::path::Path;

use crate::error::Error;
use crate::problem::overrides::Override;
use crate::problem::spec::ProblemSpec;
use crate::query::guideline::Guideline;
use crate::report::document::{self, Figure};

/// The guideline report, ready to be written.
#[derive(Debug, Clone)]
pub struct Report {
    /// `report.html`: the figures inline, no other file needed.
    pub html: String,
    /// `report.md`: it links the figures by their file names.
    pub markdown: String,
    /// The figures, each with its file name beside `report.md`.
    pub figures: Vec<Figure>,
}

impl Report {
    /// Every file of the report: `(name in the output directory, bytes)`.
    pub fn files(&self) -> Vec<(String, Vec<u8>)> {
        let mut files: Vec<(String, Vec<u8>)> = self
            .figures
            .iter()
            .map(|f| (f.file.clone(), f.svg.clone().into_bytes()))
            .collect();
        files.push(("report.md".into(), self.markdown.clone().into_bytes()));
        files.push(("report.html".into(), self.html.clone().into_bytes()));
        files
    }
}

/// The command line that makes the report of the problem file `file` with
/// `overrides` into `out`, quoted in the report (whichever front end made it).
pub fn command_line(file: &str, overrides: &[Override], out: &Path) -> String {
    let mut command = format!("stickslip report {file}");
    for o in overrides {
        command.push_str(&format!(" --set {}", o.written()));
    }
    command.push_str(&format!(" --out {}", out.display()));
    command
}

/// The guideline report of `spec`; `command` is how it was asked for, quoted in the report
/// so that a reader can make it again.
/// A rotary problem's report names every path, unit and quantity as its
/// file does ([`crate::model::units::Units::speak_text`]). With `[uncertainty]`
/// it has a section "Probability of stick-slip": the answers of `risk` and,
/// with `design.max_probability`, `min-damping` ([`crate::query::guideline::RiskSection`]).
pub fn report(spec: &ProblemSpec, command: &str) -> Result<Report, Error> {
    let guideline = Guideline::compute(spec)?;
    let units = spec.units();
    let mut figures = document::figures(&guideline).map_err(Error::Figure)?;
    for figure in &mut figures {
        figure.caption = units.speak_text(&figure.caption);
        figure.svg = units.speak_text(&figure.svg);
    }
    let blocks = document::blocks(&guideline, command)
        .into_iter()
        .map(|b| b.spoken(units))
        .collect::<Vec<_>>();
    Ok(Report {
        html: document::html(&guideline, &figures, &blocks),
        markdown: document::markdown(&guideline, &figures, &blocks),
        figures,
    })
}
