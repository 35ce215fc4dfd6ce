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
/// wins, and the point is the intersection of the corrected (coplanar) rays. Only the roots
/// that can beat the kinks and infinity are isolated: with `s*` their least cost, the
/// minimum has `|t| / sqrt(1 + f0^2 t^2) <= s*`, a bounded interval of `t` (a few pixels
/// wide at pixel noise) instead of the whole line; and when a Lipschitz bound over that
/// interval proves the cheapest kink to be the global minimum (about 90 % of random noisy
/// cases), no root is isolated at all.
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
///
/// The kinks and `t = infinity` are evaluated first; their least cost `s*` bounds the first
/// distance at the minimum (`|t| / sqrt(1 + f0^2 t^2) <= s(t) <= s*`), so only the roots of
/// the stationary polynomial in [`EpipolarPencil::parameter_bound`]`(s*^2)` are isolated:
/// the same global minimum, with far fewer roots to find.
fn optimal_l1_parameter(pencil: &EpipolarPencil) -> Result<Option<f64>, TriangulationError> {
    let kink = (pencil.c != 0.0).then(|| -pencil.d / pencil.c);
    let mut best = None;
    // The kinks and infinity first: their least cost bounds where the minimum can be.
    for t in [Some(0.0)].into_iter().chain(kink.map(Some)).chain([None]) {
        keep_least(&mut best, pencil, t);
    }
    let bound = best.map_or(f64::INFINITY, |(cost, _)| {
        pencil.parameter_bound(cost * cost)
    });
    if let Some((_, Some(t))) = best
        && kink_is_global_minimum(pencil, t, bound)
    {
        return Ok(Some(t));
    }
    let polynomial = stationary_polynomial(pencil);
    let roots =
        real_roots(&polynomial, -bound, bound).map_err(|_| TriangulationError::Degenerate {
            reason: "the l1 polynomial is not finite",
        })?;
    for &t in roots.iter() {
        keep_least(&mut best, pencil, Some(t));
    }
    best.map(|(_, t)| t).ok_or(TriangulationError::Degenerate {
        reason: "no finite l1 candidate",
    })
}

/// Whether the kink `t` (`0` or `-d/c`), the cheapest of the kinks and infinity, is the
/// global minimum of the L1 cost, proven by a Lipschitz bound over `[-bound, bound]` (where
/// any cheaper `t` must lie) without isolating roots.
///
/// With `s = d0 + d1`, `|d0'| = 1 / W^(3/2) <= 1` and `|d1'| = |ad-bc| |at+b| / Q^(3/2)`:
/// - at `t = 0` (`d0 = 0`): `s(t) - s(0) >= |t| (1 / sqrt(W(bound)) - L)` with
///   `L = |ad-bc| max|at+b| / min(Q)^(3/2)` over the interval, positive when `L` is below
///   `1 / sqrt(W(bound))`;
/// - at `t = -d/c` (`d1 = 0`, `d1 = |c| |t - t_k| / sqrt(Q)`):
///   `s(t) - s(t_k) >= |t - t_k| (|c| / sqrt(max(Q)) - 1)`, positive when `|c|` exceeds
///   `sqrt(max(Q))`.
///
/// Both conditions get a relative margin of 1e-9 against rounding; `false` (search the
/// roots) whenever they do not hold or the bound is infinite.
fn kink_is_global_minimum(pencil: &EpipolarPencil, t: f64, bound: f64) -> bool {
    const MARGIN: f64 = 1.0 + 1e-9;
    if !bound.is_finite() {
        return false;
    }
    let EpipolarPencil { f0, a, b, c, .. } = *pencil;
    // Q(x) = q2 x^2 + q1 x + q0, convex: its extremes over [-bound, bound].
    let [q0, q1, q2] = pencil.second_denominator();
    let q = |x: f64| (q2 * x + q1) * x + q0;
    let q_max = q(-bound).max(q(bound));
    if t == 0.0 {
        let vertex = if q2 > 0.0 {
            (-q1 / (2.0 * q2)).clamp(-bound, bound)
        } else {
            bound
        };
        let q_min = q(vertex).min(q(-bound)).min(q(bound));
        if !(q_min > 0.0) {
            return false;
        }
        let lipschitz = pencil.determinant().abs() * (b.abs() + a.abs() * bound) / q_min.powf(1.5);
        lipschitz * MARGIN * MARGIN * (1.0 + f0 * f0 * bound * bound).sqrt() < 1.0
    } else {
        c.abs() > q_max.sqrt() * MARGIN
    }
}

/// Replaces `best` (cost, parameter) by `t` when its cost is finite and lower.
fn keep_least(best: &mut Option<(f64, Option<f64>)>, pencil: &EpipolarPencil, t: Option<f64>) {
    let cost = l1_cost(pencil, t);
    if cost.is_finite() && best.is_none_or(|(b, _)| cost < b) {
        *best = Some((cost, t));
    }
}

/// Ascending coefficients of `Q^3 - (ad-bc)^2 (at+b)^2 W^3`.
fn stationary_polynomial(pencil: &EpipolarPencil) -> [f64; 9] {
    let EpipolarPencil { f0, a, b, .. } = *pencil;
    let q = pencil.second_denominator();
    let q2 = pencil.second_denominator_squared();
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
    let det = pencil.determinant();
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
    fn the_bounded_root_search_finds_the_minimum_of_the_search_over_the_whole_line() {
        let (mut bounded_fewer, mut proven_at_kink) = (0, 0);
        for (case, pencil) in super::super::epipolar_pencil::random_pencils(11, 20_000)
            .iter()
            .enumerate()
        {
            let all = real_roots(
                &stationary_polynomial(pencil),
                f64::NEG_INFINITY,
                f64::INFINITY,
            )
            .unwrap();
            let kink = (pencil.c != 0.0).then(|| -pencil.d / pencil.c);
            let full = all
                .iter()
                .copied()
                .chain([0.0])
                .chain(kink)
                .map(|t| l1_cost(pencil, Some(t)))
                .chain([l1_cost(pencil, None)])
                .filter(|c| c.is_finite())
                .fold(f64::INFINITY, f64::min);
            let t = optimal_l1_parameter(pencil).unwrap();
            let bounded = l1_cost(pencil, t);
            assert!(
                bounded <= full * (1.0 + 1e-12) + 1e-300,
                "case {case}: bounded search {bounded:e}, whole line {full:e}"
            );
            let bound = pencil.parameter_bound(bounded * bounded);
            if all.iter().any(|r| r.abs() > bound) {
                bounded_fewer += 1;
            }
            if let Some(t) = t
                && (t == 0.0 || kink == Some(t))
                && kink_is_global_minimum(pencil, t, bound)
            {
                proven_at_kink += 1;
            }
        }
        println!(
            "bound prunes roots in {bounded_fewer}, a kink is proven in {proven_at_kink} of 20000"
        );
        // The bound must prune, and the kink proof must spare most searches.
        assert!(bounded_fewer > 10_000, "pruned in {bounded_fewer} of 20000");
        assert!(
            proven_at_kink > 10_000,
            "kink proven in {proven_at_kink} of 20000"
        );
    }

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
