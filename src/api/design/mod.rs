//! `/v1/design/*`: tuned absorbers (5.6.4) and suspensions (5.4.7).

pub mod absorber;
pub mod suspension;
