//! Operating envelopes (DESIGN §5): parameters that vary in service, each
//! over an interval or a list of values. A design is safe only if its
//! velocity margin reaches the target at every point of the envelope.
//!
//! ```toml
//! [envelope]
//! system.drive_velocity = { from = 0.05, to = 0.3 }   # an interval
//! friction.mu = [0.10, 0.15]                          # a list
//! ```
//!
//! The worst point is found exactly where monotonicity is known. For the
//! stiction model the margin depends on `β = (F_s − F_c)/(u√(k m))` and `ζ`
//! only, falls as β rises and rises with ζ; both are separable power laws (or
//! differences) in every parameter, so the direction in which each moves
//! along an axis is the same everywhere. An axis along which β rises while ζ
//! does not fall (or the reverse) has its worst end known. Other axes are
//! searched: corners, then a scan and golden-section refinement per axis.

use crate::error::{Error, InputError};
use crate::fields::Field;
use crate::margin::margin;
use crate::problem::Scenario;
use crate::sweep::{dotted_leaves, number, RangeTable};

/// How one envelope parameter varies.
#[derive(Debug, Clone, PartialEq)]
pub enum Extent {
    /// Every value in `[lo, hi]`.
    Interval(f64, f64),
    /// These values only.
    Values(Vec<f64>),
}

#[derive(Debug, Clone, PartialEq)]
pub struct EnvelopeAxis {
    pub field: Field,
    pub extent: Extent,
}

/// The operating envelope; empty for a single operating point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Envelope {
    pub axes: Vec<EnvelopeAxis>,
}

/// The worst point of an envelope for one design.
#[derive(Debug, Clone, PartialEq)]
pub struct WorstPoint {
    /// The envelope parameters at the worst point, in envelope order.
    pub values: Vec<(Field, f64)>,
    /// The velocity margin there.
    pub margin: f64,
}

const FORM: &str = "an interval { from, to } or a non-empty list of finite numbers";

impl Envelope {
    /// The envelope of an `[envelope]` table.
    pub fn parse(table: &toml::Table) -> Result<Envelope, InputError> {
        let mut leaves = Vec::new();
        dotted_leaves(table, "", &mut leaves);
        let mut axes: Vec<EnvelopeAxis> = Vec::new();
        for (path, value) in leaves {
            let name = format!("envelope.{path}");
            let field = Field::from_path(&path, "envelope")?;
            if field == Field::Duration {
                return Err(InputError::new(
                    name,
                    "simulation.duration",
                    "a parameter of the design",
                ));
            }
            let extent = match value {
                toml::Value::Array(items) if !items.is_empty() => {
                    Extent::Values(items.iter().map(|v| number(v, &name, FORM)).collect::<Result<_, _>>()?)
                }
                toml::Value::Table(range) => {
                    let range = RangeTable::new(range, &name, &["from", "to"])?;
                    let (lo, hi) = (range.number("from", FORM)?, range.number("to", FORM)?);
                    if lo > hi {
                        return Err(InputError::new(
                            format!("{name}.to"),
                            hi,
                            format!("a number ≥ from = {lo}"),
                        ));
                    }
                    Extent::Interval(lo, hi)
                }
                other => return Err(InputError::new(name, other, FORM)),
            };
            if axes.iter().any(|a| a.field == field) {
                return Err(InputError::new(name, "given twice", "each parameter once"));
            }
            axes.push(EnvelopeAxis { field, extent });
        }
        let fields: Vec<Field> = axes.iter().map(|a| a.field).collect();
        crate::fields::refuse_both_of_a_pair(&fields, "envelope")?;
        Ok(Envelope { axes })
    }

    pub fn contains(&self, field: Field) -> bool {
        self.axes.iter().any(|a| a.field == field)
    }

    /// Check that every corner and listed value of the envelope is a valid design.
    pub fn validate(&self, scenario: &Scenario) -> Result<(), InputError> {
        let mut failure = None;
        self.for_each_corner(scenario, &mut |point, _| {
            if failure.is_none() {
                failure = point.validate().err();
            }
        });
        failure.map_or(Ok(()), |e| {
            Err(InputError {
                field: format!("envelope corner: {}", e.field),
                ..e
            })
        })
    }

    /// Call `f` at every combination of interval ends and listed values.
    fn for_each_corner(&self, scenario: &Scenario, f: &mut dyn FnMut(&Scenario, &[f64])) {
        let choices: Vec<Vec<f64>> = self
            .axes
            .iter()
            .map(|a| match &a.extent {
                Extent::Interval(lo, hi) if lo == hi => vec![*lo],
                Extent::Interval(lo, hi) => vec![*lo, *hi],
                Extent::Values(v) => v.clone(),
            })
            .collect();
        let mut index = vec![0usize; choices.len()];
        let mut values = vec![0.0; choices.len()];
        loop {
            let mut point = *scenario;
            for (k, axis) in self.axes.iter().enumerate() {
                values[k] = choices[k][index[k]];
                axis.field.set(&mut point, values[k]);
            }
            f(&point, &values);
            // Next combination, last axis fastest.
            let mut k = choices.len();
            loop {
                if k == 0 {
                    return;
                }
                k -= 1;
                index[k] += 1;
                if index[k] < choices[k].len() {
                    break;
                }
                index[k] = 0;
            }
        }
    }

    /// The lowest margin of `scenario` over the envelope and where it is.
    pub fn worst_point(&self, scenario: &Scenario) -> Result<WorstPoint, Error> {
        if self.axes.is_empty() {
            return Ok(WorstPoint {
                values: Vec::new(),
                margin: margin(scenario)?,
            });
        }
        // Axes whose worst end is known are pinned there; the others are searched.
        let mut base = *scenario;
        let mut searched = Vec::new();
        for (k, axis) in self.axes.iter().enumerate() {
            match (&axis.extent, known_worst_end(scenario, axis)?) {
                (Extent::Interval(..), Some(end)) => axis.field.set(&mut base, end),
                _ => searched.push(k),
            }
        }
        let sub = Envelope {
            axes: searched.iter().map(|&k| self.axes[k].clone()).collect(),
        };
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut error = None;
        sub.for_each_corner(&base, &mut |point, values| match margin(point) {
            Ok(m) if best.as_ref().is_none_or(|(b, _)| m < *b) => best = Some((m, values.to_vec())),
            Ok(_) => {}
            Err(e) => error = error.take().or(Some(e)),
        });
        if let Some(e) = error {
            return Err(e);
        }
        let (mut worst, mut at) = best.expect("an envelope has at least one corner");
        // Coordinate search along the searched intervals: interior minima.
        for _pass in 0..3 {
            let mut improved = false;
            for (j, axis) in sub.axes.iter().enumerate() {
                let Extent::Interval(lo, hi) = axis.extent else {
                    continue;
                };
                let mut point = base;
                for (a, &v) in sub.axes.iter().zip(&at) {
                    a.field.set(&mut point, v);
                }
                let (v, m) = minimise_along(&point, axis.field, lo, hi)?;
                if m < worst - 1e-15 * worst.abs().max(1.0) {
                    worst = m;
                    at[j] = v;
                    improved = true;
                }
            }
            if !improved {
                break;
            }
        }
        let mut values = Vec::new();
        for axis in &self.axes {
            let value = match sub.axes.iter().position(|a| a.field == axis.field) {
                Some(j) => at[j],
                None => known_worst_end(scenario, axis)?.expect("pinned axes have a known end"),
            };
            values.push((axis.field, value));
        }
        Ok(WorstPoint { values, margin: worst })
    }
}

/// The end of an interval axis where the margin is lowest, when the model
/// tells it (β up and ζ not up, or the reverse); `None` when it must be searched.
fn known_worst_end(scenario: &Scenario, axis: &EnvelopeAxis) -> Result<Option<f64>, InputError> {
    let Extent::Interval(lo, hi) = axis.extent else {
        return Ok(None);
    };
    let reduced = |value: f64| -> Result<(f64, f64), InputError> {
        let mut point = *scenario;
        axis.field.set(&mut point, value);
        let design = point.design.validate()?;
        Ok((design.friction_drop(), design.damping_ratio()))
    };
    let ((beta_lo, zeta_lo), (beta_hi, zeta_hi)) = (reduced(lo)?, reduced(hi)?);
    Ok(if beta_hi >= beta_lo && zeta_hi <= zeta_lo {
        Some(hi)
    } else if beta_hi <= beta_lo && zeta_hi >= zeta_lo {
        Some(lo)
    } else {
        None
    })
}

/// The lowest margin along one parameter in `[lo, hi]`: a scan of 17 points,
/// then golden-section search around the lowest.
fn minimise_along(scenario: &Scenario, field: Field, lo: f64, hi: f64) -> Result<(f64, f64), Error> {
    let at = |v: f64| -> Result<f64, Error> {
        let mut point = *scenario;
        field.set(&mut point, v);
        margin(&point)
    };
    let n = 16;
    let grid: Vec<f64> = (0..=n).map(|i| lo + (hi - lo) * i as f64 / n as f64).collect();
    let values: Vec<f64> = grid.iter().map(|&v| at(v)).collect::<Result<_, _>>()?;
    let i = (0..=n).min_by(|&a, &b| values[a].total_cmp(&values[b])).unwrap_or(0);
    let (mut a, mut b) = (grid[i.saturating_sub(1)], grid[(i + 1).min(n)]);
    let mut best = (grid[i], values[i]);
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - ratio * (b - a), a + ratio * (b - a));
    let (mut fc, mut fd) = (at(c)?, at(d)?);
    for _ in 0..60 {
        if (b - a).abs() <= 1e-12 * (a.abs() + b.abs()).max(f64::MIN_POSITIVE) {
            break;
        }
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - ratio * (b - a);
            fc = at(c)?;
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + ratio * (b - a);
            fd = at(d)?;
        }
    }
    for (v, m) in [(c, fc), (d, fd)] {
        if m < best.1 {
            best = (v, m);
        }
    }
    Ok(best)
}
