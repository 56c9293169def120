//! Light visibility on the walls, cached on the same lattice as the floor's: each side of a
//! wall is cut into one-metre tiles in wall coordinates (s along the wall, z up), and each tile
//! keeps its lattice answers and direct light for the scene and lights they were found with.
//! A wall pixel uses them as a floor pixel does (see `floor_cache`).
//!
//! Each tile lists the lamps that could light it: those within range of its stretch of wall
//! and on the side it faces (a lamp behind a wall's plane lights no point of that side).

use super::lattice::{Lookup, MAX_SLOTS, PER_TILE, PointLight, SPACING_M, Tile};
use super::lighting::{Lights, RAY_EPS, lamp_path_indexed, lamp_term, sun_path, sun_term};
use super::scene::{Scene, Scratch, WallR};

/// Tile side, metres.
const TILE_M: f64 = PER_TILE as f64 * SPACING_M;
/// Most tiles kept before the cache starts over (each is ~22 KB, so at most ~23 MB).
const MAX_TILES: usize = 1024;

/// One tile's lattice and its lamps (slot `i` is lamp `lamps[i]`).
#[derive(Debug, Clone)]
struct WallTile {
    tile: Tile,
    lamps: Vec<u32>,
}

/// The lattice answers of every wall side for one scene and one set of lights.
#[derive(Debug, Clone, Default)]
pub struct WallCache {
    scene_id: u64,
    lights: Option<Lights>,
    /// Index of each wall's first tile (its left side's tiles come first), and its tiles
    /// along and up one side.
    first: Vec<(usize, (usize, usize))>,
    tiles: Vec<Option<WallTile>>,
    used: usize,
}

/// Tiles along and up one side of a wall.
fn tile_counts(w: &WallR) -> (usize, usize) {
    let n = |v: f64| ((v / TILE_M).ceil() as usize).max(1);
    (n(w.len), n(w.height))
}

/// The unit normal of a wall's left or right side.
pub fn side_normal(w: &WallR, left: bool) -> [f64; 2] {
    let nl = [-w.e[1], w.e[0]];
    if left { nl } else { [-nl[0], -nl[1]] }
}

impl WallCache {
    /// Keeps the answers if they were found for this scene and these lights, else forgets them.
    pub fn begin_frame(&mut self, scene: &Scene, lights: &Lights) {
        if self.scene_id != scene.id || self.lights != Some(*lights) {
            self.scene_id = scene.id;
            self.lights = Some(*lights);
            self.first.clear();
            let mut total = 0;
            for w in &scene.walls {
                let (ns, nz) = tile_counts(w);
                self.first.push((total, (ns, nz)));
                total += 2 * ns * nz;
            }
            self.clear(total);
        }
    }

    fn clear(&mut self, total: usize) {
        self.tiles.clear();
        self.tiles.resize_with(total, || None);
        self.used = 0;
    }

    /// What the lattice gives the point (s, z) of wall `wi`'s `left` (or right) side, and the
    /// lamps its answers' slots stand for.
    #[allow(clippy::too_many_arguments)]
    pub fn lookup(
        &mut self,
        scene: &Scene,
        lights: &Lights,
        wi: usize,
        left: bool,
        s: f64,
        z: f64,
        scratch: &mut Scratch,
    ) -> (Lookup, &[u32]) {
        let (Some(w), Some(&(first, (ns, nz)))) = (scene.walls.get(wi), self.first.get(wi)) else {
            return (Lookup::NONE, &[]);
        };
        // Through `i32`: far fewer instructions than converting to `usize`.
        let is = ((s / TILE_M).max(0.0) as i32 as usize).min(ns - 1);
        let iz = ((z / TILE_M).max(0.0) as i32 as usize).min(nz - 1);
        // Tile indices are small: through u32, the conversion to f64 is one instruction.
        let (s0, z0) = (f64::from(is as u32) * TILE_M, f64::from(iz as u32) * TILE_M);
        let index = first + (usize::from(!left) * ns + is) * nz + iz;
        if self.tiles.get(index).is_some_and(Option::is_none) {
            if self.used >= MAX_TILES {
                let n = self.tiles.len();
                self.clear(n);
            }
            self.tiles[index] = Some(WallTile {
                tile: Tile::default(),
                lamps: tile_lamps(scene, lights, w, left, s0),
            });
            self.used += 1;
        }
        let Some(Some(t)) = self.tiles.get_mut(index) else {
            return (Lookup::NONE, &[]);
        };
        let (u, v) = ((s - s0) * PER_TILE as f64, (z - z0) * PER_TILE as f64);
        let n = side_normal(w, left);
        let lamps = &t.lamps;
        let look = t.tile.lookup(u, v, lamps.len(), &mut |a, b| {
            let q = [s0 + a as f64 * SPACING_M, z0 + b as f64 * SPACING_M];
            lattice_point(scene, lights, w, n, lamps, q, scratch)
        });
        (look, &t.lamps)
    }
}

/// The lamps that could light the tile of wall `w`'s given side that starts `s0` along it:
/// within range of its stretch of wall, in front of the side.
fn tile_lamps(scene: &Scene, lights: &Lights, w: &WallR, left: bool, s0: f64) -> Vec<u32> {
    if !lights.lamps_on {
        return Vec::new();
    }
    let n = side_normal(w, left);
    let s1 = (s0 + TILE_M).min(w.len.max(s0));
    scene
        .lamps
        .iter()
        .enumerate()
        .filter(|(_, l)| {
            let d = [l.pos[0] - w.a[0], l.pos[1] - w.a[1]];
            let along = (d[0] * w.e[0] + d[1] * w.e[1]).clamp(s0, s1);
            let near = [w.a[0] + w.e[0] * along, w.a[1] + w.e[1] * along];
            let (dx, dy) = (l.pos[0] - near[0], l.pos[1] - near[1]);
            let reach = l.range + 1e-3;
            d[0] * n[0] + d[1] * n[1] > -1e-6 && dx * dx + dy * dy <= reach * reach
        })
        .map(|(i, _)| i as u32)
        .collect()
}

/// The answers at the point (s, z) = `q` of wall `w`'s side with normal `n` for the sun and
/// each lamp of `lamps` that could light a point of the squares around it, and the direct
/// light it receives and misses.
fn lattice_point(
    scene: &Scene,
    lights: &Lights,
    w: &WallR,
    n: [f64; 2],
    lamps: &[u32],
    q: [f64; 2],
    scratch: &mut Scratch,
) -> PointLight {
    let p = [w.a[0] + w.e[0] * q[0], w.a[1] + w.e[1] * q[0], q[1]];
    let n3 = [n[0], n[1], 0.0];
    let origin = [p[0] + n[0] * RAY_EPS, p[1] + n[1] * RAY_EPS, p[2]];
    let mut out = PointLight::default();
    if let Some(sun) = &lights.sun
        && let Some(e) = sun_term(sun, n3)
    {
        out.sun(sun_path(scene, origin, sun, scratch), e);
    }
    // A point of a square is within a diagonal of each corner.
    let margin = SPACING_M * std::f64::consts::SQRT_2 + 1e-6;
    for (slot, &li) in lamps.iter().take(MAX_SLOTS).enumerate() {
        let lamp = &scene.lamps[li as usize];
        let d = [lamp.pos[0] - p[0], lamp.pos[1] - p[1], lamp.pos[2] - p[2]];
        let reach = lamp.range + margin;
        if d[2] <= -margin || d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > reach * reach {
            continue;
        }
        let path = lamp_path_indexed(scene, li as usize, origin, scratch);
        out.lamp(slot, path, lamp_term(lamp, p, n3).map_or(0.0, |t| t.e));
    }
    out
}
