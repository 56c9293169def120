//! Cross-session relocalisation over HTTP: a mapping session of the simulated building is saved
//! as a reference map (through SQLite), then an `auto` and a `localization` session start
//! elsewhere on the route under other light, relocalise into that map, and track in its frame.

use crate::helpers::spawn_app;
use crate::sim_frames::{SimPost, post_all, render, sim_options};
use dikslam::geometry::Pose2;
use dikslam::service::FrameAck;
use dikslam::service::client::Client;
use dikslam::sim::{Scenario, ScenarioKind, SimOptions, SunSetting};
use serde_json::json;

const SEED: u64 = 5;
/// Frames of the mapping session (1 Hz).
const MAPPING_FRAMES: usize = 30;
/// Where on the route the later sessions start, and how many frames they post.
const LATER_START: usize = 12;
const LATER_FRAMES: usize = 10;
/// How far a relocalised pose may be from the truth in the reference map's frame.
const TOLERANCE_M: f64 = 0.3;

/// Another day: the afternoon sun and +10 % photometric change, the same route.
fn later_day() -> SimOptions {
    SimOptions {
        sun: SunSetting::TimeOfDay(15.0),
        noise_pct: Some(10.0),
        ..sim_options(SEED, LATER_START + LATER_FRAMES)
    }
}

/// Runs a session in `mode` over `frames`; the answers with the true poses.
async fn run_session(
    client: &Client,
    mode: &str,
    map_id: Option<&str>,
    sensors: &serde_json::Value,
    frames: &[SimPost],
) -> Vec<(Pose2, FrameAck)> {
    let mut body =
        json!({"name": mode, "mode": mode, "config": {"seed": SEED + 1, "sensors": sensors}});
    if let Some(id) = map_id {
        body["reference_map_id"] = json!(id);
    }
    let info = client.create_session(&body).await.unwrap();
    let answers = post_all(client, &info.id, frames).await;
    client.close(&info.id, false).await.unwrap();
    answers
}

/// Checks that the session relocalised into `map_id` and then stayed within the tolerance of
/// the truth expressed in the reference frame (whose origin is the mapping run's start).
fn assert_relocalised(mode: &str, answers: &[(Pose2, FrameAck)], map_id: &str, origin: &Pose2) {
    let first = answers
        .iter()
        .position(|(_, ack)| {
            ack.events
                .iter()
                .any(|e| e["kind"] == "relocalised" && e["map_id"] == map_id)
        })
        .unwrap_or_else(|| {
            panic!(
                "{mode}: no relocalised event with map {map_id}: {}",
                story(answers, origin)
            )
        });
    for (truth_world, ack) in &answers[first..] {
        let err = error_m(ack, &origin.inverse().compose(truth_world));
        assert!(
            err <= TOLERANCE_M,
            "{mode}: frame {} is {err:.3} m off the truth after relocalising at answer {first}: {}",
            ack.seq,
            story(answers, origin)
        );
    }
}

/// How far the answered position is from `truth`, metres.
fn error_m(ack: &FrameAck, truth: &Pose2) -> f64 {
    (ack.pose.x - truth.x).hypot(ack.pose.y - truth.y)
}

/// Each answer's status and event kinds, for a failure message.
fn story(answers: &[(Pose2, FrameAck)], origin: &Pose2) -> String {
    let kinds = |ack: &FrameAck| -> Vec<String> {
        ack.events.iter().map(|e| e["kind"].to_string()).collect()
    };
    answers
        .iter()
        .map(|(truth, ack)| {
            let err = error_m(ack, &origin.inverse().compose(truth));
            format!("{} {} {err:.2} m {:?}", ack.seq, ack.status, kinds(ack))
        })
        .collect::<Vec<_>>()
        .join("; ")
}

#[tokio::test]
async fn later_sessions_relocalise_into_a_map_saved_by_another_session() {
    let app = spawn_app().await;
    let client = Client::new(app.base.clone());
    let mapping = Scenario::new(ScenarioKind::Static, &sim_options(SEED, MAPPING_FRAMES)).unwrap();
    let sensors = serde_json::to_value(mapping.sensor_config()).unwrap();
    let origin = mapping.truth().start_pose;
    let later = Scenario::new(ScenarioKind::Illumination, &later_day()).unwrap();
    let (mapping_frames, later_frames) =
        tokio::join!(render(&mapping, 0), render(&later, LATER_START));

    let info = client
        .create_session(&json!({"name": "day 1", "mode": "mapping", "config": {"seed": SEED, "sensors": sensors}}))
        .await
        .unwrap();
    post_all(&client, &info.id, &mapping_frames).await;
    let map = client.close(&info.id, true).await.unwrap().map.unwrap();
    assert!(map.keyframe_count >= 5, "{map:?}");

    let (auto, localization) = tokio::join!(
        run_session(&client, "auto", None, &sensors, &later_frames),
        run_session(
            &client,
            "localization",
            Some(&map.id),
            &sensors,
            &later_frames
        ),
    );
    assert_relocalised("auto", &auto, &map.id, &origin);
    assert_relocalised("localization", &localization, &map.id, &origin);
}
