//! `/v1/harmonic` (5.1.4).

use serde_json::json;

use crate::helpers::{close, spawn_app};

#[tokio::test]
async fn amplitudes_follow_from_any_one() {
    let app = spawn_app().await;
    let w = std::f64::consts::TAU * 5.0;
    let from_x = app
        .post(
            "/v1/harmonic",
            &json!({"displacement_amplitude": 0.002, "frequency": {"hz": 5}}),
        )
        .await
        .expect(200);
    close(
        "ΔV",
        from_x["velocity_amplitude"].as_f64().unwrap(),
        0.002 * w,
        1e-14,
    );
    close(
        "ΔA",
        from_x["acceleration_amplitude"].as_f64().unwrap(),
        0.002 * w * w,
        1e-14,
    );
    close("T", from_x["period_s"].as_f64().unwrap(), 0.2, 1e-14);
    close(
        "ω",
        from_x["frequency"]["rad_s"].as_f64().unwrap(),
        w,
        1e-14,
    );
    let from_a = app
        .post(
            "/v1/harmonic",
            &json!({"acceleration_amplitude": 0.002 * w * w, "frequency": {"rad_s": w}}),
        )
        .await
        .expect(200);
    close(
        "ΔX",
        from_a["displacement_amplitude"].as_f64().unwrap(),
        0.002,
        1e-14,
    );
    app.post("/v1/harmonic", &json!({"frequency": {"hz": 5}}))
        .await
        .expect_problem(422, Some(""));
    app.post(
        "/v1/harmonic",
        &json!({"velocity_amplitude": 1, "frequency": {"hz": 0}}),
    )
    .await
    .expect_problem(422, Some("/frequency/hz"));
}

#[tokio::test]
async fn a_frequency_may_be_given_in_rpm() {
    // 3000 rpm = 50 Hz = 100π rad/s, wherever a frequency is asked
    let app = spawn_app().await;
    let ask = |f: serde_json::Value| json!({"acceleration_amplitude": 9.81, "frequency": f});
    let rpm = app
        .post("/v1/harmonic", &ask(json!({"rpm": 3000})))
        .await
        .expect(200);
    let hz = app
        .post("/v1/harmonic", &ask(json!({"hz": 50})))
        .await
        .expect(200);
    close(
        "ω",
        rpm["frequency"]["rad_s"].as_f64().unwrap(),
        100.0 * std::f64::consts::PI,
        1e-15,
    );
    close(
        "X",
        rpm["displacement_amplitude"].as_f64().unwrap(),
        hz["displacement_amplitude"].as_f64().unwrap(),
        1e-15,
    );
    app.post("/v1/harmonic", &ask(json!({"rpm": 3000, "hz": 50})))
        .await
        .expect_problem(422, Some("/frequency/rpm"));
}
