//! A planned path on the cost map: its cells, cost and length, and the poses a robot follows.

use super::{Cell, Costmap};
use crate::geometry::Pose2;
use serde::{Deserialize, Serialize};
use std::f64::consts::SQRT_2;

/// A path from the start cell to the goal cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedPath {
    /// The cells from start to goal, each a neighbour of the one before.
    pub cells: Vec<Cell>,
    /// The sum of the §13 edge costs along the path, in metres.
    pub cost: f64,
    /// The same cost in exact integer ticks (see [`super::COST_UNIT_M`]).
    pub cost_ticks: super::Cost,
    /// The geometric length of the path, in metres.
    pub length_m: f64,
}

impl PlannedPath {
    /// The path through `cells`, costed on `costmap`.
    pub fn from_cells(costmap: &Costmap, cells: Vec<Cell>) -> Self {
        let mut cost_ticks: super::Cost = 0;
        let mut length_m = 0.0;
        for pair in cells.windows(2) {
            cost_ticks = cost_ticks.saturating_add(costmap.edge_cost(pair[0], pair[1]));
            let diagonal = pair[0].x != pair[1].x && pair[0].y != pair[1].y;
            length_m += costmap.resolution_m() * if diagonal { SQRT_2 } else { 1.0 };
        }
        Self {
            cells,
            cost: super::costmap::cost_to_m(cost_ticks),
            cost_ticks,
            length_m,
        }
    }

    /// World poses at the cell centres, each heading towards the next cell (the last keeps the
    /// previous heading).
    pub fn poses(&self, costmap: &Costmap) -> Vec<Pose2> {
        let points: Vec<(f64, f64)> = self.cells.iter().map(|&c| costmap.cell_center(c)).collect();
        let mut theta = 0.0;
        let mut out = Vec::with_capacity(points.len());
        for (i, &(x, y)) in points.iter().enumerate() {
            if let Some(&(nx, ny)) = points.get(i + 1) {
                theta = (ny - y).atan2(nx - x);
            }
            out.push(Pose2::new(x, y, theta));
        }
        out
    }
}
