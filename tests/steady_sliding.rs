//! Steady sliding and the oscillation that lasts without sticking: the
//! sliding mode against closed forms and a simulated LuGre oscillation, a
//! lasting oscillation is not steady sliding nor called cured, and warnings
//! and undetermined results say so.

use crate::common;

use common::run::{json_of, load, metrics_and_series, path_str, problem_file, run, simulate, spec};
use common::{problem, stickslip};
use stickslip::engine::method::steady_sliding;
use stickslip::problem::fields::Field;
use stickslip::problem::spec::Criterion;
use stickslip::query::advisor::Advisor;
use stickslip::query::margin::sliding_mode_damping;

#[test]
fn a_lasting_oscillation_without_sticking_is_not_called_cured() {
    // c + dF/dv(u) = c − 3.68 N·s/m: steady sliding is unstable below c = 3.68.
    let text = problem_file("stribeck-unstable.toml");
    let advisor = Advisor::from_spec(&spec(&text)).unwrap();
    assert_eq!(advisor.criterion(), Criterion::SteadySliding);
    let answer = json_of(&["min-damping"], &problem("stribeck-unstable.toml"));
    assert_eq!(answer["status"], "infeasible");
    assert_eq!(answer["criterion"], "steady_sliding");
    assert!(answer["worst_point"]["sliding_mode_damping"].as_f64().unwrap() < 0.0);

    // With room above ζ = 1 the answer is where steady sliding turns stable.
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("room.toml");
    std::fs::write(&file, format!("{text}\n[design]\nmax_damping_ratio = 2\n")).unwrap();
    let answer = json_of(&["min-damping"], &file);
    assert_eq!(answer["status"], "optimal");
    let design = advisor.base().validate().unwrap().0;
    let critical = -design.friction().sliding_slope(design.drive_velocity());
    let c = answer["damping"].as_f64().unwrap();
    assert!(
        (c - critical).abs() < 1e-9 * critical,
        "c = {c}, c + dF/dv = 0 at {critical}"
    );

    // The no-sticking answer still says the slide is unstable.
    let answer = json_of(
        &["min-damping", "--set", "design.criterion=no_sticking"],
        &problem("stribeck-unstable.toml"),
    );
    assert_eq!(answer["criterion"], "no_sticking");
    assert!((answer["damping"].as_f64().unwrap() - 2.83).abs() < 0.01);
    let table = stickslip()
        .arg("min-damping")
        .arg(problem("stribeck-unstable.toml"))
        .args(["--set", "design.criterion=no_sticking"])
        .output()
        .unwrap();
    assert!(String::from_utf8(table.stdout)
        .unwrap()
        .contains("criterion      no_sticking"));
}

#[test]
fn the_sliding_mode_matches_the_closed_forms() {
    let seed = spec(&problem_file("min-damping.toml")).scenario().validate().unwrap().0;
    // Stiction: the mode of m ẍ + c ẋ + k x, damping ratio ζ (capped at 1).
    assert!((sliding_mode_damping(&seed) - 0.141).abs() < 1e-12);
    // Stribeck: m λ² + (c + g′(u)) λ + k, the ratio (c + g′)/(2√(km)) while
    // the roots are complex, ±1 once they are real.
    let mut scenario = spec(&problem_file("stribeck-unstable.toml")).scenario();
    for (c, expected) in [(3.0, None), (0.4, Some(-1.0)), (10.0, Some(1.0))] {
        Field::Damping.set(&mut scenario, c);
        let stribeck = scenario.validate().unwrap().0;
        let slope = stribeck.friction().sliding_slope(0.1);
        let expected = expected.unwrap_or((c + slope) / (2.0 * 2f64.sqrt()));
        assert!((sliding_mode_damping(&stribeck) - expected).abs() < 1e-12, "c = {c}");
    }
    // LuGre: with stiff bristles the slow pair approaches that of the
    // steady-state curve g(v) + σ2 v (the bristle mode, at −σ0 u / g, is fast).
    let lugre = spec(&problem_file("lugre-1995.toml")).scenario().validate().unwrap().0;
    let f = lugre.friction();
    let quasi_static =
        (lugre.damping() + f.sliding_slope(lugre.drive_velocity())) / (2.0 * (lugre.stiffness() * lugre.mass()).sqrt());
    let mode = sliding_mode_damping(&lugre);
    assert!((mode - quasi_static).abs() < 0.05, "{mode} vs {quasi_static}");
}

#[test]
fn a_no_sticking_answer_warns_of_a_lasting_oscillation() {
    let out = stickslip()
        .arg("min-damping")
        .arg(problem("stribeck-unstable.toml"))
        .args(["--set", "design.criterion=no_sticking"])
        .output()
        .unwrap();
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains("warning        steady sliding is unstable there"),
        "{table}"
    );
    let answer = json_of(
        &["min-damping", "--set", "design.criterion=no_sticking"],
        &problem("stribeck-unstable.toml"),
    );
    assert!(answer["worst_point"]["sliding_mode_damping"].as_f64().unwrap() < 0.0);
}

/// The linearised criterion against an independent route: the LuGre bristle
/// model simulated for 300 s, whose measured oscillation either decays or lasts.
#[test]
fn the_sliding_mode_agrees_with_the_simulated_lugre_oscillation() {
    let mut s = spec(&problem_file("lugre-1995.toml")).scenario();
    // A Stribeck velocity of 0.1 m/s makes the steady curve fall at u = 0.1 m/s.
    s.design.friction.stribeck_velocity = Some(0.1);
    Field::Duration.set(&mut s, 300.0);
    let mut seen = (0, 0);
    for c in [2.5, 2.8, 3.0, 3.6, 4.0, 5.0] {
        Field::Damping.set(&mut s, c);
        let mode = sliding_mode_damping(&s.validate().unwrap().0);
        let metrics = s.metrics().unwrap();
        assert!(!metrics.stick_slip, "c = {c}");
        assert_eq!(metrics.steady_sliding, Some(mode > 0.0), "c = {c}: mode damping {mode}");
        if mode > 0.0 {
            seen.0 += 1;
        } else {
            seen.1 += 1;
        }
    }
    assert!(seen.0 >= 2 && seen.1 >= 2, "{seen:?}");
}

#[test]
fn the_steady_sliding_warning_does_not_suggest_the_criterion_in_use() {
    let file = problem("stribeck-unstable.toml");
    let f = path_str(&file);
    let (_, in_use, _) = run(&["min-damping", f, "--set", "design.max_damping_ratio=0.01"]);
    assert!(in_use.contains("criterion      steady_sliding"), "{in_use}");
    assert!(in_use.contains("steady sliding is unstable there"), "{in_use}");
    assert!(!in_use.contains("removes it too"), "{in_use}");
    let (_, other, _) = run(&[
        "min-damping",
        f,
        "--set",
        "design.max_damping_ratio=0.01",
        "--set",
        "design.criterion=no_sticking",
    ]);
    assert!(other.contains("criterion      no_sticking"), "{other}");
    assert!(
        other.contains("design.criterion = \"steady_sliding\" removes it too"),
        "{other}"
    );
}

#[test]
fn a_lasting_oscillation_is_not_steady_sliding() {
    let lasting = load(
        "stribeck-unstable.toml",
        &["system.damping=3.0", "simulation.duration=300"],
    );
    let m = lasting.method().metrics(lasting.design(), lasting.duration()).unwrap();
    assert!(!m.stick_slip, "{m:?}");
    assert!(m.sliding_stability_margin.unwrap() < 0.0);
    assert_eq!(m.steady_sliding, Some(false));
    // The velocity swings between about 0.01 and 0.18 m/s.
    let amplitude = m.velocity_amplitude.unwrap();
    assert!((0.08..0.095).contains(&amplitude), "{amplitude}");
    assert!(!steady_sliding(lasting.design(), lasting.method()).unwrap());
    // Stiction without a friction drop: ζ > 0 decays to steady sliding, ζ = 0 never does.
    for (zeta, settles) in [("0.141", true), ("0", false)] {
        let p = load(
            "seed-sample.toml",
            &["friction.static_ratio=1", &format!("system.damping_ratio={zeta}")],
        );
        let m = p.method().metrics(p.design(), p.duration()).unwrap();
        assert!(!m.stick_slip);
        assert_eq!(m.steady_sliding, Some(settles), "ζ = {zeta}");
        assert_eq!(steady_sliding(p.design(), p.method()).unwrap(), settles, "ζ = {zeta}");
        let a = m.velocity_amplitude.unwrap();
        if settles {
            assert!(a < 1e-6, "{a}");
        } else {
            // Undamped: the velocity swings between 0 and 2u for ever.
            assert!((a - 0.1).abs() < 1e-12, "{a}");
        }
        // The numerical engine measures the same from its record.
        let numerical = p.method().with_numerical_engine();
        let n = numerical.metrics(p.design(), p.duration()).unwrap();
        assert_eq!(n.steady_sliding, Some(settles), "numerical ζ = {zeta}: {n:?}");
        assert!((n.velocity_amplitude.unwrap() - a).abs() < 1e-4, "{n:?} vs {a}");
    }
    // Stick-slip: the swing from rest to the peak.
    let seed = load("seed-sample.toml", &[]);
    let m = seed.method().metrics(seed.design(), seed.duration()).unwrap();
    assert_eq!(m.velocity_amplitude, Some(0.5 * m.peak_velocity.unwrap()));
    assert_eq!(m.steady_sliding, Some(false));
    // Sweep rows keep their columns; simulate's CSV adds the two at the end.
    let (_, csv, _) = simulate("seed-sample.toml", &["--format", "csv"]);
    assert!(csv.starts_with(
        "freezing_time,sticking_time,slip_time,period,frequency,peak_velocity,stick_count,velocity_margin,stick_slip,velocity_amplitude,steady_sliding\n"
    ));
    assert_eq!(stickslip::engine::metrics::METRIC_NAMES.len(), 9);
}

#[test]
fn a_creep_that_never_reaches_the_drive_velocity_leaves_the_oscillation_undetermined() {
    for set in ["system.damping=1e3", "friction.sigma2=1e3"] {
        let problem = load("lugre-1995.toml", &[set]);
        let (metrics, series) = metrics_and_series(&problem, 0.1);
        assert!(metrics.velocity_amplitude.is_none(), "{set}: {metrics:?}");
        assert!(metrics.steady_sliding.is_none(), "{set}: {metrics:?}");
        assert!(metrics.undetermined_reason().is_some(), "{set}");
        // The peak of a monotone rise is its value at the end of the run.
        let last = series.last().unwrap();
        assert_eq!(last.t, problem.duration());
        assert!(last.v < 0.5 * 0.1, "{set}: {last:?}");
        let peak = metrics.peak_velocity.unwrap();
        assert!(series.iter().all(|s| s.v <= peak * (1.0 + 1e-9)), "{set}: {peak}");
        assert!((peak - last.v).abs() <= 1e-6 * last.v, "{set}: {peak} vs {}", last.v);
    }
}
