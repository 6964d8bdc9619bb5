//! RFC 9457 problem details: the one error type of the API.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use crate::api::rules::Rule;
use crate::solver::SolverError;

/// Media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// One invalid part of a request.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FieldError {
    /// JSON Pointer (RFC 6901) into the request body; "" is the whole body.
    #[schema(example = "/system/mass")]
    pub pointer: String,
    /// What is wrong with it.
    #[schema(example = "must be greater than 0")]
    pub message: String,
    /// The name of the cross-field rule it breaks (listed in the
    /// operation's description); absent when it breaks the schema.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<String>, example = "sizes")]
    pub rule: Option<Rule>,
}

/// An RFC 9457 problem details object.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Problem {
    /// URI identifying the problem type: `…:invalid-request` for a request
    /// that breaks its schema, `…:<rule>` for one that breaks only the
    /// cross-field rule `<rule>` of the operation.
    #[serde(rename = "type")]
    #[schema(example = "urn:vibration-service:problem:invalid-request")]
    pub type_: String,
    /// Short summary of the problem type.
    pub title: String,
    /// HTTP status code.
    #[schema(minimum = 400, maximum = 599)]
    pub status: u16,
    /// Explanation specific to this occurrence.
    pub detail: String,
    /// The invalid parts of the request (422), empty otherwise; at most
    /// the first 100, with the total in `detail`.
    #[schema(max_items = 100)]
    pub errors: Vec<FieldError>,
}

/// An error answer: a problem plus an optional `Retry-After` (seconds).
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    pub problem: Problem,
    pub retry_after: Option<u64>,
}

impl ApiError {
    /// A problem of `status` with a type slug, title and detail.
    pub fn new(status: StatusCode, slug: &str, title: &str, detail: impl Into<String>) -> Self {
        Self {
            problem: Problem {
                type_: format!("urn:vibration-service:problem:{slug}"),
                title: title.to_owned(),
                status: status.as_u16(),
                detail: detail.into(),
                errors: Vec::new(),
            },
            retry_after: None,
        }
    }

    /// 422 with the listed field errors.
    pub fn invalid(errors: Vec<FieldError>) -> Self {
        let total = errors.len();
        Self::invalid_of(errors, total)
    }

    /// 422 with `errors`, the first of `total` field errors.
    pub fn invalid_of(errors: Vec<FieldError>, total: usize) -> Self {
        let detail = match errors.as_slice() {
            [one] if total == 1 && one.pointer.is_empty() => one.message.clone(),
            [one] if total == 1 => format!("{}: {}", one.pointer, one.message),
            listed if listed.len() < total => format!(
                "{total} problems in the request; the first {} are listed",
                listed.len()
            ),
            _ => format!("{total} problems in the request"),
        };
        // the first error's rule names the problem when every error has one
        let rule = errors
            .iter()
            .map(|e| e.rule)
            .collect::<Option<Vec<_>>>()
            .and_then(|rules| rules.first().copied());
        let (slug, title) = match rule {
            Some(r) => (r.name(), r.title()),
            None => ("invalid-request", "The request is not valid"),
        };
        let mut e = Self::new(StatusCode::UNPROCESSABLE_ENTITY, slug, title, detail);
        e.problem.errors = errors;
        e
    }

    /// 422: the request breaks the cross-field rule `rule` at `pointer`.
    pub fn rule(rule: Rule, pointer: impl Into<String>, message: impl Into<String>) -> Self {
        Self::invalid(vec![FieldError {
            pointer: pointer.into(),
            message: message.into(),
            rule: Some(rule),
        }])
    }

    /// 422 for one field.
    pub fn field(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        Self::invalid(vec![FieldError {
            pointer: pointer.into(),
            message: message.into(),
            rule: None,
        }])
    }

    /// 400: the body is not JSON.
    pub fn malformed(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::BAD_REQUEST,
            "malformed-json",
            "The body is not valid JSON",
            detail,
        )
    }

    /// 503 with Retry-After.
    pub fn unavailable(slug: &str, title: &str, detail: impl Into<String>, retry: u64) -> Self {
        let mut e = Self::new(StatusCode::SERVICE_UNAVAILABLE, slug, title, detail);
        e.retry_after = Some(retry);
        e
    }

    /// 503: the computation ran past the compute deadline.
    pub fn deadline() -> Self {
        Self::unavailable(
            "deadline-exceeded",
            "The computation exceeded its deadline",
            "the computation took longer than the configured compute deadline; ask for fewer points or raise the deadline",
            1,
        )
    }

    /// 422: a result of finite inputs is not a finite number.
    pub fn not_finite(err: super::finite::NotFinite) -> Self {
        Self::rule(
            Rule::Finite,
            "",
            format!(
                "the request overflows: the result at {} is not a finite number",
                err.0
            ),
        )
    }

    /// 500: a bug.
    pub fn internal(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "Internal error",
            detail,
        )
    }

    /// Maps a solver error; `pointer_of` turns a solver parameter name
    /// (`"frequency"` for a resonance) into a JSON pointer of the request.
    pub fn from_solver(err: SolverError, pointer_of: impl Fn(&str) -> String) -> Self {
        match err {
            SolverError::InvalidInput {
                parameter,
                condition,
                message,
            } => Self::rule(condition.into(), pointer_of(parameter), message),
            SolverError::NotConverged { what } => {
                Self::rule(Rule::Convergence, "", format!("{what} did not converge"))
            }
            SolverError::Overflow { quantity } => Self::rule(
                Rule::Finite,
                "",
                format!(
                    "the request overflows: {quantity} is not a finite number for these inputs"
                ),
            ),
            SolverError::Resonance { omega_rad_s } => Self::rule(
                Rule::Resonance,
                pointer_of("frequency"),
                format!(
                    "the undamped system is driven exactly at its natural frequency {omega_rad_s} rad/s ({} Hz): there is no steady state",
                    omega_rad_s / std::f64::consts::TAU
                ),
            ),
            SolverError::Singular { what } => Self::rule(
                Rule::Singular,
                pointer_of(what),
                format!("{what} is singular"),
            ),
            SolverError::DeadlineExceeded => Self::deadline(),
        }
    }
}

impl From<SolverError> for ApiError {
    fn from(err: SolverError) -> Self {
        Self::from_solver(err, |p| format!("/{p}"))
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status =
            StatusCode::from_u16(self.problem.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let body = serde_json::to_vec(&self.problem).unwrap_or_default();
        let mut res = (status, body).into_response();
        let h = res.headers_mut();
        h.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(secs) = self.retry_after {
            h.insert(header::RETRY_AFTER, HeaderValue::from(secs));
        }
        res
    }
}
