//! `dikslam plan` end to end: a map_server map in, a JSON plan and a PNG out, bad input refused.

use dikslam::geometry::Pose2;
use dikslam::slam::{FREE, OCCUPIED, OccupancyMap};
use std::path::Path;
use std::process::Command;

/// A 6 m × 3 m room at 0.05 m with a wall across the middle that leaves a gap at the top.
fn write_room(dir: &Path, gap: bool) -> std::path::PathBuf {
    let (w, h) = (120u32, 60u32);
    let mut m = OccupancyMap::filled(w, h, 0.05, Pose2::new(-1.0, -0.5, 0.0), FREE).unwrap();
    for x in 0..w {
        m.set(i64::from(x), 0, OCCUPIED).unwrap();
        m.set(i64::from(x), i64::from(h - 1), OCCUPIED).unwrap();
    }
    let top = if gap { 45 } else { 60 };
    for y in 0..top {
        m.set(60, y, OCCUPIED).unwrap();
    }
    let yaml = dir.join("room.yaml");
    m.write_ros_yaml(&yaml).unwrap();
    yaml
}

fn plan(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dikslam"))
        .arg("plan")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn plans_around_the_wall_and_writes_json_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = write_room(dir.path(), true);
    let out = dir.path().join("path.json");
    let png = dir.path().join("path.png");
    let o = plan(&[
        yaml.to_str().unwrap(),
        "--from",
        "-0.5,0.5",
        "--to",
        "4.5,0.5",
        "--robot-radius",
        "0.1",
        "-o",
        out.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let poses = v["poses"].as_array().unwrap();
    let first = &poses[0];
    assert!((first["x"].as_f64().unwrap() - -0.475).abs() < 1e-9);
    let length = v["length_m"].as_f64().unwrap();
    // The straight line is 5 m; the gap is 1.6 m above it, so the detour is clearly longer.
    assert!(length > 5.0 + 1.0, "{length}");
    // Costs are in 1e-9 m ticks (diagonals rounded), so they match the length to ~1e-9 m a step.
    assert!(v["cost"].as_f64().unwrap() >= length - 1e-6);
    assert!(v["cells_expanded"].as_u64().unwrap() > 0);
    // Every pose passes the wall through the gap.
    for p in poses {
        let x = p["x"].as_f64().unwrap();
        if (x - 2.025).abs() < 1e-6 {
            assert!(p["y"].as_f64().unwrap() > 1.75);
        }
    }
    let img = image::open(&png).unwrap().into_rgb8();
    assert_eq!(img.dimensions(), (120, 60));
    assert!(img.pixels().any(|p| p.0 == [220, 0, 0]));
}

#[test]
fn no_path_and_bad_input_fail_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = write_room(dir.path(), false);
    let out = dir.path().join("path.json");
    let y = yaml.to_str().unwrap();
    let o = out.to_str().unwrap();
    let cases: [(&[&str], &str); 4] = [
        (
            &[y, "--from", "-0.5,0.5", "--to", "4.5,0.5", "-o", o],
            "no path",
        ),
        (
            &[y, "--from", "-9,0.5", "--to", "4.5,0.5", "-o", o],
            "outside the map",
        ),
        (
            &[y, "--from", "-0.5;0.5", "--to", "4.5,0.5", "-o", o],
            "expected X,Y",
        ),
        (
            &["missing.yaml", "--from", "0,0", "--to", "1,1", "-o", o],
            "missing.yaml",
        ),
    ];
    for (args, needle) in cases {
        let r = plan(args);
        assert!(!r.status.success());
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!out.exists());
}
