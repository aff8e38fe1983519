//! The numerical engine for friction laws without a closed form:
//! Stribeck (and stiction, as a check on the exact engine) with true
//! sticking, and the stiff LuGre bristle model. Integration by `diffsol`
//! with error control and dense output; events are roots located on the
//! dense output, never found by stepping and looking back.
//!
//! **Models with true sticking** switch between modes as Modelica's
//! Forward/Stuck/Backward state machine does. While stuck nothing needs
//! integrating: the applied force `F_e = k (u t − x) + c_d u` (`c_d = c` for the
//! "drive" damper) rises linearly, so the break-away instant, where `F_e`
//! reaches `F_s`, is exact. A slip is integrated in `(x, v)` (explicit
//! Runge–Kutta, `tsit45`) with
//! `m v̇ = k (u t − x) + c_d (u − v) − c_g v − sgn(v) F(|v|)` (`c_g = c` for
//! the "ground" damper), `F` the sliding friction of the law, and roots on
//! `v` (a stick, if `|F_e| < F_s` there) and on `v̇` (velocity extrema).
//!
//! **LuGre** is one smooth, stiff system in `(x, v, z)`,
//! `m v̇ = k (u t − x) + c_d (u − v) − c_g v − F`, `F = σ0 z + σ1 ż + σ2 v`,
//! `ż = v − σ0 |v| z / g(v)` (see [`lugre_g`](crate::model::friction::lugre_g)), integrated by BDF with a
//! directional-difference Jacobian; the block counts as stuck while `v` is
//! below `stuck_velocity`, so break-away and stick are the roots of
//! `v − stuck_velocity`.
//!
//! **Event location.** After every solver step the event functions are
//! evaluated at both ends; a sign change is located by Brent's method on
//! the step's dense output (`locate`), to the precision of the interpolant,
//! and the mode switches there. The solver's own root finding is not used:
//! it panicked at extreme parameters.
//!
//! The velocity margin carries the forward-slip dynamics on past `v = 0`, as
//! the closed form does: a slip from a break-away at `F_s`, integrated with
//! forward friction until the velocity minimum after its first peak
//! (definition in [`crate::engine::metrics`]); the viscous friction term stays
//! a damper there, and the integration starts again where the block enters the
//! friction curve's peak at `v = 0` (a few Stribeck velocities wide), which
//! the solver's steps would otherwise cross by a tolerance-dependent amount.
//!
//! **Limits.** Results carry the integration error of the tolerances
//! ([`Tolerances`], default `1e-8`), so they agree with the exact engine to
//! about that, not to machine precision. [`check_resolution`] refuses what
//! the solvers cannot resolve: a freezing-time scale beyond
//! [`MAX_PERIODS_PER_FREEZE`] natural periods, a damping ratio above
//! [`MAX_EXPLICIT_DAMPING_RATIO`] for the explicit slip, LuGre bristles
//! stiffer than `1e9 k` or a stuck threshold above `u/10`. A run stops with
//! [`Error::Cancelled`] within [`cancel::CHECK_EVERY`] steps of its caller's
//! token being cancelled ([`crate::numerics::cancel`]). A run takes at
//! most [`MAX_RUN_STEPS`] solver steps (refused early, naming
//! `simulation.duration`, when its pace says it would take more) and keeps a
//! bounded number of events; a linearly stable slide that has settled onto
//! `v = u` within the tolerances is continued as exact steady sliding instead
//! of being integrated. A metric the run ended too early to see is `None`.

use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod};

use crate::engine::exact::Motion;
use crate::engine::metrics::{Metrics, Missing, Undetermined};
use crate::engine::trajectory::{Mode, State};
use crate::error::{Error, InputError};
use crate::model::design::{DamperPlacement, Design};
use crate::model::friction::{Friction, FrictionLaw};
use crate::numerics::cancel;
use crate::numerics::format::format_significant;

type M = NalgebraMat<f64>;

/// Tolerances of the numerical engine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance, default 1e-8.
    pub rtol: f64,
    /// Absolute tolerance scale: each state's absolute tolerance is `atol`
    /// times its natural scale (`F_s/k` for x, `u` for v, `F_s/σ0` for z); default 1e-8.
    pub atol: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances { rtol: 1e-8, atol: 1e-8 }
    }
}

/// What happened when, in a numerical run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventKind {
    /// The block starts to slide (`|F_e|` reaches `F_s`; LuGre: `v` rises
    /// through `stuck_velocity`).
    BreakAway,
    /// The block comes to rest (`v` reaches 0 with `|F_e| < F_s`; LuGre: `v`
    /// falls through `stuck_velocity`).
    Stick,
    /// A velocity maximum.
    Peak,
    /// A velocity minimum.
    Trough,
    /// A motor-speed maximum (drive trains; `v` is the motor speed).
    MotorPeak,
    /// A motor-speed minimum (drive trains; `v` is the motor speed).
    MotorTrough,
}

/// One located event of a numerical run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Time of the event (s), a root located on the dense output.
    pub t: f64,
    /// What happened.
    pub kind: EventKind,
    /// Velocity at the event (m/s).
    pub v: f64,
}

/// A numerical run: its events, samples on request, and the largest velocity seen.
///
/// Only the events the metrics need are kept (the opening up to the first
/// slip's peak, and the latest ones); those in between are counted and
/// dropped, so a long run holds a bounded number of them.
#[derive(Debug, Clone, Default)]
pub struct Run {
    /// The kept events, in time order.
    pub events: Vec<Event>,
    /// The states on the requested time grid, with every event instant; empty
    /// when no step was asked for.
    pub samples: Vec<State>,
    /// The largest velocity seen in the run (m/s).
    pub max_velocity: f64,
    /// Velocity at the end of the run (m/s).
    pub end_velocity: f64,
    /// When the slip had settled to steady sliding (s): from there on the
    /// run is the exact steady slide and was not integrated.
    pub settled_at: Option<f64>,
    /// Solver steps taken, bounded by [`MAX_RUN_STEPS`].
    pub steps: u64,
    dropped: DroppedEvents,
}

/// What [`Run::drop_old_events`] removed, as far as `stick_count` needs it.
#[derive(Debug, Clone, Copy, Default)]
struct DroppedEvents {
    /// Time of the last dropped event (s).
    until: f64,
    /// Whether a break-away was seen before the kept tail.
    break_seen: bool,
    /// Dropped slip peaks with a dropped stick after them.
    closed: u64,
    /// Dropped slip peaks without a stick after them among the dropped events.
    open: u64,
    /// Event count at which to look for events to drop again.
    next_check: usize,
}

/// Events kept at the end of a run at least; older ones past the opening
/// and the last three slips are dropped.
const KEPT_EVENTS: usize = 1024;

/// Solver steps of one numerical run at most: about ten seconds of work. It
/// bounds a run whose duration is huge compared with its cycles.
pub const MAX_RUN_STEPS: u64 = 20_000_000;

impl Run {
    /// Drop the events between the opening (up to the first slip peak above
    /// `u`) and the latest [`KEPT_EVENTS`], counting the slips among them.
    pub(crate) fn drop_old_events(&mut self, u: f64) {
        // Checked again only when the list has doubled: amortised O(1) per event.
        if self.events.len() < (4 * KEPT_EVENTS).max(self.dropped.next_check) {
            return;
        }
        self.dropped.next_check = 2 * self.events.len();
        let is_slip_peak = |e: &Event| e.kind == EventKind::Peak && e.v > u;
        // Before the first slip peak nothing else is needed (LuGre bristles
        // ring through thousands of extrema while stuck); after it, the
        // opening up to that peak is kept for the freezing time.
        let head = self.events.iter().position(is_slip_peak).map_or(0, |i| i + 1);
        // The tail holds the last three slips whole (from the break-away
        // before their peak), which the steady cycle needs.
        let peaks: Vec<usize> = (head..self.events.len())
            .filter(|&i| is_slip_peak(&self.events[i]))
            .collect();
        let slips_start = match peaks.len().checked_sub(3).map(|k| peaks[k]) {
            Some(third_last) => (head..third_last)
                .rev()
                .find(|&i| self.events[i].kind == EventKind::BreakAway)
                .unwrap_or(head),
            None => head,
        };
        let tail = slips_start.min(self.events.len() - KEPT_EVENTS);
        if head >= tail {
            return;
        }
        let d = &mut self.dropped;
        d.break_seen |= self.events[..head].iter().any(|e| e.kind == EventKind::BreakAway);
        for e in &self.events[head..tail] {
            match e.kind {
                EventKind::BreakAway => d.break_seen = true,
                EventKind::Stick => {
                    d.closed += d.open;
                    d.open = 0;
                }
                _ if is_slip_peak(e) && d.break_seen => d.open += 1,
                _ => {}
            }
            d.until = e.t;
        }
        self.events.drain(head..tail);
        self.dropped.next_check = 2 * self.events.len();
    }

    /// One more solver step at time `t` of a run until `duration`; an error
    /// naming the duration once the budget is spent, or as soon as the pace so
    /// far (checked at every power of two from 2²⁰ steps) says it will be.
    pub(crate) fn count_step(&mut self, t: f64, duration: f64) -> Result<(), Error> {
        self.steps += 1;
        if self.steps % cancel::CHECK_EVERY == 0 {
            cancel::check()?;
        }
        let checkpoint = self.steps >= 1 << 20 && self.steps.is_power_of_two();
        let projected = self.steps as f64 * duration / t.max(f64::MIN_POSITIVE);
        if self.steps > MAX_RUN_STEPS || (checkpoint && projected > MAX_RUN_STEPS as f64) {
            return Err(InputError::new(
                "simulation.duration",
                format_significant(duration, 6),
                format!(
                    "at most about {} s for this design: the numerical engine's budget is {MAX_RUN_STEPS} \
                     solver steps per run, and {} steps simulated {} s",
                    format_significant(t * MAX_RUN_STEPS as f64 / self.steps as f64, 2),
                    self.steps,
                    format_significant(t, 3)
                ),
            )
            .into());
        }
        Ok(())
    }
}

/// The constants of the equation of motion.
#[derive(Debug, Clone, Copy)]
struct Plant {
    m: f64,
    k: f64,
    u: f64,
    /// Damping between driver and block, and to ground (N·s/m).
    c_drive: f64,
    c_ground: f64,
    friction: Friction,
}

impl Plant {
    fn new(design: &Design) -> Plant {
        let (c_drive, c_ground) = match design.damper() {
            DamperPlacement::Drive => (design.damping(), 0.0),
            DamperPlacement::Ground => (0.0, design.damping()),
        };
        Plant {
            m: design.mass(),
            k: design.stiffness(),
            u: design.drive_velocity(),
            c_drive,
            c_ground,
            friction: design.friction(),
        }
    }
    /// Spring and damper force on the block (N), without friction.
    fn applied(&self, t: f64, x: f64, v: f64) -> f64 {
        self.k * (self.u * t - x) + self.c_drive * (self.u - v) - self.c_ground * v
    }
    /// The block's acceleration while it slides with friction against `sign`.
    /// The mode fixes the direction of friction for the whole phase (Modelica's
    /// Forward/Backward): with sgn(v) the right-hand side would jump at v = 0 and
    /// the error control would never step across the root that ends the phase.
    /// The viscous term `σ v` stays a damper past `v = 0` (the velocity margin
    /// carries a slip on there): as `sign · σ |v|` it would drive a reversed block
    /// away at the rate σ/m, and the solver failed for σ ≳ 1e4 m/s.
    fn slip_acceleration(self, sign: f64) -> impl Fn(f64, f64, f64) -> f64 + Copy {
        move |t, x, v| (self.applied(t, x, v) - self.friction.sliding_against(sign, v)) / self.m
    }

    /// The time at which the block at rest at `x` feels `F_e = force`.
    fn time_of_force_at_rest(&self, x: f64, force: f64) -> f64 {
        (force - self.c_drive * self.u) / (self.k * self.u) + x / self.u
    }

    /// Whether steady sliding at `v = u` is linearly stable: the damping
    /// outweighs a falling friction curve, `c + dF/dv(u) > 0`.
    fn sliding_is_stable(&self) -> bool {
        self.c_drive + self.c_ground + self.friction.sliding_slope(self.u) > 0.0
    }

    /// The state of steady sliding at time `t`: `v = u`, the spring holding
    /// friction and the ground damper, `k s = F(u) + c_g u`.
    fn steady_sliding_at(&self, t: f64) -> State {
        let friction_force = self.friction.sliding_magnitude(self.u);
        State {
            t,
            x: self.u * t - (friction_force + self.c_ground * self.u) / self.k,
            v: self.u,
            friction_force,
            mode: Mode::Slip,
            motor: None,
        }
    }
}

/// How a slip of a model with true sticking ended.
#[derive(Debug, Clone, Copy, PartialEq)]
enum SlipEnd {
    /// At rest at `(t, x)`.
    Stick(f64, f64),
    /// At the end of the run, still sliding.
    RunEnd,
    /// Settled to linearly stable steady sliding at time `t`: it slides for ever.
    Settled(f64),
}

impl Plant {
    /// The state a time `δ` after a break-away from rest at `(t0, x0)` in
    /// direction `sign`, by Taylor expansion (exact to O(δ⁴)). A slip is not
    /// started exactly at rest: with Stribeck friction `F(0⁺) = F_s` the
    /// acceleration is zero there, and both roots (v and v̇) would sit on the
    /// initial point; the motion starts through the jerk `k u / m`.
    fn after_breakaway(&self, t0: f64, x0: f64, sign: f64) -> (f64, f64, f64) {
        let delta = 1e-6 * 2.0 * std::f64::consts::PI * (self.m / self.k).sqrt();
        let a0 = (self.applied(t0, x0, 0.0) - sign * self.friction.sliding_magnitude(0.0)) / self.m;
        let j0 = (self.k * self.u - (self.c_drive + self.c_ground) * a0) / self.m;
        (
            t0 + delta,
            x0 + 0.5 * a0 * delta * delta + j0 * delta.powi(3) / 6.0,
            a0 * delta + 0.5 * j0 * delta * delta,
        )
    }
}

pub(crate) fn solver_error(e: impl std::fmt::Display) -> Error {
    Error::Numerical(format!("the ODE solver failed: {e}"))
}

/// The root of `g` on `[lo, hi]` where `g(lo)` and `g(hi)` differ in sign,
/// located on the dense output of the last step by Brent's method. Events
/// are found here rather than by the solver's own root finding, which can
/// panic at extreme parameters (an unwrap on an interpolation outside the
/// step, seen at a drive velocity of 920 m/s).
pub(crate) fn locate(g: impl Fn(f64) -> Result<f64, Error>, lo: f64, hi: f64) -> Result<Option<f64>, Error> {
    // The step's ends were judged on the solver's states; judge them again on
    // the dense output, which can differ by rounding where g is ~0 (steady
    // sliding over a long BDF step): no sign change there is no event.
    let (a, b) = (g(lo)?, g(hi)?);
    if a == 0.0 {
        return Ok(Some(lo));
    }
    if b == 0.0 {
        return Ok(Some(hi));
    }
    if (a > 0.0) == (b > 0.0) {
        return Ok(None);
    }
    crate::numerics::roots::brent_root(g, lo, hi).map(Some)
}

/// Steps of one solver call, effectively unlimited (the stop time bounds a run).
const MAX_STEPS: usize = 50_000_000;

/// The smallest step the solver may take for an oscillation with `m/k =
/// mass_over_stiffness` (s²): the solver's default, an absolute `f64::EPSILON`
/// seconds, would stop every design whose period is below about 1e-12 s.
fn min_timestep(mass_over_stiffness: f64) -> f64 {
    f64::EPSILON * mass_over_stiffness.sqrt().min(1.0)
}

/// Samples every `step` on `(from, to]`, advancing `next` (a grid index).
pub(crate) fn grid_times(next: &mut u64, step: f64, to: f64, inclusive: bool) -> Vec<f64> {
    let mut out = Vec::new();
    loop {
        let t = *next as f64 * step;
        if t > to || (!inclusive && t == to) {
            break;
        }
        out.push(t);
        *next += 1;
    }
    out
}

/// The dense output of the last step: `[x, v]` at a time within it.
type Dense<'a> = dyn Fn(f64) -> Result<[f64; 2], Error> + 'a;

/// Integrate a slip (friction against `sign`) from `start = (t, x, v)` with
/// error control (tsit45). After every step `on_step(dense, t_before, t_after)`
/// is called; it ends the slip by returning `Some(value)`. No stop time is set:
/// callers end at the first step past their horizon and use the dense output.
fn integrate_slip<T>(
    p: &Plant,
    sign: f64,
    start: (f64, f64, f64),
    tol: Tolerances,
    mut on_step: impl FnMut(&Dense, f64, f64) -> Result<Option<T>, Error>,
) -> Result<T, Error> {
    let acceleration = p.slip_acceleration(sign);
    let (t_start, x_start, v_start) = start;
    let mut problem = OdeBuilder::<M>::new()
        .t0(t_start)
        .rtol(tol.rtol)
        .atol([tol.atol * p.friction.static_force() / p.k, tol.atol * p.u])
        .rhs(move |y: &[f64], _p: &[f64], t: f64, dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = acceleration(t, y[0], y[1]);
        })
        .init(
            move |_p: &[f64], _t: f64, y: &mut [f64]| {
                y[0] = x_start;
                y[1] = v_start;
            },
            2,
        )
        .build()
        .map_err(solver_error)?;
    problem.ode_options.max_number_timesteps = MAX_STEPS;
    problem.ode_options.min_timestep = min_timestep(p.m / p.k);
    let mut solver = problem.tsit45().map_err(solver_error)?;
    let mut t_before = t_start;
    let mut steps = 0u64;
    loop {
        steps += 1;
        if steps % cancel::CHECK_EVERY == 0 {
            cancel::check()?;
        }
        solver.step().map_err(solver_error)?;
        let t_after = solver.state().t;
        let dense = |t: f64| -> Result<[f64; 2], Error> {
            let y = solver.interpolate(t).map_err(solver_error)?;
            Ok([y[0], y[1]])
        };
        if let Some(value) = on_step(&dense, t_before, t_after)? {
            return Ok(value);
        }
        t_before = t_after;
    }
}

/// Integrate a slip of a model with true sticking from `(t0, x0, v = 0)`
/// in direction `sign`, until it sticks, settles to steady sliding, or `until`.
#[allow(clippy::too_many_arguments)]
fn slip(
    plant: &Plant,
    t0: f64,
    x0: f64,
    sign: f64,
    until: f64,
    tol: Tolerances,
    run: &mut Run,
    sample: Option<(f64, &mut u64)>,
) -> Result<SlipEnd, Error> {
    let p = *plant;
    let acceleration = p.slip_acceleration(sign);
    let (t_start, x_start, v_start) = p.after_breakaway(t0, x0, sign);
    let at_rest = |t: f64| State {
        t,
        x: x0,
        v: 0.0,
        friction_force: sign * p.friction.sliding_magnitude(0.0),
        mode: Mode::Slip,
        motor: None,
    };
    let mut sample = sample;
    if t_start >= until {
        // The run ends within δ of the break-away.
        if let Some((step, next)) = sample {
            run.samples
                .extend(grid_times(next, step, until, true).into_iter().map(at_rest));
        }
        return Ok(SlipEnd::RunEnd);
    }
    // Once position and velocity are within the solver's own tolerances of
    // steady sliding, a linearly stable slide stays there: the rest of the
    // run is exact steady sliding and need not be integrated (a slow drive
    // would otherwise take millions of steps). The tolerances include the
    // rounding of the stretch `u t − x` at large times.
    let settles = sign > 0.0 && p.sliding_is_stable();
    let near_steady_sliding = |t: f64, x: f64, v: f64| {
        let rounding = 16.0 * f64::EPSILON * p.u * t.abs();
        let omega = (p.k / p.m).sqrt();
        let x_tolerance = tol.atol * p.friction.static_force() / p.k + tol.rtol * x.abs() + rounding;
        let v_tolerance = (tol.atol + tol.rtol) * p.u + omega * rounding;
        (x - p.steady_sliding_at(t).x).abs() <= x_tolerance && (v - p.u).abs() <= v_tolerance
    };
    // Event functions, signed so that forward motion is positive: the velocity
    // (a stick where it reaches 0) and the acceleration (velocity extrema).
    let mut previous = (sign * v_start, sign * acceleration(t_start, x_start, v_start));
    integrate_slip(&p, sign, (t_start, x_start, v_start), tol, |dense, t_before, t_now| {
        run.count_step(t_now, until)?;
        let [x_now, v_now] = dense(t_now)?;
        // The last step ends past the run: its state there is not the run's.
        let v_last = if t_now > until { dense(until)?[1] } else { v_now };
        run.max_velocity = run.max_velocity.max(v_last * sign);
        let now = (sign * v_now, sign * acceleration(t_now, x_now, v_now));
        let velocity = |t: f64| Ok(sign * dense(t)?[1]);
        let accel = |t: f64| {
            let [x, v] = dense(t)?;
            Ok(sign * acceleration(t, x, v))
        };
        let stick_at = if previous.0 > 0.0 && now.0 <= 0.0 {
            locate(velocity, t_before, t_now)?
        } else if previous.0 > 0.0 && previous.1 < 0.0 && now.1 > 0.0 {
            // A velocity that dips to 0 and back within one step has two roots
            // and no sign change at the step's ends; the trough between them
            // (at or below 0) shows the stick.
            match locate(accel, t_before, t_now)? {
                Some(trough) if velocity(trough)? <= 0.0 => locate(velocity, t_before, trough)?,
                _ => None,
            }
        } else {
            None
        };
        let extremum_end = stick_at.unwrap_or(t_now);
        let a_end = if stick_at.is_some() {
            accel(extremum_end)?
        } else {
            now.1
        };
        let extremum = if (previous.1 > 0.0) != (a_end > 0.0) && previous.1 != 0.0 {
            locate(accel, t_before, extremum_end)?
        } else {
            None
        };
        if let Some(t) = extremum.filter(|&t| t <= until) {
            let v = dense(t)?[1];
            let kind = if previous.1 > 0.0 {
                EventKind::Peak
            } else {
                EventKind::Trough
            };
            run.max_velocity = run.max_velocity.max(v * sign);
            run.events.push(Event { t, kind, v });
        }
        previous = now;
        let stick = stick_at.filter(|&t| t <= until);
        let finished = stick.is_none() && t_now >= until;
        let settled = stick.is_none() && !finished && settles && near_steady_sliding(t_now, x_now, v_now);
        let end = stick.unwrap_or(if finished { until } else { t_now });
        if let Some((step, next)) = sample.as_mut() {
            for t in grid_times(next, *step, end, stick.is_none()) {
                if t < t_start {
                    // Inside the first δ after break-away: the block is still at x0.
                    run.samples.push(at_rest(t));
                    continue;
                }
                let [x, v] = dense(t)?;
                let friction_force = sign * p.friction.sliding_magnitude(v.abs());
                run.samples.push(State {
                    t,
                    x,
                    v,
                    friction_force,
                    mode: Mode::Slip,
                    motor: None,
                });
            }
        }
        Ok(match stick {
            Some(t) => Some(SlipEnd::Stick(t, dense(t)?[0])),
            None if finished => {
                run.end_velocity = dense(until)?[1];
                Some(SlipEnd::RunEnd)
            }
            None if settled => Some(SlipEnd::Settled(t_now)),
            None => None,
        })
    })
}

/// A run of a model with true sticking (stiction or Stribeck).
fn run_sticking(design: &Design, duration: f64, tol: Tolerances, step: Option<f64>) -> Result<Run, Error> {
    let plant = Plant::new(design);
    let fs = plant.friction.static_force();
    let mut run = Run::default();
    let mut next_grid = 0u64;
    let (mut t, mut x) = (0.0f64, 0.0f64);
    let mut first = true;
    while t < duration {
        // Stuck at x: the applied force rises until F_s.
        let t_break = plant.time_of_force_at_rest(x, fs).max(t);
        let stuck_until = t_break.min(duration);
        if let Some(step) = step {
            let start = State {
                t,
                x,
                v: 0.0,
                friction_force: plant.applied(t, x, 0.0),
                mode: Mode::Stick,
                motor: None,
            };
            if first || t > 0.0 {
                run.samples.push(start);
            }
            for ts in grid_times(&mut next_grid, step, stuck_until, t_break >= duration) {
                if ts > t {
                    run.samples.push(State {
                        t: ts,
                        x,
                        v: 0.0,
                        friction_force: plant.applied(ts, x, 0.0),
                        mode: Mode::Stick,
                        motor: None,
                    });
                }
            }
        }
        first = false;
        if t_break >= duration {
            break;
        }
        run.events.push(Event {
            t: t_break,
            kind: EventKind::BreakAway,
            v: 0.0,
        });
        if step.is_some() {
            run.samples.push(State {
                t: t_break,
                x,
                v: 0.0,
                friction_force: plant.friction.sliding_magnitude(0.0),
                mode: Mode::Slip,
                motor: None,
            });
        }
        let sample = step.map(|s| (s, &mut next_grid));
        match slip(&plant, t_break, x, 1.0, duration, tol, &mut run, sample)? {
            SlipEnd::Stick(t_stick, x_stick) => {
                let force = plant.applied(t_stick, x_stick, 0.0);
                // The block rests until F_e rises to F_s (the exact engine's
                // stick, forward break-aways only): a stick even when F_e ≤ −F_s.
                if force < fs {
                    run.events.push(Event {
                        t: t_stick,
                        kind: EventKind::Stick,
                        v: 0.0,
                    });
                }
                // F_e ≥ F_s at v = 0 breaks away at once; the loop does it.
                t = t_stick;
                x = x_stick;
                run.end_velocity = 0.0;
                run.drop_old_events(plant.u);
            }
            SlipEnd::RunEnd => break,
            SlipEnd::Settled(t_settled) => {
                run.settled_at = Some(t_settled);
                run.end_velocity = plant.u;
                if let Some(step) = step {
                    let times = grid_times(&mut next_grid, step, duration, true);
                    run.samples
                        .extend(times.into_iter().map(|t| plant.steady_sliding_at(t)));
                }
                break;
            }
        }
    }
    Ok(run)
}

/// The LuGre system of a design: `(x, v, z)` rates at time `t`, and the
/// friction force of a state; `None` unless the design has LuGre friction.
/// (Public so that the benchmark's fixed-step baseline integrates the very same system.)
#[allow(clippy::type_complexity)]
pub fn lugre_system(
    design: &Design,
) -> Option<(impl Fn(f64, &[f64]) -> [f64; 3] + Copy, impl Fn(&[f64]) -> f64 + Copy)> {
    let p = Plant::new(design);
    let friction = p.friction;
    friction.lugre_rate_and_force(0.0, 0.0)?;
    let rate_and_force = move |v: f64, z: f64| friction.lugre_rate_and_force(v, z).unwrap_or_default();
    let friction_of = move |y: &[f64]| rate_and_force(y[1], y[2]).1;
    let derivatives = move |t: f64, y: &[f64]| -> [f64; 3] {
        let (x, v, z) = (y[0], y[1], y[2]);
        let (z_rate, force) = rate_and_force(v, z);
        [v, (p.applied(t, x, v) - force) / p.m, z_rate]
    };
    Some((derivatives, friction_of))
}

/// A LuGre run: one stiff system, stuck while `v` is below the threshold.
fn run_lugre(design: &Design, duration: f64, tol: Tolerances, step: Option<f64>) -> Result<Run, Error> {
    let p = Plant::new(design);
    let (
        FrictionLaw::Lugre {
            sigma0, stuck_velocity, ..
        },
        Some((derivatives, friction_of)),
    ) = (p.friction.law(), lugre_system(design))
    else {
        return Err(Error::Internal("run_lugre needs the LuGre law".into()));
    };
    let fs = p.friction.static_force();
    let scales = [fs / p.k, p.u, fs / sigma0];
    let mut problem = OdeBuilder::<M>::new()
        .rtol(tol.rtol)
        .atol(scales.map(|s| tol.atol * s))
        .rhs_implicit(
            move |y: &[f64], _p: &[f64], t: f64, dy: &mut [f64]| dy.copy_from_slice(&derivatives(t, y)),
            // J·w by a directional difference: three states, cheap and robust at v = 0.
            move |y: &[f64], _p: &[f64], t: f64, w: &[f64], out: &mut [f64]| {
                let norm = (0..3).map(|i| (w[i] / scales[i]).powi(2)).sum::<f64>().sqrt();
                if norm == 0.0 {
                    out.iter_mut().for_each(|o| *o = 0.0);
                    return;
                }
                let h = 1e-7 / norm;
                let shifted: Vec<f64> = (0..3).map(|i| y[i] + h * w[i]).collect();
                let (a, b) = (derivatives(t, y), derivatives(t, &shifted));
                for i in 0..3 {
                    out[i] = (b[i] - a[i]) / h;
                }
            },
        )
        .init(
            |_p: &[f64], _t: f64, y: &mut [f64]| y.iter_mut().for_each(|v| *v = 0.0),
            3,
        )
        .build()
        .map_err(solver_error)?;
    problem.ode_options.max_number_timesteps = MAX_STEPS;
    problem.ode_options.min_timestep = min_timestep(p.m / (p.k + sigma0));
    let mut solver = problem.bdf::<NalgebraLU<f64>>().map_err(solver_error)?;
    let mut run = Run::default();
    let mut next_grid = 0u64;
    let mut last_t = 0.0;
    // Event functions: the velocity above the stuck threshold, and the acceleration.
    let events_at = |t: f64, y: &[f64]| (y[1] - stuck_velocity, derivatives(t, y)[1]);
    let mut previous = (0.0, events_at(0.0, &[0.0, 0.0, 0.0]));
    loop {
        solver.step().map_err(solver_error)?;
        let t_now = solver.state().t;
        run.count_step(t_now, duration)?;
        let y_now = [solver.state().y[0], solver.state().y[1], solver.state().y[2]];
        let now = (t_now, events_at(t_now, &y_now));
        let state = |t: f64| -> Result<[f64; 3], Error> {
            let y = solver.interpolate(t).map_err(solver_error)?;
            Ok([y[0], y[1], y[2]])
        };
        // The last step ends past the run: its state there is not the run's.
        let v_last = if t_now > duration {
            state(duration)?[1]
        } else {
            y_now[1]
        };
        run.max_velocity = run.max_velocity.max(v_last);
        let mut found = Vec::new();
        let crossing = if (previous.1 .0 > 0.0) != (now.1 .0 > 0.0) {
            locate(|t| Ok(state(t)?[1] - stuck_velocity), previous.0, now.0)?
        } else {
            None
        };
        if let Some(t) = crossing {
            found.push(Event {
                t,
                kind: if now.1 .0 > 0.0 {
                    EventKind::BreakAway
                } else {
                    EventKind::Stick
                },
                v: stuck_velocity,
            });
        }
        let extremum = if (previous.1 .1 > 0.0) != (now.1 .1 > 0.0) && previous.1 .1 != 0.0 {
            locate(|t| Ok(derivatives(t, &state(t)?)[1]), previous.0, now.0)?
        } else {
            None
        };
        if let Some(t) = extremum.filter(|&t| t <= duration) {
            let v = state(t)?[1];
            run.max_velocity = run.max_velocity.max(v);
            found.push(Event {
                t,
                kind: if previous.1 .1 > 0.0 {
                    EventKind::Peak
                } else {
                    EventKind::Trough
                },
                v,
            });
        }
        found.sort_by(|a, b| a.t.total_cmp(&b.t));
        run.events.extend(found.into_iter().filter(|e| e.t <= duration));
        run.drop_old_events(p.u);
        previous = now;
        let finished = t_now >= duration;
        let end = if finished { duration } else { t_now };
        if let Some(step) = step {
            for t in grid_times(&mut next_grid, step, end, true) {
                if t < last_t {
                    continue;
                }
                let y = solver.interpolate(t).map_err(solver_error)?;
                let mode = if y[1].abs() < stuck_velocity {
                    Mode::Stick
                } else {
                    Mode::Slip
                };
                run.samples.push(State {
                    t,
                    x: y[0],
                    v: y[1],
                    friction_force: friction_of(&[y[0], y[1], y[2]]),
                    mode,
                    motor: None,
                });
            }
        }
        last_t = end;
        if finished {
            run.end_velocity = solver.interpolate(duration).map_err(solver_error)?[1];
            break;
        }
    }
    Ok(run)
}

/// The longest freezing-time scale `F_s/(k u)` the numerical engine takes, in
/// natural periods `2π √(m/k)`.
pub const MAX_PERIODS_PER_FREEZE: f64 = 1e10;

/// Refuse a design the numerical engine cannot resolve in time: a slip
/// lasts a few natural periods and happens at times of order `F_s/(k u)`;
/// beyond [`MAX_PERIODS_PER_FREEZE`] periods a solver step falls below the
/// rounding of the time itself and the run stalls (the exact engine has no
/// such limit).
pub fn check_resolution(design: &Design) -> Result<(), InputError> {
    let (m, k, u) = (design.mass(), design.stiffness(), design.drive_velocity());
    let fs = design.friction().static_force();
    // Divided in turn: `k u` can overflow where F_s/(k u) fits (check_time_scales bounds that).
    let periods = fs / k / u / (2.0 * std::f64::consts::PI * (m / k).sqrt());
    if periods > MAX_PERIODS_PER_FREEZE {
        return Err(resolution_error(m, k, u, fs, periods));
    }
    let zeta = design.damping_ratio();
    // Every model's velocity margin, and the slips of the models with true
    // sticking, are integrated explicitly: about 4πζ steps per natural period
    // when the damping is stiff (LuGre's run is implicit, its margin is not).
    if zeta > MAX_EXPLICIT_DAMPING_RATIO {
        return Err(InputError::new(
            "system.damping_ratio",
            format_significant(zeta, 12),
            format!(
                "at most {MAX_EXPLICIT_DAMPING_RATIO:e} for the numerical engine (its explicit solver needs about \
                 4πζ steps per natural period); the exact engine takes any ζ for the stiction model"
            ),
        ));
    }
    // The viscous friction damps a slip as a damper to ground does, so the
    // same bound holds for the two together: (c + σ)/(2 √(k m)) ≤ 1e4.
    let viscous = design.friction().viscous();
    let critical = crate::model::design::critical_damping(k, m);
    if (design.damping() + viscous) / critical > MAX_EXPLICIT_DAMPING_RATIO {
        let key = match design.friction().law() {
            FrictionLaw::Lugre { .. } => "friction.sigma2",
            _ => "friction.viscous",
        };
        return Err(InputError::new(
            key,
            crate::numerics::format::format_shortest(viscous),
            format!(
                "at most {} N·s/m for this design: viscous friction damps a slip as the damper does, and the \
                 numerical engine's explicit solver needs about 4πζ steps per natural period, so \
                 (system.damping + {key})/(2 √(k m)) must be at most {MAX_EXPLICIT_DAMPING_RATIO:e}",
                format_significant((MAX_EXPLICIT_DAMPING_RATIO * critical - design.damping()).max(0.0), 12)
            ),
        ));
    }
    if let FrictionLaw::Lugre {
        sigma0, stuck_velocity, ..
    } = design.friction().law()
    {
        // Stiffer bristles make the system too stiff for the BDF solver
        // (σ0/k = 5e11 fails outright); 1e9 k still runs within the step budget.
        if sigma0 > MAX_BRISTLE_RATIO * k {
            return Err(InputError::new(
                "friction.sigma0",
                crate::numerics::format::format_shortest(sigma0),
                format!(
                    "a finite number > 0 (N/m) of at most {:e} × system.stiffness = {} N/m",
                    MAX_BRISTLE_RATIO,
                    format_significant(MAX_BRISTLE_RATIO * k, 12)
                ),
            ));
        }
        // The block counts as stuck below the threshold: at or near the drive
        // velocity even steady sliding would count as stuck, and no duration helps.
        if stuck_velocity > MAX_STUCK_FRACTION * u {
            return Err(InputError::new(
                "friction.stuck_velocity",
                crate::numerics::format::format_shortest(stuck_velocity),
                format!(
                    "a finite number > 0 (m/s) well below the drive velocity: at most u/10 = {} m/s",
                    format_significant(MAX_STUCK_FRACTION * u, 12)
                ),
            ));
        }
    }
    Ok(())
}

/// The largest damping ratio the explicit (tsit45) slip integration takes.
pub const MAX_EXPLICIT_DAMPING_RATIO: f64 = 1e4;

/// The stiffest LuGre bristles allowed, as a multiple of the spring stiffness.
const MAX_BRISTLE_RATIO: f64 = 1e9;

/// The largest LuGre stuck threshold, as a fraction of the drive velocity.
const MAX_STUCK_FRACTION: f64 = 0.1;

fn resolution_error(m: f64, k: f64, u: f64, fs: f64, periods: f64) -> InputError {
    InputError::new(
        "system.mass, system.stiffness, system.drive_velocity, friction.static_force",
        format!(
            "{}, {}, {}, {}",
            format_significant(m, 12),
            format_significant(k, 12),
            format_significant(u, 12),
            format_significant(fs, 12)
        ),
        format!(
            "a design whose freezing-time scale F_s/(k u) is at most {MAX_PERIODS_PER_FREEZE:e} natural periods \
             2π √(m/k) for the numerical engine (here {}): it cannot resolve a slip that short at such times",
            format_significant(periods, 2)
        ),
    )
}

/// A numerical run of `design` until `duration`, sampled every `step` if given.
pub fn run(design: &Design, duration: f64, tol: Tolerances, step: Option<f64>) -> Result<Run, Error> {
    // Also before each run: a sweep's points may each take fewer steps than a check's interval.
    cancel::check()?;
    check_resolution(design)?;
    match design.friction().law() {
        FrictionLaw::Lugre { .. } => run_lugre(design, duration, tol, step),
        _ => run_sticking(design, duration, tol, step),
    }
}

/// The velocity margin `v_min/u` of a slip from a break-away at `F_s`,
/// carried on past `v = 0` with forward friction, until the velocity minimum
/// after its first peak (defined in [`crate::engine::metrics`]). For LuGre the forward friction is its
/// steady-state curve `g(v) + σ2 v` (bristles in equilibrium): the bristles
/// would otherwise hold a sticking block near `v = 0` and hide how far it is
/// from smooth sliding.
pub fn velocity_margin(design: &Design, tol: Tolerances) -> Result<f64, Error> {
    // What the engine cannot resolve in a run it cannot in a margin either:
    // refused at once by name, not after minutes of solver steps.
    cancel::check()?;
    check_resolution(design)?;
    let p = Plant::new(design);
    let u = p.u;
    // Forward friction for every v: the slip continued as if it could not stick.
    let acceleration = p.slip_acceleration(1.0);
    let x_rest = -(p.friction.static_force() - p.c_drive * p.u) / p.k;
    let start = p.after_breakaway(0.0, x_rest, 1.0);
    let horizon = 200.0 * 2.0 * std::f64::consts::PI * (p.m / p.k).sqrt();
    // The acceleration's second sign change is the velocity minimum after the first peak.
    let mut extrema = 0;
    let mut previous = acceleration(start.0, start.1, start.2);
    /// How one integration ended: with the margin, or at the edge of the peak (t, x, v) to go on from.
    enum End {
        Margin(f64),
        Reversed(f64, f64, f64),
    }
    let mut start = start;
    let mut reversed = false;
    // The friction curve's peak at v = 0 spans a few Stribeck velocities.
    let peak_width = match p.friction.law() {
        FrictionLaw::Stiction => 0.0,
        FrictionLaw::Stribeck { velocity, .. } => 4.0 * velocity,
        FrictionLaw::Lugre { stribeck_velocity, .. } => 4.0 * stribeck_velocity,
    };
    loop {
        let end = integrate_slip(&p, 1.0, start, tol, |dense, t_before, t_now| {
            let v = dense(t_now)?[1];
            // The block reverses through the friction curve's peak at v = 0, a
            // few Stribeck velocities wide: the integration starts again at its
            // edge, so that its first small steps resolve the peak instead of
            // stepping over part of it by an amount that depends on the tolerances.
            let reversal = match reversed || dense(t_before)?[1] <= peak_width || v > peak_width {
                true => None,
                false => locate(|t| Ok(dense(t)?[1] - peak_width), t_before, t_now)?,
            };
            let until = reversal.unwrap_or(t_now);
            let [x_end, v_end] = dense(until)?;
            let now = acceleration(until, x_end, v_end);
            let accel = |t: f64| {
                let [x, v] = dense(t)?;
                Ok(acceleration(t, x, v))
            };
            if (previous > 0.0) != (now > 0.0) && previous != 0.0 {
                if let Some(t) = locate(accel, t_before, until)? {
                    extrema += 1;
                    if extrema == 2 {
                        return Ok(Some(End::Margin(dense(t)?[1] / u)));
                    }
                }
            }
            previous = now;
            if let Some(t) = reversal {
                return Ok(Some(End::Reversed(t, x_end, v_end)));
            }
            Ok((t_now >= horizon).then_some(End::Margin(1.0)))
        })?;
        match end {
            End::Margin(margin) => return Ok(margin),
            End::Reversed(t, x, v) => {
                reversed = true;
                start = (t, x, v);
            }
        }
    }
}

/// The simulated time a numerical run needs by default: that of the
/// stiction model with the same forces (the same for stiction itself), with
/// room for slower cycles for the other laws.
pub fn default_duration(design: &Design) -> f64 {
    let stiction = Motion::of_stiction_forces(design).default_duration();
    match design.friction().law() {
        FrictionLaw::Stiction => stiction,
        _ => 1.5 * stiction,
    }
}

/// How close to the drive velocity, as a fraction of it, an overdamped run
/// must end for its slide to count as settling there.
const NEAR_DRIVE: f64 = 0.01;

/// Metrics of a numerical run (defined in `crate::engine::metrics`), the steady cycle being the last
/// complete one in the run.
///
/// Every slip of a stick-slip cycle overtakes the driver, so each slip is
/// anchored at its velocity peak above `u`: its break-away is the last
/// upward crossing of the stuck threshold before the peak, its stick the
/// first downward crossing after it. Crossings between (bristle ringing
/// around a LuGre threshold) belong to the stick phase.
///
/// Whether the motion is stick-slip follows the velocity `margin` (`≤ 0` ⇔
/// stick-slip), which does not depend on the duration; a metric the run
/// ended too early to observe is `None`, with the reason in
/// [`Metrics::undetermined`]. The velocity amplitude is half the swing
/// between the last two velocity extrema after the last break-away (half the
/// slip's peak in stick-slip, where the block rests at `v = 0`); the motion
/// counts as settling when that swing shrinks from one half cycle to the
/// next, or is below `10⁻⁶ u`.
pub fn metrics_of(run: &Run, duration: f64, drive_velocity: f64, margin: f64) -> Result<Metrics, Error> {
    let u = drive_velocity;
    let times = |kind: EventKind| -> Vec<f64> { run.events.iter().filter(|e| e.kind == kind).map(|e| e.t).collect() };
    let (breaks, sticks) = (times(EventKind::BreakAway), times(EventKind::Stick));
    let slip_peaks: Vec<f64> = run
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Peak && e.v > u)
        .map(|e| e.t)
        .collect();
    // Too short a run to see the block move at all is the duration's fault.
    let never = || {
        Error::from(InputError::new(
            "simulation.duration",
            format_significant(duration, 7),
            "longer than the time to the first break-away (the block was still stuck at the end of the run)",
        ))
    };
    // (break-away, stick) of each slip; the stick is None past the end of the run.
    let mut slips: Vec<(f64, Option<f64>)> = slip_peaks
        .iter()
        .filter_map(|&p| {
            let b = breaks.iter().copied().rfind(|&b| b < p)?;
            Some((b, sticks.iter().copied().find(|&s| s > p)))
        })
        .collect();
    // A slip whose velocity rises above u more than once (a soft speed loop's
    // swing on the slip's) is one slip, not a cycle of no length.
    slips.dedup();
    let freezing_time = match slips.first() {
        Some(&(b, _)) => b,
        None => *breaks.first().ok_or_else(never)?,
    };
    let dropped = run.dropped;
    // A window across the dropped events would pair a stick and a break-away of different cycles.
    let cycle = slips.windows(2).rev().find_map(|w| {
        let (stick, (next_break, next_stick)) = (w[0].1?, w[1]);
        let across = stick <= dropped.until && next_break > dropped.until && dropped.until > 0.0;
        (!across).then_some((next_break - stick, next_break, next_stick?))
    });
    // A margin below 1 comes from a free oscillation with a peak: a run
    // without one ended before it, and its largest velocity is not the peak.
    let peak_seen = run.events.iter().any(|e| e.kind == EventKind::Peak);
    let peak = (peak_seen || margin >= 1.0).then(|| {
        run.events
            .iter()
            .filter(|e| e.kind == EventKind::Peak)
            .map(|e| e.v)
            .fold(run.max_velocity, f64::max)
    });
    let open_closed = sticks.last().is_some_and(|&s| s > dropped.until);
    let stick_count = slips.iter().filter(|s| s.1.is_some()).count() as u64
        + dropped.closed
        + if open_closed { dropped.open } else { 0 };
    let stick_slip = margin <= 0.0;
    let undetermined = |missing| Some(Undetermined { duration, missing });
    let mut metrics = Metrics {
        freezing_time,
        sticking_time: Some(0.0),
        slip_time: None,
        period: None,
        frequency: None,
        peak_velocity: peak,
        stick_count,
        velocity_margin: margin,
        stick_slip,
        sliding_stability_margin: None,
        velocity_amplitude: None,
        steady_sliding: None,
        drive: None,
        undetermined: None,
    };
    if stick_slip {
        metrics.steady_sliding = Some(false);
        match cycle {
            Some((sticking, start, end)) => {
                let slip = end - start;
                metrics.sticking_time = Some(sticking);
                metrics.slip_time = Some(slip);
                metrics.period = Some(sticking + slip);
                metrics.frequency = Some(1.0 / (sticking + slip));
                let swing = run
                    .events
                    .iter()
                    .filter(|e| e.kind == EventKind::Peak && e.t > start && e.t < end)
                    .map(|e| e.v)
                    .fold(0.0, f64::max);
                metrics.velocity_amplitude = Some(0.5 * swing);
            }
            None => {
                metrics.sticking_time = None;
                metrics.steady_sliding = None;
                metrics.undetermined = undetermined(Missing::SteadyCycle);
            }
        }
        return Ok(metrics);
    }
    // Without stick-slip the block slides for ever after its last break-away.
    if run.settled_at.is_some() {
        metrics.velocity_amplitude = Some(0.0);
        metrics.steady_sliding = Some(true);
        return Ok(metrics);
    }
    let last_break = breaks.last().copied().unwrap_or(freezing_time);
    let extrema: Vec<f64> = run
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::Peak | EventKind::Trough) && e.t > last_break)
        .map(|e| e.v)
        .collect();
    let tiny = 1e-6 * u;
    match extrema.as_slice() {
        [.., a, b, c] => {
            let (earlier, last) = ((b - a).abs(), (c - b).abs());
            metrics.velocity_amplitude = Some(0.5 * last);
            metrics.steady_sliding = Some(0.5 * last <= tiny || last < earlier * (1.0 - 1e-6));
        }
        [.., b, c] => {
            metrics.velocity_amplitude = Some(0.5 * (c - b).abs());
            if 0.5 * (c - b).abs() <= tiny {
                metrics.steady_sliding = Some(true);
            } else {
                metrics.undetermined = undetermined(Missing::VelocitySwing);
            }
        }
        // No swing: overdamped (the margin's oscillation has no minimum
        // either, so it is exactly 1) and the run came close to v = u, or it
        // ended too early to tell (a slow creep towards u that is still far
        // from it says neither how far it swings nor where it settles).
        _ if margin == 1.0 && duration - last_break > 0.0 && (run.end_velocity - u).abs() <= NEAR_DRIVE * u => {
            let distance = (run.end_velocity - u).abs();
            metrics.velocity_amplitude = Some(distance);
            metrics.steady_sliding = Some(true);
        }
        _ => metrics.undetermined = undetermined(Missing::VelocitySwing),
    }
    Ok(metrics)
}
