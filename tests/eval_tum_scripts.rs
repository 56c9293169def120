//! TUM-script semantics (`associate.py` + `evaluate_ate.py`, `evaluate_rpe.py --fixed_delta`)
//! reproduced to 1e-6 relative; numbers in tests/data/evo/tum_scripts.json (see PROVENANCE.md).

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

/// Our statistics for the `dikslam eval` arguments of one entry.
fn run(args: &str) -> ErrorStats {
    let gt = Trajectory::read_tum(&data("freiburg1_xyz-groundtruth.txt")).unwrap();
    let est = Trajectory::read_tum(&data("freiburg1_xyz-rgbdslam.txt")).unwrap();
    let words: Vec<&str> = args.split_whitespace().collect();
    let mut association = AssociationOptions::evo();
    let mut alignment = Alignment::None;
    let mut relation = Relation::Translation;
    let mut options = RpeOptions::default();
    let mut k = 1;
    while k < words.len() {
        let value = words.get(k + 1).copied().unwrap_or("");
        match words[k] {
            "--assoc" if value == "tum" => association = AssociationOptions::tum(),
            "--align" => alignment = value.parse().unwrap(),
            "--relation" => relation = value.parse().unwrap(),
            "--delta" => options.delta = value.parse().unwrap(),
            "--delta-unit" => options.unit = value.parse::<DeltaUnit>().unwrap(),
            "--tum-fixed-delta" => {
                options.selection = PairSelection::TumFixedDelta;
                k += 1;
                continue;
            }
            other => panic!("argument {other} not understood in `{args}`"),
        }
        k += 2;
    }
    if words[0] == "ate" {
        let o = AteOptions {
            association,
            alignment,
            relation,
        };
        ate(&gt, &est, &o).unwrap().stats
    } else {
        options.association = association;
        options.alignment = alignment;
        options.relation = relation;
        rpe(&gt, &est, &options).unwrap().stats
    }
}

#[test]
fn every_tum_script_entry_is_reproduced() {
    let text = std::fs::read_to_string(data("tum_scripts.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let results = v["results"].as_object().unwrap();
    assert_eq!(results.len(), 7);
    for (name, entry) in results {
        let ours = run(entry["args"].as_str().unwrap());
        let want = &entry["stats"];
        for (key, value) in [
            ("rmse", ours.rmse),
            ("mean", ours.mean),
            ("median", ours.median),
            ("std", ours.std),
            ("min", ours.min),
            ("max", ours.max),
            ("sse", ours.sse),
        ] {
            let w = want[key].as_f64().unwrap();
            assert!(
                ((value - w) / w).abs() <= 1e-6,
                "{name} {key}: ours {value}, script {w}"
            );
        }
        assert_eq!(ours.pairs as u64, want["pairs"].as_u64().unwrap(), "{name}");
    }
}
