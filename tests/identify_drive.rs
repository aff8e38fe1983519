//! `identify` of a motor drive train from records of the independent RK4
//! reference (`common::drive_train_reference`): the friction and the speed
//! loop's gains recovered within their standard errors, the errors' spread
//! over noise draws, and what a record does not determine.

use crate::common::records::{motor_record_csv, Rig};
use crate::identify::{assert_shipped, error, identify_record_text, value, TRUE_DAMPING};
use stickslip::identify::{FitStatus, Identification};

/// The sample design's load (F_s = 1.4715 N, F_c = 0.981 N) on a motor.
fn motor_train(static_force: f64, kinetic_force: f64, inertia: f64, kp: f64, ki: f64) -> String {
    format!(
        "[system]\nmass = 1.0\nstiffness = 2.0\ndamping = {TRUE_DAMPING:?}\ndrive_velocity = 0.1\ndamper = \"drive\"\n\n\
         [friction]\nmodel = \"stiction\"\nstatic_force = {static_force:?}\nkinetic_force = {kinetic_force:?}\n\n\
         [drive]\nmodel = \"motor\"\ninertia = {inertia:?}\nkp = {kp:?}\nki = {ki:?}\n"
    )
}

fn rig(problem: &str, seed: u64) -> Rig<'_> {
    Rig {
        problem,
        skip: 11.3,
        duration: 30.0,
        rate: 200.0,
        noise: 0.01,
        seed,
        jitter: false,
    }
}

const FORCE_AND_ANGLE: &str = "spring_force = \"F\"\ndrive_position = \"y\"";

const FRICTION_AND_GAINS: &str =
    "fit = [\"friction.static_force\", \"friction.kinetic_force\", \"drive.kp\", \"drive.ki\"]";

/// A soft loop (k_p = 3, k_i = 5), where the motor swings with the load.
fn soft_truth() -> String {
    motor_train(1.4715, 0.981, 0.5, 3.0, 5.0)
}

/// Its truth values.
const SOFT: [(&str, f64); 4] = [
    ("friction.static_force", 1.4715),
    ("friction.kinetic_force", 0.981),
    ("drive.kp", 3.0),
    ("drive.ki", 5.0),
];

/// Every unknown 10–30 % off: the forces low and high, k_p low, k_i high.
fn soft_start() -> String {
    motor_train(1.3, 1.1, 0.5, 2.1, 6.5)
}

fn assert_within_three_sigma(answer: &Identification, truth: &[(&str, f64)]) {
    assert_eq!(answer.status, FitStatus::Converged, "{answer:?}");
    for &(path, want) in truth {
        let (got, sigma) = (value(answer, path), error(answer, path));
        assert!((got - want).abs() < 3.0 * sigma, "{path}: {got} ± {sigma} vs {want}");
        assert!(sigma > 0.0 && sigma < 0.01 * want, "{path}: σ = {sigma}");
    }
}

#[test]
fn a_soft_loop_record_gives_back_the_friction_and_both_gains_within_three_standard_errors() {
    let truth = soft_truth();
    for seed in [1, 2] {
        let csv = motor_record_csv(&rig(&truth, seed));
        let answer = identify_record_text(&csv, &soft_start(), FORCE_AND_ANGLE, FRICTION_AND_GAINS);
        assert_within_three_sigma(&answer, &SOFT);
        // Each signal's residual is its noise (1 % of its swing), and the identified
        // problem is the motor's, its metrics the drive train's.
        for r in &answer.rms_residual {
            let noise = if r.signal == "spring_force" { 0.0067 } else { 0.0034 };
            assert!((r.rms / noise - 1.0).abs() < 0.15, "{r:?}");
        }
        assert_eq!(answer.identified.drive.kp, Some(value(&answer, "drive.kp")));
        assert!(answer.metrics.as_ref().unwrap().drive.is_some());
    }
}

/// Noise draws of the Monte-Carlo check: 20 fits of about a second each, on two threads
/// (about 30 s on a shared two-core machine).
const DRAWS: u64 = 20;

#[test]
fn the_standard_errors_match_the_spread_of_the_estimates_over_noise_draws() {
    let truth = soft_truth();
    let fits: Vec<Identification> = std::thread::scope(|scope| {
        let halves: Vec<_> = [0, 1]
            .map(|half| {
                let truth = &truth;
                scope.spawn(move || {
                    (0..DRAWS / 2)
                        .map(|i| {
                            let csv = motor_record_csv(&rig(truth, 100 + 2 * i + half));
                            identify_record_text(&csv, &soft_start(), FORCE_AND_ANGLE, FRICTION_AND_GAINS)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .into_iter()
            .collect();
        halves.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    for (path, want) in SOFT {
        let values: Vec<f64> = fits.iter().map(|a| value(a, path)).collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let spread = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (values.len() - 1) as f64).sqrt();
        let reported = fits.iter().map(|a| error(a, path)).sum::<f64>() / fits.len() as f64;
        // The linearised errors of the loop's integral gain come out larger than its
        // spread (about 1.7 times here, whatever the engine's tolerance): conservative,
        // and held to that.
        let (low, high) = if path == "drive.ki" { (0.7, 2.0) } else { (0.7, 1.3) };
        assert!(
            reported / spread > low && reported / spread < high,
            "{path}: σ {reported} vs spread {spread}"
        );
        // No bias beyond the spread of a mean of the draws.
        assert!(
            (mean - want).abs() < 3.0 * spread / (values.len() as f64).sqrt(),
            "{path}: {mean} vs {want}"
        );
    }
}

/// The seed sample's stiff loop (J = 0.5, k_p = 60, k_i = 900): the motor nearly follows u.
fn stiff(static_force: f64, kinetic_force: f64, inertia: f64) -> String {
    motor_train(static_force, kinetic_force, inertia, 60.0, 900.0)
}

#[test]
fn a_stiff_loop_record_gives_the_friction_but_not_the_motor_inertia() {
    let csv = motor_record_csv(&rig(&stiff(1.4715, 0.981, 0.5), 3));
    let forces = "fit = [\"friction.static_force\", \"friction.kinetic_force\"]";
    let answer = identify_record_text(&csv, &stiff(1.3, 1.1, 0.5), FORCE_AND_ANGLE, forces);
    assert_within_three_sigma(&answer, &SOFT[..2]);
    // The inertia barely moves the signals of a loop this stiff.
    let with_inertia = "fit = [\"friction.static_force\", \"friction.kinetic_force\", \"drive.inertia\"]\n\
                        bounds.drive.inertia = { from = 0.2, to = 1.0 }";
    let answer = identify_record_text(&csv, &stiff(1.3, 1.1, 0.6), FORCE_AND_ANGLE, with_inertia);
    assert_eq!(answer.status, FitStatus::NotIdentifiable, "{answer:?}");
    let reason = answer.reason.unwrap();
    assert!(reason.contains("does not determine drive.inertia"), "{reason}");
    assert!(answer.standard_errors.is_empty() && answer.metrics.is_none());
}

/// problems/drill-string.toml's string, bit and top drive: the truth of the
/// shipped surface record.
const DRILL_STRING: &str = "[system]\nmass = 2149.39\nstiffness = 288.98\ndamping = 55.75\n\
    drive_velocity = 4.18879\ndamper = \"drive\"\n\n[friction]\nmodel = \"stribeck\"\n\
    kinetic_force = 7572.3\nstatic_force = 12115.6\nstribeck_velocity = 1.1111\n\
    stribeck_exponent = 1.0\nviscous = 50.0\n\n[drive]\nmodel = \"motor\"\ninertia = 4754.83\n\
    kp = 38000.0\nki = 100000.0\n";

/// The record shipped with problems/identify-drill-string.toml: 120 s at 20 Hz
/// from 100 s into the run, 1 % noise.
fn drill_string_run() -> String {
    motor_record_csv(&Rig {
        problem: DRILL_STRING,
        skip: 100.0,
        duration: 120.0,
        rate: 20.0,
        noise: 0.01,
        seed: 5,
        jitter: false,
    })
}

#[test]
fn the_shipped_drill_string_record_is_reproducible() {
    assert_shipped("data/drill-string-run.csv", &drill_string_run());
}

#[test]
fn the_shipped_drill_string_record_gives_back_the_bit_friction_and_the_integral_gain() {
    let spec = stickslip::problem::spec::ProblemSpec::parse(
        &std::fs::read_to_string(crate::common::problem("identify-drill-string.toml")).unwrap(),
        "identify-drill-string.toml",
        &[],
    )
    .unwrap();
    let answer = stickslip::identify::identify(&spec, &crate::common::problem("")).unwrap();
    assert_within_three_sigma(
        &answer,
        &[("friction.static_force", 12115.6), ("friction.kinetic_force", 7572.3)],
    );
    // The integral gain to its (larger) standard error.
    let (ki, sigma) = (value(&answer, "drive.ki"), error(&answer, "drive.ki"));
    assert!(
        (ki - 100000.0).abs() < 3.0 * sigma && sigma < 0.15 * ki,
        "{ki} ± {sigma}"
    );
    // Asked for k_p beside them, the record says it does not determine it.
    let with_kp = format!(
        "{}\n",
        std::fs::read_to_string(crate::common::problem("identify-drill-string.toml"))
            .unwrap()
            .replace("\"drive.ki\"]", "\"drive.ki\", \"drive.kp\"]")
    );
    let spec = stickslip::problem::spec::ProblemSpec::parse(&with_kp, "with kp", &[]).unwrap();
    let answer = stickslip::identify::identify(&spec, &crate::common::problem("")).unwrap();
    assert_eq!(answer.status, FitStatus::NotIdentifiable, "{answer:?}");
    assert!(answer.reason.unwrap().contains("drive.kp"));
}

#[test]
fn a_motor_key_is_fitted_only_with_a_motor_and_a_summary_with_a_motor_is_refused() {
    let dir = crate::common::tempdir().unwrap();
    let ideal = crate::identify::truth(TRUE_DAMPING, 1.4715, 0.981)
        + "\n[measurement]\nperiod = 6.387456\nsticking_time = 3.562297\n\n[identify]\nfit = [\"friction.static_force\", \"drive.kp\"]\n";
    let spec = stickslip::problem::spec::ProblemSpec::parse(&ideal, "ideal", &[]).unwrap();
    let message = stickslip::identify::identify(&spec, dir.path())
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("drive.kp") && message.contains("drive.model = \"motor\""),
        "{message}"
    );
    let summary = soft_truth() + "\n[measurement]\nperiod = 6.387456\nsticking_time = 3.562297\n";
    let spec = stickslip::problem::spec::ProblemSpec::parse(&summary, "summary", &[]).unwrap();
    let message = stickslip::identify::identify(&spec, dir.path())
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("drive.model") && message.contains("cycle summary"),
        "{message}"
    );
}
