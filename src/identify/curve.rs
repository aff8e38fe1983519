//! Identification from a measured friction curve: the steady friction force at
//! constant sliding velocities, fitted by the static curve of the file's model.
//!
//! - **stiction**: Coulomb plus viscous, `F(v) = sgn(v) (F_c + σ_v |v|)`
//!   (`friction.kinetic_force`, `friction.viscous`). The stiction model itself
//!   has no viscous term, so `σ_v` is reported but not written into the
//!   identified problem; it is sliding damping, and `sliding_stability_margin`
//!   counts it (`c + σ_v`). `F_s` is the mean of the `breakaway_force` column
//!   when the file has one (`friction.static_force` is then fitted, as that mean,
//!   with its standard error), otherwise it is left as the problem gives it.
//! - **stribeck**: `F_c + (F_s − F_c) exp(−(|v|/v_s)^δ) + σ_v |v|`
//!   (`kinetic_force`, `static_force`, `stribeck_velocity`, `stribeck_exponent`,
//!   `viscous`).
//! - **lugre**: its steady curve `g(|v|) + σ2 |v|`, `g` with exponent 2
//!   (`kinetic_force`, `static_force`, `stribeck_velocity`, `sigma2`).
//!
//! The curve evaluated is the library's own (`Friction::sliding_magnitude` of the
//! design at the trial values), not a copy of its formula. The default fit is
//! every parameter of the model's curve; `identify.fit` may pick a subset.
//! Least squares by Levenberg–Marquardt (linear for stiction, where it converges
//! in a step), standard errors and correlations from the Jacobian and the
//! residual. Both signs of velocity are fitted together (the force carries the
//! velocity's sign); when both are present each side is fitted on its own too,
//! and both side fits are reported when some parameter differs between them
//! by more than their combined standard errors `√(σ₊² + σ₋²)` (one σ: a hint
//! to look at the sides, not a test of asymmetry).

use crate::error::{Error, InputError};
use crate::identify::answer::{metrics_or_note, statistics, FitStatus, Identification, SideFit, SignalResidual};
use crate::identify::parameters::Parameters;
use crate::model::friction::FrictionModel;
use crate::numerics::format::format_significant;
use crate::numerics::least_squares::{conditioning, covariance, jacobian, levenberg_marquardt, Residuals, Setup};
use crate::problem::measurement::FrictionCurve;
use crate::problem::spec::{IdentifySpec, ProblemSpec};

/// Above this condition number of the Jacobian (unit columns) a fitted
/// parameter counts as not determined by the curve.
const CONDITION_LIMIT: f64 = 1e8;

/// Two sides' values closer than this (relative) are the same to rounding,
/// whatever their standard errors (which vanish for a curve without noise).
const ROUNDING: f64 = 1e-9;

/// The parameters of a model's steady friction curve, in the default order.
pub fn curve_parameters(model: FrictionModel) -> &'static [&'static str] {
    match model {
        FrictionModel::Stiction => &["friction.kinetic_force", "friction.viscous"],
        FrictionModel::Stribeck => &[
            "friction.kinetic_force",
            "friction.static_force",
            "friction.stribeck_velocity",
            "friction.stribeck_exponent",
            "friction.viscous",
        ],
        FrictionModel::Lugre => &[
            "friction.kinetic_force",
            "friction.static_force",
            "friction.stribeck_velocity",
            "friction.sigma2",
        ],
    }
}

/// How the curve is evaluated at trial values.
enum Law<'a> {
    /// `F_c + σ_v |v|`, either fitted (its index) or fixed.
    Coulomb {
        kinetic: Result<usize, f64>,
        viscous: Result<usize, f64>,
    },
    /// The library's sliding curve of the design at the values.
    Design(&'a Parameters),
}

/// The curve's residuals `g(|v_i|) − F_i sgn(v_i)` over some of its points.
struct CurveResiduals<'a> {
    speed: Vec<f64>,
    magnitude: Vec<f64>,
    /// The normal force over the load the law's forces are given at, per point.
    load: Option<Vec<f64>>,
    law: &'a Law<'a>,
}

/// The sliding friction's magnitude at `speed` (m/s) with the law's forces scaled by
/// `load` (its viscous term `σ_v |v|` is not: it is not friction in proportion to the load).
pub(crate) fn loaded_magnitude(magnitude: f64, viscous: f64, speed: f64, load: f64) -> f64 {
    load * (magnitude - viscous * speed) + viscous * speed
}

impl CurveResiduals<'_> {
    fn load(&self, i: usize) -> f64 {
        self.load.as_ref().map_or(1.0, |l| l[i])
    }

    fn predicted(&self, p: &[f64]) -> Option<Vec<f64>> {
        match self.law {
            Law::Coulomb { kinetic, viscous } => {
                let value = |x: &Result<usize, f64>| match *x {
                    Ok(i) => p[i],
                    Err(v) => v,
                };
                let (fc, sv) = (value(kinetic), value(viscous));
                Some(
                    self.speed
                        .iter()
                        .enumerate()
                        .map(|(i, s)| self.load(i) * fc + sv * s)
                        .collect(),
                )
            }
            Law::Design(parameters) => {
                let friction = parameters.design_with(p).ok()?.friction();
                let out: Vec<f64> = self
                    .speed
                    .iter()
                    .enumerate()
                    .map(|(i, &s)| loaded_magnitude(friction.sliding_magnitude(s), friction.viscous(), s, self.load(i)))
                    .collect();
                out.iter().all(|x| x.is_finite()).then_some(out)
            }
        }
    }
}

impl Residuals for CurveResiduals<'_> {
    type Error = Error;
    fn residuals(&self, p: &[f64]) -> Result<Option<Vec<f64>>, Error> {
        Ok(self
            .predicted(p)
            .map(|g| g.iter().zip(&self.magnitude).map(|(g, f)| g - f).collect()))
    }
}

/// One least-squares fit and its statistics.
pub(crate) struct CurveFit {
    pub params: Vec<f64>,
    pub residuals: Vec<f64>,
    pub iterations: u64,
    pub converged: bool,
    pub standard_errors: Vec<(String, f64)>,
    pub correlation: Vec<Vec<f64>>,
    /// Why the parameters are not determined, if they are not.
    pub undetermined: Option<String>,
}

fn fit(problem: &CurveResiduals, setup: &Setup, paths: &[String]) -> Result<CurveFit, Error> {
    least_squares_fit(problem, setup, paths, "the curve")
}

/// A least-squares fit of `problem` from `setup` over `paths` with its statistics;
/// `subject` (`the curve`) names the data in the reason it is not determined.
pub(crate) fn least_squares_fit<R: Residuals<Error = Error>>(
    problem: &R,
    setup: &Setup,
    paths: &[String],
    subject: &str,
) -> Result<CurveFit, Error> {
    let end = levenberg_marquardt(problem, setup)?;
    let j = jacobian(problem, &end.params, &end.residuals, setup, true)?;
    let mut undetermined = None;
    let (mut standard_errors, mut correlation) = (Vec::new(), Vec::new());
    match &j {
        Some(j) => {
            let c = conditioning(j);
            let cov = covariance(j, &end.residuals);
            if c.condition.is_nan() || c.condition > CONDITION_LIMIT || cov.is_none() {
                let weak: Vec<&str> = paths
                    .iter()
                    .zip(&c.weakest)
                    .filter(|(_, w)| w.abs() > 0.3)
                    .map(|(p, _)| p.as_str())
                    .collect();
                undetermined = Some(format!(
                    "{subject} does not determine {} (condition number of the Jacobian {}): \
                     measure at velocities where they change the friction (near the Stribeck velocity), or fit fewer parameters",
                    if weak.is_empty() { paths.join(", ") } else { weak.join(", ") },
                    format_significant(c.condition, 3)
                ));
            }
            if let Some(cov) = cov {
                (standard_errors, correlation) = statistics(paths, &cov);
            }
        }
        None => undetermined = Some("no derivative of the curve at the fitted values".into()),
    }
    Ok(CurveFit {
        params: end.params,
        residuals: end.residuals,
        iterations: end.iterations,
        converged: end.converged,
        standard_errors,
        correlation,
        undetermined,
    })
}

/// The fit of Coulomb plus viscous friction over `paths` (its kinetic force, its
/// viscous term or both): from `kinetic` and no viscous friction, neither below 0, on
/// the scales of `kinetic` and of `kinetic` over the fastest speed.
fn coulomb_setup(paths: &[String], kinetic: f64, max_speed: f64, max_iterations: u64) -> Setup {
    let each = |p: &String| match p.as_str() {
        "friction.kinetic_force" => (kinetic, 0.0, kinetic),
        _ => (0.0, 0.0, kinetic / max_speed),
    };
    Setup {
        start: paths.iter().map(|p| each(p).0).collect(),
        lower: paths.iter().map(|p| each(p).1).collect(),
        upper: vec![f64::INFINITY; paths.len()],
        scale: paths.iter().map(|p| each(p).2).collect(),
        max_iterations,
    }
}

/// Standard errors of the Stribeck drop `F_s − F_c` below which the drop counts as shown.
const SIGNIFICANT_DROP: f64 = 2.0;

/// Why the shape of a Stribeck drop (`v_s`, `δ`) is not determined, if it is not: a
/// shape parameter whose standard error exceeds its value, or a curve whose fitted drop `F_s − F_c` is within [`SIGNIFICANT_DROP`] standard errors
/// of 0 shows no drop, and a drop of nothing has no shape (it gave `v_s = 4e-19 ± 1.65`
/// and `δ = 0.0013 ± 2040` as converged). The simpler law the curve does support,
/// Coulomb plus viscous, is fitted and named in the reason.
fn undetermined_drop(
    whole: &CurveFit,
    paths: &[String],
    all: &CurveResiduals,
    max_iterations: u64,
) -> Result<Option<String>, Error> {
    let at = |name: &str| paths.iter().position(|p| p == name);
    let shape: Vec<&str> = ["friction.stribeck_velocity", "friction.stribeck_exponent"]
        .into_iter()
        .filter(|p| at(p).is_some())
        .collect();
    let (Some(s), Some(c)) = (at("friction.static_force"), at("friction.kinetic_force")) else {
        return Ok(None);
    };
    if shape.is_empty() || whole.standard_errors.len() != paths.len() {
        return Ok(None);
    }
    let (sd_s, sd_c) = (whole.standard_errors[s].1, whole.standard_errors[c].1);
    let variance = sd_s * sd_s + sd_c * sd_c - 2.0 * whole.correlation[s][c] * sd_s * sd_c;
    let (drop, sd) = (whole.params[s] - whole.params[c], variance.max(0.0).sqrt());
    let n = |x: f64| format_significant(x, 3);
    if drop > SIGNIFICANT_DROP * sd && sd.is_finite() {
        // A drop is shown; a shape whose standard error exceeds its value is not (not even its size).
        let unknown: Vec<String> = shape
            .iter()
            .filter_map(|p| at(p))
            .filter(|&i| whole.standard_errors[i].1 >= whole.params[i].abs() || whole.standard_errors[i].1.is_nan())
            .map(|i| {
                format!(
                    "{} = {} ± {}",
                    paths[i],
                    n(whole.params[i]),
                    n(whole.standard_errors[i].1)
                )
            })
            .collect();
        if !unknown.is_empty() {
            return Ok(Some(format!(
                "the curve does not determine the shape of its Stribeck drop: {} (a standard error above the value: not \
                 even its size is known); measure at velocities around the drop, or fix them in the problem file",
                unknown.join(", ")
            )));
        }
        return Ok(None);
    }
    let coulomb_paths = ["friction.kinetic_force".to_string(), "friction.viscous".to_string()];
    let law = Law::Coulomb {
        kinetic: Ok(0),
        viscous: Ok(1),
    };
    let speed = &all.speed;
    let coulomb = CurveResiduals {
        speed: speed.clone(),
        magnitude: all.magnitude.clone(),
        load: all.load.clone(),
        law: &law,
    };
    let max_speed = speed.iter().fold(0.0f64, |m, v| m.max(*v)).max(f64::MIN_POSITIVE);
    let level = whole.params[c].abs().max(f64::MIN_POSITIVE);
    let setup = coulomb_setup(&coulomb_paths, level, max_speed, max_iterations);
    let simpler = fit(&coulomb, &setup, &coulomb_paths)?;
    let value = |i: usize| match simpler.standard_errors.get(i) {
        Some((_, e)) => format!("{} ± {}", n(simpler.params[i]), n(*e)),
        None => n(simpler.params[i]),
    };
    Ok(Some(format!(
        "the curve shows no Stribeck drop: F_s − F_c = {} ± {} N is within {SIGNIFICANT_DROP} standard errors of 0, so \
         its shape ({}) is not determined; the curve is Coulomb plus viscous friction, F_c = {} N and σ_v = {} N·s/m \
         (friction.model = \"stiction\" with friction.kinetic_force, and the viscous term as sliding damping)",
        n(drop),
        n(sd),
        shape.join(", "),
        value(0),
        value(1),
    )))
}

/// The fitted paths: `identify.fit` checked against the model's curve, or all of them.
fn fitted_paths(spec: &ProblemSpec, model: FrictionModel, has_breakaway: bool) -> Result<Vec<String>, InputError> {
    let allowed = curve_parameters(model);
    let extra: &[&str] = if model == FrictionModel::Stiction && has_breakaway {
        &["friction.static_force"]
    } else {
        &[]
    };
    let Some(paths) = spec.identify.as_ref().and_then(|i| i.fit.clone()) else {
        return Ok(allowed.iter().chain(extra).map(|p| p.to_string()).collect());
    };
    for (i, path) in paths.iter().enumerate() {
        if !(allowed.contains(&path.as_str()) || extra.contains(&path.as_str())) {
            let mut names: Vec<&str> = allowed.to_vec();
            names.extend(extra);
            let note = if model == FrictionModel::Stiction && path == "friction.static_force" {
                " (friction.static_force only with a measurement.breakaway_force column)"
            } else {
                ""
            };
            return Err(InputError::new(
                format!("identify.fit[{i}]"),
                path,
                format!(
                    "a parameter of the {} friction curve: one of {}{note}",
                    model.name(),
                    names.join(", ")
                ),
            ));
        }
    }
    Ok(paths)
}

/// Check the curve's points: no zero velocity, friction against the motion on
/// each side, enough points on each side present.
fn check_points(curve: &FrictionCurve, fitted: usize) -> Result<(), InputError> {
    let zero = curve.velocity.iter().filter(|v| **v == 0.0).count();
    if zero == curve.velocity.len() {
        return Err(InputError::new(
            "measurement.velocity",
            format!("0 at all {} points", zero),
            "sliding velocities ≠ 0 (m/s): a friction curve is the friction of steady sliding",
        ));
    }
    if zero > 0 {
        return Err(InputError::new(
            "measurement.velocity",
            format!("0 at {zero} of {} points", curve.velocity.len()),
            "sliding velocities ≠ 0 (m/s): at v = 0 the friction is static, not a point of the sliding curve \
             (give break-away forces as measurement.breakaway_force)",
        ));
    }
    let need = fitted + 1;
    for (name, sign) in [("positive", 1.0), ("negative", -1.0)] {
        let side: Vec<f64> = curve
            .velocity
            .iter()
            .zip(&curve.friction_force)
            .filter(|(v, _)| v.signum() == sign)
            .map(|(_, f)| f * sign)
            .collect();
        if side.is_empty() {
            continue;
        }
        if side.len() < need {
            return Err(InputError::new(
                "measurement.velocity",
                format!("{} {name} velocities", side.len()),
                format!(
                    "no {name} velocities or at least {need} of them: each side of the curve is fitted on its own too, \
                     with {fitted} parameters"
                ),
            ));
        }
        if side.iter().all(|f| *f <= 0.0) {
            return Err(InputError::new(
                "measurement.friction_force",
                format!("≤ 0 at every {name} velocity"),
                "the friction force with the sign of the velocity (friction opposes the sliding: > 0 where v > 0, < 0 where v < 0)",
            ));
        }
    }
    Ok(())
}

/// Fit the friction curve of `spec`'s model to `curve`.
pub(crate) fn identify_curve(spec: &ProblemSpec, curve: &FrictionCurve) -> Result<Identification, Error> {
    let model = spec.friction.model.unwrap_or_default();
    let breakaway = breakaway_forces(curve)?;
    let paths = fitted_paths(spec, model, breakaway.is_some())?;
    let curve_paths: Vec<String> = paths
        .iter()
        .filter(|p| !(model == FrictionModel::Stiction && p.as_str() == "friction.static_force"))
        .cloned()
        .collect();
    check_points(curve, curve_paths.len())?;

    let design_paths = design_paths(model, &paths);
    let parameters = design_parameters(spec, &design_paths)?;
    let max_iterations = u64::from(spec.identify.as_ref().and_then(|i| i.max_iterations).unwrap_or(100));
    let file_fc = parameters.design_with(parameters.start())?.friction().kinetic_force();
    let max_speed = curve.velocity.iter().fold(0.0f64, |m, v| m.max(v.abs()));

    let (law, setup) = law_and_setup(model, &curve_paths, &parameters, file_fc, max_speed, max_iterations);
    let all = residuals_over(curve, &law, &|_| true);
    let mut whole = fit(&all, &setup, &curve_paths)?;
    if whole.undetermined.is_none() {
        whole.undetermined = undetermined_drop(&whole, &curve_paths, &all, max_iterations)?;
    }
    let sides = differing_sides(curve, &law, &whole, &setup, &curve_paths)?;

    // The fitted values, with F_s of a stiction curve from the break-away forces.
    let mut bound_notes = Vec::new();
    let mut values = FittedValues {
        parameters: curve_paths.iter().cloned().zip(whole.params.iter().copied()).collect(),
        standard_errors: whole.standard_errors.clone(),
        correlation: whole.correlation.clone(),
    };
    let fitted_fc = values.of("friction.kinetic_force").unwrap_or(file_fc);
    if model == FrictionModel::Stiction && paths.iter().any(|p| p == "friction.static_force") {
        values.push_static_force(breakaway.unwrap_or_default(), fitted_fc)?;
        // `identify.bounds` hold for the break-aways' mean too: outside them it is
        // held at the bound, without a standard error.
        if let Some(j) = parameters.index("friction.static_force") {
            let (lo, hi) = (parameters.lower()[j], parameters.upper()[j]);
            if let Some(k) = values.parameters.iter().position(|(p, _)| p == "friction.static_force") {
                let mean = values.parameters[k].1;
                if mean < lo || mean > hi {
                    values.parameters[k].1 = mean.clamp(lo, hi);
                    values.standard_errors.retain(|(p, _)| p != "friction.static_force");
                    if values.correlation.len() > values.standard_errors.len() {
                        values.correlation.pop();
                        values.correlation.iter_mut().for_each(|row| {
                            row.pop();
                        });
                    }
                    bound_notes.push(format!(
                        "friction.static_force held at its bound {} (the break-aways' mean is {})",
                        format_significant(mean.clamp(lo, hi), 6),
                        format_significant(mean, 6)
                    ));
                }
            }
        }
    }
    let mut notes = friction_notes(spec, model, breakaway, &values);
    notes.append(&mut bound_notes);
    let viscous = values.of("friction.viscous");
    let design_values: Vec<f64> = if !design_paths.is_empty() {
        design_paths.iter().map(|p| values.of(p).unwrap_or(f64::NAN)).collect()
    } else {
        vec![file_fc]
    };
    // Values no design has (F_c = 0 at its bound) are the fit's answer all the same:
    // not identifiable, with the problem at its starting values.
    if let Err(e) = parameters.design_with(&design_values) {
        if whole.undetermined.is_none() {
            whole.undetermined = Some(format!(
                "the best fit reaches values no design has ({e}): the curve does not determine them"
            ));
        }
    }
    let at_values = if whole.undetermined.is_some() && parameters.design_with(&design_values).is_err() {
        parameters.start().to_vec()
    } else {
        design_values
    };
    let identified = parameters.problem_with(&at_values)?;
    let design = parameters.design_with(&at_values)?;
    let stiction_viscous = if model == FrictionModel::Stiction {
        viscous.unwrap_or(0.0)
    } else {
        0.0
    };
    let sliding_stability_margin = design.sliding_stability_margin() + stiction_viscous;

    let status = if let Some(why) = &whole.undetermined {
        notes.insert(0, why.clone());
        FitStatus::NotIdentifiable
    } else if whole.converged {
        FitStatus::Converged
    } else {
        FitStatus::MaxIterations
    };
    let (metrics, velocity_margin) = if status == FitStatus::NotIdentifiable {
        (None, None)
    } else {
        metrics_or_note(&identified, &mut notes)?
    };
    let n = whole.residuals.len() as f64;
    let rms = (whole.residuals.iter().map(|r| r * r).sum::<f64>() / n).sqrt();
    Ok(Identification {
        kind: "curve",
        status,
        reason: (!notes.is_empty()).then(|| notes.join("; ")),
        parameters: values.parameters,
        standard_errors: values.standard_errors,
        correlation: values.correlation,
        rms_residual: vec![SignalResidual {
            signal: "friction_force".into(),
            rms,
            unit: "N",
        }],
        time_offset: None,
        initial_spring_force: None,
        cycles_used: None,
        iterations: whole.iterations,
        // A curve not determined may have no finite slope at the drive velocity.
        sliding_stability_margin: Some(sliding_stability_margin).filter(|m| m.is_finite()),
        sides,
        identified,
        metrics,
        velocity_margin,
        delimiter: None,
        quality: None,
    })
}

/// How the curve is evaluated and where its fit starts: Coulomb plus viscous
/// friction for stiction (from the file's F_c), else the design's sliding curve
/// from the problem's values within their bounds.
fn law_and_setup<'a>(
    model: FrictionModel,
    curve_paths: &[String],
    parameters: &'a Parameters,
    file_fc: f64,
    max_speed: f64,
    max_iterations: u64,
) -> (Law<'a>, Setup) {
    if model == FrictionModel::Stiction {
        let index = |name: &str| curve_paths.iter().position(|p| p == name);
        let law = Law::Coulomb {
            kinetic: index("friction.kinetic_force").ok_or(file_fc),
            viscous: index("friction.viscous").ok_or(0.0),
        };
        let mut setup = coulomb_setup(curve_paths, file_fc, max_speed, max_iterations);
        // `identify.bounds` of the kinetic force hold for the Coulomb law too.
        if let (Some(i), Some(j)) = (
            index("friction.kinetic_force"),
            parameters.index("friction.kinetic_force"),
        ) {
            setup.lower[i] = setup.lower[i].max(parameters.lower()[j]);
            setup.upper[i] = setup.upper[i].min(parameters.upper()[j]);
            setup.start[i] = setup.start[i].clamp(setup.lower[i], setup.upper[i]);
        }
        return (law, setup);
    }
    let setup = Setup {
        start: parameters.start().to_vec(),
        lower: parameters.lower().to_vec(),
        upper: parameters.upper().to_vec(),
        scale: parameters.scale().to_vec(),
        max_iterations,
    };
    (Law::Design(parameters), setup)
}

/// The parameters set in the identified problem: for stiction, F_c (and F_s
/// from the break-away forces); otherwise every fitted one.
fn design_paths(model: FrictionModel, paths: &[String]) -> Vec<String> {
    paths
        .iter()
        .filter(|p| !(model == FrictionModel::Stiction && p.as_str() == "friction.viscous"))
        .cloned()
        .collect()
}

/// The identified problem's parameters over `design_paths`; over F_c alone (kept
/// at the file's value) when there are none.
fn design_parameters(spec: &ProblemSpec, design_paths: &[String]) -> Result<Parameters, Error> {
    let mut design_spec = spec.clone();
    design_spec.identify = Some(IdentifySpec {
        fit: Some(if design_paths.is_empty() {
            vec!["friction.kinetic_force".into()]
        } else {
            design_paths.to_vec()
        }),
        ..spec.identify.clone().unwrap_or_default()
    });
    Ok(Parameters::of(&design_spec, &[])?)
}

/// The notes on where the friction's values come from: F_s of a stiction curve (the
/// break-away forces or the file), break-away forces another model does not use,
/// and a fitted viscous term the stiction model cannot hold.
fn friction_notes(
    spec: &ProblemSpec,
    model: FrictionModel,
    breakaway: Option<&[f64]>,
    values: &FittedValues,
) -> Vec<String> {
    let mut notes = Vec::new();
    if model == FrictionModel::Stiction {
        notes.push(match breakaway {
            Some(forces) if values.of("friction.static_force").is_some() => format!(
                "friction.static_force is the mean magnitude of {} break-away forces",
                forces.len()
            ),
            _ if spec.friction.static_ratio.is_some() => {
                "friction.static_force: static_ratio left as in the file (no break-away forces measured)".to_string()
            }
            _ => "friction.static_force: left as in the file (no break-away forces measured)".to_string(),
        });
    }
    if model != FrictionModel::Stiction && breakaway.is_some() {
        notes.push(format!(
            "measurement.breakaway_force is not used for the {} model: its F_s is the curve's limit at v → 0",
            model.name()
        ));
    }
    if let (FrictionModel::Stiction, Some(sv)) = (model, values.of("friction.viscous")) {
        notes.push(format!(
            "the stiction model has no viscous term: friction.viscous = {} N·s/m is not written into the identified \
             problem; it damps sliding like a damper to ground and counts in sliding_stability_margin",
            format_significant(sv, 6)
        ));
    }
    notes
}

/// The curve's break-away forces, if it has a column of them: an error for an empty
/// column or a force of 0 (whose sign, and so whose side, is unknown).
fn breakaway_forces(curve: &FrictionCurve) -> Result<Option<&[f64]>, InputError> {
    match &curve.breakaway_force {
        Some(values) if values.is_empty() => Err(InputError::new(
            "measurement.breakaway_force",
            "an empty column",
            "a column with at least one break-away force (N)",
        )),
        Some(values) => match values.iter().find(|f| **f == 0.0) {
            Some(bad) => Err(InputError::new(
                "measurement.breakaway_force",
                format_significant(*bad, 6),
                "break-away forces ≠ 0 (N); their magnitudes are averaged",
            )),
            None => Ok(Some(values.as_slice())),
        },
        None => Ok(None),
    }
}

/// The residuals of `law` over the curve's points whose velocity `keep` accepts.
fn residuals_over<'a>(curve: &FrictionCurve, law: &'a Law<'a>, keep: &dyn Fn(f64) -> bool) -> CurveResiduals<'a> {
    CurveResiduals {
        load: curve.load.as_ref().map(|load| {
            curve
                .velocity
                .iter()
                .zip(load)
                .filter(|(v, _)| keep(**v))
                .map(|(_, n)| *n)
                .collect()
        }),
        speed: curve.velocity.iter().filter(|v| keep(**v)).map(|v| v.abs()).collect(),
        magnitude: curve
            .velocity
            .iter()
            .zip(&curve.friction_force)
            .filter(|(v, _)| keep(**v))
            .map(|(v, f)| f * v.signum())
            .collect(),
        law,
    }
}

/// Each side of a curve measured in both directions fitted on its own from the whole
/// fit; both when some parameter differs between them by more than their combined
/// standard error (and more than rounding), none otherwise.
fn differing_sides(
    curve: &FrictionCurve,
    law: &Law,
    whole: &CurveFit,
    setup: &Setup,
    paths: &[String],
) -> Result<Vec<SideFit>, Error> {
    let present = |sign: f64| curve.velocity.iter().any(|v| v.signum() == sign);
    if !(present(1.0) && present(-1.0)) {
        return Ok(Vec::new());
    }
    let side_setup = Setup {
        start: whole.params.clone(),
        ..setup.clone()
    };
    let mut fits = Vec::new();
    for (name, sign) in [("positive", 1.0), ("negative", -1.0)] {
        let problem = residuals_over(curve, law, &move |v: f64| v.signum() == sign);
        let points = problem.speed.len();
        fits.push((name, points, fit(&problem, &side_setup, paths)?));
    }
    let differ = (0..paths.len()).any(|i| {
        let (a, b) = (&fits[0].2, &fits[1].2);
        let se = |f: &CurveFit| f.standard_errors.get(i).map(|e| e.1).filter(|e| e.is_finite());
        match (se(a), se(b), a.undetermined.is_none() && b.undetermined.is_none()) {
            (Some(sa), Some(sb), true) => {
                let difference = (a.params[i] - b.params[i]).abs();
                difference > (sa * sa + sb * sb).sqrt()
                    && difference > ROUNDING * a.params[i].abs().max(b.params[i].abs())
            }
            _ => false,
        }
    });
    if !differ {
        return Ok(Vec::new());
    }
    Ok(fits
        .into_iter()
        .map(|(side, points, f)| SideFit {
            side,
            points,
            parameters: paths.iter().cloned().zip(f.params.iter().copied()).collect(),
            standard_errors: f.standard_errors,
        })
        .collect())
}

/// The identified values with their statistics, in the answer's order.
struct FittedValues {
    parameters: Vec<(String, f64)>,
    standard_errors: Vec<(String, f64)>,
    correlation: Vec<Vec<f64>>,
}

impl FittedValues {
    fn of(&self, path: &str) -> Option<f64> {
        self.parameters.iter().find(|(p, _)| p == path).map(|(_, v)| *v)
    }

    /// `friction.static_force` of a stiction curve as the mean magnitude of the
    /// break-away `forces`, with its standard error and no correlation with the
    /// curve's parameters; an error when the mean is below the fitted kinetic force.
    fn push_static_force(&mut self, forces: &[f64], fitted_fc: f64) -> Result<(), InputError> {
        let n = forces.len() as f64;
        let mean = forces.iter().map(|f| f.abs()).sum::<f64>() / n;
        let sd = if forces.len() > 1 {
            (forces.iter().map(|f| (f.abs() - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() / n.sqrt()
        } else {
            f64::NAN
        };
        if mean < fitted_fc {
            return Err(InputError::new(
                "measurement.breakaway_force",
                format!("a mean of {} N", format_significant(mean, 6)),
                format!(
                    "break-away forces whose mean is ≥ the kinetic force fitted from the curve, {} N",
                    format_significant(fitted_fc, 6)
                ),
            ));
        }
        self.parameters.push(("friction.static_force".into(), mean));
        if !self.standard_errors.is_empty() {
            self.standard_errors.push(("friction.static_force".into(), sd));
            for row in &mut self.correlation {
                row.push(0.0);
            }
            let mut last = vec![0.0; self.parameters.len()];
            last[self.parameters.len() - 1] = 1.0;
            self.correlation.push(last);
        }
        Ok(())
    }
}
