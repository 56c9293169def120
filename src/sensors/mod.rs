//! Sensor data as the engine sees it: one `Frame` per time step, decoded and validated.
//! Bad input stops here with a `SensorError` that names the field and the reason.

mod config;
mod error;
mod frame;
mod image;
mod odometry;
mod scan;
mod virtual_scan;

pub use config::{LidarConfig, SensorConfig};
pub use error::SensorError;
pub use frame::Frame;
pub use image::{DepthImage, RgbImage, decode_depth_png, decode_rgb};
pub use odometry::Odometry;
pub use scan::Scan;
pub use virtual_scan::{
    VirtualScan, VirtualScanConfig, VirtualScanError, back_project, depth_to_laserscan,
    virtual_scan,
};
