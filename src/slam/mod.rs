//! The SLAM engine: one `Session` per robot run, fed one `Frame` at a time.

mod pipeline;

pub use pipeline::{
    Event, FrameResult, Session, SessionConfig, SlamError, StageTiming, TrackingStatus,
};
