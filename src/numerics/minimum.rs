//! One-dimensional minimisation: argmin's golden-section search, generic
//! over the caller's error like the root finders.

use argmin::core::{Executor, State};
use argmin::solver::goldensectionsearch::GoldenSectionSearch;

use crate::numerics::roots::{Along, Failure};

/// The lowest value of `f` on `[lo, hi]` by golden-section search from
/// `guess` (in `[lo, hi]`), to a bracket of `1e-12` relative (at most 60
/// steps): the point and `f` there. An error of `f` is returned as it is.
/// A local minimum: the caller brackets the global one (e.g. by a scan).
pub(crate) fn golden_section_min<E>(
    f: impl Fn(f64) -> Result<f64, E>,
    lo: f64,
    hi: f64,
    guess: f64,
) -> Result<(f64, f64), E>
where
    E: std::error::Error + From<Failure> + Send + Sync + 'static,
{
    let fail = |what: String| E::from(Failure(format!("minimum in [{lo}, {hi}]: {what}")));
    let solver = GoldenSectionSearch::new(lo, hi)
        .and_then(|s| s.with_tolerance(1e-12))
        .map_err(|e| fail(e.to_string()))?;
    let result = Executor::new(Along(f), solver)
        .configure(|state| state.param(guess.clamp(lo, hi)).max_iters(60))
        .run()
        .map_err(|e| match e.downcast::<E>() {
            Ok(error) => error,
            Err(other) => fail(other.to_string()),
        })?;
    let state = result.state();
    let best = state
        .get_best_param()
        .copied()
        .ok_or_else(|| fail("no point evaluated".into()))?;
    Ok((best, state.get_best_cost()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::roots::TestError as Error;

    #[test]
    fn finds_an_interior_minimum_and_a_minimum_at_a_bound() {
        let (x, fx) = golden_section_min::<Error>(|x| Ok((x - 0.3).powi(2) + 1.0), 0.0, 1.0, 0.5).unwrap();
        assert!((x - 0.3).abs() < 1e-6, "{x}");
        assert!((fx - 1.0).abs() < 1e-12);
        let (x, _) = golden_section_min::<Error>(Ok, 2.0, 3.0, 2.0).unwrap();
        assert!((x - 2.0).abs() < 1e-9, "{x}");
    }

    #[test]
    fn an_error_of_the_function_comes_back_as_it_is() {
        let failed = golden_section_min::<Error>(|_| Err(Error(Failure("boom".into()))), 0.0, 1.0, 0.5);
        assert_eq!(failed.unwrap_err().to_string(), "boom");
    }
}
