//! Gauss-Newton point-to-line refinement with a Huber kernel, the agreement score, and the
//! information matrix of the final alignment.

use super::neighbours::NeighbourGrid;
use crate::geometry::Pose2;
use nalgebra::{Matrix3, Vector3};

/// What the refinement needs from the configuration.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RefineParams {
    pub(crate) iterations: usize,
    pub(crate) huber_m: f64,
    pub(crate) min_sigma_m: f64,
}

/// A refined pose with the information of the last linearisation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Refined {
    pub(crate) pose: Pose2,
    pub(crate) information: Matrix3<f64>,
}

/// Below this many point-to-line pairs, points without a normal are used point-to-point.
const MIN_LINE_PAIRS: usize = 20;

fn huber_weight(r: f64, k: f64) -> f64 {
    let a = r.abs();
    if a <= k { 1.0 } else { k / a }
}

/// Accumulates JᵀWJ and JᵀWr at `pose`; returns them with the weighted residual sum of squares.
fn linearise(
    grid: &NeighbourGrid,
    query: &[[f64; 2]],
    pose: &Pose2,
    huber_m: f64,
) -> (Matrix3<f64>, Vector3<f64>, f64, f64, usize) {
    let (s, c) = pose.theta.sin_cos();
    // Points whose partner has a line normal give point-to-line residuals; the others give
    // point-to-point residuals only when too few have a normal (sparse far points would
    // otherwise pin directions, e.g. along a corridor, that the geometry leaves free).
    let with_normal = query
        .iter()
        .filter(|p| {
            let q = [c * p[0] - s * p[1] + pose.x, s * p[0] + c * p[1] + pose.y];
            grid.nearest(q)
                .is_some_and(|(i, _)| grid.normal(i).is_some())
        })
        .count();
    let point_to_point = with_normal < MIN_LINE_PAIRS;
    let mut h = Matrix3::zeros();
    let mut g = Vector3::zeros();
    let (mut sq, mut wsum, mut pairs) = (0.0, 0.0, 0usize);
    for p in query {
        let (px, py) = (c * p[0] - s * p[1] + pose.x, s * p[0] + c * p[1] + pose.y);
        let Some((i, _)) = grid.nearest([px, py]) else {
            continue;
        };
        let q = grid.point(i);
        // d(R p)/dθ
        let (drx, dry) = (-s * p[0] - c * p[1], c * p[0] - s * p[1]);
        let mut add = |jx: f64, jy: f64, jt: f64, r: f64| {
            let w = huber_weight(r, huber_m);
            let j = Vector3::new(jx, jy, jt);
            h += w * j * j.transpose();
            g += w * r * j;
            sq += w * r * r;
            wsum += w;
        };
        match grid.normal(i) {
            Some(n) => {
                let r = n[0] * (px - q[0]) + n[1] * (py - q[1]);
                add(n[0], n[1], n[0] * drx + n[1] * dry, r);
            }
            None if point_to_point => {
                add(1.0, 0.0, drx, px - q[0]);
                add(0.0, 1.0, dry, py - q[1]);
            }
            None => continue,
        }
        pairs += 1;
    }
    (h, g, sq, wsum, pairs)
}

/// Refines `guess` (query frame → reference frame) by Gauss-Newton on point-to-line residuals.
/// With `hold_weak`, each step leaves out the directions whose information (of x, y and
/// lever·θ) is below that share of the strongest: they stay at the guess instead of sliding
/// on what little pins them (the ends of the mapped walls, along a wall seen alone).
pub(crate) fn refine(
    grid: &NeighbourGrid,
    query: &[[f64; 2]],
    guess: Pose2,
    params: &RefineParams,
    hold_weak: Option<f64>,
) -> Option<Refined> {
    let mut pose = guess;
    let lever_m = rms_range(query).max(0.1);
    for _ in 0..params.iterations {
        let (h, g, _, _, pairs) = linearise(grid, query, &pose, params.huber_m);
        if pairs < 3 {
            return None;
        }
        let delta = match hold_weak {
            Some(ratio) => strong_step(&h, &g, lever_m, ratio)?,
            None => {
                let damped = h + Matrix3::identity() * (1e-9 * h.trace().max(1e-12));
                damped.cholesky()?.solve(&(-g))
            }
        };
        pose = Pose2::new(pose.x + delta.x, pose.y + delta.y, pose.theta + delta.z);
        if delta.x.abs() < 1e-6 && delta.y.abs() < 1e-6 && delta.z.abs() < 1e-7 {
            break;
        }
    }
    let (h, _, sq, wsum, pairs) = linearise(grid, query, &pose, params.huber_m);
    if pairs < 3 || wsum <= 0.0 {
        return None;
    }
    let sigma2 = (sq / wsum).max(params.min_sigma_m * params.min_sigma_m);
    Some(Refined {
        pose,
        information: h / sigma2,
    })
}

/// The root mean square distance of the points from the origin: the lever that turns a
/// rotation into a displacement.
pub(crate) fn rms_range(points: &[[f64; 2]]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    (points
        .iter()
        .map(|p| p[0] * p[0] + p[1] * p[1])
        .sum::<f64>()
        / points.len() as f64)
        .sqrt()
}

/// The Gauss-Newton step −H⁺g restricted to the directions of (x, y, lever·θ) whose
/// information is at least `ratio` of the strongest; none if nothing is pinned.
fn strong_step(
    h: &Matrix3<f64>,
    g: &Vector3<f64>,
    lever_m: f64,
    ratio: f64,
) -> Option<Vector3<f64>> {
    let d = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / lever_m));
    let eigen = (d * h * d).symmetric_eigen();
    let strongest = eigen.eigenvalues.max();
    if strongest.is_nan() || strongest <= 0.0 {
        return None;
    }
    let g_scaled = d * g;
    let mut step = Vector3::zeros();
    for (i, &lambda) in eigen.eigenvalues.iter().enumerate() {
        if lambda >= ratio * strongest {
            let v = eigen.eigenvectors.column(i);
            step -= v * (v.dot(&g_scaled) / lambda);
        }
    }
    Some(d * step)
}

/// How many query points lie within `tolerance_m` of the reference (point-to-line where the
/// reference has a line normal, else point-to-point) at `pose`.
pub(crate) fn agreeing(
    grid: &NeighbourGrid,
    query: &[[f64; 2]],
    pose: &Pose2,
    tolerance_m: f64,
) -> usize {
    let (s, c) = pose.theta.sin_cos();
    query
        .iter()
        .filter(|p| {
            let (px, py) = (c * p[0] - s * p[1] + pose.x, s * p[0] + c * p[1] + pose.y);
            match grid.nearest([px, py]) {
                Some((i, d2)) => match grid.normal(i) {
                    Some(n) => {
                        let q = grid.point(i);
                        (n[0] * (px - q[0]) + n[1] * (py - q[1])).abs() <= tolerance_m
                    }
                    None => d2 <= tolerance_m * tolerance_m,
                },
                None => false,
            }
        })
        .count()
}
