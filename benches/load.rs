//! Load test of the server over loopback (a fixed-length run, not criterion):
//! clients post CPU-heavy requests as fast as the server answers them, while
//! a probe times `GET /health`. It reports throughput, latency percentiles
//! and the probe's latency under load beside its latency on an idle server
//! (the baseline, same run), in three phases:
//! - idle: the probe alone;
//! - busy: as many clients as workers, each posting a dense 400-DOF
//!   `/v1/modal` back to back (the pool is full, the queue empty);
//! - overload: more clients than workers plus queue (`--queue` 8 here), so
//!   some are turned away with 503 at once.
//!
//! Run with `cargo bench --bench load` (`LOAD_SECS`, default 4, per phase;
//! `LOAD_GZIP=1` makes the clients accept gzip, as browsers and
//! `curl --compressed` do).
//! Every loop is bounded in time; only 127.0.0.1 is contacted.

use std::time::{Duration, Instant};

use serde_json::{Value, json};
use vibration_service::config::ServeConfig;
use vibration_service::startup::Application;

/// A chain of n masses between two walls as dense matrices: the dense
/// undamped modal path (LAPACK from n = 300).
fn dense_chain(n: usize) -> Value {
    let k = |i: usize, j: usize| -> f64 {
        match i.abs_diff(j) {
            0 => 2.0 + (i % 3) as f64,
            1 => -1.0,
            _ => 0.0,
        }
    };
    let rows = |f: &dyn Fn(usize, usize) -> f64| -> Vec<Vec<f64>> {
        (0..n).map(|i| (0..n).map(|j| f(i, j)).collect()).collect()
    };
    let m = |i: usize, j: usize| {
        if i == j {
            1.0 + (i % 7) as f64 / 7.0
        } else {
            0.0
        }
    };
    json!({"model": {"mass": rows(&m), "stiffness": rows(&k)}})
}

/// Latency percentiles in ms.
fn percentiles(mut ms: Vec<f64>) -> (f64, f64, f64) {
    if ms.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    ms.sort_by(f64::total_cmp);
    let at = |q: f64| ms[((ms.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.99), ms[ms.len() - 1])
}

/// GET /health every 10 ms until `until`; latencies in ms.
async fn probe(client: reqwest::Client, url: String, until: Instant) -> Vec<f64> {
    let mut out = Vec::new();
    while Instant::now() < until {
        let t = Instant::now();
        let r = client.get(&url).send().await.expect("health");
        assert!(r.status().is_success());
        r.bytes().await.expect("health body");
        out.push(t.elapsed().as_secs_f64() * 1e3);
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    out
}

/// Posts `body` back to back until `until`: (latencies of 200s in ms, 503s).
async fn client_loop(
    client: reqwest::Client,
    url: String,
    body: bytes::Bytes,
    until: Instant,
) -> (Vec<f64>, usize) {
    let (mut ok, mut rejected) = (Vec::new(), 0);
    while Instant::now() < until {
        let t = Instant::now();
        let mut req = client
            .post(&url)
            .header("content-type", "application/json")
            .body(body.clone());
        if std::env::var_os("LOAD_GZIP").is_some() {
            req = req.header("accept-encoding", "gzip");
        }
        let r = req.send().await.expect("post");
        let status = r.status().as_u16();
        r.bytes().await.expect("body");
        match status {
            200 => ok.push(t.elapsed().as_secs_f64() * 1e3),
            503 => {
                rejected += 1;
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
            s => panic!("unexpected status {s}"),
        }
    }
    (ok, rejected)
}

async fn phase(base: &str, body: &bytes::Bytes, clients: usize, secs: f64) {
    let client = reqwest::Client::new();
    let until = Instant::now() + Duration::from_secs_f64(secs);
    // the probe on its own thread, so that the clients' work does not delay it
    let health_url = format!("{base}/health");
    let probe = std::thread::spawn(move || {
        tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("probe runtime")
            .block_on(probe(reqwest::Client::new(), health_url, until))
    });
    let loops: Vec<_> = (0..clients)
        .map(|_| {
            tokio::spawn(client_loop(
                client.clone(),
                format!("{base}/v1/modal"),
                body.clone(),
                until,
            ))
        })
        .collect();
    let started = Instant::now();
    let (mut ok, mut rejected) = (Vec::new(), 0);
    for l in loops {
        let (o, r) = l.await.expect("client");
        ok.extend(o);
        rejected += r;
    }
    let elapsed = started.elapsed().as_secs_f64();
    let health = probe.join().expect("probe");
    let (h50, h99, hmax) = percentiles(health.clone());
    let label = if clients == 0 {
        "idle".to_owned()
    } else {
        format!("{clients} clients")
    };
    println!(
        "{label:>11}: /health p50 {h50:.2} ms, p99 {h99:.2} ms, max {hmax:.2} ms ({} probes)",
        health.len()
    );
    if clients > 0 {
        let (p50, p99, pmax) = percentiles(ok.clone());
        println!(
            "{:>11}  /v1/modal n = 400: {:.1} req/s, p50 {p50:.1} ms, p99 {p99:.1} ms, max {pmax:.1} ms; {rejected} answered 503",
            "",
            ok.len() as f64 / elapsed
        );
    }
}

fn main() {
    let secs: f64 = std::env::var("LOAD_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4.0);
    let config = ServeConfig {
        bind: "127.0.0.1:0".parse().expect("address"),
        queue: 8,
        // the workers are the service's binary, not this bench's
        worker_exe: Some(env!("CARGO_BIN_EXE_vibration-service").into()),
        ..Default::default()
    };
    let workers = config.worker_count();
    let server = tokio::runtime::Runtime::new().expect("server runtime");
    let addr = server.block_on(async {
        let app = Application::build(&config).await.expect("bind");
        let addr = app.local_addr().expect("address");
        tokio::spawn(app.run_until_stopped());
        addr
    });
    let base = format!("http://{addr}");
    let body = bytes::Bytes::from(dense_chain(400).to_string());
    let clients = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("client runtime");
    println!(
        "load test, {workers} workers, queue {}, {secs} s per phase:",
        config.queue
    );
    clients.block_on(async {
        // warm up (and load LAPACK) outside the timings
        phase(&base, &body, 1, 0.5).await;
        println!("---");
        phase(&base, &body, 0, secs).await;
        phase(&base, &body, workers, secs).await;
        phase(&base, &body, 4 * (workers + config.queue), secs).await;
    });
}
