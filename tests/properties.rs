//! Property tests over wide, log-uniform parameter ranges: a 0.01 kg piezo
//! stage to a 10 t press, k from 1 N/m to 1e9 N/m, drive velocities from
//! 1 µm/s to 10 m/s. No panic, every output finite or explicitly null, and
//! the invariants of the model hold.

use crate::common;

use common::{motion, simulate};
use proptest::prelude::*;
use stickslip::query::advisor::Advisor;
use stickslip::{DamperPlacement, Design, DesignSpec, FrictionSpec, ProblemSpec, SystemSpec};

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

/// A design anywhere in the ranges engineers feed the tool.
fn any_design() -> impl Strategy<Value = (f64, f64, f64, f64, f64, f64, bool)> {
    (
        log_uniform(0.01, 1e4),                                                         // mass, kg
        log_uniform(1.0, 1e9),                                                          // stiffness, N/m
        prop_oneof![Just(0.0), 0.0..1.0, Just(1.0), 1.0..5.0, log_uniform(1e-6, 1e-2)], // ζ
        log_uniform(1e-6, 10.0),                                                        // drive velocity, m/s
        log_uniform(0.01, 1.0),                                                         // mu
        prop_oneof![Just(1.0), 1.0..3.0],
        any::<bool>(),
    )
}

fn fs_of(d: &Design) -> f64 {
    d.friction().static_force()
}

fn build((m, k, zeta, u, mu, r, drive): (f64, f64, f64, f64, f64, f64, bool)) -> Design {
    common::design(
        m,
        k,
        zeta,
        u,
        mu,
        r,
        if drive {
            DamperPlacement::Drive
        } else {
            DamperPlacement::Ground
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: common::cases(4000), failure_persistence: None, rng_seed: common::seed(), ..ProptestConfig::default() })]

    #[test]
    fn metrics_are_finite_and_consistent(p in any_design()) {
        let d = build(p);
        let m = simulate(&d);
        prop_assert!(m.freezing_time.is_finite() && m.freezing_time >= 0.0);
        prop_assert!(m.sticking_time.unwrap().is_finite() && m.sticking_time.unwrap() >= 0.0);
        prop_assert!(m.peak_velocity.unwrap().is_finite() && m.peak_velocity.unwrap() >= d.drive_velocity() * (1.0 - 1e-12));
        prop_assert!(m.velocity_margin.is_finite() && m.velocity_margin <= 1.0 + 1e-12);
        match (m.stick_slip, m.period, m.slip_time, m.frequency) {
            (true, Some(period), Some(slip), Some(frequency)) => {
                prop_assert!(period.is_finite() && slip > 0.0 && frequency > 0.0);
                prop_assert!(m.sticking_time.unwrap() < period, "0 ≤ sticking_time < period");
                prop_assert!((slip + m.sticking_time.unwrap() - period).abs() <= 1e-12 * period);
                prop_assert!(m.stick_count >= 1);
            }
            (false, None, None, None) => prop_assert_eq!(m.sticking_time.unwrap(), 0.0),
            other => prop_assert!(false, "inconsistent: {:?}", other),
        }
        // The exact engine: stick-slip exactly when the margin is negative (or zero with F_s > F_c).
        let f = d.friction();
        let sticks = m.velocity_margin < 0.0 || (m.velocity_margin == 0.0 && f.static_force() > f.kinetic_force());
        prop_assert_eq!(m.stick_slip, sticks);
        let json = serde_json::to_string(&m).unwrap();
        prop_assert!(!json.contains("NaN") && !json.contains("inf"));
    }

    #[test]
    fn results_scale_as_the_beta_zeta_reduction_predicts(p in any_design(), mass_scale in log_uniform(1e-3, 1e3), time_scale in log_uniform(1e-3, 1e3)) {
        // Scaling m by a, k by a/s², forces by a/s²·(length), u by length/s keeps β and ζ:
        // times scale by s, velocities by the velocity scale.
        let d = build(p);
        let length = 7.0;
        let (a, s) = (mass_scale, time_scale);
        let scaled = DesignSpec {
            system: SystemSpec {
                mass: Some(d.mass() * a),
                stiffness: Some(d.stiffness() * a / (s * s)),
                damping: Some(d.damping() * a / s),
                drive_velocity: Some(d.drive_velocity() * length / s),
                damper: Some(d.damper()),
                ..Default::default()
            },
            friction: FrictionSpec {
                kinetic_force: Some(d.friction().kinetic_force() * a * length / (s * s)),
                static_force: Some(d.friction().static_force() * a * length / (s * s)),
                ..Default::default()
            },
            drive: Default::default(),
        }
        .validate()
        .unwrap();
        prop_assert!((scaled.friction_drop() / d.friction_drop() - 1.0).abs() < 1e-9 || d.friction_drop() == 0.0);
        let (m0, m1) = (simulate(&d), simulate(&scaled));
        prop_assert_eq!(m0.stick_slip, m1.stick_slip);
        let close = |x: f64, y: f64, tol: f64| (x - y).abs() <= tol * x.abs().max(y.abs()).max(1e-300);
        prop_assert!(close(m1.freezing_time, m0.freezing_time * s, 1e-8), "freezing {} vs {}", m1.freezing_time, m0.freezing_time * s);
        // A slip that ends nearly tangentially (small β) fixes its stick instant
        // only to ε u/a₀, so the force at the stick, and the sticking time,
        // carry a relative error of about ε/β² (README, numerical limits).
        let beta = d.friction_drop();
        let conditioning = 1e-8 + 1e-14 / (beta * beta).max(1e-300);
        prop_assert!(close(m1.sticking_time.unwrap(), m0.sticking_time.unwrap() * s, conditioning), "sticking {} vs {} (β = {beta})", m1.sticking_time.unwrap(), m0.sticking_time.unwrap() * s);
        prop_assert!(close(m1.peak_velocity.unwrap(), m0.peak_velocity.unwrap() * length / s, 1e-8));
        prop_assert!((m1.velocity_margin - m0.velocity_margin).abs() < 1e-8 * m0.velocity_margin.abs().max(1.0));
        if let (Some(p0), Some(p1)) = (m0.period, m1.period) {
            prop_assert!(close(p1, p0 * s, 1e-8));
        }
    }

    #[test]
    fn the_margin_is_continuous_across_critical_damping(p in any_design(), epsilon in log_uniform(1e-13, 1e-6)) {
        let at = |zeta: f64| { let mut q = p; q.2 = zeta; simulate(&build(q)) };
        let (below, at_one, above) = (at(1.0 - epsilon), at(1.0), at(1.0 + epsilon));
        prop_assert!((below.velocity_margin - at_one.velocity_margin).abs() < 1e-5);
        prop_assert!((above.velocity_margin - at_one.velocity_margin).abs() < 1e-5);
        prop_assert!((below.peak_velocity.unwrap() / at_one.peak_velocity.unwrap() - 1.0).abs() < 1e-5);
        prop_assert!((above.peak_velocity.unwrap() / at_one.peak_velocity.unwrap() - 1.0).abs() < 1e-5);
    }

    #[test]
    fn series_are_finite_ordered_and_contain_the_events(p in any_design()) {
        let d = build(p);
        let motion = motion(&d);
        let duration = motion.default_duration();
        let samples = motion.sample(duration, duration / 500.0);
        prop_assert!(samples.windows(2).all(|w| w[0].t < w[1].t));
        prop_assert!(samples.iter().all(|s| s.x.is_finite() && s.v.is_finite() && s.friction_force.is_finite()));
        // The block never moves backwards (to rounding on the scale of the
        // motion) and the friction never exceeds F_s.
        let scale = samples.iter().fold(0.0f64, |m, s| m.max(s.x.abs())) + (fs_of(&d) + d.damping() * d.drive_velocity()) / d.stiffness();
        prop_assert!(samples.windows(2).all(|w| w[1].x >= w[0].x - 1e-12 * scale));
        let fs = d.friction().static_force();
        prop_assert!(samples.iter().all(|s| s.friction_force <= fs * (1.0 + 1e-9) && s.friction_force >= -fs));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: common::cases(300) / 10 + 100, failure_persistence: None, rng_seed: common::seed(), ..ProptestConfig::default() })]

    #[test]
    fn min_damping_is_on_the_boundary_at_any_scale(p in any_design()) {
        let d = build(p);
        let f = d.friction();
        let text = format!(
            "[system]\nmass = {}\nstiffness = {}\ndamping_ratio = 0.1\ndrive_velocity = {}\ndamper = \"{}\"\n\
             [friction]\nkinetic_force = {}\nstatic_force = {}\n",
            d.mass(), d.stiffness(), d.drive_velocity(), d.damper().name(), f.kinetic_force(), f.static_force()
        );
        let answer = Advisor::from_spec(&ProblemSpec::parse(&text, "prop", &[]).unwrap()).unwrap().min_damping().unwrap();
        prop_assert!(answer.damping_ratio.is_finite() && answer.damping_ratio >= 0.0 && answer.damping_ratio < 1.0);
        if answer.damping_ratio > 1e-6 {
            let at = |zeta: f64| { let mut q = p; q.2 = zeta; simulate(&build(q)).stick_slip };
            prop_assert!(at(answer.damping_ratio * (1.0 - 1e-6)));
            prop_assert!(!at(answer.damping_ratio * (1.0 + 1e-6)));
        }
    }
}

// Regression tests for what the long property and fuzz runs found.

#[test]
fn the_margin_is_compared_relatively_at_huge_beta() {
    // m = 9604 kg on k = 1 N/m at u = 2 µm/s: β ≈ 6.5e8 and M ≈ −6e8, so only
    // a relative comparison is meaningful after a change of units.
    let d = common::design(
        9604.2616164544,
        1.0,
        7.0971896571710715e-6,
        2.0453488123992652e-6,
        1.0,
        2.3575268575719344,
        DamperPlacement::Ground,
    );
    let m = simulate(&d);
    assert!(m.velocity_margin < -1e8 && m.stick_slip);
}

#[test]
fn stuck_friction_never_exceeds_static_friction() {
    // k = 2.5e8 N/m and a friction drop of 1%: sticks of ~1e-12 s, where the
    // force ramp's rounding used to overshoot F_s.
    let d = common::design(
        0.018597015013425186,
        247639851.82607132,
        0.0,
        3.618776758539502,
        0.03723116353492858,
        1.009371250297715,
        DamperPlacement::Ground,
    );
    let motion = motion(&d);
    let duration = motion.default_duration();
    let fs = d.friction().static_force();
    assert!(motion
        .sample(duration, duration / 500.0)
        .iter()
        .all(|s| s.friction_force <= fs));
}

#[test]
fn the_stick_count_saturates_instead_of_wrapping() {
    // At a duration of 1e300 s the cycle count passes u64::MAX; wrapping to 0
    // hid 3.7e19 events from the series guard, and a report then sampled for ever.
    let m = common::simulate_for(&common::seed_design(), 1e300);
    assert_eq!(m.stick_count, u64::MAX);
}
