//! `dikslam signature` end to end on real TUM frames: Dis and Sim_abs per signature kind.

use std::path::{Path, PathBuf};
use std::process::Command;

fn frame(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/tum/fr2_desk_mini/rgb")
        .join(name)
}

/// Runs `dikslam signature A B --json [extra…]` and returns its JSON.
fn signature(a: &Path, b: &Path, extra: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_dikslam"))
        .arg("signature")
        .arg(a)
        .arg(b)
        .arg("--json")
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn the_colour_signature_sees_through_a_brightness_change_better_than_the_grey_one() {
    let a = frame("1311868174.699578.png");
    let later = frame("1311868174.767680.png");
    // §14.6's "+10 %": brightness +25.5, contrast 1.1 about mid-grey.
    let mut img = image::open(&a).unwrap().to_rgb8();
    for v in img.iter_mut() {
        *v = (1.1 * (f64::from(*v) - 128.0) + 128.0 + 25.5)
            .round()
            .clamp(0.0, 255.0) as u8;
    }
    let dir = tempfile::tempdir().unwrap();
    let bright = dir.path().join("bright.png");
    img.save(&bright).unwrap();
    for kind in ["log_colour_phase", "log_colour", "grey"] {
        let same = signature(&a, &a, &["--kind", kind]);
        assert_eq!(same["dis"], 0.0, "{kind}");
        assert_eq!(same["sim_abs"], 1000.0, "{kind}");
        assert!(
            signature(&a, &later, &["--kind", kind])["dis"]
                .as_f64()
                .unwrap()
                > 0.0
        );
    }
    let sim = |kind: &str| {
        signature(&a, &bright, &["--kind", kind])["sim_abs"]
            .as_f64()
            .unwrap()
    };
    let (colour, grey) = (sim("log_colour"), sim("grey"));
    assert!(colour > grey, "log_colour {colour} vs grey {grey}");
    assert_eq!(
        signature(&a, &bright, &[])["sim_abs"].as_f64(),
        Some(colour)
    );
}

#[test]
fn the_default_signature_tells_a_real_frame_from_its_mirror() {
    let a = frame("1311868174.699578.png");
    let img = image::open(&a).unwrap().to_rgb8();
    let mirror = image::imageops::flip_horizontal(&img);
    let dir = tempfile::tempdir().unwrap();
    let flipped = dir.path().join("mirror.png");
    mirror.save(&flipped).unwrap();
    let dis = |args: &[&str]| signature(&a, &flipped, args)["dis"].as_f64().unwrap();
    let (magnitudes, default) = (dis(&["--kind", "log_colour"]), dis(&[]));
    assert!(magnitudes < 1e-3, "log_colour Dis {magnitudes}");
    assert!(default > 1.0, "log_colour_phase Dis {default}");
    let later = frame("1311868174.767680.png");
    assert!(default > signature(&a, &later, &[])["dis"].as_f64().unwrap());
}

#[test]
fn an_unknown_kind_is_refused_by_name() {
    let a = frame("1311868174.699578.png");
    let out = Command::new(env!("CARGO_BIN_EXE_dikslam"))
        .args(["signature", a.to_str().unwrap(), a.to_str().unwrap()])
        .args(["--kind", "sepia"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("sepia"));
}
