//! CORS (the Fetch standard's HTTP responses): what a page on an allowed
//! origin needs to call the API and read its answers. Every `OPTIONS`
//! request is a preflight, answered here (before authentication and the
//! rate limit) with the methods, headers and cache time allowed; every
//! other answer gets the allowed origin and the headers a page may read.
//!
//! The policy is fixed at start-up, so every header but an echoed origin
//! is a static value: nothing is built or allocated per request (the
//! general-purpose layer this replaces built its `Vary` value and a header
//! map for every answer, a fifth of a small request's CPU time).

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll, ready};

use axum::http::{HeaderMap, HeaderValue, Method, Request, Response, header};
use tower::{Layer, Service};

/// The methods a preflight allows.
const ALLOW_METHODS: HeaderValue = HeaderValue::from_static("GET,POST,OPTIONS");

/// The request headers a preflight allows.
const ALLOW_HEADERS: HeaderValue =
    HeaderValue::from_static("content-type,accept,authorization,x-request-id");

/// The answer headers a page may read.
const EXPOSE_HEADERS: HeaderValue = HeaderValue::from_static("x-request-id,retry-after");

/// How long a browser may cache a preflight [s].
const MAX_AGE: HeaderValue = HeaderValue::from_static("600");

/// The request headers an answer depends on.
const VARY: HeaderValue = HeaderValue::from_static(
    "origin, access-control-request-method, access-control-request-headers",
);

const ANY: HeaderValue = HeaderValue::from_static("*");

/// The origins allowed.
#[derive(Debug, Clone)]
pub enum Origins {
    /// Any (`*`).
    Any,
    /// These, exactly as a browser sends them (`https://app.example`).
    List(Vec<HeaderValue>),
}

impl Origins {
    /// `--cors-origins`: any when one entry is `*`, else the entries that
    /// are valid header values (none: no origin is allowed).
    pub fn of(entries: &[String]) -> Self {
        if entries.iter().any(|o| o.trim() == "*") {
            return Origins::Any;
        }
        Origins::List(
            entries
                .iter()
                .filter_map(|o| HeaderValue::from_str(o.trim()).ok())
                .collect(),
        )
    }

    /// The `access-control-allow-origin` of a request's `origin`: `*`,
    /// the origin itself when listed, or none.
    fn allow(&self, origin: Option<&HeaderValue>) -> Option<HeaderValue> {
        match self {
            Origins::Any => Some(ANY),
            Origins::List(list) => origin.filter(|o| list.contains(o)).cloned(),
        }
    }
}

/// Layer of [`Cors`].
#[derive(Debug, Clone)]
pub struct CorsLayer(Arc<Origins>);

impl CorsLayer {
    pub fn new(origins: Origins) -> Self {
        Self(Arc::new(origins))
    }
}

impl<S> Layer<S> for CorsLayer {
    type Service = Cors<S>;

    fn layer(&self, inner: S) -> Cors<S> {
        Cors {
            inner,
            origins: self.0.clone(),
        }
    }
}

/// Middleware: answers preflights, and puts the CORS headers on every
/// other answer.
#[derive(Debug, Clone)]
pub struct Cors<S> {
    inner: S,
    origins: Arc<Origins>,
}

/// The headers of a preflight's answer.
fn preflight(headers: &mut HeaderMap, allow: Option<HeaderValue>) {
    headers.insert(header::VARY, VARY);
    if let Some(origin) = allow {
        headers.insert(header::ACCESS_CONTROL_ALLOW_ORIGIN, origin);
    }
    headers.insert(header::ACCESS_CONTROL_ALLOW_METHODS, ALLOW_METHODS);
    headers.insert(header::ACCESS_CONTROL_ALLOW_HEADERS, ALLOW_HEADERS);
    headers.insert(header::ACCESS_CONTROL_MAX_AGE, MAX_AGE);
}

/// The headers of any other answer.
fn answer(headers: &mut HeaderMap, allow: Option<HeaderValue>) {
    headers.append(header::VARY, VARY);
    if let Some(origin) = allow {
        headers.insert(header::ACCESS_CONTROL_ALLOW_ORIGIN, origin);
    }
    headers.insert(header::ACCESS_CONTROL_EXPOSE_HEADERS, EXPOSE_HEADERS);
}

impl<S, B, R> Service<Request<B>> for Cors<S>
where
    S: Service<Request<B>, Response = Response<R>>,
    R: Default,
{
    type Response = Response<R>;
    type Error = S::Error;
    type Future = Answered<S::Future, R>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, req: Request<B>) -> Self::Future {
        let allow = self.origins.allow(req.headers().get(header::ORIGIN));
        if req.method() == Method::OPTIONS {
            let mut res = Response::new(R::default());
            preflight(res.headers_mut(), allow);
            return Answered {
                inner: None,
                preflight: Some(res),
                allow: None,
            };
        }
        Answered {
            inner: Some(self.inner.call(req)),
            preflight: None,
            allow: Some(allow),
        }
    }
}

pin_project_lite::pin_project! {
    /// The answer of [`Cors`]: a preflight's, or the inner service's with
    /// the CORS headers.
    pub struct Answered<F, R> {
        #[pin]
        inner: Option<F>,
        preflight: Option<Response<R>>,
        allow: Option<Option<HeaderValue>>,
    }
}

impl<F, R, E> Future for Answered<F, R>
where
    F: Future<Output = Result<Response<R>, E>>,
{
    type Output = F::Output;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let this = self.project();
        let Some(inner) = this.inner.as_pin_mut() else {
            let res = this.preflight.take().expect("a preflight is answered once");
            return Poll::Ready(Ok(res));
        };
        let mut res = ready!(inner.poll(cx))?;
        if let Some(allow) = this.allow.take() {
            answer(res.headers_mut(), allow);
        }
        Poll::Ready(Ok(res))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;
    use tower::ServiceExt;

    async fn call(origins: Origins, method: Method, origin: Option<&str>) -> Response<String> {
        let inner = tower::service_fn(|_req: Request<()>| async {
            Ok::<_, Infallible>(Response::new("inner".to_owned()))
        });
        let mut req = Request::builder().method(method);
        if let Some(o) = origin {
            req = req.header(header::ORIGIN, o);
        }
        CorsLayer::new(origins)
            .layer(inner)
            .oneshot(req.body(()).unwrap())
            .await
            .unwrap()
    }

    fn get(res: &Response<String>, name: header::HeaderName) -> &str {
        res.headers().get(name).map_or("", |v| v.to_str().unwrap())
    }

    /// A preflight is answered here, the inner service not called; any
    /// other request gets the inner answer with the headers.
    #[tokio::test]
    async fn preflights_are_answered_and_answers_get_the_headers() {
        let res = call(Origins::Any, Method::OPTIONS, Some("https://a.test")).await;
        assert_eq!(res.body(), "");
        assert_eq!(get(&res, header::ACCESS_CONTROL_ALLOW_ORIGIN), "*");
        assert_eq!(get(&res, header::ACCESS_CONTROL_MAX_AGE), "600");
        assert!(get(&res, header::ACCESS_CONTROL_ALLOW_METHODS).contains("POST"));
        assert!(get(&res, header::ACCESS_CONTROL_ALLOW_HEADERS).contains("authorization"));
        let res = call(Origins::Any, Method::POST, None).await;
        assert_eq!(res.body(), "inner");
        assert_eq!(get(&res, header::ACCESS_CONTROL_ALLOW_ORIGIN), "*");
        assert_eq!(
            get(&res, header::ACCESS_CONTROL_EXPOSE_HEADERS),
            "x-request-id,retry-after"
        );
        assert!(get(&res, header::VARY).starts_with("origin"));
    }

    /// A listed origin is echoed; another, or none, gets no allowed origin.
    #[tokio::test]
    async fn only_listed_origins_are_allowed() {
        let listed = || Origins::of(&["https://a.test".into(), " https://b.test".into()]);
        for method in [Method::OPTIONS, Method::GET] {
            let res = call(listed(), method.clone(), Some("https://b.test")).await;
            assert_eq!(
                get(&res, header::ACCESS_CONTROL_ALLOW_ORIGIN),
                "https://b.test"
            );
            for other in [Some("https://evil.test"), None] {
                let res = call(listed(), method.clone(), other).await;
                assert_eq!(
                    get(&res, header::ACCESS_CONTROL_ALLOW_ORIGIN),
                    "",
                    "{other:?}"
                );
            }
        }
        let none = call(Origins::of(&[]), Method::GET, Some("https://a.test")).await;
        assert_eq!(get(&none, header::ACCESS_CONTROL_ALLOW_ORIGIN), "");
        assert!(matches!(
            Origins::of(&["https://a.test".into(), "*".into()]),
            Origins::Any
        ));
    }
}
