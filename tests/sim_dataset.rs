//! The simulator's dataset folders: written by `sim::writer`, read back by `datasets::open`,
//! deterministic for a seed.

use dikslam::datasets::{self, Format};
use dikslam::sim::{Scenario, ScenarioKind, SimOptions, writer::write_run};
use std::collections::BTreeMap;
use std::path::Path;

fn small(seed: u64, frames: usize) -> SimOptions {
    SimOptions {
        seed,
        frames: Some(frames),
        ..SimOptions::default()
    }
}

fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

#[test]
fn a_written_folder_reads_back_with_odometry_scans_and_truth() {
    let dir = tempfile::tempdir().unwrap();
    let run = Scenario::new(ScenarioKind::Kidnap, &small(3, 4)).unwrap();
    let summary = write_run(&run, dir.path(), &mut |_, _| {}).unwrap();
    assert_eq!(summary.frames, 4);
    assert_eq!(datasets::detect(dir.path()).unwrap(), Format::Sim);
    let ds = datasets::open(dir.path(), Format::Auto).unwrap();
    assert_eq!(ds.sensor_config(), run.sensor_config());
    let info = ds.info().unwrap();
    assert_eq!((info.kind.as_str(), info.frames), ("sim", 4));
    let frames: Vec<_> = ds.frames().unwrap().map(|f| f.unwrap()).collect();
    let originals: Vec<_> = run.frames().map(|f| f.unwrap().frame).collect();
    for (read, orig) in frames.iter().zip(&originals) {
        assert!(read.odometry.is_some() && read.scan.is_some());
        assert_eq!(read.rgb, orig.rgb);
        assert_eq!(read.depth, orig.depth);
        let (a, b) = (read.scan.as_ref().unwrap(), orig.scan.as_ref().unwrap());
        assert_eq!(a.len(), b.len());
        for (x, y) in a.ranges_m.iter().zip(&b.ranges_m) {
            assert!(x.is_some() == y.is_some());
            if let (Some(x), Some(y)) = (x, y) {
                assert!((x - y).abs() < 1e-3);
            }
        }
        let (p, q) = (read.odometry.unwrap().pose, orig.odometry.unwrap().pose);
        assert!(p.distance(&q) < 1e-5);
    }
    assert_eq!(ds.reference().unwrap().unwrap().len(), 4);
    assert_eq!(ds.odometry().unwrap().unwrap().len(), 4);
    let folder = datasets::SimFolder::open(dir.path()).unwrap();
    let (read, truth) = (folder.truth().unwrap(), run.truth());
    assert_eq!((read.scenario, read.frames), (truth.scenario, truth.frames));
    assert_eq!(read.kidnaps.len(), truth.kidnaps.len());
    for (a, b) in read.kidnaps.iter().zip(&truth.kidnaps) {
        assert_eq!(a.frame_index, b.frame_index);
        assert!(a.after.distance(&b.after) < 1e-9 && a.before.distance(&b.before) < 1e-9);
    }
    assert_eq!(
        folder.world().unwrap().objects.len(),
        run.world().objects.len()
    );
    assert_eq!(folder.base_reference().unwrap().len(), 4);
}

#[test]
fn the_same_seed_gives_identical_files_and_another_seed_does_not() {
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    for (dir, seed) in [(&a, 5), (&b, 5), (&c, 6)] {
        let run = Scenario::new(ScenarioKind::Static, &small(seed, 3)).unwrap();
        write_run(&run, dir.path(), &mut |_, _| {}).unwrap();
    }
    let (fa, fb, fc) = (files(a.path()), files(b.path()), files(c.path()));
    assert!(fa.len() > 15);
    assert_eq!(fa, fb);
    assert_eq!(fa.keys().collect::<Vec<_>>(), fc.keys().collect::<Vec<_>>());
    assert_ne!(fa["rgb/0.100000.png"], fc["rgb/0.100000.png"]);
    assert_ne!(fa["odometry.txt"], fc["odometry.txt"]);
}
