//! Sessions and what they acknowledge: poses, events and keyframes, written in batches.

use super::codec::{decode_scan, decode_signature, encode_scan, encode_signature};
use super::{
    CameraPose, EventRecord, FrameWrite, KeyframeRecord, MapId, PoseRecord, SessionId,
    SessionRecord, SessionState, Store, StoreError, now_unix_s, to_u32, to_u64,
};
use crate::geometry::Pose2;
use sqlx::sqlite::SqliteRow;
use sqlx::{Row, Sqlite, Transaction};

impl Store {
    /// Records a new open session.
    pub async fn create_session(
        &self,
        id: SessionId,
        name: &str,
        mode: &str,
        reference_map_id: Option<MapId>,
        config_json: &str,
    ) -> Result<SessionRecord, StoreError> {
        let created = now_unix_s();
        sqlx::query(
            "insert into sessions (id, name, mode, reference_map_id, config_json, state, created_at_unix_s)
             values (?, ?, ?, ?, ?, 'open', ?)",
        )
        .bind(id.to_string())
        .bind(name)
        .bind(mode)
        .bind(reference_map_id.map(|m| m.to_string()))
        .bind(config_json)
        .bind(created)
        .execute(&self.pool)
        .await?;
        Ok(SessionRecord {
            id,
            name: name.to_owned(),
            mode: mode.to_owned(),
            reference_map_id,
            config_json: config_json.to_owned(),
            state: SessionState::Open,
            created_at_unix_s: created,
            closed_at_unix_s: None,
            frame_count: 0,
            last_stamp_s: None,
        })
    }

    /// Marks every session still open as interrupted (called at start-up: their engines are gone).
    pub async fn interrupt_open_sessions(&self) -> Result<u64, StoreError> {
        let done = sqlx::query(
            "update sessions set state = 'interrupted', closed_at_unix_s = ? where state = 'open'",
        )
        .bind(now_unix_s())
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected())
    }

    /// Marks a session closed.
    pub async fn close_session(&self, id: SessionId) -> Result<(), StoreError> {
        sqlx::query("update sessions set state = 'closed', closed_at_unix_s = ? where id = ?")
            .bind(now_unix_s())
            .bind(id.to_string())
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// Marks one session interrupted (its engine stopped without a close).
    pub async fn interrupt_session(&self, id: SessionId) -> Result<(), StoreError> {
        sqlx::query(
            "update sessions set state = 'interrupted', closed_at_unix_s = ? where id = ? and state = 'open'",
        )
        .bind(now_unix_s())
        .bind(id.to_string())
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// One session, if it exists.
    pub async fn session(&self, id: SessionId) -> Result<Option<SessionRecord>, StoreError> {
        let row = sqlx::query("select * from sessions where id = ?")
            .bind(id.to_string())
            .fetch_optional(&self.pool)
            .await?;
        row.map(|r| session_from_row(&r)).transpose()
    }

    /// All sessions, oldest first.
    pub async fn sessions(&self) -> Result<Vec<SessionRecord>, StoreError> {
        let rows = sqlx::query("select * from sessions order by created_at_unix_s, id")
            .fetch_all(&self.pool)
            .await?;
        rows.iter().map(session_from_row).collect()
    }

    /// Writes a batch of acknowledged frames of one session in a single transaction, with the
    /// session's configuration when it changed (its stages settled on a first frame).
    pub async fn append_frames(
        &self,
        id: SessionId,
        frames: &[FrameWrite],
        config_json: Option<&str>,
    ) -> Result<(), StoreError> {
        let Some(last) = frames.last() else {
            return Ok(());
        };
        let sid = id.to_string();
        let mut tx = self.pool.begin().await?;
        if let Some(config) = config_json {
            sqlx::query("update sessions set config_json = ? where id = ?")
                .bind(config)
                .bind(&sid)
                .execute(&mut *tx)
                .await?;
        }
        for f in frames {
            insert_pose(&mut tx, &sid, &f.pose).await?;
            for (kind, body) in &f.events {
                sqlx::query(
                    "insert into events (session_id, seq, stamp_s, kind, body_json) values (?, ?, ?, ?, ?)",
                )
                .bind(&sid)
                .bind(f.pose.seq as i64)
                .bind(f.pose.stamp_s)
                .bind(kind)
                .bind(body)
                .execute(&mut *tx)
                .await?;
            }
            for k in &f.keyframes {
                insert_keyframe(
                    &mut tx,
                    "insert or replace into keyframes (session_id, idx, stamp_s, x_m, y_m, theta_rad,
                     mount_x_m, mount_y_m, mount_theta_rad, scan, signature)
                     values (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    &sid,
                    k,
                )
                .await?;
            }
        }
        sqlx::query("update sessions set frame_count = ?, last_stamp_s = ? where id = ?")
            .bind(last.pose.seq as i64 + 1)
            .bind(last.pose.stamp_s)
            .bind(&sid)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(())
    }

    /// Every acknowledged pose of a session, in order.
    pub async fn trajectory(&self, id: SessionId) -> Result<Vec<PoseRecord>, StoreError> {
        let rows = sqlx::query("select * from poses where session_id = ? order by seq")
            .bind(id.to_string())
            .fetch_all(&self.pool)
            .await?;
        rows.iter().map(pose_from_row).collect()
    }

    /// The last acknowledged pose of a session.
    pub async fn last_pose(&self, id: SessionId) -> Result<Option<PoseRecord>, StoreError> {
        let row = sqlx::query("select * from poses where session_id = ? order by seq desc limit 1")
            .bind(id.to_string())
            .fetch_optional(&self.pool)
            .await?;
        row.map(|r| pose_from_row(&r)).transpose()
    }

    /// A session's events after event id `after_id` (0 for all), oldest first, at most `limit`.
    pub async fn events(
        &self,
        id: SessionId,
        after_id: i64,
        limit: u32,
    ) -> Result<Vec<EventRecord>, StoreError> {
        let rows =
            sqlx::query("select * from events where session_id = ? and id > ? order by id limit ?")
                .bind(id.to_string())
                .bind(after_id)
                .bind(i64::from(limit))
                .fetch_all(&self.pool)
                .await?;
        rows.iter()
            .map(|r| {
                Ok(EventRecord {
                    id: r.try_get("id")?,
                    seq: to_u64(r.try_get("seq")?),
                    stamp_s: r.try_get("stamp_s")?,
                    kind: r.try_get("kind")?,
                    body_json: r.try_get("body_json")?,
                })
            })
            .collect()
    }

    /// A session's keyframes, in order.
    pub async fn session_keyframes(
        &self,
        id: SessionId,
    ) -> Result<Vec<KeyframeRecord>, StoreError> {
        let rows = sqlx::query("select * from keyframes where session_id = ? order by idx")
            .bind(id.to_string())
            .fetch_all(&self.pool)
            .await?;
        rows.iter().map(keyframe_from_row).collect()
    }
}

async fn insert_pose(
    tx: &mut Transaction<'_, Sqlite>,
    sid: &str,
    p: &PoseRecord,
) -> Result<(), StoreError> {
    let c = &p.camera;
    sqlx::query(
        "insert into poses (session_id, seq, stamp_s, x_m, y_m, theta_rad, status,
                            cam_tx, cam_ty, cam_tz, cam_qx, cam_qy, cam_qz, cam_qw)
         values (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(sid)
    .bind(p.seq as i64)
    .bind(p.stamp_s)
    .bind(p.pose.x)
    .bind(p.pose.y)
    .bind(p.pose.theta)
    .bind(&p.status)
    .bind(c.tx)
    .bind(c.ty)
    .bind(c.tz)
    .bind(c.qx)
    .bind(c.qy)
    .bind(c.qz)
    .bind(c.qw)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

fn parse_id<T: std::str::FromStr>(what: &'static str, s: &str) -> Result<T, StoreError> {
    s.parse()
        .map_err(|_| StoreError::corrupt(what, format!("bad id {s:?}")))
}

fn session_from_row(r: &SqliteRow) -> Result<SessionRecord, StoreError> {
    let id: String = r.try_get("id")?;
    let map: Option<String> = r.try_get("reference_map_id")?;
    let state: String = r.try_get("state")?;
    Ok(SessionRecord {
        id: parse_id("session id", &id)?,
        name: r.try_get("name")?,
        mode: r.try_get("mode")?,
        reference_map_id: map.map(|m| parse_id("map id", &m)).transpose()?,
        config_json: r.try_get("config_json")?,
        state: SessionState::parse(&state),
        created_at_unix_s: r.try_get("created_at_unix_s")?,
        closed_at_unix_s: r.try_get("closed_at_unix_s")?,
        frame_count: to_u64(r.try_get("frame_count")?),
        last_stamp_s: r.try_get("last_stamp_s")?,
    })
}

fn pose_from_row(r: &SqliteRow) -> Result<PoseRecord, StoreError> {
    Ok(PoseRecord {
        seq: to_u64(r.try_get("seq")?),
        stamp_s: r.try_get("stamp_s")?,
        pose: Pose2 {
            x: r.try_get("x_m")?,
            y: r.try_get("y_m")?,
            theta: r.try_get("theta_rad")?,
        },
        status: r.try_get("status")?,
        camera: CameraPose {
            tx: r.try_get("cam_tx")?,
            ty: r.try_get("cam_ty")?,
            tz: r.try_get("cam_tz")?,
            qx: r.try_get("cam_qx")?,
            qy: r.try_get("cam_qy")?,
            qz: r.try_get("cam_qz")?,
            qw: r.try_get("cam_qw")?,
        },
    })
}

/// Runs one keyframe insert; `sql` names the table (a session's or a map's) and binds the owner id first.
pub(super) async fn insert_keyframe(
    tx: &mut Transaction<'_, Sqlite>,
    sql: &'static str,
    owner_id: &str,
    k: &KeyframeRecord,
) -> Result<(), StoreError> {
    sqlx::query(sql)
        .bind(owner_id)
        .bind(i64::from(k.idx))
        .bind(k.stamp_s)
        .bind(k.pose.x)
        .bind(k.pose.y)
        .bind(k.pose.theta)
        .bind(k.sensor_mount.x)
        .bind(k.sensor_mount.y)
        .bind(k.sensor_mount.theta)
        .bind(encode_scan(&k.scan))
        .bind(encode_signature(k.signature.as_ref()))
        .execute(&mut **tx)
        .await?;
    Ok(())
}

pub(super) fn keyframe_from_row(r: &SqliteRow) -> Result<KeyframeRecord, StoreError> {
    let scan: Vec<u8> = r.try_get("scan")?;
    let sig: Vec<u8> = r.try_get("signature")?;
    Ok(KeyframeRecord {
        idx: to_u32(r.try_get("idx")?),
        stamp_s: r.try_get("stamp_s")?,
        pose: Pose2 {
            x: r.try_get("x_m")?,
            y: r.try_get("y_m")?,
            theta: r.try_get("theta_rad")?,
        },
        sensor_mount: Pose2 {
            x: r.try_get("mount_x_m")?,
            y: r.try_get("mount_y_m")?,
            theta: r.try_get("mount_theta_rad")?,
        },
        scan: decode_scan(&scan)?,
        signature: decode_signature(&sig)?,
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_support::temp_store;
    use super::*;
    use crate::sensors::Scan;

    fn frame(seq: u64, x: f64) -> FrameWrite {
        FrameWrite {
            pose: PoseRecord {
                seq,
                stamp_s: seq as f64 * 0.1,
                pose: Pose2::new(x, -x, 0.25),
                status: "tracking".into(),
                camera: CameraPose {
                    tx: x,
                    ty: -x,
                    tz: 0.5,
                    qx: 0.0,
                    qy: 0.0,
                    qz: 0.0,
                    qw: 1.0,
                },
            },
            events: if seq == 1 {
                vec![(
                    "kidnap_detected".into(),
                    r#"{"kind":"kidnap_detected"}"#.into(),
                )]
            } else {
                vec![]
            },
            keyframes: if seq == 0 {
                vec![KeyframeRecord {
                    idx: 0,
                    stamp_s: 0.0,
                    pose: Pose2::identity(),
                    sensor_mount: Pose2::new(0.1, 0.0, 0.0),
                    scan: Scan::new(0.0, 0.2, 0.1, 0.1, 5.0, &[1.0, 2.0, 9.0]).unwrap(),
                    signature: None,
                }]
            } else {
                vec![]
            },
        }
    }

    #[tokio::test]
    async fn batches_are_read_back_in_order_and_interrupted_on_restart() {
        let (dir, store) = temp_store().await;
        let id = SessionId::new_random();
        store
            .create_session(id, "a", "mapping", None, "{}")
            .await
            .unwrap();
        store
            .append_frames(id, &[frame(0, 0.0), frame(1, 1.0)], None)
            .await
            .unwrap();
        store
            .append_frames(id, &[frame(2, 2.0)], Some(r#"{"settled":true}"#))
            .await
            .unwrap();
        let traj = store.trajectory(id).await.unwrap();
        assert_eq!(traj.len(), 3);
        assert_eq!(traj[2], frame(2, 2.0).pose);
        assert_eq!(store.last_pose(id).await.unwrap(), Some(traj[2].clone()));
        let ev = store.events(id, 0, 100).await.unwrap();
        assert_eq!((ev.len(), ev[0].seq), (1, 1));
        assert_eq!(
            store.session_keyframes(id).await.unwrap(),
            frame(0, 0.0).keyframes
        );
        let rec = store.session(id).await.unwrap().unwrap();
        assert_eq!((rec.frame_count, rec.last_stamp_s), (3, Some(0.2)));
        assert_eq!(rec.config_json, r#"{"settled":true}"#);
        store.close().await;

        let again = Store::open(&dir.path().join("t.db"), super::super::Durability::Normal)
            .await
            .unwrap();
        assert_eq!(again.interrupt_open_sessions().await.unwrap(), 1);
        let rec = again.session(id).await.unwrap().unwrap();
        assert_eq!(rec.state, SessionState::Interrupted);
        assert_eq!(again.trajectory(id).await.unwrap(), traj);
    }

    #[tokio::test]
    async fn a_failed_batch_writes_nothing() {
        let (_dir, store) = temp_store().await;
        let id = SessionId::new_random();
        store
            .create_session(id, "a", "mapping", None, "{}")
            .await
            .unwrap();
        store
            .append_frames(id, &[frame(0, 0.0)], None)
            .await
            .unwrap();
        // seq 1 is fine, the repeated seq 0 violates the primary key: the whole batch rolls back.
        let err = store
            .append_frames(
                id,
                &[frame(1, 1.0), frame(0, 5.0)],
                Some(r#"{"lost":true}"#),
            )
            .await;
        assert!(err.is_err());
        assert_eq!(store.trajectory(id).await.unwrap().len(), 1);
        let rec = store.session(id).await.unwrap().unwrap();
        assert_eq!(rec.config_json, "{}");
        assert!(store.events(id, 0, 10).await.unwrap().is_empty());
    }
}
