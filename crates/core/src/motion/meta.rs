//! A clip's `meta.json`: parsed into `Meta` (fps, body and joint names, the other fields kept)
//! and written back from the parts.

use std::path::Path;

use serde_json::{Map, Value};

use crate::error::CoreError;

use super::parts::*;

pub(super) struct Meta {
    pub(super) fps: f64,
    pub(super) body_names: Vec<String>,
    pub(super) joint_names: Vec<String>,
    pub(super) extra: Map<String, Value>,
}

/// Parses the bytes of `meta.json`; errors name `path`.
pub(super) fn parse_meta(path: &Path, bytes: &[u8]) -> Result<Meta, CoreError> {
    let value: Value = serde_json::from_slice(bytes)
        .map_err(|e| field_err(path, "(document)", "valid JSON", e.to_string()))?;
    let Value::Object(mut obj) = value else {
        return Err(field_err(
            path,
            "(document)",
            "a JSON object",
            json_kind(&value),
        ));
    };
    let fps = match obj.remove("fps") {
        Some(Value::Number(n)) => n.as_f64().unwrap_or(f64::NAN),
        Some(other) => return Err(field_err(path, "fps", "a number", json_kind(&other))),
        None => {
            return Err(field_err(
                path,
                "fps",
                "a number (frames per second)",
                "no `fps` key",
            ))
        }
    };
    let body_names = string_list(path, "body_names", obj.remove("body_names"))?;
    let joint_names = string_list(path, "joint_names", obj.remove("joint_names"))?;
    Ok(Meta {
        fps,
        body_names,
        joint_names,
        extra: obj,
    })
}

pub(super) fn json_kind(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => format!("the boolean {b}"),
        Value::Number(n) => format!("the number {n}"),
        Value::String(s) => format!("the string {s:?}"),
        Value::Array(a) => format!("an array of {} items", a.len()),
        Value::Object(_) => "an object".into(),
    }
}

pub(super) fn string_list(
    path: &Path,
    field: &str,
    v: Option<Value>,
) -> Result<Vec<String>, CoreError> {
    let items = match v {
        Some(Value::Array(items)) => items,
        Some(other) => {
            return Err(field_err(
                path,
                field,
                "an array of strings",
                json_kind(&other),
            ))
        }
        None => {
            return Err(field_err(
                path,
                field,
                "an array of strings",
                format!("no `{field}` key"),
            ))
        }
    };
    items
        .into_iter()
        .enumerate()
        .map(|(i, item)| match item {
            Value::String(s) => Ok(s),
            other => Err(field_err(
                path,
                &format!("{field}[{i}]"),
                "a string",
                json_kind(&other),
            )),
        })
        .collect()
}

pub(super) fn meta_json(parts: &MotionParts) -> Value {
    let mut obj = parts.extra_meta.clone();
    obj.insert("body_names".into(), Value::from(parts.body_names.clone()));
    obj.insert("joint_names".into(), Value::from(parts.joint_names.clone()));
    obj.insert("fps".into(), Value::from(parts.fps));
    Value::Object(obj)
}
