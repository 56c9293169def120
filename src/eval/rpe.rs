//! Relative pose error over pose pairs a fixed delta apart: evo's `evo_rpe` pair selection
//! (consecutive or all pairs) and, as an option, TUM `evaluate_rpe.py --fixed_delta`.

use super::relation::rotation_angle;
use super::{
    Alignment, AssociationOptions, ErrorStats, EvalError, Relation, TimedPose, Trajectory,
    associate, fit,
};
use crate::geometry::Pose3;
use std::str::FromStr;

/// The unit of the RPE delta.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DeltaUnit {
    /// Poses (evo `f`, the default).
    #[default]
    Frames,
    /// Seconds (TUM's default; in evo mode our analogue of evo's path rule on time stamps).
    Seconds,
    /// Travelled path length in metres (evo `m`).
    Metres,
    /// Rotation in radians (evo `r`).
    Radians,
    /// Rotation in degrees (evo `d`).
    Degrees,
}

impl DeltaUnit {
    /// The short name used on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Frames => "f",
            Self::Seconds => "s",
            Self::Metres => "m",
            Self::Radians => "rad",
            Self::Degrees => "deg",
        }
    }
}

impl FromStr for DeltaUnit {
    type Err = EvalError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "f" => Ok(Self::Frames),
            "s" => Ok(Self::Seconds),
            "m" => Ok(Self::Metres),
            "rad" | "r" => Ok(Self::Radians),
            "deg" | "d" => Ok(Self::Degrees),
            other => Err(EvalError::invalid(
                "delta_unit",
                format!("`{other}` is not one of f, s, m, rad, deg"),
            )),
        }
    }
}

/// How pairs are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PairSelection {
    /// evo's default: non-overlapping consecutive pairs, each starting where the last ended.
    #[default]
    Consecutive,
    /// evo `--all_pairs`: every start pose, with its partner(s) at the delta within the tolerance.
    AllPairs,
    /// TUM `evaluate_rpe.py --fixed_delta` on the raw (unassociated) trajectories; all its pairs
    /// are kept (the script subsamples to 10 000 at random; this equals `--max_pairs 0`).
    TumFixedDelta,
}

/// Everything that decides an RPE number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RpeOptions {
    pub association: AssociationOptions,
    pub alignment: Alignment,
    pub relation: Relation,
    pub delta: f64,
    pub unit: DeltaUnit,
    pub selection: PairSelection,
    /// Relative tolerance of the delta in all-pairs mode (evo's `--delta_tol`, default 0.1).
    pub rel_delta_tol: f64,
}

impl Default for RpeOptions {
    fn default() -> Self {
        Self {
            association: AssociationOptions::evo(),
            alignment: Alignment::None,
            relation: Relation::Translation,
            delta: 1.0,
            unit: DeltaUnit::Frames,
            selection: PairSelection::Consecutive,
            rel_delta_tol: 0.1,
        }
    }
}

/// An RPE result: statistics and the per-pair errors with the estimate's pair indices.
#[derive(Debug, Clone, PartialEq)]
pub struct RpeResult {
    pub stats: ErrorStats,
    pub errors: Vec<f64>,
    pub pairs: Vec<(usize, usize)>,
}

/// RPE of `est` against `gt`.
pub fn rpe(
    gt: &Trajectory,
    est: &Trajectory,
    options: &RpeOptions,
) -> Result<RpeResult, EvalError> {
    validate(options)?;
    let matched = associate(gt, est, &options.association)?;
    let transform = fit(options.alignment, &matched.gt, &matched.est)?;
    if options.selection == PairSelection::TumFixedDelta {
        let moved = Trajectory {
            poses: est.poses.iter().map(|p| transform.apply(p)).collect(),
        };
        return tum_fixed_delta(gt, &moved, options);
    }
    let est_aligned: Vec<TimedPose> = matched.est.iter().map(|p| transform.apply(p)).collect();
    let pairs = evo_pairs(&est_aligned, options)?;
    let errors: Vec<f64> = pairs
        .iter()
        .map(|&(i, j)| {
            let q_rel = matched.gt[i].pose.inverse() * matched.gt[j].pose;
            let p_rel = est_aligned[i].pose.inverse() * est_aligned[j].pose;
            options.relation.of(&(q_rel.inverse() * p_rel))
        })
        .collect();
    finish(errors, pairs, options)
}

fn finish(
    errors: Vec<f64>,
    pairs: Vec<(usize, usize)>,
    options: &RpeOptions,
) -> Result<RpeResult, EvalError> {
    let stats = ErrorStats::from_errors(&errors).ok_or(EvalError::NoPairs {
        delta: options.delta,
        unit: options.unit.name(),
    })?;
    Ok(RpeResult {
        stats,
        errors,
        pairs,
    })
}

fn validate(options: &RpeOptions) -> Result<(), EvalError> {
    let d = options.delta;
    if !(d.is_finite() && d >= 0.0) {
        return Err(EvalError::invalid(
            "delta",
            format!("must be a finite number >= 0, got {d}"),
        ));
    }
    if options.unit == DeltaUnit::Frames && (d < 1.0 || d.fract() != 0.0) {
        return Err(EvalError::invalid(
            "delta",
            format!("must be a whole number >= 1 for frames, got {d}"),
        ));
    }
    let max_angle = match options.unit {
        DeltaUnit::Radians => std::f64::consts::PI,
        DeltaUnit::Degrees => 180.0,
        _ => f64::INFINITY,
    };
    if d > max_angle && options.selection != PairSelection::TumFixedDelta {
        return Err(EvalError::invalid(
            "delta",
            format!("a rotation delta must be within [0, {max_angle}]"),
        ));
    }
    if !(options.rel_delta_tol.is_finite() && options.rel_delta_tol >= 0.0) {
        return Err(EvalError::invalid(
            "rel_delta_tol",
            "must be a finite number >= 0",
        ));
    }
    Ok(())
}

/// evo's pair selection (`filters.filter_pairs_by_index/path/angle`) on the (aligned) estimate;
/// seconds follow the path rule on time stamps. No pair at all is an error.
pub fn evo_pairs(
    est: &[TimedPose],
    options: &RpeOptions,
) -> Result<Vec<(usize, usize)>, EvalError> {
    let all = options.selection == PairSelection::AllPairs;
    let delta = options.delta;
    let pairs = match options.unit {
        DeltaUnit::Frames => pairs_by_index(est.len(), delta as usize, all),
        DeltaUnit::Metres => {
            let steps: Vec<f64> = est
                .windows(2)
                .map(|w| (w[0].pose.translation.vector - w[1].pose.translation.vector).norm())
                .collect();
            pairs_by_accumulation(&steps, delta, delta * options.rel_delta_tol, all)
        }
        DeltaUnit::Seconds => {
            let steps: Vec<f64> = est.windows(2).map(|w| w[1].stamp - w[0].stamp).collect();
            pairs_by_accumulation(&steps, delta, delta * options.rel_delta_tol, all)
        }
        DeltaUnit::Radians | DeltaUnit::Degrees => {
            let to_rad = if options.unit == DeltaUnit::Degrees {
                delta.to_radians()
            } else {
                delta
            };
            let tol = if options.unit == DeltaUnit::Degrees {
                (delta * options.rel_delta_tol).to_radians()
            } else {
                delta * options.rel_delta_tol
            };
            pairs_by_angle(est, to_rad, tol, all)
        }
    };
    if pairs.is_empty() {
        return Err(EvalError::NoPairs {
            delta,
            unit: options.unit.name(),
        });
    }
    Ok(pairs)
}

/// evo `filter_pairs_by_index`.
fn pairs_by_index(n: usize, delta: usize, all: bool) -> Vec<(usize, usize)> {
    if all {
        (0..n)
            .filter(|i| i + delta < n)
            .map(|i| (i, i + delta))
            .collect()
    } else {
        let ids: Vec<usize> = (0..n).step_by(delta.max(1)).collect();
        ids.windows(2).map(|w| (w[0], w[1])).collect()
    }
}

/// evo `filter_pairs_by_path` on per-step lengths `steps[k]` (between poses k and k+1).
/// All pairs: for each start i, the nearest accumulated length to `delta` (first on ties), kept
/// within `tol`. Consecutive: a pose ends a segment once the running sum reaches `delta`.
fn pairs_by_accumulation(steps: &[f64], delta: f64, tol: f64, all: bool) -> Vec<(usize, usize)> {
    let n = steps.len() + 1;
    if all {
        let mut acc = Vec::with_capacity(n);
        acc.push(0.0);
        let mut sum = 0.0;
        for s in steps {
            sum += s;
            acc.push(sum);
        }
        let mut out = Vec::new();
        for i in 0..n - 1 {
            let mut best: Option<(usize, f64)> = None;
            for (j, a) in acc.iter().enumerate().skip(i + 1) {
                let d = ((a - acc[i]) - delta).abs();
                if best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((j, d));
                }
            }
            if let Some((j, d)) = best {
                if d <= tol {
                    out.push((i, j));
                }
            }
        }
        out
    } else {
        let mut ids = Vec::new();
        let mut current = 0.0;
        for i in 0..n {
            if i > 0 {
                current += steps[i - 1];
            }
            if current >= delta {
                ids.push(i);
                current = 0.0;
            }
        }
        ids.windows(2).map(|w| (w[0], w[1])).collect()
    }
}

/// evo `filter_pairs_by_angle`: all pairs whose direct relative angle is within delta ± tol, or
/// consecutive segments whose summed step angles reach delta. Angles in radians.
fn pairs_by_angle(est: &[TimedPose], delta: f64, tol: f64, all: bool) -> Vec<(usize, usize)> {
    let rel_angle = |a: &TimedPose, b: &TimedPose| {
        rotation_angle(&(a.pose.rotation.inverse() * b.pose.rotation))
    };
    let mut out = Vec::new();
    if all {
        let (lower, upper) = (delta - tol, delta + tol);
        for i in 0..est.len().saturating_sub(1) {
            for j in i + 1..est.len() {
                let a = rel_angle(&est[i], &est[j]);
                if lower <= a && a <= upper {
                    out.push((i, j));
                }
            }
        }
    } else {
        let mut accumulated = 0.0;
        let mut start = 0;
        for i in 0..est.len().saturating_sub(1) {
            accumulated += rel_angle(&est[i], &est[i + 1]);
            if accumulated >= delta {
                out.push((start, i + 1));
                accumulated = 0.0;
                start = i + 1;
            }
        }
    }
    out
}

/// TUM `evaluate_rpe.py --fixed_delta` (with `--max_pairs 0`): trajectories keyed by stamp,
/// partner of i the index nearest to index_i + delta, the pair dropped when that is the last
/// index or when either ground-truth stamp is more than twice the median ground-truth period
/// from its estimate stamp; error `ominus(ominus(P_j, P_i), ominus(Q_j, Q_i))`.
fn tum_fixed_delta(
    gt: &Trajectory,
    est: &Trajectory,
    options: &RpeOptions,
) -> Result<RpeResult, EvalError> {
    let gt = keyed_by_stamp(gt);
    let est = keyed_by_stamp(est);
    let offset = options.association.offset_s;
    if gt.len() < 2 || est.len() < 2 {
        return Err(EvalError::invalid(
            "trajectories",
            "TUM fixed-delta RPE needs at least two poses in each trajectory",
        ));
    }
    let gt_stamps: Vec<f64> = gt.iter().map(|p| p.stamp).collect();
    let est_stamps: Vec<f64> = est.iter().map(|p| p.stamp).collect();
    let index: Vec<f64> = match options.unit {
        DeltaUnit::Seconds => est_stamps.clone(),
        DeltaUnit::Frames => (0..est.len()).map(|i| i as f64).collect(),
        DeltaUnit::Metres => running_sum(&est, |m| m.translation.vector.norm()),
        DeltaUnit::Radians => running_sum(&est, tum_angle),
        DeltaUnit::Degrees => running_sum(&est, |m| tum_angle(m) * 180.0 / std::f64::consts::PI),
    };
    let mut periods: Vec<f64> = gt_stamps.windows(2).map(|w| w[1] - w[0]).collect();
    periods.sort_by(f64::total_cmp);
    let mid = periods.len() / 2;
    let median = if periods.len() % 2 == 1 {
        periods[mid]
    } else {
        (periods[mid - 1] + periods[mid]) / 2.0
    };
    let max_gap = 2.0 * median;
    let mut pairs = Vec::new();
    let mut errors = Vec::new();
    for i in 0..est.len() {
        let j = find_closest_index(&index, index[i] + options.delta);
        if j == est.len() - 1 {
            continue;
        }
        let g0 = find_closest_index(&gt_stamps, est_stamps[i] + offset);
        let g1 = find_closest_index(&gt_stamps, est_stamps[j] + offset);
        if (gt_stamps[g0] - (est_stamps[i] + offset)).abs() > max_gap
            || (gt_stamps[g1] - (est_stamps[j] + offset)).abs() > max_gap
        {
            continue;
        }
        let ominus = |a: &Pose3, b: &Pose3| a.inverse() * b;
        let e = ominus(
            &ominus(&est[j].pose, &est[i].pose),
            &ominus(&gt[g1].pose, &gt[g0].pose),
        );
        errors.push(match options.relation {
            Relation::Translation => e.translation.vector.norm(),
            Relation::AngleRad => tum_angle(&e),
            Relation::AngleDeg => tum_angle(&e).to_degrees(),
        });
        pairs.push((i, j));
    }
    finish(errors, pairs, options)
}

/// The script's `compute_angle`: acos of the clamped (trace − 1)/2 of the rotation matrix.
fn tum_angle(m: &Pose3) -> f64 {
    let r = m.rotation.to_rotation_matrix();
    ((r.matrix().trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
}

/// The script's `distances_along_trajectory` / `rotations_along_trajectory`.
fn running_sum(traj: &[TimedPose], f: impl Fn(&Pose3) -> f64) -> Vec<f64> {
    let mut out = vec![0.0];
    let mut sum = 0.0;
    for w in traj.windows(2) {
        sum += f(&(w[1].pose.inverse() * w[0].pose));
        out.push(sum);
    }
    out
}

/// Poses sorted by stamp, one per distinct stamp (the last line wins, as in a Python dict).
fn keyed_by_stamp(traj: &Trajectory) -> Vec<TimedPose> {
    let mut order: Vec<usize> = (0..traj.len()).collect();
    order.sort_by(|&a, &b| {
        traj.poses[a]
            .stamp
            .total_cmp(&traj.poses[b].stamp)
            .then(b.cmp(&a))
    });
    order.dedup_by(|later, kept| traj.poses[*later].stamp == traj.poses[*kept].stamp);
    order.into_iter().map(|i| traj.poses[i]).collect()
}

/// The script's `find_closest_index`: a bisection that keeps the closest midpoint it visits.
fn find_closest_index(list: &[f64], t: f64) -> usize {
    let mut beginning = 0;
    let mut difference = (list[0] - t).abs();
    let mut best = 0;
    let mut end = list.len();
    while beginning < end {
        let middle = (end + beginning) / 2;
        if (list[middle] - t).abs() < difference {
            difference = (list[middle] - t).abs();
            best = middle;
        }
        if t == list[middle] {
            return middle;
        } else if list[middle] > t {
            end = middle;
        } else {
            beginning = middle + 1;
        }
    }
    best
}

/// Thesis 5-4, corrected (ALGORITHMS §14.4): the mean over Δ = 1 … m−1 frames of the
/// translational RPE RMSE over all pairs (i, i+Δ) of matched poses. O(m²).
pub fn rpe_all_deltas_mean(gt: &[TimedPose], est: &[TimedPose]) -> Result<f64, EvalError> {
    if gt.len() != est.len() {
        return Err(EvalError::LengthMismatch {
            gt: gt.len(),
            est: est.len(),
        });
    }
    let m = gt.len();
    if m < 2 {
        return Err(EvalError::NoPairs {
            delta: 1.0,
            unit: "f",
        });
    }
    let mut total = 0.0;
    for delta in 1..m {
        let mut sse = 0.0;
        for i in 0..m - delta {
            let j = i + delta;
            let q_rel = gt[i].pose.inverse() * gt[j].pose;
            let p_rel = est[i].pose.inverse() * est[j].pose;
            sse += (q_rel.inverse() * p_rel).translation.vector.norm_squared();
        }
        total += (sse / (m - delta) as f64).sqrt();
    }
    Ok(total / (m - 1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;

    fn line(points: &[(f64, f64)]) -> Trajectory {
        Trajectory::from_planar(
            points
                .iter()
                .enumerate()
                .map(|(k, &(x, y))| (k as f64, Pose2::new(x, y, 0.0))),
        )
    }

    fn worked() -> (Trajectory, Trajectory) {
        // ALGORITHMS §14.4 worked check.
        let q = line(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]);
        let p = line(&[(0.0, 0.0), (1.1, 0.0), (2.0, 0.2)]);
        (q, p)
    }

    #[test]
    fn worked_check_delta_one_and_two_frames() {
        let (q, p) = worked();
        let one = RpeOptions {
            selection: PairSelection::AllPairs,
            ..RpeOptions::default()
        };
        let r1 = rpe(&q, &p, &one).unwrap();
        assert_eq!(r1.pairs, vec![(0, 1), (1, 2)]);
        assert!((r1.errors[0] - 0.1).abs() < 1e-12);
        assert!((r1.errors[1] - 0.22361).abs() < 5e-6);
        assert!((r1.stats.rmse - 0.17321).abs() < 5e-6);
        let two = RpeOptions { delta: 2.0, ..one };
        let r2 = rpe(&q, &p, &two).unwrap();
        assert_eq!(r2.pairs, vec![(0, 2)]);
        assert!((r2.stats.rmse - 0.2).abs() < 1e-12);
    }

    #[test]
    fn worked_check_all_delta_average() {
        let (q, p) = worked();
        let avg = rpe_all_deltas_mean(&q.poses, &p.poses).unwrap();
        assert!((avg - 0.18660).abs() < 5e-6, "{avg}");
    }

    #[test]
    fn consecutive_frame_pairs_do_not_overlap() {
        assert_eq!(pairs_by_index(7, 3, false), vec![(0, 3), (3, 6)]);
        assert_eq!(pairs_by_index(5, 3, true), vec![(0, 3), (1, 4)]);
    }

    #[test]
    fn path_pairs_follow_evo() {
        // Steps of 0.4 m: a pose is marked where the running sum reaches 1 m; like evo, the
        // first pose is not marked, so the first pair starts at pose 3.
        let steps = [0.4; 8];
        assert_eq!(pairs_by_accumulation(&steps, 1.0, 0.0, false), vec![(3, 6)]);
        assert_eq!(pairs_by_accumulation(&steps, 0.0, 0.0, false).len(), 8);
        // All pairs: the nearest accumulated distance, within tolerance only.
        let all = pairs_by_accumulation(&steps, 0.8, 0.05, true);
        assert_eq!(
            all,
            (0..7)
                .filter(|i| i + 2 <= 8)
                .map(|i| (i, i + 2))
                .collect::<Vec<_>>()
        );
        assert!(pairs_by_accumulation(&steps, 0.6, 0.05, true).is_empty());
    }

    #[test]
    fn angle_pairs_follow_evo() {
        let t = Trajectory::from_planar(
            (0..10).map(|k| (k as f64, Pose2::new(0.0, 0.0, 0.1 * k as f64))),
        );
        let consecutive = pairs_by_angle(&t.poses, 0.25, 0.0, false);
        assert_eq!(consecutive, vec![(0, 3), (3, 6), (6, 9)]);
        let all = pairs_by_angle(&t.poses, 0.3, 0.01, true);
        assert_eq!(all, (0..7).map(|i| (i, i + 3)).collect::<Vec<_>>());
        let options = RpeOptions {
            delta: 200.0,
            unit: DeltaUnit::Degrees,
            ..RpeOptions::default()
        };
        assert!(rpe(&t, &t, &options).is_err());
    }

    #[test]
    fn tum_fixed_delta_drops_pairs_ending_on_the_last_pose() {
        let (q, p) = worked();
        let options = RpeOptions {
            selection: PairSelection::TumFixedDelta,
            ..RpeOptions::default()
        };
        // Frames: (0,1) kept, (1,2) ends on the last index and (2,2) too: one pair.
        let r = rpe(&q, &p, &options).unwrap();
        assert_eq!(r.pairs, vec![(0, 1)]);
        assert!((r.errors[0] - 0.1).abs() < 1e-12);
        let longer = line(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)]);
        let est = line(&[(0.0, 0.0), (1.1, 0.0), (2.0, 0.2), (3.0, 0.0)]);
        let seconds = RpeOptions {
            unit: DeltaUnit::Seconds,
            ..options
        };
        let r = rpe(&longer, &est, &seconds).unwrap();
        assert_eq!(r.pairs, vec![(0, 1), (1, 2)]);
        // ominus(ominus(P2, P1), ominus(Q2, Q1)) for a pure translation is the same norm here.
        assert!((r.errors[1] - 0.22361).abs() < 5e-6);
    }

    #[test]
    fn find_closest_index_matches_the_script() {
        let l = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(find_closest_index(&l, 2.4), 2);
        assert_eq!(find_closest_index(&l, 2.6), 3);
        assert_eq!(find_closest_index(&l, 9.0), 4);
        assert_eq!(find_closest_index(&l, -1.0), 0);
        assert_eq!(find_closest_index(&l, 3.0), 3);
    }

    #[test]
    fn bad_deltas_are_errors() {
        let (q, p) = worked();
        for (delta, unit) in [
            (0.0, DeltaUnit::Frames),
            (1.5, DeltaUnit::Frames),
            (f64::NAN, DeltaUnit::Metres),
            (-1.0, DeltaUnit::Seconds),
        ] {
            let o = RpeOptions {
                delta,
                unit,
                ..RpeOptions::default()
            };
            assert!(matches!(
                rpe(&q, &p, &o),
                Err(EvalError::InvalidOption { .. })
            ));
        }
        let too_far = RpeOptions {
            delta: 10.0,
            ..RpeOptions::default()
        };
        assert!(matches!(
            rpe(&q, &p, &too_far),
            Err(EvalError::NoPairs { .. })
        ));
    }
}
