//! One door to the engines: the exact solution for the stiction model, the
//! numerical engine for Stribeck and LuGre (and for stiction on request).
//! Every command gets metrics, series and margins through here.

use crate::error::{Error, InputError};
use crate::exact::{Motion, StictionModel};
use crate::friction::FrictionLaw;
use crate::metrics::Metrics;
use crate::numerical::{self, Tolerances};
use crate::params::Design;
use crate::problem::{Engine, SimulationSpec};
use crate::trajectory::State;

/// How a design is simulated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Method {
    pub engine: Engine,
    pub tolerances: Tolerances,
}

impl Method {
    /// The method the `[simulation]` section asks for, checked against the model.
    pub fn of(simulation: &SimulationSpec, design: &Design) -> Result<Method, InputError> {
        let exact_possible = design.friction().law == FrictionLaw::Stiction;
        let engine = simulation.engine.unwrap_or(if exact_possible {
            Engine::Exact
        } else {
            Engine::Numerical
        });
        if engine == Engine::Exact && !exact_possible {
            return Err(InputError::new(
                "simulation.engine",
                "exact",
                format!(
                    "\"numerical\" for model {} (the exact engine solves the stiction model)",
                    design.friction().model.name()
                ),
            ));
        }
        let tolerance = |value: Option<f64>, field: &str, default: f64| match value {
            None => Ok(default),
            Some(v) if v.is_finite() && v > 0.0 && v <= 0.01 => Ok(v),
            Some(v) => Err(InputError::new(field, v, "a number in (0, 0.01]")),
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
            Engine::Exact => Motion::new(design).default_duration(),
            Engine::Numerical => numerical::default_duration(design),
        }
    }

    /// The metrics of `design` simulated until `duration`.
    pub fn metrics(&self, design: &Design, duration: f64) -> Result<Metrics, Error> {
        match self.engine {
            Engine::Exact => Ok(Metrics::of_motion(&Motion::new(design), duration)),
            Engine::Numerical => {
                let run = numerical::run(design, duration, self.tolerances, None)?;
                let margin = numerical::velocity_margin(design, self.tolerances)?;
                let mut metrics = numerical::metrics_of(&run, duration, design.drive_velocity(), margin)?;
                if let FrictionLaw::Stribeck { .. } = design.friction().law {
                    let f = design.friction();
                    metrics.sliding_stability_margin =
                        Some(design.damping() + f.sliding_slope(design.drive_velocity()));
                }
                Ok(metrics)
            }
        }
    }

    /// Samples every `step` on `[0, duration]` with every event instant.
    pub fn sample(&self, design: &Design, duration: f64, step: f64) -> Result<Vec<State>, Error> {
        match self.engine {
            Engine::Exact => Ok(Motion::new(design).sample(duration, step)),
            Engine::Numerical => Ok(numerical::run(design, duration, self.tolerances, Some(step))?.samples),
        }
    }

    /// The velocity margin of `design` (DESIGN §2).
    pub fn margin(&self, design: &Design) -> Result<f64, Error> {
        match self.engine {
            Engine::Exact => {
                let model = StictionModel::new(design);
                Ok(model.slip(model.static_force()).velocity_margin)
            }
            Engine::Numerical => numerical::velocity_margin(design, self.tolerances),
        }
    }
}
