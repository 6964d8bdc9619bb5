//! Per-client rate limiting: a burst, then 429 with `Retry-After` and
//! recovery after it; the probes and metrics never limited; CORS headers on
//! a 429; unauthenticated guesses limited before authentication; clients
//! told apart by X-Forwarded-For only when configured.

use serde_json::json;

use crate::helpers::{TestApp, spawn_with};
use vibration_service::http::rate_limit::ClientKey;

fn properties() -> serde_json::Value {
    json!({"system": {"mass": 1.0, "stiffness": 4.0}})
}

/// A server allowing `burst` requests, then one per second.
async fn spawn_limited(burst: u32, key: ClientKey) -> TestApp {
    spawn_with(|c| {
        c.rate_limit_per_second = 1.0;
        c.rate_limit_burst = burst;
        c.rate_limit_client = key;
    })
    .await
}

#[tokio::test]
async fn a_client_over_its_burst_gets_429_then_recovers_after_retry_after() {
    let app = spawn_limited(3, ClientKey::Peer).await;
    for _ in 0..3 {
        app.post("/v1/sdof/properties", &properties())
            .await
            .expect(200);
    }
    let a = app.post("/v1/sdof/properties", &properties()).await;
    let body = a.expect_problem(429, None);
    assert_eq!(
        body["type"], "urn:vibration-service:problem:rate-limited",
        "{a}"
    );
    let retry: u64 = a
        .header("retry-after")
        .parse()
        .expect("Retry-After seconds");
    assert_eq!(retry, 1, "one request per second: {a}");
    // any path counts, not only computations
    app.get("/openapi.json").await.expect_problem(429, None);
    tokio::time::sleep(std::time::Duration::from_secs(retry)).await;
    app.post("/v1/sdof/properties", &properties())
        .await
        .expect(200);
    let metrics = app.get("/metrics").await;
    assert!(
        metrics
            .text
            .contains("vibration_http_requests_rate_limited_total 2"),
        "{metrics}"
    );
}

#[tokio::test]
async fn probes_and_metrics_are_never_limited() {
    let app = spawn_limited(1, ClientKey::Peer).await;
    for _ in 0..20 {
        for path in ["/health", "/ready", "/metrics"] {
            let a = app.get(path).await;
            assert_eq!(a.status, 200, "{a}");
        }
    }
    app.post("/v1/sdof/properties", &properties())
        .await
        .expect(200);
    app.post("/v1/sdof/properties", &properties())
        .await
        .expect_problem(429, None);
}

#[tokio::test]
async fn a_429_carries_the_cors_headers_a_page_needs_to_read_it() {
    let app = spawn_limited(1, ClientKey::Peer).await;
    let origin = [("origin", "https://page.example.test")];
    app.post_with("/v1/sdof/properties", &properties(), &origin)
        .await
        .expect(200);
    let a = app
        .post_with("/v1/sdof/properties", &properties(), &origin)
        .await;
    a.expect_problem(429, None);
    assert_eq!(a.header("access-control-allow-origin"), "*", "{a}");
    assert!(
        a.header("access-control-expose-headers")
            .to_ascii_lowercase()
            .contains("retry-after"),
        "{a}"
    );
}

#[tokio::test]
async fn token_guesses_are_limited_before_authentication() {
    let app = spawn_with(|c| {
        c.rate_limit_per_second = 1.0;
        c.rate_limit_burst = 2;
        c.auth_tokens = vec!["the-token".into()];
        c.cors_origins = Vec::new();
    })
    .await;
    for _ in 0..2 {
        app.post_with(
            "/v1/sdof/properties",
            &properties(),
            &[("authorization", "Bearer a-guess")],
        )
        .await
        .expect_problem(401, None);
    }
    // the right token no longer helps this client until its quota refills
    app.post_with(
        "/v1/sdof/properties",
        &properties(),
        &[("authorization", "Bearer the-token")],
    )
    .await
    .expect_problem(429, None);
}

async fn call(app: &TestApp, client: &str) -> crate::helpers::Answer {
    app.post_with(
        "/v1/sdof/properties",
        &properties(),
        &[("x-forwarded-for", client)],
    )
    .await
}

#[tokio::test]
async fn forwarded_for_tells_clients_apart_only_when_configured() {
    let behind_proxy = spawn_limited(1, ClientKey::ForwardedFor).await;
    call(&behind_proxy, "203.0.113.1").await.expect(200);
    call(&behind_proxy, "203.0.113.2").await.expect(200);
    // the client wrote the first address; the proxy appended the last
    call(&behind_proxy, "203.0.113.9, 203.0.113.1")
        .await
        .expect_problem(429, None);
    let direct = spawn_limited(1, ClientKey::Peer).await;
    call(&direct, "203.0.113.1").await.expect(200);
    call(&direct, "203.0.113.2").await.expect_problem(429, None);
}

#[tokio::test]
async fn start_up_refuses_a_bad_rate() {
    for (rate, burst) in [(-1.0, 20), (f64::NAN, 20), (5.0, 0)] {
        let config = vibration_service::config::ServeConfig {
            bind: "127.0.0.1:0".parse().unwrap(),
            worker_exe: Some(env!("CARGO_BIN_EXE_vibration-service").into()),
            rate_limit_per_second: rate,
            rate_limit_burst: burst,
            ..Default::default()
        };
        let e = vibration_service::startup::Application::build(&config)
            .await
            .err()
            .map(|e| e.to_string());
        assert!(
            e.as_deref().is_some_and(|e| e.contains("--rate-limit")),
            "{rate} {burst}: {e:?}"
        );
    }
}
