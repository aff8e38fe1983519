//! # stickslip
//!
//! A design advisor for friction-induced stick-slip vibration: a block of
//! mass `m` (kg), dragged by a spring `k` (N/m) and a damper `c` (N·s/m)
//! whose far end moves at `u` (m/s), over a surface with static friction
//! `F_s` above kinetic friction `F_c` (N). The stiction model is solved
//! exactly (closed-form phases, events found to machine precision), so one
//! design takes well under a microsecond; Stribeck and LuGre friction are
//! integrated numerically. Every quantity is in SI units.
//!
//! ## The layers
//!
//! Each folder is one stage of the data flow, and a module names only its own
//! layer and those below it (`tests/layering.rs` checks it):
//!
//! | layer | what lives there |
//! |---|---|
//! | [`numerics`] | roots (Newton, Brent, bisection, sign-change scans), golden-section minimum, spacing, numbers as text |
//! | [`error`] | [`InputError`] (field, value, allowed range) and [`Error`] |
//! | [`model`] | a validated [`Design`] and its [`Friction`] law |
//! | [`engine`] | the exact engine ([`Motion`]), the numerical one, series, [`Metrics`], the [`Method`] chosen per design |
//! | [`problem`] | the problem-file schema ([`ProblemSpec`]), `--set` overrides, parameter paths, scenarios |
//! | [`identify`] | a model fitted to a measured record, friction curve or cycle summary, with standard errors |
//! | [`query`] | margins, envelopes, sweeps, the design advisor, safe regions, comparisons, the guideline's numbers, checks |
//! | [`report`] | pure renderers: tables, CSV, JSON, Markdown/HTML, SVG |
//! | [`commands`] | each command's answer and its renderings, shared by the CLI, the Python package and the server |
//! | `io` | atomic output files and their clean-up on a signal (with the `cli` feature) |
//! | `serve` | the browser explorer's HTTP server, its JSON API and page (with the `serve` feature) |
//!
//! The command-line tool is a separate binary on top of these
//! (`src/cli/`), and the Python package a crate of its own (`python/`). The library never prints; its only process-wide state is
//! `io`'s list of temporary files to remove on a signal, built with the CLI.
//!
//! ## A design in code, simulated by its own engine
//!
//! ```
//! use stickslip::{DamperPlacement, DesignSpec, FrictionModel, FrictionSpec, SystemSpec};
//!
//! let design = DesignSpec {
//!     system: SystemSpec {
//!         mass: Some(1.0),           // kg
//!         stiffness: Some(2.0),      // N/m
//!         damping_ratio: Some(0.141),
//!         drive_velocity: Some(0.1), // m/s
//!         damper: Some(DamperPlacement::Drive),
//!         ..Default::default()
//!     },
//!     friction: FrictionSpec {
//!         model: Some(FrictionModel::Stiction),
//!         mu: Some(0.1),
//!         static_ratio: Some(1.5),
//!         ..Default::default()
//!     },
//!     ..Default::default()
//! }
//! .validate()?;
//! let metrics = stickslip::simulate(&design)?;
//! assert!(metrics.stick_slip);
//! assert!((metrics.freezing_time - 7.158096).abs() < 1e-6); // s
//! assert!((metrics.period.unwrap() - 6.387456).abs() < 1e-6); // s
//! # Ok::<(), stickslip::Error>(())
//! ```
//!
//! ## The same from problem-file text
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
//! assert!((metrics.freezing_time - 7.158096).abs() < 1e-6);
//! # Ok::<(), stickslip::Error>(())
//! ```
//!
//! ## A sweep, rows as CSV
//!
//! ```
//! use stickslip::query::sweep::{Sweep, Workers};
//! use stickslip::report::rows::RowFormat;
//!
//! let spec = stickslip::ProblemSpec::parse(
//!     r#"
//!     [system]
//!     mass = 1.0
//!     stiffness = 2.0
//!     damping_ratio = 0.1
//!     drive_velocity = 0.1
//!     [friction]
//!     mu = 0.1
//!     static_ratio = 1.5
//!     [sweep]
//!     system.damping_ratio = { from = 0.0, to = 0.5, steps = 6 }
//!     "#,
//!     "example",
//!     &[],
//! )?;
//! let sweep = Sweep::from_spec(&spec)?;
//! let mut csv = RowFormat::Csv.head(&sweep).into_bytes();
//! let points = 0..sweep.grid().len();
//! sweep.write_rows(points, &RowFormat::Csv.rows(&sweep), &mut csv, &|_done| {}, &Workers::new(Some(1))?)?;
//! csv.extend(RowFormat::Csv.tail().as_bytes()); // nothing for CSV; `]` closes JSON's array
//! let text = String::from_utf8(csv).unwrap();
//! assert_eq!(text.lines().count(), 1 + 6);
//! assert!(text.starts_with("system.damping_ratio,freezing_time,"));
//! # Ok::<(), stickslip::Error>(())
//! ```
//!
//! ## The least damping that removes stick-slip
//!
//! ```
//! use stickslip::query::advisor::{Advisor, AdviceStatus};
//!
//! let spec = stickslip::ProblemSpec::parse(
//!     r#"
//!     [system]
//!     mass = 1.0
//!     stiffness = 2.0
//!     damping_ratio = 0.141
//!     drive_velocity = 0.1
//!     [friction]
//!     mu = 0.1
//!     static_ratio = 1.5
//!     [design]
//!     margin = 0.0
//!     "#,
//!     "example",
//!     &[],
//! )?;
//! let answer = Advisor::from_spec(&spec)?.min_damping()?;
//! assert_eq!(answer.status, AdviceStatus::Optimal);
//! assert!((answer.damping_ratio - 0.247204).abs() < 1e-6);
//! assert!((answer.damping - 0.699198).abs() < 1e-6); // N·s/m
//! # Ok::<(), stickslip::Error>(())
//! ```
//!
//! ## The cheapest change within bounds, over an operating envelope
//!
//! ```
//! use stickslip::query::advisor::{Advisor, AdviceStatus};
//!
//! let spec = stickslip::ProblemSpec::parse(
//!     r#"
//!     [system]
//!     mass = 250.0
//!     stiffness = 5.0e6
//!     damping_ratio = 0.05
//!     drive_velocity = 0.002
//!     [friction]
//!     mu = 0.08
//!     static_ratio = 1.4
//!     [envelope]
//!     system.drive_velocity = { from = 0.0005, to = 0.01 }
//!     [design]
//!     margin = 0.1
//!     [[design.vary]]
//!     param = "system.damping_ratio"
//!     min = 0.02
//!     max = 0.7
//!     [[design.vary]]
//!     param = "system.stiffness"
//!     min = 2.0e6
//!     max = 2.0e7
//!     cost = 3.0
//!     "#,
//!     "example",
//!     &[],
//! )?;
//! let answer = Advisor::from_spec(&spec)?.design()?;
//! assert_eq!(answer.status, AdviceStatus::Optimal);
//! // Verified over the envelope before it is returned.
//! assert!(answer.margin >= 0.1 - 1e-9);
//! assert!(answer.checked.points > 1);
//! # Ok::<(), stickslip::Error>(())
//! ```

#![deny(missing_docs)]

pub mod commands;
pub mod engine;
pub mod error;
pub mod identify;
pub mod io;
pub mod model;
pub mod numerics;
pub mod problem;
pub mod query;
pub mod report;
#[cfg(feature = "serve")]
pub mod serve;

pub use engine::exact::Motion;
pub use engine::method::{Engine, Method, SimulationSpec};
pub use engine::metrics::Metrics;
pub use error::{Error, InputError};
pub use model::design::{DamperPlacement, Design, DesignSpec, FrictionSpec, SystemSpec};
pub use model::drive::{Drive, DriveModel, DriveSpec, Motor};
pub use model::friction::{Friction, FrictionModel};
pub use problem::fields::Field;
pub use problem::overrides::Override;
pub use problem::scenario::Scenario;
pub use problem::spec::{Criterion, Problem, ProblemSpec};
pub use query::advisor::design::DesignAnswer;
pub use query::advisor::min_damping::MinDamping;
pub use query::advisor::{AdviceStatus, Advisor};
pub use query::sweep::{Sweep, Workers};
pub use report::rows::RowFormat;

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
