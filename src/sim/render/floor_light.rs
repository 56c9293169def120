//! Shading of a floor pixel whose lattice square agrees on every light: the diffuse light comes
//! interpolated from the lattice, and only the specular term is evaluated at the pixel, for the
//! lights the lattice says reach it.

use super::floor_cache::Known;
use super::lighting::{
    Direct, Lights, Path, SUN_SPECULAR, Shade, SurfacePoint, finish, lamp_term, specular,
};
use super::scene::Scene;
use super::texture::MaterialR;

/// Shades floor point `sp` from the lattice's answers `known` and its interpolated direct light
/// `light` (received from the lamps, received from the sun, blocked).
pub fn shade_from_lattice(
    scene: &Scene,
    lighting: &Lights,
    sp: &SurfacePoint,
    mat: &MaterialR,
    albedo: [f32; 3],
    known: Known,
    light: [f64; 3],
) -> Shade {
    let (mut spec_lamps, mut spec_sun) = (0.0f64, 0.0f64);
    if mat.specular > 0.0 {
        if lighting.lamps_on
            && let Some(cell) = scene.grid.cell_of(sp.p[0], sp.p[1])
        {
            for (slot, &li) in scene.grid.lamps[cell].iter().enumerate() {
                if known.lamp(slot) != Some(Path::Lit) {
                    continue;
                }
                if let Some(t) = lamp_term(&scene.lamps[li as usize], sp.p, sp.n) {
                    spec_lamps += specular(mat, sp, t.l, t.spec);
                }
            }
        }
        if let Some(sun) = &lighting.sun
            && known.sun() == Some(Path::Lit)
        {
            spec_sun = specular(mat, sp, sun.dir, SUN_SPECULAR);
        }
    }
    let direct = Direct {
        lamps: light[0],
        sun: light[1],
        blocked: light[2],
    };
    finish(scene, albedo, direct, [spec_lamps, spec_sun])
}
