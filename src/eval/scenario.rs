//! Scoring one run against a simulator's truth: the base trajectory's ATE, the kidnaps and the
//! detected changes, all compared in the truth's frame after one SE(3) alignment.

use super::{
    Alignment, AteOptions, ChangeScore, EngineFrame, EvalError, KidnapCriteria, KidnapScore,
    PlanarPoint, Trajectory, ate, score_changes,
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
    pub ate_rmse_m: f64,
    pub kidnaps: KidnapScore,
    pub changes: ChangeScore,
}

fn planar(p: &Pose3) -> Pose2 {
    let t = p.translation.vector;
    let (_, _, yaw) = p.rotation.euler_angles();
    Pose2::new(t.x, t.y, yaw)
}

/// Scores `run` against `truth` with the kidnap `criteria` and the §14.5 0.3 m change radius.
pub fn score_scenario(
    run: &ScenarioRun<'_>,
    truth: &ScenarioTruthPoints<'_>,
    criteria: &KidnapCriteria,
) -> Result<ScenarioScore, EvalError> {
    let a = ate(
        run.base_truth,
        run.base_estimate,
        &AteOptions {
            alignment: Alignment::Se3,
            ..AteOptions::default()
        },
    )?;
    let by_stamp: BTreeMap<u64, (Pose2, Pose2)> = a
        .aligned
        .gt
        .iter()
        .zip(&a.aligned.est)
        .map(|(g, e)| (e.stamp.to_bits(), (planar(&g.pose), planar(&e.pose))))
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
    let t = &a.transform;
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
