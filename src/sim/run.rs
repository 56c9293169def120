//! A planned run and its lazy frame iterator: each frame is rendered when it is asked for.

use super::SimError;
use super::noise::{DepthNoise, depth_to_raw, gaussian, mix64};
use super::odometry::WheelOdometry;
use super::render::lidar::scan_ranges;
use super::render::{Lighting, Scene, Scratch, View, render};
use super::route::Route;
use super::scenarios::{Plan, ScenarioKind, ScenarioTruth, SimOptions, plan};
use super::world::World;
use crate::geometry::{Pose2, Pose3};
use crate::sensors::{DepthImage, Frame, Odometry, RgbImage, Scan, SensorConfig};
use image::GrayImage;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// One simulated time step: the sensor frame as a robot would send it, and the truth behind it.
#[derive(Debug, Clone)]
pub struct SimFrame {
    pub index: usize,
    /// Stamp, wheel odometry, RGB, 16-bit depth and the lidar scan.
    pub frame: Frame,
    /// True base pose in the world frame.
    pub base_truth: Pose2,
    /// True camera pose (camera-to-world, optical frame).
    pub camera_truth: Pose3,
    /// 255 where a key light is blocked (see `render::lighting`); 0×0 without the camera.
    pub shadow_mask: GrayImage,
    /// 255 where the specular term exceeds the highlight threshold.
    pub highlight_mask: GrayImage,
}

/// Builds runs of a scenario.
pub struct Scenario;

impl Scenario {
    /// The run of `kind` in the default world (for `sessions`: the first session). Named `new`
    /// because a scenario exists only as the run it scripts.
    #[allow(clippy::new_ret_no_self)]
    pub fn new(kind: ScenarioKind, opts: &SimOptions) -> Result<SimRun, SimError> {
        Self::in_world(super::default_world(), kind, opts)
    }

    /// The run of `kind` in `world` (for `sessions`: the first session).
    pub fn in_world(
        world: World,
        kind: ScenarioKind,
        opts: &SimOptions,
    ) -> Result<SimRun, SimError> {
        Self::runs_in_world(world, kind, opts)?
            .into_iter()
            .next()
            .ok_or_else(|| SimError::Options("the scenario produced no run".into()))
    }

    /// Both runs of the `sessions` scenario in the default world.
    pub fn sessions(opts: &SimOptions) -> Result<(SimRun, SimRun), SimError> {
        let mut runs = Self::runs_in_world(super::default_world(), ScenarioKind::Sessions, opts)?;
        let second = runs.pop();
        let first = runs.pop();
        first
            .zip(second)
            .ok_or_else(|| SimError::Options("sessions needs two runs".into()))
    }

    /// Every run of `kind` in `world`: one, or two for `sessions`.
    pub fn runs_in_world(
        world: World,
        kind: ScenarioKind,
        opts: &SimOptions,
    ) -> Result<Vec<SimRun>, SimError> {
        let route = Arc::new(Route::plan(&world.route, opts.seed)?);
        let world = Arc::new(world);
        plan(&world, kind, opts)?
            .into_iter()
            .map(|p| SimRun::new(world.clone(), route.clone(), p, opts.clone()))
            .collect()
    }
}

/// A planned run: its sensors, its ground truth, and its frames on demand.
#[derive(Debug, Clone)]
pub struct SimRun {
    world: Arc<World>,
    route: Arc<Route>,
    plan: Plan,
    scenes: Vec<(usize, Arc<Scene>)>,
    opts: SimOptions,
    sensors: SensorConfig,
}

impl SimRun {
    fn new(
        world: Arc<World>,
        route: Arc<Route>,
        plan: Plan,
        opts: SimOptions,
    ) -> Result<Self, SimError> {
        let scenes = plan
            .phases
            .iter()
            .map(|(start, w)| Ok((*start, Arc::new(Scene::build(w, &|_| true)?))))
            .collect::<Result<Vec<_>, SimError>>()?;
        let sensors = SensorConfig {
            camera: opts.resolution.intrinsics(),
            camera_mount: opts.camera_mount,
            depth_scale: 5000.0,
            lidar: Some(opts.lidar),
        };
        sensors.validate()?;
        Ok(Self {
            world,
            route,
            plan,
            scenes,
            opts,
            sensors,
        })
    }

    /// The sensors the frames come from (camera, mount, depth scale, lidar).
    pub fn sensor_config(&self) -> SensorConfig {
        self.sensors
    }

    /// What the scenario did: kidnaps, object changes, lighting.
    pub fn truth(&self) -> &ScenarioTruth {
        &self.plan.truth
    }

    /// The world at the start of the run.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world as it is at frame `index` (objects removed or moved by then).
    pub fn world_at(&self, index: usize) -> &World {
        let i = self.plan.phases.partition_point(|(s, _)| *s <= index);
        &self.plan.phases[i.saturating_sub(1)].1
    }

    /// The scenario this run belongs to.
    pub fn kind(&self) -> ScenarioKind {
        self.plan.truth.scenario
    }

    /// The options the run was made with.
    pub fn options(&self) -> &SimOptions {
        &self.opts
    }

    /// The timed route.
    pub fn route(&self) -> &Route {
        &self.route
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.plan.route_t.len()
    }

    /// Whether the run has no frames (never: at least one).
    pub fn is_empty(&self) -> bool {
        self.plan.route_t.is_empty()
    }

    /// The stamp of frame `index`, seconds.
    pub fn stamp(&self, index: usize) -> f64 {
        index as f64 / self.opts.rate_hz
    }

    /// True base pose at frame `index` (no rendering).
    pub fn base_truth(&self, index: usize) -> Pose2 {
        self.route
            .pose_at(self.plan.route_t[index.min(self.len() - 1)])
    }

    /// The lights of this run.
    pub fn lighting(&self) -> Lighting {
        Lighting {
            sun: self.plan.sun,
            lamps_on: self.opts.lamps_on,
        }
    }

    fn scene_at(&self, index: usize) -> &Arc<Scene> {
        let i = self.scenes.partition_point(|(s, _)| *s <= index);
        &self.scenes[i.saturating_sub(1)].1
    }

    /// Renders the camera view (no noise) of an arbitrary base pose with the scene of frame
    /// `index`: for tests and measurements.
    pub fn render_view(&self, index: usize, base: &Pose2) -> View {
        let cam = self.opts.camera_mount.camera_pose(base);
        render(
            self.scene_at(index),
            &self.lighting(),
            &cam,
            &self.sensors.camera,
            &mut Scratch::default(),
        )
    }

    /// The frames, rendered one by one as the iterator is advanced.
    pub fn frames(&self) -> SimFrames<'_> {
        SimFrames {
            run: self,
            next: 0,
            odometry: WheelOdometry::new(self.opts.odometry),
            odo_rng: ChaCha8Rng::seed_from_u64(mix64(self.opts.seed ^ 0x0d0_0e7e)),
            scratch: Scratch::default(),
        }
    }
}

/// The lazy iterator over a run's frames.
pub struct SimFrames<'a> {
    run: &'a SimRun,
    next: usize,
    odometry: WheelOdometry,
    odo_rng: ChaCha8Rng,
    scratch: Scratch,
}

impl SimFrames<'_> {
    /// Integrates the encoders from the previous frame's route time to this one's.
    fn advance_odometry(&mut self, i: usize) {
        let run = self.run;
        if i == 0 || run.plan.kidnap_frames.contains(&i) {
            return;
        }
        let (t0, t1) = (run.plan.route_t[i - 1], run.plan.route_t[i]);
        let dt = 1.0 / run.opts.odometry.rate_hz;
        let steps = ((t1 - t0) / dt).round().max(1.0) as usize;
        let mut prev = run.route.pose_at(t0);
        for s in 1..=steps {
            let p = run.route.pose_at(t0 + (t1 - t0) * s as f64 / steps as f64);
            self.odometry.step(&prev, &p, &mut self.odo_rng);
            prev = p;
        }
    }

    /// The frame's random stream for one sensor (`salt`), so that a run without the camera
    /// gets the same lidar noise as one with it.
    fn sensor_rng(&self, i: usize, salt: u64) -> ChaCha8Rng {
        let run = self.run;
        ChaCha8Rng::seed_from_u64(mix64(
            run.opts.seed.wrapping_mul(0x9e37)
                ^ (i as u64)
                ^ (u64::from(run.plan.truth.session) << 48)
                ^ salt.wrapping_mul(0xa24b_aed4_963e_e407),
        ))
    }

    /// The RGB image, 16-bit depth and truth masks seen from `camera`.
    fn render_camera(
        &mut self,
        i: usize,
        scene: &Scene,
        camera: &Pose3,
    ) -> Result<(RgbImage, DepthImage, GrayImage, GrayImage), SimError> {
        let run = self.run;
        let view = render(
            scene,
            &run.lighting(),
            camera,
            &run.sensors.camera,
            &mut self.scratch,
        );
        let mut rng = self.sensor_rng(i, 0);
        let (w, h) = (view.width, view.height);
        let mut rgb = view.rgb.clone();
        add_rgb_noise(&mut rgb, run.opts.rgb_noise, rng_seed(&mut rng));
        run.plan.photometric.apply_all(&mut rgb);
        let rgb = RgbImage::from_raw(w, h, rgb)
            .ok_or_else(|| SimError::Encode("rgb buffer does not match its size".into()))?;
        let noise = DepthNoise::default();
        let raw: Vec<u16> = view
            .depth_m
            .iter()
            .zip(&view.cos_incidence)
            .map(|(&z, &c)| {
                let z = f64::from(z);
                let reading = if z <= 0.0 {
                    None
                } else if run.opts.depth_noise {
                    noise.apply(z, f64::from(c), &mut rng)
                } else {
                    Some(z)
                };
                depth_to_raw(reading, f64::from(run.sensors.depth_scale))
            })
            .collect();
        let depth = DepthImage::new(w, h, raw, run.sensors.depth_scale)?;
        let mask = |data: Vec<u8>| {
            GrayImage::from_raw(w, h, data)
                .ok_or_else(|| SimError::Encode("mask buffer does not match its size".into()))
        };
        Ok((rgb, depth, mask(view.shadow)?, mask(view.highlight)?))
    }

    fn render_frame(&mut self, i: usize) -> Result<SimFrame, SimError> {
        self.advance_odometry(i);
        let run = self.run;
        let base = run.base_truth(i);
        let camera = run.opts.camera_mount.camera_pose(&base);
        let scene = run.scene_at(i).clone();
        let (rgb, depth, shadow_mask, highlight_mask) = if run.opts.camera {
            let (rgb, depth, shadow, highlight) = self.render_camera(i, &scene, &camera)?;
            (Some(rgb), Some(depth), shadow, highlight)
        } else {
            (None, None, GrayImage::new(0, 0), GrayImage::new(0, 0))
        };
        let mut rng = self.sensor_rng(i, 1);
        let lidar = run.opts.lidar;
        let ranges: Vec<f32> = scan_ranges(&scene, &base, &lidar, &mut self.scratch)
            .into_iter()
            .map(|r| {
                if r.is_finite() {
                    (f64::from(r) + run.opts.lidar_sigma_m * gaussian(&mut rng)) as f32
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        let scan = Scan::new(
            lidar.angle_min_rad,
            lidar.angle_max_rad,
            lidar.angle_increment_rad,
            lidar.range_min_m,
            lidar.range_max_m,
            &ranges,
        )?;
        let o = self.odometry.pose();
        let odometry = Odometry::new(o.x, o.y, o.theta)?;
        let frame = Frame::new(
            run.stamp(i),
            Some(odometry),
            rgb,
            depth,
            Some(scan),
            &run.sensors,
        )?;
        Ok(SimFrame {
            index: i,
            frame,
            base_truth: base,
            camera_truth: camera,
            shadow_mask,
            highlight_mask,
        })
    }
}

fn rng_seed(rng: &mut ChaCha8Rng) -> u64 {
    use rand::Rng;
    rng.random()
}

/// Adds triangular noise of standard deviation `sigma` grey levels from a per-pixel hash.
fn add_rgb_noise(rgb: &mut [u8], sigma: f64, seed: u64) {
    if sigma <= 0.0 {
        return;
    }
    // u1 + u2 − 1 is triangular on [−1, 1] with variance 1/6.
    let a = sigma * 6f64.sqrt();
    for (i, v) in rgb.iter_mut().enumerate() {
        let h = mix64(seed ^ (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let u1 = (h & 0xffff_ffff) as f64 / 4_294_967_296.0;
        let u2 = (h >> 32) as f64 / 4_294_967_296.0;
        let n = (u1 + u2 - 1.0) * a;
        *v = (f64::from(*v) + n).round().clamp(0.0, 255.0) as u8;
    }
}

impl Iterator for SimFrames<'_> {
    type Item = Result<SimFrame, SimError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.run.len() {
            return None;
        }
        let i = self.next;
        self.next += 1;
        Some(self.render_frame(i))
    }

    /// Skips `n` frames without rendering them (their odometry is still integrated, so the
    /// frame returned is the one `next` would give after `n` calls).
    fn nth(&mut self, n: usize) -> Option<Self::Item> {
        for _ in 0..n {
            if self.next >= self.run.len() {
                return None;
            }
            self.advance_odometry(self.next);
            self.next += 1;
        }
        self.next()
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.run.len() - self.next;
        (left, Some(left))
    }
}

impl ExactSizeIterator for SimFrames<'_> {}
