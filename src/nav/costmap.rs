//! The planning graph of §13: each cell free, unknown or blocked (occupied, or within the robot
//! radius of an occupied cell), an optional height layer, and the directed 8-connected edge cost.

use super::{NavError, edt};
use crate::geometry::Pose2;
use crate::slam::OccupancyMap;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::f64::consts::SQRT_2;

/// A path cost in integer ticks of [`COST_UNIT_M`]: sums are exact, so D* Lite's key ties
/// and its agreement with A* do not depend on floating-point rounding.
pub type Cost = u64;
/// An impassable edge, or no path.
pub const INF_COST: Cost = Cost::MAX;
/// Metres per cost tick.
pub const COST_UNIT_M: f64 = 1e-9;

/// A cost in metres (∞ for [`INF_COST`]).
pub fn cost_to_m(c: Cost) -> f64 {
    if c == INF_COST {
        f64::INFINITY
    } else {
        c as f64 * COST_UNIT_M
    }
}

/// A grid cell (column x, row y from the bottom).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Cell {
    pub x: u32,
    pub y: u32,
}

impl Cell {
    pub fn new(x: u32, y: u32) -> Self {
        Self { x, y }
    }
}

/// What a cell means for the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellClass {
    Free,
    Unknown,
    Blocked,
}

/// The cost-map settings of §13 (defaults from the spec).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CostParams {
    /// Cells at or above this occupancy percent are obstacles.
    pub occupied_percent: i8,
    /// Cells within this distance of an obstacle (centre to centre) are blocked.
    pub robot_radius_m: f64,
    /// Extra cost factor for entering an unknown cell (0 = D* Lite's free-space assumption).
    pub unknown_factor: f64,
    /// Cost factor per unit of uphill slope.
    pub uphill_factor: f64,
    /// Cost factor per unit of downhill slope.
    pub downhill_factor: f64,
    /// Steeper moves (|Δz| / d) are impassable.
    pub max_slope: f64,
}

impl Default for CostParams {
    fn default() -> Self {
        Self {
            occupied_percent: 65,
            robot_radius_m: 0.20,
            unknown_factor: 1.0,
            uphill_factor: 5.0,
            downhill_factor: 1.0,
            max_slope: 0.3,
        }
    }
}

impl CostParams {
    /// Refuses settings that would break the heuristic's admissibility or make no sense.
    pub fn validate(&self) -> Result<(), NavError> {
        let bad = |what: &str| Err(NavError::Param(what.to_string()));
        if !(0..=100).contains(&self.occupied_percent) {
            return bad("occupied_percent must be in 0..=100");
        }
        if !(self.robot_radius_m.is_finite() && self.robot_radius_m >= 0.0) {
            return bad("robot_radius_m must be finite and >= 0");
        }
        for (v, name) in [
            (self.unknown_factor, "unknown_factor"),
            (self.uphill_factor, "uphill_factor"),
            (self.downhill_factor, "downhill_factor"),
            (self.max_slope, "max_slope"),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(&format!("{name} must be finite and >= 0"));
            }
        }
        Ok(())
    }
}

/// The 8 moves, orthogonal first.
pub const MOVES: [(i32, i32); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, 1),
    (1, -1),
    (-1, -1),
];

/// A cost map over one occupancy grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Costmap {
    width: u32,
    height: u32,
    resolution_m: f64,
    origin: Pose2,
    params: CostParams,
    classes: Vec<CellClass>,
    heights_m: Option<Vec<f64>>,
    /// Offsets (dx, dy) within the robot radius, for local re-inflation.
    disc: Vec<(i32, i32)>,
    /// Orthogonal and diagonal step lengths in cost ticks.
    step_orth: Cost,
    step_diag: Cost,
}

impl Costmap {
    /// Classifies every cell of `map`; obstacles are inflated with the distance transform.
    pub fn from_map(map: &OccupancyMap, params: CostParams) -> Result<Self, NavError> {
        params.validate()?;
        if !(1e-6..=1e3).contains(&map.resolution_m) {
            return Err(NavError::Param(format!(
                "planning needs a resolution in [1e-6, 1e3] m, got {}",
                map.resolution_m
            )));
        }
        let radius_cells = params.robot_radius_m / map.resolution_m;
        if radius_cells > 1e5 {
            return Err(NavError::Param(format!(
                "robot_radius_m {} is more than 1e5 cells",
                params.robot_radius_m
            )));
        }
        let (w, h) = (map.width as usize, map.height as usize);
        let obstacle: Vec<bool> = map
            .cells
            .iter()
            .map(|&v| v >= params.occupied_percent)
            .collect();
        let limit = radius_limit(radius_cells);
        let d2 = edt::squared_distance(w, h, &obstacle);
        let classes = map
            .cells
            .iter()
            .zip(&d2)
            .map(|(&v, &d)| classify(v, d <= limit))
            .collect();
        Ok(Self {
            width: map.width,
            height: map.height,
            resolution_m: map.resolution_m,
            origin: map.origin,
            params,
            classes,
            heights_m: None,
            disc: disc_offsets(radius_cells),
            step_orth: (map.resolution_m / COST_UNIT_M).round() as Cost,
            step_diag: (map.resolution_m * SQRT_2 / COST_UNIT_M).round() as Cost,
        })
    }

    /// Adds a terrain height layer (metres, row-major like the map) for the slope term.
    pub fn with_heights(mut self, heights_m: Vec<f64>) -> Result<Self, NavError> {
        if heights_m.len() != self.classes.len() {
            return Err(NavError::Param(format!(
                "height layer has {} values, the map {} cells",
                heights_m.len(),
                self.classes.len()
            )));
        }
        if heights_m.iter().any(|z| !z.is_finite()) {
            return Err(NavError::Param("height layer values must be finite".into()));
        }
        self.heights_m = Some(heights_m);
        Ok(self)
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    pub fn params(&self) -> &CostParams {
        &self.params
    }

    /// The number of cells.
    pub fn len(&self) -> usize {
        self.classes.len()
    }

    /// How many cells one obstacle blocks (the robot-radius disc).
    pub fn inflation_cells(&self) -> usize {
        self.disc.len()
    }

    /// Always false: a cost map has at least one cell.
    pub fn is_empty(&self) -> bool {
        self.classes.is_empty()
    }

    /// The row-major index of a cell (which must be inside the map).
    pub fn index(&self, c: Cell) -> usize {
        c.y as usize * self.width as usize + c.x as usize
    }

    /// The cell of a row-major index.
    pub fn cell(&self, index: usize) -> Cell {
        let w = self.width as usize;
        Cell::new((index % w) as u32, (index / w) as u32)
    }

    /// The cell a (signed) position names, if it is inside the map.
    pub fn checked_cell(&self, x: i64, y: i64) -> Option<Cell> {
        (x >= 0 && y >= 0 && x < i64::from(self.width) && y < i64::from(self.height))
            .then(|| Cell::new(x as u32, y as u32))
    }

    /// The cell containing a world point, if it is inside the map.
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<Cell> {
        let (lx, ly) = self.origin.inverse().transform_point(x, y);
        let cx = (lx / self.resolution_m).floor();
        let cy = (ly / self.resolution_m).floor();
        if !(cx.is_finite() && cy.is_finite()) {
            return None;
        }
        self.checked_cell(cx as i64, cy as i64)
    }

    /// The world position of a cell's centre.
    pub fn cell_center(&self, c: Cell) -> (f64, f64) {
        self.origin.transform_point(
            (f64::from(c.x) + 0.5) * self.resolution_m,
            (f64::from(c.y) + 0.5) * self.resolution_m,
        )
    }

    /// The class of a cell.
    pub fn class(&self, c: Cell) -> CellClass {
        self.classes[self.index(c)]
    }

    /// The class at an index.
    pub fn class_at(&self, index: usize) -> CellClass {
        self.classes[index]
    }

    /// Sets a cell's class; returns whether it changed.
    pub fn set_class(&mut self, c: Cell, class: CellClass) -> bool {
        let i = self.index(c);
        let changed = self.classes[i] != class;
        self.classes[i] = class;
        changed
    }

    fn blocked_at(&self, x: i64, y: i64) -> bool {
        match self.checked_cell(x, y) {
            Some(c) => self.class(c) == CellClass::Blocked,
            None => true,
        }
    }

    /// The neighbour of `a` in direction `m` (one of [`MOVES`]), if it is inside the map.
    pub fn neighbour(&self, a: Cell, m: (i32, i32)) -> Option<Cell> {
        self.checked_cell(
            i64::from(a.x) + i64::from(m.0),
            i64::from(a.y) + i64::from(m.1),
        )
    }

    /// The directed cost of moving from `a` to its neighbour `b` (§13), in ticks: ∞ through
    /// blocked cells, corner cuts past blocked cells and slopes above `max_slope`.
    pub fn edge_cost(&self, a: Cell, b: Cell) -> Cost {
        let dx = i64::from(b.x) - i64::from(a.x);
        let dy = i64::from(b.y) - i64::from(a.y);
        debug_assert!(dx.abs() <= 1 && dy.abs() <= 1 && (dx, dy) != (0, 0));
        let (ia, ib) = (self.index(a), self.index(b));
        if self.classes[ia] == CellClass::Blocked || self.classes[ib] == CellClass::Blocked {
            return INF_COST;
        }
        let diagonal = dx != 0 && dy != 0;
        if diagonal {
            let (ax, ay) = (i64::from(a.x), i64::from(a.y));
            if self.blocked_at(ax + dx, ay) || self.blocked_at(ax, ay + dy) {
                return INF_COST;
            }
        }
        let p = &self.params;
        let mut factor = 1.0;
        if let Some(z) = &self.heights_m {
            let d_m = self.resolution_m * if diagonal { SQRT_2 } else { 1.0 };
            let s = (z[ib] - z[ia]) / d_m;
            if s.abs() > p.max_slope {
                return INF_COST;
            }
            factor *= 1.0 + p.uphill_factor * s.max(0.0) + p.downhill_factor * (-s).max(0.0);
        }
        if self.classes[ib] == CellClass::Unknown {
            factor *= 1.0 + p.unknown_factor;
        }
        let d = if diagonal {
            self.step_diag
        } else {
            self.step_orth
        };
        if factor == 1.0 {
            d
        } else {
            // factor ≥ 1, so the rounded cost is never below the step (the heuristic stays exact).
            (d as f64 * factor).round().max(d as f64) as Cost
        }
    }

    /// The octile-distance heuristic between two cells (§13), in ticks: exactly the cost of the
    /// cheapest free-space path, so it is admissible and consistent.
    pub fn heuristic(&self, a: Cell, b: Cell) -> Cost {
        let dx = Cost::from(a.x.abs_diff(b.x));
        let dy = Cost::from(a.y.abs_diff(b.y));
        dx.max(dy) * self.step_orth + dx.min(dy) * (self.step_diag - self.step_orth)
    }

    /// The cells whose class differs in `other` (a cost map of a newer map of the same size),
    /// with their new class.
    pub fn differences(&self, other: &Costmap) -> Result<Vec<(Cell, CellClass)>, NavError> {
        self.check_same_grid(other.width, other.height)?;
        Ok(self
            .classes
            .iter()
            .zip(&other.classes)
            .enumerate()
            .filter(|(_, (a, b))| a != b)
            .map(|(i, (_, &b))| (self.cell(i), b))
            .collect())
    }

    fn check_same_grid(&self, width: u32, height: u32) -> Result<(), NavError> {
        if (width, height) != (self.width, self.height) {
            return Err(NavError::Param(format!(
                "map is {width}x{height}, the cost map {}x{}",
                self.width, self.height
            )));
        }
        Ok(())
    }

    /// The class changes that `map` (this cost map's grid after some cells changed) implies, found
    /// by re-inflating only around the `changed` map cells. The cost map itself is not modified.
    pub fn changes_from_map(
        &self,
        map: &OccupancyMap,
        changed: &[Cell],
    ) -> Result<Vec<(Cell, CellClass)>, NavError> {
        self.check_same_grid(map.width, map.height)?;
        let w = self.width as usize;
        let mut seen = HashSet::new();
        let mut touched = Vec::new();
        for &c in changed {
            if self.checked_cell(i64::from(c.x), i64::from(c.y)).is_none() {
                return Err(NavError::CellOutside {
                    x: i64::from(c.x),
                    y: i64::from(c.y),
                });
            }
            for &(dx, dy) in &self.disc {
                if let Some(n) = self.neighbour(c, (dx, dy))
                    && seen.insert(n)
                {
                    touched.push(n);
                }
            }
        }
        let occupied = self.params.occupied_percent;
        let mut out = Vec::new();
        for c in touched {
            let near_obstacle = self.disc.iter().any(|&(dx, dy)| {
                self.neighbour(c, (dx, dy))
                    .is_some_and(|n| map.cells[n.y as usize * w + n.x as usize] >= occupied)
            });
            let class = classify(map.cells[c.y as usize * w + c.x as usize], near_obstacle);
            if class != self.class(c) {
                out.push((c, class));
            }
        }
        Ok(out)
    }
}

/// The largest squared cell distance that still counts as "within the radius" (with a margin so
/// an exact hit on the radius is inside).
fn radius_limit(radius_cells: f64) -> f64 {
    radius_cells * radius_cells + 1e-9
}

/// The offsets of all cells within the radius of the centre cell (including it).
fn disc_offsets(radius_cells: f64) -> Vec<(i32, i32)> {
    let r = radius_cells.floor() as i32;
    let limit = radius_limit(radius_cells);
    let mut out = Vec::new();
    for dy in -r..=r {
        for dx in -r..=r {
            if f64::from(dx * dx + dy * dy) <= limit {
                out.push((dx, dy));
            }
        }
    }
    out
}

fn classify(value: i8, near_obstacle: bool) -> CellClass {
    if near_obstacle {
        CellClass::Blocked
    } else if value < 0 {
        CellClass::Unknown
    } else {
        CellClass::Free
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::{FREE, OCCUPIED, UNKNOWN};
    use proptest::prelude::*;

    fn map(width: u32, height: u32, res: f64, cells: Vec<i8>) -> OccupancyMap {
        OccupancyMap::new(width, height, res, Pose2::identity(), cells).unwrap()
    }

    fn flat() -> CostParams {
        CostParams {
            robot_radius_m: 0.0,
            ..CostParams::default()
        }
    }

    #[test]
    fn robot_radius_inflates_obstacles_by_euclidean_distance() {
        let mut cells = vec![FREE; 11 * 11];
        cells[5 * 11 + 5] = OCCUPIED;
        let params = CostParams {
            robot_radius_m: 0.2,
            ..CostParams::default()
        };
        let cm = Costmap::from_map(&map(11, 11, 0.05, cells), params).unwrap();
        // Radius 4 cells: (4, 0) is blocked, (3, 3) (distance 4.24) is not.
        assert_eq!(cm.class(Cell::new(9, 5)), CellClass::Blocked);
        assert_eq!(cm.class(Cell::new(5, 1)), CellClass::Blocked);
        assert_eq!(cm.class(Cell::new(10, 5)), CellClass::Free);
        assert_eq!(cm.class(Cell::new(8, 8)), CellClass::Free);
        assert_eq!(cm.class(Cell::new(7, 8)), CellClass::Blocked);
    }

    #[test]
    fn unknown_cells_cost_more_to_enter() {
        let cells = vec![FREE, UNKNOWN, FREE];
        let cm = Costmap::from_map(&map(3, 1, 1.0, cells), flat()).unwrap();
        assert_eq!(
            cost_to_m(cm.edge_cost(Cell::new(0, 0), Cell::new(1, 0))),
            2.0
        );
        assert_eq!(
            cost_to_m(cm.edge_cost(Cell::new(1, 0), Cell::new(2, 0))),
            1.0
        );
    }

    #[test]
    fn no_corner_cutting_past_blocked_cells() {
        // (1, 0) occupied: the diagonal (0, 0) → (1, 1) passes its corner.
        let cells = vec![FREE, OCCUPIED, FREE, FREE];
        let cm = Costmap::from_map(&map(2, 2, 1.0, cells), flat()).unwrap();
        assert_eq!(cm.edge_cost(Cell::new(0, 0), Cell::new(1, 1)), INF_COST);
        assert_eq!(
            cost_to_m(cm.edge_cost(Cell::new(0, 0), Cell::new(0, 1))),
            1.0
        );
        assert_eq!(cm.edge_cost(Cell::new(0, 0), Cell::new(1, 0)), INF_COST);
    }

    #[test]
    fn slope_costs_are_asymmetric_and_capped() {
        // §13: res 0.1, a diagonal step rising 0.02 m costs 0.2414.
        let cm = Costmap::from_map(&map(2, 2, 0.1, vec![FREE; 4]), flat())
            .unwrap()
            .with_heights(vec![0.0, 0.0, 0.0, 0.02])
            .unwrap();
        let (a, b) = (Cell::new(0, 0), Cell::new(1, 1));
        let up = cost_to_m(cm.edge_cost(a, b));
        assert!((up - 0.2414).abs() < 1e-4, "{up}");
        let d = 0.1 * SQRT_2;
        let s = 0.02 / d;
        assert!((up - d * (1.0 + 5.0 * s)).abs() < 1e-8);
        let down = cost_to_m(cm.edge_cost(b, a));
        assert!((down - d * (1.0 + s)).abs() < 1e-8);
        assert!(up > down);
        let steep = Costmap::from_map(&map(2, 1, 0.1, vec![FREE; 2]), flat())
            .unwrap()
            .with_heights(vec![0.0, 0.031])
            .unwrap();
        assert_eq!(steep.edge_cost(Cell::new(0, 0), Cell::new(1, 0)), INF_COST);
        assert_eq!(steep.edge_cost(Cell::new(1, 0), Cell::new(0, 0)), INF_COST);
    }

    #[test]
    fn bad_params_and_layers_are_refused() {
        let m = map(2, 2, 0.1, vec![FREE; 4]);
        for p in [
            CostParams {
                robot_radius_m: -1.0,
                ..CostParams::default()
            },
            CostParams {
                unknown_factor: f64::NAN,
                ..CostParams::default()
            },
            CostParams {
                occupied_percent: -3,
                ..CostParams::default()
            },
            CostParams {
                robot_radius_m: 1e9,
                ..CostParams::default()
            },
        ] {
            assert!(Costmap::from_map(&m, p).is_err());
        }
        let cm = Costmap::from_map(&m, CostParams::default()).unwrap();
        assert!(cm.clone().with_heights(vec![0.0; 3]).is_err());
        assert!(cm.with_heights(vec![0.0, f64::NAN, 0.0, 0.0]).is_err());
    }

    #[test]
    fn heuristic_is_octile() {
        let cm = Costmap::from_map(&map(5, 5, 0.5, vec![FREE; 25]), flat()).unwrap();
        let h = cost_to_m(cm.heuristic(Cell::new(0, 0), Cell::new(4, 1)));
        assert!((h - 0.5 * (4.0 + (SQRT_2 - 1.0))).abs() < 1e-8);
    }

    proptest! {
        #[test]
        fn local_reinflation_matches_a_full_rebuild(
            seed_cells in proptest::collection::vec(prop_oneof![Just(FREE), Just(OCCUPIED), Just(UNKNOWN), Just(FREE)], 20 * 15),
            edits in proptest::collection::vec((0u32..20, 0u32..15, prop_oneof![Just(FREE), Just(OCCUPIED), Just(UNKNOWN)]), 1..12),
            radius in 0.0f64..0.25,
        ) {
            let params = CostParams { robot_radius_m: radius, ..CostParams::default() };
            let before = map(20, 15, 0.05, seed_cells);
            let cm = Costmap::from_map(&before, params).unwrap();
            let mut after = before.clone();
            let mut changed = Vec::new();
            for (x, y, v) in edits {
                after.set(i64::from(x), i64::from(y), v).unwrap();
                changed.push(Cell::new(x, y));
            }
            let rebuilt = Costmap::from_map(&after, params).unwrap();
            let mut local = cm.changes_from_map(&after, &changed).unwrap();
            let mut full = cm.differences(&rebuilt).unwrap();
            local.sort_by_key(|(c, _)| *c);
            full.sort_by_key(|(c, _)| *c);
            prop_assert_eq!(local, full);
        }
    }
}
