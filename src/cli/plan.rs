//! `dikslam plan`: a D* Lite path on a ROS map_server map, written as JSON (and optionally PNG).

use anyhow::Context;
use clap::Args;
use dikslam::nav::{CostParams, LivePlanner, Plan, plan_png};
use dikslam::slam::OccupancyMap;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct PlanArgs {
    /// The map's YAML file (ROS map_server format; it names the PGM/PNG image).
    pub map: PathBuf,
    /// Start position in the map frame, metres: X,Y.
    #[arg(long, value_parser = parse_xy, allow_hyphen_values = true)]
    pub from: (f64, f64),
    /// Goal position in the map frame, metres: X,Y.
    #[arg(long, value_parser = parse_xy, allow_hyphen_values = true)]
    pub to: (f64, f64),
    /// Robot radius in metres: cells this close to an obstacle are blocked.
    #[arg(long, default_value_t = CostParams::default().robot_radius_m)]
    pub robot_radius: f64,
    /// Where to write the plan (JSON).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Also draw the path on the map into this PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
}

fn parse_xy(s: &str) -> Result<(f64, f64), String> {
    let (x, y) = s
        .split_once(',')
        .ok_or_else(|| format!("expected X,Y, got `{s}`"))?;
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|f| f.is_finite())
            .ok_or_else(|| format!("`{v}` is not a finite number"))
    };
    Ok((num(x)?, num(y)?))
}

#[derive(Serialize)]
struct PlanFile<'a> {
    map: String,
    from: [f64; 2],
    to: [f64; 2],
    robot_radius_m: f64,
    planning_time_s: f64,
    #[serde(flatten)]
    plan: &'a Plan,
}

pub fn run(args: PlanArgs) -> anyhow::Result<()> {
    let map = OccupancyMap::read_ros_yaml(&args.map)?;
    let params = CostParams {
        robot_radius_m: args.robot_radius,
        ..CostParams::default()
    };
    let t0 = Instant::now();
    let mut planner = LivePlanner::new(&map, params, args.from, args.to)?;
    let plan = planner.plan()?;
    let planning_time_s = t0.elapsed().as_secs_f64();
    let file = PlanFile {
        map: args.map.display().to_string(),
        from: [args.from.0, args.from.1],
        to: [args.to.0, args.to.1],
        robot_radius_m: args.robot_radius,
        planning_time_s,
        plan: &plan,
    };
    std::fs::write(&args.output, serde_json::to_string_pretty(&file)?)
        .with_context(|| format!("writing {}", args.output.display()))?;
    if let Some(png) = &args.png {
        std::fs::write(png, plan_png(&map, planner.costmap(), &plan)?)
            .with_context(|| format!("writing {}", png.display()))?;
    }
    outln!(
        "path: {} poses, length {:.3} m, cost {:.3}, {} cells expanded, {:.1} ms (cost map + search)",
        plan.poses.len(),
        plan.length_m,
        plan.cost,
        plan.cells_expanded,
        planning_time_s * 1e3
    )?;
    Ok(())
}
