//! Every error status, with its problem body and pointer.

use serde_json::json;

use crate::helpers::{spawn_app, spawn_with};

fn physical() -> serde_json::Value {
    json!({"mass": 2.0, "stiffness": 8.0, "damping": 0.4})
}

#[tokio::test]
async fn malformed_json_is_400() {
    let app = spawn_app().await;
    let a = app
        .post_raw(
            "/v1/sdof/properties",
            "application/json",
            b"{\"system\": ".to_vec(),
        )
        .await;
    app_assert_problem(&a, 400);
    let a = app
        .post_raw(
            "/v1/sdof/properties",
            "application/json",
            b"{} trailing".to_vec(),
        )
        .await;
    app_assert_problem(&a, 400);
}

fn app_assert_problem(a: &crate::helpers::Answer, status: u16) {
    a.expect_problem(status, None);
}

#[tokio::test]
async fn wrong_content_type_is_415() {
    let app = spawn_app().await;
    let a = app
        .post_raw("/v1/sdof/properties", "text/plain", b"{}".to_vec())
        .await;
    app_assert_problem(&a, 415);
    let a = app
        .request(reqwest::Method::POST, "/v1/sdof/properties", &[])
        .await;
    app_assert_problem(&a, 415);
}

#[tokio::test]
async fn body_over_the_limit_is_413() {
    let app = spawn_with(|c| c.max_body_bytes = 1000).await;
    let big = format!(
        "{{\"system\": {{\"mass\": 1, \"stiffness\": 1}}, \"pad\": \"{}\"}}",
        "x".repeat(5000)
    );
    let a = app
        .post_raw("/v1/sdof/properties", "application/json", big.into_bytes())
        .await;
    app_assert_problem(&a, 413);
}

#[tokio::test]
async fn unknown_route_is_404_and_wrong_method_405() {
    let app = spawn_app().await;
    app_assert_problem(&app.get("/v1/nothing-here").await, 404);
    let a = app
        .request(reqwest::Method::GET, "/v1/sdof/properties", &[])
        .await;
    app_assert_problem(&a, 405);
    assert!(a.header("allow").contains("POST"), "{a}");
    let a = app.request(reqwest::Method::DELETE, "/health", &[]).await;
    app_assert_problem(&a, 405);
}

#[tokio::test]
async fn field_errors_point_at_the_field() {
    let app = spawn_app().await;
    let cases = [
        (
            json!({"system": {"mass": 1, "stiffness": 1, "dampnig": 2}}),
            "/system/dampnig",
        ),
        (
            json!({"system": {"mass": "heavy", "stiffness": 1}}),
            "/system/mass",
        ),
        (
            json!({"system": {"mass": -1, "stiffness": 1}}),
            "/system/mass",
        ),
        (json!({"system": {"mass": 1}}), "/system/stiffness"),
        (json!({"system": {"stiffness": 1}}), "/system/mass"),
        (
            // the modal form, with a field of the physical one
            json!({"system": {"mass": 1, "stiffness": 1, "natural_frequency": {"hz": 1}}}),
            "/system/mass",
        ),
        (
            json!({"system": {"natural_frequency": {"hz": 1, "rad_s": 2}}}),
            "/system/natural_frequency/rad_s",
        ),
        (
            json!({"system": {"natural_frequency": {"hz": 0}}}),
            "/system/natural_frequency/hz",
        ),
        (
            json!({"system": {"natural_frequency": {"hz": 1}, "damping_ratio": -0.1}}),
            "/system/damping_ratio",
        ),
        (
            json!({"system": {"mass": 1e308, "stiffness": 1}}),
            "/system/mass",
        ),
        (json!({}), "/system"),
        (json!({"system": [1.0, 2.0]}), "/system"),
        // null is not "absent" where the schema allows no null
        (
            json!({"system": {"mass": 1, "stiffness": 1, "natural_frequency": null}}),
            "/system/natural_frequency",
        ),
    ];
    for (body, pointer) in cases {
        app.post("/v1/sdof/properties", &body)
            .await
            .expect_problem(422, Some(pointer));
    }
}

#[tokio::test]
async fn contradictory_or_missing_combinations_are_422() {
    let app = spawn_app().await;
    let modal = json!({"natural_frequency": {"hz": 1}, "damping_ratio": 0.1});
    let cases = [
        // a force with the modal form and no stiffness
        (
            "/v1/sdof/forced-response",
            json!({"system": modal, "excitation": {"kind": "force", "amplitude": 1, "frequency": {"hz": 1}}}),
            "/system/stiffness",
        ),
        (
            "/v1/sdof/forced-response",
            json!({"system": physical(), "excitation": {"kind": "force", "amplitude": 1}}),
            "/excitation/frequency",
        ),
        (
            "/v1/sdof/forced-response",
            json!({"system": physical(), "excitation": {"kind": "rotor", "amplitude": 1, "frequency": {"hz": 1}}}),
            "/excitation/amplitude",
        ),
        (
            "/v1/sdof/forced-response",
            json!({"system": physical(), "excitation": {"kind": "rotor", "rotor_mass": 1, "frequency": {"hz": 1}}}),
            "/excitation/eccentricity",
        ),
        (
            "/v1/sdof/forced-response",
            json!({"system": physical(), "excitation": {"kind": "twist", "amplitude": 1, "frequency": {"hz": 1}}}),
            "/excitation/kind",
        ),
        // a rotor heavier than the whole machine, k/ωn² = 1000/(2π)² ≈ 25 kg
        (
            "/v1/sdof/forced-response",
            json!({"system": {"natural_frequency": {"hz": 1}, "stiffness": 1000},
                   "excitation": {"kind": "rotor", "rotor_mass": 30, "eccentricity": 0.1, "frequency": {"hz": 1}}}),
            "/excitation/rotor_mass",
        ),
        (
            "/v1/sdof/sweep",
            json!({"system": physical(), "excitation": {"kind": "base", "amplitude": 1, "frequency": {"hz": 1}},
                   "frequencies": {"unit": "hz", "start": 0, "end": 1, "points": 5}}),
            "/excitation/frequency",
        ),
        (
            "/v1/sdof/sweep",
            json!({"system": physical(), "excitation": {"kind": "base", "amplitude": 1},
                   "frequencies": {"unit": "hz", "start": 0, "end": 1, "points": 5, "spacing": "log"}}),
            "/frequencies/start",
        ),
        (
            "/v1/sdof/sweep",
            json!({"system": physical(), "excitation": {"kind": "base", "amplitude": 1},
                   "frequencies": {"unit": "hz", "start": 0, "end": 1, "points": 5_000_000}}),
            "/frequencies/points",
        ),
        (
            "/v1/sdof/free-response",
            json!({"system": physical(), "initial": {"displacement": 1},
                   "time": {"start": 0, "end": 1, "samples": 10, "values": [1]}}),
            // a list with a range's field: the field that does not belong
            "/time/start",
        ),
        (
            "/v1/sdof/free-response",
            json!({"system": physical(), "initial": {"displacement": 1}, "time": {"values": [0, -1]}}),
            "/time/values/1",
        ),
        (
            "/v1/sdof/free-response",
            json!({"system": physical(), "initial": [null, null], "time": {"values": [1]}}),
            "/initial",
        ),
        (
            "/v1/sdof/free-response",
            json!({"system": physical(), "initial": {}, "time": {"start": 0, "end": 1, "samples": 2.5}}),
            "/time/samples",
        ),
        (
            "/v1/harmonic",
            json!({"displacement_amplitude": 1, "velocity_amplitude": 2, "frequency": {"hz": 1}}),
            "/velocity_amplitude",
        ),
    ];
    for (path, body, pointer) in cases {
        app.post(path, &body)
            .await
            .expect_problem(422, Some(pointer));
    }
}

#[tokio::test]
async fn undamped_resonance_names_the_frequency() {
    let app = spawn_app().await;
    // many DOFs: no steady state at a natural frequency (one DOF answers
    // its resonant growth, tests/api/sdof_forced.rs)
    let body = json!({"model": {"masses": [1], "springs": [{"dofs": [0], "stiffness": 4}]},
        "force": {"amplitude": [1]}, "frequency": {"rad_s": 2}});
    let p = app
        .post("/v1/mdof/forced-response", &body)
        .await
        .expect_problem(422, Some("/frequency"));
    assert_eq!(
        p["type"], "urn:vibration-service:problem:undamped-resonance",
        "{p}"
    );
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains("natural frequency 2 rad/s"),
        "{p}"
    );
}

#[tokio::test]
async fn overflowing_results_are_422_not_null() {
    let app = spawn_app().await;
    // finite inputs whose amplitude K·F₀·M = 1e12 · 1e12 · 5e299 overflows
    let body = json!({"system": {"natural_frequency": {"rad_s": 1}, "damping_ratio": 1e-300, "stiffness": 1e-12},
        "excitation": {"kind": "force", "amplitude": 1e12, "frequency": {"rad_s": 1}}});
    let p = app
        .post("/v1/sdof/forced-response", &body)
        .await
        .expect_problem(422, Some(""));
    assert!(p["detail"].as_str().unwrap().contains("overflow"), "{p}");
}

#[tokio::test]
async fn a_computation_past_the_deadline_is_503_with_retry_after() {
    let app = spawn_with(|c| c.deadline_secs = 0.001).await;
    let body = json!({"system": physical(), "excitation": {"kind": "base", "amplitude": 1},
        "frequencies": {"unit": "hz", "start": 0, "end": 10, "points": 1_000_000}});
    let a = app.post("/v1/sdof/sweep", &body).await;
    a.expect_problem(503, None);
    assert_eq!(a.header("retry-after"), "1", "{a}");
}

#[tokio::test]
async fn a_full_pool_answers_503_and_health_stays_up() {
    let app = spawn_with(|c| {
        c.workers = Some(1);
        c.queue = 0;
        c.deadline_secs = 60.0;
    })
    .await;
    let slow = json!({"system": physical(), "initial": {"displacement": 1},
        "time": {"start": 0, "end": 100, "samples": 1_000_000}});
    let busy = {
        let client = app.client.clone();
        let url = app.url("/v1/sdof/free-response");
        tokio::spawn(async move {
            client
                .post(url)
                .json(&slow)
                .send()
                .await
                .map(|r| r.status().as_u16())
        })
    };
    // wait until the slow computation holds the only worker
    let mut running = false;
    for _ in 0..2000 {
        let m = app.get("/metrics").await.text;
        if m.lines()
            .any(|l| l.starts_with("vibration_computations_in_flight 1"))
        {
            running = true;
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(2)).await;
    }
    if running {
        // (properties are answered on the server itself, without a worker)
        let small = json!({"system": physical(), "initial": {"displacement": 1},
            "time": {"start": 0, "end": 1, "samples": 3}});
        let a = app.post("/v1/sdof/free-response", &small).await;
        a.expect_problem(503, None);
        assert_eq!(a.header("retry-after"), "1", "{a}");
        app.get("/health").await.expect(200);
        // a few-DOF modal request is answered on the server itself, and
        // the same for 9 DOFs needs the (busy) worker
        let chain = |n: usize| {
            let mut springs = vec![json!({"dofs": [0], "stiffness": 1})];
            springs.extend((1..n).map(|i| json!({"dofs": [i - 1, i], "stiffness": 1})));
            json!({"model": {"masses": vec![1; n], "springs": springs}})
        };
        let modes = app.post("/v1/modal", &chain(8)).await.expect(200);
        assert_eq!(modes["dof_count"], 8, "{modes}");
        app.post("/v1/modal", &chain(9))
            .await
            .expect_problem(503, None);
        // a large body is turned away before it is parsed, and the client
        // still gets the 503 (not a broken pipe while it sends)
        let n = 300;
        let dense: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| if i == j { 2.0 } else { 0.0 }).collect())
            .collect();
        let big = json!({"model": {"mass": dense, "stiffness": dense}});
        let a = app.post("/v1/modal", &big).await;
        a.expect_problem(503, None);
        assert_eq!(a.header("retry-after"), "1", "{a}");
    }
    assert_eq!(busy.await.unwrap().unwrap(), 200);
    assert!(running, "the slow computation was never seen in flight");
}

#[tokio::test]
async fn integral_numbers_count_as_integers() {
    // JSON Schema's `integer` accepts 3.0, so the service does too
    let app = spawn_app().await;
    let body = json!({"system": physical(), "initial": {"displacement": 1}, "time": {"start": 0, "end": 1, "samples": 3.0}});
    let r = app.post("/v1/sdof/free-response", &body).await.expect(200);
    assert_eq!(r["time_s"].as_array().unwrap().len(), 3);
}

#[tokio::test]
async fn model_sizes_over_their_flags_are_422_naming_the_flag() {
    let app = spawn_with(|c| c.max_springs = 3).await;
    let chain = |n: usize| {
        let springs: Vec<_> = (0..n)
            .map(|i| {
                let dofs = if i == 0 {
                    json!([0])
                } else {
                    json!([i - 1, i])
                };
                json!({"dofs": dofs, "stiffness": 1})
            })
            .collect();
        json!({"model": {"masses": vec![1.0; n], "springs": springs}})
    };
    // three springs are allowed: the modal analysis of a 3-mass chain answers
    app.post("/v1/modal", &chain(3)).await.expect(200);
    let p = app
        .post("/v1/modal", &chain(4))
        .await
        .expect_problem(422, Some("/model/springs"));
    assert!(
        p["detail"].as_str().unwrap().contains("--max-springs"),
        "{p:#}"
    );
    // the sparse path (a few modes of a model of more than 500 masses)
    // counts them too
    let mut body = chain(501);
    body["modes"] = json!(2);
    app.post("/v1/modal", &body)
        .await
        .expect_problem(422, Some("/model/springs"));
}

#[tokio::test]
async fn a_broken_cross_field_rule_has_its_own_problem_type() {
    let app = spawn_app().await;
    // a 2×2 mass with a 1×1 stiffness: schema-valid, breaks `sizes`
    let body = json!({"model": {"mass": [[1, 0], [0, 1]], "stiffness": [[1]]}});
    let p = app
        .post("/v1/modal", &body)
        .await
        .expect_problem(422, Some("/model/stiffness"));
    assert_eq!(p["type"], "urn:vibration-service:problem:sizes", "{p:#}");
    assert_eq!(p["errors"][0]["rule"], "sizes", "{p:#}");
    // a mass over 1e12 breaks the schema: invalid-request, no rule
    let body = json!({"model": {"mass": [[1e13]], "stiffness": [[1]]}});
    let p = app.post("/v1/modal", &body).await.expect_problem(422, None);
    assert_eq!(
        p["type"], "urn:vibration-service:problem:invalid-request",
        "{p:#}"
    );
    assert!(p["errors"][0].get("rule").is_none(), "{p:#}");
    // 2001 masses are schema-valid (the sparse path takes 200 000) but too
    // many for all modes: `cost`; no masses at all break the schema
    let springs: Vec<_> = (0..2001)
        .map(|i| json!({"dofs": [i], "stiffness": 1}))
        .collect();
    let body = json!({"model": {"masses": vec![1.0; 2001], "springs": springs}});
    let p = app
        .post("/v1/modal", &body)
        .await
        .expect_problem(422, Some("/model/masses"));
    assert_eq!(p["type"], "urn:vibration-service:problem:cost", "{p:#}");
    let body = json!({"model": {"masses": [], "springs": []}});
    let p = app
        .post("/v1/modal", &body)
        .await
        .expect_problem(422, Some("/model/masses"));
    assert_eq!(
        p["type"], "urn:vibration-service:problem:invalid-request",
        "{p:#}"
    );
    // the operation documents the rule it applied
    let doc = app.get("/openapi.json").await.expect(200);
    let op = &doc["paths"]["/v1/modal"]["post"];
    assert!(op["x-rules"].as_array().unwrap().contains(&json!("sizes")));
    assert!(op["description"].as_str().unwrap().contains("- `sizes`: "));
}

/// A request that mixes or misses the fields of a union's shapes is told
/// which field and which shapes, whichever union it is.
#[tokio::test]
async fn shape_errors_name_the_field_and_the_accepted_shapes() {
    let app = spawn_app().await;
    let cases = [
        (
            json!({"system": {"mass": 1, "stiffness": 1, "natural_frequency": {"hz": 1}}}),
            "/system/mass",
            "field `mass` is not part of {natural_frequency, damping_ratio?, stiffness?} (accepted: {mass, stiffness, damping?} or {natural_frequency, damping_ratio?, stiffness?})",
        ),
        (
            json!({"system": {"stiffness": 1}}),
            "/system/mass",
            "missing field `mass` (accepted: {mass, stiffness, damping?} or {natural_frequency, damping_ratio?, stiffness?})",
        ),
        (
            json!({"system": {"mass": 1, "stiffness": null}}),
            "/system/stiffness",
            "field `stiffness` must not be null",
        ),
        (
            json!({"system": {"natural_frequency": {}}}),
            "/system/natural_frequency",
            "matches none of the accepted shapes: {hz} or {rad_s} or {rpm}",
        ),
    ];
    for (body, pointer, message) in cases {
        let problem = app
            .post("/v1/sdof/properties", &body)
            .await
            .expect_problem(422, Some(pointer));
        let errors = problem["errors"].as_array().unwrap();
        assert!(
            errors.iter().any(|e| e["message"] == message),
            "{body}: expected {message:?} in {errors:?}"
        );
    }
    // a tagged union names its tags
    let sweep = |excitation: serde_json::Value| {
        json!({"system": {"mass": 1, "stiffness": 1}, "excitation": excitation,
               "frequencies": {"unit": "hz", "values": [1]}})
    };
    let problem = app
        .post(
            "/v1/sdof/sweep",
            &sweep(json!({"kind": "twist", "amplitude": 1})),
        )
        .await
        .expect_problem(422, Some("/excitation/kind"));
    assert_eq!(
        problem["errors"][0]["message"],
        "field `kind` must be one of \"force\", \"base\", \"rotor\"",
        "{problem}"
    );
    app.post("/v1/sdof/sweep", &sweep(json!({"amplitude": 1})))
        .await
        .expect_problem(422, Some("/excitation/kind"));
}
