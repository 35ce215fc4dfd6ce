//! The linearised noise model of an observed ray: how pixel, orientation and centre errors
//! move the ray relative to the true point, to first order.

use nalgebra::{DMatrix, Matrix2, Matrix3, Matrix3x2, SMatrix, Vector2, Vector3};

use super::{TriangulationError, View};
use crate::geometry::rotation::skew;

// The layout of a view's pose covariance, offered here beside the rest of the noise model.
pub use super::view::pose_covariance_from_sigmas;

/// Pixel noise assumed for an observation without a pixel covariance, px per coordinate.
pub const DEFAULT_PIXEL_SIGMA: f64 = 1.0;

/// Per-axis sigma of the rotation vector for the paper's orientation noise.
///
/// # Method
/// The protocol perturbs `R' = R exp([theta a]x)` with `a` a uniform unit axis and
/// `theta ~ N(0, s^2)`; the rotation vector `w = theta a` has `E[w] = 0` and
/// `E[w w^T] = E[theta^2] E[a a^T] = s^2 I3 / 3`, so `s / sqrt(3)` per axis. (`w` is not
/// Gaussian: `|w| = |theta|` is half-normal, not chi with 3 dof.)
///
/// # Reference
/// Nasiri, Hosseini, Moradi, section "Position Error Sensitivity" (the rotation noise of
/// the sensitivity experiments); docs/uncertainty.md.
pub fn rotation_sigma_per_axis(angle_sigma: f64) -> f64 {
    angle_sigma / 3f64.sqrt()
}

/// The first-order error model of one observed ray.
///
/// # Method
/// The observed ray starts at the given centre `c` with the given unit direction `d`; `B`
/// (3x2) is an orthonormal basis of the plane perpendicular to `d`. The residual of a point
/// `X` is its perpendicular offset from the ray, `r(X) = B^T (X - c)` (world units). At the
/// true point, at distance `rho = |X - c|`, the errors `(w, n)` of the pose and `e` of the
/// pixel give, to first order, `r = -B^T n - rho P w - rho G e` with `P = B^T [d]x` and
/// `G = B^T R^T (I - b b^T) K^-1 [e1 e2] / |K^-1 [u, v, 1]|` (`b` the bearing). Hence
/// `S(rho) = A + rho M + rho^2 C` with `A = B^T S_nn B`, `M = P S_wn B + B^T S_nw P^T`,
/// `C = P S_ww P^T + G S_px G^T`. For isotropic sigmas `S = (sc^2 + rho^2 (sr^2 + sp^2
/// g^2)) I2` with `g ~ 1/f` near the principal point: the per-view angular variance
/// `sr^2 + sc^2 / rho^2 + sp^2 / f^2` of isotropic noise, times `rho^2` because `r` is a
/// distance rather than an angle.
///
/// # Degenerate cases
/// Non-finite, asymmetric or indefinite covariances are
/// [`TriangulationError::InvalidUncertainty`]; so is a singular `S` (no uncertainty at all).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayNoise {
    /// Index of the observation, for error messages.
    pub view: usize,
    pub origin: Vector3<f64>,
    pub direction: Vector3<f64>,
    pub basis: Matrix3x2<f64>,
    pub constant: Matrix2<f64>,
    pub linear: Matrix2<f64>,
    pub quadratic: Matrix2<f64>,
    /// For an exact pose (`constant` and `linear` zero, `S = rho^2 C`) with a regular `C`:
    /// the terms that do not depend on the point, so that the cost needs no inverse per
    /// evaluation.
    pub pixel_only: Option<PixelOnly>,
}

/// The point-independent terms of a ray whose covariance is `S(rho) = rho^2 C` (exact
/// pose): `S^-1 = C^-1 / rho^2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelOnly {
    /// `C^-1`.
    pub information: Matrix2<f64>,
    /// `2 B C^-1 B^T`, the Gauss-Newton Hessian of the ray's term times `rho^2`.
    pub hessian: Matrix3<f64>,
}

impl RayNoise {
    /// The model of observation `index` (its pixel covariance defaulting to
    /// [`DEFAULT_PIXEL_SIGMA`], its pose to exact).
    pub fn new(index: usize, view: &View<'_>) -> Result<Self, TriangulationError> {
        // Only given covariances are validated: the defaults are valid by construction
        // (and the eigenvalue check is most of the cost of this model).
        let pixel_covariance = match view.pixel_covariance {
            Some(covariance) => {
                validate_covariance(&covariance, index, "pixel_covariance")?;
                covariance
            }
            None => Matrix2::identity() * DEFAULT_PIXEL_SIGMA.powi(2),
        };
        if let Some(covariance) = &view.pose_covariance {
            validate_covariance(covariance, index, "pose_covariance")?;
        }
        let camera = view.camera;
        let direction = camera.direction_in_world(&view.pixel);
        let basis = perpendicular_basis(&direction);
        let b_t = basis.transpose();
        let m = camera.k_inv() * Vector3::new(view.pixel.x, view.pixel.y, 1.0);
        let bearing = m.normalize();
        let bearing_from_pixel = (Matrix3::identity() - bearing * bearing.transpose())
            * camera.k_inv().fixed_view::<3, 2>(0, 0)
            / m.norm();
        let g = b_t * camera.world_from_cam_rotation() * bearing_from_pixel;

        let pixel_term = g * pixel_covariance * g.transpose();
        let (constant, linear, quadratic) = match &view.pose_covariance {
            // Exact poses: the pose terms are zero and the covariance is the pixel term's.
            None => (Matrix2::zeros(), Matrix2::zeros(), pixel_term),
            Some(pose_covariance) => {
                let s_ww = pose_covariance.fixed_view::<3, 3>(0, 0).into_owned();
                let s_wn = pose_covariance.fixed_view::<3, 3>(0, 3).into_owned();
                let s_nn = pose_covariance.fixed_view::<3, 3>(3, 3).into_owned();
                let p = b_t * skew(&direction);
                let cross = p * s_wn * basis;
                (
                    b_t * s_nn * basis,
                    cross + cross.transpose(),
                    p * s_ww * p.transpose() + pixel_term,
                )
            }
        };
        let pixel_only = match view.pose_covariance {
            None if regular(&quadratic) => quadratic.try_inverse().map(|information| PixelOnly {
                information,
                hessian: basis * information * b_t * 2.0,
            }),
            _ => None,
        };
        Ok(Self {
            view: index,
            origin: *camera.center(),
            direction,
            basis,
            constant,
            linear,
            quadratic,
            pixel_only,
        })
    }

    /// The error of a ray left without uncertainty (singular covariance).
    pub fn singular(&self) -> TriangulationError {
        TriangulationError::InvalidUncertainty {
            view: self.view,
            field: "pixel_covariance",
            reason: "and pose covariance leave the ray without uncertainty (singular covariance)",
        }
    }

    /// Perpendicular offset `B^T (X - c)` of a point from the observed ray.
    pub fn residual(&self, point: &Vector3<f64>) -> Vector2<f64> {
        self.basis.transpose() * (point - self.origin)
    }

    /// `S(rho)`, the covariance of the residual at distance `rho` from the centre.
    pub fn covariance(&self, distance: f64) -> Matrix2<f64> {
        self.constant + self.linear * distance + self.quadratic * (distance * distance)
    }

    /// `dS / drho`.
    pub fn covariance_derivative(&self, distance: f64) -> Matrix2<f64> {
        self.linear + self.quadratic * (2.0 * distance)
    }

    /// `S(rho)^-1`; a (numerically) singular `S` is an error naming the observation.
    pub fn information(&self, distance: f64) -> Result<Matrix2<f64>, TriangulationError> {
        let s = self.covariance(distance);
        if !regular(&s) {
            return Err(self.singular());
        }
        s.try_inverse().ok_or_else(|| self.singular())
    }
}

/// A finite 2x2 covariance that is not numerically singular: `det > 1e-14 tr^2`.
fn regular(s: &Matrix2<f64>) -> bool {
    let det = s.determinant();
    det > 1e-14 * s.trace() * s.trace() && det.is_finite()
}

/// An orthonormal basis (columns) of the plane perpendicular to the unit vector `d`.
pub(crate) fn perpendicular_basis(d: &Vector3<f64>) -> Matrix3x2<f64> {
    let helper = if d.x.abs() < 0.6 {
        Vector3::x()
    } else if d.y.abs() < 0.6 {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let e1 = d.cross(&helper).normalize();
    let e2 = d.cross(&e1);
    Matrix3x2::from_columns(&[e1, e2])
}

/// Checks that a covariance is finite, symmetric and positive semi-definite.
pub(crate) fn validate_covariance<const N: usize>(
    covariance: &SMatrix<f64, N, N>,
    view: usize,
    field: &'static str,
) -> Result<(), TriangulationError> {
    let invalid = |reason| TriangulationError::InvalidUncertainty {
        view,
        field,
        reason,
    };
    if covariance.iter().any(|x| !x.is_finite()) {
        return Err(invalid("is not finite"));
    }
    let scale = covariance.amax();
    if (covariance - covariance.transpose()).amax() > 1e-9 * scale {
        return Err(invalid("is not symmetric"));
    }
    let eigenvalues =
        DMatrix::from_column_slice(N, N, covariance.as_slice()).symmetric_eigenvalues();
    if eigenvalues.iter().any(|&e| e < -1e-9 * scale) {
        return Err(invalid("is not positive semi-definite"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rotation::exp;
    use crate::geometry::{Camera, Intrinsics, Pose};
    use nalgebra::SVector;

    /// The perpendicular offset of `point` from the ray of `pixel` through `camera`, in the
    /// fixed basis `basis`: the quantity whose first-order covariance `S` models.
    fn offset(
        camera: &Camera,
        pixel: &Vector2<f64>,
        point: &Vector3<f64>,
        basis: &Matrix3x2<f64>,
    ) -> Vector2<f64> {
        let d = camera.direction_in_world(pixel);
        basis.transpose() * (Matrix3::identity() - d * d.transpose()) * (point - camera.center())
    }

    #[test]
    fn ray_covariance_matches_numerical_propagation_of_every_error_source() {
        let k = Intrinsics::new(400.0, 380.0, 320.0, 240.0);
        let rotation = exp(&Vector3::new(0.2, -0.4, 0.1));
        let camera =
            Camera::new(k, Pose::from_center(rotation, Vector3::new(1.0, -2.0, 0.5))).unwrap();
        let point = camera.center() + rotation.transpose() * Vector3::new(1.5, -0.8, 6.0);
        let pixel = camera.project(&point).unwrap();
        // A full, correlated pose covariance and an anisotropic pixel covariance.
        let root = SMatrix::<f64, 8, 8>::from_fn(|i, j| {
            ((i * 7 + j * 3) % 5) as f64 * 0.1 + if i == j { 1.0 } else { 0.0 }
        });
        let joint = root * root.transpose() * 1e-4;
        let pose_covariance = joint.fixed_view::<6, 6>(0, 0).into_owned();
        let pixel_covariance = joint.fixed_view::<2, 2>(6, 6).into_owned() * 1e4;
        let view = View::new(&camera, pixel)
            .with_pose_covariance(pose_covariance)
            .with_pixel_covariance(pixel_covariance);
        let noise = RayNoise::new(0, &view).unwrap();
        // The given camera is the true one perturbed by (w, n): R exp([w]x), c + n.
        let residual = |e: &SVector<f64, 8>| {
            let given = Camera::new(
                k,
                Pose::from_center(
                    rotation * exp(&Vector3::new(e[0], e[1], e[2])),
                    camera.center() + Vector3::new(e[3], e[4], e[5]),
                ),
            )
            .unwrap();
            offset(
                &given,
                &(pixel + Vector2::new(e[6], e[7])),
                &point,
                &noise.basis,
            )
        };
        let mut jacobian = SMatrix::<f64, 2, 8>::zeros();
        for j in 0..8 {
            let h = if j >= 6 { 1e-4 } else { 1e-7 };
            let mut e = SVector::<f64, 8>::zeros();
            e[j] = h;
            let plus = residual(&e);
            e[j] = -h;
            jacobian.set_column(j, &((plus - residual(&e)) / (2.0 * h)));
        }
        let mut input = SMatrix::<f64, 8, 8>::zeros();
        input
            .fixed_view_mut::<6, 6>(0, 0)
            .copy_from(&pose_covariance);
        input
            .fixed_view_mut::<2, 2>(6, 6)
            .copy_from(&pixel_covariance);
        let expected = jacobian * input * jacobian.transpose();
        let got = noise.covariance((point - camera.center()).norm());
        assert!(
            (got - expected).norm() < 1e-6 * expected.norm(),
            "{got} vs {expected}"
        );
    }

    #[test]
    fn protocol_rotation_noise_has_a_third_of_the_angle_variance_per_axis() {
        assert!((rotation_sigma_per_axis(0.3).powi(2) - 0.03).abs() < 1e-15);
    }

    #[test]
    fn invalid_covariances_are_rejected_with_the_field_named() {
        let camera = Camera::new(
            Intrinsics::new(300.0, 300.0, 320.0, 240.0),
            Pose::identity(),
        )
        .unwrap();
        let pixel = Vector2::new(300.0, 200.0);
        let mut asymmetric = Matrix2::identity();
        asymmetric[(0, 1)] = 0.5;
        let cases = [
            (
                View::new(&camera, pixel).with_pixel_covariance(asymmetric),
                "observation 0: pixel_covariance is not symmetric",
            ),
            (
                View::new(&camera, pixel).with_pixel_covariance(-Matrix2::identity()),
                "observation 0: pixel_covariance is not positive semi-definite",
            ),
            (
                View::new(&camera, pixel).with_pose_sigmas(f64::NAN, 0.0),
                "observation 0: pose_covariance is not finite",
            ),
        ];
        for (view, message) in cases {
            assert_eq!(RayNoise::new(0, &view).unwrap_err().to_string(), message);
        }
        let silent = RayNoise::new(3, &View::new(&camera, pixel).with_pixel_sigma(0.0)).unwrap();
        assert!(
            silent
                .information(5.0)
                .unwrap_err()
                .to_string()
                .starts_with("observation 3: pixel_covariance and pose covariance")
        );
    }
}
