//! The time history of a motion: its phases, its state at any instant, and
//! samples on a time grid that contains every event instant.

use serde::Serialize;

use crate::engine::exact::Motion;

/// Whether the block is stuck or sliding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// At rest on the surface (`v = 0`; LuGre: `|v|` below `stuck_velocity`).
    Stick,
    /// Sliding.
    Slip,
}

impl Mode {
    /// Its name in output (`stick`, `slip`).
    pub fn name(self) -> &'static str {
        match self {
            Mode::Stick => "stick",
            Mode::Slip => "slip",
        }
    }
}

/// One stick or slip phase, `[start, end)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    /// Stuck or sliding.
    pub mode: Mode,
    /// Start time (s).
    pub start: f64,
    /// End time (s); infinite for a slip that never ends.
    pub end: f64,
    /// Applied force `F_e` at the start (N): it sets the break-away acceleration of a slip
    /// and the force ramp of a stick.
    pub start_force: f64,
    /// Block position at the start (m).
    pub start_position: f64,
}

/// The state of the block at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct State {
    /// Time (s).
    pub t: f64,
    /// Block position `x` (m).
    pub x: f64,
    /// Block velocity `v` (m/s).
    pub v: f64,
    /// Friction force on the block (N), positive against forward motion; while
    /// stuck it balances the applied force.
    pub friction_force: f64,
    /// Stuck or sliding at this instant.
    pub mode: Mode,
    /// The motor at this instant, for a motor drive ([`crate::model::drive`]); `None` for the ideal drive.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor: Option<MotorState>,
}

/// The motor of a drive train at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MotorState {
    /// Motor angle `θ_m` (m; rad in rotary units): the far end of the spring.
    pub angle: f64,
    /// Motor speed `ω_m` (m/s; rad/s in rotary units).
    pub speed: f64,
    /// Motor torque `τ` (N; N·m in rotary units), after its limit.
    pub torque: f64,
}

impl Motion {
    /// The phases of the motion that begin before `until` (s), in order.
    pub fn phases(&self, until: f64) -> impl Iterator<Item = Phase> + '_ {
        let model = self.model;
        let first = Phase {
            mode: Mode::Stick,
            start: 0.0,
            end: self.freezing_time,
            start_force: model.applied_force_at_rest(0.0),
            start_position: 0.0,
        };
        std::iter::successors(Some(first), move |phase: &Phase| {
            if !phase.end.is_finite() {
                return None;
            }
            let u = model.drive_velocity();
            let next = match phase.mode {
                Mode::Stick => {
                    let breakaway_force = phase.start_force.max(model.static_force());
                    Phase {
                        mode: Mode::Slip,
                        start: phase.end,
                        end: self
                            .slip_from(breakaway_force)
                            .stick
                            .map_or(f64::INFINITY, |s| phase.end + s.slip_duration),
                        start_force: breakaway_force,
                        start_position: phase.start_position,
                    }
                }
                Mode::Slip => {
                    // A slip with a finite end always ends in a stick.
                    let force = self
                        .slip_from(phase.start_force)
                        .stick
                        .map_or(model.kinetic_force(), |s| s.applied_force);
                    let (e, e_rate) = model.slip_state(phase.start_force, phase.end - phase.start);
                    Phase {
                        mode: Mode::Stick,
                        start: phase.end,
                        end: phase.end + model.stick_duration(force),
                        start_force: force,
                        start_position: u * phase.end - model.slip_stretch(e, e_rate),
                    }
                }
            };
            Some(next)
        })
        .take_while(move |phase| phase.start < until)
    }

    /// The state during `phase` at time `t` (s).
    pub fn state_in(&self, phase: &Phase, t: f64) -> State {
        let model = &self.model;
        let u = model.drive_velocity();
        match phase.mode {
            Mode::Stick => State {
                t,
                x: phase.start_position,
                v: 0.0,
                // Stuck friction balances the applied force and cannot exceed F_s;
                // the min only removes rounding of `t − start` over very short sticks.
                friction_force: (phase.start_force + model.force_rate() * (t - phase.start)).min(model.static_force()),
                mode: Mode::Stick,
                motor: None,
            },
            Mode::Slip => {
                let (e, e_rate) = model.slip_state(phase.start_force, t - phase.start);
                State {
                    t,
                    x: u * t - model.slip_stretch(e, e_rate),
                    v: u + e,
                    friction_force: model.kinetic_force(),
                    mode: Mode::Slip,
                    motor: None,
                }
            }
        }
    }

    /// Samples every `step` seconds on `[0, duration]`, with every event instant
    /// (break-away, stick) inserted, in time order. At an event instant the
    /// state of the phase that starts there is given; phases of zero length
    /// (a break-away at t = 0) are passed over.
    pub fn sample(&self, duration: f64, step: f64) -> Vec<State> {
        let grid_points = (duration / step).floor() as u64;
        let mut samples = Vec::with_capacity(grid_points as usize + 2);
        let mut next_grid = 0u64;
        let mut last_phase = None;
        for phase in self.phases(duration).filter(|p| p.end > p.start) {
            samples.push(self.state_in(&phase, phase.start));
            let end = phase.end.min(duration);
            while next_grid <= grid_points {
                let t = next_grid as f64 * step;
                // A grid point at the phase's end is the next phase's start.
                if t > end || (t == end && phase.end <= duration) {
                    break;
                }
                if t > phase.start {
                    samples.push(self.state_in(&phase, t));
                }
                next_grid += 1;
            }
            last_phase = Some(phase);
        }
        if let (Some(phase), Some(last)) = (last_phase, samples.last()) {
            if last.t < duration {
                samples.push(self.state_in(&phase, duration));
            }
        }
        samples
    }
}
