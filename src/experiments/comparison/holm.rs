//! Holm's step-down correction of a family of p-values.

/// Holm-Bonferroni adjusted p-values, in the order given.
///
/// # Method
/// With the `m` p-values sorted ascending, `p_(1) <= ... <= p_(m)`, the adjusted value of
/// `p_(i)` is `min(1, max_{j <= i} (m - j + 1) p_(j))`: monotone in `p`, capped at 1.
/// Rejecting every hypothesis whose adjusted value is below `alpha` controls the
/// family-wise error rate at `alpha` under any dependence between the tests.
///
/// # Reference
/// Holm 1979, "A simple sequentially rejective multiple test procedure", Scandinavian
/// Journal of Statistics 6(2).
///
/// # Degenerate cases
/// No p-values: empty. The p-values are expected in `[0, 1]`; a NaN sorts last.
pub fn holm(p_values: &[f64]) -> Vec<f64> {
    let m = p_values.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&i, &j| p_values[i].total_cmp(&p_values[j]));
    let mut adjusted = vec![0.0; m];
    let mut running = 0.0f64;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p_values[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holm_multiplies_by_the_remaining_count_and_stays_monotone() {
        // Sorted 0.01, 0.02, 0.03, 0.5 times 4, 3, 2, 1: 0.04, 0.06, 0.06, 0.5.
        let adjusted = holm(&[0.03, 0.5, 0.01, 0.02]);
        let expected = [0.06, 0.5, 0.04, 0.06];
        for (a, e) in adjusted.iter().zip(expected) {
            assert!((a - e).abs() < 1e-15, "{adjusted:?}");
        }
    }

    #[test]
    fn holm_caps_at_one_and_keeps_a_single_p_value() {
        assert_eq!(holm(&[0.4, 0.6]), vec![0.8, 0.8]);
        assert_eq!(holm(&[0.7, 0.9]), vec![1.0, 1.0]);
        assert_eq!(holm(&[0.03]), vec![0.03]);
        assert!(holm(&[]).is_empty());
    }
}
