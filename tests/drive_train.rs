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
use stickslip::engine::trajectory::State;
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

/// The metrics of a design by the engine its file would get, for its default duration.
fn default_metrics(design: &Design) -> stickslip::Metrics {
    stickslip::Method::of(&stickslip::SimulationSpec::default(), design)
        .unwrap()
        .metrics_until(design, None)
        .unwrap()
}

#[test]
fn a_stiff_speed_loop_tends_to_the_ideal_drive() {
    let ideal = common::seed_design();
    let exact = common::simulate(&ideal);
    let (period, sticking) = (exact.period.unwrap(), exact.sticking_time.unwrap());
    assert!((period - 6.387456).abs() < 1e-6, "{period}");
    let mut errors = Vec::new();
    for scale in [1.0, 4.0, 16.0] {
        let motor = stickslip::Motor {
            inertia: 0.5,
            kp: 60.0 * scale,
            ki: 900.0 * scale,
            torque_limit: None,
        };
        let train = default_metrics(&ideal.with_drive(stickslip::Drive::Motor(motor)));
        let period_error = (train.period.unwrap() / period - 1.0).abs();
        let sticking_error = (train.sticking_time.unwrap() / sticking - 1.0).abs();
        eprintln!(
            "kp {}, ki {}: period {} ({period_error:.2e}), sticking {} ({sticking_error:.2e})",
            motor.kp,
            motor.ki,
            train.period.unwrap(),
            train.sticking_time.unwrap()
        );
        errors.push((period_error, sticking_error));
    }
    // The figure: within 0.3 % at kp = 60, ki = 900 (measured 0.205 %, sticking 0.33 %);
    // each ×4 of the gains divides both errors by about 4 (measured 4.0).
    assert!(errors[0].0 < 3e-3 && errors[0].1 < 5e-3, "{errors:?}");
    for pair in errors.windows(2) {
        assert!(
            pair[1].0 < pair[0].0 / 3.0 && pair[1].1 < pair[0].1 / 3.0,
            "a stiffer loop must come closer: {errors:?}"
        );
    }
}

/// `∫ f dt` over samples `(t, f)` of a smooth function: on each interval the
/// cubic through its four nearest samples, integrated exactly (3-point Gauss).
fn integral(points: &[(f64, f64)]) -> f64 {
    let n = points.len();
    if n < 2 {
        return 0.0;
    }
    let order = n.min(4);
    let nodes = [
        (-(0.6f64).sqrt(), 5.0 / 9.0),
        (0.0, 8.0 / 9.0),
        ((0.6f64).sqrt(), 5.0 / 9.0),
    ];
    (0..n - 1)
        .map(|i| {
            let first = i.saturating_sub(1).min(n - order);
            let window = &points[first..first + order];
            let lagrange = |t: f64| -> f64 {
                window
                    .iter()
                    .enumerate()
                    .map(|(j, &(tj, fj))| {
                        let basis: f64 = window
                            .iter()
                            .enumerate()
                            .filter(|&(l, _)| l != j)
                            .map(|(_, &(tl, _))| (t - tl) / (tj - tl))
                            .product();
                        fj * basis
                    })
                    .sum()
            };
            let (a, b) = (points[i].0, points[i + 1].0);
            let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
            nodes
                .iter()
                .map(|&(x, w)| w * half * lagrange(mid + half * x))
                .sum::<f64>()
        })
        .sum()
}

/// The energy balance of a drive-train run from its samples: (motor work,
/// friction and damper dissipation plus the stored energy at the end), each
/// integral taken piecewise between the events, where the rates jump.
fn energy_balance(design: &Design, duration: f64, step: f64) -> (f64, f64) {
    let tol = Tolerances {
        rtol: 1e-11,
        atol: 1e-11,
    };
    let run = drive_train::run(design, duration, tol, Some(step)).unwrap();
    let samples = &run.run.samples;
    let motor = design.drive().motor().unwrap();
    let (c_drive, c_ground) = match design.damper() {
        DamperPlacement::Drive => (design.damping(), 0.0),
        DamperPlacement::Ground => (0.0, design.damping()),
    };
    // Each segment runs from one phase start (an event instant off the grid) to the next.
    let on_grid = |t: f64| (t / step).round() * step == t;
    let mut segments: Vec<&[State]> = Vec::new();
    let mut start = 0;
    for i in 1..samples.len() {
        if !on_grid(samples[i].t) || i == samples.len() - 1 {
            segments.push(&samples[start..=i]);
            start = i;
        }
    }
    let total = |f: &dyn Fn(&State) -> f64| -> f64 {
        segments
            .iter()
            .map(|segment| integral(&segment.iter().map(|s| (s.t, f(s))).collect::<Vec<_>>()))
            .sum()
    };
    let speed = |s: &State| s.motor.unwrap().speed;
    let work = total(&|s| s.motor.unwrap().torque * speed(s));
    let friction = total(&|s| s.friction_force * s.v);
    let damper = total(&|s| c_drive * (speed(s) - s.v).powi(2) + c_ground * s.v * s.v);
    // The shaft's twist θ_m − x, θ_m the integral of the motor speed.
    let twist = total(&|s| speed(s) - s.v);
    let end = samples.last().unwrap();
    assert_eq!(end.t, duration);
    let stored = 0.5 * motor.inertia * speed(end).powi(2)
        + 0.5 * design.mass() * end.v * end.v
        + 0.5 * design.stiffness() * twist * twist;
    (work, friction + damper + stored)
}

/// Measured at a 0.5 ms output step: 9e-10 (the stiff loop, whose fast start-up
/// the quadrature resolves as h^3.5: 6e-8 at 2 ms, 1e-8 at 1 ms) and 2e-12.
#[test]
fn motor_work_is_dissipated_or_stored() {
    let sample = common::seed_design();
    let stribeck = design(
        system(1.0, 2.0, 0.05, 0.1, DamperPlacement::Ground),
        FrictionSpec {
            model: Some(FrictionModel::Stribeck),
            kinetic_force: Some(1.0),
            static_force: Some(1.5),
            stribeck_velocity: Some(0.05),
            viscous: Some(0.1),
            ..Default::default()
        },
        motor(0.5, 10.0, 100.0, Some(1.8)),
    );
    for (name, train) in [
        (
            "seed, stiff loop",
            sample.with_drive(stickslip::Drive::Motor(stickslip::Motor {
                inertia: 0.5,
                kp: 60.0,
                ki: 900.0,
                torque_limit: None,
            })),
        ),
        ("stribeck, torque limit, ground damper", stribeck),
    ] {
        let (work, accounted) = energy_balance(&train, 40.0, 5e-4);
        let residual = (work - accounted).abs() / work;
        eprintln!("{name}: motor work {work} J, accounted {accounted} J, relative residual {residual:.1e}");
        assert!(
            residual < 1e-8,
            "{name}: {work} J of motor work, {accounted} J accounted for"
        );
    }
}

/// The damping ratio of the late oscillation of `speed − u` in `samples`:
/// from its last peaks (each refined by a parabola through three samples), the
/// decay rate `σ` per second and the angular frequency `ω`, `ζ = σ / √(σ² + ω²)`.
fn decay_damping_ratio(samples: &[(f64, f64)], u: f64) -> f64 {
    let h = samples[1].0 - samples[0].0;
    let peaks: Vec<(f64, f64)> = samples
        .windows(3)
        .filter(|w| w[1].1 > w[0].1 && w[1].1 >= w[2].1)
        .map(|w| {
            let (a, b, c) = (w[0].1 - u, w[1].1 - u, w[2].1 - u);
            let offset = 0.5 * (a - c) / (a - 2.0 * b + c);
            (w[1].0 + offset * h, b - 0.25 * (a - c) * offset)
        })
        .filter(|p| p.1 > 0.0)
        .collect();
    assert!(peaks.len() >= 4, "too few peaks: {peaks:?}");
    let (first, last) = (peaks[peaks.len() - 4], peaks[peaks.len() - 1]);
    let period = (last.0 - first.0) / 3.0;
    let sigma = (first.1 / last.1).ln() / (last.0 - first.0);
    let omega = 2.0 * std::f64::consts::PI / period;
    sigma / sigma.hypot(omega)
}

/// A stable and an unstable slide (Stribeck friction whose falling curve the
/// viscous term outweighs, or not): the engine's linearised mode damping is the
/// damping ratio of the reference's simulated decay (or growth) of a small
/// disturbance of steady sliding.
#[test]
fn the_linearised_mode_damping_is_the_decay_of_a_disturbed_slide() {
    let stribeck = |viscous: f64| FrictionSpec {
        model: Some(FrictionModel::Stribeck),
        kinetic_force: Some(1.0),
        static_force: Some(1.5),
        stribeck_velocity: Some(0.1),
        viscous: Some(viscous),
        ..Default::default()
    };
    let cases = [("stable", 4.0, 1e-3, 40.0), ("unstable", 3.2, 1e-9, 30.0)];
    for (name, viscous, disturbance, duration) in cases {
        let train = design(
            system(1.0, 2.0, 0.141, 0.1, DamperPlacement::Drive),
            stribeck(viscous),
            motor(0.5, 5.0, 20.0, None),
        );
        let predicted = drive_train::mode_damping(&train).unwrap();
        let slide = reference::disturbed_slide(&train, disturbance, 1e-3, duration, 1e-2);
        let measured = decay_damping_ratio(&slide, 0.1);
        eprintln!("{name}: mode damping {predicted}, simulated decay {measured}");
        assert_eq!(predicted > 0.0, name == "stable");
        assert!(
            (predicted - measured).abs() < 1e-3,
            "{name}: linearised {predicted}, simulated {measured}"
        );
    }
}

#[test]
fn the_drill_string_sticks_under_a_stiff_speed_loop_and_slides_under_a_soft_one() {
    let stiff = common::run::load("drill-string.toml", &[]);
    let m = default_metrics(stiff.design());
    assert!(m.stick_slip, "{m:?}");
    // About 19.5 s and 108 rpm at the bit, as the file says.
    assert!((m.period.unwrap() - 19.54).abs() < 0.05, "{m:?}");
    assert!(
        (m.peak_velocity.unwrap() * 60.0 / std::f64::consts::TAU - 108.0).abs() < 1.0,
        "{m:?}"
    );
    let soft = common::run::load("drill-string.toml", &["drive.kp=1000", "drive.ki=100"]);
    let m = default_metrics(soft.design());
    assert!(!m.stick_slip && m.velocity_margin > 0.5, "{m:?}");
}

#[test]
fn the_feed_drive_sticks_at_a_slow_feed_and_slides_at_a_fast_one() {
    let slow = default_metrics(common::run::load("feed-drive.toml", &[]).design());
    assert!(
        slow.stick_slip && (slow.frequency.unwrap() - 11.4).abs() < 0.1,
        "{slow:?}"
    );
    let fast = default_metrics(common::run::load("feed-drive.toml", &["system.drive_velocity=0.005"]).design());
    assert!(!fast.stick_slip, "{fast:?}");
}

/// Half the motor speed's swing over the reference's last stick-slip cycle,
/// from its samples every `sample_step` (the sampled maximum and minimum fall
/// short of the true ones by at most `|ω̈_m| h²/8`).
fn reference_motor_swing(design: &Design, h: f64, duration: f64, sample_step: f64) -> f64 {
    let run = reference::simulate(design, h, duration, Some(sample_step));
    let (sticking, slip) = run.last_cycle(design.drive_velocity()).expect("a steady cycle");
    let end = *run.sticks.last().expect("a stick");
    let cycle = run
        .samples
        .iter()
        .filter(|s| s.t >= end - sticking - slip && s.t <= end);
    let (low, high) = cycle.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
        (lo.min(s.y[1]), hi.max(s.y[1]))
    });
    0.5 * (high - low)
}

#[test]
fn the_motor_speed_amplitude_is_the_half_swing_over_the_steady_cycle() {
    // The drill string's top drive swings slowly with a ripple on it: the last
    // two extrema alone (a ripple's) once gave 3e-8 rad/s for a 0.016 rad/s swing.
    let drill = common::run::load("drill-string.toml", &[]);
    let sample = design(
        system(1.0, 2.0, 0.141, 0.1, DamperPlacement::Drive),
        FrictionSpec {
            model: Some(FrictionModel::Stiction),
            kinetic_force: Some(0.981),
            static_force: Some(1.4715),
            ..Default::default()
        },
        motor(0.5, 6.0, 20.0, None),
    );
    for (name, design, h, duration) in [
        ("drill string", drill.design(), 2e-3, 166.0),
        ("soft loop", &sample, 1e-3, 80.0),
    ] {
        let m = default_metrics(design);
        let engine = m.drive.unwrap().motor_speed_amplitude.unwrap();
        let reference = reference_motor_swing(design, h, duration, h);
        assert!(
            (engine - reference).abs() < 1e-5 * engine.max(design.drive_velocity() * 1e-3),
            "{name}: engine {engine}, reference {reference}"
        );
    }
}

#[test]
fn a_slip_that_rises_above_the_drive_speed_twice_is_one_slip() {
    // A soft speed loop's swing rides on the table's slip: two velocity peaks
    // above u in one slip once paired into a "cycle" of no length (period 0,
    // sticking time −0.098 s).
    let problem = common::run::load("feed-drive.toml", &["drive.kp=1e4", "drive.ki=1e6"]);
    let design = problem.design();
    let m = default_metrics(design);
    let duration = drive_train::default_duration(design);
    let run = reference::simulate(design, 1e-5, duration, None);
    let (sticking, slip) = run.last_cycle(design.drive_velocity()).expect("a steady cycle");
    let peaks_in_a_slip = run.peaks.iter().filter(|p| p.1 > design.drive_velocity()).count() > run.breakaways.len();
    assert!(
        peaks_in_a_slip,
        "the case has a slip with two peaks above u: {:?}",
        run.peaks
    );
    assert!(sticking > 0.0 && slip > 0.0, "reference: {sticking}, {slip}");
    let (engine_sticking, engine_slip) = (m.sticking_time.unwrap(), m.slip_time.unwrap());
    assert!(
        (engine_sticking - sticking).abs() < 1e-6 && (engine_slip - slip).abs() < 1e-6,
        "engine {engine_sticking} + {engine_slip}, reference {sticking} + {slip}"
    );
}

#[test]
fn the_margin_of_a_slide_that_is_not_stable_ends_on_its_limit_cycle_as_the_whole_horizon_says() {
    // The feed drive at a slow feed: its steady slide is unstable (negative mode
    // damping), the forward continuation settles into a limit cycle, and the
    // margin's run stops there; the reference runs the whole horizon.
    for sets in [&[][..], &["drive.kp=1e5"][..], &["system.damping_ratio=0.3"][..]] {
        let problem = common::run::load("feed-drive.toml", sets);
        let design = problem.design();
        assert!(drive_train::mode_damping(design).unwrap() < 0.0, "{sets:?}");
        let margin = drive_train::velocity_margin(design, TIGHT).unwrap();
        let u = design.drive_velocity();
        let least = reference::forward_least_velocity(design, 1e-5, drive_train::default_duration(design));
        assert!(
            (margin - least / u).abs() < 1e-6 * (1.0 - margin),
            "{sets:?}: engine {margin}, reference {}",
            least / u
        );
    }
}

/// The feed drive's `design` answer as `(path, new value)` of each change, with its cost.
fn feed_drive_design() -> (Vec<(String, f64)>, f64, String) {
    let path = common::problem("feed-drive.toml");
    let (code, stdout, stderr) = common::run::run(&["design", common::run::path_str(&path), "--format", "json"]);
    assert_eq!(code, 0, "{stderr}");
    let answer: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let changes = answer["changes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["param"].as_str().unwrap().to_string(), c["new"].as_f64().unwrap()))
        .collect();
    (
        changes,
        answer["cost"].as_f64().unwrap(),
        answer["status"].as_str().unwrap().to_string(),
    )
}

#[test]
fn the_feed_drives_design_slides_in_the_reference_and_no_grid_point_is_cheaper() {
    let (changes, cost, status) = feed_drive_design();
    assert_eq!(status, "optimal");
    let sets: Vec<String> = changes.iter().map(|(p, v)| format!("{p}={v}")).collect();
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let answer = common::run::load("feed-drive.toml", &sets);
    let design = answer.design();
    // The reference: no stick after the first break-away, and the forward
    // continuation never below half the feed.
    let duration = drive_train::default_duration(design);
    let run = reference::simulate(design, 1e-5, duration, None);
    assert!(run.sticks.is_empty(), "the table sticks at {:?}", run.sticks);
    let least = reference::forward_least_velocity(design, 1e-5, duration) / design.drive_velocity();
    assert!(least >= 0.5 - 1e-6, "margin {least}");
    // A grid over the four bounds (log-spaced, as the costs are): every point
    // that keeps the margin costs at least the answer.
    let axes = [
        ("drive.kp", 1e5, 3e6, 3e5),
        ("drive.ki", 1e7, 3.7e8, 3.7e7),
        ("system.damping_ratio", 0.05, 1.5, 0.05),
        ("system.stiffness", 5e6, 5e7, 5e6),
    ];
    let nodes: usize = 5;
    let value = |(_, lo, hi, _): (&str, f64, f64, f64), i: usize| lo * (hi / lo).powf(i as f64 / (nodes - 1) as f64);
    let mut cheapest = f64::INFINITY;
    for index in 0..nodes.pow(4) {
        let digits: Vec<usize> = (0..4).map(|a| index / nodes.pow(a as u32) % nodes).collect();
        let point: Vec<f64> = (0..4).map(|a| value(axes[a], digits[a])).collect();
        let grid_cost: f64 = (0..4).map(|a| (point[a] / axes[a].3).ln().abs()).sum();
        if grid_cost >= cheapest {
            continue;
        }
        let sets: Vec<String> = (0..4).map(|a| format!("{}={}", axes[a].0, point[a])).collect();
        let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
        let problem = common::run::load("feed-drive.toml", &sets);
        if drive_train::velocity_margin(problem.design(), Default::default()).unwrap() >= 0.5 {
            cheapest = grid_cost;
        }
    }
    assert!(cheapest.is_finite(), "no grid point meets the margin");
    assert!(
        cost <= cheapest * (1.0 + 1e-9),
        "design cost {cost}, a grid point {cheapest}"
    );
}
