//! ORB-style features (§7.1): FAST-9 corners on an image pyramid, ranked by the Harris response
//! and spread over a grid, oriented by the intensity centroid, described by 256-bit rotated
//! BRIEF; and brute-force Hamming matching with the ratio and mutual checks (§7.3).

use std::sync::OnceLock;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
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

    /// Row `y`.
    fn row(&self, y: usize) -> &[u8] {
        &self.data[y * self.width..(y + 1) * self.width]
    }

    /// Bilinear resize to `width × height` (pixel centres aligned). The column taps are worked
    /// out once, not per pixel; the arithmetic per pixel is unchanged.
    fn resized(&self, width: usize, height: usize) -> Self {
        let sx = self.width as f32 / width as f32;
        let sy = self.height as f32 / height as f32;
        let columns: Vec<(usize, usize, f32)> = (0..width)
            .map(|x| {
                let fx = ((x as f32 + 0.5) * sx - 0.5).clamp(0.0, (self.width - 1) as f32);
                let x0 = fx.floor() as usize;
                (x0, (x0 + 1).min(self.width - 1), fx - x0 as f32)
            })
            .collect();
        let mut data = vec![0u8; width * height];
        for (y, out) in data.chunks_exact_mut(width).enumerate() {
            let fy = ((y as f32 + 0.5) * sy - 0.5).clamp(0.0, (self.height - 1) as f32);
            let y0 = fy.floor() as usize;
            let (r0, r1) = (self.row(y0), self.row((y0 + 1).min(self.height - 1)));
            let wy = fy - y0 as f32;
            for (o, &(x0, x1, wx)) in out.iter_mut().zip(&columns) {
                let top = f32::from(r0[x0]) * (1.0 - wx) + f32::from(r0[x1]) * wx;
                let bottom = f32::from(r1[x0]) * (1.0 - wx) + f32::from(r1[x1]) * wx;
                *o = (top * (1.0 - wy) + bottom * wy + 0.5) as u8;
            }
        }
        Self {
            width,
            height,
            data,
        }
    }

    /// Separable [1 4 6 4 1]/16 blur (BRIEF compares smoothed pixels), edges clamped. A row pass
    /// sums to at most 16 × 255 and the column pass to 65 280, so u16 holds both exactly.
    fn smoothed(&self) -> Self {
        let (w, h) = (self.width, self.height);
        let mut rows = vec![0u16; w * h];
        for (src, dst) in self.data.chunks_exact(w).zip(rows.chunks_exact_mut(w)) {
            blur_row(src, dst);
        }
        let mut data = vec![0u8; w * h];
        for (y, out) in data.chunks_exact_mut(w).enumerate() {
            let taps: [&[u16]; 5] = std::array::from_fn(|d| {
                let r = (y + d).saturating_sub(2).min(h - 1);
                &rows[r * w..(r + 1) * w]
            });
            blur_column(taps, out);
        }
        Self {
            width: w,
            height: h,
            data,
        }
    }
}

/// The [1 4 6 4 1] row pass of the blur, edges clamped; the interior as five shifted slices so
/// it vectorises.
fn blur_row(src: &[u8], dst: &mut [u16]) {
    let w = src.len();
    let tap = |x: usize, d: usize| u16::from(src[(x + d).saturating_sub(2).min(w - 1)]);
    if w >= 5 {
        let n = w - 4;
        let [a, b, c, d, e] = std::array::from_fn(|k: usize| &src[k..k + n]);
        for (i, out) in dst[2..2 + n].iter_mut().enumerate() {
            *out = u16::from(a[i])
                + 4 * u16::from(b[i])
                + 6 * u16::from(c[i])
                + 4 * u16::from(d[i])
                + u16::from(e[i]);
        }
    }
    for x in (0..w.min(2)).chain(w.saturating_sub(2).max(2)..w) {
        dst[x] = tap(x, 0) + 4 * tap(x, 1) + 6 * tap(x, 2) + 4 * tap(x, 3) + tap(x, 4);
    }
}

/// The [1 4 6 4 1] column pass of the blur over five row-pass rows, rounded to 8 bits.
fn blur_column(taps: [&[u16]; 5], out: &mut [u8]) {
    let [a, b, c, d, e] = taps.map(|t| &t[..out.len()]);
    for (x, o) in out.iter_mut().enumerate() {
        let s = a[x] + 4 * b[x] + 6 * c[x] + 4 * d[x] + e[x];
        *o = ((s + 128) / 256) as u8;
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

/// Whether a 16-bit circle mask holds 9 contiguous set bits (wrapping round): runs of 2, 4 and
/// 8 by doubling, then a ninth.
fn has_arc9(mask: u32) -> bool {
    let m = mask | (mask << 16);
    let two = m & (m >> 1);
    let four = two & (two >> 2);
    let eight = four & (four >> 4);
    eight & (m >> 8) != 0
}

/// Offsets of the circle's pixels from its centre in the row-major data of an image `width` wide.
fn circle_offsets(width: usize) -> [isize; 16] {
    CIRCLE.map(|(dx, dy)| dy as isize * width as isize + dx as isize)
}

/// FAST-9 score of the pixel at index `p` of `data` (`offsets` from `circle_offsets`): the sum
/// of how far the circle exceeds the threshold on its brighter or darker side, when at least 9
/// contiguous circle pixels are brighter (or darker) than the centre by more than `t`; else 0.
fn fast_score(data: &[u8], p: usize, offsets: &[isize; 16], t: u8) -> u32 {
    let c = i32::from(data[p]);
    let t = i32::from(t);
    let ring: [i32; 16] =
        std::array::from_fn(|k| i32::from(data[p.wrapping_add_signed(offsets[k])]));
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

/// Marks with 1 the pixels of row `y`, columns `BORDER..` (one a flag), that may be FAST-9
/// corners: 4 cyclically consecutive of the 8 even circle pixels all brighter than the centre
/// by more than `t`, or all darker. Any arc of 9 holds such a run. Branch-free, to vectorise.
fn quick_test(img: &GreyImage, y: usize, t: u8, flags: &mut [u8]) {
    let n = flags.len();
    let centre = &img.data[y * img.width + BORDER..][..n];
    let even: [&[u8]; 8] = std::array::from_fn(|k| {
        let (dx, dy) = CIRCLE[2 * k];
        let row = (y as isize + dy as isize) as usize * img.width;
        &img.data[(row + BORDER).wrapping_add_signed(dx as isize)..][..n]
    });
    for (i, f) in flags.iter_mut().enumerate() {
        let (hi, lo) = (centre[i].saturating_add(t), centre[i].saturating_sub(t));
        let v: [u8; 8] = std::array::from_fn(|k| even[k][i]);
        *f = u8::from(has_run4(v.map(|p| p > hi)) | has_run4(v.map(|p| p < lo)));
    }
}

/// Whether 4 cyclically consecutive of the 8 flags are set.
fn has_run4(b: [bool; 8]) -> bool {
    let pair: [bool; 8] = std::array::from_fn(|k| b[k] & b[(k + 1) % 8]);
    (0..8).fold(false, |any, k| any | (pair[k] & pair[(k + 2) % 8]))
}

/// FAST-9 scores of one level written into `score` (zero elsewhere), inside the border; returns
/// the indices of the corners in raster order. Only pixels passing `quick_test` are scored.
fn fast_scores(img: &GreyImage, t: u8, score: &mut [u32]) -> Vec<usize> {
    let w = img.width;
    let offsets = circle_offsets(w);
    let mut flags = vec![0u8; w - 2 * BORDER];
    let mut hits = Vec::new();
    for y in BORDER..img.height - BORDER {
        quick_test(img, y, t, &mut flags);
        // Most pixels fail the quick test: skip all-clear runs of 16 flags at once.
        for (k, run) in flags.chunks(16).enumerate() {
            if run.iter().fold(0, |any, &f| any | f) == 0 {
                continue;
            }
            let start = y * w + BORDER + 16 * k;
            for (i, _) in run.iter().enumerate().filter(|&(_, &f)| f != 0) {
                let s = fast_score(&img.data, start + i, &offsets, t);
                if s > 0 {
                    score[start + i] = s;
                    hits.push(start + i);
                }
            }
        }
    }
    hits
}

/// Harris response (k = 0.04) of a 7×7 window of central-difference gradients around (x, y).
/// Summed in integers: every partial sum is below 2^24, so this equals summing in f32.
fn harris(img: &GreyImage, x: usize, y: usize) -> f32 {
    let (mut sxx, mut syy, mut sxy) = (0i32, 0i32, 0i32);
    for v in y - 3..=y + 3 {
        let (above, row, below) = (img.row(v - 1), img.row(v), img.row(v + 1));
        let (above, below) = (&above[x - 3..x + 4], &below[x - 3..x + 4]);
        let row = &row[x - 4..x + 5];
        for u in 0..7 {
            let gx = i32::from(row[u + 2]) - i32::from(row[u]);
            let gy = i32::from(below[u]) - i32::from(above[u]);
            sxx += gx * gx;
            syy += gy * gy;
            sxy += gx * gy;
        }
    }
    let scale = 1.0 / (49.0 * 255.0 * 255.0);
    let (sxx, syy, sxy) = (sxx as f32 * scale, syy as f32 * scale, sxy as f32 * scale);
    sxx * syy - sxy * sxy - 0.04 * (sxx + syy) * (sxx + syy)
}

/// Half-widths of the orientation disc's rows, top to bottom: row dy spans dx in -h..=h, the
/// largest h with h² + dy² ≤ radius².
const DISC: [usize; 2 * PATCH_RADIUS as usize + 1] = disc_half_widths();

/// Builds `DISC`.
const fn disc_half_widths() -> [usize; 2 * PATCH_RADIUS as usize + 1] {
    let r = PATCH_RADIUS;
    let mut out = [0; 2 * PATCH_RADIUS as usize + 1];
    let mut dy = -r;
    while dy <= r {
        let mut h = 0;
        while (h + 1) * (h + 1) + dy * dy <= r * r {
            h += 1;
        }
        out[(dy + r) as usize] = h as usize;
        dy += 1;
    }
    out
}

/// Orientation of the patch at (x, y) by its intensity centroid, a row span of the disc at a
/// time (the moments fit i32 and are exact in f32).
fn centroid_angle(img: &GreyImage, x: usize, y: usize) -> f32 {
    let (mut m10, mut m01) = (0i32, 0i32);
    for (j, &half) in DISC.iter().enumerate() {
        let dy = j as i32 - PATCH_RADIUS;
        let span = &img.row((y as i32 + dy) as usize)[x - half..=x + half];
        let mut sum = 0i32;
        for (i, &v) in span.iter().enumerate() {
            m10 += (i as i32 - half as i32) * i32::from(v);
            sum += i32::from(v);
        }
        m01 += dy * sum;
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
    // Test i is bit i % 64 of word i / 64, set without a branch (the outcomes are coin flips).
    let mut d = [0u64; 4];
    for (word, tests) in d.iter_mut().zip(rotated_patterns()[bin].chunks_exact(64)) {
        *word = tests.iter().enumerate().fold(0, |bits, (i, [a, b])| {
            bits | u64::from(sample(*a) < sample(*b)) << i
        });
    }
    d
}

/// A corner candidate at one pyramid level.
#[derive(Clone, Copy)]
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
    let hits = fast_scores(img, t, &mut score);
    // The Harris response is the costly part: only the strongest corners need it.
    let floor = score_floor(&hits, &score, keep);
    hits.iter()
        .filter(|&&p| score[p] >= floor && is_local_max(&score, p, w))
        .map(|&p| {
            let (x, y) = (p % w, p / w);
            Candidate {
                level,
                x,
                y,
                response: harris(img, x, y),
            }
        })
        .collect()
}

/// The lowest FAST score among the `keep` highest of the corners `hits` (1 if there are no more
/// than `keep`).
fn score_floor(hits: &[usize], score: &[u32], keep: usize) -> u32 {
    if hits.len() <= keep {
        return 1;
    }
    let mut scores: Vec<u32> = hits.iter().map(|&p| score[p]).collect();
    let k = scores.len() - keep;
    *scores.select_nth_unstable(k).1
}

/// Whether the score at index `p` is the maximum of its 3×3 neighbourhood in an image `w` wide.
/// Ties go to the first pixel in raster order, so a plateau keeps one corner.
fn is_local_max(score: &[u32], p: usize, w: usize) -> bool {
    let s = score[p];
    let before = [p - w - 1, p - w, p - w + 1, p - 1];
    let after = [p + 1, p + w - 1, p + w, p + w + 1];
    before.iter().all(|&i| score[i] < s) && after.iter().all(|&i| score[i] <= s)
}

/// One pyramid level: its image, its corner candidates and its smoothed copy for BRIEF.
struct Level {
    image: GreyImage,
    corners: Vec<Candidate>,
    smooth: GreyImage,
}

/// Sizes of the pyramid levels: full resolution, then each `scale_factor` smaller while it
/// stays larger than the border on both sides.
fn level_sizes(grey: &GreyImage, cfg: &FeatureConfig) -> Vec<(usize, usize)> {
    let mut sizes = vec![(grey.width, grey.height)];
    for l in 1..cfg.levels.max(1) {
        let f = cfg.scale_factor.powi(l as i32);
        let (w, h) = (
            (grey.width as f64 / f).round() as usize,
            (grey.height as f64 / f).round() as usize,
        );
        if w <= 2 * BORDER || h <= 2 * BORDER {
            break;
        }
        sizes.push((w, h));
    }
    sizes
}

/// Detects and describes up to `max_features` ORB-style features of `grey`.
pub fn detect(grey: &GreyImage, cfg: &FeatureConfig) -> Vec<Feature> {
    // Levels are independent: one rayon task each, collected in level order, so the output
    // never depends on the scheduling.
    let levels: Vec<Level> = level_sizes(grey, cfg)
        .into_par_iter()
        .enumerate()
        .map(|(l, (w, h))| {
            let image = if l == 0 {
                grey.clone()
            } else {
                grey.resized(w, h)
            };
            let corners = corners(&image, l, cfg.fast_threshold, 4 * cfg.max_features);
            let smooth = image.smoothed();
            Level {
                image,
                corners,
                smooth,
            }
        })
        .collect();
    let mut candidates: Vec<Candidate> = levels.iter().flat_map(|l| &l.corners).copied().collect();
    // Strongest first; position breaks ties so the order never depends on the sort.
    candidates.sort_by(|a, b| {
        b.response
            .total_cmp(&a.response)
            .then((a.level, a.y, a.x).cmp(&(b.level, b.y, b.x)))
    });
    let chosen = spread(&candidates, grey, cfg);
    chosen
        .into_par_iter()
        .map(|k| {
            let c = &candidates[k];
            let f = cfg.scale_factor.powi(c.level as i32) as f32;
            let level = &levels[c.level];
            let angle = centroid_angle(&level.image, c.x, c.y);
            Feature {
                keypoint: Keypoint {
                    x: (c.x as f32 + 0.5) * f - 0.5,
                    y: (c.y as f32 + 0.5) * f - 0.5,
                    level: c.level as u8,
                    angle,
                    response: c.response,
                },
                descriptor: describe(&level.smooth, c.x, c.y, angle),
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

/// Best and second-best Hamming distance from `d`, row `i` of the query set, into `set`, with
/// the best's index (the first at that distance). On the way it keeps, for each `set[j]`, the
/// nearest row so far in `column[j]` (distance, first row at it): the reverse direction for free.
fn nearest_row(
    d: &Descriptor,
    i: usize,
    set: &[Descriptor],
    column: &mut [(u32, usize)],
) -> Option<(usize, u32, u32)> {
    let (mut best, mut best_at, mut second) = (u32::MAX, usize::MAX, u32::MAX);
    for (j, (e, col)) in set.iter().zip(column.iter_mut()).enumerate() {
        let h = hamming(d, e);
        if h < col.0 {
            *col = (h, i);
        }
        if h < best {
            (second, best, best_at) = (best, h, j);
        } else {
            second = second.min(h);
        }
    }
    (!set.is_empty()).then_some((best_at, best, second))
}

/// Matches `a` against `b`: pairs (i, j) that are each other's nearest, within `max_hamming`,
/// and pass the ratio test in the `a → b` direction. One pass over the a × b distances serves
/// both directions.
pub fn match_descriptors(
    a: &[Descriptor],
    b: &[Descriptor],
    cfg: &FeatureConfig,
) -> Vec<(usize, usize)> {
    let mut back = vec![(u32::MAX, usize::MAX); b.len()];
    let rows: Vec<_> = a
        .iter()
        .enumerate()
        .map(|(i, d)| nearest_row(d, i, b, &mut back))
        .collect();
    rows.into_iter()
        .enumerate()
        .filter_map(|(i, row)| {
            let (j, best, second) = row?;
            let distinct = second == u32::MAX || f64::from(best) < cfg.ratio * f64::from(second);
            (best <= cfg.max_hamming && distinct && back[j].1 == i).then_some((i, j))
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
            .map(|(x, y)| img.row(y as usize)[x as usize])
            .collect();
        GreyImage {
            width: img.width,
            height: img.height,
            data,
        }
    }

    /// The FAST-9 score at (x, y).
    fn score_at(img: &GreyImage, x: usize, y: usize, t: u8) -> u32 {
        fast_score(&img.data, y * img.width + x, &circle_offsets(img.width), t)
    }

    /// The straightforward forms the fast paths must agree with bit for bit (the code before
    /// the speed-up).
    mod reference {
        use super::super::{CIRCLE, Descriptor, FeatureConfig, GreyImage, PATCH_RADIUS, hamming};

        fn at(img: &GreyImage, x: usize, y: usize) -> u8 {
            img.data[y * img.width + x]
        }

        pub fn fast_score(img: &GreyImage, x: usize, y: usize, t: u8) -> u32 {
            let c = i32::from(at(img, x, y));
            let t = i32::from(t);
            let ring: [i32; 16] = std::array::from_fn(|k| {
                let (dx, dy) = CIRCLE[k];
                i32::from(at(img, (x as i32 + dx) as usize, (y as i32 + dy) as usize))
            });
            let arc9 = |mask: u32| {
                let m = mask | (mask << 16);
                (1..9).fold(m, |run, k| run & (m >> k)) != 0
            };
            let (mut above, mut below) = (0u32, 0u32);
            for (k, &v) in ring.iter().enumerate() {
                above |= u32::from(v > c + t) << k;
                below |= u32::from(v < c - t) << k;
            }
            let mut score = 0;
            if arc9(above) {
                score = ring.iter().map(|&v| (v - c - t).max(0) as u32).sum();
            }
            if arc9(below) {
                score = score.max(ring.iter().map(|&v| (c - t - v).max(0) as u32).sum());
            }
            score
        }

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
                    let distinct =
                        second == u32::MAX || f64::from(best) < cfg.ratio * f64::from(second);
                    (best <= cfg.max_hamming && distinct && back[j] == Some(i)).then_some((i, j))
                })
                .collect()
        }

        pub fn harris(img: &GreyImage, x: usize, y: usize) -> f32 {
            let (mut sxx, mut syy, mut sxy) = (0.0f32, 0.0f32, 0.0f32);
            for v in y - 3..=y + 3 {
                for u in x - 3..=x + 3 {
                    let gx = f32::from(at(img, u + 1, v)) - f32::from(at(img, u - 1, v));
                    let gy = f32::from(at(img, u, v + 1)) - f32::from(at(img, u, v - 1));
                    sxx += gx * gx;
                    syy += gy * gy;
                    sxy += gx * gy;
                }
            }
            let scale = 1.0 / (49.0 * 255.0 * 255.0);
            let (sxx, syy, sxy) = (sxx * scale, syy * scale, sxy * scale);
            sxx * syy - sxy * sxy - 0.04 * (sxx + syy) * (sxx + syy)
        }

        pub fn centroid_angle(img: &GreyImage, x: usize, y: usize) -> f32 {
            let (mut m10, mut m01) = (0i64, 0i64);
            let r2 = PATCH_RADIUS * PATCH_RADIUS;
            for dy in -PATCH_RADIUS..=PATCH_RADIUS {
                for dx in -PATCH_RADIUS..=PATCH_RADIUS {
                    if dx * dx + dy * dy > r2 {
                        continue;
                    }
                    let v = i64::from(at(img, (x as i32 + dx) as usize, (y as i32 + dy) as usize));
                    m10 += i64::from(dx) * v;
                    m01 += i64::from(dy) * v;
                }
            }
            (m01 as f32).atan2(m10 as f32)
        }

        pub fn resized(img: &GreyImage, width: usize, height: usize) -> GreyImage {
            let sx = img.width as f32 / width as f32;
            let sy = img.height as f32 / height as f32;
            let mut data = Vec::with_capacity(width * height);
            for y in 0..height {
                let fy = ((y as f32 + 0.5) * sy - 0.5).clamp(0.0, (img.height - 1) as f32);
                let y0 = fy.floor() as usize;
                let y1 = (y0 + 1).min(img.height - 1);
                let wy = fy - y0 as f32;
                for x in 0..width {
                    let fx = ((x as f32 + 0.5) * sx - 0.5).clamp(0.0, (img.width - 1) as f32);
                    let x0 = fx.floor() as usize;
                    let x1 = (x0 + 1).min(img.width - 1);
                    let wx = fx - x0 as f32;
                    let px = |x, y| f32::from(at(img, x, y));
                    let top = px(x0, y0) * (1.0 - wx) + px(x1, y0) * wx;
                    let bottom = px(x0, y1) * (1.0 - wx) + px(x1, y1) * wx;
                    data.push((top * (1.0 - wy) + bottom * wy + 0.5) as u8);
                }
            }
            GreyImage {
                width,
                height,
                data,
            }
        }

        pub fn smoothed(img: &GreyImage) -> GreyImage {
            const K: [u32; 5] = [1, 4, 6, 4, 1];
            let (w, h) = (img.width, img.height);
            let clamped = |i: usize, d: usize, n: usize| (i + d).saturating_sub(2).min(n - 1);
            let data = (0..w * h)
                .map(|i| {
                    let (x, y) = (i % w, i / w);
                    let s: u32 = (0..5)
                        .flat_map(|dy| (0..5).map(move |dx| (dx, dy)))
                        .map(|(dx, dy)| {
                            let v = at(img, clamped(x, dx, w), clamped(y, dy, h));
                            K[dx] * K[dy] * u32::from(v)
                        })
                        .sum();
                    ((s + 128) / 256) as u8
                })
                .collect();
            GreyImage {
                width: w,
                height: h,
                data,
            }
        }
    }

    /// Synthetic images of awkward sizes plus the TUM frames.
    fn test_images() -> Vec<GreyImage> {
        let mut images = vec![
            textured(333, 251, 3),
            textured(97, 61, 9),
            textured(40, 40, 2),
        ];
        images.extend(tum_frames());
        images
    }

    #[test]
    fn fast_scores_match_the_reference_at_every_pixel() {
        for img in test_images() {
            for t in [0, 7, 20, 60] {
                let mut score = vec![0u32; img.width * img.height];
                let hits = fast_scores(&img, t, &mut score);
                let (mut want, mut corners) = (vec![0u32; score.len()], Vec::new());
                for y in BORDER..img.height - BORDER {
                    for x in BORDER..img.width - BORDER {
                        let s = reference::fast_score(&img, x, y, t);
                        want[y * img.width + x] = s;
                        if s > 0 {
                            corners.push(y * img.width + x);
                        }
                    }
                }
                assert!(
                    score == want && hits == corners,
                    "{}×{}, t {t}",
                    img.width,
                    img.height
                );
            }
        }
    }

    #[test]
    fn matching_matches_the_reference_including_ties() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        // Few set bits in few words make equal distances common, so tie-breaking is exercised.
        let mut set = |n: usize| -> Vec<Descriptor> {
            (0..n)
                .map(|_| [rng.random::<u64>() & 0xff, rng.random::<u64>() & 0x0f, 0, 0])
                .collect()
        };
        let (a, b, c, none) = (set(300), set(250), set(1), Vec::new());
        for ratio in [0.8, 1.0, 1.5] {
            let cfg = FeatureConfig {
                ratio,
                max_hamming: 8,
                ..FeatureConfig::default()
            };
            for (x, y) in [(&a, &b), (&b, &a), (&a, &c), (&c, &b), (&a, &none)] {
                assert_eq!(
                    match_descriptors(x, y, &cfg),
                    reference::match_descriptors(x, y, &cfg)
                );
            }
        }
    }

    #[test]
    fn harris_and_orientation_match_the_reference_bit_for_bit() {
        for img in test_images() {
            for y in BORDER..img.height - BORDER {
                for x in BORDER..img.width - BORDER {
                    let (h, r) = (harris(&img, x, y), reference::harris(&img, x, y));
                    assert_eq!(h.to_bits(), r.to_bits(), "harris at ({x}, {y})");
                    let (a, r) = (
                        centroid_angle(&img, x, y),
                        reference::centroid_angle(&img, x, y),
                    );
                    assert_eq!(a.to_bits(), r.to_bits(), "angle at ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn resizing_and_smoothing_match_the_reference() {
        for img in test_images() {
            assert_eq!(img.smoothed(), reference::smoothed(&img));
            for f in [1.2f64, 1.44, 1.728, 2.5] {
                let w = (img.width as f64 / f).round() as usize;
                let h = (img.height as f64 / f).round() as usize;
                assert_eq!(img.resized(w, h), reference::resized(&img, w, h));
            }
        }
        for (w, h) in [(1, 1), (2, 3), (3, 2), (4, 5), (5, 4), (6, 1)] {
            let img = textured(w, h, 4);
            assert_eq!(img.smoothed(), reference::smoothed(&img), "{w}×{h}");
        }
    }

    /// FNV-1a over every field of every feature, in order: a fingerprint of `detect`'s output.
    fn fingerprint(features: &[Feature]) -> u64 {
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        let mut eat = |bytes: &[u8]| {
            for &b in bytes {
                h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        };
        for f in features {
            let k = f.keypoint;
            for v in [k.x, k.y, k.angle, k.response] {
                eat(&v.to_bits().to_le_bytes());
            }
            eat(&[k.level]);
            for w in f.descriptor {
                eat(&w.to_le_bytes());
            }
        }
        h
    }

    /// The grey images of the bundled TUM fr2_desk frames.
    fn tum_frames() -> Vec<GreyImage> {
        let dir = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/data/tum/fr2_desk_mini/rgb"
        );
        let mut paths: Vec<_> = std::fs::read_dir(dir)
            .expect("test data")
            .map(|e| e.expect("entry").path())
            .collect();
        paths.sort();
        paths
            .iter()
            .map(|p| {
                let bytes = std::fs::read(p).expect("frame");
                GreyImage::from_rgb(&crate::sensors::decode_rgb(&bytes).expect("png"))
            })
            .collect()
    }

    /// The fingerprints `detect` gave before its speed-up (commit b2c82a7), which must not move:
    /// the three TUM frames at the defaults, then odd-sized synthetic images at other settings.
    #[test]
    fn detection_output_is_bit_identical_to_the_original() {
        let tum: Vec<u64> = tum_frames()
            .iter()
            .map(|g| fingerprint(&detect(g, &FeatureConfig::default())))
            .collect();
        let cfg = FeatureConfig {
            max_features: 400,
            fast_threshold: 12,
            levels: 5,
            scale_factor: 1.3,
            ..FeatureConfig::default()
        };
        let synthetic: Vec<u64> = [(333, 251, 3), (640, 480, 5), (97, 61, 9)]
            .iter()
            .map(|&(w, h, seed)| fingerprint(&detect(&textured(w, h, seed), &cfg)))
            .collect();
        assert_eq!(
            tum,
            [
                15276948471016163144,
                8976538203992833555,
                7019492587515459865
            ]
        );
        assert_eq!(
            synthetic,
            [
                12077859700635353340,
                5625082632767850567,
                16467832494401081622
            ]
        );
    }

    #[test]
    fn a_bright_dot_is_a_fast_corner_and_a_straight_edge_is_not() {
        let mut img = GreyImage {
            width: 9,
            height: 9,
            data: vec![50; 81],
        };
        img.data[4 * 9 + 4] = 200;
        assert!(score_at(&img, 4, 4, 20) > 0);
        // A vertical edge: left half dark, right half bright. Only 7 circle pixels are on
        // either side, fewer than 9.
        let edge = GreyImage {
            width: 9,
            height: 9,
            data: (0..81).map(|i| if i % 9 > 4 { 200 } else { 50 }).collect(),
        };
        assert_eq!(score_at(&edge, 4, 4, 20), 0);
        assert_eq!(score_at(&edge, 5, 4, 20), 0);
        let flat = GreyImage {
            width: 9,
            height: 9,
            data: vec![120; 81],
        };
        assert_eq!(score_at(&flat, 4, 4, 20), 0);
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
