//! gzip for large answers, done on the compute pool: an answer of megabytes
//! (mode shapes, long series) costs tens of milliseconds to compress, which
//! tower-http's `CompressionLayer` would spend on the async runtime that
//! answers `/health`. Bodies from [`OFF_RUNTIME_FROM`] bytes are compressed
//! in the compute job when the request accepts gzip; the layer still takes
//! the smaller ones (cheap) and leaves an already encoded body alone.

use std::io::Write;

use axum::extract::Request;
use axum::http::{HeaderValue, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use flate2::Compression;
use flate2::write::GzEncoder;

/// Size from which a body is compressed in the compute job.
pub const OFF_RUNTIME_FROM: usize = 64 * 1024;

/// zlib level 1 for those: most of the digits of a large answer are
/// incompressible, so the default level 6 costs several times the time for
/// a body a few per cent smaller (docs/BENCHMARKS.md, "Measurements behind
/// the code").
const LEVEL: u32 = 1;

tokio::task_local! {
    /// Whether the request being answered accepts gzip.
    static ACCEPTS_GZIP: bool;
}

/// Middleware: records for the handler's task whether the request's
/// `Accept-Encoding` allows gzip.
pub async fn negotiate(req: Request, next: Next) -> Response {
    let gzip = req
        .headers()
        .get(header::ACCEPT_ENCODING)
        .and_then(|v| v.to_str().ok())
        .is_some_and(accepts_gzip);
    ACCEPTS_GZIP.scope(gzip, next.run(req)).await
}

/// Whether the request being answered accepts gzip (false outside
/// [`negotiate`]); read it on the request's task, before the compute job.
pub fn accepted() -> bool {
    ACCEPTS_GZIP.try_with(|v| *v).unwrap_or(false)
}

/// The entries of an `Accept` or `Accept-Encoding` value with their
/// weights (RFC 9110 §12.4.2), in order: the lower-cased media range or
/// coding, and q (1 when absent; an unreadable q counts as 0).
pub fn weighted(value: &str) -> impl Iterator<Item = (String, f64)> + '_ {
    value.split(',').map(|entry| {
        let mut parts = entry.split(';');
        let name = parts.next().unwrap_or("").trim().to_ascii_lowercase();
        let q = parts
            .filter_map(|p| p.split_once('='))
            .find(|(k, _)| k.trim().eq_ignore_ascii_case("q"))
            .map_or(1.0, |(_, v)| v.trim().parse::<f64>().unwrap_or(0.0));
        (name, q)
    })
}

/// Whether an `Accept-Encoding` value allows gzip (RFC 9110 §12.5.3): a
/// `gzip` (or `x-gzip`) entry with q > 0, or else `*` with q > 0.
pub fn accepts_gzip(value: &str) -> bool {
    let mut star = None;
    for (coding, q) in weighted(value) {
        match coding.as_str() {
            "gzip" | "x-gzip" => return q > 0.0,
            "*" => star = Some(q > 0.0),
            _ => {}
        }
    }
    star.unwrap_or(false)
}

/// A 200 response of `content_type` with `body`, gzip-compressed when
/// `gzip` and the body is at least [`OFF_RUNTIME_FROM`] bytes.
pub fn respond(content_type: &'static str, body: Vec<u8>, gzip: bool) -> Response {
    let compressed = if gzip && body.len() >= OFF_RUNTIME_FROM {
        let mut encoder =
            GzEncoder::new(Vec::with_capacity(body.len() / 2), Compression::new(LEVEL));
        encoder.write_all(&body).and_then(|_| encoder.finish()).ok()
    } else {
        None
    };
    let encoded = compressed.is_some();
    let mut res = compressed.unwrap_or(body).into_response();
    let headers = res.headers_mut();
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    if encoded {
        headers.insert(header::CONTENT_ENCODING, HeaderValue::from_static("gzip"));
        headers.insert(header::VARY, HeaderValue::from_static("accept-encoding"));
    }
    res
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    #[test]
    fn accept_encoding_honours_q_values_and_the_wildcard() {
        for (value, expect) in [
            ("gzip", true),
            ("GZip", true),
            ("x-gzip", true),
            ("br, gzip;q=0.5", true),
            ("gzip;q=0", false),
            ("gzip; q=0.0, *", false),
            ("*", true),
            ("*;q=0", false),
            ("br, deflate", false),
            ("identity", false),
            ("gzip;q=oops", false),
            ("", false),
        ] {
            assert_eq!(accepts_gzip(value), expect, "{value:?}");
        }
    }

    #[test]
    fn large_bodies_are_compressed_and_decompress_to_the_original() {
        let body: Vec<u8> = (0..OFF_RUNTIME_FROM + 10)
            .map(|i| b"0123456789,"[i % 11])
            .collect();
        let res = respond("application/json", body.clone(), true);
        assert_eq!(res.headers()[header::CONTENT_ENCODING], "gzip");
        assert_eq!(res.headers()[header::CONTENT_TYPE], "application/json");
        let bytes = body_bytes(res);
        let mut out = Vec::new();
        flate2::read::GzDecoder::new(&bytes[..])
            .read_to_end(&mut out)
            .unwrap();
        assert_eq!(out, body);
        // not accepted, or small: left as it is
        for res in [
            respond("application/json", body.clone(), false),
            respond("text/csv", b"a,b\n".to_vec(), true),
        ] {
            assert!(res.headers().get(header::CONTENT_ENCODING).is_none());
        }
    }

    fn body_bytes(res: Response) -> Vec<u8> {
        let rt = tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap();
        rt.block_on(async {
            use http_body_util::BodyExt;
            res.into_body().collect().await.unwrap().to_bytes().to_vec()
        })
    }
}
