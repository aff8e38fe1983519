//! Numerical building blocks that know nothing of friction: root finding,
//! one-dimensional minimisation, spacing of samples, numbers as text.

pub mod format;
pub mod minimum;
pub mod roots;
pub mod spacing;
