//! `/v1/modal` and `/v1/mdof/*`: modes, free and forced response, sweeps
//! (notes 5.2.3, 5.6).

pub mod forced_response;
pub mod free_response;
pub mod frequency_sweep;
pub mod input;
pub mod mac;
pub mod modal;
pub mod response;
pub mod springs;
pub mod warnings;

use axum::extract::State;
use axum::response::Response;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use self::input::{ForceInput, ModelInput};
use super::AppState;
use super::common::{Count, FrequencyGrid, FrequencyOut, Limits};
use super::render::{self, Accept, Column, Curve, Figure, Marker, Panel, Table};
use super::rules::Rule;

use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::linalg::C64;
use crate::solver::mdof::{Model, sweep};
use crate::solver::sweep_quantity_power;
use crate::solver::{Deadline, rad_s_to_hz};

/// Maps solver parameter names to pointers of an MDOF request.
pub(crate) fn mdof_pointer(param: &str) -> String {
    match param {
        "frequency" | "the dynamic stiffness" => "/frequency".into(),
        "the mass matrix" => "/model/mass".into(),
        "model" | "the matrix" | "the stiffness matrix" => "/model".into(),
        other => format!("/model/{other}"),
    }
}

fn solver_err(e: crate::solver::SolverError) -> ApiError {
    ApiError::from_solver(e, mdof_pointer)
}

/// The model, and the force on it (checked only against a valid model).
fn checked_model_and_force(
    model: &ModelInput,
    force: &ForceInput,
    check: &mut Check,
    limits: &Limits,
) -> (Option<Model>, DVector<C64>) {
    let model = checked_model(model, check, limits);
    let f = match &model {
        Some(m) => force.check(check, "/force", m.dofs()),
        None => DVector::zeros(0),
    };
    (model, f)
}

/// The DOFs an answer reports (`/outputs`): all by default, else each
/// index below the model's DOF count ([`Rule::Indices`]), 1..=--max-dofs
/// of them.
pub(crate) fn checked_outputs(
    outputs: Option<&[Count]>,
    model: Option<&Model>,
    check: &mut Check,
    limits: &Limits,
) -> Vec<usize> {
    let Some(model) = model else {
        return Vec::new();
    };
    let n = model.dofs();
    let Some(o) = outputs else {
        return (0..n).collect();
    };
    check.len("/outputs", o.len(), 1, limits.max_dofs);
    dof_indices(check, "/outputs", o, n)
}

/// The DOF indices of the list at `p`, each below the model's `n` DOFs
/// ([`Rule::Indices`]).
pub(crate) fn dof_indices(check: &mut Check, p: &str, list: &[Count], n: usize) -> Vec<usize> {
    for (i, d) in list.iter().enumerate() {
        if d.0 >= n {
            check.rule(
                Rule::Indices,
                format!("{p}/{i}"),
                format!(
                    "DOF {} is out of range: the model has {n} DOFs (0-based)",
                    d.0
                ),
            );
        }
    }
    list.iter().map(|d| d.0).collect()
}

pub(crate) fn checked_model(
    model: &ModelInput,
    check: &mut Check,
    limits: &Limits,
) -> Option<Model> {
    let sizes = input::ModelSizes {
        dofs: limits.max_dofs,
        springs: limits.max_springs,
    };
    model.check(check, "/model", sizes)
}
