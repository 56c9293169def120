//! Reference maps: save a session's map, list, get, delete.

use crate::service::body::JsonBody;
use crate::service::error::{ApiError, Problem};
use crate::service::maps::export_map;
use crate::service::state::AppState;
use crate::service::wire::{MapInfo, SaveMap};
use crate::store::{MapId, NewReferenceMap};
use axum::Json;
use axum::extract::{Path, State};
use axum::http::{StatusCode, header};
use axum::response::IntoResponse;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

const PROBLEMS: &str = "application/problem+json";

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(save_map))
        .routes(routes!(list_maps))
        .routes(routes!(get_map, delete_map))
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
    let map = NewReferenceMap {
        id: MapId::new_random(),
        name: req.name.unwrap_or_else(|| record.name.clone()),
        source_session_id: Some(record.id),
        grid: exported.grid,
        keyframes: exported.keyframes,
        metadata_json: exported.metadata.to_string(),
    };
    let summary = app.store().save_map(&map).await?;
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
