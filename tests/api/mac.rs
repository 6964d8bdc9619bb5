//! `POST /v1/modal/mac` against its definition worked out here for the
//! example's shapes, the AutoMAC's unit diagonal and best matches, and the
//! 422s naming their fields. (Shapes identified from FRFs against the
//! model's: `frf_estimate.rs`.)

use serde_json::{Value, json};

use crate::helpers::{floats, spawn_app};

/// |aᴴb|² / ((aᴴa)(bᴴb)) of (re, im) vectors.
fn mac(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (&(ar, ai), &(br, bi)) in a.iter().zip(b) {
        // conj(a) b
        re += ar * br + ai * bi;
        im += ar * bi - ai * br;
    }
    let norm = |v: &[(f64, f64)]| v.iter().map(|(r, i)| r * r + i * i).sum::<f64>();
    (re * re + im * im) / (norm(a) * norm(b))
}

fn shape(v: &Value) -> Vec<(f64, f64)> {
    let re = floats(&v["re"]);
    let im = if v["im"].is_null() {
        vec![0.0; re.len()]
    } else {
        floats(&v["im"])
    };
    re.into_iter().zip(im).collect()
}

#[tokio::test]
async fn the_matrix_is_the_definition_and_the_automac_has_a_unit_diagonal() {
    let app = spawn_app().await;
    let body: Value =
        serde_json::from_str(include_str!("../../examples/requests/modal_mac.json")).unwrap();
    let r = app.post("/v1/modal/mac", &body).await.expect(200);
    assert_eq!(r["auto"], false);
    for i in 0..2 {
        for j in 0..2 {
            let want = mac(&shape(&body["a"][i]), &shape(&body["b"][j]));
            let got = r["mac"][i][j].as_f64().unwrap();
            assert!(
                (got - want).abs() < 1e-14,
                "MAC[{i}][{j}] {got} against {want}"
            );
        }
        assert_eq!(r["best"][i]["index"], i, "{r:#}");
    }
    let auto = app
        .post("/v1/modal/mac", &json!({"a": body["b"]}))
        .await
        .expect(200);
    assert_eq!(auto["auto"], true);
    for i in 0..2 {
        assert!((auto["mac"][i][i].as_f64().unwrap() - 1.0).abs() < 1e-14);
        // the best match of each is the other, itself excluded
        assert_eq!(auto["best"][i]["index"], 1 - i, "{auto:#}");
    }
    let one = app
        .post("/v1/modal/mac", &json!({"a": [{"re": [1.0, 2.0]}]}))
        .await
        .expect(200);
    assert_eq!(one["best"], json!([null]));
}

#[tokio::test]
async fn bad_requests_name_their_fields() {
    let app = spawn_app().await;
    let cases = [
        (
            json!({"a": [{"re": [1.0, 2.0]}], "b": [{"re": [1.0]}]}),
            "/b/0/re",
            "sizes",
        ),
        (
            json!({"a": [{"re": [1.0, 2.0], "im": [0.0]}]}),
            "/a/0/im",
            "sizes",
        ),
        (
            json!({"a": [{"re": [1.0, 2.0]}, {"re": [0.0, 0.0]}]}),
            "/a/1",
            "data",
        ),
    ];
    for (body, pointer, kind) in cases {
        let a = app.post("/v1/modal/mac", &body).await;
        let p = a.expect_problem(422, Some(pointer));
        assert_eq!(
            p["type"],
            format!("urn:vibration-service:problem:{kind}"),
            "{body}: {a}"
        );
    }
    app.post("/v1/modal/mac", &json!({"a": []}))
        .await
        .expect_problem(422, Some("/a"));
}

#[tokio::test]
async fn the_svg_is_a_heat_map_with_the_values_written_in() {
    let app = spawn_app().await;
    let body = json!({"a": [{"re": [1.0, 0.0]}, {"re": [1.0, 1.0]}]});
    let a = app
        .post_with("/v1/modal/mac", &body, &[("accept", "image/svg+xml")])
        .await;
    assert_eq!(a.status, 200, "{a}");
    assert_eq!(a.header("content-type"), "image/svg+xml");
    // the AutoMAC: 1 on the diagonal, ½ off it, two rectangles a cell
    for text in ["AutoMAC", "1.00", "0.50", "shape of a [index]"] {
        assert!(a.text.contains(text), "no {text:?} in\n{}", a.text);
    }
    assert!(a.text.matches("<rect").count() >= 4, "{}", a.text);
}
