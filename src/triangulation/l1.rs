use super::epipolar_pencil::EpipolarPencil;
use super::{Estimate, Method, TriangulationError, Triangulator, View};
use crate::geometry::polynomial::{multiply, real_roots};

/// Optimal two-view L1 triangulation: the least sum of the two pixel reprojection
/// distances (Euclidean in each image, not `|du| + |dv|`).
///
/// # Method
/// In the canonical form of Hartley and Sturm (see `epipolar_pencil.rs`) the cost over the
/// pencil of epipolar planes is
/// `s(t) = |t| / sqrt(1 + f0^2 t^2) + |ct+d| / sqrt((at+b)^2 + f1^2 (ct+d)^2)`.
/// Away from its two kinks, `s'(t) = sign(t) / W^(3/2) - sign(ct+d) (ad-bc)(at+b) / Q^(3/2)`
/// with `W = 1 + f0^2 t^2` and `Q = (at+b)^2 + f1^2 (ct+d)^2`; squaring `s' = 0` gives the
/// degree-8 polynomial `Q^3 - (ad-bc)^2 (at+b)^2 W^3`. The candidates are its real roots
/// (including those the squaring adds), the kinks `t = 0` (the epipolar line through the
/// first observation: only the second point moves) and `t = -d/c` (only the first point
/// moves), and `t = infinity` (`s = 1/|f0| + |c| / sqrt(a^2 + f1^2 c^2)`); the least cost
/// wins, and the point is the intersection of the corrected (coplanar) rays.
///
/// # Reference
/// Hartley & Sturm, "Triangulation", CVIU 68(2) 1997, section 5.4 (other cost functions).
///
/// # Degenerate cases
/// As for two-view `l2`: epipoles at infinity (`f = 0`) only make the `t = infinity`
/// candidate infinite; coincident centres or an observation at its epipole give
/// [`TriangulationError::Degenerate`], parallel corrected rays
/// [`TriangulationError::ParallelRays`].
#[derive(Debug, Clone, Copy, Default)]
pub struct L1;

impl Triangulator for L1 {
    fn method(&self) -> Method {
        Method::L1
    }

    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        let pencil = EpipolarPencil::new(views)?;
        let t = optimal_l1_parameter(&pencil)?;
        pencil.point(views, t).map(Estimate::converged)
    }
}

/// The L1 cost of the pencil parameter `t` (`None` for infinity).
pub(crate) fn l1_cost(pencil: &EpipolarPencil, t: Option<f64>) -> f64 {
    let [e0, e1] = pencil.squared_distances(t);
    e0.sqrt() + e1.sqrt()
}

/// The pencil parameter of the global minimum of the L1 cost.
fn optimal_l1_parameter(pencil: &EpipolarPencil) -> Result<Option<f64>, TriangulationError> {
    let polynomial = stationary_polynomial(pencil);
    let roots = real_roots(&polynomial, f64::NEG_INFINITY, f64::INFINITY).map_err(|_| {
        TriangulationError::Degenerate {
            reason: "the l1 polynomial is not finite",
        }
    })?;
    let kink = (pencil.c != 0.0).then(|| -pencil.d / pencil.c);
    let candidates = roots
        .iter()
        .copied()
        .chain([0.0])
        .chain(kink)
        .map(Some)
        .chain([None]);
    let mut best: Option<(f64, Option<f64>)> = None;
    for t in candidates {
        let cost = l1_cost(pencil, t);
        if cost.is_finite() && best.is_none_or(|(b, _)| cost < b) {
            best = Some((cost, t));
        }
    }
    best.map(|(_, t)| t).ok_or(TriangulationError::Degenerate {
        reason: "no finite l1 candidate",
    })
}

/// Ascending coefficients of `Q^3 - (ad-bc)^2 (at+b)^2 W^3`.
fn stationary_polynomial(pencil: &EpipolarPencil) -> [f64; 9] {
    let EpipolarPencil {
        f0, f1, a, b, c, d, ..
    } = *pencil;
    let q = [
        b * b + f1 * f1 * d * d,
        2.0 * (a * b + f1 * f1 * c * d),
        a * a + f1 * f1 * c * c,
    ];
    let mut q2 = [0.0; 5];
    multiply(&q, &q, &mut q2);
    let mut q3 = [0.0; 7];
    multiply(&q2, &q, &mut q3);
    let f02 = f0 * f0;
    let w3 = [
        1.0,
        0.0,
        3.0 * f02,
        0.0,
        3.0 * f02 * f02,
        0.0,
        f02 * f02 * f02,
    ];
    let det = a * d - b * c;
    let p2 = [
        det * det * b * b,
        det * det * 2.0 * a * b,
        det * det * a * a,
    ];
    let mut second = [0.0; 9];
    multiply(&w3, &p2, &mut second);
    let mut g = [0.0; 9];
    for i in 0..9 {
        g[i] = if i < 7 { q3[i] } else { 0.0 } - second[i];
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Camera, Intrinsics, Pose, rotation};
    use nalgebra::{Vector2, Vector3};

    #[test]
    fn the_stationary_points_of_the_l1_cost_are_roots_of_the_polynomial() {
        let camera = |w: Vector3<f64>, c: Vector3<f64>| {
            Camera::new(
                Intrinsics::new(600.0, 600.0, 320.0, 240.0),
                Pose::from_center(rotation::exp(&w), c),
            )
            .unwrap()
        };
        let c0 = camera(Vector3::new(0.1, -0.2, 0.05), Vector3::new(-1.0, 0.2, -6.0));
        let c1 = camera(Vector3::new(-0.1, 0.3, 0.0), Vector3::new(1.5, -0.1, -5.0));
        let views = [
            View::new(&c0, Vector2::new(300.0, 250.0)),
            View::new(&c1, Vector2::new(350.0, 200.0)),
        ];
        let pencil = EpipolarPencil::new(&views).unwrap();
        let g = stationary_polynomial(&pencil);
        // Local minima of s found by a dense scan of t = tan(theta) are near roots of g
        // or at the kinks.
        let s = |t: f64| l1_cost(&pencil, Some(t));
        let roots = real_roots(&g, f64::NEG_INFINITY, f64::INFINITY).unwrap();
        let kinks = [0.0, -pencil.d / pencil.c];
        let n = 20000;
        let ts: Vec<f64> = (1..n)
            .map(|k| (std::f64::consts::PI * (k as f64 / n as f64 - 0.5)).tan())
            .collect();
        let mut minima = 0;
        for w in ts.windows(3) {
            if s(w[1]) < s(w[0]) && s(w[1]) < s(w[2]) {
                minima += 1;
                let near = roots
                    .iter()
                    .chain(kinks.iter())
                    .any(|&r| r >= w[0] && r <= w[2]);
                assert!(near, "local minimum near t = {} not a candidate", w[1]);
            }
        }
        assert!(minima >= 1);
    }
}
