//! TUM trajectory files (`t tx ty tz qx qy qz qw`, camera-to-world): reading, writing, planar input.

use crate::geometry::{Pose2, Pose3};
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// One pose of a trajectory with its time stamp in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedPose {
    pub stamp: f64,
    pub pose: Pose3,
}

/// A sequence of stamped poses, in file order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    pub poses: Vec<TimedPose>,
}

/// What the reader does with a line that is not a valid pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MalformedLines {
    /// Refuse the file, naming the first bad line.
    #[default]
    Error,
    /// Leave the line out and go on.
    Skip,
}

/// Why a trajectory file could not be read or written.
#[derive(Debug, Error)]
pub enum TrajectoryError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("line {line}: {reason}")]
    Malformed { line: usize, reason: String },
    #[error("{path}: {source}")]
    InFile {
        path: PathBuf,
        #[source]
        source: Box<TrajectoryError>,
    },
}

/// Quaternions whose squared norm is this close to 1 are kept bit for bit, so files round-trip.
const UNIT_NORM_TOLERANCE: f64 = 1e-12;

impl Trajectory {
    /// Parses TUM text: `#` comments and blank lines are skipped; fields are separated by
    /// whitespace or commas; a line with a field count other than 8, an unparsable or
    /// non-finite number, or a zero quaternion is malformed.
    pub fn parse_tum(text: &str, policy: MalformedLines) -> Result<Self, TrajectoryError> {
        let mut poses = Vec::new();
        for (index, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            match parse_line(line) {
                Ok(pose) => poses.push(pose),
                Err(reason) => match policy {
                    MalformedLines::Error => {
                        return Err(TrajectoryError::Malformed {
                            line: index + 1,
                            reason,
                        });
                    }
                    MalformedLines::Skip => {}
                },
            }
        }
        Ok(Self { poses })
    }

    /// Reads a TUM file; any malformed line is an error naming the file and the line.
    pub fn read_tum(path: &Path) -> Result<Self, TrajectoryError> {
        Self::read_tum_with(path, MalformedLines::Error)
    }

    /// Reads a TUM file with the given policy for malformed lines.
    pub fn read_tum_with(path: &Path, policy: MalformedLines) -> Result<Self, TrajectoryError> {
        let text = std::fs::read_to_string(path).map_err(|source| TrajectoryError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse_tum(&text, policy).map_err(|e| TrajectoryError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        })
    }

    /// TUM text with a header comment; numbers use the shortest exact form, so parsing the text
    /// again gives the same trajectory bit for bit.
    pub fn to_tum_string(&self) -> String {
        let mut out = String::from("# timestamp tx ty tz qx qy qz qw\n");
        for p in &self.poses {
            let t = &p.pose.translation.vector;
            let q = p.pose.rotation.quaternion();
            out.push_str(&format!(
                "{} {} {} {} {} {} {} {}\n",
                p.stamp, t.x, t.y, t.z, q.i, q.j, q.k, q.w
            ));
        }
        out
    }

    /// Writes the trajectory as a TUM file.
    pub fn write_tum(&self, path: &Path) -> Result<(), TrajectoryError> {
        std::fs::write(path, self.to_tum_string()).map_err(|source| TrajectoryError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// A trajectory of planar poses lifted to 3-D (z = 0, yaw only).
    pub fn from_planar(poses: impl IntoIterator<Item = (f64, Pose2)>) -> Self {
        Self {
            poses: poses
                .into_iter()
                .map(|(stamp, p)| TimedPose {
                    stamp,
                    pose: p.to_pose3(),
                })
                .collect(),
        }
    }

    /// Number of poses.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Whether the trajectory has no poses.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// The time stamps, in order.
    pub fn stamps(&self) -> Vec<f64> {
        self.poses.iter().map(|p| p.stamp).collect()
    }
}

/// One data line to a pose, or the reason it is malformed.
fn parse_line(line: &str) -> Result<TimedPose, String> {
    let fields: Vec<&str> = line
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|f| !f.is_empty())
        .collect();
    if fields.len() != 8 {
        return Err(format!(
            "expected 8 numbers `t tx ty tz qx qy qz qw`, found {} fields",
            fields.len()
        ));
    }
    let mut v = [0.0f64; 8];
    for (slot, field) in v.iter_mut().zip(&fields) {
        let x: f64 = field
            .parse()
            .map_err(|_| format!("`{field}` is not a number"))?;
        if !x.is_finite() {
            return Err(format!("`{field}` is not a finite number"));
        }
        *slot = x;
    }
    let [stamp, tx, ty, tz, qx, qy, qz, qw] = v;
    let q = Quaternion::new(qw, qx, qy, qz);
    let n2 = q.norm_squared();
    if !(n2.is_finite() && n2 > 0.0) {
        return Err("the quaternion has zero (or overflowing) norm".into());
    }
    let rotation = if (n2 - 1.0).abs() <= UNIT_NORM_TOLERANCE {
        UnitQuaternion::new_unchecked(q)
    } else {
        UnitQuaternion::new_normalize(q)
    };
    Ok(TimedPose {
        stamp,
        pose: Pose3::from_parts(Translation3::new(tx, ty, tz), rotation),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "# ground truth\n\n1.5 1 2 3 0 0 0 1\n2.25,0.5,0,0,0,0,0.7071067811865476,0.7071067811865476\n";

    #[test]
    fn parses_comments_blank_lines_and_commas() {
        let t = Trajectory::parse_tum(TEXT, MalformedLines::Error).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t.poses[0].stamp, 1.5);
        assert_eq!(t.poses[0].pose.translation.vector.z, 3.0);
        let yaw = t.poses[1].pose.rotation.euler_angles().2;
        assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn malformed_line_names_its_number_or_is_skipped() {
        let text = "# c\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n3 0 0 x 0 0 0 1\n4 0 0 nan 0 0 0 1\n5 0 0 0 0 0 0 0\n6 0 0 0 0 0 0 2\n";
        match Trajectory::parse_tum(text, MalformedLines::Error) {
            Err(TrajectoryError::Malformed { line, .. }) => assert_eq!(line, 3),
            other => panic!("{other:?}"),
        }
        let t = Trajectory::parse_tum(text, MalformedLines::Skip).unwrap();
        assert_eq!(t.stamps(), vec![1.0, 6.0]);
        assert!((t.poses[1].pose.rotation.w - 1.0).abs() < 1e-15);
        for bad in ["1 0 0 0 0 0 0 inf\n", "1 0 0 0 0 0 0 0\n", "1 2 3\n"] {
            assert!(Trajectory::parse_tum(bad, MalformedLines::Error).is_err());
        }
    }

    #[test]
    fn empty_text_is_an_empty_trajectory() {
        let t = Trajectory::parse_tum("# only a comment\n\n", MalformedLines::Error).unwrap();
        assert!(t.is_empty());
    }

    #[test]
    fn text_round_trips_exactly() {
        let planar = (0..20).map(|i| {
            let f = f64::from(i);
            (
                1305031098.6659 + 0.0333 * f,
                Pose2::new(0.1 * f, -0.37 * f, 0.3 * f),
            )
        });
        let t = Trajectory::from_planar(planar);
        let back = Trajectory::parse_tum(&t.to_tum_string(), MalformedLines::Error).unwrap();
        assert_eq!(back, t);
        let read = Trajectory::parse_tum(TEXT, MalformedLines::Error).unwrap();
        let again = Trajectory::parse_tum(&read.to_tum_string(), MalformedLines::Error).unwrap();
        assert_eq!(again, read);
    }

    #[test]
    fn files_round_trip_and_missing_files_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.tum");
        let t = Trajectory::parse_tum(TEXT, MalformedLines::Error).unwrap();
        t.write_tum(&path).unwrap();
        assert_eq!(Trajectory::read_tum(&path).unwrap(), t);
        assert!(matches!(
            Trajectory::read_tum(&dir.path().join("missing.tum")),
            Err(TrajectoryError::Io { .. })
        ));
        std::fs::write(&path, "1 0 0 0 0 0 0 1\nbad\n").unwrap();
        let err = Trajectory::read_tum(&path).unwrap_err().to_string();
        assert!(err.contains("line 2"), "{err}");
    }

    #[test]
    fn planar_poses_lie_on_the_ground() {
        let t = Trajectory::from_planar([(0.0, Pose2::new(1.0, 2.0, 0.5))]);
        let p = &t.poses[0].pose;
        assert_eq!(p.translation.vector.z, 0.0);
        assert!((p.rotation.euler_angles().2 - 0.5).abs() < 1e-12);
    }
}
