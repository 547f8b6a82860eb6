//! A serde `Deserializer` over a parsed `toml::Value` that knows where it is, so that every schema
//! error (unknown key, wrong type, missing key, bad enum value) names its key path, e.g.
//! `objects.0.size`. toml's own value deserializer reports no path, and the scene must be
//! deserialised from a `Value` because `--set` overrides are applied to the value first.

use std::fmt;

use serde::de::{self, DeserializeSeed, Expected, Unexpected, Visitor};
use serde::Deserialize;
use toml::Value;

pub(crate) use crate::config::join;

/// A schema error with the key path where it happened.
#[derive(Debug)]
pub(crate) struct DeError {
    pub path: Option<String>,
    pub message: String,
    /// A missing key is reported by the enclosing table; this is the key's name to append.
    missing: Option<&'static str>,
}

impl DeError {
    fn new(message: String) -> Self {
        DeError {
            path: None,
            message,
            missing: None,
        }
    }

    /// Attaches the path of the innermost node that saw the error (outer nodes keep it).
    fn at(mut self, path: &str) -> Self {
        if self.path.is_none() {
            self.path = Some(match self.missing.take() {
                Some(field) => join(path, field),
                None => path.to_string(),
            });
        }
        self
    }
}

impl fmt::Display for DeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for DeError {}

impl de::Error for DeError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        DeError::new(msg.to_string())
    }

    fn invalid_type(unexp: Unexpected, exp: &dyn Expected) -> Self {
        DeError::new(format!("expected {exp}, got {unexp}"))
    }

    fn invalid_value(unexp: Unexpected, exp: &dyn Expected) -> Self {
        DeError::new(format!("expected {exp}, got {unexp}"))
    }

    fn invalid_length(len: usize, exp: &dyn Expected) -> Self {
        DeError::new(format!("expected {exp}, got {len} values"))
    }

    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        DeError::new(format!(
            "expected one of {}, got \"{variant}\"",
            quoted_list(expected)
        ))
    }

    fn unknown_field(_field: &str, expected: &'static [&'static str]) -> Self {
        DeError::new(format!(
            "unknown key (expected one of {})",
            expected.join(", ")
        ))
    }

    fn missing_field(field: &'static str) -> Self {
        DeError {
            path: None,
            message: "missing required key".to_string(),
            missing: Some(field),
        }
    }

    fn duplicate_field(_field: &'static str) -> Self {
        DeError::new("duplicate key".to_string())
    }
}

fn quoted_list(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What a value is, for "expected X, got Y" messages.
pub(crate) fn describe(value: &Value) -> String {
    match value {
        Value::String(s) => format!("string {s:?}"),
        Value::Integer(i) => format!("integer {i}"),
        Value::Float(x) => format!("number {x}"),
        Value::Boolean(b) => format!("boolean {b}"),
        Value::Datetime(d) => format!("datetime {d}"),
        Value::Array(a) => format!("an array of {} values", a.len()),
        Value::Table(_) => "a table".to_string(),
    }
}

/// Deserialises `value`, whose own key path is `path` ("" for the document root).
pub(crate) fn from_value<'de, T: Deserialize<'de>>(
    value: &'de Value,
    path: &str,
) -> Result<T, DeError> {
    T::deserialize(ValueDe {
        value,
        path: path.to_string(),
    })
}

struct ValueDe<'de> {
    value: &'de Value,
    path: String,
}

impl<'de> ValueDe<'de> {
    fn expected(&self, what: &str) -> DeError {
        DeError::new(format!("expected {what}, got {}", describe(self.value))).at(&self.path)
    }
}

impl<'de> de::Deserializer<'de> for ValueDe<'de> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        let path = self.path;
        match self.value {
            Value::String(s) => visitor.visit_borrowed_str(s),
            Value::Integer(i) => visitor.visit_i64(*i),
            Value::Float(x) => visitor.visit_f64(*x),
            Value::Boolean(b) => visitor.visit_bool(*b),
            Value::Datetime(d) => visitor.visit_string(d.to_string()),
            Value::Array(items) => visitor.visit_seq(SeqDe::new(items, &path)),
            Value::Table(table) => visitor.visit_map(MapDe::new(table, &path)),
        }
        .map_err(|e| e.at(&path))
    }

    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self.value {
            // TOML integers are numbers too: `kp = [50, 50]` means 50.0.
            Value::Integer(i) => visitor.visit_f64(*i as f64),
            Value::Float(x) => visitor.visit_f64(*x),
            _ => Err(self.expected("a number")),
        }
        .map_err(|e| e.at(&self.path))
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        self.deserialize_f64(visitor)
    }

    fn deserialize_bool<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self.value {
            Value::Boolean(b) => visitor
                .visit_bool(*b)
                .map_err(|e: DeError| e.at(&self.path)),
            _ => Err(self.expected("true or false")),
        }
    }

    fn deserialize_str<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self.value {
            Value::String(s) => visitor
                .visit_borrowed_str(s)
                .map_err(|e: DeError| e.at(&self.path)),
            _ => Err(self.expected("a string")),
        }
    }

    fn deserialize_string<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        self.deserialize_str(visitor)
    }

    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self.value {
            Value::Array(items) => visitor
                .visit_seq(SeqDe::new(items, &self.path))
                .map_err(|e| e.at(&self.path)),
            _ => Err(self.expected("an array")),
        }
    }

    fn deserialize_tuple<V: Visitor<'de>>(
        self,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, DeError> {
        match self.value {
            Value::Array(items) if items.len() == len => visitor
                .visit_seq(SeqDe::new(items, &self.path))
                .map_err(|e| e.at(&self.path)),
            Value::Array(items) => Err(DeError::new(format!(
                "expected {len} values, got {}",
                items.len()
            ))
            .at(&self.path)),
            _ => Err(self.expected(&format!("an array of {len} values"))),
        }
    }

    fn deserialize_map<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self.value {
            Value::Table(table) => visitor
                .visit_map(MapDe::new(table, &self.path))
                .map_err(|e| e.at(&self.path)),
            _ => Err(self.expected("a table")),
        }
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, DeError> {
        self.deserialize_map(visitor)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, DeError> {
        // Only unit variants written as strings (`kind = "rapier"`) occur in scenes.
        match self.value {
            Value::String(s) => {
                let access = de::value::BorrowedStrDeserializer::<'de, DeError>::new(s);
                visitor.visit_enum(access).map_err(|e| e.at(&self.path))
            }
            _ => Err(self.expected("a string")),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        visitor.visit_some(self)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, DeError> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        visitor.visit_unit()
    }

    serde::forward_to_deserialize_any! {
        i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 char bytes byte_buf unit unit_struct
        tuple_struct identifier
    }
}

struct SeqDe<'de> {
    items: std::iter::Enumerate<std::slice::Iter<'de, Value>>,
    remaining: usize,
    path: String,
}

impl<'de> SeqDe<'de> {
    fn new(items: &'de [Value], path: &str) -> Self {
        SeqDe {
            items: items.iter().enumerate(),
            remaining: items.len(),
            path: path.to_string(),
        }
    }
}

impl<'de> de::SeqAccess<'de> for SeqDe<'de> {
    type Error = DeError;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, DeError> {
        match self.items.next() {
            Some((index, value)) => {
                self.remaining -= 1;
                seed.deserialize(ValueDe {
                    value,
                    path: join(&self.path, &index.to_string()),
                })
                .map(Some)
            }
            None => Ok(None),
        }
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.remaining)
    }
}

struct MapDe<'de> {
    entries: toml::map::Iter<'de, String, Value>,
    current: Option<(&'de String, &'de Value)>,
    path: String,
}

impl<'de> MapDe<'de> {
    fn new(table: &'de toml::Table, path: &str) -> Self {
        MapDe {
            entries: table.iter(),
            current: None,
            path: path.to_string(),
        }
    }
}

impl<'de> de::MapAccess<'de> for MapDe<'de> {
    type Error = DeError;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, DeError> {
        match self.entries.next() {
            Some((key, value)) => {
                self.current = Some((key, value));
                let key_de = de::value::BorrowedStrDeserializer::<'de, DeError>::new(key);
                seed.deserialize(key_de)
                    .map(Some)
                    .map_err(|e| e.at(&join(&self.path, key)))
            }
            None => Ok(None),
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, DeError> {
        match self.current.take() {
            Some((key, value)) => seed.deserialize(ValueDe {
                value,
                path: join(&self.path, key),
            }),
            None => Err(DeError::new(
                "internal: value requested before its key".to_string(),
            )),
        }
    }
}
