//! What drives the far end of the spring: an ideal velocity source, or a
//! motor under PI speed control.
//!
//! **Ideal** (no `[drive]` section, or `model = "ideal"`): the far end moves
//! at exactly `u t`, whatever the load does (the system of
//! [`crate::model::design`]).
//!
//! **Motor** (`model = "motor"`): a motor of inertia `J` (kg, or kg·m² in
//! rotary units) whose angle `θ_m` is the far end of the spring, driven by
//! the torque of a PI controller on its speed `ω_m` with set-point
//! `u = system.drive_velocity`. With `θ_l`, `ω_l` the load's position and
//! velocity (the block's `x`, `v`), `ξ = ∫₀ᵗ (u − ω_m) dt` the integrator and
//! `F_f` the friction of the design's law:
//!
//! ```text
//!     τ   = k_p (u − ω_m) + k_i ξ              (clamped to ±τ_max if torque_limit is given)
//!     T_s = k (θ_m − θ_l) + c_d (ω_m − ω_l)    (c_d = c for damper "drive", else 0)
//!     J ω̇_m = τ − T_s
//!     m ω̇_l = T_s − c_g ω_l − F_f              (c_g = c for damper "ground", else 0)
//!     ξ̇   = u − ω_m, held (ξ̇ = 0) while the torque is at its limit
//! ```
//!
//! The integrator is held while saturated (conditional integration): a
//! motor at its torque limit does not wind up its integrator, so it leaves
//! the limit as soon as the proportional term would. The load sticks truly
//! (`ω_l = 0` while `|T_s| ≤ F_s`, stiction and Stribeck) or through the
//! LuGre bristles, as with the ideal drive. Everything starts at rest:
//! angles, speeds and integrator 0, the set-point `u` from `t = 0`.
//!
//! As `k_p`, `k_i → ∞` the motor follows `u` exactly and the system tends to
//! the ideal drive's.

use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::numerics::format::format_shortest;

/// The drive models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum DriveModel {
    /// An ideal velocity source: the far end of the spring moves at `u`.
    #[default]
    Ideal,
    /// A motor of inertia `J` under PI speed control.
    Motor,
}

impl DriveModel {
    /// Its name in problem files and output (`ideal`, `motor`).
    pub fn name(self) -> &'static str {
        match self {
            DriveModel::Ideal => "ideal",
            DriveModel::Motor => "motor",
        }
    }
}

/// The `[drive]` section as written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    description = "`[drive]`: what drives the far end of the spring. Without it, or with `model = \"ideal\"`, an \
                   ideal velocity source at `system.drive_velocity`; with `model = \"motor\"` a motor of inertia \
                   `inertia` under PI speed control (`kp`, `ki`, optional `torque_limit`), whose set-point is \
                   `system.drive_velocity`.",
    transform = drive_schema
)]
pub struct DriveSpec {
    /// Drive model, default `ideal`.
    pub model: Option<DriveModel>,
    /// Motor inertia `J` (kg; kg·m² in rotary units), > 0: `motor`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub inertia: Option<f64>,
    /// Proportional gain `k_p` of the speed loop (N·s/m; N·m·s/rad in rotary units), > 0: `motor`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub kp: Option<f64>,
    /// Integral gain `k_i` of the speed loop (N/m; N·m/rad in rotary units), ≥ 0: `motor`.
    #[schemars(range(min = 0))]
    pub ki: Option<f64>,
    /// The motor's torque (force) limit `τ_max` (N; N·m in rotary units), > the
    /// static friction `F_s`: `motor`, default none. The integrator is held while
    /// the torque is at the limit.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub torque_limit: Option<f64>,
}

/// The schema's rules for `[drive]`: the keys the motor requires, and no motor key without it.
fn drive_schema(schema: &mut schemars::Schema) {
    let refused: serde_json::Map<String, serde_json::Value> = MOTOR_KEYS
        .iter()
        .map(|(key, _)| (key.to_string(), serde_json::Value::Bool(false)))
        .collect();
    schema.insert(
        "allOf".into(),
        serde_json::json!([{
            "description": "model = \"motor\" requires inertia, kp and ki; the ideal drive (the default) takes none of the motor's keys.",
            "if": { "properties": { "model": { "const": DriveModel::Motor.name() } }, "required": ["model"] },
            "then": { "required": ["inertia", "kp", "ki"] },
            "else": { "properties": refused }
        }]),
    );
}

/// A motor under PI speed control, validated: every value finite and in range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motor {
    /// Inertia `J` (kg), > 0.
    pub inertia: f64,
    /// Proportional gain `k_p` (N·s/m), > 0.
    pub kp: f64,
    /// Integral gain `k_i` (N/m), ≥ 0.
    pub ki: f64,
    /// Torque limit `τ_max` (N), > `F_s`; `None` for none.
    pub torque_limit: Option<f64>,
}

impl Motor {
    /// The controller's torque at speed error `error = u − ω_m` and
    /// integrator `xi`, before the limit.
    pub fn demand(&self, error: f64, xi: f64) -> f64 {
        self.kp * error + self.ki * xi
    }

    /// The torque delivered for a demand: clamped to the limit.
    pub fn delivered(&self, demand: f64) -> f64 {
        match self.torque_limit {
            Some(limit) => demand.clamp(-limit, limit),
            None => demand,
        }
    }
}

/// What drives the far end of the spring, validated.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Drive {
    /// An ideal velocity source at `u`.
    #[default]
    Ideal,
    /// A motor under PI speed control with set-point `u`.
    Motor(Motor),
}

impl Drive {
    /// The motor, if the drive is one.
    pub fn motor(&self) -> Option<Motor> {
        match self {
            Drive::Ideal => None,
            Drive::Motor(motor) => Some(*motor),
        }
    }

    /// Whether the drive is an ideal velocity source.
    pub fn is_ideal(&self) -> bool {
        matches!(self, Drive::Ideal)
    }
}

/// How a key's value reads from a spec.
type Read = fn(&DriveSpec) -> Option<f64>;

/// The keys of the motor model, and how each reads from a spec.
const MOTOR_KEYS: [(&str, Read); 4] = [
    ("inertia", |d| d.inertia),
    ("kp", |d| d.kp),
    ("ki", |d| d.ki),
    ("torque_limit", |d| d.torque_limit),
];

impl DriveSpec {
    /// The drive of a spec known to be valid (a sweep's proven points): the
    /// values [`DriveSpec::validate`] derives, without its checks.
    pub fn derive(&self) -> Option<Drive> {
        Some(match self.model.unwrap_or_default() {
            DriveModel::Ideal => Drive::Ideal,
            DriveModel::Motor => Drive::Motor(Motor {
                inertia: self.inertia?,
                kp: self.kp?,
                ki: self.ki?,
                torque_limit: self.torque_limit,
            }),
        })
    }

    /// Check the section against its model; `static_force` (N) bounds the
    /// torque limit. Every bad field is pushed to `errors`.
    pub fn validate(&self, static_force: Option<f64>, errors: &mut Vec<InputError>) -> Option<Drive> {
        let model = self.model.unwrap_or_default();
        if model == DriveModel::Ideal {
            let given: Vec<InputError> = MOTOR_KEYS
                .iter()
                .filter_map(|(key, value)| value(self).map(|v| (key, v)))
                .map(|(key, v)| {
                    InputError::new(
                        format!("drive.{key}"),
                        format_shortest(v),
                        "absent with drive model \"ideal\" (the default): it belongs to drive.model = \"motor\"",
                    )
                })
                .collect();
            let clean = given.is_empty();
            errors.extend(given);
            return clean.then_some(Drive::Ideal);
        }
        let before = errors.len();
        let mut number = |key: &str, value: Option<f64>, required: bool, ok: fn(f64) -> bool, allowed: &str| {
            let field = format!("drive.{key}");
            match value {
                None if required => {
                    errors.push(InputError::new(field, "missing", allowed));
                    None
                }
                None => None,
                Some(v) if v.is_finite() && ok(v) => Some(v),
                Some(v) => {
                    errors.push(InputError::new(field, format_shortest(v), allowed));
                    None
                }
            }
        };
        let inertia = number("inertia", self.inertia, true, |v| v > 0.0, "a finite number > 0 (kg)");
        let kp = number("kp", self.kp, true, |v| v > 0.0, "a finite number > 0 (N·s/m)");
        let ki = number("ki", self.ki, true, |v| v >= 0.0, "a finite number ≥ 0 (N/m)");
        let limit = number(
            "torque_limit",
            self.torque_limit,
            false,
            |v| v > 0.0,
            "a finite number > 0 (N)",
        );
        if let (Some(limit), Some(fs)) = (limit, static_force) {
            if limit <= fs {
                errors.push(InputError::new(
                    "drive.torque_limit",
                    format_shortest(limit),
                    format!(
                        "a finite number > the static friction force {} (N): a motor that cannot exceed it \
                         may never break the load away",
                        crate::numerics::format::format_significant(fs, 12)
                    ),
                ));
                return None;
            }
        }
        if errors.len() > before {
            return None;
        }
        Some(Drive::Motor(Motor {
            inertia: inertia?,
            kp: kp?,
            ki: ki?,
            torque_limit: limit,
        }))
    }
}
