//! Field access on parsed JSON with errors that name the file, the line and the field.

use std::path::Path;

use ardet_core::Category;
use serde_json::Value;

use crate::error::{Result, SessionError};

/// Field access with errors naming the file, line and field.
pub(crate) struct Ctx<'a> {
    pub(crate) path: &'a Path,
    pub(crate) line: usize,
}

impl Ctx<'_> {
    pub(crate) fn err(&self, field: &str, reason: String) -> SessionError {
        SessionError::Format {
            path: self.path.to_path_buf(),
            line: self.line,
            field: field.to_owned(),
            reason,
        }
    }

    fn join(prefix: &str, name: &str) -> String {
        if prefix.is_empty() {
            name.to_owned()
        } else {
            format!("{prefix}.{name}")
        }
    }

    pub(crate) fn get<'v>(&self, v: &'v Value, prefix: &str, name: &str) -> Result<&'v Value> {
        v.get(name)
            .ok_or_else(|| self.err(&Self::join(prefix, name), "missing field".into()))
    }

    pub(crate) fn f64(&self, v: &Value, field: &str) -> Result<f64> {
        let x = v
            .as_f64()
            .ok_or_else(|| self.err(field, format!("expected a number, found {}", kind(v))))?;
        if !x.is_finite() {
            return Err(self.err(field, format!("not finite ({x})")));
        }
        Ok(x)
    }

    pub(crate) fn u64(&self, v: &Value, field: &str) -> Result<u64> {
        v.as_u64().ok_or_else(|| {
            self.err(
                field,
                format!("expected a non-negative integer, found {}", kind(v)),
            )
        })
    }

    /// A non-negative integer that must fit in 32 bits (no wrapping `as` cast: issue 16 found
    /// a `category_id` of 2³² + 62 read as 62).
    pub(crate) fn u32(&self, v: &Value, field: &str) -> Result<u32> {
        let x = self.u64(v, field)?;
        u32::try_from(x).map_err(|_| self.err(field, format!("{x} does not fit in 32 bits")))
    }

    pub(crate) fn str<'v>(&self, v: &'v Value, field: &str) -> Result<&'v str> {
        v.as_str()
            .ok_or_else(|| self.err(field, format!("expected a string, found {}", kind(v))))
    }

    pub(crate) fn vec_n<const N: usize>(&self, v: &Value, field: &str) -> Result<[f64; N]> {
        let arr = v.as_array().ok_or_else(|| {
            self.err(
                field,
                format!("expected an array of {N} numbers, found {}", kind(v)),
            )
        })?;
        if arr.len() != N {
            return Err(self.err(field, format!("expected {N} numbers, found {}", arr.len())));
        }
        let mut out = [0.0; N];
        for (i, x) in arr.iter().enumerate() {
            out[i] = self.f64(x, &format!("{field}[{i}]"))?;
        }
        Ok(out)
    }

    pub(crate) fn category(&self, v: &Value, field: &str) -> Result<Category> {
        match v {
            Value::String(s) => s
                .parse::<Category>()
                .map_err(|e| self.err(field, e.to_string())),
            Value::Number(_) => {
                let id = self.u32(v, field)?;
                Category::try_from_coco_id(id).map_err(|e| self.err(field, e.to_string()))
            }
            _ => Err(self.err(
                field,
                format!("expected a category name or id, found {}", kind(v)),
            )),
        }
    }
}

pub(crate) fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// The field path and the reason of a serde error, as [`crate::SessionError::Format`] names
/// them: `detections[0].bbox` and `invalid length 3, …`; a missing field is named itself
/// (`detections[0].p`, "missing"), and the document root is the empty field.
pub(crate) fn serde_field(e: &serde_path_to_error::Error<serde_json::Error>) -> (String, String) {
    let path = e.path().to_string();
    let path = if path == "." { String::new() } else { path };
    let message = e.inner().to_string();
    let message = match message.find(" at line ") {
        Some(i) => message[..i].to_owned(),
        None => message,
    };
    if let Some(name) = message
        .strip_prefix("missing field `")
        .and_then(|m| m.strip_suffix('`'))
    {
        let field = if path.is_empty() {
            name.to_owned()
        } else {
            format!("{path}.{name}")
        };
        return (field, "missing".to_owned());
    }
    (path, message)
}
