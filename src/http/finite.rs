//! A last guard before a JSON answer leaves: every number must be finite.
//!
//! serde_json writes NaN and ±∞ as `null`, which would put a `null` where the
//! schema promises a number. [`check`] walks any `Serialize` value with a
//! serializer that writes nothing and fails at the first non-finite float,
//! naming its JSON pointer. Optional numbers (`None`) stay legitimate nulls.

use std::fmt::Display;

use serde::ser::{self, Serialize};

/// Why a value is not finite: the JSON pointer of the bad number.
#[derive(Debug)]
pub struct NotFinite(pub String);

impl Display for NotFinite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "non-finite number at {}", self.0)
    }
}

impl std::error::Error for NotFinite {}

impl ser::Error for NotFinite {
    fn custom<T: Display>(msg: T) -> Self {
        NotFinite(msg.to_string())
    }
}

/// `Ok(())` when every float in `value` is finite.
pub fn check<T: Serialize + ?Sized>(value: &T) -> Result<(), NotFinite> {
    value.serialize(&mut Walker { path: Vec::new() })
}

/// One step of the path to the number being walked: kept as is, and
/// written as a JSON pointer only when a number fails (formatting an index
/// per element would cost more than the walk).
enum Segment {
    Field(&'static str),
    Index(usize),
    Key(String),
}

struct Walker {
    path: Vec<Segment>,
}

impl Walker {
    fn float(&mut self, v: f64) -> Result<(), NotFinite> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(NotFinite(self.pointer()))
        }
    }

    /// The JSON pointer of the current value ("/" for the root).
    fn pointer(&self) -> String {
        if self.path.is_empty() {
            return "/".into();
        }
        let mut out = String::new();
        for s in &self.path {
            out.push('/');
            match s {
                Segment::Field(f) => out.push_str(f),
                Segment::Index(i) => out.push_str(&i.to_string()),
                Segment::Key(k) => out.push_str(k),
            }
        }
        out
    }

    fn nested<T: Serialize + ?Sized>(&mut self, at: Segment, value: &T) -> Result<(), NotFinite> {
        self.path.push(at);
        let out = value.serialize(&mut *self);
        self.path.pop();
        out
    }
}

macro_rules! accept {
    ($($method:ident($ty:ty)),* $(,)?) => {
        $(fn $method(self, _: $ty) -> Result<(), NotFinite> { Ok(()) })*
    };
}

impl<'a> ser::Serializer for &'a mut Walker {
    type Ok = ();
    type Error = NotFinite;
    type SerializeSeq = Seq<'a>;
    type SerializeTuple = Seq<'a>;
    type SerializeTupleStruct = Seq<'a>;
    type SerializeTupleVariant = Seq<'a>;
    type SerializeMap = Map<'a>;
    type SerializeStruct = Seq<'a>;
    type SerializeStructVariant = Seq<'a>;

    accept!(
        serialize_bool(bool),
        serialize_i8(i8),
        serialize_i16(i16),
        serialize_i32(i32),
        serialize_i64(i64),
        serialize_u8(u8),
        serialize_u16(u16),
        serialize_u32(u32),
        serialize_u64(u64),
        serialize_char(char),
        serialize_str(&str),
        serialize_bytes(&[u8]),
    );

    fn serialize_f32(self, v: f32) -> Result<(), NotFinite> {
        self.float(f64::from(v))
    }
    fn serialize_f64(self, v: f64) -> Result<(), NotFinite> {
        self.float(v)
    }
    fn serialize_none(self) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), NotFinite> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), NotFinite> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<(), NotFinite> {
        self.nested(Segment::Field(variant), v)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Seq<'a>, NotFinite> {
        Ok(Seq {
            walker: self,
            index: 0,
        })
    }
    fn serialize_tuple(self, _: usize) -> Result<Seq<'a>, NotFinite> {
        Ok(Seq {
            walker: self,
            index: 0,
        })
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Seq<'a>, NotFinite> {
        Ok(Seq {
            walker: self,
            index: 0,
        })
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Seq<'a>, NotFinite> {
        Ok(Seq {
            walker: self,
            index: 0,
        })
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Map<'a>, NotFinite> {
        Ok(Map {
            walker: self,
            key: String::new(),
        })
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Seq<'a>, NotFinite> {
        Ok(Seq {
            walker: self,
            index: 0,
        })
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Seq<'a>, NotFinite> {
        Ok(Seq {
            walker: self,
            index: 0,
        })
    }
}

/// Sequences, tuples and structs: children named by index or field.
pub struct Seq<'a> {
    walker: &'a mut Walker,
    index: usize,
}

impl Seq<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        let at = Segment::Index(self.index);
        self.index += 1;
        self.walker.nested(at, v)
    }
}

macro_rules! seq_like {
    ($($tr:ident :: $method:ident),*) => {
        $(impl ser::$tr for Seq<'_> {
            type Ok = ();
            type Error = NotFinite;
            fn $method<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
                self.element(v)
            }
            fn end(self) -> Result<(), NotFinite> {
                Ok(())
            }
        })*
    };
}
seq_like!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

macro_rules! struct_like {
    ($($tr:ident),*) => {
        $(impl ser::$tr for Seq<'_> {
            type Ok = ();
            type Error = NotFinite;
            fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, v: &T) -> Result<(), NotFinite> {
                self.walker.nested(Segment::Field(key), v)
            }
            fn end(self) -> Result<(), NotFinite> {
                Ok(())
            }
        })*
    };
}
struct_like!(SerializeStruct, SerializeStructVariant);

/// Maps: children named by their (string) keys.
pub struct Map<'a> {
    walker: &'a mut Walker,
    key: String,
}

impl ser::SerializeMap for Map<'_> {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), NotFinite> {
        self.key = serde_json::to_value(key)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default();
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        let key = std::mem::take(&mut self.key);
        self.walker.nested(Segment::Key(key), v)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;

    #[derive(Serialize)]
    struct Out {
        a: f64,
        b: Option<f64>,
        list: Vec<Option<f64>>,
    }

    #[test]
    fn finds_the_pointer_of_a_non_finite_number() {
        let ok = Out {
            a: 1.0,
            b: None,
            list: vec![Some(2.0), None],
        };
        assert!(check(&ok).is_ok());
        let bad = Out {
            a: 1.0,
            b: None,
            list: vec![Some(2.0), Some(f64::INFINITY)],
        };
        assert_eq!(check(&bad).unwrap_err().0, "/list/1");
        let nan = Out {
            a: f64::NAN,
            b: None,
            list: vec![],
        };
        assert_eq!(check(&nan).unwrap_err().0, "/a");
        // map keys, nested lists and the root
        let map = std::collections::BTreeMap::from([("k", vec![vec![1.0], vec![2.0, f64::NAN]])]);
        assert_eq!(check(&map).unwrap_err().0, "/k/1/1");
        assert_eq!(check(&f64::NEG_INFINITY).unwrap_err().0, "/");
    }
}
