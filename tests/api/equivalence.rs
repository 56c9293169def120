//! Posting frames over HTTP gives the trajectory of running the engine directly. Poses agree to
//! 1e-9 (not bit for bit): serde_json without its `float_roundtrip` feature may read a decimal
//! odometry value 1 ulp off the client's f64.

use crate::helpers::*;
use dikslam::sensors::{Frame, Odometry, SensorConfig, decode_depth_png, decode_rgb};
use dikslam::slam::{Session, SessionConfig};
use serde_json::json;

#[tokio::test]
async fn http_and_direct_runs_give_the_same_trajectory() {
    let app = spawn_app().await;
    let id = app.new_session().await;
    let sensors = SensorConfig {
        camera: small_camera(),
        ..SensorConfig::default()
    };
    let mut direct = Session::new(SessionConfig {
        sensors,
        ..SessionConfig::default()
    })
    .unwrap();
    let (rgb, depth) = (rgb_png(80, 60), depth_png16(80, 60));
    for i in 0..25 {
        let t = f64::from(i) * 0.1;
        let (x, y, theta) = (t.sin() * 2.0, t * 0.3, t * 0.7);
        let meta = json!({"stamp": t, "odometry": {"x": x, "y": y, "theta": theta}}).to_string();
        let ack = app
            .post_form(
                &id,
                frame_form(&meta, Some(rgb.clone()), Some(depth.clone())),
            )
            .await;
        assert_eq!(ack.status(), 200);
        let frame = Frame::new(
            t,
            Some(Odometry::new(x, y, theta).unwrap()),
            Some(decode_rgb(&rgb).unwrap()),
            Some(decode_depth_png(&depth, sensors.depth_scale).unwrap()),
            None,
            &sensors,
        )
        .unwrap();
        let r = direct.process(frame).unwrap();
        let ack: serde_json::Value = ack.json().await.unwrap();
        let close = |a: &serde_json::Value, b: f64| (a.as_f64().unwrap() - b).abs() < 1e-9;
        assert!(
            close(&ack["pose"]["x"], r.pose.x),
            "frame {i}: {ack} vs {:?}",
            r.pose
        );
        assert!(
            close(&ack["pose"]["y"], r.pose.y),
            "frame {i}: {ack} vs {:?}",
            r.pose
        );
        assert!(
            close(&ack["pose"]["theta"], r.pose.theta),
            "frame {i}: {ack} vs {:?}",
            r.pose
        );
    }
    let (status, info) = app.get_json(&format!("/v1/sessions/{id}")).await;
    assert_eq!(status, 200);
    assert_eq!(
        info["config"]["stages"],
        serde_json::to_value(direct.config().stages).unwrap()
    );
}
