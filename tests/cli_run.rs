//! `dikslam run --preset P --config FILE`: the file's keys are written over the preset, and a
//! file with an unknown key is refused by the key's name before anything is written.

use std::path::Path;
use std::process::{Command, Output};

const TUM: &str = "tests/data/tum/fr2_desk_mini";

fn run(out: &Path, preset: &str, config: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dikslam"))
        .args(["run", TUM, "--preset", preset, "--config"])
        .arg(config)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn a_config_file_overrides_the_preset_instead_of_replacing_it() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("lc.toml");
    std::fs::write(&config, "seed = 4\n[stages]\nloop_closure = true\n").unwrap();
    let out = dir.path().join("out");
    let done = run(&out, "baseline-mcl", &config);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let stages = &report["stages"];
    assert_eq!(stages["loop_closure"], true, "{stages}");
    for off in [
        "kidnap_recovery",
        "dynamic_cells",
        "filters",
        "depth_camera_auto",
    ] {
        assert_eq!(stages[off], false, "{off} in {stages}");
    }
}

#[test]
fn a_config_file_with_an_unknown_key_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("typo.json");
    std::fs::write(&config, r#"{"stages": {"loop_closur": true}}"#).unwrap();
    let out = dir.path().join("out");
    let done = run(&out, "dik", &config);
    assert!(!done.status.success());
    let err = String::from_utf8_lossy(&done.stderr);
    assert!(err.contains("config.stages.loop_closur"), "{err}");
    assert!(!out.exists());
}
