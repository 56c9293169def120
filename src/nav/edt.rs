//! Exact squared Euclidean distance transform on a grid (Felzenszwalb & Huttenlocher 2012),
//! used to inflate obstacles by the robot radius.

/// "No obstacle" as a finite value: large enough to exceed any distance on a map of
/// [`crate::slam::OccupancyMap`]'s size, small enough to keep the parabola arithmetic exact.
const FAR: f64 = 1e12;

/// Squared distance, in cells², from each cell's centre to the nearest cell where `is_source`
/// is true (row-major, `width` columns). With no source at all, every value is at least `FAR`.
pub fn squared_distance(width: usize, height: usize, is_source: &[bool]) -> Vec<f64> {
    let mut d: Vec<f64> = is_source
        .iter()
        .map(|&s| if s { 0.0 } else { FAR })
        .collect();
    let n = width.max(height);
    let mut scratch = Scratch::new(n);
    let mut line = vec![0.0; n];
    let mut out = vec![0.0; n];
    for x in 0..width {
        for y in 0..height {
            line[y] = d[y * width + x];
        }
        scratch.transform(&line[..height], &mut out[..height]);
        for y in 0..height {
            d[y * width + x] = out[y];
        }
    }
    for y in 0..height {
        let row = &mut d[y * width..(y + 1) * width];
        line[..width].copy_from_slice(row);
        scratch.transform(&line[..width], &mut out[..width]);
        row.copy_from_slice(&out[..width]);
    }
    d
}

/// Buffers for the 1-D lower envelope of parabolas.
struct Scratch {
    v: Vec<usize>,
    z: Vec<f64>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Self {
            v: vec![0; n],
            z: vec![0.0; n + 1],
        }
    }

    /// out[q] = min_p (q − p)² + f[p].
    fn transform(&mut self, f: &[f64], out: &mut [f64]) {
        let n = f.len();
        if n == 0 {
            return;
        }
        let (v, z) = (&mut self.v, &mut self.z);
        let mut k = 0;
        v[0] = 0;
        z[0] = f64::NEG_INFINITY;
        z[1] = f64::INFINITY;
        for q in 1..n {
            let qf = q as f64;
            loop {
                let p = v[k];
                let pf = p as f64;
                let s = ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf));
                if s <= z[k] {
                    // z[0] is −∞ and s is finite, so k > 0 here.
                    k -= 1;
                } else {
                    k += 1;
                    v[k] = q;
                    z[k] = s;
                    z[k + 1] = f64::INFINITY;
                    break;
                }
            }
        }
        k = 0;
        for (q, o) in out.iter_mut().enumerate() {
            let qf = q as f64;
            while z[k + 1] < qf {
                k += 1;
            }
            let p = v[k] as f64;
            *o = (qf - p) * (qf - p) + f[v[k]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(width: usize, height: usize, src: &[bool]) -> Vec<f64> {
        (0..width * height)
            .map(|i| {
                let (x, y) = ((i % width) as f64, (i / width) as f64);
                src.iter()
                    .enumerate()
                    .filter(|(_, s)| **s)
                    .map(|(j, _)| {
                        let (sx, sy) = ((j % width) as f64, (j / width) as f64);
                        (x - sx).powi(2) + (y - sy).powi(2)
                    })
                    .fold(FAR, f64::min)
            })
            .collect()
    }

    #[test]
    fn single_source_gives_squared_distances() {
        let mut src = vec![false; 5 * 4];
        src[2 * 5 + 1] = true;
        let d = squared_distance(5, 4, &src);
        assert_eq!(d[2 * 5 + 1], 0.0);
        assert_eq!(d[0], 1.0 + 4.0);
        assert_eq!(d[3 * 5 + 4], 9.0 + 1.0);
    }

    #[test]
    fn no_source_stays_far() {
        let d = squared_distance(3, 3, &[false; 9]);
        assert!(d.iter().all(|&v| v >= FAR));
    }

    proptest! {
        #[test]
        fn matches_brute_force(w in 1usize..12, h in 1usize..12, bits in proptest::collection::vec(proptest::bool::weighted(0.15), 144)) {
            let src = &bits[..w * h];
            let d = squared_distance(w, h, src);
            let b = brute(w, h, src);
            for (a, e) in d.iter().zip(&b) {
                if *e < FAR {
                    prop_assert_eq!(a, e);
                } else {
                    prop_assert!(*a >= FAR);
                }
            }
        }
    }
}
