//! Illumination filters run before anything looks at the image: the shadow filter (§3), then
//! the highlight filter (§4), both on parallel horizontal bands (§5) with output bit-identical
//! to the serial run.

pub mod bands;
pub mod components;
pub mod highlight;
pub mod hsi;
pub mod morphology;
pub mod shadow;
pub mod threshold;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::sensors::RgbImage;
pub use bands::Bands;
pub use highlight::{HighlightConfig, HighlightOutput, HighlightReport, highlight_filter};
pub use shadow::{ShadowConfig, ShadowOutput, ShadowReport, shadow_filter};

/// Why a filter refused to run.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum FilterError {
    #[error("{field}: {reason}")]
    Config { field: String, reason: String },
}

impl FilterError {
    pub(crate) fn config(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Config {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// A binary per-pixel mask, row-major, one byte per pixel (0 or 1).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mask {
    width: usize,
    height: usize,
    bits: Vec<u8>,
}

impl Mask {
    /// An all-clear mask.
    pub fn empty(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            bits: vec![0; width * height],
        }
    }

    /// Wraps 0/1 bytes (any non-zero byte counts as set).
    pub fn from_bits(width: usize, height: usize, bits: Vec<u8>) -> Self {
        debug_assert_eq!(bits.len(), width * height);
        Self {
            width,
            height,
            bits: bits.into_iter().map(|b| u8::from(b != 0)).collect(),
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }
    /// Whether pixel index `i` (= v·width + u) is set.
    pub fn get(&self, i: usize) -> bool {
        self.bits.get(i).is_some_and(|&b| b != 0)
    }
    /// The 0/1 bytes.
    pub fn bits(&self) -> &[u8] {
        &self.bits
    }
    /// Number of set pixels.
    pub fn count(&self) -> usize {
        self.bits.iter().filter(|&&b| b != 0).count()
    }
    /// An 8-bit grey image, 255 where set.
    pub fn to_gray_image(&self) -> image::GrayImage {
        let data = self
            .bits
            .iter()
            .map(|&b| if b != 0 { 255 } else { 0 })
            .collect();
        image::GrayImage::from_raw(self.width as u32, self.height as u32, data)
            .unwrap_or_else(|| image::GrayImage::new(0, 0))
    }
}

/// Which filters run, their parameters, and the band count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FilterConfig {
    pub shadow_enabled: bool,
    pub highlight_enabled: bool,
    pub shadow: ShadowConfig,
    pub highlight: HighlightConfig,
    /// Horizontal bands for parallel execution; `None` = two per rayon worker thread.
    pub bands: Option<usize>,
}

impl Default for FilterConfig {
    fn default() -> Self {
        Self {
            shadow_enabled: true,
            highlight_enabled: true,
            shadow: ShadowConfig::default(),
            highlight: HighlightConfig::default(),
            bands: None,
        }
    }
}

impl FilterConfig {
    /// The band count this configuration asks for.
    pub fn band_count(&self) -> Bands {
        self.bands.map_or_else(Bands::per_thread, Bands::new)
    }
}

/// Both filters' result for one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Filtered {
    pub image: RgbImage,
    pub shadow_mask: Mask,
    pub highlight_mask: Mask,
    pub shadow: Option<ShadowReport>,
    pub highlight: Option<HighlightReport>,
}

/// Shadow filter, then highlight filter on its output (§0 step 2), each if enabled.
pub fn filter_frame(img: &RgbImage, cfg: &FilterConfig) -> Result<Filtered, FilterError> {
    let bands = cfg.band_count();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let (mut image, shadow_mask, shadow) = if cfg.shadow_enabled {
        let s = shadow_filter(img, &cfg.shadow, bands)?;
        (s.image, s.mask, Some(s.report))
    } else {
        (img.clone(), Mask::empty(w, h), None)
    };
    let (highlight_mask, highlight) = if cfg.highlight_enabled {
        let hl = highlight_filter(&image, &cfg.highlight, bands)?;
        image = hl.image;
        (hl.mask, Some(hl.report))
    } else {
        (Mask::empty(w, h), None)
    };
    Ok(Filtered {
        image,
        shadow_mask,
        highlight_mask,
        shadow,
        highlight,
    })
}
