//! The server's side of the workers: a fixed set of child processes, each
//! leased to one request at a time and killed when that request runs past
//! its deadline, breaks its pipe or is abandoned by its client.

use std::path::PathBuf;
use std::process::{ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::body::{Body, Bytes};
use axum::http::{StatusCode, request};
use axum::response::Response;
use tokio::io::{AsyncWriteExt, BufReader, BufWriter};
use tokio::process::{Child, ChildStdin, ChildStdout, Command};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};
use tokio::time::Instant;

use super::budget::OUT_OF_BUDGET;
use super::protocol::{self, AnswerHead, RequestHead, WorkerSettings};
use crate::http::metrics::{Metrics, Replaced};
use crate::http::problem::ApiError;

/// Time a worker gets past the deadline to answer its own 503 (its loops
/// check the deadline) before it is killed.
const SLACK: Duration = Duration::from_millis(250);

/// A worker whose resident memory after an answer is above this is
/// replaced, so that memory a large request took is given back.
const RECYCLE_ABOVE_BYTES: u64 = 512 << 20;

/// Time a new worker has to say it is ready.
const START_WITHIN: Duration = Duration::from_secs(10);

/// How to start a worker.
#[derive(Debug, Clone)]
pub struct Spawn {
    /// The executable (this binary).
    pub exe: PathBuf,
    /// Its settings, sent as the first line of its input.
    pub settings: WorkerSettings,
    /// BLAS and rayon threads of each worker.
    pub threads: usize,
}

struct Worker {
    child: Child,
    input: BufWriter<ChildStdin>,
    output: BufReader<ChildStdout>,
}

impl Worker {
    async fn start(spawn: &Spawn) -> std::io::Result<Self> {
        let threads = spawn.threads.to_string();
        let mut child = Command::new(&spawn.exe)
            .arg("worker")
            .env("OPENBLAS_NUM_THREADS", &threads)
            .env("RAYON_NUM_THREADS", &threads)
            .env("OMP_NUM_THREADS", &threads)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .kill_on_drop(true)
            .spawn()?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            return Err(std::io::Error::other("the worker has no pipes"));
        };
        widen(&stdin);
        widen(&stdout);
        let mut input = BufWriter::new(stdin);
        let mut line = serde_json::to_vec(&spawn.settings).map_err(std::io::Error::other)?;
        line.push(b'\n');
        input.write_all(&line).await?;
        input.flush().await?;
        let mut output = BufReader::new(stdout);
        let hello = tokio::time::timeout(
            START_WITHIN,
            protocol::receive_frame::<protocol::Hello>(&mut output, 0),
        )
        .await;
        match hello {
            Ok(Ok((hello, _))) if hello == protocol::Hello::new() => Ok(Self {
                child,
                input,
                output,
            }),
            Ok(Ok((hello, _))) => Err(std::io::Error::other(format!(
                "{} is a worker of version {}, not {}",
                spawn.exe.display(),
                hello.version,
                env!("CARGO_PKG_VERSION")
            ))),
            _ => Err(std::io::Error::other(format!(
                "{} did not start as a worker within {START_WITHIN:?}",
                spawn.exe.display()
            ))),
        }
    }
}

/// Pipe capacity asked for: 1 MiB (Linux's default limit for an
/// unprivileged process) instead of 64 KiB, so that a worker writes a
/// megabytes answer in 1 MiB steps, not 64 KiB ones with a wake-up of the
/// server each.
const PIPE_BYTES: libc::c_int = 1 << 20;

/// Asks for [`PIPE_BYTES`] of pipe buffer; where the system refuses, the
/// pipe keeps its size (only slower).
fn widen(pipe: &impl std::os::fd::AsRawFd) {
    // SAFETY: F_SETPIPE_SZ on a descriptor this process owns changes only
    // the pipe's capacity; an error leaves it as it was
    unsafe {
        libc::fcntl(pipe.as_raw_fd(), libc::F_SETPIPE_SZ, PIPE_BYTES);
    }
}

struct Inner {
    spawn: Spawn,
    idle: Mutex<Vec<Worker>>,
    /// One permit per idle worker.
    ready: Semaphore,
    /// Requests admitted (running or waiting): workers + queue.
    admission: Arc<Semaphore>,
    /// Workers started and not killed.
    alive: AtomicUsize,
    deadline: Duration,
    max_answer_bytes: usize,
    metrics: Arc<Metrics>,
}

/// The pool; cheap to clone.
#[derive(Clone)]
pub struct WorkerPool(Arc<Inner>);

/// A place among the admitted requests, held until the answer is ready.
pub struct Admitted(#[allow(dead_code)] OwnedSemaphorePermit);

impl WorkerPool {
    /// Starts `workers` processes with a waiting room of `queue`.
    pub async fn start(
        spawn: Spawn,
        workers: usize,
        queue: usize,
        deadline: Duration,
        metrics: Arc<Metrics>,
    ) -> std::io::Result<Self> {
        let mut idle = Vec::with_capacity(workers);
        for _ in 0..workers {
            idle.push(Worker::start(&spawn).await?);
        }
        metrics.workers.set(workers as i64);
        Ok(Self(Arc::new(Inner {
            max_answer_bytes: spawn.settings.max_answer_bytes,
            spawn,
            idle: Mutex::new(idle),
            ready: Semaphore::new(workers),
            admission: Arc::new(Semaphore::new(workers + queue)),
            alive: AtomicUsize::new(workers),
            deadline,
            metrics,
        })))
    }

    /// A place for one more request, or `None` when every worker is busy
    /// and the queue is full.
    pub fn admit(&self) -> Option<Admitted> {
        self.0
            .admission
            .clone()
            .try_acquire_owned()
            .ok()
            .map(Admitted)
    }

    /// Counts a request turned away for want of a place.
    pub fn rejected(&self) {
        self.0.metrics.rejected.inc();
    }

    /// Whether a new request would be taken: a worker is alive and the
    /// queue has room.
    pub fn can_take_work(&self) -> bool {
        self.0.alive.load(Ordering::Relaxed) > 0 && self.0.admission.available_permits() > 0
    }

    /// Hands the request to a worker and waits for its answer, at most
    /// until the deadline counted from `admitted_at`.
    pub async fn call(
        &self,
        parts: &request::Parts,
        body: Bytes,
        admitted_at: Instant,
    ) -> Result<Response, ApiError> {
        let deadline = admitted_at + self.0.deadline;
        let permit = tokio::time::timeout_at(deadline, self.0.ready.acquire())
            .await
            .map_err(|_| ApiError::deadline())?
            .map_err(|_| ApiError::internal("the worker pool is closed"))?;
        permit.forget();
        let Some(worker) = self.0.idle.lock().ok().and_then(|mut idle| idle.pop()) else {
            self.0.ready.add_permits(1);
            return Err(ApiError::internal("no idle worker behind a ready permit"));
        };
        let mut lease = Lease::new(self.clone(), worker);
        let head = RequestHead {
            method: parts.method.to_string(),
            uri: parts.uri.to_string(),
            headers: protocol::header_pairs(&parts.headers),
            deadline_ms: deadline
                .saturating_duration_since(Instant::now())
                .as_millis() as u64,
        };
        let max = self.0.max_answer_bytes + protocol::MAX_HEAD_BYTES;
        let exchange = async {
            let w = lease.worker();
            protocol::send_frame(&mut w.input, &head, &body).await?;
            protocol::receive_frame::<AnswerHead>(&mut w.output, max).await
        };
        let exchanged = tokio::time::timeout_at(deadline + SLACK, exchange).await;
        match exchanged {
            Ok(Ok((head, body))) => {
                if head.resident_bytes > RECYCLE_ABOVE_BYTES {
                    lease.replace(Replaced::Recycled);
                } else {
                    lease.give_back();
                }
                Ok(answer(head, body))
            }
            Ok(Err(e)) => Err(lease.failed(e).await),
            Err(_) => {
                lease.replace(Replaced::Deadline);
                Err(ApiError::deadline())
            }
        }
    }

    fn put_back(&self, worker: Worker) {
        if let Ok(mut idle) = self.0.idle.lock() {
            idle.push(worker);
            self.0.ready.add_permits(1);
        }
    }

    /// Kills `worker` and starts another in its place, in the background.
    fn replace(&self, mut worker: Worker, reason: Replaced) {
        let _ = worker.child.start_kill();
        self.0.alive.fetch_sub(1, Ordering::Relaxed);
        self.0.metrics.replaced(reason);
        tracing::warn!(reason = reason.as_str(), "replacing a worker");
        let pool = self.clone();
        tokio::spawn(async move {
            let _ = worker.child.wait().await;
            drop(worker);
            let mut pause = Duration::from_millis(50);
            loop {
                match Worker::start(&pool.0.spawn).await {
                    Ok(fresh) => {
                        pool.0.alive.fetch_add(1, Ordering::Relaxed);
                        pool.count_alive();
                        pool.put_back(fresh);
                        return;
                    }
                    Err(e) => {
                        tracing::error!(error = %e, "cannot start a worker; retrying");
                        tokio::time::sleep(pause).await;
                        pause = (pause * 2).min(Duration::from_secs(5));
                    }
                }
            }
        });
        self.count_alive();
    }

    fn count_alive(&self) {
        let alive = self.0.alive.load(Ordering::Relaxed);
        self.0.metrics.workers.set(alive as i64);
    }
}

/// A worker lent to one request. Dropped without being given back (the
/// client went away mid-computation), the worker is killed and replaced,
/// so that no computation outlives its request.
struct Lease {
    pool: WorkerPool,
    worker: Option<Worker>,
}

impl Lease {
    fn new(pool: WorkerPool, worker: Worker) -> Self {
        pool.0.metrics.in_flight.inc();
        Self {
            pool,
            worker: Some(worker),
        }
    }

    fn worker(&mut self) -> &mut Worker {
        self.worker
            .as_mut()
            .expect("a lease holds its worker until it ends")
    }

    fn give_back(mut self) {
        if let Some(w) = self.worker.take() {
            self.pool.put_back(w);
        }
    }

    fn replace(mut self, reason: Replaced) {
        if let Some(w) = self.worker.take() {
            self.pool.replace(w, reason);
        }
    }

    /// The worker broke the exchange: how it ended, as a problem.
    async fn failed(mut self, error: std::io::Error) -> ApiError {
        let Some(mut w) = self.worker.take() else {
            return ApiError::internal("the worker was lost");
        };
        let status = tokio::time::timeout(Duration::from_secs(1), w.child.wait())
            .await
            .ok()
            .and_then(Result::ok);
        let (reason, problem) = match status {
            Some(s) if s.code() == Some(OUT_OF_BUDGET) => (
                Replaced::Memory,
                memory_budget(self.pool.0.spawn.settings.memory_budget_bytes),
            ),
            other => {
                tracing::error!(error = %error, status = ?other.map(describe), "a worker failed");
                (
                    Replaced::Crash,
                    ApiError::internal("the computation ended its worker abnormally"),
                )
            }
        };
        self.pool.replace(w, reason);
        problem
    }
}

impl Drop for Lease {
    fn drop(&mut self) {
        self.pool.0.metrics.in_flight.dec();
        if let Some(w) = self.worker.take() {
            self.pool.replace(w, Replaced::Abandoned);
        }
    }
}

fn describe(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exit {code}"),
        (_, Some(sig)) => format!("signal {sig}"),
        _ => "unknown".into(),
    }
}

/// 422: the computation needed more memory than its budget.
pub fn memory_budget(bytes: u64) -> ApiError {
    ApiError::new(
        StatusCode::UNPROCESSABLE_ENTITY,
        "memory-budget-exceeded",
        "The computation exceeds its memory budget",
        format!(
            "the computation needs more than its memory budget of {bytes} bytes (--memory-budget-bytes); ask for a smaller model, fewer points or fewer outputs"
        ),
    )
}

/// The worker's answer as a response.
fn answer(head: AnswerHead, body: Vec<u8>) -> Response {
    let mut res = Response::new(Body::from(body));
    *res.status_mut() =
        StatusCode::from_u16(head.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    protocol::append_headers(head.headers, res.headers_mut());
    res
}
