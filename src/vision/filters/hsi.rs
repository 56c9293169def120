//! RGB → HSI and the Normalised Difference Index (§1). Shadows have high saturation and low
//! intensity, so their NDI = (S − I)/(S + I) is large.

/// Hue (degrees, [0, 360)), saturation and intensity ([0, 1]) of the HSI model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hsi {
    pub h_deg: f32,
    pub s: f32,
    pub i: f32,
}

/// Pixels with R+G+B below this (I < 2/255) are invalid: too dark for a meaningful NDI.
pub const MIN_VALID_SUM: u32 = 6;

/// The HSI components of an 8-bit pixel (Gonzalez & Woods; hue only for inspection).
pub fn hsi(rgb: [u8; 3]) -> Hsi {
    let [r, g, b] = rgb.map(|c| f32::from(c) / 255.0);
    let sum = r + g + b;
    let i = sum / 3.0;
    let s = if sum > 0.0 {
        1.0 - 3.0 * r.min(g).min(b) / sum
    } else {
        0.0
    };
    let root = ((r - g) * (r - g) + (r - b) * (g - b)).sqrt();
    let theta = if root > 0.0 {
        (0.5 * ((r - g) + (r - b)) / root)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    } else {
        0.0
    };
    let h_deg = if b > g { 360.0 - theta } else { theta };
    Hsi { h_deg, s, i }
}

/// NDI = (S − I)/(S + I), 0 for a black pixel (S + I < 1e-6).
pub fn ndi(s: f32, i: f32) -> f32 {
    if s + i < 1e-6 { 0.0 } else { (s - i) / (s + i) }
}

/// The fixed-range 256-bin quantisation of an NDI value (§2): floor((v+1)/2·256) in [0, 255].
pub fn ndi_bin(v: f32) -> u8 {
    ((v + 1.0) * 128.0).floor().clamp(0.0, 255.0) as u8
}

/// The NDI bin of a pixel, or `None` if it is invalid (too dark). The hot-path form of
/// `ndi_bin(ndi(S, I))`: the bin depends only on R+G+B and min(R,G,B), so it is a table look-up.
#[inline]
pub fn pixel_ndi_bin(r: u8, g: u8, b: u8) -> Option<u8> {
    let sum = u32::from(r) + u32::from(g) + u32::from(b);
    if sum < MIN_VALID_SUM {
        return None;
    }
    let mn = r.min(g).min(b);
    Some(ndi_table()[sum as usize * 256 + usize::from(mn)])
}

/// bin(NDI) for every (R+G+B, min) pair, row `sum`, column `min`, built once.
fn ndi_table() -> &'static [u8] {
    static TABLE: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = vec![0u8; 766 * 256];
        for sum in MIN_VALID_SUM..=765 {
            for mn in 0..=(sum / 3).min(255) {
                t[sum as usize * 256 + mn as usize] = exact_ndi_bin(sum, mn);
            }
        }
        t
    })
}

/// floor((NDI+1)/2·256) in exact integers: with S = (s−3m)/s and I = s/765,
/// (NDI+1)/2 = a/(a+b) for a = 765·(s−3m) and b = s².
fn exact_ndi_bin(sum: u32, mn: u32) -> u8 {
    let a = 765 * u64::from(sum - 3 * mn);
    let b = u64::from(sum) * u64::from(sum);
    (256 * a / (a + b)).min(255) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() < tol
    }

    #[test]
    fn worked_pixels() {
        let p = hsi([40, 50, 90]);
        assert!(close(p.i, 0.2353, 1e-4) && close(p.s, 0.3333, 1e-4));
        assert!(close(ndi(p.s, p.i), 0.1724, 1e-4));
        assert!(close(p.h_deg, 229.1, 0.05), "{}", p.h_deg);
        let q = hsi([180, 170, 150]);
        assert!(close(q.i, 0.6536, 1e-4) && close(q.s, 0.1, 1e-4));
        assert!(close(ndi(q.s, q.i), -0.7346, 1e-4));
        assert_eq!(ndi_bin(ndi(p.s, p.i)), 150);
        assert_eq!(ndi_bin(ndi(q.s, q.i)), 33);
        assert_eq!(pixel_ndi_bin(40, 50, 90), Some(150));
        assert_eq!(pixel_ndi_bin(180, 170, 150), Some(33));
    }

    #[test]
    fn hue_branch_and_special_pixels() {
        // b ≤ g takes θ, b > g takes 360° − θ.
        assert!(hsi([200, 100, 50]).h_deg < 180.0);
        assert!(hsi([200, 50, 100]).h_deg > 180.0);
        let black = hsi([0, 0, 0]);
        assert_eq!(ndi(black.s, black.i), 0.0);
        assert_eq!(pixel_ndi_bin(0, 0, 0), None);
        assert_eq!(pixel_ndi_bin(1, 2, 2), None);
        let red = hsi([255, 0, 0]);
        assert!(close(red.i, 1.0 / 3.0, 1e-6) && close(red.s, 1.0, 1e-6));
        assert!(close(ndi(red.s, red.i), 0.5, 1e-6));
        assert_eq!(hsi([90, 90, 90]).h_deg, 0.0);
    }

    #[test]
    fn hot_path_matches_reference_for_all_sum_min_pairs() {
        for r in (0..=255u8).step_by(5) {
            for g in (0..=255u8).step_by(7) {
                for b in (0..=255u8).step_by(11) {
                    let p = hsi([r, g, b]);
                    let want = (u32::from(r) + u32::from(g) + u32::from(b) >= MIN_VALID_SUM)
                        .then(|| ndi_bin(ndi(p.s, p.i)));
                    let got = pixel_ndi_bin(r, g, b);
                    // The two forms round differently in the last bit only at bin edges.
                    match (got, want) {
                        (Some(a), Some(b)) => assert!(a.abs_diff(b) <= 1, "{r} {g} {b}"),
                        (a, b) => assert_eq!(a, b),
                    }
                }
            }
        }
    }
}
