//! Benchmarks of the SLAM building blocks: the scan matcher (541-beam synthetic and 180-beam
//! CARMEN intel scans, 1 m / 20° wrong guess), the pose graph (1000 nodes with loops), and the
//! whole engine per frame (500 particles, 541-beam scans, on a map it has built).

use criterion::{Criterion, criterion_group, criterion_main};
use dikslam::datasets::CarmenLog;
use dikslam::geometry::Pose2;
use dikslam::sensors::{Frame, LidarConfig, Odometry, Scan};
use dikslam::slam::pose_graph::{Edge, EdgeKind, OptimizerConfig, PoseGraph};
use dikslam::slam::scan_matcher::{
    ScanMatcherConfig, ScanReference, SearchWindow, match_scans, scan_points,
};
use dikslam::slam::{Session, SessionConfig};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

/// A 541-beam scan over 270° of an 8×6 m room with two pillars, from `pose`.
fn room_scan(pose: &Pose2) -> Scan {
    let walls: [([f64; 2], [f64; 2]); 8] = [
        ([0.0, 0.0], [8.0, 0.0]),
        ([8.0, 0.0], [8.0, 6.0]),
        ([8.0, 6.0], [0.0, 6.0]),
        ([0.0, 6.0], [0.0, 0.0]),
        ([2.0, 1.0], [2.5, 1.0]),
        ([2.5, 1.0], [2.5, 1.6]),
        ([6.0, 4.0], [6.8, 4.5]),
        ([5.0, 1.0], [5.0, 2.2]),
    ];
    let n = 541;
    let fov = 1.5 * PI;
    let inc = fov / (n - 1) as f64;
    let ranges = (0..n)
        .map(|i| {
            let phi = pose.theta - fov / 2.0 + i as f64 * inc;
            let (dx, dy) = (phi.cos(), phi.sin());
            let mut best: Option<f64> = None;
            for (a, b) in walls {
                let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                let den = dx * ey - dy * ex;
                if den.abs() < 1e-12 {
                    continue;
                }
                let (wx, wy) = (a[0] - pose.x, a[1] - pose.y);
                let t = (wx * ey - wy * ex) / den;
                let u = (wx * dy - wy * dx) / den;
                if t > 0.0 && (0.0..=1.0).contains(&u) && best.is_none_or(|b| t < b) {
                    best = Some(t);
                }
            }
            best.map(|r| r as f32)
        })
        .collect();
    Scan {
        angle_min_rad: -fov / 2.0,
        angle_increment_rad: inc,
        range_min_m: 0.05,
        range_max_m: 20.0,
        ranges_m: ranges,
    }
}

fn bench_matcher(c: &mut Criterion) {
    let cfg = ScanMatcherConfig::default();
    let window = SearchWindow::new(1.2, 25f64.to_radians());
    let p0 = Pose2::new(3.0, 3.0, 0.2);
    let p1 = p0.compose(&Pose2::new(0.8, 0.2, 0.3));
    let (s0, s1) = (room_scan(&p0), room_scan(&p1));
    let guess = p0
        .between(&p1)
        .compose(&Pose2::new(0.7, 0.7, 20f64.to_radians()));
    c.bench_function("match_scans 541 beams, 1 m / 20° guess error", |b| {
        b.iter(|| {
            match_scans(
                black_box(&s0),
                &s1,
                &Pose2::identity(),
                &guess,
                &window,
                &cfg,
            )
        })
    });
    let reference = ScanReference::from_scan(&s0, &Pose2::identity(), &cfg).unwrap();
    let q = scan_points(&s1, &Pose2::identity());
    let truth = p0.between(&p1);
    c.bench_function("refine_points 541 beams from a close guess", |b| {
        b.iter(|| {
            reference.refine_points(black_box(&q), &truth.compose(&Pose2::new(0.03, 0.0, 0.01)))
        })
    });

    let log =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/carmen/intel-corrected.log.gz");
    if let Ok(log) = CarmenLog::open(&log) {
        let reference = log.reference_poses();
        let k = 200;
        if let (Ok(f0), Ok(f1)) = (log.frame(k - 1), log.frame(k)) {
            if let (Some(a), Some(b)) = (f0.scan, f1.scan) {
                let rel = reference[k - 1].1.between(&reference[k].1);
                let guess = rel.compose(&Pose2::new(0.7, 0.7, 20f64.to_radians()));
                c.bench_function(
                    "match_scans intel 180 beams, 1 m / 20° guess error",
                    |bch| {
                        bch.iter(|| {
                            match_scans(
                                black_box(&a),
                                &b,
                                &Pose2::identity(),
                                &guess,
                                &window,
                                &cfg,
                            )
                        })
                    },
                );
            }
        }
    }
}

/// A 1000-node walk around a 20 m square block, revisiting its corners every lap.
fn block_graph() -> PoseGraph {
    let mut truth = vec![Pose2::identity()];
    while truth.len() < 1000 {
        let k = truth.len();
        let turn = if k % 20 == 0 { PI / 2.0 } else { 0.0 };
        let last = *truth.last().unwrap_or(&Pose2::identity());
        truth.push(last.compose(&Pose2::new(1.0, 0.0, turn)));
    }
    let info = Matrix3::from_diagonal(&Vector3::new(400.0, 400.0, 2500.0));
    let mut g = PoseGraph::new();
    g.add_node(truth[0]).unwrap();
    for k in 1..truth.len() {
        // Deterministic "noise": a small heading bias and a wobble.
        let d = truth[k - 1].between(&truth[k]);
        let z = Pose2::new(
            d.x * 1.01,
            d.y + 0.01 * ((k as f64) * 0.7).sin(),
            d.theta + 0.004,
        );
        let prev = g.nodes()[k - 1];
        g.add_node(prev.compose(&z)).unwrap();
        g.add_edge(Edge {
            from: k - 1,
            to: k,
            measurement: z,
            information: info,
            kind: EdgeKind::Odometry,
        })
        .unwrap();
    }
    for j in 80..truth.len() {
        if j % 5 == 0 {
            let i = j % 80;
            g.add_edge(Edge {
                from: i,
                to: j,
                measurement: truth[i].between(&truth[j]),
                information: info,
                kind: EdgeKind::Loop,
            })
            .unwrap();
        }
    }
    g
}

fn bench_pose_graph(c: &mut Criterion) {
    let g = block_graph();
    let cfg = OptimizerConfig::default();
    c.bench_function("pose graph 1000 nodes, 184 loops, optimize", |b| {
        b.iter(|| {
            let mut h = g.clone();
            h.optimize(black_box(&cfg))
        })
    });
}

/// A robot driving laps of an ellipse in the room at 10 Hz, 0.1 m a frame, its odometry
/// over-reading by 3 %: frame `k` of an endless run.
fn lap_frame(k: usize) -> Frame {
    let pose_at = |k: usize| {
        let a = k as f64 * 0.1 / 1.9;
        let (s, c) = a.sin_cos();
        // Heading along the ellipse (4, 3) + (2.2 cos a, 1.5 sin a).
        Pose2::new(4.0 + 2.2 * c, 3.0 + 1.5 * s, (1.5 * c).atan2(-2.2 * s))
    };
    let truth = pose_at(k);
    let odo = pose_at(0).between(&truth);
    Frame {
        stamp: k as f64 * 0.1,
        odometry: Odometry::new(odo.x * 1.03, odo.y * 1.03, odo.theta).ok(),
        rgb: None,
        depth: None,
        scan: Some(room_scan(&truth)),
    }
}

/// Frames measured after each warm-up: laps four and five of the room.
const MEASURED_FRAMES: usize = 240;

/// A session that has driven three laps, so the map, the keyframes and the pose graph exist.
fn warmed_session() -> Option<Session> {
    let mut cfg = SessionConfig::default();
    cfg.sensors.lidar = Some(LidarConfig::default());
    cfg.mcl.particles = 500;
    let mut session = Session::new(cfg).ok()?;
    for k in 0..360 {
        session.process(lap_frame(k)).ok()?;
    }
    Some(session)
}

fn bench_session(c: &mut Criterion) {
    if warmed_session().is_none() {
        eprintln!("bench_session: the session refused its configuration or a warm-up frame");
        return;
    }
    // Every sample times the same frames from the same state (a fresh warm-up each
    // MEASURED_FRAMES, untimed): a session run on and on would grow its graph with the
    // iteration count criterion picks, and time a different workload each run.
    c.bench_function(
        "Session::process per frame, 500 particles, 541 beams, mapped room",
        |b| {
            b.iter_custom(|iters| {
                let mut elapsed = Duration::ZERO;
                let mut done = 0;
                while done < iters {
                    let Some(mut session) = warmed_session() else {
                        return elapsed;
                    };
                    for k in 360..360 + MEASURED_FRAMES {
                        if done == iters {
                            break;
                        }
                        let frame = lap_frame(k);
                        let start = Instant::now();
                        let result = session.process(black_box(frame));
                        elapsed += start.elapsed();
                        black_box(result.is_ok());
                        done += 1;
                    }
                }
                elapsed
            })
        },
    );
}

criterion_group!(benches, bench_matcher, bench_pose_graph, bench_session);
criterion_main!(benches);
