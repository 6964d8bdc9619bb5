//! CSV request bodies for the endpoints that take measured records
//! (`Content-Type: text/csv`): a header row names each column by the JSON
//! pointer of the array it fills (`/outputs/0`, `/time_s`), each row after
//! it gives one sample of every column, and a line `# request: {…}` before
//! the header may hold the rest of the JSON body (other `#` lines are
//! comments). Cells are numbers; a column ends at its last non-empty cell,
//! an empty cell before that is `null`. The body so assembled is checked
//! like a JSON body.

use axum::http::StatusCode;
use serde_json::{Map, Value};

use super::problem::ApiError;

/// The media type of a CSV request body.
pub const MEDIA_TYPE: &str = "text/csv";
/// The comment that carries the rest of the body.
const REQUEST_LINE: &str = "request:";

fn unreadable(why: &str) -> ApiError {
    ApiError::new(
        StatusCode::BAD_REQUEST,
        "malformed-csv",
        "The body is not readable CSV",
        format!("the body is not readable CSV ({MEDIA_TYPE}): {why}"),
    )
}

/// Splits a CSV line at commas, each cell trimmed and unquoted.
fn cells(line: &str) -> Vec<&str> {
    line.split(',')
        .map(|c| c.trim().trim_matches('"').trim())
        .collect()
}

/// The object of a `# request: {…}` comment (given its text after `#`),
/// `None` for another comment: 400 when it is not JSON, 422 when not an
/// object. Shared with [`super::uff`].
pub(super) fn request_line(comment: &str) -> Result<Option<Value>, ApiError> {
    let Some(json) = comment.trim_start().strip_prefix(REQUEST_LINE) else {
        return Ok(None);
    };
    match serde_json::from_str::<Value>(json) {
        Ok(v @ Value::Object(_)) => Ok(Some(v)),
        Ok(_) => Err(ApiError::field("", "`# request:` must be a JSON object")),
        Err(e) => Err(ApiError::malformed(format!(
            "`# request:` is not JSON: {e}"
        ))),
    }
}

/// The JSON body a CSV request body stands for: the `# request:` object
/// (`{}` when absent) with each column's numbers at the JSON pointer that
/// is its name. 400 for text that is not UTF-8 or has no header, 422
/// naming the cell or column that cannot be read or placed.
pub fn decode_request(bytes: &[u8]) -> Result<Value, ApiError> {
    let text = std::str::from_utf8(bytes).map_err(|e| unreadable(&e.to_string()))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut body = Value::Object(Map::new());
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let header = loop {
        let Some((_, line)) = lines.next() else {
            return Err(unreadable("no header row naming the columns"));
        };
        let Some(comment) = line.trim_start().strip_prefix('#') else {
            break cells(line);
        };
        if let Some(request) = request_line(comment)? {
            body = request;
        }
    };
    let mut columns: Vec<Vec<Value>> = vec![Vec::new(); header.len()];
    let mut filled = vec![0usize; header.len()];
    for (row, (number, line)) in lines.enumerate() {
        let row_cells = cells(line);
        if row_cells.len() > header.len() {
            return Err(ApiError::field(
                "",
                format!(
                    "CSV line {}: {} cells, the header names {} columns",
                    number + 1,
                    row_cells.len(),
                    header.len()
                ),
            ));
        }
        for (c, cell) in row_cells.into_iter().enumerate() {
            if cell.is_empty() {
                columns[c].push(Value::Null);
                continue;
            }
            let value = cell
                .parse::<f64>()
                .ok()
                .and_then(serde_json::Number::from_f64)
                .ok_or_else(|| {
                    ApiError::field(
                        format!("{}/{row}", header[c]),
                        format!("CSV line {}: `{cell}` is not a finite number", number + 1),
                    )
                })?;
            columns[c].push(Value::Number(value));
            filled[c] = columns[c].len();
        }
    }
    for ((name, mut values), n) in header.iter().zip(columns).zip(filled) {
        values.truncate(n);
        super::arrow::place(&mut body, name, Value::Array(values))?;
    }
    Ok(body)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn columns_go_to_their_pointers_with_the_request_line() {
        let csv = "# a comment\n# request: {\"sample_rate\": {\"hz\": 10}}\n\
                   /outputs/0, /outputs/1,\"/time_s\"\n1,2,0\n3,,0.1\n5,6,\n";
        let body = decode_request(csv.as_bytes()).unwrap();
        assert_eq!(
            body,
            json!({"sample_rate": {"hz": 10}, "outputs": [[1.0, 3.0, 5.0], [2.0, null, 6.0]],
                   "time_s": [0.0, 0.1]})
        );
    }

    #[test]
    fn bad_cells_rows_and_headers_are_named() {
        let bad = decode_request(b"/x\n1\nabc\n").unwrap_err();
        assert!(format!("{bad:?}").contains("/x/1"), "{bad:?}");
        let ragged = decode_request(b"/x\n1,2\n").unwrap_err();
        assert!(format!("{ragged:?}").contains("2 cells"), "{ragged:?}");
        assert!(decode_request(b"x\n1\n").is_err());
        assert!(decode_request(b"# only a comment\n").is_err());
        assert!(decode_request(&[0xff, 0xfe]).is_err());
        assert!(decode_request(b"/x\ninf\n").is_err());
    }
}
