//! Highlight (specular) filter (§4): dark channel (3×3 min of the min channel), valley-emphasis
//! threshold with a floor and a maximum area, then specular-to-diffuse with the maximum diffuse
//! chromaticity propagated from neighbouring diffuse pixels, or the offset fallback.
//! Beyond §4 (`local`, off by default): a pixel is a candidate where every channel rises
//! `local_delta` above its local background (a grey opening) by nearly the same amount, as added
//! white light does; a candidate component stays if its edge is soft, as a reflection's lobe is,
//! and not a step, as a lamp, a sun patch or a wall's edge is, and if it peaks inside rather than
//! lying flat, as a lamp's diffuse pool on a matte floor does.

use serde::{Deserialize, Serialize};

use super::bands::{Bands, for_each_band_mut, map_bands};
use super::components::{Labels, label_8};
use super::morphology::dilate3;
use super::threshold::valley_emphasis;
use super::{FilterError, Mask};
use crate::sensors::RgbImage;

/// Parameters of §4 (defaults from its table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HighlightConfig {
    pub patch_radius_px: usize,
    pub t_floor: u8,
    pub max_mask_frac: f64,
    pub dark_px: u8,
    pub sat_px: u8,
    pub eps_lambda: f64,
    /// Local test instead of §4's global threshold (see the module doc). Off by default: in the
    /// simulator its masks reach IoU 0.49-0.54 (§4's finds none), but removing the lamps'
    /// highlights costs place recognition 1.5 points of recall@1.
    pub local: bool,
    /// Radius of the local background's opening, in pixels at 320 px width (scaled with the
    /// image, as are the other pixel sizes of the local test).
    pub local_radius_px: usize,
    /// Smallest rise (grey levels) of the weakest channel above its local background.
    pub local_delta: u8,
    /// Largest (max − min) of the per-channel rises, as a fraction of the max.
    pub max_delta_spread: f64,
    /// Largest median gradient (grey levels per pixel at 320 px width) of the min channel on a
    /// component's edge.
    pub max_edge_gradient: f64,
    /// Smallest median gradient (grey levels per pixel at 320 px width) of the min channel
    /// inside a component: a reflection's lobe peaks, a lamp's diffuse pool is flat.
    pub min_inside_gradient: f64,
    /// Fewest pixels (at 320 × 240) a kept component has.
    pub min_component_px: usize,
}

impl Default for HighlightConfig {
    fn default() -> Self {
        Self {
            patch_radius_px: 1,
            t_floor: 180,
            max_mask_frac: 0.15,
            dark_px: 20,
            sat_px: 250,
            eps_lambda: 0.03,
            local: false,
            local_radius_px: 48,
            local_delta: 50,
            max_delta_spread: 0.35,
            max_edge_gradient: 3.0,
            min_inside_gradient: 1.0,
            min_component_px: 30,
        }
    }
}

impl HighlightConfig {
    /// Refuses parameters outside their meaningful ranges.
    pub fn validate(&self) -> Result<(), FilterError> {
        let bad = |f: &str, why: &str| Err(FilterError::config(format!("highlight.{f}"), why));
        if self.patch_radius_px > 32 {
            return bad("patch_radius_px", "must be at most 32");
        }
        if !(self.max_mask_frac > 0.0 && self.max_mask_frac <= 1.0) {
            return bad("max_mask_frac", "must be in (0, 1]");
        }
        if !(0.0..1.0 / 3.0).contains(&self.eps_lambda) {
            return bad("eps_lambda", "must be in [0, 1/3)");
        }
        if self.local_radius_px > 256 {
            return bad("local_radius_px", "must be at most 256");
        }
        if !(0.0..=1.0).contains(&self.max_delta_spread) {
            return bad("max_delta_spread", "must be in [0, 1]");
        }
        for (f, v) in [
            ("max_edge_gradient", self.max_edge_gradient),
            ("min_inside_gradient", self.min_inside_gradient),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(f, "must be finite and non-negative");
            }
        }
        Ok(())
    }
}

/// Why the frame's highlight mask is empty, if it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HighlightVerdict {
    Highlights,
    NoThreshold,
    BelowFloor,
    MaskTooLarge,
    /// Local test: no candidate component rose like white light with a soft edge.
    NoneKept,
}

/// What the highlight filter did to one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HighlightReport {
    /// Valley-emphasis threshold t* of the dark channel (mask = D > t*).
    pub dark_threshold: Option<u8>,
    /// Top of the empty valley above t*, the level compared with `t_floor`.
    pub valley_top: Option<u8>,
    pub verdict: HighlightVerdict,
    pub components: usize,
    pub masked_px: usize,
    /// Masked pixels corrected by the chromatic model, and by the offset fallback.
    pub chromatic_px: usize,
    pub fallback_px: usize,
    pub pixels_changed: usize,
}

/// The filtered image, its highlight mask and the report.
#[derive(Debug, Clone, PartialEq)]
pub struct HighlightOutput {
    pub image: RgbImage,
    pub mask: Mask,
    pub report: HighlightReport,
}

/// §4 step 5, chromatic case: s = (max I − Λ·ΣI)/(1 − 3Λ), clamped to [0, min I].
pub fn specular_chromatic(px: [u8; 3], lambda_max: f64) -> f64 {
    let f = px.map(f64::from);
    let (mx, mn, sum) = (
        f[0].max(f[1]).max(f[2]),
        f[0].min(f[1]).min(f[2]),
        f[0] + f[1] + f[2],
    );
    ((mx - lambda_max * sum) / (1.0 - 3.0 * lambda_max)).clamp(0.0, mn)
}

/// §4 fallback: s = max(0, min I − m_ref).
pub fn specular_fallback(px: [u8; 3], m_ref: u8) -> f64 {
    f64::from(px[0].min(px[1]).min(px[2]).saturating_sub(m_ref))
}

/// Subtracts `s` from every channel, rounding to the nearest level.
fn remove(px: [u8; 3], s: f64) -> [u8; 3] {
    px.map(|c| (f64::from(c) - s).round().clamp(0.0, 255.0) as u8)
}

/// 1-D min filter of radius r (window clipped at the ends): van Herk/Gil-Werman, O(1) per sample.
pub fn min_filter_1d(src: &[u8], r: usize, out: &mut [u8], g: &mut Vec<u8>, hbuf: &mut Vec<u8>) {
    let n = src.len();
    if r == 0 || n < 2 {
        out[..n].copy_from_slice(src);
        return;
    }
    if r == 1 {
        min3(src, &mut out[..n]);
        return;
    }
    let k = 2 * r + 1;
    // Pad with 255 on both sides so clipped windows are plain windows; `g` holds the padded
    // row, then the running minima from each block's start, `hbuf` those from its end.
    let blocks = (n + 2 * r).div_ceil(k) * k;
    g.clear();
    g.resize(blocks, 255);
    g[r..r + n].copy_from_slice(src);
    hbuf.clear();
    hbuf.extend_from_slice(g);
    for (gb, hb) in g.chunks_exact_mut(k).zip(hbuf.chunks_exact_mut(k)) {
        for i in 1..k {
            gb[i] = gb[i].min(gb[i - 1]);
        }
        for i in (0..k - 1).rev() {
            hb[i] = hb[i].min(hb[i + 1]);
        }
    }
    // Window of padded positions [x, x + k − 1] for output x.
    for ((o, &a), &b) in out[..n]
        .iter_mut()
        .zip(&hbuf[..n])
        .zip(&g[k - 1..k - 1 + n])
    {
        *o = a.min(b);
    }
}

/// The radius-1 min filter (3 taps, clipped at the ends) of `src` (at least 2 samples).
fn min3(src: &[u8], out: &mut [u8]) {
    let n = src.len();
    out[0] = src[0].min(src[1]);
    out[n - 1] = src[n - 2].min(src[n - 1]);
    for (o, w) in out[1..n - 1].iter_mut().zip(src.windows(3)) {
        *o = w[0].min(w[1]).min(w[2]);
    }
}

/// Runs the highlight filter on `bands` bands; every band count gives the same output.
pub fn highlight_filter(
    img: &RgbImage,
    cfg: &HighlightConfig,
    bands: Bands,
) -> Result<HighlightOutput, FilterError> {
    cfg.validate()?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let raw = img.as_raw();
    let (found, mut report) = if cfg.local {
        local_mask(raw, w, h, cfg, bands)
    } else {
        let dark = dark_channel(raw, w, h, cfg.patch_radius_px, bands);
        global_mask(&dark, w, h, cfg, bands)
    };
    let Some((mask, labels)) = found else {
        return Ok(HighlightOutput {
            image: img.clone(),
            mask: Mask::empty(w, h),
            report,
        });
    };
    let (image, counts) = correct(raw, &mask, &labels, w, h, cfg, bands)?;
    report.masked_px = mask.iter().filter(|&&m| m != 0).count();
    [
        report.chromatic_px,
        report.fallback_px,
        report.pixels_changed,
    ] = counts;
    Ok(HighlightOutput {
        image,
        mask: Mask::from_bits(w, h, mask),
        report,
    })
}

/// A report with the given threshold fields and verdict, nothing corrected yet.
fn blank_report(t: Option<u8>, top: Option<u8>, verdict: HighlightVerdict) -> HighlightReport {
    HighlightReport {
        dark_threshold: t,
        valley_top: top,
        verdict,
        components: 0,
        masked_px: 0,
        chromatic_px: 0,
        fallback_px: 0,
        pixels_changed: 0,
    }
}

/// A highlight mask (0/1 per pixel) and its component labels, if the frame has highlights.
type Found = Option<(Vec<u8>, Labels)>;

/// §4 step 1: the min channel, then its (2r+1)² min filter.
fn dark_channel(raw: &[u8], w: usize, h: usize, r: usize, bands: Bands) -> Vec<u8> {
    let n = w * h;
    let mut mins = vec![0u8; n];
    for_each_band_mut(&mut mins, w.max(1), bands, |rows, out| {
        let px = &raw[rows.start * w * 3..rows.end * w * 3];
        for (m, p) in out.iter_mut().zip(px.chunks_exact(3)) {
            *m = p[0].min(p[1]).min(p[2]);
        }
    });
    min_filter_2d(&mins, w, h, r, bands)
}

/// The (2r+1)² min filter (window clipped at the border): van Herk rows, then a column pass.
fn min_filter_2d(src: &[u8], w: usize, h: usize, r: usize, bands: Bands) -> Vec<u8> {
    let n = w * h;
    let mut horiz = vec![0u8; n];
    for_each_band_mut(&mut horiz, w.max(1), bands, |rows, out| {
        let (mut g, mut hb) = (Vec::new(), Vec::new());
        for (v, row_out) in rows.zip(out.chunks_exact_mut(w)) {
            min_filter_1d(&src[v * w..(v + 1) * w], r, row_out, &mut g, &mut hb);
        }
    });
    let mut out = vec![0u8; n];
    for_each_band_mut(&mut out, w.max(1), bands, |rows, out| {
        for (v, row_out) in rows.zip(out.chunks_exact_mut(w)) {
            row_out.copy_from_slice(&horiz[v * w..(v + 1) * w]);
            for nv in v.saturating_sub(r)..(v + r + 1).min(h) {
                if nv != v {
                    for (o, &x) in row_out.iter_mut().zip(&horiz[nv * w..(nv + 1) * w]) {
                        *o = (*o).min(x);
                    }
                }
            }
        }
    });
    out
}

/// The grey-level opening (min filter, then max filter, both (2r+1)²): the local background
/// under bright structures narrower than the window.
fn opening(src: &[u8], w: usize, h: usize, r: usize, bands: Bands) -> Vec<u8> {
    max_filter_2d(&min_filter_2d(src, w, h, r, bands), w, h, r, bands)
}

/// The (2r+1)² max filter, clipped at the borders: the min filter of the inverted image.
pub(super) fn max_filter_2d(src: &[u8], w: usize, h: usize, r: usize, bands: Bands) -> Vec<u8> {
    let inv: Vec<u8> = src.iter().map(|&x| 255 - x).collect();
    let mut out = min_filter_2d(&inv, w, h, r, bands);
    for x in &mut out {
        *x = 255 - *x;
    }
    out
}

/// The grey-level closing (max filter, then min filter, both (2r+1)²): fills dark lines.
fn closing(src: &[u8], w: usize, h: usize, r: usize, bands: Bands) -> Vec<u8> {
    min_filter_2d(&max_filter_2d(src, w, h, r, bands), w, h, r, bands)
}

/// Opening of radius ≈ `r` px computed on a `COARSE`× min-pooled copy and read back by
/// nearest neighbour: a cheap background under bright structures narrower than ~2r.
fn coarse_opening(src: &[u8], w: usize, h: usize, r: usize) -> Vec<u8> {
    let (cw, ch) = (w.div_ceil(COARSE), h.div_ceil(COARSE));
    let mut small = vec![255u8; cw * ch];
    for v in 0..h {
        let row = &src[v * w..(v + 1) * w];
        let dst = &mut small[v / COARSE * cw..(v / COARSE + 1) * cw];
        for (u, &x) in row.iter().enumerate() {
            let d = &mut dst[u / COARSE];
            *d = (*d).min(x);
        }
    }
    let opened = opening(&small, cw, ch, r.div_ceil(COARSE), Bands::SERIAL);
    let mut out = vec![0u8; w * h];
    for (v, row) in out.chunks_exact_mut(w.max(1)).enumerate() {
        let srow = &opened[v / COARSE * cw..(v / COARSE + 1) * cw];
        for (u, o) in row.iter_mut().enumerate() {
            *o = srow[u / COARSE];
        }
    }
    out
}

/// Radius (px) of the closing that fills grout lines before the local test.
const CLOSE_RADIUS_PX: usize = 2;
/// Downsampling factor of the local background.
const COARSE: usize = 4;

/// The min filter erodes a highlight by r_p; dilating the mask back by r_p restores its
/// extent, so its still-specular rim is corrected and not taken as a diffuse source.
fn dilate_back(
    mut mask: Vec<u8>,
    w: usize,
    h: usize,
    cfg: &HighlightConfig,
    bands: Bands,
) -> Vec<u8> {
    for _ in 0..cfg.patch_radius_px {
        mask = dilate3(&mask, w, h, bands);
    }
    mask
}

/// §4 step 2: valley-emphasis threshold of the dark channel's histogram, with the floor and
/// the maximum area; the mask is dilated back by r_p.
fn global_mask(
    dark: &[u8],
    w: usize,
    h: usize,
    cfg: &HighlightConfig,
    bands: Bands,
) -> (Found, HighlightReport) {
    let n = w * h;
    let mut hist = [0u64; 256];
    for part in map_bands(h, bands, |rows| {
        let mut hh = [0u64; 256];
        for &d in &dark[rows.start * w..rows.end * w] {
            hh[d as usize] += 1;
        }
        hh
    }) {
        for (a, b) in hist.iter_mut().zip(part.iter()) {
            *a += b;
        }
    }
    let t = valley_emphasis(&hist).map(|t| t as u8);
    let masked_px = t.map_or(0, |t| hist[t as usize + 1..].iter().sum::<u64>() as usize);
    // Every level in the empty valley above t* gives the same mask, so the floor is checked
    // against the valley's top (one below the dimmest masked level), not its bottom.
    let valley_top = t.map(|t| {
        (t as usize + 1..256)
            .find(|&i| hist[i] > 0)
            .map_or(255, |i| i - 1) as u8
    });
    let verdict = match (t, valley_top) {
        (None, _) | (_, None) => HighlightVerdict::NoThreshold,
        (Some(_), Some(top)) if top < cfg.t_floor => HighlightVerdict::BelowFloor,
        _ if masked_px as f64 > cfg.max_mask_frac * n as f64 => HighlightVerdict::MaskTooLarge,
        _ => HighlightVerdict::Highlights,
    };
    let mut report = blank_report(t, valley_top, verdict);
    let (Some(t), HighlightVerdict::Highlights) = (t, verdict) else {
        return (None, report);
    };
    let mask: Vec<u8> = dark.iter().map(|&d| u8::from(d > t)).collect();
    let mask = dilate_back(mask, w, h, cfg, bands);
    let labels = label_8(&mask, w, h, bands);
    report.components = labels.count;
    (Some((mask, labels)), report)
}

/// Local test (see the module doc). It runs on a copy shrunk by an integer factor to about
/// [`LOCAL_REFERENCE_WIDTH_PX`] wide (box means), and the kept mask is scaled back.
fn local_mask(
    raw: &[u8],
    w: usize,
    h: usize,
    cfg: &HighlightConfig,
    bands: Bands,
) -> (Found, HighlightReport) {
    let n = w * h;
    let f = ((w as f64 / LOCAL_REFERENCE_WIDTH_PX).round() as usize).max(1);
    let (sw, sh) = (w / f, h / f);
    let mask = if f == 1 || sw == 0 || sh == 0 {
        local_kept(raw, w, h, cfg, bands)
    } else {
        let small = local_kept(&shrink(raw, w, sw, sh, f), sw, sh, cfg, bands);
        let mut mask = vec![0u8; n];
        for (v, row) in mask.chunks_exact_mut(w).enumerate() {
            let src = &small[(v / f).min(sh - 1) * sw..][..sw];
            for (chunk, &m) in row
                .chunks_mut(f)
                .zip(src.iter().chain(std::iter::repeat(&src[sw - 1])))
            {
                chunk.fill(m);
            }
        }
        mask
    };
    let labels = label_8(&mask, w, h, bands);
    let masked = mask.iter().filter(|&&m| m != 0).count();
    let verdict = if masked == 0 {
        HighlightVerdict::NoneKept
    } else if masked as f64 > cfg.max_mask_frac * n as f64 {
        HighlightVerdict::MaskTooLarge
    } else {
        HighlightVerdict::Highlights
    };
    let mut report = blank_report(None, None, verdict);
    report.components = labels.count;
    let found = (verdict == HighlightVerdict::Highlights).then_some((mask, labels));
    (found, report)
}

/// The `sw`×`sh` image of the means of `f`×`f` blocks of RGB image `raw` (`w` wide).
fn shrink(raw: &[u8], w: usize, sw: usize, sh: usize, f: usize) -> Vec<u8> {
    let mut out = vec![0u8; sw * sh * 3];
    let half = (f * f / 2) as u32;
    let cells = (0..sh).flat_map(|sv| (0..sw).map(move |su| (su, sv)));
    for ((su, sv), o) in cells.zip(out.chunks_exact_mut(3)) {
        let mut sum = [0u32; 3];
        for v in sv * f..(sv + 1) * f {
            for px in raw[(v * w + su * f) * 3..(v * w + (su + 1) * f) * 3].chunks_exact(3) {
                for c in 0..3 {
                    sum[c] += u32::from(px[c]);
                }
            }
        }
        for c in 0..3 {
            o[c] = ((sum[c] + half) / (f * f) as u32) as u8;
        }
    }
    out
}

/// The local test's kept mask (0/1) of a `w`×`h` RGB image, its sizes scaled from 320 px width.
fn local_kept(raw: &[u8], w: usize, h: usize, cfg: &HighlightConfig, bands: Bands) -> Vec<u8> {
    let n = w * h;
    let scale = w as f64 / LOCAL_REFERENCE_WIDTH_PX;
    let scaled = |px: usize| ((px as f64 * scale).round() as usize).max(1);
    // Close each channel first, so grout lines and thin dark edges neither split a highlight
    // nor pull the background down.
    let closed: [Vec<u8>; 3] = [0, 1, 2].map(|c| {
        let plane: Vec<u8> = raw.iter().skip(c).step_by(3).copied().collect();
        closing(&plane, w, h, scaled(CLOSE_RADIUS_PX), bands)
    });
    let rise: [Vec<i16>; 3] = [0, 1, 2].map(|c| {
        let bg = coarse_opening(&closed[c], w, h, scaled(cfg.local_radius_px));
        closed[c]
            .iter()
            .zip(&bg)
            .map(|(&x, &b)| i16::from(x) - i16::from(b))
            .collect()
    });
    let delta = i16::from(cfg.local_delta);
    let mask: Vec<u8> = (0..n)
        .map(|p| {
            let d = [rise[0][p], rise[1][p], rise[2][p]];
            let (lo, hi) = (d[0].min(d[1]).min(d[2]), d[0].max(d[1]).max(d[2]));
            u8::from(lo >= delta && f64::from(hi - lo) <= cfg.max_delta_spread * f64::from(hi))
        })
        .collect();
    drop(rise);
    let min_channel: Vec<u8> = (0..n)
        .map(|p| closed[0][p].min(closed[1][p]).min(closed[2][p]))
        .collect();
    drop(closed);
    let labels = label_8(&mask, w, h, bands);
    let near = dilate3(&mask, w, h, bands);
    let (edges, insides) = component_gradients(&labels, &near, &min_channel);
    let min_px = (cfg.min_component_px as f64 * scale * scale).round() as usize;
    let (max_edge, min_inside) = (
        cfg.max_edge_gradient / scale,
        cfg.min_inside_gradient / scale,
    );
    let keep: Vec<bool> = edges
        .into_iter()
        .zip(insides)
        .enumerate()
        .map(|(l, (mut edge, mut inside))| {
            l != 0
                && inside.len() >= min_px
                && median_f32(&mut edge) <= max_edge
                && median_f32(&mut inside) >= min_inside
        })
        .collect();
    mask.iter()
        .zip(&labels.labels)
        .map(|(&m, &l)| m & u8::from(keep[l as usize]))
        .collect()
}

/// Image width at which the local test's pixel sizes and gradient are given.
const LOCAL_REFERENCE_WIDTH_PX: f64 = 320.0;

/// The Sobel gradient magnitudes (grey levels per pixel) of `img` per component: on its edge
/// (the pixels whose 3×3 neighbourhood, the outside of the image counting as background, holds
/// the component and something else) and on its own pixels. Only pixels where `near` (the
/// mask's 3×3 dilation) is set can be either. Index 0 (background) stays empty.
fn component_gradients(labels: &Labels, near: &[u8], img: &[u8]) -> (Vec<Vec<f32>>, Vec<Vec<f32>>) {
    let (w, h) = (labels.width, labels.height);
    let mut edge = vec![Vec::new(); labels.count + 1];
    let mut inside = vec![Vec::new(); labels.count + 1];
    let at = |u: usize, v: usize| f32::from(img[v * w + u]);
    let mut seen = [0u32; 9];
    for v in 0..h {
        for u in 0..w {
            if near[v * w + u] == 0 {
                continue;
            }
            let mut k = 0;
            for y in [v.wrapping_sub(1), v, v + 1] {
                for x in [u.wrapping_sub(1), u, u + 1] {
                    // wrapping_sub(1) of 0 is past the end as well: both read as outside.
                    seen[k] = if x < w && y < h {
                        labels.labels[y * w + x]
                    } else {
                        0
                    };
                    k += 1;
                }
            }
            let own = seen[4];
            let uniform = seen.iter().all(|&l| l == own);
            let (ul, ur) = (u.saturating_sub(1), (u + 1).min(w - 1));
            let (vu, vd) = (v.saturating_sub(1), (v + 1).min(h - 1));
            let gx = (at(ur, vu) + 2.0 * at(ur, v) + at(ur, vd))
                - (at(ul, vu) + 2.0 * at(ul, v) + at(ul, vd));
            let gy = (at(ul, vd) + 2.0 * at(u, vd) + at(ur, vd))
                - (at(ul, vu) + 2.0 * at(u, vu) + at(ur, vu));
            let g = (gx * gx + gy * gy).sqrt() / 8.0;
            if own != 0 {
                inside[own as usize].push(g);
            }
            if uniform {
                continue;
            }
            for (i, &l) in seen.iter().enumerate() {
                if l != 0 && !seen[..i].contains(&l) {
                    edge[l as usize].push(g);
                }
            }
        }
    }
    (edge, inside)
}

/// The lower median of `v` (reordered), or infinity for none.
fn median_f32(v: &mut [f32]) -> f64 {
    if v.is_empty() {
        return f64::INFINITY;
    }
    let mid = (v.len() - 1) / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f32::total_cmp);
    f64::from(*m)
}

/// §4 steps 3–5 on the masked pixels: Λ_max from diffuse neighbours spread by BFS, m_ref per
/// component, then specular-to-diffuse; returns the image and [chromatic, fallback, changed].
fn correct(
    raw: &[u8],
    mask: &[u8],
    labels: &Labels,
    w: usize,
    h: usize,
    cfg: &HighlightConfig,
    bands: Bands,
) -> Result<(RgbImage, [usize; 3]), FilterError> {
    let n = w * h;
    // Steps 3–4: sources are unmasked, not dark, not clipped; Λ_max spreads into the mask by BFS.
    let is_source = |p: usize| {
        let px = &raw[p * 3..p * 3 + 3];
        mask[p] == 0
            && u32::from(px[0]) + u32::from(px[1]) + u32::from(px[2]) >= 3 * u32::from(cfg.dark_px)
            && px.iter().all(|&c| c < cfg.sat_px)
    };
    let sigma_max = |p: usize| {
        let px = &raw[p * 3..p * 3 + 3];
        let sum = f64::from(px[0]) + f64::from(px[1]) + f64::from(px[2]);
        f64::from(px[0].max(px[1]).max(px[2])) / sum
    };
    let mut lambda = vec![f64::NAN; n];
    let mut frontier = Vec::new();
    let mut src_hist = vec![[0u32; 256]; labels.count + 1];
    let mut src_seen = vec![0u32; n];
    for p in 0..n {
        if mask[p] == 0 {
            continue;
        }
        let (u, v) = (p % w, p / w);
        let l = labels.labels[p];
        for q in neighbours(u, v, w, h) {
            if is_source(q) {
                if lambda[p].is_nan() {
                    lambda[p] = sigma_max(q);
                }
                if src_seen[q] != l {
                    src_seen[q] = l;
                    let px = &raw[q * 3..q * 3 + 3];
                    src_hist[l as usize][px[0].min(px[1]).min(px[2]) as usize] += 1;
                }
            }
        }
        if !lambda[p].is_nan() {
            frontier.push(p);
        }
    }
    drop(src_seen);
    let mut next = Vec::new();
    while !frontier.is_empty() {
        next.clear();
        for &p in &frontier {
            for q in neighbours(p % w, p / w, w, h) {
                if mask[q] != 0 && lambda[q].is_nan() {
                    lambda[q] = lambda[p];
                    next.push(q);
                }
            }
        }
        std::mem::swap(&mut frontier, &mut next);
    }
    // m_ref per component: median min channel of its sources, else of all sources, else of all.
    let global = {
        let mut gh = [0u32; 256];
        for p in 0..n {
            if is_source(p) {
                let px = &raw[p * 3..p * 3 + 3];
                gh[px[0].min(px[1]).min(px[2]) as usize] += 1;
            }
        }
        if gh.iter().all(|&c| c == 0) {
            for px in raw.chunks_exact(3) {
                gh[px[0].min(px[1]).min(px[2]) as usize] += 1;
            }
        }
        median(&gh)
    };
    let m_ref: Vec<u8> = src_hist
        .iter()
        .map(|hh| {
            if hh.iter().any(|&c| c > 0) {
                median(hh)
            } else {
                global
            }
        })
        .collect();
    // Step 5: specular-to-diffuse per masked pixel.
    let mut out = raw.to_vec();
    let third = 1.0 / 3.0;
    let counts = std::sync::Mutex::new([0usize; 3]);
    for_each_band_mut(&mut out, w * 3, bands, |rows, px| {
        let base = rows.start * w;
        let mut c = [0usize; 3];
        for (i, p) in px.chunks_exact_mut(3).enumerate() {
            let g = base + i;
            if mask[g] == 0 {
                continue;
            }
            let pix = [p[0], p[1], p[2]];
            let lam = lambda[g];
            let clipped = pix.iter().any(|&x| x >= cfg.sat_px);
            let s = if !clipped && lam.is_finite() && lam >= third + cfg.eps_lambda {
                c[0] += 1;
                specular_chromatic(pix, lam)
            } else {
                c[1] += 1;
                specular_fallback(pix, m_ref[labels.labels[g] as usize])
            };
            let q = remove(pix, s);
            if q != pix {
                c[2] += 1;
            }
            p.copy_from_slice(&q);
        }
        if let Ok(mut t) = counts.lock() {
            for k in 0..3 {
                t[k] += c[k];
            }
        }
    });
    let counts = counts.into_inner().unwrap_or([0; 3]);
    let image = RgbImage::from_raw(w as u32, h as u32, out)
        .ok_or_else(|| FilterError::config("image", "buffer does not match its size"))?;
    Ok((image, counts))
}

/// The in-image 8-neighbours of (u, v), as pixel indices, in a fixed order.
fn neighbours(u: usize, v: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    [
        (-1isize, -1isize),
        (0, -1),
        (1, -1),
        (-1, 0),
        (1, 0),
        (-1, 1),
        (0, 1),
        (1, 1),
    ]
    .into_iter()
    .filter_map(move |(du, dv)| {
        let (nu, nv) = (u as isize + du, v as isize + dv);
        (nu >= 0 && nv >= 0 && (nu as usize) < w && (nv as usize) < h)
            .then(|| nv as usize * w + nu as usize)
    })
}

/// The lower median of a 256-bin histogram (0 if empty).
fn median(h: &[u32; 256]) -> u8 {
    let total: u64 = h.iter().map(|&c| u64::from(c)).sum();
    let mut acc = 0u64;
    for (i, &c) in h.iter().enumerate() {
        acc += u64::from(c);
        if 2 * acc >= total && total > 0 {
            return i as u8;
        }
    }
    0
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn worked_chromatic_and_fallback() {
        let px = [230, 140, 80];
        let lam = 180.0 / 300.0;
        let s = specular_chromatic(px, lam);
        assert!((s - 50.0).abs() < 1e-9);
        assert_eq!(remove(px, s), [180, 90, 30]);
        let s = specular_fallback([250, 248, 245], 120);
        assert_eq!(s, 125.0);
        assert_eq!(remove([250, 248, 245], s), [125, 123, 120]);
    }

    #[test]
    fn worked_dark_channel_1d() {
        let mut out = [0u8; 5];
        min_filter_1d(
            &[180, 245, 235, 60, 20],
            1,
            &mut out,
            &mut Vec::new(),
            &mut Vec::new(),
        );
        assert_eq!(out, [180, 180, 60, 20, 20]);
        let src: Vec<u8> = (0..50u32).map(|i| ((i * 97) % 251) as u8).collect();
        for r in [0, 1, 2, 3, 4, 5, 12, 24, 49, 60] {
            let mut got = vec![0u8; src.len()];
            min_filter_1d(&src, r, &mut got, &mut Vec::new(), &mut Vec::new());
            for (x, &g) in got.iter().enumerate() {
                let lo = x.saturating_sub(r);
                let hi = (x + r + 1).min(src.len());
                assert_eq!(g, *src[lo..hi].iter().min().unwrap(), "r {r} x {x}");
            }
        }
    }

    fn wall_with_spot(spot: bool) -> RgbImage {
        RgbImage::from_fn(120, 90, |u, v| {
            let d2 = (u as i32 - 60).pow(2) + (v as i32 - 45).pow(2);
            let base = [160.0, 140.0, 125.0];
            let ws = if spot && d2 < 100 { 85.0 } else { 0.0 };
            let shade = 0.9 + 0.1 * ((u + v) % 7) as f64 / 7.0;
            Rgb(base.map(|c: f64| (c * shade + ws).round().min(255.0) as u8))
        })
    }

    #[test]
    fn spot_is_found_and_removed() {
        let img = wall_with_spot(true);
        let out = highlight_filter(&img, &HighlightConfig::default(), Bands::SERIAL).unwrap();
        assert_eq!(
            out.report.verdict,
            HighlightVerdict::Highlights,
            "{:?}",
            out.report
        );
        assert!(
            out.mask.count() > 100 && out.mask.count() < 320,
            "{}",
            out.mask.count()
        );
        let centre = out.image.get_pixel(60, 45).0;
        assert!(centre[2] < 135, "{centre:?}");
        assert!(out.report.chromatic_px > 0);
        assert_eq!(
            highlight_filter(&img, &HighlightConfig::default(), Bands::new(3)).unwrap(),
            out
        );
    }

    #[test]
    fn frames_without_highlights_get_an_empty_mask() {
        let img = wall_with_spot(false);
        let out = highlight_filter(&img, &HighlightConfig::default(), Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 0);
        assert_eq!(out.image, img);
        let white = RgbImage::from_pixel(40, 30, Rgb([240, 240, 240]));
        assert_eq!(
            highlight_filter(&white, &HighlightConfig::default(), Bands::SERIAL)
                .unwrap()
                .mask
                .count(),
            0
        );
        let black = RgbImage::new(40, 30);
        assert_eq!(
            highlight_filter(&black, &HighlightConfig::default(), Bands::SERIAL)
                .unwrap()
                .mask
                .count(),
            0
        );
        assert!(
            highlight_filter(
                &RgbImage::new(0, 0),
                &HighlightConfig::default(),
                Bands::SERIAL
            )
            .is_ok()
        );
    }

    /// A brown tiled floor, 320×240 (dark grout every 16 px), plus `add` × `profile(d)` at
    /// distance d (px) from the centre.
    fn floor_with(add: [f64; 3], profile: impl Fn(f64) -> f64) -> RgbImage {
        RgbImage::from_fn(320, 240, |u, v| {
            let d = (f64::from(u) - 160.0).hypot(f64::from(v) - 120.0);
            let grout = u % 16 == 0 || v % 16 == 0;
            let base = if grout {
                [90.0, 65.0, 55.0]
            } else {
                [150.0, 112.0, 94.0]
            };
            let shade = 0.9 + 0.1 * ((u * 3 + v) % 5) as f64 / 5.0;
            let k = profile(d);
            Rgb([0, 1, 2].map(|c| (base[c] * shade + add[c] * k).round().min(255.0) as u8))
        })
    }

    /// A reflection's lobe: a Gaussian of σ = 24 px.
    fn lobe(d: f64) -> f64 {
        (-d * d / (2.0 * 24.0 * 24.0)).exp()
    }

    /// The defaults with the local test on.
    fn local() -> HighlightConfig {
        HighlightConfig {
            local: true,
            ..HighlightConfig::default()
        }
    }

    #[test]
    fn local_white_lobe_on_a_coloured_floor_is_found() {
        let img = floor_with([110.0; 3], lobe);
        let cfg = local();
        let out = highlight_filter(&img, &cfg, Bands::SERIAL).unwrap();
        assert_eq!(out.report.verdict, HighlightVerdict::Highlights);
        // The lobe adds ≥ 50 within 30.2 px of the centre: 2865 px.
        let n = out.mask.count();
        assert!((2000..=3700).contains(&n), "{n}");
        assert!(out.mask.get(120 * 320 + 160));
        assert!(!out.mask.get(10 * 320 + 10));
        assert_eq!(highlight_filter(&img, &cfg, Bands::new(4)).unwrap(), out);
    }

    #[test]
    fn local_brighter_lobe_of_another_colour_is_rejected() {
        let img = floor_with([120.0, 70.0, 55.0], lobe);
        let out = highlight_filter(&img, &local(), Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 0, "{:?}", out.report);
        assert_eq!(out.report.verdict, HighlightVerdict::NoneKept);
        assert_eq!(out.image, img);
    }

    #[test]
    fn local_white_patch_with_a_step_edge_is_rejected() {
        // A lamp, a sun patch or a lit wall beside a dark one: white, but a step.
        let img = floor_with([110.0; 3], |d| if d < 20.0 { lobe(d) } else { 0.0 });
        let out = highlight_filter(&img, &local(), Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 0, "{:?}", out.report);
        let any_edge = HighlightConfig {
            max_edge_gradient: f64::MAX,
            ..local()
        };
        let out = highlight_filter(&img, &any_edge, Bands::SERIAL).unwrap();
        assert!(out.mask.count() > 1000, "{:?}", out.report);
    }

    #[test]
    fn local_flat_white_pool_is_rejected() {
        // A lamp's diffuse pool on a matte floor: a soft edge, but flat inside.
        let pool = |d: f64| ((45.0 - d) / 25.0).clamp(0.0, 1.0);
        let img = floor_with([70.0; 3], pool);
        let out = highlight_filter(&img, &local(), Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 0, "{:?}", out.report);
        let flat_too = HighlightConfig {
            min_inside_gradient: 0.0,
            ..local()
        };
        let out = highlight_filter(&img, &flat_too, Bands::SERIAL).unwrap();
        assert!(out.mask.count() > 1000, "{:?}", out.report);
    }

    #[test]
    fn local_floor_without_highlights_gives_an_empty_mask() {
        let img = floor_with([0.0; 3], lobe);
        let out = highlight_filter(&img, &local(), Bands::SERIAL).unwrap();
        assert_eq!(out.mask.count(), 0, "{:?}", out.report);
        assert_eq!(out.image, img);
    }

    #[test]
    fn local_test_takes_images_smaller_than_its_windows() {
        for (w, h) in [(1, 1), (3, 2), (7, 1), (1, 9), (5, 5)] {
            let img =
                RgbImage::from_fn(w, h, |u, v| Rgb([200 + (u % 3) as u8, 150, 120 + v as u8]));
            let out = highlight_filter(&img, &local(), Bands::SERIAL).unwrap();
            assert_eq!(
                highlight_filter(&img, &local(), Bands::new(3)).unwrap(),
                out
            );
        }
    }

    #[test]
    fn global_path_still_reachable() {
        let cfg = HighlightConfig {
            local: false,
            ..HighlightConfig::default()
        };
        let out = highlight_filter(&wall_with_spot(true), &cfg, Bands::SERIAL).unwrap();
        assert_eq!(out.report.verdict, HighlightVerdict::Highlights);
        assert!(out.report.dark_threshold.is_some());
    }
}
