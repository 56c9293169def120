//! Vision timings at 640×480: shadow + highlight on one core, the two-band speed-up on two
//! threads, and the Fourier signature. Frames are the real TUM fr2_desk images.

use criterion::{Criterion, criterion_group, criterion_main};
use dikslam::sensors::{RgbImage, decode_rgb};
use dikslam::vision::filters::{
    Bands, HighlightConfig, ShadowConfig, highlight_filter, shadow_filter,
};
use dikslam::vision::{Signature, SignatureConfig, SignatureKind};
use std::hint::black_box;

fn frame() -> RgbImage {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/tum/fr2_desk_mini/rgb"
    );
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .expect("test data")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    paths.sort();
    decode_rgb(&std::fs::read(&paths[0]).expect("frame")).expect("png")
}

fn both(img: &RgbImage, bands: Bands) -> RgbImage {
    let s = shadow_filter(img, &ShadowConfig::default(), bands).expect("shadow");
    highlight_filter(&s.image, &HighlightConfig::default(), bands)
        .expect("highlight")
        .image
}

fn filters(c: &mut Criterion) {
    let img = frame();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    let mut g = c.benchmark_group("filters_640x480");
    g.bench_function("shadow+highlight serial", |b| {
        b.iter(|| both(black_box(&img), Bands::SERIAL))
    });
    g.bench_function("shadow only serial", |b| {
        b.iter(|| shadow_filter(black_box(&img), &ShadowConfig::default(), Bands::SERIAL))
    });
    g.bench_function("highlight only serial", |b| {
        b.iter(|| highlight_filter(black_box(&img), &HighlightConfig::default(), Bands::SERIAL))
    });
    let local = HighlightConfig {
        local: true,
        ..HighlightConfig::default()
    };
    g.bench_function("highlight only serial, local test", |b| {
        b.iter(|| highlight_filter(black_box(&img), &local, Bands::SERIAL))
    });
    g.bench_function("shadow+highlight 2 bands, 1 thread", |b| {
        b.iter(|| one.install(|| both(black_box(&img), Bands::new(2))))
    });
    g.bench_function("shadow+highlight 2 bands, 2 threads", |b| {
        b.iter(|| two.install(|| both(black_box(&img), Bands::new(2))))
    });
    g.bench_function("shadow+highlight 4 bands, 2 threads", |b| {
        b.iter(|| two.install(|| both(black_box(&img), Bands::new(4))))
    });
    g.finish();
}

fn signature(c: &mut Criterion) {
    let img = frame();
    let cfg = SignatureConfig::default();
    c.bench_function("signature_640x480", |b| {
        b.iter(|| Signature::from_image(black_box(&img), &cfg))
    });
    let grey = SignatureConfig::of_kind(SignatureKind::Grey);
    c.bench_function("signature_640x480 grey", |b| {
        b.iter(|| Signature::from_image(black_box(&img), &grey))
    });
}

criterion_group!(benches, filters, signature);
criterion_main!(benches);
