//! Problem files and `--set`: parse errors point at line and column,
//! either-or pairs need exactly one, overrides replace the other of a pair,
//! inputs are refused by name before any work (derived quantities that would
//! overflow, model parameters beyond what the numerical engine resolves,
//! repeated values, parameters held in an envelope), `check` runs every
//! command's validation, and no file or override makes anything panic.

use crate::common;

use common::run::{load, path_str, problem_file, refused, run, run_on, simulate, spec, stderr_of, stdout_of, SEED};
use common::{problem, stickslip};
use proptest::prelude::*;
use stickslip::query::advisor::Advisor;
use stickslip::query::guideline::Guideline;
use stickslip::query::sweep::Sweep;
use stickslip::{Override, ProblemSpec};

fn sample() -> String {
    problem("seed-sample.toml").display().to_string()
}

#[test]
fn critical_damping_of_a_huge_mass_and_stiffness_does_not_overflow() {
    let file = sample();
    stickslip()
        .args([
            "simulate",
            &file,
            "--set",
            "system.mass=1e155",
            "--set",
            "system.stiffness=1e155",
        ])
        .assert()
        .success();
}

#[test]
fn an_overflowing_derived_force_or_damping_names_the_fields_given() {
    let file = sample();
    // F_c = μ m g fits, F_s = 1.5 F_c does not: named by the ratio and F_c's sources.
    let stderr = refused(&[
        "simulate",
        &file,
        "--set",
        "system.mass=1.79e308",
        "--set",
        "system.damping_ratio=0",
    ]);
    assert!(
        stderr.contains(
            "--set system.mass=1.79e308: friction.static_ratio, friction.mu, system.mass = 1.5, 0.1, 1.79e308"
        ),
        "{stderr}"
    );
    assert!(!stderr.contains("friction.static_force"), "{stderr}");
    let stderr = refused(&[
        "simulate",
        &file,
        "--set",
        "system.damping_ratio=1e200",
        "--set",
        "system.mass=1e200",
        "--set",
        "system.stiffness=1e200",
    ]);
    assert!(
        stderr.contains("system.damping_ratio, system.stiffness, system.mass = 1e200, 1e200, 1e200"),
        "{stderr}"
    );
    assert!(
        stderr.contains("damping c = 2ζ √(k m) (here about 2e400 N·s/m)"),
        "{stderr}"
    );
    // Gravity is named only when it is written.
    let stderr = refused(&[
        "simulate",
        &file,
        "--set",
        "friction.mu=1e300",
        "--set",
        "system.mass=1e300",
    ]);
    assert!(
        stderr.contains("friction.mu, system.mass = 1e300, 1e300: must be"),
        "{stderr}"
    );
}

#[test]
fn viscous_friction_beyond_the_explicit_solver_is_refused_by_name() {
    let stribeck = problem("stribeck-unstable.toml").display().to_string();
    for value in ["1e5", "1e10"] {
        let set = format!("friction.viscous={value}");
        let stderr = refused(&["simulate", &stribeck, "--set", &set]);
        assert!(
            stderr.contains(&format!("--set {set}: friction.viscous = ")),
            "{stderr}"
        );
        assert!(
            stderr.contains("must be at most 28283.8712475 N·s/m for this design"),
            "{stderr}"
        );
        assert!(!stderr.contains("simulation.duration"), "{stderr}");
    }
    let lugre = problem("lugre-1995.toml").display().to_string();
    let stderr = refused(&["simulate", &lugre, "--set", "friction.sigma2=1e5"]);
    assert!(
        stderr.contains("--set friction.sigma2=1e5: friction.sigma2 = 100000: must be at most"),
        "{stderr}"
    );
    // A LuGre damper that stiff is refused too: its velocity margin is integrated explicitly.
    let stderr = refused(&["simulate", &lugre, "--set", "system.damping=1e7"]);
    assert!(stderr.contains("system.damping_ratio = "), "{stderr}");
}

#[test]
fn viscous_friction_just_inside_its_bound_is_simulated() {
    let stribeck = problem("stribeck-unstable.toml").display().to_string();
    stickslip()
        .args([
            "simulate",
            &stribeck,
            "--set",
            "friction.viscous=2e4",
            "--format",
            "json",
        ])
        .assert()
        .success();
}

#[test]
fn a_sweep_axis_with_repeated_values_is_refused() {
    let file = problem("seed-sweep.toml").display().to_string();
    let stderr = refused(&["sweep", &file, "--set", "sweep.friction.mu=[0.1,0.1,0.1]"]);
    assert!(
        stderr.contains("sweep.friction.mu = 0.1 listed twice: must be a list of distinct numbers"),
        "{stderr}"
    );
    // Zero and minus zero are one value.
    refused(&["sweep", &file, "--set", "sweep.friction.mu=[0.2,-0.0,0.0]"]);
    let stderr = refused(&["sweep", &file, "--set", "sweep.friction.mu={from=0.1,to=0.1,steps=3}"]);
    assert!(
        stderr.contains("sweep.friction.mu.steps = 3: must be 1 or as few steps"),
        "{stderr}"
    );
    // One value, and distinct ones, still sweep.
    stickslip()
        .args(["sweep", &file, "--set", "sweep.friction.mu={from=0.1,to=0.1,steps=1}"])
        .assert()
        .success();
}

#[test]
fn a_damping_table_with_a_repeated_value_is_refused() {
    let text = std::fs::read_to_string(problem("guideline-report.toml")).unwrap();
    let repeated = text.replace("[1.10, 1.25, 1.40, 1.55, 1.80]", "[1.10, 1.25, 1.10]");
    assert_ne!(repeated, text);
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("p.toml");
    std::fs::write(&file, repeated).unwrap();
    let out = dir.path().join("out");
    let stderr = refused(&["report", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(
        stderr.contains("report.damping_table.friction.static_ratio = 1.1 listed twice"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn a_refused_default_duration_is_named_as_the_default() {
    use stickslip::engine::method::default_duration_named;
    use stickslip::error::{Error, InputError};
    let refusal = Error::from(InputError::new("simulation.duration", "59.35", "at most about 46 s"));
    let named = default_duration_named(refusal).to_string();
    assert!(
        named.starts_with("the default simulation.duration = 59.35: must be at most about 46 s"),
        "{named}"
    );
    assert!(named.contains("none is given"), "{named}");
    // Any other field stays as it is.
    let other = Error::from(InputError::new("system.mass", "-1", "> 0"));
    assert_eq!(
        default_duration_named(other).to_string(),
        "system.mass = -1: must be > 0"
    );
}

#[test]
fn set_overrides_change_the_result_and_replace_the_other_of_a_pair() {
    let seed = problem("seed-sample.toml");
    let seed = seed.to_str().unwrap();
    // damping 0.398808 N·s/m is the seed's ζ = 0.141; the file's damping_ratio is replaced.
    let by_ratio = stdout_of(&["simulate", seed, "--format", "csv"]);
    let by_coefficient = stdout_of(&[
        "simulate",
        seed,
        "--format",
        "csv",
        "--set",
        "system.damping=0.39880822458",
    ]);
    assert_eq!(
        by_ratio.lines().nth(1).unwrap()[..20],
        by_coefficient.lines().nth(1).unwrap()[..20]
    );
    let ground = stdout_of(&["simulate", seed, "--format", "json", "--set", "system.damper=ground"]);
    let json: serde_json::Value = serde_json::from_str(&ground).unwrap();
    assert!((json["freezing_time"].as_f64().unwrap() - 1.4715 / 0.2).abs() < 1e-9);
}

#[test]
fn either_or_pairs_must_have_exactly_one() {
    let dir = common::tempdir().unwrap();
    let base = "[system]\nmass = 1\nstiffness = 2\ndrive_velocity = 0.1\n[friction]\n";
    let cases = [
        ("damping_ratio = 0.1\n", "mu = 0.1\n", "system.damping_ratio / system.damping = neither given: must be exactly one of system.damping_ratio or system.damping"),
        ("", "mu = 0.1\nstatic_ratio = 1.5\n", "system.damping_ratio / system.damping = neither given: must be exactly one of system.damping_ratio or system.damping"),
        ("", "mu = 0.1\nkinetic_force = 1\nstatic_ratio = 1.5\n", "friction.mu / friction.kinetic_force = both given: must be exactly one of friction.mu or friction.kinetic_force"),
        ("", "mu = 0.1\nstatic_ratio = 1.5\nstatic_force = 2\n", "friction.static_ratio / friction.static_force = both given: must be exactly one of friction.static_ratio or friction.static_force"),
        ("", "static_ratio = 1.5\n", "friction.mu / friction.kinetic_force = neither given: must be exactly one of friction.mu or friction.kinetic_force"),
    ];
    for (i, (system_extra, friction, message)) in cases.iter().enumerate() {
        let text = if i == 0 {
            // Damping given twice.
            format!("{base}{friction}static_ratio = 1.5\n[simulation]\n")
                .replace("[friction]", &format!("{system_extra}damping = 0.3\n[friction]"))
        } else {
            let damping = if i == 1 { "" } else { "damping_ratio = 0.1\n" };
            base.replace("[friction]", &format!("{damping}[friction]")) + friction
        };
        let path = dir.path().join(format!("case{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let expected = if i == 0 {
            "system.damping_ratio / system.damping = both given: must be exactly one of system.damping_ratio or system.damping"
        } else {
            message
        };
        stickslip()
            .arg("simulate")
            .arg(&path)
            .assert()
            .code(2)
            .stderr(format!("error: {}: {expected}\n", path.display()));
    }
}

#[test]
fn file_errors_point_at_line_and_column() {
    let dir = common::tempdir().unwrap();
    let unknown = dir.path().join("unknown.toml");
    std::fs::write(&unknown, "[system]\nmass = 1\nmas = 2\n").unwrap();
    stickslip()
        .arg("simulate")
        .arg(&unknown)
        .assert()
        .code(2)
        .stderr(common::contains("TOML parse error at line 3, column 1").and(common::contains("unknown field `mas`")));
    let wrong_type = dir.path().join("type.toml");
    std::fs::write(&wrong_type, "[system]\nmass = \"heavy\"\n").unwrap();
    stickslip().arg("simulate").arg(&wrong_type).assert().code(2).stderr(
        common::contains("line 2, column 8").and(common::contains("invalid type: string \"heavy\", expected f64")),
    );
    let missing = dir.path().join("missing.toml");
    std::fs::write(&missing, "[system]\nstiffness = 2\n").unwrap();
    stickslip()
        .arg("simulate")
        .arg(&missing)
        .assert()
        .code(2)
        .stderr(format!(
            "error: {}: system.mass = missing: must be a finite number > 0 (kg)\n",
            missing.display()
        ));
    let binary = dir.path().join("binary.toml");
    std::fs::write(&binary, b"\xff\xfe[system]").unwrap();
    stickslip()
        .arg("simulate")
        .arg(&binary)
        .assert()
        .code(2)
        .stderr(format!(
            "error: {}: not UTF-8 text (invalid byte at offset 0)\n",
            binary.display()
        ));
}

fn shipped() -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    // Problem files only: problems/data/ holds the measurements they name.
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files.into_iter().map(|p| std::fs::read_to_string(p).unwrap()).collect()
}

/// Values that break naive code.
fn hostile_value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("-0.0".to_string()),
        Just("0".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("5e-324".to_string()),
        Just("9223372036854775807".to_string()),
        Just("\"text\"".to_string()),
        Just("[]".to_string()),
        Just("[1e308, -1, 0]".to_string()),
        Just("{ from = 0, to = 1e300, steps = 3 }".to_string()),
        Just("{ from = 1, to = 2, steps = 1e12 }".to_string()),
        Just("true".to_string()),
        (-1e3f64..1e3).prop_map(|x| format!("{x}")),
        (-30i32..30).prop_map(|e| format!("1e{e}")),
    ]
}

/// Run what every command would run on a parsed problem; errors are fine, panics are not.
fn exercise(text: &str) {
    let Ok(spec) = ProblemSpec::parse(text, "fuzz", &[]) else {
        return;
    };
    let _ = spec
        .validate()
        .map(|p| p.method().metrics(p.design(), p.duration().min(1e4)));
    if let Ok(sweep) = Sweep::from_spec(&spec) {
        // Only small grids: the point is the code path, not the work.
        if sweep.grid().len() <= 64 {
            for i in 0..sweep.grid().len() {
                let _ = sweep.metrics_at(i);
            }
        }
    }
    if let Ok(advisor) = Advisor::from_spec(&spec) {
        let _ = advisor.min_damping();
        if advisor.vary().len() <= 2 && advisor.envelope().axes().len() <= 2 {
            let _ = advisor.design();
        }
    }
    if spec.report.is_some() && spec.friction.model.unwrap_or_default() == stickslip::FrictionModel::Stiction {
        let _ = Guideline::compute(&spec);
    }
}

#[derive(Debug, Clone)]
enum Mutation {
    DropLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    ReplaceValue(usize, String),
    InsertBytes(usize, Vec<u8>),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::DropLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        (any::<usize>(), hostile_value()).prop_map(|(a, v)| Mutation::ReplaceValue(a, v)),
        (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..6)).prop_map(|(a, b)| Mutation::InsertBytes(a, b)),
    ]
}

fn apply(text: &str, mutations: &[Mutation]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for m in mutations {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        match m {
            Mutation::DropLine(i) => {
                lines.remove(i % n);
            }
            Mutation::DuplicateLine(i) => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Mutation::SwapLines(a, b) => lines.swap(a % n, b % n),
            Mutation::ReplaceValue(i, v) => {
                let l = &mut lines[i % n];
                if let Some(eq) = l.find('=') {
                    *l = format!("{}= {v}", &l[..eq]);
                }
            }
            Mutation::InsertBytes(i, bytes) => {
                let l = &mut lines[i % n];
                let at = (i / n) % (l.len() + 1);
                if l.is_char_boundary(at) {
                    l.insert_str(at, &String::from_utf8_lossy(bytes));
                }
            }
        }
    }
    lines.join("\n")
}

const KEYS: [&str; 34] = [
    "system.mass",
    "system.stiffness",
    "system.damping_ratio",
    "system.damping",
    "system.drive_velocity",
    "system.damper",
    "system.gravity",
    "friction.model",
    "friction.mu",
    "friction.kinetic_force",
    "friction.static_ratio",
    "friction.static_force",
    "friction.stribeck_velocity",
    "friction.stribeck_exponent",
    "friction.viscous",
    "friction.sigma0",
    "friction.sigma1",
    "friction.sigma2",
    "friction.stuck_velocity",
    "simulation.duration",
    "simulation.output_step",
    "simulation.engine",
    "simulation.rtol",
    "simulation.atol",
    "sweep.friction.mu",
    "sweep.system.damping_ratio",
    "envelope.system.drive_velocity",
    "envelope.friction.mu",
    "design.margin",
    "design.max_damping_ratio",
    "design.max_iterations",
    "report.samples",
    "report.range.system.damping_ratio",
    "title",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: common::cases(1000), failure_persistence: None, rng_seed: common::seed(), ..ProptestConfig::default() })]

    #[test]
    fn mutated_problem_files_never_panic(file in 0usize..64, mutations in proptest::collection::vec(mutation(), 1..6)) {
        let files = shipped();
        let text = apply(&files[file % files.len()], &mutations);
        exercise(&text);
    }

    #[test]
    fn random_documents_never_panic(entries in proptest::collection::vec((0usize..KEYS.len(), hostile_value()), 0..14)) {
        let text: String = entries.iter().map(|(k, v)| format!("{} = {v}\n", KEYS[*k])).collect();
        exercise(&text);
    }

    #[test]
    fn random_overrides_never_panic(key in 0usize..KEYS.len(), value in hostile_value()) {
        let base = &shipped()[0];
        if let Ok(o) = format!("{}={value}", KEYS[key]).parse::<Override>() {
            if let Ok(spec) = ProblemSpec::parse(base, "fuzz", &[o]) {
                let _ = spec.validate();
            }
        }
    }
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
fn commands_on_the_nominal_design_take_a_set_of_an_enveloped_parameter() {
    let slideway = problem("guideline-slideway.toml");
    // simulate works on the nominal design: the --set is what it simulates.
    let out = stickslip()
        .arg("simulate")
        .arg(&slideway)
        .args(["--set", "friction.static_ratio=1.3", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The advisor reads the envelope, where the value would be ignored.
    stickslip()
        .arg("min-damping")
        .arg(&slideway)
        .args(["--set", "friction.static_ratio=1.3"])
        .assert()
        .code(2);
}

#[test]
fn points_the_numerical_engine_cannot_resolve_are_refused_at_once_by_check_and_every_command() {
    let dir = common::tempdir().unwrap();
    let file = dir.path().join("limits.toml");
    // m = 1e-12 makes ζ = 1.4e5 > 1e4, beyond the explicit slip integration.
    std::fs::write(
        &file,
        format!(
            "{}\n[sweep]\nsystem.mass = [1.0, 1e-12]\n",
            problem_file("stribeck-unstable.toml")
        ),
    )
    .unwrap();
    for command in ["check", "sweep"] {
        stickslip()
            .arg(command)
            .arg(&file)
            .assert()
            .code(2)
            .stderr(common::contains("must be at most 1e4 for the numerical engine"));
    }
    std::fs::write(
        &file,
        format!(
            "{}\n[envelope]\nsystem.mass = {{ from = 1e-9, to = 1.0 }}\n[design]\ncriterion = \"no_sticking\"\n",
            problem_file("stribeck-unstable.toml")
        ),
    )
    .unwrap();
    stickslip()
        .arg("min-damping")
        .arg(&file)
        .assert()
        .code(2)
        .stderr(common::contains("for the numerical engine"));
}

#[test]
fn the_envelope_offers_only_parameters_it_accepts() {
    let base = std::fs::read_to_string(problem("seed-sample.toml")).unwrap();
    for (entry, value) in [
        ("friction.stribeck_velocity", "unknown parameter"),
        ("simulation.duration", "not a parameter of the design"),
    ] {
        let dir = common::tempdir().unwrap();
        let path = dir.path().join("p.toml");
        std::fs::write(&path, format!("{base}\n[envelope]\n{entry} = [1]\n")).unwrap();
        let out = stickslip().arg("min-damping").arg(&path).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert_eq!(
            stderr,
            format!(
                "error: {}: envelope.{entry} = {value}: must be a parameter of the design, one of system.mass, system.stiffness, system.damping_ratio, system.damping, system.drive_velocity, system.gravity, friction.mu, friction.kinetic_force, friction.static_ratio, friction.static_force, drive.inertia, drive.kp, drive.ki, drive.torque_limit\n",
                path.display()
            )
        );
    }
}

#[test]
fn designs_whose_scales_overflow_are_refused_by_name() {
    let dir = common::tempdir().unwrap();
    let plot = dir.path().join("x.svg");
    let (code, _, err) = simulate(
        "seed-sample.toml",
        &[
            "--set",
            "system.stiffness=1e-200",
            "--set",
            "system.drive_velocity=1e-200",
            "--plot",
            plot.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("system.stiffness") && err.contains("1e-200") && err.contains("F_s/(k u)"),
        "{err}"
    );
    assert!(!plot.exists());
    let series = dir.path().join("s.csv");
    let (code, _, err) = simulate(
        "seed-sample.toml",
        &[
            "--set",
            "system.damping_ratio=1e300",
            "--series",
            series.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("damping ratio") && err.contains("1e300"), "{err}");
    assert!(!series.exists());
    // Within the range every series value is finite, however overdamped.
    let edge = load("seed-sample.toml", &["system.damping_ratio=1e100"]);
    let samples = edge.method().sample(edge.design(), 10.0, 1.0).unwrap();
    assert!(samples
        .iter()
        .all(|s| s.t.is_finite() && s.x.is_finite() && s.v.is_finite()));
}

#[test]
fn problem_files_are_capped_at_16_mib() {
    stickslip()
        .args(["simulate", "/dev/zero"])
        .timeout(std::time::Duration::from_secs(60))
        .assert()
        .code(2)
        .stderr("error: /dev/zero = more than 16777216 bytes: must be a file of at most 16777216 bytes (16 MiB)\n");
    for command in [
        "check",
        "sweep",
        "report",
        "compare",
        "min-damping",
        "design",
        "safe-region",
    ] {
        let mut run = stickslip();
        run.args([command, "/dev/zero"]);
        if command == "report" {
            run.args(["--out", "/nonexistent/never-created"]);
        }
        run.timeout(std::time::Duration::from_secs(60))
            .assert()
            .code(2)
            .stderr(common::contains("16 MiB"));
    }
}

#[test]
fn either_or_pairs_in_sweep_and_envelope_are_refused_naming_both() {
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
fn a_set_of_a_parameter_held_in_envelope_or_sweep_is_refused() {
    let slideway = problem("guideline-slideway.toml");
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
            problem("seed-sweep.toml").to_str().unwrap(),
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
fn check_runs_the_validation_of_sweep_plot_and_report() {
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
fn check_of_a_huge_grid_is_bounded_and_finds_a_bad_point_past_its_start() {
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
fn check_runs_the_validation_of_safe_region() {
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
