//! Fourier signatures for place recognition (ALGORITHMS.md §11, after Ishiguro & Tsuji 1996):
//! per horizontal band of the grey image, the magnitudes of the first DFT coefficients, which
//! do not change under a circular shift of the row; compared by `dis`, `sim` and `sim_abs`.

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::sensors::RgbImage;

/// The version byte that starts every encoded signature.
pub const SIGNATURE_ENCODING_VERSION: u8 = 1;

/// Mean grey level (0..255) below which an image is too dark to have a signature.
const MIN_MEAN_GREY: f64 = 1e-3;

/// Why a signature or its configuration was refused.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum SignatureError {
    #[error("signature config: {0}")]
    Config(String),
    #[error("signature bytes: {0}")]
    Truncated(String),
    #[error("signature bytes: version {found} is not supported (expected {expected})")]
    Version { found: u8, expected: u8 },
    #[error("signature bytes: {0}")]
    Invalid(String),
}

/// Shape of a signature: `bands` horizontal bands, rows resampled to `columns` samples, and
/// the first `coeffs` DFT magnitudes kept per band (`coeffs ≤ columns/2 + 1`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "RawSignatureConfig", into = "RawSignatureConfig")]
pub struct SignatureConfig {
    bands: u16,
    columns: u16,
    coeffs: u16,
    normalise: bool,
}

#[derive(Serialize, Deserialize)]
struct RawSignatureConfig {
    bands: u16,
    columns: u16,
    coeffs: u16,
    normalise: bool,
}

impl TryFrom<RawSignatureConfig> for SignatureConfig {
    type Error = SignatureError;
    fn try_from(r: RawSignatureConfig) -> Result<Self, Self::Error> {
        SignatureConfig::new(r.bands, r.columns, r.coeffs, r.normalise)
    }
}

impl From<SignatureConfig> for RawSignatureConfig {
    fn from(c: SignatureConfig) -> Self {
        RawSignatureConfig {
            bands: c.bands,
            columns: c.columns,
            coeffs: c.coeffs,
            normalise: c.normalise,
        }
    }
}

impl Default for SignatureConfig {
    /// l = 16 bands, W' = 128 columns, m = 16 coefficients, gain-normalised (§11).
    fn default() -> Self {
        Self {
            bands: 16,
            columns: 128,
            coeffs: 16,
            normalise: true,
        }
    }
}

impl SignatureConfig {
    /// A checked configuration. `normalise` divides by `W'·ḡ` so a global gain does not matter.
    pub fn new(
        bands: u16,
        columns: u16,
        coeffs: u16,
        normalise: bool,
    ) -> Result<Self, SignatureError> {
        if bands == 0 || columns == 0 || coeffs == 0 {
            return Err(SignatureError::Config(
                "bands, columns and coeffs must be at least 1".into(),
            ));
        }
        if u32::from(coeffs) > u32::from(columns) / 2 + 1 {
            return Err(SignatureError::Config(format!(
                "coeffs {coeffs} exceeds columns/2 + 1 = {}",
                columns / 2 + 1
            )));
        }
        Ok(Self {
            bands,
            columns,
            coeffs,
            normalise,
        })
    }

    pub fn bands(&self) -> u16 {
        self.bands
    }
    pub fn columns(&self) -> u16 {
        self.columns
    }
    pub fn coeffs(&self) -> u16 {
        self.coeffs
    }
    pub fn normalise(&self) -> bool {
        self.normalise
    }
}

/// A Fourier signature: `bands × coeffs` non-negative magnitudes, band-major.
/// All zeros means "no signature" (a black or empty image).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawSignature")]
pub struct Signature {
    bands: u16,
    coeffs: u16,
    values: Vec<f32>,
}

#[derive(Deserialize)]
struct RawSignature {
    bands: u16,
    coeffs: u16,
    values: Vec<f32>,
}

impl TryFrom<RawSignature> for Signature {
    type Error = SignatureError;
    fn try_from(r: RawSignature) -> Result<Self, Self::Error> {
        Signature::checked(r.bands, r.coeffs, r.values)
    }
}

impl Signature {
    /// The signature of an image's grey level (mean of R, G, B), per §11.
    pub fn from_image(img: &RgbImage, cfg: &SignatureConfig) -> Signature {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let bands = usize::from(cfg.bands);
        let cols = usize::from(cfg.columns);
        let blank = Signature {
            bands: cfg.bands,
            coeffs: cfg.coeffs,
            values: vec![0.0; bands * usize::from(cfg.coeffs)],
        };
        if w == 0 || h == 0 {
            return blank;
        }
        let col_bin: Vec<usize> = (0..w).map(|u| u * cols / w).collect();
        let col_count = bin_counts(w, cols);
        let row_count = bin_counts(h, bands);
        let raw = img.as_raw();
        // Integer sums of R+G+B per (band, column bin): exact, so the result is order-free.
        let mut sums = vec![0u64; bands * cols];
        for v in 0..h {
            let band = v * bands / h;
            let acc = &mut sums[band * cols..(band + 1) * cols];
            let row = &raw[v * w * 3..(v + 1) * w * 3];
            for (px, &bin) in row.chunks_exact(3).zip(&col_bin) {
                acc[bin] += u64::from(px[0]) + u64::from(px[1]) + u64::from(px[2]);
            }
        }
        let grey: Vec<f64> = sums
            .iter()
            .enumerate()
            .map(|(i, &s)| {
                let (b, c) = (i / cols, i % cols);
                s as f64 / (3.0 * (row_count[b] * col_count[c]) as f64)
            })
            .collect();
        Self::from_bands(&grey, cfg).unwrap_or(blank)
    }

    /// The signature of band signals already resampled to `bands × columns` (band-major).
    /// `None` if the length is wrong or the mean is below the darkness floor.
    fn from_bands(grey: &[f64], cfg: &SignatureConfig) -> Option<Signature> {
        let bands = usize::from(cfg.bands);
        let cols = usize::from(cfg.columns);
        let m = usize::from(cfg.coeffs);
        if grey.len() != bands * cols {
            return None;
        }
        let mean = grey.iter().sum::<f64>() / grey.len() as f64;
        if mean < MIN_MEAN_GREY {
            return None;
        }
        let scale = if cfg.normalise {
            1.0 / (cols as f64 * mean)
        } else {
            1.0
        };
        let fft = FftPlanner::<f64>::new().plan_fft_forward(cols);
        let mut buf: Vec<Complex<f64>> = grey.iter().map(|&g| Complex::new(g, 0.0)).collect();
        fft.process(&mut buf);
        let mut values = Vec::with_capacity(bands * m);
        for band in buf.chunks_exact(cols) {
            values.extend(band[..m].iter().map(|c| (c.norm() * scale) as f32));
        }
        Some(Signature {
            bands: cfg.bands,
            coeffs: cfg.coeffs,
            values,
        })
    }

    pub fn bands(&self) -> u16 {
        self.bands
    }
    pub fn coeffs(&self) -> u16 {
        self.coeffs
    }
    /// The magnitudes, band-major (`values()[band * coeffs + k]`).
    pub fn values(&self) -> &[f32] {
        &self.values
    }
    /// True for the "no signature" of a black or empty image.
    pub fn is_blank(&self) -> bool {
        self.values.iter().all(|&v| v == 0.0)
    }

    /// Encodes as: version byte, bands (u16 LE), coeffs (u16 LE), bands·coeffs f32 LE.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(5 + 4 * self.values.len());
        out.push(SIGNATURE_ENCODING_VERSION);
        out.extend_from_slice(&self.bands.to_le_bytes());
        out.extend_from_slice(&self.coeffs.to_le_bytes());
        for v in &self.values {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Decodes `to_bytes` output; refuses a wrong version, truncated or trailing bytes, and
    /// negative or non-finite magnitudes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Signature, SignatureError> {
        let (&version, rest) = bytes
            .split_first()
            .ok_or_else(|| SignatureError::Truncated("empty input".into()))?;
        if version != SIGNATURE_ENCODING_VERSION {
            return Err(SignatureError::Version {
                found: version,
                expected: SIGNATURE_ENCODING_VERSION,
            });
        }
        if rest.len() < 4 {
            return Err(SignatureError::Truncated(format!(
                "{} header bytes, need 4",
                rest.len()
            )));
        }
        let bands = u16::from_le_bytes([rest[0], rest[1]]);
        let coeffs = u16::from_le_bytes([rest[2], rest[3]]);
        let n = usize::from(bands) * usize::from(coeffs);
        let body = &rest[4..];
        if body.len() != 4 * n {
            return Err(SignatureError::Truncated(format!(
                "{} value bytes for a {bands}×{coeffs} signature, need {}",
                body.len(),
                4 * n
            )));
        }
        let values = body
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        Signature::checked(bands, coeffs, values)
    }

    /// A signature from its parts, refusing an empty shape, a length that does not match it,
    /// and negative or non-finite magnitudes.
    fn checked(bands: u16, coeffs: u16, values: Vec<f32>) -> Result<Signature, SignatureError> {
        if bands == 0 || coeffs == 0 {
            return Err(SignatureError::Invalid(format!(
                "shape {bands}×{coeffs} is empty"
            )));
        }
        if values.len() != usize::from(bands) * usize::from(coeffs) {
            return Err(SignatureError::Invalid(format!(
                "{} values for a {bands}×{coeffs} signature",
                values.len()
            )));
        }
        if let Some((i, v)) = values
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
        {
            return Err(SignatureError::Invalid(format!(
                "value {i} is {v}, magnitudes are finite and non-negative"
            )));
        }
        Ok(Signature {
            bands,
            coeffs,
            values,
        })
    }
}

/// Number of source samples that fall in each of `bins` bins when `n` samples map by
/// `i * bins / n`; a bin may be empty only when `n < bins`, and then it counts as 1.
fn bin_counts(n: usize, bins: usize) -> Vec<usize> {
    let mut counts = vec![0usize; bins];
    for i in 0..n {
        counts[i * bins / n] += 1;
    }
    counts.iter().map(|&c| c.max(1)).collect()
}

/// Dis of §11 (thesis 4-35): the L1 distance between the magnitudes.
/// Signatures of different shapes cannot be compared and are infinitely far apart.
pub fn dis(a: &Signature, b: &Signature) -> f64 {
    if a.bands != b.bands || a.coeffs != b.coeffs {
        return f64::INFINITY;
    }
    a.values
        .iter()
        .zip(&b.values)
        .map(|(&x, &y)| (f64::from(x) - f64::from(y)).abs())
        .sum()
}

/// The thesis' relative similarity (4-36) of a query to each reference, given their Dis values:
/// 1000 for the best, 0 for the worst. For ranking only; all equal (or one) ⇒ 1000 each.
/// A non-finite Dis (incomparable signature) scores 0.
pub fn sim(dis_values: &[f64]) -> Vec<f64> {
    let finite = dis_values.iter().copied().filter(|d| d.is_finite());
    let min = finite.clone().fold(f64::INFINITY, f64::min);
    let max = finite.fold(f64::NEG_INFINITY, f64::max);
    dis_values
        .iter()
        .map(|&d| {
            if !d.is_finite() {
                0.0
            } else if max <= min {
                1000.0
            } else {
                1000.0 - 1000.0 * (d - min) / (max - min)
            }
        })
        .collect()
}

/// The bounded absolute similarity of §11: 1000·Σmin/Σmax ∈ [0, 1000] (weighted Jaccard).
/// Two all-zero signatures score 1000; signatures of different shapes score 0.
pub fn sim_abs(a: &Signature, b: &Signature) -> f64 {
    if a.bands != b.bands || a.coeffs != b.coeffs {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for (&x, &y) in a.values.iter().zip(&b.values) {
        let (x, y) = (f64::from(x), f64::from(y));
        lo += x.min(y);
        hi += x.max(y);
    }
    if hi == 0.0 { 1000.0 } else { 1000.0 * lo / hi }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    fn grey_image(rows: &[[u8; 8]]) -> RgbImage {
        RgbImage::from_fn(8, rows.len() as u32, |u, v| {
            let g = rows[v as usize][u as usize];
            Rgb([g, g, g])
        })
    }

    fn worked_cfg() -> SignatureConfig {
        SignatureConfig::new(2, 8, 4, false).unwrap()
    }

    const CURRENT: [[u8; 8]; 2] = [[1, 2, 3, 4, 4, 3, 2, 1], [0, 0, 4, 4, 0, 0, 4, 4]];

    #[test]
    fn worked_example_magnitudes() {
        let t = Signature::from_image(&grey_image(&CURRENT), &worked_cfg());
        let want = [20.0, 6.3086, 0.0, 0.4483, 16.0, 0.0, 11.3137, 0.0];
        for (got, want) in t.values().iter().zip(want) {
            assert!((f64::from(*got) - want).abs() < 1e-3, "{got} vs {want}");
        }
    }

    #[test]
    fn worked_example_dis_sim_abs_and_sim() {
        let cfg = worked_cfg();
        let t = Signature::from_image(&grey_image(&CURRENT), &cfg);
        let shifted = [[3, 4, 4, 3, 2, 1, 1, 2], [4, 4, 0, 0, 4, 4, 0, 0]];
        let a = Signature::from_image(&grey_image(&shifted), &cfg);
        let b = Signature::from_image(
            &grey_image(&[[4, 4, 4, 4, 0, 0, 0, 0], [0, 0, 4, 4, 0, 0, 4, 4]]),
            &cfg,
        );
        let c = Signature::from_image(&grey_image(&[[2; 8], [1; 8]]), &cfg);
        assert!(dis(&t, &a) < 1e-4);
        assert!((sim_abs(&t, &a) - 1000.0).abs() < 1e-3);
        let (db, dc) = (dis(&t, &b), dis(&t, &c));
        assert!((db - 12.0251).abs() < 1e-3, "{db}");
        assert!((sim_abs(&t, &b) - 806.3).abs() < 0.05);
        assert!((dc - 30.0707).abs() < 1e-3, "{dc}");
        assert!((sim_abs(&t, &c) - 443.9).abs() < 0.05);
        let s = sim(&[dis(&t, &a), db, dc]);
        assert!((s[0] - 1000.0).abs() < 1e-6);
        assert!((s[1] - 600.1).abs() < 0.05, "{}", s[1]);
        assert!(s[2].abs() < 1e-6);
    }

    #[test]
    fn relative_sim_is_1000_when_all_equal() {
        assert_eq!(sim(&[3.0]), vec![1000.0]);
        assert_eq!(sim(&[2.0, 2.0]), vec![1000.0, 1000.0]);
        assert_eq!(sim(&[f64::INFINITY, 1.0]), vec![0.0, 1000.0]);
    }

    #[test]
    fn normalised_signature_ignores_global_gain() {
        let cfg = SignatureConfig::default();
        let img = RgbImage::from_fn(640, 480, |u, v| {
            let g = ((u * 7 + v * 3) % 97 + 20) as u8;
            Rgb([g, g / 2 + 10, g])
        });
        let doubled = RgbImage::from_fn(640, 480, |u, v| {
            let p = img.get_pixel(u, v).0;
            Rgb([p[0] * 2, p[1] * 2, p[2] * 2])
        });
        let (a, b) = (
            Signature::from_image(&img, &cfg),
            Signature::from_image(&doubled, &cfg),
        );
        assert_eq!(a.values().len(), 256);
        assert!(dis(&a, &b) < 1e-4, "{}", dis(&a, &b));
        assert!(sim_abs(&a, &b) > 999.9);
    }

    #[test]
    fn black_and_empty_images_give_blank_signatures() {
        let cfg = SignatureConfig::default();
        assert!(Signature::from_image(&RgbImage::new(64, 48), &cfg).is_blank());
        assert!(Signature::from_image(&RgbImage::new(0, 0), &cfg).is_blank());
        let tiny = RgbImage::from_pixel(3, 2, Rgb([100, 100, 100]));
        let s = Signature::from_image(&tiny, &cfg);
        assert!(!s.is_blank());
        assert!(s.values().iter().all(|v| v.is_finite()));
    }

    #[test]
    fn different_shapes_are_incomparable() {
        let img = grey_image(&CURRENT);
        let a = Signature::from_image(&img, &worked_cfg());
        let b = Signature::from_image(&img, &SignatureConfig::new(2, 8, 3, false).unwrap());
        assert_eq!(dis(&a, &b), f64::INFINITY);
        assert_eq!(sim_abs(&a, &b), 0.0);
    }

    #[test]
    fn config_is_checked() {
        assert!(SignatureConfig::new(0, 8, 4, true).is_err());
        assert!(SignatureConfig::new(2, 8, 6, true).is_err());
        assert!(SignatureConfig::new(2, 8, 5, true).is_ok());
        let bad: Result<SignatureConfig, _> =
            serde_json::from_str(r#"{"bands":2,"columns":8,"coeffs":9,"normalise":true}"#);
        assert!(bad.is_err());
        let cfg = SignatureConfig::default();
        let back: SignatureConfig =
            serde_json::from_str(&serde_json::to_string(&cfg).unwrap()).unwrap();
        assert_eq!(back, cfg);
    }

    #[test]
    fn bytes_round_trip_and_refuse_bad_input() {
        let s = Signature::from_image(&grey_image(&CURRENT), &worked_cfg());
        let bytes = s.to_bytes();
        assert_eq!(bytes.len(), 5 + 4 * 8);
        assert_eq!(bytes[0], SIGNATURE_ENCODING_VERSION);
        assert_eq!(Signature::from_bytes(&bytes).unwrap(), s);
        for cut in 0..bytes.len() {
            assert!(Signature::from_bytes(&bytes[..cut]).is_err(), "cut {cut}");
        }
        let mut long = bytes.clone();
        long.push(0);
        assert!(Signature::from_bytes(&long).is_err());
        let mut wrong = bytes.clone();
        wrong[0] = 2;
        assert_eq!(
            Signature::from_bytes(&wrong),
            Err(SignatureError::Version {
                found: 2,
                expected: 1
            })
        );
        let mut neg = bytes.clone();
        neg[5..9].copy_from_slice(&(-1.0f32).to_le_bytes());
        assert!(matches!(
            Signature::from_bytes(&neg),
            Err(SignatureError::Invalid(_))
        ));
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<Signature>(&json).unwrap(), s);
        let short = r#"{"bands":2,"coeffs":4,"values":[1.0]}"#;
        assert!(serde_json::from_str::<Signature>(short).is_err());
    }
}
