//! JSON written in one pass with the finite-number guard folded in.
//!
//! [`to_writer`] serializes straight from the result types into the output
//! with serde_json, through [`Guard`]: a serializer that forwards every
//! call and refuses a non-finite float before serde_json would write it
//! as `null`. No value tree is built and the value is walked once. Only a
//! refused answer is walked again, by [`super::finite::check`], to name
//! the JSON pointer of the bad number.

use std::cell::Cell;
use std::fmt::Display;

use serde::ser::{self, Error as _, Serialize, Serializer};

use super::finite::{self, NotFinite};

/// Why an answer could not be written.
#[derive(Debug)]
pub enum WriteError {
    /// A float in it is NaN or infinite.
    NotFinite(NotFinite),
    /// The writer refused it (`is_io`) or serde_json failed.
    Json(serde_json::Error),
}

/// Writes `value` as compact JSON into `writer`, failing at the first
/// non-finite float (optional numbers that are `None` stay `null`).
pub fn to_writer<W, T>(writer: W, value: &T) -> Result<(), WriteError>
where
    W: std::io::Write,
    T: Serialize + ?Sized,
{
    let found = Cell::new(false);
    let mut json = serde_json::Serializer::new(writer);
    match value.serialize(Guard {
        inner: &mut json,
        found: &found,
    }) {
        Ok(()) => Ok(()),
        Err(_) if found.get() => Err(WriteError::NotFinite(
            finite::check(value).err().unwrap_or(NotFinite("/".into())),
        )),
        Err(e) => Err(WriteError::Json(e)),
    }
}

/// A serializer (or one of its compound states) that forwards to `inner`
/// and sets `found` at a non-finite float.
struct Guard<'f, S> {
    inner: S,
    found: &'f Cell<bool>,
}

/// A value to be serialized through a [`Guard`].
struct Guarded<'a, 'f, T: ?Sized> {
    value: &'a T,
    found: &'f Cell<bool>,
}

impl<T: Serialize + ?Sized> Serialize for Guarded<'_, '_, T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.value.serialize(Guard {
            inner: serializer,
            found: self.found,
        })
    }
}

impl<'f, S: Serializer> Guard<'f, S> {
    /// A non-finite float: noted, and the write stops.
    fn refuse(self) -> Result<S::Ok, S::Error> {
        self.found.set(true);
        Err(S::Error::custom("non-finite number"))
    }
}

impl<'f, S> Guard<'f, S> {
    fn guarded<'a, T: ?Sized>(&self, value: &'a T) -> Guarded<'a, 'f, T> {
        Guarded {
            value,
            found: self.found,
        }
    }
}

/// Forwards methods that take a plain value.
macro_rules! forward {
    ($($method:ident($($arg:ident: $ty:ty),*)),* $(,)?) => {
        $(fn $method(self, $($arg: $ty),*) -> Result<S::Ok, S::Error> {
            self.inner.$method($($arg),*)
        })*
    };
}

/// Forwards methods that start a compound value, which is guarded too.
macro_rules! compound {
    ($($method:ident($($arg:ident: $ty:ty),*) -> $state:ident),* $(,)?) => {
        $(fn $method(self, $($arg: $ty),*) -> Result<Self::$state, S::Error> {
            let found = self.found;
            Ok(Guard {
                inner: self.inner.$method($($arg),*)?,
                found,
            })
        })*
    };
}

impl<'f, S: Serializer> Serializer for Guard<'f, S> {
    type Ok = S::Ok;
    type Error = S::Error;
    type SerializeSeq = Guard<'f, S::SerializeSeq>;
    type SerializeTuple = Guard<'f, S::SerializeTuple>;
    type SerializeTupleStruct = Guard<'f, S::SerializeTupleStruct>;
    type SerializeTupleVariant = Guard<'f, S::SerializeTupleVariant>;
    type SerializeMap = Guard<'f, S::SerializeMap>;
    type SerializeStruct = Guard<'f, S::SerializeStruct>;
    type SerializeStructVariant = Guard<'f, S::SerializeStructVariant>;

    forward!(
        serialize_bool(v: bool),
        serialize_i8(v: i8),
        serialize_i16(v: i16),
        serialize_i32(v: i32),
        serialize_i64(v: i64),
        serialize_i128(v: i128),
        serialize_u8(v: u8),
        serialize_u16(v: u16),
        serialize_u32(v: u32),
        serialize_u64(v: u64),
        serialize_u128(v: u128),
        serialize_char(v: char),
        serialize_str(v: &str),
        serialize_bytes(v: &[u8]),
        serialize_none(),
        serialize_unit(),
        serialize_unit_struct(name: &'static str),
        serialize_unit_variant(name: &'static str, index: u32, variant: &'static str),
    );

    fn serialize_f32(self, v: f32) -> Result<S::Ok, S::Error> {
        match v.is_finite() {
            true => self.inner.serialize_f32(v),
            false => self.refuse(),
        }
    }

    fn serialize_f64(self, v: f64) -> Result<S::Ok, S::Error> {
        match v.is_finite() {
            true => self.inner.serialize_f64(v),
            false => self.refuse(),
        }
    }

    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<S::Ok, S::Error> {
        let value = self.guarded(value);
        self.inner.serialize_some(&value)
    }

    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        value: &T,
    ) -> Result<S::Ok, S::Error> {
        let value = self.guarded(value);
        self.inner.serialize_newtype_struct(name, &value)
    }

    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<S::Ok, S::Error> {
        let value = self.guarded(value);
        self.inner
            .serialize_newtype_variant(name, index, variant, &value)
    }

    compound!(
        serialize_seq(len: Option<usize>) -> SerializeSeq,
        serialize_tuple(len: usize) -> SerializeTuple,
        serialize_tuple_struct(name: &'static str, len: usize) -> SerializeTupleStruct,
        serialize_tuple_variant(name: &'static str, index: u32, variant: &'static str, len: usize)
            -> SerializeTupleVariant,
        serialize_map(len: Option<usize>) -> SerializeMap,
        serialize_struct(name: &'static str, len: usize) -> SerializeStruct,
        serialize_struct_variant(name: &'static str, index: u32, variant: &'static str, len: usize)
            -> SerializeStructVariant,
    );

    fn collect_str<T: Display + ?Sized>(self, value: &T) -> Result<S::Ok, S::Error> {
        self.inner.collect_str(value)
    }

    fn is_human_readable(&self) -> bool {
        self.inner.is_human_readable()
    }
}

/// Compound states whose children come one by one.
macro_rules! elements {
    ($($tr:ident :: $method:ident),*) => {
        $(impl<C: ser::$tr> ser::$tr for Guard<'_, C> {
            type Ok = C::Ok;
            type Error = C::Error;
            fn $method<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), C::Error> {
                let v = self.guarded(v);
                self.inner.$method(&v)
            }
            fn end(self) -> Result<C::Ok, C::Error> {
                self.inner.end()
            }
        })*
    };
}
elements!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

/// Compound states whose children are named fields.
macro_rules! fields {
    ($($tr:ident),*) => {
        $(impl<C: ser::$tr> ser::$tr for Guard<'_, C> {
            type Ok = C::Ok;
            type Error = C::Error;
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                key: &'static str,
                v: &T,
            ) -> Result<(), C::Error> {
                let v = self.guarded(v);
                self.inner.serialize_field(key, &v)
            }
            fn skip_field(&mut self, key: &'static str) -> Result<(), C::Error> {
                self.inner.skip_field(key)
            }
            fn end(self) -> Result<C::Ok, C::Error> {
                self.inner.end()
            }
        })*
    };
}
fields!(SerializeStruct, SerializeStructVariant);

impl<C: ser::SerializeMap> ser::SerializeMap for Guard<'_, C> {
    type Ok = C::Ok;
    type Error = C::Error;

    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), C::Error> {
        let key = self.guarded(key);
        self.inner.serialize_key(&key)
    }

    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), C::Error> {
        let v = self.guarded(v);
        self.inner.serialize_value(&v)
    }

    fn end(self) -> Result<C::Ok, C::Error> {
        self.inner.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;
    use std::collections::BTreeMap;

    #[derive(Serialize)]
    enum Shape {
        Unit,
        Newtype(f64),
        Tuple(f32, f64),
        Struct { x: f64 },
    }

    #[derive(Serialize)]
    struct Out {
        a: f64,
        b: Option<f64>,
        #[serde(skip_serializing_if = "Option::is_none")]
        skipped: Option<f64>,
        list: Vec<Option<f64>>,
        pair: (u8, f32),
        map: BTreeMap<&'static str, Vec<f64>>,
        shapes: Vec<Shape>,
        text: String,
    }

    fn sample(bad: Option<(usize, f64)>) -> Out {
        let mut v = [1.5, -2.0, 3.25e-300, 0.1, 7.0, 8.5];
        if let Some((i, x)) = bad {
            v[i] = x;
        }
        Out {
            a: v[0],
            b: None,
            skipped: None,
            list: vec![Some(v[1]), None],
            pair: (3, 0.5),
            map: BTreeMap::from([("k", vec![v[2], v[3]])]),
            shapes: vec![
                Shape::Unit,
                Shape::Newtype(v[4]),
                Shape::Tuple(1.0, v[5]),
                Shape::Struct { x: -0.0 },
            ],
            text: "\"quoted\" é".into(),
        }
    }

    fn written(value: &impl Serialize) -> Result<Vec<u8>, WriteError> {
        let mut out = Vec::new();
        to_writer(&mut out, value).map(|()| out)
    }

    /// The bytes are serde_json's own, for every kind of serde value.
    #[test]
    fn a_finite_answer_is_written_as_serde_json_writes_it() {
        let value = sample(None);
        assert_eq!(
            written(&value).unwrap(),
            serde_json::to_vec(&value).unwrap()
        );
    }

    /// Every position of a float, and each kind of non-finite number, is
    /// refused with the pointer `finite::check` names.
    #[test]
    fn a_non_finite_number_anywhere_is_refused_with_its_pointer() {
        let pointers = ["/a", "/list/0", "/map/k/0", "/map/k/1", "/shapes/1/Newtype"];
        for (i, pointer) in pointers.iter().enumerate() {
            for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                match written(&sample(Some((i, x)))) {
                    Err(WriteError::NotFinite(NotFinite(p))) => assert_eq!(p, *pointer),
                    other => panic!("{x} at {pointer}: {other:?}"),
                }
            }
        }
        // inside a tuple variant, and an f32 at the root
        let tuple = written(&sample(Some((5, f64::NAN))));
        assert!(matches!(tuple, Err(WriteError::NotFinite(_))), "{tuple:?}");
        assert!(matches!(written(&f32::NAN), Err(WriteError::NotFinite(_))));
    }

    /// A writer's refusal is a write error, not a non-finite number.
    #[test]
    fn a_refusing_writer_is_a_write_error() {
        let mut short = [0u8; 8];
        let e = to_writer(&mut short[..], &sample(None)).unwrap_err();
        assert!(matches!(e, WriteError::Json(ref j) if j.is_io()), "{e:?}");
    }
}
