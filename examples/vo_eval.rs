//! Runs RGB-D odometry (§7) alone over a dataset folder (TUM or the simulator's) and writes the
//! camera trajectory in TUM format, for `dikslam eval ate|rpe` against the folder's ground
//! truth; prints how many frames tracked, were lost, and the time per frame.
//!
//! Run: `cargo run --release --example vo_eval -- DATASET -o vo.tum [--frames N]`

use anyhow::{Context, Result};
use clap::Parser;
use dikslam::datasets::{Format, open};
use dikslam::eval::{TimedPose, Trajectory};
use dikslam::geometry::Pose3;
use dikslam::vision::{GreyImage, RgbdOdometry, RgbdOdometryConfig, TrackStatus};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Parser, Debug)]
struct Args {
    dataset: PathBuf,
    #[arg(short, long)]
    out: PathBuf,
    /// Stop after this many frames.
    #[arg(long)]
    frames: Option<usize>,
    /// Odometry parameters (JSON of `RgbdOdometryConfig`, missing fields default).
    #[arg(long)]
    config: Option<String>,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let data = open(&args.dataset, Format::Auto)?;
    let sensors = data.sensor_config();
    let start = data
        .reference()?
        .and_then(|r| r.poses.first().map(|p| p.pose))
        .unwrap_or_else(Pose3::identity);
    let config: RgbdOdometryConfig = match &args.config {
        Some(json) => serde_json::from_str(json).context("parsing --config")?,
        None => RgbdOdometryConfig::default(),
    };
    let mut vo = RgbdOdometry::new(config, sensors.camera, start);
    let mut poses = Vec::new();
    let (mut ok, mut lost, mut inliers, mut secs) = (0usize, 0usize, 0usize, 0.0f64);
    for frame in data.frames()?.take(args.frames.unwrap_or(usize::MAX)) {
        let frame = frame?;
        let (Some(rgb), Some(depth)) = (&frame.rgb, &frame.depth) else {
            continue;
        };
        let t0 = Instant::now();
        let track = vo.track(&GreyImage::from_rgb(rgb), depth, frame.stamp);
        secs += t0.elapsed().as_secs_f64();
        match track.status {
            TrackStatus::Ok => {
                ok += 1;
                inliers += track.inliers;
            }
            TrackStatus::Lost => lost += 1,
            TrackStatus::Started => {}
        }
        poses.push(TimedPose {
            stamp: frame.stamp,
            pose: track.camera,
        });
    }
    let n = poses.len();
    Trajectory { poses }
        .write_tum(&args.out)
        .with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "frames {n}, tracked {ok}, lost {lost}, mean inliers {:.0}, {:.2} ms per frame",
        inliers as f64 / ok.max(1) as f64,
        1e3 * secs / n.max(1) as f64
    );
    Ok(())
}
