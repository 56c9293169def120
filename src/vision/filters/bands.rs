//! Shared-memory band parallelism (§5): a frame is cut into horizontal bands of rows that rayon
//! processes in parallel. Every operator built on these helpers either writes only its own
//! band or returns a per-band partial result merged exactly, so any band count gives the same
//! bits as the serial run.

use std::ops::Range;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How many horizontal bands to cut a frame into; 1 runs serially in the calling thread.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Bands(usize);

impl Bands {
    /// The serial path: one band, no rayon.
    pub const SERIAL: Bands = Bands(1);

    /// `n` bands (0 is treated as 1).
    pub fn new(n: usize) -> Self {
        Bands(n.max(1))
    }

    /// §5 default: two bands per worker thread of the current rayon pool.
    pub fn per_thread() -> Self {
        Bands(2 * rayon::current_num_threads())
    }

    pub fn count(self) -> usize {
        self.0
    }
}

impl Default for Bands {
    fn default() -> Self {
        Bands::per_thread()
    }
}

/// The row ranges of `bands` near-equal bands over `height` rows (no empty band).
pub fn band_rows(height: usize, bands: Bands) -> Vec<Range<usize>> {
    let n = bands.count().min(height.max(1));
    (0..n)
        .map(|b| b * height / n..(b + 1) * height / n)
        .filter(|r| !r.is_empty())
        .collect()
}

/// Runs `f` on each band's row range and returns the results in band order.
pub fn map_bands<T, F>(height: usize, bands: Bands, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(Range<usize>) -> T + Sync,
{
    let ranges = band_rows(height, bands);
    if ranges.len() <= 1 {
        ranges.into_iter().map(f).collect()
    } else {
        ranges.into_par_iter().map(&f).collect()
    }
}

/// Runs `f(rows, out)` on each band, where `out` is that band's part of a row-major buffer with
/// `row_len` elements per row; bands write disjoint slices, so there are no races.
pub fn for_each_band_mut<T, F>(data: &mut [T], row_len: usize, bands: Bands, f: F)
where
    T: Send,
    F: Fn(Range<usize>, &mut [T]) + Sync,
{
    let height = data.len().checked_div(row_len).unwrap_or(0);
    let ranges = band_rows(height, bands);
    let mut parts = Vec::with_capacity(ranges.len());
    let mut rest = data;
    for r in ranges {
        let (head, tail) = rest.split_at_mut(r.len() * row_len);
        parts.push((r, head));
        rest = tail;
    }
    if parts.len() <= 1 {
        parts.into_iter().for_each(|(r, s)| f(r, s));
    } else {
        parts.into_par_iter().for_each(|(r, s)| f(r, s));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_cover_all_rows_once() {
        for h in [0usize, 1, 5, 480] {
            for b in [1usize, 2, 3, 4, 7, 600] {
                let r = band_rows(h, Bands::new(b));
                let total: usize = r.iter().map(|r| r.len()).sum();
                assert_eq!(total, h);
                for w in r.windows(2) {
                    assert_eq!(w[0].end, w[1].start);
                }
            }
        }
    }

    #[test]
    fn band_writes_match_serial() {
        let mut a = vec![0u32; 7 * 13];
        let mut b = a.clone();
        let fill = |rows: Range<usize>, out: &mut [u32]| {
            for (i, v) in out.iter_mut().enumerate() {
                *v = (rows.start * 7 + i) as u32;
            }
        };
        for_each_band_mut(&mut a, 7, Bands::SERIAL, fill);
        for_each_band_mut(&mut b, 7, Bands::new(5), fill);
        assert_eq!(a, b);
        assert_eq!(a[90], 90);
    }
}
