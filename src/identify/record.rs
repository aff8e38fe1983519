//! Identification from a measured time record.
//!
//! **The model of the record.** After the first break-away at `F_e = F_s`
//! every stick-slip cycle is the same (see `engine::exact`), so a record taken
//! anywhere in a steady run is the steady cycle repeated. The fitted signals
//! are functions of the spring stretch `s = y − x` over that cycle, where
//! `y = y₀ + u t` is the driver and `x` the block:
//! - spring force `k s`;
//! - position `x = c + u t − s`, and drive position `y = c + u t`, with one
//!   offset `c` (the sensors' common zero) solved in closed form at every
//!   evaluation (variable projection);
//! - with a motor drive the far end of the spring is the motor's angle `θ_m`:
//!   `s = θ_m − x`, and the drive position is `c + u t + d` with the motor's lead
//!   `d = θ_m − u t` (and the position that less `s`), carried in the template
//!   beside `s`. The lead repeats each steady cycle, or drifts by the loop's steady
//!   error without an integral term; a motor whose speed (and integrator) differ
//!   between the cycle's two ends has not settled, and no record is matched there;
//! - the model's time at a record time `t` is `t_b + ((t − θ) mod T)`, where
//!   `t_b` is the model's first steady break-away and `T` its period: the time
//!   offset `θ` (the record time of a break-away) is fitted with the parameters.
//!
//! With `position` alone the record must start from rest with the spring
//! relaxed and the drive starting at `t = 0`: model and record then share
//! their time, opening included, and there is no `θ`.
//!
//! The stretch over a cycle is sampled from the engine (the exact closed form for
//! stiction, the numerical engine for Stribeck and LuGre, the drive-train engine
//! for a motor, through `engine::method::Method`) with every event
//! instant as a node, and interpolated by cubic Hermite polynomials in `(s, ṡ)`,
//! so no segment straddles a stick or a break-away.
//!
//! **The fit.** Each signal's residuals are divided by its noise level, first
//! estimated from the record's second differences and then from the fit's own
//! residual (a second round refits when it changed by more than 20 %). Starting
//! values come from the record's features: the break-away force is the spring
//! force's mean peak, the kinetic force the mid-level of peaks and troughs, the
//! damping the one whose period is the measured period, the phase by a scan over
//! one period; the problem's own values are kept when they fit better. The fit
//! (Levenberg–Marquardt, `numerics::least_squares`) runs first over the first
//! two cycles, then over the whole window. A parameter the data do not determine
//! shows as an ill-conditioned Jacobian: condition number of its unit-column form
//! above [`MAX_CONDITION`].

use crate::engine::driven::{self, Drive, Interpolation};
use crate::engine::exact::Motion;
use crate::engine::method::{Engine, Method, SimulationSpec};
use crate::engine::numerical::EventKind;
use crate::engine::trajectory::{Mode, Phase};
use crate::error::{Error, InputError};
use crate::identify::answer::{metrics_of, statistics, FitStatus, Identification, SignalResidual};
use crate::identify::parameters::{Parameters, DEFAULT_FIT};
use crate::model::design::Design;
use crate::numerics::least_squares::{self, Residuals, Setup};
use crate::problem::measurement::{DriveInput, MeasuredDrive, SignalKind, TimeRecord, MIN_SAMPLES};
use crate::problem::spec::ProblemSpec;

/// Largest condition number of the unit-column Jacobian at which every fitted
/// parameter counts as determined by the data.
pub const MAX_CONDITION: f64 = 1e8;

/// Template nodes per natural oscillation `2π/ω` while sliding.
const NODES_PER_OSCILLATION: f64 = 1000.0;

/// Most template nodes of a slip phase (exact engine) or a run (numerical), so that
/// an extreme trial design of the fit costs bounded time and memory.
const MAX_NODES: f64 = 50_000.0;

/// Phases of the time-offset scan over one period.
const PHASE_SCAN: usize = 128;

/// Largest rms residual of a signal, in multiples of its noise level, that counts as a fit.
/// With thousands of samples a right model's residual is its noise to a few per cent,
/// while a wrong model's (another friction law, a wrong fixed value) is 30 % above it.
pub(crate) const RESIDUAL_TO_NOISE: f64 = 1.25;

/// Largest rms residual of a clean signal that counts as a fit, as a fraction of its range
/// (the numerical engine's own tolerance and the template's interpolation).
pub(crate) const RESIDUAL_FLOOR: f64 = 1e-3;

/// Multiples of a numerical model's damping-like start that are tried as starts too.
const DAMPING_FACTORS: [f64; 4] = [0.5, 0.7, 1.4, 2.0];

/// Most samples of a record a fit uses: a minute at 10 kHz.
pub const MAX_SAMPLES: usize = 600_000;

/// Most samples the time-offset scan evaluates.
const SCAN_SAMPLES: usize = 1000;

/// Multiples of the engine's tolerance (`rtol` of the value, `atol` of its scale)
/// by which a motor's speed and lead may differ between the two ends of the steady
/// cycle: the error a run accumulates over its cycles, with the transient gone.
const SETTLED_TOLERANCE: f64 = 1e3;

/// The stretch `s = y − x` of a simulated motion and the motor's lead `d = y − u t`
/// (zero for the ideal drive), sampled with every event as a node.
#[derive(Debug, Clone)]
struct Template {
    t: Vec<f64>,
    s: Vec<f64>,
    rate: Vec<f64>,
    lead: Vec<f64>,
    lead_rate: Vec<f64>,
    /// How far the lead moves in one steady cycle: zero but for a motor without an
    /// integral term, whose mean speed falls short of `u` by its steady error.
    drift: f64,
    /// Model time of the first steady break-away (s).
    cycle_start: f64,
    /// Period of the steady cycle (s).
    period: f64,
}

/// The stretch, its rate and the lead at one model time.
#[derive(Debug, Clone, Copy)]
struct Point {
    s: f64,
    rate: f64,
    lead: f64,
}

impl Template {
    /// The template of `design`, from rest (`from_rest`) or over the steady cycle
    /// only; `None` when the motion has no steady stick-slip cycle. A motor whose own
    /// transient has not settled by the end of its run is an error that says so.
    fn of(design: &Design, method: &Method, from_rest: bool) -> Result<Option<Template>, Error> {
        let u = design.drive_velocity();
        let mut template = Template {
            t: Vec::new(),
            s: Vec::new(),
            rate: Vec::new(),
            lead: Vec::new(),
            lead_rate: Vec::new(),
            drift: 0.0,
            cycle_start: 0.0,
            period: 0.0,
        };
        match method.engine() {
            Engine::Exact => {
                let motion = Motion::new(design)?;
                let Some(cycle) = motion.steady_cycle() else {
                    return Ok(None);
                };
                let (start, period) = (cycle.start, cycle.period());
                let from = if from_rest { 0.0 } else { start };
                let to = start + period;
                let oscillation = std::f64::consts::TAU / design.natural_frequency();
                for phase in motion.phases(to) {
                    let (a, b) = (phase.start.max(from), phase.end.min(to));
                    if b <= a {
                        continue;
                    }
                    // While stuck the stretch grows linearly, which one cubic holds exactly.
                    let pieces = match phase.mode {
                        Mode::Stick => 1,
                        Mode::Slip => ((b - a) / oscillation * NODES_PER_OSCILLATION)
                            .ceil()
                            .clamp(1.0, MAX_NODES) as usize,
                    };
                    for i in 0..=pieces {
                        let t = if i == pieces {
                            b
                        } else {
                            a + (b - a) * i as f64 / pieces as f64
                        };
                        template.push_state(&motion, &phase, t, u);
                    }
                }
                template.cycle_start = start;
                template.period = period;
            }
            Engine::Numerical => {
                design.check_time_scales()?;
                let estimate = Motion::of_stiction_forces(design);
                if estimate.steady_cycle().is_none() {
                    return Ok(None);
                }
                let duration = method.default_duration(design);
                let step =
                    (std::f64::consts::TAU / fastest_rate(design) / NODES_PER_OSCILLATION).max(duration / MAX_NODES);
                let run = method.numerical_run(design, duration, Some(step))?;
                let breakaways: Vec<f64> = run
                    .events
                    .iter()
                    .filter(|e| e.kind == EventKind::BreakAway)
                    .map(|e| e.t)
                    .collect();
                // The first break-away ends the opening; the last two bound a cycle that
                // has settled.
                if breakaways.len() < 3 {
                    return Ok(None);
                }
                let (start, end) = (breakaways[breakaways.len() - 2], breakaways[breakaways.len() - 1]);
                let from = if from_rest { 0.0 } else { start };
                for state in run.samples.iter().filter(|s| s.t >= from && s.t <= end) {
                    // The far end of the spring: the motor's angle, or the ideal drive's u t.
                    let (far, far_speed) = state.motor.map_or((u * state.t, u), |m| (m.angle, m.speed));
                    template.push(
                        state.t,
                        Point {
                            s: far - state.x,
                            rate: far_speed - state.v,
                            lead: far - u * state.t,
                        },
                        far_speed - u,
                    );
                }
                template.cycle_start = start;
                template.period = end - start;
                if let Some(motor) = design.drive().motor() {
                    template.drift = template.settled_drift(design, motor.ki, method)?;
                }
            }
        }
        Ok((template.t.len() >= 2 && template.period > 0.0).then_some(template))
    }

    fn push_state(&mut self, motion: &Motion, phase: &Phase, t: f64, u: f64) {
        let state = motion.state_in(phase, t);
        self.push(
            t,
            Point {
                s: u * t - state.x,
                rate: u - state.v,
                lead: 0.0,
            },
            0.0,
        );
    }

    fn push(&mut self, t: f64, point: Point, lead_rate: f64) {
        if self.t.last().is_some_and(|&last| t <= last) {
            return;
        }
        self.t.push(t);
        self.s.push(point.s);
        self.rate.push(point.rate);
        self.lead.push(point.lead);
        self.lead_rate.push(lead_rate);
    }

    /// The lead's drift over the steady cycle, once the motor's transient has settled:
    /// its speed, and with an integral term its lead (the integrator's state), the
    /// same at both ends of the cycle to the engine's tolerance. An error otherwise:
    /// the run's last cycle is not yet the steady one a record would show.
    fn settled_drift(&self, design: &Design, ki: f64, method: &Method) -> Result<f64, Error> {
        let (first, last) = (self.t.partition_point(|&t| t < self.cycle_start), self.t.len() - 1);
        let tol = method.tolerances();
        let agree = |a: f64, b: f64, scale: f64| {
            (a - b).abs() <= SETTLED_TOLERANCE * (tol.rtol * a.abs().max(b.abs()) + tol.atol * scale)
        };
        let speed_scale = design.drive_velocity();
        let lead_scale = design.friction().static_force() / design.stiffness();
        let drift = self.lead[last] - self.lead[first];
        let speed_settled = agree(self.lead_rate[first], self.lead_rate[last], speed_scale);
        let lead_settled = ki == 0.0 || agree(self.lead[first], self.lead[last], lead_scale);
        if speed_settled && lead_settled {
            return Ok(drift);
        }
        Err(Error::Numerical(format!(
            "the motor's own transient has not settled by the end of its run ({} s): its lead over u t moved by {} \
             and its speed by {} over the last cycle, so that cycle is not the steady one a record shows and the \
             record cannot be matched at these parameters",
            crate::numerics::format::format_significant(self.t[last], 3),
            crate::numerics::format::format_significant(drift, 3),
            crate::numerics::format::format_significant(self.lead_rate[last] - self.lead_rate[first], 3),
        )))
    }

    /// The model time of record time `t` for a break-away at record time `theta`,
    /// and how many whole cycles from the one at `theta` it was folded by.
    fn model_time(&self, t: f64, theta: f64) -> (f64, f64) {
        let within = (t - theta).rem_euclid(self.period);
        (self.cycle_start + within, ((t - theta - within) / self.period).round())
    }

    /// The stretch, its rate and the lead at model time `t` ≥ 0, folded into the
    /// steady cycle beyond the template's end. `hint` is the node index of the last
    /// call, which makes a sorted sweep of the record linear.
    fn at(&self, t: f64, hint: &mut usize) -> Point {
        let end = self.cycle_start + self.period;
        let (t, cycles) = if t > end {
            let within = (t - self.cycle_start).rem_euclid(self.period);
            (
                self.cycle_start + within,
                ((t - self.cycle_start - within) / self.period).round(),
            )
        } else {
            (t, 0.0)
        };
        let t = t.clamp(self.t[0], *self.t.last().unwrap_or(&t));
        let n = self.t.len();
        let mut i = (*hint).min(n - 2);
        if self.t[i] > t {
            i = self.t.partition_point(|&x| x <= t).saturating_sub(1).min(n - 2);
        }
        // A sorted sweep moves a few nodes a sample: walk, and search only on a jump.
        let mut walked = 0;
        while t > self.t[i + 1] && i + 2 < n {
            i += 1;
            walked += 1;
            if walked == 16 {
                i = self.t.partition_point(|&x| x <= t).saturating_sub(1).min(n - 2);
                break;
            }
        }
        *hint = i;
        let (s, rate) = self.hermite(i, t, &self.s, &self.rate);
        let (lead, _) = self.hermite(i, t, &self.lead, &self.lead_rate);
        Point {
            s,
            rate,
            lead: lead + cycles * self.drift,
        }
    }

    /// The cubic Hermite interpolant of `values` with derivatives `rates` on node
    /// interval `i` at `t`, and its derivative.
    fn hermite(&self, i: usize, t: f64, values: &[f64], rates: &[f64]) -> (f64, f64) {
        let (t0, t1) = (self.t[i], self.t[i + 1]);
        let h = t1 - t0;
        let x = (t - t0) / h;
        let (s0, s1, d0, d1) = (values[i], values[i + 1], rates[i] * h, rates[i + 1] * h);
        let x2 = x * x;
        let x3 = x2 * x;
        let s =
            (2.0 * x3 - 3.0 * x2 + 1.0) * s0 + (x3 - 2.0 * x2 + x) * d0 + (-2.0 * x3 + 3.0 * x2) * s1 + (x3 - x2) * d1;
        let ds = ((6.0 * x2 - 6.0 * x) * s0
            + (3.0 * x2 - 4.0 * x + 1.0) * d0
            + (-6.0 * x2 + 6.0 * x) * s1
            + (3.0 * x2 - 2.0 * x) * d1)
            / h;
        (s, ds)
    }
}

/// The fastest rate (1/s) the template must resolve: the load's natural frequency,
/// and a motor's speed loop `k_p/J` and its oscillation on the spring and the
/// integrator `√((k + k_i)/J)`.
fn fastest_rate(design: &Design) -> f64 {
    let load = design.natural_frequency();
    design.drive().motor().map_or(load, |motor| {
        let spring = ((design.stiffness() + motor.ki) / motor.inertia).sqrt();
        load.max(motor.kp / motor.inertia).max(spring)
    })
}

/// One measured signal inside the window, with its noise level.
#[derive(Debug, Clone)]
struct Measured {
    kind: SignalKind,
    values: Vec<f64>,
    sigma: f64,
}

/// The least-squares problem of a record: parameters, then `θ` (unless the record
/// starts from rest), or the initial spring force for a record with a measured drive.
struct RecordFit<'a> {
    parameters: &'a Parameters,
    simulation: SimulationSpec,
    time: &'a [f64],
    signals: Vec<Measured>,
    from_rest: bool,
    driven: Option<Driven<'a>>,
}

/// A record's measured drive, which moves the model from the record's first sample
/// with the block at rest there; the fit's last parameter is the spring force then.
#[derive(Debug, Clone, Copy)]
struct Driven<'a> {
    drive: &'a Drive,
    /// The initial spring force the fit starts from (N).
    initial_force: f64,
    /// The scale of the spring force (N), the initial force's step scale.
    force_scale: f64,
}

/// What the model gives at every sample for one parameter vector.
struct Evaluation {
    /// Fitted value of each signal at each sample.
    fitted: Vec<Vec<f64>>,
    /// The model's period (s).
    period: f64,
    theta: f64,
}

impl RecordFit<'_> {
    fn split<'q>(&self, q: &'q [f64]) -> (&'q [f64], f64) {
        let n = self.parameters.paths().len();
        (&q[..n], if self.from_rest { 0.0 } else { q[n] })
    }

    fn design(&self, p: &[f64]) -> Option<(Design, Method)> {
        let design = self.parameters.design_with(p).ok()?;
        let method = Method::of(&self.simulation, &design).ok()?;
        Some((design, method))
    }

    fn template(&self, p: &[f64]) -> Option<(Design, Template)> {
        let (design, method) = self.design(p)?;
        let template = Template::of(&design, &method, self.from_rest).ok()??;
        Some((design, template))
    }

    /// The fitted signals for `design`'s template at offset `theta`.
    fn evaluate_with(&self, design: &Design, template: &Template, theta: f64) -> Evaluation {
        let (k, u) = (design.stiffness(), design.drive_velocity());
        let mut hint = 0;
        let points: Vec<Point> = self
            .time
            .iter()
            .map(|&t| {
                if self.from_rest {
                    return template.at(t, &mut hint);
                }
                let (tm, cycles) = template.model_time(t, theta);
                let point = template.at(tm, &mut hint);
                Point {
                    lead: point.lead + cycles * template.drift,
                    ..point
                }
            })
            .collect();
        // The drive's position is `c + u t + d`, the block's that less the stretch.
        let drive: Vec<f64> = (0..self.time.len())
            .map(|i| u * self.time[i] + points[i].lead)
            .collect();
        let stretch: Vec<f64> = points.iter().map(|p| p.s).collect();
        Evaluation {
            fitted: self.fitted(k, &stretch, &drive, true),
            period: template.period,
            theta,
        }
    }

    /// The fitted signals of a motion with spring stretch `stretch` and drive
    /// position `drive` at each sample: the spring force `k s`, the drive's position
    /// and the block's (the drive's less the stretch), shifted by the sensors' common
    /// offset, weighted by each signal's noise and solved in closed form when
    /// `free_offset` (a drive position measured as the input carries that zero).
    fn fitted(&self, k: f64, stretch: &[f64], drive: &[f64], free_offset: bool) -> Vec<Vec<f64>> {
        let (mut sum, mut weight) = (0.0, 0.0);
        for signal in self.signals.iter().filter(|_| free_offset) {
            let w = 1.0 / (signal.sigma * signal.sigma);
            for (i, &value) in signal.values.iter().enumerate() {
                let without_offset = match signal.kind {
                    SignalKind::SpringForce => continue,
                    SignalKind::Position => drive[i] - stretch[i],
                    SignalKind::DrivePosition => drive[i],
                };
                sum += w * (value - without_offset);
                weight += w;
            }
        }
        let offset = if weight > 0.0 { sum / weight } else { 0.0 };
        self.signals
            .iter()
            .map(|signal| {
                (0..self.time.len())
                    .map(|i| match signal.kind {
                        SignalKind::SpringForce => k * stretch[i],
                        SignalKind::Position => offset + drive[i] - stretch[i],
                        SignalKind::DrivePosition => offset + drive[i],
                    })
                    .collect()
            })
            .collect()
    }

    /// The fitted signals of the model moved by the measured drive from rest at the
    /// record's first sample, with the initial spring force `q`'s last value.
    fn evaluate_driven(&self, driven: &Driven, q: &[f64]) -> Option<Evaluation> {
        let (p, force) = self.split(q);
        let design = self.parameters.design_with(p).ok()?;
        let k = design.stiffness();
        let start = driven::Start {
            stretch: force / k,
            bristle: None,
        };
        let states = driven::simulate(&design, driven.drive, start, self.time.len()).ok()?;
        let stretch: Vec<f64> = states.iter().map(|s| s.y - s.x).collect();
        let drive: Vec<f64> = states.iter().map(|s| s.y).collect();
        let free_offset = driven.drive.interpolation() == Interpolation::Velocity;
        Some(Evaluation {
            fitted: self.fitted(k, &stretch, &drive, free_offset),
            period: self.time[self.time.len() - 1] - self.time[0],
            theta: force,
        })
    }

    fn evaluate(&self, q: &[f64]) -> Option<Evaluation> {
        if let Some(driven) = &self.driven {
            return self.evaluate_driven(driven, q);
        }
        let (p, theta) = self.split(q);
        let (design, template) = self.template(p)?;
        Some(self.evaluate_with(&design, &template, theta))
    }

    fn weighted(&self, fitted: &[Vec<f64>]) -> Vec<f64> {
        self.signals
            .iter()
            .zip(fitted)
            .flat_map(|(signal, f)| signal.values.iter().zip(f).map(move |(m, f)| (m - f) / signal.sigma))
            .collect()
    }

    /// RMS of measured − fitted per signal, in its unit.
    fn rms(&self, fitted: &[Vec<f64>]) -> Vec<f64> {
        self.signals
            .iter()
            .zip(fitted)
            .map(|(signal, f)| {
                let sum: f64 = signal.values.iter().zip(f).map(|(m, f)| (m - f) * (m - f)).sum();
                (sum / signal.values.len() as f64).sqrt()
            })
            .collect()
    }

    /// The offset `θ` within one period that fits `p` best, by a scan (on at most
    /// [`SCAN_SAMPLES`] of the samples, evenly spread), and the cost there.
    fn best_phase(&self, p: &[f64]) -> Option<(f64, f64)> {
        let (design, template) = self.template(p)?;
        let stride = self.time.len().div_ceil(SCAN_SAMPLES);
        let time: Vec<f64> = self.time.iter().step_by(stride).copied().collect();
        let thinned = RecordFit {
            parameters: self.parameters,
            simulation: self.simulation,
            time: &time,
            signals: self
                .signals
                .iter()
                .map(|s| Measured {
                    kind: s.kind,
                    values: s.values.iter().step_by(stride).copied().collect(),
                    sigma: s.sigma,
                })
                .collect(),
            from_rest: self.from_rest,
            driven: None,
        };
        let first = self.time[0];
        let (theta, _) = (0..PHASE_SCAN)
            .map(|j| {
                let theta = first + template.period * j as f64 / PHASE_SCAN as f64;
                let e = thinned.evaluate_with(&design, &template, theta);
                (theta, least_squares::half_sum_of_squares(&thinned.weighted(&e.fitted)))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        let e = self.evaluate_with(&design, &template, theta);
        Some((theta, least_squares::half_sum_of_squares(&self.weighted(&e.fitted))))
    }
}

impl Residuals for RecordFit<'_> {
    type Error = Error;
    fn residuals(&self, q: &[f64]) -> Result<Option<Vec<f64>>, Error> {
        let residuals = self.evaluate(q).map(|e| self.weighted(&e.fitted));
        Ok(residuals.filter(|r| r.iter().all(|x| x.is_finite())))
    }
}

/// The cycles seen in a spring-force signal.
#[derive(Debug, Clone, Default)]
struct Features {
    /// Time and value of each peak followed by a drop (a break-away and slip).
    peaks: Vec<(f64, f64)>,
    /// Value of each trough between two peaks (the force at a stick).
    troughs: Vec<f64>,
    /// Robust range of the signal (2nd to 98th percentile).
    range: f64,
}

/// The noise level of a signal, from its second differences (robust: the
/// median absolute value, which the few at stick and slip events do not move).
pub(crate) fn noise_level(values: &[f64]) -> f64 {
    noise_of_second_differences(values.windows(3).map(|w| w[0] - 2.0 * w[1] + w[2]).collect())
}

/// The white-noise level σ whose second differences `d` (of uniform samples) are.
pub(crate) fn noise_of_second_differences(mut d: Vec<f64>) -> f64 {
    d.iter_mut().for_each(|x| *x = x.abs());
    if d.is_empty() {
        return 0.0;
    }
    let mid = d.len() / 2;
    let median = *d.select_nth_unstable_by(mid, f64::total_cmp).1;
    // For white noise σ, w0 − 2w1 + w2 has deviation √6 σ and median |·| 0.6745 √6 σ.
    median / (0.6745 * 6f64.sqrt())
}

fn percentile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    let at = ((v.len() - 1) as f64 * q).round() as usize;
    *v.select_nth_unstable_by(at, f64::total_cmp).1
}

/// Peaks and troughs of a saw-tooth force, by hysteresis between 30 % and
/// 70 % of its range (noise cannot cross both). The range is that of the
/// record's last two thirds, where a run from rest has left its first stick
/// (from zero force) behind.
fn features(time: &[f64], force: &[f64]) -> Features {
    let later = &force[force.len() / 3..];
    let (lo_p, hi_p) = (percentile(later, 0.02), percentile(later, 0.98));
    let range = hi_p - lo_p;
    let (lo, hi) = (lo_p + 0.3 * range, lo_p + 0.7 * range);
    let mut out = Features {
        range,
        ..Features::default()
    };
    #[derive(PartialEq)]
    enum Level {
        Unknown,
        High,
        Low,
    }
    let mut level = Level::Unknown;
    let mut extreme = (0.0, 0.0);
    // A run of high (low) values holds a whole peak (trough) unless the record
    // starts inside it.
    let mut complete = false;
    for (i, (&t, &f)) in time.iter().zip(force).enumerate() {
        if f >= hi {
            if level == Level::Low && complete {
                out.troughs.push(extreme.1);
            }
            if level != Level::High {
                complete = i > 0;
                level = Level::High;
                extreme = (t, f);
            } else if f > extreme.1 {
                extreme = (t, f);
            }
        } else if f <= lo {
            if level == Level::High && complete {
                out.peaks.push(extreme);
            }
            if level != Level::Low {
                complete = i > 0;
                level = Level::Low;
                extreme = (t, f);
            } else if f < extreme.1 {
                extreme = (t, f);
            }
        }
    }
    out
}

/// The spring force the record implies, for its features: measured, or `k (y − x)`.
fn spring_force_estimate(record: &Window, k: f64, u: f64) -> Vec<f64> {
    let of = |kind| record.signals.iter().find(|s| s.kind == kind).map(|s| &s.values);
    if let Some(force) = of(SignalKind::SpringForce) {
        return force.clone();
    }
    let x = of(SignalKind::Position).cloned().unwrap_or_default();
    match of(SignalKind::DrivePosition) {
        Some(y) => x.iter().zip(y).map(|(x, y)| k * (y - x)).collect(),
        None => {
            let x0 = x.first().copied().unwrap_or(0.0);
            x.iter().zip(record.time).map(|(x, t)| k * (u * t - (x - x0))).collect()
        }
    }
}

/// Noise levels by which every later stick of a record from rest must start above
/// the record's first force (troughs of a noisy signal sit a few levels low).
const START_FROM_REST_NOISE: f64 = 3.0;

/// Why a position-only record does not look like a start from rest, if it does not.
///
/// With `position` alone the offset of the position and the friction level cannot
/// be told apart in the steady cycle (the stretch swings about `F_c/k`, whatever
/// the offset); only the opening does it, so the fit assumes the spring relaxed and
/// the drive starting at `t = 0`. The record can show that much: its implied force
/// `k (u t − (x − x₀))` then starts at `k u t₀ ≈ 0`, below every later stick's start
/// `F_e` (above 0 wherever the spring still pulls as the block sticks, as it does for
/// `F_s < 2 F_c` and any damping). A record from mid-run starts inside a stick
/// (`F ≥ F_e`) or a slip, and a later stick starts no higher than its first force.
fn unlike_a_start_from_rest(force: &[f64], features: &Features, noise: f64) -> Option<String> {
    let first = *force.first()?;
    let lowest = features.troughs.iter().copied().fold(f64::INFINITY, f64::min);
    if lowest.is_finite() && lowest > first + START_FROM_REST_NOISE * noise {
        return None;
    }
    let n = |x: f64| crate::numerics::format::format_significant(x, 3);
    Some(format!(
        "with position alone the fit rests on the record starting from rest with the spring relaxed and the drive \
         starting at t = 0, and the record does not show it: the force its positions imply, k (u t − (x − x₀)), is \
         {} N at its start and {} N where a later stick starts (from rest every later stick starts higher). In a \
         record from mid-run the position's unknown zero hides the friction level (only F_s − F_c shows): record \
         the spring force (measurement.spring_force) or the drive's position (measurement.drive_position) beside it",
        n(first),
        if lowest.is_finite() {
            n(lowest)
        } else {
            "no value".to_string()
        },
    ))
}

/// The record inside `[identify] window`.
struct Window<'a> {
    time: &'a [f64],
    signals: Vec<Measured>,
    /// The record's index of the window's first sample.
    first: usize,
}

/// The samples `first..last` of a record with times `time` (read from `file`) that
/// `identify.window` selects: all of them without one; at least [`MIN_SAMPLES`] and
/// at most [`MAX_SAMPLES`].
pub(crate) fn window_range(time: &[f64], spec: &ProblemSpec, file: &std::path::Path) -> Result<(usize, usize), Error> {
    let (from, to) = match spec.identify.as_ref().and_then(|i| i.window) {
        Some(w) => {
            if !(w.from.is_finite() && w.to.is_finite() && w.from < w.to) {
                return Err(InputError::new(
                    "identify.window",
                    format!("{{ from = {}, to = {} }}", w.from, w.to),
                    "finite times with from < to (s of the record)",
                )
                .into());
            }
            (w.from, w.to)
        }
        None => (f64::NEG_INFINITY, f64::INFINITY),
    };
    let first = time.partition_point(|&t| t < from);
    let last = time.partition_point(|&t| t <= to);
    if last - first > MAX_SAMPLES {
        return Err(InputError::new(
            "identify.window",
            format!("{} samples", last - first),
            format!(
                "a window of at most {MAX_SAMPLES} samples of {} (every evaluation of the fit runs over all of them)",
                file.display()
            ),
        )
        .into());
    }
    if last.saturating_sub(first) < MIN_SAMPLES {
        return Err(InputError::new(
            "identify.window",
            format!("{} samples", last.saturating_sub(first)),
            format!(
                "a window holding at least {MIN_SAMPLES} samples of {} (its times run from {} to {} s)",
                file.display(),
                time[0],
                time[time.len() - 1]
            ),
        )
        .into());
    }
    Ok((first, last))
}

fn window<'a>(record: &'a TimeRecord, spec: &ProblemSpec) -> Result<Window<'a>, Error> {
    let (first, last) = window_range(&record.time, spec, &record.file)?;
    let signals = record
        .signals
        .iter()
        .map(|s| {
            let values = s.values[first..last].to_vec();
            // A clean record (or one stuck more than half its time) has no noise to see:
            // a floor far below any sensor's keeps the weights finite.
            let (lo, hi) = values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            let sigma = noise_level(&values).max(1e-9 * (hi - lo)).max(f64::MIN_POSITIVE);
            Measured {
                kind: s.kind,
                values,
                sigma,
            }
        })
        .collect();
    Ok(Window {
        time: &record.time[first..last],
        signals,
        first,
    })
}

/// Values of `start` moved to the record's features where the fit lists the quantity.
fn start_from_features(parameters: &Parameters, design: &Design, features: &Features) -> Vec<f64> {
    let mut start = parameters.start().to_vec();
    let peak = features.peaks.iter().map(|p| p.1).sum::<f64>() / features.peaks.len() as f64;
    let trough = if features.troughs.is_empty() {
        None
    } else {
        Some(features.troughs.iter().sum::<f64>() / features.troughs.len() as f64)
    };
    let kinetic = trough.map(|q| 0.5 * (peak + q));
    for (i, path) in parameters.paths().iter().enumerate() {
        let value = match (path.as_str(), kinetic) {
            ("friction.static_force", _) => Some(peak),
            ("friction.kinetic_force", Some(fc)) => Some(fc),
            ("friction.mu", Some(fc)) => Some(fc / design.mass() / design.gravity()),
            ("friction.static_ratio", Some(fc)) => Some(peak / fc),
            _ => None,
        };
        if let Some(v) = value.filter(|v| v.is_finite() && *v > 0.0) {
            start[i] = v.clamp(parameters.lower()[i], parameters.upper()[i]);
        }
    }
    start
}

/// `start` with its damping (if fitted) moved so that the model's period is
/// `period`; unchanged when no damping below critical gives it.
fn damping_for_period(fit: &RecordFit, start: Vec<f64>, period: f64) -> Vec<f64> {
    let Some(i) = ["system.damping", "system.damping_ratio"]
        .iter()
        .find_map(|p| fit.parameters.index(p))
    else {
        return start;
    };
    let Some((design, _)) = fit.design(&start) else {
        return start;
    };
    let per_ratio = if fit.parameters.paths()[i] == "system.damping" {
        crate::model::design::critical_damping(design.stiffness(), design.mass())
    } else {
        1.0
    };
    let mismatch = |ratio: f64| -> Option<f64> {
        let mut p = start.clone();
        p[i] = ratio * per_ratio;
        let (design, _) = fit.design(&p)?;
        // The stiction forces' cycle is the estimate for every model.
        Motion::of_stiction_forces(&design)
            .steady_cycle()
            .map(|c| c.period() - period)
    };
    let ratios: Vec<f64> = (0..40).map(|j| j as f64 * 0.025).collect();
    let values: Vec<Option<f64>> = ratios.iter().map(|&r| mismatch(r)).collect();
    for j in 0..ratios.len() - 1 {
        let (Some(a), Some(b)) = (values[j], values[j + 1]) else {
            continue;
        };
        if a == 0.0 || a.signum() != b.signum() {
            let root = crate::numerics::roots::brent_root::<Error>(
                |r| mismatch(r).ok_or_else(|| Error::Numerical("no cycle".into())),
                ratios[j],
                ratios[j + 1],
            );
            if let Ok(r) = root {
                let mut p = start.clone();
                p[i] = (r * per_ratio).clamp(fit.parameters.lower()[i], fit.parameters.upper()[i]);
                return p;
            }
        }
    }
    start
}

/// A [`RecordFit`] over the first `samples` of `window` (all when `None`).
fn fit_over<'a>(
    parameters: &'a Parameters,
    spec: &ProblemSpec,
    window: &'a Window,
    samples: usize,
    from_rest: bool,
) -> RecordFit<'a> {
    RecordFit {
        parameters,
        simulation: spec.simulation,
        time: &window.time[..samples],
        signals: window
            .signals
            .iter()
            .map(|s| Measured {
                values: s.values[..samples].to_vec(),
                ..s.clone()
            })
            .collect(),
        from_rest,
        driven: None,
    }
}

fn setup_for(fit: &RecordFit, start: Vec<f64>, period: f64, max_iterations: u64) -> Setup {
    let mut lower = fit.parameters.lower().to_vec();
    let mut upper = fit.parameters.upper().to_vec();
    let mut scale = fit.parameters.scale().to_vec();
    if !fit.from_rest {
        lower.push(f64::NEG_INFINITY);
        upper.push(f64::INFINITY);
        scale.push(fit.driven.map_or(period, |d| d.force_scale));
    }
    Setup {
        start,
        lower,
        upper,
        scale,
        max_iterations,
    }
}

/// The measured drive inside `window`.
fn drive_of(measured: &MeasuredDrive, window: &Window) -> Result<Drive, Error> {
    let values = &measured.values[window.first..window.first + window.time.len()];
    match measured.kind {
        DriveInput::Velocity => Drive::from_velocity(window.time, values),
        DriveInput::Position => Drive::from_position(window.time, values),
    }
}

/// Identify the fitted parameters of `spec` from `record` moved by its measured
/// drive: the model runs from the window's first sample, the block at rest there,
/// with the spring force at that instant fitted beside the parameters (started
/// from the first sample's). No steady cycle and no phase: `system.drive_velocity`
/// plays no part in the fit.
fn identify_driven(spec: &ProblemSpec, record: &TimeRecord, measured: &MeasuredDrive) -> Result<Identification, Error> {
    let parameters = Parameters::of(spec, &DEFAULT_FIT)?;
    let design = parameters.design_with(parameters.start())?;
    let max_iterations = u64::from(spec.identify.as_ref().and_then(|i| i.max_iterations).unwrap_or(100));
    let window = window(record, spec)?;
    let drive = drive_of(measured, &window)?;
    let k = design.stiffness();
    let force = match window.signals.iter().find(|s| s.kind == SignalKind::SpringForce) {
        Some(force) => force.values.clone(),
        // Position beside a measured drive position (a velocity's drive has no shared zero).
        None => {
            let x = window.signals.iter().find(|s| s.kind == SignalKind::Position);
            let x = x.map(|s| s.values.as_slice()).unwrap_or_default();
            x.iter().zip(drive.positions()).map(|(x, y)| k * (y - x)).collect()
        }
    };
    let features = features(window.time, &force);
    let force_noise = noise_level(&force);
    require_stick_slip(spec, record, &features, force_noise)?;
    if let Some(reason) = undetermined_cycle(&force, &features, force_noise, false) {
        return not_identifiable(&parameters, &features, reason);
    }
    // The starting design must run under the drive: its error says why not.
    let start = driven::Start {
        stretch: force[0] / k,
        bristle: None,
    };
    driven::simulate(&design, &drive, start, window.time.len())?;
    let gaps: Vec<f64> = features.peaks.windows(2).map(|w| w[1].0 - w[0].0).collect();
    let measured_period = percentile(&gaps, 0.5);
    let driven = Driven {
        drive: &drive,
        initial_force: force[0],
        force_scale: features.range.max(f64::MIN_POSITIVE),
    };
    let mut fit = fit_over(&parameters, spec, &window, window.time.len(), false);
    fit.driven = Some(driven);
    let start = best_start(spec, &design, &fit, &features, measured_period)?;
    // First the opening cycles: an error early in the run has not yet moved the later ones.
    let two_cycles = window
        .time
        .partition_point(|&t| t < features.peaks[0].0 + 2.0 * measured_period);
    let opening = if two_cycles < window.time.len() && two_cycles >= MIN_SAMPLES {
        let mut short = fit_over(&parameters, spec, &window, two_cycles, false);
        short.driven = Some(driven);
        run_fit(&short, start, measured_period, max_iterations)?
    } else {
        FitRun {
            params: start,
            iterations: 0,
            converged: false,
        }
    };
    let whole = weighted_fit(&mut fit, opening.params, measured_period, max_iterations)?;
    let q = whole.params;
    let evaluation = fit
        .evaluate(&q)
        .ok_or_else(|| Error::Numerical("the model cannot be evaluated at the fitted values".into()))?;
    let mut verdict = verdict_at(&fit, &q, &evaluation, whole.converged, max_iterations)?;
    if verdict.status != FitStatus::NotIdentifiable {
        if let Some(reason) = residual_above_noise(&fit, &window, &evaluation) {
            verdict = Verdict::without_errors(FitStatus::PoorFit, reason);
        }
    }
    let n = parameters.paths().len();
    let values = &q[..n];
    let identified = parameters.problem_with(values)?;
    let (metrics, velocity_margin) = match verdict.status {
        FitStatus::NotIdentifiable => (None, None),
        _ => {
            let (m, v) = metrics_of(&identified)?;
            (Some(m), Some(v))
        }
    };
    let note = format!(
        "the model is moved by the measured drive (measurement.{}, interpolated linearly in its {} between \
         samples) from the record's first sample, the block at rest there with its spring force fitted; \
         system.drive_velocity is not used by the fit (the identified design's metrics are at it)",
        measured.kind.key(),
        match measured.kind {
            DriveInput::Velocity => "velocity",
            DriveInput::Position => "position",
        }
    );
    Ok(Identification {
        kind: "record",
        status: verdict.status,
        reason: Some(match verdict.reason {
            Some(reason) => format!("{reason}; {note}"),
            None => note,
        }),
        parameters: parameters.paths().iter().cloned().zip(values.iter().copied()).collect(),
        standard_errors: verdict.standard_errors,
        correlation: verdict.correlation,
        rms_residual: fit
            .signals
            .iter()
            .zip(fit.rms(&evaluation.fitted))
            .map(|(s, rms)| SignalResidual {
                signal: s.kind.key().to_string(),
                rms,
                unit: s.kind.unit(),
            })
            .collect(),
        time_offset: None,
        initial_spring_force: Some(q[n]),
        cycles_used: Some(features.peaks.len().saturating_sub(1) as u64),
        iterations: opening.iterations + whole.iterations,
        sliding_stability_margin: None,
        sides: Vec::new(),
        identified,
        metrics,
        velocity_margin,
        delimiter: None,
        quality: None,
    })
}

/// Identify the fitted parameters of `spec` from `record`.
pub(crate) fn identify_record(spec: &ProblemSpec, record: &TimeRecord) -> Result<Identification, Error> {
    if let Some(measured) = &record.drive {
        return identify_driven(spec, record, measured);
    }
    let parameters = Parameters::of(spec, &DEFAULT_FIT)?;
    let design = parameters.design_with(parameters.start())?;
    let max_iterations = u64::from(spec.identify.as_ref().and_then(|i| i.max_iterations).unwrap_or(100));
    let window = window(record, spec)?;
    let from_rest = record.relaxed_start;
    let force = spring_force_estimate(&window, design.stiffness(), design.drive_velocity());
    let features = features(window.time, &force);
    let force_noise = noise_level(&force);
    require_stick_slip(spec, record, &features, force_noise)?;
    if let Some(reason) = undetermined_cycle(&force, &features, force_noise, from_rest) {
        return not_identifiable(&parameters, &features, reason);
    }
    let gaps: Vec<f64> = features.peaks.windows(2).map(|w| w[1].0 - w[0].0).collect();
    let measured_period = percentile(&gaps, 0.5);

    let mut fit = fit_over(&parameters, spec, &window, window.time.len(), from_rest);
    let start = best_start(spec, &design, &fit, &features, measured_period)?;
    // First the opening cycles, where a wrong period has not yet moved the phase far.
    let two_cycles = window
        .time
        .partition_point(|&t| t < features.peaks[0].0 + 2.0 * measured_period);
    let opening = if two_cycles < window.time.len() && two_cycles >= MIN_SAMPLES && !from_rest {
        let short = fit_over(&parameters, spec, &window, two_cycles, from_rest);
        run_fit(&short, start, measured_period, max_iterations)?
    } else {
        FitRun {
            params: start,
            iterations: 0,
            converged: false,
        }
    };
    let whole = weighted_fit(&mut fit, opening.params, measured_period, max_iterations)?;
    let q = whole.params;
    let evaluation = fit
        .evaluate(&q)
        .ok_or_else(|| Error::Numerical("the model cannot be evaluated at the fitted values".into()))?;
    let mut verdict = verdict_at(&fit, &q, &evaluation, whole.converged, max_iterations)?;
    if verdict.status != FitStatus::NotIdentifiable {
        if let Some(reason) = residual_above_noise(&fit, &window, &evaluation) {
            verdict = Verdict::without_errors(FitStatus::PoorFit, reason);
        }
    }
    let period = evaluation.period;
    let first = window.time[0];
    let duration = window.time[window.time.len() - 1] - first;
    // A count of whole cycles: a window shorter than the fitted model's period holds
    // none of them, whatever its features looked like (times scaled by 1e-300 gave
    // "6.2e-300 cycles").
    let cycles = (duration / period).floor();
    let cycles_used = if cycles.is_finite() { cycles as u64 } else { 0 };
    if cycles_used == 0 && verdict.status != FitStatus::NotIdentifiable {
        verdict = Verdict::without_errors(
            FitStatus::NotIdentifiable,
            format!(
                "the record's window spans {} s, less than one period of the fitted model ({} s): no whole \
                 stick-slip cycle of it is in the record (check the time column's unit)",
                crate::numerics::format::format_significant(duration, 3),
                crate::numerics::format::format_significant(period, 3),
            ),
        );
    }
    let values = &q[..parameters.paths().len()];
    let identified = parameters.problem_with(values)?;
    let (metrics, velocity_margin) = match verdict.status {
        FitStatus::NotIdentifiable => (None, None),
        _ => {
            let (m, v) = metrics_of(&identified)?;
            (Some(m), Some(v))
        }
    };
    Ok(Identification {
        kind: "record",
        status: verdict.status,
        reason: verdict.reason,
        parameters: parameters.paths().iter().cloned().zip(values.iter().copied()).collect(),
        standard_errors: verdict.standard_errors,
        correlation: verdict.correlation,
        rms_residual: fit
            .signals
            .iter()
            .zip(fit.rms(&evaluation.fitted))
            .map(|(s, rms)| SignalResidual {
                signal: s.kind.key().to_string(),
                rms,
                unit: s.kind.unit(),
            })
            .collect(),
        time_offset: (!from_rest).then(|| first + (evaluation.theta - first).rem_euclid(period)),
        initial_spring_force: None,
        cycles_used: Some(cycles_used),
        iterations: opening.iterations + whole.iterations,
        sliding_stability_margin: None,
        sides: Vec::new(),
        identified,
        metrics,
        velocity_margin,
        delimiter: None,
        quality: None,
    })
}

/// An error unless the spring force varies well above its noise: a record of steady
/// sliding has nothing to identify from.
fn require_stick_slip(spec: &ProblemSpec, record: &TimeRecord, features: &Features, noise: f64) -> Result<(), Error> {
    if features.range > 10.0 * noise {
        return Ok(());
    }
    Err(Error::Measurement {
        origin: record.file.display().to_string(),
        message: format!(
            "no stick-slip in the record{}: its spring force varies by {} N, about its noise of {} N, as \
             in steady sliding. There is nothing to identify from: the system is already free of stick-slip \
             as measured.",
            if spec.identify.as_ref().is_some_and(|i| i.window.is_some()) {
                " window"
            } else {
                ""
            },
            crate::numerics::format::format_significant(features.range, 3),
            crate::numerics::format::format_significant(noise, 3),
        ),
    })
}

/// Why the record's features cannot determine a cycle (less than one whole cycle,
/// or a record said to start from rest that does not), if they cannot.
fn undetermined_cycle(force: &[f64], features: &Features, noise: f64, from_rest: bool) -> Option<String> {
    if features.peaks.len() < 2 {
        return Some(format!(
            "the record holds {} break-away{} followed by a slip, less than one whole stick-slip cycle: \
             its period, and with it the friction drop and the damping, are not determined (record a longer run)",
            features.peaks.len(),
            if features.peaks.len() == 1 { "" } else { "s" }
        ));
    }
    if from_rest {
        return unlike_a_start_from_rest(force, features, noise);
    }
    None
}

/// The answer for a record that determines nothing: the starting values, with `reason`.
fn not_identifiable(parameters: &Parameters, features: &Features, reason: String) -> Result<Identification, Error> {
    let identified = parameters.problem_with(parameters.start())?;
    Ok(Identification {
        kind: "record",
        status: FitStatus::NotIdentifiable,
        reason: Some(reason),
        parameters: parameters
            .paths()
            .iter()
            .cloned()
            .zip(parameters.start().iter().copied())
            .collect(),
        standard_errors: Vec::new(),
        correlation: Vec::new(),
        rms_residual: Vec::new(),
        time_offset: None,
        initial_spring_force: None,
        cycles_used: Some(features.peaks.len().saturating_sub(1) as u64),
        iterations: 0,
        sliding_stability_margin: None,
        sides: Vec::new(),
        identified,
        metrics: None,
        velocity_margin: None,
        delimiter: None,
        quality: None,
    })
}

/// The fit's start: the record's features and the problem's own values (and, for a
/// numerical model, multiples of its damping-like term), each at its best phase;
/// the one with the least cost over the whole window `full`.
fn best_start(
    spec: &ProblemSpec,
    design: &Design,
    full: &RecordFit,
    features: &Features,
    measured_period: f64,
) -> Result<Vec<f64>, Error> {
    let parameters = full.parameters;
    let featured = start_from_features(parameters, design, features);
    // The period at u tells the damping of a steady drive only.
    let featured = match full.driven {
        Some(_) => featured,
        None => damping_for_period(full, featured, measured_period),
    };
    let mut candidates = vec![featured, parameters.start().to_vec()];
    // The numerical models' damping-like terms (the damper, Stribeck's viscous friction,
    // LuGre's σ2) shape the cycle more than the stiction estimate of the period tells:
    // a few multiples of each start are tried too, the fit's basins being wide in them.
    let numerical =
        full.driven.is_some() || Method::of(&spec.simulation, design).is_ok_and(|m| m.engine() == Engine::Numerical);
    let damping_like = [
        "system.damping",
        "system.damping_ratio",
        "friction.sigma2",
        "friction.viscous",
    ]
    .iter()
    .find_map(|p| parameters.index(p));
    if let (true, Some(i)) = (numerical, damping_like) {
        for base in candidates.clone() {
            for factor in DAMPING_FACTORS {
                let mut p = base.clone();
                p[i] = (if p[i] > 0.0 { p[i] } else { parameters.scale()[i] } * factor)
                    .clamp(parameters.lower()[i], parameters.upper()[i]);
                candidates.push(p);
            }
        }
    }
    let mut starts = Vec::new();
    for p in candidates {
        let mut q = p.clone();
        if let Some(driven) = full.driven {
            q.push(driven.initial_force);
        }
        let cost = if full.from_rest || full.driven.is_some() {
            full.evaluate(&q)
                .map(|e| least_squares::half_sum_of_squares(&full.weighted(&e.fitted)))
        } else {
            full.best_phase(&p).map(|(theta, cost)| {
                q.push(theta);
                cost
            })
        };
        if let Some(cost) = cost {
            starts.push((q, cost));
        }
    }
    let Some((q, _)) = starts.into_iter().min_by(|a, b| a.1.total_cmp(&b.1)) else {
        // A motor whose transient outlasts its run says so rather than "no stick-slip".
        if design.drive().motor().is_some() {
            if let Some((design, method)) = full.design(parameters.start()) {
                Template::of(&design, &method, full.from_rest)?;
            }
        }
        return Err(InputError::new(
            parameters.paths()[0].clone(),
            parameters.start()[0],
            "starting values whose model has stick-slip (neither the problem's values nor the record's \
             features give a design with a steady stick-slip cycle)",
        )
        .into());
    };
    Ok(q)
}

/// Where a fit ended and what it took.
struct FitRun {
    params: Vec<f64>,
    iterations: u64,
    converged: bool,
}

/// One Levenberg–Marquardt fit of `fit` from `start`.
fn run_fit(fit: &RecordFit, start: Vec<f64>, period: f64, max_iterations: u64) -> Result<FitRun, Error> {
    let result = least_squares::levenberg_marquardt(fit, &setup_for(fit, start, period, max_iterations))?;
    Ok(FitRun {
        params: result.params,
        iterations: result.iterations,
        converged: result.converged,
    })
}

/// The fit over the whole window, in up to three rounds: after each, every signal's
/// weight is set from its own residual, and the fit runs again when a weight moved
/// by more than 20 %.
fn weighted_fit(fit: &mut RecordFit, start: Vec<f64>, period: f64, max_iterations: u64) -> Result<FitRun, Error> {
    let mut run = FitRun {
        params: start,
        iterations: 0,
        converged: false,
    };
    for _round in 0..3 {
        let result = run_fit(fit, run.params.clone(), period, max_iterations)?;
        run = FitRun {
            iterations: run.iterations + result.iterations,
            ..result
        };
        let Some(e) = fit.evaluate(&run.params) else { break };
        let rms = fit.rms(&e.fitted);
        let moved = fit
            .signals
            .iter()
            .zip(&rms)
            .any(|(s, r)| (r / s.sigma - 1.0).abs() > 0.2);
        for (s, r) in fit.signals.iter_mut().zip(&rms) {
            if *r > 0.0 {
                s.sigma = *r;
            }
        }
        if !moved {
            break;
        }
    }
    Ok(run)
}

/// What a fit's end tells: its status, why when it is not a plain convergence, and
/// its standard errors and correlations when the data determine every parameter.
struct Verdict {
    status: FitStatus,
    reason: Option<String>,
    standard_errors: Vec<(String, f64)>,
    correlation: Vec<Vec<f64>>,
}

impl Verdict {
    fn without_errors(status: FitStatus, reason: String) -> Verdict {
        Verdict {
            status,
            reason: Some(reason),
            standard_errors: Vec::new(),
            correlation: Vec::new(),
        }
    }
}

/// The verdict of the fit ending at `q`, from its Jacobian there: not identifiable
/// when ill-conditioned (naming the parameters of the weakest direction) or not
/// differentiable, otherwise converged or stopped with its covariance.
fn verdict_at(
    fit: &RecordFit,
    q: &[f64],
    evaluation: &Evaluation,
    converged: bool,
    max_iterations: u64,
) -> Result<Verdict, Error> {
    let parameters = fit.parameters;
    let residuals = fit.weighted(&evaluation.fitted);
    let setup = setup_for(fit, q.to_vec(), evaluation.period, max_iterations);
    let Some(j) = least_squares::jacobian(fit, q, &residuals, &setup, true)? else {
        return Ok(Verdict::without_errors(
            FitStatus::NotIdentifiable,
            "the fitted model has no derivative at the fitted values (it sits on the stick-slip boundary)".into(),
        ));
    };
    let conditioning = least_squares::conditioning(&j);
    if conditioning.condition > MAX_CONDITION {
        let mut names: Vec<String> = conditioning
            .weakest
            .iter()
            .enumerate()
            .filter(|(_, w)| w.abs() > 0.25)
            .map(|(i, _)| {
                parameters.paths().get(i).cloned().unwrap_or_else(|| {
                    if fit.driven.is_some() {
                        "the initial spring force".into()
                    } else {
                        "the time offset".into()
                    }
                })
            })
            .collect();
        if names.is_empty() {
            names = parameters.paths().to_vec();
        }
        let condition = crate::numerics::format::format_significant(conditioning.condition, 3);
        return Ok(Verdict::without_errors(
            FitStatus::NotIdentifiable,
            if names.len() == 1 {
                format!(
                    "the record does not determine {}: the fit hardly changes with it (condition number \
                     {condition} > {MAX_CONDITION:e}); fix it in the problem file",
                    names[0]
                )
            } else {
                format!(
                    "the record does not determine {} apart: they change the fit only in one combination \
                     (condition number {condition} > {MAX_CONDITION:e}); fit fewer of them, or fix one in the \
                     problem file",
                    names.join(" and ")
                )
            },
        ));
    }
    let (standard_errors, correlation) = match least_squares::covariance(&j, &residuals) {
        Some(cov) => statistics(parameters.paths(), &cov),
        None => (Vec::new(), Vec::new()),
    };
    // A parameter the record barely feels can leave a well-conditioned Jacobian (its
    // column is not a mix of the others'): its standard error, above its value, tells.
    if let Some(((path, sigma), value)) = standard_errors
        .iter()
        .zip(q)
        .find(|((_, sigma), value)| *sigma > value.abs())
    {
        let n = |x: f64| crate::numerics::format::format_significant(x, 3);
        return Ok(Verdict::without_errors(
            FitStatus::NotIdentifiable,
            format!(
                "the record does not determine {path}: its standard error {} exceeds its value {} (the fit hardly \
                 changes with it); fix it in the problem file",
                n(*sigma),
                n(*value),
            ),
        ));
    }
    Ok(Verdict {
        status: if converged {
            FitStatus::Converged
        } else {
            FitStatus::MaxIterations
        },
        reason: None,
        standard_errors,
        correlation,
    })
}

/// The check by a second route: a model that fits leaves the record's own noise,
/// which its second differences show without any model. A residual well above it
/// is a local minimum or the wrong friction model: a poor fit, not an identification.
fn residual_above_noise(fit: &RecordFit, window: &Window, evaluation: &Evaluation) -> Option<String> {
    let rms = fit.rms(&evaluation.fitted);
    for ((signal, raw), rms) in fit.signals.iter().zip(&window.signals).zip(&rms) {
        let (lo, hi) = raw
            .values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let allowed = (RESIDUAL_TO_NOISE * noise_level(&raw.values)).max(RESIDUAL_FLOOR * (hi - lo));
        if *rms > allowed {
            return Some(format!(
                "the best fit found leaves an rms residual of {} {} in {}, above {} {} ({RESIDUAL_TO_NOISE} times \
                 the record's own noise): the record is not this model's motion at any parameters the fit \
                 reached (start it nearer, or try another friction model)",
                crate::numerics::format::format_significant(*rms, 3),
                signal.kind.unit(),
                signal.kind.key(),
                crate::numerics::format::format_significant(allowed, 3),
                signal.kind.unit(),
            ));
        }
    }
    None
}

/// The fitted signals of an identified record at every sample inside its window,
/// for `fit.csv` and `fit.svg`: the window's times, and per signal its key, unit,
/// measured and fitted values.
pub fn fitted_signals(spec: &ProblemSpec, record: &TimeRecord, answer: &Identification) -> Result<FittedRecord, Error> {
    let parameters = Parameters::of(spec, &DEFAULT_FIT)?;
    let window = window(record, spec)?;
    let drive = record.drive.as_ref().map(|m| drive_of(m, &window)).transpose()?;
    let mut fit = fit_over(&parameters, spec, &window, window.time.len(), record.relaxed_start);
    fit.driven = drive.as_ref().map(|drive| Driven {
        drive,
        initial_force: 0.0,
        force_scale: 1.0,
    });
    let mut q: Vec<f64> = answer.parameters.iter().map(|p| p.1).collect();
    if fit.driven.is_some() {
        q.push(answer.initial_spring_force.unwrap_or(0.0));
    } else if !record.relaxed_start {
        q.push(answer.time_offset.unwrap_or(0.0));
    }
    let evaluation = fit
        .evaluate(&q)
        .ok_or_else(|| Error::Numerical("the identified model has no stick-slip cycle to draw".into()))?;
    Ok(FittedRecord {
        time: window.time.to_vec(),
        signals: window
            .signals
            .iter()
            .zip(evaluation.fitted)
            .map(|(s, fitted)| FittedSignal {
                key: s.kind.key(),
                unit: s.kind.unit(),
                measured: s.values.clone(),
                fitted,
            })
            .collect(),
        velocity: None,
    })
}

/// A record beside the fitted model's signals.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedRecord {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Each fitted signal.
    pub signals: Vec<FittedSignal>,
    /// The sliding body's velocity at each sample (m/s), for a friction record,
    /// whose force is also drawn against it (the hysteresis loop).
    pub velocity: Option<Vec<f64>>,
}

/// One signal, measured and fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedSignal {
    /// `spring_force`, `position` or `drive_position`.
    pub key: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Measured values.
    pub measured: Vec<f64>,
    /// Fitted values.
    pub fitted: Vec<f64>,
}
