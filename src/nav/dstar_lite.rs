//! D* Lite (Koenig & Likhachev 2002, §13): searches from the goal back to the start and, when
//! cells change or the robot moves, repairs only the part of the search those changes affect.

use super::costmap::{Cost, INF_COST, cost_to_m};
use super::queue::{Key, LazyQueue};
use super::{Cell, CellClass, Costmap, MOVES, NavError, PlannedPath};

/// Work counters, so replanning can be compared with planning from scratch.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SearchStats {
    /// Vertices expanded (popped with a current key; g lowered or raised, neighbours updated)
    /// by the last search.
    pub expanded_last: u64,
    /// Vertices popped with a stale key and requeued (no neighbour work) by the last search.
    pub requeued_last: u64,
    /// Vertices popped and processed since the planner was made.
    pub expanded_total: u64,
    /// How many times the shortest path was (re)computed.
    pub searches: u64,
}

/// An incremental planner from a moving start to a fixed goal on one cost map.
#[derive(Debug, Clone)]
pub struct DStarLite {
    costmap: Costmap,
    start: usize,
    goal: usize,
    last: usize,
    km: Cost,
    g: Vec<Cost>,
    rhs: Vec<Cost>,
    queue: LazyQueue,
    /// Whether vertices may have become inconsistent since the last search.
    dirty: bool,
    stats: SearchStats,
}

impl DStarLite {
    /// A planner from `start` to `goal` (both inside the cost map); nothing is searched yet.
    pub fn new(costmap: Costmap, start: Cell, goal: Cell) -> Result<Self, NavError> {
        for c in [start, goal] {
            check_inside(&costmap, c)?;
        }
        let n = costmap.len();
        let (s, gl) = (costmap.index(start), costmap.index(goal));
        let mut planner = Self {
            costmap,
            start: s,
            goal: gl,
            last: s,
            km: 0,
            g: vec![INF_COST; n],
            rhs: vec![INF_COST; n],
            queue: LazyQueue::new(n),
            dirty: true,
            stats: SearchStats::default(),
        };
        planner.rhs[gl] = 0;
        let key = Key(planner.h(s, gl), 0);
        planner.queue.insert(gl, key);
        Ok(planner)
    }

    pub fn costmap(&self) -> &Costmap {
        &self.costmap
    }

    pub fn start(&self) -> Cell {
        self.costmap.cell(self.start)
    }

    pub fn goal(&self) -> Cell {
        self.costmap.cell(self.goal)
    }

    pub fn stats(&self) -> SearchStats {
        self.stats
    }

    /// The current cost-to-goal estimate g of a cell, in metres.
    pub fn g(&self, c: Cell) -> f64 {
        cost_to_m(self.g[self.costmap.index(c)])
    }

    fn h(&self, a: usize, b: usize) -> Cost {
        self.costmap
            .heuristic(self.costmap.cell(a), self.costmap.cell(b))
    }

    fn key(&self, u: usize) -> Key {
        let m = self.g[u].min(self.rhs[u]);
        Key(
            m.saturating_add(self.h(self.start, u))
                .saturating_add(self.km),
            m,
        )
    }

    /// The in-map neighbours of `u` with the directed cost from `u` to each.
    fn successors(&self, u: usize) -> impl Iterator<Item = (usize, Cost)> + '_ {
        let cu = self.costmap.cell(u);
        MOVES.iter().filter_map(move |&m| {
            let n = self.costmap.neighbour(cu, m)?;
            Some((self.costmap.index(n), self.costmap.edge_cost(cu, n)))
        })
    }

    /// The in-map neighbours of `u` (on this graph, predecessors and successors are the same
    /// cells; only the edge direction, and so its cost, differs).
    fn neighbours(&self, u: usize) -> impl Iterator<Item = usize> + '_ {
        let cu = self.costmap.cell(u);
        MOVES
            .iter()
            .filter_map(move |&m| self.costmap.neighbour(cu, m).map(|n| self.costmap.index(n)))
    }

    fn update_vertex(&mut self, u: usize) {
        if u != self.goal {
            self.rhs[u] = self
                .successors(u)
                .map(|(s, c)| c.saturating_add(self.g[s]))
                .min()
                .unwrap_or(INF_COST);
        }
        self.queue.remove(u);
        if self.g[u] != self.rhs[u] {
            let key = self.key(u);
            self.queue.insert(u, key);
        }
    }

    fn compute_shortest_path(&mut self) {
        let mut expanded = 0u64;
        let mut requeued = 0u64;
        let mut preds: Vec<usize> = Vec::with_capacity(9);
        loop {
            let start_key = self.key(self.start);
            let Some((k_old, u)) = self.queue.top() else {
                break;
            };
            if k_old >= start_key && self.g[self.start] == self.rhs[self.start] {
                break;
            }
            self.queue.pop();
            let k_new = self.key(u);
            if k_old < k_new {
                requeued += 1;
                self.queue.insert(u, k_new);
                continue;
            }
            expanded += 1;
            preds.clear();
            preds.extend(self.neighbours(u));
            if self.g[u] > self.rhs[u] {
                self.g[u] = self.rhs[u];
                for &p in &preds {
                    self.update_vertex(p);
                }
            } else {
                self.g[u] = INF_COST;
                preds.push(u);
                for &p in &preds {
                    self.update_vertex(p);
                }
            }
        }
        self.stats.expanded_last = expanded;
        self.stats.requeued_last = requeued;
        self.stats.expanded_total += expanded;
        self.stats.searches += 1;
        self.dirty = false;
    }

    /// Moves the start (the robot) to `cell`; the next [`plan`](Self::plan) repairs the search.
    pub fn move_start(&mut self, cell: Cell) -> Result<(), NavError> {
        check_inside(&self.costmap, cell)?;
        let s = self.costmap.index(cell);
        if s != self.start {
            self.km += self.h(self.last, s);
            self.last = s;
            self.start = s;
            self.dirty = true;
        }
        Ok(())
    }

    /// Changes the class of some cells (all checked first, so a bad cell changes nothing) and
    /// updates every vertex whose outgoing edges they touch; returns how many cells changed.
    pub fn update_cells(&mut self, changes: &[(Cell, CellClass)]) -> Result<usize, NavError> {
        for &(c, _) in changes {
            check_inside(&self.costmap, c)?;
        }
        let mut changed = 0;
        for &(c, class) in changes {
            if !self.costmap.set_class(c, class) {
                continue;
            }
            changed += 1;
            let v = self.costmap.index(c);
            self.update_vertex(v);
            let around: Vec<usize> = self.neighbours(v).collect();
            for n in around {
                self.update_vertex(n);
            }
        }
        if changed > 0 {
            self.dirty = true;
        }
        Ok(changed)
    }

    /// Brings the search up to date and extracts the path from the start to the goal.
    pub fn plan(&mut self) -> Result<PlannedPath, NavError> {
        self.check_endpoints()?;
        if self.dirty {
            self.compute_shortest_path();
        }
        self.extract_path()
    }

    /// Greedy descent from the start: next = argmin c(s, s') + g(s'); stops with an error if g
    /// does not strictly decrease, so it can never loop.
    fn extract_path(&self) -> Result<PlannedPath, NavError> {
        let (start, goal) = (self.start(), self.goal());
        if self.g[self.start] == INF_COST {
            return Err(NavError::NoPath { start, goal });
        }
        let mut cells = vec![start];
        let mut cur = self.start;
        while cur != self.goal {
            let (next, via) = self
                .successors(cur)
                .map(|(s, c)| (s, c.saturating_add(self.g[s])))
                .fold(
                    (cur, INF_COST),
                    |best, cand| {
                        if cand.1 < best.1 { cand } else { best }
                    },
                );
            if via == INF_COST {
                return Err(NavError::NoPath { start, goal });
            }
            if self.g[next] >= self.g[cur] || cells.len() > self.costmap.len() {
                return Err(NavError::PathLoop(self.costmap.cell(cur)));
            }
            cells.push(self.costmap.cell(next));
            cur = next;
        }
        Ok(PlannedPath::from_cells(&self.costmap, cells))
    }
}

impl DStarLite {
    /// A blocked start or goal has no path; saying which is more useful than searching.
    fn check_endpoints(&self) -> Result<(), NavError> {
        let (start, goal) = (self.start(), self.goal());
        if self.costmap.class(start) == CellClass::Blocked {
            return Err(NavError::StartBlocked(start));
        }
        if self.costmap.class(goal) == CellClass::Blocked {
            return Err(NavError::GoalBlocked(goal));
        }
        Ok(())
    }
}

fn check_inside(costmap: &Costmap, c: Cell) -> Result<(), NavError> {
    costmap
        .checked_cell(i64::from(c.x), i64::from(c.y))
        .map(|_| ())
        .ok_or(NavError::CellOutside {
            x: i64::from(c.x),
            y: i64::from(c.y),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;
    use crate::nav::{CostParams, astar};
    use crate::slam::{FREE, OCCUPIED, OccupancyMap, UNKNOWN};
    use proptest::prelude::*;
    use std::f64::consts::SQRT_2;

    fn costmap(width: u32, height: u32, res: f64, cells: Vec<i8>) -> Costmap {
        let map = OccupancyMap::new(width, height, res, Pose2::identity(), cells).unwrap();
        let params = CostParams {
            robot_radius_m: 0.0,
            ..CostParams::default()
        };
        Costmap::from_map(&map, params).unwrap()
    }

    fn g_grid(p: &DStarLite) -> Vec<Vec<f64>> {
        (0..3)
            .map(|y| (0..3).map(|x| p.g(Cell::new(x, y))).collect())
            .collect()
    }

    #[test]
    fn worked_example_3x3_block_and_unblock() {
        let mut p = DStarLite::new(
            costmap(3, 3, 1.0, vec![FREE; 9]),
            Cell::new(0, 0),
            Cell::new(2, 2),
        )
        .unwrap();
        let path = p.plan().unwrap();
        assert!((p.g(Cell::new(0, 0)) - 2.0 * SQRT_2).abs() < 1e-8);
        assert!((path.cost - 2.8284).abs() < 1e-4);
        assert_eq!(p.stats().expanded_last, 3);
        assert_eq!(path.cells.len(), 3);

        // (1, 1) becomes occupied: the diagonals past it close; g(start) = 4 after 9 pops.
        p.update_cells(&[(Cell::new(1, 1), CellClass::Blocked)])
            .unwrap();
        let path = p.plan().unwrap();
        assert!((path.cost - 4.0).abs() < 1e-8);
        assert_eq!(p.stats().expanded_last, 9);
        let inf = f64::INFINITY;
        let expected = [[4.0, 3.0, 2.0], [3.0, inf, 1.0], [2.0, 1.0, 0.0]];
        for (row, exp) in g_grid(&p).iter().zip(expected) {
            for (got, e) in row.iter().zip(exp) {
                assert!(*got == e || (got - e).abs() < 1e-8, "{row:?} vs {exp:?}");
            }
        }
        assert!(!path.cells.contains(&Cell::new(1, 1)));

        // Unblocking restores the diagonal path of cost 2√2.
        p.update_cells(&[(Cell::new(1, 1), CellClass::Free)])
            .unwrap();
        let path = p.plan().unwrap();
        assert!((path.cost - 2.8284).abs() < 1e-4);
    }

    #[test]
    fn no_path_start_blocked_and_goal_blocked_are_typed_errors() {
        // A wall across the middle column.
        let mut cells = vec![FREE; 9];
        for y in 0..3 {
            cells[y * 3 + 1] = OCCUPIED;
        }
        let mut p =
            DStarLite::new(costmap(3, 3, 1.0, cells), Cell::new(0, 0), Cell::new(2, 2)).unwrap();
        assert!(matches!(p.plan(), Err(NavError::NoPath { .. })));
        p.move_start(Cell::new(1, 0)).unwrap();
        assert!(matches!(p.plan(), Err(NavError::StartBlocked(_))));
        p.update_cells(&[(Cell::new(2, 2), CellClass::Blocked)])
            .unwrap();
        p.move_start(Cell::new(0, 0)).unwrap();
        assert!(matches!(p.plan(), Err(NavError::GoalBlocked(_))));
        assert!(matches!(
            p.move_start(Cell::new(3, 0)),
            Err(NavError::CellOutside { .. })
        ));
        assert!(
            p.update_cells(&[(Cell::new(0, 9), CellClass::Free)])
                .is_err()
        );
        assert!(
            DStarLite::new(
                costmap(2, 2, 1.0, vec![FREE; 4]),
                Cell::new(0, 0),
                Cell::new(2, 0)
            )
            .is_err()
        );
    }

    #[test]
    fn moving_the_start_along_the_path_keeps_it_optimal() {
        let mut cells = vec![FREE; 100];
        for y in 0..8 {
            cells[y * 10 + 5] = OCCUPIED;
        }
        let cm = costmap(10, 10, 0.5, cells);
        let goal = Cell::new(9, 0);
        let mut p = DStarLite::new(cm.clone(), Cell::new(0, 0), goal).unwrap();
        let mut path = p.plan().unwrap();
        while path.cells.len() > 1 {
            let next = path.cells[1];
            p.move_start(next).unwrap();
            path = p.plan().unwrap();
            let reference = astar(&cm, next, goal).unwrap();
            assert_eq!(path.cost_ticks, reference.path.cost_ticks);
        }
        assert_eq!(p.start(), goal);
    }

    #[derive(Debug, Clone)]
    enum Step {
        Set(u32, u32, CellClass),
        Move(u32, u32),
    }

    fn step(w: u32, h: u32) -> impl Strategy<Value = Step> {
        prop_oneof![
            3 => (0..w, 0..h, prop_oneof![Just(CellClass::Free), Just(CellClass::Blocked), Just(CellClass::Unknown)])
                .prop_map(|(x, y, c)| Step::Set(x, y, c)),
            1 => (0..w, 0..h).prop_map(|(x, y)| Step::Move(x, y)),
        ]
    }

    proptest! {
        #[test]
        fn dstar_matches_astar_after_random_changes(
            cells in proptest::collection::vec(prop_oneof![4 => Just(FREE), 1 => Just(OCCUPIED), 1 => Just(UNKNOWN)], 16 * 12),
            start in (0u32..16, 0u32..12),
            goal in (0u32..16, 0u32..12),
            batches in proptest::collection::vec(proptest::collection::vec(step(16, 12), 1..6), 1..8),
        ) {
            let cm = costmap(16, 12, 0.05, cells);
            let mut p = DStarLite::new(cm, Cell::new(start.0, start.1), Cell::new(goal.0, goal.1)).unwrap();
            let check = |p: &mut DStarLite| -> Result<(), TestCaseError> {
                let d = p.plan();
                let a = astar(p.costmap(), p.start(), p.goal());
                match (d, a) {
                    (Ok(d), Ok(a)) => {
                        prop_assert_eq!(d.cost_ticks, a.path.cost_ticks);
                        prop_assert!((d.cost - a.path.cost).abs() <= 1e-9);
                        prop_assert_eq!(d.cells.first(), Some(&p.start()));
                        prop_assert_eq!(d.cells.last(), Some(&p.goal()));
                        for pair in d.cells.windows(2) {
                            prop_assert!(p.costmap().edge_cost(pair[0], pair[1]) != INF_COST);
                        }
                        for c in &d.cells {
                            prop_assert_ne!(p.costmap().class(*c), CellClass::Blocked);
                        }
                    }
                    (Err(NavError::NoPath { .. }), Err(NavError::NoPath { .. }))
                    | (Err(NavError::StartBlocked(_)), Err(NavError::StartBlocked(_)))
                    | (Err(NavError::GoalBlocked(_)), Err(NavError::GoalBlocked(_))) => {}
                    (d, a) => prop_assert!(false, "D* {:?} vs A* {:?}", d, a.map(|r| r.path.cost)),
                }
                Ok(())
            };
            check(&mut p)?;
            for batch in batches {
                let mut changes = Vec::new();
                for s in batch {
                    match s {
                        Step::Set(x, y, c) => changes.push((Cell::new(x, y), c)),
                        Step::Move(x, y) => p.move_start(Cell::new(x, y)).unwrap(),
                    }
                }
                p.update_cells(&changes).unwrap();
                check(&mut p)?;
            }
        }
    }
}
