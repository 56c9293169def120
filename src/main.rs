//! The `dikslam` command line: each subcommand is a thin call into the library.

mod cli;

use clap::{Parser, Subcommand};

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
    /// Inspect a dataset (CARMEN log, TUM RGB-D folder): info, reference and odometry as TUM files.
    Dataset(cli::dataset::DatasetArgs),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Sensors => cli::sensors::run(),
        Command::Dataset(args) => cli::dataset::run(args),
    }
}
