//! What a session's sensors look like; frames are validated against it.

use super::SensorError;
use crate::geometry::{CameraExtrinsics, CameraIntrinsics, Pose2};
use serde::{Deserialize, Serialize};

/// Geometry of a 2-D lidar: its beam layout and where it sits on the base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LidarConfig {
    pub angle_min_rad: f64,
    pub angle_max_rad: f64,
    pub angle_increment_rad: f64,
    pub range_min_m: f32,
    pub range_max_m: f32,
    /// Pose of the lidar in the base frame.
    #[serde(default)]
    pub mount: Pose2,
}

impl Default for LidarConfig {
    /// 270° field of view in 0.5° steps, 0.05–20 m, on the base origin.
    fn default() -> Self {
        let half = 135f64.to_radians();
        Self {
            angle_min_rad: -half,
            angle_max_rad: half,
            angle_increment_rad: 0.5f64.to_radians(),
            range_min_m: 0.05,
            range_max_m: 20.0,
            mount: Pose2::identity(),
        }
    }
}

/// A session's sensors: camera intrinsics and mount, depth scale, optional lidar.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorConfig {
    pub camera: CameraIntrinsics,
    #[serde(default)]
    pub camera_mount: CameraExtrinsics,
    /// Raw depth units per metre (TUM and Kinect: 5000).
    #[serde(default = "default_depth_scale")]
    pub depth_scale: f32,
    #[serde(default)]
    pub lidar: Option<LidarConfig>,
}

fn default_depth_scale() -> f32 {
    5000.0
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            camera: CameraIntrinsics::default(),
            camera_mount: CameraExtrinsics::default(),
            depth_scale: default_depth_scale(),
            lidar: None,
        }
    }
}

impl SensorConfig {
    /// Checks that the configuration itself makes sense.
    pub fn validate(&self) -> Result<(), SensorError> {
        if !self.camera.is_valid() {
            return Err(SensorError::invalid(
                "sensors.camera",
                "needs positive width, height and focal lengths and a finite centre",
            ));
        }
        if !self.camera_mount.is_finite() {
            return Err(SensorError::invalid(
                "sensors.camera_mount",
                "must be finite",
            ));
        }
        if !(self.depth_scale.is_finite() && self.depth_scale > 0.0) {
            return Err(SensorError::invalid(
                "sensors.depth_scale",
                "must be a positive number",
            ));
        }
        if let Some(l) = &self.lidar {
            super::Scan::new(
                l.angle_min_rad,
                l.angle_max_rad,
                l.angle_increment_rad,
                l.range_min_m,
                l.range_max_m,
                &[],
            )
            .map(|_| ())
            .or_else(|e| match &e {
                SensorError::Invalid { field, .. } if field == "scan.ranges" => Ok(()),
                _ => Err(SensorError::invalid(
                    format!("sensors.lidar.{}", e.field().trim_start_matches("scan.")),
                    e.to_string(),
                )),
            })?;
            if !l.mount.is_finite() {
                return Err(SensorError::invalid(
                    "sensors.lidar.mount",
                    "must be finite",
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        let cfg = SensorConfig {
            lidar: Some(LidarConfig::default()),
            ..SensorConfig::default()
        };
        assert!(cfg.validate().is_ok());
    }

    #[test]
    fn bad_values_are_refused_with_their_field() {
        let cfg = SensorConfig {
            depth_scale: 0.0,
            ..SensorConfig::default()
        };
        assert_eq!(cfg.validate().unwrap_err().field(), "sensors.depth_scale");
        let cfg = SensorConfig {
            lidar: Some(LidarConfig {
                angle_increment_rad: -1.0,
                ..LidarConfig::default()
            }),
            ..SensorConfig::default()
        };
        assert_eq!(
            cfg.validate().unwrap_err().field(),
            "sensors.lidar.angle_increment"
        );
    }
}
