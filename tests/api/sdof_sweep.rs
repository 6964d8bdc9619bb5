//! `/v1/sdof/sweep`: curves, exact peaks and half-power points, SVG and CSV.

use serde_json::{Value, json};

use crate::helpers::{close, floats, spawn_app};

fn system() -> Value {
    json!({"mass": 1.5, "stiffness": 600.0, "damping": 3.0})
}

#[tokio::test]
async fn grid_values_equal_the_forced_response() {
    let app = spawn_app().await;
    for (exc, sweep_exc) in [
        (
            json!({"kind": "force", "amplitude": 2.0}),
            json!({"kind": "force", "amplitude": 2.0}),
        ),
        (
            json!({"kind": "base", "amplitude": 0.01}),
            json!({"kind": "base", "amplitude": 0.01}),
        ),
        (
            json!({"kind": "rotor", "rotor_mass": 0.2, "eccentricity": 0.05}),
            json!({"kind": "rotor", "rotor_mass": 0.2, "eccentricity": 0.05}),
        ),
    ] {
        let s = app
            .post(
                "/v1/sdof/sweep",
                &json!({"system": system(), "excitation": sweep_exc,
                "frequencies": {"unit": "hz", "values": [0.5, 3.1, 9.0]}}),
            )
            .await
            .expect(200);
        for (i, f) in [0.5, 3.1, 9.0].into_iter().enumerate() {
            let mut e = exc.clone();
            e["frequency"] = json!({"hz": f});
            let r = app
                .post(
                    "/v1/sdof/forced-response",
                    &json!({"system": system(), "excitation": e}),
                )
                .await
                .expect(200);
            let ss = &r["steady_state"];
            close(
                "amplitude",
                floats(&s["amplitude"])[i],
                ss["amplitude"].as_f64().unwrap(),
                1e-15,
            );
            close(
                "phase",
                floats(&s["phase_rad"])[i],
                ss["phase_rad"].as_f64().unwrap(),
                1e-15,
            );
            close(
                "M",
                floats(&s["magnification"])[i],
                ss["magnification"].as_f64().unwrap(),
                1e-15,
            );
        }
        assert_eq!(floats(&s["frequency_hz"]), vec![0.5, 3.1, 9.0]);
    }
}

#[tokio::test]
async fn force_peak_and_half_power_match_5_4_6() {
    let app = spawn_app().await;
    let (wn, z): (f64, f64) = (20.0, 0.05);
    let body = json!({"system": {"natural_frequency": {"rad_s": wn}, "damping_ratio": z, "stiffness": 100.0},
        "excitation": {"kind": "force", "amplitude": 1.0},
        "frequencies": {"unit": "rad_s", "start": 1, "end": 40, "points": 7}});
    let s = app.post("/v1/sdof/sweep", &body).await.expect(200);
    let pk = &s["peak"];
    close(
        "ωmax",
        pk["frequency"]["rad_s"].as_f64().unwrap(),
        wn * (1.0 - 2.0 * z * z).sqrt(),
        1e-14,
    );
    let mmax = 1.0 / (2.0 * z * (1.0 - z * z).sqrt());
    close("Mmax", pk["magnification"].as_f64().unwrap(), mmax, 1e-14);
    close(
        "Xmax",
        pk["amplitude"].as_f64().unwrap(),
        mmax / 100.0,
        1e-14,
    );
    let hp = &s["half_power"];
    let w1 = wn * ((1.0 - 2.0 * z * z) - 2.0 * z * (1.0 - z * z).sqrt()).sqrt();
    let w2 = wn * ((1.0 - 2.0 * z * z) + 2.0 * z * (1.0 - z * z).sqrt()).sqrt();
    close("ω1", hp["lower"]["rad_s"].as_f64().unwrap(), w1, 1e-14);
    close("ω2", hp["upper"]["rad_s"].as_f64().unwrap(), w2, 1e-14);
    // and the rule of thumb Δω ≈ 2ζωn
    close(
        "Δω",
        hp["bandwidth"]["rad_s"].as_f64().unwrap(),
        2.0 * z * wn,
        0.01,
    );
}

/// Dense maximisation of the amplitude over a fine grid, then golden section.
fn dense_max(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> (f64, f64) {
    let n = 100_000;
    let xs: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    let i = (1..n)
        .max_by(|&a, &b| f(xs[a]).total_cmp(&f(xs[b])))
        .unwrap();
    let (mut a, mut b) = (xs[i - 1], xs[i + 1]);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if f(c) > f(d) { b = d } else { a = c }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}

#[tokio::test]
async fn base_and_rotor_peaks_match_dense_maximisation() {
    let app = spawn_app().await;
    let (wn, z): (f64, f64) = (10.0, 0.15);
    let den = |r: f64| ((1.0 - r * r).powi(2) + (2.0 * z * r).powi(2)).sqrt();
    let base = json!({"kind": "base", "amplitude": 1.0});
    let rotor = json!({"kind": "rotor", "rotor_mass": 0.1, "eccentricity": 1.0});
    let cases = [
        (&base, "displacement", 0),
        (&base, "acceleration", 2),
        (&rotor, "displacement", 0),
        (&rotor, "velocity", 1),
    ];
    for (exc, q, p) in cases {
        let is_base = exc["kind"] == "base";
        // rᵖ·|N|/|D| of 5.4.3: N = 1 + 2iζr (base) or r² (rotor)
        let m = move |r: f64| {
            let n = if is_base {
                (1.0 + (2.0 * z * r).powi(2)).sqrt()
            } else {
                r * r
            };
            r.powi(p) * n / den(r)
        };
        let body = json!({"system": {"natural_frequency": {"rad_s": wn}, "damping_ratio": z, "stiffness": 100.0},
            "excitation": exc, "quantity": q,
            "frequencies": {"unit": "rad_s", "start": 1, "end": 30, "points": 5}});
        let s = app.post("/v1/sdof/sweep", &body).await.expect(200);
        let (r, mmax) = dense_max(m, 0.2, 2.0);
        close(
            &format!("{exc} {q} ωmax"),
            s["peak"]["frequency"]["rad_s"].as_f64().unwrap(),
            r * wn,
            1e-7,
        );
        close(
            &format!("{exc} {q} max"),
            s["peak"]["magnification"].as_f64().unwrap(),
            mmax,
            1e-12,
        );
        // the half-power points are where the curve is max/√2
        let hp = &s["half_power"];
        if hp.is_null() {
            // only when the curve never falls to max/√2 above the peak
            let after = (0..=1000)
                .map(|i| r + (3.0 - r) * i as f64 / 1000.0)
                .map(&m)
                .fold(f64::INFINITY, f64::min);
            assert!(
                after > mmax / 2f64.sqrt(),
                "{exc} {q}: half power missing although the curve falls to {after}"
            );
            continue;
        }
        for side in ["lower", "upper"] {
            let w = hp[side]["rad_s"].as_f64().unwrap();
            close(
                &format!("{exc} {q} {side}"),
                m(w / wn),
                mmax / 2f64.sqrt(),
                1e-11,
            );
        }
    }
}

#[tokio::test]
async fn example_2_of_5_4_7_exact_speed_and_amplitude() {
    let app = spawn_app().await;
    // car: fn = 0.5 Hz, ζ = 0.2; road: wavelength 10 m, roughness 0.2 m
    let (fn_, z, wavelength, h) = (0.5, 0.2, 10.0, 0.2);
    let body = json!({"system": {"natural_frequency": {"hz": fn_}, "damping_ratio": z},
        "excitation": {"kind": "base", "amplitude": h},
        "frequencies": {"unit": "hz", "start": 0.05, "end": 2, "points": 200}});
    let s = app.post("/v1/sdof/sweep", &body).await.expect(200);
    let w_peak = s["peak"]["frequency"]["rad_s"].as_f64().unwrap();
    let speed = w_peak * wavelength / std::f64::consts::TAU; // ω = 2πV/L
    let amp = s["peak"]["amplitude"].as_f64().unwrap();
    // exact: maximise the base magnification of 5.4.3 numerically
    let wn = std::f64::consts::TAU * fn_;
    let m = |r: f64| {
        (1.0 + (2.0 * z * r).powi(2)).sqrt()
            / ((1.0 - r * r).powi(2) + (2.0 * z * r).powi(2)).sqrt()
    };
    let (r, mmax) = dense_max(m, 0.5, 1.5);
    close(
        "peak speed",
        speed,
        r * wn * wavelength / std::f64::consts::TAU,
        1e-7,
    );
    close("peak amplitude", amp, h * mmax, 1e-12);
    // the notes' approximations, 5 m/s and 0.5 m, are close to the exact values
    assert!((speed - 5.0).abs() / 5.0 < 0.1, "speed {speed}");
    assert!((amp - 0.5).abs() / 0.5 < 0.1, "amplitude {amp}");
    // and the grid maximum never exceeds the exact peak
    assert!(
        floats(&s["amplitude"])
            .iter()
            .all(|&a| a <= amp * (1.0 + 1e-12))
    );
}

#[tokio::test]
async fn svg_and_csv_representations() {
    let app = spawn_app().await;
    let body = json!({"system": system(), "excitation": {"kind": "base", "amplitude": 0.01},
        "frequencies": {"unit": "hz", "start": 0.1, "end": 100, "points": 50, "spacing": "log"}});
    let svg = app
        .post_with("/v1/sdof/sweep", &body, &[("accept", "image/svg+xml")])
        .await;
    assert_eq!(svg.status, 200, "{svg}");
    assert_eq!(svg.header("content-type"), "image/svg+xml", "{svg}");
    for needle in [
        "<svg",
        "Frequency [Hz]",
        "Phase [rad]",
        "Magnification",
        "peak",
    ] {
        assert!(svg.text.contains(needle), "SVG lacks {needle:?}\n{svg}");
    }
    let csv = app
        .post_with("/v1/sdof/sweep", &body, &[("accept", "text/csv")])
        .await;
    assert_eq!(csv.status, 200, "{csv}");
    assert!(csv.header("content-type").starts_with("text/csv"), "{csv}");
    // negotiated answers say so to caches
    assert!(csv.header("vary").contains("accept"), "{csv}");
    // numbers in the shortest round-trip form: exponents, never 20 zeros
    assert!(
        csv.text
            .lines()
            .skip(1)
            .all(|l| l.split(',').all(|c| c.len() <= 24)),
        "{csv}"
    );
    let lines: Vec<&str> = csv.text.lines().collect();
    assert_eq!(lines.len(), 51, "{csv}");
    assert_eq!(
        lines[0],
        "frequency_hz,frequency_rad_s,frequency_ratio,magnification,amplitude,phase_rad"
    );
    let json = app.post("/v1/sdof/sweep", &body).await.expect(200);
    let first: Vec<f64> = lines[1].split(',').map(|c| c.parse().unwrap()).collect();
    close("csv = json", first[4], floats(&json["amplitude"])[0], 0.0);
    let log = floats(&json["frequency_hz"]);
    close("log spacing", log[1] / log[0], log[49] / log[48], 1e-12);
    let bad = app
        .post_with("/v1/sdof/sweep", &body, &[("accept", "text/html")])
        .await;
    bad.expect_problem(406, None);
}
