//! Dataset readers: CARMEN laser logs and TUM RGB-D folders, turned into `Frame`s.
//! Reference trajectories are kept apart from the frames, so a reader never leaks them.

pub mod carmen;
mod error;
pub mod sim_folder;
mod text;
pub mod tum;

pub use carmen::CarmenLog;
pub use error::DatasetError;
pub use sim_folder::SimFolder;
pub use tum::TumFolder;

use crate::eval::Trajectory;
use crate::sensors::{Frame, SensorConfig};
use serde::Serialize;
use std::path::Path;
use std::str::FromStr;

/// Which reader to use; `Auto` decides from the path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Format {
    #[default]
    Auto,
    Tum,
    Carmen,
    Sim,
}

impl FromStr for Format {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "tum" => Ok(Self::Tum),
            "carmen" => Ok(Self::Carmen),
            "sim" => Ok(Self::Sim),
            other => Err(format!(
                "unknown dataset format '{other}': use auto, tum, carmen or sim"
            )),
        }
    }
}

/// A summary of what a dataset holds, for `dikslam dataset info`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatasetInfo {
    /// `carmen`, `tum`, `sim`.
    pub kind: String,
    pub frames: usize,
    /// How long the recording lasted, in seconds: by the recorder's clock where its timestamps
    /// tell it (even when the frames are timed otherwise), else from the first frame to the last.
    pub duration_s: f64,
    /// One line per sensor stream.
    pub sensors: Vec<String>,
    /// Whether a reference trajectory (ground truth or a corrected one) comes with the data.
    pub has_reference: bool,
    /// What the reader assumed or had to fill in (time rule, gaps without odometry, ...).
    pub notes: Vec<String>,
}

/// A recorded dataset: frames in time order, plus the trajectories that come with it.
pub trait Dataset {
    /// What the dataset holds.
    fn info(&self) -> Result<DatasetInfo, DatasetError>;
    /// The sensor configuration every frame is valid for.
    fn sensor_config(&self) -> SensorConfig;
    /// The frames in time order, decoded one at a time as the iterator reaches them.
    fn frames(
        &self,
    ) -> Result<Box<dyn Iterator<Item = Result<Frame, DatasetError>> + '_>, DatasetError>;
    /// The reference poses (ground truth, or the corrected poses of a CARMEN log), if any.
    fn reference(&self) -> Result<Option<Trajectory>, DatasetError>;
    /// The raw odometry at the frame times (planar, z = 0), if the dataset has odometry.
    fn odometry(&self) -> Result<Option<Trajectory>, DatasetError>;
    /// What truly happened (kidnaps, object changes), for simulated data.
    fn scenario_truth(&self) -> Result<Option<crate::sim::ScenarioTruth>, DatasetError> {
        Ok(None)
    }
    /// The true base poses at the frame times, when they are known apart from the sensor's.
    fn base_reference(&self) -> Result<Option<Trajectory>, DatasetError> {
        Ok(None)
    }
}

/// Opens a dataset: a CARMEN log file, or a TUM RGB-D folder. `Auto` picks the reader from
/// what is at `path` (a folder with `rgb.txt` or `depth.txt` is TUM; a file whose first lines
/// are CARMEN messages is CARMEN).
pub fn open(path: &Path, format: Format) -> Result<Box<dyn Dataset>, DatasetError> {
    match format {
        Format::Carmen => Ok(Box::new(CarmenLog::open(path)?)),
        Format::Tum => Ok(Box::new(TumFolder::open(path)?)),
        Format::Sim => Ok(Box::new(SimFolder::open(path)?)),
        // `detect` never answers `Auto`, so this recurses once.
        Format::Auto => open(path, detect(path)?),
    }
}

/// Lines looked at when sniffing a file for CARMEN messages.
const SNIFF_LINES: usize = 200;

/// Tells the format from what is at `path` (never `Auto`).
pub fn detect(path: &Path) -> Result<Format, DatasetError> {
    let meta = std::fs::metadata(path).map_err(|e| DatasetError::io(path, e))?;
    if meta.is_dir() {
        if sim_folder::is_sim_folder(path) {
            return Ok(Format::Sim);
        }
        if path.join("rgb.txt").is_file() || path.join("depth.txt").is_file() {
            return Ok(Format::Tum);
        }
        return Err(DatasetError::Unsupported {
            path: path.to_path_buf(),
            reason: "a folder without rgb.txt or depth.txt is not a TUM RGB-D dataset; pass --format to choose a reader".into(),
        });
    }
    for item in text::NumberedLines::open(path)?.take(SNIFF_LINES) {
        let (_, line) = item?;
        let first = line.split_whitespace().next().unwrap_or("");
        if matches!(first, "ODOM" | "FLASER" | "ROBOTLASER1" | "PARAM") {
            return Ok(Format::Carmen);
        }
    }
    Err(DatasetError::Unsupported {
        path: path.to_path_buf(),
        reason: format!(
            "no CARMEN message (ODOM, FLASER, ROBOTLASER1, PARAM) in the first {SNIFF_LINES} lines; pass --format to choose a reader"
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_parse_by_name() {
        assert_eq!("CARMEN".parse::<Format>(), Ok(Format::Carmen));
        assert_eq!("tum".parse::<Format>(), Ok(Format::Tum));
        assert!("rosbag".parse::<Format>().unwrap_err().contains("unknown"));
    }

    #[test]
    fn detect_tells_carmen_files_and_tum_folders_apart() {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("a.log");
        std::fs::write(&log, "# header\nODOM 0 0 0 0 0 0 1 h 1\n").unwrap();
        assert_eq!(detect(&log).unwrap(), Format::Carmen);
        let other = dir.path().join("b.txt");
        std::fs::write(&other, "hello\n").unwrap();
        assert!(matches!(
            detect(&other),
            Err(DatasetError::Unsupported { .. })
        ));
        assert!(matches!(
            detect(dir.path()),
            Err(DatasetError::Unsupported { .. })
        ));
        std::fs::write(dir.path().join("rgb.txt"), "# none\n").unwrap();
        assert_eq!(detect(dir.path()).unwrap(), Format::Tum);
        assert!(matches!(
            detect(&dir.path().join("missing")),
            Err(DatasetError::Io { .. })
        ));
    }

    #[test]
    fn open_refuses_a_log_without_scans_with_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("a.log");
        std::fs::write(&log, "ODOM 0 0 0 0 0 0 1 h 1\n").unwrap();
        let err = open(&log, Format::Auto).err().unwrap();
        assert!(err.to_string().contains("no FLASER"), "{err}");
    }
}
