//! Design calculations.

pub mod absorber;
