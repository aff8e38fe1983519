//! The fast sweep path against the slow one it replaced: proving a grid
//! valid from its corners against checking every point, designs derived
//! without checks against validated ones, and the pipelined writer's errors.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use stickslip::query::sweep::Sweep;
use stickslip::{Error, ProblemSpec, Workers};

/// A value for `field` drawn from its ordinary range, near the edges of its
/// rules, or beyond them, so that grids straddle every rule.
fn value(field: &str, rng: &mut ChaCha8Rng) -> f64 {
    let extreme = [1e-300, 1e-160, 1e-12, 1e12, 1e160, 1e300, -1.0, 0.0];
    let near_edge: &[f64] = match field {
        "friction.static_ratio" => &[0.999, 1.0, 1.0001, 1.5, 3.0],
        "friction.static_force" => &[0.5, 0.980, 0.981, 0.982, 2.0],
        "system.damping_ratio" => &[0.0, 0.2, 1e4, 1.0001e4, 1e149, 1e151],
        "simulation.duration" => &[-1.0, 1e-3, 5.0, 60.0],
        _ => &[0.05, 0.1, 1.0, 2.0, 10.0],
    };
    match rng.gen_range(0..12) {
        0..=7 => near_edge[rng.gen_range(0..near_edge.len())],
        8 => extreme[rng.gen_range(0..extreme.len())],
        _ => near_edge[rng.gen_range(0..near_edge.len())] * rng.gen_range(0.5..2.0),
    }
}

/// Every friction model, as the lines of a `[friction]` section.
const MODELS: [&str; 3] = [
    "model = \"stiction\"",
    "model = \"stribeck\"\nstribeck_velocity = 0.01",
    "model = \"lugre\"\nsigma0 = 1e5\nsigma1 = 300.0\nsigma2 = 0.4\nstribeck_velocity = 0.01\nstuck_velocity = 1e-4",
];

/// A random problem of one of `models` with a `[sweep]` of 2 to 4 axes of 2 to 4 values each.
fn random_problem(rng: &mut ChaCha8Rng, models: &[&str]) -> String {
    let model = models[rng.gen_range(0..models.len())];
    // Fields that no axis replaces keep the sample design's values.
    let mut fields = vec![
        "system.mass",
        "system.stiffness",
        "system.damping_ratio",
        "system.drive_velocity",
        "system.gravity",
        "friction.mu",
        "friction.static_ratio",
        "simulation.duration",
    ];
    // Either form of a pair may be swept; the problem then gives the other form's value as the swept one.
    let static_as_force = rng.gen_bool(0.3);
    if static_as_force {
        fields.retain(|f| *f != "friction.static_ratio");
        fields.push("friction.static_force");
    }
    let mut axes = Vec::new();
    for _ in 0..rng.gen_range(2..=4) {
        let field = fields.remove(rng.gen_range(0..fields.len()));
        let mut values: Vec<String> = Vec::new();
        for _ in 0..rng.gen_range(2..=4) {
            // An axis holds each value once (a repeat is refused).
            let v = format!("{:e}", value(field, rng));
            if !values.contains(&v) {
                values.push(v);
            }
        }
        axes.push(format!("{field} = [{}]", values.join(", ")));
    }
    let static_line = if static_as_force {
        "static_force = 1.4715"
    } else {
        "static_ratio = 1.5"
    };
    format!(
        "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.141\ndrive_velocity = 0.1\n\
         [friction]\n{model}\nmu = 0.1\n{static_line}\n[sweep]\n{}\n",
        axes.join("\n")
    )
}

/// The first point that fails the check every point got before the fast path.
fn first_invalid_point(sweep: &Sweep) -> Option<u64> {
    let mut values = vec![0.0; sweep.grid().axes().len()];
    (0..sweep.grid().len()).find(|&i| sweep.scenario_at(i, &mut values).validate_for_simulation().is_err())
}

#[test]
fn a_grid_is_valid_exactly_when_every_point_is() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let workers = Workers::new(Some(2)).unwrap();
    let (mut valid, mut invalid) = (0, 0);
    for case in 0..600 {
        let text = random_problem(&mut rng, &MODELS);
        let Ok(spec) = ProblemSpec::parse(&text, "random.toml", &[]) else {
            continue;
        };
        let Ok(sweep) = Sweep::from_spec(&spec) else { continue };
        let verdict = sweep.validate(0..sweep.grid().len(), &workers);
        match (first_invalid_point(&sweep), verdict) {
            (None, Ok(())) => valid += 1,
            (Some(first), Err(Error::SweepPoint { index, .. })) => {
                assert_eq!(index, first, "case {case}: the first bad point\n{text}");
                invalid += 1;
            }
            (first, verdict) => panic!("case {case}: first bad point {first:?}, but validate said {verdict:?}\n{text}"),
        }
    }
    // Both outcomes are exercised, many times.
    assert!(valid > 100 && invalid > 100, "{valid} valid, {invalid} invalid grids");
}

#[test]
fn rows_of_a_proven_grid_equal_the_rows_of_checked_points() {
    // Points of a grid proven valid are built without checks; each row must
    // equal the one computed by the checked route, point by point.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let workers = Workers::new(Some(2)).unwrap();
    let mut compared = 0;
    // The stiction model: the numerical engines' runs are slow for a test,
    // and the unchecked path serves them the same way.
    for _ in 0..300 {
        let text = random_problem(&mut rng, &MODELS[..1]);
        let Ok(spec) = ProblemSpec::parse(&text, "random.toml", &[]) else {
            continue;
        };
        let Ok(sweep) = Sweep::from_spec(&spec) else { continue };
        let points = sweep.grid().len();
        if sweep.validate(0..points, &workers).is_err() {
            continue;
        }
        let mut evaluated = Vec::new();
        let mut keep = |chunk: &stickslip::query::sweep::EvaluatedPoints| {
            evaluated.extend(chunk.iter().map(|(v, m)| (v.to_vec(), *m)));
            Ok(())
        };
        sweep.evaluate_points(0..points, &workers, &mut keep, &|_| {}).unwrap();
        assert_eq!(evaluated.len() as u64, points);
        let mut values = vec![0.0; sweep.grid().axes().len()];
        for (i, (point_values, metrics)) in evaluated.iter().enumerate() {
            let checked = sweep.scenario_at(i as u64, &mut values).metrics().unwrap();
            assert_eq!(point_values, &values, "point {i}\n{text}");
            assert_eq!(metrics, &checked, "point {i}\n{text}");
            compared += 1;
        }
    }
    assert!(compared > 1000, "{compared} points compared");
}

/// A sink that takes `room` bytes, then fails.
struct FailingSink {
    room: usize,
}

impl std::io::Write for FailingSink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if buf.len() > self.room {
            return Err(std::io::Error::other("disk full"));
        }
        self.room -= buf.len();
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_failing_sink_stops_the_workers_and_reports_the_error() {
    // The workers run ahead of the writer; when the writer fails they must
    // stop (a hang here would hold the test) and the error must be the sink's.
    let text = std::fs::read_to_string(crate::common::problem("seed-sweep.toml")).unwrap();
    // The paper's sweep, widened to many chunks.
    let spec = ProblemSpec::parse(
        &text,
        "seed-sweep.toml",
        &["sweep.system.drive_velocity={ from = 0.05, to = 0.5, steps = 400 }"
            .parse()
            .unwrap()],
    )
    .unwrap();
    let sweep = Sweep::from_spec(&spec).unwrap();
    assert!(sweep.grid().len() >= 90_000, "{} points", sweep.grid().len());
    let rows = stickslip::RowFormat::Csv.rows(&sweep);
    for threads in [1, 2] {
        let workers = Workers::new(Some(threads)).unwrap();
        let mut sink = FailingSink { room: 3 << 20 };
        let error = sweep
            .write_rows(0..sweep.grid().len(), &rows, &mut sink, &|_| {}, &workers)
            .unwrap_err();
        match &error {
            Error::Io { source, .. } => assert_eq!(source.to_string(), "disk full"),
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn an_invalid_point_found_while_writing_is_the_first_one() {
    // Called without validate, a grid whose corners fail is checked point by
    // point as it is evaluated: the error names the lowest bad index, however
    // the chunks were spread over the workers.
    let mut values: Vec<String> = (0..60_000).map(|i| format!("{}", 0.05 + i as f64 * 1e-6)).collect();
    values[41_000] = "-1.0".into();
    values[52_000] = "-2.0".into();
    let text = format!(
        "[system]\nmass = 1.0\nstiffness = 2.0\ndamping_ratio = 0.141\ndrive_velocity = 0.1\n\
         [friction]\nmu = 0.1\nstatic_ratio = 1.5\n[sweep]\nsystem.drive_velocity = [{}]\n",
        values.join(", ")
    );
    let sweep = Sweep::from_spec(&ProblemSpec::parse(&text, "bad.toml", &[]).unwrap()).unwrap();
    let rows = stickslip::RowFormat::Csv.rows(&sweep);
    for threads in [1, 2] {
        let workers = Workers::new(Some(threads)).unwrap();
        let mut out = Vec::new();
        match sweep.write_rows(0..60_000, &rows, &mut out, &|_| {}, &workers) {
            Err(Error::SweepPoint { index, parameters, .. }) => {
                assert_eq!(index, 41_000);
                assert_eq!(parameters, "system.drive_velocity = -1");
            }
            other => panic!("{other:?}"),
        }
        // Only whole rows of points before the bad one were written.
        let text = String::from_utf8(out).unwrap();
        assert!(text.lines().count() <= 41_000);
        assert!(text.is_empty() || text.ends_with('\n'));
    }
}

#[test]
fn the_paper_sweep_prints_the_rows_it_printed_before_the_fast_path() {
    // The golden file was written by the binary before the output path was
    // rewritten (commit 9ddbbfa): the same 12-digit text, byte for byte.
    let problem = crate::common::problem("seed-sweep.toml");
    let printed = crate::common::stickslip()
        .args(["sweep", problem.to_str().unwrap()])
        .assert()
        .success();
    let printed = String::from_utf8(printed.get_output().stdout.clone()).unwrap();
    crate::common::assert_golden("seed_sweep_csv", &printed);
}
