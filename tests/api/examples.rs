//! The examples of the OpenAPI document: every POST operation has a request
//! example (`examples/requests/<operationId>.json`) and a response example
//! (`examples/responses/<operationId>.json`). Each request example must
//! validate against its request schema, be answered 200 with a body that
//! validates against the 200 schema, and that body must be the published
//! response example (numbers to 1e-8 relative). `UPDATE_EXAMPLES=1`
//! rewrites the response examples from the answers. Every curl command of
//! the README that posts a body is answered 200 (or its documented 422) and
//! its body validates against the schema.

use serde_json::Value;

use crate::helpers::spawn_app;

/// The OpenAPI document, as served.
fn document() -> Value {
    serde_json::from_str(&vibration_service::api::openapi_json()).unwrap()
}

/// A JSON Schema (2020-12, the dialect of OpenAPI 3.1) validator for the
/// schema at `pointer` of the document, its `$ref`s resolved in the document.
fn validator(doc: &Value, pointer: &str) -> jsonschema::Validator {
    let schema = doc
        .pointer(pointer)
        .unwrap_or_else(|| panic!("no schema at {pointer}"));
    let mut root = doc.clone();
    let object = root.as_object_mut().unwrap();
    object.insert(
        "$schema".into(),
        "https://json-schema.org/draft/2020-12/schema".into(),
    );
    for (key, value) in schema.as_object().unwrap() {
        object.insert(key.clone(), value.clone());
    }
    jsonschema::options()
        .with_draft(jsonschema::Draft::Draft202012)
        .build(&root)
        .unwrap_or_else(|e| panic!("the schema at {pointer} does not compile: {e}"))
}

/// Every error of `instance` against `v`, one per line.
fn errors(v: &jsonschema::Validator, instance: &Value) -> String {
    v.iter_errors(instance)
        .map(|e| format!("  at {}: {e}", e.instance_path()))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Where `a` and `b` differ: structure exactly, numbers to 1e-8 relative
/// (1e-12 absolute near zero).
fn differences(a: &Value, b: &Value, pointer: &str, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (x - y).abs() > 1e-8 * x.abs().max(y.abs()) + 1e-12 {
                out.push(format!("{pointer}: {x} ≠ {y}"));
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                differences(x, y, &format!("{pointer}/{i}"), out);
            }
        }
        (Value::Object(x), Value::Object(y))
            if x.len() == y.len() && x.keys().all(|k| y.contains_key(k)) =>
        {
            for (k, v) in x {
                differences(v, &y[k], &format!("{pointer}/{k}"), out);
            }
        }
        _ if a == b => {}
        _ => out.push(format!("{pointer}: {a} ≠ {b}")),
    }
}

#[tokio::test]
async fn every_post_operation_has_examples_that_are_true() {
    let app = spawn_app().await;
    let doc = document();
    let update = std::env::var_os("UPDATE_EXAMPLES").is_some();
    let root = env!("CARGO_MANIFEST_DIR");
    for (path, item) in doc["paths"].as_object().unwrap() {
        let Some(op) = item.get("post") else { continue };
        let id = op["operationId"].as_str().unwrap();
        let escaped = path.replace('~', "~0").replace('/', "~1");
        let at = format!("/paths/{escaped}/post");
        let request = &op["requestBody"]["content"]["application/json"];
        let example = &request["example"];
        assert!(example.is_object(), "POST {path} has no request example");
        let schema = validator(
            &doc,
            &format!("{at}/requestBody/content/application~1json/schema"),
        );
        let wrong = errors(&schema, example);
        assert!(
            wrong.is_empty(),
            "the request example of POST {path} breaks its schema:\n{wrong}"
        );
        let answer = app.post(path, example).await;
        let body = answer.expect(200);
        let schema = validator(
            &doc,
            &format!("{at}/responses/200/content/application~1json/schema"),
        );
        let wrong = errors(&schema, &body);
        assert!(
            wrong.is_empty(),
            "the answer to POST {path} breaks its schema:\n{wrong}\n{answer}"
        );
        assert!(
            !schema.is_valid(&Value::Object(Default::default())),
            "the 200 schema of POST {path} accepts {{}}"
        );
        let file = format!("{root}/examples/responses/{id}.json");
        if update {
            let text = serde_json::to_string_pretty(&body).unwrap() + "\n";
            std::fs::write(&file, text).unwrap();
            continue;
        }
        let published = &op["responses"]["200"]["content"]["application/json"]["example"];
        let mut diff = Vec::new();
        differences(published, &body, "", &mut diff);
        assert!(
            diff.is_empty(),
            "the response example of POST {path} is not what the server answers \
             (UPDATE_EXAMPLES=1 rewrites {file}):\n{}",
            diff.join("\n")
        );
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
    let doc = document();
    for (path, body) in posts {
        // the README's error example is meant to fail
        let expected = if body["system"]["mass"] == -1 {
            422
        } else {
            200
        };
        let escaped = path.replace('~', "~0").replace('/', "~1");
        let schema = format!("/paths/{escaped}/post/requestBody/content/application~1json/schema");
        let valid = validator(&doc, &schema).is_valid(&body);
        assert_eq!(
            valid,
            expected == 200,
            "README: POST {path} {body}: schema-valid is {valid}"
        );
        let a = app.post(&path, &body).await;
        assert_eq!(a.status.as_u16(), expected, "README: POST {path}\n{a}");
    }
}

/// An operation draws an SVG plot exactly when its 200 answer declares
/// `image/svg+xml`: its example is then a labelled SVG document; any other
/// answers what it declares (JSON, or a 406 for the negotiated ones).
#[tokio::test]
async fn svg_is_answered_exactly_where_it_is_declared() {
    let app = spawn_app().await;
    let doc = document();
    let mut drawn = 0;
    for (path, item) in doc["paths"].as_object().unwrap() {
        let Some(op) = item.get("post") else { continue };
        let example = &op["requestBody"]["content"]["application/json"]["example"];
        let declared = op["responses"]["200"]["content"]
            .get("image/svg+xml")
            .is_some();
        let a = app
            .post_with(path, example, &[("accept", "image/svg+xml")])
            .await;
        if declared {
            assert_eq!(a.status.as_u16(), 200, "POST {path} as SVG\n{a}");
            assert_eq!(a.header("content-type"), "image/svg+xml", "POST {path}");
            assert!(
                a.text.starts_with("<svg") && a.text.contains('[') && a.text.contains("</svg>"),
                "POST {path}: not a labelled SVG document\n{a}"
            );
            drawn += 1;
        } else {
            assert_ne!(a.header("content-type"), "image/svg+xml", "POST {path}");
        }
    }
    // the sweeps, the spectra, the time responses, the modes, the PSDs
    assert!(drawn >= 12, "only {drawn} operations draw SVG");
}
