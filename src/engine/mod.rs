//! The engines that simulate a design: the exact solution of the stiction
//! model, the numerical integration of every model, a load driven by a
//! measured drive, the time series they sample, the metrics they measure, and the method chosen per design.

pub mod drive_train;
pub mod driven;
pub mod exact;
pub mod method;
pub mod metrics;
pub mod numerical;
pub mod trajectory;
