//! Drives one simulator run through the HTTP API: a blocking thread renders and encodes the
//! frames while the async side posts them one by one and keeps each answer with its truth.

use super::DemoError;
use crate::geometry::Pose2;
use crate::service::TimingDto;
use crate::service::client::{Client, EncodedFrame};
use crate::sim::SimRun;
use serde_json::Value;
use std::time::Instant;

/// Frames rendered ahead of the poster.
const LOOKAHEAD_FRAMES: usize = 4;

/// One posted frame: the truth behind it and the server's answer.
#[derive(Debug, Clone)]
pub struct FrameRecord {
    pub index: usize,
    pub stamp: f64,
    /// True base pose in the world frame.
    pub truth_world: Pose2,
    /// The engine's base pose in its map frame.
    pub pose: Pose2,
    pub status: String,
    /// The engine's events of this frame, each with a `kind`.
    pub events: Vec<Value>,
    /// Round trip of the POST, milliseconds.
    pub latency_ms: f64,
    /// The engine's own time for the frame (its `total` stage), milliseconds.
    pub engine_ms: f64,
    /// The engine's time per stage, milliseconds.
    pub stages: Vec<TimingDto>,
}

impl FrameRecord {
    /// The engine flagged a kidnap here: an event, or a kidnapped/lost status.
    pub fn kidnap_flag(&self) -> bool {
        self.status == "kidnapped"
            || self.status == "lost"
            || self.events.iter().any(|e| e["kind"] == "kidnap_detected")
    }
}

/// A whole run as it went through the server.
#[derive(Debug, Clone)]
pub struct DrivenRun {
    pub frames: Vec<FrameRecord>,
    /// Wall time from the first render to the last answer, seconds.
    pub wall_s: f64,
    /// Time the renderer spent on rendering and PNG encoding, seconds.
    pub render_s: f64,
}

type Rendered = Result<(usize, Pose2, EncodedFrame), DemoError>;

/// Posts every frame of `run` to `session`, in order, and waits for each answer.
pub async fn drive(
    client: &Client,
    session: &str,
    run: &SimRun,
    progress: &dyn Fn(usize, usize),
) -> Result<DrivenRun, DemoError> {
    let started = Instant::now();
    let (tx, mut rx) = tokio::sync::mpsc::channel::<Rendered>(LOOKAHEAD_FRAMES);
    let owned = run.clone();
    let renderer = tokio::task::spawn_blocking(move || {
        let mut busy_s = 0.0;
        let mut frames = owned.frames();
        loop {
            let t0 = Instant::now();
            let Some(f) = frames.next() else { break };
            let item = f.map_err(DemoError::from).and_then(|f| {
                let enc = EncodedFrame::from_frame(&f.frame)?;
                Ok((f.index, f.base_truth, enc))
            });
            busy_s += t0.elapsed().as_secs_f64();
            let failed = item.is_err();
            if tx.blocking_send(item).is_err() || failed {
                break;
            }
        }
        busy_s
    });
    let total = run.len();
    let mut frames = Vec::with_capacity(total);
    while let Some(item) = rx.recv().await {
        let (index, truth_world, enc) = item?;
        let t0 = Instant::now();
        let ack = client.post_frame(session, &enc).await?;
        let latency_ms = t0.elapsed().as_secs_f64() * 1e3;
        frames.push(FrameRecord {
            index,
            stamp: ack.stamp,
            truth_world,
            pose: Pose2::new(ack.pose.x, ack.pose.y, ack.pose.theta),
            status: ack.status,
            events: ack.events,
            latency_ms,
            engine_ms: ack
                .timings
                .iter()
                .find(|t| t.stage == "total")
                .map_or(0.0, |t| t.ms),
            stages: ack.timings,
        });
        progress(frames.len(), total);
    }
    let render_s = renderer.await.map_err(|e| DemoError::Task(e.to_string()))?;
    Ok(DrivenRun {
        frames,
        wall_s: started.elapsed().as_secs_f64(),
        render_s,
    })
}
