//! Arrow IPC streams (`application/vnd.apache.arrow.stream`): answers as
//! one record batch of a [`Table`] ([`encode`]), and request bodies whose
//! columns stand for the large arrays of a JSON body ([`decode_request`]).
//!
//! Layout of an answer: one column per array of the JSON answer that runs
//! along the rows (times, frequencies, DOFs), Float64 (nullable where the
//! JSON has nulls) or UInt64 for indices, each field's metadata `unit`
//! giving its unit and `pointer` the place of its array in the JSON answer;
//! the schema metadata [`ANSWER_KEY`] holds the rest of the JSON answer
//! (scalars, lists of modes, warnings) as JSON text. So an answer's Arrow
//! and JSON forms follow one rule in both directions: a column's pointer.
//!
//! Layout of a request: each column's name is the RFC 6901 JSON pointer of
//! the array it fills (`/signal/values`, `/frf/responses/0/re`); the schema
//! metadata [`REQUEST_KEY`] holds the rest of the JSON body. The body so
//! assembled is parsed like a JSON body, so every rule and 422 is the same.

use std::collections::HashMap;
use std::sync::Arc;

use arrow_array::cast::AsArray;
use arrow_array::types::{
    Float32Type, Float64Type, Int8Type, Int16Type, Int32Type, Int64Type, UInt8Type, UInt16Type,
    UInt32Type, UInt64Type,
};
use arrow_array::{
    Array, ArrayRef, Float64Array, GenericListArray, OffsetSizeTrait, RecordBatch,
    RecordBatchOptions, UInt64Array,
};
use arrow_buffer::ScalarBuffer;
use arrow_schema::{ArrowError, DataType, Field, Schema};
use axum::http::StatusCode;
use serde_json::{Map, Value};

use super::problem::ApiError;
use super::table::{Table, Values};

/// The media type of an Arrow IPC stream.
pub const MEDIA_TYPE: &str = "application/vnd.apache.arrow.stream";

/// Schema metadata key of an answer: the JSON answer without its columns.
pub const ANSWER_KEY: &str = "vibration.answer";

/// Schema metadata key of a request: the JSON body without its columns.
pub const REQUEST_KEY: &str = "vibration.request";

/// Field metadata key of a column's unit (absent when dimensionless).
pub const UNIT_KEY: &str = "unit";

/// Field metadata key of the JSON pointer of the array of the JSON answer
/// that a column holds: putting each column there in [`ANSWER_KEY`]'s
/// value gives back the JSON answer.
pub const POINTER_KEY: &str = "pointer";

/// `table` as an Arrow IPC stream of one record batch, `answer` (JSON
/// text) under [`ANSWER_KEY`]. The columns' buffers are moved, not copied,
/// into the batch.
pub fn encode(table: Table, answer: String) -> Result<Vec<u8>, ArrowError> {
    let rows = table.rows();
    let mut fields = Vec::with_capacity(table.columns.len());
    let mut arrays: Vec<ArrayRef> = Vec::with_capacity(table.columns.len());
    for col in table.columns {
        let (data_type, nullable, array): (_, _, ArrayRef) = match col.values {
            Values::Numbers(v) => (
                DataType::Float64,
                false,
                Arc::new(Float64Array::new(ScalarBuffer::from(v), None)),
            ),
            Values::Gaps(v) => (DataType::Float64, true, Arc::new(Float64Array::from(v))),
            Values::Indices(v) => (
                DataType::UInt64,
                false,
                Arc::new(UInt64Array::new(ScalarBuffer::from(v), None)),
            ),
        };
        let mut metadata = HashMap::new();
        if !col.unit.is_empty() {
            metadata.insert(UNIT_KEY.to_owned(), col.unit.to_owned());
        }
        if let Some(pointer) = col.pointer {
            metadata.insert(POINTER_KEY.to_owned(), pointer);
        }
        let field = Field::new(col.name, data_type, nullable).with_metadata(metadata);
        fields.push(field);
        arrays.push(array);
    }
    let schema = Arc::new(Schema::new_with_metadata(
        fields,
        HashMap::from([(ANSWER_KEY.to_owned(), answer)]),
    ));
    let options = RecordBatchOptions::new().with_row_count(Some(rows));
    let batch = RecordBatch::try_new_with_options(schema.clone(), arrays, &options)?;
    let mut writer = arrow_ipc::writer::StreamWriter::try_new(Vec::new(), &schema)?;
    writer.write(&batch)?;
    writer.finish()?;
    writer.into_inner()
}

/// The JSON body an Arrow IPC request body stands for: [`REQUEST_KEY`]'s
/// object (`{}` when absent) with each column's values, as numbers (a null
/// entry as null), at the JSON pointer that is its name. 400 for bytes that
/// are not an Arrow stream, 422 naming the column for a column that cannot
/// be placed.
pub fn decode_request(bytes: &[u8]) -> Result<Value, ApiError> {
    // arrow-rs validates what it reads; a panic on a malformed stream is
    // still the client's fault, not the service's
    std::panic::catch_unwind(|| decode(bytes)).unwrap_or_else(|_| Err(unreadable("malformed")))
}

fn decode(bytes: &[u8]) -> Result<Value, ApiError> {
    let reader = arrow_ipc::reader::StreamReader::try_new(std::io::Cursor::new(bytes), None)
        .map_err(|e| unreadable(&e.to_string()))?;
    let schema = reader.schema();
    let mut body = match schema.metadata().get(REQUEST_KEY) {
        None => Value::Object(Map::new()),
        Some(text) => match serde_json::from_str::<Value>(text) {
            Ok(v @ Value::Object(_)) => v,
            Ok(_) => {
                return Err(ApiError::field(
                    "",
                    format!("{REQUEST_KEY} must be a JSON object"),
                ));
            }
            Err(e) => return Err(unreadable(&format!("{REQUEST_KEY} is not JSON: {e}"))),
        },
    };
    let mut columns: Vec<Vec<Value>> = vec![Vec::new(); schema.fields().len()];
    for batch in reader {
        let batch = batch.map_err(|e| unreadable(&e.to_string()))?;
        for (i, array) in batch.columns().iter().enumerate() {
            let name = schema.field(i).name();
            numbers(array.as_ref(), &mut columns[i])
                .ok_or_else(|| ApiError::field(name.clone(), not_numeric(array.data_type())))?;
        }
    }
    for (field, values) in schema.fields().iter().zip(columns) {
        place(&mut body, field.name(), Value::Array(values))?;
    }
    Ok(body)
}

/// Appends the entries of a numeric array to `out` as JSON numbers (null
/// for a null entry, or a number JSON cannot write), or those of each row
/// of a list of numbers in turn (a null row adds none), so that columns of
/// different lengths fit one batch of one row; `None` for any other type.
fn numbers(array: &dyn Array, out: &mut Vec<Value>) -> Option<()> {
    match array.data_type() {
        DataType::List(_) => rows(array.as_list::<i32>(), out),
        DataType::LargeList(_) => rows(array.as_list::<i64>(), out),
        _ => primitives(array, out),
    }
}

/// [`numbers`] of each valid row of a list array, in order.
fn rows<O: OffsetSizeTrait>(list: &GenericListArray<O>, out: &mut Vec<Value>) -> Option<()> {
    (0..list.len())
        .filter(|&k| list.is_valid(k))
        .try_for_each(|k| primitives(list.value(k).as_ref(), out))
}

/// [`numbers`] of an array of numbers.
fn primitives(array: &dyn Array, out: &mut Vec<Value>) -> Option<()> {
    macro_rules! push {
        ($t:ty, $conv:expr) => {{
            let a = array.as_primitive::<$t>();
            out.extend((0..a.len()).map(|k| {
                if a.is_null(k) {
                    Value::Null
                } else {
                    $conv(a.value(k))
                }
            }));
        }};
    }
    let float = |x: f64| serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number);
    match array.data_type() {
        DataType::Float64 => push!(Float64Type, float),
        DataType::Float32 => push!(Float32Type, |x: f32| float(f64::from(x))),
        DataType::Int8 => push!(Int8Type, |x: i8| Value::from(x)),
        DataType::Int16 => push!(Int16Type, |x: i16| Value::from(x)),
        DataType::Int32 => push!(Int32Type, |x: i32| Value::from(x)),
        DataType::Int64 => push!(Int64Type, |x: i64| Value::from(x)),
        DataType::UInt8 => push!(UInt8Type, |x: u8| Value::from(x)),
        DataType::UInt16 => push!(UInt16Type, |x: u16| Value::from(x)),
        DataType::UInt32 => push!(UInt32Type, |x: u32| Value::from(x)),
        DataType::UInt64 => push!(UInt64Type, |x: u64| Value::from(x)),
        _ => return None,
    }
    Some(())
}

fn not_numeric(t: &DataType) -> String {
    format!(
        "is a column of {t}: the columns of a request must be numbers (integers or floats), \
         or lists of numbers"
    )
}

/// Puts `value` at the JSON pointer `pointer` of `body`, making the objects
/// (or, before an index, the arrays) on the way; an index may be one past
/// the end of its array, which appends.
pub(crate) fn place(body: &mut Value, pointer: &str, value: Value) -> Result<(), ApiError> {
    let bad = |why: &str| ApiError::field(pointer, format!("this column cannot be placed: {why}"));
    let Some(rest) = pointer.strip_prefix('/') else {
        return Err(bad(
            "its name must be a JSON pointer such as /signal/values",
        ));
    };
    let tokens: Vec<String> = rest
        .split('/')
        .map(|t| t.replace("~1", "/").replace("~0", "~"))
        .collect();
    let mut at = body;
    for (k, token) in tokens.iter().enumerate() {
        let last = k + 1 == tokens.len();
        let fresh = || match tokens.get(k + 1) {
            Some(next) if next.parse::<usize>().is_ok() => Value::Array(Vec::new()),
            _ => Value::Object(Map::new()),
        };
        at = match at {
            Value::Object(map) => {
                if last {
                    if map.contains_key(token.as_str()) {
                        return Err(bad("the body already has a value there"));
                    }
                    map.insert(token.clone(), value);
                    return Ok(());
                }
                map.entry(token.clone()).or_insert_with(fresh)
            }
            Value::Array(items) => {
                let i: usize = token
                    .parse()
                    .map_err(|_| bad(&format!("`{token}` is not an index of an array")))?;
                if i > items.len() {
                    return Err(bad(&format!("index {i} is past the end of its array")));
                }
                if last {
                    if i < items.len() {
                        return Err(bad("the body already has a value there"));
                    }
                    items.push(value);
                    return Ok(());
                }
                if i == items.len() {
                    items.push(fresh());
                }
                &mut items[i]
            }
            _ => return Err(bad("a number, string or null is on its path")),
        };
    }
    Err(bad(
        "its name must be a JSON pointer such as /signal/values",
    ))
}

/// 400: the body is not a readable Arrow IPC stream.
fn unreadable(why: &str) -> ApiError {
    ApiError::new(
        StatusCode::BAD_REQUEST,
        "malformed-arrow",
        "The body is not a readable Arrow IPC stream",
        format!("the body is not a readable Arrow IPC stream ({MEDIA_TYPE}): {why}"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::http::table::Column;

    fn request(columns: Vec<(&str, ArrayRef)>, rest: Option<&str>) -> Vec<u8> {
        let fields: Vec<Field> = columns
            .iter()
            .map(|(n, a)| Field::new(*n, a.data_type().clone(), true))
            .collect();
        let metadata = rest
            .map(|r| HashMap::from([(REQUEST_KEY.to_owned(), r.to_owned())]))
            .unwrap_or_default();
        let schema = Arc::new(Schema::new_with_metadata(fields, metadata));
        let batch =
            RecordBatch::try_new(schema.clone(), columns.into_iter().map(|c| c.1).collect())
                .unwrap();
        let mut w = arrow_ipc::writer::StreamWriter::try_new(Vec::new(), &schema).unwrap();
        w.write(&batch).unwrap();
        w.finish().unwrap();
        w.into_inner().unwrap()
    }

    #[test]
    fn an_answer_reads_back_with_its_columns_units_and_rest() {
        let table = Table::new(vec![
            Column::numbers("time_s", "s", vec![0.0, 0.5]),
            Column::gaps("amplitude", "m", vec![Some(1.0), None]).at("/a/0"),
            Column::indices("dof", [3, 4]),
        ]);
        let bytes = encode(table, r#"{"method":"x"}"#.into()).unwrap();
        let mut reader =
            arrow_ipc::reader::StreamReader::try_new(std::io::Cursor::new(bytes), None).unwrap();
        let schema = reader.schema();
        assert_eq!(schema.metadata()[ANSWER_KEY], r#"{"method":"x"}"#);
        assert_eq!(schema.field(0).metadata()[UNIT_KEY], "s");
        assert_eq!(schema.field(1).metadata()[POINTER_KEY], "/a/0");
        assert!(schema.field(2).metadata().is_empty());
        let batch = reader.next().unwrap().unwrap();
        assert_eq!(batch.num_rows(), 2);
        let amp = batch.column(1).as_primitive::<Float64Type>();
        assert_eq!((amp.value(0), amp.is_null(1)), (1.0, true));
        let dof = batch.column(2).as_primitive::<UInt64Type>();
        assert_eq!(dof.values().to_vec(), vec![3, 4]);
        assert!(reader.next().is_none());
    }

    #[test]
    fn an_empty_table_is_a_stream_of_no_rows() {
        let bytes = encode(Table::default(), "{}".into()).unwrap();
        let reader =
            arrow_ipc::reader::StreamReader::try_new(std::io::Cursor::new(bytes), None).unwrap();
        let rows: usize = reader.map(|b| b.unwrap().num_rows()).sum();
        assert_eq!(rows, 0);
    }

    #[test]
    fn request_columns_fill_their_pointers() {
        let bytes = request(
            vec![
                (
                    "/signal/values",
                    Arc::new(Float64Array::from(vec![1.0, 2.5])),
                ),
                (
                    "/frf/responses/0/re",
                    Arc::new(arrow_array::Int32Array::from(vec![Some(1), None])),
                ),
                (
                    "/frf/responses/1/im",
                    Arc::new(arrow_array::Float32Array::from(vec![0.5, 2.0])),
                ),
            ],
            Some(r#"{"signal": {"sample_rate": {"hz": 100}}}"#),
        );
        let body = decode_request(&bytes).unwrap();
        assert_eq!(
            body,
            serde_json::json!({
                "signal": {"sample_rate": {"hz": 100}, "values": [1.0, 2.5]},
                "frf": {"responses": [{"re": [1, null]}, {"im": [0.5, 2.0]}]}
            })
        );
    }

    /// List columns: each valid row's numbers in turn (a null row adds
    /// none), so that arrays of different lengths share one batch.
    #[test]
    fn list_columns_fill_their_pointers_with_their_rows() {
        use arrow_array::types::Int64Type;
        use arrow_array::{LargeListArray, ListArray};
        let masses = ListArray::from_iter_primitive::<Float64Type, _, _>(vec![
            Some(vec![Some(1.0), Some(2.0), Some(3.0)]),
            None,
            Some(vec![Some(4.0)]),
        ]);
        let j = LargeListArray::from_iter_primitive::<Int64Type, _, _>(vec![
            Some(vec![None, Some(1)]),
            Some(vec![]),
            None,
        ]);
        let bytes = request(
            vec![
                ("/model/masses", Arc::new(masses)),
                ("/model/springs/j", Arc::new(j)),
            ],
            None,
        );
        let body = decode_request(&bytes).unwrap();
        assert_eq!(
            body,
            serde_json::json!({"model": {"masses": [1.0, 2.0, 3.0, 4.0], "springs": {"j": [null, 1]}}})
        );
        // a list of strings is still no column of numbers
        let words = ListArray::new(
            Arc::new(Field::new("item", DataType::Utf8, true)),
            arrow_buffer::OffsetBuffer::new(vec![0, 1].into()),
            Arc::new(arrow_array::StringArray::from(vec!["x"])),
            None,
        );
        let e = decode_request(&request(vec![("/w", Arc::new(words))], None)).unwrap_err();
        assert_eq!(
            (e.problem.status, e.problem.errors[0].pointer.as_str()),
            (422, "/w")
        );
    }

    #[test]
    fn bad_request_bodies_are_refused_with_the_column_named() {
        let ints = || -> ArrayRef { Arc::new(Float64Array::from(vec![1.0])) };
        // (columns, the JSON part, the pointer of the 422)
        type Case<'a> = (Vec<(&'a str, ArrayRef)>, Option<&'a str>, &'a str);
        let cases: Vec<Case> = vec![
            (vec![("values", ints())], None, "values"),
            (vec![("/a", ints())], Some(r#"{"a": 1}"#), "/a"),
            (vec![("/a/b", ints())], Some(r#"{"a": 1}"#), "/a/b"),
            (vec![("/a/2", ints())], Some(r#"{"a": []}"#), "/a/2"),
            (vec![("/a/x", ints())], Some(r#"{"a": []}"#), "/a/x"),
            (
                vec![(
                    "/s",
                    Arc::new(arrow_array::StringArray::from(vec!["x"])) as ArrayRef,
                )],
                None,
                "/s",
            ),
            (vec![("/a", ints())], Some("[1]"), ""),
        ];
        for (columns, rest, pointer) in cases {
            let e = decode_request(&request(columns, rest)).unwrap_err();
            assert_eq!(e.problem.status, 422, "{pointer}: {e:?}");
            assert_eq!(e.problem.errors[0].pointer, pointer, "{e:?}");
        }
        for junk in [&b""[..], b"{\"a\": 1}", &[0xff; 64]] {
            assert_eq!(decode_request(junk).unwrap_err().problem.status, 400);
        }
        let e = decode_request(&request(vec![("/a", ints())], Some("{"))).unwrap_err();
        assert_eq!(e.problem.status, 400);
    }
}
