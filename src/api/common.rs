//! Types shared by many endpoints: frequencies, grids, limits.
//!
//! A request's numbers are parsed straight into the bounded types of
//! [`super::domain`], so a number out of range is a 422 at its own pointer
//! and its range is written once. Where a request has several shapes
//! (a range or a list, a physical or a modal system), [`super::shapes`]
//! declares them once: their schema (`oneOf`) and their parsing into one
//! typed shape come from that declaration.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::domain::{self, FrequencyValue, PositiveFrequencyValue, TimeValue};
use super::rules::Rule;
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
        #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
        pub enum $name {
            #[serde(rename = $value)]
            Tag,
        }

        impl $name {
            /// The one string this type parses.
            pub const VALUE: &str = $value;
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

fn text_number_bytes() -> usize {
    crate::http::validate::JSON_BYTES_PER_NUMBER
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
    /// Bytes a number of the answer takes in the representation
    /// negotiated (JSON's unless an Arrow answer was asked for).
    #[serde(default = "text_number_bytes")]
    pub answer_number_bytes: usize,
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
            answer_number_bytes: text_number_bytes(),
            memory_budget_bytes: config.memory_budget_bytes,
        }
    }

    /// What the answer may take, for [`crate::http::validate::Check::answer_size`].
    pub fn answer_budget(&self) -> crate::http::validate::AnswerBudget {
        crate::http::validate::AnswerBudget {
            max_bytes: self.max_answer_bytes,
            number_bytes: self.answer_number_bytes,
        }
    }

    /// Values a sparse factor may hold: the sparse modal path keeps up to
    /// three factors' worth of 8-byte values (the factor, a Sturm-count
    /// factor, scratch), within half the memory budget.
    pub fn max_factor_nonzeros(&self) -> usize {
        usize::try_from(self.memory_budget_bytes / 48).unwrap_or(usize::MAX)
    }
}

/// Declares a scalar frequency of a request, `$name`: exactly one of `hz`,
/// `rad_s` or `rpm`, each a `$v`, and its value in rad/s.
macro_rules! frequency {
    ($name:ident, $fields:ident, $v:ty, [$hz:ident, $rad_s:ident, $rpm:ident], $what:literal, $doc:literal) => {
        crate::api::shapes::one_of! {
            #[doc = $doc]
            pub enum $name from $fields {
                fields { hz: $v, rad_s: $v, rpm: $v }
                #[doc = concat!("A ", $what, " in hertz.")]
                Hz($hz) given(hz) {
                    /// Cyclic frequency [Hz].
                    hz: $v,
                }
                #[doc = concat!("A ", $what, " as an angular frequency.")]
                RadS($rad_s) given(rad_s) {
                    /// Angular frequency [rad/s].
                    rad_s: $v,
                }
                #[doc = concat!("A ", $what, " as a rotation speed.")]
                Rpm($rpm) given(rpm) {
                    /// Revolutions per minute [rpm] (ω = 2πn/60).
                    rpm: $v,
                }
            }
        }

        impl $name {
            /// The angular frequency [rad/s].
            pub fn rad_s(&self) -> f64 {
                match self {
                    $name::Hz(f) => hz_to_rad_s(f.hz.get()),
                    $name::RadS(w) => w.rad_s.get(),
                    $name::Rpm(n) => rpm_to_rad_s(n.rpm.get()),
                }
            }
        }
    };
}

frequency!(
    Frequency,
    FrequencyFields,
    FrequencyValue,
    [Hz, RadS, Rpm],
    "frequency",
    "A frequency (≥ 0): `{\"hz\": f}`, `{\"rad_s\": ω}` or `{\"rpm\": n}`, exactly one key (answers always give `{\"rad_s\", \"hz\"}`)."
);
frequency!(
    PositiveFrequency,
    PositiveFrequencyFields,
    PositiveFrequencyValue,
    [PositiveHz, PositiveRadS, PositiveRpm],
    "strictly positive frequency",
    "A frequency greater than 0: `{\"hz\": f}`, `{\"rad_s\": ω}` or `{\"rpm\": n}`, exactly one key."
);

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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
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

crate::api::shapes::one_of! {
    /// A frequency grid: a linear range `{unit, start, end, points,
    /// spacing?: "linear"}`, a log range `{…, spacing: "log"}` (start, end ≥ 1e-9)
    /// or a list `{unit, values}`.
    pub enum FrequencyGrid from FrequencyGridFields {
        fields {
            unit: FrequencyUnit,
            start: FrequencyValue,
            end: FrequencyValue,
            points: Count,
            spacing: Spacing,
            values: Vec<FrequencyValue>,
        }
        /// `points` frequencies from `start` to `end`, both included.
        Range(FrequencyRange) {
            unit: FrequencyUnit,
            /// First frequency, in `unit`.
            start: FrequencyValue,
            /// Last frequency, in `unit`: above `start`, or equal to it with
            /// one point (rule `order`).
            end: FrequencyValue,
            /// Number of frequencies (limit: --max-frequencies, default 1 000 000).
            #[schema(value_type = usize, minimum = 1, maximum = 1_000_000)]
            points: Count,
            /// `linear` (the default).
            #[schema(value_type = Option<LinearTag>)]
            spacing: Option<Spacing>,
        }
        /// `points` frequencies from `start` to `end` at a constant ratio.
        LogRange(LogFrequencyRange) when (|g| g.spacing == Some(Some(Spacing::Log))) {
            unit: FrequencyUnit,
            /// First frequency, in `unit`.
            #[schema(value_type = PositiveFrequencyValue)]
            start: FrequencyValue,
            /// Last frequency, in `unit`: above `start`, or equal to it with
            /// one point (rule `order`).
            #[schema(value_type = PositiveFrequencyValue)]
            end: FrequencyValue,
            /// Number of frequencies (limit: --max-frequencies, default 1 000 000).
            #[schema(value_type = usize, minimum = 1, maximum = 1_000_000)]
            points: Count,
            /// `log`: x_i = start·(end/start)^{i/(points−1)}.
            #[schema(value_type = LogTag)]
            spacing: Spacing,
        }
        /// An explicit list of frequencies.
        List(FrequencyList) given(values) {
            unit: FrequencyUnit,
            /// Frequencies in `unit`, strictly increasing (rule `order`).
            #[schema(min_items = 1, max_items = 1_000_000)]
            values: Vec<FrequencyValue>,
        }
    }
}

/// The order of a grid ([`Rule::Order`]): a range of two points or more
/// runs forward (start < end), a range of one point is that point
/// (start = end).
pub(crate) fn range_order(check: &mut Check, pointer: &str, (start, end): (f64, f64), n: usize) {
    if n >= 2 && start >= end {
        check.rule(
            Rule::Order,
            format!("{pointer}/end"),
            format!("must be greater than start ({start}) in a range of {n} points"),
        );
    } else if n == 1 && start != end {
        check.rule(
            Rule::Order,
            format!("{pointer}/end"),
            format!("must equal start ({start}) in a range of one point (both ends are included)"),
        );
    }
}

/// The order of a listed grid ([`Rule::Order`]): the values of the array
/// at `pointer` increase strictly.
pub(crate) fn list_order(check: &mut Check, pointer: &str, values: &[f64]) {
    if let Some(i) = crate::solver::first_not_increasing(values) {
        check.rule(
            Rule::Order,
            format!("{pointer}/{i}"),
            format!(
                "must be greater than the value before it ({})",
                values[i - 1]
            ),
        );
    }
}

impl FrequencyGrid {
    /// The grid's angular frequencies [rad/s], increasing; a count within
    /// 1..=--max-frequencies, a log range's ends ≥ 1e-9.
    pub fn expand(&self, check: &mut Check, pointer: &str, limits: &Limits) -> Vec<f64> {
        let max_n = limits.max_frequencies;
        let (unit, raw) = match self {
            FrequencyGrid::List(list) => {
                check.len(&format!("{pointer}/values"), list.values.len(), 1, max_n);
                let values = domain::values(&list.values);
                list_order(check, &format!("{pointer}/values"), &values);
                (list.unit, values)
            }
            FrequencyGrid::Range(r) => {
                check.len(&format!("{pointer}/points"), r.points.0, 1, max_n);
                range_order(check, pointer, (r.start.get(), r.end.get()), r.points.0);
                if !check.is_ok() {
                    return Vec::new();
                }
                (
                    r.unit,
                    grid::linspace(r.start.get(), r.end.get(), r.points.0),
                )
            }
            FrequencyGrid::LogRange(r) => {
                check.len(&format!("{pointer}/points"), r.points.0, 1, max_n);
                for (name, v) in [("start", r.start), ("end", r.end)] {
                    if let Err(e) = PositiveFrequencyValue::new(v.get()) {
                        check.fail(format!("{pointer}/{name}"), format!("in a log grid {e}"));
                    }
                }
                range_order(check, pointer, (r.start.get(), r.end.get()), r.points.0);
                if !check.is_ok() {
                    return Vec::new();
                }
                match grid::logspace(r.start.get(), r.end.get(), r.points.0) {
                    Ok(v) => (r.unit, v),
                    Err(_) => return Vec::new(),
                }
            }
        };
        raw.into_iter().map(|v| unit.rad_s(v)).collect()
    }
}

crate::api::shapes::one_of! {
    /// A time grid: `{start, end, samples}` or `{values}`; seconds from the
    /// initial conditions (t = 0).
    pub enum TimeGrid from TimeGridFields {
        fields {
            start: TimeValue,
            end: TimeValue,
            samples: Count,
            values: Vec<TimeValue>,
        }
        /// `samples` instants from `start` to `end` (both included).
        Range(TimeRange) {
            /// First instant [s].
            start: TimeValue,
            /// Last instant [s]: after `start`, or equal to it with one sample
            /// (rule `order`).
            end: TimeValue,
            /// Number of instants (limit: --max-samples, default 1 000 000).
            #[schema(value_type = usize, minimum = 1, maximum = 1_000_000)]
            samples: Count,
        }
        /// An explicit list of instants.
        List(TimeList) given(values) {
            /// Instants [s], strictly increasing (rule `order`).
            #[schema(min_items = 1, max_items = 1_000_000)]
            values: Vec<TimeValue>,
        }
    }
}

impl TimeGrid {
    /// The grid's instants [s], increasing; a count within 1..=--max-samples.
    pub fn expand(&self, check: &mut Check, pointer: &str, limits: &Limits) -> Vec<f64> {
        let max_n = limits.max_samples;
        match self {
            TimeGrid::List(list) => {
                check.len(&format!("{pointer}/values"), list.values.len(), 1, max_n);
                let values = domain::values(&list.values);
                list_order(check, &format!("{pointer}/values"), &values);
                values
            }
            TimeGrid::Range(r) => {
                check.len(&format!("{pointer}/samples"), r.samples.0, 1, max_n);
                range_order(check, pointer, (r.start.get(), r.end.get()), r.samples.0);
                if !check.is_ok() {
                    return Vec::new();
                }
                grid::linspace(r.start.get(), r.end.get(), r.samples.0)
            }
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

impl QuantityInput {
    /// The SI unit of the quantity's amplitude.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Displacement => "m",
            Self::Velocity => "m/s",
            Self::Acceleration => "m/s²",
        }
    }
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
