//! Scenario scripts over a world: what changes when (kidnaps, removed and moved objects,
//! lighting), and the ground truth of it. Every script is driven by the seed only.

use super::SimError;
use super::noise::{Photometric, mix64};
use super::odometry::OdometryModel;
use super::render::SunPosition;
use super::route::Route;
use super::world::{Footprint, World, ZoneKind};
use crate::eval::PlanarPoint;
use crate::geometry::{CameraExtrinsics, CameraIntrinsics, Pose2};
use crate::sensors::LidarConfig;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::str::FromStr;

/// The scenario scripts of issue 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioKind {
    /// The route once; nothing changes.
    Static,
    /// The route with `kidnaps` teleports, back to a visited place where one is over 6 m away;
    /// odometry reports no motion across each.
    Kidnap,
    /// Two passes; before the second, 21 objects are removed (3/10/4/1 per corner).
    Dynamic,
    /// The route under a photometric noise level (default +10 %) and a chosen sun.
    Illumination,
    /// Two runs on different days: other sun, six objects moved, the second starting elsewhere.
    Sessions,
}

impl ScenarioKind {
    pub const ALL: [ScenarioKind; 5] = [
        Self::Static,
        Self::Kidnap,
        Self::Dynamic,
        Self::Illumination,
        Self::Sessions,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Self::Static => "static",
            Self::Kidnap => "kidnap",
            Self::Dynamic => "dynamic",
            Self::Illumination => "illumination",
            Self::Sessions => "sessions",
        }
    }
}

impl FromStr for ScenarioKind {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, SimError> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                SimError::Options(format!(
                    "unknown scenario {s:?}; expected one of static, kidnap, dynamic, illumination, sessions"
                ))
            })
    }
}

/// The sun of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SunSetting {
    /// The scenario's own choice (10 h; sessions: 10 h then 15 h).
    Default,
    Off,
    TimeOfDay(f64),
    At(SunPosition),
}

/// Camera image size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Resolution {
    pub width: u32,
    pub height: u32,
}

impl Resolution {
    pub const VGA: Resolution = Resolution {
        width: 640,
        height: 480,
    };
    pub const QVGA: Resolution = Resolution {
        width: 320,
        height: 240,
    };

    /// The Kinect intrinsics at this size.
    pub fn intrinsics(self) -> CameraIntrinsics {
        CameraIntrinsics::kinect_640x480().scaled(self.width, self.height)
    }
}

impl FromStr for Resolution {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, SimError> {
        match s {
            "640x480" => Ok(Self::VGA),
            "320x240" => Ok(Self::QVGA),
            _ => Err(SimError::Options(format!(
                "resolution {s:?}: expected 320x240 or 640x480"
            ))),
        }
    }
}

/// Everything a run can be told. `Default` is the documented default run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    pub seed: u64,
    /// Stop after this many frames (default: the scenario's full length).
    pub frames: Option<usize>,
    /// Stop after this many seconds (the smaller limit wins).
    pub duration_s: Option<f64>,
    pub resolution: Resolution,
    pub camera_mount: CameraExtrinsics,
    /// Frames per second (camera, lidar and odometry are sampled together). Default 10 Hz.
    pub rate_hz: f64,
    /// Photometric "+x %" noise (§14.6); `None` = 0, except `illumination`, which defaults to 10.
    pub noise_pct: Option<f64>,
    pub sun: SunSetting,
    pub lamps_on: bool,
    /// Number of kidnaps of the `kidnap` scenario.
    pub kidnaps: usize,
    /// Number of kidnaps in the second run of the `sessions` scenario (default 0).
    pub session_kidnaps: usize,
    pub odometry: OdometryModel,
    pub lidar: LidarConfig,
    /// Lidar range noise σ, metres.
    pub lidar_sigma_m: f64,
    /// Kinect-like depth noise and dropouts; off gives exact depth (glass still reads 0).
    pub depth_noise: bool,
    /// σ of the per-pixel colour noise, in grey levels.
    pub rgb_noise: f64,
    /// Render the RGB-D camera; off gives frames with odometry and lidar only (much faster).
    pub camera: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            seed: 1,
            frames: None,
            duration_s: None,
            resolution: Resolution::QVGA,
            camera_mount: CameraExtrinsics::default(),
            rate_hz: 10.0,
            noise_pct: None,
            sun: SunSetting::Default,
            lamps_on: true,
            kidnaps: 3,
            session_kidnaps: 0,
            odometry: OdometryModel::default(),
            lidar: LidarConfig::default(),
            lidar_sigma_m: 0.01,
            depth_noise: true,
            rgb_noise: 1.5,
            camera: true,
        }
    }
}

impl SimOptions {
    /// Refuses options no run can have.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |m: &str| Err(SimError::Options(m.into()));
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 100.0) {
            return bad("rate_hz must be in (0, 100]");
        }
        if self.frames == Some(0) {
            return bad("frames must be at least 1");
        }
        if let Some(d) = self.duration_s
            && !(d.is_finite() && d > 0.0)
        {
            return bad("duration_s must be a positive number");
        }
        if let Some(p) = self.noise_pct
            && !(p.is_finite() && (-100.0..=100.0).contains(&p))
        {
            return bad("noise_pct must be within ±100");
        }
        if !self.camera_mount.is_finite() {
            return bad("camera_mount must be finite");
        }
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        if !(non_negative(self.rgb_noise) && non_negative(self.lidar_sigma_m)) {
            return bad("noise levels must be non-negative");
        }
        if let SunSetting::TimeOfDay(h) = self.sun
            && !h.is_finite()
        {
            return bad("sun time of day must be finite");
        }
        if self.kidnaps > 50 || self.session_kidnaps > 50 {
            return bad("at most 50 kidnaps");
        }
        Ok(())
    }
}

/// A teleport: between frame `frame_index − 1` and `frame_index` the robot was carried.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Kidnap {
    pub frame_index: usize,
    pub stamp: f64,
    pub before: Pose2,
    pub after: Pose2,
}

/// Whether an object disappeared or appeared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ChangeKind {
    Removed,
    Added,
}

/// One object change. `frame_index` is the first frame that shows it (`None`: after the run).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectChange {
    pub stamp: f64,
    pub frame_index: Option<usize>,
    pub object_id: u32,
    pub zone: String,
    pub kind: ChangeKind,
    pub footprint: Footprint,
}

/// The lighting of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LightingTruth {
    pub sun: Option<SunPosition>,
    pub lamps_on: bool,
    pub noise_pct: f64,
    pub brightness: f64,
    pub contrast: f64,
}

/// Everything the scenario did, for scoring (written as events.json).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioTruth {
    pub scenario: ScenarioKind,
    pub seed: u64,
    /// 1 or 2 (sessions).
    pub session: u32,
    pub frames: usize,
    pub rate_hz: f64,
    pub route_length_m: f64,
    pub route_duration_s: f64,
    /// True base pose of the first frame (the odometry frame starts there).
    pub start_pose: Pose2,
    pub kidnaps: Vec<Kidnap>,
    pub object_changes: Vec<ObjectChange>,
    pub lighting: LightingTruth,
}

impl ScenarioTruth {
    /// Index of the first frame after each kidnap, as the kidnap scorer takes them.
    pub fn kidnap_frames(&self) -> Vec<usize> {
        self.kidnaps.iter().map(|k| k.frame_index).collect()
    }

    /// Centres of the removed and added objects in the world frame, as the change scorer
    /// takes them.
    pub fn changed_object_centres(&self) -> Vec<PlanarPoint> {
        self.object_changes
            .iter()
            .map(|c| PlanarPoint {
                x: c.footprint.center[0],
                y: c.footprint.center[1],
            })
            .collect()
    }
}

/// The script of one run: route times per frame, which objects are present from which frame.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Route time of every frame.
    pub route_t: Vec<f64>,
    /// Frames at which the robot was carried (no odometry motion into them).
    pub kidnap_frames: Vec<usize>,
    /// (first frame, the world as it is from then on).
    pub phases: Vec<(usize, World)>,
    pub sun: Option<SunPosition>,
    pub photometric: Photometric,
    pub noise_pct: f64,
    pub truth: ScenarioTruth,
}

fn sun_of(setting: SunSetting, default_hours: f64) -> Option<SunPosition> {
    match setting {
        SunSetting::Default => SunPosition::at_time_of_day(default_hours),
        SunSetting::Off => None,
        SunSetting::TimeOfDay(h) => SunPosition::at_time_of_day(h),
        SunSetting::At(p) => Some(p),
    }
}

/// Frames of a run of `full_s` seconds, cut by the options' limits.
fn frame_count(opts: &SimOptions, full_s: f64) -> usize {
    let mut n = (full_s * opts.rate_hz).floor() as usize + 1;
    if let Some(d) = opts.duration_s {
        n = n.min((d * opts.rate_hz).floor() as usize + 1);
    }
    if let Some(f) = opts.frames {
        n = n.min(f);
    }
    n.max(1)
}

/// Builds the plans of a scenario: one, or two for `sessions`.
pub fn plan(world: &World, kind: ScenarioKind, opts: &SimOptions) -> Result<Vec<Plan>, SimError> {
    opts.validate()?;
    world.validate()?;
    let route = Route::plan(&world.route, opts.seed)?;
    let dur = route.duration_s();
    let noise_pct = opts
        .noise_pct
        .unwrap_or(if kind == ScenarioKind::Illumination {
            10.0
        } else {
            0.0
        });
    let base = |session: u32, n: usize, sun: Option<SunPosition>, start_t: f64| {
        let route_t: Vec<f64> = (0..n).map(|i| start_t + i as f64 / opts.rate_hz).collect();
        let photometric = Photometric::from_noise_pct(noise_pct);
        Plan {
            truth: ScenarioTruth {
                scenario: kind,
                seed: opts.seed,
                session,
                frames: n,
                rate_hz: opts.rate_hz,
                route_length_m: route.length_m(),
                route_duration_s: dur,
                start_pose: route.pose_at(start_t),
                kidnaps: Vec::new(),
                object_changes: Vec::new(),
                lighting: LightingTruth {
                    sun,
                    lamps_on: opts.lamps_on,
                    noise_pct,
                    brightness: photometric.brightness,
                    contrast: photometric.contrast,
                },
            },
            route_t,
            kidnap_frames: Vec::new(),
            phases: vec![(0, world.clone())],
            sun,
            photometric,
            noise_pct,
        }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(mix64(opts.seed ^ 0x5ce7_a210));
    match kind {
        ScenarioKind::Static | ScenarioKind::Illumination => {
            let n = frame_count(opts, dur);
            Ok(vec![base(1, n, sun_of(opts.sun, 10.0), 0.0)])
        }
        ScenarioKind::Kidnap => {
            let n = frame_count(opts, dur);
            let mut p = base(1, n, sun_of(opts.sun, 10.0), 0.0);
            add_kidnaps(&mut p, &route, opts, opts.kidnaps, &mut rng);
            Ok(vec![p])
        }
        ScenarioKind::Dynamic => {
            let n = frame_count(opts, 2.0 * dur);
            let mut p = base(1, n, sun_of(opts.sun, 10.0), 0.0);
            let removed = pick_removed(world, &mut rng)?;
            let change_frame = (dur * opts.rate_hz).ceil() as usize;
            let stamp = change_frame as f64 / opts.rate_hz;
            let mut after = world.clone();
            after.objects.retain(|o| !removed.contains(&o.id));
            for o in world.objects.iter().filter(|o| removed.contains(&o.id)) {
                p.truth.object_changes.push(ObjectChange {
                    stamp,
                    frame_index: (change_frame < n).then_some(change_frame),
                    object_id: o.id,
                    zone: o.zone.clone(),
                    kind: ChangeKind::Removed,
                    footprint: o.footprint(),
                });
            }
            p.phases.push((change_frame, after));
            Ok(vec![p])
        }
        ScenarioKind::Sessions => {
            let n = frame_count(opts, dur);
            let first = base(1, n, sun_of(opts.sun, 10.0), 0.0);
            let start_t = rng.random_range(0.2..0.8) * dur;
            let mut second = base(2, n, sun_of(opts.sun, 15.0), start_t);
            let moved = move_objects(world, &route, &mut rng);
            for (old, new) in &moved {
                for (o, kind) in [(old, ChangeKind::Removed), (new, ChangeKind::Added)] {
                    second.truth.object_changes.push(ObjectChange {
                        stamp: 0.0,
                        frame_index: Some(0),
                        object_id: o.id,
                        zone: o.zone.clone(),
                        kind,
                        footprint: o.footprint(),
                    });
                }
            }
            let mut day2 = world.clone();
            for (_, new) in moved {
                if let Some(o) = day2.objects.iter_mut().find(|o| o.id == new.id) {
                    *o = new;
                }
            }
            second.phases = vec![(0, day2)];
            add_kidnaps(&mut second, &route, opts, opts.session_kidnaps, &mut rng);
            Ok(vec![first, second])
        }
    }
}

/// Adds `k` kidnaps, one in the middle part of each k-th of the run.
fn add_kidnaps(p: &mut Plan, route: &Route, opts: &SimOptions, k: usize, rng: &mut ChaCha8Rng) {
    let n = p.route_t.len();
    if k == 0 || n < 3 {
        return;
    }
    let dur = route.duration_s();
    for j in 0..k {
        let lo = ((j as f64 + 0.3) / k as f64 * n as f64) as usize;
        let hi = ((j as f64 + 0.7) / k as f64 * n as f64) as usize;
        let lo = lo.max(1).min(n - 1);
        let hi = hi.clamp(lo + 1, n);
        // Carried back to a place already visited (so a map can know it) when one lies over
        // 6 m away: the first frame of the window, from a random one on, that has such a place.
        let far = |f: usize, jump: f64| {
            let before_t = p.route_t[f - 1];
            route
                .pose_at(before_t + jump + 1.0 / opts.rate_hz)
                .distance(&route.pose_at(before_t))
                > 6.0
        };
        let start = rng.random_range(lo..hi);
        let mut chosen = None;
        for f in (start..hi).chain(lo..start) {
            if p.kidnap_frames.last().is_some_and(|&last| f <= last) {
                continue;
            }
            let before_t = p.route_t[f - 1];
            if let Some(jump) = (0..32)
                .map(|_| -rng.random_range(0.25..0.75) * before_t)
                .find(|&jump| far(f, jump))
            {
                chosen = Some((f, jump));
                break;
            }
        }
        // Otherwise (early in a short run) ahead along the route, into space not yet mapped.
        if chosen.is_none() && p.kidnap_frames.last().is_none_or(|&last| start > last) {
            chosen = (0..32)
                .map(|_| rng.random_range(0.25..0.75) * dur)
                .find(|&jump| far(start, jump))
                .map(|jump| (start, jump));
        }
        let Some((f, jump)) = chosen else {
            continue;
        };
        let before = route.pose_at(p.route_t[f - 1]);
        for t in &mut p.route_t[f..] {
            *t += jump;
        }
        p.kidnap_frames.push(f);
        p.truth.kidnaps.push(Kidnap {
            frame_index: f,
            stamp: f as f64 / opts.rate_hz,
            before,
            after: route.pose_at(p.route_t[f]),
        });
    }
}

/// The thesis' 21 removals: 3 from the short passage, 10 from the long one, 4 from the hall
/// and 1 from each corner (chosen by the seed).
fn pick_removed(world: &World, rng: &mut ChaCha8Rng) -> Result<Vec<u32>, SimError> {
    let mut removed = Vec::new();
    let mut take = |ids: Vec<u32>, count: usize, what: &str| -> Result<(), SimError> {
        if ids.len() < count {
            return Err(SimError::World(format!(
                "dynamic scenario: {what} has {} objects, needs {count}",
                ids.len()
            )));
        }
        let mut ids = ids;
        ids.shuffle(rng);
        removed.extend(ids.into_iter().take(count));
        Ok(())
    };
    let in_kind = |k: ZoneKind| -> Vec<u32> {
        world
            .objects
            .iter()
            .filter(|o| world.zones.iter().any(|z| z.name == o.zone && z.kind == k))
            .map(|o| o.id)
            .collect()
    };
    take(in_kind(ZoneKind::ShortPassage), 3, "the short passage")?;
    take(in_kind(ZoneKind::LongPassage), 10, "the long passage")?;
    take(in_kind(ZoneKind::Hall), 4, "the hall")?;
    for z in world.zones.iter().filter(|z| z.kind == ZoneKind::Corner) {
        let ids = world
            .objects
            .iter()
            .filter(|o| o.zone == z.name)
            .map(|o| o.id)
            .collect();
        take(ids, 1, &z.name)?;
    }
    removed.sort_unstable();
    Ok(removed)
}

/// Moves up to six objects by 0.6–1.5 m along their passage (or within the hall), keeping
/// clear of the route, of other objects and of the zone's edges.
fn move_objects(
    world: &World,
    route: &Route,
    rng: &mut ChaCha8Rng,
) -> Vec<(super::world::Object, super::world::Object)> {
    let mut ids: Vec<usize> = (0..world.objects.len()).collect();
    ids.shuffle(rng);
    let samples: Vec<Pose2> = (0..2000)
        .map(|i| route.pose_at(route.duration_s() * f64::from(i) / 2000.0))
        .collect();
    let mut placed: Vec<super::world::Object> = world.objects.clone();
    let mut moved = Vec::new();
    for idx in ids {
        if moved.len() == 6 {
            break;
        }
        let old = world.objects[idx].clone();
        let Some(zone) = world.zones.iter().find(|z| z.name == old.zone) else {
            continue;
        };
        for _ in 0..20 {
            let d = rng.random_range(0.6..1.5) * if rng.random::<bool>() { 1.0 } else { -1.0 };
            let (dx, dy) = match zone.kind {
                ZoneKind::ShortPassage => (0.0, d),
                ZoneKind::Hall => (d, rng.random_range(-1.0..1.0)),
                _ => (d, 0.0),
            };
            let mut new = old.clone();
            new.x_m += dx;
            new.y_m += dy;
            let r = new.size_m[0].hypot(new.size_m[1]) / 2.0;
            let inside = new.footprint().polygon.iter().all(|q| {
                q[0] >= zone.min[0] + 0.02
                    && q[0] <= zone.max[0] - 0.02
                    && q[1] >= zone.min[1] + 0.02
                    && q[1] <= zone.max[1] - 0.02
            });
            let clear_route = samples
                .iter()
                .all(|p| (p.x - new.x_m).hypot(p.y - new.y_m) > r + 0.55);
            let clear_others = placed.iter().filter(|o| o.id != new.id).all(|o| {
                (o.x_m - new.x_m).hypot(o.y_m - new.y_m)
                    > r + o.size_m[0].hypot(o.size_m[1]) / 2.0 + 0.1
            });
            if inside && clear_route && clear_others {
                placed[idx] = new.clone();
                moved.push((old, new));
                break;
            }
        }
    }
    moved.sort_by_key(|(o, _)| o.id);
    moved
}
