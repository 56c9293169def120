//! The session configuration: sensors, seed, mode, and one switch (plus parameters) per stage.

use crate::sensors::SensorConfig;
use crate::vision::RgbdOdometryConfig;
use serde::{Deserialize, Serialize};

/// What a session does with its map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SessionMode {
    /// Build a new map (grid SLAM with MCL as the pose tracker).
    #[default]
    Mapping,
    /// Localise in a stored reference map; the map is only updated for dynamic cells.
    Localization,
    /// Start mapping and relocalise into a stored map as soon as a verified match appears.
    Auto,
}

/// §8 dynamic occupancy grid parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GridConfig {
    pub resolution_m: f64,
    /// Appear and vanish rates (1/s) of the two-state Markov chain of each cell.
    pub appear_rate_per_s: f64,
    pub vanish_rate_per_s: f64,
    pub q_hit: f64,
    pub q_miss: f64,
    pub clamp_min: f64,
    pub clamp_max: f64,
    /// Beams longer than this only clear free space up to it and mark nothing.
    pub max_insert_range_m: f64,
    /// A ray's miss is evidence of open space only this far from the surface the ray hit, or
    /// farther. Change detection calls an occupied cell removed only on such evidence: a wall
    /// mapped a few centimetres off (drift that a later loop closure takes out) and seen
    /// again at a grazing angle is missed only close to the wall.
    pub open_band_m: f64,
    /// Change detection trusts a cell's new state only from observations this close to the
    /// sensor: a surface seen far off at a grazing angle lands a cell or two off with the
    /// smallest heading error, and would flip cells that did not change.
    pub evidence_range_m: f64,
    /// Observations of a cell count towards its settling only this far apart in time: at a
    /// high frame rate consecutive scans see a cell from nearly the same place and err alike.
    pub settle_interval_s: f64,
}

impl Default for GridConfig {
    fn default() -> Self {
        Self {
            resolution_m: 0.05,
            appear_rate_per_s: 0.02,
            vanish_rate_per_s: 0.02,
            q_hit: 0.7,
            q_miss: 0.4,
            clamp_min: 0.12,
            clamp_max: 0.97,
            max_insert_range_m: 30.0,
            open_band_m: 0.125,
            evidence_range_m: 8.0,
            settle_interval_s: 0.5,
        }
    }
}

/// §9 Monte-Carlo localisation parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MclConfig {
    pub particles: usize,
    pub alpha_tt: f64,
    pub alpha_tr: f64,
    pub alpha_rr: f64,
    pub alpha_rt: f64,
    pub sigma_xy0_m: f64,
    pub sigma_theta0_rad: f64,
    pub z_hit: f64,
    pub z_rand: f64,
    pub sigma_hit_m: f64,
    pub d_max_m: f64,
    /// Likelihood temperature τ offsetting the correlation of neighbouring beams.
    pub temperature: f64,
    /// τ for a depth camera's virtual scan: its beams crowd a narrow view of a few surfaces
    /// and err together, so weighted like lidar they overrule odometry and the filter drifts.
    pub depth_temperature: f64,
    pub max_beams: usize,
    /// Rebuild the likelihood field once it has served this many frames (sooner on large
    /// changes); 6 is the setting every lidar and CARMEN number was measured with.
    pub field_every_frames: usize,
    /// Half-size of the likelihood-field window around the pose.
    pub field_radius_m: f64,
}

impl Default for MclConfig {
    fn default() -> Self {
        Self {
            particles: 500,
            alpha_tt: 0.1,
            alpha_tr: 0.02,
            alpha_rr: 0.1,
            alpha_rt: 0.1,
            sigma_xy0_m: 0.005,
            sigma_theta0_rad: 0.5f64.to_radians(),
            z_hit: 0.9,
            z_rand: 0.1,
            sigma_hit_m: 0.1,
            d_max_m: 2.0,
            temperature: 0.3,
            depth_temperature: 0.05,
            max_beams: 60,
            field_every_frames: 6,
            field_radius_m: 22.0,
        }
    }
}

/// §10 kidnap detection parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct KidnapConfig {
    /// γ: a frame whose best particle's geometric-mean beam score is below this is a bad fit.
    pub gamma: f64,
    /// K_k: consecutive bad-fit frames that make a kidnap.
    pub bad_frames: usize,
    /// A frame's fit is judged only when this fraction of its beams ends in mapped space: a
    /// robot looking into unmapped space (a narrow depth camera turning a corner) fits badly
    /// without being lost.
    pub min_known_fraction: f64,
    /// A frame mostly outside mapped space is still judged, as a bad fit, when at least this
    /// fraction of its beams pass through mapped walls: a robot carried to the frontier sees
    /// through the map, and mapping that frame would hide the kidnap. 0 turns it off.
    pub see_through_fraction: f64,
    /// K_lost: consecutive frames without odometry that make a kidnap.
    pub lost_frames: usize,
    /// A frame whose scan-to-map match explains less than this of the scan is doubtful, and
    /// the keyframes of the whole map are searched for a place that explains it better.
    pub doubt_score: f64,
    /// How much more of the scan (fraction of beams) a verified place elsewhere must explain.
    pub elsewhere_margin: f64,
    /// The least of the scan a place elsewhere must explain: on the aces log, a reversed,
    /// self-similar corridor 7 m away explained 0.84 for three frames while the estimate was right.
    pub elsewhere_min_score: f64,
    /// Consecutive doubtful frames whose places elsewhere agree (moved by odometry) that make a
    /// kidnap: in a row of identical rooms the fit stays high at the wrong place.
    pub elsewhere_frames: usize,
    /// After a relocalisation the map and keyframes wait until the robot has moved this far
    /// (m) without doubt, so that a wrong place (one of two identical rooms) is caught first.
    pub probation_m: f64,
    /// A bad-fit kidnap that no search has confirmed once the robot has driven this far (m, by
    /// odometry) is taken for a false alarm (clutter, people, a poorly mapped spot): tracking
    /// resumes from the dead-reckoned pose instead of staying lost until a known place shows
    /// up. 0 keeps it kidnapped.
    pub resume_after_m: f64,
    /// A frame on which the wheels stood still is a carry when at least this fraction of its
    /// scan's beams changed since the previous frame (a fitting scan proves nothing: a carry
    /// into an identical room fits as well). 0 turns the carry cue off.
    pub carry_scan_change: f64,
    /// Where both frames have images, a carry also needs their signatures to differ: Sim_abs
    /// below this (a robot standing still sees the same image, ≥ 935 in the simulator).
    pub carry_max_sim: f64,
}

impl Default for KidnapConfig {
    fn default() -> Self {
        Self {
            gamma: 0.35,
            bad_frames: 3,
            min_known_fraction: 0.5,
            see_through_fraction: 0.4,
            lost_frames: 15,
            doubt_score: 0.85,
            elsewhere_margin: 0.15,
            elsewhere_min_score: 0.9,
            elsewhere_frames: 3,
            probation_m: 4.0,
            resume_after_m: 10.0,
            carry_scan_change: 0.5,
            carry_max_sim: 800.0,
        }
    }
}

/// Keyframes, place recognition, verification, loop closure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct KeyframeConfig {
    pub min_translation_m: f64,
    pub min_rotation_rad: f64,
    /// Keyframes newer than this many are not loop-closure candidates.
    pub loop_min_gap: usize,
    /// Keyframes this few pose-graph edges (hops) from the newest one, through earlier loop
    /// closures, are not loop-closure candidates: a closure to them would add little. Off (0)
    /// by default: 10 cost aces and csail much of their ATE (0.11 → 0.15, 0.12 → 0.39 m).
    pub loop_min_hops: usize,
    /// Minimum verification fit score (fraction of beams explained) for a closure or relocalisation.
    pub verify_min_score: f64,
    /// Signature absolute similarity a camera candidate needs (§11 τ_abs), for the log-colour
    /// signature: in `vision_eval` (seed 1, +10 %) 90 % of queries' best right keyframe reach
    /// 617; §11's 850 suits the grey signature, whose values sit higher.
    pub signature_min_sim: f64,
    /// Signature absolute similarity a depth camera's loop closure needs between the new
    /// keyframe and one of the candidate's neighbours (0 = off). Its narrow view's match pins
    /// little: a wall seen head-on slid 0.8 m along it, a corridor fitted turned round. On the
    /// simulator's 10 Hz routes, 26 of 85 closures (dynamic, seed 2) were wrong by over 15 cm
    /// or 1.5°; lower than relocalisation's, since a revisit sees the place from elsewhere.
    pub loop_signature_min_sim: f64,
    /// §11 distinctiveness ratio Dis(b2)/Dis(b1).
    pub distinctiveness: f64,
}

impl Default for KeyframeConfig {
    fn default() -> Self {
        Self {
            min_translation_m: 0.5,
            min_rotation_rad: 15f64.to_radians(),
            loop_min_gap: 30,
            loop_min_hops: 0,
            verify_min_score: 0.6,
            signature_min_sim: 600.0,
            loop_signature_min_sim: 500.0,
            distinctiveness: 1.15,
        }
    }
}

/// Scan-to-map refinement of the estimate against the recent keyframes (a local submap).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RefineConfig {
    /// Keyframes in the local submap.
    pub submap_keyframes: usize,
    /// Half-widths of the correlative search around the filter's estimate.
    pub window_xy_m: f64,
    pub window_theta_rad: f64,
    /// Fit score (fraction of beams within 0.1 m of the submap) a match needs to be used.
    pub min_score: f64,
    /// A match may move the estimate only this far from the prediction, as a squared
    /// Mahalanobis distance under the predicted cloud's covariance (χ²₃ 99 % = 11.34): a jump
    /// odometry cannot explain is a wrong match (a narrow view turning into new space).
    pub max_step_chi2: f64,
    /// On a bad fit (below `kidnap.gamma`) the local submap is searched over every heading and
    /// this far around the prediction, for a turn or slip odometry missed (a lost message, a
    /// bump); 0 turns the search off.
    pub recover_window_xy_m: f64,
    /// The least of the scan such a wide match must explain to be taken (and 0.2 more than
    /// the gated match did).
    pub recover_min_score: f64,
    /// A virtual-scan match that moves the scan's points more than the agreement tolerance must
    /// explain this much more of the scan than the unmoved estimate does (RGB-D static route:
    /// the matcher slid 0.3–0.4 m along classroom walls and desks at equal score). A lidar's
    /// full view pins every direction; gating it too cost intel 0.078 → 0.153 m.
    pub depth_min_gain: f64,
    /// Refine a virtual scan also where wheel odometry drives the prediction. Off: against
    /// keyframes that end behind the newest wall, the match slides back along it about 1 mm a
    /// frame, which wheel odometry does not (RGB-D static route, seed 3, 120 s, loop closure
    /// off: ATE 0.017 m without, 0.059 m with). RGB-D odometry drifts more, and gains from it
    /// (the same run without wheels, loop closure on: 0.46 m without, 0.17 m with).
    pub narrow_with_wheels: bool,
}

impl Default for RefineConfig {
    fn default() -> Self {
        Self {
            submap_keyframes: 20,
            window_xy_m: 0.5,
            window_theta_rad: 15f64.to_radians(),
            min_score: 0.4,
            max_step_chi2: 11.34,
            recover_window_xy_m: 1.0,
            recover_min_score: 0.8,
            depth_min_gain: 0.1,
            narrow_with_wheels: false,
        }
    }
}

/// §8 change detection: how changed cells become reported regions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ChangeConfig {
    /// Cells a region needs before it is reported (12 at 5 cm: 0.6 m of outline).
    pub min_cells: usize,
    /// Changed cells up to this many cells apart belong to one region (4 at 5 cm: a box's faces
    /// stay one region where the cells at a corner beside a wall are left out).
    pub gap_cells: i32,
    /// A removed cell this close (in cells) to an occupied one, or an appeared cell this close
    /// to one occupied in the reference, is not a change (a wall seen a cell off).
    pub structure_margin_cells: i32,
    /// A region this close to a reported one of the same kind is the same change.
    pub same_change_radius_m: f64,
    /// A region is reported once every detection pass over this many seconds has found it
    /// (0: at once).
    pub confirm_s: f64,
    /// Regions under `min_cells` whose centres lie this close together, chained, form one
    /// object (a table's four legs are 1–3 cells each, 0.7–1.1 m apart).
    pub sparse_link_m: f64,
    /// Small regions such a chain needs to count as one object.
    pub sparse_min_parts: usize,
}

impl Default for ChangeConfig {
    fn default() -> Self {
        Self {
            min_cells: 12,
            gap_cells: 4,
            structure_margin_cells: 2,
            same_change_radius_m: 0.5,
            confirm_s: 10.0,
            sparse_link_m: 1.2,
            sparse_min_parts: 3,
        }
    }
}

/// The switches: the `baseline-mcl` preset turns all of these off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct StageSwitches {
    /// §3/§4 illumination filters on the RGB image before the signature.
    pub filters: bool,
    /// §8 state transitions of the grid cells (off: a static binary Bayes grid).
    pub dynamic_cells: bool,
    /// §10/§11 kidnap detection and relocalisation.
    pub kidnap_recovery: bool,
    /// §12 loop closure into the pose graph.
    pub loop_closure: bool,
    /// Scan-to-map refinement of the MCL estimate.
    pub scan_refinement: bool,
    /// Decide at the session's first measured frame: without a lidar scan (a depth camera
    /// alone), keep only the stages of [`StageSwitches::depth_camera`].
    pub depth_camera_auto: bool,
}

impl Default for StageSwitches {
    fn default() -> Self {
        Self {
            filters: true,
            dynamic_cells: true,
            kidnap_recovery: true,
            loop_closure: true,
            scan_refinement: true,
            depth_camera_auto: true,
        }
    }
}

impl StageSwitches {
    /// Every stage off: the thesis' original Monte-Carlo localisation.
    pub fn baseline() -> Self {
        Self {
            filters: false,
            dynamic_cells: false,
            kidnap_recovery: false,
            loop_closure: false,
            scan_refinement: false,
            depth_camera_auto: false,
        }
    }

    /// The stages that suit a depth camera alone: kidnap recovery only. With a narrow view the
    /// others cost together, none alone: on the simulator's routes (25 static runs at 10 Hz)
    /// every stage on gave a median ATE of 0.44 m (0.06-5.8), these 0.114 m; one to three of
    /// the others off, 0.29-0.48 m.
    pub fn depth_camera() -> Self {
        Self {
            kidnap_recovery: true,
            ..Self::baseline()
        }
    }

    /// Those of these stages a depth camera alone keeps (the rule is then settled).
    pub fn for_depth_camera(self) -> Self {
        let d = Self::depth_camera();
        Self {
            filters: self.filters && d.filters,
            dynamic_cells: self.dynamic_cells && d.dynamic_cells,
            kidnap_recovery: self.kidnap_recovery && d.kidnap_recovery,
            loop_closure: self.loop_closure && d.loop_closure,
            scan_refinement: self.scan_refinement && d.scan_refinement,
            depth_camera_auto: false,
        }
    }
}

/// Where the motion prediction of each frame comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OdometrySource {
    /// Wheel odometry when the frame carries it, else RGB-D odometry (a handheld camera).
    #[default]
    Auto,
    /// Wheel odometry only.
    Wheel,
    /// RGB-D odometry, and wheel odometry on frames where the camera is lost.
    Visual,
}

/// §7 motion sources.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default)]
pub struct OdometryConfig {
    pub source: OdometrySource,
    pub rgbd: RgbdOdometryConfig,
    /// Keep the camera at its mount's height and tilt even where RGB-D odometry measures them:
    /// a robot without wheel odometry, whose camera does not leave the plane. Off (§7): a
    /// handheld camera's poses carry the odometry's height, roll and pitch.
    pub planar_camera: bool,
}

/// How a session is set up: its sensors, the seed of everything random, and every stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SessionConfig {
    pub sensors: SensorConfig,
    pub seed: u64,
    pub mode: SessionMode,
    pub stages: StageSwitches,
    pub grid: GridConfig,
    pub mcl: MclConfig,
    pub kidnap: KidnapConfig,
    pub keyframes: KeyframeConfig,
    pub refine: RefineConfig,
    pub changes: ChangeConfig,
    pub odometry: OdometryConfig,
}

impl Default for SessionConfig {
    fn default() -> Self {
        Self {
            sensors: SensorConfig::default(),
            seed: 1,
            mode: SessionMode::Mapping,
            stages: StageSwitches::default(),
            grid: GridConfig::default(),
            mcl: MclConfig::default(),
            kidnap: KidnapConfig::default(),
            keyframes: KeyframeConfig::default(),
            refine: RefineConfig::default(),
            changes: ChangeConfig::default(),
            odometry: OdometryConfig::default(),
        }
    }
}

/// A configuration value that makes no sense, with the field it is about.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct ConfigError {
    pub field: String,
    pub reason: String,
}

/// Writes `overrides` into `base`, refusing keys `base` does not have.
fn merge(
    base: &mut serde_json::Value,
    overrides: &serde_json::Map<String, serde_json::Value>,
    path: &str,
) -> Result<(), ConfigError> {
    let serde_json::Value::Object(target) = base else {
        return Err(bad(path, "is not an object"));
    };
    for (key, value) in overrides {
        let field = format!("{path}.{key}");
        match target.get_mut(key) {
            None => return Err(bad(&field, "is not a configuration key")),
            Some(slot @ serde_json::Value::Object(_)) => match value {
                serde_json::Value::Object(inner) => merge(slot, inner, &field)?,
                _ => *slot = value.clone(),
            },
            Some(slot) => *slot = value.clone(),
        }
    }
    Ok(())
}

fn bad(field: &str, reason: &str) -> ConfigError {
    ConfigError {
        field: field.into(),
        reason: reason.into(),
    }
}

fn positive(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(field, "must be a positive number"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(bad(field, "must be a non-negative number"))
    }
}

/// A signature similarity (Sim_abs, §11), which lies in [0, 1000].
fn similarity(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && (0.0..=1000.0).contains(&v) {
        Ok(())
    } else {
        Err(bad(field, "must lie in [0, 1000]"))
    }
}

fn probability(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 && v < 1.0 {
        Ok(())
    } else {
        Err(bad(field, "must lie strictly between 0 and 1"))
    }
}

/// A fraction where 0 is allowed (it turns a rule off) and so is 1.
fn fraction(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(bad(field, "must lie in [0, 1]"))
    }
}

/// The names [`SessionConfig::preset`] knows.
pub const PRESETS: [&str; 4] = ["auto", "dik", "baseline-mcl", "depth-camera"];

impl SessionConfig {
    /// A named preset: `auto` (the default: every stage with a lidar, the `depth-camera` stages
    /// with a depth camera alone), `dik` (every stage, whatever the sensors), `baseline-mcl`
    /// (the thesis' original Monte-Carlo: no filters, no dynamic cells, no kidnap recovery, no
    /// loop closure) or `depth-camera` (`baseline-mcl` with kidnap recovery).
    pub fn preset(name: &str) -> Result<Self, ConfigError> {
        let with = |stages| Self {
            stages,
            ..Self::default()
        };
        match name {
            "auto" => Ok(Self::default()),
            "dik" => Ok(with(StageSwitches {
                depth_camera_auto: false,
                ..StageSwitches::default()
            })),
            "depth-camera" => Ok(with(StageSwitches::depth_camera())),
            "baseline-mcl" => Ok(with(StageSwitches::baseline())),
            other => Err(bad(
                "preset",
                &format!(
                    "unknown preset {other:?}, expected one of {}",
                    PRESETS.map(|p| format!("{p:?}")).join(", ")
                ),
            )),
        }
    }

    /// This configuration with `overrides` (a partial configuration, as JSON) written over it
    /// key by key; unknown keys and values of the wrong type are refused with their field
    /// (`config.stages.loop_closure`).
    pub fn with_overrides(&self, overrides: &serde_json::Value) -> Result<Self, ConfigError> {
        let mut merged = serde_json::to_value(self).map_err(|e| bad("config", &e.to_string()))?;
        let serde_json::Value::Object(o) = overrides else {
            return Err(bad("config", "must be an object (a table in TOML)"));
        };
        merge(&mut merged, o, "config")?;
        serde_json::from_value(merged).map_err(|e| bad("config", &e.to_string()))
    }

    /// Checks every value once, so the engine can trust them.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.sensors.validate().map_err(|e| ConfigError {
            field: e.field().to_string(),
            reason: e.to_string(),
        })?;
        let g = &self.grid;
        positive("grid.resolution_m", g.resolution_m)?;
        if g.resolution_m < 0.005 || g.resolution_m > 1.0 {
            return Err(bad("grid.resolution_m", "must lie in [0.005, 1] m"));
        }
        non_negative("grid.appear_rate_per_s", g.appear_rate_per_s)?;
        non_negative("grid.vanish_rate_per_s", g.vanish_rate_per_s)?;
        probability("grid.q_hit", g.q_hit)?;
        probability("grid.q_miss", g.q_miss)?;
        if g.q_hit <= 0.5 || g.q_miss >= 0.5 {
            return Err(bad(
                "grid.q_hit",
                "q_hit must be above 0.5 and q_miss below 0.5",
            ));
        }
        probability("grid.clamp_min", g.clamp_min)?;
        probability("grid.clamp_max", g.clamp_max)?;
        if g.clamp_min >= 0.5 || g.clamp_max <= 0.5 {
            return Err(bad(
                "grid.clamp_min",
                "clamp_min must be below 0.5 and clamp_max above",
            ));
        }
        positive("grid.max_insert_range_m", g.max_insert_range_m)?;
        non_negative("grid.open_band_m", g.open_band_m)?;
        positive("grid.evidence_range_m", g.evidence_range_m)?;
        non_negative("grid.settle_interval_s", g.settle_interval_s)?;
        let m = &self.mcl;
        if m.particles == 0 || m.particles > 100_000 {
            return Err(bad("mcl.particles", "must lie in 1..=100000"));
        }
        for (f, v) in [
            ("mcl.alpha_tt", m.alpha_tt),
            ("mcl.alpha_tr", m.alpha_tr),
            ("mcl.alpha_rr", m.alpha_rr),
            ("mcl.alpha_rt", m.alpha_rt),
            ("mcl.sigma_xy0_m", m.sigma_xy0_m),
            ("mcl.sigma_theta0_rad", m.sigma_theta0_rad),
        ] {
            non_negative(f, v)?;
        }
        probability("mcl.z_hit", m.z_hit)?;
        probability("mcl.z_rand", m.z_rand)?;
        positive("mcl.sigma_hit_m", m.sigma_hit_m)?;
        positive("mcl.d_max_m", m.d_max_m)?;
        positive("mcl.temperature", m.temperature)?;
        positive("mcl.depth_temperature", m.depth_temperature)?;
        positive("mcl.field_radius_m", m.field_radius_m)?;
        if m.field_radius_m > 200.0 {
            return Err(bad("mcl.field_radius_m", "must be at most 200 m"));
        }
        if m.max_beams == 0 {
            return Err(bad("mcl.max_beams", "must be at least 1"));
        }
        if m.field_every_frames == 0 {
            return Err(bad("mcl.field_every_frames", "must be at least 1"));
        }
        let k = &self.kidnap;
        probability("kidnap.gamma", k.gamma)?;
        probability("kidnap.doubt_score", k.doubt_score)?;
        probability("kidnap.min_known_fraction", k.min_known_fraction)?;
        fraction("kidnap.see_through_fraction", k.see_through_fraction)?;
        probability("kidnap.elsewhere_margin", k.elsewhere_margin)?;
        probability("kidnap.elsewhere_min_score", k.elsewhere_min_score)?;
        fraction("kidnap.carry_scan_change", k.carry_scan_change)?;
        similarity("kidnap.carry_max_sim", k.carry_max_sim)?;
        if !(k.probation_m.is_finite() && k.probation_m >= 0.0) {
            return Err(bad("kidnap.probation_m", "must be a non-negative distance"));
        }
        if !(k.resume_after_m.is_finite() && k.resume_after_m >= 0.0) {
            return Err(bad(
                "kidnap.resume_after_m",
                "must be a non-negative distance",
            ));
        }
        if k.bad_frames == 0 || k.lost_frames == 0 || k.elsewhere_frames == 0 {
            return Err(bad("kidnap.bad_frames", "frame counts must be at least 1"));
        }
        let c = &self.changes;
        if c.min_cells == 0 {
            return Err(bad("changes.min_cells", "must be at least 1"));
        }
        if !(1..=10).contains(&c.gap_cells) {
            return Err(bad("changes.gap_cells", "must lie in 1..=10"));
        }
        if !(0..=10).contains(&c.structure_margin_cells) {
            return Err(bad("changes.structure_margin_cells", "must lie in 0..=10"));
        }
        positive("changes.same_change_radius_m", c.same_change_radius_m)?;
        non_negative("changes.confirm_s", c.confirm_s)?;
        positive("changes.sparse_link_m", c.sparse_link_m)?;
        if c.sparse_min_parts < 2 {
            return Err(bad("changes.sparse_min_parts", "must be at least 2"));
        }
        let r = &self.refine;
        if r.submap_keyframes == 0 {
            return Err(bad("refine.submap_keyframes", "must be at least 1"));
        }
        non_negative("refine.window_xy_m", r.window_xy_m)?;
        non_negative("refine.recover_window_xy_m", r.recover_window_xy_m)?;
        probability("refine.recover_min_score", r.recover_min_score)?;
        if !(r.window_theta_rad.is_finite()
            && (0.0..=std::f64::consts::PI).contains(&r.window_theta_rad))
        {
            return Err(bad("refine.window_theta_rad", "must lie in [0, π]"));
        }
        probability("refine.min_score", r.min_score)?;
        if !(r.depth_min_gain.is_finite() && (0.0..1.0).contains(&r.depth_min_gain)) {
            return Err(bad("refine.depth_min_gain", "must lie in [0, 1)"));
        }
        let kf = &self.keyframes;
        positive("keyframes.min_translation_m", kf.min_translation_m)?;
        positive("keyframes.min_rotation_rad", kf.min_rotation_rad)?;
        probability("keyframes.verify_min_score", kf.verify_min_score)?;
        similarity("keyframes.signature_min_sim", kf.signature_min_sim)?;
        similarity(
            "keyframes.loop_signature_min_sim",
            kf.loop_signature_min_sim,
        )?;
        if !(kf.distinctiveness.is_finite() && kf.distinctiveness >= 1.0) {
            return Err(bad("keyframes.distinctiveness", "must be at least 1"));
        }
        let o = &self.odometry.rgbd;
        positive("odometry.rgbd.max_depth_m", o.max_depth_m)?;
        if !(o.min_depth_m.is_finite() && (0.0..o.max_depth_m).contains(&o.min_depth_m)) {
            return Err(bad(
                "odometry.rgbd.min_depth_m",
                "must lie in [0, max_depth_m)",
            ));
        }
        probability("odometry.rgbd.confidence", o.confidence)?;
        probability("odometry.rgbd.features.ratio", o.features.ratio)?;
        if !(o.features.scale_factor.is_finite() && o.features.scale_factor > 1.0) {
            return Err(bad(
                "odometry.rgbd.features.scale_factor",
                "must be above 1",
            ));
        }
        positive("odometry.rgbd.inlier_min_m", o.inlier_min_m)?;
        positive("odometry.rgbd.max_speed_m_s", o.max_speed_m_s)?;
        positive("odometry.rgbd.max_turn_rate_rad_s", o.max_turn_rate_rad_s)?;
        if o.features.max_features < 3 || o.features.levels == 0 || o.max_iterations == 0 {
            return Err(bad(
                "odometry.rgbd",
                "needs max_features ≥ 3, levels ≥ 1 and max_iterations ≥ 1",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_are_written_over_a_preset_key_by_key() {
        let base = SessionConfig::preset("baseline-mcl").unwrap();
        let cfg = base
            .with_overrides(&serde_json::json!({"seed": 9, "stages": {"loop_closure": true}}))
            .unwrap();
        assert_eq!(cfg.seed, 9);
        assert_eq!(
            cfg.stages,
            StageSwitches {
                loop_closure: true,
                ..StageSwitches::baseline()
            }
        );
        assert_eq!(cfg.sensors, base.sensors);
        let unknown = base
            .with_overrides(&serde_json::json!({"stages": {"loop_closur": true}}))
            .unwrap_err();
        assert_eq!(unknown.field, "config.stages.loop_closur");
        let wrong_type = base
            .with_overrides(&serde_json::json!({"seed": "nine"}))
            .unwrap_err();
        assert_eq!(wrong_type.field, "config");
        assert!(base.with_overrides(&serde_json::json!([1])).is_err());
        assert_eq!(base.with_overrides(&serde_json::json!({})).unwrap(), base);
    }

    #[test]
    fn presets_are_valid_and_baseline_turns_stages_off() {
        let dik = SessionConfig::preset("dik").unwrap();
        dik.validate().unwrap();
        let base = SessionConfig::preset("baseline-mcl").unwrap();
        base.validate().unwrap();
        assert!(dik.stages.loop_closure && dik.stages.dynamic_cells);
        assert!(!base.stages.loop_closure && !base.stages.kidnap_recovery);
        assert!(!base.stages.filters && !base.stages.dynamic_cells);
        let depth = SessionConfig::preset("depth-camera").unwrap();
        depth.validate().unwrap();
        assert_eq!(
            depth.stages,
            StageSwitches {
                kidnap_recovery: true,
                ..base.stages
            }
        );
        let auto = SessionConfig::preset("auto").unwrap();
        assert_eq!(auto.stages, SessionConfig::default().stages);
        assert_eq!(
            auto.stages,
            StageSwitches {
                depth_camera_auto: true,
                ..dik.stages
            }
        );
        assert!(!dik.stages.depth_camera_auto && !depth.stages.depth_camera_auto);
        assert_eq!(auto.stages.for_depth_camera(), depth.stages);
        assert_eq!(base.stages.for_depth_camera(), base.stages);
        for name in PRESETS {
            SessionConfig::preset(name).unwrap();
        }
        let unknown = SessionConfig::preset("nope").unwrap_err();
        assert_eq!(unknown.field, "preset");
        assert!(
            unknown.reason.contains("\"depth-camera\""),
            "{}",
            unknown.reason
        );
    }

    #[test]
    fn bad_values_name_their_field() {
        let refused = |edit: fn(&mut SessionConfig), field: &str| {
            let mut c = SessionConfig::default();
            edit(&mut c);
            assert_eq!(c.validate().unwrap_err().field, field);
        };
        refused(|c| c.mcl.particles = 0, "mcl.particles");
        refused(|c| c.grid.resolution_m = f64::NAN, "grid.resolution_m");
        refused(|c| c.grid.open_band_m = f64::INFINITY, "grid.open_band_m");
        refused(|c| c.grid.evidence_range_m = 0.0, "grid.evidence_range_m");
        refused(
            |c| c.grid.settle_interval_s = f64::NAN,
            "grid.settle_interval_s",
        );
        refused(|c| c.changes.confirm_s = -1.0, "changes.confirm_s");
        refused(
            |c| c.keyframes.loop_signature_min_sim = 1001.0,
            "keyframes.loop_signature_min_sim",
        );
        refused(
            |c| c.kidnap.carry_scan_change = 1.5,
            "kidnap.carry_scan_change",
        );
        refused(|c| c.kidnap.carry_max_sim = -1.0, "kidnap.carry_max_sim");
    }

    #[test]
    fn rules_that_zero_turns_off_accept_zero() {
        let mut c = SessionConfig::default();
        c.kidnap.see_through_fraction = 0.0;
        c.kidnap.carry_scan_change = 0.0;
        c.keyframes.loop_signature_min_sim = 0.0;
        c.validate().unwrap();
    }

    #[test]
    fn partial_json_fills_defaults() {
        let c: SessionConfig =
            serde_json::from_str(r#"{"seed": 7, "mode": "auto", "mcl": {"particles": 50}}"#)
                .unwrap();
        assert_eq!(c.seed, 7);
        assert_eq!(c.mode, SessionMode::Auto);
        assert_eq!(c.mcl.particles, 50);
        assert_eq!(c.mcl.z_hit, 0.9);
    }
}
