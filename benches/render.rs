//! Rendering speed of the simulator's RGB-D camera (one core: the renderer is serial), at
//! 320×240 and 640×480, for a corridor view with lamps and sun, plus one lidar scan.
//! Run: `cargo bench --bench render`.

use criterion::{Criterion, criterion_group, criterion_main};
use dikslam::geometry::Pose2;
use dikslam::sim::render::lidar::scan_ranges;
use dikslam::sim::render::{Scene, Scratch, render};
use dikslam::sim::{Resolution, Scenario, ScenarioKind, SimOptions};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let opts = SimOptions::default();
    let run = Scenario::new(ScenarioKind::Static, &opts).expect("default run");
    let scene = Scene::build(run.world(), &|_| true).expect("scene");
    let lighting = run.lighting();
    let poses = [
        Pose2::new(8.0, 1.3, 0.0),
        Pose2::new(30.0, 1.3, std::f64::consts::PI),
        Pose2::new(34.3, 6.0, std::f64::consts::FRAC_PI_2),
        Pose2::new(24.0, 9.0, -2.4),
    ];
    for res in [Resolution::QVGA, Resolution::VGA] {
        let cam = res.intrinsics();
        let mut scratch = Scratch::default();
        let mut k = 0;
        c.bench_function(&format!("render {}x{}", res.width, res.height), |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                let pose = opts.camera_mount.camera_pose(&poses[k]);
                black_box(render(&scene, &lighting, &pose, &cam, &mut scratch))
            })
        });
    }
    let mut scratch = Scratch::default();
    c.bench_function("lidar scan 541 beams", |b| {
        b.iter(|| black_box(scan_ranges(&scene, &poses[0], &opts.lidar, &mut scratch)))
    });
    let mut frames = run.frames();
    c.bench_function(
        "full frame 320x240 (render + noise + lidar + odometry)",
        |b| b.iter(|| black_box(frames.next())),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
