//! Scan-to-map refinement: the recent keyframes' points, prepared once per new keyframe as a
//! matcher reference, so each frame is registered against a local submap rather than one scan.

use super::keyframes::Keyframe;
use super::scan_matcher::{
    MatchResult, ScanMatcherConfig, ScanReference, SearchWindow, voxel_thin,
};
use crate::geometry::Pose2;

/// The matcher reference over a set of keyframes.
pub struct LocalMap {
    reference: Option<ScanReference>,
    /// Newest keyframe and focus when the reference was built.
    built_for: Option<(usize, Option<(usize, usize)>)>,
    /// After a relocalisation: the keyframe the robot was found at, and the first keyframe made
    /// afterwards. The submap is that keyframe's neighbourhood plus the newer keyframes.
    focus: Option<(usize, usize)>,
}

/// The points of keyframes `ids` in the map frame, thinned to one per `voxel_m` square.
pub fn keyframe_points(
    keyframes: &[Keyframe],
    ids: impl Iterator<Item = usize>,
    voxel_m: f64,
) -> Vec<[f64; 2]> {
    let mut pts = Vec::new();
    for i in ids {
        if let Some(k) = keyframes.get(i) {
            pts.extend(k.world_points().into_iter().map(|(x, y)| [x, y]));
        }
    }
    voxel_thin(&pts, voxel_m)
}

impl LocalMap {
    pub fn new() -> Self {
        Self {
            reference: None,
            built_for: None,
            focus: None,
        }
    }

    /// Forgets the reference (after the keyframes moved).
    pub fn invalidate(&mut self) {
        self.reference = None;
        self.built_for = None;
    }

    /// Centres the submap on `keyframe` until enough keyframes from `first_new` on exist.
    pub fn focus(&mut self, keyframe: usize, first_new: usize) {
        self.focus = Some((keyframe, first_new));
        self.invalidate();
    }

    /// Rebuilds the reference from the newest `count` keyframes (or, after a relocalisation,
    /// the found keyframe's neighbourhood and the newer ones) if a keyframe was added.
    pub fn update(&mut self, keyframes: &[Keyframe], count: usize, cfg: &ScanMatcherConfig) {
        let len = keyframes.len();
        if self
            .focus
            .is_some_and(|(_, first_new)| len >= first_new + count)
        {
            self.focus = None;
        }
        let Some(newest) = len.checked_sub(1) else {
            return;
        };
        if self.built_for == Some((newest, self.focus)) && self.reference.is_some() {
            return;
        }
        let pts = match self.focus {
            Some((centre, first_new)) => {
                let half = count / 2;
                let around = centre.saturating_sub(half)..(centre + half + 1).min(len);
                let newer = first_new.min(len)..len;
                keyframe_points(keyframes, around.chain(newer), cfg.voxel_m)
            }
            None => keyframe_points(keyframes, len.saturating_sub(count)..len, cfg.voxel_m),
        };
        self.reference = ScanReference::new(&pts, cfg).ok();
        self.built_for = Some((newest, self.focus));
    }

    /// The fraction of the query (base-frame points) that agrees with the submap at `pose`.
    pub fn score(&self, query: &[[f64; 2]], pose: &Pose2) -> Option<f64> {
        Some(self.reference.as_ref()?.score(query, pose))
    }

    /// Registers the query (base-frame points) around `guess`.
    pub fn register(
        &self,
        query: &[[f64; 2]],
        guess: &Pose2,
        window: &SearchWindow,
    ) -> Option<MatchResult> {
        self.reference
            .as_ref()?
            .match_points(query, guess, window)
            .ok()
    }

    /// Refines `guess` against the submap, holding the directions the query barely pins
    /// (see `ScanReference::refine_points_holding_weak`).
    pub fn refine_holding_weak(&self, query: &[[f64; 2]], guess: &Pose2) -> Option<MatchResult> {
        self.reference
            .as_ref()?
            .refine_points_holding_weak(query, guess)
            .ok()
    }
}

impl Default for LocalMap {
    fn default() -> Self {
        Self::new()
    }
}
