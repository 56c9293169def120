//! `dikslam dataset` on the bundled data, through the real binary.

use dikslam::eval::Trajectory;
use std::path::PathBuf;
use std::process::Command;

fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(rel)
}

fn dikslam(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dikslam"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn info_json_describes_a_carmen_log() {
    let log = data("carmen/seattle-corrected.log.gz");
    let out = dikslam(&["dataset", "info", log.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["kind"], "carmen");
    assert_eq!(v["frames"], 241);
    assert_eq!(v["has_reference"], true);
    let notes = v["notes"].as_array().unwrap();
    assert!(
        notes.iter().any(|n| n
            .as_str()
            .unwrap()
            .starts_with("1 interval(s) without odometry")),
        "{notes:?}"
    );
}

#[test]
fn reference_and_odometry_are_written_as_tum_files() {
    let dir = tempfile::tempdir().unwrap();
    let log = data("carmen/aces-corrected.log.gz");
    let gt = dir.path().join("gt.tum");
    let odom = dir.path().join("odom.tum");
    for (what, file) in [("reference", &gt), ("odometry", &odom)] {
        let out = dikslam(&[
            "dataset",
            what,
            log.to_str().unwrap(),
            "-o",
            file.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let gt = Trajectory::read_tum(&gt).unwrap();
    let odom = Trajectory::read_tum(&odom).unwrap();
    assert_eq!((gt.len(), odom.len()), (440, 440));
    assert_eq!(gt.stamps(), odom.stamps());
    let first = odom.poses[0].pose.translation.vector;
    assert_eq!(first.z, 0.0);
    assert_ne!(gt.poses[10].pose, odom.poses[10].pose);
}

#[test]
fn a_path_that_is_no_dataset_is_a_clear_error() {
    let out = dikslam(&[
        "dataset",
        "info",
        concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml"),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no CARMEN message"));
    let out = dikslam(&["dataset", "info", "x", "--format", "bogus"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown dataset format"));
}

#[test]
fn a_tum_folder_has_a_reference_but_no_odometry() {
    let folder = data("tum/fr2_desk_mini");
    let out = dikslam(&["dataset", "info", folder.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("kind:      tum") && text.contains("frames:    3"),
        "{text}"
    );
    let dir = tempfile::tempdir().unwrap();
    let gt = dir.path().join("gt.tum");
    let out = dikslam(&[
        "dataset",
        "reference",
        folder.to_str().unwrap(),
        "-o",
        gt.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert!(Trajectory::read_tum(&gt).unwrap().len() > 3);
    let odom = dir.path().join("odom.tum");
    let out = dikslam(&[
        "dataset",
        "odometry",
        folder.to_str().unwrap(),
        "-o",
        odom.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("has no odometry"));
    assert!(!odom.exists());
}

#[test]
fn a_reader_that_goes_away_ends_the_output_quietly() {
    // `dikslam dataset info --json LOG | head -0`: the pipe closes before the first write.
    let mut child = Command::new(env!("CARGO_BIN_EXE_dikslam"))
        .args(["dataset", "info", "--json"])
        .arg(data("carmen/intel-corrected.log.gz"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
}
