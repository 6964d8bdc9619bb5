//! `POST /v1/modal`: undamped and damped modes, dense or sparse (5.6.2).

use crate::api::render::{Accept, ArrowStream, Columnar};
use crate::api::rules::Rule;
use axum::extract::State;
use axum::http::Extensions;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::input::{ModelInput, ModelSizes};
use super::*;
use crate::api::AppState;
use crate::api::common::{ComplexNumber, ComplexVector, Count, FrequencyOut, Limits};

use crate::http::json::{ApiRecords, Parsed};
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::Deadline;
use crate::solver::mdof::modal::{self, Normalization};
use crate::solver::mdof::sparse;

/// Scaling of the mode shapes.
#[derive(Debug, Clone, Copy, Default, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum NormalizationInput {
    /// φᵀMφ = 1 (the default).
    #[default]
    Mass,
    /// Largest |component| = 1.
    Max,
    /// Euclidean norm 1.
    Unit,
}

impl From<NormalizationInput> for Normalization {
    fn from(n: NormalizationInput) -> Self {
        match n {
            NormalizationInput::Mass => Normalization::Mass,
            NormalizationInput::Max => Normalization::Max,
            NormalizationInput::Unit => Normalization::Unit,
        }
    }
}

/// `POST /v1/modal` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ModalRequest {
    pub model: ModelInput,
    /// Only the k lowest modes; default all. A lumped model of more than 500
    /// DOFs with `modes` takes the sparse path (up to --max-sparse-dofs).
    #[schema(value_type = Option<usize>, minimum = 1, maximum = 200000)]
    pub modes: Option<Count>,
    /// Default `mass`.
    pub normalization: Option<NormalizationInput>,
    /// Default true; false leaves `shape` out of every mode and damped mode
    /// (the frequencies, modal masses and flags stay), so the answer's size
    /// limit (--max-answer-bytes) counts no shapes.
    pub shapes: Option<bool>,
}

/// A large model's masses and springs may come as Arrow or CSV columns.
impl crate::http::json::Records for ModalRequest {}

impl ModalRequest {
    /// Whether the answer carries the mode shapes.
    fn with_shapes(&self) -> bool {
        self.shapes.unwrap_or(true)
    }
}

/// An undamped mode.
#[derive(Debug, Serialize, ToSchema)]
pub struct ModeOut {
    /// 1-based, ascending in ω².
    pub index: usize,
    /// ω (0 for a rigid-body mode); null when unstable.
    pub natural_frequency: Option<FrequencyOut>,
    /// 2π/ω [s]; null for rigid-body and unstable modes.
    pub period_s: Option<f64>,
    /// Eigenvalue λ = ω² [rad²/s²] of K φ = λ M φ (real part if complex).
    pub eigenvalue: f64,
    /// Mode shape, sign fixed so its first largest component is positive
    /// (absent with `shapes: false`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shape: Option<Vec<f64>>,
    /// φᵀMφ [kg·(shape unit)²].
    pub modal_mass: f64,
    /// φᵀKφ [N/m·(shape unit)²].
    pub modal_stiffness: f64,
    /// λ < 0 or complex: the motion grows.
    pub unstable: bool,
    /// α of e^{αt} for an unstable mode [1/s].
    pub growth_rate: Option<f64>,
    /// A rigid-body mode (ω = 0).
    pub rigid_body: bool,
}

/// A damped (complex) mode of the state form.
#[derive(Debug, Serialize, ToSchema)]
pub struct DampedModeOut {
    /// 1-based, ascending in |λ|.
    pub index: usize,
    /// λ [1/s]: x ~ e^{λt}.
    pub eigenvalue: ComplexNumber,
    /// |λ|; null for a real (overdamped) eigenvalue.
    pub natural_frequency: Option<FrequencyOut>,
    /// Im λ; null for a real eigenvalue.
    pub damped_natural_frequency: Option<FrequencyOut>,
    /// −Re λ/|λ|; null for a real eigenvalue.
    pub damping_ratio: Option<f64>,
    /// −Re λ [1/s].
    pub decay_rate: f64,
    /// Whether λ is complex (the mode oscillates).
    pub oscillatory: bool,
    /// Displacement part of the eigenvector, largest component 1 (absent
    /// with `shapes: false`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shape: Option<ComplexVector>,
}

/// Modal analysis.
#[derive(Debug, Serialize, ToSchema)]
pub struct ModalResponse {
    pub dof_count: usize,
    /// `symmetric` (Cholesky-reduced, M-orthonormal) or `general`.
    pub method: String,
    pub modes: Vec<ModeOut>,
    /// Present when the model has damping.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damped_modes: Option<Vec<DampedModeOut>>,
    /// Repeated or defective eigenvalues, complex pairs, overdamped modes.
    pub warnings: Vec<String>,
}

/// Lumped models above this size with `modes` take the sparse path.
const SPARSE_ABOVE: usize = 500;

/// The k lowest modes of a large lumped model by shift-invert thick-restart
/// Lanczos.
fn sparse_modal(
    req: &ModalRequest,
    limits: &Limits,
    deadline: &Deadline,
) -> Result<ModalResponse, ApiError> {
    let mut check = Check::new();
    let parts = req.model.lumped_parts(
        &mut check,
        "/model",
        input::ModelSizes {
            dofs: limits.max_sparse_dofs,
            springs: limits.max_springs,
        },
    );
    let k = req.modes.map_or(0, |c| c.0);
    if let Some((m, _)) = &parts
        && (k == 0 || k > m.len())
    {
        check.rule(
            Rule::Indices,
            "/modes",
            format!("must be between 1 and the number of DOFs ({})", m.len()),
        );
    }
    if let Some((m, _)) = &parts {
        let shape = if req.with_shapes() { m.len() } else { 0 };
        check.answer_size("/modes", k.saturating_mul(shape), limits.answer_budget());
    }
    let (masses, springs) = check.finish_with(parts)?;
    let lumped = sparse::Lumped {
        masses: &masses,
        springs: &springs,
    };
    let lowest = sparse::lowest_modes(&lumped, k, limits.max_factor_nonzeros(), deadline)
        .map_err(solver_err)?;
    let mut warnings = vec![format!(
        "the {k} lowest modes of {} DOFs by shift-invert thick-restart Lanczos on a sparse Cholesky factorization, {}",
        masses.len(),
        if lowest.count_confirmed {
            "their count confirmed by the inertia of K − σM (Sturm check)"
        } else {
            "their count NOT confirmed: the LDLᵀ of K − σM met a zero pivot, so an eigenvalue below the highest one returned may be missing"
        }
    )];
    let found = lowest.modes;
    if req.model.has_damping() {
        warnings.push("damped modes are not computed on the sparse path: ask for all modes of a model with at most 500 DOFs".into());
    }
    let norm: Normalization = req.normalization.unwrap_or_default().into();
    let scale = found.iter().map(|m| m.eigenvalue.abs()).fold(0.0, f64::max);
    let values: Vec<(f64, f64)> = found.iter().map(|m| (m.eigenvalue, 0.0)).collect();
    let repeated = modal::repeated_eigenvalue_warnings(&values, scale, true);
    warnings.extend(warnings::all_worded(&repeated));
    let lam_max = lumped.eigenvalue_bound();
    let modes = found
        .into_iter()
        .enumerate()
        .map(|(i, m)| {
            let rigid = modal::is_rigid(m.eigenvalue, lam_max);
            let lam = if rigid { 0.0 } else { m.eigenvalue };
            let shape = lumped.normalize(m.shape, norm);
            let omega = (lam >= 0.0).then(|| lam.sqrt());
            ModeOut {
                index: i + 1,
                natural_frequency: omega.map(FrequencyOut::from_rad_s),
                period_s: omega
                    .filter(|&w| w > 0.0)
                    .map(|w| std::f64::consts::TAU / w),
                eigenvalue: lam,
                modal_mass: lumped.modal_mass(&shape),
                modal_stiffness: lumped.modal_stiffness(&shape),
                shape: req.with_shapes().then(|| shape.iter().copied().collect()),
                unstable: lam < 0.0,
                growth_rate: (lam < 0.0).then(|| (-lam).sqrt()),
                rigid_body: rigid,
            }
        })
        .collect();
    Ok(ModalResponse {
        dof_count: masses.len(),
        method: "sparse shift-invert Lanczos".into(),
        modes,
        damped_modes: None,
        warnings,
    })
}

/// The largest model a `/v1/modal` request answered on the server itself
/// may have.
const SMALL: ModelSizes = ModelSizes {
    dofs: 8,
    springs: 64,
};

/// The largest body of such a request: parsing it is bounded too.
const SMALL_BODY: usize = 4096;

/// Whether a `/v1/modal` body is answered on the server itself: at most
/// [`SMALL_BODY`] bytes of a request that parses and whose model has at
/// most [`SMALL`] DOFs and springs. Its cost is then bounded by
/// construction: the handler's checks read at most those bytes, and what
/// passes them is a dense eigenproblem of at most 8 DOFs (16 states when
/// damped) with finite entries, solved by Jacobi sweeps and faer's
/// eigensolvers (n < 300: no LAPACK), whose sweeps and QR iterations are
/// capped (they answer no-convergence rather than loop). Anything else
/// goes to a worker. A small request is left parsed in `extensions`, for
/// the handler.
pub fn is_small(body: &[u8], extensions: &mut Extensions) -> bool {
    if body.len() > SMALL_BODY {
        return false;
    }
    let Ok(req) = crate::http::json::parse::<ModalRequest>(body) else {
        return false;
    };
    let small = req.model.within(SMALL);
    if small {
        extensions.insert(Parsed::new(req));
    }
    small
}

/// The modes a request asks for: by the sparse path for the lowest few of
/// a large lumped model, else by the dense analysis.
fn modal_of(
    req: ModalRequest,
    limits: &Limits,
    deadline: &Deadline,
) -> Result<ModalResponse, ApiError> {
    if req.modes.is_some() && req.model.lumped_above(SPARSE_ABOVE) {
        return sparse_modal(&req, limits, deadline);
    }
    let mut check = Check::new();
    let model = checked_model(&req.model, &mut check, limits);
    if let (Some(k), Some(m)) = (req.modes, &model)
        && (k.0 == 0 || k.0 > m.dofs())
    {
        check.rule(
            Rule::Indices,
            "/modes",
            format!("must be between 1 and the number of DOFs ({})", m.dofs()),
        );
    }
    if let Some(m) = &model {
        let n = m.dofs();
        let k = req.modes.map_or(n, |c| c.0);
        // shapes of the modes, and of the 2n damped modes (re and im)
        let shape = if req.with_shapes() { n } else { 0 };
        let damped = if m.damping.is_some() {
            4 * n * shape
        } else {
            0
        };
        let pointer = if req.modes.is_some() {
            "/modes"
        } else {
            "/model"
        };
        check.answer_size(
            pointer,
            k.saturating_mul(shape).saturating_add(damped),
            limits.answer_budget(),
        );
    }
    let model = check.finish_with(model)?;
    let norm: Normalization = req.normalization.unwrap_or_default().into();
    let r = modal::undamped(&model, req.modes.map(|c| c.0), norm).map_err(solver_err)?;
    let mut notes = r.warnings;
    let modes = r
        .modes
        .iter()
        .enumerate()
        .map(|(i, m)| ModeOut {
            index: i + 1,
            natural_frequency: m.omega.map(FrequencyOut::from_rad_s),
            period_s: m
                .omega
                .filter(|&w| w > 0.0 && m.growth_rate.is_none())
                .map(|w| std::f64::consts::TAU / w),
            eigenvalue: m.eigenvalue,
            shape: req.with_shapes().then(|| m.shape.iter().copied().collect()),
            modal_mass: m.modal_mass,
            modal_stiffness: m.modal_stiffness,
            unstable: m.growth_rate.is_some(),
            growth_rate: m.growth_rate,
            rigid_body: m.rigid,
        })
        .collect();
    let damped_modes = match model.damping {
        None => None,
        Some(_) => {
            let d = modal::damped(&model, &mut notes).map_err(solver_err)?;
            Some(
                d.iter()
                    .enumerate()
                    .map(|(i, m)| DampedModeOut {
                        index: i + 1,
                        eigenvalue: ComplexNumber {
                            re: m.eigenvalue.re,
                            im: m.eigenvalue.im,
                        },
                        natural_frequency: m.omega_n.map(FrequencyOut::from_rad_s),
                        damped_natural_frequency: m.omega_d.map(FrequencyOut::from_rad_s),
                        damping_ratio: m.zeta,
                        decay_rate: m.decay_rate,
                        oscillatory: m.oscillatory,
                        shape: req.with_shapes().then(|| ComplexVector::of(&m.shape)),
                    })
                    .collect(),
            )
        }
    };
    Ok(ModalResponse {
        dof_count: model.dofs(),
        method: if r.symmetric { "symmetric" } else { "general" }.into(),
        modes,
        damped_modes,
        warnings: warnings::all_worded(&notes),
    })
}

impl Columnar for ModalResponse {
    /// One row per DOF: `dof`, `shape_mode{i}` per mode, and
    /// `shape_re_damped{i}`, `shape_im_damped{i}` per damped mode (no rows
    /// without shapes).
    fn take_columns(&mut self) -> Table {
        let mut cols = Vec::new();
        for (k, m) in self.modes.iter_mut().enumerate() {
            if let Some(shape) = m.shape.take() {
                let column = Column::numbers(format!("shape_mode{}", m.index), "", shape);
                cols.push(column.at(format!("/modes/{k}/shape")));
            }
        }
        for (k, m) in self.damped_modes.iter_mut().flatten().enumerate() {
            if let Some(ComplexVector { re, im }) = m.shape.take() {
                let (i, at) = (m.index, format!("/damped_modes/{k}/shape"));
                let re = Column::numbers(format!("shape_re_damped{i}"), "", re);
                let im = Column::numbers(format!("shape_im_damped{i}"), "", im);
                cols.push(re.at(format!("{at}/re")));
                cols.push(im.at(format!("{at}/im")));
            }
        }
        if !cols.is_empty() {
            cols.insert(0, Column::indices("dof", 0..self.dof_count));
        }
        Table::new(cols)
    }
}

/// Natural frequencies, mode shapes, and damped complex modes.
///
/// JSON, or its mode shapes as `text/csv`, an Arrow stream or an SVG plot.
/// A large lumped model may come as an Arrow stream (its masses and its
/// springs' table as columns).
#[utoipa::path(post, path = "/v1/modal", tag = "mdof",
    request_body(content(
        (ModalRequest = "application/json"),
        (ArrowStream = "application/vnd.apache.arrow.stream"),
        (crate::api::render::CsvRecords = "text/csv"))),
    responses((status = 200, description = "The modes",
        content(
            (ModalResponse = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn modal(
    State(app): State<AppState>,
    accept: Accept,
    ApiRecords(req): ApiRecords<ModalRequest>,
) -> Result<Response, ApiError> {
    let job = move |limits: &Limits, deadline: &Deadline| modal_of(req, limits, deadline);
    app.compute_negotiated(&accept, job, Some(figure)).await
}

/// Modes drawn in the figure of mode shapes at most.
const FIGURE_MODES: usize = 8;

/// The lowest modes' shapes along the DOFs (none with `shapes: false`).
fn figure(r: &ModalResponse) -> render::Figure {
    let dofs: Vec<f64> = (0..r.dof_count).map(|d| d as f64).collect();
    let curves: Vec<(String, &[f64])> = r
        .modes
        .iter()
        .take(FIGURE_MODES)
        .filter_map(|m| {
            let shape = m.shape.as_deref()?;
            let f = m.natural_frequency.as_ref().map_or(0.0, |f| f.hz);
            Some((format!("mode {}: {:.4} Hz", m.index, f), shape))
        })
        .collect();
    let mut panel = crate::api::figures::panel("Shape φ [as normalized]", &dofs, &curves);
    panel.log_y = false;
    render::Figure {
        title: format!(
            "Mode shapes, the {} lowest of {}",
            curves.len(),
            r.modes.len()
        ),
        x_label: "DOF".into(),
        log_x: false,
        panels: vec![panel],
    }
}
