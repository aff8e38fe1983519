//! The numerical engine against the exact engine, the LuGre paper's example,
//! the linear stability of steady sliding, and its own convergence. (Bad
//! model parameters are in `tests/error_catalogue.rs`, with every other rule.)

use crate::common;

use std::path::Path;

use common::Command;
use stickslip::model::friction::FrictionModel;
use stickslip::query::compare::{as_model, compare};
use stickslip::{Metrics, ProblemSpec};

fn problem(name: &str) -> ProblemSpec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems").join(name);
    ProblemSpec::parse(&std::fs::read_to_string(path).unwrap(), name, &[]).unwrap()
}

fn metrics(spec: &ProblemSpec) -> Metrics {
    spec.scenario().metrics().unwrap()
}

fn with(spec: &ProblemSpec, edit: impl FnOnce(&mut ProblemSpec)) -> ProblemSpec {
    let mut s = spec.clone();
    edit(&mut s);
    s
}

#[test]
fn the_numerical_stiction_path_reproduces_the_exact_engine() {
    for name in ["seed-sample.toml", "lugre-1995-stiction.toml"] {
        let exact = problem(name);
        let numerical = with(&exact, |s| {
            s.simulation.engine = Some(stickslip::engine::method::Engine::Numerical)
        });
        let (e, n) = (metrics(&exact), metrics(&numerical));
        for (a, b, what) in [
            (e.freezing_time, n.freezing_time, "freezing"),
            (e.sticking_time.unwrap(), n.sticking_time.unwrap(), "sticking"),
            (e.slip_time.unwrap(), n.slip_time.unwrap(), "slip"),
            (e.period.unwrap(), n.period.unwrap(), "period"),
        ] {
            assert!((a - b).abs() < 1e-6, "{name} {what}: exact {a}, numerical {b}");
        }
        assert!((e.peak_velocity.unwrap() - n.peak_velocity.unwrap()).abs() < 1e-8);
        assert!((e.velocity_margin - n.velocity_margin).abs() < 1e-7);
        assert_eq!(e.stick_count, n.stick_count);
        assert_eq!(e.stick_slip, n.stick_slip);
    }
}

#[test]
fn lugre_reproduces_the_1995_example_and_its_period_ignores_the_stuck_threshold() {
    let lugre = problem("lugre-1995.toml");
    let mut periods = Vec::new();
    let mut onsets = Vec::new();
    for threshold in [1e-3, 1e-4, 1e-5] {
        let m = metrics(&with(&lugre, |s| s.friction.stuck_velocity = Some(threshold)));
        assert!(m.stick_slip);
        // Independent simulations of the LuGre paper's example: about 6.36 s and 0.370 m/s.
        assert!(
            (m.period.unwrap() / 6.36 - 1.0).abs() < 0.005,
            "period {:?} at {threshold}",
            m.period
        );
        assert!(
            (m.peak_velocity.unwrap() / 0.370 - 1.0).abs() < 0.005,
            "peak {} at {threshold}",
            m.peak_velocity.unwrap()
        );
        periods.push(m.period.unwrap());
        onsets.push((m.freezing_time, m.sticking_time.unwrap()));
    }
    let spread = periods.iter().fold(0.0f64, |a, p| a.max((p / periods[0] - 1.0).abs()));
    assert!(spread < 1e-5, "period moves with the threshold: {periods:?}");
    // Bristles creep while stuck: a lower threshold sees the "break-away" earlier.
    assert!(onsets[0].0 > onsets[1].0 && onsets[1].0 > onsets[2].0, "{onsets:?}");
    assert!(onsets[0].1 > onsets[1].1 && onsets[1].1 > onsets[2].1, "{onsets:?}");
}

#[test]
fn halving_rtol_changes_no_metric_by_more_than_a_tenth_of_a_percent() {
    for name in ["lugre-1995.toml", "stribeck-unstable.toml"] {
        let base = problem(name);
        let (a, b) = (
            metrics(&with(&base, |s| s.simulation.rtol = Some(1e-8))),
            metrics(&with(&base, |s| s.simulation.rtol = Some(5e-9))),
        );
        for ((metric, _, x), (_, _, y)) in a.entries().into_iter().zip(b.entries()) {
            if let (
                stickslip::engine::metrics::MetricValue::Number(Some(x)),
                stickslip::engine::metrics::MetricValue::Number(Some(y)),
            ) = (x, y)
            {
                assert!(
                    (x - y).abs() <= 1e-3 * x.abs().max(1e-12),
                    "{name} {metric}: {x} vs {y}"
                );
            }
        }
        assert_eq!(a.stick_count, b.stick_count);
    }
}

#[test]
fn unstable_steady_sliding_keeps_sticking_and_stable_sliding_does_not() {
    let unstable = problem("stribeck-unstable.toml");
    let m = metrics(&unstable);
    // c + dF/dv at v = u: 0.4 − 0.5 · 2 · (u/v_s) / v_s · e^{−1} with u = v_s = 0.1.
    let expected = 0.4 - 0.5 * 2.0 / 0.1 * (-1.0f64).exp();
    assert!((m.sliding_stability_margin.unwrap() - expected).abs() < 1e-12);
    assert!(m.sliding_stability_margin.unwrap() < 0.0);
    assert!(m.stick_slip && m.stick_count >= 5, "{m:?}");
    // Well on the stable side: heavy damping, and a drive velocity far up the curve.
    let stable = with(&unstable, |s| {
        s.system.damping = Some(5.0);
        s.system.drive_velocity = Some(0.5);
    });
    let m = metrics(&stable);
    assert!(m.sliding_stability_margin.unwrap() > 4.0);
    assert!(!m.stick_slip && m.stick_count == 0, "{m:?}");
    assert!(m.velocity_margin > 0.0);
}

#[test]
fn comparison_carries_sigma2_to_a_ground_damper() {
    let lugre = problem("lugre-1995.toml");
    let stiction = as_model(&lugre, FrictionModel::Stiction).unwrap();
    assert_eq!(stiction.system.damping, Some(0.4));
    assert_eq!(stiction.system.damper, Some(stickslip::DamperPlacement::Ground));
    // The stiction side of the comparison is exactly lugre-1995-stiction.toml.
    let reference = metrics(&problem("lugre-1995-stiction.toml"));
    let results = compare(&lugre, &[FrictionModel::Lugre, FrictionModel::Stiction]).unwrap();
    let with_duration = metrics(&with(&problem("lugre-1995-stiction.toml"), |s| {
        s.simulation.duration = Some(100.0)
    }));
    assert_eq!(results[1].1, with_duration);
    assert_eq!(results[1].1.period, reference.period);
    let out = Command::cargo_bin("stickslip")
        .unwrap()
        .args([
            "compare",
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("problems/lugre-1995.toml")
                .to_str()
                .unwrap(),
            "--models",
            "lugre,stiction",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let lugre_period = json["models"][0]["metrics"]["period"].as_f64().unwrap();
    let stiction_period = json["models"][1]["metrics"]["period"].as_f64().unwrap();
    let stated = json["models"][1]["relative_difference"]["period"].as_f64().unwrap();
    assert!((stated - (stiction_period - lugre_period) / lugre_period).abs() < 1e-15);
}

#[test]
fn series_and_plots_work_for_every_model() {
    for name in ["lugre-1995.toml", "stribeck-unstable.toml", "seed-sample.toml"] {
        let dir = common::tempdir().unwrap();
        let (csv, svg) = (dir.path().join("s.csv"), dir.path().join("p.svg"));
        Command::cargo_bin("stickslip")
            .unwrap()
            .arg("simulate")
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("problems").join(name))
            .arg("--series")
            .arg(&csv)
            .arg("--plot")
            .arg(&svg)
            .assert()
            .success();
        let text = std::fs::read_to_string(&csv).unwrap();
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').take(4).map(|c| c.parse().unwrap()).collect())
            .collect();
        assert!(rows.len() > 1000, "{name}");
        assert!(
            rows.windows(2).all(|w| w[0][0] <= w[1][0]),
            "{name}: times out of order"
        );
        assert!(text.contains(",stick\n") && text.contains(",slip\n"), "{name}");
        assert!(std::fs::read_to_string(&svg).unwrap().contains("friction force [N]"));
    }
}

#[test]
fn regression_solver_root_finding_panicked_at_920_m_per_s() {
    // diffsol's own root finder unwrapped an interpolation outside its step
    // (found by the fuzzer); events are now located on the dense output here.
    let spec = with(&problem("stribeck-unstable.toml"), |s| {
        s.system.drive_velocity = Some(920.1612152751542)
    });
    let m = metrics(&spec);
    assert_eq!(m.freezing_time, 0.0, "c u = 368 N ≥ F_s: break-away at once");
    assert!(!m.stick_slip);
}

#[test]
fn regression_min_damping_lands_on_the_safe_side_of_a_jumping_margin() {
    // LuGre's steady-state curve rises steeply to F_s near v = 0, so the
    // margin jumps across 0 (−0.017 to +0.022 between c = 0.3316 and 0.332).
    // Brent may stop on either side of a jump; the answer must be the safe one.
    let advisor = stickslip::query::advisor::Advisor::from_spec(&problem("lugre-1995.toml")).unwrap();
    let answer = advisor.min_damping().unwrap();
    assert!(answer.margin > 0.0, "margin {}", answer.margin);
    assert!((answer.damping - 0.3316).abs() < 1e-3, "c = {}", answer.damping);
}
