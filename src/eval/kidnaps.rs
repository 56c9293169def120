//! Scoring of kidnap handling: was each true kidnap detected within N frames, did the pose come
//! back within 0.3 m of the truth within M frames, with what delays, and how many false alarms.

use super::EvalError;
use crate::geometry::Pose2;
use serde::Serialize;

/// What the engine reported for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineFrame {
    /// The engine flagged a kidnap on this frame (event, or a kidnapped/lost status).
    pub kidnap_flag: bool,
    /// The engine's base pose in the map frame.
    pub pose: Pose2,
}

/// The thresholds of a kidnap test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KidnapCriteria {
    /// A detection counts if it comes at most this many frames after the kidnap frame.
    pub detect_within_frames: usize,
    /// Recovery counts if the pose is within `recover_radius_m` at most this many frames after.
    pub recover_within_frames: usize,
    pub recover_radius_m: f64,
}

impl Default for KidnapCriteria {
    fn default() -> Self {
        Self {
            detect_within_frames: 10,
            recover_within_frames: 30,
            recover_radius_m: 0.3,
        }
    }
}

/// The outcome of one true kidnap (frame = the first frame after the teleport).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KidnapOutcome {
    pub frame: usize,
    /// Frames from the kidnap to the first flag (before the next kidnap), if any.
    pub detect_delay_frames: Option<usize>,
    /// Frames from the kidnap to the first pose within the radius of the truth, if any.
    pub recover_delay_frames: Option<usize>,
    pub detected_in_time: bool,
    pub recovered_in_time: bool,
}

/// All outcomes and the summary numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KidnapScore {
    pub criteria: KidnapCriteria,
    pub kidnaps: usize,
    pub detected_in_time: usize,
    pub recovered_in_time: usize,
    /// Flag onsets (a flagged frame after an unflagged one) that belong to no true kidnap.
    pub false_alarms: usize,
    pub false_alarm_frames: Vec<usize>,
    pub mean_detect_delay_frames: Option<f64>,
    pub mean_recover_delay_frames: Option<f64>,
    pub outcomes: Vec<KidnapOutcome>,
}

/// Scores a run: `kidnap_frames` strictly increasing frame indices, `truth` and `engine` one
/// entry per frame. A flag onset belongs to kidnap k if it falls between k and the later of
/// k + N and k's recovery (or, unrecovered, the frame before the next kidnap).
pub fn score_kidnaps(
    kidnap_frames: &[usize],
    truth: &[Pose2],
    engine: &[EngineFrame],
    criteria: &KidnapCriteria,
) -> Result<KidnapScore, EvalError> {
    if truth.len() != engine.len() {
        return Err(EvalError::LengthMismatch {
            gt: truth.len(),
            est: engine.len(),
        });
    }
    let n = engine.len();
    if !kidnap_frames.windows(2).all(|w| w[0] < w[1]) || kidnap_frames.iter().any(|&k| k >= n) {
        return Err(EvalError::invalid(
            "kidnap_frames",
            format!("must be strictly increasing frame indices below {n}"),
        ));
    }
    if !(criteria.recover_radius_m.is_finite() && criteria.recover_radius_m >= 0.0) {
        return Err(EvalError::invalid(
            "recover_radius_m",
            "must be a finite number >= 0",
        ));
    }
    let mut outcomes = Vec::new();
    let mut explained = Vec::new();
    for (idx, &k) in kidnap_frames.iter().enumerate() {
        let end = kidnap_frames.get(idx + 1).copied().unwrap_or(n);
        let detect = (k..end).find(|&f| engine[f].kidnap_flag);
        let recover =
            (k..end).find(|&f| engine[f].pose.distance(&truth[f]) <= criteria.recover_radius_m);
        let detect_delay = detect.map(|f| f - k);
        let recover_delay = recover.map(|f| f - k);
        let last = recover
            .unwrap_or(end - 1)
            .max(k + criteria.detect_within_frames)
            .min(end - 1);
        explained.push((k, last));
        outcomes.push(KidnapOutcome {
            frame: k,
            detect_delay_frames: detect_delay,
            recover_delay_frames: recover_delay,
            detected_in_time: detect_delay.is_some_and(|d| d <= criteria.detect_within_frames),
            recovered_in_time: recover_delay.is_some_and(|d| d <= criteria.recover_within_frames),
        });
    }
    let false_alarm_frames: Vec<usize> = (0..n)
        .filter(|&f| engine[f].kidnap_flag && (f == 0 || !engine[f - 1].kidnap_flag))
        .filter(|&f| !explained.iter().any(|&(a, b)| a <= f && f <= b))
        .collect();
    let mean = |xs: Vec<usize>| {
        (!xs.is_empty()).then(|| xs.iter().sum::<usize>() as f64 / xs.len() as f64)
    };
    Ok(KidnapScore {
        criteria: *criteria,
        kidnaps: outcomes.len(),
        detected_in_time: outcomes.iter().filter(|o| o.detected_in_time).count(),
        recovered_in_time: outcomes.iter().filter(|o| o.recovered_in_time).count(),
        false_alarms: false_alarm_frames.len(),
        false_alarm_frames,
        mean_detect_delay_frames: mean(
            outcomes
                .iter()
                .filter_map(|o| o.detect_delay_frames)
                .collect(),
        ),
        mean_recover_delay_frames: mean(
            outcomes
                .iter()
                .filter_map(|o| o.recover_delay_frames)
                .collect(),
        ),
        outcomes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 60 frames on a line; a teleport of 5 m at frame 20. The engine flags frames 23–25,
    /// is back within 0.3 m from frame 30, and raises one unrelated flag at frame 50.
    fn run() -> (Vec<Pose2>, Vec<EngineFrame>) {
        let truth: Vec<Pose2> = (0..60)
            .map(|f| Pose2::new(0.1 * f as f64 + if f >= 20 { 5.0 } else { 0.0 }, 0.0, 0.0))
            .collect();
        let engine = truth
            .iter()
            .enumerate()
            .map(|(f, t)| EngineFrame {
                kidnap_flag: (23..=25).contains(&f) || f == 50,
                pose: if (20..30).contains(&f) {
                    Pose2::new(t.x - 5.0, t.y, t.theta)
                } else {
                    Pose2::new(t.x + 0.05, t.y, t.theta)
                },
            })
            .collect();
        (truth, engine)
    }

    #[test]
    fn delays_rates_and_false_alarms() {
        let (truth, engine) = run();
        let s = score_kidnaps(&[20], &truth, &engine, &KidnapCriteria::default()).unwrap();
        let o = s.outcomes[0];
        assert_eq!(o.detect_delay_frames, Some(3));
        assert_eq!(o.recover_delay_frames, Some(10));
        assert!(o.detected_in_time && o.recovered_in_time);
        assert_eq!(s.false_alarm_frames, vec![50]);
        let strict = KidnapCriteria {
            detect_within_frames: 2,
            recover_within_frames: 9,
            recover_radius_m: 0.3,
        };
        let s = score_kidnaps(&[20], &truth, &engine, &strict).unwrap();
        assert_eq!((s.detected_in_time, s.recovered_in_time), (0, 0));
        // The late detection at 23 still belongs to the kidnap (before its recovery at 30).
        assert_eq!(s.false_alarms, 1);
    }

    #[test]
    fn flags_without_a_kidnap_are_all_false_alarms() {
        let (truth, engine) = run();
        let s = score_kidnaps(&[], &truth, &engine, &KidnapCriteria::default()).unwrap();
        assert_eq!(s.false_alarm_frames, vec![23, 50]);
        assert_eq!(s.mean_detect_delay_frames, None);
    }

    #[test]
    fn bad_input_is_refused() {
        let (truth, engine) = run();
        let c = KidnapCriteria::default();
        assert!(score_kidnaps(&[20], &truth[..10], &engine, &c).is_err());
        assert!(score_kidnaps(&[30, 20], &truth, &engine, &c).is_err());
        assert!(score_kidnaps(&[60], &truth, &engine, &c).is_err());
    }
}
