//! `dikslam demo [-o DIR] [--frames N] [--seed S]`: runs `service::demo` and prints its summary.

use clap::Args;
use dikslam::service::demo::{DemoOptions, run_demo};
use dikslam::sim::Resolution;
use std::path::PathBuf;

#[derive(Args)]
pub struct DemoArgs {
    /// Output folder (maps, trajectories, events, report.json, the database).
    #[arg(short, long, default_value = "demo-out")]
    output: PathBuf,
    /// Frames per session (default: the whole route).
    #[arg(long)]
    frames: Option<usize>,
    /// Seed of the simulator and the engine.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Frames per simulated second (the sensors are sampled every 1/rate s).
    #[arg(long, default_value_t = DemoOptions::default().rate_hz)]
    rate: f64,
    /// Camera resolution: 320x240 or 640x480.
    #[arg(long, default_value = "320x240")]
    resolution: String,
    /// Kidnaps during the second session.
    #[arg(long, default_value_t = 1)]
    kidnaps: usize,
}

pub fn run(args: DemoArgs) -> anyhow::Result<()> {
    super::serve::init_logging_with("warn");
    let opts = DemoOptions {
        output: args.output,
        frames: args.frames,
        seed: args.seed,
        rate_hz: args.rate,
        resolution: args.resolution.parse::<Resolution>()?,
        kidnaps: args.kidnaps,
    };
    let runtime = tokio::runtime::Runtime::new()?;
    let report = runtime.block_on(run_demo(&opts, &|line| eprintln!("{line}")))?;
    outln!("{}", report.summary())?;
    Ok(())
}
