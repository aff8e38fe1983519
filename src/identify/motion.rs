//! Identification from a friction record: the measured friction force beside the
//! sliding body's measured motion, with the friction model run along that motion.
//!
//! - **Velocity.** Measured, or the derivative of the measured position: at each
//!   sample the slope of the least-squares line through `measurement.velocity_window`
//!   samples centred on it ([`slope_over_window`]; 3 is central differences, more
//!   smooths). Only differences of positions enter, so no position offset is removed
//!   or fitted.
//! - **Load.** With a `normal_force` column the law's forces `F_c`, `F_s`, given at
//!   the file's load `m g` (so `friction.mu` is the kinetic friction coefficient),
//!   scale with `N(t)/(m g)` at each sample; viscous terms do not.
//! - **Laws with true sticking** (stiction, Stribeck). A stuck body's friction is
//!   whatever holds it, up to `F_s`, so only the sliding samples (`|v|` above the
//!   stuck velocity, stated) are fitted, as a friction curve is ([`super::curve`]):
//!   the same laws, the same bounds. Stiction's `F_s` is the mean `|F|` at the
//!   break-aways (the last stuck sample before each slide, per unit load). The stuck
//!   samples are then checked against `±F_s` and counted.
//! - **LuGre.** The bristle state integrated along the measured velocity
//!   ([`crate::model::friction::Friction::force_along`]) and every sample fitted,
//!   pre-sliding and hysteresis loops included, by Levenberg–Marquardt within the
//!   parameters' bounds, with standard errors from the Jacobian.
//! - **Checked by a second route.** The identified problem is re-read and its force
//!   along the record recomputed; its rms residual is held against the record's own
//!   noise (its second differences, no model) as a time record's is: above 1.25
//!   times it (and 0.1 % of the force's range) the answer is `poor_fit`, with its R².
//! - **Quality** ([`FitQuality`]), on the sliding samples, where every model predicts
//!   one force: R², AIC, BIC and the residual's lag-1 autocorrelation.

use crate::error::{Error, InputError};
use crate::identify::answer::{metrics_or_note, FitQuality, FitStatus, Identification, SignalResidual};
use crate::identify::curve::{curve_parameters, identify_curve, least_squares_fit, loaded_magnitude};
use crate::identify::parameters::Parameters;
use crate::identify::record::{
    noise_of_second_differences, window_range, FittedRecord, FittedSignal, MAX_CONDITION, RESIDUAL_FLOOR,
    RESIDUAL_TO_NOISE,
};
use crate::model::friction::FrictionModel;
use crate::model::units::Units;
use crate::numerics::differentiate::slope_over_window;
use crate::numerics::format::format_significant;
use crate::numerics::least_squares::{Residuals, Setup};
use crate::problem::measurement::{FrictionCurve, FrictionRecord, MeasuredMotion};
use crate::problem::spec::ProblemSpec;

/// The default stuck velocity as a fraction of the record's 99th-percentile speed.
const STUCK_FRACTION: f64 = 0.1;

/// Most samples at rest at the record's start that its starting force is the mean of.
const START_SAMPLES: usize = 50;

/// Fewest sliding samples a friction record must have.
const MIN_SLIDING: usize = 20;

/// A friction record made ready to fit: velocities, loads, the stuck split.
pub(crate) struct Prepared {
    pub time: Vec<f64>,
    pub velocity: Vec<f64>,
    pub force: Vec<f64>,
    /// `N(t)/(m g)` per sample, with a normal force column.
    pub load: Option<Vec<f64>>,
    /// The load `m g` (N) the law's forces are given at, with a normal force column.
    pub weight: Option<f64>,
    /// `|v|` at most this is stuck (m/s).
    pub stuck_velocity: f64,
    /// Indices of the sliding samples, in time order.
    pub sliding: Vec<usize>,
    /// The force's noise level (N), from its second differences.
    pub noise: f64,
    /// The force the bristles carry at the start: the mean over the record's first
    /// stuck samples (at most [`START_SAMPLES`]), else its first sample.
    pub initial_force: f64,
    /// How the velocity and the stuck split were taken, for the answer.
    pub notes: Vec<String>,
}

impl Prepared {
    fn load(&self, i: usize) -> f64 {
        self.load.as_ref().map_or(1.0, |l| l[i])
    }
}

fn percentile_of_speed(velocity: &[f64], q: f64) -> f64 {
    let mut speed: Vec<f64> = velocity.iter().map(|v| v.abs()).collect();
    let k = ((speed.len() as f64 - 1.0) * q).round() as usize;
    *speed.select_nth_unstable_by(k, f64::total_cmp).1
}

/// The record's velocity, loads and stuck split, with what was done said.
pub(crate) fn prepare(spec: &ProblemSpec, record: &FrictionRecord) -> Result<Prepared, Error> {
    let n = |x: f64| format_significant(x, 3);
    let mut notes = Vec::new();
    let (first, last) = window_range(&record.time, spec, &record.file)?;
    let velocity = match &record.motion {
        MeasuredMotion::Velocity(v) => v.clone(),
        MeasuredMotion::Position(x) => {
            notes.push(match record.velocity_window {
                3 => "velocity from the position by central differences (the slope of the least-squares line \
                      through 3 samples; measurement.velocity_window smooths); only position differences enter, \
                      so no offset is removed or fitted"
                    .to_string(),
                w => format!(
                    "velocity from the position as the slope of the least-squares line through {w} samples centred \
                     on each (measurement.velocity_window); only position differences enter, so no offset is \
                     removed or fitted"
                ),
            });
            slope_over_window(&record.time, x, record.velocity_window)
        }
    };
    let velocity = velocity[first..last].to_vec();
    if first > 0 || last < record.time.len() {
        notes.push(format!(
            "samples {} to {} of {} (identify.window, t = {} to {} s)",
            first + 1,
            last,
            record.time.len(),
            format_significant(record.time[first], 6),
            format_significant(record.time[last - 1], 6)
        ));
    }
    let mut weight = None;
    let load = match &record.normal_force {
        None => None,
        Some(normal) => {
            if spec.units() == Units::Rotary {
                return Err(InputError::new(
                    "measurement.normal_force",
                    "given",
                    "absent in a rotary file: a friction torque is not a coefficient times a normal force",
                )
                .into());
            }
            if let Some(i) = (first..last).find(|&i| normal[i] <= 0.0) {
                return Err(record.bad_sample(
                    i,
                    "normal_force",
                    normal[i],
                    "a normal force > 0 (after measurement.scale.normal_force), as the friction is in proportion to \
                     it: a record that starts or ends unloaded is fitted over the loaded part (identify.window)",
                ));
            }
            let design = spec.scenario().design.validate()?;
            let mg = design.mass() * design.gravity();
            weight = Some(mg);
            notes.push(format!(
                "the friction law's forces are at the file's load m g = {} N and scale with the measured normal force \
                 over it",
                n(mg)
            ));
            Some(normal[first..last].iter().map(|x| x / mg).collect())
        }
    };
    if let MeasuredMotion::Position(_) = record.motion {
        if record.velocity_window > record.time.len() {
            return Err(InputError::new(
                "measurement.velocity_window",
                record.velocity_window,
                format!("at most the record's {} samples", record.time.len()),
            )
            .into());
        }
    }
    let fastest = percentile_of_speed(&velocity, 0.99);
    if fastest == 0.0 {
        return Err(Error::Measurement {
            origin: record.file.display().to_string(),
            message: "the body does not move in the record (its velocity is 0 at nearly every sample): there is no \
                      sliding friction to fit"
                .into(),
        });
    }
    let stuck_velocity = match record.stuck_velocity {
        Some(v) => v,
        None => STUCK_FRACTION * fastest,
    };
    let sliding: Vec<usize> = (0..velocity.len())
        .filter(|&i| velocity[i].abs() > stuck_velocity)
        .collect();
    notes.push(format!(
        "stuck: |v| ≤ {} m/s ({}), {} of {} samples; sliding: the other {}",
        n(stuck_velocity),
        if record.stuck_velocity.is_some() {
            "measurement.stuck_velocity".to_string()
        } else {
            format!(
                "a tenth of the 99th-percentile speed {} m/s; measurement.stuck_velocity sets it",
                n(fastest)
            )
        },
        velocity.len() - sliding.len(),
        velocity.len(),
        sliding.len()
    ));
    if sliding.len() < MIN_SLIDING {
        return Err(Error::Measurement {
            origin: record.file.display().to_string(),
            message: format!(
                "{} samples slide faster than the stuck velocity {} m/s: a friction record needs at least \
                 {MIN_SLIDING} sliding samples (is the velocity or position column, or its scale, right?)",
                sliding.len(),
                n(stuck_velocity)
            ),
        });
    }
    for (key, factor) in &record.scaled {
        notes.push(format!("{key} multiplied by {}", format_significant(*factor, 6)));
    }
    let force = record.friction_force[first..last].to_vec();
    // The noise is seen while sliding: a stuck body's force can hold still to the
    // sensor's last digit, which is no measure of its noise.
    let second_differences = sliding
        .windows(3)
        .filter(|w| w[2] == w[0] + 2)
        .map(|w| force[w[0]] - 2.0 * force[w[1]] + force[w[2]])
        .collect();
    let noise = noise_of_second_differences(second_differences);
    let at_rest = velocity
        .iter()
        .take(START_SAMPLES)
        .take_while(|v| v.abs() <= stuck_velocity)
        .count()
        .max(1);
    let initial_force = force[..at_rest].iter().sum::<f64>() / at_rest as f64;
    Ok(Prepared {
        noise,
        initial_force,
        time: record.time[first..last].to_vec(),
        velocity,
        force,
        load,
        weight,
        stuck_velocity,
        sliding,
        notes,
    })
}

/// Identify the friction of `spec`'s model from `record`.
pub(crate) fn identify_friction_record(spec: &ProblemSpec, record: &FrictionRecord) -> Result<Identification, Error> {
    fit_model(spec, record, &prepare(spec, record)?)
}

/// The fit of `spec`'s friction model to the prepared record, with its quality and
/// its check against the record's noise.
pub(crate) fn fit_model(spec: &ProblemSpec, record: &FrictionRecord, data: &Prepared) -> Result<Identification, Error> {
    let model = spec.friction.model.unwrap_or_default();
    let mut answer = match model {
        FrictionModel::Lugre => fit_lugre(spec, data)?,
        _ => fit_sliding(spec, record, data)?,
    };
    answer.kind = "friction_record";
    let mut notes = data.notes.clone();
    if answer.status == FitStatus::NotIdentifiable {
        // Errors and correlations of parameters the record does not determine mean nothing.
        (answer.standard_errors, answer.correlation) = (Vec::new(), Vec::new());
        notes.insert(0, answer.reason.take().unwrap_or_default());
        answer.reason = Some(notes.join("; "));
        return Ok(answer);
    }
    let fitted = fitted_force(&answer, data)?;
    let quality = FitQuality::of(&data.force, &fitted, &data.sliding, answer.parameters.len(), data.noise);
    if model == FrictionModel::Lugre {
        notes.push(format!(
            "all {} samples fitted (the bristle state carries the stuck ones); the comparison's figures are over \
             the {} sliding ones",
            data.force.len(),
            data.sliding.len()
        ));
    } else {
        notes.push(stuck_check(&answer, data)?);
    }
    // The fit's own residual: all samples for LuGre, the sliding ones for the others.
    let fitted_at: Vec<usize> = match model {
        FrictionModel::Lugre => (0..data.force.len()).collect(),
        _ => data.sliding.clone(),
    };
    let own = FitQuality::of(&data.force, &fitted, &fitted_at, answer.parameters.len(), data.noise);
    answer.rms_residual = vec![SignalResidual {
        signal: "friction_force".into(),
        rms: own.rms,
        unit: "N",
    }];
    let (lo, hi) = fitted_at.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &i| {
        (a.min(data.force[i]), b.max(data.force[i]))
    });
    let allowed = (RESIDUAL_TO_NOISE * data.noise).max(RESIDUAL_FLOOR * (hi - lo));
    let n = |x: f64| format_significant(x, 3);
    if own.rms > allowed && matches!(answer.status, FitStatus::Converged | FitStatus::MaxIterations) {
        answer.status = FitStatus::PoorFit;
        notes.insert(
            0,
            format!(
                "the best fit leaves an rms residual of {} N, above {} N ({RESIDUAL_TO_NOISE} times the record's own \
                 noise {} N, seen in its second differences): the {} model explains R² = {} of the force's variance, \
                 not the record",
                n(own.rms),
                n(allowed),
                n(data.noise),
                model.name(),
                format_significant(own.r_squared, 4),
            ),
        );
    }
    if quality.lag1_autocorrelation > crate::identify::answer::STRUCTURE_LIMIT {
        let rho = quality.lag1_autocorrelation;
        notes.push(format!(
            "the residual's lag-1 autocorrelation is {} (above {}: structure the model leaves); the standard errors \
             assume independent residuals and are too small by about √((1+ρ)/(1−ρ)) = {}",
            format_significant(rho, 3),
            crate::identify::answer::STRUCTURE_LIMIT,
            n(((1.0 + rho) / (1.0 - rho).max(1e-12)).sqrt()),
        ));
    }
    if let Some(weight) = data.weight {
        notes.push(coefficients(&answer, weight));
    }
    if let Some(reason) = answer.reason.take() {
        notes.insert(0, reason);
    }
    answer.reason = Some(notes.join("; "));
    answer.quality = Some(quality);
    Ok(answer)
}

/// The friction coefficients `F/(m g)` of the fitted forces, with their standard errors.
fn coefficients(answer: &Identification, weight: f64) -> String {
    let named = [("friction.kinetic_force", "μ_c"), ("friction.static_force", "μ_s")];
    let parts: Vec<String> = named
        .iter()
        .filter_map(|(path, symbol)| {
            let value = answer.parameters.iter().find(|(p, _)| p == path)?.1;
            let error = answer.standard_errors.iter().find(|(p, _)| p == path).map(|e| e.1);
            Some(match error {
                Some(e) => format!(
                    "{symbol} = {} ± {}",
                    format_significant(value / weight, 5),
                    format_significant(e / weight, 3)
                ),
                None => format!("{symbol} = {}", format_significant(value / weight, 5)),
            })
        })
        .collect();
    format!("friction coefficients (the forces over m g): {}", parts.join(", "))
}

/// The sliding samples fitted as a friction curve (per unit load), with stiction's
/// break-away forces.
fn fit_sliding(spec: &ProblemSpec, record: &FrictionRecord, data: &Prepared) -> Result<Identification, Error> {
    let pick = |values: &[f64]| data.sliding.iter().map(|&i| values[i]).collect::<Vec<f64>>();
    let stiction = spec.friction.model.unwrap_or_default() == FrictionModel::Stiction;
    let breakaways = breakaway_forces(data);
    let mut spec = spec.clone();
    let identify = spec.identify.get_or_insert_with(Default::default);
    if identify.fit.is_none() {
        let model = spec.friction.model.unwrap_or_default();
        let mut fit = model_parameters(model);
        fit.retain(|p| !(stiction && breakaways.is_empty() && *p == "friction.static_force"));
        identify.fit = Some(fit.into_iter().map(str::to_string).collect());
    }
    let spec = &spec;
    let mut curve = FrictionCurve {
        file: record.file.clone(),
        velocity: pick(&data.velocity),
        friction_force: pick(&data.force),
        breakaway_force: (stiction && !breakaways.is_empty()).then_some(breakaways.clone()),
        load: data.load.as_deref().map(pick),
        delimiter: record.delimiter,
    };
    match identify_curve(spec, &curve) {
        // Break-aways below the sliding friction: the record is not stiction's, whose
        // F_s is at least F_c. That is the fit's answer, not a bad file.
        Err(Error::Input(e)) if stiction && e.field == "measurement.breakaway_force" => {
            curve.breakaway_force = None;
            let mut fit_spec = spec.clone();
            if let Some(fit) = fit_spec.identify.as_mut().and_then(|i| i.fit.as_mut()) {
                fit.retain(|p| p != "friction.static_force");
            }
            let mut answer = identify_curve(&fit_spec, &curve)?;
            let mean = breakaways.iter().map(|f| f.abs()).sum::<f64>() / breakaways.len() as f64;
            answer.status = FitStatus::PoorFit;
            let why = format!(
                "the record's {} break-away forces average {} N, below its sliding friction: its static friction is \
                 not above its kinetic friction, as the stiction law has it",
                breakaways.len(),
                format_significant(mean, 4)
            );
            answer.reason = Some(match answer.reason.take() {
                Some(r) => format!("{why}; {r}"),
                None => why,
            });
            Ok(answer)
        }
        other => other,
    }
}

/// The force per unit load at each break-away: the last stuck sample before a slide.
fn breakaway_forces(data: &Prepared) -> Vec<f64> {
    let stuck = |i: usize| data.velocity[i].abs() <= data.stuck_velocity;
    (1..data.velocity.len())
        .filter(|&i| stuck(i - 1) && !stuck(i) && data.force[i - 1] != 0.0)
        .map(|i| data.force[i - 1] / data.load(i - 1))
        .collect()
}

/// How many stuck samples the identified `F_s` holds: a static model's stuck force
/// is set-valued, up to `F_s` at each sample's load.
fn stuck_check(answer: &Identification, data: &Prepared) -> Result<String, Error> {
    let design = *answer.identified.validate()?.design();
    let fs = design.friction().static_force();
    let stuck: Vec<usize> = (0..data.force.len())
        .filter(|&i| data.velocity[i].abs() <= data.stuck_velocity)
        .collect();
    let within = stuck
        .iter()
        .filter(|&&i| data.force[i].abs() <= fs * data.load(i))
        .count();
    Ok(format!(
        "{within} of the {} stuck samples have |F| within F_s = {} N{}",
        stuck.len(),
        format_significant(fs, 4),
        if data.load.is_some() { " at their load" } else { "" }
    ))
}

/// The identified model's force at every sample, from the identified problem read
/// back (NaN where a law with true sticking is stuck).
fn fitted_force(answer: &Identification, data: &Prepared) -> Result<Vec<f64>, Error> {
    let problem = answer.identified.validate()?;
    let friction = problem.design().friction();
    if let Some(force) = friction.force_along(&data.time, &data.velocity, &|i| data.load(i), data.initial_force) {
        return Ok(force);
    }
    // Stiction's viscous term is fitted but not part of its law (see `curve`).
    let extra = match friction.model() {
        FrictionModel::Stiction => answer
            .parameters
            .iter()
            .find(|(p, _)| p == "friction.viscous")
            .map_or(0.0, |p| p.1),
        _ => 0.0,
    };
    let viscous = friction.viscous() + extra;
    Ok((0..data.force.len())
        .map(|i| {
            let (v, s) = (data.velocity[i], data.velocity[i].abs());
            if s <= data.stuck_velocity {
                return f64::NAN;
            }
            v.signum() * loaded_magnitude(friction.sliding_magnitude(s) + extra * s, viscous, s, data.load(i))
        })
        .collect())
}

/// The parameters each model fits to a friction record by default: its friction
/// curve's ([`curve_parameters`]; stiction's `F_s` from the break-aways), and all
/// six of LuGre's. Forces are in newtons at the file's load `m g` whatever the file
/// writes (`mu`, `static_ratio`), so that every model is fitted in the same terms.
pub fn model_parameters(model: FrictionModel) -> Vec<&'static str> {
    match model {
        FrictionModel::Lugre => vec![
            "friction.kinetic_force",
            "friction.static_force",
            "friction.stribeck_velocity",
            "friction.sigma0",
            "friction.sigma1",
            "friction.sigma2",
        ],
        // A record's sliding speeds may all be one (a tribometer's stroke), where a
        // viscous term is F_c again: stiction is fitted as its own law, F_c and F_s.
        FrictionModel::Stiction => vec!["friction.kinetic_force", "friction.static_force"],
        _ => curve_parameters(model).to_vec(),
    }
}

/// LuGre's force along the record at trial values, minus the measured force.
struct AlongRecord<'a> {
    data: &'a Prepared,
    parameters: &'a Parameters,
}

impl AlongRecord<'_> {
    fn force(&self, p: &[f64]) -> Option<Vec<f64>> {
        let friction = self.parameters.design_with(p).ok()?.friction();
        let d = self.data;
        let force = friction.force_along(&d.time, &d.velocity, &|i| d.load(i), d.initial_force)?;
        force.iter().all(|f| f.is_finite()).then_some(force)
    }
}

impl Residuals for AlongRecord<'_> {
    type Error = Error;
    fn residuals(&self, p: &[f64]) -> Result<Option<Vec<f64>>, Error> {
        crate::numerics::cancel::check()?;
        Ok(self
            .force(p)
            .map(|f| f.iter().zip(&self.data.force).map(|(f, m)| f - m).collect()))
    }
}

/// LuGre fitted to every sample of the record.
fn fit_lugre(spec: &ProblemSpec, data: &Prepared) -> Result<Identification, Error> {
    let parameters = Parameters::of(spec, &model_parameters(FrictionModel::Lugre))?;
    let max_iterations = u64::from(spec.identify.as_ref().and_then(|i| i.max_iterations).unwrap_or(100));
    let setup = Setup {
        start: parameters.start().to_vec(),
        lower: parameters.lower().to_vec(),
        upper: parameters.upper().to_vec(),
        scale: parameters.scale().to_vec(),
        max_iterations,
    };
    let problem = AlongRecord {
        data,
        parameters: &parameters,
    };
    let paths = parameters.paths().to_vec();
    let fit = least_squares_fit(&problem, &setup, &paths, "the record")?;
    // A parameter the fit pushes onto a bound is held there (an active constraint
    // has no standard error), and the others fitted again without it.
    let held: Vec<usize> = (0..paths.len())
        .filter(|&i| {
            let (v, lo, hi) = (fit.params[i], setup.lower[i], setup.upper[i]);
            let close = |b: f64| b.is_finite() && (v - b).abs() <= 1e-9 * setup.scale[i].max(b.abs());
            close(lo) || close(hi)
        })
        .collect();
    if !held.is_empty() && held.len() < paths.len() {
        let at_bounds = parameters.problem_with(&fit.params)?;
        let mut held_spec = spec.clone();
        held_spec.system = at_bounds.system;
        held_spec.friction = at_bounds.friction;
        let free: Vec<String> = (0..paths.len())
            .filter(|i| !held.contains(i))
            .map(|i| paths[i].clone())
            .collect();
        let mut identify = spec.identify.clone().unwrap_or_default();
        if let Some(bounds) = &mut identify.bounds {
            for &i in &held {
                if let Some((section, key)) = paths[i].split_once('.') {
                    if let Some(toml::Value::Table(t)) = bounds.get_mut(section) {
                        t.remove(key);
                    }
                }
            }
        }
        held_spec.identify = Some(crate::problem::spec::IdentifySpec {
            fit: Some(free),
            ..identify
        });
        let mut answer = fit_lugre(&held_spec, data)?;
        let bounds: Vec<String> = held
            .iter()
            .map(|&i| {
                let side = if (fit.params[i] - setup.lower[i]).abs() <= (fit.params[i] - setup.upper[i]).abs() {
                    "lower"
                } else {
                    "upper"
                };
                format!(
                    "{} = {} (its {side} bound)",
                    paths[i],
                    format_significant(fit.params[i], 6)
                )
            })
            .collect();
        let note = format!(
            "held at a bound the fit pushed it onto, so without a standard error: {}",
            bounds.join(", ")
        );
        answer.reason = Some(match answer.reason.take() {
            Some(r) => format!("{r}; {note}"),
            None => note,
        });
        answer.iterations += fit.iterations;
        // Listed after the free ones (whose correlation rows come first), without errors.
        answer
            .parameters
            .extend(held.iter().map(|&i| (paths[i].clone(), fit.params[i])));
        return Ok(answer);
    }
    let mut undetermined = fit.undetermined.clone();
    if undetermined.is_none() {
        // A parameter the record barely feels leaves a standard error above its value.
        undetermined = fit
            .standard_errors
            .iter()
            .zip(&fit.params)
            .find(|((_, sigma), value)| *sigma > value.abs() || sigma.is_nan())
            .map(|((path, sigma), value)| {
                format!(
                    "the record does not determine {path}: its standard error {} exceeds its value {} (the fit hardly \
                     changes with it; condition limit {MAX_CONDITION:e}); fix it in the problem file",
                    format_significant(*sigma, 3),
                    format_significant(*value, 3)
                )
            });
    }
    let identified = parameters.problem_with(&fit.params)?;
    let status = if undetermined.is_some() {
        FitStatus::NotIdentifiable
    } else if fit.converged {
        FitStatus::Converged
    } else {
        FitStatus::MaxIterations
    };
    let mut notes = Vec::new();
    let (metrics, velocity_margin) = if status == FitStatus::NotIdentifiable {
        (None, None)
    } else {
        metrics_or_note(&identified, &mut notes)?
    };
    if let Some(why) = undetermined {
        notes.insert(0, why);
    }
    Ok(Identification {
        kind: "friction_record",
        status,
        reason: (!notes.is_empty()).then(|| notes.join("; ")),
        parameters: paths.iter().cloned().zip(fit.params.iter().copied()).collect(),
        standard_errors: fit.standard_errors,
        correlation: fit.correlation,
        rms_residual: Vec::new(),
        time_offset: None,
        initial_spring_force: None,
        cycles_used: None,
        iterations: fit.iterations,
        sliding_stability_margin: None,
        sides: Vec::new(),
        identified,
        metrics,
        velocity_margin,
        delimiter: None,
        quality: None,
    })
}

/// The measured and fitted friction force at every sample of the record's window,
/// for `fit.csv` and `fit.svg`. Where a law with true sticking is stuck its force is
/// set-valued, and the fitted value drawn is the measured one held within `±F_s`
/// (the nearest force the law allows).
pub fn fitted_friction(
    spec: &ProblemSpec,
    record: &FrictionRecord,
    answer: &Identification,
) -> Result<FittedRecord, Error> {
    let data = prepare(spec, record)?;
    let mut fitted = fitted_force(answer, &data)?;
    let fs = answer.identified.validate()?.design().friction().static_force();
    for (i, f) in fitted.iter_mut().enumerate() {
        if f.is_nan() {
            let limit = fs * data.load(i);
            *f = data.force[i].clamp(-limit, limit);
        }
    }
    Ok(FittedRecord {
        time: data.time.clone(),
        signals: vec![FittedSignal {
            key: "friction_force",
            unit: "N",
            measured: data.force.clone(),
            fitted,
        }],
        velocity: Some(data.velocity),
    })
}
