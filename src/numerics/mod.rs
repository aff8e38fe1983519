//! Numerical building blocks that know nothing of friction: root finding,
//! one-dimensional minimisation, least squares, derivatives of samples, spacing of samples, numbers as text,
//! and the cancellation of a long computation.

pub mod cancel;
pub mod differentiate;
pub mod format;
pub mod least_squares;
pub mod minimum;
pub mod probability;
pub mod roots;
pub mod spacing;
