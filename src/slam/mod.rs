//! The SLAM engine: one `Session` per robot run, fed one `Frame` at a time.

mod occupancy_map;
mod pipeline;

pub use occupancy_map::{
    FREE, ImageInterpretation, ImageMode, MapError, OCCUPIED, OccupancyMap, UNKNOWN,
};
pub use pipeline::{
    Event, FrameResult, Session, SessionConfig, SlamError, StageTiming, TrackingStatus,
};
