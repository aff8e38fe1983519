//! What the text answers say once, say only where it informs, and name: the
//! sticking-time floor, a summary's solve, the design's checked points, the files
//! `safe-region --out` wrote, and the two curves of `fit.svg`.

use crate::common::{problem, stickslip, tempdir};

/// The explanation that follows the floor ΔF/(k u) where it first bears on an answer.
const FLOOR_EXPLAINED: &str = "damping alone cannot shorten a stick below it";

/// `stickslip ARGS…` run in `dir`: its stdout and stderr, after checking it succeeded.
fn run(dir: &std::path::Path, args: &[&str]) -> (String, String) {
    let out = stickslip().current_dir(dir).args(args).output().unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(out.status.success(), "{args:?}: {stderr}");
    (stdout, stderr)
}

fn shipped(name: &str) -> String {
    problem(name).to_str().unwrap().to_string()
}

#[test]
fn the_floor_is_left_out_where_nothing_sticks_and_no_limit_is_asked() {
    let dir = tempdir().unwrap();
    let (text, _) = run(dir.path(), &["min-damping", &shipped("min-damping.toml")]);
    assert!(text.contains("sticking time  0 s"), "{text}");
    assert!(!text.contains("floor"), "{text}");
    let (text, _) = run(dir.path(), &["design", &shipped("design-slideway.toml")]);
    assert!(!text.contains("floor"), "{text}");
}

#[test]
fn the_floor_is_explained_where_a_sticking_time_limit_is_asked() {
    let dir = tempdir().unwrap();
    for command in ["min-damping", "design"] {
        let (text, _) = run(dir.path(), &[command, &shipped("tolerable-stick.toml")]);
        assert_eq!(text.matches("floor          ΔF/(k u)").count(), 1, "{text}");
        assert_eq!(text.matches(FLOOR_EXPLAINED).count(), 1, "{text}");
    }
}

#[test]
fn an_infeasible_design_explains_the_floor_once() {
    let dir = tempdir().unwrap();
    let (text, _) = run(
        dir.path(),
        &["design", &shipped("design-slideway.toml"), "--set", "design.budget=0.5"],
    );
    assert!(text.contains("least-bad design"), "{text}");
    assert_eq!(text.matches(FLOOR_EXPLAINED).count(), 1, "{text}");
}

#[test]
fn a_design_states_its_checked_points_once() {
    let dir = tempdir().unwrap();
    let (text, _) = run(dir.path(), &["design", &shipped("design-slideway.toml")]);
    assert_eq!(text.matches(" points of the envelope").count(), 1, "{text}");
    assert!(
        text.contains("checked: re-evaluated at 12850 points of the envelope"),
        "{text}"
    );
    assert!(
        text.contains("the sticking time, re-simulated over the envelope it was checked on"),
        "{text}"
    );
}

#[test]
fn a_summary_says_it_was_solved_and_claims_no_standard_errors() {
    let dir = tempdir().unwrap();
    let (text, _) = run(dir.path(), &["identify", &shipped("identify-summary.toml")]);
    assert!(text.contains("\nparameters\n"), "{text}");
    assert!(!text.contains("standard error"), "{text}");
    assert!(!text.contains("iterations"), "{text}");
    assert!(
        text.contains("solved exactly by root finding on the exact engine ("),
        "{text}"
    );
    // A record's fit has standard errors and iterates.
    let (text, _) = run(dir.path(), &["identify", &shipped("identify-rig.toml")]);
    assert!(text.contains("parameters (± 1 standard error)"), "{text}");
    assert!(text.contains(" iterations"), "{text}");
}

#[test]
fn safe_region_out_names_the_files_it_wrote() {
    let dir = tempdir().unwrap();
    let (text, notes) = run(
        dir.path(),
        &["safe-region", &shipped("safe-region.toml"), "--out", "maps"],
    );
    assert_eq!(notes, "wrote maps/universal-chart.csv and maps/universal-chart.svg\n");
    assert!(!text.contains("maps"), "{text}");
    for file in ["universal-chart.csv", "universal-chart.svg"] {
        assert!(dir.path().join("maps").join(file).is_file(), "{file}");
    }
    let (_, notes) = run(
        dir.path(),
        &[
            "safe-region",
            &shipped("safe-region.toml"),
            "--x",
            "system.drive_velocity",
            "--out",
            "line",
        ],
    );
    assert_eq!(notes, "wrote line/safe-intervals.csv and line/safe-intervals.svg\n");
    let (_, notes) = run(
        dir.path(),
        &["safe-region", &shipped("safe-region.toml"), "--out", "maps", "--quiet"],
    );
    assert_eq!(notes, "");
}

/// The stroke width of the first line drawn in `colour` (`#RRGGBB`) in `svg`, and where it is.
fn first_line(svg: &str, colour: &str) -> (usize, f64) {
    let at = svg
        .find(&format!("stroke=\"{colour}\""))
        .unwrap_or_else(|| panic!("no line in {colour}"));
    let element = &svg[svg[..at].rfind('<').unwrap()..at + svg[at..].find('>').unwrap()];
    let width = element
        .split("stroke-width=\"")
        .nth(1)
        .and_then(|w| w.split('"').next())
        .and_then(|w| w.parse().ok())
        .unwrap_or(1.0);
    (at, width)
}

#[test]
fn fit_svg_draws_the_measured_record_wide_under_the_thin_fitted_line() {
    let dir = tempdir().unwrap();
    run(
        dir.path(),
        &["identify", &shipped("identify-rig.toml"), "--out", "fitted"],
    );
    let svg = std::fs::read_to_string(dir.path().join("fitted").join("fit.svg")).unwrap();
    let (measured_at, measured_width) = first_line(&svg, "#96BEEB");
    let (fitted_at, fitted_width) = first_line(&svg, "#FF0000");
    assert!(
        measured_at < fitted_at,
        "the measured record is drawn first, under the fit"
    );
    assert!(
        measured_width >= 4.0 * fitted_width,
        "{measured_width} vs {fitted_width}"
    );
    for label in [">\nmeasured\n<", ">\nfitted\n<"] {
        assert!(svg.contains(label), "legend {label}");
    }
}
