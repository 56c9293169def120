//! The ordinary life of a session over HTTP, the live stream, and the ops endpoints.

use crate::helpers::*;
use dikslam::slam::StageSwitches;
use futures::StreamExt;
use reqwest::StatusCode;
use serde_json::{Value, json};

#[tokio::test]
async fn a_session_takes_frames_reports_its_trajectory_and_closes() {
    let app = spawn_app().await;
    let id = app.new_session().await;
    let ack = app.post_good_frame(&id, 1.0, 0.0).await;
    assert_eq!(ack["seq"], 0);
    assert!(
        ack["camera_pose_tum"]
            .as_str()
            .unwrap()
            .starts_with("1.000000 ")
    );
    let resp = app
        .client
        .post(app.url(&format!("/v1/sessions/{id}/odometry")))
        .body(json!({"stamp": 1.5, "odometry": {"x": 0.2, "y": 0.0, "theta": 0.0}}).to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 200);
    let scan_only = json!({"stamp": 2.0, "odometry": {"x": 0.4, "y": 0.0, "theta": 0.0}});
    let resp = app
        .post_form(&id, frame_form(&scan_only.to_string(), None, None))
        .await;
    assert_eq!(resp.status(), 200);

    let traj = app.trajectory(&id).await;
    assert_eq!(traj.as_array().unwrap().len(), 3);
    assert_eq!(traj[2]["seq"], 2);
    let tum = app
        .get_text(&format!("/v1/sessions/{id}/trajectory?format=tum"))
        .await;
    let lines: Vec<&str> = tum.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[0].split_whitespace().count(), 8);
    let (status, info) = app.get_json(&format!("/v1/sessions/{id}")).await;
    assert_eq!(
        (status.as_u16(), info["frame_count"].as_u64()),
        (200, Some(3))
    );
    assert_eq!(info["state"], "open");

    let resp = app.delete(&format!("/v1/sessions/{id}")).await;
    assert_eq!(resp.status(), 200);
    let closed: Value = resp.json().await.unwrap();
    assert_eq!(closed["session"]["state"], "closed");
    let resp = app
        .post_form(&id, frame_form(&meta(3.0, 1.0), None, None))
        .await;
    assert_problem(resp, 409, "session-not-live", None).await;
    // What was acknowledged stays readable.
    assert_eq!(app.trajectory(&id).await, traj);
}

#[tokio::test]
async fn the_stream_carries_each_pose_as_it_is_acknowledged() {
    let app = spawn_app().await;
    let id = app.new_session().await;
    let ws_url = format!(
        "{}/v1/sessions/{id}/stream",
        app.base.replace("http://", "ws://")
    );
    let (mut ws, _) = tokio_tungstenite::connect_async(ws_url).await.unwrap();
    for i in 0..3 {
        app.post_good_frame(&id, f64::from(i), f64::from(i) * 0.1)
            .await;
    }
    let mut seqs = Vec::new();
    while seqs.len() < 3 {
        let msg = tokio::time::timeout(std::time::Duration::from_secs(10), ws.next())
            .await
            .unwrap()
            .unwrap()
            .unwrap();
        let v: Value = serde_json::from_str(msg.to_text().unwrap()).unwrap();
        if v["type"] == "pose" {
            seqs.push(v["seq"].as_u64().unwrap());
        }
    }
    assert_eq!(seqs, vec![0, 1, 2]);
}

#[tokio::test]
async fn health_readiness_metrics_and_the_api_page_answer() {
    let app = spawn_app().await;
    let id = app.new_session().await;
    app.post_good_frame(&id, 1.0, 0.0).await;
    let (status, health) = app.get_json("/healthz").await;
    assert_eq!((status.as_u16(), &health["status"]), (200, &json!("ok")));
    let (status, ready) = app.get_json("/readyz").await;
    assert_eq!((status.as_u16(), &ready["status"]), (200, &json!("ready")));
    let metrics = app.get_text("/metrics").await;
    for name in [
        "dikslam_frames_total",
        "dikslam_frame_latency_seconds_bucket",
        "dikslam_sessions_live",
        "dikslam_queue_depth",
    ] {
        assert!(metrics.contains(name), "{name} missing from /metrics");
    }
    let page = app.get("/docs/").await;
    assert_eq!(page.status(), 200);
    assert!(page.text().await.unwrap().contains("swagger"));
}

#[tokio::test]
async fn a_session_shows_the_stages_its_first_measured_frame_settled() {
    let app = spawn_app().await;
    let id = app.new_session().await;
    let stages = |info: &Value| info["config"]["stages"].clone();
    let (_, before) = app.get_json(&format!("/v1/sessions/{id}")).await;
    assert_eq!(before["config"]["stages"]["depth_camera_auto"], true);
    assert_eq!(before["config"]["stages"]["loop_closure"], true);
    let odometry_only = app
        .post_form(&id, frame_form(&meta(0.0, 0.0), None, None))
        .await;
    assert_eq!(odometry_only.status(), StatusCode::OK);
    let (_, unsettled) = app.get_json(&format!("/v1/sessions/{id}")).await;
    assert_eq!(stages(&unsettled), stages(&before));
    app.post_good_frame(&id, 0.1, 0.01).await;
    let (_, settled) = app.get_json(&format!("/v1/sessions/{id}")).await;
    assert_eq!(
        stages(&settled),
        serde_json::to_value(StageSwitches::depth_camera()).unwrap()
    );
    assert_eq!(settled["config"]["sensors"], before["config"]["sensors"]);
    let (_, listed) = app.get_json("/v1/sessions").await;
    let listed = listed
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["id"] == id.as_str())
        .unwrap()
        .clone();
    assert_eq!(stages(&listed), stages(&settled));
}
