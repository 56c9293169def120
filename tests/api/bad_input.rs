//! One test per kind of bad input: each gets its documented problem+json and leaves the session
//! exactly as it was (same trajectory, same pose, and the next good frame carries on).

use crate::helpers::*;
use serde_json::{Value, json};

/// A session with two accepted frames, and its state before the bad request.
async fn session_with_two_frames(app: &TestApp) -> (String, Value, Value) {
    let id = app.new_session().await;
    app.post_good_frame(&id, 1.0, 0.0).await;
    app.post_good_frame(&id, 2.0, 0.5).await;
    let traj = app.trajectory(&id).await;
    let (_, pose) = app.get_json(&format!("/v1/sessions/{id}/pose")).await;
    (id, traj, pose)
}

/// The session is unchanged, and still takes the next good frame as number 2.
async fn assert_unchanged(app: &TestApp, id: &str, traj: &Value, pose: &Value) {
    assert_eq!(&app.trajectory(id).await, traj);
    let (_, now) = app.get_json(&format!("/v1/sessions/{id}/pose")).await;
    assert_eq!(&now, pose);
    let ack = app.post_good_frame(id, 3.0, 1.0).await;
    assert_eq!(ack["seq"], 2);
}

#[tokio::test]
async fn malformed_multipart_is_a_400_and_changes_nothing() {
    let app = spawn_app().await;
    let (id, traj, pose) = session_with_two_frames(&app).await;
    let resp = app
        .client
        .post(app.url(&format!("/v1/sessions/{id}/frames")))
        .header("content-type", "multipart/form-data; boundary=XYZ")
        .body("--XYZ\r\nContent-Disposition: form-data; name=\"meta\"\r\n\r\n{\"stamp\": 9}")
        .send()
        .await
        .unwrap();
    assert_problem(resp, 400, "malformed-request", Some("body")).await;
    // Not multipart at all.
    let resp = app
        .client
        .post(app.url(&format!("/v1/sessions/{id}/frames")))
        .json(&json!({"stamp": 9}))
        .send()
        .await
        .unwrap();
    assert_problem(resp, 400, "malformed-request", Some("body")).await;
    // Multipart without its meta part.
    let form = reqwest::multipart::Form::new()
        .part("rgb", reqwest::multipart::Part::bytes(rgb_png(80, 60)));
    assert_problem(
        app.post_form(&id, form).await,
        400,
        "malformed-request",
        Some("meta"),
    )
    .await;
    assert_unchanged(&app, &id, &traj, &pose).await;
}

#[tokio::test]
async fn an_image_of_the_wrong_size_is_a_422_naming_it() {
    let app = spawn_app().await;
    let (id, traj, pose) = session_with_two_frames(&app).await;
    let resp = app
        .post_form(
            &id,
            frame_form(&meta(9.0, 5.0), Some(rgb_png(40, 30)), None),
        )
        .await;
    let body = assert_problem(resp, 422, "invalid-field", Some("rgb")).await;
    assert!(body["detail"].as_str().unwrap().contains("40×30"), "{body}");
    let resp = app
        .post_form(
            &id,
            frame_form(&meta(9.0, 5.0), None, Some(depth_png16(81, 60))),
        )
        .await;
    assert_problem(resp, 422, "invalid-field", Some("depth")).await;
    assert_unchanged(&app, &id, &traj, &pose).await;
}

#[tokio::test]
async fn an_8_bit_depth_image_is_a_422_naming_depth() {
    let app = spawn_app().await;
    let (id, traj, pose) = session_with_two_frames(&app).await;
    let resp = app
        .post_form(
            &id,
            frame_form(
                &meta(9.0, 5.0),
                Some(rgb_png(80, 60)),
                Some(depth_png8(80, 60)),
            ),
        )
        .await;
    let body = assert_problem(resp, 422, "invalid-field", Some("depth")).await;
    assert!(
        body["detail"].as_str().unwrap().contains("16-bit"),
        "{body}"
    );
    assert_unchanged(&app, &id, &traj, &pose).await;
}

#[tokio::test]
async fn nan_odometry_is_a_422_naming_the_component() {
    let app = spawn_app().await;
    let (id, traj, pose) = session_with_two_frames(&app).await;
    // Python's json.dumps writes NaN as a bare token.
    let meta = r#"{"stamp": 9.0, "odometry": {"x": 1.0, "y": NaN, "theta": 0.0}}"#;
    let resp = app
        .post_form(&id, frame_form(meta, Some(rgb_png(80, 60)), None))
        .await;
    assert_problem(resp, 422, "invalid-field", Some("odometry.y")).await;
    let resp = app
        .client
        .post(app.url(&format!("/v1/sessions/{id}/odometry")))
        .body(r#"{"stamp": 9.0, "odometry": {"x": Infinity, "y": 0, "theta": 0}}"#)
        .send()
        .await
        .unwrap();
    assert_problem(resp, 422, "invalid-field", Some("odometry.x")).await;
    assert_unchanged(&app, &id, &traj, &pose).await;
}

#[tokio::test]
async fn an_older_stamp_is_a_409() {
    let app = spawn_app().await;
    let (id, traj, pose) = session_with_two_frames(&app).await;
    let resp = app
        .post_form(
            &id,
            frame_form(&meta(1.5, 9.0), Some(rgb_png(80, 60)), None),
        )
        .await;
    let body = assert_problem(resp, 409, "stamp-out-of-order", Some("stamp")).await;
    assert!(body["detail"].as_str().unwrap().contains("1.5"), "{body}");
    assert_unchanged(&app, &id, &traj, &pose).await;
}

#[tokio::test]
async fn an_unknown_session_is_a_404_everywhere() {
    let app = spawn_app().await;
    let (id, traj, pose) = session_with_two_frames(&app).await;
    let ghost = "6f1c1d9e-8a57-4a1e-9a53-3b8f0f1b2c3d";
    let resp = app
        .post_form(ghost, frame_form(&meta(9.0, 0.0), None, None))
        .await;
    assert_problem(resp, 404, "session-not-found", Some("session_id")).await;
    for path in [
        format!("/v1/sessions/{ghost}"),
        format!("/v1/sessions/{ghost}/trajectory"),
        format!("/v1/sessions/{ghost}/pose"),
        "/v1/sessions/not-a-uuid/events".to_owned(),
    ] {
        let resp = app.get(&path).await;
        assert_problem(resp, 404, "session-not-found", None).await;
    }
    let resp = app.delete(&format!("/v1/sessions/{ghost}")).await;
    assert_problem(resp, 404, "session-not-found", None).await;
    assert_unchanged(&app, &id, &traj, &pose).await;
}

#[tokio::test]
async fn a_body_over_the_limit_is_a_413() {
    let app = spawn_app_with(|c| c.server.body_limit_bytes = 64 * 1024).await;
    let (id, traj, pose) = session_with_two_frames(&app).await;
    let noise: Vec<u8> = (0..200_000u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    let resp = app
        .post_form(&id, frame_form(&meta(9.0, 5.0), Some(noise), None))
        .await;
    let body = assert_problem(resp, 413, "payload-too-large", None).await;
    assert!(body["detail"].as_str().unwrap().contains("65536"), "{body}");
    assert_unchanged(&app, &id, &traj, &pose).await;
}

#[tokio::test]
async fn an_invalid_session_config_is_a_422_and_creates_nothing() {
    let app = spawn_app().await;
    let cases = [
        (
            json!({"config": {"sensors": {"depth_scale": -1.0}}}),
            "config.sensors.depth_scale",
        ),
        (
            json!({"config": {"sensors": {"dpeth_scale": 1.0}}}),
            "config.sensors.dpeth_scale",
        ),
        (json!({"mode": "flying"}), "mode"),
        (json!({"mode": "localization"}), "reference_map_id"),
    ];
    for (body, field) in cases {
        let resp = app.create_session(body).await;
        assert_problem(resp, 422, "invalid-session-config", Some(field)).await;
    }
    let resp = app
        .create_session(json!({"mode": "localization", "reference_map_id": "6f1c1d9e-8a57-4a1e-9a53-3b8f0f1b2c3d"}))
        .await;
    assert_problem(resp, 404, "map-not-found", None).await;
    let resp = app
        .client
        .post(app.url("/v1/sessions"))
        .body("{\"name\": ")
        .send()
        .await
        .unwrap();
    assert_problem(resp, 400, "malformed-request", Some("body")).await;
    let (_, sessions) = app.get_json("/v1/sessions").await;
    assert_eq!(sessions, Value::Array(vec![]));
}
