//! Scores a driven run against the simulator's truth: trajectory errors, relocalisation into the
//! reference map, kidnaps (`eval::score_kidnaps`), detected changes (`eval::score_changes`),
//! speed.

use super::DemoError;
use super::drive::{DrivenRun, FrameRecord};
use crate::eval::{
    Alignment, AteOptions, CHANGE_MATCH_RADIUS_M, ChangeScore, EngineFrame, KidnapCriteria,
    KidnapScore, PlanarPoint, Trajectory, ate, score_changes, score_kidnaps,
};
use crate::geometry::Pose2;
use crate::sim::ScenarioTruth;
use serde::Serialize;
use std::collections::BTreeMap;

/// Which frame the engine's poses are in at a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EngineFrameOf {
    /// The session's own map (its origin is this run's first true pose).
    Own,
    /// The reference map's frame (its origin is the mapping run's first true pose).
    Reference,
}

/// How the frames of one run are to be read.
#[derive(Debug, Clone)]
pub struct ScoreSetup<'a> {
    pub truth: &'a ScenarioTruth,
    /// True world pose of the reference map's origin.
    pub reference_origin: Pose2,
    /// The engine starts in the reference frame (the mapping session builds it).
    pub starts_in_reference: bool,
    /// The saved reference map, whose `relocalised` events move the engine into its frame.
    pub reference_map_id: Option<String>,
}

/// p50, p99 and max of a list of milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Percentiles {
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

impl Percentiles {
    /// Nearest-rank percentiles; zeros for an empty list.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.into_iter().collect();
        v.sort_by(f64::total_cmp);
        let at = |p: f64| {
            if v.is_empty() {
                0.0
            } else {
                v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
            }
        };
        Self {
            p50: at(0.5),
            p99: at(0.99),
            max: v.last().copied().unwrap_or(0.0),
        }
    }
}

/// The engine's pose against the truth in the reference map's frame, without any alignment,
/// over the frames the engine says it is in that frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MapFrameError {
    pub frames: usize,
    pub rmse_m: f64,
    pub median_m: f64,
    pub max_m: f64,
    pub last_m: f64,
}

/// The first `relocalised` event into the reference map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Relocalisation {
    pub frame: usize,
    pub after_s: f64,
    /// Distance of the engine's pose from the truth (reference frame) at that frame.
    pub error_m: f64,
}

/// Kidnap handling with the delays also in seconds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KidnapSummary {
    #[serde(flatten)]
    pub score: KidnapScore,
    pub detect_delays_s: Vec<Option<f64>>,
    pub recover_delays_s: Vec<Option<f64>>,
}

/// Detected changes against the objects the scenario moved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChangeSummary {
    pub change_events: usize,
    /// Change events raised while the engine was in the reference frame (the scored ones).
    pub scored_events: usize,
    #[serde(flatten)]
    pub score: ChangeScore,
}

/// Everything measured about one session.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SessionScore {
    pub frames: usize,
    pub wall_s: f64,
    pub fps: f64,
    pub render_s: f64,
    pub latency_ms: Percentiles,
    pub engine_ms: Percentiles,
    /// Mean milliseconds per engine stage.
    pub stage_mean_ms: BTreeMap<String, f64>,
    /// ATE RMSE over all frames after an SE(3) alignment (`None` with fewer than 3 frames).
    pub ate_aligned_rmse_m: Option<f64>,
    pub map_frame_error: Option<MapFrameError>,
    pub relocalisation: Option<Relocalisation>,
    pub kidnaps: KidnapSummary,
    pub changes: ChangeSummary,
    pub status_counts: BTreeMap<String, usize>,
    pub event_counts: BTreeMap<String, usize>,
}

/// The frame the engine is in at each frame, following `relocalised` events.
pub fn engine_frames(frames: &[FrameRecord], setup: &ScoreSetup<'_>) -> Vec<EngineFrameOf> {
    let mut now = if setup.starts_in_reference {
        EngineFrameOf::Reference
    } else {
        EngineFrameOf::Own
    };
    frames
        .iter()
        .map(|f| {
            for e in f.events.iter().filter(|e| e["kind"] == "relocalised") {
                now = match (e["map_id"].as_str(), &setup.reference_map_id) {
                    (Some(id), Some(reference)) if id == reference => EngineFrameOf::Reference,
                    (None, _) if !setup.starts_in_reference => EngineFrameOf::Own,
                    _ => now,
                };
            }
            now
        })
        .collect()
}

/// Scores one driven run.
pub fn score(run: &DrivenRun, setup: &ScoreSetup<'_>) -> Result<SessionScore, DemoError> {
    let frames = &run.frames;
    let rate_hz = setup.truth.rate_hz;
    let in_frame = engine_frames(frames, setup);
    let own_origin = setup.truth.start_pose.inverse();
    let ref_origin = setup.reference_origin.inverse();
    let truth_in = |f: &FrameRecord, which: EngineFrameOf| match which {
        EngineFrameOf::Own => own_origin.compose(&f.truth_world),
        EngineFrameOf::Reference => ref_origin.compose(&f.truth_world),
    };

    let ate_aligned_rmse_m = if frames.len() >= 3 {
        let gt = Trajectory::from_planar(frames.iter().map(|f| (f.stamp, f.truth_world)));
        let est = Trajectory::from_planar(frames.iter().map(|f| (f.stamp, f.pose)));
        let options = AteOptions {
            alignment: Alignment::Se3,
            ..AteOptions::default()
        };
        Some(ate(&gt, &est, &options)?.stats.rmse)
    } else {
        None
    };

    let ref_errors: Vec<f64> = frames
        .iter()
        .zip(&in_frame)
        .filter(|(_, w)| **w == EngineFrameOf::Reference)
        .map(|(f, _)| f.pose.distance(&truth_in(f, EngineFrameOf::Reference)))
        .collect();
    let map_frame_error = map_frame_error(&ref_errors);

    let relocalisation = if setup.starts_in_reference {
        None
    } else {
        in_frame
            .iter()
            .position(|w| *w == EngineFrameOf::Reference)
            .map(|i| Relocalisation {
                frame: frames[i].index,
                after_s: frames[i].index as f64 / rate_hz,
                error_m: frames[i]
                    .pose
                    .distance(&truth_in(&frames[i], EngineFrameOf::Reference)),
            })
    };

    let truth_poses: Vec<Pose2> = frames
        .iter()
        .zip(&in_frame)
        .map(|(f, w)| truth_in(f, *w))
        .collect();
    let engine: Vec<EngineFrame> = frames
        .iter()
        .map(|f| EngineFrame {
            kidnap_flag: f.kidnap_flag(),
            pose: f.pose,
        })
        .collect();
    let kidnap_frames: Vec<usize> = setup
        .truth
        .kidnaps
        .iter()
        .map(|k| k.frame_index)
        .filter(|&k| k < frames.len())
        .collect();
    let kscore = score_kidnaps(
        &kidnap_frames,
        &truth_poses,
        &engine,
        &KidnapCriteria::default(),
    )?;
    let secs = |d: Option<usize>| d.map(|d| d as f64 / rate_hz);
    let kidnaps = KidnapSummary {
        detect_delays_s: kscore
            .outcomes
            .iter()
            .map(|o| secs(o.detect_delay_frames))
            .collect(),
        recover_delays_s: kscore
            .outcomes
            .iter()
            .map(|o| secs(o.recover_delay_frames))
            .collect(),
        score: kscore,
    };

    let mut change_events = 0;
    let mut detected = Vec::new();
    for (f, w) in frames.iter().zip(&in_frame) {
        for e in f.events.iter().filter(|e| e["kind"] == "change_detected") {
            change_events += 1;
            if let (EngineFrameOf::Reference, Some(x), Some(y)) =
                (*w, e["centroid_x_m"].as_f64(), e["centroid_y_m"].as_f64())
            {
                detected.push(PlanarPoint { x, y });
            }
        }
    }
    let truth_points: Vec<PlanarPoint> = setup
        .truth
        .object_changes
        .iter()
        .map(|c| {
            let (x, y) = ref_origin.transform_point(c.footprint.center[0], c.footprint.center[1]);
            PlanarPoint { x, y }
        })
        .collect();
    let changes = ChangeSummary {
        change_events,
        scored_events: detected.len(),
        score: score_changes(&detected, &truth_points, CHANGE_MATCH_RADIUS_M),
    };

    let mut status_counts = BTreeMap::new();
    let mut event_counts = BTreeMap::new();
    let mut stage_mean_ms = BTreeMap::new();
    for f in frames {
        for t in &f.stages {
            *stage_mean_ms.entry(t.stage.clone()).or_insert(0.0) += t.ms / frames.len() as f64;
        }
        *status_counts.entry(f.status.clone()).or_insert(0) += 1;
        for e in &f.events {
            let kind = e["kind"].as_str().unwrap_or("unknown").to_owned();
            *event_counts.entry(kind).or_insert(0) += 1;
        }
    }
    Ok(SessionScore {
        frames: frames.len(),
        wall_s: run.wall_s,
        fps: frames.len() as f64 / run.wall_s.max(1e-9),
        render_s: run.render_s,
        latency_ms: Percentiles::of(frames.iter().map(|f| f.latency_ms)),
        engine_ms: Percentiles::of(frames.iter().map(|f| f.engine_ms)),
        stage_mean_ms,
        ate_aligned_rmse_m,
        map_frame_error,
        relocalisation,
        kidnaps,
        changes,
        status_counts,
        event_counts,
    })
}

fn map_frame_error(errors: &[f64]) -> Option<MapFrameError> {
    let last_m = *errors.last()?;
    let mut sorted = errors.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median_m = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0
    };
    Some(MapFrameError {
        frames: n,
        rmse_m: (sorted.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt(),
        median_m,
        max_m: sorted[n - 1],
        last_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn record(index: usize, events: Vec<serde_json::Value>) -> FrameRecord {
        FrameRecord {
            index,
            stamp: index as f64,
            truth_world: Pose2::identity(),
            pose: Pose2::identity(),
            status: "tracking".into(),
            events,
            latency_ms: index as f64,
            engine_ms: 0.0,
            stages: Vec::new(),
        }
    }

    #[test]
    fn nearest_rank_percentiles() {
        let p = Percentiles::of((1..=100).map(f64::from));
        assert_eq!((p.p50, p.p99, p.max), (50.0, 99.0, 100.0));
        let one = Percentiles::of([7.0]);
        assert_eq!((one.p50, one.p99), (7.0, 7.0));
        assert_eq!(Percentiles::of([]).max, 0.0);
    }

    #[test]
    fn only_a_relocalisation_into_the_reference_map_switches_frames() {
        let truth = crate::sim::Scenario::new(
            crate::sim::ScenarioKind::Static,
            &crate::sim::SimOptions {
                frames: Some(1),
                ..crate::sim::SimOptions::default()
            },
        )
        .unwrap()
        .truth()
        .clone();
        let setup = ScoreSetup {
            truth: &truth,
            reference_origin: Pose2::identity(),
            starts_in_reference: false,
            reference_map_id: Some("m1".into()),
        };
        let frames = vec![
            record(0, vec![]),
            record(1, vec![json!({"kind": "relocalised", "map_id": "other"})]),
            record(2, vec![json!({"kind": "relocalised", "map_id": "m1"})]),
            record(3, vec![]),
            record(4, vec![json!({"kind": "relocalised", "map_id": null})]),
        ];
        use EngineFrameOf::{Own, Reference};
        assert_eq!(
            engine_frames(&frames, &setup),
            vec![Own, Own, Reference, Reference, Own]
        );
    }

    #[test]
    fn map_frame_error_statistics() {
        let e = map_frame_error(&[0.3, 0.1, 0.2, 0.4]).unwrap();
        assert_eq!((e.frames, e.max_m, e.last_m), (4, 0.4, 0.4));
        assert!((e.median_m - 0.25).abs() < 1e-12);
        assert!((e.rmse_m - (0.3f64 / 4.0).sqrt()).abs() < 1e-12);
        assert!(map_frame_error(&[]).is_none());
    }
}
