//! `POST /v1/random/response` against independent truths: the white-noise
//! closed forms and Miles' equation, Parseval (the variance of a long
//! simulated response by `/v1/sdof/response` to a record synthesized from
//! the PSD), a brute-force integral of a 2-DOF model's FRF, and the rank-one
//! cross-spectra of one input; then the 422s naming their fields.

use serde_json::{Value, json};

use crate::helpers::{floats, spawn_app};

const TAU: f64 = std::f64::consts::TAU;

fn near(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        ((got - want) / want).abs() <= tol,
        "{what}: got {got}, expected {want} (relative tolerance {tol})"
    );
}

fn white(lo: f64, hi: f64, g: f64) -> Value {
    json!({"frequency_hz": [lo, hi], "values": [g, g]})
}

#[tokio::test]
async fn white_base_acceleration_gives_miles_and_the_closed_forms() {
    let app = spawn_app().await;
    let (f, zeta, g) = (50.0, 0.04, 0.2);
    let r = app
        .post(
            "/v1/random/response",
            &json!({
                "system": {"natural_frequency": {"hz": f}, "damping_ratio": zeta},
                "input": "base_acceleration",
                "psd": white(f * 1e-5, f * 1e5, g)
            }),
        )
        .await
        .expect(200);
    let wn = TAU * f;
    let s = &r["responses"][0];
    // σ_z² = G/(8ζωn³), σ_ż² = G/(8ζωn)
    near(
        "σ_z",
        s["displacement_rms"].as_f64().unwrap(),
        (g / (8.0 * zeta * wn.powi(3))).sqrt(),
        1e-5,
    );
    near(
        "σ_ż",
        s["velocity_rms"].as_f64().unwrap(),
        (g / (8.0 * zeta * wn)).sqrt(),
        1e-5,
    );
    let miles = (std::f64::consts::FRAC_PI_2 * f * (0.5 / zeta) * g).sqrt();
    let m = &r["miles"];
    near(
        "Miles",
        m["acceleration_rms"].as_f64().unwrap(),
        miles,
        1e-12,
    );
    near(
        "exact / Miles",
        1.0 + m["difference"].as_f64().unwrap(),
        (1.0 + 4.0 * zeta * zeta).sqrt(),
        1e-5,
    );
    near("Q", m["q"].as_f64().unwrap(), 12.5, 1e-12);
    // a narrow-band response crosses zero at about fn
    near("ν₀", s["zero_crossing_rate_hz"].as_f64().unwrap(), f, 1e-3);
    near(
        "input RMS",
        r["input_rms"].as_f64().unwrap(),
        (g * f * (1e5 - 1e-5)).sqrt(),
        1e-12,
    );
}

/// The PSD as a sum of tones a(t) = Σ √(2GΔf) cos(2πf_k t + φ_k), k Δf on
/// the band: over a whole period 1/Δf of the steady state the response's
/// mean square is Σ |H(f_k)|² G Δf, the integral's midpoint rule.
#[tokio::test]
async fn the_integral_of_the_response_psd_is_a_simulated_variance() {
    let app = spawn_app().await;
    let (f, zeta) = (10.0, 0.05);
    let psd = json!({"frequency_hz": [2, 10, 40], "values": [0.5, 1.0, 0.25]});
    let system = json!({"natural_frequency": {"hz": f}, "damping_ratio": zeta});
    let r = app
        .post(
            "/v1/random/response",
            &json!({"system": system, "input": "base_acceleration", "psd": psd}),
        )
        .await
        .expect(200);
    let want = r["responses"][0]["displacement_rms"]
        .as_f64()
        .unwrap()
        .powi(2);
    // G log-log between the breakpoints
    let g = |x: f64| {
        let (f0, f1, g0, g1): (f64, f64, f64, f64) = if x <= 10.0 {
            (2.0, 10.0, 0.5, 1.0)
        } else {
            (10.0, 40.0, 1.0, 0.25)
        };
        g0 * (x / f0).powf((g1 / g0).ln() / (f1 / f0).ln())
    };
    let (df, fs, settle) = (0.02, 400.0, 5.0);
    let tones: Vec<(f64, f64, f64)> = (1..)
        .map(|k| 2.0 + (k as f64 - 0.5) * df)
        .take_while(|&x| x < 40.0)
        .enumerate()
        .map(|(k, x)| {
            (
                x,
                (2.0 * g(x) * df).sqrt(),
                (k as f64 * 2.399_963).rem_euclid(TAU),
            )
        })
        .collect();
    let period = 1.0 / df;
    let n = ((settle + period) * fs) as usize;
    let record: Vec<f64> = (0..=n)
        .map(|i| {
            let t = i as f64 / fs;
            tones
                .iter()
                .map(|(x, a, p)| a * (TAU * x * t + p).cos())
                .sum()
        })
        .collect();
    let sim = app
        .post(
            "/v1/sdof/response",
            &json!({
                "system": system,
                "input": "base_acceleration",
                "load": {"kind": "record", "sample_rate": {"hz": fs}, "values": record}
            }),
        )
        .await
        .expect(200);
    let z = floats(&sim["displacement"]);
    let start = (settle * fs) as usize;
    let tail = &z[start..start + (period * fs) as usize];
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    let var = tail.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / tail.len() as f64;
    // the midpoint rule at 50 tones per half-power band, and the record
    // linear between samples: well under 1 %
    near("simulated variance", var, want, 1e-2);
}

#[tokio::test]
async fn a_two_dof_model_matches_a_brute_force_integral_and_its_cross_spectrum_is_rank_one() {
    let app = spawn_app().await;
    let (m, k, c) = ([1.0, 0.5], [3000.0, 1200.0], [2.0, 0.8]);
    let model = json!({"masses": m, "springs": [
        {"dofs": [0], "stiffness": k[0], "damping": c[0]},
        {"dofs": [0, 1], "stiffness": k[1], "damping": c[1]}
    ]});
    let g = 0.3;
    let r = app
        .post(
            "/v1/random/response",
            &json!({
                "model": model,
                "input": "force",
                "distribution": [0.0, 1.0],
                "psd": white(0.5, 100.0, g),
                "frequencies": {"unit": "hz", "values": [3.0, 8.0, 12.0, 30.0]}
            }),
        )
        .await
        .expect(200);
    // X = (K − ω²M + iωC)⁻¹ [0, 1], trapezoid on 2·10⁶ log-spaced points
    let frf = |f: f64| {
        let w = TAU * f;
        let d = |a: f64, b: f64, cc: f64| (a - w * w * b, w * cc);
        let (a11, a12, a22) = (
            d(k[0] + k[1], m[0], c[0] + c[1]),
            d(-k[1], 0.0, -c[1]),
            d(k[1], m[1], c[1]),
        );
        let mul = |x: (f64, f64), y: (f64, f64)| (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0);
        let det = {
            let (p, q) = (mul(a11, a22), mul(a12, a12));
            (p.0 - q.0, p.1 - q.1)
        };
        let inv = |x: (f64, f64)| {
            let n = det.0 * det.0 + det.1 * det.1;
            mul(x, (det.0 / n, -det.1 / n))
        };
        // the second column of the inverse: [−a12, a11]/det
        (inv((-a12.0, -a12.1)), inv(a11))
    };
    let (lo, hi, n) = (0.5f64, 100.0f64, 2_000_000);
    let mut sums = [0.0f64; 2];
    let mut prev: Option<(f64, [f64; 2])> = None;
    for i in 0..=n {
        let f = lo * (hi / lo).powf(i as f64 / n as f64);
        let (x0, x1) = frf(f);
        let v = [
            (x0.0 * x0.0 + x0.1 * x0.1) * g,
            (x1.0 * x1.0 + x1.1 * x1.1) * g,
        ];
        if let Some((fp, vp)) = prev {
            for j in 0..2 {
                sums[j] += 0.5 * (v[j] + vp[j]) * (f - fp);
            }
        }
        prev = Some((f, v));
    }
    for j in 0..2 {
        let got = r["responses"][j]["displacement_rms"].as_f64().unwrap();
        near(&format!("σ_x{j}"), got * got, sums[j], 1e-6);
    }
    let (s0, s1) = (
        floats(&r["displacement_psd"][0]),
        floats(&r["displacement_psd"][1]),
    );
    let cross = &r["cross_spectra"];
    assert_eq!(cross.as_array().unwrap().len(), 1);
    assert_eq!(cross[0]["dofs"], json!([0, 1]));
    let (re, im) = (floats(&cross[0]["re"]), floats(&cross[0]["im"]));
    for i in 0..4 {
        near(
            "|S01|² = S00 S11",
            re[i] * re[i] + im[i] * im[i],
            s0[i] * s1[i],
            1e-9,
        );
        let (x0, x1) = frf([3.0, 8.0, 12.0, 30.0][i]);
        near("S11", s1[i], (x1.0 * x1.0 + x1.1 * x1.1) * g, 1e-9);
        near("S00", s0[i], (x0.0 * x0.0 + x0.1 * x0.1) * g, 1e-9);
    }
}

#[tokio::test]
async fn bad_random_requests_name_their_fields() {
    let app = spawn_app().await;
    let sys = json!({"natural_frequency": {"hz": 10}, "damping_ratio": 0.05});
    let psd = white(1.0, 100.0, 1.0);
    let cases = [
        (json!({"system": sys, "psd": psd}), "/system/stiffness"),
        (
            json!({"system": sys, "input": "base_acceleration", "psd": {"frequency_hz": [1, 2, 3], "values": [1, 1]}}),
            "/psd/values",
        ),
        (
            json!({"system": sys, "input": "base_acceleration", "psd": {"frequency_hz": [5, 2], "values": [1, 1]}}),
            "/psd/frequency_hz/1",
        ),
        (
            json!({"system": {"natural_frequency": {"hz": 10}}, "input": "base_acceleration", "psd": psd}),
            "/system",
        ),
        (
            json!({"model": {"masses": [1, 1], "springs": [{"dofs": [0], "stiffness": 1, "damping": 1}]}, "psd": psd}),
            "/distribution",
        ),
        (
            json!({"model": {"masses": [1], "springs": [{"dofs": [0], "stiffness": 1, "damping": 1}]},
                   "input": "base_acceleration", "psd": psd, "outputs": [3]}),
            "/outputs/0",
        ),
        (
            json!({"system": sys, "model": {"masses": [1], "springs": []}, "psd": psd}),
            "/system",
        ),
    ];
    for (body, pointer) in cases {
        app.post("/v1/random/response", &body)
            .await
            .expect_problem(422, Some(pointer));
    }
}
