//! `dikslam dataset`: what a dataset holds, and its reference and odometry as TUM files.

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use dikslam::datasets::{self, Dataset, DatasetInfo, Format};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct DatasetArgs {
    #[command(subcommand)]
    command: DatasetCommand,
}

#[derive(Subcommand)]
enum DatasetCommand {
    /// Print the kind, frame count, duration, sensors, reference and notes of a dataset.
    Info {
        #[command(flatten)]
        input: Input,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Write the reference trajectory (ground truth or corrected poses) as a TUM file.
    Reference {
        #[command(flatten)]
        input: Input,
        /// Output TUM trajectory file.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Write the raw odometry at the frame times (planar, z = 0) as a TUM file.
    Odometry {
        #[command(flatten)]
        input: Input,
        /// Output TUM trajectory file.
        #[arg(short, long)]
        output: PathBuf,
    },
}

#[derive(Args)]
struct Input {
    /// A CARMEN log (.log or .log.gz) or a TUM RGB-D folder.
    path: PathBuf,
    /// auto, tum, carmen or sim.
    #[arg(long, default_value = "auto", value_parser = clap::value_parser!(Format))]
    format: Format,
}

impl Input {
    fn open(&self) -> anyhow::Result<Box<dyn Dataset>> {
        Ok(datasets::open(&self.path, self.format)?)
    }
}

pub fn run(args: DatasetArgs) -> anyhow::Result<()> {
    match args.command {
        DatasetCommand::Info { input, json } => {
            let info = input.open()?.info()?;
            if json {
                outln!("{}", serde_json::to_string_pretty(&info)?)?;
            } else {
                out!("{}", render(&input.path, &info))?;
            }
        }
        DatasetCommand::Reference { input, output } => {
            let Some(traj) = input.open()?.reference()? else {
                bail!("{} has no reference trajectory", input.path.display());
            };
            write(&traj, &output, "reference")?;
        }
        DatasetCommand::Odometry { input, output } => {
            let Some(traj) = input.open()?.odometry()? else {
                bail!("{} has no odometry", input.path.display());
            };
            write(&traj, &output, "odometry")?;
        }
    }
    Ok(())
}

fn write(traj: &dikslam::eval::Trajectory, output: &Path, what: &str) -> anyhow::Result<()> {
    traj.write_tum(output)
        .with_context(|| format!("writing {}", output.display()))?;
    outln!("wrote {} {what} poses to {}", traj.len(), output.display())?;
    Ok(())
}

fn render(path: &Path, info: &DatasetInfo) -> String {
    let mut out = format!(
        "{}\n  kind:      {}\n  frames:    {}\n  duration:  {:.3} s\n  reference: {}\n  sensors:\n",
        path.display(),
        info.kind,
        info.frames,
        info.duration_s,
        if info.has_reference { "yes" } else { "no" }
    );
    for s in &info.sensors {
        out.push_str(&format!("    - {s}\n"));
    }
    if !info.notes.is_empty() {
        out.push_str("  notes:\n");
        for n in &info.notes {
            out.push_str(&format!("    - {n}\n"));
        }
    }
    out
}
