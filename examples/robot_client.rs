//! A robot client: posts a dataset folder (TUM RGB-D, CARMEN log, or a simulator folder) to a
//! running `dikslam serve`, frame by frame, and prints what the server answers.
//!
//! cargo run --release --example robot_client -- DATASET [--url http://127.0.0.1:8080]

use dikslam::datasets::{self, Format};
use dikslam::service::client::{Client, EncodedFrame};
use serde_json::json;
use std::path::PathBuf;

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let mut argv = std::env::args().skip(1);
    let mut path = None;
    let mut url = "http://127.0.0.1:8080".to_owned();
    while let Some(a) = argv.next() {
        match a.as_str() {
            "--url" => url = argv.next().unwrap_or(url),
            _ => path = Some(PathBuf::from(a)),
        }
    }
    let Some(path) = path else {
        anyhow::bail!("usage: robot_client DATASET [--url URL]");
    };
    let dataset = datasets::open(&path, Format::Auto)?;
    let client = Client::new(url);
    // The session is told the dataset's sensors, so the server validates frames against them.
    let session = client
        .create_session(&json!({
            "name": path.display().to_string(),
            "config": {"sensors": dataset.sensor_config()},
        }))
        .await?;
    println!("session {}", session.id);
    let mut count = 0usize;
    for frame in dataset.frames()? {
        let encoded = EncodedFrame::from_frame(&frame?)?;
        let ack = client.post_frame(&session.id, &encoded).await?;
        count += 1;
        if count % 50 == 1 || !ack.events.is_empty() {
            println!(
                "frame {:>5} t={:.3} pose ({:.3}, {:.3}, {:.3}) {} {:?}",
                ack.seq, ack.stamp, ack.pose.x, ack.pose.y, ack.pose.theta, ack.status, ack.events
            );
        }
    }
    let closed = client.close(&session.id, true).await?;
    println!(
        "posted {count} frames; session {}; map saved: {}",
        closed.session.state,
        closed.map.map_or("no".into(), |m| m.id)
    );
    Ok(())
}
