//! The world compiled for ray casting: walls and object parts as 2-D primitives with a height
//! range, indexed by a uniform grid, and 2-D ray traversal over it (Amanatides & Woo 1987).

use super::floor_cache::FloorCache;
use super::glint::Glints;
use super::lamp_index::LampIndex;
use super::num::cell_index;
use super::shadow_memo::{LampMemo, SunMemo};
use super::texture::{MaterialR, TextureMemo};
use super::wall_cache::WallCache;
use crate::sim::SimError;
use crate::sim::world::{LightColors, Object, ObjectKind, OpeningKind, Side, World};
use std::sync::atomic::{AtomicU64, Ordering};

/// Grid cell size, metres.
pub const CELL_M: f64 = 1.0;
/// Smallest reach of a lamp in the grid's lamp lists, metres: covers its ceiling panel.
const LAMP_CELL_REACH_M: f64 = 0.5;

/// A wall opening or decal rectangle in wall coordinates (s along the wall, z up).
#[derive(Debug, Clone)]
pub struct RectR {
    pub s0: f64,
    pub s1: f64,
    pub z0: f64,
    pub z1: f64,
    pub material: Option<u32>,
}

impl RectR {
    fn contains(&self, s: f64, z: f64) -> bool {
        s >= self.s0 && s <= self.s1 && z >= self.z0 && z <= self.z1
    }
}

#[derive(Debug, Clone)]
pub struct WallR {
    pub a: [f64; 2],
    /// Unit direction from `a` to the wall's other end.
    pub e: [f64; 2],
    pub len: f64,
    pub height: f64,
    pub mat_left: u32,
    pub mat_right: u32,
    pub exterior: bool,
    pub open_doors: Vec<RectR>,
    pub closed_doors: Vec<RectR>,
    pub windows: Vec<RectR>,
    pub decals_left: Vec<RectR>,
    pub decals_right: Vec<RectR>,
}

/// What a ray meets at a point of a wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WallSurface {
    /// Nothing: above the wall or in an open door.
    Gap,
    Solid,
    ClosedDoor(u32),
    Window(u32),
}

impl WallR {
    /// What is at (s, z) on this wall.
    pub fn surface_at(&self, s: f64, z: f64) -> WallSurface {
        if z < 0.0 || z > self.height {
            return WallSurface::Gap;
        }
        if self.open_doors.iter().any(|r| r.contains(s, z)) {
            return WallSurface::Gap;
        }
        if let Some(r) = self.closed_doors.iter().find(|r| r.contains(s, z)) {
            return WallSurface::ClosedDoor(r.material.unwrap_or(self.mat_left));
        }
        if let Some(r) = self.windows.iter().find(|r| r.contains(s, z)) {
            return WallSurface::Window(r.material.unwrap_or(self.mat_left));
        }
        WallSurface::Solid
    }

    /// Whether a camera ray is stopped at every height at `s` (no open door there and full height).
    pub fn blocks_column(&self, s: f64, ceiling: f64) -> bool {
        self.height >= ceiling - 1e-9 && !self.open_doors.iter().any(|r| s >= r.s0 && s <= r.s1)
    }

    /// The material seen at (s, z) from the given side, decals included.
    pub fn material_at(&self, s: f64, z: f64, left: bool) -> u32 {
        let (decals, base) = if left {
            (&self.decals_left, self.mat_left)
        } else {
            (&self.decals_right, self.mat_right)
        };
        decals
            .iter()
            .rev()
            .find(|r| r.contains(s, z))
            .and_then(|r| r.material)
            .unwrap_or(base)
    }
}

#[derive(Debug, Clone, Copy)]
pub enum Shape {
    /// A rotated rectangle: centre, unit x axis, half sizes.
    Rect {
        c: [f64; 2],
        ex: [f64; 2],
        hx: f64,
        hy: f64,
    },
    Circle {
        c: [f64; 2],
        r: f64,
    },
}

/// One solid part of an object (a table is a top slab and four legs).
#[derive(Debug, Clone, Copy)]
pub struct PartR {
    pub shape: Shape,
    pub z0: f64,
    pub z1: f64,
    pub material: u32,
    pub object_id: u32,
}

/// A reference to a primitive: walls first, then parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prim {
    Wall(u32),
    Part(u32),
}

/// Where a 2-D ray crosses a primitive: entry and exit distance (equal for walls), the entry
/// normal facing the ray, and the surface coordinate along the face at entry.
#[derive(Debug, Clone, Copy)]
pub struct Hit2 {
    pub prim: Prim,
    pub r_in: f64,
    pub r_out: f64,
    pub normal: [f64; 2],
    pub s: f64,
    /// For walls: whether the ray hits the left side.
    pub left: bool,
}

#[derive(Debug, Clone)]
pub struct ZoneR {
    pub min: [f64; 2],
    pub max: [f64; 2],
    pub floor: u32,
    pub ceiling: u32,
}

#[derive(Debug, Clone, Copy)]
pub struct LampR {
    pub pos: [f64; 3],
    pub intensity: f64,
    pub range: f64,
}

/// The light tints of a scene, each of mean 1, as the renderer multiplies them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tints {
    pub ambient: [f32; 3],
    pub sun: [f32; 3],
    pub lamps: [f32; 3],
}

impl From<&LightColors> for Tints {
    fn from(c: &LightColors) -> Self {
        let [ambient, sun, lamps] = c.normalised().map(|t| t.map(|v| v as f32));
        Self {
            ambient,
            sun,
            lamps,
        }
    }
}

/// The uniform grid: per cell, the primitives whose bounding box overlaps it, and the lamps
/// whose range reaches it.
#[derive(Debug, Clone)]
pub struct Grid {
    pub origin: [f64; 2],
    pub nx: usize,
    pub ny: usize,
    pub prims: Vec<Vec<Prim>>,
    pub lamps: Vec<Vec<u32>>,
    /// Per cell, where the search for a point's zone can start (see [`ZoneHint`]).
    pub zones: Vec<ZoneHint>,
    /// Per cell, the lamps of its list whose ceiling panel (half size `LAMP_PANEL_M`) may
    /// reach into it.
    pub panels: Vec<Vec<u32>>,
    /// Per cell, its lowest corner `origin + (ix, iy)·CELL_M` (no division by `nx` per pixel).
    pub corners: Vec<[f64; 2]>,
}

/// What a grid cell says about the zone of a point in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ZoneHint {
    /// No zone comes near the cell: the default floor and ceiling.
    Default,
    /// The first zone near the cell covers all of it.
    Zone(u32),
    /// Zones before this one do not come near the cell; search from it.
    From(u32),
}

/// Slack around a cell when matching it with zones, metres: far above the rounding of a
/// point's cell, so a point is always inside its cell grown by it.
const ZONE_SLACK_M: f64 = 1e-9;

/// Half size of a lamp's bright ceiling panel, metres (the camera draws it).
pub const LAMP_PANEL_M: f64 = 0.3;

/// For every cell of `grid`, the lamps of its lamp list whose panel comes within a
/// millimetre of the cell.
fn panel_lists(grid: &Grid, lamps: &[LampR]) -> Vec<Vec<u32>> {
    let reach = LAMP_PANEL_M + 1e-3;
    (0..grid.nx * grid.ny)
        .map(|c| {
            let x0 = grid.origin[0] + (c % grid.nx) as f64 * CELL_M;
            let y0 = grid.origin[1] + (c / grid.nx) as f64 * CELL_M;
            grid.lamps[c]
                .iter()
                .copied()
                .filter(|&li| {
                    let l = &lamps[li as usize].pos;
                    l[0] > x0 - reach
                        && l[0] < x0 + CELL_M + reach
                        && l[1] > y0 - reach
                        && l[1] < y0 + CELL_M + reach
                })
                .collect()
        })
        .collect()
}

/// The [`ZoneHint`] of every cell of `grid`.
fn zone_hints(grid: &Grid, zones: &[ZoneR]) -> Vec<ZoneHint> {
    let mut out = Vec::with_capacity(grid.nx * grid.ny);
    for iy in 0..grid.ny {
        for ix in 0..grid.nx {
            let x0 = grid.origin[0] + ix as f64 * CELL_M - ZONE_SLACK_M;
            let y0 = grid.origin[1] + iy as f64 * CELL_M - ZONE_SLACK_M;
            let (x1, y1) = (
                x0 + CELL_M + 2.0 * ZONE_SLACK_M,
                y0 + CELL_M + 2.0 * ZONE_SLACK_M,
            );
            let near = zones
                .iter()
                .position(|z| z.min[0] <= x1 && z.max[0] >= x0 && z.min[1] <= y1 && z.max[1] >= y0);
            out.push(match near {
                None => ZoneHint::Default,
                Some(i) => {
                    let z = &zones[i];
                    if z.min[0] <= x0 && z.max[0] >= x1 && z.min[1] <= y0 && z.max[1] >= y1 {
                        ZoneHint::Zone(i as u32)
                    } else {
                        ZoneHint::From(i as u32)
                    }
                }
            });
        }
    }
    out
}

impl Grid {
    pub fn cell_of(&self, x: f64, y: f64) -> Option<usize> {
        let ix = cell_index((x - self.origin[0]) / CELL_M, self.nx)?;
        let iy = cell_index((y - self.origin[1]) / CELL_M, self.ny)?;
        Some(iy * self.nx + ix)
    }
}

/// Source of [`Scene::id`]s.
static NEXT_SCENE_ID: AtomicU64 = AtomicU64::new(1);

/// The compiled world with one set of objects present. A scene is not changed after it is
/// built (caches of its lighting are keyed on its id).
#[derive(Debug, Clone)]
pub struct Scene {
    /// Unique per build, never 0: what per-run caches of this scene's lighting are keyed on.
    pub id: u64,
    pub ceiling: f64,
    pub ambient: f64,
    /// The tints of the ambient, the sun and the lamps, each of mean 1.
    pub tints: Tints,
    pub materials: Vec<MaterialR>,
    /// Where lamps' specular terms are negligible, per material.
    pub glints: Glints,
    pub walls: Vec<WallR>,
    pub parts: Vec<PartR>,
    pub zones: Vec<ZoneR>,
    pub lamps: Vec<LampR>,
    /// Height of the highest lamp (−∞ without lamps): nothing above it is lamplit from below.
    pub lamp_top: f64,
    pub grid: Grid,
    /// Candidate occluders of each lamp's shadow rays.
    pub lamp_index: LampIndex,
    pub default_floor: u32,
    pub default_ceiling: u32,
}

/// Per-ray scratch: a mailbox so a primitive spanning several cells is tested once per ray,
/// the crossings of the current ray, the frame's reusable lamp and sun shadow-ray crossings, and
/// the run's floor and wall light visibility (kept while scene and lights stay the same).
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    stamp: u32,
    seen: Vec<u32>,
    pub hits: Vec<Hit2>,
    pub lamp_memo: LampMemo,
    pub sun_memo: SunMemo,
    pub floor_cache: FloorCache,
    pub wall_cache: WallCache,
    pub texture: TextureMemo,
}

impl Scratch {
    fn next_ray(&mut self, n: usize) {
        if self.seen.len() != n {
            self.seen = vec![0; n];
            self.stamp = 0;
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.seen.iter_mut().for_each(|s| *s = 0);
            self.stamp = 1;
        }
    }

    fn first_visit(&mut self, idx: usize) -> bool {
        if self.seen[idx] == self.stamp {
            false
        } else {
            self.seen[idx] = self.stamp;
            true
        }
    }
}

impl Scene {
    /// Compiles `world` with only the objects for which `present` is true.
    pub fn build(world: &World, present: &dyn Fn(&Object) -> bool) -> Result<Self, SimError> {
        world.validate()?;
        let names: Vec<&String> = world.materials.keys().collect();
        let mat = |name: &str| -> Result<u32, SimError> {
            names
                .iter()
                .position(|n| n.as_str() == name)
                .map(|i| i as u32)
                .ok_or_else(|| SimError::World(format!("unknown material {name:?}")))
        };
        let materials: Vec<MaterialR> = world.materials.values().map(MaterialR::from).collect();
        let mut walls = Vec::new();
        for w in &world.walls {
            let len = w.length_m();
            let e = [(w.to[0] - w.from[0]) / len, (w.to[1] - w.from[1]) / len];
            let mat_left = mat(&w.material)?;
            let mat_right = match &w.right_material {
                Some(m) => mat(m)?,
                None => mat_left,
            };
            let mut wr = WallR {
                a: w.from,
                e,
                len,
                height: w.height_m.unwrap_or(world.ceiling_height_m),
                mat_left,
                mat_right,
                exterior: w.exterior,
                open_doors: Vec::new(),
                closed_doors: Vec::new(),
                windows: Vec::new(),
                decals_left: Vec::new(),
                decals_right: Vec::new(),
            };
            for o in &w.openings {
                let r = RectR {
                    s0: o.start_m,
                    s1: o.end_m,
                    z0: o.bottom_m,
                    z1: o.top_m,
                    material: o.material.as_deref().map(mat).transpose()?,
                };
                match o.kind {
                    OpeningKind::OpenDoor => wr.open_doors.push(r),
                    OpeningKind::ClosedDoor => wr.closed_doors.push(r),
                    OpeningKind::Window => wr.windows.push(r),
                }
            }
            for d in &w.decals {
                let r = RectR {
                    s0: d.start_m,
                    s1: d.end_m,
                    z0: d.bottom_m,
                    z1: d.top_m,
                    material: Some(mat(&d.material)?),
                };
                match d.side {
                    Side::Left => wr.decals_left.push(r),
                    Side::Right => wr.decals_right.push(r),
                }
            }
            walls.push(wr);
        }
        let mut parts = Vec::new();
        for o in world.objects.iter().filter(|o| present(o)) {
            push_parts(o, mat(&o.material)?, &mut parts);
        }
        let zones = world
            .zones
            .iter()
            .map(|z| {
                Ok(ZoneR {
                    min: z.min,
                    max: z.max,
                    floor: mat(&z.floor)?,
                    ceiling: mat(&z.ceiling)?,
                })
            })
            .collect::<Result<Vec<_>, SimError>>()?;
        let lamps: Vec<LampR> = world
            .lamps
            .iter()
            .map(|l| LampR {
                pos: [l.x_m, l.y_m, world.ceiling_height_m - 0.05],
                intensity: l.intensity,
                range: l.range_m,
            })
            .collect();
        let default_floor = zones.first().map_or(0, |z| z.floor);
        let default_ceiling = zones.first().map_or(0, |z| z.ceiling);
        let boxes = prim_boxes(&walls, &parts);
        let mut grid = build_grid(&boxes, &lamps);
        grid.zones = zone_hints(&grid, &zones);
        grid.panels = panel_lists(&grid, &lamps);
        let lamp_index = LampIndex::build(&lamps, &boxes);
        let glints = Glints::new(&materials, &lamps);
        Ok(Self {
            id: NEXT_SCENE_ID.fetch_add(1, Ordering::Relaxed),
            ceiling: world.ceiling_height_m,
            ambient: world.ambient,
            tints: Tints::from(&world.light_colors),
            materials,
            glints,
            walls,
            parts,
            zones,
            lamp_top: lamps
                .iter()
                .map(|l| l.pos[2])
                .fold(f64::NEG_INFINITY, f64::max),
            lamps,
            grid,
            lamp_index,
            default_floor,
            default_ceiling,
        })
    }

    /// Floor and ceiling materials at (x, y).
    pub fn zone_materials(&self, x: f64, y: f64) -> (u32, u32) {
        self.zone_materials_in(self.grid.cell_of(x, y), x, y)
    }

    /// [`Scene::zone_materials`] for a point in grid cell `cell` (`grid.cell_of(x, y)`).
    pub fn zone_materials_in(&self, cell: Option<usize>, x: f64, y: f64) -> (u32, u32) {
        let hint = cell.and_then(|c| self.grid.zones.get(c).copied());
        let start = match hint {
            Some(ZoneHint::Default) => return (self.default_floor, self.default_ceiling),
            Some(ZoneHint::Zone(i)) => {
                if let Some(z) = self.zones.get(i as usize) {
                    return (z.floor, z.ceiling);
                }
                0
            }
            Some(ZoneHint::From(i)) => i as usize,
            None => 0,
        };
        self.zones[start.min(self.zones.len())..]
            .iter()
            .find(|z| x >= z.min[0] && x <= z.max[0] && y >= z.min[1] && y <= z.max[1])
            .map_or((self.default_floor, self.default_ceiling), |z| {
                (z.floor, z.ceiling)
            })
    }

    fn prim_count(&self) -> usize {
        self.walls.len() + self.parts.len()
    }

    fn prim_index(&self, p: Prim) -> usize {
        match p {
            Prim::Wall(i) => i as usize,
            Prim::Part(i) => self.walls.len() + i as usize,
        }
    }

    /// Visits the primitives along the 2-D ray `o + r·u` (u unit) for r in [0, r_max], cell by
    /// cell in order: `visit(Some(hit), r_cell_exit)` per crossing, `visit(None, r_cell_exit)`
    /// after each cell. Returning false stops the traversal.
    pub fn cast2(
        &self,
        o: [f64; 2],
        u: [f64; 2],
        r_max: f64,
        scratch: &mut Scratch,
        visit: &mut dyn FnMut(Option<&Hit2>, f64) -> bool,
    ) {
        scratch.next_ray(self.prim_count());
        let g = &self.grid;
        let gx = (o[0] - g.origin[0]) / CELL_M;
        let gy = (o[1] - g.origin[1]) / CELL_M;
        let (mut ix, mut iy) = (gx.floor() as i64, gy.floor() as i64);
        let step_x: i64 = if u[0] >= 0.0 { 1 } else { -1 };
        let step_y: i64 = if u[1] >= 0.0 { 1 } else { -1 };
        let next_boundary = |g: f64, i: i64, step: i64| -> f64 {
            if step > 0 {
                (i + 1) as f64 - g
            } else {
                g - i as f64
            }
        };
        let inv = |v: f64| {
            if v.abs() < 1e-12 {
                f64::INFINITY
            } else {
                CELL_M / v.abs()
            }
        };
        let (dtx, dty) = (inv(u[0]), inv(u[1]));
        let mut tmx = next_boundary(gx, ix, step_x) * dtx;
        let mut tmy = next_boundary(gy, iy, step_y) * dty;
        if dtx.is_infinite() {
            tmx = f64::INFINITY;
        }
        if dty.is_infinite() {
            tmy = f64::INFINITY;
        }
        loop {
            let r_exit = tmx.min(tmy).min(r_max);
            if ix >= 0 && iy >= 0 && (ix as usize) < g.nx && (iy as usize) < g.ny {
                let cell = iy as usize * g.nx + ix as usize;
                for &p in &g.prims[cell] {
                    let idx = self.prim_index(p);
                    if !scratch.first_visit(idx) {
                        continue;
                    }
                    if let Some(h) = self.intersect(p, o, u)
                        && h.r_out >= 0.0
                        && h.r_in <= r_max
                        && !visit(Some(&h), r_exit)
                    {
                        return;
                    }
                }
                if !visit(None, r_exit) {
                    return;
                }
            } else if !outside_can_reenter(ix, iy, step_x, step_y, g) {
                return;
            }
            if r_exit >= r_max {
                return;
            }
            if tmx < tmy {
                ix += step_x;
                tmx += dtx;
            } else {
                iy += step_y;
                tmy += dty;
            }
        }
    }

    /// Collects every crossing along the ray up to `r_max`, or up to the first wall that stops
    /// a camera ray at every height, sorted by entry distance (into `scratch.hits`).
    pub fn collect_hits(&self, o: [f64; 2], u: [f64; 2], r_max: f64, scratch: &mut Scratch) {
        let mut hits = std::mem::take(&mut scratch.hits);
        hits.clear();
        let mut stop = f64::INFINITY;
        self.cast2(o, u, r_max, scratch, &mut |h, r_exit| {
            let Some(h) = h else {
                return r_exit <= stop;
            };
            if h.r_in < stop {
                if let Prim::Wall(i) = h.prim
                    && self.walls[i as usize].blocks_column(h.s, self.ceiling)
                {
                    stop = h.r_in;
                }
                hits.push(*h);
            }
            true
        });
        hits.retain(|h| h.r_in <= stop);
        hits.sort_by(|a, b| a.r_in.total_cmp(&b.r_in));
        scratch.hits = hits;
    }

    /// The 2-D crossing of a ray with one primitive.
    pub fn intersect(&self, p: Prim, o: [f64; 2], u: [f64; 2]) -> Option<Hit2> {
        self.crossing(p, o, u, true)
    }

    /// [`Scene::intersect`] without the surface coordinate of round parts (`s` = 0), for
    /// shadow rays that only need where the ray enters and leaves.
    pub fn intersect_span(&self, p: Prim, o: [f64; 2], u: [f64; 2]) -> Option<Hit2> {
        self.crossing(p, o, u, false)
    }

    fn crossing(&self, p: Prim, o: [f64; 2], u: [f64; 2], surface: bool) -> Option<Hit2> {
        match p {
            Prim::Wall(i) => {
                let w = &self.walls[i as usize];
                let denom = cross(u, w.e);
                if denom.abs() < 1e-12 {
                    return None;
                }
                let d = [w.a[0] - o[0], w.a[1] - o[1]];
                let r = cross(d, w.e) / denom;
                let s = cross(d, u) / denom;
                if r < 1e-9 || s < 0.0 || s > w.len {
                    return None;
                }
                let nl = [-w.e[1], w.e[0]];
                let left = u[0] * nl[0] + u[1] * nl[1] < 0.0;
                let normal = if left { nl } else { [-nl[0], -nl[1]] };
                Some(Hit2 {
                    prim: p,
                    r_in: r,
                    r_out: r,
                    normal,
                    s,
                    left,
                })
            }
            Prim::Part(i) => intersect_shape(&self.parts[i as usize].shape, o, u, surface).map(
                |(r_in, r_out, normal, s)| Hit2 {
                    prim: p,
                    r_in,
                    r_out,
                    normal,
                    s,
                    left: true,
                },
            ),
        }
    }
}

fn outside_can_reenter(ix: i64, iy: i64, sx: i64, sy: i64, g: &Grid) -> bool {
    let ok_x =
        (ix < 0 && sx > 0) || (ix >= g.nx as i64 && sx < 0) || (0..g.nx as i64).contains(&ix);
    let ok_y =
        (iy < 0 && sy > 0) || (iy >= g.ny as i64 && sy < 0) || (0..g.ny as i64).contains(&iy);
    ok_x && ok_y
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Entry/exit distances, entry normal and face coordinate of a ray through a shape.
fn intersect_shape(
    shape: &Shape,
    o: [f64; 2],
    u: [f64; 2],
    surface: bool,
) -> Option<(f64, f64, [f64; 2], f64)> {
    match *shape {
        Shape::Rect { c, ex, hx, hy } => {
            let ey = [-ex[1], ex[0]];
            let d = [o[0] - c[0], o[1] - c[1]];
            let (ox, oy) = (d[0] * ex[0] + d[1] * ex[1], d[0] * ey[0] + d[1] * ey[1]);
            let (ux, uy) = (u[0] * ex[0] + u[1] * ex[1], u[0] * ey[0] + u[1] * ey[1]);
            let slab = |o: f64, u: f64, h: f64| -> Option<(f64, f64)> {
                if u.abs() < 1e-12 {
                    if o.abs() <= h {
                        Some((f64::NEG_INFINITY, f64::INFINITY))
                    } else {
                        None
                    }
                } else {
                    let a = (-h - o) / u;
                    let b = (h - o) / u;
                    Some((a.min(b), a.max(b)))
                }
            };
            let (x0, x1) = slab(ox, ux, hx)?;
            let (y0, y1) = slab(oy, uy, hy)?;
            let r_in = x0.max(y0);
            let r_out = x1.min(y1);
            if r_out < r_in {
                return None;
            }
            let (n_local, s) = if x0 > y0 {
                ([-ux.signum(), 0.0], oy + r_in * uy)
            } else {
                ([0.0, -uy.signum()], ox + r_in * ux)
            };
            let normal = [
                n_local[0] * ex[0] + n_local[1] * ey[0],
                n_local[0] * ex[1] + n_local[1] * ey[1],
            ];
            Some((r_in, r_out, normal, s))
        }
        Shape::Circle { c, r } => {
            let d = [o[0] - c[0], o[1] - c[1]];
            let b = d[0] * u[0] + d[1] * u[1];
            let cc = d[0] * d[0] + d[1] * d[1] - r * r;
            let disc = b * b - cc;
            if disc < 0.0 {
                return None;
            }
            let sq = disc.sqrt();
            let (r_in, r_out) = (-b - sq, -b + sq);
            let px = d[0] + r_in * u[0];
            let py = d[1] + r_in * u[1];
            let s = if surface { py.atan2(px) * r } else { 0.0 };
            Some((r_in, r_out, [px / r, py / r], s))
        }
    }
}

fn push_parts(o: &Object, material: u32, out: &mut Vec<PartR>) {
    let c = [o.x_m, o.y_m];
    let ex = [o.yaw_rad.cos(), o.yaw_rad.sin()];
    let part = |shape, z0, z1| PartR {
        shape,
        z0,
        z1,
        material,
        object_id: o.id,
    };
    match o.kind {
        ObjectKind::Table => {
            let (hx, hy) = (o.size_m[0] / 2.0, o.size_m[1] / 2.0);
            let top = 0.04f64.min(o.height_m / 2.0);
            out.push(part(
                Shape::Rect { c, ex, hx, hy },
                o.height_m - top,
                o.height_m,
            ));
            let ey = [-ex[1], ex[0]];
            for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let (lx, ly) = (sx * (hx - 0.06), sy * (hy - 0.06));
                let lc = [
                    c[0] + lx * ex[0] + ly * ey[0],
                    c[1] + lx * ex[1] + ly * ey[1],
                ];
                out.push(part(
                    Shape::Circle { c: lc, r: 0.025 },
                    0.0,
                    o.height_m - top,
                ));
            }
        }
        k if k.is_round() => out.push(part(
            Shape::Circle {
                c,
                r: o.size_m[0] / 2.0,
            },
            0.0,
            o.height_m,
        )),
        _ => out.push(part(
            Shape::Rect {
                c,
                ex,
                hx: o.size_m[0] / 2.0,
                hy: o.size_m[1] / 2.0,
            },
            0.0,
            o.height_m,
        )),
    }
}

fn bbox_of(shape: &Shape) -> [f64; 4] {
    match *shape {
        Shape::Rect { c, ex, hx, hy } => {
            let ax = (ex[0] * hx).abs() + (ex[1] * hy).abs();
            let ay = (ex[1] * hx).abs() + (ex[0] * hy).abs();
            [c[0] - ax, c[1] - ay, c[0] + ax, c[1] + ay]
        }
        Shape::Circle { c, r } => [c[0] - r, c[1] - r, c[0] + r, c[1] + r],
    }
}

/// The bounding box `[x0, y0, x1, y1]` of every primitive, walls first.
fn prim_boxes(walls: &[WallR], parts: &[PartR]) -> Vec<(Prim, [f64; 4])> {
    let mut boxes: Vec<(Prim, [f64; 4])> = Vec::new();
    for (i, w) in walls.iter().enumerate() {
        let b = [w.a[0] + w.e[0] * w.len, w.a[1] + w.e[1] * w.len];
        boxes.push((
            Prim::Wall(i as u32),
            [
                w.a[0].min(b[0]),
                w.a[1].min(b[1]),
                w.a[0].max(b[0]),
                w.a[1].max(b[1]),
            ],
        ));
    }
    for (i, p) in parts.iter().enumerate() {
        boxes.push((Prim::Part(i as u32), bbox_of(&p.shape)));
    }
    boxes
}

fn build_grid(boxes: &[(Prim, [f64; 4])], lamps: &[LampR]) -> Grid {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for (_, b) in boxes {
        lo = [lo[0].min(b[0]), lo[1].min(b[1])];
        hi = [hi[0].max(b[2]), hi[1].max(b[3])];
    }
    if !lo[0].is_finite() {
        lo = [0.0, 0.0];
        hi = [1.0, 1.0];
    }
    let origin = [lo[0] - CELL_M, lo[1] - CELL_M];
    let nx = ((hi[0] - origin[0]) / CELL_M).ceil() as usize + 1;
    let ny = ((hi[1] - origin[1]) / CELL_M).ceil() as usize + 1;
    let mut prims = vec![Vec::new(); nx * ny];
    let eps = 1e-6;
    let range = |a: f64, b: f64, o: f64, n: usize| {
        let i0 = (((a - eps - o) / CELL_M).floor().max(0.0)) as usize;
        let i1 = ((((b + eps - o) / CELL_M).floor()) as usize).min(n - 1);
        i0..=i1
    };
    for (p, b) in boxes {
        for iy in range(b[1], b[3], origin[1], ny) {
            for ix in range(b[0], b[2], origin[0], nx) {
                prims[iy * nx + ix].push(*p);
            }
        }
    }
    let mut lamp_cells = vec![Vec::new(); nx * ny];
    for (li, l) in lamps.iter().enumerate() {
        // Cells wholly beyond the lamp's range (or its ceiling panel) never see it.
        let reach = l.range.max(LAMP_CELL_REACH_M) + 1e-3;
        for iy in range(l.pos[1] - l.range, l.pos[1] + l.range, origin[1], ny) {
            for ix in range(l.pos[0] - l.range, l.pos[0] + l.range, origin[0], nx) {
                let x0 = origin[0] + ix as f64 * CELL_M;
                let y0 = origin[1] + iy as f64 * CELL_M;
                let dx = (x0 - l.pos[0]).max(l.pos[0] - (x0 + CELL_M)).max(0.0);
                let dy = (y0 - l.pos[1]).max(l.pos[1] - (y0 + CELL_M)).max(0.0);
                if dx * dx + dy * dy <= reach * reach {
                    lamp_cells[iy * nx + ix].push(li as u32);
                }
            }
        }
    }
    Grid {
        origin,
        nx,
        ny,
        prims,
        lamps: lamp_cells,
        zones: Vec::new(),
        panels: Vec::new(),
        corners: (0..nx * ny)
            .map(|c| {
                let (cx, cy) = (c % nx, c / nx);
                [
                    origin[0] + cx as f64 * CELL_M,
                    origin[1] + cy as f64 * CELL_M,
                ]
            })
            .collect(),
    }
}
