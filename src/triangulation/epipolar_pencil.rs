use nalgebra::{Matrix3, Vector3};

use super::{RelativeRays, TriangulationError, View};
use crate::geometry::polynomial::multiply;
use crate::geometry::rotation::skew;

/// Two views reduced to Hartley and Sturm's canonical form, shared by `l2` and `l1`.
///
/// # Method
/// With `F = K1^-T [t01]x R01 K0^-1` (so that `x1^T F x0 = 0`; view 0 is Hartley-Sturm's
/// "image 1"), each observation is moved to the origin by `T_i` and each epipole is rotated
/// onto the x axis by `R_i = [[ex, ey, 0], [-ey, ex, 0], [0, 0, 1]]` (epipole scaled so that
/// `ex^2 + ey^2 = 1`, third coordinate `f_i`), giving `G = R1 T1^-T F T0^-1 R0^T`. The
/// epipoles are exact: `e0 = K0 (-R01^T t01)`, `e1 = K1 t01`. Then `G` has the form
/// `[[f0 f1 d, -f1 c, -f1 d], [-f0 b, a, b], [-f0 d, c, d]]` and the epipolar lines through
/// the pencil parameter `t` are `l0(t) = (t f0, 1, -t)` and `l1(t) = (-f1 (ct+d), at+b, ct+d)`,
/// whose squared distances to the (moved) observations are
/// `t^2 / (1 + f0^2 t^2)` and `(ct+d)^2 / ((at+b)^2 + f1^2 (ct+d)^2)`.
///
/// An epipole at infinity (purely sideways motion) is just `f_i = 0`: nothing divides by it.
///
/// # Reference
/// Hartley & Sturm, "Triangulation", CVIU 68(2) 1997, section 5; Hartley & Zisserman,
/// Multiple View Geometry, 2nd ed., algorithm 12.1.
///
/// # Degenerate cases
/// Coincident centres (`t01 = 0`) and an observation exactly at its epipole (the point on the
/// baseline) leave the pencil undefined: [`TriangulationError::Degenerate`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct EpipolarPencil {
    pub f0: f64,
    pub f1: f64,
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
    /// `T_i^-1 R_i^T`: maps canonical image coordinates back to pixels, per view.
    to_pixels: [Matrix3<f64>; 2],
    rays: RelativeRays,
    r01: Matrix3<f64>,
}

impl EpipolarPencil {
    pub fn new(views: &[View<'_>]) -> Result<Self, TriangulationError> {
        let rays = RelativeRays::new(views);
        let (p0, p1) = (
            views[0].camera.cam_from_world(),
            views[1].camera.cam_from_world(),
        );
        let r01 = p1.rotation * p0.rotation.transpose();
        let t01 = rays.t01;
        let scale = t01.norm();
        if !(scale > 1e-12 * (p0.translation.norm() + p1.translation.norm()) && scale > 0.0) {
            return Err(TriangulationError::Degenerate {
                reason: "the camera centres coincide",
            });
        }
        let t01 = t01 / scale;
        let (k0, k1) = (
            views[0].camera.intrinsics().matrix(),
            views[1].camera.intrinsics().matrix(),
        );
        let (k0_inv, k1_inv) = (views[0].camera.k_inv(), views[1].camera.k_inv());
        let essential = skew(&t01) * r01;
        let fundamental = k1_inv.transpose() * essential * k0_inv;
        let epipoles = [k0 * (-(r01.transpose() * t01)), k1 * t01];

        let mut to_pixels = [Matrix3::<f64>::identity(); 2];
        let mut f = [0.0; 2];
        for i in 0..2 {
            let (u, v) = (views[i].pixel.x, views[i].pixel.y);
            let e = epipoles[i];
            let moved = Vector3::new(e.x - u * e.z, e.y - v * e.z, e.z);
            let norm = moved.xy().norm();
            if !(norm > 1e-14 * moved.norm()) {
                return Err(TriangulationError::Degenerate {
                    reason: "an observation lies at its epipole",
                });
            }
            let (ex, ey) = (moved.x / norm, moved.y / norm);
            f[i] = moved.z / norm;
            let rotation = Matrix3::new(ex, ey, 0.0, -ey, ex, 0.0, 0.0, 0.0, 1.0);
            let translation = Matrix3::new(1.0, 0.0, u, 0.0, 1.0, v, 0.0, 0.0, 1.0);
            to_pixels[i] = translation * rotation.transpose();
        }
        // G = R1 T1^-T F T0^-1 R0^T = to_pixels[1]^T F to_pixels[0].
        let g = to_pixels[1].transpose() * fundamental * to_pixels[0];
        let g = g / g.norm();
        Ok(Self {
            f0: f[0],
            f1: f[1],
            a: g[(1, 1)],
            b: g[(1, 2)],
            c: g[(2, 1)],
            d: g[(2, 2)],
            to_pixels,
            rays,
            r01,
        })
    }

    /// Ascending coefficients of `Q(t) = (at+b)^2 + f1^2 (ct+d)^2`, the denominator of the
    /// second squared distance.
    pub fn second_denominator(&self) -> [f64; 3] {
        let (f1, a, b, c, d) = (self.f1, self.a, self.b, self.c, self.d);
        [
            b * b + f1 * f1 * d * d,
            2.0 * (a * b + f1 * f1 * c * d),
            a * a + f1 * f1 * c * c,
        ]
    }

    /// Ascending coefficients of `Q(t)^2` ([`Self::second_denominator`]).
    pub fn second_denominator_squared(&self) -> [f64; 5] {
        let q = self.second_denominator();
        let mut q2 = [0.0; 5];
        multiply(&q, &q, &mut q2);
        q2
    }

    /// `ad - bc`, the determinant of `[[a, b], [c, d]]`: the signed second distance
    /// `(ct+d) / sqrt(Q)` has the derivative `-(ad - bc)(at+b) / Q^(3/2)`.
    pub fn determinant(&self) -> f64 {
        self.a * self.d - self.b * self.c
    }

    /// Squared pixel distances of the two observations to the epipolar lines of `t`
    /// (`t = None` is `t = infinity`).
    pub fn squared_distances(&self, t: Option<f64>) -> [f64; 2] {
        let (f0, f1, a, b, c, d) = (self.f0, self.f1, self.a, self.b, self.c, self.d);
        match t {
            Some(t) => {
                let (p, q) = (a * t + b, c * t + d);
                [
                    t * t / (1.0 + f0 * f0 * t * t),
                    q * q / (p * p + f1 * f1 * q * q),
                ]
            }
            None => [1.0 / (f0 * f0), c * c / (a * a + f1 * f1 * c * c)],
        }
    }

    /// The largest `|t|` whose first squared distance `t^2 / (1 + f0^2 t^2)` is at most
    /// `squared_distance` (infinity when every `t` qualifies): `t^2 <= e / (1 - f0^2 e)`.
    ///
    /// A cost that is at least the first squared distance and that some candidate already
    /// reaches with `e` has its global minimum inside `[-bound, bound]` or at infinity; the
    /// bound is widened by a relative 1e-9 (far above the rounding of `e`) so that it
    /// cannot cut off a minimum through rounding.
    pub fn parameter_bound(&self, squared_distance: f64) -> f64 {
        let excess = 1.0 - self.f0 * self.f0 * squared_distance;
        if !(squared_distance >= 0.0 && excess > 0.0) {
            return f64::INFINITY;
        }
        let bound = (squared_distance / excess).sqrt() * (1.0 + 1e-9);
        if bound.is_finite() {
            bound
        } else {
            f64::INFINITY
        }
    }

    /// The corrected observations (feet of the perpendiculars from the observations to the
    /// epipolar lines of `t`), in homogeneous pixel coordinates with a non-negative last
    /// entry.
    pub fn corrected_pixels(&self, t: Option<f64>) -> [Vector3<f64>; 2] {
        let (f0, f1, a, b, c, d) = (self.f0, self.f1, self.a, self.b, self.c, self.d);
        let (x0, x1) = match t {
            Some(t) => {
                let (p, q) = (a * t + b, c * t + d);
                (
                    Vector3::new(t * t * f0, t, t * t * f0 * f0 + 1.0),
                    Vector3::new(f1 * q * q, -p * q, f1 * f1 * q * q + p * p),
                )
            }
            None => (
                Vector3::new(f0, 0.0, f0 * f0),
                Vector3::new(f1 * c * c, -a * c, f1 * f1 * c * c + a * a),
            ),
        };
        [self.to_pixels[0] * x0, self.to_pixels[1] * x1]
    }

    /// The world point whose projections are the corrected pixels of `t`: the two corrected
    /// rays are coplanar and are intersected in closed form (Lee & Civera, ICCV 2019,
    /// eq. 11): `z = m1 x m0`, `l0 = z.(t01 x m1) / |z|^2`, `X_cam1 = t01 + l0 m0`.
    ///
    /// # Errors
    /// [`TriangulationError::ParallelRays`] when the corrected rays are parallel (the sine
    /// of their angle below 1e-12, a point at infinity).
    pub fn point(
        &self,
        views: &[View<'_>],
        t: Option<f64>,
    ) -> Result<Vector3<f64>, TriangulationError> {
        let [x0, x1] = self.corrected_pixels(t);
        let m0 = self.r01 * (views[0].camera.k_inv() * x0).normalize();
        let m1 = (views[1].camera.k_inv() * x1).normalize();
        let z = m1.cross(&m0);
        let z2 = z.norm_squared();
        if !(z2 > 1e-24) {
            return Err(TriangulationError::ParallelRays);
        }
        let l0 = z.dot(&self.rays.t01.cross(&m1)) / z2;
        Ok(RelativeRays::to_world(views, &(self.rays.t01 + m0 * l0)))
    }
}

/// Random noisy two-view pencils for the tests of the methods built on them: rotated and
/// sideways pairs, baselines of 0.05 to 5, points 2 to 50 away, noise 0.01 to 20 px.
#[cfg(test)]
pub(crate) fn random_pencils(seed: u64, count: usize) -> Vec<EpipolarPencil> {
    use crate::geometry::{Camera, Intrinsics, Pose, rotation};
    use nalgebra::Vector2;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pencils = Vec::with_capacity(count);
    while pencils.len() < count {
        let mut unit = || {
            Vector3::new(
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
            )
        };
        let (w0, w1, dir, pt) = (unit(), unit(), unit(), unit());
        let sideways = rng.random::<f64>() < 0.1;
        let baseline = 0.05 * 100f64.powf(rng.random::<f64>());
        let depth = 2.0 + 48.0 * rng.random::<f64>();
        let sigma = 0.01 * 2000f64.powf(rng.random::<f64>());
        let focal = 300.0 + 1200.0 * rng.random::<f64>();
        let intrinsics = Intrinsics::new(focal, focal * 1.01, 320.0, 240.0);
        let (r0, r1) = if sideways {
            (nalgebra::Matrix3::identity(), nalgebra::Matrix3::identity())
        } else {
            (rotation::exp(&(w0 * 0.6)), rotation::exp(&(w1 * 0.6)))
        };
        let c1 = if sideways {
            Vector3::new(baseline, 0.0, 0.0)
        } else {
            dir.normalize() * baseline
        };
        let cameras = [
            Camera::new(intrinsics, Pose::from_center(r0, Vector3::zeros())),
            Camera::new(intrinsics, Pose::from_center(r1, c1)),
        ];
        let [Ok(cam0), Ok(cam1)] = cameras else {
            continue;
        };
        let point = r0.transpose() * (Vector3::new(pt.x, pt.y, 1.0) * depth);
        let mut noise = || Vector2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
        let (Some(x0), Some(x1)) = (cam0.project(&point), cam1.project(&point)) else {
            continue;
        };
        let views = [
            View::new(&cam0, x0 + noise() * (2.0 * sigma)),
            View::new(&cam1, x1 + noise() * (2.0 * sigma)),
        ];
        if let Ok(pencil) = EpipolarPencil::new(&views) {
            pencils.push(pencil);
        }
    }
    pencils
}
