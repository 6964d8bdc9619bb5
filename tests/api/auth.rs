//! Bearer-token authentication: missing, wrong and rotated tokens, the open
//! probes and documentation, CORS with authentication on, and the start-up
//! rules.

use serde_json::json;

use crate::helpers::{TestApp, spawn_app, spawn_with};

const OLD: &str = "old-token-1";
const NEW: &str = "new.token~2";
const ORIGIN: &str = "https://app.example.test";

/// A server with the two tokens (one inline, one from a file) and one
/// allowed origin.
async fn spawn_authenticated() -> TestApp {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let file = std::env::temp_dir().join(format!("vibration-tokens-{}-{n}", std::process::id()));
    std::fs::write(&file, format!("# rotated in\n{NEW}\n")).unwrap();
    let app = spawn_with(|c| {
        c.auth_tokens = vec![OLD.into()];
        c.auth_tokens_file = Some(file.clone());
        c.cors_origins = vec![ORIGIN.into()];
    })
    .await;
    std::fs::remove_file(&file).unwrap();
    app
}

fn properties() -> serde_json::Value {
    json!({"system": {"mass": 1.0, "stiffness": 4.0}})
}

#[tokio::test]
async fn a_request_without_a_token_is_refused_with_a_bearer_challenge() {
    let app = spawn_authenticated().await;
    let a = app.post("/v1/sdof/properties", &properties()).await;
    let body = a.expect_problem(401, None);
    assert_eq!(
        body["type"], "urn:vibration-service:problem:unauthorized",
        "{a}"
    );
    assert_eq!(
        a.header("www-authenticate"),
        r#"Bearer realm="vibration-service""#,
        "{a}"
    );
    // another scheme is no token either
    let a = app
        .post_with(
            "/v1/sdof/properties",
            &properties(),
            &[("authorization", &format!("Basic {OLD}"))],
        )
        .await;
    a.expect_problem(401, None);
    // the metrics are not open
    app.get("/metrics").await.expect_problem(401, None);
}

#[tokio::test]
async fn a_wrong_token_is_refused_as_invalid() {
    let app = spawn_authenticated().await;
    for wrong in ["old-token", "old-token-12", "OLD-TOKEN-1", "new.token~"] {
        let a = app
            .post_with(
                "/v1/sdof/properties",
                &properties(),
                &[("authorization", &format!("Bearer {wrong}"))],
            )
            .await;
        a.expect_problem(401, None);
        assert!(
            a.header("www-authenticate")
                .contains(r#"error="invalid_token""#),
            "{a}"
        );
    }
}

#[tokio::test]
async fn both_rotated_tokens_are_accepted() {
    let app = spawn_authenticated().await;
    for token in [OLD, NEW] {
        for scheme in ["Bearer", "bearer"] {
            let a = app
                .post_with(
                    "/v1/sdof/properties",
                    &properties(),
                    &[("authorization", &format!("{scheme} {token}"))],
                )
                .await;
            let body = a.expect(200);
            assert_eq!(body["natural_frequency"]["rad_s"], 2.0, "{a}");
        }
    }
    let a = app
        .request(
            reqwest::Method::GET,
            "/metrics",
            &[("authorization", &format!("Bearer {NEW}"))],
        )
        .await;
    assert_eq!(a.status, 200, "{a}");
}

#[tokio::test]
async fn probes_and_documentation_stay_open() {
    let app = spawn_authenticated().await;
    for path in ["/health", "/ready", "/openapi.json", "/docs/", "/"] {
        let a = app.get(path).await;
        assert!(a.status.is_success(), "{a}");
    }
}

#[tokio::test]
async fn cors_with_authentication_allows_only_the_listed_origins() {
    let app = spawn_authenticated().await;
    let preflight = |origin: &'static str| {
        let app = &app;
        async move {
            app.request(
                reqwest::Method::OPTIONS,
                "/v1/sdof/properties",
                &[
                    ("origin", origin),
                    ("access-control-request-method", "POST"),
                    (
                        "access-control-request-headers",
                        "content-type,authorization",
                    ),
                ],
            )
            .await
        }
    };
    // the preflight carries no token, and is answered before authentication
    let a = preflight(ORIGIN).await;
    assert!(a.status.is_success(), "{a}");
    assert_eq!(a.header("access-control-allow-origin"), ORIGIN, "{a}");
    let a = preflight("https://evil.example.test").await;
    assert_eq!(a.header("access-control-allow-origin"), "", "{a}");
    // a refused request from the listed origin is readable by its page
    let a = app
        .post_with("/v1/sdof/properties", &properties(), &[("origin", ORIGIN)])
        .await;
    a.expect_problem(401, None);
    assert_eq!(a.header("access-control-allow-origin"), ORIGIN, "{a}");
}

#[tokio::test]
async fn without_tokens_authentication_is_off() {
    let app = spawn_app().await;
    app.post("/v1/sdof/properties", &properties())
        .await
        .expect(200);
    let a = app.get("/metrics").await;
    assert_eq!(a.status, 200, "{a}");
}

#[tokio::test]
async fn start_up_refuses_a_wildcard_origin_or_a_bad_token() {
    let build = |tweak: fn(&mut vibration_service::config::ServeConfig)| async move {
        let mut config = vibration_service::config::ServeConfig {
            bind: "127.0.0.1:0".parse().unwrap(),
            worker_exe: Some(env!("CARGO_BIN_EXE_vibration-service").into()),
            ..Default::default()
        };
        tweak(&mut config);
        vibration_service::startup::Application::build(&config)
            .await
            .err()
            .map(|e| e.to_string())
    };
    let wildcard = build(|c| c.auth_tokens = vec![OLD.into()]).await;
    assert!(
        wildcard
            .as_deref()
            .is_some_and(|e| e.contains("--cors-origins")),
        "{wildcard:?}"
    );
    let bad = build(|c| {
        c.auth_tokens = vec!["two words".into()];
        c.cors_origins = Vec::new();
    })
    .await;
    assert!(
        bad.as_deref()
            .is_some_and(|e| e.contains("not a bearer token")),
        "{bad:?}"
    );
    let missing = build(|c| {
        c.auth_tokens_file = Some("/nonexistent/tokens".into());
        c.cors_origins = Vec::new();
    })
    .await;
    assert!(
        missing
            .as_deref()
            .is_some_and(|e| e.contains("--auth-tokens-file")),
        "{missing:?}"
    );
}
