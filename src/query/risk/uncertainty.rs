//! `[uncertainty]`: a probability distribution for a design parameter, and
//! how the draws are chosen.
//!
//! ```toml
//! [uncertainty]
//! samples = "halton"        # default, scrambled; or "random"
//! seed = 1                  # default 1
//! friction.mu = { normal = { mean = 0.08, sd = 0.01 } }
//! friction.static_ratio = { lognormal = { median = 1.4, sigma = 0.05 }, truncated = { from = 1.0, to = 2.0 } }
//! system.stiffness = { uniform = { from = 4e6, to = 6e6 } }
//! ```
//!
//! A lognormal is given by its median and the standard deviation `sigma` of
//! its log, or by its own `mean` and `sd`. `truncated = { from, to }` keeps
//! the part of any distribution between the two values (renormalised).
//!
//! **Quantiles drawn.** A draw maps a uniform number `w` in `(0, 1)` through the
//! distribution's quantile function, with `w` held to
//! `[TAIL, 1 − TAIL]` (`TAIL = 1e-12`): a draw never goes further into a tail
//! than its 1e-12 quantile, so an untruncated normal of a positive parameter
//! (μ = 0.08 ± 0.01 reaches 0.0097 there) is a valid design at every draw,
//! and probabilities are resolved down to that level, not below. Every
//! combination of the two extreme quantiles (and the envelope's corners) must
//! be a valid design; each rule of a design bounds a quantity monotone in
//! each parameter, so the corners decide.

use crate::error::InputError;
use crate::numerics::probability::{normal_cdf, normal_quantile, normal_sf};
use crate::problem::fields::Field;
use crate::problem::tables::{interval, Ends, RangeTable};

/// The deepest quantile a draw reaches in each tail.
pub const TAIL: f64 = 1e-12;

/// Most parameters `[uncertainty]` may give a distribution (a Sobol design needs twice as many dimensions).
pub const MAX_UNCERTAIN: usize = 16;

/// A family of distributions with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// Normal.
    Normal {
        /// Its mean.
        mean: f64,
        /// Its standard deviation, > 0.
        sd: f64,
    },
    /// Lognormal: `ln X` normal.
    LogNormal {
        /// The mean of `ln X`.
        mu: f64,
        /// The standard deviation of `ln X`, > 0.
        sigma: f64,
    },
    /// Uniform.
    Uniform {
        /// The lower end.
        from: f64,
        /// The upper end, > `from`.
        to: f64,
    },
}

impl Law {
    /// `P(X ≤ x)`.
    fn cdf(self, x: f64) -> f64 {
        match self {
            Law::Normal { mean, sd } => normal_cdf((x - mean) / sd),
            Law::LogNormal { mu, sigma } if x > 0.0 => normal_cdf((x.ln() - mu) / sigma),
            Law::LogNormal { .. } => 0.0,
            Law::Uniform { from, to } => ((x - from) / (to - from)).clamp(0.0, 1.0),
        }
    }

    /// `P(X > x)`, without cancellation in the upper tail.
    fn sf(self, x: f64) -> f64 {
        match self {
            Law::Normal { mean, sd } => normal_sf((x - mean) / sd),
            Law::LogNormal { mu, sigma } if x > 0.0 => normal_sf((x.ln() - mu) / sigma),
            Law::LogNormal { .. } => 1.0,
            Law::Uniform { from, to } => ((to - x) / (to - from)).clamp(0.0, 1.0),
        }
    }

    /// The `x` with `P(X ≤ x) = p` (`lower = true`) or `P(X > x) = p`.
    fn quantile(self, p: f64, lower: bool) -> f64 {
        let z = if lower { normal_quantile(p) } else { -normal_quantile(p) };
        match self {
            Law::Normal { mean, sd } => mean + sd * z,
            Law::LogNormal { mu, sigma } => (mu + sigma * z).exp(),
            Law::Uniform { from, to } => {
                if lower {
                    from + p * (to - from)
                } else {
                    to - p * (to - from)
                }
            }
        }
    }

    /// The mean and standard deviation.
    pub fn moments(self) -> (f64, f64) {
        match self {
            Law::Normal { mean, sd } => (mean, sd),
            Law::LogNormal { mu, sigma } => {
                let mean = (mu + 0.5 * sigma * sigma).exp();
                (mean, mean * (sigma * sigma).exp_m1().sqrt())
            }
            Law::Uniform { from, to } => (0.5 * (from + to), (to - from) / 12f64.sqrt()),
        }
    }

    /// The law of the same family with mean `mean` and standard deviation `sd` (`sd > 0`; `mean > 0` for a lognormal).
    pub fn with_moments(self, mean: f64, sd: f64) -> Law {
        match self {
            Law::Normal { .. } => Law::Normal { mean, sd },
            Law::LogNormal { .. } => {
                let sigma2 = (sd / mean).powi(2).ln_1p();
                Law::LogNormal {
                    mu: mean.ln() - 0.5 * sigma2,
                    sigma: sigma2.sqrt(),
                }
            }
            Law::Uniform { .. } => {
                let half = 3f64.sqrt() * sd;
                Law::Uniform {
                    from: mean - half,
                    to: mean + half,
                }
            }
        }
    }

    /// The family's name in problem files.
    pub fn name(self) -> &'static str {
        match self {
            Law::Normal { .. } => "normal",
            Law::LogNormal { .. } => "lognormal",
            Law::Uniform { .. } => "uniform",
        }
    }
}

/// A distribution: a law, optionally truncated to `[from, to]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distribution {
    law: Law,
    truncated: Option<(f64, f64)>,
    /// `P(X ≤ from)` and `P(X > to)` of the law (0 without truncation): the mass cut off each side.
    cut: (f64, f64),
    /// The law's mass kept by the truncation.
    mass: f64,
}

impl Distribution {
    /// The distribution of `law` truncated to `truncated`; `None` when no mass is left between the ends.
    pub fn new(law: Law, truncated: Option<(f64, f64)>) -> Option<Distribution> {
        let cut = match truncated {
            Some((from, to)) => (law.cdf(from), law.sf(to)),
            None => (0.0, 0.0),
        };
        // From whichever side does not cancel.
        let mass = match truncated {
            Some((from, to)) if cut.0 > 0.5 => law.sf(from) - cut.1.min(law.sf(to)),
            Some((_, to)) => law.cdf(to) - cut.0,
            None => 1.0,
        };
        (mass > 0.0).then_some(Distribution {
            law,
            truncated,
            cut,
            mass,
        })
    }

    /// The law before truncation.
    pub fn law(&self) -> Law {
        self.law
    }

    /// The truncation's ends, if any.
    pub fn truncated(&self) -> Option<(f64, f64)> {
        self.truncated
    }

    /// The same family and truncation with the law's mean and sd replaced.
    pub fn with_moments(&self, mean: f64, sd: f64) -> Option<Distribution> {
        Distribution::new(self.law.with_moments(mean, sd), self.truncated)
    }

    /// `P(X ≤ x)` of the truncated distribution.
    pub fn below(&self, x: f64) -> f64 {
        if let Some((from, to)) = self.truncated {
            if x <= from {
                return 0.0;
            }
            if x >= to {
                return 1.0;
            }
        }
        ((self.law.cdf(x) - self.cut.0) / self.mass).clamp(0.0, 1.0)
    }

    /// `P(X > x)` of the truncated distribution, without cancellation in the upper tail.
    pub fn above(&self, x: f64) -> f64 {
        if let Some((from, to)) = self.truncated {
            if x <= from {
                return 1.0;
            }
            if x >= to {
                return 0.0;
            }
        }
        ((self.law.sf(x) - self.cut.1) / self.mass).clamp(0.0, 1.0)
    }

    /// The value at the uniform number `w` in `(0, 1)`, held to `[TAIL, 1 − TAIL]`.
    pub fn at(&self, w: f64) -> f64 {
        let w = w.clamp(TAIL, 1.0 - TAIL);
        let x = if w <= 0.5 {
            self.law.quantile(self.cut.0 + w * self.mass, true)
        } else {
            self.law.quantile(self.cut.1 + (1.0 - w) * self.mass, false)
        };
        match self.truncated {
            Some((from, to)) => x.clamp(from, to),
            None => x,
        }
    }

    /// The values a draw can reach: the `TAIL` and `1 − TAIL` quantiles.
    pub fn support(&self) -> (f64, f64) {
        (self.at(TAIL), self.at(1.0 - TAIL))
    }
}

/// How the uniform numbers behind the draws are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Sampling {
    /// Scrambled Halton points (the default): low-discrepancy, scrambled by the seed.
    Halton,
    /// Independent pseudo-random numbers from the seed.
    Random,
}

/// One uncertain parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uncertain {
    /// The parameter.
    pub field: Field,
    /// Its distribution, in its unit.
    pub distribution: Distribution,
}

/// The `[uncertainty]` section, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    /// The uncertain parameters, in the order written.
    pub parameters: Vec<Uncertain>,
    /// How the draws are chosen.
    pub sampling: Sampling,
    /// The seed of the scramble or of the generator.
    pub seed: u64,
}

const LAWS: [&str; 3] = ["normal", "lognormal", "uniform"];
const FORM: &str = "a distribution: { normal = { mean, sd } }, { lognormal = { median, sigma } } (or { mean, sd }), \
                    or { uniform = { from, to } }, optionally with truncated = { from, to }";

impl Uncertainty {
    /// The checked `[uncertainty]` table.
    pub fn parse(table: &toml::Table) -> Result<Uncertainty, InputError> {
        let mut sampling = Sampling::Halton;
        let mut seed = 1u64;
        let mut leaves = Vec::new();
        for (key, value) in table {
            match (key.as_str(), value) {
                ("samples", toml::Value::String(s)) if s == "halton" => sampling = Sampling::Halton,
                ("samples", toml::Value::String(s)) if s == "random" => sampling = Sampling::Random,
                ("samples", other) => {
                    return Err(InputError::new(
                        "uncertainty.samples",
                        other,
                        "\"halton\" or \"random\"",
                    ))
                }
                ("seed", toml::Value::Integer(s)) if *s >= 0 => seed = *s as u64,
                ("seed", other) => return Err(InputError::new("uncertainty.seed", other, "a whole number ≥ 0")),
                _ => distribution_leaves(key, value, &mut leaves),
            }
        }
        let mut parameters: Vec<Uncertain> = Vec::new();
        for (path, value) in leaves {
            let name = format!("uncertainty.{path}");
            let field = Field::design_path(&path, "uncertainty")?;
            if let Some(other) = parameters.iter().find(|p| field.same_quantity(p.field)) {
                return Err(InputError::new(
                    &name,
                    "given twice",
                    format!("each parameter once (already given as {})", other.field.path()),
                ));
            }
            let distribution = parse_distribution(value, &name)?;
            parameters.push(Uncertain { field, distribution });
        }
        if parameters.is_empty() {
            return Err(InputError::new(
                "uncertainty",
                "no distribution",
                "at least one parameter with a distribution, e.g. friction.mu = { normal = { mean = 0.08, sd = 0.01 } }",
            ));
        }
        if parameters.len() > MAX_UNCERTAIN {
            return Err(InputError::new(
                "uncertainty",
                format!("{} parameters", parameters.len()),
                format!("at most {MAX_UNCERTAIN} parameters with a distribution"),
            ));
        }
        Ok(Uncertainty {
            parameters,
            sampling,
            seed,
        })
    }

    /// The uncertain fields, in order.
    pub fn fields(&self) -> Vec<Field> {
        self.parameters.iter().map(|p| p.field).collect()
    }
}

/// The leaves of `[uncertainty]` below `key`: the values at `section.key`
/// paths (a section's table holding a law's name is a distribution at the section's path).
fn distribution_leaves<'a>(key: &str, value: &'a toml::Value, out: &mut Vec<(String, &'a toml::Value)>) {
    match value {
        // A parameter's path is `section.key`: below it, the table is the distribution.
        toml::Value::Table(inner)
            if !key.contains('.') && !inner.keys().any(|k| LAWS.contains(&k.as_str()) || k == "truncated") =>
        {
            for (k, v) in inner {
                distribution_leaves(&format!("{key}.{k}"), v, out);
            }
        }
        _ => out.push((key.to_string(), value)),
    }
}

/// The distribution written at `name`.
fn parse_distribution(value: &toml::Value, name: &str) -> Result<Distribution, InputError> {
    let toml::Value::Table(table) = value else {
        return Err(InputError::new(name, value, FORM));
    };
    if let Some(key) = table
        .keys()
        .find(|k| !LAWS.contains(&k.as_str()) && k.as_str() != "truncated")
    {
        return Err(InputError::new(format!("{name}.{key}"), "unknown key", FORM));
    }
    let given: Vec<&str> = LAWS.iter().copied().filter(|l| table.contains_key(*l)).collect();
    let [family] = given[..] else {
        return Err(InputError::new(
            name,
            if given.is_empty() {
                "no law".to_string()
            } else {
                given.join(" and ")
            },
            "exactly one of normal, lognormal, uniform",
        ));
    };
    let inner = match &table[family] {
        toml::Value::Table(t) => t,
        other => return Err(InputError::new(format!("{name}.{family}"), other, FORM)),
    };
    let at = format!("{name}.{family}");
    let positive = |key: &str, x: f64| -> Result<f64, InputError> {
        if x > 0.0 {
            Ok(x)
        } else {
            Err(InputError::new(format!("{at}.{key}"), x, "a finite number > 0"))
        }
    };
    let law = match family {
        "normal" => {
            let t = RangeTable::new(inner, &at, &["mean", "sd"])?;
            let form = "{ mean, sd }";
            Law::Normal {
                mean: t.number("mean", form)?,
                sd: positive("sd", t.number("sd", form)?)?,
            }
        }
        "lognormal" => {
            let t = RangeTable::new(inner, &at, &["median", "sigma", "mean", "sd"])?;
            let form = "{ median, sigma } or { mean, sd }";
            match (
                inner.contains_key("median") || inner.contains_key("sigma"),
                inner.contains_key("mean") || inner.contains_key("sd"),
            ) {
                (true, true) => return Err(InputError::new(&at, "both forms given", form)),
                (false, true) => {
                    let mean = positive("mean", t.number("mean", form)?)?;
                    let sd = positive("sd", t.number("sd", form)?)?;
                    Law::LogNormal { mu: 0.0, sigma: 1.0 }.with_moments(mean, sd)
                }
                _ => Law::LogNormal {
                    mu: positive("median", t.number("median", form)?)?.ln(),
                    sigma: positive("sigma", t.number("sigma", form)?)?,
                },
            }
        }
        _ => {
            let (from, to) = interval(inner, &at, "{ from, to }", Ends::Distinct)?;
            Law::Uniform { from, to }
        }
    };
    if let Law::LogNormal { mu, sigma } = law {
        // A lognormal whose moments overflow a double is no distribution to draw from.
        if !(mu.is_finite() && sigma.is_finite() && law.moments().1.is_finite()) {
            return Err(InputError::new(
                &at,
                "moments beyond a double",
                "a lognormal with finite mean and sd",
            ));
        }
    }
    let truncated = match table.get("truncated") {
        None => None,
        Some(toml::Value::Table(t)) => Some(interval(
            t,
            &format!("{name}.truncated"),
            "{ from, to }",
            Ends::Distinct,
        )?),
        Some(other) => return Err(InputError::new(format!("{name}.truncated"), other, "{ from, to }")),
    };
    Distribution::new(law, truncated).ok_or_else(|| {
        let (from, to) = truncated.unwrap_or((f64::NAN, f64::NAN));
        InputError::new(
            format!("{name}.truncated"),
            format!("{{ from = {from}, to = {to} }}"),
            format!(
                "an interval holding some of the {} distribution's probability",
                law.name()
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Uncertainty, InputError> {
        Uncertainty::parse(&text.parse::<toml::Table>().unwrap())
    }

    #[test]
    fn reads_each_law_and_its_options() {
        let u = parse(
            "samples = \"random\"\nseed = 9\nfriction.mu = { normal = { mean = 0.08, sd = 0.01 } }\n\
             friction.static_ratio = { lognormal = { mean = 1.4, sd = 0.1 }, truncated = { from = 1, to = 2 } }\n\
             [system]\nstiffness = { uniform = { from = 1, to = 3 } }",
        )
        .unwrap();
        assert_eq!((u.sampling, u.seed, u.parameters.len()), (Sampling::Random, 9, 3));
        let (mean, sd) = u.parameters[1].distribution.law().moments();
        assert!((mean - 1.4).abs() < 1e-12 && (sd - 0.1).abs() < 1e-12);
        assert_eq!(u.parameters[2].field, Field::Stiffness);
    }

    #[test]
    fn truncation_renormalises_and_quantiles_invert() {
        let d = Distribution::new(Law::Normal { mean: 0.0, sd: 1.0 }, Some((-1.0, 2.0))).unwrap();
        let mass = normal_cdf(2.0) - normal_cdf(-1.0);
        assert!((d.below(0.0) - (0.5 - normal_cdf(-1.0)) / mass).abs() < 1e-15);
        for w in [1e-9, 0.1, 0.5, 0.9, 1.0 - 1e-9] {
            let x = d.at(w);
            assert!((d.below(x) - w).abs() < 1e-12, "w = {w}");
            assert!((d.above(x) - (1.0 - w)).abs() < 1e-12, "w = {w}");
        }
        // Far in the upper tail the probability above is not lost to cancellation.
        let n = Distribution::new(Law::Normal { mean: 0.0, sd: 1.0 }, None).unwrap();
        assert!((n.above(6.0) / normal_sf(6.0) - 1.0).abs() < 1e-14);
        // Φ⁻¹ of 1 − (1 − 1e-10) as rounded, 1.0000000827e-10 (Python's statistics.NormalDist).
        assert!((n.at(1.0 - 1e-10) - 6.361340889697421).abs() < 1e-11);
    }

    #[test]
    fn names_what_is_wrong() {
        let field = |text: &str| parse(text).unwrap_err().field;
        assert_eq!(
            field("friction.mu = { normal = { mean = 0.08, sd = 0 } }"),
            "uncertainty.friction.mu.normal.sd"
        );
        assert_eq!(
            field("friction.mu = { normal = { mean = 0.08 } }"),
            "uncertainty.friction.mu.normal.sd"
        );
        assert_eq!(
            field("friction.mu = { gamma = { k = 1 } }"),
            "uncertainty.friction.mu.gamma"
        );
        assert_eq!(field("friction.mu = 0.08"), "uncertainty.friction.mu");
        assert_eq!(
            field("friction.mux = { normal = { mean = 1, sd = 1 } }"),
            "uncertainty.friction.mux"
        );
        assert_eq!(
            field("friction.mu = { uniform = { from = 0, to = 1 }, truncated = { from = 2, to = 3 } }"),
            "uncertainty.friction.mu.truncated"
        );
        assert_eq!(
            field("friction.mu = { normal = { mean = 1, sd = 1 } }\nfriction.kinetic_force = { normal = { mean = 1, sd = 1 } }"),
            "uncertainty.friction.kinetic_force"
        );
        assert_eq!(
            field("samples = \"sobol\"\nfriction.mu = { normal = { mean = 1, sd = 1 } }"),
            "uncertainty.samples"
        );
        assert_eq!(
            field("seed = -1\nfriction.mu = { normal = { mean = 1, sd = 1 } }"),
            "uncertainty.seed"
        );
        assert_eq!(field("seed = 3"), "uncertainty");
    }
}
