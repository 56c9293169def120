//! Writes PNGs for looking at the illumination filters: per chosen frame of the default world's
//! `static` run, one composite with the RGB, the truth and predicted shadow masks, and the truth
//! and predicted highlight masks (masks drawn as tinted overlays on the RGB), and prints the
//! contrast of each frame's truth shadow against a ring around it. With `--tum DIR` it also
//! writes the overlays of every `--step`-th PNG in DIR (real frames, no truth).
//!
//! Run: `cargo run --release --example vision_dump -- --seed 1 --sun 10 --out /tmp/vis`

use anyhow::{Context, Result};
use clap::Parser;
use dikslam::sensors::{RgbImage, decode_rgb};
use dikslam::sim::{Resolution, Scenario, ScenarioKind, SimOptions, SunSetting};
use dikslam::vision::filters::{FilterConfig, Filtered, filter_frame};
use image::Rgb;
use std::path::PathBuf;

#[derive(Parser, Debug)]
struct Args {
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Sun time of day in hours; negative = sun off.
    #[arg(long, default_value_t = 10.0)]
    sun: f64,
    #[arg(long, default_value_t = 12)]
    step: usize,
    /// How many frames to write (the ones with the most truth shadow, then highlight).
    #[arg(long, default_value_t = 4)]
    top: usize,
    #[arg(long, default_value = "/tmp/vis")]
    out: PathBuf,
    #[arg(long, default_value = "320x240")]
    resolution: String,
    /// Write these frame indices instead of the top ones.
    #[arg(long, value_delimiter = ',')]
    frames: Vec<usize>,
    /// Lamps off.
    #[arg(long)]
    no_lamps: bool,
    /// A directory of real PNG frames to filter too.
    #[arg(long)]
    tum: Option<PathBuf>,
    /// Filter configuration JSON (missing fields default).
    #[arg(long)]
    filters: Option<PathBuf>,
    /// Choose the frames where the shadow filter masks the most pixels outside the truth.
    #[arg(long)]
    worst_false_shadow: bool,
}

/// Blends `colour` into `img` where `mask` is set.
fn overlay(img: &RgbImage, mask: &[u8], colour: [u8; 3]) -> RgbImage {
    let mut out = img.clone();
    for (p, &m) in out.pixels_mut().zip(mask) {
        if m != 0 {
            for (v, &c) in p.0.iter_mut().zip(&colour) {
                *v = ((u16::from(*v) + 2 * u16::from(c)) / 3) as u8;
            }
        }
    }
    out
}

/// Tiles images left to right, rows of `cols`.
fn grid(tiles: &[RgbImage], cols: usize) -> RgbImage {
    let (w, h) = (tiles[0].width(), tiles[0].height());
    let rows = tiles.len().div_ceil(cols) as u32;
    let mut out = RgbImage::from_pixel(w * cols as u32, h * rows, Rgb([0, 0, 0]));
    for (k, t) in tiles.iter().enumerate() {
        let (ox, oy) = ((k % cols) as u32 * w, (k / cols) as u32 * h);
        for (x, y, p) in t.enumerate_pixels() {
            out.put_pixel(ox + x, oy + y, *p);
        }
    }
    out
}

fn composite(rgb: &RgbImage, f: &Filtered, truth: Option<(&[u8], &[u8])>) -> RgbImage {
    let mut tiles = vec![rgb.clone(), f.image.clone()];
    if let Some((ts, th)) = truth {
        tiles.push(overlay(rgb, ts, [255, 0, 0]));
        tiles.push(overlay(rgb, th, [0, 0, 255]));
    }
    tiles.push(overlay(rgb, f.shadow_mask.bits(), [0, 255, 0]));
    tiles.push(overlay(rgb, f.highlight_mask.bits(), [255, 255, 0]));
    grid(&tiles, 2)
}

/// Mean RGB over the truth pixels and over a 3..8 px ring of non-truth pixels around them.
fn contrast(rgb: &RgbImage, truth: &[u8]) -> Option<([f64; 3], [f64; 3])> {
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let (mut a, mut na, mut b, mut nb) = ([0.0; 3], 0.0, [0.0; 3], 0.0);
    let raw = rgb.as_raw();
    for v in 0..h {
        for u in 0..w {
            let p = v * w + u;
            if truth[p] != 0 {
                for c in 0..3 {
                    a[c] += f64::from(raw[p * 3 + c]);
                }
                na += 1.0;
                continue;
            }
            // Chebyshev distance to the nearest truth pixel, up to 8.
            let mut d = 99;
            'o: for r in 1..=8usize {
                for dv in -(r as isize)..=r as isize {
                    for du in -(r as isize)..=r as isize {
                        let (x, y) = (u as isize + du, v as isize + dv);
                        if x >= 0
                            && y >= 0
                            && (x as usize) < w
                            && (y as usize) < h
                            && truth[y as usize * w + x as usize] != 0
                        {
                            d = r;
                            break 'o;
                        }
                    }
                }
            }
            if (3..=8).contains(&d) {
                for c in 0..3 {
                    b[c] += f64::from(raw[p * 3 + c]);
                }
                nb += 1.0;
            }
        }
    }
    (na > 0.0 && nb > 0.0).then(|| (a.map(|x| x / na), b.map(|x| x / nb)))
}

fn main() -> Result<()> {
    let args = Args::parse();
    std::fs::create_dir_all(&args.out)?;
    let cfg: FilterConfig = match &args.filters {
        Some(p) => serde_json::from_str(&std::fs::read_to_string(p)?)?,
        None => FilterConfig::default(),
    };
    let opts = SimOptions {
        seed: args.seed,
        resolution: args.resolution.parse::<Resolution>()?,
        sun: if args.sun < 0.0 {
            SunSetting::Off
        } else {
            SunSetting::TimeOfDay(args.sun)
        },
        lamps_on: !args.no_lamps,
        ..SimOptions::default()
    };
    let run = Scenario::new(ScenarioKind::Static, &opts)?;
    let mut scored = Vec::new();
    for f in run.frames().step_by(if args.frames.is_empty() {
        args.step.max(1)
    } else {
        usize::MAX
    }) {
        let f = f?;
        let s = if args.worst_false_shadow {
            let rgb = f.frame.rgb.as_ref().context("no rgb")?;
            let out = filter_frame(rgb, &cfg)?;
            out.shadow_mask
                .bits()
                .iter()
                .zip(f.shadow_mask.as_raw())
                .filter(|(o, t)| **o != 0 && **t == 0)
                .count()
        } else {
            f.shadow_mask.as_raw().iter().filter(|&&m| m != 0).count()
        };
        let h = f
            .highlight_mask
            .as_raw()
            .iter()
            .filter(|&&m| m != 0)
            .count();
        scored.push((f.index, s, h));
    }
    let mut by_s = scored.clone();
    by_s.sort_by_key(|x| std::cmp::Reverse(x.1));
    let mut by_h = scored.clone();
    by_h.sort_by_key(|x| std::cmp::Reverse(x.2));
    let mut chosen: Vec<usize> = by_s.iter().take(args.top).map(|x| x.0).collect();
    chosen.extend(by_h.iter().take(args.top).map(|x| x.0));
    if !args.frames.is_empty() {
        chosen = args.frames.clone();
    }
    chosen.sort_unstable();
    chosen.dedup();
    let tag = format!("s{}_sun{}", args.seed, args.sun);
    for f in run.frames() {
        let f = f?;
        if !chosen.contains(&f.index) {
            continue;
        }
        let rgb = f.frame.rgb.as_ref().context("no rgb")?;
        let out = filter_frame(rgb, &cfg)?;
        let (ts, th) = (f.shadow_mask.as_raw(), f.highlight_mask.as_raw());
        let n = ts.len() as f64;
        let count = |m: &[u8]| m.iter().filter(|&&x| x != 0).count();
        let inter = |a: &[u8], b: &[u8]| {
            a.iter()
                .zip(b)
                .filter(|(x, y)| **x != 0 && **y != 0)
                .count()
        };
        println!(
            "{tag} frame {}: truth shadow {:.2} %, ours {:.2} %, ∩ {:.2} %; truth highlight {:.2} %, ours {:.2} %, ∩ {:.2} %",
            f.index,
            100.0 * count(ts) as f64 / n,
            100.0 * out.shadow_mask.count() as f64 / n,
            100.0 * inter(ts, out.shadow_mask.bits()) as f64 / n,
            100.0 * count(th) as f64 / n,
            100.0 * out.highlight_mask.count() as f64 / n,
            100.0 * inter(th, out.highlight_mask.bits()) as f64 / n,
        );
        if let Some((a, b)) = contrast(rgb, ts) {
            println!(
                "    truth shadow mean {:.0?} vs ring {:.0?}: intensity ratio {:.2}",
                a,
                b,
                (a[0] + a[1] + a[2]) / (b[0] + b[1] + b[2])
            );
        }
        if let Some((a, b)) = contrast(rgb, th) {
            println!("    truth highlight mean {:.0?} vs ring {:.0?}", a, b);
        }
        if let Some(r) = &out.shadow {
            println!(
                "    shadow report: t {:?}, candidates {}, comps {:?}",
                r.ndi_threshold,
                r.candidate_px,
                r.components
                    .iter()
                    .map(|c| (
                        c.area_px,
                        c.ring_px,
                        c.lit_ring_px,
                        c.mean_intensity.round(),
                        c.ring_mean_intensity.round(),
                        format!("{:?}", c.decision)
                    ))
                    .collect::<Vec<_>>()
            );
        }
        if let Some(r) = &out.highlight {
            println!(
                "    highlight report: t {:?} top {:?} {:?} masked {}",
                r.dark_threshold, r.valley_top, r.verdict, r.masked_px
            );
        }
        composite(rgb, &out, Some((ts, th)))
            .save(args.out.join(format!("{tag}_f{:04}.png", f.index)))?;
    }
    if let Some(dir) = &args.tum {
        let mut paths: Vec<_> = std::fs::read_dir(dir)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
            .collect();
        paths.sort();
        for (k, p) in paths.iter().enumerate().step_by(args.step.max(1)) {
            let rgb = decode_rgb(&std::fs::read(p)?)?;
            let out = filter_frame(&rgb, &cfg)?;
            println!(
                "tum {k}: shadow {:.2} %, highlight {:.2} %",
                100.0 * out.shadow_mask.count() as f64 / (rgb.width() * rgb.height()) as f64,
                100.0 * out.highlight_mask.count() as f64 / (rgb.width() * rgb.height()) as f64
            );
            composite(&rgb, &out, None).save(args.out.join(format!("tum_{k:04}.png")))?;
        }
    }
    Ok(())
}
