//! Between the engine's maps and the store's: saving a session's map as a reference map.

use super::error::ApiError;
use crate::slam::Session;
use crate::store::{GridRecord, KeyframeRecord, MapId, MapSummary, NewReferenceMap, SessionId, Store};

/// What the engine exports for a reference map.
pub struct ExportedMap {
    pub grid: GridRecord,
    pub keyframes: Vec<KeyframeRecord>,
    pub metadata: serde_json::Value,
}

/// The engine's current map and keyframes, in the store's terms.
pub fn export_map(_session: &Session) -> Result<ExportedMap, ApiError> {
    Err(ApiError::NotAvailable(
        "this engine build cannot export maps yet".into(),
    ))
}

/// Exports `session`'s map and saves it as a new reference map.
pub async fn save_session_map(
    store: &Store,
    source: SessionId,
    session: Session,
    name: String,
) -> Result<MapSummary, ApiError> {
    let exported = tokio::task::spawn_blocking(move || export_map(&session))
        .await
        .map_err(|e| ApiError::Internal(e.to_string()))??;
    let map = NewReferenceMap {
        id: MapId::new_random(),
        name,
        source_session_id: Some(source),
        grid: exported.grid,
        keyframes: exported.keyframes,
        metadata_json: exported.metadata.to_string(),
    };
    Ok(store.save_map(&map).await?)
}
