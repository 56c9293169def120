//! Turning the dynamic grid into the shared `OccupancyMap` snapshot, and re-rendering the grid
//! from keyframes after the pose graph moved them.

use super::dynamic_grid::DynamicGrid;
use super::keyframes::Keyframe;
use super::occupancy_map::{OccupancyMap, UNKNOWN};
use crate::geometry::Pose2;

/// The grid as a ROS-style map: −1 for never-observed cells, else round(100·π). The origin is the
/// lower-left corner of the tight box around every observed cell.
pub fn to_occupancy_map(grid: &DynamicGrid) -> OccupancyMap {
    let res = grid.resolution_m();
    let mut lo = (i32::MAX, i32::MAX);
    let mut hi = (i32::MIN, i32::MIN);
    grid.for_each_observed(|c, _, _| {
        lo = (lo.0.min(c.0), lo.1.min(c.1));
        hi = (hi.0.max(c.0), hi.1.max(c.1));
    });
    if lo.0 > hi.0 {
        return OccupancyMap {
            width: 1,
            height: 1,
            resolution_m: res,
            origin: Pose2::identity(),
            cells: vec![UNKNOWN],
        };
    }
    let width = (hi.0 - lo.0 + 1) as u32;
    let height = (hi.1 - lo.1 + 1) as u32;
    let mut cells = vec![UNKNOWN; width as usize * height as usize];
    grid.for_each_observed(|c, _, p| {
        let i = (c.1 - lo.1) as usize * width as usize + (c.0 - lo.0) as usize;
        cells[i] = (p * 100.0).round().clamp(0.0, 100.0) as i8;
    });
    OccupancyMap {
        width,
        height,
        resolution_m: res,
        origin: Pose2::new(f64::from(lo.0) * res, f64::from(lo.1) * res, 0.0),
        cells,
    }
}

/// Clears the grid and inserts every keyframe's scan at its current pose, in order, with the
/// keyframe stamps (so dynamic cells keep their timing); `after_each` sees the grid after each
/// keyframe (change detection folds in the cells that settled).
pub fn render_keyframes(
    grid: &mut DynamicGrid,
    keyframes: &[Keyframe],
    mut after_each: impl FnMut(&mut DynamicGrid),
) {
    grid.clear();
    for k in keyframes {
        grid.insert_scan(&k.sensor_pose(), &k.scan, None, k.stamp);
        after_each(grid);
    }
}
