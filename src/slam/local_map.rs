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
    /// Id of the newest keyframe included when the reference was built.
    built_for: Option<usize>,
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
        }
    }

    /// Forgets the reference (after the keyframes moved).
    pub fn invalidate(&mut self) {
        self.reference = None;
        self.built_for = None;
    }

    /// Rebuilds the reference from the newest `count` keyframes if a keyframe was added.
    pub fn update(&mut self, keyframes: &[Keyframe], count: usize, cfg: &ScanMatcherConfig) {
        let newest = keyframes.len().checked_sub(1);
        if newest == self.built_for && self.reference.is_some() {
            return;
        }
        let start = keyframes.len().saturating_sub(count);
        let pts = keyframe_points(keyframes, start..keyframes.len(), cfg.voxel_m);
        self.reference = ScanReference::new(&pts, cfg).ok();
        self.built_for = newest;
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
}

impl Default for LocalMap {
    fn default() -> Self {
        Self::new()
    }
}
