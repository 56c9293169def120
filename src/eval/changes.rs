//! Scoring of detected map changes against ground-truth changed objects (ALGORITHMS §14.5,
//! thesis 5-7): greedy nearest-first one-to-one matching of region centroids within 0.3 m.

use serde::Serialize;

/// A detected change region counts as found if its centroid is this close to a changed object.
pub const CHANGE_MATCH_RADIUS_M: f64 = 0.3;

/// A point in the map plane, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlanarPoint {
    pub x: f64,
    pub y: f64,
}

/// One accepted match: detection `detected` found ground-truth object `truth` at `distance_m`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChangeMatch {
    pub detected: usize,
    pub truth: usize,
    pub distance_m: f64,
}

/// Counts and rates of a change-detection run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChangeScore {
    /// Ground-truth changed objects.
    pub ground_truth: usize,
    /// Detected regions, true and false positives together (thesis Table 5-3's "detected").
    pub detected: usize,
    pub true_positives: usize,
    pub false_positives: usize,
    pub missed: usize,
    /// 100 · TP / N_gt; `None` without ground-truth objects.
    pub detection_rate_percent: Option<f64>,
    /// TP / (TP + FP); `None` without detections.
    pub precision: Option<f64>,
    pub matches: Vec<ChangeMatch>,
}

impl ChangeScore {
    /// The score from counts alone: `detected` regions of which `false_positives` matched
    /// nothing, against `ground_truth` objects (TP = detected − FP).
    pub fn from_counts(detected: usize, false_positives: usize, ground_truth: usize) -> Self {
        let tp = detected.saturating_sub(false_positives).min(ground_truth);
        Self {
            ground_truth,
            detected,
            true_positives: tp,
            false_positives: detected - tp,
            missed: ground_truth - tp,
            detection_rate_percent: (ground_truth > 0)
                .then(|| 100.0 * tp as f64 / ground_truth as f64),
            precision: (detected > 0).then(|| tp as f64 / detected as f64),
            matches: Vec::new(),
        }
    }
}

/// Matches detected centroids to ground-truth objects: all pairs closer than `radius_m`
/// (inclusive) are taken nearest first, each detection and each object at most once; ties go
/// to the lower detection index, then the lower object index.
pub fn score_changes(
    detected: &[PlanarPoint],
    truth: &[PlanarPoint],
    radius_m: f64,
) -> ChangeScore {
    let mut candidates = Vec::new();
    for (i, d) in detected.iter().enumerate() {
        for (j, t) in truth.iter().enumerate() {
            let dist = (d.x - t.x).hypot(d.y - t.y);
            if dist <= radius_m {
                candidates.push(ChangeMatch {
                    detected: i,
                    truth: j,
                    distance_m: dist,
                });
            }
        }
    }
    candidates.sort_by(|a, b| {
        a.distance_m
            .total_cmp(&b.distance_m)
            .then(a.detected.cmp(&b.detected))
            .then(a.truth.cmp(&b.truth))
    });
    let mut used_d = vec![false; detected.len()];
    let mut used_t = vec![false; truth.len()];
    let mut matches = Vec::new();
    for c in candidates {
        if !used_d[c.detected] && !used_t[c.truth] {
            used_d[c.detected] = true;
            used_t[c.truth] = true;
            matches.push(c);
        }
    }
    let mut score =
        ChangeScore::from_counts(detected.len(), detected.len() - matches.len(), truth.len());
    score.matches = matches;
    score
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> PlanarPoint {
        PlanarPoint { x, y }
    }

    #[test]
    fn thesis_table_5_2_gives_81_percent() {
        let s = ChangeScore::from_counts(17, 0, 21);
        let rate = s.detection_rate_percent.unwrap();
        assert!((rate - 80.95).abs() < 0.005, "{rate}");
        assert_eq!(format!("{rate:.0}"), "81");
    }

    #[test]
    fn thesis_table_5_3_counts_false_positives_in_detected() {
        let s = ChangeScore::from_counts(31, 14, 21);
        assert_eq!(s.true_positives, 17);
        assert!((s.detection_rate_percent.unwrap() - 81.0).abs() < 0.05);
        assert!((s.precision.unwrap() * 100.0 - 54.8).abs() < 0.05);
    }

    #[test]
    fn geometric_matching_reproduces_table_5_3() {
        // 21 objects on a line 2 m apart; 17 found within 0.2 m, 14 detections far from any.
        let truth: Vec<_> = (0..21).map(|k| p(2.0 * k as f64, 0.0)).collect();
        let mut detected: Vec<_> = (0..17).map(|k| p(2.0 * k as f64 + 0.2, 0.0)).collect();
        detected.extend((0..14).map(|k| p(2.0 * k as f64, 5.0)));
        let s = score_changes(&detected, &truth, CHANGE_MATCH_RADIUS_M);
        assert_eq!((s.true_positives, s.false_positives, s.missed), (17, 14, 4));
        assert!((s.precision.unwrap() - 17.0 / 31.0).abs() < 1e-12);
    }

    #[test]
    fn nearest_pair_wins_and_matching_is_one_to_one() {
        // Two detections near one object: the nearer one takes it, the other is a false positive.
        let truth = [p(0.0, 0.0)];
        let detected = [p(0.25, 0.0), p(0.1, 0.0)];
        let s = score_changes(&detected, &truth, 0.3);
        assert_eq!(s.matches.len(), 1);
        assert_eq!(s.matches[0].detected, 1);
        assert_eq!(s.false_positives, 1);
        // Greedy nearest-first: detection 0 is 0.1 from object 1 and 0.2 from object 0, detection 1
        // only near object 1 (0.15): 0 takes 1 first, 1 is left without a partner.
        let truth = [p(0.0, 0.0), p(0.3, 0.0)];
        let detected = [p(0.2, 0.0), p(0.45, 0.0)];
        let s = score_changes(&detected, &truth, 0.3);
        assert_eq!(s.true_positives, 1);
        assert_eq!((s.matches[0].detected, s.matches[0].truth), (0, 1));
    }

    #[test]
    fn outside_the_radius_is_not_a_match_and_empty_inputs_have_no_rates() {
        let s = score_changes(&[p(0.31, 0.0)], &[p(0.0, 0.0)], CHANGE_MATCH_RADIUS_M);
        assert_eq!(s.true_positives, 0);
        let none = score_changes(&[], &[], CHANGE_MATCH_RADIUS_M);
        assert_eq!((none.detection_rate_percent, none.precision), (None, None));
    }
}
