//! The visible part of the shadow mask. The per-pixel rule of `lighting` (≥ 30 % of the
//! would-be direct light blocked) also marks patches that look exactly like their surroundings,
//! because the surroundings miss the same light for another reason (no window lets the sun
//! there, the lamp is out of range). Each 8-connected patch of the mask is kept only if its mean
//! received irradiance is at most [`VISIBLE_CONTRAST`] of the [`RING_QUANTILE`] quantile over a ring
//! of unshadowed, non-emissive pixels at most [`RING_PX`] pixels from it (Chebyshev distance in
//! the image): a good part of what surrounds a visible shadow is lit. A quantile, not the mean,
//! so that a patch whose ring touches a bright sun patch at one end only is not taken for a
//! shadow along its whole length; not the median, because the object casting a shadow stands
//! next to it and its own unlit faces take up much of the ring.

use super::lighting::VISIBLE_CONTRAST;

/// Width of the ring around a shadow patch that it is compared with, pixels.
pub const RING_PX: usize = 3;
/// Quantile of the ring's irradiance that a visible shadow is compared with.
pub const RING_QUANTILE: f64 = 0.75;

/// Clears the patches of `shadow` (0 / non-zero, row-major `w × h`) that are not visibly darker
/// in `irradiance` (received light per pixel, 0 where nothing is lit: emissive or no surface)
/// than the ring around them.
pub fn keep_visible_shadows(shadow: &mut [u8], irradiance: &[f32], w: usize, h: usize) {
    let n = w * h;
    if n == 0 || shadow.len() != n || irradiance.len() != n {
        return;
    }
    // 8-connected labels by flood fill; sums of irradiance per label.
    let mut label = vec![0u32; n];
    let mut sums: Vec<(f64, f64)> = vec![(0.0, 0.0)];
    let mut stack = Vec::new();
    for start in 0..n {
        if shadow[start] == 0 || label[start] != 0 {
            continue;
        }
        let l = sums.len() as u32;
        let mut s = 0.0;
        let mut count = 0.0;
        label[start] = l;
        stack.push(start);
        while let Some(p) = stack.pop() {
            s += f64::from(irradiance[p]);
            count += 1.0;
            for_neighbours(p, w, h, |q| {
                if shadow[q] != 0 && label[q] == 0 {
                    label[q] = l;
                    stack.push(q);
                }
            });
        }
        sums.push((s, count));
    }
    if sums.len() == 1 {
        return;
    }
    // Ring: breadth-first from every shadow pixel through unshadowed pixels, RING_PX steps;
    // each ring pixel belongs to the patch that reached it first.
    let mut ring: Vec<Vec<f32>> = vec![Vec::new(); sums.len()];
    let mut owner = label.clone();
    let mut frontier: Vec<usize> = (0..n).filter(|&p| label[p] != 0).collect();
    let mut next = Vec::new();
    for _ in 0..RING_PX {
        next.clear();
        for &p in &frontier {
            let l = owner[p];
            for_neighbours(p, w, h, |q| {
                if owner[q] == 0 {
                    owner[q] = l;
                    next.push(q);
                    let e = irradiance[q];
                    if e > 0.0 {
                        ring[l as usize].push(e);
                    }
                }
            });
        }
        std::mem::swap(&mut frontier, &mut next);
    }
    let visible: Vec<bool> = sums
        .iter()
        .zip(ring.iter_mut())
        .map(|(&(s, c), r)| {
            if c == 0.0 || r.is_empty() {
                return false;
            }
            let k = ((r.len() - 1) as f64 * RING_QUANTILE).round() as usize;
            let (_, q, _) = r.select_nth_unstable_by(k, f32::total_cmp);
            s / c <= VISIBLE_CONTRAST * f64::from(*q)
        })
        .collect();
    for (m, &l) in shadow.iter_mut().zip(&label) {
        if l != 0 && !visible[l as usize] {
            *m = 0;
        }
    }
}

/// Calls `f` with each in-image 8-neighbour of pixel `p`, row by row from the top left (plain
/// loops: this runs for every pixel of every patch and its ring).
#[inline]
fn for_neighbours(p: usize, w: usize, h: usize, mut f: impl FnMut(usize)) {
    let (u, v) = (p % w, p / w);
    for y in v.saturating_sub(1)..(v + 2).min(h) {
        for x in u.saturating_sub(1)..(u + 2).min(w) {
            if x != u || y != v {
                f(y * w + x);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 20×10 image, irradiance 1 (ambient only) everywhere except where `lit` says 3.
    fn scene(lit: impl Fn(usize, usize) -> bool) -> Vec<f32> {
        (0..200)
            .map(|p| if lit(p % 20, p / 20) { 3.0 } else { 1.0 })
            .collect()
    }

    fn square(u: usize, v: usize) -> bool {
        (4..8).contains(&u) && (3..7).contains(&v)
    }

    #[test]
    fn a_patch_darker_than_its_lit_ring_stays() {
        // A 4×4 shadow inside a lit area: ambient only against three times that.
        let e = scene(|u, v| !square(u, v));
        let mut m: Vec<u8> = (0..200).map(|p| u8::from(square(p % 20, p / 20))).collect();
        let before = m.clone();
        keep_visible_shadows(&mut m, &e, 20, 10);
        assert_eq!(m, before);
    }

    #[test]
    fn a_patch_as_dark_as_its_ring_goes_and_others_stay() {
        // Left patch: the surroundings are unlit too (invisible). Right patch: lit around it.
        let right = |u: usize, v: usize| (13..17).contains(&u) && (3..7).contains(&v);
        let e = scene(|u, v| u >= 10 && !right(u, v));
        let mut m: Vec<u8> = (0..200)
            .map(|p| u8::from(square(p % 20, p / 20) || right(p % 20, p / 20)))
            .collect();
        keep_visible_shadows(&mut m, &e, 20, 10);
        for (p, &bit) in m.iter().enumerate() {
            let (u, v) = (p % 20, p / 20);
            assert_eq!(bit != 0, right(u, v), "pixel {u},{v}");
        }
    }

    #[test]
    fn a_bright_spot_on_part_of_the_ring_does_not_make_a_patch_visible() {
        // A long unlit band whose ring is unlit except at its right end, which is very bright
        // (a sun patch): the mean of the ring would pass, the quantile does not.
        let band = |u: usize, v: usize| (2..14).contains(&u) && (4..6).contains(&v);
        let e: Vec<f32> = (0..200)
            .map(|p| if (p % 20) >= 15 { 20.0 } else { 1.0 })
            .collect();
        let mut m: Vec<u8> = (0..200).map(|p| u8::from(band(p % 20, p / 20))).collect();
        keep_visible_shadows(&mut m, &e, 20, 10);
        assert!(m.iter().all(|&x| x == 0));
    }

    #[test]
    fn emissive_ring_pixels_do_not_count_and_odd_input_is_ignored() {
        // Only emissive (0) pixels around the patch: no ring to see it against.
        let e: Vec<f32> = (0..200)
            .map(|p| if square(p % 20, p / 20) { 1.0 } else { 0.0 })
            .collect();
        let mut m: Vec<u8> = (0..200).map(|p| u8::from(square(p % 20, p / 20))).collect();
        keep_visible_shadows(&mut m, &e, 20, 10);
        assert!(m.iter().all(|&x| x == 0));
        let mut short = vec![255u8; 3];
        keep_visible_shadows(&mut short, &[1.0; 4], 2, 2);
        assert_eq!(short, vec![255; 3]);
        keep_visible_shadows(&mut [], &[], 0, 0);
    }
}
