//! The SLAM engine: one `Session` per robot run, fed one `Frame` at a time.

mod occupancy_map;
mod pipeline;
pub mod scan_matcher;
#[cfg(test)]
pub(crate) mod synthetic_room;

pub use occupancy_map::{
    FREE, ImageInterpretation, ImageMode, MapError, OCCUPIED, OccupancyMap, UNKNOWN,
};
pub use pipeline::{
    Event, FrameResult, Session, SessionConfig, SlamError, StageTiming, TrackingStatus,
};
