//! The 2-D lidar: one horizontal ray per beam at the lidar's height, first crossing wins.

use super::scene::{Prim, Scene, Scratch, WallSurface};
use crate::geometry::Pose2;
use crate::sensors::LidarConfig;

/// Height of the lidar's scan plane above the floor, metres.
pub const LIDAR_HEIGHT_M: f64 = 0.25;

/// True ranges (metres, `f32::INFINITY` = no return within range) of every beam for a base at
/// `base`.
pub fn scan_ranges(
    scene: &Scene,
    base: &Pose2,
    lidar: &LidarConfig,
    scratch: &mut Scratch,
) -> Vec<f32> {
    let sensor = base.compose(&lidar.mount);
    let n = ((lidar.angle_max_rad - lidar.angle_min_rad) / lidar.angle_increment_rad).round()
        as usize
        + 1;
    let r_max = f64::from(lidar.range_max_m);
    (0..n)
        .map(|i| {
            let a = sensor.theta + lidar.angle_min_rad + i as f64 * lidar.angle_increment_rad;
            let u = [a.cos(), a.sin()];
            scene.collect_hits([sensor.x, sensor.y], u, r_max, scratch);
            scratch
                .hits
                .iter()
                .find(|h| match h.prim {
                    Prim::Wall(w) => {
                        scene.walls[w as usize].surface_at(h.s, LIDAR_HEIGHT_M) != WallSurface::Gap
                    }
                    Prim::Part(p) => {
                        let part = &scene.parts[p as usize];
                        LIDAR_HEIGHT_M >= part.z0 && LIDAR_HEIGHT_M <= part.z1
                    }
                })
                .map_or(f32::INFINITY, |h| h.r_in.max(0.0) as f32)
        })
        .collect()
}
