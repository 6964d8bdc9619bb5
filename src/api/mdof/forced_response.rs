//! `POST /v1/mdof/forced-response`: the harmonic steady state of a many-DOF model (5.6.3).

use crate::api::rules::Rule;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::input::{ForceInput, ModelInput};
use super::*;
use crate::api::AppState;
use crate::api::common::{ComplexVector, Count, Frequency, FrequencyOut, Limits, TimeGrid};
use crate::api::render::{Accept, ArrowStream, Columnar};
use nalgebra::DVector;

use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::mdof::forced;

/// `POST /v1/mdof/forced-response` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MdofForcedRequest {
    pub model: ModelInput,
    pub force: ForceInput,
    pub frequency: Frequency,
    /// With a time grid, the steady motion as series too.
    pub time: Option<TimeGrid>,
    /// DOFs to report (0-based); default all.
    #[schema(value_type = Option<Vec<super::input::DenseDofIndexDoc>>, min_items = 1, max_items = 2000)]
    pub outputs: Option<Vec<Count>>,
}

/// Amplitude and phase of one DOF: x_j = X_j cos(ωt + φ_j).
#[derive(Debug, Serialize, ToSchema)]
pub struct DofResponse {
    /// The DOF j (0-based).
    pub dof: usize,
    /// X_j [m].
    pub amplitude: f64,
    /// φ_j = arg X_j ∈ [−π, π) [rad], lagging: a negative real amplitude
    /// (undamped, above resonance) is −π.
    pub phase_rad: f64,
}

/// Steady state of M ẍ + C ẋ + K x = f cos(ωt + θ).
#[derive(Debug, Serialize, ToSchema)]
pub struct MdofForcedResponse {
    pub frequency: FrequencyOut,
    pub dofs: Vec<DofResponse>,
    /// Complex amplitudes X (x = Re(X e^{iωt})) [m], of the DOFs of `dofs`
    /// in their order.
    pub displacement: ComplexVector,
    /// Instants [s] (with `time`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_s: Option<Vec<f64>>,
    /// `[k][sample]` steady motion [m] of DOF `dofs[k]` (with `time`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub displacement_series: Option<Vec<Vec<f64>>>,
}

fn forced_of(req: MdofForcedRequest, limits: &Limits) -> Result<MdofForcedResponse, ApiError> {
    let mut check = Check::new();
    let (model, f) = checked_model_and_force(&req.model, &req.force, &mut check, limits);
    let w = req.frequency.rad_s();
    let outputs = checked_outputs(req.outputs.as_deref(), model.as_ref(), &mut check, limits);
    let times = req
        .time
        .as_ref()
        .map(|t| t.expand(&mut check, "/time", limits));
    if let Some(t) = &times
        && outputs.len().saturating_mul(t.len()) > limits.max_samples
    {
        check.rule(
            Rule::Cost,
            "/time",
            format!(
                "outputs × samples exceeds the limit of {} values (--max-samples)",
                limits.max_samples
            ),
        );
    }
    let model = check.finish_with(model)?;
    let all = forced::steady_state(&model, &f, w).map_err(solver_err)?;
    let x = DVector::from_iterator(outputs.len(), outputs.iter().map(|&j| all[j]));
    let series = times.as_ref().map(|t| forced::series(&x, w, t));
    Ok(MdofForcedResponse {
        frequency: FrequencyOut::from_rad_s(w),
        dofs: outputs
            .iter()
            .zip(x.iter())
            .map(|(&dof, c)| DofResponse {
                dof,
                amplitude: c.norm(),
                phase_rad: crate::solver::lag_phase(*c),
            })
            .collect(),
        displacement: ComplexVector::of(&x),
        time_s: times,
        displacement_series: series,
    })
}

impl Columnar for MdofForcedResponse {
    /// With `time`: `time_s` and `displacement_dof{j}` per DOF (no rows
    /// without).
    fn take_columns(&mut self) -> Table {
        let Some(time_s) = self.time_s.take() else {
            return Table::default();
        };
        let series = self.displacement_series.take().unwrap_or_default();
        let mut cols = vec![Column::field("time_s", "s", time_s)];
        for (k, (d, x)) in self.dofs.iter().zip(series).enumerate() {
            let column = Column::numbers(format!("displacement_dof{}", d.dof), "m", x);
            cols.push(column.at(format!("/displacement_series/{k}")));
        }
        Table::new(cols)
    }
}

/// Steady-state response to harmonic forces at one frequency.
///
/// JSON, or (with `time`) its series as `text/csv`, an Arrow stream or an SVG plot.
#[utoipa::path(post, path = "/v1/mdof/forced-response", tag = "mdof",
    request_body = MdofForcedRequest,
    responses((status = 200, description = "Amplitudes and phases per DOF",
        content(
            (MdofForcedResponse = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn forced_response(
    State(app): State<AppState>,
    accept: Accept,
    ApiJson(req): ApiJson<MdofForcedRequest>,
) -> Result<Response, ApiError> {
    app.compute_negotiated(
        &accept,
        move |limits, _| forced_of(req, limits),
        Some(figure),
    )
    .await
}

/// Each reported DOF's steady motion against time (with `time`), else the
/// amplitudes and phases along the DOFs.
fn figure(r: &MdofForcedResponse) -> crate::api::render::Figure {
    use crate::api::figures::{by_dof, panel, time_figure};
    let dofs: Vec<usize> = r.dofs.iter().map(|d| d.dof).collect();
    let title = format!("Steady state at {:.4} Hz", r.frequency.hz);
    if let (Some(t), Some(s)) = (&r.time_s, &r.displacement_series) {
        return time_figure(title, t, vec![("Displacement [m]", by_dof(&dofs, s))]);
    }
    let x: Vec<f64> = dofs.iter().map(|&d| d as f64).collect();
    let amplitude: Vec<f64> = r.dofs.iter().map(|d| d.amplitude).collect();
    let phase: Vec<f64> = r.dofs.iter().map(|d| d.phase_rad).collect();
    crate::api::render::Figure {
        title,
        x_label: "DOF".into(),
        log_x: false,
        panels: vec![
            panel("Amplitude [m]", &x, &[("X".into(), &amplitude)]),
            panel("Phase [rad]", &x, &[("φ".into(), &phase)]),
        ],
    }
}
