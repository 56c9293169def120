//! TUM RGB-D folders: `rgb.txt` and `depth.txt` associated like TUM's `associate.py`, optional
//! `groundtruth.txt` (the reference) and `accelerometer.txt`. Only the lists are read at open;
//! each PNG is decoded when the frame iterator reaches it.

mod lists;

pub use lists::AccelSample;

use super::{Dataset, DatasetError, DatasetInfo};
use crate::eval::{Trajectory, associate_tum};
use crate::geometry::CameraIntrinsics;
use crate::sensors::{Frame, SensorConfig, SensorError, decode_depth_png, decode_rgb};
use lists::{ListedImage, read_accelerometer, read_image_list};
use std::path::{Path, PathBuf};

/// The association window of `associate.py` (strict: |Δt| < 0.02 s).
pub const ASSOCIATION_MAX_DIFF_S: f64 = 0.02;
/// TUM's depth PNGs: 5000 units per metre.
pub const TUM_DEPTH_SCALE: f32 = 5000.0;

/// The files of one frame; either may be missing when the folder lists only one stream.
#[derive(Debug, Clone, PartialEq)]
struct FrameFiles {
    stamp: f64,
    rgb: Option<PathBuf>,
    depth: Option<PathBuf>,
}

/// An opened TUM RGB-D folder.
#[derive(Debug, Clone)]
pub struct TumFolder {
    folder: PathBuf,
    sensors: SensorConfig,
    frames: Vec<FrameFiles>,
    unmatched_rgb: usize,
    unmatched_depth: usize,
    groundtruth: Option<Trajectory>,
    accelerometer: Option<Vec<AccelSample>>,
}

impl TumFolder {
    /// Reads the folder's lists (and ground truth / accelerometer when present); no image yet.
    pub fn open(folder: &Path) -> Result<Self, DatasetError> {
        let list = |name: &str| -> Result<Option<Vec<ListedImage>>, DatasetError> {
            if folder.join(name).is_file() {
                read_image_list(folder, name).map(Some)
            } else {
                Ok(None)
            }
        };
        let (rgb, depth) = (list("rgb.txt")?, list("depth.txt")?);
        let (frames, unmatched_rgb, unmatched_depth) = match (rgb, depth) {
            (Some(rgb), Some(depth)) => associate_lists(&rgb, &depth),
            (Some(rgb), None) => (single_stream(&rgb, true), 0, 0),
            (None, Some(depth)) => (single_stream(&depth, false), 0, 0),
            (None, None) => {
                return Err(DatasetError::invalid(
                    folder,
                    "no rgb.txt or depth.txt: not a TUM RGB-D folder",
                ));
            }
        };
        let gt_path = folder.join("groundtruth.txt");
        let groundtruth = if gt_path.is_file() {
            Some(
                Trajectory::read_tum(&gt_path)
                    .map_err(|e| DatasetError::invalid(folder, e.to_string()))?,
            )
        } else {
            None
        };
        let acc_path = folder.join("accelerometer.txt");
        let accelerometer = if acc_path.is_file() {
            Some(read_accelerometer(&acc_path)?)
        } else {
            None
        };
        Ok(Self {
            folder: folder.to_path_buf(),
            sensors: SensorConfig {
                camera: CameraIntrinsics::kinect_640x480(),
                depth_scale: TUM_DEPTH_SCALE,
                lidar: None,
                ..SensorConfig::default()
            },
            frames,
            unmatched_rgb,
            unmatched_depth,
            groundtruth,
            accelerometer,
        })
    }

    /// Replaces the default Kinect intrinsics (e.g. a per-camera fr1/fr2/fr3 calibration).
    pub fn with_sensors(mut self, sensors: SensorConfig) -> Result<Self, DatasetError> {
        sensors
            .validate()
            .map_err(|e| DatasetError::invalid(&self.folder, e.to_string()))?;
        self.sensors = sensors;
        Ok(self)
    }

    /// Number of frames (associated rgb/depth pairs).
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// The frame times (the rgb stamp of each pair).
    pub fn stamps(&self) -> Vec<f64> {
        self.frames.iter().map(|f| f.stamp).collect()
    }

    /// The Kinect accelerometer samples, when the folder has `accelerometer.txt`.
    pub fn accelerometer(&self) -> Option<&[AccelSample]> {
        self.accelerometer.as_deref()
    }

    /// Mean acceleration over the first `window_s` seconds of the accelerometer (for the
    /// gravity alignment of ALGORITHMS §6 (a)); `None` without samples.
    pub fn initial_acceleration(&self, window_s: f64) -> Option<[f64; 3]> {
        let samples = self.accelerometer.as_deref()?;
        let t0 = samples.first()?.stamp;
        let first: Vec<_> = samples
            .iter()
            .filter(|s| s.stamp - t0 <= window_s)
            .collect();
        let n = first.len() as f64;
        let mut sum = [0.0; 3];
        for s in &first {
            for (acc, v) in sum.iter_mut().zip(s.accel_mps2) {
                *acc += v;
            }
        }
        Some(sum.map(|v| v / n))
    }

    /// Decodes frame `index` (reads and decodes its PNGs now).
    pub fn frame(&self, index: usize) -> Result<Frame, DatasetError> {
        let files = self.frames.get(index).ok_or_else(|| {
            DatasetError::invalid(
                &self.folder,
                format!("frame {index} is past the last of {}", self.len()),
            )
        })?;
        let sensor = |path: &Path| {
            let path = path.to_path_buf();
            move |source: SensorError| DatasetError::Sensor {
                path,
                index,
                source,
            }
        };
        let read = |file: &Path| -> Result<(PathBuf, Vec<u8>), DatasetError> {
            let path = self.folder.join(file);
            let bytes = std::fs::read(&path).map_err(|e| DatasetError::io(&path, e))?;
            Ok((path, bytes))
        };
        let rgb = match &files.rgb {
            Some(f) => {
                let (path, bytes) = read(f)?;
                Some(decode_rgb(&bytes).map_err(sensor(&path))?)
            }
            None => None,
        };
        let depth = match &files.depth {
            Some(f) => {
                let (path, bytes) = read(f)?;
                Some(decode_depth_png(&bytes, self.sensors.depth_scale).map_err(sensor(&path))?)
            }
            None => None,
        };
        Frame::new(files.stamp, None, rgb, depth, None, &self.sensors).map_err(sensor(&self.folder))
    }

    /// What the folder holds.
    pub fn info(&self) -> DatasetInfo {
        let cam = &self.sensors.camera;
        let has_rgb = self.frames.iter().any(|f| f.rgb.is_some());
        let has_depth = self.frames.iter().any(|f| f.depth.is_some());
        let mut sensors = Vec::new();
        if has_rgb {
            sensors.push(format!(
                "rgb: {}×{} PNG, intrinsics fx {} fy {} cx {} cy {}",
                cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy
            ));
        }
        if has_depth {
            sensors.push(format!(
                "depth: {}×{} 16-bit PNG, {} units per metre",
                cam.width, cam.height, self.sensors.depth_scale
            ));
        }
        if let Some(acc) = &self.accelerometer {
            sensors.push(format!("accelerometer: {} samples", acc.len()));
        }
        let mut notes = Vec::new();
        if has_rgb && has_depth {
            notes.push(format!(
                "rgb and depth associated like TUM associate.py (greedy by time difference, |Δt| < {ASSOCIATION_MAX_DIFF_S} s, each image once); a frame's time is its rgb stamp"
            ));
        }
        if self.unmatched_rgb + self.unmatched_depth > 0 {
            notes.push(format!(
                "left out without a partner: {} rgb and {} depth images",
                self.unmatched_rgb, self.unmatched_depth
            ));
        }
        notes.push(match &self.groundtruth {
            Some(gt) => format!("reference: groundtruth.txt, {} poses", gt.len()),
            None => "no groundtruth.txt".into(),
        });
        notes.push("no wheel odometry (handheld camera)".into());
        let stamps = self.stamps();
        DatasetInfo {
            kind: "tum".into(),
            frames: self.len(),
            duration_s: stamps.last().unwrap_or(&0.0) - stamps.first().unwrap_or(&0.0),
            sensors,
            has_reference: self.groundtruth.is_some(),
            notes,
        }
    }
}

impl Dataset for TumFolder {
    fn info(&self) -> Result<DatasetInfo, DatasetError> {
        Ok(TumFolder::info(self))
    }

    fn sensor_config(&self) -> SensorConfig {
        self.sensors
    }

    fn frames(
        &self,
    ) -> Result<Box<dyn Iterator<Item = Result<Frame, DatasetError>> + '_>, DatasetError> {
        Ok(Box::new((0..self.len()).map(|k| self.frame(k))))
    }

    fn reference(&self) -> Result<Option<Trajectory>, DatasetError> {
        Ok(self.groundtruth.clone())
    }

    fn odometry(&self) -> Result<Option<Trajectory>, DatasetError> {
        Ok(None)
    }
}

/// Pairs rgb and depth images with `associate.py`'s rule; also counts the images left out.
fn associate_lists(rgb: &[ListedImage], depth: &[ListedImage]) -> (Vec<FrameFiles>, usize, usize) {
    let rs: Vec<f64> = rgb.iter().map(|r| r.stamp).collect();
    let ds: Vec<f64> = depth.iter().map(|d| d.stamp).collect();
    let pairs = associate_tum(&rs, &ds, ASSOCIATION_MAX_DIFF_S, 0.0);
    let frames = pairs
        .iter()
        .map(|&(i, j)| FrameFiles {
            stamp: rgb[i].stamp,
            rgb: Some(rgb[i].file.clone()),
            depth: Some(depth[j].file.clone()),
        })
        .collect();
    (frames, rgb.len() - pairs.len(), depth.len() - pairs.len())
}

/// Frames of a folder that lists only one image stream, in time order.
fn single_stream(list: &[ListedImage], is_rgb: bool) -> Vec<FrameFiles> {
    let mut frames: Vec<FrameFiles> = list
        .iter()
        .map(|l| FrameFiles {
            stamp: l.stamp,
            rgb: is_rgb.then(|| l.file.clone()),
            depth: (!is_rgb).then(|| l.file.clone()),
        })
        .collect();
    frames.sort_by(|a, b| a.stamp.total_cmp(&b.stamp));
    frames
}
