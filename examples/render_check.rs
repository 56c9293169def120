//! Measurements of the simulator's renderer, for changes to it:
//!
//! - `render_check dump DIR [VIEWS]`: renders VIEWS (default 60) views evenly spaced along the
//!   static scenario's route at 320×240 and at 640×480 (no noise, one scratch per
//!   resolution as a run keeps it) and writes each as raw bytes (RGB, depth, cos, shadow,
//!   highlight) to DIR.
//! - `render_check compare DIR_A DIR_B`: per resolution, the RGB bytes that differ, the
//!   largest grey-level change, the shadow and highlight mask pixels that differ (total and
//!   worst view) and the largest depth difference.
//! - `render_check time [FRAMES]`: CPU time of this thread per frame (Linux schedstat) for
//!   the render bench's four views with warm caches, at both resolutions.

use dikslam::geometry::Pose2;
use dikslam::sim::render::{Scene, Scratch, View, render};
use dikslam::sim::{Resolution, Scenario, ScenarioKind, SimOptions};
use std::error::Error;
use std::path::Path;

type Res<T> = Result<T, Box<dyn Error>>;

fn resolutions() -> [(Resolution, &'static str); 2] {
    [(Resolution::QVGA, "qvga"), (Resolution::VGA, "vga")]
}

fn encode(v: &View) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&v.rgb);
    for d in &v.depth_m {
        out.extend_from_slice(&d.to_le_bytes());
    }
    for c in &v.cos_incidence {
        out.extend_from_slice(&c.to_le_bytes());
    }
    out.extend_from_slice(&v.shadow);
    out.extend_from_slice(&v.highlight);
    out
}

fn dump(dir: &Path, views: usize) -> Res<()> {
    std::fs::create_dir_all(dir)?;
    for (res, name) in resolutions() {
        let opts = SimOptions {
            resolution: res,
            ..SimOptions::default()
        };
        let run = Scenario::new(ScenarioKind::Static, &opts)?;
        let scene = Scene::build(run.world(), &|_| true)?;
        let lighting = run.lighting();
        let cam = res.intrinsics();
        let mut scratch = Scratch::default();
        for i in 0..views {
            let index = i * run.len() / views;
            let pose = opts.camera_mount.camera_pose(&run.base_truth(index));
            let view = render(&scene, &lighting, &pose, &cam, &mut scratch);
            std::fs::write(dir.join(format!("{name}_{i:03}.bin")), encode(&view))?;
        }
    }
    Ok(())
}

fn compare(a: &Path, b: &Path) -> Res<()> {
    for (res, name) in resolutions() {
        let n = (res.width * res.height) as usize;
        let (mut views, mut rgb_bytes, mut max_grey) = (0usize, 0usize, 0u8);
        let (mut shadow, mut highlight, mut worst_mask) = (0usize, 0usize, 0usize);
        let mut max_depth = 0f32;
        let mut identical = 0usize;
        for i in 0.. {
            let file = format!("{name}_{i:03}.bin");
            let (pa, pb) = (a.join(&file), b.join(&file));
            if !pa.exists() || !pb.exists() {
                break;
            }
            let (x, y) = (std::fs::read(pa)?, std::fs::read(pb)?);
            if x.len() != y.len() || x.len() != n * 13 {
                return Err(format!("{file}: sizes differ").into());
            }
            views += 1;
            identical += usize::from(x == y);
            for k in 0..3 * n {
                if x[k] != y[k] {
                    rgb_bytes += 1;
                    max_grey = max_grey.max(x[k].abs_diff(y[k]));
                }
            }
            let f = |v: &[u8], k: usize| {
                let o = 3 * n + 4 * k;
                f32::from_le_bytes([v[o], v[o + 1], v[o + 2], v[o + 3]])
            };
            for k in 0..n {
                max_depth = max_depth.max((f(&x, k) - f(&y, k)).abs());
            }
            let masks = 11 * n;
            let s = (0..n).filter(|&k| x[masks + k] != y[masks + k]).count();
            let h = (0..n)
                .filter(|&k| x[masks + n + k] != y[masks + n + k])
                .count();
            shadow += s;
            highlight += h;
            worst_mask = worst_mask.max(s + h);
        }
        println!(
            "{name}: {views} views ({identical} byte-identical), RGB bytes changed {rgb_bytes} \
             (max {max_grey} grey levels), shadow mask pixels changed {shadow}, highlight mask \
             pixels changed {highlight}, worst view {worst_mask} mask pixels, max depth \
             difference {max_depth} m"
        );
    }
    Ok(())
}

/// CPU time this thread has run, nanoseconds.
fn thread_cpu_ns() -> Res<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat")?;
    let first = s.split_whitespace().next().ok_or("empty schedstat")?;
    Ok(first.parse()?)
}

fn time(frames: usize) -> Res<()> {
    let opts = SimOptions::default();
    let run = Scenario::new(ScenarioKind::Static, &opts)?;
    let scene = Scene::build(run.world(), &|_| true)?;
    let lighting = run.lighting();
    let poses = [
        Pose2::new(8.0, 1.3, 0.0),
        Pose2::new(30.0, 1.3, std::f64::consts::PI),
        Pose2::new(34.3, 6.0, std::f64::consts::FRAC_PI_2),
        Pose2::new(24.0, 9.0, -2.4),
    ];
    for (res, name) in resolutions() {
        let cam = res.intrinsics();
        let mut scratch = Scratch::default();
        let go = |k: usize, scratch: &mut Scratch| {
            let pose = opts.camera_mount.camera_pose(&poses[k % poses.len()]);
            std::hint::black_box(render(&scene, &lighting, &pose, &cam, scratch));
        };
        for k in 0..2 * poses.len() {
            go(k, &mut scratch);
        }
        let w0 = std::time::Instant::now();
        let mut each = Vec::with_capacity(frames);
        for k in 0..frames {
            let t0 = thread_cpu_ns()?;
            go(k, &mut scratch);
            each.push((thread_cpu_ns()? - t0) as f64 / 1e6);
        }
        let wall = w0.elapsed().as_secs_f64() * 1e3 / frames as f64;
        let cpu = each.iter().sum::<f64>() / frames as f64;
        // Per view of the four, the least CPU time any of its frames took: the least disturbed
        // by other work on a shared machine.
        let least: Vec<f64> = (0..poses.len())
            .map(|v| {
                each.iter()
                    .skip(v)
                    .step_by(poses.len())
                    .fold(f64::INFINITY, |a, &b| a.min(b))
            })
            .collect();
        let least_mean = least.iter().sum::<f64>() / least.len() as f64;
        println!(
            "{name}: CPU mean {cpu:.2} ms/frame ({:.1} fps), least per view {least_mean:.2} ms \
             ({:.1} fps), wall {wall:.2} ms/frame, {frames} frames",
            1e3 / cpu,
            1e3 / least_mean
        );
    }
    Ok(())
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["dump", dir] => dump(Path::new(dir), 60),
        ["dump", dir, n] => dump(Path::new(dir), n.parse()?),
        ["compare", a, b] => compare(Path::new(a), Path::new(b)),
        ["time"] => time(40),
        ["time", n] => time(n.parse()?),
        _ => Err("usage: render_check dump DIR [VIEWS] | compare A B | time [FRAMES]".into()),
    }
}
