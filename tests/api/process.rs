//! The binary itself: start-up flags, JSON logs, the healthcheck subcommand,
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
    loop {
        let mut next = String::new();
        assert!(
            stderr.read_line(&mut next).unwrap() > 0,
            "the server exited"
        );
        let line: serde_json::Value = serde_json::from_str(&next)
            .unwrap_or_else(|e| panic!("log line is not JSON ({e}): {next}"));
        assert_eq!(line["level"], "INFO", "{line}");
        if line["message"] == "vibration-service listening" {
            break;
        }
    }
    assert!(healthcheck(&addr));

    // a request that takes a while, then SIGTERM while it runs
    let body = serde_json::json!({"system": {"mass": 1, "stiffness": 100},
        "initial": {"displacement": 1}, "time": {"start": 0, "end": 100, "samples": 1_000_000}});
    let url = format!("http://{addr}/v1/sdof/free-response");
    let slow =
        tokio::spawn(async move { reqwest::Client::new().post(url).json(&body).send().await });
    let metrics = format!("http://{addr}/metrics");
    for _ in 0..2000 {
        let m = reqwest::get(&metrics).await.unwrap().text().await.unwrap();
        if m.lines()
            .any(|l| l.starts_with("vibration_computations_in_flight 1"))
        {
            break;
        }
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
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
