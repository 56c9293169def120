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

/// Per material, the squared cosine cut-off (0 where nothing may be skipped).
#[derive(Debug, Clone, Default)]
pub struct Glints {
    cos2: Vec<f64>,
}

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
            .collect();
        Self { cos2 }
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
        m.specular = 0.0;
        assert!(Glints::new(&[m], &lamps).faint(0, [0.0, 0.0, 1.0], [0.1, 0.0, 1.0]));
    }
}
