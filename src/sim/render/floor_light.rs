//! Shading of a floor or wall pixel whose lattice square agrees on every light: the diffuse
//! light comes interpolated from the lattice, and only the specular term is evaluated at the
//! pixel, for the lights the lattice says reach it (lamps whose term is negligible there, see
//! `glint`, are skipped).

use super::glint::surely_faint;
use super::lattice::Known;
use super::lighting::{
    Direct, Lights, Path, SUN_SPECULAR, Shade, SurfacePoint, finish, lamp_mirror, specular,
};
use super::scene::Scene;

/// Shades point `sp` of material `mat` from the lattice's answers `known` (by slot in `lamps`)
/// and its interpolated direct light `light` (received from the lamps, received from the sun,
/// blocked).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn shade_from_lattice(
    scene: &Scene,
    lighting: &Lights,
    sp: &SurfacePoint,
    mat: u32,
    albedo: [f32; 3],
    lamps: &[u32],
    known: Known,
    light: [f64; 3],
) -> Shade {
    let (mut spec_lamps, mut spec_sun) = (0.0f64, 0.0f64);
    let (mat_idx, mat) = (mat, &scene.materials[mat as usize]);
    if mat.specular > 0.0 {
        if lighting.lamps_on {
            let (p, n, v) = (sp.p, sp.n, sp.view);
            let nv = n[0] * v[0] + n[1] * v[1] + n[2] * v[2];
            // The view direction mirrored about the normal.
            let r = [
                2.0 * nv * n[0] - v[0],
                2.0 * nv * n[1] - v[1],
                2.0 * nv * n[2] - v[2],
            ];
            let k = scene.glints.twice_cutoff(mat_idx);
            let mut lit = known.lit_slots();
            while lit != 0 {
                let slot = (lit.trailing_zeros() / 2) as usize;
                lit &= lit - 1;
                let Some(&li) = lamps.get(slot) else { break };
                let lamp = &scene.lamps[li as usize];
                let d = [lamp.pos[0] - p[0], lamp.pos[1] - p[1], lamp.pos[2] - p[2]];
                if surely_faint(k, r, d) {
                    continue;
                }
                let Some((l, strength)) = lamp_mirror(lamp, p, n) else {
                    continue;
                };
                let h = [l[0] + sp.view[0], l[1] + sp.view[1], l[2] + sp.view[2]];
                if !scene.glints.faint(mat_idx, sp.n, h) {
                    spec_lamps += specular(mat, sp, l, strength);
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
