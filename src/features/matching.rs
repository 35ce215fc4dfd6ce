//! Putative matches: nearest neighbour in descriptor space with Lowe's ratio test and a
//! mutual (cross) check.

use nalgebra::DMatrix;

use super::sift::{DESCRIPTOR_LEN, Features};

/// Lowe's ratio: the nearest descriptor must be closer than this times the second nearest
/// (Lowe 2004, section 7.1, where 0.8 removes 90 % of false and 5 % of correct matches).
pub const LOWE_RATIO: f32 = 0.8;

/// Matches whose nearest neighbours agree both ways and pass the ratio test.
///
/// # Method
/// Brute force: squared distances `|a_i - b_j|^2 = |a_i|^2 + |b_j|^2 - 2 a_i . b_j`, the
/// dot products as one matrix product (`A B^T`, nalgebra's blocked GEMM). A pair `(i, j)`
/// is kept when `j` is the nearest neighbour of `i`, `d(i, j) < ratio d(i, j2)` with `j2`
/// the second nearest (compared as squared distances against `ratio^2`), and `i` is the
/// nearest neighbour of `j`. When `b` has a single descriptor there is no second nearest
/// and the ratio test is skipped, as in OpenCV.
///
/// # Reference
/// Lowe, IJCV 2004, section 7.1 (ratio test).
pub fn match_features(a: &Features, b: &Features, ratio: f32) -> Vec<(usize, usize)> {
    let (n1, n2) = (a.len(), b.len());
    if n1 == 0 || n2 == 0 {
        return Vec::new();
    }
    let da = DMatrix::from_row_slice(n1, DESCRIPTOR_LEN, &a.descriptors);
    let db = DMatrix::from_row_slice(n2, DESCRIPTOR_LEN, &b.descriptors);
    // Column j of `dots_ab` holds b_j . a_i for every i; column i of `dots_ba` holds
    // a_i . b_j for every j (nalgebra is column-major, so both scans are contiguous).
    let dots_ab = &da * db.transpose();
    let dots_ba = dots_ab.transpose();
    let norm_a: Vec<f32> = da.row_iter().map(|r| r.norm_squared()).collect();
    let norm_b: Vec<f32> = db.row_iter().map(|r| r.norm_squared()).collect();
    let squared = |na: f32, nb: f32, dot: f32| (na + nb - 2.0 * dot).max(0.0);

    let nearest_in_a: Vec<usize> = dots_ab
        .column_iter()
        .zip(&norm_b)
        .map(|(column, &nb)| {
            let mut best = (f32::INFINITY, 0usize);
            for (i, (&dot, &na)) in column.iter().zip(&norm_a).enumerate() {
                let d = squared(na, nb, dot);
                if d < best.0 {
                    best = (d, i);
                }
            }
            best.1
        })
        .collect();
    let ratio2 = ratio * ratio;
    let mut out = Vec::new();
    for (i, (column, &na)) in dots_ba.column_iter().zip(&norm_a).enumerate() {
        let (mut best, mut second, mut best_j) = (f32::INFINITY, f32::INFINITY, 0usize);
        for (j, (&dot, &nb)) in column.iter().zip(&norm_b).enumerate() {
            let d = squared(na, nb, dot);
            if d < best {
                second = best;
                best = d;
                best_j = j;
            } else if d < second {
                second = d;
            }
        }
        let passes_ratio = n2 == 1 || best < ratio2 * second;
        if passes_ratio && nearest_in_a[best_j] == i {
            out.push((i, best_j));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_features(n: usize, rng: &mut ChaCha8Rng) -> Features {
        Features {
            positions: vec![[0.0, 0.0]; n],
            sizes: vec![1.0; n],
            descriptors: (0..n * DESCRIPTOR_LEN)
                .map(|_| rng.random_range(0.0..100.0))
                .collect(),
        }
    }

    /// Oracle: the definition, evaluated directly on the distances.
    fn brute_force(a: &Features, b: &Features, ratio: f32) -> Vec<(usize, usize)> {
        let d = |i: usize, j: usize| -> f32 {
            a.descriptor(i)
                .iter()
                .zip(b.descriptor(j))
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f32>()
                .sqrt()
        };
        let nearest = |i: usize| {
            let mut order: Vec<usize> = (0..b.len()).collect();
            order.sort_by(|&x, &y| d(i, x).total_cmp(&d(i, y)));
            order
        };
        (0..a.len())
            .filter_map(|i| {
                let order = nearest(i);
                let j = order[0];
                let back = (0..a.len())
                    .min_by(|&x, &y| d(x, j).total_cmp(&d(y, j)))
                    .unwrap();
                (d(i, j) < ratio * d(i, order[1]) && back == i).then_some((i, j))
            })
            .collect()
    }

    #[test]
    fn matches_equal_the_definition_on_random_descriptors() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let b = random_features(60, &mut rng);
        // Half the queries are noisy copies of train descriptors, half are unrelated.
        let mut a = random_features(40, &mut rng);
        for i in 0..20 {
            for k in 0..DESCRIPTOR_LEN {
                a.descriptors[i * DESCRIPTOR_LEN + k] =
                    b.descriptors[(2 * i) * DESCRIPTOR_LEN + k] + rng.random_range(-3.0..3.0);
            }
        }
        for ratio in [0.6, 0.8, 0.95] {
            let ours = match_features(&a, &b, ratio);
            assert_eq!(ours, brute_force(&a, &b, ratio), "ratio {ratio}");
        }
        let strict = match_features(&a, &b, 0.8);
        assert!(strict.iter().all(|&(i, j)| i < 20 && j == 2 * i));
        assert!(strict.len() >= 18, "{} of 20 copies matched", strict.len());
    }

    #[test]
    fn empty_inputs_give_no_matches() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let a = random_features(5, &mut rng);
        assert!(match_features(&a, &Features::default(), 0.8).is_empty());
        assert!(match_features(&Features::default(), &a, 0.8).is_empty());
    }
}
