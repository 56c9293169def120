//! §8 change detection: cells whose settled state (held for ≥ 3 counted observations) differs
//! from their reference state (occupied→free "removed", free→occupied "appeared"), grouped
//! into regions and reported once each.

use super::config::ChangeConfig;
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

/// §8 change detection over a session: the reference state of every cell (what it settled to
/// first, or what a stored map says), the cells whose settled state now differs, and the
/// changes reported so far with stable ids.
#[derive(Debug, Clone, Default)]
pub struct ChangeTracker {
    reference: HashMap<CellIndex, CellState>,
    changed: HashMap<CellIndex, ChangeKind>,
    reported: Vec<ChangeRegion>,
    /// Regions found on every pass since the stamp beside them, not yet reported.
    pending: Vec<(ChangeRegion, f64)>,
}

/// The change a cell went through from `was` to `now`, if it is one §8 counts.
fn change_of(was: CellState, now: CellState) -> Option<ChangeKind> {
    match (was, now) {
        (CellState::Occupied, CellState::Free) => Some(ChangeKind::Removed),
        (CellState::Free, CellState::Occupied) => Some(ChangeKind::Appeared),
        _ => None,
    }
}

impl ChangeTracker {
    /// Makes the grid's current known states the reference (a stored map adopted, or the grid
    /// re-rendered after its poses moved). Pending and just-settled cells are dropped; reported
    /// changes stay.
    pub fn rebase(&mut self, grid: &mut DynamicGrid) {
        grid.take_settled();
        self.reference.clear();
        self.changed.clear();
        grid.for_each_observed(|c, s, _| {
            if s != CellState::Unknown {
                self.reference.insert(c, s);
            }
        });
    }

    /// Forgets every cell's reference and change, before the map is replayed from its keyframes
    /// at corrected poses and [`ChangeTracker::observe`] builds them again: each cell's reference
    /// is again the state it first settled to, so a change seen before the replay stays one and
    /// a wall the old poses drew a few centimetres off is not one. Reported and pending changes
    /// stay.
    pub fn forget_cells(&mut self) {
        self.reference.clear();
        self.changed.clear();
    }

    /// Folds in cells that just settled: a cell new to the reference joins it with its state
    /// (a free one only once a ray has passed it in the open: cleared only beside a surface, as
    /// a box's face is by rays that graze it from afar, it is no evidence of free space);
    /// a known one is marked changed when it settled away from its reference state, and
    /// unmarked when it settled back.
    pub fn observe(&mut self, grid: &DynamicGrid, settled: &[CellIndex]) {
        for &c in settled {
            let now = grid.state(c);
            if now == CellState::Unknown {
                continue;
            }
            match self.reference.get(&c) {
                None if now == CellState::Free && !grid.is_open(c) => {}
                None => {
                    self.reference.insert(c, now);
                }
                Some(&was) => match change_of(was, now) {
                    Some(kind) => {
                        self.changed.insert(c, kind);
                    }
                    None => {
                        self.changed.remove(&c);
                    }
                },
            }
        }
    }

    /// Number of cells in the reference.
    pub fn reference_len(&self) -> usize {
        self.reference.len()
    }

    /// Every change reported so far, in the order it was first seen.
    pub fn reported(&self) -> &[ChangeRegion] {
        &self.reported
    }

    /// Groups the changed cells into regions and returns the ones not reported before, each
    /// with a new id, once every pass over the `confirm_s` seconds up to `stamp_s` has found
    /// them: a wall the map drew a few centimetres off shows up as removed until a loop
    /// closure re-renders the map, where a moved object stays. A region close to a reported
    /// one of the same kind updates it instead. A removed cell with an occupied cell now
    /// within the margin, or an appeared cell with one occupied in the reference within it, is
    /// left out: a wall seen a cell off, or thinned at a grazing angle, flips cells there, and
    /// nothing was moved. So is a removed cell no ray has passed well clear of its surface
    /// since its last hit (`is_open`), and a thin removed stretch of a wall line that still
    /// stands past its end (`continues_a_wall`).
    pub fn detect(
        &mut self,
        grid: &DynamicGrid,
        config: &ChangeConfig,
        stamp_s: f64,
    ) -> Vec<ChangeRegion> {
        let m = config.structure_margin_cells;
        let near = |(x, y): CellIndex, occupied: &dyn Fn(CellIndex) -> bool| {
            (-m..=m).any(|dy| (-m..=m).any(|dx| occupied((x + dx, y + dy))))
        };
        let occupied_now = |c: CellIndex| grid.state(c) == CellState::Occupied;
        let occupied_before = |c: CellIndex| self.reference.get(&c) == Some(&CellState::Occupied);
        // Occupied now, or in the reference and not seen to change since (a wall out of sight).
        let standing = |c: CellIndex| {
            occupied_now(c) || (occupied_before(c) && !self.changed.contains_key(&c))
        };
        let cells: Vec<(CellIndex, ChangeKind)> = self
            .changed
            .iter()
            .filter(|&(&c, &kind)| match kind {
                ChangeKind::Removed => grid.is_open(c) && !near(c, &occupied_now),
                ChangeKind::Appeared => !near(c, &occupied_before),
            })
            .map(|(&c, &k)| (c, k))
            .collect();
        let (mut found, small): (Vec<_>, Vec<_>) = components(&cells, config.gap_cells)
            .into_iter()
            .filter(|(kind, members)| {
                *kind == ChangeKind::Appeared || !continues_a_wall(members, &standing)
            })
            .map(|(kind, members)| region_of(kind, &members, grid.resolution_m()))
            .partition(|r| r.cells >= config.min_cells);
        found.extend(sparse_objects(
            &small,
            config.sparse_link_m,
            config.sparse_min_parts,
        ));
        let same = |q: &ChangeRegion, r: &ChangeRegion| {
            q.kind == r.kind
                && (q.centroid_x_m - r.centroid_x_m).hypot(q.centroid_y_m - r.centroid_y_m)
                    <= config.same_change_radius_m
        };
        let mut fresh = Vec::new();
        let mut pending: Vec<(ChangeRegion, f64)> = Vec::new();
        for r in found {
            if !self.reported.iter().any(|q| same(q, &r)) {
                let since = self
                    .pending
                    .iter()
                    .filter(|(q, _)| same(q, &r))
                    .map(|&(_, t)| t)
                    .fold(stamp_s, f64::min);
                if stamp_s - since < config.confirm_s {
                    if !pending.iter().any(|(q, _)| same(q, &r)) {
                        pending.push((r, since));
                    }
                    continue;
                }
            }
            let near = self.reported.iter_mut().find(|q| same(q, &r));
            match near {
                Some(q) if r.cells > q.cells => {
                    *q = ChangeRegion { id: q.id, ..r };
                }
                Some(_) => {}
                None => {
                    let r = ChangeRegion {
                        id: self.reported.len() as u64,
                        ..r
                    };
                    self.reported.push(r.clone());
                    fresh.push(r);
                }
            }
        }
        self.pending = pending;
        fresh
    }
}

/// The region of `members` (id 0): their centroid and area.
fn region_of(kind: ChangeKind, members: &[CellIndex], resolution_m: f64) -> ChangeRegion {
    let k = members.len() as f64;
    let sx: f64 = members.iter().map(|c| f64::from(c.0) + 0.5).sum();
    let sy: f64 = members.iter().map(|c| f64::from(c.1) + 0.5).sum();
    ChangeRegion {
        id: 0,
        kind,
        centroid_x_m: sx / k * resolution_m,
        centroid_y_m: sy / k * resolution_m,
        cells: members.len(),
        area_m2: k * resolution_m * resolution_m,
    }
}

/// Cells a wall must go on for past a removed stretch's end, out of [`WALL_STEPS`] looked at.
const WALL_STEPS_OCCUPIED: usize = 5;
/// Steps of one cell looked at past each end of a removed stretch.
const WALL_STEPS: i32 = 10;

/// Whether removed cells `members` are a stretch of a wall line: at most a cell or two thick,
/// with the wall they lie on still occupied past one of their ends. Rays grazing into a doorway
/// clear the wall cells beside its jamb; a moved object's faces stand off the walls.
fn continues_a_wall(members: &[CellIndex], occupied: &dyn Fn(CellIndex) -> bool) -> bool {
    let k = members.len() as f64;
    let mx = members.iter().map(|c| f64::from(c.0)).sum::<f64>() / k;
    let my = members.iter().map(|c| f64::from(c.1)).sum::<f64>() / k;
    let (mut cxx, mut cyy, mut cxy) = (0.0, 0.0, 0.0);
    for c in members {
        let (dx, dy) = (f64::from(c.0) - mx, f64::from(c.1) - my);
        cxx += dx * dx / k;
        cyy += dy * dy / k;
        cxy += dx * dy / k;
    }
    let half = (cxx - cyy) / 2.0;
    let minor = (cxx + cyy) / 2.0 - half.hypot(cxy);
    if minor > 1.0 {
        return false;
    }
    let major = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    // A stretch of a cell or two has no axis of its own: try the grid's four line directions.
    let axes: Vec<f64> = if members.len() < 4 {
        (0..4)
            .map(|i| f64::from(i) * std::f64::consts::FRAC_PI_4)
            .collect()
    } else {
        vec![major]
    };
    axes.into_iter().any(|a| {
        let (ex, ey) = (a.cos(), a.sin());
        let along: Vec<f64> = members
            .iter()
            .map(|c| (f64::from(c.0) - mx) * ex + (f64::from(c.1) - my) * ey)
            .collect();
        let lo = along.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = along.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        [(hi, 1.0), (lo, -1.0)].into_iter().any(|(end, dir)| {
            let on_wall = (1..=WALL_STEPS)
                .filter(|&step| {
                    let t = end + dir * f64::from(step);
                    let (px, py) = (mx + t * ex, my + t * ey);
                    (-1..=1).any(|side| {
                        let (qx, qy) = (px - f64::from(side) * ey, py + f64::from(side) * ex);
                        occupied((qx.round() as i32, qy.round() as i32))
                    })
                })
                .count();
            on_wall >= WALL_STEPS_OCCUPIED
        })
    })
}

/// Groups changed cells into connected components of one kind, joining cells up to
/// `gap_cells` apart (1: 8-connected), in the order of their lowest cell.
fn components(
    cells: &[(CellIndex, ChangeKind)],
    gap_cells: i32,
) -> Vec<(ChangeKind, Vec<CellIndex>)> {
    let by_cell: BTreeMap<CellIndex, ChangeKind> = cells.iter().copied().collect();
    let g = gap_cells.max(1);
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
            for dy in -g..=g {
                for dx in -g..=g {
                    let n = (c.0 + dx, c.1 + dy);
                    if by_cell.get(&n) == Some(&kind) && seen.insert(n) {
                        stack.push(n);
                    }
                }
            }
        }
        out.push((kind, members));
    }
    out
}

/// Chains small regions of one kind whose centres lie within `link_m` of each other, and
/// makes each chain of at least `min_parts` one region centred on the mean of its parts'
/// centres: the legs of a removed table, which alone are too small to trust.
pub fn sparse_objects(parts: &[ChangeRegion], link_m: f64, min_parts: usize) -> Vec<ChangeRegion> {
    let mut chain: Vec<usize> = (0..parts.len()).collect();
    fn root(chain: &mut [usize], mut i: usize) -> usize {
        while chain[i] != i {
            chain[i] = chain[chain[i]];
            i = chain[i];
        }
        i
    }
    for i in 0..parts.len() {
        for j in i + 1..parts.len() {
            let (a, b) = (&parts[i], &parts[j]);
            if a.kind == b.kind
                && (a.centroid_x_m - b.centroid_x_m).hypot(a.centroid_y_m - b.centroid_y_m)
                    <= link_m
            {
                let (ri, rj) = (root(&mut chain, i), root(&mut chain, j));
                chain[ri.max(rj)] = ri.min(rj);
            }
        }
    }
    let mut groups: BTreeMap<usize, Vec<&ChangeRegion>> = BTreeMap::new();
    for (i, part) in parts.iter().enumerate() {
        let r = root(&mut chain, i);
        groups.entry(r).or_default().push(part);
    }
    groups
        .into_values()
        .filter(|g| g.len() >= min_parts)
        .map(|g| {
            let k = g.len() as f64;
            ChangeRegion {
                id: 0,
                kind: g[0].kind,
                centroid_x_m: g.iter().map(|r| r.centroid_x_m).sum::<f64>() / k,
                centroid_y_m: g.iter().map(|r| r.centroid_y_m).sum::<f64>() / k,
                cells: g.iter().map(|r| r.cells).sum(),
                area_m2: g.iter().map(|r| r.area_m2).sum(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::geometry::Pose2;
    use crate::sensors::Scan;
    use crate::slam::config::GridConfig;
    use crate::slam::dynamic_grid::DynamicGrid;
    use crate::slam::synthetic_room::{Segment, scan_room};

    fn square(cx: f64, cy: f64, half: f64) -> Vec<Segment> {
        let (a, b, c, d) = (
            [cx - half, cy - half],
            [cx + half, cy - half],
            [cx + half, cy + half],
            [cx - half, cy + half],
        );
        vec![(a, b), (b, c), (c, d), (d, a)]
    }

    /// The 8 m × 6 m room, and the same room with a 0.6 m box at (4, 3).
    fn room_and_box() -> (Vec<Segment>, Vec<Segment>) {
        let room = square(4.0, 3.0, 3.0);
        let mut with_box = room.clone();
        with_box.extend(square(4.0, 3.0, 0.3));
        (room, with_box)
    }

    /// An empty grid that records settled cells, and a tracker with no reference yet.
    fn empty_map() -> (DynamicGrid, ChangeTracker) {
        let mut grid = DynamicGrid::new(GridConfig::default(), true);
        grid.record_settled();
        (grid, ChangeTracker::default())
    }

    /// Scans `world` from `p` at stamp `t` (noise seeded by it) into the grid and lets the
    /// tracker see the cells that settled; returns the scan.
    fn scan_into(
        grid: &mut DynamicGrid,
        tracker: &mut ChangeTracker,
        world: &[Segment],
        p: &Pose2,
        t: f64,
    ) -> Scan {
        let scan = scan_room(world, p, 361, 270f64.to_radians(), 20.0, 0.01, t as u64);
        grid.insert_scan(p, &scan, None, t);
        let settled = grid.take_settled();
        tracker.observe(grid, &settled);
        scan
    }

    /// Asserts that `changes` is one removal, within 0.3 m of the box's centre.
    fn assert_only_the_box_removed(changes: &[ChangeRegion]) {
        assert_eq!(changes.len(), 1, "{changes:?}");
        let r = &changes[0];
        assert_eq!(r.kind, ChangeKind::Removed);
        assert!(
            (r.centroid_x_m - 4.0).hypot(r.centroid_y_m - 3.0) < 0.3,
            "{r:?}"
        );
    }

    /// Drives twice around the room scanning it, the box present on the first lap only, and
    /// returns the changes detected on each lap.
    fn two_laps(config: &ChangeConfig) -> (Vec<ChangeRegion>, Vec<ChangeRegion>) {
        let (room, with_box) = room_and_box();
        let (mut grid, mut tracker) = empty_map();
        let mut laps = (Vec::new(), Vec::new());
        let mut t = 0.0;
        for lap in 0..2 {
            let world = if lap == 0 { &with_box } else { &room };
            for k in 0..60 {
                let a = std::f64::consts::TAU * f64::from(k) / 60.0;
                let p = Pose2::new(4.0 + 2.0 * a.cos(), 3.0 + 1.8 * a.sin(), a + 1.57);
                scan_into(&mut grid, &mut tracker, world, &p, t);
                t += 1.0;
                let found = tracker.detect(&grid, config, t);
                if lap == 0 { &mut laps.0 } else { &mut laps.1 }.extend(found);
            }
        }
        laps
    }

    #[test]
    fn a_removed_box_is_reported_once_and_the_walls_never() {
        let (first, second) = two_laps(&ChangeConfig::default());
        assert!(first.is_empty(), "{first:?}");
        assert_only_the_box_removed(&second);
    }

    /// A room with a box seen from one pose for 10 s, then without it for `gone_s` seconds,
    /// then with it again for 20 s; returns every change detected.
    fn box_gone_for(gone_s: u32, config: &ChangeConfig) -> Vec<ChangeRegion> {
        let (room, with_box) = room_and_box();
        let (mut grid, mut tracker) = empty_map();
        let p = Pose2::new(2.0, 3.0, 0.0);
        let mut found = Vec::new();
        for k in 0..30 + gone_s {
            let world = if (10..10 + gone_s).contains(&k) {
                &room
            } else {
                &with_box
            };
            let t = f64::from(k);
            scan_into(&mut grid, &mut tracker, world, &p, t);
            found.extend(tracker.detect(&grid, config, t));
        }
        found
    }

    #[test]
    fn a_change_is_reported_only_once_it_has_lasted_confirm_s() {
        let at_once = ChangeConfig {
            confirm_s: 0.0,
            ..ChangeConfig::default()
        };
        let patient = ChangeConfig {
            confirm_s: 30.0,
            ..ChangeConfig::default()
        };
        let brief = box_gone_for(20, &at_once);
        assert_eq!(brief.len(), 1, "{brief:?}");
        assert_eq!(brief[0].kind, ChangeKind::Removed);
        assert!(box_gone_for(20, &patient).is_empty());
        assert_eq!(box_gone_for(60, &patient).len(), 1);
    }

    /// Two laps as in [`two_laps`], with the map replayed from every scan so far six scans into
    /// the second (the removal seen, not yet confirmed), as a loop closure re-renders it: by
    /// forgetting the cells and observing them again as they settle (`replay`), or by taking
    /// the replayed map as the reference. Returns the changes of the second lap.
    fn second_lap_after_a_rerender(replay: bool) -> Vec<ChangeRegion> {
        let (room, with_box) = room_and_box();
        let (mut grid, mut tracker) = empty_map();
        let config = ChangeConfig::default();
        let mut scans = Vec::new();
        let mut found = Vec::new();
        for k in 0..120u32 {
            let world = if k < 60 { &with_box } else { &room };
            let a = std::f64::consts::TAU * f64::from(k % 60) / 60.0;
            let p = Pose2::new(4.0 + 2.0 * a.cos(), 3.0 + 1.8 * a.sin(), a + 1.57);
            let t = f64::from(k);
            let scan = scan_into(&mut grid, &mut tracker, world, &p, t);
            scans.push((p, scan, t));
            if k == 66 {
                grid.clear();
                if replay {
                    tracker.forget_cells();
                }
                for (p, scan, t) in &scans {
                    grid.insert_scan(p, scan, None, *t);
                    let settled = grid.take_settled();
                    if replay {
                        tracker.observe(&grid, &settled);
                    }
                }
                if !replay {
                    tracker.rebase(&mut grid);
                }
            }
            let fresh = tracker.detect(&grid, &config, t + 1.0);
            assert!(k >= 60 || fresh.is_empty(), "{fresh:?}");
            found.extend(fresh);
        }
        found
    }

    #[test]
    fn a_change_seen_before_the_map_is_replayed_is_still_reported_after_it() {
        let replayed = second_lap_after_a_rerender(true);
        assert_only_the_box_removed(&replayed);
        let rebased = second_lap_after_a_rerender(false);
        assert!(rebased.is_empty(), "{rebased:?}");
    }

    #[test]
    fn rebasing_accepts_the_current_map_and_keeps_what_was_reported() {
        let (room, _) = room_and_box();
        let (mut grid, mut tracker) = empty_map();
        let p = Pose2::new(4.0, 3.0, 0.0);
        for k in 0..5 {
            let scan = scan_room(&room, &p, 361, 270f64.to_radians(), 20.0, 0.0, k);
            grid.insert_scan(&p, &scan, None, k as f64);
        }
        tracker.rebase(&mut grid);
        assert!(tracker.reference_len() > 1000);
        assert!(tracker.reported().is_empty());
        let settled = grid.take_settled();
        tracker.observe(&grid, &settled);
        assert!(
            tracker
                .detect(&grid, &ChangeConfig::default(), 5.0)
                .is_empty()
        );
    }

    #[test]
    fn a_cleared_stretch_of_a_wall_line_is_not_a_moved_object() {
        let stretch: Vec<CellIndex> = (10..17).map(|x| (x, 0)).collect();
        let wall_on = |c: CellIndex| c.1 == 0 && (20..40).contains(&c.0);
        assert!(
            continues_a_wall(&stretch, &wall_on),
            "the wall goes on past it"
        );
        assert!(!continues_a_wall(&stretch, &|_| false), "nothing past it");
        let wall_behind = |c: CellIndex| c.1 == 9;
        assert!(
            !continues_a_wall(&stretch, &wall_behind),
            "a box face off the wall"
        );
        let mut box_outline = stretch.clone();
        box_outline.extend((1..9).flat_map(|y| [(10, y), (16, y)]));
        assert!(!continues_a_wall(&box_outline, &wall_on), "not thin");
        assert!(continues_a_wall(&[(16, 0), (17, 0)], &wall_on), "two cells");
        let wall_up = |c: CellIndex| c.0 == 16 && (4..20).contains(&c.1);
        assert!(
            continues_a_wall(&[(16, 0), (16, 1)], &wall_up),
            "a vertical wall"
        );
    }

    #[test]
    fn components_are_eight_connected_and_of_one_kind() {
        let cells = vec![
            ((0, 0), ChangeKind::Removed),
            ((1, 1), ChangeKind::Removed),
            ((2, 2), ChangeKind::Removed),
            ((10, 10), ChangeKind::Removed),
            ((5, 0), ChangeKind::Appeared),
            ((6, 0), ChangeKind::Appeared),
            ((7, 0), ChangeKind::Removed),
        ];
        let c = components(&cells, 1);
        let sizes: Vec<(ChangeKind, usize)> = c.iter().map(|(k, m)| (*k, m.len())).collect();
        assert_eq!(
            sizes,
            [
                (ChangeKind::Removed, 3),
                (ChangeKind::Appeared, 2),
                (ChangeKind::Removed, 1),
                (ChangeKind::Removed, 1),
            ]
        );
        let r = region_of(c[0].0, &c[0].1, 0.1);
        assert!((r.centroid_x_m - 0.15).abs() < 1e-12);
        assert!((r.area_m2 - 0.03).abs() < 1e-12);
        // Two cells apart, they join only with a wider gap.
        assert_eq!(
            components(
                &[((0, 0), ChangeKind::Removed), ((2, 0), ChangeKind::Removed)],
                1
            )
            .len(),
            2
        );
        assert_eq!(
            components(
                &[((0, 0), ChangeKind::Removed), ((2, 0), ChangeKind::Removed)],
                2
            )
            .len(),
            1
        );
    }

    fn part(x: f64, y: f64, kind: ChangeKind) -> ChangeRegion {
        ChangeRegion {
            id: 9,
            kind,
            centroid_x_m: x,
            centroid_y_m: y,
            cells: 2,
            area_m2: 0.005,
        }
    }

    #[test]
    fn a_table_s_legs_chain_into_one_object_and_two_stray_cells_do_not() {
        let r = ChangeKind::Removed;
        // Four legs of a 1.2 m × 0.8 m table at (5, 2), two strays 3 m away, and one leg
        // that appeared rather than vanished.
        let parts = vec![
            part(4.45, 1.66, r),
            part(5.55, 1.66, r),
            part(4.45, 2.34, r),
            part(5.55, 2.34, r),
            part(8.0, 2.0, r),
            part(8.5, 2.5, r),
            part(5.55, 2.4, ChangeKind::Appeared),
        ];
        let objects = sparse_objects(&parts, 1.2, 3);
        assert_eq!(objects.len(), 1, "{objects:?}");
        let o = &objects[0];
        assert_eq!((o.kind, o.cells), (r, 8));
        assert!((o.centroid_x_m - 5.0).abs() < 1e-9 && (o.centroid_y_m - 2.0).abs() < 1e-9);
        // Three legs still make the table, 0.22 m off its centre.
        let three = sparse_objects(&parts[1..4], 1.2, 3);
        assert_eq!(three.len(), 1);
        assert!((three[0].centroid_x_m - 5.0).hypot(three[0].centroid_y_m - 2.0) < 0.3);
        // Legs further apart than the link are separate.
        assert!(sparse_objects(&parts[..4], 0.5, 3).is_empty());
    }
}
