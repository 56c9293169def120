//! Time association of a ground-truth and an estimated trajectory, exactly as evo's
//! `associate_trajectories` or TUM's `associate.py` does it.

use super::{EvalError, TimedPose, Trajectory};
use std::cmp::Ordering;

/// Which tool's matching rule to follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AssociationMethod {
    /// evo: every stamp of the shorter trajectory takes the nearest stamp of the longer one
    /// (first on ties) if it is within `max_diff` (inclusive); a long-side stamp may be used twice.
    #[default]
    Evo,
    /// TUM `associate.py`: all pairs with |a − (b + offset)| < max_diff (strict), accepted greedily
    /// by increasing difference, each stamp at most once; duplicate stamps keep their last line.
    Tum,
}

/// The association rule and its window; `offset_s` is added to the estimate's stamps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssociationOptions {
    pub method: AssociationMethod,
    pub max_diff_s: f64,
    pub offset_s: f64,
}

impl AssociationOptions {
    /// evo's defaults: nearest stamp within 0.01 s, no offset.
    pub fn evo() -> Self {
        Self {
            method: AssociationMethod::Evo,
            max_diff_s: 0.01,
            offset_s: 0.0,
        }
    }

    /// TUM `associate.py` defaults: greedy within 0.02 s, no offset.
    pub fn tum() -> Self {
        Self {
            method: AssociationMethod::Tum,
            max_diff_s: 0.02,
            offset_s: 0.0,
        }
    }

    fn validate(&self) -> Result<(), EvalError> {
        if !(self.max_diff_s.is_finite() && self.max_diff_s >= 0.0) {
            return Err(EvalError::invalid(
                "max_diff_s",
                format!("must be a finite number >= 0, got {}", self.max_diff_s),
            ));
        }
        if !self.offset_s.is_finite() {
            return Err(EvalError::invalid("offset_s", "must be finite"));
        }
        Ok(())
    }
}

impl Default for AssociationOptions {
    fn default() -> Self {
        Self::evo()
    }
}

/// Matched poses: `gt[k]` and `est[k]` belong together, in the order the tool produces them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Matched {
    pub gt: Vec<TimedPose>,
    pub est: Vec<TimedPose>,
}

impl Matched {
    /// Number of matched pairs.
    pub fn len(&self) -> usize {
        self.gt.len()
    }

    /// Whether nothing matched.
    pub fn is_empty(&self) -> bool {
        self.gt.is_empty()
    }
}

/// Associates two trajectories; an empty input or no match at all is an error.
pub fn associate(
    gt: &Trajectory,
    est: &Trajectory,
    options: &AssociationOptions,
) -> Result<Matched, EvalError> {
    options.validate()?;
    if gt.is_empty() {
        return Err(EvalError::Empty {
            which: "ground-truth",
        });
    }
    if est.is_empty() {
        return Err(EvalError::Empty { which: "estimated" });
    }
    let (gs, es) = (gt.stamps(), est.stamps());
    let pairs = match options.method {
        AssociationMethod::Evo => associate_evo(&gs, &es, options.max_diff_s, options.offset_s),
        AssociationMethod::Tum => associate_tum(&gs, &es, options.max_diff_s, options.offset_s),
    };
    if pairs.is_empty() {
        return Err(EvalError::NoOverlap {
            max_diff_s: options.max_diff_s,
            offset_s: options.offset_s,
        });
    }
    Ok(Matched {
        gt: pairs.iter().map(|&(i, _)| gt.poses[i]).collect(),
        est: pairs.iter().map(|&(_, j)| est.poses[j]).collect(),
    })
}

/// evo's rule on stamp lists: index pairs `(first, second)`, `offset` added to `second`.
/// The shorter list (the second one on equal lengths) drives, in its own order.
pub fn associate_evo(
    first: &[f64],
    second: &[f64],
    max_diff: f64,
    offset: f64,
) -> Vec<(usize, usize)> {
    if second.len() > first.len() {
        nearest_matches(first, second, max_diff, offset)
    } else {
        nearest_matches(second, first, max_diff, -offset)
            .into_iter()
            .map(|(s, l)| (l, s))
            .collect()
    }
}

/// For each `short` stamp, the first index of `long + offset` with the smallest |difference|,
/// kept if that difference is at most `max_diff`. Returns (short index, long index).
fn nearest_matches(short: &[f64], long: &[f64], max_diff: f64, offset: f64) -> Vec<(usize, usize)> {
    let shifted: Vec<f64> = long.iter().map(|l| l + offset).collect();
    let sorted = shifted.windows(2).all(|w| w[0] <= w[1]);
    let mut out = Vec::new();
    for (i, &s) in short.iter().enumerate() {
        let best = if sorted {
            nearest_in_sorted(&shifted, s)
        } else {
            nearest_by_scan(&shifted, s)
        };
        if let Some((j, d)) = best {
            if d <= max_diff {
                out.push((i, j));
            }
        }
    }
    out
}

/// `numpy.argmin(|xs − s|)` by a full scan: the first index of the smallest difference.
fn nearest_by_scan(xs: &[f64], s: f64) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for (j, x) in xs.iter().enumerate() {
        let d = (x - s).abs();
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((j, d));
        }
    }
    best
}

/// The same answer as [`nearest_by_scan`] for a non-decreasing list, by binary search.
fn nearest_in_sorted(xs: &[f64], s: f64) -> Option<(usize, f64)> {
    let p = xs.partition_point(|&x| x < s);
    let mut best: Option<(usize, f64)> = None;
    if p > 0 {
        let below = xs[p - 1];
        let first = xs[..p].partition_point(|&x| x < below);
        best = Some((first, (below - s).abs()));
    }
    if p < xs.len() {
        let d = (xs[p] - s).abs();
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((p, d));
        }
    }
    best
}

/// TUM `associate.py` on stamp lists: index pairs `(first, second)` sorted by time.
pub fn associate_tum(
    first: &[f64],
    second: &[f64],
    max_diff: f64,
    offset: f64,
) -> Vec<(usize, usize)> {
    let a_keys = last_of_each_stamp(first);
    let mut b_keys = last_of_each_stamp(second);
    b_keys.sort_by(|&x, &y| second[x].total_cmp(&second[y]));
    let b_shifted: Vec<f64> = b_keys.iter().map(|&j| second[j] + offset).collect();
    let mut candidates: Vec<(f64, usize, usize)> = Vec::new();
    for &i in &a_keys {
        let a = first[i];
        // A generous range by binary search, then the exact test of the script.
        let lo = b_shifted.partition_point(|&x| x < a - 2.0 * max_diff);
        let hi = b_shifted.partition_point(|&x| x <= a + 2.0 * max_diff);
        for k in lo..hi {
            let d = (a - b_shifted[k]).abs();
            if d < max_diff {
                candidates.push((d, i, b_keys[k]));
            }
        }
    }
    candidates.sort_by(|x, y| {
        x.0.total_cmp(&y.0)
            .then(first[x.1].total_cmp(&first[y.1]))
            .then(second[x.2].total_cmp(&second[y.2]))
    });
    let mut used_a = vec![false; first.len()];
    let mut used_b = vec![false; second.len()];
    let mut matches = Vec::new();
    for (_, i, j) in candidates {
        if !used_a[i] && !used_b[j] {
            used_a[i] = true;
            used_b[j] = true;
            matches.push((i, j));
        }
    }
    matches.sort_by(|x, y| match first[x.0].total_cmp(&first[y.0]) {
        Ordering::Equal => second[x.1].total_cmp(&second[y.1]),
        o => o,
    });
    matches
}

/// Indices of the last line of each distinct stamp (a Python dict keyed by stamp keeps the last).
fn last_of_each_stamp(stamps: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..stamps.len()).collect();
    order.sort_by(|&x, &y| stamps[x].total_cmp(&stamps[y]).then(y.cmp(&x)));
    order.dedup_by(|later, kept| stamps[*later] == stamps[*kept]);
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;

    fn traj(stamps: &[f64]) -> Trajectory {
        Trajectory::from_planar(stamps.iter().map(|&t| (t, Pose2::new(t, 0.0, 0.0))))
    }

    #[test]
    fn tum_is_greedy_and_one_to_one() {
        // 1.0 is nearest to both 1.004 and 1.009; the closer pair wins, 1.009 then takes 1.02.
        let a = [1.0, 1.02, 2.0];
        let b = [1.009, 1.004, 3.0];
        let m = associate_tum(&a, &b, 0.02, 0.0);
        assert_eq!(m, vec![(0, 1), (1, 0)]);
        // The window is strict.
        assert!(associate_tum(&[0.0], &[0.5], 0.5, 0.0).is_empty());
        // The offset is added to the second list.
        assert_eq!(associate_tum(&[10.0], &[0.0], 0.02, 10.005), vec![(0, 0)]);
    }

    #[test]
    fn tum_keeps_the_last_line_of_a_duplicated_stamp() {
        let m = associate_tum(&[1.0, 1.0], &[1.0], 0.02, 0.0);
        assert_eq!(m, vec![(1, 0)]);
    }

    #[test]
    fn evo_lets_the_shorter_trajectory_pick_nearest_with_reuse() {
        // est (shorter) drives; both est stamps pick gt 1.0, inclusive window.
        let gt = [0.0, 1.0, 2.0];
        let est = [0.995, 1.004];
        assert_eq!(associate_evo(&gt, &est, 0.01, 0.0), vec![(1, 0), (1, 1)]);
        assert_eq!(associate_evo(&gt, &[1.25], 0.25, 0.0), vec![(1, 0)]);
        // Equal lengths: the second list drives; ties take the first index.
        assert_eq!(
            associate_evo(&[0.0, 2.0], &[1.0, 5.0], 1.0, 0.0),
            vec![(0, 0)]
        );
        // Longer estimate: the ground truth drives, offset added to the estimate.
        let m = associate_evo(&[5.0], &[0.0, 4.0, 4.9], 0.02, 0.11);
        assert_eq!(m, vec![(0, 2)]);
    }

    #[test]
    fn binary_search_agrees_with_the_scan() {
        let xs = [0.0, 0.1, 0.1, 0.3, 0.5, 0.5, 0.9];
        for k in 0..120 {
            let s = -0.1 + 0.01 * f64::from(k);
            assert_eq!(
                nearest_in_sorted(&xs, s),
                nearest_by_scan(&xs, s),
                "s = {s}"
            );
        }
        let unsorted = nearest_matches(&[0.41], &[0.5, 0.0, 0.4], 0.1, 0.0);
        assert_eq!(unsorted, vec![(0, 2)]);
    }

    #[test]
    fn no_overlap_and_empty_inputs_are_errors() {
        let a = traj(&[0.0, 1.0]);
        let b = traj(&[10.0, 11.0]);
        assert!(matches!(
            associate(&a, &b, &AssociationOptions::evo()),
            Err(EvalError::NoOverlap { .. })
        ));
        assert!(matches!(
            associate(&a, &Trajectory::default(), &AssociationOptions::tum()),
            Err(EvalError::Empty { .. })
        ));
        let bad = AssociationOptions {
            max_diff_s: f64::NAN,
            ..AssociationOptions::evo()
        };
        assert!(associate(&a, &a, &bad).is_err());
    }

    #[test]
    fn matched_poses_follow_the_pairs() {
        let gt = traj(&[0.0, 1.0, 2.0, 3.0]);
        let est = traj(&[1.001, 2.002]);
        let m = associate(&gt, &est, &AssociationOptions::evo()).unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(m.gt[0].stamp, 1.0);
        assert_eq!(m.est[1].stamp, 2.002);
    }
}
