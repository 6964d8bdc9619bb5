//! `/v1/identify/*` and `/v1/signal/features` on synthetic measurements
//! with seeded noise (truth known), and their 422s.

use serde_json::{Value, json};

use crate::helpers::{close, spawn_app, spawn_with};
use crate::synthetic;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn within(what: &str, got: f64, want: f64, rel: f64) {
    let err = (got / want - 1.0).abs();
    assert!(
        err <= rel,
        "{what}: got {got}, want {want} (relative error {err:e} > {rel:e})"
    );
}

#[tokio::test]
async fn free_decay_with_noise_meets_the_bounds() {
    let app = spawn_app().await;
    for zeta in [0.005, 0.02, 0.1] {
        for (noise, zeta_tol, wn_tol) in [(0.01, 0.02, 1e-3), (0.05, 0.1, 5e-3)] {
            let (fs, x) = synthetic::decay(10.0, zeta, 0.3, noise, 42);
            let r = app
                .post(
                    "/v1/identify/free-decay",
                    &json!({"signal": {"sample_rate_hz": fs, "displacement": x},
                        "static_test": {"force": 50.0, "deflection": 0.01}}),
                )
                .await
                .expect(200);
            let case = format!("ζ = {zeta}, noise {noise}");
            within(
                &format!("ζ ({case})"),
                f(&r["damping_ratio"]),
                zeta,
                zeta_tol,
            );
            within(
                &format!("ωn ({case})"),
                f(&r["natural_frequency"]["rad_s"]),
                10.0,
                wn_tol,
            );
            close("offset", f(&r["offset"]), 0.3, 3.0 * noise);
            // the fitted curve: unit amplitude, zero phase
            close("A", f(&r["amplitude"]), 1.0, 3.0 * noise);
            close("φ", f(&r["phase_rad"]), 0.0, 3.0 * noise);
            assert_eq!(r["method"], "least_squares");
            assert!(r["peaks_used"].as_u64().unwrap() >= 3, "{case}");
            // δ and T consistent with ζ, ωn (5.3.2)
            let (d, t) = (f(&r["log_decrement"]), f(&r["damped_period_s"]));
            let root = (4.0 * std::f64::consts::PI.powi(2) + d * d).sqrt();
            close("ζ(δ)", d / root, f(&r["damping_ratio"]), 1e-12);
            close(
                "ωn(δ, T)",
                root / t,
                f(&r["natural_frequency"]["rad_s"]),
                1e-12,
            );
            // static test: k = F/d, m = k/ωn², c = 2ζ√(km)
            let (k, m) = (f(&r["stiffness"]), f(&r["mass"]));
            close("k", k, 5000.0, 1e-12);
            within("m", m, 5000.0 / 100.0, 2.0 * wn_tol + 1e-12);
        }
    }
}

#[tokio::test]
async fn free_decay_from_t_and_delta_and_from_peaks() {
    let app = spawn_app().await;
    let (wn, z) = (10.0f64, 0.05f64);
    let wd = wn * (1.0 - z * z).sqrt();
    let period = std::f64::consts::TAU / wd;
    let delta = z * wn * period;
    let r = app
        .post(
            "/v1/identify/free-decay",
            &json!({"period_s": period, "log_decrement": delta}),
        )
        .await
        .expect(200);
    close("ζ", f(&r["damping_ratio"]), z, 1e-14);
    close("ωn", f(&r["natural_frequency"]["rad_s"]), wn, 1e-13);
    let peaks: Vec<Value> = (0..6)
        .map(|k| {
            let t = 0.2 + k as f64 * period;
            json!({"time_s": t, "displacement": 0.7 * (-z * wn * t).exp()})
        })
        .collect();
    let r = app
        .post("/v1/identify/free-decay", &json!({"peaks": peaks}))
        .await
        .expect(200);
    close("ζ", f(&r["damping_ratio"]), z, 1e-12);
    assert_eq!(r["peaks_used"], 6);
}

#[tokio::test]
async fn free_decay_422s() {
    let app = spawn_app().await;
    let post = |body: Value| {
        let app = &app;
        async move { app.post("/v1/identify/free-decay", &body).await }
    };
    // mismatched lengths
    let t: Vec<f64> = (0..20).map(|i| i as f64 * 0.1).collect();
    post(json!({"signal": {"time_s": t, "displacement": vec![0.0; 19]}}))
        .await
        .expect_problem(422, Some("/signal/time_s"));
    // non-increasing time
    let mut t2 = t.clone();
    t2[5] = t2[4];
    post(json!({"signal": {"time_s": t2, "displacement": vec![1.0; 20]}}))
        .await
        .expect_problem(422, Some("/signal/time_s"));
    // a signal that does not oscillate
    let ramp: Vec<f64> = (0..400).map(|i| i as f64 * 0.01).collect();
    post(json!({"signal": {"sample_rate_hz": 100, "displacement": ramp}}))
        .await
        .expect_problem(422, Some("/signal/displacement"));
    // too few peaks: one period of a heavily damped record
    let short: Vec<f64> = (0..120)
        .map(|i| {
            let t = i as f64 * 0.01;
            (-3.0 * t).exp() * (10.0 * t).cos()
        })
        .collect();
    post(json!({"signal": {"sample_rate_hz": 100, "displacement": short}}))
        .await
        .expect_problem(422, Some("/signal/displacement"));
    // peaks not measured from the equilibrium; two forms at once
    post(json!({"peaks": [{"time_s": 0, "displacement": 1}, {"time_s": 1, "displacement": -0.5}]}))
        .await
        .expect_problem(422, Some("/peaks"));
    post(json!({"period_s": 1, "log_decrement": 0.1, "peaks": []}))
        .await
        .expect_problem(422, Some("/peaks"));
}

#[tokio::test]
async fn half_power_rule_exact_inversion_and_fit() {
    let app = spawn_app().await;
    let wn = 20.0;
    let w: Vec<f64> = (1..=600).map(|i| i as f64 * 0.06).collect();
    for (zeta, rule_tol) in [(0.05, 0.05), (0.3, 0.3)] {
        for noise in [0.0, 0.01] {
            let x = synthetic::amplitude_curve(wn, zeta, 0.01, &w, noise, 3);
            let r = app
                .post(
                    "/v1/identify/half-power",
                    &json!({"response": {"unit": "rad_s", "frequency": w, "amplitude": x},
                        "static_test": {"force": 10, "deflection": 0.01}}),
                )
                .await
                .expect(200);
            let case = format!("ζ = {zeta}, noise {noise}");
            // the fit is accurate at every ζ
            let fit_tol = if noise == 0.0 { 1e-8 } else { 0.02 };
            within(
                &format!("fit ζ ({case})"),
                f(&r["fit"]["damping_ratio"]),
                zeta,
                fit_tol,
            );
            within(
                &format!("fit ωn ({case})"),
                f(&r["fit"]["natural_frequency"]["rad_s"]),
                wn,
                fit_tol / 5.0,
            );
            within(
                &format!("X_s ({case})"),
                f(&r["fit"]["static_amplitude"]),
                0.01,
                fit_tol,
            );
            // the rule is approximate, worse at large ζ (5.4.6)
            within(
                &format!("rule ζ ({case})"),
                f(&r["damping_ratio"]),
                zeta,
                rule_tol,
            );
            // the exact inversion beats the rule
            let exact = f(&r["exact"]["damping_ratio"]);
            if noise == 0.0 {
                within(&format!("exact ζ ({case})"), exact, zeta, 0.01);
                assert!(
                    (exact - zeta).abs() <= (f(&r["damping_ratio"]) - zeta).abs(),
                    "{r:#}"
                );
            }
            let lower = f(&r["lower"]["rad_s"]);
            let upper = f(&r["upper"]["rad_s"]);
            close("Δω", f(&r["bandwidth"]["rad_s"]), upper - lower, 1e-12);
            within("m", f(&r["mass"]), 1000.0 / (wn * wn), 5.0 * fit_tol);
        }
    }
    // the band needs both sides; an end maximum is a 422
    let rising: Vec<f64> = w.iter().map(|w| w * 2.0).collect();
    app.post(
        "/v1/identify/half-power",
        &json!({"response": {"unit": "rad_s", "frequency": w, "amplitude": rising}}),
    )
    .await
    .expect_problem(422, Some("/response/amplitude"));
    app.post(
        "/v1/identify/half-power",
        &json!({"response": {"unit": "hz", "frequency": [1, 2, 3, 4, 5], "amplitude": [1, 2, 3]}}),
    )
    .await
    .expect_problem(422, Some("/response/amplitude"));
}

#[tokio::test]
async fn signal_features_survive_noise_and_offsets() {
    let app = spawn_app().await;
    let fs = 200.0;
    let (f0, amp, offset) = (3.3, 1.5, 0.7);
    let mut noise = synthetic::Noise::new(11, 0.05);
    let values: Vec<f64> = (0..3000)
        .map(|i| {
            let t = i as f64 / fs;
            offset + amp * (std::f64::consts::TAU * f0 * t + 0.3).sin() + noise.sample()
        })
        .collect();
    let r = app
        .post(
            "/v1/signal/features",
            &json!({"signal": {"sample_rate_hz": fs, "values": values}}),
        )
        .await
        .expect(200);
    assert_eq!(r["periodic"], true, "{r:#}");
    within("f", f(&r["frequency"]["hz"]), f0, 1e-3);
    within("dominant", f(&r["dominant_frequency"]["hz"]), f0, 1e-3);
    close(
        "T",
        f(&r["period_s"]),
        1.0 / f(&r["frequency"]["hz"]),
        1e-12,
    );
    close("mean", f(&r["mean"]), offset, 0.01);
    // σ² = C² + A²/2 + noise²
    close(
        "rms",
        f(&r["rms"]),
        (offset * offset + amp * amp / 2.0 + 0.0025f64).sqrt(),
        0.01,
    );
    close(
        "amplitude",
        f(&r["amplitude"]),
        0.5 * f(&r["peak_to_peak"]),
        1e-15,
    );
    // white noise is not periodic
    let mut noise = synthetic::Noise::new(5, 1.0);
    let values: Vec<f64> = (0..2000).map(|_| noise.sample()).collect();
    let r = app
        .post(
            "/v1/signal/features",
            &json!({"signal": {"sample_rate_hz": fs, "values": values}}),
        )
        .await
        .expect(200);
    assert_eq!(r["periodic"], false, "{r:#}");
    assert!(r["frequency"].is_null() && r["period_s"].is_null(), "{r:#}");
    // time_s form with mismatched lengths
    app.post(
        "/v1/signal/features",
        &json!({"signal": {"time_s": [0, 1, 2, 3, 4, 5, 6, 7, 8], "values": [0, 1, 0, -1, 0, 1, 0, -1]}}),
    )
    .await
    .expect_problem(422, Some("/signal/time_s"));
}

fn frf_body(n: usize, noise: f64, seed: u64, quantity: &str) -> (Vec<f64>, Value) {
    let w: Vec<f64> = (1..=1500).map(|i| i as f64 * 0.0016).collect();
    let data = synthetic::chain_frf(n, 0.01, 0.01, &w, noise, seed);
    let p = match quantity {
        "velocity" => 1,
        "acceleration" => 2,
        _ => 0,
    };
    // (iω)ᵖ X/F
    let responses: Vec<Value> = data
        .iter()
        .map(|(re, im)| {
            let (mut r, mut i) = (Vec::new(), Vec::new());
            for k in 0..w.len() {
                let (mut a, mut b) = (re[k], im[k]);
                for _ in 0..p {
                    (a, b) = (-w[k] * b, w[k] * a);
                }
                r.push(a);
                i.push(b);
            }
            json!({"re": r, "im": i})
        })
        .collect();
    let body = json!({"frf": {"unit": "rad_s", "frequency": w, "quantity": quantity, "responses": responses}});
    (w, body)
}

#[tokio::test]
async fn frf_finds_every_mode_of_noisy_chains() {
    let app = spawn_app().await;
    for (n, quantity) in [
        (3, "displacement"),
        (5, "displacement"),
        (5, "acceleration"),
    ] {
        let (_, body) = frf_body(n, 0.02, 17, quantity);
        let r = app.post("/v1/identify/frf", &body).await.expect(200);
        let found = r["modes"].as_array().unwrap();
        let truth = synthetic::chain_modes(n, 0.01, 0.01);
        assert_eq!(
            found.len(),
            n,
            "{n}-DOF {quantity}: {} modes found: {:#}",
            found.len(),
            r["modes"]
        );
        // the model from the service's own modal analysis, as an independent truth
        let masses = vec![1.0; n];
        let mut springs = vec![json!({"dofs": [0], "stiffness": 1.0})];
        for i in 1..n {
            springs.push(json!({"dofs": [i - 1, i], "stiffness": 1.0}));
        }
        let modal = app
            .post(
                "/v1/modal",
                &json!({"model": {"masses": masses, "springs": springs}}),
            )
            .await
            .expect(200);
        for (i, (m, (wn, zeta))) in found.iter().zip(&truth).enumerate() {
            let case = format!("{n}-DOF {quantity}, mode {i}");
            within(
                &format!("ωn ({case})"),
                f(&m["natural_frequency"]["rad_s"]),
                *wn,
                5e-3,
            );
            within(
                &format!("ωn vs /v1/modal ({case})"),
                f(&m["natural_frequency"]["rad_s"]),
                f(&modal["modes"][i]["natural_frequency"]["rad_s"]),
                5e-3,
            );
            within(&format!("ζ ({case})"), f(&m["damping_ratio"]), *zeta, 0.1);
            // residues of a proportionally damped mode ∝ φₒφ₀: the shape is
            // the mode shape scaled to its largest entry
            let phi = crate::helpers::floats(&modal["modes"][i]["shape"]);
            let big = phi
                .iter()
                .copied()
                .fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a });
            let re = crate::helpers::floats(&m["shape"]["re"]);
            let im = crate::helpers::floats(&m["shape"]["im"]);
            for o in 0..n {
                close(
                    &format!("shape re ({case}, dof {o})"),
                    re[o],
                    phi[o] / big,
                    0.05,
                );
                close(&format!("shape im ({case}, dof {o})"), im[o], 0.0, 0.05);
            }
        }
        assert!(f(&r["fit"]["relative_residual"]) < 0.05, "{:#}", r["fit"]);
    }
}

#[tokio::test]
async fn frf_options_and_422s() {
    let app = spawn_app().await;
    let (w, body) = frf_body(3, 0.0, 1, "velocity");
    // `modes`, `range` and `reconstruct`
    let mut b = body.clone();
    b["modes"] = json!(2);
    b["range"] = json!([0.2, 1.5]);
    b["reconstruct"] = json!(true);
    let r = app.post("/v1/identify/frf", &b).await.expect(200);
    assert_eq!(r["modes"].as_array().unwrap().len(), 2, "{:#}", r["modes"]);
    let kept = r["fit"]["frequency"].as_array().unwrap().len();
    assert_eq!(
        kept,
        w.iter().filter(|&&x| (0.2..=1.5).contains(&x)).count()
    );
    // refined, the modal model stands for the mode above the range by
    // LSCF's poles out there and the residual terms, which is close but
    // not exact on noise-free data; the diagram's own pole is exact
    within(
        "ωn in range, refined",
        f(&r["modes"][1]["natural_frequency"]["rad_s"]),
        synthetic::chain_modes(3, 0.01, 0.01)[1].0,
        1e-5,
    );
    b["refine"] = json!(false);
    let unrefined = app.post("/v1/identify/frf", &b).await.expect(200);
    within(
        "ωn in range, not refined",
        f(&unrefined["modes"][1]["natural_frequency"]["rad_s"]),
        synthetic::chain_modes(3, 0.01, 0.01)[1].0,
        1e-6,
    );
    assert!(
        unrefined["modes"][1]["damping_ratio_sd"].is_null(),
        "{:#}",
        unrefined["modes"][1]
    );
    assert!(
        f(&r["modes"][1]["damping_ratio_sd"]) > 0.0,
        "{:#}",
        r["modes"][1]
    );
    // the reconstruction of noise-free data matches it
    let mut b = body.clone();
    b["reconstruct"] = json!(true);
    let r = app.post("/v1/identify/frf", &b).await.expect(200);
    assert_eq!(r["modes"].as_array().unwrap().len(), 3, "{:#}", r["modes"]);
    for o in 0..3 {
        for key in ["re", "im"] {
            let fitted = crate::helpers::floats(&r["fit"]["responses"][o][key]);
            let measured = crate::helpers::floats(&body["frf"]["responses"][o][key]);
            let scale = measured.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for (k, v) in fitted.iter().enumerate() {
                close(
                    &format!("Ĥ {o} {key} {k}"),
                    *v / scale,
                    measured[k] / scale,
                    1e-6,
                );
            }
        }
    }
    // fewer points than the model order needs
    let mut b = body.clone();
    b["range"] = json!([1.0, 1.005]);
    app.post("/v1/identify/frf", &b)
        .await
        .expect_problem(422, Some("/frf/frequency"));
    let mut b = body.clone();
    b["max_order"] = json!(200);
    b["range"] = json!([0.5, 0.9]);
    app.post("/v1/identify/frf", &b)
        .await
        .expect_problem(422, Some("/frf/frequency"));
    // mismatched lengths
    let mut b = body.clone();
    b["frf"]["responses"][1]["im"] = json!([1, 2, 3]);
    app.post("/v1/identify/frf", &b)
        .await
        .expect_problem(422, Some("/frf/responses/1/im"));
}

/// The refinement's design matrix is bounded before the work: over 16 ×
/// --max-samples numbers it is a 422 `cost` at /refine, which a `range`
/// or `"refine": false` avoids.
#[tokio::test]
async fn a_refinement_over_its_budget_is_refused_before_it_starts() {
    let app = spawn_with(|c| c.max_samples = 5_000).await;
    let (_, body) = frf_body(3, 0.0, 1, "displacement");
    // 1500 frequencies × 2 × (2 × 40 + 2) = 246 000 > 16 × 5 000
    let r = app.post("/v1/identify/frf", &body).await;
    let problem = r.expect_problem(422, Some("/refine"));
    assert!(problem["type"].as_str().unwrap().ends_with("cost"), "{r}");
    let mut b = body.clone();
    b["refine"] = json!(false);
    let plain = app.post("/v1/identify/frf", &b).await.expect(200);
    assert!(plain["modes"][0]["damping_ratio_sd"].is_null(), "{plain:#}");
    // 400 frequencies in range: 400 × 2 × 82 = 65 600 ≤ 80 000
    let mut b = body.clone();
    b["range"] = json!([0.0016, 0.64]);
    let ranged = app.post("/v1/identify/frf", &b).await.expect(200);
    assert!(
        ranged["modes"][0]["damping_ratio_sd"].as_f64().unwrap() > 0.0,
        "{ranged:#}"
    );
}
