//! `/v1/sdof/free-response` and `/v1/sdof/properties` against independent truths.

use serde_json::json;

use crate::helpers::{close, floats, rk4, spawn_app};

#[tokio::test]
async fn every_regime_matches_rk4_and_the_equation_of_motion() {
    let app = spawn_app().await;
    let (m, k, c_eq, x0, v0): (f64, f64, f64, f64, f64) = (2.0, 50.0, 0.05, 0.3, -1.0);
    let cc = 2.0 * (k * m).sqrt();
    for (regime, c) in [
        ("undamped", 0.0),
        ("underdamped", 0.1 * cc),
        ("critically_damped", cc),
        ("overdamped", 3.0 * cc),
    ] {
        let body = json!({"system": {"mass": m, "stiffness": k, "damping": c},
            "initial": {"displacement": x0, "velocity": v0}, "equilibrium": c_eq,
            "time": {"start": 0, "end": 2, "samples": 21}});
        let r = app.post("/v1/sdof/free-response", &body).await.expect(200);
        assert_eq!(r["regime"], regime, "{r}");
        let (t, x, v, a) = (
            floats(&r["time_s"]),
            floats(&r["displacement"]),
            floats(&r["velocity"]),
            floats(&r["acceleration"]),
        );
        assert_eq!(t.len(), 21);
        let f = |_t: f64, x: f64, v: f64| (-c * v - k * (x - c_eq)) / m;
        for i in [0, 5, 13, 20] {
            let (xr, vr) = rk4(f, x0, v0, t[i], 40_000);
            close(&format!("{regime} x({})", t[i]), x[i], xr, 1e-9);
            close(&format!("{regime} v({})", t[i]), v[i], vr, 1e-8);
        }
        for i in 0..t.len() {
            // residual of m ẍ + c ẋ + k (x − C) = 0
            let res = m * a[i] + c * v[i] + k * (x[i] - c_eq);
            assert!(
                res.abs() < 1e-9 * k,
                "{regime}: residual {res} at t = {}",
                t[i]
            );
        }
    }
}

#[tokio::test]
async fn undamped_amplitude_and_phase_in_all_four_quadrants() {
    let app = spawn_app().await;
    let (wn, c) = (3.0, 0.5);
    for (dx, v0) in [(0.2f64, 0.4f64), (0.2, -0.4), (-0.2, -0.4), (-0.2, 0.4)] {
        let body = json!({"system": {"natural_frequency": {"rad_s": wn}},
            "initial": {"displacement": c + dx, "velocity": v0}, "equilibrium": c,
            "time": {"values": [0.0, 0.37, 1.9]}});
        let r = app.post("/v1/sdof/free-response", &body).await.expect(200);
        let (amp, phi) = (
            r["amplitude"].as_f64().unwrap(),
            r["phase_rad"].as_f64().unwrap(),
        );
        close("X0", amp, (dx * dx + (v0 / wn) * (v0 / wn)).sqrt(), 1e-14);
        // the phase must reproduce both initial conditions (quadrant included)
        close("x0 − C", amp * phi.sin(), dx, 1e-14);
        close("v0", amp * wn * phi.cos(), v0, 1e-14);
        for (t, x) in floats(&r["time_s"]).iter().zip(floats(&r["displacement"])) {
            close("x(t)", x, c + amp * (wn * t + phi).sin(), 1e-13);
        }
    }
}

#[tokio::test]
async fn continuous_across_critical_damping() {
    let app = spawn_app().await;
    let run = |zeta: f64| {
        json!({"system": {"natural_frequency": {"rad_s": 4.0}, "damping_ratio": zeta},
            "initial": {"displacement": 1.0, "velocity": 2.0}, "time": {"start": 0, "end": 5, "samples": 51}})
    };
    let crit = app
        .post("/v1/sdof/free-response", &run(1.0))
        .await
        .expect(200);
    // closed form of 5.3.1 for ζ = 1: x = {x0 + (v0 + ωn x0) t} e^{−ωn t}
    for (t, x) in floats(&crit["time_s"])
        .iter()
        .zip(floats(&crit["displacement"]))
    {
        close(
            "critical x(t)",
            x,
            (1.0 + (2.0 + 4.0) * t) * (-4.0 * t).exp(),
            1e-14,
        );
    }
    for zeta in [1.0 - 1e-12, 1.0 + 1e-12] {
        let near = app
            .post("/v1/sdof/free-response", &run(zeta))
            .await
            .expect(200);
        assert_eq!(near["regime"], "critically_damped");
        for (a, b) in floats(&near["displacement"])
            .iter()
            .zip(floats(&crit["displacement"]))
        {
            assert!((a - b).abs() < 1e-9, "ζ = {zeta}: {a} vs {b}");
        }
    }
}

#[tokio::test]
async fn properties_follow_the_notes() {
    let app = spawn_app().await;
    let r = app
        .post(
            "/v1/sdof/properties",
            &json!({"system": {"mass": 2000, "stiffness": 10000, "damping": 2000}}),
        )
        .await
        .expect(200);
    // 5.4.7 Example 1: ωn = 2.236 rad/s, ζ = 0.224
    close(
        "ωn",
        r["natural_frequency"]["rad_s"].as_f64().unwrap(),
        5f64.sqrt(),
        1e-14,
    );
    close(
        "ζ",
        r["damping_ratio"].as_f64().unwrap(),
        2000.0 / (2.0 * (2e7f64).sqrt()),
        1e-14,
    );
    close(
        "c_c",
        r["critical_damping"].as_f64().unwrap(),
        2.0 * (2e7f64).sqrt(),
        1e-14,
    );
    let z = r["damping_ratio"].as_f64().unwrap();
    let delta = r["log_decrement"].as_f64().unwrap();
    // 5.3.2: ζ = δ/√(4π² + δ²)
    let tau = std::f64::consts::TAU;
    close(
        "ζ from δ",
        delta / (tau * tau + delta * delta).sqrt(),
        z,
        1e-14,
    );
    close(
        "Q",
        r["quality_factor"].as_f64().unwrap(),
        1.0 / (2.0 * z),
        1e-14,
    );
    close(
        "Mmax",
        r["peak"]["magnification"].as_f64().unwrap(),
        1.0 / (2.0 * z * (1.0 - z * z).sqrt()),
        1e-14,
    );
    close(
        "hz",
        r["natural_frequency"]["hz"].as_f64().unwrap(),
        5f64.sqrt() / tau,
        1e-14,
    );

    let over = app
        .post(
            "/v1/sdof/properties",
            &json!({"system": {"natural_frequency": {"hz": 2}, "damping_ratio": 1.5}}),
        )
        .await
        .expect(200);
    assert_eq!(over["regime"], "overdamped");
    for key in [
        "damped_natural_frequency",
        "log_decrement",
        "peak",
        "critical_damping",
        "mass",
    ] {
        assert!(over[key].is_null(), "{key} should be null: {over}");
    }
    let undamped = app
        .post(
            "/v1/sdof/properties",
            &json!({"system": {"mass": 1, "stiffness": 4}}),
        )
        .await
        .expect(200);
    assert_eq!(undamped["regime"], "undamped");
    assert!(
        undamped["quality_factor"].is_null() && undamped["peak"].is_null(),
        "{undamped}"
    );
    close(
        "ωd = ωn",
        undamped["damped_natural_frequency"]["rad_s"]
            .as_f64()
            .unwrap(),
        2.0,
        1e-15,
    );
    // δ = 2πζ/√(1 − ζ²) is 0 at ζ = 0, and tends to it as ζ → 0
    assert_eq!(undamped["log_decrement"], 0.0, "{undamped}");
    let light = app
        .post(
            "/v1/sdof/properties",
            &json!({"system": {"natural_frequency": {"rad_s": 2}, "damping_ratio": 1e-9}}),
        )
        .await
        .expect(200);
    close(
        "δ(ζ = 1e-9)",
        light["log_decrement"].as_f64().unwrap(),
        std::f64::consts::TAU * 1e-9,
        1e-12,
    );
}
