//! The Wilcoxon signed-rank test, two-sided, as `scipy.stats.wilcoxon` computes it with its
//! defaults (scipy 1.17).

/// Above this many differences (zeros included) the p-value is the normal approximation.
const EXACT_MAX: usize = 50;
/// With ties or zeros and at most this many differences, the p-value enumerates every sign
/// assignment (scipy's permutation test is exhaustive below its 9999 resamples: 2^13).
const PERMUTATION_MAX: usize = 13;

/// Two-sided p-value of the Wilcoxon signed-rank test that `differences` are symmetric
/// about 0.
///
/// # Method
/// Zero differences are dropped (Wilcoxon's treatment); the `m` others are ranked by
/// absolute value, ties taking their average rank, and `T+` is the rank sum of the
/// positive ones. The p-value is, with `n` the number of differences, zeros included
/// (scipy's `method="auto"`):
/// - `n <= 50`, no ties, no zeros: exact, `2 min(P(T <= T+), P(T >= T+))` under the null
///   distribution of `T` (every sign equally likely), capped at 1;
/// - `n <= 13` with ties or zeros: the same over all `2^m` sign assignments of the tied
///   ranks (scipy's exhaustive permutation test);
/// - otherwise the normal approximation without continuity correction: `z = (T+ - mu) /
///   sigma`, `mu = m (m + 1) / 4`, `sigma^2 = (m (m + 1) (2m + 1) - sum_g (t_g^3 - t_g) / 2)
///   / 24` over the tie groups `g` of size `t_g`, and `p = erfc(|z| / sqrt 2)`.
///
/// # Reference
/// Wilcoxon 1945, "Individual comparisons by ranking methods", Biometrics Bulletin 1(6);
/// `scipy.stats.wilcoxon` (zero_method "wilcox", correction false, method "auto").
///
/// # Degenerate cases
/// Non-finite differences are left out. No non-zero difference: 1 (scipy: NaN above 13
/// differences). The normal approximation's p-value underflows to 0 for `|z| > 39`.
pub fn wilcoxon_signed_rank(differences: &[f64]) -> f64 {
    let finite: Vec<f64> = differences
        .iter()
        .copied()
        .filter(|d| d.is_finite())
        .collect();
    let n = finite.len();
    let mut nonzero: Vec<f64> = finite.into_iter().filter(|d| *d != 0.0).collect();
    let m = nonzero.len();
    if m == 0 {
        return 1.0;
    }
    let ranks = SignedRanks::of(&mut nonzero);
    if n <= EXACT_MAX && !ranks.has_ties && m == n {
        exact_p(m, ranks.twice_rank_sum_positive / 2)
    } else if n <= PERMUTATION_MAX {
        enumerated_p(&ranks.twice_ranks, ranks.twice_rank_sum_positive)
    } else {
        normal_p(m, ranks.twice_rank_sum_positive, ranks.tie_correction)
    }
}

/// The ranks of non-zero differences by absolute value.
struct SignedRanks {
    /// Twice the average rank of each difference (an integer, ranks being half-integers).
    twice_ranks: Vec<u64>,
    /// Twice `T+`.
    twice_rank_sum_positive: u64,
    /// `sum_g (t_g^3 - t_g)` over the tie groups.
    tie_correction: f64,
    has_ties: bool,
}

impl SignedRanks {
    /// Ranks `nonzero` (reordered by absolute value).
    fn of(nonzero: &mut [f64]) -> Self {
        nonzero.sort_unstable_by(|a, b| a.abs().total_cmp(&b.abs()));
        let m = nonzero.len();
        let mut twice_ranks = Vec::with_capacity(m);
        let mut twice_rank_sum_positive = 0;
        let mut tie_correction = 0.0;
        let mut has_ties = false;
        let mut start = 0;
        while start < m {
            let magnitude = nonzero[start].abs();
            let end = start
                + nonzero[start..]
                    .iter()
                    .take_while(|d| d.abs() == magnitude)
                    .count();
            // Ranks start + 1 ..= end; twice their average is start + 1 + end.
            let twice_rank = (start + 1 + end) as u64;
            let size = (end - start) as f64;
            tie_correction += size * size * size - size;
            has_ties |= end - start > 1;
            for d in &nonzero[start..end] {
                twice_ranks.push(twice_rank);
                if *d > 0.0 {
                    twice_rank_sum_positive += twice_rank;
                }
            }
            start = end;
        }
        Self {
            twice_ranks,
            twice_rank_sum_positive,
            tie_correction,
            has_ties,
        }
    }
}

/// Exact two-sided p-value of the rank sum `t_plus` of `m` untied ranks `1..=m`.
fn exact_p(m: usize, t_plus: u64) -> f64 {
    let ranks: Vec<u64> = (1..=m as u64).collect();
    let counts = subset_sum_counts(&ranks);
    two_sided_from_counts(&counts, t_plus as usize, m)
}

/// Two-sided p-value over every sign assignment of ranks `twice_ranks` (doubled), with
/// doubled observed rank sum `observed`.
fn enumerated_p(twice_ranks: &[u64], observed: u64) -> f64 {
    let counts = subset_sum_counts(twice_ranks);
    two_sided_from_counts(&counts, observed as usize, twice_ranks.len())
}

/// `counts[s]`: the number of subsets of `weights` summing to `s` (the sign assignments
/// whose positive ranks sum to `s`).
fn subset_sum_counts(weights: &[u64]) -> Vec<u64> {
    let total: u64 = weights.iter().sum();
    let mut counts = vec![0u64; total as usize + 1];
    counts[0] = 1;
    let mut reached = 0usize;
    for &w in weights {
        let w = w as usize;
        for s in (w..=reached + w).rev() {
            counts[s] += counts[s - w];
        }
        reached += w;
    }
    counts
}

/// `2 min(P(S <= observed), P(S >= observed))`, capped at 1, for `2^m` equally likely
/// assignments counted by `counts`. Exact in floating point: every count is below 2^51.
fn two_sided_from_counts(counts: &[u64], observed: usize, m: usize) -> f64 {
    let at_most: u64 = counts[..=observed].iter().sum();
    let at_least: u64 = counts[observed..].iter().sum();
    let tail = at_most.min(at_least) as f64;
    (2.0 * tail / (m as f64).exp2()).min(1.0)
}

/// Normal-approximation two-sided p-value, in scipy's order of operations.
fn normal_p(m: usize, twice_rank_sum_positive: u64, tie_correction: f64) -> f64 {
    let count = m as f64;
    let mean = count * (count + 1.0) * 0.25;
    let variance = count * (count + 1.0) * (2.0 * count + 1.0);
    let sigma = ((variance - tie_correction / 2.0) / 24.0).sqrt();
    let z = (twice_rank_sum_positive as f64 / 2.0 - mean) / sigma;
    erfc(z.abs() * std::f64::consts::FRAC_1_SQRT_2)
}

/// The complementary error function for `x >= 0`, to within an ulp or so.
///
/// # Method
/// The rational approximations of Sun's fdlibm `s_erf.c` (FreeBSD msun, musl): on
/// `[0, 0.84375)`, `[0.84375, 1.25)`, `[1.25, 1/0.35)` and `[1/0.35, 28)`, the last two as
/// `exp(-x^2 - 0.5625 + R/S) / x` with `x^2` split so the exponent keeps its precision;
/// 0 from 28 on (underflow).
fn erfc(x: f64) -> f64 {
    debug_assert!(x >= 0.0);
    let high_word = (x.to_bits() >> 32) as u32;
    if high_word < 0x3feb_0000 {
        // x < 0.84375
        if high_word < 0x3c70_0000 {
            return 1.0 - x;
        }
        const PP: [f64; 5] = [
            f64::from_bits(0x3fc06eba_8214db68), // 1.28379167095512558561e-01
            f64::from_bits(0xbfd4cd7d_691cb913), // -3.25042107247001499370e-01
            f64::from_bits(0xbf9d2a51_dbd7194f), // -2.84817495755985104766e-02
            f64::from_bits(0xbf77a291_236668e4), // -5.77027029648944159157e-03
            f64::from_bits(0xbef8ead6_120016ac), // -2.37630166566501626084e-05
        ];
        const QQ: [f64; 5] = [
            f64::from_bits(0x3fd97779_cddadc09), // 3.97917223959155352819e-01
            f64::from_bits(0x3fb0a54c_5536ceba), // 6.50222499887672944485e-02
            f64::from_bits(0x3f74d022_c4d36b0f), // 5.08130628187576562776e-03
            f64::from_bits(0x3f215dc9_221c1a10), // 1.32494738004321644526e-04
            f64::from_bits(0xbed09c43_42a26120), // -3.96022827877536812320e-06
        ];
        let z = x * x;
        let r = PP[0] + z * (PP[1] + z * (PP[2] + z * (PP[3] + z * PP[4])));
        let s = 1.0 + z * (QQ[0] + z * (QQ[1] + z * (QQ[2] + z * (QQ[3] + z * QQ[4]))));
        let y = r / s;
        return if high_word < 0x3fd0_0000 {
            1.0 - (x + x * y)
        } else {
            0.5 - (x - 0.5 + x * y)
        };
    }
    if high_word < 0x3ff4_0000 {
        // x < 1.25
        const ERX: f64 = f64::from_bits(0x3feb0ac1_60000000); // 8.45062911510467529297e-01
        const PA: [f64; 7] = [
            f64::from_bits(0xbf6359b8_bef77538), // -2.36211856075265944077e-03
            f64::from_bits(0x3fda8d00_ad92b34d), // 4.14856118683748331666e-01
            f64::from_bits(0xbfd7d240_fbb8c3f1), // -3.72207876035701323847e-01
            f64::from_bits(0x3fd45fca_805120e4), // 3.18346619901161753674e-01
            f64::from_bits(0xbfbc6398_3d3e28ec), // -1.10894694282396677476e-01
            f64::from_bits(0x3fa22a36_599795eb), // 3.54783043256182359371e-02
            f64::from_bits(0xbf61bf38_0a96073f), // -2.16637559486879084300e-03
        ];
        const QA: [f64; 6] = [
            f64::from_bits(0x3fbb3e66_18eee323), // 1.06420880400844228286e-01
            f64::from_bits(0x3fe14af0_92eb6f33), // 5.40397917702171048937e-01
            f64::from_bits(0x3fb2635c_d99fe9a7), // 7.18286544141962662868e-02
            f64::from_bits(0x3fc02660_e763351f), // 1.26171219808761642112e-01
            f64::from_bits(0x3f8bedc2_6b51dd1c), // 1.36370839120290507362e-02
            f64::from_bits(0x3f888b54_5735151d), // 1.19844998467991074170e-02
        ];
        let s = x - 1.0;
        let p =
            PA[0] + s * (PA[1] + s * (PA[2] + s * (PA[3] + s * (PA[4] + s * (PA[5] + s * PA[6])))));
        let q =
            1.0 + s * (QA[0] + s * (QA[1] + s * (QA[2] + s * (QA[3] + s * (QA[4] + s * QA[5])))));
        return 1.0 - ERX - p / q;
    }
    if high_word >= 0x403c_0000 {
        // x >= 28
        return 0.0;
    }
    let s = 1.0 / (x * x);
    let (r, big_s) = if high_word < 0x4006_db6d {
        // x < 1/0.35
        const RA: [f64; 8] = [
            f64::from_bits(0xbf843412_600d6435), // -9.86494403484714822705e-03
            f64::from_bits(0xbfe63416_e4ba7360), // -6.93858572707181764372e-01
            f64::from_bits(0xc0251e04_41b0e726), // -1.05586262253232909814e+01
            f64::from_bits(0xc04f300a_e4cba38d), // -6.23753324503260060396e+01
            f64::from_bits(0xc0644cb1_84282266), // -1.62396669462573470355e+02
            f64::from_bits(0xc067135c_ebccabb2), // -1.84605092906711035994e+02
            f64::from_bits(0xc0545265_57e4d2f2), // -8.12874355063065934246e+01
            f64::from_bits(0xc023a0ef_c69ac25c), // -9.81432934416914548592e+00
        ];
        const SA: [f64; 8] = [
            f64::from_bits(0x4033a6b9_bd707687), // 1.96512716674392571292e+01
            f64::from_bits(0x4061350c_526ae721), // 1.37657754143519042600e+02
            f64::from_bits(0x407b290d_d58a1a71), // 4.34565877475229228821e+02
            f64::from_bits(0x40842b19_21ec2868), // 6.45387271733267880336e+02
            f64::from_bits(0x407ad021_57700314), // 4.29008140027567833386e+02
            f64::from_bits(0x405b28a3_ee48ae2c), // 1.08635005541779435134e+02
            f64::from_bits(0x401a47ef_8e484a93), // 6.57024977031928170135e+00
            f64::from_bits(0xbfaeeff2_ee749a62), // -6.04244152148580987438e-02
        ];
        let r = RA[0]
            + s * (RA[1]
                + s * (RA[2] + s * (RA[3] + s * (RA[4] + s * (RA[5] + s * (RA[6] + s * RA[7]))))));
        let big_s = 1.0
            + s * (SA[0]
                + s * (SA[1]
                    + s * (SA[2]
                        + s * (SA[3] + s * (SA[4] + s * (SA[5] + s * (SA[6] + s * SA[7])))))));
        (r, big_s)
    } else {
        const RB: [f64; 7] = [
            f64::from_bits(0xbf843412_39e86f4a), // -9.86494292470009928597e-03
            f64::from_bits(0xbfe993ba_70c285de), // -7.99283237680523006574e-01
            f64::from_bits(0xc031c209_555f995a), // -1.77579549177547519889e+01
            f64::from_bits(0xc064145d_43c5ed98), // -1.60636384855821916062e+02
            f64::from_bits(0xc083ec88_1375f228), // -6.37566443368389627722e+02
            f64::from_bits(0xc0900461_6a2e5992), // -1.02509513161107724954e+03
            f64::from_bits(0xc07e384e_9bdc383f), // -4.83519191608651397019e+02
        ];
        const SB: [f64; 7] = [
            f64::from_bits(0x403e568b_261d5190), // 3.03380607434824582924e+01
            f64::from_bits(0x40745cae_221b9f0a), // 3.25792512996573918826e+02
            f64::from_bits(0x409802eb_189d5118), // 1.53672958608443695994e+03
            f64::from_bits(0x40a8ffb7_688c246a), // 3.19985821950859553908e+03
            f64::from_bits(0x40a3f219_cedf3be6), // 2.55305040643316442583e+03
            f64::from_bits(0x407da874_e79fe763), // 4.74528541206955367215e+02
            f64::from_bits(0xc03670e2_42712d62), // -2.24409524465858183362e+01
        ];
        let r =
            RB[0] + s * (RB[1] + s * (RB[2] + s * (RB[3] + s * (RB[4] + s * (RB[5] + s * RB[6])))));
        let big_s = 1.0
            + s * (SB[0]
                + s * (SB[1] + s * (SB[2] + s * (SB[3] + s * (SB[4] + s * (SB[5] + s * SB[6]))))));
        (r, big_s)
    };
    let z = f64::from_bits(x.to_bits() & 0xffff_ffff_0000_0000);
    (-z * z - 0.5625).exp() * ((z - x) * (z + x) + r / big_s).exp() / x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_matches_reference_values() {
        // erfc at 0, 0.5, 1, 2, 5 and 10 (high-precision reference values).
        let cases = [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_13),
            (2.0, 0.004_677_734_981_047_266),
            (5.0, 1.537_459_794_428_034_8e-12),
            (10.0, 2.088_487_583_762_545e-45),
        ];
        for (x, expected) in cases {
            let got = erfc(x);
            assert!(
                ((got - expected) / expected).abs() < 1e-15,
                "erfc({x}) = {got}, expected {expected}"
            );
        }
        assert_eq!(erfc(30.0), 0.0);
    }

    #[test]
    fn exact_distribution_of_three_ranks() {
        // Rank sums of {1, 2, 3} over the 8 sign assignments: 0 1 2 3 3 4 5 6.
        assert_eq!(subset_sum_counts(&[1, 2, 3]), vec![1, 1, 1, 2, 1, 1, 1]);
        // All positive: T+ = 6, P(T >= 6) = 1/8, p = 1/4.
        assert_eq!(wilcoxon_signed_rank(&[0.1, 0.2, 0.3]), 0.25);
        assert_eq!(wilcoxon_signed_rank(&[-0.1, -0.2, -0.3]), 0.25);
        // T+ = 3, the centre: p capped at 1.
        assert_eq!(wilcoxon_signed_rank(&[-0.1, -0.2, 0.3]), 1.0);
    }

    #[test]
    fn ties_and_zeros_switch_to_enumeration_for_small_samples() {
        // Zero dropped, |d| = 1, 1, 2: ranks 1.5, 1.5, 3, all positive: T+ = 6, the
        // maximum, reached by 1 of 8 assignments: p = 2/8.
        assert_eq!(wilcoxon_signed_rank(&[0.0, 1.0, 1.0, 2.0]), 0.25);
    }

    #[test]
    fn no_nonzero_difference_gives_one() {
        assert_eq!(wilcoxon_signed_rank(&[]), 1.0);
        assert_eq!(wilcoxon_signed_rank(&[0.0; 5]), 1.0);
        assert_eq!(wilcoxon_signed_rank(&[0.0; 60]), 1.0);
        assert_eq!(wilcoxon_signed_rank(&[f64::NAN, 0.0]), 1.0);
    }

    #[test]
    fn normal_approximation_is_symmetric_and_bounded() {
        let d: Vec<f64> = (0..80).map(|i| (i as f64 - 30.0) * 0.01).collect();
        let flipped: Vec<f64> = d.iter().map(|x| -x).collect();
        let p = wilcoxon_signed_rank(&d);
        assert_eq!(p, wilcoxon_signed_rank(&flipped));
        assert!(0.0 < p && p < 1.0);
    }
}
