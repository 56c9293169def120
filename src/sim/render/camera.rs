//! The RGB-D camera: one ray per pixel through the pinhole. For a level camera (no pitch, no
//! roll) every pixel of a column shares one horizontal direction, so the 2-D crossings are
//! found once per column and each row only solves for its height (floor and ceiling by plane
//! intersection); a tilted camera casts per pixel. The pixels of a wall column share their
//! 2-D position, so lamp shadow rays reuse their 2-D crossings down the column. Depth is the optical-axis distance `z`.

use super::floor_cache::FloorCache;
use super::floor_light::shade_from_lattice;
use super::lattice::Lookup;
use super::lighting::{Direct, Lighting, Lights, Shade, SurfacePoint, finish, shade};
use super::scene::{Hit2, LAMP_PANEL_M, Prim, Scene, Scratch, WallSurface};
use super::shadow_truth::keep_visible_shadows;
use super::wall_cache::WallCache;
use crate::geometry::{CameraIntrinsics, Pose3};

/// Farthest horizontal distance a camera ray is followed, metres.
const MAX_RANGE_M: f64 = 30.0;

/// One rendered view before sensor noise.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    pub width: u32,
    pub height: u32,
    /// RGB, row-major.
    pub rgb: Vec<u8>,
    /// Exact depth along the optical axis, metres; 0 where nothing reflects (glass, no hit).
    pub depth_m: Vec<f32>,
    /// |cos| of the angle between the ray and the surface normal (for grazing dropouts).
    pub cos_incidence: Vec<f32>,
    /// 255 where the shadow mask is set (see `lighting`).
    pub shadow: Vec<u8>,
    /// 255 where the highlight mask is set.
    pub highlight: Vec<u8>,
}

#[derive(Debug, Clone, Copy)]
enum Surf {
    Floor,
    Ceiling,
    Wall {
        wi: u32,
        hit: Hit2,
        surface: WallSurface,
    },
    Side {
        pi: u32,
        hit: Hit2,
    },
    Cap {
        pi: u32,
        top: bool,
    },
}

/// The first surface along a ray with horizontal crossings `hits` (sorted), starting at height
/// `cz` and rising `k` metres per horizontal metre. Returns the horizontal distance too.
fn first_surface(scene: &Scene, hits: &[Hit2], cz: f64, k: f64) -> Option<(f64, Surf)> {
    let r_floor = if k < 0.0 { -cz / k } else { f64::INFINITY };
    let r_ceil = if k > 0.0 {
        (scene.ceiling - cz) / k
    } else {
        f64::INFINITY
    };
    let (r_plane, plane) = if r_floor < r_ceil {
        (r_floor, Surf::Floor)
    } else {
        (r_ceil, Surf::Ceiling)
    };
    for h in hits {
        if h.r_in >= r_plane {
            break;
        }
        let z = cz + k * h.r_in;
        match h.prim {
            Prim::Wall(i) => {
                let surface = scene.walls[i as usize].surface_at(h.s, z);
                if surface != WallSurface::Gap {
                    return Some((
                        h.r_in,
                        Surf::Wall {
                            wi: i,
                            hit: *h,
                            surface,
                        },
                    ));
                }
            }
            Prim::Part(i) => {
                let part = &scene.parts[i as usize];
                if z >= part.z0 && z <= part.z1 {
                    return Some((h.r_in, Surf::Side { pi: i, hit: *h }));
                }
                if z > part.z1 && k < 0.0 {
                    let r = (part.z1 - cz) / k;
                    if r <= h.r_out {
                        return Some((r, Surf::Cap { pi: i, top: true }));
                    }
                } else if z < part.z0 && k > 0.0 {
                    let r = (part.z0 - cz) / k;
                    if r <= h.r_out {
                        return Some((r, Surf::Cap { pi: i, top: false }));
                    }
                }
            }
        }
    }
    r_plane.is_finite().then_some((r_plane, plane))
}

/// Renders the view of a camera at `pose` (camera-to-world, optical frame x right, y down).
pub fn render(
    scene: &Scene,
    lighting: &Lighting,
    pose: &Pose3,
    cam: &CameraIntrinsics,
    scratch: &mut Scratch,
) -> View {
    let (w, h) = (cam.width as usize, cam.height as usize);
    let mut view = View {
        width: cam.width,
        height: cam.height,
        rgb: vec![0; w * h * 3],
        depth_m: vec![0.0; w * h],
        cos_incidence: vec![0.0; w * h],
        shadow: vec![0; w * h],
        highlight: vec![0; w * h],
    };
    let mut irradiance = vec![0f32; w * h];
    let lights = Lights::from(lighting);
    scratch.lamp_memo.begin_frame();
    scratch.sun_memo.begin_frame();
    let mut caches = Caches {
        floor: std::mem::take(&mut scratch.floor_cache),
        walls: std::mem::take(&mut scratch.wall_cache),
    };
    caches.floor.begin_frame(scene, &lights);
    caches.walls.begin_frame(scene, &lights);
    let r = pose.rotation.to_rotation_matrix();
    let m = r.matrix();
    let c = [pose.translation.x, pose.translation.y, pose.translation.z];
    let level = m[(0, 1)].abs() < 1e-12 && m[(1, 1)].abs() < 1e-12;
    // Per column and per row, the normalised image coordinates (no division per pixel).
    let rows: Vec<f64> = (0..h).map(|v| (v as f64 - cam.cy) / cam.fy).collect();
    let dir = |xn: f64, yn: f64| -> [f64; 3] {
        let z = m[(2, 0)] * xn + m[(2, 1)] * yn + m[(2, 2)];
        if level {
            // The horizontal part of a level camera's ray depends on the column only.
            [m[(0, 0)] * xn + m[(0, 2)], m[(1, 0)] * xn + m[(1, 2)], z]
        } else {
            [
                m[(0, 0)] * xn + m[(0, 1)] * yn + m[(0, 2)],
                m[(1, 0)] * xn + m[(1, 1)] * yn + m[(1, 2)],
                z,
            ]
        }
    };
    // The crossings of the current ray, out of the scratch while the rays use it.
    let mut hits = std::mem::take(&mut scratch.hits);
    for u in 0..w {
        let xn = (u as f64 - cam.cx) / cam.fx;
        let mut column: Option<(f64, [f64; 2])> = None;
        for (v, &yn) in rows.iter().enumerate() {
            let d = dir(xn, yn);
            let (hn, u2) = match column {
                Some(ready) if level => ready,
                _ => {
                    let hn = d[0].hypot(d[1]);
                    (hn, [d[0] / hn, d[1] / hn])
                }
            };
            if hn < 1e-9 {
                continue;
            }
            if !(level && column.is_some()) {
                scratch.hits = std::mem::take(&mut hits);
                scene.collect_hits([c[0], c[1]], u2, MAX_RANGE_M, scratch);
                hits = std::mem::take(&mut scratch.hits);
                column = Some((hn, u2));
            }
            let k = d[2] / hn;
            let found = first_surface(scene, &hits, c[2], k);
            let Some((rh, surf)) = found else { continue };
            let t = rh / hn;
            let p = [c[0] + t * d[0], c[1] + t * d[1], c[2] + t * d[2]];
            let dn = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let view_dir = [-d[0] / dn, -d[1] / dn, -d[2] / dn];
            let (shade_out, depth_ok, normal) =
                shade_surface(scene, &lights, surf, p, view_dir, &mut caches, scratch);
            let idx = v * w + u;
            let cos = normal[0] * view_dir[0] + normal[1] * view_dir[1] + normal[2] * view_dir[2];
            if depth_ok {
                view.depth_m[idx] = t as f32;
            }
            view.cos_incidence[idx] = cos.abs() as f32;
            let rgb = shade_out.rgb;
            if let Some(px) = view.rgb.get_mut(idx * 3..idx * 3 + 3) {
                px.copy_from_slice(&[to_byte(rgb[0]), to_byte(rgb[1]), to_byte(rgb[2])]);
            }
            view.shadow[idx] = if shade_out.shadow { 255 } else { 0 };
            irradiance[idx] = shade_out.irradiance;
            view.highlight[idx] = if shade_out.highlight { 255 } else { 0 };
        }
    }
    scratch.hits = hits;
    scratch.floor_cache = caches.floor;
    scratch.wall_cache = caches.walls;
    keep_visible_shadows(&mut view.shadow, &irradiance, w, h);
    view
}

/// `(c.clamp(0, 1) · 255).round()` as a byte, without a libm call: truncating y + 0.5 rounds
/// half up like `round` does for non-negative values. In f32 the sum may round, but never
/// across a whole number (they are exact up to 2²⁴), so the truncation is the same.
#[inline]
fn to_byte(c: f32) -> u8 {
    let y = c.clamp(0.0, 1.0) * 255.0;
    (y + 0.5) as u8
}

/// The light lattices of the floor and the walls, taken out of the scratch for a frame.
struct Caches {
    floor: FloorCache,
    walls: WallCache,
}

/// Colour, whether the depth sensor sees the surface, and the surface normal.
fn shade_surface(
    scene: &Scene,
    lighting: &Lights,
    surf: Surf,
    p: [f64; 3],
    view: [f64; 3],
    caches: &mut Caches,
    scratch: &mut Scratch,
) -> (Shade, bool, [f64; 3]) {
    let emissive = |rgb: [f32; 3]| Shade {
        rgb,
        shadow: false,
        highlight: false,
        irradiance: 0.0,
    };
    let mut lattice = Lookup::NONE;
    let mut ambient_only = false;
    // Walls take their lamps from their tiles and need no grid cell.
    let cell = match surf {
        Surf::Wall { .. } => None,
        _ => scene.grid.cell_of(p[0], p[1]),
    };
    let mut lamps: &[u32] = cell.map_or(&[], |c| &scene.grid.lamps[c]);
    let (mat_idx, uv, salt, n) = match surf {
        Surf::Floor => {
            if let Some(cell) = cell {
                lattice = caches
                    .floor
                    .lookup(scene, lighting, cell, p[0], p[1], scratch);
            }
            let (floor_mat, _) = scene.zone_materials_in(cell, p[0], p[1]);
            (floor_mat, (p[0], p[1]), 11, [0.0, 0.0, 1.0])
        }
        Surf::Ceiling => {
            let (_, ceiling) = scene.zone_materials_in(cell, p[0], p[1]);
            let n = [0.0, 0.0, -1.0];
            let panels: &[u32] = cell.map_or(&[], |c| &scene.grid.panels[c]);
            let lamp_here = lighting.lamps_on
                && panels.iter().any(|&li| {
                    let l = &scene.lamps[li as usize];
                    (l.pos[0] - p[0]).abs() < LAMP_PANEL_M && (l.pos[1] - p[1]).abs() < LAMP_PANEL_M
                });
            if lamp_here {
                return (emissive([0.98, 0.98, 0.95]), true, n);
            }
            // No lamp above it and the sun below it: ambient light only.
            ambient_only = scene.lamp_top <= p[2];
            (ceiling, (p[0], p[1]), 13, n)
        }
        Surf::Wall { wi, hit, surface } => {
            let wall = &scene.walls[wi as usize];
            let n = [hit.normal[0], hit.normal[1], 0.0];
            if let WallSurface::Window(m) = surface {
                let a = scene.materials[m as usize].albedo;
                return (emissive(a), false, n);
            }
            (lattice, lamps) =
                caches
                    .walls
                    .lookup(scene, lighting, wi as usize, hit.left, hit.s, p[2], scratch);
            match surface {
                WallSurface::ClosedDoor(m) => (m, (hit.s, p[2]), u64::from(wi) * 2 + 1, n),
                _ => (
                    wall.material_at(hit.s, p[2], hit.left),
                    (hit.s, p[2]),
                    u64::from(wi) * 2 + u64::from(hit.left),
                    n,
                ),
            }
        }
        Surf::Side { pi, hit } => {
            let part = &scene.parts[pi as usize];
            (
                part.material,
                (hit.s, p[2]),
                u64::from(part.object_id) * 3,
                [hit.normal[0], hit.normal[1], 0.0],
            )
        }
        Surf::Cap { pi, top } => {
            let part = &scene.parts[pi as usize];
            let n = if top {
                [0.0, 0.0, 1.0]
            } else {
                [0.0, 0.0, -1.0]
            };
            (
                part.material,
                (p[0], p[1]),
                u64::from(part.object_id) * 3 + 1,
                n,
            )
        }
    };
    let mat = &scene.materials[mat_idx as usize];
    let albedo = mat.albedo_at(
        uv.0,
        uv.1,
        salt.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ u64::from(mat_idx),
        &mut scratch.texture,
    );
    let sp = SurfacePoint { p, n, view };
    let shaded = match lattice.light {
        _ if ambient_only => finish(scene, albedo, Direct::default(), [0.0; 2]),
        Some(light) => shade_from_lattice(
            scene,
            lighting,
            &sp,
            mat_idx,
            albedo,
            lamps,
            lattice.known,
            light,
        ),
        None => shade(
            scene,
            lighting,
            &sp,
            mat_idx,
            albedo,
            lamps,
            lattice.known,
            scratch,
        ),
    };
    (shaded, true, n)
}
