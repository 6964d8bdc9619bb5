//! `/v1/modal`: undamped and damped modes, dense and sparse paths, against
//! worked examples and independent truths.

use nalgebra::{DMatrix, DVector};
use serde_json::{Value, json};

use crate::helpers::{close, floats, spawn_app};
use crate::mdof::{chain, freqs};

#[tokio::test]
async fn two_equal_masses_of_5_2_3() {
    let app = spawn_app().await;
    let (k, m) = (3.0, 2.0);
    let r = app
        .post(
            "/v1/modal",
            &json!({"model": chain(&[m, m], &[k, k, k], 0.0), "normalization": "max"}),
        )
        .await
        .expect(200);
    let w = freqs(&r);
    close("ω1", w[0], (k / m).sqrt(), 1e-14);
    close("ω2", w[1], (3.0 * k / m).sqrt(), 1e-14);
    assert_eq!(floats(&r["modes"][0]["shape"]), vec![1.0, 1.0]);
    let s2 = floats(&r["modes"][1]["shape"]);
    close("shape 2", s2[0], 1.0, 1e-14);
    close("shape 2", s2[1], -1.0, 1e-14);
    assert_eq!(r["method"], "symmetric");
    assert!(r.get("damped_modes").is_none());
}

#[tokio::test]
async fn compute_frequencies_of_5_6_2_both_ways() {
    let app = spawn_app().await;
    // ERRATA 3: (k1, k2, k3) = (2, 1, 1) → 1.1756, 1.9021; (1, 2, 1) → 1, 2.236
    let r = app
        .post(
            "/v1/modal",
            &json!({"model": chain(&[1.0, 1.0], &[2.0, 1.0, 1.0], 0.0)}),
        )
        .await
        .expect(200);
    let w = freqs(&r);
    assert!(
        (w[0] - 1.1756).abs() < 1e-4 && (w[1] - 1.9021).abs() < 1e-4,
        "{w:?}"
    );
    let dense = json!({"mass": [[1, 0], [0, 1]], "stiffness": [[3, -2], [-2, 3]]});
    let r = app
        .post(
            "/v1/modal",
            &json!({"model": dense, "normalization": "unit"}),
        )
        .await
        .expect(200);
    let w = freqs(&r);
    close("ω1", w[0], 1.0, 1e-14);
    close("ω2", w[1], 5f64.sqrt(), 1e-14);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let s = floats(&r["modes"][1]["shape"]);
    close("X2", s[0], h, 1e-14);
    close("X2", s[1], -h, 1e-14);
}

#[tokio::test]
async fn linearized_double_pendulum_on_the_general_path() {
    let app = spawn_app().await;
    // 5.6.1 with m1 = m2 = 1, L1 = 1, L2 = 2 (non-symmetric M), g = 9.81
    let (g, l1, l2): (f64, f64, f64) = (9.81, 1.0, 2.0);
    let mass = [[2.0 * l1, l2], [l1, l2]];
    let stiffness = [[2.0 * g, 0.0], [0.0, g]];
    let r = app
        .post(
            "/v1/modal",
            &json!({"model": {"mass": mass, "stiffness": stiffness}}),
        )
        .await
        .expect(200);
    assert_eq!(r["method"], "general", "{r}");
    // independent truth: det(K − λM) = 0 is a quadratic in λ
    let (a, b, c) = (
        mass[0][0] * mass[1][1] - mass[0][1] * mass[1][0],
        -(stiffness[0][0] * mass[1][1] + stiffness[1][1] * mass[0][0]),
        stiffness[0][0] * stiffness[1][1],
    );
    let d = (b * b - 4.0 * a * c).sqrt();
    let want = [(-b - d) / (2.0 * a), (-b + d) / (2.0 * a)];
    for (i, m) in r["modes"].as_array().unwrap().iter().enumerate() {
        close("λ", m["eigenvalue"].as_f64().unwrap(), want[i], 1e-12);
    }
    // L1 = L2 = 1: ω² = g(2 ∓ √2)
    let r = app
        .post(
            "/v1/modal",
            &json!({"model": {"mass": [[2, 1], [1, 1]], "stiffness": [[2.0 * g, 0], [0, g]]}}),
        )
        .await
        .expect(200);
    let e: Vec<f64> = r["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["eigenvalue"].as_f64().unwrap())
        .collect();
    close("ω1²", e[0], g * (2.0 - 2f64.sqrt()), 1e-13);
    close("ω2²", e[1], g * (2.0 + 2f64.sqrt()), 1e-13);
}

fn matrix(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(floats).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

#[tokio::test]
async fn eigen_residuals_and_mass_orthogonality() {
    let app = spawn_app().await;
    // n = 320 takes LAPACK's dsygvd where the server loaded one
    for n in [30, 320] {
        dense_residuals(&app, n).await;
    }
    let _ = matrix(&json!([[1.0]]));
}

/// A dense, fully coupled SPD model of size n from a fixed recurrence:
/// ‖KΦ − MΦΛ‖ and ΦᵀMΦ = I from the returned modes.
async fn dense_residuals(app: &crate::helpers::TestApp, n: usize) {
    let mut s: u64 = 7;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let b = DMatrix::from_fn(n, n, |_, _| rnd());
    let c = DMatrix::from_fn(n, n, |_, _| rnd());
    let k = &b * b.transpose() + DMatrix::identity(n, n);
    let m = &c * c.transpose() + DMatrix::identity(n, n) * 2.0;
    let rows = |a: &DMatrix<f64>| {
        (0..n)
            .map(|i| a.row(i).iter().copied().collect::<Vec<_>>())
            .collect::<Vec<_>>()
    };
    let r = app
        .post(
            "/v1/modal",
            &json!({"model": {"mass": rows(&m), "stiffness": rows(&k)}}),
        )
        .await
        .expect(200);
    let modes = r["modes"].as_array().unwrap();
    let phi = DMatrix::from_columns(
        &modes
            .iter()
            .map(|md| DVector::from_vec(floats(&md["shape"])))
            .collect::<Vec<_>>(),
    );
    let lam = DMatrix::from_diagonal(&DVector::from_iterator(
        n,
        modes.iter().map(|md| md["eigenvalue"].as_f64().unwrap()),
    ));
    let res = (&k * &phi - &m * &phi * &lam).norm() / (k.norm() * phi.norm());
    assert!(res < 1e-10, "n = {n}: ‖KΦ − MΦΛ‖ relative = {res}");
    let orth = (phi.transpose() * &m * &phi - DMatrix::identity(n, n)).norm();
    assert!(orth < 1e-10, "n = {n}: ‖ΦᵀMΦ − I‖ = {orth}");
}

#[tokio::test]
async fn damped_modes_of_the_5_6_5_chain() {
    let app = spawn_app().await;
    // k = m = 1, c = 0.05 beside every spring: C = 0.05 K, so ζᵢ = 0.05 ωᵢ / 2
    let r = app
        .post(
            "/v1/modal",
            &json!({"model": chain(&[1.0, 1.0, 1.0], &[1.0; 4], 0.05)}),
        )
        .await
        .expect(200);
    let w = freqs(&r);
    let exact = [2.0 - 2f64.sqrt(), 2.0, 2.0 + 2f64.sqrt()].map(f64::sqrt);
    for (a, b) in w.iter().zip(exact) {
        close("ω", *a, b, 1e-13);
    }
    let damped = r["damped_modes"].as_array().unwrap();
    assert_eq!(damped.len(), 3);
    for (d, wi) in damped.iter().zip(exact) {
        close("ζ", d["damping_ratio"].as_f64().unwrap(), 0.025 * wi, 1e-12);
        close(
            "ωn",
            d["natural_frequency"]["rad_s"].as_f64().unwrap(),
            wi,
            1e-12,
        );
        let z = 0.025 * wi;
        close(
            "ωd",
            d["damped_natural_frequency"]["rad_s"].as_f64().unwrap(),
            wi * (1.0 - z * z).sqrt(),
            1e-12,
        );
    }
    // heavy damping: overdamped modes are real eigenvalues, never negative frequencies
    let r = app
        .post(
            "/v1/modal",
            &json!({"model": chain(&[1.0, 1.0, 1.0], &[1.0; 4], 20.0)}),
        )
        .await
        .expect(200);
    for d in r["damped_modes"].as_array().unwrap() {
        assert!(d["decay_rate"].as_f64().unwrap() > 0.0, "{d}");
        if let Some(f) = d["natural_frequency"]["rad_s"].as_f64() {
            assert!(f > 0.0);
        } else {
            assert_eq!(d["oscillatory"], false);
        }
    }
}

/// RK4 on M ẍ + C ẋ + K x = 0, the independent reference for free responses.
#[tokio::test]
async fn modes_k_returns_the_lowest() {
    let app = spawn_app().await;
    let all = app
        .post(
            "/v1/modal",
            &json!({"model": chain(&[1.0; 6], &[1.0; 7], 0.0)}),
        )
        .await
        .expect(200);
    let two = app
        .post(
            "/v1/modal",
            &json!({"model": chain(&[1.0; 6], &[1.0; 7], 0.0), "modes": 2}),
        )
        .await
        .expect(200);
    assert_eq!(two["modes"].as_array().unwrap().len(), 2);
    assert_eq!(freqs(&two), freqs(&all)[..2].to_vec());
    // a free-free chain: rigid-body mode at 0
    let ff = json!({"masses": [1, 2, 3], "springs": [{"dofs": [0, 1], "stiffness": 1}, {"dofs": [1, 2], "stiffness": 1}]});
    let r = app
        .post("/v1/modal", &json!({"model": ff}))
        .await
        .expect(200);
    assert_eq!(r["modes"][0]["rigid_body"], true);
    assert_eq!(r["modes"][0]["natural_frequency"]["rad_s"], 0.0);
    assert!(r["modes"][0]["period_s"].is_null());
}

#[tokio::test]
async fn large_lumped_chain_takes_the_sparse_path() {
    let app = spawn_app().await;
    // 5 000 equal masses between two walls: λ_j = 4 (k/m) sin²(jπ / (2(n + 1)))
    let n = 5_000;
    let model = chain(&vec![1.0; n], &vec![1.0; n + 1], 0.0);
    let r = app
        .post("/v1/modal", &json!({"model": model, "modes": 5}))
        .await
        .expect(200);
    assert_eq!(
        r["method"], "sparse shift-invert Lanczos",
        "{}",
        r["warnings"]
    );
    assert_eq!(r["dof_count"], n);
    for (j, m) in r["modes"].as_array().unwrap().iter().enumerate() {
        let exact = 4.0
            * ((j + 1) as f64 * std::f64::consts::PI / (2.0 * (n + 1) as f64))
                .sin()
                .powi(2);
        close("λ", m["eigenvalue"].as_f64().unwrap(), exact, 1e-8);
        close("φᵀMφ", m["modal_mass"].as_f64().unwrap(), 1.0, 1e-10);
        // sin shape: φ_i ∝ sin(i jπ/(n+1))
        let s = floats(&m["shape"]);
        let ratio = s[n / 3] / s[n / 7];
        let want = (((n / 3) + 1) as f64 * (j + 1) as f64 * std::f64::consts::PI / (n + 1) as f64)
            .sin()
            / (((n / 7) + 1) as f64 * (j + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).sin();
        close("shape", ratio, want, 1e-6);
    }
}

#[tokio::test]
async fn sparse_path_returns_and_warns_of_repeated_eigenvalues() {
    let app = spawn_app().await;
    // two identical, unconnected chains of 300 masses: every λ is double
    let n = 300;
    let mut springs = Vec::new();
    for base in [0, n] {
        springs.push(json!({"dofs": [base], "stiffness": 1.0}));
        for i in 0..n - 1 {
            springs.push(json!({"dofs": [base + i, base + i + 1], "stiffness": 1.0}));
        }
        springs.push(json!({"dofs": [base + n - 1], "stiffness": 1.0}));
    }
    let model = json!({"masses": vec![1.0; 2 * n], "springs": springs});
    let r = app
        .post("/v1/modal", &json!({"model": model, "modes": 4}))
        .await
        .expect(200);
    assert_eq!(r["method"], "sparse shift-invert Lanczos", "{r}");
    let lam = |j: usize| {
        4.0 * (j as f64 * std::f64::consts::PI / (2.0 * (n + 1) as f64))
            .sin()
            .powi(2)
    };
    for (m, want) in r["modes"]
        .as_array()
        .unwrap()
        .iter()
        .zip([lam(1), lam(1), lam(2), lam(2)])
    {
        close("λ", m["eigenvalue"].as_f64().unwrap(), want, 1e-8);
    }
    let warnings = r["warnings"].to_string();
    assert!(
        warnings.contains("modes 1–2 share") && warnings.contains("modes 3–4 share"),
        "{warnings}"
    );
    assert!(
        warnings.contains("count confirmed by the inertia"),
        "{warnings}"
    );
}

#[tokio::test]
async fn rigid_body_modes_follow_one_rule_on_both_paths() {
    // a free-free chain of heavy masses on soft springs (m = 10⁶ kg,
    // k = 10⁻³ N/m): λ_j = 4 (k/m) sin²(jπ / (2n)), λ₀ = 0 the rigid body.
    // The sparse path once counted every |λ| < 10⁻¹² as rigid, so all of
    // these modes; the rule is now |λ| ≤ 10⁻¹⁰ λ_max on both paths.
    let app = spawn_app().await;
    let (m, k) = (1e6, 1e-3);
    for (n, method) in [(40, None), (600, Some("sparse shift-invert Lanczos"))] {
        let springs: Vec<Value> = (0..n - 1)
            .map(|i| json!({"dofs": [i, i + 1], "stiffness": k}))
            .collect();
        let body = json!({"model": {"masses": vec![m; n], "springs": springs}, "modes": 3});
        let r = app.post("/v1/modal", &body).await.expect(200);
        if let Some(method) = method {
            assert_eq!(r["method"], method);
        }
        let modes = r["modes"].as_array().unwrap();
        assert_eq!(modes[0]["rigid_body"], true, "n = {n}: {:#}", modes[0]);
        for (j, mode) in modes.iter().enumerate().skip(1) {
            assert_eq!(mode["rigid_body"], false, "n = {n}, mode {j}");
            let exact = 4.0 * k / m
                * (j as f64 * std::f64::consts::PI / (2.0 * n as f64))
                    .sin()
                    .powi(2);
            close("λ", mode["eigenvalue"].as_f64().unwrap() / exact, 1.0, 1e-6);
        }
    }
}

/// The springs of a lumped model as a table of columns: the list's springs
/// in order, a spring to the ground with a null `j`.
pub(crate) fn spring_table(model: &Value) -> Value {
    let springs = model["springs"].as_array().unwrap();
    let column = |f: &dyn Fn(&Value) -> Value| -> Value { springs.iter().map(f).collect() };
    json!({
        "masses": model["masses"],
        "springs": {
            "i": column(&|s| s["dofs"][0].clone()),
            "j": column(&|s| s["dofs"].get(1).cloned().unwrap_or(Value::Null)),
            "stiffness": column(&|s| s["stiffness"].clone()),
            "damping": column(&|s| s["damping"].clone()),
        }
    })
}

#[tokio::test]
async fn a_spring_table_is_its_list_of_springs() {
    let app = spawn_app().await;
    // damped (the dense path's complex modes), and 600 DOFs (the sparse path)
    let small = chain(&[1.0, 2.0, 1.5, 3.0], &[4.0, 1.0, 2.0, 3.0, 5.0], 0.2);
    let n = 600;
    let large = chain(&vec![1.0; n], &vec![1.0; n + 1], 0.0);
    for (model, modes) in [(small, None), (large, Some(3))] {
        let body = |m: &Value| json!({"model": m, "modes": modes});
        let listed = app.post("/v1/modal", &body(&model)).await.expect(200);
        let tabled = app
            .post("/v1/modal", &body(&spring_table(&model)))
            .await
            .expect(200);
        assert_eq!(tabled, listed, "{}", model["masses"]);
    }
    // without `j` every spring goes to the ground: k/m of each DOF alone
    let ground = json!({"masses": [1.0, 4.0], "springs": {"i": [0, 1], "stiffness": [9.0, 16.0]}});
    let r = app
        .post("/v1/modal", &json!({"model": ground}))
        .await
        .expect(200);
    assert_eq!(freqs(&r), vec![2.0, 3.0]);
}

#[tokio::test]
async fn a_spring_table_names_its_bad_entries() {
    let app = spawn_app().await;
    let table = |springs: Value| json!({"model": {"masses": [1.0, 2.0], "springs": springs}});
    let cases = [
        (
            json!({"i": [0, 0], "j": [null], "stiffness": [1, 1]}),
            "/model/springs/j",
        ),
        (
            json!({"i": [0, 0], "j": [null, 1], "stiffness": [1, 1], "damping": [0]}),
            "/model/springs/damping",
        ),
        (
            json!({"i": [0, 3], "j": [null, 1], "stiffness": [1, 1]}),
            "/model/springs/i/1",
        ),
        (
            json!({"i": [0, 0], "j": [null, 2], "stiffness": [1, 1]}),
            "/model/springs/j/1",
        ),
        (
            json!({"i": [0, 1], "j": [null, 1], "stiffness": [1, 1]}),
            "/model/springs/j/1",
        ),
        (
            json!({"i": [0, 0], "j": [null, 1], "stiffness": [1, -1]}),
            "/model/springs/stiffness/1",
        ),
        (
            json!({"i": [0, -1], "stiffness": [1, 1]}),
            "/model/springs/i/1",
        ),
        (json!({"j": [1], "stiffness": [1]}), "/model/springs/i"),
        (
            json!({"i": [0], "stiffness": [1], "k": [1]}),
            "/model/springs/k",
        ),
        (json!(5), "/model/springs"),
    ];
    for (springs, pointer) in cases {
        app.post("/v1/modal", &table(springs))
            .await
            .expect_problem(422, Some(pointer));
    }
}
