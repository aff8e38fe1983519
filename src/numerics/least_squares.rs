//! Nonlinear least squares: Levenberg–Marquardt as an argmin solver, with a
//! forward-difference Jacobian, box bounds, and the statistics of a fit
//! (conditioning, covariance).
//!
//! argmin 0.11 has Gauss–Newton but no Levenberg–Marquardt. Plain Gauss–Newton
//! inverts `JᵀJ`, which fails for the nearly dependent parameters a fit must
//! diagnose and can overshoot where a residual is only piecewise smooth (the
//! stick-slip boundary); the damping `λ diag(JᵀJ)` of Marquardt keeps every
//! accepted step a descent, and shrinks to Gauss–Newton near the minimum. The
//! solver runs in argmin's [`Executor`] (iteration count, termination reason).
//!
//! Bounds are kept by projecting each trial point onto the box; a point where
//! the model cannot be evaluated (`None`) counts as an infinite cost, so the
//! damping rises and the step shrinks away from it.

use argmin::core::{Executor, IterState, Operator, Problem, Solver, State, TerminationReason, TerminationStatus, KV};
use nalgebra::{DMatrix, DVector};

use crate::numerics::cancel::{self, Cancelled};
use crate::numerics::roots::Failure;

/// A least-squares problem: its residuals at a parameter vector, `None` where
/// the model cannot be evaluated there.
pub trait Residuals {
    /// The caller's error.
    type Error;
    /// The residual vector at `p` (the same length at every `p`).
    fn residuals(&self, p: &[f64]) -> Result<Option<Vec<f64>>, Self::Error>;
}

/// How a fit is started and bounded.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Starting point, inside the bounds.
    pub start: Vec<f64>,
    /// Lower bounds (may be `-inf`).
    pub lower: Vec<f64>,
    /// Upper bounds (may be `+inf`).
    pub upper: Vec<f64>,
    /// Typical size of each parameter, > 0: it sets the difference steps and
    /// the convergence test on the step.
    pub scale: Vec<f64>,
    /// Most iterations.
    pub max_iterations: u64,
}

/// The end point of a fit.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The parameters found.
    pub params: Vec<f64>,
    /// The residuals there.
    pub residuals: Vec<f64>,
    /// Iterations done.
    pub iterations: u64,
    /// True when the fit stopped because no step lowers the cost by more than
    /// rounding (a minimum), false when it ran out of iterations.
    pub converged: bool,
}

/// `½ ‖r‖²`.
pub fn half_sum_of_squares(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|x| x * x).sum::<f64>()
}

/// The problem as an argmin operator.
struct AsOperator<'a, R: Residuals>(&'a R);

impl<R: Residuals> Operator for AsOperator<'_, R>
where
    R::Error: std::error::Error + Send + Sync + 'static,
{
    type Param = Vec<f64>;
    type Output = Option<Vec<f64>>;
    fn apply(&self, p: &Vec<f64>) -> Result<Option<Vec<f64>>, argmin::core::Error> {
        Ok(self.0.residuals(p)?)
    }
}

/// The difference step of parameter `i` at `p`.
fn step(p: f64, scale: f64) -> f64 {
    1e-7 * p.abs().max(scale)
}

/// The Jacobian of `residuals` at `p` (rows: residuals, columns: parameters),
/// by forward differences from `r = residuals(p)`, or central ones when
/// `central` (twice the evaluations, for the statistics of the end point). A
/// step that leaves the bounds or the model's domain is taken the other way.
pub fn jacobian<R: Residuals>(
    problem: &R,
    p: &[f64],
    r: &[f64],
    setup: &Setup,
    central: bool,
) -> Result<Option<DMatrix<f64>>, R::Error> {
    let mut j = DMatrix::zeros(r.len(), p.len());
    for i in 0..p.len() {
        let h = step(p[i], setup.scale[i]);
        let at = |delta: f64| -> Result<Option<Vec<f64>>, R::Error> {
            let mut q = p.to_vec();
            q[i] += delta;
            if q[i] < setup.lower[i] || q[i] > setup.upper[i] {
                return Ok(None);
            }
            problem.residuals(&q)
        };
        let column: Vec<f64> = match (at(h)?, central) {
            (Some(plus), true) => match at(-h)? {
                Some(minus) => plus.iter().zip(&minus).map(|(a, b)| (a - b) / (2.0 * h)).collect(),
                None => plus.iter().zip(r).map(|(a, b)| (a - b) / h).collect(),
            },
            (Some(plus), false) => plus.iter().zip(r).map(|(a, b)| (a - b) / h).collect(),
            (None, _) => match at(-h)? {
                Some(minus) => r.iter().zip(&minus).map(|(a, b)| (a - b) / h).collect(),
                None => return Ok(None),
            },
        };
        if column.len() != r.len() {
            return Ok(None);
        }
        j.set_column(i, &DVector::from_vec(column));
    }
    Ok(Some(j))
}

/// Levenberg–Marquardt's state beyond argmin's: the damping and the residuals.
struct Marquardt<'a> {
    setup: &'a Setup,
    lambda: f64,
    residuals: Vec<f64>,
    finished: Option<TerminationReason>,
}

type LmState = IterState<Vec<f64>, (), (), (), (), f64>;

impl<'a> Marquardt<'a> {
    fn project(&self, p: &mut [f64]) {
        for (i, x) in p.iter_mut().enumerate() {
            *x = x.clamp(self.setup.lower[i], self.setup.upper[i]);
        }
    }
}

impl<R: Residuals> Solver<AsOperator<'_, R>, LmState> for Marquardt<'_>
where
    R::Error: std::error::Error + Send + Sync + 'static,
{
    fn name(&self) -> &str {
        "Levenberg-Marquardt"
    }

    fn init(
        &mut self,
        problem: &mut Problem<AsOperator<'_, R>>,
        state: LmState,
    ) -> Result<(LmState, Option<KV>), argmin::core::Error> {
        let p = state.get_param().cloned().unwrap_or_default();
        let r = problem
            .apply(&p)?
            .ok_or_else(|| argmin::core::Error::msg("the model cannot be evaluated at the starting values"))?;
        let cost = half_sum_of_squares(&r);
        self.residuals = r;
        Ok((state.cost(cost), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<AsOperator<'_, R>>,
        state: LmState,
    ) -> Result<(LmState, Option<KV>), argmin::core::Error> {
        // A cancelled caller stops the fit between iterations (the model's own
        // evaluations may stop it sooner).
        cancel::check()?;
        let p = state.get_param().cloned().unwrap_or_default();
        let cost = state.get_cost();
        let operator = problem
            .problem
            .as_ref()
            .ok_or_else(|| argmin::core::Error::msg("no problem"))?;
        let Some(j) = jacobian(operator.0, &p, &self.residuals, self.setup, false)? else {
            self.finished = Some(TerminationReason::SolverExit("no derivative at this point".into()));
            return Ok((state, None));
        };
        let jtj = j.transpose() * &j;
        let g = j.transpose() * DVector::from_column_slice(&self.residuals);
        let diag: Vec<f64> = (0..p.len()).map(|i| jtj[(i, i)].max(1e-300)).collect();
        // A parameter on a bound that the gradient pushes outward is held there for
        // this step (an active constraint): clamping it after a coupled solve would
        // spoil the others' step, and the fit would crawl along the bound.
        let held: Vec<bool> = (0..p.len())
            .map(|i| (p[i] <= self.setup.lower[i] && g[i] > 0.0) || (p[i] >= self.setup.upper[i] && g[i] < 0.0))
            .collect();
        loop {
            let mut a = jtj.clone();
            let mut rhs = -&g;
            for (i, d) in diag.iter().enumerate() {
                a[(i, i)] += self.lambda * d;
            }
            for (i, _) in held.iter().enumerate().filter(|(_, h)| **h) {
                a.row_mut(i).fill(0.0);
                a.column_mut(i).fill(0.0);
                a[(i, i)] = 1.0;
                rhs[i] = 0.0;
            }
            let trial = a.cholesky().map(|c| c.solve(&rhs));
            if let Some(delta) = trial {
                let mut q: Vec<f64> = p.iter().zip(delta.iter()).map(|(x, d)| x + d).collect();
                self.project(&mut q);
                let moved = q
                    .iter()
                    .zip(&p)
                    .zip(&self.setup.scale)
                    .map(|((a, b), s)| ((a - b) / a.abs().max(*s)).abs())
                    .fold(0.0, f64::max);
                if moved < 1e-13 {
                    self.finished = Some(TerminationReason::SolverConverged);
                    return Ok((state, None));
                }
                if let Some(r) = problem.apply(&q)? {
                    let new_cost = half_sum_of_squares(&r);
                    if new_cost < cost {
                        self.lambda = (self.lambda / 3.0).max(1e-12);
                        self.residuals = r;
                        if cost - new_cost <= 1e-12 * cost {
                            self.finished = Some(TerminationReason::SolverConverged);
                        }
                        return Ok((state.param(q).cost(new_cost), None));
                    }
                }
            }
            self.lambda *= 4.0;
            if self.lambda > 1e16 {
                // No step, however short, lowers the cost: a minimum to rounding.
                self.finished = Some(TerminationReason::SolverConverged);
                return Ok((state, None));
            }
        }
    }

    fn terminate(&mut self, _state: &LmState) -> TerminationStatus {
        match &self.finished {
            Some(reason) => TerminationStatus::Terminated(reason.clone()),
            None => TerminationStatus::NotTerminated,
        }
    }
}

/// Minimise `½ ‖r(p)‖²` from `setup.start` within the bounds. An error of the
/// problem comes back as it is; a cancelled caller's token ([`cancel`]) stops
/// the fit at its next iteration with [`Cancelled`].
pub fn levenberg_marquardt<R: Residuals>(problem: &R, setup: &Setup) -> Result<Fit, R::Error>
where
    R::Error: std::error::Error + From<Failure> + From<Cancelled> + Send + Sync + 'static,
{
    let solver = Marquardt {
        setup,
        lambda: 1e-3,
        residuals: Vec::new(),
        finished: None,
    };
    let mut start = setup.start.clone();
    solver.project(&mut start);
    let result = Executor::new(AsOperator(problem), solver)
        .configure(|state| state.param(start).max_iters(setup.max_iterations))
        .run()
        .map_err(|e| match e.downcast::<R::Error>() {
            Ok(error) => error,
            Err(other) => match other.downcast::<Cancelled>() {
                Ok(cancelled) => R::Error::from(cancelled),
                Err(other) => R::Error::from(Failure(format!("least squares: {other}"))),
            },
        })?;
    let state = result.state();
    let params = state.get_param().cloned().unwrap_or_default();
    let converged = matches!(state.get_termination_reason(), Some(TerminationReason::SolverConverged));
    let residuals = problem
        .residuals(&params)?
        .ok_or_else(|| Failure("the model cannot be evaluated at the fitted values".into()))?;
    Ok(Fit {
        params,
        residuals,
        iterations: state.get_iter(),
        converged,
    })
}

/// How well a Jacobian determines its parameters.
#[derive(Debug, Clone)]
pub struct Conditioning {
    /// Ratio of the largest to the smallest singular value of the Jacobian
    /// with unit-length columns (infinite when a column is zero).
    pub condition: f64,
    /// The direction in parameter space (unit columns) that the data determine
    /// least: the right singular vector of the smallest singular value.
    pub weakest: Vec<f64>,
}

/// The conditioning of `j` with its columns scaled to unit length, so that
/// units do not matter.
pub fn conditioning(j: &DMatrix<f64>) -> Conditioning {
    let mut scaled = j.clone();
    for mut column in scaled.column_iter_mut() {
        let norm = column.norm();
        if norm > 0.0 {
            column /= norm;
        }
    }
    // A non-finite entry would keep the SVD iterating for ever; bound it anyway.
    let svd = scaled
        .iter()
        .all(|x| x.is_finite())
        .then(|| nalgebra::SVD::try_new(scaled, false, true, f64::EPSILON, 10_000))
        .flatten();
    let Some(svd) = svd else {
        return Conditioning {
            condition: f64::INFINITY,
            weakest: vec![0.0; j.ncols()],
        };
    };
    let values = &svd.singular_values;
    let (mut lo, mut hi, mut at) = (f64::INFINITY, 0.0f64, 0);
    for (i, &s) in values.iter().enumerate() {
        hi = hi.max(s);
        if s < lo {
            lo = s;
            at = i;
        }
    }
    let weakest = svd
        .v_t
        .map(|vt| vt.row(at).iter().copied().collect())
        .unwrap_or_default();
    Conditioning {
        condition: if lo > 0.0 { hi / lo } else { f64::INFINITY },
        weakest,
    }
}

/// The covariance `s² (JᵀJ)⁻¹` of the parameters, `s² = ‖r‖² / (n − p)`, or
/// `None` when `JᵀJ` is singular or there are no more residuals than parameters.
pub fn covariance(j: &DMatrix<f64>, r: &[f64]) -> Option<DMatrix<f64>> {
    let (n, p) = j.shape();
    if n <= p {
        return None;
    }
    let s2 = 2.0 * half_sum_of_squares(r) / (n - p) as f64;
    let inverse = (j.transpose() * j).try_inverse()?;
    Some(inverse * s2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::roots::TestError;

    impl From<Cancelled> for TestError {
        fn from(cancelled: Cancelled) -> Self {
            TestError(Failure(cancelled.to_string()))
        }
    }

    /// `y = a exp(−b t)` sampled without noise.
    struct Decay {
        t: Vec<f64>,
        y: Vec<f64>,
    }

    impl Residuals for Decay {
        type Error = TestError;
        fn residuals(&self, p: &[f64]) -> Result<Option<Vec<f64>>, TestError> {
            Ok(Some(
                self.t
                    .iter()
                    .zip(&self.y)
                    .map(|(t, y)| p[0] * (-p[1] * t).exp() - y)
                    .collect(),
            ))
        }
    }

    fn decay() -> Decay {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let y = t.iter().map(|t| 2.5 * (-1.3 * t).exp()).collect();
        Decay { t, y }
    }

    fn setup(start: Vec<f64>) -> Setup {
        Setup {
            lower: vec![f64::NEG_INFINITY; start.len()],
            upper: vec![f64::INFINITY; start.len()],
            scale: vec![1.0; start.len()],
            start,
            max_iterations: 200,
        }
    }

    #[test]
    fn recovers_an_exponential_from_far_away() {
        let problem = decay();
        let fit = levenberg_marquardt(&problem, &setup(vec![0.5, 5.0])).unwrap();
        assert!(fit.converged);
        assert!(
            (fit.params[0] - 2.5).abs() < 1e-9 && (fit.params[1] - 1.3).abs() < 1e-9,
            "{:?}",
            fit.params
        );
    }

    #[test]
    fn a_cancelled_fit_stops_at_its_next_iteration() {
        let problem = decay();
        let token = cancel::Cancel::new();
        token.cancel();
        let failed = cancel::scope(Some(&token), || levenberg_marquardt(&problem, &setup(vec![0.5, 5.0])));
        assert_eq!(failed.unwrap_err().to_string(), Cancelled.to_string());
    }

    #[test]
    fn bounds_hold_and_iterations_run_out() {
        let problem = decay();
        let mut s = setup(vec![0.5, 5.0]);
        s.upper = vec![2.0, 10.0];
        let fit = levenberg_marquardt(&problem, &s).unwrap();
        assert!(
            fit.params[0] <= 2.0 && (fit.params[0] - 2.0).abs() < 1e-9,
            "{:?}",
            fit.params
        );
        s.upper = vec![f64::INFINITY; 2];
        s.max_iterations = 1;
        assert!(!levenberg_marquardt(&problem, &s).unwrap().converged);
    }

    #[test]
    fn a_product_of_two_parameters_is_ill_conditioned() {
        // y = a b t: only the product is determined.
        let t: Vec<f64> = (1..30).map(f64::from).collect();
        let j = DMatrix::from_fn(t.len(), 2, |i, c| if c == 0 { 3.0 * t[i] } else { 2.0 * t[i] });
        let c = conditioning(&j);
        assert!(c.condition > 1e12, "{}", c.condition);
        assert!(
            (c.weakest[0].abs() - c.weakest[1].abs()).abs() < 1e-9,
            "{:?}",
            c.weakest
        );
        assert!(covariance(&j, &t).is_none_or(|m| m.iter().any(|x| x.abs() > 1e10)));
    }

    #[test]
    fn covariance_of_a_line_is_the_textbook_one() {
        // y = a + b t with residuals r: var(b) = s² / Σ(t − t̄)².
        let t: Vec<f64> = (0..10).map(f64::from).collect();
        let r: Vec<f64> = (0..10).map(|i| if i % 2 == 0 { 0.1 } else { -0.1 }).collect();
        let j = DMatrix::from_fn(10, 2, |i, c| if c == 0 { 1.0 } else { t[i] });
        let cov = covariance(&j, &r).unwrap();
        let s2 = 0.1 / 8.0;
        let sxx: f64 = t.iter().map(|x| (x - 4.5) * (x - 4.5)).sum();
        assert!((cov[(1, 1)] - s2 / sxx).abs() < 1e-15);
    }
}
