//! vibration-service: vibration computations for mechanical and structural
//! engineers over HTTP.
//!
//! - [`solver`]: the numerical core (no HTTP).
//! - [`api`]: the endpoints: axum handlers, request/response types, the
//!   OpenAPI document.
//! - [`http`]: the plumbing under them: JSON extraction, problem details,
//!   encoding, the compute pool's front, metrics, static files.
//! - [`worker`]: the worker processes every computation runs in.
//! - [`config`], [`telemetry`], [`startup`], [`server`]: configuration,
//!   logging, the server's life cycle and its connections.

pub mod api;
pub mod config;
pub mod http;
pub mod server;
pub mod solver;
pub mod startup;
pub mod telemetry;
pub mod worker;
