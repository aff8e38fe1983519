//! Which parameter's spread matters: Sobol indices of the failure indicator
//! and, on the boundary, the probability's derivatives.
//!
//! **Sobol indices.** Two independent sets of `N` draws, the rows of `A` and
//! `B` (the two halves of `2d`-dimensional points), and for each parameter
//! `i` the set `A_B⁽ⁱ⁾`: `A` with its column `i` taken from `B`. With `f` the
//! failure indicator (1 when a draw fails) and `V` its variance over `A` and
//! `B`, the first-order index is Saltelli's (2010) estimator
//! `S_i = mean(f(B) (f(A_B⁽ⁱ⁾) − f(A))) / V` and the total index Jansen's
//! `S_Ti = mean((f(A) − f(A_B⁽ⁱ⁾))²) / 2V`; `N (d + 2)` evaluations. Their
//! 95 % intervals are the 2.5 and 97.5 percentiles of the estimators over 200
//! bootstrap resamples of the rows. An indicator that fails on fewer than
//! [`MIN_FAILURES`] rows carries too little variance to apportion: the indices
//! are then not estimated, and the answer says why.
//!
//! **Derivatives** (the boundary method). `∂P/∂mean_i` and `∂P/∂sd_i` of each
//! distribution (its law's mean and sd before any truncation, the family
//! kept) by central differences of step `10⁻³ sd_i` with common random
//! numbers: the same lines, each parameter drawn from the shifted
//! distribution at the same uniform number, so that the line probabilities
//! move smoothly and their difference carries no sampling noise of its own;
//! the interval is `± 1.96 s/√n` over the lines.

use crate::error::Error;
use crate::numerics::probability::{Generator, Z95};
use crate::problem::fields::Field;
use crate::query::risk::{Distribution, Estimate, Estimator, Risk};

/// Fewest failing rows (of `A` and `B` together) for Sobol indices.
pub const MIN_FAILURES: u64 = 10;

/// Bootstrap resamples of the Sobol estimators.
const RESAMPLES: usize = 200;

/// Most lines the derivatives take.
const DERIVATIVE_LINES: u64 = 1024;

/// One parameter's Sobol indices, with 95 % intervals.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SobolIndex {
    /// The parameter.
    #[serde(serialize_with = "crate::query::envelope::serialize_field")]
    pub parameter: Field,
    /// The first-order index `S_i`.
    pub first_order: f64,
    /// Its interval.
    pub first_order_interval: (f64, f64),
    /// The total index `S_Ti`.
    pub total: f64,
    /// Its interval.
    pub total_interval: (f64, f64),
}

/// The probability's derivatives with respect to one distribution's mean and sd.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Derivative {
    /// The parameter.
    #[serde(serialize_with = "crate::query::envelope::serialize_field")]
    pub parameter: Field,
    /// `∂P/∂mean` (per unit of the parameter).
    pub mean: f64,
    /// Its 95 % interval.
    pub mean_interval: (f64, f64),
    /// `∂P/∂sd`.
    pub sd: f64,
    /// Its 95 % interval.
    pub sd_interval: (f64, f64),
    /// The distribution's sd, for reading a derivative per sd.
    pub spread: f64,
}

/// Which spreads matter.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Sensitivity {
    /// Rows `N` of the Sobol design.
    pub rows: u64,
    /// Failing rows of `A` and `B` (of `2N`).
    pub failing_rows: u64,
    /// The indices, in the order of `[uncertainty]`; empty when not estimated.
    pub sobol: Vec<SobolIndex>,
    /// Why the indices are not estimated, if they are not.
    pub sobol_note: Option<String>,
    /// The boundary method's derivatives; empty for direct draws.
    pub derivatives: Vec<Derivative>,
    /// Lines the derivatives took.
    pub derivative_lines: u64,
}

/// The sensitivity of `risk`'s probability (`estimate`, already found).
pub(crate) fn of(risk: &Risk, estimate: &Estimate) -> Result<Sensitivity, Error> {
    let mut sensitivity = sobol(risk)?;
    if let Estimator::Boundary { line, worse_above } = risk.estimator {
        let lines = estimate.samples.min(DERIVATIVE_LINES);
        sensitivity.derivatives = derivatives(risk, line, worse_above, lines)?;
        sensitivity.derivative_lines = lines;
    }
    Ok(sensitivity)
}

/// The Sobol indices of the failure indicator.
fn sobol(risk: &Risk) -> Result<Sensitivity, Error> {
    use rayon::prelude::*;
    let d = risk.uncertainty.parameters.len();
    let n = risk.sensitivity_samples;
    let sampler = risk.sampler(2 * d, risk.uncertainty.seed ^ 0x50b0_1000);
    // Each row: f(A), f(B), f(A_B^(i)) for every i.
    let rows: Vec<Result<Vec<bool>, Error>> = (0..n)
        .into_par_iter()
        .map(crate::numerics::cancel::carried(|row: u64| {
            crate::numerics::cancel::check()?;
            let mut w = vec![0.0; 2 * d];
            sampler.point(row, &mut w);
            let (mut a, mut b) = (vec![0.0; d], vec![0.0; d]);
            risk.values(&w[..d], &mut a);
            risk.values(&w[d..], &mut b);
            let mut out = vec![risk.fails(&a)?, risk.fails(&b)?];
            for i in 0..d {
                let mut ab = a.clone();
                ab[i] = b[i];
                out.push(risk.fails(&ab)?);
            }
            Ok(out)
        }))
        .collect();
    let rows: Vec<Vec<f64>> = rows
        .into_iter()
        .map(|r| r.map(|v| v.into_iter().map(f64::from).collect()))
        .collect::<Result<_, _>>()?;
    let failing_rows = rows.iter().map(|r| (r[0] + r[1]) as u64).sum();
    let mut sensitivity = Sensitivity {
        rows: n,
        failing_rows,
        ..Default::default()
    };
    if failing_rows < MIN_FAILURES || failing_rows + MIN_FAILURES > 2 * n {
        sensitivity.sobol_note = Some(format!(
            "not estimated: {failing_rows} of the {} draws of the Sobol design fail, too {} to apportion the variance \
             (at least {MIN_FAILURES} of each outcome; raise risk.sensitivity_samples)",
            2 * n,
            if failing_rows < MIN_FAILURES { "few" } else { "many" }
        ));
        return Ok(sensitivity);
    }
    let estimate = |rows: &[&Vec<f64>]| -> Vec<(f64, f64)> {
        let m = rows.len() as f64;
        let mean = rows.iter().map(|r| r[0] + r[1]).sum::<f64>() / (2.0 * m);
        let variance = rows
            .iter()
            .map(|r| (r[0] - mean).powi(2) + (r[1] - mean).powi(2))
            .sum::<f64>()
            / (2.0 * m - 1.0);
        (0..d)
            .map(|i| {
                let first = rows.iter().map(|r| r[1] * (r[2 + i] - r[0])).sum::<f64>() / m;
                let total = rows.iter().map(|r| (r[0] - r[2 + i]).powi(2)).sum::<f64>() / (2.0 * m);
                if variance > 0.0 {
                    (first / variance, total / variance)
                } else {
                    (f64::NAN, f64::NAN)
                }
            })
            .collect()
    };
    let all: Vec<&Vec<f64>> = rows.iter().collect();
    let point = estimate(&all);
    let mut generator = Generator::new(risk.uncertainty.seed, 0xb007);
    let mut resampled: Vec<Vec<(f64, f64)>> = Vec::with_capacity(RESAMPLES);
    for _ in 0..RESAMPLES {
        crate::numerics::cancel::check()?;
        let pick: Vec<&Vec<f64>> = (0..rows.len())
            .map(|_| &rows[generator.below(rows.len() as u64) as usize])
            .collect();
        resampled.push(estimate(&pick));
    }
    let percentiles = |values: &mut Vec<f64>| -> (f64, f64) {
        values.retain(|v| v.is_finite());
        values.sort_by(f64::total_cmp);
        if values.is_empty() {
            return (f64::NAN, f64::NAN);
        }
        let at = |q: f64| values[((q * (values.len() - 1) as f64).round()) as usize];
        (at(0.025), at(0.975))
    };
    sensitivity.sobol = (0..d)
        .map(|i| {
            let mut firsts: Vec<f64> = resampled.iter().map(|r| r[i].0).collect();
            let mut totals: Vec<f64> = resampled.iter().map(|r| r[i].1).collect();
            SobolIndex {
                parameter: risk.uncertainty.parameters[i].field,
                first_order: point[i].0,
                first_order_interval: percentiles(&mut firsts),
                total: point[i].1,
                total_interval: percentiles(&mut totals),
            }
        })
        .collect();
    Ok(sensitivity)
}

/// `∂P/∂mean` and `∂P/∂sd` of every distribution over `lines` lines.
fn derivatives(risk: &Risk, line: usize, worse_above: bool, lines: u64) -> Result<Vec<Derivative>, Error> {
    use rayon::prelude::*;
    let parameters = &risk.uncertainty.parameters;
    let d = parameters.len();
    let sampler = risk.sampler(d, risk.uncertainty.seed);
    let mut out = Vec::with_capacity(d);
    for (i, parameter) in parameters.iter().enumerate() {
        let (mean, sd) = parameter.distribution.law().moments();
        let h = 1e-3 * sd;
        let shifted = |dm: f64, ds: f64| parameter.distribution.with_moments(mean + dm, sd + ds);
        let mut slopes = Vec::with_capacity(2);
        for (plus, minus) in [(shifted(h, 0.0), shifted(-h, 0.0)), (shifted(0.0, h), shifted(0.0, -h))] {
            let (Some(plus), Some(minus)) = (plus, minus) else {
                slopes.push((f64::NAN, (f64::NAN, f64::NAN)));
                continue;
            };
            let differences: Vec<Result<f64, Error>> = (0..lines)
                .into_par_iter()
                .map(crate::numerics::cancel::carried(|index: u64| {
                    crate::numerics::cancel::check()?;
                    let mut w = vec![0.0; d];
                    sampler.point(index, &mut w);
                    let probability = |distribution: Distribution| -> Result<f64, Error> {
                        let mut x = vec![0.0; d];
                        risk.values(&w, &mut x);
                        x[i] = distribution.at(w[i]);
                        let along = if i == line {
                            distribution
                        } else {
                            parameters[line].distribution
                        };
                        risk.line_probability(&mut x, line, worse_above, &along)
                    };
                    Ok((probability(plus)? - probability(minus)?) / (2.0 * h))
                }))
                .collect();
            let differences: Vec<f64> = differences.into_iter().collect::<Result<_, _>>()?;
            let n = differences.len() as f64;
            let average = differences.iter().sum::<f64>() / n;
            let half = if n > 1.0 {
                let variance = differences.iter().map(|x| (x - average).powi(2)).sum::<f64>() / (n - 1.0);
                Z95 * (variance / n).sqrt()
            } else {
                0.0
            };
            slopes.push((average, (average - half, average + half)));
        }
        out.push(Derivative {
            parameter: parameter.field,
            mean: slopes[0].0,
            mean_interval: slopes[0].1,
            sd: slopes[1].0,
            sd_interval: slopes[1].1,
            spread: sd,
        });
    }
    Ok(out)
}
