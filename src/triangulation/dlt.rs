use nalgebra::{Matrix4, Vector3, Vector4};

use super::centres::check_distinct_centres;
use super::two_view::PARALLEL_SINE;
use super::{Estimate, Method, TriangulationError, Triangulator, View};

/// Linear (DLT) triangulation: the homogeneous point that best satisfies the stacked
/// projection constraints in the algebraic least-squares sense.
///
/// # Method
/// Conditioning first (exact for noise-free data, a fixed re-weighting otherwise): the world
/// is centred on the mean `c` of the camera centres and scaled by their RMS spread `sigma`,
/// so view `i` has `P_i = [R_i | (R_i c + t_i) / sigma]`, and each pixel is taken in
/// normalised coordinates `(x, y) = K_i^-1 (u, v)` with its two rows
/// `r_1 = x P_3 - P_1`, `r_2 = y P_3 - P_2` scaled by `1 / sqrt(1 + x^2 + y^2)` (the rows of
/// the unit bearing's cross product). The point minimises `|A X~|^2` over `|X~| = 1`: the
/// eigenvector of the smallest eigenvalue of the symmetric `M = A^T A = sum r r^T` (4x4).
/// It is found without a general eigen-solver: the largest column of the adjugate
/// `adj(M) = sum_k (prod_{j != k} lambda_j) v_k v_k^T` (dominated by the smallest
/// eigenvalue's term), refined by two products with `adj(M)` (inverse iteration without a
/// division). The world point is `sigma X~[0:3] / X~[3] + c`. Conditioning makes the result
/// invariant to similarity transforms of the world.
///
/// # Reference
/// R. Hartley, A. Zisserman, "Multiple View Geometry", 2nd ed., section 12.2 (homogeneous
/// linear triangulation) and 4.4 (normalisation).
///
/// # Degenerate cases
/// Every centre coincident: [`TriangulationError::Degenerate`]. A point at infinity
/// (`|X~[3]| <= PARALLEL_SINE / 2 |X~|`, i.e. parallel rays) or a null space of dimension
/// above one (`adj(M) = 0`): [`TriangulationError::ParallelRays`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Dlt;

impl Triangulator for Dlt {
    fn method(&self) -> Method {
        Method::Dlt
    }

    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        check_distinct_centres(views)?;
        let (m, mean, sigma) = normal_matrix(views);
        let v = smallest_eigenvector(&m).ok_or(TriangulationError::ParallelRays)?;
        point_from_homogeneous(&v, &mean, sigma)
    }
}

/// `M = sum r r^T` over the conditioned rows, with the centring `c` and scale `sigma`.
fn normal_matrix(views: &[View<'_>]) -> (Matrix4<f64>, Vector3<f64>, f64) {
    let (mean, sigma) = conditioning(views);
    let mut m = Matrix4::zeros();
    for view in views {
        let pose = view.camera.cam_from_world();
        let r = &pose.rotation;
        let t = (r * mean + pose.translation) / sigma;
        let k_inv = view.camera.k_inv();
        let (u, v) = (view.pixel.x, view.pixel.y);
        let x = k_inv[(0, 0)] * u + k_inv[(0, 1)] * v + k_inv[(0, 2)];
        let y = k_inv[(1, 1)] * v + k_inv[(1, 2)];
        let w = 1.0 / (1.0 + x * x + y * y).sqrt();
        let p3 = Vector4::new(r[(2, 0)], r[(2, 1)], r[(2, 2)], t.z);
        let p1 = Vector4::new(r[(0, 0)], r[(0, 1)], r[(0, 2)], t.x);
        let p2 = Vector4::new(r[(1, 0)], r[(1, 1)], r[(1, 2)], t.y);
        let row1 = (p3 * x - p1) * w;
        let row2 = (p3 * y - p2) * w;
        m.ger(1.0, &row1, &row1, 1.0);
        m.ger(1.0, &row2, &row2, 1.0);
    }
    (m, mean, sigma)
}

/// Mean of the camera centres and their RMS distance to it (positive: centres distinct).
fn conditioning(views: &[View<'_>]) -> (Vector3<f64>, f64) {
    let n = views.len() as f64;
    let mean = views
        .iter()
        .fold(Vector3::zeros(), |sum, v| sum + v.camera.center())
        / n;
    let spread = views
        .iter()
        .map(|v| (v.camera.center() - mean).norm_squared())
        .sum::<f64>()
        / n;
    (mean, spread.sqrt())
}

/// `sigma X~[0:3] / X~[3] + c`, or parallel rays when `X~` is (nearly) at infinity.
fn point_from_homogeneous(
    v: &Vector4<f64>,
    mean: &Vector3<f64>,
    sigma: f64,
) -> Result<Estimate, TriangulationError> {
    if !(v.w.abs() > 0.5 * PARALLEL_SINE * v.norm()) {
        return Err(TriangulationError::ParallelRays);
    }
    Ok(Estimate::converged(v.xyz() * (sigma / v.w) + mean))
}

/// Unit eigenvector of the smallest eigenvalue of a symmetric positive semi-definite 4x4
/// matrix, from its adjugate; `None` when the adjugate vanishes (null space of dimension
/// above one) or is not finite.
pub(crate) fn smallest_eigenvector(m: &Matrix4<f64>) -> Option<Vector4<f64>> {
    let adj = adjugate(m);
    let diagonal = adj.diagonal();
    let j = diagonal.imax();
    if !(diagonal[j] > 0.0) {
        return None;
    }
    let scale = 1.0 / diagonal[j].sqrt();
    let mut v: Vector4<f64> = adj.column(j) * scale;
    for _ in 0..2 {
        let next = adj * v;
        let norm = next.norm();
        if !(norm > 0.0) || !norm.is_finite() {
            break;
        }
        v = next / norm;
    }
    let norm = v.norm();
    (norm > 0.0 && norm.is_finite()).then(|| v / norm)
}

/// The adjugate (transposed cofactor matrix) of a 4x4 matrix, from its 2x2 minors.
fn adjugate(m: &Matrix4<f64>) -> Matrix4<f64> {
    let a = |i: usize, j: usize| m[(i, j)];
    let s0 = a(0, 0) * a(1, 1) - a(1, 0) * a(0, 1);
    let s1 = a(0, 0) * a(1, 2) - a(1, 0) * a(0, 2);
    let s2 = a(0, 0) * a(1, 3) - a(1, 0) * a(0, 3);
    let s3 = a(0, 1) * a(1, 2) - a(1, 1) * a(0, 2);
    let s4 = a(0, 1) * a(1, 3) - a(1, 1) * a(0, 3);
    let s5 = a(0, 2) * a(1, 3) - a(1, 2) * a(0, 3);
    let c5 = a(2, 2) * a(3, 3) - a(3, 2) * a(2, 3);
    let c4 = a(2, 1) * a(3, 3) - a(3, 1) * a(2, 3);
    let c3 = a(2, 1) * a(3, 2) - a(3, 1) * a(2, 2);
    let c2 = a(2, 0) * a(3, 3) - a(3, 0) * a(2, 3);
    let c1 = a(2, 0) * a(3, 2) - a(3, 0) * a(2, 2);
    let c0 = a(2, 0) * a(3, 1) - a(3, 0) * a(2, 1);
    Matrix4::new(
        a(1, 1) * c5 - a(1, 2) * c4 + a(1, 3) * c3,
        -a(0, 1) * c5 + a(0, 2) * c4 - a(0, 3) * c3,
        a(3, 1) * s5 - a(3, 2) * s4 + a(3, 3) * s3,
        -a(2, 1) * s5 + a(2, 2) * s4 - a(2, 3) * s3,
        -a(1, 0) * c5 + a(1, 2) * c2 - a(1, 3) * c1,
        a(0, 0) * c5 - a(0, 2) * c2 + a(0, 3) * c1,
        -a(3, 0) * s5 + a(3, 2) * s2 - a(3, 3) * s1,
        a(2, 0) * s5 - a(2, 2) * s2 + a(2, 3) * s1,
        a(1, 0) * c4 - a(1, 1) * c2 + a(1, 3) * c0,
        -a(0, 0) * c4 + a(0, 1) * c2 - a(0, 3) * c0,
        a(3, 0) * s4 - a(3, 1) * s2 + a(3, 3) * s0,
        -a(2, 0) * s4 + a(2, 1) * s2 - a(2, 3) * s0,
        -a(1, 0) * c3 + a(1, 1) * c1 - a(1, 2) * c0,
        a(0, 0) * c3 - a(0, 1) * c1 + a(0, 2) * c0,
        -a(3, 0) * s3 + a(3, 1) * s1 - a(3, 2) * s0,
        a(2, 0) * s3 - a(2, 1) * s1 + a(2, 2) * s0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adjugate_is_determinant_times_inverse() {
        let m = Matrix4::new(
            4.0, 1.0, -2.0, 0.5, 0.3, 3.0, 1.0, -1.0, 2.0, -0.7, 5.0, 0.2, 1.0, 0.4, -0.3, 2.0,
        );
        let expected = m.try_inverse().unwrap() * m.determinant();
        assert!((adjugate(&m) - expected).norm() < 1e-12 * expected.norm());
    }

    #[test]
    fn smallest_eigenvector_of_a_rank_three_matrix_is_its_null_vector() {
        let null = Vector4::new(0.3, -0.5, 0.1, 0.8).normalize();
        let mut m = Matrix4::zeros();
        for row in [
            Vector4::new(1.0, 0.2, 0.0, 0.0),
            Vector4::new(0.0, 1.0, -0.3, 0.4),
            Vector4::new(0.5, 0.0, 1.0, 0.7),
        ] {
            let row = row - null * null.dot(&row);
            m.ger(1.0, &row, &row, 1.0);
        }
        let v = smallest_eigenvector(&m).unwrap();
        assert!(v.dot(&null).abs() > 1.0 - 1e-14, "{v}");
        assert_eq!(smallest_eigenvector(&Matrix4::zeros()), None);
    }
}
