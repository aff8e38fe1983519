//! The exact stiction engine against independent references: the published
//! sample values, closed-form special cases, a brute-force simulation, and
//! an energy balance.

use crate::common;

use approx::assert_relative_eq;
use common::{brute_force, design, seed_design};
use common::{motion, simulate, simulate_for};
use rand::{Rng, SeedableRng};
use stickslip::engine::trajectory::Mode;
use stickslip::{DamperPlacement, Design};

#[test]
fn seed_sample_matches_the_exact_reference_values() {
    let m = simulate(&seed_design());
    assert_relative_eq!(m.freezing_time, 7.158096, max_relative = 1e-6);
    assert_relative_eq!(m.slip_time.unwrap(), 2.825159, max_relative = 1e-6);
    assert_relative_eq!(m.sticking_time.unwrap(), 3.562297, max_relative = 1e-6);
    assert_relative_eq!(m.period.unwrap(), 6.387456, max_relative = 1e-6);
    assert_relative_eq!(m.frequency.unwrap(), 1.0 / 6.387456, max_relative = 1e-6);
    assert!(m.stick_slip);
    assert!(m.velocity_margin < 0.0);
    assert_eq!(m.stick_count, 5);
}

#[test]
fn freezing_time_is_closed_form_for_both_dampers() {
    let drive = seed_design();
    let ground = design(1.0, 2.0, 0.141, 0.1, 0.1, 1.5, DamperPlacement::Ground);
    let fs = drive.friction().static_force();
    let (k, u, c) = (drive.stiffness(), drive.drive_velocity(), drive.damping());
    assert_relative_eq!(
        simulate(&drive).freezing_time,
        (fs - c * u) / (k * u),
        max_relative = 1e-15
    );
    assert_relative_eq!(simulate(&ground).freezing_time, fs / (k * u), max_relative = 1e-15);
    // The steady cycle is the same for both placements.
    let (a, b) = (simulate(&drive), simulate(&ground));
    assert_relative_eq!(a.period.unwrap(), b.period.unwrap(), max_relative = 1e-12);
    assert_relative_eq!(a.sticking_time.unwrap(), b.sticking_time.unwrap(), max_relative = 1e-12);
    assert_relative_eq!(a.peak_velocity.unwrap(), b.peak_velocity.unwrap(), max_relative = 1e-12);
}

#[test]
fn undamped_sticking_time_is_twice_the_friction_drop_over_k_u() {
    for (mass, k, u, mu, ratio) in [
        (1.0, 2.0, 0.1, 0.1, 1.5),
        (3.0, 0.7, 0.25, 0.3, 1.1),
        (0.2, 50.0, 0.01, 0.5, 1.8),
    ] {
        let d = design(mass, k, 0.0, u, mu, ratio, DamperPlacement::Drive);
        let f = d.friction();
        let m = simulate(&d);
        assert_relative_eq!(
            m.sticking_time.unwrap(),
            2.0 * (f.static_force() - f.kinetic_force()) / (k * u),
            max_relative = 1e-12
        );
        // Undamped: the slip lasts until the velocity returns to zero at the mirror point.
        assert!(m.stick_slip);
    }
}

/// Random designs over every damping regime and both damper placements;
/// some break away at t = 0 (c u ≥ F_s).
fn random_designs(count: usize) -> Vec<Design> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2026);
    (0..count)
        .map(|i| {
            let zeta = match i % 5 {
                0 => 0.0,
                1 | 2 => rng.gen_range(0.01..0.99),
                3 => 1.0,
                _ => rng.gen_range(1.0..3.0),
            };
            let damper = if i % 2 == 0 {
                DamperPlacement::Drive
            } else {
                DamperPlacement::Ground
            };
            let mass = rng.gen_range(0.2..5.0);
            let k = rng.gen_range(0.5..20.0);
            let u = rng.gen_range(0.02..0.5);
            let mu = if i % 7 == 6 { 0.01 } else { rng.gen_range(0.05..0.5) };
            design(mass, k, zeta, u, mu, rng.gen_range(1.05..2.0), damper)
        })
        .chain([
            // c u ≥ F_s: break-away at t = 0, over- and underdamped.
            design(1.0, 2.0, 1.5, 0.5, 0.05, 1.2, DamperPlacement::Drive),
            design(1.0, 2.0, 0.6, 0.5, 0.05, 1.2, DamperPlacement::Drive),
            design(1.0, 2.0, 0.2, 1.0, 0.02, 1.5, DamperPlacement::Drive),
        ])
        .collect()
}

#[test]
fn brute_force_simulation_agrees_on_random_designs_in_every_regime() {
    let designs = random_designs(22);
    let mut regimes = [0usize; 4];
    let mut broke_away_at_once = 0;
    for d in &designs {
        let zeta = d.damping_ratio();
        regimes[if zeta == 0.0 {
            0
        } else if zeta < 1.0 {
            1
        } else if zeta == 1.0 {
            2
        } else {
            3
        }] += 1;
        let motion = motion(d);
        let duration = motion.default_duration();
        let exact = simulate_for(d, duration);
        let period_scale = 2.0 * std::f64::consts::PI / d.natural_frequency();
        let h = period_scale * 1e-5;
        let brute = brute_force::simulate(d, h, duration);
        let tol = 1e-6 * period_scale.max(exact.freezing_time);
        let label = format!("{d:?}");
        assert!(
            (brute.freezing_time().unwrap() - exact.freezing_time).abs() < tol,
            "freezing {label}"
        );
        if exact.freezing_time == 0.0 {
            broke_away_at_once += 1;
        }
        assert_eq!(brute.sticks.len() as u64, exact.stick_count, "stick count {label}");
        if let Some((slip, stick)) = brute.last_cycle() {
            assert!(
                (slip - exact.slip_time.unwrap()).abs() < tol,
                "slip {label}: {slip} vs {:?}",
                exact.slip_time
            );
            assert!(
                (stick - exact.sticking_time.unwrap()).abs() < tol,
                "stick {label}: {stick} vs {}",
                exact.sticking_time.unwrap()
            );
        }
        assert_eq!(exact.stick_slip, brute.last_cycle().is_some(), "stick-slip {label}");
        if exact.stick_slip || zeta < 1.0 {
            assert_relative_eq!(brute.peak_velocity, exact.peak_velocity.unwrap(), max_relative = 1e-6);
        } else {
            // Overdamped: the supremum may only be approached; the brute force sees a bit less.
            assert!(
                brute.peak_velocity <= exact.peak_velocity.unwrap() * (1.0 + 1e-9),
                "peak {label}: brute {} exact {}",
                brute.peak_velocity,
                exact.peak_velocity.unwrap()
            );
            assert!(
                brute.peak_velocity >= exact.peak_velocity.unwrap() * (1.0 - 1e-2),
                "peak {label}: brute {} exact {}",
                brute.peak_velocity,
                exact.peak_velocity.unwrap()
            );
        }
    }
    assert!(regimes.iter().all(|&n| n >= 2), "regimes covered: {regimes:?}");
    assert!(
        broke_away_at_once >= 3,
        "designs that broke away at t = 0: {broke_away_at_once}"
    );
}

/// Gauss–Legendre 8-point nodes and weights on [-1, 1].
const GAUSS: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// Work of the driver against friction and damper dissipation plus stored energy.
fn energy_balance(d: &Design, duration: f64) -> (f64, f64) {
    let motion = motion(d);
    let (k, c, m, u) = (d.stiffness(), d.damping(), d.mass(), d.drive_velocity());
    let drive = d.damper() == DamperPlacement::Drive;
    let (mut driver_work, mut damper_loss) = (0.0, 0.0);
    for phase in motion.phases(duration) {
        let (a, b) = (phase.start, phase.end.min(duration));
        let pieces = 256;
        for i in 0..pieces {
            let (lo, hi) = (
                a + (b - a) * i as f64 / pieces as f64,
                a + (b - a) * (i + 1) as f64 / pieces as f64,
            );
            for (node, weight) in GAUSS {
                let t = 0.5 * (lo + hi) + 0.5 * (hi - lo) * node;
                let s = motion.state_in(&phase, t);
                let stretch = u * t - s.x;
                let w = 0.5 * (hi - lo) * weight;
                let (link_force, damper_power) = if drive {
                    (k * stretch + c * (u - s.v), c * (u - s.v).powi(2))
                } else {
                    (k * stretch, c * s.v * s.v)
                };
                driver_work += w * u * link_force;
                damper_loss += w * damper_power;
            }
        }
    }
    let last_phase = motion.phases(duration).last().unwrap();
    let end = motion.state_in(&last_phase, duration);
    let friction_loss = d.friction().kinetic_force() * end.x;
    let stored = 0.5 * k * (u * duration - end.x).powi(2) + 0.5 * m * end.v * end.v;
    (driver_work, friction_loss + damper_loss + stored)
}

#[test]
fn energy_balance_closes_over_whole_simulations() {
    let mut designs = random_designs(10);
    designs.push(seed_design());
    for d in &designs {
        let duration = motion(d).default_duration();
        let (work, accounted) = energy_balance(d, duration);
        assert_relative_eq!(work, accounted, max_relative = 1e-9);
    }
}

/// The least damping ratio with stick-slip absent, by bisection on the engine's verdict.
fn critical_damping_ratio(at: impl Fn(f64) -> Design) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if simulate(&at(mid)).stick_slip {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

#[test]
fn designs_next_to_critical_damping_are_classified_like_the_brute_force() {
    for (ratio, u, damper) in [
        (1.5, 0.1, DamperPlacement::Drive),
        (1.1, 0.3, DamperPlacement::Ground),
        (1.8, 0.05, DamperPlacement::Drive),
    ] {
        let at = |zeta: f64| design(1.0, 2.0, zeta, u, 0.1, ratio, damper);
        let critical = critical_damping_ratio(at);
        assert!(critical > 0.0 && critical < 1.0);
        for (zeta, sticks) in [(critical - 1e-6, true), (critical + 1e-6, false)] {
            let d = at(zeta);
            let exact = simulate(&d);
            assert_eq!(exact.stick_slip, sticks, "ζ = {zeta}");
            assert_eq!(exact.velocity_margin < 0.0, sticks, "ζ = {zeta}");
            let duration = motion(&d).default_duration();
            let brute = brute_force::simulate(&d, 1e-4, duration);
            assert_eq!(
                brute.sticks.len() >= 2,
                sticks,
                "brute force at ζ = {zeta}: {:?}",
                brute.sticks
            );
        }
    }
}

#[test]
fn results_are_continuous_across_critical_damping() {
    for beta_scale in [0.2, 1.0, 3.0] {
        let at = |zeta: f64| design(1.0, 2.0, zeta, 0.1, 0.1 * beta_scale, 1.5, DamperPlacement::Drive);
        let reference = simulate(&at(1.0));
        for zeta in [1.0 - 1e-12, 1.0 + 1e-12, 1.0 - 1e-9, 1.0 + 1e-9] {
            let m = simulate(&at(zeta));
            assert_relative_eq!(
                m.peak_velocity.unwrap(),
                reference.peak_velocity.unwrap(),
                max_relative = 1e-7
            );
            assert_relative_eq!(m.velocity_margin, reference.velocity_margin, max_relative = 1e-7);
            assert_relative_eq!(m.freezing_time, reference.freezing_time, max_relative = 1e-7);
            assert!(!m.stick_slip);
        }
        // Just below ζ = 1 the margin is already 1 to many digits.
        assert_relative_eq!(simulate(&at(0.999)).velocity_margin, 1.0, max_relative = 1e-6);
    }
}

#[test]
fn equal_static_and_kinetic_friction_gives_no_stick_slip() {
    for zeta in [0.0, 0.05, 0.5, 1.0, 2.0] {
        let d = design(1.0, 2.0, zeta, 0.1, 0.2, 1.0, DamperPlacement::Drive);
        let m = simulate(&d);
        assert!(!m.stick_slip, "ζ = {zeta}");
        assert_eq!(m.sticking_time.unwrap(), 0.0);
        assert_eq!(m.period, None);
        if zeta > 0.0 {
            assert!(m.velocity_margin > 0.0);
        }
    }
}

#[test]
fn a_block_that_breaks_away_at_once_starts_from_the_relaxed_spring() {
    // c u ≥ F_s with the damper on the drive side: no freezing time.
    let d = design(1.0, 2.0, 1.5, 0.5, 0.05, 1.2, DamperPlacement::Drive);
    assert!(d.damping() * d.drive_velocity() >= d.friction().static_force());
    let motion = motion(&d);
    let m = simulate(&d);
    assert_eq!(m.freezing_time, 0.0);
    let first = motion.phases(1.0).find(|p| p.mode == Mode::Slip).unwrap();
    assert_eq!(first.start, 0.0);
    assert_relative_eq!(
        first.start_force,
        d.damping() * d.drive_velocity(),
        max_relative = 1e-15
    );
}

#[test]
fn series_contains_every_event_instant_and_is_continuous() {
    let d = seed_design();
    let motion = motion(&d);
    let duration = motion.default_duration();
    let samples = motion.sample(duration, 0.05);
    let phases: Vec<_> = motion.phases(duration).collect();
    for p in &phases[1..] {
        assert!(samples.iter().any(|s| s.t == p.start), "event at {} missing", p.start);
    }
    assert!(samples.windows(2).all(|w| w[0].t < w[1].t));
    assert_eq!(samples.first().unwrap().t, 0.0);
    assert_eq!(samples.last().unwrap().t, duration);
    // Position and velocity are continuous at every event.
    for w in phases.windows(2) {
        let (before, after) = (motion.state_in(&w[0], w[0].end), motion.state_in(&w[1], w[1].start));
        assert!((before.x - after.x).abs() < 1e-12, "x jumps at {}", w[1].start);
        assert!((before.v - after.v).abs() < 1e-12, "v jumps at {}", w[1].start);
    }
}
