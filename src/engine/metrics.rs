//! The stick-slip metrics: one definition, used by every command.
//!
//! Every engine reports the same [`Metrics`] of a motion from rest with the
//! spring relaxed, simulated until a duration `T` (s):
//!
//! | metric | unit | definition |
//! |---|---|---|
//! | `freezing_time` | s | from `t = 0` to the first break-away |
//! | `sticking_time` | s | one stick phase of the steady cycle; 0 when the block never sticks again |
//! | `slip_time` | s | the slip phase of the steady cycle, break-away to stick; none without stick-slip |
//! | `period` | s | `sticking_time + slip_time`; none without stick-slip |
//! | `frequency` | Hz | `1 / period`; none without stick-slip |
//! | `peak_velocity` | m/s | the block's largest velocity (its supremum where it is only approached) |
//! | `stick_count` | – | stick phases that begin after the first break-away and before `T` |
//! | `velocity_margin` | – | `M = v_min / u`, below |
//! | `stick_slip` | – | whether the steady motion is stick-slip: `M ≤ 0` |
//! | `sliding_stability_margin` | N·s/m | Stribeck only: `c + dF/dv` at `v = u`, below |
//! | `velocity_amplitude` | m/s | half the swing between the run's last two velocity extrema |
//! | `steady_sliding` | – | whether the motion settles to sliding at `v = u` |
//!
//! A motor drive ([`crate::model::drive`]) adds four, after these:
//!
//! | metric | unit | definition |
//! |---|---|---|
//! | `severity` | – | the stick-slip severity `(max v − min v)/(2u)` over the last swing: `velocity_amplitude / u` |
//! | `motor_speed_amplitude` | m/s | half the motor speed's swing `(max ω_m − min ω_m)/2` over the steady cycle; without stick-slip, between the run's last two motor-speed extrema |
//! | `peak_motor_torque` | N | the largest motor torque `|τ|` after the first break-away |
//! | `sliding_mode_damping` | – | the damping ratio of the least-damped mode of the linearised steady slide |
//!
//! A drive train's velocity margin is the same `v_min/u` of a motion carried
//! on with forward friction after the first break-away, defined in
//! [`crate::engine::drive_train`].
//!
//! **Velocity margin.** `v_min` is the lowest block velocity after the first
//! velocity peak of a slip that starts from rest at `F_e = F_s`, with the
//! forward-sliding dynamics carried on past `v = 0` as if the block could not
//! stick, so that `M < 0` where the real block sticks. `M` is continuous in
//! every parameter and `M > 0` exactly when there is no stick-slip (1 where
//! the velocity never falls after its peak, e.g. overdamped), which makes it
//! the constraint of the design queries; the sticking time, 0 on the whole
//! safe side and jumping there, is not.
//!
//! **Sliding stability margin.** Linearising the slide at `v = u` gives the
//! damping `c + dF/dv(u)`: where the Stribeck curve falls faster than the
//! damper holds it, steady sliding is unstable and a friction-induced
//! oscillation lasts even without sticking.
//!
//! **Steady sliding** means no stick-slip and an oscillation that decays; the
//! velocity amplitude is about 0 then, half the peak velocity for stick-slip
//! (the block rests at `v = 0`) and constant for a lasting oscillation.
//!
//! The stick-slip cycle metrics are those of the steady cycle, the one after
//! the first break-away at `F_e = F_s`; they do not depend on `T` as long as
//! the run saw that cycle. A numerical run that ended too early leaves them
//! `None`, with [`Undetermined`] saying what it did not see.

use serde::Serialize;

/// Stick-slip metrics of one design. Times in s, velocities in m/s.
///
/// The exact engine describes the motion itself, so its cycle metrics do not
/// depend on the simulated duration. A numerical run only sees what happens
/// before its end: a metric it could not observe is `None` (null in JSON,
/// empty in CSV, "—" in tables) and [`Metrics::undetermined_reason`] says why,
/// rather than a confident value that the run never saw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// From t = 0 to the first break-away (s).
    pub freezing_time: f64,
    /// Duration of one stick phase of the steady cycle (s); 0 when the block
    /// never sticks again; `None` when the run ended before a steady cycle.
    pub sticking_time: Option<f64>,
    /// Duration of the slip phase of the steady cycle (s); `None` without stick-slip.
    pub slip_time: Option<f64>,
    /// Stick + slip of the steady cycle (s); `None` without stick-slip.
    pub period: Option<f64>,
    /// `1 / period` (Hz); `None` without stick-slip.
    pub frequency: Option<f64>,
    /// The block's largest velocity (m/s), or its supremum if only approached;
    /// `None` when the run ended before the first slip's velocity peak.
    pub peak_velocity: Option<f64>,
    /// Stick phases after the first break-away within the simulated time.
    pub stick_count: u64,
    /// `v_min / u` of the free oscillation after a break-away at `F_s`: `> 0` ⇔ no stick-slip.
    pub velocity_margin: f64,
    /// Whether the steady motion is stick-slip; it follows the sign of
    /// `velocity_margin`, which does not depend on the simulated duration.
    pub stick_slip: bool,
    /// Stribeck only: `c + dF/dv` at `v = u` (N·s/m); steady sliding is
    /// linearly unstable when it is negative.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sliding_stability_margin: Option<f64>,
    /// Half the peak-to-peak swing of the velocity (m/s) over the last two
    /// velocity extrema of the run: about 0 when the motion settles to steady
    /// sliding, half the peak velocity for stick-slip (the block rests at
    /// v = 0), constant for a lasting oscillation. `None` when the run ended
    /// before a full swing.
    pub velocity_amplitude: Option<f64>,
    /// Whether the motion settles to steady sliding at `v = u`: no stick-slip
    /// and an oscillation that decays. `None` when the run was too short to tell.
    pub steady_sliding: Option<bool>,
    /// The drive train's metrics, for a motor drive; `None` for the ideal drive.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub drive: Option<DriveMetrics>,
    /// Why some metrics are `None` although they exist for the design.
    #[serde(skip)]
    pub undetermined: Option<Undetermined>,
}

/// The metrics of a motor drive ([`crate::model::drive`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DriveMetrics {
    /// The load's stick-slip severity `(max v − min v) / (2 u)` (–), as drilling
    /// engineers report it: `velocity_amplitude / u`, over the same extrema;
    /// `None` where the amplitude is.
    pub severity: Option<f64>,
    /// Half the motor speed's swing `(max ω_m − min ω_m)/2` over the steady
    /// stick-slip cycle (m/s), or without stick-slip between the run's last two
    /// motor-speed extrema; 0 for a motion that settles without one; `None`
    /// when the run was too short.
    pub motor_speed_amplitude: Option<f64>,
    /// The largest motor torque `|τ|` after the first break-away (N): what the
    /// actuator must deliver in the stick-slip cycle (the start-up, whose
    /// set-point step the controller meets with a kick `k_p u`, is left out);
    /// `None` when the run ended before a break-away.
    pub peak_motor_torque: Option<f64>,
    /// The damping ratio of the least-damped mode of the drive train's steady
    /// sliding (–), from its linearisation: ≤ 0 means steady sliding is unstable.
    pub sliding_mode_damping: f64,
}

/// The drive train's metrics, shown by `simulate` after [`OSCILLATION_METRICS`] for a motor drive.
pub const DRIVE_METRICS: [(&str, &str); 4] = [
    ("severity", ""),
    ("motor_speed_amplitude", "m/s"),
    ("peak_motor_torque", "N"),
    ("sliding_mode_damping", ""),
];

impl DriveMetrics {
    /// The values in [`DRIVE_METRICS`] order.
    pub fn values(&self) -> [MetricValue; 4] {
        [
            MetricValue::Number(self.severity),
            MetricValue::Number(self.motor_speed_amplitude),
            MetricValue::Number(self.peak_motor_torque),
            MetricValue::Number(Some(self.sliding_mode_damping)),
        ]
    }

    /// `(name, unit, value)` of each drive-train metric.
    pub fn entries(&self) -> [(&'static str, &'static str, MetricValue); 4] {
        let values = self.values();
        std::array::from_fn(|i| (DRIVE_METRICS[i].0, DRIVE_METRICS[i].1, values[i]))
    }
}

/// What a run ended before seeing, for the metrics it leaves undetermined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Undetermined {
    /// The simulated time (s).
    pub duration: f64,
    /// What the run ended before seeing.
    pub missing: Missing,
}

/// The part of the motion a run did not reach.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Missing {
    /// A complete stick-slip cycle (two break-aways and the stick between).
    SteadyCycle,
    /// Two velocity extrema after the last break-away.
    VelocitySwing,
}

impl Undetermined {
    /// The metrics the run may leave undetermined (those of them that are `None`).
    pub fn metrics(&self) -> &'static [&'static str] {
        match self.missing {
            Missing::SteadyCycle => &[
                "peak_velocity",
                "sticking_time",
                "slip_time",
                "period",
                "frequency",
                "velocity_amplitude",
                "steady_sliding",
            ],
            Missing::VelocitySwing => &["peak_velocity", "velocity_amplitude", "steady_sliding"],
        }
    }

    /// One sentence for `--verbose`, naming the metrics in `unknown`.
    fn reason(&self, unknown: &[&str]) -> String {
        let what = match self.missing {
            Missing::SteadyCycle => "a complete stick-slip cycle (two break-aways and the stick between them)",
            Missing::VelocitySwing => "two velocity extrema after the last break-away",
        };
        format!(
            "the run of {} s ended before {what}, so {} cannot be told; raise simulation.duration",
            crate::numerics::format::format_significant(self.duration, 7),
            unknown.join(", ")
        )
    }
}

/// Every metric's name and unit, in output order.
pub const METRICS: [(&str, &str); 9] = [
    ("freezing_time", "s"),
    ("sticking_time", "s"),
    ("slip_time", "s"),
    ("period", "s"),
    ("frequency", "Hz"),
    ("peak_velocity", "m/s"),
    ("stick_count", ""),
    ("velocity_margin", ""),
    ("stick_slip", ""),
];

/// The metrics of the steady oscillation, shown after [`METRICS`] by
/// `simulate` (kept out of sweep rows, whose columns stay as they were).
pub const OSCILLATION_METRICS: [(&str, &str); 2] = [("velocity_amplitude", "m/s"), ("steady_sliding", "")];

/// The metric names, in output order.
pub const METRIC_NAMES: [&str; 9] = {
    let mut names = [""; 9];
    let mut i = 0;
    while i < 9 {
        names[i] = METRICS[i].0;
        i += 1;
    }
    names
};

/// The unit of a metric (`""` for counts and ratios); `None` for an unknown name.
pub fn metric_unit(name: &str) -> Option<&'static str> {
    METRICS.iter().find(|(n, _)| *n == name).map(|(_, unit)| *unit)
}

/// A metric's value, for renderers that treat all metrics alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MetricValue {
    /// A time, frequency, velocity or ratio in the unit [`metric_unit`] gives;
    /// `None` when undetermined or absent.
    Number(Option<f64>),
    /// A count (`stick_count`).
    Count(u64),
    /// A yes/no metric (`stick_slip`, `steady_sliding` when determined).
    Flag(bool),
}

impl Metrics {
    /// Why some metrics are undetermined (the run was too short to see
    /// them); `None` when every metric is known.
    pub fn undetermined_reason(&self) -> Option<String> {
        let unknown: Vec<&str> = self
            .entries()
            .into_iter()
            .chain(self.oscillation_entries())
            .filter(|&(name, _, value)| value == MetricValue::Number(None) && self.is_undetermined(name))
            .map(|(name, _, _)| name)
            .collect();
        self.undetermined.map(|u| u.reason(&unknown))
    }

    /// Whether metric `name`, if `None`, is so because the run was too short to see it.
    pub fn is_undetermined(&self, name: &str) -> bool {
        self.undetermined.is_some_and(|u| u.metrics().contains(&name))
    }

    /// The steady-oscillation metrics, in [`OSCILLATION_METRICS`] order.
    pub fn oscillation_values(&self) -> [MetricValue; 2] {
        [
            MetricValue::Number(self.velocity_amplitude),
            match self.steady_sliding {
                Some(b) => MetricValue::Flag(b),
                None => MetricValue::Number(None),
            },
        ]
    }

    /// `(name, unit, value)` of the steady-oscillation metrics.
    pub fn oscillation_entries(&self) -> [(&'static str, &'static str, MetricValue); 2] {
        let values = self.oscillation_values();
        std::array::from_fn(|i| (OSCILLATION_METRICS[i].0, OSCILLATION_METRICS[i].1, values[i]))
    }

    /// Every metric's value, in [`METRICS`] order.
    pub fn values(&self) -> [MetricValue; 9] {
        use MetricValue::*;
        [
            Number(Some(self.freezing_time)),
            Number(self.sticking_time),
            Number(self.slip_time),
            Number(self.period),
            Number(self.frequency),
            Number(self.peak_velocity),
            Count(self.stick_count),
            Number(Some(self.velocity_margin)),
            Flag(self.stick_slip),
        ]
    }

    /// `(name, unit, value)` for every metric, in [`METRICS`] order.
    pub fn entries(&self) -> [(&'static str, &'static str, MetricValue); 9] {
        let values = self.values();
        std::array::from_fn(|i| (METRICS[i].0, METRICS[i].1, values[i]))
    }

    /// `(name, unit, value)` of [`METRICS`], then of [`DRIVE_METRICS`] for a
    /// motor drive: the metrics set side by side (`compare`).
    pub fn entries_with_drive(&self) -> Vec<(&'static str, &'static str, MetricValue)> {
        let drive = self.drive.iter().flat_map(|d| d.entries());
        self.entries().into_iter().chain(drive).collect()
    }

    /// A metric of [`Metrics::entries_with_drive`] as a number (counts as
    /// themselves, flags as 0 or 1); `None` where it is undefined, the name is
    /// unknown or a drive metric's design has no motor.
    pub fn value(&self, name: &str) -> Option<f64> {
        let (_, _, value) = self.entries_with_drive().into_iter().find(|(n, _, _)| *n == name)?;
        match value {
            MetricValue::Number(x) => x,
            MetricValue::Count(n) => Some(n as f64),
            MetricValue::Flag(b) => Some(f64::from(u8::from(b))),
        }
    }
}
