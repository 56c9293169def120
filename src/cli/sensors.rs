//! `dikslam sensors`: the default sensor configuration, so a client knows what to send.

use dikslam::sensors::{LidarConfig, SensorConfig};

pub fn run() -> anyhow::Result<()> {
    let cfg = SensorConfig {
        lidar: Some(LidarConfig::default()),
        ..SensorConfig::default()
    };
    outln!("{}", serde_json::to_string_pretty(&cfg)?)?;
    Ok(())
}
