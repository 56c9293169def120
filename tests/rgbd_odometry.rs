//! RGB-D odometry (§7) on the simulator's static route, against its true camera poses: the
//! frame-to-frame motion it finds, with and without sensor noise; and the height and tilt it
//! measures, carried into the session's camera poses.

use dikslam::datasets::{self, Format};
use dikslam::geometry::{CameraIntrinsics, Pose3};
use dikslam::sensors::{DepthImage, Frame, RgbImage};
use dikslam::sim::{Scenario, ScenarioKind, SimOptions};
use dikslam::slam::{Session, SessionConfig};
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

/// `frame` as a camera moved by `motion` (its pose in the frame's optical frame) would see it:
/// every pixel with depth is moved and splatted nearest-first; one-pixel cracks take their left
/// neighbour.
fn seen_from(frame: &Frame, cam: &CameraIntrinsics, motion: &Pose3) -> Frame {
    let (rgb, depth) = (frame.rgb.as_ref().unwrap(), frame.depth.as_ref().unwrap());
    let (w, h) = (cam.width as usize, cam.height as usize);
    let mut out_rgb = vec![0u8; w * h * 3];
    let mut out_z = vec![f64::INFINITY; w * h];
    let to_new = motion.inverse();
    for v in 0..h {
        for u in 0..w {
            let Some(z) = depth.depth_m(u as u32, v as u32) else {
                continue;
            };
            let p = cam.back_project(u as f64, v as f64, f64::from(z));
            let q = to_new * nalgebra::Point3::new(p[0], p[1], p[2]);
            let [nu, nv] = cam.project([q.x, q.y, q.z]).map(f64::round);
            if q.z <= 0.0 || nu < 0.0 || nv < 0.0 || nu >= w as f64 || nv >= h as f64 {
                continue;
            }
            let i = nv as usize * w + nu as usize;
            if q.z < out_z[i] {
                out_z[i] = q.z;
                out_rgb[i * 3..i * 3 + 3].copy_from_slice(&rgb.get_pixel(u as u32, v as u32).0);
            }
        }
    }
    for i in 1..w * h {
        if out_z[i].is_infinite() && out_z[i - 1].is_finite() && i % w != 0 {
            out_z[i] = out_z[i - 1];
            out_rgb.copy_within((i - 1) * 3..i * 3, i * 3);
        }
    }
    let raw = out_z
        .iter()
        .map(|&z| {
            if z.is_finite() {
                (z * f64::from(depth.depth_scale)).round() as u16
            } else {
                0
            }
        })
        .collect();
    Frame {
        stamp: frame.stamp + 1.0 / 30.0,
        odometry: None,
        rgb: Some(RgbImage::from_raw(cam.width, cam.height, out_rgb).unwrap()),
        depth: Some(DepthImage::new(cam.width, cam.height, raw, depth.depth_scale).unwrap()),
        scan: None,
    }
}

/// §7: roll, pitch and height come from the odometry into the output pose. A real TUM frame,
/// then the same scene from 4 cm higher and pitched 2°: the session's camera poses rise and
/// tilt by that much (a planar pose alone would keep both level), unless `planar_camera`.
#[test]
fn the_sessions_camera_poses_carry_the_odometrys_height_and_tilt() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tum/fr2_desk_mini");
    let data = datasets::open(&dir, Format::Auto).unwrap();
    let sensors = data.sensor_config();
    let first = data.frames().unwrap().next().unwrap().unwrap();
    let up_optical = nalgebra::Vector3::new(0.0, -0.04, 0.0);
    let pitch = nalgebra::Vector3::new(2f64.to_radians(), 0.0, 0.0);
    let motion = Pose3::new(up_optical, pitch);
    let second = seen_from(&first, &sensors.camera, &motion);
    // The camera's rise (m) and turn (degrees) from the first frame to the second.
    let rise_and_turn = |planar_camera: bool| {
        let mut cfg = SessionConfig {
            sensors,
            ..SessionConfig::default()
        };
        cfg.odometry.planar_camera = planar_camera;
        let mut session = Session::new(cfg).unwrap();
        session.process(first.clone()).unwrap();
        session.process(second.clone()).unwrap();
        let poses = session.camera_trajectory();
        assert_eq!(poses.len(), 2);
        let (c0, c1) = (poses[0].1, poses[1].1);
        (
            c1.translation.z - c0.translation.z,
            (c0.inverse() * c1).rotation.angle().to_degrees(),
        )
    };
    let (rise_m, tilt_deg) = rise_and_turn(false);
    assert!((rise_m - 0.04).abs() < 0.005, "rise {rise_m} m");
    assert!((tilt_deg - 2.0).abs() < 0.3, "tilt {tilt_deg}°");
    // A robot's camera (`planar_camera`) stays level: only the heading may turn.
    let (rise_m, turn_deg) = rise_and_turn(true);
    assert_eq!(rise_m, 0.0);
    assert!(turn_deg < 0.5, "turn {turn_deg}°");
}
