//! Path plans on a session's live map: frames carry 360° lidar scans ray-cast in a small
//! synthetic room (4 m × 3 m), the map is built by the engine, and the plan is checked
//! against A* on the very map the session serves.

use crate::helpers::*;
use dikslam::nav::{CostParams, Costmap, astar};
use dikslam::slam::OccupancyMap;
use futures::StreamExt;
use serde_json::{Value, json};
use std::f64::consts::PI;

/// A wall segment (x0, y0, x1, y1) in metres.
type Segment = (f64, f64, f64, f64);

const INCREMENT_RAD: f64 = PI / 360.0;
const BEAMS: usize = 720;

fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Segment> {
    vec![
        (x0, y0, x1, y0),
        (x1, y0, x1, y1),
        (x1, y1, x0, y1),
        (x0, y1, x0, y0),
    ]
}

/// The room's outer walls.
fn room() -> Vec<Segment> {
    rectangle(-2.0, -1.5, 2.0, 1.5)
}

/// The room split at x = 1 by a wall with a 0.3 m slot: beams see through it, a robot of
/// radius 0.2 m cannot pass.
fn divided_room() -> Vec<Segment> {
    let mut walls = room();
    walls.push((1.0, -1.5, 1.0, -0.15));
    walls.push((1.0, 0.15, 1.0, 1.5));
    walls
}

/// A box standing across the south half of the room, between the robot and the goal.
fn with_box() -> Vec<Segment> {
    let mut walls = room();
    walls.extend(rectangle(0.6, -1.5, 0.8, -0.2));
    walls
}

/// Ranges of a 360° scan from (x, y) facing +x.
fn scan(walls: &[Segment], x: f64, y: f64) -> Vec<f32> {
    (0..BEAMS)
        .map(|i| {
            let a = -PI + i as f64 * INCREMENT_RAD;
            let (dx, dy) = (a.cos(), a.sin());
            let mut best = f64::INFINITY;
            for &(x0, y0, x1, y1) in walls {
                let (ex, ey) = (x1 - x0, y1 - y0);
                let den = dx * ey - dy * ex;
                if den.abs() < 1e-12 {
                    continue;
                }
                let (wx, wy) = (x0 - x, y0 - y);
                let t = (wx * ey - wy * ex) / den;
                let s = (wx * dy - wy * dx) / den;
                if t > 0.0 && (0.0..=1.0).contains(&s) {
                    best = best.min(t);
                }
            }
            best.min(19.0) as f32
        })
        .collect()
}

fn lidar_session_config() -> Value {
    json!({"sensors": {
        "camera": small_camera(),
        "lidar": {
            "angle_min_rad": -PI,
            "angle_max_rad": -PI + (BEAMS - 1) as f64 * INCREMENT_RAD,
            "angle_increment_rad": INCREMENT_RAD,
            "range_min_m": 0.05,
            "range_max_m": 20.0
        }
    }})
}

impl TestApp {
    async fn lidar_session(&self) -> String {
        let resp = self
            .create_session(json!({"name": "plan", "config": lidar_session_config()}))
            .await;
        assert_eq!(resp.status(), 201);
        let body: Value = resp.json().await.unwrap();
        body["id"].as_str().unwrap().to_owned()
    }

    /// A scan-only frame with the robot at (x, 0) facing +x (odometry is exact).
    async fn post_scan(&self, id: &str, stamp: f64, x: f64, walls: &[Segment]) -> Value {
        let meta = json!({
            "stamp": stamp,
            "odometry": {"x": x, "y": 0.0, "theta": 0.0},
            "scan": {
                "angle_min_rad": -PI,
                "angle_max_rad": -PI + (BEAMS - 1) as f64 * INCREMENT_RAD,
                "angle_increment_rad": INCREMENT_RAD,
                "range_min_m": 0.05,
                "range_max_m": 20.0,
                "ranges_m": scan(walls, x, 0.0),
            }
        });
        let resp = self
            .post_form(id, frame_form(&meta.to_string(), None, None))
            .await;
        assert_eq!(resp.status(), 200, "{}", resp.text().await.unwrap());
        resp.json().await.unwrap()
    }

    async fn post_plan(&self, id: &str, body: &str) -> reqwest::Response {
        self.client
            .post(self.url(&format!("/v1/sessions/{id}/plan")))
            .header("content-type", "application/json")
            .body(body.to_owned())
            .send()
            .await
            .unwrap()
    }

    async fn live_map(&self, id: &str) -> OccupancyMap {
        let text = self.get_text(&format!("/v1/sessions/{id}/map")).await;
        OccupancyMap::from_json(&text).unwrap()
    }

    /// A session whose map holds `walls`, seen five times from the origin.
    async fn mapped(&self, walls: &[Segment]) -> String {
        let id = self.lidar_session().await;
        for i in 0..5 {
            self.post_scan(&id, f64::from(i) * 0.1, 0.0, walls).await;
        }
        id
    }
}

/// The plan is on free cells of the served map and costs what A* finds on it.
fn assert_matches_astar(plan: &Value, map: &OccupancyMap, radius_m: f64) {
    let params = CostParams {
        robot_radius_m: radius_m,
        ..CostParams::default()
    };
    let costmap = Costmap::from_map(map, params).unwrap();
    let poses = plan["poses"].as_array().unwrap();
    let cell = |p: &Value| {
        costmap
            .world_to_cell(p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap())
            .unwrap()
    };
    for p in poses {
        assert_ne!(
            costmap.class(cell(p)),
            dikslam::nav::CellClass::Blocked,
            "the plan passes a blocked cell at {p}"
        );
    }
    let reference = astar(&costmap, cell(&poses[0]), cell(poses.last().unwrap())).unwrap();
    let cost = plan["cost"].as_f64().unwrap();
    assert!(
        (cost - reference.path.cost).abs() < 1e-9,
        "plan cost {cost}, A* {}",
        reference.path.cost
    );
}

#[tokio::test]
async fn a_plan_on_the_built_map_follows_new_obstacles_and_the_stream_carries_it() {
    let app = spawn_app().await;
    let id = app.mapped(&room()).await;
    let resp = app.get(&format!("/v1/sessions/{id}/plan")).await;
    assert_problem(resp, 404, "no-plan", None).await;

    let resp = app
        .post_plan(&id, r#"{"goal": {"x": 1.5, "y": -0.8}}"#)
        .await;
    assert_eq!(resp.status(), 200, "{}", resp.text().await.unwrap());
    let first: Value = resp.json().await.unwrap();
    assert_eq!(first["version"], 1);
    assert_eq!(first["robot_radius_m"], 0.2);
    assert_eq!(first["frame_count"], 5);
    let poses = first["poses"].as_array().unwrap();
    assert!(poses[0]["x"].as_f64().unwrap().abs() < 0.1);
    let last = poses.last().unwrap();
    assert!((last["x"].as_f64().unwrap() - 1.5).abs() < 0.05);
    assert!((last["y"].as_f64().unwrap() + 0.8).abs() < 0.05);
    assert!(first["cells_expanded"].as_u64().unwrap() > 0);
    let straight = 1.5f64.hypot(0.8);
    assert!(first["length_m"].as_f64().unwrap() >= straight - 0.1);
    assert!(first["length_m"].as_f64().unwrap() < straight + 0.5);
    assert_matches_astar(&first, &app.live_map(&id).await, 0.2);
    let (status, current) = app.get_json(&format!("/v1/sessions/{id}/plan")).await;
    assert_eq!((status.as_u16(), &current), (200, &first));

    let ws_url = format!(
        "{}/v1/sessions/{id}/stream",
        app.base.replace("http://", "ws://")
    );
    let (mut ws, _) = tokio_tungstenite::connect_async(ws_url).await.unwrap();

    // The robot drives 0.4 m and a box appears between it and the goal.
    for i in 0..5 {
        let x = 0.1 * f64::from(i);
        app.post_scan(&id, 0.5 + f64::from(i) * 0.1, x, &with_box())
            .await;
    }
    let (status, after) = app.get_json(&format!("/v1/sessions/{id}/plan")).await;
    assert_eq!(status, 200, "{after}");
    assert!(after["version"].as_u64().unwrap() > 1);
    assert_eq!(after["frame_count"], 10);
    let start = &after["poses"][0];
    assert!((start["x"].as_f64().unwrap() - 0.4).abs() < 0.1, "{start}");
    // Without the box the cost would be the octile distance from the new start.
    let end = after["poses"].as_array().unwrap().last().unwrap().clone();
    let dx = (end["x"].as_f64().unwrap() - start["x"].as_f64().unwrap()).abs();
    let dy = (end["y"].as_f64().unwrap() - start["y"].as_f64().unwrap()).abs();
    let octile = dx.max(dy) + (2f64.sqrt() - 1.0) * dx.min(dy);
    assert!(
        after["cost"].as_f64().unwrap() > octile + 0.05,
        "the box must force a detour: cost {} vs {octile} without it",
        after["cost"]
    );
    // The detour goes north of the box's top (y = -0.2).
    assert!(
        after["poses"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p["y"].as_f64().unwrap() > -0.2)
    );
    assert_matches_astar(&after, &app.live_map(&id).await, 0.2);

    let mut plan_messages = Vec::new();
    while plan_messages
        .last()
        .is_none_or(|m: &Value| m["version"] != after["version"])
    {
        let msg = tokio::time::timeout(std::time::Duration::from_secs(10), ws.next())
            .await
            .expect("a plan message")
            .unwrap()
            .unwrap();
        let v: Value = serde_json::from_str(msg.to_text().unwrap()).unwrap();
        if v["type"] == "plan" {
            plan_messages.push(v);
        }
    }
    let last = plan_messages.last().unwrap();
    assert_eq!(last["plan"], after);
    let versions: Vec<u64> = plan_messages
        .iter()
        .map(|m| m["version"].as_u64().unwrap())
        .collect();
    assert!(
        versions.windows(2).all(|w| w[1] == w[0] + 1),
        "{versions:?}"
    );
    assert_eq!(versions[0], 2);

    let resp = app.delete(&format!("/v1/sessions/{id}/plan")).await;
    assert_eq!(resp.status(), 204);
    let resp = app.get(&format!("/v1/sessions/{id}/plan")).await;
    assert_problem(resp, 404, "no-plan", None).await;
}

#[tokio::test]
async fn impossible_plans_are_refused_by_kind_and_leave_the_plan_as_it_was() {
    let app = spawn_app().await;
    let id = app.mapped(&divided_room()).await;
    let resp = app
        .post_plan(&id, r#"{"goal": {"x": -1.0, "y": 1.0}}"#)
        .await;
    assert_eq!(resp.status(), 200);
    let set: Value = resp.json().await.unwrap();

    // Behind the slotted wall: seen through the slot, but too narrow to pass.
    let resp = app
        .post_plan(&id, r#"{"goal": {"x": 1.8, "y": 0.8}}"#)
        .await;
    let p = assert_problem(resp, 422, "no-path", None).await;
    assert!(p["detail"].as_str().unwrap().contains("no path"), "{p}");
    // On the west wall.
    let resp = app
        .post_plan(&id, r#"{"goal": {"x": -1.98, "y": 0.0}}"#)
        .await;
    assert_problem(resp, 422, "goal-blocked", Some("goal")).await;
    // Far outside the map.
    let resp = app
        .post_plan(&id, r#"{"goal": {"x": 40.0, "y": 0.0}}"#)
        .await;
    assert_problem(resp, 422, "outside-map", Some("goal")).await;
    // A robot wider than the room is blocked where it stands.
    let resp = app
        .post_plan(
            &id,
            r#"{"goal": {"x": -1.0, "y": 1.0}, "robot_radius": 1.9}"#,
        )
        .await;
    assert_problem(resp, 422, "start-blocked", None).await;

    let (status, current) = app.get_json(&format!("/v1/sessions/{id}/plan")).await;
    assert_eq!((status.as_u16(), &current), (200, &set));
}

#[tokio::test]
async fn bad_plan_requests_are_refused_with_their_field() {
    let app = spawn_app().await;
    let id = app.mapped(&room()).await;
    for (body, status, slug, field) in [
        (
            r#"{"goal": {"x": NaN, "y": 0}}"#,
            422,
            "invalid-field",
            "goal.x",
        ),
        (
            r#"{"goal": {"x": 0, "y": Infinity}}"#,
            422,
            "invalid-field",
            "goal.y",
        ),
        (r#"{"goal": {"x": 1}}"#, 422, "invalid-field", "goal.y"),
        (r#"{"robot_radius": 0.2}"#, 422, "invalid-field", "goal"),
        (
            r#"{"goal": {"x": 1, "y": 0}, "robot_radius": -0.1}"#,
            422,
            "invalid-field",
            "robot_radius",
        ),
        (
            r#"{"goal": {"x": 1, "y": 0"#,
            400,
            "malformed-request",
            "body",
        ),
    ] {
        let resp = app.post_plan(&id, body).await;
        assert_problem(resp, status, slug, Some(field)).await;
    }
    let (status, _) = app.get_json(&format!("/v1/sessions/{id}/plan")).await;
    assert_eq!(status, 404, "a refused request sets no plan");

    let unknown = "00000000-0000-0000-0000-000000000000";
    let resp = app
        .post_plan(unknown, r#"{"goal": {"x": 1, "y": 0}}"#)
        .await;
    assert_problem(resp, 404, "session-not-found", None).await;
    let resp = app.get(&format!("/v1/sessions/{unknown}/plan")).await;
    assert_problem(resp, 404, "session-not-found", None).await;

    // A session that has seen no scan has no map to plan on.
    let bare = app.new_session().await;
    let resp = app.post_plan(&bare, r#"{"goal": {"x": 1, "y": 0}}"#).await;
    assert_problem(resp, 404, "not-available", None).await;
}
