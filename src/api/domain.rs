//! Bounded quantities of a request: parse, don't validate.
//!
//! Each type is declared once by [`bounded!`] with its closed range; that
//! one declaration gives its serde parsing (a value out of range is a 422 at
//! the field's own pointer, with [`OutOfRange`]'s message), its schema
//! (`minimum`, `maximum`) and its constants. A handler that holds a
//! `Mass` holds a mass in range: nothing checks it again.
//!
//! Adding a field: give it one of these types (or declare a new one here),
//! and its bounds, message and schema follow.

use std::fmt;

use serde::Deserialize;

use super::common::Count;
use crate::http::validate::{
    MAX_DAMPING_RATIO, MAX_FREQUENCY, MAX_MAGNITUDE, MAX_TIME, MIN_FREQUENCY, MIN_MAGNITUDE,
};

/// A number outside its type's range (or not finite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutOfRange {
    pub min: f64,
    pub max: f64,
    /// Whether `min` itself is excluded.
    pub open_min: bool,
    /// Whether `max` itself is excluded.
    pub open_max: bool,
}

impl fmt::Display for OutOfRange {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let lower = if self.open_min {
            "greater than"
        } else {
            "at least"
        };
        let upper = if self.open_max { "below" } else { "at most" };
        write!(
            f,
            "must be {lower} {:e} and {upper} {:e}",
            self.min, self.max
        )
    }
}

impl std::error::Error for OutOfRange {}

/// `v` when it lies in [min, max], with `min` excluded when `open_min` and
/// `max` when `open_max` (NaN never does).
pub fn in_range(
    v: f64,
    (min, max): (f64, f64),
    open_min: bool,
    open_max: bool,
) -> Result<f64, OutOfRange> {
    let above = if open_min { v > min } else { v >= min };
    let below = if open_max { v < max } else { v <= max };
    if above && below {
        Ok(v)
    } else {
        Err(OutOfRange {
            min,
            max,
            open_min,
            open_max,
        })
    }
}

/// Declares `pub struct $name(f64)` holding a number in `[$min, $max]` (or
/// in `($min, $max]`, written `above [$min, $max]`, or in `[$min, $max)`,
/// written `below [$min, $max]`): its `Deserialize` refuses any other, its
/// schema states the range, and its doc comment is the schema's description.
macro_rules! bounded {
    ($(#[doc = $doc:literal])+ $name:ident in [$min:expr, $max:expr]) => {
        bounded!(@ $(#[doc = $doc])+ $name, $min, $max, false, false);
    };
    ($(#[doc = $doc:literal])+ $name:ident above [$min:expr, $max:expr]) => {
        bounded!(@ $(#[doc = $doc])+ $name, $min, $max, true, false);
    };
    ($(#[doc = $doc:literal])+ $name:ident below [$min:expr, $max:expr]) => {
        bounded!(@ $(#[doc = $doc])+ $name, $min, $max, false, true);
    };
    (@ $(#[doc = $doc:literal])+ $name:ident, $min:expr, $max:expr, $open:expr, $open_max:expr) => {
        $(#[doc = $doc])+
        #[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
        pub struct $name(f64);

        impl $name {
            /// Smallest value allowed.
            pub const MIN: f64 = $min;
            /// Largest value allowed.
            pub const MAX: f64 = $max;
            /// Whether `MIN` itself is excluded.
            pub const OPEN_MIN: bool = $open;
            /// Whether `MAX` itself is excluded.
            pub const OPEN_MAX: bool = $open_max;

            /// `v` as this quantity, when it is in range.
            pub fn new(v: f64) -> Result<Self, OutOfRange> {
                in_range(v, (Self::MIN, Self::MAX), Self::OPEN_MIN, Self::OPEN_MAX).map(Self)
            }

            /// The number.
            pub fn get(self) -> f64 {
                self.0
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                Self::new(f64::deserialize(d)?).map_err(serde::de::Error::custom)
            }
        }

        impl utoipa::PartialSchema for $name {
            fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
                use utoipa::openapi::schema::{KnownFormat, SchemaFormat, Type};
                let doc: Vec<&str> = [$($doc),+].iter().map(|l| l.trim()).collect();
                let number = utoipa::openapi::ObjectBuilder::new()
                    .schema_type(Type::Number)
                    .format(Some(SchemaFormat::KnownFormat(KnownFormat::Double)))
                    .description(Some(doc.join(" ")));
                let number = if Self::OPEN_MAX {
                    number.exclusive_maximum(Some(Self::MAX))
                } else {
                    number.maximum(Some(Self::MAX))
                };
                if Self::OPEN_MIN {
                    number.exclusive_minimum(Some(Self::MIN)).into()
                } else {
                    number.minimum(Some(Self::MIN)).into()
                }
            }
        }

        impl utoipa::ToSchema for $name {}
    };
}

bounded! {
    /// A mass [kg], greater than 0.
    Mass in [MIN_MAGNITUDE, MAX_MAGNITUDE]
}

bounded! {
    /// A stiffness [N/m], greater than 0.
    Stiffness in [MIN_MAGNITUDE, MAX_MAGNITUDE]
}

bounded! {
    /// A non-negative magnitude (an amplitude, a dashpot coefficient, a
    /// spring's stiffness…) in the unit of its field.
    MagnitudeValue in [0.0, MAX_MAGNITUDE]
}

bounded! {
    /// A signed value (a displacement, a velocity, a matrix entry…) in the
    /// unit of its field.
    SignedValue in [-MAX_MAGNITUDE, MAX_MAGNITUDE]
}

bounded! {
    /// A phase [rad].
    PhaseValue in [-1e6, 1e6]
}

bounded! {
    /// A damping ratio ζ (dimensionless).
    RatioValue in [0.0, MAX_DAMPING_RATIO]
}

bounded! {
    /// A frequency in the unit of its field or grid (Hz, rad/s or rpm).
    FrequencyValue in [0.0, MAX_FREQUENCY]
}

bounded! {
    /// A frequency greater than 0, in the unit of its field or grid.
    PositiveFrequencyValue in [MIN_FREQUENCY, MAX_FREQUENCY]
}

bounded! {
    /// An instant or a duration [s].
    TimeValue in [0.0, MAX_TIME]
}

bounded! {
    /// A strictly positive magnitude (a force, a deflection…) in the unit of
    /// its field.
    PositiveValue in [MIN_MAGNITUDE, MAX_MAGNITUDE]
}

bounded! {
    /// An instant [s], possibly before t = 0.
    SignedTimeValue in [-MAX_TIME, MAX_TIME]
}

bounded! {
    /// A duration greater than 0 [s].
    PositiveTimeValue in [1e-9, MAX_TIME]
}

bounded! {
    /// A damping ratio ζ below 1 (dimensionless): an oscillator that
    /// vibrates.
    UnderdampedRatio below [0.0, 1.0]
}

bounded! {
    /// A quality factor Q = 1/(2ζ), greater than 1/2 (dimensionless).
    QualityFactor above [0.5, 1e6]
}

bounded! {
    /// A logarithmic decrement δ (dimensionless).
    LogDecrementValue in [0.0, 1e3]
}

bounded! {
    /// A mass ratio μ = m₂/m₁ (dimensionless).
    MassRatio in [1e-6, 1e3]
}

bounded! {
    /// A magnification X/Y (dimensionless).
    Magnification in [1e-6, 1e6]
}

bounded! {
    /// A peak magnification X/Y, greater than 1 (dimensionless).
    PeakMagnification above [1.0, 1e6]
}

bounded! {
    /// A fraction greater than 0 and at most 1 (dimensionless).
    UnitFraction above [0.0, 1.0]
}

bounded! {
    /// A fraction from 0 up to (not including) 1 (dimensionless).
    OverlapFraction below [0.0, 1.0]
}

/// A count outside its type's closed range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CountOutOfRange {
    pub min: u64,
    pub max: u64,
}

impl fmt::Display for CountOutOfRange {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "must be at least {} and at most {}", self.min, self.max)
    }
}

impl std::error::Error for CountOutOfRange {}

/// Declares `pub struct $name(u64)` holding a whole number in
/// `[$min, $max]`, parsed as a [`Count`] (so `5.0` is 5): its `Deserialize`
/// refuses any other, its schema states the range.
macro_rules! bounded_count {
    ($(#[doc = $doc:literal])+ $name:ident in [$min:expr, $max:expr]) => {
        $(#[doc = $doc])+
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
        pub struct $name(u64);

        impl $name {
            /// Smallest value allowed.
            pub const MIN: u64 = $min;
            /// Largest value allowed.
            pub const MAX: u64 = $max;

            /// `n` as this count, when it is in range.
            pub fn new(n: u64) -> Result<Self, CountOutOfRange> {
                if (Self::MIN..=Self::MAX).contains(&n) {
                    Ok(Self(n))
                } else {
                    Err(CountOutOfRange { min: Self::MIN, max: Self::MAX })
                }
            }

            /// The number.
            pub fn get(self) -> u64 {
                self.0
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let Count(n) = Count::deserialize(d)?;
                Self::new(n as u64).map_err(serde::de::Error::custom)
            }
        }

        impl utoipa::PartialSchema for $name {
            fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
                use utoipa::openapi::schema::Type;
                let doc: Vec<&str> = [$($doc),+].iter().map(|l| l.trim()).collect();
                utoipa::openapi::ObjectBuilder::new()
                    .schema_type(Type::Integer)
                    .minimum(Some(Self::MIN as f64))
                    .maximum(Some(Self::MAX as f64))
                    .description(Some(doc.join(" ")))
                    .into()
            }
        }

        impl utoipa::ToSchema for $name {}
    };
}

bounded_count! {
    /// How many modes an identification reports.
    ModeCount in [1, 50]
}

bounded_count! {
    /// The largest model order of a stabilisation diagram.
    ModelOrder in [2, 200]
}

bounded_count! {
    /// Block rows i of a stochastic subspace identification.
    BlockRows in [2, 500]
}

bounded_count! {
    /// A count of bodies, particles, constraints or joints.
    Tally in [0, 1_000_000_000]
}

bounded_count! {
    /// The order n of a harmonic nΩ of a periodic load.
    HarmonicOrder in [1, 1_000_000]
}

bounded_count! {
    /// Samples per segment of a spectral estimate.
    SegmentLength in [8, 1_048_576]
}

bounded_count! {
    /// The dimension of a mechanism: 2 (planar) or 3 (spatial).
    SpaceDimension in [2, 3]
}

/// The numbers of a list of bounded values.
pub fn values<T: Copy + Into<f64>>(list: &[T]) -> Vec<f64> {
    list.iter().map(|&v| v.into()).collect()
}

/// `f64::from(q)` for every bounded quantity.
macro_rules! into_f64 {
    ($($name:ident),*) => {
        $(impl From<$name> for f64 {
            fn from(q: $name) -> f64 {
                q.0
            }
        })*
    };
}

into_f64!(
    Mass,
    Stiffness,
    MagnitudeValue,
    SignedValue,
    PhaseValue,
    RatioValue,
    UnderdampedRatio,
    QualityFactor,
    FrequencyValue,
    PositiveFrequencyValue,
    TimeValue,
    PositiveValue,
    SignedTimeValue,
    PositiveTimeValue,
    LogDecrementValue,
    MassRatio,
    Magnification,
    PeakMagnification
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_out_of_range_is_refused_with_its_range() {
        assert_eq!(Mass::new(1.0).map(Mass::get), Ok(1.0));
        for bad in [0.0, -1.0, 2e12, f64::NAN, f64::INFINITY] {
            let err = Mass::new(bad).unwrap_err();
            assert_eq!(err.to_string(), "must be at least 1e-15 and at most 1e12");
        }
        let parsed: Result<RatioValue, _> = serde_json::from_str("1001");
        assert!(parsed.unwrap_err().to_string().contains("at most 1e3"));
        assert_eq!(serde_json::from_str::<RatioValue>("0").unwrap().get(), 0.0);
        let open = PeakMagnification::new(1.0).unwrap_err();
        assert_eq!(open.to_string(), "must be greater than 1e0 and at most 1e6");
        assert!(PeakMagnification::new(1.0 + 1e-12).is_ok());
    }

    #[test]
    fn a_count_out_of_range_is_refused_with_its_range() {
        assert_eq!(serde_json::from_str::<ModeCount>("5.0").unwrap().get(), 5);
        let err = serde_json::from_str::<ModeCount>("51")
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("must be at least 1 and at most 50"),
            "{err}"
        );
        assert!(serde_json::from_str::<SpaceDimension>("4").is_err());
        assert!(serde_json::from_str::<Tally>("-1").is_err());
    }

    #[test]
    fn the_schema_states_the_same_range() {
        use utoipa::PartialSchema;
        let schema = serde_json::to_value(Stiffness::schema()).unwrap();
        assert_eq!(schema["minimum"], Stiffness::MIN);
        assert_eq!(schema["maximum"], Stiffness::MAX);
        assert_eq!(schema["description"], "A stiffness [N/m], greater than 0.");
    }
}
