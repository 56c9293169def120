//! Where a lamp's mirror image on a surface is too faint to matter: for each material, the
//! cosine between normal and half vector below which even the brightest lamp's specular term
//! stays under [`FAINT`] (a fortieth of a grey level), so the term can be skipped.

use super::lighting::LAMP_SPECULAR;
use super::scene::LampR;
use super::texture::MaterialR;

/// Specular terms below this (0–1 scale, 0.0255 grey levels) are left out. The sum of the
/// skipped terms of a pixel stays well under a grey level, so a pixel's colour moves by at
/// most one level where the rounding falls that way, and the highlight mask (a threshold of
/// 51 levels) only where the term lies within that sum of the threshold.
pub const FAINT: f64 = 1e-4;

/// Per material, the squared cosine cut-off (0 where nothing may be skipped), and the cosine
/// of twice the cut-off angle for [`Glints::surely_faint`].
#[derive(Debug, Clone, Default)]
pub struct Glints {
    cos2: Vec<f64>,
    twice: Vec<f64>,
}

/// Taken off the cosine of twice the cut-off angle, so that rounding never makes
/// [`Glints::surely_faint`] skip a term [`Glints::faint`] would keep.
const TWICE_MARGIN: f64 = 1e-9;

impl Glints {
    /// The cut-offs for `materials` lit by `lamps`.
    pub fn new(materials: &[MaterialR], lamps: &[LampR]) -> Self {
        let brightest = lamps.iter().map(|l| l.intensity).fold(0.0, f64::max);
        let cos2 = materials
            .iter()
            .map(|m| {
                let peak = f64::from(m.specular) * LAMP_SPECULAR * brightest;
                let shininess = f64::from(m.shininess);
                if peak <= FAINT {
                    1.0
                } else if shininess <= 0.0 {
                    0.0
                } else {
                    (FAINT / peak).powf(1.0 / shininess).powi(2)
                }
            })
            .collect::<Vec<f64>>();
        // cos 2θ = 2cos²θ − 1; where everything is faint, any direction is; where nothing may
        // be skipped, none is.
        let twice = cos2
            .iter()
            .map(|&c2| {
                if c2 >= 1.0 {
                    f64::INFINITY
                } else if c2 <= 0.0 {
                    f64::NEG_INFINITY
                } else {
                    2.0 * c2 - 1.0 - TWICE_MARGIN
                }
            })
            .collect();
        Self { cos2, twice }
    }

    /// Whether a lamp's term is negligible for material `mat` at a point that sees the lamp
    /// at offset `d`, where `r` is the unit view direction (towards the camera) mirrored about
    /// the normal: without a square root. The half vector's angle to the normal is at least
    /// half the angle α between `r` and the lamp (Cauchy–Schwarz on their horizontal parts in
    /// the normal's frame), so the term is faint where α is over twice the cut-off angle.
    #[inline]
    pub fn surely_faint(&self, mat: u32, r: [f64; 3], d: [f64; 3]) -> bool {
        surely_faint(self.twice_cutoff(mat), r, d)
    }

    /// The cosine of twice material `mat`'s cut-off angle, less a margin, for
    /// [`surely_faint`] (−∞ where nothing may be skipped).
    #[inline]
    pub fn twice_cutoff(&self, mat: u32) -> f64 {
        self.twice
            .get(mat as usize)
            .copied()
            .unwrap_or(f64::NEG_INFINITY)
    }

    /// Whether a lamp's term is negligible for material `mat` where the normal `n` and the
    /// (unnormalised) half vector `h` meet.
    #[inline]
    pub fn faint(&self, mat: u32, n: [f64; 3], h: [f64; 3]) -> bool {
        let nh = n[0] * h[0] + n[1] * h[1] + n[2] * h[2];
        let hh = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
        nh <= 0.0 || nh * nh < self.cos2.get(mat as usize).copied().unwrap_or(0.0) * hh
    }
}

/// [`Glints::surely_faint`] with the material's [`Glints::twice_cutoff`] `k`.
#[inline]
pub fn surely_faint(k: f64, r: [f64; 3], d: [f64; 3]) -> bool {
    let rd = r[0] * d[0] + r[1] * d[1] + r[2] * d[2];
    let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    // cos α = rd / |d| < k.
    if k >= 0.0 {
        rd <= 0.0 || rd * rd < k * k * dd
    } else {
        rd < 0.0 && rd * rd > k * k * dd
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_skipped_term_is_below_the_floor() {
        let lamps = [LampR {
            pos: [0.0; 3],
            intensity: 3.2,
            range: 8.0,
        }];
        let mut m = MaterialR {
            albedo: [0.5; 3],
            pattern: crate::sim::render::texture::PatternR::Plain,
            specular: 0.6,
            shininess: 60.0,
            shininess_int: Some(60),
        };
        let g = Glints::new(&[m], &lamps);
        let c = g.cos2[0].sqrt();
        let term = |nh: f64| f64::from(m.specular) * m.lobe(nh) * LAMP_SPECULAR * 3.2;
        assert!(term(c * 0.999) < FAINT && term(c * 1.01) > FAINT);
        assert!(g.faint(0, [0.0, 0.0, 1.0], [1.0, 0.0, 0.2]));
        assert!(!g.faint(0, [0.0, 0.0, 1.0], [0.1, 0.0, 1.0]));
        // Where the pre-test says faint, the exact test agrees, over many directions.
        let n = [0.0, 0.0, 1.0];
        let mut skipped = 0;
        for i in 0..40 {
            for j in 0..40 {
                let (a, b) = (f64::from(i) * 0.157, f64::from(j) * 0.04);
                let view = [b.sin() * a.cos(), b.sin() * a.sin(), b.cos()];
                let r = [-view[0], -view[1], view[2]];
                for (dx, dy) in [(0.3, 0.1), (-2.0, 1.0), (4.0, -3.0), (0.0, 0.0), (7.0, 0.5)] {
                    let d = [dx, dy, 2.45];
                    let len = (dx * dx + dy * dy + 2.45f64 * 2.45).sqrt();
                    let h = [dx / len + view[0], dy / len + view[1], 2.45 / len + view[2]];
                    if g.surely_faint(0, r, d) {
                        skipped += 1;
                        assert!(g.faint(0, n, h), "{view:?} {d:?}");
                    }
                }
            }
        }
        assert!(skipped > 1000, "{skipped}");
        m.specular = 0.0;
        assert!(Glints::new(&[m], &lamps).faint(0, [0.0, 0.0, 1.0], [0.1, 0.0, 1.0]));
    }
}
