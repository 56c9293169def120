//! `dikslam sim`: write a simulated dataset folder, or a top-view preview of the world.

use clap::Args;
use dikslam::sim::{
    Resolution, Scenario, ScenarioKind, SimOptions, SunSetting, World, default_world,
};
use std::path::PathBuf;

#[derive(Args)]
pub struct SimArgs {
    /// static, kidnap, dynamic, illumination or sessions.
    #[arg(long, default_value = "static")]
    scenario: String,
    /// A world file (JSON, docs/world-format.md); default: the built-in building.
    #[arg(long)]
    world: Option<PathBuf>,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Stop after N frames.
    #[arg(long)]
    frames: Option<usize>,
    /// Stop after S seconds.
    #[arg(long)]
    duration: Option<f64>,
    /// 320x240 or 640x480.
    #[arg(long, default_value = "320x240")]
    resolution: String,
    /// Photometric "+x %" noise (ALGORITHMS §14.6).
    #[arg(long)]
    noise: Option<f64>,
    /// Frames per second.
    #[arg(long, default_value_t = 10.0)]
    rate: f64,
    /// Sun: a time of day in hours (e.g. 9.5), or "off"; default: the scenario's.
    #[arg(long)]
    sun: Option<String>,
    /// Kidnaps of the kidnap scenario.
    #[arg(long, default_value_t = 3)]
    kidnaps: usize,
    /// Write a top view of the world and the route to the -o PNG instead of a dataset.
    #[arg(long)]
    preview: bool,
    /// Output folder (or PNG file with --preview).
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
}

pub fn run(args: SimArgs) -> anyhow::Result<()> {
    let world = match &args.world {
        Some(p) => World::from_json(
            &std::fs::read_to_string(p).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?,
        )?,
        None => default_world(),
    };
    if args.preview {
        let img = dikslam::sim::preview::preview(&world)?;
        img.save(&args.output)?;
        outln!("wrote {}", args.output.display())?;
        return Ok(());
    }
    let sun =
        match args.sun.as_deref() {
            None => SunSetting::Default,
            Some("off") => SunSetting::Off,
            Some(h) => SunSetting::TimeOfDay(h.parse().map_err(|_| {
                anyhow::anyhow!("--sun: expected hours (e.g. 9.5) or off, got {h:?}")
            })?),
        };
    let opts = SimOptions {
        seed: args.seed,
        frames: args.frames,
        duration_s: args.duration,
        resolution: args.resolution.parse::<Resolution>()?,
        noise_pct: args.noise,
        rate_hz: args.rate,
        sun,
        kidnaps: args.kidnaps,
        ..SimOptions::default()
    };
    let kind: ScenarioKind = args.scenario.parse()?;
    let runs = Scenario::runs_in_world(world, kind, &opts)?;
    let many = runs.len() > 1;
    let started = std::time::Instant::now();
    for run in &runs {
        let dir = if many {
            args.output.join(format!("session_{}", run.truth().session))
        } else {
            args.output.clone()
        };
        let bar = indicatif::ProgressBar::new(run.len() as u64);
        let summary = dikslam::sim::writer::write_run(run, &dir, &mut |done, _| {
            bar.set_position(done as u64)
        })?;
        bar.finish_and_clear();
        outln!(
            "wrote {} frames, {:.1} MB to {}",
            summary.frames,
            summary.bytes as f64 / 1e6,
            dir.display()
        )?;
    }
    outln!("took {:.1} s", started.elapsed().as_secs_f64())?;
    Ok(())
}
