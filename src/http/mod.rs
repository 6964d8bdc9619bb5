//! The HTTP plumbing under the endpoints of [`crate::api`]: bearer-token
//! authentication, per-client rate limiting, the JSON
//! extractor and its strict deserializer, problem details and the field
//! checks that build them, content encoding, the compute pool's front,
//! metrics, request ids, the finite-number guard, the static files, and the
//! columnar forms of answers (CSV, Arrow IPC).

pub mod arrow;
pub mod assets;
pub mod auth;
pub mod compute;
pub mod cors;
pub mod csv;
pub mod encoding;
pub mod finite;
pub mod finite_json;
pub mod json;
pub mod metrics;
pub mod objects;
pub mod problem;
pub mod rate_limit;
pub mod request_id;
pub mod table;
pub mod uff;
pub mod validate;
