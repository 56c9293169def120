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
//! The lattice itself is in `lattice`; walls have their own in `wall_cache`.
//!
//! The answers are a pure function of the scene, the lights and the point, so the output does
//! not depend on what was cached before.

use super::lattice::{Lookup, MAX_SLOTS, PER_TILE, PointLight, SPACING_M, Tile};
use super::lighting::{Lights, lamp_path_indexed, lamp_term, sun_path, sun_term};
use super::scene::{CELL_M, Scene, Scratch};

/// Lattice squares per side of a world grid cell (one tile per cell).
const PER_CELL: usize = PER_TILE;
const _: () = assert!(CELL_M == PER_CELL as f64 * SPACING_M);
/// Most tiles kept before the cache starts over (each is ~22 KB, so at most ~23 MB; the
/// default world's floor is well within it).
const MAX_TILES: usize = 1024;
/// Height of the floor's shadow-ray origins (the shading offset along the floor's normal).
const ORIGIN_Z: f64 = 1e-4;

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
        let Some(&[x0, y0]) = g.corners.get(cell) else {
            return Lookup::NONE;
        };
        let (u, v) = ((x - x0) * PER_CELL as f64, (y - y0) * PER_CELL as f64);
        if self.tiles.get(cell).is_some_and(Option::is_none) {
            if self.used >= MAX_TILES {
                let n = self.tiles.len();
                self.clear(n);
            }
            self.tiles[cell] = Some(Tile::default());
            self.used += 1;
        }
        let Some(Some(tile)) = self.tiles.get_mut(cell) else {
            return Lookup::NONE;
        };
        tile.lookup(u, v, g.lamps[cell].len(), &mut |a, b| {
            let q = [x0 + a as f64 * SPACING_M, y0 + b as f64 * SPACING_M];
            lattice_point(scene, lights, cell, q, scratch)
        })
    }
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
) -> PointLight {
    const UP: [f64; 3] = [0.0, 0.0, 1.0];
    let origin = [q[0], q[1], ORIGIN_Z];
    let mut out = PointLight::default();
    if let Some(sun) = &lights.sun {
        let path = sun_path(scene, origin, sun, scratch);
        out.sun(path, sun_term(sun, UP).unwrap_or(0.0));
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
            out.lamp(slot, path, lamp_term(lamp, p, UP).map_or(0.0, |t| t.e));
        }
    }
    out
}
