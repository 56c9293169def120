//! The banded (parallel) filters give bit-identical output to the serial path, on the real TUM
//! frames and on synthetic frames with shadows and highlights.

use dikslam::sensors::{RgbImage, decode_rgb};
use dikslam::vision::filters::{
    Bands, HighlightConfig, ShadowConfig, highlight_filter, shadow_filter,
};
use image::Rgb;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn tum_frames() -> Vec<RgbImage> {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/tum/fr2_desk_mini/rgb"
    );
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 3);
    paths
        .iter()
        .map(|p| decode_rgb(&std::fs::read(p).unwrap()).unwrap())
        .collect()
}

/// A textured floor with a cast shadow polygon and a specular spot, seeded.
fn synthetic_frame(seed: u64) -> RgbImage {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (w, h) = (320u32, 240u32);
    let (sx, sy) = (
        rng.random_range(40..200) as f64,
        rng.random_range(30..140) as f64,
    );
    let (hx, hy) = (
        rng.random_range(20..300) as i64,
        rng.random_range(20..220) as i64,
    );
    let noise: Vec<f64> = (0..w * h)
        .map(|_| rng.random::<f64>() * 20.0 - 10.0)
        .collect();
    RgbImage::from_fn(w, h, |u, v| {
        let (x, y) = (u as f64, v as f64);
        let in_shadow = x > sx && x < sx + 90.0 + 0.3 * (y - sy) && y > sy && y < sy + 70.0;
        let tile = if (u / 40 + v / 40) % 2 == 0 { 1.0 } else { 0.8 };
        let lit = if in_shadow { 0.3 } else { 1.0 };
        let d2 = (u as i64 - hx).pow(2) + (v as i64 - hy).pow(2);
        let spec = if d2 < 150 {
            120.0 * (1.0 - d2 as f64 / 150.0)
        } else {
            0.0
        };
        let n = noise[(v * w + u) as usize];
        let base = [180.0, 150.0, 120.0];
        Rgb(base.map(|c: f64| (c * tile * lit + n + spec).round().clamp(0.0, 255.0) as u8))
    })
}

fn check_identical(img: &RgbImage) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let (sc, hc) = (ShadowConfig::default(), HighlightConfig::default());
    let s1 = shadow_filter(img, &sc, Bands::SERIAL).unwrap();
    let h1 = highlight_filter(&s1.image, &hc, Bands::SERIAL).unwrap();
    for b in [2, 3, 4, 7] {
        let (s2, h2) = pool.install(|| {
            let s2 = shadow_filter(img, &sc, Bands::new(b)).unwrap();
            let h2 = highlight_filter(&s2.image, &hc, Bands::new(b)).unwrap();
            (s2, h2)
        });
        assert_eq!(s2, s1, "shadow, {b} bands");
        assert_eq!(h2, h1, "highlight, {b} bands");
    }
}

#[test]
fn tum_frames_are_bit_identical_on_bands() {
    for img in tum_frames() {
        check_identical(&img);
    }
}

#[test]
fn synthetic_frames_are_bit_identical_on_bands() {
    let mut with_shadow = 0;
    for seed in 0..6 {
        let img = synthetic_frame(seed);
        let s = shadow_filter(&img, &ShadowConfig::default(), Bands::SERIAL).unwrap();
        if s.mask.count() > 0 {
            with_shadow += 1;
        }
        check_identical(&img);
    }
    assert!(
        with_shadow >= 4,
        "the frames must exercise the filters: {with_shadow}"
    );
}
