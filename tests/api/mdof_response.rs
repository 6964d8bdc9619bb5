//! `POST /v1/mdof/response` against independent truths: for classical
//! (Rayleigh) damping the modal sum of `/v1/sdof/response` answers, one per
//! mode of `/v1/modal`; for a lone dashpot (non-classical) direct RK4
//! integration of the state form; then the 422s naming their fields.

use nalgebra::{DMatrix, DVector};
use serde_json::{Value, json};

use crate::helpers::{floats, spawn_app};

/// A 3-mass chain fixed at one end, masses 1, 2, 1.5, springs 100, 80, 60.
fn chain(damping: Value) -> Value {
    let mut model = json!({
        "masses": [1.0, 2.0, 1.5],
        "springs": [
            {"dofs": [0], "stiffness": 100.0},
            {"dofs": [0, 1], "stiffness": 80.0},
            {"dofs": [1, 2], "stiffness": 60.0}
        ]
    });
    if let Value::Object(extra) = damping {
        model.as_object_mut().unwrap().extend(extra);
    }
    model
}

fn near(what: &str, got: f64, want: f64, scale: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol * scale,
        "{what}: got {got}, expected {want} (tolerance {tol} of {scale})"
    );
}

#[tokio::test]
async fn rayleigh_damping_is_the_sum_of_its_modes_sdof_responses() {
    let app = spawn_app().await;
    let (alpha, beta) = (0.3, 0.002);
    let model = chain(json!({"rayleigh": {"alpha": alpha, "beta": beta}}));
    let p = [0.0, 1.0, -0.5];
    let load = json!({"kind": "haversine", "amplitude": 40.0, "duration_s": 0.15, "start_s": 0.05});
    let time = json!({"start": 0.0, "end": 2.0, "samples": 81});
    let r = app
        .post(
            "/v1/mdof/response",
            &json!({"model": model, "load": load, "distribution": p, "time": time}),
        )
        .await
        .expect(200);
    let modes = app
        .post("/v1/modal", &json!({"model": chain(json!({}))}))
        .await
        .expect(200);
    let mut want = vec![vec![0.0; 81]; 3];
    for mode in modes["modes"].as_array().unwrap() {
        let w = mode["natural_frequency"]["rad_s"].as_f64().unwrap();
        let phi = floats(&mode["shape"]);
        let zeta = alpha / (2.0 * w) + beta * w / 2.0;
        let gain: f64 = phi.iter().zip(&p).map(|(a, b)| a * b).sum();
        let mut modal_load = load.clone();
        modal_load["amplitude"] = json!(40.0 * gain);
        let q = app
            .post(
                "/v1/sdof/response",
                &json!({"system": {"mass": 1.0, "stiffness": w * w, "damping": 2.0 * zeta * w},
                        "load": modal_load, "time": time}),
            )
            .await
            .expect(200);
        for (i, qi) in floats(&q["displacement"]).iter().enumerate() {
            for (j, row) in want.iter_mut().enumerate() {
                row[i] += phi[j] * qi;
            }
        }
    }
    for (j, row) in want.iter().enumerate() {
        let got = floats(&r["displacement"][j]);
        let scale = row.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        for i in 0..81 {
            near(&format!("DOF {j} sample {i}"), got[i], row[i], scale, 1e-9);
        }
    }
    // on the ground: the spring of DOF 0 and C = αM + βK's share, 1ᵀC ẋ =
    // α Σ mⱼ ẋⱼ + β (1ᵀK) ẋ with 1ᵀK = [100, 0, 0]
    let f = floats(&r["transmitted_force"]);
    let (x0, v) = (
        floats(&r["displacement"][0]),
        [0, 1, 2].map(|j| floats(&r["velocity"][j])),
    );
    let scale = f.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    for i in 0..81 {
        let momentum = v[0][i] + 2.0 * v[1][i] + 1.5 * v[2][i];
        let want = 100.0 * x0[i] + alpha * momentum + beta * 100.0 * v[0][i];
        near(
            &format!("force on the ground at sample {i}"),
            f[i],
            want,
            scale,
            1e-9,
        );
    }
    assert_eq!(
        r["peak_transmitted_force"]["abs_max"].as_f64().unwrap(),
        scale,
        "{r}"
    );
}

#[tokio::test]
async fn a_lone_dashpot_under_base_acceleration_agrees_with_rk4() {
    let app = spawn_app().await;
    let mut model = chain(json!({}));
    model["springs"][1]["damping"] = json!(3.0);
    let pulse = |t: f64| {
        if (0.0..=0.2).contains(&t) {
            5.0 * (std::f64::consts::PI * t / 0.2).sin()
        } else {
            0.0
        }
    };
    let r = app
        .post(
            "/v1/mdof/response",
            &json!({"model": model, "input": "base_acceleration", "outputs": [2, 0],
                    "load": {"kind": "half_sine", "amplitude": 5.0, "duration_s": 0.2},
                    "time": {"start": 0.0, "end": 1.0, "samples": 11}}),
        )
        .await
        .expect(200);
    assert_eq!(r["dofs"], json!([2, 0]), "{r}");
    // each series' extreme samples, with their instants
    let t = floats(&r["time_s"]);
    for (series, peaks) in [
        ("velocity", "peak_velocity"),
        ("acceleration", "peak_acceleration"),
        ("absolute_acceleration", "peak_absolute_acceleration"),
    ] {
        for k in 0..2 {
            let x = floats(&r[series][k]);
            let (i, &max) = x
                .iter()
                .enumerate()
                .fold((0, &f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
            let (j, &min) = x
                .iter()
                .enumerate()
                .fold((0, &f64::MAX), |a, b| if b.1 < a.1 { b } else { a });
            let p = &r[peaks][k];
            assert_eq!(p["max"].as_f64().unwrap(), max, "{peaks} {k}: {p}");
            assert_eq!(p["max_time_s"].as_f64().unwrap(), t[i], "{peaks} {k}: {p}");
            assert_eq!(p["min"].as_f64().unwrap(), min, "{peaks} {k}: {p}");
            assert_eq!(p["min_time_s"].as_f64().unwrap(), t[j], "{peaks} {k}: {p}");
        }
    }
    // the state form, written out: M z̈ + C ż + K z = −M 1 a(t)
    let m = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 2.0, 1.5]));
    let k = DMatrix::from_row_slice(
        3,
        3,
        &[180.0, -80.0, 0.0, -80.0, 140.0, -60.0, 0.0, -60.0, 60.0],
    );
    let c = DMatrix::from_row_slice(3, 3, &[3.0, -3.0, 0.0, -3.0, 3.0, 0.0, 0.0, 0.0, 0.0]);
    let m_inv = m.try_inverse().unwrap();
    let f = |t: f64, y: &DVector<f64>| {
        let (z, v) = (y.rows(0, 3).into_owned(), y.rows(3, 3).into_owned());
        let a = -&m_inv * (&k * &z + &c * &v) - DVector::from_element(3, pulse(t));
        let mut d = DVector::zeros(6);
        d.rows_mut(0, 3).copy_from(&v);
        d.rows_mut(3, 3).copy_from(&a);
        d
    };
    let mut y = DVector::zeros(6);
    let h = 1e-5;
    let z2 = floats(&r["displacement"][0]);
    let a2 = floats(&r["absolute_acceleration"][0]);
    let acc2 = floats(&r["acceleration"][0]);
    let scale = z2.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    for i in 1..11 {
        for s in 0..10_000 {
            let t = (i - 1) as f64 * 0.1 + s as f64 * h;
            let k1 = f(t, &y);
            let k2 = f(t + h / 2.0, &(&y + &k1 * (h / 2.0)));
            let k3 = f(t + h / 2.0, &(&y + &k2 * (h / 2.0)));
            let k4 = f(t + h, &(&y + &k3 * h));
            y += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        near(&format!("z₂ at sample {i}"), z2[i], y[2], scale, 1e-8);
        // the dashpot is inside the chain: only the ground spring pushes
        let f = r["transmitted_force"][i].as_f64().unwrap();
        near("force on the support", f, 100.0 * y[0], 100.0 * scale, 1e-8);
        let t = i as f64 * 0.1;
        near(
            "absolute = relative + a",
            a2[i],
            acc2[i] + pulse(t),
            1.0,
            1e-12,
        );
    }
}

/// The complex displacement of every DOF under the unit force `p` at ω, by
/// `/v1/mdof/forced-response` (a dense solve of the dynamic stiffness).
async fn receptance(
    app: &crate::helpers::TestApp,
    model: &Value,
    p: &[f64],
    w: f64,
) -> Vec<(f64, f64)> {
    let r = app
        .post(
            "/v1/mdof/forced-response",
            &json!({"model": model, "force": {"amplitude": p}, "frequency": {"rad_s": w}}),
        )
        .await
        .expect(200);
    let (re, im) = (
        floats(&r["displacement"]["re"]),
        floats(&r["displacement"]["im"]),
    );
    re.into_iter().zip(im).collect()
}

#[tokio::test]
async fn a_periodic_force_is_the_sum_of_forced_response_answers() {
    let app = spawn_app().await;
    // a lone dashpot: non-classical damping
    let mut model = chain(json!({}));
    model["springs"][1]["damping"] = json!(3.0);
    let p = [0.0, 1.0, 0.5];
    let (fundamental, mean) = (5.0, 4.0); // rad/s, N
    let terms = [(1u32, 10.0, 0.0), (2, 0.0, -6.0), (5, 3.0, 2.0)]; // n, aₙ, bₙ
    let r = app
        .post(
            "/v1/mdof/response",
            &json!({"model": model, "distribution": p, "outputs": [2, 0],
                    "load": {"kind": "periodic", "fundamental": {"rad_s": fundamental}, "mean": mean,
                             "terms": terms.iter().map(|&(n, a, b)| json!({"harmonic": n, "cosine": a, "sine": b})).collect::<Vec<_>>()},
                    "time": {"start": 0.0, "end": 3.0, "samples": 61}}),
        )
        .await
        .expect(200);
    assert!(
        r["method"].as_str().unwrap().starts_with("steady state"),
        "{r}"
    );
    let t = floats(&r["time_s"]);
    // the mean: K x = p f̄, K of the chain written out
    let k = DMatrix::from_row_slice(
        3,
        3,
        &[180.0, -80.0, 0.0, -80.0, 140.0, -60.0, 0.0, -60.0, 60.0],
    );
    let static_x = k
        .lu()
        .solve(&(DVector::from_column_slice(&p) * mean))
        .unwrap();
    let mut want_x = vec![vec![0.0; t.len()]; 3];
    let mut want_v = vec![vec![0.0; t.len()]; 3];
    for (j, row) in want_x.iter_mut().enumerate() {
        row.iter_mut().for_each(|x| *x = static_x[j]);
    }
    for (n, a, b) in terms {
        let w = n as f64 * fundamental;
        let h = receptance(&app, &model, &p, w).await;
        for (i, &ti) in t.iter().enumerate() {
            // aₙ cos wt + bₙ sin wt = Re((aₙ − i bₙ) e^{iwt})
            let (c, s) = ((w * ti).cos(), (w * ti).sin());
            let (lr, li) = (a * c + b * s, a * s - b * c); // (aₙ − i bₙ) e^{iwt}
            for j in 0..3 {
                let (hr, hi) = h[j];
                want_x[j][i] += hr * lr - hi * li;
                want_v[j][i] -= w * (hr * li + hi * lr);
            }
        }
    }
    for (k, &j) in [2usize, 0].iter().enumerate() {
        let (x, v) = (floats(&r["displacement"][k]), floats(&r["velocity"][k]));
        let sx = want_x[j].iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        let sv = want_v[j].iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        for i in 0..t.len() {
            near(
                &format!("x of DOF {j} at {} s", t[i]),
                x[i],
                want_x[j][i],
                sx,
                1e-10,
            );
            near(
                &format!("v of DOF {j} at {} s", t[i]),
                v[i],
                want_v[j][i],
                sv,
                1e-10,
            );
        }
    }
    // the support holds only the 100 N/m spring of DOF 0 (no dashpot)
    let force = floats(&r["transmitted_force"]);
    let scale = 100.0 * want_x[0].iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    for i in 0..t.len() {
        near(
            &format!("force on the support at {} s", t[i]),
            force[i],
            100.0 * want_x[0][i],
            scale,
            1e-10,
        );
    }
}

#[tokio::test]
async fn a_periodic_base_acceleration_has_relative_and_absolute_motion() {
    let app = spawn_app().await;
    let model = chain(json!({"rayleigh": {"alpha": 0.2, "beta": 0.001}}));
    let w = 7.0;
    let r = app
        .post(
            "/v1/mdof/response",
            &json!({"model": model, "input": "base_acceleration",
                    "load": {"kind": "periodic", "fundamental": {"rad_s": w}, "terms": [{"harmonic": 1, "sine": 2.0}]},
                    "time": {"start": 0.0, "end": 1.0, "samples": 21}}),
        )
        .await
        .expect(200);
    // M z̈ + C ż + K z = −M 1 a: the force −mⱼ a on DOF j
    let h = receptance(&app, &model, &[1.0, 2.0, 1.5], w).await;
    let t = floats(&r["time_s"]);
    for j in 0..3 {
        let (z, abs, rel) = (
            floats(&r["displacement"][j]),
            floats(&r["absolute_acceleration"][j]),
            floats(&r["acceleration"][j]),
        );
        let (hr, hi) = h[j];
        for i in 0..t.len() {
            // a = 2 sin wt = Re(−2i e^{iwt}), b = −M 1: z = Re(2i H e^{iwt})
            let (c, s) = ((w * t[i]).cos(), (w * t[i]).sin());
            let want = -2.0 * hi * c - 2.0 * hr * s;
            near(
                &format!("z of DOF {j} at {} s", t[i]),
                z[i],
                want,
                hr.hypot(hi) * 2.0,
                1e-10,
            );
            near("ẍ = z̈ + a", abs[i], rel[i] + 2.0 * s, 1.0, 1e-12);
        }
    }
    // Newton for the whole model: the support's force is −Σ mⱼ ẍⱼ
    let force = floats(&r["transmitted_force"]);
    let abs: Vec<Vec<f64>> = (0..3)
        .map(|j| floats(&r["absolute_acceleration"][j]))
        .collect();
    for i in 0..t.len() {
        let want = -(abs[0][i] + 2.0 * abs[1][i] + 1.5 * abs[2][i]);
        near(
            &format!("force on the support at {} s", t[i]),
            force[i],
            want,
            4.5 * 2.0,
            1e-10,
        );
    }
}

#[tokio::test]
async fn forces_per_dof_are_the_sum_of_each_record_alone() {
    let app = spawn_app().await;
    // a lone dashpot (the state form); uneven instants
    let mut model = chain(json!({}));
    model["springs"][1]["damping"] = json!(3.0);
    let t: Vec<f64> = (0..60)
        .map(|k| 0.01 * k as f64 + 0.002 * (k % 3) as f64)
        .collect();
    let f2: Vec<f64> = t.iter().map(|t| 30.0 * (9.0 * t).sin()).collect();
    let f0: Vec<f64> = t
        .iter()
        .map(|t| if *t < 0.2 { 50.0 * t } else { 0.0 })
        .collect();
    let time = json!({"values": [0.05, 0.3, 0.31, 0.55]});
    let both = app
        .post(
            "/v1/mdof/response",
            &json!({"model": model, "forces": {"time_s": t, "dofs": [2, 0], "values": [f2, f0]},
                    "time": time}),
        )
        .await
        .expect(200);
    assert!(both["load"].is_null(), "{both}");
    let mut want = vec![vec![0.0; 4]; 3];
    for (dof, values) in [(2, &f2), (0, &f0)] {
        let mut p = [0.0; 3];
        p[dof] = 1.0;
        let alone = app
            .post(
                "/v1/mdof/response",
                &json!({"model": model, "distribution": p, "time": time,
                        "load": {"kind": "record", "time_s": t, "values": values}}),
            )
            .await
            .expect(200);
        for (j, row) in want.iter_mut().enumerate() {
            for (w, x) in row.iter_mut().zip(floats(&alone["displacement"][j])) {
                *w += x;
            }
        }
    }
    for (j, row) in want.iter().enumerate() {
        let got = floats(&both["displacement"][j]);
        let scale = row.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        for i in 0..4 {
            near(&format!("DOF {j} sample {i}"), got[i], row[i], scale, 1e-12);
        }
    }
}

#[tokio::test]
async fn bad_requests_name_their_fields() {
    let app = spawn_app().await;
    let step = json!({"kind": "step", "amplitude": 1.0});
    let time = json!({"start": 0.0, "end": 1.0, "samples": 3});
    let cases = [
        (
            json!({"model": chain(json!({})), "load": step, "time": time}),
            "/distribution",
            "load",
        ),
        (
            json!({"model": chain(json!({})), "load": step, "time": time, "distribution": [1.0, 2.0]}),
            "/distribution",
            "sizes",
        ),
        (
            json!({"model": chain(json!({})), "distribution": [1.0, 0.0, 0.0], "time": time,
                   "initial": {"displacement": [0.0, 0.1, 0.0]},
                   "load": {"kind": "periodic", "fundamental": {"hz": 1.0}, "terms": [{"harmonic": 1, "sine": 1.0}]}}),
            "/initial",
            "load",
        ),
        (
            // free-free: the mean force drives the rigid-body mode
            json!({"model": {"masses": [1.0, 2.0], "springs": [{"dofs": [0, 1], "stiffness": 50.0}]},
                   "distribution": [1.0, 0.0], "time": time,
                   "load": {"kind": "periodic", "fundamental": {"hz": 1.0}, "mean": 2.0, "terms": [{"harmonic": 1, "sine": 1.0}]}}),
            "/load/mean",
            "domain",
        ),
        (
            // undamped, driven at its first natural frequency exactly
            json!({"model": {"masses": [1.0], "springs": [{"dofs": [0], "stiffness": 4.0}]},
                   "distribution": [1.0], "time": time,
                   "load": {"kind": "periodic", "fundamental": {"rad_s": 1.0}, "terms": [{"harmonic": 2, "sine": 1.0}]}}),
            "/load/fundamental",
            "undamped-resonance",
        ),
        (
            json!({"model": chain(json!({})), "distribution": [1.0, 0.0, 0.0],
                   "time": {"start": 0.0, "end": 1.0, "samples": 100_000},
                   "load": {"kind": "periodic", "fundamental": {"hz": 1.0},
                            "terms": (1..=400).map(|n| json!({"harmonic": n, "sine": 1.0})).collect::<Vec<_>>()}}),
            "/load/terms",
            "cost",
        ),
        (
            json!({"model": chain(json!({})), "input": "base_acceleration", "load": step}),
            "/time",
            "load",
        ),
        (
            json!({"model": chain(json!({})), "input": "base_acceleration", "load": step, "time": time,
                   "outputs": [3]}),
            "/outputs/0",
            "indices",
        ),
    ];
    let forces = |extra: Value| {
        let mut body = json!({"model": chain(json!({})), "time": time,
                              "forces": {"sample_rate": {"hz": 10.0}, "dofs": [0, 2], "values": [[0.0, 1.0], [1.0, 0.0]]}});
        if let Value::Object(extra) = extra {
            for (k, v) in extra {
                match k.as_str() {
                    "forces" => body["forces"]
                        .as_object_mut()
                        .unwrap()
                        .extend(v.as_object().unwrap().clone()),
                    _ => {
                        body[k] = v;
                    }
                }
            }
        }
        body
    };
    let more = [
        (
            json!({"model": chain(json!({})), "time": time}),
            "/load",
            "load",
        ),
        (forces(json!({"load": step})), "/load", "load"),
        (
            forces(json!({"input": "base_acceleration"})),
            "/input",
            "load",
        ),
        (
            forces(json!({"distribution": [1.0, 0.0, 0.0]})),
            "/distribution",
            "load",
        ),
        (
            forces(json!({"forces": {"dofs": [2, 2]}})),
            "/forces/dofs/1",
            "indices",
        ),
        (
            forces(json!({"forces": {"dofs": [0, 3]}})),
            "/forces/dofs/1",
            "indices",
        ),
        (
            forces(json!({"forces": {"dofs": [0]}})),
            "/forces/values",
            "sizes",
        ),
        (
            forces(json!({"forces": {"values": [[0.0, 1.0], [1.0, 0.0, 2.0]]}})),
            "/forces/values/1",
            "sizes",
        ),
        (
            forces(json!({"forces": {"time_s": [0.0, 0.1]}})),
            "/forces",
            "load",
        ),
        (
            forces(json!({"forces": {"dofs": [0, 1, 2], "values": vec![vec![0.0; 400_000]; 3]}})),
            "/forces/values",
            "cost",
        ),
    ];
    for (body, pointer, kind) in cases.into_iter().chain(more) {
        let a = app.post("/v1/mdof/response", &body).await;
        let p = a.expect_problem(422, Some(pointer));
        assert_eq!(
            p["type"],
            format!("urn:vibration-service:problem:{kind}"),
            "{body}: {a}"
        );
    }
}
