//! Least-squares similarity between two point sets (Umeyama 1991): the one SVD that trajectory
//! alignment (eval) and RGB-D odometry (vision) both rest on.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// `x ↦ scale·R·x + t`, the transform found by [`fit_similarity`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    pub rotation: Rotation3<f64>,
    pub translation: Vector3<f64>,
    pub scale: f64,
    /// Fewer than two non-zero singular values (fewer than 3 points, or collinear points): the
    /// rotation is not unique. evo refuses such input; we return the SVD's answer and flag it.
    pub degenerate: bool,
}

impl Similarity {
    /// The identity transform.
    pub fn identity() -> Self {
        Self {
            rotation: Rotation3::identity(),
            translation: Vector3::zeros(),
            scale: 1.0,
            degenerate: false,
        }
    }

    /// Maps one point.
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * (p * self.scale) + self.translation
    }
}

/// The transform that best maps `src` onto `dst` (pairwise, same length, not empty) in least
/// squares, with the scale fitted too when `with_scale`. `None` when the SVD fails or the scale
/// comes out non-positive (all `src` points coincide).
pub fn fit_similarity(
    src: &[Vector3<f64>],
    dst: &[Vector3<f64>],
    with_scale: bool,
) -> Option<Similarity> {
    if src.len() != dst.len() || src.is_empty() {
        return None;
    }
    let n = src.len() as f64;
    let mean_x = src.iter().sum::<Vector3<f64>>() / n;
    let mean_y = dst.iter().sum::<Vector3<f64>>() / n;
    let sigma_x = src.iter().map(|x| (x - mean_x).norm_squared()).sum::<f64>() / n;
    let mut cov = Matrix3::zeros();
    for (x, y) in src.iter().zip(dst) {
        cov += (y - mean_y) * (x - mean_x).transpose();
    }
    cov /= n;
    let svd = cov.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let d = svd.singular_values;
    let nonzero = d.iter().filter(|&&s| s > f64::EPSILON).count();
    let mut s = Matrix3::identity();
    if u.determinant() * v_t.determinant() < 0.0 {
        s[(2, 2)] = -1.0;
    }
    let scale = if with_scale {
        (Matrix3::from_diagonal(&d) * s).trace() / sigma_x
    } else {
        1.0
    };
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    let rotation = Rotation3::from_matrix_unchecked(u * s * v_t);
    Some(Similarity {
        rotation,
        translation: mean_y - rotation * mean_x * scale,
        scale,
        degenerate: nonzero < 2,
    })
}
