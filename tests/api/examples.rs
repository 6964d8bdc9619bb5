//! The request examples: every POST operation of the OpenAPI document has
//! one (`examples/requests/<operationId>.json`), and it is answered 200;
//! every curl command of the README that posts a body is answered 200.

use serde_json::Value;

use crate::helpers::spawn_app;

#[tokio::test]
async fn every_post_operation_has_an_example_that_is_answered() {
    let app = spawn_app().await;
    let doc: Value = serde_json::from_str(&vibration_service::api::openapi_json()).unwrap();
    for (path, item) in doc["paths"].as_object().unwrap() {
        let Some(op) = item.get("post") else { continue };
        let example = &op["requestBody"]["content"]["application/json"]["example"];
        assert!(example.is_object(), "POST {path} has no request example");
        app.post(path, example).await.expect(200);
    }
}

/// `(path, body)` of every `curl -s localhost:8080<path> … -d '<json>'` or
/// `-d @<file>` of the README.
fn readme_posts() -> Vec<(String, Value)> {
    let readme = include_str!("../../README.md");
    let root = env!("CARGO_MANIFEST_DIR");
    let mut out = Vec::new();
    let mut command = String::new();
    for line in readme.lines() {
        let line = line.trim_start_matches("$ ").trim();
        if line.starts_with("curl ") || !command.is_empty() {
            command.push_str(line.trim_end_matches('\\'));
            command.push(' ');
            if line.ends_with('\\') {
                continue;
            }
            let cmd = std::mem::take(&mut command);
            let Some(path) = cmd
                .split_whitespace()
                .find_map(|w| w.strip_prefix("localhost:8080"))
            else {
                continue;
            };
            let body = if let Some((_, rest)) = cmd.split_once(" -d '") {
                rest.split_once("' ")
                    .map(|(b, _)| b.to_string())
                    .unwrap_or_default()
            } else if let Some((_, rest)) = cmd.split_once(" -d @") {
                let file = rest.split_whitespace().next().unwrap_or_default();
                std::fs::read_to_string(format!("{root}/{file}"))
                    .unwrap_or_else(|e| panic!("README posts {file}: {e}"))
            } else {
                continue;
            };
            let body: Value = serde_json::from_str(&body)
                .unwrap_or_else(|e| panic!("README body for {path} is not JSON ({e}): {body}"));
            out.push((path.to_string(), body));
        }
    }
    out
}

#[tokio::test]
async fn every_body_the_readme_posts_is_answered() {
    let app = spawn_app().await;
    let posts = readme_posts();
    assert!(posts.len() >= 17, "found only {} README posts", posts.len());
    for (path, body) in posts {
        // the README's error example is meant to fail
        let expected = if body["system"]["mass"] == -1 {
            422
        } else {
            200
        };
        let a = app.post(&path, &body).await;
        assert_eq!(a.status.as_u16(), expected, "README: POST {path}\n{a}");
    }
}
