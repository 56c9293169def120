//! Keyframes (pose, scan, place descriptors) and the per-frame trajectory anchored on them, so
//! that a pose-graph correction moves the whole past trajectory with its keyframes.

use crate::geometry::{OffPlane, Pose2};
use crate::sensors::Scan;
use crate::vision::Signature;
use serde::{Deserialize, Serialize};

/// A stored view of a place: where it was taken and what was seen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Keyframe {
    pub id: usize,
    pub stamp: f64,
    /// Base pose in the map frame (moved by loop closures).
    pub pose: Pose2,
    /// The planar scan (lidar, or virtual from depth) in the sensor frame.
    pub scan: Scan,
    /// Pose of the scan's sensor in the base frame.
    #[serde(default)]
    pub sensor_mount: Pose2,
    /// The Fourier signature (§11) of the keyframe's camera image, when it had one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub signature: Option<Signature>,
}

impl Keyframe {
    /// The pose of the scan's sensor in the map frame.
    pub fn sensor_pose(&self) -> Pose2 {
        self.pose.compose(&self.sensor_mount)
    }

    /// The scan's returns as points in the map frame.
    pub fn world_points(&self) -> Vec<(f64, f64)> {
        let s = self.sensor_pose();
        self.scan
            .returns()
            .map(|(b, r)| {
                let r = f64::from(r);
                s.transform_point(r * b.cos(), r * b.sin())
            })
            .collect()
    }
}

/// One frame's pose, stored relative to a keyframe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryEntry {
    pub stamp: f64,
    pub anchor: Option<usize>,
    pub relative: Pose2,
    /// Height and tilt of the base, which keyframe moves leave as they are.
    pub off_plane: OffPlane,
}

/// The session's trajectory: every processed frame, anchored on the keyframe current at its time.
#[derive(Debug, Clone, Default)]
pub struct AnchoredTrajectory {
    entries: Vec<TrajectoryEntry>,
}

impl AnchoredTrajectory {
    /// Records a frame at map pose `pose` (with `off_plane`), anchored on `anchor` (index,
    /// pose) if there is one.
    pub fn push(
        &mut self,
        stamp: f64,
        pose: &Pose2,
        off_plane: OffPlane,
        anchor: Option<(usize, &Pose2)>,
    ) {
        let (anchor, relative) = match anchor {
            Some((i, a)) => (Some(i), a.between(pose)),
            None => (None, *pose),
        };
        self.entries.push(TrajectoryEntry {
            stamp,
            anchor,
            relative,
            off_plane,
        });
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Re-expresses every entry after the keyframe list was re-based: anchors move up by
    /// `anchor_offset`, and unanchored poses are moved by `transform` into the new map frame.
    pub fn rebase(&mut self, anchor_offset: usize, transform: &Pose2) {
        for e in &mut self.entries {
            match e.anchor.as_mut() {
                Some(a) => *a += anchor_offset,
                None => e.relative = transform.compose(&e.relative),
            }
        }
    }

    /// Every frame's (stamp, pose) with the keyframes' current poses.
    pub fn poses(&self, keyframes: &[Keyframe]) -> Vec<(f64, Pose2)> {
        self.entries
            .iter()
            .map(|e| {
                let pose = match e.anchor.and_then(|i| keyframes.get(i)) {
                    Some(k) => k.pose.compose(&e.relative),
                    None => e.relative,
                };
                (e.stamp, pose)
            })
            .collect()
    }

    /// Every frame's height and tilt, in the order of [`Self::poses`].
    pub fn off_planes(&self) -> impl Iterator<Item = OffPlane> + '_ {
        self.entries.iter().map(|e| e.off_plane)
    }
}
