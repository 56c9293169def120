//! Frames in: multipart uploads (meta JSON, rgb and depth images) and odometry-only posts.

use crate::sensors::{Frame, SensorConfig, decode_depth_png, decode_rgb};
use crate::service::body::{BodyLimit, RawBody};
use crate::service::error::{ApiError, Problem};
use crate::service::meta::{FrameMeta, OdometryMeta, parse_meta};
use crate::service::state::AppState;
use crate::service::wire::FrameAck;
use axum::Json;
use axum::body::Bytes;
use axum::extract::multipart::{Multipart, MultipartError, MultipartRejection};
use axum::extract::{Extension, Path, State};
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(post_frame))
        .routes(routes!(post_odometry))
}

/// The parts of a frame upload (`multipart/form-data`).
#[derive(ToSchema)]
#[allow(dead_code)]
struct FrameUpload {
    /// JSON: stamp, optional odometry, optional scan.
    meta: FrameMeta,
    /// PNG or JPEG colour image, the camera's size.
    #[schema(value_type = Option<String>, format = Binary)]
    rgb: Option<Vec<u8>>,
    /// 16-bit single-channel PNG in raw depth units, the camera's size.
    #[schema(value_type = Option<String>, format = Binary)]
    depth: Option<Vec<u8>>,
}

/// Body of an odometry-only post.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct OdometryPost {
    pub stamp: f64,
    pub odometry: OdometryMeta,
}

const PROBLEMS: &str = "application/problem+json";

/// Processes one frame and answers with the pose, status, events and timings. The frame is
/// committed to the store before the answer is sent; a refused frame changes nothing.
#[utoipa::path(
    post, path = "/v1/sessions/{id}/frames", tag = "frames",
    params(("id" = String, Path, description = "Session id")),
    request_body(content = FrameUpload, content_type = "multipart/form-data"),
    responses(
        (status = 200, description = "Accepted and processed", body = FrameAck),
        (status = 400, description = "Malformed multipart or meta JSON", body = Problem, content_type = PROBLEMS),
        (status = 404, description = "Unknown session", body = Problem, content_type = PROBLEMS),
        (status = 409, description = "Stamp older than the last frame, or session not live", body = Problem, content_type = PROBLEMS),
        (status = 413, description = "Body over the limit", body = Problem, content_type = PROBLEMS),
        (status = 422, description = "Invalid field (NaN, image size, 8-bit depth, scan layout)", body = Problem, content_type = PROBLEMS),
        (status = 429, description = "Queue full; see Retry-After", body = Problem, content_type = PROBLEMS),
    )
)]
async fn post_frame(
    State(app): State<AppState>,
    Path(id): Path<String>,
    Extension(limit): Extension<BodyLimit>,
    multipart: Result<Multipart, MultipartRejection>,
) -> Result<Json<FrameAck>, ApiError> {
    let started = Instant::now();
    let handle = app.live(&id).await?;
    let mut multipart = multipart.map_err(|e| ApiError::malformed("body", e.body_text()))?;
    let parts = read_parts(&mut multipart, limit.0).await?;
    let sensors = handle.sensors;
    let frame = tokio::task::spawn_blocking(move || decode_frame(parts, &sensors))
        .await
        .map_err(|e| ApiError::Internal(e.to_string()))??;
    let ack = handle.submit(frame).await?;
    metrics::histogram!("dikslam_frame_latency_seconds").record(started.elapsed().as_secs_f64());
    Ok(Json(ack))
}

/// An odometry-only update between camera frames.
#[utoipa::path(
    post, path = "/v1/sessions/{id}/odometry", tag = "frames",
    params(("id" = String, Path, description = "Session id")),
    request_body = OdometryPost,
    responses(
        (status = 200, description = "Accepted and processed", body = FrameAck),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = PROBLEMS),
        (status = 404, description = "Unknown session", body = Problem, content_type = PROBLEMS),
        (status = 409, description = "Stamp older than the last frame", body = Problem, content_type = PROBLEMS),
        (status = 422, description = "Invalid field", body = Problem, content_type = PROBLEMS),
        (status = 429, description = "Queue full; see Retry-After", body = Problem, content_type = PROBLEMS),
    )
)]
async fn post_odometry(
    State(app): State<AppState>,
    Path(id): Path<String>,
    RawBody(body): RawBody,
) -> Result<Json<FrameAck>, ApiError> {
    let handle = app.live(&id).await?;
    let meta = parse_meta("body", &body)?;
    let Some(odometry) = meta.odometry else {
        return Err(ApiError::invalid("odometry", "is required"));
    };
    if meta.scan.is_some() {
        return Err(ApiError::invalid("scan", "send scans as frames to /frames"));
    }
    let frame = Frame::odometry_only(meta.stamp, odometry)?;
    Ok(Json(handle.submit(frame).await?))
}

/// The raw parts of an upload.
#[derive(Default)]
struct Parts {
    meta: Option<Bytes>,
    rgb: Option<Bytes>,
    depth: Option<Bytes>,
}

async fn read_parts(multipart: &mut Multipart, limit_bytes: usize) -> Result<Parts, ApiError> {
    let mut parts = Parts::default();
    loop {
        let field = match multipart.next_field().await {
            Ok(Some(f)) => f,
            Ok(None) => break,
            Err(e) => return Err(multipart_error(e, limit_bytes)),
        };
        let name = field.name().unwrap_or("").to_owned();
        let bytes = field
            .bytes()
            .await
            .map_err(|e| multipart_error(e, limit_bytes))?;
        let slot = match name.as_str() {
            "meta" => &mut parts.meta,
            "rgb" => &mut parts.rgb,
            "depth" => &mut parts.depth,
            other => {
                return Err(ApiError::malformed(
                    other,
                    format!("unknown part {other:?} (expected meta, rgb, depth)"),
                ));
            }
        };
        if slot.replace(bytes).is_some() {
            return Err(ApiError::malformed(&name, "part sent twice"));
        }
    }
    if parts.meta.is_none() {
        return Err(ApiError::malformed("meta", "the meta part is missing"));
    }
    Ok(parts)
}

fn multipart_error(e: MultipartError, limit_bytes: usize) -> ApiError {
    if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::PayloadTooLarge { limit_bytes }
    } else {
        ApiError::malformed("body", format!("malformed multipart: {}", e.body_text()))
    }
}

/// Decodes and validates the parts against the session's sensors (CPU work, off the async threads).
fn decode_frame(parts: Parts, sensors: &SensorConfig) -> Result<Frame, ApiError> {
    let meta = parse_meta("meta", parts.meta.as_deref().unwrap_or_default())?;
    let rgb = parts.rgb.as_deref().map(decode_rgb).transpose()?;
    let depth = parts
        .depth
        .as_deref()
        .map(|b| decode_depth_png(b, sensors.depth_scale))
        .transpose()?;
    Ok(Frame::new(
        meta.stamp,
        meta.odometry,
        rgb,
        depth,
        meta.scan,
        sensors,
    )?)
}
