//! The JSON body extractor: every rejection is a problem details answer.

use std::any::Any;
use std::sync::{Arc, Mutex};

use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::{StatusCode, header};
use serde::de::{DeserializeOwned, IgnoredAny};

use super::objects::Objects;
use super::problem::ApiError;

/// Like `axum::Json`, but rejections are [`ApiError`]s: 415 for a wrong
/// content type, 413 for a body over the limit, 400 for malformed JSON and
/// 422 (with a JSON pointer) for JSON that does not fit the request type.
#[derive(Debug, Clone)]
pub struct ApiJson<T>(pub T);

/// Bodies larger than this are parsed on a blocking thread: a model of a
/// few hundred DOFs is megabytes of JSON, milliseconds of parsing that
/// would otherwise hold up the async runtime (and `/health`).
const PARSE_INLINE_UP_TO: usize = 64 * 1024;

impl<S: Send + Sync, T: DeserializeOwned + Send + 'static> FromRequest<S> for ApiJson<T> {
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
        if let Some(value) = req.extensions().get::<Parsed>().and_then(Parsed::take) {
            return Ok(ApiJson(value));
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
        if bytes.len() <= PARSE_INLINE_UP_TO {
            return parse(&bytes).map(ApiJson);
        }
        tokio::task::spawn_blocking(move || parse(&bytes))
            .await
            .map_err(|_| ApiError::internal("parsing the request failed unexpectedly"))?
            .map(ApiJson)
    }
}

/// A request body the server has already parsed, to decide where it is
/// computed ([`crate::api::in_process`]): [`ApiJson`] takes it rather than
/// parsing the bytes again.
#[derive(Clone)]
pub struct Parsed(Arc<Mutex<Option<Box<dyn Any + Send>>>>);

impl Parsed {
    pub fn new<T: Send + 'static>(value: T) -> Self {
        Self(Arc::new(Mutex::new(Some(Box::new(value)))))
    }

    /// The value, once, if it is a `T`.
    fn take<T: 'static>(&self) -> Option<T> {
        let mut slot = self.0.lock().ok()?;
        match slot.take()?.downcast::<T>() {
            Ok(value) => Some(*value),
            Err(other) => {
                *slot = Some(other);
                None
            }
        }
    }
}

/// Like [`ApiJson`], but the body may also be an Arrow IPC stream
/// (`Content-Type: application/vnd.apache.arrow.stream`), CSV
/// (`text/csv`) or, where the request type has a [`Records::UFF`] layout,
/// a universal file (`text/x-uff`), whose columns or datasets stand for the
/// JSON body's large arrays ([`super::arrow::decode_request`],
/// [`super::csv::decode_request`], [`super::uff::decode_request`]); the
/// body so assembled is parsed as a JSON one, with the same 422s. For the
/// endpoints that take measured records.
#[derive(Debug, Clone)]
pub struct ApiRecords<T>(pub T);

/// A request type that takes measured records ([`ApiRecords`]).
pub trait Records {
    /// Where the datasets 58 of a universal file go; `None` (the default):
    /// the endpoint does not take one (415).
    const UFF: Option<super::uff::Layout> = None;
}

/// The decoders of the record bodies.
enum Form {
    Arrow,
    Csv,
    Uff(super::uff::Layout),
}

impl Form {
    fn decode(&self, bytes: &[u8]) -> Result<serde_json::Value, ApiError> {
        match self {
            Self::Arrow => super::arrow::decode_request(bytes),
            Self::Csv => super::csv::decode_request(bytes),
            Self::Uff(layout) => super::uff::decode_request(bytes, *layout),
        }
    }
}

impl<S: Send + Sync, T: DeserializeOwned + Records + Send + 'static> FromRequest<S>
    for ApiRecords<T>
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let media = media_type(&req);
        let form = if media == super::arrow::MEDIA_TYPE {
            Form::Arrow
        } else if media == super::csv::MEDIA_TYPE {
            Form::Csv
        } else if let (true, Some(layout)) = (media == super::uff::MEDIA_TYPE, T::UFF) {
            Form::Uff(layout)
        } else {
            return ApiJson::from_request(req, state)
                .await
                .map(|ApiJson(v)| ApiRecords(v));
        };
        let bytes = Bytes::from_request(req, state).await.map_err(|rej| {
            ApiError::new(
                rej.status(),
                "unreadable-body",
                "The body could not be read",
                rej.body_text(),
            )
        })?;
        tokio::task::spawn_blocking(move || form.decode(&bytes).and_then(parse_value))
            .await
            .map_err(|_| ApiError::internal("parsing the request failed unexpectedly"))?
            .map(ApiRecords)
    }
}

/// The lower-cased media type of the request's `Content-Type` ("" when
/// absent), without parameters.
pub fn media_type(req: &Request) -> String {
    req.headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|ct| ct.split(';').next())
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase()
}

fn is_json(req: &Request) -> bool {
    let essence = media_type(req);
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

/// Deserializes `bytes` as the request type `T`, straight from the bytes
/// (a struct given as an array is refused by [`Objects`]). A valid body
/// takes one pass that tracks nothing. A refused one is read again to say
/// why: syntax first (400, in a pass that builds nothing), then the typed
/// fields with serde's path (422 naming the field as a JSON pointer).
pub fn parse<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    if let Ok(value) = T::deserialize(Objects(&mut de)).and_then(|v| de.end().map(|()| v)) {
        return Ok(value);
    }
    serde_json::from_slice::<IgnoredAny>(bytes).map_err(|e| classify(&e, String::new()))?;
    let mut de = serde_json::Deserializer::from_slice(bytes);
    serde_path_to_error::deserialize(Objects(&mut de)).map_err(|err| {
        let pointer = pointer_of(err.path());
        classify(&err.into_inner(), pointer)
    })
}

/// Deserializes an assembled JSON value as the request type `T`, with the
/// 422s of [`parse`]: like it, one pass that tracks nothing for a valid
/// value, and serde's path only to say why one is refused.
pub fn parse_value<T: DeserializeOwned>(value: serde_json::Value) -> Result<T, ApiError> {
    if let Ok(v) = T::deserialize(Objects(&value)) {
        return Ok(v);
    }
    serde_path_to_error::deserialize(Objects(value)).map_err(|err| {
        let pointer = pointer_of(err.path());
        classify(&err.into_inner(), pointer)
    })
}

fn classify(err: &serde_json::Error, pointer: String) -> ApiError {
    use serde_json::error::Category;
    let msg = message_of(err);
    match err.classify() {
        Category::Data => {
            // point at a field a message names (an unknown one is already in the path)
            let field = field_named(&msg, "missing field `").or(field_named(&msg, "field `"));
            let pointer = match field {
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
    use crate::api::sdof::free_response::FreeResponseRequest;
    use crate::api::sdof::properties::PropertiesRequest;

    fn err(body: &str) -> ApiError {
        parse::<PropertiesRequest>(body.as_bytes()).unwrap_err()
    }

    #[test]
    fn a_parsed_body_is_taken_once_and_only_as_its_own_type() {
        let parsed = Parsed::new(7_u32);
        assert_eq!(parsed.take::<i64>(), None);
        assert_eq!(parsed.clone().take::<u32>(), Some(7));
        assert_eq!(parsed.take::<u32>(), None);
    }

    #[test]
    fn a_valid_body_with_trailing_bytes_is_malformed() {
        let body = r#"{"system": {"mass": 1, "stiffness": 4}} x"#;
        assert_eq!(err(body).problem.status, 400);
        assert!(parse::<PropertiesRequest>(&body.as_bytes()[..body.len() - 2]).is_ok());
    }

    #[test]
    fn arrays_are_not_objects() {
        let e = err(r#"{"system": [1, 2]}"#);
        assert_eq!(e.problem.errors[0].pointer, "/system", "{e:?}");
        assert_eq!(
            e.problem.errors[0].message,
            "must be an object, not an array"
        );
        let free = |body: &str| parse::<FreeResponseRequest>(body.as_bytes());
        let nested = r#"{"system": {"mass": 1, "stiffness": 1}, "initial": [null, null], "time": {"values": [1]}}"#;
        let e = free(nested).unwrap_err();
        assert_eq!(e.problem.errors[0].pointer, "/initial", "{e:?}");
        let frequency = r#"{"system": {"natural_frequency": [1]}}"#;
        assert_eq!(
            err(frequency).problem.errors[0].pointer,
            "/system/natural_frequency"
        );
        let ok =
            r#"{"system": {"mass": 1, "stiffness": 1}, "initial": {}, "time": {"values": [1, 2]}}"#;
        assert!(free(ok).is_ok());
    }

    #[test]
    fn pointers_name_the_field() {
        let cases = [
            (r#"{"system": {"mass": "x"}}"#, "/system/mass"),
            ("{}", "/system"),
            (
                r#"{"system": {"mass": 1, "dampnig": 2}}"#,
                "/system/dampnig",
            ),
            (
                r#"{"system": {"natural_frequency": {"hz": "a"}}}"#,
                "/system/natural_frequency/hz",
            ),
        ];
        for (body, pointer) in cases {
            let e = err(body);
            assert_eq!(e.problem.status, 422, "{body}");
            assert_eq!(e.problem.errors[0].pointer, pointer, "{body}");
        }
    }

    #[test]
    fn syntax_errors_are_400() {
        assert_eq!(err(r#"{"system": "#).problem.status, 400);
        assert_eq!(err(r#"{"system": {"mass": 1}} x"#).problem.status, 400);
        assert_eq!(err("").problem.status, 400);
    }
}
