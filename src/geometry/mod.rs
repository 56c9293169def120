//! Poses and cameras: SE(2) for the robot base, SE(3) helpers for the camera, angle arithmetic.

mod angle;
mod camera;
mod off_plane;
mod pose2;
mod similarity;

pub use angle::{deg_to_rad, rad_to_deg, wrap_angle};
pub use camera::{CameraExtrinsics, CameraIntrinsics};
pub use off_plane::OffPlane;
pub use pose2::Pose2;
pub use similarity::{Similarity, fit_similarity};

/// A rigid 3-D transform (rotation + translation), as nalgebra represents it.
pub type Pose3 = nalgebra::Isometry3<f64>;
