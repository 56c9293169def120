//! Light visibility on the floor, cached on a lattice. The floor is lit the same whatever the
//! view, so which lights reach a floor point (lit, occluded or kept out, per lamp and for the
//! sun) is worked out once per lattice point of a [`SPACING_M`] grid, lazily, and kept for the
//! scene and lights it was found with. A floor pixel takes a light's answer from the lattice only
//! when the four corners of its lattice square agree on it; where they differ (a shadow or
//! room edge crosses the square) it traces that light exactly. Any straight edge through a
//! square separates its corners, so edges stay exact; what can be missed is a shadow's tip
//! (a corner of its outline) poking into a square without covering a corner, or a sliver
//! narrower than the spacing (the thinnest occluders, table legs, are 5 cm across).
//!
//! Each lattice point also keeps the direct light it receives (from the lamps and from the
//! sun, which are tinted differently) and the light blocked from it.
//! Where the four corners agree on every light, a pixel interpolates those bilinearly instead
//! of summing the lamps (the diffuse light is smooth there: no edge crosses the square).
//!
//! The answers are a pure function of the scene, the lights and the point, so the output does
//! not depend on what was cached before.

use super::lighting::{Lights, Path, lamp_path_indexed, lamp_term, sun_path, sun_term};
use super::num::floor;
use super::scene::{CELL_M, Scene, Scratch};

/// Lattice spacing, metres (a power of two, so lattice points are exact offsets).
pub const SPACING_M: f64 = 1.0 / 32.0;
/// Lattice squares per side of a world grid cell (one tile per cell).
const PER_CELL: usize = (CELL_M / SPACING_M) as usize;
/// Lattice points per tile side.
const SIDE: usize = PER_CELL + 1;
/// Lamps per cell whose answers fit in a word (2 bits each after the sun's, plus a valid bit).
pub const MAX_SLOTS: usize = 30;
/// Most tiles kept before the cache starts over (each is `SIDE²` words and light triples,
/// ~22 KB, so at most ~23 MB; the default world's floor is well within it).
const MAX_TILES: usize = 1024;
/// Set in a word whose answers have been worked out.
const VALID: u64 = 1 << 63;
/// Height of the floor's shadow-ray origins (the shading offset along the floor's normal).
const ORIGIN_Z: f64 = 1e-4;

/// What the lattice says about the lights at one floor point: answers for the sun and each
/// lamp slot of the point's grid cell, where the four corners agree.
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

    /// The answer for lamp `slot` of the cell's lamp list, if the corners agree.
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

/// What the lattice gives a floor pixel: per-light answers, and the interpolated direct
/// light received and blocked when the corners agree on every light.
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

/// The lattice points of one grid cell: answers, and direct light received from the lamps,
/// received from the sun, and blocked.
#[derive(Debug, Clone)]
struct Tile {
    words: Box<[u64]>,
    light: Box<[[f32; 3]]>,
}

/// The lattice answers for one scene and one set of lights, per world grid cell.
#[derive(Debug, Clone, Default)]
pub struct FloorCache {
    scene_id: u64,
    lights: Option<Lights>,
    tiles: Vec<Option<Tile>>,
    used: usize,
}

impl FloorCache {
    /// Keeps the answers if they were found for this scene and these lights, else forgets them.
    pub fn begin_frame(&mut self, scene: &Scene, lights: &Lights) {
        let cells = scene.grid.nx * scene.grid.ny;
        if self.scene_id != scene.id || self.lights != Some(*lights) || self.tiles.len() != cells {
            self.scene_id = scene.id;
            self.lights = Some(*lights);
            self.clear(cells);
        }
    }

    fn clear(&mut self, cells: usize) {
        self.tiles.clear();
        self.tiles.resize_with(cells, || None);
        self.used = 0;
    }

    /// What the lattice gives the floor point (x, y) in grid cell `cell`, working out missing
    /// corners of its square.
    pub fn lookup(
        &mut self,
        scene: &Scene,
        lights: &Lights,
        cell: usize,
        x: f64,
        y: f64,
        scratch: &mut Scratch,
    ) -> Lookup {
        let g = &scene.grid;
        let (cx, cy) = (cell % g.nx, cell / g.nx);
        let x0 = g.origin[0] + cx as f64 * CELL_M;
        let y0 = g.origin[1] + cy as f64 * CELL_M;
        let (u, v) = ((x - x0) * PER_CELL as f64, (y - y0) * PER_CELL as f64);
        let (ia, ib) = (lattice_index(u), lattice_index(v));
        if self.tiles.get(cell).is_some_and(Option::is_none) {
            if self.used >= MAX_TILES {
                let n = self.tiles.len();
                self.clear(n);
            }
            self.tiles[cell] = Some(Tile {
                words: vec![0; SIDE * SIDE].into_boxed_slice(),
                light: vec![[0.0; 3]; SIDE * SIDE].into_boxed_slice(),
            });
            self.used += 1;
        }
        let Some(Some(tile)) = self.tiles.get_mut(cell) else {
            return Lookup::NONE;
        };
        let mut words = [0u64; 4];
        let mut light = [[0f32; 3]; 4];
        for (k, (da, db)) in [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate() {
            let (a, b) = (ia + da, ib + db);
            let i = b * SIDE + a;
            if tile.words[i] & VALID == 0 {
                let q = [x0 + a as f64 * SPACING_M, y0 + b as f64 * SPACING_M];
                (tile.words[i], tile.light[i]) = lattice_point(scene, lights, cell, q, scratch);
            }
            words[k] = tile.words[i];
            light[k] = tile.light[i];
        }
        let [a, b, c, d] = words;
        let known = Known {
            word: a,
            agree: !((a ^ b) | (a ^ c) | (a ^ d)),
        };
        let all_agree = a == b && a == c && a == d && g.lamps[cell].len() <= MAX_SLOTS;
        let light = all_agree.then(|| {
            let (fu, fv) = (
                (u - ia as f64).clamp(0.0, 1.0),
                (v - ib as f64).clamp(0.0, 1.0),
            );
            [0, 1, 2].map(|j| {
                let lo = f64::from(light[0][j]) * (1.0 - fu) + f64::from(light[1][j]) * fu;
                let hi = f64::from(light[2][j]) * (1.0 - fu) + f64::from(light[3][j]) * fu;
                lo * (1.0 - fv) + hi * fv
            })
        });
        Lookup { known, light }
    }
}

/// The lattice square `floor(v)` of a coordinate in lattice units within a cell.
fn lattice_index(v: f64) -> usize {
    (floor(v).max(0.0) as usize).min(PER_CELL - 1)
}

/// The answers at lattice point `q` for the sun and every lamp of grid cell `cell` that could
/// light a floor point of the squares around `q`, and the direct light `q` receives and the
/// light blocked from it.
fn lattice_point(
    scene: &Scene,
    lights: &Lights,
    cell: usize,
    q: [f64; 2],
    scratch: &mut Scratch,
) -> (u64, [f32; 3]) {
    const UP: [f64; 3] = [0.0, 0.0, 1.0];
    let origin = [q[0], q[1], ORIGIN_Z];
    let mut word = VALID;
    // Received from the lamps, received from the sun, blocked.
    let mut light = [0.0f64; 3];
    if let Some(sun) = &lights.sun {
        let path = sun_path(scene, origin, sun, scratch);
        word |= encode(path);
        let e = sun_term(sun, UP).unwrap_or(0.0);
        match path {
            Path::Lit => light[1] += e,
            Path::Occluded => light[2] += e,
            Path::NotReached => {}
        }
    }
    if lights.lamps_on {
        // A point of a square is within a diagonal of each corner.
        let margin = SPACING_M * std::f64::consts::SQRT_2 + 1e-6;
        let p = [q[0], q[1], 0.0];
        for (slot, &li) in scene.grid.lamps[cell].iter().take(MAX_SLOTS).enumerate() {
            let lamp = &scene.lamps[li as usize];
            let (dx, dy) = (lamp.pos[0] - q[0], lamp.pos[1] - q[1]);
            let dz = lamp.pos[2];
            let reach = lamp.range + margin;
            if dz <= 0.0 || dx * dx + dy * dy + dz * dz > reach * reach {
                continue;
            }
            let path = lamp_path_indexed(scene, li as usize, origin, scratch);
            word |= encode(path) << (2 + 2 * slot);
            let e = lamp_term(lamp, p, UP).map_or(0.0, |t| t.e);
            match path {
                Path::Lit => light[0] += e,
                Path::Occluded => light[2] += e,
                Path::NotReached => {}
            }
        }
    }
    (word, light.map(|v| v as f32))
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
        assert_eq!(Known::NONE.sun(), None);
    }

    #[test]
    fn lattice_squares_stay_inside_the_cell() {
        assert_eq!(lattice_index(-1e-9), 0);
        assert_eq!(lattice_index(3.5), 3);
        assert_eq!(lattice_index(32.0), PER_CELL - 1);
    }
}
