//! The rows the store reads and writes, as typed values (ids are newtypes, units in names).

use crate::geometry::Pose2;
use crate::sensors::Scan;
use crate::vision::Signature;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use uuid::Uuid;

macro_rules! id_type {
    ($name:ident, $what:literal) => {
        #[doc = concat!("The id of a ", $what, " (a UUID).")]
        #[derive(
            Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
        )]
        #[serde(transparent)]
        pub struct $name(pub Uuid);

        impl $name {
            #[doc = concat!("A fresh random ", $what, " id.")]
            pub fn new_random() -> Self {
                Self(Uuid::new_v4())
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                self.0.fmt(f)
            }
        }

        impl FromStr for $name {
            type Err = uuid::Error;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                Uuid::parse_str(s).map(Self)
            }
        }
    };
}

id_type!(SessionId, "session");
id_type!(MapId, "reference map");

/// Whether a session still has a live engine behind it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SessionState {
    Open,
    Closed,
    /// Was open when the server stopped; its records are kept, its engine state is gone.
    Interrupted,
}

impl SessionState {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Open => "open",
            Self::Closed => "closed",
            Self::Interrupted => "interrupted",
        }
    }

    pub(crate) fn parse(s: &str) -> Self {
        match s {
            "open" => Self::Open,
            "closed" => Self::Closed,
            _ => Self::Interrupted,
        }
    }
}

/// A session as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionRecord {
    pub id: SessionId,
    pub name: String,
    /// `mapping`, `localization` or `auto`.
    pub mode: String,
    pub reference_map_id: Option<MapId>,
    /// The full engine configuration the session was created with, as JSON.
    pub config_json: String,
    pub state: SessionState,
    pub created_at_unix_s: f64,
    pub closed_at_unix_s: Option<f64>,
    pub frame_count: u64,
    pub last_stamp_s: Option<f64>,
}

/// The camera's 6-DoF pose as a TUM line's numbers: translation (m) and unit quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraPose {
    pub tx: f64,
    pub ty: f64,
    pub tz: f64,
    pub qx: f64,
    pub qy: f64,
    pub qz: f64,
    pub qw: f64,
}

impl CameraPose {
    /// From an SE(3) transform.
    pub fn from_pose3(p: &crate::geometry::Pose3) -> Self {
        let q = p.rotation.quaternion();
        Self {
            tx: p.translation.x,
            ty: p.translation.y,
            tz: p.translation.z,
            qx: q.i,
            qy: q.j,
            qz: q.k,
            qw: q.w,
        }
    }

    /// The TUM trajectory line `t tx ty tz qx qy qz qw` at `stamp_s`.
    pub fn tum_line(&self, stamp_s: f64) -> String {
        format!(
            "{stamp_s:.6} {:.9} {:.9} {:.9} {:.9} {:.9} {:.9} {:.9}",
            self.tx, self.ty, self.tz, self.qx, self.qy, self.qz, self.qw
        )
    }
}

/// One acknowledged frame's pose. `seq` counts a session's accepted frames from 0.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseRecord {
    pub seq: u64,
    pub stamp_s: f64,
    pub pose: Pose2,
    pub status: String,
    pub camera: CameraPose,
}

/// One engine event, kept as the engine's JSON with its `kind` pulled out for filtering.
#[derive(Debug, Clone, PartialEq)]
pub struct EventRecord {
    pub id: i64,
    pub seq: u64,
    pub stamp_s: f64,
    pub kind: String,
    pub body_json: String,
}

/// A keyframe: where it was taken, its scan and its place-recognition signature.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyframeRecord {
    pub idx: u32,
    pub stamp_s: f64,
    /// Base pose in the map frame.
    pub pose: Pose2,
    /// Pose of the scan's sensor in the base frame.
    pub sensor_mount: Pose2,
    pub scan: Scan,
    /// Fourier signature of the keyframe's camera image (none without a camera image).
    pub signature: Option<Signature>,
}

/// An occupancy grid in ROS convention: -1 unknown, 0..=100 occupied percent, row-major from
/// the origin cell.
#[derive(Debug, Clone, PartialEq)]
pub struct GridRecord {
    pub width: u32,
    pub height: u32,
    pub resolution_m: f64,
    pub origin: Pose2,
    pub cells: Vec<i8>,
}

/// What one frame adds to the store, written with the rest of its batch in one transaction.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameWrite {
    pub pose: PoseRecord,
    /// (kind, JSON body) of each event of the frame.
    pub events: Vec<(String, String)>,
    pub keyframes: Vec<KeyframeRecord>,
}

/// A reference map to save.
#[derive(Debug, Clone, PartialEq)]
pub struct NewReferenceMap {
    pub id: MapId,
    pub name: String,
    pub source_session_id: Option<SessionId>,
    pub grid: GridRecord,
    pub keyframes: Vec<KeyframeRecord>,
    pub metadata_json: String,
}

/// A reference map's metadata, without its grid and keyframes.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSummary {
    pub id: MapId,
    pub name: String,
    pub source_session_id: Option<SessionId>,
    pub created_at_unix_s: f64,
    pub width: u32,
    pub height: u32,
    pub resolution_m: f64,
    pub origin: Pose2,
    pub keyframe_count: u64,
    pub metadata_json: String,
}

/// A whole stored reference map.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredReferenceMap {
    pub summary: MapSummary,
    pub grid: GridRecord,
    pub keyframes: Vec<KeyframeRecord>,
}
