//! The engine's headline numbers on the simulator's scenarios, seeded so they cannot flake:
//! lidar and odometry at 1 Hz, in process, and the 320×240 camera where a test asks for it;
//! lidar at the full 10 Hz for change detection; the depth camera alone at 10 Hz over part of
//! the route, with and without wheel odometry.
//! `dikslam run` on a `dikslam sim` folder gives the full-route and full-rate numbers (README,
//! "Status").

use dikslam::eval::{
    KidnapCriteria, PlanarPoint, ScenarioRun, ScenarioScore, ScenarioTruthPoints, Trajectory,
    score_scenario,
};
use dikslam::sim::{Scenario, ScenarioKind, SimOptions};
use dikslam::slam::{Session, SessionConfig, StageSwitches};

/// Which of the simulated robot's sensors a run feeds the session.
#[derive(Clone, Copy, PartialEq)]
enum Sensors {
    Lidar,
    /// Lidar and odometry at the simulator's full rate, 10 Hz.
    LidarAt10Hz,
    LidarAndCamera,
    /// The RGB-D camera alone (the lidar scans dropped), at 10 Hz for `duration_s`.
    RgbdOnly {
        duration_s: f64,
    },
    /// The RGB-D camera alone and wheel odometry, at 1 Hz over the whole route.
    RgbdOnlyAt1Hz,
    /// The RGB-D camera alone and no wheel odometry (a handheld camera), at 10 Hz.
    Handheld {
        duration_s: f64,
    },
}

fn run(kind: ScenarioKind, seed: u64, preset: &str, sensors: Sensors) -> ScenarioScore {
    run_with_stages(kind, seed, preset, sensors).0
}

/// [`run`], and the stages the session ran with once its first frame settled them.
fn run_with_stages(
    kind: ScenarioKind,
    seed: u64,
    preset: &str,
    sensors: Sensors,
) -> (ScenarioScore, StageSwitches) {
    let opts = match sensors {
        Sensors::RgbdOnly { duration_s } | Sensors::Handheld { duration_s } => SimOptions {
            seed,
            duration_s: Some(duration_s),
            ..SimOptions::default()
        },
        Sensors::LidarAt10Hz => SimOptions {
            seed,
            camera: false,
            ..SimOptions::default()
        },
        _ => SimOptions {
            seed,
            rate_hz: 1.0,
            camera: matches!(sensors, Sensors::LidarAndCamera | Sensors::RgbdOnlyAt1Hz),
            ..SimOptions::default()
        },
    };
    let sim = Scenario::new(kind, &opts).unwrap();
    let mut config = SessionConfig::preset(preset).unwrap();
    config.sensors = sim.sensor_config();
    config.seed = seed;
    let mut session = Session::new(config).unwrap();
    let (mut frames, mut truth) = (Vec::new(), Vec::new());
    for f in sim.frames() {
        let mut f = f.unwrap();
        if matches!(
            sensors,
            Sensors::RgbdOnly { .. } | Sensors::RgbdOnlyAt1Hz | Sensors::Handheld { .. }
        ) {
            f.frame.scan = None;
        }
        if matches!(sensors, Sensors::Handheld { .. }) {
            f.frame.odometry = None;
        }
        truth.push((f.frame.stamp, f.base_truth));
        let r = session.process(f.frame).unwrap();
        frames.push((r.stamp, r.flags_kidnap()));
    }
    let detected: Vec<PlanarPoint> = session
        .changes()
        .iter()
        .map(|c| PlanarPoint {
            x: c.centroid_x_m,
            y: c.centroid_y_m,
        })
        .collect();
    let kidnap_frames = sim.truth().kidnap_frames();
    let changed = sim.truth().changed_object_centres();
    let score = score_scenario(
        &ScenarioRun {
            base_truth: &Trajectory::from_planar(truth),
            base_estimate: &Trajectory::from_planar(session.trajectory()),
            frames: &frames,
            detected_changes: &detected,
        },
        &ScenarioTruthPoints {
            kidnap_frames: &kidnap_frames,
            changed_objects: &changed,
        },
        &KidnapCriteria {
            detect_within_frames: 5,
            ..KidnapCriteria::default()
        },
    )
    .unwrap();
    (score, session.config().stages)
}

#[test]
fn static_route_is_mapped_to_a_few_centimetres_without_false_kidnaps() {
    let s = run(ScenarioKind::Static, 3, "dik", Sensors::Lidar);
    assert!(s.ate_rmse_m < 0.05, "ATE {}", s.ate_rmse_m);
    assert_eq!(s.kidnaps.false_alarms, 0, "{:?}", s.kidnaps);
}

/// The illumination scenario (+10 % photometric noise) with the camera: its noisy images feed
/// place recognition (image signatures), and must neither raise a false kidnap nor cost accuracy.
#[test]
fn noisy_light_costs_no_accuracy_and_raises_no_false_kidnap() {
    let s = run(
        ScenarioKind::Illumination,
        3,
        "dik",
        Sensors::LidarAndCamera,
    );
    eprintln!(
        "illumination +10 %: ATE {:.4}, {:?}",
        s.ate_rmse_m, s.kidnaps
    );
    assert!(s.ate_rmse_m < 0.05, "ATE {}", s.ate_rmse_m);
    assert_eq!(s.kidnaps.false_alarms, 0, "{:?}", s.kidnaps);
}

/// Issue 5's kidnap target: all three carries of `seed` detected within 5 frames and recovered
/// within 30.
fn assert_every_kidnap_is_handled(seed: u64, sensors: Sensors) {
    assert_every_kidnap_is_handled_by("dik", seed, sensors);
}

fn assert_every_kidnap_is_handled_by(preset: &str, seed: u64, sensors: Sensors) {
    let s = run(ScenarioKind::Kidnap, seed, preset, sensors);
    let k = &s.kidnaps;
    assert_eq!(k.kidnaps, 3);
    assert_eq!(k.detected_in_time, 3, "{k:?}");
    assert_eq!(k.recovered_in_time, 3, "{k:?}");
    assert_eq!(k.false_alarms, 0, "{k:?}");
}

/// Seed 4: one carry along the same corridor, where the scan fit stays high.
#[test]
fn every_kidnap_is_detected_and_recovered_with_lidar_only() {
    assert_every_kidnap_is_handled(4, Sensors::Lidar);
}

#[test]
fn every_kidnap_is_detected_and_recovered_with_the_camera() {
    assert_every_kidnap_is_handled(4, Sensors::LidarAndCamera);
}

/// A depth camera's narrow view fits an identical room as well as the right one, and a wall
/// seen head-on pins no place along it: the carries are seen as views that jumped while the
/// wheels stood still, and each is placed by the keyframe its image recognised.
#[test]
fn every_kidnap_is_detected_and_recovered_with_a_depth_camera_alone() {
    assert_every_kidnap_is_handled(4, Sensors::RgbdOnlyAt1Hz);
}

/// Seed 1: a carry 7.8 m back along the same corridor, where a search of the whole map finds
/// the right place on one frame and only look-alikes on the next (it was detected 9 frames
/// late); and seed 6: a carry to the frontier of the map, where most beams end in unmapped
/// space but see through mapped walls (it was mapped there and detected 23 frames late).
#[test]
fn carries_along_a_corridor_and_to_the_maps_frontier_are_detected_in_time() {
    assert_every_kidnap_is_handled(1, Sensors::Lidar);
    assert_every_kidnap_is_handled(6, Sensors::Lidar);
}

/// 120 s of the static route with `sensors` (a depth camera at 10 Hz) must stay within
/// `max_ate_m` and raise no false kidnap.
fn assert_static_depth_run(seed: u64, sensors: Sensors, max_ate_m: f64) {
    let s = run(ScenarioKind::Static, seed, "dik", sensors);
    eprintln!("seed {seed}: ATE {:.3}, {:?}", s.ate_rmse_m, s.kidnaps);
    assert!(s.ate_rmse_m < max_ate_m, "ATE {}", s.ate_rmse_m);
    assert_eq!(s.kidnaps.false_alarms, 0, "{:?}", s.kidnaps);
}

/// The depth camera alone sees a few metres of a 63° view: rooms where nothing is in range
/// ahead, walls seen one at a time, an atrium with nothing in range for 30 s.
#[test]
fn a_depth_camera_alone_tracks_the_route_without_false_kidnaps() {
    assert_static_depth_run(2, Sensors::RgbdOnly { duration_s: 120.0 }, 0.05);
}

/// Issue 5's static target with the depth camera and wheel odometry: in process seeds 3 and 2
/// (above) give 0.019 m each (0.020 and 0.030 before a narrow view's loop closures needed the
/// image to agree). `dikslam run` on seed 3's first 120 s gave 0.100 m, no better than
/// odometry, before the likelihood field kept up with the newest walls.
#[test]
fn a_depth_camera_with_wheels_maps_the_route_to_a_few_centimetres() {
    assert_static_depth_run(3, Sensors::RgbdOnly { duration_s: 120.0 }, 0.05);
}

/// Without wheel odometry the motion comes from RGB-D odometry (§7). With no motion source at
/// all the same run ends 3.5 m off with a false kidnap (`dikslam run --no-wheel-odometry` with
/// `odometry.source = "wheel"`).
#[test]
fn a_handheld_depth_camera_tracks_on_its_own_odometry() {
    assert_static_depth_run(3, Sensors::Handheld { duration_s: 120.0 }, 0.3);
}

/// The default preset, `auto`, runs the `depth-camera` stages (kidnap recovery only) when the
/// first frame has no lidar scan. They keep what a depth camera alone needs: 120 s of seed 3 at
/// 10 Hz in 0.015 m (`dikslam run`), and seed 4's three carries detected at once and recovered
/// after 2, 4 and 2 frames.
#[test]
fn the_default_preset_runs_a_depth_camera_alone_with_its_stages_and_recovers_every_kidnap() {
    let (s, stages) = run_with_stages(
        ScenarioKind::Static,
        3,
        "auto",
        Sensors::RgbdOnly { duration_s: 120.0 },
    );
    assert_eq!(stages, StageSwitches::depth_camera());
    assert!(s.ate_rmse_m < 0.05, "ATE {}", s.ate_rmse_m);
    assert_eq!(s.kidnaps.false_alarms, 0, "{:?}", s.kidnaps);
    assert_every_kidnap_is_handled_by("auto", 4, Sensors::RgbdOnlyAt1Hz);
}

fn assert_changes_found(seed: u64, sensors: Sensors, min_rate_percent: f64) {
    let s = run(ScenarioKind::Dynamic, seed, "dik", sensors);
    let c = &s.changes;
    assert_eq!(c.ground_truth, 21);
    let rate = c.detection_rate_percent.unwrap();
    let precision = c.precision.unwrap();
    eprintln!(
        "dynamic, seed {seed}: rate {rate:.1} %, precision {precision:.2}, ATE {:.3}",
        s.ate_rmse_m
    );
    assert!(rate >= min_rate_percent, "{c:?}");
    assert!(precision >= 0.9, "{c:?}");
}

/// Seed 5 (lidar, 1 Hz) gives 100 % and 1.00: 21 of 21 found, none false. It gave 95.2 % and
/// 0.62 before wall stretches cleared beside a doorway, and walls the first lap drew off,
/// stopped counting; the margin is one object missed or two false.
#[test]
fn removed_objects_are_found_as_changes() {
    assert_changes_found(5, Sensors::Lidar, 95.0);
}

/// At 10 Hz each cell is seen ten times as often. Seed 3 (never tuned on) finds 19 of 21, none
/// false: the two missed are tables standing against a wall, whose wall-side legs lie within
/// the structure margin. Before a cell's observations counted only within 8 m and half a second
/// apart it found 19 with 4 false (seeds 1 and 2: 20 and 19 with 3 and 5 false, now 21 and 21
/// with none); the margin is one more object missed.
#[test]
fn removed_objects_are_found_as_changes_at_the_lidars_full_rate() {
    assert_changes_found(3, Sensors::LidarAt10Hz, 85.0);
}
