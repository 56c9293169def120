//! Per-lamp occluder lists for shadow rays. Around each lamp a fine grid lists, per cell, every
//! primitive that could cross a segment from a point of that cell to the lamp (its bounding box
//! meets the convex hull of the cell and the lamp). A lamp shadow ray then tests only that
//! short list instead of walking the world grid; the lists are a superset of what the walk
//! would visit, and the lamp test does not depend on the order of crossings, so the result is
//! the same.

use super::num::cell_index;
use super::scene::{LampR, Prim};

/// Cell size of the per-lamp grids, metres (finer than the world grid: thinner hulls).
const CELL_M: f64 = 0.5;
/// Padding of primitive boxes, metres, so that rounding never drops a crossing.
const PAD_M: f64 = 1e-3;

/// The occluder lists around one lamp.
#[derive(Debug, Clone)]
struct LampCells {
    origin: [f64; 2],
    n: usize,
    /// Cell `iy * n + ix` owns `prims[starts[c]..starts[c + 1]]`, walls first.
    starts: Vec<u32>,
    prims: Vec<Prim>,
}

/// Occluder lists for every lamp of a scene.
#[derive(Debug, Clone, Default)]
pub struct LampIndex {
    lamps: Vec<LampCells>,
}

/// Axis-aligned box `[x0, y0, x1, y1]`.
type Aabb = [f64; 4];

impl LampIndex {
    /// Builds the lists from the primitives' boxes (`boxes[i]` for `prims[i]`).
    pub fn build(lamps: &[LampR], prims: &[(Prim, Aabb)]) -> Self {
        let lamps = lamps
            .iter()
            .map(|l| {
                let reach = l.range + 2.0 * CELL_M;
                let origin = [l.pos[0] - reach, l.pos[1] - reach];
                let n = (2.0 * reach / CELL_M).ceil() as usize;
                let lamp = [l.pos[0], l.pos[1]];
                let near: Vec<(Prim, Aabb)> = prims
                    .iter()
                    .filter(|(_, b)| {
                        overlaps(b, &[origin[0], origin[1], lamp[0] + reach, lamp[1] + reach])
                    })
                    .map(|(p, b)| (*p, [b[0] - PAD_M, b[1] - PAD_M, b[2] + PAD_M, b[3] + PAD_M]))
                    .collect();
                let mut starts = Vec::with_capacity(n * n + 1);
                let mut out = Vec::new();
                for iy in 0..n {
                    for ix in 0..n {
                        starts.push(out.len() as u32);
                        let x0 = origin[0] + ix as f64 * CELL_M;
                        let y0 = origin[1] + iy as f64 * CELL_M;
                        let cell = [x0, y0, x0 + CELL_M, y0 + CELL_M];
                        let walls_first = near
                            .iter()
                            .filter(|(p, _)| matches!(p, Prim::Wall(_)))
                            .chain(near.iter().filter(|(p, _)| matches!(p, Prim::Part(_))));
                        for (p, b) in walls_first {
                            if hull_meets_box(&cell, lamp, b) {
                                out.push(*p);
                            }
                        }
                    }
                }
                starts.push(out.len() as u32);
                LampCells {
                    origin,
                    n,
                    starts,
                    prims: out,
                }
            })
            .collect();
        Self { lamps }
    }

    /// The candidate occluders between lamp `li` and the point (x, y), walls first; `None`
    /// outside the lamp's grid.
    pub fn candidates(&self, li: usize, x: f64, y: f64) -> Option<&[Prim]> {
        let g = self.lamps.get(li)?;
        let fx = cell_index((x - g.origin[0]) / CELL_M, g.n)?;
        let fy = cell_index((y - g.origin[1]) / CELL_M, g.n)?;
        let c = fy * g.n + fx;
        Some(&g.prims[g.starts[c] as usize..g.starts[c + 1] as usize])
    }
}

fn overlaps(a: &Aabb, b: &Aabb) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

/// Whether box `b` meets the convex hull of the box `cell` and the point `l`: it meets the cell
/// or one of the four triangles spanned by `l` and a cell edge.
fn hull_meets_box(cell: &Aabb, l: [f64; 2], b: &Aabb) -> bool {
    if overlaps(cell, b) {
        return true;
    }
    let c = [
        [cell[0], cell[1]],
        [cell[2], cell[1]],
        [cell[2], cell[3]],
        [cell[0], cell[3]],
    ];
    (0..4).any(|i| triangle_meets_box([l, c[i], c[(i + 1) % 4]], b))
}

/// Separating-axis test of a triangle against an axis-aligned box.
fn triangle_meets_box(t: [[f64; 2]; 3], b: &Aabb) -> bool {
    let tb = [
        t[0][0].min(t[1][0]).min(t[2][0]),
        t[0][1].min(t[1][1]).min(t[2][1]),
        t[0][0].max(t[1][0]).max(t[2][0]),
        t[0][1].max(t[1][1]).max(t[2][1]),
    ];
    if !overlaps(&tb, b) {
        return false;
    }
    let corners = [[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]];
    for i in 0..3 {
        let a = t[i];
        let e = [t[(i + 1) % 3][0] - a[0], t[(i + 1) % 3][1] - a[1]];
        let n = [-e[1], e[0]];
        let proj = |p: [f64; 2]| n[0] * (p[0] - a[0]) + n[1] * (p[1] - a[1]);
        let other = proj(t[(i + 2) % 3]);
        if other == 0.0 {
            continue;
        }
        let all_outside = corners.iter().all(|&p| proj(p) * other.signum() < 0.0);
        if all_outside {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_behind_the_lamp_is_no_candidate_and_one_between_is() {
        let lamps = [LampR {
            pos: [0.0, 0.0, 2.95],
            intensity: 1.0,
            range: 4.0,
        }];
        let between = (Prim::Part(0), [1.9, -0.1, 2.1, 0.1]);
        let behind = (Prim::Part(1), [-2.1, -0.1, -1.9, 0.1]);
        let wall = (Prim::Wall(0), [-5.0, 3.0, 5.0, 3.0]);
        let idx = LampIndex::build(&lamps, &[between, behind, wall]);
        let c = idx.candidates(0, 3.2, 0.1).expect("inside the lamp grid");
        assert_eq!(c, &[Prim::Part(0)]);
        let c = idx.candidates(0, 0.2, 3.6).expect("inside the lamp grid");
        assert_eq!(c[0], Prim::Wall(0), "walls come first");
        assert!(idx.candidates(0, 50.0, 0.0).is_none());
    }

    #[test]
    fn the_triangle_test_separates_and_touches() {
        let t = [[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]];
        assert!(triangle_meets_box(t, &[1.0, 1.0, 1.5, 1.5]));
        assert!(!triangle_meets_box(t, &[3.0, 3.0, 3.5, 3.5]));
        assert!(
            triangle_meets_box(t, &[2.0, 2.0, 3.0, 3.0]),
            "touches the hypotenuse"
        );
    }
}
