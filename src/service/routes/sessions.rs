//! Sessions: create, list, get, close.

use crate::service::actor::SessionHandle;
use crate::service::body::JsonBody;
use crate::service::error::{ApiError, Problem};
use crate::service::maps::{reference_map, save_session_map};
use crate::service::session_config;
use crate::service::state::AppState;
use crate::service::wire::{CloseQuery, Closed, CreateSession, SessionInfo};
use crate::slam::{ReferenceMap, Session, SlamError};
use crate::store::{MapId, SessionId};
use axum::Json;
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::IntoResponse;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(create_session, list_sessions))
        .routes(routes!(get_session, close_session))
}

/// Starts a session: an engine with the preset overridden by `config`, in the given mode.
#[utoipa::path(
    post, path = "/v1/sessions", tag = "sessions",
    request_body = CreateSession,
    responses(
        (status = 201, description = "Session started", body = SessionInfo),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown reference map", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid session configuration", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Too many live sessions", body = Problem, content_type = "application/problem+json"),
    )
)]
async fn create_session(
    State(app): State<AppState>,
    JsonBody(req): JsonBody<CreateSession>,
) -> Result<impl IntoResponse, ApiError> {
    let (config, mode) = session_config::resolve(&req)?;
    let reference_map_id = match &req.reference_map_id {
        Some(raw) => {
            let id: MapId = raw
                .parse()
                .map_err(|_| ApiError::MapNotFound(raw.clone()))?;
            if app.store().map_summary(id).await?.is_none() {
                return Err(ApiError::MapNotFound(raw.clone()));
            }
            Some(id)
        }
        None if mode == "localization" => {
            return Err(ApiError::InvalidConfig {
                field: "reference_map_id".into(),
                detail: "localization mode needs a reference map".into(),
            });
        }
        None => None,
    };
    if !app.has_room() {
        return Err(ApiError::Busy {
            detail: "too many live sessions".into(),
            retry_after_s: app.server().retry_after_s,
        });
    }
    let config_json =
        serde_json::to_string(&config).map_err(|e| ApiError::Internal(e.to_string()))?;
    let maps = reference_maps(&app, &mode, reference_map_id).await?;
    let session = tokio::task::spawn_blocking(move || {
        let mut session = Session::new(config).map_err(config_error)?;
        for (id, map) in maps {
            session.add_reference_map(id, map).map_err(ApiError::from)?;
        }
        Ok::<_, ApiError>(session)
    })
    .await
    .map_err(|e| ApiError::Internal(e.to_string()))??;
    let id = SessionId::new_random();
    let name = req.name.clone().unwrap_or_else(|| "session".into());
    let record = app
        .store()
        .create_session(id, &name, &mode, reference_map_id, &config_json)
        .await?;
    let server = app.server();
    let handle = SessionHandle::spawn(
        id,
        session,
        app.store().clone(),
        server.queue_capacity,
        server.batch_max_frames,
        server.retry_after_s,
    );
    if let Err(e) = app.register(handle.clone()) {
        let _ = handle.close().await;
        app.store().close_session(id).await?;
        return Err(e);
    }
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, format!("/v1/sessions/{id}"))],
        Json(SessionInfo::from(&record)),
    ))
}

fn config_error(e: SlamError) -> ApiError {
    match e {
        SlamError::Sensor(s) => ApiError::InvalidConfig {
            field: format!("config.{}", s.field()),
            detail: s.to_string(),
        },
        other => match ApiError::from(other) {
            e @ ApiError::InvalidConfig { .. } => e,
            e => ApiError::InvalidConfig {
                field: "config".into(),
                detail: e.problem().detail,
            },
        },
    }
}

/// The stored maps a new session relocalises against: the chosen one in `localization` mode,
/// every stored map otherwise (for `auto`, and for recovery after a kidnap).
async fn reference_maps(
    app: &AppState,
    mode: &str,
    chosen: Option<MapId>,
) -> Result<Vec<(String, ReferenceMap)>, ApiError> {
    let ids: Vec<MapId> = match (mode, chosen) {
        ("localization", Some(id)) => vec![id],
        _ => app.store().maps().await?.iter().map(|m| m.id).collect(),
    };
    let mut out = Vec::with_capacity(ids.len());
    for id in ids {
        if let Some(stored) = app.store().map(id).await? {
            if stored.keyframes.is_empty() {
                continue;
            }
            out.push((id.to_string(), reference_map(stored)?));
        }
    }
    Ok(out)
}

/// Every session this server has seen, live or not, oldest first.
#[utoipa::path(
    get, path = "/v1/sessions", tag = "sessions",
    responses((status = 200, description = "All sessions", body = Vec<SessionInfo>))
)]
async fn list_sessions(State(app): State<AppState>) -> Result<Json<Vec<SessionInfo>>, ApiError> {
    let all = app.store().sessions().await?;
    Ok(Json(all.iter().map(SessionInfo::from).collect()))
}

/// One session.
#[utoipa::path(
    get, path = "/v1/sessions/{id}", tag = "sessions",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 200, description = "The session", body = SessionInfo),
        (status = 404, description = "Unknown session", body = Problem, content_type = "application/problem+json"),
    )
)]
async fn get_session(
    State(app): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<SessionInfo>, ApiError> {
    Ok(Json(SessionInfo::from(&app.record(&id).await?)))
}

/// Closes a session after its queued frames, optionally saving its map as a reference map.
#[utoipa::path(
    delete, path = "/v1/sessions/{id}", tag = "sessions",
    params(("id" = String, Path, description = "Session id"), CloseQuery),
    responses(
        (status = 200, description = "Closed", body = Closed),
        (status = 404, description = "Unknown session", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Session already closed", body = Problem, content_type = "application/problem+json"),
    )
)]
async fn close_session(
    State(app): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<CloseQuery>,
) -> Result<Json<Closed>, ApiError> {
    let handle = app.live(&id).await?;
    let Some(handle) = app.unregister(handle.id) else {
        return Err(ApiError::SessionNotLive(format!("session {id} is closing")));
    };
    let session = handle.close().await?;
    let record = app.record(&id).await?;
    let map = if q.save_map {
        let name = q.map_name.clone().unwrap_or_else(|| record.name.clone());
        let summary = save_session_map(app.store(), record.id, session, name).await?;
        Some((&summary).into())
    } else {
        None
    };
    app.store().close_session(record.id).await?;
    let record = app.record(&id).await?;
    Ok(Json(Closed {
        session: SessionInfo::from(&record),
        map,
    }))
}
