//! Optional bearer-token authentication: with tokens configured
//! (`--auth-tokens`, `--auth-tokens-file`), every request but the probes and
//! the documentation must carry `Authorization: Bearer <token>` with one of
//! them. Several tokens are accepted at once, so that one can be rotated in
//! before the old one is removed.

use std::io;
use std::path::Path;
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::problem::ApiError;

/// The accepted tokens (never logged).
pub struct Tokens(Vec<Vec<u8>>);

impl std::fmt::Debug for Tokens {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Tokens({} configured)", self.0.len())
    }
}

impl Tokens {
    /// The tokens given inline and those of `file` (one per line; blank
    /// lines and lines starting with `#` skipped); `None` when there are
    /// none, which leaves authentication off.
    pub fn load(inline: &[String], file: Option<&Path>) -> io::Result<Option<Tokens>> {
        let mut tokens: Vec<String> = inline.iter().map(|t| t.trim().to_owned()).collect();
        if let Some(path) = file {
            let text = std::fs::read_to_string(path).map_err(|e| {
                io::Error::new(
                    e.kind(),
                    format!("--auth-tokens-file {}: {e}", path.display()),
                )
            })?;
            tokens.extend(
                text.lines()
                    .map(str::trim)
                    .filter(|l| !l.is_empty() && !l.starts_with('#'))
                    .map(str::to_owned),
            );
        }
        tokens.retain(|t| !t.is_empty());
        if let Some(bad) = tokens.iter().find(|t| !is_token68(t)) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "an auth token of {} characters is not a bearer token \
                     (letters, digits and -._~+/ then optional =)",
                    bad.len()
                ),
            ));
        }
        Ok((!tokens.is_empty())
            .then(|| Tokens(tokens.into_iter().map(String::into_bytes).collect())))
    }

    /// Whether `presented` is one of the tokens. Every token is compared
    /// over its whole length whatever the outcome, so the time taken does
    /// not tell how much of a guess was right.
    pub fn accepts(&self, presented: &[u8]) -> bool {
        let mut any = 0u8;
        for token in &self.0 {
            any |= u8::from(constant_time_eq(token, presented));
        }
        any == 1
    }
}

/// a == b in time that depends on the lengths alone.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    let mut diff = u8::from(a.len() != b.len());
    for i in 0..a.len().max(b.len()) {
        let (x, y) = (
            a.get(i).copied().unwrap_or(0),
            b.get(i).copied().unwrap_or(0),
        );
        diff |= std::hint::black_box(x ^ y);
    }
    diff == 0
}

/// RFC 6750's token68 syntax: ALPHA / DIGIT / "-" / "." / "_" / "~" / "+"
/// / "/", then any "=".
fn is_token68(t: &str) -> bool {
    let body = t.trim_end_matches('=');
    !body.is_empty()
        && body
            .bytes()
            .all(|c| c.is_ascii_alphanumeric() || b"-._~+/".contains(&c))
}

/// Paths open without a token: the probes an orchestrator calls, and the
/// documentation (the public contract, no computation).
pub fn is_open(path: &str) -> bool {
    matches!(path, "/health" | "/ready" | "/" | "/openapi.json")
        || path == "/docs"
        || path.starts_with("/docs/")
        || path.starts_with("/static/")
}

/// The middleware: 401 with `WWW-Authenticate: Bearer` unless the request
/// is for an open path or carries an accepted token.
pub async fn require(State(tokens): State<Arc<Tokens>>, req: Request, next: Next) -> Response {
    if is_open(req.uri().path()) {
        return next.run(req).await;
    }
    let presented = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| {
            let (scheme, token) = v.trim().split_once(' ')?;
            scheme.eq_ignore_ascii_case("bearer").then(|| token.trim())
        });
    match presented {
        Some(token) if tokens.accepts(token.as_bytes()) => next.run(req).await,
        Some(_) => unauthorized(
            "the bearer token is not one of the service's",
            r#"Bearer realm="vibration-service", error="invalid_token""#,
        ),
        None => unauthorized(
            "this service requires an Authorization: Bearer <token> header",
            r#"Bearer realm="vibration-service""#,
        ),
    }
}

fn unauthorized(detail: &str, challenge: &'static str) -> Response {
    let mut res = ApiError::new(
        StatusCode::UNAUTHORIZED,
        "unauthorized",
        "Authentication required",
        detail,
    )
    .into_response();
    res.headers_mut().insert(
        header::WWW_AUTHENTICATE,
        HeaderValue::from_static(challenge),
    );
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_configured_tokens_are_accepted() {
        let t = Tokens::load(&["old-token".into(), "new.token~2=".into()], None)
            .unwrap()
            .unwrap();
        assert!(t.accepts(b"old-token"));
        assert!(t.accepts(b"new.token~2="));
        for wrong in [
            &b""[..],
            b"old-toke",
            b"old-tokenx",
            b"OLD-TOKEN",
            b"new.token~2",
        ] {
            assert!(!t.accepts(wrong), "{:?}", String::from_utf8_lossy(wrong));
        }
    }

    #[test]
    fn no_tokens_leave_authentication_off_and_bad_ones_are_refused() {
        assert!(Tokens::load(&[], None).unwrap().is_none());
        assert!(Tokens::load(&[" ".into()], None).unwrap().is_none());
        assert!(Tokens::load(&["has space".into()], None).is_err());
        assert!(Tokens::load(&["=".into()], None).is_err());
    }

    #[test]
    fn a_token_file_skips_comments_and_blank_lines() {
        let path = std::env::temp_dir().join(format!("tokens-{}", std::process::id()));
        std::fs::write(&path, "# rotated 2026-12\n\n  first  \nsecond\n").unwrap();
        let t = Tokens::load(&[], Some(&path)).unwrap().unwrap();
        std::fs::remove_file(&path).unwrap();
        assert!(t.accepts(b"first") && t.accepts(b"second"));
        assert!(!t.accepts(b"# rotated 2026-12"));
        assert!(Tokens::load(&[], Some(&path)).is_err());
    }
}
