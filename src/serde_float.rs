//! A float field that may be infinite (an unbounded step, range or lag), through serde.
//!
//! JSON has no infinity: serde_json writes `null` for it and then refuses to read `null` back
//! as a float. Human-readable formats therefore get `"inf"`, `"-inf"` or `"NaN"` as a string
//! for a non-finite value (and accept plain numbers as before); binary formats such as
//! postcard carry the IEEE bits unchanged. Used with `#[serde(with = "crate::serde_float")]`.

use serde::de::{self, Visitor};
use serde::{Deserializer, Serializer};

/// Writes `value`: a string for a non-finite value in a human-readable format, else a float.
pub(crate) fn serialize<S: Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    if serializer.is_human_readable() && !value.is_finite() {
        let text = if value.is_nan() {
            "NaN"
        } else if *value > 0.0 {
            "inf"
        } else {
            "-inf"
        };
        serializer.serialize_str(text)
    } else {
        serializer.serialize_f64(*value)
    }
}

/// Reads what [`serialize`] wrote: a number, or in a human-readable format one of the
/// strings `"inf"`, `"-inf"`, `"NaN"`.
pub(crate) fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
    if deserializer.is_human_readable() {
        deserializer.deserialize_any(FloatOrName)
    } else {
        deserializer.deserialize_f64(FloatOrName)
    }
}

/// Accepts any number, or the name of a non-finite float.
struct FloatOrName;

impl Visitor<'_> for FloatOrName {
    type Value = f64;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(r#"a number, or "inf", "-inf" or "NaN""#)
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
        match v {
            "inf" | "+inf" | "infinity" => Ok(f64::INFINITY),
            "-inf" | "-infinity" => Ok(f64::NEG_INFINITY),
            "NaN" | "nan" => Ok(f64::NAN),
            _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
        }
    }
}
