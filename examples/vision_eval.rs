//! Measures the illumination filters and the Fourier signatures against the simulator's ground
//! truth, in process (nothing is written to disk), and prints markdown tables:
//!
//! 1. shadow and highlight mask precision / recall / IoU over frames of the default world's
//!    `static` run at two sun angles (pixel counts pooled over all frames);
//! 2. the fraction of pixels masked where the truth has no shadow or no highlight (sun off and
//!    lamps off: ambient only; sun off with every material matte);
//! 3. recall@1 and recall@5 of signature ranking across lighting: references are keyframes
//!    (one per metre travelled or 20° turned) of `sessions` day 1 without photometric noise, queries are
//!    frames of day 2 (other sun, moved objects, other start) at +5 % and +10 % noise; a query
//!    is right when the reference is within 1 m and 30° of its true base pose. Filters on / off.
//!
//! Run: `cargo run --release --example vision_eval -- --step 12 --seed 1 [--filters cfg.json]
//! [--signature grey]`

use anyhow::{Context, Result, bail};
use clap::Parser;
use dikslam::eval::{MaskCounts, RecallAtK};
use dikslam::geometry::{Pose2, wrap_angle};
use dikslam::sensors::RgbImage;
use dikslam::sim::{Resolution, Scenario, ScenarioKind, SimFrame, SimOptions, SimRun, SunSetting};
use dikslam::vision::filters::{FilterConfig, filter_frame};
use dikslam::vision::{Signature, SignatureConfig, SignatureKind, dis};
use std::time::Instant;

#[derive(Parser, Debug)]
#[command(about = "Filter mask quality and signature recall against the simulator's truth")]
struct Args {
    /// Seed of the simulator runs.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Use every STEP-th frame of the mask runs and of the query session.
    #[arg(long, default_value_t = 12)]
    step: usize,
    /// Sun times of day (hours) for the mask runs.
    #[arg(long, value_delimiter = ',', default_value = "10,15")]
    suns: Vec<f64>,
    /// Frames per sun-less control run (every STEP-th of them is used).
    #[arg(long, default_value_t = 1200)]
    control_frames: usize,
    /// Distance between reference keyframes of day 1, metres.
    #[arg(long, default_value_t = 1.0)]
    keyframe_m: f64,
    /// Query noise levels, percent.
    #[arg(long, value_delimiter = ',', default_value = "5,10")]
    noise: Vec<f64>,
    /// Camera resolution: 320x240 or 640x480.
    #[arg(long, default_value = "320x240")]
    resolution: String,
    /// Skip the mask tables.
    #[arg(long)]
    no_masks: bool,
    /// Skip the recall table.
    #[arg(long)]
    no_recall: bool,
    /// Filter configuration (JSON of `FilterConfig`, missing fields default) instead of the
    /// defaults.
    #[arg(long)]
    filters: Option<std::path::PathBuf>,
    /// Signature kind: log_colour_phase (the default), log_colour, grey (§11 as printed) or
    /// grey_raw.
    #[arg(long, default_value = "log_colour_phase")]
    signature: String,
}

/// Pooled counts of one condition.
#[derive(Default)]
struct MaskRow {
    frames: usize,
    shadow: MaskCounts,
    highlight: MaskCounts,
}

/// The filter configuration of this run: `--filters FILE` or the defaults, serial bands.
fn load_filters(path: Option<&std::path::Path>) -> Result<FilterConfig> {
    let cfg = match path {
        Some(p) => serde_json::from_str(
            &std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
        )
        .with_context(|| format!("parsing {}", p.display()))?,
        None => FilterConfig::default(),
    };
    Ok(FilterConfig {
        bands: Some(1),
        ..cfg
    })
}

fn rgb_of(f: &SimFrame) -> Result<&RgbImage> {
    f.frame
        .rgb
        .as_ref()
        .context("a simulated frame without RGB")
}

fn mask_row(run: &SimRun, step: usize, cfg: &FilterConfig) -> Result<MaskRow> {
    let mut row = MaskRow::default();
    for f in run.frames().step_by(step) {
        let f = f?;
        let out = filter_frame(rgb_of(&f)?, cfg)?;
        row.shadow
            .add(out.shadow_mask.bits(), f.shadow_mask.as_raw())?;
        row.highlight
            .add(out.highlight_mask.bits(), f.highlight_mask.as_raw())?;
        row.frames += 1;
    }
    Ok(row)
}

fn pct(x: Option<f64>) -> String {
    x.map_or_else(|| "–".into(), |v| format!("{:.3}", v))
}

fn frac(x: Option<f64>) -> String {
    x.map_or_else(|| "–".into(), |v| format!("{:.4} %", 100.0 * v))
}

fn print_mask_table(rows: &[(String, MaskRow)]) {
    println!("| condition | frames | mask | truth px | predicted px | precision | recall | IoU |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, r) in rows {
        for (which, c) in [("shadow", &r.shadow), ("highlight", &r.highlight)] {
            println!(
                "| {name} | {} | {which} | {} | {} | {} | {} | {} |",
                r.frames,
                frac(c.truth_fraction()),
                frac(c.predicted_fraction()),
                pct(c.precision()),
                pct(c.recall()),
                pct(c.iou()),
            );
        }
    }
}

/// Whether a reference pose is an acceptable answer for a query pose.
fn close(reference: &Pose2, query: &Pose2) -> bool {
    let d = (reference.x - query.x).hypot(reference.y - query.y);
    d <= 1.0 && wrap_angle(reference.theta - query.theta).abs() <= 30f64.to_radians()
}

/// Signatures of a frame without and with the filters.
fn signatures(f: &SimFrame, sig: &SignatureConfig, cfg: &FilterConfig) -> Result<[Signature; 2]> {
    let rgb = rgb_of(f)?;
    let filtered = filter_frame(rgb, cfg)?;
    Ok([
        Signature::from_image(rgb, sig),
        Signature::from_image(&filtered.image, sig),
    ])
}

/// Indices of frames at least `spacing_m` of travel apart, starting with frame 0.
fn keyframes(run: &SimRun, spacing_m: f64) -> Vec<usize> {
    let mut out = vec![0];
    let mut last = run.base_truth(0);
    let mut travelled = 0.0;
    for i in 1..run.len() {
        let p = run.base_truth(i);
        let q = run.base_truth(i - 1);
        travelled += (p.x - q.x).hypot(p.y - q.y);
        if travelled >= spacing_m || wrap_angle(p.theta - last.theta).abs() > 20f64.to_radians() {
            out.push(i);
            travelled = 0.0;
            last = p;
        }
    }
    out
}

/// Renders the frames `indices` (ascending) of a run, skipping the others unrendered.
fn frames_at(run: &SimRun, indices: &[usize]) -> Result<Vec<SimFrame>> {
    let mut it = run.frames();
    let mut next = 0;
    let mut out = Vec::with_capacity(indices.len());
    for &i in indices {
        let f = it
            .nth(i - next)
            .context("keyframe index beyond the run")??;
        next = i + 1;
        out.push(f);
    }
    Ok(out)
}

fn main() -> Result<()> {
    let args = Args::parse();
    if args.step == 0 {
        bail!("--step must be at least 1");
    }
    let resolution: Resolution = args.resolution.parse()?;
    let cfg = load_filters(args.filters.as_deref())?;
    let base = SimOptions {
        seed: args.seed,
        resolution,
        ..SimOptions::default()
    };
    let t0 = Instant::now();
    println!(
        "# vision_eval: seed {}, {}x{}, every {}th frame\n",
        args.seed, resolution.width, resolution.height, args.step
    );
    println!("filters: `{}`\n", serde_json::to_string(&cfg)?);
    if !args.no_masks {
        let mut rows = Vec::new();
        for &h in &args.suns {
            let opts = SimOptions {
                sun: SunSetting::TimeOfDay(h),
                ..base.clone()
            };
            let run = Scenario::new(ScenarioKind::Static, &opts)?;
            rows.push((
                format!("static, sun {h} h"),
                mask_row(&run, args.step, &cfg)?,
            ));
            eprintln!("masks at {h} h done ({:.0} s)", t0.elapsed().as_secs_f64());
        }
        let flat = SimOptions {
            sun: SunSetting::Off,
            lamps_on: false,
            frames: Some(args.control_frames),
            ..base.clone()
        };
        let run = Scenario::new(ScenarioKind::Static, &flat)?;
        rows.push((
            "sun off, lamps off (ambient only)".into(),
            mask_row(&run, args.step, &cfg)?,
        ));
        let mut matte = dikslam::sim::default_world();
        for m in matte.materials.values_mut() {
            m.specular = 0.0;
        }
        let dark = SimOptions {
            sun: SunSetting::Off,
            frames: Some(args.control_frames),
            ..base.clone()
        };
        let run = Scenario::in_world(matte, ScenarioKind::Static, &dark)?;
        rows.push((
            "sun off, lamps on, all matte".into(),
            mask_row(&run, args.step, &cfg)?,
        ));
        eprintln!("control runs done ({:.0} s)", t0.elapsed().as_secs_f64());
        println!("## Mask quality (pixel counts pooled over the frames)\n");
        print_mask_table(&rows);
        println!();
    }
    if !args.no_recall {
        let sig = SignatureConfig::of_kind(args.signature.parse::<SignatureKind>()?);
        let (day1, _) = Scenario::sessions(&base)?;
        let kf = keyframes(&day1, args.keyframe_m);
        let refs = frames_at(&day1, &kf)?;
        let ref_sigs = refs
            .iter()
            .map(|f| signatures(f, &sig, &cfg))
            .collect::<Result<Vec<_>>>()?;
        let ref_poses: Vec<Pose2> = refs.iter().map(|f| f.base_truth).collect();
        eprintln!(
            "{} references rendered ({:.0} s)",
            refs.len(),
            t0.elapsed().as_secs_f64()
        );
        println!(
            "## Recall across lighting ({} signatures): {} references (day 1, sun 10 h, no \
             noise), day 2 (sun 15 h, 6 objects moved) every {}th frame as queries\n",
            args.signature,
            refs.len(),
            args.step
        );
        println!("| query noise | filters | queries | no correct ref | recall@1 | recall@5 |");
        println!("|---|---|---|---|---|---|");
        for &noise in &args.noise {
            let opts = SimOptions {
                noise_pct: Some(noise),
                ..base.clone()
            };
            let (_, day2) = Scenario::sessions(&opts)?;
            let mut scores = [RecallAtK::new(&[1, 5])?, RecallAtK::new(&[1, 5])?];
            for q in day2.frames().step_by(args.step) {
                let q = q?;
                let correct: Vec<bool> =
                    ref_poses.iter().map(|r| close(r, &q.base_truth)).collect();
                let qs = signatures(&q, &sig, &cfg)?;
                for (on, score) in scores.iter_mut().enumerate() {
                    let d: Vec<f64> = ref_sigs.iter().map(|r| dis(&r[on], &qs[on])).collect();
                    score.add_query(&d, &correct)?;
                }
            }
            for (on, s) in scores.iter().enumerate() {
                println!(
                    "| +{noise} % | {} | {} | {} | {} | {} |",
                    if on == 1 { "on" } else { "off" },
                    s.queries(),
                    s.unreachable(),
                    pct(s.recall(1)),
                    pct(s.recall(5)),
                );
            }
            eprintln!(
                "queries at +{noise} % done ({:.0} s)",
                t0.elapsed().as_secs_f64()
            );
        }
        println!();
    }
    eprintln!("total {:.0} s", t0.elapsed().as_secs_f64());
    Ok(())
}
