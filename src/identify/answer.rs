//! The answer of an identification, shared by the three kinds of measurement,
//! and the statistics every fit reports.

use serde::Serialize;

use crate::engine::metrics::Metrics;
use crate::error::Error;
use crate::problem::spec::ProblemSpec;

/// How an identification ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FitStatus {
    /// The fit reached a minimum (or the equations were solved) and every
    /// fitted parameter is determined by the data.
    Converged,
    /// The fit ran out of iterations (`identify.max_iterations`).
    MaxIterations,
    /// The data do not determine the parameters; [`Identification::reason`] says why.
    NotIdentifiable,
    /// The best fit found does not reproduce the measurement (a residual above what
    /// the record's noise allows, or a summary's third number no design of the
    /// other two has); [`Identification::reason`] says by how much.
    PoorFit,
}

impl FitStatus {
    /// Its name in output.
    pub fn name(self) -> &'static str {
        match self {
            FitStatus::Converged => "converged",
            FitStatus::MaxIterations => "max_iterations",
            FitStatus::NotIdentifiable => "not_identifiable",
            FitStatus::PoorFit => "poor_fit",
        }
    }
}

/// The root-mean-square residual of one fitted signal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignalResidual {
    /// The signal's key (`spring_force`, `position`, `drive_position`, `friction_force`).
    pub signal: String,
    /// RMS of measured − fitted, in the signal's unit.
    pub rms: f64,
    /// The unit.
    pub unit: &'static str,
}

/// A fit of one side (sign of velocity) of a friction curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SideFit {
    /// `positive` or `negative` velocity.
    pub side: &'static str,
    /// Number of points on this side.
    pub points: usize,
    /// Fitted path → value, as in [`Identification::parameters`].
    pub parameters: Vec<(String, f64)>,
    /// Fitted path → 1σ.
    pub standard_errors: Vec<(String, f64)>,
}

/// The answer of `stickslip identify`.
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// `record`, `curve` or `summary`: which measurement was identified.
    pub kind: &'static str,
    /// How it ended.
    pub status: FitStatus,
    /// Why the parameters are not identifiable, or another note on the status.
    pub reason: Option<String>,
    /// Each fitted path with its value, in the order of `identify.fit`.
    pub parameters: Vec<(String, f64)>,
    /// Each fitted path with its standard error (1σ, from the Jacobian and the
    /// residual); empty for a summary, which is solved exactly.
    pub standard_errors: Vec<(String, f64)>,
    /// Correlation matrix of the fitted parameters, rows and columns in the order
    /// of [`Identification::parameters`]; empty without standard errors.
    pub correlation: Vec<Vec<f64>>,
    /// RMS residual of each fitted signal.
    pub rms_residual: Vec<SignalResidual>,
    /// Record time (s) of a break-away of the fitted steady cycle (record only).
    pub time_offset: Option<f64>,
    /// The spring force (N) at the record's first sample, fitted with the block at
    /// rest there (a record driven by its measured drive only).
    pub initial_spring_force: Option<f64>,
    /// Whole stick-slip cycles of the record inside the fit (record only): the
    /// window's span over the fitted period, rounded down.
    pub cycles_used: Option<u64>,
    /// Iterations of the fit (or of the root finder).
    pub iterations: u64,
    /// The identified friction curve's slope term at the drive velocity
    /// (`Design::sliding_stability_margin`): negative predicts stick-slip (curve only).
    pub sliding_stability_margin: Option<f64>,
    /// Each side's own fit, when the two signs of velocity disagree by more than
    /// their standard errors (curve only).
    pub sides: Vec<SideFit>,
    /// The problem with the fitted values, `[measurement]` and `[identify]` removed.
    pub identified: ProblemSpec,
    /// The identified design's metrics (its engine, default duration); `None`
    /// when not identifiable.
    pub metrics: Option<Metrics>,
    /// The identified design's velocity margin.
    pub velocity_margin: Option<f64>,
    /// How the measurement file separated its cells; `None` for a summary.
    pub delimiter: Option<crate::problem::measurement::Delimiter>,
    /// How well the fitted model explains the samples every model predicts
    /// (a friction record's sliding samples); `None` for other measurements.
    pub quality: Option<FitQuality>,
}

/// The lag-1 autocorrelation of a residual above which it has structure a model
/// leaves (a white residual's is within a few `1/√n` of 0).
pub const STRUCTURE_LIMIT: f64 = 0.5;

/// How well a fitted model explains a record, on the samples every friction
/// model predicts one force for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FitQuality {
    /// Samples compared, `n`.
    pub samples: usize,
    /// Fitted parameters, `k`.
    pub parameters: usize,
    /// RMS of measured − fitted over them (N).
    pub rms: f64,
    /// Explained variance `1 − RSS / TSS` (TSS about the samples' mean).
    pub r_squared: f64,
    /// Akaike's criterion `n ln(RSS/n) + 2k`.
    pub aic: f64,
    /// The Bayesian criterion `n ln(RSS/n) + k ln n`.
    pub bic: f64,
    /// The residual's correlation with itself one sample later (over neighbouring
    /// compared samples): near 0 for a model that leaves white noise.
    pub lag1_autocorrelation: f64,
    /// The record's own noise in the force (from its second differences, no model).
    pub noise: f64,
}

impl FitQuality {
    /// The quality of `fitted` against `measured` at the samples `at` (in time order)
    /// with `parameters` fitted and the record's `noise`.
    pub fn of(measured: &[f64], fitted: &[f64], at: &[usize], parameters: usize, noise: f64) -> FitQuality {
        let n = at.len();
        let residual: Vec<f64> = at.iter().map(|&i| measured[i] - fitted[i]).collect();
        let rss: f64 = residual.iter().map(|r| r * r).sum();
        let mean = at.iter().map(|&i| measured[i]).sum::<f64>() / n as f64;
        let tss: f64 = at.iter().map(|&i| (measured[i] - mean).powi(2)).sum();
        let (mut lagged, mut pairs_square) = (0.0, 0.0);
        for (w, r) in at.windows(2).zip(residual.windows(2)) {
            if w[1] == w[0] + 1 {
                lagged += r[0] * r[1];
                pairs_square += 0.5 * (r[0] * r[0] + r[1] * r[1]);
            }
        }
        let nf = n as f64;
        let log_mean_square = (rss / nf).max(f64::MIN_POSITIVE).ln();
        FitQuality {
            samples: n,
            parameters,
            rms: (rss / nf).sqrt(),
            r_squared: if tss > 0.0 { 1.0 - rss / tss } else { f64::NAN },
            aic: nf * log_mean_square + 2.0 * parameters as f64,
            bic: nf * log_mean_square + parameters as f64 * nf.ln(),
            lag1_autocorrelation: if pairs_square > 0.0 { lagged / pairs_square } else { 0.0 },
            noise,
        }
    }
}

/// The identified problem's metrics and velocity margin, as `simulate` gives them.
pub(crate) fn metrics_of(identified: &ProblemSpec) -> Result<(Metrics, f64), Error> {
    let problem = identified.validate()?;
    let metrics = problem.metrics()?;
    let margin = problem.method().margin(problem.design())?;
    Ok((metrics, margin))
}

/// The identified problem's metrics and velocity margin, or none with a note
/// saying why its simulation gave none (the fit stands on its own; a cancelled
/// run is still an error).
pub(crate) fn metrics_or_note(
    identified: &ProblemSpec,
    notes: &mut Vec<String>,
) -> Result<(Option<Metrics>, Option<f64>), Error> {
    match metrics_of(identified) {
        Ok((m, v)) => Ok((Some(m), Some(v))),
        Err(Error::Cancelled) => Err(Error::Cancelled),
        Err(e) => {
            notes.push(format!(
                "the identified design's metrics are not given: its simulation failed ({e})"
            ));
            Ok((None, None))
        }
    }
}

/// Standard errors and correlations from a covariance matrix of the fitted
/// parameters (the first `paths.len()` rows and columns of `covariance`).
pub(crate) fn statistics(paths: &[String], covariance: &nalgebra::DMatrix<f64>) -> (Vec<(String, f64)>, Vec<Vec<f64>>) {
    let n = paths.len();
    let sd: Vec<f64> = (0..n).map(|i| covariance[(i, i)].max(0.0).sqrt()).collect();
    let errors = paths.iter().cloned().zip(sd.iter().copied()).collect();
    let correlation = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    if i == j {
                        1.0
                    } else if sd[i] > 0.0 && sd[j] > 0.0 {
                        (covariance[(i, j)] / (sd[i] * sd[j])).clamp(-1.0, 1.0)
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    (errors, correlation)
}
