//! The binary itself: start-up flags, JSON logs (with the W3C traceparent),
//! the healthcheck subcommand,
//! the openapi subcommand and graceful shutdown on SIGTERM.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_vibration-service");

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn healthcheck(addr: &str) -> bool {
    Command::new(BIN)
        .args(["healthcheck", "--bind", addr])
        .status()
        .unwrap()
        .success()
}

#[test]
fn openapi_subcommand_prints_the_document() {
    let out = Command::new(BIN).arg("openapi").output().unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        vibration_service::api::openapi_json()
    );
}

/// Waits (at most ~4 s) until the server at `addr` has a computation in
/// flight.
async fn computation_in_flight(addr: &str) {
    let metrics = format!("http://{addr}/metrics");
    for _ in 0..2000 {
        let m = reqwest::get(&metrics).await.unwrap().text().await.unwrap();
        if m.lines()
            .any(|l| l.starts_with("vibration_computations_in_flight 1"))
        {
            return;
        }
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
}

#[tokio::test]
async fn sigterm_lets_the_in_flight_request_finish() {
    let addr = format!("127.0.0.1:{}", free_port());
    assert!(!healthcheck(&addr), "nothing should listen on {addr} yet");
    let mut child = Command::new(BIN)
        .env("VIBRATION_BIND", &addr)
        .env("VIBRATION_LOG_FORMAT", "json")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    // every start-up line is JSON at INFO; the listener is bound once the
    // "listening" line is out (the LAPACK line comes before the bind)
    for line in log_until(&mut stderr, "vibration-service listening") {
        assert_eq!(line["level"], "INFO", "{line}");
    }
    assert!(healthcheck(&addr));

    // a request that takes a while, then SIGTERM while it runs
    let body = serde_json::json!({"system": {"mass": 1, "stiffness": 100},
        "initial": {"displacement": 1}, "time": {"start": 0, "end": 100, "samples": 1_000_000}});
    let url = format!("http://{addr}/v1/sdof/free-response");
    let slow =
        tokio::spawn(async move { reqwest::Client::new().post(url).json(&body).send().await });
    computation_in_flight(&addr).await;
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let res = slow
        .await
        .unwrap()
        .expect("the in-flight request was cut off");
    assert_eq!(res.status(), 200);
    let text = res.text().await.unwrap();
    assert!(
        text.len() > 1_000_000,
        "truncated body: {} bytes",
        text.len()
    );
    let status = child.wait().unwrap();
    assert!(status.success(), "exit status {status}");
    assert!(!healthcheck(&addr), "the server should be gone");
}

#[test]
fn a_lapack_that_cannot_be_loaded_stops_start_up() {
    let addr = format!("127.0.0.1:{}", free_port());
    let out = Command::new(BIN)
        .args(["--bind", &addr, "--lapack", "/nonexistent/liblapack.so"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "started anyway: {stderr}");
    assert!(
        stderr.contains("/nonexistent/liblapack.so"),
        "the error should name the library: {stderr}"
    );
}

#[test]
fn start_up_says_which_lapack_is_in_use() {
    for choice in ["off", "auto"] {
        let addr = format!("127.0.0.1:{}", free_port());
        let mut child = Command::new(BIN)
            .args(["--bind", &addr, "--lapack", choice, "--log-format", "json"])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stderr.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        child.kill().unwrap();
        child.wait().unwrap();
        let line: serde_json::Value = serde_json::from_str(&first)
            .unwrap_or_else(|e| panic!("log line is not JSON ({e}): {first}"));
        // the message and the `lapack` field agree: a library named, or none
        let message = line["message"].as_str().unwrap_or_default();
        let loaded = line["lapack"].is_string();
        let expect = if loaded {
            "dense symmetric eigenproblems use LAPACK"
        } else {
            "no LAPACK loaded: faer does every decomposition"
        };
        assert_eq!(message, expect, "--lapack {choice}: {line}");
        if choice == "off" {
            assert!(!loaded, "--lapack off loaded one: {line}");
        } else if std::env::var_os("VIBRATION_REQUIRE_LAPACK").is_some() {
            assert!(loaded, "no library loaded: {line}");
        }
    }
}

/// The worker processes of `pid` (its children).
fn children(pid: u32) -> Vec<u32> {
    let out = Command::new("pgrep")
        .args(["-P", &pid.to_string()])
        .output()
        .unwrap();
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.trim().parse().ok())
        .collect()
}

/// Whether `pid` still runs (a zombie waiting for its reaper does not).
fn running(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| s.rsplit(')').next().map(|r| r.trim().starts_with('Z')))
        .is_some_and(|zombie| !zombie)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_ends_within_the_grace_period_whatever_clients_do() {
    use std::io::Write;
    let addr = format!("127.0.0.1:{}", free_port());
    let mut child = Command::new(BIN)
        .env("VIBRATION_BIND", &addr)
        .env("VIBRATION_SHUTDOWN_GRACE_SECS", "1")
        .env("VIBRATION_DEADLINE_SECS", "60")
        .env("VIBRATION_LOG", "warn")
        .spawn()
        .unwrap();
    wait_until_healthy(&addr);
    let workers = children(child.id());
    assert_eq!(workers.len(), 2, "workers {workers:?}");
    // one socket with half-sent headers, one computation that never ends
    let mut half = std::net::TcpStream::connect(&addr).unwrap();
    half.write_all(b"GET /health HTTP/1.1\r\nHo").unwrap();
    let body = serde_json::json!({"model": {"mass": [[1e-300]], "stiffness": [[-1]], "damping": [[-1]]},
        "initial": {"displacement": [1]}, "time": {"values": [1]}});
    let url = format!("http://{addr}/v1/mdof/free-response");
    let stuck =
        tokio::spawn(async move { reqwest::Client::new().post(url).json(&body).send().await });
    computation_in_flight(&addr).await;
    let started = std::time::Instant::now();
    assert!(
        Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let status = child.wait().unwrap();
    let took = started.elapsed();
    assert!(status.success(), "exit status {status}");
    assert!(
        took < Duration::from_secs(4),
        "exited after {took:?} with a grace of 1 s"
    );
    // the stuck computation's client is cut off, and no worker is left
    assert!(
        stuck.await.unwrap().is_err(),
        "the stuck request got an answer"
    );
    std::thread::sleep(Duration::from_millis(200));
    let left: Vec<u32> = workers.into_iter().filter(|&p| running(p)).collect();
    assert!(left.is_empty(), "workers still running: {left:?}");
    drop(half);
}

/// The JSON log lines of `stderr` up to and with the one whose message is
/// `message` (panics if the server exits first, or a line is not JSON).
fn log_until(stderr: &mut impl BufRead, message: &str) -> Vec<serde_json::Value> {
    let mut lines = Vec::new();
    loop {
        let mut next = String::new();
        assert!(
            stderr.read_line(&mut next).unwrap() > 0,
            "the server exited"
        );
        let line: serde_json::Value = serde_json::from_str(&next)
            .unwrap_or_else(|e| panic!("log line is not JSON ({e}): {next}"));
        let found = line["message"] == message;
        lines.push(line);
        if found {
            return lines;
        }
    }
}

#[tokio::test]
async fn a_request_s_log_line_carries_its_w3c_traceparent() {
    let addr = format!("127.0.0.1:{}", free_port());
    /// Kills the server however the test ends.
    struct Killed(std::process::Child);
    impl Drop for Killed {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let mut child = Killed(
        Command::new(BIN)
            .env("VIBRATION_BIND", &addr)
            .env("VIBRATION_LOG_FORMAT", "json")
            .env("VIBRATION_WORKERS", "1")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut stderr = BufReader::new(child.0.stderr.take().unwrap());
    log_until(&mut stderr, "vibration-service listening");
    let good = "00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01";
    let client = reqwest::Client::new();
    for (sent, logged) in [(good, good), ("00-forged-log-text", "-")] {
        let res = client
            .get(format!("http://{addr}/health"))
            .header("traceparent", sent)
            .send()
            .await
            .unwrap();
        assert_eq!(res.status(), 200);
        let line = log_until(&mut stderr, "request").pop().unwrap();
        assert_eq!(line["traceparent"], logged, "{line}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_a_drain_time_sigterm_keeps_serving_while_ready_says_draining() {
    let addr = format!("127.0.0.1:{}", free_port());
    let mut child = Command::new(BIN)
        .env("VIBRATION_BIND", &addr)
        .env("VIBRATION_DRAIN_SECS", "3")
        .env("VIBRATION_WORKERS", "1")
        .env("VIBRATION_LOG", "warn")
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    wait_until_healthy(&addr);
    let started = std::time::Instant::now();
    assert!(
        Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    // within the drain: new connections are served, and /ready says so
    tokio::time::sleep(Duration::from_millis(300)).await;
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(0)
        .build()
        .unwrap();
    let ready = client
        .get(format!("http://{addr}/ready"))
        .send()
        .await
        .expect("a new connection during the drain");
    assert_eq!(ready.status(), 503);
    let body: serde_json::Value = ready.json().await.unwrap();
    assert_eq!(body["status"], "draining", "{body}");
    let answer = client
        .post(format!("http://{addr}/v1/sdof/properties"))
        .json(&serde_json::json!({"system": {"mass": 1.0, "stiffness": 4.0}}))
        .send()
        .await
        .expect("a computation during the drain");
    assert_eq!(answer.status(), 200);
    assert!(
        started.elapsed() < Duration::from_secs(3),
        "the drain checks took {:?}, past the drain time",
        started.elapsed()
    );
    // after it the listener closes and the process ends
    let status = child.wait().unwrap();
    let took = started.elapsed();
    assert!(status.success(), "exit status {status}");
    assert!(
        took >= Duration::from_secs(3) && took < Duration::from_secs(7),
        "exited after {took:?} with a drain of 3 s"
    );
    assert!(!healthcheck(&addr), "still listening after the drain");
}

/// Waits (up to 20 s: the whole suite may be starting servers on two
/// cores) until the child at `addr` answers its healthcheck; fails if it
/// never does, rather than testing a server that is not up.
fn wait_until_healthy(addr: &str) {
    for _ in 0..800 {
        if healthcheck(addr) {
            return;
        }
        std::thread::sleep(Duration::from_millis(25));
    }
    panic!("the server at {addr} did not come up within 20 s");
}
