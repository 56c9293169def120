//! Lighting: ambient, ceiling lamps and the sun through windows, with hard shadows (one shadow
//! ray per light) and Blinn-Phong highlights, plus the ground-truth masks. Each kind of light
//! has its own tint (the world's `light_colors`): a shadow is lit by the bluish ambient alone,
//! so it is darker and bluer than the sunlit or lamplit surface beside it, as in a real room.
//!
//! **Shadow mask.** A pixel is in the shadow mask when at least [`SHADOW_FRACTION`] of the
//! direct light that would reach its surface point is blocked by an occluder. A light "would
//! reach" the point when the surface faces it, the point is within its range, and its path is
//! open through the light's own structure: for a lamp, no wall stands between them (walls
//! bound a lamp's room; objects are the occluders); for the sun, the ray towards the sun leaves
//! the building through an exterior wall's window or gap before it meets the ceiling (exterior
//! walls and the ceiling shape the sun patch; objects, interior walls and closed doors are the
//! occluders). So the mask is "light that the room's own layout lets in, taken away by
//! something standing in its way" — the dark patch beside a lit patch that the §3 filter hunts.
//!
//! The mask is then reduced to the shadows one can see (`shadow_truth`): a connected patch of
//! such pixels stays only where its received light is at most [`VISIBLE_CONTRAST`] of the light
//! on the unshadowed surfaces right around it in the image. A patch whose surroundings miss the
//! same light (a sun shadow falling where the window would not have let the sun in anyway, next
//! to floor that is not sunlit either) looks exactly like them and is no shadow to anybody.
//!
//! **Highlight mask.** A pixel is in the highlight mask when the specular (Blinn-Phong) term it
//! receives, added to all three channels on a 0–1 scale in its light's tint, is at least
//! [`HIGHLIGHT_THRESHOLD`] (51 of 255 grey levels) in its weakest channel: a shift towards
//! white that the §4 filter's dark channel sees.

use super::lattice::Known;
use super::scene::{LampR, Prim, Scene, Scratch, WallSurface};
use super::shadow_memo::{Span, SunStep};
use super::texture::MaterialR;
use serde::{Deserialize, Serialize};

/// Fraction of the would-be direct light that must be blocked for the shadow mask.
pub const SHADOW_FRACTION: f64 = 0.3;
/// Largest ratio of a shadow patch's mean received irradiance to that of the unshadowed ring
/// around it for the patch to count as a visible shadow.
pub const VISIBLE_CONTRAST: f64 = 0.8;
/// Specular term (0–1 scale, per channel) from which a pixel is in the highlight mask.
pub const HIGHLIGHT_THRESHOLD: f32 = 0.2;
/// Irradiance of the sun on a surface facing it, in ambient units.
pub const SUN_INTENSITY: f64 = 1.1;
/// Brightness of a lamp's mirror image per unit lamp intensity. A reflection shows the lamp's
/// radiance, which does not fall off with distance, so the specular term has no 1/d² (it only
/// fades out towards the lamp's range).
pub const LAMP_SPECULAR: f64 = 0.3;
/// Brightness of the sun's mirror image.
pub const SUN_SPECULAR: f64 = 1.5;
/// Offset of shadow-ray origins along the normal, against self-intersection.
pub const RAY_EPS: f64 = 1e-4;

/// Where the sun stands: compass azimuth (degrees clockwise from north, +y) and elevation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SunPosition {
    pub azimuth_deg: f64,
    pub elevation_deg: f64,
}

impl SunPosition {
    /// A simple day: sunrise in the east at 6 h, 50° high in the south at noon, sunset in the
    /// west at 18 h. `None` outside daylight.
    pub fn at_time_of_day(hours: f64) -> Option<Self> {
        let phase = (hours - 6.0) / 12.0;
        if !(phase > 0.0 && phase < 1.0) {
            return None;
        }
        Some(Self {
            azimuth_deg: 90.0 + 180.0 * phase,
            elevation_deg: 50.0 * (std::f64::consts::PI * phase).sin(),
        })
    }

    /// Unit vector from a surface towards the sun (x east, y north, z up).
    pub fn direction(&self) -> [f64; 3] {
        let (az, el) = (
            self.azimuth_deg.to_radians(),
            self.elevation_deg.to_radians(),
        );
        [az.sin() * el.cos(), az.cos() * el.cos(), el.sin()]
    }
}

/// The lights of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    pub sun: Option<SunPosition>,
    pub lamps_on: bool,
}

/// The sun prepared for shadow rays: its direction, the horizontal unit vector towards it and
/// the climb per horizontal metre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunRay {
    pub dir: [f64; 3],
    pub u: [f64; 2],
    pub k: f64,
}

impl SunRay {
    /// `None` when the sun cannot shine through a window (at or below the horizon, or
    /// straight overhead).
    pub fn new(s: [f64; 3]) -> Option<Self> {
        let sh = s[0].hypot(s[1]);
        if s[2] <= 0.0 || sh < 1e-9 {
            return None;
        }
        Some(Self {
            dir: s,
            u: [s[0] / sh, s[1] / sh],
            k: s[2] / sh,
        })
    }
}

/// The lights of a frame prepared for shading: the sun's rays are set up once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lights {
    /// The sun, if it is up and can reach a window.
    pub sun: Option<SunRay>,
    pub lamps_on: bool,
}

impl From<&Lighting> for Lights {
    fn from(l: &Lighting) -> Self {
        Self {
            sun: l.sun.and_then(|s| SunRay::new(s.direction())),
            lamps_on: l.lamps_on,
        }
    }
}

/// The shaded colour of one surface point and its mask bits.
#[derive(Debug, Clone, Copy)]
pub struct Shade {
    pub rgb: [f32; 3],
    pub shadow: bool,
    pub highlight: bool,
    /// Received irradiance (ambient + lamps + sun, ambient units); 0 for emissive surfaces.
    pub irradiance: f32,
}

/// Whether the path from a point to a light is open, and what blocks it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Path {
    /// The light's structure keeps it out (a wall for lamps, the shell for the sun).
    NotReached,
    Lit,
    /// It would reach the point, but an occluder blocks it.
    Occluded,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Traces from `p` to the lamp at `l`: walls decide reach, objects occlude.
pub fn lamp_path(scene: &Scene, p: [f64; 3], l: [f64; 3], scratch: &mut Scratch) -> Path {
    let dxy = [l[0] - p[0], l[1] - p[1]];
    let rh = dxy[0].hypot(dxy[1]);
    if rh < 1e-6 {
        let inside = scene
            .parts
            .iter()
            .any(|part| part.z1 > p[2] && part.z0 < l[2] && contains(&part.shape, p));
        return if inside { Path::Occluded } else { Path::Lit };
    }
    let u = [dxy[0] / rh, dxy[1] / rh];
    let k = (l[2] - p[2]) / rh;
    let mut wall = false;
    let mut object = false;
    scene.cast2([p[0], p[1]], u, rh, scratch, &mut |h, _| {
        let Some(h) = h else { return true };
        match h.prim {
            Prim::Wall(i) => {
                if h.r_in < rh {
                    let z = p[2] + k * h.r_in;
                    if scene.walls[i as usize].surface_at(h.s, z) != WallSurface::Gap {
                        wall = true;
                        return false;
                    }
                }
            }
            Prim::Part(i) => {
                if !object && blocks_part(scene, i, p[2], k, h.r_in, h.r_out, rh) {
                    object = true;
                }
            }
        }
        true
    });
    if wall {
        Path::NotReached
    } else if object {
        Path::Occluded
    } else {
        Path::Lit
    }
}

/// [`lamp_path`] for lamp `li` of the scene, testing only the lamp's candidate occluders
/// near `p` (same answer: walls decide reach, any blocking object occludes, in any order).
/// The 2-D crossings are kept in `scratch.lamp_memo` for the next point with the same x, y.
pub fn lamp_path_indexed(scene: &Scene, li: usize, p: [f64; 3], scratch: &mut Scratch) -> Path {
    let l = scene.lamps[li].pos;
    if let Some(c) = scratch.lamp_memo.get(li, p[0], p[1]) {
        return judge_spans(scene, &c.spans, p[2], (l[2] - p[2]) / c.rh, c.rh);
    }
    let dxy = [l[0] - p[0], l[1] - p[1]];
    let rh = (dxy[0] * dxy[0] + dxy[1] * dxy[1]).sqrt();
    let candidates = match scene.lamp_index.candidates(li, p[0], p[1]) {
        Some(c) if rh >= 1e-6 => c,
        _ => return lamp_path(scene, p, l, scratch),
    };
    let u = [dxy[0] / rh, dxy[1] / rh];
    let k = (l[2] - p[2]) / rh;
    let o = [p[0], p[1]];
    let spans = scratch.lamp_memo.fill(li, p[0], p[1], rh);
    for &prim in candidates {
        let Some(h) = scene.intersect_span(prim, o, u) else {
            continue;
        };
        if h.r_out < 0.0 || h.r_in > rh {
            continue;
        }
        spans.push(Span::of(&h));
    }
    judge_spans(scene, spans, p[2], k, rh)
}

/// The path along the 2-D crossings `spans` (walls first) of a ray rising from height `z0` by
/// `k` per horizontal metre to a lamp `rh` away.
fn judge_spans(scene: &Scene, spans: &[Span], z0: f64, k: f64, rh: f64) -> Path {
    for sp in spans {
        match sp.prim {
            Prim::Wall(i) => {
                if sp.r_in < rh {
                    let z = z0 + k * sp.r_in;
                    if scene.walls[i as usize].surface_at(sp.s, z) != WallSurface::Gap {
                        return Path::NotReached;
                    }
                }
            }
            Prim::Part(i) => {
                if blocks_part(scene, i, z0, k, sp.r_in, sp.r_out, rh) {
                    return Path::Occluded;
                }
            }
        }
    }
    Path::Lit
}

/// Traces from `p` towards the sun: the first exterior-wall crossing below the ceiling decides
/// reach (window or gap: reached; solid: not), objects and interior walls before it occlude.
pub fn sun_path(scene: &Scene, p: [f64; 3], sun: &SunRay, scratch: &mut Scratch) -> Path {
    let k = sun.k;
    let r_max = (scene.ceiling - p[2]) / k;
    let mut walk = SunWalk::default();
    scene.cast2([p[0], p[1]], sun.u, r_max, scratch, &mut |h, r_exit| {
        let Some(h) = h else {
            return walk.goes_on(r_exit);
        };
        if h.r_in <= r_max {
            walk.cross(scene, &Span::of(h), p[2], k, r_max);
        }
        true
    });
    walk.path()
}

/// [`sun_path`] for a point at height 0 or more whose walk over the grid is kept in
/// `scratch.sun_memo` for the next point with the same x, y (a wall or object column): the
/// walk is recorded once, as far as a point at height 0 needs it, and replayed per height
/// with the same tests in the same order, so the answer is the same.
pub fn sun_path_memo(scene: &Scene, p: [f64; 3], sun: &SunRay, scratch: &mut Scratch) -> Path {
    // Heights below 0 would need a longer walk than the one recorded, and a walk from outside
    // the grid may skip cells before it enters.
    if p[2].is_nan() || p[2] < 0.0 || scene.grid.cell_of(p[0], p[1]).is_none() {
        return sun_path(scene, p, sun, scratch);
    }
    if !scratch.sun_memo.holds(p[0], p[1]) {
        record_sun_walk(scene, p, sun, scratch);
    }
    let r_max = (scene.ceiling - p[2]) / sun.k;
    let mut walk = SunWalk::default();
    for step in &scratch.sun_memo.steps {
        match *step {
            SunStep::Hit(sp) => {
                if sp.r_in <= r_max {
                    walk.cross(scene, &sp, p[2], sun.k, r_max);
                }
            }
            SunStep::CellEnd(r) => {
                let r_exit = r.min(r_max);
                if !walk.goes_on(r_exit) || r_exit >= r_max {
                    break;
                }
            }
        }
    }
    walk.path()
}

/// Records the sun ray's walk from (p[0], p[1]) as far as a point there at height 0 walks:
/// every crossing [`Scene::cast2`] reports and every cell end, up to where the exit found so
/// far lies within the cell just left.
fn record_sun_walk(scene: &Scene, p: [f64; 3], sun: &SunRay, scratch: &mut Scratch) {
    let reach = scene.ceiling / sun.k;
    let mut steps = std::mem::take(scratch.sun_memo.fill(p[0], p[1]));
    let mut exit = f64::INFINITY;
    scene.cast2([p[0], p[1]], sun.u, reach, scratch, &mut |h, r_exit| {
        let Some(h) = h else {
            steps.push(SunStep::CellEnd(r_exit));
            return exit > r_exit;
        };
        if let Prim::Wall(i) = h.prim
            && scene.walls[i as usize].exterior
        {
            exit = exit.min(h.r_in);
        }
        steps.push(SunStep::Hit(Span::of(h)));
        true
    });
    scratch.sun_memo.steps = steps;
}

/// What a sun shadow ray has met so far: the nearest exterior-wall crossing (and whether the
/// sun gets through there), and the nearest occluder.
#[derive(Debug, Clone, Copy)]
struct SunWalk {
    exit: Option<(f64, bool)>,
    occluded_at: f64,
}

impl Default for SunWalk {
    fn default() -> Self {
        Self {
            exit: None,
            occluded_at: f64::INFINITY,
        }
    }
}

impl SunWalk {
    /// Whether the walk must go on past a cell it leaves at `r_exit` (no exit found before).
    fn goes_on(&self, r_exit: f64) -> bool {
        self.exit.is_none_or(|(r, _)| r > r_exit)
    }

    /// Takes in a crossing by the ray rising from height `z0` by `k` per horizontal metre up
    /// to `r_max`.
    fn cross(&mut self, scene: &Scene, span: &Span, z0: f64, k: f64, r_max: f64) {
        let Span {
            prim,
            r_in,
            r_out,
            s,
        } = *span;
        match prim {
            Prim::Wall(i) => {
                let w = &scene.walls[i as usize];
                let surf = w.surface_at(s, z0 + k * r_in);
                if w.exterior {
                    let open = matches!(surf, WallSurface::Gap | WallSurface::Window(_));
                    if self.exit.is_none_or(|(r, _)| r_in < r) {
                        self.exit = Some((r_in, open));
                    }
                } else if matches!(surf, WallSurface::Solid | WallSurface::ClosedDoor(_)) {
                    self.occluded_at = self.occluded_at.min(r_in);
                }
            }
            Prim::Part(i) => {
                if blocks_part(scene, i, z0, k, r_in, r_out, r_max) {
                    self.occluded_at = self.occluded_at.min(r_in.max(0.0));
                }
            }
        }
    }

    /// The path the walk found.
    fn path(&self) -> Path {
        match self.exit {
            Some((r, true)) if self.occluded_at < r => Path::Occluded,
            Some((_, true)) => Path::Lit,
            _ => Path::NotReached,
        }
    }
}

fn contains(shape: &super::scene::Shape, p: [f64; 3]) -> bool {
    match *shape {
        super::scene::Shape::Rect { c, ex, hx, hy } => {
            let d = [p[0] - c[0], p[1] - c[1]];
            let lx = d[0] * ex[0] + d[1] * ex[1];
            let ly = -d[0] * ex[1] + d[1] * ex[0];
            lx.abs() <= hx && ly.abs() <= hy
        }
        super::scene::Shape::Circle { c, r } => (p[0] - c[0]).hypot(p[1] - c[1]) <= r,
    }
}

/// Whether the ray z(r) = z0 + k·r crosses part `i` between its 2-D entry and exit.
fn blocks_part(scene: &Scene, i: u32, z0: f64, k: f64, r_in: f64, r_out: f64, r_max: f64) -> bool {
    let part = &scene.parts[i as usize];
    let a = r_in.max(1e-9);
    let b = r_out.min(r_max);
    if b < a {
        return false;
    }
    let (za, zb) = (z0 + k * a, z0 + k * b);
    za.min(zb) <= part.z1 && za.max(zb) >= part.z0
}

/// A visible surface point: position, unit normal, unit direction towards the camera.
#[derive(Debug, Clone, Copy)]
pub struct SurfacePoint {
    pub p: [f64; 3],
    pub n: [f64; 3],
    pub view: [f64; 3],
}

/// The direct light of one lamp at a surface point, before its shadow ray.
#[derive(Debug, Clone, Copy)]
pub struct LampTerm {
    /// Unit direction towards the lamp.
    pub l: [f64; 3],
    /// Irradiance if the lamp is not blocked.
    pub e: f64,
    /// Strength of the lamp's mirror image.
    pub spec: f64,
}

/// The way from a point to a lamp that lights it: unit direction, distance and its square.
#[derive(Debug, Clone, Copy)]
struct Toward {
    l: [f64; 3],
    dist: f64,
    dist2: f64,
    nl: f64,
}

/// The way to `lamp` from `p` with normal `n`, or `None` when the lamp gives the point no
/// light (out of range, below the point, or behind the surface).
#[inline]
fn toward(lamp: &LampR, p: [f64; 3], n: [f64; 3]) -> Option<Toward> {
    let d = [lamp.pos[0] - p[0], lamp.pos[1] - p[1], lamp.pos[2] - p[2]];
    // Cheap rejections first: `down` has the sign of d[2], and beyond this squared distance
    // the rounded `dist` is surely past the range.
    let dist2 = dot(d, d);
    if d[2] <= 0.0 || dist2 > lamp.range * lamp.range * (1.0 + 1e-12) {
        return None;
    }
    // A surface facing away from the lamp gets nothing (sign of n·d, before dividing).
    if dot(n, d) <= 0.0 {
        return None;
    }
    let dist = dist2.sqrt();
    if dist >= lamp.range || dist < 1e-6 {
        return None;
    }
    let inv = 1.0 / dist;
    let l = [d[0] * inv, d[1] * inv, d[2] * inv];
    let nl = dot(n, l);
    if nl <= 0.0 || l[2] <= 0.0 {
        return None;
    }
    Some(Toward { l, dist, dist2, nl })
}

/// The light lamp `lamp` would give the point `p` with normal `n`, or `None` when it gives
/// none (out of range, below the point, or behind the surface).
#[inline]
pub fn lamp_term(lamp: &LampR, p: [f64; 3], n: [f64; 3]) -> Option<LampTerm> {
    let Toward { l, dist, dist2, nl } = toward(lamp, p, n)?;
    let x = dist / lamp.range;
    let fade = (1.0 - x * x * x * x).powi(2);
    let strength = lamp.intensity * l[2] * fade / (1.0 + dist2);
    Some(LampTerm {
        l,
        e: strength * nl,
        spec: mirror_strength(lamp, x),
    })
}

/// The direction towards `lamp` and the strength of its mirror image, where [`lamp_term`]
/// gives light (without working out the irradiance).
#[inline]
pub fn lamp_mirror(lamp: &LampR, p: [f64; 3], n: [f64; 3]) -> Option<([f64; 3], f64)> {
    let t = toward(lamp, p, n)?;
    Some((t.l, mirror_strength(lamp, t.dist / lamp.range)))
}

/// A lamp's mirror-image strength at `x` = distance / range.
#[inline]
fn mirror_strength(lamp: &LampR, x: f64) -> f64 {
    let x2 = x * x;
    LAMP_SPECULAR * lamp.intensity * (1.0 - x2 * x2 * x2 * x2)
}

/// The sun's irradiance on a surface with normal `n`, if it faces the sun.
pub fn sun_term(sun: &SunRay, n: [f64; 3]) -> Option<f64> {
    let ns = dot(n, sun.dir);
    (ns > 0.0).then_some(SUN_INTENSITY * ns)
}

/// The Blinn-Phong term of a light from unit direction `l` with mirror-image `strength`.
#[inline]
pub fn specular(mat: &MaterialR, sp: &SurfacePoint, l: [f64; 3], strength: f64) -> f64 {
    let (n, view) = (sp.n, sp.view);
    let h = [l[0] + view[0], l[1] + view[1], l[2] + view[2]];
    let len = dot(h, h).sqrt();
    let nh = if len > 0.0 { dot(n, h) / len } else { 0.0 }.max(0.0);
    f64::from(mat.specular) * mat.lobe(nh) * strength
}

/// Shades a surface point with material `mat_idx` whose albedo there is `albedo`, lit by the
/// lamps `lamps` (every lamp that can reach it). Lights whose path `known` answers (by slot in
/// `lamps`) are not traced. Lamp glints below [`super::glint::FAINT`] are left out.
#[allow(clippy::too_many_arguments)]
pub fn shade(
    scene: &Scene,
    lighting: &Lights,
    sp: &SurfacePoint,
    mat_idx: u32,
    albedo: [f32; 3],
    lamps: &[u32],
    known: Known,
    scratch: &mut Scratch,
) -> Shade {
    let mat = &scene.materials[mat_idx as usize];
    let SurfacePoint { p, n, view } = *sp;
    let origin = [
        p[0] + n[0] * RAY_EPS,
        p[1] + n[1] * RAY_EPS,
        p[2] + n[2] * RAY_EPS,
    ];
    let mut direct = Direct::default();
    let (mut spec_lamps, mut spec_sun) = (0.0f64, 0.0f64);
    let glossy = mat.specular > 0.0;
    if lighting.lamps_on {
        for (slot, &li) in lamps.iter().enumerate() {
            // A lamp known to be kept out adds nothing: no need for its term.
            let known_path = known.lamp(slot);
            if known_path == Some(Path::NotReached) {
                continue;
            }
            let Some(t) = lamp_term(&scene.lamps[li as usize], p, n) else {
                continue;
            };
            let path = known_path
                .unwrap_or_else(|| lamp_path_indexed(scene, li as usize, origin, scratch));
            match path {
                Path::Lit => {
                    direct.lamps += t.e;
                    let h = [t.l[0] + view[0], t.l[1] + view[1], t.l[2] + view[2]];
                    if glossy && !scene.glints.faint(mat_idx, n, h) {
                        spec_lamps += specular(mat, sp, t.l, t.spec);
                    }
                }
                Path::Occluded => direct.blocked += t.e,
                Path::NotReached => {}
            }
        }
    }
    if let Some(sun) = &lighting.sun
        && let Some(e) = sun_term(sun, n)
    {
        // Vertical surfaces share their 2-D shadow-ray origin down a column.
        let path = known.sun().unwrap_or_else(|| {
            if n[2] == 0.0 {
                sun_path_memo(scene, origin, sun, scratch)
            } else {
                sun_path(scene, origin, sun, scratch)
            }
        });
        match path {
            Path::Lit => {
                direct.sun += e;
                if glossy {
                    spec_sun = specular(mat, sp, sun.dir, SUN_SPECULAR);
                }
            }
            Path::Occluded => direct.blocked += e,
            Path::NotReached => {}
        }
    }
    finish(scene, albedo, direct, [spec_lamps, spec_sun])
}

/// Direct light at a surface point (irradiance, ambient units): received from the lamps and
/// from the sun, and blocked from it by occluders.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Direct {
    pub lamps: f64,
    pub sun: f64,
    pub blocked: f64,
}

/// The colour and mask bits from the direct light a point receives and misses, and its
/// specular terms of the lamps and of the sun. Each light is tinted by its colour.
#[inline]
pub fn finish(scene: &Scene, albedo: [f32; 3], direct: Direct, spec: [f64; 2]) -> Shade {
    let received = scene.ambient + direct.lamps + direct.sun;
    let total = received + direct.blocked;
    let shadow = total > 0.0 && direct.blocked >= SHADOW_FRACTION * total;
    let t = &scene.tints;
    let (a, l, s) = (scene.ambient as f32, direct.lamps as f32, direct.sun as f32);
    // Written out per channel (an array `map` here is not inlined).
    let lit = |c: usize| albedo[c] * (a * t.ambient[c] + l * t.lamps[c] + s * t.sun[c]);
    let rgb = tone([lit(0), lit(1), lit(2)]);
    let (sl, ss) = (spec[0] as f32, spec[1] as f32);
    let shine = |c: usize| sl * t.lamps[c] + ss * t.sun[c];
    let gloss = [shine(0), shine(1), shine(2)];
    Shade {
        rgb: [rgb[0] + gloss[0], rgb[1] + gloss[1], rgb[2] + gloss[2]],
        shadow,
        highlight: gloss[0].min(gloss[1]).min(gloss[2]) >= HIGHLIGHT_THRESHOLD,
        irradiance: received as f32,
    }
}

/// Compresses bright diffuse colours smoothly towards 1 with one factor for all channels, so a
/// sunlit patch keeps its hue instead of clipping to white.
#[inline]
fn tone(c: [f32; 3]) -> [f32; 3] {
    const KNEE: f32 = 0.85;
    let m = c[0].max(c[1]).max(c[2]);
    if m <= KNEE {
        return c;
    }
    let over = (m - KNEE) / (1.0 - KNEE);
    let target = KNEE + (1.0 - KNEE) * (1.0 - (-over).exp());
    let k = target / m;
    [c[0] * k, c[1] * k, c[2] * k]
}
