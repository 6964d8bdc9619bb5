//! The endpoints: routes, request/response types and the OpenAPI document
//! (the plumbing under them is [`crate::http`]).
//!
//! Handlers are stateless: each parses its request (422 naming every bad
//! field), runs the solver and maps the result. On the server every POST
//! is handed to a worker process (`http::compute::Dispatch`), where the same
//! handlers run.

pub mod common;
pub mod design;
pub mod dof;
pub mod domain;
pub mod energy;
pub mod examples;
pub mod figures;
pub mod harmonic;
pub mod identify;
pub mod load;
pub mod mdof;
pub mod playground;
pub mod random;
pub mod render;
pub mod rules;
pub mod sampled;
pub mod sdof;
pub mod service;
pub mod shapes;
pub mod signal;
pub mod spectrum;

use std::sync::Arc;

use crate::http::cors::{Cors, CorsLayer, Origins};
use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::http::Extensions;
use tower::ServiceBuilder;
use tower_http::catch_panic::{CatchPanic, CatchPanicLayer};
use tower_http::compression::predicate::{And, NotForContentType, Predicate, SizeAbove};
use tower_http::compression::{Compression, CompressionLayer};
use utoipa::OpenApi;
use utoipa::openapi::{self as oa, RefOr};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;
use utoipa_swagger_ui::SwaggerUi;

use self::common::Limits;
use crate::config::ServeConfig;
use crate::http::auth::{self, Tokens};
use crate::http::compute::Front;
use crate::http::metrics::{Metrics, TrackLayer};
use crate::http::problem::{ApiError, PROBLEM_JSON};
use crate::http::rate_limit::{self, RateLimit};
use crate::http::request_id::Assign;
use crate::http::request_id::AssignLayer;
use crate::http::{assets, compute, encoding, problem};
use crate::solver::Deadline;

/// Shared state of the handlers (configuration, no data).
#[derive(Clone)]
pub struct AppState {
    pub limits: Limits,
    pub metrics: Arc<Metrics>,
    /// The server's side of the computations; `None` in a worker.
    pub front: Option<Front>,
    /// Whether `/metrics` answers on this listener (not with
    /// --metrics-bind, which serves it on its own).
    pub metrics_here: bool,
}

impl AppState {
    /// Runs `job` and answers its value as JSON, refusing it if a number in
    /// it is not finite.
    pub async fn compute_json<T, F>(&self, job: F) -> Result<Serialized<T>, ApiError>
    where
        T: serde::Serialize + Send + 'static,
        F: FnOnce(&Limits, &Deadline) -> Result<T, ApiError> + Send + 'static,
    {
        let gzip = encoding::accepted();
        self.compute(move |limits, deadline| {
            let value = job(limits, deadline)?;
            Ok(Serialized(
                render::json(&value, gzip, limits.max_answer_bytes)?,
                std::marker::PhantomData,
            ))
        })
        .await
    }

    /// Runs `job` and answers its value in the representation `Accept`
    /// asks for: JSON, its columns as CSV or Arrow, or (with a `figure`)
    /// SVG.
    pub async fn compute_negotiated<T, F>(
        &self,
        accept: &render::Accept,
        job: F,
        figure: Option<fn(&T) -> render::Figure>,
    ) -> Result<axum::response::Response, ApiError>
    where
        T: render::Columnar + Send + 'static,
        F: FnOnce(&Limits, &Deadline) -> Result<T, ApiError> + Send + 'static,
    {
        let format = render::negotiate(accept, figure.is_some())?;
        let gzip = encoding::accepted();
        self.compute(move |limits, deadline| {
            let limits = Limits {
                answer_number_bytes: format.number_bytes(),
                ..*limits
            };
            let value = job(&limits, deadline)?;
            render::respond(format, value, figure, gzip, limits.max_answer_bytes)
        })
        .await
    }

    /// Runs `job` (checks and numerics) under the request's deadline. This
    /// happens in a worker process, which answers one request at a time, so
    /// the job runs on the worker's own thread.
    pub async fn compute<T, F>(&self, job: F) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce(&Limits, &Deadline) -> Result<T, ApiError> + Send + 'static,
    {
        job(&self.limits, &compute::current_deadline())
    }
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "vibration-service",
        description = "Vibration computations for mechanical and structural engineers: \
single-DOF properties, free and forced response, sweeps, and more. SI units; \
angles in radians; frequencies as {\"hz\": f} or {\"rad_s\": ω}. Errors are RFC 9457 \
problem details (application/problem+json)."
    ),
    servers((url = "http://127.0.0.1:8080", description = "A local instance, at the default --bind")),
    components(schemas(problem::Problem, problem::FieldError)),
    tags(
        (name = "sdof", description = "Single degree of freedom (notes 5.1–5.5)"),
        (name = "mdof", description = "Many degrees of freedom (notes 5.2.3, 5.6)"),
        (name = "identify", description = "Identification from measurements and signal features (notes 5.1.3, 5.3.2, 5.4.6)"),
        (name = "design", description = "Absorber and suspension design (notes 5.6.4, 5.4.7)"),
        (name = "spectrum", description = "Shock and response spectra of acceleration records (ISO 18431-4)"),
        (name = "random", description = "Random vibration: responses to a power spectral density"),
        (name = "service", description = "Health, metrics and documentation")
    )
)]
struct ApiDoc;

fn api_routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(sdof::properties::properties))
        .routes(routes!(sdof::free_response::free_response))
        .routes(routes!(sdof::forced_response::forced_response))
        .routes(routes!(sdof::response::response))
        .routes(routes!(sdof::sweep::sweep))
        .routes(routes!(harmonic::harmonic))
        .routes(routes!(mdof::modal::modal))
        .routes(routes!(mdof::mac::mac))
        .routes(routes!(mdof::free_response::free_response))
        .routes(routes!(mdof::forced_response::forced_response))
        .routes(routes!(mdof::response::response))
        .routes(routes!(mdof::frequency_sweep::sweep))
        .routes(routes!(design::absorber::absorber))
        .routes(routes!(design::suspension::suspension))
        .routes(routes!(energy::linearize))
        .routes(routes!(dof::dof_count))
        .routes(routes!(signal::features))
        .routes(routes!(identify::free_decay::free_decay))
        .routes(routes!(identify::half_power::half_power))
        .routes(routes!(identify::frf::frf))
        .routes(routes!(identify::frf_estimate::frf_estimate))
        .routes(routes!(identify::operational::operational))
        .routes(routes!(spectrum::shock::shock))
        .routes(routes!(spectrum::response::response))
        .routes(routes!(random::response))
        .routes(routes!(dof::joints))
        .routes(routes!(service::health))
        .routes(routes!(service::ready))
        .routes(routes!(service::metrics))
}

/// The paths whose operations declare an Arrow IPC request body (those
/// that extract [`crate::http::json::ApiRecords`]).
pub fn arrow_body_paths() -> Vec<String> {
    openapi()
        .paths
        .paths
        .into_iter()
        .filter(|(_, item)| {
            matches!(item.post.as_ref().and_then(|op| op.request_body.as_ref()),
                Some(RefOr::T(body)) if body.content.contains_key(crate::http::arrow::MEDIA_TYPE))
        })
        .map(|(path, _)| path)
        .collect()
}

/// Whether a POST to `path` with `body` is answered on the server itself,
/// without the round trip to a worker (which costs more than the work):
/// only work whose cost is bounded by construction, so that it can neither
/// hang nor take memory: the closed forms of `/v1/sdof/properties` (no
/// grid, no model, no loop), and the few-DOF models of
/// [`mdof::modal::is_small`], whose parsed body is left in `extensions`.
pub fn in_process(path: &str, body: &[u8], extensions: &mut Extensions) -> bool {
    match path {
        "/v1/sdof/properties" => true,
        "/v1/modal" => mdof::modal::is_small(body, extensions),
        _ => false,
    }
}

/// The descriptions of an operation's 400 and 415, from the media types
/// its request body takes (JSON alone when it has none).
struct BodyProblems {
    unreadable: String,
    unsupported: String,
}

fn body_problems(body: Option<&RefOr<oa::request_body::RequestBody>>) -> BodyProblems {
    let types: Vec<&str> = match body {
        Some(RefOr::T(b)) if !b.content.is_empty() => {
            b.content.keys().map(String::as_str).collect()
        }
        _ => vec!["application/json"],
    };
    let name = |t: &str| match t {
        "application/json" => "JSON",
        crate::http::arrow::MEDIA_TYPE => "an Arrow IPC stream",
        crate::http::csv::MEDIA_TYPE => "CSV",
        crate::http::uff::MEDIA_TYPE => "a universal file",
        _ => "its media type",
    };
    let unreadable = match types.as_slice() {
        [one] => format!("The body is not valid {}", name(one)),
        many => format!(
            "The body cannot be read as its content type says: {}",
            many.iter().map(|t| name(t)).collect::<Vec<_>>().join(", ")
        ),
    };
    let unsupported = match types.as_slice() {
        [one] => format!("The body is not {one}"),
        many => format!("The body is none of {}", many.join(", ")),
    };
    BodyProblems {
        unreadable,
        unsupported,
    }
}

fn problem_response(description: &str, retry_after: bool) -> RefOr<oa::Response> {
    let content = oa::ContentBuilder::new()
        .schema(Some(oa::Ref::from_schema_name("Problem")))
        .build();
    let mut b = oa::ResponseBuilder::new()
        .description(description)
        .content(PROBLEM_JSON, content);
    if retry_after {
        b = b.header(
            "Retry-After",
            oa::HeaderBuilder::new()
                .schema(Some(
                    oa::ObjectBuilder::new()
                        .schema_type(oa::Type::Integer)
                        .minimum(Some(0)),
                ))
                .description(Some("Seconds to wait before retrying"))
                .build(),
        );
    }
    RefOr::T(b.build())
}

/// Adds the error answers every operation shares.
fn add_error_responses(doc: &mut oa::OpenApi) {
    doc.components
        .get_or_insert_with(Default::default)
        .add_security_scheme(
            BEARER,
            oa::security::SecurityScheme::Http(
                oa::security::HttpBuilder::new()
                    .scheme(oa::security::HttpAuthScheme::Bearer)
                    .description(Some(
                        "One of the tokens of --auth-tokens or --auth-tokens-file, when the \
service is started with any; without them no operation needs one. /health, /ready and \
the documentation never do.",
                    ))
                    .build(),
            ),
        );
    for (path, item) in doc.paths.paths.iter_mut() {
        for op in [item.get.as_mut(), item.post.as_mut()]
            .into_iter()
            .flatten()
        {
            // answers in several representations can be refused with 406
            let negotiated = matches!(op.responses.responses.get("200"),
                Some(RefOr::T(ok)) if ok.content.len() > 1);
            let records = matches!(&op.request_body,
                Some(RefOr::T(body)) if body.content.contains_key(crate::http::arrow::MEDIA_TYPE));
            let too_large = if records {
                "The body exceeds --max-body-bytes (JSON) or --max-arrow-body-bytes (Arrow) (type body-too-large)"
            } else {
                "The body exceeds --max-body-bytes (type body-too-large)"
            };
            let media = body_problems(op.request_body.as_ref()).unsupported;
            if !auth::is_open(path) {
                // optional: only with --auth-tokens configured
                op.security = Some(vec![
                    oa::security::SecurityRequirement::default(),
                    oa::security::SecurityRequirement::new(BEARER, Vec::<String>::new()),
                ]);
                op.responses.responses.insert(
                    "401".into(),
                    problem_response(
                        "Authentication is on (--auth-tokens) and the request carries no \
accepted bearer token (type unauthorized; WWW-Authenticate: Bearer)",
                        false,
                    ),
                );
            }
            let r = &mut op.responses.responses;
            if !rate_limit::is_exempt(path) {
                r.insert(
                    "429".into(),
                    problem_response(
                        "Over the client's quota of --rate-limit-per-second after \
--rate-limit-burst, when the service is started with a rate limit (type rate-limited)",
                        true,
                    ),
                );
            }
            r.insert("405".into(), problem_response("Method not allowed", false));
            if path.starts_with("/v1/") {
                r.insert(
                    "400".into(),
                    problem_response(&body_problems(op.request_body.as_ref()).unreadable, false),
                );
                r.insert(
                    "408".into(),
                    problem_response(
                        "The body did not arrive within --body-timeout-secs (type body-timeout)",
                        false,
                    ),
                );
                r.insert("413".into(), problem_response(too_large, false));
                r.insert("415".into(), problem_response(&media, false));
                r.insert(
                    "422".into(),
                    problem_response(
                        "The request is not valid (type invalid-request; `errors` points at \
each bad field, the first 100 of them), or it asks for more than the service gives one \
computation: an answer over --max-answer-bytes (answer-too-large) or more memory than \
--memory-budget-bytes (memory-budget-exceeded)",
                        false,
                    ),
                );
                r.insert(
                    "503".into(),
                    problem_response(
                        "Overloaded (type overloaded), or the computation exceeded the deadline \
(deadline-exceeded) and was stopped",
                        true,
                    ),
                );
            }
            if negotiated {
                r.insert(
                    "406".into(),
                    problem_response("None of the Accept types is available", false),
                );
            }
        }
    }
}

/// The name of the bearer-token security scheme in the OpenAPI document.
const BEARER: &str = "bearer";

/// The operationId of the operation at `path`: the path after `/v1/`, with
/// `/` and `-` as `_` (`/v1/sdof/free-response` is `sdof_free_response`),
/// so unique and stable as long as the paths are. Each path has one method.
pub fn operation_id(path: &str) -> String {
    path.trim_start_matches("/v1")
        .trim_start_matches('/')
        .replace(['/', '-'], "_")
}

/// Sets every operationId by [`operation_id`], its request and response
/// examples ([`examples::request`], [`examples::response`]), and lists the cross-field
/// rules of each operation ([`rules::of`]) in its description and in its
/// `x-rules` extension (their names).
fn name_operations(doc: &mut oa::OpenApi) {
    for (path, item) in doc.paths.paths.iter_mut() {
        let id = operation_id(path);
        let applied = rules::of(path);
        for op in [&mut item.get, &mut item.post].into_iter().flatten() {
            op.operation_id = Some(id.clone());
            if let Some(oa::RefOr::T(body)) = op.request_body.as_mut()
                && let Some(oa::RefOr::T(json)) = body.content.get_mut("application/json")
            {
                json.example = examples::request(&id);
            }
            if let Some(oa::RefOr::T(ok)) = op.responses.responses.get_mut("200")
                && let Some(oa::RefOr::T(json)) = ok.content.get_mut("application/json")
            {
                json.example = examples::response(&id);
            }
            if applied.is_empty() {
                continue;
            }
            let listed = rules::described(applied);
            op.description = Some(match op.description.take() {
                Some(d) if !d.is_empty() => format!("{d}\n\n{listed}"),
                _ => listed,
            });
            let names: Vec<&str> = applied.iter().map(|r| r.name()).collect();
            let x: oa::extensions::Extensions = [("x-rules", serde_json::json!(names))]
                .into_iter()
                .collect();
            op.extensions.get_or_insert_with(Default::default).merge(x);
        }
    }
}

/// The OpenAPI document of the service.
pub fn openapi() -> oa::OpenApi {
    let (_, mut doc) = api_routes().split_for_parts();
    add_error_responses(&mut doc);
    name_operations(&mut doc);
    doc.info.version = env!("CARGO_PKG_VERSION").into();
    doc
}

/// The OpenAPI document as pretty JSON (what `/openapi.json` serves).
pub fn openapi_json() -> String {
    openapi().to_pretty_json().unwrap_or_default() + "\n"
}

fn cors(config: &ServeConfig) -> CorsLayer {
    CorsLayer::new(Origins::of(&config.cors_origins))
}

/// The server's whole service, outermost first: the request id, CORS,
/// compression and the panic guard wrap the router once (not each route);
/// inside it, metrics and the log line see the matched route, and every
/// API route hands its POSTs to a worker process.
pub type App = Assign<Cors<Compression<CatchPanic<Router, PanicAnswer>, CompressWhen>>>;

/// Which answers are compressed: over 1 KiB, not gRPC.
type CompressWhen = And<SizeAbove, NotForContentType>;

/// The answer to a panic.
type PanicAnswer = fn(Box<dyn std::any::Any + Send>) -> axum::response::Response;

/// The server's application: API routes (each POST answered by a worker
/// process), docs, fallbacks and middleware.
/// With `tokens`, every request but the open paths needs one of them
/// ([`auth::require`]); with `rate_limit`, each client is held to its quota
/// before that ([`rate_limit::limit`]). The CORS layer outside still
/// answers preflights, and puts its headers on a 401 or a 429.
pub fn app(
    config: &ServeConfig,
    front: Front,
    metrics: Arc<Metrics>,
    tokens: Option<Arc<Tokens>>,
    rate_limit: Option<Arc<RateLimit>>,
) -> App {
    let state = AppState {
        limits: Limits::of(config),
        metrics: metrics.clone(),
        front: Some(front.clone()),
        metrics_here: config.metrics_bind.is_none(),
    };
    let (routes, _) = api_routes().split_for_parts();
    let doc = openapi();
    let router = routes
        .route_layer(compute::DispatchLayer(Arc::new(front)))
        .merge(static_routes(doc))
        .fallback(service::not_found)
        .method_not_allowed_fallback(service::method_not_allowed)
        .layer(TrackLayer(metrics));
    let router = match tokens {
        Some(tokens) => router.layer(axum::middleware::from_fn_with_state(tokens, auth::require)),
        None => router,
    };
    let router = match rate_limit {
        Some(limit) => router.layer(axum::middleware::from_fn_with_state(
            limit,
            rate_limit::limit,
        )),
        None => router,
    }
    .with_state(state);
    ServiceBuilder::new()
        .layer(AssignLayer)
        .layer(cors(config))
        .layer(
            CompressionLayer::new()
                .compress_when(SizeAbove::new(1024).and(NotForContentType::GRPC)),
        )
        .layer(catch_panic())
        .service(router)
}

/// The documentation and the playground, compressed once, with their
/// security headers.
fn static_routes(doc: oa::OpenApi) -> Router<AppState> {
    Router::from(SwaggerUi::new("/docs").url("/openapi.json", doc))
        .route("/", axum::routing::get(playground::index))
        .route("/static/{*path}", axum::routing::get(playground::asset))
        .layer(axum::middleware::from_fn(assets::gzip_once))
        .layer(axum::middleware::from_fn(assets::security_headers))
}

/// The --metrics-bind listener's application: `/metrics` alone, open (the
/// listener is meant for the orchestrator's network, not the public one).
pub fn metrics_router(metrics: Arc<Metrics>) -> Router {
    Router::new()
        .route(
            "/metrics",
            axum::routing::get(
                |axum::extract::State(m): axum::extract::State<Arc<Metrics>>| async move {
                    crate::http::metrics::render(&m)
                },
            ),
        )
        .fallback(service::not_found)
        .with_state(metrics)
}

/// A worker's application: the API routes alone, computed in place.
pub fn worker_router(settings: &crate::worker::protocol::WorkerSettings) -> Router {
    let state = AppState {
        limits: settings.limits,
        metrics: Arc::new(Metrics::new()),
        front: None,
        metrics_here: false,
    };
    let (routes, _) = api_routes().split_for_parts();
    routes
        .fallback(service::not_found)
        .method_not_allowed_fallback(service::method_not_allowed)
        .layer(axum::middleware::from_fn(encoding::negotiate))
        .layer(DefaultBodyLimit::max(settings.max_body_bytes))
        .layer(catch_panic())
        .with_state(state)
}

fn catch_panic() -> CatchPanicLayer<PanicAnswer> {
    fn answer(_: Box<dyn std::any::Any + Send>) -> axum::response::Response {
        use axum::response::IntoResponse;
        ApiError::internal("the request failed unexpectedly").into_response()
    }
    CatchPanicLayer::custom(answer as PanicAnswer)
}

/// A JSON response body already serialized on the compute pool: a large
/// answer (megabytes of mode shapes or series) costs milliseconds to write,
/// which would otherwise be spent on the async runtime that answers
/// `/health`. `T` is the type written, for the handler's signature.
pub struct Serialized<T>(
    axum::response::Response,
    std::marker::PhantomData<fn() -> T>,
);

impl<T> axum::response::IntoResponse for Serialized<T> {
    fn into_response(self) -> axum::response::Response {
        self.0
    }
}
