//! Selection of the essential-matrix solver used by the estimators.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::{SfmError, eight_point::EIGHT_POINT_MIN, five_point::FIVE_POINT_MIN};

/// Which minimal / non-minimal solver fits essential matrices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EssentialSolver {
    /// Nister's five-point method: minimal with 5 correspondences (up to 10 solutions),
    /// least-squares null space with more.
    #[default]
    FivePoint,
    /// Normalised eight-point (linear, 8 or more correspondences).
    EightPoint,
}

impl EssentialSolver {
    /// Correspondences in a minimal sample.
    pub fn sample_size(self) -> usize {
        match self {
            EssentialSolver::FivePoint => FIVE_POINT_MIN,
            EssentialSolver::EightPoint => EIGHT_POINT_MIN,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            EssentialSolver::FivePoint => "five-point",
            EssentialSolver::EightPoint => "eight-point",
        }
    }

    /// Every essential matrix the solver returns for these correspondences (normalised
    /// coordinates, `x1^T E x0 = 0`), each of unit Frobenius norm.
    pub fn solve(
        self,
        x0: &[Vector3<f64>],
        x1: &[Vector3<f64>],
    ) -> Result<Vec<Matrix3<f64>>, SfmError> {
        match self {
            EssentialSolver::FivePoint => super::five_point::five_point(x0, x1),
            EssentialSolver::EightPoint => super::eight_point::eight_point(x0, x1).map(|e| vec![e]),
        }
    }
}
