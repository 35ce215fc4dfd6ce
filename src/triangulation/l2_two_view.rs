use nalgebra::Vector3;

use super::epipolar_pencil::EpipolarPencil;
use super::{TriangulationError, View};
use crate::geometry::polynomial::{multiply, real_roots};

/// Exact two-view L2 triangulation (Hartley-Sturm): the point with the least sum of squared
/// pixel reprojection errors.
///
/// # Method
/// In the canonical form of [`EpipolarPencil`] the cost over the pencil of epipolar planes is
/// `s(t) = t^2 / (1 + f0^2 t^2) + (ct+d)^2 / ((at+b)^2 + f1^2 (ct+d)^2)`. Its derivative
/// vanishes where the degree-6 polynomial
/// `g(t) = t ((at+b)^2 + f1^2 (ct+d)^2)^2 - (ad - bc) (1 + f0^2 t^2)^2 (at+b)(ct+d)`
/// does. `s` is evaluated at every real root of `g` (found by
/// [`crate::geometry::polynomial::real_roots`]), at `t = infinity`
/// (`s = 1/f0^2 + c^2 / (a^2 + f1^2 c^2)`) and at `t = 0`; the least wins. The roots are
/// only isolated where they can win: the first squared distance is at most `s`, so the
/// minimum has `t^2 / (1 + f0^2 t^2) <= min(s(0), s(infinity))`, a bounded interval (a few
/// pixels wide at pixel noise) instead of the whole line. The corrected observations are
/// the feet of the perpendiculars to the winning epipolar lines, and the point is the
/// intersection of their (coplanar) rays.
///
/// # Reference
/// Hartley & Sturm, "Triangulation", CVIU 68(2) 1997, section 5.2 (eq. 8 onwards);
/// Hartley & Zisserman, Multiple View Geometry, 2nd ed., algorithm 12.1.
///
/// # Degenerate cases
/// Epipole at infinity (`f0` or `f1` zero, purely sideways motion): `g` drops in degree
/// and `s(infinity)` is infinite, so it is simply not chosen; no division by `f`.
/// Coincident centres or an observation at its epipole: [`TriangulationError::Degenerate`].
/// Parallel corrected rays (a point at infinity): [`TriangulationError::ParallelRays`].
pub(crate) fn triangulate_two_view_l2(
    views: &[View<'_>],
) -> Result<Vector3<f64>, TriangulationError> {
    let pencil = EpipolarPencil::new(views)?;
    let t = optimal_parameter(&pencil)?;
    pencil.point(views, t)
}

/// The pencil parameter (`None` for infinity) of the global minimum of `s(t)`.
pub(crate) fn optimal_parameter(
    pencil: &EpipolarPencil,
) -> Result<Option<f64>, TriangulationError> {
    let cost = |t: Option<f64>| {
        let [e0, e1] = pencil.squared_distances(t);
        e0 + e1
    };
    let mut best: Option<(f64, Option<f64>)> = None;
    let keep_least = |best: &mut Option<(f64, Option<f64>)>, t: Option<f64>| {
        let value = cost(t);
        if value.is_finite() && best.is_none_or(|(b, _)| value < b) {
            *best = Some((value, t));
        }
    };
    // t = 0 and infinity first: the least of their costs bounds the first squared distance
    // at the minimum, so only the roots of g where it can lie are isolated.
    keep_least(&mut best, Some(0.0));
    keep_least(&mut best, None);
    let bound = best.map_or(f64::INFINITY, |(value, _)| pencil.parameter_bound(value));
    let polynomial = derivative_numerator(pencil);
    let roots =
        real_roots(&polynomial, -bound, bound).map_err(|_| TriangulationError::Degenerate {
            reason: "the hartley-sturm polynomial is not finite",
        })?;
    for &t in roots.iter() {
        keep_least(&mut best, Some(t));
    }
    best.map(|(_, t)| t).ok_or(TriangulationError::Degenerate {
        reason: "no finite hartley-sturm candidate",
    })
}

/// Ascending coefficients of `g(t) = t Q(t)^2 - (ad - bc) W(t)^2 (at+b)(ct+d)` with
/// `Q = (at+b)^2 + f1^2 (ct+d)^2` and `W = 1 + f0^2 t^2`.
fn derivative_numerator(pencil: &EpipolarPencil) -> [f64; 7] {
    let EpipolarPencil { f0, a, b, c, d, .. } = *pencil;
    let q2 = pencil.second_denominator_squared();
    let w2 = [1.0, 0.0, 2.0 * f0 * f0, 0.0, f0 * f0 * f0 * f0];
    let pq = [b * d, a * d + b * c, a * c];
    let mut second = [0.0; 7];
    multiply(&w2, &pq, &mut second);
    let det = pencil.determinant();
    let mut g = [0.0; 7];
    for i in 0..7 {
        let first = if (1..=5).contains(&i) { q2[i - 1] } else { 0.0 };
        g[i] = first - det * second[i];
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Camera, Intrinsics, Pose, rotation};
    use nalgebra::Vector2;

    fn camera(rotation_vector: Vector3<f64>, center: Vector3<f64>, f: f64) -> Camera {
        Camera::new(
            Intrinsics::new(f, f * 1.02, 320.0, 240.0),
            Pose::from_center(rotation::exp(&rotation_vector), center),
        )
        .unwrap()
    }

    #[test]
    fn the_bounded_root_search_finds_the_minimum_of_the_search_over_the_whole_line() {
        let cost = |pencil: &EpipolarPencil, t: Option<f64>| {
            pencil.squared_distances(t).iter().sum::<f64>()
        };
        let mut bounded_fewer = 0;
        for (case, pencil) in super::super::epipolar_pencil::random_pencils(12, 20_000)
            .iter()
            .enumerate()
        {
            let all = real_roots(
                &derivative_numerator(pencil),
                f64::NEG_INFINITY,
                f64::INFINITY,
            )
            .unwrap();
            let full = all
                .iter()
                .map(|&t| cost(pencil, Some(t)))
                .chain([cost(pencil, None)])
                .filter(|c| c.is_finite())
                .fold(f64::INFINITY, f64::min);
            let bounded = cost(pencil, optimal_parameter(pencil).unwrap());
            assert!(
                bounded <= full * (1.0 + 1e-12) + 1e-300,
                "case {case}: bounded search {bounded:e}, whole line {full:e}"
            );
            if all
                .iter()
                .any(|r| r.abs() > pencil.parameter_bound(bounded))
            {
                bounded_fewer += 1;
            }
        }
        assert!(bounded_fewer > 10_000, "pruned in {bounded_fewer} of 20000");
    }

    #[test]
    fn derivative_numerator_vanishes_where_the_cost_is_stationary() {
        let c0 = camera(
            Vector3::new(0.1, -0.2, 0.05),
            Vector3::new(-1.0, 0.2, -6.0),
            500.0,
        );
        let c1 = camera(
            Vector3::new(-0.1, 0.3, 0.0),
            Vector3::new(1.5, -0.1, -5.0),
            700.0,
        );
        let views = [
            View::new(&c0, Vector2::new(300.0, 250.0)),
            View::new(&c1, Vector2::new(340.0, 210.0)),
        ];
        let pencil = EpipolarPencil::new(&views).unwrap();
        let g = derivative_numerator(&pencil);
        let roots = real_roots(&g, f64::NEG_INFINITY, f64::INFINITY).unwrap();
        assert!(!roots.is_empty());
        let s = |t: f64| pencil.squared_distances(Some(t)).iter().sum::<f64>();
        for &t in roots.iter() {
            let h = 1e-6 * t.abs().max(1.0);
            let slope = (s(t + h) - s(t - h)) / (2.0 * h);
            assert!(
                slope.abs() < 1e-6 * s(t).max(1e-3),
                "t = {t}: slope {slope}"
            );
        }
    }

    #[test]
    fn exact_observations_give_the_true_point_even_for_sideways_motion() {
        let point = Vector3::new(0.3, -0.2, 1.0);
        // Rotated pair, then purely sideways motion with identical rotations (both
        // epipoles at infinity: f0 = f1 = 0).
        let pairs = [
            (
                camera(
                    Vector3::new(0.1, -0.2, 0.05),
                    Vector3::new(-1.0, 0.2, -6.0),
                    500.0,
                ),
                camera(
                    Vector3::new(-0.1, 0.3, 0.0),
                    Vector3::new(1.5, -0.1, -5.0),
                    700.0,
                ),
            ),
            (
                camera(Vector3::zeros(), Vector3::new(-1.0, 0.0, -6.0), 500.0),
                camera(Vector3::zeros(), Vector3::new(1.0, 0.0, -6.0), 500.0),
            ),
        ];
        for (i, (c0, c1)) in pairs.iter().enumerate() {
            let views = [
                View::new(c0, c0.project(&point).unwrap()),
                View::new(c1, c1.project(&point).unwrap()),
            ];
            let x = triangulate_two_view_l2(&views).unwrap();
            assert!((x - point).norm() < 1e-9, "pair {i}: {x}");
            let noisy = [
                View::new(c0, views[0].pixel + Vector2::new(0.7, -1.1)),
                View::new(c1, views[1].pixel + Vector2::new(-0.4, 0.9)),
            ];
            let x = triangulate_two_view_l2(&noisy).unwrap();
            assert!(
                x.iter().all(|v| v.is_finite()) && (x - point).norm() < 0.1,
                "pair {i}: {x}"
            );
        }
    }
}
