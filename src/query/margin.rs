//! The velocity margin as the objective of design queries.
//!
//! **Definition.** `M = v_min / u` (–): the least velocity of the slip that
//! follows a break-away at `F_s`, relative to the drive velocity `u`, with the
//! slip continued past `v = 0` as if the block could not stick (forward
//! friction throughout), up to the velocity minimum after its first peak.
//! `M > 0` exactly when the block never comes to rest again, i.e. when there
//! is no stick-slip; `M = 1` is a slip that never slows below `u`.
//!
//! **Why it is searched, and not sticking time.** `M` is continuous in every
//! parameter and changes sign at the stick-slip boundary, so Brent's method
//! brackets and refines the boundary, bisection finds the least damping and
//! the design search has a gradient. Sticking time jumps at the boundary from
//! at least `(F_s − F_c)/(k u)` to 0 and is flat (zero) on the safe side: a
//! root finder or a gradient learns nothing from it. It is never searched on.
//!
//! **How it is computed** ([`crate::engine::method::Method::margin`]): for the
//! exact engine (stiction) in closed form, from the free damped oscillation
//! after the break-away (`crate::engine::exact`); for the numerical engine by
//! integrating that slip to the engine's tolerances
//! (`crate::engine::numerical::velocity_margin`), LuGre on its steady-state
//! curve `g(v) + σ2 v`. A scenario's margin uses the engine its
//! `[simulation]` section chooses for its model.

use crate::error::Error;
use crate::numerics::roots::brent_root;
use crate::problem::fields::Field;
use crate::problem::scenario::Scenario;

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

/// The value of `field` in `[lo, hi]` where the margin equals `target`;
/// the margin minus `target` must change sign over the bracket.
pub fn parameter_root(scenario: &Scenario, field: Field, lo: f64, hi: f64, target: f64) -> Result<f64, Error> {
    brent_root(|v| Ok(margin_with(scenario, field, v)? - target), lo, hi)
}

/// The gradient of `f` at `y` by central differences (step `1e-6 · max(|y_i|, 1)`),
/// one-sided where a bound `[lo_i, hi_i]` forbids a side; `f(y)` is given as `f_y`.
pub(crate) fn central_differences(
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
/// `fields` (the design advisor's constraint and its slope). The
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

/// The damping ratio of the least-damped mode of steady sliding at `v = u`
/// (–), from the motion linearised about it: `min −Re λ / |λ|` over its
/// eigenvalues `λ`, in `[−1, 1]`. Steady sliding is linearly stable exactly
/// when it is `> 0`; a small perturbation then decays, and the motion, once no
/// longer sticking, settles to `v = u`.
///
/// With `δs = δ(y − x)`, every friction law gives `m δv̇ = k δs − c δv − δF`:
///
/// - **stiction, stribeck**: `δF = g′(u) δv` with `g` the sliding curve, so
///   `m λ² + (c + g′) λ + k = 0`; for stiction `g′ = 0` and the ratio is
///   `min(ζ, 1)`.
/// - **lugre**: with `a = σ0 u / g(u)` and `b = u g′(u) / g(u)`, the bristle
///   obeys `δż = b δv − a δz` and `δF = (σ0 − σ1 a) δz + (σ1 b + σ2) δv`,
///   which gives `m λ³ + (m a + C) λ² + (k + a (c + σ2 + g′)) λ + k a = 0`,
///   `C = c + σ1 b + σ2`.
///
/// The damper's placement does not matter: at `v = u` both give `−c δv`.
///
/// A motor drive couples the motor to this: its mode is the coupled
/// system's, [`crate::engine::drive_train::mode_damping`].
pub fn sliding_mode_damping(design: &crate::model::design::Design) -> f64 {
    use crate::model::friction::FrictionLaw;
    if let Some(coupled) = crate::engine::drive_train::mode_damping(design) {
        return coupled;
    }
    let (m, k, c, u) = (
        design.mass(),
        design.stiffness(),
        design.damping(),
        design.drive_velocity(),
    );
    let friction = design.friction();
    let slope = friction.sliding_slope(u);
    let roots = match friction.law() {
        FrictionLaw::Stiction | FrictionLaw::Stribeck { .. } => quadratic_roots(1.0, (c + slope) / m, k / m).to_vec(),
        FrictionLaw::Lugre {
            sigma0, sigma1, sigma2, ..
        } => {
            // `g` here is the bristle's steady curve, without the viscous σ2 v.
            let g = friction.sliding_magnitude(u) - sigma2 * u;
            let g_slope = slope - sigma2;
            let a = sigma0 * u / g;
            let b = u * g_slope / g;
            let big_c = c + sigma1 * b + sigma2;
            cubic_roots((m * a + big_c) / m, (k + a * (c + sigma2 + g_slope)) / m, k * a / m)
        }
    };
    roots
        .iter()
        .map(|&(re, im)| {
            let size = re.hypot(im);
            if size == 0.0 {
                0.0
            } else {
                -re / size
            }
        })
        .fold(1.0, f64::min)
}

/// The roots `(re, im)` of `a λ² + b λ + c`, written so that neither cancels.
fn quadratic_roots(a: f64, b: f64, c: f64) -> [(f64, f64); 2] {
    let discriminant = b * b - 4.0 * a * c;
    if discriminant >= 0.0 {
        let q = -0.5 * (b + b.signum() * discriminant.sqrt());
        if q == 0.0 {
            return [(0.0, 0.0), (0.0, 0.0)];
        }
        [(q / a, 0.0), (c / q, 0.0)]
    } else {
        let im = 0.5 * (-discriminant).sqrt() / a;
        [(-0.5 * b / a, im), (-0.5 * b / a, -im)]
    }
}

/// The roots of the monic cubic `λ³ + p λ² + q λ + r` with `r > 0`: the real
/// root below 0 by bisection to one ulp (robust for the stiff LuGre bristle,
/// whose root is far from the others), then the deflated quadratic.
fn cubic_roots(p: f64, q: f64, r: f64) -> Vec<(f64, f64)> {
    let f = |x: f64| ((x + p) * x + q) * x + r;
    // f(0) = r > 0 and f(−∞) < 0: a root lies in [−bound, 0] (Cauchy's bound).
    let bound = 1.0 + p.abs().max(q.abs()).max(r.abs());
    let (mut lo, mut hi) = (-bound, 0.0);
    for _ in 0..2100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let root = 0.5 * (lo + hi);
    // λ³ + p λ² + q λ + r = (λ − root)(λ² + (p + root) λ + (−r / root)).
    let mut roots = vec![(root, 0.0)];
    roots.extend(quadratic_roots(1.0, p + root, -r / root));
    roots
}
