//! Light answers on a square lattice over a one-metre patch of a flat surface (a floor cell or
//! a wall tile): per lattice point, which lights reach it (lit, occluded or kept out) and the
//! direct light it receives and misses. A surface point takes a light's answer only where the
//! four corners of its lattice square agree on it, and the interpolated direct light only
//! where they agree on every light (see `floor_cache` for what this can miss).

use super::lighting::Path;

/// Lattice spacing, metres (a power of two, so lattice points are exact offsets).
pub const SPACING_M: f64 = 1.0 / 32.0;
/// Lattice squares per side of a tile (a tile is one metre square).
pub const PER_TILE: usize = 32;
/// Lattice points per tile side.
const SIDE: usize = PER_TILE + 1;
/// Lamps per tile whose answers fit in a word (2 bits each after the sun's, plus a valid bit).
pub const MAX_SLOTS: usize = 30;
/// Set in a word whose answers have been worked out.
const VALID: u64 = 1 << 63;

/// What the lattice says about the lights at one point: answers for the sun and each lamp
/// slot of the tile's lamp list, where the four corners agree.
#[derive(Debug, Clone, Copy, Default)]
pub struct Known {
    word: u64,
    agree: u64,
}

impl Known {
    /// Nothing known: every light is traced.
    pub const NONE: Known = Known { word: 0, agree: 0 };

    fn field(&self, shift: u32) -> Option<Path> {
        if (self.agree >> shift) & 3 != 3 {
            return None;
        }
        decode((self.word >> shift) & 3)
    }

    /// The answer for the sun, if the corners agree.
    pub fn sun(&self) -> Option<Path> {
        self.field(0)
    }

    /// The slots whose lamp the corners agree is lit, as bit `2·slot` (every second bit, so
    /// slots come out in order of `trailing_zeros() / 2`).
    pub fn lit_slots(&self) -> u64 {
        const EVEN: u64 = 0x5555_5555_5555_5555;
        // Slot fields start after the sun's two bits; only MAX_SLOTS of them are answers.
        const SLOTS: u64 = (1 << (2 * MAX_SLOTS)) - 1;
        let (w, a) = (self.word >> 2, self.agree >> 2);
        let agreed = a & (a >> 1) & EVEN;
        // Lit is code 0b10: high bit set, low bit clear.
        (w >> 1) & !w & agreed & SLOTS
    }

    /// The answer for lamp `slot` of the tile's lamp list, if the corners agree.
    pub fn lamp(&self, slot: usize) -> Option<Path> {
        if slot >= MAX_SLOTS {
            return None;
        }
        self.field(2 + 2 * slot as u32)
    }
}

fn encode(p: Path) -> u64 {
    match p {
        Path::NotReached => 1,
        Path::Lit => 2,
        Path::Occluded => 3,
    }
}

fn decode(code: u64) -> Option<Path> {
    match code {
        1 => Some(Path::NotReached),
        2 => Some(Path::Lit),
        3 => Some(Path::Occluded),
        _ => None,
    }
}

/// What the lattice gives a point: per-light answers, and the interpolated direct light
/// (received from the lamps, received from the sun, blocked) when the corners agree on every
/// light.
#[derive(Debug, Clone, Copy)]
pub struct Lookup {
    pub known: Known,
    pub light: Option<[f64; 3]>,
}

impl Lookup {
    /// Nothing from the lattice.
    pub const NONE: Lookup = Lookup {
        known: Known::NONE,
        light: None,
    };
}

/// The answers and direct light of one lattice point, as they are worked out.
#[derive(Debug, Clone, Copy)]
pub struct PointLight {
    word: u64,
    /// Received from the lamps, received from the sun, blocked.
    light: [f64; 3],
}

impl Default for PointLight {
    fn default() -> Self {
        Self {
            word: VALID,
            light: [0.0; 3],
        }
    }
}

impl PointLight {
    /// Records the sun's path and the irradiance `e` it would give.
    pub fn sun(&mut self, path: Path, e: f64) {
        self.word |= encode(path);
        self.add(path, 1, e);
    }

    /// Records lamp `slot`'s path and the irradiance `e` it would give.
    pub fn lamp(&mut self, slot: usize, path: Path, e: f64) {
        self.word |= encode(path) << (2 + 2 * slot);
        self.add(path, 0, e);
    }

    fn add(&mut self, path: Path, received: usize, e: f64) {
        match path {
            Path::Lit => self.light[received] += e,
            Path::Occluded => self.light[2] += e,
            Path::NotReached => {}
        }
    }
}

/// One lattice point as stored: answers and direct light side by side (one cache line holds
/// neighbours).
#[derive(Debug, Clone, Copy, Default)]
struct Stored {
    word: u64,
    light: [f32; 3],
}

/// The lattice points of one tile.
#[derive(Debug, Clone)]
pub struct Tile {
    points: Box<[Stored; SIDE * SIDE]>,
}

impl Default for Tile {
    fn default() -> Self {
        Self {
            points: Box::new([Stored::default(); SIDE * SIDE]),
        }
    }
}

impl Tile {
    /// What the lattice gives the point at (u, v) in lattice units within the tile, for a
    /// tile with `slots` lamps. `point(a, b)` works out a missing lattice point. Inlined: it
    /// runs for most floor and wall pixels.
    #[inline(always)]
    pub fn lookup(
        &mut self,
        u: f64,
        v: f64,
        slots: usize,
        point: &mut dyn FnMut(usize, usize) -> PointLight,
    ) -> Lookup {
        let (ia, ib) = (lattice_index(u), lattice_index(v));
        let base = ib * SIDE + ia;
        let p = &self.points;
        let valid = p[base].word & p[base + 1].word & p[base + SIDE].word & p[base + SIDE + 1].word;
        if valid & VALID == 0 {
            self.fill(ia, ib, point);
        }
        let p = &self.points;
        let (a, b, c, d) = (p[base], p[base + 1], p[base + SIDE], p[base + SIDE + 1]);
        let known = Known {
            word: a.word,
            agree: !((a.word ^ b.word) | (a.word ^ c.word) | (a.word ^ d.word)),
        };
        let all_agree =
            a.word == b.word && a.word == c.word && a.word == d.word && slots <= MAX_SLOTS;
        let light = all_agree.then(|| {
            let (fu, fv) = (
                (u - f64::from(ia as u32)).clamp(0.0, 1.0),
                (v - f64::from(ib as u32)).clamp(0.0, 1.0),
            );
            let at = |j: usize| {
                let lo = f64::from(a.light[j]) * (1.0 - fu) + f64::from(b.light[j]) * fu;
                let hi = f64::from(c.light[j]) * (1.0 - fu) + f64::from(d.light[j]) * fu;
                lo * (1.0 - fv) + hi * fv
            };
            [at(0), at(1), at(2)]
        });
        Lookup { known, light }
    }

    /// Works out the missing corners of square (ia, ib), kept out of the lookup's hot path.
    #[cold]
    #[inline(never)]
    fn fill(&mut self, ia: usize, ib: usize, point: &mut dyn FnMut(usize, usize) -> PointLight) {
        for (da, db) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let (a, b) = (ia + da, ib + db);
            let stored = &mut self.points[b * SIDE + a];
            if stored.word & VALID == 0 {
                let p = point(a, b);
                *stored = Stored {
                    word: p.word,
                    light: p.light.map(|v| v as f32),
                };
            }
        }
    }
}

/// The lattice square `floor(v)` of a coordinate in lattice units within a tile (the cast
/// truncates, which is the floor from 0 on, and takes NaN to 0; through `i32`, which converts
/// in far fewer instructions than `usize`).
fn lattice_index(v: f64) -> usize {
    (v as i32).clamp(0, PER_TILE as i32 - 1) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_light_is_known_only_where_all_corners_agree() {
        let lit = encode(Path::Lit);
        let occ = encode(Path::Occluded);
        let a = VALID | lit | (occ << 2) | (lit << 4);
        let b = VALID | lit | (lit << 2) | (lit << 4);
        let k = Known {
            word: a,
            agree: !(a ^ b),
        };
        assert_eq!(k.sun(), Some(Path::Lit));
        assert_eq!(k.lamp(0), None, "corners differ: trace it");
        assert_eq!(k.lamp(1), Some(Path::Lit));
        assert_eq!(k.lamp(2), None, "never worked out");
        assert_eq!(k.lamp(MAX_SLOTS), None);
        assert_eq!(k.lit_slots(), 1 << 2, "only slot 1 is agreed lit");
        let all_lit = (0..MAX_SLOTS).fold(VALID | lit, |w, s| w | (lit << (2 + 2 * s)));
        let k = Known {
            word: all_lit,
            agree: !0,
        };
        let slots: Vec<u32> = (0..64)
            .filter(|b| k.lit_slots() >> b & 1 == 1)
            .map(|b| b / 2)
            .collect();
        assert_eq!(slots, (0..MAX_SLOTS as u32).collect::<Vec<_>>());
        assert_eq!(Known::NONE.sun(), None);
    }

    #[test]
    fn lattice_squares_stay_inside_the_tile() {
        assert_eq!(lattice_index(-1e-9), 0);
        assert_eq!(lattice_index(3.5), 3);
        assert_eq!(lattice_index(32.0), PER_TILE - 1);
        assert_eq!(lattice_index(1e300), PER_TILE - 1);
        assert_eq!(lattice_index(f64::NAN), 0);
    }
}
