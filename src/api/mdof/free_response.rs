//! `POST /v1/mdof/free-response`: free vibration of a many-DOF model (5.6).

use crate::api::Serialized;
use crate::api::rules::Rule;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::input::ModelInput;
use super::*;
use crate::api::AppState;
use crate::api::common::{Limits, TimeGrid};
use crate::api::domain::{self, SignedValue};

use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::Deadline;
use crate::solver::mdof::{Model, free};

/// Initial displacements and velocities, one per DOF.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct InitialVectors {
    /// x(0) [m]; default zeros.
    #[schema(max_items = 2000)]
    pub displacement: Option<Vec<SignedValue>>,
    /// ẋ(0) [m/s]; default zeros.
    #[schema(max_items = 2000)]
    pub velocity: Option<Vec<SignedValue>>,
}

fn vector(check: &mut Check, p: &str, v: &Option<Vec<SignedValue>>, n: usize) -> Vec<f64> {
    match v {
        None => vec![0.0; n],
        Some(v) => {
            if v.len() != n {
                check.rule(
                    Rule::Sizes,
                    p,
                    format!("needs one value per DOF ({n}), got {}", v.len()),
                );
            }
            domain::values(v)
        }
    }
}

/// `POST /v1/mdof/free-response` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MdofFreeRequest {
    pub model: ModelInput,
    pub initial: InitialVectors,
    pub time: TimeGrid,
}

/// Free response per DOF.
#[derive(Debug, Serialize, ToSchema)]
pub struct MdofFreeResponse {
    /// Instants [s].
    pub time_s: Vec<f64>,
    /// `displacement[dof][sample]` [m].
    pub displacement: Vec<Vec<f64>>,
    /// `velocity[dof][sample]` [m/s].
    pub velocity: Vec<Vec<f64>>,
    /// How it was computed.
    pub method: String,
}

fn free_of(
    req: MdofFreeRequest,
    limits: &Limits,
    deadline: &Deadline,
) -> Result<MdofFreeResponse, ApiError> {
    let mut check = Check::new();
    let model = checked_model(&req.model, &mut check, limits);
    let times = req.time.expand(&mut check, "/time", limits);
    let n = model.as_ref().map_or(0, Model::dofs);
    let x0 = vector(
        &mut check,
        "/initial/displacement",
        &req.initial.displacement,
        n,
    );
    let v0 = vector(&mut check, "/initial/velocity", &req.initial.velocity, n);
    if n.saturating_mul(times.len()) > limits.max_samples {
        check.rule(
            Rule::Cost,
            "/time",
            format!(
                "DOFs × samples = {} exceeds the limit of {} values (--max-samples)",
                n * times.len(),
                limits.max_samples
            ),
        );
    }
    let model = check.finish_with(model)?;
    let m = free::free_response(&model, &x0, &v0, &times, deadline).map_err(solver_err)?;
    Ok(MdofFreeResponse {
        time_s: times,
        displacement: m.displacement,
        velocity: m.velocity,
        method: free::METHOD.into(),
    })
}

/// Free vibration of a many-DOF model from initial conditions.
#[utoipa::path(post, path = "/v1/mdof/free-response", tag = "mdof",
    request_body = MdofFreeRequest,
    responses((status = 200, description = "The motion on the time grid", body = MdofFreeResponse)))]
pub async fn free_response(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<MdofFreeRequest>,
) -> Result<Serialized<MdofFreeResponse>, ApiError> {
    app.compute_json(move |limits, deadline| free_of(req, limits, deadline))
        .await
}
