//! vibration-service: vibration computations for mechanical and structural
//! engineers over HTTP.
//!
//! - [`solver`]: the numerical core (no HTTP).
//! - [`api`]: axum handlers, request/response types and problem details.
//! - [`worker`]: the worker processes every computation runs in.
//! - [`config`], [`telemetry`], [`startup`], [`server`]: configuration,
//!   logging, the server's life cycle and its connections.

pub mod api;
pub mod config;
pub mod server;
pub mod solver;
pub mod startup;
pub mod telemetry;
pub mod worker;
