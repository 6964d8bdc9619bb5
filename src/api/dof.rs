//! `/v1/dof-count`: n = 3r + 2p − N_c (2D) or 6r + 3p − N_c (3D), 5.2.4.

use crate::api::Serialized;
use crate::api::rules::Rule;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::domain::{SpaceDimension, Tally};
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::dof::{self, Dimension, JOINTS, Joint};

/// A kind of connection of the constraint table (5.2.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Roller: 1 (2D), 1 (3D).
    Roller,
    /// Rigid massless link: 1, 1.
    RigidLink,
    /// Pin (2D) / hinge (3D): 2, 5.
    Pin,
    /// Slider (prismatic): 2, 5.
    Slider,
    /// Weld or clamp: 3, 6.
    Weld,
    /// Point contact, no friction or slip: 1, 1.
    PointContact,
    /// Point contact with sticking friction: 2, 3.
    PointContactSticking,
    /// Conformal (line) contact, no friction: 2 (2D only).
    LineContact,
    /// Conformal contact with sticking friction: 3 (2D only).
    LineContactSticking,
    /// Ball and socket: 3 (3D only).
    BallJoint,
    /// Universal joint: 4 (3D only).
    Universal,
    /// Cylindrical joint: 4 (3D only).
    Cylindrical,
}

impl JointKind {
    fn joint(self) -> Joint {
        use JointKind as K;
        match self {
            K::Roller => Joint::Roller,
            K::RigidLink => Joint::RigidLink,
            K::Pin => Joint::Pin,
            K::Slider => Joint::Slider,
            K::Weld => Joint::Weld,
            K::PointContact => Joint::PointContact,
            K::PointContactSticking => Joint::PointContactSticking,
            K::LineContact => Joint::LineContact,
            K::LineContactSticking => Joint::LineContactSticking,
            K::BallJoint => Joint::BallJoint,
            K::Universal => Joint::Universal,
            K::Cylindrical => Joint::Cylindrical,
        }
    }

    fn of(joint: Joint) -> Self {
        use JointKind as K;
        match joint {
            Joint::Roller => K::Roller,
            Joint::RigidLink => K::RigidLink,
            Joint::Pin => K::Pin,
            Joint::Slider => K::Slider,
            Joint::Weld => K::Weld,
            Joint::PointContact => K::PointContact,
            Joint::PointContactSticking => K::PointContactSticking,
            Joint::LineContact => K::LineContact,
            Joint::LineContactSticking => K::LineContactSticking,
            Joint::BallJoint => K::BallJoint,
            Joint::Universal => K::Universal,
            Joint::Cylindrical => K::Cylindrical,
        }
    }
}

/// Joints of one kind.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JointCount {
    pub kind: JointKind,
    /// How many; default 1.
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub count: Option<Tally>,
}

/// `POST /v1/dof-count` request. `constraints` and `joints` may both be
/// given: N_c is then their sum.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DofCountRequest {
    /// 2 or 3.
    pub dimension: SpaceDimension,
    /// r, rigid bodies; default 0.
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub rigid_bodies: Option<Tally>,
    /// p, particles; default 0.
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub particles: Option<Tally>,
    /// N_c counted by hand; default 0.
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub constraints: Option<Tally>,
    /// Connections, each counted by the constraint table.
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false, max_items = 1000)]
    pub joints: Option<Vec<JointCount>>,
}

/// Joints of one kind and the constraints they impose.
#[derive(Debug, Serialize, ToSchema)]
pub struct JointConstraints {
    pub kind: JointKind,
    pub count: u64,
    /// Constraints of one such joint.
    pub constraints_each: u64,
    /// count × constraints_each.
    pub constraints: u64,
}

/// The count.
#[derive(Debug, Serialize, ToSchema)]
pub struct DofCountResponse {
    /// n.
    pub degrees_of_freedom: u64,
    /// N_c in all.
    pub constraints: u64,
    /// 3r + 2p (2D) or 6r + 3p (3D).
    pub coordinates: u64,
    /// The joints given, with their constraints.
    pub joints: Vec<JointConstraints>,
    /// The formula applied, e.g. `n = 3r + 2p − N_c`.
    pub formula: String,
}

fn dof_count_of(req: DofCountRequest) -> Result<DofCountResponse, ApiError> {
    let mut check = Check::new();
    let dim = if req.dimension.get() == 2 {
        Dimension::Two
    } else {
        Dimension::Three
    };
    let count = |c: Option<Tally>| c.map_or(0, Tally::get);
    let r = count(req.rigid_bodies);
    let p = count(req.particles);
    let mut nc = count(req.constraints);
    let joints = req.joints.unwrap_or_default();
    check.len("/joints", joints.len(), 0, 1000);
    let mut out = Vec::with_capacity(joints.len().min(1000));
    for (i, j) in joints.iter().enumerate().take(1000) {
        let n = j.count.map_or(1, Tally::get);
        match j.kind.joint().constraints(dim) {
            Some(each) => {
                nc += n * each;
                out.push(JointConstraints {
                    kind: j.kind,
                    count: n,
                    constraints_each: each,
                    constraints: n * each,
                });
            }
            None => check.rule(
                Rule::Constraints,
                format!("/joints/{i}/kind"),
                format!(
                    "a {:?} joint does not exist in {} dimensions",
                    j.kind,
                    req.dimension.get()
                ),
            ),
        }
    }
    check.finish()?;
    let n = dof::degrees_of_freedom(dim, r, p, nc).map_err(|e| {
        let pointer = if joints.is_empty() {
            "/constraints"
        } else {
            "/joints"
        };
        ApiError::from_solver(e, |_| pointer.into())
    })?;
    Ok(DofCountResponse {
        degrees_of_freedom: n,
        constraints: nc,
        coordinates: dim.coordinates(r, p),
        joints: out,
        formula: dim.formula().into(),
    })
}

/// Counts the degrees of freedom of rigid bodies and particles.
///
/// By the formula of notes 5.2.4, from counted constraints or from joints.
#[utoipa::path(post, path = "/v1/dof-count", tag = "sdof",
    request_body = DofCountRequest,
    responses((status = 200, description = "The count", body = DofCountResponse)))]
pub async fn dof_count(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<DofCountRequest>,
) -> Result<Serialized<DofCountResponse>, ApiError> {
    app.compute_json(move |_, _| dof_count_of(req)).await
}

/// One row of the constraint table.
#[derive(Debug, Serialize, ToSchema)]
pub struct JointRow {
    pub kind: JointKind,
    /// Constraints in 2D (null: no such joint in 2D).
    pub constraints_2d: Option<u64>,
    /// Constraints in 3D (null: no such joint in 3D).
    pub constraints_3d: Option<u64>,
}

/// The constraint table used by `/v1/dof-count` (notes 5.2.4).
///
/// One row per joint kind: the constraints it imposes in 2D and in 3D
/// (null where the joint does not exist in that dimension).
#[utoipa::path(get, path = "/v1/dof-count/joints", tag = "sdof",
    responses((status = 200, description = "Constraints per joint kind", body = Vec<JointRow>)))]
pub async fn joints() -> axum::Json<Vec<JointRow>> {
    axum::Json(
        JOINTS
            .iter()
            .map(|&j| JointRow {
                kind: JointKind::of(j),
                constraints_2d: j.constraints(Dimension::Two),
                constraints_3d: j.constraints(Dimension::Three),
            })
            .collect(),
    )
}
