//! Measurement files separated by commas, tabs or semicolons: given by
//! `measurement.delimiter` or detected from the header line, each gives the
//! identification the comma file gives.

use crate::common::{problem, stickslip, tempdir};

/// `identify --format json` of the shipped `problem_file` with its measurement
/// file `data` rewritten by `rewrite` and `extra` appended to `[measurement]`:
/// exit code, stdout and stderr.
fn identify_rewritten(
    problem_file: &str,
    data: &str,
    rewrite: impl Fn(&str) -> String,
    extra: &str,
) -> (i32, String, String) {
    let dir = tempdir().unwrap();
    std::fs::create_dir(dir.path().join("data")).unwrap();
    let text = std::fs::read_to_string(problem(&format!("data/{data}"))).unwrap();
    std::fs::write(dir.path().join("data").join(data), rewrite(&text)).unwrap();
    let toml = std::fs::read_to_string(problem(problem_file))
        .unwrap()
        .replace("[measurement]\n", &format!("[measurement]\n{extra}"));
    std::fs::write(dir.path().join("p.toml"), toml).unwrap();
    let out = stickslip()
        .current_dir(dir.path())
        .args(["identify", "p.toml", "--format", "json"])
        .output()
        .unwrap();
    (
        out.status.code().unwrap(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn a_tab_or_semicolon_file_identifies_as_its_comma_twin() {
    for (problem_file, data) in [
        ("identify-rig.toml", "rig-run.csv"),
        ("identify-curve.toml", "stribeck-curve.csv"),
    ] {
        let (code, comma, err) = identify_rewritten(problem_file, data, str::to_string, "");
        assert_eq!(code, 0, "{err}");
        assert!(!comma.contains("\"delimiter\""), "a comma file says nothing of it");
        for (separator, name) in [("\t", "tab"), (";", "semicolon")] {
            // Commas only between cells: a comment line keeps its commas (it is skipped).
            let rewrite = |text: &str| {
                text.lines()
                    .map(|l| {
                        if l.starts_with('#') {
                            l.to_string()
                        } else {
                            l.replace(',', separator)
                        }
                    })
                    .collect::<Vec<_>>()
                    .join("\n")
                    + "\n"
            };
            // The same answer, which says how the file was separated.
            let said = |json: &str| {
                let mut value: serde_json::Value = serde_json::from_str(json).unwrap();
                let delimiter = value.as_object_mut().unwrap().remove("delimiter");
                (value, delimiter)
            };
            let (code, detected, err) = identify_rewritten(problem_file, data, rewrite, "");
            assert_eq!(code, 0, "{data} {name} detected: {err}");
            assert_eq!(
                said(&detected),
                (said(&comma).0, Some(name.into())),
                "{data} {name} detected"
            );
            let (code, given, err) =
                identify_rewritten(problem_file, data, rewrite, &format!("delimiter = \"{name}\"\n"));
            assert_eq!(code, 0, "{data} {name} given: {err}");
            assert_eq!(said(&given), (said(&comma).0, Some(name.into())), "{data} {name} given");
            // Read with the wrong delimiter, the header is one column: its names are not found.
            let (code, _, err) = identify_rewritten(problem_file, data, rewrite, "delimiter = \"comma\"\n");
            assert_eq!(code, 2, "{data} {name} read as comma");
            assert!(err.contains("a column of") && err.contains(separator), "{err}");
        }
    }
}

#[test]
fn a_bad_delimiter_is_refused_with_the_allowed_names() {
    let (code, _, err) = identify_rewritten(
        "identify-rig.toml",
        "rig-run.csv",
        str::to_string,
        "delimiter = \"pipe\"\n",
    );
    assert_eq!(code, 2);
    assert!(
        err.contains("pipe") && err.contains("comma") && err.contains("tab") && err.contains("semicolon"),
        "{err}"
    );
    let summary = "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.05\ndrive_velocity = 0.1\n\n\
                   [friction]\nkinetic_force = 0.981\nstatic_force = 1.4715\n\n\
                   [measurement]\nperiod = 6.4\nsticking_time = 3.5\ndelimiter = \"tab\"\n";
    let dir = tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), summary).unwrap();
    let out = stickslip()
        .current_dir(dir.path())
        .args(["identify", "s.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("measurement.delimiter") && err.contains("no file"),
        "{err}"
    );
}

#[test]
fn the_table_says_a_tab_separated_file_was_read_as_such() {
    let dir = tempdir().unwrap();
    std::fs::create_dir(dir.path().join("data")).unwrap();
    let text = std::fs::read_to_string(problem("data/rig-run.csv")).unwrap();
    std::fs::write(dir.path().join("data/rig-run.csv"), text.replace(',', "\t")).unwrap();
    std::fs::copy(problem("identify-rig.toml"), dir.path().join("p.toml")).unwrap();
    let out = stickslip()
        .current_dir(dir.path())
        .args(["identify", "p.toml"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8(out.stdout)
        .unwrap()
        .contains("the file's cells separated by tabs"));
}
