//! `safe-region`: its boundaries lie on zero margin, a Stribeck or LuGre
//! region is filled by the margin cell by cell and traced as connected
//! branches, one parameter writes its intervals, and a chart names what
//! overflowed.

use crate::common;

use common::run::{problem_file, refused, spec, stderr_of};
use common::{problem, simulate, stickslip};
use stickslip::problem::fields::Field;
use stickslip::problem::scenario::Scenario;
use stickslip::query::boundary::Branches;
use stickslip::query::figures::FigureData;
use stickslip::query::margin::margin;
use stickslip::query::safe_region::{axis_range, boundary_2d, boundary_2d_on, critical_damping_ratio, safe_intervals};
use stickslip::query::sweep::Sweep;
use stickslip::DamperPlacement;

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
fn a_stribeck_safe_region_traces_one_connected_branch_and_fills_by_the_margin() {
    // The map c 0–4, u 0.01–0.5 (a log axis). The boundary is one curve that
    // comes down from the top edge, turns at c ≈ 3.4 and goes back to c ≈ 1
    // at the bottom edge; joining the k-th roots of every column would make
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
    // A point below the lower part of the curve has no stick-slip.
    let base = spec(&text).scenario();
    assert!(margin_at(&base, (Field::Damping, 2.0), (Field::DriveVelocity, 0.02)) > 0.0);
}

#[test]
fn a_lugre_safe_region_fills_by_the_margin_cell_by_cell() {
    let text = problem_file("lugre-1995.toml")
        + "[safe_region.range]\nsystem.damping = { from = 0.0, to = 3.0 }\n\
           system.drive_velocity = { from = 0.02, to = 0.3 }\n";
    let branches = check_safe_region_map(&text, "system.damping", "system.drive_velocity", 11);
    assert!(!branches.is_empty());
}

#[test]
fn a_stribeck_sweep_maps_boundary_reaches_every_sticking_cell() {
    // A heat map of this sweep once drew the boundary only up to u ≈ 0.42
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

#[test]
fn a_safe_region_of_one_parameter_writes_its_out_directory() {
    let dir = common::tempdir().unwrap();
    let out_dir = dir.path().join("region");
    let out = stickslip()
        .args(["safe-region", problem("safe-region.toml").to_str().unwrap()])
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
        .args(["safe-region", problem("safe-region.toml").to_str().unwrap()])
        .args(["--x", "system.drive_velocity", "--format", "csv"])
        .output()
        .unwrap();
    assert_eq!(csv.as_bytes(), &printed.stdout[..]);
    assert!(csv.lines().count() >= 2, "{csv}");
    let svg = std::fs::read_to_string(out_dir.join("safe-intervals.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("system.drive_velocity [m/s]") && svg.contains("no stick-slip"));
}

#[test]
fn the_safe_region_chart_names_the_overflowing_friction_drop_and_its_written_values() {
    let out = stickslip()
        .args(["safe-region", problem("safe-region.toml").to_str().unwrap()])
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
fn safe_region_boundaries_lie_on_zero_margin() {
    let s = spec(&problem_file("safe-region.toml"));
    let x = axis_range(&s, "friction.static_ratio", "--x").unwrap();
    let y = axis_range(&s, "system.damping_ratio", "--y").unwrap();
    let region = boundary_2d(&s.scenario(), x, y, 0.0);
    assert_eq!(region.branches.len(), 1);
    for &(xv, yv) in &region.branches[0] {
        let mut p = s.scenario();
        x.field.set(&mut p, xv);
        y.field.set(&mut p, yv);
        assert!(
            margin(&p).unwrap().abs() < 1e-9,
            "M({xv}, {yv}) = {}",
            margin(&p).unwrap()
        );
    }
    let u = axis_range(&s, "system.drive_velocity", "--x").unwrap();
    let intervals = safe_intervals(&s.scenario(), &u, 0.0).unwrap();
    assert_eq!(intervals.len(), 1);
    let (from, to) = intervals[0];
    assert_eq!(to, 1.0);
    let mut edge = s.scenario();
    Field::DriveVelocity.set(&mut edge, from);
    assert!(margin(&edge).unwrap().abs() < 1e-9);
    // ζ*(β) is universal: designs with the same β share it.
    let beta = common::seed_design().friction_drop();
    // β ∝ √(m/k)/u: m = 4, k = 0.5 (4 × √(m/k)) at 4 × the speed.
    let scaled = common::design(
        4.0,
        0.5,
        critical_damping_ratio(beta).unwrap(),
        0.4,
        0.1,
        1.5,
        DamperPlacement::Ground,
    );
    assert!((scaled.friction_drop() - beta).abs() < 1e-12 * beta);
    assert!(simulate(&scaled).velocity_margin.abs() < 1e-9);
}

#[test]
fn safe_region_refuses_two_axes_of_one_either_or_pair() {
    let file = problem("safe-region.toml").display().to_string();
    let stderr = refused(&[
        "safe-region",
        &file,
        "--x",
        "system.damping_ratio",
        "--y",
        "system.damping",
    ]);
    assert!(
        stderr.contains("--y = system.damping: must be a parameter other than --x = system.damping_ratio and its either-or partner system.damping"),
        "{stderr}"
    );
    refused(&[
        "safe-region",
        &file,
        "--x",
        "friction.static_force",
        "--y",
        "friction.static_ratio",
    ]);
    // From the file, the axis is named as the file writes it.
    let dir = common::tempdir().unwrap();
    let own = dir.path().join("p.toml");
    let text = std::fs::read_to_string(problem("seed-sample.toml")).unwrap();
    std::fs::write(
        &own,
        format!("{text}\n[safe_region]\nx = \"friction.mu\"\ny = \"friction.kinetic_force\"\n"),
    )
    .unwrap();
    let stderr = refused(&["safe-region", own.to_str().unwrap()]);
    assert!(
        stderr.contains(": safe_region.y = friction.kinetic_force: must be a parameter other than safe_region.x"),
        "{stderr}"
    );
}
