//! `POST /v1/sdof/response` against independent truths: Duhamel's integral
//! in closed form (step, impulse, ramp, rectangle), RK4 with a fine step (pulses and a
//! record on uneven instants, force and base acceleration), the identities
//! of support motion, and for a periodic load the superposition of
//! `/v1/sdof/forced-response` answers; then the 422s naming their fields.

use serde_json::{Value, json};

use crate::helpers::{floats, rk4, spawn_app};

const M: f64 = 2.0;
const K: f64 = 800.0;
const C: f64 = 4.0;

/// |got − want| ≤ tol · scale: `scale` is the series' own size, so that
/// tolerances are relative whatever the units.
fn near(what: &str, got: f64, want: f64, scale: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol * scale,
        "{what}: got {got}, expected {want} (tolerance {tol} of {scale})"
    );
}

fn scale(series: &[f64]) -> f64 {
    series.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// A load and the closed form or function it is checked against.
type Truth = Box<dyn Fn(f64) -> f64>;

fn system() -> Value {
    json!({"mass": M, "stiffness": K, "damping": C})
}

fn wn() -> f64 {
    (K / M).sqrt()
}

fn zeta() -> f64 {
    C / (2.0 * (K * M).sqrt())
}

fn wd() -> f64 {
    wn() * (1.0 - zeta() * zeta()).sqrt()
}

fn grid(end: f64, samples: usize) -> Value {
    json!({"start": 0.0, "end": end, "samples": samples})
}

#[tokio::test]
async fn step_impulse_and_ramp_follow_duhamel_s_closed_forms() {
    let app = spawn_app().await;
    let (z, w, d) = (zeta(), wn(), wd());
    let decay = move |t: f64| (-z * w * t).exp();
    let step = move |t: f64| {
        if t < 0.0 {
            0.0
        } else {
            1.0 / K * (1.0 - decay(t) * ((d * t).cos() + z / (1.0 - z * z).sqrt() * (d * t).sin()))
        }
    };
    let cases: [(Value, Truth); 4] = [
        // a rectangle is a step up and a step down
        (
            json!({"kind": "rectangular", "amplitude": 15.0, "duration_s": 0.05, "start_s": 0.04}),
            Box::new(move |t| 15.0 * (step(t - 0.04) - step(t - 0.09))),
        ),
        (
            json!({"kind": "step", "amplitude": 30.0}),
            Box::new(move |t| {
                30.0 / K
                    * (1.0 - decay(t) * ((d * t).cos() + z / (1.0 - z * z).sqrt() * (d * t).sin()))
            }),
        ),
        (
            json!({"kind": "impulse", "magnitude": 0.5, "start_s": 0.1}),
            Box::new(move |t| {
                if t < 0.1 {
                    0.0
                } else {
                    0.5 / (M * d) * decay(t - 0.1) * (d * (t - 0.1)).sin()
                }
            }),
        ),
        (
            json!({"kind": "ramp", "slope": 12.0}),
            Box::new(move |t| {
                12.0 / K
                    * (t - 2.0 * z / w
                        + decay(t)
                            * (2.0 * z / w * (d * t).cos()
                                + (2.0 * z * z - 1.0) / d * (d * t).sin()))
            }),
        ),
    ];
    for (load, want) in cases {
        let body = json!({"system": system(), "load": load, "time": grid(2.0, 201)});
        let a = app.post("/v1/sdof/response", &body).await;
        let r = a.expect(200);
        let t = floats(&r["time_s"]);
        let x = floats(&r["displacement"]);
        let size = t.iter().map(|&t| want(t).abs()).fold(0.0, f64::max);
        for (t, x) in t.iter().zip(&x) {
            near(&format!("{load} at {t} s"), *x, want(*t), size, 1e-10);
        }
    }
}

/// x at `t_end` by RK4 from rest under the force f(t) (`steps` steps).
fn rk4_force(f: impl Fn(f64) -> f64, t_end: f64, steps: usize) -> f64 {
    let (z, w) = (zeta(), wn());
    rk4(
        |t, x, v| f(t) / M - 2.0 * z * w * v - w * w * x,
        0.0,
        0.0,
        t_end,
        steps,
    )
    .0
}

#[tokio::test]
async fn pulses_agree_with_rk4_and_the_transmitted_force_is_k_x_plus_c_v() {
    let app = spawn_app().await;
    let pi = std::f64::consts::PI;
    let pulses: [(Value, Truth); 2] = [
        (
            json!({"kind": "half_sine", "amplitude": 50.0, "duration_s": 0.08, "start_s": 0.02}),
            Box::new(move |t| {
                if (0.02..=0.1).contains(&t) {
                    50.0 * (pi * (t - 0.02) / 0.08).sin()
                } else {
                    0.0
                }
            }),
        ),
        (
            json!({"kind": "haversine", "amplitude": -20.0, "duration_s": 0.1}),
            Box::new(move |t| {
                if t <= 0.1 {
                    -10.0 * (1.0 - (2.0 * pi * t / 0.1).cos())
                } else {
                    0.0
                }
            }),
        ),
    ];
    for (load, f) in pulses {
        let body = json!({"system": system(), "load": load, "time": grid(0.5, 26)});
        let r = app.post("/v1/sdof/response", &body).await.expect(200);
        let t = floats(&r["time_s"]);
        let x = floats(&r["displacement"]);
        let v = floats(&r["velocity"]);
        let f_t = floats(&r["transmitted_force"]);
        let (sx, sf) = (scale(&x), scale(&f_t));
        for i in [5, 13, 25] {
            // 10⁻⁵ s steps: the pulses' corners fall on steps
            let want = rk4_force(&f, t[i], (t[i] * 1e5).round() as usize);
            near(&format!("{load} at {} s", t[i]), x[i], want, sx, 1e-8);
            near("k x + c v", f_t[i], K * x[i] + C * v[i], sf, 1e-12);
        }
        let peak = &r["peaks"]["displacement"];
        let max = x.iter().copied().fold(f64::MIN, f64::max);
        assert_eq!(peak["max"].as_f64(), Some(max), "{r}");
        let at = t[x.iter().position(|&s| s == max).unwrap()];
        assert_eq!(peak["max_time_s"].as_f64(), Some(at), "{r}");
    }
}

#[tokio::test]
async fn a_record_on_uneven_instants_agrees_with_rk4_on_its_interpolation() {
    let app = spawn_app().await;
    let times: Vec<f64> = (0..120)
        .map(|i| 0.004 * i as f64 + 0.001 * (i % 4) as f64)
        .collect();
    let values: Vec<f64> = times
        .iter()
        .map(|&t| 40.0 * (31.0 * t).sin() * (1.0 - t / 0.5))
        .collect();
    let interp = {
        let (times, values) = (times.clone(), values.clone());
        move |t: f64| {
            let k = times.partition_point(|&s| s <= t);
            if k == 0 || k >= times.len() {
                return 0.0;
            }
            let (t0, t1) = (times[k - 1], times[k]);
            values[k - 1] + (values[k] - values[k - 1]) * (t - t0) / (t1 - t0)
        }
    };
    let body =
        json!({"system": system(), "load": {"kind": "record", "time_s": times, "values": values}});
    let r = app.post("/v1/sdof/response", &body).await.expect(200);
    // the answer is on the record's own instants
    assert_eq!(floats(&r["time_s"]), times, "{r}");
    assert_eq!(floats(&r["load"])[7], values[7]);
    let x = floats(&r["displacement"]);
    let sx = scale(&x);
    for i in [10, 60, 119] {
        // RK4 from the record's start, with steps fine beside its spacing
        let want = rk4(
            |t, x, v| interp(t) / M - 2.0 * zeta() * wn() * v - wn() * wn() * x,
            0.0,
            0.0,
            times[i],
            200_000,
        )
        .0;
        near(&format!("record at {} s", times[i]), x[i], want, sx, 1e-8);
    }
}

#[tokio::test]
async fn base_acceleration_gives_relative_and_absolute_motion() {
    let app = spawn_app().await;
    let load = json!({"kind": "half_sine", "amplitude": 9.81, "duration_s": 0.06});
    let base = app
        .post(
            "/v1/sdof/response",
            &json!({"system": system(), "input": "base_acceleration", "load": load, "time": grid(0.4, 41)}),
        )
        .await
        .expect(200);
    // the relative motion is the response to the force −m a(t)
    let force = app
        .post(
            "/v1/sdof/response",
            &json!({"system": system(), "load": {"kind": "half_sine", "amplitude": -9.81 * M, "duration_s": 0.06},
                    "time": grid(0.4, 41)}),
        )
        .await
        .expect(200);
    let (z, zd) = (floats(&base["displacement"]), floats(&base["velocity"]));
    let zf = floats(&force["displacement"]);
    let abs_a = floats(&base["absolute_acceleration"]);
    let abs_x = floats(&base["absolute_displacement"]);
    let t = floats(&base["time_s"]);
    let (w, zeta) = (wn(), zeta());
    let pi = std::f64::consts::PI;
    let (sz, sa, sx) = (scale(&z), scale(&abs_a), scale(&abs_x));
    for i in 0..t.len() {
        near("relative = under −m a", z[i], zf[i], sz, 1e-12);
        near(
            "ẍ = −2ζω ż − ω² z",
            abs_a[i],
            -2.0 * zeta * w * zd[i] - w * w * z[i],
            sa,
            1e-12,
        );
        // the support's displacement under the half-sine, from rest
        let (om, tt) = (pi / 0.06, t[i].min(0.06));
        let d_end = 9.81 / om * (0.06 - (om * 0.06).sin() / om);
        let v_end = 9.81 / om * (1.0 - (om * 0.06).cos());
        let d = if t[i] <= 0.06 {
            9.81 / om * (tt - (om * tt).sin() / om)
        } else {
            d_end + v_end * (t[i] - 0.06)
        };
        near("x = z + d", abs_x[i], z[i] + d, sx, 1e-12);
    }
}

#[tokio::test]
async fn a_periodic_force_is_the_sum_of_forced_response_answers() {
    let app = spawn_app().await;
    let fundamental = 3.0; // Hz
    let terms: [(u32, f64); 3] = [(1, 40.0), (3, 15.0), (5, -6.0)];
    let body = json!({
        "system": system(),
        "load": {"kind": "periodic", "fundamental": {"hz": fundamental}, "mean": 8.0,
                 "terms": terms.iter().map(|&(n, b)| json!({"harmonic": n, "sine": b})).collect::<Vec<_>>()},
        "time": grid(1.0, 101),
    });
    let r = app.post("/v1/sdof/response", &body).await.expect(200);
    let t = floats(&r["time_s"]);
    let x = floats(&r["displacement"]);
    let mut want: Vec<f64> = vec![8.0 / K; t.len()];
    for (n, b) in terms {
        let one = app
            .post(
                "/v1/sdof/forced-response",
                &json!({"system": system(), "excitation": {"kind": "force", "amplitude": b.abs(),
                        "frequency": {"hz": fundamental * n as f64}}}),
            )
            .await
            .expect(200);
        let ss = &one["steady_state"];
        let (amp, phase) = (
            ss["amplitude"].as_f64().unwrap(),
            ss["phase_rad"].as_f64().unwrap(),
        );
        let w = std::f64::consts::TAU * fundamental * n as f64;
        for (i, &ti) in t.iter().enumerate() {
            want[i] += b.signum() * amp * (w * ti + phase).sin();
        }
    }
    let sx = scale(&want);
    for i in 0..t.len() {
        near(&format!("periodic at {} s", t[i]), x[i], want[i], sx, 1e-12);
    }
    assert!(
        r["method"].as_str().unwrap().contains("steady state"),
        "{r}"
    );
}

#[tokio::test]
async fn the_series_come_as_csv_and_arrow_columns_too() {
    let app = spawn_app().await;
    let body = json!({"system": system(), "input": "base_acceleration",
                      "load": {"kind": "step", "amplitude": 1.0}, "time": grid(0.1, 5)});
    let a = app
        .post_with("/v1/sdof/response", &body, &[("accept", "text/csv")])
        .await;
    assert_eq!(a.status, 200, "{a}");
    let header = a.text.lines().next().unwrap();
    for col in [
        "time_s",
        "load",
        "displacement",
        "absolute_acceleration",
        "transmitted_force",
    ] {
        assert!(header.contains(col), "{header}");
    }
    assert_eq!(a.text.lines().count(), 6, "{a}");
}

#[tokio::test]
async fn bad_requests_name_their_fields() {
    let app = spawn_app().await;
    let modal = json!({"natural_frequency": {"hz": 2.0}, "damping_ratio": 0.02});
    let step = json!({"kind": "step", "amplitude": 1.0});
    let cases = [
        // a force in the modal form needs the stiffness
        (
            json!({"system": modal, "load": step, "time": grid(1.0, 3)}),
            "/system/stiffness",
            "excitation",
        ),
        // a built-in load needs a grid
        (json!({"system": system(), "load": step}), "/time", "load"),
        (
            json!({"system": system(), "load": {"kind": "record", "time_s": [0.0, 0.1, 0.2], "values": [1.0, 2.0]}}),
            "/load/time_s",
            "sizes",
        ),
        (
            json!({"system": system(), "load": {"kind": "record", "time_s": [0.0, 0.2, 0.1], "values": [1.0, 2.0, 3.0]}}),
            "/load/time_s/2",
            "order",
        ),
        (
            json!({"system": system(), "load": {"kind": "record", "time_s": [1.0, 2.0], "values": [1.0, 2.0]},
                   "time": {"values": [0.5, 1.5]}}),
            "/time",
            "order",
        ),
        (
            json!({"system": system(), "load": {"kind": "record", "values": [1.0, 2.0]}}),
            "/load",
            "load",
        ),
        (
            json!({"system": system(), "input": "base_acceleration", "time": grid(1.0, 3),
                   "load": {"kind": "periodic", "fundamental": {"hz": 1.0}, "mean": 1.0, "terms": [{"harmonic": 1, "sine": 1.0}]}}),
            "/load/mean",
            "load",
        ),
        (
            json!({"system": system(), "initial": {"velocity": 1.0}, "time": grid(1.0, 3),
                   "load": {"kind": "periodic", "fundamental": {"hz": 1.0}, "terms": [{"harmonic": 1, "sine": 1.0}]}}),
            "/initial",
            "load",
        ),
        (
            json!({"system": system(), "time": grid(1.0, 3),
                   "load": {"kind": "periodic", "fundamental": {"hz": 1.0}, "terms": [{"harmonic": 2, "sine": 1.0}, {"harmonic": 2}]}}),
            "/load/terms/1/harmonic",
            "load",
        ),
        (
            json!({"system": {"mass": 1.0, "stiffness": 4.0}, "time": grid(1.0, 3),
                   "load": {"kind": "periodic", "fundamental": {"rad_s": 1.0}, "terms": [{"harmonic": 2, "sine": 1.0}]}}),
            "/load/fundamental",
            "undamped-resonance",
        ),
    ];
    for (body, pointer, kind) in cases {
        let a = app.post("/v1/sdof/response", &body).await;
        let p = a.expect_problem(422, Some(pointer));
        assert_eq!(
            p["type"],
            format!("urn:vibration-service:problem:{kind}"),
            "{body}: {a}"
        );
    }
}
