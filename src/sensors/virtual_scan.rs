//! Depth image → planar scan (ALGORITHMS §6, robot case): back-project a strided subset of the
//! pixels with the camera's mount on the base, keep the points inside a height band above the
//! floor (z = 0 in the base frame), and take the nearest horizontal range per bearing bin. Bins
//! without an in-band point get a free-space clearing range from the floor/ceiling points they
//! see. `depth_to_laserscan` is the `depthimage_to_laserscan` fallback for a level camera.

use super::{DepthImage, Scan};
use crate::geometry::{CameraExtrinsics, CameraIntrinsics, Pose2, wrap_angle};
use nalgebra::{Point3, Vector3};
use thiserror::Error;

/// Parameters of the virtual scan; the defaults are those of ALGORITHMS §6.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VirtualScanConfig {
    /// Width of a bearing bin (default 0.5°).
    pub bin_width_rad: f64,
    /// Use every `stride_px`-th pixel in both directions (default 4).
    pub stride_px: u32,
    /// Optical depth limits of a usable point (default 0.3–4 m).
    pub range_min_m: f32,
    pub range_max_m: f32,
    /// Height band above the floor in the base frame (default 0.05–1.80 m).
    pub band_min_m: f64,
    pub band_max_m: f64,
    /// Out-of-band points a bin needs before it gets a clearing range (default 3).
    pub min_clear_points: usize,
    /// Depth noise σ_z = coefficient·z² (default 1.5·10⁻³ m⁻¹, Kinect): the width of the
    /// nearest surface's cluster in a bin.
    pub noise_per_m: f64,
}

impl Default for VirtualScanConfig {
    fn default() -> Self {
        Self {
            bin_width_rad: 0.5f64.to_radians(),
            stride_px: 4,
            range_min_m: 0.3,
            range_max_m: 4.0,
            band_min_m: 0.05,
            band_max_m: 1.80,
            min_clear_points: 3,
            noise_per_m: 1.5e-3,
        }
    }
}

/// A virtual scan: the ranges (nearest in-band point per bin, in the sensor frame) and, for bins
/// without a return, the horizontal range observed free (`None` = nothing known).
#[derive(Debug, Clone, PartialEq)]
pub struct VirtualScan {
    pub scan: Scan,
    pub clear_range_m: Vec<Option<f32>>,
    /// The scan's planar origin in the base frame: the camera centre with the optical axis' yaw.
    pub sensor_pose: Pose2,
}

/// Why a depth image could not be turned into a scan.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VirtualScanError {
    #[error("depth image is {got_w}×{got_h}, the camera is {want_w}×{want_h}")]
    SizeMismatch {
        got_w: u32,
        got_h: u32,
        want_w: u32,
        want_h: u32,
    },
    #[error("invalid virtual-scan parameter {0}")]
    InvalidConfig(&'static str),
    #[error("invalid camera intrinsics or mount")]
    InvalidCamera,
    #[error("the camera looks almost straight up or down; its yaw is ill-conditioned")]
    CameraVertical,
}

/// Back-projects pixel (u, v) with raw depth `raw` into the optical frame (§6), in metres.
pub fn back_project(
    u: f64,
    v: f64,
    raw: u16,
    depth_scale: f32,
    intr: &CameraIntrinsics,
) -> [f64; 3] {
    intr.back_project(u, v, f64::from(raw) / f64::from(depth_scale))
}

fn check_inputs(
    depth: &DepthImage,
    intr: &CameraIntrinsics,
    range_min_m: f32,
    range_max_m: f32,
) -> Result<(), VirtualScanError> {
    if !intr.is_valid() {
        return Err(VirtualScanError::InvalidCamera);
    }
    if depth.width != intr.width || depth.height != intr.height {
        return Err(VirtualScanError::SizeMismatch {
            got_w: depth.width,
            got_h: depth.height,
            want_w: intr.width,
            want_h: intr.height,
        });
    }
    if !(range_min_m.is_finite() && range_min_m >= 0.0 && range_max_m > range_min_m) {
        return Err(VirtualScanError::InvalidConfig(
            "range_min_m/range_max_m (need 0 ≤ min < max)",
        ));
    }
    Ok(())
}

/// Turns a depth image into a planar scan with the camera's mount on the base (§6, robot case).
pub fn virtual_scan(
    depth: &DepthImage,
    intr: &CameraIntrinsics,
    mount: &CameraExtrinsics,
    cfg: &VirtualScanConfig,
) -> Result<VirtualScan, VirtualScanError> {
    check_inputs(depth, intr, cfg.range_min_m, cfg.range_max_m)?;
    if !(cfg.bin_width_rad.is_finite() && cfg.bin_width_rad > 1e-4) {
        return Err(VirtualScanError::InvalidConfig("bin_width_rad"));
    }
    if cfg.stride_px == 0 {
        return Err(VirtualScanError::InvalidConfig("stride_px"));
    }
    if !(cfg.band_min_m.is_finite()
        && cfg.band_max_m.is_finite()
        && cfg.band_max_m > cfg.band_min_m)
    {
        return Err(VirtualScanError::InvalidConfig("band_min_m/band_max_m"));
    }
    if !mount.is_finite() {
        return Err(VirtualScanError::InvalidCamera);
    }
    let t_bc = mount.base_from_camera();
    let axis = t_bc.rotation * Vector3::z();
    if axis.z.abs() > 0.95 {
        return Err(VirtualScanError::CameraVertical);
    }
    let yaw = axis.y.atan2(axis.x);
    let c = t_bc.translation.vector;
    let half = intr.half_hfov();
    let bins = ((2.0 * half) / cfg.bin_width_rad).ceil().max(1.0) as usize;
    let phi_min = -(bins as f64) * cfg.bin_width_rad / 2.0;

    let mut in_band: Vec<Vec<(f64, f64)>> = vec![Vec::new(); bins];
    let mut clear = vec![f64::INFINITY; bins];
    let mut clear_count = vec![0usize; bins];
    let centre_in_band = c.z >= cfg.band_min_m && c.z <= cfg.band_max_m;
    let (rmin, rmax) = (f64::from(cfg.range_min_m), f64::from(cfg.range_max_m));
    // Columns at least once per bin, so a low-resolution camera leaves no bin unsampled.
    let column_step =
        (cfg.stride_px as usize).min((cfg.bin_width_rad * intr.fx).floor().max(1.0) as usize);
    for v in (0..depth.height).step_by(cfg.stride_px as usize) {
        for u in (0..depth.width).step_by(column_step) {
            let raw = depth.raw[(v * depth.width + u) as usize];
            if raw == 0 {
                continue;
            }
            let p_c = back_project(f64::from(u), f64::from(v), raw, depth.depth_scale, intr);
            if !(p_c[2] >= rmin && p_c[2] <= rmax) {
                continue;
            }
            let p = t_bc * Point3::new(p_c[0], p_c[1], p_c[2]);
            let (dx, dy) = (p.x - c.x, p.y - c.y);
            let rho = dx.hypot(dy);
            let phi = wrap_angle(dy.atan2(dx) - yaw);
            let b = ((phi - phi_min) / cfg.bin_width_rad).floor();
            if !(b >= 0.0 && (b as usize) < bins) {
                continue;
            }
            let b = b as usize;
            if p.z >= cfg.band_min_m && p.z <= cfg.band_max_m {
                in_band[b].push((rho, p_c[2]));
            } else if centre_in_band {
                let limit = if p.z < cfg.band_min_m {
                    cfg.band_min_m
                } else {
                    cfg.band_max_m
                };
                let lambda = ((limit - c.z) / (p.z - c.z)).clamp(0.0, 1.0);
                clear[b] = clear[b].min(lambda * rho);
                clear_count[b] += 1;
            }
        }
    }
    let hit: Vec<f64> = in_band
        .iter_mut()
        .map(|r| nearest_surface(r, cfg.noise_per_m, rmax))
        .collect();
    let ranges_m = hit
        .iter()
        .map(|&r| r.is_finite().then_some(r as f32))
        .collect();
    let clear_range_m = (0..bins)
        .map(|b| {
            (!hit[b].is_finite() && clear_count[b] >= cfg.min_clear_points)
                .then_some(clear[b].min(rmax) as f32)
        })
        .collect();
    Ok(VirtualScan {
        scan: Scan {
            angle_min_rad: phi_min + cfg.bin_width_rad / 2.0,
            angle_increment_rad: cfg.bin_width_rad,
            range_min_m: 0.0,
            range_max_m: cfg.range_max_m,
            ranges_m,
        },
        clear_range_m,
        sensor_pose: Pose2::new(c.x, c.y, yaw),
    })
}

/// The range of the nearest surface in a bin: the median of the points (horizontal range,
/// optical depth) within six noise σ of the nearest one. ALGORITHMS §6 takes the minimum, which
/// under σ_z ∝ z² noise reads a wall 2σ short (≈ 5 cm at 4 m) and makes a robot driving at it
/// appear to move too little. A surface whose median depth lies within 2σ of `depth_max_m` has
/// lost its far readings to the limit and would read short the same way: it gives no return.
fn nearest_surface(points: &mut [(f64, f64)], noise_per_m: f64, depth_max_m: f64) -> f64 {
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let Some(&(first, _)) = points.first() else {
        return f64::INFINITY;
    };
    let limit = first + 6.0 * noise_per_m * first * first + 0.01;
    let n = points.partition_point(|&(r, _)| r <= limit);
    let mut depths: Vec<f64> = points[..n].iter().map(|p| p.1).collect();
    depths.sort_by(f64::total_cmp);
    if depths[n / 2] > depth_max_m - 2.0 * noise_per_m * depth_max_m * depth_max_m {
        return f64::INFINITY;
    }
    points[n / 2].0
}

/// The `depthimage_to_laserscan` fallback for a level camera (§6): over the central
/// `scan_height_px` rows, each column's range is the minimum of hypot(x, z), at bearing
/// atan2(−x, z) (left positive). Beams are spaced evenly between the outermost columns' bearings.
pub fn depth_to_laserscan(
    depth: &DepthImage,
    intr: &CameraIntrinsics,
    scan_height_px: u32,
    range_min_m: f32,
    range_max_m: f32,
) -> Result<Scan, VirtualScanError> {
    check_inputs(depth, intr, range_min_m, range_max_m)?;
    if scan_height_px == 0 || scan_height_px > depth.height {
        return Err(VirtualScanError::InvalidConfig("scan_height_px"));
    }
    let w = depth.width as usize;
    let angle_min = (-(f64::from(depth.width) - 1.0 - intr.cx)).atan2(intr.fx);
    let angle_max = intr.cx.atan2(intr.fx);
    let increment = if w > 1 {
        (angle_max - angle_min) / (w as f64 - 1.0)
    } else {
        1.0
    };
    let top = (depth.height - scan_height_px) / 2;
    let mut ranges = vec![f64::INFINITY; w];
    let (rmin, rmax) = (f64::from(range_min_m), f64::from(range_max_m));
    for v in top..top + scan_height_px {
        for u in 0..depth.width {
            let raw = depth.raw[(v * depth.width + u) as usize];
            if raw == 0 {
                continue;
            }
            let p = back_project(f64::from(u), f64::from(v), raw, depth.depth_scale, intr);
            let r = p[0].hypot(p[2]);
            if !(r >= rmin && r <= rmax) {
                continue;
            }
            let bearing = (-p[0]).atan2(p[2]);
            let i = ((bearing - angle_min) / increment).round();
            if i >= 0.0 && (i as usize) < w {
                let i = i as usize;
                ranges[i] = ranges[i].min(r);
            }
        }
    }
    Ok(Scan {
        angle_min_rad: angle_min,
        angle_increment_rad: increment,
        range_min_m,
        range_max_m,
        ranges_m: ranges
            .iter()
            .map(|&r| r.is_finite().then_some(r as f32))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::decode_depth_png;

    const SCALE: f32 = 5000.0;

    /// A depth image of a camera at height `h`, level, facing a wall at distance `d` (optical z),
    /// with a floor at z = 0 below and nothing above the wall's top at `wall_top`.
    fn wall_image(intr: &CameraIntrinsics, h: f64, d: f64, wall_top: f64) -> DepthImage {
        let mut raw = vec![0u16; (intr.width * intr.height) as usize];
        for v in 0..intr.height {
            for u in 0..intr.width {
                let ray_y = (f64::from(v) - intr.cy) / intr.fy; // down per unit depth
                // Wall hit at depth d: height h − ray_y·d.
                let wall_z = h - ray_y * d;
                let z = if (0.0..=wall_top).contains(&wall_z) {
                    Some(d)
                } else if ray_y > 0.0 {
                    Some(h / ray_y) // floor hit before the wall
                } else {
                    None
                };
                if let Some(z) = z {
                    let units = (z * f64::from(SCALE)).round();
                    if units < 65535.0 {
                        raw[(v * intr.width + u) as usize] = units as u16;
                    }
                }
            }
        }
        DepthImage::new(intr.width, intr.height, raw, SCALE).unwrap()
    }

    #[test]
    fn worked_example_back_projection() {
        let intr = CameraIntrinsics::kinect_640x480();
        let p = back_project(320.0, 240.0, 10000, SCALE, &intr);
        assert!((p[0] - 0.001905).abs() < 1e-6, "{p:?}");
        assert!((p[1] - 0.001905).abs() < 1e-6);
        assert!((p[2] - 2.0).abs() < 1e-12);
    }

    /// The virtual scan of a level camera at the origin with the default configuration.
    fn level_scan(depth: &DepthImage, intr: &CameraIntrinsics) -> VirtualScan {
        virtual_scan(
            depth,
            intr,
            &CameraExtrinsics::default(),
            &VirtualScanConfig::default(),
        )
        .unwrap()
    }

    #[test]
    fn all_zero_depth_gives_no_returns() {
        let intr = CameraIntrinsics::kinect_640x480();
        let depth = DepthImage::new(640, 480, vec![0; 640 * 480], SCALE).unwrap();
        let vs = level_scan(&depth, &intr);
        assert_eq!(vs.scan.len(), 126);
        assert!(vs.scan.ranges_m.iter().all(|r| r.is_none()));
        assert!(vs.clear_range_m.iter().all(|r| r.is_none()));
        let fb = depth_to_laserscan(&depth, &intr, 10, 0.3, 4.0).unwrap();
        assert!(fb.ranges_m.iter().all(|r| r.is_none()));
    }

    /// A wall whose depth lies within 2σ of the range limit loses its far readings to the limit,
    /// so what is left reads short; it gives no return rather than a biased one.
    #[test]
    fn a_wall_at_the_range_limit_gives_no_biased_return() {
        let intr = CameraIntrinsics::kinect_640x480();
        let cfg = VirtualScanConfig::default();
        let limit = f64::from(cfg.range_max_m);
        let sigma = cfg.noise_per_m * limit * limit;
        let near_limit = level_scan(&wall_image(&intr, 0.5, limit - sigma, 1.0), &intr);
        let axis = near_limit.scan.len() / 2;
        assert_eq!(near_limit.scan.ranges_m[axis], None);
        let inside = level_scan(&wall_image(&intr, 0.5, limit - 3.0 * sigma, 1.0), &intr);
        let r = inside.scan.ranges_m[axis].map(f64::from);
        assert!(
            r.is_some_and(|r| (r - (limit - 3.0 * sigma)).abs() < 1e-3),
            "{r:?}"
        );
    }

    #[test]
    fn flat_wall_gives_analytic_ranges() {
        let intr = CameraIntrinsics::kinect_640x480();
        let d = 2.5;
        let depth = wall_image(&intr, 0.5, d, 1.0);
        let vs = level_scan(&depth, &intr);
        let mut checked = 0;
        for (i, r) in vs.scan.ranges_m.iter().enumerate() {
            let phi = vs.scan.bearing(i);
            let half_bin = vs.scan.angle_increment_rad / 2.0;
            // The nearest wall point in a bin lies at the bin edge closest to the optical axis.
            let nearest = if phi.abs() <= half_bin {
                d
            } else {
                d / (phi.abs() - half_bin).cos()
            };
            let farthest = d / (phi.abs() + half_bin).cos();
            if let Some(r) = r {
                let r = f64::from(*r);
                assert!(r >= nearest - 1e-3 && r <= farthest + 1e-3, "bin {i}: {r}");
                checked += 1;
            }
        }
        assert!(checked >= 120, "{checked} bins with a return");
        assert_eq!(vs.sensor_pose, Pose2::new(0.0, 0.0, 0.0));
    }

    #[test]
    fn a_noisy_wall_reads_true_in_every_bin_of_a_small_camera() {
        use rand::{Rng, SeedableRng};
        let intr = CameraIntrinsics::kinect_320x240();
        let d = 3.5;
        let mut depth = wall_image(&intr, 0.5, d, 1.5);
        // Kinect-like noise, σ = 1.5·10⁻³·z² ≈ 1.8 cm at 3.5 m (Box–Muller).
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for raw in depth.raw.iter_mut().filter(|r| **r > 0) {
            let z = f64::from(*raw) / f64::from(SCALE);
            let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random());
            let g = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            *raw = ((z + 1.5e-3 * z * z * g) * f64::from(SCALE)).round() as u16;
        }
        let vs = level_scan(&depth, &intr);
        let mut errors = Vec::new();
        for (i, r) in vs.scan.ranges_m.iter().enumerate() {
            let r = r.unwrap_or_else(|| panic!("bin {i} has no return"));
            // The wall's horizontal range at the bin centre.
            let truth = d / vs.scan.bearing(i).cos();
            errors.push(f64::from(r) - truth);
        }
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        // The minimum over a bin's ~40 samples would read about 2σ ≈ 4 cm short.
        assert!(mean.abs() < 0.01, "mean error {mean:.4} m");
    }

    #[test]
    fn floor_only_view_clears_up_to_the_band_exit() {
        // Camera at 1 m pitched 30° down, wall far away (beyond r_max): only floor points.
        let intr = CameraIntrinsics::kinect_640x480();
        let pitch = 30f64.to_radians();
        let h = 1.0;
        let mut raw = vec![0u16; 640 * 480];
        for v in 0..480u32 {
            for u in 0..640u32 {
                // Ray direction in the optical frame, rotated by the pitch into a level frame.
                let ry = (f64::from(v) - intr.cy) / intr.fy;
                let down = ry * pitch.cos() + pitch.sin(); // downward component per unit depth
                if down > 1e-6 {
                    let t = h / down; // ray parameter at the floor (per unit optical depth)
                    if t < 4.0 {
                        raw[(v * 640 + u) as usize] = (t * f64::from(SCALE)).round() as u16;
                    }
                }
            }
        }
        let depth = DepthImage::new(640, 480, raw, SCALE).unwrap();
        let mount = CameraExtrinsics {
            z_m: h,
            pitch_rad: pitch,
            ..CameraExtrinsics::default()
        };
        let cfg = VirtualScanConfig {
            stride_px: 1,
            ..VirtualScanConfig::default()
        };
        let vs = virtual_scan(&depth, &intr, &mount, &cfg).unwrap();
        assert!(vs.scan.ranges_m.iter().all(|r| r.is_none()));
        let cleared: Vec<f32> = vs.clear_range_m.iter().flatten().copied().collect();
        assert!(cleared.len() > 100, "{}", cleared.len());
        // The steepest visible floor ray sets the clearing: it exits the band (z = 0.05) at
        // 0.95/1.0 of its horizontal length. The bottom row is v = 479.
        let ry = (479.0 - intr.cy) / intr.fy;
        let down = ry * pitch.cos() + pitch.sin();
        let fwd = pitch.cos() - ry * pitch.sin();
        let rho_centre = h / down * fwd;
        // Near the axis the bottom row is in view, so the bound is tight up to the bin's bearing.
        for (i, c) in vs.clear_range_m.iter().enumerate() {
            let Some(c) = c.map(f64::from) else { continue };
            assert!(c >= 0.95 * rho_centre - 1e-3, "{c} vs {rho_centre}");
            let phi = vs.scan.bearing(i).abs() + vs.scan.angle_increment_rad;
            if phi < 10f64.to_radians() {
                assert!(c <= 0.95 * rho_centre / phi.cos() + 0.02, "bin {i}: {c}");
            }
        }
    }

    #[test]
    fn yaw_and_offset_of_the_mount_are_reported() {
        let intr = CameraIntrinsics::kinect_640x480();
        let depth = wall_image(&intr, 0.5, 2.0, 1.0);
        let mount = CameraExtrinsics {
            x_m: 0.2,
            y_m: -0.1,
            yaw_rad: 0.4,
            ..CameraExtrinsics::default()
        };
        let vs = virtual_scan(&depth, &intr, &mount, &VirtualScanConfig::default()).unwrap();
        let p = vs.sensor_pose;
        assert!((p.x - 0.2).abs() < 1e-9 && (p.y + 0.1).abs() < 1e-9);
        assert!((p.theta - 0.4).abs() < 1e-9);
        let centre = vs.scan.ranges_m[vs.scan.len() / 2].unwrap();
        assert!((f64::from(centre) - 2.0).abs() < 0.01);
    }

    #[test]
    fn bad_inputs_are_refused() {
        let intr = CameraIntrinsics::kinect_640x480();
        let depth = DepthImage::new(4, 4, vec![0; 16], SCALE).unwrap();
        let cfg = VirtualScanConfig::default();
        let mount = CameraExtrinsics::default();
        assert!(matches!(
            virtual_scan(&depth, &intr, &mount, &cfg),
            Err(VirtualScanError::SizeMismatch { .. })
        ));
        let full = DepthImage::new(640, 480, vec![0; 640 * 480], SCALE).unwrap();
        let vertical = CameraExtrinsics {
            pitch_rad: 1.5,
            ..mount
        };
        assert_eq!(
            virtual_scan(&full, &intr, &vertical, &cfg),
            Err(VirtualScanError::CameraVertical)
        );
        let bad = VirtualScanConfig {
            stride_px: 0,
            ..cfg
        };
        assert!(virtual_scan(&full, &intr, &mount, &bad).is_err());
        assert!(depth_to_laserscan(&full, &intr, 0, 0.3, 4.0).is_err());
    }

    fn tum_depth(name: &str) -> DepthImage {
        let path = format!(
            "{}/tests/data/tum/fr2_desk_mini/depth/{name}",
            env!("CARGO_MANIFEST_DIR")
        );
        decode_depth_png(&std::fs::read(path).unwrap(), SCALE).unwrap()
    }

    #[test]
    fn real_tum_frame_agrees_with_the_fallback() {
        // A level camera 1 m up: the central rows lie in the band, so each virtual-scan bin holds
        // a range no larger than the fallback's beams inside it.
        let intr = CameraIntrinsics::kinect_640x480();
        let mount = CameraExtrinsics {
            z_m: 1.0,
            ..CameraExtrinsics::default()
        };
        for name in [
            "1311868174.687374.png",
            "1311868174.719933.png",
            "1311868174.751101.png",
        ] {
            let depth = tum_depth(name);
            let cfg = VirtualScanConfig {
                stride_px: 1,
                ..VirtualScanConfig::default()
            };
            let vs = virtual_scan(&depth, &intr, &mount, &cfg).unwrap();
            let fb = depth_to_laserscan(&depth, &intr, 1, 0.3, 4.0).unwrap();
            let returns = vs.scan.returns().count();
            assert!(returns > 60, "{name}: {returns} bins with a return");
            let mut compared = 0;
            for (bearing, r_fb) in fb.returns() {
                let b = ((bearing - vs.scan.angle_min_rad) / vs.scan.angle_increment_rad + 0.5)
                    .floor() as usize;
                if let Some(Some(r_vs)) = vs.scan.ranges_m.get(b) {
                    assert!(*r_vs <= r_fb + 2e-3, "{name} bin {b}: {r_vs} > {r_fb}");
                    compared += 1;
                }
            }
            assert!(compared > 100, "{name}: {compared}");
            for r in vs.scan.ranges_m.iter().flatten() {
                assert!((0.0..=4.0).contains(r));
            }
        }
    }

    #[test]
    fn real_tum_frame_with_the_recorded_pitch_sees_the_desk_and_clears_the_floor() {
        // fr2/desk: camera 1.45 m up, pitched 34.5° down (its groundtruth pose); with that mount the desk
        // top and objects are in band and the floor rays give clearing ranges.
        let intr = CameraIntrinsics::kinect_640x480();
        let mount = CameraExtrinsics {
            z_m: 1.45,
            pitch_rad: 34.5f64.to_radians(),
            ..CameraExtrinsics::default()
        };
        let depth = tum_depth("1311868174.687374.png");
        let vs = virtual_scan(&depth, &intr, &mount, &VirtualScanConfig::default()).unwrap();
        let returns = vs.scan.returns().count();
        assert!(returns > 30, "{returns}");
        for (i, r) in vs.scan.ranges_m.iter().enumerate() {
            if r.is_some() {
                assert!(vs.clear_range_m[i].is_none());
            }
        }
    }
}
