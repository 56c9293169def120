//! Reconstruction of the raw wheel odometry hidden in a "corrected" CARMEN log.
//!
//! After every scan k the corrector wrote an anchor ODOM line equal to the corrected pose, and
//! re-anchored the raw motion on it up to the next scan. Undoing that:
//! `raw_0` = the last ODOM before scan 0, `raw_{k+1} = raw_k ⊕ (A_k⁻¹ ⊕ O_{k+1})` with `A_k` the
//! first ODOM after scan k and `O_{k+1}` the last ODOM before scan k+1. Taking the ODOM lines at
//! face value would hand the corrected trajectory (ground truth) to the engine.

use crate::geometry::Pose2;

/// One event of the log, in file order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Step {
    Odom(Pose2),
    Scan,
}

/// The raw odometry at each scan, and where it had to be assumed.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct RawOdometry {
    pub poses: Vec<Pose2>,
    /// Intervals `k` (from scan k to scan k+1) with no ODOM line after the anchor: zero increment.
    pub intervals_without_odometry: Vec<usize>,
    /// Whether no ODOM line preceded scan 0 (raw_0 is then the identity).
    pub start_without_odometry: bool,
}

/// Reconstructs the raw odometry at every scan from the log's events.
pub(super) fn reconstruct(steps: impl IntoIterator<Item = Step>) -> RawOdometry {
    let mut out = RawOdometry {
        poses: Vec::new(),
        intervals_without_odometry: Vec::new(),
        start_without_odometry: false,
    };
    let mut anchor: Option<Pose2> = None;
    let mut last: Option<Pose2> = None;
    for step in steps {
        match step {
            Step::Odom(p) if !out.poses.is_empty() && anchor.is_none() => anchor = Some(p),
            Step::Odom(p) => last = Some(p),
            Step::Scan => {
                let pose = match (out.poses.last(), anchor, last) {
                    (None, _, Some(first)) => first,
                    (None, _, None) => {
                        out.start_without_odometry = true;
                        Pose2::identity()
                    }
                    (Some(prev), Some(a), Some(o)) => prev.compose(&a.between(&o)),
                    (Some(prev), _, _) => {
                        out.intervals_without_odometry.push(out.poses.len() - 1);
                        *prev
                    }
                };
                out.poses.push(pose);
                anchor = None;
                last = None;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::wrap_angle;

    fn close(a: &Pose2, b: &Pose2) -> bool {
        (a.x - b.x).abs() < 1e-9
            && (a.y - b.y).abs() < 1e-9
            && wrap_angle(a.theta - b.theta).abs() < 1e-9
    }

    /// A corrected log built from a known raw path: the reconstruction must give the raw path
    /// back, not the corrected one.
    #[test]
    fn undoes_the_re_anchoring() {
        let raw = [
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(1.0, 0.1, 0.2),
            Pose2::new(1.8, 0.9, 1.1),
        ];
        let corrected = [
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(0.9, 0.3, 0.1),
            Pose2::new(1.5, 1.4, 1.3),
        ];
        let mut steps = vec![
            Step::Odom(Pose2::identity()),
            Step::Odom(raw[0]),
            Step::Scan,
        ];
        for k in 0..2 {
            let anchor = corrected[k];
            // Raw motion since scan k, re-anchored on the corrected pose, in two ODOM lines.
            let delta = raw[k].between(&raw[k + 1]);
            let half = Pose2::new(delta.x / 2.0, delta.y / 2.0, delta.theta / 2.0);
            steps.push(Step::Odom(anchor));
            steps.push(Step::Odom(anchor.compose(&half)));
            steps.push(Step::Odom(anchor.compose(&delta)));
            steps.push(Step::Scan);
        }
        let out = reconstruct(steps);
        assert_eq!(out.poses.len(), 3);
        for (got, want) in out.poses.iter().zip(&raw) {
            assert!(close(got, want), "{got:?} != {want:?}");
        }
        assert!(out.intervals_without_odometry.is_empty());
        assert!(!out.start_without_odometry);
    }

    #[test]
    fn an_interval_with_only_its_anchor_has_zero_increment() {
        let a = Pose2::new(5.0, 5.0, 1.0);
        let steps = [
            Step::Odom(Pose2::new(1.0, 0.0, 0.0)),
            Step::Scan,
            Step::Odom(a),
            Step::Scan,
            Step::Odom(a),
            Step::Odom(a.compose(&Pose2::new(1.0, 0.0, 0.0))),
            Step::Scan,
            Step::Scan,
        ];
        let out = reconstruct(steps);
        assert_eq!(out.intervals_without_odometry, vec![0, 2]);
        assert!(close(&out.poses[1], &Pose2::new(1.0, 0.0, 0.0)));
        assert!(close(&out.poses[2], &Pose2::new(2.0, 0.0, 0.0)));
        assert!(close(&out.poses[3], &out.poses[2]));
    }

    #[test]
    fn no_odometry_before_the_first_scan_starts_at_the_identity() {
        let out = reconstruct([Step::Scan]);
        assert!(out.start_without_odometry);
        assert_eq!(out.poses, vec![Pose2::identity()]);
    }
}
