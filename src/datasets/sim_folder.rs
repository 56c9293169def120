//! Simulator folders (`dikslam sim -o DIR`): a TUM RGB-D folder plus `calibration.json`,
//! `odometry.txt`, `scans.txt`, `groundtruth_base.txt`, `events.json` and `world.json`. Frames
//! carry the odometry and the lidar scan of their stamp; the ground truth stays apart.

use super::tum::TumFolder;
use super::{Dataset, DatasetError, DatasetInfo};
use crate::eval::Trajectory;
use crate::geometry::Pose2;
use crate::sensors::{Frame, Odometry, Scan, SensorConfig};
use crate::sim::World;
use crate::sim::scenarios::ScenarioTruth;
use crate::sim::writer::Calibration;
use std::path::{Path, PathBuf};

/// Stamps closer than this are the same frame (files write six decimals).
const STAMP_MATCH_S: f64 = 1e-5;

/// Whether `dir` looks like a simulator folder (it has `calibration.json` and `scans.txt`).
pub fn is_sim_folder(dir: &Path) -> bool {
    dir.join("calibration.json").is_file() && dir.join("scans.txt").is_file()
}

/// An opened simulator folder.
#[derive(Debug, Clone)]
pub struct SimFolder {
    dir: PathBuf,
    tum: TumFolder,
    calibration: Calibration,
    odometry: Vec<(f64, Pose2)>,
    scans: Vec<(f64, Scan)>,
}

fn read_text(path: &Path) -> Result<String, DatasetError> {
    std::fs::read_to_string(path).map_err(|e| DatasetError::io(path, e))
}

/// Non-comment lines with their 1-based numbers.
fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

fn number(path: &Path, line: usize, field: &str, v: Option<&str>) -> Result<f64, DatasetError> {
    let v = v.ok_or_else(|| DatasetError::parse(path, line, format!("missing {field}")))?;
    v.parse::<f64>()
        .map_err(|_| DatasetError::parse(path, line, format!("{field}: {v:?} is not a number")))
}

fn read_odometry(path: &Path) -> Result<Vec<(f64, Pose2)>, DatasetError> {
    let text = read_text(path)?;
    let mut out = Vec::new();
    for (line, l) in data_lines(&text) {
        let mut f = l.split_whitespace();
        let mut next = |name: &str| number(path, line, name, f.next());
        let (t, x, y, th) = (next("stamp")?, next("x")?, next("y")?, next("theta")?);
        let odo =
            Odometry::new(x, y, th).map_err(|e| DatasetError::parse(path, line, e.to_string()))?;
        out.push((t, odo.pose));
    }
    Ok(out)
}

fn read_scans(path: &Path) -> Result<Vec<(f64, Scan)>, DatasetError> {
    let text = read_text(path)?;
    let mut out = Vec::new();
    for (line, l) in data_lines(&text) {
        let mut f = l.split_whitespace();
        let mut next = |name: &str| number(path, line, name, f.next());
        let t = next("stamp")?;
        let angle_min = next("angle_min")?;
        let inc = next("angle_increment")?;
        let rmin = next("range_min")? as f32;
        let rmax = next("range_max")? as f32;
        let n = next("beam count")?;
        let ranges: Vec<f32> = f
            .map(|v| {
                v.parse::<f32>().map_err(|_| {
                    DatasetError::parse(path, line, format!("range {v:?} is not a number"))
                })
            })
            .collect::<Result<_, _>>()?;
        if ranges.len() as f64 != n {
            return Err(DatasetError::parse(
                path,
                line,
                format!("{} ranges, the line says {n}", ranges.len()),
            ));
        }
        let angle_max = angle_min + inc * (ranges.len().max(1) - 1) as f64;
        let scan = Scan::new(angle_min, angle_max, inc, rmin, rmax, &ranges)
            .map_err(|e| DatasetError::parse(path, line, e.to_string()))?;
        out.push((t, scan));
    }
    Ok(out)
}

fn find<T>(items: &[(f64, T)], stamp: f64, hint: usize) -> Option<&T> {
    if let Some((t, v)) = items.get(hint)
        && (t - stamp).abs() < STAMP_MATCH_S
    {
        return Some(v);
    }
    let i = items.partition_point(|(t, _)| *t < stamp - STAMP_MATCH_S);
    items
        .get(i)
        .filter(|(t, _)| (t - stamp).abs() < STAMP_MATCH_S)
        .map(|(_, v)| v)
}

impl SimFolder {
    /// Reads the folder's lists, calibration, odometry and scans; no image yet.
    pub fn open(dir: &Path) -> Result<Self, DatasetError> {
        let cal_path = dir.join("calibration.json");
        let calibration: Calibration = serde_json::from_str(&read_text(&cal_path)?)
            .map_err(|e| DatasetError::invalid(&cal_path, e.to_string()))?;
        let tum = TumFolder::open(dir)?.with_sensors(calibration.sensors)?;
        let odo_path = dir.join("odometry.txt");
        let odometry = if odo_path.is_file() {
            read_odometry(&odo_path)?
        } else {
            Vec::new()
        };
        let scans = read_scans(&dir.join("scans.txt"))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            tum,
            calibration,
            odometry,
            scans,
        })
    }

    /// The calibration the folder was written with.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.tum.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.tum.is_empty()
    }

    /// Frame `index` with its odometry and scan attached.
    pub fn frame(&self, index: usize) -> Result<Frame, DatasetError> {
        let f = self.tum.frame(index)?;
        let odometry = find(&self.odometry, f.stamp, index).map(|p| Odometry { pose: *p });
        let scan = find(&self.scans, f.stamp, index).cloned();
        Frame::new(
            f.stamp,
            odometry,
            f.rgb,
            f.depth,
            scan,
            &self.calibration.sensors,
        )
        .map_err(|source| DatasetError::Sensor {
            path: self.dir.clone(),
            index,
            source,
        })
    }

    /// The scenario's ground truth (events.json): kidnaps, object changes, lighting.
    pub fn truth(&self) -> Result<ScenarioTruth, DatasetError> {
        let path = self.dir.join("events.json");
        serde_json::from_str(&read_text(&path)?)
            .map_err(|e| DatasetError::invalid(&path, e.to_string()))
    }

    /// The world the run was rendered in (world.json).
    pub fn world(&self) -> Result<World, DatasetError> {
        let path = self.dir.join("world.json");
        World::from_json(&read_text(&path)?)
            .map_err(|e| DatasetError::invalid(&path, e.to_string()))
    }

    /// The true base poses (groundtruth_base.txt), z = 0.
    pub fn base_reference(&self) -> Result<Trajectory, DatasetError> {
        let path = self.dir.join("groundtruth_base.txt");
        Trajectory::read_tum(&path).map_err(|e| DatasetError::invalid(&path, e.to_string()))
    }
}

impl Dataset for SimFolder {
    fn info(&self) -> Result<DatasetInfo, DatasetError> {
        let mut info = self.tum.info();
        info.kind = "sim".into();
        let l = &self.calibration.sensors.lidar;
        if let Some(l) = l {
            info.sensors.push(format!(
                "lidar: {} scans, {:.1}° to {:.1}° step {:.2}°, {}–{} m",
                self.scans.len(),
                l.angle_min_rad.to_degrees(),
                l.angle_max_rad.to_degrees(),
                l.angle_increment_rad.to_degrees(),
                l.range_min_m,
                l.range_max_m
            ));
        }
        info.sensors.push(format!(
            "wheel odometry: {} readings at the frame times",
            self.odometry.len()
        ));
        info.notes.retain(|n| !n.starts_with("no wheel odometry"));
        info.notes.push("scenario ground truth: events.json".into());
        Ok(info)
    }

    fn sensor_config(&self) -> SensorConfig {
        self.calibration.sensors
    }

    fn frames(
        &self,
    ) -> Result<Box<dyn Iterator<Item = Result<Frame, DatasetError>> + '_>, DatasetError> {
        Ok(Box::new((0..self.len()).map(|k| self.frame(k))))
    }

    fn reference(&self) -> Result<Option<Trajectory>, DatasetError> {
        self.tum.reference()
    }

    fn odometry(&self) -> Result<Option<Trajectory>, DatasetError> {
        if self.odometry.is_empty() {
            return Ok(None);
        }
        Ok(Some(Trajectory::from_planar(self.odometry.iter().copied())))
    }

    fn scenario_truth(&self) -> Result<Option<ScenarioTruth>, DatasetError> {
        self.truth().map(Some)
    }

    fn base_reference(&self) -> Result<Option<Trajectory>, DatasetError> {
        SimFolder::base_reference(self).map(Some)
    }
}
