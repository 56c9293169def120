//! Pinhole camera model and the camera's mount on the robot base.

use super::{Pose2, Pose3};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics of a camera image, in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraIntrinsics {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl CameraIntrinsics {
    /// TUM's default Kinect intrinsics at 640×480 (fx = fy = 525, cx = 319.5, cy = 239.5; ALGORITHMS §6).
    pub fn kinect_640x480() -> Self {
        Self {
            width: 640,
            height: 480,
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
        }
    }

    /// The Kinect intrinsics scaled to 320×240 (each pixel covers 2×2 of the full image).
    pub fn kinect_320x240() -> Self {
        Self::kinect_640x480().scaled(320, 240)
    }

    /// The same camera at another resolution with the same field of view.
    pub fn scaled(&self, width: u32, height: u32) -> Self {
        let sx = f64::from(width) / f64::from(self.width);
        let sy = f64::from(height) / f64::from(self.height);
        Self {
            width,
            height,
            fx: self.fx * sx,
            fy: self.fy * sy,
            cx: (self.cx + 0.5) * sx - 0.5,
            cy: (self.cy + 0.5) * sy - 0.5,
        }
    }

    /// Whether the numbers describe a usable camera (positive size and focal lengths, finite centre).
    pub fn is_valid(&self) -> bool {
        self.width > 0
            && self.height > 0
            && self.fx.is_finite()
            && self.fy.is_finite()
            && self.fx > 0.0
            && self.fy > 0.0
            && self.cx.is_finite()
            && self.cy.is_finite()
    }

    /// The point in the optical frame (metres) seen at pixel (u, v) at depth `z_m` (§6).
    pub fn back_project(&self, u: f64, v: f64, z_m: f64) -> [f64; 3] {
        [
            (u - self.cx) * z_m / self.fx,
            (v - self.cy) * z_m / self.fy,
            z_m,
        ]
    }

    /// The pixel (u, v) at which the optical-frame point `p` (z > 0) is seen; the inverse of
    /// [`Self::back_project`].
    pub fn project(&self, p: [f64; 3]) -> [f64; 2] {
        [
            self.fx * p[0] / p[2] + self.cx,
            self.fy * p[1] / p[2] + self.cy,
        ]
    }

    /// Half the horizontal field of view, in radians (ALGORITHMS §6: atan(max(cx, W−1−cx)/fx)).
    pub fn half_hfov(&self) -> f64 {
        let w1 = f64::from(self.width) - 1.0;
        (self.cx.max(w1 - self.cx) / self.fx).atan()
    }
}

impl Default for CameraIntrinsics {
    fn default() -> Self {
        Self::kinect_640x480()
    }
}

/// Where the camera sits on the robot base: position in the base frame (metres), yaw and pitch
/// (radians; positive pitch looks down). The optical frame is x right, y down, z forward.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraExtrinsics {
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
    pub yaw_rad: f64,
    pub pitch_rad: f64,
}

impl Default for CameraExtrinsics {
    /// A forward-looking camera 0.5 m above the base origin, level.
    fn default() -> Self {
        Self {
            x_m: 0.0,
            y_m: 0.0,
            z_m: 0.5,
            yaw_rad: 0.0,
            pitch_rad: 0.0,
        }
    }
}

impl CameraExtrinsics {
    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        [self.x_m, self.y_m, self.z_m, self.yaw_rad, self.pitch_rad]
            .iter()
            .all(|v| v.is_finite())
    }

    /// `T_base_camera`: maps points in the optical frame to the base frame.
    pub fn base_from_camera(&self) -> Pose3 {
        // Columns are the optical axes expressed in a level, forward-facing base frame.
        let optical = Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0);
        let optical = Rotation3::from_matrix_unchecked(optical);
        let mount = Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw_rad)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), self.pitch_rad);
        Isometry3::from_parts(
            Translation3::new(self.x_m, self.y_m, self.z_m),
            UnitQuaternion::from_rotation_matrix(&(mount * optical)),
        )
    }

    /// The camera's 6-DoF pose in the world for a base pose on the ground plane.
    pub fn camera_pose(&self, base: &Pose2) -> Pose3 {
        base.to_pose3() * self.base_from_camera()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_half_fov_matches_the_spec() {
        let deg = CameraIntrinsics::kinect_640x480().half_hfov().to_degrees();
        assert!((deg - 31.3).abs() < 0.05, "{deg}");
    }

    #[test]
    fn projecting_a_back_projected_pixel_gives_the_pixel() {
        let k = CameraIntrinsics::kinect_640x480();
        let [u, v] = k.project(k.back_project(100.25, 411.5, 2.75));
        assert!(
            (u - 100.25).abs() < 1e-9 && (v - 411.5).abs() < 1e-9,
            "{u} {v}"
        );
    }

    #[test]
    fn scaled_intrinsics_keep_the_field_of_view() {
        let full = CameraIntrinsics::kinect_640x480();
        let half = CameraIntrinsics::kinect_320x240();
        assert_eq!((half.fx, half.cx, half.cy), (262.5, 159.5, 119.5));
        assert!((full.half_hfov() - half.half_hfov()).abs() < 1e-3);
    }

    #[test]
    fn optical_axis_points_forward_and_image_down_points_down() {
        let ext = CameraExtrinsics::default();
        let t = ext.base_from_camera();
        let forward = t.rotation * Vector3::z();
        let down = t.rotation * Vector3::y();
        assert!((forward - Vector3::x()).norm() < 1e-12);
        assert!((down + Vector3::z()).norm() < 1e-12);
        assert!((t.translation.z - 0.5).abs() < 1e-12);
    }

    #[test]
    fn positive_pitch_looks_down() {
        let ext = CameraExtrinsics {
            pitch_rad: 0.3,
            ..CameraExtrinsics::default()
        };
        let forward = ext.base_from_camera().rotation * Vector3::z();
        assert!(forward.z < -0.29);
    }
}
