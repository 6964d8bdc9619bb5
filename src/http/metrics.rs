//! Prometheus metrics: requests per route and status, latency, computations.

use std::sync::Arc;
use std::time::Instant;

use axum::extract::{MatchedPath, Request, State};
use axum::http::{HeaderValue, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use prometheus_client::registry::Registry;

/// Labels of the per-request metrics.
#[derive(Debug, Clone, PartialEq, Eq, Hash, EncodeLabelSet)]
pub struct RequestLabels {
    pub method: &'static str,
    pub route: String,
    pub status: u16,
}

/// The method label: one of a closed set, so that no client can grow the
/// metrics with method tokens of its own.
pub fn method_label(method: &axum::http::Method) -> &'static str {
    use axum::http::Method;
    const KNOWN: [(Method, &str); 7] = [
        (Method::GET, "GET"),
        (Method::POST, "POST"),
        (Method::HEAD, "HEAD"),
        (Method::OPTIONS, "OPTIONS"),
        (Method::PUT, "PUT"),
        (Method::DELETE, "DELETE"),
        (Method::PATCH, "PATCH"),
    ];
    KNOWN
        .iter()
        .find(|(m, _)| m == method)
        .map_or("other", |(_, l)| l)
}

/// Why a worker process was replaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Replaced {
    /// Its computation ran past the deadline.
    Deadline,
    /// Its computation needed more than the memory budget.
    Memory,
    /// It ended otherwise (a crash).
    Crash,
    /// Its client went away before the answer.
    Abandoned,
    /// It kept too much memory after an answer.
    Recycled,
}

impl Replaced {
    pub fn as_str(self) -> &'static str {
        match self {
            Replaced::Deadline => "deadline",
            Replaced::Memory => "memory",
            Replaced::Crash => "crash",
            Replaced::Abandoned => "abandoned",
            Replaced::Recycled => "recycled",
        }
    }
}

/// Label of the replacement counter.
#[derive(Debug, Clone, PartialEq, Eq, Hash, EncodeLabelSet)]
pub struct ReasonLabel {
    pub reason: &'static str,
}

fn latency_histogram() -> Histogram {
    Histogram::new(exponential_buckets(0.0005, 2.0, 16))
}

/// Every metric of the service and their registry.
pub struct Metrics {
    registry: Registry,
    pub requests: Family<RequestLabels, Counter>,
    pub latency: Family<RequestLabels, Histogram, fn() -> Histogram>,
    pub in_flight: Gauge,
    pub rejected: Counter,
    pub workers: Gauge,
    pub workers_replaced: Family<ReasonLabel, Counter>,
}

impl Metrics {
    /// Registers all metrics.
    pub fn new() -> Self {
        let mut registry = Registry::with_prefix("vibration");
        let requests = Family::<RequestLabels, Counter>::default();
        let latency = Family::<RequestLabels, Histogram, fn() -> Histogram>::new_with_constructor(
            latency_histogram,
        );
        let in_flight = Gauge::default();
        let rejected = Counter::default();
        let workers = Gauge::default();
        let workers_replaced = Family::<ReasonLabel, Counter>::default();
        registry.register(
            "worker_processes",
            "Worker processes alive",
            workers.clone(),
        );
        registry.register(
            "workers_replaced",
            "Worker processes killed or lost and started anew, by reason",
            workers_replaced.clone(),
        );
        registry.register("http_requests", "HTTP requests answered", requests.clone());
        registry.register(
            "http_request_duration_seconds",
            "Time to answer an HTTP request",
            latency.clone(),
        );
        registry.register(
            "computations_in_flight",
            "Computations running in a worker process",
            in_flight.clone(),
        );
        registry.register(
            "computations_rejected",
            "Computations refused because the pool and its queue were full",
            rejected.clone(),
        );
        Self {
            registry,
            requests,
            latency,
            in_flight,
            rejected,
            workers,
            workers_replaced,
        }
    }

    /// Counts a replaced worker.
    pub fn replaced(&self, reason: Replaced) {
        self.workers_replaced
            .get_or_create(&ReasonLabel {
                reason: reason.as_str(),
            })
            .inc();
    }

    /// The metrics in Prometheus text format.
    pub fn encode(&self) -> String {
        let mut out = String::new();
        let _ = prometheus_client::encoding::text::encode(&mut out, &self.registry);
        out
    }
}

impl Default for Metrics {
    fn default() -> Self {
        Self::new()
    }
}

/// Middleware recording each request under its route template, with one
/// log line at `info` (method, route, status, duration, request id).
pub async fn track(State(metrics): State<Arc<Metrics>>, req: Request, next: Next) -> Response {
    let started = Instant::now();
    let method = method_label(req.method());
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_owned(), |p| p.as_str().to_owned());
    let id = super::request_id::of(&req);
    let res = next.run(req).await;
    let status = res.status().as_u16();
    tracing::info!(
        method,
        route = route.as_str(),
        status,
        duration_ms = started.elapsed().as_secs_f64() * 1e3,
        request_id = id.as_str(),
        "request"
    );
    let labels = RequestLabels {
        method,
        route,
        status,
    };
    metrics.requests.get_or_create(&labels).inc();
    metrics
        .latency
        .get_or_create(&labels)
        .observe(started.elapsed().as_secs_f64());
    res
}

/// Body of `GET /metrics`.
pub fn render(metrics: &Metrics) -> Response {
    let mut res = metrics.encode().into_response();
    res.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/openmetrics-text; version=1.0.0; charset=utf-8"),
    );
    res
}
