//! The library's own entry points, as a front end (Python, a server) calls them.

use std::path::Path;

use crate::common::Command;
use stickslip::{Motion, Problem};

fn shipped(name: &str) -> Problem {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems").join(name);
    Problem::load(&path, &[]).expect("a shipped problem")
}

/// The CLI's `simulate --format json` of a shipped problem: an independent
/// route to the design's own engine.
fn cli_metrics(name: &str) -> serde_json::Value {
    let out = Command::cargo_bin("stickslip")
        .unwrap()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["simulate", &format!("problems/{name}"), "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn simulate_runs_the_designs_own_engine() {
    // It ran the stiction engine for every design: on lugre-1995 a period of
    // 7.61 s and a margin of −2.67, where the design's numerical engine gives
    // 6.36 s and −0.80 (−1.13 while the margin's viscous term σ2|v| pushed a
    // reversed block on instead of damping it).
    let problem = shipped("lugre-1995.toml");
    let cli = cli_metrics("lugre-1995.toml");
    let library = stickslip::simulate_for(problem.design(), problem.duration()).unwrap();
    let period = library.period.unwrap();
    assert!((period - cli["period"].as_f64().unwrap()).abs() < 1e-9 * period);
    assert!((library.velocity_margin - cli["velocity_margin"].as_f64().unwrap()).abs() < 1e-9);
    assert!((period - 6.3627).abs() < 1e-3, "period {period}");
    assert!((library.velocity_margin + 0.8024).abs() < 1e-3);
    // Its default duration reaches the same steady cycle.
    let default = stickslip::simulate(problem.design()).unwrap();
    assert!((default.period.unwrap() - period).abs() < 1e-6 * period);
    // The exact engine refuses the LuGre design instead of answering for its stiction forces.
    let refused = Motion::new(problem.design()).unwrap_err();
    assert_eq!(refused.field, "friction.model");
    assert_eq!(refused.value, "lugre");
    // A stiction design is still solved exactly, through the same call.
    let stiction = shipped("lugre-1995-stiction.toml");
    let exact = stickslip::simulate_for(stiction.design(), stiction.duration()).unwrap();
    let cli = cli_metrics("lugre-1995-stiction.toml");
    assert_eq!(exact.period, cli["period"].as_f64());
    assert_eq!(exact.velocity_margin, cli["velocity_margin"].as_f64().unwrap());
}

fn seed_sweep() -> stickslip::Sweep {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/seed-sweep.toml")).unwrap();
    stickslip::Sweep::from_spec(&stickslip::ProblemSpec::parse(&text, "seed-sweep.toml", &[]).unwrap()).unwrap()
}

#[test]
fn a_sweep_refuses_point_ranges_outside_its_grid() {
    // A reversed range wrapped around to ~2^64 points (a hang); one past the
    // end repeated the first points.
    let sweep = seed_sweep();
    let workers = stickslip::Workers::new(Some(1)).unwrap();
    let total = sweep.grid().len();
    #[allow(clippy::reversed_empty_ranges)] // reversed on purpose
    let reversed = 5..2;
    for range in [reversed, 0..total + 1, total + 3..total + 4] {
        let refused = sweep.validate(range.clone(), &workers).unwrap_err().to_string();
        assert!(refused.contains(&format!("within 0..{total}")), "{refused}");
        let mut out = Vec::new();
        assert!(sweep
            .write_rows(
                range,
                &stickslip::RowFormat::Csv.rows(&sweep),
                &mut out,
                &|_| {},
                &workers
            )
            .is_err());
        assert!(out.is_empty());
    }
    assert!(sweep.metrics_at(total).is_err());
    assert!(sweep.metrics_at(total - 1).is_ok());
    sweep.validate(0..total, &workers).unwrap();
}

#[test]
fn the_library_refuses_durations_and_thread_counts_it_cannot_run() {
    let design = *shipped("seed-sample.toml").design();
    for duration in [f64::NAN, -1.0, 0.0, f64::INFINITY] {
        let refused = stickslip::simulate_for(&design, duration).unwrap_err().to_string();
        assert!(
            refused.contains("simulation.duration") && refused.contains("a finite number > 0 (s)"),
            "{refused}"
        );
    }
    let lugre = *shipped("lugre-1995.toml").design();
    assert!(stickslip::simulate_for(&lugre, f64::NAN).unwrap_err().is_input_error());
    for threads in [0, stickslip::Workers::most() + 1, usize::MAX] {
        let refused = stickslip::Workers::new(Some(threads))
            .err()
            .expect("refused")
            .to_string();
        assert!(refused.starts_with("threads = "), "{refused}");
    }
    assert!(stickslip::Workers::new(Some(stickslip::Workers::most())).is_ok());
}

#[test]
fn a_problem_simulates_as_its_file_asks() {
    // The file's duration of 100 s, not the engine's default: what the CLI prints.
    let problem = shipped("lugre-1995.toml");
    let cli = cli_metrics("lugre-1995.toml");
    let metrics = problem.metrics().unwrap();
    assert_eq!(metrics.period, cli["period"].as_f64());
    assert_eq!(metrics.stick_count, cli["stick_count"].as_u64().unwrap());
}
