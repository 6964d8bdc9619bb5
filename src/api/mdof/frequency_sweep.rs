//! `/v1/mdof/sweep`: the steady-state response over a frequency grid, with
//! resonances and anti-resonances (notes 5.6).

use super::*;
use crate::api::common::QuantityInput;
use crate::api::rules::Rule;

/// `POST /v1/mdof/sweep` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MdofSweepRequest {
    pub model: ModelInput,
    pub force: ForceInput,
    pub frequencies: FrequencyGrid,
    /// DOFs to report (0-based); default all.
    #[schema(value_type = Option<Vec<super::input::DenseDofIndexDoc>>, min_items = 1, max_items = 2000)]
    pub outputs: Option<Vec<Count>>,
    /// Default `displacement`.
    pub quantity: Option<QuantityInput>,
    /// Whether to search the resonances and anti-resonances of every
    /// output (default true); false leaves `resonances` and
    /// `antiresonances` null and answers the curves alone, which for many
    /// outputs is most of the work and of the answer.
    pub extrema: Option<bool>,
}

/// The swept response of one DOF.
#[derive(Debug, Serialize, ToSchema)]
pub struct DofSweep {
    pub dof: usize,
    /// Amplitude [m, m/s or m/s²]; null where the undamped system is singular.
    pub amplitude: Vec<Option<f64>>,
    /// Phase arg X ∈ [−π, π) [rad], lagging (a negative real amplitude is
    /// −π); null as above.
    pub phase_rad: Vec<Option<f64>>,
}

/// A resonance or anti-resonance of one DOF.
#[derive(Debug, Serialize, ToSchema)]
pub struct Extremum {
    pub dof: usize,
    pub frequency: FrequencyOut,
    /// Amplitude there; null at an undamped resonance (infinite).
    pub amplitude: Option<f64>,
    /// True when |X| here (and at the neighbouring grid points) is below
    /// 1e-9 of the sum of the terms it is computed from (modal terms, or on
    /// the Hessenberg path the state-space components): rounding noise far
    /// below the other DOFs' response, not a physical peak or notch, so its
    /// frequency and amplitude are not reliable. An extremum of the grid
    /// whose three points are all noise is reported at its grid point,
    /// unrefined.
    pub rounding_noise: bool,
}

/// A many-DOF frequency sweep.
#[derive(Debug, Serialize, ToSchema)]
pub struct MdofSweepResponse {
    pub quantity: QuantityInput,
    /// How the sweep was evaluated: `modal superposition` (classical
    /// damping), `modal coordinates with low-rank damping` (a few dashpots),
    /// `state-space eigendecomposition` or `state-space Hessenberg reduction`
    /// (other non-classical damping).
    pub method: String,
    /// The grid's angular frequencies [rad/s].
    pub frequency_rad_s: Vec<f64>,
    /// The grid's frequencies [Hz].
    pub frequency_hz: Vec<f64>,
    pub responses: Vec<DofSweep>,
    /// Maxima of |X_j|, refined between grid points (exact natural
    /// frequencies when undamped); null with `extrema: false`.
    pub resonances: Option<Vec<Extremum>>,
    /// Minima of |X_j| (exact zeros when undamped), refined likewise; null
    /// with `extrema: false`.
    pub antiresonances: Option<Vec<Extremum>>,
    /// Notes on the results (extrema on rounding noise).
    pub warnings: Vec<String>,
}

fn sweep_of(
    req: MdofSweepRequest,
    limits: &Limits,
    deadline: &Deadline,
) -> Result<MdofSweepResponse, ApiError> {
    let mut check = Check::new();
    let (model, f) = checked_model_and_force(&req.model, &req.force, &mut check, limits);
    let omegas = req.frequencies.expand(&mut check, "/frequencies", limits);
    let outputs = checked_outputs(req.outputs.as_deref(), model.as_ref(), &mut check, limits);
    if outputs.len().saturating_mul(omegas.len()) > limits.max_frequencies.max(limits.max_samples) {
        check.rule(
            Rule::Cost,
            "/frequencies",
            "outputs × frequencies exceeds the limit (--max-frequencies)",
        );
    }
    let model = check.finish_with(model)?;
    let quantity = req.quantity.unwrap_or_default();
    let p = sweep_quantity_power(quantity.into());
    let eval = sweep::reduce(&model, &f, &outputs).map_err(solver_err)?;
    let resp = sweep::evaluate(&eval, &omegas, outputs.len(), p, deadline).map_err(solver_err)?;
    let (res, anti) = if req.extrema.unwrap_or(true) {
        let (res, anti) = sweep::extrema(&eval, &omegas, &resp, p, deadline).map_err(solver_err)?;
        (Some(res), Some(anti))
    } else {
        (None, None)
    };
    let warnings = match (&res, &anti) {
        (Some(res), Some(anti)) => noise_warning(res, anti, &outputs).into_iter().collect(),
        _ => Vec::new(),
    };
    let ext = |v: Vec<sweep::Extremum>| {
        v.into_iter()
            .map(|e| Extremum {
                dof: outputs[e.output],
                frequency: FrequencyOut::from_rad_s(e.omega),
                amplitude: e.amplitude,
                rounding_noise: e.at_noise,
            })
            .collect()
    };
    Ok(MdofSweepResponse {
        quantity,
        method: eval.method().name().into(),
        frequency_hz: omegas.iter().map(|&w| rad_s_to_hz(w)).collect(),
        frequency_rad_s: omegas,
        responses: outputs
            .iter()
            .zip(sweep::polar(&resp).map_err(solver_err)?)
            .map(|(&dof, p)| DofSweep {
                dof,
                amplitude: p.amplitude,
                phase_rad: p.phase,
            })
            .collect(),
        resonances: res.map(ext),
        antiresonances: anti.map(ext),
        warnings,
    })
}

/// One warning naming the DOFs whose extrema sit on rounding noise.
fn noise_warning(
    res: &[sweep::Extremum],
    anti: &[sweep::Extremum],
    outputs: &[usize],
) -> Option<String> {
    let all = res.len() + anti.len();
    let noisy: Vec<&sweep::Extremum> = res.iter().chain(anti).filter(|e| e.at_noise).collect();
    if noisy.is_empty() {
        return None;
    }
    let mut dofs: Vec<usize> = noisy.iter().map(|e| outputs[e.output]).collect();
    dofs.sort_unstable();
    dofs.dedup();
    let shown: Vec<String> = dofs.iter().take(10).map(usize::to_string).collect();
    let more = if dofs.len() > 10 { ", …" } else { "" };
    Some(format!(
        "{} of the {all} resonances and anti-resonances (at DOFs {}{more}) lie on rounding noise: |X| there is below 1e-9 of the sum of the modal terms it is computed from, so they are marked rounding_noise and their frequencies and amplitudes are not reliable",
        noisy.len(),
        shown.join(", ")
    ))
}

impl render::Columnar for MdofSweepResponse {
    fn take_columns(&mut self) -> Table {
        let unit = self.quantity.unit();
        let mut cols = vec![
            Column::field("frequency_hz", "Hz", std::mem::take(&mut self.frequency_hz)),
            Column::field(
                "frequency_rad_s",
                "rad/s",
                std::mem::take(&mut self.frequency_rad_s),
            ),
        ];
        for (k, r) in self.responses.iter_mut().enumerate() {
            let amplitude = std::mem::take(&mut r.amplitude);
            cols.push(
                Column::gaps(format!("amplitude_dof{}", r.dof), unit, amplitude)
                    .at(format!("/responses/{k}/amplitude")),
            );
            let phase = std::mem::take(&mut r.phase_rad);
            cols.push(
                Column::gaps(format!("phase_rad_dof{}", r.dof), "rad", phase)
                    .at(format!("/responses/{k}/phase_rad")),
            );
        }
        Table::new(cols)
    }
}

fn sweep_figure(s: &MdofSweepResponse) -> Figure {
    let pts = |y: &[Option<f64>]| {
        s.frequency_hz
            .iter()
            .zip(y)
            .filter_map(|(&x, y)| y.map(|y| (x, y)))
            .collect()
    };
    let curves = |amp: bool| {
        s.responses
            .iter()
            .map(|r| Curve {
                name: format!("DOF {}", r.dof),
                points: pts(if amp { &r.amplitude } else { &r.phase_rad }),
            })
            .collect()
    };
    let markers = s
        .resonances
        .iter()
        .flatten()
        .filter_map(|e| {
            e.amplitude.map(|a| Marker {
                label: format!("res {:.4} Hz", e.frequency.hz),
                x: e.frequency.hz,
                y: a,
            })
        })
        .chain(s.antiresonances.iter().flatten().filter_map(|e| {
            e.amplitude.filter(|&a| a > 0.0).map(|a| Marker {
                label: format!("anti {:.4} Hz", e.frequency.hz),
                x: e.frequency.hz,
                y: a,
            })
        }))
        .collect();
    Figure {
        title: format!("MDOF sweep ({})", s.method),
        x_label: "Frequency [Hz]".into(),
        log_x: render::wants_log(s.frequency_hz.iter().copied()),
        panels: vec![
            Panel {
                y_label: "Amplitude".into(),
                curves: curves(true),
                markers,
                log_y: render::wants_log(
                    s.responses
                        .iter()
                        .flat_map(|r| r.amplitude.iter().flatten().copied()),
                ),
                ..Default::default()
            },
            Panel {
                y_label: "Phase [rad]".into(),
                curves: curves(false),
                markers: Vec::new(),
                log_y: false,
                ..Default::default()
            },
        ],
    }
}

/// Many-DOF steady-state response over a frequency grid.
///
/// With resonances and anti-resonances; JSON, or `Accept: image/svg+xml` /
/// `text/csv`.
#[utoipa::path(post, path = "/v1/mdof/sweep", tag = "mdof",
    request_body = MdofSweepRequest,
    responses((status = 200, description = "The swept responses",
        content(
            (MdofSweepResponse = "application/json"),
            (String = "image/svg+xml"),
            (String = "text/csv")))))]
pub async fn sweep(
    State(app): State<AppState>,
    accept: Accept,
    ApiJson(req): ApiJson<MdofSweepRequest>,
) -> Result<Response, ApiError> {
    app.compute_negotiated(
        &accept,
        move |limits, deadline| sweep_of(req, limits, deadline),
        Some(sweep_figure),
    )
    .await
}
