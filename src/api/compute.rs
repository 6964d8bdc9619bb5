//! A bounded pool for CPU-heavy work, off the async runtime.
//!
//! At most `workers` computations run at once on tokio's blocking threads;
//! up to `queue` more wait for a worker. Past that a request is answered 503
//! with `Retry-After` at once: [`admission`] decides before the body is read,
//! so that an overloaded server spends nothing on requests it turns away
//! (parsing a large model took the CPU from the admitted ones and held up
//! `/health`; benches/load.rs). Each computation gets a [`Deadline`]: waiting
//! plus running past it is a 503, and the solver's loops stop by themselves.

use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::extract::{Request, State};
use axum::http::Method;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use tokio::sync::Semaphore;

use super::metrics::Metrics;
use super::problem::ApiError;
use crate::solver::Deadline;

/// Counts a computation in flight until dropped (also when the job panics).
struct InFlight(Arc<Metrics>);

impl InFlight {
    fn enter(metrics: Arc<Metrics>) -> Self {
        metrics.in_flight.inc();
        Self(metrics)
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        self.0.in_flight.dec();
    }
}

/// The pool; cheap to clone.
#[derive(Clone)]
pub struct ComputePool {
    admission: Arc<Semaphore>,
    workers: Arc<Semaphore>,
    deadline: Duration,
    metrics: Arc<Metrics>,
}

impl ComputePool {
    /// A pool of `workers` with a waiting room of `queue` and a deadline.
    pub fn new(workers: usize, queue: usize, deadline: Duration, metrics: Arc<Metrics>) -> Self {
        Self {
            admission: Arc::new(Semaphore::new(workers + queue)),
            workers: Arc::new(Semaphore::new(workers)),
            deadline,
            metrics,
        }
    }

    /// Runs `job` on a blocking thread within the deadline (the request was
    /// admitted by [`admission`]).
    pub async fn run<T, F>(&self, job: F) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce(&Deadline) -> Result<T, ApiError> + Send + 'static,
    {
        let started = Instant::now();
        let deadline = Deadline::after(self.deadline);
        let worker = tokio::time::timeout(self.deadline, self.workers.clone().acquire_owned())
            .await
            .map_err(|_| ApiError::deadline())?
            .map_err(|_| ApiError::internal("the compute pool is closed"))?;
        let metrics = self.metrics.clone();
        let handle = tokio::task::spawn_blocking(move || {
            let _held = (worker, InFlight::enter(metrics));
            job(&deadline)
        });
        let left = self.deadline.saturating_sub(started.elapsed());
        match tokio::time::timeout(left, handle).await {
            Err(_) => Err(ApiError::deadline()),
            Ok(Err(join)) => {
                tracing::error!(error = %join, "computation panicked");
                Err(ApiError::internal("the computation failed unexpectedly"))
            }
            Ok(Ok(result)) => result,
        }
    }
}

/// Middleware: every POST (the computations) takes one of the pool's
/// `workers + queue` places before its body is parsed, and keeps it until
/// its response is ready. With none left it is answered 503 at once; its
/// body (up to `max_body_bytes`) is read and dropped unparsed, so that the
/// client, still sending, gets the answer rather than a broken pipe.
pub async fn admission(
    State((pool, max_body_bytes)): State<(ComputePool, usize)>,
    req: Request,
    next: Next,
) -> Response {
    if req.method() != Method::POST {
        return next.run(req).await;
    }
    let Ok(_place) = pool.admission.clone().try_acquire_owned() else {
        pool.metrics.rejected.inc();
        drain(req.into_body(), max_body_bytes).await;
        return ApiError::unavailable(
            "overloaded",
            "The service is overloaded",
            "every worker is busy and the queue is full; retry shortly",
            1,
        )
        .into_response();
    };
    next.run(req).await
}

/// Reads and drops a body's frames, up to `limit` bytes.
async fn drain(mut body: axum::body::Body, limit: usize) {
    use http_body_util::BodyExt;
    let mut read = 0;
    while read <= limit {
        match body.frame().await {
            Some(Ok(frame)) => read += frame.data_ref().map_or(0, |d| d.len()),
            _ => return,
        }
    }
}
