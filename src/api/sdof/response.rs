//! `POST /v1/sdof/response`: the response to a load that is any function of
//! time (a sampled record, a built-in pulse, a periodic load), applied as a
//! force or as an acceleration of the support.

use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::input::SdofInput;
use super::*;
use crate::api::AppState;
use crate::api::common::{FrequencyOut, TimeGrid};
use crate::api::load::{Load, LoadInput, LoadPoint, load_pointer, periodic_rules};
use crate::api::render::{Accept, ArrowStream, Column, Columnar, Table};
use crate::api::rules::Rule;
use crate::http::json::ApiRecords;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::response::{Peak, peak};
use crate::solver::sdof::transient::{self, Support, Transient};

/// `POST /v1/sdof/response` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TimeResponseRequest {
    pub system: SdofInput,
    /// What the load is; default `force`.
    pub input: Option<LoadPoint>,
    pub load: LoadInput,
    /// x and ẋ at the load's start (relative to the support for a base
    /// acceleration); default at rest. Not with a periodic load.
    pub initial: Option<Initial>,
    /// The instants of the answer, none before the load's start (rule
    /// `order`); default a record's own instants (needed otherwise).
    pub time: Option<TimeGrid>,
}

impl crate::http::json::Records for TimeResponseRequest {}

/// The extreme samples of a series.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub struct SeriesPeak {
    pub max: f64,
    /// The first instant of the largest sample [s].
    pub max_time_s: f64,
    pub min: f64,
    /// The first instant of the smallest sample [s].
    pub min_time_s: f64,
    /// max(|max|, |min|).
    pub abs_max: f64,
}

impl From<Peak> for SeriesPeak {
    fn from(p: Peak) -> Self {
        Self {
            max: p.max,
            max_time_s: p.max_at,
            min: p.min,
            min_time_s: p.min_at,
            abs_max: p.max.abs().max(p.min.abs()),
        }
    }
}

/// The extreme samples of each series of the answer (between samples the
/// motion can go further: sample finely where the peak matters).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TimeResponsePeaks {
    pub displacement: SeriesPeak,
    pub velocity: SeriesPeak,
    pub acceleration: SeriesPeak,
    pub absolute_displacement: Option<SeriesPeak>,
    pub absolute_acceleration: Option<SeriesPeak>,
    pub transmitted_force: Option<SeriesPeak>,
}

/// The response on the requested instants.
#[derive(Debug, Serialize, ToSchema)]
pub struct TimeResponse {
    /// How it was computed: exact for the load's pieces (records are
    /// linear between samples), or the periodic steady state.
    pub method: String,
    pub natural_frequency: FrequencyOut,
    /// ζ (dimensionless).
    pub damping_ratio: f64,
    /// Instants [s].
    pub time_s: Vec<f64>,
    /// The load at each instant (N or m/s²; from the right at a jump).
    pub load: Vec<f64>,
    /// x [m] (relative to the support for a base acceleration).
    pub displacement: Vec<f64>,
    /// ẋ [m/s] (relative for a base acceleration).
    pub velocity: Vec<f64>,
    /// ẍ [m/s²] (relative for a base acceleration).
    pub acceleration: Vec<f64>,
    /// Base acceleration only: the mass's displacement, the support
    /// starting at rest at 0 [m].
    pub absolute_displacement: Option<Vec<f64>>,
    /// Base acceleration only: the mass's acceleration [m/s²].
    pub absolute_acceleration: Option<Vec<f64>>,
    /// k x + c ẋ, the force on the support [N] (relative motion for a
    /// base acceleration); null in the modal form without a stiffness.
    pub transmitted_force: Option<Vec<f64>>,
    pub peaks: TimeResponsePeaks,
}

impl Columnar for TimeResponse {
    fn take_columns(&mut self) -> Table {
        let mut columns = vec![
            Column::field("time_s", "s", std::mem::take(&mut self.time_s)),
            Column::field("load", "N or m/s²", std::mem::take(&mut self.load)),
            Column::field("displacement", "m", std::mem::take(&mut self.displacement)),
            Column::field("velocity", "m/s", std::mem::take(&mut self.velocity)),
            Column::field(
                "acceleration",
                "m/s²",
                std::mem::take(&mut self.acceleration),
            ),
        ];
        for (name, unit, series) in [
            (
                "absolute_displacement",
                "m",
                self.absolute_displacement.take(),
            ),
            (
                "absolute_acceleration",
                "m/s²",
                self.absolute_acceleration.take(),
            ),
            ("transmitted_force", "N", self.transmitted_force.take()),
        ] {
            if let Some(s) = series {
                columns.push(Column::field(name, unit, s));
            }
        }
        Table::new(columns)
    }
}

/// Method of a transient answer.
const EXACT: &str = "exact for the load's pieces (a record linear between samples): matrix exponential of the state and the load's generator";
/// Method of a periodic answer.
const STEADY: &str = "periodic steady state: the sum of each harmonic's answer";

/// The response of a single DOF to any load in time.
///
/// JSON, or its series as `text/csv`, an Arrow stream or an SVG plot.
#[utoipa::path(post, path = "/v1/sdof/response", tag = "sdof",
    request_body(content(
        (TimeResponseRequest = "application/json"),
        (ArrowStream = "application/vnd.apache.arrow.stream"),
        (crate::api::render::CsvRecords = "text/csv"))),
    responses((status = 200, description = "The motion on the instants",
        content(
            (TimeResponse = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn response(
    State(app): State<AppState>,
    accept: Accept,
    ApiRecords(req): ApiRecords<TimeResponseRequest>,
) -> Result<Response, ApiError> {
    app.compute_negotiated(
        &accept,
        move |limits, deadline| {
            let mut check = Check::new();
            let system = req.system.check(&mut check, "/system");
            let point = req.input.unwrap_or_default();
            let base = point == LoadPoint::BaseAcceleration;
            let load = req.load.check(&mut check, "/load", limits, base);
            let support = match (point, system.and_then(|s| s.stiffness)) {
                (LoadPoint::BaseAcceleration, _) => Some(Support::BaseAcceleration),
                (LoadPoint::Force, Some(stiffness)) => Some(Support::Force { stiffness }),
                (LoadPoint::Force, None) => {
                    if system.is_some() {
                        check.rule(
                            Rule::Excitation,
                            "/system/stiffness",
                            "a force needs the stiffness to turn force into displacement (K = 1/k)",
                        );
                    }
                    None
                }
            };
            let times = match (&req.time, &load) {
                (Some(grid), _) => grid.expand(&mut check, "/time", limits),
                (None, Some(Load::Transient { instants: Some(t), .. })) => t.clone(),
                (None, None) => Vec::new(),
                (None, Some(_)) => {
                    check.rule(
                        Rule::Load,
                        "/time",
                        "needed with a built-in or periodic load (a record's instants are the default)",
                    );
                    Vec::new()
                }
            };
            periodic_rules(&mut check, load.as_ref(), req.initial.is_some(), times.len(), 1);
            check.answer_size("/time", times.len().saturating_mul(9), limits.answer_budget());
            let (system, load, support) = check.finish_with(
                system.zip(load).zip(support).map(|((s, l), p)| (s, l, p)),
            )?;
            let sys = system.sdof;
            let solved = match &load {
                Load::Transient { input, start, .. } => transient::transient(
                    &sys,
                    support,
                    input,
                    *start,
                    req.initial.unwrap_or_default().or(0.0),
                    &times,
                    deadline,
                ),
                Load::Periodic {
                    omega,
                    mean,
                    harmonics,
                } => transient::periodic(&sys, support, *omega, *mean, harmonics, &times, deadline),
            }
            .map_err(|e| ApiError::from_solver(e, pointer))?;
            let method = match load {
                Load::Transient { .. } => EXACT,
                Load::Periodic { .. } => STEADY,
            };
            let transmitted = system
                .stiffness
                .map(|k| transient::transmitted_force(&sys, k, &solved));
            Ok(answer(method, &sys, times, solved, transmitted))
        },
        Some(figure),
    )
    .await
}

/// A solver parameter's place in the request.
fn pointer(param: &str) -> String {
    load_pointer(param).unwrap_or_else(|| format!("/system/{param}"))
}

fn answer(
    method: &str,
    sys: &crate::solver::sdof::Sdof,
    times: Vec<f64>,
    m: Transient,
    transmitted: Option<Vec<f64>>,
) -> TimeResponse {
    // the checks give at least one instant
    let p = |s: &[f64]| SeriesPeak::from(peak(&times, s).expect("at least one instant"));
    let peaks = TimeResponsePeaks {
        displacement: p(&m.displacement),
        velocity: p(&m.velocity),
        acceleration: p(&m.acceleration),
        absolute_displacement: m.absolute_displacement.as_deref().map(p),
        absolute_acceleration: m.absolute_acceleration.as_deref().map(p),
        transmitted_force: transmitted.as_deref().map(p),
    };
    TimeResponse {
        method: method.into(),
        natural_frequency: FrequencyOut::from_rad_s(sys.omega_n),
        damping_ratio: sys.zeta,
        time_s: times,
        load: m.load,
        displacement: m.displacement,
        velocity: m.velocity,
        acceleration: m.acceleration,
        absolute_displacement: m.absolute_displacement,
        absolute_acceleration: m.absolute_acceleration,
        transmitted_force: transmitted,
        peaks,
    }
}

/// Load, displacement, velocity and acceleration against time (absolute
/// beside relative for a base acceleration), and the transmitted force.
fn figure(r: &TimeResponse) -> crate::api::render::Figure {
    use crate::api::figures::{named, time_figure};
    time_figure(
        format!(
            "SDOF response: ωn = {:.4} Hz, ζ = {:.4}",
            r.natural_frequency.hz, r.damping_ratio
        ),
        &r.time_s,
        vec![
            (
                "Load [N or m/s²]",
                named(vec![("load", Some(r.load.as_slice()))]),
            ),
            (
                "Displacement [m]",
                named(vec![
                    ("x", Some(r.displacement.as_slice())),
                    ("absolute", r.absolute_displacement.as_deref()),
                ]),
            ),
            (
                "Velocity [m/s]",
                named(vec![("ẋ", Some(r.velocity.as_slice()))]),
            ),
            (
                "Acceleration [m/s²]",
                named(vec![
                    ("ẍ", Some(r.acceleration.as_slice())),
                    ("absolute", r.absolute_acceleration.as_deref()),
                ]),
            ),
            (
                "Transmitted force [N]",
                named(vec![("k x + c ẋ", r.transmitted_force.as_deref())]),
            ),
        ],
    )
}
