//! RGB-D frame-to-keyframe odometry (§7): ORB features lifted to 3-D with the depth image,
//! matched against the last keyframe, and a rigid motion fitted by 3-point RANSAC and Kabsch,
//! with an explicit `Lost` when the fit cannot be trusted. Camera poses are in the optical frame
//! (x right, y down, z forward) of the first frame, composed with a start pose the caller gives.

use nalgebra::{
    Isometry3, Matrix2x3, Matrix3, Matrix3x6, Matrix6, Point3, Translation3, UnitQuaternion,
    Vector2, Vector3, Vector6,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::features::{Descriptor, FeatureConfig, GreyImage, detect, match_descriptors};
use crate::geometry::{CameraIntrinsics, Pose3, fit_similarity};
use crate::sensors::DepthImage;

/// Parameters of §7 (its defaults, but for the FAST threshold and the inlier count noted below),
/// with the per-frame motion limits as speeds so that they hold at any frame rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RgbdOdometryConfig {
    pub features: FeatureConfig,
    /// Depth range of usable keypoints, metres.
    pub min_depth_m: f64,
    pub max_depth_m: f64,
    /// Most RANSAC iterations (fewer when the inlier ratio is high).
    pub max_iterations: usize,
    /// Probability that RANSAC draws one all-inlier sample.
    pub confidence: f64,
    /// Smallest triangle a sample may span (near-collinear triples fix no rotation), m².
    pub min_sample_area_m2: f64,
    /// Inlier depth error: max(`inlier_min_m`, `inlier_depth_coeff`·z²), metres (§7.4's
    /// distance bound, applied along the optical axis, where depth noise lies).
    pub inlier_min_m: f64,
    pub inlier_depth_coeff: f64,
    /// Inlier error across the optical axis, in keyframe pixels: the image places a point far
    /// better than the depth does, so a 3-D distance bound lets in matches pixels off.
    pub inlier_px: f64,
    /// Gauss-Newton iterations of the reprojection refinement (0 = off) and its Huber width.
    pub refine_iterations: usize,
    pub huber_px: f64,
    /// A fit counts only with this many inliers and this inlier ratio among the matches.
    pub min_inliers: usize,
    pub min_inlier_ratio: f64,
    /// Fastest believable motion between two frames (§7.6: 0.25 m and 20° per frame at 30 Hz).
    pub max_speed_m_s: f64,
    pub max_turn_rate_rad_s: f64,
    /// A new keyframe when fewer than this fraction of the keyframe's 3-D features are inliers,
    /// or after this much motion since it (§7.7).
    pub keyframe_inlier_frac: f64,
    pub keyframe_m: f64,
    pub keyframe_rad: f64,
    pub seed: u64,
}

impl Default for RgbdOdometryConfig {
    fn default() -> Self {
        Self {
            // §7 says FAST 20 and 20 inliers. The simulator's flat-shaded walls then lose one
            // frame in five (static route, seeds 2 and 3); 10 and 10 lose one in fifty, and the
            // 1000-feature cap keeps the strongest corners on textured real frames.
            features: FeatureConfig {
                fast_threshold: 10,
                ..FeatureConfig::default()
            },
            min_depth_m: 0.3,
            max_depth_m: 4.0,
            max_iterations: 300,
            confidence: 0.99,
            min_sample_area_m2: 1e-4,
            inlier_min_m: 0.02,
            inlier_depth_coeff: 3.0 * 1.5e-3,
            inlier_px: 2.0,
            refine_iterations: 5,
            huber_px: 2.0,
            min_inliers: 10,
            min_inlier_ratio: 0.3,
            max_speed_m_s: 7.5,
            max_turn_rate_rad_s: 20f64.to_radians() * 30.0,
            keyframe_inlier_frac: 0.6,
            keyframe_m: 0.10,
            keyframe_rad: 10f64.to_radians(),
            seed: 0,
        }
    }
}

/// How one frame went.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackStatus {
    /// The first frame (or the first after a loss): it becomes the keyframe, the pose stays.
    Started,
    /// A trusted fit against the keyframe.
    Ok,
    /// No trusted fit: the pose stays where it was.
    Lost,
}

/// The outcome of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    pub status: TrackStatus,
    /// Camera pose (optical frame) in the odometry frame.
    pub camera: Pose3,
    /// Descriptor matches with the keyframe, and how many the fit explains.
    pub matches: usize,
    pub inliers: usize,
}

/// Features of one frame that have a depth, with their 3-D points in the optical frame.
struct Lifted {
    descriptors: Vec<Descriptor>,
    points: Vec<Vector3<f64>>,
}

struct Keyframe {
    lifted: Lifted,
    /// Its camera pose in the odometry frame.
    camera: Pose3,
}

/// The odometry's state across frames.
pub struct RgbdOdometry {
    config: RgbdOdometryConfig,
    intrinsics: CameraIntrinsics,
    keyframe: Option<Keyframe>,
    camera: Pose3,
    last_stamp: Option<f64>,
    rng: ChaCha8Rng,
}

impl RgbdOdometry {
    /// Starts with the camera at `start` (the odometry frame's origin is the caller's choice).
    pub fn new(config: RgbdOdometryConfig, intrinsics: CameraIntrinsics, start: Pose3) -> Self {
        Self {
            config,
            intrinsics,
            keyframe: None,
            camera: start,
            last_stamp: None,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
        }
    }

    /// Tracks one frame. `grey` and `depth` must be registered and of the intrinsics' size
    /// (the caller checks); `stamp` is in seconds.
    pub fn track(&mut self, grey: &GreyImage, depth: &DepthImage, stamp: f64) -> Track {
        let dt = self.last_stamp.map_or(0.0, |s| (stamp - s).max(0.0));
        self.last_stamp = Some(stamp);
        let lifted = self.lift(grey, depth);
        let Some(kf) = self.keyframe.take() else {
            return self.restart(lifted, TrackStatus::Started, 0, 0);
        };
        let matches = match_descriptors(
            &lifted.descriptors,
            &kf.lifted.descriptors,
            &self.config.features,
        );
        let src: Vec<Vector3<f64>> = matches.iter().map(|&(i, _)| lifted.points[i]).collect();
        let dst: Vec<Vector3<f64>> = matches.iter().map(|&(_, j)| kf.lifted.points[j]).collect();
        let fit = self.ransac(&src, &dst);
        let Some((kf_from_cur, inlier_set)) = fit else {
            return self.restart(lifted, TrackStatus::Lost, matches.len(), 0);
        };
        let kf_from_cur = self.refine_reprojection(kf_from_cur, &src, &dst, &inlier_set);
        let inliers = inlier_set.len();
        let camera = kf.camera * kf_from_cur;
        let step = self.camera.inverse() * camera;
        let cfg = &self.config;
        let trusted = inliers >= cfg.min_inliers
            && inliers as f64 >= cfg.min_inlier_ratio * matches.len() as f64
            && step.translation.vector.norm() <= cfg.max_speed_m_s * dt.max(1.0 / 30.0)
            && step.rotation.angle() <= cfg.max_turn_rate_rad_s * dt.max(1.0 / 30.0);
        if !trusted {
            return self.restart(lifted, TrackStatus::Lost, matches.len(), inliers);
        }
        self.camera = camera;
        let renew = (inliers as f64) < cfg.keyframe_inlier_frac * kf.lifted.points.len() as f64
            || kf_from_cur.translation.vector.norm() >= cfg.keyframe_m
            || kf_from_cur.rotation.angle() >= cfg.keyframe_rad;
        self.keyframe = Some(if renew {
            Keyframe { lifted, camera }
        } else {
            kf
        });
        Track {
            status: TrackStatus::Ok,
            camera,
            matches: matches.len(),
            inliers,
        }
    }

    /// Makes this frame the keyframe at the current pose.
    fn restart(
        &mut self,
        lifted: Lifted,
        status: TrackStatus,
        matches: usize,
        inliers: usize,
    ) -> Track {
        self.keyframe = Some(Keyframe {
            lifted,
            camera: self.camera,
        });
        Track {
            status,
            camera: self.camera,
            matches,
            inliers,
        }
    }

    /// Detects features and keeps those with a usable depth (§7.2): the depth at the rounded
    /// pixel, or the median of the valid depths of its 3×3 window.
    fn lift(&self, grey: &GreyImage, depth: &DepthImage) -> Lifted {
        let intr = &self.intrinsics;
        let mut lifted = Lifted {
            descriptors: Vec::new(),
            points: Vec::new(),
        };
        for f in detect(grey, &self.config.features) {
            let (u, v) = (f.keypoint.x.round() as i64, f.keypoint.y.round() as i64);
            let Some(z) = depth_at(depth, u, v) else {
                continue;
            };
            if !(self.config.min_depth_m..=self.config.max_depth_m).contains(&z) {
                continue;
            }
            let p = intr.back_project(f64::from(f.keypoint.x), f64::from(f.keypoint.y), z);
            lifted.points.push(Vector3::from(p));
            lifted.descriptors.push(f.descriptor);
        }
        lifted
    }

    fn inlier_radius(&self, p: &Vector3<f64>) -> f64 {
        self.config
            .inlier_min_m
            .max(self.config.inlier_depth_coeff * p.z * p.z)
    }

    /// Indices of the pairs that `t` maps within `inlier_px` of their keyframe pixel and within
    /// the inlier depth error of their keyframe depth.
    fn inliers(&self, t: &Pose3, src: &[Vector3<f64>], dst: &[Vector3<f64>]) -> Vec<usize> {
        let (fx, fy) = (self.intrinsics.fx, self.intrinsics.fy);
        let px2 = self.config.inlier_px * self.config.inlier_px;
        (0..src.len())
            .filter(|&i| {
                let (m, d) = ((t * Point3::from(src[i])).coords, dst[i]);
                if m.z <= 0.0 || (m.z - d.z).abs() >= self.inlier_radius(&d) {
                    return false;
                }
                let du = fx * (m.x / m.z - d.x / d.z);
                let dv = fy * (m.y / m.z - d.y / d.z);
                du * du + dv * dv < px2
            })
            .collect()
    }

    /// The rigid motion mapping `src` onto `dst` by RANSAC over 3-point samples, refitted on
    /// all inliers (§7.4); with the inliers' indices.
    fn ransac(
        &mut self,
        src: &[Vector3<f64>],
        dst: &[Vector3<f64>],
    ) -> Option<(Pose3, Vec<usize>)> {
        let n = src.len();
        if n < 3 {
            return None;
        }
        let mut best: Option<(Pose3, Vec<usize>)> = None;
        let mut needed = self.config.max_iterations;
        let mut k = 0;
        while k < needed {
            k += 1;
            let s = sample3(&mut self.rng, n);
            let area = (dst[s[1]] - dst[s[0]])
                .cross(&(dst[s[2]] - dst[s[0]]))
                .norm()
                / 2.0;
            if area < self.config.min_sample_area_m2 {
                continue;
            }
            let Some(t) = rigid(&s.map(|i| src[i]), &s.map(|i| dst[i])) else {
                continue;
            };
            let inl = self.inliers(&t, src, dst);
            if best.as_ref().is_none_or(|(_, b)| inl.len() > b.len()) {
                let w = inl.len() as f64 / n as f64;
                needed = iterations_for(w, self.config.confidence).min(self.config.max_iterations);
                best = Some((t, inl));
            }
        }
        let (mut t, mut inl) = best?;
        // Refit on the inliers while that gains some (twice at most).
        for _ in 0..2 {
            let sub = |v: &[Vector3<f64>]| inl.iter().map(|&i| v[i]).collect::<Vec<_>>();
            let Some(refit) = rigid(&sub(src), &sub(dst)) else {
                break;
            };
            let again = self.inliers(&refit, src, dst);
            if again.len() < inl.len() {
                break;
            }
            (t, inl) = (refit, again);
        }
        Some((t, inl))
    }

    /// §7.5: Gauss-Newton on the reprojection error of the keyframe points `dst[i]` into the
    /// current image (where `src[i]` was seen), Huber-weighted, over the inliers. The image
    /// places a point far better than the depth does (on a floor seen 3 m off, half a pixel is
    /// 3 cm of depth), so this mends the depth noise the 3-D fit absorbed. Kept only if it
    /// lowers the cost.
    fn refine_reprojection(
        &self,
        kf_from_cur: Pose3,
        src: &[Vector3<f64>],
        dst: &[Vector3<f64>],
        inliers: &[usize],
    ) -> Pose3 {
        let intr = &self.intrinsics;
        let delta = self.config.huber_px;
        let pixel = |p: &Vector3<f64>| Vector2::from(intr.project([p.x, p.y, p.z]));
        let huber = |e: f64| {
            if e <= delta {
                0.5 * e * e
            } else {
                delta * (e - 0.5 * delta)
            }
        };
        let cost = |cur_from_kf: &Pose3| -> f64 {
            inliers
                .iter()
                .map(|&i| {
                    let p = (cur_from_kf * Point3::from(dst[i])).coords;
                    if p.z <= 1e-6 {
                        return huber(1e3);
                    }
                    huber((pixel(&p) - pixel(&src[i])).norm())
                })
                .sum()
        };
        let start = kf_from_cur.inverse();
        let mut best = (start, cost(&start));
        let mut pose = start;
        for _ in 0..self.config.refine_iterations {
            let mut h = Matrix6::<f64>::zeros();
            let mut g = Vector6::<f64>::zeros();
            for &i in inliers {
                let p = (pose * Point3::from(dst[i])).coords;
                if p.z <= 1e-6 {
                    continue;
                }
                let r = pixel(&p) - pixel(&src[i]);
                let w = if r.norm() <= delta {
                    1.0
                } else {
                    delta / r.norm()
                };
                let (iz, iz2) = (1.0 / p.z, 1.0 / (p.z * p.z));
                let d_proj = Matrix2x3::new(
                    intr.fx * iz,
                    0.0,
                    -intr.fx * p.x * iz2,
                    0.0,
                    intr.fy * iz,
                    -intr.fy * p.y * iz2,
                );
                // A left perturbation exp(ω, τ): δp = ω × p + τ.
                let mut d_point = Matrix3x6::<f64>::zeros();
                d_point
                    .fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&(-p.cross_matrix()));
                d_point
                    .fixed_view_mut::<3, 3>(0, 3)
                    .copy_from(&Matrix3::identity());
                let j = d_proj * d_point;
                h += w * j.transpose() * j;
                g += w * j.transpose() * r;
            }
            let Some(step) = h.cholesky().map(|c| c.solve(&(-g))) else {
                break;
            };
            let update = Isometry3::new(
                Vector3::new(step[3], step[4], step[5]),
                Vector3::new(step[0], step[1], step[2]),
            );
            pose = update * pose;
            let c = cost(&pose);
            if c < best.1 {
                best = (pose, c);
            }
            if step.norm() < 1e-9 {
                break;
            }
        }
        best.0.inverse()
    }
}

/// Depth in metres at pixel (u, v), else the median of the valid depths of its 3×3 window.
fn depth_at(depth: &DepthImage, u: i64, v: i64) -> Option<f64> {
    let (w, h) = (i64::from(depth.width), i64::from(depth.height));
    let read = |u: i64, v: i64| {
        ((0..w).contains(&u) && (0..h).contains(&v))
            .then(|| depth.depth_m(u as u32, v as u32))
            .flatten()
    };
    if let Some(z) = read(u, v) {
        return Some(f64::from(z));
    }
    let mut near: Vec<f32> = (-1..=1)
        .flat_map(|dv| (-1..=1).map(move |du| (du, dv)))
        .filter_map(|(du, dv)| read(u + du, v + dv))
        .collect();
    if near.is_empty() {
        return None;
    }
    near.sort_by(f32::total_cmp);
    Some(f64::from(near[near.len() / 2]))
}

/// Three distinct indices below `n` (n ≥ 3).
fn sample3(rng: &mut ChaCha8Rng, n: usize) -> [usize; 3] {
    let a = rng.random_range(0..n);
    let mut b = rng.random_range(0..n - 1);
    if b >= a {
        b += 1;
    }
    let mut c = rng.random_range(0..n - 2);
    for lower in [a.min(b), a.max(b)] {
        if c >= lower {
            c += 1;
        }
    }
    [a, b, c]
}

/// RANSAC iterations for one all-inlier 3-sample with `confidence`, at inlier ratio `w`.
fn iterations_for(w: f64, confidence: f64) -> usize {
    let p = w.powi(3);
    if p >= 1.0 {
        return 1;
    }
    if p <= 0.0 {
        return usize::MAX;
    }
    ((1.0 - confidence).ln() / (1.0 - p).ln()).ceil().max(1.0) as usize
}

/// Kabsch: the rotation and translation that map `src` onto `dst` in least squares.
fn rigid(src: &[Vector3<f64>], dst: &[Vector3<f64>]) -> Option<Pose3> {
    let s = fit_similarity(src, dst, false)?;
    if s.degenerate {
        return None;
    }
    Some(Isometry3::from_parts(
        Translation3::from(s.translation),
        UnitQuaternion::from_rotation_matrix(&s.rotation),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ransac_iterations_follow_the_inlier_ratio() {
        // §7.4: w = 0.5 needs 35 iterations for 99 %.
        assert_eq!(iterations_for(0.5, 0.99), 35);
        assert_eq!(iterations_for(1.0, 0.99), 1);
        assert!(iterations_for(0.1, 0.99) > 300);
    }

    #[test]
    fn three_samples_are_distinct() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for n in [3, 4, 10] {
            for _ in 0..200 {
                let [a, b, c] = sample3(&mut rng, n);
                assert!(a != b && b != c && a != c && a.max(b).max(c) < n);
            }
        }
    }

    #[test]
    fn ransac_recovers_a_motion_through_outliers() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let truth = Isometry3::new(
            Vector3::new(0.05, -0.02, 0.08),
            Vector3::new(0.01, 0.12, -0.02),
        );
        let src: Vec<Vector3<f64>> = (0..120)
            .map(|_| {
                Vector3::new(
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(0.8..3.5),
                )
            })
            .collect();
        let mut dst: Vec<Vector3<f64>> = src
            .iter()
            .map(|p| (truth * Point3::from(*p)).coords)
            .collect();
        // 40 % of the matches are wrong.
        for d in dst.iter_mut().take(48) {
            *d += Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                0.5,
            );
        }
        let mut vo = RgbdOdometry::new(
            RgbdOdometryConfig::default(),
            CameraIntrinsics::kinect_320x240(),
            Pose3::identity(),
        );
        let (t, inliers) = vo.ransac(&src, &dst).unwrap();
        assert_eq!(inliers.len(), 72);
        assert!((t.translation.vector - truth.translation.vector).norm() < 1e-9);
        assert!(t.rotation.angle_to(&truth.rotation) < 1e-9);
    }

    #[test]
    fn a_blank_view_is_lost_and_keeps_the_pose() {
        let intr = CameraIntrinsics::kinect_320x240();
        let start = Isometry3::new(Vector3::new(1.0, 2.0, 0.5), Vector3::zeros());
        let mut vo = RgbdOdometry::new(RgbdOdometryConfig::default(), intr, start);
        let grey = GreyImage {
            width: 320,
            height: 240,
            data: vec![128; 320 * 240],
        };
        let depth = DepthImage::new(320, 240, vec![10_000; 320 * 240], 5000.0).unwrap();
        assert_eq!(vo.track(&grey, &depth, 0.0).status, TrackStatus::Started);
        let t = vo.track(&grey, &depth, 0.1);
        assert_eq!((t.status, t.matches, t.inliers), (TrackStatus::Lost, 0, 0));
        assert_eq!(t.camera, start);
    }

    #[test]
    fn depth_falls_back_to_the_median_of_the_window() {
        let mut raw = vec![0u16; 9];
        raw[0] = 1000;
        raw[1] = 3000;
        raw[3] = 2000;
        let d = DepthImage::new(3, 3, raw, 1000.0).unwrap();
        assert_eq!(depth_at(&d, 0, 0), Some(1.0));
        // Centre has no reading; the window holds 1, 3 and 2 m.
        assert_eq!(depth_at(&d, 1, 1), Some(2.0));
        assert_eq!(depth_at(&d, 2, 2), None);
    }
}
