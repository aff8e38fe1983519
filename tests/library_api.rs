//! The library's own entry points, as a front end (Python, a server) calls them.

mod common;

use std::path::Path;

use assert_cmd::Command;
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
fn defect_simulate_runs_the_designs_own_engine() {
    // It ran the stiction engine for every design: on lugre-1995 a period of
    // 7.61 s and a margin of −2.67, where the design's numerical engine gives
    // 6.36 s and −1.13.
    let problem = shipped("lugre-1995.toml");
    let cli = cli_metrics("lugre-1995.toml");
    let library = stickslip::simulate_for(problem.design(), problem.duration()).unwrap();
    let period = library.period.unwrap();
    assert!((period - cli["period"].as_f64().unwrap()).abs() < 1e-9 * period);
    assert!((library.velocity_margin - cli["velocity_margin"].as_f64().unwrap()).abs() < 1e-9);
    assert!((period - 6.3627).abs() < 1e-3, "period {period}");
    assert!((library.velocity_margin + 1.1345).abs() < 1e-3);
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
