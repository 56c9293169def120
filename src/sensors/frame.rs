//! One time step of sensor data, validated against the session's sensor configuration.

use super::error::finite;
use super::{DepthImage, Odometry, RgbImage, Scan, SensorConfig, SensorError};

/// Everything a robot reports at one instant. Every part but the stamp is optional.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Seconds, on the robot's clock.
    pub stamp: f64,
    pub odometry: Option<Odometry>,
    pub rgb: Option<RgbImage>,
    pub depth: Option<DepthImage>,
    pub scan: Option<Scan>,
}

impl Frame {
    /// Assembles a frame, refusing a non-finite stamp, images whose size differs from the
    /// camera's, a depth image whose scale differs from the configured one, and a scan whose
    /// beam layout differs from the configured lidar's.
    pub fn new(
        stamp: f64,
        odometry: Option<Odometry>,
        rgb: Option<RgbImage>,
        depth: Option<DepthImage>,
        scan: Option<Scan>,
        sensors: &SensorConfig,
    ) -> Result<Self, SensorError> {
        finite("stamp", stamp)?;
        let cam = &sensors.camera;
        if let Some(img) = &rgb {
            check_size("rgb", img.dimensions(), (cam.width, cam.height))?;
        }
        if let Some(d) = &depth {
            check_size("depth", (d.width, d.height), (cam.width, cam.height))?;
            if (d.depth_scale - sensors.depth_scale).abs() > f32::EPSILON * sensors.depth_scale {
                return Err(SensorError::invalid(
                    "depth.depth_scale",
                    format!(
                        "{} differs from the configured {}",
                        d.depth_scale, sensors.depth_scale
                    ),
                ));
            }
        }
        if let (Some(s), Some(l)) = (&scan, &sensors.lidar) {
            let expected =
                ((l.angle_max_rad - l.angle_min_rad) / l.angle_increment_rad).round() as usize + 1;
            if s.len() != expected
                || (s.angle_min_rad - l.angle_min_rad).abs() > 1e-6
                || (s.angle_increment_rad - l.angle_increment_rad).abs() > 1e-9
            {
                return Err(SensorError::invalid(
                    "scan",
                    format!(
                        "{} beams from {} rad step {} rad do not match the configured lidar ({expected} beams from {} rad step {} rad)",
                        s.len(),
                        s.angle_min_rad,
                        s.angle_increment_rad,
                        l.angle_min_rad,
                        l.angle_increment_rad
                    ),
                ));
            }
        }
        Ok(Self {
            stamp,
            odometry,
            rgb,
            depth,
            scan,
        })
    }

    /// A frame with only a stamp and odometry.
    pub fn odometry_only(stamp: f64, odometry: Odometry) -> Result<Self, SensorError> {
        finite("stamp", stamp)?;
        Ok(Self {
            stamp,
            odometry: Some(odometry),
            rgb: None,
            depth: None,
            scan: None,
        })
    }
}

fn check_size(field: &str, got: (u32, u32), want: (u32, u32)) -> Result<(), SensorError> {
    if got == want {
        Ok(())
    } else {
        Err(SensorError::invalid(
            field,
            format!(
                "image is {}×{}, the camera is {}×{}",
                got.0, got.1, want.0, want.1
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::CameraIntrinsics;
    use crate::sensors::LidarConfig;

    fn small_camera() -> SensorConfig {
        SensorConfig {
            camera: CameraIntrinsics::kinect_640x480().scaled(8, 6),
            ..SensorConfig::default()
        }
    }

    #[test]
    fn wrong_image_size_is_refused() {
        let cfg = small_camera();
        let err = Frame::new(0.0, None, Some(RgbImage::new(8, 5)), None, None, &cfg).unwrap_err();
        assert_eq!(err.field(), "rgb");
        let ok = Frame::new(0.0, None, Some(RgbImage::new(8, 6)), None, None, &cfg);
        assert!(ok.is_ok());
        let depth = DepthImage::new(6, 8, vec![0; 48], 5000.0).unwrap();
        let err = Frame::new(0.0, None, None, Some(depth), None, &cfg).unwrap_err();
        assert_eq!(err.field(), "depth");
    }

    #[test]
    fn nan_stamp_and_mismatched_scan_are_refused() {
        let mut cfg = small_camera();
        assert_eq!(
            Frame::new(f64::NAN, None, None, None, None, &cfg)
                .unwrap_err()
                .field(),
            "stamp"
        );
        cfg.lidar = Some(LidarConfig::default());
        let scan = Scan::new(-0.1, 0.1, 0.1, 0.1, 10.0, &[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(
            Frame::new(0.0, None, None, None, Some(scan), &cfg)
                .unwrap_err()
                .field(),
            "scan"
        );
    }
}
