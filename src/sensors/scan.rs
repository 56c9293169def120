//! A planar range scan (lidar, or a depth image turned into a virtual scan).

use super::SensorError;
use super::error::finite;
use serde::{Deserialize, Serialize};

/// Ranges at evenly spaced bearings, in the sensor frame (bearing 0 = forward, counter-clockwise
/// positive). `None` is "no return": a reading outside [range_min, range_max] or not finite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scan {
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    pub range_min_m: f32,
    pub range_max_m: f32,
    pub ranges_m: Vec<Option<f32>>,
}

impl Scan {
    /// Builds a scan from raw readings, checking that there is one reading per bearing from
    /// `angle_min` to `angle_max` inclusive. Readings outside the valid range become `None`.
    pub fn new(
        angle_min_rad: f64,
        angle_max_rad: f64,
        angle_increment_rad: f64,
        range_min_m: f32,
        range_max_m: f32,
        raw_ranges_m: &[f32],
    ) -> Result<Self, SensorError> {
        finite("scan.angle_min", angle_min_rad)?;
        finite("scan.angle_max", angle_max_rad)?;
        finite("scan.angle_increment", angle_increment_rad)?;
        finite("scan.range_min", f64::from(range_min_m))?;
        finite("scan.range_max", f64::from(range_max_m))?;
        if angle_increment_rad <= 0.0 {
            return Err(SensorError::invalid(
                "scan.angle_increment",
                "must be positive",
            ));
        }
        if angle_max_rad < angle_min_rad {
            return Err(SensorError::invalid(
                "scan.angle_max",
                "must not be below angle_min",
            ));
        }
        if !(range_min_m >= 0.0 && range_max_m > range_min_m) {
            return Err(SensorError::invalid(
                "scan.range_max",
                "must be above range_min, which must not be negative",
            ));
        }
        let steps = (angle_max_rad - angle_min_rad) / angle_increment_rad;
        let expected = steps.round() as usize + 1;
        if (steps - steps.round()).abs() > 1e-3 || raw_ranges_m.len() != expected {
            return Err(SensorError::invalid(
                "scan.ranges",
                format!(
                    "expected {expected} readings for angles {angle_min_rad}..{angle_max_rad} step {angle_increment_rad}, got {}",
                    raw_ranges_m.len()
                ),
            ));
        }
        let ranges_m = raw_ranges_m
            .iter()
            .map(|&r| (r.is_finite() && r >= range_min_m && r <= range_max_m).then_some(r))
            .collect();
        Ok(Self {
            angle_min_rad,
            angle_increment_rad,
            range_min_m,
            range_max_m,
            ranges_m,
        })
    }

    /// Number of beams.
    pub fn len(&self) -> usize {
        self.ranges_m.len()
    }

    /// Whether the scan has no beams.
    pub fn is_empty(&self) -> bool {
        self.ranges_m.is_empty()
    }

    /// Bearing of beam `i`, in radians.
    pub fn bearing(&self, i: usize) -> f64 {
        self.angle_min_rad + i as f64 * self.angle_increment_rad
    }

    /// Bearing of the last beam.
    pub fn angle_max_rad(&self) -> f64 {
        self.bearing(self.len().saturating_sub(1))
    }

    /// The beams with a return, as (bearing, range).
    pub fn returns(&self) -> impl Iterator<Item = (f64, f32)> + '_ {
        self.ranges_m
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.map(|r| (self.bearing(i), r)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_readings_are_no_return() {
        let s = Scan::new(-0.1, 0.1, 0.1, 0.1, 10.0, &[0.05, 5.0, 12.0]).unwrap();
        assert_eq!(s.ranges_m, vec![None, Some(5.0), None]);
        assert_eq!(s.returns().count(), 1);
        assert!((s.angle_max_rad() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn count_must_match_geometry() {
        let err = Scan::new(-0.1, 0.1, 0.1, 0.1, 10.0, &[1.0, 2.0]).unwrap_err();
        assert_eq!(err.field(), "scan.ranges");
        assert!(Scan::new(0.0, 1.0, 0.0, 0.1, 10.0, &[1.0]).is_err());
        assert!(Scan::new(0.0, f64::NAN, 0.1, 0.1, 10.0, &[1.0]).is_err());
    }
}
