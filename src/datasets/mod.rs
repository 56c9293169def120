//! Dataset readers: CARMEN laser logs and TUM RGB-D folders, turned into `Frame`s.
//! Reference trajectories are kept apart from the frames, so a reader never leaks them.

pub mod carmen;
mod error;
mod text;

pub use carmen::CarmenLog;
pub use error::DatasetError;

use serde::Serialize;

/// Which reader to use; `Auto` decides from the path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Format {
    #[default]
    Auto,
    Tum,
    Carmen,
    Sim,
}

/// A summary of what a dataset holds, for `dikslam dataset info`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatasetInfo {
    /// `carmen`, `tum`, `sim`.
    pub kind: String,
    pub frames: usize,
    /// Time from the first frame to the last, in seconds.
    pub duration_s: f64,
    /// One line per sensor stream.
    pub sensors: Vec<String>,
    /// Whether a reference trajectory (ground truth or a corrected one) comes with the data.
    pub has_reference: bool,
    /// What the reader assumed or had to fill in (time rule, gaps without odometry, ...).
    pub notes: Vec<String>,
}
