//! The exact solution of the stiction model.
//!
//! The motion alternates between stick and slip phases, each in closed form,
//! so no step size or tolerance is involved.
//!
//! **Slip.** While the block slides forward, friction is the constant `F_c`
//! and its velocity relative to the driver, `e = v − u`, obeys the free damped
//! oscillator
//!
//! ```text
//!     ë + 2ζω ė + ω² e = 0,      ω = √(k/m),  ζ = c / (2√(k m)),
//! ```
//!
//! for both damper placements (the spring stretch `s = u t − x` is
//! `s_eq + (m ė + c e)/k`, with `s_eq = F_c/k` for the "drive" damper and
//! `(F_c + c u)/k` for the "ground" damper). A slip starts from rest,
//! `e(0) = −u`, with the acceleration `ė(0) = (F_e − F_c)/m` that the applied
//! force `F_e ≥ F_s` gives at break-away. The oscillator is written as
//! `e(t) = e(0) C(t) + (ė(0) + ζω e(0)) S(t)` with the decaying basis
//! `e^{−ζωt} (cos ω_d t, sin(ω_d t)/ω_d)`, `ω_d = ω √((1 − ζ)(1 + ζ))`, for
//! ζ < 1, `e^{−ωt} (1, t)` at ζ = 1, and the hyperbolic pair through the slow
//! root and `expm1` for ζ > 1, so it stays accurate as ζ → 0, through ζ = 1
//! and for long times.
//!
//! **Events.** Every event is an extremum or a level crossing of this
//! closed-form function:
//!
//! - velocity extrema are the roots of `ė`, in closed form (`atan2`, `atanh`);
//! - consecutive extrema of an underdamped `e` shrink by
//!   `ρ = exp(−πζ/√(1−ζ²))`, so the lowest velocity after the first peak is
//!   `u − ρ (v_peak − u)`, and the velocity margin `M = v_min/u` is exact;
//!   a critically or overdamped slip has at most one extremum and never
//!   returns to `v = 0` (`M = 1`): ζ ≥ 1 never sticks again;
//! - the stick is the root of `e(t) = −u` between the first peak and the
//!   following minimum, where `e` is monotone: a bracketed Newton iteration
//!   finds it to machine precision. From rest with `u > 0` the block cannot
//!   slide backwards: at the stick `F_e = F_c + m v̇ ≤ F_c < F_s`.
//!
//! **Stick.** While stuck, the applied force `F_e` (spring, plus `c u` for the
//! "drive" damper) rises at `k u`, so a stick phase that starts at `F_e` lasts
//! `(F_s − F_e)/(k u)`; from the initial rest (relaxed spring) the first
//! break-away, the freezing time, is at `(F_s − c_d u)/(k u)` (`c_d = c` for
//! the "drive" damper, 0 for "ground"), or at once when `c_d u ≥ F_s`. Every
//! later break-away starts from the same state (`v = 0`, `F_e = F_s`), so the
//! cycle after the first break-away at `F_s` is already the steady cycle, and
//! [`Motion`] stores only the opening and that cycle.

use crate::engine::metrics::{Metrics, Missing, Undetermined};
use crate::error::InputError;
use crate::model::design::{DamperPlacement, Design};
use crate::model::friction::FrictionLaw;
use crate::numerics::roots::newton_bracketed;

/// The damping regime of an oscillator, with the frequencies each one needs.
#[derive(Debug, Clone, Copy)]
enum Regime {
    /// ζ < 1, damped frequency `ω_d = ω √(1 − ζ²)`.
    Under { omega_d: f64 },
    /// ζ = 1.
    Critical,
    /// ζ > 1, `ω_h = ω √(ζ² − 1)` and the slow root `λ = −ω/(ζ + √(ζ² − 1))`.
    Over { omega_h: f64, slow_root: f64 },
}

/// The free oscillator `y'' + 2ζω y' + ω² y = 0` in a closed form that stays
/// accurate for every ζ ≥ 0, through ζ = 1 and for long times.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Oscillator {
    omega: f64,
    zeta: f64,
    regime: Regime,
}

impl Oscillator {
    pub(crate) fn new(omega: f64, zeta: f64) -> Self {
        // (1 − ζ)(1 + ζ) keeps full precision near ζ = 1, where 1 − ζ² would not.
        let q = (1.0 - zeta) * (1.0 + zeta);
        let regime = if q > 0.0 {
            Regime::Under {
                omega_d: omega * q.sqrt(),
            }
        } else if q == 0.0 {
            Regime::Critical
        } else {
            // √(ζ² − 1); past ζ ≈ 1e154 the product overflows, and ζ √((1 − 1/ζ)(1 + 1/ζ)) does not.
            let root = if q.is_finite() {
                (-q).sqrt()
            } else {
                zeta * ((1.0 - 1.0 / zeta) * (1.0 + 1.0 / zeta)).sqrt()
            };
            Regime::Over {
                omega_h: omega * root,
                slow_root: -omega / (zeta + root),
            }
        };
        Oscillator { omega, zeta, regime }
    }

    /// `(e^{−ζωt} C(t), e^{−ζωt} S(t))` with `C = cos ω_d t`, `S = sin(ω_d t)/ω_d`
    /// (underdamped), `C = 1`, `S = t` (critical), `C = cosh ω_h t`,
    /// `S = sinh(ω_h t)/ω_h` (overdamped). The overdamped pair is written through
    /// the slow root and `expm1` so it neither overflows nor cancels.
    fn basis(&self, t: f64) -> (f64, f64) {
        match self.regime {
            Regime::Under { omega_d } => {
                let decay = (-self.zeta * self.omega * t).exp();
                let (sin, cos) = (omega_d * t).sin_cos();
                (decay * cos, decay * sin / omega_d)
            }
            Regime::Critical => {
                let decay = (-self.omega * t).exp();
                (decay, decay * t)
            }
            Regime::Over { omega_h, slow_root } => {
                let slow = (slow_root * t).exp();
                let fast_over_slow = (-2.0 * omega_h * t).exp();
                let sinh_part = -(-2.0 * omega_h * t).exp_m1() / (2.0 * omega_h);
                (slow * 0.5 * (1.0 + fast_over_slow), slow * sinh_part)
            }
        }
    }

    /// `(y(t), y'(t))` from `y(0) = y0`, `y'(0) = y1`.
    pub(crate) fn state(&self, y0: f64, y1: f64, t: f64) -> (f64, f64) {
        let (c, s) = self.basis(t);
        let zw = self.zeta * self.omega;
        (
            y0 * c + (y1 + zw * y0) * s,
            y1 * c - (self.omega * self.omega * y0 + zw * y1) * s,
        )
    }
}

/// When and how a slip phase ends in a stick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StickEvent {
    /// Duration of the slip (s), from break-away to the stick.
    pub slip_duration: f64,
    /// Applied force `F_e` (N) at the instant the block sticks; `F_e ≤ F_c`.
    pub applied_force: f64,
}

/// What one slip phase does, all in closed form except the stick instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipOutcome {
    /// Applied force at break-away (N), `≥ F_s`.
    pub breakaway_force: f64,
    /// Time of the first velocity maximum after break-away (s), if there is one.
    pub peak_time: Option<f64>,
    /// The largest velocity of the slip (m/s); its supremum `u` where it is only approached.
    pub peak_velocity: f64,
    /// `v_min / u`: the lowest velocity after the first peak of the free
    /// oscillation, continued past `v = 0` as if the block could not stick.
    pub velocity_margin: f64,
    /// The stick that ends the slip; `None` when the block slides for ever.
    pub stick: Option<StickEvent>,
}

/// The stiction model of a design, reduced to the constants the closed form needs.
#[derive(Debug, Clone, Copy)]
pub struct StictionModel {
    mass: f64,
    stiffness: f64,
    damping: f64,
    drive_velocity: f64,
    kinetic_force: f64,
    static_force: f64,
    damper: DamperPlacement,
    oscillator: Oscillator,
}

impl StictionModel {
    /// The stiction model of `design`, whatever its friction law: only
    /// `F_c` and `F_s` are read (the caller decides whether that is the
    /// design's own model).
    pub fn new(design: &Design) -> Self {
        let friction = design.friction();
        StictionModel {
            mass: design.mass(),
            stiffness: design.stiffness(),
            damping: design.damping(),
            drive_velocity: design.drive_velocity(),
            kinetic_force: friction.kinetic_force(),
            static_force: friction.static_force(),
            damper: design.damper(),
            oscillator: Oscillator::new(design.natural_frequency(), design.damping_ratio()),
        }
    }

    /// Driver velocity `u` (m/s).
    pub fn drive_velocity(&self) -> f64 {
        self.drive_velocity
    }
    /// Static friction force `F_s` (N): the applied force that breaks the block away.
    pub fn static_force(&self) -> f64 {
        self.static_force
    }
    /// Kinetic (Coulomb) friction force `F_c` (N) while sliding.
    pub fn kinetic_force(&self) -> f64 {
        self.kinetic_force
    }
    /// Damping ratio `ζ` of the free oscillation.
    pub fn damping_ratio(&self) -> f64 {
        self.oscillator.zeta
    }
    /// Undamped natural angular frequency `ω` (rad/s).
    pub fn natural_frequency(&self) -> f64 {
        self.oscillator.omega
    }

    /// The part of the applied force that the damper adds while the block is at rest (N).
    pub(crate) fn damper_force_at_rest(&self) -> f64 {
        match self.damper {
            DamperPlacement::Drive => self.damping * self.drive_velocity,
            DamperPlacement::Ground => 0.0,
        }
    }

    /// Applied force `F_e` (N) on the block at rest with spring stretch `s` (m).
    pub(crate) fn applied_force_at_rest(&self, stretch: f64) -> f64 {
        self.stiffness * stretch + self.damper_force_at_rest()
    }

    /// Rate at which the applied force rises while the block is stuck (N/s).
    pub(crate) fn force_rate(&self) -> f64 {
        self.stiffness * self.drive_velocity
    }

    /// Duration of a stick phase that starts with applied force `F_e` (s);
    /// zero when `F_e ≥ F_s` (the block breaks away at once).
    pub(crate) fn stick_duration(&self, applied_force: f64) -> f64 {
        ((self.static_force - applied_force) / self.force_rate()).max(0.0)
    }

    /// Relative velocity `e = v − u` and its rate `ė` (m/s, m/s²) a time `tau`
    /// (s) after a break-away with applied force `breakaway_force`.
    pub(crate) fn slip_state(&self, breakaway_force: f64, tau: f64) -> (f64, f64) {
        let initial_acceleration = (breakaway_force - self.kinetic_force) / self.mass;
        self.oscillator.state(-self.drive_velocity, initial_acceleration, tau)
    }

    /// Spring stretch (m) during a slip with relative velocity `e` and its rate `ė`.
    pub(crate) fn slip_stretch(&self, e: f64, e_rate: f64) -> f64 {
        let equilibrium = match self.damper {
            DamperPlacement::Drive => self.kinetic_force / self.stiffness,
            DamperPlacement::Ground => (self.kinetic_force + self.damping * self.drive_velocity) / self.stiffness,
        };
        equilibrium + (self.mass * e_rate + self.damping * e) / self.stiffness
    }

    /// The whole slip phase that starts from rest with applied force `F_e ≥ F_s`.
    pub fn slip(&self, breakaway_force: f64) -> SlipOutcome {
        let u = self.drive_velocity;
        let omega = self.oscillator.omega;
        let zeta = self.oscillator.zeta;
        let a0 = (breakaway_force - self.kinetic_force) / self.mass;
        let e_at = |tau: f64| self.oscillator.state(-u, a0, tau);

        // ė(τ) = e^{−ζωτ}[a0 C − (ζω a0 − ω²u) S]; its first root with ė falling is the peak.
        let turn = zeta * omega * a0 - omega * omega * u;
        match self.oscillator.regime {
            Regime::Under { omega_d } => {
                // ė ∝ cos(ω_d τ − φ); the peak phase φ + π/2 = atan2(a0 ω_d, turn) ∈ (0, π].
                let peak_time = (a0 * omega_d).atan2(turn) / omega_d;
                let half_period = std::f64::consts::PI / omega_d;
                let (e_peak, _) = e_at(peak_time);
                let shrink = (-zeta * omega * half_period).exp();
                let e_min = -shrink * e_peak;
                let velocity_margin = 1.0 + e_min / u;
                let sticks =
                    velocity_margin < 0.0 || (velocity_margin == 0.0 && self.static_force > self.kinetic_force);
                let stick = sticks.then(|| {
                    // Between the peak and the minimum e is nearly a half cosine:
                    // its level crossing starts Newton within a few digits.
                    let middle = 0.5 * (e_peak + e_min);
                    let half_swing = 0.5 * (e_peak - e_min);
                    let phase = ((-u - middle) / half_swing).clamp(-1.0, 1.0).acos();
                    let min_time = peak_time + half_period;
                    let slip_duration = newton_bracketed(
                        |tau| {
                            let (e, e_rate) = e_at(tau);
                            (e + u, e_rate)
                        },
                        min_time,
                        peak_time,
                        peak_time + phase / omega_d,
                    );
                    let (_, e_rate) = e_at(slip_duration);
                    // At v = 0 the block's equation reads m v̇ = F_e − F_c.
                    StickEvent {
                        slip_duration,
                        applied_force: (self.kinetic_force + self.mass * e_rate).min(self.kinetic_force),
                    }
                });
                SlipOutcome {
                    breakaway_force,
                    peak_time: Some(peak_time),
                    peak_velocity: u + e_peak,
                    velocity_margin,
                    stick,
                }
            }
            Regime::Critical | Regime::Over { .. } => {
                // ė has at most one root; after it e decays to 0 without reaching −u again.
                let omega_h = match self.oscillator.regime {
                    Regime::Over { omega_h, .. } => omega_h,
                    _ => 0.0,
                };
                let rate_ratio = if a0 > 0.0 { turn / a0 } else { f64::NEG_INFINITY };
                let peak_time = (rate_ratio > omega_h).then(|| {
                    if omega_h > 0.0 {
                        (omega_h / rate_ratio).atanh() / omega_h
                    } else {
                        1.0 / rate_ratio
                    }
                });
                let peak_velocity = peak_time.map_or(u, |t| u + e_at(t).0.max(0.0));
                SlipOutcome {
                    breakaway_force,
                    peak_time,
                    peak_velocity,
                    velocity_margin: 1.0,
                    stick: None,
                }
            }
        }
    }
}

/// The exact motion of a stiction design from rest with the spring relaxed.
///
/// After the first break-away at `F_e = F_s` every cycle is the same, so the
/// motion is stored as its opening (the first break-away and slip, which
/// differ when the damper force `c u` alone exceeds `F_s`) and its steady cycle.
#[derive(Debug, Clone, Copy)]
pub struct Motion {
    /// The constants of the closed form.
    pub model: StictionModel,
    /// Time of the first break-away (s): the freezing time.
    pub freezing_time: f64,
    /// The first slip, from the first break-away.
    pub first_slip: SlipOutcome,
    /// The slip of the steady cycle, from a break-away at `F_e = F_s`.
    pub steady_slip: SlipOutcome,
}

/// The steady stick-slip cycle, when there is one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyCycle {
    /// Time of the first break-away at `F_e = F_s` (s), where the cycles start.
    pub start: f64,
    /// Duration of the slip phase (s), break-away to stick.
    pub slip_time: f64,
    /// Duration of the stick phase (s), `(F_s − F_e)/(k u)` with `F_e` the
    /// applied force at the stick.
    pub sticking_time: f64,
}

impl SteadyCycle {
    /// Slip plus stick (s).
    pub fn period(&self) -> f64 {
        self.slip_time + self.sticking_time
    }
}

impl Motion {
    /// The exact motion of a stiction design; an error for a Stribeck or
    /// LuGre design, whose motion only the numerical engine gives (see
    /// [`crate::engine::method::Method`]).
    pub fn new(design: &Design) -> Result<Motion, InputError> {
        let law = design.friction().law();
        if law != FrictionLaw::Stiction {
            return Err(InputError::new(
                "friction.model",
                design.friction().model().name(),
                "\"stiction\" for the exact engine (simulate the others with their own engine)",
            ));
        }
        Ok(Motion::of_stiction_forces(design))
    }

    /// The exact motion under the design's static and kinetic forces alone,
    /// whatever its friction law: the engines use it for estimates (default
    /// durations, series sizes), never as a result of a Stribeck or LuGre design.
    pub(crate) fn of_stiction_forces(design: &Design) -> Self {
        let model = StictionModel::new(design);
        let initial_force = model.applied_force_at_rest(0.0);
        let freezing_time = model.stick_duration(initial_force);
        let breakaway_force = initial_force.max(model.static_force);
        let steady_slip = model.slip(model.static_force);
        let first_slip = if breakaway_force > model.static_force {
            model.slip(breakaway_force)
        } else {
            steady_slip
        };
        Motion {
            model,
            freezing_time,
            first_slip,
            steady_slip,
        }
    }

    /// The slip that follows a break-away with applied force `F_e`.
    pub(crate) fn slip_from(&self, breakaway_force: f64) -> &SlipOutcome {
        if breakaway_force == self.first_slip.breakaway_force {
            &self.first_slip
        } else {
            &self.steady_slip
        }
    }

    /// Time of the first break-away at exactly `F_e = F_s` (s), after which
    /// the motion repeats; `None` if the block never gets there.
    pub fn steady_start(&self) -> Option<f64> {
        if self.first_slip.breakaway_force == self.model.static_force {
            return Some(self.freezing_time);
        }
        let stick = self.first_slip.stick?;
        Some(self.freezing_time + stick.slip_duration + self.model.stick_duration(stick.applied_force))
    }

    /// The steady stick-slip cycle; `None` without stick-slip.
    pub fn steady_cycle(&self) -> Option<SteadyCycle> {
        let start = self.steady_start()?;
        let stick = self.steady_slip.stick?;
        Some(SteadyCycle {
            start,
            slip_time: stick.slip_duration,
            sticking_time: self.model.stick_duration(stick.applied_force),
        })
    }

    /// Number of stick phases that begin after the first break-away and before `until` (s).
    pub fn stick_count(&self, until: f64) -> u64 {
        let Some(first) = self.first_slip.stick else { return 0 };
        let opening = self.first_slip.breakaway_force > self.model.static_force;
        let first_stick_time = self.freezing_time + first.slip_duration;
        let mut count = u64::from(opening && first_stick_time < until);
        if let Some(cycle) = self.steady_cycle() {
            let first_steady_stick = cycle.start + cycle.slip_time;
            if first_steady_stick < until {
                let later = ((until - first_steady_stick) / cycle.period()).ceil() - 1.0;
                // Saturating: a duration of 1e300 s must not wrap the count to zero.
                count = count.saturating_add(1).saturating_add(later.max(0.0) as u64);
            }
        }
        count
    }

    /// The largest velocity of the whole motion (m/s).
    pub fn peak_velocity(&self) -> f64 {
        if self.steady_start().is_some() {
            self.first_slip.peak_velocity.max(self.steady_slip.peak_velocity)
        } else {
            self.first_slip.peak_velocity
        }
    }

    /// The default simulated time (s): five steady cycles after the first
    /// break-away, or 200 s after the last break-away without stick-slip.
    pub fn default_duration(&self) -> f64 {
        match (self.steady_cycle(), self.steady_start()) {
            (Some(cycle), _) => cycle.start + 5.0 * cycle.period(),
            (None, Some(start)) => start + 200.0,
            (None, None) => self.freezing_time + 200.0,
        }
    }
}

impl Motion {
    /// The metrics of this motion simulated until `duration` (s).
    pub fn metrics(&self, duration: f64) -> Metrics {
        let cycle = self.steady_cycle();
        let stick_slip = cycle.is_some();
        let zeta = self.model.damping_ratio();
        let amplitude = self.velocity_amplitude(duration);
        Metrics {
            freezing_time: self.freezing_time,
            sticking_time: Some(cycle.map_or(0.0, |c| c.sticking_time)),
            slip_time: cycle.map(|c| c.slip_time),
            period: cycle.map(|c| c.period()),
            frequency: cycle.map(|c| 1.0 / c.period()),
            peak_velocity: Some(self.peak_velocity()),
            stick_count: self.stick_count(duration),
            velocity_margin: self.steady_slip.velocity_margin,
            stick_slip,
            sliding_stability_margin: None,
            velocity_amplitude: amplitude,
            // The free oscillation after the last break-away decays exactly when ζ > 0.
            steady_sliding: Some(!stick_slip && zeta > 0.0),
            drive: None,
            undetermined: amplitude.is_none().then_some(Undetermined {
                duration,
                missing: Missing::VelocitySwing,
            }),
        }
    }

    /// The exact velocity amplitude of a stiction motion at `duration` (s): half
    /// the swing between the last two velocity extrema of the run.
    ///
    /// In stick-slip the velocity swings between rest and the steady peak. Without
    /// it, the block slides for ever after its last break-away, and `e = v − u`
    /// is the free oscillator: for ζ < 1 its extrema fall every half damped
    /// period `π/ω_d` after the first peak and alternate in sign, each `ρ =
    /// exp(−πζ/√(1−ζ²))` times the one before, so the last two within the run,
    /// numbers `K − 1` and `K`, give `e_peak ρ^(K−1) (1 + ρ)/2`. For ζ ≥ 1 there is
    /// no swing and the distance from steady sliding, `|e|` at the end, is given.
    fn velocity_amplitude(&self, duration: f64) -> Option<f64> {
        let model = &self.model;
        let u = model.drive_velocity();
        if self.steady_cycle().is_some() {
            return Some(0.5 * self.steady_slip.peak_velocity);
        }
        let (start, slip): (f64, &SlipOutcome) = match self.steady_start() {
            Some(start) => (start, &self.steady_slip),
            None => (self.freezing_time, &self.first_slip),
        };
        let tau = duration - start;
        let zeta = model.damping_ratio();
        if zeta >= 1.0 {
            let (e, _) = model.slip_state(slip.breakaway_force, tau.max(0.0));
            return Some(e.abs());
        }
        let peak_time = slip.peak_time?;
        let half_period = std::f64::consts::PI / (model.natural_frequency() * ((1.0 - zeta) * (1.0 + zeta)).sqrt());
        let extrema = ((tau - peak_time) / half_period).floor();
        if extrema.is_nan() || extrema < 1.0 {
            return None;
        }
        let log_shrink = -zeta * std::f64::consts::PI / ((1.0 - zeta) * (1.0 + zeta)).sqrt();
        let e_peak = slip.peak_velocity - u;
        Some(e_peak * ((extrema - 1.0) * log_shrink).exp() * 0.5 * (1.0 + log_shrink.exp()))
    }
}
