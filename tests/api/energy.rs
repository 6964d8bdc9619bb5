//! `/v1/sdof/linearize` and `/v1/dof-count` against the worked examples of
//! 5.2.4 (with ERRATA 1 and 2).

use serde_json::{Value, json};

use crate::helpers::{close, spawn_app};

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[tokio::test]
async fn pendulum_equilibria() {
    let app = spawn_app().await;
    let (g, l) = (9.81, 2.0);
    let r = app
        .post(
            "/v1/sdof/linearize",
            &json!({"coordinate": "theta", "inertia": "m*L^2", "potential": "-m*g*L*cos(theta)",
                "parameters": {"m": 1, "g": g, "L": l}, "range": [-1, 7]}),
        )
        .await
        .expect(200);
    let e = r["equilibria"].as_array().unwrap();
    assert_eq!(e.len(), 3, "{r:#}");
    let pi = std::f64::consts::PI;
    for (eq, (pos, stable)) in e.iter().zip([(0.0, true), (pi, false), (2.0 * pi, true)]) {
        close("q0", f(&eq["position"]), pos, 1e-12);
        assert_eq!(eq["stable"], stable, "{eq:#}");
        close("a", f(&eq["effective_inertia"]), l * l, 1e-15);
        let rate = if stable {
            &eq["natural_frequency"]["rad_s"]
        } else {
            &eq["growth_rate"]
        };
        close("ω or α", f(rate), (g / l).sqrt(), 1e-12);
    }
}

#[tokio::test]
async fn rod_and_spring_both_sides_of_mg_2kl() {
    // 5.2.4 Example 3 (ERRATA 2): ωn = √[(3k/m)(1 − mg/(2kL))], unstable when mg > 2kL
    let app = spawn_app().await;
    let (m, g, l) = (2.0f64, 9.81, 1.5);
    for k in [20.0f64, 5.0] {
        let r = app
            .post(
                "/v1/sdof/linearize",
                &json!({"coordinate": "theta", "inertia": "m*L^2/3",
                    "potential": "0.5*k*(L*sin(theta))^2 + 0.5*m*g*L*cos(theta)",
                    "parameters": {"m": m, "g": g, "L": l, "k": k}, "range": [-0.1, 0.1]}),
            )
            .await
            .expect(200);
        let eq = &r["equilibria"][0];
        close("q0", f(&eq["position"]), 0.0, 1e-12);
        let bracket = 1.0 - m * g / (2.0 * k * l);
        let wn2 = 3.0 * k / m * bracket;
        if m * g < 2.0 * k * l {
            assert_eq!(eq["stable"], true, "k = {k}: {r:#}");
            close(
                "ωn",
                f(&eq["natural_frequency"]["rad_s"]),
                wn2.sqrt(),
                1e-10,
            );
        } else {
            assert_eq!(eq["stable"], false, "k = {k}: {r:#}");
            close("α", f(&eq["growth_rate"]), (-wn2).sqrt(), 1e-10);
        }
    }
}

#[tokio::test]
async fn rolling_cylinder_and_block_on_wedge() {
    let app = spawn_app().await;
    let (m, k, l0, alpha, g) = (3.0f64, 400.0f64, 0.5, 0.6f64, 9.81);
    // the cylinder: T = ½(3m/2)ṡ² → √(2k/3m); the block (ERRATA 1): √(k/m)
    for (inertia, want) in [
        ("1.5*m", (2.0 * k / (3.0 * m)).sqrt()),
        ("m", (k / m).sqrt()),
    ] {
        let r = app
            .post(
                "/v1/sdof/linearize",
                &json!({"coordinate": "s", "inertia": inertia,
                    "potential": "0.5*k*(s - L0)^2 - m*g*s*sin(alpha)",
                    "parameters": {"m": m, "k": k, "L0": l0, "alpha": alpha, "g": g}, "range": [0, 2]}),
            )
            .await
            .expect(200);
        let eq = &r["equilibria"][0];
        close(
            "s0",
            f(&eq["position"]),
            l0 + m * g * alpha.sin() / k,
            1e-12,
        );
        close("ωn", f(&eq["natural_frequency"]["rad_s"]), want, 1e-12);
    }
}

#[tokio::test]
async fn bad_expressions_point_at_the_field() {
    let app = spawn_app().await;
    let base = json!({"coordinate": "q", "inertia": "m", "potential": "k*q^2",
        "parameters": {"m": 1, "k": 2}, "range": [-1, 1]});
    let cases = [
        ("/potential", json!({"potential": "k*q^2 + c*q"})),
        ("/potential", json!({"potential": "k*(q^2"})),
        ("/inertia", json!({"inertia": "m*"})),
        (
            "/parameters/sin",
            json!({"parameters": {"m": 1, "k": 2, "sin": 1}}),
        ),
        ("/range", json!({"range": [1, -1]})),
        ("/inertia", json!({"inertia": "-m"})),
        // over the operation budget: refused before the scan
        (
            "/grid_points",
            json!({"potential": vec!["exp(q/150)"; 150].join("*"), "grid_points": 1_000_000}),
        ),
        // 63 662 roots of V′ = cos(1000 q): refused before they are refined
        (
            "/range",
            json!({"potential": "sin(1000*q)/1000", "range": [-100, 100], "grid_points": 1_000_000}),
        ),
    ];
    for (pointer, patch) in cases {
        let mut body = base.clone();
        for (key, v) in patch.as_object().unwrap() {
            body[key] = v.clone();
        }
        let p = app
            .post("/v1/sdof/linearize", &body)
            .await
            .expect_problem(422, Some(pointer));
        if pointer == "/potential" && body["potential"] == "k*q^2 + c*q" {
            assert!(p["detail"].as_str().unwrap().contains("`c`"), "{p:#}");
        }
    }
}

#[tokio::test]
async fn long_expressions_and_every_name_that_is_not_an_operator() {
    let app = spawn_app().await;
    // Π exp(q/150) over 150 factors − q = e^q − q: one minimum at 0, ωn = 1
    // (symbolic second derivatives of this product outlasted any deadline)
    let potential = vec!["exp(q/150)"; 150].join("*") + "-q";
    let r = app
        .post(
            "/v1/sdof/linearize",
            &json!({"coordinate": "q", "inertia": "1", "potential": potential, "range": [-1, 2]}),
        )
        .await
        .expect(200);
    let eq = &r["equilibria"][0];
    close("q0", f(&eq["position"]), 0.0, 1e-12);
    close("ωn", f(&eq["natural_frequency"]["rad_s"]), 1.0, 1e-12);
    // `e` is a parameter (eccentricity, say), not Euler's number (that is `E`)
    let r = app
        .post(
            "/v1/sdof/linearize",
            &json!({"coordinate": "q", "inertia": "1", "potential": "0.5*e*q^2 + E*0",
                "parameters": {"e": 4}, "range": [-1, 1]}),
        )
        .await
        .expect(200);
    close(
        "ωn",
        f(&r["equilibria"][0]["natural_frequency"]["rad_s"]),
        2.0,
        1e-12,
    );
}

#[tokio::test]
async fn dof_count_by_formula_and_by_joints() {
    let app = spawn_app().await;
    let count = |v: Value| v["degrees_of_freedom"].as_u64().unwrap();
    // a double pendulum of two particles and two links in 2D: 2·2 − 2 = 2
    let r = app
        .post(
            "/v1/dof-count",
            &json!({"dimension": 2, "particles": 2, "constraints": 2}),
        )
        .await
        .expect(200);
    assert_eq!(count(r), 2);
    // a rigid bar pinned at one end with a roller: 3 − 2 − 1 = 0 (a structure)
    let r = app
        .post(
            "/v1/dof-count",
            &json!({"dimension": 2, "rigid_bodies": 1, "joints": [{"kind": "pin"}, {"kind": "roller"}]}),
        )
        .await
        .expect(200);
    assert_eq!(r["constraints"], 3, "{r:#}");
    assert_eq!(count(r), 0);
    // 3D: two rigid bodies, a ball joint to the ground and a hinge: 12 − 3 − 5
    let r = app
        .post(
            "/v1/dof-count",
            &json!({"dimension": 3, "rigid_bodies": 2, "joints": [{"kind": "ball_joint"}, {"kind": "pin", "count": 1}]}),
        )
        .await
        .expect(200);
    assert_eq!(count(r), 4);
    app.post(
        "/v1/dof-count",
        &json!({"dimension": 2, "particles": 1, "constraints": 3}),
    )
    .await
    .expect_problem(422, Some("/constraints"));
    app.post(
        "/v1/dof-count",
        &json!({"dimension": 2, "rigid_bodies": 1, "joints": [{"kind": "ball_joint"}]}),
    )
    .await
    .expect_problem(422, Some("/joints/0/kind"));
    let table = app.get("/v1/dof-count/joints").await.expect(200);
    assert!(
        table
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r["kind"] == "roller" && r["constraints_2d"] == 1)
    );
}
