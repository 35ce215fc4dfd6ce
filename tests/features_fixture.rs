//! SIFT extraction and matching on the committed Fountain-P11 pair (views 0005 and 0006,
//! downscaled 4x, with their ground-truth cameras) recover its known epipolar geometry and
//! relative pose. Needs the `features` cargo feature.
#![cfg(feature = "features")]

use std::path::Path;
use std::sync::OnceLock;

use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use trilab::datasets::fixture::{PairFixture, read_pair_fixture};
use trilab::datasets::{FOUNTAIN_P11_ID, bundled};
use trilab::features::{
    Features, GrayImage, LOWE_RATIO, SiftOptions, extract_sift, fundamental_from_cameras,
    match_features, sampson_residual,
};
use trilab::geometry::Camera;
use trilab::geometry::rotation::{angle_between, angle_between_vectors};
use trilab::sfm::{Correspondences, EstimationOptions, RansacOptions, estimate_two_view};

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

struct Matched {
    fixture: PairFixture,
    cameras: Vec<Camera>,
    features: Vec<Features>,
    matches: Vec<(usize, usize)>,
}

/// Extraction and matching run once for all the tests of this file.
fn matched() -> &'static Matched {
    static MATCHED: OnceLock<Matched> = OnceLock::new();
    MATCHED.get_or_init(|| {
        let dir = Path::new(FIXTURE);
        let fixture = read_pair_fixture(dir).unwrap();
        let options = SiftOptions::default();
        let features: Vec<_> = fixture
            .views
            .iter()
            .map(|v| {
                extract_sift(&GrayImage::open(&dir.join(&v.image)).unwrap(), &options).unwrap()
            })
            .collect();
        let cameras = fixture
            .views
            .iter()
            .map(|v| v.camera.camera().unwrap())
            .collect();
        let matches = match_features(&features[0], &features[1], LOWE_RATIO);
        Matched {
            fixture,
            cameras,
            features,
            matches,
        }
    })
}

#[test]
fn sift_matches_on_the_fixture_pair_agree_with_its_ground_truth_epipolar_geometry() {
    let m = matched();
    // The real experiment draws 20 correspondences per pair of views.
    assert!(m.matches.len() >= 20, "only {} matches", m.matches.len());
    let f = fundamental_from_cameras(&m.cameras[0], &m.cameras[1]).unwrap();
    let mut residuals: Vec<f64> = m
        .matches
        .iter()
        .map(|&(i, j)| {
            sampson_residual(&f, m.features[0].positions[i], m.features[1].positions[j]).abs()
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

/// Five-point RANSAC on the raw matches recovers the ground-truth relative pose.
///
/// Bounds, from the geometry rather than from a run: the rotation must be right to one
/// pixel's angle of the fixture image, `atan(1 / f)`; a translation-direction error `d`
/// shifts the image of a point at depth `Z` by about `f B d / Z` (baseline `B`), so it must
/// be below `Z_med / (f B)` (one pixel at the median depth of the dataset's tracks seen in
/// both views).
#[test]
fn five_point_ransac_on_the_fixture_matches_recovers_the_ground_truth_relative_pose() {
    let m = matched();
    let pixels = |view: usize| -> Vec<Vector2<f64>> {
        m.matches
            .iter()
            .map(|&(i, j)| {
                let p = m.features[view].positions[if view == 0 { i } else { j }];
                Vector2::new(p[0], p[1])
            })
            .collect()
    };
    let intrinsics = [*m.cameras[0].intrinsics(), *m.cameras[1].intrinsics()];
    let correspondences = Correspondences::new(intrinsics, pixels(0), pixels(1)).unwrap();
    let options = EstimationOptions {
        threshold_px: 1.0,
        ransac: Some(RansacOptions::default()),
        ..EstimationOptions::default()
    };
    let estimate = estimate_two_view(
        &correspondences,
        &options,
        &mut ChaCha8Rng::seed_from_u64(1),
    )
    .unwrap();
    let cam1_from_cam0 = m.cameras[1]
        .cam_from_world()
        .compose(&m.cameras[0].cam_from_world().inverse());
    let rotation_error = angle_between(&estimate.pose.rotation, &cam1_from_cam0.rotation);
    let direction_error =
        angle_between_vectors(&estimate.pose.translation, &cam1_from_cam0.translation);

    let focal = intrinsics[0].fx;
    let baseline = (m.cameras[1].center() - m.cameras[0].center()).norm();
    let dataset = bundled(FOUNTAIN_P11_ID).unwrap();
    let names: Vec<&str> = m
        .fixture
        .views
        .iter()
        .map(|v| v.camera.name.as_str())
        .collect();
    let index = |name: &str| {
        dataset
            .info
            .views
            .iter()
            .position(|v| v.name == name)
            .unwrap()
    };
    let (a, b) = (index(names[0]), index(names[1]));
    let mut depths: Vec<f64> = dataset
        .tracks_seen_in_all(&[a, b])
        .iter()
        .map(|&t| dataset.cameras[a].depth(&dataset.tracks[t].point))
        .collect();
    depths.sort_by(f64::total_cmp);
    let median_depth = depths[depths.len() / 2];

    let max_rotation = (1.0 / focal).atan();
    let max_direction = median_depth / (focal * baseline);
    assert!(
        rotation_error < max_rotation,
        "rotation off by {:.4} deg (bound {:.4})",
        rotation_error.to_degrees(),
        max_rotation.to_degrees()
    );
    assert!(
        direction_error < max_direction,
        "translation direction off by {:.3} deg (bound {:.3})",
        direction_error.to_degrees(),
        max_direction.to_degrees()
    );
}
