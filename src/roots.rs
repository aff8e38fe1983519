//! Root finding on closed-form functions: a bracketed, safeguarded Newton
//! iteration that converges to machine precision.

/// The root of `f` in `[lo, hi]`, where `f` changes sign (or vanishes at an end).
/// `f_df` returns `(f(t), f'(t))`. Newton steps are taken when they stay inside
/// the shrinking bracket and shrink it fast enough; otherwise the bracket is
/// bisected (the safeguard of Numerical Recipes' `rtsafe`).
pub fn newton_bracketed(f_df: impl Fn(f64) -> (f64, f64), lo: f64, hi: f64) -> f64 {
    let (f_lo, _) = f_df(lo);
    let (f_hi, _) = f_df(hi);
    if f_lo == 0.0 {
        return lo;
    }
    if f_hi == 0.0 {
        return hi;
    }
    debug_assert!(f_lo.signum() != f_hi.signum(), "root not bracketed: f({lo}) = {f_lo}, f({hi}) = {f_hi}");
    // Orient the bracket so that f(below) < 0 < f(above).
    let (mut below, mut above) = if f_lo < 0.0 { (lo, hi) } else { (hi, lo) };
    let mut t = 0.5 * (lo + hi);
    let mut step_before_last = (hi - lo).abs();
    let mut last_step = step_before_last;
    let (mut f, mut df) = f_df(t);
    for _ in 0..200 {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_cosine_root_to_machine_precision() {
        let root = newton_bracketed(|t| (t.cos(), -t.sin()), 1.0, 2.0);
        assert!((root - std::f64::consts::FRAC_PI_2).abs() <= 4.0 * f64::EPSILON);
    }

    #[test]
    fn survives_a_flat_derivative_at_the_root() {
        // A triple root: Newton alone crawls; the bracket must still close.
        let root = newton_bracketed(|t| ((t - 0.3).powi(3), 3.0 * (t - 0.3).powi(2)), 0.0, 1.0);
        assert!((root - 0.3).abs() < 1e-5);
    }
}
