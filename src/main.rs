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
    /// Remove shadows and highlights from an image; optionally write the masks.
    Filter(cli::filter::FilterArgs),
    /// Compare two images by their Fourier signatures (Dis and Sim_abs).
    Signature(cli::signature::SignatureArgs),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Sensors => cli::sensors::run(),
        Command::Dataset(args) => cli::dataset::run(args),
        Command::Filter(args) => cli::filter::run(args),
        Command::Signature(args) => cli::signature::run(args),
    }
}
