//! An independent simulation of a drive train, written from the equations in
//! the module docs of `stickslip::model::drive` and the friction laws of
//! `stickslip::model::friction`, sharing no code with the engine: classical
//! RK4 with a fixed step, and every switch (break-away, stick, the torque
//! reaching or leaving its limit) and every observation (velocity peaks,
//! LuGre's stuck threshold) located by bisection on the length of a re-taken
//! sub-step from the last step's start. The engine instead uses adaptive
//! tsit45/BDF with Brent's method on its dense output.

use stickslip::{DamperPlacement, Design};

/// The state `(θ_m, ω_m, ξ, x, v, z)`.
pub type Y = [f64; 6];

#[derive(Debug, Clone, Copy)]
enum Law {
    Stiction,
    Stribeck {
        velocity: f64,
        exponent: f64,
        viscous: f64,
    },
    Lugre {
        sigma0: f64,
        sigma1: f64,
        sigma2: f64,
        velocity: f64,
        stuck: f64,
    },
}

/// The drive train's constants, read from a design.
#[derive(Debug, Clone, Copy)]
pub struct Plant {
    m: f64,
    k: f64,
    c_drive: f64,
    c_ground: f64,
    u: f64,
    inertia: f64,
    kp: f64,
    ki: f64,
    limit: Option<f64>,
    fc: f64,
    fs: f64,
    law: Law,
}

/// What the load does: stuck, slipping against `sign`, or LuGre's smooth motion.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Load {
    Stuck,
    Slip(f64),
    Smooth,
}

/// The motor torque: the PI demand, or held at `sign · τ_max` with the integrator frozen.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Torque {
    Free,
    Held(f64),
}

/// One sample of the reference run.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t: f64,
    pub y: Y,
    /// The motor torque after its limit.
    pub torque: f64,
}

/// What the reference saw.
#[derive(Debug, Clone, Default)]
pub struct Reference {
    pub breakaways: Vec<f64>,
    pub sticks: Vec<f64>,
    /// Load-velocity maxima while moving: (t, v).
    pub peaks: Vec<(f64, f64)>,
    pub max_velocity: f64,
    pub samples: Vec<Sample>,
}

impl Reference {
    /// The break-away before each slip peak (`v > u`) and the first stick after it, as
    /// `engine::metrics` defines the cycle.
    fn slips(&self, u: f64) -> Vec<(f64, Option<f64>)> {
        self.peaks
            .iter()
            .filter(|p| p.1 > u)
            .filter_map(|&(p, _)| {
                let b = self.breakaways.iter().copied().rfind(|&b| b < p)?;
                Some((b, self.sticks.iter().copied().find(|&s| s > p)))
            })
            .fold(Vec::new(), |mut slips, slip| {
                // Several peaks above u in one slip make one slip.
                if slips.last() != Some(&slip) {
                    slips.push(slip);
                }
                slips
            })
    }

    /// The first break-away of a slip (s).
    pub fn freezing_time(&self, u: f64) -> f64 {
        self.slips(u).first().map_or(self.breakaways[0], |s| s.0)
    }

    /// (sticking time, slip time) of the last complete cycle.
    pub fn last_cycle(&self, u: f64) -> Option<(f64, f64)> {
        self.slips(u).windows(2).rev().find_map(|w| {
            let stick = w[0].1?;
            let (next_break, next_stick) = w[1];
            Some((next_break - stick, next_stick? - next_break))
        })
    }

    /// The largest load velocity seen.
    pub fn peak_velocity(&self) -> f64 {
        self.peaks.iter().map(|p| p.1).fold(self.max_velocity, f64::max)
    }
}

impl Plant {
    pub fn of(design: &Design) -> Plant {
        let motor = design.drive().motor().expect("a motor drive");
        let (c_drive, c_ground) = match design.damper() {
            DamperPlacement::Drive => (design.damping(), 0.0),
            DamperPlacement::Ground => (0.0, design.damping()),
        };
        let friction = design.friction();
        let law = match friction.law() {
            stickslip::model::friction::FrictionLaw::Stiction => Law::Stiction,
            stickslip::model::friction::FrictionLaw::Stribeck {
                velocity,
                exponent,
                viscous,
            } => Law::Stribeck {
                velocity,
                exponent,
                viscous,
            },
            stickslip::model::friction::FrictionLaw::Lugre {
                sigma0,
                sigma1,
                sigma2,
                stribeck_velocity,
                stuck_velocity,
            } => Law::Lugre {
                sigma0,
                sigma1,
                sigma2,
                velocity: stribeck_velocity,
                stuck: stuck_velocity,
            },
        };
        Plant {
            m: design.mass(),
            k: design.stiffness(),
            c_drive,
            c_ground,
            u: design.drive_velocity(),
            inertia: motor.inertia,
            kp: motor.kp,
            ki: motor.ki,
            limit: motor.torque_limit,
            fc: friction.kinetic_force(),
            fs: friction.static_force(),
            law,
        }
    }

    fn shaft(&self, y: &Y) -> f64 {
        self.k * (y[0] - y[3]) + self.c_drive * (y[1] - y[4])
    }

    fn demand(&self, y: &Y) -> f64 {
        self.kp * (self.u - y[1]) + self.ki * y[2]
    }

    fn torque(&self, torque: Torque, y: &Y) -> f64 {
        match (torque, self.limit) {
            (Torque::Held(sign), Some(limit)) => sign * limit,
            _ => self.demand(y),
        }
    }

    /// LuGre's `g(v)`, bristle rate `ż` and friction force.
    fn bristles(&self, y: &Y) -> (f64, f64) {
        let Law::Lugre {
            sigma0,
            sigma1,
            sigma2,
            velocity,
            ..
        } = self.law
        else {
            unreachable!("bristles of a law without them")
        };
        let v = y[4];
        let g = self.fc + (self.fs - self.fc) * (-(v / velocity) * (v / velocity)).exp();
        let z_rate = v - sigma0 * v.abs() * y[5] / g;
        (z_rate, sigma0 * y[5] + sigma1 * z_rate + sigma2 * v)
    }

    /// The sliding friction against `sign` at velocity `v` (viscous terms follow `v`).
    fn sliding(&self, sign: f64, v: f64) -> f64 {
        match self.law {
            Law::Stiction => sign * self.fc,
            Law::Stribeck {
                velocity,
                exponent,
                viscous,
            } => sign * (self.fc + (self.fs - self.fc) * (-(v.abs() / velocity).powf(exponent)).exp()) + viscous * v,
            Law::Lugre { .. } => unreachable!("LuGre slides through its bristles"),
        }
    }

    fn rates(&self, (load, torque): (Load, Torque), y: &Y) -> Y {
        let shaft = self.shaft(y);
        let motor = (self.torque(torque, y) - shaft) / self.inertia;
        let integrator = if torque == Torque::Free { self.u - y[1] } else { 0.0 };
        let (dx, dv, dz) = match load {
            Load::Stuck => (0.0, 0.0, 0.0),
            Load::Slip(sign) => (
                y[4],
                (shaft - self.c_ground * y[4] - self.sliding(sign, y[4])) / self.m,
                0.0,
            ),
            Load::Smooth => {
                let (z_rate, force) = self.bristles(y);
                (y[4], (shaft - self.c_ground * y[4] - force) / self.m, z_rate)
            }
        };
        [y[1], motor, integrator, dx, dv, dz]
    }

    fn rk4(&self, modes: (Load, Torque), y: &Y, h: f64) -> Y {
        let add = |a: &Y, b: &Y, s: f64| -> Y { std::array::from_fn(|i| a[i] + s * b[i]) };
        let k1 = self.rates(modes, y);
        let k2 = self.rates(modes, &add(y, &k1, 0.5 * h));
        let k3 = self.rates(modes, &add(y, &k2, 0.5 * h));
        let k4 = self.rates(modes, &add(y, &k3, h));
        std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }

    /// The switches watched in `modes`: functions that end the phase when they rise through 0.
    fn switches(&self, (load, torque): (Load, Torque)) -> Vec<Switch> {
        let mut list = Vec::new();
        match load {
            Load::Stuck => list.extend([Switch::BreakAway(1.0), Switch::BreakAway(-1.0)]),
            Load::Slip(sign) => list.push(Switch::Stick(sign)),
            Load::Smooth => {}
        }
        if self.limit.is_some() {
            match torque {
                Torque::Free => list.extend([Switch::Saturate(1.0), Switch::Saturate(-1.0)]),
                Torque::Held(sign) => list.push(Switch::Release(sign)),
            }
        }
        list
    }

    fn switch_value(&self, switch: Switch, y: &Y) -> f64 {
        let limit = self.limit.unwrap_or(f64::INFINITY);
        match switch {
            Switch::BreakAway(sign) => sign * self.shaft(y) - self.fs,
            Switch::Stick(sign) => -sign * y[4],
            Switch::Saturate(sign) => sign * self.demand(y) - limit,
            Switch::Release(sign) => limit - sign * self.demand(y),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Switch {
    BreakAway(f64),
    Stick(f64),
    Saturate(f64),
    Release(f64),
}

/// The sub-step length in `(0, h]` where `f(sub-step)` first reaches 0 from below
/// (`f(0) < 0 ≤ f(h)`), by bisection to the last bit.
fn bisect(f: impl Fn(f64) -> f64, h: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, h);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid) >= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Simulate `design` (a motor drive) from rest until `duration` with RK4 step `h`,
/// sampling every `sample_step` if given.
pub fn simulate(design: &Design, h: f64, duration: f64, sample_step: Option<f64>) -> Reference {
    let plant = Plant::of(design);
    let lugre = matches!(plant.law, Law::Lugre { .. });
    // At rest the demand is k_p u: a torque limit below it holds from the first instant.
    let start_torque = match plant.limit {
        Some(limit) if plant.demand(&[0.0; 6]) > limit => Torque::Held(1.0),
        _ => Torque::Free,
    };
    let mut modes = (if lugre { Load::Smooth } else { Load::Stuck }, start_torque);
    let mut out = Reference::default();
    let mut y: Y = [0.0; 6];
    // Time is the phase's start plus whole steps: summing h millions of times drifts.
    let (mut epoch, mut steps) = (0.0f64, 0u64);
    let mut t = 0.0;
    let mut next_sample = 0u64;
    let mut sample = |out: &mut Reference, to: f64, inclusive: bool, from: (f64, Y), modes: (Load, Torque)| {
        let Some(step) = sample_step else { return };
        loop {
            let ts = next_sample as f64 * step;
            if ts > to || (!inclusive && ts == to) {
                break;
            }
            let ys = if ts == from.0 {
                from.1
            } else {
                plant.rk4(modes, &from.1, ts - from.0)
            };
            out.samples.push(Sample {
                t: ts,
                y: ys,
                torque: plant.torque(modes.1, &ys),
            });
            next_sample += 1;
        }
    };
    while t < duration {
        let end = (epoch + (steps + 1) as f64 * h).min(duration);
        let step = end - t;
        let y_end = plant.rk4(modes, &y, step);
        // The earliest switch in the step.
        let switch = plant
            .switches(modes)
            .into_iter()
            .filter(|&s| plant.switch_value(s, &y) < 0.0 && plant.switch_value(s, &y_end) >= 0.0)
            .map(|s| (bisect(|d| plant.switch_value(s, &plant.rk4(modes, &y, d)), step), s))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let length = switch.map_or(step, |s| s.0);
        let y_new = if switch.is_some() {
            plant.rk4(modes, &y, length)
        } else {
            y_end
        };
        observe(&plant, modes, &y, length, t, &mut out);
        sample(&mut out, t + length, switch.is_none() && end >= duration, (t, y), modes);
        t += length;
        y = y_new;
        out.max_velocity = out.max_velocity.max(y[4]);
        match switch {
            None => steps += 1,
            Some((_, s)) => {
                (epoch, steps) = (t, 0);
                modes = next_modes(&plant, modes, s, &mut y, t, &mut out);
            }
        }
    }
    if sample_step.is_some() {
        sample(&mut out, duration, true, (t, y), modes);
    }
    out
}

/// The velocity peaks and (LuGre) stuck-threshold crossings within the sub-step
/// `[t, t + length]` from `y`.
fn observe(plant: &Plant, modes: (Load, Torque), y: &Y, length: f64, t: f64, out: &mut Reference) {
    if modes.0 == Load::Stuck {
        return;
    }
    let at = |d: f64| plant.rk4(modes, y, d);
    let acceleration = |state: &Y| plant.rates(modes, state)[4];
    let end = at(length);
    if acceleration(y) > 0.0 && acceleration(&end) <= 0.0 {
        let d = bisect(|d| -acceleration(&at(d)), length);
        out.peaks.push((t + d, at(d)[4]));
    }
    if let Law::Lugre { stuck, .. } = plant.law {
        let (before, after) = (y[4].abs() - stuck, end[4].abs() - stuck);
        if before < 0.0 && after >= 0.0 {
            out.breakaways.push(t + bisect(|d| at(d)[4].abs() - stuck, length));
        } else if before >= 0.0 && after < 0.0 {
            out.sticks.push(t + bisect(|d| stuck - at(d)[4].abs(), length));
        }
    }
}

/// The modes after switch `s` at time `t`, state `y` (a stick sets `v = 0`).
fn next_modes(
    plant: &Plant,
    (load, torque): (Load, Torque),
    s: Switch,
    y: &mut Y,
    t: f64,
    out: &mut Reference,
) -> (Load, Torque) {
    match s {
        Switch::BreakAway(sign) => {
            out.breakaways.push(t);
            (Load::Slip(sign), torque)
        }
        Switch::Stick(_) => {
            y[4] = 0.0;
            let shaft = plant.shaft(y);
            if shaft.abs() < plant.fs {
                out.sticks.push(t);
                (Load::Stuck, torque)
            } else {
                (Load::Slip(shaft.signum()), torque)
            }
        }
        Switch::Saturate(sign) => (load, Torque::Held(sign)),
        Switch::Release(_) => (load, Torque::Free),
    }
}

/// The load's speed, every `sample_step` until `duration`, after a disturbance
/// of steady sliding at `u` (stiction or Stribeck, an integral gain): the load
/// starts at `u (1 + disturbance)`, everything else at its steady value, and
/// slides forward throughout.
pub fn disturbed_slide(design: &Design, disturbance: f64, h: f64, duration: f64, sample_step: f64) -> Vec<(f64, f64)> {
    let plant = Plant::of(design);
    assert!(plant.ki > 0.0 && !matches!(plant.law, Law::Lugre { .. }));
    let u = plant.u;
    // At steady sliding the shaft carries the friction and the ground damper, and so does the motor.
    let load = plant.sliding(1.0, u) + plant.c_ground * u;
    let mut y: Y = [load / plant.k, u, load / plant.ki, 0.0, u * (1.0 + disturbance), 0.0];
    let modes = (Load::Slip(1.0), Torque::Free);
    let per_sample = (sample_step / h).round() as u64;
    let mut out = vec![(0.0, y[4])];
    for n in 1..=(duration / h).round() as u64 {
        y = plant.rk4(modes, &y, h);
        assert!(y[4] > 0.0, "the disturbance grew until the load stopped");
        if n % per_sample == 0 {
            out.push((n as f64 * h, y[4]));
        }
    }
    out
}

/// The velocity margin's continuation (stiction or Stribeck, no torque limit):
/// from rest until the first break-away, then sliding forward for ever as if
/// the load could not stick; the least load velocity after its first velocity
/// peak, within `duration`. Fixed steps `h`, the break-away and the extrema
/// bisected.
pub fn forward_least_velocity(design: &Design, h: f64, duration: f64) -> f64 {
    let plant = Plant::of(design);
    assert!(plant.limit.is_none() && !matches!(plant.law, Law::Lugre { .. }));
    let mut modes = (Load::Stuck, Torque::Free);
    let (mut y, mut t): (Y, f64) = ([0.0; 6], 0.0);
    let (mut epoch, mut steps) = (0.0f64, 0u64);
    let mut out = Reference::default();
    let mut least = f64::INFINITY;
    while t < duration {
        let end = (epoch + (steps + 1) as f64 * h).min(duration);
        let step = end - t;
        let y_end = plant.rk4(modes, &y, step);
        if modes.0 == Load::Stuck {
            let value = |s: Switch, y: &Y| plant.switch_value(s, y);
            let away = [Switch::BreakAway(1.0), Switch::BreakAway(-1.0)]
                .into_iter()
                .find(|&s| value(s, &y) < 0.0 && value(s, &y_end) >= 0.0);
            if let Some(s) = away {
                let length = bisect(|d| value(s, &plant.rk4(modes, &y, d)), step);
                y = plant.rk4(modes, &y, length);
                t += length;
                (epoch, steps) = (t, 0);
                modes = (Load::Slip(1.0), Torque::Free);
                continue;
            }
        } else {
            // The troughs between the steps, and the steps' own velocities.
            observe(&plant, modes, &y, step, t, &mut out);
            if !out.peaks.is_empty() {
                let acceleration = |state: &Y| plant.rates(modes, state)[4];
                if acceleration(&y) < 0.0 && acceleration(&y_end) >= 0.0 {
                    let d = bisect(|d| acceleration(&plant.rk4(modes, &y, d)), step);
                    least = least.min(plant.rk4(modes, &y, d)[4]);
                }
                least = least.min(y_end[4]);
            }
        }
        y = y_end;
        t = end;
        steps += 1;
    }
    least
}
