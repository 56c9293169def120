//! Plain A* on the same graph and edge cost as D* Lite: the reference its paths must match.

use super::costmap::{Cost, INF_COST};
use super::queue::{Key, LazyQueue};
use super::{Cell, CellClass, Costmap, MOVES, NavError, PlannedPath};

/// An A* path and how many vertices were expanded to find it.
#[derive(Debug, Clone, PartialEq)]
pub struct AStarResult {
    pub path: PlannedPath,
    pub expanded: u64,
}

/// The cheapest path from `start` to `goal` with the octile heuristic (consistent, so each
/// vertex is expanded at most once).
pub fn astar(costmap: &Costmap, start: Cell, goal: Cell) -> Result<AStarResult, NavError> {
    for c in [start, goal] {
        if costmap
            .checked_cell(i64::from(c.x), i64::from(c.y))
            .is_none()
        {
            return Err(NavError::CellOutside {
                x: i64::from(c.x),
                y: i64::from(c.y),
            });
        }
    }
    if costmap.class(start) == CellClass::Blocked {
        return Err(NavError::StartBlocked(start));
    }
    if costmap.class(goal) == CellClass::Blocked {
        return Err(NavError::GoalBlocked(goal));
    }
    let n = costmap.len();
    let (s, t) = (costmap.index(start), costmap.index(goal));
    let mut g: Vec<Cost> = vec![INF_COST; n];
    let mut parent = vec![usize::MAX; n];
    let mut closed = vec![false; n];
    let mut open = LazyQueue::new(n);
    g[s] = 0;
    open.insert(s, Key(costmap.heuristic(start, goal), Cost::MAX));
    let mut expanded = 0u64;
    while let Some((_, u)) = open.pop() {
        expanded += 1;
        if u == t {
            let mut cells = vec![goal];
            let mut cur = t;
            while cur != s {
                cur = parent[cur];
                cells.push(costmap.cell(cur));
            }
            cells.reverse();
            return Ok(AStarResult {
                path: PlannedPath::from_cells(costmap, cells),
                expanded,
            });
        }
        closed[u] = true;
        let cu = costmap.cell(u);
        for &m in &MOVES {
            let Some(nc) = costmap.neighbour(cu, m) else {
                continue;
            };
            let v = costmap.index(nc);
            if closed[v] {
                continue;
            }
            let candidate = g[u].saturating_add(costmap.edge_cost(cu, nc));
            if candidate < g[v] {
                g[v] = candidate;
                parent[v] = u;
                // Ties on f broken towards larger g (deeper nodes), via MAX − g as the second key.
                let f = candidate.saturating_add(costmap.heuristic(nc, goal));
                open.insert(v, Key(f, Cost::MAX - candidate));
            }
        }
    }
    Err(NavError::NoPath { start, goal })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;
    use crate::nav::CostParams;
    use crate::slam::{FREE, OCCUPIED, OccupancyMap};

    #[test]
    fn goes_around_a_wall_and_reports_no_path_when_sealed() {
        let mut cells = vec![FREE; 5 * 5];
        for y in 0..4 {
            cells[y * 5 + 2] = OCCUPIED;
        }
        let mut map = OccupancyMap::new(5, 5, 1.0, Pose2::identity(), cells).unwrap();
        let params = CostParams {
            robot_radius_m: 0.0,
            ..CostParams::default()
        };
        let cm = Costmap::from_map(&map, params).unwrap();
        let r = astar(&cm, Cell::new(0, 0), Cell::new(4, 0)).unwrap();
        // Over the wall's end at (2, 4): (0,0)→(1,1)→(1,4) costs √2 + 3 (the diagonal
        // (1,3)→(2,4) would cut the corner of (2,3)), then (1,4)→(3,4) costs 2, then mirrored.
        assert!(
            r.path
                .cells
                .iter()
                .all(|c| cm.class(*c) != CellClass::Blocked)
        );
        let expected = 2.0 * (3.0 + std::f64::consts::SQRT_2) + 2.0;
        assert!((r.path.cost - expected).abs() < 1e-9, "{}", r.path.cost);
        map.set(2, 4, OCCUPIED).unwrap();
        let cm = Costmap::from_map(&map, params).unwrap();
        assert!(matches!(
            astar(&cm, Cell::new(0, 0), Cell::new(4, 0)),
            Err(NavError::NoPath { .. })
        ));
    }
}
