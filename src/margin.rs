//! The velocity margin as the objective of design queries (DESIGN §2, §5).
//!
//! `M = v_min / u` of the free oscillation after a break-away at `F_s`, with
//! the slip continued past `v = 0`: continuous in every parameter, `M > 0`
//! exactly when there is no stick-slip. Sticking time, which jumps at the
//! boundary from at least `(F_s − F_c)/(k u)` to 0, is never searched on.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentRoot;

use crate::error::Error;
use crate::fields::Field;
use crate::problem::Scenario;

/// The velocity margin of a scenario's design, by the scenario's engine.
pub fn margin(scenario: &Scenario) -> Result<f64, Error> {
    let (design, method, _) = scenario.resolve()?;
    method.margin(&design)
}

/// The margin of `scenario` with `field` set to `value`.
pub fn margin_with(scenario: &Scenario, field: Field, value: f64) -> Result<f64, Error> {
    let mut scenario = *scenario;
    field.set(&mut scenario, value);
    margin(&scenario)
}

/// A function of one parameter, for argmin.
struct Along<F>(F);

impl<F: Fn(f64) -> Result<f64, Error>> CostFunction for Along<F> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, value: &f64) -> Result<f64, argmin::core::Error> {
        Ok((self.0)(*value)?)
    }
}

/// The root of `f` in `[lo, hi]` (where `f` changes sign) by Brent's method,
/// argmin's `BrentRoot`, to an absolute tolerance of `1e-13 · max(|lo|, |hi|)`.
pub fn brent_root(f: impl Fn(f64) -> Result<f64, Error>, lo: f64, hi: f64) -> Result<f64, Error> {
    let tolerance = 1e-13 * lo.abs().max(hi.abs()).max(f64::MIN_POSITIVE);
    let result = Executor::new(Along(f), BrentRoot::new(lo, hi, tolerance))
        .configure(|state| state.max_iters(200))
        .run()
        .map_err(|e| match e.downcast::<Error>() {
            Ok(error) => error,
            Err(other) => Error::Numerical(format!("root in [{lo}, {hi}]: {other}")),
        })?;
    result
        .state()
        .get_best_param()
        .copied()
        .ok_or_else(|| Error::Numerical(format!("no root in [{lo}, {hi}]")))
}

/// The value of `field` in `[lo, hi]` where the margin equals `target`;
/// the margin minus `target` must change sign over the bracket.
pub fn parameter_root(scenario: &Scenario, field: Field, lo: f64, hi: f64, target: f64) -> Result<f64, Error> {
    brent_root(|v| Ok(margin_with(scenario, field, v)? - target), lo, hi)
}

/// The gradient of `f` at `y` by central differences (step `1e-6 · max(|y_i|, 1)`),
/// one-sided where a bound `[lo_i, hi_i]` forbids a side; `f(y)` is given as `f_y`.
pub fn central_differences(
    f: impl Fn(&[f64]) -> Result<f64, Error>,
    y: &[f64],
    f_y: f64,
    (lo, hi): (&[f64], &[f64]),
) -> Result<Vec<f64>, Error> {
    (0..y.len())
        .map(|i| {
            let h = 1e-6 * y[i].abs().max(1.0);
            let (mut plus, mut minus) = (y.to_vec(), y.to_vec());
            plus[i] = (y[i] + h).min(hi[i]);
            minus[i] = (y[i] - h).max(lo[i]);
            let f_plus = if plus[i] == y[i] { f_y } else { f(&plus)? };
            let f_minus = if minus[i] == y[i] { f_y } else { f(&minus)? };
            Ok((f_plus - f_minus) / (plus[i] - minus[i]))
        })
        .collect()
}

/// The margin and its gradient `∂M/∂ln p` with respect to the log of each of
/// `fields` (DESIGN §5: the design advisor's constraint and its slope). The
/// margin is smooth in every parameter (except where a steep Stribeck curve
/// makes it jump), so careful central differences in `ln p` suffice; at
/// `F_s/F_c = 1`, where the ratio cannot fall, the difference is one-sided.
pub fn log_gradient(scenario: &Scenario, fields: &[Field]) -> Result<(f64, Vec<f64>), Error> {
    let (design, _) = scenario.validate()?;
    let logs: Vec<f64> = fields.iter().map(|f| f.value_in(&design, 0.0).ln()).collect();
    let lower: Vec<f64> = fields
        .iter()
        .map(|f| {
            if *f == Field::StaticRatio {
                0.0
            } else {
                f64::NEG_INFINITY
            }
        })
        .collect();
    let upper = vec![f64::INFINITY; fields.len()];
    let at = |y: &[f64]| {
        let mut s = *scenario;
        for (f, &yi) in fields.iter().zip(y) {
            f.set(&mut s, yi.exp());
        }
        margin(&s)
    };
    let m = margin(scenario)?;
    Ok((m, central_differences(at, &logs, m, (&lower, &upper))?))
}
