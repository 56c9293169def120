//! What every handler shares: the store, the server settings and the live sessions.

use super::actor::SessionHandle;
use super::error::ApiError;
use crate::config::ServerConfig;
use crate::store::{SessionId, SessionRecord, Store};
use metrics_exporter_prometheus::PrometheusHandle;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};

/// The application state, cheap to clone.
#[derive(Clone)]
pub struct AppState {
    inner: Arc<Inner>,
}

struct Inner {
    store: Store,
    server: ServerConfig,
    prometheus: PrometheusHandle,
    live: Mutex<HashMap<SessionId, Arc<SessionHandle>>>,
}

impl AppState {
    pub fn new(store: Store, server: ServerConfig, prometheus: PrometheusHandle) -> Self {
        Self {
            inner: Arc::new(Inner {
                store,
                server,
                prometheus,
                live: Mutex::new(HashMap::new()),
            }),
        }
    }

    pub fn store(&self) -> &Store {
        &self.inner.store
    }

    pub fn server(&self) -> &ServerConfig {
        &self.inner.server
    }

    pub fn prometheus(&self) -> &PrometheusHandle {
        &self.inner.prometheus
    }

    /// Number of sessions with a live engine.
    pub fn live_count(&self) -> usize {
        self.live_map().len()
    }

    /// Registers a new live session, refusing with 429 past `max_sessions`.
    pub fn register(&self, handle: Arc<SessionHandle>) -> Result<(), ApiError> {
        let mut live = self.live_map();
        if live.len() >= self.inner.server.max_sessions {
            return Err(ApiError::Busy {
                detail: format!("{} sessions are live, the limit", live.len()),
                retry_after_s: self.inner.server.retry_after_s,
            });
        }
        live.insert(handle.id, handle);
        metrics::gauge!("dikslam_sessions_live").set(live.len() as f64);
        Ok(())
    }

    /// Whether another session may start now.
    pub fn has_room(&self) -> bool {
        self.live_map().len() < self.inner.server.max_sessions
    }

    /// Removes a live session (it stops taking frames), returning its handle.
    pub fn unregister(&self, id: SessionId) -> Option<Arc<SessionHandle>> {
        let mut live = self.live_map();
        let handle = live.remove(&id);
        metrics::gauge!("dikslam_sessions_live").set(live.len() as f64);
        handle
    }

    /// The live session `id`: 404 if there is no such session, 409 if it is not live.
    pub async fn live(&self, id: &str) -> Result<Arc<SessionHandle>, ApiError> {
        let sid = parse_session_id(id)?;
        if let Some(h) = self.live_map().get(&sid) {
            return Ok(h.clone());
        }
        let record = self.record(id).await?;
        Err(ApiError::SessionNotLive(format!(
            "session {id} is {}",
            record.state.as_str()
        )))
    }

    /// The stored record of session `id`, or 404.
    pub async fn record(&self, id: &str) -> Result<SessionRecord, ApiError> {
        let sid = parse_session_id(id)?;
        self.inner
            .store
            .session(sid)
            .await?
            .ok_or_else(|| ApiError::SessionNotFound(id.to_owned()))
    }

    fn live_map(&self) -> std::sync::MutexGuard<'_, HashMap<SessionId, Arc<SessionHandle>>> {
        self.inner
            .live
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
    }
}

/// A session id from a path; anything that is not a UUID is an unknown session.
pub fn parse_session_id(id: &str) -> Result<SessionId, ApiError> {
    id.parse()
        .map_err(|_| ApiError::SessionNotFound(id.to_owned()))
}
