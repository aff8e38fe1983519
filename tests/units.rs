//! Rotary units: a rotary file and its linear twin give the same numbers, the
//! rotary one names them as a rotating system, and a key of the other units is
//! refused with its counterpart.

use crate::common::{problem, stickslip, tempdir};

/// A stiction design with a `[design]`, `[sweep]` and `[safe_region]`, in linear units.
const LINEAR: &str = r#"
[system]
mass = 2.0
stiffness = 2.0
damping_ratio = 0.05
drive_velocity = 0.1

[friction]
kinetic_force = 0.981
static_force = 1.4715

[sweep]
system.drive_velocity = [0.1, 0.2]
system.mass = [1.0, 2.0]

[[design.vary]]
param = "system.mass"
min = 0.5
max = 4.0

[[design.vary]]
param = "system.damping_ratio"
min = 0.01
max = 1.0

[safe_region]
range.system.drive_velocity = { from = 0.01, to = 1.0 }
"#;

/// [`LINEAR`] in rotary names.
fn rotary() -> String {
    let renamed = LINEAR
        .replace("[system]\n", "[system]\nunits = \"rotary\"\n")
        .replace("mass", "inertia")
        .replace("drive_velocity", "drive_speed")
        .replace("kinetic_force", "kinetic_torque")
        .replace("static_force", "static_torque");
    assert!(!renamed.contains("velocity") && !renamed.contains("force"));
    renamed
}

/// stdout, stderr and exit code of `stickslip ARGS` on `text` as a problem file.
fn run(text: &str, args: &[&str]) -> (String, String, i32) {
    let dir = tempdir().unwrap();
    let file = dir.path().join("problem.toml");
    std::fs::write(&file, text).unwrap();
    let mut command = stickslip();
    command
        .current_dir(dir.path())
        .arg(args[0])
        .arg("problem.toml")
        .args(&args[1..]);
    let output = command.output().unwrap();
    (
        String::from_utf8(output.stdout).unwrap(),
        String::from_utf8(output.stderr).unwrap(),
        output.status.code().unwrap(),
    )
}

fn json(text: &str, args: &[&str]) -> serde_json::Value {
    let (out, err, code) = run(text, args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}: {out}"))
}

/// `value` with its rotary names and `"units"` replaced by the linear ones.
fn in_linear_names(value: &serde_json::Value) -> serde_json::Value {
    let mut value = value.clone();
    if let Some(object) = value.as_object_mut() {
        assert_eq!(
            object.remove("units"),
            Some("rotary".into()),
            "the JSON names its units"
        );
    }
    let text = serde_json::to_string(&value)
        .unwrap()
        .replace("system.inertia", "system.mass")
        .replace("system.drive_speed", "system.drive_velocity")
        .replace("drive speed", "drive velocity")
        .replace("kinetic_torque", "kinetic_force")
        .replace("static_torque", "static_force");
    serde_json::from_str(&text).unwrap()
}

/// `value` without the quantities rotary units lack (`friction.mu`,
/// `system.gravity`), which a linear answer carries among its parameters.
fn without_linear_only(value: &serde_json::Value) -> serde_json::Value {
    match value {
        serde_json::Value::Object(object) => object
            .iter()
            .filter(|(k, _)| !matches!(k.as_str(), "friction.mu" | "system.gravity"))
            .map(|(k, v)| (k.clone(), without_linear_only(v)))
            .collect(),
        serde_json::Value::Array(items) => items.iter().map(without_linear_only).collect(),
        other => other.clone(),
    }
}

#[test]
fn a_rotary_file_and_its_linear_twin_give_the_same_numbers() {
    let rotary = rotary();
    for args in [
        &["simulate", "--format", "json"][..],
        &["min-damping", "--format", "json"],
        &["design", "--format", "json"],
        &["compare", "--format", "json"],
    ] {
        let (linear, turned) = (json(LINEAR, args), json(&rotary, args));
        let turned = match args[0] {
            "simulate" => turned,
            _ => in_linear_names(&turned),
        };
        assert_eq!(without_linear_only(&linear), turned, "{args:?}");
    }
    let design = json(&rotary, &["design", "--format", "json"]).to_string();
    assert!(
        !design.contains("friction.mu") && !design.contains("system.gravity"),
        "{design}"
    );
    let (linear, _, _) = run(
        LINEAR,
        &["safe-region", "--x", "system.drive_velocity", "--format", "json"],
    );
    let (turned, err, code) = run(
        &rotary,
        &["safe-region", "--x", "system.drive_speed", "--format", "json"],
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(linear, turned.replace("system.drive_speed", "system.drive_velocity"));
    let (linear, _, _) = run(LINEAR, &["sweep", "--format", "csv"]);
    let (turned, err, code) = run(&rotary, &["sweep", "--format", "csv"]);
    assert_eq!(code, 0, "{err}");
    let numbers = |csv: &str| csv.lines().skip(1).map(str::to_string).collect::<Vec<_>>();
    assert_eq!(numbers(&linear), numbers(&turned));
    let header = |csv: &str| csv.lines().next().unwrap().to_string();
    assert!(
        header(&turned).starts_with("system.drive_speed,system.inertia,freezing_time,"),
        "{turned}"
    );
    assert_eq!(
        header(&linear),
        header(&turned)
            .replace("drive_speed", "drive_velocity")
            .replace("inertia", "mass")
    );
}

#[test]
fn rpm_is_two_pi_over_sixty_radians_per_second() {
    let speed = rotary().replace("drive_speed = 0.1", "drive_speed = 6.283185307179586");
    let rpm = rotary().replace("drive_speed = 0.1", "drive_speed_rpm = 60");
    let args = ["simulate", "--format", "json"];
    assert_eq!(json(&speed, &args), json(&rpm, &args));
    let by_set = json(
        &rotary(),
        &["simulate", "--format", "json", "--set", "system.drive_speed_rpm=60"],
    );
    assert_eq!(
        json(&speed, &args),
        by_set,
        "--set of the rpm form replaces drive_speed"
    );
}

#[test]
fn the_drill_string_is_the_linear_file_it_was() {
    let text = std::fs::read_to_string(problem("drill-string.toml")).unwrap();
    let linear = text
        .replace("units = \"rotary\"\n", "")
        .replace("inertia = 2149.39", "mass = 2149.39")
        .replace("drive_speed_rpm = 40", "drive_velocity = 4.18879")
        .replace("kinetic_torque", "kinetic_force")
        .replace("static_torque", "static_force")
        .replace("stribeck_speed", "stribeck_velocity");
    let exact = text.replace("drive_speed_rpm = 40", "drive_speed = 4.18879");
    let args = ["simulate", "--format", "json"];
    assert_eq!(json(&linear, &args), json(&exact, &args));
    let (table, err, code) = run(&text, &["simulate"]);
    assert_eq!(code, 0, "{err}");
    for said in [
        "J = 2149.39 kg·m²",
        "k = 288.98 N·m/rad",
        "c = 55.75 N·m·s/rad",
        "Ω = 4.18879 rad/s",
        "T_s = 12115.6 N·m",
        "J_m = 4754.83 kg·m²",
        "k_p = 38000 N·m·s/rad",
        "k_i = 100000 N·m/rad",
        "rad/s",
    ] {
        assert!(table.contains(said), "{said} in\n{table}");
    }
    assert!(!table.contains(" m/s") && !table.contains(" kg,"), "{table}");
}

#[test]
fn the_outputs_speak_rotary_names() {
    let rotary = rotary();
    let (_, err, code) = run(&rotary, &["simulate", "--series", "s.csv", "--plot", "p.svg"]);
    assert_eq!(code, 0, "{err}");
    let dir = tempdir().unwrap();
    let file = dir.path().join("problem.toml");
    std::fs::write(&file, &rotary).unwrap();
    let status = stickslip()
        .current_dir(dir.path())
        .args(["simulate", "problem.toml", "--series", "s.csv", "--plot", "p.svg"])
        .output()
        .unwrap();
    assert!(status.status.success());
    let series = std::fs::read_to_string(dir.path().join("s.csv")).unwrap();
    assert!(
        series.starts_with("t,angle,speed,friction_torque,mode\n"),
        "{}",
        &series[..60]
    );
    let svg = std::fs::read_to_string(dir.path().join("p.svg")).unwrap();
    for label in ["angle [rad]", "speed [rad/s]", "friction torque [N·m]"] {
        assert!(svg.contains(label), "{label}");
    }
    let (table, _, _) = run(&rotary, &["min-damping"]);
    assert!(table.contains("N·m·s/rad") && !table.contains("N·s/m"), "{table}");
    let (table, _, _) = run(&rotary, &["design"]);
    assert!(
        table.contains("system.inertia") && !table.contains("system.mass"),
        "{table}"
    );
}

#[test]
fn a_key_of_the_other_units_is_refused_with_its_counterpart() {
    let rotary = rotary();
    let cases: [(String, &[&str], &[&str]); 8] = [
        (
            rotary.replace("inertia = 2.0", "mass = 2.0"),
            &[],
            &["system.mass", "system.inertia"],
        ),
        (
            rotary.replace("kinetic_torque = 0.981", "kinetic_force = 0.981"),
            &[],
            &["friction.kinetic_force", "friction.kinetic_torque"],
        ),
        (
            rotary.replace("kinetic_torque = 0.981", "mu = 0.1"),
            &[],
            &["friction.mu", "friction.kinetic_torque"],
        ),
        (
            LINEAR.replace("mass = 2.0", "inertia = 2.0"),
            &[],
            &["system.inertia", "system.mass"],
        ),
        (
            LINEAR.to_string(),
            &["--set", "system.drive_speed=0.2"],
            &["system.drive_speed", "system.drive_velocity"],
        ),
        (
            rotary.replace("drive_speed = 0.1", "drive_speed = 0.1\ndrive_speed_rpm = 1"),
            &[],
            &["system.drive_speed", "drive_speed_rpm", "exactly one"],
        ),
        (
            rotary.replace("units = \"rotary\"", "units = \"metric\""),
            &[],
            &["system.units = metric", "\"linear\"", "\"rotary\""],
        ),
        (
            rotary.replace("param = \"system.inertia\"", "param = \"system.mass\""),
            &[],
            &["design.vary[0].param", "system.inertia"],
        ),
    ];
    for (text, set, named) in cases {
        let args: Vec<&str> = ["check"].into_iter().chain(set.iter().copied()).collect();
        let (_, err, code) = run(&text, &args);
        assert_eq!(code, 2, "{named:?}: {err}");
        for name in named {
            assert!(err.contains(name), "{name} in {err}");
        }
    }
    // A value out of range is named as written, with its rotary unit.
    let (_, err, code) = run(&rotary, &["simulate", "--set", "system.inertia=-1"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--set system.inertia=-1: system.inertia = -1") && err.contains("(kg·m²)"),
        "{err}"
    );
    let (_, err, code) = run(&rotary, &["simulate", "--set", "system.drive_speed_rpm=-5"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("system.drive_speed_rpm = -5") && err.contains("(rpm)"),
        "{err}"
    );
}

#[test]
fn compare_names_rotary_units_and_shows_a_drive_trains_metrics() {
    let (table, err, code) = run(&rotary(), &["compare"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        table.contains("peak_velocity [rad/s]") && !table.contains("m/s"),
        "{table}"
    );
    // A motor drive's metrics, as simulate gives them, in the table, CSV and JSON.
    let text = std::fs::read_to_string(problem("drill-string.toml")).unwrap();
    let simulated = json(&text, &["simulate", "--format", "json"]);
    let compared = json(&text, &["compare", "--format", "json"]);
    assert_eq!(compared["units"], "rotary");
    let metrics = &compared["models"][0]["metrics"];
    for name in [
        "severity",
        "motor_speed_amplitude",
        "peak_motor_torque",
        "sliding_mode_damping",
    ] {
        assert_eq!(metrics[name], simulated[name], "{name}");
        assert_eq!(compared["models"][0]["relative_difference"][name], 0.0, "{name}");
    }
    let (table, _, _) = run(&text, &["compare"]);
    let line = table
        .lines()
        .find(|l| l.starts_with("peak_motor_torque [N·m]"))
        .unwrap();
    assert!(line.ends_with("14003"), "{table}");
    // Every value ends in one column.
    let ends: std::collections::BTreeSet<usize> = table.lines().map(|l| l.chars().count()).collect();
    assert_eq!(ends.len(), 1, "{table}");
    let (csv, _, _) = run(&text, &["compare", "--format", "csv"]);
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .ends_with(",severity,motor_speed_amplitude,peak_motor_torque,sliding_mode_damping"),
        "{csv}"
    );
}

#[test]
fn a_bad_value_of_a_rotary_file_is_shown_at_its_line_and_column() {
    let text = rotary().replace("inertia = 2.0", "inertia = \"heavy\"");
    let (_, err, code) = run(&text, &["simulate"]);
    assert_eq!(code, 2, "{err}");
    let line = text.lines().position(|l| l.starts_with("inertia")).unwrap() + 1;
    assert!(
        err.contains(&format!("TOML parse error at line {line}, column 11"))
            && err.contains(&format!("{line} | inertia = \"heavy\""))
            && err.contains("^^^^^^^")
            && err.contains("invalid type: string \"heavy\", expected f64")
            && !err.contains("mass"),
        "{err}"
    );
    // An unknown key at the key, with the keys it could be in rotary names.
    let text = rotary().replace("kinetic_torque = 0.981", "kinetic_torq = 0.981");
    let (_, err, code) = run(&text, &["simulate"]);
    assert_eq!(code, 2);
    let line = text.lines().position(|l| l.starts_with("kinetic_torq")).unwrap() + 1;
    assert!(
        err.contains(&format!("line {line}, column 1"))
            && err.contains("^^^^^^^^^^^^\n")
            && err.contains("unknown field `kinetic_torq`, expected one of `model`, `kinetic_torque`,")
            && err.contains("`stribeck_speed`")
            && !err.contains("`mu`")
            && !err.contains("_force"),
        "{err}"
    );
    let text = rotary().replace("drive_speed = 0.1", "drive_speed_rpm = \"fast\"");
    let (_, err, code) = run(&text, &["simulate"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("system.drive_speed_rpm = fast") && err.contains("(rpm)"),
        "{err}"
    );
}

#[test]
fn a_quoted_parameter_path_of_a_rotary_sweep_is_renamed() {
    let quoted = rotary().replace("system.inertia = [1.0, 2.0]", "\"system.inertia\" = [1.0, 2.0]");
    assert_ne!(quoted, rotary());
    let (dotted, _, _) = run(&rotary(), &["sweep", "--format", "json"]);
    let (turned, err, code) = run(&quoted, &["sweep", "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(dotted, turned);
    let linear_name = rotary().replace("system.inertia = [1.0, 2.0]", "\"system.mass\" = [1.0, 2.0]");
    let (_, err, code) = run(&linear_name, &["sweep"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("sweep.\"system.mass\"") && err.contains("system.inertia"),
        "{err}"
    );
    // The list of paths a rotary file may sweep names none it lacks.
    let unknown = rotary().replace("system.inertia = [1.0, 2.0]", "system.heft = [1.0, 2.0]");
    let (_, err, code) = run(&unknown, &["sweep"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("system.inertia") && !err.contains("friction.mu") && !err.contains("system.gravity"),
        "{err}"
    );
}

#[test]
fn the_report_of_a_rotary_file_speaks_rotary_names_and_its_twins_numbers() {
    let report = |text: &str| {
        let dir = tempdir().unwrap();
        std::fs::write(dir.path().join("p.toml"), text).unwrap();
        let out = stickslip()
            .current_dir(dir.path())
            .args(["report", "p.toml", "--out", "r", "-q"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        dir
    };
    let (linear, turned) = (report(LINEAR), report(&rotary()));
    let markdown = std::fs::read_to_string(turned.path().join("r/report.md")).unwrap();
    for said in [
        "inertia J | 2 | kg·m²",
        "drive speed Ω | 0.1 | rad/s",
        "kinetic friction torque T_c | 0.981 | N·m",
        "system.drive_speed",
        "friction.kinetic_torque",
    ] {
        assert!(markdown.contains(said), "{said} in\n{markdown}");
    }
    for unsaid in ["friction.mu", "system.mass", "m/s", "| kg |", "| N |", "the block"] {
        assert!(!markdown.contains(unsaid), "{unsaid} in\n{markdown}");
    }
    let trend = std::fs::read_to_string(turned.path().join("r/trend-kinetic_torque.svg")).unwrap();
    assert!(trend.contains("kinetic_torque [N·m]"), "the trend's axis");
    // The friction torque's trend is the twin's μ trend: the same friction levels
    // (F_c = μ m g over μ/3 … 3μ), so the same R² and sticking times.
    let row = |dir: &crate::common::TempDir, name: &str| {
        let text = std::fs::read_to_string(dir.path().join("r/report.md")).unwrap();
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap()
            .to_string();
        line.split(" | ").map(str::to_string).collect::<Vec<_>>()
    };
    let (mu, torque) = (row(&linear, "friction.mu"), row(&turned, "friction.kinetic_torque"));
    assert_eq!(mu[3], torque[3], "R²: {mu:?} {torque:?}");
    let slope = |cells: &[String]| cells[2].trim_end_matches(" s per unit").parse::<f64>().unwrap();
    // dt/dμ = m g · dt/dF_c (the twin's g is the default 9.81).
    let weight = 2.0 * 9.81;
    assert!(
        (slope(&mu) / slope(&torque) / weight - 1.0).abs() < 2e-3,
        "{mu:?} {torque:?}"
    );
}

#[test]
fn identify_of_a_rotary_record_names_rotary_keys_and_writes_a_rotary_file() {
    let dir = tempdir().unwrap();
    let out = stickslip()
        .args([
            "identify",
            problem("identify-drill-string.toml").to_str().unwrap(),
            "--out",
        ])
        .arg(dir.path().join("fit"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8(out.stdout).unwrap();
    for said in ["friction.static_torque", "spring_torque", "drive_angle", "N·m", "rad/s"] {
        assert!(table.contains(said), "{said} in\n{table}");
    }
    assert!(!table.contains("static_force") && !table.contains("m/s"), "{table}");
    let csv = std::fs::read_to_string(dir.path().join("fit/fit.csv")).unwrap();
    assert!(csv.starts_with("t,spring_torque_measured,"), "{}", &csv[..80]);
    // identified.toml is a rotary file with the fitted values: it simulates as
    // the shipped file with those values set.
    let identified = dir.path().join("fit/identified.toml");
    let written = std::fs::read_to_string(&identified).unwrap();
    assert!(
        written.contains("units = \"rotary\"") && written.contains("static_torque = "),
        "{written}"
    );
    let fitted: serde_json::Value = serde_json::from_slice(
        &stickslip()
            .args([
                "identify",
                problem("identify-drill-string.toml").to_str().unwrap(),
                "--format",
                "json",
            ])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert_eq!(fitted["units"], "rotary");
    assert_eq!(fitted["rms_residual_units"]["spring_torque"], "N·m");
    let set = |path: &str| format!("{path}={}", fitted["parameters"][path].as_f64().unwrap());
    let simulate = |file: &std::path::Path, extra: &[String]| {
        let out = stickslip()
            .arg("simulate")
            .arg(file)
            .args(["--format", "json"])
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let by_set = simulate(
        &problem("identify-drill-string.toml"),
        &[
            "--set".into(),
            set("friction.static_torque"),
            "--set".into(),
            set("friction.kinetic_torque"),
            "--set".into(),
            set("drive.ki"),
        ],
    );
    assert_eq!(simulate(&identified, &[]), by_set);
}
