//! Load benchmark (a measurement, not a test): N concurrent sessions each post 320×240 RGB-D
//! frames of the simulator (static scenario, lidar scan included) at a fixed rate for a bounded
//! time against a server on loopback; prints p50/p99 frame latency, the frames per second
//! sustained, refusals, and the machine's load average before and after.
//!
//! cargo run --release --example load -- [--sessions 8] [--hz 10] [--seconds 20] [--lockstep]
//! [--url URL]
//! Without --url it starts the server in-process on a free port with a fresh database. The frames
//! are rendered before the clock starts. As independent robots would, session s starts 3 s·s
//! further along the route and s/N of a period later; `--lockstep` posts the same frames at the
//! same instants from every session instead (the worst case: their heavy frames coincide).

use dikslam::config::Config;
use dikslam::service::Application;
use dikslam::service::client::{Client, ClientError, EncodedFrame};
use dikslam::sim::{Scenario, ScenarioKind, SimOptions};
use serde_json::json;
use std::time::{Duration, Instant};

struct Args {
    sessions: usize,
    hz: f64,
    seconds: f64,
    lockstep: bool,
    url: Option<String>,
}

fn args() -> Args {
    let mut a = Args {
        sessions: 8,
        hz: 10.0,
        seconds: 20.0,
        lockstep: false,
        url: None,
    };
    let mut argv: Vec<String> = std::env::args().skip(1).collect();
    if let Some(i) = argv.iter().position(|a| a == "--lockstep") {
        argv.remove(i);
        a.lockstep = true;
    }
    for pair in argv.chunks(2) {
        let v = pair.get(1).cloned().unwrap_or_default();
        match pair[0].as_str() {
            "--sessions" => a.sessions = v.parse().unwrap_or(a.sessions),
            "--hz" => a.hz = v.parse().unwrap_or(a.hz),
            "--seconds" => a.seconds = v.parse().unwrap_or(a.seconds),
            "--url" => a.url = Some(v),
            other => eprintln!("ignoring {other}"),
        }
    }
    a
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let a = args();
    let _dir;
    let base = match &a.url {
        Some(u) => u.clone(),
        None => {
            let dir = tempfile::tempdir()?;
            let mut config = Config::default();
            config.server.bind = ([127, 0, 0, 1], 0).into();
            config.store.db_path = dir.path().join("load.db");
            config.server.max_sessions = a.sessions.max(1) + 4;
            let app = Application::build(&config).await?;
            let addr = app.local_addr()?;
            tokio::spawn(app.run_until(std::future::pending()));
            _dir = dir;
            format!("http://{addr}")
        }
    };
    let frames_per_session = ((a.seconds * a.hz).round() as usize).max(1);
    let stride = if a.lockstep {
        0
    } else {
        (3.0 * a.hz).round() as usize
    };
    let run = Scenario::new(
        ScenarioKind::Static,
        &SimOptions {
            frames: Some(frames_per_session + stride * a.sessions.saturating_sub(1)),
            rate_hz: a.hz,
            ..SimOptions::default()
        },
    )?;
    let sensors = run.sensor_config();
    let period = Duration::from_secs_f64(1.0 / a.hz);
    let rendering = Instant::now();
    let encoded: Vec<EncodedFrame> = run
        .frames()
        .map(|f| Ok(EncodedFrame::from_frame(&f?.frame)?))
        .collect::<anyhow::Result<_>>()?;
    eprintln!(
        "rendered {} frames in {:.1} s",
        encoded.len(),
        rendering.elapsed().as_secs_f64()
    );
    let frame_bytes = encoded[0].rgb_png.as_ref().map_or(0, Vec::len)
        + encoded[0].depth_png.as_ref().map_or(0, Vec::len);
    println!(
        "{} sessions × {} Hz × {} s of 320×240 RGB-D + lidar ({} kB per frame), {}, against {base}; load average before: {}",
        a.sessions,
        a.hz,
        a.seconds,
        frame_bytes / 1024,
        if a.lockstep {
            "in lockstep"
        } else {
            "staggered"
        },
        loadavg()
    );
    let client = Client::new(base);
    let encoded = std::sync::Arc::new(encoded);
    let started = Instant::now();
    let mut tasks = Vec::new();
    let sessions = a.sessions;
    for s in 0..a.sessions {
        let client = client.clone();
        let encoded = encoded.clone();
        let body = json!({"name": format!("load-{s}"), "config": {"sensors": sensors, "seed": s}});
        tasks.push(tokio::spawn(async move {
            let session = client.create_session(&body).await?;
            let mut latencies_ms = Vec::new();
            let (mut refused, mut failed) = (0usize, 0usize);
            let phase = if stride == 0 {
                Duration::ZERO
            } else {
                period.mul_f64(s as f64 / sessions as f64)
            };
            let mut tick = tokio::time::interval_at(tokio::time::Instant::now() + phase, period);
            tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            for f in encoded.iter().skip(s * stride).take(frames_per_session) {
                tick.tick().await;
                let t0 = Instant::now();
                match client.post_frame(&session.id, f).await {
                    Ok(_) => latencies_ms.push(t0.elapsed().as_secs_f64() * 1e3),
                    Err(ClientError::Refused(p)) if p.status == 429 => refused += 1,
                    Err(e) => {
                        failed += 1;
                        eprintln!("session {s}: {e}");
                    }
                }
            }
            anyhow::Ok((latencies_ms, refused, failed))
        }));
    }
    let mut all = Vec::new();
    let (mut refused, mut failed) = (0, 0);
    for t in tasks {
        let (l, r, f) = t.await??;
        all.extend(l);
        refused += r;
        failed += f;
    }
    let elapsed = started.elapsed().as_secs_f64();
    if all.is_empty() {
        anyhow::bail!("no frame was accepted");
    }
    all.sort_by(f64::total_cmp);
    let pct = |p: f64| all[((all.len() as f64 - 1.0) * p).round() as usize];
    println!(
        "accepted {} frames in {elapsed:.1} s = {:.1} fps sustained; refused (429) {refused}, failed {failed}",
        all.len(),
        all.len() as f64 / elapsed
    );
    println!(
        "latency ms: p50 {:.1}  p90 {:.1}  p99 {:.1}  max {:.1}",
        pct(0.5),
        pct(0.9),
        pct(0.99),
        all[all.len() - 1]
    );
    println!("load average after: {}", loadavg());
    Ok(())
}
