//! Relative pose from an essential matrix: the four decompositions, resolved by cheirality.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::SfmError;

/// The pose of camera 1 relative to camera 0: `x_cam1 = R x_cam0 + t`, `|t| = 1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RelativePose {
    /// `cam1_from_cam0` rotation.
    pub rotation: Matrix3<f64>,
    /// Unit translation (camera 0's centre is at `t` in camera-1 coordinates).
    pub translation: Vector3<f64>,
    /// Correspondences triangulated in front of both cameras by this decomposition.
    pub in_front: usize,
    /// Correspondences tested.
    pub tested: usize,
}

/// A candidate `(R, t)` of a decomposition.
pub type PoseCandidate = (Matrix3<f64>, Vector3<f64>);

/// The four `(R, t)` with `E ~ [t]x R`, `det R = +1`, `|t| = 1`.
///
/// # Method
/// `E = U diag(1, 1, 0) V^T` with `det U = det V = +1` (a column sign flip of `U` or `V`
/// changes only the sign of E); `W = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]`;
/// `R in {U W V^T, U W^T V^T}`, `t = +/- u3`.
///
/// # Reference
/// Hartley & Zisserman, Multiple View Geometry, 2nd ed., result 9.19.
pub fn decompose_essential(essential: &Matrix3<f64>) -> Result<[PoseCandidate; 4], SfmError> {
    let svd = essential.svd(true, true);
    let (mut u, mut v_t) = match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => (u, v_t),
        _ => {
            return Err(SfmError::NoEssentialMatrix {
                reason: "svd failed",
            });
        }
    };
    // nalgebra sorts singular values in decreasing order: the null vector is column 2.
    let smallest = svd.singular_values.imin();
    if smallest != 2 {
        u.swap_columns(smallest, 2);
        v_t.swap_rows(smallest, 2);
    }
    if u.determinant() < 0.0 {
        u.column_mut(2).neg_mut();
    }
    if v_t.determinant() < 0.0 {
        v_t.row_mut(2).neg_mut();
    }
    let w = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let r1 = u * w * v_t;
    let r2 = u * w.transpose() * v_t;
    let t: Vector3<f64> = u.column(2).into_owned();
    Ok([(r1, t), (r1, -t), (r2, t), (r2, -t)])
}

/// Depths `(l0, l1)` of the least-squares intersection of the rays `l0 R x0` and `l1 x1 - t`
/// (both in camera-1 coordinates, `l1 x1 = l0 R x0 + t`), or `None` for parallel rays.
///
/// # Method
/// Crossing `l1 x1 - l0 m = t` (`m = R x0`) with `x1` and with `m`:
/// `l0 = -(x1 x t).(x1 x m) / |x1 x m|^2`, `l1 = (t x m).(x1 x m) / |x1 x m|^2`.
pub fn ray_depths(
    rotation: &Matrix3<f64>,
    translation: &Vector3<f64>,
    x0: &Vector3<f64>,
    x1: &Vector3<f64>,
) -> Option<(f64, f64)> {
    let m = rotation * x0;
    let n = x1.cross(&m);
    let nn = n.norm_squared();
    if !(nn > 1e-24 * m.norm_squared() * x1.norm_squared()) {
        return None;
    }
    let l0 = -x1.cross(translation).dot(&n) / nn;
    let l1 = translation.cross(&m).dot(&n) / nn;
    Some((l0, l1))
}

/// Counts the correspondences (normalised coordinates) in front of both cameras.
pub fn count_in_front(
    rotation: &Matrix3<f64>,
    translation: &Vector3<f64>,
    x0: &[Vector3<f64>],
    x1: &[Vector3<f64>],
) -> usize {
    x0.iter()
        .zip(x1)
        .filter(|(p, q)| {
            ray_depths(rotation, translation, p, q).is_some_and(|(l0, l1)| l0 > 0.0 && l1 > 0.0)
        })
        .count()
}

/// The decomposition of `essential` that puts the most correspondences in front of both
/// cameras (cheirality), tested over all the given correspondences.
///
/// # Reference
/// Hartley & Zisserman, 2nd ed., section 9.6.3; Nister, TPAMI 2004, section 3.3.
///
/// # Errors
/// [`SfmError::NoPointInFront`] when no decomposition has a point in front.
pub fn relative_pose_from_essential(
    essential: &Matrix3<f64>,
    x0: &[Vector3<f64>],
    x1: &[Vector3<f64>],
) -> Result<RelativePose, SfmError> {
    let candidates = decompose_essential(essential)?;
    let mut best: Option<RelativePose> = None;
    // The candidates come as (R, t), (R, -t) pairs: negating t negates both depths exactly
    // (`ray_depths` is linear in t), so one pass over the points counts both.
    for pair in candidates.chunks_exact(2) {
        let (rotation, translation) = pair[0];
        let [in_front, behind] = count_in_front_and_behind(&rotation, &translation, x0, x1);
        for ((rotation, translation), in_front) in [(pair[0], in_front), (pair[1], behind)] {
            if best.is_none_or(|b| in_front > b.in_front) {
                best = Some(RelativePose {
                    rotation,
                    translation,
                    in_front,
                    tested: x0.len().min(x1.len()),
                });
            }
        }
    }
    best.filter(|b| b.in_front > 0)
        .ok_or(SfmError::NoPointInFront)
}

/// The correspondences in front of both cameras for `(R, t)` and for `(R, -t)` (those
/// behind both for `(R, t)`), in one pass.
fn count_in_front_and_behind(
    rotation: &Matrix3<f64>,
    translation: &Vector3<f64>,
    x0: &[Vector3<f64>],
    x1: &[Vector3<f64>],
) -> [usize; 2] {
    let mut counts = [0, 0];
    for (p, q) in x0.iter().zip(x1) {
        if let Some((l0, l1)) = ray_depths(rotation, translation, p, q) {
            if l0 > 0.0 && l1 > 0.0 {
                counts[0] += 1;
            } else if l0 < 0.0 && l1 < 0.0 {
                counts[1] += 1;
            }
        }
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rotation;

    #[test]
    fn cheirality_picks_the_true_decomposition_for_either_sign_of_e() {
        let r = rotation::exp(&Vector3::new(0.2, 0.4, -0.1));
        let t = Vector3::new(0.3, -1.0, 0.5).normalize();
        let (mut x0, mut x1) = (Vec::new(), Vec::new());
        for i in 0..10 {
            let i = i as f64;
            let p = Vector3::new(i.sin(), (2.0 * i).cos(), 6.0 + i.cos());
            let q = r * p + t;
            x0.push(p / p.z);
            x1.push(q / q.z);
        }
        for sign in [1.0, -1.0] {
            let e = rotation::skew(&t) * r * sign;
            let pose = relative_pose_from_essential(&e, &x0, &x1).unwrap();
            assert!(rotation::angle_between(&pose.rotation, &r) < 1e-12);
            assert!((pose.translation - t).norm() < 1e-12);
            assert_eq!((pose.in_front, pose.tested), (10, 10));
        }
        for (rotation, translation) in decompose_essential(&(rotation::skew(&t) * r)).unwrap() {
            let [in_front, behind] = count_in_front_and_behind(&rotation, &translation, &x0, &x1);
            assert_eq!(in_front, count_in_front(&rotation, &translation, &x0, &x1));
            assert_eq!(behind, count_in_front(&rotation, &(-translation), &x0, &x1));
        }
        let (l0, l1) = ray_depths(&r, &t, &x0[0], &x1[0]).unwrap();
        let p = Vector3::new(0.0, 1.0, 7.0);
        assert!((l0 - p.z).abs() < 1e-12 && (l1 - (r * p + t).z).abs() < 1e-12);
    }
}
