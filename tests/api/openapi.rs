//! The OpenAPI document: served, checked in, and current.

use crate::helpers::spawn_app;

const CHECKED_IN: &str = include_str!("../../openapi/openapi.json");

#[test]
fn checked_in_openapi_is_current() {
    let generated = vibration_service::api::openapi_json();
    if generated != CHECKED_IN {
        if std::env::var_os("UPDATE_OPENAPI").is_some() {
            std::fs::write(
                concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json"),
                &generated,
            )
            .unwrap();
            return;
        }
        panic!(
            "openapi/openapi.json is stale: run `UPDATE_OPENAPI=1 cargo test --test api openapi` \
             (or `cargo run -- openapi > openapi/openapi.json`) and commit it"
        );
    }
}

#[tokio::test]
async fn served_document_is_the_generated_one() {
    let app = spawn_app().await;
    let served = app.get("/openapi.json").await.expect(200);
    let generated: serde_json::Value =
        serde_json::from_str(&vibration_service::api::openapi_json()).unwrap();
    assert_eq!(served, generated);
    assert_eq!(served["openapi"], "3.1.0");
    let docs = app.get("/docs/").await;
    assert_eq!(docs.status, 200, "{docs}");
    assert!(docs.text.to_lowercase().contains("swagger"), "{docs}");
}

/// Every documented number bound equals the one the checks enforce.
#[test]
fn schema_bounds_match_the_enforced_limits() {
    use vibration_service::api::validate::{
        MAX_DAMPING_RATIO, MAX_FREQUENCY, MAX_MAGNITUDE, MAX_TIME,
    };
    use vibration_service::config::{DEFAULT_MAX_FREQUENCIES, DEFAULT_MAX_SAMPLES};
    let doc: serde_json::Value = serde_json::from_str(CHECKED_IN).unwrap();
    let s = &doc["components"]["schemas"];
    assert_eq!(
        s["PhysicalSdof"]["properties"]["mass"]["maximum"],
        MAX_MAGNITUDE
    );
    assert_eq!(
        s["ModalSdof"]["properties"]["damping_ratio"]["maximum"],
        MAX_DAMPING_RATIO
    );
    assert_eq!(s["Hz"]["properties"]["hz"]["maximum"], MAX_FREQUENCY);
    assert_eq!(s["TimeRange"]["properties"]["end"]["maximum"], MAX_TIME);
    assert_eq!(
        s["TimeRange"]["properties"]["samples"]["maximum"],
        DEFAULT_MAX_SAMPLES as u64
    );
    assert_eq!(
        s["FrequencyRange"]["properties"]["points"]["maximum"],
        DEFAULT_MAX_FREQUENCIES as u64
    );
}

/// Each path documents the problem answers it can give.
#[test]
fn every_operation_documents_its_errors() {
    let doc: serde_json::Value = serde_json::from_str(CHECKED_IN).unwrap();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            let responses = op["responses"].as_object().unwrap();
            let mut want = vec!["200", "405"];
            if path.starts_with("/v1/") {
                want.extend(["400", "413", "415", "422", "503"]);
            }
            for code in want {
                assert!(responses.contains_key(code), "{method} {path} lacks {code}");
            }
        }
    }
}
