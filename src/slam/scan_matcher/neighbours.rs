//! A bucket grid over the reference points for nearest-neighbour look-ups within a fixed radius,
//! and the local line normal of each reference point (for point-to-line residuals).

/// Reference points bucketed into square cells of side `cell_m` (compressed row storage).
#[derive(Debug, Clone)]
pub(crate) struct NeighbourGrid {
    points: Vec<[f64; 2]>,
    normals: Vec<Option<[f64; 2]>>,
    origin: [f64; 2],
    cell_m: f64,
    cols: usize,
    rows: usize,
    start: Vec<u32>,
    order: Vec<u32>,
}

impl NeighbourGrid {
    /// Buckets the points; `cell_m` is also the largest distance `nearest` looks at.
    pub(crate) fn new(points: &[[f64; 2]], cell_m: f64) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if points.is_empty() {
            lo = [0.0; 2];
            hi = [0.0; 2];
        }
        let cols = ((hi[0] - lo[0]) / cell_m).floor() as usize + 1;
        let rows = ((hi[1] - lo[1]) / cell_m).floor() as usize + 1;
        let cell_of = |p: &[f64; 2]| {
            let c = (((p[0] - lo[0]) / cell_m) as usize).min(cols - 1);
            let r = (((p[1] - lo[1]) / cell_m) as usize).min(rows - 1);
            r * cols + c
        };
        let mut count = vec![0u32; cols * rows + 1];
        for p in points {
            count[cell_of(p) + 1] += 1;
        }
        for i in 1..count.len() {
            count[i] += count[i - 1];
        }
        let start = count.clone();
        let mut fill = count;
        let mut order = vec![0u32; points.len()];
        for (i, p) in points.iter().enumerate() {
            let c = cell_of(p);
            order[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        let mut grid = Self {
            points: points.to_vec(),
            normals: Vec::new(),
            origin: lo,
            cell_m,
            cols,
            rows,
            start,
            order,
        };
        grid.normals = (0..points.len()).map(|i| grid.fit_normal(i)).collect();
        grid
    }

    fn for_each_near(&self, q: [f64; 2], mut f: impl FnMut(usize)) {
        let fc = ((q[0] - self.origin[0]) / self.cell_m).floor();
        let fr = ((q[1] - self.origin[1]) / self.cell_m).floor();
        if !(fc.is_finite() && fr.is_finite()) {
            return;
        }
        let (c, r) = (fc as i64, fr as i64);
        for rr in (r - 1).max(0)..=(r + 1).min(self.rows as i64 - 1) {
            for cc in (c - 1).max(0)..=(c + 1).min(self.cols as i64 - 1) {
                let cell = rr as usize * self.cols + cc as usize;
                for &i in &self.order[self.start[cell] as usize..self.start[cell + 1] as usize] {
                    f(i as usize);
                }
            }
        }
    }

    /// The nearest reference point within `cell_m` of `q`: (index, squared distance).
    pub(crate) fn nearest(&self, q: [f64; 2]) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        let r2 = self.cell_m * self.cell_m;
        self.for_each_near(q, |i| {
            let p = self.points[i];
            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
            if d2 <= r2 && best.is_none_or(|(_, b)| d2 < b) {
                best = Some((i, d2));
            }
        });
        best
    }

    pub(crate) fn point(&self, i: usize) -> [f64; 2] {
        self.points[i]
    }

    pub(crate) fn normal(&self, i: usize) -> Option<[f64; 2]> {
        self.normals[i]
    }

    /// Normal of the line through point `i`'s neighbours (PCA), if they are roughly collinear.
    fn fit_normal(&self, i: usize) -> Option<[f64; 2]> {
        let q = self.points[i];
        let r2 = self.cell_m * self.cell_m;
        let (mut n, mut sx, mut sy, mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        self.for_each_near(q, |j| {
            let p = self.points[j];
            let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
            if dx * dx + dy * dy <= r2 {
                n += 1.0;
                sx += dx;
                sy += dy;
                sxx += dx * dx;
                sxy += dx * dy;
                syy += dy * dy;
            }
        });
        if n < 3.0 {
            return None;
        }
        let (mx, my) = (sx / n, sy / n);
        let (a, b, c) = (sxx / n - mx * mx, sxy / n - mx * my, syy / n - my * my);
        // Eigenvalues of [[a, b], [b, c]].
        let half_tr = 0.5 * (a + c);
        let disc = (0.25 * (a - c).powi(2) + b * b).sqrt();
        let (big, small) = (half_tr + disc, half_tr - disc);
        if big <= 1e-12 || small > 0.1 * big {
            return None;
        }
        // Eigenvector of the small eigenvalue.
        let (vx, vy) = if b.abs() > 1e-12 {
            (b, small - a)
        } else if a <= c {
            (1.0, 0.0)
        } else {
            (0.0, 1.0)
        };
        let norm = vx.hypot(vy);
        Some([vx / norm, vy / norm])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_and_normals_on_a_line() {
        let pts: Vec<[f64; 2]> = (0..50).map(|i| [i as f64 * 0.05, 1.0]).collect();
        let g = NeighbourGrid::new(&pts, 0.3);
        let (i, d2) = g.nearest([0.52, 1.1]).unwrap();
        assert_eq!(i, 10);
        assert!((d2 - (0.02f64.powi(2) + 0.01)).abs() < 1e-12);
        assert!(g.nearest([0.5, 2.0]).is_none());
        let n = g.normal(20).unwrap();
        assert!(n[0].abs() < 1e-9 && (n[1].abs() - 1.0).abs() < 1e-9);
    }
}
