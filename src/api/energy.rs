//! `/v1/sdof/linearize`: the energy method for a nonlinear one-coordinate
//! system (5.2.4), T = ½ a(q) q̇², V = V(q).

use crate::api::Serialized;
use crate::api::rules::Rule;
use std::collections::BTreeMap;

use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::common::{Count, FrequencyOut};
use super::domain::SignedValue;
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::energy::{self, Expression, Stationary};

/// Largest |q| of the search range.
/// Default number of grid intervals scanned for sign changes of V′.
const DEFAULT_GRID: usize = 20_000;

/// `POST /v1/sdof/linearize` request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LinearizeRequest {
    /// Name of the coordinate q used in the expressions, e.g. `theta`.
    #[schema(
        pattern = "^[A-Za-z_][A-Za-z_0-9]*$",
        max_length = 64,
        example = "theta"
    )]
    pub coordinate: String,
    /// a(q) in T = ½ a(q) q̇², e.g. `m*L^2`. Operators `+ - * / ^` with
    /// the usual precedence (`-q^2` is −(q²), `a^b^c` is a^(b^c)), numbers
    /// like `2`, `0.5`, `1e-3`, functions `sin cos tan asin acos atan sinh
    /// cosh tanh asinh acosh atanh exp ln log log2 log10 sqrt cbrt abs
    /// signum floor ceil round trunc fract` of one argument and `atan2 min
    /// max` of two (`atan2(y, x)`), constants `PI`, `TAU`, `E`; at most 64
    /// levels of parentheses, signs and powers.
    #[schema(min_length = 1, max_length = 2000, example = "m*L^2")]
    pub inertia: String,
    /// V(q), e.g. `-m*g*L*cos(theta)`, in the syntax of `inertia`.
    #[schema(min_length = 1, max_length = 2000, example = "-m*g*L*cos(theta)")]
    pub potential: String,
    /// Values of the other symbols.
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(schema_with = parameters_schema)]
    pub parameters: Option<BTreeMap<String, SignedValue>>,
    /// [q_min, q_max], searched for every equilibrium.
    #[schema(min_items = 2, max_items = 2, example = json!([-1.0, 4.0]))]
    pub range: Vec<SignedValue>,
    /// Grid intervals scanned for sign changes of V′ (default 20 000). The
    /// scan's cost, (grid_points + 1) × the steps of `potential` (about one
    /// per number, name and operator), may be at most 2·10⁸; a request over
    /// it is refused (422 at `/grid_points`).
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false, value_type = Option<u64>, minimum = 10, maximum = 1_000_000)]
    pub grid_points: Option<Count>,
}

/// Most parameters of one request.
const MAX_PARAMETERS: usize = 100;

/// `parameters`: a map from names to signed values, at most
/// [`MAX_PARAMETERS`] of them.
fn parameters_schema() -> utoipa::openapi::Object {
    utoipa::openapi::ObjectBuilder::new()
        .schema_type(utoipa::openapi::schema::Type::Object)
        .additional_properties(Some(utoipa::openapi::Ref::from_schema_name(
            <SignedValue as utoipa::ToSchema>::name(),
        )))
        .property_names(Some(
            utoipa::openapi::ObjectBuilder::new()
                .schema_type(utoipa::openapi::schema::Type::String)
                .pattern(Some("^[A-Za-z_][A-Za-z_0-9]*$"))
                .max_length(Some(64)),
        ))
        .max_properties(Some(MAX_PARAMETERS))
        .description(Some("Values of the other symbols, by name (letters, digits and `_`; not a function or constant)."))
        .into()
}

/// How an equilibrium sits in V.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum StationaryKind {
    /// A minimum of V: stable.
    Minimum,
    /// A maximum of V: unstable.
    Maximum,
    /// V′ touches zero without changing sign: unstable.
    Inflection,
}

/// One equilibrium q₀ and its small oscillations a(q₀)ẍ + V″(q₀)x = 0.
#[derive(Debug, Serialize, ToSchema)]
pub struct EquilibriumOut {
    /// q₀, with V′(q₀) = 0.
    pub position: f64,
    pub stable: bool,
    pub kind: StationaryKind,
    /// a(q₀).
    pub effective_inertia: f64,
    /// V″(q₀).
    pub effective_stiffness: f64,
    /// √(V″/a) when stable with V″ > 0.
    pub natural_frequency: Option<FrequencyOut>,
    /// α = √(−V″/a) [1/s] when V″ < 0: x grows like e^{αt}.
    pub growth_rate: Option<f64>,
}

/// Every equilibrium in the range, ascending.
#[derive(Debug, Serialize, ToSchema)]
pub struct LinearizeResponse {
    pub coordinate: String,
    /// At most 10 000: a range where V′ has more roots or near-roots on the
    /// grid is refused (422 at `/range`) before they are refined.
    #[schema(max_items = 10_000)]
    pub equilibria: Vec<EquilibriumOut>,
    pub warnings: Vec<String>,
}

fn is_name(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && s.len() <= 64
        && !energy::is_reserved(s)
}

fn linearize_of(
    req: LinearizeRequest,
    max_grid: usize,
    deadline: &crate::solver::Deadline,
) -> Result<LinearizeResponse, ApiError> {
    let mut check = Check::new();
    if !is_name(&req.coordinate) {
        check.rule(Rule::Expression,
            "/coordinate",
            "must be a name of letters, digits and _ (not starting with a digit, not a function or constant)",
        );
    }
    let params: Vec<(String, f64)> = req
        .parameters
        .clone()
        .unwrap_or_default()
        .into_iter()
        .map(|(name, v)| (name, v.get()))
        .collect();
    check.len("/parameters", params.len(), 0, MAX_PARAMETERS);
    for (name, _) in &params {
        let pointer = format!("/parameters/{}", name.replace('~', "~0").replace('/', "~1"));
        if !is_name(name) {
            check.rule(
                Rule::Expression,
                &pointer,
                "must be a name of letters, digits and _ (not a function or constant)",
            );
        } else if *name == req.coordinate {
            check.rule(Rule::Expression, &pointer, "is also the coordinate's name");
        }
    }
    let (lo, hi) = match req.range[..] {
        [lo, hi] => {
            let (lo, hi) = (lo.get(), hi.get());
            if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
                check.rule(Rule::Order, "/range", "needs q_min < q_max");
            }
            (lo, hi)
        }
        _ => {
            check.fail("/range", "must be [q_min, q_max]");
            (0.0, 1.0)
        }
    };
    let grid = req.grid_points.map_or(DEFAULT_GRID, |c| c.0);
    check.len("/grid_points", grid, 10, max_grid);
    check.finish()?;
    let to_pointer = |p: &str| format!("/{p}");
    let parse = |which, text: &str| {
        Expression::parse(which, text, &req.coordinate, &params)
            .map_err(|e| ApiError::from_solver(e, to_pointer))
    };
    let inertia = parse("inertia", &req.inertia)?;
    let potential = parse("potential", &req.potential)?;
    let found = energy::equilibria(&inertia, &potential, lo, hi, grid, deadline)
        .map_err(|e| ApiError::from_solver(e, to_pointer))?;
    let mut warnings = Vec::new();
    if found.is_empty() {
        warnings.push(format!(
            "V′ has no root in [{lo}, {hi}]: no equilibrium in the range"
        ));
    }
    if found.iter().any(|e| e.stiffness == 0.0) {
        warnings.push(
            "V″ = 0 at an equilibrium: small oscillations there are not harmonic (no linear natural frequency)".into(),
        );
    }
    let equilibria = found
        .into_iter()
        .map(|e| EquilibriumOut {
            position: e.position,
            stable: e.stable(),
            kind: match e.kind {
                Stationary::Minimum => StationaryKind::Minimum,
                Stationary::Maximum => StationaryKind::Maximum,
                Stationary::Inflection => StationaryKind::Inflection,
            },
            effective_inertia: e.inertia,
            effective_stiffness: e.stiffness,
            natural_frequency: e.natural_frequency().map(FrequencyOut::from_rad_s),
            growth_rate: e.growth_rate(),
        })
        .collect();
    Ok(LinearizeResponse {
        coordinate: req.coordinate,
        equilibria,
        warnings,
    })
}

/// Equilibria of T = ½ a(q) q̇², V(q) in a range, each linearised.
///
/// Finds every equilibrium in the range and linearises about each (notes
/// 5.2.4).
#[utoipa::path(post, path = "/v1/sdof/linearize", tag = "sdof",
    request_body = LinearizeRequest,
    responses((status = 200, description = "The equilibria", body = LinearizeResponse)))]
pub async fn linearize(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<LinearizeRequest>,
) -> Result<Serialized<LinearizeResponse>, ApiError> {
    app.compute_json(move |limits, deadline| linearize_of(req, limits.max_samples, deadline))
        .await
}
