//! ORB-style features (§7.1): FAST-9 corners on an image pyramid, ranked by the Harris response
//! and spread over a grid, oriented by the intensity centroid, described by 256-bit rotated
//! BRIEF; and brute-force Hamming matching with the ratio and mutual checks (§7.3).

use std::sync::OnceLock;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::sensors::RgbImage;

/// Detector and matcher parameters (§7 defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FeatureConfig {
    /// Features kept per image.
    pub max_features: usize,
    /// FAST intensity threshold.
    pub fast_threshold: u8,
    /// Pyramid levels (1 = full resolution only).
    pub levels: usize,
    /// Size ratio between pyramid levels.
    pub scale_factor: f64,
    /// Grid cells (columns × rows) the kept features are spread over.
    pub grid_cols: usize,
    pub grid_rows: usize,
    /// Lowe ratio: the best match must be closer than this × the second best.
    pub ratio: f64,
    /// Largest Hamming distance of a match.
    pub max_hamming: u32,
}

impl Default for FeatureConfig {
    fn default() -> Self {
        Self {
            max_features: 1000,
            fast_threshold: 20,
            levels: 4,
            scale_factor: 1.2,
            grid_cols: 8,
            grid_rows: 6,
            ratio: 0.8,
            max_hamming: 64,
        }
    }
}

/// A 256-bit binary descriptor.
pub type Descriptor = [u64; 4];

/// A detected corner, in full-resolution pixel coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keypoint {
    pub x: f32,
    pub y: f32,
    pub level: u8,
    /// Orientation (intensity centroid), radians.
    pub angle: f32,
    /// Harris response at its level.
    pub response: f32,
}

/// A keypoint with its descriptor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feature {
    pub keypoint: Keypoint,
    pub descriptor: Descriptor,
}

/// An 8-bit single-channel image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct GreyImage {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

impl GreyImage {
    /// Luma Y = 0.299 R + 0.587 G + 0.114 B, rounded.
    pub fn from_rgb(rgb: &RgbImage) -> Self {
        let data = rgb
            .pixels()
            .map(|p| {
                let [r, g, b] = p.0.map(f32::from);
                (0.299 * r + 0.587 * g + 0.114 * b)
                    .round()
                    .clamp(0.0, 255.0) as u8
            })
            .collect();
        Self {
            width: rgb.width() as usize,
            height: rgb.height() as usize,
            data,
        }
    }

    fn at(&self, x: usize, y: usize) -> u8 {
        self.data[y * self.width + x]
    }

    /// Bilinear resize to `width × height` (pixel centres aligned).
    fn resized(&self, width: usize, height: usize) -> Self {
        let sx = self.width as f32 / width as f32;
        let sy = self.height as f32 / height as f32;
        let mut data = Vec::with_capacity(width * height);
        for y in 0..height {
            let fy = ((y as f32 + 0.5) * sy - 0.5).clamp(0.0, (self.height - 1) as f32);
            let y0 = fy.floor() as usize;
            let y1 = (y0 + 1).min(self.height - 1);
            let wy = fy - y0 as f32;
            for x in 0..width {
                let fx = ((x as f32 + 0.5) * sx - 0.5).clamp(0.0, (self.width - 1) as f32);
                let x0 = fx.floor() as usize;
                let x1 = (x0 + 1).min(self.width - 1);
                let wx = fx - x0 as f32;
                let top = f32::from(self.at(x0, y0)) * (1.0 - wx) + f32::from(self.at(x1, y0)) * wx;
                let bottom =
                    f32::from(self.at(x0, y1)) * (1.0 - wx) + f32::from(self.at(x1, y1)) * wx;
                data.push((top * (1.0 - wy) + bottom * wy + 0.5) as u8);
            }
        }
        Self {
            width,
            height,
            data,
        }
    }

    /// Separable [1 4 6 4 1]/16 blur (BRIEF compares smoothed pixels), edges clamped.
    fn smoothed(&self) -> Self {
        const K: [u32; 5] = [1, 4, 6, 4, 1];
        let (w, h) = (self.width, self.height);
        let clamped = |i: usize, d: usize, n: usize| (i + d).saturating_sub(2).min(n - 1);
        let mut rows = vec![0u32; w * h];
        for (src, dst) in self.data.chunks_exact(w).zip(rows.chunks_exact_mut(w)) {
            for (x, out) in dst.iter_mut().enumerate() {
                *out = if x >= 2 && x + 2 < w {
                    let p = &src[x - 2..x + 3];
                    (0..5).map(|d| K[d] * u32::from(p[d])).sum()
                } else {
                    (0..5)
                        .map(|d| K[d] * u32::from(src[clamped(x, d, w)]))
                        .sum()
                };
            }
        }
        let mut data = vec![0u8; w * h];
        for (y, out) in data.chunks_exact_mut(w).enumerate() {
            let taps: [&[u32]; 5] = std::array::from_fn(|d| {
                let r = clamped(y, d, h);
                &rows[r * w..(r + 1) * w]
            });
            for (x, o) in out.iter_mut().enumerate() {
                let s: u32 = (0..5).map(|d| K[d] * taps[d][x]).sum();
                *o = ((s + 128) / 256) as u8;
            }
        }
        Self {
            width: w,
            height: h,
            data,
        }
    }
}

/// The 16 pixels of the radius-3 Bresenham circle, clockwise from the top.
const CIRCLE: [(i32, i32); 16] = [
    (0, -3),
    (1, -3),
    (2, -2),
    (3, -1),
    (3, 0),
    (3, 1),
    (2, 2),
    (1, 3),
    (0, 3),
    (-1, 3),
    (-2, 2),
    (-3, 1),
    (-3, 0),
    (-3, -1),
    (-2, -2),
    (-1, -3),
];

/// Radius of the orientation patch; descriptor tests stay within it after rotation.
const PATCH_RADIUS: i32 = 15;
/// Pixels kept clear of the border: the patch plus the Harris window.
const BORDER: usize = PATCH_RADIUS as usize + 1;
/// Radius of the disc the BRIEF test points are drawn from.
const BRIEF_RADIUS: f64 = 13.0;

/// Whether a 16-bit circle mask holds 9 contiguous set bits (wrapping round).
fn has_arc9(mask: u32) -> bool {
    let m = mask | (mask << 16);
    (1..9).fold(m, |run, k| run & (m >> k)) != 0
}

/// FAST-9 score at (x, y): the sum of how far the circle exceeds the threshold on its brighter or
/// darker side, when at least 9 contiguous circle pixels are brighter (or darker) than the
/// centre by more than `t`; 0 otherwise.
fn fast_score(img: &GreyImage, x: usize, y: usize, t: u8) -> u32 {
    let c = i32::from(img.at(x, y));
    let t = i32::from(t);
    let px = |k: usize| {
        let (dx, dy) = CIRCLE[k];
        i32::from(img.at((x as i32 + dx) as usize, (y as i32 + dy) as usize))
    };
    // Quick rejections: 9 contiguous pixels hold pixel 0 or pixel 8, and at least 2 of the four
    // compass points.
    let out = |v: i32| v > c + t || v < c - t;
    let (top, bottom) = (px(0), px(8));
    if !out(top) && !out(bottom) {
        return 0;
    }
    let compass = [top, px(4), bottom, px(12)];
    let bright = compass.iter().filter(|&&v| v > c + t).count();
    let dark = compass.iter().filter(|&&v| v < c - t).count();
    if bright < 2 && dark < 2 {
        return 0;
    }
    let ring: [i32; 16] = std::array::from_fn(px);
    let (mut above, mut below) = (0u32, 0u32);
    for (k, &v) in ring.iter().enumerate() {
        above |= u32::from(v > c + t) << k;
        below |= u32::from(v < c - t) << k;
    }
    let mut score = 0;
    if has_arc9(above) {
        score = ring.iter().map(|&v| (v - c - t).max(0) as u32).sum();
    }
    if has_arc9(below) {
        score = score.max(ring.iter().map(|&v| (c - t - v).max(0) as u32).sum());
    }
    score
}

/// Harris response (k = 0.04) of a 7×7 window of central-difference gradients around (x, y).
fn harris(img: &GreyImage, x: usize, y: usize) -> f32 {
    let (mut sxx, mut syy, mut sxy) = (0.0f32, 0.0f32, 0.0f32);
    for v in y - 3..=y + 3 {
        for u in x - 3..=x + 3 {
            let gx = f32::from(img.at(u + 1, v)) - f32::from(img.at(u - 1, v));
            let gy = f32::from(img.at(u, v + 1)) - f32::from(img.at(u, v - 1));
            sxx += gx * gx;
            syy += gy * gy;
            sxy += gx * gy;
        }
    }
    let scale = 1.0 / (49.0 * 255.0 * 255.0);
    let (sxx, syy, sxy) = (sxx * scale, syy * scale, sxy * scale);
    sxx * syy - sxy * sxy - 0.04 * (sxx + syy) * (sxx + syy)
}

/// Orientation of the patch at (x, y) by its intensity centroid.
fn centroid_angle(img: &GreyImage, x: usize, y: usize) -> f32 {
    let (mut m10, mut m01) = (0i64, 0i64);
    let r2 = PATCH_RADIUS * PATCH_RADIUS;
    for dy in -PATCH_RADIUS..=PATCH_RADIUS {
        for dx in -PATCH_RADIUS..=PATCH_RADIUS {
            if dx * dx + dy * dy > r2 {
                continue;
            }
            let v = i64::from(img.at((x as i32 + dx) as usize, (y as i32 + dy) as usize));
            m10 += i64::from(dx) * v;
            m01 += i64::from(dy) * v;
        }
    }
    (m01 as f32).atan2(m10 as f32)
}

/// The 256 point pairs of the BRIEF tests, from a fixed seed, uniform in a disc.
fn brief_pattern() -> [[(f32, f32); 2]; 256] {
    let mut rng = ChaCha8Rng::seed_from_u64(0x0b1e_f256);
    let mut point = || loop {
        let (x, y) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        if x * x + y * y <= 1.0 {
            return ((x * BRIEF_RADIUS) as f32, (y * BRIEF_RADIUS) as f32);
        }
    };
    std::array::from_fn(|_| [point(), point()])
}

/// Orientation bins of the rotated BRIEF pattern (12° each, as ORB does).
const ANGLE_BINS: usize = 30;

/// The 256 test pairs of one orientation, as whole-pixel offsets.
type PixelPattern = [[(i8, i8); 2]; 256];

/// The BRIEF pattern rotated to each orientation bin.
fn rotated_patterns() -> &'static [PixelPattern; ANGLE_BINS] {
    static ROTATED: OnceLock<Box<[PixelPattern; ANGLE_BINS]>> = OnceLock::new();
    ROTATED.get_or_init(|| {
        let pattern = brief_pattern();
        Box::new(std::array::from_fn(|bin| {
            let angle = bin as f32 * std::f32::consts::TAU / ANGLE_BINS as f32;
            let (s, c) = angle.sin_cos();
            pattern.map(|pair| {
                pair.map(|(px, py)| {
                    (
                        (c * px - s * py).round() as i8,
                        (s * px + c * py).round() as i8,
                    )
                })
            })
        }))
    })
}

/// Rotated BRIEF of the smoothed patch at (x, y) with orientation `angle`.
fn describe(smooth: &GreyImage, x: usize, y: usize, angle: f32) -> Descriptor {
    let turns = angle.rem_euclid(std::f32::consts::TAU) / std::f32::consts::TAU;
    let bin = ((turns * ANGLE_BINS as f32).round() as usize) % ANGLE_BINS;
    let w = smooth.width as isize;
    let centre = (y * smooth.width + x) as isize;
    let sample =
        |(dx, dy): (i8, i8)| smooth.data[(centre + isize::from(dy) * w + isize::from(dx)) as usize];
    let mut d = [0u64; 4];
    for (i, [a, b]) in rotated_patterns()[bin].iter().enumerate() {
        if sample(*a) < sample(*b) {
            d[i / 64] |= 1 << (i % 64);
        }
    }
    d
}

/// A corner candidate at one pyramid level.
struct Candidate {
    level: usize,
    x: usize,
    y: usize,
    response: f32,
}

/// FAST corners of one level after 3×3 non-maximum suppression on the FAST score, at most
/// about `keep` of them (the highest FAST scores), each with its Harris response.
fn corners(img: &GreyImage, level: usize, t: u8, keep: usize) -> Vec<Candidate> {
    let (w, h) = (img.width, img.height);
    if w <= 2 * BORDER || h <= 2 * BORDER {
        return Vec::new();
    }
    let mut score = vec![0u32; w * h];
    for y in BORDER..h - BORDER {
        for x in BORDER..w - BORDER {
            score[y * w + x] = fast_score(img, x, y, t);
        }
    }
    // The Harris response is the costly part: only the strongest corners need it.
    let floor = {
        let mut nonzero: Vec<u32> = score.iter().copied().filter(|&s| s > 0).collect();
        if nonzero.len() > keep {
            let k = nonzero.len() - keep;
            *nonzero.select_nth_unstable(k).1
        } else {
            1
        }
    };
    let mut out = Vec::new();
    for y in BORDER..h - BORDER {
        for x in BORDER..w - BORDER {
            let s = score[y * w + x];
            if s < floor {
                continue;
            }
            // Ties go to the first pixel in raster order, so a plateau keeps one corner.
            let beaten = (-1i32..=1).any(|dy| {
                (-1i32..=1).any(|dx| {
                    let i = (y as i32 + dy) as usize * w + (x as i32 + dx) as usize;
                    let before = dy < 0 || (dy == 0 && dx < 0);
                    (dx, dy) != (0, 0) && (score[i] > s || (score[i] == s && before))
                })
            });
            if !beaten {
                out.push(Candidate {
                    level,
                    x,
                    y,
                    response: harris(img, x, y),
                });
            }
        }
    }
    out
}

/// Detects and describes up to `max_features` ORB-style features of `grey`.
pub fn detect(grey: &GreyImage, cfg: &FeatureConfig) -> Vec<Feature> {
    let mut pyramid = vec![grey.clone()];
    for l in 1..cfg.levels.max(1) {
        let f = cfg.scale_factor.powi(l as i32);
        let (w, h) = (
            (grey.width as f64 / f).round() as usize,
            (grey.height as f64 / f).round() as usize,
        );
        if w <= 2 * BORDER || h <= 2 * BORDER {
            break;
        }
        pyramid.push(grey.resized(w, h));
    }
    let mut candidates: Vec<Candidate> = pyramid
        .iter()
        .enumerate()
        .flat_map(|(l, img)| corners(img, l, cfg.fast_threshold, 4 * cfg.max_features))
        .collect();
    // Strongest first; position breaks ties so the order never depends on the sort.
    candidates.sort_by(|a, b| {
        b.response
            .total_cmp(&a.response)
            .then((a.level, a.y, a.x).cmp(&(b.level, b.y, b.x)))
    });
    let chosen = spread(&candidates, grey, cfg);
    let smooth: Vec<GreyImage> = pyramid.iter().map(GreyImage::smoothed).collect();
    chosen
        .into_iter()
        .map(|k| {
            let c = &candidates[k];
            let f = cfg.scale_factor.powi(c.level as i32) as f32;
            let angle = centroid_angle(&pyramid[c.level], c.x, c.y);
            Feature {
                keypoint: Keypoint {
                    x: (c.x as f32 + 0.5) * f - 0.5,
                    y: (c.y as f32 + 0.5) * f - 0.5,
                    level: c.level as u8,
                    angle,
                    response: c.response,
                },
                descriptor: describe(&smooth[c.level], c.x, c.y, angle),
            }
        })
        .collect()
}

/// Indices of the candidates to keep (sorted strongest first): the best of each grid cell up to
/// an even share, then the strongest of the rest.
fn spread(sorted: &[Candidate], grey: &GreyImage, cfg: &FeatureConfig) -> Vec<usize> {
    let (cols, rows) = (cfg.grid_cols.max(1), cfg.grid_rows.max(1));
    let share = cfg.max_features.div_ceil(cols * rows);
    let mut per_cell = vec![0usize; cols * rows];
    let mut taken = vec![false; sorted.len()];
    let mut kept = Vec::new();
    for (i, c) in sorted.iter().enumerate() {
        if kept.len() == cfg.max_features {
            break;
        }
        let f = cfg.scale_factor.powi(c.level as i32);
        let col = ((c.x as f64 * f) as usize * cols / grey.width).min(cols - 1);
        let row = ((c.y as f64 * f) as usize * rows / grey.height).min(rows - 1);
        let cell = row * cols + col;
        if per_cell[cell] < share {
            per_cell[cell] += 1;
            taken[i] = true;
            kept.push(i);
        }
    }
    for (i, t) in taken.iter().enumerate() {
        if kept.len() >= cfg.max_features {
            break;
        }
        if !t {
            kept.push(i);
        }
    }
    kept.sort_unstable();
    kept
}

/// Number of differing bits.
pub fn hamming(a: &Descriptor, b: &Descriptor) -> u32 {
    a.iter().zip(b).map(|(x, y)| (x ^ y).count_ones()).sum()
}

/// Best and second-best Hamming distance from `d` into `set`, with the best's index.
fn nearest(d: &Descriptor, set: &[Descriptor]) -> Option<(usize, u32, u32)> {
    let mut best: Option<(usize, u32)> = None;
    let mut second = u32::MAX;
    for (j, e) in set.iter().enumerate() {
        let h = hamming(d, e);
        match best {
            Some((_, b)) if h >= b => second = second.min(h),
            _ => {
                if let Some((_, b)) = best {
                    second = b;
                }
                best = Some((j, h));
            }
        }
    }
    best.map(|(j, b)| (j, b, second))
}

/// Matches `a` against `b`: pairs (i, j) that are each other's nearest, within `max_hamming`,
/// and pass the ratio test in the `a → b` direction.
pub fn match_descriptors(
    a: &[Descriptor],
    b: &[Descriptor],
    cfg: &FeatureConfig,
) -> Vec<(usize, usize)> {
    let back: Vec<Option<usize>> = b.iter().map(|d| nearest(d, a).map(|n| n.0)).collect();
    a.iter()
        .enumerate()
        .filter_map(|(i, d)| {
            let (j, best, second) = nearest(d, b)?;
            let distinct = second == u32::MAX || f64::from(best) < cfg.ratio * f64::from(second);
            (best <= cfg.max_hamming && distinct && back[j] == Some(i)).then_some((i, j))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic textured test image: blobs of random grey on a smooth gradient.
    fn textured(width: usize, height: usize, seed: u64) -> GreyImage {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut data: Vec<u8> = (0..width * height)
            .map(|i| (60 + (i % width) * 60 / width) as u8)
            .collect();
        for _ in 0..(width * height / 150) {
            let (cx, cy) = (rng.random_range(0..width), rng.random_range(0..height));
            let (rw, rh) = (rng.random_range(2..7), rng.random_range(2..7));
            let v: u8 = rng.random_range(0..=255);
            for y in cy.saturating_sub(rh)..(cy + rh).min(height) {
                for x in cx.saturating_sub(rw)..(cx + rw).min(width) {
                    data[y * width + x] = v;
                }
            }
        }
        GreyImage {
            width,
            height,
            data,
        }
    }

    /// `img` moved by (dx, dy) whole pixels (new border pixels copy the edge).
    fn shifted(img: &GreyImage, dx: i32, dy: i32) -> GreyImage {
        let (w, h) = (img.width as i32, img.height as i32);
        let data = (0..h)
            .flat_map(|y| (0..w).map(move |x| ((x - dx).clamp(0, w - 1), (y - dy).clamp(0, h - 1))))
            .map(|(x, y)| img.at(x as usize, y as usize))
            .collect();
        GreyImage {
            width: img.width,
            height: img.height,
            data,
        }
    }

    #[test]
    fn a_bright_dot_is_a_fast_corner_and_a_straight_edge_is_not() {
        let mut img = GreyImage {
            width: 9,
            height: 9,
            data: vec![50; 81],
        };
        img.data[4 * 9 + 4] = 200;
        assert!(fast_score(&img, 4, 4, 20) > 0);
        // A vertical edge: left half dark, right half bright. Only 7 circle pixels are on
        // either side, fewer than 9.
        let edge = GreyImage {
            width: 9,
            height: 9,
            data: (0..81).map(|i| if i % 9 > 4 { 200 } else { 50 }).collect(),
        };
        assert_eq!(fast_score(&edge, 4, 4, 20), 0);
        assert_eq!(fast_score(&edge, 5, 4, 20), 0);
        let flat = GreyImage {
            width: 9,
            height: 9,
            data: vec![120; 81],
        };
        assert_eq!(fast_score(&flat, 4, 4, 20), 0);
    }

    #[test]
    fn the_centroid_points_toward_the_bright_side() {
        let n = 2 * BORDER + 1;
        let img = GreyImage {
            width: n,
            height: n,
            data: (0..n * n)
                .map(|i| if i / n > n / 2 { 220 } else { 20 })
                .collect(),
        };
        // Bright below (image y grows downward): the angle is +90°.
        let a = centroid_angle(&img, n / 2, n / 2);
        assert!((a - std::f32::consts::FRAC_PI_2).abs() < 1e-3, "{a}");
    }

    #[test]
    fn the_hamming_distance_counts_differing_bits() {
        assert_eq!(hamming(&[0; 4], &[0; 4]), 0);
        assert_eq!(hamming(&[0b1011, 0, 0, 1 << 63], &[0, 0, 0, 0]), 4);
        assert_eq!(hamming(&[u64::MAX; 4], &[0; 4]), 256);
    }

    #[test]
    fn detection_is_spread_bounded_and_deterministic() {
        let img = textured(320, 240, 7);
        let cfg = FeatureConfig {
            max_features: 300,
            ..FeatureConfig::default()
        };
        let a = detect(&img, &cfg);
        assert!(a.len() > 200 && a.len() <= 300, "{}", a.len());
        assert_eq!(a, detect(&img, &cfg));
        assert!(a.iter().any(|f| f.keypoint.level > 0));
        // Every one of the 8 × 6 cells that has texture gets features.
        let mut cells = [0usize; 48];
        for f in &a {
            let col = (f.keypoint.x as usize * 8 / 320).min(7);
            let row = (f.keypoint.y as usize * 6 / 240).min(5);
            cells[row * 8 + col] += 1;
        }
        assert!(cells.iter().filter(|&&c| c > 0).count() >= 40, "{cells:?}");
    }

    #[test]
    fn features_of_a_shifted_image_match_their_shifted_selves() {
        let img = textured(320, 240, 11);
        let moved = shifted(&img, 6, -4);
        let cfg = FeatureConfig::default();
        let a = detect(&img, &cfg);
        let b = detect(&moved, &cfg);
        let da: Vec<Descriptor> = a.iter().map(|f| f.descriptor).collect();
        let db: Vec<Descriptor> = b.iter().map(|f| f.descriptor).collect();
        let m = match_descriptors(&da, &db, &cfg);
        assert!(m.len() > 100, "{} matches", m.len());
        let right = m
            .iter()
            .filter(|&&(i, j)| {
                let (p, q) = (a[i].keypoint, b[j].keypoint);
                (q.x - p.x - 6.0).abs() <= 1.5 && (q.y - p.y + 4.0).abs() <= 1.5
            })
            .count();
        assert!(
            right as f64 >= 0.95 * m.len() as f64,
            "{right} of {}",
            m.len()
        );
    }

    #[test]
    fn matching_is_mutual_and_refuses_ambiguous_and_distant_descriptors() {
        let cfg = FeatureConfig::default();
        let x = [0u64, 0, 0, 0];
        let y = [u64::MAX, u64::MAX, 0, 0];
        // Two equally near candidates: the ratio test refuses.
        let near1 = [0b111, 0, 0, 0];
        let near2 = [0b111 << 8, 0, 0, 0];
        assert!(match_descriptors(&[x], &[near1, near2], &cfg).is_empty());
        // One near, one far: accepted.
        assert_eq!(match_descriptors(&[x], &[near1, y], &cfg), vec![(0, 0)]);
        // Too far for max_hamming.
        assert!(match_descriptors(&[x], &[y], &cfg).is_empty());
        // Not mutual: `near1` is nearer to the second query than to the first.
        let q2 = [0b11, 0, 0, 0];
        assert_eq!(match_descriptors(&[x, q2], &[near1, y], &cfg), vec![(1, 0)]);
    }
}
