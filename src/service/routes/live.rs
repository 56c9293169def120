//! Reads from a live session's engine: the occupancy map, changed regions, particles. They run
//! after the frames already queued, off the async threads.

use crate::service::error::{ApiError, Problem};
use crate::service::maps::render;
use crate::service::state::AppState;
use crate::service::wire::FormatQuery;
use crate::slam::{ChangeRegion, Particle};
use axum::Json;
use axum::extract::{Path, Query, State};
use axum::response::Response;
use serde::Serialize;
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

const PROBLEMS: &str = "application/problem+json";

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(get_map))
        .routes(routes!(get_changes))
        .routes(routes!(get_particles))
}

/// The session's current occupancy grid: `json` (default), `png`, `pgm` or ROS `yaml`.
#[utoipa::path(
    get, path = "/v1/sessions/{id}/map", tag = "reads",
    params(("id" = String, Path, description = "Session id"), FormatQuery),
    responses(
        (status = 200, description = "The map",
         content((Object = "application/json"), (String = "image/png"), (String = "image/x-portable-graymap"), (String = "application/yaml"))),
        (status = 404, description = "Unknown session", body = Problem, content_type = PROBLEMS),
        (status = 409, description = "Session not live", body = Problem, content_type = PROBLEMS),
        (status = 422, description = "Unknown format", body = Problem, content_type = PROBLEMS),
    )
)]
async fn get_map(
    State(app): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<FormatQuery>,
) -> Result<Response, ApiError> {
    let handle = app.live(&id).await?;
    handle
        .with(move |s| render(&s.occupancy_map(), q.format.as_deref()))
        .await?
}

/// A region of cells that changed against the session's reference snapshot.
#[derive(Serialize, ToSchema)]
struct ChangeDto {
    id: u64,
    /// `removed` or `appeared`.
    kind: String,
    centroid_x_m: f64,
    centroid_y_m: f64,
    cells: usize,
    area_m2: f64,
}

impl From<&ChangeRegion> for ChangeDto {
    fn from(c: &ChangeRegion) -> Self {
        Self {
            id: c.id,
            kind: serde_json::to_value(c.kind)
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_default(),
            centroid_x_m: c.centroid_x_m,
            centroid_y_m: c.centroid_y_m,
            cells: c.cells,
            area_m2: c.area_m2,
        }
    }
}

/// Regions that changed against the reference map (dynamic-environment changes).
#[utoipa::path(
    get, path = "/v1/sessions/{id}/map/changes", tag = "reads",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 200, description = "Changed regions", body = Vec<ChangeDto>),
        (status = 404, description = "Unknown session", body = Problem, content_type = PROBLEMS),
        (status = 409, description = "Session not live", body = Problem, content_type = PROBLEMS),
    )
)]
async fn get_changes(
    State(app): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Vec<ChangeDto>>, ApiError> {
    let handle = app.live(&id).await?;
    let changes = handle.with(|s| s.changes()).await?;
    Ok(Json(changes.iter().map(ChangeDto::from).collect()))
}

/// One weighted pose hypothesis of the particle filter.
#[derive(Serialize, ToSchema)]
struct ParticleDto {
    x: f64,
    y: f64,
    theta: f64,
    weight: f64,
}

impl From<&Particle> for ParticleDto {
    fn from(p: &Particle) -> Self {
        Self {
            x: p.pose.x,
            y: p.pose.y,
            theta: p.pose.theta,
            weight: p.weight,
        }
    }
}

/// The particle filter's current hypotheses (empty before the first frame).
#[utoipa::path(
    get, path = "/v1/sessions/{id}/particles", tag = "reads",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 200, description = "Particles with normalised weights", body = Vec<ParticleDto>),
        (status = 404, description = "Unknown session", body = Problem, content_type = PROBLEMS),
        (status = 409, description = "Session not live", body = Problem, content_type = PROBLEMS),
    )
)]
async fn get_particles(
    State(app): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Vec<ParticleDto>>, ApiError> {
    let handle = app.live(&id).await?;
    let particles = handle.with(|s| s.particles()).await?;
    Ok(Json(particles.iter().map(ParticleDto::from).collect()))
}
