//! `POST /v1/identify/operational` on records simulated here: seeded
//! independent white forces on every DOF of 3- and 5-DOF unit chains with
//! Rayleigh damping, the displacements by `/v1/mdof/response`; the modes
//! found by SSI and by FDD against the chain's own (frequencies and
//! damping ratios in closed form by `synthetic::chain_modes`, shapes by
//! `/v1/modal` and `/v1/modal/mac`), then the options and the 422s.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use serde_json::{Value, json};

use crate::helpers::{TestApp, floats, spawn_app, spawn_with};
use crate::synthetic::chain_modes;

const FS: f64 = 2.0;
const SAMPLES: usize = 65_536;
/// C = αM + βK: ζ 2.7–5.3 % on the 5-DOF chain, 3–5 % on the 3-DOF one.
const ALPHA: f64 = 0.03;
const BETA: f64 = 0.02;
/// FDD's segments: 0.49 mHz bins, 31 averages at half overlap.
const SEGMENT: usize = 4096;

/// `n` unit masses, fixed at DOF 0's end, unit springs.
fn chain(n: usize) -> Value {
    let mut springs = vec![json!({"dofs": [0], "stiffness": 1.0})];
    springs.extend((1..n).map(|j| json!({"dofs": [j - 1, j], "stiffness": 1.0})));
    json!({"masses": vec![1.0; n], "springs": springs,
           "rayleigh": {"alpha": ALPHA, "beta": BETA}})
}

/// The displacements of every DOF under seeded independent white forces.
async fn simulated(app: &TestApp, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = StdRng::seed_from_u64(seed);
    let forces: Vec<Vec<f64>> = (0..n)
        .map(|_| {
            (0..SAMPLES)
                .map(|_| rng.sample::<f64, _>(StandardNormal))
                .collect()
        })
        .collect();
    let r = app
        .post(
            "/v1/mdof/response",
            &json!({"model": chain(n),
                    "forces": {"sample_rate": {"hz": FS}, "values": forces}}),
        )
        .await
        .expect(200);
    (0..n).map(|j| floats(&r["displacement"][j])).collect()
}

/// Each mode of `id` within 1 % in frequency and 20 % in damping of the
/// chain's, and its shape's MAC with the model's over 0.95.
async fn holds_to_the_model(app: &TestApp, n: usize, id: &Value, what: &str) {
    let truth = chain_modes(n, ALPHA, BETA);
    let modes = id["modes"].as_array().unwrap();
    assert_eq!(modes.len(), n, "{what}: {id:#}");
    for (k, (&(wn, zeta), m)) in truth.iter().zip(modes).enumerate() {
        let w = m["natural_frequency"]["rad_s"].as_f64().unwrap();
        let z = m["damping_ratio"].as_f64().unwrap();
        assert!(
            (w / wn - 1.0).abs() < 0.01,
            "{what}, mode {k}: {w} rad/s against {wn}\n{m:#}"
        );
        assert!(
            (z / zeta - 1.0).abs() < 0.2,
            "{what}, mode {k}: ζ {z} against {zeta}\n{m:#}"
        );
    }
    let worst = |f: &dyn Fn(&Value, (f64, f64)) -> f64| {
        modes
            .iter()
            .zip(&truth)
            .map(|(m, &t)| f(m, t))
            .fold(0.0, f64::max)
    };
    eprintln!(
        "{what}: worst ωn error {:.3} %, worst ζ error {:.1} %",
        100.0
            * worst(&|m, t| (m["natural_frequency"]["rad_s"].as_f64().unwrap() / t.0 - 1.0).abs()),
        100.0 * worst(&|m, t| (m["damping_ratio"].as_f64().unwrap() / t.1 - 1.0).abs())
    );
    let modal = app
        .post("/v1/modal", &json!({"model": chain(n)}))
        .await
        .expect(200);
    let a: Vec<Value> = modes.iter().map(|m| m["shape"].clone()).collect();
    let b: Vec<Value> = (0..n)
        .map(|k| json!({"re": modal["modes"][k]["shape"]}))
        .collect();
    let mac = app
        .post("/v1/modal/mac", &json!({"a": a, "b": b}))
        .await
        .expect(200);
    for k in 0..n {
        let diagonal = mac["mac"][k][k].as_f64().unwrap();
        assert!(
            diagonal > 0.95,
            "{what}, MAC of mode {k}: {diagonal}\n{mac:#}"
        );
    }
}

#[tokio::test]
async fn ssi_finds_the_modes_of_chains_under_white_noise() {
    let app = spawn_app().await;
    for (n, seed) in [(3, 5), (5, 7)] {
        let y = simulated(&app, n, seed).await;
        let id = app
            .post(
                "/v1/identify/operational",
                &json!({"sample_rate": {"hz": FS}, "outputs": y,
                        "method": {"kind": "ssi", "block_rows": 30, "diagram": true}}),
            )
            .await
            .expect(200);
        holds_to_the_model(&app, n, &id, &format!("SSI, {n} DOFs")).await;
        // the diagram holds every order's poles, each mode's stable ones
        let diagram = id["diagram"].as_array().unwrap();
        for m in id["modes"].as_array().unwrap() {
            let wn = m["natural_frequency"]["rad_s"].as_f64().unwrap();
            let stable = diagram
                .iter()
                .filter(|p| p["stable"] == true)
                .filter(|p| {
                    (p["natural_frequency"]["rad_s"].as_f64().unwrap() / wn - 1.0).abs() < 0.01
                })
                .count() as u64;
            assert!(stable >= m["stable_orders"].as_u64().unwrap(), "{m:#}");
            assert!(m["bell"].is_null() && m["mpc"].as_f64().unwrap() > 0.95);
            assert!(m["complexity"].as_f64().unwrap() < 0.2, "{m:#}");
        }
        assert!(
            diagram
                .iter()
                .all(|p| p["order"].as_u64().unwrap() % 2 == 0)
        );
    }
}

#[tokio::test]
async fn fdd_finds_the_modes_of_chains_under_white_noise() {
    let app = spawn_app().await;
    for (n, seed) in [(3, 5), (5, 7)] {
        let y = simulated(&app, n, seed).await;
        let id = app
            .post(
                "/v1/identify/operational",
                &json!({"sample_rate": {"hz": FS}, "outputs": y, "modes": n,
                        "method": {"kind": "fdd", "segment": SEGMENT, "singular_values": true}}),
            )
            .await
            .expect(200);
        holds_to_the_model(&app, n, &id, &format!("FDD, {n} DOFs")).await;
        for m in id["modes"].as_array().unwrap() {
            let bell = &m["bell"];
            let hz = |key: &str| bell[key]["hz"].as_f64().unwrap();
            assert!(hz("lo") <= hz("peak") && hz("peak") <= hz("hi"), "{m:#}");
            assert!(bell["extrema"].as_u64().unwrap() >= 2, "{m:#}");
        }
        let sv = id["singular_values"].as_array().unwrap();
        assert_eq!(sv.len(), n);
        assert_eq!(
            id["frequency_hz"].as_array().unwrap().len(),
            SEGMENT / 2 + 1
        );
        // s₁ ≥ s₂ ≥ … at every bin
        for pair in sv.windows(2) {
            let (a, b) = (floats(&pair[0]), floats(&pair[1]));
            assert!(a.iter().zip(&b).all(|(x, y)| x >= y));
        }
    }
}

#[tokio::test]
async fn picks_range_and_arrow_answers() {
    let app = spawn_app().await;
    let y = simulated(&app, 3, 11).await;
    let truth = chain_modes(3, ALPHA, BETA);
    let hz = |k: usize| truth[k].0 / std::f64::consts::TAU;
    for method in [
        json!({"kind": "ssi"}),
        json!({"kind": "fdd", "segment": 4096}),
    ] {
        // picks 4 % off modes 0 and 2, in rad/s
        let picked = app
            .post(
                "/v1/identify/operational",
                &json!({"sample_rate": {"hz": FS}, "outputs": y, "method": method,
                        "unit": "rad_s", "poles": [truth[0].0 * 1.04, truth[2].0 * 0.96]}),
            )
            .await
            .expect(200);
        let modes = picked["modes"].as_array().unwrap();
        assert_eq!(modes.len(), 2, "{picked:#}");
        for (m, k) in modes.iter().zip([0, 2]) {
            let f = m["natural_frequency"]["hz"].as_f64().unwrap();
            assert!((f / hz(k) - 1.0).abs() < 0.01, "{method}: {f} Hz, mode {k}");
        }
        // a range around mode 1 alone
        let ranged = app
            .post(
                "/v1/identify/operational",
                &json!({"sample_rate": {"hz": FS}, "outputs": y, "method": method,
                        "range": [hz(1) * 0.8, hz(1) * 1.2]}),
            )
            .await
            .expect(200);
        assert_eq!(ranged["modes"].as_array().unwrap().len(), 1, "{ranged:#}");
    }
    // the figures: SSI's diagram, FDD's singular values, marked modes
    for (method, texts) in [
        (
            json!({"kind": "ssi", "diagram": true}),
            ["stable in frequency and damping", "mode 2"],
        ),
        (
            json!({"kind": "fdd", "singular_values": true}),
            ["s1", "mode 2"],
        ),
        (json!({"kind": "ssi"}), ["Damping ratio", "3 modes"]),
    ] {
        let a = app
            .post_with(
                "/v1/identify/operational",
                &json!({"sample_rate": {"hz": FS}, "outputs": y, "method": method}),
                &[("accept", "image/svg+xml")],
            )
            .await;
        assert_eq!(a.status, 200, "{a}");
        assert_eq!(a.header("content-type"), "image/svg+xml");
        for text in texts {
            assert!(a.text.contains(text), "{method}: no {text:?} in the SVG");
        }
    }
    // the singular values as Arrow columns, the same as in JSON
    let body = json!({"sample_rate": {"hz": FS}, "outputs": y,
                      "method": {"kind": "fdd", "segment": 1024, "singular_values": true}});
    let json_answer = app
        .post("/v1/identify/operational", &body)
        .await
        .expect(200);
    let a = app
        .post_with(
            "/v1/identify/operational",
            &body,
            &[("accept", "application/vnd.apache.arrow.stream")],
        )
        .await;
    assert_eq!(a.status, 200, "{a}");
    let reader =
        arrow_ipc::reader::StreamReader::try_new(std::io::Cursor::new(&a.bytes), None).unwrap();
    let schema = reader.schema();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    assert_eq!(
        names,
        [
            "frequency_hz",
            "singular_value0",
            "singular_value1",
            "singular_value2"
        ]
    );
    let batches: Vec<_> = reader.map(|b| b.unwrap()).collect();
    let column: Vec<f64> = batches
        .iter()
        .flat_map(|b| {
            let c = b.column(1).as_any();
            let c = c.downcast_ref::<arrow_array::Float64Array>().unwrap();
            c.values().to_vec()
        })
        .collect();
    assert_eq!(column, floats(&json_answer["singular_values"][0]));
}

/// The records as a CSV body, the rest in its `# request:` line: the
/// same answer as JSON; a cell that is not a number is named.
#[tokio::test]
async fn csv_bodies_answer_like_json_ones() {
    let app = spawn_app().await;
    let y = simulated(&app, 3, 13).await;
    let rest = json!({"sample_rate": {"hz": FS}, "method": {"kind": "ssi"}});
    let mut body = json!({"outputs": y});
    body.as_object_mut()
        .unwrap()
        .extend(rest.as_object().unwrap().clone());
    let want = app
        .post("/v1/identify/operational", &body)
        .await
        .expect(200);
    let mut csv = format!(
        "# ambient test, three sensors\n# request: {rest}\n/outputs/0,/outputs/1,/outputs/2\n"
    );
    // shortest round-trip text of each f64, so the numbers are the same
    for ((a, b), c) in y[0].iter().zip(&y[1]).zip(&y[2]) {
        csv.push_str(&format!("{a:?},{b:?},{c:?}\n"));
    }
    let got = app
        .post_raw(
            "/v1/identify/operational",
            "text/csv",
            csv.clone().into_bytes(),
        )
        .await
        .expect(200);
    assert_eq!(got, want);
    let bad = csv.replacen(
        "\n/outputs/0,/outputs/1,/outputs/2\n",
        "\n/outputs/0,/outputs/1,/outputs/2\n1,x,2\n",
        1,
    );
    app.post_raw("/v1/identify/operational", "text/csv", bad.into_bytes())
        .await
        .expect_problem(422, Some("/outputs/1/0"));
    let no_header = app
        .post_raw(
            "/v1/identify/operational",
            "text/csv",
            b"# nothing\n".to_vec(),
        )
        .await;
    assert_eq!(no_header.status, 400, "{no_header}");
    assert!(no_header.text.contains("malformed-csv"), "{no_header}");
}

#[tokio::test]
async fn bad_requests_name_their_fields() {
    let app = spawn_app().await;
    let y: Vec<Vec<f64>> = (0..2)
        .map(|c| (0..400).map(|t| ((t * (c + 3)) as f64).sin()).collect())
        .collect();
    let base = json!({"sample_rate": {"hz": 10.0}, "outputs": y});
    let cases = [
        (
            json!({"outputs": [vec![1.0; 400], vec![1.0; 300]]}),
            "/outputs/1",
            "sizes",
        ),
        (
            json!({"method": {"kind": "ssi", "block_rows": 301}}),
            "/method/block_rows",
            "cost",
        ),
        (
            json!({"method": {"kind": "ssi", "block_rows": 250}}),
            "/method/block_rows",
            "domain",
        ),
        (
            json!({"method": {"kind": "ssi", "block_rows": 10, "max_order": 40}}),
            "/method/max_order",
            "domain",
        ),
        (
            json!({"method": {"kind": "fdd", "segment": 1024}}),
            "/method/segment",
            "domain",
        ),
        (json!({"modes": 2, "poles": [1.0]}), "/poles", "domain"),
        (json!({"range": [2.0, 1.0]}), "/range", "order"),
        (
            json!({"method": {"kind": "fdd", "poles": [1.0]}}),
            "/method/poles",
            "invalid-request",
        ),
    ];
    for (extra, pointer, kind) in cases {
        let mut body = base.clone();
        body.as_object_mut()
            .unwrap()
            .extend(extra.as_object().unwrap().clone());
        let a = app.post("/v1/identify/operational", &body).await;
        let p = a.expect_problem(422, Some(pointer));
        assert!(p["type"].as_str().unwrap().ends_with(kind), "{extra}: {a}");
    }
    // the correlations' products are checked against the sample limit
    let small = spawn_with(|c| c.max_samples = 1000).await;
    let long: Vec<Vec<f64>> = (0..8)
        .map(|c| (0..1000).map(|t| ((t * (c + 3)) as f64).sin()).collect())
        .collect();
    small
        .post(
            "/v1/identify/operational",
            &json!({"sample_rate": {"hz": 10.0}, "outputs": long}),
        )
        .await
        .expect_problem(422, Some("/outputs"));
}
