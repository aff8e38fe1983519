//! Designs and their exact metrics, shared by the tests and the benchmarks.
#![allow(dead_code)]

use stickslip::{DamperPlacement, Design, DesignSpec, FrictionModel, FrictionSpec, Metrics, Motion, SystemSpec};

/// The metrics of a stiction design by its own (exact) engine, which cannot fail.
pub fn simulate(design: &Design) -> Metrics {
    stickslip::simulate(design).expect("the exact engine solves every stiction design")
}

/// [`simulate`] for `duration` seconds.
pub fn simulate_for(design: &Design, duration: f64) -> Metrics {
    stickslip::simulate_for(design, duration).expect("the exact engine solves every stiction design")
}

/// The exact motion of a stiction design.
pub fn motion(design: &Design) -> Motion {
    Motion::new(design).expect("a stiction design")
}

/// A stiction design from the reference paper's parameters.
pub fn design(mass: f64, stiffness: f64, zeta: f64, u: f64, mu: f64, ratio: f64, damper: DamperPlacement) -> Design {
    DesignSpec {
        system: SystemSpec {
            mass: Some(mass),
            stiffness: Some(stiffness),
            damping_ratio: Some(zeta),
            drive_velocity: Some(u),
            damper: Some(damper),
            ..Default::default()
        },
        friction: FrictionSpec {
            model: Some(FrictionModel::Stiction),
            mu: Some(mu),
            static_ratio: Some(ratio),
            ..Default::default()
        },
        drive: Default::default(),
    }
    .validate()
    .expect("valid test design")
}

/// The reference paper's sample design.
pub fn seed_design() -> Design {
    design(1.0, 2.0, 0.141, 0.1, 0.1, 1.5, DamperPlacement::Drive)
}
