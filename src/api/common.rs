//! Types shared by many endpoints: frequencies, grids, limits.
//!
//! A request's numbers are parsed straight into the bounded types of
//! [`super::domain`], so a number out of range is a 422 at its own pointer
//! and its range is written once. Where a request has several shapes
//! (a range or a list, a physical or a modal system), serde parses the union
//! of their fields (unknown fields rejected) and the shape is checked with
//! [`Check`]; the `*Doc` types state those shapes as `oneOf` alternatives
//! for the OpenAPI document, from the same bounded types.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::domain::{self, FrequencyValue, PositiveFrequencyValue, TimeValue};
use crate::http::validate::Check;
use crate::solver::linalg::C64;
use crate::solver::sdof::sweep::Quantity;
use crate::solver::{grid, hz_to_rad_s, rad_s_to_hz, rpm_to_rad_s};

/// For `#[serde(default, deserialize_with = "non_null")]` on an optional
/// field whose schema does not allow `null`: an absent field is `None`, a
/// present one must hold a value (an explicit `null` is a 422).
pub fn non_null<'de, D: serde::Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

/// Declares a one-value string for a tagged union: `tag!(ForceTag, "force")`
/// parses only the JSON string `"force"`, and its schema is
/// `{"type": "string", "enum": ["force"]}` (the `kind` of a `oneOf` with a
/// discriminator).
macro_rules! tag {
    ($name:ident, $value:literal) => {
        #[doc = concat!("The string `\"", $value, "\"`.")]
        #[derive(serde::Deserialize)]
        pub enum $name {
            #[serde(rename = $value)]
            Tag,
        }

        impl utoipa::PartialSchema for $name {
            fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
                utoipa::openapi::ObjectBuilder::new()
                    .schema_type(utoipa::openapi::schema::Type::String)
                    .enum_values(Some([$value]))
                    .description(Some(concat!("The string `\"", $value, "\"`.")))
                    .into()
            }
        }

        impl utoipa::ToSchema for $name {}
    };
}
pub(crate) use tag;

/// Gives a raw request type `$raw` the schema of its documented form
/// `$doc` (a `oneOf` of the accepted shapes): `schema_as!(Req, ReqDoc)`.
macro_rules! schema_as {
    ($raw:ty, $doc:ty) => {
        impl utoipa::PartialSchema for $raw {
            fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
                <$doc as utoipa::PartialSchema>::schema()
            }
        }

        impl utoipa::ToSchema for $raw {
            fn name() -> std::borrow::Cow<'static, str> {
                <$doc as utoipa::ToSchema>::name()
            }
            fn schemas(
                out: &mut Vec<(
                    String,
                    utoipa::openapi::RefOr<utoipa::openapi::schema::Schema>,
                )>,
            ) {
                <$doc as utoipa::ToSchema>::schemas(out);
            }
        }
    };
}
pub(crate) use schema_as;

tag!(LinearTag, "linear");
tag!(LogTag, "log");

/// A count (points, samples, modes): a non-negative integer. Like JSON
/// Schema's `integer`, it accepts a number with a zero fractional part (`5.0`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Count(pub usize);

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Count;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a non-negative integer")
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Count, E> {
                usize::try_from(v)
                    .map(Count)
                    .map_err(|_| E::custom("too large"))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Count, E> {
                usize::try_from(v)
                    .map(Count)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(v), &self))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Count, E> {
                if v.fract() == 0.0 && (0.0..=9.0e15).contains(&v) {
                    Ok(Count(v as usize))
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Float(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// Limits on the size of computations, from the configuration.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Limits {
    pub max_samples: usize,
    pub max_frequencies: usize,
    pub max_dofs: usize,
    pub max_sparse_dofs: usize,
    /// Most springs of a lumped model.
    pub max_springs: usize,
    /// Largest answer body in bytes.
    pub max_answer_bytes: usize,
    /// Memory one computation may use, in bytes.
    pub memory_budget_bytes: u64,
}

impl Limits {
    /// The limits a configuration sets.
    pub fn of(config: &crate::config::ServeConfig) -> Self {
        Self {
            max_samples: config.max_samples,
            max_frequencies: config.max_frequencies,
            max_dofs: config.max_dofs,
            max_sparse_dofs: config.max_sparse_dofs,
            max_springs: config.max_springs,
            max_answer_bytes: config.max_answer_bytes,
            memory_budget_bytes: config.memory_budget_bytes,
        }
    }

    /// Values a sparse factor may hold: the sparse modal path keeps up to
    /// three factors' worth of 8-byte values (the factor, a Sturm-count
    /// factor, scratch), within half the memory budget.
    pub fn max_factor_nonzeros(&self) -> usize {
        usize::try_from(self.memory_budget_bytes / 48).unwrap_or(usize::MAX)
    }
}

/// A scalar frequency in a request: exactly one of `hz`, `rad_s` or `rpm`,
/// each a `V` (a [`FrequencyValue`] or a [`PositiveFrequencyValue`]).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields, bound(deserialize = "V: Deserialize<'de>"))]
pub struct FrequencyIn<V> {
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub hz: Option<V>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub rad_s: Option<V>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub rpm: Option<V>,
}

/// A frequency ≥ 0 as sent (schema: [`FrequencyDoc`]).
pub type Frequency = FrequencyIn<FrequencyValue>;
/// A frequency > 0 as sent (schema: [`PositiveFrequencyDoc`]).
pub type PositiveFrequency = FrequencyIn<PositiveFrequencyValue>;

/// Declares the three one-key forms of a frequency whose numbers are `$v`.
macro_rules! frequency_forms {
    ($v:ty, $hz:ident, $rad_s:ident, $rpm:ident, $what:literal) => {
        #[doc = concat!("A ", $what, " in hertz.")]
        #[derive(Deserialize, ToSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $hz {
            /// Cyclic frequency [Hz].
            pub hz: $v,
        }

        #[doc = concat!("A ", $what, " as an angular frequency.")]
        #[derive(Deserialize, ToSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $rad_s {
            /// Angular frequency [rad/s].
            pub rad_s: $v,
        }

        #[doc = concat!("A ", $what, " as a rotation speed.")]
        #[derive(Deserialize, ToSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $rpm {
            /// Revolutions per minute [rpm] (ω = 2πn/60).
            pub rpm: $v,
        }
    };
}

frequency_forms!(FrequencyValue, Hz, RadS, Rpm, "frequency");
frequency_forms!(
    PositiveFrequencyValue,
    PositiveHz,
    PositiveRadS,
    PositiveRpm,
    "strictly positive frequency"
);

/// A frequency (≥ 0): `{"hz": f}`, `{"rad_s": ω}` or `{"rpm": n}`, exactly
/// one key (answers always give `{"rad_s", "hz"}`).
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = Frequency)]
pub enum FrequencyDoc {
    Hz(Hz),
    RadS(RadS),
    Rpm(Rpm),
}

/// A frequency greater than 0: `{"hz": f}`, `{"rad_s": ω}` or `{"rpm": n}`,
/// exactly one key.
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = PositiveFrequency)]
pub enum PositiveFrequencyDoc {
    Hz(PositiveHz),
    RadS(PositiveRadS),
    Rpm(PositiveRpm),
}

impl<V: Copy + Into<f64>> FrequencyIn<V> {
    /// The angular frequency [rad/s]; checks that exactly one key is given
    /// (the range is the type's).
    pub fn rad_s(&self, check: &mut Check, pointer: &str) -> f64 {
        let value = |v: Option<V>| v.map(Into::into);
        match (value(self.hz), value(self.rad_s), value(self.rpm)) {
            (Some(f), None, None) => hz_to_rad_s(f),
            (None, Some(w), None) => w,
            (None, None, Some(n)) => rpm_to_rad_s(n),
            (None, None, None) => {
                check.fail(pointer, "a frequency needs one key: `hz`, `rad_s` or `rpm`");
                f64::NAN
            }
            _ => {
                check.fail(
                    pointer,
                    "give exactly one of `hz`, `rad_s` or `rpm`, not several",
                );
                f64::NAN
            }
        }
    }
}

/// A frequency in a response, in both units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct FrequencyOut {
    /// Angular frequency [rad/s].
    pub rad_s: f64,
    /// Cyclic frequency [Hz].
    pub hz: f64,
}

impl FrequencyOut {
    /// From an angular frequency [rad/s].
    pub fn from_rad_s(w: f64) -> Self {
        Self {
            rad_s: w,
            hz: rad_s_to_hz(w),
        }
    }
}

/// Unit of the numbers of a frequency grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum FrequencyUnit {
    Hz,
    RadS,
}

impl FrequencyUnit {
    /// A number in this unit as an angular frequency [rad/s].
    pub fn rad_s(self, v: f64) -> f64 {
        match self {
            FrequencyUnit::Hz => hz_to_rad_s(v),
            FrequencyUnit::RadS => v,
        }
    }
}

/// Spacing of a frequency range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Spacing {
    #[default]
    Linear,
    Log,
}

/// A frequency grid: a range or an explicit list (see `FrequencyGridDoc`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrequencyGrid {
    pub unit: FrequencyUnit,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub start: Option<FrequencyValue>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub end: Option<FrequencyValue>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub points: Option<Count>,
    pub spacing: Option<Spacing>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub values: Option<Vec<FrequencyValue>>,
}

/// `points` frequencies from `start` to `end`, both included.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FrequencyRange {
    pub unit: FrequencyUnit,
    /// First frequency, in `unit`.
    pub start: FrequencyValue,
    /// Last frequency, in `unit`.
    pub end: FrequencyValue,
    /// Number of frequencies (limit: --max-frequencies, default 1 000 000).
    #[schema(minimum = 1, maximum = 1_000_000)]
    pub points: usize,
    /// `linear` (the default).
    pub spacing: Option<LinearTag>,
}

/// `points` frequencies from `start` to `end` at a constant ratio.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LogFrequencyRange {
    pub unit: FrequencyUnit,
    /// First frequency, in `unit`.
    pub start: PositiveFrequencyValue,
    /// Last frequency, in `unit`.
    pub end: PositiveFrequencyValue,
    /// Number of frequencies (limit: --max-frequencies, default 1 000 000).
    #[schema(minimum = 1, maximum = 1_000_000)]
    pub points: usize,
    /// `log`: x_i = start·(end/start)^{i/(points−1)}.
    pub spacing: LogTag,
}

/// An explicit list of frequencies.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FrequencyList {
    pub unit: FrequencyUnit,
    /// Frequencies in `unit`.
    #[schema(min_items = 1, max_items = 1_000_000)]
    pub values: Vec<FrequencyValue>,
}

/// A frequency grid: a linear range `{unit, start, end, points,
/// spacing?: "linear"}`, a log range `{…, spacing: "log"}` (start, end ≥ 1e-9)
/// or a list `{unit, values}`.
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = FrequencyGrid)]
pub enum FrequencyGridDoc {
    Range(FrequencyRange),
    LogRange(LogFrequencyRange),
    List(FrequencyList),
}

/// The `[start, end]` and count of a range: each required unless `values`
/// is given, the count in 1..=max_n.
fn range_grid<V: Copy + Into<f64>>(
    check: &mut Check,
    pointer: &str,
    (start, end, n): (Option<V>, Option<V>, Option<Count>),
    (count, max_n): (&str, usize),
) -> Option<(f64, f64, usize)> {
    let ok = check.is_ok();
    let mut required = |name: &str, present: bool| {
        if !present {
            check.fail(
                format!("{pointer}/{name}"),
                "required with a range (or give `values`)",
            );
        }
    };
    required("start", start.is_some());
    required("end", end.is_some());
    required(count, n.is_some());
    if let Some(Count(n)) = n {
        check.len(&format!("{pointer}/{count}"), n, 1, max_n);
    }
    match (start, end, n) {
        (Some(a), Some(b), Some(Count(n))) if ok && check.is_ok() => Some((a.into(), b.into(), n)),
        _ => None,
    }
}

impl FrequencyGrid {
    /// The grid's angular frequencies [rad/s], ascending or as listed.
    pub fn expand(&self, check: &mut Check, pointer: &str, limits: &Limits) -> Vec<f64> {
        let max_n = limits.max_frequencies;
        let to_rad = |v: f64| self.unit.rad_s(v);
        if let Some(values) = &self.values {
            if self.start.is_some()
                || self.end.is_some()
                || self.points.is_some()
                || self.spacing.is_some()
            {
                check.fail(
                    pointer,
                    "give either `values` or `start`, `end`, `points` (and `spacing`), not both",
                );
                return Vec::new();
            }
            check.len(&format!("{pointer}/values"), values.len(), 1, max_n);
            return values.iter().map(|&v| to_rad(v.get())).collect();
        }
        let range = (self.start, self.end, self.points);
        let Some((a, b, n)) = range_grid(check, pointer, range, ("points", max_n)) else {
            return Vec::new();
        };
        let raw = match self.spacing.unwrap_or_default() {
            Spacing::Linear => grid::linspace(a, b, n),
            Spacing::Log => {
                for (name, v) in [("start", a), ("end", b)] {
                    if v < PositiveFrequencyValue::MIN {
                        check.fail(
                            format!("{pointer}/{name}"),
                            "a log grid needs start and end of at least 1e-9",
                        );
                    }
                }
                match grid::logspace(a, b, n) {
                    Ok(v) if check.is_ok() => v,
                    _ => return Vec::new(),
                }
            }
        };
        raw.into_iter().map(to_rad).collect()
    }
}

/// A time grid: `{start, end, samples}` or `{values}` (seconds, ≥ 0).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeGrid {
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub start: Option<TimeValue>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub end: Option<TimeValue>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub samples: Option<Count>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub values: Option<Vec<TimeValue>>,
}

/// `samples` instants from `start` to `end` (both included).
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TimeRange {
    /// First instant [s].
    pub start: TimeValue,
    /// Last instant [s] (may be before `start`: the grid then runs backwards).
    pub end: TimeValue,
    /// Number of instants (limit: --max-samples, default 1 000 000).
    #[schema(minimum = 1, maximum = 1_000_000)]
    pub samples: usize,
}

/// An explicit list of instants.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TimeList {
    /// Instants [s].
    #[schema(min_items = 1, max_items = 1_000_000)]
    pub values: Vec<TimeValue>,
}

/// A time grid: `{start, end, samples}` or `{values}`; seconds from the
/// initial conditions (t = 0).
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = TimeGrid)]
pub enum TimeGridDoc {
    Range(TimeRange),
    List(TimeList),
}

impl TimeGrid {
    /// The grid's instants [s].
    pub fn expand(&self, check: &mut Check, pointer: &str, limits: &Limits) -> Vec<f64> {
        let max_n = limits.max_samples;
        if let Some(values) = &self.values {
            if self.start.is_some() || self.end.is_some() || self.samples.is_some() {
                check.fail(
                    pointer,
                    "give either `values` or `start`, `end`, `samples`, not both",
                );
                return Vec::new();
            }
            check.len(&format!("{pointer}/values"), values.len(), 1, max_n);
            return domain::values(values);
        }
        let range = (self.start, self.end, self.samples);
        match range_grid(check, pointer, range, ("samples", max_n)) {
            Some((a, b, n)) => grid::linspace(a, b, n),
            None => Vec::new(),
        }
    }
}

/// A complex vector `{re, im}`.
#[derive(Debug, Serialize, ToSchema)]
pub struct ComplexVector {
    pub re: Vec<f64>,
    pub im: Vec<f64>,
}

impl ComplexVector {
    /// From a complex vector.
    pub fn of(v: &DVector<C64>) -> Self {
        Self::collect(v.iter().copied())
    }

    /// From complex values.
    pub fn collect(v: impl Iterator<Item = C64> + Clone) -> Self {
        Self {
            re: v.clone().map(|c| c.re).collect(),
            im: v.map(|c| c.im).collect(),
        }
    }
}

/// A complex number `{re, im}`.
#[derive(Debug, Serialize, ToSchema)]
pub struct ComplexNumber {
    pub re: f64,
    pub im: f64,
}

/// Which response a sweep reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum QuantityInput {
    /// Receptance: displacement amplitude [m].
    #[default]
    Displacement,
    /// Mobility: velocity amplitude [m/s].
    Velocity,
    /// Accelerance: acceleration amplitude [m/s²].
    Acceleration,
}

impl From<QuantityInput> for Quantity {
    fn from(q: QuantityInput) -> Self {
        match q {
            QuantityInput::Displacement => Quantity::Displacement,
            QuantityInput::Velocity => Quantity::Velocity,
            QuantityInput::Acceleration => Quantity::Acceleration,
        }
    }
}
