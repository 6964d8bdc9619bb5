//! Service routes: health, metrics, the OpenAPI document, fallbacks.

use axum::Json;
use axum::extract::State;
use axum::http::{StatusCode, Uri};
use axum::response::Response;
use serde::Serialize;
use utoipa::ToSchema;

use super::AppState;
use super::problem::ApiError;
use crate::solver::linalg::lapack;

/// Health report.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// Always "ok" while the service answers.
    #[schema(example = "ok")]
    pub status: String,
    /// Version of the service.
    pub version: String,
    /// The LAPACK loaded for the dense symmetric eigenproblems from 300
    /// DOFs (`--lapack`); null when faer does all the work.
    #[schema(example = "libopenblas.so.0")]
    pub lapack: Option<String>,
}

/// Liveness: answers at once, even while every worker is busy.
#[utoipa::path(get, path = "/health", tag = "service",
    responses((status = 200, description = "The service is up", body = Health)))]
pub async fn health() -> Json<Health> {
    Json(Health {
        status: "ok".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        lapack: lapack::get().map(|l| l.name.clone()),
    })
}

/// Prometheus metrics (OpenMetrics text): requests and latency per route
/// and status, computations in flight and rejected.
#[utoipa::path(get, path = "/metrics", tag = "service",
    responses((status = 200, description = "Metrics in text format",
        content_type = "application/openmetrics-text", body = String)))]
pub async fn metrics(State(app): State<AppState>) -> Response {
    super::metrics::render(&app.metrics)
}

/// 404 for every unknown route.
pub async fn not_found(uri: Uri) -> ApiError {
    ApiError::new(
        StatusCode::NOT_FOUND,
        "not-found",
        "Not found",
        format!("no route {}; see /docs for the API", uri.path()),
    )
}

/// 405 for a known route with the wrong method.
pub async fn method_not_allowed() -> ApiError {
    ApiError::new(
        StatusCode::METHOD_NOT_ALLOWED,
        "method-not-allowed",
        "Method not allowed",
        "this route does not answer that method; see /docs",
    )
}
