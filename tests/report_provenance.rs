//! The report's "How these numbers were obtained" names the engine, margin
//! and cost that produced its numbers, read from the problem it ran.

use crate::common;
use std::path::{Path, PathBuf};

use common::Command;

fn problem(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems").join(name)
}

/// The Markdown report of `file`, and its section "How these numbers were obtained".
fn report(file: &Path) -> (String, String) {
    let dir = common::tempdir().unwrap();
    Command::cargo_bin("stickslip")
        .unwrap()
        .arg("report")
        .arg(file)
        .arg("--out")
        .arg(dir.path())
        .assert()
        .success();
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    let method = md
        .split("## How these numbers were obtained")
        .nth(1)
        .expect("the report has its method section")
        .to_string();
    (md, method)
}

const EXACT_ENGINE: &str = "Engine: the exact solution of the stiction model";
const CLOSED_FORM_MARGIN: &str = "after a break-away at F_s, in closed form";
const LOG_COST: &str = "cost is the weighted relative change Σ w |ln(new/old)|";

#[test]
fn defect_report_says_how_its_numbers_were_obtained() {
    // LuGre: the numerical engine with its tolerances, the margin integrated on the steady-state curve.
    let (_, lugre) = report(&problem("lugre-1995.toml"));
    assert!(!lugre.contains(EXACT_ENGINE), "{lugre}");
    assert!(!lugre.contains(CLOSED_FORM_MARGIN), "{lugre}");
    assert!(lugre.contains("Engine: numerical, for the lugre model"), "{lugre}");
    assert!(
        lugre.contains("relative tolerance 1e-8, absolute tolerance 1e-8"),
        "{lugre}"
    );
    assert!(lugre.contains("LuGre's steady-state curve g(v) + σ2 v"), "{lugre}");

    // A linear cost on one varied parameter is named, and the log one only where it applies.
    let dir = common::tempdir().unwrap();
    let linear = dir.path().join("linear-cost.toml");
    let text = std::fs::read_to_string(problem("guideline-report.toml")).unwrap()
        + "\n[[design.vary]]\nparam = \"system.damping_ratio\"\nmin = 0.01\nmax = 1.0\ncost_model = \"linear\"\n";
    std::fs::write(&linear, text).unwrap();
    let (md, _) = report(&linear);
    assert!(
        md.contains("cost is the weighted absolute change Σ w |new − old|, in each parameter's unit"),
        "{md}"
    );
    assert!(!md.contains("|ln(new/old)|"), "{md}");

    // Stiction with log costs keeps its engine's wording; its searches are the
    // same as every model's (bisection on the requirement for least damping).
    let (md, stiction) = report(&problem("guideline-report.toml"));
    assert!(stiction.contains(
        "Engine: the exact solution of the stiction model — each slip a free damped oscillator in closed form, \
         each stick a linear force ramp; stick instants found by bracketed Newton iteration to machine precision."
    ));
    assert!(stiction.contains(
        "Velocity margin M = v_min/u of the free oscillation after a break-away at F_s, in closed form; \
         boundaries by Brent's method (argmin) to 1e-13 relative, least damping and one-parameter changes by \
         bisection on the requirement to 1e-13 relative."
    ));
    assert!(md.contains(LOG_COST), "{md}");
}
