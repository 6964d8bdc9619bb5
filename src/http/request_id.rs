//! `x-request-id`: a client's own id is kept when it is a short token of
//! safe characters; otherwise the server makes one. The request carries it
//! to the handlers and the log line, and the answer carries it back.

use std::future::Future;
use std::pin::Pin;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};
use std::task::{Context, Poll, ready};

use axum::http::{HeaderMap, HeaderName, HeaderValue, Request, Response};
use tower::{Layer, Service};

/// The header.
pub const X_REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

/// The W3C trace context header (a constant name: looking a header up by
/// `&str` parses the name again at every request).
const TRACEPARENT: HeaderName = HeaderName::from_static("traceparent");

/// Longest client-sent id that is kept.
pub const MAX_LEN: usize = 64;

/// Whether a client's id is kept: 1 to [`MAX_LEN`] of `A–Z a–z 0–9 . _ : -`.
pub fn is_safe(id: &[u8]) -> bool {
    (1..=MAX_LEN).contains(&id.len())
        && id
            .iter()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b':' | b'-'))
}

/// A new id: this process's random prefix and a counter.
fn fresh() -> HeaderValue {
    static PREFIX: OnceLock<u32> = OnceLock::new();
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let prefix = PREFIX.get_or_init(|| {
        let t = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        t ^ std::process::id().rotate_left(16)
    });
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    // `{prefix:08x}-{n:012x}`, written without the formatting machinery
    let mut id = [b'-'; 21];
    hex(&mut id[..8], u64::from(*prefix));
    hex(&mut id[9..], n);
    HeaderValue::from_bytes(&id).unwrap_or_else(|_| HeaderValue::from_static("-"))
}

/// The lowest `out.len()` hex digits of `v`, zero-padded, into `out`.
fn hex(out: &mut [u8], mut v: u64) {
    for digit in out.iter_mut().rev() {
        *digit = b"0123456789abcdef"[(v & 0xf) as usize];
        v >>= 4;
    }
}

/// The id a request is given: the client's when [`is_safe`], else a new
/// one.
fn id_of(headers: &HeaderMap) -> HeaderValue {
    headers
        .get(X_REQUEST_ID)
        .filter(|v| is_safe(v.as_bytes()))
        .cloned()
        .unwrap_or_else(fresh)
}

/// Layer of [`Assign`].
#[derive(Debug, Clone, Copy, Default)]
pub struct AssignLayer;

impl<S> Layer<S> for AssignLayer {
    type Service = Assign<S>;

    fn layer(&self, inner: S) -> Assign<S> {
        Assign { inner }
    }
}

/// Middleware: sets the request's id and copies it onto the answer. A
/// plain service (no boxed future, no clone of the inner service), since
/// it is on the path of every request.
#[derive(Debug, Clone)]
pub struct Assign<S> {
    inner: S,
}

impl<S, B, R> Service<Request<B>> for Assign<S>
where
    S: Service<Request<B>, Response = Response<R>>,
{
    type Response = Response<R>;
    type Error = S::Error;
    type Future = Assigned<S::Future>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, mut req: Request<B>) -> Self::Future {
        let id = id_of(req.headers());
        req.headers_mut().insert(X_REQUEST_ID, id.clone());
        Assigned {
            inner: self.inner.call(req),
            id: Some(id),
        }
    }
}

pin_project_lite::pin_project! {
    /// The answer of [`Assign`], which gets the request's id.
    pub struct Assigned<F> {
        #[pin]
        inner: F,
        id: Option<HeaderValue>,
    }
}

impl<F, R, E> Future for Assigned<F>
where
    F: Future<Output = Result<Response<R>, E>>,
{
    type Output = F::Output;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let this = self.project();
        let mut res = ready!(this.inner.poll(cx))?;
        if let Some(id) = this.id.take() {
            res.headers_mut().insert(X_REQUEST_ID, id);
        }
        Poll::Ready(Ok(res))
    }
}

/// The id of a request that went through [`Assign`] ("-" otherwise).
pub fn of<B>(req: &Request<B>) -> String {
    req.headers()
        .get(X_REQUEST_ID)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("-")
        .to_owned()
}

/// The request's W3C trace context (`traceparent`, Trace Context level 1):
/// `00-<32 hex trace id>-<16 hex parent id>-<2 hex flags>`, lowercase, the
/// ids not all zeros; `None` when absent or malformed, so that a client
/// cannot put arbitrary text into the log line. A later version's header
/// is read by its first four fields, as the specification says.
pub fn traceparent<B>(req: &Request<B>) -> Option<String> {
    let v = req.headers().get(TRACEPARENT)?.to_str().ok()?.trim();
    let mut parts = v.splitn(5, '-');
    let (version, trace, parent, flags) =
        (parts.next()?, parts.next()?, parts.next()?, parts.next()?);
    let hex = |s: &str, n: usize| {
        s.len() == n && s.bytes().all(|c| matches!(c, b'0'..=b'9' | b'a'..=b'f'))
    };
    let nonzero = |s: &str| s.bytes().any(|c| c != b'0');
    let later = parts.next();
    let ok = hex(version, 2)
        && version != "ff"
        && (version != "00" || later.is_none())
        && hex(trace, 32)
        && nonzero(trace)
        && hex(parent, 16)
        && nonzero(parent)
        && hex(flags, 2);
    ok.then(|| format!("{version}-{trace}-{parent}-{flags}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_well_formed_traceparent_is_kept() {
        let with = |v: &str| {
            let req = Request::builder()
                .header("traceparent", v)
                .body(())
                .unwrap();
            traceparent(&req)
        };
        let good = "00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01";
        assert_eq!(with(good).as_deref(), Some(good));
        assert_eq!(
            with("01-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01-future").as_deref(),
            Some("01-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01")
        );
        for bad in [
            "",
            "00-4BF92F3577B34DA6A3CE929D0E0E4736-00f067aa0ba902b7-01",
            "00-00000000000000000000000000000000-00f067aa0ba902b7-01",
            "00-4bf92f3577b34da6a3ce929d0e0e4736-0000000000000000-01",
            "00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01-extra",
            "ff-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01",
            "00-4bf92f3577b34da6a3ce929d0e0e473-00f067aa0ba902b7-01",
            "00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-1",
            "00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01 forged",
        ] {
            assert_eq!(with(bad), None, "{bad:?}");
        }
        assert_eq!(traceparent(&Request::builder().body(()).unwrap()), None);
    }

    #[test]
    fn hex_digits_are_those_of_format() {
        for v in [
            0,
            1,
            0xf,
            0x10,
            0xdead_beef,
            u64::from(u32::MAX),
            0x0123_4567_89ab,
        ] {
            let mut out = [0; 12];
            hex(&mut out, v);
            assert_eq!(out, format!("{v:012x}").as_bytes(), "{v:#x}");
        }
        let mut short = [0; 8];
        hex(&mut short, 0x1_2345_6789);
        assert_eq!(&short, b"23456789", "only the lowest digits fit");
        let id = fresh();
        assert!(is_safe(id.as_bytes()), "{id:?}");
        assert_eq!(id.len(), 21, "{id:?}");
    }

    #[test]
    fn only_short_tokens_of_safe_characters_are_kept() {
        assert!(is_safe(b"abc-123_X.y:z"));
        assert!(is_safe(&[b'a'; MAX_LEN]));
        assert!(!is_safe(&[b'a'; MAX_LEN + 1]));
        assert!(!is_safe(b""));
        assert!(!is_safe(b"a b"));
        assert!(!is_safe(b"a\"b"));
        assert!(!is_safe("é".as_bytes()));
        assert!(is_safe(fresh().as_bytes()));
        assert_ne!(fresh(), fresh());
    }
}
