use nalgebra::Vector3;

use super::linf_bisection::{BRACKET_TOLERANCE, bisect};
use super::minimax::local_minimax;
use super::ratio_cone::{RatioCone, max_ratio};
use super::{
    Certificate, Estimate, L2, Method, Optimality, TriangulationError, Triangulator, View,
};

/// Globally optimal L-infinity triangulation: the point in front of every camera with
/// the least largest pixel reprojection error (Euclidean in each view), for 2 or more
/// views.
///
/// # Method
/// Each view's error `|N X + n| / (e . X + d)` is quasi-convex, and pseudoconvex in front
/// of the camera, so a KKT point of the largest error is its global minimum. From the L2
/// point (`l2`), a local minimax search ([`local_minimax`]: SQP on the epigraph) ends with
/// that optimality test; where it fails, bisection over second-order-cone feasibility
/// ([`bisect`], Clarabel) brackets the minimum within `1e-9` relative. The point's
/// [`Optimality`] holds the value (px): `certified` (test passed), or `bisection` with
/// the bracket's `gap`.
///
/// # Reference
/// Hartley & Schaffalitzky, "L-infinity minimization in geometric reconstruction
/// problems", CVPR 2004; Kahl & Hartley, "Multiple-view geometry under the L-infinity
/// norm", PAMI 30(9) 2008; Olsson, Eriksson & Kahl, "Efficient optimization for
/// L-infinity problems using pseudoconvexity", ICCV 2007.
///
/// # Degenerate cases
/// The errors of the L2 start (coincident centres: degenerate; parallel rays). An L2
/// point behind a camera (observations no point in front explains well) is returned as
/// is, flagged `behind_camera`, `not_certified`, its cost the largest error ignoring the
/// side; so is the local point when the bisection finds no point in front within its ball.
#[derive(Debug, Clone, Copy, Default)]
pub struct Linf;

impl Triangulator for Linf {
    fn method(&self) -> Method {
        Method::Linf
    }

    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        let start = L2::default().estimate(views)?.point;
        Ok(minimax_estimate(
            views,
            start,
            RatioCone::reprojection,
            |v| v,
        ))
    }
}

/// The global minimiser of the largest ratio of `cone(view, origin)` over the views,
/// from `start`: the local search with its test, else the bisection. `cost` maps the
/// largest ratio to the reported cost.
pub(crate) fn minimax_estimate(
    views: &[View<'_>],
    start: Vector3<f64>,
    cone: impl Fn(&View<'_>, &Vector3<f64>) -> RatioCone,
    cost: impl Fn(f64) -> f64,
) -> Estimate {
    let origin = start;
    let cones: Vec<RatioCone> = views.iter().map(|v| cone(v, &origin)).collect();
    if cones.iter().any(|c| !(c.depth_at_origin > 0.0)) {
        // Behind a camera: returned as is, with its errors ignoring the side.
        let unsigned = cones
            .iter()
            .map(|c| c.numerator_at_origin.norm() / c.depth_at_origin.abs())
            .fold(0.0, f64::max);
        let estimate = Estimate::converged(start);
        return if unsigned.is_finite() {
            estimate.with_optimality(Optimality::new(Certificate::NotCertified, cost(unsigned)))
        } else {
            estimate
        };
    }
    let scale = views
        .iter()
        .map(|v| (v.camera.center() - origin).norm())
        .fold(f64::INFINITY, f64::min);
    let scale = if scale.is_finite() && scale > 0.0 {
        scale
    } else {
        1.0
    };
    let local = local_minimax(&cones, Vector3::zeros());
    if let Some(local) = local.filter(|l| l.certified) {
        return Estimate::converged(origin + local.y)
            .with_optimality(Optimality::new(Certificate::Certified, cost(local.value)));
    }
    let from = local.map(|l| l.y).or_else(|| {
        max_ratio(&cones, &Vector3::zeros())
            .is_finite()
            .then(Vector3::zeros)
    });
    match bisect(&cones, from, scale) {
        Some(bracket) => {
            let closed = bracket.upper - bracket.lower <= BRACKET_TOLERANCE * bracket.upper;
            Estimate {
                point: origin + bracket.y,
                converged: closed,
                optimality: Some(Optimality {
                    gap: Some(cost(bracket.upper) - cost(bracket.lower)),
                    ..Optimality::new(Certificate::Bisection, cost(bracket.upper))
                }),
            }
        }
        None => {
            let y = local.map_or(Vector3::zeros(), |l| l.y);
            let value = max_ratio(&cones, &y);
            let estimate = Estimate::converged(origin + y);
            if value.is_finite() {
                estimate.with_optimality(Optimality::new(Certificate::NotCertified, cost(value)))
            } else {
                estimate
            }
        }
    }
}

/// The `linf` point by the bisection alone, from the L2 point (no local search): the
/// fallback path of [`Linf`], for comparison and benchmarks.
///
/// # Errors
/// Those of the L2 start; [`TriangulationError::Degenerate`] when the start is behind a
/// camera or the bisection finds no point in front of every camera.
pub fn linf_by_bisection(views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
    let origin = L2::default().estimate(views)?.point;
    let cones: Vec<RatioCone> = views
        .iter()
        .map(|v| RatioCone::reprojection(v, &origin))
        .collect();
    let scale = views
        .iter()
        .map(|v| (v.camera.center() - origin).norm())
        .fold(f64::INFINITY, f64::min);
    let start = max_ratio(&cones, &Vector3::zeros())
        .is_finite()
        .then(Vector3::zeros);
    let bracket = start
        .and_then(|s| bisect(&cones, Some(s), if scale > 0.0 { scale } else { 1.0 }))
        .ok_or(TriangulationError::Degenerate {
            reason: "no point in front of every camera",
        })?;
    Ok(Estimate {
        point: origin + bracket.y,
        converged: bracket.upper - bracket.lower <= BRACKET_TOLERANCE * bracket.upper,
        optimality: Some(Optimality {
            gap: Some(bracket.upper - bracket.lower),
            ..Optimality::new(Certificate::Bisection, bracket.upper)
        }),
    })
}
