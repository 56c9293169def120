//! The session's path plan: set a goal, read the current plan (kept up to date as the map
//! changes and the robot moves), forget it. Plan changes also go out on the stream.

use crate::service::body::RawBody;
use crate::service::error::{ApiError, Problem};
use crate::service::planning::{PlanDto, PlanRequest, parse_plan_request};
use crate::service::state::AppState;
use axum::Json;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

const PROBLEMS: &str = "application/problem+json";

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(post_plan, get_plan, delete_plan))
}

/// Plans a path from the robot's current pose to `goal` on the session's live map (D* Lite,
/// §13 costs, cells within `robot_radius` of an obstacle blocked). The plan is kept: after
/// every batch of frames it is repaired incrementally, and each change is sent on the stream
/// as `{"type":"plan","version":n,"plan":{...}}` (or `"problem"` when no path remains).
/// A refused request leaves the previous plan as it was.
#[utoipa::path(
    post, path = "/v1/sessions/{id}/plan", tag = "nav",
    params(("id" = String, Path, description = "Session id")),
    request_body = PlanRequest,
    responses(
        (status = 200, description = "The plan", body = PlanDto),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = PROBLEMS),
        (status = 404, description = "Unknown session (`session-not-found`), or no map yet (`not-available`)", body = Problem, content_type = PROBLEMS),
        (status = 409, description = "Session not live", body = Problem, content_type = PROBLEMS),
        (status = 422, description = "Invalid field (`invalid-field`: NaN goal, radius out of range), or no plan possible: `no-path`, `start-blocked`, `goal-blocked`, `outside-map`", body = Problem, content_type = PROBLEMS),
    )
)]
async fn post_plan(
    State(app): State<AppState>,
    Path(id): Path<String>,
    RawBody(body): RawBody,
) -> Result<Json<PlanDto>, ApiError> {
    let handle = app.live(&id).await?;
    let goal = parse_plan_request(&body)?;
    let slot = handle.plan.clone();
    Ok(Json(handle.with(move |s| slot.set(s, goal)).await??))
}

/// The current plan, as repaired after the latest frames.
#[utoipa::path(
    get, path = "/v1/sessions/{id}/plan", tag = "nav",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 200, description = "The current plan", body = PlanDto),
        (status = 404, description = "Unknown session (`session-not-found`), or no plan set (`no-plan`)", body = Problem, content_type = PROBLEMS),
        (status = 409, description = "Session not live", body = Problem, content_type = PROBLEMS),
        (status = 422, description = "The goal is set but no plan is possible now (`no-path`, `start-blocked`, `goal-blocked`, `outside-map`)", body = Problem, content_type = PROBLEMS),
    )
)]
async fn get_plan(
    State(app): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<PlanDto>, ApiError> {
    let handle = app.live(&id).await?;
    let slot = handle.plan.clone();
    Ok(Json(handle.with(move |_| slot.current()).await??))
}

/// Forgets the plan; no more plan updates are computed or sent.
#[utoipa::path(
    delete, path = "/v1/sessions/{id}/plan", tag = "nav",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 204, description = "Plan forgotten"),
        (status = 404, description = "Unknown session (`session-not-found`), or no plan set (`no-plan`)", body = Problem, content_type = PROBLEMS),
        (status = 409, description = "Session not live", body = Problem, content_type = PROBLEMS),
    )
)]
async fn delete_plan(
    State(app): State<AppState>,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    let handle = app.live(&id).await?;
    let slot = handle.plan.clone();
    handle.with(move |_| slot.clear()).await??;
    Ok(StatusCode::NO_CONTENT)
}
