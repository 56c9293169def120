//! Every entry of tests/data/evo/reference.json (evo 1.38.1 on TUM fr1/xyz) reproduced by the
//! library to 1e-6 relative, with the options read from the entry's own evo command line.

use dikslam::eval::{
    Alignment, AssociationOptions, AteOptions, DeltaUnit, ErrorStats, PairSelection, Relation,
    RpeOptions, Trajectory, ate, rpe,
};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/evo")
        .join(name)
}

/// Our statistics for one evo command line (`evo_ape|evo_rpe tum GT EST [options]`).
fn run(command: &str) -> ErrorStats {
    let words: Vec<&str> = command.split_whitespace().collect();
    let gt = Trajectory::read_tum(&data(words[2])).unwrap();
    let est = Trajectory::read_tum(&data(words[3])).unwrap();
    let mut association = AssociationOptions::evo();
    let mut alignment = Alignment::None;
    let mut relation = Relation::Translation;
    let mut delta = 1.0;
    let mut unit = DeltaUnit::Frames;
    let mut selection = PairSelection::Consecutive;
    let mut k = 4;
    while k < words.len() {
        match words[k] {
            "-a" | "--align" => alignment = Alignment::Se3,
            "-as" => alignment = Alignment::Sim3,
            "--all_pairs" => selection = PairSelection::AllPairs,
            "-r" | "--pose_relation" => {
                k += 1;
                relation = words[k].parse().unwrap();
            }
            "--t_max_diff" => {
                k += 1;
                association.max_diff_s = words[k].parse().unwrap();
            }
            "--delta" => {
                k += 1;
                delta = words[k].parse().unwrap();
            }
            "--delta_unit" => {
                k += 1;
                unit = words[k].parse().unwrap();
            }
            other => panic!("option {other} not understood in `{command}`"),
        }
        k += 1;
    }
    match words[0] {
        "evo_ape" => {
            let options = AteOptions {
                association,
                alignment,
                relation,
            };
            ate(&gt, &est, &options).unwrap().stats
        }
        "evo_rpe" => {
            let options = RpeOptions {
                association,
                alignment,
                relation,
                delta,
                unit,
                selection,
                ..RpeOptions::default()
            };
            rpe(&gt, &est, &options).unwrap().stats
        }
        other => panic!("unknown tool {other}"),
    }
}

fn reference() -> serde_json::Value {
    let text = std::fs::read_to_string(data("reference.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn check(name: &str) {
    let reference = reference();
    let entry = &reference["results"][name];
    let command = entry["command"].as_str().unwrap();
    let ours = run(command);
    let mut report = Vec::new();
    for (key, value) in [
        ("rmse", ours.rmse),
        ("mean", ours.mean),
        ("median", ours.median),
        ("std", ours.std),
        ("min", ours.min),
        ("max", ours.max),
        ("sse", ours.sse),
    ] {
        let evo = entry["stats"][key].as_f64().unwrap();
        let rel = ((value - evo) / evo).abs();
        report.push(format!(
            "{key}: ours {value:.17e} evo {evo:.17e} rel {rel:.2e}"
        ));
        assert!(
            rel <= 1e-6,
            "{name} {key}: ours {value} evo {evo} (rel {rel:e})"
        );
    }
    // evo prints no pair count; rmse² · pairs = sse pins it down.
    let evo_pairs =
        entry["stats"]["sse"].as_f64().unwrap() / entry["stats"]["rmse"].as_f64().unwrap().powi(2);
    assert_eq!(ours.pairs, evo_pairs.round() as usize, "{name}");
    println!("{name} ({} pairs)\n  {}", ours.pairs, report.join("\n  "));
}

#[test]
fn every_reference_entry_has_a_test() {
    let reference = reference();
    let mut names: Vec<&String> = reference["results"].as_object().unwrap().keys().collect();
    names.sort();
    let tested = [
        "ape_fr1xyz_rgbdslam_noalign",
        "ape_fr1xyz_rgbdslam_rot_deg",
        "ape_fr1xyz_rgbdslam_tmax0.01",
        "ape_fr1xyz_rgbdslam_tmax0.02",
        "rpe_fr1xyz_rgbdslam_0.1m_allpairs",
        "rpe_fr1xyz_rgbdslam_1f",
        "rpe_fr1xyz_rgbdslam_1f_rot_deg",
        "rpe_fr1xyz_rgbdslam_30f",
    ];
    assert_eq!(names, tested);
}

#[test]
fn ape_not_aligned() {
    check("ape_fr1xyz_rgbdslam_noalign");
}

#[test]
fn ape_rotation_angle_degrees_se3_aligned() {
    check("ape_fr1xyz_rgbdslam_rot_deg");
}

#[test]
fn ape_se3_aligned_window_0_01() {
    check("ape_fr1xyz_rgbdslam_tmax0.01");
}

#[test]
fn ape_se3_aligned_window_0_02() {
    check("ape_fr1xyz_rgbdslam_tmax0.02");
}

#[test]
fn rpe_one_frame_translation() {
    check("rpe_fr1xyz_rgbdslam_1f");
}

#[test]
fn rpe_one_frame_rotation_degrees() {
    check("rpe_fr1xyz_rgbdslam_1f_rot_deg");
}

#[test]
fn rpe_thirty_frames_translation() {
    check("rpe_fr1xyz_rgbdslam_30f");
}

#[test]
fn rpe_ten_centimetres_all_pairs() {
    check("rpe_fr1xyz_rgbdslam_0.1m_allpairs");
}
