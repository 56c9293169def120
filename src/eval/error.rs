//! The one error type of the evaluation functions.

use super::TrajectoryError;
use thiserror::Error;

/// Why an evaluation could not be computed.
#[derive(Debug, Error)]
pub enum EvalError {
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    #[error("the {which} trajectory is empty")]
    Empty { which: &'static str },
    #[error(
        "no matching time stamps between the trajectories (max. difference {max_diff_s} s, offset {offset_s} s)"
    )]
    NoOverlap { max_diff_s: f64, offset_s: f64 },
    #[error("{name}: {reason}")]
    InvalidOption { name: &'static str, reason: String },
    #[error("no pose pairs for delta {delta} ({unit}); try a smaller delta")]
    NoPairs { delta: f64, unit: &'static str },
    #[error("the trajectories have different lengths ({gt} and {est} poses)")]
    LengthMismatch { gt: usize, est: usize },
}

impl EvalError {
    /// An invalid-option error.
    pub fn invalid(name: &'static str, reason: impl Into<String>) -> Self {
        Self::InvalidOption {
            name,
            reason: reason.into(),
        }
    }
}
