//! Regressions of issue #10 in the engines: short numerical runs, bounded
//! work, non-finite results, messages, and lasting oscillations.

use crate::common;

use common::problem;

use common::Command;
use stickslip::engine::method::steady_sliding;
use stickslip::Problem;

/// The problem file `name` with `--set` overrides, validated.
fn load(name: &str, sets: &[&str]) -> Problem {
    let overrides: Vec<stickslip::Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
    Problem::load(&problem(name), &overrides).unwrap()
}

/// `stickslip simulate NAME ARGS…`: (exit code, stdout, stderr).
fn simulate(name: &str, args: &[&str]) -> (i32, String, String) {
    let out = Command::cargo_bin("stickslip")
        .unwrap()
        .arg("simulate")
        .arg(problem(name))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap()
}

#[test]
fn defect_05_a_short_numerical_run_leaves_the_cycle_undetermined_and_follows_the_margin() {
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
fn defect_09_numerical_work_is_bounded() {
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

#[test]
fn defect_10_designs_whose_scales_overflow_are_refused_by_name() {
    let dir = common::tempdir().unwrap();
    let plot = dir.path().join("x.svg");
    let (code, _, err) = simulate(
        "seed-sample.toml",
        &[
            "--set",
            "system.stiffness=1e-200",
            "--set",
            "system.drive_velocity=1e-200",
            "--plot",
            plot.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("system.stiffness") && err.contains("1e-200") && err.contains("F_s/(k u)"),
        "{err}"
    );
    assert!(!plot.exists());
    let series = dir.path().join("s.csv");
    let (code, _, err) = simulate(
        "seed-sample.toml",
        &[
            "--set",
            "system.damping_ratio=1e300",
            "--series",
            series.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("damping ratio") && err.contains("1e300"), "{err}");
    assert!(!series.exists());
    // Within the range every series value is finite, however overdamped.
    let edge = load("seed-sample.toml", &["system.damping_ratio=1e100"]);
    let samples = edge.method().sample(edge.design(), 10.0, 1.0).unwrap();
    assert!(samples
        .iter()
        .all(|s| s.t.is_finite() && s.x.is_finite() && s.v.is_finite()));
}

#[test]
fn defect_13_messages_show_short_numbers_and_the_limit_that_helps() {
    let (code, _, err) = simulate("seed-sample.toml", &["--set", "system.mass=-1e300"]);
    assert_eq!(code, 2);
    assert_eq!(
        err,
        "error: --set system.mass=-1e300: system.mass = -1e300: must be a finite number > 0 (kg)\n"
    );
    // The same wherever an input error is raised.
    let (_, _, err) = simulate("seed-sample.toml", &["--set", "simulation.output_step=-1e-300"]);
    assert_eq!(
        err,
        "error: --set simulation.output_step=-1e-300: simulation.output_step = -1e-300: must be a finite number > 0 (s)\n"
    );
    // A stuck threshold above the drive velocity: raising the duration cannot help.
    let (code, _, err) = simulate("lugre-1995.toml", &["--set", "friction.stuck_velocity=1"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("friction.stuck_velocity = 1") && err.contains("below the drive velocity"),
        "{err}"
    );
    assert!(!err.contains("duration"), "{err}");
    // Bristles too stiff to integrate: an input error naming sigma0 and its range.
    let (code, _, err) = simulate("lugre-1995.toml", &["--set", "friction.sigma0=1e12"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("friction.sigma0") && err.contains("at most 1e9 × system.stiffness"),
        "{err}"
    );
}

#[test]
fn defect_16_a_lasting_oscillation_is_not_steady_sliding() {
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

/// The metrics and a series of `problem`, from the same run settings.
fn metrics_and_series(problem: &Problem, step: f64) -> (stickslip::Metrics, Vec<stickslip::engine::trajectory::State>) {
    let metrics = problem.method().metrics(problem.design(), problem.duration()).unwrap();
    let series = problem
        .method()
        .sample(problem.design(), problem.duration(), step)
        .unwrap();
    (metrics, series)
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
fn finding_n1_fast_stribeck_stick_slip_is_counted_and_its_cycle_measured() {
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
fn finding_n1_numerical_stiction_agrees_with_the_exact_engine_at_high_stiffness() {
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
fn finding_n3_lugre_peak_velocity_is_the_peak_of_the_computed_motion() {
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

#[test]
fn finding_n4_a_creep_that_never_reaches_the_drive_velocity_leaves_the_oscillation_undetermined() {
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
