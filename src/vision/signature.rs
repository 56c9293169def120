//! Fourier signatures for place recognition (ALGORITHMS.md §11, after Ishiguro & Tsuji 1996):
//! per horizontal band of the grey image (or of each colour channel), the magnitudes of the
//! first DFT coefficients, which do not change under a circular shift of the row (and, for the
//! default kind, the phase of each band against the others, which does not either); compared by
//! `dis`, `sim` and `sim_abs`.

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::sensors::RgbImage;

/// The version byte that starts every encoded signature (v1 had no kind byte and was grey).
pub const SIGNATURE_ENCODING_VERSION: u8 = 2;
/// The first encoding: version, bands, coeffs, values; always a [`SignatureKind::Grey`] signature.
const SIGNATURE_ENCODING_V1: u8 = 1;

/// Mean grey level (0..255) below which an image is too dark to have a signature.
const MIN_MEAN_GREY: f64 = 1e-3;
/// Grey levels added before the logarithm of a colour signature, so that a brightness offset
/// does not blow up the darkest pixels' logs (tried 1–32: the same recall in the simulator; 1
/// loses on a real TUM frame under §14.6's +10 %).
const LOG_OFFSET: f64 = 8.0;
/// Standard deviation (of log(8 + value)) below which a channel is flat and adds nothing.
const MIN_LOG_SIGMA: f64 = 1e-6;
/// Coefficients k = 1..=8 whose phase a [`SignatureKind::LogColourPhase`] signature keeps per
/// band, and the weight of that part in Dis. Chosen on the simulator's two-day recall, seeds
/// 1–3: 4, 8 and 16 coefficients, weights 0.2–2. 8 at 0.5 was as good as any; 16 at 0.3 gave
/// the same, and keeping the cosine part as well added nothing.
const PHASE_COEFFS: usize = 8;
const PHASE_WEIGHT: f64 = 0.5;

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

/// What a signature reads from the image before the DFT. Signatures of different kinds cannot
/// be compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SignatureKind {
    /// §11 as printed, without its normalisation: the grey level (mean of R, G, B).
    GreyRaw,
    /// §11: the grey level, magnitudes divided by `W'·ḡ` so that a global gain does not matter.
    Grey,
    /// Each colour channel apart: log(8 + value), standardised to zero mean and unit σ over the
    /// channel. A gain and an offset per channel (exposure, the light's colour, §14.6's
    /// brightness and contrast) then barely matter, and colour tells apart places alike in grey.
    LogColour,
    /// `LogColour`'s magnitudes, then for each band and k = 1..=8 the sine of its phase against
    /// the sum of all bands, times its magnitude and 0.5. A circular shift of the columns leaves
    /// it unchanged too, but it tells an image from its mirror, which the magnitudes cannot: a
    /// corridor seen from either end, a room's left wall from its right.
    LogColourPhase,
}

impl std::str::FromStr for SignatureKind {
    type Err = SignatureError;
    /// The kind by its name in JSON: `grey_raw`, `grey`, `log_colour` or `log_colour_phase`.
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        match name {
            "grey_raw" => Ok(SignatureKind::GreyRaw),
            "grey" => Ok(SignatureKind::Grey),
            "log_colour" => Ok(SignatureKind::LogColour),
            "log_colour_phase" => Ok(SignatureKind::LogColourPhase),
            _ => Err(SignatureError::Config(format!(
                "unknown signature kind {name:?} (grey_raw, grey, log_colour or log_colour_phase)"
            ))),
        }
    }
}

impl SignatureKind {
    /// The kind's code in the binary encoding.
    fn code(self) -> u8 {
        match self {
            SignatureKind::GreyRaw => 0,
            SignatureKind::Grey => 1,
            SignatureKind::LogColour => 2,
            SignatureKind::LogColourPhase => 3,
        }
    }

    /// The kind an encoding's code byte names.
    fn from_code(code: u8) -> Result<Self, SignatureError> {
        match code {
            0 => Ok(SignatureKind::GreyRaw),
            1 => Ok(SignatureKind::Grey),
            2 => Ok(SignatureKind::LogColour),
            3 => Ok(SignatureKind::LogColourPhase),
            c => Err(SignatureError::Invalid(format!(
                "unknown signature kind {c}"
            ))),
        }
    }

    /// How many image channels the signature has a set of bands for.
    fn channels(self) -> usize {
        match self {
            SignatureKind::GreyRaw | SignatureKind::Grey => 1,
            SignatureKind::LogColour | SignatureKind::LogColourPhase => 3,
        }
    }

    /// How many phase values a signature of this kind keeps per band, given its `coeffs`.
    fn phase_coeffs(self, coeffs: u16) -> usize {
        match self {
            SignatureKind::LogColourPhase => {
                PHASE_COEFFS.min(usize::from(coeffs).saturating_sub(1))
            }
            _ => 0,
        }
    }

    /// How many values a signature of this kind and shape has (magnitudes and phases).
    fn value_count(self, bands: u16, coeffs: u16) -> usize {
        usize::from(bands) * (usize::from(coeffs) + self.phase_coeffs(coeffs))
    }

    /// Whether this kind's magnitudes are `LogColour`'s.
    fn is_log_colour(self) -> bool {
        matches!(
            self,
            SignatureKind::LogColour | SignatureKind::LogColourPhase
        )
    }
}

/// Shape of a signature: `bands` horizontal bands (per channel), rows resampled to `columns`
/// samples, and the first `coeffs` DFT magnitudes kept per band (`coeffs ≤ columns/2 + 1`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "RawSignatureConfig", into = "RawSignatureConfig")]
pub struct SignatureConfig {
    bands: u16,
    columns: u16,
    coeffs: u16,
    kind: SignatureKind,
}

#[derive(Serialize, Deserialize)]
struct RawSignatureConfig {
    bands: u16,
    columns: u16,
    coeffs: u16,
    kind: SignatureKind,
}

impl TryFrom<RawSignatureConfig> for SignatureConfig {
    type Error = SignatureError;
    fn try_from(r: RawSignatureConfig) -> Result<Self, Self::Error> {
        SignatureConfig::new(r.bands, r.columns, r.coeffs, r.kind)
    }
}

impl From<SignatureConfig> for RawSignatureConfig {
    fn from(c: SignatureConfig) -> Self {
        RawSignatureConfig {
            bands: c.bands,
            columns: c.columns,
            coeffs: c.coeffs,
            kind: c.kind,
        }
    }
}

impl Default for SignatureConfig {
    /// l = 16 bands, W' = 128 columns, m = 16 coefficients (§11), per colour channel in log,
    /// with the bands' phases.
    fn default() -> Self {
        Self {
            bands: 16,
            columns: 128,
            coeffs: 16,
            kind: SignatureKind::LogColourPhase,
        }
    }
}

impl SignatureConfig {
    /// A checked configuration.
    pub fn new(
        bands: u16,
        columns: u16,
        coeffs: u16,
        kind: SignatureKind,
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
        if usize::from(bands) * kind.channels() > usize::from(u16::MAX) {
            return Err(SignatureError::Config(format!(
                "{bands} bands per channel is too many"
            )));
        }
        Ok(Self {
            bands,
            columns,
            coeffs,
            kind,
        })
    }

    /// The default shape (§11) with signatures of `kind`.
    pub fn of_kind(kind: SignatureKind) -> Self {
        Self {
            kind,
            ..Self::default()
        }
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
    pub fn kind(&self) -> SignatureKind {
        self.kind
    }
}

/// A Fourier signature: `bands × coeffs` non-negative magnitudes, band-major (a colour
/// signature's bands are the red, then the green, then the blue channel's). All zeros means
/// "no signature" (a black, flat or empty image).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawSignature")]
pub struct Signature {
    kind: SignatureKind,
    bands: u16,
    coeffs: u16,
    values: Vec<f32>,
}

#[derive(Deserialize)]
struct RawSignature {
    kind: SignatureKind,
    bands: u16,
    coeffs: u16,
    values: Vec<f32>,
}

impl TryFrom<RawSignature> for Signature {
    type Error = SignatureError;
    fn try_from(r: RawSignature) -> Result<Self, Self::Error> {
        Signature::checked(r.kind, r.bands, r.coeffs, r.values)
    }
}

impl Signature {
    /// The signature of an image per `cfg`: its grey level or its colour channels (§11).
    pub fn from_image(img: &RgbImage, cfg: &SignatureConfig) -> Signature {
        let bands = usize::from(cfg.bands);
        let cols = usize::from(cfg.columns);
        let rows = bands * cfg.kind.channels();
        let m = usize::from(cfg.coeffs);
        let phases = cfg.kind.phase_coeffs(cfg.coeffs);
        let blank = Signature {
            kind: cfg.kind,
            bands: rows as u16,
            coeffs: cfg.coeffs,
            values: vec![0.0; cfg.kind.value_count(rows as u16, cfg.coeffs)],
        };
        let Some(sums) = band_sums(img, bands, cols) else {
            return blank;
        };
        let Some(signals) = signals(&sums, cfg) else {
            return blank;
        };
        let fft = FftPlanner::<f64>::new().plan_fft_forward(cols);
        let mut spectra: Vec<Complex<f64>> = signals
            .iter()
            .flatten()
            .map(|&g| Complex::new(g, 0.0))
            .collect();
        fft.process(&mut spectra);
        let mut values = Vec::with_capacity(blank.values.len());
        for band in spectra.chunks_exact(cols) {
            values.extend(band[..m].iter().map(|c| c.norm() as f32));
        }
        values.extend(phase_part(&spectra, cols, phases));
        Signature {
            kind: cfg.kind,
            bands: rows as u16,
            coeffs: cfg.coeffs,
            values,
        }
    }

    pub fn kind(&self) -> SignatureKind {
        self.kind
    }
    pub fn bands(&self) -> u16 {
        self.bands
    }
    pub fn coeffs(&self) -> u16 {
        self.coeffs
    }
    /// The magnitudes, band-major (`values()[band * coeffs + k]`), then for
    /// [`SignatureKind::LogColourPhase`] the phase part (`[bands * coeffs + band * p + k - 1]`,
    /// p = min(8, coeffs − 1)).
    pub fn values(&self) -> &[f32] {
        &self.values
    }
    /// The magnitudes alone.
    pub fn magnitudes(&self) -> &[f32] {
        &self.values[..usize::from(self.bands) * usize::from(self.coeffs)]
    }
    /// Whether `dis` and `sim_abs` can compare the two: the same shape, and the same kind or
    /// `LogColour` with `LogColourPhase` (whose magnitudes are the same), on their magnitudes.
    pub fn comparable(&self, other: &Signature) -> bool {
        (self.kind == other.kind || (self.kind.is_log_colour() && other.kind.is_log_colour()))
            && self.bands == other.bands
            && self.coeffs == other.coeffs
    }
    /// True for the "no signature" of a black, flat or empty image.
    pub fn is_blank(&self) -> bool {
        self.values.iter().all(|&v| v == 0.0)
    }

    /// Encodes as: version byte, kind byte, bands (u16 LE), coeffs (u16 LE), then the values
    /// (bands·coeffs magnitudes and the kind's phase part) as f32 LE.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(6 + 4 * self.values.len());
        out.push(SIGNATURE_ENCODING_VERSION);
        out.push(self.kind.code());
        out.extend_from_slice(&self.bands.to_le_bytes());
        out.extend_from_slice(&self.coeffs.to_le_bytes());
        for v in &self.values {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Decodes `to_bytes` output (or a v1 encoding, which was always grey); refuses a wrong
    /// version or kind, truncated or trailing bytes, and negative or non-finite magnitudes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Signature, SignatureError> {
        let (&version, rest) = bytes
            .split_first()
            .ok_or_else(|| SignatureError::Truncated("empty input".into()))?;
        let (kind, rest) = match version {
            SIGNATURE_ENCODING_V1 => (SignatureKind::Grey, rest),
            SIGNATURE_ENCODING_VERSION => {
                let (&code, rest) = rest
                    .split_first()
                    .ok_or_else(|| SignatureError::Truncated("no kind byte".into()))?;
                (SignatureKind::from_code(code)?, rest)
            }
            found => {
                return Err(SignatureError::Version {
                    found,
                    expected: SIGNATURE_ENCODING_VERSION,
                });
            }
        };
        if rest.len() < 4 {
            return Err(SignatureError::Truncated(format!(
                "{} header bytes, need 4",
                rest.len()
            )));
        }
        let bands = u16::from_le_bytes([rest[0], rest[1]]);
        let coeffs = u16::from_le_bytes([rest[2], rest[3]]);
        let n = kind.value_count(bands, coeffs);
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
        Signature::checked(kind, bands, coeffs, values)
    }

    /// A signature from its parts, refusing an empty shape, a length that does not match it,
    /// non-finite values and negative magnitudes.
    fn checked(
        kind: SignatureKind,
        bands: u16,
        coeffs: u16,
        values: Vec<f32>,
    ) -> Result<Signature, SignatureError> {
        if bands == 0 || coeffs == 0 {
            return Err(SignatureError::Invalid(format!(
                "shape {bands}×{coeffs} is empty"
            )));
        }
        let magnitudes = usize::from(bands) * usize::from(coeffs);
        if values.len() != kind.value_count(bands, coeffs) {
            return Err(SignatureError::Invalid(format!(
                "{} values for a {bands}×{coeffs} signature",
                values.len()
            )));
        }
        if let Some((i, v)) = values
            .iter()
            .enumerate()
            .find(|(i, v)| !v.is_finite() || (*i < magnitudes && **v < 0.0))
        {
            return Err(SignatureError::Invalid(format!(
                "value {i} is {v}: values are finite, and magnitudes non-negative"
            )));
        }
        Ok(Signature {
            kind,
            bands,
            coeffs,
            values,
        })
    }
}

/// For each band of `spectra` (band-major, `cols` bins each) and k = 1..=`phases`, the part of
/// X_k orthogonal to the sum of all bands' X_k: |X_k|·sin(φ_k − φ_sum), weighted. A circular
/// shift adds the same k·δ to every phase, so it cancels; a mirror flips every sign.
fn phase_part(spectra: &[Complex<f64>], cols: usize, phases: usize) -> Vec<f32> {
    let bands: Vec<&[Complex<f64>]> = spectra.chunks_exact(cols).collect();
    let mut out = vec![0.0f32; bands.len() * phases];
    for k in 1..=phases {
        let sum: Complex<f64> = bands.iter().map(|b| b[k]).sum();
        let norm = sum.norm();
        if norm < 1e-12 {
            continue;
        }
        let unit = sum.conj() / norm;
        for (i, b) in bands.iter().enumerate() {
            out[i * phases + k - 1] = (PHASE_WEIGHT * (b[k] * unit).im) as f32;
        }
    }
    out
}

/// The signals the DFT reads, one `bands × columns` array per channel of the kind (`None`: too
/// dark for a grey signature).
fn signals(sums: &[[f64; 3]], cfg: &SignatureConfig) -> Option<Vec<Vec<f64>>> {
    let cols = usize::from(cfg.columns);
    match cfg.kind {
        SignatureKind::GreyRaw | SignatureKind::Grey => {
            let grey: Vec<f64> = sums.iter().map(|s| (s[0] + s[1] + s[2]) / 3.0).collect();
            let mean = grey.iter().sum::<f64>() / grey.len() as f64;
            if mean < MIN_MEAN_GREY {
                None
            } else if cfg.kind == SignatureKind::Grey {
                let scale = 1.0 / (cols as f64 * mean);
                Some(vec![grey.iter().map(|g| g * scale).collect()])
            } else {
                Some(vec![grey])
            }
        }
        SignatureKind::LogColour | SignatureKind::LogColourPhase => Some(
            (0..3)
                .map(|c| {
                    let logs: Vec<f64> = sums.iter().map(|s| (s[c] + LOG_OFFSET).ln()).collect();
                    standardised(&logs, cols as f64)
                })
                .collect(),
        ),
    }
}

/// Mean R, G and B per (band, column bin), band-major; `None` for an empty image. Integer sums,
/// so the result does not depend on the order of the pixels.
fn band_sums(img: &RgbImage, bands: usize, cols: usize) -> Option<Vec<[f64; 3]>> {
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w == 0 || h == 0 {
        return None;
    }
    let col_bin: Vec<usize> = (0..w).map(|u| u * cols / w).collect();
    let col_count = bin_counts(w, cols);
    let row_count = bin_counts(h, bands);
    let raw = img.as_raw();
    let mut sums = vec![[0u64; 3]; bands * cols];
    for v in 0..h {
        let band = v * bands / h;
        let acc = &mut sums[band * cols..(band + 1) * cols];
        let row = &raw[v * w * 3..(v + 1) * w * 3];
        for (px, &bin) in row.chunks_exact(3).zip(&col_bin) {
            for c in 0..3 {
                acc[bin][c] += u64::from(px[c]);
            }
        }
    }
    Some(
        sums.iter()
            .enumerate()
            .map(|(i, s)| {
                let n = (row_count[i / cols] * col_count[i % cols]) as f64;
                s.map(|v| v as f64 / n)
            })
            .collect(),
    )
}

/// `x` shifted to zero mean and scaled to a population σ of `1/per`; all zeros when it is flat
/// (a channel without contrast says nothing about the place).
fn standardised(x: &[f64], per: f64) -> Vec<f64> {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let sigma = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    if sigma < MIN_LOG_SIGMA {
        return vec![0.0; x.len()];
    }
    x.iter().map(|v| (v - mean) / (sigma * per)).collect()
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

/// Dis of §11 (thesis 4-35): the L1 distance between the magnitudes, and between the phase
/// parts when both have one. Signatures that are not `comparable` are infinitely far apart.
pub fn dis(a: &Signature, b: &Signature) -> f64 {
    if !a.comparable(b) {
        return f64::INFINITY;
    }
    let (x, y) = if a.kind == b.kind {
        (a.values(), b.values())
    } else {
        (a.magnitudes(), b.magnitudes())
    };
    x.iter()
        .zip(y)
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

/// The bounded absolute similarity of §11 on the magnitudes: 1000·Σmin/Σmax ∈ [0, 1000]
/// (weighted Jaccard). Two all-zero signatures score 1000; ones not `comparable` score 0.
pub fn sim_abs(a: &Signature, b: &Signature) -> f64 {
    if !a.comparable(b) {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for (&x, &y) in a.magnitudes().iter().zip(b.magnitudes()) {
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
        SignatureConfig::new(2, 8, 4, SignatureKind::GreyRaw).unwrap()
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
    fn normalised_grey_signature_ignores_global_gain() {
        let cfg = SignatureConfig::of_kind(SignatureKind::Grey);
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

    /// A textured colour image with structure along rows and columns.
    fn textured(w: u32, h: u32) -> RgbImage {
        RgbImage::from_fn(w, h, |u, v| {
            let g = ((u * 7 + v * 3) % 97 + 40) as u8;
            Rgb([
                g,
                (u / 9 % 5 * 30 + 30) as u8,
                ((v / 11) % 4 * 40 + 20) as u8,
            ])
        })
    }

    /// §14.6's "+x %" change: brightness 2.55·x, contrast 1 + x/100, about mid-grey.
    fn brighter(img: &RgbImage, pct: f64) -> RgbImage {
        let mut out = img.clone();
        for v in out.iter_mut() {
            let g = (1.0 + pct / 100.0) * (f64::from(*v) - 128.0) + 128.0 + 2.55 * pct;
            *v = g.round().clamp(0.0, 255.0) as u8;
        }
        out
    }

    #[test]
    fn log_colour_signature_shrugs_off_brightness_and_contrast_that_move_the_grey_one() {
        let img = textured(320, 240);
        let noisy = brighter(&img, 10.0);
        let colour = SignatureConfig::default();
        let grey = SignatureConfig::of_kind(SignatureKind::Grey);
        let sim_of = |cfg: &SignatureConfig| {
            sim_abs(
                &Signature::from_image(&img, cfg),
                &Signature::from_image(&noisy, cfg),
            )
        };
        let (c, g) = (sim_of(&colour), sim_of(&grey));
        assert!(c > 980.0, "colour {c} grey {g}");
        assert!(g < c - 10.0, "grey {g} vs colour {c}");
        let gained = RgbImage::from_fn(320, 240, |u, v| {
            let p = img.get_pixel(u, v).0;
            Rgb([p[0], p[1] / 2, p[2]])
        });
        let s = sim_abs(
            &Signature::from_image(&img, &colour),
            &Signature::from_image(&gained, &colour),
        );
        assert!(s > 980.0, "halved green: {s}");
    }

    #[test]
    fn colour_tells_apart_places_that_are_alike_in_grey() {
        // Red/green stripes against green/blue ones: the same grey (100) everywhere.
        let stripes = |a: [u8; 3], b: [u8; 3]| {
            RgbImage::from_fn(64, 48, move |u, _| Rgb(if u % 16 < 8 { a } else { b }))
        };
        let red_green = stripes([200, 50, 50], [50, 200, 50]);
        let green_blue = stripes([50, 200, 50], [50, 50, 200]);
        let grey = SignatureConfig::new(4, 32, 8, SignatureKind::Grey).unwrap();
        let colour = SignatureConfig::new(4, 32, 8, SignatureKind::LogColour).unwrap();
        let d = |cfg: &SignatureConfig| {
            dis(
                &Signature::from_image(&red_green, cfg),
                &Signature::from_image(&green_blue, cfg),
            )
        };
        assert!(d(&grey) < 1e-9, "{}", d(&grey));
        assert!(d(&colour) > 0.5, "{}", d(&colour));
        let s = Signature::from_image(&red_green, &colour);
        assert_eq!(
            (s.kind(), s.bands(), s.values().len()),
            (SignatureKind::LogColour, 12, 96)
        );
    }

    #[test]
    fn black_and_empty_images_give_blank_signatures() {
        for kind in [SignatureKind::Grey, SignatureKind::LogColour] {
            let cfg = SignatureConfig::of_kind(kind);
            assert!(Signature::from_image(&RgbImage::new(64, 48), &cfg).is_blank());
            assert!(Signature::from_image(&RgbImage::new(0, 0), &cfg).is_blank());
            let tiny = RgbImage::from_fn(3, 2, |u, v| Rgb([100 + u as u8, 90, 80 + v as u8]));
            let s = Signature::from_image(&tiny, &cfg);
            assert!(!s.is_blank(), "{kind:?}");
            assert!(s.values().iter().all(|v| v.is_finite()));
        }
        // A uniform image has no contrast in any channel: nothing to recognise it by.
        let flat = RgbImage::from_pixel(320, 240, Rgb([100, 100, 100]));
        assert!(Signature::from_image(&flat, &SignatureConfig::default()).is_blank());
    }

    #[test]
    fn kinds_parse_from_their_json_names() {
        for kind in [
            SignatureKind::GreyRaw,
            SignatureKind::Grey,
            SignatureKind::LogColour,
            SignatureKind::LogColourPhase,
        ] {
            let name = serde_json::to_value(kind).unwrap();
            assert_eq!(name.as_str().unwrap().parse::<SignatureKind>(), Ok(kind));
        }
        assert!(matches!(
            "sepia".parse::<SignatureKind>(),
            Err(SignatureError::Config(m)) if m.contains("sepia")
        ));
        assert_eq!(
            SignatureConfig::of_kind(SignatureKind::LogColourPhase),
            SignatureConfig::default()
        );
    }

    #[test]
    fn worked_example_phase_part() {
        // Two bands of 4 bins; at k = 1 they are 1 and i, their sum 1 + i (phase 45°): each
        // band's phase is 45° off the sum's, on either side; at k = 2 the sum is 0.
        let c = |re, im| Complex::new(re, im);
        let z = c(0.0, 0.0);
        let spectra = [
            z,
            c(1.0, 0.0),
            c(2.0, 0.0),
            z,
            z,
            c(0.0, 1.0),
            c(-2.0, 0.0),
            z,
        ];
        let got = phase_part(&spectra, 4, 2);
        let half_sqrt2 = 0.5 * std::f32::consts::FRAC_1_SQRT_2;
        let want = [-half_sqrt2, 0.0, half_sqrt2, 0.0];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-6, "{got:?} vs {want:?}");
        }
    }

    fn mirrored(img: &RgbImage) -> RgbImage {
        RgbImage::from_fn(img.width(), img.height(), |u, v| {
            *img.get_pixel(img.width() - 1 - u, v)
        })
    }

    fn shifted(img: &RgbImage, by: u32) -> RgbImage {
        RgbImage::from_fn(img.width(), img.height(), |u, v| {
            *img.get_pixel((u + by) % img.width(), v)
        })
    }

    #[test]
    fn the_phase_part_ignores_a_circular_shift_and_tells_a_mirror_apart() {
        // 128 px wide: one pixel per column bin, so shifts and mirrors are exact.
        let img = RgbImage::from_fn(128, 48, |u, v| {
            Rgb([
                (20 + (u * u / 70 + v) % 200) as u8,
                (30 + u / 4 + v) as u8,
                (if u < 40 { 200 } else { 60 + v }) as u8,
            ])
        });
        let cfg = SignatureConfig::default();
        let a = Signature::from_image(&img, &cfg);
        assert_eq!(a.values().len(), 48 * (16 + 8));
        // With only 4 coefficients the phases stop at k = 3.
        let few = SignatureConfig::new(2, 8, 4, SignatureKind::LogColourPhase).unwrap();
        let small = Signature::from_image(&img, &few);
        assert_eq!(small.values().len(), 6 * (4 + 3));
        assert_eq!(Signature::from_bytes(&small.to_bytes()).unwrap(), small);
        let close = |x: &[f32], y: &[f32]| x.iter().zip(y).all(|(p, q)| (p - q).abs() < 1e-4);
        let s = Signature::from_image(&shifted(&img, 37), &cfg);
        assert!(close(a.values(), s.values()));
        let m = Signature::from_image(&mirrored(&img), &cfg);
        assert!(close(a.magnitudes(), m.magnitudes()));
        let flipped: Vec<f32> = m.values()[48 * 16..].iter().map(|v| -v).collect();
        assert!(close(&a.values()[48 * 16..], &flipped));
        assert!(dis(&a, &m) > 1.0, "mirror at Dis {}", dis(&a, &m));
        let colour = SignatureConfig::of_kind(SignatureKind::LogColour);
        let (ac, mc) = (
            Signature::from_image(&img, &colour),
            Signature::from_image(&mirrored(&img), &colour),
        );
        assert!(dis(&ac, &mc) < 1e-3);
    }

    #[test]
    fn log_colour_and_its_phase_kind_compare_on_their_magnitudes() {
        let img = textured(64, 48);
        let phase = Signature::from_image(&img, &SignatureConfig::default());
        let plain =
            Signature::from_image(&img, &SignatureConfig::of_kind(SignatureKind::LogColour));
        assert_eq!(phase.magnitudes(), plain.values());
        assert_eq!(dis(&phase, &plain), 0.0);
        assert_eq!(sim_abs(&phase, &plain), 1000.0);
        let other =
            Signature::from_image(&shifted(&mirrored(&img), 5), &SignatureConfig::default());
        assert!(dis(&phase, &other) > dis(&plain, &other));
        assert_eq!(sim_abs(&phase, &other), sim_abs(&plain, &other));
        let grey = Signature::from_image(&img, &SignatureConfig::of_kind(SignatureKind::Grey));
        assert_eq!(dis(&phase, &grey), f64::INFINITY);
    }

    #[test]
    fn kinds_are_incomparable() {
        let img = textured(64, 48);
        let a = Signature::from_image(
            &img,
            &SignatureConfig::new(2, 8, 4, SignatureKind::Grey).unwrap(),
        );
        let b = Signature::from_image(&img, &worked_cfg());
        assert_eq!(a.values().len(), b.values().len());
        assert_eq!(dis(&a, &b), f64::INFINITY);
        assert_eq!(sim_abs(&a, &b), 0.0);
    }

    #[test]
    fn different_shapes_are_incomparable() {
        let img = grey_image(&CURRENT);
        let a = Signature::from_image(&img, &worked_cfg());
        let b = Signature::from_image(
            &img,
            &SignatureConfig::new(2, 8, 3, SignatureKind::GreyRaw).unwrap(),
        );
        assert_eq!(dis(&a, &b), f64::INFINITY);
        assert_eq!(sim_abs(&a, &b), 0.0);
    }

    #[test]
    fn config_is_checked() {
        assert!(SignatureConfig::new(0, 8, 4, SignatureKind::Grey).is_err());
        assert!(SignatureConfig::new(2, 8, 6, SignatureKind::Grey).is_err());
        assert!(SignatureConfig::new(2, 8, 5, SignatureKind::Grey).is_ok());
        let bad: Result<SignatureConfig, _> =
            serde_json::from_str(r#"{"bands":2,"columns":8,"coeffs":9,"kind":"grey"}"#);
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
        assert_eq!(bytes.len(), 6 + 4 * 8);
        assert_eq!(bytes[0], SIGNATURE_ENCODING_VERSION);
        assert_eq!(Signature::from_bytes(&bytes).unwrap(), s);
        let colour = Signature::from_image(&textured(64, 48), &SignatureConfig::default());
        let colour_bytes = colour.to_bytes();
        assert_eq!(colour_bytes.len(), 6 + 4 * 48 * (16 + 8));
        assert_eq!(Signature::from_bytes(&colour_bytes).unwrap(), colour);
        assert!(colour.values()[48 * 16..].iter().any(|&v| v < 0.0));
        assert!(Signature::from_bytes(&colour_bytes[..colour_bytes.len() - 4]).is_err());
        let mut neg_magnitude = colour_bytes.clone();
        neg_magnitude[6..10].copy_from_slice(&(-1.0f32).to_le_bytes());
        assert!(Signature::from_bytes(&neg_magnitude).is_err());
        // v1 had no kind byte and was always the normalised grey signature.
        let mut v1 = vec![1u8];
        v1.extend_from_slice(&bytes[2..]);
        let old = Signature::from_bytes(&v1).unwrap();
        assert_eq!(
            (old.kind(), old.values()),
            (SignatureKind::Grey, s.values())
        );
        let mut unknown = bytes.clone();
        unknown[1] = 9;
        assert!(matches!(
            Signature::from_bytes(&unknown),
            Err(SignatureError::Invalid(_))
        ));
        for cut in 0..bytes.len() {
            assert!(Signature::from_bytes(&bytes[..cut]).is_err(), "cut {cut}");
        }
        let mut long = bytes.clone();
        long.push(0);
        assert!(Signature::from_bytes(&long).is_err());
        let mut wrong = bytes.clone();
        wrong[0] = 3;
        assert_eq!(
            Signature::from_bytes(&wrong),
            Err(SignatureError::Version {
                found: 3,
                expected: 2
            })
        );
        let mut neg = bytes.clone();
        neg[6..10].copy_from_slice(&(-1.0f32).to_le_bytes());
        assert!(matches!(
            Signature::from_bytes(&neg),
            Err(SignatureError::Invalid(_))
        ));
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<Signature>(&json).unwrap(), s);
        let short = r#"{"kind":"grey_raw","bands":2,"coeffs":4,"values":[1.0]}"#;
        assert!(serde_json::from_str::<Signature>(short).is_err());
    }
}
