//! Parsing of single CARMEN log lines into the records the reader uses.

use crate::geometry::Pose2;
use std::f64::consts::PI;

/// One line of a CARMEN log, reduced to what the reader needs.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Record {
    /// `ODOM x y theta tv rv accel timestamp ...`: only the pose is used.
    Odom(Pose2),
    /// A laser scan line (`FLASER` or `ROBOTLASER1`).
    Laser(LaserLine),
    /// `PARAM`, `NEFF`, comments, blank lines and any line type we do not know.
    Skipped,
}

/// Which laser message a scan came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum LaserKind {
    Flaser,
    RobotLaser1,
}

/// A scan line: beam layout, raw readings, the (corrected) pose it carries and its timestamp.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct LaserLine {
    pub kind: LaserKind,
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    pub ranges_m: Vec<f32>,
    /// The corrected laser pose: reference material, never odometry.
    pub pose: Pose2,
    pub timestamp: f64,
}

/// Parses one line; `Err` holds the reason (the caller adds path and line number).
pub(super) fn parse_line(line: &str) -> Result<Record, String> {
    let mut fields = line.split_whitespace();
    match fields.next() {
        Some("ODOM") => parse_odom(fields.collect()).map(Record::Odom),
        Some("FLASER") => parse_flaser(fields.collect()).map(Record::Laser),
        Some("ROBOTLASER1") => parse_robotlaser1(fields.collect()).map(Record::Laser),
        _ => Ok(Record::Skipped),
    }
}

/// Beam layout of an `n`-beam FLASER scan over the front half-plane, symmetric about the
/// heading and ordered right to left: `bearing_i = (i − (n−1)/2)·Δ` with `Δ = π / (n − n mod 2)`.
/// An odd count (181, 361) has a beam straight ahead and beams at exactly ±90° (Δ = 1°, 0.5°);
/// an even count (180, 360) has the centres of n equal sectors, ±89.5° at 1° or ±89.75° at 0.5°.
/// Returns `(angle_min, angle_increment)` in radians, `None` for fewer than two beams.
pub(super) fn flaser_beam_layout(n: usize) -> Option<(f64, f64)> {
    if n < 2 {
        return None;
    }
    let increment = PI / (n - n % 2) as f64;
    Some((-((n - 1) as f64) / 2.0 * increment, increment))
}

fn parse_odom(f: Vec<&str>) -> Result<Pose2, String> {
    if f.len() < 7 {
        return Err(format!(
            "ODOM needs x y theta tv rv accel timestamp, got {} fields",
            f.len()
        ));
    }
    Ok(Pose2::new(
        number(f[0], "ODOM x")?,
        number(f[1], "ODOM y")?,
        number(f[2], "ODOM theta")?,
    ))
}

fn parse_flaser(f: Vec<&str>) -> Result<LaserLine, String> {
    let n = count(f.first().copied(), "FLASER beam count")?;
    let (angle_min_rad, angle_increment_rad) =
        flaser_beam_layout(n).ok_or_else(|| format!("FLASER needs at least 2 beams, got {n}"))?;
    // n readings, laser pose (3), robot pose (3), timestamp; hostname and logger time optional.
    let needed = 1 + n + 7;
    if f.len() < needed {
        return Err(format!(
            "FLASER with {n} beams needs {needed} fields after the type (readings, two poses, timestamp), got {}",
            f.len()
        ));
    }
    let ranges_m = readings(&f[1..=n], "FLASER reading")?;
    let p = &f[n + 1..];
    Ok(LaserLine {
        kind: LaserKind::Flaser,
        angle_min_rad,
        angle_increment_rad,
        ranges_m,
        pose: Pose2::new(
            number(p[0], "FLASER x")?,
            number(p[1], "FLASER y")?,
            number(p[2], "FLASER theta")?,
        ),
        timestamp: number(p[6], "FLASER timestamp")?,
    })
}

/// `ROBOTLASER1 laser_type start_angle fov resolution max_range accuracy remission_mode
/// n r1..rn m e1..em laser_x laser_y laser_theta robot_x robot_y robot_theta tv rv
/// forward_safety side_safety turn_axis timestamp ...`
fn parse_robotlaser1(f: Vec<&str>) -> Result<LaserLine, String> {
    if f.len() < 8 {
        return Err("ROBOTLASER1 is shorter than its header".into());
    }
    let angle_min_rad = number(f[1], "ROBOTLASER1 start_angle")?;
    let angle_increment_rad = number(f[3], "ROBOTLASER1 angular_resolution")?;
    if angle_increment_rad <= 0.0 {
        return Err("ROBOTLASER1 angular_resolution must be positive".into());
    }
    let n = count(Some(f[7]), "ROBOTLASER1 num_readings")?;
    if n == 0 {
        return Err("ROBOTLASER1 needs at least one reading".into());
    }
    let m_at = 8 + n;
    let m = count(f.get(m_at).copied(), "ROBOTLASER1 num_remissions")?;
    let rest = m_at + 1 + m;
    // Laser pose (3), robot pose (3), tv, rv, two safety distances, turn axis, timestamp.
    if f.len() < rest + 12 {
        return Err(format!(
            "ROBOTLASER1 with {n} readings and {m} remissions needs {} fields after the type, got {}",
            rest + 12,
            f.len()
        ));
    }
    let p = &f[rest..];
    Ok(LaserLine {
        kind: LaserKind::RobotLaser1,
        angle_min_rad,
        angle_increment_rad,
        ranges_m: readings(&f[8..8 + n], "ROBOTLASER1 reading")?,
        pose: Pose2::new(
            number(p[0], "ROBOTLASER1 laser_x")?,
            number(p[1], "ROBOTLASER1 laser_y")?,
            number(p[2], "ROBOTLASER1 laser_theta")?,
        ),
        timestamp: number(p[11], "ROBOTLASER1 timestamp")?,
    })
}

fn number(s: &str, what: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{what}: '{s}' is not a finite number")),
    }
}

fn count(s: Option<&str>, what: &str) -> Result<usize, String> {
    let s = s.ok_or_else(|| format!("{what} is missing"))?;
    s.parse::<usize>()
        .map_err(|_| format!("{what}: '{s}' is not a count"))
}

fn readings(f: &[&str], what: &str) -> Result<Vec<f32>, String> {
    f.iter()
        .enumerate()
        .map(|(i, s)| number(s, &format!("{what} {i}")).map(|v| v as f32))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beam_layouts_are_symmetric_about_the_heading() {
        let deg = |(min, inc): (f64, f64)| (min.to_degrees(), inc.to_degrees());
        let close =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9;
        assert!(close(deg(flaser_beam_layout(180).unwrap()), (-89.5, 1.0)));
        assert!(close(deg(flaser_beam_layout(181).unwrap()), (-90.0, 1.0)));
        assert!(close(deg(flaser_beam_layout(360).unwrap()), (-89.75, 0.5)));
        assert!(close(deg(flaser_beam_layout(361).unwrap()), (-90.0, 0.5)));
        for n in [180, 181, 360, 361] {
            let (min, inc) = flaser_beam_layout(n).unwrap();
            let last = min + (n - 1) as f64 * inc;
            assert!((last + min).abs() < 1e-12, "{n} beams are not symmetric");
        }
        assert_eq!(flaser_beam_layout(1), None);
    }

    #[test]
    fn flaser_fields_are_read_in_order() {
        let line = "FLASER 3 1.0 2.0 3.5 0.1 0.2 0.3 0.1 0.2 0.3 12.5 host 12.5";
        let Record::Laser(l) = parse_line(line).unwrap() else {
            panic!("not a laser line");
        };
        assert_eq!(l.ranges_m, vec![1.0, 2.0, 3.5]);
        assert_eq!(l.pose, Pose2::new(0.1, 0.2, 0.3));
        assert_eq!(l.timestamp, 12.5);
        assert_eq!(l.kind, LaserKind::Flaser);
    }

    #[test]
    fn robotlaser1_uses_its_own_layout_and_the_laser_pose() {
        let line = "ROBOTLASER1 0 -1.5 3.0 1.5 80 0.01 0 3 1 2 3 1 7 \
                    0.5 0.6 0.7 9 9 9 0 0 0.5 0.5 0 44.0 host 44.0";
        let Record::Laser(l) = parse_line(line).unwrap() else {
            panic!("not a laser line");
        };
        assert_eq!((l.angle_min_rad, l.angle_increment_rad), (-1.5, 1.5));
        assert_eq!(l.ranges_m, vec![1.0, 2.0, 3.0]);
        assert_eq!(l.pose, Pose2::new(0.5, 0.6, 0.7));
        assert_eq!(l.timestamp, 44.0);
    }

    #[test]
    fn bad_lines_say_why_and_unknown_lines_are_skipped() {
        assert!(parse_line("FLASER 3 1 2").unwrap_err().contains("needs"));
        assert!(parse_line("ROBOTLASER1 0 -1 2 1 80 0.01 0 0 0").is_err());
        assert!(
            parse_line("FLASER 2 1 x 0 0 0 0 0 0 1 h 1")
                .unwrap_err()
                .contains("reading 1")
        );
        assert!(
            parse_line("ODOM 1 2 nan 0 0 0 1")
                .unwrap_err()
                .contains("theta")
        );
        assert_eq!(parse_line("NEFF 14.8").unwrap(), Record::Skipped);
        assert_eq!(parse_line("TRUEPOS 1 2 3").unwrap(), Record::Skipped);
        assert_eq!(parse_line("").unwrap(), Record::Skipped);
        assert_eq!(parse_line("# comment").unwrap(), Record::Skipped);
    }
}
