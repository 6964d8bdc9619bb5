//! vibration-service: vibration computations for mechanical and structural
//! engineers over HTTP.
//!
//! - [`solver`]: the numerical core (no HTTP).
//! - [`api`]: axum handlers, request/response types and problem details.
//! - [`config`], [`telemetry`], [`startup`]: configuration, logging and the
//!   server's life cycle.

pub mod api;
pub mod config;
pub mod solver;
pub mod startup;
pub mod telemetry;
