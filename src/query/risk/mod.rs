//! The probability of stick-slip when parameters are uncertain
//! (`[uncertainty]`), with its 95 % interval, and which parameter's spread
//! matters most.
//!
//! **What fails.** A draw fails when the design at the drawn values misses
//! the file's requirement somewhere on its `[envelope]` (which keeps its
//! worst case for every draw): a velocity margin at or below `design.margin`
//! (0: stick-slip itself), an unstable steady slide for the
//! `steady_sliding` criterion, or a sticking time above
//! `design.max_sticking_time`. It is the design advisor's own test
//! ([`Advisor::accepts`] on the envelope's worst point), so `risk` and
//! `min-damping` never disagree about one design.
//!
//! **Draws** (`method = "draws"`). The probability is the fraction of failing
//! draws, its interval the Wilson score interval
//! ([`crate::numerics::probability::wilson_interval`]). That interval is exact
//! in distribution for `samples = "random"`; for scrambled Halton draws it
//! treats them as independent, which their error (smaller than random draws'
//! for a box-shaped failure region, about as large for a ragged one) seldom
//! exceeds — the tests hold both against a brute-force count. For the stiction
//! model on the ideal drive a draw is classified by one comparison: the margin
//! depends on `β = (F_s − F_c)/(u√(k m))` and `ζ` only, falls as β rises and
//! rises with ζ, so the requirement `M > M_target` holds exactly above a
//! rising curve `ζ_t(β)`, tabulated once on a grid of β; a draw between the
//! curve's values at its two neighbouring nodes (or beyond the table) is
//! decided by the margin itself.
//!
//! **The boundary** (`method = "boundary"`, the default where it applies: the
//! stiction model on the ideal drive, a margin requirement, and a parameter
//! along which β and ζ move against each other). Along such a parameter `x`
//! the margin is monotone, so with every other parameter drawn the failing
//! set is a half-line `x ≥ x*` (or `x ≤ x*`), and the conditional
//! probability is the distribution's tail beyond the root `x*` of
//! `M = M_target` (Brent's method) — exact per line. The probability is the
//! mean over lines (line sampling), its interval `± 1.96 s/√n` of the lines'
//! conditional probabilities; with one uncertain parameter one line is the
//! whole answer (`stopped = "exact"`). Rare probabilities cost no more than
//! common ones: each line contributes its tail however small. A check by
//! direct draws (another scramble, to the same tolerance, at most 2²⁰) is run
//! beside it and reported; the two must agree within their intervals.
//!
//! **Adaptive.** Draws (or lines) are added in doubling batches until the
//! interval's half-width is at most `risk.tolerance` times the estimate, or
//! `risk.max_samples` is reached; the answer says which.
//!
//! **Sensitivity** ([`sensitivity`]): first-order and total Sobol indices of
//! the failure indicator, and for the boundary method the probability's
//! derivative with respect to each distribution's mean and sd.

pub mod answer;
pub mod figures;
pub mod sensitivity;
pub mod target;
pub mod uncertainty;

use crate::engine::method::Engine;
use crate::error::{Error, InputError};
use crate::numerics::probability::{wilson_interval, Generator, Halton, Z95};
use crate::problem::scenario::Scenario;
use crate::problem::spec::{ProblemSpec, RiskMethod};
use crate::query::advisor::Advisor;
use crate::query::envelope::{Envelope, EnvelopeAxis, Extent, Objective};
use crate::query::margin::margin;
use crate::query::safe_region::damping_ratio_for_margin;

pub use uncertainty::{Distribution, Law, Sampling, Uncertain, Uncertainty, TAIL};

/// Draws of the check beside the boundary method.
pub const CHECK_DRAWS: u64 = 1 << 20;

/// Most rows of a Sobol design (their indicators are kept for the bootstrap).
pub const MAX_SENSITIVITY_SAMPLES: u64 = 1 << 20;

/// Most draws or lines evaluated in one batch (a batch's line probabilities are held at once).
const MAX_BATCH: u64 = 1 << 20;

/// Most lines of a search's estimate ([`Risk::search_estimate`]).
const SEARCH_LINES: u64 = 4096;

/// Nodes of the tabulated curve `ζ_t(β)`.
const CURVE_NODES: usize = 2049;

/// How the probability is estimated, resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Estimator {
    /// The fraction of failing draws.
    Draws,
    /// Line sampling along one uncertain parameter.
    Boundary {
        /// Its index in `[uncertainty]`.
        line: usize,
        /// Whether the failing side lies above the root.
        worse_above: bool,
    },
}

/// Why the estimate stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// The interval's half-width reached `risk.tolerance` times the estimate.
    Tolerance,
    /// `risk.max_samples` draws (or lines) were taken first.
    MaxSamples,
    /// One uncertain parameter: the boundary's one line is the probability itself.
    Exact,
    /// Every parameter monotone, and the line through the others' worst ends never fails
    /// (or through their best ends always fails): the probability is 0 (or 1) up to the
    /// mass the draws leave out in the tails.
    Bound,
}

/// The stiction model's requirement `M > M_target` as the curve `ζ_t(β)` on a grid of β.
#[derive(Debug, Clone, PartialEq)]
struct LevelCurve {
    step: f64,
    /// `ζ_t` at `β = i · step`; NaN where no root was found.
    zeta: Vec<f64>,
}

impl LevelCurve {
    fn new(beta_max: f64, target: f64) -> Option<LevelCurve> {
        if !(beta_max.is_finite() && beta_max > 0.0) || target >= 1.0 {
            return None;
        }
        let step = beta_max / (CURVE_NODES - 1) as f64;
        let zeta = (0..CURVE_NODES)
            .map(|i| damping_ratio_for_margin(i as f64 * step, target).unwrap_or(f64::NAN))
            .collect();
        Some(LevelCurve { step, zeta })
    }

    /// The largest β tabulated.
    fn beta_max(&self) -> f64 {
        self.step * (self.zeta.len() - 1) as f64
    }

    /// `Some(true)` when `(β, ζ)` certainly misses the requirement, `Some(false)`
    /// when it certainly meets it, `None` when the curve cannot tell.
    fn fails(&self, beta: f64, zeta: f64) -> Option<bool> {
        let i = (beta / self.step).floor();
        if !(i >= 0.0 && (i as usize) + 1 < self.zeta.len()) {
            return None;
        }
        let (below, above) = (self.zeta[i as usize], self.zeta[i as usize + 1]);
        // ζ_t rises with β: under its value at the node below, ζ is under the curve.
        if zeta < below * (1.0 - 1e-9) {
            Some(true)
        } else if zeta > above * (1.0 + 1e-9) + 1e-300 {
            Some(false)
        } else {
            None
        }
    }
}

/// The stiction model's shortcut: the points of the envelope that decide, and the curve.
#[derive(Debug, Clone, PartialEq)]
struct Stiction {
    points: Vec<Scenario>,
    /// The base design's friction law (the stiction model's has no parameters of its own).
    law: crate::model::friction::FrictionLaw,
    curve: Option<LevelCurve>,
    /// Each uncertain parameter's failing side and effect, where it is monotone ([`directions`]).
    directions: Vec<Option<(bool, f64)>>,
}

/// A checked risk query: the requirement, the distributions and how to estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Risk {
    pub(crate) advisor: Advisor,
    pub(crate) uncertainty: Uncertainty,
    pub(crate) tolerance: f64,
    pub(crate) max_samples: u64,
    pub(crate) estimator: Estimator,
    pub(crate) sensitivity_samples: u64,
    stiction: Option<Stiction>,
    costly: bool,
}

/// The probability of failing the requirement, and how it was found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// The estimated probability.
    pub probability: f64,
    /// Its 95 % interval.
    pub interval: (f64, f64),
    /// Draws (or lines) taken.
    pub samples: u64,
    /// Failing draws (the draws method only).
    pub failures: Option<u64>,
    /// Why the estimate stopped.
    pub stopped: Stop,
}

/// The first batch of draws and of lines.
const FIRST_BATCH: u64 = 1 << 12;
const FIRST_LINES: u64 = 1 << 8;

/// Fewest lines on each side (failing somewhere, passing somewhere) for the boundary's normal interval.
const MIN_LINES: u64 = 10;

impl Risk {
    /// The risk query of a problem: `[uncertainty]`, `[risk]`, and the requirement of `[design]` over `[envelope]`.
    pub fn from_spec(spec: &ProblemSpec) -> Result<Risk, InputError> {
        Risk::of(spec, Advisor::from_spec(spec)?)
    }

    /// The risk query of a problem with its requirement's query already built
    /// (with a margin given beside the file, say).
    pub fn of(spec: &ProblemSpec, advisor: Advisor) -> Result<Risk, InputError> {
        let Some(table) = &spec.uncertainty else {
            return Err(InputError::new(
                "uncertainty",
                "missing",
                "an [uncertainty] section: a distribution for at least one parameter",
            ));
        };
        let uncertainty = Uncertainty::parse(table)?;
        let envelope = advisor.envelope();
        for p in &uncertainty.parameters {
            if let Some(held) = [Some(p.field), p.field.partner()]
                .into_iter()
                .flatten()
                .find(|&f| envelope.contains(f))
            {
                return Err(InputError::new(
                    format!("uncertainty.{}", p.field.path()),
                    "also in [envelope]",
                    format!("a parameter not in [envelope] (it holds {})", held.path()),
                ));
            }
        }
        check_reach(envelope, &advisor.base(), &uncertainty)?;
        let settings = spec.risk.clone().unwrap_or_default();
        let tolerance = settings.tolerance.unwrap_or(0.1);
        if !(tolerance > 0.0 && tolerance <= 1.0) {
            return Err(InputError::new("risk.tolerance", tolerance, "a number in (0, 1]"));
        }
        let base = advisor.base();
        let (design, method, _) = base.resolve()?;
        let costly = method.engine() == Engine::Numerical;
        let sensitivity_samples = settings
            .sensitivity_samples
            .unwrap_or(if costly { 256 } else { 1 << 14 });
        if !(64..=MAX_SENSITIVITY_SAMPLES).contains(&sensitivity_samples) {
            return Err(InputError::new(
                "risk.sensitivity_samples",
                sensitivity_samples,
                format!("a whole number from 64 to {MAX_SENSITIVITY_SAMPLES} (2^20)"),
            ));
        }
        let margin_requirement =
            matches!(advisor.objective(), Objective::Margin) && design.is_ideal_stiction() && !costly;
        let stiction = match margin_requirement {
            true => envelope.deciding_points(&base)?.map(|points| Stiction {
                law: design.friction().law(),
                curve: LevelCurve::new(largest_drop(&points, &uncertainty), advisor.target()),
                directions: directions(&points[0], &uncertainty),
                points,
            }),
            false => None,
        };
        let line = stiction.as_ref().and_then(|s| line_parameter(&s.directions));
        let estimator = match (settings.method.unwrap_or(RiskMethod::Auto), line) {
            (RiskMethod::Draws, _) | (RiskMethod::Auto, None) => Estimator::Draws,
            (RiskMethod::Boundary | RiskMethod::Auto, Some((line, worse_above))) => {
                Estimator::Boundary { line, worse_above }
            }
            (RiskMethod::Boundary, None) => {
                return Err(InputError::new(
                    "risk.method",
                    "\"boundary\"",
                    "\"draws\" or \"auto\" for this problem: the boundary method needs the stiction model on the \
                     ideal drive, a margin requirement (no max_sticking_time, criterion no_sticking), an envelope \
                     whose worst ends are known, and an uncertain parameter along which β and ζ move against each other",
                ))
            }
        };
        let max_samples = settings.max_samples.unwrap_or(match estimator {
            _ if costly => 10_000,
            Estimator::Draws => 10_000_000,
            Estimator::Boundary { .. } => 100_000,
        });
        if max_samples < 100 {
            return Err(InputError::new("risk.max_samples", max_samples, "a whole number ≥ 100"));
        }
        Ok(Risk {
            advisor,
            uncertainty,
            tolerance,
            max_samples,
            estimator,
            sensitivity_samples,
            stiction,
            costly,
        })
    }

    /// The same query for the design `base` (a design search's trial point):
    /// the envelope's deciding points moved with it, the curve widened if its
    /// draws reach a larger β, and its extreme draws checked again.
    pub(crate) fn rebased(&self, base: Scenario) -> Result<Risk, Error> {
        check_reach(self.advisor.envelope(), &base, &self.uncertainty)?;
        let mut risk = self.clone();
        risk.advisor.base = base;
        if let Some(stiction) = &mut risk.stiction {
            let points = risk
                .advisor
                .envelope()
                .deciding_points(&base)?
                .expect("a stiction design's deciding points do not depend on its values");
            let beta_max = largest_drop(&points, &risk.uncertainty);
            if stiction.curve.as_ref().is_some_and(|c| beta_max > c.beta_max()) {
                stiction.curve = LevelCurve::new(2.0 * beta_max, risk.advisor.target());
            }
            stiction.points = points;
        }
        Ok(risk)
    }

    /// The probability by the method of the query on a fixed, smaller set
    /// (common to every design a search tries, so that its estimates move
    /// with the design and not with the draws): lines until the half-width is
    /// 5 % of the estimate or 4096 lines; draws until 5 % or 2^16 (512 for a
    /// simulated design).
    pub(crate) fn search_estimate(&self) -> Result<Estimate, Error> {
        let mut quick = self.clone();
        quick.tolerance = 0.05;
        quick.max_samples = match self.estimator {
            Estimator::Boundary { .. } => SEARCH_LINES,
            Estimator::Draws if self.costly => 512,
            Estimator::Draws => 1 << 16,
        };
        quick.estimate()
    }

    /// The uncertain parameters and their distributions.
    pub fn uncertainty(&self) -> &Uncertainty {
        &self.uncertainty
    }

    /// The requirement's query: the base design, its envelope and its target.
    pub fn advisor(&self) -> &Advisor {
        &self.advisor
    }

    /// How the probability is estimated.
    pub fn estimator(&self) -> Estimator {
        self.estimator
    }

    /// What a failing draw misses, in words.
    pub fn criterion(&self) -> String {
        let a = &self.advisor;
        let somewhere = if a.envelope().axes().is_empty() {
            ""
        } else {
            " somewhere on the envelope"
        };
        match a.max_sticking_time() {
            Some(limit) => format!("a steady sticking time above {limit} s{somewhere}"),
            None if a.target() > 0.0 => format!("a velocity margin at or below {}{somewhere}", a.target()),
            None => format!("stick-slip{somewhere}"),
        }
        .to_string()
            + match (a.criterion(), a.max_sticking_time()) {
                (crate::problem::spec::Criterion::SteadySliding, None) => ", or an unstable steady slide",
                _ => "",
            }
    }

    /// The scenario of a draw: `values` of the uncertain parameters on `base`.
    fn at(&self, base: &Scenario, values: &[f64]) -> Scenario {
        let mut s = *base;
        for (p, &v) in self.uncertainty.parameters.iter().zip(values) {
            p.field.set(&mut s, v);
        }
        s
    }

    /// The values of the uncertain parameters at the uniform numbers `w`.
    fn values(&self, w: &[f64], out: &mut [f64]) {
        for ((p, &wi), x) in self.uncertainty.parameters.iter().zip(w).zip(out.iter_mut()) {
            *x = p.distribution.at(wi);
        }
    }

    /// Whether the design at `values` misses the requirement somewhere on the envelope.
    pub fn fails(&self, values: &[f64]) -> Result<bool, Error> {
        if let Some(stiction) = &self.stiction {
            if let Some(curve) = &stiction.curve {
                let mut undecided = false;
                for point in &stiction.points {
                    // Every draw is a valid design (its extremes were checked at every
                    // corner, and validity is monotone in each parameter): built unchecked.
                    let spec = self.at(point, values).design;
                    let design = match spec.derive(stiction.law) {
                        Some(design) => design,
                        None => spec.validate()?,
                    };
                    match curve.fails(design.friction_drop(), design.damping_ratio()) {
                        Some(true) => return Ok(true),
                        Some(false) => {}
                        None => undecided = true,
                    }
                }
                if !undecided {
                    return Ok(false);
                }
            }
            // Near the curve: the margin itself at the deciding points; exactly on the
            // target, the advisor's rule (a margin of 0 where F_s = F_c does not stick).
            let excess = self.excess(values)?;
            if excess != 0.0 {
                return Ok(excess < 0.0);
            }
        }
        let scenario = self.at(&self.advisor.base(), values);
        let worst = self
            .advisor
            .envelope()
            .worst_point_of(&scenario, self.advisor.objective())?;
        Ok(!self.advisor.accepts(&worst))
    }

    /// The lowest margin minus the target over the deciding points (the boundary method).
    fn excess(&self, values: &[f64]) -> Result<f64, Error> {
        let points = &self
            .stiction
            .as_ref()
            .expect("the boundary method has the stiction shortcut")
            .points;
        let mut lowest = f64::INFINITY;
        for point in points {
            lowest = lowest.min(margin(&self.at(point, values))?);
        }
        Ok(lowest - self.advisor.target())
    }

    /// The conditional probability of failing along the line parameter, the others at `values`
    /// (the line's own entry is ignored), under the line parameter's `distribution`.
    fn line_probability(
        &self,
        values: &mut [f64],
        line: usize,
        worse_above: bool,
        distribution: &Distribution,
    ) -> Result<f64, Error> {
        let (lo, hi) = distribution.support();
        let mut excess_at = |x: f64| {
            values[line] = x;
            self.excess(values)
        };
        let (at_lo, at_hi) = (excess_at(lo)?, excess_at(hi)?);
        let (safe_end, failing_end) = if worse_above { (at_lo, at_hi) } else { (at_hi, at_lo) };
        if failing_end > 0.0 {
            return Ok(0.0);
        }
        if safe_end <= 0.0 {
            return Ok(1.0);
        }
        let root = crate::numerics::roots::brent_root(
            |x| {
                let mut point = values.to_vec();
                point[line] = x;
                self.excess(&point)
            },
            lo,
            hi,
        )?;
        Ok(if worse_above {
            distribution.above(root)
        } else {
            distribution.below(root)
        })
    }

    /// The uniform numbers of draw `index` in `dimensions` dimensions.
    fn sampler(&self, dimensions: usize, seed: u64) -> Sampler {
        match self.uncertainty.sampling {
            Sampling::Halton => Sampler::Halton(Halton::new(dimensions, seed)),
            Sampling::Random => Sampler::Random { dimensions, seed },
        }
    }

    /// The probability by direct draws, from the uniform numbers of `sampler`.
    fn by_draws(&self, seed: u64, budget: u64) -> Result<Estimate, Error> {
        let d = self.uncertainty.parameters.len();
        let sampler = self.sampler(d, seed);
        let chunk = if self.costly { 8 } else { 4096 };
        let (mut taken, mut failures) = (0u64, 0u64);
        let mut batch = FIRST_BATCH.min(budget);
        loop {
            crate::numerics::cancel::check()?;
            failures += self.count_failures(&sampler, taken, taken + batch, chunk)?;
            taken += batch;
            let (lo, hi) = wilson_interval(failures, taken, Z95);
            let p = failures as f64 / taken as f64;
            let stopped = if failures > 0 && 0.5 * (hi - lo) <= self.tolerance * p {
                Some(Stop::Tolerance)
            } else if taken >= budget {
                Some(Stop::MaxSamples)
            } else {
                None
            };
            if let Some(stopped) = stopped {
                return Ok(Estimate {
                    probability: p,
                    interval: (lo, hi),
                    samples: taken,
                    failures: Some(failures),
                    stopped,
                });
            }
            batch = taken.min(budget - taken).min(MAX_BATCH);
        }
    }

    /// Failing draws among `from..to`, in chunks on rayon's workers.
    fn count_failures(&self, sampler: &Sampler, from: u64, to: u64, chunk: u64) -> Result<u64, Error> {
        use rayon::prelude::*;
        let d = self.uncertainty.parameters.len();
        let starts: Vec<u64> = (from..to).step_by(chunk as usize).collect();
        let counts: Vec<Result<u64, Error>> = starts
            .par_iter()
            .map(crate::numerics::cancel::carried(|&start: &u64| {
                crate::numerics::cancel::check()?;
                let (mut w, mut x) = (vec![0.0; d], vec![0.0; d]);
                let mut count = 0;
                for index in start..(start + chunk).min(to) {
                    sampler.point(index, &mut w);
                    self.values(&w, &mut x);
                    count += u64::from(self.fails(&x)?);
                }
                Ok(count)
            }))
            .collect();
        counts.into_iter().sum()
    }

    /// The probability by line sampling along `line`.
    fn by_boundary(&self, line: usize, worse_above: bool) -> Result<Estimate, Error> {
        let d = self.uncertainty.parameters.len();
        let distribution = self.uncertainty.parameters[line].distribution;
        if d == 1 {
            let p = self.line_probability(&mut [0.0], 0, worse_above, &distribution)?;
            return Ok(Estimate {
                probability: p,
                interval: (p, p),
                samples: 1,
                failures: None,
                stopped: Stop::Exact,
            });
        }
        if let Some(bound) = self.corner_bound(line, worse_above, &distribution)? {
            return Ok(bound);
        }
        let sampler = self.sampler(d, self.uncertainty.seed);
        let (mut sum, mut sum_sq, mut taken) = (0.0, 0.0, 0u64);
        // Lines that fail somewhere, and lines that fail everywhere.
        let (mut some, mut all) = (0u64, 0u64);
        let mut batch = FIRST_LINES.min(self.max_samples);
        loop {
            crate::numerics::cancel::check()?;
            for p in self.line_probabilities(&sampler, taken, taken + batch, line, worse_above, &distribution)? {
                sum += p;
                sum_sq += p * p;
                some += u64::from(p > 0.0);
                all += u64::from(p >= 1.0);
            }
            taken += batch;
            let n = taken as f64;
            let mean = sum / n;
            let variance = ((sum_sq - n * mean * mean) / (n - 1.0)).max(0.0);
            let half = Z95 * (variance / n).sqrt();
            let (mut lo, mut hi) = ((mean - half).max(0.0), (mean + half).min(1.0));
            // Too few lines on one side for the normal approximation: each line's
            // probability lies in [0, 1], so the share of lines that can fail at all
            // bounds the estimate above (and those that can pass, below).
            let few = |k: u64| k < MIN_LINES;
            if few(some) {
                hi = hi.max(wilson_interval(some, taken, Z95).1).max(TAIL);
            }
            if few(taken - all) {
                lo = lo.min(1.0 - wilson_interval(taken - all, taken, Z95).1);
            }
            let stopped = if !(few(some) || few(taken - all)) && mean > 0.0 && 0.5 * (hi - lo) <= self.tolerance * mean
            {
                Some(Stop::Tolerance)
            } else if taken >= self.max_samples {
                Some(Stop::MaxSamples)
            } else {
                None
            };
            if let Some(stopped) = stopped {
                return Ok(Estimate {
                    probability: mean,
                    interval: (lo, hi),
                    samples: taken,
                    failures: None,
                    stopped,
                });
            }
            batch = taken.min(self.max_samples - taken).min(MAX_BATCH);
        }
    }

    /// The probability by the query's method, without the check and the sensitivity of [`Risk::answer`].
    pub fn estimate(&self) -> Result<Estimate, Error> {
        match self.estimator {
            Estimator::Draws => self.by_draws(self.uncertainty.seed, self.max_samples),
            Estimator::Boundary { line, worse_above } => self.by_boundary(line, worse_above),
        }
    }

    /// Where every parameter is monotone: the line through the others' worst
    /// ends (their `TAIL` quantiles on the failing side) bounds every line, so
    /// if it never fails no line does, and the probability is below the mass
    /// the draws leave out (`2 d · TAIL`); likewise if the line through their
    /// best ends always fails. `None` otherwise.
    fn corner_bound(
        &self,
        line: usize,
        worse_above: bool,
        distribution: &Distribution,
    ) -> Result<Option<Estimate>, Error> {
        let Some(stiction) = &self.stiction else {
            return Ok(None);
        };
        let Some(sides): Option<Vec<bool>> = stiction.directions.iter().map(|d| d.map(|(above, _)| above)).collect()
        else {
            return Ok(None);
        };
        let d = self.uncertainty.parameters.len();
        let left_out = (2.0 * d as f64 * TAIL).min(1.0);
        let corner = |worst: bool| -> Vec<f64> {
            self.uncertainty
                .parameters
                .iter()
                .zip(&sides)
                .map(|(p, &above)| {
                    let (lo, hi) = p.distribution.support();
                    if above == worst {
                        hi
                    } else {
                        lo
                    }
                })
                .collect()
        };
        let bound = |probability: f64, interval: (f64, f64)| Estimate {
            probability,
            interval,
            samples: 1,
            failures: None,
            stopped: Stop::Bound,
        };
        if self.line_probability(&mut corner(true), line, worse_above, distribution)? == 0.0 {
            return Ok(Some(bound(0.0, (0.0, left_out))));
        }
        if self.line_probability(&mut corner(false), line, worse_above, distribution)? >= 1.0 {
            return Ok(Some(bound(1.0, (1.0 - left_out, 1.0))));
        }
        Ok(None)
    }

    /// The conditional probabilities of lines `from..to`, in order.
    fn line_probabilities(
        &self,
        sampler: &Sampler,
        from: u64,
        to: u64,
        line: usize,
        worse_above: bool,
        distribution: &Distribution,
    ) -> Result<Vec<f64>, Error> {
        use rayon::prelude::*;
        let d = self.uncertainty.parameters.len();
        (from..to)
            .into_par_iter()
            .map(crate::numerics::cancel::carried(|index: u64| {
                crate::numerics::cancel::check()?;
                let (mut w, mut x) = (vec![0.0; d], vec![0.0; d]);
                sampler.point(index, &mut w);
                self.values(&w, &mut x);
                self.line_probability(&mut x, line, worse_above, distribution)
            }))
            .collect()
    }
}

/// Where a draw's uniform numbers come from.
pub(crate) enum Sampler {
    Halton(Halton),
    Random { dimensions: usize, seed: u64 },
}

impl Sampler {
    /// The uniform numbers of draw `index`.
    pub(crate) fn point(&self, index: u64, out: &mut [f64]) {
        match self {
            Sampler::Halton(h) => h.point(index, out),
            Sampler::Random { dimensions, seed } => {
                let mut g = Generator::new(*seed, index);
                for x in out.iter_mut().take(*dimensions) {
                    *x = g.uniform();
                }
            }
        }
    }
}

/// Check that every extreme draw at every envelope corner of `base` is a valid design.
fn check_reach(envelope: &Envelope, base: &Scenario, uncertainty: &Uncertainty) -> Result<(), InputError> {
    let mut reach = envelope.clone();
    reach.axes.extend(uncertainty.parameters.iter().map(|p| {
        let (lo, hi) = p.distribution.support();
        EnvelopeAxis {
            field: p.field,
            extent: Extent::Interval(lo, hi),
        }
    }));
    reach.validate(base).map_err(|e| InputError {
        field: e.field.replace("envelope corner", "a draw at the 1e-12 quantiles"),
        allowed: format!(
            "{} (truncate the distribution with truncated = {{ from, to }})",
            e.allowed
        ),
        ..e
    })
}

/// The largest friction drop β any draw reaches at any deciding point: β is
/// monotone in each parameter, so the largest is at a corner of the draws' supports.
fn largest_drop(points: &[Scenario], uncertainty: &Uncertainty) -> f64 {
    let d = uncertainty.parameters.len();
    if d > 12 {
        return f64::NAN;
    }
    let mut largest: f64 = 0.0;
    for point in points {
        for corner in 0..(1u32 << d) {
            let mut s = *point;
            for (k, p) in uncertainty.parameters.iter().enumerate() {
                let (lo, hi) = p.distribution.support();
                p.field.set(&mut s, if corner >> k & 1 == 1 { hi } else { lo });
            }
            match s.design.validate() {
                Ok(design) => largest = largest.max(design.friction_drop()),
                Err(_) => return f64::NAN,
            }
        }
    }
    largest
}

/// Along which side of each uncertain parameter failing lies, where β and
/// ζ move against each other along it (so the margin is monotone in it):
/// `Some((worse_above, effect))` with `effect` how far β and ζ move over its
/// 5–95 % quantiles (`|Δ ln β| + |Δ ln ζ|`); `None` where they move together
/// or not at all.
fn directions(point: &Scenario, uncertainty: &Uncertainty) -> Vec<Option<(bool, f64)>> {
    uncertainty
        .parameters
        .iter()
        .map(|p| {
            let reduced = |value: f64| {
                let mut s = *point;
                p.field.set(&mut s, value);
                s.design.validate().ok().map(|d| (d.friction_drop(), d.damping_ratio()))
            };
            let (lo, hi) = p.distribution.support();
            let ((beta_lo, zeta_lo), (beta_hi, zeta_hi)) = (reduced(lo)?, reduced(hi)?);
            let worse_above = if beta_hi >= beta_lo && zeta_hi <= zeta_lo {
                true
            } else if beta_hi <= beta_lo && zeta_hi >= zeta_lo {
                false
            } else {
                return None;
            };
            let ((b5, z5), (b95, z95)) = (reduced(p.distribution.at(0.05))?, reduced(p.distribution.at(0.95))?);
            let log_ratio = |a: f64, b: f64| if a > 0.0 && b > 0.0 { (a / b).ln().abs() } else { 0.0 };
            let effect = log_ratio(b95, b5) + log_ratio(z95, z5);
            (effect > 0.0).then_some((worse_above, effect))
        })
        .collect()
}

/// The boundary method's line: the monotone parameter that moves β and ζ the most.
fn line_parameter(directions: &[Option<(bool, f64)>]) -> Option<(usize, bool)> {
    directions
        .iter()
        .enumerate()
        .filter_map(|(k, d)| d.map(|(worse_above, effect)| (k, worse_above, effect)))
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .map(|(k, worse_above, _)| (k, worse_above))
}
