//! A validated design: the parameters of the model in SI units.
//!
//! **The system.** One degree of freedom: a block of mass `m` (kg) on a rough
//! stationary surface, pulled through a spring `k` (N/m) and a viscous damper
//! `c` (N·s/m) by a driver that moves at constant velocity `u` (m/s), so its
//! position is `u t`. At `t = 0` the spring is relaxed and the block at rest.
//! With `x` the block's position and `F` the friction force,
//!
//! ```text
//!     m ẍ = k (u t − x) + c (u − ẋ) − F      damper "drive" (default): between driver and block
//!     m ẍ = k (u t − x) − c ẋ       − F      damper "ground": between block and surface
//! ```
//!
//! The "ground" placement is where the LuGre paper's viscous term `σ2 v`
//! acts. For the stiction model both placements give the same steady
//! stick-slip cycle but different freezing times: the damper force `c u` of a
//! "drive" damper acts on the block while it is stuck.
//!
//! **Parameters.** The damping is given either as `c` or as the damping ratio
//! `ζ = c / (2 √(k m))` ([`critical_damping`] is `2 √(k m)`); the kinetic
//! (Coulomb) friction as `F_c` or as `F_c = μ m g` (`g` = 9.81 m/s² unless
//! set); the static friction as `F_s` or as `F_s = static_ratio · F_c`,
//! `static_ratio ≥ 1`. Each of these is an either-or pair
//! ([`EXCLUSIVE_PAIRS`]): exactly one of the two is written, and setting one
//! (`--set`, a sweep axis) clears the other.
//!
//! [`DesignSpec`] is what a user writes (the `[system]` and `[friction]`
//! sections of a problem file, with their either-or pairs); [`Design`] is what
//! the engines take, and it cannot hold a bad design: its only constructor is
//! [`DesignSpec::validate`].

use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::model::drive::{Drive, DriveSpec};
use crate::model::friction::{Friction, FrictionLaw, FrictionModel};
use crate::model::units::{Units, QUANTITIES};
use crate::numerics::format::{format_shortest, format_significant};

/// Standard gravity (m/s²), the default of `system.gravity`.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// Where the viscous damper acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum DamperPlacement {
    /// Between driver and block: `m ẍ = k (y − x) + c (u − v) − F_f` (the reference paper's Eq. 1).
    #[default]
    Drive,
    /// Between block and ground: `m ẍ = k (y − x) − c v − F_f` (the LuGre paper's `σ2 v`).
    Ground,
}

impl DamperPlacement {
    /// Its name in problem files and output (`drive`, `ground`).
    pub fn name(self) -> &'static str {
        match self {
            DamperPlacement::Drive => "drive",
            DamperPlacement::Ground => "ground",
        }
    }
}

/// The `[system]` section as written: every field optional so that a missing
/// one is reported by name.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    description = "`[system]`: the block, spring, damper and drive. Required: `mass`, `stiffness`, \
                   `drive_velocity` and one of `damping_ratio` or `damping`.",
    transform = system_schema
)]
pub struct SystemSpec {
    /// Block mass `m` (kg), > 0.
    #[schemars(required, extend("exclusiveMinimum" = 0))]
    pub mass: Option<f64>,
    /// Spring stiffness `k` (N/m), > 0.
    #[schemars(required, extend("exclusiveMinimum" = 0))]
    pub stiffness: Option<f64>,
    /// Damping ratio `ζ = c / (2 √(k m))` (–), ≥ 0. Exclusive with `damping`.
    #[schemars(range(min = 0))]
    pub damping_ratio: Option<f64>,
    /// Viscous damping `c` (N·s/m), ≥ 0. Exclusive with `damping_ratio`.
    #[schemars(range(min = 0))]
    pub damping: Option<f64>,
    /// Driver velocity `u` (m/s), > 0.
    #[schemars(required, extend("exclusiveMinimum" = 0))]
    pub drive_velocity: Option<f64>,
    /// Damper placement, default `drive`.
    pub damper: Option<DamperPlacement>,
    /// Gravitational acceleration `g` (m/s²), > 0, default 9.81; used by `friction.mu`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub gravity: Option<f64>,
    /// The units the file names its quantities in, default `linear` (kg, N/m,
    /// N·s/m, m/s, N); `rotary` names them as a rotating system (`inertia` in
    /// kg·m², N·m/rad, N·m·s/rad, `drive_speed` in rad/s or `drive_speed_rpm`,
    /// `kinetic_torque` and `static_torque` in N·m). A key of the other units is refused.
    pub units: Option<Units>,
}

/// The `[friction]` section as written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    description = "`[friction]`: the friction model and its forces. Required: one of `mu` or \
                   `kinetic_force`, one of `static_ratio` or `static_force`, and the keys the model \
                   needs (`stribeck_velocity` for stribeck; `stribeck_velocity`, `sigma0`, `sigma1` and \
                   `sigma2` for lugre).",
    transform = friction_schema
)]
pub struct FrictionSpec {
    /// Friction model, default `stiction`.
    pub model: Option<FrictionModel>,
    /// Friction coefficient `μ` (–), > 0, giving `F_c = μ m g`. Exclusive with `kinetic_force`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub mu: Option<f64>,
    /// Kinetic friction force `F_c` (N), > 0. Exclusive with `mu`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub kinetic_force: Option<f64>,
    /// Ratio `F_s / F_c` (–), ≥ 1. Exclusive with `static_force`.
    #[schemars(range(min = 1))]
    pub static_ratio: Option<f64>,
    /// Static friction force `F_s` (N), ≥ `F_c`. Exclusive with `static_ratio`.
    #[schemars(
        description = "Static friction force `F_s` (N), ≥ `F_c` (the kinetic force, given or `μ m g`: a rule \
                       between fields that the schema checks only as > 0). Exclusive with `static_ratio`.",
        extend("exclusiveMinimum" = 0)
    )]
    pub static_force: Option<f64>,
    /// Stribeck velocity `v_s` (m/s), > 0: `stribeck` and `lugre`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub stribeck_velocity: Option<f64>,
    /// Stribeck exponent `δ` (–), > 0, default 2: `stribeck`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub stribeck_exponent: Option<f64>,
    /// Viscous friction `σ_v` (N·s/m), ≥ 0, default 0: `stribeck`. With
    /// `system.damping` at most 1e4 · 2 √(k m) for the numerical engine.
    #[schemars(range(min = 0))]
    pub viscous: Option<f64>,
    /// Bristle stiffness `σ0` (N/m), > 0: `lugre`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub sigma0: Option<f64>,
    /// Bristle damping `σ1` (N·s/m), ≥ 0: `lugre`.
    #[schemars(range(min = 0))]
    pub sigma1: Option<f64>,
    /// Viscous friction `σ2` (N·s/m), ≥ 0: `lugre`. With `system.damping` at
    /// most 1e4 · 2 √(k m) for the numerical engine.
    #[schemars(range(min = 0))]
    pub sigma2: Option<f64>,
    /// Below this `|v|` (m/s) a LuGre block counts as stuck, > 0, default 1e-4: `lugre`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub stuck_velocity: Option<f64>,
}

/// The schema's rule for the either-or pairs of `section` (`system`,
/// `friction`): exactly one field of each pair, a field's rotary name
/// standing for it.
fn one_of_each_pair(schema: &mut schemars::Schema, section: &str) {
    let field = |path: &'static str| path.strip_prefix(section).and_then(|p| p.strip_prefix('.'));
    let rules = EXCLUSIVE_PAIRS.iter().filter_map(|&(a, b)| {
        let (a, b) = (field(a)?, field(b)?);
        let names: Vec<&str> = [a, b].into_iter().flat_map(|key| key_names(section, key)).collect();
        let required: Vec<serde_json::Value> = names.iter().map(|n| serde_json::json!({ "required": [n] })).collect();
        Some(serde_json::json!({
            "description": format!("Exactly one of `{}` (a [sweep] or [envelope] axis of either replaces this value at each point, but the fixed design must be valid on its own).", names.join("` and `")),
            "oneOf": required
        }))
    });
    all_of(schema, rules);
}

/// A key of `section` and its rotary name where it has another.
fn key_names(section: &str, key: &'static str) -> Vec<&'static str> {
    let rotary = QUANTITIES
        .iter()
        .find(|q| q.0.strip_prefix(section).and_then(|p| p.strip_prefix('.')) == Some(key))
        .and_then(|q| q.1)
        .and_then(|r| r.strip_prefix(section)?.strip_prefix('.'))
        .filter(|r| *r != key);
    std::iter::once(key).chain(rotary).collect()
}

/// Add the rotary names of `section`'s keys to its schema's properties: each
/// a copy of its linear key's, its description in rotary units. Returns the
/// keys each units refuses (the other's names).
pub(crate) fn rotary_properties(
    schema: &mut schemars::Schema,
    section: &str,
) -> (Vec<&'static str>, Vec<&'static str>) {
    let (mut linear_only, mut rotary_only) = (Vec::new(), Vec::new());
    let Some(serde_json::Value::Object(properties)) = schema.get_mut("properties") else {
        return (linear_only, rotary_only);
    };
    for (linear, rotary, _, _) in QUANTITIES {
        let Some(key) = linear.strip_prefix(section).and_then(|p| p.strip_prefix('.')) else {
            continue;
        };
        let rotary = rotary.and_then(|r| r.strip_prefix(section)?.strip_prefix('.'));
        if rotary == Some(key) {
            continue;
        }
        linear_only.push(key);
        let (Some(rotary), Some(mut property)) = (rotary, properties.get(key).cloned()) else {
            continue;
        };
        if let Some(serde_json::Value::String(text)) = property.get_mut("description") {
            *text = format!(
                "{} In rotary units (`system.units = \"rotary\"`) for `{key}`.",
                Units::Rotary.speak_text(text)
            );
        }
        rotary_only.push(rotary);
        properties.insert(rotary.to_string(), property);
    }
    (linear_only, rotary_only)
}
/// Append `rules` to the `allOf` of `schema`.
fn all_of(schema: &mut schemars::Schema, rules: impl IntoIterator<Item = serde_json::Value>) {
    let list = schema
        .ensure_object()
        .entry("allOf")
        .or_insert_with(|| serde_json::Value::Array(Vec::new()));
    if let serde_json::Value::Array(list) = list {
        list.extend(rules);
    }
}

/// The schema of `[system]`: the either-or pairs, the rotary names and which
/// units require and refuse which keys.
fn system_schema(schema: &mut schemars::Schema) {
    one_of_each_pair(schema, "system");
    let (linear_only, mut rotary_only) = rotary_properties(schema, "system");
    let rpm = crate::model::units::DRIVE_SPEED_RPM.trim_start_matches("system.");
    if let Some(serde_json::Value::Object(properties)) = schema.get_mut("properties") {
        properties.insert(
            rpm.to_string(),
            serde_json::json!({
                "description": "Drive speed in rpm (rotary units), > 0: `drive_speed = drive_speed_rpm · 2π/60`. Exclusive with `drive_speed`.",
                "type": "number",
                "exclusiveMinimum": 0
            }),
        );
    }
    rotary_only.push(rpm);
    let refuse = |keys: &[&str]| -> serde_json::Map<String, serde_json::Value> {
        keys.iter()
            .map(|k| (k.to_string(), serde_json::Value::Bool(false)))
            .collect()
    };
    // The keys every design needs, in the units' names.
    let linear_required = schema.remove("required").unwrap_or_else(|| serde_json::json!([]));
    let rotary_required: Vec<&str> = ["system.mass", "system.stiffness"]
        .iter()
        .map(|p| Units::Rotary.path(p).trim_start_matches("system."))
        .collect();
    all_of(
        schema,
        [serde_json::json!({
            "description": "Rotary units name the load's inertia, the drive speed (in rad/s or rpm, exactly one) and the torques; linear units the mass, drive velocity and forces. Each refuses the other's keys.",
            "if": { "properties": { "units": { "const": Units::Rotary.name() } }, "required": ["units"] },
            "then": {
                "properties": refuse(&linear_only),
                "required": rotary_required,
                "oneOf": [{ "required": ["drive_speed"] }, { "required": [rpm] }]
            },
            "else": { "properties": refuse(&rotary_only), "required": linear_required }
        })],
    );
}

/// The schema's rules for `[friction]`: the either-or pairs, and for each
/// model the keys it requires and the keys of other models it refuses
/// ([`MODEL_KEYS`]).
fn friction_schema(schema: &mut schemars::Schema) {
    one_of_each_pair(schema, "friction");
    // Which units a friction key belongs to is `system.units`'s, checked by the reader.
    rotary_properties(schema, "friction");
    let rules = FRICTION_MODELS.iter().map(|&model| {
        // A required key in either units' name.
        let required: Vec<serde_json::Value> = MODEL_KEYS
            .iter()
            .filter(|(_, _, _, needs)| needs.contains(&model))
            .map(|(key, _, _, _)| {
                let names: Vec<serde_json::Value> = key_names("friction", key)
                    .into_iter()
                    .map(|n| serde_json::json!({ "required": [n] }))
                    .collect();
                serde_json::json!({ "anyOf": names })
            })
            .collect();
        let refused: serde_json::Map<String, serde_json::Value> = MODEL_KEYS
            .iter()
            .filter(|(_, _, takes, _)| !takes.contains(&model))
            .flat_map(|(key, _, _, _)| key_names("friction", key))
            .map(|key| (key.to_string(), serde_json::Value::Bool(false)))
            .collect();
        // Without `model` the default model applies.
        let condition = if model == FrictionModel::default() {
            serde_json::json!({ "properties": { "model": { "const": model.name() } } })
        } else {
            serde_json::json!({ "properties": { "model": { "const": model.name() } }, "required": ["model"] })
        };
        let mut then = serde_json::json!({ "properties": refused });
        if !required.is_empty() {
            then["allOf"] = required.into();
        }
        serde_json::json!({
            "description": format!("The keys that model = \"{}\" requires, and those of other models it refuses.", model.name()),
            "if": condition,
            "then": then
        })
    });
    all_of(schema, rules);
}

/// Every friction model.
const FRICTION_MODELS: [FrictionModel; 3] = [FrictionModel::Stiction, FrictionModel::Stribeck, FrictionModel::Lugre];

// A new model fails to compile here until it is in FRICTION_MODELS and MODEL_KEYS.
const _: () = match FrictionModel::Stiction {
    FrictionModel::Stiction | FrictionModel::Stribeck | FrictionModel::Lugre => (),
};

/// The keys of each friction model beyond the forces: the key, its value,
/// the models that take it, and the models that require it (the others
/// have a default).
type ModelKey = (
    &'static str,
    fn(&FrictionSpec) -> Option<f64>,
    &'static [FrictionModel],
    &'static [FrictionModel],
);

/// The keys of each friction model beyond the forces ([`ModelKey`]).
const MODEL_KEYS: [ModelKey; 7] = {
    use FrictionModel::{Lugre, Stribeck};
    [
        (
            "stribeck_velocity",
            |f| f.stribeck_velocity,
            &[Stribeck, Lugre],
            &[Stribeck, Lugre],
        ),
        ("stribeck_exponent", |f| f.stribeck_exponent, &[Stribeck], &[]),
        ("viscous", |f| f.viscous, &[Stribeck], &[]),
        ("sigma0", |f| f.sigma0, &[Lugre], &[Lugre]),
        ("sigma1", |f| f.sigma1, &[Lugre], &[Lugre]),
        ("sigma2", |f| f.sigma2, &[Lugre], &[Lugre]),
        ("stuck_velocity", |f| f.stuck_velocity, &[Lugre], &[]),
    ]
};

/// A design as written by a user.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct DesignSpec {
    /// The `[system]` section.
    pub system: SystemSpec,
    /// The `[friction]` section.
    pub friction: FrictionSpec,
    /// The `[drive]` section (default: the ideal drive).
    pub drive: DriveSpec,
}

/// The critical damping `2 √(k m)` (N·s/m) of stiffness `k` (N/m) and mass
/// `m` (kg): the viscous damping `c` of damping ratio `ζ = 1`, so that
/// `c = ζ · critical_damping(k, m)`. The roots are taken apart: `k m`
/// overflows for k = m = 1e155, whose `√(k m)` = 1e155 is a plain double.
pub fn critical_damping(stiffness: f64, mass: f64) -> f64 {
    2.0 * root_product(stiffness, mass)
}

/// `√(a b)` of positive `a` and `b` without forming `a b`, which overflows or
/// underflows long before its root does.
fn root_product(a: f64, b: f64) -> f64 {
    a.sqrt() * b.sqrt()
}

/// The either-or pairs of the problem format: giving one replaces the other.
pub const EXCLUSIVE_PAIRS: [(&str, &str); 3] = [
    ("system.damping_ratio", "system.damping"),
    ("friction.mu", "friction.kinetic_force"),
    ("friction.static_ratio", "friction.static_force"),
];

/// A validated design in SI units. Every field is finite and in range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    mass: f64,
    stiffness: f64,
    damping: f64,
    drive_velocity: f64,
    damper: DamperPlacement,
    gravity: f64,
    friction: Friction,
    drive: Drive,
    units: Units,
}

impl Design {
    /// Block mass `m` (kg).
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// Spring stiffness `k` (N/m).
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }
    /// Viscous damping `c` (N·s/m).
    pub fn damping(&self) -> f64 {
        self.damping
    }
    /// Damping ratio `ζ = c / (2 √(k m))` (–).
    pub fn damping_ratio(&self) -> f64 {
        self.damping / critical_damping(self.stiffness, self.mass)
    }
    /// Undamped natural angular frequency `ω = √(k/m)` (rad/s).
    pub fn natural_frequency(&self) -> f64 {
        (self.stiffness / self.mass).sqrt()
    }
    /// Driver velocity `u` (m/s).
    pub fn drive_velocity(&self) -> f64 {
        self.drive_velocity
    }
    /// Where the viscous damper acts (to the drive or to ground).
    pub fn damper(&self) -> DamperPlacement {
        self.damper
    }
    /// Gravitational acceleration `g` (m/s²), which relates `friction.mu` to `F_c`.
    pub fn gravity(&self) -> f64 {
        self.gravity
    }
    /// The friction law and its forces.
    pub fn friction(&self) -> Friction {
        self.friction
    }
    /// What drives the spring: the ideal velocity source or a motor ([`crate::model::drive`]).
    pub fn drive(&self) -> Drive {
        self.drive
    }
    /// The units its file names the quantities in: the numbers are SI-linear
    /// whatever they are ([`crate::model::units`]).
    pub fn units(&self) -> Units {
        self.units
    }
    /// This design driven by `drive` instead.
    pub fn with_drive(self, drive: Drive) -> Design {
        Design { drive, ..self }
    }
    /// Check that the design's derived scales (natural period, freezing time
    /// `F_s/(k u)`, stretch `F_s/k`, damping ratio and rate, friction drop β)
    /// fit `f64`, as every simulation needs.
    pub fn check_time_scales(&self) -> Result<(), InputError> {
        check_scales(self)
    }

    /// `c + dF/dv` at `v = u` (N·s/m): steady sliding is linearly unstable
    /// where the sliding friction falls faster than the damping holds it.
    pub fn sliding_stability_margin(&self) -> f64 {
        self.damping + self.friction.sliding_slope(self.drive_velocity)
    }

    /// Whether the design is the stiction model driven by the ideal drive:
    /// the system whose motion has the closed form of [`crate::engine::exact`],
    /// and on which the shortcuts proven for it (the universal chart ζ*(β), the
    /// monotone envelope, the exact sticking time) may be used.
    pub fn is_ideal_stiction(&self) -> bool {
        self.friction.model() == FrictionModel::Stiction && self.drive.is_ideal()
    }

    /// The dimensionless friction drop `β = (F_s − F_c) / (u √(k m))`.
    pub fn friction_drop(&self) -> f64 {
        (self.friction.static_force() - self.friction.kinetic_force())
            / (self.drive_velocity * root_product(self.stiffness, self.mass))
    }
}

fn required(value: Option<f64>, field: &str, allowed: &str) -> Result<f64, InputError> {
    value.ok_or_else(|| InputError::new(field, "missing", allowed))
}

/// `value` if it is finite and `ok`; the message is only written for an
/// error, so that checking a valid design allocates nothing.
fn check(value: f64, field: &str, ok: bool, allowed: impl std::fmt::Display) -> Result<f64, InputError> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(InputError::new(field, format_shortest(value), allowed.to_string()))
    }
}

/// Derived time scales, ratios and lengths of a simulated design must lie
/// within this range: beyond it they overflow or underflow `f64` (a freezing
/// time of 1e400 s is infinite).
const SCALE_RANGE: (f64, f64) = (1e-300, 1e300);

/// The damping ratio and rate `c/m` at most: the closed form multiplies the
/// rate by the break-away acceleration, which grows with it (ζ = 1e300 gave
/// NaN positions).
const DAMPING_LIMIT: f64 = 1e150;

/// `Err` unless the derived quantity `10^log10` lies in `[lo, hi]` (no lower
/// end when `lo` is `None`).
fn scale(
    log10: f64,
    (lo, hi): (Option<f64>, f64),
    fields: &[(&str, f64)],
    what: &str,
    unit: &str,
) -> Result<(), InputError> {
    // The slack absorbs the rounding of the logarithms at the range's ends.
    if log10 <= hi.log10() + 1e-9 && lo.is_none_or(|lo| log10 >= lo.log10() - 1e-9) {
        return Ok(());
    }
    let names: Vec<&str> = fields.iter().map(|f| f.0).collect();
    let values: Vec<String> = fields.iter().map(|f| format_significant(f.1, 12)).collect();
    let exponent = log10.floor();
    let magnitude = format!(
        "{}e{}",
        format_significant(10f64.powf(log10 - exponent), 2),
        exponent as i64
    );
    let range = match lo {
        Some(lo) => format!("within [{lo:e}, {hi:e}]"),
        None => format!("at most {hi:e}"),
    };
    Err(InputError::new(
        names.join(", "),
        values.join(", "),
        format!("a design whose {what} (here about {magnitude}{unit}) is {range}{unit}"),
    ))
}

/// Whether every derived scale of [`check_scales`], computed directly, lies
/// ten orders of magnitude inside its range: then the logarithms are not
/// needed (a sweep checks millions of designs). Direct computation can only
/// err by overflowing, underflowing or losing precision in a subnormal,
/// never by ten orders while staying finite and normal, so a design passed
/// here passes the exact check; any other goes on to it.
fn scales_well_inside(d: &Design) -> bool {
    const SLACK: f64 = 1e10;
    let (m, k, u, c) = (d.mass, d.stiffness, d.drive_velocity, d.damping);
    let (fc, fs) = (d.friction.kinetic_force(), d.friction.static_force());
    let inside = |x: f64, lo: f64, hi: f64| x.is_normal() && x >= lo * SLACK && x <= hi / SLACK;
    let (lo, hi) = SCALE_RANGE;
    let root_km = root_product(k, m);
    inside(2.0 * std::f64::consts::PI * (m / k).sqrt(), lo, hi)
        && inside(fs / k / u, lo, hi)
        && inside(fs / k, lo, hi)
        && (c == 0.0 || (c / (2.0 * root_km) <= DAMPING_LIMIT / SLACK && c / m <= DAMPING_LIMIT / SLACK))
        && (fs <= fc || (fs - fc) / (u * root_km) <= hi / SLACK)
}

/// Refuse to simulate designs whose derived scales overflow or underflow
/// (k = u = 1e-200 gives a freezing time of 1e400 s, infinite). Margins
/// need none of these scales, so the advisor may still search such designs.
fn check_scales(d: &Design) -> Result<(), InputError> {
    if scales_well_inside(d) {
        return Ok(());
    }
    let l = f64::log10;
    let (m, k, u, c) = (d.mass, d.stiffness, d.drive_velocity, d.damping);
    let (fc, fs) = (d.friction.kinetic_force(), d.friction.static_force());
    scale(
        l(2.0 * std::f64::consts::PI) + 0.5 * (l(m) - l(k)),
        (Some(SCALE_RANGE.0), SCALE_RANGE.1),
        &[("system.mass", m), ("system.stiffness", k)],
        "natural period 2π √(m/k)",
        " s",
    )?;
    scale(
        l(fs) - l(k) - l(u),
        (Some(SCALE_RANGE.0), SCALE_RANGE.1),
        &[
            ("friction.static_force", fs),
            ("system.stiffness", k),
            ("system.drive_velocity", u),
        ],
        "freezing-time scale F_s/(k u)",
        " s",
    )?;
    scale(
        l(fs) - l(k),
        (Some(SCALE_RANGE.0), SCALE_RANGE.1),
        &[("friction.static_force", fs), ("system.stiffness", k)],
        "spring stretch at break-away F_s/k",
        " m",
    )?;
    if c > 0.0 {
        scale(
            l(c) - l(2.0) - 0.5 * (l(k) + l(m)),
            (None, DAMPING_LIMIT),
            &[("system.damping_ratio", d.damping_ratio()), ("system.damping", c)],
            "damping ratio ζ = c/(2 √(k m))",
            "",
        )?;
        scale(
            l(c) - l(m),
            (None, DAMPING_LIMIT),
            &[("system.damping", c), ("system.mass", m)],
            "damping rate c/m",
            " 1/s",
        )?;
    }
    if fs > fc {
        scale(
            l(fs - fc) - l(u) - 0.5 * (l(k) + l(m)),
            (None, SCALE_RANGE.1),
            &[
                ("friction.static_force", fs),
                ("system.drive_velocity", u),
                ("system.stiffness", k),
                ("system.mass", m),
            ],
            "friction drop β = (F_s − F_c)/(u √(k m))",
            "",
        )?;
    }
    Ok(())
}

/// `value`, derived from the fields the user gave (`fields`, with the values
/// written), if `ok`; else an error naming those fields and the derived
/// quantity's magnitude `10^log10`, outside `[lo, f64::MAX]`: never the
/// derived field itself, which the user did not write, nor its infinity.
fn derived(
    value: f64,
    ok: bool,
    (log10, lo): (f64, Option<f64>),
    fields: &[(&str, f64)],
    what: &str,
    unit: &str,
) -> Result<f64, InputError> {
    if ok {
        return Ok(value);
    }
    scale(log10, (lo, f64::MAX), fields, what, unit)?;
    // Within the logarithms' rounding of the range's ends: the same rule, without the magnitude.
    let names: Vec<&str> = fields.iter().map(|f| f.0).collect();
    let values: Vec<String> = fields.iter().map(|f| format_significant(f.1, 12)).collect();
    Err(InputError::new(
        names.join(", "),
        values.join(", "),
        format!("a design whose {what} fits a double"),
    ))
}

fn positive(value: f64, field: &str, unit: &str) -> Result<f64, InputError> {
    check(value, field, value > 0.0, format_args!("a finite number > 0 ({unit})"))
}

fn non_negative(value: f64, field: &str, unit: &str) -> Result<f64, InputError> {
    check(value, field, value >= 0.0, format_args!("a finite number ≥ 0 ({unit})"))
}

/// The viscous damping `c` (N·s/m) of a damping ratio (`Ok`) or a coefficient (`Err`).
fn damping_of(given: Result<f64, f64>, stiffness: f64, mass: f64) -> f64 {
    match given {
        Ok(ratio) => critical_damping(stiffness, mass) * ratio,
        Err(coefficient) => coefficient,
    }
}

/// `F_c` (N) of a friction coefficient (`Ok`, `μ m g`) or a force (`Err`).
fn kinetic_force_of(given: Result<f64, f64>, mass: f64, gravity: f64) -> f64 {
    match given {
        Ok(mu) => mu * mass * gravity,
        Err(force) => force,
    }
}

/// `F_s` (N) of a ratio to `F_c` (`Ok`) or a force (`Err`).
fn static_force_of(given: Result<f64, f64>, kinetic_force: f64) -> f64 {
    match given {
        Ok(ratio) => ratio * kinetic_force,
        Err(force) => force,
    }
}

/// The one of two optional fields that is given (`Ok` the first, `Err` the
/// second); `None` when both or neither are.
fn either(first: Option<f64>, second: Option<f64>) -> Option<Result<f64, f64>> {
    match (first, second) {
        (Some(a), None) => Some(Ok(a)),
        (None, Some(b)) => Some(Err(b)),
        _ => None,
    }
}

/// Exactly one of two optional fields; returns which one was given.
fn one_of(
    first: Option<f64>,
    second: Option<f64>,
    (first_name, second_name): (&str, &str),
) -> Result<Result<f64, f64>, InputError> {
    match either(first, second) {
        Some(given) => Ok(given),
        None => Err(InputError::new(
            format!("{first_name} / {second_name}"),
            if first.is_some() { "both given" } else { "neither given" },
            format!("exactly one of {first_name} or {second_name}"),
        )),
    }
}

/// The keys of each friction model beyond the forces, checked against the model.
fn friction_law(f: &FrictionSpec, model: FrictionModel) -> Result<FrictionLaw, InputError> {
    let keys = MODEL_KEYS
        .iter()
        .map(|&(key, value, models, _)| (key, value(f), models));
    for (key, value, models) in keys {
        if let Some(v) = value {
            if !models.contains(&model) {
                let owners: Vec<&str> = models.iter().map(|m| m.name()).collect();
                return Err(InputError::new(
                    format!("friction.{key}"),
                    format_shortest(v),
                    format!(
                        "absent with model = \"{}\" (it belongs to model {})",
                        model.name(),
                        owners.join(" or ")
                    ),
                ));
            }
        }
    }
    let need = |value: Option<f64>, key: &str, unit: &str| {
        let field = format!("friction.{key}");
        positive(
            required(value, &field, &format!("a finite number > 0 ({unit})"))?,
            &field,
            unit,
        )
    };
    let optional_non_negative = |value: Option<f64>, key: &str, unit: &str, default: f64| {
        non_negative(value.unwrap_or(default), &format!("friction.{key}"), unit)
    };
    Ok(match model {
        FrictionModel::Stiction => FrictionLaw::Stiction,
        FrictionModel::Stribeck => FrictionLaw::Stribeck {
            velocity: need(f.stribeck_velocity, "stribeck_velocity", "m/s")?,
            exponent: positive(
                f.stribeck_exponent.unwrap_or(2.0),
                "friction.stribeck_exponent",
                "dimensionless",
            )?,
            viscous: optional_non_negative(f.viscous, "viscous", "N·s/m", 0.0)?,
        },
        FrictionModel::Lugre => FrictionLaw::Lugre {
            sigma0: need(f.sigma0, "sigma0", "N/m")?,
            sigma1: non_negative(
                required(f.sigma1, "friction.sigma1", "a finite number ≥ 0 (N·s/m)")?,
                "friction.sigma1",
                "N·s/m",
            )?,
            sigma2: non_negative(
                required(f.sigma2, "friction.sigma2", "a finite number ≥ 0 (N·s/m)")?,
                "friction.sigma2",
                "N·s/m",
            )?,
            stribeck_velocity: need(f.stribeck_velocity, "stribeck_velocity", "m/s")?,
            stuck_velocity: positive(f.stuck_velocity.unwrap_or(1e-4), "friction.stuck_velocity", "m/s")?,
        },
    })
}

impl DesignSpec {
    /// [`Design::is_ideal_stiction`] as written: the stiction model (the
    /// default) and no motor. Read from the spec, for a sweep's base design that
    /// may lack the swept values.
    pub fn is_ideal_stiction(&self) -> bool {
        self.friction.model.unwrap_or_default() == FrictionModel::Stiction
            && self.drive.model.unwrap_or_default() == crate::model::drive::DriveModel::Ideal
    }

    /// The [`Design`] of a spec known to be valid, with its friction `law`:
    /// the values [`DesignSpec::validate_all`] derives, without its checks
    /// (a sweep whose every point is proven valid builds millions of them).
    /// `None` where a required field is missing or a pair is not one of two.
    pub fn derive(&self, law: FrictionLaw) -> Option<Design> {
        let (s, f) = (&self.system, &self.friction);
        let (mass, stiffness) = (s.mass?, s.stiffness?);
        let gravity = s.gravity.unwrap_or(STANDARD_GRAVITY);
        let kinetic_force = kinetic_force_of(either(f.mu, f.kinetic_force)?, mass, gravity);
        Some(Design {
            mass,
            stiffness,
            damping: damping_of(either(s.damping_ratio, s.damping)?, stiffness, mass),
            drive_velocity: s.drive_velocity?,
            damper: s.damper.unwrap_or_default(),
            gravity,
            friction: Friction::new(
                f.model.unwrap_or_default(),
                law,
                kinetic_force,
                static_force_of(either(f.static_ratio, f.static_force)?, kinetic_force),
            ),
            drive: self.drive.derive()?,
            units: s.units.unwrap_or_default(),
        })
    }

    /// Check every field and build the [`Design`]. The first bad field is reported.
    pub fn validate(&self) -> Result<Design, InputError> {
        self.validate_all().map_err(|errors| {
            errors
                .into_iter()
                .next()
                .unwrap_or_else(|| InputError::new("design", "invalid", "a valid design"))
        })
    }

    /// Check every field and build the [`Design`], or report every bad field
    /// (a field that depends on a bad one is not judged again).
    pub fn validate_all(&self) -> Result<Design, Vec<InputError>> {
        let s = &self.system;
        let f = &self.friction;
        let mut errors = Vec::new();
        let mut take = |r: Result<f64, InputError>| r.map_err(|e| errors.push(e)).ok();
        let mass = take(
            required(s.mass, "system.mass", "a finite number > 0 (kg)").and_then(|m| positive(m, "system.mass", "kg")),
        );
        let stiffness = take(
            required(s.stiffness, "system.stiffness", "a finite number > 0 (N/m)")
                .and_then(|k| positive(k, "system.stiffness", "N/m")),
        );
        let drive_velocity = take(
            required(s.drive_velocity, "system.drive_velocity", "a finite number > 0 (m/s)")
                .and_then(|u| positive(u, "system.drive_velocity", "m/s")),
        );
        let gravity = take(positive(
            s.gravity.unwrap_or(STANDARD_GRAVITY),
            "system.gravity",
            "m/s²",
        ));
        let l = f64::log10;
        let damping = match one_of(s.damping_ratio, s.damping, EXCLUSIVE_PAIRS[0]) {
            Err(e) => take(Err(e)),
            Ok(Ok(ratio)) => take(non_negative(ratio, "system.damping_ratio", "dimensionless")).and_then(|ratio| {
                let (k, m) = (stiffness?, mass?);
                let c = damping_of(Ok(ratio), k, m);
                take(derived(
                    c,
                    c.is_finite(),
                    (l(2.0 * ratio) + 0.5 * (l(k) + l(m)), None),
                    &[
                        ("system.damping_ratio", ratio),
                        ("system.stiffness", k),
                        ("system.mass", m),
                    ],
                    "damping c = 2ζ √(k m)",
                    " N·s/m",
                ))
            }),
            Ok(Err(coefficient)) => take(non_negative(coefficient, "system.damping", "N·s/m")),
        };
        // F_c's sources as the user gave them (gravity only if written), for F_c
        // and F_s; in an array, so that checking a valid design allocates nothing.
        let mut sources = [("", 0.0); 4];
        let mut given = 0;
        let kinetic_force = match one_of(f.mu, f.kinetic_force, EXCLUSIVE_PAIRS[1]) {
            Err(e) => take(Err(e)),
            Ok(Ok(mu)) => take(positive(mu, "friction.mu", "dimensionless")).and_then(|mu| {
                let (m, g) = (mass?, gravity?);
                sources[..3].copy_from_slice(&[("friction.mu", mu), ("system.mass", m), ("system.gravity", g)]);
                given = if s.gravity.is_some() { 3 } else { 2 };
                let fc = kinetic_force_of(Ok(mu), m, g);
                take(derived(
                    fc,
                    fc.is_finite() && fc > 0.0,
                    (l(mu) + l(m) + l(g), Some(f64::MIN_POSITIVE)),
                    &sources[..given],
                    "kinetic friction force F_c = μ m g",
                    " N",
                ))
            }),
            Ok(Err(force)) => {
                (sources[0], given) = (("friction.kinetic_force", force), 1);
                take(positive(force, "friction.kinetic_force", "N"))
            }
        };
        let static_force = match one_of(f.static_ratio, f.static_force, EXCLUSIVE_PAIRS[2]) {
            Err(e) => take(Err(e)),
            Ok(Ok(ratio)) => take(check(
                ratio,
                "friction.static_ratio",
                ratio >= 1.0,
                "a finite number ≥ 1 (F_s/F_c)",
            ))
            .and_then(|ratio| {
                let fc = kinetic_force?;
                let fs = static_force_of(Ok(ratio), fc);
                // The ratio first, then F_c's sources.
                sources.copy_within(..given, 1);
                sources[0] = ("friction.static_ratio", ratio);
                take(derived(
                    fs,
                    fs.is_finite(),
                    (l(ratio) + l(fc), None),
                    &sources[..=given],
                    "static friction force F_s = static_ratio · F_c",
                    " N",
                ))
            }),
            Ok(Err(force)) => match kinetic_force {
                Some(fc) => take(check(
                    force,
                    "friction.static_force",
                    force >= fc,
                    format_args!(
                        "a finite number ≥ the kinetic friction force {} (N)",
                        format_significant(fc, 12)
                    ),
                )),
                None => take(check(
                    force,
                    "friction.static_force",
                    force > 0.0,
                    "a finite number > 0 (N)",
                )),
            },
        };
        let model = f.model.unwrap_or_default();
        let law = friction_law(f, model).map_err(|e| errors.push(e)).ok();
        let drive = self.drive.validate(static_force, &mut errors);
        let (
            Some(mass),
            Some(stiffness),
            Some(drive_velocity),
            Some(gravity),
            Some(damping),
            Some(kinetic_force),
            Some(static_force),
            Some(law),
            Some(drive),
        ) = (
            mass,
            stiffness,
            drive_velocity,
            gravity,
            damping,
            kinetic_force,
            static_force,
            law,
            drive,
        )
        else {
            return Err(errors);
        };
        let design = Design {
            mass,
            stiffness,
            damping,
            drive_velocity,
            damper: s.damper.unwrap_or_default(),
            gravity,
            friction: Friction::new(model, law, kinetic_force, static_force),
            drive,
            units: s.units.unwrap_or_default(),
        };
        Ok(design)
    }
}
