//! SIFT extraction and matching on the committed Fountain-P11 pair (views 0005 and 0006,
//! downscaled 4x, with their ground-truth cameras) recover its known epipolar geometry.
//! Needs the `features` cargo feature.
#![cfg(feature = "features")]

use std::path::Path;

use trilab::datasets::fixture::read_pair_fixture;
use trilab::features::{
    GrayImage, LOWE_RATIO, SiftOptions, extract_sift, fundamental_from_cameras, match_features,
    sampson_residual,
};

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/fountain-pair");

/// Median `|r|` that integer-pixel localisation would give: `r` is a unit-weight
/// combination of the four coordinate errors, each uniform on [-1/2, 1/2]; its median
/// absolute value is 1/4 when one coordinate carries all the weight and smaller
/// (towards the normal limit 0.6745 / sqrt(12) = 0.195) otherwise. Sub-pixel SIFT
/// keypoints on correct matches must beat it.
const PIXEL_QUANTISATION_MEDIAN_PX: f64 = 0.25;

/// The dataset README's independent SIFT check found 90 to 97 % of ratio-test matches of
/// neighbouring views within 2 px of the ground-truth geometry at full resolution; the
/// fixture's 1 px band is 4 full-resolution pixels, so at least 90 % must fall in it.
const MIN_FRACTION_WITHIN_1PX: f64 = 0.90;

#[test]
fn sift_matches_on_the_fixture_pair_agree_with_its_ground_truth_epipolar_geometry() {
    let dir = Path::new(FIXTURE);
    let fixture = read_pair_fixture(dir).unwrap();
    let options = SiftOptions::default();
    let features: Vec<_> = fixture
        .views
        .iter()
        .map(|v| extract_sift(&GrayImage::open(&dir.join(&v.image)).unwrap(), &options).unwrap())
        .collect();
    let cameras: Vec<_> = fixture
        .views
        .iter()
        .map(|v| v.camera.camera().unwrap())
        .collect();
    let matches = match_features(&features[0], &features[1], LOWE_RATIO);
    // The real experiment draws 20 correspondences per pair of views.
    assert!(matches.len() >= 20, "only {} matches", matches.len());
    let f = fundamental_from_cameras(&cameras[0], &cameras[1]).unwrap();
    let mut residuals: Vec<f64> = matches
        .iter()
        .map(|&(i, j)| {
            sampson_residual(&f, features[0].positions[i], features[1].positions[j]).abs()
        })
        .collect();
    residuals.sort_by(f64::total_cmp);
    let median = residuals[residuals.len() / 2];
    let within = residuals.iter().filter(|r| **r <= 1.0).count() as f64 / residuals.len() as f64;
    assert!(
        median < PIXEL_QUANTISATION_MEDIAN_PX,
        "median |sampson| {median:.3} px"
    );
    assert!(
        within >= MIN_FRACTION_WITHIN_1PX,
        "{:.1} % within 1 px",
        100.0 * within
    );
}
