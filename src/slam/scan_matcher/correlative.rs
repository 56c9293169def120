//! Correlative scan matching (after Olson 2009): the reference points are rasterised into a
//! Gaussian-blurred hit grid (the fine look-up table) and a coarse table whose cell holds the
//! maximum of the fine cells a coarse translation step can reach, and a top table the same over
//! [`TOP_FACTOR`] coarse steps: upper bounds that let the exhaustive branch-and-bound search over
//! (x, y, θ) skip most evaluations without losing the optimum.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Coarse steps per top-level block of the search.
const TOP_FACTOR: usize = 4;

/// A block of shifts of one rotation in the branch-and-bound search, ordered by its bound
/// (then lower rotation, x, y first; a coarse block before a top block of the same bound).
#[derive(Debug, Clone, Copy)]
struct Node {
    bound: f32,
    top: bool,
    theta: usize,
    dx: i32,
    dy: i32,
}

impl Node {
    fn new(bound: f32, top: bool, theta: usize, dx: i32, dy: i32) -> Self {
        Self {
            bound,
            top,
            theta,
            dx,
            dy,
        }
    }
}

impl Ord for Node {
    fn cmp(&self, o: &Self) -> Ordering {
        self.bound
            .total_cmp(&o.bound)
            .then(o.top.cmp(&self.top))
            .then(o.theta.cmp(&self.theta))
            .then(o.dx.cmp(&self.dx))
            .then(o.dy.cmp(&self.dy))
    }
}

impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl PartialEq for Node {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}

impl Eq for Node {}

/// The look-up tables over the reference's bounding box (plus a margin).
#[derive(Debug, Clone)]
pub(crate) struct LookupTables {
    origin: [f64; 2],
    res_m: f64,
    cols: usize,
    rows: usize,
    fine: Vec<f32>,
    coarse: Vec<f32>,
    top: Vec<f32>,
    /// Fine cells per coarse translation step.
    pub(crate) step_cells: usize,
}

/// The best pose the search found and its mean look-up value in [0, 1].
#[derive(Debug, Clone, Copy)]
pub(crate) struct SearchResult {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) theta: f64,
    pub(crate) response: f64,
}

/// A search window around a guess: half-widths in metres and radians, and the angular step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Window {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) theta: f64,
    pub(crate) half_x_m: f64,
    pub(crate) half_y_m: f64,
    pub(crate) half_theta_rad: f64,
    pub(crate) theta_step_rad: f64,
}

/// dst[i] = max(src[i], src[i + offset]), or src[i] where i + offset runs past the end.
fn shifted_max(src: &[f32], dst: &mut [f32], offset: usize) {
    let k = src.len().saturating_sub(offset);
    for ((d, a), b) in dst[..k]
        .iter_mut()
        .zip(&src[..k])
        .zip(&src[offset.min(src.len())..])
    {
        *d = a.max(*b);
    }
    dst[k..].copy_from_slice(&src[k..]);
}

/// Replaces every value of `data`, lines of `line` values, by the maximum of the `window` values
/// `unit` apart from it, along its line or (`across`) down the lines, the window cut at the end.
/// Doubling: ⌈log₂ window⌉ contiguous passes.
fn window_max(data: &mut Vec<f32>, line: usize, across: bool, unit: usize, window: usize) {
    let mut scratch = vec![0f32; data.len()];
    let mut pass = |data: &mut Vec<f32>, span: usize| {
        if across {
            shifted_max(data, &mut scratch, span * unit * line);
        } else {
            for (s, d) in data.chunks_exact(line).zip(scratch.chunks_exact_mut(line)) {
                shifted_max(s, d, span * unit);
            }
        }
        std::mem::swap(data, &mut scratch);
    };
    let mut span = 1;
    while span * 2 <= window {
        pass(data, span);
        span *= 2;
    }
    // The window is the span-long maxima at k and at k + window − span (which overlap).
    if window > span {
        pass(data, window - span);
    }
}

/// The maximum of `table` at (c + i·unit, r + j·unit) for i, j < `window`, at every (c, r).
fn block_max(table: &[f32], cols: usize, unit: usize, window: usize) -> Vec<f32> {
    let mut out = table.to_vec();
    window_max(&mut out, cols, false, unit, window);
    window_max(&mut out, cols, true, unit, window);
    out
}

impl LookupTables {
    /// Rasterises `points` at `res_m` with a Gaussian of `sigma_m`; `max_cells` bounds the size.
    pub(crate) fn new(
        points: &[[f64; 2]],
        res_m: f64,
        sigma_m: f64,
        step_cells: usize,
        max_cells: usize,
    ) -> Option<Self> {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if points.is_empty() {
            return None;
        }
        let radius_cells = (3.0 * sigma_m / res_m).ceil() as i64;
        let margin = (radius_cells + 1) as f64 * res_m;
        let origin = [lo[0] - margin, lo[1] - margin];
        let cols = ((hi[0] - lo[0] + 2.0 * margin) / res_m).ceil() as usize + 1;
        let rows = ((hi[1] - lo[1] + 2.0 * margin) / res_m).ceil() as usize + 1;
        if cols.saturating_mul(rows) > max_cells {
            return None;
        }
        let mut fine = vec![0f32; cols * rows];
        // The Gaussian is separable: per point, one weight per column and one per row.
        let inv2s2 = 1.0 / (2.0 * sigma_m * sigma_m);
        let side = (2 * radius_cells + 1) as usize;
        let mut wx = vec![0f64; side];
        let mut wy = vec![0f64; side];
        for p in points {
            let cx = ((p[0] - origin[0]) / res_m).floor() as i64;
            let cy = ((p[1] - origin[1]) / res_m).floor() as i64;
            for d in -radius_cells..=radius_cells {
                let k = (d + radius_cells) as usize;
                let xc = origin[0] + ((cx + d) as f64 + 0.5) * res_m - p[0];
                let yc = origin[1] + ((cy + d) as f64 + 0.5) * res_m - p[1];
                wx[k] = (-xc * xc * inv2s2).exp();
                wy[k] = (-yc * yc * inv2s2).exp();
            }
            for dy in -radius_cells..=radius_cells {
                let r = cy + dy;
                if r < 0 || r >= rows as i64 {
                    continue;
                }
                let vy = wy[(dy + radius_cells) as usize];
                for dx in -radius_cells..=radius_cells {
                    let c = cx + dx;
                    if c < 0 || c >= cols as i64 {
                        continue;
                    }
                    let v = (vy * wx[(dx + radius_cells) as usize]) as f32;
                    let cell = &mut fine[r as usize * cols + c as usize];
                    if v > *cell {
                        *cell = v;
                    }
                }
            }
        }
        let step = step_cells.max(1);
        // coarse: the maximum of fine over [c, c+step) × [r, r+step); top: of coarse over
        // TOP_FACTOR steps, so of fine over TOP_FACTOR·step cells.
        let coarse = block_max(&fine, cols, 1, step);
        let top = block_max(&coarse, cols, step, TOP_FACTOR);
        Some(Self {
            origin,
            res_m,
            cols,
            rows,
            fine,
            coarse,
            top,
            step_cells: step,
        })
    }

    /// Sum of the fine table at the points' cells shifted by (dx, dy).
    #[inline]
    fn fine_sum(&self, cells: &[(i32, i32)], dx: i32, dy: i32) -> f32 {
        let mut s = 0f32;
        for &(cx, cy) in cells {
            let (c, r) = (cx + dx, cy + dy);
            if c >= 0 && r >= 0 && (c as usize) < self.cols && (r as usize) < self.rows {
                s += self.fine[r as usize * self.cols + c as usize];
            }
        }
        s
    }

    /// Upper bound of `fine_sum` over the shifts [dx, dx+step) × [dy, dy+step) from `table`,
    /// the block maxima over `step` cells. A block that starts left of (or below) the grid but
    /// reaches into it is bounded by the first cell.
    #[inline]
    fn bound_sum(&self, table: &[f32], step: i32, cells: &[(i32, i32)], dx: i32, dy: i32) -> f32 {
        let mut s = 0f32;
        for &(cx, cy) in cells {
            let (c, r) = (cx + dx, cy + dy);
            if c > -step && r > -step && c < self.cols as i32 && r < self.rows as i32 {
                let (c, r) = (c.max(0) as usize, r.max(0) as usize);
                s += table[r * self.cols + c];
            }
        }
        s
    }

    /// Exhaustive branch-and-bound search of `points` (query frame) over the window.
    pub(crate) fn search(&self, points: &[[f64; 2]], w: &Window) -> Option<SearchResult> {
        if points.is_empty() {
            return None;
        }
        let n_theta = (w.half_theta_rad / w.theta_step_rad).ceil().max(0.0) as i64;
        let n_x = (w.half_x_m / self.res_m).ceil() as i32;
        let n_y = (w.half_y_m / self.res_m).ceil() as i32;
        let step = self.step_cells as i32;
        let top_step = step * TOP_FACTOR as i32;
        let (end_x, end_y) = (2 * n_x + 1, 2 * n_y + 1);
        let mut candidates: Vec<(f32, usize, i32, i32)> = Vec::new();
        let mut rotated_cells: Vec<Vec<(i32, i32)>> = Vec::new();
        let base_x = w.x - f64::from(n_x) * self.res_m;
        let base_y = w.y - f64::from(n_y) * self.res_m;
        for k in -n_theta..=n_theta {
            let theta = w.theta + k as f64 * w.theta_step_rad;
            let (s, c) = theta.sin_cos();
            let cells: Vec<(i32, i32)> = points
                .iter()
                .map(|p| {
                    let x = c * p[0] - s * p[1] + base_x;
                    let y = s * p[0] + c * p[1] + base_y;
                    (
                        ((x - self.origin[0]) / self.res_m).floor() as i32,
                        ((y - self.origin[1]) / self.res_m).floor() as i32,
                    )
                })
                .collect();
            let ti = rotated_cells.len();
            for dy in (0..end_y).step_by(top_step as usize) {
                for dx in (0..end_x).step_by(top_step as usize) {
                    let bound = self.bound_sum(&self.top, top_step, &cells, dx, dy);
                    candidates.push((bound, ti, dx, dy));
                }
            }
            rotated_cells.push(cells);
        }
        // Best first over both levels: a top block opens into its coarse blocks, a coarse block
        // into its fine shifts; nothing whose bound does not beat the best so far is opened.
        let mut open: BinaryHeap<Node> = candidates
            .into_iter()
            .map(|(bound, ti, dx, dy)| Node::new(bound, true, ti, dx, dy))
            .collect();
        let mut best: Option<(f32, usize, i32, i32)> = None;
        while let Some(node) = open.pop() {
            if best.is_some_and(|b| node.bound <= b.0) {
                break;
            }
            let (ti, x0, y0) = (node.theta, node.dx, node.dy);
            let cells = &rotated_cells[ti];
            if node.top {
                for cy0 in (y0..(y0 + top_step).min(end_y)).step_by(step as usize) {
                    for cx0 in (x0..(x0 + top_step).min(end_x)).step_by(step as usize) {
                        let bound = self.bound_sum(&self.coarse, step, cells, cx0, cy0);
                        if best.is_none_or(|b| bound > b.0) {
                            open.push(Node::new(bound, false, ti, cx0, cy0));
                        }
                    }
                }
                continue;
            }
            for dy in y0..(y0 + step).min(end_y) {
                for dx in x0..(x0 + step).min(end_x) {
                    let v = self.fine_sum(cells, dx, dy);
                    if best.is_none_or(|b| v > b.0) {
                        best = Some((v, ti, dx, dy));
                    }
                }
            }
        }
        best.map(|(v, ti, dx, dy)| SearchResult {
            x: base_x + f64::from(dx) * self.res_m,
            y: base_y + f64::from(dy) * self.res_m,
            theta: w.theta + (ti as i64 - n_theta) as f64 * w.theta_step_rad,
            response: f64::from(v) / points.len() as f64,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_max_matches_the_direct_maximum_for_every_window_and_stride() {
        let src: Vec<f32> = (0..36).map(|i| ((i * 7919) % 23) as f32).collect();
        for window in 1..13 {
            // Along lines of 9, and across the 4 lines.
            let mut along = src.clone();
            window_max(&mut along, 9, false, 1, window);
            let mut across = src.clone();
            window_max(&mut across, 9, true, 1, window);
            for k in 0..src.len() {
                let (line, at) = (k / 9, k % 9);
                let end = (at + window).min(9);
                let direct = src[line * 9 + at..line * 9 + end].iter().copied();
                assert_eq!(along[k], direct.fold(0.0, f32::max), "{window} at {k}");
                let down = (line..(line + window).min(4)).map(|l| src[l * 9 + at]);
                assert_eq!(across[k], down.fold(0.0, f32::max), "{window} at {k}");
            }
            // Every second value along the line.
            let mut spaced = src.clone();
            window_max(&mut spaced, 9, false, 2, window);
            let direct = (0..window).map(|i| 2 * i).take_while(|&i| i < 9);
            let direct = direct.map(|i| src[i]).fold(0.0, f32::max);
            assert_eq!(spaced[0], direct, "{window} spaced");
        }
    }

    #[test]
    fn coarse_table_bounds_the_fine_table() {
        let pts: Vec<[f64; 2]> = (0..40)
            .map(|i| [i as f64 * 0.07, (i as f64 * 0.3).sin()])
            .collect();
        let t = LookupTables::new(&pts, 0.05, 0.05, 4, 1 << 20).unwrap();
        for r in 0..t.rows {
            for c in 0..t.cols {
                for dr in 0..4 {
                    for dc in 0..4 {
                        if r + dr < t.rows && c + dc < t.cols {
                            let fine = t.fine[(r + dr) * t.cols + c + dc];
                            assert!(t.coarse[r * t.cols + c] >= fine);
                            assert!(t.top[r * t.cols + c] >= fine);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn search_finds_the_exhaustive_maximum() {
        let pts: Vec<[f64; 2]> = (0..80)
            .map(|i| {
                let a = i as f64 * 0.08;
                [a.cos() * (3.0 + (5.0 * a).sin()), a.sin() * 2.5]
            })
            .collect();
        let t = LookupTables::new(&pts, 0.05, 0.05, 4, 1 << 20).unwrap();
        let query: Vec<[f64; 2]> = pts.iter().step_by(2).map(|p| [p[0] + 0.1, p[1]]).collect();
        let w = Window {
            x: 0.05,
            y: -0.1,
            theta: 0.03,
            half_x_m: 1.0,
            half_y_m: 0.7,
            half_theta_rad: 0.06,
            theta_step_rad: 0.02,
        };
        let r = t.search(&query, &w).unwrap();
        // Every shift of every rotation, with the search's own discretisation.
        let n_theta = (w.half_theta_rad / w.theta_step_rad).ceil() as i64;
        let n_x = (w.half_x_m / t.res_m).ceil() as i32;
        let n_y = (w.half_y_m / t.res_m).ceil() as i32;
        let base_x = w.x - f64::from(n_x) * t.res_m;
        let base_y = w.y - f64::from(n_y) * t.res_m;
        let mut best = 0f32;
        for k in -n_theta..=n_theta {
            let (s, c) = (w.theta + k as f64 * w.theta_step_rad).sin_cos();
            let cells: Vec<(i32, i32)> = query
                .iter()
                .map(|p| {
                    let x = c * p[0] - s * p[1] + base_x;
                    let y = s * p[0] + c * p[1] + base_y;
                    (
                        ((x - t.origin[0]) / t.res_m).floor() as i32,
                        ((y - t.origin[1]) / t.res_m).floor() as i32,
                    )
                })
                .collect();
            for dy in 0..=2 * n_y {
                for dx in 0..=2 * n_x {
                    best = best.max(t.fine_sum(&cells, dx, dy));
                }
            }
        }
        assert!(
            (r.response - f64::from(best) / query.len() as f64).abs() < 1e-6,
            "{r:?} {best}"
        );
    }

    #[test]
    fn search_finds_a_pure_translation() {
        let pts: Vec<[f64; 2]> = (0..60)
            .map(|i| {
                let a = i as f64 * 0.1;
                [a.cos() * (2.0 + (3.0 * a).sin()), a.sin() * 2.0]
            })
            .collect();
        let t = LookupTables::new(&pts, 0.05, 0.05, 4, 1 << 20).unwrap();
        let query: Vec<[f64; 2]> = pts.iter().map(|p| [p[0] - 0.3, p[1] + 0.2]).collect();
        let w = Window {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
            half_x_m: 0.5,
            half_y_m: 0.5,
            half_theta_rad: 0.1,
            theta_step_rad: 0.02,
        };
        let r = t.search(&query, &w).unwrap();
        assert!(
            (r.x - 0.3).abs() < 0.051 && (r.y + 0.2).abs() < 0.051,
            "{r:?}"
        );
        assert!(r.theta.abs() < 0.021);
        assert!(r.response > 0.5);
    }
}
