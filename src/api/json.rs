//! The JSON body extractor: every rejection is a problem details answer.

use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::{StatusCode, header};
use serde::de::DeserializeOwned;

use super::problem::ApiError;

/// Like `axum::Json`, but rejections are [`ApiError`]s: 415 for a wrong
/// content type, 413 for a body over the limit, 400 for malformed JSON and
/// 422 (with a JSON pointer) for JSON that does not fit the request type.
#[derive(Debug, Clone)]
pub struct ApiJson<T>(pub T);

impl<S: Send + Sync, T: DeserializeOwned> FromRequest<S> for ApiJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        if !is_json(&req) {
            return Err(ApiError::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-media-type",
                "Unsupported media type",
                "the request body must be JSON, sent with Content-Type: application/json",
            ));
        }
        let bytes = Bytes::from_request(req, state).await.map_err(|rej| {
            let status = rej.status();
            if status == StatusCode::PAYLOAD_TOO_LARGE {
                ApiError::new(
                    status,
                    "body-too-large",
                    "The request body is too large",
                    "the request body exceeds the configured limit (--max-body-bytes)",
                )
            } else {
                ApiError::new(
                    status,
                    "unreadable-body",
                    "The body could not be read",
                    rej.body_text(),
                )
            }
        })?;
        parse(&bytes).map(ApiJson)
    }
}

fn is_json(req: &Request) -> bool {
    let Some(ct) = req
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
    else {
        return false;
    };
    let essence = ct
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

/// Deserializes `bytes`, turning serde's path into a JSON pointer.
pub fn parse<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    // syntax first, so that a malformed body is 400 whatever its content
    if let Err(e) = serde_json::from_slice::<serde::de::IgnoredAny>(bytes) {
        return Err(classify(&e, String::new()));
    }
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|err| {
        let pointer = pointer_of(err.path());
        let inner = err.into_inner();
        classify(&inner, pointer)
    })?;
    de.end().map_err(|e| ApiError::malformed(message_of(&e)))?;
    Ok(value)
}

fn classify(err: &serde_json::Error, pointer: String) -> ApiError {
    use serde_json::error::Category;
    let msg = message_of(err);
    match err.classify() {
        Category::Data => {
            // point at a missing field itself (an unknown one is already in the path)
            let pointer = match field_named(&msg, "missing field `") {
                Some(f) => format!("{pointer}/{}", escape(f)),
                None => pointer,
            };
            ApiError::field(pointer, friendly(msg))
        }
        _ => ApiError::malformed(format!(
            "{msg} (line {}, column {})",
            err.line(),
            err.column()
        )),
    }
}

/// serde_json's message without its " at line L column C" suffix.
fn message_of(err: &serde_json::Error) -> String {
    let full = err.to_string();
    let suffix = format!(" at line {} column {}", err.line(), err.column());
    full.strip_suffix(&suffix).unwrap_or(&full).to_owned()
}

fn field_named<'a>(msg: &'a str, prefix: &str) -> Option<&'a str> {
    let rest = msg.strip_prefix(prefix)?;
    rest.split('`').next()
}

fn friendly(msg: String) -> String {
    if msg.starts_with("unknown field") {
        format!("{msg} (unknown fields are rejected)")
    } else {
        msg
    }
}

/// RFC 6901 escaping of one reference token.
fn escape(token: &str) -> String {
    token.replace('~', "~0").replace('/', "~1")
}

fn pointer_of(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => out.push_str(&format!("/{index}")),
            Segment::Map { key } => {
                out.push('/');
                out.push_str(&escape(key));
            }
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        mass: f64,
    }
    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Outer {
        system: Inner,
        list: Option<Vec<f64>>,
    }

    fn err(body: &str) -> ApiError {
        parse::<Outer>(body.as_bytes()).unwrap_err()
    }

    #[test]
    fn pointers_name_the_field() {
        let e = err(r#"{"system": {"mass": "x"}}"#);
        assert_eq!(e.problem.status, 422);
        assert_eq!(e.problem.errors[0].pointer, "/system/mass");
        assert_eq!(
            err(r#"{"system": {}}"#).problem.errors[0].pointer,
            "/system/mass"
        );
        assert_eq!(
            err(r#"{"system": {"mass": 1, "dampnig": 2}}"#)
                .problem
                .errors[0]
                .pointer,
            "/system/dampnig"
        );
        assert_eq!(
            err(r#"{"system": {"mass": 1}, "list": [1, "a"]}"#)
                .problem
                .errors[0]
                .pointer,
            "/list/1"
        );
    }

    #[test]
    fn syntax_errors_are_400() {
        assert_eq!(err(r#"{"system": "#).problem.status, 400);
        assert_eq!(err(r#"{"system": {"mass": 1}} x"#).problem.status, 400);
        assert_eq!(err("").problem.status, 400);
    }
}
