//! `dikslam signature A.png B.png`: the Fourier signatures of two images and how alike they are.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use dikslam::sensors::{RgbImage, decode_rgb};
use dikslam::vision::filters::{FilterConfig, filter_frame};
use dikslam::vision::{Signature, SignatureConfig, SignatureKind, dis, sim_abs};

#[derive(Args)]
pub struct SignatureArgs {
    /// First image (PNG or JPEG).
    a: PathBuf,
    /// Second image.
    b: PathBuf,
    /// Run the shadow and highlight filters before taking the signatures.
    #[arg(long)]
    filtered: bool,
    /// Signature kind: log_colour_phase (each colour channel, in log, standardised, with each
    /// band's phase against the others), log_colour (without the phases), grey (§11 as printed:
    /// grey level over its mean) or grey_raw (unnormalised).
    #[arg(long, default_value = "log_colour_phase")]
    kind: String,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

fn load(path: &Path, filtered: bool) -> anyhow::Result<RgbImage> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let img = decode_rgb(&bytes).with_context(|| format!("{}", path.display()))?;
    if filtered {
        Ok(filter_frame(&img, &FilterConfig::default())?.image)
    } else {
        Ok(img)
    }
}

pub fn run(args: SignatureArgs) -> anyhow::Result<()> {
    let cfg = SignatureConfig::of_kind(args.kind.parse::<SignatureKind>()?);
    let a = Signature::from_image(&load(&args.a, args.filtered)?, &cfg);
    let b = Signature::from_image(&load(&args.b, args.filtered)?, &cfg);
    let (d, s) = (dis(&a, &b), sim_abs(&a, &b));
    if args.json {
        let v =
            serde_json::json!({ "dis": d, "sim_abs": s, "blank": [a.is_blank(), b.is_blank()] });
        outln!("{v}")?;
    } else {
        outln!("Dis {d:.4}\nSim_abs {s:.1}")?;
        if a.is_blank() || b.is_blank() {
            outln!("note: an image is too dark or too flat to have a signature")?;
        }
    }
    Ok(())
}
