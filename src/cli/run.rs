//! `dikslam run DATASET -o DIR`: plays a dataset through one `Session` and writes the
//! trajectories, the map, the changes, the events and a report (with ATE/RPE when the dataset
//! has a reference).

use anyhow::{Context, bail};
use clap::Args;
use dikslam::datasets::{self, Format};
use dikslam::eval::{
    Alignment, AteOptions, KidnapCriteria, PlanarPoint, RpeOptions, ScenarioRun,
    ScenarioTruthPoints, Trajectory, ate, rpe, score_scenario,
};
use dikslam::geometry::Pose2;
use dikslam::sensors::Frame;
use dikslam::sim::ScenarioTruth;
use dikslam::slam::{ChangeRegion, Event, Session, SessionConfig};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args)]
pub struct RunArgs {
    /// A CARMEN log, a TUM RGB-D folder or a simulator folder.
    dataset: PathBuf,
    /// auto, tum, carmen or sim.
    #[arg(long, default_value = "auto", value_parser = clap::value_parser!(Format))]
    format: Format,
    /// auto (every stage with a lidar, depth-camera's with a depth camera alone), dik (every
    /// stage), baseline-mcl (the original Monte-Carlo localisation) or depth-camera
    /// (baseline-mcl with kidnap recovery: steadier with a depth camera alone).
    #[arg(long, default_value = "auto")]
    preset: String,
    /// A session configuration file (TOML or JSON) overriding the preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Seed of everything random (overrides the config's).
    #[arg(long)]
    seed: Option<u64>,
    /// Output folder.
    #[arg(short, long)]
    output: PathBuf,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Which sensors to use: all, lidar (drop the images) or rgbd (drop the lidar scans).
    #[arg(long, default_value = "all", value_parser = ["all", "lidar", "rgbd"])]
    sensors: String,
    /// Drop the wheel odometry too, to try a handheld camera's motion source: RGB-D odometry
    /// (§7) where there are images, else the scan matcher alone. A dataset with wheel odometry
    /// is still a robot, so its camera poses stay level (`odometry.planar_camera`).
    #[arg(long)]
    no_wheel_odometry: bool,
}

/// Drops the streams the run was told not to use.
fn restrict(mut frame: Frame, sensors: &str, no_wheel_odometry: bool) -> Frame {
    if no_wheel_odometry {
        frame.odometry = None;
    }
    match sensors {
        "lidar" => {
            frame.rgb = None;
            frame.depth = None;
        }
        "rgbd" => frame.scan = None,
        _ => {}
    }
    frame
}

/// Kidnap and change scores against a simulator's truth (§14.5), as `report.json` states them.
fn score_truth(
    truth: &ScenarioTruth,
    base_truth: &Trajectory,
    base_est: &Trajectory,
    frames: &[(f64, bool)],
    changes: &[ChangeRegion],
) -> anyhow::Result<(Value, Value)> {
    let detected: Vec<PlanarPoint> = changes
        .iter()
        .map(|c| PlanarPoint {
            x: c.centroid_x_m,
            y: c.centroid_y_m,
        })
        .collect();
    let kidnap_frames = truth.kidnap_frames();
    let changed_objects = truth.changed_object_centres();
    let s = score_scenario(
        &ScenarioRun {
            base_truth,
            base_estimate: base_est,
            frames,
            detected_changes: &detected,
        },
        &ScenarioTruthPoints {
            kidnap_frames: &kidnap_frames,
            changed_objects: &changed_objects,
        },
        &KidnapCriteria {
            detect_within_frames: 5,
            ..KidnapCriteria::default()
        },
    )?;
    let k = &s.kidnaps;
    let kidnaps = json!({
        "events": k.kidnaps,
        "detected": k.detected_in_time,
        "recovered": k.recovered_in_time,
        "detect_frames": k.outcomes.iter().map(|o| o.detect_delay_frames).collect::<Vec<_>>(),
        "recover_frames": k.outcomes.iter().map(|o| o.recover_delay_frames).collect::<Vec<_>>(),
        "false_alarms": k.false_alarms,
        "criteria": k.criteria,
    });
    let c = &s.changes;
    let changes = json!({
        "truth": c.ground_truth,
        "detected": c.detected,
        "true_positive": c.true_positives,
        "false_positive": c.false_positives,
        "rate": c.detection_rate_percent.map(|r| r / 100.0),
        "precision": c.precision,
    });
    Ok((kidnaps, changes))
}

/// The preset, with the `--config` file's keys written over it.
fn load_config(args: &RunArgs) -> anyhow::Result<SessionConfig> {
    let preset = SessionConfig::preset(&args.preset)?;
    let mut cfg = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            let overrides: Value = if path.extension().is_some_and(|e| e == "json") {
                serde_json::from_str(&text)
                    .with_context(|| format!("parsing {}", path.display()))?
            } else {
                toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?
            };
            preset
                .with_overrides(&overrides)
                .with_context(|| format!("applying {}", path.display()))?
        }
        None => preset,
    };
    if let Some(seed) = args.seed {
        cfg.seed = seed;
    }
    Ok(cfg)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn timing_summary(samples: &BTreeMap<String, Vec<f64>>) -> Value {
    let mut out = serde_json::Map::new();
    for (stage, v) in samples {
        let mut s = v.clone();
        s.sort_by(f64::total_cmp);
        let mean = s.iter().sum::<f64>() / s.len().max(1) as f64;
        out.insert(
            stage.clone(),
            json!({"mean": mean, "p50": percentile(&s, 0.5), "p99": percentile(&s, 0.99)}),
        );
    }
    Value::Object(out)
}

fn write(path: &Path, bytes: impl AsRef<[u8]>) -> anyhow::Result<()> {
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let mut cfg = load_config(&args)?;
    let data = datasets::open(&args.dataset, args.format)?;
    let info = data.info()?;
    cfg.sensors = data.sensor_config();
    // Dropping a wheeled platform's odometry leaves a robot: its camera stays level.
    if args.no_wheel_odometry && data.odometry()?.is_some() {
        cfg.odometry.planar_camera = true;
    }
    let mut session = Session::new(cfg)?;
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("creating {}", args.output.display()))?;

    let bar = if std::io::stdout().is_terminal() && !args.json {
        let b = indicatif::ProgressBar::new(info.frames as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} frames {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let mut timings: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut status_counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut frames = 0usize;
    let (mut first_stamp, mut last_stamp) = (None, 0.0);
    let started = Instant::now();
    let mut records = Vec::new();
    for frame in data.frames()? {
        let frame = restrict(frame?, &args.sensors, args.no_wheel_odometry);
        first_stamp.get_or_insert(frame.stamp);
        last_stamp = frame.stamp;
        let result = session.process(frame)?;
        records.push((result.stamp, result.flags_kidnap()));
        for t in &result.timings {
            timings.entry(t.stage.clone()).or_default().push(t.ms);
        }
        let status = serde_json::to_value(result.status)?;
        *status_counts
            .entry(status.as_str().unwrap_or("unknown").to_string())
            .or_default() += 1;
        frames += 1;
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let wall_s = started.elapsed().as_secs_f64();
    if frames == 0 {
        bail!("{}: the dataset has no frames", args.dataset.display());
    }

    let base: Vec<(f64, Pose2)> = session.trajectory();
    let base_traj = Trajectory::from_planar(base.iter().copied());
    let has_camera = info.kind == "tum" || (info.kind == "sim" && args.sensors != "lidar");
    let sensor_traj = if has_camera {
        Trajectory {
            poses: session
                .camera_trajectory()
                .into_iter()
                .map(|(stamp, pose)| dikslam::eval::TimedPose { stamp, pose })
                .collect(),
        }
    } else {
        let lidar = session
            .config()
            .sensors
            .lidar
            .map_or_else(Pose2::identity, |l| l.mount);
        Trajectory::from_planar(base.iter().map(|(t, p)| (*t, p.compose(&lidar))))
    };
    sensor_traj.write_tum(&args.output.join("trajectory.tum"))?;
    base_traj.write_tum(&args.output.join("base_trajectory.tum"))?;

    let map = session.occupancy_map();
    write(&args.output.join("map.pgm"), map.to_pgm())?;
    write(&args.output.join("map.yaml"), map.ros_yaml("map.pgm"))?;
    write(&args.output.join("map.png"), map.to_png()?)?;
    let changes = session.changes();
    write(
        &args.output.join("changes.json"),
        serde_json::to_string_pretty(&changes)?,
    )?;
    write(
        &args.output.join("events.json"),
        serde_json::to_string_pretty(session.events())?,
    )?;

    let mut report = serde_json::Map::new();
    report.insert("dataset".into(), json!(args.dataset.display().to_string()));
    report.insert("preset".into(), json!(args.preset));
    report.insert(
        "stages".into(),
        serde_json::to_value(session.config().stages)?,
    );
    report.insert("frames".into(), json!(frames));
    report.insert("keyframes".into(), json!(session.keyframes().len()));
    // Real time is the recording's own length: a CARMEN log timed by its scan index (intel)
    // still says how long it was recorded over.
    let duration = if info.duration_s > 0.0 {
        info.duration_s
    } else {
        last_stamp - first_stamp.unwrap_or(last_stamp)
    };
    report.insert("fps".into(), json!(frames as f64 / wall_s.max(1e-9)));
    report.insert("wall_s".into(), json!(wall_s));
    report.insert(
        "real_time_factor".into(),
        json!(if duration > 0.0 {
            duration / wall_s.max(1e-9)
        } else {
            0.0
        }),
    );
    report.insert("status_counts".into(), json!(status_counts));
    if let Some(reference) = data.reference()? {
        let est = if has_camera { &sensor_traj } else { &base_traj };
        let options = AteOptions {
            alignment: Alignment::Se3,
            ..AteOptions::default()
        };
        let a = ate(&reference, est, &options)?;
        report.insert("ate_rmse_m".into(), json!(a.stats.rmse));
        report.insert("ate_max_m".into(), json!(a.stats.max));
        if let Ok(r) = rpe(&reference, est, &RpeOptions::default()) {
            report.insert("rpe_trans_rmse_m".into(), json!(r.stats.rmse));
        }
        if let Some(odo) = data.odometry()?
            && let Ok(o) = ate(&reference, &odo, &options)
        {
            report.insert("odometry_ate_rmse_m".into(), json!(o.stats.rmse));
        }
    }
    let kidnap_events = session
        .events()
        .iter()
        .filter(|e| matches!(e, Event::KidnapDetected { .. }))
        .count();
    let (kidnaps, change_score) = match (data.scenario_truth()?, data.base_reference()?) {
        (Some(truth), Some(base_truth)) => {
            score_truth(&truth, &base_truth, &base_traj, &records, &changes)?
        }
        _ => (
            json!({
                "events": Value::Null, "detected": kidnap_events, "recovered": Value::Null,
                "detect_frames": [], "recover_frames": [], "false_alarms": Value::Null,
            }),
            json!({
                "truth": Value::Null, "detected": changes.len(), "true_positive": Value::Null,
                "false_positive": Value::Null, "rate": Value::Null, "precision": Value::Null,
            }),
        ),
    };
    report.insert("kidnaps".into(), kidnaps);
    report.insert("changes".into(), change_score);
    report.insert(
        "loop_closures".into(),
        json!(
            session
                .events()
                .iter()
                .filter(|e| matches!(e, Event::LoopClosed { .. }))
                .count()
        ),
    );
    report.insert("timings_ms".into(), timing_summary(&timings));
    let report = Value::Object(report);
    write(
        &args.output.join("report.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        outln!(
            "{frames} frames in {wall_s:.2} s; outputs in {}",
            args.output.display()
        )?;
        if let Some(a) = report.get("ate_rmse_m") {
            outln!(
                "ATE RMSE {a} m (odometry {})",
                report["odometry_ate_rmse_m"]
            )?;
        }
    }
    Ok(())
}
