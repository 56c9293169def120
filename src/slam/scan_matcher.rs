//! Robust 2-D scan registration for loop verification, relocalisation and pose refinement.
//!
//! A query point set is aligned to a reference point set (another scan, or the points of a
//! local submap) in two stages: a correlative search over an (x, y, θ) window on coarse and
//! fine look-up tables (global within the window, so a 1 m / 20° wrong guess is recovered),
//! then Gauss-Newton point-to-line refinement with a Huber kernel. The result carries the
//! relative pose, a fit score in [0, 1] (the fraction of query beams that agree with the
//! reference within a tolerance) and the information matrix of the final alignment.

mod correlative;
mod neighbours;
mod refine;

use crate::geometry::Pose2;
use crate::sensors::Scan;
use correlative::{LookupTables, Window};
use nalgebra::{Matrix3, Vector3};
use neighbours::NeighbourGrid;
use refine::{RefineParams, agreeing, refine, rms_range};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Matcher parameters (engineering defaults for indoor lidar).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScanMatcherConfig {
    /// Cell size of the fine look-up table and translation step of the search (default 0.05 m).
    pub resolution_m: f64,
    /// Standard deviation of the Gaussian blur of the hit grid (default 0.07 m).
    pub blur_sigma_m: f64,
    /// Fine cells per coarse translation step (default 8, i.e. 0.4 m).
    pub coarse_step_cells: usize,
    /// Angular search step; `None` derives it from the query's ranges (resolution / far range,
    /// clamped to 0.1°–1°).
    pub theta_step_rad: Option<f64>,
    /// Query points are thinned to one per square of this size before searching (default 0.05 m).
    pub voxel_m: f64,
    /// Largest look-up table, in cells (default 2²⁴), so bad input cannot exhaust memory.
    pub max_grid_cells: usize,
    /// Gauss-Newton iterations of the refinement (default 30).
    pub refine_iterations: usize,
    /// Largest point-to-reference distance paired in the refinement and the score (default 0.3 m).
    pub correspondence_m: f64,
    /// Huber threshold of the refinement residuals (default 0.05 m).
    pub huber_m: f64,
    /// A beam agrees when it lies this close to the reference (default 0.1 m).
    pub agree_tolerance_m: f64,
    /// Floor of the residual standard deviation used to scale the information (default 0.01 m).
    pub min_sigma_m: f64,
    /// A match whose weakest direction has less than this share of the strongest one's
    /// information is refused (default 0.02): a plain wall or a corridor seen by a narrow
    /// sensor pins the robot across it, not along it, and the search then slides anywhere.
    pub min_constraint_ratio: f64,
}

impl Default for ScanMatcherConfig {
    fn default() -> Self {
        Self {
            resolution_m: 0.05,
            blur_sigma_m: 0.07,
            coarse_step_cells: 8,
            theta_step_rad: None,
            voxel_m: 0.05,
            max_grid_cells: 1 << 24,
            refine_iterations: 30,
            correspondence_m: 0.3,
            huber_m: 0.05,
            agree_tolerance_m: 0.1,
            min_sigma_m: 0.01,
            min_constraint_ratio: 0.02,
        }
    }
}

impl ScanMatcherConfig {
    fn validate(&self) -> Result<(), MatchError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.resolution_m) {
            return Err(MatchError::InvalidConfig("resolution_m"));
        }
        if !positive(self.blur_sigma_m) {
            return Err(MatchError::InvalidConfig("blur_sigma_m"));
        }
        if self.coarse_step_cells == 0 {
            return Err(MatchError::InvalidConfig("coarse_step_cells"));
        }
        if self
            .theta_step_rad
            .is_some_and(|t| !(positive(t) && t < 1.0))
        {
            return Err(MatchError::InvalidConfig("theta_step_rad"));
        }
        if !positive(self.voxel_m) {
            return Err(MatchError::InvalidConfig("voxel_m"));
        }
        if !positive(self.correspondence_m) {
            return Err(MatchError::InvalidConfig("correspondence_m"));
        }
        if !positive(self.huber_m) {
            return Err(MatchError::InvalidConfig("huber_m"));
        }
        if !positive(self.agree_tolerance_m) {
            return Err(MatchError::InvalidConfig("agree_tolerance_m"));
        }
        if !positive(self.min_sigma_m) {
            return Err(MatchError::InvalidConfig("min_sigma_m"));
        }
        if !(0.0..=1.0).contains(&self.min_constraint_ratio) {
            return Err(MatchError::InvalidConfig("min_constraint_ratio"));
        }
        Ok(())
    }
}

/// Half-widths of the search around the initial guess.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SearchWindow {
    pub x_m: f64,
    pub y_m: f64,
    pub theta_rad: f64,
}

impl SearchWindow {
    /// A window of ±`xy_m` in both directions and ±`theta_rad`.
    pub fn new(xy_m: f64, theta_rad: f64) -> Self {
        Self {
            x_m: xy_m,
            y_m: xy_m,
            theta_rad,
        }
    }
}

/// The outcome of a match.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchResult {
    /// Pose of the query frame in the reference frame: `reference_point ≈ pose ⊕ query_point`.
    pub pose: Pose2,
    /// Fraction of the query's points that agree with the reference, in [0, 1].
    pub score: f64,
    /// Number of query points the score counts.
    pub points: usize,
    /// Mean fine look-up value at the correlative optimum, in [0, 1].
    pub response: f64,
    /// Information matrix of (x, y, θ) from the refinement (inverse covariance; m⁻², rad⁻²).
    pub information: Matrix3<f64>,
    /// RMS distance of the query points from the query origin: the lever that turns a rotation
    /// into a displacement, so that θ and x, y compare in metres.
    pub lever_m: f64,
}

impl MatchResult {
    /// The covariance (inverse of the information), if the alignment constrains all three axes.
    pub fn covariance(&self) -> Option<Matrix3<f64>> {
        self.information.try_inverse()
    }

    /// How far the match moves the query's points from `from`: the translation plus the lever
    /// times the turn (a turned-round view moves its points metres even in place).
    pub fn displacement_m(&self, from: &Pose2) -> f64 {
        let d = from.between(&self.pose);
        d.x.hypot(d.y) + self.lever_m * d.theta.abs()
    }

    /// The information of (x, y, lever·θ), in which all three axes are displacements.
    fn scaled_information(&self) -> Matrix3<f64> {
        let d = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / self.lever_m.max(0.1)));
        d * self.information * d
    }

    /// How well the weakest direction is pinned, relative to the strongest: the smallest over
    /// the largest eigenvalue of the scaled information (≈ 0 along a featureless corridor).
    pub fn constraint_ratio(&self) -> f64 {
        let e = self.scaled_information().symmetric_eigenvalues();
        let (lo, hi) = (e.min(), e.max());
        if hi > 0.0 && lo.is_finite() {
            (lo / hi).max(0.0)
        } else {
            0.0
        }
    }
}

/// Why a match could not be attempted.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MatchError {
    #[error("the reference has no points")]
    EmptyReference,
    #[error("the query has no points")]
    EmptyQuery,
    #[error("the reference spans more than {max_cells} look-up cells")]
    ReferenceTooLarge { max_cells: usize },
    #[error("invalid scan-matcher parameter {0}")]
    InvalidConfig(&'static str),
    #[error("the initial guess or search window is not finite or negative")]
    InvalidGuess,
    #[error("too few point pairs to refine the alignment")]
    Degenerate,
    #[error("the alignment leaves a direction free (constraint ratio {ratio:.4})")]
    Unconstrained { ratio: f64 },
}

/// The narrowest view that is not narrow: a depth camera's 57° of plain wall matches at many
/// headings, and leaves a direction free along it.
const MIN_WIDE_FOV_RAD: f64 = 2.0 * std::f64::consts::FRAC_PI_3;

/// Whether a scan sees too little around it (a depth camera) to tell places apart by geometry.
pub fn is_narrow(scan: &Scan) -> bool {
    scan.angle_max_rad() - scan.angle_min_rad < MIN_WIDE_FOV_RAD
}

/// The points of a scan's returns in the base frame of a sensor mounted at `mount`.
pub fn scan_points(scan: &Scan, mount: &Pose2) -> Vec<[f64; 2]> {
    scan.returns()
        .map(|(bearing, r)| {
            let r = f64::from(r);
            let (x, y) = mount.transform_point(r * bearing.cos(), r * bearing.sin());
            [x, y]
        })
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect()
}

/// One point per occupied `voxel_m` square (the first in input order), for a deterministic
/// thinning of dense scans.
pub fn voxel_thin(points: &[[f64; 2]], voxel_m: f64) -> Vec<[f64; 2]> {
    let mut seen = std::collections::HashSet::new();
    points
        .iter()
        .filter(|p| {
            let key = (
                (p[0] / voxel_m).floor() as i64,
                (p[1] / voxel_m).floor() as i64,
            );
            seen.insert(key)
        })
        .copied()
        .collect()
}

/// A reference point set prepared for matching: look-up tables and a neighbour grid.
#[derive(Debug, Clone)]
pub struct ScanReference {
    cfg: ScanMatcherConfig,
    tables: LookupTables,
    neighbours: NeighbourGrid,
}

impl ScanReference {
    /// Prepares `points` (in the reference frame) for matching.
    pub fn new(points: &[[f64; 2]], cfg: &ScanMatcherConfig) -> Result<Self, MatchError> {
        cfg.validate()?;
        let points: Vec<[f64; 2]> = points
            .iter()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .copied()
            .collect();
        if points.is_empty() {
            return Err(MatchError::EmptyReference);
        }
        let tables = LookupTables::new(
            &points,
            cfg.resolution_m,
            cfg.blur_sigma_m,
            cfg.coarse_step_cells,
            cfg.max_grid_cells,
        )
        .ok_or(MatchError::ReferenceTooLarge {
            max_cells: cfg.max_grid_cells,
        })?;
        Ok(Self {
            cfg: *cfg,
            tables,
            neighbours: NeighbourGrid::new(&points, cfg.correspondence_m),
        })
    }

    /// Prepares a scan (seen from a sensor at `mount` on the base) as the reference.
    pub fn from_scan(
        scan: &Scan,
        mount: &Pose2,
        cfg: &ScanMatcherConfig,
    ) -> Result<Self, MatchError> {
        Self::new(&scan_points(scan, mount), cfg)
    }

    /// The correlative search's best pose in the window around `guess`, and its response.
    fn search(
        &self,
        query: &[[f64; 2]],
        guess: &Pose2,
        window: &SearchWindow,
    ) -> Result<(Pose2, f64), MatchError> {
        let thin = voxel_thin(query, self.cfg.voxel_m);
        let theta_step = self
            .cfg
            .theta_step_rad
            .unwrap_or_else(|| derived_theta_step(&thin, self.cfg.resolution_m));
        let found = self
            .tables
            .search(
                &thin,
                &Window {
                    x: guess.x,
                    y: guess.y,
                    theta: guess.theta,
                    half_x_m: window.x_m,
                    half_y_m: window.y_m,
                    half_theta_rad: window.theta_rad,
                    theta_step_rad: theta_step,
                },
            )
            .ok_or(MatchError::EmptyQuery)?;
        Ok((Pose2::new(found.x, found.y, found.theta), found.response))
    }

    /// Searches the window around `guess` for the pose of the query in the reference frame,
    /// then refines it. The refinement is kept unless it agrees clearly worse than the search.
    pub fn match_points(
        &self,
        query: &[[f64; 2]],
        guess: &Pose2,
        window: &SearchWindow,
    ) -> Result<MatchResult, MatchError> {
        self.match_inner(query, guess, window, None)
    }

    /// Like [`Self::match_points`], for a query that may leave a direction free (a narrow view
    /// of one wall): where [`Self::match_points`] would find the alignment unconstrained, the
    /// search's pose is refined with the weak directions held and moved along the weakest
    /// translation to where `anchor` lies along it. It is then as good as the anchor (a
    /// keyframe the image recognised) along the wall, and as good as the match across it.
    pub fn match_points_anchored(
        &self,
        query: &[[f64; 2]],
        guess: &Pose2,
        window: &SearchWindow,
        anchor: &Pose2,
    ) -> Result<MatchResult, MatchError> {
        self.match_inner(query, guess, window, Some(anchor))
    }

    fn match_inner(
        &self,
        query: &[[f64; 2]],
        guess: &Pose2,
        window: &SearchWindow,
        anchor: Option<&Pose2>,
    ) -> Result<MatchResult, MatchError> {
        let finite_window = [window.x_m, window.y_m, window.theta_rad]
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0);
        let finite_anchor = anchor.is_none_or(Pose2::is_finite);
        if !guess.is_finite()
            || !finite_anchor
            || !finite_window
            || window.theta_rad > std::f64::consts::PI
        {
            return Err(MatchError::InvalidGuess);
        }
        let query: Vec<[f64; 2]> = query
            .iter()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .copied()
            .collect();
        if query.is_empty() {
            return Err(MatchError::EmptyQuery);
        }
        let (coarse_pose, response) = self.search(&query, guess, window)?;
        let mut result = match (self.refine_points(&query, &coarse_pose), anchor) {
            (Err(MatchError::Unconstrained { .. }), Some(a)) => {
                return self.anchored(&query, &coarse_pose, a);
            }
            (r, _) => r?,
        };
        result.response = response;
        let coarse_agree = agreeing(
            &self.neighbours,
            &query,
            &coarse_pose,
            self.cfg.agree_tolerance_m,
        );
        // The refinement wins unless it clearly slid away (agreement is too blunt to rank
        // poses a few centimetres apart).
        if coarse_agree as f64 > (result.score + 0.05) * query.len() as f64 {
            result.pose = coarse_pose;
            result.score = coarse_agree as f64 / query.len() as f64;
        }
        Ok(result)
    }

    /// `coarse` refined with the weak directions held, then moved along the weakest
    /// translation to `anchor`'s place along it.
    fn anchored(
        &self,
        query: &[[f64; 2]],
        coarse: &Pose2,
        anchor: &Pose2,
    ) -> Result<MatchResult, MatchError> {
        let held = self.refine_points_holding_weak(query, coarse)?;
        let eigen = held
            .information
            .fixed_view::<2, 2>(0, 0)
            .into_owned()
            .symmetric_eigen();
        let along = eigen
            .eigenvectors
            .column(eigen.eigenvalues.imin())
            .into_owned();
        let shift = along[0] * (anchor.x - held.pose.x) + along[1] * (anchor.y - held.pose.y);
        let pose = Pose2::new(
            held.pose.x + shift * along[0],
            held.pose.y + shift * along[1],
            held.pose.theta,
        );
        Ok(MatchResult {
            pose,
            score: self.score(query, &pose),
            ..held
        })
    }

    /// Refines `guess` by Gauss-Newton only (no search), for a guess already within a few
    /// centimetres and degrees, e.g. the filter's estimate against the local map.
    pub fn refine_points(
        &self,
        query: &[[f64; 2]],
        guess: &Pose2,
    ) -> Result<MatchResult, MatchError> {
        let result = self.refine_inner(query, guess, None)?;
        let ratio = result.constraint_ratio();
        if ratio < self.cfg.min_constraint_ratio {
            return Err(MatchError::Unconstrained { ratio });
        }
        Ok(result)
    }

    /// Refines `guess` by Gauss-Newton like `refine_points`, but holds at the guess the
    /// directions the points barely pin (below `min_constraint_ratio` of the strongest) and
    /// keeps the alignment: a narrow view of one wall still fixes the heading and the distance
    /// to the wall, and its ends must not drag the pose along it.
    pub fn refine_points_holding_weak(
        &self,
        query: &[[f64; 2]],
        guess: &Pose2,
    ) -> Result<MatchResult, MatchError> {
        self.refine_inner(query, guess, Some(self.cfg.min_constraint_ratio))
    }

    fn refine_inner(
        &self,
        query: &[[f64; 2]],
        guess: &Pose2,
        hold_weak: Option<f64>,
    ) -> Result<MatchResult, MatchError> {
        if !guess.is_finite() {
            return Err(MatchError::InvalidGuess);
        }
        if query.is_empty() {
            return Err(MatchError::EmptyQuery);
        }
        let thin = voxel_thin(query, self.cfg.voxel_m);
        let params = RefineParams {
            iterations: self.cfg.refine_iterations,
            huber_m: self.cfg.huber_m,
            min_sigma_m: self.cfg.min_sigma_m,
        };
        let refined = refine(&self.neighbours, &thin, *guess, &params, hold_weak)
            .ok_or(MatchError::Degenerate)?;
        let agree = agreeing(
            &self.neighbours,
            query,
            &refined.pose,
            self.cfg.agree_tolerance_m,
        );
        let lever_m = rms_range(query);
        Ok(MatchResult {
            pose: refined.pose,
            score: agree as f64 / query.len() as f64,
            points: query.len(),
            response: 0.0,
            information: refined.information,
            lever_m,
        })
    }

    /// The fit score of `query` at `pose`, without moving it.
    pub fn score(&self, query: &[[f64; 2]], pose: &Pose2) -> f64 {
        if query.is_empty() {
            return 0.0;
        }
        agreeing(&self.neighbours, query, pose, self.cfg.agree_tolerance_m) as f64
            / query.len() as f64
    }
}

/// Angular step so that the far points move by about one cell: resolution / 90th-percentile range.
fn derived_theta_step(points: &[[f64; 2]], resolution_m: f64) -> f64 {
    let mut ranges: Vec<f64> = points.iter().map(|p| p[0].hypot(p[1])).collect();
    ranges.sort_by(f64::total_cmp);
    let far = ranges
        .get((ranges.len() * 9) / 10)
        .copied()
        .unwrap_or(1.0)
        .max(1e-3);
    (resolution_m / far).clamp(0.1f64.to_radians(), 1f64.to_radians())
}

/// Matches the query scan against the reference scan (both from a sensor at `mount` on the
/// base); `guess` is the query's base pose in the reference's base frame (e.g. from odometry).
pub fn match_scans(
    reference: &Scan,
    query: &Scan,
    mount: &Pose2,
    guess: &Pose2,
    window: &SearchWindow,
    cfg: &ScanMatcherConfig,
) -> Result<MatchResult, MatchError> {
    ScanReference::from_scan(reference, mount, cfg)?.match_points(
        &scan_points(query, mount),
        guess,
        window,
    )
}

#[cfg(test)]
mod tests;
