//! The part of a 3-D base pose that the planar filter does not estimate: height, roll and
//! pitch. RGB-D odometry measures it for a handheld camera (§7: carried into the output pose
//! unchanged); a wheeled robot stays level.

use nalgebra::{Translation3, UnitQuaternion, Vector3};

use super::{Pose2, Pose3};

/// Height above the planar frame and the tilt (roll and pitch, no yaw) of a base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffPlane {
    pub height_m: f64,
    pub tilt: UnitQuaternion<f64>,
}

impl Default for OffPlane {
    fn default() -> Self {
        Self::LEVEL
    }
}

impl OffPlane {
    /// On the plane and level.
    pub const LEVEL: OffPlane = OffPlane {
        height_m: 0.0,
        tilt: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0)),
    };

    /// Splits a 3-D base pose into its planar pose (x, y and the heading of its forward axis)
    /// and the rest, so that `off.lift(&planar)` gives `pose` back.
    pub fn split(pose: &Pose3) -> (Pose2, OffPlane) {
        let r = pose.rotation.to_rotation_matrix();
        let yaw = r[(1, 0)].atan2(r[(0, 0)]);
        let heading = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
        let planar = Pose2::new(pose.translation.x, pose.translation.y, yaw);
        let off = OffPlane {
            height_m: pose.translation.z,
            tilt: heading.inverse() * pose.rotation,
        };
        (planar, off)
    }

    /// The 3-D base pose of planar pose `base` with this height and tilt.
    pub fn lift(&self, base: &Pose2) -> Pose3 {
        let heading = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), base.theta);
        Pose3::from_parts(
            Translation3::new(base.x, base.y, self.height_m),
            heading * self.tilt,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_level_lift_is_the_planar_pose() {
        let p = Pose2::new(1.5, -2.0, 0.7);
        let lifted = OffPlane::LEVEL.lift(&p);
        assert!((lifted.to_homogeneous() - p.to_pose3().to_homogeneous()).norm() < 1e-12);
    }

    #[test]
    fn split_then_lift_gives_the_pose_back_and_keeps_the_heading() {
        let pose = Pose3::new(Vector3::new(0.4, -1.2, 0.3), Vector3::new(0.1, -0.2, 2.5));
        let (planar, off) = OffPlane::split(&pose);
        assert!((off.lift(&planar).to_homogeneous() - pose.to_homogeneous()).norm() < 1e-12);
        assert!((off.height_m - 0.3).abs() < 1e-12);
        // The tilt has no yaw: it leaves the forward axis in the vertical x–z plane.
        let forward = off.tilt * Vector3::x();
        assert!(forward.y.abs() < 1e-12, "{forward}");
        // Moved along the plane, the pose keeps its height and tilt.
        let moved = off.lift(&Pose2::new(3.0, 1.0, -0.4));
        assert!((moved.translation.z - 0.3).abs() < 1e-12);
        let (back, again) = OffPlane::split(&moved);
        assert!((back.theta + 0.4).abs() < 1e-12);
        assert!(again.tilt.angle_to(&off.tilt) < 1e-12);
    }
}
