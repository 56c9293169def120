//! Absolute trajectory error: associate, align, compare pose by pose (evo `evo_ape`).

use super::{
    Alignment, AssociationOptions, ErrorStats, EvalError, Matched, Relation, Similarity,
    Trajectory, associate, fit,
};

/// Everything that decides an ATE number.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AteOptions {
    pub association: AssociationOptions,
    pub alignment: Alignment,
    pub relation: Relation,
}

/// An ATE result: statistics, the per-pair errors and the aligned matched poses they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct AteResult {
    pub stats: ErrorStats,
    pub errors: Vec<f64>,
    /// Ground truth and the estimate after alignment, pair by pair.
    pub aligned: Matched,
    pub transform: Similarity,
}

/// ATE of `est` against `gt` with the given association, alignment and relation.
pub fn ate(
    gt: &Trajectory,
    est: &Trajectory,
    options: &AteOptions,
) -> Result<AteResult, EvalError> {
    let matched = associate(gt, est, &options.association)?;
    ate_matched(matched, options.alignment, options.relation)
}

/// ATE of already matched poses.
pub fn ate_matched(
    matched: Matched,
    alignment: Alignment,
    relation: Relation,
) -> Result<AteResult, EvalError> {
    let transform = fit(alignment, &matched.gt, &matched.est)?;
    let est: Vec<_> = matched.est.iter().map(|p| transform.apply(p)).collect();
    let errors: Vec<f64> = matched
        .gt
        .iter()
        .zip(&est)
        .map(|(g, e)| match relation {
            Relation::Translation => (e.pose.translation.vector - g.pose.translation.vector).norm(),
            _ => relation.of(&(e.pose.inverse() * g.pose)),
        })
        .collect();
    let stats = ErrorStats::from_errors(&errors).ok_or(EvalError::Empty {
        which: "associated",
    })?;
    Ok(AteResult {
        stats,
        errors,
        aligned: Matched {
            gt: matched.gt,
            est,
        },
        transform,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::TimedPose;
    use crate::geometry::{Pose2, Pose3};
    use nalgebra::{Translation3, UnitQuaternion};

    fn at(stamp: f64, x: f64, y: f64, z: f64) -> TimedPose {
        TimedPose {
            stamp,
            pose: Pose3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity()),
        }
    }

    #[test]
    fn horn_worked_check_through_the_whole_pipeline() {
        let gt = Trajectory {
            poses: vec![
                at(0.0, 0.0, 0.0, 0.0),
                at(1.0, 1.0, 0.0, 0.0),
                at(2.0, 0.0, 2.0, 0.0),
            ],
        };
        let est = Trajectory {
            poses: vec![
                at(0.0, 1.0, 2.0, 0.5),
                at(1.0, 1.0, 3.0, 0.5),
                at(2.0, -0.7, 2.0, 0.5),
            ],
        };
        let options = AteOptions {
            alignment: Alignment::Se3,
            ..AteOptions::default()
        };
        let r = ate(&gt, &est, &options).unwrap();
        assert_eq!(r.stats.pairs, 3);
        assert!((r.stats.rmse - 0.13735).abs() < 5e-6, "{}", r.stats.rmse);
        let none = ate(&gt, &est, &AteOptions::default()).unwrap();
        assert!(none.stats.rmse > 1.0);
    }

    #[test]
    fn rotation_error_is_the_angle_between_orientations() {
        let gt = Trajectory::from_planar([(0.0, Pose2::new(0.0, 0.0, 0.1))]);
        let est = Trajectory::from_planar([(0.0, Pose2::new(5.0, 0.0, 0.4))]);
        let options = AteOptions {
            relation: Relation::AngleDeg,
            ..AteOptions::default()
        };
        let r = ate(&gt, &est, &options).unwrap();
        assert!((r.stats.max - 0.3f64.to_degrees()).abs() < 1e-12);
        let t = ate(&gt, &est, &AteOptions::default()).unwrap();
        assert!((t.stats.max - 5.0).abs() < 1e-12);
    }
}
