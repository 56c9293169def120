//! Navigation (§13): a cost map over the occupancy grid, D* Lite replanning as cells change,
//! and plain A* as the reference it must agree with.

mod astar;
mod costmap;
mod dstar_lite;
mod edt;
mod live;
mod path;
mod queue;
mod render;

pub use astar::{AStarResult, astar};
pub use costmap::{
    COST_UNIT_M, Cell, CellClass, Cost, CostParams, Costmap, INF_COST, MOVES, cost_to_m,
};
pub use dstar_lite::{DStarLite, SearchStats};
pub use live::{LivePlanner, MapUpdate, Plan};
pub use path::PlannedPath;
pub use render::{plan_image, plan_png};

use crate::slam::MapError;
use thiserror::Error;

/// Why a plan could not be made. A refused request leaves the planner as it was.
#[derive(Debug, Error)]
pub enum NavError {
    #[error("{which} ({x}, {y}) is outside the map")]
    OutsideMap { which: &'static str, x: f64, y: f64 },
    #[error("cell ({x}, {y}) is outside the map")]
    CellOutside { x: i64, y: i64 },
    #[error("start cell ({}, {}) is blocked (occupied or within the robot radius of an obstacle)", .0.x, .0.y)]
    StartBlocked(Cell),
    #[error("goal cell ({}, {}) is blocked (occupied or within the robot radius of an obstacle)", .0.x, .0.y)]
    GoalBlocked(Cell),
    #[error("no path from cell ({}, {}) to cell ({}, {})", .start.x, .start.y, .goal.x, .goal.y)]
    NoPath { start: Cell, goal: Cell },
    #[error("path extraction stopped at cell ({}, {}): no neighbour is closer to the goal", .0.x, .0.y)]
    PathLoop(Cell),
    #[error("nav: {0}")]
    Param(String),
    #[error(transparent)]
    Map(#[from] MapError),
}

impl NavError {
    /// A stable machine-readable name for the error (used as a problem type by the service).
    pub fn kind(&self) -> &'static str {
        match self {
            NavError::OutsideMap { .. } | NavError::CellOutside { .. } => "outside-map",
            NavError::StartBlocked(_) => "start-blocked",
            NavError::GoalBlocked(_) => "goal-blocked",
            NavError::NoPath { .. } => "no-path",
            NavError::PathLoop(_) => "path-loop",
            NavError::Param(_) => "invalid-parameter",
            NavError::Map(_) => "invalid-map",
        }
    }
}
