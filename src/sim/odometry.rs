//! Wheel odometry of a differential-drive base, integrated from noisy encoder increments.
//! Errors are systematic (true wheel radii and wheelbase differ from the nominal ones the
//! integrator uses) and random (per-increment slip), so the estimate drifts like a real robot's.

use super::noise::gaussian;
use crate::geometry::{Pose2, wrap_angle};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Encoder and error model of the base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OdometryModel {
    /// Nominal wheel radius the integrator assumes, metres.
    pub wheel_radius_m: f64,
    /// Nominal distance between the wheels, metres.
    pub wheelbase_m: f64,
    pub ticks_per_rev: u32,
    /// Encoder sampling rate, Hz.
    pub rate_hz: f64,
    /// Relative error of the true left wheel radius (0.001 = 0.1 % larger than nominal).
    pub left_radius_error: f64,
    pub right_radius_error: f64,
    /// Relative error of the true wheelbase.
    pub wheelbase_error: f64,
    /// Standard deviation of the slip per increment, as a fraction of that increment.
    pub slip_sigma: f64,
}

impl Default for OdometryModel {
    fn default() -> Self {
        Self {
            wheel_radius_m: 0.08,
            wheelbase_m: 0.40,
            ticks_per_rev: 4096,
            rate_hz: 100.0,
            left_radius_error: 0.0008,
            right_radius_error: -0.0004,
            wheelbase_error: 0.005,
            slip_sigma: 0.02,
        }
    }
}

/// The integrator: true base motion in, the odometry pose (in its own drifting frame) out.
#[derive(Debug, Clone)]
pub struct WheelOdometry {
    model: OdometryModel,
    pose: Pose2,
    /// Fractional encoder ticks not yet counted (left, right).
    residual: [f64; 2],
}

impl WheelOdometry {
    /// Starts at the identity of the odometry frame.
    pub fn new(model: OdometryModel) -> Self {
        Self {
            model,
            pose: Pose2::identity(),
            residual: [0.0; 2],
        }
    }

    /// The current odometry pose.
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// Feeds one encoder period of true motion, from base pose `a` to base pose `b`.
    pub fn step(&mut self, a: &Pose2, b: &Pose2, rng: &mut ChaCha8Rng) {
        let m = &self.model;
        let rel = a.between(b);
        let dtheta = wrap_angle(b.theta - a.theta);
        let ds = rel.x.hypot(rel.y) * if rel.x < 0.0 { -1.0 } else { 1.0 };
        let half_base_true = m.wheelbase_m * (1.0 + m.wheelbase_error) / 2.0;
        let travel_true = [ds - dtheta * half_base_true, ds + dtheta * half_base_true];
        let radius_true = [
            m.wheel_radius_m * (1.0 + m.left_radius_error),
            m.wheel_radius_m * (1.0 + m.right_radius_error),
        ];
        let ticks_per_rad = f64::from(m.ticks_per_rev) / std::f64::consts::TAU;
        let mut measured = [0.0; 2];
        for i in 0..2 {
            let slip = 1.0 + m.slip_sigma * gaussian(rng);
            let ticks = travel_true[i] / radius_true[i] * ticks_per_rad * slip + self.residual[i];
            let counted = ticks.round();
            self.residual[i] = ticks - counted;
            measured[i] = counted / ticks_per_rad * m.wheel_radius_m;
        }
        let ds_m = (measured[0] + measured[1]) / 2.0;
        let dth_m = (measured[1] - measured[0]) / m.wheelbase_m;
        let half = dth_m / 2.0;
        self.pose = self
            .pose
            .compose(&Pose2::new(ds_m * half.cos(), ds_m * half.sin(), dth_m));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::route::Route;
    use rand::SeedableRng;

    /// Drives `route` for `seconds` and returns (odometry, truth-in-odometry-frame) at the end.
    fn drive(
        model: OdometryModel,
        seed: u64,
        waypoints: &[[f64; 2]],
        seconds: f64,
    ) -> (Pose2, Pose2) {
        let route = Route::plan(waypoints, 1).unwrap();
        let mut odo = WheelOdometry::new(model);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let start = route.pose_at(0.0);
        let dt = 1.0 / model.rate_hz;
        let mut prev = start;
        let n = (seconds / dt) as usize;
        for k in 1..=n {
            let p = route.pose_at(k as f64 * dt);
            odo.step(&prev, &p, &mut rng);
            prev = p;
        }
        (odo.pose(), start.between(&prev))
    }

    #[test]
    fn noiseless_odometry_follows_the_truth() {
        let model = OdometryModel {
            left_radius_error: 0.0,
            right_radius_error: 0.0,
            wheelbase_error: 0.0,
            slip_sigma: 0.0,
            ..OdometryModel::default()
        };
        let square = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]];
        let (odo, truth) = drive(model, 1, &square, 40.0);
        assert!(odo.distance(&truth) < 0.01, "{odo:?} vs {truth:?}");
    }

    #[test]
    fn drift_grows_with_distance() {
        let line = [[0.0, 0.0], [60.0, 0.0]];
        let mut short = 0.0;
        let mut long = 0.0;
        for seed in 0..8 {
            let (o, t) = drive(OdometryModel::default(), seed, &line, 30.0);
            short += o.distance(&t);
            let (o, t) = drive(OdometryModel::default(), seed, &line, 120.0);
            long += o.distance(&t);
        }
        assert!(long > 2.0 * short, "short {short} long {long}");
    }

    #[test]
    fn wheel_radius_mismatch_bends_a_straight_line() {
        // A larger left wheel turns fewer times per metre, so the integrator under-counts the
        // left wheel and believes the robot turns left while it drives straight. Averaged over
        // seeds, the bias shows through the random slip.
        let model = OdometryModel {
            left_radius_error: 0.004,
            right_radius_error: 0.0,
            ..OdometryModel::default()
        };
        let line = [[0.0, 0.0], [40.0, 0.0]];
        let mut bias = 0.0;
        for seed in 0..6 {
            let (o, t) = drive(model, seed, &line, 60.0);
            bias += wrap_angle(o.theta - t.theta);
        }
        bias /= 6.0;
        // Expected: the missing left travel, εL/(1 + εL)·distance, over the wheelbase.
        let travelled = Route::plan(&line, 1).unwrap().pose_at(60.0).x;
        let expected = 0.004 / 1.004 * travelled / 0.40;
        assert!(
            (bias - expected).abs() < 0.3 * expected.abs(),
            "bias {bias}, expected {expected}"
        );
    }
}
