//! Materials compiled for rendering, and their procedural patterns (tiles, paint noise,
//! stripes, text) evaluated at surface coordinates in metres.

use super::num::{floor_int, powi};
use crate::sim::noise::mix64;
use crate::sim::world::{Material, Pattern};

#[derive(Debug, Clone, Copy)]
pub enum PatternR {
    Plain,
    Noise {
        amount: f32,
        inv_scale: f64,
    },
    Tiles {
        size: f64,
        /// Grout width as a fraction of a tile.
        grout_frac: f64,
        grout: [f32; 3],
        jitter: f32,
    },
    Stripes {
        height: f64,
        color2: [f32; 3],
    },
    Text {
        ink: [f32; 3],
        line: f64,
    },
}

/// A material with albedo in [0, 1].
#[derive(Debug, Clone, Copy)]
pub struct MaterialR {
    pub albedo: [f32; 3],
    pub pattern: PatternR,
    pub specular: f32,
    pub shininess: f32,
    /// `shininess` when it is a whole number, for a power by repeated squaring.
    pub shininess_int: Option<i32>,
}

fn unit(c: [u8; 3]) -> [f32; 3] {
    c.map(|v| f32::from(v) / 255.0)
}

impl From<&Material> for MaterialR {
    fn from(m: &Material) -> Self {
        let pattern = match m.pattern {
            Pattern::Plain => PatternR::Plain,
            Pattern::Noise { amount, scale_m } => PatternR::Noise {
                amount: amount as f32,
                inv_scale: 1.0 / scale_m.max(1e-3),
            },
            Pattern::Tiles {
                size_m,
                grout,
                jitter,
            } => PatternR::Tiles {
                size: size_m.max(1e-3),
                grout_frac: 0.012 / size_m.max(1e-3),
                grout: unit(grout),
                jitter: jitter as f32,
            },
            Pattern::Stripes { height_m, color2 } => PatternR::Stripes {
                height: height_m.max(1e-3),
                color2: unit(color2),
            },
            Pattern::Text { ink, line_m } => PatternR::Text {
                ink: unit(ink),
                line: line_m.max(1e-3),
            },
        };
        Self {
            albedo: unit(m.color),
            pattern,
            specular: m.specular as f32,
            shininess: m.shininess as f32,
            shininess_int: whole(m.shininess as f32),
        }
    }
}

/// `x` as an integer exponent when it is a whole number of modest size.
fn whole(x: f32) -> Option<i32> {
    (x.fract() == 0.0 && x.abs() <= 4096.0).then_some(x as i32)
}

/// A hash of two integer lattice coordinates to [0, 1).
fn lattice(ix: i64, iy: i64, salt: u64) -> f32 {
    let h = mix64((ix as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (iy as u64) ^ salt);
    // Below 2^24, so the u32 converts exactly (and faster than a u64).
    ((h >> 40) as u32) as f32 / (1u64 << 24) as f32
}

/// The last lattice hashes worked out, keyed by lattice cell and salt: neighbouring pixels
/// (down a column) mostly fall in the same texture cell. The hashes are a pure function of the
/// key, so what the memo holds never changes a colour.
#[derive(Debug, Clone, Default)]
pub struct TextureMemo {
    /// The four corners of a value-noise cell.
    corners: Option<([i64; 2], u64, [f32; 4])>,
    /// One cell's hash (tiles, text).
    cell: Option<([i64; 2], u64, f32)>,
}

impl TextureMemo {
    fn corners(&mut self, ix: i64, iy: i64, salt: u64) -> [f32; 4] {
        if let Some((k, s, v)) = self.corners
            && k == [ix, iy]
            && s == salt
        {
            return v;
        }
        let v = [
            lattice(ix, iy, salt),
            lattice(ix + 1, iy, salt),
            lattice(ix, iy + 1, salt),
            lattice(ix + 1, iy + 1, salt),
        ];
        self.corners = Some(([ix, iy], salt, v));
        v
    }

    fn cell(&mut self, ix: i64, iy: i64, salt: u64) -> f32 {
        if let Some((k, s, v)) = self.cell
            && k == [ix, iy]
            && s == salt
        {
            return v;
        }
        let v = lattice(ix, iy, salt);
        self.cell = Some(([ix, iy], salt, v));
        v
    }
}

/// Smooth value noise in [0, 1).
fn value_noise(x: f64, y: f64, salt: u64, memo: &mut TextureMemo) -> f32 {
    let ((fx, ix), (fy, iy)) = (floor_int(x), floor_int(y));
    let (tx, ty) = ((x - fx) as f32, (y - fy) as f32);
    let (sx, sy) = (tx * tx * (3.0 - 2.0 * tx), ty * ty * (3.0 - 2.0 * ty));
    let [a, b, c, d] = memo.corners(ix, iy, salt);
    let top = a + (b - a) * sx;
    let bot = c + (d - c) * sx;
    top + (bot - top) * sy
}

fn scale(c: [f32; 3], k: f32) -> [f32; 3] {
    let s = |v: f32| (v * k).clamp(0.0, 1.0);
    [s(c[0]), s(c[1]), s(c[2])]
}

impl MaterialR {
    /// The Blinn-Phong lobe `nh^shininess` for `nh` = cos of the normal–half-vector angle.
    #[inline]
    pub fn lobe(&self, nh: f64) -> f64 {
        match self.shininess_int {
            Some(e) => powi(nh, e),
            None => nh.powf(f64::from(self.shininess)),
        }
    }

    /// Albedo at surface coordinates (u, v) in metres; `salt` separates surfaces.
    pub fn albedo_at(&self, u: f64, v: f64, salt: u64, memo: &mut TextureMemo) -> [f32; 3] {
        match self.pattern {
            PatternR::Plain => self.albedo,
            PatternR::Noise { amount, inv_scale } => {
                let n = value_noise(u * inv_scale, v * inv_scale, salt, memo) * 2.0 - 1.0;
                scale(self.albedo, 1.0 + amount * n)
            }
            PatternR::Tiles {
                size,
                grout_frac: g,
                grout,
                jitter,
            } => {
                let (gu, gv) = (u / size, v / size);
                let ((iu, cu), (iv, cv)) = (floor_int(gu), floor_int(gv));
                let (fu, fv) = (gu - iu, gv - iv);
                if fu < g || fv < g || fu > 1.0 - g || fv > 1.0 - g {
                    grout
                } else {
                    let j = memo.cell(cu, cv, salt) * 2.0 - 1.0;
                    scale(self.albedo, 1.0 + jitter * j)
                }
            }
            PatternR::Stripes { height, color2 } => {
                if floor_int(v / height).1 % 2 == 0 {
                    self.albedo
                } else {
                    color2
                }
            }
            PatternR::Text { ink, line } => {
                let row = v / line;
                let (row_f, row_i) = floor_int(row);
                let in_line = row - row_f < 0.55;
                let word = memo.cell(floor_int(u / (line * 1.6)).1, row_i, salt);
                if in_line && word > 0.35 {
                    ink
                } else {
                    self.albedo
                }
            }
        }
    }
}
