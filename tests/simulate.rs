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

/// The seed sample driven by a stiff motor under PI speed control.
const SEED_MOTOR: &str = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.141\ndrive_velocity = 0.1\n\
                          damper = \"drive\"\n[friction]\nmodel = \"stiction\"\nmu = 0.1\nstatic_ratio = 1.5\n\
                          [drive]\nmodel = \"motor\"\ninertia = 0.5\nkp = 60\nki = 900\n";

/// The metric names of a table's lines, in order.
fn table_names(table: &str) -> Vec<&str> {
    let lines = table.split("\n\n").nth(1).unwrap().lines();
    lines.map(|l| l.split_whitespace().next().unwrap()).collect()
}

#[test]
fn a_motor_drive_adds_its_metrics_after_the_oscillation_metrics_in_every_format() {
    use stickslip::engine::metrics::{DRIVE_METRICS, METRIC_NAMES, OSCILLATION_METRICS};
    let text = |args: &[&str]| {
        let out = common::run::run_on(SEED_MOTOR, args);
        assert!(out.status.success(), "{}", common::run::stderr_of(&out));
        String::from_utf8(out.stdout).unwrap()
    };
    let names: Vec<&str> = METRIC_NAMES
        .into_iter()
        .chain(OSCILLATION_METRICS.map(|(n, _)| n))
        .chain(DRIVE_METRICS.map(|(n, _)| n))
        .collect();
    let table = text(&["simulate"]);
    assert!(
        table.contains(
            "damper drive\ndrive: motor under PI speed control, J = 0.5 kg, k_p = 60 N·s/m, k_i = 900 N/m, \
             no torque limit\n\n"
        ),
        "{table}"
    );
    assert_eq!(table_names(&table), names, "{table}");
    for (name, unit) in DRIVE_METRICS {
        let line = table
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap();
        assert_eq!(line.split_whitespace().nth(2).unwrap_or(""), unit, "{line}");
    }
    let csv = text(&["simulate", "--format", "csv"]);
    let (header, row) = csv.trim_end().split_once('\n').unwrap();
    assert_eq!(header.split(',').collect::<Vec<_>>(), names);
    assert_eq!(row.split(',').count(), names.len());
    let json: serde_json::Value = serde_json::from_str(&text(&["simulate", "--format", "json"])).unwrap();
    let mut keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    let mut sorted = names.clone();
    keys.sort();
    sorted.sort();
    assert_eq!(keys, sorted);
    // The table, the CSV and the JSON say the same numbers.
    let cells: Vec<&str> = row.split(',').collect();
    for (k, name) in DRIVE_METRICS.iter().map(|(n, _)| n).enumerate() {
        let cell: f64 = cells[names.len() - DRIVE_METRICS.len() + k].parse().unwrap();
        let value = json[name].as_f64().unwrap();
        assert!((cell - value).abs() <= 1e-11 * value.abs(), "{name}: {cell} vs {value}");
    }
    // The ideal drive's table says nothing of a drive.
    let (_, seed, _) = run(&["simulate", path_str(&problem("seed-sample.toml"))]);
    assert!(!seed.contains("drive:") && !seed.contains("motor"), "{seed}");
}

#[test]
fn the_drive_line_gives_a_torque_limit() {
    let with_limit = SEED_MOTOR.replace("ki = 900\n", "ki = 900\ntorque_limit = 7.5\n");
    let out = common::run::run_on(&with_limit, &["simulate"]);
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(table.contains("k_i = 900 N/m, torque limit 7.5 N\n\n"), "{table}");
}

#[test]
fn verbose_names_the_motor_where_it_describes_the_run() {
    let out = common::run::run_on(SEED_MOTOR, &["simulate", "--verbose"]);
    let stderr = common::run::stderr_of(&out);
    assert!(out.status.success(), "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.starts_with("stiction friction, numerical engine"))
        .unwrap();
    assert_eq!(
        lines[at + 1],
        "drive: motor under PI speed control, J = 0.5 kg, k_p = 60 N·s/m, k_i = 900 N/m, no torque limit"
    );
    let (_, _, seed) = run(&["simulate", path_str(&problem("seed-sample.toml")), "--verbose"]);
    assert!(!seed.contains("drive:"), "{seed}");
}

#[test]
fn a_motor_drive_series_and_plot_show_the_motor() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("motor.toml");
    std::fs::write(&file, SEED_MOTOR).unwrap();
    let series = dir.path().join("series.csv");
    let plot = dir.path().join("response.svg");
    stickslip()
        .args(["simulate", path_str(&file), "--series"])
        .arg(&series)
        .arg("--plot")
        .arg(&plot)
        .assert()
        .success();
    let csv = std::fs::read_to_string(&series).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,x,v,friction_force,mode,motor_speed,motor_torque"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), 7, "{l}");
            cells
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != 4)
                .map(|(_, c)| c.parse().unwrap())
                .collect()
        })
        .collect();
    assert!(rows.len() > 1000);
    // At rest at t = 0 the controller meets the set-point step with k_p u = 6 N.
    assert_eq!((rows[0][4], rows[0][5]), (0.0, 6.0));
    // The stiff speed loop holds the motor near its set-point once the load slips steadily.
    let mut late = rows.iter().filter(|r| r[0] > 40.0);
    assert!(late.all(|r| (r[4] - 0.1).abs() < 0.02), "the motor speed strays from u");
    let svg = std::fs::read_to_string(&plot).unwrap();
    for label in ["velocity [m/s]", "motor speed", "set-point u", "motor torque [N]"] {
        assert!(svg.contains(label), "{label} missing from the plot");
    }
    assert!(!svg.contains("driver u"), "a motor drive's far end does not move at u");
    // The ideal drive's figure is as it was: three panels, no motor.
    let seed_plot = dir.path().join("seed.svg");
    stickslip()
        .args(["simulate", path_str(&problem("seed-sample.toml")), "--plot"])
        .arg(&seed_plot)
        .assert()
        .success();
    let seed_svg = std::fs::read_to_string(&seed_plot).unwrap();
    assert!(seed_svg.contains("driver u") && !seed_svg.contains("motor"));
}
