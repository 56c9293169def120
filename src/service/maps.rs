//! Between the engine's maps and the store's: exporting a session's map as a reference map,
//! loading stored maps back into an engine, and rendering occupancy maps in each format.

use super::error::ApiError;
use crate::slam::{Keyframe, OccupancyMap, ReferenceMap, Session};
use crate::store::{
    GridRecord, KeyframeRecord, MapId, MapSummary, NewReferenceMap, SessionId, Store,
    StoredReferenceMap,
};
use axum::http::header;
use axum::response::{IntoResponse, Response};

/// What the engine exports for a reference map, in the store's terms.
pub struct ExportedMap {
    pub grid: GridRecord,
    pub keyframes: Vec<KeyframeRecord>,
    pub metadata: serde_json::Value,
}

/// A keyframe as the store keeps it.
pub fn keyframe_record(k: &Keyframe) -> KeyframeRecord {
    KeyframeRecord {
        idx: u32::try_from(k.id).unwrap_or(u32::MAX),
        stamp_s: k.stamp,
        pose: k.pose,
        sensor_mount: k.sensor_mount,
        scan: k.scan.clone(),
        signature: k.signature.clone(),
    }
}

/// The engine's current map and keyframes; 404 while it has no keyframe to relocalise on.
pub fn export_map(session: &Session) -> Result<ExportedMap, ApiError> {
    let exported = session.export_reference_map();
    if exported.keyframes.is_empty() {
        return Err(ApiError::NotAvailable(
            "the session has no keyframes yet, so there is no map to save".into(),
        ));
    }
    let m = exported.map;
    Ok(ExportedMap {
        metadata: serde_json::json!({
            "frames": session.frame_count(),
            "mode": session.config().mode,
        }),
        keyframes: exported.keyframes.iter().map(keyframe_record).collect(),
        grid: GridRecord {
            width: m.width,
            height: m.height,
            resolution_m: m.resolution_m,
            origin: m.origin,
            cells: m.cells,
        },
    })
}

/// A stored grid as an occupancy map.
pub fn occupancy_map(grid: GridRecord) -> Result<OccupancyMap, ApiError> {
    OccupancyMap::new(
        grid.width,
        grid.height,
        grid.resolution_m,
        grid.origin,
        grid.cells,
    )
    .map_err(|e| ApiError::Internal(format!("stored grid: {e}")))
}

/// A stored reference map in the engine's terms.
pub fn reference_map(stored: StoredReferenceMap) -> Result<ReferenceMap, ApiError> {
    let keyframes = stored
        .keyframes
        .into_iter()
        .map(|k| Keyframe {
            id: k.idx as usize,
            stamp: k.stamp_s,
            pose: k.pose,
            scan: k.scan,
            sensor_mount: k.sensor_mount,
            signature: k.signature,
        })
        .collect();
    Ok(ReferenceMap {
        map: occupancy_map(stored.grid)?,
        keyframes,
    })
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
    save_exported(store, source, exported, name).await
}

/// Saves an exported map as a new reference map of `source`.
pub async fn save_exported(
    store: &Store,
    source: SessionId,
    exported: ExportedMap,
    name: String,
) -> Result<MapSummary, ApiError> {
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

/// An occupancy map in the asked format: `json` (default), `png`, `pgm` or ROS `yaml` (which
/// names the PGM as `map.pgm`).
pub fn render(map: &OccupancyMap, format: Option<&str>) -> Result<Response, ApiError> {
    let internal = |e: crate::slam::MapError| ApiError::Internal(e.to_string());
    Ok(match format.unwrap_or("json") {
        "json" => (
            [(header::CONTENT_TYPE, "application/json")],
            map.to_json().map_err(internal)?,
        )
            .into_response(),
        "png" => (
            [(header::CONTENT_TYPE, "image/png")],
            map.to_png().map_err(internal)?,
        )
            .into_response(),
        "pgm" => (
            [(header::CONTENT_TYPE, "image/x-portable-graymap")],
            map.to_pgm(),
        )
            .into_response(),
        "yaml" => (
            [(header::CONTENT_TYPE, "application/yaml")],
            map.ros_yaml("map.pgm"),
        )
            .into_response(),
        other => {
            return Err(ApiError::invalid(
                "format",
                format!("{other:?} is not json, png, pgm or yaml"),
            ));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Resolution, Scenario, ScenarioKind, SimOptions};
    use crate::slam::SessionConfig;
    use crate::store::Durability;

    /// The engine's keyframes as (id, signature bits) for a bit-exact comparison.
    fn signature_bits(keyframes: &[Keyframe]) -> Vec<(usize, Option<Vec<u32>>)> {
        keyframes
            .iter()
            .map(|k| {
                let bits = k
                    .signature
                    .as_ref()
                    .map(|s| s.values().iter().map(|v| v.to_bits()).collect());
                (k.id, bits)
            })
            .collect()
    }

    #[tokio::test]
    async fn a_saved_map_loads_back_with_bit_identical_keyframe_signatures() {
        let opts = SimOptions {
            frames: Some(12),
            rate_hz: 1.0,
            resolution: Resolution {
                width: 80,
                height: 60,
            },
            ..SimOptions::default()
        };
        let run = Scenario::new(ScenarioKind::Static, &opts).unwrap();
        let mut session = Session::new(SessionConfig {
            sensors: run.sensor_config(),
            ..SessionConfig::default()
        })
        .unwrap();
        for f in run.frames() {
            session.process(f.unwrap().frame).unwrap();
        }
        let engine = session.export_reference_map();
        assert!(engine.keyframes.len() >= 2, "{}", engine.keyframes.len());
        assert!(engine.keyframes.iter().all(|k| k.signature.is_some()));

        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("m.db"), Durability::Normal)
            .await
            .unwrap();
        let saved = save_session_map(&store, SessionId::new_random(), session, "m".into())
            .await
            .unwrap();
        let loaded = reference_map(store.map(saved.id).await.unwrap().unwrap()).unwrap();
        assert_eq!(
            signature_bits(&loaded.keyframes),
            signature_bits(&engine.keyframes)
        );
        assert_eq!(loaded.keyframes, engine.keyframes);
        assert_eq!(loaded.map, engine.map);
    }
}
