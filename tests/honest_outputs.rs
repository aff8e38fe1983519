//! Honest summaries, paths and flags: what the tool prints says what it did,
//! each claim checked by another route (the input file itself, `simulate
//! --set` at the point named, the sweep's size counted from its file).

use crate::common;

use std::path::Path;

use common::{problem, stickslip};

/// Run the binary; (exit code, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    run_with(args, &[])
}

fn run_with(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let out = stickslip().args(args).envs(env.iter().copied()).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn json(args: &[&str]) -> serde_json::Value {
    let (code, stdout, stderr) = run(args);
    assert_eq!(code, 0, "{stderr}");
    serde_json::from_str(&stdout).unwrap()
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The velocity margin `simulate` reports for `file` with `sets`.
fn simulated_margin(file: &str, sets: &[String]) -> f64 {
    let mut args = vec!["simulate", file, "--format", "json"];
    for s in sets {
        args.extend(["--set", s.as_str()]);
    }
    json(&args)["velocity_margin"].as_f64().unwrap()
}

/// The value of a dotted path in a TOML file.
fn toml_value(file: &Path, path: &str) -> f64 {
    let table: toml::Table = std::fs::read_to_string(file).unwrap().parse().unwrap();
    let (section, key) = path.split_once('.').unwrap();
    let v = &table[section][key];
    v.as_float().or(v.as_integer().map(|i| i as f64)).unwrap()
}

#[test]
fn design_leaves_unchanged_parameters_out_of_changes_and_prints_them_exactly() {
    let file = problem("design-slideway.toml");
    let answer = json(&["design", path_str(&file), "--format", "json"]);
    let unchanged: Vec<&str> = answer["unchanged"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(!unchanged.is_empty(), "the slideway keeps some parameters: {answer}");
    for change in answer["changes"].as_array().unwrap() {
        assert_ne!(change["old"], change["new"], "a change that changes nothing: {change}");
        assert!(!unchanged.contains(&change["param"].as_str().unwrap()));
    }
    // Unchanged values are the file's, exactly.
    for param in &unchanged {
        assert_eq!(
            answer["parameters"][param].as_f64().unwrap(),
            toml_value(&file, param),
            "{param}"
        );
    }
    let (_, table, _) = run(&["design", path_str(&file)]);
    let changes = table.split("changes:\n").nth(1).unwrap().split("\n\n").next().unwrap();
    assert!(
        !changes.contains("(+0.00%)") && !changes.contains("(-0.00%)"),
        "{changes}"
    );
    let listed = changes
        .split("(unchanged: ")
        .nth(1)
        .unwrap()
        .trim_end()
        .trim_end_matches(')');
    for item in listed.split(", ") {
        let (param, value) = item.split_once(" = ").unwrap();
        assert!(unchanged.contains(&param), "{item}");
        assert_eq!(value.parse::<f64>().unwrap(), toml_value(&file, param), "{item}");
        for line in changes.lines().filter(|l| l.contains('→')) {
            assert!(!line.contains(param), "{param} among the changes: {line}");
        }
    }
}

/// The lowest velocity margin `simulate` finds over a grid of the slideway's
/// envelope (5 values per interval, the listed ratios) with `change` applied.
fn slideway_envelope_margin(change: &str) -> f64 {
    let file = problem("design-slideway.toml");
    let spread = |lo: f64, hi: f64| (0..5).map(move |i| lo + (hi - lo) * i as f64 / 4.0);
    let mut lowest = f64::INFINITY;
    for u in spread(0.0005, 0.01) {
        for mu in spread(0.07, 0.09) {
            for ratio in [1.3, 1.4, 1.5] {
                let sets = [
                    change.to_string(),
                    format!("system.drive_velocity={u:?}"),
                    format!("friction.mu={mu:?}"),
                    format!("friction.static_ratio={ratio:?}"),
                ];
                lowest = lowest.min(simulated_margin(path_str(&file), &sets));
            }
        }
    }
    lowest
}

#[test]
fn an_alternative_that_reaches_its_bound_reports_the_bound_exactly() {
    // The slideway's mass and stiffness alone are not enough within their bounds: each ends at
    // the bound written in the file, to the last digit (exp(ln max) need not give max back).
    let file = common::problem("design-slideway.toml");
    let answer = json(&["design", path_str(&file), "--format", "json"]);
    let text = std::fs::read_to_string(&file).unwrap();
    let spec: toml::Table = text.parse().unwrap();
    let bound = |param: &str, key: &str| -> f64 {
        let vary = spec["design"]["vary"].as_array().unwrap();
        let entry = vary.iter().find(|v| v["param"].as_str() == Some(param)).unwrap();
        entry[key].as_float().unwrap()
    };
    let mut seen = 0;
    for alternative in answer["alternatives"].as_array().unwrap() {
        let param = alternative["param"].as_str().unwrap();
        if alternative["status"] == "infeasible" {
            let new = alternative["new"].as_f64().unwrap();
            let (min, max) = (bound(param, "min"), bound(param, "max"));
            assert!(new == min || new == max, "{param}: {new} is not exactly {min} or {max}");
            seen += 1;
        }
    }
    assert_eq!(seen, 2, "{answer}");
}

#[test]
fn design_alternatives_are_feasible_first_and_the_first_is_feasible_by_simulation() {
    let file = problem("design-slideway.toml");
    let answer = json(&["design", path_str(&file), "--format", "json"]);
    let alternatives = answer["alternatives"].as_array().unwrap();
    let feasible: Vec<bool> = alternatives.iter().map(|a| a["status"] == "optimal").collect();
    let first_infeasible = feasible.iter().position(|f| !f).unwrap_or(feasible.len());
    assert!(
        feasible[first_infeasible..].iter().all(|f| !f),
        "a feasible alternative after an infeasible one: {feasible:?}"
    );
    assert!(
        first_infeasible > 0 && first_infeasible < feasible.len(),
        "{feasible:?}"
    );
    // Within each group, cheapest first.
    let costs: Vec<f64> = alternatives.iter().map(|a| a["cost"].as_f64().unwrap()).collect();
    for group in [&costs[..first_infeasible], &costs[first_infeasible..]] {
        assert!(group.windows(2).all(|w| w[0] <= w[1]), "{costs:?}");
    }
    // The first meets the margin of 0.1 everywhere on the envelope, by simulation;
    // an infeasible one misses it somewhere.
    let change = |a: &serde_json::Value| format!("{}={:?}", a["param"].as_str().unwrap(), a["new"].as_f64().unwrap());
    let required = 0.1;
    let first = slideway_envelope_margin(&change(&alternatives[0]));
    assert!(first >= required - 1e-9, "first alternative's margin {first}");
    assert!(alternatives[0]["margin"].as_f64().unwrap() >= required - 1e-12);
    let infeasible = slideway_envelope_margin(&change(&alternatives[first_infeasible]));
    assert!(infeasible < required, "an infeasible alternative reaches {infeasible}");
    let reported = alternatives[first_infeasible]["margin"].as_f64().unwrap();
    assert!(reported < required && (infeasible - reported).abs() <= 1e-6 * reported.abs().max(1.0));
    let (_, table, _) = run(&["design", path_str(&file)]);
    assert!(table.contains("one-parameter alternatives, feasible ones first, each group cheapest first:"));
}

/// The number after `marker` in `text`.
fn number_after(text: &str, marker: &str) -> f64 {
    let rest = text
        .split(marker)
        .nth(1)
        .unwrap_or_else(|| panic!("no {marker:?} in {text}"));
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || "+-.e".contains(c)))
        .unwrap_or(rest.len());
    rest[..end].parse().unwrap()
}

#[test]
fn an_infeasible_min_damping_says_what_would_help() {
    let file = problem("min-damping.toml");
    let f = path_str(&file);
    let (code, table, _) = run(&["min-damping", f, "--set", "design.max_damping_ratio=0.1"]);
    assert_eq!(code, 0);
    assert!(
        table.contains("no damping within the bound meets the requirement"),
        "{table}"
    );
    // The margin reached at the bound, against simulate at the bound.
    let reached = number_after(&table, "at design.max_damping_ratio = 0.1 the worst-case margin is ");
    let simulated = simulated_margin(f, &["system.damping_ratio=0.1".into()]);
    assert!(
        (reached - simulated).abs() <= 1e-6 * simulated.abs(),
        "{reached} vs {simulated}"
    );
    assert!(reached < 0.0);
    // The bound that would do: met there, not met just below it, and a checked answer with it.
    let raise = number_after(&table, "raise design.max_damping_ratio to at least ");
    assert!(simulated_margin(f, &[format!("system.damping_ratio={raise:?}")]) > 0.0);
    assert!(simulated_margin(f, &[format!("system.damping_ratio={:?}", raise * (1.0 - 1e-5))]) <= 0.0);
    let bound = format!("design.max_damping_ratio={raise:?}");
    let answer = json(&["min-damping", f, "--set", &bound, "--format", "json"]);
    assert_eq!(answer["status"], "optimal", "{answer}");
    let hint = json(&[
        "min-damping",
        f,
        "--set",
        "design.max_damping_ratio=0.1",
        "--format",
        "json",
    ]);
    assert_eq!(hint["max_damping_ratio"], 0.1);
    assert!((hint["would_meet_at_damping_ratio"].as_f64().unwrap() - raise).abs() <= 1e-6 * raise);
    // A stricter requirement moves the bound that would do, and the margin stays the one at the bound.
    let (_, strict, _) = run(&[
        "min-damping",
        f,
        "--set",
        "design.max_damping_ratio=0.1",
        "--margin",
        "0.5",
    ]);
    assert!((number_after(&strict, "the worst-case margin is ") - simulated).abs() <= 1e-6 * simulated.abs());
    assert!(strict.contains("(required ≥ 0.5)"), "{strict}");
    let stricter = number_after(&strict, "raise design.max_damping_ratio to at least ");
    assert!(stricter > raise);
    assert!(simulated_margin(f, &[format!("system.damping_ratio={stricter:?}")]) >= 0.5);
}

#[test]
fn an_infeasible_numerical_min_damping_names_the_bound_without_a_search_past_it() {
    // Stribeck's default criterion (steady sliding) is out of reach within ζ ≤ 1 here; a search
    // past the bound would cost a whole query of the numerical engine, so the hint says what to
    // raise without claiming a value, and JSON says it was not searched.
    let f = path_str(&common::problem("stribeck-unstable.toml")).to_string();
    let (code, table, _) = run(&["min-damping", &f]);
    assert_eq!(code, 0);
    assert!(
        table.contains("no damping within the bound meets the requirement"),
        "{table}"
    );
    assert!(
        table.contains("at design.max_damping_ratio = 1 the worst-case margin is"),
        "{table}"
    );
    assert!(
        table.contains("raise design.max_damping_ratio (--set design.max_damping_ratio=…)"),
        "{table}"
    );
    assert!(!table.contains("no damping ratio up to"), "{table}");
    let answer = json(&["min-damping", &f, "--format", "json"]);
    assert_eq!(answer["status"], "infeasible");
    assert_eq!(answer["would_meet_searched"], false);
    assert!(answer["would_meet_at_damping_ratio"].is_null());
}

#[test]
fn the_steady_sliding_warning_does_not_suggest_the_criterion_in_use() {
    let file = problem("stribeck-unstable.toml");
    let f = path_str(&file);
    let (_, in_use, _) = run(&["min-damping", f, "--set", "design.max_damping_ratio=0.01"]);
    assert!(in_use.contains("criterion      steady_sliding"), "{in_use}");
    assert!(in_use.contains("steady sliding is unstable there"), "{in_use}");
    assert!(!in_use.contains("removes it too"), "{in_use}");
    let (_, other, _) = run(&[
        "min-damping",
        f,
        "--set",
        "design.max_damping_ratio=0.01",
        "--set",
        "design.criterion=no_sticking",
    ]);
    assert!(other.contains("criterion      no_sticking"), "{other}");
    assert!(
        other.contains("design.criterion = \"steady_sliding\" removes it too"),
        "{other}"
    );
}

#[test]
fn check_lists_twenty_bad_sweep_points_and_counts_them_all() {
    let dir = common::tempdir().unwrap();
    let ratios: Vec<f64> = [0.5, 1.0]
        .into_iter()
        .chain((0..25).map(|i| 2e4 + 1e3 * i as f64))
        .collect();
    let list: Vec<String> = ratios.iter().map(|z| format!("{z:?}")).collect();
    let text = format!(
        "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.1\ndrive_velocity = 0.1\n\
         [friction]\nmodel = \"stribeck\"\nmu = 0.1\nstatic_ratio = 1.5\nstribeck_velocity = 0.01\n\
         [sweep]\nsystem.damping_ratio = [{}]\n",
        list.join(", ")
    );
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, text).unwrap();
    // The numerical engine takes ζ ≤ 1e4: count the bad points independently.
    let bad: Vec<usize> = (0..ratios.len()).filter(|&i| ratios[i] > 1e4).collect();
    assert_eq!(bad.len(), 25);
    let (code, stdout, stderr) = run(&["check", path_str(&file)]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stdout.is_empty());
    assert!(
        stderr.starts_with(&format!("error: {}: 1 problem:\n", file.display())),
        "{stderr}"
    );
    assert!(
        stderr.contains("  25 bad sweep points, the first 20 of them:\n"),
        "{stderr}"
    );
    let listed: Vec<u64> = stderr
        .lines()
        .filter_map(|l| l.trim_start().strip_prefix("sweep point "))
        .map(|rest| rest.split(' ').next().unwrap().parse().unwrap())
        .collect();
    let expected: Vec<u64> = bad.iter().take(20).map(|&i| i as u64).collect();
    assert_eq!(listed, expected);
    // One bad point: listed alone, and the count in the singular.
    std::fs::write(&file, "[system]\nmass = -1\nstiffness = 2\ndamping_ratio = 0.1\ndrive_velocity = 0.1\n[friction]\nmu = 0.1\nstatic_ratio = 1.5\n").unwrap();
    let (code, _, stderr) = run(&["check", path_str(&file)]);
    assert_eq!(code, 2);
    assert!(stderr.contains(": 1 problem:\n  system.mass = -1"), "{stderr}");
    assert!(!stderr.contains("1 problems"), "{stderr}");
}

#[test]
fn check_says_no_envelope_rather_than_an_envelope_of_0_parameters() {
    let (code, stdout, _) = run(&["check", path_str(&problem("min-damping.toml"))]);
    assert_eq!(code, 0);
    assert!(
        stdout.contains("no envelope") && !stdout.contains("0 parameters"),
        "{stdout}"
    );
    assert!(!stdout.contains("0 design variables"), "{stdout}");
    let (_, stdout, _) = run(&["check", path_str(&problem("design-slideway.toml"))]);
    assert!(
        stdout.contains("an envelope of 3 parameters, 3 design variables"),
        "{stdout}"
    );
}

#[test]
fn verbose_lines_read_naturally_with_numbers_in_shortest_form() {
    let (_, _, lugre) = run(&["-v", "simulate", path_str(&problem("lugre-1995.toml"))]);
    assert!(
        lugre.contains("lugre friction, numerical engine (rtol 1e-8, atol 1e-8), simulated for 100 s"),
        "{lugre}"
    );
    let (_, _, exact) = run(&["-v", "simulate", path_str(&problem("seed-sample.toml"))]);
    assert!(
        exact.contains("stiction friction, exact engine (closed form, no tolerances)"),
        "{exact}"
    );
    for text in [&lugre, &exact] {
        assert!(
            !text.contains("0.00000001") && !text.contains("Exact") && !text.contains("Numerical"),
            "{text}"
        );
        assert!(text.contains("took "));
    }
}

#[test]
fn a_missing_or_unreadable_problem_file_is_bad_input_naming_the_path() {
    let dir = common::tempdir().unwrap();
    let missing = dir.path().join("nope.toml");
    for command in ["simulate", "check", "sweep", "design", "min-damping", "compare"] {
        let (code, stdout, stderr) = run(&[command, path_str(&missing)]);
        assert_eq!(code, 2, "{command}: {stderr}");
        assert!(stdout.is_empty());
        assert_eq!(
            stderr,
            format!("error: {}: No such file or directory (os error 2)\n", missing.display())
        );
    }
    // A directory in its place. (A file without read permission cannot be
    // tested here: the tests run as root, whom permissions do not stop.)
    let (code, _, stderr) = run(&["simulate", path_str(dir.path())]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.starts_with(&format!("error: {}: ", dir.path().display())),
        "{stderr}"
    );
}

#[test]
fn a_bad_value_names_the_file_or_the_set_it_came_from() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("x.toml");
    let text = std::fs::read_to_string(problem("seed-sample.toml")).unwrap();
    std::fs::write(&file, text.replace("mass = 1.0", "mass = -1.0")).unwrap();
    let (code, _, stderr) = run(&["simulate", path_str(&file)]);
    assert_eq!(code, 2);
    assert_eq!(
        stderr,
        format!(
            "error: {}: system.mass = -1: must be a finite number > 0 (kg)\n",
            file.display()
        )
    );
    let (code, _, stderr) = run(&[
        "simulate",
        path_str(&problem("seed-sample.toml")),
        "--set",
        "system.mass=-1",
    ]);
    assert_eq!(code, 2);
    assert_eq!(
        stderr,
        "error: --set system.mass=-1: system.mass = -1: must be a finite number > 0 (kg)\n"
    );
}

#[test]
fn a_plot_name_other_than_svg_is_refused_and_nothing_is_written() {
    let dir = common::tempdir().unwrap();
    let seed = problem("seed-sample.toml");
    for name in ["out.png", "out.PDF", "out.svg.png"] {
        let plot = dir.path().join(name);
        let series = dir.path().join("series.csv");
        let (code, stdout, stderr) = run(&[
            "simulate",
            path_str(&seed),
            "--plot",
            path_str(&plot),
            "--series",
            path_str(&series),
        ]);
        assert_eq!(code, 2, "{stderr}");
        assert!(stdout.is_empty());
        assert!(
            stderr.contains(&format!("--plot = {}", plot.display())) && stderr.contains(".svg"),
            "{stderr}"
        );
        assert!(common::names(dir.path()).is_empty(), "{:?}", common::names(dir.path()));
    }
    // .svg in any case is written, and it is SVG.
    let plot = dir.path().join("out.SVG");
    let (code, _, stderr) = run(&["simulate", path_str(&seed), "--plot", path_str(&plot)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(std::fs::read_to_string(&plot).unwrap().contains("<svg"));
}

/// Points of a sweep counted from its file: the product of the list lengths.
fn sweep_points(file: &Path) -> u64 {
    let table: toml::Table = std::fs::read_to_string(file).unwrap().parse().unwrap();
    fn leaves(value: &toml::Value) -> u64 {
        match value {
            toml::Value::Array(a) => a.len() as u64,
            toml::Value::Table(t) => t.values().map(leaves).product(),
            other => panic!("not a list: {other}"),
        }
    }
    leaves(&table["sweep"])
}

#[test]
fn a_slurm_task_says_how_to_run_a_shard_and_which_one_it_ran() {
    let file = problem("seed-sweep.toml");
    let total = sweep_points(&file);
    assert_eq!(total, 675);
    let env = [
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
    ];
    let (code, stdout, stderr) = run_with(&["sweep", path_str(&file)], &env);
    assert_eq!(code, 2, "{stderr}");
    assert!(stdout.is_empty());
    assert!(stderr.contains("shard 2/4"), "{stderr}");
    assert!(stderr.contains("--out results/shard-$SLURM_ARRAY_TASK_ID"), "{stderr}");
    assert!(
        stderr.contains("stickslip merge results/shard-* --out results/all"),
        "{stderr}"
    );
    // With --out: task 2 of 1..4 is shard 2/4; its points, as K/N of 675 by integer division.
    let dir = common::tempdir().unwrap();
    let out = dir.path().join("shard-2");
    let (code, _, stderr) = run_with(&["sweep", path_str(&file), "--out", path_str(&out)], &env);
    assert_eq!(code, 0, "{stderr}");
    let points = 2 * total / 4 - total / 4;
    assert!(
        stderr.contains(&format!("(shard 2/4: {points} of {total} points)")),
        "{stderr}"
    );
    let rows = std::fs::read_to_string(out.join("sweep.csv")).unwrap().lines().count() as u64;
    assert_eq!(rows, points + 1, "a header and the shard's rows");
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

#[test]
fn a_difference_that_rounds_to_zero_is_printed_without_a_sign() {
    use stickslip::model::design::DamperPlacement;
    use stickslip::model::friction::FrictionModel;
    // Two designs 1e-12 apart: every difference rounds to 0.000%, some of them from below.
    let a = common::simulate(&common::design(1.0, 2.0, 0.141, 0.1, 0.1, 1.5, DamperPlacement::Drive));
    let b = common::simulate(&common::design(
        1.0 + 1e-12,
        2.0,
        0.141,
        0.1,
        0.1,
        1.5,
        DamperPlacement::Drive,
    ));
    let results = [(FrictionModel::Stiction, a), (FrictionModel::Stiction, b)];
    let differences = stickslip::query::compare::relative_differences(&results);
    assert!(differences[1]
        .iter()
        .flatten()
        .flatten()
        .any(|d| *d < 0.0 && d.abs() < 5e-6));
    let table = stickslip::report::table::comparison_table(&results);
    assert!(!table.contains("-0.000%") && !table.contains("+0.000%"), "{table}");
    assert!(table.matches("0.000%").count() >= 5, "{table}");
}
