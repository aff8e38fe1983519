//! The questions asked of designs: margins, envelopes and their worst
//! points, boundaries, sweeps, the design advisor, safe regions, model
//! comparisons, the guideline report's numbers, the probability of stick-slip
//! under uncertain parameters, and whole-file checks.

pub mod advisor;
pub mod boundary;
pub mod compare;
pub mod envelope;
pub mod figures;
pub mod guideline;
pub mod margin;
pub mod risk;
pub mod safe_region;
pub mod sweep;
