//! The stick-slip metrics (DESIGN §4): one definition, used by every command.

use serde::Serialize;

use crate::exact::Motion;

/// Stick-slip metrics of one design. Times in s, velocities in m/s.
///
/// All quantities describe the motion itself and are exact for the stiction
/// model; only `stick_count` depends on the simulated duration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// From t = 0 to the first break-away (s).
    pub freezing_time: f64,
    /// Duration of one stick phase of the steady cycle (s); 0 when the block never sticks again.
    pub sticking_time: f64,
    /// Duration of the slip phase of the steady cycle (s); `None` without stick-slip.
    pub slip_time: Option<f64>,
    /// Stick + slip of the steady cycle (s); `None` without stick-slip.
    pub period: Option<f64>,
    /// `1 / period` (Hz); `None` without stick-slip.
    pub frequency: Option<f64>,
    /// The block's largest velocity (m/s), or its supremum if only approached.
    pub peak_velocity: f64,
    /// Stick phases after the first break-away within the simulated time.
    pub stick_count: u64,
    /// `v_min / u` of the free oscillation after a break-away at `F_s`: `> 0` ⇔ no stick-slip.
    pub velocity_margin: f64,
    /// Whether the steady motion is stick-slip.
    pub stick_slip: bool,
    /// Stribeck only: `c + dF/dv` at `v = u` (N·s/m); steady sliding is
    /// linearly unstable when it is negative.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sliding_stability_margin: Option<f64>,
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
    Number(Option<f64>),
    Count(u64),
    Flag(bool),
}

impl Metrics {
    /// Metrics of an exact motion simulated until `duration` (s).
    pub fn of_motion(motion: &Motion, duration: f64) -> Self {
        let cycle = motion.steady_cycle();
        Metrics {
            freezing_time: motion.freezing_time,
            sticking_time: cycle.map_or(0.0, |c| c.sticking_time),
            slip_time: cycle.map(|c| c.slip_time),
            period: cycle.map(|c| c.period()),
            frequency: cycle.map(|c| 1.0 / c.period()),
            peak_velocity: motion.peak_velocity(),
            stick_count: motion.stick_count(duration),
            velocity_margin: motion.steady_slip.velocity_margin,
            stick_slip: cycle.is_some(),
            sliding_stability_margin: None,
        }
    }

    /// Every metric's value, in [`METRICS`] order.
    pub fn values(&self) -> [MetricValue; 9] {
        use MetricValue::*;
        [
            Number(Some(self.freezing_time)),
            Number(Some(self.sticking_time)),
            Number(self.slip_time),
            Number(self.period),
            Number(self.frequency),
            Number(Some(self.peak_velocity)),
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

    /// A metric as a number (counts as themselves, flags as 0 or 1); `None`
    /// where it is undefined or the name is unknown.
    pub fn value(&self, name: &str) -> Option<f64> {
        let i = METRIC_NAMES.iter().position(|n| *n == name)?;
        match self.values()[i] {
            MetricValue::Number(x) => x,
            MetricValue::Count(n) => Some(n as f64),
            MetricValue::Flag(b) => Some(f64::from(u8::from(b))),
        }
    }
}
