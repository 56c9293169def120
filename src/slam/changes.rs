//! §8 change detection: cells whose state flipped against a reference snapshot (occupied→free
//! "removed", free→occupied "appeared") and held for ≥ 3 observations, grouped into
//! 8-connected regions of ≥ 2 cells.

use super::dynamic_grid::{CellIndex, CellState, DynamicGrid};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, HashSet};

/// Which way a region changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ChangeKind {
    Removed,
    Appeared,
}

/// One detected dynamic-environment change: what §14.5 counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChangeRegion {
    pub id: u64,
    pub kind: ChangeKind,
    pub centroid_x_m: f64,
    pub centroid_y_m: f64,
    pub cells: usize,
    pub area_m2: f64,
}

/// Cell states frozen at one moment, only occupied and free cells kept.
#[derive(Debug, Clone, Default)]
pub struct ReferenceSnapshot {
    states: HashMap<CellIndex, CellState>,
}

impl ReferenceSnapshot {
    /// Freezes the grid's current states.
    pub fn take(grid: &DynamicGrid) -> Self {
        let mut states = HashMap::new();
        grid.for_each_observed(|c, s, _| {
            if s != CellState::Unknown {
                states.insert(c, s);
            }
        });
        Self { states }
    }

    /// Number of known cells in the snapshot.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// Changed cells of `grid` against this snapshot, each with its kind.
    pub fn changed_cells(
        &self,
        grid: &DynamicGrid,
        min_streak: u16,
    ) -> Vec<(CellIndex, ChangeKind)> {
        let mut out: Vec<(CellIndex, ChangeKind)> = self
            .states
            .iter()
            .filter_map(|(&c, &was)| {
                let now = grid.state(c);
                let kind = match (was, now) {
                    (CellState::Occupied, CellState::Free) => ChangeKind::Removed,
                    (CellState::Free, CellState::Occupied) => ChangeKind::Appeared,
                    _ => return None,
                };
                (grid.streak(c) >= min_streak).then_some((c, kind))
            })
            .collect();
        out.sort_unstable_by_key(|(c, _)| (c.1, c.0));
        out
    }
}

/// Groups changed cells into 8-connected regions of one kind with at least `min_cells` cells.
/// Region ids follow the order of the lowest cell, so the result is deterministic.
pub fn regions(
    cells: &[(CellIndex, ChangeKind)],
    resolution_m: f64,
    min_cells: usize,
) -> Vec<ChangeRegion> {
    let by_cell: BTreeMap<CellIndex, ChangeKind> = cells.iter().copied().collect();
    let mut seen: HashSet<CellIndex> = HashSet::new();
    let mut out = Vec::new();
    for (&start, &kind) in &by_cell {
        if !seen.insert(start) {
            continue;
        }
        let mut stack = vec![start];
        let mut members = Vec::new();
        while let Some(c) = stack.pop() {
            members.push(c);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let n = (c.0 + dx, c.1 + dy);
                    if by_cell.get(&n) == Some(&kind) && seen.insert(n) {
                        stack.push(n);
                    }
                }
            }
        }
        if members.len() >= min_cells {
            let k = members.len() as f64;
            let sx: f64 = members.iter().map(|c| f64::from(c.0) + 0.5).sum();
            let sy: f64 = members.iter().map(|c| f64::from(c.1) + 0.5).sum();
            out.push(ChangeRegion {
                id: out.len() as u64,
                kind,
                centroid_x_m: sx / k * resolution_m,
                centroid_y_m: sy / k * resolution_m,
                cells: members.len(),
                area_m2: k * resolution_m * resolution_m,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_are_eight_connected_and_small_ones_dropped() {
        let cells = vec![
            ((0, 0), ChangeKind::Removed),
            ((1, 1), ChangeKind::Removed),
            ((2, 2), ChangeKind::Removed),
            ((10, 10), ChangeKind::Removed),
            ((5, 0), ChangeKind::Appeared),
            ((6, 0), ChangeKind::Appeared),
            ((7, 0), ChangeKind::Removed),
        ];
        let r = regions(&cells, 0.1, 2);
        assert_eq!(r.len(), 2);
        assert_eq!(r[0].cells, 3);
        assert!((r[0].centroid_x_m - 0.15).abs() < 1e-12);
        assert_eq!(r[1].kind, ChangeKind::Appeared);
        assert!((r[1].centroid_x_m - 0.6).abs() < 1e-12);
    }
}
