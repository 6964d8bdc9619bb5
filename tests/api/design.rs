//! `/v1/design/absorber` against the assembled 2-DOF model.

use serde_json::json;

use crate::helpers::{close, spawn_app};

#[tokio::test]
async fn absorber_results_match_the_assembled_model() {
    let app = spawn_app().await;
    let (m1, k1, c1, w) = (20.0, 8000.0, 4.0, 18.0);
    for tuning in ["antiresonance", "den_hartog"] {
        let r = app
            .post(
                "/v1/design/absorber",
                &json!({"primary": {"mass": m1, "stiffness": k1, "damping": c1},
                "target_frequency": {"rad_s": w}, "mass_ratio": 0.1, "tuning": tuning}),
            )
            .await
            .expect(200);
        let ab = &r["absorber"];
        let (m2, k2, c2) = (
            ab["mass"].as_f64().unwrap(),
            ab["stiffness"].as_f64().unwrap(),
            ab["damping"].as_f64().unwrap(),
        );
        close("m2", m2, 2.0, 1e-15);
        let model = json!({"masses": [m1, m2], "springs": [
            {"dofs": [0], "stiffness": k1, "damping": c1}, {"dofs": [0, 1], "stiffness": k2, "damping": c2}]});
        // amplitude after: |X1| k1 / F from the service's own MDOF solver
        let f = app
            .post(
                "/v1/mdof/forced-response",
                &json!({"model": model, "force": {"amplitude": [1, 0]}, "frequency": {"rad_s": w}}),
            )
            .await
            .expect(200);
        close(
            "after",
            r["amplitude_ratio_after"].as_f64().unwrap(),
            f["dofs"][0]["amplitude"].as_f64().unwrap() * k1,
            1e-10,
        );
        // before: the SDOF magnification of 5.4.3
        let rr: f64 = w / (k1 / m1).sqrt();
        let z = c1 / (2.0 * (k1 * m1).sqrt());
        close(
            "before",
            r["amplitude_ratio_before"].as_f64().unwrap(),
            1.0 / ((1.0 - rr * rr).powi(2) + (2.0 * z * rr).powi(2)).sqrt(),
            1e-12,
        );
        // natural frequencies of the combined system
        let modal = app
            .post("/v1/modal", &json!({"model": model}))
            .await
            .expect(200);
        for i in 0..2 {
            close(
                "ω",
                r["natural_frequencies"][i]["rad_s"].as_f64().unwrap(),
                modal["modes"][i]["natural_frequency"]["rad_s"]
                    .as_f64()
                    .unwrap(),
                1e-12,
            );
        }
        if tuning == "antiresonance" {
            close("k2/m2 = ω²", k2 / m2, w * w, 1e-14);
            assert!(r["amplitude_ratio_after"].as_f64().unwrap() < 1e-9, "{r}");
        } else {
            let mu: f64 = 0.1;
            let wp = (k1 / m1).sqrt();
            close("tuning", (k2 / m2).sqrt(), wp / (1.0 + mu), 1e-14);
            close(
                "ζ",
                c2 / (2.0 * m2 * (k2 / m2).sqrt()),
                (3.0 * mu / (8.0 * (1.0 + mu).powi(3))).sqrt(),
                1e-14,
            );
        }
    }
    app.post(
        "/v1/design/absorber",
        &json!({"primary": {"mass": 1, "stiffness": 1}, "target_frequency": {"hz": 1},
        "mass_ratio": 0.1, "absorber_mass": 1}),
    )
    .await
    .expect_problem(422, Some("/mass_ratio"));
}

/// The textbook case (notes 5.6.4): an absorber for an undamped primary
/// at its own resonance. The primary alone has no steady state there, so
/// its ratio before is null and flagged; the design is the closed form.
#[tokio::test]
async fn an_absorber_at_the_undamped_primary_resonance_is_designed() {
    let app = spawn_app().await;
    // m₁ = 100, k₁ = 40 000: ωp = 20 rad/s exactly, so k₁ − ω²m₁ = 0
    let (m1, k1, w): (f64, f64, f64) = (100.0, 40_000.0, 20.0);
    for tuning in ["antiresonance", "den_hartog"] {
        let r = app
            .post(
                "/v1/design/absorber",
                &json!({"primary": {"mass": m1, "stiffness": k1},
                "target_frequency": {"rad_s": w}, "mass_ratio": 0.05, "tuning": tuning}),
            )
            .await
            .expect(200);
        assert!(r["amplitude_ratio_before"].is_null(), "{r}");
        assert_eq!(r["before_unbounded"], true, "{r}");
        let after = r["amplitude_ratio_after"].as_f64().unwrap();
        let (m2, k2) = (
            r["absorber"]["mass"].as_f64().unwrap(),
            r["absorber"]["stiffness"].as_f64().unwrap(),
        );
        close("m2 = μ m1", m2, 5.0, 1e-15);
        if tuning == "antiresonance" {
            // k₂/m₂ = ω² and the combined ω² are the roots of
            // ω⁴ − ωp²(2 + μ)ω² + ωp⁴ = 0
            close("k2", k2, m2 * w * w, 1e-15);
            assert!(after < 1e-12, "{r}");
            let (mu, wp2) = (0.05_f64, w * w);
            let b = wp2 * (2.0 + mu);
            let disc = (b * b - 4.0 * wp2 * wp2).sqrt();
            for (i, w2) in [(b - disc) / 2.0, (b + disc) / 2.0].into_iter().enumerate() {
                close(
                    "ω",
                    r["natural_frequencies"][i]["rad_s"].as_f64().unwrap(),
                    w2.sqrt(),
                    1e-12,
                );
            }
        } else {
            assert!(after.is_finite() && after > 0.0, "{r}");
        }
    }
    // a damped primary at the same frequency has a finite ratio before:
    // 1/(2ζ) at r = 1
    let c1 = 40.0;
    let r = app
        .post(
            "/v1/design/absorber",
            &json!({"primary": {"mass": m1, "stiffness": k1, "damping": c1},
            "target_frequency": {"rad_s": w}}),
        )
        .await
        .expect(200);
    assert_eq!(r["before_unbounded"], false, "{r}");
    let z = c1 / (2.0 * (k1 * m1).sqrt());
    close(
        "before = 1/(2ζ)",
        r["amplitude_ratio_before"].as_f64().unwrap(),
        1.0 / (2.0 * z),
        1e-12,
    );
}

#[tokio::test]
async fn suspension_meets_both_conditions_exactly() {
    // 5.4.7 Example 3: 35 cm over 20 cm roughness everywhere, 10 cm at 55 mph
    let app = spawn_app().await;
    let w1 = 2.0 * std::f64::consts::PI * 0.447 * 55.0 / 10.0;
    let m = 0.44 * 3000.0;
    let r = app
        .post(
            "/v1/design/suspension",
            &json!({"mass": m, "max_magnification": 1.75,
                "limit": {"frequency": {"rad_s": w1}, "max_magnification": 0.5}}),
        )
        .await
        .expect(200);
    let z = r["damping_ratio"].as_f64().unwrap();
    let wn = r["natural_frequency"]["rad_s"].as_f64().unwrap();
    // the graph readings of the notes, approximately (ERRATA 10)
    assert!((z - 0.4).abs() < 0.05 && (wn - 7.7).abs() < 0.4, "{r:#}");
    // exactly: the base-excitation sweep of the design peaks at 1.75 and is 0.5 at ω₁
    let sweep = app
        .post(
            "/v1/sdof/sweep",
            &json!({"system": {"natural_frequency": {"rad_s": wn}, "damping_ratio": z},
                "excitation": {"kind": "base", "amplitude": 1},
                "frequencies": {"unit": "rad_s", "values": [w1]}}),
        )
        .await
        .expect(200);
    close(
        "M_peak",
        sweep["peak"]["magnification"].as_f64().unwrap(),
        1.75,
        1e-9,
    );
    close(
        "M(ω₁)",
        sweep["magnification"][0].as_f64().unwrap(),
        0.5,
        1e-12,
    );
    close("k", r["stiffness"].as_f64().unwrap(), m * wn * wn, 1e-14);
    close("c", r["damping"].as_f64().unwrap(), 2.0 * z * m * wn, 1e-14);
    // a limit the peak condition already implies has no largest ωn
    app.post(
        "/v1/design/suspension",
        &json!({"mass": m, "max_magnification": 1.75,
            "limit": {"frequency": {"rad_s": w1}, "max_magnification": 2.0}}),
    )
    .await
    .expect_problem(422, Some("/limit/max_magnification"));
}
