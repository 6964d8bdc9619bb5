//! Health, metrics, request ids, CORS and compression.

use serde_json::json;

use crate::helpers::spawn_app;

#[tokio::test]
async fn health_reports_ok_and_version() {
    let app = spawn_app().await;
    let a = app.get("/health").await;
    let body = a.expect(200);
    assert_eq!(body["status"], "ok");
    assert_eq!(body["version"], env!("CARGO_PKG_VERSION"));
    assert!(!a.header("x-request-id").is_empty(), "{a}");
    // which LAPACK the dense symmetric eigenproblems use (null: faer only)
    assert!(
        body["lapack"].is_string() || body["lapack"].is_null(),
        "{body}"
    );
    if std::env::var_os("VIBRATION_REQUIRE_LAPACK").is_some() {
        assert!(body["lapack"].is_string(), "{body}");
    }
}

#[tokio::test]
async fn request_ids_are_returned_and_propagated() {
    let app = spawn_app().await;
    let a = app
        .request(
            reqwest::Method::GET,
            "/health",
            &[("x-request-id", "abc-123")],
        )
        .await;
    assert_eq!(a.header("x-request-id"), "abc-123", "{a}");
    let b = app.get("/health").await;
    let c = app.get("/health").await;
    assert_ne!(b.header("x-request-id"), c.header("x-request-id"));
}

#[tokio::test]
async fn metrics_count_requests_per_route_and_status() {
    let app = spawn_app().await;
    app.post(
        "/v1/sdof/properties",
        &json!({"system": {"mass": 1, "stiffness": 1}}),
    )
    .await
    .expect(200);
    app.post(
        "/v1/sdof/properties",
        &json!({"system": {"mass": -1, "stiffness": 1}}),
    )
    .await
    .expect(422);
    let m = app.get("/metrics").await;
    assert_eq!(m.status, 200, "{m}");
    for needle in [
        r#"vibration_http_requests_total{method="POST",route="/v1/sdof/properties",status="200"} 1"#,
        r#"vibration_http_requests_total{method="POST",route="/v1/sdof/properties",status="422"} 1"#,
        "vibration_http_request_duration_seconds_bucket",
        "vibration_computations_in_flight 0",
    ] {
        assert!(m.text.contains(needle), "metrics lack {needle}\n{m}");
    }
}

#[tokio::test]
async fn cors_preflight_allows_any_origin_by_default() {
    let app = spawn_app().await;
    let a = app
        .request(
            reqwest::Method::OPTIONS,
            "/v1/sdof/properties",
            &[
                ("origin", "http://example.test"),
                ("access-control-request-method", "POST"),
                ("access-control-request-headers", "content-type"),
            ],
        )
        .await;
    assert!(a.status.is_success(), "{a}");
    assert_eq!(a.header("access-control-allow-origin"), "*", "{a}");
    assert!(
        a.header("access-control-allow-methods").contains("POST"),
        "{a}"
    );
}

#[tokio::test]
async fn large_responses_are_gzip_compressed() {
    let app = spawn_app().await;
    let body = json!({"system": {"mass": 1, "stiffness": 100}, "initial": {"displacement": 1},
        "time": {"start": 0, "end": 1, "samples": 2000}});
    let a = app
        .post_with(
            "/v1/sdof/free-response",
            &body,
            &[("accept-encoding", "gzip")],
        )
        .await;
    assert_eq!(a.status, 200, "{a}");
    assert_eq!(a.header("content-encoding"), "gzip", "{a}");
    let small = app
        .request(
            reqwest::Method::GET,
            "/health",
            &[("accept-encoding", "gzip")],
        )
        .await;
    assert_eq!(small.header("content-encoding"), "", "{small}");
}

#[tokio::test]
async fn playground_is_served_from_the_binary() {
    let app = crate::helpers::spawn_app().await;
    let page = app.get("/").await;
    assert_eq!(page.status, 200, "{page}");
    assert!(page.header("content-type").starts_with("text/html"));
    assert!(page.text.contains("/static/app.js") && page.text.contains("/docs"));
    for (path, kind) in [
        ("/static/app.js", "text/javascript"),
        ("/static/style.css", "text/css"),
        ("/static/vendor/uplot/uPlot.iife.min.js", "text/javascript"),
        ("/static/vendor/uplot/LICENSE", "text/plain"),
    ] {
        let a = app.get(path).await;
        assert_eq!(a.status, 200, "{path}");
        assert!(
            a.header("content-type").starts_with(kind),
            "{path}: {}",
            a.header("content-type")
        );
    }
    app.get("/static/nope.js").await.expect_problem(404, None);
}
