//! RGB-D odometry (§7) on the simulator's static route, against its true camera poses: the
//! frame-to-frame motion it finds, with and without sensor noise.

use dikslam::geometry::Pose3;
use dikslam::sim::{Scenario, ScenarioKind, SimOptions};
use dikslam::vision::{GreyImage, RgbdOdometry, RgbdOdometryConfig, TrackStatus};

/// Per tracked frame: the error of the step it found against the true step (metres, degrees).
struct StepErrors {
    translation_m: Vec<f64>,
    rotation_deg: Vec<f64>,
    lost: usize,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn step_errors(depth_noise: bool, rgb_noise: f64, frames: usize) -> StepErrors {
    let opts = SimOptions {
        seed: 4,
        frames: Some(frames),
        depth_noise,
        rgb_noise,
        ..SimOptions::default()
    };
    let run = Scenario::new(ScenarioKind::Static, &opts).unwrap();
    let cam = run.sensor_config().camera;
    let mut vo: Option<RgbdOdometry> = None;
    let mut last: Option<(Pose3, Pose3)> = None;
    let mut out = StepErrors {
        translation_m: Vec::new(),
        rotation_deg: Vec::new(),
        lost: 0,
    };
    for f in run.frames() {
        let f = f.unwrap();
        let (rgb, depth) = (
            f.frame.rgb.as_ref().unwrap(),
            f.frame.depth.as_ref().unwrap(),
        );
        let vo = vo.get_or_insert_with(|| {
            RgbdOdometry::new(RgbdOdometryConfig::default(), cam, f.camera_truth)
        });
        let track = vo.track(&GreyImage::from_rgb(rgb), depth, f.frame.stamp);
        if let Some((truth_prev, est_prev)) = last
            && track.status == TrackStatus::Ok
        {
            let truth = truth_prev.inverse() * f.camera_truth;
            let est = est_prev.inverse() * track.camera;
            let err = truth.inverse() * est;
            out.translation_m.push(err.translation.vector.norm());
            out.rotation_deg.push(err.rotation.angle().to_degrees());
        }
        if track.status == TrackStatus::Lost {
            out.lost += 1;
        }
        last = Some((f.camera_truth, track.camera));
    }
    out
}

/// Tracking must hold on nearly every frame, and the median step error stay below a centimetre and
/// a quarter degree (measured: 6.5 mm and 0.14–0.16°, the limit of corners placed to the pixel at
/// 320×240; a step is 5 cm). A motion composed the wrong way round errs by twice the step.
fn assert_tracks(label: &str, mut e: StepErrors) {
    let n = e.translation_m.len();
    let (t, r) = (median(&mut e.translation_m), median(&mut e.rotation_deg));
    eprintln!(
        "{label}: {n} steps, lost {}, median error {t:.4} m {r:.3}°",
        e.lost
    );
    assert!(n >= 140, "{n} steps tracked");
    assert!(t < 0.01, "{t} m");
    assert!(r < 0.25, "{r}°");
}

#[test]
fn noise_free_frames_give_the_true_motion() {
    assert_tracks("noise-free", step_errors(false, 0.0, 150));
}

#[test]
fn noisy_frames_give_the_motion_within_the_noise() {
    assert_tracks("noisy", step_errors(true, 1.5, 150));
}
