//! The world's floor plan as an occupancy grid, the ground truth for navigation: walls
//! (closed doors and windows included, open doors left out) and objects occupied, the floor
//! of every zone free, everything else unknown.

use super::SimError;
use super::world::{Footprint, OpeningKind, Wall, World};
use crate::geometry::Pose2;
use crate::slam::{FREE, OCCUPIED, OccupancyMap, UNKNOWN};

/// Walls are drawn this thick, centred on their segment.
pub const WALL_THICKNESS_M: f64 = 0.1;

/// Unknown margin around the plan's outline.
const MARGIN_M: f64 = 0.5;

/// Rasterises `world` at `resolution_m` (cell values 0, 100 or -1).
pub fn floor_map(world: &World, resolution_m: f64) -> Result<OccupancyMap, SimError> {
    if !(resolution_m.is_finite() && resolution_m >= 0.01) {
        return Err(SimError::Options(format!(
            "floor map resolution must be at least 0.01 m, got {resolution_m}"
        )));
    }
    let points = world
        .zones
        .iter()
        .flat_map(|z| [z.min, z.max])
        .chain(world.walls.iter().flat_map(|w| [w.from, w.to]));
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in points {
        lo = [lo[0].min(p[0]), lo[1].min(p[1])];
        hi = [hi[0].max(p[0]), hi[1].max(p[1])];
    }
    if lo[0] > hi[0] {
        return Err(SimError::World("the world has no zones or walls".into()));
    }
    let cells = |k: usize| ((hi[k] - lo[k] + 2.0 * MARGIN_M) / resolution_m).ceil() as u32;
    let origin = Pose2::new(lo[0] - MARGIN_M, lo[1] - MARGIN_M, 0.0);
    let mut map = OccupancyMap::filled(cells(0), cells(1), resolution_m, origin, UNKNOWN)
        .map_err(|e| SimError::World(format!("floor map: {e}")))?;
    for z in &world.zones {
        for_cells_in(&mut map, z.min, z.max, |m, x, y| {
            let (cx, cy) = m.cell_center(x, y);
            if cx >= z.min[0] && cx <= z.max[0] && cy >= z.min[1] && cy <= z.max[1] {
                set(m, x, y, FREE);
            }
        });
    }
    for w in &world.walls {
        draw_wall(&mut map, w);
    }
    for o in &world.objects {
        paint_footprint(&mut map, &o.footprint(), OCCUPIED);
    }
    Ok(map)
}

/// Sets every cell whose centre lies inside `footprint` (and the centre's own cell) to `value`.
pub fn paint_footprint(map: &mut OccupancyMap, footprint: &Footprint, value: i8) {
    let poly = &footprint.polygon;
    let (mut lo, mut hi) = (footprint.center, footprint.center);
    for p in poly {
        lo = [lo[0].min(p[0]), lo[1].min(p[1])];
        hi = [hi[0].max(p[0]), hi[1].max(p[1])];
    }
    for_cells_in(map, lo, hi, |m, x, y| {
        let (cx, cy) = m.cell_center(x, y);
        if inside(poly, cx, cy) {
            set(m, x, y, value);
        }
    });
    let (x, y) = map.world_to_cell_unbounded(footprint.center[0], footprint.center[1]);
    set(map, x, y, value);
}

fn draw_wall(map: &mut OccupancyMap, w: &Wall) {
    let half = WALL_THICKNESS_M / 2.0;
    let len = w.length_m();
    let (ux, uy) = ((w.to[0] - w.from[0]) / len, (w.to[1] - w.from[1]) / len);
    let lo = [w.from[0].min(w.to[0]) - half, w.from[1].min(w.to[1]) - half];
    let hi = [w.from[0].max(w.to[0]) + half, w.from[1].max(w.to[1]) + half];
    for_cells_in(map, lo, hi, |m, x, y| {
        let (cx, cy) = m.cell_center(x, y);
        let (px, py) = (cx - w.from[0], cy - w.from[1]);
        let along = px * ux + py * uy;
        let across = (px * uy - py * ux).abs();
        let clamped = along.clamp(0.0, len);
        let d = (along - clamped).hypot(across);
        let open = w
            .openings
            .iter()
            .any(|o| o.kind == OpeningKind::OpenDoor && along > o.start_m && along < o.end_m);
        if d <= half && !open {
            set(m, x, y, OCCUPIED);
        }
    });
}

/// Calls `f` for every cell of the map overlapping the rectangle [lo, hi].
fn for_cells_in(
    map: &mut OccupancyMap,
    lo: [f64; 2],
    hi: [f64; 2],
    mut f: impl FnMut(&mut OccupancyMap, i64, i64),
) {
    let (x0, y0) = map.world_to_cell_unbounded(lo[0], lo[1]);
    let (x1, y1) = map.world_to_cell_unbounded(hi[0], hi[1]);
    for y in y0.max(0)..=y1.min(i64::from(map.height) - 1) {
        for x in x0.max(0)..=x1.min(i64::from(map.width) - 1) {
            f(map, x, y);
        }
    }
}

fn set(map: &mut OccupancyMap, x: i64, y: i64, value: i8) {
    if map.contains(x, y) {
        let _ = map.set(x, y, value);
    }
}

/// Even-odd point-in-polygon test.
fn inside(poly: &[[f64; 2]], x: f64, y: f64) -> bool {
    let mut result = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0] {
            result = !result;
        }
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::default_world;

    fn value_at(map: &OccupancyMap, x: f64, y: f64) -> i8 {
        let (cx, cy) = map.world_to_cell(x, y).unwrap();
        map.get(i64::from(cx), i64::from(cy)).unwrap()
    }

    #[test]
    fn the_default_building_has_walls_doors_objects_and_unknown_outside() {
        let world = default_world();
        let map = floor_map(&world, 0.05).unwrap();
        // The passage floor, between its objects.
        assert_eq!(value_at(&map, 8.0, 1.3), FREE);
        // The wall between the passage and the offices, and an office's closed door in it.
        assert_eq!(value_at(&map, 4.0, 2.6), OCCUPIED);
        assert_eq!(value_at(&map, 9.0, 2.6), OCCUPIED);
        // A classroom's open door (1–2 m along its wall from x = 3).
        assert_eq!(value_at(&map, 4.5, 0.0), FREE);
        assert_eq!(value_at(&map, 5.5, 0.0), OCCUPIED);
        // Object 1, a box at (6.2, 2.3).
        assert_eq!(value_at(&map, 6.2, 2.3), OCCUPIED);
        // Outside the building.
        assert_eq!(value_at(&map, 40.0, 10.0), UNKNOWN);
    }

    #[test]
    fn a_painted_footprint_covers_the_object_and_can_be_cleared() {
        let world = default_world();
        let mut map = floor_map(&world, 0.05).unwrap();
        let o = &world.objects[0];
        paint_footprint(&mut map, &o.footprint(), FREE);
        assert_eq!(value_at(&map, o.x_m, o.y_m), FREE);
        assert_eq!(value_at(&map, o.x_m + 0.25, o.y_m), FREE);
        paint_footprint(&mut map, &o.footprint(), OCCUPIED);
        assert_eq!(value_at(&map, o.x_m + 0.25, o.y_m), OCCUPIED);
        assert_eq!(value_at(&map, o.x_m + 0.4, o.y_m), FREE);
    }

    #[test]
    fn a_bad_resolution_is_refused() {
        assert!(floor_map(&default_world(), 0.0).is_err());
        assert!(floor_map(&default_world(), f64::NAN).is_err());
    }
}
