//! Ray-cast rendering of the 2.5-D world: the compiled scene, materials, lighting with hard
//! shadows and highlights, the RGB-D camera and the 2-D lidar.

pub mod camera;
pub mod floor_cache;
pub mod floor_light;
pub mod glint;
pub mod lamp_index;
pub mod lattice;
pub mod lidar;
pub mod lighting;
mod num;
pub mod scene;
pub mod shadow_memo;
pub mod shadow_truth;
pub mod texture;
pub mod wall_cache;

pub use camera::{View, render};
pub use lighting::{HIGHLIGHT_THRESHOLD, Lighting, SHADOW_FRACTION, SunPosition, VISIBLE_CONTRAST};
pub use scene::{Scene, Scratch};
