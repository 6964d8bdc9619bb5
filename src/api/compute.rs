//! A bounded pool for CPU-heavy work, off the async runtime.
//!
//! At most `workers` computations run at once on tokio's blocking threads;
//! up to `queue` more wait for a worker. Past that a request is answered 503
//! with `Retry-After` at once. Each computation gets a [`Deadline`]: waiting
//! plus running past it is a 503, and the solver's loops stop by themselves.

use std::sync::Arc;
use std::time::{Duration, Instant};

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

    /// Runs `job` on a blocking thread within the deadline.
    pub async fn run<T, F>(&self, job: F) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce(&Deadline) -> Result<T, ApiError> + Send + 'static,
    {
        let Ok(admitted) = self.admission.clone().try_acquire_owned() else {
            self.metrics.rejected.inc();
            return Err(ApiError::unavailable(
                "overloaded",
                "The service is overloaded",
                "every worker is busy and the queue is full; retry shortly",
                1,
            ));
        };
        let started = Instant::now();
        let deadline = Deadline::after(self.deadline);
        let worker = tokio::time::timeout(self.deadline, self.workers.clone().acquire_owned())
            .await
            .map_err(|_| ApiError::deadline())?
            .map_err(|_| ApiError::internal("the compute pool is closed"))?;
        let metrics = self.metrics.clone();
        let handle = tokio::task::spawn_blocking(move || {
            let _held = (admitted, worker, InFlight::enter(metrics));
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
