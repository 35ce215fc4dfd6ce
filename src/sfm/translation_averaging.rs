//! Camera centres from pairwise translation directions, by linear least squares.

use nalgebra::{DMatrix, Vector3};

use super::{SfmError, unreached_from_first};
use crate::geometry::rotation::skew;

/// A measured direction between two camera centres in world coordinates:
/// `c_second - c_first ~ direction` (positive multiple).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CenterDirection {
    pub first: usize,
    pub second: usize,
    pub direction: Vector3<f64>,
}

/// Below this ratio of the second-smallest to the largest singular value the centres are
/// reported as undetermined.
const UNDETERMINED_RATIO: f64 = 1e-9;

/// Camera centres with the gauge `c_0 = 0` and unit scale (root-mean-square distance of the
/// other centres to camera 0 equal to 1).
///
/// # Method
/// Every edge gives `[d_ij]x (c_j - c_i) = 0` (three rows, rank 2). With `c_0 = 0` the
/// unknowns `c_1 .. c_{N-1}` form the null vector of the stacked `3E x 3(N-1)` matrix: the
/// eigenvector of its normal matrix with the smallest eigenvalue, scaled to norm
/// `sqrt(N - 1)`. Its sign is the one that makes `sum_ij d_ij . (c_j - c_i)` positive
/// (the directions point forwards).
///
/// # Reference
/// Govindu, "Combining two-view constraints for motion estimation", CVPR 2001 (the linear
/// cross-product form); Ozyesil, Voroninski, Basri, Singer, "A survey of structure from
/// motion", Acta Numerica 2017, section 3.2.
///
/// # Degenerate cases
/// Cameras not reached from camera 0 ([`SfmError::DisconnectedGraph`]); collinear
/// directions or too few edges, leaving a null space of dimension above 1
/// ([`SfmError::UndeterminedCenters`]).
pub fn centers_from_directions(
    cameras: usize,
    edges: &[CenterDirection],
) -> Result<Vec<Vector3<f64>>, SfmError> {
    if cameras < 2 {
        return Err(SfmError::TooFewCameras { got: cameras });
    }
    let unreached = unreached_from_first(cameras, edges.iter().map(|e| (e.first, e.second)));
    if !unreached.is_empty() {
        return Err(SfmError::DisconnectedGraph { unreached });
    }
    let unknowns = 3 * (cameras - 1);
    let mut normal = DMatrix::<f64>::zeros(unknowns, unknowns);
    for edge in edges {
        let norm = edge.direction.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(SfmError::UndeterminedCenters { ratio: 0.0 });
        }
        let s = skew(&(edge.direction / norm));
        let sts = s.transpose() * s;
        // Residual s (c_j - c_i): blocks +s for j, -s for i; camera 0 is fixed at 0.
        for (a, sign_a) in [(edge.second, 1.0), (edge.first, -1.0)] {
            for (b, sign_b) in [(edge.second, 1.0), (edge.first, -1.0)] {
                if a == 0 || b == 0 {
                    continue;
                }
                let mut block = normal.view_mut((3 * (a - 1), 3 * (b - 1)), (3, 3));
                block += sts * (sign_a * sign_b);
            }
        }
    }
    let eigen = normal.symmetric_eigen();
    let mut order: Vec<usize> = (0..unknowns).collect();
    order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    let largest = eigen.eigenvalues[order[unknowns - 1]].max(f64::MIN_POSITIVE);
    if unknowns > 1 {
        // Eigenvalues of the normal matrix are squared singular values.
        let ratio = (eigen.eigenvalues[order[1]].max(0.0) / largest).sqrt();
        if !(ratio > UNDETERMINED_RATIO) {
            return Err(SfmError::UndeterminedCenters { ratio });
        }
    }
    let null = eigen.eigenvectors.column(order[0]) * ((cameras - 1) as f64).sqrt();
    let mut centers = vec![Vector3::zeros(); cameras];
    for (i, center) in centers.iter_mut().enumerate().skip(1) {
        *center = Vector3::new(
            null[3 * (i - 1)],
            null[3 * (i - 1) + 1],
            null[3 * (i - 1) + 2],
        );
    }
    let forward: f64 = edges
        .iter()
        .map(|e| e.direction.dot(&(centers[e.second] - centers[e.first])))
        .sum();
    if forward < 0.0 {
        centers.iter_mut().for_each(|c| *c = -*c);
    }
    if centers.iter().all(|c| c.iter().all(|x| x.is_finite())) {
        Ok(centers)
    } else {
        Err(SfmError::UndeterminedCenters { ratio: f64::NAN })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edges_of(centers: &[Vector3<f64>], pairs: &[(usize, usize)]) -> Vec<CenterDirection> {
        pairs
            .iter()
            .map(|&(first, second)| CenterDirection {
                first,
                second,
                direction: (centers[second] - centers[first]).normalize() * 3.0,
            })
            .collect()
    }

    #[test]
    fn exact_directions_give_the_centres_up_to_the_gauge() {
        let truth = [
            Vector3::new(1.0, 2.0, 0.5),
            Vector3::new(-2.0, 0.0, 1.0),
            Vector3::new(0.5, -1.5, 2.0),
            Vector3::new(3.0, 1.0, -1.0),
        ];
        let edges = edges_of(&truth, &[(0, 1), (1, 2), (0, 2), (2, 3), (1, 3)]);
        let found = centers_from_directions(4, &edges).unwrap();
        let shifted: Vec<_> = truth.iter().map(|c| c - truth[0]).collect();
        let rms = (shifted.iter().map(|c| c.norm_squared()).sum::<f64>() / 3.0).sqrt();
        for (f, t) in found.iter().zip(&shifted) {
            assert!((f - t / rms).norm() < 1e-12, "{f} vs {}", t / rms);
        }
    }

    #[test]
    fn collinear_and_disconnected_configurations_are_errors() {
        let line = [Vector3::zeros(), Vector3::x(), Vector3::x() * 3.0];
        let edges = edges_of(&line, &[(0, 1), (1, 2), (0, 2)]);
        assert!(matches!(
            centers_from_directions(3, &edges),
            Err(SfmError::UndeterminedCenters { .. })
        ));
        let edges = edges_of(&[Vector3::zeros(), Vector3::x(), Vector3::y()], &[(0, 1)]);
        assert_eq!(
            centers_from_directions(3, &edges),
            Err(SfmError::DisconnectedGraph { unreached: vec![2] })
        );
    }
}
