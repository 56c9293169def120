//! Properties of aligned ATE: a rigid motion of the estimate leaves the SE(3)-aligned ATE
//! unchanged, a rigid motion plus a scale leaves the Sim(3)-aligned ATE unchanged.

use dikslam::eval::{Alignment, AteOptions, Relation, TimedPose, Trajectory, ate};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn vec3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// A ground truth of 6–30 random poses and an estimate of it with noise in position and angle.
fn trajectories() -> impl Strategy<Value = (Trajectory, Trajectory)> {
    prop::collection::vec((vec3(5.0), vec3(3.0), vec3(0.2), vec3(0.1)), 6..30).prop_map(|v| {
        let mut gt = Trajectory::default();
        let mut est = Trajectory::default();
        for (k, (p, r, dp, dr)) in v.into_iter().enumerate() {
            let stamp = k as f64 * 0.1;
            let rot = UnitQuaternion::from_scaled_axis(r);
            gt.poses.push(TimedPose {
                stamp,
                pose: Isometry3::from_parts(Translation3::from(p), rot),
            });
            est.poses.push(TimedPose {
                stamp,
                pose: Isometry3::from_parts(
                    Translation3::from(p + dp),
                    UnitQuaternion::from_scaled_axis(dr) * rot,
                ),
            });
        }
        (gt, est)
    })
}

/// `x ↦ s·R·x + t` applied to every pose of the estimate.
fn moved(est: &Trajectory, motion: &Isometry3<f64>, scale: f64) -> Trajectory {
    Trajectory {
        poses: est
            .poses
            .iter()
            .map(|p| {
                let t = motion.rotation * (p.pose.translation.vector * scale)
                    + motion.translation.vector;
                TimedPose {
                    stamp: p.stamp,
                    pose: Isometry3::from_parts(
                        Translation3::from(t),
                        motion.rotation * p.pose.rotation,
                    ),
                }
            })
            .collect(),
    }
}

fn options(alignment: Alignment, relation: Relation) -> AteOptions {
    AteOptions {
        alignment,
        relation,
        ..AteOptions::default()
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: RngSeed::Fixed(20_120_501),
        ..ProptestConfig::default()
    })]

    #[test]
    fn rigid_motion_leaves_se3_aligned_ate_unchanged(
        (gt, est) in trajectories(),
        axis_angle in vec3(3.0),
        shift in vec3(100.0),
    ) {
        let motion = Isometry3::from_parts(Translation3::from(shift), UnitQuaternion::from_scaled_axis(axis_angle));
        let other = moved(&est, &motion, 1.0);
        for relation in [Relation::Translation, Relation::AngleDeg] {
            let a = ate(&gt, &est, &options(Alignment::Se3, relation)).unwrap().stats;
            let b = ate(&gt, &other, &options(Alignment::Se3, relation)).unwrap().stats;
            prop_assert_eq!(a.pairs, b.pairs);
            prop_assert!(close(a.rmse, b.rmse), "{:?} rmse {} vs {}", relation, a.rmse, b.rmse);
            prop_assert!(close(a.max, b.max), "{:?} max {} vs {}", relation, a.max, b.max);
            prop_assert!(close(a.median, b.median));
        }
    }

    #[test]
    fn rigid_motion_and_scale_leave_sim3_aligned_ate_unchanged(
        (gt, est) in trajectories(),
        axis_angle in vec3(3.0),
        shift in vec3(100.0),
        scale in 0.05f64..20.0,
    ) {
        let motion = Isometry3::from_parts(Translation3::from(shift), UnitQuaternion::from_scaled_axis(axis_angle));
        let other = moved(&est, &motion, scale);
        let a = ate(&gt, &est, &options(Alignment::Sim3, Relation::Translation)).unwrap();
        let b = ate(&gt, &other, &options(Alignment::Sim3, Relation::Translation)).unwrap();
        prop_assert!(close(a.stats.rmse, b.stats.rmse), "rmse {} vs {}", a.stats.rmse, b.stats.rmse);
        prop_assert!(close(a.stats.mean, b.stats.mean));
        prop_assert!(close(a.stats.max, b.stats.max));
        prop_assert!((a.transform.scale / b.transform.scale / scale - 1.0).abs() < 1e-9);
    }

    #[test]
    fn unaligned_ate_of_the_ground_truth_itself_is_zero((gt, _est) in trajectories()) {
        let s = ate(&gt, &gt, &options(Alignment::None, Relation::Translation)).unwrap().stats;
        prop_assert_eq!(s.max, 0.0);
        prop_assert_eq!(s.pairs, gt.len());
    }
}
