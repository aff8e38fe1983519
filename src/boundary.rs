//! The stick-slip boundary `M = 0` (or any level of the margin) in the plane of two parameters, traced by
//! root finding on the velocity margin (never read off a grid): for each of
//! many values of `x`, the margin is scanned along `y` for sign changes and
//! each one is refined by Brent's method.

use crate::fields::Field;
use crate::margin::{margin, parameter_root};
use crate::problem::Scenario;

/// The boundary as branches: branch `k` holds the `k`-th crossing (in
/// increasing `y`) of every `x` column that has one, in increasing `x`.
pub type Branches = Vec<Vec<(f64, f64)>>;

/// Points `lo..=hi`, `count` of them, evenly spaced.
pub fn linspace(lo: f64, hi: f64, count: usize) -> impl Iterator<Item = f64> {
    let last = count.saturating_sub(1).max(1) as f64;
    (0..count).map(move |i| {
        if i + 1 == count {
            hi
        } else {
            lo + (hi - lo) * i as f64 / last
        }
    })
}

/// Trace `M = level` (0: the stick-slip boundary) over `x ∈ x_range`,
/// `y ∈ y_range` with every other field as in `scenario`.
pub fn trace(
    scenario: &Scenario,
    (x, x_range): (Field, (f64, f64)),
    (y, y_range): (Field, (f64, f64)),
    columns: usize,
    scan: usize,
    level: f64,
) -> Branches {
    let mut branches: Branches = Vec::new();
    for x_value in linspace(x_range.0, x_range.1, columns) {
        let mut column = *scenario;
        x.set(&mut column, x_value);
        let samples: Vec<(f64, Option<f64>)> = linspace(y_range.0, y_range.1, scan)
            .map(|y_value| {
                let mut point = column;
                y.set(&mut point, y_value);
                (y_value, margin(&point).ok().map(|m| m - level))
            })
            .collect();
        let mut crossing = 0;
        for pair in samples.windows(2) {
            let ((y0, Some(m0)), (y1, Some(m1))) = (pair[0], pair[1]) else {
                continue;
            };
            if m0 == 0.0 || m0.signum() != m1.signum() && m1 != 0.0 {
                let root = if m0 == 0.0 {
                    Ok(y0)
                } else {
                    parameter_root(&column, y, y0, y1, level)
                };
                if let Ok(y_root) = root {
                    if branches.len() <= crossing {
                        branches.push(Vec::new());
                    }
                    branches[crossing].push((x_value, y_root));
                    crossing += 1;
                }
            }
        }
    }
    branches
}
