//! Vision timings at 640×480: shadow + highlight on one core, the two-band speed-up on two
//! threads, the Fourier signature, and RGB-D odometry (features, matching, one tracked frame).
//! Frames are the real TUM fr2_desk images.

use criterion::{Criterion, criterion_group, criterion_main};
use dikslam::geometry::{CameraIntrinsics, Pose3};
use dikslam::sensors::{DepthImage, RgbImage, decode_depth_png, decode_rgb};
use dikslam::vision::features::{detect, match_descriptors};
use dikslam::vision::filters::{
    Bands, HighlightConfig, ShadowConfig, highlight_filter, shadow_filter,
};
use dikslam::vision::{
    FeatureConfig, GreyImage, RgbdOdometry, RgbdOdometryConfig, Signature, SignatureConfig,
    SignatureKind,
};
use std::hint::black_box;

/// The files of one stream of the TUM test frames, in time order.
fn stream(name: &str) -> Vec<Vec<u8>> {
    let dir = format!(
        "{}/tests/data/tum/fr2_desk_mini/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .expect("test data")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| std::fs::read(p).expect("frame"))
        .collect()
}

fn frame() -> RgbImage {
    decode_rgb(&stream("rgb")[0]).expect("png")
}

/// The first two frames, as grey and depth images (the TUM depth is 5000 units per metre).
fn rgbd_pair() -> [(GreyImage, DepthImage); 2] {
    let (rgb, depth) = (stream("rgb"), stream("depth"));
    std::array::from_fn(|k| {
        (
            GreyImage::from_rgb(&decode_rgb(&rgb[k]).expect("png")),
            decode_depth_png(&depth[k], 5000.0).expect("png"),
        )
    })
}

fn both(img: &RgbImage, bands: Bands) -> RgbImage {
    let s = shadow_filter(img, &ShadowConfig::default(), bands).expect("shadow");
    highlight_filter(&s.image, &HighlightConfig::default(), bands)
        .expect("highlight")
        .image
}

fn filters(c: &mut Criterion) {
    // As the server runs: the pool threads below keep their freed buffers.
    dikslam::allocator::keep_freed_memory();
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

fn rgbd_odometry(c: &mut Criterion) {
    let [(g0, d0), (g1, d1)] = rgbd_pair();
    let cfg = RgbdOdometryConfig::default();
    let mut g = c.benchmark_group("rgbd_odometry_640x480");
    g.bench_function("features (detect + describe)", |b| {
        b.iter(|| detect(black_box(&g0), &cfg.features))
    });
    let descriptors = |img: &GreyImage| -> Vec<_> {
        detect(img, &cfg.features)
            .iter()
            .map(|f| f.descriptor)
            .collect()
    };
    let (a, z) = (descriptors(&g0), descriptors(&g1));
    g.bench_function("match 1000 × 1000", |b| {
        b.iter(|| match_descriptors(black_box(&a), black_box(&z), &FeatureConfig::default()))
    });
    g.bench_function("track one frame", |b| {
        b.iter_batched(
            || {
                let mut vo =
                    RgbdOdometry::new(cfg, CameraIntrinsics::kinect_640x480(), Pose3::identity());
                vo.track(&g0, &d0, 0.0);
                vo
            },
            |mut vo| vo.track(black_box(&g1), black_box(&d1), 0.033),
            criterion::BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, filters, signature, rgbd_odometry);
criterion_main!(benches);
