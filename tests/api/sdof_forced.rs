//! `/v1/sdof/forced-response` against the notes and numerical integration.

use serde_json::{Value, json};

use crate::helpers::{close, floats, rk4, spawn_app};

#[tokio::test]
async fn example_1_of_5_4_7() {
    let app = spawn_app().await;
    let body = json!({"system": {"mass": 2000, "stiffness": 10000, "damping": 2000},
        "excitation": {"kind": "force", "amplitude": 500, "frequency": {"hz": 0.5}}});
    let r = app
        .post("/v1/sdof/forced-response", &body)
        .await
        .expect(200);
    let ss = &r["steady_state"];
    // X0 = 43.1 mm, phase about −147°
    close("X0", ss["amplitude"].as_f64().unwrap(), 0.0431, 2e-3);
    let deg = ss["phase_rad"].as_f64().unwrap().to_degrees();
    assert!((deg + 147.0).abs() < 0.5, "phase {deg}°");
    close(
        "ωn",
        r["natural_frequency"]["rad_s"].as_f64().unwrap(),
        2.236,
        1e-3,
    );
    close("ζ", r["damping_ratio"].as_f64().unwrap(), 0.224, 2e-3);
    assert!(r.get("time_s").is_none(), "no time grid, no series: {r}");
}

/// ẍ of m ẍ + c ẋ + k(x − C) = forcing, with each kind's forcing of 5.4.1.
fn reference(
    kind: &str,
    (m, k, c, c_eq): (f64, f64, f64, f64),
    a: f64,
    w: f64,
    m0: f64,
) -> impl Fn(f64, f64, f64) -> f64 {
    let kind = kind.to_owned();
    move |t, x, v| match kind.as_str() {
        "force" => (a * (w * t).sin() - c * v - k * (x - c_eq)) / m,
        // spring and dashpot act on x − y with y = Y0 sin ωt
        "base" => (-k * (x - c_eq - a * (w * t).sin()) - c * (v - a * w * (w * t).cos())) / m,
        // (m + m0) ẍ + c ẋ + k (x − C) = −m0 ÿ, y = Y0 sin ωt
        _ => (m0 * a * w * w * (w * t).sin() - c * v - k * (x - c_eq)) / (m + m0),
    }
}

fn excitation(kind: &str, a: f64, w: f64, m0: f64) -> Value {
    match kind {
        "rotor" => {
            json!({"kind": "rotor", "rotor_mass": m0, "eccentricity": a, "frequency": {"rad_s": w}})
        }
        _ => json!({"kind": kind, "amplitude": a, "frequency": {"rad_s": w}}),
    }
}

#[tokio::test]
async fn full_solution_matches_rk4_for_every_kind_and_regime() {
    let app = spawn_app().await;
    let (m, k, c_eq, x0, v0, a, w, m0): (f64, f64, f64, f64, f64, f64, f64, f64) =
        (3.0, 120.0, 0.02, 0.1, -0.5, 0.05, 4.5, 0.4);
    for kind in ["force", "base", "rotor"] {
        let total = if kind == "rotor" { m + m0 } else { m };
        for zeta in [0.0, 0.08, 1.0, 2.5] {
            let c = zeta * 2.0 * (k * total).sqrt();
            let body = json!({"system": {"mass": m, "stiffness": k, "damping": c},
                "excitation": excitation(kind, a, w, m0),
                "initial": {"displacement": x0, "velocity": v0}, "equilibrium": c_eq,
                "time": {"start": 0, "end": 3, "samples": 31}});
            let r = app
                .post("/v1/sdof/forced-response", &body)
                .await
                .expect(200);
            let t = floats(&r["time_s"]);
            let (x, xs, xt) = (
                floats(&r["displacement"]),
                floats(&r["steady_displacement"]),
                floats(&r["transient_displacement"]),
            );
            let f = reference(kind, (m, k, c, c_eq), a, w, m0);
            for i in [0, 7, 19, 30] {
                let (xr, _) = rk4(&f, x0, v0, t[i], 30_000);
                close(&format!("{kind} ζ={zeta} x({})", t[i]), x[i], xr, 1e-9);
            }
            let ss = &r["steady_state"];
            let (amp, phi) = (
                ss["amplitude"].as_f64().unwrap(),
                ss["phase_rad"].as_f64().unwrap(),
            );
            for i in 0..t.len() {
                close("steady + transient = total", xs[i] + xt[i], x[i], 1e-14);
                close(
                    "steady = C + X0 sin(ωt + φ)",
                    xs[i],
                    c_eq + amp * (w * t[i] + phi).sin(),
                    1e-14,
                );
            }
            assert!(
                (-std::f64::consts::PI..=0.0).contains(&phi),
                "{kind}: φ = {phi}"
            );
        }
    }
}

#[tokio::test]
async fn defaults_to_rest_at_the_equilibrium_and_modal_rotor() {
    let app = spawn_app().await;
    // modal form: ωn, ζ of the whole machine; K = m0 ωn²/k
    let (wn, k, m0, y0, w) = (5.0, 250.0, 0.5, 0.01, 7.0);
    let body = json!({"system": {"natural_frequency": {"rad_s": wn}, "damping_ratio": 0.1, "stiffness": k},
        "excitation": {"kind": "rotor", "rotor_mass": m0, "eccentricity": y0, "frequency": {"rad_s": w}},
        "equilibrium": 0.3, "time": {"values": [0.0]}});
    let r = app
        .post("/v1/sdof/forced-response", &body)
        .await
        .expect(200);
    close("x(0) = C", floats(&r["displacement"])[0], 0.3, 1e-15);
    close("v(0) = 0", floats(&r["velocity"])[0], 0.0, 1e-15);
    let gain = m0 * wn * wn / k;
    close(
        "K",
        r["steady_state"]["static_gain"].as_f64().unwrap(),
        gain,
        1e-15,
    );
    let rr: f64 = w / wn;
    let mag = rr * rr / ((1.0 - rr * rr).powi(2) + (0.2 * rr).powi(2)).sqrt();
    close(
        "X0 = K Y0 M",
        r["steady_state"]["amplitude"].as_f64().unwrap(),
        gain * y0 * mag,
        1e-14,
    );
}

/// An undamped system driven at ωn has no steady state but a finite
/// motion: from rest, x = (F₀/2k)(sin ωt − ωt cos ωt), growing at
/// c = F₀ωn/(2k) (the textbook's resonance of 5.4).
#[tokio::test]
async fn undamped_resonance_answers_its_growing_motion() {
    let app = spawn_app().await;
    let (k, f0, w) = (4.0_f64, 3.0_f64, 2.0_f64);
    let body = json!({"system": {"mass": 1, "stiffness": k},
        "excitation": {"kind": "force", "amplitude": f0, "frequency": {"rad_s": w}},
        "time": {"start": 0, "end": 20, "samples": 41}});
    let r = app
        .post("/v1/sdof/forced-response", &body)
        .await
        .expect(200);
    assert!(r["steady_state"].is_null(), "{r}");
    let c = f0 * w / (2.0 * k);
    close(
        "growth",
        r["resonant_growth_m_s"].as_f64().unwrap(),
        c,
        1e-15,
    );
    let (t, x) = (floats(&r["time_s"]), floats(&r["displacement"]));
    for (t, x) in t.iter().zip(&x) {
        let want = f0 / (2.0 * k) * ((w * t).sin() - w * t * (w * t).cos());
        assert!(
            (x - want).abs() < 1e-12 * (1.0 + want.abs()),
            "t = {t}: {x} vs {want}"
        );
    }
    // without a time grid: the same null and rate, no error
    let r = app
        .post(
            "/v1/sdof/forced-response",
            &json!({"system": {"mass": 1, "stiffness": k},
                "excitation": {"kind": "force", "amplitude": f0, "frequency": {"rad_s": w}}}),
        )
        .await
        .expect(200);
    assert!(
        r["steady_state"].is_null() && r["resonant_growth_m_s"].as_f64() == Some(c),
        "{r}"
    );
    // a damped system at the same frequency has a steady state and no growth
    let r = app
        .post(
            "/v1/sdof/forced-response",
            &json!({"system": {"mass": 1, "stiffness": k, "damping": 0.1},
                "excitation": {"kind": "force", "amplitude": f0, "frequency": {"rad_s": w}}}),
        )
        .await
        .expect(200);
    assert!(
        r["resonant_growth_m_s"].is_null() && r["steady_state"].is_object(),
        "{r}"
    );
}
