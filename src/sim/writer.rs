//! Writes a run as a dataset folder in TUM layout plus the simulator's own files:
//! `rgb/`, `depth/`, `rgb.txt`, `depth.txt`, `groundtruth.txt` (camera, TUM), `groundtruth_base.txt`
//! (base, TUM with z = 0), `odometry.txt` (`stamp x y theta`), `scans.txt`, `masks/shadow/`,
//! `masks/highlight/`, `events.json`, `calibration.json` and `world.json`.

use super::odometry::OdometryModel;
use super::render::lidar::LIDAR_HEIGHT_M;
use super::{SimError, SimRun};
use crate::geometry::Pose3;
use crate::sensors::{Scan, SensorConfig};
use image::{DynamicImage, ImageFormat};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// The sensor description of a simulator folder (calibration.json).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Camera intrinsics and mount, depth scale (5000 units per metre), lidar beam layout.
    pub sensors: SensorConfig,
    pub depth_scale: f32,
    pub lidar_height_m: f64,
    pub rate_hz: f64,
    pub odometry: OdometryModel,
}

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriteSummary {
    pub frames: usize,
    pub bytes: u64,
}

/// The file name (without folder) of frame stamps: six decimals, like TUM.
pub fn stamp_name(stamp: f64) -> String {
    format!("{stamp:.6}")
}

fn write(path: &Path, bytes: &[u8], total: &mut u64) -> Result<(), SimError> {
    std::fs::write(path, bytes).map_err(|e| SimError::io(path, e))?;
    *total += bytes.len() as u64;
    Ok(())
}

fn png(img: DynamicImage) -> Result<Vec<u8>, SimError> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, ImageFormat::Png)
        .map_err(|e| SimError::Encode(e.to_string()))?;
    Ok(out.into_inner())
}

/// A TUM pose line.
pub fn tum_line(stamp: f64, p: &Pose3) -> String {
    let t = p.translation;
    let q = p.rotation.quaternion();
    format!(
        "{} {:.6} {:.6} {:.6} {:.9} {:.9} {:.9} {:.9}\n",
        stamp_name(stamp),
        t.x,
        t.y,
        t.z,
        q.i,
        q.j,
        q.k,
        q.w
    )
}

/// A scans.txt line: `stamp angle_min angle_increment range_min range_max n r_0 … r_{n−1}`,
/// `inf` for no return.
pub fn scan_line(stamp: f64, s: &Scan) -> String {
    let mut line = format!(
        "{} {} {} {} {} {}",
        stamp_name(stamp),
        s.angle_min_rad,
        s.angle_increment_rad,
        s.range_min_m,
        s.range_max_m,
        s.len()
    );
    for r in &s.ranges_m {
        match r {
            Some(r) => {
                let _ = write!(line, " {r:.4}");
            }
            None => line.push_str(" inf"),
        }
    }
    line.push('\n');
    line
}

/// Writes every frame of `run` into `dir` (created if needed). `progress(done, total)` is
/// called after each frame.
pub fn write_run(
    run: &SimRun,
    dir: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<WriteSummary, SimError> {
    for sub in ["rgb", "depth", "masks/shadow", "masks/highlight"] {
        let p = dir.join(sub);
        std::fs::create_dir_all(&p).map_err(|e| SimError::io(&p, e))?;
    }
    let mut bytes = 0u64;
    let mut rgb_txt = String::from("# color images\n# file: 'dikslam sim'\n# timestamp filename\n");
    let mut depth_txt = String::from("# depth maps\n# file: 'dikslam sim'\n# timestamp filename\n");
    let mut gt =
        String::from("# ground truth trajectory (camera)\n# timestamp tx ty tz qx qy qz qw\n");
    let mut gt_base =
        String::from("# ground truth trajectory (base)\n# timestamp tx ty tz qx qy qz qw\n");
    let mut odo = String::from("# wheel odometry\n# timestamp x y theta\n");
    let mut scans = String::from(
        "# lidar scans\n# timestamp angle_min angle_increment range_min range_max n ranges... (inf = no return)\n",
    );
    let total = run.len();
    for f in run.frames() {
        let f = f?;
        let stamp = f.frame.stamp;
        let name = format!("{}.png", stamp_name(stamp));
        if let Some(rgb) = &f.frame.rgb {
            write(
                &dir.join("rgb").join(&name),
                &png(DynamicImage::ImageRgb8(rgb.clone()))?,
                &mut bytes,
            )?;
            let _ = writeln!(rgb_txt, "{} rgb/{name}", stamp_name(stamp));
        }
        if let Some(depth) = &f.frame.depth {
            write(&dir.join("depth").join(&name), &depth.to_png()?, &mut bytes)?;
            let _ = writeln!(depth_txt, "{} depth/{name}", stamp_name(stamp));
        }
        write(
            &dir.join("masks/shadow").join(&name),
            &png(DynamicImage::ImageLuma8(f.shadow_mask.clone()))?,
            &mut bytes,
        )?;
        write(
            &dir.join("masks/highlight").join(&name),
            &png(DynamicImage::ImageLuma8(f.highlight_mask.clone()))?,
            &mut bytes,
        )?;
        gt.push_str(&tum_line(stamp, &f.camera_truth));
        gt_base.push_str(&tum_line(stamp, &f.base_truth.to_pose3()));
        if let Some(o) = &f.frame.odometry {
            let _ = writeln!(
                odo,
                "{} {:.6} {:.6} {:.6}",
                stamp_name(stamp),
                o.pose.x,
                o.pose.y,
                o.pose.theta
            );
        }
        if let Some(s) = &f.frame.scan {
            scans.push_str(&scan_line(stamp, s));
        }
        progress(f.index + 1, total);
    }
    let calibration = Calibration {
        sensors: run.sensor_config(),
        depth_scale: run.sensor_config().depth_scale,
        lidar_height_m: LIDAR_HEIGHT_M,
        rate_hz: run.options().rate_hz,
        odometry: run.options().odometry,
    };
    for (file, text) in [
        ("rgb.txt", rgb_txt),
        ("depth.txt", depth_txt),
        ("groundtruth.txt", gt),
        ("groundtruth_base.txt", gt_base),
        ("odometry.txt", odo),
        ("scans.txt", scans),
        ("events.json", to_json(run.truth())?),
        ("calibration.json", to_json(&calibration)?),
        ("world.json", run.world().to_json()?),
    ] {
        write(&dir.join(file), text.as_bytes(), &mut bytes)?;
    }
    Ok(WriteSummary {
        frames: total,
        bytes,
    })
}

/// Pretty JSON of a value.
fn to_json<T: Serialize>(v: &T) -> Result<String, SimError> {
    serde_json::to_string_pretty(v).map_err(|e| SimError::Encode(e.to_string()))
}
