//! Black-box tests of `dikslam eval`: the binary, the bundled evo reference data, real files.

use std::path::{Path, PathBuf};
use std::process::Command;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/evo")
        .join(name)
}

fn dikslam(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dikslam"))
        .args(args)
        .output()
        .unwrap()
}

fn reference_stats(name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(data("reference.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["results"][name]["stats"].clone()
}

fn assert_matches_reference(stdout: &[u8], name: &str, pairs: u64) {
    let text = String::from_utf8(stdout.to_vec()).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "one JSON object: {text}");
    let ours: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    let keys: Vec<&String> = ours.as_object().unwrap().keys().collect();
    assert_eq!(keys.len(), 8, "{text}");
    let evo = reference_stats(name);
    for key in ["rmse", "mean", "median", "std", "min", "max", "sse"] {
        let (a, b) = (ours[key].as_f64().unwrap(), evo[key].as_f64().unwrap());
        assert!(((a - b) / b).abs() <= 1e-6, "{name} {key}: {a} vs evo {b}");
    }
    assert_eq!(ours["pairs"].as_u64().unwrap(), pairs);
}

#[test]
fn ate_json_reproduces_evo_ape_with_alignment() {
    let gt = data("freiburg1_xyz-groundtruth.txt");
    let est = data("freiburg1_xyz-rgbdslam.txt");
    let out = dikslam(&[
        "eval",
        "ate",
        gt.to_str().unwrap(),
        est.to_str().unwrap(),
        "--align",
        "se3",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_matches_reference(&out.stdout, "ape_fr1xyz_rgbdslam_tmax0.01", 785);
}

#[test]
fn rpe_json_reproduces_evo_rpe_all_pairs() {
    let gt = data("freiburg1_xyz-groundtruth.txt");
    let est = data("freiburg1_xyz-rgbdslam.txt");
    let out = dikslam(&[
        "eval",
        "rpe",
        gt.to_str().unwrap(),
        est.to_str().unwrap(),
        "--delta",
        "0.1",
        "--delta-unit",
        "m",
        "--all-pairs",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_matches_reference(&out.stdout, "rpe_fr1xyz_rgbdslam_0.1m_allpairs", 728);
}

#[test]
fn plot_writes_an_svg_and_text_output_names_the_alignment() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("ate.svg");
    let gt = data("freiburg1_xyz-groundtruth.txt");
    let est = data("freiburg1_xyz-rgbdslam.txt");
    let out = dikslam(&[
        "eval",
        "ate",
        gt.to_str().unwrap(),
        est.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("(not aligned)") && text.contains("rmse"),
        "{text}"
    );
    let svg = std::fs::read_to_string(svg).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("</svg>"));
}

#[test]
fn bad_files_fail_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let good = data("freiburg1_xyz-groundtruth.txt");
    let malformed = dir.path().join("bad.txt");
    std::fs::write(
        &malformed,
        "# header\n1 0 0 0 0 0 0 1\n2 0 0 zero 0 0 0 1\n",
    )
    .unwrap();
    let empty = dir.path().join("empty.txt");
    std::fs::write(&empty, "# nothing here\n").unwrap();
    let far = dir.path().join("far.txt");
    std::fs::write(&far, "5 0 0 0 0 0 0 1\n6 0 0 0 0 0 0 1\n").unwrap();
    let missing = dir.path().join("missing.txt");
    let cases = [
        (malformed.clone(), "line 3"),
        (empty, "empty"),
        (far, "no matching time stamps"),
        (missing, "missing.txt"),
    ];
    for (est, needle) in cases {
        let out = dikslam(&["eval", "ate", good.to_str().unwrap(), est.to_str().unwrap()]);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{needle}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // The same malformed file is usable when bad lines are skipped (one pose left: no overlap).
    let out = dikslam(&[
        "eval",
        "ate",
        good.to_str().unwrap(),
        malformed.to_str().unwrap(),
        "--skip-malformed",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no matching time stamps"), "{err}");
}
