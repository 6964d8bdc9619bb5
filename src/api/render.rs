//! Content negotiation, and the CSV, Arrow and SVG forms of answers.

use std::convert::Infallible;

use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::Response;
use plotters::prelude::*;
use serde::Serialize;

use crate::http::arrow;
use crate::http::finite_json::{self, WriteError};
use crate::http::problem::ApiError;
pub use crate::http::table::{Column, Table};

/// Representation chosen from the `Accept` header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Json,
    Csv,
    Arrow,
    Svg,
}

impl Format {
    /// Bytes one number of an answer takes: 8 in Arrow, JSON's in the text
    /// forms (an SVG's numbers are text too).
    pub fn number_bytes(self) -> usize {
        match self {
            Self::Arrow => 8,
            Self::Json | Self::Csv | Self::Svg => crate::http::validate::JSON_BYTES_PER_NUMBER,
        }
    }

    /// The media type answered.
    fn media_type(self) -> &'static str {
        match self {
            Self::Json => "application/json",
            Self::Csv => "text/csv",
            Self::Arrow => arrow::MEDIA_TYPE,
            Self::Svg => "image/svg+xml",
        }
    }
}

/// An answer with a columnar form (CSV, Arrow): its arrays that run along
/// the rows (times, frequencies, DOFs) can be moved out into a [`Table`],
/// and what is left of it is the rest of the answer.
pub trait Columnar: Serialize {
    /// Moves the row-wise arrays into the table's columns (leaving them
    /// empty, or absent where the field is optional).
    fn take_columns(&mut self) -> Table;
}

/// The schema of an Arrow IPC stream, answered or sent (its layout is in
/// the description; docs/ARROW.md has examples).
pub struct ArrowStream;

impl utoipa::PartialSchema for ArrowStream {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{KnownFormat, ObjectBuilder, SchemaFormat, Type};
        ObjectBuilder::new()
            .schema_type(Type::String)
            .format(Some(SchemaFormat::KnownFormat(KnownFormat::Binary)))
            .content_media_type(arrow::MEDIA_TYPE)
            // the larger of the two limits it meets (request bodies; answers
            // are held to --max-answer-bytes, 128 MiB by default)
            .max_length(Some(crate::config::DEFAULT_MAX_ARROW_BODY_BYTES))
            .description(Some(ARROW_LAYOUT))
            .into()
    }
}

impl utoipa::ToSchema for ArrowStream {}

/// The schema of a text request body of `media_type`, up to
/// --max-body-bytes, whose layout `layout` describes.
fn text_body(
    media_type: &str,
    layout: &str,
) -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
    use utoipa::openapi::schema::{ObjectBuilder, Type};
    ObjectBuilder::new()
        .schema_type(Type::String)
        .content_media_type(media_type)
        .max_length(Some(crate::config::DEFAULT_MAX_BODY_BYTES))
        .description(Some(layout))
        .into()
}

/// The schema of a CSV request body (its layout is in the description).
pub struct CsvRecords;

impl utoipa::PartialSchema for CsvRecords {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        text_body(crate::http::csv::MEDIA_TYPE, CSV_LAYOUT)
    }
}

impl utoipa::ToSchema for CsvRecords {}

/// The schema of a universal-file request body (its layout is in the
/// description).
pub struct UffRecords;

impl utoipa::PartialSchema for UffRecords {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        text_body(crate::http::uff::MEDIA_TYPE, UFF_LAYOUT)
    }
}

impl utoipa::ToSchema for UffRecords {}

/// The universal-file request layout, as the OpenAPI document states it.
const UFF_LAYOUT: &str = "Universal file format datasets 58 in ASCII (text/x-uff), up to \
--max-body-bytes, as measurement systems and pyuff write them; other datasets are skipped, \
binary 58b is refused. Each dataset 58 is one function, taken in file order, its values in \
SI units. Time records (function type 1) fill `outputs` (and forces, ordinate type 9 or 13, \
fill `inputs` where the operation takes them); their shared even abscissa increment gives \
`sample_rate` (1/increment, in hz) and an uneven abscissa `time_s`; their ordinate type \
gives `quantity` (8 displacement, 11 velocity, 12 acceleration). The operations that take \
one record (`signal`, `record`) take one time record, its rate as `sample_rate_hz`. FRFs (function type 4, \
complex) of one reference DOF fill `frf`: `frequency` (the abscissa, in hz), `quantity` and \
`responses`. Lines starting with `#` before the first dataset are comments, and a line \
`# request: {...}` holds the rest of the JSON body, whose `sample_rate`, `quantity` and \
`unit` take precedence over the file's. The body so assembled is checked like a JSON body.";

/// The CSV request layout, as the OpenAPI document states it.
const CSV_LAYOUT: &str = "CSV text (text/csv), up to --max-body-bytes: a header row names \
each column by the JSON pointer of the array it fills (`/outputs/0`, `/time_s`), each \
row after it gives one sample of every column (numbers; a column ends at its last \
non-empty cell, an empty cell before that is null). A line `# request: {...}` before \
the header holds the rest of the JSON body as a JSON object; other lines starting with \
`#` are comments. The body so assembled is checked like a JSON body.";

/// The Arrow layouts, as the OpenAPI document states them.
const ARROW_LAYOUT: &str = "An Arrow IPC stream (application/vnd.apache.arrow.stream). \
As an answer: one record batch whose columns are the answer's arrays that run along \
the rows (times, frequencies or DOFs), named as in the CSV form (`time_s`, \
`displacement_dof0`, …): Float64 (nullable where the JSON answer has nulls) or UInt64 \
for indices; each field's metadata `unit` is its SI unit (absent when dimensionless) \
and `pointer` the JSON pointer of the array it holds in the JSON answer; the schema \
metadata `vibration.answer` is the rest of the JSON answer as JSON text, and putting \
each column at its pointer gives back the JSON answer. As a request body: each \
column's name is the JSON pointer of the array it fills (`/signal/values`), of any \
integer or float type (a null or NaN entry is null), or a list of them whose rows' entries \
are the array in turn (so that arrays of different lengths share one batch of one row); \
the schema metadata `vibration.request` is the rest of the JSON \
body; the body so assembled is checked like a JSON body, and may be up to \
--max-arrow-body-bytes.";

/// The request's `Accept` header, all that [`negotiate`] reads (an
/// extractor, so that a handler need not copy every header of the request).
#[derive(Debug, Clone, Default)]
pub struct Accept(pub Option<HeaderValue>);

impl<S: Send + Sync> FromRequestParts<S> for Accept {
    type Rejection = Infallible;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Infallible> {
        Ok(Accept(parts.headers.get(header::ACCEPT).cloned()))
    }
}

/// Picks the representation with the highest `q` in `Accept` among JSON,
/// CSV, Arrow and (with `svg`) SVG; JSON when `Accept` is absent or `*/*`;
/// 406 when none is acceptable.
pub fn negotiate(accept: &Accept, svg: bool) -> Result<Format, ApiError> {
    let Some(accept) = accept.0.as_ref().and_then(|v| v.to_str().ok()) else {
        return Ok(Format::Json);
    };
    let mut best: Option<(f64, Format)> = None;
    for (media, q) in crate::http::encoding::weighted(accept) {
        let format = match media.as_str() {
            "application/json" | "application/*" | "*/*" => Format::Json,
            "text/csv" | "text/*" => Format::Csv,
            m if m == arrow::MEDIA_TYPE => Format::Arrow,
            "image/svg+xml" | "image/*" if svg => Format::Svg,
            _ => continue,
        };
        if q > 0.0 && best.is_none_or(|(bq, _)| q > bq) {
            best = Some((q, format));
        }
    }
    best.map(|(_, f)| f).ok_or_else(|| {
        let mut offered = vec![Format::Json, Format::Csv, Format::Arrow];
        if svg {
            offered.push(Format::Svg);
        }
        let offered: Vec<&str> = offered.into_iter().map(Format::media_type).collect();
        ApiError::new(
            StatusCode::NOT_ACCEPTABLE,
            "not-acceptable",
            "Not acceptable",
            format!("this endpoint answers {}", offered.join(", ")),
        )
    })
}

/// One curve of a plot panel.
pub struct Curve {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

impl Curve {
    /// The points whose coordinates are both finite (the ones drawn).
    fn finite(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    }
}

/// A marked point (a peak, a resonance).
pub struct Marker {
    pub label: String,
    pub x: f64,
    pub y: f64,
}

/// One panel: a y axis, its curves and markers.
#[derive(Default)]
pub struct Panel {
    pub y_label: String,
    pub curves: Vec<Curve>,
    pub markers: Vec<Marker>,
    /// Logarithmic y axis (used when all values are > 0 and span decades).
    pub log_y: bool,
    /// Series drawn as dots, not joined (a stabilisation diagram's poles).
    pub dots: Vec<Curve>,
    /// A matrix drawn as shaded cells instead of curves (a MAC matrix).
    pub cells: Option<Cells>,
}

/// A matrix of values in [0, 1], row i from the top, column j from the
/// left, shaded white (0) to dark blue (1) with the value written in
/// each cell when it fits.
pub struct Cells {
    pub values: Vec<Vec<f64>>,
    /// The columns' label (the x axis's is the rows').
    pub column_label: String,
}

/// A figure of stacked panels sharing the x axis.
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub log_x: bool,
    pub panels: Vec<Panel>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

fn bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        None
    } else if lo == hi {
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        Some((lo - pad, hi + pad))
    } else {
        Some((lo, hi))
    }
}

/// Whether a positive range spans enough decades for a log axis.
pub fn wants_log(values: impl IntoIterator<Item = f64>) -> bool {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    lo > 0.0 && hi / lo >= 100.0
}

impl Figure {
    /// Draws the figure as an SVG document.
    pub fn to_svg(&self) -> Result<String, String> {
        let mut buf = String::new();
        {
            let height = 60 + 320 * self.panels.len() as u32;
            let root = SVGBackend::with_string(&mut buf, (960, height)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            let root = root
                .titled(&self.title, ("sans-serif", 22))
                .map_err(|e| e.to_string())?;
            let areas = root.split_evenly((self.panels.len().max(1), 1));
            for (panel, area) in self.panels.iter().zip(areas.iter()) {
                self.draw_panel(panel, area).map_err(|e| e.to_string())?;
            }
            root.present().map_err(|e| e.to_string())?;
        }
        Ok(buf)
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        panel: &Panel,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        if let Some(cells) = &panel.cells {
            return self.draw_cells(panel, cells, area);
        }
        let series = || panel.curves.iter().chain(&panel.dots);
        let xs = || series().flat_map(|c| c.points.iter().map(|p| p.0));
        let ys = || series().flat_map(|c| c.points.iter().map(|p| p.1));
        let (x0, x1) = bounds(xs()).unwrap_or((0.0, 1.0));
        let (y0, y1) = bounds(ys()).unwrap_or((0.0, 1.0));
        let log_x = self.log_x && x0 > 0.0;
        let log_y = panel.log_y && y0 > 0.0;
        let mut builder = ChartBuilder::on(area);
        builder
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80);
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(self.x_label.as_str())
                    .y_desc(panel.y_label.as_str())
                    .label_style(("sans-serif", 14))
                    .draw()?;
                for (i, c) in panel.curves.iter().enumerate() {
                    let color = PALETTE[i % PALETTE.len()];
                    chart
                        .draw_series(LineSeries::new(c.finite(), color.stroke_width(2)))?
                        .label(c.name.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
                }
                for (i, c) in panel.dots.iter().enumerate() {
                    let color = PALETTE[(panel.curves.len() + i) % PALETTE.len()];
                    chart
                        .draw_series(c.finite().map(|p| Circle::new(p, 3, color.filled())))?
                        .label(c.name.as_str())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
                }
                for m in &panel.markers {
                    chart.draw_series(std::iter::once(Circle::new((m.x, m.y), 5, RED.filled())))?;
                    chart.draw_series(std::iter::once(Text::new(
                        m.label.clone(),
                        (m.x, m.y),
                        ("sans-serif", 14).into_font().color(&RED),
                    )))?;
                }
                if panel.curves.len() + panel.dots.len() > 1 {
                    chart
                        .configure_series_labels()
                        .background_style(WHITE.mix(0.8))
                        .border_style(BLACK)
                        .draw()?;
                }
            }};
        }
        match (log_x, log_y) {
            (false, false) => draw!(builder.build_cartesian_2d(x0..x1, y0..y1)?),
            (true, false) => draw!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?),
            (false, true) => draw!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?),
            (true, true) => {
                draw!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?)
            }
        }
        Ok(())
    }
}

impl Figure {
    /// A matrix as shaded cells: row i at the top of the x axis's label,
    /// column j along the columns' label; values written in when the
    /// matrix is at most 12 × 12.
    fn draw_cells<DB: DrawingBackend>(
        &self,
        panel: &Panel,
        cells: &Cells,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        use plotters::coord::ranged1d::{IntoSegmentedCoord, SegmentValue};
        let rows = cells.values.len().max(1);
        let cols = cells.values.iter().map(Vec::len).max().unwrap_or(0).max(1);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d((0..cols).into_segmented(), (0..rows).into_segmented())?;
        // row 0 at the top: row i is drawn at y = rows − 1 − i
        let row_of = |v: &SegmentValue<usize>| match v {
            SegmentValue::CenterOf(y) if *y < rows => (rows - 1 - y).to_string(),
            _ => String::new(),
        };
        let column_of = |v: &SegmentValue<usize>| match v {
            SegmentValue::CenterOf(x) if *x < cols => x.to_string(),
            _ => String::new(),
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(cols.min(40))
            .y_labels(rows.min(40))
            .x_label_formatter(&column_of)
            .y_label_formatter(&row_of)
            .x_desc(cells.column_label.as_str())
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 14))
            .draw()?;
        let shade = |v: f64| {
            let t = if v.is_finite() {
                v.clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
            RGBColor(mix(255, 8), mix(255, 48), mix(255, 107))
        };
        let written = rows <= 12 && cols <= 12;
        for (i, row) in cells.values.iter().enumerate() {
            let y = rows - 1 - i;
            for (x, &v) in row.iter().enumerate() {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [
                        (SegmentValue::Exact(x), SegmentValue::Exact(y)),
                        (SegmentValue::Exact(x + 1), SegmentValue::Exact(y + 1)),
                    ],
                    shade(v).filled(),
                )))?;
                if written {
                    let color = if v > 0.5 { WHITE } else { BLACK };
                    chart.draw_series(std::iter::once(Text::new(
                        format!("{v:.2}"),
                        (SegmentValue::CenterOf(x), SegmentValue::CenterOf(y)),
                        ("sans-serif", 14).into_font().color(&color),
                    )))?;
                }
            }
        }
        Ok(())
    }
}

/// Answers `value` as JSON, its columns as CSV or Arrow, or the figure
/// drawn from it as SVG (only asked for when there is one).
pub fn respond<T: Columnar>(
    format: Format,
    mut value: T,
    figure: Option<fn(&T) -> Figure>,
    gzip: bool,
    max_bytes: usize,
) -> Result<Response, ApiError> {
    // JSON checks its numbers as it writes them; the others first
    let finite = |value: &T| crate::http::finite::check(value).map_err(ApiError::not_finite);
    let body = match format {
        Format::Json => return json(&value, gzip, max_bytes).map(vary_on_accept),
        Format::Csv => finite_columns(&mut value)?.to_csv().into_bytes(),
        Format::Arrow => {
            let table = finite_columns(&mut value)?;
            let rest =
                serde_json::to_string(&value).map_err(|e| ApiError::internal(e.to_string()))?;
            arrow::encode(table, rest).map_err(|e| ApiError::internal(e.to_string()))?
        }
        Format::Svg => {
            finite(&value)?;
            let figure = figure.ok_or_else(|| ApiError::internal("no figure for this answer"))?;
            figure(&value)
                .to_svg()
                .map_err(ApiError::internal)?
                .into_bytes()
        }
    };
    if body.len() > max_bytes {
        return Err(answer_too_large(max_bytes));
    }
    let content_type = match format {
        Format::Csv => "text/csv; charset=utf-8",
        other => other.media_type(),
    };
    Ok(vary_on_accept(crate::http::encoding::respond(
        content_type,
        body,
        gzip,
    )))
}

/// The columns of `value`, with every number in them and in what is left
/// of `value` checked finite.
fn finite_columns<T: Columnar>(value: &mut T) -> Result<Table, ApiError> {
    let table = value.take_columns();
    table.check_finite().map_err(ApiError::not_finite)?;
    crate::http::finite::check(&*value).map_err(ApiError::not_finite)?;
    Ok(table)
}

/// Adds `Vary: accept`: the answer depends on `Accept`, so caches must
/// key on it.
fn vary_on_accept(mut res: Response) -> Response {
    res.headers_mut()
        .append(header::VARY, axum::http::HeaderValue::from_static("accept"));
    res
}

/// `value` as a JSON response (gzip from [`crate::http::encoding::OFF_RUNTIME_FROM`]
/// bytes when `gzip`), written in one pass that refuses a non-finite
/// number ([`finite_json`]). Writing stops as soon as the body passes
/// `max_bytes`: a 422.
pub fn json<T: Serialize>(value: &T, gzip: bool, max_bytes: usize) -> Result<Response, ApiError> {
    let mut body = Bounded {
        bytes: Vec::with_capacity(FIRST_BYTES.min(max_bytes)),
        max: max_bytes,
    };
    match finite_json::to_writer(&mut body, value) {
        Ok(()) => Ok(crate::http::encoding::respond(
            "application/json",
            body.bytes,
            gzip,
        )),
        Err(WriteError::NotFinite(e)) => Err(ApiError::not_finite(e)),
        Err(WriteError::Json(e)) if e.is_io() => Err(answer_too_large(max_bytes)),
        Err(WriteError::Json(e)) => Err(ApiError::internal(e.to_string())),
    }
}

/// What a JSON answer's buffer starts with: a small answer (a few modes,
/// a problem) is written without growing it.
const FIRST_BYTES: usize = 1024;

/// A buffer that refuses to grow past `max` bytes.
struct Bounded {
    bytes: Vec<u8>,
    max: usize,
}

impl std::io::Write for Bounded {
    #[inline]
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.write_all(buf).map(|()| buf.len())
    }

    /// What serde_json calls, for every few bytes: kept inline.
    #[inline]
    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        if self.bytes.len() + buf.len() > self.max {
            return Err(std::io::Error::other("the answer is over its limit"));
        }
        self.bytes.extend_from_slice(buf);
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// 422: the answer would be larger than `--max-answer-bytes`.
pub fn answer_too_large(max_bytes: usize) -> ApiError {
    ApiError::new(
        axum::http::StatusCode::UNPROCESSABLE_ENTITY,
        "answer-too-large",
        "The answer is too large",
        format!(
            "the answer would exceed the limit of {max_bytes} bytes (--max-answer-bytes); ask for fewer points, modes or outputs"
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn accept(v: &str) -> Result<Format, ApiError> {
        negotiate(&Accept(Some(HeaderValue::from_str(v).unwrap())), true)
    }

    #[test]
    fn negotiation_honours_q_values() {
        assert_eq!(negotiate(&Accept(None), true).unwrap(), Format::Json);
        assert_eq!(accept("image/svg+xml").unwrap(), Format::Svg);
        assert_eq!(
            accept("text/csv;q=0.9, image/svg+xml;q=0.5").unwrap(),
            Format::Csv
        );
        assert_eq!(
            accept("application/vnd.apache.arrow.stream, application/json;q=0.5").unwrap(),
            Format::Arrow
        );
        assert_eq!(accept("*/*").unwrap(), Format::Json);
        assert_eq!(accept("text/html").unwrap_err().problem.status, 406);
        // one q-value reader for Accept and Accept-Encoding: an unreadable q is 0
        assert_eq!(
            accept("image/svg+xml;q=oops, text/csv;q=0.1").unwrap(),
            Format::Csv
        );
        // no figure: SVG is not offered
        let h = Accept(Some(HeaderValue::from_static("image/svg+xml")));
        let e = negotiate(&h, false).unwrap_err();
        assert_eq!(e.problem.status, 406);
        assert!(!e.problem.detail.contains("svg"), "{e:?}");
    }

    #[test]
    fn svg_is_a_document_with_labels() {
        let f = Figure {
            title: "T".into(),
            x_label: "Frequency [Hz]".into(),
            log_x: false,
            panels: vec![Panel {
                y_label: "Magnification".into(),
                curves: vec![Curve {
                    name: "x".into(),
                    points: vec![(0.0, 1.0), (1.0, 2.0)],
                }],
                markers: vec![Marker {
                    label: "peak".into(),
                    x: 1.0,
                    y: 2.0,
                }],
                log_y: false,
                ..Default::default()
            }],
        };
        let svg = f.to_svg().unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("Frequency [Hz]") && svg.contains("peak"));
    }
}
