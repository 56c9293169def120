//! CARMEN laser logs (plain or gzip), as the "corrected" Radish logs are distributed.
//!
//! The reader keeps the corrected poses of the scan lines apart as the reference trajectory and
//! gives frames only the raw odometry reconstructed from the re-anchored ODOM lines
//! (see `raw_odometry`), so no ground truth reaches the engine.

mod lines;
mod raw_odometry;

use super::text::NumberedLines;
use super::{Dataset, DatasetError, DatasetInfo};
use crate::eval::Trajectory;
use crate::geometry::Pose2;
use crate::sensors::{Frame, LidarConfig, Odometry, Scan, SensorConfig};
use lines::{LaserKind, LaserLine, Record};
use raw_odometry::{RawOdometry, Step};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Readings this close to the log's largest reading are the sensor's "no return" value.
pub const NO_RETURN_MARGIN_M: f32 = 0.5;
/// Readings below this are not real returns (a zero is an error code of the scanner).
pub const RANGE_MIN_M: f32 = 0.01;

/// Where the scan times come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeSource {
    /// Every scan timestamp is > 0 and they strictly increase: scan k's time is its timestamp.
    Timestamps,
    /// Otherwise scan k's time is k seconds.
    ScanIndex,
}

/// A parsed CARMEN log: scans, reconstructed raw odometry, and the reference kept apart.
#[derive(Debug, Clone)]
pub struct CarmenLog {
    path: PathBuf,
    sensors: SensorConfig,
    scans: Vec<Scan>,
    stamps: Vec<f64>,
    /// How long the recording lasted by its own clock, when its timestamps can tell.
    recorded_s: Option<f64>,
    odometry: RawOdometry,
    reference: Vec<Pose2>,
    time_source: TimeSource,
    laser_kind: LaserKind,
    max_reading_m: f32,
    odom_lines: usize,
    skipped_lines: usize,
    ignored_laser_lines: usize,
}

/// A scan line with the line number it came from.
struct NumberedLaser {
    line: usize,
    laser: LaserLine,
}

/// What a single pass over the file collects.
#[derive(Default)]
struct Collected {
    events: Vec<Event>,
    flaser: Vec<NumberedLaser>,
    robotlaser: Vec<NumberedLaser>,
    odom_lines: usize,
    skipped_lines: usize,
}

enum Event {
    Odom(Pose2),
    Laser(LaserKind),
}

impl CarmenLog {
    /// Reads a log file, plain or gzip-compressed (recognised by its magic bytes).
    pub fn open(path: &Path) -> Result<Self, DatasetError> {
        Self::from_lines(NumberedLines::open(path)?)
    }

    /// Reads a log from any byte source (uncompressed); `name` is used in errors.
    pub fn from_reader(reader: impl Read + 'static, name: &Path) -> Result<Self, DatasetError> {
        Self::from_lines(NumberedLines::from_reader(reader, name))
    }

    fn from_lines(mut lines: NumberedLines) -> Result<Self, DatasetError> {
        let path = lines.path().to_path_buf();
        let mut c = Collected::default();
        for item in &mut lines {
            let (number, text) = item?;
            match lines::parse_line(&text).map_err(|r| DatasetError::parse(&path, number, r))? {
                Record::Odom(p) => {
                    c.odom_lines += 1;
                    c.events.push(Event::Odom(p));
                }
                Record::Laser(laser) => {
                    c.events.push(Event::Laser(laser.kind));
                    let list = match laser.kind {
                        LaserKind::Flaser => &mut c.flaser,
                        LaserKind::RobotLaser1 => &mut c.robotlaser,
                    };
                    list.push(NumberedLaser {
                        line: number,
                        laser,
                    });
                }
                Record::Skipped => c.skipped_lines += 1,
            }
        }
        Self::assemble(path, c)
    }

    fn assemble(path: PathBuf, c: Collected) -> Result<Self, DatasetError> {
        // FLASER is the classic front laser; ROBOTLASER1 is used only by logs without it.
        let (kind, lasers, ignored) = if !c.flaser.is_empty() {
            (LaserKind::Flaser, c.flaser, c.robotlaser.len())
        } else {
            (LaserKind::RobotLaser1, c.robotlaser, 0)
        };
        let first = lasers
            .first()
            .ok_or_else(|| DatasetError::invalid(&path, "no FLASER or ROBOTLASER1 scan lines"))?;
        let (angle_min, increment, beams) = (
            first.laser.angle_min_rad,
            first.laser.angle_increment_rad,
            first.laser.ranges_m.len(),
        );
        for l in &lasers {
            let same = l.laser.ranges_m.len() == beams
                && (l.laser.angle_min_rad - angle_min).abs() < 1e-9
                && (l.laser.angle_increment_rad - increment).abs() < 1e-12;
            if !same {
                return Err(DatasetError::parse(
                    &path,
                    l.line,
                    format!(
                        "scan has {} beams from {} rad step {} rad; the log's first scan (line {}) has {beams} from {angle_min} rad step {increment} rad",
                        l.laser.ranges_m.len(),
                        l.laser.angle_min_rad,
                        l.laser.angle_increment_rad,
                        first.line
                    ),
                ));
            }
        }

        let max_reading_m = lasers
            .iter()
            .flat_map(|l| l.laser.ranges_m.iter().copied())
            .fold(f32::MIN, f32::max);
        let no_return_from_m = max_reading_m - NO_RETURN_MARGIN_M;
        if no_return_from_m <= RANGE_MIN_M {
            return Err(DatasetError::invalid(
                &path,
                format!("the largest reading is {max_reading_m} m: no usable ranges"),
            ));
        }
        let lidar = LidarConfig {
            angle_min_rad: angle_min,
            angle_max_rad: angle_min + (beams - 1) as f64 * increment,
            angle_increment_rad: increment,
            range_min_m: RANGE_MIN_M,
            range_max_m: no_return_from_m,
            // The anchor ODOM lines equal the scan poses, so odometry and scans describe the
            // same point of the robot: the laser sits on the odometry origin.
            mount: Pose2::identity(),
        };
        let sensors = SensorConfig {
            lidar: Some(lidar),
            ..SensorConfig::default()
        };

        let mut scans = Vec::with_capacity(lasers.len());
        let mut reference = Vec::with_capacity(lasers.len());
        let mut timestamps = Vec::with_capacity(lasers.len());
        for l in &lasers {
            let raw: Vec<f32> = l
                .laser
                .ranges_m
                .iter()
                .map(|&r| {
                    if r >= no_return_from_m {
                        f32::INFINITY
                    } else {
                        r
                    }
                })
                .collect();
            let scan = Scan::new(
                lidar.angle_min_rad,
                lidar.angle_max_rad,
                lidar.angle_increment_rad,
                lidar.range_min_m,
                lidar.range_max_m,
                &raw,
            )
            .map_err(|e| DatasetError::parse(&path, l.line, e.to_string()))?;
            scans.push(scan);
            reference.push(l.laser.pose);
            timestamps.push(l.laser.timestamp);
        }
        let (stamps, time_source) = scan_times(&timestamps);
        let recorded_s = recorded_span_s(&timestamps);

        let steps = c.events.iter().filter_map(|e| match e {
            Event::Odom(p) => Some(Step::Odom(*p)),
            Event::Laser(k) if *k == kind => Some(Step::Scan),
            Event::Laser(_) => None,
        });
        let odometry = raw_odometry::reconstruct(steps);

        Ok(Self {
            path,
            sensors,
            scans,
            stamps,
            recorded_s,
            odometry,
            reference,
            time_source,
            laser_kind: kind,
            max_reading_m,
            odom_lines: c.odom_lines,
            skipped_lines: c.skipped_lines,
            ignored_laser_lines: ignored,
        })
    }

    /// The sensor configuration the frames are valid for (the lidar matches the scans).
    pub fn sensor_config(&self) -> SensorConfig {
        self.sensors
    }

    /// Number of scans (= frames).
    pub fn len(&self) -> usize {
        self.scans.len()
    }

    /// Whether the log has no scans (never true for a log that opened).
    pub fn is_empty(&self) -> bool {
        self.scans.is_empty()
    }

    /// Which clock the scan times follow.
    pub fn time_source(&self) -> TimeSource {
        self.time_source
    }

    /// The scan times, in seconds (see [`TimeSource`]).
    pub fn stamps(&self) -> &[f64] {
        &self.stamps
    }

    /// Intervals k (scan k to scan k+1) that had no odometry and got a zero increment.
    pub fn intervals_without_odometry(&self) -> &[usize] {
        &self.odometry.intervals_without_odometry
    }

    /// The largest reading of the log, in metres; readings within 0.5 m of it are no return.
    pub fn max_reading_m(&self) -> f32 {
        self.max_reading_m
    }

    /// The corrected scan poses at the scan times: the reference, never given to frames.
    pub fn reference_poses(&self) -> Vec<(f64, Pose2)> {
        self.stamps
            .iter()
            .copied()
            .zip(self.reference.iter().copied())
            .collect()
    }

    /// The reconstructed raw odometry at the scan times.
    pub fn odometry_poses(&self) -> Vec<(f64, Pose2)> {
        self.stamps
            .iter()
            .copied()
            .zip(self.odometry.poses.iter().copied())
            .collect()
    }

    /// Frame k: its time, raw odometry and scan. A frame reached by an interval without
    /// odometry has none: its zero increment is a gap, not a robot standing still.
    pub fn frame(&self, k: usize) -> Result<Frame, DatasetError> {
        let sensor = |source| DatasetError::Sensor {
            path: self.path.clone(),
            index: k,
            source,
        };
        let (Some(&stamp), Some(p), Some(scan)) = (
            self.stamps.get(k),
            self.odometry.poses.get(k),
            self.scans.get(k),
        ) else {
            return Err(DatasetError::invalid(
                &self.path,
                format!("frame {k} is past the last of {}", self.len()),
            ));
        };
        let gap = k > 0 && self.intervals_without_odometry().contains(&(k - 1));
        let odometry = Odometry::new(p.x, p.y, p.theta).map_err(sensor)?;
        Frame::new(
            stamp,
            (!gap).then_some(odometry),
            None,
            None,
            Some(scan.clone()),
            &self.sensors,
        )
        .map_err(sensor)
    }

    /// What the log holds, for `dikslam dataset info`.
    pub fn info(&self) -> DatasetInfo {
        let lidar = self.sensors.lidar.unwrap_or_default();
        let kind_name = match self.laser_kind {
            LaserKind::Flaser => "FLASER",
            LaserKind::RobotLaser1 => "ROBOTLASER1",
        };
        let mut notes = vec![match self.time_source {
            TimeSource::Timestamps => "scan times: the log's timestamps (all > 0, strictly increasing)".to_string(),
            TimeSource::ScanIndex => "scan times: the scan index, one second per scan (the timestamps are not all > 0 and strictly increasing)".to_string(),
        }];
        notes.push(format!(
            "odometry: raw motion reconstructed from the {} ODOM lines, which the corrector re-anchored on every corrected pose; reference: the corrected {kind_name} poses (a SLAM result, not ground truth)",
            self.odom_lines
        ));
        let gaps = self.intervals_without_odometry();
        notes.push(if gaps.is_empty() {
            "0 intervals without odometry".to_string()
        } else {
            let list: Vec<String> = gaps
                .iter()
                .map(|k| format!("scan {k} to {}", k + 1))
                .collect();
            format!(
                "{} interval(s) without odometry, given a zero increment: {}",
                gaps.len(),
                list.join(", ")
            )
        });
        if let (TimeSource::ScanIndex, Some(span)) = (self.time_source, self.recorded_s) {
            notes.push(format!(
                "recorded over {span:.1} s by the timestamps: that is the duration (and what real time means)"
            ));
        }
        if self.odometry.start_without_odometry {
            notes.push("no ODOM line before the first scan: odometry starts at the origin".into());
        }
        notes.push(format!(
            "readings >= {:.2} m (within {NO_RETURN_MARGIN_M} m of the log's largest, {} m) are no return",
            lidar.range_max_m, self.max_reading_m
        ));
        if self.ignored_laser_lines > 0 {
            notes.push(format!(
                "{} ROBOTLASER1 lines ignored: the FLASER scans are used",
                self.ignored_laser_lines
            ));
        }
        notes.push(format!(
            "{} lines of other types (PARAM, NEFF, comments, ...) skipped",
            self.skipped_lines
        ));
        DatasetInfo {
            kind: "carmen".into(),
            frames: self.len(),
            duration_s: self.recorded_s.unwrap_or_else(|| {
                self.stamps.last().unwrap_or(&0.0) - self.stamps.first().unwrap_or(&0.0)
            }),
            sensors: vec![
                format!(
                    "lidar: {} beams ({kind_name}), {:.2}° to {:.2}° step {}°",
                    self.scans.first().map_or(0, Scan::len),
                    lidar.angle_min_rad.to_degrees(),
                    lidar.angle_max_rad.to_degrees(),
                    (lidar.angle_increment_rad.to_degrees() * 1e6).round() / 1e6
                ),
                "odometry: wheel odometry (reconstructed raw)".into(),
            ],
            has_reference: true,
            notes,
        }
    }
}

impl Dataset for CarmenLog {
    fn info(&self) -> Result<DatasetInfo, DatasetError> {
        Ok(CarmenLog::info(self))
    }

    fn sensor_config(&self) -> SensorConfig {
        self.sensors
    }

    fn frames(
        &self,
    ) -> Result<Box<dyn Iterator<Item = Result<Frame, DatasetError>> + '_>, DatasetError> {
        Ok(Box::new((0..self.len()).map(|k| self.frame(k))))
    }

    fn reference(&self) -> Result<Option<Trajectory>, DatasetError> {
        Ok(Some(Trajectory::from_planar(self.reference_poses())))
    }

    fn odometry(&self) -> Result<Option<Trajectory>, DatasetError> {
        Ok(Some(Trajectory::from_planar(self.odometry_poses())))
    }
}

/// The time rule: timestamps when they are all > 0 and strictly increasing, else the index.
fn scan_times(timestamps: &[f64]) -> (Vec<f64>, TimeSource) {
    let usable = timestamps.iter().all(|&t| t > 0.0) && timestamps.windows(2).all(|w| w[1] > w[0]);
    if usable {
        (timestamps.to_vec(), TimeSource::Timestamps)
    } else {
        (
            (0..timestamps.len()).map(|k| k as f64).collect(),
            TimeSource::ScanIndex,
        )
    }
}

/// The recording's length by its timestamps, when they can tell it: all > 0, at most 1 % of
/// steps backwards and at least 99 % of them distinct (intel's clock steps back 0.1 s four
/// times in 909 scans; csail's are printed to 10⁴ s and say nothing).
fn recorded_span_s(timestamps: &[f64]) -> Option<f64> {
    let (first, last) = (*timestamps.first()?, *timestamps.last()?);
    let steps = timestamps.len().saturating_sub(1).max(1) as f64;
    let backwards = timestamps.windows(2).filter(|w| w[1] < w[0]).count() as f64;
    let repeated = timestamps.windows(2).filter(|w| w[1] == w[0]).count() as f64;
    let usable = timestamps.iter().all(|&t| t > 0.0 && t.is_finite())
        && backwards <= 0.01 * steps
        && repeated <= 0.01 * steps
        && last > first;
    usable.then_some(last - first)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(text: &str) -> Result<CarmenLog, DatasetError> {
        CarmenLog::from_reader(
            std::io::Cursor::new(text.to_string().into_bytes()),
            Path::new("t.log"),
        )
    }

    const SMALL: &str = "\
# comment
PARAM robot_frontlaser_offset 0.0 nohost 0
ODOM 0 0 0 0 0 0 1.0 h 1.0
ODOM 0.5 0 0 0 0 0 2.0 h 2.0
FLASER 3 1.0 80.0 2.0 9 9 0.5 9 9 0.5 2.0 h 2.0
ODOM 9 9 0.5 0 0 0 0 h 0
NEFF 12
ODOM 9.8775825619 9.4794255386 0.5 0 0 0 3.0 h 3.0
FLASER 3 1.5 2.5 79.6 11 9 0.4 11 9 0.4 3.0 h 3.0
SOMETHINGNEW 1 2 3
";

    #[test]
    fn frames_carry_raw_odometry_and_scans_but_not_the_reference() {
        let log = log(SMALL).unwrap();
        assert_eq!(log.len(), 2);
        assert_eq!(log.time_source(), TimeSource::Timestamps);
        assert_eq!(log.stamps(), &[2.0, 3.0]);
        let f0 = log.frame(0).unwrap();
        let f1 = log.frame(1).unwrap();
        assert_eq!(f0.odometry.unwrap().pose, Pose2::new(0.5, 0.0, 0.0));
        // One metre forward in the anchor's frame (heading 0.5) is one metre forward in raw.
        let p1 = f1.odometry.unwrap().pose;
        assert!((p1.x - 1.5).abs() < 1e-9 && p1.y.abs() < 1e-9 && p1.theta.abs() < 1e-9);
        assert_eq!(log.reference_poses()[1].1, Pose2::new(11.0, 9.0, 0.4));
        let scan = f0.scan.unwrap();
        assert_eq!(scan.ranges_m, vec![Some(1.0), None, Some(2.0)]);
        assert!((scan.angle_min_rad + std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        assert_eq!(f1.scan.unwrap().ranges_m, vec![Some(1.5), Some(2.5), None]);
        assert!(f0.rgb.is_none() && f0.depth.is_none());
    }

    #[test]
    fn unknown_lines_are_skipped_and_counted() {
        let info = log(SMALL).unwrap().info();
        assert_eq!(info.frames, 2);
        assert!(
            info.notes
                .iter()
                .any(|n| n.starts_with("4 lines of other types")),
            "{:?}",
            info.notes
        );
    }

    #[test]
    fn a_malformed_flaser_line_names_its_line() {
        let bad = SMALL.replace("FLASER 3 1.5 2.5 79.6", "FLASER 3 1.5 2.5");
        let err = log(&bad).unwrap_err();
        assert_eq!(err.line(), Some(9), "{err}");
        assert!(err.to_string().starts_with("t.log:9:"), "{err}");
        let bad = SMALL.replace("FLASER 3 1.0 80.0", "FLASER 3 1.0 oops");
        assert_eq!(log(&bad).unwrap_err().line(), Some(5));
    }

    #[test]
    fn mixed_beam_counts_are_refused() {
        let bad = SMALL.replace("FLASER 3 1.5 2.5 79.6 11", "FLASER 4 1.5 2.5 79.6 3.0 11");
        assert_eq!(log(&bad).unwrap_err().line(), Some(9));
    }

    #[test]
    fn a_log_without_scans_is_refused() {
        assert!(matches!(
            log("ODOM 0 0 0 0 0 0 1\n"),
            Err(DatasetError::Invalid { .. })
        ));
    }

    #[test]
    fn the_time_rule_falls_back_to_the_index() {
        assert_eq!(scan_times(&[1.0, 2.0, 3.0]).1, TimeSource::Timestamps);
        assert_eq!(
            scan_times(&[1.0, 1.0, 3.0]),
            (vec![0.0, 1.0, 2.0], TimeSource::ScanIndex)
        );
        assert_eq!(scan_times(&[0.0, 1.0]).1, TimeSource::ScanIndex);
        assert_eq!(scan_times(&[2.0, 1.0]).1, TimeSource::ScanIndex);
    }

    #[test]
    fn the_recording_lasts_as_its_timestamps_say_unless_they_cannot_tell() {
        let mut clock: Vec<f64> = (0..200).map(|k| 30.0 + 3.0 * f64::from(k)).collect();
        clock[100] = clock[99] - 0.1;
        assert_eq!(recorded_span_s(&clock), Some(597.0));
        clock[50] = clock[49] - 0.1;
        clock[150] = clock[149] - 0.1;
        assert_eq!(recorded_span_s(&clock), None);
        assert_eq!(recorded_span_s(&[1.13486e9; 40]), None);
        assert_eq!(recorded_span_s(&[0.0, 1.0, 2.0]), None);
        assert_eq!(recorded_span_s(&[]), None);
    }

    proptest::proptest! {
        /// Any mix of CARMEN-looking tokens gives a log or an error, never a panic.
        #[test]
        fn arbitrary_lines_never_panic(lines in proptest::collection::vec(
            proptest::collection::vec(
                proptest::sample::select(vec![
                    "FLASER", "ODOM", "ROBOTLASER1", "0", "1", "2", "3", "-1", "0.5", "80", "nan", "1e309", "x",
                ]),
                0..16,
            ),
            0..12,
        )) {
            let text: String = lines.iter().map(|l| l.join(" ") + "\n").collect();
            if let Ok(log) = log(&text) {
                for k in 0..log.len() {
                    proptest::prop_assert!(log.frame(k).is_ok());
                }
            }
        }
    }
}
