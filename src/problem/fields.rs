//! Parameter ids: the numeric fields of a problem that sweeps, envelopes and
//! the design advisor vary, named by their problem-file paths. Resolving a
//! path once to a [`Field`] lets a sweep set millions of points without
//! touching TOML.

use std::fmt;

use crate::error::{InputError, Place};
use crate::model::design::{Design, EXCLUSIVE_PAIRS};
use crate::problem::scenario::Scenario;

/// A numeric field of a problem file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Field {
    /// `system.mass`, block mass `m` (kg).
    Mass,
    /// `system.stiffness`, spring stiffness `k` (N/m).
    Stiffness,
    /// `system.damping_ratio`, `ζ = c / (2 √(k m))` (–); pair of [`Field::Damping`].
    DampingRatio,
    /// `system.damping`, viscous damping `c` (N·s/m); pair of [`Field::DampingRatio`].
    Damping,
    /// `system.drive_velocity`, driver velocity `u` (m/s).
    DriveVelocity,
    /// `system.gravity`, gravitational acceleration `g` (m/s²).
    Gravity,
    /// `friction.mu`, friction coefficient `μ = F_c / (m g)` (–); pair of [`Field::KineticForce`].
    Mu,
    /// `friction.kinetic_force`, `F_c` (N); pair of [`Field::Mu`].
    KineticForce,
    /// `friction.static_ratio`, `F_s / F_c` (–); pair of [`Field::StaticForce`].
    StaticRatio,
    /// `friction.static_force`, `F_s` (N); pair of [`Field::StaticRatio`].
    StaticForce,
    /// `drive.inertia`, the motor inertia `J` (kg).
    DriveInertia,
    /// `drive.kp`, the speed loop's proportional gain `k_p` (N·s/m).
    DriveKp,
    /// `drive.ki`, the speed loop's integral gain `k_i` (N/m).
    DriveKi,
    /// `drive.torque_limit`, the motor's torque limit `τ_max` (N).
    DriveTorqueLimit,
    /// `simulation.duration`, the simulated time (s).
    Duration,
}

/// Every field with its path and unit, in a fixed order.
pub const FIELDS: [(Field, &str, &str); 15] = [
    (Field::Mass, "system.mass", "kg"),
    (Field::Stiffness, "system.stiffness", "N/m"),
    (Field::DampingRatio, "system.damping_ratio", "–"),
    (Field::Damping, "system.damping", "N·s/m"),
    (Field::DriveVelocity, "system.drive_velocity", "m/s"),
    (Field::Gravity, "system.gravity", "m/s²"),
    (Field::Mu, "friction.mu", "–"),
    (Field::KineticForce, "friction.kinetic_force", "N"),
    (Field::StaticRatio, "friction.static_ratio", "–"),
    (Field::StaticForce, "friction.static_force", "N"),
    (Field::DriveInertia, "drive.inertia", "kg"),
    (Field::DriveKp, "drive.kp", "N·s/m"),
    (Field::DriveKi, "drive.ki", "N/m"),
    (Field::DriveTorqueLimit, "drive.torque_limit", "N"),
    (Field::Duration, "simulation.duration", "s"),
];

/// Each field's either-or partner, at the field's position in [`FIELDS`]
/// (its discriminant), worked out at compile time from the one table of
/// pairs: a sweep sets fields at millions of points.
const PARTNERS: [Option<Field>; FIELDS.len()] = {
    let mut partners = [None; FIELDS.len()];
    let mut i = 0;
    while i < FIELDS.len() {
        assert!(
            FIELDS[i].0 as usize == i,
            "FIELDS lists the fields in declaration order"
        );
        let mut p = 0;
        while p < EXCLUSIVE_PAIRS.len() {
            let (a, b) = EXCLUSIVE_PAIRS[p];
            let other = if same_text(FIELDS[i].1, a) {
                b
            } else if same_text(FIELDS[i].1, b) {
                a
            } else {
                ""
            };
            let mut j = 0;
            while j < FIELDS.len() {
                if same_text(FIELDS[j].1, other) {
                    partners[i] = Some(FIELDS[j].0);
                }
                j += 1;
            }
            p += 1;
        }
        i += 1;
    }
    partners
};

/// `a == b` for constant evaluation.
const fn same_text(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

impl Field {
    /// The field at a problem-file path; `context` names where the path was
    /// written (e.g. `sweep`) for the message.
    pub fn from_path(path: &str, context: &str) -> Result<Field, InputError> {
        Self::lookup(path)
            .ok_or_else(|| InputError::new(format!("{context}.{path}"), "unknown parameter", Self::allowed()))
    }

    /// A parameter of the design (any field but `simulation.duration`) at a
    /// problem-file path, for sections that vary the design (`[envelope]`).
    pub fn design_path(path: &str, context: &str) -> Result<Field, InputError> {
        match Self::lookup(path) {
            Some(field) if field != Field::Duration => Ok(field),
            found => {
                let known: Vec<&str> = FIELDS
                    .iter()
                    .filter(|(f, _, _)| *f != Field::Duration)
                    .map(|(_, p, _)| *p)
                    .collect();
                let value = if found.is_some() {
                    "not a parameter of the design"
                } else {
                    "unknown parameter"
                };
                Err(InputError::new(
                    format!("{context}.{path}"),
                    value,
                    format!("a parameter of the design, one of {}", known.join(", ")),
                ))
            }
        }
    }

    /// The field named by the value of `key` (e.g. `figure.x = "friction.mu"`, `--x`).
    pub fn from_value(path: &str, key: &str) -> Result<Field, InputError> {
        Self::from_value_at(path, key, Place::Problem)
    }

    /// [`Field::from_value`] for a value named `key` of `place` (a front end's option `--x`).
    pub fn from_value_at(path: &str, key: &str, place: Place) -> Result<Field, InputError> {
        Self::lookup(path).ok_or_else(|| InputError::at(place, key, path, Self::allowed()))
    }

    fn lookup(path: &str) -> Option<Field> {
        FIELDS.iter().find(|(_, p, _)| *p == path).map(|(f, _, _)| *f)
    }

    fn allowed() -> String {
        let known: Vec<&str> = FIELDS.iter().map(|(_, p, _)| *p).collect();
        format!("a numeric parameter path, one of {}", known.join(", "))
    }

    fn entry(self) -> &'static (Field, &'static str, &'static str) {
        FIELDS
            .iter()
            .find(|(f, _, _)| *f == self)
            .expect("every field is listed")
    }

    /// The problem-file path, e.g. `friction.mu`.
    pub fn path(self) -> &'static str {
        self.entry().1
    }

    /// The SI unit, `–` for dimensionless fields.
    pub fn unit(self) -> &'static str {
        self.entry().2
    }

    /// An axis label such as `system.drive_velocity [m/s]`.
    pub fn label(self) -> String {
        format!("{} [{}]", self.path(), self.unit())
    }

    /// Set this field of `scenario` to `value`; the other field of an either-or
    /// pair is cleared, as `--set` does. A sweep or envelope axis therefore
    /// replaces its partner given as a fixed value in `[system]`/`[friction]`
    /// (an axis of `friction.mu` beside `kinetic_force = 5` simulates μ).
    pub fn set(self, scenario: &mut Scenario, value: f64) {
        *self.slot(scenario) = Some(value);
        if let Some(partner) = self.partner() {
            *partner.slot(scenario) = None;
        }
    }

    /// Where this field is written in a scenario.
    fn slot(self, scenario: &mut Scenario) -> &mut Option<f64> {
        let (s, f, d) = (
            &mut scenario.design.system,
            &mut scenario.design.friction,
            &mut scenario.design.drive,
        );
        match self {
            Field::Mass => &mut s.mass,
            Field::Stiffness => &mut s.stiffness,
            Field::DampingRatio => &mut s.damping_ratio,
            Field::Damping => &mut s.damping,
            Field::DriveVelocity => &mut s.drive_velocity,
            Field::Gravity => &mut s.gravity,
            Field::Mu => &mut f.mu,
            Field::KineticForce => &mut f.kinetic_force,
            Field::StaticRatio => &mut f.static_ratio,
            Field::StaticForce => &mut f.static_force,
            Field::Duration => &mut scenario.simulation.duration,
            Field::DriveInertia => &mut d.inertia,
            Field::DriveKp => &mut d.kp,
            Field::DriveKi => &mut d.ki,
            Field::DriveTorqueLimit => &mut d.torque_limit,
        }
    }
}

impl Field {
    /// The other field of this field's either-or pair (`system.damping` for
    /// `system.damping_ratio`, …), from the problem format's table of pairs.
    pub fn partner(self) -> Option<Field> {
        PARTNERS[self as usize]
    }

    /// Whether `other` sets the same quantity as this field: it is this field
    /// or its either-or partner.
    pub fn same_quantity(self, other: Field) -> bool {
        other == self || Some(other) == self.partner()
    }

    /// The value of this field in a validated design (and its simulated
    /// `duration` for [`Field::Duration`]); a motor's field of a design
    /// without a motor (or a torque limit it does not have) is NaN.
    pub fn value_in(self, design: &Design, duration: f64) -> f64 {
        let f = design.friction();
        match self {
            Field::Mass => design.mass(),
            Field::Stiffness => design.stiffness(),
            Field::DampingRatio => design.damping_ratio(),
            Field::Damping => design.damping(),
            Field::DriveVelocity => design.drive_velocity(),
            Field::Gravity => design.gravity(),
            // Divided in turn: `m g` overflows for m = 1e308, `F_c / m / g` does not.
            Field::Mu => f.kinetic_force() / design.mass() / design.gravity(),
            Field::KineticForce => f.kinetic_force(),
            Field::StaticRatio => f.static_force() / f.kinetic_force(),
            Field::StaticForce => f.static_force(),
            Field::Duration => duration,
            Field::DriveInertia | Field::DriveKp | Field::DriveKi | Field::DriveTorqueLimit => {
                design.drive().motor().map_or(f64::NAN, |motor| match self {
                    Field::DriveInertia => motor.inertia,
                    Field::DriveKp => motor.kp,
                    Field::DriveKi => motor.ki,
                    _ => motor.torque_limit.unwrap_or(f64::NAN),
                })
            }
        }
    }
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.path())
    }
}

/// Refuse both fields of an either-or pair among `fields`, the parameters of
/// one section (`sweep`, `envelope`): setting one clears the other, so only
/// the later would act while both are reported.
pub(crate) fn refuse_both_of_a_pair(fields: &[Field], section: &str) -> Result<(), InputError> {
    for (i, field) in fields.iter().enumerate() {
        if let Some(partner) = field.partner().filter(|p| fields[..i].contains(p)) {
            return Err(InputError::new(
                format!("{section}.{field}"),
                format!("given beside {section}.{partner}"),
                format!("one of {section}.{partner} and {section}.{field}, not both (either sets the same quantity)"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partners_are_the_pairs_of_the_one_table() {
        for (field, path, _) in FIELDS {
            let expected = EXCLUSIVE_PAIRS.iter().find_map(|&(a, b)| match path {
                p if p == a => Field::lookup(b),
                p if p == b => Field::lookup(a),
                _ => None,
            });
            assert_eq!(field.partner(), expected, "{path}");
        }
        assert_eq!(Field::Mu.partner(), Some(Field::KineticForce));
        assert_eq!(Field::StaticForce.partner(), Some(Field::StaticRatio));
        assert_eq!(Field::Mass.partner(), None);
    }

    #[test]
    fn set_clears_the_partner() {
        let mut scenario = Scenario::default();
        scenario.design.friction.kinetic_force = Some(5.0);
        Field::Mu.set(&mut scenario, 0.2);
        assert_eq!(
            (scenario.design.friction.mu, scenario.design.friction.kinetic_force),
            (Some(0.2), None)
        );
        scenario.design.system.damping_ratio = Some(0.1);
        Field::Damping.set(&mut scenario, 0.4);
        assert_eq!(
            (scenario.design.system.damping, scenario.design.system.damping_ratio),
            (Some(0.4), None)
        );
    }
}
