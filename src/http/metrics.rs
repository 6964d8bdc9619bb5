//! Prometheus metrics: requests per route and status, latency, computations.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll, ready};
use std::time::Instant;

use axum::extract::{MatchedPath, Request};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use prometheus_client::registry::Registry;
use tower::{Layer, Service};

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
    pub rate_limited: Counter,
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
        let rate_limited = Counter::default();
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
        registry.register(
            "http_requests_rate_limited",
            "Requests refused with 429 by the per-client rate limit",
            rate_limited.clone(),
        );
        Self {
            registry,
            requests,
            latency,
            in_flight,
            rejected,
            rate_limited,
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

/// Layer of [`Track`].
#[derive(Clone)]
pub struct TrackLayer(pub Arc<Metrics>);

impl<S> Layer<S> for TrackLayer {
    type Service = Track<S>;

    fn layer(&self, inner: S) -> Track<S> {
        Track {
            inner,
            metrics: self.0.clone(),
        }
    }
}

/// Middleware recording each request under its route template, with one
/// log line at `info` (method, route, status, duration, request id). A
/// plain service (no boxed future, no clone of the inner service), since
/// it is on the path of every request.
#[derive(Clone)]
pub struct Track<S> {
    inner: S,
    metrics: Arc<Metrics>,
}

impl<S> Service<Request> for Track<S>
where
    S: Service<Request, Response = Response>,
{
    type Response = Response;
    type Error = S::Error;
    type Future = Tracked<S::Future>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, req: Request) -> Self::Future {
        let seen = Seen {
            started: Instant::now(),
            method: method_label(req.method()),
            route: req.extensions().get::<MatchedPath>().cloned(),
            id: super::request_id::of(&req),
            trace: super::request_id::traceparent(&req),
            metrics: self.metrics.clone(),
        };
        Tracked {
            inner: self.inner.call(req),
            seen: Some(seen),
        }
    }
}

/// What [`Track`] notes of a request before its answer.
struct Seen {
    started: Instant,
    method: &'static str,
    route: Option<MatchedPath>,
    id: String,
    /// The W3C `traceparent`, when the client sent a well-formed one.
    trace: Option<String>,
    metrics: Arc<Metrics>,
}

impl Seen {
    /// Logs and counts the answer.
    fn record(self, status: u16) {
        let route = self.route.as_ref().map_or("unmatched", MatchedPath::as_str);
        let seconds = self.started.elapsed().as_secs_f64();
        tracing::info!(
            method = self.method,
            route,
            status,
            duration_ms = seconds * 1e3,
            request_id = self.id.as_str(),
            traceparent = self.trace.as_deref().unwrap_or("-"),
            "request"
        );
        let labels = RequestLabels {
            method: self.method,
            route: route.to_owned(),
            status,
        };
        self.metrics.requests.get_or_create(&labels).inc();
        self.metrics.latency.get_or_create(&labels).observe(seconds);
    }
}

pin_project_lite::pin_project! {
    /// The answer of [`Track`].
    pub struct Tracked<F> {
        #[pin]
        inner: F,
        seen: Option<Seen>,
    }
}

impl<F, E> Future for Tracked<F>
where
    F: Future<Output = Result<Response, E>>,
{
    type Output = F::Output;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let this = self.project();
        let res = ready!(this.inner.poll(cx));
        if let (Ok(res), Some(seen)) = (&res, this.seen.take()) {
            seen.record(res.status().as_u16());
        }
        Poll::Ready(res)
    }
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
