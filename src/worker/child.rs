//! The worker's side: read a request, run the handlers on it, write the
//! answer; until the server closes the input.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter};
use std::os::fd::FromRawFd;
use std::process::ExitCode;
use std::time::Duration;

use axum::Router;
use axum::body::{Body, Bytes};
use axum::http::Request;
use http_body_util::BodyExt;
use tower::ServiceExt;

use super::budget;
use super::protocol::{self, AnswerHead, RequestHead, WorkerSettings};
use crate::api;
use crate::config::LogFormat;
use crate::http::problem::ApiError;
use crate::solver::linalg::lapack;

/// Takes this process's standard output for the frames and points file
/// descriptor 1 at standard error, so that nothing else can write into a
/// frame.
fn frame_output() -> std::io::Result<File> {
    // SAFETY: dup and dup2 on the process's own standard descriptors.
    unsafe {
        let fd = libc::dup(1);
        if fd < 0 || libc::dup2(2, 1) < 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(File::from_raw_fd(fd))
    }
}

/// Dies with the server: SIGKILL when the parent exits.
fn follow_parent() {
    #[cfg(target_os = "linux")]
    // SAFETY: prctl with PR_SET_PDEATHSIG takes a signal number.
    unsafe {
        libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
    }
}

/// Stack of the thread that answers the requests: far above what the
/// service's own bounded recursions need (expressions nest at most 64
/// levels), for code it does not control. Untouched pages cost nothing.
const STACK_BYTES: usize = 256 << 20;

/// Entry point of `vibration-service worker`.
pub fn run() -> ExitCode {
    follow_parent();
    let served = std::thread::Builder::new()
        .name("worker".into())
        .stack_size(STACK_BYTES)
        .spawn(serve)
        .map_err(|e| e.to_string())
        .and_then(|t| {
            t.join()
                .map_err(|_| "the worker thread panicked".to_owned())
        });
    match served.and_then(|r| r.map_err(|e| e.to_string())) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vibration-service worker: {e}");
            ExitCode::FAILURE
        }
    }
}

fn serve() -> std::io::Result<()> {
    let mut output = BufWriter::new(frame_output()?);
    let mut input = BufReader::new(std::io::stdin().lock());
    let mut line = String::new();
    input.read_line(&mut line)?;
    if line.is_empty() {
        return Ok(());
    }
    let settings: WorkerSettings = serde_json::from_str(&line)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
    let format = if settings.log_json {
        LogFormat::Json
    } else {
        LogFormat::Text
    };
    crate::telemetry::init(format, &settings.log);
    let choice = settings.lapack.parse().unwrap_or(lapack::Choice::Auto);
    lapack::init(&choice).map_err(std::io::Error::other)?;
    let router = api::worker_router(&settings);
    crate::solver::linalg::scratch::reserve();
    budget::enter(settings.memory_budget_bytes)?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()?;
    protocol::write_frame(&mut output, &protocol::Hello::new(), &[])?;
    while let Some((head, body)) =
        protocol::read_frame::<RequestHead>(&mut input, settings.max_body_bytes)?
    {
        let large = body.len() >= LARGE_BYTES;
        let (mut head, body) = runtime.block_on(answer(&router, head, body));
        let settled = large || body.len() >= LARGE_BYTES;
        if settled {
            head.resident_bytes = budget::settle();
        }
        protocol::write_frame(&mut output, &head, &body)?;
        drop(body);
        if settled && input.buffer().is_empty() {
            budget::trim_when_idle(TRIM_WHEN_IDLE_FOR);
        }
    }
    Ok(())
}

/// A request or answer from this size on may have grown the heap: the
/// worker then settles it (`budget::settle`) and reports its resident
/// memory.
const LARGE_BYTES: usize = 1 << 20;

/// After a large request, the freed memory the worker kept
/// (`budget::settle`) is handed back once no request has come for this
/// long: kept for back-to-back requests, not held while idle.
const TRIM_WHEN_IDLE_FOR: Duration = Duration::from_millis(500);

/// Runs one request through the handlers; the answer's body as the
/// handler wrote it (one buffer, not copied).
async fn answer(router: &Router, head: RequestHead, body: Vec<u8>) -> (AnswerHead, Bytes) {
    let deadline = crate::solver::Deadline::after(Duration::from_millis(head.deadline_ms));
    let res = match request(head, body) {
        Ok(req) => {
            let call = router.clone().oneshot(req);
            match crate::http::compute::with_deadline(deadline, call).await {
                Ok(res) => res,
                Err(never) => match never {},
            }
        }
        Err(e) => axum::response::IntoResponse::into_response(e),
    };
    let (parts, body) = res.into_parts();
    let body = match body.collect().await {
        Ok(b) => b.to_bytes(),
        Err(_) => Bytes::new(),
    };
    let headers = protocol::header_pairs(&parts.headers);
    let head = AnswerHead {
        status: parts.status.as_u16(),
        headers,
        resident_bytes: 0,
    };
    (head, body)
}

fn request(head: RequestHead, body: Vec<u8>) -> Result<Request<Body>, ApiError> {
    let bad =
        |what: &str| ApiError::internal(format!("the server sent a request with a bad {what}"));
    let mut req = Request::builder()
        .method(head.method.as_str())
        .uri(head.uri.as_str())
        .body(Body::from(body))
        .map_err(|_| bad("method or URI"))?;
    protocol::append_headers(head.headers, req.headers_mut());
    Ok(req)
}
