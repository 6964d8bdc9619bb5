//! No request can hang, exhaust or kill the service: each probe gets its
//! problem answer, and right after it the server still answers a normal
//! request, with no computation left running (`/metrics`).

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::helpers::{TestApp, spawn_with};

/// A normal small computation, which must succeed after every probe.
async fn still_serves(app: &TestApp) {
    let body = json!({"system": {"mass": 1, "stiffness": 100}});
    let a = app.post("/v1/sdof/properties", &body).await;
    assert_eq!(a.expect(200)["natural_frequency"]["rad_s"], 10.0, "{a}");
    app.get("/health").await.expect(200);
}

/// One metric's value (0 when absent).
async fn metric(app: &TestApp, name: &str) -> f64 {
    let text = app.get("/metrics").await.text;
    text.lines()
        .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.parse().ok())
        .unwrap_or(0.0)
}

/// Waits (at most `within`) until no computation is in flight and every
/// worker is alive again; panics with the metrics otherwise.
async fn settles(app: &TestApp, workers: f64, within: Duration) {
    waits_for(app, Some(workers), within).await;
}

/// Waits (at most `within`) until no computation is in flight and, when
/// `workers` is given, that many workers are alive.
async fn waits_for(app: &TestApp, workers: Option<f64>, within: Duration) {
    let started = Instant::now();
    loop {
        let busy = metric(app, "vibration_computations_in_flight").await;
        let alive = metric(app, "vibration_worker_processes").await;
        if busy == 0.0 && workers.is_none_or(|w| alive == w) {
            return;
        }
        if started.elapsed() > within {
            panic!(
                "after {within:?}: {busy} computations in flight, {alive} workers alive\n{}",
                app.get("/metrics").await.text
            );
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// A lumped chain of `n` unit masses, fixed at DOF 0's end.
fn lumped_chain(n: usize) -> Value {
    let springs: Vec<Value> = (0..n)
        .map(|i| json!({"dofs": if i == 0 { vec![0] } else { vec![i - 1, i] }, "stiffness": 1}))
        .collect();
    json!({"masses": vec![1.0; n], "springs": springs})
}

/// The model whose free response sends nalgebra's matrix exponential into
/// an unbounded squaring loop (it never checks a deadline).
fn runaway_exponential() -> Value {
    json!({"model": {"mass": [[1e-300]], "stiffness": [[-1]], "damping": [[-1]]},
        "initial": {"displacement": [1]}, "time": {"values": [1]}})
}

#[tokio::test]
async fn a_computation_in_foreign_code_is_killed_at_its_deadline() {
    let app = spawn_with(|c| {
        c.workers = Some(2);
        c.deadline_secs = 0.5;
    })
    .await;
    // as many as there are workers, at once: all are killed and replaced
    let probes: Vec<_> = (0..2)
        .map(|_| {
            let (client, url) = (app.client.clone(), app.url("/v1/mdof/free-response"));
            tokio::spawn(async move {
                let started = Instant::now();
                let res = client.post(url).json(&runaway_exponential()).send().await;
                (res.map(|r| r.status().as_u16()), started.elapsed())
            })
        })
        .collect();
    for p in probes {
        let (status, took) = p.await.unwrap();
        assert_eq!(status.unwrap(), 503);
        assert!(
            took < Duration::from_millis(1500),
            "answered after {took:?}"
        );
    }
    // within 1 s of the answers no computation runs; then both workers
    // are new (starting a debug binary on a loaded machine takes a while)
    waits_for(&app, None, Duration::from_secs(1)).await;
    settles(&app, 2.0, Duration::from_secs(20)).await;
    let killed = metric(
        &app,
        "vibration_workers_replaced_total{reason=\"deadline\"}",
    )
    .await;
    assert_eq!(killed, 2.0);
    still_serves(&app).await;
}

#[tokio::test]
async fn a_computation_over_its_memory_budget_is_a_422_and_the_worker_is_replaced() {
    let app = spawn_with(|c| {
        c.workers = Some(1);
        c.memory_budget_bytes = 64 << 20;
        c.max_answer_bytes = 1 << 40;
    })
    .await;
    // 10⁶ samples of a 1-DOF response: the series alone are ~100 MB
    let body = json!({"system": {"mass": 1, "stiffness": 100}, "initial": {"displacement": 1},
        "time": {"start": 0, "end": 100, "samples": 1_000_000}});
    let a = app.post("/v1/sdof/free-response", &body).await;
    let p = a.expect_problem(422, None);
    assert_eq!(
        p["type"], "urn:vibration-service:problem:memory-budget-exceeded",
        "{a}"
    );
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains("--memory-budget-bytes"),
        "{a}"
    );
    settles(&app, 1.0, Duration::from_secs(20)).await;
    assert_eq!(
        metric(&app, "vibration_workers_replaced_total{reason=\"memory\"}").await,
        1.0
    );
    still_serves(&app).await;
}

#[tokio::test]
async fn all_modes_of_a_huge_chain_are_refused_before_any_work() {
    let app = spawn_with(|_| {}).await;
    let n = 200_000;
    let body = json!({"model": lumped_chain(n), "modes": n});
    let a = app.post("/v1/modal", &body).await;
    let p = a.expect_problem(422, Some("/modes"));
    assert!(
        p["detail"].as_str().unwrap().contains("--max-answer-bytes"),
        "{a}"
    );
    still_serves(&app).await;
}

#[tokio::test]
async fn a_sweep_with_a_million_outputs_is_refused_before_any_work() {
    let app = spawn_with(|_| {}).await;
    let n = 2000;
    let force: Vec<f64> = (0..n).map(|i| if i == 0 { 1.0 } else { 0.0 }).collect();
    let body = json!({"model": lumped_chain(n),
        "force": {"amplitude": force}, "frequencies": {"unit": "hz", "values": [1]},
        "outputs": vec![0; 1_000_000]});
    let a = app.post("/v1/mdof/sweep", &body).await;
    a.expect_problem(422, Some("/outputs"));
    still_serves(&app).await;
}

#[tokio::test]
async fn an_answer_over_its_limit_is_refused() {
    let app = spawn_with(|c| c.max_answer_bytes = 10_000).await;
    let body = json!({"system": {"mass": 1, "stiffness": 100}, "initial": {"displacement": 1},
        "time": {"start": 0, "end": 1, "samples": 10_000}});
    let a = app.post("/v1/sdof/free-response", &body).await;
    let p = a.expect_problem(422, None);
    assert_eq!(
        p["type"], "urn:vibration-service:problem:answer-too-large",
        "{a}"
    );
    still_serves(&app).await;
}

#[tokio::test]
async fn the_answer_size_check_counts_the_representation_asked_for() {
    // 3 DOFs × 4 series × 2000 instants = 24 000 numbers: up to 600 kB of
    // JSON, 192 kB of Arrow, against a limit of 300 kB
    let app = spawn_with(|c| c.max_answer_bytes = 300_000).await;
    let three = |dofs: Value| json!({"dofs": dofs, "stiffness": 100});
    let body = json!({"model": {"masses": [1, 1, 1],
            "springs": [three(json!([0])), three(json!([0, 1])), three(json!([1, 2]))]},
        "load": {"kind": "half_sine", "amplitude": 9.81, "duration_s": 0.1},
        "input": "base_acceleration", "time": {"start": 0, "end": 1, "samples": 2000}});
    let refused = app.post("/v1/mdof/response", &body).await;
    let p = refused.expect_problem(422, Some("/outputs"));
    assert!(p.to_string().contains("25 a number"), "{refused}");
    let arrow = app
        .post_with(
            "/v1/mdof/response",
            &body,
            &[("accept", "application/vnd.apache.arrow.stream")],
        )
        .await;
    assert_eq!(arrow.status, 200, "{arrow}");
    assert!(arrow.bytes.len() <= 300_000, "{} bytes", arrow.bytes.len());
}

#[tokio::test]
async fn error_lists_are_capped() {
    let app = spawn_with(|_| {}).await;
    let body = json!({"model": {"masses": [1, 1], "springs": [{"dofs": [0, 1], "stiffness": 1}]},
        "force": {"amplitude": [1, 0]}, "frequencies": {"unit": "hz", "values": [1]},
        "outputs": vec![7; 2000]});
    let a = app.post("/v1/mdof/sweep", &body).await;
    let p = a.expect_problem(422, Some("/outputs/0"));
    assert_eq!(p["errors"].as_array().unwrap().len(), 100, "{a}");
    assert!(
        p["detail"].as_str().unwrap().starts_with("2000 problems"),
        "{a}"
    );
}

/// Opens `n` connections that send a POST's headers and one byte of its
/// body, then stall.
fn stalled_posts(app: &TestApp, n: usize) -> Vec<TcpStream> {
    (0..n)
        .map(|_| {
            let mut s = TcpStream::connect(app.addr).unwrap();
            s.write_all(
                b"POST /v1/sdof/properties HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{",
            )
            .unwrap();
            s
        })
        .collect()
}

// blocking sockets: the server needs threads of its own
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stalled_bodies_hold_no_worker_and_time_out() {
    let app = spawn_with(|c| {
        c.workers = Some(1);
        c.queue = 0;
        c.body_timeout_secs = 1.0;
    })
    .await;
    let mut stalled = stalled_posts(&app, 300);
    // they hold connections, not computations
    still_serves(&app).await;
    // and each is answered 408 when its time is up
    let first = &mut stalled[0];
    first
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut head = [0u8; 12];
    first.read_exact(&mut head).unwrap();
    assert_eq!(&head, b"HTTP/1.1 408", "{}", String::from_utf8_lossy(&head));
    still_serves(&app).await;
}

// blocking sockets: the server needs threads of its own
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn half_sent_headers_are_dropped_after_the_header_timeout() {
    let app = spawn_with(|c| c.header_timeout_secs = 0.5).await;
    let mut s = TcpStream::connect(app.addr).unwrap();
    s.write_all(b"GET /health HTTP/1.1\r\nHost: x\r\n").unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let started = Instant::now();
    let mut rest = Vec::new();
    // the server answers 408 or just closes; either way the read ends
    let _ = s.read_to_end(&mut rest);
    assert!(started.elapsed() < Duration::from_secs(5));
    still_serves(&app).await;
}

// blocking sockets: the server needs threads of its own
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn connections_over_the_cap_are_closed_at_once() {
    let app = spawn_with(|c| c.max_connections = 4).await;
    let held: Vec<TcpStream> = (0..4)
        .map(|_| TcpStream::connect(app.addr).unwrap())
        .collect();
    // give the server time to accept them
    tokio::time::sleep(Duration::from_millis(100)).await;
    let mut extra = TcpStream::connect(app.addr).unwrap();
    extra
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let _ = extra.write_all(b"GET /health HTTP/1.1\r\nHost: x\r\n\r\n");
    let mut buf = Vec::new();
    let n = extra.read_to_end(&mut buf).unwrap_or(0);
    assert_eq!(n, 0, "{}", String::from_utf8_lossy(&buf));
    drop(held);
    tokio::time::sleep(Duration::from_millis(100)).await;
    still_serves(&app).await;
}

#[tokio::test]
async fn unknown_methods_share_one_metric_label() {
    let app = spawn_with(|_| {}).await;
    let brew = reqwest::Method::from_bytes(b"BREW").unwrap();
    app.request(brew, "/v1/modal", &[]).await;
    let text = app.get("/metrics").await.text;
    assert!(text.contains("method=\"other\""), "{text}");
    assert!(!text.contains("BREW"), "{text}");
}

#[tokio::test]
async fn only_safe_request_ids_are_kept() {
    let app = spawn_with(|_| {}).await;
    let kept = app
        .request(
            reqwest::Method::GET,
            "/health",
            &[("x-request-id", "abc-123")],
        )
        .await;
    assert_eq!(kept.header("x-request-id"), "abc-123");
    for bad in ["a b", &"x".repeat(65), "<script>"] {
        let a = app
            .request(reqwest::Method::GET, "/health", &[("x-request-id", bad)])
            .await;
        let id = a.header("x-request-id");
        assert!(!id.is_empty() && id != bad, "{a}");
    }
}

#[tokio::test]
async fn ready_says_when_no_worker_can_take_work() {
    let app = spawn_with(|c| {
        c.workers = Some(1);
        c.queue = 0;
        c.deadline_secs = 2.0;
    })
    .await;
    assert_eq!(app.get("/ready").await.expect(200)["status"], "ready");
    let (client, url) = (app.client.clone(), app.url("/v1/mdof/free-response"));
    let busy =
        tokio::spawn(async move { client.post(url).json(&runaway_exponential()).send().await });
    let mut seen = false;
    for _ in 0..500 {
        let a = app.get("/ready").await;
        if a.status == 503 {
            assert_eq!(a.json()["status"], "busy", "{a}");
            seen = true;
            break;
        }
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    assert!(seen, "/ready never said busy");
    app.get("/health").await.expect(200);
    assert_eq!(busy.await.unwrap().unwrap().status(), 503);
    settles(&app, 1.0, Duration::from_secs(20)).await;
    app.get("/ready").await.expect(200);
}

#[tokio::test]
async fn a_worker_executable_that_is_no_worker_stops_start_up() {
    for exe in ["/bin/cat", "/bin/true", "/nonexistent/worker"] {
        let config = vibration_service::config::ServeConfig {
            bind: "127.0.0.1:0".parse().unwrap(),
            worker_exe: Some(exe.into()),
            ..Default::default()
        };
        let built = vibration_service::startup::Application::build(&config).await;
        assert!(built.is_err(), "{exe} was taken for a worker");
    }
}

#[tokio::test]
async fn long_expressions_end_in_an_answer_not_a_crash() {
    // a deadline long enough for a debug build on a loaded machine: this
    // is about the stack and the cost model, not the time
    let app = spawn_with(|c| {
        c.workers = Some(1);
        c.deadline_secs = 120.0;
    })
    .await;
    let linearize = |potential: String| json!({"coordinate": "q", "inertia": "1", "potential": potential, "range": [1, 2]});
    // a sum of 160 terms overflowed the stack and killed the whole server
    // before; a product of 1 000 factors is the longest (2 000 bytes), and
    // its second derivative once grew past any deadline or budget
    for potential in [vec!["q^2"; 160].join("+"), vec!["q"; 1000].join("*")] {
        let a = app.post("/v1/sdof/linearize", &linearize(potential)).await;
        a.expect(200);
    }
    assert_eq!(
        metric(&app, "vibration_workers_replaced_total{reason=\"crash\"}").await,
        0.0
    );
    still_serves(&app).await;
}

#[tokio::test]
async fn a_spring_graph_that_fills_the_sparse_factor_is_refused_before_work() {
    // 256 MiB: factors of at most 5.6 million values
    let app = spawn_with(|c| c.memory_budget_bytes = 256 << 20).await;
    // a chain plus 20 000 springs between pseudo-random masses: an
    // expander, whose factor holds 14.6 million values (the chain's: 20 000)
    let n = 10_000;
    let mut springs = lumped_chain(n)["springs"].as_array().unwrap().clone();
    let mut x: u64 = 12345;
    for _ in 0..20_000 {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let (i, j) = ((x >> 33) as usize % n, (x >> 13) as usize % n);
        if i != j {
            springs.push(json!({"dofs": [i, j], "stiffness": 1}));
        }
    }
    let body = json!({"model": {"masses": vec![1.0; n], "springs": springs}, "modes": 5});
    let a = app.post("/v1/modal", &body).await;
    let p = a.expect_problem(422, Some("/model/springs"));
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains("--memory-budget-bytes"),
        "{a}"
    );
    // the chain alone is answered
    let body = json!({"model": lumped_chain(n), "modes": 5});
    app.post("/v1/modal", &body).await.expect(200);
}
