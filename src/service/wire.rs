//! The JSON shapes of the HTTP API (what `openapi/openapi.yaml` documents).

use crate::geometry::Pose2;
use crate::store::{CameraPose, EventRecord, MapSummary, PoseRecord, SessionRecord};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::{IntoParams, ToSchema};

/// A planar pose in the map frame: metres, radians counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PoseDto {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl From<Pose2> for PoseDto {
    fn from(p: Pose2) -> Self {
        Self {
            x: p.x,
            y: p.y,
            theta: p.theta,
        }
    }
}

/// The camera's 6-DoF pose in the map frame: translation (m), unit quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CameraPoseDto {
    pub tx: f64,
    pub ty: f64,
    pub tz: f64,
    pub qx: f64,
    pub qy: f64,
    pub qz: f64,
    pub qw: f64,
}

impl From<CameraPose> for CameraPoseDto {
    fn from(c: CameraPose) -> Self {
        Self {
            tx: c.tx,
            ty: c.ty,
            tz: c.tz,
            qx: c.qx,
            qy: c.qy,
            qz: c.qz,
            qw: c.qw,
        }
    }
}

/// Milliseconds one pipeline stage took.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TimingDto {
    pub stage: String,
    pub ms: f64,
}

/// The answer to an accepted frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FrameAck {
    /// Index of this frame among the session's accepted frames, from 0.
    pub seq: u64,
    pub stamp: f64,
    pub pose: PoseDto,
    pub camera_pose: CameraPoseDto,
    /// The TUM trajectory line `t tx ty tz qx qy qz qw` of the camera.
    pub camera_pose_tum: String,
    /// initialising, tracking, kidnapped, relocalised or lost.
    pub status: String,
    /// The engine's events of this frame, each with a `kind`.
    #[schema(value_type = Vec<Object>)]
    pub events: Vec<Value>,
    pub timings: Vec<TimingDto>,
    /// Milliseconds the frame waited in the session's queue.
    pub queue_ms: f64,
}

/// One acknowledged pose (as in trajectories and `GET .../pose`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PoseEntry {
    pub seq: u64,
    pub stamp: f64,
    pub pose: PoseDto,
    pub camera_pose: CameraPoseDto,
    pub status: String,
}

impl From<&PoseRecord> for PoseEntry {
    fn from(p: &PoseRecord) -> Self {
        Self {
            seq: p.seq,
            stamp: p.stamp_s,
            pose: p.pose.into(),
            camera_pose: p.camera.into(),
            status: p.status.clone(),
        }
    }
}

/// What `POST /v1/sessions` takes. Every field is optional.
#[derive(Debug, Clone, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateSession {
    /// A label for people; defaults to `session`.
    pub name: Option<String>,
    /// `mapping` (default), `localization` (needs `reference_map_id`) or `auto` (try every
    /// stored map, map anew if none matches).
    pub mode: Option<String>,
    pub reference_map_id: Option<String>,
    /// Engine preset the `config` overrides: `auto` (default: every stage with a lidar, those of
    /// `depth-camera` when the first frame has no scan), `dik`, `baseline-mcl` or `depth-camera`.
    pub preset: Option<String>,
    /// Overrides of the engine configuration (sensors, seed, stage switches and parameters), as
    /// in `GET /v1/sessions/{id}`'s `config`; unknown keys are refused.
    #[schema(value_type = Option<Object>)]
    pub config: Option<Value>,
}

/// A session as the API shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SessionInfo {
    pub id: String,
    pub name: String,
    pub mode: String,
    pub reference_map_id: Option<String>,
    /// open, closed, or interrupted (the server restarted while it was open).
    pub state: String,
    pub created_at_unix_s: f64,
    pub closed_at_unix_s: Option<f64>,
    pub frame_count: u64,
    pub last_stamp: Option<f64>,
    /// The full engine configuration the session runs with. Under the `auto` preset its
    /// `stages` are settled by the first frame with a scan or a depth image, and shown so from
    /// then on (`depth_camera_auto` false).
    #[schema(value_type = Object)]
    pub config: Value,
}

impl From<&SessionRecord> for SessionInfo {
    fn from(r: &SessionRecord) -> Self {
        Self {
            id: r.id.to_string(),
            name: r.name.clone(),
            mode: r.mode.clone(),
            reference_map_id: r.reference_map_id.map(|m| m.to_string()),
            state: r.state.as_str().to_owned(),
            created_at_unix_s: r.created_at_unix_s,
            closed_at_unix_s: r.closed_at_unix_s,
            frame_count: r.frame_count,
            last_stamp: r.last_stamp_s,
            config: serde_json::from_str(&r.config_json).unwrap_or(Value::Null),
        }
    }
}

/// Query of `DELETE /v1/sessions/{id}`.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct CloseQuery {
    /// Save the session's map as a reference map before closing.
    #[serde(default)]
    pub save_map: bool,
    /// Name of the saved map; defaults to the session's name.
    pub map_name: Option<String>,
}

/// The answer to closing a session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Closed {
    pub session: SessionInfo,
    pub map: Option<MapInfo>,
}

/// Body of `POST /v1/sessions/{id}/maps`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SaveMap {
    pub name: Option<String>,
}

/// A reference map's metadata.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MapInfo {
    pub id: String,
    pub name: String,
    pub source_session_id: Option<String>,
    pub created_at_unix_s: f64,
    pub width: u32,
    pub height: u32,
    pub resolution_m: f64,
    /// Pose of cell (0, 0)'s corner in the map frame.
    pub origin: PoseDto,
    pub keyframe_count: u64,
    #[schema(value_type = Object)]
    pub metadata: Value,
}

impl From<&MapSummary> for MapInfo {
    fn from(m: &MapSummary) -> Self {
        Self {
            id: m.id.to_string(),
            name: m.name.clone(),
            source_session_id: m.source_session_id.map(|s| s.to_string()),
            created_at_unix_s: m.created_at_unix_s,
            width: m.width,
            height: m.height,
            resolution_m: m.resolution_m,
            origin: m.origin.into(),
            keyframe_count: m.keyframe_count,
            metadata: serde_json::from_str(&m.metadata_json).unwrap_or(Value::Null),
        }
    }
}

/// One stored event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EventEntry {
    /// Increasing id; pass it as `after` to page.
    pub id: i64,
    pub seq: u64,
    pub stamp: f64,
    pub kind: String,
    #[schema(value_type = Object)]
    pub body: Value,
}

impl From<&EventRecord> for EventEntry {
    fn from(e: &EventRecord) -> Self {
        Self {
            id: e.id,
            seq: e.seq,
            stamp: e.stamp_s,
            kind: e.kind.clone(),
            body: serde_json::from_str(&e.body_json).unwrap_or(Value::Null),
        }
    }
}

/// Query of `GET .../events`.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct EventsQuery {
    /// Only events with an id above this.
    #[serde(default)]
    pub after: i64,
    /// At most this many (default 1000).
    pub limit: Option<u32>,
}

/// Query of reads that come in several formats.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct FormatQuery {
    /// trajectory: `json` (default) or `tum`; map: `json` (default), `png`, `pgm` or `yaml`.
    pub format: Option<String>,
}

/// `GET /healthz` and `/readyz`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Health {
    pub status: String,
    pub live_sessions: usize,
}
