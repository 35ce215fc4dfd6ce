//! The normal equations of a Levenberg-Marquardt step: the Gauss-Newton model
//! `H = J^T W J`, `g = J^T W e` in blocks (cameras `U`, points `V_p`, their coupling `W_o`),
//! the Schur complement of the point blocks (the reduced camera system
//! `S = U + D_c - sum_p W_p (V_p + D_p)^-1 W_p^T`), its Cholesky solve and the
//! back-substitution of the points.

use std::ops::Range;

use nalgebra::{DMatrix, DVector, Matrix2x3, Matrix3, Matrix3x2, SMatrix, Vector3};

use super::chunks::{POINT_CHUNK, point_ranges, run_tasks, split_into};
use super::parametrization::{CameraJacobian, CameraLayout, CameraParameters, Parametrization};
use super::problem::PointTracks;
use super::projection;
use super::{BundleAdjustmentError, BundleAdjustmentOptions, BundleAdjustmentProblem, Loss, loss};

/// Diagonal of `J^T J` clamped into this range before it scales the damping (as Ceres).
const MIN_DIAGONAL: f64 = 1e-6;
const MAX_DIAGONAL: f64 = 1e32;

/// The structure of a problem's normal equations: each point's observations, each
/// camera's free parameters, the loss.
pub(super) struct NormalEquations<'a> {
    problem: &'a BundleAdjustmentProblem,
    loss: Loss,
    loss_scale_px: f64,
    pub(super) tracks: PointTracks,
    pub(super) parametrization: Parametrization,
}

impl<'a> NormalEquations<'a> {
    pub(super) fn new(
        problem: &'a BundleAdjustmentProblem,
        options: &BundleAdjustmentOptions,
        tracks: PointTracks,
        parametrization: Parametrization,
    ) -> Self {
        Self {
            problem,
            loss: options.loss,
            loss_scale_px: options.loss_scale_px,
            tracks,
            parametrization,
        }
    }

    /// The buffers of a linearisation of this problem.
    pub(super) fn linearization(&self) -> Linearization {
        let n = self.parametrization.camera_parameters;
        let points = self.problem.points_in_world.len();
        let chunks = points.div_ceil(POINT_CHUNK).max(1);
        Linearization {
            u: DMatrix::zeros(n, n),
            camera_gradient: DVector::zeros(n),
            v: vec![Matrix3::zeros(); points],
            point_gradient: vec![Vector3::zeros(); points],
            w: vec![PointBlock::zeros(); self.tracks.order.len()],
            weighted_squared: 0.0,
            partials: vec![(DMatrix::zeros(n, n), DVector::zeros(n)); chunks - 1],
        }
    }

    /// The cost, and the Gauss-Newton model at the given estimate written into `model`.
    pub(super) fn linearize(
        &self,
        cameras: &[CameraParameters],
        points: &[Vector3<f64>],
        model: &mut Linearization,
    ) -> Result<f64, BundleAdjustmentError> {
        let ranges = point_ranges(points.len());
        let start = &self.tracks.start;
        let v = split_into(&mut model.v, ranges.iter().map(|r| r.len()));
        let point_gradient = split_into(&mut model.point_gradient, ranges.iter().map(|r| r.len()));
        let w = split_into(
            &mut model.w,
            ranges.iter().map(|r| start[r.end] - start[r.start]),
        );
        let blocks = std::iter::once((&mut model.u, &mut model.camera_gradient))
            .chain(model.partials.iter_mut().map(|(u, g)| (u, g)));
        let tasks: Vec<LinearizationTask> = ranges
            .into_iter()
            .zip(v)
            .zip(point_gradient)
            .zip(w)
            .zip(blocks)
            .map(
                |((((points, v), point_gradient), w), (u, camera_gradient))| LinearizationTask {
                    points,
                    v,
                    point_gradient,
                    w,
                    u,
                    camera_gradient,
                },
            )
            .collect();
        let sphere = self.parametrization.sphere_basis(&cameras[1]);
        let partials = run_tasks(tasks, |task| {
            self.linearize_points(cameras, points, &sphere, task)
        });
        let mut cost = 0.0;
        let mut weighted_squared = 0.0;
        let mut failed = None;
        for partial in partials {
            match partial {
                Ok((part_cost, part_weighted)) => {
                    cost += part_cost;
                    weighted_squared += part_weighted;
                }
                // The lowest failing observation, whatever the chunking.
                Err(observation) => failed = lowest(failed, observation),
            }
        }
        if let Some(observation) = failed {
            return Err(BundleAdjustmentError::InitialProjection { observation });
        }
        for (u, g) in &model.partials {
            model.u += u;
            model.camera_gradient += g;
        }
        model.weighted_squared = weighted_squared;
        Ok(cost)
    }

    /// The terms of the task's points (their `V_p`, gradients and `W_o`) and their
    /// contributions to the camera blocks; their cost and `sum w s`, or `Err` the lowest
    /// observation that does not project.
    fn linearize_points(
        &self,
        cameras: &[CameraParameters],
        points: &[Vector3<f64>],
        sphere: &Matrix3x2<f64>,
        task: LinearizationTask,
    ) -> Result<(f64, f64), usize> {
        let LinearizationTask {
            points: range,
            v,
            point_gradient,
            w,
            u,
            camera_gradient,
        } = task;
        let observations = &self.problem.observations;
        let first = self.tracks.start[range.start];
        let n = self.parametrization.camera_parameters;
        u.fill(0.0);
        camera_gradient.fill(0.0);
        let u_data = u.as_mut_slice();
        let mut cost = 0.0;
        let mut weighted_squared = 0.0;
        let mut failed: Option<usize> = None;
        for (local, p) in range.enumerate() {
            let mut vp = Matrix3::zeros();
            let mut gp = Vector3::zeros();
            for position in self.tracks.start[p]..self.tracks.start[p + 1] {
                let index = self.tracks.order[position];
                let o = &observations[index];
                let camera = &cameras[o.camera];
                let Some((residual, full, jp)) = projection::linearize(
                    self.problem.cameras[o.camera].model(),
                    camera,
                    &points[p],
                    &o.pixel,
                ) else {
                    failed = lowest(failed, index);
                    continue;
                };
                let s = residual.norm_squared();
                let (value, weight) = loss::evaluate(self.loss, self.loss_scale_px, s);
                cost += value;
                weighted_squared += weight * s;
                // `w J_p^T J_p` and `w J_p^T e`, entry by entry.
                for i in 0..3 {
                    let (a0, a1) = (jp[(0, i)], jp[(1, i)]);
                    gp[i] += (a0 * residual.x + a1 * residual.y) * weight;
                    for k in 0..3 {
                        vp[(i, k)] += (a0 * jp[(0, k)] + a1 * jp[(1, k)]) * weight;
                    }
                }
                let layout = self.parametrization.layouts[o.camera];
                if layout.count == 0 {
                    continue;
                }
                let jc: CameraJacobian = self.parametrization.reduce_on(o.camera, sphere, &full);
                let (offset, k) = (layout.offset, layout.count);
                coupling(&jc, &jp, weight, k, &mut w[position - first]);
                // Column j of the 2 x 10 `jc` is `j[2 j]`, `j[2 j + 1]`; the lower triangle
                // of the camera's block: entry (offset + c, offset + r) for c >= r.
                let j = &jc.as_slice()[..2 * k];
                let gradient = &mut camera_gradient.as_mut_slice()[offset..offset + k];
                for r in 0..k {
                    let (a0, a1) = (j[2 * r], j[2 * r + 1]);
                    gradient[r] += (a0 * residual.x + a1 * residual.y) * weight;
                    let column = &mut u_data[(offset + r) * n + offset..][..k];
                    for c in r..k {
                        column[c] += (a0 * j[2 * c] + a1 * j[2 * c + 1]) * weight;
                    }
                }
            }
            v[local] = vp;
            point_gradient[local] = gp;
        }
        match failed {
            Some(observation) => Err(observation),
            None => Ok((cost, weighted_squared)),
        }
    }

    /// The buffers of a reduced camera system of this problem.
    pub(super) fn reduced(&self) -> Reduced {
        let n = self.parametrization.camera_parameters;
        let points = self.problem.points_in_world.len();
        let chunks = points.div_ceil(POINT_CHUNK).max(1);
        Reduced {
            s: DMatrix::zeros(n, n),
            rhs: DVector::zeros(n),
            inverses: vec![Matrix3::zeros(); points],
            camera_damping: DVector::zeros(n),
            point_damping: vec![Vector3::zeros(); points],
            partials: vec![(DMatrix::zeros(n, n), DVector::zeros(n)); chunks],
        }
    }

    /// The damped reduced camera system of `model` at damping `lambda` (the Schur
    /// complement of the point blocks) into the buffers of `reduced`; `false` when a point
    /// block is not positive definite.
    pub(super) fn reduce(&self, model: &Linearization, lambda: f64, reduced: &mut Reduced) -> bool {
        let n = self.parametrization.camera_parameters;
        let ranges = point_ranges(model.v.len());
        let inverses = split_into(&mut reduced.inverses, ranges.iter().map(|r| r.len()));
        let point_damping = split_into(&mut reduced.point_damping, ranges.iter().map(|r| r.len()));
        let tasks: Vec<EliminationTask> = ranges
            .into_iter()
            .zip(inverses)
            .zip(point_damping)
            .zip(reduced.partials.iter_mut())
            .map(
                |(((points, inverses), point_damping), (s, rhs))| EliminationTask {
                    points,
                    inverses,
                    point_damping,
                    s,
                    rhs,
                },
            )
            .collect();
        let chunks = tasks.len();
        let eliminated = run_tasks(tasks, |task| self.eliminate_points(model, lambda, task));
        if !eliminated.into_iter().all(|ok| ok) {
            return false;
        }
        let s = &mut reduced.s;
        s.copy_from(&model.u);
        for i in 0..n {
            reduced.camera_damping[i] = lambda * model.u[(i, i)].clamp(MIN_DIAGONAL, MAX_DIAGONAL);
            s[(i, i)] += reduced.camera_damping[i];
        }
        reduced.rhs.copy_from(&model.camera_gradient);
        reduced.rhs.neg_mut();
        for (part_s, part_rhs) in &reduced.partials[..chunks] {
            *s -= part_s;
            reduced.rhs += part_rhs;
        }
        // The elimination sums only the lower triangle, which is all the Cholesky
        // factorisation reads.
        s.fill_upper_triangle_with_lower_triangle();
        true
    }

    /// The task's points eliminated: the lower triangle of `sum_p W_p (V_p + D_p)^-1 W_p^T`
    /// in `s`, the matching `sum_p W_p (V_p + D_p)^-1 g_p` in `rhs`, and each point's
    /// inverse and damping; `false` when a point block is not positive definite.
    fn eliminate_points(&self, model: &Linearization, lambda: f64, task: EliminationTask) -> bool {
        let EliminationTask {
            points: range,
            inverses,
            point_damping,
            s,
            rhs,
        } = task;
        let n = self.parametrization.camera_parameters;
        let layouts = &self.parametrization.layouts;
        let observations = &self.problem.observations;
        s.fill(0.0);
        rhs.fill(0.0);
        // Per observation of the current point: its camera's layout and `T_o`.
        let mut track: Vec<(CameraLayout, PointBlock)> = Vec::new();
        let s_data = s.as_mut_slice();
        for (local, p) in range.enumerate() {
            let v = &model.v[p];
            let damping =
                Vector3::from_fn(|i, _| lambda * v[(i, i)].clamp(MIN_DIAGONAL, MAX_DIAGONAL));
            let Some(factor) = (v + Matrix3::from_diagonal(&damping)).cholesky() else {
                return false;
            };
            let inverse = factor.inverse();
            inverses[local] = inverse;
            point_damping[local] = damping;
            let positions = self.tracks.start[p]..self.tracks.start[p + 1];
            track.resize(positions.len(), (layouts[0], PointBlock::zeros()));
            for (a, (layout, product)) in positions.clone().zip(track.iter_mut()) {
                *layout = layouts[observations[self.tracks.order[a]].camera];
                times_inverse(&model.w[a], &inverse, layout.count, product);
            }
            let gp = &model.point_gradient[p];
            for (ia, (la, ta)) in track.iter().enumerate() {
                if la.count == 0 {
                    continue;
                }
                for r in 0..la.count {
                    rhs[la.offset + r] += ta[(r, 0)] * gp.x + ta[(r, 1)] * gp.y + ta[(r, 2)] * gp.z;
                }
                let t = columns(ta, la.count);
                for (ib, (lb, _)) in track.iter().enumerate().skip(ia) {
                    if lb.count == 0 {
                        continue;
                    }
                    let w = columns(&model.w[positions.start + ib], lb.count);
                    // Block (a, b) of the sum is T_a W_b^T at rows la, columns lb, and for
                    // a != b its transpose at rows lb, columns la; only the entries on or
                    // below the diagonal are summed, in the same order as the full sum.
                    // Entry (r, c) of the block is t0[r] w0[c] + t1[r] w1[c] + t2[r] w2[c].
                    if la.offset > lb.offset {
                        for c in 0..lb.count {
                            let column = lb.offset + c;
                            let entries = &mut s_data[column * n + la.offset..][..la.count];
                            add_combination(entries, t, [w[0][c], w[1][c], w[2][c]]);
                        }
                    } else if la.offset < lb.offset {
                        for r in 0..la.count {
                            let column = la.offset + r;
                            let entries = &mut s_data[column * n + lb.offset..][..lb.count];
                            add_combination(entries, w, [t[0][r], t[1][r], t[2][r]]);
                        }
                    } else if ia == ib {
                        // The lower triangle of T_a W_a^T: entry (c', c) for c' >= c.
                        for c in 0..la.count {
                            let column = la.offset + c;
                            let entries = &mut s_data[column * n + column..][..la.count - c];
                            let below = [&t[0][c..], &t[1][c..], &t[2][c..]];
                            add_combination(entries, below, [w[0][c], w[1][c], w[2][c]]);
                        }
                    } else {
                        // A track that sees the same camera twice.
                        for r in 0..la.count {
                            for c in 0..lb.count {
                                let value =
                                    t[0][r] * w[0][c] + t[1][r] * w[1][c] + t[2][r] * w[2][c];
                                let (row, column) = (la.offset + r, lb.offset + c);
                                if row >= column {
                                    s_data[column * n + row] += value;
                                }
                                if column >= row {
                                    s_data[row * n + column] += value;
                                }
                            }
                        }
                    }
                }
            }
        }
        true
    }

    /// The damped step of `model` at damping `lambda` into `step` (its reduced camera
    /// system in `reduced`), `false` when a system is not positive definite.
    pub(super) fn solve(
        &self,
        model: &Linearization,
        lambda: f64,
        reduced: &mut Reduced,
        step: &mut Step,
    ) -> bool {
        let layouts = &self.parametrization.layouts;
        let observations = &self.problem.observations;
        if !self.reduce(model, lambda, reduced) {
            return false;
        }
        let Some(factor) = reduced.s.clone().cholesky() else {
            return false;
        };
        let cameras = factor.solve(&reduced.rhs);
        let mut predicted = -cameras.dot(&model.camera_gradient)
            + cameras.component_mul(&reduced.camera_damping).dot(&cameras);
        let mut squared_norm = cameras.norm_squared();
        for (p, inverse) in reduced.inverses.iter().enumerate() {
            let mut right = -model.point_gradient[p];
            for position in self.tracks.start[p]..self.tracks.start[p + 1] {
                let layout = layouts[observations[self.tracks.order[position]].camera];
                let w = &model.w[position];
                for r in 0..layout.count {
                    let h = cameras[layout.offset + r];
                    right.x -= w[(r, 0)] * h;
                    right.y -= w[(r, 1)] * h;
                    right.z -= w[(r, 2)] * h;
                }
            }
            let point_step = inverse * right;
            predicted += -point_step.dot(&model.point_gradient[p])
                + point_step
                    .component_mul(&reduced.point_damping[p])
                    .dot(&point_step);
            squared_norm += point_step.norm_squared();
            step.points[p] = point_step;
        }
        step.cameras = cameras;
        step.predicted_decrease = predicted;
        step.squared_norm = squared_norm;
        predicted.is_finite() && squared_norm.is_finite()
    }
}

pub(super) type PointBlock = SMatrix<f64, ROWS, 3>;

/// The rows of a [`PointBlock`]: a camera's largest number of free parameters.
const ROWS: usize = 10;

/// The Gauss-Newton model at the current estimate: `H = J^T W J` in blocks and
/// `g = J^T W e`, `W` the loss weights `rho'(s)`. Its buffers are reused from one
/// linearisation to the next.
pub(super) struct Linearization {
    /// Camera-camera blocks of `H` (block diagonal), dense, in the lower triangle (the
    /// upper is zero).
    u: DMatrix<f64>,
    camera_gradient: DVector<f64>,
    /// Per point, `V_p` and its gradient.
    v: Vec<Matrix3<f64>>,
    point_gradient: Vec<Vector3<f64>>,
    /// Per observation in track order (`PointTracks::order`), `W_o = w J_c^T J_p` (first
    /// `count` rows of its camera).
    pub(super) w: Vec<PointBlock>,
    /// `sum w s`, the squared norm of the weighted residual vector.
    weighted_squared: f64,
    /// The camera blocks and gradient of each chunk of points after the first (the first
    /// writes into `u` and `camera_gradient`), added to them in chunk order.
    partials: Vec<(DMatrix<f64>, DVector<f64>)>,
}

/// The reduced camera system `S h_c = rhs` of a damped model and what the back
/// substitution of the points needs. Its buffers are reused from one step to the next.
pub(super) struct Reduced {
    /// `U + D_c - sum_p W_p (V_p + D_p)^-1 W_p^T`, symmetric.
    pub(super) s: DMatrix<f64>,
    rhs: DVector<f64>,
    /// Per point, `(V_p + D_p)^-1`.
    pub(super) inverses: Vec<Matrix3<f64>>,
    camera_damping: DVector<f64>,
    point_damping: Vec<Vector3<f64>>,
    /// Per chunk of points, its `sum_p W_p (V_p + D_p)^-1 W_p^T` (the lower triangle) and
    /// `sum_p W_p (V_p + D_p)^-1 g_p`, subtracted from and added to `s` and `rhs` in chunk
    /// order.
    partials: Vec<(DMatrix<f64>, DVector<f64>)>,
}

impl Linearization {
    /// The largest cosine between the weighted residual vector and a column of the
    /// weighted Jacobian, `|g_i| / (sqrt(H_ii) sqrt(sum w s))` (MINPACK's `gtol` test); 0
    /// when the residuals vanish.
    pub(super) fn largest_gradient_cosine(&self) -> f64 {
        let residual_norm = self.weighted_squared.sqrt();
        if !(residual_norm > 0.0) {
            return 0.0;
        }
        let cosine = |g: f64, h: f64| {
            if h > 0.0 {
                g.abs() / (h.sqrt() * residual_norm)
            } else {
                0.0
            }
        };
        let cameras = (0..self.camera_gradient.len())
            .map(|i| cosine(self.camera_gradient[i], self.u[(i, i)]));
        let points = self
            .v
            .iter()
            .zip(&self.point_gradient)
            .flat_map(|(v, g)| (0..3).map(move |i| cosine(g[i], v[(i, i)])));
        cameras.chain(points).fold(0.0, f64::max)
    }
}

/// A damped Gauss-Newton step: the cameras' free parameters and each point's move.
pub(super) struct Step {
    pub(super) cameras: DVector<f64>,
    pub(super) points: Vec<Vector3<f64>>,
    /// The decrease of the model `F + 2 g^T h + h^T H h` of the cost.
    pub(super) predicted_decrease: f64,
    pub(super) squared_norm: f64,
}

impl Step {
    /// A zero step of `cameras` free camera parameters and `points` points, to be
    /// overwritten by [`NormalEquations::solve`].
    pub(super) fn zeros(cameras: usize, points: usize) -> Self {
        Self {
            cameras: DVector::zeros(cameras),
            points: vec![Vector3::zeros(); points],
            predicted_decrease: 0.0,
            squared_norm: 0.0,
        }
    }
}

/// One task of the linearisation: a range of points, their slices of the model and the
/// camera blocks it writes.
struct LinearizationTask<'m> {
    points: Range<usize>,
    v: &'m mut [Matrix3<f64>],
    point_gradient: &'m mut [Vector3<f64>],
    w: &'m mut [PointBlock],
    u: &'m mut DMatrix<f64>,
    camera_gradient: &'m mut DVector<f64>,
}

/// One task of the elimination: a range of points, their slices of the reduced system and
/// the partial sums it writes.
struct EliminationTask<'m> {
    points: Range<usize>,
    inverses: &'m mut [Matrix3<f64>],
    point_damping: &'m mut [Vector3<f64>],
    s: &'m mut DMatrix<f64>,
    rhs: &'m mut DVector<f64>,
}

/// The lower of a failing observation and the lowest one found so far.
fn lowest(found: Option<usize>, observation: usize) -> Option<usize> {
    Some(found.map_or(observation, |f| f.min(observation)))
}

/// `W_o = w J_c^T J_p` into the first `count` rows of `block`, `count` the camera's free
/// parameters (the other rows are never written, and stay zero): entry `(r, k)` is
/// `(J_c[0, r] J_p[0, k] + J_c[1, r] J_p[1, k]) w`.
#[inline]
fn coupling(
    jc: &CameraJacobian,
    jp: &Matrix2x3<f64>,
    weight: f64,
    count: usize,
    block: &mut PointBlock,
) {
    // Column r of the 2 x 10 `jc` is `j[2 r]`, `j[2 r + 1]`.
    let j = &jc.as_slice()[..2 * count];
    for (k, column) in block.as_mut_slice().chunks_exact_mut(ROWS).enumerate() {
        let (p0, p1) = (jp[(0, k)], jp[(1, k)]);
        let column = &mut column[..count];
        for r in 0..count {
            column[r] = (j[2 * r] * p0 + j[2 * r + 1] * p1) * weight;
        }
    }
}

/// The first `count` entries of each column of a [`PointBlock`].
#[inline]
fn columns(block: &PointBlock, count: usize) -> [&[f64]; 3] {
    let data = block.as_slice();
    [
        &data[..count],
        &data[ROWS..ROWS + count],
        &data[2 * ROWS..2 * ROWS + count],
    ]
}

/// `entries[i] += x[0][i] y[0] + x[1][i] y[1] + x[2][i] y[2]` for every entry.
#[inline(always)]
fn add_combination(entries: &mut [f64], x: [&[f64]; 3], y: [f64; 3]) {
    let m = entries.len();
    let (x0, x1, x2) = (&x[0][..m], &x[1][..m], &x[2][..m]);
    for i in 0..m {
        entries[i] += x0[i] * y[0] + x1[i] * y[1] + x2[i] * y[2];
    }
}

/// `T_o = W_o (V_p + D_p)^-1` into the first `count` rows of `product` (the others are not
/// read): entry `(r, k)` is `w[r, 0] inverse[0, k] + w[r, 1] inverse[1, k] +
/// w[r, 2] inverse[2, k]`.
#[inline]
fn times_inverse(w: &PointBlock, inverse: &Matrix3<f64>, count: usize, product: &mut PointBlock) {
    let [w0, w1, w2] = columns(w, count);
    for (k, column) in product.as_mut_slice().chunks_exact_mut(ROWS).enumerate() {
        let (i0, i1, i2) = (inverse[(0, k)], inverse[(1, k)], inverse[(2, k)]);
        let column = &mut column[..count];
        for r in 0..count {
            column[r] = w0[r] * i0 + w1[r] * i1 + w2[r] * i2;
        }
    }
}
