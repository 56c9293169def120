//! Test-only worlds: rooms made of wall segments with a ray caster that scans them, and the
//! FLASER scans of the CARMEN logs in tests/data with their reference poses.

use crate::geometry::Pose2;
use crate::sensors::Scan;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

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

/// FLASER scans and their corrected poses from a CARMEN log in tests/data (test-only reader).
pub(crate) fn carmen_scans(name: &str) -> Vec<(Pose2, Scan)> {
    use std::io::Read;
    let path = format!("{}/tests/data/carmen/{name}", env!("CARGO_MANIFEST_DIR"));
    let mut text = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap())
        .read_to_string(&mut text)
        .unwrap();
    let mut out = Vec::new();
    let mut max_reading = 0f32;
    let mut raw: Vec<(Pose2, Vec<f32>)> = Vec::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.first() != Some(&"FLASER") {
            continue;
        }
        let n: usize = f[1].parse().unwrap();
        let ranges: Vec<f32> = f[2..2 + n].iter().map(|v| v.parse().unwrap()).collect();
        let p: Vec<f64> = f[2 + n..5 + n].iter().map(|v| v.parse().unwrap()).collect();
        max_reading = ranges.iter().copied().fold(max_reading, f32::max);
        raw.push((Pose2::new(p[0], p[1], p[2]), ranges));
    }
    for (pose, ranges) in raw {
        let n = ranges.len();
        let inc = if n >= 360 { PI / 360.0 } else { PI / 180.0 };
        let ranges_m = ranges
            .iter()
            .map(|&r| (r > 0.05 && r < max_reading - 0.5).then_some(r))
            .collect();
        out.push((
            pose,
            Scan {
                angle_min_rad: -PI / 2.0,
                angle_increment_rad: inc,
                range_min_m: 0.05,
                range_max_m: max_reading,
                ranges_m,
            },
        ));
    }
    out
}
