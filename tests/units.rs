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

#[test]
fn a_rotary_file_and_its_linear_twin_give_the_same_numbers() {
    let rotary = rotary();
    for args in [
        &["simulate", "--format", "json"][..],
        &["min-damping", "--format", "json"],
        &["design", "--format", "json"],
    ] {
        let (linear, turned) = (json(LINEAR, args), json(&rotary, args));
        let turned = match args[0] {
            "simulate" => turned,
            _ => in_linear_names(&turned),
        };
        assert_eq!(linear, turned, "{args:?}");
    }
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
