//! Five-point essential matrix: Nister's degree-10 polynomial, solved without an
//! eigen-solver by the shared real-root finder.

use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector3};

use super::SfmError;
use crate::geometry::polynomial::{multiply, real_roots_trusting};

/// Fewest correspondences the five-point method takes.
pub const FIVE_POINT_MIN: usize = 5;

/// Monomials of a linear form in `(x, y, z)`: `x, y, z, 1` (exponents of x, y, z).
const LINEAR: [[u8; 3]; 4] = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 0]];
/// Monomials of degree <= 2.
const QUADRATIC: [[u8; 3]; 10] = [
    [2, 0, 0],
    [0, 2, 0],
    [0, 0, 2],
    [1, 1, 0],
    [1, 0, 1],
    [0, 1, 1],
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
    [0, 0, 0],
];
/// Monomials of degree <= 3 in Nister's order: the first ten are eliminated,
/// `x^3 y^3 x^2y xy^2 x^2z x^2 y^2z y^2 xyz xy | xz^2 xz x yz^2 yz y z^3 z^2 z 1`.
const CUBIC: [[u8; 3]; 20] = [
    [3, 0, 0],
    [0, 3, 0],
    [2, 1, 0],
    [1, 2, 0],
    [2, 0, 1],
    [2, 0, 0],
    [0, 2, 1],
    [0, 2, 0],
    [1, 1, 1],
    [1, 1, 0],
    [1, 0, 2],
    [1, 0, 1],
    [1, 0, 0],
    [0, 1, 2],
    [0, 1, 1],
    [0, 1, 0],
    [0, 0, 3],
    [0, 0, 2],
    [0, 0, 1],
    [0, 0, 0],
];

const fn find<const N: usize>(list: &[[u8; 3]; N], e: [u8; 3]) -> usize {
    let mut i = 0;
    while i < N {
        if list[i][0] == e[0] && list[i][1] == e[1] && list[i][2] == e[2] {
            return i;
        }
        i += 1;
    }
    panic!("monomial missing from the table");
}

/// `LIN_LIN[a][b]`: index in [`QUADRATIC`] of the product of linear monomials `a` and `b`.
const LIN_LIN: [[usize; 4]; 4] = {
    let mut table = [[0; 4]; 4];
    let mut a = 0;
    while a < 4 {
        let mut b = 0;
        while b < 4 {
            let (p, q) = (LINEAR[a], LINEAR[b]);
            table[a][b] = find(&QUADRATIC, [p[0] + q[0], p[1] + q[1], p[2] + q[2]]);
            b += 1;
        }
        a += 1;
    }
    table
};

/// `QUAD_LIN[a][b]`: index in [`CUBIC`] of quadratic monomial `a` times linear monomial `b`.
const QUAD_LIN: [[usize; 4]; 10] = {
    let mut table = [[0; 4]; 10];
    let mut a = 0;
    while a < 10 {
        let mut b = 0;
        while b < 4 {
            let (p, q) = (QUADRATIC[a], LINEAR[b]);
            table[a][b] = find(&CUBIC, [p[0] + q[0], p[1] + q[1], p[2] + q[2]]);
            b += 1;
        }
        a += 1;
    }
    table
};

type Linear = [f64; 4];
type Quadratic = [f64; 10];
type Cubic = [f64; 20];
/// A polynomial in z, ascending, degree <= 4.
type ZPolynomial = [f64; 5];

fn lin_lin(a: &Linear, b: &Linear) -> Quadratic {
    let mut out = [0.0; 10];
    for i in 0..4 {
        for j in 0..4 {
            out[LIN_LIN[i][j]] += a[i] * b[j];
        }
    }
    out
}

fn quad_lin(a: &Quadratic, b: &Linear) -> Cubic {
    let mut out = [0.0; 20];
    for i in 0..10 {
        for j in 0..4 {
            out[QUAD_LIN[i][j]] += a[i] * b[j];
        }
    }
    out
}

/// Essential matrices of `n >= 5` correspondences of normalised coordinates
/// (`x1^T E x0 = 0`): up to 10 real solutions, each of unit Frobenius norm.
///
/// # Method
/// Each correspondence gives a row `kron(x1, x0)` of an `n x 9` matrix whose null space
/// holds E (row-major). With 5 points it is exactly 4-dimensional (Gauss-Jordan elimination
/// with full pivoting); with more, the 4 right singular vectors of the smallest singular
/// values span the least-squares null space. Writing `E = x X + y Y + z Z + W`, the
/// constraints `det E = 0` and `2 E E^T E - tr(E E^T) E = 0` are 10 cubics in (x, y, z) over
/// 20 monomials. Gauss-Jordan elimination of the first 10 monomials (Nister's order) leaves
/// rows `<e> .. <j>`; `k = <e> - z <f>`, `l = <g> - z <h>`, `m = <i> - z <j>` are
/// polynomials in x, y, 1 with coefficients in z, `B(z) [x, y, 1]^T = 0`, and
/// `det B(z)` is a polynomial of degree 10 in z. Its real roots (isolated by critical
/// points, without an eigen-solver) give z; `[x, y, 1]` is the null vector of `B(z)`
/// (cross product of two of its rows).
///
/// # Reference
/// Nister, "An efficient solution to the five-point relative pose problem", IEEE TPAMI
/// 26(6), 2004, sections 3.1 to 3.2; the solve-without-eigenvalues design follows PoseLib
/// (Larsson et al.), whose root finder is a Sturm sequence.
///
/// # Degenerate cases
/// Fewer than 5 points: [`SfmError::TooFewCorrespondences`]. A rank-deficient 5 x 9 system
/// (repeated or degenerate points) or a singular elimination step gives no solution (an
/// empty list); planar scenes give valid but ambiguous solutions.
pub fn five_point(x0: &[Vector3<f64>], x1: &[Vector3<f64>]) -> Result<Vec<Matrix3<f64>>, SfmError> {
    let n = x0.len().min(x1.len());
    if n < FIVE_POINT_MIN {
        return Err(SfmError::TooFewCorrespondences {
            solver: "five-point",
            needed: FIVE_POINT_MIN,
            got: n,
        });
    }
    let basis = if n == FIVE_POINT_MIN {
        minimal_null_space(&x0[..5], &x1[..5])
    } else {
        least_squares_null_space(&x0[..n], &x1[..n])
    };
    Ok(basis.map(|b| solve_from_basis(&b)).unwrap_or_default())
}

/// The epipolar constraint row `kron(x1, x0)` (row-major E).
fn constraint_row(x0: &Vector3<f64>, x1: &Vector3<f64>) -> [f64; 9] {
    let mut row = [0.0; 9];
    for r in 0..3 {
        for c in 0..3 {
            row[3 * r + c] = x1[r] * x0[c];
        }
    }
    row
}

/// Null space of the 5 x 9 system by Gauss-Jordan elimination with full pivoting.
fn minimal_null_space(x0: &[Vector3<f64>], x1: &[Vector3<f64>]) -> Option<[[f64; 9]; 4]> {
    let mut a = [[0.0; 9]; 5];
    for i in 0..5 {
        a[i] = constraint_row(&x0[i], &x1[i]);
    }
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut columns = [0, 1, 2, 3, 4, 5, 6, 7, 8];
    for r in 0..5 {
        let (mut best, mut pr, mut pc) = (0.0, r, r);
        for i in r..5 {
            for j in r..9 {
                let v = a[i][columns[j]].abs();
                if v > best {
                    (best, pr, pc) = (v, i, j);
                }
            }
        }
        if !(best > 1e-12 * scale) {
            return None;
        }
        a.swap(r, pr);
        columns.swap(r, pc);
        let pivot = a[r][columns[r]];
        for v in a[r].iter_mut() {
            *v /= pivot;
        }
        for i in 0..5 {
            if i != r {
                let factor = a[i][columns[r]];
                if factor != 0.0 {
                    for j in 0..9 {
                        a[i][j] -= factor * a[r][j];
                    }
                }
            }
        }
    }
    let mut basis = [[0.0; 9]; 4];
    for (k, vector) in basis.iter_mut().enumerate() {
        let free = columns[5 + k];
        vector[free] = 1.0;
        for r in 0..5 {
            vector[columns[r]] = -a[r][free];
        }
    }
    Some(basis)
}

/// The 4 right singular vectors of the smallest singular values of the n x 9 system,
/// largest first.
fn least_squares_null_space(x0: &[Vector3<f64>], x1: &[Vector3<f64>]) -> Option<[[f64; 9]; 4]> {
    let n = x0.len();
    let mut a = DMatrix::zeros(n.max(9), 9);
    for i in 0..n {
        let row = constraint_row(&x0[i], &x1[i]);
        for j in 0..9 {
            a[(i, j)] = row[j];
        }
    }
    let svd = a.svd(false, true);
    let v_t = svd.v_t?;
    let mut order: Vec<usize> = (0..9).collect();
    order.sort_by(|&p, &q| svd.singular_values[p].total_cmp(&svd.singular_values[q]));
    // W (the fixed coefficient 1) is the vector of the smallest singular value: with
    // exact data and n >= 7 the true E lies in a smaller null space and has no component
    // along the others, so it must not be the one left out of the parametrisation.
    let mut basis = [[0.0; 9]; 4];
    for (k, vector) in basis.iter_mut().enumerate() {
        for j in 0..9 {
            vector[j] = v_t[(order[3 - k], j)];
        }
    }
    Some(basis)
}

/// Nister's elimination and the degree-10 polynomial, for a null-space basis X, Y, Z, W.
fn solve_from_basis(basis: &[[f64; 9]; 4]) -> Vec<Matrix3<f64>> {
    // E_rc = x X_rc + y Y_rc + z Z_rc + W_rc.
    let entry = |r: usize, c: usize| -> Linear {
        let k = 3 * r + c;
        [basis[0][k], basis[1][k], basis[2][k], basis[3][k]]
    };
    let e: [[Linear; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| entry(r, c)));
    let mut m = SMatrix::<f64, 10, 20>::zeros();

    // det E = E00 (E11 E22 - E12 E21) - E01 (E10 E22 - E12 E20) + E02 (E10 E21 - E11 E20).
    let minor = |a: &Linear, b: &Linear, c: &Linear, d: &Linear| -> Quadratic {
        let (p, q) = (lin_lin(a, b), lin_lin(c, d));
        std::array::from_fn(|i| p[i] - q[i])
    };
    let terms = [
        quad_lin(&minor(&e[1][1], &e[2][2], &e[1][2], &e[2][1]), &e[0][0]),
        quad_lin(&minor(&e[1][0], &e[2][2], &e[1][2], &e[2][0]), &e[0][1]),
        quad_lin(&minor(&e[1][0], &e[2][1], &e[1][1], &e[2][0]), &e[0][2]),
    ];
    for j in 0..20 {
        m[(0, j)] = terms[0][j] - terms[1][j] + terms[2][j];
    }

    // 2 E E^T E - tr(E E^T) E = 0.
    let mut eet = [[[0.0; 10]; 3]; 3];
    for i in 0..3 {
        for j in i..3 {
            let mut sum = [0.0; 10];
            for k in 0..3 {
                let p = lin_lin(&e[i][k], &e[j][k]);
                for t in 0..10 {
                    sum[t] += p[t];
                }
            }
            eet[i][j] = sum;
            eet[j][i] = sum;
        }
    }
    let trace: Quadratic = std::array::from_fn(|t| eet[0][0][t] + eet[1][1][t] + eet[2][2][t]);
    for i in 0..3 {
        for j in 0..3 {
            let mut row = quad_lin(&trace, &e[i][j]);
            row.iter_mut().for_each(|v| *v = -*v);
            for k in 0..3 {
                let p = quad_lin(&eet[i][k], &e[k][j]);
                for t in 0..20 {
                    row[t] += 2.0 * p[t];
                }
            }
            for t in 0..20 {
                m[(1 + 3 * i + j, t)] = row[t];
            }
        }
    }

    // Gauss-Jordan on the first ten monomials: rows become  mono_i + G_i . rest = 0.
    let left = m.fixed_view::<10, 10>(0, 0).into_owned();
    let right = m.fixed_view::<10, 10>(0, 10).into_owned();
    let Some(g) = left.lu().solve(&right) else {
        return Vec::new();
    };
    // Columns of `rest`: xz^2 xz x yz^2 yz y z^3 z^2 z 1. Entries of B(z) as ascending
    // polynomials in z, padded to degree 4 (exact zeros).
    let b_row = |upper: usize, lower: usize| -> [ZPolynomial; 3] {
        let (u, l) = (g.row(upper), g.row(lower));
        [
            [u[2], u[1] - l[2], u[0] - l[1], -l[0], 0.0],
            [u[5], u[4] - l[5], u[3] - l[4], -l[3], 0.0],
            [u[9], u[8] - l[9], u[7] - l[8], u[6] - l[7], -l[6]],
        ]
    };
    // Rows e..j are x^2z, x^2, y^2z, y^2, xyz, xy (indices 4..9).
    let b = [b_row(4, 5), b_row(6, 7), b_row(8, 9)];
    let minor = |i: usize, j: usize, k: usize, l: usize| -> [f64; 9] {
        let (mut p, mut q) = ([0.0; 9], [0.0; 9]);
        multiply(&b[1][i], &b[2][j], &mut p);
        multiply(&b[1][k], &b[2][l], &mut q);
        std::array::from_fn(|t| p[t] - q[t])
    };
    let cofactor = |column: usize, minor: &[f64; 9]| -> [f64; 13] {
        let mut out = [0.0; 13];
        multiply(&b[0][column], minor, &mut out);
        out
    };
    let (c0, c1, c2) = (
        cofactor(0, &minor(1, 2, 2, 1)),
        cofactor(1, &minor(0, 2, 2, 0)),
        cofactor(2, &minor(0, 1, 1, 0)),
    );
    // det B = b00 m00 + b02 m02 - b01 m01, degree 10 (the padding gives exact zeros above).
    let det: [f64; 11] = std::array::from_fn(|t| (c0[t] + c2[t]) - c1[t]);
    let Ok(roots) = real_roots_trusting(&det, f64::NEG_INFINITY, f64::INFINITY, STURM_TRUST) else {
        return Vec::new();
    };
    let mut solutions = Vec::with_capacity(roots.len());
    for &z in roots.iter() {
        let eval = |p: &[f64]| p.iter().rev().fold(0.0, |acc, c| acc * z + c);
        let rows: [Vector3<f64>; 3] =
            std::array::from_fn(|r| Vector3::new(eval(&b[r][0]), eval(&b[r][1]), eval(&b[r][2])));
        let null = [
            rows[0].cross(&rows[1]),
            rows[0].cross(&rows[2]),
            rows[1].cross(&rows[2]),
        ]
        .into_iter()
        .max_by(|p, q| p.norm_squared().total_cmp(&q.norm_squared()))
        .unwrap_or_default();
        if !(null.z.abs() > 0.0) {
            continue;
        }
        let compose = |[x, y, z]: [f64; 3]| {
            let e = Matrix3::from_fn(|r, c| {
                let k = 3 * r + c;
                x * basis[0][k] + y * basis[1][k] + z * basis[2][k] + basis[3][k]
            });
            e / e.norm()
        };
        let start = [null.x / null.z, null.y / null.z, z];
        let polished = polish(&m, start);
        let (e0, e1) = (compose(start), compose(polished));
        let essential = if essential_residual(&e1) < essential_residual(&e0) {
            e1
        } else {
            e0
        };
        let norm = essential.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            continue;
        }
        let essential = essential / norm;
        // Near-double roots leave the constraints satisfied only to ~1e-9: those solutions
        // are projected onto the essential manifold (a change of the same order).
        if essential_residual(&essential) <= ESSENTIAL_TOLERANCE {
            solutions.push(essential);
        } else if let Ok(projected) = super::eight_point::project_to_essential(&essential) {
            solutions.push(projected);
        }
    }
    solutions
}

/// Estimated relative coefficient error up to which the Sturm sequence of `det B(z)` is
/// trusted (the general default is 1e-7). The estimate multiplies worst-case cancellation
/// factors over the ten remainder steps, so degree-10 sequences exceed 1e-7 in about two of
/// three minimal problems and fell back to the slower critical-point isolation; every
/// solution is checked against the essential constraints below. Measured when chosen: on
/// 10000 random minimal and 10000 noisy 20-point problems the solutions were identical
/// (to 1e-9) to those of the default trust.
const STURM_TRUST: f64 = 1e-4;

/// Largest `|det E| + |2 E E^T E - tr(E E^T) E|` (unit-norm E) returned without projection.
const ESSENTIAL_TOLERANCE: f64 = 1e-12;

fn essential_residual(e: &Matrix3<f64>) -> f64 {
    let eet = e * e.transpose();
    e.determinant().abs() + (2.0 * eet * e - e * eet.trace()).norm()
}

/// Gauss-Newton steps of [`polish`] (it stops earlier once the residual stops falling).
const POLISH_STEPS: usize = 10;

/// Gauss-Newton steps on the 10 cubic constraints `M m(x, y, z) = 0` (kept only when
/// they reduce the residual, at most [`POLISH_STEPS`], ending after a step within a few
/// ulps of the point; the caller keeps the polished point only when its unit-norm
/// E satisfies the essential constraints better): the root of `det B` and the null vector
/// of `B(z)` carry the rounding of the elimination, the polished point satisfies the
/// constraints to ~1e-15. The Jacobian is formed only at accepted points.
fn polish(m: &SMatrix<f64, 10, 20>, start: [f64; 3]) -> [f64; 3] {
    let mut best = start;
    let mut r = residual(m, best);
    let mut j = jacobian(m, best);
    for _ in 0..POLISH_STEPS {
        let Some(step) = (j.transpose() * j)
            .try_inverse()
            .map(|n| n * (j.transpose() * r))
        else {
            break;
        };
        let next = [best[0] - step[0], best[1] - step[1], best[2] - step[2]];
        let r_next = residual(m, next);
        if !(r_next.norm() < r.norm()) {
            break;
        }
        (best, r, j) = (next, r_next, jacobian(m, next));
        // A step within a few ulps of the point cannot move it further: converged (near a
        // double root the steps shrink only linearly, so their size, not the gain, decides).
        let size = best.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        if step.amax() <= 4.0 * f64::EPSILON * size {
            break;
        }
    }
    best
}

/// Powers 0..=3 of x, y and z.
fn powers(p: [f64; 3]) -> [[f64; 4]; 3] {
    p.map(|v| [1.0, v, v * v, v * v * v])
}

/// `M m(p)`: the 10 constraint values at `p`, each summed over the monomials in
/// [`CUBIC`] order.
fn residual(m: &SMatrix<f64, 10, 20>, p: [f64; 3]) -> SVector<f64, 10> {
    let pw = powers(p);
    let mut out = SVector::<f64, 10>::zeros();
    for (k, &[ex, ey, ez]) in CUBIC.iter().enumerate() {
        let value = pw[0][usize::from(ex)] * pw[1][usize::from(ey)] * pw[2][usize::from(ez)];
        axpy(&mut out, m, k, value, k == 0);
    }
    out
}

/// Per variable, the monomials of [`CUBIC`] that contain it: their index, exponent of the
/// variable, and the exponents of their derivative.
const DERIVATIVES: [[(usize, u8, [u8; 3]); 10]; 3] = {
    let mut table = [[(0, 0, [0; 3]); 10]; 3];
    let mut d = 0;
    while d < 3 {
        let (mut k, mut n) = (0, 0);
        while k < 20 {
            let e = CUBIC[k];
            if e[d] > 0 {
                let mut lowered = e;
                lowered[d] -= 1;
                table[d][n] = (k, e[d], lowered);
                n += 1;
            }
            k += 1;
        }
        assert!(n == 10, "each variable appears in ten cubic monomials");
        d += 1;
    }
    table
};

/// The 10 x 3 Jacobian of [`residual`]: column `d` sums `M[:, k] d m_k / d p_d` over the
/// ten monomials that contain `p_d` (the others' derivatives are exact zeros).
fn jacobian(m: &SMatrix<f64, 10, 20>, p: [f64; 3]) -> SMatrix<f64, 10, 3> {
    let pw = powers(p);
    let mut out = SMatrix::<f64, 10, 3>::zeros();
    for (d, monomials) in DERIVATIVES.iter().enumerate() {
        let mut column = SVector::<f64, 10>::zeros();
        for (n, &(k, exponent, [ex, ey, ez])) in monomials.iter().enumerate() {
            let derivative = f64::from(exponent)
                * pw[0][usize::from(ex)]
                * pw[1][usize::from(ey)]
                * pw[2][usize::from(ez)];
            axpy(&mut column, m, k, derivative, n == 0);
        }
        out.set_column(d, &column);
    }
    out
}

/// `out += M[:, k] * value` (`out = M[:, k] * value` for the first term).
#[inline(always)]
fn axpy(out: &mut SVector<f64, 10>, m: &SMatrix<f64, 10, 20>, k: usize, value: f64, first: bool) {
    let column: &[f64; 10] = m.as_slice()[10 * k..10 * k + 10]
        .try_into()
        .expect("a column of M has ten rows");
    let out: &mut [f64; 10] = out.as_mut_slice().try_into().expect("ten rows");
    if first {
        *out = column.map(|v| v * value);
    } else {
        for (o, c) in out.iter_mut().zip(column) {
            *o += c * value;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rotation;

    #[test]
    fn product_tables_multiply_monomials() {
        // x * z = xz; xy * z = xyz; 1 * 1 = 1.
        assert_eq!(QUADRATIC[LIN_LIN[0][2]], [1, 0, 1]);
        assert_eq!(CUBIC[QUAD_LIN[3][2]], [1, 1, 1]);
        assert_eq!(CUBIC[QUAD_LIN[9][3]], [0, 0, 0]);
    }

    #[test]
    fn minimal_solutions_include_the_true_essential_matrix() {
        let r = rotation::exp(&Vector3::new(0.1, 0.25, -0.05));
        let t = Vector3::new(0.4, -1.0, 0.2).normalize();
        let truth = rotation::skew(&t) * r / 2f64.sqrt();
        let (mut x0, mut x1) = (Vec::new(), Vec::new());
        for i in 0..5 {
            let i = i as f64;
            let p = Vector3::new((1.1 * i).sin(), (0.6 * i + 0.3).cos(), 5.0 + i.sin());
            let q = r * p + t;
            x0.push(p / p.z);
            x1.push(q / q.z);
        }
        let solutions = five_point(&x0, &x1).unwrap();
        assert!(!solutions.is_empty() && solutions.len() <= 10);
        let best = solutions
            .iter()
            .map(|e| (e - truth).norm().min((e + truth).norm()))
            .fold(f64::INFINITY, f64::min);
        assert!(best < 1e-10, "{best}");
    }
}
