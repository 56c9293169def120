//! §8 occupancy grid with dynamic cells: per-cell binary Bayes filter in log-odds with a
//! continuous-time two-state Markov transition applied lazily, stored in 64×64-cell chunks so
//! the map grows without bound.

use super::config::GridConfig;
use crate::geometry::Pose2;
use crate::sensors::Scan;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A multiply-rotate hasher (FxHash's) for chunk keys: SipHash's DoS resistance buys nothing
/// for grid coordinates, and chunk look-ups are the inner loop of scan insertion.
#[derive(Debug, Default, Clone, Copy)]
pub struct ChunkHasher(u64);

impl Hasher for ChunkHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_i32(&mut self, v: i32) {
        self.write_u64(u64::from(v as u32));
    }
}

type ChunkMap = HashMap<(i32, i32), Chunk, BuildHasherDefault<ChunkHasher>>;

/// The configuration's probabilities as log-odds, computed once.
#[derive(Debug, Clone, Copy)]
struct LogOdds {
    hit: f64,
    miss: f64,
    clamp_min: f64,
    clamp_max: f64,
}

/// Cells per chunk side.
pub const CHUNK: i32 = 64;

/// A state held for this many counted observations is settled (§8 change detection): near
/// the sensor (`GridConfig::evidence_range_m`) and `GridConfig::settle_interval_s` apart.
pub const SETTLED_STREAK: u16 = 3;

/// The discrete state of a cell (§8: occupied above 0.65, free below 0.35).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CellState {
    Unknown,
    Free,
    Occupied,
}

/// `ln(p / (1 − p))`.
pub fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

/// The inverse of [`logit`].
pub fn sigmoid(l: f64) -> f64 {
    1.0 / (1.0 + (-l).exp())
}

/// One discrete transition step: π⁺ = (1 − p_v)·π + p_a·(1 − π).
pub fn predict_step(pi: f64, p_appear: f64, p_vanish: f64) -> f64 {
    (1.0 - p_vanish) * pi + p_appear * (1.0 - pi)
}

/// The continuous-time transition over `dt_s`: π_∞ + (π − π_∞)·exp(−(r_a + r_v)·Δt).
pub fn predict_continuous(pi: f64, appear_rate: f64, vanish_rate: f64, dt_s: f64) -> f64 {
    let total = appear_rate + vanish_rate;
    if total <= 0.0 || dt_s <= 0.0 {
        return pi;
    }
    let pi_inf = appear_rate / total;
    pi_inf + (pi - pi_inf) * (-total * dt_s).exp()
}

/// The §8 correction in log-odds: L = logit(q) − logit(p0) + logit(π⁺), with p0 = 0.5.
pub fn correct(pi_prior: f64, q: f64) -> f64 {
    logit(q) + logit(pi_prior)
}

#[derive(Debug, Clone, Copy)]
struct Cell {
    log_odds: f32,
    /// Seconds since the grid's epoch of the last update; negative = never observed.
    t_last: f32,
    /// Counted observations (see [`SETTLED_STREAK`]) since the state last changed.
    streak: u16,
    /// Seconds since the epoch at which the streak last grew.
    t_streak: f32,
    /// Scan counter of the last update, so a cell is updated at most once per scan.
    scan_id: u32,
    /// A ray passed the cell well clear of the surface it hit (or hit nothing), and no hit
    /// came since: evidence of open space, which a wall seen a few centimetres off at a
    /// grazing angle does not give.
    open: bool,
}

const NEVER: Cell = Cell {
    log_odds: 0.0,
    t_last: -1.0,
    streak: 0,
    t_streak: 0.0,
    scan_id: 0,
    open: false,
};

#[derive(Debug, Clone)]
struct Chunk {
    cells: Vec<Cell>,
}

impl Chunk {
    fn new() -> Self {
        Self {
            cells: vec![NEVER; (CHUNK * CHUNK) as usize],
        }
    }
}

/// Integer cell coordinates in the grid (x to the east, y to the north, 0 at the map origin).
pub type CellIndex = (i32, i32);

/// The whole grid. The world origin (0, 0) is the corner of cell (0, 0).
#[derive(Debug, Clone)]
pub struct DynamicGrid {
    config: GridConfig,
    dynamic: bool,
    chunks: ChunkMap,
    log_odds: LogOdds,
    epoch_s: Option<f64>,
    scan_counter: u32,
    /// Cells whose state changed in the last update, for deciding when to rebuild fields.
    changed_last_update: usize,
    /// Cells that became or stopped being occupied in the last update (likelihood fields see
    /// only those).
    occupied_flips_last_update: usize,
    /// Cells that reached [`SETTLED_STREAK`] since the last [`DynamicGrid::take_settled`],
    /// recorded only when asked for (change detection reads them).
    settled: Option<Vec<CellIndex>>,
}

fn split(c: CellIndex) -> ((i32, i32), usize) {
    let (cx, cy) = (c.0.div_euclid(CHUNK), c.1.div_euclid(CHUNK));
    let (lx, ly) = (c.0.rem_euclid(CHUNK), c.1.rem_euclid(CHUNK));
    ((cx, cy), (ly * CHUNK + lx) as usize)
}

impl DynamicGrid {
    /// An empty grid. With `dynamic` off the cells never transition (a static Bayes grid).
    pub fn new(config: GridConfig, dynamic: bool) -> Self {
        Self {
            config,
            dynamic,
            chunks: ChunkMap::default(),
            log_odds: LogOdds {
                hit: logit(config.q_hit),
                miss: logit(config.q_miss),
                clamp_min: logit(config.clamp_min),
                clamp_max: logit(config.clamp_max),
            },
            epoch_s: None,
            scan_counter: 0,
            changed_last_update: 0,
            occupied_flips_last_update: 0,
            settled: None,
        }
    }

    /// Turns the cells' state transitions on or off from the next update on.
    pub fn set_dynamic(&mut self, dynamic: bool) {
        self.dynamic = dynamic;
    }

    /// Whether cells transition between states (§8) or stay a static Bayes grid.
    pub fn is_dynamic(&self) -> bool {
        self.dynamic
    }

    /// Starts recording the cells whose state settles, for [`DynamicGrid::take_settled`].
    pub fn record_settled(&mut self) {
        self.settled.get_or_insert_with(Vec::new);
    }

    /// The cells that settled into their current state since the last call (each cell once
    /// per settling, and a settled free cell again when a ray first passes it in the open;
    /// empty unless recording).
    pub fn take_settled(&mut self) -> Vec<CellIndex> {
        self.settled
            .as_mut()
            .map(std::mem::take)
            .unwrap_or_default()
    }

    /// Cell size in metres.
    pub fn resolution_m(&self) -> f64 {
        self.config.resolution_m
    }

    /// The cell that contains world point (x, y).
    pub fn cell_of(&self, x: f64, y: f64) -> CellIndex {
        let r = self.config.resolution_m;
        ((x / r).floor() as i32, (y / r).floor() as i32)
    }

    /// World coordinates of a cell's centre.
    pub fn cell_centre(&self, c: CellIndex) -> (f64, f64) {
        let r = self.config.resolution_m;
        ((f64::from(c.0) + 0.5) * r, (f64::from(c.1) + 0.5) * r)
    }

    /// Occupancy probability of a cell as last observed (0.5 if never observed).
    pub fn probability(&self, c: CellIndex) -> f64 {
        let (k, i) = split(c);
        self.chunks
            .get(&k)
            .map_or(0.5, |ch| sigmoid(f64::from(ch.cells[i].log_odds)))
    }

    /// Whether the cell was ever observed.
    pub fn observed(&self, c: CellIndex) -> bool {
        let (k, i) = split(c);
        self.chunks
            .get(&k)
            .is_some_and(|ch| ch.cells[i].t_last >= 0.0)
    }

    /// Whether the point falls on an observed cell or next to an occupied one (see
    /// `known_fraction`).
    pub fn is_known(&self, x: f64, y: f64) -> bool {
        let c = self.cell_of(x, y);
        let near_wall = (-1..=1)
            .any(|dy| (-1..=1).any(|dx| self.state((c.0 + dx, c.1 + dy)) == CellState::Occupied));
        near_wall || self.observed(c)
    }

    /// Whether a beam from `origin` ending at `end` ends on an observed cell or just behind an
    /// occupied one as seen along the beam. Unlike [`Self::is_known`], a beam ending beside a
    /// mapped wall's end (the same wall, seen a little further along) does not count: scored,
    /// it pulls the pose back along the wall.
    pub fn is_known_along(&self, origin: (f64, f64), end: (f64, f64)) -> bool {
        if self.observed(self.cell_of(end.0, end.1)) {
            return true;
        }
        let (dx, dy) = (end.0 - origin.0, end.1 - origin.1);
        let len = dx.hypot(dy);
        if len < 1e-9 {
            return false;
        }
        let step = self.config.resolution_m / len;
        (1..=2).any(|k| {
            let t = f64::from(k) * step;
            let c = self.cell_of(end.0 - t * dx, end.1 - t * dy);
            self.state(c) == CellState::Occupied
        })
    }

    /// Fraction of the points that fall on an observed cell or next to an occupied one: a scan
    /// that reaches beyond the map, or hits a wall just past the free space seen so far, says
    /// nothing about whether the pose is right.
    pub fn known_fraction(&self, points: impl Iterator<Item = (f64, f64)>) -> f64 {
        let (mut known, mut total) = (0usize, 0usize);
        for (x, y) in points {
            total += 1;
            if self.is_known(x, y) {
                known += 1;
            }
        }
        if total == 0 {
            0.0
        } else {
            known as f64 / total as f64
        }
    }

    /// Fraction of the beams from `origin` to `ends` that cross an occupied cell more than
    /// `margin_m` before their end: a scan that sees through mapped walls contradicts the pose,
    /// however little of it ends in mapped space.
    pub fn see_through_fraction(
        &self,
        origin: (f64, f64),
        ends: impl Iterator<Item = (f64, f64)>,
        margin_m: f64,
    ) -> f64 {
        let start = self.cell_of(origin.0, origin.1);
        let mut cells = Vec::new();
        let (mut through, mut total) = (0usize, 0usize);
        for (x, y) in ends {
            total += 1;
            let (dx, dy) = (x - origin.0, y - origin.1);
            let len = dx.hypot(dy);
            if len <= margin_m {
                continue;
            }
            let t = (len - margin_m) / len;
            cells.clear();
            bresenham(
                start,
                self.cell_of(origin.0 + t * dx, origin.1 + t * dy),
                &mut cells,
            );
            if cells.iter().any(|&c| self.state(c) == CellState::Occupied) {
                through += 1;
            }
        }
        if total == 0 {
            0.0
        } else {
            through as f64 / total as f64
        }
    }

    /// Whether a ray passed the cell well clear of the surface it hit since its last hit
    /// (see [`GridConfig::open_band_m`]).
    pub fn is_open(&self, c: CellIndex) -> bool {
        let (k, i) = split(c);
        self.chunks.get(&k).is_some_and(|ch| ch.cells[i].open)
    }

    /// The discrete state of a cell as last observed.
    pub fn state(&self, c: CellIndex) -> CellState {
        let (k, i) = split(c);
        match self.chunks.get(&k) {
            Some(ch) if ch.cells[i].t_last >= 0.0 => state_of(ch.cells[i].log_odds),
            _ => CellState::Unknown,
        }
    }

    /// How many counted observations the current state of the cell has held.
    pub fn streak(&self, c: CellIndex) -> u16 {
        let (k, i) = split(c);
        self.chunks.get(&k).map_or(0, |ch| ch.cells[i].streak)
    }

    /// Inclusive cell bounds of everything stored, or `None` for an empty grid.
    pub fn bounds(&self) -> Option<(CellIndex, CellIndex)> {
        let mut it = self.chunks.keys();
        let first = it.next()?;
        let (mut lo, mut hi) = (*first, *first);
        for k in it {
            lo = (lo.0.min(k.0), lo.1.min(k.1));
            hi = (hi.0.max(k.0), hi.1.max(k.1));
        }
        Some((
            (lo.0 * CHUNK, lo.1 * CHUNK),
            (hi.0 * CHUNK + CHUNK - 1, hi.1 * CHUNK + CHUNK - 1),
        ))
    }

    /// Number of allocated chunks.
    pub fn chunk_count(&self) -> usize {
        self.chunks.len()
    }

    /// Cells that changed state in the last scan insertion.
    pub fn changed_last_update(&self) -> usize {
        self.changed_last_update
    }

    /// Number of cells that became or stopped being occupied in the last scan insertion.
    pub fn occupied_flips_last_update(&self) -> usize {
        self.occupied_flips_last_update
    }

    /// The occupied cells of the `width`×`height` window whose lower-left cell is `lo`, as a
    /// row-major mask, with their count. Walks chunks, not cells, so empty space is cheap.
    pub fn occupied_mask(&self, lo: CellIndex, width: usize, height: usize) -> (Vec<bool>, usize) {
        let mut mask = vec![false; width * height];
        let mut count = 0;
        let hi = (lo.0 + width as i32 - 1, lo.1 + height as i32 - 1);
        let occ = logit(0.65) as f32;
        for ky in lo.1.div_euclid(CHUNK)..=hi.1.div_euclid(CHUNK) {
            for kx in lo.0.div_euclid(CHUNK)..=hi.0.div_euclid(CHUNK) {
                let Some(ch) = self.chunks.get(&(kx, ky)) else {
                    continue;
                };
                let y0 = (ky * CHUNK).max(lo.1);
                let y1 = (ky * CHUNK + CHUNK - 1).min(hi.1);
                let x0 = (kx * CHUNK).max(lo.0);
                let x1 = (kx * CHUNK + CHUNK - 1).min(hi.0);
                for y in y0..=y1 {
                    let row = ((y - ky * CHUNK) * CHUNK) as usize;
                    let out_row = (y - lo.1) as usize * width;
                    for x in x0..=x1 {
                        let cell = &ch.cells[row + (x - kx * CHUNK) as usize];
                        if cell.t_last >= 0.0 && cell.log_odds > occ {
                            mask[out_row + (x - lo.0) as usize] = true;
                            count += 1;
                        }
                    }
                }
            }
        }
        (mask, count)
    }

    /// Forgets everything (used before re-rendering from keyframes).
    pub fn clear(&mut self) {
        self.chunks.clear();
        self.scan_counter = 0;
        if let Some(s) = self.settled.as_mut() {
            s.clear();
        }
    }

    /// Calls `f` for every observed cell with its state.
    pub fn for_each_observed(&self, mut f: impl FnMut(CellIndex, CellState, f64)) {
        for (k, ch) in &self.chunks {
            for (i, cell) in ch.cells.iter().enumerate() {
                if cell.t_last >= 0.0 {
                    let lx = i as i32 % CHUNK;
                    let ly = i as i32 / CHUNK;
                    f(
                        (k.0 * CHUNK + lx, k.1 * CHUNK + ly),
                        state_of(cell.log_odds),
                        sigmoid(f64::from(cell.log_odds)),
                    );
                }
            }
        }
    }

    /// Applies one observation (`hit` or miss; `open`: a miss well clear of the ray's surface;
    /// `evidence`: taken near enough to count for change detection) at time `stamp_s` to a
    /// cell, unless the cell was already updated by the current scan.
    /// Returns whether the state changed, and whether it changed into or out of occupied.
    fn observe(
        &mut self,
        c: CellIndex,
        hit: bool,
        open: bool,
        evidence: bool,
        stamp_s: f64,
    ) -> (bool, bool) {
        let epoch = *self.epoch_s.get_or_insert(stamp_s);
        let t = (stamp_s - epoch) as f32;
        let (k, i) = split(c);
        let cfg = self.config;
        let lo = self.log_odds;
        let dynamic = self.dynamic;
        let scan_id = self.scan_counter;
        let cell = &mut self.chunks.entry(k).or_insert_with(Chunk::new).cells[i];
        if cell.scan_id == scan_id && cell.t_last >= 0.0 {
            return (false, false);
        }
        let before = if cell.t_last >= 0.0 {
            state_of(cell.log_odds)
        } else {
            CellState::Unknown
        };
        let mut pi = sigmoid(f64::from(cell.log_odds));
        if dynamic && cell.t_last >= 0.0 {
            pi = predict_continuous(
                pi,
                cfg.appear_rate_per_s,
                cfg.vanish_rate_per_s,
                f64::from(t - cell.t_last),
            );
        }
        // correct(π, q) = logit(q) + logit(π), with logit(q) precomputed.
        let l = (if hit { lo.hit } else { lo.miss } + logit(pi)).clamp(lo.clamp_min, lo.clamp_max);
        cell.log_odds = l as f32;
        cell.t_last = t.max(0.0);
        cell.scan_id = scan_id;
        let open = open && evidence;
        let opened = !hit && open && !cell.open;
        cell.open = !hit && (open || cell.open);
        let after = state_of(cell.log_odds);
        if after != before {
            cell.streak = 0;
        }
        // An observation counts towards settling when it is near, and apart in time from the
        // last one that counted.
        let counts = evidence
            && (cell.streak == 0
                || f64::from(cell.t_last - cell.t_streak) >= cfg.settle_interval_s);
        if counts {
            cell.streak = cell.streak.saturating_add(1);
            cell.t_streak = cell.t_last;
        }
        // A settled free cell a ray now passes in the open settles again: only now does change
        // detection take it for free space.
        let reopened = opened && after == CellState::Free && cell.streak >= SETTLED_STREAK;
        if ((counts && cell.streak == SETTLED_STREAK) || reopened)
            && after != CellState::Unknown
            && let Some(s) = self.settled.as_mut()
        {
            s.push(c);
        }
        let occupied = CellState::Occupied;
        (after != before, (after == occupied) != (before == occupied))
    }

    /// Inserts a scan taken from sensor pose `sensor` (in the map frame): misses along each
    /// ray (Bresenham), a hit at each real return's endpoint; each cell at most once per scan,
    /// a hit beating a miss. A ray does not clear cells within one cell of the surface it hit
    /// (the line through its neighbours' endpoints), so walls seen at grazing angles are not
    /// eroded; a miss farther than `open_band_m` from that surface is also marked open
    /// (`is_open`). `clear_ranges_m` (per beam) gives "no return" beams a free-space range (§6).
    /// Returns the number of cells whose state changed.
    pub fn insert_scan(
        &mut self,
        sensor: &Pose2,
        scan: &Scan,
        clear_ranges_m: Option<&[Option<f32>]>,
        stamp_s: f64,
    ) -> usize {
        self.scan_counter = self.scan_counter.wrapping_add(1).max(1);
        let max_r = self.config.max_insert_range_m;
        let evidence_m = self.config.evidence_range_m;
        let res = self.config.resolution_m;
        let origin = self.cell_of(sensor.x, sensor.y);
        let mut rays: Vec<Ray> = Vec::with_capacity(scan.len());
        for (i, r) in scan.ranges_m.iter().enumerate() {
            let bearing = sensor.theta + scan.bearing(i);
            let (range, hit) = match r {
                Some(r) if f64::from(*r) <= max_r => (f64::from(*r), true),
                Some(_) => (max_r, false),
                None => match clear_ranges_m.and_then(|c| c.get(i).copied().flatten()) {
                    Some(c) => (f64::from(c).min(max_r), false),
                    None => continue,
                },
            };
            let end_m = (
                sensor.x + range * bearing.cos(),
                sensor.y + range * bearing.sin(),
            );
            rays.push(Ray {
                beam: i,
                end: self.cell_of(end_m.0, end_m.1),
                end_m,
                range_m: range,
                hit,
                tangent: None,
            });
        }
        set_surface_tangents(&mut rays);
        let (mut changed, mut flips) = (0, 0);
        for ray in &rays {
            if ray.hit {
                let near = ray.range_m <= evidence_m;
                let (state_changed, flipped) = self.observe(ray.end, true, false, near, stamp_s);
                changed += usize::from(state_changed);
                flips += usize::from(flipped);
            }
        }
        let band = self.config.open_band_m;
        let mut cells = Vec::new();
        for ray in &rays {
            cells.clear();
            bresenham(origin, ray.end, &mut cells);
            let n = cells.len();
            let step_m = ray.range_m / n.max(1) as f64;
            for (j, &c) in cells.iter().enumerate() {
                if ray.hit && j + 1 == n {
                    continue;
                }
                let Some(open) = ray.miss(self.cell_centre(c), res, band) else {
                    continue;
                };
                let near = (j as f64) * step_m <= evidence_m;
                let (state_changed, flipped) = self.observe(c, false, open, near, stamp_s);
                changed += usize::from(state_changed);
                flips += usize::from(flipped);
            }
        }
        self.changed_last_update = changed;
        self.occupied_flips_last_update = flips;
        changed
    }
}

/// How far back from its endpoint a ray is kept from clearing the surface it hit.
const SURFACE_GUARD_M: f64 = 3.0;

/// One beam of a scan being inserted.
struct Ray {
    beam: usize,
    end: CellIndex,
    end_m: (f64, f64),
    range_m: f64,
    hit: bool,
    /// Unit direction of the surface at the endpoint, from the neighbouring beams' endpoints.
    tangent: Option<(f64, f64)>,
}

impl Ray {
    /// How the ray passing the cell centred at `centre` counts: `None` when the cell lies on
    /// the surface the ray hit (within `res` of the line through the neighbours' endpoints,
    /// at most [`SURFACE_GUARD_M`] back), so it is not cleared; else a miss, open when the
    /// cell lies at least `band` from that surface or the ray hit nothing.
    fn miss(&self, centre: (f64, f64), res: f64, band: f64) -> Option<bool> {
        if !self.hit {
            return Some(true);
        }
        let (dx, dy) = (centre.0 - self.end_m.0, centre.1 - self.end_m.1);
        let back = dx.hypot(dy);
        if back >= SURFACE_GUARD_M {
            return Some(true);
        }
        match self.tangent {
            Some(t) => {
                let off = (dx * t.1 - dy * t.0).abs();
                (off >= res).then_some(off >= band)
            }
            None => Some(back >= band),
        }
    }
}

/// Estimates the surface direction at each hit from the hits of the adjacent beams that lie
/// within [`SURFACE_GUARD_M`] of it (farther ones belong to another surface).
fn set_surface_tangents(rays: &mut [Ray]) {
    let near = |a: &Ray, b: &Ray| {
        a.hit
            && b.hit
            && a.beam.abs_diff(b.beam) == 1
            && (a.end_m.0 - b.end_m.0).hypot(a.end_m.1 - b.end_m.1) < SURFACE_GUARD_M
    };
    for i in 0..rays.len() {
        if !rays[i].hit {
            continue;
        }
        let prev = (i > 0 && near(&rays[i - 1], &rays[i])).then(|| rays[i - 1].end_m);
        let next = (i + 1 < rays.len() && near(&rays[i + 1], &rays[i])).then(|| rays[i + 1].end_m);
        let (a, b) = match (prev, next) {
            (Some(p), Some(n)) => (p, n),
            (Some(p), None) => (p, rays[i].end_m),
            (None, Some(n)) => (rays[i].end_m, n),
            (None, None) => continue,
        };
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = dx.hypot(dy);
        if len > 1e-9 {
            rays[i].tangent = Some((dx / len, dy / len));
        }
    }
}

fn state_of(log_odds: f32) -> CellState {
    let p = sigmoid(f64::from(log_odds));
    if p > 0.65 {
        CellState::Occupied
    } else if p < 0.35 {
        CellState::Free
    } else {
        CellState::Unknown
    }
}

/// The cells on the line from `a` to `b`, both included.
pub fn bresenham(a: CellIndex, b: CellIndex, out: &mut Vec<CellIndex>) {
    let (mut x, mut y) = a;
    let dx = (b.0 - a.0).abs();
    let dy = -(b.1 - a.1).abs();
    let sx = if a.0 < b.0 { 1 } else { -1 };
    let sy = if a.1 < b.1 { 1 } else { -1 };
    let mut err = dx + dy;
    loop {
        out.push((x, y));
        if x == b.0 && y == b.1 {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_settled_free_cell_settles_again_when_first_passed_in_the_open() {
        let mut g = DynamicGrid::new(GridConfig::default(), true);
        g.record_settled();
        let c = (3, 4);
        let miss = |g: &mut DynamicGrid, open: bool, t: f64| {
            g.scan_counter += 1;
            g.observe(c, false, open, true, t);
            g.take_settled()
        };
        let settled_at = (0..10).find(|&k| miss(&mut g, false, f64::from(k)) == vec![c]);
        assert!(settled_at.is_some(), "settles free beside a surface");
        assert_eq!(g.state(c), CellState::Free);
        assert!(!g.is_open(c));
        assert!(miss(&mut g, false, 10.0).is_empty());
        assert_eq!(miss(&mut g, true, 11.0), vec![c], "passed in the open");
        assert!(g.is_open(c));
        assert!(miss(&mut g, true, 12.0).is_empty());
    }

    #[test]
    fn known_fraction_counts_points_on_observed_cells_or_next_to_walls() {
        let mut g = DynamicGrid::new(GridConfig::default(), true);
        let scan = Scan::new(0.0, 0.0, 0.1, 0.1, 10.0, &[1.0]).unwrap();
        g.insert_scan(&Pose2::identity(), &scan, None, 0.0);
        let r = g.resolution_m();
        let near = [(0.5, 0.0), (1.0, 0.0), (1.0 + r, 0.0)];
        assert_eq!(g.known_fraction(near.into_iter()), 1.0);
        let far = [(0.5, 0.0), (5.0, 5.0), (-3.0, 1.0), (1.0, 2.0)];
        assert_eq!(g.known_fraction(far.into_iter()), 0.25);
        // Beside the free ray but never seen: a wall found there contradicts nothing.
        let beside = [(0.5, 1.5 * r), (0.5, 0.0)];
        assert_eq!(g.known_fraction(beside.into_iter()), 0.5);
        assert_eq!(g.known_fraction(std::iter::empty()), 0.0);
    }

    #[test]
    fn a_beam_past_a_walls_mapped_end_is_not_known_along_it() {
        let mut g = DynamicGrid::new(GridConfig::default(), true);
        // A wall along y = 1.52 seen from the origin from x = 0 to x = 2.01, a beam every 0.5°.
        let (wall_y, end_x) = (1.52f64, 2.01);
        let lo = wall_y.atan2(end_x);
        let inc = 0.5f64.to_radians();
        let n = ((std::f64::consts::FRAC_PI_2 - lo) / inc) as usize + 1;
        let ranges: Vec<Option<f32>> = (0..n)
            .map(|i| Some((wall_y / (lo + i as f64 * inc).sin()) as f32))
            .collect();
        let scan = Scan {
            angle_min_rad: lo,
            angle_increment_rad: inc,
            range_min_m: 0.1,
            range_max_m: 10.0,
            ranges_m: ranges,
        };
        g.insert_scan(&Pose2::identity(), &scan, None, 0.0);
        let r = g.resolution_m();
        let origin = (0.5, 0.0);
        // On the wall, and just behind it along the beam: known.
        assert!(g.is_known_along(origin, (1.0, wall_y)));
        assert!(g.is_known_along(origin, (1.0, wall_y + 1.5 * r)));
        // The same wall a cell past its mapped end: beside an occupied cell, so `is_known`
        // counts it, but nothing along the beam was ever seen.
        let past_end = (end_x + 1.3 * r, wall_y);
        assert!(g.is_known(past_end.0, past_end.1));
        assert!(!g.is_known_along(origin, past_end));
        // Free space the scan cleared stays known.
        assert!(g.is_known_along(origin, (1.0, 0.75)));
    }

    #[test]
    fn worked_example_of_section_8() {
        let prior = predict_step(0.9, 0.01, 0.01);
        assert!((prior - 0.892).abs() < 1e-12);
        let miss = correct(prior, 0.3);
        assert!((miss - 1.26404).abs() < 1e-5);
        assert!((sigmoid(miss) - 0.77972).abs() < 1e-5);
        let hit = sigmoid(correct(prior, 0.7));
        assert!((hit - 0.95067).abs() < 1e-5);
        let mut pi = 0.9;
        for _ in 0..10 {
            pi = predict_step(pi, 0.01, 0.01);
        }
        let lazy = 0.5 + 0.98f64.powi(10) * 0.4;
        assert!((lazy - 0.82683).abs() < 1e-5);
        assert!((pi - lazy).abs() < 1e-12);
    }

    #[test]
    fn continuous_transition_tends_to_the_stationary_value() {
        let p = predict_continuous(0.9, 0.02, 0.02, 1e6);
        assert!((p - 0.5).abs() < 1e-9);
        assert_eq!(predict_continuous(0.9, 0.02, 0.02, 0.0), 0.9);
        let lam = (-0.04f64).exp();
        assert!(
            (predict_continuous(0.9, 0.02, 0.02, 10.0) - (0.5 + 0.4 * lam.powi(10))).abs() < 1e-12
        );
    }

    #[test]
    fn clamp_bounds_are_the_spec_values() {
        assert!((logit(0.12) + 1.99243).abs() < 1e-4);
        assert!((logit(0.97) - 3.47610).abs() < 1e-4);
    }

    fn wall_scan() -> Scan {
        // 11 beams straight ahead-ish, hitting a wall 2 m away.
        let ranges: Vec<f32> = (0..11)
            .map(|i| {
                let b = -0.25 + 0.05 * f64::from(i);
                (2.0 / b.cos()) as f32
            })
            .collect();
        Scan::new(-0.25, 0.25, 0.05, 0.1, 10.0, &ranges).unwrap()
    }

    #[test]
    fn beams_through_a_mapped_wall_see_through_and_beams_ending_at_it_do_not() {
        let mut g = DynamicGrid::new(GridConfig::default(), true);
        // A wall along x = 2 from y = -1 to 1, a beam every centimetre of it.
        let inc = 0.005f64;
        let ranges: Vec<f32> = (0..=185)
            .map(|i| (2.0 / (-0.46 + inc * f64::from(i)).cos()) as f32)
            .collect();
        let scan = Scan::new(-0.46, 0.465, inc, 0.1, 10.0, &ranges).unwrap();
        for k in 0..3 {
            g.insert_scan(&Pose2::identity(), &scan, None, f64::from(k));
        }
        let origin = (0.0, 0.0);
        // Ending on the wall, or 0.2 m behind it (a wall drawn a little short): not through.
        let at_wall = [(2.0, 0.0), (2.2, 0.3), (2.0, -0.5)];
        assert_eq!(
            g.see_through_fraction(origin, at_wall.into_iter(), 0.3),
            0.0
        );
        // A metre behind it: through. Past its end and in unmapped space: not.
        let mixed = [(3.0, 0.0), (3.0, -0.6), (1.0, 3.0), (-2.0, 0.0)];
        assert_eq!(g.see_through_fraction(origin, mixed.into_iter(), 0.3), 0.5);
        assert_eq!(g.see_through_fraction(origin, std::iter::empty(), 0.3), 0.0);
    }

    #[test]
    fn a_scan_marks_its_endpoints_and_clears_the_ray() {
        let mut g = DynamicGrid::new(GridConfig::default(), true);
        let p = Pose2::new(0.0, 0.0, 0.0);
        for k in 0..3 {
            g.insert_scan(&p, &wall_scan(), None, f64::from(k));
        }
        assert_eq!(g.state(g.cell_of(2.01, 0.0)), CellState::Occupied);
        assert_eq!(g.state(g.cell_of(1.0, 0.0)), CellState::Free);
        assert_eq!(g.state(g.cell_of(-1.0, 0.0)), CellState::Unknown);
        assert!(g.streak(g.cell_of(1.0, 0.0)) >= 2);
    }

    #[test]
    fn a_removed_wall_flips_to_free_after_eleven_misses() {
        let mut g = DynamicGrid::new(GridConfig::default(), false);
        let p = Pose2::new(0.0, 0.0, 0.0);
        for k in 0..20 {
            g.insert_scan(&p, &wall_scan(), None, f64::from(k));
        }
        let wall = g.cell_of(2.01, 0.0);
        assert_eq!(g.state(wall), CellState::Occupied);
        let far: Vec<f32> = vec![5.0; 11];
        let far = Scan::new(-0.25, 0.25, 0.05, 0.1, 10.0, &far).unwrap();
        let mut flips = None;
        for k in 0..12 {
            g.insert_scan(&p, &far, None, 20.0 + f64::from(k));
            if flips.is_none() && g.state(wall) == CellState::Free {
                flips = Some(k + 1);
            }
        }
        // From the clamp logit(0.97) = 3.48 to below logit(0.35) = −0.62 at logit(0.4) = −0.405
        // per miss takes 11 misses (the spec's "about 9" counts to the unknown band).
        let n = flips.unwrap();
        assert_eq!(n, 11);
    }

    /// Inserts 541-beam, 270°, 1 cm-noise scans of `segs` from `p`, one per second of `stamps`
    /// (each seeded by its stamp).
    fn scan_segments(
        g: &mut DynamicGrid,
        segs: &[crate::slam::synthetic_room::Segment],
        p: &Pose2,
        stamps: std::ops::Range<u64>,
    ) {
        for k in stamps {
            let scan = crate::slam::synthetic_room::scan_room(
                segs,
                p,
                541,
                270f64.to_radians(),
                20.0,
                0.01,
                k,
            );
            g.insert_scan(p, &scan, None, k as f64);
        }
    }

    #[test]
    fn grazing_rays_do_not_erode_a_wall() {
        // A corridor wall along y = 1.02 m, mapped from close by at x = 6 m, then scanned from
        // 6 m back: there beams meet it at a few degrees, their endpoints ~0.5 m apart, and
        // each passes through the wall cells just before its end.
        let wall = vec![([-5.0, 1.02], [40.0, 1.02]), ([-5.0, -1.02], [40.0, -1.02])];
        let mut g = DynamicGrid::new(GridConfig::default(), true);
        scan_segments(&mut g, &wall, &Pose2::new(6.0, 0.0, 0.0), 0..5);
        scan_segments(&mut g, &wall, &Pose2::new(0.0, 0.0, 0.0), 5..25);
        let eroded = (0..40)
            .map(|i| g.cell_of(5.0 + 0.05 * f64::from(i), 1.02))
            .filter(|&c| g.state(c) != CellState::Occupied)
            .count();
        assert_eq!(eroded, 0, "wall cells not occupied");
        assert_eq!(g.state(g.cell_of(6.0, 0.9)), CellState::Free);
    }

    #[test]
    fn a_wall_seen_a_few_centimetres_off_is_cleared_but_not_open_and_a_removed_box_is_open() {
        // A corridor ending at x = 12 m with a box at x = 9 m, mapped from x = 6 m; then, box
        // gone, scanned from x = 0 through a pose 8 cm off across the corridor (drift a loop
        // closure takes out later): the left wall lands a cell and a half beyond its row.
        let walls = |dy: f64| {
            vec![
                ([-5.0, 1.02 + dy], [12.0, 1.02 + dy]),
                ([-5.0, -1.02], [12.0, -1.02]),
                ([12.0, -1.02], [12.0, 1.02 + dy]),
            ]
        };
        let mut with_box = walls(0.0);
        with_box.push(([9.0, -0.3], [9.0, 0.3]));
        // The box lies 9 m from the second pose: count evidence that far.
        let config = GridConfig {
            evidence_range_m: 12.0,
            ..GridConfig::default()
        };
        let mut g = DynamicGrid::new(config, true);
        scan_segments(&mut g, &with_box, &Pose2::new(6.0, 0.0, 0.0), 0..5);
        let wall_row: Vec<CellIndex> = (0..40)
            .map(|i| g.cell_of(5.0 + 0.05 * f64::from(i), 1.02))
            .collect();
        let box_cell = g.cell_of(8.99, 0.0);
        assert!(wall_row.iter().all(|&c| g.state(c) == CellState::Occupied));
        assert_eq!(g.state(box_cell), CellState::Occupied);
        scan_segments(&mut g, &walls(0.08), &Pose2::new(0.0, 0.0, 0.0), 5..30);
        let cleared = wall_row
            .iter()
            .filter(|&&c| g.state(c) == CellState::Free)
            .count();
        assert!(cleared > 20, "only {cleared} of the old wall row cleared");
        assert!(wall_row.iter().all(|&c| !g.is_open(c)));
        assert_eq!(g.state(box_cell), CellState::Free);
        assert!(g.is_open(box_cell));
    }

    #[test]
    fn chunks_grow_in_every_direction() {
        let mut g = DynamicGrid::new(GridConfig::default(), true);
        for (x, y) in [(-10.0, -10.0), (10.0, 10.0), (-10.0, 10.0)] {
            g.insert_scan(&Pose2::new(x, y, 0.0), &wall_scan(), None, 0.0);
        }
        let (lo, hi) = g.bounds().unwrap();
        assert!(lo.0 < -190 && hi.1 > 190);
        assert!(g.chunk_count() >= 3);
    }

    #[test]
    fn observations_closer_in_time_than_the_settle_interval_count_once() {
        let mut g = DynamicGrid::new(GridConfig::default(), true);
        g.record_settled();
        let c = (3, 4);
        let mut settled_at = None;
        // Twelve misses at 8 Hz: free from the second (t = 0.125 s), which counts, then
        // counted again only at 0.625 and 1.125 s.
        for k in 0..12 {
            g.scan_counter += 1;
            let t = 0.125 * f64::from(k);
            g.observe(c, false, true, true, t);
            if g.take_settled() == vec![c] {
                settled_at.get_or_insert(k);
            }
        }
        assert_eq!(g.state(c), CellState::Free);
        assert_eq!(
            settled_at,
            Some(9),
            "settles at the third counted observation"
        );
    }

    #[test]
    fn cells_seen_beyond_the_evidence_range_neither_settle_nor_open() {
        let config = GridConfig {
            evidence_range_m: 1.5,
            ..GridConfig::default()
        };
        let mut g = DynamicGrid::new(config, true);
        g.record_settled();
        let p = Pose2::new(0.0, 0.0, 0.0);
        let mut settled = Vec::new();
        for k in 0..5 {
            g.insert_scan(&p, &wall_scan(), None, f64::from(k));
            settled.extend(g.take_settled());
        }
        let (near, far, wall) = (
            g.cell_of(1.0, 0.0),
            g.cell_of(1.6, 0.0),
            g.cell_of(2.01, 0.0),
        );
        assert_eq!(g.state(far), CellState::Free, "the map still uses far rays");
        assert_eq!(g.state(wall), CellState::Occupied);
        assert!(settled.contains(&near) && g.is_open(near));
        assert!(!settled.contains(&far) && !g.is_open(far));
        assert!(!settled.contains(&wall));
    }
}
