//! Sensor noise and photometric degradation: Gaussian samples, Kinect-like depth noise and
//! dropouts, cheap per-pixel image noise, and the brightness/contrast change of ALGORITHMS §14.6.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A standard normal sample (Box–Muller).
pub fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A 64-bit mix (SplitMix64's finaliser): a fast, deterministic hash for per-pixel noise.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Where the depth sensor gives readings (Kinect-like).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthNoise {
    /// σ = `sigma_coeff`·z² metres (Khoshelham & Elberink 2012: 1.5·10⁻³).
    pub sigma_coeff: f64,
    pub min_m: f64,
    pub max_m: f64,
    /// Beyond this incidence angle (from the surface normal) there is never a reading.
    pub grazing_max_rad: f64,
    /// From this angle on, readings drop out with a probability rising linearly to 1.
    pub grazing_start_rad: f64,
}

impl Default for DepthNoise {
    fn default() -> Self {
        Self {
            sigma_coeff: 1.5e-3,
            min_m: 0.45,
            max_m: 8.0,
            grazing_max_rad: 82f64.to_radians(),
            grazing_start_rad: 72f64.to_radians(),
        }
    }
}

impl DepthNoise {
    /// The reading for a true depth `z_m` seen at incidence cosine `cos_incidence`
    /// (`None` = dropout).
    pub fn apply(&self, z_m: f64, cos_incidence: f64, rng: &mut ChaCha8Rng) -> Option<f64> {
        if !(self.min_m..=self.max_m).contains(&z_m) {
            return None;
        }
        let angle = cos_incidence.clamp(0.0, 1.0).acos();
        if angle >= self.grazing_max_rad {
            return None;
        }
        if angle > self.grazing_start_rad {
            let p =
                (angle - self.grazing_start_rad) / (self.grazing_max_rad - self.grazing_start_rad);
            if rng.random::<f64>() < p {
                return None;
            }
        }
        Some(z_m + self.sigma_coeff * z_m * z_m * gaussian(rng))
    }
}

/// Metres to raw depth units (0 = no reading; beyond the 16-bit range is no reading too).
pub fn depth_to_raw(z_m: Option<f64>, depth_scale: f64) -> u16 {
    match z_m {
        Some(z) if z > 0.0 => {
            let raw = (z * depth_scale).round();
            if raw >= 1.0 && raw <= f64::from(u16::MAX) {
                raw as u16
            } else {
                0
            }
        }
        _ => 0,
    }
}

/// Brightness `b` and contrast `c` of ALGORITHMS §14.6: G = clamp(c·(F − 128) + 128 + b).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Photometric {
    pub brightness: f64,
    pub contrast: f64,
}

impl Photometric {
    /// The "+x % noise" level: b = +2.55·x, c = 1 + x/100.
    pub fn from_noise_pct(pct: f64) -> Self {
        Self {
            brightness: 2.55 * pct,
            contrast: 1.0 + pct / 100.0,
        }
    }

    /// Whether this changes nothing.
    pub fn is_identity(&self) -> bool {
        self.brightness == 0.0 && self.contrast == 1.0
    }

    /// Applies the change to one 8-bit value.
    pub fn apply(&self, f: u8) -> u8 {
        let g = self.contrast * (f64::from(f) - 128.0) + 128.0 + self.brightness;
        g.round().clamp(0.0, 255.0) as u8
    }

    /// Applies the change to every byte of an image in place.
    pub fn apply_all(&self, data: &mut [u8]) {
        if self.is_identity() {
            return;
        }
        let lut: Vec<u8> = (0..=255u8).map(|v| self.apply(v)).collect();
        for v in data {
            *v = lut[usize::from(*v)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn photometric_follows_the_spec_formula() {
        let p = Photometric::from_noise_pct(10.0);
        assert!((p.brightness - 25.5).abs() < 1e-9 && (p.contrast - 1.1).abs() < 1e-12);
        assert_eq!(p.apply(130), 156); // 1.1·2 + 128 + 25.5 = 155.7
        assert_eq!(p.apply(0), 13); // 1.1·(−128) + 153.5 = 12.7
        assert_eq!(p.apply(240), 255);
        assert_eq!(p.apply(100), 123); // 1.1·(−28) + 153.5 = 122.7
        assert!(Photometric::from_noise_pct(0.0).is_identity());
    }

    #[test]
    fn depth_noise_grows_quadratically_and_drops_out() {
        let n = DepthNoise::default();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let spread = |z: f64, rng: &mut ChaCha8Rng| {
            let v: Vec<f64> = (0..4000).filter_map(|_| n.apply(z, 1.0, rng)).collect();
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        };
        let s1 = spread(1.0, &mut rng);
        let s4 = spread(4.0, &mut rng);
        assert!((s1 - 1.5e-3).abs() < 2e-4, "{s1}");
        assert!((s4 / s1 - 16.0).abs() < 1.5, "{}", s4 / s1);
        assert_eq!(n.apply(9.0, 1.0, &mut rng), None);
        assert_eq!(n.apply(2.0, 0.05, &mut rng), None);
        assert_eq!(depth_to_raw(Some(2.0), 5000.0), 10000);
        assert_eq!(depth_to_raw(Some(20.0), 5000.0), 0);
    }
}
