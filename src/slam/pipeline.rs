//! `Session::process(Frame) -> FrameResult`: the one entry point of the engine, used by the
//! server, `dikslam run` and the tests alike.

use super::carry::{View, view_jumped};
use super::changes::{ChangeKind, ChangeRegion, ChangeTracker};
use super::config::{ConfigError, OdometrySource, SessionConfig, SessionMode};
use super::dynamic_grid::DynamicGrid;
use super::keyframes::{AnchoredTrajectory, Keyframe};
use super::kidnap::{KidnapCause, KidnapDetector, PlaceTrack};
use super::likelihood_field::{BeamModel, FieldCache};
use super::local_map::LocalMap;
use super::loop_closure::LoopCloser;
use super::map_render::{render_keyframes, to_occupancy_map};
use super::mcl::{
    BeamSet, Particle, ParticleFilter, gate_half_widths, mean_log_score, step_mahalanobis2,
};
use super::occupancy_map::OccupancyMap;
use super::place_recognition::{
    Candidate, PlaceIndex, looks_alike, rank_signatures, verify, verify_anchored,
};
use super::scan_descriptor::ScanDescriptor;
use super::scan_matcher::{ScanMatcherConfig, SearchWindow, is_narrow, scan_points};
use crate::geometry::{OffPlane, Pose2, Pose3, wrap_angle};
use crate::sensors::{Frame, Scan, SensorError, VirtualScanConfig, virtual_scan};
use crate::vision::filters::{FilterConfig, filter_frame};
use crate::vision::{GreyImage, RgbdOdometry, Signature, SignatureConfig, TrackStatus};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use thiserror::Error;

/// Why the engine refused a frame or a request. A refused frame leaves the session unchanged.
#[derive(Debug, Error)]
pub enum SlamError {
    #[error(transparent)]
    Sensor(#[from] SensorError),
    #[error("stamp: {got} is before the previous frame's {last}")]
    StampBackwards { got: f64, last: f64 },
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("reference map {0:?}: {1}")]
    ReferenceMap(String, String),
}

/// What the engine believes about its own pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackingStatus {
    Initialising,
    Tracking,
    Kidnapped,
    Relocalised,
    Lost,
}

/// Something that happened while processing a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    KidnapDetected {
        stamp: f64,
        cause: KidnapCause,
    },
    Relocalised {
        stamp: f64,
        /// The reference map the robot is now in; `None` for the session's own map.
        map_id: Option<String>,
        pose: Pose2,
    },
    /// A bad-fit kidnap that no place confirmed within `kidnap.resume_after_m` of driving: taken
    /// for a false alarm, tracking goes on from the dead-reckoned `pose`.
    TrackingResumed {
        stamp: f64,
        pose: Pose2,
    },
    LoopClosed {
        stamp: f64,
        from_keyframe: usize,
        to_keyframe: usize,
    },
    ChangeDetected {
        stamp: f64,
        region_id: u64,
        change: ChangeKind,
        centroid_x_m: f64,
        centroid_y_m: f64,
        area_m2: f64,
    },
}

/// Milliseconds one stage of the pipeline took on this frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageTiming {
    pub stage: String,
    pub ms: f64,
}

/// The engine's answer to one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameResult {
    pub stamp: f64,
    /// Base pose in the map frame.
    pub pose: Pose2,
    /// Camera pose in the map frame, from the base pose and the camera mount.
    #[serde(skip)]
    pub camera_pose: Pose3,
    pub status: TrackingStatus,
    /// §10 fit score s_t of the best particle in [0, 1]; `None` when the frame was not scored.
    pub fit_score: Option<f64>,
    pub events: Vec<Event>,
    pub timings: Vec<StageTiming>,
}

impl FrameResult {
    /// Whether the engine flags a kidnap on this frame: a detection, or still kidnapped.
    pub fn flags_kidnap(&self) -> bool {
        self.status == TrackingStatus::Kidnapped
            || self
                .events
                .iter()
                .any(|e| matches!(e, Event::KidnapDetected { .. }))
    }
}

/// A map to relocalise against: the grid snapshot and the keyframes it was built from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceMap {
    pub map: OccupancyMap,
    pub keyframes: Vec<Keyframe>,
}

struct StoredReference {
    id: String,
    map: ReferenceMap,
    index: PlaceIndex,
}

/// A verified place: keyframe `keyframe` of the own map (`reference: None`) or of a stored map,
/// and the base pose the match put the robot at, in that map's frame.
struct Relocalisation {
    reference: Option<usize>,
    keyframe: usize,
    pose: Pose2,
    /// Fraction of the scan the verifying match explains.
    score: f64,
}

/// The best verified place if it explains at least `min_score` of the scan and no other place
/// (over 2 m away, or in another map) comes within 0.1 of it: in a corridor, several places fit
/// and none may be trusted (the §11 distinctiveness test, on verified scores).
fn distinct_best(verified: Vec<Relocalisation>, min_score: f64) -> Option<Relocalisation> {
    let (i, best) = verified
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.score.total_cmp(&b.1.score).then(b.0.cmp(&a.0)))?;
    let rival = verified.iter().enumerate().any(|(j, r)| {
        j != i
            && r.score > best.score - 0.1
            && (r.reference != best.reference || r.pose.distance(&best.pose) > 2.0)
    });
    if best.score < min_score || rival {
        return None;
    }
    verified.into_iter().nth(i)
}

/// The planar measurement of one frame: a lidar scan, or the virtual scan of its depth image.
struct Measurement {
    scan: Scan,
    mount: Pose2,
    clear_ranges_m: Option<Vec<Option<f32>>>,
}

struct Timer {
    start: Instant,
    out: Vec<StageTiming>,
}

impl Timer {
    fn new() -> Self {
        Self {
            start: Instant::now(),
            out: Vec::new(),
        }
    }
    fn lap(&mut self, stage: &str) {
        let now = Instant::now();
        self.out.push(StageTiming {
            stage: stage.to_string(),
            ms: (now - self.start).as_secs_f64() * 1e3,
        });
        self.start = now;
    }
}

/// Occupied cells that may appear or vanish before the likelihood field is rebuilt early (it
/// sees nothing else of the grid; free space and unknown cells do not count).
const FIELD_MAX_FLIPS: usize = 100;

/// Beams of a narrow view in mapped space that the particles are weighed on, at least.
const MIN_NARROW_SCORED_BEAMS: usize = 20;
/// A cloud whose heading σ dead reckoning spread past this (a stretch with nothing in range) is
/// weighed on a narrow view only with twice as many beams: on the first 20 after a 30 s blind
/// stretch (σ 12° and 1.2 m) it was pulled 2° the wrong way, and false kidnaps followed.
const SPREAD_CLOUD_SIGMA_THETA_RAD: f64 = 3.0 * std::f64::consts::PI / 180.0;

/// A search for a place elsewhere that found none is not repeated until the estimate has moved
/// this far or turned this much, or the fit has changed this much (a carry changes the view, not
/// the estimate): from nearly the same pose and view it finds none again, at up to 35 ms a frame.
const DOUBT_RETRY_M: f64 = 0.25;
const DOUBT_RETRY_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;
const DOUBT_RETRY_SCORE: f64 = 0.1;

/// A beam sees through a mapped wall only if it crosses one this far before its end: a wall
/// drawn a few centimetres short of where the beam hits is the same wall.
const SEE_THROUGH_MARGIN_M: f64 = 0.3;

/// Search window around a pending place elsewhere, followed by odometry to the next frame.
const FOLLOW_WINDOW_M: f64 = 0.5;
const FOLLOW_WINDOW_RAD: f64 = 15.0 * std::f64::consts::PI / 180.0;

/// One robot run: the engine's whole state.
pub struct Session {
    config: SessionConfig,
    rng: ChaCha8Rng,
    grid: DynamicGrid,
    field: FieldCache,
    filter: Option<ParticleFilter>,
    pose: Pose2,
    status: TrackingStatus,
    last_stamp: Option<f64>,
    last_odometry: Option<Pose2>,
    seen_odometry: bool,
    /// RGB-D odometry's state, while frames come that it runs on.
    visual: Option<RgbdOdometry>,
    /// The base pose RGB-D odometry gave on the last frame, in its own frame.
    last_visual: Option<Pose2>,
    /// The last frame with a scan or an image, to see a carry's view jump.
    last_view: Option<View>,
    /// The base's height and tilt from RGB-D odometry (level without it).
    off_plane: OffPlane,
    kidnap: KidnapDetector,
    kidnapped: bool,
    client_kidnap_flag: bool,
    /// Distance still to go after a relocalisation before the map learns again.
    probation_left_m: f64,
    /// Distance driven since a bad-fit kidnap that no place has confirmed yet.
    unconfirmed_m: Option<f64>,
    /// The estimate and fit of the last search for a place elsewhere, if it found none.
    fruitless_doubt: Option<(Pose2, f64)>,
    /// Places a narrow view has found on the last frames: it relocalises only once they agree.
    narrow_finds: PlaceTrack,
    keyframes: Vec<Keyframe>,
    /// Each keyframe's pose when its scan last went into the grid: the map is re-rendered once
    /// loop closures have moved one 5 cm from it, in one step or in many small ones.
    drawn_at: Vec<Pose2>,
    trajectory: AnchoredTrajectory,
    events: Vec<Event>,
    references: Vec<StoredReference>,
    changes: ChangeTracker,
    frames: usize,
    local_map: LocalMap,
    matcher: ScanMatcherConfig,
    /// A coarser matcher for verifying places over wide windows.
    verifier: ScanMatcherConfig,
    place_index: PlaceIndex,
    loop_closer: LoopCloser,
    /// The keyframe the next keyframe is linked to in the pose graph (`None` after a kidnap,
    /// until a relocalisation says where the robot is).
    link_from: Option<usize>,
    /// The stored map the session now lives in, once a match put it there.
    adopted: Option<String>,
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("frames", &self.frames)
            .field("pose", &self.pose)
            .field("status", &self.status)
            .field("keyframes", &self.keyframes.len())
            .finish()
    }
}

fn validate_frame(frame: &Frame, last: Option<f64>) -> Result<(), SlamError> {
    if !frame.stamp.is_finite() {
        return Err(SensorError::invalid("stamp", "must be a finite number").into());
    }
    if let Some(last) = last
        && frame.stamp < last
    {
        return Err(SlamError::StampBackwards {
            got: frame.stamp,
            last,
        });
    }
    if let Some(o) = &frame.odometry
        && !o.pose.is_finite()
    {
        return Err(SensorError::invalid("odometry", "must be finite").into());
    }
    if let Some(s) = &frame.scan {
        if !(s.angle_min_rad.is_finite()
            && s.angle_increment_rad.is_finite()
            && s.angle_increment_rad > 0.0)
        {
            return Err(SensorError::invalid("scan", "needs a finite positive angle step").into());
        }
        if s.ranges_m
            .iter()
            .any(|r| r.is_some_and(|r| !(r.is_finite() && r >= 0.0)))
        {
            return Err(
                SensorError::invalid("scan.ranges", "must be finite and non-negative").into(),
            );
        }
    }
    Ok(())
}

impl Session {
    /// Starts a session, refusing an invalid configuration.
    pub fn new(config: SessionConfig) -> Result<Self, SlamError> {
        config.validate()?;
        let mut grid = DynamicGrid::new(config.grid, config.stages.dynamic_cells);
        grid.record_settled();
        Ok(Self {
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            grid,
            field: FieldCache::default(),
            filter: None,
            pose: Pose2::identity(),
            status: TrackingStatus::Initialising,
            last_stamp: None,
            last_odometry: None,
            seen_odometry: false,
            visual: None,
            last_visual: None,
            last_view: None,
            off_plane: OffPlane::LEVEL,
            kidnap: KidnapDetector::default(),
            kidnapped: false,
            client_kidnap_flag: false,
            probation_left_m: 0.0,
            unconfirmed_m: None,
            fruitless_doubt: None,
            narrow_finds: PlaceTrack::default(),
            keyframes: Vec::new(),
            drawn_at: Vec::new(),
            trajectory: AnchoredTrajectory::default(),
            events: Vec::new(),
            references: Vec::new(),
            changes: ChangeTracker::default(),
            frames: 0,
            local_map: LocalMap::new(),
            matcher: ScanMatcherConfig::default(),
            verifier: ScanMatcherConfig {
                resolution_m: 0.1,
                blur_sigma_m: 0.1,
                coarse_step_cells: 4,
                ..ScanMatcherConfig::default()
            },
            place_index: PlaceIndex::default(),
            loop_closer: LoopCloser::new(),
            link_from: None,
            adopted: None,
            config,
        })
    }

    /// The configuration the session runs with.
    pub fn config(&self) -> &SessionConfig {
        &self.config
    }

    /// The current base pose estimate in the map frame.
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// The current tracking status.
    pub fn status(&self) -> TrackingStatus {
        self.status
    }

    /// Number of frames processed.
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// The particles with their normalised weights (empty before the first frame).
    pub fn particles(&self) -> Vec<Particle> {
        self.filter
            .as_ref()
            .map_or_else(Vec::new, |f| f.particles())
    }

    /// The keyframes of the session's map, with their current (optimised) poses.
    pub fn keyframes(&self) -> &[Keyframe] {
        &self.keyframes
    }

    /// Every event so far, in order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Every processed frame's (stamp, base pose), re-expressed after loop closures.
    pub fn trajectory(&self) -> Vec<(f64, Pose2)> {
        self.trajectory.poses(&self.keyframes)
    }

    /// Every frame's (stamp, camera pose in the map frame): the base pose of
    /// [`Self::trajectory`] with the height and tilt RGB-D odometry measured, and the mount.
    pub fn camera_trajectory(&self) -> Vec<(f64, Pose3)> {
        self.trajectory()
            .into_iter()
            .zip(self.trajectory.off_planes())
            .map(|((t, p), off)| (t, self.camera_pose(&p, off)))
            .collect()
    }

    /// The camera pose of base pose `base` with height and tilt `off`.
    fn camera_pose(&self, base: &Pose2, off: OffPlane) -> Pose3 {
        off.lift(base) * self.config.sensors.camera_mount.base_from_camera()
    }

    /// The grid as a ROS-style occupancy map.
    pub fn occupancy_map(&self) -> OccupancyMap {
        to_occupancy_map(&self.grid)
    }

    /// The engine's dynamic grid (read only).
    pub fn grid(&self) -> &DynamicGrid {
        &self.grid
    }

    /// Every change detected so far (map regions that were removed or appeared).
    pub fn changes(&self) -> Vec<ChangeRegion> {
        self.changes.reported().to_vec()
    }

    /// The client says the robot was moved: the next frame starts relocalisation.
    pub fn flag_kidnapped(&mut self) {
        self.client_kidnap_flag = true;
    }

    /// The session's map and keyframes, to be stored and relocalised against later.
    pub fn export_reference_map(&self) -> ReferenceMap {
        ReferenceMap {
            map: self.occupancy_map(),
            keyframes: self.keyframes.clone(),
        }
    }

    /// Adds a stored map to relocalise against (in `localization`/`auto` mode, or after a kidnap).
    pub fn add_reference_map(&mut self, id: String, map: ReferenceMap) -> Result<(), SlamError> {
        if map.keyframes.is_empty() {
            return Err(SlamError::ReferenceMap(id, "has no keyframes".into()));
        }
        if map.keyframes.iter().any(|k| !k.pose.is_finite()) {
            return Err(SlamError::ReferenceMap(
                id,
                "has a non-finite keyframe pose".into(),
            ));
        }
        self.references.retain(|r| r.id != id);
        let index = PlaceIndex::build(&map.keyframes);
        self.references.push(StoredReference { id, map, index });
        Ok(())
    }

    /// A stored reference map by id.
    pub fn reference_map(&self, id: &str) -> Option<&ReferenceMap> {
        self.references.iter().find(|r| r.id == id).map(|r| &r.map)
    }

    /// Ids of the stored reference maps.
    pub fn reference_map_ids(&self) -> Vec<String> {
        self.references.iter().map(|r| r.id.clone()).collect()
    }

    fn beam_model(&self) -> BeamModel {
        let m = &self.config.mcl;
        BeamModel {
            z_hit: m.z_hit,
            z_rand: m.z_rand,
            sigma_hit_m: m.sigma_hit_m.max(2.0 * self.config.grid.resolution_m),
            d_max_m: m.d_max_m,
        }
    }

    fn lidar_mount(&self) -> Pose2 {
        self.config
            .sensors
            .lidar
            .map_or_else(Pose2::identity, |l| l.mount)
    }

    /// The frame's planar measurement: its lidar scan, else the virtual scan of its depth image.
    fn measurement(&self, frame: &Frame) -> Option<Measurement> {
        if let Some(s) = &frame.scan {
            return Some(Measurement {
                scan: s.clone(),
                mount: self.lidar_mount(),
                clear_ranges_m: None,
            });
        }
        let depth = frame.depth.as_ref()?;
        let s = &self.config.sensors;
        let vs = virtual_scan(
            depth,
            &s.camera,
            &s.camera_mount,
            &VirtualScanConfig::default(),
        )
        .ok()?;
        Some(Measurement {
            scan: vs.scan,
            mount: vs.sensor_pose,
            clear_ranges_m: Some(vs.clear_range_m),
        })
    }

    /// The base pose by RGB-D odometry (§7), in its own frame, split into its planar part and
    /// its height and tilt, and whether the camera tracked this frame; `None` without
    /// registered RGB and depth of the camera's size.
    fn visual_base_pose(&mut self, frame: &Frame) -> Option<(Pose2, OffPlane, bool)> {
        let (rgb, depth) = (frame.rgb.as_ref()?, frame.depth.as_ref()?);
        let cam = self.config.sensors.camera;
        let fits = |w: u32, h: u32| w == cam.width && h == cam.height;
        if !(fits(rgb.width(), rgb.height()) && fits(depth.width, depth.height)) {
            return None;
        }
        let base_from_camera = self.config.sensors.camera_mount.base_from_camera();
        let rgbd = self.config.odometry.rgbd;
        let vo = self
            .visual
            .get_or_insert_with(|| RgbdOdometry::new(rgbd, cam, base_from_camera));
        let track = vo.track(&GreyImage::from_rgb(rgb), depth, frame.stamp);
        let (pose, off_plane) = OffPlane::split(&(track.camera * base_from_camera.inverse()));
        Some((pose, off_plane, track.status != TrackStatus::Lost))
    }

    /// The motion since the last frame from the configured source (§7, §9.2), and whether the
    /// RGB-D odometry tracked this frame, where it ran.
    fn motion_increment(&mut self, frame: &Frame) -> (Option<Pose2>, Option<bool>) {
        let wheel = match (frame.odometry, self.last_odometry) {
            (Some(o), Some(prev)) => Some(prev.between(&o.pose)),
            (Some(_), None) => Some(Pose2::identity()),
            (None, _) => None,
        };
        let wants_visual = match self.config.odometry.source {
            OdometrySource::Wheel => false,
            OdometrySource::Visual => true,
            OdometrySource::Auto => frame.odometry.is_none(),
        };
        let visual = if wants_visual {
            self.visual_base_pose(frame)
        } else {
            None
        };
        let visual_delta = match (visual, self.last_visual) {
            (Some((pose, _, true)), Some(prev)) => Some(prev.between(&pose)),
            (Some((_, _, true)), None) => Some(Pose2::identity()),
            _ => None,
        };
        self.last_visual = visual.map(|v| v.0);
        match visual {
            Some((_, off_plane, true)) if !self.config.odometry.planar_camera => {
                self.off_plane = off_plane;
            }
            Some(_) => {}
            // A gap in the RGB-D stream: the next tracked frame starts afresh, level.
            None => {
                self.visual = None;
                self.off_plane = OffPlane::LEVEL;
            }
        }
        let delta = match self.config.odometry.source {
            OdometrySource::Wheel => wheel,
            OdometrySource::Auto => wheel.or(visual_delta),
            OdometrySource::Visual => visual_delta.or(wheel),
        };
        (delta, visual.map(|v| v.2))
    }

    /// The Fourier signature of the frame's image, after the illumination filters if they are on.
    fn signature(&self, frame: &Frame) -> Option<Signature> {
        let rgb = frame.rgb.as_ref()?;
        let cfg = SignatureConfig::default();
        if self.config.stages.filters {
            let filtered = filter_frame(rgb, &FilterConfig::default()).ok()?;
            Some(Signature::from_image(&filtered.image, &cfg))
        } else {
            Some(Signature::from_image(rgb, &cfg))
        }
    }

    /// Whether the session should still look for itself in the stored maps.
    fn wants_reference(&self) -> bool {
        matches!(
            self.config.mode,
            SessionMode::Auto | SessionMode::Localization
        ) && self.adopted.is_none()
            && !self.references.is_empty()
            && !self.kidnapped
    }

    /// §11: ranks keyframes by scan descriptor (and signature, with a camera), and verifies the
    /// best by scan matching. Searches the own keyframes that `own` allows (after or while
    /// doubting a kidnap), the stored maps when `stored`. The best distinct verified one wins.
    fn relocalise(
        &self,
        meas: &Measurement,
        signature: Option<&Signature>,
        own: Option<&dyn Fn(usize) -> bool>,
        stored: bool,
    ) -> Option<Relocalisation> {
        let query = scan_points(&meas.scan, &meas.mount);
        if query.len() < 20 {
            return None;
        }
        let desc = ScanDescriptor::from_scan(&meas.scan, meas.mount);
        let kcfg = &self.config.keyframes;
        // A narrow view (a depth camera's few metres of one corner) fits many places of a
        // building; its geometric candidates count only where the image agrees too.
        let narrow = is_narrow(&meas.scan);
        let image_agrees =
            |k: &Keyframe| signature.is_some_and(|q| looks_alike(k, q, kcfg.signature_min_sim));
        let min_score = (kcfg.verify_min_score + 0.1).min(0.95);
        let mut verified: Vec<Relocalisation> = Vec::new();
        let mut consider = |reference: Option<usize>,
                            keyframes: &[Keyframe],
                            index: &PlaceIndex,
                            allowed: &dyn Fn(usize) -> bool| {
            let mut tries: Vec<(Candidate, SearchWindow)> = index
                .rank(keyframes, &desc, allowed, 3)
                .into_iter()
                .filter(|c| !narrow || keyframes.get(c.keyframe).is_some_and(image_agrees))
                .map(|c| (c, SearchWindow::new(1.5, 30f64.to_radians())))
                .collect();
            if let Some(sig) = signature {
                tries.extend(
                    rank_signatures(keyframes, sig, allowed, kcfg.signature_min_sim, 2)
                        .into_iter()
                        .map(|c| (c, SearchWindow::new(1.5, 45f64.to_radians()))),
                );
            }
            verified.extend(tries.into_iter().filter_map(|(c, window)| {
                self.verify_place(keyframes, c.keyframe, &query, narrow, &c.guess, &window)
                    .map(|r| Relocalisation { reference, ..r })
            }));
        };
        if let Some(allowed) = own
            && !self.keyframes.is_empty()
        {
            consider(None, &self.keyframes, &self.place_index, allowed);
        }
        if stored {
            for (i, r) in self.references.iter().enumerate() {
                consider(Some(i), &r.map.keyframes, &r.index, &|_| true);
            }
        }
        distinct_best(verified, min_score)
    }

    /// A verified place of the own map, farther from the estimate than its keyframe's drift
    /// allowance (nearer, it is a loop to close), that explains at least `elsewhere_min_score`
    /// of the scan and `elsewhere_margin` more than the estimate's `current` match does.
    fn place_elsewhere(
        &self,
        meas: &Measurement,
        signature: Option<&Signature>,
        current: Option<f64>,
    ) -> Option<Relocalisation> {
        // Keyframes within their drift allowance are the loop closer's business.
        let eligible = |j: usize| {
            self.keyframes.get(j).is_some_and(|k| {
                k.pose.distance(&self.pose) > self.loop_closer.drift_allowance_m(j)
            })
        };
        let k = &self.config.kidnap;
        let accept = |r: Relocalisation| {
            let far = r.pose.distance(&self.pose) > self.loop_closer.drift_allowance_m(r.keyframe);
            let better = r.score >= k.elsewhere_min_score
                && r.score >= current.unwrap_or(0.0) + k.elsewhere_margin;
            (far && better).then_some(r)
        };
        // A pending place is followed where it should now be: a search of the whole map may
        // rank it below look-alikes (a corridor's other doors) on the next frame.
        let followed = self
            .kidnap
            .pending_place(&self.pose)
            .and_then(|p| self.verify_near(meas, &p, &eligible))
            .and_then(accept);
        followed.or_else(|| accept(self.relocalise(meas, signature, Some(&eligible), false)?))
    }

    /// Verifies the scan at `guess` against the allowed keyframe nearest to it, in a small
    /// window: a place already found, followed by odometry.
    fn verify_near(
        &self,
        meas: &Measurement,
        guess: &Pose2,
        allowed: &dyn Fn(usize) -> bool,
    ) -> Option<Relocalisation> {
        let nearest = (0..self.keyframes.len())
            .filter(|&j| allowed(j))
            .min_by(|&a, &b| {
                let d = |j: usize| self.keyframes[j].pose.distance(guess);
                d(a).total_cmp(&d(b))
            })?;
        let query = scan_points(&meas.scan, &meas.mount);
        let window = SearchWindow::new(FOLLOW_WINDOW_M, FOLLOW_WINDOW_RAD);
        self.verify_place(
            &self.keyframes,
            nearest,
            &query,
            is_narrow(&meas.scan),
            guess,
            &window,
        )
    }

    /// Matches `query` at `guess` against the neighbourhood of keyframe `centre` of `keyframes`
    /// (as a place of the own map; the caller names a stored one). A narrow view that leaves a
    /// direction free (a wall seen head-on) is put where the keyframe lies along it: the image
    /// recognised that keyframe (or one the place was followed from), and the scan pins the
    /// rest. Before, such views were refused, and a depth camera carried to a wall stayed lost
    /// until it saw a corner (kidnap seed 4 at 10 Hz: 132, 51 and 260 frames).
    fn verify_place(
        &self,
        keyframes: &[Keyframe],
        centre: usize,
        query: &[[f64; 2]],
        narrow: bool,
        guess: &Pose2,
        window: &SearchWindow,
    ) -> Option<Relocalisation> {
        let matched = if narrow { verify_anchored } else { verify };
        let m = matched(keyframes, centre, 2, query, guess, window, &self.verifier)?;
        Some(Relocalisation {
            reference: None,
            keyframe: centre,
            pose: m.pose,
            score: m.score,
        })
    }

    /// Whether a search for a place elsewhere at the estimate with fit `current` would repeat
    /// the last one that found none (see [`DOUBT_RETRY_M`]).
    fn repeats_fruitless_doubt(&self, current: f64) -> bool {
        self.fruitless_doubt.is_some_and(|(pose, fit)| {
            pose.distance(&self.pose) < DOUBT_RETRY_M
                && wrap_angle(pose.theta - self.pose.theta).abs() < DOUBT_RETRY_RAD
                && (fit - current).abs() < DOUBT_RETRY_SCORE
        })
    }

    /// Puts the robot at a verified place: re-seeds the particles there (§11 step 3, tight,
    /// because the place was verified by a scan match) and links the next keyframe to it.
    fn apply_relocalisation(&mut self, r: Relocalisation, stamp: f64) -> Event {
        if let Some(i) = r.reference {
            self.adopt(i, &r, stamp);
        }
        if let Some(f) = self.filter.as_mut() {
            f.reseed(
                &[(r.pose, 1.0)],
                0.05,
                2f64.to_radians(),
                0.0,
                0.0,
                &mut self.rng,
            );
        }
        self.pose = r.pose;
        self.link_from = Some(r.keyframe);
        self.local_map.focus(r.keyframe, self.keyframes.len());
        self.field.invalidate();
        self.kidnapped = false;
        self.kidnap.reset();
        self.unconfirmed_m = None;
        self.probation_left_m = self.config.kidnap.probation_m;
        Event::Relocalised {
            stamp,
            map_id: self.adopted.clone(),
            pose: r.pose,
        }
    }

    /// Counts the distance driven since an unconfirmed bad-fit kidnap; past
    /// `kidnap.resume_after_m` the kidnap is dropped and the map learns again from the
    /// dead-reckoned pose (after the probation distance), linked to the last keyframe.
    fn resume_unconfirmed(&mut self, delta: Option<&Pose2>, stamp: f64) -> Option<Event> {
        let driven = self.unconfirmed_m.as_mut()?;
        *driven += delta.map_or(0.0, |d| d.x.hypot(d.y));
        if *driven < self.config.kidnap.resume_after_m {
            return None;
        }
        self.unconfirmed_m = None;
        self.kidnapped = false;
        self.kidnap.reset();
        self.link_from = self.keyframes.len().checked_sub(1);
        self.local_map.invalidate();
        self.probation_left_m = self.config.kidnap.probation_m;
        Some(Event::TrackingResumed {
            stamp,
            pose: self.pose,
        })
    }

    /// Moves the session into stored map `index`: its keyframes come first, the session's own
    /// keyframes follow moved into its frame, and the changes are measured against it.
    fn adopt(&mut self, index: usize, r: &Relocalisation, stamp: f64) {
        let Some(reference) = self.references.get(index) else {
            return;
        };
        let transform = r.pose.compose(&self.pose.inverse());
        let n_ref = reference.map.keyframes.len();
        // Stored stamps come from another day: shift them so the map is as fresh as now.
        let last = reference
            .map
            .keyframes
            .iter()
            .map(|k| k.stamp)
            .fold(f64::NEG_INFINITY, f64::max);
        let shift = stamp - 1.0 - last;
        let mut keyframes: Vec<Keyframe> = reference
            .map
            .keyframes
            .iter()
            .enumerate()
            .map(|(i, k)| Keyframe {
                id: i,
                stamp: k.stamp + shift,
                ..k.clone()
            })
            .collect();
        render_keyframes(&mut self.grid, &keyframes, |_| ());
        self.changes.rebase(&mut self.grid);
        let mut closer = LoopCloser::new();
        for i in 0..n_ref {
            let linked = closer.add_keyframe(&keyframes[..=i], None).and_then(|()| {
                if i == 0 {
                    Ok(())
                } else {
                    let d = keyframes[i - 1].pose.between(&keyframes[i].pose);
                    closer.add_link(i - 1, i, d)
                }
            });
            if linked.is_err() {
                return;
            }
        }
        let own = std::mem::take(&mut self.keyframes);
        for (j, k) in own.into_iter().enumerate() {
            keyframes.push(Keyframe {
                id: n_ref + j,
                pose: transform.compose(&k.pose),
                ..k
            });
            let link = if j == 0 { r.keyframe } else { n_ref + j - 1 };
            if closer
                .add_keyframe(&keyframes[..=n_ref + j], Some(link))
                .is_err()
            {
                return;
            }
        }
        for k in &keyframes[n_ref..] {
            self.grid
                .insert_scan(&k.sensor_pose(), &k.scan, None, k.stamp);
        }
        self.trajectory.rebase(n_ref, &transform);
        self.place_index = PlaceIndex::build(&keyframes);
        self.loop_closer = closer;
        self.drawn_at = keyframes.iter().map(|k| k.pose).collect();
        self.keyframes = keyframes;
        self.adopted = Some(reference.id.clone());
    }

    /// Adds a keyframe at the current pose and links it into the pose graph.
    fn add_keyframe(&mut self, meas: &Measurement, stamp: f64, signature: Option<Signature>) {
        let id = self.keyframes.len();
        self.keyframes.push(Keyframe {
            id,
            stamp,
            pose: self.pose,
            scan: meas.scan.clone(),
            sensor_mount: meas.mount,
            signature,
        });
        self.drawn_at.push(self.pose);
        let link = self.link_from.filter(|_| id > 0);
        if self.loop_closer.add_keyframe(&self.keyframes, link).is_ok() {
            self.link_from = Some(id);
        }
        self.place_index.push(&self.keyframes[id]);
    }

    /// Looks for a loop for the newest keyframe; on a verified one, adds the loop edge,
    /// optimises the pose graph, moves the estimate with the newest keyframe, and re-renders
    /// the map once a keyframe has moved 5 cm since it was drawn. (Skipping the optimisation
    /// for closures within 2 cm of the graph saved little and cost aces 0.087 → 0.106 m.)
    fn close_loop(&mut self, stamp: f64) -> Option<Event> {
        let c = self.loop_closer.search(
            &self.keyframes,
            &self.place_index,
            &self.config.keyframes,
            &self.verifier,
        )?;
        self.loop_closer.add_closure(&self.keyframes, &c).ok()?;
        let event = Event::LoopClosed {
            stamp,
            from_keyframe: c.from,
            to_keyframe: c.to,
        };
        let before = self.keyframes.get(c.to)?.pose;
        self.loop_closer.optimise(&mut self.keyframes).ok()?;
        let after = self.keyframes.get(c.to)?.pose;
        let pose = after.compose(&before.between(&self.pose));
        if let Some(f) = self.filter.as_mut() {
            f.shift(&self.pose, &pose);
        }
        self.pose = pose;
        self.local_map.invalidate();
        if self.map_drift_m() > 0.05 {
            self.rerender_map();
        }
        Some(event)
    }

    /// `stages.depth_camera_auto`: the first frame with a measurement settles the stages, and
    /// without a lidar scan (a depth camera alone) keeps only those that suit a narrow view.
    fn settle_stages(&mut self, frame: &Frame) {
        if !self.config.stages.depth_camera_auto || (frame.scan.is_none() && frame.depth.is_none())
        {
            return;
        }
        self.config.stages.depth_camera_auto = false;
        if frame.scan.is_none() {
            self.config.stages = self.config.stages.for_depth_camera();
            self.grid.set_dynamic(self.config.stages.dynamic_cells);
        }
    }

    /// Processes one frame. Frames must come in time order; a refused frame changes nothing.
    pub fn process(&mut self, frame: Frame) -> Result<FrameResult, SlamError> {
        validate_frame(&frame, self.last_stamp)?;
        self.settle_stages(&frame);
        let mut timer = Timer::new();
        let mut events = Vec::new();
        let stamp = frame.stamp;

        let (delta, visual_tracked) = self.motion_increment(&frame);
        timer.lap("odometry");
        if let Some(o) = frame.odometry {
            self.last_odometry = Some(o.pose);
            self.seen_odometry = true;
        }
        // Frames on which the RGB-D odometry is lost count as frames without odometry (§7.6):
        // a covered or carried camera is a kidnap cue.
        let odometry_ok = frame.odometry.is_some() || visual_tracked.unwrap_or(!self.seen_odometry);
        let meas = self.measurement(&frame);
        let mount = meas
            .as_ref()
            .map_or_else(|| self.lidar_mount(), |m| m.mount);
        let returns: Vec<(f64, f32)> = meas
            .as_ref()
            .map_or_else(Vec::new, |m| m.scan.returns().collect());
        let beams = BeamSet::from_returns(&returns, self.config.mcl.max_beams, &mount);
        timer.lap("measurement");

        let model = self.beam_model();
        let first = self.filter.is_none();
        if first {
            self.filter = Some(ParticleFilter::new(
                self.config.mcl,
                Pose2::identity(),
                0.02,
                1f64.to_radians(),
                &mut self.rng,
            ));
        }
        let filter = self.filter.as_mut().ok_or_else(|| {
            SlamError::Config(ConfigError {
                field: "mcl".into(),
                reason: "particle filter missing".into(),
            })
        })?;
        if !first {
            filter.predict(delta.as_ref(), &mut self.rng);
        }
        let predicted = filter.estimate();
        let prior_cov = filter.covariance(&predicted);
        timer.lap("predict");

        let max_range = returns.iter().map(|r| f64::from(r.1)).fold(0.0, f64::max);
        let radius = self
            .config
            .mcl
            .field_radius_m
            .min(max_range + self.config.mcl.d_max_m + 1.0);
        let depth = meas.as_ref().is_some_and(|m| m.clear_ranges_m.is_some());
        // A depth camera's few beams fall largely on the walls the last frames added; a field
        // that lacks them pulls the estimate back onto the mapped part, frame after frame.
        let max_flips = if depth { 0 } else { FIELD_MAX_FLIPS };
        self.field.age();
        let stale = self.field.is_stale(
            predicted.x,
            predicted.y,
            radius,
            self.config.mcl.field_every_frames,
            max_flips,
        );
        if stale && !beams.is_empty() {
            self.field
                .rebuild(&self.grid, predicted.x, predicted.y, radius, model);
        }
        timer.lap("field");

        let mut best_score = None;
        let mut n_eff = filter.len() as f64;
        let particles = filter.len() as f64;
        // A virtual scan sees only a few metres ahead, so each frame's new wall lies just past
        // the mapped part; scored, it pulls the cloud back onto the old wall (the estimate fell
        // 3 cm a frame behind odometry along a classroom). Only beams ending in mapped space at
        // the prediction are scored.
        let known;
        let scored = if depth {
            let origin = predicted.compose(&mount);
            known = beams.filtered(&predicted, |x, y| {
                self.grid.is_known_along((origin.x, origin.y), (x, y))
            });
            &known
        } else {
            &beams
        };
        // A few beams of a narrow view pick a wrong mode of a cloud that dead reckoning
        // spread (RGB-D static route, seed 3: 15 beams after 40 s blind turned it 23°).
        let enough = if depth {
            let spread = prior_cov[(2, 2)].sqrt() > SPREAD_CLOUD_SIGMA_THETA_RAD;
            scored.len() >= MIN_NARROW_SCORED_BEAMS * if spread { 2 } else { 1 }
        } else {
            !scored.is_empty()
        };
        if enough
            && let Some(field) = self.field.field()
            && field.occupied_cells() >= 50
        {
            let tau = if depth {
                self.config.mcl.depth_temperature
            } else {
                self.config.mcl.temperature
            };
            let c = filter.correct(field, scored, tau, &mut self.rng);
            best_score = Some(c.best_score);
            n_eff = c.n_eff;
        }
        let mut estimate = filter.estimate();
        timer.lap("correct");

        let mut match_score = None;
        let wheel_driven = frame.odometry.is_some() && visual_tracked != Some(true);
        if self.config.stages.scan_refinement
            && !first
            && !self.kidnapped
            && (!depth || !wheel_driven || self.config.refine.narrow_with_wheels)
            && let Some(m) = &meas
            && !self.keyframes.is_empty()
        {
            let r = self.config.refine;
            self.local_map
                .update(&self.keyframes, r.submap_keyframes, &self.matcher);
            let query = scan_points(&m.scan, &m.mount);
            let (gate_xy, gate_theta) = gate_half_widths(&prior_cov, r.max_step_chi2);
            let window = SearchWindow::new(
                r.window_xy_m.min(gate_xy),
                r.window_theta_rad.min(gate_theta),
            );
            let registered = self.local_map.register(&query, &estimate, &window);
            match_score = registered.as_ref().map(|m| m.score);
            // A virtual-scan match that moves the estimate must explain more of the scan than
            // the estimate does: a narrow view of desks or a long wall fits as well 0.3 m along.
            let supported = registered.as_ref().is_some_and(|m| {
                !depth
                    || m.displacement_m(&estimate) <= self.matcher.agree_tolerance_m
                    || m.score
                        >= self.local_map.score(&query, &estimate).unwrap_or(0.0) + r.depth_min_gain
            });
            // A match odometry cannot explain is a wrong one (a narrow view turning into new
            // space), however well it scores.
            let unconstrained = depth && registered.is_none();
            let moved_to = match registered {
                Some(m)
                    if supported
                        && m.score >= r.min_score
                        && step_mahalanobis2(&predicted, &m.pose, &prior_cov)
                            <= r.max_step_chi2 =>
                {
                    Some(m.pose)
                }
                // A narrow view of one wall leaves the match free along it, but it still pins
                // the heading and the distance to the wall. Refined from the prediction with
                // the free direction held, it corrects those and leaves the free one to
                // odometry: the filter's correction slides along it, back toward mapped space
                // (RGB-D static route: 2 mm a frame).
                _ if unconstrained => self
                    .local_map
                    .refine_holding_weak(&query, &predicted)
                    .filter(|p| {
                        p.score >= r.min_score
                            && step_mahalanobis2(&predicted, &p.pose, &prior_cov) <= r.max_step_chi2
                    })
                    .map(|p| p.pose),
                _ => None,
            };
            if let Some(pose) = moved_to {
                filter.shift(&estimate, &pose);
                estimate = pose;
                if let (Some(b), Some(field)) = (best_score, self.field.field()) {
                    let at_match = mean_log_score(field, &beams, &pose).exp();
                    best_score = Some(b.max(at_match));
                }
            }
            // A bad fit the gated search could not mend: odometry may have missed a turn or a
            // slip. Wider and wider headings are searched (the smallest turn that explains the
            // scan wins: a rectangular room looks the same turned half round), and a match is
            // taken only where it explains the scan clearly.
            let gamma = self.config.kidnap.gamma;
            let wide_view = !is_narrow(&m.scan);
            let wide =
                (r.recover_window_xy_m > 0.0 && wide_view && best_score.is_some_and(|s| s < gamma))
                    .then(|| {
                        [45f64, 90.0, 180.0].into_iter().find_map(|deg| {
                            let window = SearchWindow::new(r.recover_window_xy_m, deg.to_radians());
                            self.local_map
                                .register(&query, &predicted, &window)
                                .filter(|w| {
                                    w.score >= r.recover_min_score
                                        && w.score >= match_score.unwrap_or(0.0) + 0.2
                                })
                        })
                    })
                    .flatten();
            if let Some(w) = wide
                && let Some(field) = self.field.field()
            {
                let at_match = mean_log_score(field, &beams, &w.pose).exp();
                if at_match >= gamma {
                    filter.shift(&estimate, &w.pose);
                    estimate = w.pose;
                    best_score = Some(at_match);
                    match_score = Some(w.score);
                }
            }
        }
        self.pose = estimate;
        timer.lap("refine");

        let mut kidnap_now = None;
        let mut signature = None;
        let mut elsewhere = None;
        if self.config.stages.kidnap_recovery && !self.kidnapped {
            let known = self.grid.known_fraction(beams.endpoints_at(&self.pose));
            let in_mapped_space = known >= self.config.kidnap.min_known_fraction;
            let mut judged = best_score.filter(|_| in_mapped_space);
            if judged.is_some_and(|s| s < self.config.kidnap.gamma) && self.field.age_frames() > 0 {
                // The field may predate the walls the last frames mapped: judge on a fresh one.
                let field = self
                    .field
                    .rebuild(&self.grid, self.pose.x, self.pose.y, radius, model);
                let fresh = mean_log_score(field, &beams, &self.pose).exp();
                judged = judged.map(|s| s.max(fresh));
                best_score = best_score.map(|s| s.max(fresh));
            }
            // A narrow view's few beams are weak evidence (the RGB-D static route, seed 3, read
            // drift it later recovered from as two kidnaps).
            let sees_through = |m: &Measurement| {
                !is_narrow(&m.scan) && {
                    let o = self.pose.compose(&m.mount);
                    self.grid.see_through_fraction(
                        (o.x, o.y),
                        beams.endpoints_at(&self.pose),
                        SEE_THROUGH_MARGIN_M,
                    ) >= self.config.kidnap.see_through_fraction
                }
            };
            if !in_mapped_space
                && self.config.kidnap.see_through_fraction > 0.0
                && meas.as_ref().is_some_and(sees_through)
            {
                // Scored as no fit at all: the scan sees through mapped walls.
                judged = Some(0.0);
            }
            kidnap_now = self.kidnap.update(&self.config.kidnap, judged, odometry_ok);
            let carried = self.last_view.as_ref().is_some_and(|before| {
                frame
                    .odometry
                    .is_some_and(|o| before.stood_still_until(&o.pose))
                    && view_jumped(
                        before,
                        meas.as_ref().map(|m| &m.scan),
                        frame.rgb.as_ref(),
                        &self.config.kidnap,
                    )
            });
            if kidnap_now.is_none() && carried {
                kidnap_now = Some(KidnapCause::Carried);
            }
            if let Some(m) = &meas
                && kidnap_now.is_none()
            {
                // Doubt needs evidence: beams contradicting mapped space, not beams that end in
                // space never seen (a new room that looks like an old one).
                let current = match_score.or(best_score);
                if let Some(c) =
                    current.filter(|c| in_mapped_space && *c < self.config.kidnap.doubt_score)
                    && !self.repeats_fruitless_doubt(c)
                {
                    signature = self.signature(&frame);
                    elsewhere = self.place_elsewhere(m, signature.as_ref(), current);
                    self.fruitless_doubt = elsewhere.is_none().then_some((self.pose, c));
                }
                let place = elsewhere.as_ref().map(|r| r.pose);
                kidnap_now =
                    self.kidnap
                        .update_elsewhere(&self.config.kidnap, &self.pose, place.as_ref());
            }
            if self.client_kidnap_flag {
                kidnap_now = Some(KidnapCause::ClientFlag);
            }
        }
        self.client_kidnap_flag = false;
        if let Some(cause) = kidnap_now {
            self.kidnapped = true;
            self.link_from = None;
            self.fruitless_doubt = None;
            self.narrow_finds = PlaceTrack::default();
            self.unconfirmed_m = (cause == KidnapCause::BadFit
                && self.config.kidnap.resume_after_m > 0.0)
                .then_some(0.0);
            events.push(Event::KidnapDetected { stamp, cause });
        }
        timer.lap("kidnap");

        let mut relocalised = false;
        if kidnap_now == Some(KidnapCause::BetterPlaceElsewhere)
            && let Some(r) = elsewhere
        {
            events.push(self.apply_relocalisation(r, stamp));
            relocalised = true;
        }
        let searching = (self.kidnapped && self.config.stages.kidnap_recovery)
            || (self.wants_reference() && self.frames % 2 == 0);
        if searching && let Some(m) = &meas {
            if signature.is_none() {
                signature = self.signature(&frame);
            }
            let found = self.relocalise(
                m,
                signature.as_ref(),
                self.kidnapped.then_some(&|_| true),
                self.wants_reference(),
            );
            // A narrow view fits wrong places now and then; the right one keeps fitting as the
            // robot moves.
            let confirmed = !is_narrow(&m.scan)
                || self
                    .narrow_finds
                    .observe(&self.pose, found.as_ref().map(|r| &r.pose))
                    >= self.config.kidnap.elsewhere_frames;
            if let Some(r) = found
                && confirmed
            {
                self.narrow_finds = PlaceTrack::default();
                events.push(self.apply_relocalisation(r, stamp));
                relocalised = true;
            }
        }
        if self.kidnapped
            && !relocalised
            && let Some(e) = self.resume_unconfirmed(delta.as_ref(), stamp)
        {
            events.push(e);
        }
        timer.lap("relocalise");

        let suspect = self.config.stages.kidnap_recovery && self.kidnap.suspect();
        if !suspect
            && !relocalised
            && let Some(d) = &delta
        {
            self.probation_left_m = (self.probation_left_m - d.x.hypot(d.y)).max(0.0);
        }
        let suspect = suspect || self.probation_left_m > 0.0;
        // With the refinement stage on, a collapsed cloud is mapped too, also from a narrow
        // view on wheels, which is never refined: mapping only its confident frames helped at
        // 1 Hz and cost more at 10 Hz (RGB-D whole static route, seeds 1-4: 1.14 -> 1.29 m).
        let may_update = !self.kidnapped
            && !suspect
            && odometry_ok
            && (first || n_eff > particles / 4.0 || self.config.stages.scan_refinement);
        if let Some(m) = &meas
            && may_update
        {
            self.grid.insert_scan(
                &self.pose.compose(&m.mount),
                &m.scan,
                m.clear_ranges_m.as_deref(),
                stamp,
            );
            self.field.add_flips(self.grid.occupied_flips_last_update());
        }
        let settled = self.grid.take_settled();
        self.changes.observe(&self.grid, &settled);
        timer.lap("map_update");

        let mapping = match self.config.mode {
            SessionMode::Localization => self.adopted.is_none(),
            SessionMode::Mapping | SessionMode::Auto => true,
        };
        let mut keyframe_added = false;
        if let Some(m) = &meas
            && !self.kidnapped
            && !suspect
            && mapping
            && (self.keyframes.is_empty() || self.link_from.is_some())
        {
            let need_kf = match self.keyframes.last() {
                None => true,
                Some(k) => {
                    let d = k.pose.between(&self.pose);
                    d.x.hypot(d.y) >= self.config.keyframes.min_translation_m
                        || d.theta.abs() >= self.config.keyframes.min_rotation_rad
                }
            };
            if need_kf {
                if signature.is_none() {
                    signature = self.signature(&frame);
                }
                self.add_keyframe(m, stamp, signature.take());
                keyframe_added = true;
            }
        }
        timer.lap("keyframes");

        // Before a loop closure, which may re-render the grid and rebase the reference.
        if keyframe_added || self.frames % 10 == 0 {
            events.extend(
                self.changes
                    .detect(&self.grid, &self.config.changes, stamp)
                    .into_iter()
                    .map(|r| Event::ChangeDetected {
                        stamp,
                        region_id: r.id,
                        change: r.kind,
                        centroid_x_m: r.centroid_x_m,
                        centroid_y_m: r.centroid_y_m,
                        area_m2: r.area_m2,
                    }),
            );
        }
        timer.lap("changes");

        if keyframe_added
            && self.config.stages.loop_closure
            && let Some(e) = self.close_loop(stamp)
        {
            events.push(e);
        }
        timer.lap("loop_closure");

        self.status = if self.kidnapped {
            TrackingStatus::Kidnapped
        } else if relocalised {
            TrackingStatus::Relocalised
        } else if self.wants_reference() && self.config.mode == SessionMode::Localization {
            TrackingStatus::Lost
        } else if best_score.is_none() && self.frames < 1 {
            TrackingStatus::Initialising
        } else {
            TrackingStatus::Tracking
        };
        let anchor = self
            .link_from
            .and_then(|i| self.keyframes.get(i))
            .map(|k| (k.id, &k.pose));
        self.trajectory
            .push(stamp, &self.pose, self.off_plane, anchor);
        self.last_stamp = Some(stamp);
        if meas.is_some() || frame.rgb.is_some() {
            self.last_view = Some(View {
                scan: meas.map(|m| m.scan),
                rgb: frame.rgb,
                odometry: frame.odometry.map(|o| o.pose),
            });
        }
        self.frames += 1;
        self.events.extend(events.iter().cloned());
        timer.lap("output");
        let total: f64 = timer.out.iter().map(|t| t.ms).sum();
        timer.out.push(StageTiming {
            stage: "total".into(),
            ms: total,
        });
        Ok(FrameResult {
            stamp,
            pose: self.pose,
            camera_pose: self.camera_pose(&self.pose, self.off_plane),
            status: self.status,
            fit_score: best_score,
            events,
            timings: timer.out,
        })
    }

    /// The farthest any keyframe has moved since its scan last went into the grid, metres.
    fn map_drift_m(&self) -> f64 {
        self.keyframes
            .iter()
            .zip(&self.drawn_at)
            .map(|(k, p)| k.pose.distance(p))
            .fold(0.0, f64::max)
    }

    /// Re-renders the grid from the keyframes (after their poses moved), and change detection's
    /// reference with it.
    pub fn rerender_map(&mut self) {
        self.drawn_at = self.keyframes.iter().map(|k| k.pose).collect();
        self.changes.forget_cells();
        let changes = &mut self.changes;
        render_keyframes(&mut self.grid, &self.keyframes, |grid| {
            let settled = grid.take_settled();
            changes.observe(grid, &settled);
        });
        self.field.invalidate();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::{DepthImage, LidarConfig, Odometry};

    fn lidar_config() -> SessionConfig {
        let mut c = SessionConfig::default();
        c.sensors.lidar = Some(LidarConfig {
            angle_min_rad: -std::f64::consts::PI,
            angle_max_rad: std::f64::consts::PI - std::f64::consts::TAU / 360.0,
            angle_increment_rad: std::f64::consts::TAU / 360.0,
            range_min_m: 0.05,
            range_max_m: 20.0,
            mount: Pose2::identity(),
        });
        c.mcl.particles = 100;
        c
    }

    /// A scan inside the box [-4, 6] × [-2, 3] from base pose `p`.
    fn room_scan(p: &Pose2) -> Scan {
        box_scan(p, [-4.0, 6.0, -2.0, 3.0])
    }

    /// A scan inside the box [x0, x1] × [y0, y1] from base pose `p`.
    fn box_scan(p: &Pose2, [x0, x1, y0, y1]: [f64; 4]) -> Scan {
        let ranges: Vec<f32> = (0..360)
            .map(|i| {
                let b =
                    p.theta - std::f64::consts::PI + std::f64::consts::TAU * f64::from(i) / 360.0;
                let (s, c) = b.sin_cos();
                let tx = if c > 1e-9 {
                    (x1 - p.x) / c
                } else if c < -1e-9 {
                    (x0 - p.x) / c
                } else {
                    f64::INFINITY
                };
                let ty = if s > 1e-9 {
                    (y1 - p.y) / s
                } else if s < -1e-9 {
                    (y0 - p.y) / s
                } else {
                    f64::INFINITY
                };
                tx.min(ty) as f32
            })
            .collect();
        Scan::new(
            -std::f64::consts::PI,
            std::f64::consts::PI - std::f64::consts::TAU / 360.0,
            std::f64::consts::TAU / 360.0,
            0.05,
            20.0,
            &ranges,
        )
        .unwrap()
    }

    fn frame(t: f64, truth: &Pose2, odo: &Pose2) -> Frame {
        Frame {
            stamp: t,
            odometry: Some(Odometry::new(odo.x, odo.y, odo.theta).unwrap()),
            rgb: None,
            depth: None,
            scan: Some(room_scan(truth)),
        }
    }

    #[test]
    fn tracks_a_robot_in_a_room_despite_odometry_drift() {
        let mut s = Session::new(lidar_config()).unwrap();
        let mut odo = Pose2::identity();
        let mut truth = Pose2::identity();
        for k in 0..40 {
            let step = Pose2::new(0.1, 0.0, 0.02);
            truth = truth.compose(&step);
            // Odometry over-reads translation by 10 % and turns 20 % too much.
            odo = odo.compose(&Pose2::new(0.11, 0.0, 0.024));
            let r = s.process(frame(f64::from(k) * 0.1, &truth, &odo)).unwrap();
            assert!(r.timings.iter().any(|t| t.stage == "total"));
        }
        let err = s.pose().distance(&truth);
        // Odometry alone ends over 0.5 m off; the box room is nearly symmetric.
        assert!(err < 0.2, "{err} {:?} {:?}", s.pose(), truth);
        assert!(!s.keyframes().is_empty());
        assert_eq!(s.trajectory().len(), 40);
        let map = s.occupancy_map();
        assert!(map.cells.iter().any(|&c| c > 65));
    }

    #[test]
    fn small_keyframe_moves_add_up_to_a_rerender() {
        let mut s = Session::new(lidar_config()).unwrap();
        let mut truth = Pose2::identity();
        for k in 0..40 {
            truth = truth.compose(&Pose2::new(0.1, 0.0, 0.02));
            s.process(frame(f64::from(k) * 0.1, &truth, &truth))
                .unwrap();
        }
        assert!(s.keyframes.len() > 2, "{}", s.keyframes.len());
        assert_eq!(s.map_drift_m(), 0.0);
        let nudge = |s: &mut Session| {
            for k in &mut s.keyframes {
                k.pose = Pose2::new(k.pose.x + 0.03, k.pose.y, k.pose.theta);
            }
        };
        nudge(&mut s);
        assert!((s.map_drift_m() - 0.03).abs() < 1e-9);
        nudge(&mut s);
        assert!((s.map_drift_m() - 0.06).abs() < 1e-9, "two 3 cm moves");
        s.rerender_map();
        assert_eq!(s.map_drift_m(), 0.0);
    }

    #[test]
    fn the_likelihood_field_serves_field_every_frames_frames() {
        let mut c = lidar_config();
        c.mcl.field_every_frames = 3;
        let mut s = Session::new(c).unwrap();
        let still = Pose2::identity();
        let ages: Vec<usize> = (0..12)
            .map(|k| {
                s.process(frame(f64::from(k) * 0.1, &still, &still))
                    .unwrap();
                s.field.age_frames()
            })
            .collect();
        // Built on the first frame, rebuilt on the second (the first scan flipped its cells),
        // then every third.
        assert_eq!(ages, [0, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1]);
    }

    #[test]
    fn the_first_measured_frame_settles_the_stages_by_its_sensor() {
        let still = Pose2::identity();
        let mut with_lidar = Session::new(lidar_config()).unwrap();
        with_lidar.process(frame(1.0, &still, &still)).unwrap();
        assert_eq!(
            with_lidar.config().stages,
            SessionConfig::preset("dik").unwrap().stages
        );

        let mut depth_alone = Session::new(lidar_config()).unwrap();
        let odometry_only = Frame {
            scan: None,
            ..frame(1.0, &still, &still)
        };
        depth_alone.process(odometry_only).unwrap();
        assert!(
            depth_alone.config().stages.depth_camera_auto,
            "no measurement yet"
        );
        let c = depth_alone.config().sensors.camera;
        let wall_2m = (2.0 * depth_alone.config().sensors.depth_scale) as u16;
        let depth = DepthImage::new(
            c.width,
            c.height,
            vec![wall_2m; (c.width * c.height) as usize],
            depth_alone.config().sensors.depth_scale,
        )
        .unwrap();
        let depth_frame = Frame {
            scan: None,
            depth: Some(depth),
            ..frame(2.0, &still, &still)
        };
        depth_alone.process(depth_frame).unwrap();
        assert_eq!(
            depth_alone.config().stages,
            SessionConfig::preset("depth-camera").unwrap().stages
        );
        assert!(with_lidar.grid().is_dynamic() && !depth_alone.grid().is_dynamic());
        // Settled once: a later lidar scan changes nothing.
        depth_alone.process(frame(3.0, &still, &still)).unwrap();
        assert_eq!(
            depth_alone.config().stages,
            SessionConfig::preset("depth-camera").unwrap().stages
        );
    }

    #[test]
    fn a_refused_frame_changes_nothing() {
        let mut s = Session::new(lidar_config()).unwrap();
        s.process(frame(1.0, &Pose2::identity(), &Pose2::identity()))
            .unwrap();
        let before = (s.pose(), s.frame_count(), s.particles());
        let err = s
            .process(frame(0.5, &Pose2::identity(), &Pose2::identity()))
            .unwrap_err();
        assert!(matches!(err, SlamError::StampBackwards { .. }));
        let mut bad = frame(2.0, &Pose2::identity(), &Pose2::identity());
        bad.stamp = f64::NAN;
        assert!(s.process(bad).is_err());
        assert_eq!(before, (s.pose(), s.frame_count(), s.particles()));
    }

    #[test]
    fn a_fruitless_doubt_search_is_repeated_only_after_the_pose_or_the_fit_changes() {
        let mut s = Session::new(lidar_config()).unwrap();
        assert!(!s.repeats_fruitless_doubt(0.6), "no search has run yet");
        s.pose = Pose2::new(2.0, 1.0, 0.5);
        s.fruitless_doubt = Some((s.pose, 0.6));
        assert!(s.repeats_fruitless_doubt(0.65));
        s.pose = Pose2::new(2.3, 1.0, 0.5);
        assert!(!s.repeats_fruitless_doubt(0.6), "moved 0.3 m");
        s.pose = Pose2::new(2.0, 1.0, 0.5 + 12f64.to_radians());
        assert!(!s.repeats_fruitless_doubt(0.6), "turned 12°");
        s.pose = Pose2::new(2.0, 1.0, 0.5);
        assert!(
            !s.repeats_fruitless_doubt(0.3),
            "a carry changes the fit, not the estimate"
        );
    }

    #[test]
    fn same_seed_same_result() {
        let run = || {
            let mut s = Session::new(lidar_config()).unwrap();
            let mut odo = Pose2::identity();
            let mut truth = Pose2::identity();
            for k in 0..10 {
                truth = truth.compose(&Pose2::new(0.1, 0.0, 0.0));
                odo = odo.compose(&Pose2::new(0.12, 0.0, 0.01));
                s.process(frame(f64::from(k), &truth, &odo)).unwrap();
            }
            s.pose()
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn invalid_config_is_refused() {
        let mut c = lidar_config();
        c.mcl.particles = 0;
        assert!(matches!(Session::new(c), Err(SlamError::Config(_))));
    }

    #[test]
    fn a_turn_odometry_missed_is_found_at_once() {
        // On frame 20 the robot turns 80° while its odometry reports nothing (a lost message).
        let mut s = Session::new(lidar_config()).unwrap();
        let (mut odo, mut truth) = (Pose2::identity(), Pose2::identity());
        let step = Pose2::new(0.05, 0.0, 0.0);
        for k in 0..30 {
            if k == 20 {
                truth = truth.compose(&Pose2::new(0.0, 0.0, 80f64.to_radians()));
            }
            let r = s.process(frame(f64::from(k) * 0.5, &truth, &odo)).unwrap();
            assert!(r.events.is_empty(), "frame {k}: {:?}", r.events);
            let d = truth.between(&r.pose);
            assert!(
                d.theta.abs() < 2f64.to_radians() && d.x.hypot(d.y) < 0.05,
                "frame {k}: {:?} vs {truth:?}",
                r.pose
            );
            truth = truth.compose(&step);
            odo = odo.compose(&step);
        }
    }

    #[test]
    fn a_bad_fit_kidnap_nothing_confirms_resumes_tracking_after_the_set_distance() {
        let run = |resume_after_m: f64| {
            let mut c = lidar_config();
            c.kidnap.resume_after_m = resume_after_m;
            let mut s = Session::new(c).unwrap();
            let (mut odo, mut truth) = (Pose2::identity(), Pose2::identity());
            let mut events = Vec::new();
            for k in 0..40 {
                // From frame 10 on, scans of a 2 m box around the robot: no place in the map
                // explains them.
                let scan = if k < 10 {
                    room_scan(&truth)
                } else {
                    box_scan(&truth, [truth.x - 1.0, truth.x + 1.0, -1.0, 1.0])
                };
                let r = s
                    .process(Frame {
                        scan: Some(scan),
                        ..frame(f64::from(k), &truth, &odo)
                    })
                    .unwrap();
                events.extend(r.events.into_iter().map(|e| (k, e)));
                let step = Pose2::new(if k < 10 { 0.1 } else { 0.5 }, 0.0, 0.0);
                truth = truth.compose(&step);
                odo = odo.compose(&step);
            }
            (events, s.status())
        };
        let (events, status) = run(10.0);
        let kidnap = events
            .iter()
            .find(|(_, e)| {
                matches!(
                    e,
                    Event::KidnapDetected {
                        cause: KidnapCause::BadFit,
                        ..
                    }
                )
            })
            .map(|(k, _)| *k)
            .expect("a bad-fit kidnap");
        let resumed = events
            .iter()
            .find(|(_, e)| matches!(e, Event::TrackingResumed { .. }))
            .map(|(k, _)| *k)
            .expect("tracking resumed");
        // 10 m at 0.5 m per frame: 20 frames after the kidnap.
        assert!(
            (19..=21).contains(&(resumed - kidnap)),
            "{kidnap} {resumed}"
        );
        assert_ne!(status, TrackingStatus::Kidnapped);
        let (events, status) = run(0.0);
        assert!(
            !events
                .iter()
                .any(|(_, e)| matches!(e, Event::TrackingResumed { .. }))
        );
        assert_eq!(status, TrackingStatus::Kidnapped);
    }

    /// The kidnap events of a robot that drives 20 frames through the room, then is carried
    /// (the wheels stand still) to another spot of it, where it drives on.
    fn carry_events(carry_scan_change: f64, odometry_between: bool) -> Vec<(usize, KidnapCause)> {
        let mut c = lidar_config();
        c.kidnap.carry_scan_change = carry_scan_change;
        let mut s = Session::new(c).unwrap();
        let (mut odo, mut truth) = (Pose2::new(-2.0, 0.0, 0.0), Pose2::new(-2.0, 0.0, 0.0));
        let mut causes = Vec::new();
        for k in 0..30 {
            if k == 20 {
                truth = Pose2::new(4.0, 2.0, -2.0);
            }
            if odometry_between && k > 0 {
                let o = Odometry::new(odo.x, odo.y, odo.theta).unwrap();
                s.process(Frame::odometry_only(f64::from(k) * 0.1 - 0.05, o).unwrap())
                    .unwrap();
            }
            let r = s.process(frame(f64::from(k) * 0.1, &truth, &odo)).unwrap();
            causes.extend(r.events.iter().filter_map(|e| match e {
                Event::KidnapDetected { cause, .. } => Some((k as usize, *cause)),
                _ => None,
            }));
            let step = Pose2::new(0.1, 0.0, 0.0);
            truth = truth.compose(&step);
            if k != 19 {
                odo = odo.compose(&step);
            }
        }
        causes
    }

    #[test]
    fn a_carry_is_seen_on_its_frame_as_a_view_that_jumped_while_the_wheels_stood_still() {
        assert_eq!(carry_events(0.5, false), [(20, KidnapCause::Carried)]);
        // Odometry-only posts between the frames change nothing.
        assert_eq!(carry_events(0.5, true), [(20, KidnapCause::Carried)]);
        // Without the cue, the scan's fit tells later, if at all.
        assert!(
            carry_events(0.0, false)
                .iter()
                .all(|&(k, c)| k > 20 && c != KidnapCause::Carried)
        );
    }

    #[test]
    fn a_robot_standing_still_is_never_taken_for_carried() {
        let mut s = Session::new(lidar_config()).unwrap();
        let still = Pose2::new(1.0, 0.5, 0.3);
        for k in 0..30 {
            let r = s
                .process(frame(f64::from(k) * 0.1, &still, &still))
                .unwrap();
            assert!(
                r.events
                    .iter()
                    .all(|e| !matches!(e, Event::KidnapDetected { .. }))
            );
        }
    }
}
