//! A JSON body extractor whose refusals are problem+json: 413 over the body limit, 400 for
//! broken syntax, 422 naming the field for well-formed but wrong content.

use super::error::ApiError;
use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::StatusCode;
use serde::de::DeserializeOwned;

/// `T` read from a JSON body.
pub struct JsonBody<T>(pub T);

/// The whole body as bytes, refused with 413 over the limit.
pub struct RawBody(pub Bytes);

impl<S: Send + Sync> FromRequest<S> for RawBody {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let limit = body_limit(&req);
        Bytes::from_request(req, state)
            .await
            .map(RawBody)
            .map_err(|e| {
                if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
                    ApiError::PayloadTooLarge { limit_bytes: limit }
                } else {
                    ApiError::malformed("body", e.body_text())
                }
            })
    }
}

impl<S: Send + Sync, T: DeserializeOwned> FromRequest<S> for JsonBody<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let RawBody(bytes) = RawBody::from_request(req, state).await?;
        let bytes = if bytes.is_empty() {
            Bytes::from_static(b"{}")
        } else {
            bytes
        };
        serde_json::from_slice(&bytes)
            .map(JsonBody)
            .map_err(|e| json_error("", &e))
    }
}

/// The limit in force, recorded by the router as an extension.
fn body_limit(req: &Request) -> usize {
    req.extensions()
        .get::<BodyLimit>()
        .map(|l| l.0)
        .unwrap_or_default()
}

/// The configured body limit, put into each request's extensions so errors can state it.
#[derive(Debug, Clone, Copy)]
pub struct BodyLimit(pub usize);

/// Turns a serde_json error into a 400 (syntax) or a 422 naming the field when serde says it.
pub fn json_error(prefix: &str, e: &serde_json::Error) -> ApiError {
    let msg = e.to_string();
    if e.is_syntax() || e.is_eof() {
        let field = if prefix.is_empty() { "body" } else { prefix };
        return ApiError::malformed(field, format!("is not valid JSON: {msg}"));
    }
    let named = msg
        .split('`')
        .nth(1)
        .filter(|_| msg.starts_with("unknown field") || msg.starts_with("missing field"));
    let field = match (prefix.is_empty(), named) {
        (true, Some(n)) => n.to_owned(),
        (false, Some(n)) => format!("{prefix}.{n}"),
        (true, None) => "body".to_owned(),
        (false, None) => prefix.to_owned(),
    };
    ApiError::invalid(field, msg)
}
