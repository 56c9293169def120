//! `dikslam filter` end to end on a real TUM frame: the filtered image, the masks and the report,
//! with §4's global highlight threshold and with the local test, and a refused input.

use std::path::{Path, PathBuf};
use std::process::Command;

fn frame() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/tum/fr2_desk_mini/rgb/1311868174.699578.png")
}

fn filter(input: &Path, dir: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dikslam"))
        .arg("filter")
        .arg(input)
        .arg("-o")
        .arg(dir.join("out.png"))
        .arg("--masks")
        .arg(dir.join("masks"))
        .arg("--json")
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn the_filters_write_the_image_its_masks_and_a_report_that_agree() {
    for extra in [&[][..], &["--local-highlights"][..]] {
        let dir = tempfile::tempdir().unwrap();
        let out = filter(&frame(), dir.path(), extra);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(
            (report["width"].as_u64(), report["height"].as_u64()),
            (Some(640), Some(480))
        );
        let filtered = image::open(dir.path().join("out.png")).unwrap().to_rgb8();
        assert_eq!(filtered.dimensions(), (640, 480));
        for (name, key) in [
            ("shadow", "shadow_masked_px"),
            ("highlight", "highlight_masked_px"),
        ] {
            let mask = image::open(dir.path().join("masks").join(format!("{name}.png")))
                .unwrap()
                .to_luma8();
            assert_eq!(mask.dimensions(), (640, 480));
            assert!(mask.iter().all(|&v| v == 0 || v == 255));
            let masked = mask.iter().filter(|&&v| v == 255).count() as u64;
            assert_eq!(Some(masked), report[key].as_u64(), "{name} {extra:?}");
        }
    }
}

#[test]
fn a_file_that_is_not_an_image_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("not.png");
    std::fs::write(&bad, b"not an image").unwrap();
    let out = filter(&bad, dir.path(), &[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not.png"), "{err}");
    assert!(!dir.path().join("out.png").exists());
}
