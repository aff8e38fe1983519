//! The load driven by a measured drive: the design's mass, spring and damper,
//! whose far spring end follows a prescribed motion `y(t)` instead of `u t`.
//!
//! **The drive.** It is given at sample times `t_i`, either by its velocities
//! `ẏ_i` or by its positions `y_i` ([`Drive`]):
//! - velocities are interpolated **linearly in the velocity**: `ẏ` is
//!   piecewise linear, `y` piecewise quadratic, and `y` at the samples is the
//!   exact integral of that (the trapezoid rule) from `y(t_0) = 0`;
//! - positions are interpolated **linearly in the position**: `y` is piecewise
//!   linear, and `ẏ` is constant between two samples and steps at each.
//!
//! **The equations.** With `c_d` the damper to the drive and `c_g` the damper
//! to ground (the design's placement), the force of spring and damper on the
//! block is `F_e = k (y − x) + c_d (ẏ − v) − c_g v`, and `m v̇ = F_e − F` with
//! the friction `F` of the design's law:
//! - **stiction and Stribeck** stick truly. While stuck (`v = 0`, `x` fixed)
//!   friction holds `F_e` as long as `|F_e| < F_s`; the block breaks away
//!   the instant `|F_e|` reaches `F_s`, in the direction `σ = sgn F_e`, and
//!   slides with `F = σ (F(|v|) − σ_v |v|) + σ_v v`
//!   ([`Friction::sliding_against`](crate::model::friction::Friction::sliding_against))
//!   until `σ v` falls to 0. There it sticks if `|F_e| < F_s`, and slides on in
//!   the direction of `F_e` otherwise: a drive that pushes back past `−F_s`
//!   gives a backward slip (the steady engines, whose drive only advances,
//!   break away forwards only);
//! - **LuGre** is one smooth system in `(x, v, z)`, `ż = v − σ0 |v| z / g(v)`,
//!   `F = σ0 z + σ1 ż + σ2 v`, without modes.
//!
//! **The method.** The motion is integrated from sample to sample, where the
//! drive is smooth, in equal classical Runge–Kutta (RK4) steps no longer than
//! `1/`[`STEPS_PER_OSCILLATION`] of the load's natural period (and, for LuGre,
//! short enough for its bristles: [`step_limit`]). A stuck block needs no
//! steps: between two samples `F_e` is a quadratic (velocity interpolation) or
//! linear (position) function of time, monotone on each side of its vertex, so
//! the break-away is the root of `|F_e(t)| − F_s` on that piece, found by
//! Brent's method to `1e-13` of the time. A stick is located inside the step
//! whose end has `σ v ≤ 0` as the root of `τ ↦ σ v(τ)` of the RK4 step of
//! length `τ` from the step's start, by Brent's method too, so the stick state
//! is the integrator's own. RK4's error falls as the fourth power of the step:
//! at 2000 steps per natural period the motion under a constant drive agrees
//! with the exact engine's to about `1e-10` of `F_s/k` over several cycles.
//!
//! **Limits.** A run takes at most [`MAX_STEPS`] steps (refused before it
//! starts). A velocity that dips to 0 and back within one step is not seen
//! as a stick; at thousands of steps per period no slip is that short.

use crate::error::Error;
use crate::model::design::{DamperPlacement, Design};
use crate::model::friction::{Friction, FrictionLaw};
use crate::numerics::roots::brent_root;

/// RK4 steps per natural period `2π √(m/k)` of the load.
pub const STEPS_PER_OSCILLATION: f64 = 2000.0;

/// RK4 steps per period of LuGre's bristle oscillation `2π √(m/(k + σ0))`.
const STEPS_PER_BRISTLE_OSCILLATION: f64 = 100.0;

/// Most RK4 steps of one run: about a second of work.
pub const MAX_STEPS: f64 = 2e7;

/// How the drive is interpolated between its samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Linear in the velocity: `y` piecewise quadratic.
    Velocity,
    /// Linear in the position: `ẏ` piecewise constant.
    Position,
}

/// A measured drive: its samples and how they are interpolated.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    t: Vec<f64>,
    /// Position at each sample (m).
    y: Vec<f64>,
    /// Velocity: at each sample (velocity interpolation), or on the interval
    /// that starts there (position interpolation; the last repeats the one before).
    v: Vec<f64>,
    interpolation: Interpolation,
}

/// An error unless `t` and `values` are at least two finite samples with `t`
/// strictly increasing (a measured record's columns are checked so before).
fn check_samples(t: &[f64], values: &[f64]) -> Result<(), Error> {
    let finite = t.iter().chain(values).all(|x| x.is_finite());
    if t.len() < 2 || t.len() != values.len() || !finite || t.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::Internal(format!(
            "a measured drive needs two or more finite samples at increasing times ({} times, {} values)",
            t.len(),
            values.len()
        )));
    }
    Ok(())
}

impl Drive {
    /// The drive of velocities `v` (m/s) at times `t`, linear in the velocity
    /// between samples; its position starts at 0.
    pub fn from_velocity(t: &[f64], v: &[f64]) -> Result<Drive, Error> {
        check_samples(t, v)?;
        let mut y = vec![0.0; t.len()];
        for i in 1..t.len() {
            y[i] = y[i - 1] + 0.5 * (v[i - 1] + v[i]) * (t[i] - t[i - 1]);
        }
        Ok(Drive {
            t: t.to_vec(),
            y,
            v: v.to_vec(),
            interpolation: Interpolation::Velocity,
        })
    }

    /// The drive of positions `y` (m) at times `t`, linear in the position
    /// between samples.
    pub fn from_position(t: &[f64], y: &[f64]) -> Result<Drive, Error> {
        check_samples(t, y)?;
        let v = (0..t.len())
            .map(|i| {
                let j = i.min(t.len() - 2);
                (y[j + 1] - y[j]) / (t[j + 1] - t[j])
            })
            .collect();
        Ok(Drive {
            t: t.to_vec(),
            y: y.to_vec(),
            v,
            interpolation: Interpolation::Position,
        })
    }

    /// The sample times (s).
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The drive's position at each sample (m).
    pub fn positions(&self) -> &[f64] {
        &self.y
    }

    /// How it is interpolated.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// Position and velocity at time `t` within interval `i` (`t_i ≤ t ≤ t_{i+1}`).
    fn at(&self, i: usize, t: f64) -> (f64, f64) {
        let tau = t - self.t[i];
        match self.interpolation {
            Interpolation::Velocity => {
                let a = (self.v[i + 1] - self.v[i]) / (self.t[i + 1] - self.t[i]);
                (self.y[i] + tau * (self.v[i] + 0.5 * a * tau), self.v[i] + a * tau)
            }
            Interpolation::Position => (self.y[i] + self.v[i] * tau, self.v[i]),
        }
    }

    /// The time in `(from, to)` of interval `i` where `F_e = k y + c_d ẏ + const`
    /// turns (`k ẏ + c_d ÿ = 0`), if any.
    fn force_vertex(&self, i: usize, k: f64, c_drive: f64, from: f64, to: f64) -> Option<f64> {
        if self.interpolation == Interpolation::Position {
            return None;
        }
        let a = (self.v[i + 1] - self.v[i]) / (self.t[i + 1] - self.t[i]);
        if a == 0.0 {
            return None;
        }
        let t = self.t[i] - self.v[i] / a - c_drive / k;
        (t > from && t < to).then_some(t)
    }

    fn max_speed(&self) -> f64 {
        self.v.iter().fold(0.0, |m, v| m.max(v.abs()))
    }
}

/// The state the run starts from, at the drive's first sample: the block at
/// rest with the spring stretched by `stretch` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    /// Spring stretch `y − x` at the start (m).
    pub stretch: f64,
    /// LuGre's bristle deflection at the start (m); `None`: the bristles hold
    /// the applied force, `σ0 z = F_e`, as friction at rest does.
    pub bristle: Option<f64>,
}

/// The motion at one drive sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivenState {
    /// Time (s).
    pub t: f64,
    /// Block position (m).
    pub x: f64,
    /// Block velocity (m/s).
    pub v: f64,
    /// Drive position (m).
    pub y: f64,
}

/// The load's constants.
#[derive(Debug, Clone, Copy)]
struct Load {
    m: f64,
    k: f64,
    c_drive: f64,
    c_ground: f64,
    friction: Friction,
}

impl Load {
    fn new(design: &Design) -> Load {
        let (c_drive, c_ground) = match design.damper() {
            DamperPlacement::Drive => (design.damping(), 0.0),
            DamperPlacement::Ground => (0.0, design.damping()),
        };
        Load {
            m: design.mass(),
            k: design.stiffness(),
            c_drive,
            c_ground,
            friction: design.friction(),
        }
    }

    /// Spring and damper force on the block (N) with the drive at `(y, ẏ)`.
    fn applied(&self, y: f64, y_rate: f64, x: f64, v: f64) -> f64 {
        self.k * (y - x) + self.c_drive * (y_rate - v) - self.c_ground * v
    }
}

/// The longest RK4 step (s) for `design` under `drive`: the load's natural
/// period over [`STEPS_PER_OSCILLATION`], its damping's time scale, and for
/// LuGre the bristles' oscillation, damping and relaxation `σ0 |v| / g`
/// (at four times the drive's fastest speed), which an explicit step must
/// resolve to stay stable.
pub fn step_limit(design: &Design, drive: &Drive) -> f64 {
    let load = Load::new(design);
    let (m, k) = (load.m, load.k);
    let damping = load.c_drive + load.c_ground + load.friction.viscous();
    let mut step = (std::f64::consts::TAU * (m / k).sqrt() / STEPS_PER_OSCILLATION).min(0.1 * m / damping);
    if let FrictionLaw::Lugre { sigma0, sigma1, .. } = load.friction.law() {
        let bristle = std::f64::consts::TAU * (m / (k + sigma0)).sqrt() / STEPS_PER_BRISTLE_OSCILLATION;
        let relaxation = 4.0 * drive.max_speed() * sigma0 / load.friction.kinetic_force();
        step = step
            .min(bristle)
            .min(0.5 * m / (damping + sigma1))
            .min(0.5 / relaxation);
    }
    step
}

/// The motion of `design` driven by `drive` from `start`, at the drive's first
/// `samples` samples (all of them when there are fewer).
pub fn simulate(design: &Design, drive: &Drive, start: Start, samples: usize) -> Result<Vec<DrivenState>, Error> {
    let n = samples.min(drive.t.len());
    if n == 0 {
        return Ok(Vec::new());
    }
    let load = Load::new(design);
    let step = step_limit(design, drive);
    let span = drive.t[n - 1] - drive.t[0];
    let steps = span / step;
    if steps.is_nan() || steps > MAX_STEPS || !start.stretch.is_finite() {
        return Err(Error::Numerical(format!(
            "the measured drive's run of {} s takes about {} RK4 steps of {} s, more than the {MAX_STEPS:e} \
             allowed (a shorter window, or a softer model)",
            crate::numerics::format::format_significant(span, 3),
            crate::numerics::format::format_significant(steps, 3),
            crate::numerics::format::format_significant(step, 3),
        )));
    }
    match load.friction.law() {
        FrictionLaw::Lugre { sigma0, .. } => Ok(lugre(&load, drive, start, n, step, sigma0)),
        _ => sticking(&load, drive, start, n, step),
    }
}

/// The grid of equal steps no longer than `step` on interval `i`: its count.
fn steps_on(drive: &Drive, i: usize, step: f64) -> f64 {
    ((drive.t[i + 1] - drive.t[i]) / step).ceil().max(1.0)
}

/// One RK4 step of length `h` of a slip against `sign` from `(t, x, v)` on interval `i`.
fn slip_step(load: &Load, drive: &Drive, i: usize, sign: f64, (t, x, v): (f64, f64, f64), h: f64) -> (f64, f64) {
    let rate = |t: f64, x: f64, v: f64| {
        let (y, y_rate) = drive.at(i, t);
        (
            v,
            (load.applied(y, y_rate, x, v) - load.friction.sliding_against(sign, v)) / load.m,
        )
    };
    let (a1, b1) = rate(t, x, v);
    let (a2, b2) = rate(t + 0.5 * h, x + 0.5 * h * a1, v + 0.5 * h * b1);
    let (a3, b3) = rate(t + 0.5 * h, x + 0.5 * h * a2, v + 0.5 * h * b2);
    let (a4, b4) = rate(t + h, x + h * a3, v + h * b3);
    (
        x + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
        v + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
    )
}

/// The first break-away of a block stuck at `x` during `[from, to]` on
/// interval `i`: its time and direction.
fn breakaway(load: &Load, drive: &Drive, i: usize, x: f64, from: f64, to: f64) -> Result<Option<(f64, f64)>, Error> {
    let force = |t: f64| {
        let (y, y_rate) = drive.at(i, t);
        load.applied(y, y_rate, x, 0.0)
    };
    let fs = load.friction.static_force();
    let excess = |t: f64| -> Result<f64, Error> { Ok(force(t).abs() - fs) };
    if excess(from)? >= 0.0 {
        return Ok(Some((from, force(from).signum())));
    }
    let vertex = drive.force_vertex(i, load.k, load.c_drive, from, to);
    let ends = [vertex.unwrap_or(to), to];
    let mut lo = from;
    for hi in ends {
        if hi > lo && excess(hi)? >= 0.0 {
            let t = brent_root(excess, lo, hi)?;
            return Ok(Some((t, force(t).signum())));
        }
        lo = hi;
    }
    Ok(None)
}

/// How a model with true sticking moves.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Stuck,
    /// Sliding with friction against this sign.
    Slip(f64),
}

fn sticking(load: &Load, drive: &Drive, start: Start, n: usize, step: f64) -> Result<Vec<DrivenState>, Error> {
    let fs = load.friction.static_force();
    let (t0, y0) = (drive.t[0], drive.y[0]);
    let (mut x, mut v) = (y0 - start.stretch, 0.0);
    let mut out = Vec::with_capacity(n);
    out.push(DrivenState { t: t0, x, v, y: y0 });
    let mut mode = Mode::Stuck;
    // Every pass of the loop below advances time; the count bounds a run of
    // vanishing slips all the same.
    let mut budget = 4.0 * MAX_STEPS;
    for i in 0..n - 1 {
        let (ta, tb) = (drive.t[i], drive.t[i + 1]);
        let count = steps_on(drive, i, step);
        let grid = |j: f64| if j >= count { tb } else { ta + (tb - ta) * j / count };
        let mut t = ta;
        while t < tb {
            budget -= 1.0;
            if budget < 0.0 {
                return Err(Error::Numerical(
                    "the measured drive's run switched between stick and slip more often than its steps allow".into(),
                ));
            }
            match mode {
                Mode::Stuck => match breakaway(load, drive, i, x, t, tb)? {
                    Some((at, sign)) => {
                        t = at;
                        mode = Mode::Slip(sign);
                    }
                    None => t = tb,
                },
                Mode::Slip(sign) => {
                    // The next grid time after t (a slip that starts between two).
                    let mut j = ((t - ta) / (tb - ta) * count).floor() + 1.0;
                    while grid(j) <= t {
                        j += 1.0;
                    }
                    let next = grid(j);
                    let h = next - t;
                    let (x1, v1) = slip_step(load, drive, i, sign, (t, x, v), h);
                    if sign * v1 > 0.0 {
                        (t, x, v) = (next, x1, v1);
                        continue;
                    }
                    if v == 0.0 {
                        // A break-away that does not get going within a step: at rest through it.
                        t = next;
                        mode = Mode::Stuck;
                        continue;
                    }
                    let tau = if sign * v1 == 0.0 {
                        h
                    } else {
                        brent_root::<Error>(
                            |tau| Ok(sign * slip_step(load, drive, i, sign, (t, x, v), tau).1),
                            0.0,
                            h,
                        )?
                    };
                    x = slip_step(load, drive, i, sign, (t, x, v), tau).0;
                    t += tau;
                    v = 0.0;
                    let (y, y_rate) = drive.at(i, t.min(tb));
                    let force = load.applied(y, y_rate, x, 0.0);
                    mode = if force.abs() < fs {
                        Mode::Stuck
                    } else {
                        Mode::Slip(force.signum())
                    };
                }
            }
        }
        out.push(DrivenState {
            t: tb,
            x,
            v,
            y: drive.y[i + 1],
        });
    }
    Ok(out)
}

fn lugre(load: &Load, drive: &Drive, start: Start, n: usize, step: f64, sigma0: f64) -> Vec<DrivenState> {
    let (t0, y0) = (drive.t[0], drive.y[0]);
    let mut x = y0 - start.stretch;
    let mut v = 0.0;
    let mut z = start.bristle.unwrap_or_else(|| {
        let (_, y_rate) = drive.at(0, t0);
        load.applied(y0, y_rate, x, 0.0) / sigma0
    });
    let mut out = Vec::with_capacity(n);
    out.push(DrivenState { t: t0, x, v, y: y0 });
    for i in 0..n - 1 {
        let (ta, tb) = (drive.t[i], drive.t[i + 1]);
        let count = steps_on(drive, i, step);
        let h = (tb - ta) / count;
        let rate = |t: f64, s: [f64; 3]| {
            let (y, y_rate) = drive.at(i, t);
            let (z_rate, force) = load.friction.lugre_rate_and_force(s[1], s[2]).unwrap_or_default();
            [s[1], (load.applied(y, y_rate, s[0], s[1]) - force) / load.m, z_rate]
        };
        let add = |s: [f64; 3], d: [f64; 3], h: f64| [s[0] + h * d[0], s[1] + h * d[1], s[2] + h * d[2]];
        for j in 0..count as usize {
            let t = ta + (tb - ta) * j as f64 / count;
            let s = [x, v, z];
            let k1 = rate(t, s);
            let k2 = rate(t + 0.5 * h, add(s, k1, 0.5 * h));
            let k3 = rate(t + 0.5 * h, add(s, k2, 0.5 * h));
            let k4 = rate(t + h, add(s, k3, h));
            let d = |c: usize| (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]) / 6.0;
            (x, v, z) = (x + h * d(0), v + h * d(1), z + h * d(2));
        }
        out.push(DrivenState {
            t: tb,
            x,
            v,
            y: drive.y[i + 1],
        });
    }
    out
}
