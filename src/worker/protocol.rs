//! The frames between the server and a worker: one request in, one answer
//! out, over the worker's standard input and output.
//!
//! A frame is `[u32 head length][head as JSON][u64 body length][body]`,
//! lengths little-endian. Both sides refuse a frame over its limit before
//! reading it, so a broken peer cannot make the other allocate without
//! bound.

use std::io::{self, Read, Write};

use axum::http::{HeaderMap, HeaderName, HeaderValue};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};

/// Largest frame head (method, URI, headers).
pub const MAX_HEAD_BYTES: usize = 1 << 20;

/// What the server sends: the request as the client sent it.
#[derive(Debug, Serialize, Deserialize)]
pub struct RequestHead {
    pub method: String,
    pub uri: String,
    pub headers: Vec<(String, String)>,
    /// Time left to the computation's deadline, in milliseconds.
    pub deadline_ms: u64,
}

/// What the worker sends back before the answer's body.
#[derive(Debug, Serialize, Deserialize)]
pub struct AnswerHead {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    /// The worker's resident memory after the answer, in bytes (0 when
    /// unknown); the server replaces a worker that keeps too much.
    pub resident_bytes: u64,
}

/// The first frame a worker writes, once it is ready for requests.
#[derive(Debug, Serialize, Deserialize, PartialEq, Eq)]
pub struct Hello {
    /// The worker's version, which must be the server's.
    pub version: String,
}

impl Hello {
    /// This build's hello.
    pub fn new() -> Self {
        Self {
            version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

impl Default for Hello {
    fn default() -> Self {
        Self::new()
    }
}

/// The first line a worker reads: its settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WorkerSettings {
    pub limits: crate::api::common::Limits,
    /// The larger of the JSON and the Arrow body limits.
    pub max_body_bytes: usize,
    pub max_answer_bytes: usize,
    pub memory_budget_bytes: u64,
    pub lapack: String,
    pub log_json: bool,
    pub log: String,
}

/// Headers a frame does not carry: the hop-by-hop ones, and the length
/// (the frame's own).
const NOT_CARRIED: [&str; 6] = [
    "connection",
    "keep-alive",
    "transfer-encoding",
    "te",
    "upgrade",
    "content-length",
];

/// A message's headers as frame pairs: those with a text value, less
/// [`NOT_CARRIED`].
pub fn header_pairs(headers: &HeaderMap) -> Vec<(String, String)> {
    headers
        .iter()
        .filter(|(k, _)| !NOT_CARRIED.contains(&k.as_str()))
        .filter_map(|(k, v)| Some((k.as_str().to_owned(), v.to_str().ok()?.to_owned())))
        .collect()
}

/// Frame pairs back into `headers` (a pair that is no header, or one not
/// carried, is left out).
pub fn append_headers(pairs: Vec<(String, String)>, headers: &mut HeaderMap) {
    for (k, v) in pairs {
        if let (Ok(k), Ok(v)) = (HeaderName::try_from(k), HeaderValue::try_from(v))
            && !NOT_CARRIED.contains(&k.as_str())
        {
            headers.append(k, v);
        }
    }
}

fn too_large(what: &str, n: u64, limit: usize) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("frame {what} of {n} bytes is over the limit of {limit}"),
    )
}

fn encode_head(head: &impl Serialize) -> io::Result<Vec<u8>> {
    serde_json::to_vec(head).map_err(io::Error::other)
}

fn decode_head<H: DeserializeOwned>(bytes: &[u8]) -> io::Result<H> {
    serde_json::from_slice(bytes).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
}

/// Writes one frame (blocking).
pub fn write_frame(w: &mut impl Write, head: &impl Serialize, body: &[u8]) -> io::Result<()> {
    let head = encode_head(head)?;
    w.write_all(&(head.len() as u32).to_le_bytes())?;
    w.write_all(&head)?;
    w.write_all(&(body.len() as u64).to_le_bytes())?;
    w.write_all(body)?;
    w.flush()
}

/// Reads one frame (blocking); `Ok(None)` at a clean end of input.
pub fn read_frame<H: DeserializeOwned>(
    r: &mut impl Read,
    max_body: usize,
) -> io::Result<Option<(H, Vec<u8>)>> {
    let mut len = [0u8; 4];
    match r.read_exact(&mut len) {
        Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => return Ok(None),
        other => other?,
    }
    let head_len = u32::from_le_bytes(len) as usize;
    if head_len > MAX_HEAD_BYTES {
        return Err(too_large("head", head_len as u64, MAX_HEAD_BYTES));
    }
    let mut head = vec![0; head_len];
    r.read_exact(&mut head)?;
    let mut len = [0u8; 8];
    r.read_exact(&mut len)?;
    let body_len = u64::from_le_bytes(len);
    if body_len > max_body as u64 {
        return Err(too_large("body", body_len, max_body));
    }
    let mut body = vec![0; body_len as usize];
    r.read_exact(&mut body)?;
    Ok(Some((decode_head(&head)?, body)))
}

/// Writes one frame (async).
pub async fn send_frame(
    w: &mut (impl AsyncWrite + Unpin),
    head: &impl Serialize,
    body: &[u8],
) -> io::Result<()> {
    let head = encode_head(head)?;
    w.write_all(&(head.len() as u32).to_le_bytes()).await?;
    w.write_all(&head).await?;
    w.write_all(&(body.len() as u64).to_le_bytes()).await?;
    w.write_all(body).await?;
    w.flush().await
}

/// Reads one frame (async); an end of input is an error here.
pub async fn receive_frame<H: DeserializeOwned>(
    r: &mut (impl AsyncRead + Unpin),
    max_body: usize,
) -> io::Result<(H, Vec<u8>)> {
    let head_len = r.read_u32_le().await? as usize;
    if head_len > MAX_HEAD_BYTES {
        return Err(too_large("head", head_len as u64, MAX_HEAD_BYTES));
    }
    let mut head = vec![0; head_len];
    r.read_exact(&mut head).await?;
    let body_len = r.read_u64_le().await?;
    if body_len > max_body as u64 {
        return Err(too_large("body", body_len, max_body));
    }
    let mut body = vec![0; body_len as usize];
    r.read_exact(&mut body).await?;
    Ok((decode_head(&head)?, body))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_travel_as_pairs_without_the_hop_by_hop_ones() {
        let mut h = HeaderMap::new();
        h.insert("content-type", HeaderValue::from_static("application/json"));
        h.insert("content-length", HeaderValue::from_static("12"));
        h.insert("connection", HeaderValue::from_static("keep-alive"));
        h.append("vary", HeaderValue::from_static("origin"));
        h.append("vary", HeaderValue::from_static("accept-encoding"));
        h.insert("x-bytes", HeaderValue::from_bytes(b"\xff").unwrap());
        let pairs = header_pairs(&h);
        assert_eq!(pairs.len(), 3, "{pairs:?}");
        let mut back = HeaderMap::new();
        let mut with_bad = pairs.clone();
        with_bad.push(("bad name".into(), "x".into()));
        with_bad.push(("transfer-encoding".into(), "chunked".into()));
        append_headers(with_bad, &mut back);
        assert_eq!(back["content-type"], "application/json");
        let vary: Vec<_> = back.get_all("vary").iter().collect();
        assert_eq!(vary, ["origin", "accept-encoding"]);
        assert_eq!(back.len(), 3);
    }

    #[test]
    fn a_frame_reads_back_as_written_and_an_oversized_one_is_refused() {
        let head = AnswerHead {
            status: 200,
            headers: vec![("content-type".into(), "application/json".into())],
            resident_bytes: 7,
        };
        let mut buf = Vec::new();
        write_frame(&mut buf, &head, b"{\"a\":1}").unwrap();
        let (back, body): (AnswerHead, Vec<u8>) =
            read_frame(&mut buf.as_slice(), 100).unwrap().unwrap();
        assert_eq!((back.status, back.resident_bytes), (200, 7));
        assert_eq!(back.headers, head.headers);
        assert_eq!(body, b"{\"a\":1}");
        let refused = read_frame::<AnswerHead>(&mut buf.as_slice(), 3).unwrap_err();
        assert_eq!(refused.kind(), io::ErrorKind::InvalidData, "{refused}");
        assert!(
            read_frame::<AnswerHead>(&mut [].as_slice(), 3)
                .unwrap()
                .is_none()
        );
    }
}
