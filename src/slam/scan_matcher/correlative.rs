//! Correlative scan matching (after Olson 2009): the reference points are rasterised into a
//! Gaussian-blurred hit grid (the fine look-up table) and a coarse table whose cell holds the
//! maximum of the fine cells a coarse translation step can reach, an upper bound that lets the
//! exhaustive search over (x, y, θ) skip most fine evaluations without losing the optimum.

/// The two look-up tables over the reference's bounding box (plus a margin).
#[derive(Debug, Clone)]
pub(crate) struct LookupTables {
    origin: [f64; 2],
    res_m: f64,
    cols: usize,
    rows: usize,
    fine: Vec<f32>,
    coarse: Vec<f32>,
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

/// out[k] = max of src[k .. k+step) along one line (`len` values from `start`, `stride` apart),
/// the window cut at the line's end. Van Herk / Gil-Werman: three comparisons per value.
fn forward_window_max(
    src: &[f32],
    out: &mut [f32],
    start: usize,
    stride: usize,
    len: usize,
    step: usize,
) {
    let at = |k: usize| start + k * stride;
    // suffix[k]: max from k to the end of k's block; prefix[k]: max from k's block start to k.
    let mut suffix = vec![0f32; len];
    let mut prefix = vec![0f32; len];
    for b in (0..len).step_by(step) {
        let end = (b + step).min(len);
        let mut m = 0f32;
        for k in b..end {
            m = m.max(src[at(k)]);
            prefix[k] = m;
        }
        let mut m = 0f32;
        for k in (b..end).rev() {
            m = m.max(src[at(k)]);
            suffix[k] = m;
        }
    }
    for k in 0..len {
        let last = (k + step - 1).min(len - 1);
        // In k's own block the window runs to the block's end: the suffix alone.
        out[at(k)] = if last / step == k / step {
            suffix[k]
        } else {
            suffix[k].max(prefix[last])
        };
    }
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
        // coarse(c, r) = max of fine over [c, c+step) × [r, r+step): separable running maxima.
        let mut along_x = vec![0f32; cols * rows];
        for r in 0..rows {
            forward_window_max(&fine, &mut along_x, r * cols, 1, cols, step);
        }
        let mut coarse = vec![0f32; cols * rows];
        for c in 0..cols {
            forward_window_max(&along_x, &mut coarse, c, cols, rows, step);
        }
        Some(Self {
            origin,
            res_m,
            cols,
            rows,
            fine,
            coarse,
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

    /// Upper bound of `fine_sum` over the shifts [dx, dx+step) × [dy, dy+step). A block that
    /// starts left of (or below) the grid but reaches into it is bounded by the first cell.
    #[inline]
    fn coarse_sum(&self, cells: &[(i32, i32)], dx: i32, dy: i32) -> f32 {
        let step = self.step_cells as i32;
        let mut s = 0f32;
        for &(cx, cy) in cells {
            let (c, r) = (cx + dx, cy + dy);
            if c > -step && r > -step && c < self.cols as i32 && r < self.rows as i32 {
                let (c, r) = (c.max(0) as usize, r.max(0) as usize);
                s += self.coarse[r * self.cols + c];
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
            let mut dy = 0;
            while dy <= 2 * n_y {
                let mut dx = 0;
                while dx <= 2 * n_x {
                    let bound = self.coarse_sum(&cells, dx, dy);
                    candidates.push((bound, ti, dx, dy));
                    dx += step;
                }
                dy += step;
            }
            rotated_cells.push(cells);
        }
        candidates.sort_by(|a, b| {
            b.0.total_cmp(&a.0)
                .then(a.1.cmp(&b.1))
                .then(a.2.cmp(&b.2))
                .then(a.3.cmp(&b.3))
        });
        let mut best: Option<(f32, usize, i32, i32)> = None;
        for &(bound, ti, cx0, cy0) in &candidates {
            if best.is_some_and(|b| bound <= b.0) {
                break;
            }
            let cells = &rotated_cells[ti];
            for dy in cy0..(cy0 + step).min(2 * n_y + 1) {
                for dx in cx0..(cx0 + step).min(2 * n_x + 1) {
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
    fn matches_the_direct_maximum_for_every_step_and_stride() {
        let src: Vec<f32> = (0..37).map(|i| ((i * 7919) % 23) as f32).collect();
        for step in 1..9 {
            let mut out = vec![0f32; src.len()];
            forward_window_max(&src, &mut out, 0, 1, src.len(), step);
            for k in 0..src.len() {
                let end = (k + step).min(src.len());
                let direct = src[k..end].iter().copied().fold(0.0, f32::max);
                assert_eq!(out[k], direct, "step {step} at {k}");
            }
        }
        // A column of a 3-wide grid: every third value from 1.
        let mut out = vec![0f32; src.len()];
        forward_window_max(&src, &mut out, 1, 3, 12, 4);
        assert_eq!(
            out[1],
            [1, 4, 7, 10].iter().map(|&i| src[i]).fold(0.0, f32::max)
        );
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
                            assert!(t.coarse[r * t.cols + c] >= t.fine[(r + dr) * t.cols + c + dc]);
                        }
                    }
                }
            }
        }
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
