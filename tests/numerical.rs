//! The numerical engine against the exact engine, the LuGre paper's example,
//! and its own convergence; short runs leave what they did not see
//! undetermined, and its work is bounded. (Bad model parameters are in
//! `tests/error_messages.rs`, with every other rule.)

use crate::common;

use common::run::{load, metrics_and_series, simulate};
use common::Command;
use std::path::Path;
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
fn a_break_away_at_once_at_920_m_per_s_is_simulated() {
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
fn min_damping_lands_on_the_safe_side_of_a_jumping_margin() {
    // LuGre's steady-state curve rises steeply to F_s near v = 0, so the
    // margin jumps across 0 (−0.017 to +0.022 between c = 0.3316 and 0.332).
    // Brent may stop on either side of a jump; the answer must be the safe one.
    let advisor = stickslip::query::advisor::Advisor::from_spec(&problem("lugre-1995.toml")).unwrap();
    let answer = advisor.min_damping().unwrap();
    assert!(answer.margin > 0.0, "margin {}", answer.margin);
    assert!((answer.damping - 0.3316).abs() < 1e-3, "c = {}", answer.damping);
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap()
}

#[test]
fn a_short_numerical_run_leaves_the_cycle_undetermined_and_follows_the_margin() {
    let short = ["--set", "simulation.duration=12", "--format", "json"];
    let (code, out, _) = simulate(
        "seed-sample.toml",
        &[&short[..], &["--set", "simulation.engine=numerical"]].concat(),
    );
    assert_eq!(code, 0);
    let numerical = json(&out);
    assert_eq!(numerical["stick_slip"], true, "{numerical}");
    assert!(numerical["velocity_margin"].as_f64().unwrap() < 0.0);
    for name in [
        "sticking_time",
        "slip_time",
        "period",
        "frequency",
        "velocity_amplitude",
    ] {
        assert!(numerical[name].is_null(), "{name} must be undetermined: {numerical}");
    }
    // The exact engine knows the cycle whatever the duration; both agree on the verdict.
    let exact = json(&simulate("seed-sample.toml", &short).1);
    assert_eq!(exact["stick_slip"], true);
    assert!((exact["sticking_time"].as_f64().unwrap() - 3.562297).abs() < 1e-6);
    assert_eq!(exact["freezing_time"], numerical["freezing_time"]);
    // The table says so, and --verbose says why.
    let (_, table, why) = simulate(
        "seed-sample.toml",
        &[
            "--set",
            "simulation.duration=12",
            "--set",
            "simulation.engine=numerical",
            "--verbose",
        ],
    );
    assert!(table.contains("sticking_time      undetermined"), "{table}");
    assert!(why.contains("ended before a complete stick-slip cycle"), "{why}");
    // Ended after the break-away but before the velocity peak: the peak is unknown too.
    let (_, out, _) = simulate(
        "seed-sample.toml",
        &[
            "--set",
            "simulation.duration=7.5",
            "--set",
            "simulation.engine=numerical",
            "--format",
            "json",
        ],
    );
    let early = json(&out);
    assert!(
        early["peak_velocity"].is_null() && early["stick_slip"] == true,
        "{early}"
    );
    // Ended before the block moved: the duration is at fault (exit 2), not the solver.
    let (code, _, err) = simulate(
        "seed-sample.toml",
        &["--set", "simulation.duration=5", "--set", "simulation.engine=numerical"],
    );
    assert_eq!(code, 2);
    assert!(
        err.starts_with(
            "error: --set simulation.duration=5: simulation.duration = 5: must be longer than the time to the first break-away"
        ),
        "{err}"
    );
    // A normal duration determines everything, as before.
    let full = json(
        &simulate(
            "seed-sample.toml",
            &["--set", "simulation.engine=numerical", "--format", "json"],
        )
        .1,
    );
    assert!(
        (full["sticking_time"].as_f64().unwrap() - 3.562297).abs() < 1e-6,
        "{full}"
    );
}

#[test]
fn numerical_work_is_bounded() {
    // A duration of 1e12 s is refused by name within a fraction of the budget.
    let (code, out, err) = simulate(
        "seed-sample.toml",
        &[
            "--set",
            "simulation.duration=1e12",
            "--set",
            "simulation.engine=numerical",
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty());
    assert!(
        err.starts_with(
            "error: --set simulation.duration=1e12: simulation.duration = 1000000000000: must be at most about"
        ) && err.contains("solver steps per run"),
        "{err}"
    );
    // A slip far shorter than the rounding of the time it happens at would
    // stall the solver: refused by name before any step.
    let (code, _, err) = simulate("stribeck-unstable.toml", &["--set", "system.mass=1e-40"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("system.mass") && err.contains("natural periods"), "{err}");
    // A creeping drive settles to steady sliding: the slide is not integrated for 3.7e7 s.
    let slow = load("stribeck-unstable.toml", &["system.drive_velocity=1e-7"]);
    let m = slow.method().metrics(slow.design(), slow.duration()).unwrap();
    assert!(!m.stick_slip && m.steady_sliding == Some(true), "{m:?}");
    assert_eq!(m.velocity_amplitude, Some(0.0));
    assert!(slow.duration() > 3e7, "{}", slow.duration());
}

/// Times at which the series goes from stick to slip (its break-aways after the first).
fn series_breakaways(series: &[stickslip::engine::trajectory::State]) -> Vec<f64> {
    use stickslip::engine::trajectory::Mode;
    series
        .windows(2)
        .filter(|w| w[0].mode == Mode::Stick && w[1].mode == Mode::Slip)
        .map(|w| w[1].t)
        .collect()
}

#[test]
fn fast_stribeck_stick_slip_is_counted_and_its_cycle_measured() {
    let problem = load(
        "stribeck-unstable.toml",
        &["system.stiffness=5000", "simulation.duration=2"],
    );
    use stickslip::engine::trajectory::Mode;
    let (metrics, series) = metrics_and_series(&problem, 1e-5);
    let breaks = series_breakaways(&series);
    assert!(breaks.len() > 10, "{breaks:?}");
    let series_period = breaks[breaks.len() - 1] - breaks[breaks.len() - 2];
    assert!(metrics.stick_count > 0, "{metrics:?}");
    let sticks = series
        .windows(2)
        .filter(|w| w[0].mode == Mode::Slip && w[1].mode == Mode::Stick)
        .count();
    assert_eq!(metrics.stick_count, sticks as u64, "{metrics:?}");
    let period = metrics.period.expect("a period");
    assert!(
        (period - series_period).abs() < 0.01 * series_period,
        "{period} vs {series_period}"
    );
    let sticking = metrics.sticking_time.expect("a sticking time");
    assert!((sticking - 6.67e-3).abs() < 0.05e-3, "{sticking}");
    // The default 300 s run holds thousands of cycles: no "raise simulation.duration".
    let (code, out, err) = simulate(
        "stribeck-unstable.toml",
        &["--set", "system.stiffness=5000", "--format", "json", "-v"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("raise simulation.duration"), "{err}");
    assert!(json(&out)["stick_count"].as_u64().unwrap() > 3000, "{out}");
}

#[test]
fn numerical_stiction_agrees_with_the_exact_engine_at_high_stiffness() {
    // At ζ = 1e-4 the velocity dips just below 0 at the end of a slip, within
    // one solver step: the stick must still be found.
    let sets = [
        "system.stiffness=5000",
        "system.damping_ratio=0.0001",
        "simulation.rtol=1e-10",
        "simulation.atol=1e-10",
    ];
    let metrics = |engine: &str| {
        let p = load("seed-sample.toml", &[&sets[..], &[engine]].concat());
        p.method().metrics(p.design(), p.duration()).unwrap()
    };
    let (exact, numerical) = (
        metrics("simulation.engine=exact"),
        metrics("simulation.engine=numerical"),
    );
    assert!(exact.stick_slip && numerical.stick_slip);
    assert_eq!(exact.stick_count, numerical.stick_count);
    for (name, a, b) in [
        ("period", exact.period, numerical.period),
        ("sticking_time", exact.sticking_time, numerical.sticking_time),
    ] {
        let (a, b) = (a.unwrap(), b.unwrap());
        assert!((a - b).abs() <= 1e-6 * a, "{name}: exact {a}, numerical {b}");
    }
}

#[test]
fn the_lugre_peak_velocity_is_the_peak_of_the_computed_motion() {
    // The shipped design: the reported peak is the largest velocity of a fine series.
    let problem = load("lugre-1995.toml", &[]);
    let (metrics, series) = metrics_and_series(&problem, 1e-3);
    let series_peak = series.iter().map(|s| s.v).fold(f64::MIN, f64::max);
    let peak = metrics.peak_velocity.unwrap();
    assert!(
        (peak - series_peak).abs() <= 1e-3 * series_peak,
        "{peak} vs {series_peak}"
    );
    // A light block is kicked at break-away by the bristle damping: as the
    // bristles relax from F_s/σ0 to F_c/σ0, the term σ1 ż delivers the impulse
    // σ1 (F_s − F_c)/σ0 = 1.46e-3 N·s within microseconds (LuGre with a
    // constant σ1 is not passive), so v reaches about 1.46e-3/m. A 1e-4 s series
    // steps over that spike, but its positions show it: x jumps by millimetres
    // in one sample, far more than its sampled velocities allow.
    let light = load("lugre-1995.toml", &["system.mass=1e-6", "simulation.duration=8"]);
    let (metrics, series) = metrics_and_series(&light, 1e-4);
    let peak = metrics.peak_velocity.unwrap();
    // Where the series jumps, and the bristle force just before it.
    let jump = series
        .windows(2)
        .max_by(|a, b| {
            let speed = |w: &[stickslip::engine::trajectory::State]| (w[1].x - w[0].x) / (w[1].t - w[0].t);
            speed(a).total_cmp(&speed(b))
        })
        .unwrap();
    let mean_speed = (jump[1].x - jump[0].x) / (jump[1].t - jump[0].t);
    let kick = 316.22776601683796 * (jump[0].friction_force - 1.0) / 1e5 / 1e-6;
    assert!((peak - kick).abs() < 0.1 * kick, "{peak} vs {kick}");
    let sampled = series.iter().map(|s| s.v).fold(f64::MIN, f64::max);
    assert!(mean_speed > 20.0 * sampled, "{mean_speed} vs {sampled}");
    assert!(peak >= mean_speed, "{peak} vs {mean_speed}");
}
