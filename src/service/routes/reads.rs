//! Reads of a session's acknowledged state: pose, trajectory, events (from the store, so they
//! survive restarts).

use crate::service::error::{ApiError, Problem};
use crate::service::state::AppState;
use crate::service::wire::{EventEntry, EventsQuery, FormatQuery, PoseEntry};
use axum::Json;
use axum::extract::{Path, Query, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

const PROBLEMS: &str = "application/problem+json";

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(get_pose))
        .routes(routes!(get_trajectory))
        .routes(routes!(get_events))
}

/// The last acknowledged pose.
#[utoipa::path(
    get, path = "/v1/sessions/{id}/pose", tag = "reads",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 200, description = "The latest pose", body = PoseEntry),
        (status = 404, description = "Unknown session, or no frame yet", body = Problem, content_type = PROBLEMS),
    )
)]
async fn get_pose(
    State(app): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<PoseEntry>, ApiError> {
    let record = app.record(&id).await?;
    let pose = app
        .store()
        .last_pose(record.id)
        .await?
        .ok_or_else(|| ApiError::NotAvailable(format!("session {id} has no frame yet")))?;
    Ok(Json(PoseEntry::from(&pose)))
}

/// Every acknowledged pose: JSON, or TUM lines of the camera pose (`t tx ty tz qx qy qz qw`).
#[utoipa::path(
    get, path = "/v1/sessions/{id}/trajectory", tag = "reads",
    params(("id" = String, Path, description = "Session id"), FormatQuery),
    responses(
        (status = 200, description = "The trajectory",
         content((Vec<PoseEntry> = "application/json"), (String = "text/plain"))),
        (status = 404, description = "Unknown session", body = Problem, content_type = PROBLEMS),
        (status = 422, description = "Unknown format", body = Problem, content_type = PROBLEMS),
    )
)]
async fn get_trajectory(
    State(app): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<FormatQuery>,
) -> Result<Response, ApiError> {
    let record = app.record(&id).await?;
    let poses = app.store().trajectory(record.id).await?;
    match q.format.as_deref().unwrap_or("json") {
        "json" => Ok(Json(poses.iter().map(PoseEntry::from).collect::<Vec<_>>()).into_response()),
        "tum" => {
            let mut text = String::from("# timestamp tx ty tz qx qy qz qw\n");
            for p in &poses {
                text.push_str(&p.camera.tum_line(p.stamp_s));
                text.push('\n');
            }
            Ok(([(header::CONTENT_TYPE, "text/plain; charset=utf-8")], text).into_response())
        }
        other => Err(ApiError::invalid(
            "format",
            format!("{other:?} is not json or tum"),
        )),
    }
}

/// The session's events, oldest first, paged by id.
#[utoipa::path(
    get, path = "/v1/sessions/{id}/events", tag = "reads",
    params(("id" = String, Path, description = "Session id"), EventsQuery),
    responses(
        (status = 200, description = "Events", body = Vec<EventEntry>),
        (status = 404, description = "Unknown session", body = Problem, content_type = PROBLEMS),
    )
)]
async fn get_events(
    State(app): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<EventsQuery>,
) -> Result<Json<Vec<EventEntry>>, ApiError> {
    let record = app.record(&id).await?;
    let events = app
        .store()
        .events(record.id, q.after, q.limit.unwrap_or(1000).min(10_000))
        .await?;
    Ok(Json(events.iter().map(EventEntry::from).collect()))
}
