//! §9 Monte-Carlo localisation: odometry motion model, likelihood-field weighting, systematic
//! resampling on N_eff, and the pose estimate with the multi-modal rule.

use super::config::MclConfig;
use super::likelihood_field::LikelihoodField;
use crate::geometry::{Pose2, wrap_angle};
use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr_lite::normal;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// One pose hypothesis and its normalised weight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Particle {
    pub pose: Pose2,
    pub weight: f64,
}

/// Standard-normal samples without an extra crate (Box–Muller on the seeded generator).
mod rand_distr_lite {
    use rand::Rng;

    /// A sample of N(0, σ²).
    pub fn normal(rng: &mut impl Rng, sigma: f64) -> f64 {
        if sigma <= 0.0 {
            return 0.0;
        }
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random::<f64>();
        sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// Beams used for weighting: endpoints in the sensor frame.
#[derive(Debug, Clone, Default)]
pub struct BeamSet {
    pub points: Vec<(f64, f64)>,
}

impl BeamSet {
    /// Picks at most `max_beams` evenly spaced real returns of a scan (bearing, range) and puts
    /// them in the base frame with the sensor mount.
    pub fn from_returns(returns: &[(f64, f32)], max_beams: usize, mount: &Pose2) -> Self {
        let n = returns.len();
        if n == 0 {
            return Self::default();
        }
        let step = n.div_ceil(max_beams.max(1)).max(1);
        let points = returns
            .iter()
            .step_by(step)
            .map(|&(b, r)| {
                let r = f64::from(r);
                mount.transform_point(r * b.cos(), r * b.sin())
            })
            .collect();
        Self { points }
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

impl BeamSet {
    /// The beams whose endpoints, with the base at `pose`, satisfy `keep` (map-frame x, y).
    pub fn filtered(&self, pose: &Pose2, mut keep: impl FnMut(f64, f64) -> bool) -> Self {
        let points = self
            .points
            .iter()
            .zip(self.endpoints_at(pose))
            .filter(|(_, (x, y))| keep(*x, *y))
            .map(|(p, _)| *p)
            .collect();
        Self { points }
    }

    /// The beam endpoints in the map frame for a base pose.
    pub fn endpoints_at<'a>(&'a self, pose: &Pose2) -> impl Iterator<Item = (f64, f64)> + 'a {
        let (s, c) = pose.theta.sin_cos();
        let (x0, y0) = (pose.x, pose.y);
        self.points
            .iter()
            .map(move |&(px, py)| (x0 + c * px - s * py, y0 + s * px + c * py))
    }
}

/// The mean of ln q over the beams at a base pose.
pub fn mean_log_score(field: &LikelihoodField, beams: &BeamSet, pose: &Pose2) -> f64 {
    if beams.is_empty() {
        return f64::NEG_INFINITY;
    }
    let (s, c) = pose.theta.sin_cos();
    let mut total = 0.0f64;
    for &(px, py) in &beams.points {
        let x = pose.x + c * px - s * py;
        let y = pose.y + s * px + c * py;
        total += f64::from(field.log_score(x, y));
    }
    total / beams.len() as f64
}

/// Outcome of one weighting step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correction {
    /// s_t of §10: the best particle's geometric-mean beam score.
    pub best_score: f64,
    /// Mean of the particles' geometric-mean scores before normalisation.
    pub mean_score: f64,
    pub n_eff: f64,
    pub resampled: bool,
}

/// The particle filter.
#[derive(Debug, Clone)]
pub struct ParticleFilter {
    config: MclConfig,
    poses: Vec<Pose2>,
    log_w: Vec<f64>,
}

impl ParticleFilter {
    /// §9.1: all particles around `pose` with σ_xy and σ_θ.
    pub fn new(
        config: MclConfig,
        pose: Pose2,
        sigma_xy_m: f64,
        sigma_theta_rad: f64,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let mut f = Self {
            config,
            poses: Vec::new(),
            log_w: Vec::new(),
        };
        f.reseed(&[(pose, 1.0)], sigma_xy_m, sigma_theta_rad, 0.0, 0.0, rng);
        f
    }

    pub fn len(&self) -> usize {
        self.poses.len()
    }

    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// §11 step 3: draws particles around weighted seed poses with a Gaussian spread, and a
    /// `uniform_fraction` uniformly within `uniform_radius_m` of the first seed. Weights reset.
    pub fn reseed(
        &mut self,
        seeds: &[(Pose2, f64)],
        sigma_xy_m: f64,
        sigma_theta_rad: f64,
        uniform_fraction: f64,
        uniform_radius_m: f64,
        rng: &mut ChaCha8Rng,
    ) {
        let n = self.config.particles;
        self.poses.clear();
        self.log_w = vec![0.0; n];
        if seeds.is_empty() {
            self.poses = vec![Pose2::identity(); n];
            return;
        }
        let n_uniform = ((n as f64) * uniform_fraction.clamp(0.0, 1.0)).round() as usize;
        let total: f64 = seeds.iter().map(|s| s.1.max(0.0)).sum::<f64>().max(1e-300);
        let n_gauss = n - n_uniform;
        let mut assigned = 0;
        for (k, (pose, w)) in seeds.iter().enumerate() {
            let count = if k + 1 == seeds.len() {
                n_gauss - assigned
            } else {
                ((n_gauss as f64) * w.max(0.0) / total).round() as usize
            }
            .min(n_gauss - assigned);
            for _ in 0..count {
                self.poses.push(Pose2::new(
                    pose.x + normal(rng, sigma_xy_m),
                    pose.y + normal(rng, sigma_xy_m),
                    pose.theta + normal(rng, sigma_theta_rad),
                ));
            }
            assigned += count;
        }
        let c = seeds[0].0;
        while self.poses.len() < n {
            let r = uniform_radius_m * rng.random::<f64>().sqrt();
            let a = std::f64::consts::TAU * rng.random::<f64>();
            let th = std::f64::consts::TAU * rng.random::<f64>();
            self.poses
                .push(Pose2::new(c.x + r * a.cos(), c.y + r * a.sin(), th));
        }
    }

    /// §9.2 motion model for the odometry increment `delta` (base frame), or the lost-odometry
    /// spread when `delta` is `None`.
    pub fn predict(&mut self, delta: Option<&Pose2>, rng: &mut ChaCha8Rng) {
        let c = &self.config;
        let (d, sx, st) = match delta {
            Some(d) => {
                let dist = d.x.hypot(d.y);
                let sx = c.alpha_tt * dist + c.alpha_tr * d.theta.abs() + c.sigma_xy0_m;
                let st = c.alpha_rr * d.theta.abs() + c.alpha_rt * dist + c.sigma_theta0_rad;
                (*d, sx, st)
            }
            None => (Pose2::identity(), 0.10, 10f64.to_radians()),
        };
        for p in &mut self.poses {
            let dx = d.x + normal(rng, sx);
            let dy = d.y + normal(rng, sx);
            let dt = d.theta + normal(rng, st);
            let (s, co) = p.theta.sin_cos();
            *p = Pose2::new(p.x + co * dx - s * dy, p.y + s * dx + co * dy, p.theta + dt);
        }
    }

    /// §9.3/§9.4: weights every particle by the likelihood field at temperature `tau`, then
    /// resamples systematically when N_eff < N/2.
    pub fn correct(
        &mut self,
        field: &LikelihoodField,
        beams: &BeamSet,
        tau: f64,
        rng: &mut ChaCha8Rng,
    ) -> Correction {
        let b = beams.len().max(1) as f64;
        let mut best = f64::NEG_INFINITY;
        let mut mean = 0.0;
        for (p, lw) in self.poses.iter().zip(self.log_w.iter_mut()) {
            let m = mean_log_score(field, beams, p);
            best = best.max(m);
            mean += m.exp();
            *lw += tau * m * b;
        }
        mean /= self.poses.len().max(1) as f64;
        let w = self.weights();
        let n_eff = 1.0 / w.iter().map(|x| x * x).sum::<f64>();
        let resampled = n_eff < self.poses.len() as f64 / 2.0;
        if resampled {
            self.resample(&w, rng);
        }
        Correction {
            best_score: best.exp(),
            mean_score: mean,
            n_eff,
            resampled,
        }
    }

    /// Normalised weights (log-sum-exp).
    pub fn weights(&self) -> Vec<f64> {
        let max = self.log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let e: Vec<f64> = self.log_w.iter().map(|l| (l - max).exp()).collect();
        let s: f64 = e.iter().sum();
        e.into_iter().map(|x| x / s).collect()
    }

    /// Current N_eff.
    pub fn n_eff(&self) -> f64 {
        1.0 / self.weights().iter().map(|x| x * x).sum::<f64>()
    }

    fn resample(&mut self, w: &[f64], rng: &mut ChaCha8Rng) {
        let idx = systematic_resample(w, self.poses.len(), rng.random::<f64>());
        self.poses = idx.into_iter().map(|i| self.poses[i]).collect();
        self.log_w.iter_mut().for_each(|l| *l = 0.0);
    }

    /// The particles with their normalised weights.
    pub fn particles(&self) -> Vec<Particle> {
        self.poses
            .iter()
            .zip(self.weights())
            .map(|(p, w)| Particle {
                pose: *p,
                weight: w,
            })
            .collect()
    }

    /// Moves every particle rigidly by the correction that takes `from` to `to` (used when a
    /// scan match or a pose-graph optimisation corrects the estimate).
    pub fn shift(&mut self, from: &Pose2, to: &Pose2) {
        let t = to.compose(&from.inverse());
        for p in &mut self.poses {
            *p = t.compose(p);
        }
    }

    /// The weighted covariance of (x, y, θ) about `about` (θ differences wrapped): how far the
    /// cloud lets the estimate move.
    pub fn covariance(&self, about: &Pose2) -> Matrix3<f64> {
        let mut cov = Matrix3::zeros();
        for (p, w) in self.poses.iter().zip(self.weights()) {
            let d = Vector3::new(
                p.x - about.x,
                p.y - about.y,
                wrap_angle(p.theta - about.theta),
            );
            cov += w * d * d.transpose();
        }
        cov
    }

    /// §9.5: weighted mean; if the spread is over 0.5 m, the mean of the heaviest 0.25 m cluster,
    /// unless the cloud is merely diffuse: when the mean has at least half as much weight within
    /// 0.5 m as that cluster's mean has, the mean stays (in a diffuse cloud the heaviest cell is
    /// chance, and the estimate jumped metres from frame to frame in an open hall).
    pub fn estimate(&self) -> Pose2 {
        let w = self.weights();
        let mean = weighted_mean(self.poses.iter().copied().zip(w.iter().copied()));
        let spread = self
            .poses
            .iter()
            .zip(&w)
            .map(|(p, w)| w * ((p.x - mean.x).powi(2) + (p.y - mean.y).powi(2)))
            .sum::<f64>()
            .sqrt();
        if spread <= 0.5 {
            return mean;
        }
        let cell = |p: &Pose2| ((p.x / 0.25).floor() as i64, (p.y / 0.25).floor() as i64);
        let mut clusters: HashMap<(i64, i64), f64> = HashMap::new();
        for (p, wi) in self.poses.iter().zip(&w) {
            *clusters.entry(cell(p)).or_insert(0.0) += wi;
        }
        let Some(best) = clusters
            .iter()
            .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(a.0)))
            .map(|(k, _)| *k)
        else {
            return mean;
        };
        let mode = weighted_mean(
            self.poses
                .iter()
                .copied()
                .zip(w.iter().copied())
                .filter(|(p, _)| cell(p) == best),
        );
        let near = |c: &Pose2| -> f64 {
            self.poses
                .iter()
                .zip(&w)
                .filter(|(p, _)| (p.x - c.x).hypot(p.y - c.y) <= 0.5)
                .map(|(_, w)| w)
                .sum()
        };
        if near(&mean) >= 0.5 * near(&mode) {
            mean
        } else {
            mode
        }
    }
}

/// Smallest spread a prior is given (0.03 m, 1°), so a cloud collapsed by resampling still
/// admits the centimetres a scan match legitimately moves.
const MIN_PRIOR_SIGMA: [f64; 3] = [0.03, 0.03, 0.017_453_292_519_943_295];

/// The squared Mahalanobis distance of the step `from` → `to` under the covariance `cov` of
/// (x, y, θ), widened by a small floor; infinite if the covariance is degenerate.
pub fn step_mahalanobis2(from: &Pose2, to: &Pose2, cov: &Matrix3<f64>) -> f64 {
    let floor = Matrix3::from_diagonal(&Vector3::from(MIN_PRIOR_SIGMA.map(|s| s * s)));
    let d = Vector3::new(
        to.x - from.x,
        to.y - from.y,
        wrap_angle(to.theta - from.theta),
    );
    match (cov + floor).try_inverse() {
        Some(inv) => (d.transpose() * inv * d)[(0, 0)],
        None => f64::INFINITY,
    }
}

/// Half-widths (x/y, θ) of the box that holds every step within squared Mahalanobis distance
/// `chi2` of the covariance `cov` (with the same floor as `step_mahalanobis2`): searching beyond
/// it finds only steps the gate would refuse.
pub fn gate_half_widths(cov: &Matrix3<f64>, chi2: f64) -> (f64, f64) {
    let k = chi2.max(0.0).sqrt();
    let sd = |i: usize| (cov[(i, i)].max(0.0) + MIN_PRIOR_SIGMA[i].powi(2)).sqrt();
    (k * sd(0).max(sd(1)), k * sd(2))
}

fn weighted_mean(items: impl Iterator<Item = (Pose2, f64)>) -> Pose2 {
    let (mut sw, mut x, mut y, mut s, mut c) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (p, w) in items {
        sw += w;
        x += w * p.x;
        y += w * p.y;
        s += w * p.theta.sin();
        c += w * p.theta.cos();
    }
    if sw <= 0.0 {
        return Pose2::identity();
    }
    Pose2::new(x / sw, y / sw, wrap_angle(s.atan2(c)))
}

/// Systematic (low-variance) resampling: one draw `u` in [0, 1), then `n` evenly spaced pointers
/// through the cumulative weights. Returns the chosen indices.
pub fn systematic_resample(weights: &[f64], n: usize, u: f64) -> Vec<usize> {
    let total: f64 = weights.iter().sum();
    let mut out = Vec::with_capacity(n);
    if weights.is_empty() || total <= 0.0 {
        return (0..n).map(|i| i % weights.len().max(1)).collect();
    }
    let step = total / n as f64;
    let mut pointer = u.clamp(0.0, 1.0 - f64::EPSILON) * step;
    let mut cum = weights[0];
    let mut i = 0;
    for _ in 0..n {
        while pointer > cum && i + 1 < weights.len() {
            i += 1;
            cum += weights[i];
        }
        out.push(i);
        pointer += step;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::Scan;
    use crate::slam::config::GridConfig;
    use crate::slam::dynamic_grid::DynamicGrid;
    use crate::slam::likelihood_field::BeamModel;
    use rand::SeedableRng;

    #[test]
    fn filtered_keeps_the_beams_that_end_in_mapped_space() {
        // The wall x = 2 mapped for |y| ≤ 0.4 only; beams to its unmapped part are dropped.
        let mut grid = DynamicGrid::new(GridConfig::default(), true);
        let ranges: Vec<f32> = (-10..=10)
            .map(|i| (2.0 / (f64::from(i) * 0.02).cos()) as f32)
            .collect();
        let seen = Scan::new(-0.2, 0.2, 0.02, 0.1, 10.0, &ranges).unwrap();
        grid.insert_scan(&Pose2::identity(), &seen, None, 0.0);
        let beams = BeamSet {
            points: vec![(2.0, 0.0), (2.0, 0.3), (2.0, 1.0), (2.0, -1.5)],
        };
        let kept = beams.filtered(&Pose2::identity(), |x, y| grid.is_known(x, y));
        assert_eq!(kept.points, vec![(2.0, 0.0), (2.0, 0.3)]);
        // From 1 m further along y the same beams end elsewhere on the wall.
        let kept = beams.filtered(&Pose2::new(0.0, -1.0, 0.0), |x, y| grid.is_known(x, y));
        assert_eq!(kept.points, vec![(2.0, 1.0)]);
    }

    #[test]
    fn covariance_is_the_spread_of_the_cloud() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let centre = Pose2::new(1.0, 2.0, 3.1);
        let f = ParticleFilter::new(MclConfig::default(), centre, 0.2, 0.05, &mut rng);
        let cov = f.covariance(&centre);
        assert!((cov[(0, 0)].sqrt() - 0.2).abs() < 0.02, "{cov}");
        assert!((cov[(1, 1)].sqrt() - 0.2).abs() < 0.02, "{cov}");
        // θ differences wrap across ±π.
        assert!((cov[(2, 2)].sqrt() - 0.05).abs() < 0.005, "{cov}");
    }

    #[test]
    fn step_mahalanobis_adds_the_floor() {
        let cov = Matrix3::from_diagonal(&Vector3::new(0.1f64.powi(2), 0.2f64.powi(2), 0.0));
        let from = Pose2::new(0.0, 0.0, 0.0);
        // 0.1² / (0.1² + 0.03²) = 0.917431…
        let d2 = step_mahalanobis2(&from, &Pose2::new(0.1, 0.0, 0.0), &cov);
        assert!((d2 - 0.917_431).abs() < 1e-6, "{d2}");
        // A pure 1° turn with no spread in θ: one floor σ.
        let d2 = step_mahalanobis2(&from, &Pose2::new(0.0, 0.0, 1f64.to_radians()), &cov);
        assert!((d2 - 1.0).abs() < 1e-9, "{d2}");
    }

    #[test]
    fn gate_half_widths_bound_the_gate() {
        let cov = Matrix3::from_diagonal(&Vector3::new(0.04f64.powi(2), 0.0, 0.0));
        let (xy, th) = gate_half_widths(&cov, 9.0);
        // 3·√(0.04² + 0.03²) = 0.15 m; 3·1° in θ.
        assert!((xy - 0.15).abs() < 1e-12, "{xy}");
        assert!((th - 3f64.to_radians()).abs() < 1e-12, "{th}");
        let from = Pose2::identity();
        assert!(step_mahalanobis2(&from, &Pose2::new(xy * 1.01, 0.0, 0.0), &cov) > 9.0);
    }

    #[test]
    fn systematic_resampling_keeps_n_and_follows_weights() {
        let idx = systematic_resample(&[0.1, 0.0, 0.6, 0.3], 10, 0.5);
        assert_eq!(idx.len(), 10);
        assert_eq!(idx.iter().filter(|&&i| i == 2).count(), 6);
        assert_eq!(idx.iter().filter(|&&i| i == 1).count(), 0);
        assert_eq!(idx.iter().filter(|&&i| i == 0).count(), 1);
    }

    /// Range from the origin to the walls of the box [-5, 5] × [-1, 1] along bearing `b`.
    fn box_range(b: f64) -> f32 {
        let (s, c) = b.sin_cos();
        let ty = if s.abs() > 1e-9 {
            1.0 / s.abs()
        } else {
            f64::INFINITY
        };
        let tx = if c.abs() > 1e-9 {
            4.99 / c.abs()
        } else {
            f64::INFINITY
        };
        ty.min(tx) as f32
    }

    fn corridor() -> DynamicGrid {
        let mut g = DynamicGrid::new(GridConfig::default(), false);
        let ranges: Vec<f32> = (0..361)
            .map(|i| {
                box_range(-std::f64::consts::PI + std::f64::consts::TAU * f64::from(i) / 360.0)
            })
            .collect();
        let scan = Scan::new(
            -std::f64::consts::PI,
            std::f64::consts::PI,
            std::f64::consts::TAU / 360.0,
            0.05,
            20.0,
            &ranges,
        )
        .unwrap();
        for k in 0..3 {
            g.insert_scan(&Pose2::identity(), &scan, None, f64::from(k));
        }
        g
    }

    #[test]
    fn weights_of_a_corridor_peak_at_the_true_pose() {
        let g = corridor();
        let model = BeamModel {
            z_hit: 0.9,
            z_rand: 0.1,
            sigma_hit_m: 0.1,
            d_max_m: 2.0,
        };
        let field = LikelihoodField::build(&g, 0.0, 0.0, 8.0, model);
        assert!(field.occupied_cells() > 50);
        let pts: Vec<(f64, f32)> = (0..60)
            .map(|i| {
                let b = -std::f64::consts::PI + std::f64::consts::TAU * f64::from(i) / 60.0 + 0.01;
                (b, box_range(b))
            })
            .collect();
        let beams = BeamSet::from_returns(&pts, 60, &Pose2::identity());
        let mut best = (f64::NEG_INFINITY, Pose2::identity());
        for ix in -10..=10 {
            for iy in -10..=10 {
                let p = Pose2::new(f64::from(ix) * 0.05, f64::from(iy) * 0.05, 0.0);
                let s = mean_log_score(&field, &beams, &p);
                if s > best.0 {
                    best = (s, p);
                }
            }
        }
        assert!(
            best.1.x.abs() <= 0.05 && best.1.y.abs() <= 0.05,
            "{:?}",
            best.1
        );
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut pf = ParticleFilter::new(
            MclConfig::default(),
            Pose2::new(0.2, 0.1, 0.0),
            0.15,
            0.02,
            &mut rng,
        );
        for _ in 0..5 {
            pf.predict(Some(&Pose2::identity()), &mut rng);
            pf.correct(&field, &beams, MclConfig::default().temperature, &mut rng);
        }
        let e = pf.estimate();
        assert!(e.y.abs() < 0.06 && e.x.abs() < 0.1, "{e:?}");
    }

    #[test]
    fn estimate_picks_the_heaviest_mode() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let cfg = MclConfig {
            particles: 100,
            ..MclConfig::default()
        };
        let mut pf = ParticleFilter::new(cfg, Pose2::identity(), 0.0, 0.0, &mut rng);
        pf.reseed(
            &[
                (Pose2::new(0.0, 0.0, 0.0), 0.7),
                (Pose2::new(5.0, 0.0, 0.0), 0.3),
            ],
            0.01,
            0.01,
            0.0,
            0.0,
            &mut rng,
        );
        let e = pf.estimate();
        assert!(e.x.abs() < 0.05, "{e:?}");
    }

    #[test]
    fn a_diffuse_cloud_keeps_its_mean() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let cfg = MclConfig {
            particles: 500,
            ..MclConfig::default()
        };
        let mut pf = ParticleFilter::new(cfg, Pose2::identity(), 0.0, 0.0, &mut rng);
        // One wide mode (σ 1.5 m): its heaviest 0.25 m cell lies wherever chance put it.
        pf.reseed(
            &[(Pose2::new(2.0, -1.0, 0.0), 1.0)],
            1.5,
            0.01,
            0.0,
            0.0,
            &mut rng,
        );
        let e = pf.estimate();
        let mean = weighted_mean(pf.poses.iter().copied().zip(pf.weights()));
        assert!(e.distance(&mean) < 1e-9, "{e:?} vs mean {mean:?}");
        assert!(e.distance(&Pose2::new(2.0, -1.0, 0.0)) < 0.3, "{e:?}");
    }
}
