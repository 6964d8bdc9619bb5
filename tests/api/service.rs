//! Health, metrics (and their own listener), request ids, CORS and
//! compression.

use serde_json::json;

use crate::helpers::{spawn_app, spawn_with};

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
async fn metrics_bind_serves_the_metrics_on_their_own_listener_alone() {
    let app = spawn_with(|c| c.metrics_bind = Some("127.0.0.1:0".parse().unwrap())).await;
    app.post(
        "/v1/sdof/properties",
        &json!({"system": {"mass": 1, "stiffness": 1}}),
    )
    .await
    .expect(200);
    // gone from the main listener
    app.get("/metrics").await.expect_problem(404, None);
    let at = app.metrics_addr.expect("a metrics listener");
    assert_ne!(at.port(), app.addr.port());
    let res = reqwest::get(format!("http://{at}/metrics")).await.unwrap();
    assert_eq!(res.status(), 200);
    let text = res.text().await.unwrap();
    let counted = r#"vibration_http_requests_total{method="POST",route="/v1/sdof/properties",status="200"} 1"#;
    assert!(text.contains(counted), "metrics lack {counted}\n{text}");
    // and nothing else is served there
    let res = reqwest::get(format!("http://{at}/health")).await.unwrap();
    assert_eq!(res.status(), 404);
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
                (
                    "access-control-request-headers",
                    "content-type,authorization,x-request-id",
                ),
            ],
        )
        .await;
    assert!(a.status.is_success(), "{a}");
    assert_eq!(a.header("access-control-allow-origin"), "*", "{a}");
    let allowed = a
        .header("access-control-allow-headers")
        .to_ascii_lowercase();
    for h in ["content-type", "authorization", "x-request-id"] {
        assert!(allowed.contains(h), "{h} not allowed: {a}");
    }
    assert_eq!(a.header("access-control-max-age"), "600", "{a}");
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

/// The Content-Encoding and Vary of a POST with `accept_encoding`.
async fn raw_post(
    app: &crate::helpers::TestApp,
    path: &str,
    body: &serde_json::Value,
    accept_encoding: Option<&str>,
) -> (String, String) {
    let mut req = app.client.post(app.url(path)).json(body);
    if let Some(v) = accept_encoding {
        req = req.header("accept-encoding", v);
    }
    let res = req.send().await.unwrap();
    assert_eq!(res.status(), 200);
    // a header that comes several times (Vary) is one comma-separated list
    let header = |name: &str| {
        let values: Vec<String> = res
            .headers()
            .get_all(name)
            .iter()
            .map(|v| v.to_str().unwrap().to_ascii_lowercase())
            .collect();
        values.join(", ")
    };
    (header("content-encoding"), header("vary"))
}

#[tokio::test]
async fn gzip_bodies_decompress_to_the_plain_answer_large_and_small() {
    use std::io::Read;
    let app = spawn_app().await;
    // 20 000 samples: ~1 MB of JSON, compressed in the compute job; 100
    // samples: ~8 kB, compressed by the layer; and a CSV of the large one
    for (samples, accept) in [(20_000, None), (100, None), (20_000, Some("text/csv"))] {
        let body = json!({"system": {"mass": 1, "stiffness": 100}, "initial": {"displacement": 1},
            "time": {"start": 0, "end": 1, "samples": samples}});
        let path = "/v1/sdof/free-response";
        let plain = {
            let mut req = app.client.post(app.url(path)).json(&body);
            if let Some(a) = accept {
                req = req.header("accept", a);
            }
            req.send().await.unwrap().bytes().await.unwrap().to_vec()
        };
        let mut req = app
            .client
            .post(app.url(path))
            .json(&body)
            .header("accept-encoding", "br;q=1, gzip;q=0.8");
        if let Some(a) = accept {
            req = req.header("accept", a);
        }
        let res = req.send().await.unwrap();
        assert_eq!(res.status(), 200);
        assert_eq!(
            res.headers()["content-encoding"],
            "gzip",
            "{samples} samples"
        );
        // Vary may come as several headers: their values form one list
        let vary: Vec<String> = res
            .headers()
            .get_all("vary")
            .iter()
            .map(|v| v.to_str().unwrap().to_ascii_lowercase())
            .collect();
        assert!(
            vary.iter().any(|v| v.contains("accept-encoding")),
            "{vary:?}"
        );
        let zipped = res.bytes().await.unwrap();
        // deterministic answers: 2.3× (level 1 in the job) and 2.5× (the layer)
        assert!(
            zipped.len() < plain.len() / 2,
            "{} vs {}",
            zipped.len(),
            plain.len()
        );
        let mut out = Vec::new();
        flate2::read::GzDecoder::new(&zipped[..])
            .read_to_end(&mut out)
            .unwrap();
        assert_eq!(out, plain, "{samples} samples, accept {accept:?}");
    }
    let body = json!({"system": {"mass": 1, "stiffness": 100}, "initial": {"displacement": 1},
        "time": {"start": 0, "end": 1, "samples": 20_000}});
    // gzip refused, or not asked for: the plain body, still marked as
    // varying with Accept-Encoding for caches
    for accept in [Some("gzip;q=0, br"), None] {
        let (encoding, vary) = raw_post(&app, "/v1/sdof/free-response", &body, accept).await;
        assert_eq!(encoding, "", "{accept:?}");
        assert!(
            vary.contains("accept-encoding"),
            "{accept:?}: vary {vary:?}"
        );
    }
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

#[tokio::test]
async fn static_answers_are_compressed_once_and_decompress_to_the_plain_one() {
    use std::io::Read;
    let app = spawn_app().await;
    for path in [
        "/docs/swagger-ui-bundle.js",
        "/openapi.json",
        "/static/app.js",
    ] {
        let plain = app.get(path).await;
        assert_eq!(plain.status, 200, "{plain}");
        assert_eq!(plain.header("content-encoding"), "", "{plain}");
        let mut zipped = Vec::new();
        for _ in 0..2 {
            let res = app
                .client
                .get(app.url(path))
                .header("accept-encoding", "gzip")
                .send()
                .await
                .unwrap();
            assert_eq!(res.status(), 200, "{path}");
            assert_eq!(res.headers()["content-encoding"], "gzip", "{path}");
            assert_eq!(
                res.headers()["content-type"],
                plain.header("content-type").as_str(),
                "{path}"
            );
            zipped.push(res.bytes().await.unwrap());
        }
        // the second is the first, served from memory
        assert_eq!(zipped[0], zipped[1], "{path}");
        let mut out = String::new();
        flate2::read::GzDecoder::new(&zipped[0][..])
            .read_to_string(&mut out)
            .unwrap();
        assert_eq!(out, plain.text, "{path}");
    }
}

#[tokio::test]
async fn the_grafana_dashboard_asks_only_for_metrics_the_service_exports() {
    let app = spawn_app().await;
    // a family shows once it has a sample: one request for the per-route
    // ones, and a client that leaves before its long answer, whose worker
    // is replaced (reason "abandoned")
    app.get("/health").await;
    let long = json!({"system": {"mass": 1, "stiffness": 100},
        "initial": {"displacement": 1}, "time": {"start": 0, "end": 100, "samples": 1_000_000}});
    let impatient = reqwest::Client::builder()
        .timeout(std::time::Duration::from_millis(30))
        .build()
        .unwrap();
    let _ = impatient
        .post(app.url("/v1/sdof/free-response"))
        .json(&long)
        .send()
        .await;
    let mut m = app.get("/metrics").await;
    for _ in 0..100 {
        if m.text.contains("vibration_workers_replaced_total{") {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
        m = app.get("/metrics").await;
    }
    assert_eq!(m.status, 200, "{m}");
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/deploy/grafana/vibration-service.json"
    );
    let dashboard: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut names = Vec::new();
    for panel in dashboard["panels"].as_array().unwrap() {
        for target in panel["targets"].as_array().unwrap() {
            let expr = target["expr"].as_str().unwrap();
            let mut rest = expr;
            while let Some(at) = rest.find("vibration_") {
                let name: String = rest[at..]
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                rest = &rest[at + name.len()..];
                names.push(name);
            }
        }
    }
    assert!(names.len() >= 6, "{names:?}");
    for name in names {
        // every exported series starts its line with its name
        assert!(
            m.text
                .lines()
                .any(|l| l.starts_with(&format!("{name}{{")) || l.starts_with(&format!("{name} "))),
            "the dashboard asks for {name}, which /metrics does not export\n{m}"
        );
    }
}
