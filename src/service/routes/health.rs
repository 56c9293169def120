//! Liveness, readiness and Prometheus metrics.

use crate::service::error::ApiError;
use crate::service::state::AppState;
use crate::service::wire::Health;
use axum::Json;
use axum::extract::State;
use axum::http::header;
use axum::response::IntoResponse;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(healthz))
        .routes(routes!(readyz))
        .routes(routes!(metrics_text))
}

/// The process is up.
#[utoipa::path(get, path = "/healthz", tag = "ops",
    responses((status = 200, description = "Alive", body = Health)))]
async fn healthz(State(app): State<AppState>) -> Json<Health> {
    Json(Health {
        status: "ok".into(),
        live_sessions: app.live_count(),
    })
}

/// The database answers, so requests can be served.
#[utoipa::path(get, path = "/readyz", tag = "ops",
    responses(
        (status = 200, description = "Ready", body = Health),
        (status = 503, description = "The database does not answer", body = crate::service::error::Problem,
         content_type = "application/problem+json"),
    ))]
async fn readyz(State(app): State<AppState>) -> Result<Json<Health>, ApiError> {
    app.store().ping().await?;
    Ok(Json(Health {
        status: "ready".into(),
        live_sessions: app.live_count(),
    }))
}

/// Prometheus text exposition: frames, latency histograms per stage, sessions, queue depth,
/// refusals.
#[utoipa::path(get, path = "/metrics", tag = "ops",
    responses((status = 200, description = "Prometheus metrics", body = String, content_type = "text/plain")))]
async fn metrics_text(State(app): State<AppState>) -> impl IntoResponse {
    app.prometheus().run_upkeep();
    (
        [(header::CONTENT_TYPE, "text/plain; version=0.0.4")],
        app.prometheus().render(),
    )
}
