//! 8-connected component labelling of a binary mask (§3 step 4, §5): union-find per band in
//! parallel, a serial seam pass, then a raster relabel. The root of every set is its smallest
//! pixel index, so labels do not depend on the band count.

use super::bands::{Bands, band_rows, for_each_band_mut};

/// Component labels: 0 = background, 1..=count in raster order of each component's first pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Labels {
    pub width: usize,
    pub height: usize,
    pub labels: Vec<u32>,
    pub count: usize,
}

const NONE: u32 = u32::MAX;

fn find(parent: &mut [u32], base: usize, mut p: u32) -> u32 {
    loop {
        let q = parent[p as usize - base];
        if q == p {
            return p;
        }
        let g = parent[q as usize - base];
        parent[p as usize - base] = g;
        p = q;
    }
}

fn union(parent: &mut [u32], base: usize, a: u32, b: u32) {
    let (ra, rb) = (find(parent, base, a), find(parent, base, b));
    if ra < rb {
        parent[rb as usize - base] = ra;
    } else if rb < ra {
        parent[ra as usize - base] = rb;
    }
}

/// Labels the non-zero pixels of `mask` (row-major, `width × height`) with 8-connectivity.
pub fn label_8(mask: &[u8], width: usize, height: usize, bands: Bands) -> Labels {
    let n = width * height;
    let mut parent = vec![NONE; n];
    for_each_band_mut(&mut parent, width, bands, |rows, par| {
        let base = rows.start * width;
        for v in rows.clone() {
            for u in 0..width {
                let p = v * width + u;
                if mask[p] == 0 {
                    continue;
                }
                par[p - base] = p as u32;
                let mut link = |q: usize| {
                    if mask[q] != 0 {
                        union(par, base, p as u32, q as u32);
                    }
                };
                if u > 0 {
                    link(p - 1);
                }
                if v > rows.start {
                    let up = p - width;
                    if u > 0 {
                        link(up - 1);
                    }
                    link(up);
                    if u + 1 < width {
                        link(up + 1);
                    }
                }
            }
        }
    });
    for rows in band_rows(height, bands).iter().skip(1) {
        let v = rows.start;
        for u in 0..width {
            let p = v * width + u;
            if mask[p] == 0 {
                continue;
            }
            let up = p - width;
            for q in [up.wrapping_sub(1), up, up + 1] {
                let qu = q.wrapping_sub(up - u);
                if qu < width && mask[q] != 0 {
                    union(&mut parent, 0, p as u32, q as u32);
                }
            }
        }
    }
    let mut labels = vec![0u32; n];
    let mut count = 0u32;
    for p in 0..n {
        if mask[p] == 0 {
            continue;
        }
        let r = find(&mut parent, 0, p as u32) as usize;
        labels[p] = if r == p {
            count += 1;
            count
        } else {
            labels[r]
        };
    }
    Labels {
        width,
        height,
        labels,
        count: count as usize,
    }
}

/// The pixel count of each label (index 0 = background).
pub fn areas(l: &Labels) -> Vec<usize> {
    let mut a = vec![0usize; l.count + 1];
    for &x in &l.labels {
        a[x as usize] += 1;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(rows: &[&str]) -> (Vec<u8>, usize, usize) {
        let w = rows[0].len();
        let m = rows
            .iter()
            .flat_map(|r| r.bytes().map(|b| u8::from(b == b'#')))
            .collect();
        (m, w, rows.len())
    }

    #[test]
    fn eight_connectivity_joins_diagonals() {
        let (m, w, h) = mask(&["#..#", ".#.#", "..#.", "#...", "#..#"]);
        let l = label_8(&m, w, h, Bands::SERIAL);
        assert_eq!(l.count, 3);
        assert_eq!(l.labels[0], 1);
        assert_eq!(l.labels[3], 1, "joined through the diagonal chain");
        assert_eq!(l.labels[12], 2);
        assert_eq!(l.labels[19], 3);
        assert_eq!(areas(&l), vec![12, 5, 2, 1]);
    }

    #[test]
    fn bands_give_the_same_labels() {
        let (w, h) = (37usize, 41usize);
        let m: Vec<u8> = (0..w * h)
            .map(|i| u8::from((i * 7919 + i / w * 31) % 5 < 2))
            .collect();
        let serial = label_8(&m, w, h, Bands::SERIAL);
        for b in [2, 3, 4, 8, 41] {
            assert_eq!(label_8(&m, w, h, Bands::new(b)), serial, "{b} bands");
        }
    }
}
