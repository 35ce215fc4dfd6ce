//! Normalised eight-point estimation of the essential matrix (the linear baseline).

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::SfmError;

/// Fewest correspondences the eight-point method takes.
pub const EIGHT_POINT_MIN: usize = 8;

/// Essential matrix from `n >= 8` correspondences of normalised coordinates, `x1^T E x0 = 0`.
///
/// # Method
/// Each image's points are translated to their centroid and scaled to a mean distance of
/// sqrt(2) (`x' = T x`); each correspondence gives one row `kron(x1', x0')` of an `n x 9`
/// matrix `A` whose smallest right singular vector is `E'` (row-major). Then
/// `E = T1^T E' T0` and the essential constraints are imposed on `E = U diag(s1, s2, s3) V^T`
/// by replacing the singular values with `((s1 + s2) / 2, (s1 + s2) / 2, 0)`.
/// The result is scaled to unit Frobenius norm.
///
/// # Reference
/// Longuet-Higgins, Nature 293, 1981; Hartley, "In defense of the eight-point algorithm",
/// IEEE TPAMI 19(6), 1997; Hartley & Zisserman, 2nd ed., algorithm 11.1.
///
/// # Degenerate cases
/// Fewer than 8 points: [`SfmError::TooFewCorrespondences`]. Points on a critical surface
/// (e.g. all coplanar with the centres) leave a null space of dimension > 1 and an
/// arbitrary E; a zero or non-finite result gives [`SfmError::NoEssentialMatrix`].
pub fn eight_point(x0: &[Vector3<f64>], x1: &[Vector3<f64>]) -> Result<Matrix3<f64>, SfmError> {
    let n = x0.len().min(x1.len());
    if n < EIGHT_POINT_MIN {
        return Err(SfmError::TooFewCorrespondences {
            solver: "eight-point",
            needed: EIGHT_POINT_MIN,
            got: n,
        });
    }
    let (t0, t1) = (
        normalizing_transform(&x0[..n]),
        normalizing_transform(&x1[..n]),
    );
    let mut a = DMatrix::zeros(n.max(9), 9);
    for i in 0..n {
        let (p, q) = (t0 * x0[i], t1 * x1[i]);
        for r in 0..3 {
            for c in 0..3 {
                a[(i, 3 * r + c)] = q[r] * p[c];
            }
        }
    }
    let v_t = a.svd(false, true).v_t.ok_or(SfmError::NoEssentialMatrix {
        reason: "svd failed",
    })?;
    let smallest = v_t.row(8);
    let e_normalized = Matrix3::from_fn(|r, c| smallest[3 * r + c]);
    project_to_essential(&(t1.transpose() * e_normalized * t0))
}

/// The nearest essential matrix (Frobenius) to `m`, of unit norm:
/// `U diag(1, 1, 0) V^T / sqrt(2)` for `m = U D V^T`.
pub fn project_to_essential(m: &Matrix3<f64>) -> Result<Matrix3<f64>, SfmError> {
    let svd = m.svd(true, true);
    let (u, v_t) = match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => (u, v_t),
        _ => {
            return Err(SfmError::NoEssentialMatrix {
                reason: "svd failed",
            });
        }
    };
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let mut d = Vector3::zeros();
    d[order[0]] = 1.0;
    d[order[1]] = 1.0;
    let e = u * Matrix3::from_diagonal(&d) * v_t / 2f64.sqrt();
    if e.iter().all(|x| x.is_finite()) && svd.singular_values[order[1]] > 0.0 {
        Ok(e)
    } else {
        Err(SfmError::NoEssentialMatrix {
            reason: "the linear solution has rank below 2",
        })
    }
}

/// Hartley's normalisation: centroid to the origin, mean distance sqrt(2).
fn normalizing_transform(points: &[Vector3<f64>]) -> Matrix3<f64> {
    let n = points.len() as f64;
    let centroid = points.iter().fold(Vector3::zeros(), |acc, p| acc + p / p.z) / n;
    let mean_distance = points
        .iter()
        .map(|p| ((p.x / p.z - centroid.x).powi(2) + (p.y / p.z - centroid.y).powi(2)).sqrt())
        .sum::<f64>()
        / n;
    let s = if mean_distance > 0.0 {
        2f64.sqrt() / mean_distance
    } else {
        1.0
    };
    Matrix3::new(
        s,
        0.0,
        -s * centroid.x,
        0.0,
        s,
        -s * centroid.y,
        0.0,
        0.0,
        1.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rotation;

    #[test]
    fn recovers_the_essential_matrix_of_exact_correspondences() {
        let r = rotation::exp(&Vector3::new(0.1, -0.3, 0.05));
        let t = Vector3::new(-1.0, 0.2, 0.3).normalize();
        let truth = rotation::skew(&t) * r / 2f64.sqrt();
        let (mut x0, mut x1) = (Vec::new(), Vec::new());
        for i in 0..12 {
            let i = i as f64;
            let p = Vector3::new((1.3 * i).sin(), (0.7 * i).cos(), 4.0 + (0.9 * i).sin());
            let q = r * p + t;
            x0.push(p / p.z);
            x1.push(q / q.z);
        }
        let e = eight_point(&x0, &x1).unwrap();
        let error = (e - truth).norm().min((e + truth).norm());
        assert!(error < 1e-10, "{error}");
        assert!(matches!(
            eight_point(&x0[..7], &x1[..7]),
            Err(SfmError::TooFewCorrespondences {
                needed: 8,
                got: 7,
                ..
            })
        ));
    }
}
