//! Requests with several shapes (a JSON Schema `oneOf`), each declared once.
//!
//! [`one_of!`] declares a union and its shapes together. From that one
//! declaration come:
//! - a struct per shape, whose fields (required `T`, optional `Option<T>`)
//!   and docs are the shape's schema (`additionalProperties: false`);
//! - the union as an enum of those structs, whose schema is the `oneOf` of
//!   them (with a `discriminator` when the shapes are told apart by `kind`);
//! - its `Deserialize`: serde parses the union of all shapes' fields
//!   (unknown fields refused), the shape is chosen by the fields `given`
//!   (a value, not `null`), by its `when` test or by its `kind` (a shape
//!   with none of these is the fallback), and that shape's
//!   rules hold: a required field is present and not null, and no field of
//!   another shape is given. So a handler receives one typed shape.
//!
//! Adding a field to a shape: add it to the union's `fields` with its type,
//! and to the shape with its doc (as `Option<T>` if optional). A field of the
//! shape that is not in `fields` does not compile.

use std::fmt::Write as _;

use serde::Deserialize;

/// How a shape takes a field from the parsed union: a required `T` needs a
/// value, an optional `Option<T>` takes a value, `null` or nothing.
pub trait Slot<R>: Sized {
    /// Whether the shape requires the field.
    const REQUIRED: bool;
    /// The field as the shape holds it; `Err(true)` when it is `null`,
    /// `Err(false)` when it is missing.
    fn take(raw: Option<Option<R>>) -> Result<Self, bool>;
}

impl<T> Slot<T> for T {
    const REQUIRED: bool = true;
    fn take(raw: Option<Option<T>>) -> Result<T, bool> {
        match raw {
            Some(Some(v)) => Ok(v),
            Some(None) => Err(true),
            None => Err(false),
        }
    }
}

impl<T> Slot<T> for Option<T> {
    const REQUIRED: bool = false;
    fn take(raw: Option<Option<T>>) -> Result<Option<T>, bool> {
        Ok(raw.flatten())
    }
}

/// For `#[serde(default, deserialize_with = "present")]`: a field absent is
/// `None`, `null` is `Some(None)`, a value is `Some(Some(v))`.
pub fn present<'de, D: serde::Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<Option<T>>, D::Error> {
    Option::<T>::deserialize(d).map(Some)
}

/// Whether a shape requires the field that `field` reads off the union's
/// parsed fields `U`, as the shape holds it (`S`: `T` or `Option<T>`).
pub fn required<U, R, S: Slot<R>>(_field: fn(&U) -> &Option<Option<R>>) -> bool {
    S::REQUIRED
}

/// Gives a shape's `when` test its argument type.
pub fn when<R>(test: impl Fn(&R) -> bool) -> impl Fn(&R) -> bool {
    test
}

/// A shape written as its fields, optional ones marked: `{mass, damping?}`.
pub fn form(fields: &[(&str, bool)]) -> String {
    let mut out = String::from("{");
    for (i, (name, required)) in fields.iter().enumerate() {
        let sep = if i == 0 { "" } else { ", " };
        let mark = if *required { "" } else { "?" };
        let _ = write!(out, "{sep}{name}{mark}");
    }
    out.push('}');
    out
}

/// The accepted shapes, for a message: `{a} or {b}`.
pub fn accepted(forms: &[String]) -> String {
    forms.join(" or ")
}

/// A required field is missing (its pointer is the field's).
pub fn missing<E: serde::de::Error>(field: &str, forms: &[String]) -> E {
    E::custom(format_args!(
        "missing field `{field}` (accepted: {})",
        accepted(forms)
    ))
}

/// A required field is `null`.
pub fn null<E: serde::de::Error>(field: &str) -> E {
    E::custom(format_args!("field `{field}` must not be null"))
}

/// A field of another shape is given.
pub fn foreign<E: serde::de::Error>(field: &str, form: &str, forms: &[String]) -> E {
    E::custom(format_args!(
        "field `{field}` is not part of {form} (accepted: {})",
        accepted(forms)
    ))
}

/// `kind` names no shape.
pub fn unknown_kind<E: serde::de::Error>(kinds: &[&str]) -> E {
    E::custom(format_args!(
        "field `kind` must be one of {}",
        kinds
            .iter()
            .map(|k| format!("\"{k}\""))
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

/// Declares a union of shapes; see the module doc. The syntax:
///
/// ```text
/// one_of! {
///     /// The union's description.
///     pub enum Union as "SchemaName" from UnionFields {
///         fields { a: A, b: B, c: C }
///         /// The first shape.
///         First(FirstShape) given(a) { /// doc
///             a: A, b: Option<B> }
///         /// The second shape.
///         Second(SecondShape) when (|f| f.c == Some(Some(C::X))) { c: C }
///         /// The fallback shape.
///         Third(ThirdShape) { b: B }
///     }
/// }
/// ```
///
/// With `kind`-tagged shapes, each shape names its tag type (from
/// [`crate::api::common::tag!`]) instead of a `when` test:
/// `Force(ForceExcitation) kind ForceTag { … }`.
macro_rules! one_of {
    (
        $(#[doc = $doc:expr])*
        pub enum $name:ident $(as $schema:literal)? from $raw:ident {
            fields { $($f:ident : $ft:ty),* $(,)? }
            $(
                $(#[doc = $vdoc:expr])*
                $variant:ident($vs:ident)
                $(when $pred:tt)?
                $(given($($key:ident),+))?
                $(kind $tag:ident)?
                {
                    $( $(#[$fm:meta])* $vf:ident : $vt:ty ),* $(,)?
                }
            )*
        }
    ) => {
        /// The fields of every shape, as parsed before a shape is chosen
        /// (absent: `None`, `null`: `Some(None)`).
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $raw {
            $(
                #[serde(default, deserialize_with = "crate::api::shapes::present")]
                pub $f: Option<Option<$ft>>,
            )*
        }

        impl $raw {
            /// The names of the fields given (`null` included).
            fn given(&self) -> impl Iterator<Item = &'static str> {
                [$((stringify!($f), self.$f.is_some())),*]
                    .into_iter()
                    .filter_map(|(name, given)| given.then_some(name))
            }
        }

        $(
            $(#[doc = $vdoc])*
            #[derive(Debug, Clone, serde::Deserialize, utoipa::ToSchema)]
            #[serde(deny_unknown_fields)]
            pub struct $vs {
                $(pub kind: $tag,)?
                $( $(#[$fm])* pub $vf: $vt, )*
            }

            impl $vs {
                /// This shape's fields, each with whether it is required.
                fn fields() -> Vec<(&'static str, bool)> {
                    vec![
                        $(($crate::api::shapes::one_of!(@kind $tag), true),)?
                        $((
                            stringify!($vf),
                            $crate::api::shapes::required::<$raw, _, $vt>(|r| &r.$vf),
                        ),)*
                    ]
                }

                /// Takes this shape from the parsed fields.
                fn from_fields<E: serde::de::Error>(raw: $raw, forms: fn() -> Vec<String>) -> Result<Self, E> {
                    let fields = Self::fields();
                    for field in raw.given() {
                        if !fields.iter().any(|f| f.0 == field) {
                            let form = $crate::api::shapes::form(&fields);
                            return Err($crate::api::shapes::foreign(field, &form, &forms()));
                        }
                    }
                    Ok(Self {
                        $(kind: $tag::Tag,)?
                        $(
                            $vf: $crate::api::shapes::Slot::take(raw.$vf).map_err(|null| {
                                if null {
                                    $crate::api::shapes::null(stringify!($vf))
                                } else {
                                    $crate::api::shapes::missing(stringify!($vf), &forms())
                                }
                            })?,
                        )*
                    })
                }
            }
        )*

        $(#[doc = $doc])*
        #[derive(Debug, Clone)]
        pub enum $name {
            $( $(#[doc = $vdoc])* $variant($vs), )*
        }

        impl<'de> serde::Deserialize<'de> for $name {
            #[allow(unreachable_code)]
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let raw = <$raw as serde::Deserialize>::deserialize(d)?;
                // the accepted shapes, written out only for a message
                let forms: fn() -> Vec<String> =
                    || vec![$($crate::api::shapes::form(&$vs::fields())),*];
                $($(
                    if $crate::api::shapes::when::<$raw> $pred (&raw) {
                        return $vs::from_fields(raw, forms).map($name::$variant);
                    }
                )?)*
                $($(
                    if [$(matches!(raw.$key, Some(Some(_)))),+].contains(&true) {
                        return $vs::from_fields(raw, forms).map($name::$variant);
                    }
                )?)*
                $($(
                    if raw.kind.as_ref().and_then(|k| k.as_deref()) == Some($tag::VALUE) {
                        return $vs::from_fields(raw, forms).map($name::$variant);
                    }
                )?)*
                $(
                    $crate::api::shapes::one_of!(@fallback [$($pred)? $($($key)+)? $($tag)?] {
                        return $vs::from_fields(raw, forms).map($name::$variant);
                    });
                )*
                $crate::api::shapes::one_of!(@none raw forms [$($($tag)?)*])
            }
        }

        impl utoipa::PartialSchema for $name {
            fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
                let mapping: Vec<(&str, String)> = vec![
                    $($(($tag::VALUE, format!("#/components/schemas/{}", <$vs as utoipa::ToSchema>::name())),)?)*
                ];
                let discriminator = (!mapping.is_empty()).then(|| {
                    utoipa::openapi::schema::Discriminator::with_mapping("kind", mapping)
                });
                let doc: &[&str] = &[$($doc),*];
                let description = doc.iter().map(|l| l.trim()).collect::<Vec<_>>().join("\n");
                utoipa::openapi::schema::OneOfBuilder::new()
                    $(.item(utoipa::openapi::schema::Ref::from_schema_name(<$vs as utoipa::ToSchema>::name())))*
                    .description(Some(description))
                    .discriminator(discriminator)
                    .into()
            }
        }

        impl utoipa::ToSchema for $name {
            fn name() -> std::borrow::Cow<'static, str> {
                let names: &[&'static str] = &[$($schema,)? stringify!($name)];
                std::borrow::Cow::Borrowed(names[0])
            }

            fn schemas(
                out: &mut Vec<(String, utoipa::openapi::RefOr<utoipa::openapi::schema::Schema>)>,
            ) {
                $(
                    out.push((<$vs as utoipa::ToSchema>::name().into_owned(), <$vs as utoipa::PartialSchema>::schema()));
                    <$vs as utoipa::ToSchema>::schemas(out);
                )*
            }
        }
    };
    (@kind $tag:ident) => { "kind" };
    (@fallback [] { $($code:tt)* }) => { $($code)* };
    (@fallback [$($test:tt)+] { $($code:tt)* }) => {};
    (@none $raw:ident $forms:ident []) => {
        Err(serde::de::Error::custom(format_args!(
            "matches none of the accepted shapes: {}",
            $crate::api::shapes::accepted(&$forms())
        )))
    };
    (@none $raw:ident $forms:ident [$($tag:ident)+]) => {{
        let kinds: &[&str] = &[$($tag::VALUE),+];
        Err(match &$raw.kind {
            None => $crate::api::shapes::missing("kind", &$forms()),
            Some(_) => $crate::api::shapes::unknown_kind(kinds),
        })
    }};
}
pub(crate) use one_of;
