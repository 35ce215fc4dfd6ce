//! Least-squares similarity alignment of two point sets (Umeyama) and error statistics.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why two point sets could not be aligned.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AlignmentError {
    #[error("source has {source_len} points but target has {target_len}")]
    LengthMismatch {
        source_len: usize,
        target_len: usize,
    },
    #[error("weights: expected {expected} weights, got {got}")]
    WeightCount { expected: usize, got: usize },
    #[error("weights: weight {index} is negative or not finite")]
    InvalidWeight { index: usize },
    #[error("alignment needs at least 3 points with positive weight, got {got}")]
    TooFewPoints { got: usize },
    #[error("{field}: point {index} is not finite")]
    NonFinite { field: &'static str, index: usize },
    #[error("source points are collinear or coincident: the similarity is not determined")]
    Degenerate,
}

/// A similarity transform `y = s R x + t`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Similarity {
    pub scale: f64,
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Similarity {
    /// `s R x + t`.
    pub fn apply(&self, point: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * point * self.scale + self.translation
    }
}

/// Least-squares similarity from `source` to `target`: minimises
/// `sum_i w_i |target_i - (s R source_i + t)|^2` (all `w_i = 1` without weights).
///
/// # Method
/// With weighted means `mx`, `my`, `var_x = sum w_i |x_i - mx|^2 / W` and
/// `Sigma = sum w_i (y_i - my)(x_i - mx)^T / W = U D V^T`:
/// `S = diag(1, 1, sign(det U det V))`, `R = U S V^T`, `s = tr(D S) / var_x`,
/// `t = my - s R mx`. When `Sigma` is well conditioned with `det Sigma > 0` (then `S = I`),
/// `R = U V^T` is its orthogonal polar factor, computed by a Newton iteration instead of the
/// SVD (`polar_rotation`), and `tr(D) = tr(R^T Sigma)`.
///
/// # Reference
/// Umeyama, "Least-squares estimation of transformation parameters between two point
/// patterns", IEEE TPAMI 13(4), 1991, eqs. (40) to (42).
///
/// # Degenerate cases
/// Fewer than 3 weighted points, or source points on a line (rank of `Sigma` below 2, or
/// `var_x = 0`): [`AlignmentError::Degenerate`] / [`AlignmentError::TooFewPoints`].
pub fn umeyama(
    source: &[Vector3<f64>],
    target: &[Vector3<f64>],
    weights: Option<&[f64]>,
) -> Result<Similarity, AlignmentError> {
    if source.len() != target.len() {
        return Err(AlignmentError::LengthMismatch {
            source_len: source.len(),
            target_len: target.len(),
        });
    }
    for (field, points) in [("source", source), ("target", target)] {
        if let Some(index) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(AlignmentError::NonFinite { field, index });
        }
    }
    let unit = vec![1.0; source.len()];
    let weights = match weights {
        Some(w) if w.len() != source.len() => {
            return Err(AlignmentError::WeightCount {
                expected: source.len(),
                got: w.len(),
            });
        }
        Some(w) => w,
        None => &unit,
    };
    if let Some(index) = weights.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
        return Err(AlignmentError::InvalidWeight { index });
    }
    let used = weights.iter().filter(|w| **w > 0.0).count();
    if used < 3 {
        return Err(AlignmentError::TooFewPoints { got: used });
    }
    let total: f64 = weights.iter().sum();
    let mean = |points: &[Vector3<f64>]| {
        points
            .iter()
            .zip(weights)
            .fold(Vector3::zeros(), |acc, (p, w)| acc + p * *w)
            / total
    };
    let (mx, my) = (mean(source), mean(target));
    let mut sigma = Matrix3::zeros();
    let mut var_x = 0.0;
    for ((x, y), w) in source.iter().zip(target).zip(weights) {
        let (dx, dy) = (x - mx, y - my);
        sigma += dy * dx.transpose() * *w;
        var_x += dx.norm_squared() * w;
    }
    sigma /= total;
    var_x /= total;
    if !(var_x > 0.0) {
        return Err(AlignmentError::Degenerate);
    }
    if let Some(rotation) = polar_rotation(&sigma) {
        // det Sigma > 0: S = I, R = U V^T is the polar factor and tr(D) = tr(R^T Sigma).
        let scale = (rotation.transpose() * sigma).trace() / var_x;
        return Ok(Similarity {
            scale,
            rotation,
            translation: my - rotation * mx * scale,
        });
    }
    let svd = sigma.svd(true, true);
    let (u, v_t) = match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => (u, v_t),
        _ => return Err(AlignmentError::Degenerate),
    };
    let d = svd.singular_values;
    // Singular values are sorted in decreasing order; rank < 2 leaves R undetermined.
    let largest = d.max();
    if !(var_x > 0.0) || !(largest > 0.0) || d.iter().filter(|s| **s > 1e-12 * largest).count() < 2
    {
        return Err(AlignmentError::Degenerate);
    }
    let mut s = Vector3::new(1.0, 1.0, 1.0);
    if u.determinant() * v_t.determinant() < 0.0 {
        // The smallest singular value takes the sign flip.
        let smallest = d.imin();
        s[smallest] = -1.0;
    }
    let rotation = u * Matrix3::from_diagonal(&s) * v_t;
    let scale = d.dot(&s) / var_x;
    Ok(Similarity {
        scale,
        rotation,
        translation: my - rotation * mx * scale,
    })
}

/// Smallest `det(Sigma) / |Sigma|_F^3` for which [`polar_rotation`] is used (a condition
/// number of `Sigma` up to about 1e5; the SVD takes the rest, rank-deficient and reflected
/// cross-covariances among them).
const POLAR_MIN_DETERMINANT: f64 = 1e-10;

/// The orthogonal polar factor `Q` of `m = Q H` (`U V^T` of its SVD) when `m` is well
/// conditioned with a positive determinant, else `None`.
///
/// # Method
/// Higham's scaled Newton iteration `Q <- (g Q + Q^-T / g) / 2`, `g = sqrt(|Q^-1|_F /
/// |Q|_F)`, unscaled once the steps fall below 1e-3 (quadratic convergence), stopped when a
/// step is within rounding (at most 30 steps); about six steps, a fraction of a 3x3 SVD.
///
/// # Reference
/// Higham, "Computing the polar decomposition, with applications", SIAM J. Sci. Stat.
/// Comput. 7(4), 1986, section 3.
fn polar_rotation(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let norm = m.norm();
    if !(m.determinant() > POLAR_MIN_DETERMINANT * norm.powi(3)) {
        return None;
    }
    let mut q = m / norm;
    let mut scaled = true;
    for _ in 0..30 {
        let inverse_transpose = q.try_inverse()?.transpose();
        let g = if scaled {
            (inverse_transpose.norm() / q.norm()).sqrt()
        } else {
            1.0
        };
        let next = (q * g + inverse_transpose / g) * 0.5;
        let step = (next - q).norm();
        q = next;
        if step <= 8.0 * f64::EPSILON {
            return Some(q);
        }
        scaled &= step > 1e-3;
    }
    None
}

/// Mean, median, standard deviation (population, divided by `n`), minimum and maximum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    pub count: usize,
    pub mean: f64,
    pub median: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
}

impl ErrorStats {
    /// Statistics of a non-empty slice of finite values; `None` when empty or non-finite.
    pub fn from_values(values: &[f64]) -> Option<Self> {
        if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let mid = sorted.len() / 2;
        let median = if sorted.len().is_multiple_of(2) {
            (sorted[mid - 1] + sorted[mid]) / 2.0
        } else {
            sorted[mid]
        };
        Some(Self {
            count: values.len(),
            mean,
            median,
            std: var.sqrt(),
            min: sorted[0],
            max: sorted[sorted.len() - 1],
        })
    }
}

/// The similarity aligning `estimated` onto `truth`, and each point's distance to its true
/// position after alignment: `|s R x_i + t - y_i|`.
pub fn point_errors_after_alignment(
    estimated: &[Vector3<f64>],
    truth: &[Vector3<f64>],
) -> Result<(Similarity, Vec<f64>), AlignmentError> {
    let similarity = umeyama(estimated, truth, None)?;
    let errors = estimated
        .iter()
        .zip(truth)
        .map(|(x, y)| (similarity.apply(x) - y).norm())
        .collect();
    Ok((similarity, errors))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rotation;

    fn cloud() -> Vec<Vector3<f64>> {
        (0..10)
            .map(|i| {
                let i = i as f64;
                Vector3::new(i.sin() * 3.0, (1.7 * i).cos(), 0.3 * i - 1.0)
            })
            .collect()
    }

    #[test]
    fn recovers_theias_fixture_similarity() {
        // TheiaSfM alignment test: R = AngleAxis(15 deg, normalize(1, -2.7, 1.9)),
        // t = (0, 2, 2), s = 1.5.
        let rotation = rotation::from_axis_angle(&Vector3::new(1.0, -2.7, 1.9), 15f64.to_radians());
        let truth = Similarity {
            scale: 1.5,
            rotation,
            translation: Vector3::new(0.0, 2.0, 2.0),
        };
        let source = cloud();
        let target: Vec<_> = source.iter().map(|p| truth.apply(p)).collect();
        let found = umeyama(&source, &target, None).unwrap();
        assert!((found.scale - 1.5).abs() < 1e-12);
        assert!(rotation::angle_between(&found.rotation, &rotation) < 1e-12);
        assert!((found.translation - truth.translation).norm() < 1e-12);
    }

    #[test]
    fn the_polar_iteration_is_the_svd_rotation() {
        use rand::{RngExt, SeedableRng};
        use rand_chacha::ChaCha8Rng;
        // Random cross-covariances with condition up to 1e4: where the polar iteration
        // answers, its factor equals U V^T of the SVD.
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut next = || rng.random_range(-1.0..1.0);
        let (mut polar, mut declined) = (0, 0);
        for _ in 0..2000 {
            let m = Matrix3::from_fn(|_, _| next()) * 10f64.powf(3.0 * next());
            let weak = 10f64.powf(-4.0 * next().abs());
            let svd = m.svd(true, true);
            let (u, v_t) = (svd.u.unwrap(), svd.v_t.unwrap());
            let m = u * Matrix3::from_diagonal(&Vector3::new(1.0, 0.5, weak)) * v_t * m.norm();
            let reference = {
                let svd = m.svd(true, true);
                svd.u.unwrap() * svd.v_t.unwrap()
            };
            match polar_rotation(&m) {
                Some(q) => {
                    polar += 1;
                    assert!(reference.determinant() > 0.0);
                    assert!((q - reference).norm() < 1e-11 / weak, "{q} vs {reference}");
                }
                None => declined += 1,
            }
        }
        assert!(
            polar > 1000 && declined > 0,
            "{polar} polar, {declined} declined"
        );
        // Coplanar points (rank-2 Sigma) and a reflection go to the SVD.
        let flat = Matrix3::from_diagonal(&Vector3::new(2.0, 1.0, 0.0));
        assert!(polar_rotation(&flat).is_none());
        let reflected = Matrix3::from_diagonal(&Vector3::new(2.0, 1.0, -0.5));
        assert!(polar_rotation(&reflected).is_none());
    }

    #[test]
    fn zero_weights_ignore_outliers() {
        let source = cloud();
        let mut target = source.clone();
        target[3] += Vector3::new(100.0, 0.0, 0.0);
        let mut weights = vec![1.0; source.len()];
        weights[3] = 0.0;
        let found = umeyama(&source, &target, Some(&weights)).unwrap();
        assert!((found.scale - 1.0).abs() < 1e-12);
        assert!((found.rotation - Matrix3::identity()).norm() < 1e-12);
        assert!(found.translation.norm() < 1e-11);
    }

    #[test]
    fn rejects_degenerate_and_bad_input() {
        let line: Vec<_> = (0..5).map(|i| Vector3::x() * i as f64).collect();
        assert_eq!(umeyama(&line, &line, None), Err(AlignmentError::Degenerate));
        let two = &cloud()[..2];
        assert_eq!(
            umeyama(two, two, None),
            Err(AlignmentError::TooFewPoints { got: 2 })
        );
        let mut nan = cloud();
        nan[1].y = f64::NAN;
        assert_eq!(
            umeyama(&cloud(), &nan, None).unwrap_err().to_string(),
            "target: point 1 is not finite"
        );
        assert!(matches!(
            umeyama(&cloud(), &cloud(), Some(&[1.0])),
            Err(AlignmentError::WeightCount { .. })
        ));
    }

    #[test]
    fn statistics_of_known_values() {
        let stats = ErrorStats::from_values(&[4.0, 1.0, 3.0, 2.0]).unwrap();
        assert_eq!(
            (stats.mean, stats.median, stats.min, stats.max),
            (2.5, 2.5, 1.0, 4.0)
        );
        assert!((stats.std - 1.25f64.sqrt()).abs() < 1e-15);
        assert_eq!(ErrorStats::from_values(&[]), None);
        assert_eq!(
            ErrorStats::from_values(&[1.0, 7.0, 2.0]).unwrap().median,
            2.0
        );
    }
}
