//! Simulator frames for the API tests: small runs of the built-in building, rendered and
//! encoded off the async threads, posted through `service::client` as a robot would.

use dikslam::geometry::Pose2;
use dikslam::service::FrameAck;
use dikslam::service::client::{Client, EncodedFrame};
use dikslam::sim::{Resolution, SimOptions, SimRun};

/// A frame ready to post, with the true base pose (world frame) behind it.
pub struct SimPost {
    pub truth_world: Pose2,
    pub frame: EncodedFrame,
}

/// The options of the tests' runs: `frames` frames at 1 Hz, 160×120, seeded.
pub fn sim_options(seed: u64, frames: usize) -> SimOptions {
    SimOptions {
        seed,
        frames: Some(frames),
        rate_hz: 1.0,
        resolution: Resolution {
            width: 160,
            height: 120,
        },
        ..SimOptions::default()
    }
}

/// Renders and encodes frames `from..` of `run` (the skipped ones are rendered too: the wheel
/// odometry integrates over them).
pub async fn render(run: &SimRun, from: usize) -> Vec<SimPost> {
    let run = run.clone();
    tokio::task::spawn_blocking(move || {
        run.frames()
            .skip(from)
            .map(|f| {
                let f = f.unwrap();
                SimPost {
                    truth_world: f.base_truth,
                    frame: EncodedFrame::from_frame(&f.frame).unwrap(),
                }
            })
            .collect()
    })
    .await
    .unwrap()
}

/// Posts `frames` to `session` one by one; each answer with the frame's true pose.
pub async fn post_all(
    client: &Client,
    session: &str,
    frames: &[SimPost],
) -> Vec<(Pose2, FrameAck)> {
    let mut out = Vec::with_capacity(frames.len());
    for f in frames {
        let ack = client.post_frame(session, &f.frame).await.unwrap();
        out.push((f.truth_world, ack));
    }
    out
}
