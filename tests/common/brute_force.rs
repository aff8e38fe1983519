//! A brute-force step-and-check simulation of the stiction model, written
//! independently of the exact engine: fixed-step RK4 while sliding, the
//! applied force checked against `F_s` while stuck, and a crossing of `v = 0`
//! located by re-stepping from the last state (secant on the sub-step length).
//! It knows nothing of the closed form.

use stickslip::{DamperPlacement, Design};

#[derive(Debug, Clone, Default)]
pub struct BruteForce {
    /// Break-away instants (s).
    pub breakaways: Vec<f64>,
    /// Stick instants (s).
    pub sticks: Vec<f64>,
    /// Largest velocity seen (m/s).
    pub peak_velocity: f64,
    /// Steps taken.
    pub steps: u64,
}

impl BruteForce {
    pub fn freezing_time(&self) -> Option<f64> {
        self.breakaways.first().copied()
    }
    /// (slip, stick) of the last complete cycle.
    pub fn last_cycle(&self) -> Option<(f64, f64)> {
        let n = self.sticks.len();
        if n < 2 || self.breakaways.len() < n {
            return None;
        }
        let stick_start = self.sticks[n - 2];
        let next_break = self.breakaways[n - 1];
        let slip_start = self.breakaways[n - 2];
        Some((stick_start - slip_start, next_break - stick_start))
    }
}

struct Model {
    m: f64,
    k: f64,
    c: f64,
    u: f64,
    fc: f64,
    fs: f64,
    drive: bool,
}

impl Model {
    fn acceleration(&self, t: f64, x: f64, v: f64) -> f64 {
        let spring = self.k * (self.u * t - x);
        let damper = if self.drive { self.c * (self.u - v) } else { -self.c * v };
        (spring + damper - self.fc) / self.m
    }
    fn applied_at_rest(&self, t: f64, x: f64) -> f64 {
        self.k * (self.u * t - x) + if self.drive { self.c * self.u } else { 0.0 }
    }
    fn rk4(&self, t: f64, x: f64, v: f64, h: f64) -> (f64, f64) {
        let a1 = self.acceleration(t, x, v);
        let (x2, v2) = (x + 0.5 * h * v, v + 0.5 * h * a1);
        let a2 = self.acceleration(t + 0.5 * h, x2, v2);
        let (x3, v3) = (x + 0.5 * h * v2, v + 0.5 * h * a2);
        let a3 = self.acceleration(t + 0.5 * h, x3, v3);
        let (x4, v4) = (x + h * v3, v + h * a3);
        let a4 = self.acceleration(t + h, x4, v4);
        (
            x + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4),
            v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
        )
    }
}

/// Time counted in whole steps since the last event: summing `t += h` ten
/// million times drifts the clock, and with it the driver's position.
struct Clock {
    epoch: f64,
    steps: u64,
    h: f64,
}

impl Clock {
    fn tick(&mut self) -> f64 {
        self.steps += 1;
        self.epoch + self.steps as f64 * self.h
    }
    fn restart(&mut self, at: f64) -> f64 {
        self.epoch = at;
        self.steps = 0;
        at
    }
}

/// Simulate `design` with step `h` (s) until `duration` (s).
pub fn simulate(design: &Design, h: f64, duration: f64) -> BruteForce {
    let friction = design.friction();
    let model = Model {
        m: design.mass(),
        k: design.stiffness(),
        c: design.damping(),
        u: design.drive_velocity(),
        fc: friction.kinetic_force(),
        fs: friction.static_force(),
        drive: design.damper() == DamperPlacement::Drive,
    };
    let mut out = BruteForce::default();
    let (mut t, mut x, mut v) = (0.0f64, 0.0f64, 0.0f64);
    let mut clock = Clock {
        epoch: 0.0,
        steps: 0,
        h,
    };
    let mut stuck = true;
    while t < duration {
        out.steps += 1;
        if stuck {
            let f_now = model.applied_at_rest(t, x);
            if f_now >= model.fs {
                out.breakaways.push(t);
                stuck = false;
                continue;
            }
            let f_next = model.applied_at_rest(t + h, x);
            if f_next >= model.fs {
                // The applied force is linear in t while stuck.
                let event = t + h * (model.fs - f_now) / (f_next - f_now);
                t = clock.restart(event);
                out.breakaways.push(t);
                stuck = false;
            } else {
                t = clock.tick();
            }
            continue;
        }
        let (x_next, v_next) = model.rk4(t, x, v, h);
        if v_next <= 0.0 && v > 0.0 {
            // Re-step from (t, x, v) with a shorter step until v = 0 (secant).
            let (mut lo, mut v_lo) = (0.0, v);
            let (mut hi, mut v_hi) = (h, v_next);
            let mut sub = (x_next, v_next, h);
            for _ in 0..60 {
                let s = lo + (hi - lo) * v_lo / (v_lo - v_hi);
                let (xs, vs) = model.rk4(t, x, v, s);
                sub = (xs, vs, s);
                if vs.abs() < 1e-15 || (hi - lo) < 1e-15 {
                    break;
                }
                if vs > 0.0 {
                    (lo, v_lo) = (s, vs);
                } else {
                    (hi, v_hi) = (s, vs);
                }
            }
            t = clock.restart(t + sub.2);
            x = sub.0;
            v = 0.0;
            out.sticks.push(t);
            // Stick only if friction can hold the block; otherwise slide on.
            stuck = model.applied_at_rest(t, x) < model.fs;
            if !stuck {
                out.breakaways.push(t);
            }
            continue;
        }
        t = clock.tick();
        x = x_next;
        v = v_next;
        out.peak_velocity = out.peak_velocity.max(v);
    }
    out
}
