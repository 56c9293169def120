//! Reference maps: save a session's map, list, get, delete.

use crate::service::body::JsonBody;
use crate::service::error::{ApiError, Problem};
use crate::service::maps::{export_map, occupancy_map, render, save_exported};
use crate::service::state::AppState;
use crate::service::wire::{FormatQuery, MapInfo, SaveMap};
use crate::store::MapId;
use axum::Json;
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

const PROBLEMS: &str = "application/problem+json";

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(save_map))
        .routes(routes!(list_maps))
        .routes(routes!(get_map, delete_map))
        .routes(routes!(get_map_image))
}

/// A reference map's grid: `png` (default), `pgm`, ROS `yaml` or `json`.
#[utoipa::path(
    get, path = "/v1/maps/{id}/image", tag = "maps",
    params(("id" = String, Path, description = "Map id"), FormatQuery),
    responses(
        (status = 200, description = "The grid",
         content((String = "image/png"), (String = "image/x-portable-graymap"), (String = "application/yaml"), (Object = "application/json"))),
        (status = 404, description = "Unknown map", body = Problem, content_type = PROBLEMS),
        (status = 422, description = "Unknown format", body = Problem, content_type = PROBLEMS),
    )
)]
async fn get_map_image(
    State(app): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<FormatQuery>,
) -> Result<Response, ApiError> {
    let stored = app
        .store()
        .map(parse_map_id(&id)?)
        .await?
        .ok_or(ApiError::MapNotFound(id))?;
    tokio::task::spawn_blocking(move || {
        let map = occupancy_map(stored.grid)?;
        render(&map, Some(q.format.as_deref().unwrap_or("png")))
    })
    .await
    .map_err(|e| ApiError::Internal(e.to_string()))?
}

fn parse_map_id(id: &str) -> Result<MapId, ApiError> {
    id.parse().map_err(|_| ApiError::MapNotFound(id.to_owned()))
}

/// Saves the live session's current map and keyframes as a reference map.
#[utoipa::path(
    post, path = "/v1/sessions/{id}/maps", tag = "maps",
    params(("id" = String, Path, description = "Session id")),
    request_body = SaveMap,
    responses(
        (status = 201, description = "Saved", body = MapInfo),
        (status = 404, description = "Unknown session, or no map yet", body = Problem, content_type = PROBLEMS),
        (status = 409, description = "Session not live", body = Problem, content_type = PROBLEMS),
    )
)]
async fn save_map(
    State(app): State<AppState>,
    Path(id): Path<String>,
    JsonBody(req): JsonBody<SaveMap>,
) -> Result<impl IntoResponse, ApiError> {
    let handle = app.live(&id).await?;
    let exported = handle.with(|s| export_map(s)).await??;
    let record = app.record(&id).await?;
    let name = req.name.unwrap_or_else(|| record.name.clone());
    let summary = save_exported(app.store(), record.id, exported, name).await?;
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, format!("/v1/maps/{}", summary.id))],
        Json(MapInfo::from(&summary)),
    ))
}

/// Every stored reference map, oldest first.
#[utoipa::path(
    get, path = "/v1/maps", tag = "maps",
    responses((status = 200, description = "All reference maps", body = Vec<MapInfo>))
)]
async fn list_maps(State(app): State<AppState>) -> Result<Json<Vec<MapInfo>>, ApiError> {
    let maps = app.store().maps().await?;
    Ok(Json(maps.iter().map(MapInfo::from).collect()))
}

/// One reference map's metadata.
#[utoipa::path(
    get, path = "/v1/maps/{id}", tag = "maps",
    params(("id" = String, Path, description = "Map id")),
    responses(
        (status = 200, description = "The map", body = MapInfo),
        (status = 404, description = "Unknown map", body = Problem, content_type = PROBLEMS),
    )
)]
async fn get_map(
    State(app): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<MapInfo>, ApiError> {
    let summary = app
        .store()
        .map_summary(parse_map_id(&id)?)
        .await?
        .ok_or(ApiError::MapNotFound(id))?;
    Ok(Json(MapInfo::from(&summary)))
}

/// Deletes a reference map with its grid and keyframes.
#[utoipa::path(
    delete, path = "/v1/maps/{id}", tag = "maps",
    params(("id" = String, Path, description = "Map id")),
    responses(
        (status = 204, description = "Deleted"),
        (status = 404, description = "Unknown map", body = Problem, content_type = PROBLEMS),
    )
)]
async fn delete_map(
    State(app): State<AppState>,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    if app.store().delete_map(parse_map_id(&id)?).await? {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(ApiError::MapNotFound(id))
    }
}
