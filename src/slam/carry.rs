//! A carry seen directly: the wheels report that the robot stood still, yet its view changed
//! between two frames. A scan that fits the map is no proof (a carry into an identical room
//! fits as well); a view that jumps while the wheels did not turn is.

use super::config::KidnapConfig;
use crate::geometry::Pose2;
use crate::sensors::{RgbImage, Scan};
use crate::vision::{Signature, SignatureConfig, sim_abs};

/// Beams with a return in either scan needed before a change is judged.
const MIN_BEAMS: usize = 20;

/// Wheel travel (m) within which the robot counts as standing still.
const STILL_M: f64 = 0.01;
/// Wheel turn (rad, 0.2°) within which the robot counts as standing still.
const STILL_RAD: f64 = 0.2 * std::f64::consts::PI / 180.0;

/// Whether a wheel increment is a robot standing still.
fn stood_still(wheel: &Pose2) -> bool {
    wheel.x.hypot(wheel.y) <= STILL_M && wheel.theta.abs() <= STILL_RAD
}

/// Fraction of the beams with a return in either scan whose reading changed: it moved by more
/// than 0.1 m plus 5 % of the range, or it appeared or vanished. `None` when the scans' beam
/// layouts differ or fewer than [`MIN_BEAMS`] beams have a return.
pub fn scan_change(a: &Scan, b: &Scan) -> Option<f64> {
    let same_layout = a.len() == b.len()
        && (a.angle_min_rad - b.angle_min_rad).abs() < 1e-9
        && (a.angle_increment_rad - b.angle_increment_rad).abs() < 1e-9;
    if !same_layout {
        return None;
    }
    let (mut seen, mut changed) = (0usize, 0usize);
    for (ra, rb) in a.ranges_m.iter().zip(&b.ranges_m) {
        match (ra, rb) {
            (None, None) => {}
            (Some(x), Some(y)) => {
                seen += 1;
                let (x, y) = (f64::from(*x), f64::from(*y));
                if (x - y).abs() > 0.1 + 0.05 * x.min(y) {
                    changed += 1;
                }
            }
            _ => {
                seen += 1;
                changed += 1;
            }
        }
    }
    (seen >= MIN_BEAMS).then(|| changed as f64 / seen as f64)
}

/// What a frame with a scan or an image showed, kept for the next such frame's comparison,
/// with its wheel odometry (odometry-only frames may come in between).
#[derive(Debug, Clone)]
pub struct View {
    pub scan: Option<Scan>,
    pub rgb: Option<RgbImage>,
    pub odometry: Option<Pose2>,
}

impl View {
    /// Whether the wheels stood still from this view's frame to odometry pose `now`.
    pub fn stood_still_until(&self, now: &Pose2) -> bool {
        self.odometry.is_some_and(|o| stood_still(&o.between(now)))
    }
}

/// Whether the view jumped from `before` to the frame of `scan` and `rgb` (to be asked only
/// when the wheels stood still, [`View::stood_still_until`]): every cue both frames carry must agree (the scan changed by
/// at least `cfg.carry_scan_change`; the images' signatures fell below `cfg.carry_max_sim`),
/// and at least one cue must be there. The image is only looked at when the scan did not say
/// no.
pub fn view_jumped(
    before: &View,
    scan: Option<&Scan>,
    rgb: Option<&RgbImage>,
    cfg: &KidnapConfig,
) -> bool {
    if cfg.carry_scan_change <= 0.0 {
        return false;
    }
    let by_scan = match (&before.scan, scan) {
        (Some(a), Some(b)) => scan_change(a, b).map(|c| c >= cfg.carry_scan_change),
        _ => None,
    };
    if by_scan == Some(false) {
        return false;
    }
    let by_image = match (&before.rgb, rgb) {
        (Some(a), Some(b)) => {
            let sig = SignatureConfig::default();
            let (a, b) = (
                Signature::from_image(a, &sig),
                Signature::from_image(b, &sig),
            );
            (!a.is_blank() && !b.is_blank()).then(|| sim_abs(&a, &b) < cfg.carry_max_sim)
        }
        _ => None,
    };
    match (by_scan, by_image) {
        (None, None) => false,
        (s, i) => s.unwrap_or(true) && i.unwrap_or(true),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(ranges: &[f32]) -> Scan {
        let n = ranges.len() as f64;
        Scan::new(-0.5, -0.5 + (n - 1.0) * 0.01, 0.01, 0.05, 10.0, ranges).unwrap()
    }

    /// An image of vertical stripes `period` pixels wide.
    fn stripes(period: u32) -> RgbImage {
        RgbImage::from_fn(64, 48, |x, _| {
            let v = if (x / period) % 2 == 0 { 40 } else { 200 };
            image::Rgb([v, v, v])
        })
    }

    #[test]
    fn stood_still_allows_only_encoder_noise() {
        assert!(stood_still(&Pose2::identity()));
        assert!(stood_still(&Pose2::new(0.005, -0.005, 0.001)));
        assert!(!stood_still(&Pose2::new(0.02, 0.0, 0.0)));
        assert!(!stood_still(&Pose2::new(0.0, 0.0, 0.01)));
    }

    #[test]
    fn scan_change_counts_moved_appeared_and_vanished_returns() {
        let a = scan(&[2.0; 40]);
        assert_eq!(scan_change(&a, &a), Some(0.0));
        // 0.1 m + 5 % of 2 m = 0.2 m: 2.15 m is the same surface, 2.3 m another.
        let mut b = vec![2.15f32; 40];
        b[..10].fill(2.3);
        assert_eq!(scan_change(&a, &scan(&b)), Some(0.25));
        // Ten returns vanish (out of range) and ten beams without a return in either.
        let mut c = [2.0f32; 40];
        c[..10].fill(f32::INFINITY);
        let mut d = c;
        d[10..20].fill(f32::INFINITY);
        assert_eq!(scan_change(&scan(&c), &scan(&d)), Some(10.0 / 30.0));
    }

    #[test]
    fn scan_change_is_not_judged_on_other_layouts_or_few_returns() {
        let a = scan(&[2.0; 40]);
        assert_eq!(scan_change(&a, &scan(&[2.0; 41])), None);
        let mut few = [f32::INFINITY; 40];
        few[..19].fill(2.0);
        assert_eq!(scan_change(&scan(&few), &scan(&few)), None);
    }

    #[test]
    fn a_view_jumps_only_when_every_cue_there_agrees() {
        let cfg = KidnapConfig::default();
        let near = scan(&[2.0; 40]);
        let far = scan(&[5.0; 40]);
        let (wide, fine) = (stripes(16), stripes(2));
        let view = |s: &Scan, i: Option<&RgbImage>| View {
            scan: Some(s.clone()),
            rgb: i.cloned(),
            odometry: None,
        };
        // Scans alone.
        assert!(view_jumped(&view(&near, None), Some(&far), None, &cfg));
        assert!(!view_jumped(&view(&near, None), Some(&near), None, &cfg));
        // The scan changed but the image did not (a person walking past the scanner).
        assert!(!view_jumped(
            &view(&near, Some(&wide)),
            Some(&far),
            Some(&wide),
            &cfg
        ));
        assert!(view_jumped(
            &view(&near, Some(&wide)),
            Some(&far),
            Some(&fine),
            &cfg
        ));
        // The image changed but the scan did not.
        assert!(!view_jumped(
            &view(&near, Some(&wide)),
            Some(&near),
            Some(&fine),
            &cfg
        ));
        // Images alone.
        let image_only = View {
            scan: None,
            rgb: Some(wide.clone()),
            odometry: None,
        };
        assert!(view_jumped(&image_only, None, Some(&fine), &cfg));
        assert!(!view_jumped(&image_only, None, Some(&wide), &cfg));
        // No cue, or the cue switched off.
        assert!(!view_jumped(&image_only, Some(&far), None, &cfg));
        let off = KidnapConfig {
            carry_scan_change: 0.0,
            ..cfg
        };
        assert!(!view_jumped(&view(&near, None), Some(&far), None, &off));
    }
}
