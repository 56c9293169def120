//! The engine on two bundled real laser logs that once failed: seattle (an 80° turn in its one
//! interval without odometry) and fhw (false bad-fit kidnaps that left it lost). Issue 5's
//! target is an ATE at least 5× below raw odometry's on every log.

use dikslam::datasets::Dataset;
use dikslam::datasets::carmen::CarmenLog;
use dikslam::eval::{Alignment, AteOptions, Trajectory, ate};
use dikslam::slam::{Session, SessionConfig};
use std::path::PathBuf;

/// ATE RMSE (m, SE(3)-aligned) of the engine and of raw odometry against the reference.
fn run(name: &str) -> (f64, f64) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/carmen")
        .join(format!("{name}-corrected.log.gz"));
    let log = CarmenLog::open(&path).unwrap();
    let mut session = Session::new(SessionConfig {
        sensors: log.sensor_config(),
        ..SessionConfig::default()
    })
    .unwrap();
    for frame in log.frames().unwrap() {
        session.process(frame.unwrap()).unwrap();
    }
    let reference = log.reference().unwrap().unwrap();
    let options = AteOptions {
        alignment: Alignment::Se3,
        ..AteOptions::default()
    };
    let estimate = Trajectory::from_planar(session.trajectory());
    let engine = ate(&reference, &estimate, &options).unwrap().stats.rmse;
    let odometry = log.odometry().unwrap().unwrap();
    let odometry = ate(&reference, &odometry, &options).unwrap().stats.rmse;
    eprintln!("{name}: ATE {engine:.3} m, raw odometry {odometry:.3} m");
    (engine, odometry)
}

#[test]
fn seattle_follows_a_turn_its_odometry_missed() {
    // Measured 0.039 m against odometry's 2.71 m; before the wide heading search, 10.2 m.
    let (engine, odometry) = run("seattle");
    assert!(engine < 0.1, "ATE {engine}");
    assert!(engine * 5.0 < odometry);
}

#[test]
fn fhw_is_not_lost_after_false_kidnaps() {
    // Measured 2.12 m against odometry's 26.2 m; kidnapped until the end it was 20.6 m.
    let (engine, odometry) = run("fhw");
    assert!(engine * 5.0 < odometry, "ATE {engine}, odometry {odometry}");
}
