//! §9.3 likelihood field: the exact Felzenszwalb–Huttenlocher Euclidean distance transform of
//! the occupied cells over a window around the pose, turned into per-cell beam log-scores.

use super::dynamic_grid::{CellIndex, DynamicGrid};

/// Beam-score model: q = z_hit·exp(−d²/(2σ²)) + z_rand, d capped at d_max.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamModel {
    pub z_hit: f64,
    pub z_rand: f64,
    pub sigma_hit_m: f64,
    pub d_max_m: f64,
}

impl BeamModel {
    /// The score q of a beam whose endpoint lies `d_m` from the nearest obstacle.
    pub fn score(&self, d_m: f64) -> f64 {
        let d = d_m.min(self.d_max_m);
        self.z_hit * (-d * d / (2.0 * self.sigma_hit_m * self.sigma_hit_m)).exp() + self.z_rand
    }
}

/// Squared distance (in cells²) to the nearest `true` of a `w`×`h` row-major mask, exact
/// wherever it is below `cap`; a cell farther than that may get any value ≥ `cap`.
pub fn squared_edt(mask: &[bool], w: usize, h: usize, cap: f64) -> Vec<f64> {
    const FAR: f64 = 1e12;
    if w == 0 || h == 0 {
        return Vec::new();
    }
    let columns = column_distances(mask, w, h);
    let mut out = vec![FAR; w * h];
    // Felzenszwalb–Huttenlocher along each row, over the parabolas of the cells whose column
    // distance is below the cap: a farther one cannot give a distance below the cap.
    let mut sites: Vec<(f64, f64)> = Vec::with_capacity(w);
    let mut starts: Vec<f64> = Vec::with_capacity(w);
    for (row, out_row) in columns.chunks_exact(w).zip(out.chunks_exact_mut(w)) {
        sites.clear();
        starts.clear();
        for (q, &g) in row.iter().enumerate() {
            let fq = f64::from(g) * f64::from(g);
            if fq >= cap {
                continue;
            }
            let q = q as f64;
            let mut s = f64::NEG_INFINITY;
            while let Some(&(p, fp)) = sites.last() {
                s = ((fq + q * q) - (fp + p * p)) / (2.0 * (q - p));
                if sites.len() > 1 && starts.last().is_some_and(|&z| s <= z) {
                    sites.pop();
                    starts.pop();
                } else {
                    break;
                }
            }
            sites.push((q, fq));
            starts.push(s);
        }
        if sites.is_empty() {
            continue;
        }
        let mut k = 0;
        for (q, o) in out_row.iter_mut().enumerate() {
            let q = q as f64;
            while k + 1 < sites.len() && starts[k + 1] < q {
                k += 1;
            }
            let (p, fp) = sites[k];
            *o = (q - p) * (q - p) + fp;
        }
    }
    out
}

/// Cells from each cell to the nearest `true` in its column (saturating far from any), by a
/// sweep up and a sweep down the rows.
fn column_distances(mask: &[bool], w: usize, h: usize) -> Vec<u32> {
    const FAR: u32 = u32::MAX / 2;
    let mut g = vec![FAR; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            g[i] = if mask[i] {
                0
            } else if y > 0 {
                g[i - w].saturating_add(1).min(FAR)
            } else {
                FAR
            };
        }
    }
    for y in (0..h.saturating_sub(1)).rev() {
        let (head, tail) = g.split_at_mut((y + 1) * w);
        for (cell, below) in head[y * w..].iter_mut().zip(&tail[..w]) {
            *cell = (*cell).min(below.saturating_add(1));
        }
    }
    g
}

/// The inclusive box (x0, y0, x1, y1) around the `true` cells of a row-major mask `width`
/// wide, grown by `margin` cells and kept inside the mask; `None` if no cell is set.
fn occupied_box(
    mask: &[bool],
    width: usize,
    margin: usize,
) -> Option<(usize, usize, usize, usize)> {
    let height = mask.len().checked_div(width)?;
    let mut b: Option<(usize, usize, usize, usize)> = None;
    for (y, row) in mask.chunks_exact(width).enumerate() {
        let (Some(first), Some(last)) = (row.iter().position(|&m| m), row.iter().rposition(|&m| m))
        else {
            continue;
        };
        b = Some(match b {
            None => (first, y, last, y),
            Some((x0, y0, x1, _)) => (x0.min(first), y0, x1.max(last), y),
        });
    }
    b.map(|(x0, y0, x1, y1)| {
        (
            x0.saturating_sub(margin),
            y0.saturating_sub(margin),
            (x1 + margin).min(width - 1),
            (y1 + margin).min(height - 1),
        )
    })
}

/// Distances and beam log-scores over a window of the grid.
#[derive(Debug, Clone)]
pub struct LikelihoodField {
    origin: CellIndex,
    width: usize,
    height: usize,
    resolution_m: f64,
    model: BeamModel,
    distance_m: Vec<f32>,
    log_score: Vec<f32>,
    occupied_cells: usize,
    far_log_score: f32,
}

impl LikelihoodField {
    /// Builds the field over the square window of half-size `radius_m` around (cx, cy). Only
    /// the box around the window's occupied cells, d_max wider, is stored: every cell outside
    /// it is over d_max from an obstacle, which is what a look-up outside the field returns.
    pub fn build(grid: &DynamicGrid, cx: f64, cy: f64, radius_m: f64, model: BeamModel) -> Self {
        let res = grid.resolution_m();
        let lo = grid.cell_of(cx - radius_m, cy - radius_m);
        let hi = grid.cell_of(cx + radius_m, cy + radius_m);
        let width = (hi.0 - lo.0 + 1).max(1) as usize;
        let height = (hi.1 - lo.1 + 1).max(1) as usize;
        let (mask, occupied_cells) = grid.occupied_mask(lo, width, height);
        let margin = (model.d_max_m / res).ceil() as usize + 1;
        let Some((x0, y0, x1, y1)) = occupied_box(&mask, width, margin) else {
            return Self::from_mask(&[], 0, 0, lo, res, model, 0);
        };
        let (w, h) = (x1 - x0 + 1, y1 - y0 + 1);
        let mut cropped = Vec::with_capacity(w * h);
        for y in y0..=y1 {
            cropped.extend_from_slice(&mask[y * width + x0..=y * width + x1]);
        }
        let origin = (lo.0 + x0 as i32, lo.1 + y0 as i32);
        Self::from_mask(&cropped, w, h, origin, res, model, occupied_cells)
    }

    fn from_mask(
        mask: &[bool],
        width: usize,
        height: usize,
        origin: CellIndex,
        resolution_m: f64,
        model: BeamModel,
        occupied_cells: usize,
    ) -> Self {
        // Squared distances between cell centres are whole numbers of cells², so the distance
        // and the score of every cell come from a table over d² up to d_max².
        let cap = ((model.d_max_m / resolution_m).powi(2).ceil() as usize).min(1 << 20);
        let sq = squared_edt(mask, width, height, cap as f64);
        let table: Vec<(f32, f32)> = (0..=cap)
            .map(|d2| {
                let d = ((d2 as f64).sqrt() * resolution_m).min(model.d_max_m);
                (d as f32, model.score(d).ln() as f32)
            })
            .collect();
        let far = (model.d_max_m as f32, model.score(model.d_max_m).ln() as f32);
        let mut distance_m = Vec::with_capacity(sq.len());
        let mut log_score = Vec::with_capacity(sq.len());
        for d2 in sq {
            let (d, l) = if d2 < cap as f64 {
                table[d2.round() as usize]
            } else {
                far
            };
            distance_m.push(d);
            log_score.push(l);
        }
        Self {
            origin,
            width,
            height,
            resolution_m,
            model,
            distance_m,
            log_score,
            occupied_cells,
            far_log_score: model.score(model.d_max_m).ln() as f32,
        }
    }

    /// Occupied cells inside the window (§9.3 start-up rule: weighting needs ≥ 50).
    pub fn occupied_cells(&self) -> usize {
        self.occupied_cells
    }

    /// The beam model the field was built with.
    pub fn model(&self) -> &BeamModel {
        &self.model
    }

    #[inline]
    fn index(&self, x: f64, y: f64) -> Option<usize> {
        let cx = (x / self.resolution_m).floor() as i64 - i64::from(self.origin.0);
        let cy = (y / self.resolution_m).floor() as i64 - i64::from(self.origin.1);
        if cx < 0 || cy < 0 || cx >= self.width as i64 || cy >= self.height as i64 {
            None
        } else {
            Some(cy as usize * self.width + cx as usize)
        }
    }

    /// Distance from world point (x, y) to the nearest occupied cell, d_max outside the window.
    pub fn distance_m(&self, x: f64, y: f64) -> f64 {
        self.index(x, y)
            .map_or(self.model.d_max_m, |i| f64::from(self.distance_m[i]))
    }

    /// ln q of a beam ending at world point (x, y).
    #[inline]
    pub fn log_score(&self, x: f64, y: f64) -> f32 {
        self.index(x, y)
            .map_or(self.far_log_score, |i| self.log_score[i])
    }
}

/// The likelihood field the filter weights against, with what says when to rebuild it: its age
/// in frames, its centre, and the occupied cells that flipped since it was built.
#[derive(Debug, Clone, Default)]
pub struct FieldCache {
    field: Option<LikelihoodField>,
    centre_x_m: f64,
    centre_y_m: f64,
    frames_since: usize,
    flips_since: usize,
}

impl FieldCache {
    /// The current field, if one was built since the last `invalidate`.
    pub fn field(&self) -> Option<&LikelihoodField> {
        self.field.as_ref()
    }

    /// Frames since the field was built; the caller ages it at the start of each frame, so a
    /// field built on the last frame is one frame old.
    pub fn age_frames(&self) -> usize {
        self.frames_since
    }

    /// True when the field is missing, `every_frames` old, has seen over `max_flips` occupied
    /// cells flip, or lies over a quarter of `radius_m` from (x, y).
    pub fn is_stale(
        &self,
        x: f64,
        y: f64,
        radius_m: f64,
        every_frames: usize,
        max_flips: usize,
    ) -> bool {
        self.field.is_none()
            || self.frames_since >= every_frames
            || self.flips_since > max_flips
            || (x - self.centre_x_m).hypot(y - self.centre_y_m) > radius_m / 4.0
    }

    /// Builds a fresh field around (x, y) and restarts the counters.
    pub fn rebuild(
        &mut self,
        grid: &DynamicGrid,
        x: f64,
        y: f64,
        radius_m: f64,
        model: BeamModel,
    ) -> &LikelihoodField {
        self.centre_x_m = x;
        self.centre_y_m = y;
        self.frames_since = 0;
        self.flips_since = 0;
        self.field
            .insert(LikelihoodField::build(grid, x, y, radius_m, model))
    }

    /// One more frame on the same field.
    pub fn age(&mut self) {
        self.frames_since += 1;
    }

    /// Counts occupied cells that flipped in the grid since the field was built.
    pub fn add_flips(&mut self, flips: usize) {
        self.flips_since += flips;
    }

    /// Drops the field (after the robot's frame of reference moved).
    pub fn invalidate(&mut self) {
        self.field = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(mask: &[bool], w: usize, h: usize) -> Vec<f64> {
        let mut out = vec![f64::INFINITY; w * h];
        for y in 0..h {
            for x in 0..w {
                for yy in 0..h {
                    for xx in 0..w {
                        if mask[yy * w + xx] {
                            let d = (x as f64 - xx as f64).powi(2) + (y as f64 - yy as f64).powi(2);
                            out[y * w + x] = out[y * w + x].min(d);
                        }
                    }
                }
            }
        }
        out
    }

    #[test]
    fn edt_matches_brute_force() {
        let (w, h) = (13, 9);
        let mut mask = vec![false; w * h];
        for &(x, y) in &[(0, 0), (12, 8), (5, 4), (6, 4), (2, 7)] {
            mask[y * w + x] = true;
        }
        assert_eq!(squared_edt(&mask, w, h, 1e9), brute(&mask, w, h));
        // Below the cap the distances stay exact; beyond it they only stay at or over it.
        let capped = squared_edt(&mask, w, h, 5.0);
        for (c, b) in capped.iter().zip(brute(&mask, w, h)) {
            assert!(if b < 5.0 { *c == b } else { *c >= 5.0 }, "{c} {b}");
        }
    }

    #[test]
    fn edt_of_an_empty_mask_is_far_everywhere() {
        assert!(
            squared_edt(&[false; 12], 4, 3, 100.0)
                .iter()
                .all(|&d| d >= 100.0)
        );
    }

    #[test]
    fn the_cropped_field_scores_every_point_like_the_whole_window() {
        use crate::geometry::Pose2;
        use crate::slam::config::GridConfig;
        let mut grid = DynamicGrid::new(GridConfig::default(), false);
        // A 3 m wall seen from 2 m, three times so its cells are occupied.
        let ranges: Vec<f32> = (0..61)
            .map(|i| (2.0 / (f64::from(i - 30) * 1f64.to_radians()).cos()) as f32)
            .collect();
        let scan = crate::sensors::Scan::new(
            -30f64.to_radians(),
            30f64.to_radians(),
            1f64.to_radians(),
            0.05,
            20.0,
            &ranges,
        )
        .unwrap();
        for t in 0..3 {
            grid.insert_scan(&Pose2::identity(), &scan, None, f64::from(t));
        }
        let model = BeamModel {
            z_hit: 0.9,
            z_rand: 0.1,
            sigma_hit_m: 0.1,
            d_max_m: 1.0,
        };
        let radius = 8.0;
        let field = LikelihoodField::build(&grid, 0.0, 0.0, radius, model);
        let lo = grid.cell_of(-radius, -radius);
        let hi = grid.cell_of(radius, radius);
        let (w, h) = ((hi.0 - lo.0 + 1) as usize, (hi.1 - lo.1 + 1) as usize);
        let (mask, n) = grid.occupied_mask(lo, w, h);
        assert!(n > 20);
        let whole = LikelihoodField::from_mask(&mask, w, h, lo, 0.05, model, n);
        assert!(
            field.width * field.height * 4 < w * h,
            "the field was not cropped"
        );
        for i in 0..160 {
            for j in 0..160 {
                let (x, y) = (-8.0 + 0.1 * f64::from(i), -8.0 + 0.1 * f64::from(j));
                assert_eq!(field.log_score(x, y), whole.log_score(x, y), "({x}, {y})");
                assert_eq!(field.distance_m(x, y), whole.distance_m(x, y));
            }
        }
        assert_eq!(field.occupied_cells(), n);
    }

    #[test]
    fn beam_scores_of_the_kidnap_worked_numbers() {
        let m = BeamModel {
            z_hit: 0.9,
            z_rand: 0.1,
            sigma_hit_m: 0.1,
            d_max_m: 2.0,
        };
        assert!((m.score(0.03) - 0.960).abs() < 1e-3);
        assert!((m.score(0.4) - 0.100).abs() < 1e-3);
    }

    #[test]
    fn the_field_cache_goes_stale_by_age_flips_and_distance() {
        let grid = DynamicGrid::new(crate::slam::config::GridConfig::default(), false);
        let model = BeamModel {
            z_hit: 0.9,
            z_rand: 0.1,
            sigma_hit_m: 0.1,
            d_max_m: 1.0,
        };
        let mut cache = FieldCache::default();
        assert!(cache.is_stale(0.0, 0.0, 8.0, 5, 100) && cache.field().is_none());
        cache.rebuild(&grid, 1.0, 2.0, 8.0, model);
        assert!(!cache.is_stale(1.0, 2.0, 8.0, 5, 100));
        assert!(!cache.is_stale(2.9, 2.0, 8.0, 5, 100));
        assert!(cache.is_stale(3.1, 2.0, 8.0, 5, 100), "moved over radius/4");
        for _ in 0..4 {
            cache.age();
        }
        assert!(!cache.is_stale(1.0, 2.0, 8.0, 5, 100) && cache.age_frames() == 4);
        cache.age();
        assert!(cache.is_stale(1.0, 2.0, 8.0, 5, 100), "five frames old");
        cache.rebuild(&grid, 1.0, 2.0, 8.0, model);
        cache.add_flips(100);
        assert!(!cache.is_stale(1.0, 2.0, 8.0, 5, 100));
        cache.add_flips(1);
        assert!(cache.is_stale(1.0, 2.0, 8.0, 5, 100), "over 100 flips");
        cache.rebuild(&grid, 1.0, 2.0, 8.0, model);
        cache.invalidate();
        assert!(cache.is_stale(1.0, 2.0, 8.0, 5, 100) && cache.field().is_none());
    }
}
