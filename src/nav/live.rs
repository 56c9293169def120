//! A plan kept up to date on a changing map: world coordinates in, D* Lite underneath, map
//! snapshots diffed into cell changes so each replan repairs only what changed.

use super::{Cell, CostParams, Costmap, DStarLite, NavError, PlannedPath};
use crate::geometry::Pose2;
use crate::slam::OccupancyMap;
use serde::{Deserialize, Serialize};

/// A plan as the CLI and the service report it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Poses at the centres of the path's cells, start first, each facing the next.
    pub poses: Vec<Pose2>,
    /// The geometric length of the path, in metres.
    pub length_m: f64,
    /// The §13 cost of the path (metres, weighted by unknown cells and slopes).
    pub cost: f64,
    /// Vertices the search expanded for this plan (0 if nothing changed since the last).
    pub cells_expanded: u64,
    /// The path's cells.
    pub cells: Vec<Cell>,
}

/// What a map update did to the planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapUpdate {
    /// Map cells whose value changed.
    pub map_cells_changed: usize,
    /// Cost-map cells whose class changed (the D* Lite update).
    pub cost_cells_changed: usize,
    /// Whether the map's size or pose changed, so the planner started over.
    pub restarted: bool,
}

/// A D* Lite plan between world points on the latest map snapshot.
#[derive(Debug, Clone)]
pub struct LivePlanner {
    map: OccupancyMap,
    params: CostParams,
    planner: DStarLite,
    start_xy: (f64, f64),
    goal_xy: (f64, f64),
}

fn cell_at(costmap: &Costmap, which: &'static str, (x, y): (f64, f64)) -> Result<Cell, NavError> {
    costmap
        .world_to_cell(x, y)
        .ok_or(NavError::OutsideMap { which, x, y })
}

impl LivePlanner {
    /// A planner from `start_xy` to `goal_xy` (world metres) on `map`; nothing is searched yet.
    pub fn new(
        map: &OccupancyMap,
        params: CostParams,
        start_xy: (f64, f64),
        goal_xy: (f64, f64),
    ) -> Result<Self, NavError> {
        let costmap = Costmap::from_map(map, params)?;
        let start = cell_at(&costmap, "start", start_xy)?;
        let goal = cell_at(&costmap, "goal", goal_xy)?;
        Ok(Self {
            map: map.clone(),
            params,
            planner: DStarLite::new(costmap, start, goal)?,
            start_xy,
            goal_xy,
        })
    }

    pub fn goal_xy(&self) -> (f64, f64) {
        self.goal_xy
    }

    pub fn planner(&self) -> &DStarLite {
        &self.planner
    }

    pub fn costmap(&self) -> &Costmap {
        self.planner.costmap()
    }

    /// Repairs the search if needed and returns the current plan.
    pub fn plan(&mut self) -> Result<Plan, NavError> {
        let before = self.planner.stats().expanded_total;
        let path = self.planner.plan()?;
        let expanded = self.planner.stats().expanded_total - before;
        Ok(self.report(path, expanded))
    }

    fn report(&self, path: PlannedPath, cells_expanded: u64) -> Plan {
        Plan {
            poses: path.poses(self.planner.costmap()),
            length_m: path.length_m,
            cost: path.cost,
            cells_expanded,
            cells: path.cells,
        }
    }

    /// Moves the start (the robot's position, world metres).
    pub fn move_start(&mut self, xy: (f64, f64)) -> Result<(), NavError> {
        let cell = cell_at(self.planner.costmap(), "start", xy)?;
        self.planner.move_start(cell)?;
        self.start_xy = xy;
        Ok(())
    }

    /// Takes a newer snapshot of the map. Same grid: the changed cells are re-inflated locally
    /// and handed to D* Lite. Grown or moved grid: the planner starts over on it.
    pub fn update_map(&mut self, map: &OccupancyMap) -> Result<MapUpdate, NavError> {
        let same_grid = map.width == self.map.width
            && map.height == self.map.height
            && map.resolution_m == self.map.resolution_m
            && map.origin == self.map.origin;
        if !same_grid {
            let fresh = LivePlanner::new(map, self.params, self.start_xy, self.goal_xy)?;
            let changed = map.cells.len();
            *self = fresh;
            return Ok(MapUpdate {
                map_cells_changed: changed,
                cost_cells_changed: changed,
                restarted: true,
            });
        }
        let changed: Vec<Cell> = self
            .map
            .cells
            .iter()
            .zip(&map.cells)
            .enumerate()
            .filter(|(_, (a, b))| a != b)
            .map(|(i, _)| self.planner.costmap().cell(i))
            .collect();
        let costmap = self.planner.costmap();
        let class_changes =
            if changed.len().saturating_mul(costmap.inflation_cells()) > costmap.len() {
                costmap.differences(&Costmap::from_map(map, self.params)?)?
            } else {
                costmap.changes_from_map(map, &changed)?
            };
        let cost_cells_changed = self.planner.update_cells(&class_changes)?;
        self.map.cells.copy_from_slice(&map.cells);
        Ok(MapUpdate {
            map_cells_changed: changed.len(),
            cost_cells_changed,
            restarted: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nav::{CellClass, astar};
    use crate::slam::{FREE, OCCUPIED};

    fn room() -> OccupancyMap {
        // 4 m × 2 m at 0.05 m, walls around, origin at (-1, -1).
        let (w, h) = (80u32, 40u32);
        let mut m = OccupancyMap::filled(w, h, 0.05, Pose2::new(-1.0, -1.0, 0.0), FREE).unwrap();
        for x in 0..w {
            m.set(i64::from(x), 0, OCCUPIED).unwrap();
            m.set(i64::from(x), i64::from(h - 1), OCCUPIED).unwrap();
        }
        for y in 0..h {
            m.set(0, i64::from(y), OCCUPIED).unwrap();
            m.set(i64::from(w - 1), i64::from(y), OCCUPIED).unwrap();
        }
        m
    }

    #[test]
    fn plans_in_world_coordinates_and_replans_around_a_new_box() {
        let mut map = room();
        let mut lp =
            LivePlanner::new(&map, CostParams::default(), (-0.5, 0.0), (2.5, 0.0)).unwrap();
        let first = lp.plan().unwrap();
        let p0 = first.poses[0];
        assert!((p0.x - -0.475).abs() < 1e-9 && (p0.y - 0.025).abs() < 1e-9);
        assert!((first.length_m - 3.0).abs() < 1e-9);
        // Nothing changed: the same plan with no work.
        assert_eq!(lp.plan().unwrap().cells_expanded, 0);

        // The robot drives 1 m, then a box appears across the line just ahead of it.
        lp.move_start((0.5, 0.0)).unwrap();
        for y in 15..25 {
            for x in 36..40 {
                map.set(x, y, OCCUPIED).unwrap();
            }
        }
        let up = lp.update_map(&map).unwrap();
        assert_eq!(up.map_cells_changed, 40);
        assert!(up.cost_cells_changed > 40);
        let second = lp.plan().unwrap();
        let cm = Costmap::from_map(&map, CostParams::default()).unwrap();
        for c in &second.cells {
            assert_ne!(cm.class(*c), CellClass::Blocked);
        }
        let reference = astar(&cm, second.cells[0], *second.cells.last().unwrap()).unwrap();
        assert!(second.length_m > 2.0 + 1e-9);
        assert!((second.cost - reference.path.cost).abs() < 1e-9);
        assert!(second.cells_expanded > 0);

        // A box far from the path: the search repairs almost nothing.
        for y in 30..35 {
            for x in 5..10 {
                map.set(x, y, OCCUPIED).unwrap();
            }
        }
        lp.update_map(&map).unwrap();
        let third = lp.plan().unwrap();
        assert_eq!(third.cells, second.cells);
        assert!(third.cells_expanded < 10, "{}", third.cells_expanded);
    }

    #[test]
    fn points_outside_the_map_are_refused_and_change_nothing() {
        let map = room();
        assert!(matches!(
            LivePlanner::new(&map, CostParams::default(), (-5.0, 0.0), (1.0, 0.0)),
            Err(NavError::OutsideMap { which: "start", .. })
        ));
        let mut lp =
            LivePlanner::new(&map, CostParams::default(), (-0.5, 0.0), (2.5, 0.0)).unwrap();
        let before = lp.plan().unwrap();
        assert!(lp.move_start((9.0, 9.0)).is_err());
        assert_eq!(lp.plan().unwrap().cells, before.cells);
    }

    #[test]
    fn a_grown_map_restarts_the_planner() {
        let map = room();
        let mut lp =
            LivePlanner::new(&map, CostParams::default(), (-0.5, 0.0), (2.5, 0.0)).unwrap();
        lp.plan().unwrap();
        let bigger =
            OccupancyMap::filled(100, 50, 0.05, Pose2::new(-1.5, -1.5, 0.0), FREE).unwrap();
        let up = lp.update_map(&bigger).unwrap();
        assert!(up.restarted);
        let plan = lp.plan().unwrap();
        assert!((plan.length_m - 3.0).abs() < 1e-9);
    }
}
