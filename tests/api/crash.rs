//! Nothing committed is lost: the real `dikslam serve` maps simulator frames, saves a reference
//! map (keyframes with their signatures), keeps taking frames and is SIGKILLed while one is in
//! flight; restarted on the same database, it still has the map, bit for bit, and every
//! acknowledged pose.

use crate::sim_frames::{SimPost, render, sim_options};
use dikslam::service::client::Client;
use dikslam::service::{FrameAck, MapInfo, PoseEntry};
use dikslam::sim::{Scenario, ScenarioKind};
use dikslam::store::{Durability, MapId, Store, StoredReferenceMap};
use serde_json::json;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

/// Frames posted before the map is saved, and acknowledged ones after it before the kill.
const BEFORE_SAVE: usize = 14;
const AFTER_SAVE: usize = 6;

/// Starts `dikslam serve` on a free port; returns the process and its base URL.
fn start_server(db: &Path) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dikslam"))
        .args(["serve", "--bind", "127.0.0.1:0", "--db"])
        .arg(db)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap_or_else(|| panic!("no address in {line:?}"))
        .to_owned();
    (child, url)
}

/// The stored reference map, read straight from the database file.
async fn stored_map(db: &Path, id: &str) -> StoredReferenceMap {
    let store = Store::open(db, Durability::Normal).await.unwrap();
    let map = store.map(id.parse::<MapId>().unwrap()).await.unwrap();
    store.close().await;
    map.unwrap_or_else(|| panic!("map {id} is not in the database"))
}

/// Every keyframe's signature as raw bits, so "intact" means bit-identical.
fn signature_bits(map: &StoredReferenceMap) -> Vec<Vec<u32>> {
    map.keyframes
        .iter()
        .map(|k| {
            let sig = k
                .signature
                .as_ref()
                .expect("a keyframe without its signature");
            sig.values().iter().map(|v| v.to_bits()).collect()
        })
        .collect()
}

/// The trajectory entry an acknowledgement promises.
fn pose_entry(ack: FrameAck) -> PoseEntry {
    PoseEntry {
        seq: ack.seq,
        stamp: ack.stamp,
        pose: ack.pose,
        camera_pose: ack.camera_pose,
        status: ack.status,
    }
}

/// Posts `frames` one after the other from a task, sending each acknowledgement on.
fn keep_posting(
    client: Client,
    id: String,
    frames: Vec<SimPost>,
) -> (
    tokio::task::JoinHandle<()>,
    tokio::sync::mpsc::UnboundedReceiver<PoseEntry>,
) {
    let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
    let task = tokio::spawn(async move {
        for f in &frames {
            let Ok(ack) = client.post_frame(&id, &f.frame).await else {
                return;
            };
            let entry = pose_entry(ack);
            if tx.send(entry).is_err() {
                return;
            }
        }
    });
    (task, rx)
}

#[tokio::test]
async fn a_killed_server_keeps_the_saved_map_and_every_acknowledged_pose() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("crash.db");
    let run = Scenario::new(
        ScenarioKind::Static,
        &sim_options(3, BEFORE_SAVE + AFTER_SAVE + 10),
    )
    .unwrap();
    let mut frames = render(&run, 0).await;
    let later = frames.split_off(BEFORE_SAVE);
    let (mut child, base) = start_server(&db);
    let client = Client::new(base.clone());
    let id = client
        .create_session(&json!({"name": "crash", "config": {"sensors": run.sensor_config()}}))
        .await
        .unwrap()
        .id;

    let mut acked: BTreeMap<u64, PoseEntry> = BTreeMap::new();
    for f in &frames {
        let ack = client.post_frame(&id, &f.frame).await.unwrap();
        let entry = pose_entry(ack);
        acked.insert(entry.seq, entry);
    }
    let map: MapInfo = client.save_map(&id, "before-the-crash").await.unwrap();
    assert!(map.keyframe_count >= 3, "{map:?}");
    let pgm = client
        .get_bytes(&format!("/v1/maps/{}/image?format=pgm", map.id))
        .await
        .unwrap();
    let saved = stored_map(&db, &map.id).await;
    assert_eq!(saved.keyframes.len() as u64, map.keyframe_count);

    // Frames keep coming; the server dies after a few more answers, with the next in flight.
    let (poster, mut rx) = keep_posting(client.clone(), id.clone(), later);
    for _ in 0..AFTER_SAVE {
        let entry = rx.recv().await.unwrap();
        acked.insert(entry.seq, entry);
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    poster.abort();
    while let Ok(entry) = rx.try_recv() {
        acked.insert(entry.seq, entry);
    }

    let (mut child, base) = start_server(&db);
    let client = Client::new(base);
    let stored: BTreeMap<u64, PoseEntry> = client
        .trajectory(&id)
        .await
        .unwrap()
        .into_iter()
        .map(|p| (p.seq, p))
        .collect();
    for (seq, entry) in &acked {
        assert_eq!(
            stored.get(seq),
            Some(entry),
            "acknowledged frame {seq} lost or changed"
        );
    }
    // Stored sequence numbers have no holes: a batch is committed whole or not at all.
    assert!(stored.keys().copied().eq(0..stored.len() as u64));
    let info: serde_json::Value = client.get(&format!("/v1/sessions/{id}")).await.unwrap();
    assert_eq!(info["state"], "interrupted");

    // The saved map: same metadata, same grid, same keyframes with bit-identical signatures.
    let after: MapInfo = client.get(&format!("/v1/maps/{}", map.id)).await.unwrap();
    assert_eq!(after, map);
    let pgm_after = client
        .get_bytes(&format!("/v1/maps/{}/image?format=pgm", map.id))
        .await
        .unwrap();
    assert_eq!(pgm_after, pgm, "the stored grid changed");
    child.kill().unwrap();
    child.wait().unwrap();
    let reloaded = stored_map(&db, &map.id).await;
    assert_eq!(reloaded, saved);
    assert_eq!(signature_bits(&reloaded), signature_bits(&saved));
}
