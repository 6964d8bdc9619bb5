//! `POST /v1/modal/mac`: the modal assurance criterion between two sets of
//! (complex) mode shapes, or of one set with itself (the AutoMAC).

use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::AppState;
use crate::api::common::Limits;
use crate::api::domain::SignedValue;
use crate::api::render::{Accept, Column, Columnar, Table};
use crate::api::rules::Rule;
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::Deadline;
use crate::solver::identify::indicators;
use crate::solver::linalg::C64;

/// Most shapes in a set.
pub const MAX_SHAPES: usize = 200;

/// One mode shape: `re` and, for a complex shape, `im` (default 0). The
/// `shape` of `/v1/modal`'s modes is `{"re": shape}`; `/v1/identify/frf`'s
/// is already `{re, im}`.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ShapeInput {
    #[schema(min_items = 1, max_items = 2000)]
    pub re: Vec<SignedValue>,
    /// As many as `re` (rule `sizes`).
    #[schema(min_items = 1, max_items = 2000)]
    pub im: Option<Vec<SignedValue>>,
}

/// `POST /v1/modal/mac` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MacRequest {
    /// The first set, every shape as long as the first (rule `sizes`) and
    /// not zero (rule `data`).
    #[schema(min_items = 1, max_items = 200)]
    pub a: Vec<ShapeInput>,
    /// The second set, as long as `a`'s shapes; default `a` itself (the
    /// AutoMAC).
    #[schema(min_items = 1, max_items = 200)]
    pub b: Option<Vec<ShapeInput>>,
}

/// The shape of `b` that best matches a shape of `a`.
#[derive(Debug, Serialize, ToSchema)]
pub struct MacMatch {
    /// 0-based index into `b` (into `a` for the AutoMAC, itself excluded).
    pub index: usize,
    pub mac: f64,
}

/// MAC(aᵢ, bⱼ) = |aᵢᴴbⱼ|² / ((aᵢᴴaᵢ)(bⱼᴴbⱼ)).
#[derive(Debug, Serialize, ToSchema)]
pub struct MacResponse {
    /// `mac[i][j]` between `a[i]` and `b[j]`, in [0, 1].
    pub mac: Vec<Vec<f64>>,
    /// Whether `b` was `a` itself.
    pub auto: bool,
    /// Per shape of `a`, the best match in `b` (for the AutoMAC the most
    /// similar other shape; null with a single shape).
    pub best: Vec<Option<MacMatch>>,
}

impl Columnar for MacResponse {
    /// One row per shape of `b`: `mac_a{i}`, the MAC of `a[i]` with each.
    fn take_columns(&mut self) -> Table {
        Table::new(
            std::mem::take(&mut self.mac)
                .into_iter()
                .enumerate()
                .map(|(i, row)| {
                    Column::numbers(format!("mac_a{i}"), "", row).at(format!("/mac/{i}"))
                })
                .collect(),
        )
    }
}

/// The shapes of a set as complex vectors (rules `sizes`, `data`).
fn shapes(check: &mut Check, key: &str, set: &[ShapeInput], n: usize) -> Vec<Vec<C64>> {
    check.len(&format!("/{key}"), set.len(), 1, MAX_SHAPES);
    set.iter()
        .enumerate()
        .map(|(k, s)| {
            if s.re.len() != n {
                check.rule(
                    Rule::Sizes,
                    format!("/{key}/{k}/re"),
                    format!("has {} entries, the first shape of `a` {n}", s.re.len()),
                );
            }
            if let Some(im) = &s.im
                && im.len() != s.re.len()
            {
                check.rule(
                    Rule::Sizes,
                    format!("/{key}/{k}/im"),
                    format!("has {} entries but `re` has {}", im.len(), s.re.len()),
                );
            }
            let v: Vec<C64> = (0..s.re.len())
                .map(|j| {
                    let im =
                        s.im.as_ref()
                            .and_then(|im| im.get(j))
                            .map_or(0.0, |v| v.get());
                    C64::new(s.re[j].get(), im)
                })
                .collect();
            if v.iter().all(|z| z.norm_sqr() == 0.0) {
                check.rule(Rule::Data, format!("/{key}/{k}"), "a zero shape has no MAC");
            }
            v
        })
        .collect()
}

fn mac_of(req: MacRequest, limits: &Limits, deadline: &Deadline) -> Result<MacResponse, ApiError> {
    let mut check = Check::new();
    let n = req.a.first().map_or(0, |s| s.re.len());
    check.len("/a/0/re", n, 1, limits.max_dofs);
    let a = shapes(&mut check, "a", &req.a, n);
    let b = req.b.as_deref().map(|b| shapes(&mut check, "b", b, n));
    check.finish()?;
    let auto = b.is_none();
    let mac = indicators::mac_matrix(&a, b.as_ref().unwrap_or(&a), deadline)
        .map_err(|e| ApiError::from_solver(e, |_| "/a".into()))?;
    let best = mac
        .iter()
        .enumerate()
        .map(|(i, row)| {
            row.iter()
                .enumerate()
                .filter(|&(j, _)| !(auto && j == i))
                .max_by(|x, y| x.1.total_cmp(y.1))
                .map(|(index, &mac)| MacMatch { index, mac })
        })
        .collect();
    Ok(MacResponse { mac, auto, best })
}

/// The modal assurance criterion of two sets of mode shapes.
///
/// MAC(aᵢ, bⱼ) = |aᵢᴴbⱼ|² / ((aᵢᴴaᵢ)(bⱼᴴbⱼ)) for every pair (complex
/// shapes conjugated), or of one set with itself (the AutoMAC), and each
/// shape's best match. JSON, or the matrix as CSV or an Arrow stream.
#[utoipa::path(post, path = "/v1/modal/mac", tag = "mdof",
    request_body = MacRequest,
    responses((status = 200, description = "The MAC matrix",
        content(
            (MacResponse = "application/json"),
            (String = "text/csv"),
            (crate::api::render::ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn mac(
    State(app): State<AppState>,
    accept: Accept,
    ApiJson(req): ApiJson<MacRequest>,
) -> Result<Response, ApiError> {
    let job = move |limits: &Limits, deadline: &Deadline| mac_of(req, limits, deadline);
    app.compute_negotiated(&accept, job, Some(figure)).await
}

/// The MAC matrix as a heat map, `a` down, `b` across.
fn figure(r: &MacResponse) -> crate::api::render::Figure {
    let (rows, columns) = if r.auto {
        ("shape of a [index]", "shape of a [index]")
    } else {
        ("shape of a [index]", "shape of b [index]")
    };
    crate::api::render::Figure {
        title: if r.auto { "AutoMAC" } else { "MAC" }.into(),
        x_label: columns.into(),
        log_x: false,
        panels: vec![crate::api::figures::mac_cells(&r.mac, rows, columns)],
    }
}
