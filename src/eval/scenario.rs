//! Scoring one run against a simulator's truth: the base trajectory's ATE, the kidnaps and the
//! detected changes, all compared in the truth's frame after one SE(3) alignment. The alignment
//! and the ATE use the frames the engine vouched for (not flagged kidnapped): a pose the engine
//! itself calls lost says nothing about its map frame, and tens of metres off it would tilt the
//! alignment of every other frame. Kidnap recovery and change positions are judged after a
//! trimmed re-alignment that also leaves out frames the engine wrongly vouched for (a carry it
//! has not noticed yet), so that one undetected carry cannot hide every other recovery.

use super::{
    Alignment, AssociationOptions, ChangeScore, EngineFrame, EvalError, KidnapCriteria,
    KidnapScore, Matched, PlanarPoint, Relation, Similarity, TimedPose, Trajectory, associate,
    ate_matched, fit, score_changes,
};
use crate::geometry::{Pose2, Pose3};
use std::collections::BTreeMap;

/// What a run is scored on: its base trajectories and, per processed frame in order, the stamp
/// and whether the engine flagged a kidnap on it.
#[derive(Debug, Clone, Copy)]
pub struct ScenarioRun<'a> {
    pub base_truth: &'a Trajectory,
    pub base_estimate: &'a Trajectory,
    pub frames: &'a [(f64, bool)],
    /// Detected change centroids in the estimate's map frame.
    pub detected_changes: &'a [PlanarPoint],
}

/// The truth a run is scored against.
#[derive(Debug, Clone, Copy)]
pub struct ScenarioTruthPoints<'a> {
    /// Indices (into `ScenarioRun::frames`) of the first frame after each kidnap.
    pub kidnap_frames: &'a [usize],
    /// Centres of the objects that were removed or added.
    pub changed_objects: &'a [PlanarPoint],
}

/// ATE, kidnap and change scores of one run.
#[derive(Debug, Clone)]
pub struct ScenarioScore {
    /// ATE RMSE over the frames not flagged kidnapped.
    pub ate_rmse_m: f64,
    pub kidnaps: KidnapScore,
    pub changes: ChangeScore,
}

fn planar(p: &Pose3) -> Pose2 {
    let t = p.translation.vector;
    let (_, _, yaw) = p.rotation.euler_angles();
    Pose2::new(t.x, t.y, yaw)
}

/// Pairs farther apart than this after alignment are left out of the trimmed re-alignment.
const TRIM_M: f64 = 1.0;

/// Re-fits the alignment on the nearer half of the pairs (or all within `TRIM_M`, if more),
/// then on the pairs within `TRIM_M` of the truth while at least half of them are.
fn trimmed_alignment(vouched: &Matched, plain: Similarity) -> Result<Similarity, EvalError> {
    let errors = |t: &Similarity| -> Vec<f64> {
        vouched
            .gt
            .iter()
            .zip(&vouched.est)
            .map(|(g, e)| (t.apply(e).pose.translation.vector - g.pose.translation.vector).norm())
            .collect()
    };
    let refit = |errors: &[f64], limit: f64| {
        let (gt, est): (Vec<TimedPose>, Vec<TimedPose>) = vouched
            .gt
            .iter()
            .zip(&vouched.est)
            .zip(errors)
            .filter(|&(_, &d)| d <= limit)
            .map(|((g, e), _)| (*g, *e))
            .unzip();
        fit(Alignment::Se3, &gt, &est)
    };
    let first = errors(&plain);
    let mut sorted = first.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    if sorted.len() < 6 || median <= 0.0 {
        return Ok(plain);
    }
    let mut transform = refit(&first, median.max(TRIM_M))?;
    for _ in 0..3 {
        let e = errors(&transform);
        if 2 * e.iter().filter(|&&d| d <= TRIM_M).count() < e.len() {
            break;
        }
        transform = refit(&e, TRIM_M)?;
    }
    Ok(transform)
}

/// Scores `run` against `truth` with the kidnap `criteria` and the §14.5 0.3 m change radius.
pub fn score_scenario(
    run: &ScenarioRun<'_>,
    truth: &ScenarioTruthPoints<'_>,
    criteria: &KidnapCriteria,
) -> Result<ScenarioScore, EvalError> {
    let matched = associate(
        run.base_truth,
        run.base_estimate,
        &AssociationOptions::default(),
    )?;
    let flagged: std::collections::BTreeSet<u64> = run
        .frames
        .iter()
        .filter(|f| f.1)
        .map(|f| f.0.to_bits())
        .collect();
    let vouched = Matched {
        gt: Vec::new(),
        est: Vec::new(),
    };
    let vouched = matched
        .gt
        .iter()
        .zip(&matched.est)
        .filter(|(_, e)| !flagged.contains(&e.stamp.to_bits()))
        .fold(vouched, |mut m, (g, e)| {
            m.gt.push(*g);
            m.est.push(*e);
            m
        });
    let vouched = if vouched.len() >= 3 {
        vouched
    } else {
        matched.clone()
    };
    let a = ate_matched(vouched.clone(), Alignment::Se3, Relation::Translation)?;
    let t = trimmed_alignment(&vouched, a.transform)?;
    let by_stamp: BTreeMap<u64, (Pose2, Pose2)> = matched
        .gt
        .iter()
        .zip(&matched.est)
        .map(|(g, e)| {
            (
                e.stamp.to_bits(),
                (planar(&g.pose), planar(&t.apply(e).pose)),
            )
        })
        .collect();
    let (mut gt, mut engine) = (Vec::new(), Vec::new());
    for &(stamp, kidnap_flag) in run.frames {
        let (g, e) = by_stamp
            .get(&stamp.to_bits())
            .ok_or_else(|| EvalError::invalid("frames", format!("no truth at {stamp}")))?;
        gt.push(*g);
        engine.push(EngineFrame {
            kidnap_flag,
            pose: *e,
        });
    }
    let kidnaps = super::score_kidnaps(truth.kidnap_frames, &gt, &engine, criteria)?;
    let detected: Vec<PlanarPoint> = run
        .detected_changes
        .iter()
        .map(|c| {
            let p = t.rotation * nalgebra::Vector3::new(c.x, c.y, 0.0) * t.scale + t.translation;
            PlanarPoint { x: p.x, y: p.y }
        })
        .collect();
    let changes = score_changes(
        &detected,
        truth.changed_objects,
        super::CHANGE_MATCH_RADIUS_M,
    );
    Ok(ScenarioScore {
        ate_rmse_m: a.stats.rmse,
        kidnaps,
        changes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scores an estimate that is `truth` moved by `offset(i)` on frame i, with the frames
    /// where `flagged(i)` holds flagged kidnapped.
    fn score_offset(
        truth: Vec<(f64, Pose2)>,
        offset: impl Fn(usize) -> (f64, f64),
        flagged: impl Fn(usize) -> bool,
        kidnap_frames: &[usize],
    ) -> ScenarioScore {
        let estimate: Vec<(f64, Pose2)> = truth
            .iter()
            .enumerate()
            .map(|(i, &(t, p))| {
                let (dx, dy) = offset(i);
                (t, Pose2::new(p.x + dx, p.y + dy, p.theta))
            })
            .collect();
        let frames: Vec<(f64, bool)> = truth
            .iter()
            .enumerate()
            .map(|(i, &(t, _))| (t, flagged(i)))
            .collect();
        score_scenario(
            &ScenarioRun {
                base_truth: &Trajectory::from_planar(truth),
                base_estimate: &Trajectory::from_planar(estimate),
                frames: &frames,
                detected_changes: &[],
            },
            &ScenarioTruthPoints {
                kidnap_frames,
                changed_objects: &[],
            },
            &KidnapCriteria::default(),
        )
        .unwrap()
    }

    #[test]
    fn frames_flagged_kidnapped_do_not_tilt_the_alignment() {
        let truth: Vec<(f64, Pose2)> = (0..21)
            .map(|i| (f64::from(i), Pose2::new(f64::from(i), 0.0, 0.0)))
            .collect();
        let lost = |i: usize| (10..13).contains(&i);
        let s = score_offset(
            truth,
            |i| (0.0, if lost(i) { 30.0 } else { 0.0 }),
            lost,
            &[10],
        );
        assert!(s.ate_rmse_m < 1e-9, "ATE {}", s.ate_rmse_m);
        assert_eq!(s.kidnaps.detected_in_time, 1);
        assert_eq!(s.kidnaps.outcomes[0].recover_delay_frames, Some(3));
    }

    #[test]
    fn a_carry_noticed_late_does_not_hide_the_other_recoveries() {
        // Frames 10..13 flagged; 30..45 vouched for but 15 m off (a carry noticed late).
        let truth: Vec<(f64, Pose2)> = (0..60)
            .map(|i| {
                (
                    f64::from(i),
                    Pose2::new(f64::from(i % 20), f64::from(i / 20), 0.0),
                )
            })
            .collect();
        let off = |i: usize| match i {
            10..13 => 30.0,
            30..45 => 15.0,
            _ => 0.0,
        };
        let s = score_offset(
            truth,
            |i| (off(i), 0.0),
            |i| (10..13).contains(&i),
            &[10, 30],
        );
        // The plain ATE keeps every vouched frame, the late one included.
        assert!(s.ate_rmse_m > 5.0, "ATE {}", s.ate_rmse_m);
        let delays: Vec<_> = s
            .kidnaps
            .outcomes
            .iter()
            .map(|o| o.recover_delay_frames)
            .collect();
        assert_eq!(delays, vec![Some(3), Some(15)]);
    }
}
