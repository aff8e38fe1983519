//! Root finding on closed-form functions: a bracketed, safeguarded Newton
//! iteration that converges to machine precision; Brent's method (argmin)
//! for functions that may fail; bisection for a yes/no test; and the one
//! scanner that finds the brackets for them (scan a sampled function for a
//! change of sign or verdict, then refine each bracket).
//!
//! Everything here is generic over the caller's error (a query's `Error`
//! holds a [`Failure`]), so that this layer names no other.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentRoot;

/// The root of `f` between `below`, where `f < 0`, and `above`, where
/// `f > 0` (either may be the larger), starting from `guess`. `f_df` returns
/// `(f(t), f'(t))`. Newton steps are taken when they stay inside the
/// shrinking bracket and shrink it fast enough; otherwise the bracket is
/// bisected (the safeguard of Numerical Recipes' `rtsafe`).
pub(crate) fn newton_bracketed(f_df: impl Fn(f64) -> (f64, f64), below: f64, above: f64, guess: f64) -> f64 {
    let (mut below, mut above) = (below, above);
    let inside = (guess - below) * (guess - above) < 0.0;
    let mut t = if inside { guess } else { 0.5 * (below + above) };
    let mut step_before_last = (above - below).abs();
    let mut last_step = step_before_last;
    let (mut f, mut df) = f_df(t);
    if f == 0.0 {
        return t;
    }
    if f < 0.0 {
        below = t;
    } else {
        above = t;
    }
    for _ in 0..200 {
        // A correction below one ulp means t is the root to machine precision.
        if (f / df).abs() <= 2.0 * f64::EPSILON * t.abs() {
            return t;
        }
        let newton = t - f / df;
        let newton_inside = (newton - below) * (newton - above) < 0.0;
        // Bisect when Newton leaves the bracket or would not halve the step of two iterations ago.
        if !newton_inside || (2.0 * f).abs() > (step_before_last * df).abs() {
            step_before_last = last_step;
            last_step = 0.5 * (above - below);
            t = below + last_step;
        } else {
            step_before_last = last_step;
            last_step = f / df;
            t = newton;
        }
        if last_step.abs() <= 2.0 * f64::EPSILON * t.abs() {
            break;
        }
        (f, df) = f_df(t);
        if f == 0.0 {
            break;
        }
        if f < 0.0 {
            below = t;
        } else {
            above = t;
        }
    }
    t
}

/// Why an argmin method (Brent's root, golden-section minimum) gave no
/// answer; the caller's error type holds it (`From<Failure>`), so that
/// numerics stays below every other layer.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure(pub String);

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// A function of one parameter, for argmin.
pub(crate) struct Along<F>(pub(crate) F);

impl<E, F> CostFunction for Along<F>
where
    F: Fn(f64) -> Result<f64, E>,
    E: std::error::Error + Send + Sync + 'static,
{
    type Param = f64;
    type Output = f64;
    fn cost(&self, value: &f64) -> Result<f64, argmin::core::Error> {
        Ok((self.0)(*value)?)
    }
}

/// The root of `f` in `[lo, hi]` (where `f` changes sign) by Brent's method,
/// argmin's `BrentRoot`, to an absolute tolerance of `1e-13 · max(|lo|, |hi|)`.
/// An error of `f` is returned as it is.
pub(crate) fn brent_root<E>(f: impl Fn(f64) -> Result<f64, E>, lo: f64, hi: f64) -> Result<f64, E>
where
    E: std::error::Error + From<Failure> + Send + Sync + 'static,
{
    let tolerance = 1e-13 * lo.abs().max(hi.abs()).max(f64::MIN_POSITIVE);
    let result = Executor::new(Along(f), BrentRoot::new(lo, hi, tolerance))
        .configure(|state| state.max_iters(200))
        .run()
        .map_err(|e| match e.downcast::<E>() {
            Ok(error) => error,
            Err(other) => E::from(Failure(format!("root in [{lo}, {hi}]: {other}"))),
        })?;
    result
        .state()
        .get_best_param()
        .copied()
        .ok_or_else(|| E::from(Failure(format!("no root in [{lo}, {hi}]"))))
}

/// The least `x` in `(lo, hi]` for which `meets(x)` holds, given that it holds
/// at `hi` and not at `lo`, to a relative `1e-13`. Bisection: robust where the
/// margin jumps (a steep Stribeck curve) or is flat (a target of 1 is met by
/// every ζ ≥ 1), and geometric while the bracket spans more than a factor of
/// two, so that a bound of 1e15 costs a few dozen steps, not a lost answer.
pub(crate) fn least_meeting<E>(mut meets: impl FnMut(f64) -> Result<bool, E>, lo: f64, hi: f64) -> Result<f64, E> {
    let (mut a, mut b) = (lo, hi);
    for _ in 0..4096 {
        let mid = if a <= 0.0 {
            if b <= 1e-300 {
                break;
            }
            b * 1e-3
        } else if b > 2.0 * a {
            (a.sqrt() * b.sqrt()).clamp(a, b)
        } else {
            a + 0.5 * (b - a)
        };
        if !(mid > a && mid < b) || b - a <= 1e-13 * b {
            break;
        }
        if meets(mid)? {
            b = mid;
        } else {
            a = mid;
        }
    }
    Ok(b)
}

/// How far [`scan_for_roots`] goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scan {
    /// Evaluate every point first, then refine every bracket (an error of an
    /// evaluation comes before any of root finding).
    All,
    /// Evaluate point by point and stop at the first bracket, once refined
    /// (for scans whose points are costly and only the nearest root counts).
    UntilFirst,
}

/// What [`scan_for_roots`] found: the state at each point evaluated, in
/// order, and the root refined in each bracket.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Scanned<S> {
    /// `evaluate(points[i])`, for every point evaluated.
    pub(crate) states: Vec<S>,
    /// One root per bracket, in the order of the points.
    pub(crate) roots: Vec<f64>,
}

/// Scan for a sign change, then find the root: `evaluate` each of `points`
/// (in order), and wherever two neighbours' states `changes` (a sign change,
/// a verdict that flips), `refine(lo, hi, &state_lo, &state_hi)` the bracket
/// `[points[i − 1], points[i]]` into a root (Brent's method, bisection —
/// the caller's choice). Errors of either are returned as they are.
pub(crate) fn scan_for_roots<S, E>(
    points: &[f64],
    mut evaluate: impl FnMut(f64) -> Result<S, E>,
    changes: impl Fn(&S, &S) -> bool,
    mut refine: impl FnMut(f64, f64, &S, &S) -> Result<f64, E>,
    scan: Scan,
) -> Result<Scanned<S>, E> {
    let mut states = Vec::with_capacity(points.len());
    let mut roots = Vec::new();
    if scan == Scan::All {
        for &x in points {
            states.push(evaluate(x)?);
        }
        for i in 1..points.len() {
            if changes(&states[i - 1], &states[i]) {
                roots.push(refine(points[i - 1], points[i], &states[i - 1], &states[i])?);
            }
        }
        return Ok(Scanned { states, roots });
    }
    for (i, &x) in points.iter().enumerate() {
        states.push(evaluate(x)?);
        if i > 0 && changes(&states[i - 1], &states[i]) {
            roots.push(refine(points[i - 1], x, &states[i - 1], &states[i])?);
            break;
        }
    }
    Ok(Scanned { states, roots })
}

/// A caller's error that holds a [`Failure`], as the argmin methods here
/// require: the unit tests' error type.
#[cfg(test)]
#[derive(Debug)]
pub(crate) struct TestError(pub(crate) Failure);

#[cfg(test)]
impl std::fmt::Display for TestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

#[cfg(test)]
impl std::error::Error for TestError {}

#[cfg(test)]
impl From<Failure> for TestError {
    fn from(e: Failure) -> Self {
        TestError(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    type Error = TestError;

    #[test]
    fn scans_for_every_sign_change_and_refines_each() {
        let points: Vec<f64> = (1..=40).map(|i| f64::from(i) * 0.25).collect();
        let found = scan_for_roots::<_, Error>(
            &points,
            |x| Ok(x.sin()),
            |a, b| (*a > 0.0) != (*b > 0.0),
            |lo, hi, _, _| brent_root(|x| Ok::<f64, Error>(x.sin()), lo, hi),
            Scan::All,
        )
        .unwrap();
        assert_eq!(found.states.len(), points.len());
        let pi = std::f64::consts::PI;
        assert_eq!(found.roots.len(), 3);
        for (root, k) in found.roots.iter().zip(1..) {
            assert!((root - f64::from(k) * pi).abs() < 1e-12, "{root}");
        }
        // Until the first: no evaluation past the first bracket.
        let first = scan_for_roots::<_, Error>(
            &points,
            |x| Ok(x > 1.1),
            |a, b| a != b,
            |lo, hi, _, _| least_meeting(|x| Ok(x > 1.1), lo, hi),
            Scan::UntilFirst,
        )
        .unwrap();
        assert_eq!(first.states.len(), 5);
        assert!((first.roots[0] - 1.1).abs() < 1e-12);
    }

    #[test]
    fn finds_cosine_root_to_machine_precision() {
        let root = newton_bracketed(|t| (t.cos(), -t.sin()), 2.0, 1.0, 1.9);
        assert!((root - std::f64::consts::FRAC_PI_2).abs() <= 4.0 * f64::EPSILON);
    }

    #[test]
    fn survives_a_flat_derivative_at_the_root() {
        // A triple root: Newton alone crawls; the bracket must still close.
        let root = newton_bracketed(|t| ((t - 0.3).powi(3), 3.0 * (t - 0.3).powi(2)), 0.0, 1.0, 2.0);
        assert!((root - 0.3).abs() < 1e-5);
    }

    #[test]
    fn stops_once_the_newton_correction_is_below_one_ulp() {
        // Regression: a converged iterate equal to a bracket end was taken for
        // "Newton left the bracket" and bisected through rounding noise.
        let evaluations = std::cell::Cell::new(0);
        let root = newton_bracketed(
            |t| {
                evaluations.set(evaluations.get() + 1);
                (
                    (-0.1 * t).exp() * (2.0 * t).cos() - 0.3,
                    -(-0.1 * t).exp() * (0.1 * (2.0 * t).cos() + 2.0 * (2.0 * t).sin()),
                )
            },
            1.0,
            0.0,
            0.55,
        );
        let (f, _) = ((-0.1 * root).exp() * (2.0 * root).cos() - 0.3, 0.0);
        assert!(f.abs() < 1e-15);
        assert!(evaluations.get() <= 7, "{} evaluations", evaluations.get());
    }
}
