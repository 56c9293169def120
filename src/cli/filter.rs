//! `dikslam filter IN.png -o OUT.png [--masks DIR] [--json] [--local-highlights]`: run the
//! shadow and highlight filters on one image, so a user can see what they do to their own
//! camera's frames.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use dikslam::sensors::decode_rgb;
use dikslam::vision::filters::{FilterConfig, HighlightConfig, filter_frame};

#[derive(Args)]
pub struct FilterArgs {
    /// Input image (PNG or JPEG).
    input: PathBuf,
    /// Where to write the filtered image (PNG).
    #[arg(short, long)]
    output: PathBuf,
    /// Also write DIR/shadow.png and DIR/highlight.png (8-bit, 255 where masked).
    #[arg(long, value_name = "DIR")]
    masks: Option<PathBuf>,
    /// Print the filters' reports as JSON instead of a summary.
    #[arg(long)]
    json: bool,
    /// Skip the shadow filter.
    #[arg(long)]
    no_shadow: bool,
    /// Skip the highlight filter.
    #[arg(long)]
    no_highlight: bool,
    /// Find highlights by the local test (white, soft-edged lobes above the local background)
    /// instead of §4's global threshold: far better masks in the simulator, but they cost its
    /// place recognition recall, so the engine does not use it.
    #[arg(long)]
    local_highlights: bool,
}

pub fn run(args: FilterArgs) -> anyhow::Result<()> {
    let bytes = std::fs::read(&args.input)
        .with_context(|| format!("cannot read {}", args.input.display()))?;
    let img = decode_rgb(&bytes).with_context(|| format!("{}", args.input.display()))?;
    let cfg = FilterConfig {
        shadow_enabled: !args.no_shadow,
        highlight_enabled: !args.no_highlight,
        highlight: HighlightConfig {
            local: args.local_highlights,
            ..HighlightConfig::default()
        },
        ..FilterConfig::default()
    };
    let start = std::time::Instant::now();
    let out = filter_frame(&img, &cfg)?;
    let elapsed_ms = start.elapsed().as_secs_f64() * 1e3;
    out.image
        .save_with_format(&args.output, image::ImageFormat::Png)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    if let Some(dir) = &args.masks {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        for (name, mask) in [
            ("shadow.png", &out.shadow_mask),
            ("highlight.png", &out.highlight_mask),
        ] {
            let path = dir.join(name);
            mask.to_gray_image()
                .save_with_format(&path, image::ImageFormat::Png)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
    }
    let report = serde_json::json!({
        "input": args.input,
        "output": args.output,
        "width": img.width(),
        "height": img.height(),
        "shadow_masked_px": out.shadow_mask.count(),
        "highlight_masked_px": out.highlight_mask.count(),
        "shadow": out.shadow,
        "highlight": out.highlight,
        "elapsed_ms": elapsed_ms,
    });
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        let changed = |r: Option<usize>| r.map_or("off".to_string(), |c| c.to_string());
        outln!(
            "{}×{}: shadow mask {} px, {} px changed; highlight mask {} px, {} px changed; {:.1} ms",
            img.width(),
            img.height(),
            out.shadow_mask.count(),
            changed(out.shadow.as_ref().map(|s| s.pixels_changed)),
            out.highlight_mask.count(),
            changed(out.highlight.as_ref().map(|h| h.pixels_changed)),
            elapsed_ms
        )?;
    }
    Ok(())
}
