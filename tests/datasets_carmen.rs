//! The bundled CARMEN logs: counts, time rule, gaps, and raw odometry as far from the
//! reference as the data README says (a reader that leaks the reference scores centimetres).

use dikslam::datasets::Dataset;
use dikslam::datasets::carmen::{CarmenLog, TimeSource};
use dikslam::eval::{Alignment, AteOptions, ate};
use std::path::PathBuf;

fn log_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/carmen")
        .join(format!("{name}-corrected.log.gz"))
}

/// name, scans, beams, time source, ATE (m) the data README gives.
const LOGS: [(&str, usize, usize, TimeSource, f64); 7] = [
    ("intel", 910, 180, TimeSource::ScanIndex, 24.0),
    ("aces", 440, 180, TimeSource::Timestamps, 5.4),
    ("csail", 406, 361, TimeSource::ScanIndex, 5.7),
    ("freiburg-101", 292, 360, TimeSource::Timestamps, 8.6),
    ("fhw", 488, 180, TimeSource::Timestamps, 26.0),
    ("edmonton", 340, 180, TimeSource::Timestamps, 2.5),
    ("seattle", 241, 361, TimeSource::Timestamps, 2.7),
];

/// ATE RMSE (m) of the raw odometry against the reference, SE(3)-aligned, as
/// `dikslam eval ate gt.tum odom.tum --align se3` computes it.
fn odometry_ate(log: &CarmenLog) -> f64 {
    let gt = log.reference().unwrap().unwrap();
    let odom = log.odometry().unwrap().unwrap();
    let options = AteOptions {
        alignment: Alignment::Se3,
        ..AteOptions::default()
    };
    let result = ate(&gt, &odom, &options).unwrap();
    assert_eq!(result.stats.pairs, log.len());
    result.stats.rmse
}

#[test]
fn bundled_logs_match_the_data_readme() {
    for (name, scans, beams, time, ate_m) in LOGS {
        let log = CarmenLog::open(&log_path(name)).unwrap();
        assert_eq!(log.len(), scans, "{name}: scans");
        assert_eq!(
            log.frame(0).unwrap().scan.unwrap().len(),
            beams,
            "{name}: beams"
        );
        assert_eq!(log.time_source(), time, "{name}: time rule");
        let gaps: &[usize] = if name == "seattle" { &[26] } else { &[] };
        assert_eq!(log.intervals_without_odometry(), gaps, "{name}: gaps");
        let frames: Vec<_> = log.frames().unwrap().collect::<Result<_, _>>().unwrap();
        assert_eq!(frames.len(), scans, "{name}: frames");
        // The frame an interval without odometry leads to has none (a gap, not a robot that
        // stood still); every other frame has it.
        let without: Vec<usize> = (0..scans)
            .filter(|&k| frames[k].odometry.is_none())
            .collect();
        let after_gaps: Vec<usize> = gaps.iter().map(|k| k + 1).collect();
        assert_eq!(without, after_gaps, "{name}: frames without odometry");
        let reference = log.reference_poses();
        let same = frames
            .iter()
            .zip(&reference)
            .filter(|(f, (_, r))| f.odometry.is_some_and(|o| o.pose == *r))
            .count();
        assert!(
            same <= 1,
            "{name}: {same} frames carry the reference pose as odometry"
        );
        let ate = odometry_ate(&log);
        println!("{name}: raw odometry ATE {ate:.3} m (README {ate_m} m)");
        assert!(
            (ate - ate_m).abs() <= 0.25 * ate_m,
            "{name}: ATE {ate} m, the README says about {ate_m} m"
        );
    }
}

/// Real time is the recording's: intel is timed by its scan index (one second a scan, 909 s)
/// but was recorded over 2651 s; csail's timestamps are too coarse to say.
#[test]
fn the_duration_is_the_recording_s_where_its_timestamps_tell_it() {
    let intel = CarmenLog::open(&log_path("intel")).unwrap().info();
    assert!(
        (intel.duration_s - 2650.863).abs() < 1e-3,
        "{}",
        intel.duration_s
    );
    assert!(
        intel
            .notes
            .iter()
            .any(|n| n.starts_with("recorded over 2650.9 s"))
    );
    let csail = CarmenLog::open(&log_path("csail")).unwrap().info();
    assert_eq!(csail.duration_s, 405.0);
    let aces = CarmenLog::open(&log_path("aces")).unwrap();
    let stamps = aces.stamps();
    assert_eq!(aces.info().duration_s, stamps[stamps.len() - 1] - stamps[0]);
}

#[test]
fn a_truncated_gzip_log_is_an_error() {
    let bytes = std::fs::read(log_path("edmonton")).unwrap();
    for keep in [bytes.len() / 2, bytes.len() - 4] {
        let dir = tempfile::tempdir().unwrap();
        let cut = dir.path().join("cut.log.gz");
        std::fs::write(&cut, &bytes[..keep]).unwrap();
        let err = CarmenLog::open(&cut).unwrap_err();
        assert!(
            matches!(err, dikslam::datasets::DatasetError::Corrupt { .. }),
            "{keep} bytes: {err}"
        );
    }
}

#[test]
fn a_plain_log_reads_like_its_gzip() {
    use std::io::Read;
    let mut text = Vec::new();
    flate2::read::GzDecoder::new(std::fs::File::open(log_path("seattle")).unwrap())
        .read_to_end(&mut text)
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("seattle.log");
    std::fs::write(&plain, text).unwrap();
    let a = CarmenLog::open(&plain).unwrap();
    let b = CarmenLog::open(&log_path("seattle")).unwrap();
    assert_eq!(a.odometry_poses(), b.odometry_poses());
    assert_eq!(a.frame(100).unwrap(), b.frame(100).unwrap());
}
