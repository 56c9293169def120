//! `dikslam demo`: the server in-process on a free loopback port with a fresh database, and the
//! simulated robot driven through it over real HTTP (`service::client`): day 1 maps the
//! building and saves the map; day 2 (other sun, objects moved, an unknown start, a kidnap on
//! the way) runs in `auto` mode and must relocalise against it. Both are scored against the
//! simulator's truth and written to an output folder.

mod drive;
mod output;
mod score;

pub use drive::{DrivenRun, FrameRecord};
pub use score::{
    ChangeSummary, KidnapSummary, MapFrameError, Percentiles, Relocalisation, SessionScore,
};

use crate::config::Config;
use crate::eval::EvalError;
use crate::geometry::Pose2;
use crate::sensors::SensorError;
use crate::service::client::{Client, ClientError};
use crate::service::{Application, MapInfo, StartError};
use crate::sim::{LightingTruth, Resolution, Scenario, SimError, SimOptions, SimRun};
use score::ScoreSetup;
use serde::Serialize;
use serde_json::json;
use std::fmt::Write as _;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Instant;
use thiserror::Error;

/// Why the demo stopped.
#[derive(Debug, Error)]
pub enum DemoError {
    #[error("options: {0}")]
    Options(String),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("simulator: {0}")]
    Sim(#[from] SimError),
    #[error("server: {0}")]
    Start(#[from] StartError),
    #[error("request: {0}")]
    Client(#[from] ClientError),
    #[error("frame: {0}")]
    Sensor(#[from] SensorError),
    #[error("scoring: {0}")]
    Eval(#[from] EvalError),
    #[error("report: {0}")]
    Json(#[from] serde_json::Error),
    #[error("background task: {0}")]
    Task(String),
    #[error("the mapping session saved no map: {0}")]
    NoMap(String),
}

/// What the demo runs.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoOptions {
    pub output: PathBuf,
    /// Frames per session (default: the whole route at `rate_hz`).
    pub frames: Option<usize>,
    pub seed: u64,
    /// Frames per simulated second: the sensors are sampled every `1 / rate_hz` s while the
    /// wheel odometry is integrated at its own rate in between.
    pub rate_hz: f64,
    pub resolution: Resolution,
    /// Kidnaps during the second session.
    pub kidnaps: usize,
}

impl Default for DemoOptions {
    fn default() -> Self {
        Self {
            output: PathBuf::from("demo-out"),
            frames: None,
            seed: 1,
            rate_hz: 1.0,
            resolution: Resolution::QVGA,
            kidnaps: 1,
        }
    }
}

/// One session of the demo.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SessionReport {
    pub id: String,
    pub name: String,
    pub mode: String,
    pub start_world: Pose2,
    pub lighting: LightingTruth,
    pub moved_object_changes: usize,
    pub true_kidnap_frames: Vec<usize>,
    pub score: SessionScore,
}

/// What `report.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DemoReport {
    pub server: String,
    pub database: PathBuf,
    pub output: PathBuf,
    pub seed: u64,
    pub rate_hz: f64,
    pub resolution: Resolution,
    pub reference_map: MapInfo,
    pub mapping: SessionReport,
    pub auto: SessionReport,
    pub total_frames: usize,
    pub total_wall_s: f64,
    pub fps: f64,
}

impl DemoOptions {
    fn validate(&self) -> Result<(), DemoError> {
        if self.frames == Some(0) {
            return Err(DemoError::Options("frames must be at least 1".into()));
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(DemoError::Options(
                "rate_hz must be a positive number".into(),
            ));
        }
        Ok(())
    }

    fn sim_options(&self) -> SimOptions {
        SimOptions {
            seed: self.seed,
            frames: self.frames,
            rate_hz: self.rate_hz,
            resolution: self.resolution,
            session_kidnaps: self.kidnaps,
            ..SimOptions::default()
        }
    }
}

/// Runs the whole demo; `progress` gets one line now and then.
pub async fn run_demo(
    opts: &DemoOptions,
    progress: &dyn Fn(&str),
) -> Result<DemoReport, DemoError> {
    opts.validate()?;
    output::create_dir(&opts.output)?;
    let db = opts.output.join("dikslam.db");
    output::remove_database(&db)?;
    let mut config = Config::default();
    config.server.bind = SocketAddr::from(([127, 0, 0, 1], 0));
    config.store.db_path = db.clone();
    let app = Application::build(&config).await?;
    let addr = app
        .local_addr()
        .map_err(|e| DemoError::Task(e.to_string()))?;
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(app.run_until(async {
        let _ = stopped.await;
    }));
    let base = format!("http://{addr}");
    progress(&format!(
        "server on {base}, database {}",
        db.as_path().display()
    ));
    let result = sessions(opts, &base, &db, progress).await;
    let _ = stop.send(());
    server
        .await
        .map_err(|e| DemoError::Task(e.to_string()))?
        .map_err(|e| DemoError::Task(e.to_string()))?;
    result
}

async fn sessions(
    opts: &DemoOptions,
    base: &str,
    db: &Path,
    progress: &dyn Fn(&str),
) -> Result<DemoReport, DemoError> {
    let started = Instant::now();
    let client = Client::new(base);
    let (day1, day2) = Scenario::sessions(&opts.sim_options())?;
    let origin = day1.truth().start_pose;

    let dir1 = opts.output.join("mapping");
    output::create_dir(&dir1)?;
    let (id1, run1) =
        drive_session(&client, &day1, "day 1", "mapping", opts.seed, progress).await?;
    output::write_live_map(&client, &id1, &dir1).await?;
    output::write_session_records(&client, &id1, &run1, origin, &dir1).await?;
    let closed = client.close(&id1, true).await?;
    let map = closed
        .map
        .ok_or_else(|| DemoError::NoMap(format!("session {id1}")))?;
    let map_dir = opts.output.join("reference_map");
    output::create_dir(&map_dir)?;
    output::write_reference_map(&client, &map.id, &map_dir).await?;
    progress(&format!(
        "day 1 saved reference map {} ({} keyframes)",
        map.id, map.keyframe_count
    ));

    let dir2 = opts.output.join("auto");
    output::create_dir(&dir2)?;
    let (id2, run2) = drive_session(&client, &day2, "day 2", "auto", opts.seed, progress).await?;
    output::write_live_map(&client, &id2, &dir2).await?;
    output::write_session_records(&client, &id2, &run2, origin, &dir2).await?;
    client.close(&id2, false).await?;

    let score1 = score::score(
        &run1,
        &ScoreSetup {
            truth: day1.truth(),
            reference_origin: origin,
            starts_in_reference: true,
            reference_map_id: Some(map.id.clone()),
        },
    )?;
    let score2 = score::score(
        &run2,
        &ScoreSetup {
            truth: day2.truth(),
            reference_origin: origin,
            starts_in_reference: false,
            reference_map_id: Some(map.id.clone()),
        },
    )?;
    let total_frames = score1.frames + score2.frames;
    let total_wall_s = started.elapsed().as_secs_f64();
    let report = DemoReport {
        server: base.to_owned(),
        database: db.to_owned(),
        output: opts.output.clone(),
        seed: opts.seed,
        rate_hz: opts.rate_hz,
        resolution: opts.resolution,
        reference_map: map,
        mapping: session_report(id1, "day 1", "mapping", &day1, score1),
        auto: session_report(id2, "day 2", "auto", &day2, score2),
        total_frames,
        total_wall_s,
        fps: total_frames as f64 / total_wall_s.max(1e-9),
    };
    output::write(
        &opts.output.join("report.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    Ok(report)
}

async fn drive_session(
    client: &Client,
    run: &SimRun,
    name: &str,
    mode: &str,
    seed: u64,
    progress: &dyn Fn(&str),
) -> Result<(String, DrivenRun), DemoError> {
    let info = client
        .create_session(&json!({
            "name": name,
            "mode": mode,
            "config": {"seed": seed, "sensors": run.sensor_config()},
        }))
        .await?;
    progress(&format!(
        "{name}: session {} ({mode}), {} frames",
        info.id,
        run.len()
    ));
    let step = (run.len() / 5).max(1);
    let driven = drive::drive(client, &info.id, run, &|done, total| {
        if done % step == 0 && done < total {
            progress(&format!("{name}: {done}/{total} frames"));
        }
    })
    .await?;
    Ok((info.id, driven))
}

fn session_report(
    id: String,
    name: &str,
    mode: &str,
    run: &SimRun,
    score: SessionScore,
) -> SessionReport {
    let truth = run.truth();
    SessionReport {
        id,
        name: name.to_owned(),
        mode: mode.to_owned(),
        start_world: truth.start_pose,
        lighting: truth.lighting.clone(),
        moved_object_changes: truth.object_changes.len(),
        true_kidnap_frames: truth.kidnap_frames(),
        score,
    }
}

fn metres(v: Option<f64>) -> String {
    v.map_or_else(|| "n/a".to_owned(), |v| format!("{v:.3} m"))
}

impl DemoReport {
    /// The short text summary `dikslam demo` prints.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let (m, a) = (&self.mapping.score, &self.auto.score);
        let _ = writeln!(
            s,
            "day 1 (mapping): {} frames, {:.1} fps, ATE {} (SE(3)-aligned), reference map {} with {} keyframes",
            m.frames,
            m.fps,
            metres(m.ate_aligned_rmse_m),
            self.reference_map.id,
            self.reference_map.keyframe_count
        );
        let _ = writeln!(
            s,
            "day 2 (auto, other sun, {} object changes, unknown start): {} frames, {:.1} fps, ATE {} (SE(3)-aligned, all frames)",
            self.auto.moved_object_changes,
            a.frames,
            a.fps,
            metres(a.ate_aligned_rmse_m)
        );
        match &a.relocalisation {
            Some(r) => {
                let _ = writeln!(
                    s,
                    "  relocalised into the reference map at frame {} ({:.1} s), {:.3} m off the truth",
                    r.frame, r.after_s, r.error_m
                );
            }
            None => {
                let _ = writeln!(s, "  did NOT relocalise into the reference map");
            }
        }
        if let Some(e) = &a.map_frame_error {
            let _ = writeln!(
                s,
                "  error in the reference map's frame (no alignment) over {} frames: RMSE {:.3} m, median {:.3} m, last {:.3} m",
                e.frames, e.rmse_m, e.median_m, e.last_m
            );
        }
        let k = &a.kidnaps.score;
        let _ = write!(
            s,
            "kidnaps: {} true, {} detected in time, {} recovered in time, {} false alarms",
            k.kidnaps, k.detected_in_time, k.recovered_in_time, k.false_alarms
        );
        for (o, (d, r)) in k.outcomes.iter().zip(
            a.kidnaps
                .detect_delays_s
                .iter()
                .zip(&a.kidnaps.recover_delays_s),
        ) {
            let frames = |f: Option<usize>, t: &Option<f64>| match (f, t) {
                (Some(f), Some(t)) => format!("{f} frames / {t:.1} s"),
                _ => "never".to_owned(),
            };
            let _ = write!(
                s,
                "; at frame {}: detected after {}, recovered after {}",
                o.frame,
                frames(o.detect_delay_frames, d),
                frames(o.recover_delay_frames, r)
            );
        }
        let _ = writeln!(s);
        let c = &a.changes;
        let _ = writeln!(
            s,
            "changes on day 2: {} change events ({} in the reference frame), {} of {} true object changes found, {} false positives",
            c.change_events,
            c.scored_events,
            c.score.true_positives,
            c.score.ground_truth,
            c.score.false_positives
        );
        let _ = writeln!(
            s,
            "total: {} frames over HTTP in {:.1} s ({:.1} fps); frame round trip p50 {:.1} ms, p99 {:.1} ms (day 1), p50 {:.1} ms, p99 {:.1} ms (day 2)",
            self.total_frames,
            self.total_wall_s,
            self.fps,
            m.latency_ms.p50,
            m.latency_ms.p99,
            a.latency_ms.p50,
            a.latency_ms.p99
        );
        let _ = write!(s, "outputs in {}", self.output.display());
        s
    }
}
