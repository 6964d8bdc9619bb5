//! Universal-file bodies (`Content-Type: text/x-uff`): a file of FRFs
//! written by pyuff (`fixtures/chain3.uff`, from `python
//! tests/clients/uff_files.py --fixture`) on `/v1/identify/frf`, against
//! the chain's closed-form modes and the same FRFs in JSON; time records
//! on `/v1/identify/frf-estimate` and `/v1/identify/operational`, answered
//! exactly as the same records in JSON; the media type taken exactly where
//! the OpenAPI document declares it; the 400s and 422s.

use serde_json::{Value, json};

use crate::helpers::{TestApp, close, floats, spawn_app};
use crate::synthetic::{Noise, chain_frf, chain_modes};

const UFF: &str = "text/x-uff";
/// Receptances of a 3-DOF unit chain, C = 0.03M + 0.02K, force at DOF 0,
/// at 0.01 + 0.001k Hz, k < 391 (pyuff's ASCII: 12 significant digits).
const CHAIN3: &str = include_str!("fixtures/chain3.uff");
const ALPHA: f64 = 0.03;
const BETA: f64 = 0.02;

/// Real time records as datasets 58, each `(ordinate type, values)`, every
/// `step` seconds: record 6 in its fixed columns, the rest free-format.
fn records_file(records: &[(u32, &[f64])], step: f64) -> String {
    let mut file = String::new();
    for (node, (ordinate, values)) in records.iter().enumerate() {
        let numbers: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
        file.push_str(&format!(
            "    -1\n    58\nid 1\nid 2\nid 3\nid 4\nid 5\n\
             {:5}{:10}{:5}{:10} {:>10}{:10}{:4} {:>10}{:10}{:4}\n\
             4 {} 1 0.0 {step:e} 0.0\n17 0 0 0\n{ordinate} 0 0 0\n0 0 0 0\n0 0 0 0\n{}\n    -1\n",
            1,
            0,
            0,
            0,
            "NONE",
            node + 1,
            3,
            "NONE",
            0,
            0,
            values.len(),
            numbers.join("\n")
        ));
    }
    file
}

async fn post_uff(
    app: &TestApp,
    path: &str,
    request: &Value,
    file: &str,
) -> crate::helpers::Answer {
    let body = format!("# a test file\n# request: {request}\n{file}");
    app.post_raw(path, UFF, body.into_bytes()).await
}

fn with(request: &Value, fields: Value) -> Value {
    let mut body = request.clone();
    body.as_object_mut()
        .unwrap()
        .extend(fields.as_object().unwrap().clone());
    body
}

#[tokio::test]
async fn a_pyuff_file_of_frfs_gives_the_chains_modes_as_json_does() {
    let app = spawn_app().await;
    let request = json!({"modes": 3});
    let got = post_uff(&app, "/v1/identify/frf", &request, CHAIN3)
        .await
        .expect(200);
    let modes = got["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 3, "{got:#}");
    for (m, (wn, zeta)) in modes.iter().zip(chain_modes(3, ALPHA, BETA)) {
        close(
            "ωn",
            m["natural_frequency"]["rad_s"].as_f64().unwrap(),
            wn,
            1e-6,
        );
        close("ζ", m["damping_ratio"].as_f64().unwrap(), zeta, 1e-5);
    }
    let f: Vec<f64> = (0..391).map(|k| 0.01 + k as f64 * 0.001).collect();
    let w: Vec<f64> = f.iter().map(|f| 2.0 * std::f64::consts::PI * f).collect();
    let responses: Vec<Value> = chain_frf(3, ALPHA, BETA, &w, 0.0, 0)
        .into_iter()
        .map(|(re, im)| json!({"re": re, "im": im}))
        .collect();
    let frf = json!({"frf": {"unit": "hz", "quantity": "displacement", "frequency": f,
                             "responses": responses}});
    let want = app
        .post("/v1/identify/frf", &with(&request, frf))
        .await
        .expect(200);
    for (a, b) in modes.iter().zip(want["modes"].as_array().unwrap()) {
        for key in ["natural_frequency", "damping_ratio"] {
            let (a, b) = (&a[key], &b[key]);
            let (x, y) = (a.get("hz").unwrap_or(a), b.get("hz").unwrap_or(b));
            close(key, x.as_f64().unwrap(), y.as_f64().unwrap(), 1e-8);
        }
    }
}

#[tokio::test]
async fn time_records_answer_as_the_same_records_in_json() {
    let app = spawn_app().await;
    let mut noise = Noise::new(7, 1.0);
    let force: Vec<f64> = (0..4096).map(|_| noise.sample()).collect();
    // two velocity responses: a moving average and a one-pole filter
    let smooth: Vec<f64> = force
        .windows(3)
        .map(|w| w.iter().sum::<f64>() / 3.0)
        .chain([0.0, 0.0])
        .collect();
    let mut lag = 0.0;
    let pole: Vec<f64> = force
        .iter()
        .map(|f| {
            lag = 0.9 * lag + f;
            lag
        })
        .collect();
    let rest = json!({"segment": 512});
    let file = records_file(&[(13, &force), (11, &smooth), (11, &pole)], 0.5);
    let got = post_uff(&app, "/v1/identify/frf-estimate", &rest, &file)
        .await
        .expect(200);
    let json = json!({"sample_rate": {"hz": 2.0}, "quantity": "velocity",
                      "inputs": [force], "outputs": [smooth, pole]});
    let want = app
        .post("/v1/identify/frf-estimate", &with(&rest, json))
        .await
        .expect(200);
    assert_eq!(got, want);
    assert_eq!(floats(&got["frf"][0]["responses"][1]["re"]).len(), 257);

    let refused = post_uff(&app, "/v1/identify/operational", &json!({}), &file)
        .await
        .expect_problem(422, Some(""));
    assert!(refused.to_string().contains("force record"), "{refused}");
    let rest = json!({"method": {"kind": "fdd", "segment": 256}});
    let file = records_file(&[(11, &smooth), (11, &pole)], 0.5);
    let got = post_uff(&app, "/v1/identify/operational", &rest, &file)
        .await
        .expect(200);
    let json = json!({"sample_rate": {"hz": 2.0}, "outputs": [smooth, pole]});
    let want = app
        .post("/v1/identify/operational", &with(&rest, json))
        .await
        .expect(200);
    assert_eq!(got, want);
}

#[tokio::test]
async fn one_record_answers_as_the_same_record_in_json() {
    let app = spawn_app().await;
    let (fs, x) = crate::synthetic::decay(10.0, 0.02, 0.3, 0.01, 3);
    let file = records_file(&[(8, &x)], 1.0 / fs);
    let cases = [
        (
            "/v1/identify/free-decay",
            json!({"signal": {"sample_rate_hz": fs, "displacement": x}}),
        ),
        (
            "/v1/signal/features",
            json!({"signal": {"sample_rate_hz": fs, "values": x}}),
        ),
        (
            "/v1/spectrum/shock",
            json!({"record": {"sample_rate_hz": fs, "values": x},
            "frequencies": {"unit": "hz", "start": 0.5, "end": 10, "points": 20}}),
        ),
    ];
    for (path, json) in cases {
        let mut rest = json.clone();
        rest.as_object_mut()
            .unwrap()
            .retain(|k, _| k == "frequencies");
        let got = post_uff(&app, path, &rest, &file).await.expect(200);
        let want = app.post(path, &json).await.expect(200);
        assert_eq!(got, want, "{path}");
    }
    let two = records_file(&[(8, &x), (8, &x)], 1.0 / fs);
    let refused = post_uff(&app, "/v1/signal/features", &json!({}), &two)
        .await
        .expect_problem(422, Some(""));
    assert!(refused.to_string().contains("one time record"), "{refused}");
}

#[tokio::test]
async fn the_media_type_is_taken_exactly_where_the_document_declares_it() {
    let app = spawn_app().await;
    let doc = app.get("/openapi.json").await.expect(200);
    let file = records_file(&[(12, &[1.0, 2.0, 3.0])], 0.5);
    let mut declared = Vec::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        let Some(content) = item.pointer("/post/requestBody/content") else {
            continue;
        };
        let answer = post_uff(&app, path, &json!({}), &file).await;
        if content.get(UFF).is_some() {
            declared.push(path.clone());
            assert_ne!(answer.status, 415, "{answer}");
        } else {
            assert_eq!(answer.status, 415, "{answer}");
        }
    }
    declared.sort();
    assert_eq!(
        declared,
        [
            "/v1/identify/free-decay",
            "/v1/identify/frf",
            "/v1/identify/frf-estimate",
            "/v1/identify/operational",
            "/v1/signal/features",
            "/v1/spectrum/response",
            "/v1/spectrum/shock"
        ]
    );
}

#[tokio::test]
async fn unreadable_files_are_400s_and_misfits_422s() {
    let app = spawn_app().await;
    let binary = CHAIN3.replacen("    58  ", "    58b ", 1);
    for (file, expected) in [
        (binary.as_str(), "binary datasets"),
        ("/outputs/0\n1\n2\n", "outside any dataset"),
        ("", "no dataset 58"),
    ] {
        let answer = app
            .post_raw("/v1/identify/frf", UFF, file.as_bytes().to_vec())
            .await;
        assert_eq!(answer.status, 400, "{answer}");
        assert!(
            answer.text.contains("malformed-uff") && answer.text.contains(expected),
            "{answer}"
        );
    }
    let records = records_file(&[(12, &[1.0, 2.0])], 0.5);
    let misfit = post_uff(&app, "/v1/identify/frf", &json!({}), &records)
        .await
        .expect_problem(422, Some(""));
    assert!(misfit.to_string().contains("function type 1"), "{misfit}");
    // the file's arrays then meet the JSON body's own rules
    let short = post_uff(&app, "/v1/identify/operational", &json!({}), &records)
        .await
        .expect(422);
    assert!(
        short["errors"].as_array().is_some_and(|e| !e.is_empty()),
        "{short}"
    );
}
