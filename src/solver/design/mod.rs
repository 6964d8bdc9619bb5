//! Design calculations.

pub mod absorber;
pub mod suspension;
