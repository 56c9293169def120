//! Wheel (or visual) odometry: the robot's cumulative pose in its own odometry frame.

use super::SensorError;
use super::error::finite;
use crate::geometry::Pose2;
use serde::{Deserialize, Serialize};

/// The odometry pose at a frame's time. Only differences between consecutive readings matter:
/// the odometry frame drifts and is never the map frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    pub pose: Pose2,
}

impl Odometry {
    /// Validates that the pose is finite.
    pub fn new(x: f64, y: f64, theta: f64) -> Result<Self, SensorError> {
        Ok(Self {
            pose: Pose2::new(
                finite("odometry.x", x)?,
                finite("odometry.y", y)?,
                finite("odometry.theta", theta)?,
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_nan_and_names_the_field() {
        let err = Odometry::new(0.0, f64::NAN, 0.0).unwrap_err();
        assert_eq!(err.field(), "odometry.y");
        assert!(Odometry::new(1.0, 2.0, f64::INFINITY).is_err());
        assert!(Odometry::new(1.0, 2.0, 3.0).is_ok());
    }
}
