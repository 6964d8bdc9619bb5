//! The baseline of the small-request benchmark (issue 19): a bare axum
//! server with `GET /health` and `POST /v1/modal` doing the same 2×2
//! nalgebra eigendecomposition as the service's smallest modal request, on
//! the same runtime, and nothing else (no worker process, metrics, request
//! ids, limits, CORS or compression). `scripts/bench-small` runs wrk
//! against it and the service in one run.
//!
//! `cargo run --release --example bare_axum -- 127.0.0.1:18190`

use axum::Json;
use axum::routing::{get, post};
use nalgebra::{DMatrix, SymmetricEigen};
use serde::Deserialize;
use serde_json::{Value, json};

/// The lumped model of the benchmark's request.
#[derive(Deserialize)]
struct Body {
    model: Model,
}

#[derive(Deserialize)]
struct Model {
    masses: Vec<f64>,
    springs: Vec<Spring>,
}

#[derive(Deserialize)]
struct Spring {
    dofs: Vec<usize>,
    stiffness: f64,
}

/// ω² and shapes of M⁻¹K for a lumped chain (M diagonal): the symmetric
/// M^{-1/2} K M^{-1/2}, as the service's dense path.
async fn modal(Json(body): Json<Body>) -> Json<Value> {
    let m = &body.model.masses;
    let n = m.len();
    let mut k = DMatrix::<f64>::zeros(n, n);
    for s in &body.model.springs {
        match s.dofs[..] {
            [i] => k[(i, i)] += s.stiffness,
            [i, j] => {
                k[(i, i)] += s.stiffness;
                k[(j, j)] += s.stiffness;
                k[(i, j)] -= s.stiffness;
                k[(j, i)] -= s.stiffness;
            }
            _ => {}
        }
    }
    let a = DMatrix::from_fn(n, n, |i, j| k[(i, j)] / (m[i] * m[j]).sqrt());
    let e = SymmetricEigen::new(a);
    let modes: Vec<Value> = (0..n)
        .map(|r| {
            let shape: Vec<f64> = (0..n).map(|i| e.eigenvectors[(i, r)] / m[i].sqrt()).collect();
            json!({"eigenvalue": e.eigenvalues[r], "natural_frequency": {"rad_s": e.eigenvalues[r].sqrt()}, "shape": shape})
        })
        .collect();
    Json(json!({"dof_count": n, "modes": modes}))
}

#[tokio::main]
async fn main() {
    let addr = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "127.0.0.1:18190".into());
    let app = axum::Router::new()
        .route("/health", get(|| async { Json(json!({"status": "ok"})) }))
        .route("/v1/modal", post(modal));
    let listener = tokio::net::TcpListener::bind(&addr).await.expect("bind");
    axum::serve(listener, app).await.expect("serve");
}
