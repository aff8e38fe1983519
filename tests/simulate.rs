//! `simulate` end to end: the seed sample's metrics in every format, nulls
//! where a metric is undefined, series and plot files, and a table whose
//! metric names sit in one column.

use crate::common;

use common::run::{path_str, run, stdout_of};
use common::{problem, stickslip};

#[test]
fn simulate_prints_the_seed_metrics_in_every_format() {
    let seed = problem("seed-sample.toml");
    let seed = seed.to_str().unwrap();
    common::assert_golden("simulate_table", &stdout_of(&["simulate", seed]));
    common::assert_golden("simulate_csv", &stdout_of(&["simulate", seed, "--format", "csv"]));
    let json: serde_json::Value = serde_json::from_str(&stdout_of(&["simulate", seed, "--format", "json"])).unwrap();
    let keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    let mut expected = stickslip::engine::metrics::METRIC_NAMES.to_vec();
    expected.extend(stickslip::engine::metrics::OSCILLATION_METRICS.map(|(name, _)| name));
    expected.sort();
    let mut sorted = keys.clone();
    sorted.sort();
    assert_eq!(sorted, expected);
    assert!((json["period"].as_f64().unwrap() - 6.387456).abs() < 1e-6);
    assert_eq!(json["stick_slip"], true);
}

#[test]
fn json_has_nulls_where_a_metric_is_undefined() {
    let seed = problem("seed-sample.toml");
    let out = stdout_of(&[
        "simulate",
        seed.to_str().unwrap(),
        "--format",
        "json",
        "--set",
        "system.damping_ratio=0.9",
    ]);
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["slip_time", "period", "frequency"] {
        assert!(json[key].is_null(), "{key} should be null: {out}");
    }
    assert_eq!(json["sticking_time"], 0.0);
    assert_eq!(json["stick_slip"], false);
}

#[test]
fn series_and_plot_are_written() {
    let dir = common::tempdir().unwrap();
    let series = dir.path().join("series.csv");
    let plot = dir.path().join("response.svg");
    let seed = problem("seed-sample.toml");
    stickslip()
        .args(["simulate", seed.to_str().unwrap(), "--series"])
        .arg(&series)
        .arg("--plot")
        .arg(&plot)
        .assert()
        .success();
    let csv = std::fs::read_to_string(&series).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,x,v,friction_force,mode"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 2000);
    // The first break-away (freezing time) is an exact row of the grid.
    assert!(
        rows.iter().any(|r| r[0] == "7.15809588771" && r[4] == "slip"),
        "break-away row missing"
    );
    assert!(rows.iter().all(|r| r.len() == 5));
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for label in ["displacement [m]", "velocity [m/s]", "friction force [N]", "time t [s]"] {
        assert!(svg.contains(label), "{label} missing from the plot");
    }
    // Nothing else is left in the directory: no temporary files.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn metric_names_sit_in_one_column_as_wide_as_the_longest() {
    for name in ["seed-sample.toml", "stribeck-unstable.toml"] {
        let (_, table, _) = run(&["simulate", path_str(&problem(name))]);
        let lines: Vec<&str> = table.split("\n\n").nth(1).unwrap().lines().collect();
        let longest = lines
            .iter()
            .map(|l| l.split_whitespace().next().unwrap().len())
            .max()
            .unwrap();
        assert!(longest >= "velocity_amplitude".len());
        for line in &lines {
            // Two spaces, the name padded to the longest, one space, the value.
            let value_at = 2 + longest + 1;
            let name = line.split_whitespace().next().unwrap();
            assert!(
                line[value_at - 1..].starts_with(' ') && !line[value_at..].starts_with(' '),
                "{name}: {line:?}"
            );
        }
    }
}
