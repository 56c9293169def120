//! SE(2) poses: the robot base in the map (or odometry) frame.

use super::wrap_angle;
use serde::{Deserialize, Serialize};

/// A planar pose: position in metres, heading in radians (counter-clockwise, REP-103).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose2 {
    /// A pose with its heading wrapped into (-π, π].
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self {
            x,
            y,
            theta: wrap_angle(theta),
        }
    }

    /// The identity pose.
    pub fn identity() -> Self {
        Self::default()
    }

    /// Whether all three numbers are finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }

    /// SE(2) composition `self ⊕ other`: `other` expressed in `self`'s frame, moved to the outer frame.
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            self.theta + other.theta,
        )
    }

    /// The inverse transform, so that `p.compose(&p.inverse())` is the identity.
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            -c * self.x - s * self.y,
            s * self.x - c * self.y,
            -self.theta,
        )
    }

    /// The relative pose `self⁻¹ ⊕ other` (often written `other ⊖ self`): `other` seen from `self`.
    pub fn between(&self, other: &Pose2) -> Pose2 {
        self.inverse().compose(other)
    }

    /// Maps a point from this pose's local frame to the outer frame.
    pub fn transform_point(&self, px: f64, py: f64) -> (f64, f64) {
        let (s, c) = self.theta.sin_cos();
        (self.x + c * px - s * py, self.y + s * px + c * py)
    }

    /// Euclidean distance between the two positions, in metres.
    pub fn distance(&self, other: &Pose2) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    /// The 3-D transform of this pose on the ground plane (z = 0, yaw only).
    pub fn to_pose3(&self) -> super::Pose3 {
        nalgebra::Isometry3::new(
            nalgebra::Vector3::new(self.x, self.y, 0.0),
            nalgebra::Vector3::new(0.0, 0.0, self.theta),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn close(a: &Pose2, b: &Pose2) -> bool {
        (a.x - b.x).abs() < 1e-9
            && (a.y - b.y).abs() < 1e-9
            && wrap_angle(a.theta - b.theta).abs() < 1e-9
    }

    #[test]
    fn compose_rotates_the_second_pose() {
        let a = Pose2::new(1.0, 2.0, FRAC_PI_2);
        let b = Pose2::new(1.0, 0.0, 0.0);
        assert!(close(&a.compose(&b), &Pose2::new(1.0, 3.0, FRAC_PI_2)));
    }

    #[test]
    fn inverse_and_between_undo_composition() {
        let a = Pose2::new(0.3, -1.2, 2.5);
        let b = Pose2::new(-4.0, 0.7, -1.9);
        assert!(close(&a.compose(&a.inverse()), &Pose2::identity()));
        assert!(close(&a.compose(&a.between(&b)), &b));
    }

    #[test]
    fn to_pose3_keeps_position_and_yaw() {
        let p = Pose2::new(1.5, -2.0, 0.7);
        let iso = p.to_pose3();
        assert!((iso.translation.x - 1.5).abs() < 1e-12);
        assert!((iso.rotation.euler_angles().2 - 0.7).abs() < 1e-12);
    }
}
