//! `POST /v1/spectrum/shock` and `/v1/spectrum/response` against
//! independent truths: the time response of each oscillator to the exact
//! half-sine pulse by `/v1/sdof/response` (a different discretization of a
//! different input), the undamped half-sine's closed forms, the steady
//! amplitude of a slowly modulated harmonic, the identities PSv = ωn Sd,
//! PSa = ωn² Sd and (undamped) Sa = PSa; then the warnings, the other
//! representations and the 422s naming their fields.

use serde_json::{Value, json};

use crate::helpers::{floats, spawn_app};

const TAU: f64 = std::f64::consts::TAU;

fn near(what: &str, got: f64, want: f64, scale: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol * scale,
        "{what}: got {got}, expected {want} (tolerance {tol} of {scale})"
    );
}

/// A half-sine pulse of peak `amp` and duration `tau`, sampled at `fs`
/// from its start to its end.
fn half_sine(amp: f64, tau: f64, fs: f64) -> Vec<f64> {
    let n = (tau * fs).round() as usize;
    (0..=n)
        .map(|k| amp * (std::f64::consts::PI * k as f64 / n as f64).sin())
        .collect()
}

#[tokio::test]
async fn a_half_sine_shock_spectrum_is_each_oscillator_s_time_response() {
    let app = spawn_app().await;
    let (amp, tau, fs) = (490.5, 0.011, 100_000.0);
    let freqs = [15.0, 60.0, 140.0, 700.0];
    let body = json!({
        "record": {"sample_rate_hz": fs, "values": half_sine(amp, tau, fs)},
        "frequencies": {"unit": "hz", "values": freqs},
        "q": 10
    });
    let srs = app.post("/v1/spectrum/shock", &body).await.expect(200);
    assert!(srs["warnings"].as_array().unwrap().is_empty(), "{srs}");
    for (i, &f) in freqs.iter().enumerate() {
        // the oscillator under the exact pulse, on the record's instants and
        // then for three periods after it
        let mut times: Vec<f64> = (0..=(tau * fs).round() as usize)
            .map(|k| k as f64 / fs)
            .collect();
        let after = times.len();
        times.extend((1..=6000).map(|k| tau + 3.0 / f * k as f64 / 6000.0));
        let r = app
            .post(
                "/v1/sdof/response",
                &json!({
                    "system": {"natural_frequency": {"hz": f}, "damping_ratio": 0.05},
                    "input": "base_acceleration",
                    "load": {"kind": "half_sine", "amplitude": amp, "duration_s": tau},
                    "time": {"values": times}
                }),
            )
            .await
            .expect(200);
        let acc = floats(&r["absolute_acceleration"]);
        // the record's last instant belongs to both: the residual is the
        // free vibration from it
        let (during, later) = (&acc[..after], &acc[after - 1..]);
        let max = |s: &[f64]| s.iter().copied().fold(0.0, f64::max);
        let min = |s: &[f64]| s.iter().copied().fold(0.0, f64::min);
        let what = |name: &str| format!("{name} at {f} Hz");
        let at = |name: &str| srs[name][i].as_f64().unwrap();
        // the record is the pulse linear between 1 101 samples: ~1e-6 apart
        near(
            &what("primary +"),
            at("primary_positive"),
            max(during),
            amp,
            1e-5,
        );
        near(
            &what("primary −"),
            at("primary_negative"),
            -min(during),
            amp,
            1e-5,
        );
        // the residual's peaks fall between the 2 000 instants a period
        near(
            &what("residual +"),
            at("residual_positive"),
            max(later),
            amp,
            2e-5,
        );
        near(
            &what("residual −"),
            at("residual_negative"),
            -min(later),
            amp,
            2e-5,
        );
        let all = at("primary_positive")
            .max(at("primary_negative"))
            .max(at("residual_positive"))
            .max(at("residual_negative"));
        assert_eq!(at("maximax"), all, "maximax at {f} Hz");
        near(
            &what("pseudo-velocity"),
            at("pseudo_velocity"),
            TAU * f * at("relative_displacement"),
            at("pseudo_velocity"),
            1e-12,
        );
    }
}

/// Undamped (Q = 10⁶: ζ = 5e-7), after the pulse A sin(πt/τ) the absolute
/// acceleration swings by ±2A ωn p |cos(ωn τ/2)|/|p² − ωn²| (p = π/τ).
#[tokio::test]
async fn the_undamped_residual_spectrum_is_the_closed_form() {
    let app = spawn_app().await;
    let (amp, tau, fs) = (100.0, 0.005, 200_000.0);
    let srs = app
        .post(
            "/v1/spectrum/shock",
            &json!({
                "record": {"sample_rate_hz": fs, "values": half_sine(amp, tau, fs)},
                "frequencies": {"unit": "hz", "start": 20, "end": 5000, "points": 9, "spacing": "log"},
                "q": 1e6
            }),
        )
        .await
        .expect(200);
    let p = std::f64::consts::PI / tau;
    for (i, f) in floats(&srs["frequency_hz"]).into_iter().enumerate() {
        let w = TAU * f;
        let want = 2.0 * amp * w * p * (w * tau / 2.0).cos().abs() / (p * p - w * w).abs();
        // ζωn over the pulse and a period: under 1e-4
        for side in ["residual_positive", "residual_negative"] {
            let got = srs[side][i].as_f64().unwrap();
            near(&format!("{side} at {f} Hz"), got, want, amp, 2e-4);
        }
    }
}

/// A sinusoid of amplitude A at Ω, raised and lowered over many decay
/// times, leaves no transient: Sd = A/|ωn² − Ω² + 2iζωnΩ| and Sa =
/// A|ωn² + 2iζωnΩ|/|…|.
#[tokio::test]
async fn a_slowly_modulated_harmonic_gives_the_steady_amplitudes() {
    let app = spawn_app().await;
    let (amp, big, fs) = (1.5, TAU * 1.5, 200.0);
    let (rise, hold) = (40.0, 10.0);
    let n = ((2.0 * rise + hold) * fs) as usize;
    let record: Vec<f64> = (0..=n)
        .map(|k| {
            let t = k as f64 / fs;
            let s = (t.min(2.0 * rise + hold - t) / rise).min(1.0);
            amp * (0.5 - 0.5 * (std::f64::consts::PI * s).cos()) * (big * t).sin()
        })
        .collect();
    let periods = [0.1, 0.3, 0.6, 0.7, 1.0];
    let rs = app
        .post(
            "/v1/spectrum/response",
            &json!({
                "record": {"sample_rate_hz": fs, "values": record},
                "periods": {"values": periods},
                "damping_ratios": [0.0, 0.05, 0.2]
            }),
        )
        .await
        .expect(200);
    assert_eq!(rs["peak_ground_acceleration"].as_f64().unwrap(), amp);
    let spectra = rs["spectra"].as_array().unwrap();
    assert_eq!(spectra.len(), 3);
    for s in spectra {
        let zeta = s["damping_ratio"].as_f64().unwrap();
        let (sd, sa) = (
            floats(&s["displacement"]),
            floats(&s["absolute_acceleration"]),
        );
        for (i, &t) in periods.iter().enumerate() {
            let w = TAU / t;
            let what = format!("T {t} s, ζ {zeta}");
            near(
                &what,
                floats(&s["pseudo_velocity"])[i],
                w * sd[i],
                w * sd[i],
                1e-12,
            );
            near(
                &what,
                floats(&s["pseudo_acceleration"])[i],
                w * w * sd[i],
                w * w * sd[i],
                1e-12,
            );
            if zeta == 0.0 {
                // ẍ = −ωn² z: Sa is PSa
                near(&what, sa[i], w * w * sd[i], sa[i], 1e-9);
                continue;
            }
            let den = (w * w - big * big).hypot(2.0 * zeta * w * big);
            near(&format!("Sd, {what}"), sd[i], amp / den, amp / den, 3e-3);
            let a = amp * (w * w).hypot(2.0 * zeta * w * big) / den;
            near(&format!("Sa, {what}"), sa[i], a, a, 3e-3);
        }
    }
}

fn shock(values: Vec<f64>, fs: f64, top_hz: f64) -> Value {
    json!({
        "record": {"sample_rate_hz": fs, "values": values},
        "frequencies": {"unit": "hz", "start": 1, "end": top_hz, "points": 5, "spacing": "log"}
    })
}

#[tokio::test]
async fn coarse_sampling_and_uneven_instants_are_warned_of() {
    let app = spawn_app().await;
    let pulse = half_sine(10.0, 0.05, 1000.0);
    let fine = app
        .post("/v1/spectrum/shock", &shock(pulse.clone(), 1000.0, 100.0))
        .await
        .expect(200);
    assert!(fine["warnings"].as_array().unwrap().is_empty(), "{fine}");
    assert_eq!(fine["q"], 10.0);
    assert_eq!(fine["damping_ratio"], 0.05);
    let coarse = app
        .post("/v1/spectrum/shock", &shock(pulse.clone(), 1000.0, 300.0))
        .await
        .expect(200);
    let text = coarse["warnings"].to_string();
    assert!(
        text.contains("3.33 samples per period") && text.contains("41.22 % low"),
        "{text}"
    );
    let beyond = app
        .post("/v1/spectrum/shock", &shock(pulse.clone(), 1000.0, 800.0))
        .await
        .expect(200);
    assert!(
        beyond["warnings"].to_string().contains("Nyquist"),
        "{beyond}"
    );
    let mut times: Vec<f64> = (0..pulse.len()).map(|k| k as f64 / 1000.0).collect();
    times[3] += 2e-4;
    let uneven = app
        .post(
            "/v1/spectrum/shock",
            &json!({"record": {"time_s": times, "values": pulse}, "frequencies": {"unit": "hz", "values": [5, 20]}}),
        )
        .await
        .expect(200);
    assert!(
        uneven["warnings"].to_string().contains("resampled"),
        "{uneven}"
    );
}

#[tokio::test]
async fn spectra_come_as_csv_and_svg_too() {
    let app = spawn_app().await;
    for (path, first) in [
        ("/v1/spectrum/shock", "frequency_hz"),
        ("/v1/spectrum/response", "period_s"),
    ] {
        let id = path.trim_start_matches("/v1/").replace(['/', '-'], "_");
        let body: Value = serde_json::from_str(
            &std::fs::read_to_string(format!(
                "{}/examples/requests/{id}.json",
                env!("CARGO_MANIFEST_DIR")
            ))
            .unwrap(),
        )
        .unwrap();
        let json = app.post(path, &body).await.expect(200);
        let csv = app.post_with(path, &body, &[("accept", "text/csv")]).await;
        assert_eq!(csv.status.as_u16(), 200, "{csv}");
        let rows: Vec<&str> = csv.text.lines().collect();
        assert!(rows[0].starts_with(first), "{}", rows[0]);
        let n = json[first].as_array().unwrap().len();
        assert_eq!(rows.len(), n + 1, "{csv}");
        let svg = app
            .post_with(path, &body, &[("accept", "image/svg+xml")])
            .await;
        assert_eq!(svg.status.as_u16(), 200, "{svg}");
        assert!(
            svg.text.contains("<svg") && svg.text.contains("[m/s²]"),
            "{svg}"
        );
    }
}

#[tokio::test]
async fn bad_spectrum_requests_name_their_fields() {
    let app = spawn_app().await;
    let record = json!({"sample_rate_hz": 1000, "values": half_sine(1.0, 0.01, 1000.0)});
    let freqs = json!({"unit": "hz", "values": [10, 20]});
    let cases = [
        (
            "/v1/spectrum/shock",
            json!({"record": record, "frequencies": freqs, "q": 0.5}),
            "/q",
        ),
        (
            "/v1/spectrum/shock",
            json!({"record": record, "frequencies": {"unit": "hz", "values": [0, 20]}}),
            "/frequencies/values/0",
        ),
        (
            "/v1/spectrum/shock",
            json!({"record": {"sample_rate_hz": 1000, "values": [1, 2, 3]}, "frequencies": freqs}),
            "/record/values",
        ),
        (
            "/v1/spectrum/response",
            json!({"record": record, "periods": {"values": [1.0]}, "damping_ratios": [0.05, 1.0]}),
            "/damping_ratios/1",
        ),
        (
            "/v1/spectrum/response",
            json!({"record": record, "periods": {"values": [1.0]}, "damping_ratios": vec![0.05; 21]}),
            "/damping_ratios",
        ),
        (
            "/v1/spectrum/response",
            json!({"record": record, "periods": {"start": 2.0, "end": 1.0, "points": 4}}),
            "/periods/end",
        ),
        (
            "/v1/spectrum/response",
            json!({"record": record, "periods": {"values": [0.0, 1.0]}}),
            "/periods/values/0",
        ),
    ];
    for (path, body, pointer) in cases {
        app.post(path, &body)
            .await
            .expect_problem(422, Some(pointer));
    }
    // the cost is refused before the work: 2 001 oscillators on 10⁶ samples
    let big = json!({
        "record": {"sample_rate_hz": 1000, "values": vec![0.0; 1_000_000]},
        "frequencies": {"unit": "hz", "start": 1, "end": 100, "points": 2001}
    });
    let p = app
        .post("/v1/spectrum/shock", &big)
        .await
        .expect_problem(422, Some("/record/values"));
    assert!(p["type"].as_str().unwrap().ends_with(":cost"), "{p}");
    // and so is a short record on a huge grid, counted by its oscillators'
    // set-ups (510 511 of them at ωn·dt ≈ 4×10¹⁶ took over 10 s)
    let short = json!({
        "record": {"sample_rate_hz": 1.192092896e-07, "values": vec![0.0; 12]},
        "frequencies": {"unit": "hz", "start": 689753007.643939, "end": 791690400.9575567,
                        "points": 510511, "spacing": "log"}
    });
    let p = app
        .post("/v1/spectrum/shock", &short)
        .await
        .expect_problem(422, Some("/record/values"));
    assert!(p["detail"].as_str().unwrap().contains("set-up"), "{p}");
}
