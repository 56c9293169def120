//! Evaluation: TUM trajectory files, time association, ATE and RPE (TUM- and evo-exact),
//! change-detection and kidnap scoring, SVG plots.

mod trajectory;

pub use trajectory::{MalformedLines, TimedPose, Trajectory, TrajectoryError};
