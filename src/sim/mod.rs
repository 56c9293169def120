//! The simulator: a built-in building (or any world file), a differential-drive robot with
//! noisy wheel odometry, a ray-cast RGB-D camera with shadows and highlights, a 2-D lidar,
//! scenario scripts with ground truth, a dataset writer and a top-view preview.
//!
//! # In-process API
//!
//! ```no_run
//! use dikslam::sim::{Scenario, ScenarioKind, SimOptions};
//! let opts = SimOptions { seed: 7, frames: Some(50), ..SimOptions::default() };
//! let run = Scenario::new(ScenarioKind::Kidnap, &opts)?;
//! let sensors = run.sensor_config();            // camera, mount, depth scale 5000, lidar
//! let truth = run.truth();                      // kidnaps, object changes, lighting
//! for f in run.frames() {                       // rendered lazily, one at a time
//!     let f = f?;
//!     let _ = (&f.frame, f.base_truth, f.camera_truth, &f.shadow_mask, &f.highlight_mask);
//! }
//! let (_day1, _day2) = Scenario::sessions(&opts)?; // `sessions` yields two runs
//! # let _ = (sensors, truth);
//! # Ok::<(), dikslam::sim::SimError>(())
//! ```
//!
//! * Frames come at `rate_hz` (default 10 Hz) with stamps `index / rate_hz`. Each carries
//!   wheel odometry (the cumulative pose in the odometry frame, which starts at the identity at
//!   the first frame's true pose), an RGB image, a 16-bit depth image (5000 units per metre,
//!   exact before noise) and a lidar scan (default 270°, 0.5°, 0.05–20 m, σ 1 cm).
//! * A kidnap happens between frame `frame_index − 1` and `frame_index`: the true pose jumps,
//!   the odometry of `frame_index` equals that of the frame before (no motion reported).
//! * `SimOptions::default()` is 320×240, the default camera mount (0.5 m, level), sun at 10 h,
//!   lamps on, 3 kidnaps, no photometric noise except `illumination` (+10 %).
//! * Masks: see [`render::lighting`] for their exact definitions.
//!
//! Modules: `world` (file format), `default_world`, `route`, `odometry`, `render` (scene,
//! camera, lighting, lidar), `noise`, `scenarios`, `run`, `writer`, `preview`, `floor_map`
//! (the world as an occupancy grid, for navigation).

mod default_world;
mod error;
pub mod floor_map;
pub mod noise;
pub mod odometry;
pub mod preview;
pub mod render;
pub mod route;
mod run;
pub mod scenarios;
pub mod world;
pub mod writer;

pub use default_world::default_world;
pub use error::SimError;
pub use floor_map::{floor_map, paint_footprint};
pub use render::{Lighting, SunPosition};
pub use run::{Scenario, SimFrame, SimFrames, SimRun};
pub use scenarios::{
    ChangeKind, Kidnap, LightingTruth, ObjectChange, Resolution, ScenarioKind, ScenarioTruth,
    SimOptions, SunSetting,
};
pub use world::{LightColors, World};

#[cfg(test)]
mod tests;
