//! The plan of a live session: D* Lite from the robot's pose to a goal on the session's map,
//! repaired after every batch of frames (new map cells, the robot's new pose). When the plan
//! changes, a `{"type":"plan",...}` message goes out on the session's stream.

use super::error::{ApiError, Problem};
use super::meta::{number, quote_non_finite};
use super::wire::PoseDto;
use crate::nav::{CostParams, LivePlanner, NavError, Plan};
use crate::slam::{Session, UNKNOWN};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use tokio::sync::broadcast;
use utoipa::ToSchema;

/// Largest robot radius a plan accepts, in metres (the inflation work grows with its square).
pub const MAX_ROBOT_RADIUS_M: f64 = 2.0;

/// A point in the map frame, in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PointDto {
    pub x: f64,
    pub y: f64,
}

/// Body of `POST /v1/sessions/{id}/plan`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlanRequest {
    /// Where to go, in the map frame.
    pub goal: PointDto,
    /// Cells closer than this to an obstacle are blocked; metres, default 0.2, at most 2.
    pub robot_radius: Option<f64>,
}

/// A plan as the API shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlanDto {
    /// Goes up by one each time the plan changes (new path, or it became impossible).
    pub version: u64,
    pub goal: PointDto,
    pub robot_radius_m: f64,
    /// Frames the session had processed when the plan was last brought up to date.
    pub frame_count: u64,
    /// From the robot's cell to the goal's cell, at cell centres, each facing the next.
    pub poses: Vec<PoseDto>,
    /// Geometric length of the path, in metres.
    pub length_m: f64,
    /// §13 cost of the path (metres, weighted by unknown cells).
    pub cost: f64,
    /// Cells the last search expanded (0 when nothing had changed).
    pub cells_expanded: u64,
}

/// The plan message of the live stream: `plan` when there is a path, `problem` when not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlanMessage {
    /// Always `plan`.
    #[serde(rename = "type")]
    pub kind: String,
    pub version: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan: Option<PlanDto>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub problem: Option<Problem>,
}

/// A validated plan request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    pub goal: PointDto,
    pub robot_radius_m: f64,
}

/// Reads a plan request field by field, so a refusal names its field (`goal.x`). Bare `NaN`
/// and `Infinity` tokens are read as numbers and refused as not finite.
pub fn parse_plan_request(bytes: &[u8]) -> Result<Goal, ApiError> {
    let text =
        std::str::from_utf8(bytes).map_err(|_| ApiError::malformed("body", "is not UTF-8 text"))?;
    let value: Value = serde_json::from_str(&quote_non_finite(text))
        .map_err(|e| ApiError::malformed("body", format!("is not valid JSON: {e}")))?;
    let obj = value
        .as_object()
        .ok_or_else(|| ApiError::malformed("body", "must be a JSON object"))?;
    if let Some(key) = obj
        .keys()
        .find(|k| !matches!(k.as_str(), "goal" | "robot_radius"))
    {
        return Err(ApiError::invalid(
            key.clone(),
            format!("unknown field {key:?} (expected goal, robot_radius)"),
        ));
    }
    let goal = match obj.get("goal") {
        Some(Value::Object(g)) => {
            if let Some(key) = g.keys().find(|k| !matches!(k.as_str(), "x" | "y")) {
                return Err(ApiError::invalid(
                    format!("goal.{key}"),
                    format!("unknown field {key:?} (expected x, y)"),
                ));
            }
            PointDto {
                x: finite(g.get("x"), "goal.x")?,
                y: finite(g.get("y"), "goal.y")?,
            }
        }
        None | Some(Value::Null) => return Err(ApiError::invalid("goal", "is required")),
        Some(_) => return Err(ApiError::invalid("goal", "must be an object {x, y}")),
    };
    let robot_radius_m = match number(obj.get("robot_radius"), "robot_radius")? {
        None => CostParams::default().robot_radius_m,
        Some(r) if r.is_finite() && (0.0..=MAX_ROBOT_RADIUS_M).contains(&r) => r,
        Some(r) => {
            return Err(ApiError::invalid(
                "robot_radius",
                format!("must be a number of metres in [0, {MAX_ROBOT_RADIUS_M}], got {r}"),
            ));
        }
    };
    Ok(Goal {
        goal,
        robot_radius_m,
    })
}

fn finite(v: Option<&Value>, field: &str) -> Result<f64, ApiError> {
    match number(v, field)? {
        Some(x) if x.is_finite() => Ok(x),
        Some(x) => Err(ApiError::invalid(field, format!("must be finite, got {x}"))),
        None => Err(ApiError::invalid(field, "is required")),
    }
}

/// The refusal for a plan that cannot be made.
pub fn nav_error(e: &NavError) -> ApiError {
    let field = match e {
        NavError::OutsideMap { which, .. } => Some((*which).to_owned()),
        NavError::GoalBlocked(_) => Some("goal".to_owned()),
        _ => None,
    };
    match e {
        NavError::PathLoop(_) | NavError::Map(_) => ApiError::Internal(e.to_string()),
        NavError::Param(_) => ApiError::invalid("robot_radius", e.to_string()),
        _ => ApiError::Nav {
            slug: e.kind(),
            detail: e.to_string(),
            field,
        },
    }
}

/// A session's plan, shared by its handle (requests) and its actor (updates after frames).
/// Both touch it only from the actor's turn, so the lock is never contended.
#[derive(Debug, Default)]
pub struct PlanSlot(Mutex<Option<Active>>);

#[derive(Debug)]
struct Active {
    planner: LivePlanner,
    goal: Goal,
    version: u64,
    current: Result<PlanDto, ApiError>,
}

impl PlanSlot {
    fn lock(&self) -> MutexGuard<'_, Option<Active>> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Plans from the session's pose to `goal` on its current map. A refusal (no map yet,
    /// no path, blocked or outside goal) leaves the previous plan as it was.
    pub fn set(&self, session: &Session, goal: Goal) -> Result<PlanDto, ApiError> {
        let map = session.occupancy_map();
        if map.cells.iter().all(|&c| c == UNKNOWN) {
            return Err(ApiError::NotAvailable(
                "the session has no map yet (no scan processed)".into(),
            ));
        }
        let params = CostParams {
            robot_radius_m: goal.robot_radius_m,
            ..CostParams::default()
        };
        let pose = session.pose();
        let mut planner =
            LivePlanner::new(&map, params, (pose.x, pose.y), (goal.goal.x, goal.goal.y))
                .map_err(|e| nav_error(&e))?;
        let plan = planner.plan().map_err(|e| nav_error(&e))?;
        let mut slot = self.lock();
        let version = slot.as_ref().map_or(0, |a| a.version) + 1;
        let dto = dto(&plan, goal, version, session.frame_count());
        *slot = Some(Active {
            planner,
            goal,
            version,
            current: Ok(dto.clone()),
        });
        Ok(dto)
    }

    /// The current plan: 404 `no-plan` if none was set, the 422 refusal if it is impossible now.
    pub fn current(&self) -> Result<PlanDto, ApiError> {
        match &*self.lock() {
            None => Err(ApiError::NoPlan("no plan is set for this session".into())),
            Some(a) => a.current.clone(),
        }
    }

    /// Forgets the plan; 404 `no-plan` if there was none.
    pub fn clear(&self) -> Result<(), ApiError> {
        self.lock()
            .take()
            .map(|_| ())
            .ok_or_else(|| ApiError::NoPlan("no plan is set for this session".into()))
    }

    pub fn is_set(&self) -> bool {
        self.lock().is_some()
    }

    /// Brings the plan up to date with the session's map and pose; returns the stream message
    /// if the plan changed (another path, or it became possible or impossible).
    pub fn refresh(&self, session: &Session) -> Option<PlanMessage> {
        let mut slot = self.lock();
        let active = slot.as_mut()?;
        let map = session.occupancy_map();
        let pose = session.pose();
        let planner = &mut active.planner;
        let outcome = planner
            .update_map(&map)
            .and_then(|_| planner.move_start((pose.x, pose.y)))
            .and_then(|_| planner.plan());
        let frames = session.frame_count();
        let next = outcome
            .map(|p| dto(&p, active.goal, active.version, frames))
            .map_err(|e| nav_error(&e));
        let changed = match (&active.current, &next) {
            (Ok(a), Ok(b)) => a.poses != b.poses || a.cost != b.cost,
            (Err(a), Err(b)) => a.slug() != b.slug(),
            _ => true,
        };
        if !changed {
            if let (Ok(cur), Ok(new)) = (&mut active.current, &next) {
                cur.frame_count = new.frame_count;
                cur.cells_expanded = new.cells_expanded;
            }
            return None;
        }
        active.version += 1;
        let version = active.version;
        active.current = next.map(|p| PlanDto { version, ..p });
        Some(PlanMessage {
            kind: "plan".into(),
            version,
            plan: active.current.as_ref().ok().cloned(),
            problem: active.current.as_ref().err().map(ApiError::problem),
        })
    }
}

fn dto(plan: &Plan, goal: Goal, version: u64, frame_count: usize) -> PlanDto {
    PlanDto {
        version,
        goal: goal.goal,
        robot_radius_m: goal.robot_radius_m,
        frame_count: frame_count as u64,
        poses: plan.poses.iter().copied().map(PoseDto::from).collect(),
        length_m: plan.length_m,
        cost: plan.cost,
        cells_expanded: plan.cells_expanded,
    }
}

/// Runs after each batch of frames in the session's actor: refreshes the plan (if one is set)
/// on the blocking pool and sends the message if it changed. `None` if the job panicked.
pub async fn after_batch(
    slot: &Arc<PlanSlot>,
    session: Session,
    stream: &broadcast::Sender<Arc<str>>,
) -> Option<Session> {
    if !slot.is_set() {
        return Some(session);
    }
    let slot = slot.clone();
    let job = tokio::task::spawn_blocking(move || {
        let msg = slot.refresh(&session);
        (session, msg)
    });
    match job.await {
        Ok((session, msg)) => {
            if let Some(text) = msg.and_then(|m| serde_json::to_string(&m).ok()) {
                let _ = stream.send(Arc::from(text));
            }
            Some(session)
        }
        Err(e) => {
            tracing::error!("plan update failed: {e}");
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(body: &str) -> String {
        parse_plan_request(body.as_bytes())
            .unwrap_err()
            .problem()
            .field
            .unwrap_or_default()
    }

    #[test]
    fn a_request_parses_with_the_default_radius() {
        let g = parse_plan_request(br#"{"goal": {"x": 1.5, "y": -2}}"#).unwrap();
        assert_eq!(g.goal, PointDto { x: 1.5, y: -2.0 });
        assert_eq!(g.robot_radius_m, CostParams::default().robot_radius_m);
        let g = parse_plan_request(br#"{"goal": {"x": 0, "y": 0}, "robot_radius": 0.3}"#).unwrap();
        assert_eq!(g.robot_radius_m, 0.3);
    }

    #[test]
    fn bad_requests_name_their_field() {
        assert_eq!(field_of(r#"{"goal": {"x": NaN, "y": 0}}"#), "goal.x");
        assert_eq!(field_of(r#"{"goal": {"x": 0, "y": "Infinity"}}"#), "goal.y");
        assert_eq!(field_of(r#"{"goal": {"x": 0}}"#), "goal.y");
        assert_eq!(field_of(r#"{"goal": [1, 2]}"#), "goal");
        assert_eq!(field_of(r#"{}"#), "goal");
        assert_eq!(
            field_of(r#"{"goal": {"x": 0, "y": 0}, "robot_radius": -1}"#),
            "robot_radius"
        );
        assert_eq!(
            field_of(r#"{"goal": {"x": 0, "y": 0}, "speed": 1}"#),
            "speed"
        );
        let e = parse_plan_request(b"{goal").unwrap_err();
        assert_eq!(e.status().as_u16(), 400);
    }

    #[test]
    fn nav_errors_keep_their_stable_slugs() {
        use crate::nav::Cell;
        let c = Cell::new(1, 2);
        for (e, slug, status) in [
            (NavError::NoPath { start: c, goal: c }, "no-path", 422),
            (NavError::StartBlocked(c), "start-blocked", 422),
            (NavError::GoalBlocked(c), "goal-blocked", 422),
            (
                NavError::OutsideMap {
                    which: "goal",
                    x: 9.0,
                    y: 9.0,
                },
                "outside-map",
                422,
            ),
        ] {
            let p = nav_error(&e).problem();
            assert_eq!(p.type_uri, format!("https://dikslam.dev/problems/{slug}"));
            assert_eq!(p.status, status);
        }
    }
}
