use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SecondOrderConeT, SolverStatus, SupportedConeT,
};
use nalgebra::Vector3;

use super::ratio_cone::{RatioCone, max_ratio};

/// The global minimum of the largest ratio bracketed by bisection.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bracket {
    /// The best point found; its largest ratio is `upper`.
    pub y: Vector3<f64>,
    pub upper: f64,
    /// No point within the search ball has a largest ratio below this.
    pub lower: f64,
}

/// Relative width of the bracket at which the bisection stops.
pub(crate) const BRACKET_TOLERANCE: f64 = 1e-9;

/// Radius of the search ball, in units of `scale`.
const BALL: f64 = 1e3;

/// Brackets `min_Y max_i r_i(Y)` by bisection over second-order-cone feasibility.
///
/// At a level `g`, the convex problem `min s` subject to
/// `|N_i Y + n_i| / g <= (e_i . Y + d_i) + s w_i` for every view (one 3-dimensional
/// second-order cone each, rows divided by `w_i`, the view's depth at the best point so
/// far, so that `s` is a margin relative to the level and the upper bounds converge
/// superlinearly, as in the Dinkelbach method of Crouzeix, Ferland & Schaible) and
/// `|Y| <= 1e3 scale` is solved by Clarabel (a pure-Rust interior-point conic solver).
/// A negative optimum gives a point with every ratio below `g`: its largest ratio is the
/// new upper bound, and the next level (a Dinkelbach step). A positive dual objective
/// proves no such point: `g` is the new lower bound. The levels are the upper bound
/// less half the tolerance once the Dinkelbach steps stall, the midpoint of the bracket
/// when a level is undecided. Stops when the bracket is within [`BRACKET_TOLERANCE`]
/// relative, or after 60 levels.
///
/// `start`: a point and its finite largest ratio, or `None` (then the first level is the
/// smallest power of ten up to `1e12` with a feasible point). `None` when no point in
/// front of every camera within the ball was found.
pub(crate) fn bisect(
    cones: &[RatioCone],
    start: Option<Vector3<f64>>,
    scale: f64,
) -> Option<Bracket> {
    let mut best = start
        .map(|y| (y, max_ratio(cones, &y)))
        .filter(|(_, v)| v.is_finite());
    if best.is_none() {
        let mut level = 1e-3;
        while level <= 1e12 && best.is_none() {
            if let Level::Below(y) = solve_level(cones, level, scale, &Vector3::zeros()) {
                best = Some((y, max_ratio(cones, &y)));
            }
            level *= 10.0;
        }
    }
    let (mut y, mut upper) = best?;
    let mut lower = 0.0f64;
    let mut level = upper;
    for _ in 0..60 {
        if upper - lower <= BRACKET_TOLERANCE * upper {
            break;
        }
        match solve_level(cones, level, scale, &y) {
            Level::Below(candidate) => {
                let value = max_ratio(cones, &candidate);
                let stalled = !(value < upper * (1.0 - 0.1 * BRACKET_TOLERANCE));
                if value < upper {
                    (y, upper) = (candidate, value);
                }
                level = if stalled {
                    lower.max(upper * (1.0 - 0.5 * BRACKET_TOLERANCE))
                } else {
                    upper
                };
            }
            Level::Infeasible => {
                lower = lower.max(level);
                level = 0.5 * (lower + upper);
            }
            Level::Undecided => {
                if level <= lower || level >= upper {
                    break;
                }
                level = if level < 0.5 * (lower + upper) {
                    0.5 * (lower + upper)
                } else {
                    0.5 * (lower + level)
                };
                if upper - level <= 0.1 * BRACKET_TOLERANCE * upper {
                    break;
                }
            }
        }
    }
    Some(Bracket { y, upper, lower })
}

enum Level {
    /// A point with every ratio below the level (negative margin).
    Below(Vector3<f64>),
    /// The dual objective proves the least margin positive.
    Infeasible,
    Undecided,
}

fn solve_level(cones: &[RatioCone], level: f64, scale: f64, best: &Vector3<f64>) -> Level {
    // Variables (z, s) with Y = scale z; constraints b - A x in the cones.
    let mut rows: Vec<[f64; 4]> = Vec::with_capacity(3 * cones.len() + 4);
    let mut b = Vec::with_capacity(3 * cones.len() + 4);
    for cone in cones {
        let at_best = cone.depth_at(best);
        let w = if at_best > 0.0 {
            at_best
        } else {
            cone.depth_at_origin
                .hypot(scale * cone.depth.norm())
                .max(f64::MIN_POSITIVE)
        };
        let e = cone.depth * (scale / w);
        rows.push([-e.x, -e.y, -e.z, -1.0]);
        b.push(cone.depth_at_origin / w);
        for i in 0..2 {
            let n = cone.numerator.row(i) * (scale / (w * level));
            rows.push([-n[0], -n[1], -n[2], 0.0]);
            b.push(cone.numerator_at_origin[i] / (w * level));
        }
    }
    rows.push([0.0; 4]);
    b.push(BALL);
    for i in 0..3 {
        let mut row = [0.0; 4];
        row[i] = -1.0;
        rows.push(row);
        b.push(0.0);
    }
    let mut cone_list: Vec<SupportedConeT<f64>> = vec![SecondOrderConeT(3); cones.len()];
    cone_list.push(SecondOrderConeT(4));
    let a = CscMatrix::from(&rows);
    let p = CscMatrix::zeros((4, 4));
    let q = [0.0, 0.0, 0.0, 1.0];
    let Ok(settings) = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(100)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
    else {
        return Level::Undecided;
    };
    let Ok(mut solver) = DefaultSolver::new(&p, &q, &a, &b, &cone_list, settings) else {
        return Level::Undecided;
    };
    solver.solve();
    let solution = &solver.solution;
    match solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let z = &solution.x;
            let y = Vector3::new(z[0], z[1], z[2]) * scale;
            if solution.obj_val < 0.0 && max_ratio(cones, &y) < level {
                Level::Below(y)
            } else if solution.status == SolverStatus::Solved && solution.obj_val_dual > 0.0 {
                Level::Infeasible
            } else {
                Level::Undecided
            }
        }
        _ => Level::Undecided,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Camera, Intrinsics};
    use crate::triangulation::View;
    use crate::triangulation::minimax::local_minimax;
    use nalgebra::Vector2;

    #[test]
    fn the_bracket_holds_the_certified_local_minimum() {
        let point = Vector3::new(0.3, -0.2, 0.1);
        let cameras: Vec<Camera> = [(-4.0, 0.5), (0.5, -4.0), (4.0, 1.0), (1.0, 4.0)]
            .iter()
            .map(|&(x, y)| {
                Camera::look_at(
                    Intrinsics::new(800.0, 790.0, 320.0, 240.0),
                    Vector3::new(x, y, 3.0),
                    Vector3::zeros(),
                    Vector3::z(),
                )
                .unwrap()
            })
            .collect();
        let noise = [(1.5, -0.7), (-2.0, 0.4), (0.3, 2.2), (-0.9, -1.1)];
        let views: Vec<View<'_>> = cameras
            .iter()
            .zip(noise)
            .map(|(c, (du, dv))| View::new(c, c.project(&point).unwrap() + Vector2::new(du, dv)))
            .collect();
        for cone in [RatioCone::reprojection, RatioCone::angular] {
            let cones: Vec<RatioCone> = views.iter().map(|v| cone(v, &point)).collect();
            let local = local_minimax(&cones, Vector3::zeros()).unwrap();
            assert!(local.certified);
            let start = Vector3::new(0.05, 0.02, -0.04);
            let bracket = bisect(&cones, Some(start), 4.0).unwrap();
            assert!(bracket.upper - bracket.lower <= BRACKET_TOLERANCE * bracket.upper);
            assert!(bracket.lower <= local.value && local.value <= bracket.upper);
            assert_eq!(bracket.upper, max_ratio(&cones, &bracket.y));
            // Without a start the first feasible level is searched for.
            let cold = bisect(&cones, None, 4.0).unwrap();
            assert!((cold.upper - local.value).abs() <= 1e-9 * local.value);
        }
    }
}
