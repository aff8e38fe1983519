//! Sweeps of a drive train: a motor drive's metrics as columns after the
//! nine, equal to `simulate`'s at the same point in CSV, JSON and Parquet
//! (read back with the `parquet` crate); shards of a drive sweep merge into
//! the unsharded file and are refused beside an ideal drive's; a rotary file's
//! columns, figure labels and merged files are named as the file names them;
//! a figure of a drive metric holds the rows' values, and is refused for the
//! ideal drive.

use std::path::{Path, PathBuf};

use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field as Cell;
use stickslip::engine::metrics::{DRIVE_METRICS, METRIC_NAMES};
use stickslip::query::figures::FigureData;
use stickslip::query::sweep::Sweep;
use stickslip::report::format_significant;
use stickslip::ProblemSpec;

use crate::common::{problem, stickslip, tempdir};

/// The drill string (rotary, a motor under PI control, Stribeck bit) with
/// `sweep` in place of its `[design]` and `[safe_region]`.
fn drill_string(sweep: &str) -> String {
    let text = std::fs::read_to_string(problem("drill-string.toml")).unwrap();
    let design = text.find("[design]").expect("the drill string's [design]");
    format!("{}[sweep]\n{sweep}", &text[..design])
}

/// The loop gains, 2 × 2.
const GAINS: &str = "drive.kp = [1000.0, 38000.0]\ndrive.ki = [100.0, 100000.0]\n";

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// stdout of `stickslip ARGS`, which must succeed.
fn stdout_of(args: &[&std::ffi::OsStr]) -> String {
    let run = stickslip().args(args).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    String::from_utf8(run.stdout).unwrap()
}

/// The rows of `sweep FILE --format json`, which must succeed.
fn json_rows(file: &Path) -> Vec<serde_json::Map<String, serde_json::Value>> {
    let args = ["sweep".as_ref(), file.as_os_str(), "--format".as_ref(), "json".as_ref()];
    serde_json::from_str(&stdout_of(&args)).unwrap()
}

/// Runs `sweep FILE ARGS… --out OUT`, which must succeed.
fn sweep_into(file: &Path, out: &Path, args: &[&str]) {
    stickslip()
        .arg("-q")
        .arg("sweep")
        .arg(file)
        .args(args)
        .arg("--out")
        .arg(out)
        .assert()
        .success();
}

/// Exit code and stderr of `merge DIRS… --out ROOT/merged`.
fn merge(root: &Path, dirs: &[PathBuf]) -> (i32, String) {
    let run = stickslip()
        .arg("merge")
        .args(dirs)
        .arg("--out")
        .arg(root.join("merged"))
        .output()
        .unwrap();
    (
        run.status.code().unwrap(),
        String::from_utf8_lossy(&run.stderr).into_owned(),
    )
}

/// Every metric column of a drive sweep, in order.
fn drive_columns() -> Vec<&'static str> {
    METRIC_NAMES
        .iter()
        .copied()
        .chain(DRIVE_METRICS.iter().map(|(n, _)| *n))
        .collect()
}

/// `simulate --format json` of `file` with `--set PATH=VALUE` for each pair.
fn simulated(file: &Path, point: &[(&str, f64)]) -> serde_json::Map<String, serde_json::Value> {
    let mut args: Vec<std::ffi::OsString> = vec!["simulate".into(), file.into(), "--format".into(), "json".into()];
    for (path, value) in point {
        args.push("--set".into());
        args.push(format!("{path}={value}").into());
    }
    let args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
    match serde_json::from_str(&stdout_of(&args)).unwrap() {
        serde_json::Value::Object(metrics) => metrics,
        other => panic!("simulate's JSON is an object, not {other}"),
    }
}

/// A metric of simulate's JSON as a CSV cell shows it (12 significant digits, empty for null).
fn as_csv_cell(value: &serde_json::Value) -> String {
    match value {
        serde_json::Value::Null => String::new(),
        serde_json::Value::Bool(b) => b.to_string(),
        serde_json::Value::Number(n) if n.is_u64() => n.to_string(),
        serde_json::Value::Number(n) => format_significant(n.as_f64().unwrap(), 12),
        other => panic!("a metric is no {other}"),
    }
}

#[test]
fn drive_sweep_rows_are_simulates_metrics_in_csv_json_and_parquet() {
    let dir = tempdir().unwrap();
    let file = write(dir.path(), "gains.toml", &drill_string(GAINS));
    let csv = stdout_of(&["sweep".as_ref(), file.as_os_str()]);
    let json = json_rows(&file);
    let parquet_dir = dir.path().join("parquet");
    sweep_into(&file, &parquet_dir, &["--format", "parquet"]);
    let reader = SerializedFileReader::new(std::fs::File::open(parquet_dir.join("sweep.parquet")).unwrap()).unwrap();

    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut expected = vec!["drive.kp", "drive.ki"];
    expected.extend(drive_columns());
    assert_eq!(header, expected);
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let names: Vec<&str> = schema.columns().iter().map(|c| c.name()).collect();
    assert_eq!(names, expected, "the Parquet columns are the CSV header's");
    // Nullable exactly as the CSV can leave a cell empty: the drive train's
    // amplitudes and peak torque, not its mode's damping.
    for column in schema.columns() {
        let optional = column.self_type().get_basic_info().repetition() == parquet::basic::Repetition::OPTIONAL;
        let may_be_null = matches!(
            column.name(),
            "sticking_time"
                | "slip_time"
                | "period"
                | "frequency"
                | "peak_velocity"
                | "severity"
                | "motor_speed_amplitude"
                | "peak_motor_torque"
        );
        assert_eq!(optional, may_be_null, "{}", column.name());
    }

    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let records: Vec<_> = reader.get_row_iter(None).unwrap().map(Result::unwrap).collect();
    assert_eq!((rows.len(), json.len(), records.len()), (4, 4, 4));
    for (i, ((row, object), record)) in rows.iter().zip(&json).zip(&records).enumerate() {
        let point = [
            ("drive.kp", row[0].parse::<f64>().unwrap()),
            ("drive.ki", row[1].parse::<f64>().unwrap()),
        ];
        let simulate = simulated(&file, &point);
        for (c, name) in drive_columns().into_iter().enumerate() {
            let at = format!("row {i}, {name}");
            let value = &simulate[name];
            assert_eq!(row[c + 2], as_csv_cell(value), "CSV {at}");
            assert_eq!(&object[name], value, "JSON {at}");
            let (column, cell) = record.get_column_iter().nth(c + 2).unwrap();
            assert_eq!(column, name);
            let stored = match cell {
                Cell::Null => serde_json::Value::Null,
                Cell::Double(x) => serde_json::json!(x),
                Cell::ULong(n) => serde_json::json!(n),
                Cell::Bool(b) => serde_json::json!(b),
                other => panic!("{at}: a cell {other:?}"),
            };
            assert_eq!(&stored, value, "Parquet {at}");
        }
        assert_eq!(object.len(), 2 + drive_columns().len(), "row {i}: {object:?}");
    }
    // The mode's damping of the gains, not a constant: the columns are each point's.
    let damping: Vec<&str> = rows.iter().map(|r| r[r.len() - 1]).collect();
    assert!(damping.windows(2).any(|w| w[0] != w[1]), "{damping:?}");
}

#[test]
fn shards_of_a_drive_sweep_merge_into_the_unsharded_sweep() {
    let dir = tempdir().unwrap();
    let file = write(dir.path(), "gains.toml", &drill_string(GAINS));
    for format in ["csv", "json", "parquet"] {
        let root = dir.path().join(format);
        let whole = root.join("whole");
        sweep_into(&file, &whole, &["--format", format]);
        let shards: Vec<PathBuf> = (1..=3)
            .map(|k| {
                let shard = root.join(format!("s{k}"));
                sweep_into(&file, &shard, &["--format", format, "--shard", &format!("{k}/3")]);
                shard
            })
            .collect();
        let (code, err) = merge(&root, &shards);
        assert_eq!(code, 0, "{format}: {err}");
        let name = format!("sweep.{format}");
        assert!(
            std::fs::read(root.join("merged").join(&name)).unwrap() == std::fs::read(whole.join(&name)).unwrap(),
            "{format}: the merged shards are the unsharded file"
        );
    }
}

#[test]
fn a_drive_shard_beside_an_ideal_ones_is_refused() {
    let dir = tempdir().unwrap();
    let axes = "system.inertia = [2000.0, 2149.39]\nsystem.damping = [40.0, 55.75]\n";
    let motor = drill_string(axes);
    let drive = motor.find("[drive]").unwrap();
    let sweep = motor.find("[sweep]").unwrap();
    let ideal = format!("{}{}", &motor[..drive], &motor[sweep..]);
    let motor = write(dir.path(), "motor.toml", &motor);
    let ideal = write(dir.path(), "ideal.toml", &ideal);
    for format in ["csv", "json", "parquet"] {
        let root = dir.path().join(format);
        let (first, second) = (root.join("motor-1"), root.join("ideal-2"));
        sweep_into(&motor, &first, &["--format", format, "--shard", "1/2"]);
        sweep_into(&ideal, &second, &["--format", format, "--shard", "2/2"]);
        let (code, err) = merge(&root, &[first.clone(), second.clone()]);
        assert_eq!(code, 2, "{format}: {err}");
        assert!(err.contains("shards of the same sweep"), "{format}: {err}");
        assert!(!root.join("merged").exists());
        if format == "json" {
            continue;
        }
        // A manifest edited to claim the motor's problem: the columns still tell them apart.
        let manifest = |dir: &Path| -> serde_json::Value {
            serde_json::from_str(&std::fs::read_to_string(dir.join("shard.json")).unwrap()).unwrap()
        };
        let mut edited = manifest(&second);
        edited["problem_hash"] = manifest(&first)["problem_hash"].clone();
        std::fs::write(
            second.join("shard.json"),
            serde_json::to_string_pretty(&edited).unwrap(),
        )
        .unwrap();
        let (code, err) = merge(&root, &[first, second]);
        assert_eq!(code, 2, "{format}: {err}");
        let said = match format {
            "csv" => "the header of sweep.csv differs from the first shard's",
            _ => "the columns of sweep.parquet differ from the first shard's",
        };
        assert!(err.contains(said), "{format}: {err}");
    }
}

/// The drill string over its load's inertia and bit torque, in rotary names
/// and in its linear twin's.
fn rotary_and_linear_twins() -> (String, String) {
    let rotary = drill_string("system.inertia = [2000.0, 2149.39]\nfriction.kinetic_torque = [7000.0, 7572.3]\n")
        .replace("drive_speed_rpm = 40", "drive_speed = 4.18879");
    let linear = rotary
        .replace("units = \"rotary\"\n", "")
        .replace("inertia = 2", "mass = 2")
        .replace("system.inertia", "system.mass")
        .replace("drive_speed", "drive_velocity")
        .replace("kinetic_torque", "kinetic_force")
        .replace("static_torque", "static_force")
        .replace("stribeck_speed", "stribeck_velocity");
    (rotary, linear)
}

#[test]
fn a_rotary_sweep_names_its_columns_as_its_file_does() {
    let dir = tempdir().unwrap();
    let (rotary, linear) = rotary_and_linear_twins();
    let (rotary, linear) = (
        write(dir.path(), "rotary.toml", &rotary),
        write(dir.path(), "linear.toml", &linear),
    );
    let renamed = |text: &str| {
        text.replace("system.inertia", "system.mass")
            .replace("friction.kinetic_torque", "friction.kinetic_force")
    };
    for format in ["csv", "json"] {
        let run = |file: &Path| stdout_of(&["sweep".as_ref(), file.as_os_str(), "--format".as_ref(), format.as_ref()]);
        let (turned, straight) = (run(&rotary), run(&linear));
        assert!(
            turned.contains("system.inertia") && turned.contains("friction.kinetic_torque"),
            "{turned}"
        );
        assert!(
            !turned.contains("system.mass") && !turned.contains("kinetic_force"),
            "{turned}"
        );
        assert_eq!(
            renamed(&turned),
            straight,
            "{format}: the same numbers under the linear names"
        );
        if format == "csv" {
            let header = turned.lines().next().unwrap();
            assert!(
                header.starts_with("system.inertia,friction.kinetic_torque,freezing_time,"),
                "{header}"
            );
        }
    }
    // Parquet, sharded and merged: the columns keep the file's names.
    let root = dir.path().join("parquet");
    let shards: Vec<PathBuf> = (1..=2)
        .map(|k| {
            let shard = root.join(format!("s{k}"));
            sweep_into(&rotary, &shard, &["--format", "parquet", "--shard", &format!("{k}/2")]);
            shard
        })
        .collect();
    let (code, err) = merge(&root, &shards);
    assert_eq!(code, 0, "{err}");
    let straight = dir.path().join("linear-parquet");
    sweep_into(&linear, &straight, &["--format", "parquet"]);
    let columns_and_rows = |file: PathBuf| {
        let reader = SerializedFileReader::new(std::fs::File::open(file).unwrap()).unwrap();
        let schema = reader.metadata().file_metadata().schema_descr_ptr();
        let names: Vec<String> = schema.columns().iter().map(|c| c.name().to_string()).collect();
        let rows: Vec<String> = reader
            .get_row_iter(None)
            .unwrap()
            .map(|r| {
                r.unwrap()
                    .get_column_iter()
                    .map(|(_, cell)| cell.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect();
        (names, rows)
    };
    let (names, rows) = columns_and_rows(root.join("merged/sweep.parquet"));
    let (linear_names, linear_rows) = columns_and_rows(straight.join("sweep.parquet"));
    assert_eq!(names[..2], ["system.inertia", "friction.kinetic_torque"]);
    assert_eq!(linear_names[..2], ["system.mass", "friction.kinetic_force"]);
    assert_eq!(names[2..], linear_names[2..]);
    assert_eq!(rows, linear_rows, "the same numbers");
}

#[test]
fn a_rotary_sweeps_figures_speak_its_names_and_units() {
    let dir = tempdir().unwrap();
    let (rotary, _) = rotary_and_linear_twins();
    let rotary = format!(
        "{rotary}\n[[figure]]\nx = \"system.inertia\"\ny = \"friction.kinetic_torque\"\nmetric = \"peak_velocity\"\n"
    );
    let file = write(dir.path(), "rotary.toml", &rotary);
    let out = dir.path().join("out");
    sweep_into(&file, &out, &["--plot"]);
    for kind in ["map", "surface"] {
        let svg =
            std::fs::read_to_string(out.join(format!("peak_velocity-inertia-kinetic_torque-{kind}.svg"))).unwrap();
        for said in [
            "system.inertia [kg·m²]",
            "friction.kinetic_torque [N·m]",
            "peak_velocity [rad/s]",
        ] {
            assert!(svg.contains(said), "{kind}: {said}");
        }
        for linear in ["system.mass", "kinetic_force", "[m/s]", "[kg]"] {
            assert!(!svg.contains(linear), "{kind}: {linear}");
        }
    }
}

#[test]
fn a_severity_figure_over_the_loop_gains_holds_the_rows_values() {
    let dir = tempdir().unwrap();
    let text = format!(
        "{}\n[[figure]]\nx = \"drive.kp\"\ny = \"drive.ki\"\nmetric = \"severity\"\n",
        drill_string(GAINS)
    );
    let file = write(dir.path(), "gains.toml", &text);
    let spec = ProblemSpec::parse(&text, "gains.toml", &[]).unwrap();
    let sweep = Sweep::from_spec(&spec).unwrap();
    let figure = FigureData::compute_on(&sweep, &spec.figure[0], 1, 2).unwrap();
    assert_eq!((figure.metric, figure.metric_unit), ("severity", ""));
    let json = json_rows(&file);
    // Rows run with the last axis (drive.ki) fastest; surface[i][j] is at x[i], y[j].
    for (i, &kp) in figure.x.values.iter().enumerate() {
        for (j, &ki) in figure.y.values.iter().enumerate() {
            let row = &json[i * figure.y.values.len() + j];
            assert_eq!(
                (row["drive.kp"].as_f64(), row["drive.ki"].as_f64()),
                (Some(kp), Some(ki))
            );
            let severity = row["severity"].as_f64().unwrap();
            assert_eq!(
                figure.surface[i][j].to_bits(),
                severity.to_bits(),
                "kp = {kp}, ki = {ki}"
            );
        }
    }
    // A soft loop cures the stick-slip the stiff one has: the figure shows a change.
    assert!(
        figure.surface[0][0] < 0.5 && figure.surface[1][1] > 1.0,
        "{:?}",
        figure.surface
    );
    let out = dir.path().join("out");
    sweep_into(&file, &out, &["--plot"]);
    for kind in ["map", "surface"] {
        let svg = std::fs::read_to_string(out.join(format!("severity-kp-ki-{kind}.svg"))).unwrap();
        assert!(
            svg.contains("drive.kp [N·m·s/rad]") && svg.contains("severity"),
            "{kind}"
        );
    }
}

#[test]
fn a_drive_metric_in_an_ideal_sweeps_figure_is_refused() {
    let dir = tempdir().unwrap();
    let text = std::fs::read_to_string(problem("seed-sweep.toml")).unwrap();
    let text = format!(
        "{text}\n[[figure]]\nx = \"system.damping_ratio\"\ny = \"friction.static_ratio\"\nmetric = \"severity\"\n"
    );
    let file = write(dir.path(), "ideal.toml", &text);
    for args in [&["sweep", "--plot", "--out"][..], &["check"][..]] {
        let mut command = stickslip();
        command.arg(args[0]).arg(&file).args(&args[1..]);
        if args[0] == "sweep" {
            command.arg(dir.path().join("out"));
        }
        let run = command.output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {err}");
        // The file's three figures come first.
        assert!(err.contains("figure[4].metric"), "{err}");
        assert!(err.contains(&format!("one of {}", METRIC_NAMES.join(", "))), "{err}");
        assert!(err.contains("motor drive's metric"), "{err}");
    }
    assert!(!dir.path().join("out").exists());
}

#[test]
fn without_a_sweep_check_leaves_a_drive_metric_to_the_sweep_and_names_the_nine() {
    let dir = tempdir().unwrap();
    let figure = |metric: &str| format!("\n[[figure]]\nx = \"drive.kp\"\ny = \"drive.ki\"\nmetric = \"{metric}\"\n");
    // An empty axis: the sweep cannot be read, so its figure's metric is judged alone.
    for (metric, refused) in [("severity", false), ("speed", true)] {
        let file = write(
            dir.path(),
            "bad.toml",
            &(drill_string("drive.kp = []\n") + &figure(metric)),
        );
        let run = stickslip().arg("check").arg(&file).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{err}");
        assert!(err.contains("sweep.drive.kp"), "{err}");
        assert_eq!(err.contains("figure[1].metric"), refused, "{metric}: {err}");
        if refused {
            assert!(err.contains(&format!("one of {}\n", METRIC_NAMES.join(", "))), "{err}");
        }
    }
}
