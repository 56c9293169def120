//! Reference maps: metadata, the grid in compressed row chunks, and the keyframes.

use super::codec::{decode_grid_chunk, encode_grid_chunk};
use super::sessions::{insert_keyframe, keyframe_from_row};
use super::{
    GridRecord, MapId, MapSummary, NewReferenceMap, Store, StoreError, StoredReferenceMap,
    now_unix_s, to_u32, to_u64,
};
use crate::geometry::Pose2;
use sqlx::Row;
use sqlx::sqlite::SqliteRow;

/// Grid rows per stored chunk (a 2000-cell-wide map gives chunks of 128 kB before compression).
const CHUNK_ROWS: u32 = 64;

impl Store {
    /// Saves a reference map in one transaction: either all of it is there afterwards or none.
    pub async fn save_map(&self, map: &NewReferenceMap) -> Result<MapSummary, StoreError> {
        let g = &map.grid;
        if g.cells.len() != g.width as usize * g.height as usize {
            return Err(StoreError::corrupt(
                "grid",
                format!("{} cells for {}×{}", g.cells.len(), g.width, g.height),
            ));
        }
        let id = map.id.to_string();
        let created = now_unix_s();
        let mut tx = self.pool.begin().await?;
        sqlx::query(
            "insert into reference_maps (id, name, source_session_id, created_at_unix_s, width, height,
                 resolution_m, origin_x_m, origin_y_m, origin_theta_rad, chunk_rows, metadata_json)
             values (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        )
        .bind(&id)
        .bind(&map.name)
        .bind(map.source_session_id.map(|s| s.to_string()))
        .bind(created)
        .bind(i64::from(g.width))
        .bind(i64::from(g.height))
        .bind(g.resolution_m)
        .bind(g.origin.x)
        .bind(g.origin.y)
        .bind(g.origin.theta)
        .bind(i64::from(CHUNK_ROWS))
        .bind(&map.metadata_json)
        .execute(&mut *tx)
        .await?;
        let row_cells = (g.width as usize).max(1) * CHUNK_ROWS as usize;
        for (i, chunk) in g.cells.chunks(row_cells).enumerate() {
            sqlx::query("insert into map_chunks (map_id, chunk_index, data) values (?, ?, ?)")
                .bind(&id)
                .bind(i as i64)
                .bind(encode_grid_chunk(chunk)?)
                .execute(&mut *tx)
                .await?;
        }
        for k in &map.keyframes {
            insert_keyframe(
                &mut tx,
                "insert into map_keyframes (map_id, idx, stamp_s, x_m, y_m, theta_rad,
                     mount_x_m, mount_y_m, mount_theta_rad, scan, signature)
                 values (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                &id,
                k,
            )
            .await?;
        }
        tx.commit().await?;
        Ok(MapSummary {
            id: map.id,
            name: map.name.clone(),
            source_session_id: map.source_session_id,
            created_at_unix_s: created,
            width: g.width,
            height: g.height,
            resolution_m: g.resolution_m,
            origin: g.origin,
            keyframe_count: map.keyframes.len() as u64,
            metadata_json: map.metadata_json.clone(),
        })
    }

    /// All reference maps' metadata, oldest first.
    pub async fn maps(&self) -> Result<Vec<MapSummary>, StoreError> {
        let rows = sqlx::query(SUMMARY_SQL_ALL).fetch_all(&self.pool).await?;
        rows.iter().map(summary_from_row).collect()
    }

    /// One reference map's metadata.
    pub async fn map_summary(&self, id: MapId) -> Result<Option<MapSummary>, StoreError> {
        let row = sqlx::query(SUMMARY_SQL_ONE)
            .bind(id.to_string())
            .fetch_optional(&self.pool)
            .await?;
        row.map(|r| summary_from_row(&r)).transpose()
    }

    /// One whole reference map: metadata, grid and keyframes.
    pub async fn map(&self, id: MapId) -> Result<Option<StoredReferenceMap>, StoreError> {
        let Some(summary) = self.map_summary(id).await? else {
            return Ok(None);
        };
        let sid = id.to_string();
        let chunk_rows: i64 = sqlx::query("select chunk_rows from reference_maps where id = ?")
            .bind(&sid)
            .fetch_one(&self.pool)
            .await?
            .try_get(0)?;
        let chunks = sqlx::query(
            "select chunk_index, data from map_chunks where map_id = ? order by chunk_index",
        )
        .bind(&sid)
        .fetch_all(&self.pool)
        .await?;
        let total = summary.width as usize * summary.height as usize;
        let per_chunk = summary.width as usize * to_u32(chunk_rows).max(1) as usize;
        let mut cells = Vec::with_capacity(total);
        for (i, row) in chunks.iter().enumerate() {
            let index: i64 = row.try_get("chunk_index")?;
            if index != i as i64 {
                return Err(StoreError::corrupt("grid", format!("chunk {i} is missing")));
            }
            let data: Vec<u8> = row.try_get("data")?;
            let want = per_chunk.min(total - cells.len().min(total));
            cells.extend(decode_grid_chunk(&data, want)?);
        }
        if cells.len() != total {
            return Err(StoreError::corrupt(
                "grid",
                format!("{} cells stored, {total} expected", cells.len()),
            ));
        }
        let kf_rows = sqlx::query("select * from map_keyframes where map_id = ? order by idx")
            .bind(&sid)
            .fetch_all(&self.pool)
            .await?;
        let keyframes = kf_rows
            .iter()
            .map(keyframe_from_row)
            .collect::<Result<_, _>>()?;
        Ok(Some(StoredReferenceMap {
            grid: GridRecord {
                width: summary.width,
                height: summary.height,
                resolution_m: summary.resolution_m,
                origin: summary.origin,
                cells,
            },
            keyframes,
            summary,
        }))
    }

    /// Deletes a reference map with its chunks and keyframes; false if there was none.
    pub async fn delete_map(&self, id: MapId) -> Result<bool, StoreError> {
        let done = sqlx::query("delete from reference_maps where id = ?")
            .bind(id.to_string())
            .execute(&self.pool)
            .await?;
        Ok(done.rows_affected() > 0)
    }
}

const SUMMARY_SQL_ALL: &str =
    "select m.*, (select count(*) from map_keyframes k where k.map_id = m.id) as keyframe_count
     from reference_maps m order by created_at_unix_s, id";
const SUMMARY_SQL_ONE: &str =
    "select m.*, (select count(*) from map_keyframes k where k.map_id = m.id) as keyframe_count
     from reference_maps m where id = ?";

fn summary_from_row(r: &SqliteRow) -> Result<MapSummary, StoreError> {
    let id: String = r.try_get("id")?;
    let source: Option<String> = r.try_get("source_session_id")?;
    Ok(MapSummary {
        id: id
            .parse()
            .map_err(|_| StoreError::corrupt("map id", id.clone()))?,
        name: r.try_get("name")?,
        source_session_id: source.and_then(|s| s.parse().ok()),
        created_at_unix_s: r.try_get("created_at_unix_s")?,
        width: to_u32(r.try_get("width")?),
        height: to_u32(r.try_get("height")?),
        resolution_m: r.try_get("resolution_m")?,
        origin: Pose2 {
            x: r.try_get("origin_x_m")?,
            y: r.try_get("origin_y_m")?,
            theta: r.try_get("origin_theta_rad")?,
        },
        keyframe_count: to_u64(r.try_get("keyframe_count")?),
        metadata_json: r.try_get("metadata_json")?,
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{signature, temp_store};
    use super::super::{KeyframeRecord, SessionId};
    use super::*;
    use crate::sensors::Scan;

    fn sample(width: u32, height: u32) -> NewReferenceMap {
        NewReferenceMap {
            id: MapId::new_random(),
            name: "floor 1".into(),
            source_session_id: Some(SessionId::new_random()),
            grid: GridRecord {
                width,
                height,
                resolution_m: 0.05,
                origin: Pose2::new(-1.0, -2.0, 0.0),
                cells: (0..width * height)
                    .map(|i| [-1i8, 0, 100, 42][(i % 7 % 4) as usize])
                    .collect(),
            },
            keyframes: (0..3)
                .map(|i| KeyframeRecord {
                    idx: i,
                    stamp_s: f64::from(i),
                    pose: Pose2::new(f64::from(i), 0.0, 0.1),
                    sensor_mount: Pose2::identity(),
                    scan: Scan::new(0.0, 0.2, 0.1, 0.1, 5.0, &[1.0, 2.0, 3.0]).unwrap(),
                    signature: (i != 1).then(|| signature(i)),
                })
                .collect(),
            metadata_json: r#"{"frames":10}"#.into(),
        }
    }

    #[tokio::test]
    async fn maps_round_trip_across_several_chunks_and_delete_cleanly() {
        let (_dir, store) = temp_store().await;
        // 150 rows: three chunks, the last one partial.
        let map = sample(37, 150);
        let summary = store.save_map(&map).await.unwrap();
        assert_eq!(summary.keyframe_count, 3);
        let back = store.map(map.id).await.unwrap().unwrap();
        assert_eq!(back.grid, map.grid);
        assert_eq!(back.keyframes, map.keyframes);
        let bits = |ks: &[KeyframeRecord]| -> Vec<Option<Vec<u32>>> {
            ks.iter()
                .map(|k| {
                    k.signature
                        .as_ref()
                        .map(|s| s.values().iter().map(|v| v.to_bits()).collect())
                })
                .collect()
        };
        assert_eq!(bits(&back.keyframes), bits(&map.keyframes));
        assert!(back.keyframes[1].signature.is_none());
        assert_eq!(back.summary, summary);
        assert_eq!(store.maps().await.unwrap(), vec![summary]);
        assert!(store.delete_map(map.id).await.unwrap());
        assert!(!store.delete_map(map.id).await.unwrap());
        assert!(store.map(map.id).await.unwrap().is_none());
        let orphans: i64 = sqlx::query("select count(*) from map_chunks")
            .fetch_one(&store.pool)
            .await
            .unwrap()
            .get(0);
        assert_eq!(orphans, 0);
    }

    #[tokio::test]
    async fn a_grid_whose_size_does_not_match_is_refused() {
        let (_dir, store) = temp_store().await;
        let mut map = sample(4, 4);
        map.grid.cells.pop();
        assert!(store.save_map(&map).await.is_err());
        assert!(store.maps().await.unwrap().is_empty());
    }
}
