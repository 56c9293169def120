//! Test-only synthetic worlds: rooms made of wall segments, and a ray caster that scans them.

use crate::geometry::Pose2;
use crate::sensors::Scan;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A wall segment from `a` to `b`.
pub(crate) type Segment = ([f64; 2], [f64; 2]);

/// A rectangular room of `w`×`h` metres (corner at the origin) with `clutter` random wall pieces
/// that stay at least 0.8 m away from every pose in `keep_clear`.
pub(crate) fn random_room(
    seed: u64,
    w: f64,
    h: f64,
    clutter: usize,
    keep_clear: &[Pose2],
) -> Vec<Segment> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut segs = vec![
        ([0.0, 0.0], [w, 0.0]),
        ([w, 0.0], [w, h]),
        ([w, h], [0.0, h]),
        ([0.0, h], [0.0, 0.0]),
    ];
    let mut tries = 0;
    while segs.len() < 4 + clutter && tries < 10_000 {
        tries += 1;
        let a = [
            rng.random_range(0.3..w - 0.3),
            rng.random_range(0.3..h - 0.3),
        ];
        let len = rng.random_range(0.3..1.5);
        let ang: f64 = rng.random_range(0.0..std::f64::consts::PI);
        let b = [a[0] + len * ang.cos(), a[1] + len * ang.sin()];
        if !(0.1..w - 0.1).contains(&b[0]) || !(0.1..h - 0.1).contains(&b[1]) {
            continue;
        }
        if keep_clear
            .iter()
            .any(|p| point_segment_distance([p.x, p.y], (a, b)) < 0.8)
        {
            continue;
        }
        segs.push((a, b));
    }
    segs
}

fn point_segment_distance(p: [f64; 2], (a, b): Segment) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
    (a[0] + t * dx - p[0]).hypot(a[1] + t * dy - p[1])
}

/// Range along the ray from `o` at heading `phi` to the nearest segment.
pub(crate) fn cast(segs: &[Segment], o: [f64; 2], phi: f64) -> Option<f64> {
    let (dx, dy) = (phi.cos(), phi.sin());
    let mut best: Option<f64> = None;
    for &(a, b) in segs {
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let den = dx * ey - dy * ex;
        if den.abs() < 1e-12 {
            continue;
        }
        let (wx, wy) = (a[0] - o[0], a[1] - o[1]);
        let t = (wx * ey - wy * ex) / den;
        let u = (wx * dy - wy * dx) / den;
        if t > 1e-9 && (0.0..=1.0).contains(&u) && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    }
    best
}

/// A scan of `beams` beams over `fov_rad` (centred on the heading) from `pose`, with Gaussian
/// range noise of `noise_m` and returns beyond `range_max_m` dropped.
pub(crate) fn scan_room(
    segs: &[Segment],
    pose: &Pose2,
    beams: usize,
    fov_rad: f64,
    range_max_m: f32,
    noise_m: f64,
    seed: u64,
) -> Scan {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let inc = fov_rad / (beams - 1) as f64;
    let ranges = (0..beams)
        .map(|i| {
            let phi = pose.theta - fov_rad / 2.0 + i as f64 * inc;
            let n: f64 = {
                // Box-Muller from two uniforms keeps the dependency list short.
                let u1: f64 = rng.random_range(1e-12..1.0);
                let u2: f64 = rng.random_range(0.0..1.0);
                (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
            };
            cast(segs, [pose.x, pose.y], phi)
                .map(|r| (r + noise_m * n) as f32)
                .filter(|&r| r > 0.05 && r <= range_max_m)
        })
        .collect();
    Scan {
        angle_min_rad: -fov_rad / 2.0,
        angle_increment_rad: inc,
        range_min_m: 0.05,
        range_max_m,
        ranges_m: ranges,
    }
}
