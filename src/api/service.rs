//! Service routes: health, metrics, the OpenAPI document, fallbacks.

use axum::Json;
use axum::extract::State;
use axum::http::{StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use super::AppState;
use crate::http::problem::ApiError;
use crate::solver::linalg::lapack;

/// Health report.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// Always "ok" while the service answers.
    #[schema(example = "ok")]
    pub status: &'static str,
    /// Version of the service.
    pub version: &'static str,
    /// The LAPACK loaded for the dense symmetric eigenproblems from 300
    /// DOFs (`--lapack`); null when faer does all the work.
    #[schema(example = "libopenblas.so.0")]
    pub lapack: Option<&'static str>,
}

/// Liveness: answers at once, even while every worker is busy.
///
/// Also reports the version and the LAPACK loaded. It does not ask a
/// worker: use `/ready` to learn whether computations are taken.
#[utoipa::path(get, path = "/health", tag = "service",
    responses((status = 200, description = "The service is up", body = Health)))]
pub async fn health() -> Json<Health> {
    Json(Health {
        status: "ok",
        version: env!("CARGO_PKG_VERSION"),
        lapack: lapack::get().map(|l| l.name.as_str()),
    })
}

/// Readiness report.
#[derive(Debug, Serialize, ToSchema)]
pub struct Readiness {
    /// "ready", or why not: "draining" after SIGTERM, "busy" when no
    /// worker process can take work (all busy with a full queue, or being
    /// restarted).
    #[schema(example = "ready")]
    pub status: String,
}

/// Readiness: 200 while the service takes new computations.
///
/// 503 while no worker can take work and while draining after SIGTERM, so
/// that a load balancer sends the traffic elsewhere.
#[utoipa::path(get, path = "/ready", tag = "service",
    responses(
        (status = 200, description = "New computations are taken", body = Readiness),
        (status = 503, description = "Busy or draining", body = Readiness)))]
pub async fn ready(State(app): State<AppState>) -> (StatusCode, Json<Readiness>) {
    let status = match &app.front {
        Some(front) if front.draining.load(std::sync::atomic::Ordering::Relaxed) => "draining",
        Some(front) if !front.ready() => "busy",
        _ => "ready",
    };
    let code = if status == "ready" {
        StatusCode::OK
    } else {
        StatusCode::SERVICE_UNAVAILABLE
    };
    (
        code,
        Json(Readiness {
            status: status.into(),
        }),
    )
}

/// Prometheus metrics in the OpenMetrics text format.
///
/// Requests and latency per route and status, computations in flight and
/// rejected. An instance started with --metrics-bind serves them on that
/// address instead, and answers 404 here.
#[utoipa::path(get, path = "/metrics", tag = "service",
    responses((status = 200, description = "Metrics in text format",
        content_type = "application/openmetrics-text", body = String),
        (status = 404, description = "Served on the --metrics-bind address instead",
        content_type = "application/problem+json", body = crate::http::problem::Problem)))]
pub async fn metrics(State(app): State<AppState>, uri: Uri) -> Response {
    if !app.metrics_here {
        return not_found(uri).await.into_response();
    }
    crate::http::metrics::render(&app.metrics)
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
