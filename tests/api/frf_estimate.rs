//! `POST /v1/identify/frf-estimate` on records simulated here: a seeded
//! random force on a 3-DOF chain, its response by `/v1/mdof/response`
//! (exact for the force linear between samples); the H1 estimate against
//! the chain's receptance by `/v1/mdof/forced-response` (times the
//! first-order hold's sinc², which the sampled force goes through), the
//! estimate posted on to `/v1/identify/frf` against `/v1/modal` (its
//! shapes by `/v1/modal/mac`), then the 422s naming their fields.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use serde_json::{Value, json};

use crate::helpers::{TestApp, floats, spawn_app};

const FS: f64 = 32.0;
const SEGMENT: usize = 4096;

/// A 3-mass chain fixed at one end with Rayleigh damping (ζ 3–7 %).
fn chain() -> Value {
    json!({
        "masses": [1.0, 2.0, 1.5],
        "springs": [
            {"dofs": [0], "stiffness": 100.0},
            {"dofs": [0, 1], "stiffness": 80.0},
            {"dofs": [1, 2], "stiffness": 60.0}
        ],
        "rayleigh": {"alpha": 0.2, "beta": 0.01}
    })
}

/// A seeded white force on DOF 0 and the displacement of every DOF.
async fn simulated(app: &TestApp, samples: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut rng = StdRng::seed_from_u64(23);
    let force: Vec<f64> = (0..samples)
        .map(|_| rng.sample::<f64, _>(StandardNormal))
        .collect();
    let r = app
        .post(
            "/v1/mdof/response",
            &json!({"model": chain(), "distribution": [1.0, 0.0, 0.0],
                    "load": {"kind": "record", "sample_rate": {"hz": FS}, "values": force}}),
        )
        .await
        .expect(200);
    let x = (0..3).map(|j| floats(&r["displacement"][j])).collect();
    (force, x)
}

/// The default (H1, Hann, half overlap) estimate of 16 segments of the
/// simulated test.
async fn estimated(app: &TestApp) -> Value {
    let (force, x) = simulated(app, 16 * SEGMENT).await;
    app.post(
        "/v1/identify/frf-estimate",
        &json!({"sample_rate": {"hz": FS}, "inputs": [force], "outputs": x,
                "segment": SEGMENT}),
    )
    .await
    .expect(200)
}

/// H(ω) of every DOF under a unit force on DOF 0.
async fn receptance(app: &TestApp, f_hz: f64) -> Vec<(f64, f64)> {
    let r = app
        .post(
            "/v1/mdof/forced-response",
            &json!({"model": chain(), "force": {"amplitude": [1.0, 0.0, 0.0]}, "frequency": {"hz": f_hz}}),
        )
        .await
        .expect(200);
    floats(&r["displacement"]["re"])
        .into_iter()
        .zip(floats(&r["displacement"]["im"]))
        .collect()
}

#[tokio::test]
async fn h1_of_a_simulated_random_test_is_the_chains_receptance() {
    let app = spawn_app().await;
    let r = estimated(&app).await;
    assert_eq!(r["averages"], 31, "{}", r["method"]);
    let f = floats(&r["frequency_hz"]);
    let mut worst = [0.0f64; 3];
    let mut peak = [0.0f64; 3];
    let (mut low_coherence, mut checked) = (0, 0);
    let band: Vec<usize> = (0..f.len())
        .filter(|&b| f[b] >= 0.2 && f[b] <= 4.0)
        .collect();
    for &b in band.iter().step_by(4) {
        // the force is linear between samples: its spectrum is the
        // samples' times sinc²(f/f_s)
        let hold = (std::f64::consts::PI * f[b] / FS).sin() / (std::f64::consts::PI * f[b] / FS);
        let want = receptance(&app, f[b]).await;
        for (i, (wr, wi)) in want.into_iter().enumerate() {
            let h = &r["frf"][0]["responses"][i];
            let (gr, gi) = (h["re"][b].as_f64().unwrap(), h["im"][b].as_f64().unwrap());
            let (wr, wi) = (wr * hold * hold, wi * hold * hold);
            worst[i] = worst[i].max((gr - wr).hypot(gi - wi));
            peak[i] = peak[i].max(wr.hypot(wi));
            checked += 1;
            if r["coherence"][i][b].as_f64().unwrap() < 0.99 {
                low_coherence += 1;
            }
        }
    }
    for i in 0..3 {
        assert!(
            worst[i] < 0.02 * peak[i],
            "output {i}: |H1 − H| up to {} against a peak of {}",
            worst[i],
            peak[i]
        );
    }
    // only near the anti-resonances, where the response is weakest
    assert!(
        low_coherence * 10 <= checked,
        "{low_coherence} of {checked} bins under 0.99"
    );
}

#[tokio::test]
async fn the_estimate_posts_on_to_identify_frf_and_finds_the_chains_modes() {
    let app = spawn_app().await;
    let r = estimated(&app).await;
    let id = app
        .post(
            "/v1/identify/frf",
            &json!({"frf": r["frf"][0], "modes": 3, "range": [0.2, 3.0], "diagram": true}),
        )
        .await
        .expect(200);
    // the same as a figure: the diagram's three kinds of pole, the modes
    let svg = app
        .post_with(
            "/v1/identify/frf",
            &json!({"frf": r["frf"][0], "modes": 3, "range": [0.2, 3.0], "diagram": true}),
            &[("accept", "image/svg+xml")],
        )
        .await;
    assert_eq!(svg.header("content-type"), "image/svg+xml", "{svg}");
    for text in [
        "stable in frequency and damping",
        "stable in frequency",
        "new",
        "mode 2",
    ] {
        assert!(svg.text.contains(text), "no {text:?} in the diagram's SVG");
    }
    let modal = app
        .post("/v1/modal", &json!({"model": chain()}))
        .await
        .expect(200);
    for k in 0..3 {
        let want = modal["modes"][k]["natural_frequency"]["hz"]
            .as_f64()
            .unwrap();
        let got = id["modes"][k]["natural_frequency"]["hz"].as_f64().unwrap();
        assert!(
            (got / want - 1.0).abs() < 0.005,
            "mode {k}: {got} Hz against {want} Hz\n{id:#}"
        );
        // Rayleigh damping: normal modes, whose phases are collinear
        let (mpc, mpd) = (
            id["modes"][k]["mpc"].as_f64().unwrap(),
            id["modes"][k]["mpd_degrees"].as_f64().unwrap(),
        );
        assert!(mpc > 0.99 && mpd < 3.0, "mode {k}: MPC {mpc}, MPD {mpd}°");
        // and whose quadrature part is small: √(1 − MPC) bounds it here
        let complexity = id["modes"][k]["complexity"].as_f64().unwrap();
        assert!(complexity < 0.1, "mode {k}: complexity {complexity}");
    }
    // the diagram: the orders tried, and each mode's stable poles in it
    let diagram = id["diagram"].as_array().unwrap();
    let max_order = id["fit"]["max_order"].as_u64().unwrap();
    let orders: std::collections::BTreeSet<u64> = diagram
        .iter()
        .map(|p| p["order"].as_u64().unwrap())
        .collect();
    // (an order may give no oscillating pole at all: the lowest here)
    assert!(
        orders.iter().all(|o| (2..=max_order).contains(o)) && orders.contains(&max_order),
        "orders of the diagram: {orders:?}"
    );
    for k in 0..3 {
        let wn = id["modes"][k]["natural_frequency"]["rad_s"]
            .as_f64()
            .unwrap();
        let stable = diagram
            .iter()
            .filter(|p| p["stable"] == true)
            .filter(|p| (p["natural_frequency"]["rad_s"].as_f64().unwrap() / wn - 1.0).abs() < 0.01)
            .count() as u64;
        let wanted = id["modes"][k]["stable_orders"].as_u64().unwrap();
        assert!(
            stable >= wanted,
            "mode {k}: {stable} stable poles in the diagram, {wanted} orders"
        );
    }
    assert!(
        diagram
            .iter()
            .all(|p| p["stable"] == false || p["frequency_stable"] == true)
    );
    // chosen by hand near modes 0 and 2 (3 % off): those two modes
    let hz = |k: usize| {
        modal["modes"][k]["natural_frequency"]["hz"]
            .as_f64()
            .unwrap()
    };
    let chosen = app
        .post(
            "/v1/identify/frf",
            &json!({"frf": r["frf"][0], "range": [0.2, 3.0], "poles": [hz(0) * 1.03, hz(2) * 0.97]}),
        )
        .await
        .expect(200);
    for (i, k) in [(0, 0), (1, 2)] {
        let got = chosen["modes"][i]["natural_frequency"]["hz"]
            .as_f64()
            .unwrap();
        assert!(
            (got / hz(k) - 1.0).abs() < 0.005,
            "pick {i}: {got} Hz, mode {k} {} Hz",
            hz(k)
        );
    }
    assert_eq!(chosen["modes"].as_array().unwrap().len(), 2, "{chosen:#}");
    for (extra, pointer, kind) in [
        (json!({"poles": [2.9]}), "/poles", "data"),
        (json!({"poles": [hz(1), hz(1) * 1.01]}), "/poles", "data"),
        (json!({"poles": [hz(1)], "modes": 1}), "/poles", "domain"),
    ] {
        let mut body = json!({"frf": r["frf"][0], "range": [0.2, 3.0]});
        body.as_object_mut()
            .unwrap()
            .extend(extra.as_object().unwrap().clone());
        let a = app.post("/v1/identify/frf", &body).await;
        let p = a.expect_problem(422, Some(pointer));
        assert_eq!(
            p["type"],
            format!("urn:vibration-service:problem:{kind}"),
            "{a}"
        );
    }
    // the identified shapes against the model's, by /v1/modal/mac
    let a: Vec<Value> = (0..3).map(|k| id["modes"][k]["shape"].clone()).collect();
    let b: Vec<Value> = (0..3)
        .map(|k| json!({"re": modal["modes"][k]["shape"]}))
        .collect();
    let mac = app
        .post("/v1/modal/mac", &json!({"a": a, "b": b}))
        .await
        .expect(200);
    for k in 0..3 {
        let diagonal = mac["mac"][k][k].as_f64().unwrap();
        assert!(diagonal > 0.99, "MAC of mode {k}: {diagonal}\n{mac:#}");
        assert_eq!(mac["best"][k]["index"], k, "{mac:#}");
    }
}

#[tokio::test]
async fn bad_requests_name_their_fields() {
    let app = spawn_app().await;
    let x: Vec<f64> = (0..64).map(|i| (i as f64 * 0.7).sin()).collect();
    let base = |extra: Value| {
        let mut body =
            json!({"sample_rate": {"hz": 10.0}, "inputs": [x], "outputs": [x], "segment": 16});
        if let Value::Object(extra) = extra {
            body.as_object_mut().unwrap().extend(extra);
        }
        body
    };
    let uneven: Vec<f64> = (0..64)
        .map(|i| i as f64 * 0.1 + if i == 5 { 0.01 } else { 0.0 })
        .collect();
    let cases = [
        (
            base(json!({"outputs": [x, x[..60]]})),
            "/outputs/1",
            "sizes",
        ),
        (
            base(json!({"time_s": (0..64).map(|i| i as f64 * 0.1).collect::<Vec<_>>()})),
            "",
            "load",
        ),
        (
            json!({"time_s": uneven, "inputs": [x], "outputs": [x], "segment": 16}),
            "/time_s/5",
            "data",
        ),
        (base(json!({"segment": 128})), "/segment", "domain"),
        (
            base(json!({"inputs": [x, x], "estimator": "h2"})),
            "/estimator",
            "domain",
        ),
        (
            base(json!({"inputs": [x, x], "segment": 64})),
            "/segment",
            "data",
        ),
        (
            // the same record twice: the inputs move together at every bin
            base(json!({"inputs": [x, x]})),
            "/inputs",
            "data",
        ),
    ];
    for (body, pointer, kind) in cases {
        let a = app.post("/v1/identify/frf-estimate", &body).await;
        let p = a.expect_problem(422, Some(pointer));
        assert_eq!(
            p["type"],
            format!("urn:vibration-service:problem:{kind}"),
            "{body}: {a}"
        );
    }
    // a one-sample window and a segment under 8 samples are schema errors
    for body in [
        base(json!({"segment": 4})),
        base(json!({"window": {"kind": "force", "width": 0.0}})),
        base(json!({"window": {"kind": "hann", "width": 0.5}})),
        base(json!({"overlap": 1.0})),
    ] {
        app.post("/v1/identify/frf-estimate", &body)
            .await
            .expect_problem(422, None);
    }
}
