//! Shadow filter (§3, after Singh et al. 2012): NDI + Otsu mask, 3×3 opening, 8-connected
//! components, a buffer ring around each, and per-channel mean/σ matching of the shadow to its
//! ring. Sums are exact `u64`, so the banded run is bit-identical to the serial one.
//! Beyond §3: a component is compensated only if enough of its ring is its own surface lit
//! (`min_lit_ring_frac`), and optional local-darkness candidates (`local_radius_px`).

use serde::{Deserialize, Serialize};

use super::bands::{Bands, for_each_band_mut, map_bands};
use super::components::{Labels, label_8};
use super::highlight::max_filter_2d;
use super::hsi::pixel_ndi_bin;
use super::morphology::open3;
use super::threshold::otsu;
use super::{FilterError, Mask};
use crate::sensors::RgbImage;

/// Parameters of §3 (defaults from its table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ShadowConfig {
    pub min_area_px: usize,
    pub max_area_frac: f64,
    pub ring_gap_px: usize,
    pub ring_width_px: usize,
    pub min_ring_px: usize,
    pub darker_ratio: f64,
    /// Largest chromaticity change (max over channels of |c/(R+G+B)|) a shadow may have, of the
    /// component against its ring and of each lit ring pixel against the shadow pixel it was
    /// reached from. Shadows keep roughly the colour of the surface they fall on: the
    /// simulator's true shadows shift by 0.026 (median) and under 0.065 in nine of ten; a blue
    /// wall beside a grey one shifts by 0.14.
    pub max_chroma_shift: f64,
    pub gain_min: f64,
    pub gain_max: f64,
    pub open_mask: bool,
    /// Smallest fraction of the ring that must be lit like the shadow's own surface (each
    /// channel brighter by 1/`darker_ratio`, not bluer than the shadow); 0 = §3 as written.
    pub min_lit_ring_frac: f64,
    /// How much a lit ring pixel's red-to-blue ratio step may exceed the blue one (skylight is
    /// bluer than direct light, so a shadow is never redder than the surface beside it).
    pub max_redder: f64,
    /// Also take as candidates pixels darker than `local_ratio` × the brightest intensity within
    /// this many pixels (shadows on grey have a low NDI); 0 = NDI only (default: 8 finds more
    /// shadows but also more look-alikes).
    pub local_radius_px: usize,
    /// See `local_radius_px`.
    pub local_ratio: f64,
}

impl Default for ShadowConfig {
    fn default() -> Self {
        Self {
            min_area_px: 64,
            max_area_frac: 0.5,
            ring_gap_px: 1,
            ring_width_px: 3,
            min_ring_px: 20,
            darker_ratio: 0.85,
            max_chroma_shift: 0.08,
            gain_min: 0.5,
            gain_max: 4.0,
            open_mask: true,
            min_lit_ring_frac: 0.5,
            max_redder: 0.05,
            local_radius_px: 0,
            local_ratio: 0.8,
        }
    }
}

impl ShadowConfig {
    /// Refuses parameters outside their meaningful ranges.
    pub fn validate(&self) -> Result<(), FilterError> {
        let bad = |field: &str, why: &str| Err(FilterError::config(format!("shadow.{field}"), why));
        if !(self.max_area_frac > 0.0 && self.max_area_frac <= 1.0) {
            return bad("max_area_frac", "must be in (0, 1]");
        }
        if self.ring_width_px == 0 {
            return bad("ring_width_px", "must be at least 1");
        }
        if self.ring_gap_px + self.ring_width_px > 64 {
            return bad("ring_gap_px", "gap + width must be at most 64");
        }
        if !(self.darker_ratio > 0.0 && self.darker_ratio.is_finite()) {
            return bad("darker_ratio", "must be a positive number");
        }
        if !(self.max_chroma_shift > 0.0 && self.max_chroma_shift.is_finite()) {
            return bad("max_chroma_shift", "must be a positive number");
        }
        if !(0.0..=1.0).contains(&self.min_lit_ring_frac) {
            return bad("min_lit_ring_frac", "must be in [0, 1]");
        }
        if !(self.max_redder >= 0.0 && self.max_redder.is_finite()) {
            return bad("max_redder", "must be a non-negative number");
        }
        if self.local_radius_px > 64 {
            return bad("local_radius_px", "must be at most 64");
        }
        if !(self.local_ratio > 0.0 && self.local_ratio < 1.0) {
            return bad("local_ratio", "must be in (0, 1)");
        }
        if !(self.gain_min > 0.0 && self.gain_min <= self.gain_max && self.gain_max.is_finite()) {
            return bad("gain_min", "need 0 < gain_min ≤ gain_max < ∞");
        }
        Ok(())
    }
}

/// Why a candidate component was or was not compensated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShadowDecision {
    Compensated,
    /// Not darker than `darker_ratio` × its ring: a saturated object, not a shadow.
    NotDarker,
    /// Its chromaticity differs from its ring's by more than `max_chroma_shift`: a differently
    /// coloured surface, not a shadow on its surroundings.
    OtherColour,
    /// Less than `min_lit_ring_frac` of its ring looks like the same surface in the light: the
    /// neighbours are other materials (or a highlight), so the darkness is the surface's own.
    RingNotLit,
    /// Larger than `max_area_frac` of the image: a dark scene.
    TooLarge,
    /// Fewer than `min_ring_px` ring pixels to match against.
    RingTooSmall,
}

/// One component of the shadow mask (area ≥ `min_area_px`) and what was done with it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShadowComponent {
    pub area_px: usize,
    pub ring_px: usize,
    pub mean_intensity: f64,
    pub ring_mean_intensity: f64,
    /// Ring pixels that look like the component's surface in the light.
    pub lit_ring_px: usize,
    /// Per-channel gain σ_ring/σ_k after clamping.
    pub gain: [f64; 3],
    pub decision: ShadowDecision,
}

/// What the shadow filter did to one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShadowReport {
    /// The Otsu NDI bin; pixels with a higher bin are shadow candidates. `None`: no split.
    pub ndi_threshold: Option<u8>,
    pub candidate_px: usize,
    pub components: Vec<ShadowComponent>,
    pub masked_px: usize,
    pub pixels_changed: usize,
}

/// Per-label sums of count, Σx and Σx² per channel (exact).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Moments {
    n: u64,
    sum: [u64; 3],
    sq: [u64; 3],
}

impl Moments {
    fn add(&mut self, p: &[u8]) {
        self.n += 1;
        for (c, &x) in p.iter().take(3).enumerate() {
            let x = u64::from(x);
            self.sum[c] += x;
            self.sq[c] += x * x;
        }
    }
    fn merge(&mut self, o: &Moments) {
        self.n += o.n;
        for c in 0..3 {
            self.sum[c] += o.sum[c];
            self.sq[c] += o.sq[c];
        }
    }
    fn mean(&self, c: usize) -> f64 {
        self.sum[c] as f64 / self.n as f64
    }
    /// Population standard deviation.
    fn std(&self, c: usize) -> f64 {
        let n = self.n as f64;
        let var = (self.sq[c] as f64 * n - (self.sum[c] as f64).powi(2)) / (n * n);
        var.max(0.0).sqrt()
    }
    /// Largest per-channel difference of the mean chromaticity c/(R+G+B) from `other`'s.
    fn chroma_shift(&self, other: &Moments) -> f64 {
        chroma_shift(self.sum, other.sum)
    }

    fn mean_intensity(&self) -> f64 {
        (self.sum[0] + self.sum[1] + self.sum[2]) as f64 / (3.0 * self.n as f64)
    }
}

/// Largest per-channel difference of the chromaticity c/(R+G+B) of channel sums `a` from `b`'s.
fn chroma_shift(a: [u64; 3], b: [u64; 3]) -> f64 {
    let chroma = |s: [u64; 3]| {
        let total = (s[0] + s[1] + s[2]).max(1) as f64;
        s.map(|x| x as f64 / total)
    };
    let (a, b) = (chroma(a), chroma(b));
    (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max)
}

/// §3 step 7 for one value: μ_ring + gain·(x − μ_k), gain = clamp(σ_ring/σ_k) (1 if σ_k ≈ 0).
pub fn compensate(
    x: f64,
    mu_k: f64,
    sigma_k: f64,
    mu_ring: f64,
    sigma_ring: f64,
    clamp: (f64, f64),
) -> f64 {
    let gain = if sigma_k < 1e-6 {
        1.0
    } else {
        (sigma_ring / sigma_k).clamp(clamp.0, clamp.1)
    };
    (mu_ring + gain * (x - mu_k)).clamp(0.0, 255.0)
}

/// The filtered image, its shadow mask (compensated components) and the report.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadowOutput {
    pub image: RgbImage,
    pub mask: Mask,
    pub report: ShadowReport,
}

/// Runs the shadow filter on `bands` bands; every band count gives the same output.
pub fn shadow_filter(
    img: &RgbImage,
    cfg: &ShadowConfig,
    bands: Bands,
) -> Result<ShadowOutput, FilterError> {
    cfg.validate()?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let n = w * h;
    let raw = img.as_raw();
    let unchanged = |threshold, candidate_px| ShadowOutput {
        image: img.clone(),
        mask: Mask::empty(w, h),
        report: ShadowReport {
            ndi_threshold: threshold,
            candidate_px,
            components: Vec::new(),
            masked_px: 0,
            pixels_changed: 0,
        },
    };
    if n == 0 {
        return Ok(unchanged(None, 0));
    }
    // Steps 1–2: NDI bins (invalid pixels → bin 0, never above a threshold) and the histogram.
    let mut bins = vec![0u8; n];
    let mut hist = [0u64; 256];
    let partial = {
        let parts = std::sync::Mutex::new(Vec::new());
        for_each_band_mut(&mut bins, w, bands, |rows, out| {
            let mut hh = [0u64; 256];
            let px = &raw[rows.start * w * 3..rows.end * w * 3];
            for (o, p) in out.iter_mut().zip(px.chunks_exact(3)) {
                if let Some(b) = pixel_ndi_bin(p[0], p[1], p[2]) {
                    *o = b;
                    hh[b as usize] += 1;
                }
            }
            if let Ok(mut v) = parts.lock() {
                v.push(hh);
            }
        });
        parts.into_inner().unwrap_or_default()
    };
    for hh in &partial {
        for (a, b) in hist.iter_mut().zip(hh) {
            *a += b;
        }
    }
    let Some(t) = otsu(&hist) else {
        return Ok(unchanged(None, 0));
    };
    let t = t as u8;
    let mut mask = bins;
    for_each_band_mut(&mut mask, w, bands, |_, out| {
        for m in out.iter_mut() {
            *m = u8::from(*m > t);
        }
    });
    if cfg.local_radius_px > 0 {
        add_local_dark(&mut mask, raw, w, h, cfg, bands);
    }
    let candidate_px = mask.iter().filter(|&&m| m != 0).count();
    if cfg.open_mask {
        mask = open3(&mask, w, h, bands);
    }
    // Step 4: components, dropping the small ones.
    let labels = label_8(&mask, w, h, bands);
    let comp = component_moments(raw, &labels, bands);
    let kept: Vec<bool> = comp
        .iter()
        .enumerate()
        .map(|(k, m)| k > 0 && m.n as usize >= cfg.min_area_px)
        .collect();
    // Step 5: rings by a depth-limited multi-source BFS through non-shadow pixels.
    let (ring, source) = ring_labels(
        &mask,
        &labels,
        &kept,
        w,
        h,
        cfg.ring_gap_px,
        cfg.ring_width_px,
    );
    let ring_m = ring_moments(raw, &ring, w, h, labels.count, bands);
    let lit = lit_ring_counts(raw, &ring, &source, labels.count, w, cfg, bands);
    // Steps 6–7: decisions, then one look-up table per compensated component and channel.
    let mut components = Vec::new();
    let mut luts: Vec<Option<Box<[[u8; 256]; 3]>>> = vec![None; labels.count + 1];
    for k in 1..=labels.count {
        if !kept[k] {
            continue;
        }
        let (ck, rk) = (&comp[k], &ring_m[k]);
        let mean_i = ck.mean_intensity();
        let ring_i = if rk.n > 0 { rk.mean_intensity() } else { 0.0 };
        let mut gain = [1.0; 3];
        let decision = if ck.n as f64 > cfg.max_area_frac * n as f64 {
            ShadowDecision::TooLarge
        } else if (rk.n as usize) < cfg.min_ring_px {
            ShadowDecision::RingTooSmall
        } else if mean_i >= cfg.darker_ratio * ring_i {
            ShadowDecision::NotDarker
        } else if ck.chroma_shift(rk) > cfg.max_chroma_shift {
            ShadowDecision::OtherColour
        } else if (lit[k] as f64) < cfg.min_lit_ring_frac * rk.n as f64 {
            ShadowDecision::RingNotLit
        } else {
            let mut lut = Box::new([[0u8; 256]; 3]);
            for c in 0..3 {
                let (mk, sk, mr, sr) = (ck.mean(c), ck.std(c), rk.mean(c), rk.std(c));
                gain[c] = if sk < 1e-6 {
                    1.0
                } else {
                    (sr / sk).clamp(cfg.gain_min, cfg.gain_max)
                };
                for (x, o) in lut[c].iter_mut().enumerate() {
                    *o = compensate(x as f64, mk, sk, mr, sr, (cfg.gain_min, cfg.gain_max)).round()
                        as u8;
                }
            }
            luts[k] = Some(lut);
            ShadowDecision::Compensated
        };
        components.push(ShadowComponent {
            area_px: ck.n as usize,
            ring_px: rk.n as usize,
            mean_intensity: mean_i,
            ring_mean_intensity: ring_i,
            lit_ring_px: lit[k] as usize,
            gain,
            decision,
        });
    }
    let mut out = raw.clone();
    let mut out_mask = vec![0u8; n];
    let changed: usize = {
        let counts = std::sync::Mutex::new(0usize);
        for_each_band_mut(&mut out_mask, w, bands, |rows, m_out| {
            let base = rows.start * w;
            let mut c = 0usize;
            for (i, m) in m_out.iter_mut().enumerate() {
                let l = labels.labels[base + i] as usize;
                if l != 0 && luts[l].is_some() {
                    *m = 1;
                    c += 1;
                }
            }
            if let Ok(mut t) = counts.lock() {
                *t += c;
            }
        });
        counts.into_inner().unwrap_or(0)
    };
    let mut pixels_changed = 0usize;
    {
        let diffs = std::sync::Mutex::new(0usize);
        for_each_band_mut(&mut out, w * 3, bands, |rows, px| {
            let base = rows.start * w;
            let mut d = 0usize;
            for (i, p) in px.chunks_exact_mut(3).enumerate() {
                let l = labels.labels[base + i] as usize;
                if let Some(lut) = luts.get(l).and_then(|x| x.as_ref()) {
                    let q = [
                        lut[0][p[0] as usize],
                        lut[1][p[1] as usize],
                        lut[2][p[2] as usize],
                    ];
                    if q != [p[0], p[1], p[2]] {
                        d += 1;
                    }
                    p.copy_from_slice(&q);
                }
            }
            if let Ok(mut t) = diffs.lock() {
                *t += d;
            }
        });
        pixels_changed += diffs.into_inner().unwrap_or(0);
    }
    let image = RgbImage::from_raw(w as u32, h as u32, out)
        .ok_or_else(|| FilterError::config("image", "buffer does not match its size"))?;
    Ok(ShadowOutput {
        image,
        mask: Mask::from_bits(w, h, out_mask),
        report: ShadowReport {
            ndi_threshold: Some(t),
            candidate_px,
            components,
            masked_px: changed,
            pixels_changed,
        },
    })
}

/// Sets `mask` where a pixel's intensity is below `local_ratio` × the brightest intensity in
/// the (2r+1)² window around it (r = `local_radius_px`, clipped at the border).
fn add_local_dark(
    mask: &mut [u8],
    raw: &[u8],
    w: usize,
    h: usize,
    cfg: &ShadowConfig,
    bands: Bands,
) {
    let grey: Vec<u8> = raw.chunks_exact(3).map(intensity).collect();
    let brightest = max_filter_2d(&grey, w, h, cfg.local_radius_px, bands);
    let ratio = (cfg.local_ratio * 1024.0).round() as u32;
    for ((m, &i), &b) in mask.iter_mut().zip(&grey).zip(&brightest) {
        if 1024 * u32::from(i) < ratio * u32::from(b) {
            *m = 1;
        }
    }
}

/// (R+G+B)/3, rounded.
fn intensity(p: &[u8]) -> u8 {
    ((u16::from(p[0]) + u16::from(p[1]) + u16::from(p[2]) + 1) / 3) as u8
}

/// Per-label moments of the component pixels, per-band partials merged in band order.
fn component_moments(raw: &[u8], labels: &Labels, bands: Bands) -> Vec<Moments> {
    let w = labels.width;
    let parts = map_bands(labels.height, bands, |rows| {
        let mut m = vec![Moments::default(); labels.count + 1];
        for p in rows.start * w..rows.end * w {
            let l = labels.labels[p] as usize;
            if l != 0 {
                m[l].add(&raw[p * 3..p * 3 + 3]);
            }
        }
        m
    });
    merge_moments(parts, labels.count)
}

/// Per-label moments of the ring pixels (`ring[p]` = owning label, 0 = none).
fn ring_moments(
    raw: &[u8],
    ring: &[u32],
    w: usize,
    h: usize,
    count: usize,
    bands: Bands,
) -> Vec<Moments> {
    let parts = map_bands(h, bands, |rows| {
        let mut m = vec![Moments::default(); count + 1];
        for p in rows.start * w..rows.end * w {
            let l = ring[p] as usize;
            if l != 0 {
                m[l].add(&raw[p * 3..p * 3 + 3]);
            }
        }
        m
    });
    merge_moments(parts, count)
}

/// Per-label count of ring pixels lit like the shadow pixel they were reached from (see
/// [`lit_like`]): compared with the component's mean, a ring half on the grey wall beside a blue
/// one and half on the floor beside a brown one looked like the same surface in the light.
fn lit_ring_counts(
    raw: &[u8],
    ring: &[u32],
    source: &[u32],
    count: usize,
    w: usize,
    cfg: &ShadowConfig,
    bands: Bands,
) -> Vec<u64> {
    let h = ring.len() / w.max(1);
    let parts = map_bands(h, bands, |rows| {
        let mut lit = vec![0u64; count + 1];
        for p in rows.start * w..rows.end * w {
            let l = ring[p] as usize;
            let q = source[p] as usize * 3;
            if l != 0 && lit_like(&raw[q..q + 3], &raw[p * 3..p * 3 + 3], cfg) {
                lit[l] += 1;
            }
        }
        lit
    });
    let mut total = vec![0u64; count + 1];
    for part in &parts {
        for (t, x) in total.iter_mut().zip(part) {
            *t += x;
        }
    }
    total
}

/// Whether ring pixel `px` is shadow pixel `shadow`'s surface in the light: every channel
/// brighter by 1/`darker_ratio`, the chromaticity within `max_chroma_shift`, and the
/// per-channel ratio shadow/lit not falling from red to blue (by more than `max_redder`): the
/// light taken away was the warmer one.
fn lit_like(shadow: &[u8], px: &[u8], cfg: &ShadowConfig) -> bool {
    let rho = [0, 1, 2].map(|c| f64::from(shadow[c]) / f64::from(px[c]).max(1.0));
    let tol = 1.0 + cfg.max_redder;
    let sums = |v: &[u8]| [0, 1, 2].map(|c| u64::from(v[c]));
    let shift = chroma_shift(sums(shadow), sums(px));
    rho.iter().all(|&r| r < cfg.darker_ratio)
        && shift <= cfg.max_chroma_shift
        && rho[0] <= rho[1] * tol
        && rho[1] <= rho[2] * tol
}

fn merge_moments(parts: Vec<Vec<Moments>>, count: usize) -> Vec<Moments> {
    let mut total = vec![Moments::default(); count + 1];
    for part in &parts {
        for (t, p) in total.iter_mut().zip(part) {
            t.merge(p);
        }
    }
    total
}

/// Ring ownership: non-shadow pixels whose 8-neighbour BFS depth d from a kept component
/// satisfies gap < d ≤ gap + width, labelled with the component that reached them first; and for
/// each ring pixel the component pixel its BFS chain started from (the shadow pixel it is the lit
/// counterpart of).
fn ring_labels(
    mask: &[u8],
    labels: &Labels,
    kept: &[bool],
    w: usize,
    h: usize,
    gap: usize,
    width: usize,
) -> (Vec<u32>, Vec<u32>) {
    let n = w * h;
    let mut source = vec![0u32; n];
    let max_depth = (gap + width) as u8;
    let mut depth = vec![u8::MAX; n];
    let mut owner = vec![0u32; n];
    let mut frontier: Vec<u32> = Vec::new();
    for p in 0..n {
        let l = labels.labels[p];
        if l != 0 && kept[l as usize] {
            depth[p] = 0;
            owner[p] = l;
            source[p] = p as u32;
            // Only border pixels of a component can reach a non-shadow neighbour.
            let (u, v) = (p % w, p / w);
            let interior = u > 0
                && v > 0
                && u + 1 < w
                && v + 1 < h
                && [
                    p - w - 1,
                    p - w,
                    p - w + 1,
                    p - 1,
                    p + 1,
                    p + w - 1,
                    p + w,
                    p + w + 1,
                ]
                .iter()
                .all(|&q| mask[q] != 0);
            if !interior {
                frontier.push(p as u32);
            }
        }
    }
    let mut next = Vec::new();
    for d in 1..=max_depth {
        next.clear();
        for &p in &frontier {
            let p = p as usize;
            let (u, v) = (p % w, p / w);
            let l = owner[p];
            for dv in [-1isize, 0, 1] {
                for du in [-1isize, 0, 1] {
                    let (nu, nv) = (u as isize + du, v as isize + dv);
                    if nu < 0 || nv < 0 || nu >= w as isize || nv >= h as isize {
                        continue;
                    }
                    let q = nv as usize * w + nu as usize;
                    if mask[q] == 0 && depth[q] == u8::MAX {
                        depth[q] = d;
                        owner[q] = l;
                        source[q] = source[p];
                        next.push(q as u32);
                    }
                }
            }
        }
        std::mem::swap(&mut frontier, &mut next);
    }
    for p in 0..n {
        if depth[p] == 0 || depth[p] == u8::MAX || depth[p] as usize <= gap {
            owner[p] = 0;
        }
    }
    (owner, source)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn worked_compensation() {
        let shadow = [30.0, 40.0, 50.0];
        let ring = [150.0, 170.0, 190.0, 170.0];
        let stats = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
            (m, s)
        };
        let ((mk, sk), (mr, sr)) = (stats(&shadow), stats(&ring));
        assert!((sk - 8.165).abs() < 1e-3 && (sr - 14.142).abs() < 1e-3);
        let out: Vec<f64> = shadow
            .iter()
            .map(|&x| compensate(x, mk, sk, mr, sr, (0.5, 4.0)))
            .collect();
        for (o, want) in out.iter().zip([152.68, 170.0, 187.32]) {
            assert!((o - want).abs() < 0.01, "{o}");
        }
        // The exact integer moments give the same numbers.
        let mut m = Moments::default();
        for x in [30u8, 40, 50] {
            m.add(&[x, x, x]);
        }
        assert!((m.std(0) - sk).abs() < 1e-9 && (m.mean(1) - 40.0).abs() < 1e-12);
        // A uniform shadow only shifts the mean.
        assert_eq!(compensate(40.0, 40.0, 0.0, 170.0, 14.0, (0.5, 4.0)), 170.0);
    }

    /// A grey floor 170 ± 14 with one dark square 40 ± 8 (§15 shadow test).
    pub(crate) fn floor_with_square(seed: u64) -> (RgbImage, Vec<bool>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (w, h) = (160u32, 120u32);
        let mut truth = vec![false; (w * h) as usize];
        let img = RgbImage::from_fn(w, h, |u, v| {
            let inside = (50..100).contains(&u) && (30..80).contains(&v);
            truth[(v * w + u) as usize] = inside;
            let (base, spread) = if inside { (40.0, 8.0) } else { (170.0, 14.0) };
            let g: f64 = base + spread * (rng.random::<f64>() * 2.0 - 1.0) * 1.732;
            let g = g.round().clamp(0.0, 255.0) as u8;
            // A bluish shadow (skylight), a warm floor.
            if inside {
                Rgb([g.saturating_sub(3), g, g.saturating_add(6)])
            } else {
                Rgb([g.saturating_add(6), g, g.saturating_sub(10)])
            }
        });
        (img, truth)
    }

    #[test]
    fn dark_square_is_restored() {
        let (img, truth) = floor_with_square(7);
        let out = shadow_filter(&img, &ShadowConfig::default(), Bands::SERIAL).unwrap();
        let inside: Vec<usize> = (0..truth.len()).filter(|&i| truth[i]).collect();
        let hit = inside.iter().filter(|&&i| out.mask.get(i)).count();
        assert!(hit as f64 > 0.95 * inside.len() as f64, "{hit}");
        let mean: f64 = inside
            .iter()
            .map(|&i| out.image.as_raw()[i * 3 + 1] as f64)
            .sum::<f64>()
            / inside.len() as f64;
        assert!((mean - 170.0).abs() < 3.0, "restored mean {mean}");
        assert_eq!(out.report.components.len(), 1);
        assert_eq!(
            out.report.components[0].decision,
            ShadowDecision::Compensated
        );
        assert!(out.report.pixels_changed > 2000);
        let par = shadow_filter(&img, &ShadowConfig::default(), Bands::new(4)).unwrap();
        assert_eq!(par, out);
    }

    #[test]
    fn saturated_object_and_blank_frames_are_left_alone() {
        let img = RgbImage::from_fn(64, 64, |u, v| {
            if (20..40).contains(&u) && (20..40).contains(&v) {
                Rgb([250, 10, 10])
            } else {
                Rgb([90, 90, 90])
            }
        });
        let out = shadow_filter(&img, &ShadowConfig::default(), Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 0);
        assert_eq!(out.image, img);
        assert_eq!(out.report.components[0].decision, ShadowDecision::NotDarker);
        let flat = RgbImage::from_pixel(32, 32, Rgb([120, 120, 120]));
        let out = shadow_filter(&flat, &ShadowConfig::default(), Bands::SERIAL).unwrap();
        assert_eq!(out.report.ndi_threshold, None);
        assert_eq!(out.image, flat);
        let black = RgbImage::new(16, 16);
        assert_eq!(
            shadow_filter(&black, &ShadowConfig::default(), Bands::SERIAL)
                .unwrap()
                .image,
            black
        );
        let empty = RgbImage::new(0, 0);
        assert!(shadow_filter(&empty, &ShadowConfig::default(), Bands::SERIAL).is_ok());
    }

    #[test]
    fn a_dark_coloured_patch_on_a_grey_wall_is_no_shadow() {
        // Darker than its ring and saturated enough to pass the NDI split, but purple on grey.
        let img = RgbImage::from_fn(64, 64, |u, v| {
            if (20..40).contains(&u) && (20..40).contains(&v) {
                Rgb([70, 30, 110])
            } else {
                Rgb([160, 158, 150])
            }
        });
        let out = shadow_filter(&img, &ShadowConfig::default(), Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 0);
        assert_eq!(out.image, img);
        assert_eq!(
            out.report.components[0].decision,
            ShadowDecision::OtherColour
        );
        // The same patch in the grey's own colour, only darker, is a shadow.
        let img = RgbImage::from_fn(64, 64, |u, v| {
            if (20..40).contains(&u) && (20..40).contains(&v) {
                Rgb([64, 63, 66])
            } else {
                Rgb([160, 158, 150])
            }
        });
        let out = shadow_filter(&img, &ShadowConfig::default(), Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 400);
    }

    /// A 64×64 grey floor `ring` with a 20×20 patch `patch`.
    fn patch_on(patch: [u8; 3], ring: [u8; 3]) -> RgbImage {
        RgbImage::from_fn(64, 64, |u, v| {
            if (20..40).contains(&u) && (20..40).contains(&v) {
                Rgb(patch)
            } else {
                Rgb(ring)
            }
        })
    }

    #[test]
    fn a_ring_pixel_is_judged_against_the_shadow_pixel_it_was_reached_from() {
        // One shadow across a grey wall and a blue one: pixels 0 and 1 in shadow, 2 and 3 the
        // same surfaces lit, each reached from its own. Against the shadow's mean colour, the
        // lit blue wall would look redder than the shadow, so not its surface.
        let raw = [60, 60, 70, 24, 32, 68, 150, 150, 160, 60, 80, 170];
        let ring = [0, 0, 1, 1];
        let source = [0, 1, 0, 1];
        let cfg = ShadowConfig::default();
        let lit = lit_ring_counts(&raw, &ring, &source, 1, 4, &cfg, Bands::SERIAL);
        assert_eq!(lit, [0, 2]);
        let mean = [42, 46, 69];
        assert!(!lit_like(&mean, &raw[9..12], &cfg));
        // A blue wall beside a grey one is another colour, not the grey one in shadow.
        let blue_wall = [60, 70, 120];
        assert!(!lit_like(
            &blue_wall,
            &[150, 150, 155],
            &ShadowConfig {
                max_chroma_shift: 0.1,
                ..cfg
            }
        ));
    }

    #[test]
    fn a_brown_patch_on_a_grey_floor_is_no_shadow() {
        // Darker, within a loose max_chroma_shift (0.13 of 0.15), but redder than the floor:
        // taking away a warm light never makes a surface redder, so its ring is not "the same
        // surface lit". (The default max_chroma_shift refuses it as another colour.)
        let loose = ShadowConfig {
            max_chroma_shift: 0.15,
            ..ShadowConfig::default()
        };
        let img = patch_on([90, 60, 45], [150, 150, 150]);
        let out = shadow_filter(&img, &ShadowConfig::default(), Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 0);
        assert_eq!(
            out.report.components[0].decision,
            ShadowDecision::OtherColour
        );
        let out = shadow_filter(&img, &loose, Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 0);
        assert_eq!(out.image, img);
        let c = &out.report.components[0];
        assert_eq!((c.decision, c.lit_ring_px), (ShadowDecision::RingNotLit, 0));
        // §3 as written (no lit-ring test) takes it for a shadow.
        let spec = ShadowConfig {
            min_lit_ring_frac: 0.0,
            ..loose
        };
        let out = shadow_filter(&img, &spec, Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 400);
        // A bluish shadow on a warm floor (ratios 0.36, 0.40, 0.47) passes.
        let img = patch_on([52, 58, 66], [145, 144, 140]);
        let out = shadow_filter(&img, &ShadowConfig::default(), Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 400);
        assert!(out.report.components[0].lit_ring_px >= 20);
    }

    #[test]
    fn a_ring_of_mixed_surfaces_must_be_mostly_lit() {
        // A dark grey patch; left of column `lit_to` its surface is lit (150), right of it the
        // floor is darker still (20). With the whole ring lit it is a shadow; with about a
        // third of it lit it is a dark thing among darker things, not a shadow.
        let img = |lit_to: u32| {
            RgbImage::from_fn(64, 64, |u, v| {
                if (20..40).contains(&u) && (20..40).contains(&v) {
                    Rgb([40, 40, 42])
                } else if u < lit_to {
                    Rgb([150, 150, 150])
                } else {
                    Rgb([20, 20, 20])
                }
            })
        };
        let all = shadow_filter(&img(64), &ShadowConfig::default(), Bands::SERIAL).unwrap();
        assert_eq!(all.mask.count(), 400);
        let few = shadow_filter(&img(22), &ShadowConfig::default(), Bands::SERIAL).unwrap();
        assert_eq!(few.mask.count(), 0, "{:?}", few.report);
        let c = &few.report.components[0];
        assert_eq!(c.decision, ShadowDecision::RingNotLit, "{:?}", few.report);
        assert!(c.lit_ring_px > 0 && 2 * c.lit_ring_px < c.ring_px, "{c:?}");
    }

    #[test]
    fn local_candidates_find_a_grey_shadow_the_ndi_split_misses() {
        // A saturated red block takes the NDI split; the grey shadow beside it has a low NDI.
        let img = RgbImage::from_fn(80, 48, |u, v| {
            if u < 10 {
                Rgb([200, 30, 30])
            } else if (30..46).contains(&u) && (16..32).contains(&v) {
                Rgb([90, 90, 94])
            } else {
                Rgb([150, 150, 150])
            }
        });
        let ndi_only = shadow_filter(&img, &ShadowConfig::default(), Bands::SERIAL).unwrap();
        assert_eq!(ndi_only.mask.count(), 0, "{:?}", ndi_only.report);
        let cfg = ShadowConfig {
            local_radius_px: 8,
            ..ShadowConfig::default()
        };
        let local = shadow_filter(&img, &cfg, Bands::SERIAL).unwrap();
        assert_eq!(local.mask.count(), 256, "{:?}", local.report);
        assert!(local.mask.get(38 + 24 * 80));
        assert_eq!(shadow_filter(&img, &cfg, Bands::new(5)).unwrap(), local);
        // With a radius too small to reach the lit floor from its centre, the opening keeps
        // only a rim, and the filled patch is not found as one piece.
        let small = ShadowConfig {
            local_radius_px: 2,
            ..ShadowConfig::default()
        };
        let rim = shadow_filter(&img, &small, Bands::SERIAL).unwrap();
        assert!(!rim.mask.get(38 + 24 * 80));
    }

    #[test]
    fn bad_config_is_refused() {
        let cfg = ShadowConfig {
            max_area_frac: 0.0,
            ..ShadowConfig::default()
        };
        assert!(shadow_filter(&RgbImage::new(4, 4), &cfg, Bands::SERIAL).is_err());
    }
}
