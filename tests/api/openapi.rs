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

/// Every documented number bound equals the one the checks enforce: a
/// bounded quantity's component states its type's range, and no request
/// property writes a range of its own (each comes from a bounded type of
/// `api::domain`, so it is defined once).
#[test]
fn schema_bounds_match_the_enforced_limits() {
    use vibration_service::api::domain::{
        FrequencyValue, Mass, PeakMagnification, RatioValue, SignedValue, TimeValue,
    };
    use vibration_service::config::{DEFAULT_MAX_FREQUENCIES, DEFAULT_MAX_SAMPLES};
    let doc: serde_json::Value = serde_json::from_str(CHECKED_IN).unwrap();
    let s = &doc["components"]["schemas"];
    let range = |name: &str| (s[name]["minimum"].as_f64(), s[name]["maximum"].as_f64());
    assert_eq!(range("Mass"), (Some(Mass::MIN), Some(Mass::MAX)));
    assert_eq!(
        range("RatioValue"),
        (Some(RatioValue::MIN), Some(RatioValue::MAX))
    );
    assert_eq!(
        range("FrequencyValue"),
        (Some(FrequencyValue::MIN), Some(FrequencyValue::MAX))
    );
    assert_eq!(
        range("TimeValue"),
        (Some(TimeValue::MIN), Some(TimeValue::MAX))
    );
    assert_eq!(
        range("SignedValue"),
        (Some(SignedValue::MIN), Some(SignedValue::MAX))
    );
    assert_eq!(
        s["PeakMagnification"]["exclusiveMinimum"],
        PeakMagnification::MIN
    );
    assert_eq!(
        s["PhysicalSdof"]["properties"]["mass"]["$ref"],
        "#/components/schemas/Mass"
    );
    let mut inline = Vec::new();
    for (name, schema) in s.as_object().unwrap() {
        if name.ends_with("Response") || name.ends_with("Out") {
            continue;
        }
        inline_number_bounds(schema, &format!("/{name}"), &mut inline);
    }
    assert!(
        inline.is_empty(),
        "number bounds written in place of a bounded type of api::domain: {inline:?}"
    );
    assert_eq!(
        s["TimeRange"]["properties"]["samples"]["maximum"],
        DEFAULT_MAX_SAMPLES as u64
    );
    assert_eq!(
        s["FrequencyRange"]["properties"]["points"]["maximum"],
        DEFAULT_MAX_FREQUENCIES as u64
    );
    // model sizes: rows, indices, springs, per-mode ratios
    use vibration_service::config::{
        DEFAULT_MAX_DOFS, DEFAULT_MAX_SPARSE_DOFS, DEFAULT_MAX_SPRINGS,
    };
    let (dofs, sparse) = (DEFAULT_MAX_DOFS as u64, DEFAULT_MAX_SPARSE_DOFS as u64);
    assert_eq!(s["MatrixRow"]["maxItems"], dofs);
    assert_eq!(s["DenseModel"]["properties"]["mass"]["maxItems"], dofs);
    assert_eq!(s["DenseDofIndex"]["maximum"], dofs - 1);
    assert_eq!(s["DofIndex"]["maximum"], sparse - 1);
    assert_eq!(s["ModeRatios"]["maxItems"], sparse);
    assert_eq!(s["LumpedModel"]["properties"]["masses"]["maxItems"], sparse);
    let springs = DEFAULT_MAX_SPRINGS as u64;
    assert_eq!(s["SpringList"]["maxItems"], springs);
    for column in ["i", "j", "stiffness", "damping"] {
        assert_eq!(
            s["SpringTable"]["properties"][column]["maxItems"], springs,
            "{column}"
        );
    }
}

/// Every size a client controls has a bound in the schema: arrays
/// `maxItems`, strings `maxLength` (or an enum or pattern), integers
/// `maximum`, maps `maxProperties`, through every request body.
#[test]
fn every_request_size_is_bounded_in_the_schema() {
    let doc: serde_json::Value = serde_json::from_str(CHECKED_IN).unwrap();
    let schemas = &doc["components"]["schemas"];
    let mut seen = std::collections::BTreeSet::new();
    let mut unbounded = Vec::new();
    fn walk(
        s: &serde_json::Value,
        at: String,
        schemas: &serde_json::Value,
        seen: &mut std::collections::BTreeSet<String>,
        out: &mut Vec<String>,
    ) {
        if let Some(r) = s["$ref"].as_str() {
            let name = r.rsplit('/').next().unwrap().to_string();
            if seen.insert(name.clone()) {
                walk(&schemas[&name], name, schemas, seen, out);
            }
            return;
        }
        let types: Vec<&str> = match &s["type"] {
            serde_json::Value::String(t) => vec![t.as_str()],
            serde_json::Value::Array(t) => t.iter().filter_map(|t| t.as_str()).collect(),
            _ => vec![],
        };
        let lacks = |k: &str| s.get(k).is_none();
        if types.contains(&"array") && lacks("maxItems") {
            out.push(format!("{at}: array without maxItems"));
        }
        if types.contains(&"string") && lacks("maxLength") && lacks("enum") && lacks("pattern") {
            out.push(format!("{at}: string without maxLength"));
        }
        if types.contains(&"integer") && lacks("maximum") {
            out.push(format!("{at}: integer without maximum"));
        }
        if s["additionalProperties"].is_object() && lacks("maxProperties") {
            out.push(format!("{at}: map without maxProperties"));
        }
        for (k, v) in s["properties"].as_object().into_iter().flatten() {
            walk(v, format!("{at}.{k}"), schemas, seen, out);
        }
        for k in ["items", "additionalProperties"] {
            if s[k].is_object() {
                walk(&s[k], format!("{at}[{k}]"), schemas, seen, out);
            }
        }
        for k in ["oneOf", "anyOf", "allOf"] {
            for (i, v) in s[k].as_array().into_iter().flatten().enumerate() {
                walk(v, format!("{at}|{i}"), schemas, seen, out);
            }
        }
    }
    for (path, item) in doc["paths"].as_object().unwrap() {
        for op in item.as_object().unwrap().values() {
            for media in op["requestBody"]["content"]
                .as_object()
                .into_iter()
                .flatten()
            {
                walk(
                    &media.1["schema"],
                    path.clone(),
                    schemas,
                    &mut seen,
                    &mut unbounded,
                );
            }
        }
    }
    assert!(
        unbounded.is_empty(),
        "unbounded request sizes:\n{}",
        unbounded.join("\n")
    );
}

/// Generated clients need unique operationIds and tags that are the
/// strings the server parses.
#[test]
fn operation_ids_are_unique_and_tags_are_their_strings() {
    let doc: serde_json::Value = serde_json::from_str(CHECKED_IN).unwrap();
    let mut ids = std::collections::BTreeSet::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            let id = op["operationId"].as_str().unwrap_or_default();
            assert!(
                ids.insert(id.to_string()),
                "{method} {path}: operationId {id} is used twice"
            );
            assert_eq!(id, vibration_service::api::operation_id(path));
        }
    }
    let s = &doc["components"]["schemas"];
    for (tag, value) in [
        ("ForceTag", "force"),
        ("BaseTag", "base"),
        ("RotorTag", "rotor"),
        ("LinearTag", "linear"),
        ("LogTag", "log"),
    ] {
        assert_eq!(s[tag]["enum"], serde_json::json!([value]), "{tag}");
    }
    let mapping = &s["Excitation"]["discriminator"]["mapping"];
    assert_eq!(mapping["rotor"], "#/components/schemas/RotorExcitation");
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

/// What generated clients and readers of the spec see first: a short
/// summary, a description, a server.
#[test]
fn every_operation_has_a_short_summary_and_a_description() {
    let doc: serde_json::Value = serde_json::from_str(CHECKED_IN).unwrap();
    assert!(doc["servers"][0]["url"].is_string());
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            let summary = op["summary"].as_str().unwrap_or_default();
            assert!(
                !summary.is_empty() && summary.chars().count() < 80 && !summary.contains('\n'),
                "{method} {path}: summary {summary:?}"
            );
            let description = op["description"].as_str().unwrap_or_default();
            assert!(
                !description.is_empty(),
                "{method} {path} has no description"
            );
        }
    }
}

/// The pointers below `schema` (a component named by `pointer`) of numbers
/// with bounds of their own: a property's own copy of a range.
fn inline_number_bounds(schema: &serde_json::Value, pointer: &str, out: &mut Vec<String>) {
    use serde_json::Value;
    match schema {
        Value::Object(map) => {
            let is_number = map.get("type").is_some_and(|t| {
                t == "number"
                    || t.as_array()
                        .is_some_and(|a| a.iter().any(|x| x == "number"))
            });
            let bounded = ["minimum", "maximum", "exclusiveMinimum"]
                .iter()
                .any(|k| map.contains_key(*k));
            if is_number && bounded && pointer.matches('/').count() > 1 {
                out.push(pointer.to_owned());
            }
            for (k, v) in map {
                inline_number_bounds(v, &format!("{pointer}/{k}"), out);
            }
        }
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                inline_number_bounds(v, &format!("{pointer}/{i}"), out);
            }
        }
        _ => {}
    }
}

/// The fields a request type as sent accepts, read off serde's error for
/// an unknown field ("expected one of `a`, `b`").
fn accepted_fields<T: serde::de::DeserializeOwned>() -> std::collections::BTreeSet<String> {
    let err = serde_json::from_str::<T>(r#"{"__unknown__": 0}"#)
        .err()
        .expect("an unknown field is refused")
        .to_string();
    let list = err
        .split_once("expected one of ")
        .or_else(|| err.split_once("expected "))
        .map(|(_, rest)| rest)
        .unwrap_or_else(|| panic!("no field list in: {err}"));
    list.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_owned)
        .collect()
}

/// The properties of a schema's alternatives (`oneOf`), or of the schema.
fn documented_fields(
    schemas: &serde_json::Value,
    name: &str,
) -> std::collections::BTreeSet<String> {
    let schema = &schemas[name];
    let alternatives: Vec<&serde_json::Value> = match schema["oneOf"].as_array() {
        Some(alts) => alts.iter().collect(),
        None => vec![schema],
    };
    alternatives
        .iter()
        .map(|alt| match alt["$ref"].as_str() {
            Some(r) => &schemas[r.trim_start_matches("#/components/schemas/")],
            None => alt,
        })
        .flat_map(|s| s["properties"].as_object().into_iter().flatten())
        .map(|(k, _)| k.clone())
        .collect()
}

/// A request with several shapes is parsed as the union of their fields
/// (`one_of!`'s `fields`) and documented as `oneOf` the shapes: the
/// compiler holds each shape's fields to the union's, and this test holds
/// the union to its shapes (no field that no shape documents).
#[test]
fn every_shape_union_accepts_exactly_the_documented_fields() {
    use vibration_service::api::common::{Frequency, FrequencyGrid, PositiveFrequency, TimeGrid};
    use vibration_service::api::design::absorber::AbsorberRequest;
    use vibration_service::api::harmonic::HarmonicRequest;
    use vibration_service::api::identify::free_decay::{DecaySignalIn, FreeDecayRequest};
    use vibration_service::api::mdof::input::ModelInput;
    use vibration_service::api::sdof::input::{ExcitationInput, SdofInput, SweepExcitation};
    use vibration_service::api::signal::SignalIn;
    let doc: serde_json::Value = serde_json::from_str(CHECKED_IN).unwrap();
    let s = &doc["components"]["schemas"];
    let pairs = [
        ("Sdof", accepted_fields::<SdofInput>()),
        ("Excitation", accepted_fields::<ExcitationInput>()),
        ("SweepExcitation", accepted_fields::<SweepExcitation>()),
        ("Frequency", accepted_fields::<Frequency>()),
        ("PositiveFrequency", accepted_fields::<PositiveFrequency>()),
        ("FrequencyGrid", accepted_fields::<FrequencyGrid>()),
        ("TimeGrid", accepted_fields::<TimeGrid>()),
        ("Model", accepted_fields::<ModelInput>()),
        ("HarmonicRequest", accepted_fields::<HarmonicRequest>()),
        ("AbsorberRequest", accepted_fields::<AbsorberRequest>()),
        ("FreeDecayRequest", accepted_fields::<FreeDecayRequest>()),
        ("DecaySignal", accepted_fields::<DecaySignalIn>()),
        ("SampledSignal", accepted_fields::<SignalIn>()),
    ];
    for (name, accepted) in pairs {
        assert!(accepted.len() >= 2, "{name}: {accepted:?}");
        assert_eq!(accepted, documented_fields(s, name), "the fields of {name}");
    }
}
