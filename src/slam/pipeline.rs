//! `Session::process(Frame) -> FrameResult`: the one entry point of the engine, used by the
//! server, `dikslam run` and the tests alike.

use crate::geometry::{Pose2, Pose3};
use crate::sensors::{Frame, SensorConfig, SensorError};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// How a session is set up: its sensors and the seed of everything random.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionConfig {
    pub sensors: SensorConfig,
    pub seed: u64,
}

impl Default for SessionConfig {
    fn default() -> Self {
        Self {
            sensors: SensorConfig::default(),
            seed: 1,
        }
    }
}

/// Why the engine refused a frame. A refused frame leaves the session unchanged.
#[derive(Debug, Error)]
pub enum SlamError {
    #[error(transparent)]
    Sensor(#[from] SensorError),
    #[error("stamp: {got} is before the previous frame's {last}")]
    StampBackwards { got: f64, last: f64 },
    #[error("config: {0}")]
    Config(String),
}

/// What the engine believes about its own pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackingStatus {
    Initialising,
    Tracking,
    Kidnapped,
    Relocalised,
    Lost,
}

/// Something that happened while processing a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    KidnapDetected {
        stamp: f64,
    },
    Relocalised {
        stamp: f64,
        pose: Pose2,
    },
    LoopClosed {
        stamp: f64,
        from_keyframe: usize,
        to_keyframe: usize,
    },
    ChangeDetected {
        stamp: f64,
        region_id: u64,
    },
}

/// Milliseconds one stage of the pipeline took on this frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageTiming {
    pub stage: String,
    pub ms: f64,
}

/// The engine's answer to one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameResult {
    pub stamp: f64,
    /// Base pose in the map frame.
    pub pose: Pose2,
    /// Camera pose in the map frame, from the base pose and the camera mount.
    #[serde(skip)]
    pub camera_pose: Pose3,
    pub status: TrackingStatus,
    pub events: Vec<Event>,
    pub timings: Vec<StageTiming>,
}

/// One robot run: the engine's whole state.
#[derive(Debug)]
pub struct Session {
    config: SessionConfig,
    pose: Pose2,
    last_stamp: Option<f64>,
    last_odometry: Option<Pose2>,
}

impl Session {
    /// Starts a session, refusing an invalid configuration.
    pub fn new(config: SessionConfig) -> Result<Self, SlamError> {
        config.sensors.validate()?;
        Ok(Self {
            config,
            pose: Pose2::identity(),
            last_stamp: None,
            last_odometry: None,
        })
    }

    /// The configuration the session runs with.
    pub fn config(&self) -> &SessionConfig {
        &self.config
    }

    /// Processes one frame. Frames must come in time order.
    pub fn process(&mut self, frame: Frame) -> Result<FrameResult, SlamError> {
        if let Some(last) = self.last_stamp
            && frame.stamp < last
        {
            return Err(SlamError::StampBackwards {
                got: frame.stamp,
                last,
            });
        }
        if let Some(odo) = frame.odometry {
            if let Some(prev) = self.last_odometry {
                self.pose = self.pose.compose(&prev.between(&odo.pose));
            }
            self.last_odometry = Some(odo.pose);
        }
        self.last_stamp = Some(frame.stamp);
        Ok(FrameResult {
            stamp: frame.stamp,
            pose: self.pose,
            camera_pose: self.config.sensors.camera_mount.camera_pose(&self.pose),
            status: TrackingStatus::Tracking,
            events: Vec::new(),
            timings: Vec::new(),
        })
    }
}
