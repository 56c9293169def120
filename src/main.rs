//! The `dikslam` command line: each subcommand is a thin call into the library.

mod cli;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "dikslam",
    version,
    about = "DIK-SLAM: Monte-Carlo SLAM with kidnap recovery, as a service"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the sensor configuration a session uses by default, as JSON.
    Sensors,
    /// Trajectory errors (ATE, RPE) with evo's options and numbers.
    Eval(cli::eval::EvalArgs),
    /// Plan a path with D* Lite on a ROS map_server map (YAML + PGM), written as JSON.
    Plan(cli::plan::PlanArgs),
    /// Inspect a dataset (CARMEN log, TUM RGB-D folder): info, reference and odometry as TUM files.
    Dataset(cli::dataset::DatasetArgs),
    /// Remove shadows and highlights from an image; optionally write the masks.
    Filter(cli::filter::FilterArgs),
    /// Compare two images by their Fourier signatures (Dis and Sim_abs).
    Signature(cli::signature::SignatureArgs),
    /// Run SLAM on a dataset and write trajectories, map, changes, events and a report.
    Run(cli::run::RunArgs),
    /// Simulate the built-in building (or a world file) and write a dataset folder.
    Sim(cli::sim::SimArgs),
    /// Run the HTTP API (loopback by default; there is no authentication).
    Serve(cli::serve::ServeArgs),
    /// The demo: the server in-process, the simulated robot over HTTP on two days (mapping, then
    /// relocalising against the saved map through a kidnap), a summary and an output folder.
    Demo(cli::demo::DemoArgs),
}

fn main() -> ExitCode {
    dikslam::allocator::keep_freed_memory();
    match run(Cli::parse().command) {
        Ok(()) => ExitCode::SUCCESS,
        // The reader went away (`dikslam run --json | head`): stop quietly, as Unix tools do.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("Error: {e:?}");
            ExitCode::FAILURE
        }
    }
}

fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Sensors => cli::sensors::run(),
        Command::Eval(args) => cli::eval::run(args),
        Command::Plan(args) => cli::plan::run(args),
        Command::Dataset(args) => cli::dataset::run(args),
        Command::Filter(args) => cli::filter::run(args),
        Command::Signature(args) => cli::signature::run(args),
        Command::Run(args) => cli::run::run(args),
        Command::Sim(args) => cli::sim::run(args),
        Command::Serve(args) => cli::serve::run(args),
        Command::Demo(args) => cli::demo::run(args),
    }
}
