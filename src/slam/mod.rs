//! The SLAM engine: one `Session` per robot run, fed one `Frame` at a time.

pub mod carry;
pub mod changes;
pub mod config;
pub mod dynamic_grid;
pub mod keyframes;
pub mod kidnap;
pub mod likelihood_field;
pub mod local_map;
pub mod loop_closure;
pub mod loop_filter;
pub mod map_render;
pub mod mcl;
mod occupancy_map;
mod pipeline;
pub mod place_recognition;
pub mod pose_graph;
pub mod scan_descriptor;
pub mod scan_matcher;
#[cfg(test)]
pub(crate) mod synthetic_room;

pub use changes::{ChangeKind, ChangeRegion};
pub use config::{
    ConfigError, OdometryConfig, OdometrySource, SessionConfig, SessionMode, StageSwitches,
};
pub use keyframes::Keyframe;
pub use kidnap::KidnapCause;
pub use mcl::Particle;
pub use occupancy_map::{
    FREE, ImageInterpretation, ImageMode, MapError, OCCUPIED, OccupancyMap, UNKNOWN,
};
pub use pipeline::{
    Event, FrameResult, ReferenceMap, Session, SlamError, StageTiming, TrackingStatus,
};
