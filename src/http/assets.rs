//! The static answers (the playground's files, Swagger UI's 1.5 MB bundle,
//! `/openapi.json`) compressed once, on a blocking thread, and then served
//! from memory: compressing them on every GET would spend the async
//! runtime's time, the one that answers `/health`.

use std::collections::HashMap;
use std::io::Write;
use std::sync::{Arc, Mutex, OnceLock};

use axum::body::{Body, Bytes};
use axum::extract::Request;
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::Response;
use flate2::Compression;
use flate2::write::GzEncoder;
use http_body_util::BodyExt;

/// Largest static answer kept compressed.
const MAX_ASSET_BYTES: usize = 16 << 20;

/// Smallest one worth compressing.
const MIN_ASSET_BYTES: usize = 1024;

/// A compressed answer and its headers.
struct Compressed {
    headers: HeaderMap,
    gzip: Bytes,
}

/// Compressed answers by path. Only 200 answers of the static routes are
/// kept, so the paths are the fixed set of files those routes serve.
fn cache() -> &'static Mutex<HashMap<String, Arc<Compressed>>> {
    static CACHE: OnceLock<Mutex<HashMap<String, Arc<Compressed>>>> = OnceLock::new();
    CACHE.get_or_init(Default::default)
}

fn respond(c: &Compressed) -> Response {
    let mut res = Response::new(Body::from(c.gzip.clone()));
    let h = res.headers_mut();
    h.clone_from(&c.headers);
    h.insert(header::CONTENT_ENCODING, HeaderValue::from_static("gzip"));
    h.insert(header::VARY, HeaderValue::from_static("accept-encoding"));
    res
}

fn gzip(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut encoder = GzEncoder::new(Vec::with_capacity(bytes.len() / 3), Compression::best());
    encoder.write_all(bytes)?;
    encoder.finish()
}

/// Middleware of the static routes: a GET that accepts gzip gets the
/// compressed answer, made at the first such request.
pub async fn gzip_once(req: Request, next: Next) -> Response {
    let accepts = req
        .headers()
        .get(header::ACCEPT_ENCODING)
        .and_then(|v| v.to_str().ok())
        .is_some_and(super::encoding::accepts_gzip);
    if req.method() != Method::GET || !accepts {
        return next.run(req).await;
    }
    let key = req.uri().path().to_owned();
    let hit = cache().lock().ok().and_then(|c| c.get(&key).cloned());
    if let Some(c) = hit {
        return respond(&c);
    }
    let res = next.run(req).await;
    if res.status() != StatusCode::OK || res.headers().contains_key(header::CONTENT_ENCODING) {
        return res;
    }
    let (parts, body) = res.into_parts();
    let Ok(collected) = http_body_util::Limited::new(body, MAX_ASSET_BYTES)
        .collect()
        .await
    else {
        return Response::from_parts(parts, Body::empty());
    };
    let bytes = collected.to_bytes();
    if bytes.len() < MIN_ASSET_BYTES {
        return Response::from_parts(parts, Body::from(bytes));
    }
    let plain = bytes.clone();
    let Ok(Ok(gz)) = tokio::task::spawn_blocking(move || gzip(&plain)).await else {
        return Response::from_parts(parts, Body::from(bytes));
    };
    let mut headers = parts.headers;
    headers.remove(header::CONTENT_LENGTH);
    let c = Arc::new(Compressed {
        headers,
        gzip: Bytes::from(gz),
    });
    if let Ok(mut cache) = cache().lock() {
        cache.insert(key, c.clone());
    }
    respond(&c)
}

/// The Content-Security-Policy of the static answers: scripts, styles and
/// connections from this origin only (no inline script or style, no
/// `eval`), images also as `data:` URLs (Swagger UI's icons), and no page
/// may frame these.
const CONTENT_SECURITY_POLICY: &str = "default-src 'self'; script-src 'self'; \
style-src 'self'; img-src 'self' data:; connect-src 'self'; font-src 'self'; \
object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// [`CONTENT_SECURITY_POLICY`] with the one inline style Swagger UI
/// injects (its SHA-256, for utoipa-swagger-ui 10's bundle): no other
/// inline style, and still no inline script. After an upgrade of the
/// bundle the browser test (tests/browser) fails naming the new hash.
const DOCS_CONTENT_SECURITY_POLICY: &str = "default-src 'self'; script-src 'self'; \
style-src 'self' 'sha256-RL3ie0nH+Lzz2YNqQN83mnU0J1ot4QL7b99vMdIX99w='; \
img-src 'self' data:; connect-src 'self'; font-src 'self'; object-src 'none'; \
base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// Middleware of the static routes (the playground, `/docs`,
/// `/openapi.json`): [`CONTENT_SECURITY_POLICY`] (under `/docs`,
/// [`DOCS_CONTENT_SECURITY_POLICY`]), `X-Content-Type-Options: nosniff` and
/// `Referrer-Policy: no-referrer` on every answer.
pub async fn security_headers(req: Request, next: Next) -> Response {
    let policy = if req.uri().path().starts_with("/docs") {
        DOCS_CONTENT_SECURITY_POLICY
    } else {
        CONTENT_SECURITY_POLICY
    };
    let mut res = next.run(req).await;
    let h = res.headers_mut();
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(policy),
    );
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    res
}
