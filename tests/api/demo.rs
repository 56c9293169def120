//! `dikslam demo` end to end with a few frames: the real binary starts its own server, drives
//! both simulated days over HTTP and writes the summary, the maps, trajectories and the report.

use dikslam::eval::Trajectory;
use serde_json::Value;
use std::process::Command;

#[test]
fn the_demo_runs_both_days_and_writes_its_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let run = Command::new(env!("CARGO_BIN_EXE_dikslam"))
        .args(["demo", "--frames", "16", "--seed", "3", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    for line in [
        "day 1 (mapping): 16 frames",
        "day 2 (auto",
        "kidnaps: 1 true",
    ] {
        assert!(stdout.contains(line), "{line:?} not in {stdout}");
    }

    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["total_frames"], 32);
    assert_eq!(report["mapping"]["mode"], "mapping");
    assert_eq!(report["auto"]["mode"], "auto");
    assert_eq!(
        report["auto"]["true_kidnap_frames"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
    assert_eq!(report["auto"]["score"]["kidnaps"]["kidnaps"], 1);
    assert!(
        report["mapping"]["true_kidnap_frames"]
            .as_array()
            .unwrap()
            .is_empty()
    );
    assert!(report["auto"]["moved_object_changes"].as_u64().unwrap() >= 8);
    assert!(report["reference_map"]["keyframe_count"].as_u64().unwrap() >= 1);
    let ate = report["mapping"]["score"]["ate_aligned_rmse_m"]
        .as_f64()
        .unwrap();
    assert!(ate.is_finite() && ate >= 0.0, "{ate}");

    for day in ["mapping", "auto"] {
        let d = out.join(day);
        let tum = Trajectory::read_tum(&d.join("trajectory.tum")).unwrap();
        assert_eq!(tum.len(), 16, "{day}");
        let truth = Trajectory::read_tum(&d.join("truth_in_reference_frame.tum")).unwrap();
        assert_eq!(truth.stamps(), tum.stamps(), "{day}");
        let events: Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("events.json")).unwrap()).unwrap();
        assert!(events.is_array(), "{day}");
        let png = image::open(d.join("map.png")).unwrap();
        assert!(png.width() > 0);
    }
    let yaml = std::fs::read_to_string(out.join("reference_map/map.yaml")).unwrap();
    assert!(yaml.contains("map.pgm"), "{yaml}");
    let pgm = std::fs::read(out.join("reference_map/map.pgm")).unwrap();
    assert!(pgm.starts_with(b"P5"));
    assert!(out.join("dikslam.db").exists());
}
