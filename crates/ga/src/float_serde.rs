//! serde helpers for `f64` fields that may hold NaN or an infinity.
//!
//! JSON has no literal for them (serde_json would write `null` and then refuse
//! to read it back), so non-finite values are written as the strings `"NaN"`,
//! `"inf"` and `"-inf"`; finite values stay plain numbers.

use serde::{Deserialize, Deserializer, Serializer};

/// Writes a finite `f64` as a number and a non-finite one as a string.
pub(crate) fn serialize<S: Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    if value.is_finite() {
        serializer.serialize_f64(*value)
    } else if value.is_nan() {
        serializer.serialize_str("NaN")
    } else if *value > 0.0 {
        serializer.serialize_str("inf")
    } else {
        serializer.serialize_str("-inf")
    }
}

#[derive(Deserialize)]
#[serde(untagged)]
enum NumberOrWord {
    Number(f64),
    Word(String),
}

/// Reads what [`serialize`] wrote.
pub(crate) fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
    match NumberOrWord::deserialize(deserializer)? {
        NumberOrWord::Number(v) => Ok(v),
        NumberOrWord::Word(word) => match word.as_str() {
            "NaN" => Ok(f64::NAN),
            "inf" => Ok(f64::INFINITY),
            "-inf" => Ok(f64::NEG_INFINITY),
            other => Err(serde::de::Error::custom(format!(
                "expected a number, \"NaN\", \"inf\" or \"-inf\", got \"{other}\""
            ))),
        },
    }
}
