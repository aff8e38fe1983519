//! The drive-train engine against an independent fixed-step simulation
//! (`common::drive_train_reference`) on random drive trains of every friction
//! law, in the stiff-loop limit against the exact engine, its linearised mode
//! against the simulated decay of a disturbance, and its energy balance.

use crate::common;

use common::drive_train_reference::{self as reference, Reference};
use rand::Rng;
use std::collections::HashMap;
use stickslip::engine::drive_train;
use stickslip::engine::numerical::Tolerances;
use stickslip::{DamperPlacement, Design, DesignSpec, DriveModel, DriveSpec, FrictionModel, FrictionSpec, SystemSpec};

/// The engine's tolerances in the comparisons: tight, so that the difference is the reference's.
const TIGHT: Tolerances = Tolerances {
    rtol: 1e-10,
    atol: 1e-10,
};

fn system(mass: f64, stiffness: f64, zeta: f64, u: f64, damper: DamperPlacement) -> SystemSpec {
    SystemSpec {
        mass: Some(mass),
        stiffness: Some(stiffness),
        damping_ratio: Some(zeta),
        drive_velocity: Some(u),
        damper: Some(damper),
        ..Default::default()
    }
}

fn motor(inertia: f64, kp: f64, ki: f64, torque_limit: Option<f64>) -> DriveSpec {
    DriveSpec {
        model: Some(DriveModel::Motor),
        inertia: Some(inertia),
        kp: Some(kp),
        ki: Some(ki),
        torque_limit,
    }
}

fn design(system: SystemSpec, friction: FrictionSpec, drive: DriveSpec) -> Design {
    DesignSpec {
        system,
        friction,
        drive,
    }
    .validate()
    .expect("a valid drive train")
}

/// A random drive train of friction `model` (the LuGre paper's bristles for LuGre),
/// in the range where it sticks and slips; every third one with a torque limit.
fn random_train(rng: &mut impl Rng, model: FrictionModel, index: usize) -> Design {
    let damper = if rng.gen_bool(0.5) {
        DamperPlacement::Drive
    } else {
        DamperPlacement::Ground
    };
    let sys = system(
        rng.gen_range(0.5..2.0),
        rng.gen_range(1.0..4.0),
        rng.gen_range(0.02..0.15),
        rng.gen_range(0.05..0.15),
        damper,
    );
    let (fc, fs) = (1.0, rng.gen_range(1.3..1.8));
    let friction = FrictionSpec {
        model: Some(model),
        kinetic_force: Some(fc),
        static_force: Some(fs),
        ..Default::default()
    };
    let friction = match model {
        FrictionModel::Stiction => friction,
        FrictionModel::Stribeck => FrictionSpec {
            stribeck_velocity: Some(rng.gen_range(0.02..0.1)),
            stribeck_exponent: Some(rng.gen_range(1.0..2.0)),
            viscous: Some(rng.gen_range(0.0..0.2)),
            ..friction
        },
        FrictionModel::Lugre => FrictionSpec {
            sigma0: Some(1e5),
            sigma1: Some(1e5f64.sqrt()),
            sigma2: Some(rng.gen_range(0.0..0.15)),
            stribeck_velocity: Some(1e-3),
            stuck_velocity: Some(1e-4),
            ..friction
        },
    };
    let limit = (index % 3 == 2).then(|| fs * rng.gen_range(1.1..1.4));
    let drive = motor(
        rng.gen_range(0.2..2.0),
        rng.gen_range(5.0..40.0),
        rng.gen_range(20.0..300.0),
        limit,
    );
    design(sys, friction, drive)
}

/// What both simulations report of a run: freezing time, the last cycle's
/// (sticking time, period), peak velocity, and per grid time the load speed,
/// motor speed, load position and motor torque.
#[derive(Debug)]
struct Observed {
    freezing: f64,
    cycle: Option<(f64, f64)>,
    peak: f64,
    samples: HashMap<u64, [f64; 4]>,
}

fn engine_observed(design: &Design, duration: f64, sample_step: f64) -> Observed {
    let metrics = drive_train::metrics(design, duration, TIGHT).unwrap();
    let run = drive_train::run(design, duration, TIGHT, Some(sample_step)).unwrap();
    Observed {
        freezing: metrics.freezing_time,
        cycle: metrics.period.map(|p| (metrics.sticking_time.unwrap(), p)),
        peak: metrics.peak_velocity.unwrap(),
        // Grid times only: the engine also samples every event instant.
        samples: run
            .run
            .samples
            .iter()
            .filter(|s| (s.t / sample_step).round() * sample_step == s.t)
            .map(|s| {
                let m = s.motor.unwrap();
                (s.t.to_bits(), [s.v, m.speed, s.x, m.torque])
            })
            .collect(),
    }
}

fn reference_observed(design: &Design, h: f64, duration: f64, sample_step: f64) -> Observed {
    let u = design.drive_velocity();
    let run: Reference = reference::simulate(design, h, duration, Some(sample_step));
    Observed {
        freezing: run.freezing_time(u),
        cycle: run.last_cycle(u).map(|(sticking, slip)| (sticking, sticking + slip)),
        peak: run.peak_velocity(),
        samples: run
            .samples
            .iter()
            .map(|s| (s.t.to_bits(), [s.y[4], s.y[1], s.y[3], s.torque]))
            .collect(),
    }
}

/// The largest differences between two runs of one design.
#[derive(Debug, Default, Clone, Copy)]
struct Differences {
    /// Freezing, sticking time and period (s).
    times: f64,
    /// Peak velocity, per u.
    peak: f64,
    /// Sampled load and motor speed per u, position per F_s/k, torque per F_s.
    samples: f64,
}

impl Differences {
    fn within(&self, bound: &Differences) -> bool {
        self.times < bound.times && self.peak < bound.peak && self.samples < bound.samples
    }
}

fn differences(design: &Design, a: &Observed, b: &Observed) -> Differences {
    let u = design.drive_velocity();
    let fs = design.friction().static_force();
    let scales = [u, u, fs / design.stiffness(), fs];
    let mut d = Differences {
        times: (a.freezing - b.freezing).abs(),
        peak: (a.peak - b.peak).abs() / u,
        samples: 0.0,
    };
    match (a.cycle, b.cycle) {
        (Some((sa, pa)), Some((sb, pb))) => d.times = d.times.max((sa - sb).abs()).max((pa - pb).abs()),
        (None, None) => {}
        _ => d.times = f64::INFINITY,
    }
    assert_eq!(a.samples.len(), b.samples.len(), "the same grid");
    for (t, sa) in &a.samples {
        let sb = b.samples[t];
        for i in 0..4 {
            d.samples = d.samples.max((sa[i] - sb[i]).abs() / scales[i]);
        }
    }
    d
}

/// `count` random trains of `model` run for `duration` (s): the engine at tight
/// tolerances within `tolerance` of the reference at step `h`, whose own error
/// (its difference from a run at `2h`, about 15 times its error at `h` for RK4)
/// is below a tenth of the tolerance. Returns how many stuck and slipped.
fn compare_random_trains(
    model: FrictionModel,
    salt: u64,
    count: usize,
    duration: f64,
    h: f64,
    tolerance: Differences,
) -> usize {
    let (mut rng, seed) = common::run::rng(salt);
    let step = 0.05;
    let mut stick_slip = 0;
    for index in 0..count {
        let design = random_train(&mut rng, model, index);
        let engine = engine_observed(&design, duration, step);
        let fine = reference_observed(&design, h, duration, step);
        let coarse = reference_observed(&design, 2.0 * h, duration, step);
        let (d, own) = (
            differences(&design, &engine, &fine),
            differences(&design, &fine, &coarse),
        );
        eprintln!(
            "{model} {index} (stick-slip {}): engine {d:?}; reference h vs 2h {own:?}",
            engine.cycle.is_some()
        );
        let tenth = Differences {
            times: tolerance.times / 10.0,
            peak: tolerance.peak / 10.0,
            samples: tolerance.samples / 10.0,
        };
        assert!(
            own.within(&tenth),
            "seed {seed}, {model} train {index}: the reference's step is too coarse: {own:?}"
        );
        assert!(
            d.within(&tolerance),
            "seed {seed}, {model} train {index} {design:?}: {d:?} beyond {tolerance:?}"
        );
        stick_slip += usize::from(engine.cycle.is_some());
    }
    stick_slip
}

/// Measured (seed 2026): times within 4e-10 s, samples within 1.6e-8.
#[test]
fn stiction_drive_trains_agree_with_a_fixed_step_reference() {
    let tolerance = Differences {
        times: 1e-7,
        peak: 1e-7,
        samples: 1e-6,
    };
    let stick_slip = compare_random_trains(FrictionModel::Stiction, 1, 4, 60.0, 1e-3, tolerance);
    assert!(stick_slip >= 2, "only {stick_slip} of the trains stick and slip");
}

/// Measured: times within 5e-10 s, samples within 7.3e-9. A Stribeck exponent
/// below 2 is not smooth at v = 0, which costs RK4 its order at break-away: a
/// finer step than stiction's.
#[test]
fn stribeck_drive_trains_agree_with_a_fixed_step_reference() {
    let tolerance = Differences {
        times: 1e-7,
        peak: 1e-7,
        samples: 1e-6,
    };
    let stick_slip = compare_random_trains(FrictionModel::Stribeck, 2, 4, 60.0, 2.5e-4, tolerance);
    assert!(stick_slip >= 2, "only {stick_slip} of the trains stick and slip");
}

/// Measured: times within 3e-7 s, samples within 5.3e-6 while the reference
/// moves by 5e-8 from h to 2h: the rest is the engine's stiff BDF at 1e-10.
#[test]
fn lugre_drive_trains_agree_with_a_fixed_step_reference() {
    let tolerance = Differences {
        times: 2e-6,
        peak: 2e-6,
        samples: 2e-5,
    };
    let stick_slip = compare_random_trains(FrictionModel::Lugre, 3, 3, 30.0, 2e-5, tolerance);
    assert!(stick_slip >= 2, "only {stick_slip} of the trains stick and slip");
}
