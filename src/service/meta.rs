//! The JSON `meta` part of a frame upload (and the body of an odometry-only post): stamp,
//! optional odometry and optional scan, read field by field so every error names its field.

use super::error::ApiError;
use crate::sensors::{Odometry, Scan};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::borrow::Cow;
use utoipa::ToSchema;

/// What a frame's `meta` part holds (the schema clients see).
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct FrameMeta {
    /// Seconds on the robot's clock; must not go backwards within a session.
    pub stamp: f64,
    /// Cumulative odometry pose in the robot's odometry frame.
    pub odometry: Option<OdometryMeta>,
    /// A 2-D lidar scan, laid out as the session's lidar config says.
    pub scan: Option<ScanMeta>,
}

/// Odometry pose: metres and radians.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
pub struct OdometryMeta {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

/// A scan as sent: one range per bearing from `angle_min_rad` to `angle_max_rad` inclusive.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ScanMeta {
    pub angle_min_rad: f64,
    pub angle_max_rad: f64,
    pub angle_increment_rad: f64,
    pub range_min_m: f32,
    pub range_max_m: f32,
    pub ranges_m: Vec<f32>,
}

/// The validated content of a `meta` part.
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedMeta {
    pub stamp: f64,
    pub odometry: Option<Odometry>,
    pub scan: Option<Scan>,
}

/// Parses and validates `meta` JSON. Bare `NaN`/`Infinity` (as Python's `json` writes them) are
/// read as numbers so that they are refused by validation with their field named.
pub fn parse_meta(part: &str, bytes: &[u8]) -> Result<ParsedMeta, ApiError> {
    let text =
        std::str::from_utf8(bytes).map_err(|_| ApiError::malformed(part, "is not UTF-8 text"))?;
    let value: Value = serde_json::from_str(&quote_non_finite(text))
        .map_err(|e| ApiError::malformed(part, format!("is not valid JSON: {e}")))?;
    let obj = value
        .as_object()
        .ok_or_else(|| ApiError::malformed(part, "must be a JSON object"))?;
    for key in obj.keys() {
        if !matches!(key.as_str(), "stamp" | "odometry" | "scan") {
            return Err(ApiError::invalid(
                key.clone(),
                format!("unknown field {key:?} (expected stamp, odometry, scan)"),
            ));
        }
    }
    let stamp = number(obj.get("stamp"), "stamp")?
        .ok_or_else(|| ApiError::invalid("stamp", "is required"))?;
    let odometry = match obj.get("odometry") {
        None | Some(Value::Null) => None,
        Some(v) => {
            let x = required(v, "odometry", "x")?;
            let y = required(v, "odometry", "y")?;
            let theta = required(v, "odometry", "theta")?;
            Some(Odometry::new(x, y, theta)?)
        }
    };
    let scan = match obj.get("scan") {
        None | Some(Value::Null) => None,
        Some(v) => Some(parse_scan(v)?),
    };
    if !stamp.is_finite() {
        return Err(ApiError::invalid(
            "stamp",
            format!("must be a finite number, got {stamp}"),
        ));
    }
    Ok(ParsedMeta {
        stamp,
        odometry,
        scan,
    })
}

fn parse_scan(v: &Value) -> Result<Scan, ApiError> {
    let ranges = v
        .get("ranges_m")
        .and_then(Value::as_array)
        .ok_or_else(|| ApiError::invalid("scan.ranges_m", "is required: an array of numbers"))?;
    let ranges: Vec<f32> = ranges
        .iter()
        .enumerate()
        .map(|(i, r)| {
            number(Some(r), &format!("scan.ranges_m[{i}]"))?
                .map(|x| x as f32)
                .ok_or_else(|| ApiError::invalid(format!("scan.ranges_m[{i}]"), "is null"))
        })
        .collect::<Result<_, _>>()?;
    Ok(Scan::new(
        required(v, "scan", "angle_min_rad")?,
        required(v, "scan", "angle_max_rad")?,
        required(v, "scan", "angle_increment_rad")?,
        required(v, "scan", "range_min_m")? as f32,
        required(v, "scan", "range_max_m")? as f32,
        &ranges,
    )?)
}

fn required(obj: &Value, parent: &str, key: &str) -> Result<f64, ApiError> {
    let field = format!("{parent}.{key}");
    if !obj.is_object() {
        return Err(ApiError::invalid(parent, "must be an object"));
    }
    number(obj.get(key), &field)?.ok_or_else(|| ApiError::invalid(field, "is required"))
}

/// A JSON number, or one of the strings `NaN`, `Infinity`, `-Infinity`; `None` if absent.
pub(crate) fn number(v: Option<&Value>, field: &str) -> Result<Option<f64>, ApiError> {
    match v {
        None | Some(Value::Null) => Ok(None),
        Some(Value::Number(n)) => n
            .as_f64()
            .map(Some)
            .ok_or_else(|| ApiError::invalid(field, "is not representable as a number")),
        Some(Value::String(s)) => match s.as_str() {
            "NaN" => Ok(Some(f64::NAN)),
            "Infinity" => Ok(Some(f64::INFINITY)),
            "-Infinity" => Ok(Some(f64::NEG_INFINITY)),
            _ => Err(ApiError::invalid(
                field,
                format!("must be a number, got {s:?}"),
            )),
        },
        Some(other) => Err(ApiError::invalid(
            field,
            format!("must be a number, got {other}"),
        )),
    }
}

/// Wraps bare `NaN`, `Infinity` and `-Infinity` tokens outside strings in quotes.
pub(crate) fn quote_non_finite(text: &str) -> Cow<'_, str> {
    if !text.contains("NaN") && !text.contains("Infinity") {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    let mut in_string = false;
    let mut escaped = false;
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if in_string {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
            rest = &rest[c.len_utf8()..];
            continue;
        }
        if c == '"' {
            in_string = true;
        }
        let token = ["-Infinity", "Infinity", "NaN"]
            .into_iter()
            .find(|t| rest.starts_with(t));
        if let Some(t) = token {
            out.push('"');
            out.push_str(t);
            out.push('"');
            rest = &rest[t.len()..];
        } else {
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(e: ApiError) -> String {
        e.problem().field.unwrap_or_default()
    }

    #[test]
    fn a_full_meta_parses() {
        let m = parse_meta(
            "meta",
            br#"{"stamp": 1.5, "odometry": {"x": 1, "y": 2, "theta": 0.5},
                 "scan": {"angle_min_rad": -0.1, "angle_max_rad": 0.1, "angle_increment_rad": 0.1,
                          "range_min_m": 0.1, "range_max_m": 10, "ranges_m": [1, 2, 30]}}"#,
        )
        .unwrap();
        assert_eq!(m.stamp, 1.5);
        assert_eq!(m.odometry.unwrap().pose.y, 2.0);
        assert_eq!(m.scan.unwrap().ranges_m, vec![Some(1.0), Some(2.0), None]);
    }

    #[test]
    fn python_nan_is_refused_with_its_field() {
        let e = parse_meta(
            "meta",
            br#"{"stamp": 1, "odometry": {"x": NaN, "y": 0, "theta": 0}}"#,
        )
        .unwrap_err();
        assert_eq!(e.status().as_u16(), 422);
        assert_eq!(field_of(e), "odometry.x");
        let e = parse_meta("meta", br#"{"stamp": -Infinity}"#).unwrap_err();
        assert_eq!(field_of(e), "stamp");
    }

    #[test]
    fn strings_that_mention_nan_are_left_alone() {
        assert_eq!(
            quote_non_finite(r#"{"a": "NaN \" Infinity", "b": NaN}"#),
            r#"{"a": "NaN \" Infinity", "b": "NaN"}"#
        );
    }

    #[test]
    fn syntax_errors_missing_and_unknown_fields_are_told_apart() {
        let e = parse_meta("meta", b"{stamp: 1").unwrap_err();
        assert_eq!(e.status().as_u16(), 400);
        assert_eq!(field_of(parse_meta("meta", b"{}").unwrap_err()), "stamp");
        assert_eq!(
            field_of(parse_meta("meta", br#"{"stamp": 1, "odom": {}}"#).unwrap_err()),
            "odom"
        );
        assert_eq!(
            field_of(
                parse_meta("meta", br#"{"stamp": 1, "odometry": {"x": 1, "y": 2}}"#).unwrap_err()
            ),
            "odometry.theta"
        );
    }
}
