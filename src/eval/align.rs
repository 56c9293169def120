//! Least-squares alignment of estimated positions onto ground truth (Horn 1987 / Umeyama 1991),
//! as evo's `umeyama_alignment` and TUM's `evaluate_ate.py` compute it.

use super::{EvalError, TimedPose};
use crate::geometry::{Similarity, fit_similarity};
use nalgebra::{UnitQuaternion, Vector3};
use std::str::FromStr;

/// Which transform maps the estimate onto the ground truth before errors are taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Alignment {
    /// Compare as given (evo's default).
    #[default]
    None,
    /// Rotation and translation (evo `-a`, TUM `evaluate_ate.py`).
    Se3,
    /// Rotation, translation and scale (evo `-as`; monocular estimates).
    Sim3,
}

impl FromStr for Alignment {
    type Err = EvalError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "none" => Ok(Self::None),
            "se3" => Ok(Self::Se3),
            "sim3" => Ok(Self::Sim3),
            other => Err(EvalError::invalid(
                "align",
                format!("`{other}` is not one of none, se3, sim3"),
            )),
        }
    }
}

impl Similarity {
    /// Moves a pose: its position is scaled then rigidly moved, its orientation rotated
    /// (evo's `scale` followed by `transform`).
    pub fn apply(&self, pose: &TimedPose) -> TimedPose {
        let mut out = *pose;
        out.pose.translation.vector = self.transform_point(&pose.pose.translation.vector);
        out.pose.rotation =
            UnitQuaternion::from_rotation_matrix(&self.rotation) * pose.pose.rotation;
        out
    }
}

/// The transform that best maps `est` positions onto `gt` positions in least squares, with the
/// scale fitted too when `with_scale`. Needs at least one pair.
pub fn umeyama(
    est: &[Vector3<f64>],
    gt: &[Vector3<f64>],
    with_scale: bool,
) -> Result<Similarity, EvalError> {
    if est.len() != gt.len() {
        return Err(EvalError::LengthMismatch {
            gt: gt.len(),
            est: est.len(),
        });
    }
    if est.is_empty() {
        return Err(EvalError::Empty {
            which: "associated",
        });
    }
    fit_similarity(est, gt, with_scale).ok_or_else(|| {
        EvalError::invalid(
            "alignment",
            "no unique fit (the SVD did not converge, or all estimate positions coincide)",
        )
    })
}

/// The alignment of `kind` for matched poses (identity for [`Alignment::None`]).
pub fn fit(kind: Alignment, gt: &[TimedPose], est: &[TimedPose]) -> Result<Similarity, EvalError> {
    let positions = |ps: &[TimedPose]| -> Vec<Vector3<f64>> {
        ps.iter().map(|p| p.pose.translation.vector).collect()
    };
    match kind {
        Alignment::None => Ok(Similarity::identity()),
        Alignment::Se3 => umeyama(&positions(est), &positions(gt), false),
        Alignment::Sim3 => umeyama(&positions(est), &positions(gt), true),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Rotation3};

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn horn_worked_check_exact_motion() {
        // ALGORITHMS §14.3: P = R_z(90°)·Q + (1, 2, 0.5) gives R = R_z(−90°), t = (−2, 1, −0.5).
        let q = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 2.0, 0.0)];
        let p = [v(1.0, 2.0, 0.5), v(1.0, 3.0, 0.5), v(-1.0, 2.0, 0.5)];
        let s = umeyama(&p, &q, false).unwrap();
        let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_2);
        assert!((s.rotation.matrix() - expected.matrix()).norm() < 1e-12);
        assert!((s.translation - v(-2.0, 1.0, -0.5)).norm() < 1e-12);
        for (pk, qk) in p.iter().zip(&q) {
            assert!((s.rotation * pk + s.translation - qk).norm() < 1e-12);
        }
        assert!(!s.degenerate);
    }

    #[test]
    fn horn_worked_check_perturbed() {
        let q = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 2.0, 0.0)];
        let p = [v(1.0, 2.0, 0.5), v(1.0, 3.0, 0.5), v(-0.7, 2.0, 0.5)];
        let s = umeyama(&p, &q, false).unwrap();
        let r = s.rotation.matrix();
        let want = Matrix3::new(-0.0341, 0.9994, 0.0, -0.9994, -0.0341, 0.0, 0.0, 0.0, 1.0);
        assert!((r - want).abs().max() < 5e-5, "{r}");
        let yaw = s.rotation.euler_angles().2.to_degrees();
        assert!((yaw + 91.95).abs() < 0.005, "{yaw}");
        assert!((s.translation - v(-1.9839, 1.1792, -0.5)).abs().max() < 5e-5);
        let e: Vec<f64> = p
            .iter()
            .zip(&q)
            .map(|(pk, qk)| (s.rotation * pk + s.translation - qk).norm())
            .collect();
        for (got, want) in e.iter().zip([0.1133, 0.0801, 0.1932]) {
            assert!((got - want).abs() < 5e-5, "{e:?}");
        }
        let rmse = (e.iter().map(|x| x * x).sum::<f64>() / 3.0).sqrt();
        assert!((rmse - 0.13735).abs() < 5e-6, "{rmse}");
    }

    #[test]
    fn sim3_recovers_a_scale() {
        let q = [
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 2.0, 0.0),
            v(0.3, 0.1, 1.0),
        ];
        let rot = Rotation3::from_euler_angles(0.2, -0.4, 1.1);
        let t = v(3.0, -1.0, 2.0);
        let p: Vec<_> = q.iter().map(|x| rot * x * 0.25 + t).collect();
        let s = umeyama(&p, &q, true).unwrap();
        assert!((s.scale - 4.0).abs() < 1e-12);
        for (pk, qk) in p.iter().zip(&q) {
            assert!((s.rotation * pk * s.scale + s.translation - qk).norm() < 1e-12);
        }
    }

    #[test]
    fn collinear_points_are_flagged_and_empty_input_refused() {
        let q = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(2.0, 0.0, 0.0)];
        let s = umeyama(&q, &q, false).unwrap();
        assert!(s.degenerate);
        assert!(umeyama(&[], &[], false).is_err());
        assert!(umeyama(&q[..1], &q, false).is_err());
        assert!(umeyama(&[q[0], q[0]], &q[..2], true).is_err());
    }

    #[test]
    fn alignment_names_parse() {
        assert_eq!("sim3".parse::<Alignment>().unwrap(), Alignment::Sim3);
        assert!("affine".parse::<Alignment>().is_err());
    }
}
