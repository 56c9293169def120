//! The bundled TUM RGB-D mini folder: association, lazy decoding, ground truth, bad lists.

use dikslam::datasets::{self, Dataset, DatasetError, Format, TumFolder};
use std::path::{Path, PathBuf};

fn mini() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/tum/fr2_desk_mini")
}

/// A writable copy of the mini folder.
fn copy_mini(to: &Path) {
    for sub in ["rgb", "depth"] {
        std::fs::create_dir_all(to.join(sub)).unwrap();
        for e in std::fs::read_dir(mini().join(sub)).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), to.join(sub).join(e.file_name())).unwrap();
        }
    }
    for f in ["rgb.txt", "depth.txt", "groundtruth.txt"] {
        std::fs::copy(mini().join(f), to.join(f)).unwrap();
    }
}

#[test]
fn mini_folder_yields_three_rgbd_frames_and_a_groundtruth() {
    let ds = datasets::open(&mini(), Format::Auto).unwrap();
    let info = ds.info().unwrap();
    assert_eq!((info.kind.as_str(), info.frames), ("tum", 3));
    assert!(info.has_reference);
    let cfg = ds.sensor_config();
    assert_eq!(
        (cfg.camera.fx, cfg.camera.cx, cfg.camera.cy),
        (525.0, 319.5, 239.5)
    );
    let frames: Vec<_> = ds.frames().unwrap().collect::<Result<_, _>>().unwrap();
    let stamps: Vec<f64> = frames.iter().map(|f| f.stamp).collect();
    assert_eq!(
        stamps,
        vec![1311868174.699578, 1311868174.731625, 1311868174.76768]
    );
    for f in &frames {
        assert_eq!(f.rgb.as_ref().unwrap().dimensions(), (640, 480));
        let d = f.depth.as_ref().unwrap();
        assert_eq!((d.width, d.height, d.depth_scale), (640, 480, 5000.0));
        // Real 16-bit depth: readings above 255 raw units (5 cm) and plausible desk ranges.
        let valid: Vec<u16> = d.raw.iter().copied().filter(|&v| v > 0).collect();
        assert!(valid.len() > 100_000, "{} valid pixels", valid.len());
        assert!(valid.iter().any(|&v| v > 255));
        assert!(f.odometry.is_none() && f.scan.is_none());
    }
    let gt = ds.reference().unwrap().unwrap();
    let gt_lines = std::fs::read_to_string(mini().join("groundtruth.txt"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .count();
    assert_eq!(gt.len(), gt_lines);
    assert!(ds.odometry().unwrap().is_none());
}

#[test]
fn images_are_decoded_only_when_the_iterator_reaches_them() {
    let dir = tempfile::tempdir().unwrap();
    copy_mini(dir.path());
    std::fs::write(dir.path().join("rgb/1311868174.731625.png"), b"not a png").unwrap();
    let ds = TumFolder::open(dir.path()).unwrap();
    let mut frames = ds.frames().unwrap();
    assert!(frames.next().unwrap().is_ok());
    let err = frames.next().unwrap().unwrap_err();
    assert!(
        matches!(err, DatasetError::Sensor { index: 1, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("1311868174.731625.png"), "{err}");
    assert!(frames.next().unwrap().is_ok());
}

#[test]
fn bad_rgb_list_lines_are_errors_with_their_line() {
    let dir = tempfile::tempdir().unwrap();
    copy_mini(dir.path());
    let rgb = std::fs::read_to_string(mini().join("rgb.txt")).unwrap();
    for (bad, want) in [
        (
            rgb.replace("1311868174.731625 rgb", "1311868174.7316x25 rgb"),
            "not a finite number",
        ),
        (rgb.replace(" rgb/1311868174.731625.png", ""), "fields"),
        (
            rgb.replace("rgb/1311868174.731625.png", "rgb/gone.png"),
            "does not exist",
        ),
    ] {
        std::fs::write(dir.path().join("rgb.txt"), bad).unwrap();
        let err = TumFolder::open(dir.path()).unwrap_err();
        assert_eq!(err.line(), Some(5), "{err}");
        assert!(err.to_string().contains(want), "{err}");
    }
}

#[test]
fn unpaired_images_are_left_out_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    copy_mini(dir.path());
    // Move the last depth image 0.05 s away from its rgb partner.
    let depth = std::fs::read_to_string(mini().join("depth.txt")).unwrap();
    let depth = depth.replace("1311868174.751101 depth", "1311868174.817680 depth");
    std::fs::write(dir.path().join("depth.txt"), depth).unwrap();
    let ds = TumFolder::open(dir.path()).unwrap();
    assert_eq!(ds.len(), 2);
    let info = ds.info();
    assert!(
        info.notes.iter().any(|n| n.contains("1 rgb and 1 depth")),
        "{:?}",
        info.notes
    );
}

#[test]
fn a_folder_with_rgb_only_gives_rgb_frames_and_accelerometer_is_read() {
    let dir = tempfile::tempdir().unwrap();
    copy_mini(dir.path());
    std::fs::remove_file(dir.path().join("depth.txt")).unwrap();
    std::fs::write(
        dir.path().join("accelerometer.txt"),
        "# accelerometer data\n1311868174.70 0.0 -9.0 1.0\n1311868174.90 0.0 -10.0 1.0\n1311868175.90 5.0 5.0 5.0\n",
    )
    .unwrap();
    let ds = TumFolder::open(dir.path()).unwrap();
    assert_eq!(ds.len(), 3);
    let f = ds.frame(0).unwrap();
    assert!(f.rgb.is_some() && f.depth.is_none());
    assert_eq!(ds.accelerometer().unwrap().len(), 3);
    assert_eq!(ds.initial_acceleration(0.5), Some([0.0, -9.5, 1.0]));
}
