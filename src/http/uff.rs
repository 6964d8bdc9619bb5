//! Universal file format 58 request bodies (ASCII, `Content-Type:
//! text/x-uff`), as measurement systems and `pyuff` write them: each
//! dataset 58 is one function at a DOF (a time record, an FRF) and goes
//! where the endpoint's [`Layout`] says, in file order. Datasets of other
//! types (151 headers, 164 units, 15 nodes, …) are skipped; lines starting
//! with `#` before the first dataset are comments, and `# request: {…}`
//! holds the rest of the JSON body, as in CSV. Values are taken in SI
//! units, as the file holds them. The body so assembled is checked like a
//! JSON body.
//!
//! Dataset 58 (I-DEAS universal file format): a `-1` line, a `58` line,
//! five ID lines, then records 6 (function type, response and reference
//! node and direction; `2(I5,I10),2(1X,10A1,I10,I4)`), 7 (ordinate data
//! type, points, even spacing, abscissa minimum and increment), 8 to 11
//! (the abscissa, ordinate, denominator and z axes, each starting with its
//! specific data type), the values, and a closing `-1` line.

use axum::http::StatusCode;
use serde_json::{Map, Number, Value};

use super::problem::ApiError;

/// The media type of a UFF request body.
pub const MEDIA_TYPE: &str = "text/x-uff";

/// Where an endpoint puts the datasets 58 of a file.
#[derive(Debug, Clone, Copy)]
pub enum Layout {
    /// Time records (function type 0 or 1). Forces (ordinate type 9,
    /// reaction, or 13, excitation) go to `inputs`, or are refused when it
    /// is `None`; the others go to `outputs`, and their common quantity
    /// (ordinate type 8, 11 or 12) to the key `quantity`, where the
    /// endpoint takes one. The shared abscissa is `/sample_rate` (even) or
    /// `/time_s` (uneven).
    Records {
        inputs: Option<&'static str>,
        outputs: &'static str,
        quantity: Option<&'static str>,
    },
    /// FRFs (function type 4) of one reference DOF, in the shape of
    /// `/v1/identify/frf`'s `frf` at `at`: `unit` hz, `frequency`, their
    /// common `quantity` and `responses/{k}/re`, `im`.
    Frf { at: &'static str },
    /// One time record (function type 0 or 1) at `{at}/{values}`, its even
    /// abscissa as `{at}/sample_rate_hz` (1/increment) or its uneven one as
    /// `{at}/time_s`.
    Record {
        at: &'static str,
        values: &'static str,
    },
}

/// The ordinate types of forces: reaction force, excitation force.
const FORCES: [u32; 2] = [9, 13];

/// One dataset 58.
#[derive(Debug, PartialEq)]
struct Function {
    /// The line of its `58`, from 1.
    line: usize,
    /// Function type: 0 general, 1 time response, 4 FRF, …
    kind: u32,
    /// (node, direction) of the response and of the reference.
    response: (i64, i64),
    reference: (i64, i64),
    /// Specific data type of the ordinate (numerator).
    ordinate: u32,
    abscissa: Abscissa,
    values: Values,
}

#[derive(Debug, PartialEq)]
enum Abscissa {
    Even { start: f64, step: f64 },
    Uneven(Vec<f64>),
}

#[derive(Debug, PartialEq)]
enum Values {
    Real(Vec<f64>),
    Complex(Vec<f64>, Vec<f64>),
}

fn unreadable(line: usize, why: &str) -> ApiError {
    ApiError::new(
        StatusCode::BAD_REQUEST,
        "malformed-uff",
        "The body is not a readable universal file",
        format!("the body is not a readable universal file ({MEDIA_TYPE}): line {line}: {why}"),
    )
}

/// The integer in columns `from..to` of a fixed-format line (0 if blank).
fn column(line: &str, number: usize, from: usize, to: usize) -> Result<i64, ApiError> {
    let bytes = line.as_bytes();
    let cell = String::from_utf8_lossy(&bytes[from.min(bytes.len())..to.min(bytes.len())]);
    let cell = cell.trim();
    if cell.is_empty() {
        return Ok(0);
    }
    cell.parse().map_err(|_| {
        unreadable(
            number,
            &format!("`{cell}` in columns {from}–{to} is not an integer"),
        )
    })
}

/// The numbers of a line of Fortran `E` fields, which may touch: a sign
/// after a digit or a point starts the next one; `D` exponents are read.
fn numbers(line: &str, number: usize, out: &mut Vec<f64>) -> Result<(), ApiError> {
    let mut push = |word: &str| {
        let value = word.replace(['d', 'D'], "e").parse::<f64>().ok();
        match value.filter(|v| v.is_finite()) {
            Some(v) => {
                out.push(v);
                Ok(())
            }
            None => Err(ApiError::field(
                "",
                format!("UFF line {number}: `{word}` is not a finite number"),
            )),
        }
    };
    for word in line.split_whitespace() {
        let bytes = word.as_bytes();
        let mut start = 0;
        for k in 1..bytes.len() {
            let sign = matches!(bytes[k], b'+' | b'-');
            if sign && (bytes[k - 1].is_ascii_digit() || bytes[k - 1] == b'.') {
                push(&word[start..k])?;
                start = k;
            }
        }
        push(&word[start..])?;
    }
    Ok(())
}

/// The leading integer of a record (its specific data type).
fn leading(line: &str, number: usize) -> Result<u32, ApiError> {
    let word = line.split_whitespace().next().unwrap_or("0");
    word.parse()
        .map_err(|_| unreadable(number, &format!("`{word}` is not a data type")))
}

/// Dataset 58 from its lines after the `58` line (`at` is that line's
/// number), up to its closing `-1`.
fn function(lines: &[&str], at: usize) -> Result<Function, ApiError> {
    const HEADER: usize = 11;
    if lines.len() < HEADER {
        return Err(unreadable(
            at,
            &format!(
                "dataset 58 has {} lines, its header alone has {HEADER}",
                lines.len()
            ),
        ));
    }
    let (r6, n6) = (lines[5], at + 6);
    let kind = column(r6, n6, 0, 5)?;
    let response = (column(r6, n6, 41, 51)?, column(r6, n6, 51, 55)?);
    let reference = (column(r6, n6, 66, 76)?, column(r6, n6, 76, 80)?);
    let mut r7 = Vec::new();
    numbers(lines[6], at + 7, &mut r7)?;
    let &[data_type, points, even, start, step, ..] = r7.as_slice() else {
        return Err(unreadable(at + 7, "record 7 needs five numbers"));
    };
    let complex = match data_type as i64 {
        2 | 4 => false,
        5 | 6 => true,
        other => {
            return Err(unreadable(
                at + 7,
                &format!("ordinate data type {other} (2, 4: real; 5, 6: complex)"),
            ));
        }
    };
    let even = even == 1.0;
    let ordinate = leading(lines[8], at + 9)?;
    let mut data = Vec::new();
    for (k, line) in lines[HEADER..].iter().enumerate() {
        numbers(line, at + HEADER + 1 + k, &mut data)?;
    }
    let per = 1 + usize::from(complex) + usize::from(!even);
    if points < 1.0 || data.len() as f64 != per as f64 * points {
        return Err(unreadable(
            at + 7,
            &format!(
                "record 7 declares {points} points, the dataset has {} numbers for {per} per point",
                data.len()
            ),
        ));
    }
    let column_of = |k: usize| {
        data.iter()
            .skip(k)
            .step_by(per)
            .copied()
            .collect::<Vec<_>>()
    };
    let abscissa = if even {
        Abscissa::Even { start, step }
    } else {
        Abscissa::Uneven(column_of(0))
    };
    let first = usize::from(!even);
    let values = if complex {
        Values::Complex(column_of(first), column_of(first + 1))
    } else {
        Values::Real(column_of(first))
    };
    Ok(Function {
        line: at,
        kind: u32::try_from(kind).unwrap_or(u32::MAX),
        response,
        reference,
        ordinate,
        abscissa,
        values,
    })
}

/// The `# request:` object (`{}` when absent) and the datasets 58 of a file.
fn read(bytes: &[u8]) -> Result<(Value, Vec<Function>), ApiError> {
    let text = String::from_utf8_lossy(bytes);
    let lines: Vec<&str> = text.lines().collect();
    let mut body = Value::Object(Map::new());
    let mut functions = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i].trim();
        if line != "-1" {
            if line.is_empty() {
            } else if let (Some(comment), true) = (line.strip_prefix('#'), functions.is_empty()) {
                if let Some(request) = super::csv::request_line(comment)? {
                    body = request;
                }
            } else {
                return Err(unreadable(
                    i + 1,
                    "a line outside any dataset (datasets open and close with `-1`)",
                ));
            }
            i += 1;
            continue;
        }
        let Some(end) = (i + 1..lines.len()).find(|&j| lines[j].trim() == "-1") else {
            return Err(unreadable(i + 1, "a dataset without its closing `-1`"));
        };
        let number = lines[i + 1].split_whitespace().next().unwrap_or("");
        if number.starts_with("58b") {
            return Err(unreadable(
                i + 2,
                "binary datasets (58b) are not read: write the file as ASCII",
            ));
        }
        if number == "58" {
            functions.push(function(&lines[i + 2..end], i + 2)?);
        }
        i = end + 1;
    }
    if functions.is_empty() {
        return Err(unreadable(lines.len(), "the file has no dataset 58"));
    }
    Ok((body, functions))
}

/// The JSON body a UFF request body stands for, its datasets placed by
/// `layout`. 400 for a file that cannot be read, 422 naming the dataset (by
/// its line) that does not fit the layout.
pub fn decode_request(bytes: &[u8], layout: Layout) -> Result<Value, ApiError> {
    let (mut body, functions) = read(bytes)?;
    match layout {
        Layout::Records {
            inputs,
            outputs,
            quantity,
        } => records(&mut body, &functions, (inputs, outputs), quantity)?,
        Layout::Frf { at } => frfs(&mut body, &functions, at)?,
        Layout::Record { at, values } => record(&mut body, &functions, at, values)?,
    }
    Ok(body)
}

fn misfit(f: &Function, why: impl std::fmt::Display) -> ApiError {
    ApiError::field("", format!("the dataset 58 at line {}: {why}", f.line))
}

fn numbers_value(values: &[f64]) -> Value {
    Value::Array(
        values
            .iter()
            .filter_map(|&v| Number::from_f64(v))
            .map(Value::Number)
            .collect(),
    )
}

/// The quantity of an ordinate type, as the JSON bodies name it.
fn quantity_of(ordinate: u32) -> Option<&'static str> {
    match ordinate {
        8 => Some("displacement"),
        11 => Some("velocity"),
        12 => Some("acceleration"),
        _ => None,
    }
}

/// The one abscissa and quantity every dataset shares.
fn shared<'a>(
    functions: &'a [&'a Function],
) -> Result<(&'a Abscissa, Option<&'static str>), ApiError> {
    let first = functions[0];
    let mut quantity: Option<(&Function, &str)> = None;
    for f in functions {
        if f.abscissa != first.abscissa {
            return Err(misfit(
                f,
                format!(
                    "its abscissa differs from that of the dataset at line {}",
                    first.line
                ),
            ));
        }
        match (quantity, quantity_of(f.ordinate)) {
            (Some((g, q)), Some(p)) if q != p => {
                return Err(misfit(
                    f,
                    format!("it measures {p}, the dataset at line {} {q}", g.line),
                ));
            }
            (None, Some(p)) => quantity = Some((f, p)),
            _ => {}
        }
    }
    Ok((&first.abscissa, quantity.map(|(_, q)| q)))
}

/// Puts `value` at `/key` of `body` unless the `# request:` line set it.
fn default_at(body: &mut Value, key: &str, value: Value) {
    if let Value::Object(map) = body {
        map.entry(key).or_insert(value);
    }
}

/// The values of a time record (function type 0 or 1, real).
fn time_record(f: &Function) -> Result<&[f64], ApiError> {
    if f.kind > 1 {
        return Err(misfit(
            f,
            format!(
                "function type {}: this endpoint takes time records (type 1)",
                f.kind
            ),
        ));
    }
    match &f.values {
        Values::Real(values) => Ok(values),
        Values::Complex(..) => Err(misfit(f, "a time record must be real")),
    }
}

/// The records' shared `abscissa` (that of `f`) in `body`: an even
/// increment as the rate at the pointer `rate` (`as_rate` of 1/increment),
/// unless the `# request:` line gave a rate or instants; an uneven one as
/// the instants at the pointer `time`.
fn timing(
    body: &mut Value,
    f: &Function,
    abscissa: &Abscissa,
    (rate, time): (&str, &str),
    as_rate: fn(f64) -> Value,
) -> Result<(), ApiError> {
    match abscissa {
        Abscissa::Even { step, .. } if *step > 0.0 => {
            if body.pointer(rate).is_none() && body.pointer(time).is_none() {
                super::arrow::place(body, rate, as_rate(1.0 / step))?;
            }
            Ok(())
        }
        Abscissa::Even { step, .. } => Err(misfit(
            f,
            format!("abscissa increment {step}: it must be positive"),
        )),
        Abscissa::Uneven(t) => super::arrow::place(body, time, numbers_value(t)),
    }
}

/// One time record at `{at}/{key}`, its rate at `{at}/sample_rate_hz` or
/// its instants at `{at}/time_s`.
fn record(body: &mut Value, functions: &[Function], at: &str, key: &str) -> Result<(), ApiError> {
    let [f] = functions else {
        return Err(ApiError::field(
            "",
            format!(
                "this endpoint takes one time record; the file has {} datasets 58",
                functions.len()
            ),
        ));
    };
    let values = time_record(f)?;
    super::arrow::place(body, &format!("{at}/{key}"), numbers_value(values))?;
    let pointers = (format!("{at}/sample_rate_hz"), format!("{at}/time_s"));
    timing(
        body,
        f,
        &f.abscissa,
        (&pointers.0, &pointers.1),
        Value::from,
    )
}

fn records(
    body: &mut Value,
    functions: &[Function],
    (inputs, outputs): (Option<&str>, &str),
    quantity_key: Option<&str>,
) -> Result<(), ApiError> {
    let (mut forces, mut responses) = (Vec::new(), Vec::new());
    for f in functions {
        let values = time_record(f)?;
        match (FORCES.contains(&f.ordinate), inputs) {
            (true, Some(_)) => forces.push((f, values)),
            (true, None) => {
                return Err(misfit(
                    f,
                    "a force record: this endpoint takes responses only",
                ));
            }
            (false, _) => responses.push((f, values)),
        }
    }
    for (pointer, list) in [(inputs.unwrap_or(""), &forces), (outputs, &responses)] {
        for (k, (_, values)) in list.iter().enumerate() {
            super::arrow::place(body, &format!("{pointer}/{k}"), numbers_value(values))?;
        }
    }
    let all: Vec<&Function> = functions.iter().collect();
    let quantities: Vec<&Function> = responses.iter().map(|(f, _)| *f).collect();
    let (abscissa, _) = shared(&all)?;
    let quantity = if quantities.is_empty() {
        None
    } else {
        shared(&quantities)?.1
    };
    timing(
        body,
        &functions[0],
        abscissa,
        ("/sample_rate", "/time_s"),
        |rate| serde_json::json!({ "hz": rate }),
    )?;
    if let (Some(key), Some(q)) = (quantity_key, quantity) {
        default_at(body, key, Value::from(q));
    }
    Ok(())
}

fn frfs(body: &mut Value, functions: &[Function], at: &str) -> Result<(), ApiError> {
    let first = &functions[0];
    for f in functions {
        if f.kind != 4 {
            return Err(misfit(
                f,
                format!(
                    "function type {}: this endpoint takes FRFs (type 4)",
                    f.kind
                ),
            ));
        }
        if f.reference != first.reference {
            return Err(misfit(
                f,
                format!(
                    "its reference is node {} direction {}, that of the dataset at line {} node {} direction {}: the FRFs must share one excitation point",
                    f.reference.0, f.reference.1, first.line, first.reference.0, first.reference.1
                ),
            ));
        }
    }
    let all: Vec<&Function> = functions.iter().collect();
    let (abscissa, quantity) = shared(&all)?;
    for (k, f) in functions.iter().enumerate() {
        let Values::Complex(re, im) = &f.values else {
            return Err(misfit(
                f,
                "an FRF must be complex (ordinate data type 5 or 6)",
            ));
        };
        super::arrow::place(body, &format!("{at}/responses/{k}/re"), numbers_value(re))?;
        super::arrow::place(body, &format!("{at}/responses/{k}/im"), numbers_value(im))?;
    }
    let frequency = match abscissa {
        Abscissa::Even { start, step } => {
            let n = match &first.values {
                Values::Real(v) | Values::Complex(v, _) => v.len(),
            };
            (0..n).map(|k| start + k as f64 * step).collect()
        }
        Abscissa::Uneven(x) => x.clone(),
    };
    super::arrow::place(body, &format!("{at}/frequency"), numbers_value(&frequency))?;
    if let Some(frf) = body.pointer_mut(at) {
        default_at(frf, "unit", Value::from("hz"));
        if let Some(q) = quantity {
            default_at(frf, "quantity", Value::from(q));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
