//! One door to the engines: the exact solution for the stiction model, the
//! numerical engine for Stribeck and LuGre (and for stiction on request).
//! Every command gets metrics, series and margins through here.

use crate::engine::drive_train;
use crate::engine::exact::{Motion, StictionModel};
use crate::engine::metrics::Metrics;
use crate::engine::numerical::{self, Run, Tolerances};
use crate::engine::trajectory::State;
use crate::error::{Error, InputError};
use crate::model::design::Design;
use crate::model::friction::FrictionLaw;
use serde::{Deserialize, Serialize};

/// The `[simulation]` section as written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Simulated time (s), > 0. Default: five steady cycles after the first
    /// break-away, or 200 s after the last break-away without stick-slip.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub duration: Option<f64>,
    /// Time step of the time series (s), > 0. Default: duration / 2000.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub output_step: Option<f64>,
    /// `exact` (stiction only, the default there) or `numerical` (always for stribeck and lugre).
    pub engine: Option<Engine>,
    /// Relative tolerance of the numerical engine, in (0, 0.01], default 1e-8.
    #[schemars(range(max = 0.01), extend("exclusiveMinimum" = 0))]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the numerical engine, relative to each state's scale, in (0, 0.01], default 1e-8.
    #[schemars(range(max = 0.01), extend("exclusiveMinimum" = 0))]
    pub atol: Option<f64>,
}

/// Which engine simulates a design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// The closed-form solution of the stiction model.
    Exact,
    /// Integration with event location (diffsol).
    Numerical,
}

/// How a design is simulated: the engine and its tolerances, checked against
/// the design's friction model by [`Method::of`] (the exact engine only for
/// stiction; tolerances in (0, 0.01]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Method {
    engine: Engine,
    tolerances: Tolerances,
}

impl Method {
    /// The engine that simulates the design.
    pub fn engine(&self) -> Engine {
        self.engine
    }
    /// The numerical engine's tolerances (unused by the exact engine).
    pub fn tolerances(&self) -> Tolerances {
        self.tolerances
    }
    /// This method with the numerical engine and the same tolerances: valid
    /// for every design, as the numerical engine solves every friction model.
    pub fn with_numerical_engine(self) -> Method {
        Method {
            engine: Engine::Numerical,
            ..self
        }
    }

    /// The method the `[simulation]` section asks for, checked against the model.
    pub fn of(simulation: &SimulationSpec, design: &Design) -> Result<Method, InputError> {
        // The closed form is the ideal drive's; a motor drive is integrated.
        let exact_possible = design.friction().law() == FrictionLaw::Stiction && design.drive().is_ideal();
        let engine = simulation.engine.unwrap_or(if exact_possible {
            Engine::Exact
        } else {
            Engine::Numerical
        });
        if engine == Engine::Exact && !design.drive().is_ideal() {
            return Err(InputError::new(
                "simulation.engine",
                "exact",
                "\"numerical\" for a motor drive (drive.model = \"motor\"): the exact engine solves the ideal drive",
            ));
        }
        if engine == Engine::Exact && !exact_possible {
            return Err(InputError::new(
                "simulation.engine",
                "exact",
                format!(
                    "\"numerical\" for model {} (the exact engine solves the stiction model)",
                    design.friction().model().name()
                ),
            ));
        }
        let tolerance = |value: Option<f64>, field: &str, default: f64| match value {
            None => Ok(default),
            Some(v) if v.is_finite() && v > 0.0 && v <= 0.01 => Ok(v),
            Some(v) => Err(InputError::new(
                field,
                crate::numerics::format::format_shortest(v),
                "a number in (0, 0.01]",
            )),
        };
        let defaults = Tolerances::default();
        Ok(Method {
            engine,
            tolerances: Tolerances {
                rtol: tolerance(simulation.rtol, "simulation.rtol", defaults.rtol)?,
                atol: tolerance(simulation.atol, "simulation.atol", defaults.atol)?,
            },
        })
    }

    /// The default simulated time (s).
    pub fn default_duration(&self, design: &Design) -> f64 {
        match self.engine {
            Engine::Exact => Motion::of_stiction_forces(design).default_duration(),
            Engine::Numerical if !design.drive().is_ideal() => drive_train::default_duration(design),
            Engine::Numerical => numerical::default_duration(design),
        }
    }

    /// The metrics of `design` simulated until `duration`. A design whose
    /// derived scales do not fit `f64` is refused here and in [`Method::sample`],
    /// where times are computed, not in [`Method::of`]: margins need none of
    /// them, and the advisor searches bounds such as ζ ≤ 1e300.
    pub fn metrics(&self, design: &Design, duration: f64) -> Result<Metrics, Error> {
        self.metrics_until(design, Some(duration))
    }

    /// [`Method::metrics`] until `duration`, or until the motion's
    /// [default duration](Method::default_duration) when `None` (the exact
    /// motion is worked out once for both).
    pub fn metrics_until(&self, design: &Design, duration: Option<f64>) -> Result<Metrics, Error> {
        let metrics = self.metrics_until_given(design, duration);
        match duration {
            Some(_) => metrics,
            None => metrics.map_err(default_duration_named),
        }
    }

    fn metrics_until_given(&self, design: &Design, duration: Option<f64>) -> Result<Metrics, Error> {
        // The design's own scales first: an infinite default duration comes from them.
        design.check_time_scales()?;
        match self.engine {
            Engine::Exact => {
                let motion = Motion::of_stiction_forces(design);
                let duration = duration.unwrap_or_else(|| motion.default_duration());
                positive(duration, "simulation.duration")?;
                Ok(motion.metrics(duration))
            }
            Engine::Numerical if !design.drive().is_ideal() => {
                let duration = duration.unwrap_or_else(|| drive_train::default_duration(design));
                positive(duration, "simulation.duration")?;
                let mut metrics = drive_train::metrics(design, duration, self.tolerances)?;
                if let FrictionLaw::Stribeck { .. } = design.friction().law() {
                    metrics.sliding_stability_margin = Some(design.sliding_stability_margin());
                }
                Ok(metrics)
            }
            Engine::Numerical => {
                let duration = duration.unwrap_or_else(|| numerical::default_duration(design));
                positive(duration, "simulation.duration")?;
                let run = numerical::run(design, duration, self.tolerances, None)?;
                let margin = numerical::velocity_margin(design, self.tolerances)?;
                let mut metrics = numerical::metrics_of(&run, duration, design.drive_velocity(), margin)?;
                if let FrictionLaw::Stribeck { .. } = design.friction().law() {
                    let stability = design.sliding_stability_margin();
                    metrics.sliding_stability_margin = Some(stability);
                    // A linearly unstable slide cannot be where the motion settles.
                    if stability < 0.0 {
                        metrics.steady_sliding = Some(false);
                    }
                }
                Ok(metrics)
            }
        }
    }

    /// Samples every `step` on `[0, duration]` with every event instant.
    pub fn sample(&self, design: &Design, duration: f64, step: f64) -> Result<Vec<State>, Error> {
        design.check_time_scales()?;
        positive(duration, "simulation.duration")?;
        positive(step, "simulation.output_step")?;
        match self.engine {
            Engine::Exact => Ok(Motion::of_stiction_forces(design).sample(duration, step)),
            Engine::Numerical => Ok(self.numerical_run(design, duration, Some(step))?.samples),
        }
    }

    /// The numerical run of `design` until `duration`, its events and its samples
    /// (every `step` if given, with every event instant): the drive-train engine's
    /// for a motor drive, the numerical engine's for the ideal one, whichever
    /// engine this method names.
    pub fn numerical_run(&self, design: &Design, duration: f64, step: Option<f64>) -> Result<Run, Error> {
        if design.drive().is_ideal() {
            numerical::run(design, duration, self.tolerances, step)
        } else {
            Ok(drive_train::run(design, duration, self.tolerances, step)?.run)
        }
    }

    /// Whether the motion of `design` settles to steady sliding at `v = u`
    /// (no stick-slip, and the oscillation after the last break-away decays);
    /// see [`steady_sliding`].
    pub fn steady_sliding(&self, design: &Design) -> Result<bool, Error> {
        if self.engine == Engine::Exact {
            // The free oscillation after the last break-away decays exactly when ζ > 0.
            return Ok(self.margin(design)? > 0.0 && design.damping_ratio() > 0.0);
        }
        if self.margin(design)? <= 0.0 {
            return Ok(false);
        }
        match drive_train::mode_damping(design) {
            // The motor's loop adds its own damping: the coupled system's mode decides.
            Some(damping) if damping <= 0.0 => return Ok(false),
            Some(_) => {}
            None => {
                if let FrictionLaw::Stribeck { .. } = design.friction().law() {
                    if design.sliding_stability_margin() <= 0.0 {
                        return Ok(false);
                    }
                }
            }
        }
        let metrics = self.metrics(design, self.default_duration(design))?;
        Ok(metrics.steady_sliding.unwrap_or(false))
    }

    /// The velocity margin `v_min / u` of `design` (–), defined in [`crate::engine::metrics`].
    pub fn margin(&self, design: &Design) -> Result<f64, Error> {
        match self.engine {
            Engine::Exact => {
                let model = StictionModel::new(design);
                Ok(model.slip(model.static_force()).velocity_margin)
            }
            Engine::Numerical if !design.drive().is_ideal() => drive_train::velocity_margin(design, self.tolerances),
            Engine::Numerical => numerical::velocity_margin(design, self.tolerances),
        }
    }
}

/// Whether `design` simulated by `method` settles to steady sliding at
/// `v = u`: no stick-slip, and an oscillation that decays.
///
/// The route is the cheapest correct one. Exact engine (stiction): without
/// stick-slip (`velocity_margin > 0`) the block slides for ever after its last
/// break-away as a free oscillator, which decays exactly when ζ > 0, so no
/// simulation is needed. Numerical engine: a negative margin is stick-slip;
/// a Stribeck slide with `c + dF/dv(u) ≤ 0` is linearly unstable, so a
/// friction-induced oscillation remains; otherwise the design is simulated
/// for its default duration and the run's velocity swings must shrink (or
/// the slip settles onto the steady slide).
pub fn steady_sliding(design: &Design, method: &Method) -> Result<bool, Error> {
    method.steady_sliding(design)
}

/// `error` of a run until the default duration, which no `simulation.duration`
/// of the user's set: a refusal of that duration (too long for the step
/// budget, too short to see a break-away) names it as the default, so that it
/// does not blame a field the file does not have.
pub fn default_duration_named(error: Error) -> Error {
    match error {
        Error::Input(e) => Error::Input(default_duration_input(e)),
        other => other,
    }
}

/// [`default_duration_named`] of an [`InputError`].
pub fn default_duration_input(e: InputError) -> InputError {
    if e.field != "simulation.duration" {
        return e;
    }
    InputError {
        field: "the default simulation.duration".into(),
        allowed: format!("{} (none is given: set a simulation.duration that is)", e.allowed),
        ..e
    }
}

/// A time (s) the engines can run to: finite and > 0 (a problem file's are
/// checked on reading; this guards the library's direct callers).
fn positive(seconds: f64, field: &str) -> Result<(), InputError> {
    if seconds.is_finite() && seconds > 0.0 {
        Ok(())
    } else {
        Err(InputError::new(field, seconds, "a finite number > 0 (s)"))
    }
}
