//! Cancellation (`numerics::cancel`): a computation under a cancelled token stops
//! with `Error::Cancelled` (the numerical engine, a sweep, the advisor), and one
//! under no token is untouched.

use crate::common;

use stickslip::commands::advice::{advise, Query};
use stickslip::error::Error;
use stickslip::numerics::cancel::{self, Cancel};
use stickslip::problem::spec::{Problem, ProblemSpec};
use stickslip::query::sweep::{Sweep, Workers};
use stickslip::report::rows::RowFormat;

fn text(name: &str, extra: &str) -> String {
    std::fs::read_to_string(common::problem(name)).unwrap() + extra
}

/// A token that expires as soon as the computation is under way.
fn expiring() -> Cancel {
    Cancel::new().child(Some(std::time::Instant::now() + std::time::Duration::from_millis(50)))
}

#[test]
fn a_cancelled_numerical_run_stops_with_cancelled() {
    // About ten seconds of LuGre steps.
    let problem = Problem::from_toml_str(&text("lugre-1995.toml", ""), "lugre", &[]).unwrap();
    let duration = 60000.0;
    let stopped = cancel::scope(Some(&expiring()), || {
        problem.method().metrics(problem.design(), duration)
    });
    assert!(matches!(stopped, Err(Error::Cancelled)), "{stopped:?}");
    // Without a token, or under one not cancelled, a run is what it was.
    let alone = problem.method().metrics(problem.design(), problem.duration()).unwrap();
    let under = cancel::scope(Some(&Cancel::new()), || {
        problem.method().metrics(problem.design(), problem.duration())
    });
    assert_eq!(format!("{alone:?}"), format!("{:?}", under.unwrap()));
}

#[test]
fn a_cancelled_sweep_and_advisor_stop_with_cancelled() {
    let sweep_text = text(
        "stribeck-unstable.toml",
        "\n[sweep]\nsystem.damping = { from = 0.0, to = 0.3, steps = 300 }\nfriction.static_force = { from = 1.1, to = 2.0, steps = 300 }\n",
    );
    let spec = ProblemSpec::parse(&sweep_text, "sweep", &[]).unwrap();
    let sweep = Sweep::from_spec(&spec).unwrap();
    let workers = Workers::new(Some(2)).unwrap();
    let format = RowFormat::Json;
    let mut out = Vec::new();
    let total = sweep.grid().len();
    let stopped = cancel::scope(Some(&expiring()), || {
        sweep.write_rows(0..total, &format.rows(&sweep), &mut out, &|_| {}, &workers)
    });
    let message = format!("{stopped:?}");
    assert!(message.contains("Cancelled"), "{message}");
    // A LuGre least damping over a three-axis envelope: minutes of work.
    let advisor_text = text(
        "lugre-1995.toml",
        "\n[envelope]\nsystem.drive_velocity = { from = 0.01, to = 0.3 }\nsystem.mass = { from = 0.5, to = 2.0 }\n\
         friction.static_force = { from = 1.2, to = 2.0 }\n",
    );
    let spec = ProblemSpec::parse(&advisor_text, "advisor", &[]).unwrap();
    let stopped = cancel::scope(Some(&expiring()), || {
        advise(&spec, Query::MinDamping, None, "margin").map(|_| ())
    });
    assert!(matches!(stopped, Err(Error::Cancelled)), "{stopped:?}");
}
