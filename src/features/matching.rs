//! Putative matches: nearest neighbour in descriptor space with Lowe's ratio test and a
//! mutual (cross) check.

use kornia_imgproc::features::sift_match_descriptors;

use super::sift::Features;

/// Lowe's ratio: the nearest descriptor must be closer than this times the second nearest
/// (Lowe 2004, section 7.1, where 0.8 removes 90 % of false and 5 % of correct matches).
pub const LOWE_RATIO: f32 = 0.8;

/// Matches whose nearest neighbours agree both ways and pass the ratio test.
///
/// # Method
/// Brute-force L2 nearest and second-nearest neighbours of every descriptor of `a` among
/// those of `b` (and back); a pair `(i, j)` is kept when `d(i, j) < ratio d(i, second)`
/// and `i` is also the nearest neighbour of `j`.
///
/// # Reference
/// Lowe, IJCV 2004, section 7.1 (ratio test).
pub fn match_features(a: &Features, b: &Features, ratio: f32) -> Vec<(usize, usize)> {
    sift_match_descriptors(&a.descriptors, a.len(), &b.descriptors, b.len(), ratio, true)
        .into_iter()
        .filter_map(|[i, j]| Some((usize::try_from(i).ok()?, usize::try_from(j).ok()?)))
        .collect()
}
