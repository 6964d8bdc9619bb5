//! `POST /v1/mdof/response`: a many-DOF model under a load that is any
//! function of time, as a force spread over the DOFs or as an acceleration
//! of the support.

use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::free_response::{InitialVectors, dofs_by_samples, vector_or};
use super::input::ModelInput;
use super::*;
use crate::api::AppState;
use crate::api::common::PositiveFrequency;
use crate::api::common::{Count, Limits, TimeGrid};
use crate::api::domain::{SignedValue, TimeValue};
use crate::api::load::{Load, LoadInput, LoadPoint, instants, load_pointer, periodic_rules};
use crate::api::render::{Accept, ArrowStream, Columnar};
use crate::api::rules::Rule;
use crate::api::sdof::response::SeriesPeak;
use crate::http::json::ApiRecords;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::Deadline;
use crate::solver::mdof::Model;
use crate::solver::mdof::periodic::periodic;
use crate::solver::mdof::transient::{self, Distribution};
use crate::solver::response::input::Input;
use crate::solver::response::peak;

/// `POST /v1/mdof/response` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MdofResponseRequest {
    pub model: ModelInput,
    /// What the load is; default `force`.
    pub input: Option<LoadPoint>,
    /// The load's time history f(t), spread over the DOFs by
    /// `distribution`; a `periodic` load's answer is its steady state. Or
    /// give `forces` (rule `load`: exactly one of the two).
    pub load: Option<LoadInput>,
    /// A force record of its own on each of several DOFs, on shared
    /// instants (forces only: not with a base acceleration or a
    /// `distribution`, rule `load`).
    pub forces: Option<ForceRecords>,
    /// One factor per DOF: the force on DOF j is pⱼ f(t) (needed for a
    /// force); for a base acceleration each DOF's displacement per unit of
    /// the support's (default 1 on every DOF).
    #[schema(max_items = 2000)]
    pub distribution: Option<Vec<SignedValue>>,
    /// x and ẋ per DOF at the load's start (relative to the support for a
    /// base acceleration); default at rest.
    pub initial: Option<InitialVectors>,
    /// The instants, none before the load's start (rule `order`); default a
    /// record's own instants (needed otherwise).
    pub time: Option<TimeGrid>,
    /// DOFs to report (0-based); default all.
    #[schema(value_type = Option<Vec<super::input::DenseDofIndexDoc>>, min_items = 1, max_items = 2000)]
    pub outputs: Option<Vec<Count>>,
}

impl crate::http::json::Records for MdofResponseRequest {}

/// Force records, one per DOF of `dofs`, sampled together.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ForceRecords {
    /// Instants [s], strictly increasing (rule `order`); or give
    /// `sample_rate`.
    #[schema(min_items = 2, max_items = 1_000_000)]
    pub time_s: Option<Vec<TimeValue>>,
    /// Samples per second, from t = 0; or give `time_s`.
    pub sample_rate: Option<PositiveFrequency>,
    /// The DOFs the records act on (0-based, each once, rule `indices`);
    /// default every DOF, in order.
    #[schema(value_type = Option<Vec<super::input::DenseDofIndexDoc>>, min_items = 1, max_items = 2000)]
    pub dofs: Option<Vec<Count>>,
    /// `values[k][sample]` [N]: the force on DOF `dofs[k]`, linear between
    /// samples; one record per DOF, all as long as the instants (rule
    /// `sizes`), at most --max-samples values in all (rule `cost`).
    #[schema(value_type = Vec<ForceRecordDoc>, min_items = 1, max_items = 2000)]
    pub values: Vec<Vec<SignedValue>>,
}

/// One DOF's force record [N] (at most --max-samples values).
#[derive(Deserialize, ToSchema)]
#[schema(as = ForceRecord, min_items = 2, max_items = 1_000_000)]
pub struct ForceRecordDoc(pub Vec<SignedValue>);

/// The response per reported DOF.
#[derive(Debug, Serialize, ToSchema)]
pub struct MdofResponse {
    /// How it was computed.
    pub method: String,
    /// Instants [s].
    pub time_s: Vec<f64>,
    /// f(t) at each instant (`null` for `forces`, each its own record).
    pub load: Option<Vec<f64>>,
    /// The DOFs reported, in the order of the series.
    pub dofs: Vec<usize>,
    /// `displacement[k][sample]` [m] of DOF `dofs[k]` (relative to the
    /// support for a base acceleration).
    pub displacement: Vec<Vec<f64>>,
    /// `velocity[k][sample]` [m/s].
    pub velocity: Vec<Vec<f64>>,
    /// `acceleration[k][sample]` [m/s²].
    pub acceleration: Vec<Vec<f64>>,
    /// Base acceleration only: each DOF's absolute acceleration [m/s²].
    pub absolute_acceleration: Option<Vec<Vec<f64>>>,
    /// The extreme samples of each reported DOF's displacement.
    pub peak_displacement: Vec<SeriesPeak>,
    /// … of its velocity.
    pub peak_velocity: Vec<SeriesPeak>,
    /// … of its acceleration (relative to the support for a base
    /// acceleration).
    pub peak_acceleration: Vec<SeriesPeak>,
    /// … of its absolute acceleration (base acceleration only).
    pub peak_absolute_acceleration: Option<Vec<SeriesPeak>>,
    /// rᵀ(K x + C ẋ) [N], the force the model puts on its support, r each
    /// DOF's motion with the support (`distribution` for a base
    /// acceleration, 1 each for a force: DOFs along one direction, for
    /// which it is the force in the springs and dashpots to the ground).
    pub transmitted_force: Vec<f64>,
    /// The extreme samples of `transmitted_force`.
    pub peak_transmitted_force: SeriesPeak,
}

impl Columnar for MdofResponse {
    /// `time_s`, `load` (when there is one) and `transmitted_force`, then
    /// `{quantity}_dof{j}` per DOF reported.
    fn take_columns(&mut self) -> Table {
        let mut cols = vec![Column::field(
            "time_s",
            "s",
            std::mem::take(&mut self.time_s),
        )];
        if let Some(load) = self.load.take() {
            cols.push(Column::field("load", "N or m/s²", load));
        }
        cols.push(Column::field(
            "transmitted_force",
            "N",
            std::mem::take(&mut self.transmitted_force),
        ));
        for (name, unit, series) in [
            ("displacement", "m", std::mem::take(&mut self.displacement)),
            ("velocity", "m/s", std::mem::take(&mut self.velocity)),
            (
                "acceleration",
                "m/s²",
                std::mem::take(&mut self.acceleration),
            ),
            (
                "absolute_acceleration",
                "m/s²",
                self.absolute_acceleration.take().unwrap_or_default(),
            ),
        ] {
            for (k, (d, x)) in self.dofs.iter().zip(series).enumerate() {
                let column = Column::numbers(format!("{name}_dof{d}"), unit, x);
                cols.push(column.at(format!("/{name}/{k}")));
            }
        }
        Table::new(cols)
    }
}

fn response_of(
    req: MdofResponseRequest,
    limits: &Limits,
    deadline: &Deadline,
) -> Result<MdofResponse, ApiError> {
    let mut check = Check::new();
    let model = checked_model(&req.model, &mut check, limits);
    let n = model.as_ref().map_or(0, Model::dofs);
    let point = req.input.unwrap_or_default();
    let base = point == LoadPoint::BaseAcceleration;
    let (load, distribution) = match (&req.load, &req.forces) {
        (Some(l), None) => (
            l.check(&mut check, "/load", limits, base),
            distribution(&mut check, point, req.distribution.as_ref(), n),
        ),
        (None, Some(f)) => {
            let given = req.distribution.is_some();
            forces(&mut check, f, point, given, model.as_ref(), limits)
        }
        _ => {
            check.rule(
                Rule::Load,
                "/load",
                "give exactly one of `load` and `forces`",
            );
            (None, None)
        }
    };
    let initial = req.initial.as_ref();
    let x0 = vector_or(
        &mut check,
        "/initial/displacement",
        initial.and_then(|i| i.displacement.as_ref()),
        n,
        0.0,
    );
    let v0 = vector_or(
        &mut check,
        "/initial/velocity",
        initial.and_then(|i| i.velocity.as_ref()),
        n,
        0.0,
    );
    let times = match (&req.time, &load) {
        (Some(grid), _) => grid.expand(&mut check, "/time", limits),
        (
            None,
            Some(Load::Transient {
                instants: Some(t), ..
            }),
        ) => t.clone(),
        (None, None) => Vec::new(),
        (None, Some(_)) => {
            check.rule(
                Rule::Load,
                "/time",
                "needed with a built-in load (a record's instants are the default)",
            );
            Vec::new()
        }
    };
    let dofs = checked_outputs(req.outputs.as_deref(), model.as_ref(), &mut check, limits);
    periodic_rules(
        &mut check,
        load.as_ref(),
        initial.is_some(),
        times.len(),
        dofs.len(),
    );
    let values = dofs.len().saturating_mul(4).saturating_mul(times.len());
    dofs_by_samples(&mut check, n, times.len(), limits);
    check.answer_size("/outputs", values, limits.answer_budget());
    let (model, load, distribution) = check.finish_with(
        model
            .zip(load)
            .zip(distribution)
            .map(|((m, l), d)| (m, l, d)),
    )?;
    let m = match load {
        Load::Transient { input, start, .. } => transient::transient(
            &model,
            &distribution,
            &input,
            start,
            (&x0, &v0),
            &times,
            &dofs,
            deadline,
        ),
        Load::Periodic {
            omega,
            mean,
            harmonics,
        } => periodic(
            &model,
            &distribution,
            omega,
            mean,
            &harmonics,
            &times,
            &dofs,
            deadline,
        ),
    }
    .map_err(|e| ApiError::from_solver(e, pointer))?;
    // the extreme samples of each series
    let peaks = |series: &[Vec<f64>]| -> Vec<SeriesPeak> {
        series
            .iter()
            .filter_map(|x| peak(&times, x).map(SeriesPeak::from))
            .collect()
    };
    Ok(MdofResponse {
        peak_displacement: peaks(&m.displacement),
        peak_velocity: peaks(&m.velocity),
        peak_acceleration: peaks(&m.acceleration),
        peak_absolute_acceleration: m.absolute_acceleration.as_deref().map(peaks),
        method: m.method.name(),
        load: match distribution {
            Distribution::Forces(_) => None,
            _ => m.load.into_iter().next(),
        },
        displacement: m.displacement,
        velocity: m.velocity,
        acceleration: m.acceleration,
        absolute_acceleration: m.absolute_acceleration,
        peak_transmitted_force: peak(&times, &m.transmitted_force)
            .map(SeriesPeak::from)
            .ok_or_else(|| ApiError::internal("a response without samples"))?,
        transmitted_force: m.transmitted_force,
        dofs,
        time_s: times,
    })
}

/// A solver parameter's place in the request.
fn pointer(param: &str) -> String {
    load_pointer(param).unwrap_or_else(|| mdof_pointer(param))
}

/// A many-DOF model under any load in time.
///
/// JSON, or its series as `text/csv`, an Arrow stream or an SVG plot.
#[utoipa::path(post, path = "/v1/mdof/response", tag = "mdof",
    request_body(content(
        (MdofResponseRequest = "application/json"),
        (ArrowStream = "application/vnd.apache.arrow.stream"),
        (crate::api::render::CsvRecords = "text/csv"))),
    responses((status = 200, description = "The motion on the instants",
        content(
            (MdofResponse = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn response(
    State(app): State<AppState>,
    accept: Accept,
    ApiRecords(req): ApiRecords<MdofResponseRequest>,
) -> Result<Response, ApiError> {
    let job = move |limits: &Limits, deadline: &Deadline| response_of(req, limits, deadline);
    app.compute_negotiated(&accept, job, Some(figure)).await
}

/// The load, and each reported DOF's displacement, velocity and
/// acceleration (absolute for a base acceleration) against time.
fn figure(r: &MdofResponse) -> crate::api::render::Figure {
    use crate::api::figures::{by_dof, time_figure};
    let acceleration = r.absolute_acceleration.as_ref().unwrap_or(&r.acceleration);
    let label = if r.absolute_acceleration.is_some() {
        "Absolute acceleration [m/s²]"
    } else {
        "Acceleration [m/s²]"
    };
    let mut panels = Vec::with_capacity(4);
    if let Some(load) = &r.load {
        panels.push(("Load [N or m/s²]", vec![("load".into(), load.as_slice())]));
    }
    panels.extend([
        ("Displacement [m]", by_dof(&r.dofs, &r.displacement)),
        ("Velocity [m/s]", by_dof(&r.dofs, &r.velocity)),
        (label, by_dof(&r.dofs, acceleration)),
    ]);
    time_figure("Response to the load".into(), &r.time_s, panels)
}

/// Forces per DOF (`/forces`): a record on each of its `dofs` (default
/// every DOF, in order), on shared instants; only as forces and without a
/// `distribution` (rule `load`), at most --max-samples values in all (rule
/// `cost`).
fn forces(
    check: &mut Check,
    f: &ForceRecords,
    point: LoadPoint,
    distribution_given: bool,
    model: Option<&Model>,
    limits: &Limits,
) -> (Option<Load>, Option<Distribution>) {
    if point == LoadPoint::BaseAcceleration {
        check.rule(
            Rule::Load,
            "/input",
            "`forces` are forces: give a base acceleration as `load`",
        );
    }
    if distribution_given {
        check.rule(
            Rule::Load,
            "/distribution",
            "`forces` act on their own DOFs (`forces.dofs`): no distribution",
        );
    }
    let n = model.map_or(0, Model::dofs);
    let dofs = match &f.dofs {
        None => (0..n).collect(),
        Some(d) if model.is_some() => dof_indices(check, "/forces/dofs", d, n),
        Some(_) => Vec::new(),
    };
    let mut seen = std::collections::HashSet::new();
    if let Some(i) = dofs.iter().position(|d| !seen.insert(*d)) {
        check.rule(
            Rule::Indices,
            format!("/forces/dofs/{i}"),
            format!("DOF {} has a record already", dofs[i]),
        );
    }
    if model.is_some() && f.values.len() != dofs.len() {
        check.rule(
            Rule::Sizes,
            "/forces/values",
            format!("has {} records for {} DOFs", f.values.len(), dofs.len()),
        );
    }
    let samples = f.values.first().map_or(0, Vec::len);
    check.len("/forces/values/0", samples, 2, limits.max_samples);
    for (k, v) in f.values.iter().enumerate().skip(1) {
        if v.len() != samples {
            check.rule(
                Rule::Sizes,
                format!("/forces/values/{k}"),
                format!("has {} samples, the first record {samples}", v.len()),
            );
        }
    }
    let total = samples.saturating_mul(f.values.len());
    if total > limits.max_samples {
        check.rule(
            Rule::Cost,
            "/forces/values",
            format!(
                "{} records of {samples} samples are {total} values, over --max-samples ({})",
                f.values.len(),
                limits.max_samples
            ),
        );
    }
    let times = instants(
        check,
        "/forces",
        f.time_s.as_deref(),
        f.sample_rate.as_ref(),
        samples,
    );
    let (Some(times), true) = (times, check.is_ok()) else {
        return (None, None);
    };
    let load = Load::Transient {
        start: times[0],
        instants: Some(times.clone()),
        input: Input::Sampled {
            times,
            values: f
                .values
                .iter()
                .map(|v| crate::api::domain::values(v))
                .collect(),
        },
    };
    (Some(load), Some(Distribution::Forces(dofs)))
}

/// Where a load acts on `n` DOFs (`/distribution`): a force needs its
/// factor on each DOF ([`Rule::Load`]); a base acceleration moves each DOF
/// with the support by its factor, 1 by default.
pub(crate) fn distribution(
    check: &mut Check,
    point: LoadPoint,
    given: Option<&Vec<SignedValue>>,
    n: usize,
) -> Option<Distribution> {
    match (point, given) {
        (LoadPoint::Force, None) => {
            check.rule(
                Rule::Load,
                "/distribution",
                "a force needs its factor on each DOF",
            );
            None
        }
        (LoadPoint::Force, d) => Some(Distribution::Force(vector_or(
            check,
            "/distribution",
            d,
            n,
            0.0,
        ))),
        (LoadPoint::BaseAcceleration, d) => Some(Distribution::Base(vector_or(
            check,
            "/distribution",
            d,
            n,
            1.0,
        ))),
    }
}
