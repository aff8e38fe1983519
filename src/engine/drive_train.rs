//! The numerical engine for a drive train: a motor under PI speed control
//! drives the load through the spring and damper (the model in
//! [`crate::model::drive`]), with every friction law.
//!
//! **State** `y = (θ_m, ω_m, ξ, x, v, z)`: motor angle and speed, the speed
//! loop's integrator, the load's position and velocity, and the LuGre
//! bristle (unused by the other laws).
//!
//! **Modes.** The load is stuck (`v = 0`, `x` fixed: stiction and Stribeck
//! while `|T_s| ≤ F_s`), slips in one direction (friction against it for the
//! whole phase, as in [`crate::engine::numerical`]), or, for LuGre, moves as
//! one smooth system with its bristles. The motor's torque is free or held at
//! its limit (`τ = ±τ_max`, the integrator frozen). Every mode is a smooth
//! system, integrated with error control (tsit45 for the laws with true
//! sticking, BDF for LuGre's stiff bristles); its switches are events.
//!
//! **Events**, located on the dense output of the step in which their
//! function changes sign (Brent's method), never by stepping and looking
//! back: break-away (`T_s` reaches `±F_s` while stuck), stick (`v` reaches 0
//! while slipping, also when it dips to 0 and back within one step), the
//! torque reaching or leaving its limit, and for the metrics the extrema of
//! the load's and the motor's speed and of the motor torque. At a switch the
//! solver starts again from the event's state in the new mode.
//!
//! **Velocity margin** of a drive train ([`velocity_margin`]): the motion from
//! rest until its first break-away, then continued with forward friction as
//! if the load could not stick again (LuGre on its steady-state curve), for
//! the design's default duration or until its oscillation has settled: a
//! swing between consecutive velocity extrema below [`SETTLED_SWING`] of the
//! deepest dip so far (a decaying oscillation), or troughs whose differences
//! shrink geometrically with a tail below [`LIMIT_CYCLE_TAIL`] of it (a slide
//! that is not stable settling into a limit cycle): `M = v_min / u`, `v_min` the least load velocity
//! after its first velocity peak. `M > 0` exactly when the load
//! never stops again after its first break-away within that time, the same
//! definition as the ideal drive's, whose free oscillation has its least
//! velocity at the first trough. A drive train whose start-up transient
//! sticks once and then slides counts as stick-slip: the margin is
//! conservative there.
//!
//! **Limits.** As [`crate::engine::numerical`]: tolerances [`Tolerances`], the
//! step budget [`numerical::MAX_RUN_STEPS`], cancellation, and
//! [`check_motor_resolution`] for a speed loop far faster than the load's
//! oscillation (an explicit solver steps at the loop's rate).

use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod};

use crate::engine::metrics::{DriveMetrics, Metrics};
use crate::engine::numerical::{self, locate, solver_error, Event, EventKind, Run, Tolerances};
use crate::engine::trajectory::{Mode, MotorState, State};
use crate::error::{Error, InputError};
use crate::model::design::{DamperPlacement, Design};
use crate::model::drive::Motor;
use crate::model::friction::{lugre_g, Friction, FrictionLaw};
use crate::numerics::cancel;
use crate::numerics::format::format_significant;

type M = NalgebraMat<f64>;

/// The number of states: `θ_m, ω_m, ξ, x, v, z`.
const STATES: usize = 6;

/// The constants of a drive train's equations of motion.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Train {
    pub(crate) m: f64,
    pub(crate) k: f64,
    pub(crate) u: f64,
    pub(crate) c_drive: f64,
    pub(crate) c_ground: f64,
    pub(crate) friction: Friction,
    pub(crate) motor: Motor,
}

/// What the load does in a phase.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Load {
    /// At rest: `v = 0`, `x` fixed.
    Stuck,
    /// Sliding with friction against `sign` (±1) for the whole phase.
    Slip(f64),
    /// Sliding forward for ever (the margin's continuation): forward friction at every `v`.
    Forward,
    /// LuGre: one smooth system with the bristle state.
    Bristles,
}

/// Whether the motor's torque is free or held at its limit.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Torque {
    /// The PI demand, within the limit.
    Free,
    /// Held at `sign · τ_max`, the integrator frozen.
    Limited(f64),
}

impl Train {
    /// The drive train of a design with a motor; `None` for the ideal drive.
    pub(crate) fn of(design: &Design) -> Option<Train> {
        let motor = design.drive().motor()?;
        let (c_drive, c_ground) = match design.damper() {
            DamperPlacement::Drive => (design.damping(), 0.0),
            DamperPlacement::Ground => (0.0, design.damping()),
        };
        Some(Train {
            m: design.mass(),
            k: design.stiffness(),
            u: design.drive_velocity(),
            c_drive,
            c_ground,
            friction: design.friction(),
            motor,
        })
    }

    /// The spring and damper's force `T_s` on the load (N).
    fn shaft(&self, y: &[f64]) -> f64 {
        self.k * (y[0] - y[3]) + self.c_drive * (y[1] - y[4])
    }

    /// The controller's demand before its limit.
    fn demand(&self, y: &[f64]) -> f64 {
        self.motor.demand(self.u - y[1], y[2])
    }

    /// The motor torque in mode `torque`.
    fn torque(&self, torque: Torque, y: &[f64]) -> f64 {
        match (torque, self.motor.torque_limit) {
            (Torque::Limited(sign), Some(limit)) => sign * limit,
            _ => self.demand(y),
        }
    }

    /// LuGre's bristle rate `ż` and friction force at state `y`.
    fn bristles(&self, y: &[f64]) -> (f64, f64) {
        let FrictionLaw::Lugre {
            sigma0,
            sigma1,
            sigma2,
            stribeck_velocity,
            ..
        } = self.friction.law()
        else {
            return (0.0, 0.0);
        };
        let g = lugre_g(
            self.friction.kinetic_force(),
            self.friction.static_force(),
            stribeck_velocity,
            y[4],
        );
        let z_rate = y[4] - sigma0 * y[4].abs() * y[5] / g;
        (z_rate, sigma0 * y[5] + sigma1 * z_rate + sigma2 * y[4])
    }

    /// The friction force on the load while it moves in mode `load`
    /// (against forward motion positive); while stuck, the force that holds it.
    fn friction_force(&self, load: Load, y: &[f64]) -> f64 {
        let viscous = self.friction.viscous();
        let sliding = |sign: f64| {
            let speed = y[4].abs();
            // The viscous term stays a damper past v = 0 (see `numerical::Plant::slip_acceleration`).
            sign * (self.friction.sliding_magnitude(speed) - viscous * speed) + viscous * y[4]
        };
        match load {
            Load::Stuck => self.shaft(y),
            Load::Slip(sign) => sliding(sign),
            Load::Forward => sliding(1.0),
            Load::Bristles => self.bristles(y).1,
        }
    }

    /// The rates of every state in modes `(load, torque)`.
    fn rates(&self, (load, torque): (Load, Torque), y: &[f64], dy: &mut [f64]) {
        let error = self.u - y[1];
        let shaft = self.shaft(y);
        dy[0] = y[1];
        dy[1] = (self.torque(torque, y) - shaft) / self.motor.inertia;
        dy[2] = if torque == Torque::Free { error } else { 0.0 };
        match load {
            Load::Stuck => {
                dy[3] = 0.0;
                dy[4] = 0.0;
                dy[5] = 0.0;
            }
            _ => {
                dy[3] = y[4];
                dy[4] = (shaft - self.c_ground * y[4] - self.friction_force(load, y)) / self.m;
                dy[5] = if load == Load::Bristles {
                    self.bristles(y).0
                } else {
                    0.0
                };
            }
        }
    }

    /// The rate of the motor torque `τ̇` (0 at the limit).
    fn torque_rate(&self, modes: (Load, Torque), y: &[f64], dy: &[f64]) -> f64 {
        if modes.1 != Torque::Free {
            return 0.0;
        }
        -self.motor.kp * dy[1] + self.motor.ki * (self.u - y[1])
    }

    /// Each state's absolute-tolerance scale: `F_s/k` for angles, `u` for speeds,
    /// `F_s/k_i` (or `u J/k_p` without an integral gain) for the integrator, `F_s/σ0` for bristles.
    fn scales(&self) -> [f64; STATES] {
        let fs = self.friction.static_force();
        let xi = if self.motor.ki > 0.0 {
            fs / self.motor.ki
        } else {
            self.u * self.motor.inertia / self.motor.kp
        };
        let z = match self.friction.law() {
            FrictionLaw::Lugre { sigma0, .. } => fs / sigma0,
            _ => fs / self.k,
        };
        [fs / self.k, self.u, xi, fs / self.k, self.u, z]
    }

    /// The load's speed of steady sliding: `u` with an integral gain; with a
    /// proportional loop alone the motor droops until `k_p (u − ω) = F(ω) + c_g ω`.
    pub(crate) fn steady_speed(&self) -> f64 {
        if self.motor.ki > 0.0 {
            return self.u;
        }
        let resisting = |w: f64| self.friction.sliding_magnitude(w) + self.c_ground * w;
        let residual = |w: f64| Ok::<f64, Error>(self.motor.kp * (self.u - w) - resisting(w));
        // The residual is k_p u > 0 at w = 0 and ≤ 0 at w = u.
        crate::numerics::roots::brent_root(residual, 0.0, self.u).unwrap_or(0.0)
    }
}

/// The events the integration watches, and what each one is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Watch {
    /// Stuck: `T_s` rises through `sign · F_s`.
    BreakAway(f64),
    /// Slipping against `sign`: `sign · v` falls through 0.
    Stick(f64),
    /// The torque demand leaves the limit on side `sign`.
    Saturate(f64),
    /// Held at `sign · τ_max`: the demand falls back within the limit.
    Release(f64),
    /// The load's velocity has an extremum (`v̇ = 0`).
    LoadExtremum,
    /// The motor speed has an extremum (`ω̇_m = 0`).
    MotorExtremum,
    /// The motor torque has an extremum (`τ̇ = 0`).
    TorqueExtremum,
    /// LuGre: `v` crosses the stuck threshold.
    Threshold(f64),
}

impl Watch {
    /// Whether the event ends the phase (a switch of mode).
    fn switches(self) -> bool {
        matches!(
            self,
            Watch::BreakAway(_) | Watch::Stick(_) | Watch::Saturate(_) | Watch::Release(_)
        )
    }
}

/// The events of modes `(load, torque)`.
/// Most watches of one phase: a stuck load's two break-aways, the motor's
/// extremum and a free torque's two limits and its extremum.
const MAX_WATCHES: usize = 6;

fn watches(train: &Train, (load, torque): (Load, Torque)) -> Vec<Watch> {
    let mut list = Vec::with_capacity(MAX_WATCHES);
    match load {
        Load::Stuck => list.extend([Watch::BreakAway(1.0), Watch::BreakAway(-1.0)]),
        Load::Slip(sign) => list.extend([Watch::Stick(sign), Watch::LoadExtremum]),
        Load::Forward => list.push(Watch::LoadExtremum),
        Load::Bristles => {
            if let FrictionLaw::Lugre { stuck_velocity, .. } = train.friction.law() {
                list.extend([Watch::Threshold(stuck_velocity), Watch::LoadExtremum]);
            }
        }
    }
    list.push(Watch::MotorExtremum);
    match (torque, train.motor.torque_limit) {
        (Torque::Free, Some(_)) => list.extend([Watch::Saturate(1.0), Watch::Saturate(-1.0), Watch::TorqueExtremum]),
        (Torque::Free, None) => list.push(Watch::TorqueExtremum),
        (Torque::Limited(sign), _) => list.push(Watch::Release(sign)),
    }
    list
}

impl Train {
    /// The value of an event's function: a switch happens where it rises
    /// through 0 from below; an extremum wherever it changes sign.
    fn watch(&self, watch: Watch, modes: (Load, Torque), y: &[f64]) -> f64 {
        let mut dy = [0.0; STATES];
        self.rates(modes, y, &mut dy);
        self.watch_with_rates(watch, modes, y, &dy)
    }

    /// [`Train::watch`] with the rates `dy` at `y` given (one evaluation for every watch of a state).
    fn watch_with_rates(&self, watch: Watch, modes: (Load, Torque), y: &[f64], dy: &[f64]) -> f64 {
        match watch {
            Watch::BreakAway(sign) => sign * self.shaft(y) - self.friction.static_force(),
            Watch::Stick(sign) => -sign * y[4],
            Watch::Saturate(sign) => sign * self.demand(y) - self.motor.torque_limit.unwrap_or(f64::INFINITY),
            Watch::Release(sign) => self.motor.torque_limit.unwrap_or(f64::INFINITY) - sign * self.demand(y),
            Watch::LoadExtremum => dy[4],
            Watch::MotorExtremum => dy[1],
            Watch::TorqueExtremum => self.torque_rate(modes, y, dy),
            Watch::Threshold(threshold) => y[4].abs() - threshold,
        }
    }
}

/// What a drive-train run records beside the events the metrics of one mass use.
#[derive(Debug, Clone, Default)]
pub struct TrainRun {
    /// The events (break-away, stick, load extrema, and motor-speed extrema as
    /// [`EventKind::MotorPeak`] and [`EventKind::MotorTrough`]) and samples.
    pub run: Run,
    /// The largest `|τ|` after the first break-away (N); `None` before one.
    pub peak_torque: Option<f64>,
    /// The least load velocity after its first velocity peak (m/s), for the margin.
    pub least_velocity_after_peak: Option<f64>,
    /// The phase the first break-away from a stuck load starts: the margin's
    /// continuation shares the run until then.
    first_slip: Option<Phase>,
}

/// How a run treats the load after its first break-away.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Sticking {
    /// As the friction law says.
    True,
    /// Never again (the velocity margin's continuation).
    Never,
}

/// A drive train's run until `duration`, sampled every `step` if given.
pub fn run(design: &Design, duration: f64, tol: Tolerances, step: Option<f64>) -> Result<TrainRun, Error> {
    let train = Train::of(design).ok_or_else(|| Error::Internal("a drive-train run needs a motor".into()))?;
    cancel::check()?;
    numerical::check_resolution(design)?;
    check_motor_resolution(design)?;
    simulate(&train, duration, tol, step, Sticking::True, None)
}

/// The velocity margin of a drive train (defined in the module docs).
pub fn velocity_margin(design: &Design, tol: Tolerances) -> Result<f64, Error> {
    let train = Train::of(design).ok_or_else(|| Error::Internal("a drive-train margin needs a motor".into()))?;
    cancel::check()?;
    numerical::check_resolution(design)?;
    check_motor_resolution(design)?;
    forward_margin(&train, design, tol, None)
}

/// The margin's continuation from rest, or from the first break-away `from`
/// of the run with true sticking (the same motion until then).
fn forward_margin(train: &Train, design: &Design, tol: Tolerances, from: Option<Phase>) -> Result<f64, Error> {
    let forward = simulate(train, default_duration(design), tol, None, Sticking::Never, from)?;
    Ok(forward.least_velocity_after_peak.map_or(1.0, |v| v / train.u))
}

/// The simulated time a drive-train run needs by default: the numerical
/// engine's for the same load ([`numerical::default_duration`]) and twenty
/// of the speed loop's time constants `J/k_p` and `k_p/k_i` beside it, so
/// that the motor's own transient has settled.
pub fn default_duration(design: &Design) -> f64 {
    let load = numerical::default_duration(design)
        .max(crate::engine::exact::Motion::of_stiction_forces(design).default_duration() * 1.5);
    match design.drive().motor() {
        None => load,
        Some(motor) => {
            let integral = if motor.ki > 0.0 { motor.kp / motor.ki } else { 0.0 };
            load + 20.0 * (motor.inertia / motor.kp + integral)
        }
    }
}

/// The most speed-loop rate `max(k_p/J, √(k/J), √(k_i/J))` per load natural
/// frequency `√(k/m)` the explicit solver takes: it steps at the loop's rate.
pub const MAX_LOOP_RATE_RATIO: f64 = 1e5;

/// Refuse a speed loop the numerical engine cannot step through in time.
pub fn check_motor_resolution(design: &Design) -> Result<(), InputError> {
    let Some(motor) = design.drive().motor() else {
        return Ok(());
    };
    let (k, m, j) = (design.stiffness(), design.mass(), motor.inertia);
    let rate = (motor.kp / j).max((k / j).sqrt()).max((motor.ki / j).sqrt());
    let ratio = rate / (k / m).sqrt();
    if ratio.is_finite() && ratio <= MAX_LOOP_RATE_RATIO {
        return Ok(());
    }
    Err(InputError::new(
        "drive.inertia, drive.kp, drive.ki",
        format!(
            "{}, {}, {}",
            format_significant(j, 12),
            format_significant(motor.kp, 12),
            format_significant(motor.ki, 12)
        ),
        format!(
            "a speed loop whose fastest rate max(kp/J, √(k/J), √(ki/J)) is at most {MAX_LOOP_RATE_RATIO:e} times the \
             load's natural frequency √(k/m) (here {}): the numerical engine steps at the loop's rate",
            format_significant(ratio, 3)
        ),
    ))
}

/// The metrics of a drive train's run (the definitions of
/// [`crate::engine::metrics`], with the drive train's margin and its
/// [`DriveMetrics`]).
pub fn metrics(design: &Design, duration: f64, tol: Tolerances) -> Result<Metrics, Error> {
    let train = Train::of(design).ok_or_else(|| Error::Internal("drive-train metrics need a motor".into()))?;
    let traced = run(design, duration, tol, None)?;
    // A run that breaks away from a stuck load shares its opening with the margin's.
    let margin = match traced.first_slip {
        Some(first_slip) => forward_margin(&train, design, tol, Some(first_slip))?,
        None => velocity_margin(design, tol)?,
    };
    let mut metrics = numerical::metrics_of(&traced.run, duration, train.u, margin)?;
    let mode_damping = train_mode_damping(&train);
    if mode_damping <= 0.0 && metrics.steady_sliding == Some(true) {
        // A linearly unstable slide is not where the motion settles.
        metrics.steady_sliding = Some(false);
    }
    let events = &traced.run.events;
    let motor_extrema = |from: f64, to: f64| {
        events
            .iter()
            .filter(move |e| e.t > from && e.t <= to && matches!(e.kind, EventKind::MotorPeak | EventKind::MotorTrough))
            .map(|e| e.v)
    };
    // Over the steady cycle the motor speed swings through several extrema of
    // different sizes (a fast ripple on the slow swing): take them all.
    let last_stick = events.iter().rev().find(|e| e.kind == EventKind::Stick).map(|e| e.t);
    let motor_speed_amplitude = match (metrics.period, last_stick) {
        (Some(period), Some(stick)) => {
            let (low, high) = motor_extrema(stick - period, stick)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
            (high >= low).then_some(0.5 * (high - low))
        }
        _ => match motor_extrema(f64::NEG_INFINITY, f64::INFINITY)
            .collect::<Vec<f64>>()
            .as_slice()
        {
            [.., a, b] => Some(0.5 * (a - b).abs()),
            _ if metrics.steady_sliding == Some(true) => Some(0.0),
            _ => None,
        },
    };
    metrics.drive = Some(DriveMetrics {
        severity: metrics.velocity_amplitude.map(|a| a / train.u),
        motor_speed_amplitude,
        peak_motor_torque: traced.peak_torque,
        sliding_mode_damping: mode_damping,
    });
    Ok(metrics)
}

/// The state of the run at the start of a phase.
#[derive(Debug, Clone, Copy)]
struct Phase {
    t: f64,
    y: [f64; STATES],
    modes: (Load, Torque),
}

/// Simulate from rest, or (`from`) from the first break-away of a run with
/// true sticking, whose opening a run that never sticks again shares.
fn simulate(
    train: &Train,
    duration: f64,
    tol: Tolerances,
    step: Option<f64>,
    sticking: Sticking,
    from: Option<Phase>,
) -> Result<TrainRun, Error> {
    let lugre = matches!(train.friction.law(), FrictionLaw::Lugre { .. });
    let initial_load = if lugre && sticking == Sticking::True {
        Load::Bristles
    } else {
        Load::Stuck
    };
    // The set-point step meets a motor at rest with the demand k_p u: at its limit from the start if that exceeds it.
    let start_torque = match train.motor.torque_limit {
        Some(limit) if train.motor.kp * train.u > limit => Torque::Limited(1.0),
        _ => Torque::Free,
    };
    let mut out = TrainRun::default();
    let mut phase = match from {
        Some(first_slip) => {
            let moving = match sticking {
                Sticking::True => first_slip.modes.0,
                Sticking::Never => Load::Forward,
            };
            out.run.events.push(Event {
                t: first_slip.t,
                kind: EventKind::BreakAway,
                v: 0.0,
            });
            Phase {
                modes: (moving, first_slip.modes.1),
                ..first_slip
            }
        }
        None => Phase {
            t: 0.0,
            y: [0.0; STATES],
            modes: (initial_load, start_torque),
        },
    };
    let mut grid = Grid { step, next: 0 };
    let mut broken_away = from.is_some();
    let mut peak_seen = false;
    let mut last_extremum = None;
    let mut troughs = [None; 2];
    // Each phase is one smooth system; a switch starts the next.
    while phase.t < duration {
        let end = integrate_phase(
            train,
            &phase,
            duration,
            tol,
            &mut out,
            &mut grid,
            &mut PhaseFlags {
                broken_away: &mut broken_away,
                peak_seen: &mut peak_seen,
                last_extremum: &mut last_extremum,
                troughs: &mut troughs,
                steady_speed: train.steady_speed(),
                sticking,
            },
        )?;
        match end {
            None => break,
            Some(next) => phase = next,
        }
        out.run.drop_old_events(train.u);
    }
    Ok(out)
}

/// The sampling grid: every `step`, from index `next`.
struct Grid {
    step: Option<f64>,
    next: u64,
}

impl Grid {
    /// The grid times in `(…, to]` (or `(…, to)` unless `inclusive`) not yet taken.
    fn take(&mut self, to: f64, inclusive: bool) -> Vec<f64> {
        match self.step {
            Some(step) => numerical::grid_times(&mut self.next, step, to, inclusive),
            None => Vec::new(),
        }
    }
}

/// Flags carried across phases.
struct PhaseFlags<'a> {
    broken_away: &'a mut bool,
    peak_seen: &'a mut bool,
    /// The load's latest velocity extremum after the first peak (m/s).
    last_extremum: &'a mut Option<f64>,
    /// The load's last two velocity troughs after the first peak, older first (m/s).
    troughs: &'a mut [Option<f64>; 2],
    /// The load's speed of steady sliding (m/s).
    steady_speed: f64,
    sticking: Sticking,
}

/// The margin's continuation ends once a swing of the load's velocity (between
/// consecutive extrema after the first peak) is below this fraction of the
/// deepest dip `w − v_min` so far: a decaying oscillation cannot dip that
/// low again.
pub const SETTLED_SWING: f64 = 1e-3;

/// The margin's continuation also ends once its troughs converge (to a limit
/// cycle) so that no later trough can lie deeper than this fraction of the
/// dip below the last: the margin's own error then, so far below
/// [`SETTLED_SWING`], whose decaying swing has passed its deepest trough.
pub const LIMIT_CYCLE_TAIL: f64 = 1e-7;

/// Whether the troughs `older`, `last`, `newest` of the margin's continuation
/// have converged so that no later trough lies deeper than
/// `LIMIT_CYCLE_TAIL · dip` below the newest: their differences shrink by a
/// ratio `r < 1` and the geometric tail `|Δ| r/(1 − r)` is that small.
fn troughs_settled(older: f64, last: f64, newest: f64, dip: f64) -> bool {
    let (earlier, latest) = ((last - older).abs(), (newest - last).abs());
    if latest == 0.0 {
        return true;
    }
    let ratio = latest / earlier;
    ratio < 1.0 && latest * ratio / (1.0 - ratio) < LIMIT_CYCLE_TAIL * dip
}

/// The sample of state `y` at time `t` in modes `modes`.
fn sample_of(train: &Train, modes: (Load, Torque), t: f64, y: &[f64]) -> State {
    let mode = match modes.0 {
        Load::Stuck => Mode::Stick,
        Load::Bristles => match train.friction.law() {
            FrictionLaw::Lugre { stuck_velocity, .. } if y[4].abs() < stuck_velocity => Mode::Stick,
            _ => Mode::Slip,
        },
        _ => Mode::Slip,
    };
    State {
        t,
        x: y[3],
        v: y[4],
        friction_force: train.friction_force(modes.0, y),
        mode,
        motor: Some(MotorState {
            angle: y[0],
            speed: y[1],
            torque: train.torque(modes.1, y),
        }),
    }
}

/// Integrate one phase from `phase` until a switch (`Some(next phase)`) or
/// the end of the run (`None`).
fn integrate_phase(
    train: &Train,
    phase: &Phase,
    duration: f64,
    tol: Tolerances,
    out: &mut TrainRun,
    grid: &mut Grid,
    flags: &mut PhaseFlags,
) -> Result<Option<Phase>, Error> {
    // The solver as the two closures `step_phase` uses: one steps, one reads its dense output.
    macro_rules! with_solver {
        ($solver:expr) => {{
            let solver = std::cell::RefCell::new($solver);
            // The dense output is read into one buffer: a run reads it several times a step.
            let buffer = std::cell::RefCell::new(solver.borrow().state().y.clone());
            let mut advance = || -> Result<(f64, [f64; STATES]), Error> {
                let mut s = solver.borrow_mut();
                s.step().map_err(solver_error)?;
                let state = s.state();
                Ok((state.t, std::array::from_fn(|i| state.y[i])))
            };
            let at = |t: f64| -> Result<[f64; STATES], Error> {
                let mut y = buffer.borrow_mut();
                solver.borrow().interpolate_inplace(t, &mut y).map_err(solver_error)?;
                Ok(std::array::from_fn(|i| y[i]))
            };
            step_phase(&mut advance, &at, train, phase, duration, out, grid, flags)
        }};
    }
    let t = *train;
    let modes = phase.modes;
    let scales = t.scales();
    let y0 = phase.y;
    let rhs = move |y: &[f64], _p: &[f64], _t: f64, dy: &mut [f64]| t.rates(modes, y, dy);
    let jacobian = move |y: &[f64], _p: &[f64], _t: f64, w: &[f64], out: &mut [f64]| {
        // J·w by a directional difference, scaled per state.
        let norm = (0..STATES).map(|i| (w[i] / scales[i]).powi(2)).sum::<f64>().sqrt();
        if norm == 0.0 {
            out.iter_mut().for_each(|o| *o = 0.0);
            return;
        }
        let h = 1e-7 / norm;
        let shifted: Vec<f64> = (0..STATES).map(|i| y[i] + h * w[i]).collect();
        let (mut a, mut b) = ([0.0; STATES], [0.0; STATES]);
        t.rates(modes, y, &mut a);
        t.rates(modes, &shifted, &mut b);
        for i in 0..STATES {
            out[i] = (b[i] - a[i]) / h;
        }
    };
    let mut problem = OdeBuilder::<M>::new()
        .t0(phase.t)
        .rtol(tol.rtol)
        .atol(scales.map(|s| tol.atol * s))
        .rhs_implicit(rhs, jacobian)
        .init(move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&y0), STATES)
        .build()
        .map_err(solver_error)?;
    problem.ode_options.max_number_timesteps = 50_000_000;
    let fastest = (t.k / t.m).sqrt().max(t.motor.kp / t.motor.inertia);
    problem.ode_options.min_timestep = f64::EPSILON * (1.0 / fastest).min(1.0);
    if modes.0 == Load::Bristles {
        let FrictionLaw::Lugre { sigma0, .. } = t.friction.law() else {
            return Err(Error::Internal("bristles need the LuGre law".into()));
        };
        problem.ode_options.min_timestep = f64::EPSILON * (t.m / (t.k + sigma0)).sqrt().min(1.0);
        with_solver!(problem.bdf::<NalgebraLU<f64>>().map_err(solver_error)?)
    } else {
        with_solver!(problem.tsit45().map_err(solver_error)?)
    }
}

/// Step through one phase (see [`integrate_phase`]): `advance` takes a
/// solver step and returns its time and state, `state` reads the dense output.
#[allow(clippy::too_many_arguments)]
fn step_phase(
    advance: &mut dyn FnMut() -> Result<(f64, [f64; STATES]), Error>,
    state: &dyn Fn(f64) -> Result<[f64; STATES], Error>,
    train: &Train,
    phase: &Phase,
    duration: f64,
    out: &mut TrainRun,
    grid: &mut Grid,
    flags: &mut PhaseFlags,
) -> Result<Option<Phase>, Error> {
    let modes = phase.modes;
    let list = watches(train, modes);
    let value = |w: Watch, y: &[f64]| train.watch(w, modes, y);
    let values = |y: &[f64]| -> [f64; MAX_WATCHES] {
        let mut dy = [0.0; STATES];
        train.rates(modes, y, &mut dy);
        let mut out = [0.0; MAX_WATCHES];
        out.iter_mut()
            .zip(&list)
            .for_each(|(o, &w)| *o = train.watch_with_rates(w, modes, y, &dy));
        out
    };
    let mut previous = values(&phase.y);
    let mut t_before = phase.t;
    // Every phase starts at an event instant (or t = 0), which is a sample.
    if grid.step.is_some() {
        out.run.samples.push(sample_of(train, modes, phase.t, &phase.y));
    }
    loop {
        let (t_now, y_now) = advance()?;
        out.run.count_step(t_now, duration)?;
        let now = values(&y_now);
        // The earliest switch in the step.
        let mut switch: Option<(f64, Watch)> = None;
        let mut found: Vec<(f64, Watch, f64)> = Vec::new();
        for (i, &w) in list.iter().enumerate() {
            let (a, b) = (previous[i], now[i]);
            let root = if w.switches() {
                if a < 0.0 && b >= 0.0 {
                    locate(|t| Ok(value(w, &state(t)?)), t_before, t_now)?
                } else {
                    None
                }
            } else if (a > 0.0) != (b > 0.0) && a != 0.0 {
                locate(|t| Ok(value(w, &state(t)?)), t_before, t_now)?
            } else {
                None
            };
            if let Some(t) = root {
                if w.switches() {
                    if switch.is_none_or(|(s, _)| t < s) {
                        switch = Some((t, w));
                    }
                } else {
                    found.push((t, w, a));
                }
            }
        }
        // A velocity that dips to 0 and back within one step: the trough shows the stick.
        if let (Load::Slip(sign), None) = (modes.0, switch) {
            let stick = list.iter().position(|&w| w == Watch::Stick(sign));
            let trough = found
                .iter()
                .find(|(_, w, before)| *w == Watch::LoadExtremum && sign * before < 0.0);
            if let (Some(i), Some(&(t_trough, _, _))) = (stick, trough) {
                if value(Watch::Stick(sign), &state(t_trough)?) >= 0.0 && previous[i] < 0.0 {
                    if let Some(t) = locate(|t| Ok(value(Watch::Stick(sign), &state(t)?)), t_before, t_trough)? {
                        switch = Some((t, Watch::Stick(sign)));
                    }
                }
            }
        }
        let switch = switch.filter(|&(t, _)| t <= duration);
        let finished = switch.is_none() && t_now >= duration;
        let until = switch.map_or(if finished { duration } else { t_now }, |(t, _)| t);
        found.retain(|(t, _, _)| *t <= until);
        found.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut settled = false;
        for &(t, w, before) in &found {
            let y = state(t)?;
            let rising = before < 0.0;
            match w {
                Watch::LoadExtremum => {
                    let kind = if rising { EventKind::Trough } else { EventKind::Peak };
                    out.run.max_velocity = out.run.max_velocity.max(y[4]);
                    out.run.events.push(Event { t, kind, v: y[4] });
                    if kind == EventKind::Peak && *flags.broken_away {
                        *flags.peak_seen = true;
                    }
                    if *flags.peak_seen {
                        if let (Some(last), Some(least)) = (*flags.last_extremum, out.least_velocity_after_peak) {
                            let dip = flags.steady_speed - least.min(y[4]);
                            let swing_gone = (y[4] - last).abs() < SETTLED_SWING * dip;
                            // A slide that is not stable settles into a limit cycle instead: its troughs repeat.
                            let troughs_repeat = match (kind, *flags.troughs) {
                                (EventKind::Trough, [Some(older), Some(last)]) => {
                                    troughs_settled(older, last, y[4], dip)
                                }
                                _ => false,
                            };
                            if flags.sticking == Sticking::Never && (swing_gone || troughs_repeat) {
                                settled = true;
                            }
                        }
                        *flags.last_extremum = Some(y[4]);
                        if kind == EventKind::Trough {
                            *flags.troughs = [flags.troughs[1], Some(y[4])];
                        }
                    }
                }
                Watch::MotorExtremum => {
                    let kind = if rising {
                        EventKind::MotorTrough
                    } else {
                        EventKind::MotorPeak
                    };
                    out.run.events.push(Event { t, kind, v: y[1] });
                }
                Watch::TorqueExtremum if *flags.broken_away => {
                    let torque = train.torque(modes.1, &y).abs();
                    out.peak_torque = Some(out.peak_torque.map_or(torque, |p| p.max(torque)));
                }
                Watch::Threshold(_) => {
                    let kind = if rising { EventKind::BreakAway } else { EventKind::Stick };
                    if kind == EventKind::BreakAway {
                        *flags.broken_away = true;
                    }
                    out.run.events.push(Event { t, kind, v: y[4] });
                }
                _ => {}
            }
            if *flags.peak_seen && *flags.broken_away {
                out.least_velocity_after_peak = Some(out.least_velocity_after_peak.map_or(y[4], |v| v.min(y[4])));
            }
        }
        // The state at the step's end (or the switch, or the run's end) counts for
        // the largest velocity, the least velocity after the peak and the torque.
        let y_end = if until == t_now { y_now } else { state(until)? };
        out.run.max_velocity = out.run.max_velocity.max(y_end[4]);
        if *flags.peak_seen {
            out.least_velocity_after_peak = Some(out.least_velocity_after_peak.map_or(y_end[4], |v| v.min(y_end[4])));
        }
        if *flags.broken_away {
            let torque = train.torque(modes.1, &y_end).abs();
            out.peak_torque = Some(out.peak_torque.map_or(torque, |p| p.max(torque)));
        }
        for ts in grid.take(until, switch.is_none()) {
            if ts <= phase.t {
                // The phase's first instant is sampled already.
                continue;
            }
            out.run.samples.push(sample_of(train, modes, ts, &state(ts)?));
        }
        if finished || settled {
            out.run.end_velocity = y_end[4];
            return Ok(None);
        }
        if let Some((t, w)) = switch {
            return Ok(Some(next_phase(train, modes, t, y_end, w, out, flags)));
        }
        previous = now;
        t_before = t_now;
    }
}

/// The phase after switch `w` at time `t` and state `y`.
fn next_phase(
    train: &Train,
    (load, torque): (Load, Torque),
    t: f64,
    mut y: [f64; STATES],
    w: Watch,
    out: &mut TrainRun,
    flags: &mut PhaseFlags,
) -> Phase {
    let modes = match w {
        Watch::BreakAway(sign) => {
            if !*flags.broken_away {
                out.first_slip = Some(Phase {
                    t,
                    y,
                    modes: (Load::Slip(sign), torque),
                });
            }
            *flags.broken_away = true;
            out.run.events.push(Event {
                t,
                kind: EventKind::BreakAway,
                v: 0.0,
            });
            let moving = match flags.sticking {
                Sticking::True => Load::Slip(sign),
                Sticking::Never => Load::Forward,
            };
            (moving, torque)
        }
        Watch::Stick(_) => {
            y[4] = 0.0;
            let shaft = train.shaft(&y);
            if shaft.abs() < train.friction.static_force() {
                out.run.events.push(Event {
                    t,
                    kind: EventKind::Stick,
                    v: 0.0,
                });
                (Load::Stuck, torque)
            } else {
                // The shaft holds F_s or more at v = 0: the load slips on (or back) at once.
                (Load::Slip(shaft.signum()), torque)
            }
        }
        Watch::Saturate(sign) => (load, Torque::Limited(sign)),
        Watch::Release(_) => (load, Torque::Free),
        _ => (load, torque),
    };
    Phase { t, y, modes }
}

/// The damping ratio of the least-damped mode of a drive train's steady
/// sliding (–), `min −Re λ / |λ|` over the eigenvalues of the motion
/// linearised about it; `None` for the ideal drive.
///
/// With `s = θ_m − x` the shaft's twist, `w` the steady speed (`u` with an
/// integral gain; with a proportional loop alone the motor droops until
/// `k_p (u − w) = F(w) + c_g w`) and `δF = g′(w) δv`
/// the friction's slope, the state `(s, ω_m, ξ, v)` obeys
///
/// ```text
///     ṡ   = δω_m − δv
///     J δω̇_m = −k_p δω_m + k_i δξ − k s − c_d (δω_m − δv)
///     δξ̇  = −δω_m
///     m δv̇ = k s + c_d (δω_m − δv) − c_g δv − δF
/// ```
///
/// whose characteristic polynomial is a quartic (a cubic without an
/// integral gain, whose integrator then does not act). LuGre adds the
/// bristle, `δż = b δv − a δz`, `δF = (σ0 − σ1 a) δz + (σ1 b + σ2) δv` with
/// `a = σ0 w / g(w)`, `b = w g′(w) / g(w)` (as for the ideal drive in
/// `query::margin::sliding_mode_damping`). The roots are the eigenvalues
/// of the system's matrix (nalgebra's Schur decomposition).
pub fn mode_damping(design: &Design) -> Option<f64> {
    Train::of(design).map(|train| train_mode_damping(&train))
}

fn train_mode_damping(train: &Train) -> f64 {
    let (m, k, j) = (train.m, train.k, train.motor.inertia);
    let (cd, cg, kp, ki) = (train.c_drive, train.c_ground, train.motor.kp, train.motor.ki);
    let w = train.steady_speed();
    let friction = train.friction;
    let slope = friction.sliding_slope(w);
    // Rows of (s, ω_m, ξ, v, z); the last columns are dropped where unused.
    let (dv_dz, bristle_row, dv_dv) = match friction.law() {
        FrictionLaw::Lugre {
            sigma0, sigma1, sigma2, ..
        } => {
            let g = friction.sliding_magnitude(w) - sigma2 * w;
            let a = sigma0 * w / g;
            let b = w * (slope - sigma2) / g;
            (
                Some(-(sigma0 - sigma1 * a) / m),
                [0.0, 0.0, 0.0, b, -a],
                -(cd + cg + sigma1 * b + sigma2) / m,
            )
        }
        _ => (None, [0.0; 5], -(cd + cg + slope) / m),
    };
    let full = [
        [0.0, 1.0, 0.0, -1.0, 0.0],
        [-k / j, -(kp + cd) / j, ki / j, cd / j, 0.0],
        [0.0, -1.0, 0.0, 0.0, 0.0],
        [k / m, cd / m, 0.0, dv_dv, dv_dz.unwrap_or(0.0)],
        bristle_row,
    ];
    let mut keep: Vec<usize> = vec![0, 1];
    if ki > 0.0 {
        keep.push(2);
    }
    keep.push(3);
    if dv_dz.is_some() {
        keep.push(4);
    }
    let n = keep.len();
    let matrix = nalgebra::DMatrix::from_fn(n, n, |r, c| full[keep[r]][keep[c]]);
    matrix
        .complex_eigenvalues()
        .iter()
        .map(|l| {
            let size = l.re.hypot(l.im);
            if size == 0.0 {
                0.0
            } else {
                -l.re / size
            }
        })
        .fold(1.0, f64::min)
}

#[cfg(test)]
mod tests {
    use super::troughs_settled;

    #[test]
    fn troughs_settle_when_their_geometric_tail_is_below_the_limit() {
        // Converging by halves towards −1 with a dip of 2: the tail equals the last difference.
        assert!(!troughs_settled(-1.5, -1.25, -1.125, 2.0));
        assert!(troughs_settled(-1.0 - 2e-7, -1.0 - 1e-7, -1.0 - 5e-8, 2.0));
        assert!(!troughs_settled(-1.0 - 2e-6, -1.0 - 1e-6, -1.0 - 5e-7, 2.0));
        // Growing towards a limit cycle: not yet.
        assert!(!troughs_settled(-0.1, -0.2, -0.4, 0.4));
        // Differences that shrink slowly leave a long tail.
        assert!(!troughs_settled(-1.0, -1.0 - 1e-7, -1.0 - 1.99e-7, 2.0));
        // A cycle that repeats exactly.
        assert!(troughs_settled(-1.0, -1.0, -1.0, 2.0));
    }
}
