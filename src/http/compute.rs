//! Where computations run: the server hands each POST to a worker process
//! ([`Dispatch`]); in the worker the handlers run it under the request's
//! [`Deadline`] ([`with_deadline`]).
//!
//! Admission comes after the body: a request takes one of the pool's
//! `workers + queue` places only once its whole body has arrived (within
//! `--body-timeout-secs`), so that slow or stalled senders hold a
//! connection, never a place. With no place left the answer is 503 at once.

use std::convert::Infallible;
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::task::{Context, Poll};
use std::time::Duration;

use axum::body::{Body, Bytes};
use axum::extract::{MatchedPath, Request};
use axum::http::{Extensions, Method, StatusCode};
use axum::response::{IntoResponse, Response};
use http_body_util::BodyExt;
use tower::{Layer, Service};

use super::problem::ApiError;
use crate::solver::Deadline;
use crate::worker::WorkerPool;

tokio::task_local! {
    /// The deadline of the request the worker is answering.
    static DEADLINE: Deadline;
}

/// Runs `fut` (a request through the handlers) under `deadline`.
pub async fn with_deadline<F: Future>(deadline: Deadline, fut: F) -> F::Output {
    DEADLINE.scope(deadline, fut).await
}

/// The deadline of the request being answered (none outside
/// [`with_deadline`]: tests of the handlers' helpers).
pub fn current_deadline() -> Deadline {
    DEADLINE
        .try_with(|d| *d)
        .unwrap_or_else(|_| Deadline::none())
}

/// The server's side of the computations.
#[derive(Clone)]
pub struct Front {
    pub pool: WorkerPool,
    /// Set once SIGTERM has arrived: `/ready` answers 503.
    pub draining: Arc<AtomicBool>,
    pub max_body_bytes: usize,
    pub max_arrow_body_bytes: usize,
    /// The paths that take an Arrow body (only they get its limit).
    pub arrow_paths: Arc<[String]>,
    pub body_timeout: Duration,
    /// Whether a POST to a path with a body is answered on the server
    /// itself (see [`crate::api::in_process`]), which may leave the body
    /// it parsed to decide in the request's extensions.
    pub in_process: fn(&str, &[u8], &mut Extensions) -> bool,
}

impl Front {
    /// Whether the server takes new work (`/ready`).
    pub fn ready(&self) -> bool {
        !self.draining.load(Ordering::Relaxed) && self.pool.can_take_work()
    }
}

/// Layer of [`Dispatch`].
#[derive(Clone)]
pub struct DispatchLayer(pub Arc<Front>);

impl<S> Layer<S> for DispatchLayer {
    type Service = Dispatch<S>;

    fn layer(&self, inner: S) -> Dispatch<S> {
        Dispatch {
            inner,
            front: self.0.clone(),
        }
    }
}

/// Route middleware on the server: a POST's body is read (limit and
/// timeout), admitted, and answered by a worker (or, when
/// [`Front::in_process`] says so, by the route); other methods go
/// straight on to the route, with no clone of the route or the front and
/// no boxed future (a `GET /health` is on this path).
#[derive(Clone)]
pub struct Dispatch<S> {
    inner: S,
    front: Arc<Front>,
}

impl<S> Service<Request> for Dispatch<S>
where
    S: Service<Request, Response = Response, Error = Infallible> + Clone + Send + 'static,
    S::Future: Send + 'static,
{
    type Response = Response;
    type Error = Infallible;
    type Future = Dispatched<S::Future>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Infallible>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, req: Request) -> Self::Future {
        if req.method() != Method::POST {
            return Dispatched::Route {
                inner: self.inner.call(req),
            };
        }
        // the service that was made ready answers; its clone waits for the next call
        let clone = self.inner.clone();
        let route = std::mem::replace(&mut self.inner, clone);
        let front = self.front.clone();
        Dispatched::Post {
            inner: Box::pin(async move { dispatch(&front, req, route).await }),
        }
    }
}

pin_project_lite::pin_project! {
    /// The answer of [`Dispatch`]: the route's own future, or a POST's.
    #[project = DispatchedProj]
    pub enum Dispatched<F> {
        Route { #[pin] inner: F },
        Post { inner: Pin<Box<dyn Future<Output = Response> + Send>> },
    }
}

impl<F> Future for Dispatched<F>
where
    F: Future<Output = Result<Response, Infallible>>,
{
    type Output = Result<Response, Infallible>;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        match self.project() {
            DispatchedProj::Route { inner } => inner.poll(cx),
            DispatchedProj::Post { inner } => inner.as_mut().poll(cx).map(Ok),
        }
    }
}

/// A POST through [`Dispatch`]: its body whole, then the route in
/// process or a worker.
async fn dispatch<S>(front: &Front, req: Request, mut route: S) -> Response
where
    S: Service<Request, Response = Response, Error = Infallible>,
{
    let takes_arrow = req
        .extensions()
        .get::<MatchedPath>()
        .is_some_and(|p| front.arrow_paths.iter().any(|a| a == p.as_str()));
    let limit = if takes_arrow && super::json::media_type(&req) == super::arrow::MEDIA_TYPE {
        (front.max_arrow_body_bytes, "--max-arrow-body-bytes")
    } else {
        (front.max_body_bytes, "--max-body-bytes")
    };
    let (mut parts, body) = req.into_parts();
    let body = match read_body(body, limit, front.body_timeout).await {
        Ok(b) => b,
        Err(e) => return e.into_response(),
    };
    let path = parts.extensions.get::<MatchedPath>().cloned();
    let in_process =
        path.is_some_and(|p| (front.in_process)(p.as_str(), &body, &mut parts.extensions));
    if in_process {
        let req = Request::from_parts(parts, Body::from(body));
        return match route.call(req).await {
            Ok(res) => res,
            Err(never) => match never {},
        };
    }
    let Some(_place) = front.pool.admit() else {
        front.pool.rejected();
        return ApiError::unavailable(
            "overloaded",
            "The service is overloaded",
            "every worker is busy and the queue is full; retry shortly",
            1,
        )
        .into_response();
    };
    let admitted_at = tokio::time::Instant::now();
    front
        .pool
        .call(&parts, body, admitted_at)
        .await
        .unwrap_or_else(IntoResponse::into_response)
}

/// A body limit in bytes and the flag that sets it.
type Limit = (usize, &'static str);

/// The whole body, at most `limit` bytes (413 past it), within `timeout`
/// (408 past it). A body that has already arrived whole (a small one
/// usually comes with its headers) is taken without arming the timer.
async fn read_body(body: Body, limit: Limit, timeout: Duration) -> Result<Bytes, ApiError> {
    let (limit, flag) = limit;
    let mut collect = std::pin::pin!(http_body_util::Limited::new(body, limit).collect());
    let at_once = std::future::poll_fn(|cx| Poll::Ready(collect.as_mut().poll(cx))).await;
    let collected = match at_once {
        Poll::Ready(done) => Ok(done),
        Poll::Pending => tokio::time::timeout(timeout, collect).await,
    };
    match collected {
        Err(_) => Err(ApiError::new(
            StatusCode::REQUEST_TIMEOUT,
            "body-timeout",
            "The request body was not sent in time",
            format!(
                "the whole body must arrive within {} s (--body-timeout-secs)",
                timeout.as_secs_f64()
            ),
        )),
        Ok(Err(e)) if e.is::<http_body_util::LengthLimitError>() => {
            Err(body_too_large(limit, flag))
        }
        Ok(Err(e)) => Err(ApiError::new(
            StatusCode::BAD_REQUEST,
            "unreadable-body",
            "The body could not be read",
            e.to_string(),
        )),
        Ok(Ok(collected)) => Ok(collected.to_bytes()),
    }
}

/// 413: the body is over `limit` (set by `flag`).
pub fn body_too_large(limit: usize, flag: &str) -> ApiError {
    ApiError::new(
        StatusCode::PAYLOAD_TOO_LARGE,
        "body-too-large",
        "The request body is too large",
        format!("the request body exceeds the limit of {limit} bytes ({flag})"),
    )
}
