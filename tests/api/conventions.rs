//! One convention per quantity across endpoints: grids run forward (rule
//! `order`), and a steady-state phase lags, continuous as ζ → 0, in the
//! SDOF and MDOF answers alike.

use serde_json::{Value, json};

use crate::helpers::{close, spawn_app};

const ORDER: &str = "urn:vibration-service:problem:order";

#[tokio::test]
async fn grids_run_forward_and_a_one_point_range_is_its_point() {
    let app = spawn_app().await;
    let free = |time: Value| json!({"system": {"mass": 1, "stiffness": 4}, "initial": {"displacement": 1}, "time": time});
    let sweep = |frequencies: Value| {
        json!({"system": {"mass": 1, "stiffness": 4}, "excitation": {"kind": "force", "amplitude": 1},
               "frequencies": frequencies})
    };
    let refused = [
        (
            "/v1/sdof/free-response",
            free(json!({"start": 2, "end": 1, "samples": 11})),
            "/time/end",
        ),
        (
            "/v1/sdof/free-response",
            free(json!({"start": 0, "end": 1, "samples": 1})),
            "/time/end",
        ),
        (
            "/v1/sdof/free-response",
            free(json!({"start": 1, "end": 1, "samples": 5})),
            "/time/end",
        ),
        (
            "/v1/sdof/free-response",
            free(json!({"values": [0, 2, 1]})),
            "/time/values/2",
        ),
        (
            "/v1/sdof/sweep",
            sweep(json!({"unit": "hz", "start": 2, "end": 1, "points": 5})),
            "/frequencies/end",
        ),
        (
            "/v1/sdof/sweep",
            sweep(json!({"unit": "hz", "start": 2, "end": 1, "points": 5, "spacing": "log"})),
            "/frequencies/end",
        ),
        (
            "/v1/sdof/sweep",
            sweep(json!({"unit": "hz", "start": 0, "end": 1, "points": 1})),
            "/frequencies/end",
        ),
        (
            "/v1/sdof/sweep",
            sweep(json!({"unit": "hz", "values": [1, 1]})),
            "/frequencies/values/1",
        ),
    ];
    for (path, body, pointer) in refused {
        let p = app
            .post(path, &body)
            .await
            .expect_problem(422, Some(pointer));
        assert_eq!(p["type"], ORDER, "{body}: {p:#}");
    }
    // a one-point range at its point is one instant, one frequency
    let r = app
        .post(
            "/v1/sdof/free-response",
            &free(json!({"start": 0.5, "end": 0.5, "samples": 1})),
        )
        .await
        .expect(200);
    assert_eq!(r["time_s"], json!([0.5]), "{r}");
    let r = app
        .post(
            "/v1/sdof/sweep",
            &sweep(json!({"unit": "rad_s", "start": 1, "end": 1, "points": 1})),
        )
        .await
        .expect(200);
    assert_eq!(r["frequency_ratio"], json!([0.5]), "{r}");
}

/// The displacement phase above resonance, from forced-response and from
/// the sweep, undamped and at ζ = 1e-6: −π and just above it, never +π.
#[tokio::test]
async fn the_sdof_phase_lags_continuously_as_damping_vanishes() {
    let app = spawn_app().await;
    // ωn = 2 rad/s, driven at 4 rad/s (r = 2)
    for zeta in [0.0, 1e-6] {
        let system =
            json!({"natural_frequency": {"rad_s": 2}, "damping_ratio": zeta, "stiffness": 4});
        // tan φ = −2ζr/(1 − r²): φ = −π + atan(2ζr/(r² − 1))
        let expected = -std::f64::consts::PI + (2.0 * zeta * 2.0 / 3.0_f64).atan();
        let forced = app
            .post(
                "/v1/sdof/forced-response",
                &json!({"system": system, "excitation": {"kind": "force", "amplitude": 1, "frequency": {"rad_s": 4}}}),
            )
            .await
            .expect(200);
        close(
            "forced φ",
            forced["steady_state"]["phase_rad"].as_f64().unwrap(),
            expected,
            1e-12,
        );
        let sweep = app
            .post(
                "/v1/sdof/sweep",
                &json!({"system": system, "excitation": {"kind": "force", "amplitude": 1},
                        "frequencies": {"unit": "rad_s", "values": [1, 4]}}),
            )
            .await
            .expect(200);
        let phase = &sweep["phase_rad"];
        close(
            "sweep φ below",
            phase[0].as_f64().unwrap(),
            -(2.0 * zeta * 0.5 / 0.75_f64).atan(),
            1e-12,
        );
        close("sweep φ above", phase[1].as_f64().unwrap(), expected, 1e-12);
        // velocity and acceleration lead the displacement by π/2 and π
        for (quantity, shift) in [("velocity", 0.5), ("acceleration", 1.0)] {
            let s = app
                .post(
                    "/v1/sdof/sweep",
                    &json!({"system": system, "excitation": {"kind": "force", "amplitude": 1},
                            "frequencies": {"unit": "rad_s", "values": [1, 4]}, "quantity": quantity}),
                )
                .await
                .expect(200);
            let pi = std::f64::consts::PI;
            close(
                quantity,
                s["phase_rad"][1].as_f64().unwrap(),
                expected + shift * pi,
                1e-12,
            );
        }
    }
}

/// A one-DOF model in the MDOF endpoints gives the SDOF phase: −π above
/// resonance when undamped, the limit of light damping.
#[tokio::test]
async fn the_mdof_phase_follows_the_same_convention() {
    let app = spawn_app().await;
    for c in [0.0, 4e-6] {
        // m = 1, k = 4: ωn = 2; c = 2ζ√(km) = 4ζ
        let zeta: f64 = c / 4.0;
        let expected = -std::f64::consts::PI + (2.0 * zeta * 2.0 / 3.0).atan();
        let model =
            json!({"masses": [1], "springs": [{"dofs": [0], "stiffness": 4, "damping": c}]});
        let forced = app
            .post(
                "/v1/mdof/forced-response",
                &json!({"model": model, "force": {"amplitude": [1]}, "frequency": {"rad_s": 4}}),
            )
            .await
            .expect(200);
        close(
            "mdof forced φ",
            forced["dofs"][0]["phase_rad"].as_f64().unwrap(),
            expected,
            1e-9,
        );
        let sweep = app
            .post(
                "/v1/mdof/sweep",
                &json!({"model": model, "force": {"amplitude": [1]},
                        "frequencies": {"unit": "rad_s", "values": [1, 4]}}),
            )
            .await
            .expect(200);
        let phase = sweep["responses"][0]["phase_rad"][1].as_f64().unwrap();
        close("mdof sweep φ", phase, expected, 1e-9);
    }
}
