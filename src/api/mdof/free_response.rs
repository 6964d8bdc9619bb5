//! `POST /v1/mdof/free-response`: free vibration of a many-DOF model (5.6).

use crate::api::render::{Accept, ArrowStream, Columnar};
use crate::api::rules::Rule;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::input::ModelInput;
use super::*;
use crate::api::AppState;
use crate::api::common::{Count, Limits, TimeGrid};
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

/// A vector of one value per DOF, `default` in every entry when absent
/// (rule `sizes`: n entries).
pub fn vector_or(
    check: &mut Check,
    p: &str,
    v: Option<&Vec<SignedValue>>,
    n: usize,
    default: f64,
) -> Vec<f64> {
    match v {
        None => vec![default; n],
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

/// Rule `cost` at "/time": DOFs × samples at most --max-samples.
pub fn dofs_by_samples(check: &mut Check, n: usize, samples: usize, limits: &Limits) {
    let values = n.saturating_mul(samples);
    if values > limits.max_samples {
        check.rule(
            Rule::Cost,
            "/time",
            format!(
                "DOFs × samples = {values} exceeds the limit of {} values (--max-samples)",
                limits.max_samples
            ),
        );
    }
}

/// `POST /v1/mdof/free-response` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MdofFreeRequest {
    pub model: ModelInput,
    pub initial: InitialVectors,
    pub time: TimeGrid,
    /// DOFs to report (0-based); default all.
    #[schema(value_type = Option<Vec<super::input::DenseDofIndexDoc>>, min_items = 1, max_items = 2000)]
    pub outputs: Option<Vec<Count>>,
    /// The series to report; default both.
    #[schema(min_items = 1, max_items = 2)]
    pub quantities: Option<Vec<TimeQuantity>>,
}

/// A series of a time response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TimeQuantity {
    /// x(t) [m].
    Displacement,
    /// ẋ(t) [m/s].
    Velocity,
}

/// Free response per DOF.
#[derive(Debug, Serialize, ToSchema)]
pub struct MdofFreeResponse {
    /// Instants [s].
    pub time_s: Vec<f64>,
    /// The DOFs reported, in the order of the series (`outputs`).
    pub dofs: Vec<usize>,
    /// `displacement[k][sample]` [m] of DOF `dofs[k]` (absent when
    /// `quantities` leaves it out).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub displacement: Option<Vec<Vec<f64>>>,
    /// `velocity[k][sample]` [m/s] of DOF `dofs[k]` (absent when
    /// `quantities` leaves it out).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<Vec<f64>>>,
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
    let x0 = vector_or(
        &mut check,
        "/initial/displacement",
        req.initial.displacement.as_ref(),
        n,
        0.0,
    );
    let v0 = vector_or(
        &mut check,
        "/initial/velocity",
        req.initial.velocity.as_ref(),
        n,
        0.0,
    );
    let dofs = checked_outputs(req.outputs.as_deref(), model.as_ref(), &mut check, limits);
    if let Some(qs) = &req.quantities {
        check.len("/quantities", qs.len(), 1, 2);
    }
    let wants = |q| req.quantities.as_ref().is_none_or(|qs| qs.contains(&q));
    dofs_by_samples(&mut check, n, times.len(), limits);
    let model = check.finish_with(model)?;
    let m = free::free_response(&model, &x0, &v0, &times, deadline).map_err(solver_err)?;
    // all DOFs in order (the default) keep the series as computed
    let all = dofs.iter().copied().eq(0..n);
    let pick = |series: Vec<Vec<f64>>| {
        if all {
            series
        } else {
            dofs.iter().map(|&j| series[j].clone()).collect()
        }
    };
    Ok(MdofFreeResponse {
        time_s: times,
        displacement: wants(TimeQuantity::Displacement).then(|| pick(m.displacement)),
        velocity: wants(TimeQuantity::Velocity).then(|| pick(m.velocity)),
        dofs,
        method: free::METHOD.into(),
    })
}

impl Columnar for MdofFreeResponse {
    /// `time_s`, then `displacement_dof{j}` and `velocity_dof{j}` of the
    /// DOFs and quantities reported.
    fn take_columns(&mut self) -> Table {
        let time_s = std::mem::take(&mut self.time_s);
        let mut cols = vec![Column::field("time_s", "s", time_s)];
        for (name, unit, series) in [
            ("displacement", "m", self.displacement.take()),
            ("velocity", "m/s", self.velocity.take()),
        ] {
            for (k, (d, x)) in self.dofs.iter().zip(series.unwrap_or_default()).enumerate() {
                let column = Column::numbers(format!("{name}_dof{d}"), unit, x);
                cols.push(column.at(format!("/{name}/{k}")));
            }
        }
        Table::new(cols)
    }
}

/// Free vibration of a many-DOF model from initial conditions.
///
/// JSON, or its series as `text/csv`, an Arrow stream or an SVG plot.
#[utoipa::path(post, path = "/v1/mdof/free-response", tag = "mdof",
    request_body = MdofFreeRequest,
    responses((status = 200, description = "The motion on the time grid",
        content(
            (MdofFreeResponse = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn free_response(
    State(app): State<AppState>,
    accept: Accept,
    ApiJson(req): ApiJson<MdofFreeRequest>,
) -> Result<Response, ApiError> {
    let job = move |limits: &Limits, deadline: &Deadline| free_of(req, limits, deadline);
    app.compute_negotiated(&accept, job, Some(figure)).await
}

/// Each reported DOF's displacement and velocity against time.
fn figure(r: &MdofFreeResponse) -> crate::api::render::Figure {
    use crate::api::figures::{by_dof, time_figure};
    let displacement = r.displacement.as_deref().map(|s| by_dof(&r.dofs, s));
    let velocity = r.velocity.as_deref().map(|s| by_dof(&r.dofs, s));
    time_figure(
        "Free response".into(),
        &r.time_s,
        vec![
            ("Displacement [m]", displacement.unwrap_or_default()),
            ("Velocity [m/s]", velocity.unwrap_or_default()),
        ],
    )
}
