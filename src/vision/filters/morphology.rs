//! 3×3 binary morphology on 0/1 masks, windows clipped at the image border.

use super::bands::{Bands, for_each_band_mut};

fn window3(mask: &[u8], width: usize, height: usize, bands: Bands, erode: bool) -> Vec<u8> {
    let pick = |a: u8, b: u8| if erode { a.min(b) } else { a.max(b) };
    let mut horiz = vec![0u8; mask.len()];
    for_each_band_mut(&mut horiz, width, bands, |rows, out| {
        for (v, row_out) in rows.zip(out.chunks_exact_mut(width)) {
            let row = &mask[v * width..(v + 1) * width];
            if width < 2 {
                row_out.copy_from_slice(row);
                continue;
            }
            row_out[0] = pick(row[0], row[1]);
            row_out[width - 1] = pick(row[width - 2], row[width - 1]);
            for (o, w) in row_out[1..width - 1].iter_mut().zip(row.windows(3)) {
                *o = pick(pick(w[0], w[1]), w[2]);
            }
        }
    });
    let mut out = vec![0u8; mask.len()];
    for_each_band_mut(&mut out, width, bands, |rows, out| {
        for (v, row_out) in rows.zip(out.chunks_exact_mut(width)) {
            row_out.copy_from_slice(&horiz[v * width..(v + 1) * width]);
            for nv in [v.wrapping_sub(1), v + 1] {
                if nv < height {
                    let other = &horiz[nv * width..(nv + 1) * width];
                    for (o, &x) in row_out.iter_mut().zip(other) {
                        *o = pick(*o, x);
                    }
                }
            }
        }
    });
    out
}

/// 3×3 dilation.
pub fn dilate3(mask: &[u8], width: usize, height: usize, bands: Bands) -> Vec<u8> {
    window3(mask, width, height, bands, false)
}

/// 3×3 opening (erosion then dilation): removes specks and one-pixel bridges.
pub fn open3(mask: &[u8], width: usize, height: usize, bands: Bands) -> Vec<u8> {
    let eroded = window3(mask, width, height, bands, true);
    window3(&eroded, width, height, bands, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opening_removes_specks_and_keeps_blocks() {
        let (w, h) = (8usize, 6usize);
        let mut m = vec![0u8; w * h];
        for v in 1..4 {
            for u in 1..5 {
                m[v * w + u] = 1;
            }
        }
        m[5 * w + 7] = 1;
        let o = open3(&m, w, h, Bands::SERIAL);
        let mut want = m.clone();
        want[5 * w + 7] = 0;
        assert_eq!(o, want);
        assert_eq!(open3(&m, w, h, Bands::new(3)), o);
    }
}
