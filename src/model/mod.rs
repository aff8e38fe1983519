//! The physical model: a design's parameters and its friction law.

pub mod design;
pub mod drive;
pub mod friction;
pub mod units;
