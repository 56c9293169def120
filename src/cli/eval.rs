//! `dikslam eval ate|rpe GT EST`: trajectory errors with evo's options and evo's numbers.

use anyhow::Context;
use clap::{Args, Subcommand};
use dikslam::eval::{
    Alignment, AssociationMethod, AssociationOptions, AteOptions, DeltaUnit, ErrorStats,
    MalformedLines, PairSelection, Relation, RpeOptions, Trajectory, ate, ate_svg, rpe,
};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct EvalArgs {
    #[command(subcommand)]
    command: EvalCommand,
}

#[derive(Subcommand)]
enum EvalCommand {
    /// Absolute trajectory error (evo_ape). Default alignment: none, as in evo; pass
    /// `--align se3` for evo's `-a` (TUM evaluate_ate.py), `--align sim3` for `-as`.
    Ate(AteArgs),
    /// Relative pose error (evo_rpe): evo's pair rules, or TUM evaluate_rpe.py's with
    /// --tum-fixed-delta.
    Rpe(RpeArgs),
}

#[derive(Args)]
struct Common {
    /// Ground-truth trajectory, TUM format (`t tx ty tz qx qy qz qw`).
    gt: PathBuf,
    /// Estimated trajectory, TUM format.
    est: PathBuf,
    /// Alignment of the estimate before comparing: none (default, like evo without -a), se3
    /// (evo -a) or sim3 (evo -as).
    #[arg(long, default_value = "none", value_parser = parse::<Alignment>)]
    align: Alignment,
    /// Association window in seconds [default: 0.01 for evo, 0.02 for tum].
    #[arg(long)]
    t_max_diff: Option<f64>,
    /// Time offset added to the estimate's stamps, seconds.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    t_offset: f64,
    /// Association rule: evo (nearest stamp, evo_ape/evo_rpe) or tum (greedy one-to-one,
    /// associate.py).
    #[arg(long, default_value = "evo", value_parser = ["evo", "tum"])]
    assoc: String,
    /// What is measured: trans (metres), angle-deg or angle-rad.
    #[arg(long, default_value = "trans", value_parser = parse::<Relation>)]
    relation: Relation,
    /// Skip malformed lines instead of refusing the file.
    #[arg(long)]
    skip_malformed: bool,
    /// Print exactly one JSON object with rmse, mean, median, std, min, max, sse, pairs.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct AteArgs {
    #[command(flatten)]
    common: Common,
    /// Write a top view of ground truth and aligned estimate, coloured by error, as SVG.
    #[arg(long)]
    plot: Option<PathBuf>,
}

#[derive(Args)]
struct RpeArgs {
    #[command(flatten)]
    common: Common,
    /// The delta between the poses of a pair, in --delta-unit.
    #[arg(long, default_value_t = 1.0)]
    delta: f64,
    /// Unit of the delta: f (frames), s (seconds), m (path metres), rad, deg.
    #[arg(long, default_value = "f", value_parser = parse::<DeltaUnit>)]
    delta_unit: DeltaUnit,
    /// Use all pairs (evo --all_pairs) instead of consecutive pairs.
    #[arg(long, conflicts_with = "tum_fixed_delta")]
    all_pairs: bool,
    /// TUM evaluate_rpe.py --fixed_delta semantics (all of its pairs, no random subsampling).
    #[arg(long)]
    tum_fixed_delta: bool,
    /// Relative tolerance of the delta in all-pairs mode (evo --delta_tol).
    #[arg(long, default_value_t = 0.1)]
    delta_tol: f64,
}

fn parse<T: std::str::FromStr<Err = dikslam::eval::EvalError>>(s: &str) -> Result<T, String> {
    s.parse()
        .map_err(|e: dikslam::eval::EvalError| e.to_string())
}

pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    match args.command {
        EvalCommand::Ate(a) => run_ate(a),
        EvalCommand::Rpe(a) => run_rpe(a),
    }
}

fn load(path: &Path, skip: bool) -> anyhow::Result<Trajectory> {
    let policy = if skip {
        MalformedLines::Skip
    } else {
        MalformedLines::Error
    };
    Trajectory::read_tum_with(path, policy).context("cannot read trajectory")
}

fn association(c: &Common) -> AssociationOptions {
    let base = if c.assoc == "tum" {
        AssociationOptions::tum()
    } else {
        AssociationOptions::evo()
    };
    AssociationOptions {
        method: if c.assoc == "tum" {
            AssociationMethod::Tum
        } else {
            AssociationMethod::Evo
        },
        max_diff_s: c.t_max_diff.unwrap_or(base.max_diff_s),
        offset_s: c.t_offset,
    }
}

fn alignment_note(a: Alignment) -> &'static str {
    match a {
        Alignment::None => "(not aligned)",
        Alignment::Se3 => "(with SE(3) Umeyama alignment)",
        Alignment::Sim3 => "(with Sim(3) Umeyama alignment)",
    }
}

fn print(stats: &ErrorStats, title: &str, json: bool) -> std::io::Result<()> {
    if json {
        outln!("{}", stats.to_json())?;
        return Ok(());
    }
    outln!("{title}\n")?;
    for (name, v) in [
        ("max", stats.max),
        ("mean", stats.mean),
        ("median", stats.median),
        ("min", stats.min),
        ("rmse", stats.rmse),
        ("sse", stats.sse),
        ("std", stats.std),
    ] {
        outln!("{name:>10}\t{v:.6}")?;
    }
    outln!("{:>10}\t{}", "pairs", stats.pairs)?;
    Ok(())
}

fn run_ate(a: AteArgs) -> anyhow::Result<()> {
    let c = &a.common;
    let gt = load(&c.gt, c.skip_malformed)?;
    let est = load(&c.est, c.skip_malformed)?;
    let options = AteOptions {
        association: association(c),
        alignment: c.align,
        relation: c.relation,
    };
    let result = ate(&gt, &est, &options)?;
    if result.transform.degenerate {
        eprintln!(
            "warning: degenerate alignment (collinear or too few points); rotation not unique"
        );
    }
    let title = format!(
        "APE w.r.t. {} ({})\n{}",
        c.relation.describe(),
        c.relation.unit(),
        alignment_note(c.align)
    );
    if let Some(path) = &a.plot {
        let svg = ate_svg(&result, &title.replace('\n', " "), c.relation.unit());
        std::fs::write(path, svg).with_context(|| format!("cannot write {}", path.display()))?;
    }
    print(&result.stats, &title, c.json)?;
    Ok(())
}

fn run_rpe(a: RpeArgs) -> anyhow::Result<()> {
    let c = &a.common;
    let gt = load(&c.gt, c.skip_malformed)?;
    let est = load(&c.est, c.skip_malformed)?;
    let selection = if a.tum_fixed_delta {
        PairSelection::TumFixedDelta
    } else if a.all_pairs {
        PairSelection::AllPairs
    } else {
        PairSelection::Consecutive
    };
    let options = RpeOptions {
        association: association(c),
        alignment: c.align,
        relation: c.relation,
        delta: a.delta,
        unit: a.delta_unit,
        selection,
        rel_delta_tol: a.delta_tol,
    };
    let result = rpe(&gt, &est, &options)?;
    let pairs = match selection {
        PairSelection::Consecutive => "using consecutive pairs",
        PairSelection::AllPairs => "using all pairs",
        PairSelection::TumFixedDelta => "using TUM fixed-delta pairs",
    };
    let title = format!(
        "RPE w.r.t. {} ({})\nfor delta = {} ({}) {pairs}\n{}",
        c.relation.describe(),
        c.relation.unit(),
        a.delta,
        a.delta_unit.name(),
        alignment_note(c.align)
    );
    print(&result.stats, &title, c.json)?;
    Ok(())
}
