//! The one error type of the HTTP layer, sent as RFC 9457 `application/problem+json` with a
//! stable `type` per kind and, for the client's faults, the field at fault.

use crate::sensors::SensorError;
use crate::slam::SlamError;
use crate::store::StoreError;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Prefix of every problem `type` URI; the slug after it never changes meaning.
pub const PROBLEM_BASE: &str = "https://dikslam.dev/problems/";

/// A problem report as sent on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Problem {
    /// Stable URI of the kind of problem, e.g. `https://dikslam.dev/problems/invalid-field`.
    #[serde(rename = "type")]
    pub type_uri: String,
    pub title: String,
    pub status: u16,
    pub detail: String,
    /// The request field at fault, as a dotted path (`odometry.x`, `rgb`, `config.sensors.camera`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
}

/// Why a request was refused. Each variant documents its status.
#[derive(Debug, Clone, PartialEq)]
pub enum ApiError {
    /// 400: the body is not well-formed (multipart syntax, JSON syntax, missing part).
    Malformed { field: String, detail: String },
    /// 422: a value is well-formed but invalid (NaN, wrong image size, 8-bit depth...).
    InvalidField { field: String, detail: String },
    /// 422: the session configuration cannot run.
    InvalidConfig { field: String, detail: String },
    /// 404: no session with this id.
    SessionNotFound(String),
    /// 404: no reference map with this id.
    MapNotFound(String),
    /// 409: a frame older than the session's last one.
    StampOutOfOrder { got: f64, last: f64 },
    /// 409: the session is closed or was interrupted by a restart.
    SessionNotLive(String),
    /// 413: the body is over the configured limit.
    PayloadTooLarge { limit_bytes: usize },
    /// 429: the session's queue is full (or too many sessions); retry after the given seconds.
    Busy { detail: String, retry_after_s: u32 },
    /// 404: the engine has nothing to show yet (no map before the first scan).
    NotAvailable(String),
    /// 503: the store or the engine failed; details are logged, not sent.
    Internal(String),
    /// 422: no plan can be made (`no-path`, `start-blocked`, `goal-blocked`, `outside-map`).
    Nav {
        slug: &'static str,
        detail: String,
        field: Option<String>,
    },
    /// 404: the session has no plan (none was set with `POST .../plan`).
    NoPlan(String),
}

impl ApiError {
    pub fn malformed(field: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::Malformed {
            field: field.into(),
            detail: detail.into(),
        }
    }

    pub fn invalid(field: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::InvalidField {
            field: field.into(),
            detail: detail.into(),
        }
    }

    /// The HTTP status of this error.
    pub fn status(&self) -> StatusCode {
        match self {
            Self::Malformed { .. } => StatusCode::BAD_REQUEST,
            Self::InvalidField { .. } | Self::InvalidConfig { .. } => {
                StatusCode::UNPROCESSABLE_ENTITY
            }
            Self::SessionNotFound(_) | Self::MapNotFound(_) | Self::NotAvailable(_) => {
                StatusCode::NOT_FOUND
            }
            Self::StampOutOfOrder { .. } | Self::SessionNotLive(_) => StatusCode::CONFLICT,
            Self::PayloadTooLarge { .. } => StatusCode::PAYLOAD_TOO_LARGE,
            Self::Busy { .. } => StatusCode::TOO_MANY_REQUESTS,
            Self::Internal(_) => StatusCode::SERVICE_UNAVAILABLE,
            Self::Nav { .. } => StatusCode::UNPROCESSABLE_ENTITY,
            Self::NoPlan(_) => StatusCode::NOT_FOUND,
        }
    }

    /// The stable slug of the problem type.
    pub fn slug(&self) -> &'static str {
        match self {
            Self::Malformed { .. } => "malformed-request",
            Self::InvalidField { .. } => "invalid-field",
            Self::InvalidConfig { .. } => "invalid-session-config",
            Self::SessionNotFound(_) => "session-not-found",
            Self::MapNotFound(_) => "map-not-found",
            Self::StampOutOfOrder { .. } => "stamp-out-of-order",
            Self::SessionNotLive(_) => "session-not-live",
            Self::PayloadTooLarge { .. } => "payload-too-large",
            Self::Busy { .. } => "busy",
            Self::NotAvailable(_) => "not-available",
            Self::Internal(_) => "internal",
            Self::Nav { slug, .. } => slug,
            Self::NoPlan(_) => "no-plan",
        }
    }

    /// The wire form.
    pub fn problem(&self) -> Problem {
        let (title, detail, field) = match self {
            Self::Malformed { field, detail } => {
                ("Malformed request", detail.clone(), Some(field.clone()))
            }
            Self::InvalidField { field, detail } => {
                ("Invalid value", detail.clone(), Some(field.clone()))
            }
            Self::InvalidConfig { field, detail } => (
                "Invalid session configuration",
                detail.clone(),
                Some(field.clone()),
            ),
            Self::SessionNotFound(id) => (
                "Unknown session",
                format!("no session {id}"),
                Some("session_id".into()),
            ),
            Self::MapNotFound(id) => (
                "Unknown reference map",
                format!("no reference map {id}"),
                Some("map_id".into()),
            ),
            Self::StampOutOfOrder { got, last } => (
                "Frame out of order",
                format!("stamp {got} is before the previous frame's {last}"),
                Some("stamp".into()),
            ),
            Self::SessionNotLive(detail) => ("Session not live", detail.clone(), None),
            Self::PayloadTooLarge { limit_bytes } => (
                "Payload too large",
                format!("the body is over the limit of {limit_bytes} bytes"),
                None,
            ),
            Self::Busy { detail, .. } => ("Busy", detail.clone(), None),
            Self::NotAvailable(detail) => ("Not available", detail.clone(), None),
            Self::Internal(_) => (
                "Service unavailable",
                "the server could not complete the request; it has been logged".into(),
                None,
            ),
            Self::Nav { detail, field, .. } => ("No plan possible", detail.clone(), field.clone()),
            Self::NoPlan(detail) => ("No plan", detail.clone(), None),
        };
        Problem {
            type_uri: format!("{PROBLEM_BASE}{}", self.slug()),
            title: title.into(),
            status: self.status().as_u16(),
            detail,
            field,
        }
    }
}

impl std::fmt::Display for ApiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = self.problem();
        write!(f, "{} ({}): {}", p.title, p.status, p.detail)
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if let Self::Internal(reason) = &self {
            tracing::error!(%reason, "internal error");
        }
        metrics::counter!("dikslam_refusals_total", "type" => self.slug()).increment(1);
        let body = serde_json::to_vec(&self.problem()).unwrap_or_default();
        let mut resp = (self.status(), body).into_response();
        let headers = resp.headers_mut();
        headers.insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/problem+json"),
        );
        if let Self::Busy { retry_after_s, .. } = self {
            headers.insert(header::RETRY_AFTER, HeaderValue::from(retry_after_s));
        }
        resp
    }
}

impl From<SensorError> for ApiError {
    fn from(e: SensorError) -> Self {
        let field = e.field().to_owned();
        match e {
            SensorError::Invalid { .. } | SensorError::Decode { .. } => Self::InvalidField {
                field,
                detail: e.to_string(),
            },
        }
    }
}

impl From<SlamError> for ApiError {
    fn from(e: SlamError) -> Self {
        match e {
            SlamError::Sensor(s) => s.into(),
            SlamError::StampBackwards { got, last } => Self::StampOutOfOrder { got, last },
            SlamError::Config(c) => Self::InvalidConfig {
                field: format!("config.{}", c.field),
                detail: c.to_string(),
            },
            other => Self::Internal(other.to_string()),
        }
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        Self::Internal(e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn busy_carries_retry_after_and_a_stable_type() {
        let resp = ApiError::Busy {
            detail: "queue full".into(),
            retry_after_s: 2,
        }
        .into_response();
        assert_eq!(resp.status(), StatusCode::TOO_MANY_REQUESTS);
        assert_eq!(resp.headers()[header::RETRY_AFTER], "2");
        assert_eq!(
            resp.headers()[header::CONTENT_TYPE],
            "application/problem+json"
        );
    }

    #[test]
    fn sensor_errors_keep_their_field() {
        let e: ApiError = SensorError::invalid("odometry.x", "must be finite").into();
        let p = e.problem();
        assert_eq!(p.status, 422);
        assert_eq!(p.field.as_deref(), Some("odometry.x"));
        assert_eq!(p.type_uri, "https://dikslam.dev/problems/invalid-field");
    }
}
