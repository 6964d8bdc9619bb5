//! `/v1/mdof/*`: free and forced responses and sweeps against RK4, direct
//! solves and worked examples; the model errors and outputs shared with
//! `/v1/modal`.

use nalgebra::{DMatrix, DVector};
use serde_json::{Value, json};

use crate::helpers::{close, floats, spawn_app};

pub(crate) fn chain(masses: &[f64], ks: &[f64], c: f64) -> Value {
    // wall – k0 – m0 – k1 – m1 – … – m(n−1) – kn – wall, dashpot c beside each spring
    let n = masses.len();
    let mut springs = vec![json!({"dofs": [0], "stiffness": ks[0], "damping": c})];
    for i in 0..n - 1 {
        springs.push(json!({"dofs": [i, i + 1], "stiffness": ks[i + 1], "damping": c}));
    }
    springs.push(json!({"dofs": [n - 1], "stiffness": ks[n], "damping": c}));
    json!({"masses": masses, "springs": springs})
}

pub(crate) fn freqs(r: &Value) -> Vec<f64> {
    r["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["natural_frequency"]["rad_s"].as_f64().unwrap())
        .collect()
}

fn rk4(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
    x0: &[f64],
    v0: &[f64],
    t: f64,
    steps: usize,
) -> Vec<f64> {
    let minv = m.clone().try_inverse().unwrap();
    let (mut x, mut v) = (
        DVector::from_column_slice(x0),
        DVector::from_column_slice(v0),
    );
    let h = t / steps as f64;
    let acc = |x: &DVector<f64>, v: &DVector<f64>| -&minv * (c * v + k * x);
    for _ in 0..steps {
        let (k1x, k1v) = (v.clone(), acc(&x, &v));
        let (k2x, k2v) = (
            &v + &k1v * (h / 2.0),
            acc(&(&x + &k1x * (h / 2.0)), &(&v + &k1v * (h / 2.0))),
        );
        let (k3x, k3v) = (
            &v + &k2v * (h / 2.0),
            acc(&(&x + &k2x * (h / 2.0)), &(&v + &k2v * (h / 2.0))),
        );
        let (k4x, k4v) = (&v + &k3v * h, acc(&(&x + &k3x * h), &(&v + &k3v * h)));
        x += (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
        v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
    }
    x.iter().copied().collect()
}

#[tokio::test]
async fn free_responses_match_rk4() {
    let app = spawn_app().await;
    // unequal masses, damped, dense matrices
    let m = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.5]);
    let k = DMatrix::from_row_slice(3, 3, &[3.0, -1.0, 0.0, -1.0, 3.0, -2.0, 0.0, -2.0, 2.0]);
    let c = DMatrix::from_row_slice(3, 3, &[0.2, -0.1, 0.0, -0.1, 0.1, 0.0, 0.0, 0.0, 0.0]);
    // a damped case with a repeated eigenvalue: two identical uncoupled oscillators
    let m2 = DMatrix::identity(2, 2);
    let k2 = DMatrix::identity(2, 2) * 4.0;
    let c2 = DMatrix::identity(2, 2) * 4.0; // critically damped and repeated: defective state matrix
    let rows = |a: &DMatrix<f64>| {
        (0..a.nrows())
            .map(|i| a.row(i).iter().copied().collect::<Vec<_>>())
            .collect::<Vec<_>>()
    };
    for (m, k, c, x0, v0) in [
        (&m, &k, &c, vec![0.1, -0.2, 0.3], vec![0.0, 0.4, 0.0]),
        (&m2, &k2, &c2, vec![1.0, -0.5], vec![0.3, 0.0]),
    ] {
        let body = json!({"model": {"mass": rows(m), "stiffness": rows(k), "damping": rows(c)},
            "initial": {"displacement": x0, "velocity": v0}, "time": {"start": 0, "end": 8, "samples": 401}});
        let r = app.post("/v1/mdof/free-response", &body).await.expect(200);
        let t = floats(&r["time_s"]);
        let x: Vec<Vec<f64>> = r["displacement"]
            .as_array()
            .unwrap()
            .iter()
            .map(floats)
            .collect();
        for i in [0, 100, 257, 400] {
            let want = rk4(m, c, k, &x0, &v0, t[i], 16_000);
            for d in 0..x.len() {
                close(&format!("x{d}({})", t[i]), x[d][i], want[d], 1e-9);
            }
        }
    }
    // a rigid-body drift: x = a + b t for a free-free pair
    let body = json!({"model": {"masses": [1.0, 2.0], "springs": [{"dofs": [0, 1], "stiffness": 5.0}]},
        "initial": {"displacement": [0.5, 0.5], "velocity": [0.2, 0.2]}, "time": {"values": [0.0, 3.0, 10.0]}});
    let r = app.post("/v1/mdof/free-response", &body).await.expect(200);
    for (i, t) in [0.0, 3.0, 10.0].into_iter().enumerate() {
        for d in 0..2 {
            close(
                "a + bt",
                floats(&r["displacement"][d])[i],
                0.5 + 0.2 * t,
                1e-12,
            );
        }
    }
}

#[tokio::test]
async fn forced_response_matches_a_direct_solve_and_antiresonance() {
    let app = spawn_app().await;
    // two-mass chain with dashpots: solve (K − ω²M + iωC)X = F by hand (Cramer)
    let (k, m, c, w) = (2.0, 1.5, 0.1, 0.9);
    let body = json!({"model": chain(&[m, m], &[k, k, k], c), "force": {"amplitude": [1.0, 0.5], "phase_rad": [0.0, 0.3]},
        "frequency": {"rad_s": w}, "time": {"values": [0.0, 1.0]}});
    let r = app
        .post("/v1/mdof/forced-response", &body)
        .await
        .expect(200);
    use nalgebra::Complex;
    let d11 = Complex::new(2.0 * k - w * w * m, 2.0 * w * c);
    let d12 = Complex::new(-k, -w * c);
    let f1 = Complex::from_polar(1.0, 0.0);
    let f2 = Complex::from_polar(0.5, 0.3);
    let det = d11 * d11 - d12 * d12;
    let x1 = (f1 * d11 - d12 * f2) / det;
    let x2 = (d11 * f2 - d12 * f1) / det;
    for (j, x) in [x1, x2].into_iter().enumerate() {
        close(
            "|X|",
            r["dofs"][j]["amplitude"].as_f64().unwrap(),
            x.norm(),
            1e-13,
        );
        close(
            "φ",
            r["dofs"][j]["phase_rad"].as_f64().unwrap(),
            x.im.atan2(x.re),
            1e-13,
        );
        let series = floats(&r["displacement_series"][j]);
        close("x(1)", series[1], x.norm() * (w + x.arg()).cos(), 1e-13);
    }
    // 5.6.4: undamped, force on mass 1: X₁ = 0 at √(2k/m); resonance at √(k/m) is a 422 naming it
    let undamped = chain(&[m, m], &[k, k, k], 0.0);
    let r = app
        .post("/v1/mdof/forced-response", &json!({"model": undamped, "force": {"amplitude": [1, 0]}, "frequency": {"rad_s": (2.0 * k / m).sqrt()}}))
        .await
        .expect(200);
    assert!(r["dofs"][0]["amplitude"].as_f64().unwrap() < 1e-14, "{r}");
    let p = app
        .post("/v1/mdof/forced-response", &json!({"model": undamped, "force": {"amplitude": [1, 0]}, "frequency": {"rad_s": (k / m).sqrt()}}))
        .await
        .expect_problem(422, Some("/frequency"));
    assert!(
        p["detail"].as_str().unwrap().contains("natural frequency"),
        "{p}"
    );
}

#[tokio::test]
async fn sweeps_agree_with_pointwise_forced_responses() {
    let app = spawn_app().await;
    let classical = {
        let mut m = chain(&[1.0, 2.0, 1.5], &[1.0, 2.0, 1.0, 3.0], 0.0);
        m["rayleigh"] = json!({"alpha": 0.01, "beta": 0.02});
        m
    };
    let mut one_dashpot = chain(&[1.0, 2.0, 1.5], &[1.0, 2.0, 1.0, 3.0], 0.0);
    one_dashpot["springs"][0]["damping"] = json!(0.3); // non-classical, rank 1
    let mut general = one_dashpot.clone();
    general["springs"][2]["damping"] = json!(0.2);
    general["springs"][3]["damping"] = json!(0.1);
    for (model, method) in [
        (classical, "modal superposition"),
        (one_dashpot, "modal coordinates with low-rank damping"),
        (general, "state-space eigendecomposition"),
    ] {
        let force = json!({"amplitude": [1.0, 0.0, 0.5], "phase_rad": [0.0, 0.0, 1.0]});
        let grid = [0.3, 0.77, 1.4, 2.2];
        let s = app
            .post("/v1/mdof/sweep", &json!({"model": model, "force": force, "frequencies": {"unit": "rad_s", "values": grid}, "outputs": [2, 0]}))
            .await
            .expect(200);
        assert_eq!(s["method"], method);
        assert_eq!(s["responses"][0]["dof"], 2);
        for (i, w) in grid.into_iter().enumerate() {
            let f = app
                .post(
                    "/v1/mdof/forced-response",
                    &json!({"model": model, "force": force, "frequency": {"rad_s": w}}),
                )
                .await
                .expect(200);
            for (o, dof) in [(0, 2), (1, 0)] {
                close(
                    "amplitude",
                    floats(&s["responses"][o]["amplitude"])[i],
                    f["dofs"][dof]["amplitude"].as_f64().unwrap(),
                    1e-10,
                );
                close(
                    "phase",
                    floats(&s["responses"][o]["phase_rad"])[i],
                    f["dofs"][dof]["phase_rad"].as_f64().unwrap(),
                    1e-9,
                );
            }
        }
    }
}

#[tokio::test]
async fn sweep_finds_resonances_and_the_antiresonance_of_5_6_4() {
    let app = spawn_app().await;
    let (k, m) = (1.0, 1.0);
    let body = json!({"model": chain(&[m, m], &[k, k, k], 0.0), "force": {"amplitude": [1.0, 0.0]},
        "frequencies": {"unit": "rad_s", "start": 0.5, "end": 2.0, "points": 151}});
    let s = app.post("/v1/mdof/sweep", &body).await.expect(200);
    let at = |list: &Value, dof: u64| -> Vec<f64> {
        list.as_array()
            .unwrap()
            .iter()
            .filter(|e| e["dof"] == dof)
            .map(|e| e["frequency"]["rad_s"].as_f64().unwrap())
            .collect()
    };
    let res = at(&s["resonances"], 0);
    close("ω1", res[0], 1.0, 1e-14);
    close("ω2", res[1], 3f64.sqrt(), 1e-14);
    let anti = at(&s["antiresonances"], 0);
    assert_eq!(anti.len(), 1, "{s}");
    close("anti-resonance √(2k/m)", anti[0], 2f64.sqrt(), 1e-13);
    // without the search: the same curves, no extrema
    let mut curves_only = body.clone();
    curves_only["extrema"] = json!(false);
    let c = app.post("/v1/mdof/sweep", &curves_only).await.expect(200);
    assert_eq!(c["responses"], s["responses"], "{c}");
    assert!(
        c["resonances"].is_null() && c["antiresonances"].is_null(),
        "{c}"
    );
    // the grid point at ω = 1 is singular: null, not a number
    let amp = s["responses"][0]["amplitude"].as_array().unwrap();
    assert!(amp[50].is_null(), "{}", amp[50]);
    let svg = app
        .post_with("/v1/mdof/sweep", &body, &[("accept", "image/svg+xml")])
        .await;
    assert!(
        svg.text.starts_with("<svg") && svg.text.contains("DOF 0"),
        "{svg}"
    );
    let csv = app
        .post_with("/v1/mdof/sweep", &body, &[("accept", "text/csv")])
        .await;
    assert!(
        csv.text
            .starts_with("frequency_hz,frequency_rad_s,amplitude_dof0,phase_rad_dof0"),
        "{csv}"
    );
    assert_eq!(csv.text.lines().count(), 152);
}

#[tokio::test]
async fn extrema_on_rounding_noise_are_marked_and_warned_of() {
    let app = spawn_app().await;
    // 60 masses with a dashpot beside every spring, driven at DOF 0: the
    // far end responds at ~1e-16 of the near end
    let n = 60;
    let mut amplitude = vec![0.0; n];
    amplitude[0] = 1.0;
    let body = json!({"model": chain(&vec![1.0; n], &vec![1.0; n + 1], 0.1),
        "force": {"amplitude": amplitude},
        "frequencies": {"unit": "rad_s", "start": 0.02, "end": 2.1, "points": 300}});
    let s = app.post("/v1/mdof/sweep", &body).await.expect(200);
    let all: Vec<&Value> = s["resonances"]
        .as_array()
        .unwrap()
        .iter()
        .chain(s["antiresonances"].as_array().unwrap())
        .collect();
    let noisy: Vec<u64> = all
        .iter()
        .filter(|e| e["rounding_noise"] == true)
        .map(|e| e["dof"].as_u64().unwrap())
        .collect();
    assert!(!noisy.is_empty(), "{}", s["warnings"]);
    // only far DOFs, and none of the driven one
    assert!(noisy.iter().all(|&d| d > 10), "{noisy:?}");
    let warning = s["warnings"][0].as_str().unwrap();
    assert!(
        warning.starts_with(&format!("{} of the {} ", noisy.len(), all.len())),
        "{warning}"
    );
    // 5.6.4's two masses: nothing to warn of
    let body = json!({"model": chain(&[1.0, 1.0], &[1.0; 3], 0.0), "force": {"amplitude": [1.0, 0.0]},
        "frequencies": {"unit": "rad_s", "start": 0.5, "end": 2.0, "points": 151}});
    let s = app.post("/v1/mdof/sweep", &body).await.expect(200);
    assert_eq!(s["warnings"], json!([]), "{s}");
    assert_eq!(s["antiresonances"][0]["rounding_noise"], false, "{s}");
}

#[tokio::test]
async fn model_errors_point_at_the_entry() {
    let app = spawn_app().await;
    let ok_k = json!([[2, -1], [-1, 2]]);
    let cases = [
        (
            json!({"mass": [[1, 0], [0, 1]], "stiffness": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}),
            "/model/stiffness",
        ),
        (
            json!({"mass": [[1, 0], [0]], "stiffness": ok_k}),
            "/model/mass/1",
        ),
        (
            json!({"mass": [[1, 0], [0, 1e13]], "stiffness": ok_k}),
            "/model/mass/1/1",
        ),
        (
            json!({"mass": [[1, 0], [0, 0]], "stiffness": ok_k}),
            "/model/mass/1",
        ),
        (
            json!({"mass": [[1, 1], [1, 1]], "stiffness": ok_k}),
            "/model/mass",
        ),
        (json!({"masses": [1, -2], "springs": []}), "/model/masses/1"),
        (
            json!({"masses": [1, 2], "springs": [{"dofs": [0, 2], "stiffness": 1}]}),
            "/model/springs/0/dofs/1",
        ),
        (
            json!({"masses": [1, 2], "springs": [{"dofs": [1, 1], "stiffness": 1}]}),
            "/model/springs/0/dofs",
        ),
        (
            json!({"masses": vec![1.0; 2001], "springs": []}),
            "/model/masses",
        ),
        (
            json!({"masses": [1, 2], "springs": [], "mass": [[1]]}),
            "/model/mass",
        ),
        (
            json!({"masses": [1, 2], "springs": [], "modal_damping": [0.1]}),
            "/model/modal_damping",
        ),
    ];
    for (model, pointer) in cases {
        app.post("/v1/modal", &json!({"model": model}))
            .await
            .expect_problem(422, Some(pointer));
    }
    app.post(
        "/v1/modal",
        &json!({"model": {"masses": [1], "springs": []}, "modes": 2}),
    )
    .await
    .expect_problem(422, Some("/modes"));
    let m = chain(&[1.0, 1.0], &[1.0, 1.0, 1.0], 0.0);
    app.post(
        "/v1/mdof/forced-response",
        &json!({"model": m, "force": {"amplitude": [1]}, "frequency": {"hz": 1}}),
    )
    .await
    .expect_problem(422, Some("/force/amplitude"));
    app.post(
        "/v1/mdof/sweep",
        &json!({"model": m, "force": {"amplitude": [1, 0]}, "outputs": [5],
        "frequencies": {"unit": "hz", "values": [1]}}),
    )
    .await
    .expect_problem(422, Some("/outputs/0"));
}

/// `base` with the fields of `extra` added.
fn with(base: &Value, extra: Value) -> Value {
    let mut b = base.clone();
    b.as_object_mut()
        .unwrap()
        .extend(extra.as_object().unwrap().clone());
    b
}

/// Asking for less: a modal answer without shapes, a free response of
/// chosen DOFs and series, equal to the same entries of the full answer.
#[tokio::test]
async fn answers_carry_only_what_is_asked() {
    let app = spawn_app().await;
    let model = chain(&[1.0, 2.0, 1.5], &[100.0, 80.0, 60.0, 50.0], 0.3);
    let full = app
        .post("/v1/modal", &json!({"model": model}))
        .await
        .expect(200);
    let lean = app
        .post("/v1/modal", &json!({"model": model, "shapes": false}))
        .await
        .expect(200);
    assert_eq!(freqs(&lean), freqs(&full));
    for key in ["modes", "damped_modes"] {
        for (l, f) in lean[key]
            .as_array()
            .unwrap()
            .iter()
            .zip(full[key].as_array().unwrap())
        {
            assert!(
                l.get("shape").is_none() && f.get("shape").is_some(),
                "{key}: {l}"
            );
            let mut f = f.clone();
            f.as_object_mut().unwrap().remove("shape");
            assert_eq!(l, &f, "{key}: the rest is unchanged");
        }
    }
    // free response: DOFs 2 and 0, displacement only
    let free = json!({"model": model, "initial": {"displacement": [0.1, 0.0, -0.1]},
        "time": {"start": 0, "end": 2, "samples": 21}});
    let body = |extra: Value| with(&free, extra);
    let all = app
        .post("/v1/mdof/free-response", &body(json!({})))
        .await
        .expect(200);
    assert_eq!(all["dofs"], json!([0, 1, 2]));
    let some = app
        .post(
            "/v1/mdof/free-response",
            &body(json!({"outputs": [2, 0], "quantities": ["displacement"]})),
        )
        .await
        .expect(200);
    assert_eq!(some["dofs"], json!([2, 0]));
    assert!(some.get("velocity").is_none(), "{some}");
    assert_eq!(some["displacement"][0], all["displacement"][2]);
    assert_eq!(some["displacement"][1], all["displacement"][0]);
    app.post("/v1/mdof/free-response", &body(json!({"quantities": []})))
        .await
        .expect_problem(422, Some("/quantities"));
    let p = app
        .post("/v1/mdof/free-response", &body(json!({"outputs": [3]})))
        .await
        .expect_problem(422, Some("/outputs/0"));
    assert_eq!(p["type"], "urn:vibration-service:problem:indices", "{p}");
    // forced response: DOF 1 alone, amplitude, phase, complex value, series
    let base = json!({"model": model, "force": {"amplitude": [1, 0, 0]},
        "frequency": {"rad_s": 5}, "time": {"start": 0, "end": 1, "samples": 11}});
    let forced = |extra: Value| with(&base, extra);
    let all = app
        .post("/v1/mdof/forced-response", &forced(json!({})))
        .await
        .expect(200);
    let one = app
        .post("/v1/mdof/forced-response", &forced(json!({"outputs": [1]})))
        .await
        .expect(200);
    assert_eq!(one["dofs"].as_array().unwrap().len(), 1, "{one}");
    assert_eq!(one["dofs"][0], all["dofs"][1]);
    assert_eq!(one["dofs"][0]["dof"], 1);
    assert_eq!(one["displacement"]["re"][0], all["displacement"]["re"][1]);
    assert_eq!(one["displacement_series"][0], all["displacement_series"][1]);
}
