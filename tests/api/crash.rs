//! Nothing acknowledged is lost: the real `dikslam serve` is SIGKILLed while frames are being
//! posted, restarted on the same database, and every acknowledged pose is there, unchanged.

use crate::helpers::*;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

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

async fn post(client: &reqwest::Client, base: &str, id: &str, i: u32) -> Option<Value> {
    let form = frame_form(
        &meta(f64::from(i) * 0.1, f64::from(i) * 0.05),
        Some(rgb_png(80, 60)),
        Some(depth_png16(80, 60)),
    );
    let resp = client
        .post(format!("{base}/v1/sessions/{id}/frames"))
        .multipart(form)
        .send()
        .await
        .ok()?;
    if resp.status() != 200 {
        return None;
    }
    resp.json().await.ok()
}

#[tokio::test]
async fn a_killed_server_keeps_every_acknowledged_pose() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("crash.db");
    let (mut child, base) = start_server(&db);
    let client = reqwest::Client::new();
    let created: Value = client
        .post(format!("{base}/v1/sessions"))
        .json(&json!({"name": "crash", "config": small_camera_config()}))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let id = created["id"].as_str().unwrap().to_owned();

    let mut acked: BTreeMap<u64, Value> = BTreeMap::new();
    for i in 0..10 {
        let ack = post(&client, &base, &id, i).await.unwrap();
        acked.insert(ack["seq"].as_u64().unwrap(), ack["pose"].clone());
    }
    // Keep posting from four clients at once and kill the server in the middle of it.
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let mut posters = Vec::new();
    for k in 0..4u32 {
        let (client, base, id, tx) = (client.clone(), base.clone(), id.clone(), tx.clone());
        posters.push(tokio::spawn(async move {
            for i in 0..1000u32 {
                match post(&client, &base, &id, 10 + i * 4 + k).await {
                    Some(ack) => {
                        let _ = tx.send(ack);
                    }
                    None if i > 0 => {}
                    None => {}
                }
            }
        }));
    }
    drop(tx);
    let mut during = 0;
    while during < 20 {
        let ack = rx.recv().await.unwrap();
        acked.insert(ack["seq"].as_u64().unwrap(), ack["pose"].clone());
        during += 1;
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    for p in posters {
        p.abort();
    }
    while let Ok(ack) = rx.try_recv() {
        acked.insert(ack["seq"].as_u64().unwrap(), ack["pose"].clone());
    }

    let (mut child, base) = start_server(&db);
    let traj: Value = client
        .get(format!("{base}/v1/sessions/{id}/trajectory"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let stored: BTreeMap<u64, Value> = traj
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["seq"].as_u64().unwrap(), p["pose"].clone()))
        .collect();
    for (seq, pose) in &acked {
        assert_eq!(
            stored.get(seq),
            Some(pose),
            "acknowledged frame {seq} lost or changed"
        );
    }
    // Stored sequence numbers have no holes: a batch is committed whole or not at all.
    assert!(stored.keys().copied().eq(0..stored.len() as u64));
    let info: Value = client
        .get(format!("{base}/v1/sessions/{id}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(info["state"], "interrupted");
    child.kill().unwrap();
    child.wait().unwrap();
}
