//! The HTTP service (axum): routes, problem+json errors, one actor per live session, the
//! OpenAPI document and an offline API page. `Application::build` binds and returns the real
//! port, so tests and `dikslam demo` run the same server as `dikslam serve`.

mod actor;
mod body;
pub mod client;
pub mod demo;
mod error;
mod maps;
mod meta;
mod metrics;
mod planning;
mod routes;
mod session_config;
mod state;
mod wire;

pub use error::{ApiError, PROBLEM_BASE, Problem};
pub use meta::{FrameMeta, OdometryMeta, ScanMeta};
pub use planning::{PlanDto, PlanMessage, PlanRequest, PointDto};
pub use wire::{
    CameraPoseDto, Closed, CreateSession, EventEntry, FrameAck, Health, MapInfo, PoseDto,
    PoseEntry, SessionInfo, TimingDto,
};

use crate::config::Config;
use crate::store::{Store, StoreError};
use axum::Router;
use axum::extract::{DefaultBodyLimit, Extension};
use axum::response::Redirect;
use axum::routing::get;
use body::BodyLimit;
use state::AppState;
use std::future::Future;
use std::net::SocketAddr;
use thiserror::Error;
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_swagger_ui::SwaggerUi;

/// Why the server could not start.
#[derive(Debug, Error)]
pub enum StartError {
    #[error("store: {0}")]
    Store(#[from] StoreError),
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        addr: SocketAddr,
        source: std::io::Error,
    },
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "dikslam",
        description = "DIK-SLAM as a service: robots post frames, clients read poses, maps and events. \
                       Errors are application/problem+json with a stable `type`. There is no authentication.",
        license(name = "MIT OR Apache-2.0")
    ),
    components(schemas(PlanMessage)),
    tags(
        (name = "sessions", description = "One engine per robot run"),
        (name = "frames", description = "Sensor data in"),
        (name = "reads", description = "Poses, trajectories, events, live stream"),
        (name = "maps", description = "Reference maps for cross-session relocalisation"),
        (name = "ops", description = "Health and metrics"),
        (name = "nav", description = "Path planning on the live map"),
    )
)]
struct ApiDoc;

fn api_router() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .merge(routes::sessions::router())
        .merge(routes::frames::router())
        .merge(routes::reads::router())
        .merge(routes::live::router())
        .merge(routes::stream::router())
        .merge(routes::maps::router())
        .merge(routes::health::router())
        .merge(routes::plan::router())
}

/// The OpenAPI document the server serves at `/openapi.json`.
pub fn openapi() -> utoipa::openapi::OpenApi {
    let (_, mut api) = api_router().split_for_parts();
    api.info.version = env!("CARGO_PKG_VERSION").to_owned();
    api
}

/// A bound, ready-to-run server.
pub struct Application {
    listener: tokio::net::TcpListener,
    router: Router,
    store: Store,
}

impl Application {
    /// Opens the store (marking sessions left open by a previous run as interrupted), builds
    /// the routes and binds `config.server.bind` (port 0 picks a free port).
    pub async fn build(config: &Config) -> Result<Self, StartError> {
        let store = Store::open(&config.store.db_path, config.store.durability).await?;
        let interrupted = store.interrupt_open_sessions().await?;
        if interrupted > 0 {
            tracing::warn!(
                interrupted,
                "sessions left open by the previous run are now interrupted"
            );
        }
        let state = AppState::new(store.clone(), config.server.clone(), metrics::prometheus());
        let limit = config.server.body_limit_bytes;
        let (router, api) = api_router().split_for_parts();
        let mut api = api;
        api.info.version = env!("CARGO_PKG_VERSION").to_owned();
        let router = router
            .route("/", get(|| async { Redirect::temporary("/docs/") }))
            .layer(Extension(BodyLimit(limit)))
            .layer(DefaultBodyLimit::max(limit))
            .layer(tower_http::trace::TraceLayer::new_for_http())
            .with_state(state)
            .merge(SwaggerUi::new("/docs").url("/openapi.json", api));
        let addr = config.server.bind;
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|source| StartError::Bind { addr, source })?;
        Ok(Self {
            listener,
            router,
            store,
        })
    }

    /// The address the server listens on.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.listener.local_addr()
    }

    /// Serves until `shutdown` completes, then closes the store.
    pub async fn run_until(
        self,
        shutdown: impl Future<Output = ()> + Send + 'static,
    ) -> std::io::Result<()> {
        let served = axum::serve(self.listener, self.router)
            .with_graceful_shutdown(shutdown)
            .await;
        self.store.close().await;
        served
    }
}
