//! The numeric part of a problem, one per sweep point or trial design.

use crate::engine::method::{Engine, Method, SimulationSpec};
use crate::engine::metrics::Metrics;
use crate::error::{Error, InputError};
use crate::model::design::{Design, DesignSpec};

/// The numeric part of a problem — design and simulation settings — as
/// written, cheap to copy: one per sweep point or trial design.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Scenario {
    /// The `[system]` and `[friction]` sections.
    pub design: DesignSpec,
    /// The `[simulation]` section.
    pub simulation: SimulationSpec,
}

impl Scenario {
    /// Check the design and the simulation settings; the duration stays
    /// `None` when it is to be the motion's default.
    pub fn validate(&self) -> Result<(Design, Option<f64>), InputError> {
        let design = self.design.validate()?;
        let positive = |value: Option<f64>, field: &str| match value {
            Some(v) if !(v.is_finite() && v > 0.0) => Err(InputError::new(field, v, "a finite number > 0 (s)")),
            _ => Ok(value),
        };
        let duration = positive(self.simulation.duration, "simulation.duration")?;
        positive(self.simulation.output_step, "simulation.output_step")?;
        Ok((design, duration))
    }

    /// The design, its simulation method and duration.
    pub fn resolve(&self) -> Result<(Design, Method, f64), InputError> {
        let (design, duration) = self.validate()?;
        let method = Method::of(&self.simulation, &design)?;
        let duration = duration.unwrap_or_else(|| method.default_duration(&design));
        Ok((design, method, duration))
    }

    /// [`Scenario::resolve`], and the limits of simulating it: derived time
    /// scales that fit a double, and for the numerical engine what its solvers
    /// resolve. `sweep` and `check` run this on every point before any work,
    /// so a point the engine would refuse is refused up front.
    pub fn validate_for_simulation(&self) -> Result<(), InputError> {
        let (design, method, _) = self.resolve()?;
        design.check_time_scales()?;
        if method.engine() == Engine::Numerical {
            crate::engine::numerical::check_resolution(&design)?;
            crate::engine::drive_train::check_motor_resolution(&design)?;
        }
        Ok(())
    }

    /// The metrics of this scenario.
    pub fn metrics(&self) -> Result<Metrics, Error> {
        let (design, duration) = self.validate()?;
        Method::of(&self.simulation, &design)?.metrics_until(&design, duration)
    }
}
