//! Vision: illumination filters (shadow, highlight) on parallel bands, Fourier signatures for
//! place recognition, and ORB features with RGB-D odometry.

pub mod features;
pub mod filters;
pub mod rgbd_odometry;
pub mod signature;

pub use features::{FeatureConfig, GreyImage};
pub use rgbd_odometry::{RgbdOdometry, RgbdOdometryConfig, Track, TrackStatus};
pub use signature::{Signature, SignatureConfig, SignatureError, SignatureKind, dis, sim, sim_abs};
