//! Regression tests of issue #10 ("advice that can be trusted"), the input,
//! check, safe-region and boundary defects, each named after its defect.

use crate::common;
use std::path::{Path, PathBuf};

use common::Command;
use stickslip::problem::fields::Field;
use stickslip::problem::scenario::Scenario;
use stickslip::query::boundary::Branches;
use stickslip::query::figures::FigureData;
use stickslip::query::margin::margin;
use stickslip::query::safe_region::{axis_range, boundary_2d_on};
use stickslip::query::sweep::Sweep;
use stickslip::ProblemSpec;

fn stickslip() -> Command {
    Command::cargo_bin("stickslip").expect("binary built")
}

fn problem_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems").join(name)
}

fn problem_file(name: &str) -> String {
    std::fs::read_to_string(problem_path(name)).unwrap()
}

fn spec(text: &str) -> ProblemSpec {
    ProblemSpec::parse(text, "test", &[]).unwrap()
}

fn margin_at(base: &Scenario, (x, xv): (Field, f64), (y, yv): (Field, f64)) -> f64 {
    let mut point = *base;
    x.set(&mut point, xv);
    y.set(&mut point, yv);
    margin(&point).unwrap()
}

/// The index `i` with `grid[i] <= v <= grid[i + 1]`.
fn cell_of(grid: &[f64], v: f64) -> usize {
    let tolerance = 1e-9 * (grid[grid.len() - 1] - grid[0]);
    (0..grid.len() - 1)
        .find(|&i| grid[i] - tolerance <= v && v <= grid[i + 1] + tolerance)
        .unwrap_or_else(|| panic!("{v} outside {grid:?}"))
}

/// Every segment of every branch lies in a cell of `xs × ys` whose corners
/// (margins recomputed here, independently of the tracer) lie on different
/// sides of `target`; returns how many segments were checked.
fn assert_segments_cross_changing_cells(
    base: &Scenario,
    (x, xs): (Field, &[f64]),
    (y, ys): (Field, &[f64]),
    branches: &Branches,
    target: f64,
) -> usize {
    let mut checked = 0;
    for (k, branch) in branches.iter().enumerate() {
        for pair in branch.windows(2) {
            let (mx, my) = (0.5 * (pair[0].0 + pair[1].0), 0.5 * (pair[0].1 + pair[1].1));
            let (i, j) = (cell_of(xs, mx), cell_of(ys, my));
            // Both ends must lie in that same cell: no jump across the map.
            for p in pair {
                assert!(
                    xs[i] - 1e-12 <= p.0
                        && p.0 <= xs[i + 1] + 1e-12
                        && ys[j] - 1e-12 <= p.1
                        && p.1 <= ys[j + 1] + 1e-12,
                    "branch {k}: segment {pair:?} leaves cell ({i}, {j})"
                );
            }
            let sides: Vec<bool> = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
                .iter()
                .map(|&(a, b)| margin_at(base, (x, xs[a]), (y, ys[b])) > target)
                .collect();
            assert!(
                sides.iter().any(|&s| s) && sides.iter().any(|&s| !s),
                "branch {k}: segment {pair:?} crosses cell ({i}, {j}) whose corners are all on one side"
            );
            checked += 1;
        }
    }
    checked
}

/// The safe-region map of `text` over `x`, `y` on `nodes × nodes` points,
/// checked cell by cell against the margin; returns its branches.
fn check_safe_region_map(text: &str, x: &str, y: &str, nodes: usize) -> Branches {
    let s = spec(text);
    let (x, y) = (axis_range(&s, x, "--x").unwrap(), axis_range(&s, y, "--y").unwrap());
    let base = s.scenario();
    let region = boundary_2d_on(&base, x, y, 0.0, nodes);
    assert_eq!((region.xs.len(), region.ys.len()), (nodes, nodes));
    for (i, &xv) in region.xs.iter().enumerate() {
        for (j, &yv) in region.ys.iter().enumerate() {
            let m = margin_at(&base, (x.field, xv), (y.field, yv));
            assert_eq!(region.safe[i][j], Some(m > 0.0), "cell ({xv}, {yv}): margin {m}");
        }
    }
    let checked = assert_segments_cross_changing_cells(
        &base,
        (x.field, &region.xs),
        (y.field, &region.ys),
        &region.branches,
        0.0,
    );
    assert!(checked + 1 >= nodes, "only {checked} segments");
    region.branches
}

#[test]
fn defect_15_stribeck_safe_region_traces_one_connected_branch_and_fills_by_the_margin() {
    // The map: c 0–4, u 0.01–0.5 (a log axis). The boundary is one
    // curve that comes down from the top edge, turns at c ≈ 3.4 and goes back
    // to c ≈ 1 at the bottom edge; joining the k-th roots of every column made
    // branch 1 jump from the upper to the lower part at c ≈ 0.99.
    let text = problem_file("stribeck-unstable.toml")
        + "[safe_region.range]\nsystem.damping = { from = 0.0, to = 4.0 }\n\
           system.drive_velocity = { from = 0.01, to = 0.5 }\n";
    let branches = check_safe_region_map(&text, "system.damping", "system.drive_velocity", 31);
    assert_eq!(branches.len(), 1, "{branches:?}");
    let branch = &branches[0];
    let ys: Vec<f64> = branch.iter().map(|p| p.1).collect();
    assert!(
        ys.iter().any(|&y| y > 0.49) && ys.iter().any(|&y| y < 0.011),
        "{branch:?}"
    );
    // The point below the lower part of the curve has no stick-slip.
    let base = spec(&text).scenario();
    assert!(margin_at(&base, (Field::Damping, 2.0), (Field::DriveVelocity, 0.02)) > 0.0);
}

#[test]
fn defect_15_lugre_safe_region_fills_by_the_margin_cell_by_cell() {
    let text = problem_file("lugre-1995.toml")
        + "[safe_region.range]\nsystem.damping = { from = 0.0, to = 3.0 }\n\
           system.drive_velocity = { from = 0.02, to = 0.3 }\n";
    let branches = check_safe_region_map(&text, "system.damping", "system.drive_velocity", 11);
    assert!(!branches.is_empty());
}

#[test]
fn defect_15_stribeck_sweep_map_boundary_reaches_every_sticking_cell() {
    // The sweep: its heat map drew the boundary only up to u ≈ 0.42
    // although c = 0.35, u = 0.45 sticks.
    let text = problem_file("stribeck-unstable.toml")
        + "[sweep]\nsystem.damping = { from = 0.0, to = 4.0, steps = 5 }\n\
           system.drive_velocity = { from = 0.05, to = 0.5, steps = 4 }\n";
    let s = spec(&text);
    let sweep = Sweep::from_spec(&s).unwrap();
    let figure = stickslip::problem::spec::FigureSpec {
        x: "system.damping".into(),
        y: "system.drive_velocity".into(),
        ..Default::default()
    };
    let data = FigureData::compute_on(&sweep, &figure, 1, 21).unwrap();
    let base = sweep.base();
    assert!(margin_at(&base, (Field::Damping, 0.35), (Field::DriveVelocity, 0.45)) < 0.0);
    // The heat map's cells: sticking exactly where the margin is negative.
    for (i, &xv) in data.map_x.iter().enumerate() {
        for (j, &yv) in data.map_y.iter().enumerate() {
            let m = margin_at(&base, (Field::Damping, xv), (Field::DriveVelocity, yv));
            let sticking = data.map[i][j];
            if m.abs() > 1e-3 {
                assert_eq!(
                    sticking > 0.0,
                    m < 0.0,
                    "cell ({xv}, {yv}): margin {m}, sticking time {sticking}"
                );
            }
        }
    }
    let checked = assert_segments_cross_changing_cells(
        &base,
        (Field::Damping, &data.map_x),
        (Field::DriveVelocity, &data.map_y),
        &data.boundary,
        0.0,
    );
    assert!(checked > 20);
    assert_eq!(data.boundary.len(), 1, "{:?}", data.boundary);
    // The curve reaches the top edge, past the sticking point (0.35, 0.45).
    assert!(
        data.boundary[0].iter().any(|&(x, y)| y > 0.49 && x > 0.2 && x < 0.6),
        "{:?}",
        data.boundary
    );
}

const SEED: &str = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.141\ndrive_velocity = 0.1\n\
                    [friction]\nmu = 0.1\nstatic_ratio = 1.5\n";

/// Run `stickslip args… FILE` on `text` written to a scratch file.
fn run_on(text: &str, args: &[&str]) -> std::process::Output {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("p.toml");
    std::fs::write(&file, text).unwrap();
    let mut cmd = stickslip();
    cmd.arg(args[0]).arg(&file).args(&args[1..]).current_dir(dir.path());
    cmd.output().unwrap()
}

fn stderr_of(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn defect_08_either_or_pairs_in_sweep_and_envelope_are_refused_naming_both() {
    let sweep = format!("{SEED}[sweep]\nfriction.mu = [0.1]\nfriction.kinetic_force = [1.0]\n");
    let out = run_on(&sweep, &["sweep"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    let err = stderr_of(&out);
    assert!(
        err.contains("sweep.friction.kinetic_force") && err.contains("sweep.friction.mu"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    for (first, second) in [
        ("system.damping_ratio = [0.1]", "system.damping = [0.5]"),
        ("friction.static_force = [2.0]", "friction.static_ratio = [1.2]"),
    ] {
        let text = format!("{SEED}[envelope]\n{first}\n{second}\n");
        let out = run_on(&text, &["min-damping"]);
        assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
        let err = stderr_of(&out);
        let path = |s: &str| format!("envelope.{}", s.split(' ').next().unwrap());
        assert!(err.contains(&path(first)) && err.contains(&path(second)), "{err}");
        // check reports it too.
        let out = run_on(&text, &["check"]);
        assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    }
    // An axis beside its partner held fixed in [friction]: the axis wins and
    // the fixed partner is not simulated (Field::set clears it).
    let text = SEED.replace("mu = 0.1\n", "kinetic_force = 5.0\n") + "[sweep]\nfriction.mu = [0.1]\n";
    let s = spec(&text);
    let swept = Sweep::from_spec(&s).unwrap().metrics_at(0).unwrap();
    let with_mu = spec(SEED).scenario().metrics().unwrap();
    let with_force = spec(&SEED.replace("mu = 0.1\n", "kinetic_force = 5.0\n"))
        .scenario()
        .metrics()
        .unwrap();
    assert_eq!(swept, with_mu);
    assert_ne!(swept, with_force);
}

#[test]
fn defect_17_set_of_a_parameter_held_in_envelope_or_sweep_is_refused() {
    let slideway = problem_path("guideline-slideway.toml");
    for set in ["friction.static_ratio=1.4", "friction.static_force=1.4"] {
        let out = stickslip()
            .args(["min-damping", slideway.to_str().unwrap(), "--set", set])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{set}: {}", stderr_of(&out));
        let err = stderr_of(&out);
        assert!(
            err.contains(&format!("--set {set}")) && err.contains("[envelope] friction.static_ratio"),
            "{err}"
        );
        assert!(out.stdout.is_empty());
    }
    // The envelope entry itself may be overridden: then it is the worst point.
    let out = stickslip()
        .args([
            "min-damping",
            slideway.to_str().unwrap(),
            "--format",
            "json",
            "--set",
            "envelope.friction.static_ratio=[1.4]",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr_of(&out));
    let json = String::from_utf8(out.stdout).unwrap();
    assert!(json.contains("1.4") && !json.contains("1.5"), "{json}");
    let out = stickslip()
        .args([
            "sweep",
            problem_path("seed-sweep.toml").to_str().unwrap(),
            "--set",
            "friction.mu=0.2",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    let err = stderr_of(&out);
    assert!(
        err.contains("--set friction.mu=0.2") && err.contains("[sweep] friction.mu"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

const SMALL_SWEEP: &str = "[sweep]\nfriction.static_ratio = [1.1, 1.5, 1.8]\nsystem.damping_ratio = [0.0, 0.3, 0.6]\n";

/// `check` and the command that would use the section (`sweep --plot`,
/// `report`) both refuse `text` with exit 2, naming `needle`.
fn check_and_run_refuse(text: &str, command: &[&str], needle: &str) {
    let dir = common::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let mut args: Vec<&str> = command.to_vec();
    args.extend(["--out", out_dir.to_str().unwrap()]);
    for args in [vec!["check"], args] {
        let out = run_on(text, &args);
        let err = stderr_of(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?} on\n{text}\n{err}");
        assert!(err.contains(needle), "{args:?}: {err} lacks {needle}");
    }
    assert!(!out_dir.exists(), "nothing written");
}

#[test]
fn defect_12_check_runs_the_validation_of_sweep_plot_and_report() {
    let figure = |body: &str| format!("{SEED}{SMALL_SWEEP}[[figure]]\n{body}\n");
    let plot = ["sweep", "--plot"];
    for (body, needle) in [
        ("x = \"friction.mu\"\ny = \"system.damping_ratio\"", "figure[1].x"),
        (
            "x = \"system.damping_ratio\"\ny = \"system.damping_ratio\"",
            "figure[1].y",
        ),
        (
            "x = \"friction.static_ratio\"\ny = \"system.damping_ratio\"\nfixed.friction.mu = \"a\"",
            "figure[1].fixed.friction.mu",
        ),
        (
            "x = \"friction.static_ratio\"\ny = \"system.damping_ratio\"\nfixed.system.mass = -1",
            "figure[1].fixed.system.mass = -1",
        ),
        (
            "x = \"friction.static_ratio\"\ny = \"system.damping_ratio\"\nfixed.system.damping = 0.1",
            "figure[1].fixed.system.damping",
        ),
    ] {
        check_and_run_refuse(&figure(body), &plot, needle);
    }
    let report = |body: &str| format!("{SEED}[report]\n{body}\n");
    for (body, needle) in [
        (
            "range.friction.mu = { from = 0.5, to = 0.1 }",
            "report.range.friction.mu.to",
        ),
        (
            "range.friction.mu = { from = 0.2, to = 0.2 }",
            "report.range.friction.mu.to",
        ),
        (
            "range.system.mass = { from = 0.5, to = 2.0 }",
            "report.range.system.mass",
        ),
        (
            "damping_table.friction.static_ratio = [1.2, 1.4]",
            "report.damping_table",
        ),
        (
            "damping_table.friction.static_ratio = [1.2, 0.4]\ndamping_table.friction.mu = [0.1]",
            "friction.static_ratio = 0.4",
        ),
    ] {
        check_and_run_refuse(&report(body), &["report"], needle);
    }
    // A valid file is still valid.
    let out = run_on(
        &figure("x = \"friction.static_ratio\"\ny = \"system.damping_ratio\""),
        &["check"],
    );
    assert!(out.status.success(), "{}", stderr_of(&out));
}

#[test]
fn defect_12_figures_differing_only_in_fixed_write_distinct_files() {
    let text = format!(
        "{SEED}[sweep]\nfriction.static_ratio = [1.1, 1.8]\nsystem.damping_ratio = [0.0, 0.6]\nfriction.mu = [0.1, 0.3]\n\
         [[figure]]\nx = \"friction.static_ratio\"\ny = \"system.damping_ratio\"\nfixed.friction.mu = 0.1\n\
         [[figure]]\nx = \"friction.static_ratio\"\ny = \"system.damping_ratio\"\nfixed.friction.mu = 0.3\n"
    );
    let dir = common::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out = run_on(&text, &["sweep", "--plot", "--out", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr_of(&out));
    let read = |name: &str| std::fs::read_to_string(out_dir.join(name)).unwrap();
    for kind in ["surface", "map"] {
        let first = read(&format!("sticking_time-static_ratio-damping_ratio-{kind}.svg"));
        let second = read(&format!("sticking_time-static_ratio-damping_ratio-figure2-{kind}.svg"));
        assert!(first.contains("friction.mu = 0.1") && second.contains("friction.mu = 0.3"));
    }
}

#[test]
fn defect_09_check_of_a_huge_grid_is_bounded_and_finds_a_bad_point_past_its_start() {
    let huge = "[sweep]\nfriction.static_ratio = { from = 1.1, to = 1.8, steps = 10000000 }\n\
                system.damping_ratio = { from = 0.0, to = 1.0, steps = 10000000 }\n";
    let out = run_on(&format!("{SEED}{huge}"), &["check"]);
    assert!(out.status.success(), "{}", stderr_of(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("100000000000000 points") && text.contains("1048576 of its points checked"),
        "{text}"
    );
    // The bad mass is in the second half of the grid: far beyond any prefix a bounded check could read.
    let bad = format!("{SEED}[sweep]\nsystem.mass = [1.0, -1.0]\n{}", &huge[8..]);
    let out = run_on(&bad, &["check"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    assert!(stderr_of(&out).contains("system.mass = -1"), "{}", stderr_of(&out));
}

#[test]
fn defect_14_safe_region_of_one_parameter_writes_its_out_directory() {
    let dir = common::tempdir().unwrap();
    let out_dir = dir.path().join("region");
    let out = stickslip()
        .args(["safe-region", problem_path("safe-region.toml").to_str().unwrap()])
        .args(["--x", "system.drive_velocity", "--out", out_dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr_of(&out));
    assert!(stderr_of(&out).contains("wrote "));
    let csv = std::fs::read_to_string(out_dir.join("safe-intervals.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("system.drive_velocity.safe_from,system.drive_velocity.safe_to")
    );
    // The written intervals are the printed ones.
    let printed = stickslip()
        .args(["safe-region", problem_path("safe-region.toml").to_str().unwrap()])
        .args(["--x", "system.drive_velocity", "--format", "csv"])
        .output()
        .unwrap();
    assert_eq!(csv.as_bytes(), &printed.stdout[..]);
    assert!(csv.lines().count() >= 2, "{csv}");
    let svg = std::fs::read_to_string(out_dir.join("safe-intervals.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("system.drive_velocity [m/s]") && svg.contains("no stick-slip"));
}

#[test]
fn defect_13_safe_region_chart_names_the_overflowing_friction_drop_and_its_written_values() {
    let out = stickslip()
        .args(["safe-region", problem_path("safe-region.toml").to_str().unwrap()])
        .args([
            "--set",
            "system.stiffness=1e-300",
            "--set",
            "system.drive_velocity=1e-300",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    let err = stderr_of(&out);
    assert!(!err.contains("static_force = inf"), "{err}");
    assert!(
        err.contains("friction drop β")
            && err.contains("system.drive_velocity = 1e-300 m/s")
            && err.contains("system.stiffness = 1e-300 N/m"),
        "{err}"
    );
}

#[test]
fn defect_12_check_runs_the_validation_of_safe_region() {
    for (section, needle, run) in [
        (
            "x = \"system.damping_ratio\"\nrange.system.damping_ratio = { from = 0.5, to = 0.1 }",
            "safe_region.range.system.damping_ratio.to",
            &["safe-region"][..],
        ),
        // A range is checked even while no axis uses it: it is wrong as written.
        (
            "range.friction.mu = { from = 0.2, to = 0.2 }",
            "safe_region.range.friction.mu.to",
            &["safe-region", "--x", "friction.mu"][..],
        ),
        (
            "x = \"simulation.duration\"",
            "safe_region.x = simulation.duration",
            &["safe-region"][..],
        ),
        (
            "x = \"friction.mu\"\ny = \"friction.mu\"",
            "safe_region.y = friction.mu",
            &["safe-region"][..],
        ),
    ] {
        let text = format!("{SEED}[safe_region]\n{section}\n");
        let out = run_on(&text, &["check"]);
        assert_eq!(out.status.code(), Some(2), "{section}: {}", stderr_of(&out));
        assert!(stderr_of(&out).contains(needle), "{section}: {}", stderr_of(&out));
        let out = run_on(&text, run);
        assert_eq!(out.status.code(), Some(2), "{run:?} refuses it too: {section}");
    }
}
