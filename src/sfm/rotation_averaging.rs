//! Global rotations from relative rotations: chordal L2 averaging and its robust L1 (IRLS)
//! variant.

use nalgebra::{DMatrix, Matrix3};
use serde::{Deserialize, Serialize};

use super::SfmError;
use crate::geometry::rotation::project_to_so3;

/// A measured relative rotation `R_ij = R_j R_i^T` (`cam_j_from_cam_i`), so `R_j = R_ij R_i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeRotation {
    pub first: usize,
    pub second: usize,
    pub rotation: Matrix3<f64>,
}

/// The cost minimised by rotation averaging.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RotationAveraging {
    /// `sum |R_j - R_ij R_i|_F^2`, spectral relaxation (one symmetric eigenproblem).
    #[default]
    ChordalL2,
    /// `sum |R_j - R_ij R_i|_F` by iteratively reweighted chordal L2.
    RobustL1,
}

/// IRLS iterations of [`RotationAveraging::RobustL1`].
const IRLS_ITERATIONS: usize = 20;
/// Residual floor of the IRLS weights `1 / max(r, floor)` (keeps exact edges finite).
const IRLS_FLOOR: f64 = 1e-9;

/// Global `cam_from_world` rotations of `cameras` cameras, with the gauge `R_0 = I`.
///
/// # Method
/// Chordal L2: stacking one column of every `R_i` into `x` (length `3N`), each edge gives
/// `x_j - R_ij x_i = 0`; the three columns of the true rotations span the null space of the
/// stacked system `A`. The three eigenvectors of `A^T A` (blocks `I`, `-R_ij^T`) with the
/// smallest eigenvalues form `V` (`3N x 3`); each 3x3 block of `sqrt(N) V` (sign fixed so
/// that the determinants are positive) is projected onto SO(3) by SVD,
/// `U diag(1, 1, det(U V^T)) V^T`, and the gauge is fixed by `R_i <- R_i R_0^T`. Exact on
/// consistent input. Robust L1: weights `w_ij = 1 / max(|R_j - R_ij R_i|_F, 1e-9)`, the
/// weighted problem re-solved 20 times or until the rotations stop moving (Weiszfeld-style
/// IRLS for the sum of chordal distances).
///
/// # Reference
/// Martinec & Pajdla, "Robust rotation and translation estimation in multiview
/// reconstruction", CVPR 2007 (spectral chordal L2); Hartley, Trumpf, Dai, Li, "Rotation
/// averaging", IJCV 103, 2013; Chatterjee & Govindu, "Efficient and robust large-scale
/// rotation averaging", ICCV 2013 (L1 + IRLS).
///
/// # Degenerate cases
/// An edge naming a camera out of range, or a graph whose null space has more than three
/// dimensions (disconnected): [`SfmError::RotationAveraging`].
pub fn average_rotations(
    cameras: usize,
    edges: &[RelativeRotation],
    method: RotationAveraging,
) -> Result<Vec<Matrix3<f64>>, SfmError> {
    if edges
        .iter()
        .any(|e| e.first >= cameras || e.second >= cameras || e.first == e.second)
    {
        return Err(SfmError::RotationAveraging {
            reason: "an edge names a camera out of range or the same camera twice",
        });
    }
    if cameras < 2 || edges.is_empty() {
        return Err(SfmError::RotationAveraging {
            reason: "at least 2 cameras and one edge are needed",
        });
    }
    let mut weights = vec![1.0; edges.len()];
    let mut rotations = solve_weighted(cameras, edges, &weights)?;
    if method == RotationAveraging::RobustL1 {
        for _ in 0..IRLS_ITERATIONS {
            for (w, e) in weights.iter_mut().zip(edges) {
                let residual = (rotations[e.second] - e.rotation * rotations[e.first]).norm();
                *w = 1.0 / residual.max(IRLS_FLOOR);
            }
            let next = solve_weighted(cameras, edges, &weights)?;
            let change = next
                .iter()
                .zip(&rotations)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            rotations = next;
            if change < 1e-12 {
                break;
            }
        }
    }
    Ok(rotations)
}

/// One weighted chordal L2 solve (spectral relaxation, then projection onto SO(3)).
fn solve_weighted(
    cameras: usize,
    edges: &[RelativeRotation],
    weights: &[f64],
) -> Result<Vec<Matrix3<f64>>, SfmError> {
    let n = 3 * cameras;
    let mut m = DMatrix::<f64>::zeros(n, n);
    for (e, &w) in edges.iter().zip(weights) {
        let (i, j) = (3 * e.first, 3 * e.second);
        for d in 0..3 {
            m[(i + d, i + d)] += w;
            m[(j + d, j + d)] += w;
        }
        let mut block = m.view_mut((i, j), (3, 3));
        block -= e.rotation.transpose() * w;
        let mut block = m.view_mut((j, i), (3, 3));
        block -= e.rotation * w;
    }
    let eigen = m.symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    let largest = eigen.eigenvalues[order[n - 1]].abs().max(f64::MIN_POSITIVE);
    if n > 3 && eigen.eigenvalues[order[3]] <= 1e-10 * largest {
        return Err(SfmError::RotationAveraging {
            reason: "the relative rotations do not connect every camera",
        });
    }
    let scale = (cameras as f64).sqrt();
    let mut v = DMatrix::<f64>::zeros(n, 3);
    for (c, &k) in order[..3].iter().enumerate() {
        v.set_column(c, &eigen.eigenvectors.column(k));
    }
    let block = |v: &DMatrix<f64>, i: usize| -> Matrix3<f64> {
        v.fixed_view::<3, 3>(3 * i, 0).into_owned() * scale
    };
    let determinant_sum: f64 = (0..cameras).map(|i| block(&v, i).determinant()).sum();
    if determinant_sum < 0.0 {
        v.column_mut(2).neg_mut();
    }
    let projected: Vec<Matrix3<f64>> = (0..cameras)
        .map(|i| project_to_so3(&block(&v, i)))
        .collect();
    let gauge = projected[0].transpose();
    let mut rotations: Vec<Matrix3<f64>> = projected.iter().map(|r| r * gauge).collect();
    rotations[0] = Matrix3::identity();
    if rotations.iter().all(|r| r.iter().all(|x| x.is_finite())) {
        Ok(rotations)
    } else {
        Err(SfmError::RotationAveraging {
            reason: "the eigen-decomposition did not give finite rotations",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rotation;
    use nalgebra::Vector3;

    #[test]
    fn consistent_input_is_recovered_exactly_with_either_cost() {
        let truth: Vec<Matrix3<f64>> = (0..5)
            .map(|i| rotation::exp(&Vector3::new(0.3 * i as f64, -0.2, 0.1 * (i * i) as f64)))
            .collect();
        let truth: Vec<_> = truth.iter().map(|r| r * truth[0].transpose()).collect();
        let mut edges = Vec::new();
        for i in 0..5 {
            for j in i + 1..5 {
                edges.push(RelativeRotation {
                    first: i,
                    second: j,
                    rotation: truth[j] * truth[i].transpose(),
                });
            }
        }
        for method in [RotationAveraging::ChordalL2, RotationAveraging::RobustL1] {
            let found = average_rotations(5, &edges, method).unwrap();
            for (a, b) in found.iter().zip(&truth) {
                assert!(rotation::angle_between(a, b) < 1e-12, "{method:?}");
            }
        }
    }

    #[test]
    fn disconnected_graphs_and_bad_edges_are_errors() {
        let edge = |first, second| RelativeRotation {
            first,
            second,
            rotation: Matrix3::identity(),
        };
        assert!(
            average_rotations(4, &[edge(0, 1), edge(2, 3)], RotationAveraging::ChordalL2).is_err()
        );
        assert!(average_rotations(2, &[edge(0, 2)], RotationAveraging::ChordalL2).is_err());
    }
}
