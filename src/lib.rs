//! # stickslip
//!
//! A design advisor for friction-induced stick-slip vibration: a block of mass
//! `m`, dragged by a spring `k` and a damper `c` whose far end moves at `u`,
//! over a surface with static friction `F_s` above kinetic friction `F_c`.
//! The stiction model is solved exactly (closed-form phases, events found to
//! machine precision), so one design takes well under a microsecond.
//!
//! The main job, on the reference paper's sample design:
//!
//! ```
//! let problem = stickslip::Problem::from_toml_str(
//!     r#"
//!     [system]
//!     mass = 1.0            # kg
//!     stiffness = 2.0       # N/m
//!     damping_ratio = 0.141
//!     drive_velocity = 0.1  # m/s
//!     [friction]
//!     mu = 0.1
//!     static_ratio = 1.5
//!     "#,
//!     "example",
//!     &[],
//! )?;
//! let metrics = stickslip::simulate(problem.design())?;
//! assert!(metrics.stick_slip);
//! assert!((metrics.freezing_time - 7.158096).abs() < 1e-6);
//! assert!((metrics.period.unwrap() - 6.387456).abs() < 1e-6);
//! # Ok::<(), stickslip::Error>(())
//! ```
//!
//! Data flows through one module per stage: [`problem`] (parse,
//! validate) → [`params`] (a validated [`Design`]) → [`friction`] →
//! [`exact`] (the engine) → [`trajectory`] → [`metrics`] → [`report`]
//! (pure renderers) → [`output`] (atomic files) → [`cli`].

pub mod engine;
pub mod error;
pub mod io;
pub mod model;
pub mod numerics;
pub mod problem;
pub mod query;
pub mod report;

pub use engine::exact::Motion;
pub use engine::method::{Method, SimulationSpec};
pub use engine::metrics::Metrics;
pub use error::{Error, InputError};
pub use model::design::{DamperPlacement, Design, DesignSpec, FrictionSpec, SystemSpec};
pub use model::friction::{Friction, FrictionModel};
pub use problem::overrides::Override;
pub use problem::spec::{Problem, ProblemSpec};

/// The metrics of a design by its own engine — the exact solution for the
/// stiction model, the numerical engine at its default tolerances for
/// Stribeck and LuGre — simulated for the engine's default duration (five
/// steady cycles after the first break-away, or 200 s without stick-slip;
/// half as long again for the numerical models).
pub fn simulate(design: &Design) -> Result<Metrics, Error> {
    let method = Method::of(&SimulationSpec::default(), design)?;
    method.metrics(design, method.default_duration(design))
}

/// The metrics of a design by its own engine, simulated for `duration` (s).
pub fn simulate_for(design: &Design, duration: f64) -> Result<Metrics, Error> {
    Method::of(&SimulationSpec::default(), design)?.metrics(design, duration)
}
